//! `rail stability`: damped modes versus speed (root locus) and the hunting
//! critical speed; the computation is `rail_core::stability`.

use super::common::{prepare, ExportArgs, ModelArgs};
use clap::Args;
use rail_core::assemble::Assembler;
use rail_core::plot::PlotError;
use rail_core::report::figures::stability_figures;
use rail_core::stability::{self, Crossing, Mode, StabilityCriterion, StabilityError, StabilityResult, Verdict};
use rail_core::units::{parse_speed, parse_speed_range};
use serde_json::{json, Value};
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

/// The sweep with a progress line on stderr when it is a terminal.
pub(crate) fn sweep(asm: &Assembler, p: &[f64], speeds: &str, tol: f64) -> anyhow::Result<StabilityResult> {
    let grid = parse_speed_range(speeds).map_err(|e| anyhow::anyhow!("--speeds: {e}"))?;
    let tty = std::io::stderr().is_terminal();
    let mut progress = |done: usize, total: usize| {
        if tty {
            eprint!("\r  speed {done}/{total}");
            if done == total {
                eprint!("\r{:20}\r", "");
            }
        }
    };
    let crit = StabilityCriterion::with_speed_tolerance(tol);
    stability::root_locus(asm, p, &grid, &crit, &mut progress).map_err(|e| with_mechanism_hint(asm, p, e))
}

/// A failed eigen-decomposition with the motions that nothing restrains
/// named: the usual cause is a stiffness set to 0 (`--set k_sy=0`).
pub(crate) fn with_mechanism_hint(asm: &Assembler, p: &[f64], e: StabilityError) -> anyhow::Error {
    let StabilityError::Damped { speed, .. } = &e else { return e.into() };
    let Ok(mats) = asm.evaluate(p, Some(*speed)) else { return e.into() };
    let free = rail_core::modal::mechanisms(&asm.model, &mats.m, &mats.k(), &mats.c());
    if free.is_empty() {
        return e.into();
    }
    anyhow::Error::new(e).context(format!(
        "the model has a mechanism: {} is held by neither stiffness nor damping, so the state matrix has a defective eigenvalue 0; give it a stiffness (was one set to 0 with --set?)",
        free.join("; ")
    ))
}

/// The criterion in words, with the tolerances in force.
pub(crate) fn criterion_text(c: &StabilityCriterion) -> String {
    format!(
        "unstable when a non-neutral eigenvalue of A(v) has Re(lambda) > 0; neutral (not unstable): \
         |Re(lambda)| <= {t:e} |lambda| (undamped to round-off) or |lambda| <= {t:e} max|lambda| (rigid-body); \
         each change of the verdict on the grid bisected to {:.3} km/h",
        kmh(c.speed_tolerance),
        t = c.neutral_tolerance
    )
}

/// One mode as JSON: eigenvalue, f, zeta, label, neutral flag, shape (re, im)
/// and (magnitude, phase in degrees).
pub(crate) fn mode_json(m: &Mode) -> Value {
    json!({
        "eigenvalue": [m.eigenvalue.re, m.eigenvalue.im],
        "frequency_hz": m.frequency_hz,
        "damping_ratio": m.damping_ratio,
        "label": m.label,
        "neutral": m.neutral,
        "shape": m.shape.iter().map(|z| [z.re, z.im]).collect::<Vec<_>>(),
        "shape_magnitude_phase_deg": m.shape.iter().map(|z| [z.norm(), z.arg().to_degrees()]).collect::<Vec<_>>(),
    })
}

/// The end of an interval as JSON (speed, bracket, crossing mode).
fn crossing_json(c: &Crossing) -> Value {
    json!({
        "speed_m_s": c.speed,
        "bracket_m_s": [c.bracket.0, c.bracket.1],
        "mode_speed_m_s": c.mode_speed,
        "label": c.mode.label,
        "frequency_hz": c.mode.frequency_hz,
        "damping_ratio": c.mode.damping_ratio,
        "eigenvalue": [c.mode.eigenvalue.re, c.mode.eigenvalue.im],
    })
}

/// The tracked branches as rectangular arrays (module docs of
/// `rail_core::stability`): `[n_speeds][2 n]` each.
fn tracks_json(r: &StabilityResult) -> Value {
    let t = &r.tracks;
    let map = |f: &dyn Fn(nalgebra::Complex<f64>) -> f64| -> Vec<Vec<f64>> {
        t.values.iter().map(|row| row.iter().map(|&l| f(l)).collect()).collect()
    };
    json!({
        "speeds_m_s": r.points.iter().map(|pt| pt.speed).collect::<Vec<f64>>(),
        "eigenvalues_re": map(&|l| l.re),
        "eigenvalues_im": map(&|l| l.im),
        "frequency_hz": map(&|l| l.im / (2.0 * std::f64::consts::PI)),
        "damping_ratio": map(&|l| if l.norm() > 0.0 { -l.re / l.norm() } else { 0.0 }),
        "label": t.labels,
    })
}

/// Unstable intervals in m/s: `[from, to|null]`, `from` the lowest grid
/// speed when already unstable there.
fn intervals(r: &StabilityResult) -> Vec<(f64, Option<f64>)> {
    let v0 = r.points.first().map(|p| p.speed).unwrap_or(0.0);
    r.intervals
        .iter()
        .map(|i| (i.from.as_ref().map(|c| c.speed).unwrap_or(v0), i.to.as_ref().map(|c| c.speed)))
        .collect()
}

/// Writes the stability figures ([`stability_figures`]) as SVG (and PNG
/// when `png`) into `out`; a figure with no data at all is skipped.
pub(crate) fn plots(model: &str, r: &StabilityResult, out: &Path, png: bool) -> anyhow::Result<Vec<PathBuf>> {
    std::fs::create_dir_all(out)
        .map_err(|e| anyhow::anyhow!("cannot create the plot folder '{}': {e}", out.display()))?;
    let mut written = Vec::new();
    for (stem, plot) in stability_figures(model, r) {
        let path = out.join(format!("{stem}.svg"));
        match plot.write(&path, png) {
            Ok(()) => written.push(path),
            Err(PlotError::NoData(_)) => {}
            Err(e) => return Err(e.into()),
        }
    }
    Ok(written)
}

/// Runs `rail stability`.
pub fn run(a: &StabilityArgs) -> anyhow::Result<()> {
    let tol = parse_speed(&a.tolerance).map_err(|e| anyhow::anyhow!("--tolerance: {e}"))?;
    let (asm, p) = prepare(&a.m)?;
    if a.curve.radius.is_some() {
        return super::curving::stability_in_curve(&asm, &p, &a.curve, &a.speeds, tol, a.json);
    }
    let model = &asm.model;
    let r = sweep(&asm, &p, &a.speeds, tol)?;
    let files = plots(&model.name, &r, &a.out, a.png)?;
    if a.export.any() {
        a.export.write(&rail_core::export::of::stability(model, &r))?;
    }
    if a.json {
        let status = match r.verdict {
            Verdict::Critical { .. } => "critical speed",
            Verdict::StableUpTo(_) => "stable on the whole grid",
            Verdict::UnstableFrom(_) => "unstable from the lowest speed",
        };
        let out = json!({
            "model": model.name,
            "dofs": model.dof_names(),
            "status": status,
            "critical_speed_m_s": r.critical_speed(),
            "critical_speed_bracket_m_s": match r.verdict { Verdict::Critical { bracket, .. } => json!([bracket.0, bracket.1]), _ => Value::Null },
            "hunting_frequency_hz": r.hunting.as_ref().map(|h| h.frequency_hz),
            "hunting_mode": r.hunting.as_ref().map(|h| json!({
                "speed_m_s": r.hunting_speed, "label": h.label, "damping_ratio": h.damping_ratio,
                "eigenvalue": [h.eigenvalue.re, h.eigenvalue.im],
                "shape": h.shape.iter().map(|z| [z.re, z.im]).collect::<Vec<_>>(),
            })),
            "unstable_intervals": intervals(&r).iter().map(|(a, b)| json!([a, b])).collect::<Vec<_>>(),
            "onsets": r.intervals.iter().map(|i| i.from.as_ref().map(crossing_json)).collect::<Vec<_>>(),
            "offsets": r.intervals.iter().map(|i| i.to.as_ref().map(crossing_json)).collect::<Vec<_>>(),
            "criterion": criterion_text(&r.criterion),
            "neutral_tolerance": r.criterion.neutral_tolerance,
            "speed_tolerance_m_s": r.speed_tolerance(),
            "tracks": tracks_json(&r),
            // Per speed, the modes with Im >= 0 sorted by damping (ragged;
            // `tracks` is the rectangular, tracked form).
            "speeds": r.points.iter().map(|pt| pt.speed).collect::<Vec<f64>>(),
            "modes": r.points.iter().map(|pt| pt.modes.iter().map(mode_json).collect::<Vec<_>>()).collect::<Vec<_>>(),
            "plots": files.iter().map(|f| f.display().to_string()).collect::<Vec<_>>(),
        });
        println!("{}", serde_json::to_string_pretty(&out)?);
        return Ok(());
    }
    let (v0, v1) = (r.points.first().map(|p| p.speed).unwrap_or(0.0), r.points.last().map(|p| p.speed).unwrap_or(0.0));
    println!(
        "model {}: {} DOFs; {} speeds from {:.1} to {:.1} km/h",
        model.name,
        model.ndof(),
        r.points.len(),
        kmh(v0),
        kmh(v1)
    );
    println!("criterion: {}", criterion_text(&r.criterion));
    println!();
    println!(
        "{:>9}  {:>12}  {:>8}  {:>8}  {:<34}  {:>8}  {:>8}  next",
        "v [km/h]", "max Re [1/s]", "f [Hz]", "zeta", "least stable mode", "f [Hz]", "zeta"
    );
    for pt in &r.points {
        let mut it = pt.modes.iter().filter(|m| !m.neutral && m.eigenvalue.im > 0.0);
        let cell = |m: Option<&Mode>| match m {
            Some(m) => (format!("{:.3}", m.frequency_hz), zeta_text(m.damping_ratio), m.label.clone()),
            None => ("-".into(), "-".into(), "-".into()),
        };
        let (f1, z1, l1) = cell(it.next());
        let (f2, z2, l2) = cell(it.next());
        let flag = if pt.unstable() { " *" } else { "" };
        println!(
            "{:>9.1}  {:>12.4e}  {:>8}  {:>8}  {:<34}  {:>8}  {:>8}  {}{}",
            kmh(pt.speed),
            pt.max_real(),
            f1,
            z1,
            l1,
            f2,
            z2,
            l2,
            flag
        );
    }
    let neutral = r.points.first().map(|p| p.modes.iter().filter(|m| m.neutral).count()).unwrap_or(0);
    println!("(oscillatory modes, least damped first; * = unstable; {neutral} neutral mode(s) at the first speed are not listed)");
    println!();
    match r.verdict {
        Verdict::Critical { speed, bracket } => {
            println!("critical speed: {:.1} km/h ({:.3} m/s), bracket [{:.4}, {:.4}] km/h", kmh(speed), speed, kmh(bracket.0), kmh(bracket.1));
        }
        Verdict::StableUpTo(v) => println!("no critical speed up to {:.1} km/h ({:.3} m/s)", kmh(v), v),
        Verdict::UnstableFrom(v) => println!("unstable already at the lowest speed, {:.1} km/h: no critical speed on this grid (a crossing, if any, lies below; lower the start of --speeds)", kmh(v)),
    }
    let ivs = intervals(&r);
    if ivs.is_empty() {
        println!("unstable intervals: none on the grid");
    } else {
        let txt: Vec<String> = ivs
            .iter()
            .map(|(a, b)| match b {
                Some(b) => format!("[{:.1}, {:.1}]", kmh(*a), kmh(*b)),
                None => format!("[{:.1}, -)", kmh(*a)),
            })
            .collect();
        println!("unstable intervals [km/h]: {} (\"-)\": still unstable at the top of the grid)", txt.join(", "));
        for (k, i) in r.intervals.iter().enumerate() {
            if let Some(c) = &i.from {
                println!(
                    "  onset {} at {:.2} km/h: {} at {:.3} Hz (zeta {:+.2e} at {:.2} km/h)",
                    k + 1,
                    kmh(c.speed),
                    c.mode.label,
                    c.mode.frequency_hz,
                    c.mode.damping_ratio,
                    kmh(c.mode_speed)
                );
            }
            if let Some(c) = &i.to {
                println!(
                    "  stable again from {:.2} km/h ({} at {:.3} Hz)",
                    kmh(c.speed),
                    c.mode.label,
                    c.mode.frequency_hz
                );
            }
        }
    }
    if let (Some(h), Some(hv)) = (&r.hunting, r.hunting_speed) {
        println!(
            "hunting mode at {:.2} km/h: {:.3} Hz, zeta = {:+.2e}, lambda = {:.4e} {:+.4e}i 1/s: {}",
            kmh(hv),
            h.frequency_hz,
            h.damping_ratio,
            h.eigenvalue.re,
            h.eigenvalue.im,
            h.label
        );
    }
    if let Some(hv) = r.hunting_speed {
        if let Ok((pt, _, _)) = stability::modes_at(&asm, &p, hv, &r.criterion) {
            println!("\nall modes at {:.2} km/h (Im(lambda) >= 0, least damped first):", kmh(hv));
            super::damped::print_modes(&pt, None);
        }
    }
    println!();
    for f in &files {
        println!("wrote {}", f.display());
    }
    Ok(())
}
