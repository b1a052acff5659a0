//! Analyses on the assembled matrices: natural and damped modes,
//! receptances, random response, stability, sensitivities, the
//! state-space form, the time-domain simulation, ride comfort (spectral and
//! from records) and the wheel-rail force law of the nonlinear analyses.
//!
//! Nothing here imports `crate::report` (plots, files, text): an analysis
//! returns numbers, the jobs layer (`crate::jobs`) assembles a command's
//! result and the views render it (checked by `layers_point_one_way`).

pub mod comfort;
pub mod comfort_time;
pub mod damped;
pub mod fit;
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
