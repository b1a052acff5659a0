//! `rail frf`: one receptance over a frequency band at one speed.

use super::{c64s, finish, About, JobError, C64};
use crate::assemble::Assembler;
use crate::response::{GridSpec, Output, Spacing};
use serde::Serialize;

/// What `rail frf` computes.
#[derive(Clone, Debug)]
pub struct Request {
    /// Speed [m/s].
    pub speed_m_s: f64,
    /// Track input: its name (`w1.u`) or the body that carries it (`w1`).
    pub input: String,
    /// Output spec; `None`: the model's default output.
    pub output: Option<String>,
    /// The frequencies [Hz]: a log-spaced band (f_min, f_max, points) ...
    pub band_hz: (f64, f64, usize),
    /// ... or these frequencies, when given.
    pub frequencies_hz: Option<Vec<f64>>,
}

/// The result of `rail frf`.
#[derive(Clone, Debug, Serialize)]
pub struct Frf {
    /// Model, provenance, notes, warnings.
    #[serde(flatten)]
    pub about: About,
    /// Speed [m/s].
    pub speed_m_s: f64,
    /// The input's name.
    pub input: String,
    /// The output's name.
    pub output: String,
    /// The receptance's unit (output unit per m of input).
    pub unit: String,
    /// The convention of H.
    pub convention: String,
    /// Frequencies [Hz].
    pub f_hz: Vec<f64>,
    /// The complex receptance at each frequency.
    #[serde(rename = "H")]
    pub h: Vec<C64>,
    /// Frequency of the largest |H| [Hz].
    pub peak_hz: Option<f64>,
    /// The largest |H|.
    pub peak_magnitude: Option<f64>,
}

/// The receptance of the request.
pub fn run(asm: &Assembler, p: &[f64], req: &Request) -> Result<Frf, JobError> {
    let v = req.speed_m_s;
    if !(v.is_finite() && v > 0.0) {
        return Err(JobError::Spec(format!("speed {v} m/s: the speed must be finite and > 0")));
    }
    let model = &asm.model;
    let input =
        model.inputs.iter().position(|u| u.name == req.input || model.bodies[u.body].name == req.input).ok_or_else(
            || {
                let names: Vec<&str> = model.inputs.iter().map(|u| u.name.as_str()).collect();
                JobError::Spec(format!("--input '{}': the model's track inputs are {}", req.input, names.join(", ")))
            },
        )?;
    let output = Output::resolve(model, p, req.output.as_deref())?;
    let f = match &req.frequencies_hz {
        Some(f) => {
            if let Some(bad) = f.iter().find(|x| !(x.is_finite() && **x >= 0.0)) {
                return Err(JobError::Spec(format!("frequency {bad} Hz: expected finite frequencies >= 0")));
            }
            f.clone()
        }
        None => {
            let (start_hz, stop_hz, points) = req.band_hz;
            GridSpec { start_hz, stop_hz, points, spacing: Spacing::Log, refine: 0.0 }.base()?
        }
    };
    let sys = asm.system_at(p, v)?;
    let mut h = sys.receptance_curve(&output.dense(model.ndof()), input, &f)?;
    // An output relative to the track: its direct term (-1 for `w1.y - u` from w1.u).
    let d = output.dense_inputs(model.ninput())[input];
    for z in &mut h {
        *z += d;
    }
    let peak = h.iter().enumerate().max_by(|x, y| x.1.norm().total_cmp(&y.1.norm())).map(|(i, z)| (f[i], z.norm()));
    finish(
        "frf",
        Frf {
            about: About::linear(asm).from_("receptance: H = c^T (K - w^2 M + i w C)^-1 (B + i w B_rate) e_input"),
            speed_m_s: v,
            input: model.inputs[input].name.clone(),
            unit: format!("{}/m", output.unit()),
            output: output.name,
            convention: "q(t) = Re(H U e^{i w t}); H = c^T (K - w^2 M + i w C)^-1 (B + i w B_rate) e_input".into(),
            f_hz: f,
            h: c64s(h),
            peak_hz: peak.map(|p| p.0),
            peak_magnitude: peak.map(|p| p.1),
        },
    )
}
