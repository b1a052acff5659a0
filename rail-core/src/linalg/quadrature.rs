//! Quadrature of sampled spectra over non-uniform frequency grids.

/// Integral of `y(f)` over the ascending grid `f`: on each interval, `y` is
/// interpolated as a power law `y ~ f^p` when both ends are > 0 and the
/// local log-log slope is moderate, `|p| <= 6` (asymptotic regions: the
/// receptances' and track PSDs' power-law asymptotes, a Lorentzian's far
/// tails, where the trapezoidal rule on a log grid overestimates), and
/// linearly otherwise (the trapezoidal rule: near resonance peaks, where it
/// is the more accurate of the two on the refined points).
pub fn integrate(f: &[f64], y: &[f64]) -> f64 {
    let mut total = 0.0;
    for (fw, yw) in f.windows(2).zip(y.windows(2)) {
        let (a, b, ya, yb) = (fw[0], fw[1], yw[0], yw[1]);
        let lin = 0.5 * (b - a) * (ya + yb);
        if !(a > 0.0 && b > a && ya > 0.0 && yb > 0.0) {
            total += lin;
            continue;
        }
        let r = b / a;
        let p = (yb / ya).ln() / r.ln();
        if !(p.abs() <= 6.0) {
            total += lin;
            continue;
        }
        let e = p + 1.0;
        let part = if e.abs() < 1e-9 { ya * a * r.ln() } else { ya * a * (r.powf(e) - 1.0) / e };
        total += if part.is_finite() { part } else { lin };
    }
    total
}

/// Plain trapezoidal integral of `y(f)` over the ascending grid `f`.
pub fn trapezoid(f: &[f64], y: &[f64]) -> f64 {
    f.windows(2).zip(y.windows(2)).map(|(fw, yw)| 0.5 * (fw[1] - fw[0]) * (yw[0] + yw[1])).sum()
}
