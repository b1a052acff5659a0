//! `rail sweep`: RMS response and ride indices versus speed. The speed
//! loop, the ride indices and the unstable speeds live here, for the CLI,
//! `rail analyze` and Python alike.

use super::response::{ride, verified_note, Problem};
use super::{finish, About, JobError};
use crate::assemble::Assembler;
use crate::response::ResponseError;
use serde::Serialize;

/// The result of `rail sweep`: one entry per speed in every column.
#[derive(Clone, Debug, Serialize)]
pub struct Sweep {
    /// Model, provenance, notes, warnings.
    #[serde(flatten)]
    pub about: About,
    /// The output's name.
    pub output: String,
    /// Its unit (m or rad).
    pub output_unit: String,
    /// Its direction.
    pub output_direction: String,
    /// An angular output.
    pub rotation: bool,
    /// EN 12299 weighting of its axis; `None` for an angle.
    pub weighting: Option<String>,
    /// `alignment` or `gauge`.
    pub input: String,
    /// The spectrum's name.
    pub psd: String,
    /// Whether its constants were checked against the source.
    pub psd_constants_verified: bool,
    /// `exact` or `paper`.
    pub formula: String,
    /// The frequency band [Hz].
    pub band_hz: [f64; 2],
    /// Speeds [m/s], as given.
    pub speeds_m_s: Vec<f64>,
    /// Whether a stationary response exists (the vehicle does not hunt).
    pub stable: Vec<bool>,
    /// RMS displacement [m or rad]; `None` where unstable.
    pub rms_displacement: Vec<Option<f64>>,
    /// RMS velocity.
    pub rms_velocity: Vec<Option<f64>>,
    /// RMS acceleration.
    pub rms_acceleration: Vec<Option<f64>>,
    /// EN 12299 weighted RMS acceleration [m/s^2]; `None` where unstable or undefined.
    pub a_w_m_s2: Vec<Option<f64>>,
    /// Sperling Wz; `None` where unstable or undefined.
    pub sperling_wz: Vec<Option<f64>>,
    /// Why a speed has no response (empty where it has one).
    pub message: Vec<String>,
}

/// The sweep of `problem` over `speeds` [m/s]; `progress` after each speed.
/// A speed where the vehicle hunts has no response (its reason in
/// `message`); any other failure ends the sweep.
pub fn run(
    asm: &Assembler,
    p: &[f64],
    problem: &Problem,
    speeds: &[f64],
    progress: &dyn Fn(),
) -> Result<Sweep, JobError> {
    let o = &problem.output;
    let s = &problem.spectrum;
    let mut out = Sweep {
        about: About::linear(asm)
            .from_("RMS: integral of the one-sided response PSD over the band (rail_core::response)")
            .from_(format!("track: '{}' ({}), {}", s.name(), s.description(), verified_note(s))),
        output: o.name.clone(),
        output_unit: o.unit().into(),
        output_direction: o.direction.key().into(),
        rotation: o.rotation,
        weighting: problem.weighting().map(str::to_string),
        input: problem.input.into(),
        psd: s.name().into(),
        psd_constants_verified: s.constants_verified(),
        formula: problem.formula.name().into(),
        band_hz: [problem.grid.start_hz, problem.grid.stop_hz],
        speeds_m_s: Vec::new(),
        stable: Vec::new(),
        rms_displacement: Vec::new(),
        rms_velocity: Vec::new(),
        rms_acceleration: Vec::new(),
        a_w_m_s2: Vec::new(),
        sperling_wz: Vec::new(),
        message: Vec::new(),
    };
    for &v in speeds {
        if !(v > 0.0) {
            return Err(JobError::Spec(format!("speed {v} m/s: speeds must be > 0")));
        }
        out.speeds_m_s.push(v);
        match problem.at(asm, p, v) {
            Ok(r) => {
                let ri = ride(o, &r)?;
                out.stable.push(true);
                out.rms_displacement.push(Some(r.rms.displacement));
                out.rms_velocity.push(Some(r.rms.velocity));
                out.rms_acceleration.push(Some(r.rms.acceleration));
                out.a_w_m_s2.push(ri.a_w_m_s2);
                out.sperling_wz.push(ri.sperling_wz);
                out.message.push(String::new());
            }
            Err(x @ ResponseError::Unstable { .. }) => {
                out.stable.push(false);
                for col in [&mut out.rms_displacement, &mut out.rms_velocity, &mut out.rms_acceleration] {
                    col.push(None);
                }
                out.a_w_m_s2.push(None);
                out.sperling_wz.push(None);
                out.message.push(x.to_string());
            }
            Err(x) => return Err(x.into()),
        }
        progress();
    }
    finish("sweep", out)
}
