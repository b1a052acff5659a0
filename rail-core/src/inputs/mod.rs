//! What the vehicle is excited by: track irregularity spectra and records
//! synthesized from them, wheel and rail profiles with the contact geometry
//! they give (and, through `rail_model::contact`, the wheel-rail contact
//! coefficients).

pub mod excitation;
pub mod geometry;
pub mod profile;
pub mod synthesis;
pub mod track;
pub mod track_file;
