//! What an engineer reads: plots (written as SVG by a small plotting module
//! of our own, rasterized to PNG with an embedded font), the FRF and
//! mode-shape figures, the HTML report, comparisons with published values,
//! JSON text, CSV tables and arrays exported to NumPy and MATLAB files.
//! Everything here renders a result; the numbers come from `crate::jobs`.

pub mod check;
pub mod compare;
pub mod contact;
pub mod csv;
pub mod curving;
pub mod export;
pub mod figures;
pub mod font;
pub mod html;
pub mod hunting;
pub mod json;
pub mod modeshape;
pub mod plot;
pub mod png;
pub mod svg;
pub mod whole_track;
