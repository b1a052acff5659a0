//! Tabulated characteristics of suspension elements: a force [N or N m]
//! against a deflection [m or rad], a velocity [m/s or rad/s] or a
//! penetration beyond a clearance, given at knots `x_0 < ... < x_{n-1}`.
//!
//! **Interpolation.** `linear`: the polyline through the knots.
//! `monotone`: the piecewise cubic Hermite interpolant with the slopes of
//! F. N. Fritsch and R. E. Carlson, "Monotone piecewise cubic
//! interpolation", SIAM J. Numer. Anal. 17 (1980) 238-246: start from the
//! three-point slopes (the mean of the neighbouring secants, the secant at
//! the ends), set a knot's slope to 0 where the data turn (the secants on
//! its two sides differ in sign or one is 0), and where
//! `alpha^2 + beta^2 > 9` (`alpha = d_k / Delta_k`, `beta = d_{k+1} / Delta_k`) scale both
//! by `3 / sqrt(alpha^2 + beta^2)`, their sufficient condition for the
//! cubic on `[x_k, x_{k+1}]` to be monotone. The result is C1, monotone
//! wherever the data are, and passes through every knot.
//!
//! **Extrapolation** beyond the first and last knots: `linear` continues
//! with the end slope (the end segment's secant for `linear`, the end
//! knot's Hermite slope for `monotone`); `constant` holds the end value.
//!
//! **Slope at a knot** of a `linear` table (where the polyline has a kink):
//! the mean of the two one-sided slopes, which is also the limit of the
//! describing function of the kink as the amplitude goes to 0.

use std::fmt;

/// How a table is interpolated between its knots (module docs).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Interpolation {
    /// Straight lines between the knots.
    Linear,
    /// Fritsch-Carlson monotone piecewise cubic Hermite.
    Monotone,
}

/// What a table gives beyond its end knots (module docs).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Extrapolation {
    /// Continue with the end slope.
    Linear,
    /// Hold the end value.
    Constant,
}

impl Interpolation {
    /// The name in model files.
    pub fn key(self) -> &'static str {
        match self {
            Interpolation::Linear => "linear",
            Interpolation::Monotone => "monotone",
        }
    }
}

impl Extrapolation {
    /// The name in model files.
    pub fn key(self) -> &'static str {
        match self {
            Extrapolation::Linear => "linear",
            Extrapolation::Constant => "constant",
        }
    }
}

/// A tabulated force characteristic `F = f(x)` (module docs), in SI.
#[derive(Clone, Debug, PartialEq)]
pub struct Characteristic {
    x: Vec<f64>,
    y: Vec<f64>,
    /// Hermite slopes at the knots (`monotone`); the secants' means for `linear` (unused there).
    d: Vec<f64>,
    /// How the table is interpolated.
    pub interpolation: Interpolation,
    /// What it gives beyond its ends.
    pub extrapolation: Extrapolation,
}

/// Why a table is not a characteristic: the index of the offending knot
/// (if one) and the reason.
#[derive(Clone, Debug, PartialEq)]
pub struct TableError {
    /// Index of the knot the error is about, if it is about one.
    pub index: Option<usize>,
    /// What is wrong.
    pub message: String,
}

impl fmt::Display for TableError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.message)
    }
}

impl Characteristic {
    /// A characteristic through the knots `(x_i, y_i)`: at least two,
    /// finite, `x` strictly increasing.
    pub fn new(
        x: Vec<f64>,
        y: Vec<f64>,
        interpolation: Interpolation,
        extrapolation: Extrapolation,
    ) -> Result<Characteristic, TableError> {
        let err = |index: Option<usize>, message: String| TableError { index, message };
        if x.len() != y.len() {
            return Err(err(None, format!("the table has {} abscissae but {} forces", x.len(), y.len())));
        }
        if x.len() < 2 {
            return Err(err(None, format!("a table needs at least 2 points, got {}", x.len())));
        }
        for (i, (a, b)) in x.iter().zip(&y).enumerate() {
            if !(a.is_finite() && b.is_finite()) {
                return Err(err(Some(i), format!("point {i} is not finite")));
            }
            if i > 0 && !(x[i] > x[i - 1]) {
                return Err(err(
                    Some(i),
                    format!(
                        "point {i}: abscissa {} does not increase (previous {}); the abscissae must be strictly increasing",
                        x[i],
                        x[i - 1]
                    ),
                ));
            }
        }
        let d = fritsch_carlson(&x, &y);
        Ok(Characteristic { x, y, d, interpolation, extrapolation })
    }

    /// The knots' abscissae (SI).
    pub fn knots(&self) -> &[f64] {
        &self.x
    }

    /// The knots' forces (SI).
    pub fn forces(&self) -> &[f64] {
        &self.y
    }

    /// Index k of the segment `[x_k, x_{k+1}]` holding `x` (clamped to the ends).
    fn segment(&self, x: f64) -> usize {
        let n = self.x.len();
        self.x.partition_point(|&k| k <= x).saturating_sub(1).min(n - 2)
    }

    /// The slope used beyond the first (`left`) or last knot.
    fn end_slope(&self, left: bool) -> f64 {
        if self.extrapolation == Extrapolation::Constant {
            return 0.0;
        }
        let n = self.x.len();
        match (self.interpolation, left) {
            (Interpolation::Linear, true) => (self.y[1] - self.y[0]) / (self.x[1] - self.x[0]),
            (Interpolation::Linear, false) => (self.y[n - 1] - self.y[n - 2]) / (self.x[n - 1] - self.x[n - 2]),
            (Interpolation::Monotone, true) => self.d[0],
            (Interpolation::Monotone, false) => self.d[n - 1],
        }
    }

    /// `f(x)` [N or N m].
    pub fn value(&self, x: f64) -> f64 {
        let n = self.x.len();
        if x < self.x[0] {
            return self.y[0] + self.end_slope(true) * (x - self.x[0]);
        }
        if x > self.x[n - 1] {
            return self.y[n - 1] + self.end_slope(false) * (x - self.x[n - 1]);
        }
        let k = self.segment(x);
        let (x0, x1, y0, y1) = (self.x[k], self.x[k + 1], self.y[k], self.y[k + 1]);
        let h = x1 - x0;
        match self.interpolation {
            Interpolation::Linear => {
                if x == x0 {
                    y0
                } else if x == x1 {
                    y1
                } else {
                    y0 + (x - x0) * ((y1 - y0) / h)
                }
            }
            Interpolation::Monotone => {
                let t = (x - x0) / h;
                let (t2, t3) = (t * t, t * t * t);
                (2.0 * t3 - 3.0 * t2 + 1.0) * y0
                    + (t3 - 2.0 * t2 + t) * h * self.d[k]
                    + (-2.0 * t3 + 3.0 * t2) * y1
                    + (t3 - t2) * h * self.d[k + 1]
            }
        }
    }

    /// `f'(x)`; at a knot of a `linear` table the mean of the two
    /// one-sided slopes (module docs), at an end knot the mean of the
    /// inner segment's slope and the extrapolation's.
    pub fn slope(&self, x: f64) -> f64 {
        let n = self.x.len();
        if x < self.x[0] {
            return self.end_slope(true);
        }
        if x > self.x[n - 1] {
            return self.end_slope(false);
        }
        match self.interpolation {
            Interpolation::Linear => {
                let secant = |k: usize| (self.y[k + 1] - self.y[k]) / (self.x[k + 1] - self.x[k]);
                match self.x.iter().position(|&k| k == x) {
                    Some(0) => 0.5 * (self.end_slope(true) + secant(0)),
                    Some(i) if i == n - 1 => 0.5 * (secant(n - 2) + self.end_slope(false)),
                    Some(i) => 0.5 * (secant(i - 1) + secant(i)),
                    None => secant(self.segment(x)),
                }
            }
            Interpolation::Monotone => {
                let k = self.segment(x);
                let (x0, x1) = (self.x[k], self.x[k + 1]);
                let h = x1 - x0;
                let t = (x - x0) / h;
                let t2 = t * t;
                ((6.0 * t2 - 6.0 * t) * self.y[k] + (-6.0 * t2 + 6.0 * t) * self.y[k + 1]) / h
                    + (3.0 * t2 - 4.0 * t + 1.0) * self.d[k]
                    + (3.0 * t2 - 2.0 * t) * self.d[k + 1]
            }
        }
    }

    /// `int_{x_0}^{x} f(s) ds` from the first knot (exact for both
    /// interpolations: the integral of a line or of the Hermite cubic).
    fn primitive(&self, x: f64) -> f64 {
        let n = self.x.len();
        let seg = |k: usize, t: f64| -> f64 {
            let (x0, x1, y0, y1) = (self.x[k], self.x[k + 1], self.y[k], self.y[k + 1]);
            let h = x1 - x0;
            match self.interpolation {
                Interpolation::Linear => h * (y0 * t + 0.5 * (y1 - y0) * t * t),
                Interpolation::Monotone => {
                    let (t2, t3, t4) = (t * t, t * t * t, t * t * t * t);
                    h * ((t - t3 + 0.5 * t4) * y0
                        + (0.5 * t2 - 2.0 * t3 / 3.0 + 0.25 * t4) * h * self.d[k]
                        + (t3 - 0.5 * t4) * y1
                        + (0.25 * t4 - t3 / 3.0) * h * self.d[k + 1])
                }
            }
        };
        if x <= self.x[0] {
            let s = self.end_slope(true);
            let dx = x - self.x[0];
            return self.y[0] * dx + 0.5 * s * dx * dx;
        }
        let last = self.x[n - 1];
        let k = if x >= last { n - 2 } else { self.segment(x) };
        let mut total: f64 = (0..k).map(|j| seg(j, 1.0)).sum();
        if x >= last {
            total += seg(n - 2, 1.0);
            let dx = x - last;
            let s = self.end_slope(false);
            total += self.y[n - 1] * dx + 0.5 * s * dx * dx;
        } else {
            total += seg(k, (x - self.x[k]) / (self.x[k + 1] - self.x[k]));
        }
        total
    }

    /// `int_a^b f(s) ds` [J or N m rad]: the work of the element between two
    /// deflections (the potential energy of a spring characteristic).
    pub fn integral(&self, a: f64, b: f64) -> f64 {
        self.primitive(b) - self.primitive(a)
    }

    /// Whether `f` is strictly increasing everywhere, extrapolation
    /// included (then [`Self::inverse`] exists for every force).
    pub fn strictly_increasing(&self) -> bool {
        let seg_ok = self.y.windows(2).all(|w| w[1] > w[0]);
        let ends =
            self.extrapolation == Extrapolation::Linear && self.end_slope(true) > 0.0 && self.end_slope(false) > 0.0;
        seg_ok && ends
    }

    /// The `x` with `f(x) = force`, for a [`Self::strictly_increasing`]
    /// characteristic (`None` otherwise): the inverse of a line on a
    /// `linear` segment, bracketed Newton on a `monotone` one.
    pub fn inverse(&self, force: f64) -> Option<f64> {
        if !self.strictly_increasing() || !force.is_finite() {
            return None;
        }
        let n = self.x.len();
        if force <= self.y[0] {
            return Some(self.x[0] + (force - self.y[0]) / self.end_slope(true));
        }
        if force >= self.y[n - 1] {
            return Some(self.x[n - 1] + (force - self.y[n - 1]) / self.end_slope(false));
        }
        let k = self.y.partition_point(|&y| y <= force).saturating_sub(1).min(n - 2);
        let (x0, x1, y0, y1) = (self.x[k], self.x[k + 1], self.y[k], self.y[k + 1]);
        let lin = x0 + (force - y0) * (x1 - x0) / (y1 - y0);
        if self.interpolation == Interpolation::Linear {
            return Some(lin);
        }
        // f is monotone on [x0, x1] with f(x0) <= force < f(x1): Newton,
        // falling back to bisection whenever a step leaves the bracket.
        let (mut lo, mut hi, mut x) = (x0, x1, lin);
        for _ in 0..100 {
            let r = self.value(x) - force;
            if r == 0.0 {
                return Some(x);
            }
            if r < 0.0 {
                lo = x;
            } else {
                hi = x;
            }
            let s = self.slope(x);
            let mut next = if s > 0.0 { x - r / s } else { 0.5 * (lo + hi) };
            if !(next > lo && next < hi) {
                next = 0.5 * (lo + hi);
            }
            if (next - x).abs() <= 4.0 * f64::EPSILON * x.abs().max(x1 - x0) {
                return Some(next);
            }
            x = next;
        }
        Some(x)
    }
}

/// Fritsch-Carlson slopes at the knots (module docs).
fn fritsch_carlson(x: &[f64], y: &[f64]) -> Vec<f64> {
    let n = x.len();
    let delta: Vec<f64> = (0..n - 1).map(|k| (y[k + 1] - y[k]) / (x[k + 1] - x[k])).collect();
    let mut d = vec![0.0; n];
    d[0] = delta[0];
    d[n - 1] = delta[n - 2];
    for k in 1..n - 1 {
        d[k] = if delta[k - 1] * delta[k] <= 0.0 { 0.0 } else { 0.5 * (delta[k - 1] + delta[k]) };
    }
    for k in 0..n - 1 {
        if delta[k] == 0.0 {
            d[k] = 0.0;
            d[k + 1] = 0.0;
            continue;
        }
        let (a, b) = (d[k] / delta[k], d[k + 1] / delta[k]);
        if a < 0.0 {
            d[k] = 0.0;
        }
        if b < 0.0 {
            d[k + 1] = 0.0;
        }
        let r = a * a + b * b;
        if r > 9.0 {
            let tau = 3.0 / r.sqrt();
            d[k] = tau * a * delta[k];
            d[k + 1] = tau * b * delta[k];
        }
    }
    d
}

#[cfg(test)]
mod tests {
    use super::*;

    fn table(x: &[f64], y: &[f64], i: Interpolation, e: Extrapolation) -> Characteristic {
        Characteristic::new(x.to_vec(), y.to_vec(), i, e).expect("table")
    }

    /// The monotone interpolant passes through the knots, is monotone on
    /// data with a flat part and a steep rise (where the plain three-point
    /// Hermite slopes overshoot), and its slope, integral and inverse agree
    /// with finite differences, the trapezoid rule and the value.
    #[test]
    fn monotone_cubic_is_monotone_and_consistent() {
        let x = [0.0, 1.0, 2.0, 3.0, 4.0];
        let y = [0.0, 0.0, 0.1, 5.0, 5.1];
        let c = table(&x, &y, Interpolation::Monotone, Extrapolation::Linear);
        for (a, b) in x.iter().zip(&y) {
            assert_eq!(c.value(*a), *b);
        }
        let mut prev = c.value(-0.5);
        for i in 1..=5000 {
            let s = -0.5 + 5.0 * i as f64 / 5000.0;
            let v = c.value(s);
            assert!(v >= prev - 1e-15, "not monotone at {s}: {v} < {prev}");
            prev = v;
            // Central differences straddle the jumps of f'' at the knots:
            // error h |f''+ - f''-| / 4 < 1e-5 here.
            let h = 1e-6;
            let fd = (c.value(s + h) - c.value(s - h)) / (2.0 * h);
            assert!((fd - c.slope(s)).abs() < 1e-5 * (1.0 + fd.abs()), "slope at {s}: {fd} vs {}", c.slope(s));
        }
        // Integral by a fine trapezoid rule.
        let m = 200_000;
        let (a, b) = (-0.3, 4.6);
        let tr: f64 = (0..m)
            .map(|i| {
                let (s0, s1) = (a + (b - a) * i as f64 / m as f64, a + (b - a) * (i + 1) as f64 / m as f64);
                0.5 * (c.value(s0) + c.value(s1)) * (s1 - s0)
            })
            .sum();
        assert!((tr - c.integral(a, b)).abs() < 1e-8, "{tr} vs {}", c.integral(a, b));
        // Not strictly increasing (a flat segment): no inverse.
        assert!(c.inverse(1.0).is_none());
        let inc = table(&[-1.0, 0.0, 0.2, 1.0], &[-3.0, 0.0, 2.0, 2.5], Interpolation::Monotone, Extrapolation::Linear);
        for f in [-5.0, -1.0, 0.3, 1.99, 2.2, 4.0] {
            let x = inc.inverse(f).expect("inverse");
            assert!((inc.value(x) - f).abs() < 1e-12 * (1.0 + f.abs()), "{f}: f({x}) = {}", inc.value(x));
        }
    }

    /// Linear tables: the kink slope is the mean, constant extrapolation
    /// holds the end value, and the integral of a line is exact.
    #[test]
    fn linear_table_slopes_and_ends() {
        let c = table(&[0.0, 1.0, 3.0], &[0.0, 2.0, 3.0], Interpolation::Linear, Extrapolation::Constant);
        assert_eq!(c.slope(0.5), 2.0);
        assert_eq!(c.slope(1.0), 1.25);
        assert_eq!(c.value(5.0), 3.0);
        assert_eq!(c.value(-1.0), 0.0);
        assert_eq!(c.slope(4.0), 0.0);
        assert!((c.integral(0.0, 3.0) - (1.0 + 5.0)).abs() < 1e-15);
        assert!((c.integral(3.0, 4.0) - 3.0).abs() < 1e-15);
        let e = Characteristic::new(vec![0.0, 0.0], vec![1.0, 2.0], Interpolation::Linear, Extrapolation::Linear)
            .expect_err("not increasing");
        assert_eq!(e.index, Some(1));
    }
}
