//! Levenberg-Marquardt with box bounds: minimizes `S(x) = r(x)^T r(x)`
//! over `lo <= x <= hi`.
//!
//! Each iteration solves the damped Gauss-Newton system on the free
//! variables,
//!
//! ```text
//! (J_F^T J_F + mu I) delta_F = -J_F^T r,     delta_A = 0,
//! ```
//!
//! where the active set A holds the variables at a bound whose gradient
//! `g = J^T r` points out of the box (a downhill step would leave it), and
//! projects the trial point onto the box. The damping is Levenberg's `mu I`
//! (not Marquardt's `mu diag(J^T J)`): the fit's variables are already
//! scaled to relative changes, and `mu I` keeps the step bounded along
//! directions the data do not see (a zero column of J), which then do not
//! move. The trial is accepted when S decreases; `mu` follows Nielsen's
//! rule (H. B. Nielsen, "Damping parameter in Marquardt's method", IMM
//! DTU report 1999; Madsen, Nielsen & Tingleff, "Methods for non-linear
//! least squares problems", 2004, sec. 3.2): on success `mu *= max(1/3,
//! 1 - (2 rho - 1)^3)` with rho the ratio of the actual to the predicted
//! decrease, on failure `mu *= nu, nu *= 2`. The start `mu = tau max_j
//! (J^T J)_jj` with `tau = 1e-3` (Madsen et al.'s suggestion for a start
//! believed near the solution is 1e-6 to 1e-3; the larger value is safer
//! for a model whose parameters are estimates).
//!
//! Stops: the projected gradient is below `gtol |J|_max |r|`; the step is
//! below `xtol (|x| + xtol)`; the relative decrease of S is below `ftol`;
//! S is exactly 0; `mu` grew beyond 1e20 (no decrease found in any
//! direction); or `max_iterations`.

use nalgebra::{DMatrix, DVector};

/// The problem: residuals and Jacobian at a point.
pub trait LeastSquares {
    /// `(r, J)` at `x` (J is rows x variables), or why the model cannot be
    /// evaluated there (the step is then rejected as if S had grown).
    fn evaluate(&mut self, x: &[f64]) -> Result<(DVector<f64>, DMatrix<f64>), String>;
    /// Called after a trial point is accepted, with the iteration number
    /// (the last [`LeastSquares::evaluate`] was at that point).
    fn accepted(&mut self, _iteration: usize) {}
}

/// Tolerances and limits.
#[derive(Clone, Debug, PartialEq)]
pub struct Options {
    /// Most iterations (each at least one evaluation).
    pub max_iterations: usize,
    /// Relative step size at which to stop.
    pub xtol: f64,
    /// Relative projected gradient at which to stop.
    pub gtol: f64,
    /// Relative decrease of S at which to stop.
    pub ftol: f64,
    /// Start damping relative to `max (J^T J)_jj`.
    pub tau: f64,
}

impl Default for Options {
    fn default() -> Self {
        // xtol 1e-10: parameters to 1e-10 relative, far below any interval.
        // ftol 1e-15: a relative decrease at round-off level.
        Options { max_iterations: 200, xtol: 1e-10, gtol: 1e-12, ftol: 1e-15, tau: 1e-3 }
    }
}

/// One iteration.
#[derive(Clone, Debug, PartialEq)]
pub struct Iteration {
    /// `S` after the iteration.
    pub cost: f64,
    /// The damping used for the accepted step.
    pub mu: f64,
    /// `max |delta_j|` of the accepted step (relative units).
    pub step: f64,
    /// Trial points rejected before this step was accepted.
    pub rejected: usize,
}

/// Why the iteration stopped.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Stop {
    /// The projected gradient vanished.
    Gradient,
    /// The step became negligible.
    Step,
    /// S stopped decreasing (relative decrease below ftol).
    Cost,
    /// S is exactly zero.
    ZeroResidual,
    /// No decrease found however short the step (mu beyond 1e20).
    NoDecrease,
    /// The iteration limit.
    MaxIterations,
}

impl Stop {
    /// Whether this is a converged stop.
    pub fn converged(self) -> bool {
        !matches!(self, Stop::NoDecrease | Stop::MaxIterations)
    }
    /// A phrase for reports.
    pub fn describe(self) -> &'static str {
        match self {
            Stop::Gradient => "the projected gradient vanished (stationary point)",
            Stop::Step => "the step fell below 1e-10 relative",
            Stop::Cost => "the cost stopped decreasing (relative decrease below 1e-15)",
            Stop::ZeroResidual => "the residuals are exactly zero",
            Stop::NoDecrease => "no decrease of the cost was found in any direction (not converged)",
            Stop::MaxIterations => "the iteration limit was reached (not converged)",
        }
    }
}

/// The result of [`minimize`].
#[derive(Clone, Debug)]
pub struct Outcome {
    /// The final point.
    pub x: Vec<f64>,
    /// Residuals there.
    pub r: DVector<f64>,
    /// Jacobian there.
    pub j: DMatrix<f64>,
    /// `S = r^T r` there.
    pub cost: f64,
    /// Accepted iterations.
    pub history: Vec<Iteration>,
    /// Evaluations of the problem (accepted and rejected).
    pub evaluations: usize,
    /// Why it stopped.
    pub stop: Stop,
}

/// Minimizes `|r(x)|^2` from `x0` within `[lo, hi]` (see the module
/// documentation). An error at the start point is returned as is.
pub fn minimize(
    problem: &mut dyn LeastSquares,
    x0: &[f64],
    lo: &[f64],
    hi: &[f64],
    opt: &Options,
) -> Result<Outcome, String> {
    let k = x0.len();
    let clamp = |x: &[f64]| -> Vec<f64> { (0..k).map(|j| x[j].clamp(lo[j], hi[j])).collect() };
    let mut x = clamp(x0);
    let (mut r, mut jac) = problem.evaluate(&x)?;
    let mut evaluations = 1;
    let mut cost = r.norm_squared();
    let mut jtj = jac.transpose() * &jac;
    let max_diag = (0..k).map(|j| jtj[(j, j)]).fold(0.0, f64::max);
    let mut mu = if max_diag > 0.0 { opt.tau * max_diag } else { 1.0 };
    let mut nu = 2.0;
    let mut history = Vec::new();
    let mut rejected = 0;
    let stop = 'outer: loop {
        if cost == 0.0 {
            break Stop::ZeroResidual;
        }
        if history.len() >= opt.max_iterations {
            break Stop::MaxIterations;
        }
        let g = jac.transpose() * &r;
        let free: Vec<usize> =
            (0..k).filter(|&j| !((x[j] <= lo[j] && g[j] > 0.0) || (x[j] >= hi[j] && g[j] < 0.0))).collect();
        let gmax = free.iter().map(|&j| g[j].abs()).fold(0.0, f64::max);
        let jmax = jac.iter().fold(0.0f64, |a, b| a.max(b.abs()));
        if free.is_empty() || gmax <= opt.gtol * jmax * cost.sqrt() {
            break Stop::Gradient;
        }
        loop {
            let nf = free.len();
            let a = DMatrix::from_fn(nf, nf, |a, b| jtj[(free[a], free[b])] + if a == b { mu } else { 0.0 });
            let rhs = DVector::from_fn(nf, |a, _| -g[free[a]]);
            let delta_f = match a.clone().cholesky() {
                Some(c) => c.solve(&rhs),
                None => match a.lu().solve(&rhs) {
                    Some(d) => d,
                    None => {
                        mu *= nu;
                        nu *= 2.0;
                        if mu > 1e20 {
                            break 'outer Stop::NoDecrease;
                        }
                        continue;
                    }
                },
            };
            let mut trial = x.clone();
            for (a, &j) in free.iter().enumerate() {
                trial[j] += delta_f[a];
            }
            let trial = clamp(&trial);
            let d = DVector::from_fn(k, |j, _| trial[j] - x[j]);
            let xmax = x.iter().fold(0.0f64, |a, b| a.max(b.abs()));
            let dmax = d.iter().fold(0.0f64, |a, b| a.max(b.abs()));
            // A negligible step is still taken when it decreases S (it is
            // the last correction), then the iteration stops.
            let small = dmax <= opt.xtol * (xmax + opt.xtol);
            // Decrease of the Gauss-Newton model of S for the projected step.
            let pred = -(2.0 * g.dot(&d) + d.dot(&(&jtj * &d)));
            evaluations += 1;
            let ok = match problem.evaluate(&trial) {
                Ok((rt, jt)) => {
                    let ct = rt.norm_squared();
                    if ct.is_finite() && ct < cost {
                        Some((rt, jt, ct))
                    } else {
                        None
                    }
                }
                Err(_) => None,
            };
            match ok {
                Some((rt, jt, ct)) => {
                    let rho = if pred > 0.0 { (cost - ct) / pred } else { 1.0 };
                    mu *= (1.0 - (2.0 * rho - 1.0).powi(3)).max(1.0 / 3.0);
                    nu = 2.0;
                    let decrease = cost - ct;
                    let old = cost;
                    x = trial;
                    r = rt;
                    jac = jt;
                    jtj = jac.transpose() * &jac;
                    cost = ct;
                    history.push(Iteration { cost, mu, step: dmax, rejected });
                    rejected = 0;
                    problem.accepted(history.len());
                    if small {
                        break 'outer Stop::Step;
                    }
                    if decrease <= opt.ftol * old {
                        break 'outer Stop::Cost;
                    }
                    break;
                }
                None if small => break 'outer Stop::Step,
                None => {
                    rejected += 1;
                    mu *= nu;
                    nu *= 2.0;
                    if mu > 1e20 {
                        break 'outer Stop::NoDecrease;
                    }
                }
            }
        }
    };
    Ok(Outcome { x, r, j: jac, cost, history, evaluations, stop })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Rosenbrock as least squares: r = (10 (x1 - x0^2), 1 - x0); minimum
    /// at (1, 1) with S = 0 (Madsen, Nielsen & Tingleff 2004, example 3.13).
    struct Rosenbrock;
    impl LeastSquares for Rosenbrock {
        fn evaluate(&mut self, x: &[f64]) -> Result<(DVector<f64>, DMatrix<f64>), String> {
            let r = DVector::from_vec(vec![10.0 * (x[1] - x[0] * x[0]), 1.0 - x[0]]);
            let j = DMatrix::from_row_slice(2, 2, &[-20.0 * x[0], 10.0, -1.0, 0.0]);
            Ok((r, j))
        }
    }

    #[test]
    fn solves_rosenbrock() {
        let inf = f64::INFINITY;
        let o = minimize(&mut Rosenbrock, &[-1.2, 1.0], &[-inf, -inf], &[inf, inf], &Options::default()).expect("runs");
        assert!(o.stop.converged(), "{:?}", o.stop);
        assert!((o.x[0] - 1.0).abs() < 1e-9 && (o.x[1] - 1.0).abs() < 1e-9, "{:?}", o.x);
    }

    /// With x0 <= 0.5 the constrained minimum of Rosenbrock is on the
    /// bound, x0 = 0.5, x1 = 0.25 (where the first residual vanishes and
    /// the second is as small as the bound allows).
    #[test]
    fn stops_at_a_bound() {
        let inf = f64::INFINITY;
        let o = minimize(&mut Rosenbrock, &[-1.2, 1.0], &[-inf, -inf], &[0.5, inf], &Options::default()).expect("runs");
        assert!(o.stop.converged(), "{:?}", o.stop);
        assert!((o.x[0] - 0.5).abs() < 1e-12 && (o.x[1] - 0.25).abs() < 1e-8, "{:?}", o.x);
    }

    /// A variable that no residual depends on does not move (mu I damping).
    #[test]
    fn unseen_variable_stays() {
        struct P;
        impl LeastSquares for P {
            fn evaluate(&mut self, x: &[f64]) -> Result<(DVector<f64>, DMatrix<f64>), String> {
                Ok((DVector::from_vec(vec![x[0] - 3.0]), DMatrix::from_row_slice(1, 2, &[1.0, 0.0])))
            }
        }
        let inf = f64::INFINITY;
        let o = minimize(&mut P, &[0.0, 0.7], &[-inf, -inf], &[inf, inf], &Options::default()).expect("runs");
        assert!((o.x[0] - 3.0).abs() < 1e-10 && o.x[1] == 0.7, "{:?}", o.x);
    }
}
