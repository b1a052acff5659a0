//! `rail response`: random response PSDs and RMS at one speed (seed paper
//! eqs 8-10), and the response problem that `sweep`, `study` and
//! `analyze` share ([`Problem`]): one parser of the options for the CLI and
//! Python alike.

use super::{finish, About, JobError};
use crate::assemble::Assembler;
use crate::comfort::{self, RideAxis};
use crate::response::{self, Formula, GridSpec, InputGeometry, Method, Output, Spacing, SpeedResponse, G};
use crate::track::TrackSpectrum;
use serde::Serialize;

/// The paper's Indian track spectra (Iyengar & Jaiswal) are not available;
/// the analysis defaults to FRA class 5, a named standard spectrum.
pub const DEFAULT_ALIGNMENT_PSD: &str = "fra5-alignment";
/// The gauge spectrum of the same class.
pub const DEFAULT_GAUGE_PSD: &str = "fra5-gauge";

/// The options of a response computation as a user gives them.
#[derive(Clone, Debug)]
pub struct Request {
    /// Track spectrum: a name or a CSV path; `None`: FRA class 5 of `input`.
    pub psd: Option<String>,
    /// `alignment` or `gauge` (both enter through the lateral input u).
    pub input: String,
    /// Output spec; `None`: the model's default output.
    pub output: Option<String>,
    /// `exact` or `paper` (eq 9).
    pub formula: String,
    /// Lowest frequency [Hz].
    pub f_min_hz: f64,
    /// Highest frequency [Hz].
    pub f_max_hz: f64,
    /// Base grid points.
    pub points: usize,
    /// `log` or `linear`.
    pub spacing: String,
    /// Refinement density near lightly damped modes (0 = off).
    pub refine: f64,
    /// `modal` or `dense` receptances.
    pub method: String,
}

impl Default for Request {
    fn default() -> Request {
        Request {
            psd: None,
            input: "alignment".into(),
            output: None,
            formula: "exact".into(),
            f_min_hz: 0.1,
            f_max_hz: 50.0,
            points: 2000,
            spacing: "log".into(),
            refine: 1.0,
            method: "modal".into(),
        }
    }
}

/// A built-in spectrum name or a CSV file path.
pub fn load_psd(spec: &str) -> Result<TrackSpectrum, JobError> {
    let csv = std::path::Path::new(spec).exists() || spec.to_ascii_lowercase().ends_with(".csv");
    TrackSpectrum::load(spec).map_err(|x| {
        if csv {
            super::analysis(x)
        } else {
            JobError::Spec(format!("{x} (or a CSV file path; see docs/track-spectra.md)"))
        }
    })
}

/// Whether a spectrum's constants were checked, in words.
pub fn verified_note(s: &TrackSpectrum) -> &'static str {
    if s.constants_verified() {
        "constants verified against a cited source"
    } else {
        "constants UNVERIFIED (see docs/track-spectra.md)"
    }
}

/// A response problem over a model: everything but the speed, validated.
#[derive(Clone, Debug)]
pub struct Problem {
    /// The spectrum.
    pub spectrum: TrackSpectrum,
    /// `alignment` or `gauge`.
    pub input: &'static str,
    /// The output.
    pub output: Output,
    /// Input positions and lags.
    pub geometry: InputGeometry,
    /// Frequency grid.
    pub grid: GridSpec,
    /// Exact or the paper's combination.
    pub formula: Formula,
    /// Modal or dense receptances.
    pub method: Method,
}

impl Problem {
    /// Parses and checks `req` against the model at parameters `p`.
    pub fn new(asm: &Assembler, p: &[f64], req: &Request) -> Result<Problem, JobError> {
        let input = match req.input.trim().to_ascii_lowercase().as_str() {
            "alignment" => "alignment",
            "gauge" => "gauge",
            other => return Err(JobError::Spec(format!("--input '{other}': expected alignment or gauge"))),
        };
        let spacing = match req.spacing.trim().to_ascii_lowercase().as_str() {
            "log" => Spacing::Log,
            "linear" | "lin" => Spacing::Linear,
            other => return Err(JobError::Spec(format!("--spacing '{other}': expected log or linear"))),
        };
        let method = match req.method.trim().to_ascii_lowercase().as_str() {
            "modal" => Method::Modal,
            "dense" => Method::Dense,
            other => return Err(JobError::Spec(format!("method '{other}': expected modal or dense"))),
        };
        let formula = Formula::parse(&req.formula).map_err(|x| JobError::Spec(format!("--formula: {x}")))?;
        let grid =
            GridSpec { start_hz: req.f_min_hz, stop_hz: req.f_max_hz, points: req.points, spacing, refine: req.refine };
        grid.base()?;
        let name = req
            .psd
            .clone()
            .unwrap_or_else(|| if input == "gauge" { DEFAULT_GAUGE_PSD } else { DEFAULT_ALIGNMENT_PSD }.to_string());
        Ok(Problem {
            spectrum: load_psd(&name)?,
            input,
            output: Output::resolve(&asm.model, p, req.output.as_deref())?,
            geometry: InputGeometry::from_model(&asm.model, p)?,
            grid,
            formula,
            method,
        })
    }

    /// The library's view of the problem.
    pub fn setup<'a>(&'a self, asm: &'a Assembler, p: &'a [f64]) -> response::ModelSetup<'a> {
        response::ModelSetup {
            asm,
            params: p,
            geometry: &self.geometry,
            output: &self.output,
            spectrum: &self.spectrum,
            grid: self.grid,
            formula: self.formula,
            method: self.method,
        }
    }

    /// The response at speed `v` [m/s].
    pub fn at(&self, asm: &Assembler, p: &[f64], v: f64) -> Result<SpeedResponse, response::ResponseError> {
        response::analyze_model(&self.setup(asm, p), v)
    }

    /// The EN 12299 weighting of the output's axis (`Wd`, `Wb`), none for an angle.
    pub fn weighting(&self) -> Option<&'static str> {
        RideAxis::of(self.output.direction).ok().map(|a| a.weighting().name)
    }
}

/// Ride indices of a response along its output's axis: EN 12299 weighted
/// RMS and Sperling Wz; for an angular output none, with the reason.
#[derive(Clone, Debug, Default, Serialize)]
pub struct Ride {
    /// `lateral`, `vertical` or `longitudinal`; `None` for an angle.
    pub ride_axis: Option<String>,
    /// `Wd` or `Wb`.
    pub weighting: Option<String>,
    /// Weighted RMS acceleration [m/s^2].
    pub a_w_m_s2: Option<f64>,
    /// Sperling Wz; `None` along x (no factor) or for an angle.
    pub sperling_wz: Option<f64>,
    /// Why an index is missing.
    pub ride_note: Option<String>,
}

/// The ride indices of `r` along `o`'s axis; an error rather than a NaN index.
pub fn ride(o: &Output, r: &SpeedResponse) -> Result<Ride, JobError> {
    let axis = match RideAxis::of(o.direction) {
        Ok(a) => a,
        Err(why) => return Ok(Ride { ride_note: Some(why), ..Ride::default() }),
    };
    let ri = comfort::ride_indices(axis, &r.psd.f_hz, &r.psd.acceleration());
    if !(ri.a_w.is_finite() && ri.wz.is_none_or(f64::is_finite)) {
        return Err(JobError::Spec(format!(
            "the ride indices at {:.3} m/s are not finite (a_w = {}, Wz = {:?}): narrow the frequency band",
            r.speed_m_s, ri.a_w, ri.wz
        )));
    }
    Ok(Ride {
        ride_axis: Some(axis.word().into()),
        weighting: Some(ri.weighting.into()),
        a_w_m_s2: Some(ri.a_w),
        sperling_wz: ri.wz,
        ride_note: axis.sperling_factor().err(),
    })
}

/// The result of `rail response`.
#[derive(Clone, Debug, Serialize)]
pub struct Response {
    /// Model, provenance, notes, warnings.
    #[serde(flatten)]
    pub about: About,
    /// Speed [m/s].
    pub speed_m_s: f64,
    /// The output's name.
    pub output: String,
    /// Its unit (m or rad).
    pub output_unit: String,
    /// What it is.
    pub output_description: String,
    /// Its direction (`y`, `z`, `yaw`, ...).
    pub output_direction: String,
    /// An angular output.
    pub rotation: bool,
    /// `alignment` or `gauge`.
    pub input: String,
    /// The spectrum's name.
    pub psd: String,
    /// What it describes.
    pub psd_description: String,
    /// Whether its constants were checked against the source.
    pub psd_constants_verified: bool,
    /// `exact` or `paper`.
    pub formula: String,
    /// The receptance route actually used.
    pub method: String,
    /// The leading input.
    pub leading_input: String,
    /// Every input.
    pub inputs: Vec<String>,
    /// Each input's position x [m] (x = direction of travel).
    pub input_x_m: Vec<f64>,
    /// Each input's distance behind the leader [m].
    pub distance_behind_leader_m: Vec<f64>,
    /// Each input's time lag [s].
    pub lags_s: Vec<f64>,
    /// The band integrated [Hz].
    pub band_hz: [f64; 2],
    /// Base grid points asked for.
    pub base_points: usize,
    /// Lightly damped modes (zeta < 0.5) the grid was refined near.
    pub refined_modes: usize,
    /// RMS displacement [m or rad].
    pub rms_displacement: f64,
    /// RMS velocity [m/s or rad/s].
    pub rms_velocity: f64,
    /// RMS acceleration [m/s^2 or rad/s^2].
    pub rms_acceleration: f64,
    /// RMS acceleration [g]; `None` for an angle.
    pub rms_acceleration_g: Option<f64>,
    /// Ride indices.
    #[serde(flatten)]
    pub ride: Ride,
    /// The PSD convention.
    pub psd_convention: String,
    /// Grid frequencies [Hz].
    pub f_hz: Vec<f64>,
    /// Input PSD [m^2/Hz].
    pub input_psd: Vec<f64>,
    /// `S_x / S_u`.
    pub gain: Vec<f64>,
    /// [unit^2/Hz].
    pub displacement_psd: Vec<f64>,
    /// [(unit/s)^2/Hz].
    pub velocity_psd: Vec<f64>,
    /// [(unit/s^2)^2/Hz].
    pub acceleration_psd: Vec<f64>,
}

/// The response of `problem` at `v` [m/s].
pub fn run(asm: &Assembler, p: &[f64], problem: &Problem, v: f64) -> Result<Response, JobError> {
    if !(v.is_finite() && v > 0.0) {
        return Err(JobError::Spec(format!("speed {v} m/s: the speed must be > 0")));
    }
    let r = problem.at(asm, p, v)?;
    of(asm, problem, &r)
}

/// The result of a response already computed.
pub fn of(asm: &Assembler, problem: &Problem, r: &SpeedResponse) -> Result<Response, JobError> {
    let (o, g, s) = (&problem.output, &problem.geometry, &problem.spectrum);
    let about = About::linear(asm)
        .from_(
            "PSDs: seed paper eqs (8)-(10), S_out = sum_ij alpha_i conj(alpha_j) S_u e^{-i w (tau_i - tau_j)} (exact) \
             or eq (9); receptances by modal superposition (rail_core::response)",
        )
        .from_(format!("track: '{}' ({}), {}", s.name(), s.description(), verified_note(s)));
    let about = if problem.input == "gauge" {
        about.note("gauge: the paper's assumption, the gauge spectrum fed into the same lateral input u as alignment")
    } else {
        about
    };
    finish(
        "response",
        Response {
            about,
            speed_m_s: r.speed_m_s,
            output: o.name.clone(),
            output_unit: o.unit().into(),
            output_description: o.description.clone(),
            output_direction: o.direction.key().into(),
            rotation: o.rotation,
            input: problem.input.into(),
            psd: s.name().into(),
            psd_description: s.description().into(),
            psd_constants_verified: s.constants_verified(),
            formula: problem.formula.name().into(),
            method: format!("{:?}", r.method).to_lowercase(),
            leading_input: g.names[g.lead].clone(),
            inputs: g.names.clone(),
            input_x_m: g.x.clone(),
            distance_behind_leader_m: g.behind.clone(),
            lags_s: r.lags_s.clone(),
            band_hz: [r.rms.band_hz.0, r.rms.band_hz.1],
            base_points: problem.grid.points,
            refined_modes: r.modes.iter().filter(|m| m.1 < 0.5 && m.0 > 0.0).count(),
            rms_displacement: r.rms.displacement,
            rms_velocity: r.rms.velocity,
            rms_acceleration: r.rms.acceleration,
            rms_acceleration_g: (!o.rotation).then(|| r.rms.acceleration / G),
            ride: ride(o, r)?,
            psd_convention: "one-sided, per Hz; SI units".into(),
            f_hz: r.psd.f_hz.clone(),
            input_psd: r.psd.input.clone(),
            gain: r.psd.gain.clone(),
            displacement_psd: r.psd.displacement.clone(),
            velocity_psd: r.psd.velocity(),
            acceleration_psd: r.psd.acceleration(),
        },
    )
}
