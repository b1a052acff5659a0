//! Equivalent conicity `tan(gamma_e)` from a rolling-radius-difference
//! function `Delta r(y)`, by the method of EN 15302 (and its predecessor
//! UIC 519): the integration of the wheelset's kinematic (Klingel) motion,
//! plus two named alternatives.
//!
//! # EN 15302 method (integration of the kinematic motion)
//!
//! A free wheelset rolling at zero creep follows Klingel's kinematic
//! equations (x distance along the track, `psi` yaw, nose right positive, `y`
//! right positive, `2 e0` the distance between the contact points, `r0` the
//! nominal rolling radius):
//!
//! ```text
//! dy/dx = psi,      dpsi/dx = -Delta r(y) / (2 e0 r0)
//!  =>   y'' = -Delta r(y) / (2 e0 r0).
//! ```
//!
//! With `S(y) = integral_{y0}^{y} Delta r dt`, measured from the zero `y0`
//! of `Delta r` (the centre of the motion: the standard's step for
//! asymmetric pairs, where `Delta r(0) != 0`), energy conservation gives
//! `y'^2 = (C - S(y)) / (e0 r0)`. The motion oscillates between the turning
//! points `y1 < y0 < y2` with `S(y1) = S(y2) = C`; the amplitude is
//! `y_hat = (y2 - y1)/2` and the wavelength
//!
//! ```text
//! L = 2 sqrt(e0 r0) integral_{y1}^{y2} dy / sqrt(C - S(y)).
//! ```
//!
//! The equivalent conicity is the cone giving the same wavelength by
//! Klingel's formula `L = 2 pi sqrt(e0 r0 / tan(gamma_e))`:
//! `tan(gamma_e) = (2 pi / L)^2 e0 r0`. For `Delta r = 2 lambda y` (a cone
//! on knife-edge rails) it returns `lambda` for every amplitude.
//!
//! The standard's text was not available here. The steps follow the
//! description in the README of the open EN 15302 benchmark program
//! github.com/criogenox/B_ECC-Equivalent-Conicity-Calculation (Annex B: the
//! zero of `Delta r`, `S(y) = -integral Delta r dy`, `psi^2 = (-2/(e r0))
//! (integral Delta r dy - C)` with `e` the distance between the contact
//! points, `x = integral dy/psi`; reference tolerance
//! `+- min(0.05, 0.5 tan gamma_e)` of Annex F), which agrees with the
//! derivation above.
//!
//! Numerics: `Delta r` is piecewise linear between its samples (jumps are
//! samples ~1e-9 mm apart), so `S` is exact (piecewise quadratic) and the
//! turning points are roots of quadratics; `C` is found by bisection on
//! `y2(C) - y1(C) = 2 y_hat`; the integral is split at `y0`, each half in
//! `y = y0 + (yt - y0) sin t`, which removes the inverse-square-root
//! singularity at the turning point `yt`, by adaptive 5-point
//! Gauss-Legendre.
//!
//! Special cases of `Delta r` (the centre `y0` is the zero crossing nearest
//! `y = 0`, [`DeltaR::centre`]): where `Delta r` is zero over an interval
//! (a hollow tread on which neither contact moves, EN 15302 case E4) the
//! centre is its middle; where `Delta r` falls through its zero (negative
//! conicity) the centre is unstable. In both a kinematic oscillation about
//! the centre exists only above a smallest amplitude; below it the result
//! is [`ConicityError::NoOscillation`] (EN 15302 Annex E reports 0).
//!
//! # Linear regression (EN 15302 Annex C)
//!
//! The least-squares straight line through `Delta r(y)` on
//! `[y0 - y_hat, y0 + y_hat]` (uniform weight, 2001 points); `tan(gamma_e)`
//! = half its slope. The interval and weighting are this module's reading;
//! the annex text was not checked.
//!
//! # Harmonic linearisation
//!
//! The describing function of `Delta r` for a sinusoidal motion
//! `y = y0 + y_hat sin(theta)`: the first Fourier coefficient,
//! `tan(gamma_e) = (1/(2 pi y_hat)) integral_0^{2 pi} Delta r(y0 + y_hat sin theta) sin theta d theta`
//! (4096-point trapezoidal rule). It equals `lambda` for a cone.
//!
//! Units: mm for `y`, `Delta r`, `r0`, `e0`; the wavelength in mm.

use super::spline::Buckets;
use std::f64::consts::PI;

/// Why an equivalent conicity could not be computed.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum ConicityError {
    /// The samples are not a function of increasing `y`.
    #[error("Delta r(y): {0}")]
    BadFunction(String),
    /// `Delta r` has no zero in the sampled range (from, to, mm).
    #[error("Delta r(y) has no zero in y = {0} .. {1} mm: the wheelset has no centre to oscillate about")]
    NoZero(f64, f64),
    /// `Delta r` falls through its zero (at this `y`, mm).
    #[error("Delta r(y) decreases through its zero at y0 = {0:.4} mm (negative conicity): no kinematic oscillation")]
    Negative(f64),
    /// No kinematic oscillation of this amplitude about an unstable centre
    /// (`Delta r` falls through its zero there; see [`equivalent_conicity`]).
    #[error("no kinematic oscillation of amplitude {amplitude} mm about y0 = {y0:.4} mm: the smallest oscillation about it has amplitude {smallest:.4} mm ({})", if *rising { "Delta r is zero over an interval about y0" } else { "Delta r falls through its zero there: negative conicity" })]
    NoOscillation {
        /// Requested amplitude, mm.
        amplitude: f64,
        /// Smallest amplitude of an oscillation about `y0`, mm.
        smallest: f64,
        /// The centre, mm.
        y0: f64,
        /// Whether `Delta r` rises through the centre (a zero interval) or falls.
        rising: bool,
    },
    #[error("amplitude {amplitude} mm: the Delta r table (y = {lo} .. {hi} mm) allows at most {max:.4} mm about y0 = {y0:.4} mm")]
    /// The motion would leave the sampled range.
    AmplitudeTooLarge {
        /// Requested amplitude, mm.
        amplitude: f64,
        /// Sampled range, mm.
        lo: f64,
        /// Sampled range, mm.
        hi: f64,
        /// Largest amplitude the table allows, mm.
        max: f64,
        /// Centre of the motion, mm.
        y0: f64,
    },
    #[error("{what} must be finite and positive, got {value}")]
    /// A parameter that is not finite and positive.
    BadParameter {
        /// Which parameter.
        what: &'static str,
        /// Its value.
        value: f64,
    },
}

/// Values of `|Delta r|` at or below this (mm) count as zero when the centre
/// of the motion is sought ([`DeltaR::centre`]): 1 nm, a tenth of the
/// 0.01 um resolution of the EN 15302 reference profiles and far above the
/// round-off of the contact search (1e-11 mm).
pub const ZERO_TOLERANCE_MM: f64 = 1e-6;

/// A rolling-radius-difference function, piecewise linear between samples
/// (the type serves any sampled function of `y`, e.g. the roll, for
/// [`first_harmonic`]).
#[derive(Clone, Debug, PartialEq)]
pub struct DeltaR {
    y: Vec<f64>,
    dr: Vec<f64>,
    /// `S` at the samples, integrated from the first sample.
    s: Vec<f64>,
    /// Where the segment search starts (2 buckets per segment; the
    /// conicity integrals look up some 10^5 points).
    buckets: Buckets,
}

/// The equivalent conicity at one amplitude, by the three methods.
#[derive(Clone, Debug, PartialEq)]
pub struct Conicity {
    /// Amplitude `y_hat = (y2 - y1)/2`, mm.
    pub amplitude: f64,
    /// Zero of `Delta r`, the centre of the motion, mm.
    pub centre: f64,
    /// Turning points of the kinematic motion, mm.
    pub turning: (f64, f64),
    /// Wavelength of the kinematic motion, mm.
    pub wavelength: f64,
    /// EN 15302 (kinematic-motion integration) `tan(gamma_e)`.
    pub tan_gamma_e: f64,
    /// Linear-regression value (half the slope of the fitted line).
    pub regression: f64,
    /// Harmonic-linearisation (describing-function) value.
    pub harmonic: f64,
}

impl DeltaR {
    /// From `(y, Delta r)` samples in mm with strictly increasing `y`.
    pub fn new(samples: &[(f64, f64)]) -> Result<DeltaR, ConicityError> {
        if samples.len() < 2 {
            return Err(ConicityError::BadFunction(format!("needs at least 2 samples, got {}", samples.len())));
        }
        for (k, w) in samples.windows(2).enumerate() {
            if !(w[1].0 > w[0].0) {
                return Err(ConicityError::BadFunction(format!(
                    "y must increase: sample {} has y = {} after {}",
                    k + 1,
                    w[1].0,
                    w[0].0
                )));
            }
        }
        if samples.iter().any(|p| !(p.0.is_finite() && p.1.is_finite())) {
            return Err(ConicityError::BadFunction("a sample is not finite".into()));
        }
        let y: Vec<f64> = samples.iter().map(|p| p.0).collect();
        let dr: Vec<f64> = samples.iter().map(|p| p.1).collect();
        let mut s = vec![0.0; y.len()];
        for k in 1..y.len() {
            s[k] = s[k - 1] + 0.5 * (dr[k] + dr[k - 1]) * (y[k] - y[k - 1]);
        }
        let buckets = Buckets::new(&y, 2);
        Ok(DeltaR { y, dr, s, buckets })
    }

    /// The sampled range of `y`, mm.
    pub fn range(&self) -> (f64, f64) {
        (self.y[0], self.y[self.y.len() - 1])
    }

    /// The segment `k` (`y_k <= y < y_{k+1}`, the last one closed; the first
    /// or last for `y` outside the range): the last `k <= n - 2` with
    /// `y_k <= y`, found from the bucket of `y` forwards.
    fn segment(&self, y: f64) -> usize {
        let last = self.y.len() - 2;
        let mut k = self.buckets.start(y);
        while k > 0 && self.y[k] > y {
            k -= 1;
        }
        while k < last && self.y[k + 1] <= y {
            k += 1;
        }
        k
    }

    /// `Delta r(y)` (linear between samples), `None` outside the range.
    pub fn eval(&self, y: f64) -> Option<f64> {
        let (lo, hi) = self.range();
        if !(y >= lo && y <= hi) {
            return None;
        }
        let k = self.segment(y);
        let t = (y - self.y[k]) / (self.y[k + 1] - self.y[k]);
        Some(self.dr[k] + t * (self.dr[k + 1] - self.dr[k]))
    }

    /// `integral_{a}^{b} Delta r` for `a, b` in the range, exact for the
    /// piecewise-linear function, without the cancellation of
    /// `integral(b) - integral(a)` when `a` and `b` are close: the ends are
    /// integrated within their own segments, the whole segments between
    /// them from the cumulative sums.
    fn between(&self, a: f64, b: f64) -> f64 {
        if a > b {
            return -self.between(b, a);
        }
        let (ka, kb) = (self.segment(a), self.segment(b));
        let slope = |k: usize| (self.dr[k + 1] - self.dr[k]) / (self.y[k + 1] - self.y[k]);
        // The integral over [y_k + p, y_k + q] within segment k:
        // (q - p) (dr_k + m (p + q)/2), exact for the linear piece.
        let local = |k: usize, p: f64, q: f64| (q - p) * (self.dr[k] + 0.5 * slope(k) * (p + q));
        if ka == kb {
            return local(ka, a - self.y[ka], b - self.y[ka]);
        }
        let head = local(ka, a - self.y[ka], self.y[ka + 1] - self.y[ka]);
        let tail = local(kb, 0.0, b - self.y[kb]);
        head + (self.s[kb] - self.s[ka + 1]) + tail
    }

    /// `integral_{y_first}^{y} Delta r`, exact for the piecewise-linear function.
    fn integral(&self, y: f64) -> f64 {
        let k = self.segment(y);
        let h = self.y[k + 1] - self.y[k];
        let t = y - self.y[k];
        self.s[k] + self.dr[k] * t + (self.dr[k + 1] - self.dr[k]) * t * t / (2.0 * h)
    }

    /// The zero of `Delta r` nearest `y = 0` where it increases, mm.
    pub fn zero(&self) -> Result<f64, ConicityError> {
        match self.centre()? {
            (y0, true) => Ok(y0),
            (y0, false) => Err(ConicityError::Negative(y0)),
        }
    }

    /// The centre of the kinematic motion (mm) and whether `Delta r` rises
    /// through it (`false`: it falls, negative conicity there; see
    /// [`equivalent_conicity`]). The centre is the zero crossing of `Delta
    /// r` nearest `y = 0`; where `Delta r` is zero over an interval (within
    /// [`ZERO_TOLERANCE_MM`]: a hollow tread on which neither contact moves
    /// over some shifts, EN 15302 case E4) the crossing is that interval and
    /// the centre its midpoint. Zeros that `Delta r` only touches (the same
    /// sign on both sides) are not crossings.
    pub fn centre(&self) -> Result<(f64, bool), ConicityError> {
        let n = self.y.len();
        let zero = |k: usize| self.dr[k].abs() <= ZERO_TOLERANCE_MM;
        // (from, to, sign left, sign right) of each crossing.
        let mut crossings: Vec<(f64, f64, f64, f64)> = Vec::new();
        let mut k = 0;
        while k < n {
            if zero(k) {
                let i = k;
                while k + 1 < n && zero(k + 1) {
                    k += 1;
                }
                if i > 0 && k + 1 < n {
                    crossings.push((self.y[i], self.y[k], self.dr[i - 1].signum(), self.dr[k + 1].signum()));
                }
            } else if k + 1 < n && !zero(k + 1) && self.dr[k] * self.dr[k + 1] < 0.0 {
                let (a, b) = (self.dr[k], self.dr[k + 1]);
                let y0 = self.y[k] + a / (a - b) * (self.y[k + 1] - self.y[k]);
                crossings.push((y0, y0, a.signum(), b.signum()));
            }
            k += 1;
        }
        let distance = |c: &(f64, f64, f64, f64)| if c.0 <= 0.0 && c.1 >= 0.0 { 0.0 } else { c.0.abs().min(c.1.abs()) };
        let (lo, hi) = self.range();
        crossings
            .iter()
            .filter(|c| c.2 != c.3)
            .min_by(|a, b| distance(a).total_cmp(&distance(b)))
            .map(|c| (0.5 * (c.0 + c.1), c.3 > 0.0))
            .ok_or(ConicityError::NoZero(lo, hi))
    }

    /// `integral_{y0}^{yt} dy / sqrt(C - (S(y) - s0))` (its absolute value)
    /// from the centre `y0` to a turning point `yt`. With `y = y0 + (yt - y0)
    /// sin t` the inverse-square-root end at `yt` becomes regular; the
    /// integrand is peaked at `y0` when `C` is small against the barrier of
    /// an unstable centre, so the rule is adaptive: 5-point Gauss-Legendre
    /// on 16 panels of `[0, pi/2]`, a panel halved (to depth 30, at most 20,000
    /// halvings in all) until its
    /// halves agree with it to 1e-11 of the whole integral times the
    /// panel's share of the interval.
    fn quarter(&self, y0: f64, s0: f64, c: f64, yt: f64) -> f64 {
        let d = yt - y0;
        // C - S = S(yt) - S(y), integrated between the two points
        // (`between`), not as a small difference of the cumulative sums.
        let _ = (s0, c);
        let f = |t: f64| {
            let (sn, cs) = t.sin_cos();
            let gap = self.between(y0 + d * sn, yt);
            if gap > 0.0 {
                d.abs() * cs / gap.sqrt()
            } else {
                0.0
            }
        };
        let (nodes, weights) = gauss5();
        let g5 = |a: f64, b: f64| {
            let (m, h) = (0.5 * (a + b), 0.5 * (b - a));
            nodes.iter().zip(&weights).map(|(x, w)| w * h * f(m + h * x)).sum::<f64>()
        };
        // `budget` bounds the panels halved over the whole integral (a
        // discontinuous integrand, e.g. at a jump of Delta r, never meets
        // the tolerance in its panel).
        fn adapt(
            g5: &dyn Fn(f64, f64) -> f64,
            (a, b): (f64, f64),
            whole: f64,
            tol: f64,
            depth: u32,
            budget: &mut u32,
        ) -> f64 {
            let m = 0.5 * (a + b);
            let (l, r) = (g5(a, m), g5(m, b));
            if depth >= 30 || *budget == 0 || (l + r - whole).abs() <= tol * (b - a) {
                l + r
            } else {
                *budget -= 1;
                adapt(g5, (a, m), l, tol, depth + 1, budget) + adapt(g5, (m, b), r, tol, depth + 1, budget)
            }
        }
        let panels = 16;
        let dt = 0.5 * PI / panels as f64;
        let coarse: Vec<f64> = (0..panels).map(|k| g5(k as f64 * dt, (k + 1) as f64 * dt)).collect();
        let tol = 1e-11 * coarse.iter().sum::<f64>().abs() / (0.5 * PI);
        let mut budget = 20_000;
        coarse
            .iter()
            .enumerate()
            .map(|(k, &w)| adapt(&g5, (k as f64 * dt, (k + 1) as f64 * dt), w, tol, 0, &mut budget))
            .sum()
    }

    /// The first `y` beyond `y0` in direction `dir` (+1/-1) where
    /// `S(y) - S(y0) >= c`, or `None` if the table ends first.
    fn turning_point(&self, y0: f64, s0: f64, c: f64, dir: f64) -> Option<f64> {
        let n = self.y.len();
        let k0 = self.segment(y0);
        let target = s0 + c;
        let solve_in = |k: usize| -> Option<f64> {
            // S(y_k + t) = s_k + dr_k t + (dr_{k+1} - dr_k) t^2 / (2 h) = target.
            let h = self.y[k + 1] - self.y[k];
            let (a, b, cc) = ((self.dr[k + 1] - self.dr[k]) / (2.0 * h), self.dr[k], self.s[k] - target);
            let roots = if a.abs() < 1e-300 {
                vec![-cc / b]
            } else {
                let disc = b * b - 4.0 * a * cc;
                if disc < 0.0 {
                    return None;
                }
                let sq = disc.sqrt();
                // Numerically stable pair.
                let q = -0.5 * (b + b.signum() * sq);
                let mut r = vec![q / a];
                if q != 0.0 {
                    r.push(cc / q);
                }
                r
            };
            let lo = if dir > 0.0 && k == k0 { y0 - self.y[k] } else { 0.0 };
            let hi = if dir < 0.0 && k == k0 { y0 - self.y[k] } else { h };
            let tol = 1e-12 * h;
            let mut ok: Vec<f64> =
                roots.into_iter().filter(|t| t.is_finite() && *t >= lo - tol && *t <= hi + tol).collect();
            ok.sort_by(|p, q| p.total_cmp(q));
            let t = if dir > 0.0 { ok.first() } else { ok.last() }?;
            Some(self.y[k] + t.clamp(lo, hi))
        };
        if dir > 0.0 {
            for k in k0..n - 1 {
                let end = self.s[k + 1];
                if end >= target {
                    return solve_in(k).or(Some(self.y[k + 1]));
                }
            }
        } else {
            for k in (0..=k0).rev() {
                let end = self.s[k];
                if end >= target {
                    return solve_in(k).or(Some(self.y[k]));
                }
            }
        }
        None
    }
}

/// The equivalent conicity at amplitude `amplitude` (mm) for nominal rolling
/// radius `r0` (mm) and half contact-point spacing `e0` (mm).
///
/// The motion is centred on the zero `y0` of `Delta r` nearest `y = 0`
/// ([`DeltaR::centre`]). Where `Delta r` falls through that zero (negative
/// conicity at the centre, a hollow-worn tread), `y0` is an unstable
/// equilibrium: a kinematic oscillation about it must pass the two
/// neighbouring stable zeros, so it exists only from a smallest amplitude
/// `A_min` up (its wavelength grows without bound as the amplitude falls to
/// `A_min`, and `tan(gamma_e) -> 0`). Below `A_min` the result is
/// [`ConicityError::NoOscillation`]; the EN 15302 Annex E reference results
/// for the hollow wheel (case E4) report these amplitudes as 0.
pub fn equivalent_conicity(dr: &DeltaR, r0: f64, e0: f64, amplitude: f64) -> Result<Conicity, ConicityError> {
    for (what, v) in [
        ("the nominal rolling radius r0 (mm)", r0),
        ("the half contact spacing e0 (mm)", e0),
        ("the amplitude (mm)", amplitude),
    ] {
        if !(v.is_finite() && v > 0.0) {
            return Err(ConicityError::BadParameter { what, value: v });
        }
    }
    let (y0, rising) = dr.centre()?;
    let s0 = dr.integral(y0);
    let (lo, hi) = dr.range();
    let too_large = |max: f64| ConicityError::AmplitudeTooLarge { amplitude, lo, hi, max, y0 };
    // The largest energy level both sides of the table reach.
    let c_max = (dr.s[0] - s0).min(dr.s[dr.s.len() - 1] - s0) * (1.0 - 1e-12);
    let width =
        |c: f64| -> Option<f64> { Some(dr.turning_point(y0, s0, c, 1.0)? - dr.turning_point(y0, s0, c, -1.0)?) };
    let w_max = if c_max > 0.0 { width(c_max).unwrap_or(0.0) } else { 0.0 };
    if !(c_max > 0.0) || w_max < 2.0 * amplitude {
        return Err(too_large(0.5 * w_max));
    }
    // The smallest motion about the centre, at an energy just above S(y0):
    // about 0 for a rising zero crossing; the width of the zero interval or
    // of the unstable well for a flat or falling centre.
    let w_min = width(c_max * 1e-14).unwrap_or(w_max);
    if 2.0 * amplitude <= w_min {
        return Err(ConicityError::NoOscillation { amplitude, smallest: 0.5 * w_min, y0, rising });
    }
    // Bisection on C for y2 - y1 = 2 y_hat (monotone in C).
    let (mut a, mut b) = (0.0, c_max);
    for _ in 0..200 {
        let m = 0.5 * (a + b);
        if m <= a || m >= b {
            break;
        }
        match width(m) {
            Some(w) if w < 2.0 * amplitude => a = m,
            _ => b = m,
        }
    }
    let c = 0.5 * (a + b);
    let (y1, y2) = match (dr.turning_point(y0, s0, c, -1.0), dr.turning_point(y0, s0, c, 1.0)) {
        (Some(p), Some(q)) => (p, q),
        _ => return Err(too_large(0.5 * w_max)),
    };
    // L/2 = sqrt(e0 r0) integral_{y1}^{y2} dy / sqrt(C - S), split at y0.
    let integral = dr.quarter(y0, s0, c, y1) + dr.quarter(y0, s0, c, y2);
    let wavelength = 2.0 * (e0 * r0).sqrt() * integral;
    let tan_gamma_e = (2.0 * PI / wavelength).powi(2) * e0 * r0;
    let regression = regression(dr, y0, amplitude).ok_or_else(|| too_large(0.5 * w_max))?;
    let harmonic = harmonic(dr, y0, amplitude).ok_or_else(|| too_large(0.5 * w_max))?;
    Ok(Conicity { amplitude, centre: y0, turning: (y1, y2), wavelength, tan_gamma_e, regression, harmonic })
}

/// `equivalent_conicity` at each amplitude.
pub fn conicity_curve(dr: &DeltaR, r0: f64, e0: f64, amplitudes: &[f64]) -> Result<Vec<Conicity>, ConicityError> {
    amplitudes.iter().map(|&a| equivalent_conicity(dr, r0, e0, a)).collect()
}

fn regression(dr: &DeltaR, y0: f64, amp: f64) -> Option<f64> {
    let n = 2001;
    let pts: Vec<(f64, f64)> = (0..n)
        .map(|i| {
            let y = y0 - amp + 2.0 * amp * i as f64 / (n - 1) as f64;
            dr.eval(y).map(|d| (y, d))
        })
        .collect::<Option<_>>()?;
    let nf = n as f64;
    let (my, md) = (pts.iter().map(|p| p.0).sum::<f64>() / nf, pts.iter().map(|p| p.1).sum::<f64>() / nf);
    let sxy: f64 = pts.iter().map(|p| (p.0 - my) * (p.1 - md)).sum();
    let sxx: f64 = pts.iter().map(|p| (p.0 - my).powi(2)).sum();
    Some(0.5 * sxy / sxx)
}

fn harmonic(dr: &DeltaR, y0: f64, amp: f64) -> Option<f64> {
    Some(first_harmonic(dr, y0, amp)? / (2.0 * amp))
}

/// The first Fourier sine coefficient of `f` over the motion
/// `y = y0 + a sin(t)`: `(1/pi) integral_0^{2 pi} f(y0 + a sin t) sin t dt`
/// (4096-point trapezoidal rule, spectrally accurate for a smooth `f`);
/// `None` if the motion leaves the sampled range. For `f = k y` it is `k a`.
pub fn first_harmonic(f: &DeltaR, y0: f64, a: f64) -> Option<f64> {
    let n = 4096;
    let mut sum = 0.0;
    for k in 0..n {
        let th = 2.0 * PI * k as f64 / n as f64;
        sum += f.eval(y0 + a * th.sin())? * th.sin();
    }
    Some(sum * 2.0 / n as f64)
}

/// 5-point Gauss-Legendre nodes and weights on [-1, 1] (Abramowitz & Stegun, Table 25.4).
fn gauss5() -> ([f64; 5], [f64; 5]) {
    let a = (5.0 - 2.0 * (10.0f64 / 7.0).sqrt()).sqrt() / 3.0;
    let b = (5.0 + 2.0 * (10.0f64 / 7.0).sqrt()).sqrt() / 3.0;
    let wa = (322.0 + 13.0 * 70.0f64.sqrt()) / 900.0;
    let wb = (322.0 - 13.0 * 70.0f64.sqrt()) / 900.0;
    ([-b, -a, 0.0, a, b], [wb, wa, 128.0 / 225.0, wa, wb])
}

#[cfg(test)]
mod tests {
    use super::*;

    fn linear(lambda: f64, offset: f64) -> DeltaR {
        let s: Vec<(f64, f64)> = (0..=240)
            .map(|i| {
                let y = -12.0 + 0.1 * i as f64;
                (y, 2.0 * lambda * (y - offset))
            })
            .collect();
        DeltaR::new(&s).unwrap()
    }

    #[test]
    fn the_bucketed_segment_search_is_the_binary_search() {
        // Uneven samples (clustered like the states inserted at a jump, and
        // a gap) and query points at, between and beyond the samples, and
        // NaN: the bucket search must give the segment of the binary search
        // it replaced.
        let mut ys: Vec<f64> = (0..200).map(|i| -12.0 + 0.12 * i as f64).collect();
        ys.extend([12.0, 12.0 + 1e-9, 12.0 + 2e-9, 15.0, 15.5, 40.0]);
        let d = DeltaR::new(&ys.iter().map(|&y| (y, 0.01 * y)).collect::<Vec<_>>()).unwrap();
        let binary = |y: f64| ys.partition_point(|&t| t <= y).clamp(1, ys.len() - 1) - 1;
        let mut queries: Vec<f64> = ys.clone();
        queries.extend(ys.iter().map(|y| y + 5e-10));
        queries.extend(ys.iter().map(|y| y - 5e-10));
        queries.extend((0..5000).map(|k| -20.0 + 0.0123 * k as f64));
        queries.extend([f64::NAN, f64::NEG_INFINITY, f64::INFINITY, -1e300, 1e300]);
        for y in queries {
            assert_eq!(d.segment(y), binary(y), "y = {y}");
        }
    }

    #[test]
    fn a_cone_gives_its_slope_by_all_three_methods() {
        // Delta r = 2 lambda y: Klingel's wheelset, tan(gamma_e) = lambda.
        let d = linear(0.05, 0.0);
        for amp in [0.5, 1.0, 3.0, 6.0, 11.0] {
            let c = equivalent_conicity(&d, 460.0, 750.0, amp).unwrap();
            assert!((c.tan_gamma_e - 0.05).abs() < 1e-9, "{amp}: {}", c.tan_gamma_e);
            assert!((c.regression - 0.05).abs() < 1e-12 && (c.harmonic - 0.05).abs() < 1e-12);
            // Klingel wavelength 2 pi sqrt(e0 r0 / lambda) = 116.6 m.
            let l = 2.0 * PI * (750.0 * 460.0 / 0.05f64).sqrt();
            assert!((c.wavelength - l).abs() < 1e-6 * l);
            assert!((c.turning.1 - c.turning.0 - 2.0 * amp).abs() < 1e-9);
        }
    }

    #[test]
    fn an_offset_delta_r_is_centred_on_its_zero() {
        // Different wheel radii shift Delta r; the motion is centred on its zero.
        let d = linear(0.1, 1.5);
        let c = equivalent_conicity(&d, 460.0, 750.0, 3.0).unwrap();
        assert!((c.centre - 1.5).abs() < 1e-12);
        assert!((c.tan_gamma_e - 0.1).abs() < 1e-9 && (c.regression - 0.1).abs() < 1e-12);
    }

    #[test]
    fn a_cubic_delta_r_matches_the_analytic_wavelength() {
        // Delta r = 2 (l y + k y^3): the harmonic value is l + 3 k A^2 / 4 exactly;
        // the integration lies between l and l + k A^2 (S grows faster than the cone).
        let (l, k) = (0.05, 0.002);
        let s: Vec<(f64, f64)> = (0..=24000)
            .map(|i| {
                let y = -12.0 + 0.001 * i as f64;
                (y, 2.0 * (l * y + k * y * y * y))
            })
            .collect();
        let d = DeltaR::new(&s).unwrap();
        let a = 4.0;
        let c = equivalent_conicity(&d, 460.0, 750.0, a).unwrap();
        assert!((c.harmonic - (l + 0.75 * k * a * a)).abs() < 1e-6, "{}", c.harmonic);
        assert!(c.tan_gamma_e > l && c.tan_gamma_e < l + k * a * a, "{}", c.tan_gamma_e);
        // Symmetric: the amplitude's sign does not matter (turning points mirror).
        assert!((c.turning.0 + c.turning.1).abs() < 1e-9);
    }

    #[test]
    fn errors() {
        let d = linear(0.05, 0.0);
        assert!(matches!(equivalent_conicity(&d, 460.0, 750.0, 20.0), Err(ConicityError::AmplitudeTooLarge { .. })));
        assert!(matches!(equivalent_conicity(&d, -1.0, 750.0, 2.0), Err(ConicityError::BadParameter { .. })));
        let neg = DeltaR::new(&[(-1.0, 1.0), (1.0, -1.0)]).unwrap();
        assert!(matches!(neg.zero(), Err(ConicityError::Negative(_))));
        let none = DeltaR::new(&[(-1.0, 1.0), (1.0, 2.0)]).unwrap();
        assert!(matches!(none.zero(), Err(ConicityError::NoZero(..))));
        assert!(DeltaR::new(&[(0.0, 0.0), (0.0, 1.0)]).is_err());
    }
}
