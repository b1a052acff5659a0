//! `rail-core`: assembly and solvers of `rail`, a toolkit for rail-vehicle
//! lateral dynamics, over the model language of [`rail_model`].
//!
//! Pipeline: a TOML model file is parsed and validated into a [`model::Model`]
//! (the IR); [`assemble::SymbolicSystem`] turns it into symbolic matrix
//! entries in the parameters and the speed `v`; [`assemble::Assembler`]
//! evaluates them at run time, and the compile-time generator turns the same
//! entries into Rust. Solvers work on the numeric matrices.
//!
//! The folders show the roles: [`linalg`] (decompositions, quadrature),
//! [`analysis`] (modes, receptances, response, stability, sensitivity),
//! [`inputs`] (track spectra, wheel/rail profiles and contact geometry), [`jobs`] (one
//! function and one result type per command), [`report`] (plots, comparisons, comfort).
//! Public paths stay flat: `rail_core::modal`, `rail_core::track`, ...
//!
//! ```
//! use rail_core::{assemble::Assembler, model::Model, modal};
//! let model = Model::from_str(rail_core::models::EMU17_PAPER, "emu17_paper.toml").unwrap();
//! let asm = Assembler::new(model).unwrap();
//! let p = asm.parameters(&[]).unwrap();
//! let mats = asm.evaluate(&p, None).unwrap();
//! let modes = modal::natural_modes(&mats.m, &mats.k_susp).unwrap();
//! assert_eq!(modes.len(), 17);
//! ```

// Lets generated code name `::rail_core` inside this crate's own tests.
extern crate self as rail_core;

pub mod analysis;
pub mod assemble;
pub mod inputs;
pub mod jobs;
pub mod linalg;
pub mod report;
pub mod system;

pub use analysis::{
    comfort, comfort_time, damped, frf, modal, output, response, sensitivity, simulate, stability, statespace, study,
    wheelrail,
};
pub use inputs::{synthesis, track};
pub use rail_model::{codegen, contact, files, model, models, symbolic, units};
pub use report::{compare, export, plot};

/// The example of docs/derive.md (the crate docs of `rail-derive`), run as
/// a doctest here, where the runtime crate exists.
#[cfg(doctest)]
#[doc = include_str!("../../docs/derive.md")]
pub struct DeriveDocExamples;

/// Re-exported so that generated code (and its users) name the same nalgebra.
pub use nalgebra;

/// Models for the unit tests of several modules.
#[cfg(test)]
pub(crate) mod test_models {
    use crate::assemble::Assembler;
    use crate::model::Model;

    /// A model from its text, its assembler and its default parameter values.
    pub fn load(text: &str, file: &str) -> (Assembler, Vec<f64>) {
        let model = Model::from_str(text, file).expect("model");
        let asm = Assembler::new(model).expect("asm");
        let p = asm.parameters(&[]).expect("params");
        (asm, p)
    }

    /// The seed paper's coach.
    pub fn coach() -> (Assembler, Vec<f64>) {
        load(crate::models::EMU17_PAPER, "emu17_paper.toml")
    }
}
