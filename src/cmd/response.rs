//! `rail response`: random response PSDs and RMS at one speed (seed paper
//! eqs 8-10, `rail_core::jobs::response`), and the response options that
//! `sweep`, `study` and `analyze` share.

use super::common::{prepare, print_json, speed, ExportArgs, ModelArgs};
use anyhow::Context as _;
use clap::Args;
use rail_core::assemble::Assembler;
use rail_core::jobs::response::{self, verified_note, Problem, Request, Response};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// The frequency band and base grid of a response computation.
#[derive(Args, Clone, Copy)]
pub struct BandArgs {
    /// Lowest frequency [Hz] (> 0); a number in Hz or with a unit (0.1Hz).
    #[arg(long, default_value_t = 0.1, value_parser = super::common::hz)]
    pub(crate) f_min: f64,
    /// Highest frequency [Hz]; a number in Hz or with a unit (50Hz).
    #[arg(long, default_value_t = 50.0, value_parser = super::common::hz)]
    pub(crate) f_max: f64,
    /// Base grid points (refined near lightly damped modes).
    #[arg(long, default_value_t = 2000)]
    pub(crate) points: usize,
}

#[derive(Args, Clone)]
pub struct ResponseArgs {
    #[command(flatten)]
    pub(crate) m: ModelArgs,
    /// Track spectrum: a name (e.g. fra5-alignment) or a CSV path.
    /// Default: fra5-alignment for --input alignment, fra5-gauge for gauge.
    #[arg(long)]
    pub(crate) psd: Option<String>,
    /// Which irregularity the spectrum describes: alignment or gauge. Both
    /// enter through the model's lateral input u (see docs/response.md).
    #[arg(long, default_value = "alignment")]
    pub(crate) input: String,
    /// Output: a declared [[output]] name, a DOF (c.y) or a point
    /// BODY.AXIS@X,Y,Z [m, model frame]. Default: the model's default output
    /// (docs/model-format.md, "Outputs").
    #[arg(long)]
    pub(crate) output: Option<String>,
    /// exact (default) or paper (eq 9, drops the receptances' phases).
    #[arg(long, default_value = "exact")]
    pub(crate) formula: String,
    #[command(flatten)]
    pub(crate) band: BandArgs,
    /// Grid spacing: log or linear.
    #[arg(long, default_value = "log")]
    pub(crate) spacing: String,
    /// Refinement density near lightly damped modes (0 = off).
    #[arg(long, default_value_t = 1.0)]
    pub(crate) refine: f64,
    /// Receptances by dense LU per frequency instead of modal superposition.
    #[arg(long)]
    pub(crate) dense: bool,
}

impl ResponseArgs {
    /// The library's request.
    pub(crate) fn request(&self) -> Request {
        Request {
            psd: self.psd.clone(),
            input: self.input.clone(),
            output: self.output.clone(),
            formula: self.formula.clone(),
            f_min_hz: self.band.f_min,
            f_max_hz: self.band.f_max,
            points: self.band.points,
            spacing: self.spacing.clone(),
            refine: self.refine,
            method: if self.dense { "dense" } else { "modal" }.into(),
        }
    }

    /// The model and the checked problem.
    pub(crate) fn prepare(&self) -> anyhow::Result<(Assembler, Vec<f64>, Problem)> {
        let (asm, p) = prepare(&self.m)?;
        let pr = Problem::new(&asm, &p, &self.request())?;
        Ok((asm, p, pr))
    }
}

/// The header of the response reports.
pub(crate) fn header(model: &str, pr: &Problem) -> String {
    let mut s = String::new();
    let (g, o, sp) = (&pr.geometry, &pr.output, &pr.spectrum);
    let _ = writeln!(s, "model {model}; output {} = {} [{}]", o.name, o.description, o.unit());
    let _ = writeln!(
        s,
        "input: {} irregularity, track PSD '{}' ({}); {}",
        pr.input,
        sp.name(),
        sp.description(),
        verified_note(sp)
    );
    if pr.input == "gauge" {
        let _ = writeln!(s, "  gauge: the paper's assumption, the gauge spectrum fed into the same lateral input u as alignment (docs/response.md)");
    }
    let _ = writeln!(
        s,
        "leading wheelset: {} (largest x = {:.3} m; x = direction of travel)",
        g.names[g.lead], g.x[g.lead]
    );
    let lags: Vec<String> = g.names.iter().zip(&g.behind).map(|(n, d)| format!("{n} {d:.3} m")).collect();
    let _ = writeln!(s, "distances behind the leader: {}", lags.join(", "));
    let _ = write!(s, "formula: {}; PSDs one-sided per Hz", pr.formula.name());
    s
}

/// (display unit of displacement, factor from SI, acceleration unit).
pub(crate) fn unit_words(rotation: bool) -> (&'static str, f64, &'static str) {
    if rotation {
        ("rad", 1.0, "rad/s^2")
    } else {
        ("mm", 1e3, "m/s^2")
    }
}

/// One line describing the ride indices, for the text reports.
pub(crate) fn ride_text(r: &response::Ride) -> String {
    match (&r.ride_axis, r.a_w_m_s2) {
        (Some(axis), Some(aw)) => format!(
            "ride ({axis}): {}-weighted RMS a_w = {aw:.4e} m/s^2 (EN 12299), Sperling Wz ({axis} factor) = {}",
            r.weighting.as_deref().unwrap_or(""),
            r.sperling_wz
                .map(|w| format!("{w:.3}"))
                .unwrap_or_else(|| format!("- ({})", r.ride_note.as_deref().unwrap_or_default()))
        ),
        _ => format!("ride: {}", r.ride_note.as_deref().unwrap_or_default()),
    }
}

#[derive(Args, Clone)]
pub struct ResponseCmd {
    #[command(flatten)]
    a: ResponseArgs,
    /// Speed with a unit, e.g. 30km/h.
    #[arg(long)]
    speed: String,
    /// Print the PSDs as CSV.
    #[arg(long, conflicts_with = "json")]
    csv: bool,
    /// Print JSON.
    #[arg(long)]
    json: bool,
    /// Also write an SVG plot of the displacement and acceleration PSDs
    /// (two files: FILE with _displacement / _acceleration suffixes).
    #[arg(long)]
    plot: Option<PathBuf>,
    /// Also write the plot(s) as PNG beside the SVG (embedded font).
    #[arg(long)]
    png: bool,
    #[command(flatten)]
    export: ExportArgs,
}

/// Runs `rail response`.
pub fn run(c: &ResponseCmd) -> anyhow::Result<()> {
    let v = speed("--speed", &c.speed)?;
    if !(v > 0.0) {
        anyhow::bail!("--speed {}: the speed must be > 0", c.speed);
    }
    let (asm, p, pr) = c.a.prepare()?;
    let r = response::run(&asm, &p, &pr, v)?;
    c.export.write(&r)?;
    if let Some(path) = &c.plot {
        write_psd_plots(path, &r, c.png)?;
    }
    if c.csv {
        print!("{}", rail_core::report::csv::psd(&r));
        return Ok(());
    }
    if c.json {
        return print_json(&r);
    }
    println!("{}", header(&r.about.model, &pr));
    println!(
        "speed {:.1} km/h ({:.3} m/s); receptances: {}; grid {} points ({} base, refined near {} lightly damped modes)",
        v * 3.6,
        v,
        r.method,
        r.f_hz.len(),
        r.base_points,
        r.refined_modes
    );
    let (du, df, au) = unit_words(r.rotation);
    let in_g = r.rms_acceleration_g.map(|g| format!(" ({g:.4e} g)")).unwrap_or_default();
    println!(
        "RMS over {}-{} Hz: displacement {:.4} {du}, velocity {:.4e} {}/s, acceleration {:.4e} {au}{in_g}",
        r.band_hz[0],
        r.band_hz[1],
        r.rms_displacement * df,
        r.rms_velocity,
        r.output_unit,
        r.rms_acceleration,
    );
    println!("{}", ride_text(&r.ride));
    Ok(())
}

pub(crate) fn write_psd_plots(path: &Path, r: &Response, png: bool) -> anyhow::Result<()> {
    let stem = path.with_extension("");
    let stem = stem.to_string_lossy();
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).with_context(|| format!("cannot create '{}'", dir.display()))?;
    }
    let [d, a] = rail_core::report::figures::psds(r);
    d.write(Path::new(&format!("{stem}_displacement.svg")), png)?;
    a.write(Path::new(&format!("{stem}_acceleration.svg")), png)?;
    Ok(())
}
