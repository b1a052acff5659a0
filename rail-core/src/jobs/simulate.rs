//! `rail simulate`: a model on a synthesized track in the time domain
//! ([`crate::simulate::job::simulate`]), linear or with the nonlinear
//! wheel-rail contact. The result holds the histories; the CSV and the
//! plots are views of it (`crate::report::figures`, `crate::report::csv`).

use super::{finish, About, JobError};
use crate::assemble::Assembler;
use crate::inputs::synthesis::Amplitudes;
use crate::response::System;
use crate::simulate::job::{self, resolve_value, NonlinearRun, SimulateJob};
use crate::simulate::nonlinear::{Flange, NonlinearOptions, Rosenbrock23};
use crate::simulate::{SimulationError, Start};
use crate::units::Dimension;
use nalgebra::allocator::Allocator;
use nalgebra::{DefaultAllocator, Dim};
use serde::Serialize;

/// A contact option: a number in SI, or a string read by
/// [`resolve_value`] (a parameter name, or a number with a unit).
#[derive(Clone, Debug, PartialEq)]
pub enum Value {
    /// SI.
    Si(f64),
    /// A parameter name or a quantity with a unit (`63.8kN`).
    Text(String),
}

impl Value {
    fn resolve(&self, asm: &Assembler, p: &[f64], what: &str, want: Dimension) -> Result<f64, JobError> {
        match self {
            Value::Si(x) => Ok(*x),
            Value::Text(s) => Ok(resolve_value(&asm.model, p, s, what, want)?),
        }
    }
}

/// The nonlinear contact's options as a user gives them (`rail simulate
/// --nonlinear`, `rail hunting`, `Model.simulate(nonlinear=True)`).
#[derive(Clone, Debug)]
pub struct Contact {
    /// Friction coefficient (required: it depends on the rail condition).
    pub mu: Option<f64>,
    /// Lever of the longitudinal creep forces (default parameter `l_0`).
    pub contact_half_distance: Value,
    /// Normal load per wheel (default parameter `N_w`).
    pub normal_load: Value,
    /// Flangeway clearance [m].
    pub flange_clearance: Option<Value>,
    /// Flange stiffness [N/m].
    pub flange_stiffness: Option<Value>,
    /// Rosenbrock relative tolerance.
    pub rtol: f64,
    /// Absolute tolerance [m, rad].
    pub atol: f64,
}

impl Default for Contact {
    fn default() -> Contact {
        Contact {
            mu: None,
            contact_half_distance: Value::Text("l_0".into()),
            normal_load: Value::Text("N_w".into()),
            flange_clearance: None,
            flange_stiffness: None,
            rtol: 1e-4,
            atol: 1e-7,
        }
    }
}

impl Contact {
    /// The checked options, integrated with steps of at most `h_max` [s].
    pub fn run(&self, asm: &Assembler, p: &[f64], h_max: f64) -> Result<NonlinearRun, JobError> {
        let mu = self.mu.ok_or_else(|| {
            JobError::Spec("the nonlinear contact needs --mu (the friction coefficient, e.g. 0.3)".into())
        })?;
        let flange = match (&self.flange_clearance, &self.flange_stiffness) {
            (Some(c), Some(k)) => Some(Flange {
                clearance_m: c.resolve(asm, p, "--flange-clearance", Dimension::LENGTH)?,
                stiffness_n_per_m: k.resolve(asm, p, "--flange-stiffness", Dimension::STIFFNESS)?,
            }),
            (None, None) => None,
            _ => return Err(JobError::Spec("--flange-clearance and --flange-stiffness go together".into())),
        };
        let options = NonlinearOptions {
            mu,
            normal_load_n: self.normal_load.resolve(asm, p, "--normal-load", Dimension::FORCE)?,
            contact_half_distance_m: self.contact_half_distance.resolve(
                asm,
                p,
                "--contact-half-distance",
                Dimension::LENGTH,
            )?,
            flange,
        };
        options.validate()?;
        Ok(NonlinearRun { options, integrator: Rosenbrock23 { rtol: self.rtol, atol: self.atol, h_max } })
    }
}

/// What `rail simulate` computes (SI units).
#[derive(Clone, Debug)]
pub struct Request {
    /// Track spectrum name or CSV path.
    pub psd: String,
    /// Speed [m/s].
    pub speed_m_s: f64,
    /// Track length [m].
    pub length_m: f64,
    /// Seed of the synthesized track.
    pub seed: u64,
    /// `deterministic` or `rayleigh`.
    pub amplitudes: String,
    /// Output specs; empty: the model's default output.
    pub outputs: Vec<String>,
    /// Output and step rate [Hz].
    pub rate_hz: f64,
    /// Band of the irregularity [Hz].
    pub band_hz: (f64, f64),
    /// `periodic` or `rest`.
    pub start: String,
    /// `Some`: the nonlinear contact.
    pub nonlinear: Option<Contact>,
}

/// One track input's record at the samples.
#[derive(Clone, Debug, Serialize)]
pub struct InputRecord {
    /// Input name (`w1.u`).
    pub name: String,
    /// Lag behind the leading wheelset [s].
    pub lag_s: f64,
    /// Irregularity [m].
    pub u_m: Vec<f64>,
    /// Its rate [m/s].
    pub du_m_s: Vec<f64>,
}

/// One channel (an output's displacement, velocity or acceleration).
#[derive(Clone, Debug, Serialize)]
pub struct ChannelRecord {
    /// The output spec.
    pub output: String,
    /// `displacement`, `velocity` or `acceleration`.
    pub quantity: String,
    /// SI unit.
    pub unit: String,
    /// RMS over the record.
    pub rms: f64,
    /// Largest absolute value.
    pub peak: f64,
    /// The samples.
    pub values: Vec<f64>,
}

/// EN 12299 comfort of one translational output (at least one 5-s block).
#[derive(Clone, Debug, Serialize)]
pub struct Comfort {
    /// The output spec.
    pub output: String,
    /// `x`, `y` or `z`.
    pub axis: String,
    /// N_MV of this direction alone (`6 a_P95`).
    pub n_mv: f64,
    /// 95th percentile of the weighted 5-s RMS [m/s^2].
    pub a_p95_m_s2: f64,
    /// Number of 5-s blocks.
    pub blocks: usize,
    /// Sperling Wz (none along x).
    pub sperling_wz: Option<f64>,
}

/// Statistics of a nonlinear run.
#[derive(Clone, Debug, Serialize)]
pub struct Integration {
    /// Accepted steps.
    pub steps: usize,
    /// Rejected steps.
    pub rejected: usize,
    /// LU factorizations.
    pub lu: usize,
    /// Right-hand side evaluations.
    pub f_evals: usize,
    /// Wall time [s].
    pub seconds: f64,
}

/// The result of `rail simulate`.
#[derive(Clone, Debug, Serialize)]
pub struct Simulation {
    /// Model, provenance, notes, warnings.
    #[serde(flatten)]
    pub about: About,
    /// `linear (fixed, ...)`, `linear (dynamic)` or `nonlinear`.
    pub path: String,
    /// Speed [m/s].
    pub speed_m_s: f64,
    /// Time step [s].
    pub step_s: f64,
    /// `periodic steady state` or `rest`.
    pub start: String,
    /// The synthesized record's period [m].
    pub record_period_m: f64,
    /// Its RMS [m].
    pub record_rms_m: f64,
    /// The spectrum's band RMS [m].
    pub band_rms_m: f64,
    /// Sample times [s].
    pub t_s: Vec<f64>,
    /// The track inputs.
    pub inputs: Vec<InputRecord>,
    /// Three channels per output.
    pub channels: Vec<ChannelRecord>,
    /// Comfort per translational output.
    pub comfort: Vec<Comfort>,
    /// Integration statistics of a nonlinear run.
    pub nonlinear: Option<Integration>,
}

/// Runs the simulation on the matrices `system_at(v)` (the runtime
/// assembler, or a compiled-in model's) with state and input dimensions
/// `s`, `i` (`Const` for the fixed-size path); `path_name` names the path.
pub fn run<S: Dim, I: Dim>(
    asm: &Assembler,
    p: &[f64],
    req: &Request,
    system_at: &dyn Fn(f64) -> Result<System, SimulationError>,
    path_name: &'static str,
    s: S,
    i: I,
) -> Result<Simulation, JobError>
where
    DefaultAllocator: Allocator<S, S>,
{
    if req.nonlinear.is_some() && super::hunting::has_profiles(asm) {
        return Err(JobError::Spec(
            "this nonlinear run saturates the model's linear contact expressions, not the profiles its wheelsets \
             name; run the profile contact over a track (the whole-track run: rail simulate --nonlinear takes it, \
             on a straight track of --length without --track/--curve)"
                .into(),
        ));
    }
    if !(req.length_m.is_finite() && req.length_m > 0.0) {
        return Err(JobError::Spec(format!("--length {} m: expected a track length > 0", req.length_m)));
    }
    if !(req.rate_hz.is_finite() && req.rate_hz > 0.0) {
        return Err(JobError::Spec(format!("rate {} Hz: expected a finite rate > 0", req.rate_hz)));
    }
    let spectrum = super::response::load_psd(&req.psd)?;
    let amplitudes = Amplitudes::parse(&req.amplitudes).map_err(|e| JobError::Spec(format!("--amplitudes: {e}")))?;
    let start = match req.start.trim() {
        "periodic" => Start::Periodic,
        "rest" => Start::Rest,
        s => return Err(JobError::Spec(format!("--start '{s}': expected 'periodic' or 'rest'"))),
    };
    let nonlinear = req.nonlinear.as_ref().map(|c| c.run(asm, p, 1.0 / req.rate_hz)).transpose()?;
    let spec = SimulateJob {
        asm,
        params: p,
        system_at,
        spectrum: &spectrum,
        speed_m_s: req.speed_m_s,
        length_m: req.length_m,
        rate_hz: req.rate_hz,
        band_hz: req.band_hz,
        amplitudes,
        seed: req.seed,
        outputs: &req.outputs,
        start,
        nonlinear,
        path_name,
    };
    let r = job::simulate(&spec, s, i)?;
    // The histories move into the result (45,000 samples per channel and
    // input: a copy would be a tenth of a second's page faults).
    let mut h = r.history;
    let n = h.len();
    let about = match r.nonlinear_stats {
        None => About::linear(asm),
        Some(_) => About::full_characteristics(asm),
    }
    .linear_contact_of(&asm.model);
    let mut about = about
        .from_(format!(
            "track: '{}' synthesized ({} amplitudes, seed {}), {}",
            spectrum.name(),
            req.amplitudes,
            req.seed,
            super::response::verified_note(&spectrum)
        ))
        .from_(match &r.nonlinear_stats {
            None => "linear: exact discretization of the state equation (rail_core::simulate::linear)",
            Some(_) => "nonlinear: Rosenbrock (ROS2/3) with creep saturation (rail_core::simulate::nonlinear)",
        });
    if let Some(note) = h.note.take() {
        about = about.note(note);
    }
    let cut = |x: &mut Vec<f64>| {
        let mut x = std::mem::take(x);
        x.truncate(n);
        x
    };
    finish(
        "simulate",
        Simulation {
            about,
            path: r.path.clone(),
            speed_m_s: h.speed_m_s,
            step_s: h.step_s,
            start: match h.start {
                Start::Periodic => "periodic steady state",
                Start::Rest => "rest",
            }
            .into(),
            record_period_m: r.record_period_m,
            record_rms_m: r.record_rms_m,
            band_rms_m: r.band_rms_m,
            t_s: (0..n).map(|k| k as f64 * h.step_s).collect(),
            inputs: (0..h.inputs.names.len())
                .map(|k| InputRecord {
                    name: std::mem::take(&mut h.inputs.names[k]),
                    lag_s: h.inputs.lags_s[k],
                    u_m: cut(&mut h.inputs.u[k]),
                    du_m_s: cut(&mut h.inputs.du[k]),
                })
                .collect(),
            channels: r
                .channels
                .iter()
                .zip(h.data)
                .map(|(c, d)| ChannelRecord {
                    output: c.channel.output.clone(),
                    quantity: c.channel.quantity.name().into(),
                    unit: c.channel.unit.into(),
                    rms: c.rms,
                    peak: c.peak,
                    values: d,
                })
                .collect(),
            comfort: r
                .comfort
                .iter()
                .map(|c| Comfort {
                    output: c.output.clone(),
                    axis: c.axis.to_string(),
                    n_mv: c.n_mv,
                    a_p95_m_s2: c.p95,
                    blocks: c.blocks,
                    sperling_wz: c.wz,
                })
                .collect(),
            nonlinear: r.nonlinear_stats.map(|(st, seconds)| Integration {
                steps: st.steps,
                rejected: st.rejected,
                lu: st.lu,
                f_evals: st.f_evals,
                seconds,
            }),
        },
    )
}

/// The simulation on the runtime assembler (the dynamic stepping path).
pub fn run_dynamic(asm: &Assembler, p: &[f64], req: &Request) -> Result<Simulation, JobError> {
    let runtime = |v: f64| -> Result<System, SimulationError> { asm.system_at(p, v).map_err(SimulationError::from) };
    run(asm, p, req, &runtime, "dynamic", nalgebra::Dyn(asm.model.nstate()), nalgebra::Dyn(asm.model.ninput()))
}
