//! `rail response`: random response PSDs and RMS at one speed (seed paper
//! eqs 8-10), and the response setup that `sweep` and `analyze` share.

use super::common::{prepare, ExportArgs, ModelArgs};
use super::track::{load_psd, verified_note};
use anyhow::Context as _;
use clap::Args;
use rail_core::assemble::Assembler;
use rail_core::comfort::{self, RideAxis, RideIndices};
use rail_core::model::TrackChannel;
use rail_core::plot::{Plot, Series};
use rail_core::report::csv;
use rail_core::response::Excitation;
use rail_core::response::{
    self, Formula, GridSpec, InputGeometry, Method, Output, ResponseError, Spacing, SpeedResponse, G,
};
use rail_core::track::TrackSpectrum;
use rail_core::units::parse_speed;
use serde_json::json;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// The paper's Indian track spectra (Iyengar & Jaiswal) are not available;
/// the analysis defaults to FRA class 5, a named standard spectrum.
pub const DEFAULT_ALIGNMENT_PSD: &str = "fra5-alignment";
pub const DEFAULT_GAUGE_PSD: &str = "fra5-gauge";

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
    /// Which irregularity --psd describes: alignment (the model's inputs u),
    /// or gauge in the seed paper's reading (the gauge spectrum fed into the
    /// same lateral input u, see docs/response.md).
    #[arg(long, default_value = "alignment")]
    pub(crate) input: String,
    /// All four irregularities of a track class (fra5, fra6): alignment,
    /// gauge, vertical profile and cross-level, independent processes
    /// driving the model's inputs u, u_g, u_z, u_c (--psd and the options
    /// below replace one of them).
    #[arg(long)]
    pub(crate) track_class: Option<String>,
    /// Spectrum of the gauge irregularity driving the model's gauge inputs u_g.
    #[arg(long)]
    pub(crate) gauge_psd: Option<String>,
    /// Spectrum of the vertical profile driving the model's inputs u_z.
    #[arg(long)]
    pub(crate) vertical_psd: Option<String>,
    /// Spectrum of the cross-level driving the model's inputs u_c.
    #[arg(long)]
    pub(crate) cross_level_psd: Option<String>,
    /// Output: a declared [[output]] name, a DOF (c.y) or a point
    /// BODY.AXIS@X,Y,Z [m, model frame]; repeatable (one decomposition for
    /// all: e.g. c.y and c.z for lateral Wd and vertical Wb ride). Default:
    /// the model's default output (docs/model-format.md, "Outputs").
    #[arg(long = "output")]
    pub(crate) output: Vec<String>,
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

pub(crate) struct Prepared {
    pub(crate) asm: Assembler,
    pub(crate) p: Vec<f64>,
    pub(crate) geometry: InputGeometry,
    pub(crate) output: Output,
    /// Every output asked for (the first is `output`).
    pub(crate) outputs: Vec<Output>,
    pub(crate) spectrum: TrackSpectrum,
    pub(crate) excitation: Excitation,
    pub(crate) input: &'static str,
    pub(crate) grid: GridSpec,
    pub(crate) formula: Formula,
    pub(crate) method: Method,
}

pub(crate) fn prepare_response(a: &ResponseArgs) -> anyhow::Result<Prepared> {
    let input = match a.input.trim().to_ascii_lowercase().as_str() {
        "alignment" => "alignment",
        "gauge" => "gauge",
        other => anyhow::bail!("--input '{other}': expected alignment or gauge"),
    };
    let spacing = match a.spacing.trim().to_ascii_lowercase().as_str() {
        "log" => Spacing::Log,
        "linear" | "lin" => Spacing::Linear,
        other => anyhow::bail!("--spacing '{other}': expected log or linear"),
    };
    let formula = Formula::parse(&a.formula).map_err(|x| anyhow::anyhow!("--formula: {x}"))?;
    let grid =
        GridSpec { start_hz: a.band.f_min, stop_hz: a.band.f_max, points: a.band.points, spacing, refine: a.refine };
    grid.base()?;
    let name = a
        .psd
        .clone()
        .unwrap_or_else(|| if input == "gauge" { DEFAULT_GAUGE_PSD } else { DEFAULT_ALIGNMENT_PSD }.to_string());
    let spectrum = load_psd(&name)?;
    let excitation = excitation(a, input, &spectrum)?;
    let (asm, p) = prepare(&a.m)?;
    let geometry = InputGeometry::from_model(&asm.model, &p)?;
    let outputs = if a.output.is_empty() {
        vec![Output::resolve(&asm.model, &p, None)?]
    } else {
        a.output.iter().map(|o| Output::resolve(&asm.model, &p, Some(o))).collect::<Result<_, _>>()?
    };
    let output = outputs[0].clone();
    Ok(Prepared {
        asm,
        p,
        geometry,
        output,
        outputs,
        spectrum,
        excitation,
        input,
        grid,
        formula,
        method: if a.dense { Method::Dense } else { Method::Modal },
    })
}

/// The irregularity processes of the options: `--psd` as the alignment
/// (or, with `--input gauge`, the paper's gauge-as-alignment), a track
/// class's four spectra, and the per-channel spectra.
fn excitation(a: &ResponseArgs, input: &str, spectrum: &TrackSpectrum) -> anyhow::Result<Excitation> {
    let mut e = match &a.track_class {
        Some(c) => Excitation::class(c)?,
        None => Excitation::new(),
    };
    if a.track_class.is_none() || a.psd.is_some() || input == "gauge" {
        e.set(TrackChannel::Alignment, spectrum.clone());
    }
    for (opt, channel) in [
        (&a.gauge_psd, TrackChannel::Gauge),
        (&a.vertical_psd, TrackChannel::VerticalProfile),
        (&a.cross_level_psd, TrackChannel::CrossLevel),
    ] {
        if let Some(name) = opt {
            if input == "gauge" {
                anyhow::bail!("--input gauge (the paper's gauge spectrum in the alignment input) goes with --psd only, not with --{}-psd", channel.key().replace('_', "-"));
            }
            e.set(channel, load_psd(name)?);
        }
    }
    Ok(e)
}

impl Prepared {
    pub(crate) fn run(&self, v: f64) -> Result<SpeedResponse, ResponseError> {
        response::analyze_model(&self.setup(), v)
    }

    /// Every output at speed `v`, from one decomposition.
    pub(crate) fn run_all(&self, v: f64) -> Result<Vec<SpeedResponse>, ResponseError> {
        response::analyze_model_outputs(&self.setup(), &self.outputs, v)
    }

    /// The library's view of this problem.
    pub(crate) fn setup(&self) -> response::ModelSetup<'_> {
        response::ModelSetup {
            asm: &self.asm,
            params: &self.p,
            geometry: &self.geometry,
            output: &self.output,
            excitation: &self.excitation,
            grid: self.grid,
            formula: self.formula,
            method: self.method,
        }
    }

    pub(crate) fn header(&self) -> String {
        let mut s = String::new();
        let g = &self.geometry;
        let _ = writeln!(
            s,
            "model {}; output {} = {} [{}]",
            self.asm.model.name,
            self.output.name,
            self.output.description,
            self.output.unit()
        );
        let _ = writeln!(
            s,
            "input: {} irregularity, track PSD '{}' ({}); {}",
            self.input,
            self.spectrum.name(),
            self.spectrum.description(),
            verified_note(&self.spectrum)
        );
        if self.input == "gauge" {
            let _ = writeln!(s, "  gauge: the paper's assumption, the gauge spectrum fed into the same lateral input u as alignment (docs/response.md)");
        }
        if self.excitation.processes().len() > 1 || self.excitation.get(TrackChannel::Alignment).is_none() {
            let _ = writeln!(s, "irregularities (independent processes): {}", self.excitation.describe().join("; "));
        }
        for (channel, sp) in self.excitation.processes() {
            if self.geometry.of_channel(*channel).is_empty() {
                let _ = writeln!(
                    s,
                    "  the model has no {} input ({}): the {} spectrum '{}' excites nothing",
                    channel.word(),
                    channel.symbol(),
                    channel.word(),
                    sp.name()
                );
            }
        }
        let _ = writeln!(
            s,
            "leading wheelset: {} (largest x = {:.3} m; x = direction of travel)",
            g.names[g.lead], g.x[g.lead]
        );
        let lags: Vec<String> = g.names.iter().zip(&g.behind).map(|(n, d)| format!("{n} {d:.3} m")).collect();
        let _ = writeln!(s, "distances behind the leader: {}", lags.join(", "));
        let _ = write!(s, "formula: {}; PSDs one-sided per Hz", self.formula.name());
        s
    }
}

pub(crate) fn unit_words(o: &Output) -> (&'static str, f64, &'static str) {
    // (display unit of displacement, factor from SI, acceleration unit)
    if o.rotation {
        ("rad", 1.0, "rad/s^2")
    } else {
        ("mm", 1e3, "m/s^2")
    }
}

/// Ride indices of a response along its output's axis
/// ([`comfort::RideAxis::of`]); `None` for an angular output, which has
/// none; an error rather than a NaN or inf index.
pub(crate) fn ride(o: &Output, r: &SpeedResponse) -> anyhow::Result<Option<RideIndices>> {
    let Ok(axis) = RideAxis::of(o.direction) else { return Ok(None) };
    let ri = comfort::ride_indices(axis, &r.psd.f_hz, &r.psd.acceleration());
    if !(ri.a_w.is_finite() && ri.wz.is_none_or(f64::is_finite)) {
        anyhow::bail!(
            "the ride indices at {:.3} m/s are not finite (a_w = {}, Wz = {:?}): narrow the frequency band",
            r.speed_m_s,
            ri.a_w,
            ri.wz
        );
    }
    Ok(Some(ri))
}

/// The ride indices as JSON (SI): axis, weighting, `a_w_m_s2`, `sperling_wz`
/// (null where undefined, with the reason).
pub(crate) fn ride_json(o: &Output, ri: &Option<RideIndices>) -> serde_json::Value {
    match (ri, RideAxis::of(o.direction)) {
        (Some(ri), Ok(axis)) => json!({
            "axis": axis.word(), "weighting": ri.weighting, "a_w_m_s2": ri.a_w, "sperling_wz": ri.wz,
            "sperling_note": axis.sperling_factor().err(),
        }),
        (_, Err(why)) => json!({"axis": null, "weighting": null, "a_w_m_s2": null, "sperling_wz": null, "note": why}),
        (None, Ok(_)) => json!(null),
    }
}

/// One line describing the ride indices, for the text reports.
pub(crate) fn ride_text(o: &Output, ri: &Option<RideIndices>) -> String {
    match (ri, RideAxis::of(o.direction)) {
        (Some(ri), Ok(axis)) => format!(
            "ride ({}): {}-weighted RMS a_w = {:.4e} m/s^2 (EN 12299), Sperling Wz ({} factor) = {}",
            axis.word(),
            ri.weighting,
            ri.a_w,
            axis.word(),
            ri.wz
                .map(|w| format!("{w:.3}"))
                .unwrap_or_else(|| format!("- ({})", axis.sperling_factor().err().unwrap_or_default()))
        ),
        (_, Err(why)) => format!("ride: {why}"),
        (None, Ok(_)) => String::new(),
    }
}

// ------------------------------------------------------------- rail response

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

/// The PSD table (SI, one-sided per Hz; headers `name [unit]`, rail_core::report::csv).
pub(crate) fn psd_csv(r: &SpeedResponse, o: &Output) -> String {
    let u = o.unit();
    let (d, v, a) = (format!("{u}^2/Hz"), format!("({u}/s)^2/Hz"), format!("({u}/s^2)^2/Hz"));
    let mut s = csv::header(&[
        ("f", "Hz"),
        ("input_psd", "m^2/Hz"),
        ("displacement_psd", d.as_str()),
        ("velocity_psd", v.as_str()),
        ("acceleration_psd", a.as_str()),
    ]);
    s.push('\n');
    let (vel, acc) = (r.psd.velocity(), r.psd.acceleration());
    for i in 0..r.psd.f_hz.len() {
        let _ = writeln!(
            s,
            "{:e},{:e},{:e},{:e},{:e}",
            r.psd.f_hz[i], r.psd.input[i], r.psd.displacement[i], vel[i], acc[i]
        );
    }
    s
}

/// Runs `rail response`.
pub fn run(c: &ResponseCmd) -> anyhow::Result<()> {
    let v = parse_speed(&c.speed).map_err(anyhow::Error::msg)?;
    if !(v > 0.0) {
        anyhow::bail!("--speed {}: the speed must be > 0", c.speed);
    }
    let pr = prepare_response(&c.a)?;
    let all = pr.run_all(v)?;
    let r = all[0].clone();
    let ri = ride(&pr.output, &r)?;
    if c.export.any() {
        let mut arrays = rail_core::export::of::response(&pr.asm.model, &pr.output.name, pr.output.unit(), &r);
        if let Some(ri) = &ri {
            arrays.scalar("a_w_m_s2", ri.a_w).scalar("sperling_wz", ri.wz.unwrap_or(f64::NAN));
        }
        c.export.write(&arrays)?;
    }
    if let Some(path) = &c.plot {
        write_psd_plots(path, &pr, &r, c.png)?;
    }
    if c.csv {
        print!("{}", psd_csv(&r, &pr.output));
        return Ok(());
    }
    if c.json {
        let out = json!({
            "model": pr.asm.model.name, "speed_m_s": v, "output": pr.output.name, "output_unit": pr.output.unit(),
            "input": pr.input, "psd": pr.spectrum.name(), "psd_constants_verified": pr.spectrum.constants_verified(),
            "formula": pr.formula.name(), "method": format!("{:?}", r.method).to_lowercase(),
            "leading_input": pr.geometry.names[pr.geometry.lead], "inputs": pr.geometry.names, "distance_behind_leader_m": pr.geometry.behind, "lags_s": r.lags_s,
            "band_hz": [r.rms.band_hz.0, r.rms.band_hz.1],
            "output_description": pr.output.description, "output_direction": pr.output.direction.key(),
            "rms": {"displacement": r.rms.displacement, "velocity": r.rms.velocity, "acceleration": r.rms.acceleration, "acceleration_g": (!pr.output.rotation).then(|| r.rms.acceleration / G)},
            "ride": ride_json(&pr.output, &ri),
            "psd_convention": "one-sided, per Hz; SI units",
            "f_hz": r.psd.f_hz, "input_psd": r.psd.input, "displacement_psd": r.psd.displacement, "velocity_psd": r.psd.velocity(), "acceleration_psd": r.psd.acceleration(),
            "irregularities": pr.excitation.processes().iter().map(|(c, s)| json!({"channel": c.key(), "psd": s.name(), "inputs": pr.geometry.of_channel(*c).len()})).collect::<Vec<_>>(),
            "outputs": pr.outputs.iter().zip(&all).map(|(o, r)| Ok(json!({"output": o.name, "output_unit": o.unit(), "output_direction": o.direction.key(),
                "rms": {"displacement": r.rms.displacement, "velocity": r.rms.velocity, "acceleration": r.rms.acceleration},
                "ride": ride_json(o, &ride(o, r)?)}))).collect::<anyhow::Result<Vec<_>>>()?,
        });
        println!("{}", serde_json::to_string_pretty(&out)?);
        return Ok(());
    }
    println!("{}", pr.header());
    println!("speed {:.1} km/h ({:.3} m/s); receptances: {:?}; grid {} points ({} base, refined near {} lightly damped modes)", v * 3.6, v, r.method, r.psd.f_hz.len(), pr.grid.points, r.modes.iter().filter(|m| m.1 < 0.5 && m.0 > 0.0).count());
    let (du, df, au) = unit_words(&pr.output);
    // An angular acceleration [rad/s^2] has no g equivalent.
    let in_g = if pr.output.rotation { String::new() } else { format!(" ({:.4e} g)", r.rms.acceleration / G) };
    println!(
        "RMS over {}-{} Hz: displacement {:.4} {du}, velocity {:.4e} {}/s, acceleration {:.4e} {au}{in_g}",
        r.rms.band_hz.0,
        r.rms.band_hz.1,
        r.rms.displacement * df,
        r.rms.velocity,
        pr.output.unit(),
        r.rms.acceleration,
    );
    println!("{}", ride_text(&pr.output, &ri));
    for (o, r) in pr.outputs.iter().zip(&all).skip(1) {
        let (du, df, au) = unit_words(o);
        println!(
            "output {} = {} [{}]: RMS displacement {:.4} {du}, acceleration {:.4e} {au}",
            o.name,
            o.description,
            o.unit(),
            r.rms.displacement * df,
            r.rms.acceleration
        );
        println!("  {}", ride_text(o, &ride(o, r)?));
    }
    Ok(())
}

pub(crate) fn write_psd_plots(path: &Path, pr: &Prepared, r: &SpeedResponse, png: bool) -> anyhow::Result<()> {
    let stem = path.with_extension("");
    let stem = stem.to_string_lossy();
    if let Some(dir) = path.parent() {
        if !dir.as_os_str().is_empty() {
            std::fs::create_dir_all(dir).with_context(|| format!("cannot create '{}'", dir.display()))?;
        }
    }
    let f = &r.psd.f_hz;
    let title = format!(
        "{} at {} km/h, {} ({})",
        pr.output.name,
        csv::display(r.speed_m_s * 3.6),
        pr.input,
        pr.spectrum.name()
    );
    let d: Vec<(f64, f64)> = f.iter().copied().zip(r.psd.displacement.iter().copied()).collect();
    // In g^2/Hz for a translation; an angular acceleration stays in SI.
    let scale = if pr.output.rotation { 1.0 } else { 1.0 / (G * G) };
    let a: Vec<(f64, f64)> = f.iter().copied().zip(r.psd.acceleration().into_iter().map(|x| x * scale)).collect();
    let u = pr.output.unit();
    Plot::new(format!("displacement PSD, {title}"), "frequency f [Hz]", format!("S_x [{u}^2/Hz]"))
        .log_x()
        .log_y()
        .with(Series::line(pr.formula.name(), d))
        .write(Path::new(&format!("{stem}_displacement.svg")), png)?;
    Plot::new(
        format!("acceleration PSD, {title}"),
        "frequency f [Hz]",
        if pr.output.rotation { "S_a [(rad/s^2)^2/Hz]" } else { "S_a [g^2/Hz]" },
    )
    .log_x()
    .log_y()
    .with(Series::line(pr.formula.name(), a))
    .write(Path::new(&format!("{stem}_acceleration.svg")), png)?;
    Ok(())
}

// ---------------------------------------------------------------- rail sweep
