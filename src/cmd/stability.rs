//! `rail stability`: damped modes versus speed (root locus), every
//! unstable interval and the hunting critical speed
//! (`rail_core::jobs::stability`): a table, bounded JSON, arrays, plots.

use super::common::{apply_creep, prepare_with, print_json, ExportArgs, ModelArgs};
use super::damped::{mode_header, mode_row};
use clap::Args;
use rail_core::jobs::stability::{self as job, Request, Stability};
use rail_core::report::figures::{stability_figures, write_all};
use rail_core::units::{parse_speed, parse_speed_range};
use std::io::IsTerminal;
use std::path::{Path, PathBuf};

pub(crate) const DEFAULT_SPEEDS: &str = "20:400:5km/h";

#[derive(Args, Clone)]
pub struct StabilityArgs {
    #[command(flatten)]
    m: ModelArgs,
    /// Speed grid START:STOP:STEP with a unit, or a list (30km/h,60km/h).
    #[arg(long, default_value = DEFAULT_SPEEDS)]
    speeds: String,
    /// Width of the final bisection bracket of the critical speed.
    #[arg(long, default_value = "0.001km/h")]
    tolerance: String,
    /// Also every mode with its shape at these speeds (a list with a unit,
    /// 100km/h,150km/h), in the JSON and arrays.
    #[arg(long, value_name = "SPEEDS")]
    shapes_at: Option<String>,
    /// Every mode with its shape at every grid speed, streamed to FILE as
    /// JSON lines (one line per speed, written as it is computed).
    #[arg(long, value_name = "FILE")]
    all_shapes: Option<PathBuf>,
    /// Folder for the SVG plots.
    #[arg(long, default_value = "out/stability")]
    out: PathBuf,
    /// Print JSON instead of tables.
    #[arg(long)]
    json: bool,
    /// Also write the plots as PNG (rendered with the embedded font).
    #[arg(long)]
    png: bool,
    #[command(flatten)]
    export: ExportArgs,
    #[command(flatten)]
    curve: super::curving::CurveArgs,
}

/// A damping ratio for the table: fixed point, or scientific when tiny.
pub(crate) fn zeta_text(z: f64) -> String {
    if z != 0.0 && z.abs() < 1e-3 {
        format!("{z:+.1e}")
    } else {
        format!("{z:+.4}")
    }
}

pub(crate) fn kmh(v: f64) -> f64 {
    v * 3.6
}

/// A progress line on stderr when it is a terminal.
pub(crate) fn progress() -> impl FnMut(usize, usize) {
    let tty = std::io::stderr().is_terminal();
    move |done: usize, total: usize| {
        if tty {
            eprint!("\r  speed {done}/{total}");
            if done == total {
                eprint!("\r{:20}\r", "");
            }
        }
    }
}

/// Writes the stability figures as SVG (and PNG) into `out`.
pub(crate) fn plots(r: &Stability, out: &Path, png: bool, prefix: &str) -> anyhow::Result<Vec<PathBuf>> {
    let figs = stability_figures(r).into_iter().map(|(stem, p)| (format!("{prefix}{stem}.svg"), p)).collect();
    Ok(write_all(out, figs, png)?)
}

/// Runs `rail stability`.
pub fn run(a: &StabilityArgs) -> anyhow::Result<()> {
    let tol = parse_speed(&a.tolerance).map_err(|e| anyhow::anyhow!("--tolerance: {e}"))?;
    let speeds = parse_speed_range(&a.speeds).map_err(|e| anyhow::anyhow!("--speeds: {e}"))?;
    let shapes_at = match &a.shapes_at {
        Some(s) => parse_speed_range(s).map_err(|e| anyhow::anyhow!("--shapes-at: {e}"))?,
        None => Vec::new(),
    };
    let (asm, p) = prepare_with(&a.m, |m| apply_creep(m, a.curve.creep.as_deref()))?;
    if a.curve.radius.is_some() {
        return super::curving::stability_in_curve(&asm, &p, &a.curve, &speeds, tol, a.json, &a.export);
    }
    let req = Request { speeds_m_s: speeds, tolerance_m_s: tol, shapes_at_m_s: shapes_at };
    let (r, _) = job::run(&asm, &p, &req, &mut progress())?;
    if let Some(path) = &a.all_shapes {
        let f = std::fs::File::create(path).map_err(|e| anyhow::anyhow!("cannot write '{}': {e}", path.display()))?;
        let mut w = std::io::BufWriter::new(f);
        let n = job::stream_shapes(&asm, &p, &req.speeds_m_s, tol, &mut w)?;
        std::io::Write::flush(&mut w)?;
        eprintln!("wrote {} ({n} speeds, every mode with its shape)", path.display());
    }
    let files = plots(&r, &a.out, a.png, "")?;
    a.export.write(&r)?;
    if a.json {
        for f in &files {
            eprintln!("wrote {}", f.display());
        }
        return print_json(&r);
    }
    print!("{}", text(&r));
    println!();
    for f in &files {
        println!("wrote {}", f.display());
    }
    Ok(())
}

/// The tables of `rail stability`.
fn text(r: &Stability) -> String {
    use std::fmt::Write as _;
    let mut o = String::new();
    let (v0, v1) = (r.speeds_m_s.first().copied().unwrap_or(0.0), r.speeds_m_s.last().copied().unwrap_or(0.0));
    let _ = writeln!(
        o,
        "model {}: {} DOFs; {} speeds from {:.1} to {:.1} km/h",
        r.about.model,
        r.dofs.len(),
        r.speeds_m_s.len(),
        kmh(v0),
        kmh(v1)
    );
    let _ = writeln!(o, "criterion: {}\n", r.criterion);
    let _ = writeln!(
        o,
        "{:>9}  {:>12}  {:>8}  {:>8}  {:<34}  {:>8}  {:>8}  next",
        "v [km/h]", "max Re [1/s]", "f [Hz]", "zeta", "least stable mode", "f [Hz]", "zeta"
    );
    for (s, &v) in r.speeds_m_s.iter().enumerate() {
        let ld = &r.least_damped[s];
        let cell = |k: usize| match ld.get(k) {
            Some(m) => (format!("{:.3}", m.frequency_hz), zeta_text(m.damping_ratio), m.label.clone()),
            None => ("-".into(), "-".into(), "-".into()),
        };
        let ((f1, z1, l1), (f2, z2, l2)) = (cell(0), cell(1));
        let flag = if r.unstable[s] { " *" } else { "" };
        let _ = writeln!(
            o,
            "{:>9.1}  {:>12.4e}  {:>8}  {:>8}  {:<34}  {:>8}  {:>8}  {}{}",
            kmh(v),
            r.max_real_per_s[s].unwrap_or(f64::NEG_INFINITY),
            f1,
            z1,
            l1,
            f2,
            z2,
            l2,
            flag
        );
    }
    let _ = writeln!(
        o,
        "(oscillatory modes, least damped first; * = unstable; {} neutral mode(s) at the first speed are not listed)\n",
        r.neutral_at_first_speed
    );
    match (r.critical_speed_m_s, r.critical_speed_bracket_m_s, r.status.as_str()) {
        (Some(vc), Some(b), _) => {
            let _ = writeln!(
                o,
                "critical speed: {:.1} km/h ({:.3} m/s), bracket [{:.4}, {:.4}] km/h",
                kmh(vc),
                vc,
                kmh(b[0]),
                kmh(b[1])
            );
        }
        (_, _, "unstable from the lowest speed") => {
            let _ = writeln!(o, "unstable already at the lowest speed, {:.1} km/h: no critical speed on this grid (a crossing, if any, lies below; lower the start of --speeds)", kmh(v0));
        }
        _ => {
            let _ = writeln!(o, "no critical speed up to {:.1} km/h ({:.3} m/s)", kmh(v1), v1);
        }
    }
    if r.intervals.is_empty() {
        let _ = writeln!(o, "unstable intervals: none on the grid");
    } else {
        let txt: Vec<String> = r
            .intervals
            .iter()
            .map(|i| match i.to_m_s {
                Some(b) => format!("[{:.1}, {:.1}]", kmh(i.from_m_s), kmh(b)),
                None => format!("[{:.1}, -)", kmh(i.from_m_s)),
            })
            .collect();
        let _ = writeln!(
            o,
            "unstable intervals [km/h]: {} (\"-)\": still unstable at the top of the grid)",
            txt.join(", ")
        );
        for (k, i) in r.intervals.iter().enumerate() {
            if let Some(c) = &i.onset {
                let _ = writeln!(
                    o,
                    "  onset {} at {:.2} km/h: {} at {:.3} Hz (zeta {:+.2e} at {:.2} km/h)",
                    k + 1,
                    kmh(c.speed_m_s),
                    c.mode.label,
                    c.mode.frequency_hz,
                    c.mode.damping_ratio,
                    kmh(c.mode_speed_m_s)
                );
            }
            if let Some(c) = &i.offset {
                let _ = writeln!(
                    o,
                    "  stable again from {:.2} km/h ({} at {:.3} Hz)",
                    kmh(c.speed_m_s),
                    c.mode.label,
                    c.mode.frequency_hz
                );
            }
        }
    }
    if let (Some(h), Some(hv)) = (&r.hunting_mode, r.hunting_speed_m_s) {
        let _ = writeln!(
            o,
            "hunting mode at {:.2} km/h: {:.3} Hz, zeta = {:+.2e}, lambda = {:.4e} {:+.4e}i 1/s: {}",
            kmh(hv),
            h.frequency_hz,
            h.damping_ratio,
            h.eigenvalue.0.re,
            h.eigenvalue.0.im,
            h.label
        );
    }
    if let Some(at) = &r.modes_at_hunting_speed {
        let _ = writeln!(o, "\nall modes at {:.2} km/h (Im(lambda) >= 0, least damped first):", kmh(at.speed_m_s));
        let _ = writeln!(o, "{}", mode_header());
        for (k, m) in at.modes.iter().enumerate() {
            let _ = writeln!(o, "{}", mode_row(k, m));
        }
    }
    o
}
