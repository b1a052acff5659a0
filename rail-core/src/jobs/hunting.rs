//! `rail hunting`: the nonlinear critical speed and the bifurcation
//! diagram, beside the linear critical speed: by the ramp method on the
//! model's linear contact with saturation ([`run`],
//! [`crate::simulate::job::hunting`]), or by constant-speed continuation
//! with the wheelsets' wheel-rail laws, profile contact tables included
//! ([`continuation`], [`crate::simulate::continuation`]).

use super::simulate::Contact;
use super::{finish, About, JobError};
use crate::analysis::curving::vehicle::{laws_of, Vehicle};
use crate::analysis::curving::{self, Conditions, Newton};
use crate::analysis::stability::StabilityCriterion;
use crate::analysis::wheelrail::linear::LinearFlange;
use crate::assemble::Assembler;
use crate::simulate::continuation::{Continuation, ContinuationSpec, Outcome};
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

/// Whether a wheelset of the model names profiles (its hunting analysis is
/// then the continuation on the contact tables).
pub fn has_profiles(asm: &Assembler) -> bool {
    asm.model.wheelsets.iter().any(|w| w.profiles.is_some())
}

/// The ramp and the linear critical speed beside it. Refused for a model
/// whose wheelsets name profiles: the ramp runs the model's linear contact
/// expressions, not the tables ([`continuation`] does).
pub fn run(asm: &Assembler, p: &[f64], req: &Request) -> Result<Hunting, JobError> {
    if has_profiles(asm) {
        return Err(JobError::Spec(
            "the ramp runs the model's linear contact expressions with creep saturation, not the profiles its \
             wheelsets name; use the continuation (rail hunting --method continuation, Model.hunting_continuation)"
                .into(),
        ));
    }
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

/// What `rail hunting --method continuation` computes.
#[derive(Clone, Debug)]
pub struct ContinuationRequest {
    /// The speeds, runs and thresholds.
    pub spec: ContinuationSpec,
    /// Friction of the wheel-rail laws (`None`: the profile default, or
    /// unsaturated linear creep for the linear element).
    pub mu: Option<f64>,
    /// A flange for the linear element (profiles bring their own).
    pub flange: Option<LinearFlange>,
}

/// The result of `rail hunting --method continuation`: the bifurcation
/// diagram on straight, ideal track (`simulate::continuation`) beside the
/// critical speeds of the linearisations.
#[derive(Clone, Debug, Serialize)]
pub struct HuntingContinuation {
    /// Model, provenance (the contact laws), notes, warnings.
    #[serde(flatten)]
    pub about: About,
    /// The wheel-rail law of each wheelset.
    pub contact: Vec<String>,
    /// Run length per speed [s] and the amplitude window [s].
    pub duration_s: f64,
    /// See `duration_s`.
    pub window_s: f64,
    /// Down-branch start disturbance [m], up-branch disturbance [m], dead amplitude [m].
    pub disturbance_m: f64,
    /// See `disturbance_m`.
    pub small_disturbance_m: f64,
    /// See `disturbance_m`.
    pub dead_amplitude_m: f64,
    /// The diagram.
    #[serde(flatten)]
    pub diagram: Continuation,
    /// The critical speed of the same wheel-rail laws linearised about the
    /// centred running on straight track, on the continuation's grid
    /// bisected to 0.01 km/h [m/s] (the Hopf point the up branch brackets).
    pub linearised_critical_speed_m_s: Option<f64>,
    /// The critical speed of the model's linear matrices (its
    /// `[[wheelset]]` numbers) on the same grid [m/s] (`rail stability`).
    pub linear_model_critical_speed_m_s: Option<f64>,
    /// Wall time of the continuation [s].
    pub seconds: f64,
}

/// The continuation's speed grid: `lo` to `hi` [m/s] in steps of about
/// `step` (the interval divided evenly), at most 200 steps.
pub fn speed_grid(lo: f64, hi: f64, step: f64) -> Result<Vec<f64>, JobError> {
    if !(lo.is_finite() && hi.is_finite() && lo > 0.0 && lo < hi && step > 0.0 && (hi - lo) / step <= 200.0) {
        return Err(JobError::Spec(format!(
            "speeds {lo} to {hi} m/s in steps of {step} m/s: expected 0 < lowest < highest and at most 200 steps"
        )));
    }
    let n = ((hi - lo) / step).round().max(1.0) as usize;
    Ok((0..=n).map(|k| lo + (hi - lo) * k as f64 / n as f64).collect())
}

/// The continuation and the linear critical speeds beside it.
pub fn continuation(asm: &Assembler, p: &[f64], req: &ContinuationRequest) -> Result<HuntingContinuation, JobError> {
    let model = &asm.model;
    let veh = Vehicle::new(asm, p, laws_of(model, p, req.mu, req.flange)?)?;
    let t0 = std::time::Instant::now();
    let diagram = crate::simulate::continuation::continuation(&veh, &req.spec)?;
    let seconds = t0.elapsed().as_secs_f64();
    let speeds = &req.spec.speeds_m_s;
    let crit = StabilityCriterion::default();
    let straight = Conditions::straight;
    let (_, lin) = curving::stability::critical_speed(model, &veh, &straight, speeds, &crit, &Newton::default())
        .map_err(|e| e.to_string())?;
    let lin_model = crate::stability::root_locus(asm, p, speeds, &crit, &mut |_, _| {})?.critical_speed();
    let contact: Vec<String> = veh.wheelsets.iter().map(|w| format!("{}: {}", w.name, w.law.name())).collect();
    let mut about = About::full_characteristics(asm)
        .from_("constant-speed continuation on straight, ideal track: runs at stepped speeds, each from the previous end state (simulate::continuation)")
        .from_("linearised critical speed: the same laws linearised about the centred running (curving::stability)");
    for c in &contact {
        about = about.from_(format!("contact {c}"));
    }
    about.notes.push(
        "a time integration finds only stable solutions: the unstable limit cycles between the nonlinear critical speed and the onset are not computed".into(),
    );
    if diagram.nonlinear_critical_m_s.is_none() {
        about.warnings.push(
            "no nonlinear critical speed: the down branch found no limit cycle that died inside the grid (start higher, or the grid's lowest speed still hunts)".into(),
        );
    }
    if diagram.down.iter().chain(&diagram.up).any(|q| q.outcome == Outcome::ContactLost) {
        about.warnings.push(
            "at some speeds a wheelset left its contact table (flange climb, or the profiles end): those runs stopped there (outcome contact_lost)".into(),
        );
    }
    let s = &req.spec;
    finish(
        "hunting --method continuation",
        HuntingContinuation {
            about,
            contact,
            duration_s: s.duration_s,
            window_s: s.window_s,
            disturbance_m: s.disturbance_m,
            small_disturbance_m: s.small_disturbance_m,
            dead_amplitude_m: s.dead_m,
            diagram,
            linearised_critical_speed_m_s: lin.map(|(v, _)| v),
            linear_model_critical_speed_m_s: lin_model,
            seconds,
        },
    )
}
