//! Ride comfort from acceleration time records: the EN 12299 frequency
//! weightings as digital filters, 5-s RMS values, continuous comfort, mean
//! comfort N_MV (and the complete method's N_VD, N_VA), and Sperling's Wz.
//!
//! # Weightings (ISO 8041 / ISO 2631-1, used by EN 12299)
//!
//! EN 12299:2009 cites EN ISO 8041 and ISO 2631-1 as normative references
//! for the weightings (the standard's list of references, e.g. the SR EN
//! 12299:2009 record at e-standard.eu). Each weighting is a product of
//!
//! ```text
//! high-pass   H_h = s^2 / (s^2 + w1 s / Q1 + w1^2)
//! low-pass    H_l = w2^2 / (s^2 + w2 s / Q2 + w2^2)
//! a-v         H_t = (1 + s / w3) / (1 + s / (Q4 w4) + s^2 / w4^2)
//! step        H_s = (s^2 + w5 s / Q5 + w5^2) / (s^2 + w6 s / Q6 + w6^2)
//! W(s)        = K H_h H_l H_t H_s                          (w_i = 2 pi f_i)
//! ```
//!
//! with the parameters of ISO 8041 Table 3.1 as reproduced in the Larson
//! Davis HVM200 reference manual ("Parameters and transfer functions of
//! the frequency weightings (source: ISO 8041)", with its MATLAB code,
//! which fixes the step's normalization: gain 1 at high frequency):
//!
//! | | f1 | Q1 | f2 | Q2 | f3 | f4 | Q4 | f5 | Q5 | f6 | Q6 | K |
//! |---|---|---|---|---|---|---|---|---|---|---|---|---|
//! | Wb | 0.4 | 1/sqrt2 | 100 | 1/sqrt2 | 16 | 16 | 0.55 | 2.5 | 0.9 | 4 | 0.95 | 1.024 |
//! | Wc | 0.4 | 1/sqrt2 | 100 | 1/sqrt2 | 8 | 8 | 0.63 | inf | - | inf | - | 1 |
//! | Wd | 0.4 | 1/sqrt2 | 100 | 1/sqrt2 | 2 | 2 | 0.63 | inf | - | inf | - | 1 |
//!
//! Checked against the ZETLAB table of values at the reference frequency
//! 100 rad/s: |Wb| = 0.8126, |Wc| = 0.5145, |Wd| = 0.1261. (An open
//! implementation, github.com/tobias-bettinger/comfpy, uses Q4 = 0.63,
//! Q5 = Q6 = 0.8, K = 0.4 in a DC-normalized step for its "EN 12299" Wb;
//! those values were not found in a retrieved source and are not used.)
//! EN 12299 also names a weighting Wa; it is not in ISO 8041's table and its
//! parameters were not found, so it is not provided.
//!
//! Digital form: each second-order section is mapped by the bilinear
//! transform `s = c (1 - z^-1) / (1 + z^-1)`, prewarped at the section's
//! own corner, `c = w_p / tan(w_p T / 2)` (w_p = w1, w2, w4, and
//! sqrt(w5 w6) for the step), so that each section is exact at its corner;
//! elsewhere the frequency axis is compressed by the bilinear map,
//! `w_a = c tan(w T / 2)`, a relative error `(w T)^2 / 12 - (w_p T)^2 / 12`,
//! 0.8 % at 50 Hz and 1 kHz sampling (tests: magnitude within 0.2 % up to
//! 20 Hz and 1 % up to 50 Hz at fs = 1 kHz).
//!
//! # EN 12299 quantities
//!
//! Not checked against a retrieved copy of EN 12299:2009 (none was found);
//! as restated in the issue that asked for them and in the literature:
//!
//! * 5-s RMS values `a_j` of the weighted acceleration over consecutive,
//!   non-overlapping 5-s blocks; the continuous comfort `C_C(t)` is the RMS
//!   over the 5 s before `t` (here evaluated at every sample);
//! * percentiles `a_P95`, `a_P50` of the block values (linear interpolation
//!   between order statistics, the "type 7" definition);
//! * mean comfort, standard (simplified) method, floor accelerations:
//!   `N_MV = 6 sqrt((a_XP95^Wd)^2 + (a_YP95^Wd)^2 + (a_ZP95^Wb)^2)`;
//! * complete method, standing:
//!   `N_VD = 3 sqrt(16 (a_XP50^Wd)^2 + 4 (a_YP50^Wd)^2 + (a_ZP50^Wb)^2) + 5 a_YP95^Wd`; seated (floor P, seat pan A, backrest D):
//!   `N_VA = 4 a_ZP95^Wb + 2 sqrt((a_YA95^Wd)^2 + (a_ZA95^Wb)^2) + 4 a_XD95^Wc`
//!   (the UIC 513 forms; their constants are unverified here).
//!
//! A lateral model gives only the y channel (and z of body points through
//! roll); missing channels count as zero.
//!
//! # Relation to the frequency-domain weighted RMS (stationary Gaussian)
//!
//! For a stationary Gaussian weighted acceleration with one-sided PSD
//! `S_w(f) = |W(f)|^2 S_a(f)`, variance `sigma^2` (the `a_wd` of
//! `comfort::ride_indices`), the mean square over a window `T_w` has mean
//! `sigma^2` and relative variance `1 / (B_e T_w)`, with the statistical
//! bandwidth `B_e = (int S_w df)^2 / int S_w^2 df` (Bendat & Piersol,
//! *Random Data*, 4th ed., 2010, sec. 8.2.2); as a chi-square variable it
//! has `nu = 2 B_e T_w` degrees of freedom. So the 5-s RMS values scatter
//! around sigma, and their 95th percentile is
//!
//! ```text
//! a_P95 = sigma sqrt(chi2_0.95(nu) / nu) ~ sigma (1 + 1.645 / (2 sqrt(B_e T_w)))   (large nu)
//! ```
//!
//! ([`predicted_percentile`]); for the lateral channel alone
//! `N_MV = 6 a_YP95`. The test checks both against simulated records.
//!
//! # Sperling
//!
//! [`sperling_from_record`]: the record's Welch PSD (Hann segments of the
//! largest power of two of samples not above 5 s, 50 % overlap) weighted as in
//! `comfort::ride_indices` (same weighting function, same integration):
//! `Wz = (int B^2 S_a df)^0.15` with `S_a` in (cm/s^2)^2/Hz.

use crate::comfort;
use crate::linalg::fft::{chi_square_quantile, welch, FftError};
use num_complex::Complex64;
use std::f64::consts::{FRAC_1_SQRT_2, PI};

/// Errors; every message says what was expected.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum ComfortError {
    #[error("comfort: {0}")]
    /// Invalid request (what was expected is in the message).
    Spec(String),
    #[error("comfort: {0}")]
    /// The Welch estimate failed.
    Fft(#[from] FftError),
}

/// ISO 8041 weighting parameters (module docs); `None` is an infinite
/// frequency (the section is absent).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Weighting {
    /// Weighting name, e.g. `Wd`.
    pub name: &'static str,
    /// High-pass corner [Hz].
    pub f1: f64,
    /// High-pass quality factor.
    pub q1: f64,
    /// Low-pass corner [Hz].
    pub f2: f64,
    /// Low-pass quality factor.
    pub q2: f64,
    /// a-v transition numerator corner [Hz] (`None`: infinite).
    pub f3: Option<f64>,
    /// a-v transition denominator corner [Hz] (`None`: no transition).
    pub f4: Option<f64>,
    /// a-v transition quality factor.
    pub q4: f64,
    /// Upward step numerator corner [Hz] (`None`: no step).
    pub f5: Option<f64>,
    /// Upward step numerator quality factor.
    pub q5: f64,
    /// Upward step denominator corner [Hz].
    pub f6: Option<f64>,
    /// Upward step denominator quality factor.
    pub q6: f64,
    /// Gain.
    pub k: f64,
}

/// Wb (vertical, ISO 2631-4 / ISO 8041 Table 3.1).
pub const WB: Weighting = Weighting {
    name: "Wb",
    f1: 0.4,
    q1: FRAC_1_SQRT_2,
    f2: 100.0,
    q2: FRAC_1_SQRT_2,
    f3: Some(16.0),
    f4: Some(16.0),
    q4: 0.55,
    f5: Some(2.5),
    q5: 0.9,
    f6: Some(4.0),
    q6: 0.95,
    k: 1.024,
};
/// Wc (seat back, x; ISO 2631-1 / ISO 8041 Table 3.1).
pub const WC: Weighting = Weighting {
    name: "Wc",
    f1: 0.4,
    q1: FRAC_1_SQRT_2,
    f2: 100.0,
    q2: FRAC_1_SQRT_2,
    f3: Some(8.0),
    f4: Some(8.0),
    q4: 0.63,
    f5: None,
    q5: 1.0,
    f6: None,
    q6: 1.0,
    k: 1.0,
};
/// Wd (horizontal x, y; ISO 2631-1 / ISO 8041 Table 3.1; the same
/// constants as `comfort::WD_*`).
pub const WD: Weighting = Weighting {
    name: "Wd",
    f1: comfort::WD_F1,
    q1: FRAC_1_SQRT_2,
    f2: comfort::WD_F2,
    q2: FRAC_1_SQRT_2,
    f3: Some(comfort::WD_F3),
    f4: Some(comfort::WD_F4),
    q4: comfort::WD_Q4,
    f5: None,
    q5: 1.0,
    f6: None,
    q6: 1.0,
    k: 1.0,
};

/// An analog second-order section `(b2 s^2 + b1 s + b0) / (a2 s^2 + a1 s + a0)`
/// and its prewarping frequency [rad/s].
#[derive(Clone, Copy, Debug)]
struct Analog {
    b: [f64; 3],
    a: [f64; 3],
    warp: f64,
}

impl Analog {
    fn eval(&self, s: Complex64) -> Complex64 {
        (s * s * self.b[2] + s * self.b[1] + self.b[0]) / (s * s * self.a[2] + s * self.a[1] + self.a[0])
    }
}

impl Weighting {
    fn sections(&self) -> Vec<Analog> {
        let w = |f: f64| 2.0 * PI * f;
        let (w1, w2) = (w(self.f1), w(self.f2));
        let mut s = vec![
            Analog { b: [0.0, 0.0, 1.0], a: [w1 * w1, w1 / self.q1, 1.0], warp: w1 },
            Analog { b: [w2 * w2, 0.0, 0.0], a: [w2 * w2, w2 / self.q2, 1.0], warp: w2 },
        ];
        if let Some(f4) = self.f4 {
            let w4 = w(f4);
            let b1 = self.f3.map_or(0.0, |f3| 1.0 / w(f3));
            s.push(Analog { b: [1.0, b1, 0.0], a: [1.0, 1.0 / (self.q4 * w4), 1.0 / (w4 * w4)], warp: w4 });
        }
        if let (Some(f5), Some(f6)) = (self.f5, self.f6) {
            let (w5, w6) = (w(f5), w(f6));
            s.push(Analog { b: [w5 * w5, w5 / self.q5, 1.0], a: [w6 * w6, w6 / self.q6, 1.0], warp: (w5 * w6).sqrt() });
        }
        s
    }

    /// The analog weighting `W(i 2 pi f)` (module docs), `f` in Hz.
    pub fn response(&self, f_hz: f64) -> Complex64 {
        self.responses(&[f_hz])[0]
    }

    /// [`Weighting::response`] at every frequency of `f_hz` [Hz], the
    /// sections built once (per frequency they were most of a sweep's ride
    /// indices).
    pub fn responses(&self, f_hz: &[f64]) -> Vec<Complex64> {
        let sections = self.sections();
        f_hz.iter()
            .map(|&f| {
                let s = Complex64::new(0.0, 2.0 * PI * f);
                sections.iter().fold(Complex64::new(self.k, 0.0), |acc, sec| acc * sec.eval(s))
            })
            .collect()
    }

    /// The digital filter at sampling rate `fs` [Hz] (module docs). Errors
    /// when `fs` is not finite, or not above twice the low-pass corner f2
    /// (the bilinear map needs every corner below the Nyquist frequency).
    pub fn digital(&self, fs: f64) -> Result<DigitalWeighting, ComfortError> {
        if !(fs.is_finite() && fs > 2.0 * self.f2) {
            return Err(ComfortError::Spec(format!(
                "sampling rate {fs} Hz for {}: expected a finite rate above 2 f2 = {} Hz",
                self.name,
                2.0 * self.f2
            )));
        }
        let t = 1.0 / fs;
        let sections = self
            .sections()
            .iter()
            .map(|a| {
                let c = a.warp / (a.warp * t / 2.0).tan();
                let c2 = c * c;
                let z =
                    |p: &[f64; 3]| [p[2] * c2 + p[1] * c + p[0], 2.0 * (p[0] - p[2] * c2), p[2] * c2 - p[1] * c + p[0]];
                let (b, d) = (z(&a.b), z(&a.a));
                Biquad { b: [b[0] / d[0], b[1] / d[0], b[2] / d[0]], a: [d[1] / d[0], d[2] / d[0]] }
            })
            .collect();
        Ok(DigitalWeighting { name: self.name, fs, gain: self.k, sections })
    }
}

/// `y_k = b0 x_k + b1 x_{k-1} + b2 x_{k-2} - a1 y_{k-1} - a2 y_{k-2}`.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Biquad {
    b: [f64; 3],
    a: [f64; 2],
}

/// A weighting as a cascade of digital biquads (module docs).
#[derive(Clone, Debug, PartialEq)]
pub struct DigitalWeighting {
    /// Weighting name, e.g. `Wd`.
    pub name: &'static str,
    /// Sampling rate [Hz].
    pub fs: f64,
    gain: f64,
    sections: Vec<Biquad>,
}

impl DigitalWeighting {
    /// The digital frequency response at `f_hz`, `H(e^{i 2 pi f / fs})`.
    pub fn response(&self, f_hz: f64) -> Complex64 {
        let z1 = Complex64::cis(-2.0 * PI * f_hz / self.fs);
        let z2 = z1 * z1;
        self.sections.iter().fold(Complex64::new(self.gain, 0.0), |acc, s| {
            acc * (z2 * s.b[2] + z1 * s.b[1] + s.b[0]) / (z2 * s.a[1] + z1 * s.a[0] + 1.0)
        })
    }

    /// Filters `x` (samples at `fs`, from rest), transposed direct form II.
    pub fn filter(&self, x: &[f64]) -> Vec<f64> {
        let mut y: Vec<f64> = x.iter().map(|v| v * self.gain).collect();
        for s in &self.sections {
            let (mut z1, mut z2) = (0.0, 0.0);
            for v in y.iter_mut() {
                let xin = *v;
                let out = s.b[0] * xin + z1;
                z1 = s.b[1] * xin - s.a[0] * out + z2;
                z2 = s.b[2] * xin - s.a[1] * out;
                *v = out;
            }
        }
        y
    }
}

/// RMS over consecutive non-overlapping windows of `window_s` seconds
/// (an incomplete last window is dropped).
pub fn block_rms(x: &[f64], fs: f64, window_s: f64) -> Result<Vec<f64>, ComfortError> {
    let n = window_samples(fs, window_s)?;
    Ok(x.chunks_exact(n).map(|c| (c.iter().map(|v| v * v).sum::<f64>() / n as f64).sqrt()).collect())
}

/// Continuous comfort `C_C(t_k)`: the RMS over the `window_s` seconds up to
/// sample k, for every k from the first full window on.
pub fn running_rms(x: &[f64], fs: f64, window_s: f64) -> Result<Vec<f64>, ComfortError> {
    let n = window_samples(fs, window_s)?;
    if x.len() < n {
        return Ok(Vec::new());
    }
    let mut out = Vec::with_capacity(x.len() + 1 - n);
    // Running sum, re-summed every window to bound the rounding drift.
    let mut sum: f64 = x[..n].iter().map(|v| v * v).sum();
    out.push((sum / n as f64).max(0.0).sqrt());
    for k in n..x.len() {
        if (k - n + 1) % n == 0 {
            sum = x[k + 1 - n..=k].iter().map(|v| v * v).sum();
        } else {
            sum += x[k] * x[k] - x[k - n] * x[k - n];
        }
        out.push((sum / n as f64).max(0.0).sqrt());
    }
    Ok(out)
}

fn window_samples(fs: f64, window_s: f64) -> Result<usize, ComfortError> {
    let n = (fs * window_s).round();
    if !(fs.is_finite() && fs > 0.0 && window_s.is_finite() && n >= 1.0) {
        return Err(ComfortError::Spec(format!("window {window_s} s at {fs} Hz: expected at least one sample")));
    }
    Ok(n as usize)
}

/// The `p`-th percentile (0 <= p <= 100) by linear interpolation between
/// order statistics (position `(n - 1) p / 100`).
pub fn percentile(values: &[f64], p: f64) -> Result<f64, ComfortError> {
    if values.is_empty() || !(0.0..=100.0).contains(&p) || values.iter().any(|v| !v.is_finite()) {
        return Err(ComfortError::Spec(format!(
            "percentile {p} of {} values: expected finite values and 0 <= p <= 100",
            values.len()
        )));
    }
    let mut s = values.to_vec();
    s.sort_by(|a, b| a.total_cmp(b));
    let pos = (s.len() - 1) as f64 * p / 100.0;
    let (i, frac) = (pos.floor() as usize, pos.fract());
    Ok(if i + 1 < s.len() { s[i] + frac * (s[i + 1] - s[i]) } else { s[i] })
}

/// Floor accelerations [m/s^2] sampled at `fs` (unweighted); missing
/// directions are `None`.
#[derive(Clone, Copy, Debug)]
pub struct Floor<'a> {
    /// Longitudinal floor acceleration.
    pub x: Option<&'a [f64]>,
    /// Lateral floor acceleration.
    pub y: Option<&'a [f64]>,
    /// Vertical floor acceleration.
    pub z: Option<&'a [f64]>,
    /// Sampling rate [Hz].
    pub fs: f64,
}

/// Mean comfort by the standard method, with its ingredients.
#[derive(Clone, Debug, PartialEq)]
pub struct MeanComfort {
    /// `N_MV` (dimensionless).
    pub n_mv: f64,
    /// 95th percentiles of the 5-s RMS of the weighted x (Wd), y (Wd), z (Wb) [m/s^2] (0 when absent).
    pub p95: [f64; 3],
    /// 50th percentiles, same order [m/s^2].
    pub p50: [f64; 3],
    /// `N_VD`, the complete method for standing passengers.
    pub n_vd: f64,
    /// Number of 5-s blocks.
    pub blocks: usize,
}

/// The 5-s block RMS of `a` weighted by `w` at `fs` (module docs).
pub fn weighted_blocks(w: &Weighting, a: &[f64], fs: f64) -> Result<Vec<f64>, ComfortError> {
    let d = w.digital(fs)?;
    block_rms(&d.filter(a), fs, 5.0)
}

/// `N_MV` (and `N_VD`) from floor accelerations (module docs). At least
/// one 5-s block is needed; EN 12299 evaluates 5-minute sections (60 blocks).
pub fn mean_comfort(floor: &Floor) -> Result<MeanComfort, ComfortError> {
    let mut p95 = [0.0; 3];
    let mut p50 = [0.0; 3];
    let mut blocks = usize::MAX;
    for (i, (a, w)) in [(floor.x, &WD), (floor.y, &WD), (floor.z, &WB)].into_iter().enumerate() {
        let Some(a) = a else { continue };
        let b = weighted_blocks(w, a, floor.fs)?;
        if b.is_empty() {
            return Err(ComfortError::Spec(format!(
                "a record of {} samples at {} Hz is shorter than one 5-s block",
                a.len(),
                floor.fs
            )));
        }
        blocks = blocks.min(b.len());
        p95[i] = percentile(&b, 95.0)?;
        p50[i] = percentile(&b, 50.0)?;
    }
    if blocks == usize::MAX {
        return Err(ComfortError::Spec("no acceleration channel given: expected at least one of x, y, z".into()));
    }
    let n_mv = 6.0 * (p95[0].powi(2) + p95[1].powi(2) + p95[2].powi(2)).sqrt();
    let n_vd = 3.0 * (16.0 * p50[0].powi(2) + 4.0 * p50[1].powi(2) + p50[2].powi(2)).sqrt() + 5.0 * p95[1];
    Ok(MeanComfort { n_mv, p95, p50, n_vd, blocks })
}

/// `N_VA` (seated, complete method) from the 95th percentiles [m/s^2]:
/// floor z (Wb), seat pan y (Wd) and z (Wb), backrest x (Wc).
pub fn n_va(floor_z_p95: f64, seat_y_p95: f64, seat_z_p95: f64, back_x_p95: f64) -> f64 {
    4.0 * floor_z_p95 + 2.0 * (seat_y_p95.powi(2) + seat_z_p95.powi(2)).sqrt() + 4.0 * back_x_p95
}

/// The predicted `p`-quantile of the RMS over windows of `window_s` of a
/// stationary Gaussian signal of standard deviation `sigma` and
/// statistical bandwidth `be` [Hz] (module docs), at the standard normal
/// quantile `z` (1.645 for the 95th percentile): `sigma sqrt(chi2_z(nu)/nu)`,
/// `nu = 2 be window_s`.
pub fn predicted_percentile(sigma: f64, be: f64, window_s: f64, z: f64) -> f64 {
    let nu = 2.0 * be * window_s;
    sigma * (chi_square_quantile(nu, z) / nu).sqrt()
}

/// The standard normal 95 % quantile, 1.644854 (Abramowitz & Stegun Table 26.5).
pub const Z_95: f64 = 1.644_854;

/// Sperling's Wz along `axis` (lateral or vertical factor,
/// [`comfort::RideAxis::sperling_factor`]) of an acceleration record
/// [m/s^2] at `fs` (module docs); an error for the longitudinal axis.
pub fn sperling_from_record(axis: comfort::RideAxis, a: &[f64], fs: f64) -> Result<f64, ComfortError> {
    let mut seg = 8usize;
    while (seg * 2) as f64 <= 5.0 * fs && seg * 2 <= a.len() {
        seg *= 2;
    }
    axis.sperling_factor().map_err(ComfortError::Spec)?;
    let w = welch(a, fs, seg)?;
    comfort::ride_indices(axis, &w.f, &w.psd)
        .wz
        .ok_or_else(|| ComfortError::Spec(format!("no Sperling index along {}", axis.word())))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::inputs::synthesis::{Amplitudes, SynthesisSpec, TrackRecord};
    use crate::response::integrate;
    use crate::track::{TrackSpectrum, WavenumberUnit};

    /// The analog weightings at the ISO 8041 reference frequency 100 rad/s
    /// against the ZETLAB table (4 digits: half a unit of the last digit),
    /// and the section forms by hand for Wd at 1 Hz:
    /// `H_h H_l H_t` with f1 = 0.4, f2 = 100, f3 = f4 = 2 Hz, Q4 = 0.63.
    #[test]
    fn analog_weightings_reference_values() {
        let f = 100.0 / (2.0 * PI);
        for (w, want) in [(WB, 0.8126), (WC, 0.5145), (WD, 0.1261)] {
            let got = w.response(f).norm();
            assert!((got - want).abs() < 0.5e-4, "{}: {got} vs {want}", w.name);
        }
        let s = Complex64::new(0.0, 2.0 * PI);
        let w = |f: f64| 2.0 * PI * f;
        let q = FRAC_1_SQRT_2;
        let by_hand = s * s / (s * s + s * w(0.4) / q + w(0.4).powi(2)) * w(100.0).powi(2)
            / (s * s + s * w(100.0) / q + w(100.0).powi(2))
            * (s / w(2.0) + 1.0)
            / (s * s / w(2.0).powi(2) + s / (0.63 * w(2.0)) + 1.0);
        assert!((WD.response(1.0) - by_hand).norm() < 1e-13, "{} vs {by_hand}", WD.response(1.0));
    }

    /// Digital against analog at fs = 1 kHz: magnitude within 0.2 % up to
    /// 20 Hz and 1 % up to 50 Hz, phase within 0.01 rad up to 20 Hz (the
    /// bilinear map's frequency compression, module docs), exact at the
    /// prewarped corners (2 and 100 Hz for Wd: 1e-9).
    #[test]
    fn digital_filters_match_their_transfer_functions() {
        for w in [WB, WC, WD] {
            let d = w.digital(1000.0).expect("digital");
            for i in 0..=60 {
                let f = 0.1 * 500f64.powf(i as f64 / 60.0);
                let (ha, hd) = (w.response(f), d.response(f));
                let tol = if f <= 20.0 { 2e-3 } else { 1e-2 };
                assert!((hd.norm() / ha.norm() - 1.0).abs() < tol, "{} {f} Hz: {} vs {}", w.name, hd.norm(), ha.norm());
                if f <= 20.0 {
                    assert!((hd / ha).arg().abs() < 0.01, "{} {f} Hz phase", w.name);
                }
            }
        }
        let d = WD.digital(1000.0).expect("digital");
        // A single section is exact at its warp frequency; the cascade's
        // other sections differ there by their own (small) warping.
        for f in [WD.f1, WD.f4.expect("f4")] {
            assert!((d.response(f).norm() / WD.response(f).norm() - 1.0).abs() < 2e-3);
        }
        // The filter applies the response: a sinusoid at 3 Hz comes out
        // scaled by |H| after the transient (10 s at 1 kHz).
        let x: Vec<f64> = (0..20000).map(|k| (2.0 * PI * 3.0 * k as f64 / 1000.0).sin()).collect();
        let y = d.filter(&x);
        let amp = y[10000..].iter().fold(0.0f64, |m, v| m.max(v.abs()));
        assert!((amp / d.response(3.0).norm() - 1.0).abs() < 1e-3, "amp {amp}");
        assert!(WD.digital(150.0).is_err());
    }

    /// Windows, running RMS and percentiles by hand.
    #[test]
    fn windows_and_percentiles() {
        let x = [1.0, -1.0, 2.0, 2.0, 3.0, -3.0, 9.0];
        assert_eq!(block_rms(&x, 1.0, 2.0).expect("blocks"), vec![1.0, 2.0, 3.0]);
        let r = running_rms(&x, 1.0, 2.0).expect("running");
        assert_eq!(r.len(), 6);
        assert!((r[1] - (2.5f64).sqrt()).abs() < 1e-15 && (r[5] - 45f64.sqrt()).abs() < 1e-12);
        assert_eq!(percentile(&[3.0, 1.0, 2.0, 4.0], 50.0).expect("p"), 2.5);
        assert_eq!(percentile(&[3.0, 1.0, 2.0, 4.0], 100.0).expect("p"), 4.0);
        assert!((percentile(&(1..=21).map(f64::from).collect::<Vec<_>>(), 95.0).expect("p") - 20.0).abs() < 1e-12);
        assert!(percentile(&[], 50.0).is_err() && percentile(&[1.0], 101.0).is_err());
        assert!(mean_comfort(&Floor { x: None, y: None, z: None, fs: 1000.0 }).is_err());
    }

    /// A stationary Gaussian lateral acceleration (Rayleigh-amplitude sum of
    /// harmonics with a flat PSD S0 over 0.5-30 Hz, h = 1 ms, 40 min = 480
    /// blocks of 5 s): the 5-s RMS of the Wd-weighted record have the
    /// chi-square law of the module docs.
    ///
    /// * sigma = sqrt(int |Wd|^2 S0 df) (the frequency-domain `a_wd` of
    ///   `comfort::ride_indices`); the mean of the block mean squares must
    ///   be sigma^2 within 3 standard errors, `3 / sqrt(B_e T_w 480)` (the
    ///   blocks are nearly independent: the weighted signal's correlation
    ///   time, about 1/B_e = 0.1 s, is short of 5 s);
    /// * the 95th percentile of the blocks against `sigma sqrt(chi2_0.95(nu)/nu)`,
    ///   nu = 2 B_e 5 s (~100 here): the sample quantile's sd from 480
    ///   blocks is `sqrt(0.05 * 0.95 / 480) / pdf(q95)` = about 0.011 sigma,
    ///   so the tolerance is 3.5 % of sigma (3 sd);
    /// * N_MV = 6 a_YP95 (lateral only), and the whole-record Sperling Wz
    ///   matches `comfort::ride_indices` on the same PSD within 1 % (Wz ~
    ///   variance^0.15: 0.15 x the 2 % sd of a 40-min variance estimate).
    #[test]
    fn gaussian_record_statistics() {
        let (s0, f1, f2, fs) = (1e-3, 0.5, 30.0, 1000.0);
        // A flat table in "cycles per metre" sampled at 1 mm steps is a flat
        // PSD per Hz at 1 kHz: the synthesis is unit-agnostic.
        let spec =
            TrackSpectrum::tabulated("flat", &[(0.1, s0), (100.0, s0)], WavenumberUnit::CyclesPerMetre).expect("table");
        let rec = TrackRecord::synthesize(
            &spec,
            &SynthesisSpec {
                band: (f1, f2),
                length_m: 2400.0,
                step_m: 1.0 / fs,
                amplitudes: Amplitudes::Rayleigh,
                seed: 17,
            },
        )
        .expect("record");
        let (a, _) = rec.sample(0.0, 2_400_000).expect("samples");
        let grid: Vec<f64> = (0..=4000).map(|i| f1 + (f2 - f1) * i as f64 / 4000.0).collect();
        let sw: Vec<f64> = grid.iter().map(|f| comfort::wd(*f).norm_sqr() * s0).collect();
        let sigma = comfort::ride_indices(comfort::RideAxis::Lateral, &grid, &vec![s0; grid.len()]).a_w;
        let be = integrate(&grid, &sw).powi(2) / integrate(&grid, &sw.iter().map(|x| x * x).collect::<Vec<_>>());
        let blocks = weighted_blocks(&WD, &a, fs).expect("blocks");
        assert_eq!(blocks.len(), 480);
        let ms = blocks.iter().map(|b| b * b).sum::<f64>() / 480.0;
        let se = 1.0 / (be * 5.0 * 480.0).sqrt();
        assert!((ms / (sigma * sigma) - 1.0).abs() < 3.0 * se, "mean square {ms} vs {}, se {se}", sigma * sigma);
        let want = predicted_percentile(sigma, be, 5.0, Z_95);
        let mc = mean_comfort(&Floor { x: None, y: Some(&a), z: None, fs }).expect("comfort");
        assert!(
            (mc.p95[1] - want).abs() < 0.035 * sigma,
            "P95 {} vs predicted {want} (sigma {sigma}, B_e {be})",
            mc.p95[1]
        );
        assert!((mc.n_mv - 6.0 * mc.p95[1]).abs() < 1e-12);
        assert!(mc.p95[1] > mc.p50[1] && mc.p50[1] > 0.9 * sigma);
        let wz_t = sperling_from_record(comfort::RideAxis::Lateral, &a, fs).expect("wz");
        let wz_f = comfort::ride_indices(comfort::RideAxis::Lateral, &grid, &vec![s0; grid.len()]).wz.expect("lateral");
        assert!((wz_t / wz_f - 1.0).abs() < 0.01, "Wz {wz_t} vs {wz_f}");
    }
}
