//! Natural cubic smoothing spline (Reinsch 1967) for wheel and rail profiles.
//!
//! The contact search needs the profile height `z(u)` with a continuous
//! slope `z'` (the contact angle) and a continuous curvature `z''` (Newton's
//! method on the tangency condition and the transverse radii). This module
//! fits the natural cubic spline that minimises
//!
//! ```text
//! sum_i w_i (z_i - g(u_i))^2  +  lambda * integral g''(u)^2 du
//! ```
//!
//! over the raw profile points (Reinsch, "Smoothing by spline functions",
//! Numer. Math. 10, 1967, 177-183; the matrix form below is the one of Green
//! & Silverman, *Nonparametric Regression and Generalized Linear Models*,
//! 1994, section 2.3). The knots are the raw points themselves (no
//! resampling, so a design profile given as dense points is reproduced
//! exactly with `lambda = 0`). The result is C2: `g`, `g'`, `g''` are
//! continuous, `g''` is piecewise linear, and `g'' = 0` at both ends
//! ("natural" end conditions).
//!
//! With knots `u_0 < ... < u_{n-1}`, `h_k = u_{k+1} - u_k`, the second
//! derivatives `gamma_j` at the interior knots solve the symmetric
//! pentadiagonal system
//!
//! ```text
//! (R + lambda Q^T W^-1 Q) gamma = Q^T z,        g = z - lambda W^-1 Q gamma
//! ```
//!
//! where `Q` (n x (n-2)) has the columns `(1/h_{j-1}, -1/h_{j-1} - 1/h_j,
//! 1/h_j)` at rows `j-1, j, j+1`, and `R` ((n-2) x (n-2)) is tridiagonal with
//! `R_jj = (h_{j-1} + h_j)/3`, `R_{j,j+1} = h_j/6`. `lambda = 0` is the
//! natural interpolating spline (`g = z`, tridiagonal `R gamma = Q^T z`);
//! `lambda -> infinity` tends to the weighted least-squares straight line.
//!
//! Units: whatever the caller uses; profiles use mm, so `lambda` is in mm^3.
//!
//! Evaluation finds the knot interval through a uniform bucket table (O(1)
//! on average), which matters because the contact search evaluates profiles
//! some 10^5 times for one Delta r(y) function.

/// Why a spline could not be built.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum SplineError {
    /// Fewer than 2 points.
    #[error("a spline needs at least 2 points, got {0}")]
    TooFewPoints(usize),
    #[error("knot {index}: u = {u} does not increase (previous u = {previous}); knots must be strictly increasing")]
    /// Knots out of order.
    NotIncreasing {
        /// Index of the offending knot.
        index: usize,
        /// Its abscissa.
        u: f64,
        /// The previous abscissa.
        previous: f64,
    },
    /// A NaN or infinite value at this index.
    #[error("point {0} is not finite")]
    NotFinite(usize),
    /// Negative or non-finite smoothing parameter.
    #[error("the smoothing parameter must be finite and >= 0, got {0}")]
    BadSmoothing(f64),
    #[error("weight {index} is {weight}; weights must be finite and > 0")]
    /// A weight that is not finite and positive.
    BadWeight {
        /// Index of the weight.
        index: usize,
        /// Its value.
        weight: f64,
    },
    /// Numerical breakdown of the banded solve.
    #[error("the spline system is singular (knots too close for double precision?)")]
    Singular,
}

/// A C2 piecewise-cubic function on `[u_0, u_{n-1}]`.
#[derive(Clone, Debug)]
pub struct CubicSpline {
    knots: Vec<f64>,
    /// Per interval `k`: `[u_k, c0, c1, c2, c3, u_{k+1}]` with
    /// `z = c0 + c1 d + c2 d^2 + c3 d^3`, `d = u - u_k`: the interval's ends
    /// beside its coefficients, so that finding and evaluating an interval
    /// reads one 48-byte record.
    seg: Vec<[f64; 6]>,
    /// Where the interval search starts.
    buckets: Buckets,
    /// The domain `[u_0, u_{n-1}]`.
    lo: f64,
    hi: f64,
}

impl CubicSpline {
    /// The natural interpolating cubic spline through `(u_i, z_i)`.
    pub fn interpolate(u: &[f64], z: &[f64]) -> Result<CubicSpline, SplineError> {
        CubicSpline::smoothing(u, z, None, 0.0)
    }

    /// The natural cubic smoothing spline with parameter `lambda >= 0` and
    /// optional positive weights (default 1). See the module documentation.
    pub fn smoothing(u: &[f64], z: &[f64], w: Option<&[f64]>, lambda: f64) -> Result<CubicSpline, SplineError> {
        let n = u.len().min(z.len());
        if n < 2 {
            return Err(SplineError::TooFewPoints(n));
        }
        if !(lambda.is_finite() && lambda >= 0.0) {
            return Err(SplineError::BadSmoothing(lambda));
        }
        for i in 0..n {
            if !(u[i].is_finite() && z[i].is_finite()) {
                return Err(SplineError::NotFinite(i));
            }
            if i > 0 && u[i] <= u[i - 1] {
                return Err(SplineError::NotIncreasing { index: i, u: u[i], previous: u[i - 1] });
            }
        }
        let weight = |i: usize| w.map_or(1.0, |w| w[i]);
        if let Some(w) = w {
            for (i, &wi) in w.iter().enumerate().take(n) {
                if !(wi.is_finite() && wi > 0.0) {
                    return Err(SplineError::BadWeight { index: i, weight: wi });
                }
            }
        }
        let h: Vec<f64> = (0..n - 1).map(|k| u[k + 1] - u[k]).collect();
        // Interior unknowns gamma_1..gamma_{n-2}, stored at 0..m.
        let m = n.saturating_sub(2);
        let mut gamma = vec![0.0; n];
        let mut g: Vec<f64> = z[..n].to_vec();
        if m > 0 {
            // Bands of A = R + lambda Q^T W^-1 Q: d (diagonal), e (first), f (second).
            let mut d = vec![0.0; m];
            let mut e = vec![0.0; m];
            let mut f = vec![0.0; m];
            let mut rhs = vec![0.0; m];
            for (jj, rj) in rhs.iter_mut().enumerate() {
                let j = jj + 1;
                *rj = (z[j + 1] - z[j]) / h[j] - (z[j] - z[j - 1]) / h[j - 1];
            }
            for jj in 0..m {
                let j = jj + 1;
                let (a, b) = (1.0 / h[j - 1], 1.0 / h[j]);
                let qc = -a - b;
                d[jj] = (h[j - 1] + h[j]) / 3.0
                    + lambda * (a * a / weight(j - 1) + qc * qc / weight(j) + b * b / weight(j + 1));
                if jj + 1 < m {
                    // Column j+1 has 1/h_j at row j and -1/h_j - 1/h_{j+1} at row j+1.
                    let qn = -b - 1.0 / h[j + 1];
                    e[jj] = h[j] / 6.0 + lambda * (qc * b / weight(j) + b * qn / weight(j + 1));
                }
                if jj + 2 < m {
                    f[jj] = lambda * b * (1.0 / h[j + 1]) / weight(j + 1);
                }
            }
            let sol = solve_pentadiagonal(&d, &e, &f, &rhs).ok_or(SplineError::Singular)?;
            gamma[1..=m].copy_from_slice(&sol);
            if lambda > 0.0 {
                for (i, gi) in g.iter_mut().enumerate() {
                    // (Q gamma)_i from the columns i-1, i, i+1 (interior only).
                    let mut qg = 0.0;
                    if i >= 2 {
                        qg += gamma[i - 1] / h[i - 1];
                    }
                    if i >= 1 && i + 1 < n {
                        qg += gamma[i] * (-1.0 / h[i - 1] - 1.0 / h[i]);
                    }
                    if i + 2 < n {
                        qg += gamma[i + 1] / h[i];
                    }
                    *gi -= lambda * qg / weight(i);
                }
            }
        }
        let seg: Vec<[f64; 6]> = (0..n - 1)
            .map(|k| {
                let hk = h[k];
                [
                    u[k],
                    g[k],
                    (g[k + 1] - g[k]) / hk - hk * (2.0 * gamma[k] + gamma[k + 1]) / 6.0,
                    gamma[k] / 2.0,
                    (gamma[k + 1] - gamma[k]) / (6.0 * hk),
                    u[k + 1],
                ]
            })
            .collect();
        let knots = u[..n].to_vec();
        let buckets = Buckets::new(&knots, 8);
        Ok(CubicSpline { lo: knots[0], hi: knots[n - 1], knots, seg, buckets })
    }

    /// The interval `[first, last]` knot on which the spline is defined.
    pub fn domain(&self) -> (f64, f64) {
        (self.lo, self.hi)
    }

    /// The knots (the abscissae of the fitted points).
    pub fn knots(&self) -> &[f64] {
        &self.knots
    }

    /// Bounds `(min, max)` of `g` over the domain: each interval's cubic at
    /// its ends and where its slope vanishes inside, widened by 1e-9 of the
    /// largest value (plus 1e-9) to cover the round-off of those values and
    /// of `eval`.
    pub fn value_bounds(&self) -> (f64, f64) {
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for &[u0, c0, c1, c2, c3, u1] in &self.seg {
            let h = u1 - u0;
            let at = |d: f64| c0 + d * (c1 + d * (c2 + d * c3));
            let mut ds = vec![0.0, h];
            // Roots of c1 + 2 c2 d + 3 c3 d^2 in (0, h).
            if c3 != 0.0 {
                let disc = c2 * c2 - 3.0 * c3 * c1;
                if disc >= 0.0 {
                    let r = disc.sqrt();
                    ds.extend([(-c2 - r) / (3.0 * c3), (-c2 + r) / (3.0 * c3)]);
                }
            } else if c2 != 0.0 {
                ds.push(-c1 / (2.0 * c2));
            }
            for d in ds.into_iter().filter(|d| *d >= 0.0 && *d <= h) {
                let g = at(d);
                lo = lo.min(g);
                hi = hi.max(g);
            }
        }
        let margin = 1e-9 * (1.0 + lo.abs().max(hi.abs()));
        (lo - margin, hi + margin)
    }

    /// `[g(u), g'(u), g''(u)]`, or `None` outside the domain (no extrapolation:
    /// a profile has no surface beyond its last point).
    #[inline]
    pub fn eval(&self, u: f64) -> Option<[f64; 3]> {
        if !(u >= self.lo && u <= self.hi) {
            return None;
        }
        // The bucket's interval, then forward to the one holding u. Buckets
        // are narrower than most intervals, so the step is 0 or 1, taken
        // without a branch (whose outcome the search's scan order makes
        // unpredictable); the loop after it is for the rare bucket with two
        // knots. The last interval is closed at the domain's end.
        let mut k = self.buckets.start(u);
        let last = self.seg.len() - 1;
        k = (k + usize::from(self.seg[k][5] <= u)).min(last);
        while k < last && self.seg[k][5] <= u {
            k += 1;
        }
        // A bucket edge rounded past `u` can start one interval late.
        while k > 0 && self.seg[k][0] > u {
            k -= 1;
        }
        let [u0, c0, c1, c2, c3, _] = self.seg[k];
        let d = u - u0;
        Some([c0 + d * (c1 + d * (c2 + d * c3)), c1 + d * (2.0 * c2 + 3.0 * d * c3), 2.0 * c2 + 6.0 * d * c3])
    }
}

/// A uniform division of `[x_0, x_{n-1}]` into buckets, each knowing the
/// interval `k` (`x_k <= x < x_{k+1}`, `k <= n - 2`) that holds its left
/// edge: where the search for the interval of a point starts, O(1) on
/// average for the profile and `Delta r` samples. A bucket edge rounded past
/// the point can start the search one interval late, so callers check both
/// ways.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Buckets {
    first: Vec<u32>,
    x0: f64,
    scale: f64,
}

impl Buckets {
    /// `per_interval` buckets per interval on average over the increasing
    /// `x` (at least 2 points).
    pub(crate) fn new(x: &[f64], per_interval: usize) -> Buckets {
        let n = x.len();
        let nb = per_interval * n;
        let scale = nb as f64 / (x[n - 1] - x[0]);
        let mut first = Vec::with_capacity(nb + 1);
        let mut k = 0usize;
        for b in 0..=nb {
            let xb = x[0] + b as f64 / scale;
            while k + 2 < n && x[k + 1] <= xb {
                k += 1;
            }
            first.push(k as u32);
        }
        Buckets { first, x0: x[0], scale }
    }

    /// The interval to start the search for `x` from (the first or last
    /// bucket's for `x` outside the range or NaN).
    #[inline]
    pub(crate) fn start(&self, x: f64) -> usize {
        // The conversion through i32 saturates (negative and NaN give 0)
        // and is one instruction, against several for `as usize`.
        let b = ((x - self.x0) * self.scale) as i32;
        self.first[(b.max(0) as usize).min(self.first.len() - 1)] as usize
    }
}

/// Solves the symmetric positive-definite pentadiagonal system with diagonal
/// `d`, first off-diagonal `e` (`A[j, j+1]`) and second `f` (`A[j, j+2]`) by
/// LDL^T. `None` if a pivot is not positive (the system is SPD in exact
/// arithmetic, so this only flags numerical breakdown).
fn solve_pentadiagonal(d: &[f64], e: &[f64], f: &[f64], b: &[f64]) -> Option<Vec<f64>> {
    let m = d.len();
    let mut dd = vec![0.0; m];
    let mut l1 = vec![0.0; m];
    let mut l2 = vec![0.0; m];
    for j in 0..m {
        let mut dj = d[j];
        if j >= 1 {
            dj -= l1[j - 1] * l1[j - 1] * dd[j - 1];
        }
        if j >= 2 {
            dj -= l2[j - 2] * l2[j - 2] * dd[j - 2];
        }
        if !(dj > 0.0 && dj.is_finite()) {
            return None;
        }
        dd[j] = dj;
        let mut ej = e[j];
        if j >= 1 {
            ej -= l1[j - 1] * l2[j - 1] * dd[j - 1];
        }
        l1[j] = ej / dj;
        l2[j] = f[j] / dj;
    }
    let mut x = b.to_vec();
    for j in 0..m {
        if j >= 1 {
            x[j] -= l1[j - 1] * x[j - 1];
        }
        if j >= 2 {
            x[j] -= l2[j - 2] * x[j - 2];
        }
    }
    for j in 0..m {
        x[j] /= dd[j];
    }
    for j in (0..m).rev() {
        if j + 1 < m {
            x[j] -= l1[j] * x[j + 1];
        }
        if j + 2 < m {
            x[j] -= l2[j] * x[j + 2];
        }
    }
    Some(x)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grid(a: f64, b: f64, n: usize) -> Vec<f64> {
        (0..n).map(|i| a + (b - a) * i as f64 / (n - 1) as f64).collect()
    }

    #[test]
    fn interpolates_and_is_exact_for_straight_lines() {
        // A natural cubic spline reproduces a straight line exactly (gamma = 0
        // solves the system), on non-uniform knots too.
        let u = vec![-3.0, -1.0, 0.5, 0.7, 2.0, 5.0];
        let z: Vec<f64> = u.iter().map(|x| 0.05 * x - 1.0).collect();
        let s = CubicSpline::interpolate(&u, &z).unwrap();
        for x in grid(-3.0, 5.0, 97) {
            let [g, g1, g2] = s.eval(x).unwrap();
            assert!((g - (0.05 * x - 1.0)).abs() < 1e-14, "{x}");
            assert!((g1 - 0.05).abs() < 1e-14);
            assert!(g2.abs() < 1e-13);
        }
        for (ui, zi) in u.iter().zip(&z) {
            assert!((s.eval(*ui).unwrap()[0] - zi).abs() < 1e-15);
        }
        assert!(s.eval(5.000001).is_none() && s.eval(-3.1).is_none());
    }

    #[test]
    fn converges_to_a_circle_at_fourth_order() {
        // Interpolation error of a cubic spline is O(h^4) in the value and
        // O(h^3) in the slope away from the ends (de Boor, A Practical Guide to
        // Splines, ch. IV). Halving h must cut the interior error by ~16.
        let r = 100.0;
        let f = |x: f64| -(r - (r * r - x * x).sqrt());
        let err = |n: usize| {
            let u = grid(-50.0, 50.0, n);
            let z: Vec<f64> = u.iter().map(|&x| f(x)).collect();
            let s = CubicSpline::interpolate(&u, &z).unwrap();
            grid(-30.0, 30.0, 601).iter().map(|&x| (s.eval(x).unwrap()[0] - f(x)).abs()).fold(0.0, f64::max)
        };
        let (e1, e2) = (err(101), err(201));
        assert!(e1 < 1e-6, "{e1}");
        assert!(e1 / e2 > 12.0 && e1 / e2 < 20.0, "{e1} {e2}");
    }

    #[test]
    fn continuity_of_value_slope_and_curvature_at_knots() {
        let u = vec![0.0, 0.3, 1.0, 1.1, 2.5, 3.0, 4.2];
        let z = vec![0.0, 0.2, -0.4, 0.1, 0.3, 1.0, 0.2];
        for lambda in [0.0, 0.05] {
            let s = CubicSpline::smoothing(&u, &z, None, lambda).unwrap();
            for &k in &u[1..u.len() - 1] {
                let (a, b) = (s.eval(k - 1e-9).unwrap(), s.eval(k + 1e-9).unwrap());
                for i in 0..3 {
                    assert!((a[i] - b[i]).abs() < 1e-6, "knot {k}, derivative {i}: {a:?} {b:?}");
                }
            }
            let (lo, hi) = s.domain();
            assert!(s.eval(lo).unwrap()[2].abs() < 1e-12 && s.eval(hi).unwrap()[2].abs() < 1e-12);
        }
    }

    #[test]
    fn smoothing_tends_to_the_regression_line_and_reduces_roughness() {
        let u = grid(0.0, 10.0, 41);
        // Deterministic "noise": a fast alternating term on a straight line.
        let z: Vec<f64> = u.iter().enumerate().map(|(i, x)| 0.3 * x + if i % 2 == 0 { 0.01 } else { -0.01 }).collect();
        let rough = |s: &CubicSpline| grid(0.0, 10.0, 2001).iter().map(|&x| s.eval(x).unwrap()[2].powi(2)).sum::<f64>();
        let s0 = CubicSpline::smoothing(&u, &z, None, 0.0).unwrap();
        let s1 = CubicSpline::smoothing(&u, &z, None, 1.0).unwrap();
        let s_inf = CubicSpline::smoothing(&u, &z, None, 1e9).unwrap();
        assert!(rough(&s1) < 1e-3 * rough(&s0));
        // Least-squares line of the data: the alternating term has zero mean
        // but a small correlation with u (41 points, first and last +0.01).
        let n = u.len() as f64;
        let (mu, mz) = (u.iter().sum::<f64>() / n, z.iter().sum::<f64>() / n);
        let sxy: f64 = u.iter().zip(&z).map(|(a, b)| (a - mu) * (b - mz)).sum();
        let sxx: f64 = u.iter().map(|a| (a - mu).powi(2)).sum();
        let slope = sxy / sxx;
        let icpt = mz - slope * mu;
        for x in [0.0, 2.5, 7.0, 10.0] {
            assert!((s_inf.eval(x).unwrap()[0] - (icpt + slope * x)).abs() < 1e-6, "{x}");
        }
    }

    #[test]
    fn the_bucket_lookup_finds_the_interval_of_a_linear_search() {
        // Knots as uneven as a rail file's (0.1 mm, then two 1e-6 mm apart,
        // then 0.45 mm): every query, at, next to and between the knots, is
        // evaluated on the interval a linear search finds (the last one
        // closed at the end), bit for bit.
        let mut u: Vec<f64> = (0..40).map(|i| 0.1 * i as f64).collect();
        u.extend([3.9 + 1e-6, 3.9 + 2e-6]);
        u.extend((1..30).map(|i| 3.9 + 2e-6 + 0.45 * i as f64));
        let z: Vec<f64> = u.iter().map(|x| (0.7 * x).sin()).collect();
        let s = CubicSpline::interpolate(&u, &z).unwrap();
        let (lo, hi) = s.domain();
        let mut queries: Vec<f64> = u.clone();
        queries.extend(u.iter().flat_map(|x| [x + 1e-12, x - 1e-12, x + 3e-7]));
        queries.extend((0..=4000).map(|k| lo + (hi - lo) * k as f64 / 4000.0));
        for x in queries.into_iter().filter(|x| *x >= lo && *x <= hi) {
            let k = (0..s.seg.len()).rfind(|&k| s.seg[k][0] <= x).unwrap();
            let [u0, c0, c1, c2, c3, _] = s.seg[k];
            let d = x - u0;
            let want = [c0 + d * (c1 + d * (c2 + d * c3)), c1 + d * (2.0 * c2 + 3.0 * d * c3), 2.0 * c2 + 6.0 * d * c3];
            assert_eq!(s.eval(x), Some(want), "u = {x}");
        }
    }

    #[test]
    fn value_bounds_hold_the_spline_and_are_tight() {
        // Extremes inside intervals (a sine over a few knots) and at the
        // ends: every value on a fine grid lies within the bounds, which are
        // within 1e-6 of the sampled extremes.
        let u = grid(0.0, 10.0, 9);
        let z: Vec<f64> = u.iter().map(|x| (1.3 * x).sin() + 0.1 * x).collect();
        let s = CubicSpline::interpolate(&u, &z).unwrap();
        let (lo, hi) = s.value_bounds();
        let vals: Vec<f64> = grid(0.0, 10.0, 100_001).iter().map(|&x| s.eval(x).unwrap()[0]).collect();
        let (vmin, vmax) = vals.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| (a.min(v), b.max(v)));
        assert!(lo <= vmin && hi >= vmax, "{lo} {hi} against {vmin} {vmax}");
        assert!(vmin - lo < 1e-6 && hi - vmax < 1e-6, "{lo} {hi} against {vmin} {vmax}");
    }

    #[test]
    fn rejects_bad_input() {
        assert_eq!(CubicSpline::interpolate(&[1.0], &[0.0]).unwrap_err(), SplineError::TooFewPoints(1));
        assert!(matches!(
            CubicSpline::interpolate(&[0.0, 1.0, 1.0], &[0.0, 0.0, 0.0]),
            Err(SplineError::NotIncreasing { index: 2, .. })
        ));
        assert!(matches!(CubicSpline::interpolate(&[0.0, f64::NAN], &[0.0, 0.0]), Err(SplineError::NotFinite(1))));
        assert!(matches!(
            CubicSpline::smoothing(&[0.0, 1.0], &[0.0, 0.0], None, -1.0),
            Err(SplineError::BadSmoothing(_))
        ));
    }
}
