//! Analyses on the assembled matrices: natural and damped modes,
//! receptances, random response, stability, sensitivities, the
//! state-space form, the time-domain simulation and the wheel-rail force
//! law of the nonlinear analyses.

pub mod curving;
pub mod damped;
pub mod frf;
pub mod modal;
pub mod output;
pub mod response;
pub mod sensitivity;
pub mod simulate;
pub mod stability;
pub mod statespace;
pub mod study;
pub mod wheelrail;
