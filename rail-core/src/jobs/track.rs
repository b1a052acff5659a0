//! `rail track`: a track irregularity spectrum and its band RMS.

use super::{finish, JobError};
use crate::track::TrackSpectrum;
use serde::Serialize;

/// The result of `rail track`.
#[derive(Clone, Debug, Serialize)]
pub struct Track {
    /// The spectrum's name.
    pub name: String,
    /// What it describes.
    pub description: String,
    /// Where its constants come from.
    pub source: String,
    /// Whether they were checked against the source.
    pub constants_verified: bool,
    /// The band of the RMS [cycles/m].
    pub band_cycles_per_m: [f64; 2],
    /// RMS irregularity over the band [m].
    pub band_rms_m: f64,
    /// The PSD convention.
    pub psd_convention: String,
    /// Wavenumbers of the table [cycles/m] (log spaced over the spectrum's range).
    pub wavenumber_cycles_per_m: Vec<f64>,
    /// The one-sided PSD there [m^2/(cycle/m)].
    pub psd_m2_per_cycle_per_m: Vec<f64>,
}

/// The spectrum `spec` (a name or a CSV path) over `band` [cycles/m]
/// (default: a table's whole range, else 0.024-0.333 cycles/m, i.e.
/// wavelengths 3-42 m), tabulated at 201 wavenumbers.
pub fn run(s: &TrackSpectrum, band: Option<(f64, f64)>) -> Result<Track, JobError> {
    let (n1, n2) = band.or(s.range_cycles()).unwrap_or((0.024, 0.333));
    let rms = s.band_rms(n1, n2)?;
    let (lo, hi) = s.range_cycles().unwrap_or((1e-3, 10.0));
    let pts: Vec<(f64, f64)> = (0..=200)
        .map(|i| lo * (hi / lo).powf(i as f64 / 200.0))
        .filter_map(|n| s.psd_cycles(n).ok().map(|p| (n, p)))
        .collect();
    finish(
        "track",
        Track {
            name: s.name().to_string(),
            description: s.description().to_string(),
            source: s.source().to_string(),
            constants_verified: s.constants_verified(),
            band_cycles_per_m: [n1, n2],
            band_rms_m: rms,
            psd_convention: "one-sided, S(n) in m^2/(cycle/m), n in cycles/m".into(),
            wavenumber_cycles_per_m: pts.iter().map(|p| p.0).collect(),
            psd_m2_per_cycle_per_m: pts.iter().map(|p| p.1).collect(),
        },
    )
}
