//! One eigenpair of a real matrix by Newton's method: following a single
//! mode while the matrix changes a little (a speed step of a root locus, a
//! step of the critical-speed bracket), at the cost of a few complex LU
//! factorisations instead of a whole Schur decomposition.
//!
//! **Newton on the eigenpair.** With a fixed normalisation vector `c`,
//! `F(x, lambda) = [(A - lambda I) x; c^H x - 1] = 0`. Its Jacobian is
//! `[A - lambda I, -x; c^H, 0]`, and when `c^H x_k = 1` the Newton step
//! reduces to one solve with `A - lambda_k I`:
//!
//! ```text
//! (A - lambda_k I) w = x_k,   lambda_{k+1} = lambda_k + 1 / (c^H w),   x_{k+1} = w / (c^H w)
//! ```
//!
//! (inverse iteration whose shift is updated every step; G. Peters and
//! J. H. Wilkinson, "Inverse iteration, ill-conditioned equations and
//! Newton's method", SIAM Review 21, 1979, §4). It converges quadratically
//! to a simple eigenvalue from a start near it; `c` is the start vector
//! scaled to `c^H x_0 = 1`. The iteration stops when the relative residual
//! `||A x - lambda x|| / (||A||_F ||x||)` is at most
//! [`super::EigenOptions::residual_tolerance`] (the same acceptance as the
//! full decomposition's vectors), and fails after [`NEWTON_STEPS`] steps.
//! Which eigenvalue it reached is the caller's question: Newton converges
//! to *an* eigenpair, normally the one nearest the start.
//!
//! **The kinematic rows.** A state matrix of a mechanical system starts with
//! `n` rows `q' = q'`: rows `0..n` of A are `[0 I_n 0]` (x = [q; q'] or
//! [q; q'; z] with internal states z). Then `z_{n+i} = b_i + sigma z_i`
//! eliminates the velocities from `(A - sigma I) z = b`, leaving a system of
//! `N - n` equations (for `x = [q; q']` it is `-M^-1 (sigma^2 M + sigma C +
//! K) z_q = ...`, the quadratic pencil): an LU of `(N - n)^3 / 3` instead of
//! `N^3 / 3` complex operations, 8 times fewer. The structure is checked
//! entry by entry; a matrix without it is solved whole.

use super::cabs;
use super::hessenberg::norm2;
use nalgebra::DMatrix;
use num_complex::Complex64;

/// Newton steps allowed before [`newton_eigenpair`] gives up. From a start
/// within a few per cent of the eigenvalue, 2-4 steps reach round-off.
pub const NEWTON_STEPS: usize = 8;

/// One converged eigenpair ([`newton_eigenpair`]).
#[derive(Clone, Debug)]
pub struct Eigenpair {
    /// The eigenvalue [same unit as A].
    pub value: Complex64,
    /// The right eigenvector (all N states), scaled to `c^H x = 1` for the
    /// normalisation vector of the iteration (not unit length).
    pub vector: Vec<Complex64>,
    /// Its relative residual `||A x - lambda x|| / (||A||_F ||x||)`.
    pub residual: f64,
    /// Newton steps (LU factorisations) taken.
    pub steps: usize,
}

/// Why Newton's method did not return an eigenpair.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum NewtonError {
    /// Not converged within [`NEWTON_STEPS`]; `residual` is the last one.
    #[error("Newton's method on the eigenpair did not converge in {steps} steps (residual {residual:.1e})")]
    NotConverged {
        /// Steps taken.
        steps: usize,
        /// The last relative residual.
        residual: f64,
    },
    /// A non-finite value appeared (the start was orthogonal to the mode, or
    /// A has non-finite entries).
    #[error("Newton's method on the eigenpair broke down (non-finite step)")]
    Breakdown,
}

/// The eigenpair of `a` near `shift` by Newton's method (module
/// documentation), from the start vector `start` (any length-N vector not
/// orthogonal to the wanted eigenvector; `None`: a fixed generic vector, for
/// a `shift` that is already an eigenvalue to round-off, e.g. from the QR
/// iteration). `kinematic` is the number n of leading rows `[0 I_n 0]` to
/// eliminate (0: none; a wrong n is detected and ignored).
pub fn newton_eigenpair(
    a: &DMatrix<f64>,
    kinematic: usize,
    shift: Complex64,
    start: Option<&[Complex64]>,
    residual_tolerance: f64,
) -> Result<Eigenpair, NewtonError> {
    let big_n = a.nrows();
    let anorm = norm2(a.as_slice()).max(f64::MIN_POSITIVE);
    let kin = if has_kinematic_rows(a, kinematic) { kinematic } else { 0 };
    let mut x: Vec<Complex64> = match start {
        Some(s) if s.len() == big_n => s.to_vec(),
        // Generic: all components non-zero and unequal, so that no
        // eigenvector of a structured A is orthogonal to it.
        _ => (0..big_n).map(|i| Complex64::new(1.0 + (i as f64 * 0.618_033_988_749_895).fract(), 0.0)).collect(),
    };
    let x2: f64 = x.iter().map(|z| z.norm_sqr()).sum();
    if !(x2 > 0.0 && x2.is_finite()) {
        return Err(NewtonError::Breakdown);
    }
    let c: Vec<Complex64> = x.iter().map(|z| z / x2).collect();
    let mut lambda = shift;
    let mut residual = f64::INFINITY;
    for step in 1..=NEWTON_STEPS {
        let mut w = x.clone();
        if !solve_shifted(a, kin, lambda, &mut w)
            && !solve_shifted(a, kin, lambda + Complex64::new(f64::EPSILON * anorm, 0.0), &mut w)
        {
            return Err(NewtonError::Breakdown);
        }
        let d: Complex64 = c.iter().zip(&w).map(|(ci, wi)| ci.conj() * wi).sum();
        if !(d.re.is_finite() && d.im.is_finite()) || d == Complex64::new(0.0, 0.0) {
            return Err(NewtonError::Breakdown);
        }
        lambda += 1.0 / d;
        let inv = 1.0 / d;
        x = w.iter().map(|z| z * inv).collect();
        residual = relative_residual(a, &x, lambda, anorm);
        if residual <= residual_tolerance {
            return Ok(Eigenpair { value: lambda, vector: x, residual, steps: step });
        }
    }
    Err(NewtonError::NotConverged { steps: NEWTON_STEPS, residual })
}

/// Whether rows `0..n` of `a` are exactly `[0 I_n 0]` (n >= 1, 2n <= N).
fn has_kinematic_rows(a: &DMatrix<f64>, n: usize) -> bool {
    let big_n = a.nrows();
    n >= 1 && 2 * n <= big_n && (0..n).all(|i| (0..big_n).all(|j| a[(i, j)] == if j == n + i { 1.0 } else { 0.0 }))
}

/// `||A x - lambda x||_2 / (||A||_F ||x||_2)`, infinite when not finite.
fn relative_residual(a: &DMatrix<f64>, x: &[Complex64], lambda: Complex64, anorm: f64) -> f64 {
    let big_n = a.nrows();
    let mut r: Vec<Complex64> = x.iter().map(|z| -lambda * z).collect();
    for (j, &xj) in x.iter().enumerate() {
        let col = &a.as_slice()[j * big_n..(j + 1) * big_n];
        for (ri, &aij) in r.iter_mut().zip(col) {
            *ri += xj * aij;
        }
    }
    let rn = r.iter().map(|z| z.norm_sqr()).sum::<f64>().sqrt();
    let xn = x.iter().map(|z| z.norm_sqr()).sum::<f64>().sqrt();
    let out = rn / (anorm * xn);
    if out.is_finite() {
        out
    } else {
        f64::INFINITY
    }
}

/// Solves `(A - sigma I) z = b` in place of `b`, eliminating the first
/// `kin` kinematic rows (module documentation); false when the LU meets an
/// exactly zero pivot.
fn solve_shifted(a: &DMatrix<f64>, kin: usize, sigma: Complex64, b: &mut [Complex64]) -> bool {
    let big_n = a.nrows();
    let at = |i: usize, j: usize| a.as_slice()[i + j * big_n];
    if kin == 0 {
        let mut m = vec![Complex64::new(0.0, 0.0); big_n * big_n];
        for (k, x) in m.iter_mut().enumerate() {
            *x = Complex64::new(a.as_slice()[k], 0.0);
        }
        for i in 0..big_n {
            m[i + i * big_n] -= sigma;
        }
        return lu_solve(&mut m, big_n, b);
    }
    let n = kin;
    let m = big_n - n;
    // Unknowns [z_q (n); z_rest (N - 2n)], equations: rows n..N of A.
    let mut s = vec![Complex64::new(0.0, 0.0); m * m];
    for j in 0..n {
        let col = &mut s[j * m..(j + 1) * m];
        for (r, e) in (n..big_n).zip(col.iter_mut()) {
            *e = at(r, j) + sigma * at(r, n + j);
        }
        // The diagonal of the velocity block: - sigma^2 at row n + j.
        col[j] -= sigma * sigma;
    }
    for k in 0..big_n - 2 * n {
        let col = &mut s[(n + k) * m..(n + k + 1) * m];
        for (r, e) in (n..big_n).zip(col.iter_mut()) {
            *e = Complex64::new(at(r, 2 * n + k), 0.0);
        }
        col[n + k] -= sigma;
    }
    let mut rhs: Vec<Complex64> = b[n..].to_vec();
    for i in 0..n {
        let bi = b[i];
        if bi == Complex64::new(0.0, 0.0) {
            continue;
        }
        for (r, e) in (n..big_n).zip(rhs.iter_mut()) {
            *e -= at(r, n + i) * bi;
        }
        rhs[i] += sigma * bi;
    }
    if !lu_solve(&mut s, m, &mut rhs) {
        return false;
    }
    for i in 0..n {
        let zi = rhs[i];
        b[n + i] = b[i] + sigma * zi;
        b[i] = zi;
    }
    b[2 * n..].copy_from_slice(&rhs[n..]);
    true
}

/// Solves `m y = b` in place (m: k x k column-major, overwritten by its LU
/// with partial pivoting); false at an exactly zero pivot.
fn lu_solve(m: &mut [Complex64], k: usize, b: &mut [Complex64]) -> bool {
    for c in 0..k {
        let (p, big) =
            (c..k).map(|i| (i, cabs(m[i + c * k]))).fold((c, -1.0), |acc, x| if x.1 > acc.1 { x } else { acc });
        if !(big > 0.0) {
            return false;
        }
        if p != c {
            for j in 0..k {
                m.swap(c + j * k, p + j * k);
            }
            b.swap(c, p);
        }
        let inv = 1.0 / m[c + c * k];
        let (left, right) = m.split_at_mut((c + 1) * k);
        let pivot_col = &mut left[c * k..];
        for x in &mut pivot_col[c + 1..k] {
            *x *= inv;
        }
        let bc = b[c];
        for (bi, l) in b[c + 1..].iter_mut().zip(&pivot_col[c + 1..k]) {
            *bi -= l * bc;
        }
        for col in right.chunks_mut(k) {
            let f = col[c];
            if f == Complex64::new(0.0, 0.0) {
                continue;
            }
            for (x, l) in col[c + 1..].iter_mut().zip(&pivot_col[c + 1..k]) {
                *x -= l * f;
            }
        }
    }
    for c in (0..k).rev() {
        b[c] /= m[c + c * k];
        let bc = b[c];
        for (bi, u) in b[..c].iter_mut().zip(&m[c * k..c * k + c]) {
            *bi -= u * bc;
        }
    }
    b.iter().all(|z| z.re.is_finite() && z.im.is_finite())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::linalg::eigen::tests::Rng;

    /// The LU solve against a product: `m y = b` for a random complex m.
    #[test]
    fn lu_solves_a_random_system() {
        let mut rng = Rng::new(5);
        let k = 9;
        let m: Vec<Complex64> = (0..k * k).map(|_| Complex64::new(rng.next(), rng.next())).collect();
        let y: Vec<Complex64> = (0..k).map(|_| Complex64::new(rng.next(), rng.next())).collect();
        let mut b = vec![Complex64::new(0.0, 0.0); k];
        for j in 0..k {
            for i in 0..k {
                b[i] += m[i + j * k] * y[j];
            }
        }
        let mut lu = m.clone();
        assert!(lu_solve(&mut lu, k, &mut b));
        for (g, w) in b.iter().zip(&y) {
            assert!((g - w).norm() < 1e-12, "{g} vs {w}");
        }
    }

    /// A damped system in state form with internal states: `[q; q'; z]`
    /// with the kinematic rows. The eliminated solve equals the whole one;
    /// from a QR eigenvalue (no start vector) Newton returns it to round-off,
    /// and after a perturbation of A (1e-3 of a unit random matrix, as a
    /// speed step) it follows every eigenvalue from the unperturbed pair to
    /// the perturbed matrix's QR eigenvalue, with the whole solve and the
    /// eliminated one alike.
    #[test]
    fn newton_follows_the_qr_eigenvalues() {
        let mut rng = Rng::new(17);
        let (n, extra) = (4, 2);
        let big = 2 * n + extra;
        let mut a = DMatrix::<f64>::zeros(big, big);
        for i in 0..n {
            a[(i, n + i)] = 1.0;
        }
        for r in n..big {
            for c in 0..big {
                a[(r, c)] = rng.next() * 3.0;
            }
            a[(r, r)] -= 4.0;
        }
        assert!(has_kinematic_rows(&a, n) && !has_kinematic_rows(&a, n + 1));
        let b: Vec<Complex64> = (0..big).map(|_| Complex64::new(rng.next(), rng.next())).collect();
        let sigma = Complex64::new(-0.3, 1.7);
        let (mut whole, mut reduced) = (b.clone(), b.clone());
        assert!(solve_shifted(&a, 0, sigma, &mut whole));
        assert!(solve_shifted(&a, n, sigma, &mut reduced));
        for (x, y) in whole.iter().zip(&reduced) {
            assert!((x - y).norm() < 1e-10 * x.norm().max(1.0), "{x} vs {y}");
        }
        let mut a2 = a.clone();
        for r in n..big {
            for c in 0..big {
                a2[(r, c)] += 1e-3 * rng.next();
            }
        }
        // Residuals of 1e-12 relative to ||A||_F put an eigenvalue within
        // about cond * 1e-12 ||A||_F of the exact one: 1e-10 ||A||_F here.
        let tol = 1e-10 * a.norm();
        let opts = Default::default();
        let values = crate::linalg::eigen::eigenvalues(&a, &opts).expect("values");
        let moved = crate::linalg::eigen::eigenvalues(&a2, &opts).expect("values");
        for &l in values.iter().filter(|l| l.im >= 0.0) {
            for kin in [0, n] {
                let p = newton_eigenpair(&a, kin, l, None, 1e-12).expect("converges");
                assert!((p.value - l).norm() < tol, "{} vs {l} (kin {kin})", p.value);
                assert!(p.residual <= 1e-12 && p.steps <= 3, "{} steps", p.steps);
                let q = newton_eigenpair(&a2, kin, p.value, Some(&p.vector), 1e-12).expect("follows");
                let near = moved.iter().copied().min_by(|x, y| (x - l).norm().total_cmp(&(y - l).norm())).expect("one");
                assert!((q.value - near).norm() < tol, "{} vs {near}", q.value);
                assert!(q.steps <= 4, "{} steps", q.steps);
            }
        }
    }
}
