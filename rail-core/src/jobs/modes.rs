//! `rail modes`: natural frequencies and mode shapes of (M, K_suspension).

use super::{finish, About, JobError};
use crate::assemble::Assembler;
use crate::modal;
use serde::Serialize;

/// One natural mode.
#[derive(Clone, Debug, Serialize)]
pub struct NaturalMode {
    /// Natural frequency [Hz]; `None` for a statically unstable mode.
    pub frequency_hz: Option<f64>,
    /// The eigenvalue omega^2 [rad^2/s^2] (negative: statically unstable).
    pub omega2_rad2_s2: f64,
    /// A rigid-body mode (omega^2 below [`modal::RIGID_TOLERANCE`] of the largest).
    pub rigid: bool,
    /// omega^2 < 0: a negative stiffness wins.
    pub statically_unstable: bool,
    /// `sqrt(-omega^2) / 2 pi` [Hz] of a statically unstable mode.
    pub imaginary_frequency_hz: Option<f64>,
    /// Dominant DOFs by kinetic-energy share.
    pub label: String,
    /// The published frequency paired with this one [Hz], if the model quotes any.
    pub reference_hz: Option<f64>,
    /// Mass-normalized shape, one entry per DOF (`Phi^T M Phi = I`).
    pub shape: Vec<f64>,
}

/// Published frequencies the model quotes (`[model.reference]`).
#[derive(Clone, Debug, Serialize)]
pub struct Reference {
    /// The published values [Hz].
    pub frequencies_hz: Vec<f64>,
    /// Where they are published.
    pub source: String,
    /// Published values with no computed counterpart [Hz].
    pub unpaired_hz: Vec<f64>,
}

/// The result of `rail modes`.
#[derive(Clone, Debug, Serialize)]
pub struct Modes {
    /// Model, provenance, notes, warnings.
    #[serde(flatten)]
    pub about: About,
    /// The model's description.
    pub description: Option<String>,
    /// DOF names in matrix order.
    pub dofs: Vec<String>,
    /// The modes, ascending in omega^2.
    pub modes: Vec<NaturalMode>,
    /// Number of rigid-body modes.
    pub rigid_count: usize,
    /// Number of statically unstable modes.
    pub statically_unstable_count: usize,
    /// `max ||K phi - w^2 M phi|| / (||K|| ||phi||)` over the modes.
    pub max_relative_residual: f64,
    /// The relative threshold of a rigid-body mode ([`modal::RIGID_TOLERANCE`]).
    pub rigid_tolerance: f64,
    /// Published frequencies and the pairing, if the model quotes them.
    pub reference: Option<Reference>,
}

/// The natural modes of the model at parameters `p`.
pub fn run(asm: &Assembler, p: &[f64]) -> Result<Modes, JobError> {
    let model = &asm.model;
    let mats = asm.evaluate(p, None)?;
    let lm = modal::labelled_modes(model, p, &mats.m, &mats.k_susp)?;
    let m = &lm.modes;
    let freqs = m.frequencies_hz();
    let pairing = model
        .reference
        .as_ref()
        .map(|r| (r, crate::compare::reference_partners(&freqs, &m.without_frequency(), &r.frequencies_hz)));
    let modes = (0..m.len())
        .map(|i| NaturalMode {
            frequency_hz: (!m.unstable[i]).then(|| m.frequency_hz(i)),
            omega2_rad2_s2: m.omega2[i],
            rigid: m.rigid[i],
            statically_unstable: m.unstable[i],
            imaginary_frequency_hz: m.imaginary_frequency_hz(i),
            label: lm.labels[i].clone(),
            reference_hz: pairing.as_ref().and_then(|(_, (p, _))| p[i]),
            shape: m.shapes.column(i).iter().copied().collect(),
        })
        .collect();
    let about = About::linear(asm).from_(
        "frequencies: generalized eigenproblem K_susp phi = omega^2 M phi (rail_core::modal::labelled_modes); \
         labels: DOFs holding most of the kinetic energy",
    );
    finish(
        "modes",
        Modes {
            about,
            description: model.description.clone(),
            dofs: model.dof_names(),
            modes,
            rigid_count: m.rigid_count(),
            statically_unstable_count: m.unstable_count(),
            max_relative_residual: modal::max_residual(&mats.m, &mats.k_susp, m),
            rigid_tolerance: modal::RIGID_TOLERANCE,
            reference: pairing.map(|(r, (_, unpaired))| Reference {
                frequencies_hz: r.frequencies_hz.clone(),
                source: r.source.clone(),
                unpaired_hz: unpaired,
            }),
        },
    )
}
