//! rail-core's library suites: every shipped model's matrices and modes,
//! the paper transcription, stability closed forms and sensitivities, the
//! contact geometry of wheel/rail profiles, bad input, and property tests.
//! One test binary with a shared `util`.

mod bad_input;
mod crossings;
mod eigen_models;
mod eigen_properties;
mod en15302;
mod export;
mod fit;
mod fuzz;
mod models;
mod paper;
mod profiles;
mod properties;
mod robustness;
mod stability_checks;
mod stability_figures;
mod suspension;
mod track_inputs;
mod tracking;
mod unchanged;
mod units;
mod util;
