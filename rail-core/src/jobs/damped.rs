//! `rail damped`: every damped mode of a model at one speed.

use super::{c64s, finish, About, JobError, C64};
use crate::assemble::Assembler;
use crate::model::Model;
use crate::stability::{self, StabilityCriterion};
use serde::Serialize;

/// One eigenvalue of A(v) with Im >= 0 and its displacement shape.
#[derive(Clone, Debug, Serialize)]
pub struct DampedMode {
    /// `lambda = sigma + i omega` [1/s].
    pub eigenvalue: C64,
    /// `omega / 2 pi` [Hz].
    pub frequency_hz: f64,
    /// `-sigma / |lambda|` [-]; negative when unstable.
    pub damping_ratio: f64,
    /// Dominant DOFs by kinetic-energy share.
    pub label: String,
    /// Undamped to round-off or rigid-body (the stability criterion's test).
    pub neutral: bool,
    /// Displacement part of the right eigenvector (unit 2-norm, largest entry real positive).
    pub shape: Vec<C64>,
}

impl DampedMode {
    /// The mode of the stability module, with its shape.
    pub fn of(m: &stability::Mode) -> DampedMode {
        DampedMode {
            eigenvalue: C64(m.eigenvalue),
            frequency_hz: m.frequency_hz,
            damping_ratio: m.damping_ratio,
            label: m.label.clone(),
            neutral: m.neutral,
            shape: c64s(m.shape.iter().copied()),
        }
    }
}

/// A damped mode without its shape (tables over many speeds stay small).
#[derive(Clone, Debug, Serialize)]
pub struct ModeSummary {
    /// `lambda` [1/s].
    pub eigenvalue: C64,
    /// [Hz].
    pub frequency_hz: f64,
    /// [-].
    pub damping_ratio: f64,
    /// Dominant DOFs.
    pub label: String,
    /// Neutral (not counted by the stability criterion).
    pub neutral: bool,
}

impl ModeSummary {
    /// The mode without its shape.
    pub fn of(m: &stability::Mode) -> ModeSummary {
        ModeSummary {
            eigenvalue: C64(m.eigenvalue),
            frequency_hz: m.frequency_hz,
            damping_ratio: m.damping_ratio,
            label: m.label.clone(),
            neutral: m.neutral,
        }
    }
}

/// The result of `rail damped`.
#[derive(Clone, Debug, Serialize)]
pub struct Damped {
    /// Model, provenance, notes, warnings.
    #[serde(flatten)]
    pub about: About,
    /// DOF names (the entries of each shape).
    pub dofs: Vec<String>,
    /// Speed [m/s].
    pub speed_m_s: f64,
    /// Whether the model has creep terms (without, the modes do not depend on v).
    pub creep: bool,
    /// Some non-neutral mode grows.
    pub unstable: bool,
    /// Largest relative eigenvector residual.
    pub max_relative_residual: f64,
    /// The modes with Im >= 0, least damped first.
    pub modes: Vec<DampedMode>,
}

/// Every damped mode at speed `v` [m/s].
pub fn run(asm: &Assembler, p: &[f64], v: f64) -> Result<Damped, JobError> {
    Model::check_speed(v)?;
    let crit = StabilityCriterion::default();
    let (pt, e, _) = stability::modes_at(asm, p, v, &crit).map_err(|e| super::stability::explain(asm, p, e))?;
    let model = &asm.model;
    finish(
        "damped",
        Damped {
            about: About::linear(asm).from_(
                "eigenvalues: balanced Hessenberg-QR of A(v) = [0 I; -M^-1 K(v) -M^-1 C(v)], back-substituted \
                 eigenvectors (rail_core::stability::modes_at)",
            ),
            dofs: model.dof_names(),
            speed_m_s: v,
            creep: model.has_creep(),
            unstable: pt.unstable(),
            max_relative_residual: e.residuals.iter().copied().fold(0.0, f64::max),
            modes: pt.modes.iter().map(DampedMode::of).collect(),
        },
    )
}
