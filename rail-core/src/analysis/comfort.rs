//! Ride comfort from a car-body acceleration PSD (one-sided, per Hz, in
//! (m/s^2)^2/Hz), in the frequency domain, weighted by the output's axis.
//!
//! # Which weighting for which axis (the one place this is decided)
//!
//! [`RideAxis::of`] maps an output's direction to its evaluation, and
//! [`ride_indices`] applies it:
//!
//! | direction        | EN 12299 weighting | Sperling Wz factor            |
//! |------------------|--------------------|-------------------------------|
//! | y (lateral)      | Wd                 | lateral, 0.737                |
//! | z (vertical)     | Wb                 | vertical, 0.588 (= 0.737/1.25)|
//! | x (longitudinal) | Wd                 | none: refused (Sperling defines vertical and lateral only) |
//! | roll/pitch/yaw   | none: refused      | none: refused                 |
//!
//! EN 12299:2009, Annex A (frequency weightings; the mean comfort formula
//! of 6.7.2 `N_MV = 6 sqrt((a_XP95^Wd)^2 + (a_YP95^Wd)^2 + (a_ZP95^Wb)^2)`)
//! weights the longitudinal and lateral floor accelerations with Wd and the
//! vertical with Wb; the filter parameters are ISO 8041 Table 3.1's
//! (`comfort_time::WB`, `comfort_time::WD`). An angular acceleration [rad/s^2]
//! is not an acceleration a passenger's seat transmits along an axis: no
//! conversion to g and no ride index (EN 12299's roll-rate criteria use the
//! roll velocity on curve transitions, not a random-response weighting).
//!
//! # EN 12299 / ISO 2631-1 weighting Wd (horizontal, x and y)
//!
//! `Wd(s) = H_h(s) H_l(s) H_t(s)` (no upward step, gain K = 1), with
//!
//! ```text
//! H_h = s^2 / (s^2 + w1 s / Q1 + w1^2)           high-pass band limit, f1 = 0.4 Hz, Q1 = 1/sqrt 2
//! H_l = w2^2 / (s^2 + w2 s / Q2 + w2^2)          low-pass band limit,  f2 = 100 Hz, Q2 = 1/sqrt 2
//! H_t = (1 + s / w3) / (1 + s / (Q4 w4) + s^2 / w4^2)   a-v transition, f3 = f4 = 2 Hz, Q4 = 0.63
//! ```
//!
//! Parameters as tabulated in ISO 8041 Table 3.1 (reproduced in the Larson
//! Davis HVM200 reference manual, "Parameters and transfer functions of the
//! frequency weightings (source: ISO 8041)"); EN 12299 uses Wd for the
//! lateral and longitudinal directions. The weighted RMS is
//! `a_wd = sqrt(integral |Wd(i 2 pi f)|^2 S_a(f) df)` [m/s^2]. EN 12299's
//! comfort indices (N_MV etc.) use 95th percentiles of 5 s RMS values of
//! measured records; a stationary Gaussian PSD has one RMS, so only a_wd is
//! reported, not N_MV.
//!
//! # Sperling ride index Wz (lateral)
//!
//! Frequency-domain form `Wz = (integral B_w(f)^2 S_a(f) df)^0.15` with
//! S_a in (cm/s^2)^2/Hz and the lateral weighting
//!
//! ```text
//! B_w(f) = 0.737 sqrt( (1.911 f^2 + (0.25 f^2)^2) / ((1 - 0.277 f^2)^2 + (1.563 f - 0.0368 f^3)^2) )
//! ```
//!
//! (f in Hz), as in the public MATLAB implementation `sperling.m`
//! (github.com/janiex/SimulinkMatlab), whose vertical weighting is
//! `B_w / 1.25`, and whose exponent 1/6.67 is the rounded 0.15 used here
//! (Sperling's harmonic form `Wz = 0.896 (a^3 F(f)/f)^(1/10)` makes Wz^10
//! proportional to a^3, i.e. Wz proportional to (a^2)^0.15). The constant
//! 0.737 was not checked against Sperling's original or a textbook: the
//! often-quoted vertical constant 0.588 times 1.25 gives 0.735 instead
//! (0.3 % lower weighting, 0.08 % lower Wz). Treat Wz as indicative.
//! Scale (as commonly tabulated, e.g. Urban Rail Transit (Springer) 2015,
//! doi:10.1007/s40864-015-0007-8, Table 4, "Ride index (Wz) and passenger
//! perception"): 1 just noticeable, 2 clearly noticeable, 2.5 more
//! pronounced but not unpleasant, 3 strong, irregular but tolerable,
//! 3.25 very irregular, 3.5 extremely irregular, unpleasant, 4 extremely
//! unpleasant.

use num_complex::Complex64;

use crate::comfort_time::{Weighting, WB, WD};
use crate::model::DofKind;
use crate::response::integrate;

/// The axis of a translational acceleration, which fixes its ride
/// weightings (module docs, "Which weighting for which axis").
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RideAxis {
    /// x: EN 12299 Wd; no Sperling index.
    Longitudinal,
    /// y: EN 12299 Wd; Sperling with the lateral factor.
    Lateral,
    /// z: EN 12299 Wb; Sperling with the vertical factor.
    Vertical,
}

/// Sperling's lateral factor (module docs, "Sperling ride index").
pub const SPERLING_LATERAL: f64 = 0.737;
/// Sperling's vertical factor: the lateral one over 1.25 (0.5896; the often
/// quoted 0.588 rounds it; module docs).
pub const SPERLING_VERTICAL: f64 = SPERLING_LATERAL / 1.25;

impl RideAxis {
    /// The ride axis of an output direction; `Err` with the reason for an
    /// angle (roll, pitch, yaw), which gets no ride index.
    pub fn of(direction: DofKind) -> Result<RideAxis, String> {
        match direction {
            DofKind::X => Ok(RideAxis::Longitudinal),
            DofKind::Y => Ok(RideAxis::Lateral),
            DofKind::Z => Ok(RideAxis::Vertical),
            r => Err(format!(
                "no ride index for a {} output: EN 12299 and Sperling weight translational accelerations [m/s^2] along x, y or z; an angular acceleration [rad/s^2] has neither a g conversion nor a ride weighting",
                r.word()
            )),
        }
    }
    /// The EN 12299 weighting: Wd for x and y, Wb for z.
    pub fn weighting(self) -> &'static Weighting {
        match self {
            RideAxis::Longitudinal | RideAxis::Lateral => &WD,
            RideAxis::Vertical => &WB,
        }
    }
    /// Sperling's factor; `Err` with the reason for the longitudinal axis.
    pub fn sperling_factor(self) -> Result<f64, String> {
        match self {
            RideAxis::Lateral => Ok(SPERLING_LATERAL),
            RideAxis::Vertical => Ok(SPERLING_VERTICAL),
            RideAxis::Longitudinal => {
                Err("Sperling's ride index is defined for vertical and lateral vibration only, not longitudinal".into())
            }
        }
    }
    /// `lateral`, `vertical` or `longitudinal`.
    pub fn word(self) -> &'static str {
        match self {
            RideAxis::Longitudinal => "longitudinal",
            RideAxis::Lateral => "lateral",
            RideAxis::Vertical => "vertical",
        }
    }
}

/// ISO 8041 / ISO 2631-1 Wd parameters: f1 [Hz], corner of the high-pass band limit.
pub const WD_F1: f64 = 0.4;
/// f2 [Hz], corner of the low-pass band limit.
pub const WD_F2: f64 = 100.0;
/// f3 [Hz], the a-v transition's numerator corner.
pub const WD_F3: f64 = 2.0;
/// f4 [Hz], the a-v transition's denominator corner.
pub const WD_F4: f64 = 2.0;
/// Q4 [-], the a-v transition's quality factor.
pub const WD_Q4: f64 = 0.63;

/// Sperling Wz thresholds drawn on ride plots, with the perception above
/// each (scale of the module docs: 2.5 more pronounced but not unpleasant,
/// 3 strong, irregular but tolerable, 3.5 extremely irregular, unpleasant).
pub const SPERLING_THRESHOLDS: [(f64, &str); 3] =
    [(2.5, "Wz 2.5: pronounced, not unpleasant"), (3.0, "Wz 3: strong, tolerable"), (3.5, "Wz 3.5: unpleasant")];

/// EN 12299:2009 comfort scale of the mean comfort index N_MV (simplified
/// method): `N_MV < 1` very comfortable, `1-2` comfortable, `2-4` medium,
/// `4-5` uncomfortable, `>= 5` very uncomfortable. Bounds and class names.
pub const EN12299_NMV_CLASSES: [(f64, f64, &str); 5] = [
    (0.0, 1.0, "very comfortable"),
    (1.0, 2.0, "comfortable"),
    (2.0, 4.0, "medium"),
    (4.0, 5.0, "uncomfortable"),
    (5.0, f64::INFINITY, "very uncomfortable"),
];

/// The lateral term of EN 12299's simplified mean comfort index,
/// `N_MV = 6 sqrt((a_XP95_Wd)^2 + (a_YP95_Wd)^2 + (a_ZP95_Wb)^2)` with the
/// 95th percentiles of 5 s RMS values, reduced to the lateral axis and with
/// the percentile replaced by the stationary RMS: `N = 6 a_wd`. It is a
/// lower bound of N_MV (other axes, and P95 >= RMS, only add), so class
/// bands drawn with it on an a_wd axis are indicative.
pub fn nmv_lateral(a_wd: f64) -> f64 {
    6.0 * a_wd
}

/// Complex Wd weighting at `f_hz`.
///
/// The product of sections is [`crate::comfort_time::Weighting::response`]
/// (one coding of the ISO 8041 forms for every weighting), with the
/// constants above.
pub fn wd(f_hz: f64) -> Complex64 {
    crate::comfort_time::WD.response(f_hz)
}

/// Sperling's lateral weighting `B_w(f)` (f in Hz; see module docs).
pub fn sperling_lateral(f_hz: f64) -> f64 {
    sperling_weight(SPERLING_LATERAL, f_hz)
}

/// Sperling's weighting `factor * sqrt(...)` of the module docs (f in Hz),
/// with the lateral or vertical factor.
pub fn sperling_weight(factor: f64, f_hz: f64) -> f64 {
    let f = f_hz;
    let f2 = f * f;
    let num = 1.911 * f2 + (0.25 * f2).powi(2);
    let den = (1.0 - 0.277 * f2).powi(2) + (1.563 * f - 0.0368 * f2 * f).powi(2);
    factor * (num / den).sqrt()
}

/// Ride indices of one acceleration PSD.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RideIndices {
    /// The axis the indices are weighted for.
    pub axis: RideAxis,
    /// Unweighted RMS [m/s^2].
    pub a_rms: f64,
    /// Weighted RMS [m/s^2] (EN 12299: Wd for x, y; Wb for z; name in [`RideIndices::weighting`]).
    pub a_w: f64,
    /// `Wd` or `Wb`.
    pub weighting: &'static str,
    /// Sperling ride index Wz with the axis's factor, dimensionless; `None` for the longitudinal axis.
    pub wz: Option<f64>,
}

/// Ride indices along `axis` from a one-sided acceleration PSD `s_a`
/// [(m/s^2)^2/Hz] on the ascending grid `f` [Hz] (integrated over the grid's
/// band with [`integrate`]).
pub fn ride_indices(axis: RideAxis, f: &[f64], s_a: &[f64]) -> RideIndices {
    let w = axis.weighting();
    let w2: Vec<f64> = w.responses(f).iter().zip(s_a).map(|(r, s)| r.norm_sqr() * s).collect();
    // (m/s^2)^2 -> (cm/s^2)^2: factor 1e4.
    let wz = axis.sperling_factor().ok().map(|k| {
        let b2: Vec<f64> = f.iter().zip(s_a).map(|(fi, s)| sperling_weight(k, *fi).powi(2) * s * 1e4).collect();
        integrate(f, &b2).powf(0.15)
    });
    RideIndices { axis, a_rms: integrate(f, s_a).sqrt(), a_w: integrate(f, &w2).sqrt(), weighting: w.name, wz }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    /// |Wd| at the ISO 8041 reference frequency 100 rad/s (15.915 Hz) is
    /// 0.1261 (ZETLAB frequency-weighting table, "value of frequency
    /// weighting function at the reference frequency", Wd; 4 digits, so
    /// the tolerance is half a unit in the last digit).
    #[test]
    fn wd_reference_value() {
        let g = wd(100.0 / (2.0 * PI)).norm();
        assert!((g - 0.1261).abs() < 0.5e-4, "|Wd| = {g}");
        // In the a-v transition's flat part (~1 Hz) the weighting is near 1,
        // and it falls as 1/f above 2 Hz: |Wd(8)| / |Wd(16)| ~ 2.
        assert!((wd(1.0).norm() - 1.0).abs() < 0.1);
        let ratio = wd(8.0).norm() / wd(16.0).norm();
        assert!((ratio - 2.0).abs() < 0.1, "ratio {ratio}");
    }

    /// B_w by hand at 1 Hz: 0.737 sqrt(1.9735 / (0.723^2 + 1.5262^2)).
    #[test]
    fn sperling_weight_by_hand() {
        let want = 0.737 * (1.9735f64 / (0.723f64.powi(2) + 1.5262f64.powi(2))).sqrt();
        assert!((sperling_lateral(1.0) - want).abs() < 1e-12);
    }

    /// A harmonic of amplitude A [m/s^2] at f0: a narrow PSD with variance
    /// A^2/2; then Wz = (B_w(f0)^2 A^2/2 1e4)^0.15 and a_wd = |Wd(f0)| A/sqrt2.
    #[test]
    fn narrow_band_indices() {
        let (amp, f0, width) = (0.2, 1.5, 1e-4);
        let f: Vec<f64> = (0..=200).map(|i| f0 - width / 2.0 + width * i as f64 / 200.0).collect();
        let s: Vec<f64> = f.iter().map(|_| amp * amp / 2.0 / width).collect();
        let r = ride_indices(RideAxis::Lateral, &f, &s);
        assert!((r.a_rms - amp / 2f64.sqrt()).abs() < 1e-9);
        assert!((r.a_w / (wd(f0).norm() * amp / 2f64.sqrt()) - 1.0).abs() < 1e-4);
        let wz = (sperling_lateral(f0).powi(2) * amp * amp / 2.0 * 1e4).powf(0.15);
        assert!((r.wz.expect("lateral Wz") / wz - 1.0).abs() < 1e-4);
    }

    /// A vertical output gets Wb and Sperling's vertical factor. Expected
    /// values: |Wb| at the ISO 8041 reference frequency 100 rad/s is 0.8126
    /// (ISO 8041 Table 3.1 reference values, as quoted in comfort_time's
    /// module docs; 4 digits, tolerance half a unit in the last); the
    /// vertical Sperling factor is the lateral 0.737 over 1.25 (module docs;
    /// the vertical 0.588 of the literature within 0.3 %), so for one
    /// narrow-band PSD Wz_vert / Wz_lat = (1/1.25)^0.3 = 0.93520 exactly.
    #[test]
    fn vertical_gets_wb_and_the_vertical_sperling_factor() {
        let axis = RideAxis::of(DofKind::Z).expect("vertical");
        assert_eq!(axis, RideAxis::Vertical);
        assert_eq!(axis.weighting().name, "Wb");
        let (f0, width, amp) = (100.0 / (2.0 * PI), 1e-4, 0.3);
        let f: Vec<f64> = (0..=200).map(|i| f0 - width / 2.0 + width * i as f64 / 200.0).collect();
        let s: Vec<f64> = f.iter().map(|_| amp * amp / 2.0 / width).collect();
        let v = ride_indices(axis, &f, &s);
        let l = ride_indices(RideAxis::Lateral, &f, &s);
        assert_eq!(v.weighting, "Wb");
        assert!((v.a_w / (amp / 2f64.sqrt()) - 0.8126).abs() < 0.5e-4 * 1.01, "|Wb| {}", v.a_w / (amp / 2f64.sqrt()));
        assert!((l.a_w / (amp / 2f64.sqrt()) - 0.1261).abs() < 0.5e-4 * 1.01);
        let ratio = v.wz.expect("vertical Wz") / l.wz.expect("lateral Wz");
        assert!((ratio - 0.8f64.powf(0.3)).abs() < 1e-12, "ratio {ratio}");
        assert!((SPERLING_VERTICAL - 0.588).abs() / 0.588 < 3e-3);
    }

    /// Angles get no ride index, and longitudinal gets Wd but no Sperling.
    #[test]
    fn angular_and_longitudinal_refusals_say_why() {
        for d in [DofKind::Roll, DofKind::Pitch, DofKind::Yaw] {
            let e = RideAxis::of(d).expect_err("angle");
            assert!(e.contains("no ride index") && e.contains(d.word()), "{e}");
        }
        let x = RideAxis::of(DofKind::X).expect("x");
        assert_eq!(x.weighting().name, "Wd");
        assert!(x.sperling_factor().expect_err("x").contains("vertical and lateral vibration only"));
        let f = [1.0, 2.0];
        assert_eq!(ride_indices(x, &f, &[1.0, 1.0]).wz, None);
    }
}
