//! `rail hunting`: the nonlinear critical speed by the ramp method and its
//! bifurcation diagram, beside the linear critical speed
//! ([`crate::simulate::job::hunting`]).

use super::simulate::Contact;
use super::{finish, About, JobError};
use crate::assemble::Assembler;
use crate::simulate::job::{self, HuntingJob};
use crate::simulate::nonlinear::RampSpec;
use serde::Serialize;

/// What `rail hunting` computes.
#[derive(Clone, Debug)]
pub struct Request {
    /// The ramp.
    pub ramp: RampSpec,
    /// The contact options.
    pub contact: Contact,
    /// Grid step of the linear critical-speed sweep [m/s].
    pub linear_step_m_s: f64,
}

/// One point of the bifurcation diagram.
#[derive(Clone, Debug, Serialize)]
pub struct RampPoint {
    /// Time [s].
    pub t_s: f64,
    /// Speed [m/s].
    pub speed_m_s: f64,
    /// Limit-cycle amplitude, max |y| of the wheelsets over the window [m].
    pub amplitude_m: f64,
    /// Largest creep force over its saturation, mu N [-].
    pub max_creep_ratio: f64,
    /// A flange in contact.
    pub flange_contact: bool,
}

/// The result of `rail hunting`.
#[derive(Clone, Debug, Serialize)]
pub struct Hunting {
    /// Model, provenance, notes, warnings.
    #[serde(flatten)]
    pub about: About,
    /// Ramp start speed [m/s].
    pub from_m_s: f64,
    /// Ramp end speed [m/s].
    pub to_m_s: f64,
    /// Speed lost per second [m/s^2].
    pub deceleration_m_s2: f64,
    /// Friction coefficient.
    pub mu: f64,
    /// Contact half-distance [m].
    pub contact_half_distance_m: f64,
    /// Normal load per wheel [N].
    pub normal_load_n: f64,
    /// Flange clearance [m], if a flange is modelled.
    pub flange_clearance_m: Option<f64>,
    /// Flange stiffness [N/m].
    pub flange_stiffness_n_m: Option<f64>,
    /// The limit cycle is dead below this fraction of the peak amplitude.
    pub threshold_fraction: f64,
    /// The linear critical speed over the ramp's range [m/s].
    pub linear_critical_speed_m_s: Option<f64>,
    /// The nonlinear critical speed [m/s].
    pub nonlinear_critical_speed_m_s: Option<f64>,
    /// The largest amplitude on the ramp [m].
    pub peak_amplitude_m: f64,
    /// Accepted steps.
    pub steps: usize,
    /// Rejected steps.
    pub rejected: usize,
    /// LU factorizations.
    pub lu: usize,
    /// Wall time of the ramp [s].
    pub seconds: f64,
    /// The bifurcation diagram.
    pub points: Vec<RampPoint>,
}

/// The ramp and the linear critical speed beside it.
pub fn run(asm: &Assembler, p: &[f64], req: &Request) -> Result<Hunting, JobError> {
    let run = req.contact.run(asm, p, 5e-3)?;
    let r = job::hunting(&HuntingJob { asm, params: p, run, ramp: req.ramp, linear_step_m_s: req.linear_step_m_s })?;
    let o = &run.options;
    finish(
        "hunting",
        Hunting {
            about: About::full_characteristics(asm)
                .linear_contact_of(&asm.model)
                .from_(
                    "ramp method: speed decreasing at a constant rate from an unstable start, amplitude over a window",
                )
                .from_("linear critical speed: rail_core::stability::root_locus between the ramp's end speeds"),
            from_m_s: req.ramp.v_start,
            to_m_s: req.ramp.v_end,
            deceleration_m_s2: req.ramp.deceleration,
            mu: o.mu,
            contact_half_distance_m: o.contact_half_distance_m,
            normal_load_n: o.normal_load_n,
            flange_clearance_m: o.flange.map(|f| f.clearance_m),
            flange_stiffness_n_m: o.flange.map(|f| f.stiffness_n_per_m),
            threshold_fraction: req.ramp.threshold_fraction,
            linear_critical_speed_m_s: r.linear_critical_m_s,
            nonlinear_critical_speed_m_s: r.ramp.critical_speed_m_s,
            peak_amplitude_m: r.ramp.peak_amplitude_m,
            steps: r.ramp.stats.steps,
            rejected: r.ramp.stats.rejected,
            lu: r.ramp.stats.lu,
            seconds: r.seconds,
            points: r
                .ramp
                .points
                .iter()
                .map(|q| RampPoint {
                    t_s: q.t,
                    speed_m_s: q.speed_m_s,
                    amplitude_m: q.amplitude_m,
                    max_creep_ratio: q.max_creep_ratio,
                    flange_contact: q.flange_contact,
                })
                .collect(),
        },
    )
}
