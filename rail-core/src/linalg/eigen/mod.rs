//! Eigenvalues, right eigenvectors and `V^-1` of a real non-symmetric
//! matrix: `A V = V diag(lambda)`, `A = V diag(lambda) V^-1`.
//!
//! This is the one eigen-solver of `rail`: every damped mode, critical
//! speed and modal receptance goes through it. The steps, one per file:
//!
//! 0. [`balance`]: diagonal scaling `D^-1 A D` (see below).
//! 1. [`hessenberg`]: Householder reduction `A = Q H Q^T` (Golub & Van
//!    Loan, *Matrix Computations*, 4th ed., §7.4.3).
//! 2. [`schur`]: Francis double-shift QR, `H = Z' T Z'^T`, with the
//!    safeguards of LAPACK's dlahqr: exceptional shifts after 10 and 20
//!    iterations without deflation, the Ahues-Tisseur deflation criterion
//!    (LAPACK Working Note 122, 1997), standardised 2 x 2 blocks (dlanv2);
//!    GVL §7.5.
//! 3. [`vectors`]: right eigenvectors of T by back-substitution (dtrevc's
//!    method, GVL §7.6.4) with the perturbation `smin = max(eps ||T||,
//!    smlnum)` of tiny pivots, so that exactly repeated complex pairs
//!    (identical bogies or wheelsets) get independent vectors with
//!    round-off residuals; then `V = Z X`, `Z = Q Z'`.
//! 4. Here: every column's residual `||A v - lambda v|| / (||A||_F ||v||)`
//!    is checked; a column above [`EigenOptions::residual_tolerance`] is
//!    refined by inverse iteration with the computed eigenvalue (complex LU
//!    of `A - lambda I`, at most [`EigenOptions::refinement_steps`] steps)
//!    and is an error if it still fails. Then `V^-1`.
//!
//! Beside the decomposition, [`selected`] keeps the Hessenberg form of the
//! eigenvalue-only QR and computes the vectors of chosen eigenvalues by
//! inverse iteration on it, `O(n^2)` each (what a speed grid needs), and
//! [`newton`] follows one eigenpair by Newton's method (a few LU
//! factorisations of `A - lambda I` instead of a Schur form): what the
//! critical-speed search needs between two speeds.
//!
//! **`V^-1` rather than left eigenvectors.** The modal receptance and the
//! eigenvalue sensitivities need the left eigenvectors scaled so that
//! `W V = I`, i.e. exactly the rows of `V^-1`. Computing left vectors
//! separately (dtrevc on `T^T`) and scaling each by `1 / (w^H v)` is not
//! enough for a repeated eigenvalue: inside its eigenspace any basis of
//! left vectors is valid, and only the one biorthogonal to the chosen
//! right vectors gives `W V = I`. Inverting V gives that basis directly.
//! It is inverted in LAPACK's real representation `V_r` (real and
//! imaginary parts of each pair's vector as two real columns, `V = V_r P`
//! with `P = [1 1; i -i]` per pair): one real LU with partial pivoting,
//! `2 n^3` flops instead of `8 n^3` for a complex one, and `V^-1 = P^-1
//! V_r^-1`. `cond_1(V) = ||V||_1 ||V^-1||_1` must stay below
//! [`EigenOptions::max_condition`]: a matrix with a (nearly) defective
//! eigenvalue has no well-conditioned eigenvector basis, and is reported as
//! an error rather than returned with a basis whose `V^-1` is wrong.
//!
//! **Balancing, with a fallback.** A is first scaled to `D^-1 A D`
//! ([`balance`]: Parlett & Reinsch, powers of two, exact) and the vectors
//! scaled back, `V = D V_B`; residuals are checked on the original A. If the
//! QR of the balanced matrix does not converge within its cap, the plain A
//! is decomposed instead. Issue 9 traced a convergence failure to
//! balancing: on the restrained wheelset at 214.5-215.15 km/h it turned a
//! benign 4 x 4 (pairs -231.46 +- 39.46i and -6.13 +- 40.11i) into one on
//! which nalgebra's QR, which has no exceptional shifts, cycled. This QR has
//! them and converges there with or without balancing (tested); the
//! fallback covers what remains. Balancing is kept because it makes the
//! vectors of these badly scaled matrices accurate component by component
//! (the creep block of A is up to 1e5 times the identity block): without
//! it the modal receptance of the paper's coach at 30 km/h differed from the
//! dense solve by 9e-5 (relative, at 50 Hz) and 2e-9 (at 0.5 Hz), with it by
//! 1e-6 and 2e-11 (measured once on this machine). `EigenOptions::balance =
//! false` switches it off; balancing can also degrade eigenvectors of some
//! matrices (R. James, J. Langou and B. R. Lowery, "On matrix balancing and
//! eigenvector computation", arXiv:1401.5766, 2014), which the residual
//! check on the original A would then catch and refine.
//!
//! **faer** (0.24) was evaluated by issue 9: its Schur form converges on the
//! wheelset and the coach, but its eigenvectors of the exactly repeated
//! pairs had residuals up to 2e-5. Nothing of it is used: the whole solver
//! is about 700 lines, needs no new dependency, and its eigenvector step
//! must work on its own Schur form anyway.
//!
//! Storage is column-major throughout (nalgebra's layout), so that every
//! inner loop runs down a contiguous column.
//!
//! **SIMD.** [`eigen`] and [`eigenvalues`] run their whole pipeline
//! (balancing, reduction, QR, back-substitution, residuals) from one
//! function compiled twice, for the baseline x86-64 and for AVX2, chosen at
//! run time, as `response::block` does: 4-wide instead of 2-wide vectors in
//! the column loops, no FMA, so both copies round alike (tested bit for
//! bit). The matrix products of the large orders (blocked Hessenberg
//! reduction, `V = Z X`, `A V_r` from `hessenberg::BLOCKED_FROM` on) are
//! matrixmultiply's through nalgebra, with its own run-time kernel choice
//! (FMA where the CPU has it, as every nalgebra product in rail).

mod balance;
mod deflation;
mod hessenberg;
mod multishift;
mod newton;
mod schur;
mod selected;
mod vectors;

use nalgebra::DMatrix;
use num_complex::Complex64;

pub use newton::{newton_eigenpair, Eigenpair, NewtonError, NEWTON_STEPS};
pub use schur::DEFAULT_ITERATIONS_PER_EIGENVALUE;
pub use selected::{spectrum, Spectrum};

/// Tolerances and limits of [`eigen`] (defaults: [`EigenOptions::default`]).
#[derive(Clone, Debug, PartialEq)]
pub struct EigenOptions {
    /// Largest accepted relative residual `||A v - lambda v||_2 /
    /// (||A||_F ||v||_2)` of any eigenvector. Default 1e-12: a
    /// backward-stable solver gives a small multiple of `n eps` (2e-16 per
    /// unit of n); 1e-12 is about 100 times that for the largest models
    /// shipped (204 states) and still tells a converged vector from one that
    /// is merely close.
    pub residual_tolerance: f64,
    /// Largest accepted 1-norm condition number of the eigenvector matrix,
    /// `||V||_1 ||V^-1||_1` (columns of unit 2-norm), in [`decompose`].
    /// Default 1e7. The forward error of `V^-1` is about `cond eps`, so the
    /// limit keeps it near 2e-9 relative. A defective eigenvalue (a Jordan
    /// block) has no eigenvector basis; in floating point its two computed
    /// vectors agree to about half the digits and `cond` comes out near
    /// `1 / sqrt(eps)` = 7e7 or above (3e7-5e8 measured in the tests), which
    /// the limit rejects. The shipped models stay below 2.5e4 on a 1 km/h
    /// scan over 1-500 km/h; `cond` grows without bound only as a speed
    /// approaches an exact coalescence of two modes.
    pub max_condition: f64,
    /// QR iterations allowed per active block, per row of the matrix
    /// (times `max(10, n)`, as dlahqr's ITMAX = 30 max(10, n)).
    pub iterations_per_eigenvalue: usize,
    /// Inverse-iteration steps for a column whose residual fails.
    pub refinement_steps: usize,
    /// Balance A first (module documentation; default true). When the QR
    /// of the balanced matrix does not converge, the plain A is used.
    pub balance: bool,
}

impl Default for EigenOptions {
    fn default() -> Self {
        EigenOptions {
            residual_tolerance: 1e-12,
            max_condition: 1e7,
            iterations_per_eigenvalue: DEFAULT_ITERATIONS_PER_EIGENVALUE,
            refinement_steps: 3,
            balance: true,
        }
    }
}

/// Why the decomposition failed.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum EigenError {
    /// The matrix is not square.
    #[error("the matrix is {rows} x {cols}, not square")]
    NotSquare {
        /// Rows.
        rows: usize,
        /// Columns.
        cols: usize,
    },
    /// An entry is NaN or infinite.
    #[error("non-finite entry in the matrix")]
    NonFinite,
    /// The QR iteration hit its iteration cap.
    #[error(
        "the QR iteration did not converge: row {index} of {n} not deflated after {iterations} iterations \
         (EigenOptions::iterations_per_eigenvalue = {per_eigenvalue})"
    )]
    NoConvergence {
        /// The bottom row (0-based) of the block that did not deflate.
        index: usize,
        /// The matrix size.
        n: usize,
        /// Iterations spent on that block.
        iterations: usize,
        /// The option that set the cap.
        per_eigenvalue: usize,
    },
    /// An eigenvector's residual stayed above the tolerance after refinement.
    #[error(
        "the eigenvector of eigenvalue {eigenvalue} has relative residual {residual:.1e} > {tolerance:.1e} \
         after inverse iteration"
    )]
    Residual {
        /// Column of the failing vector.
        index: usize,
        /// Its eigenvalue.
        eigenvalue: Complex64,
        /// Its relative residual after refinement.
        residual: f64,
        /// [`EigenOptions::residual_tolerance`].
        tolerance: f64,
    },
    /// The eigenvectors do not form a well-conditioned basis.
    #[error(
        "the eigenvectors do not form a basis: cond_1(V) = {condition:.1e} > {limit:.1e}; the matrix is defective \
         or nearly so (a repeated eigenvalue with fewer independent eigenvectors than its multiplicity)"
    )]
    Defective {
        /// `cond_1(V)` (infinite when V is singular).
        condition: f64,
        /// [`EigenOptions::max_condition`].
        limit: f64,
    },
}

/// The right eigen-decomposition `A V = V diag(values)` of a real square
/// matrix ([`eigen`]).
#[derive(Clone, Debug)]
pub struct Eigen {
    /// Eigenvalues in the order of the real Schur form; a complex pair as
    /// `(wr + i wi, wr - i wi)`, `wi > 0`, in consecutive positions.
    pub values: Vec<Complex64>,
    /// Right eigenvectors as columns, each of unit 2-norm with its largest
    /// entry real and positive; the vector of `conj(lambda)` is the
    /// conjugate of that of `lambda`.
    pub vectors: DMatrix<Complex64>,
    /// Relative residual of each column, `||A v - lambda v|| / (||A||_F ||v||)`.
    pub residuals: Vec<f64>,
    /// Columns that needed inverse iteration (usually none).
    pub refined: Vec<usize>,
}

/// `A = V diag(values) V^-1` ([`decompose`]): [`Eigen`]'s fields plus `V^-1`.
#[derive(Clone, Debug)]
pub struct Decomposition {
    /// As [`Eigen::values`].
    pub values: Vec<Complex64>,
    /// As [`Eigen::vectors`].
    pub vectors: DMatrix<Complex64>,
    /// `V^-1`: its rows are the left eigenvectors, scaled so that `V^-1 V = I`.
    pub inverse: DMatrix<Complex64>,
    /// As [`Eigen::residuals`].
    pub residuals: Vec<f64>,
    /// `cond_1(V) = ||V||_1 ||V^-1||_1`.
    pub condition: f64,
    /// As [`Eigen::refined`].
    pub refined: Vec<usize>,
}

fn check(a: &DMatrix<f64>) -> Result<(), EigenError> {
    if a.nrows() != a.ncols() {
        return Err(EigenError::NotSquare { rows: a.nrows(), cols: a.ncols() });
    }
    if a.iter().any(|x| !x.is_finite()) {
        return Err(EigenError::NonFinite);
    }
    Ok(())
}

fn no_convergence(e: schur::NotConverged, n: usize, opts: &EigenOptions) -> EigenError {
    EigenError::NoConvergence {
        index: e.index,
        n,
        iterations: e.iterations,
        per_eigenvalue: opts.iterations_per_eigenvalue,
    }
}

/// Eigenvalues only (Hessenberg reduction and QR without the Schur vectors
/// or the full T: about 10 n^3 flops instead of 25 n^3), in Schur order.
pub fn eigenvalues(a: &DMatrix<f64>, opts: &EigenOptions) -> Result<Vec<Complex64>, EigenError> {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: the CPU supports AVX2 (checked just above).
        return unsafe { eigenvalues_avx2(a, opts) };
    }
    eigenvalues_baseline(a, opts)
}

/// [`eigenvalues_baseline`] compiled for AVX2 (module documentation, "SIMD").
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn eigenvalues_avx2(a: &DMatrix<f64>, opts: &EigenOptions) -> Result<Vec<Complex64>, EigenError> {
    eigenvalues_baseline(a, opts)
}

#[inline(always)]
pub(crate) fn eigenvalues_baseline(a: &DMatrix<f64>, opts: &EigenOptions) -> Result<Vec<Complex64>, EigenError> {
    check(a)?;
    let n = a.nrows();
    let mut b = a.as_slice().to_vec();
    if opts.balance {
        balance::balance(&mut b, n);
        if let Ok(w) = reduced_eigenvalues(b, n, opts) {
            return Ok(w);
        }
    }
    reduced_eigenvalues(a.as_slice().to_vec(), n, opts).map_err(|e| no_convergence(e, n, opts))
}

/// Steps 1-2 without Q, Z or the full T.
#[inline(always)]
fn reduced_eigenvalues(mut h: Vec<f64>, n: usize, opts: &EigenOptions) -> Result<Vec<Complex64>, schur::NotConverged> {
    hessenberg::reduce(&mut h, n, false);
    schur::francis_qr(&mut h, n, None, false, opts.iterations_per_eigenvalue)
}

/// Steps 1-3 on `b`: eigenvalues in Schur order, the real representation of
/// the (unnormalised) eigenvectors, and which columns start a complex pair.
type RealVectors = (Vec<Complex64>, Vec<f64>, Vec<bool>);

#[inline(always)]
fn real_vectors(mut t: Vec<f64>, n: usize, opts: &EigenOptions) -> Result<RealVectors, schur::NotConverged> {
    let mut z = hessenberg::reduce(&mut t, n, true).unwrap_or_default();
    let values = multishift::multishift_qr(&mut t, n, Some(&mut z), true, opts.iterations_per_eigenvalue)?;
    let x = vectors::schur_vectors(&t, n, &values);
    let vr = vectors::back_transform(&z, &x, &t, n);
    let pair_first: Vec<bool> = (0..n).map(|k| k + 1 < n && vectors::second_of_pair(&t, n, k + 1)).collect();
    Ok((values, vr, pair_first))
}

/// Eigenvalues and right eigenvectors of `a` (module documentation).
pub fn eigen(a: &DMatrix<f64>, opts: &EigenOptions) -> Result<Eigen, EigenError> {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: the CPU supports AVX2 (checked just above).
        return unsafe { eigen_avx2(a, opts) };
    }
    eigen_baseline(a, opts)
}

/// [`eigen_baseline`] compiled for AVX2 (module documentation, "SIMD").
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn eigen_avx2(a: &DMatrix<f64>, opts: &EigenOptions) -> Result<Eigen, EigenError> {
    eigen_baseline(a, opts)
}

#[inline(always)]
pub(crate) fn eigen_baseline(a: &DMatrix<f64>, opts: &EigenOptions) -> Result<Eigen, EigenError> {
    check(a)?;
    let n = a.nrows();
    let balanced = if opts.balance {
        let mut b = a.as_slice().to_vec();
        let d = balance::balance(&mut b, n);
        real_vectors(b, n, opts).ok().map(|(values, mut vr, pf)| {
            // V_A = D V_B: row i of every column times d_i (exact).
            for c in vr.chunks_mut(n.max(1)) {
                for (x, di) in c.iter_mut().zip(&d) {
                    *x *= di;
                }
            }
            (values, vr, pf)
        })
    } else {
        None
    };
    let (values, mut vr, pair_first) = match balanced {
        Some(r) => r,
        // Unbalanced, or the balanced QR did not converge: the plain matrix.
        None => real_vectors(a.as_slice().to_vec(), n, opts).map_err(|e| no_convergence(e, n, opts))?,
    };
    for k in 0..n {
        if k > 0 && pair_first[k - 1] {
            continue;
        }
        normalize(&mut vr, n, k, pair_first[k]);
    }
    let anorm = hessenberg::norm2(a.as_slice());
    let mut residuals = column_residuals(a.as_slice(), &vr, n, &values, &pair_first, anorm);
    let mut refined = Vec::new();
    for k in 0..n {
        if k > 0 && pair_first[k - 1] {
            residuals[k] = residuals[k - 1];
            continue;
        }
        if residuals[k] <= opts.residual_tolerance {
            continue;
        }
        refined.push(k);
        let r = refine(a, &mut vr, n, k, values[k], pair_first[k], anorm, opts);
        residuals[k] = r;
        if pair_first[k] {
            residuals[k + 1] = r;
        }
        if !(r <= opts.residual_tolerance) {
            return Err(EigenError::Residual {
                index: k,
                eigenvalue: values[k],
                residual: r,
                tolerance: opts.residual_tolerance,
            });
        }
    }
    let vectors = complex_vectors(&vr, n, &pair_first);
    Ok(Eigen { values, vectors, residuals, refined })
}

/// [`eigen`] and `V^-1`, checked: `cond_1(V)` must not exceed
/// [`EigenOptions::max_condition`] (module documentation).
pub fn decompose(a: &DMatrix<f64>, opts: &EigenOptions) -> Result<Decomposition, EigenError> {
    let e = eigen(a, opts)?;
    let (inverse, condition) = e.inverse(opts)?;
    Ok(Decomposition {
        values: e.values,
        vectors: e.vectors,
        inverse,
        residuals: e.residuals,
        condition,
        refined: e.refined,
    })
}

impl Eigen {
    /// `V^-1` and `cond_1(V)`; [`EigenError::Defective`] when the condition
    /// exceeds [`EigenOptions::max_condition`] or V is singular.
    pub fn inverse(&self, opts: &EigenOptions) -> Result<(DMatrix<Complex64>, f64), EigenError> {
        let n = self.values.len();
        let pair_first: Vec<bool> = (0..n).map(|k| self.values[k].im > 0.0).collect();
        // The real representation: re and im parts of each pair's vector.
        let mut vr = vec![0.0; n * n];
        let mut k = 0;
        while k < n {
            let v = self.vectors.column(k);
            for i in 0..n {
                vr[k * n + i] = v[i].re;
                if pair_first[k] {
                    vr[(k + 1) * n + i] = v[i].im;
                }
            }
            k += if pair_first[k] { 2 } else { 1 };
        }
        inverse_basis(&self.vectors, &vr, n, &pair_first, opts)
    }
}

/// The complex vector of column k (and k+1 for a pair) of the real representation.
fn column(vr: &[f64], n: usize, k: usize, pair: bool) -> Vec<Complex64> {
    let re = &vr[k * n..(k + 1) * n];
    if pair {
        let im = &vr[(k + 1) * n..(k + 2) * n];
        re.iter().zip(im).map(|(&r, &i)| Complex64::new(r, i)).collect()
    } else {
        re.iter().map(|&r| Complex64::new(r, 0.0)).collect()
    }
}

/// Stores a complex vector back into the real representation.
fn set_column(vr: &mut [f64], n: usize, k: usize, pair: bool, v: &[Complex64]) {
    for (i, z) in v.iter().enumerate() {
        vr[k * n + i] = z.re;
        if pair {
            vr[(k + 1) * n + i] = z.im;
        }
    }
}

/// Scales column k (a pair's vector when `pair`) to unit 2-norm with its
/// largest entry real and positive.
#[inline(always)]
fn normalize(vr: &mut [f64], n: usize, k: usize, pair: bool) {
    let mut v = column(vr, n, k, pair);
    unit_phase(&mut v);
    set_column(vr, n, k, pair, &v);
}

/// `|z|` by the fast [`hessenberg::hypot`] (num-complex's `norm` calls libm's hypot).
#[inline]
pub(crate) fn cabs(z: Complex64) -> f64 {
    hessenberg::hypot(z.re, z.im)
}

/// Unit 2-norm, largest entry (first on ties) real and positive.
#[inline(always)]
fn unit_phase(v: &mut [Complex64]) {
    let (imax, big) =
        v.iter().enumerate().fold((0, 0.0), |acc, (i, z)| if cabs(*z) > acc.1 { (i, cabs(*z)) } else { acc });
    if !(big > 0.0 && big.is_finite()) {
        return;
    }
    let phase = v[imax] / big;
    let scaled: Vec<Complex64> = v.iter().map(|z| z / big).collect();
    let nrm = scaled.iter().map(|z| z.norm_sqr()).sum::<f64>().sqrt();
    let f = 1.0 / (phase * nrm);
    for (x, s) in v.iter_mut().zip(scaled) {
        *x = s * f;
    }
}

/// Relative residual of every column: one real product `A V_r`, then per
/// pair `A (x + i y) - (a + i b)(x + i y) = (A x - a x + b y) + i (A y - b x - a y)`.
/// From `hessenberg::BLOCKED_FROM` on, `A V_r` is one matrix product
/// (matrixmultiply through nalgebra).
#[inline(always)]
fn column_residuals(
    a: &[f64],
    vr: &[f64],
    n: usize,
    values: &[Complex64],
    pair_first: &[bool],
    anorm: f64,
) -> Vec<f64> {
    let mut av = vec![0.0; n * n];
    if n >= hessenberg::BLOCKED_FROM {
        let mut out = nalgebra::DMatrixViewMut::from_slice(&mut av, n, n);
        out.gemm(1.0, &nalgebra::DMatrixView::from_slice(a, n, n), &nalgebra::DMatrixView::from_slice(vr, n, n), 0.0);
    } else {
        for c in 0..n {
            let out = &mut av[c * n..(c + 1) * n];
            for (j, &x) in vr[c * n..(c + 1) * n].iter().enumerate() {
                if x != 0.0 {
                    hessenberg::axpy(x, &a[j * n..(j + 1) * n], out);
                }
            }
        }
    }
    let mut res = vec![0.0; n];
    let scale = anorm.max(f64::MIN_POSITIVE);
    let mut k = 0;
    while k < n {
        let lam = values[k];
        let (x, ax) = (&vr[k * n..(k + 1) * n], &av[k * n..(k + 1) * n]);
        if pair_first[k] {
            let (y, ay) = (&vr[(k + 1) * n..(k + 2) * n], &av[(k + 1) * n..(k + 2) * n]);
            let (mut r2, mut v2) = (0.0, 0.0);
            for i in 0..n {
                let re = ax[i] - lam.re * x[i] + lam.im * y[i];
                let im = ay[i] - lam.im * x[i] - lam.re * y[i];
                r2 += re * re + im * im;
                v2 += x[i] * x[i] + y[i] * y[i];
            }
            res[k] = r2.sqrt() / (scale * v2.sqrt());
            res[k + 1] = res[k];
            k += 2;
        } else {
            let (mut r2, mut v2) = (0.0, 0.0);
            for i in 0..n {
                let re = ax[i] - lam.re * x[i];
                r2 += re * re;
                v2 += x[i] * x[i];
            }
            res[k] = r2.sqrt() / (scale * v2.sqrt());
            k += 1;
        }
    }
    // A zero vector or a non-finite entry must fail the check, never pass it.
    res.iter_mut().for_each(|r| {
        if !r.is_finite() {
            *r = f64::INFINITY;
        }
    });
    res
}

/// Inverse iteration on column k with the computed eigenvalue: `(A - mu I)
/// y = v`, `mu = lambda` moved by `eps ||A||` if the LU is exactly singular;
/// returns the final relative residual (the column is replaced).
#[allow(clippy::too_many_arguments)]
fn refine(
    a: &DMatrix<f64>,
    vr: &mut [f64],
    n: usize,
    k: usize,
    lambda: Complex64,
    pair: bool,
    anorm: f64,
    opts: &EigenOptions,
) -> f64 {
    let ac = a.map(|x| Complex64::new(x, 0.0));
    let residual =
        |v: &nalgebra::DVector<Complex64>| (&ac * v - v * lambda).norm() / (anorm.max(f64::MIN_POSITIVE) * v.norm());
    let mut v = nalgebra::DVector::from_vec(column(vr, n, k, pair));
    let mut best = residual(&v);
    let mut shifted = ac.clone();
    for i in 0..n {
        shifted[(i, i)] -= lambda;
    }
    let mut lu = shifted.clone().lu();
    if !lu.is_invertible() {
        for i in 0..n {
            shifted[(i, i)] -= Complex64::new(f64::EPSILON * anorm, 0.0);
        }
        lu = shifted.lu();
    }
    for _ in 0..opts.refinement_steps {
        let Some(y) = lu.solve(&v) else { break };
        let nrm = y.norm();
        if !(nrm.is_finite() && nrm > 0.0) {
            break;
        }
        let mut y: Vec<Complex64> = y.iter().copied().collect();
        unit_phase(&mut y);
        let y = nalgebra::DVector::from_vec(y);
        let r = residual(&y);
        if r < best {
            best = r;
            v = y;
        }
        if best <= opts.residual_tolerance {
            break;
        }
    }
    set_column(vr, n, k, pair, v.as_slice());
    if best.is_finite() {
        best
    } else {
        f64::INFINITY
    }
}

/// The complex V of the real representation.
#[inline(always)]
fn complex_vectors(vr: &[f64], n: usize, pair_first: &[bool]) -> DMatrix<Complex64> {
    let mut v = DMatrix::<Complex64>::zeros(n, n);
    let mut k = 0;
    while k < n {
        if pair_first[k] {
            for i in 0..n {
                let z = Complex64::new(vr[k * n + i], vr[(k + 1) * n + i]);
                v[(i, k)] = z;
                v[(i, k + 1)] = z.conj();
            }
            k += 2;
        } else {
            for i in 0..n {
                v[(i, k)] = Complex64::new(vr[k * n + i], 0.0);
            }
            k += 1;
        }
    }
    v
}

/// The inverse of the n x n column-major `a` by LU with partial pivoting
/// (GVL §3.4) and one forward and back substitution per column of the
/// identity, all by column operations; `None` at an exactly zero pivot or
/// a non-finite result. Compiled for AVX2 where the CPU has it, as
/// [`eigen`] (module documentation, "SIMD").
fn invert(a: &[f64], n: usize) -> Option<Vec<f64>> {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: the CPU supports AVX2 (checked just above).
        return unsafe { invert_avx2(a, n) };
    }
    invert_baseline(a, n)
}

/// [`invert_baseline`] compiled for AVX2.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn invert_avx2(a: &[f64], n: usize) -> Option<Vec<f64>> {
    invert_baseline(a, n)
}

#[inline(always)]
fn invert_baseline(a: &[f64], n: usize) -> Option<Vec<f64>> {
    let mut lu = a.to_vec();
    let mut perm: Vec<usize> = (0..n).collect();
    for k in 0..n {
        let (p, big) =
            (k..n).map(|i| (i, lu[i + k * n].abs())).fold((k, -1.0), |acc, x| if x.1 > acc.1 { x } else { acc });
        if !(big > 0.0) {
            return None;
        }
        if p != k {
            for j in 0..n {
                lu.swap(k + j * n, p + j * n);
            }
            perm.swap(k, p);
        }
        let (left, right) = lu.split_at_mut((k + 1) * n);
        let col = &mut left[k * n..];
        let inv = 1.0 / col[k];
        col[k + 1..n].iter_mut().for_each(|x| *x *= inv);
        for c in right.chunks_mut(n) {
            let f = c[k];
            if f != 0.0 {
                hessenberg::axpy(-f, &col[k + 1..n], &mut c[k + 1..n]);
            }
        }
    }
    // Column j of the inverse solves L U x = e_{perm^-1(j)}: P A = L U.
    let mut out = vec![0.0; n * n];
    for (r, &pr) in perm.iter().enumerate() {
        let x = &mut out[pr * n..(pr + 1) * n];
        x[r] = 1.0;
        for c in r..n {
            let xc = x[c];
            if xc != 0.0 {
                hessenberg::axpy(-xc, &lu[c * n + c + 1..(c + 1) * n], &mut x[c + 1..]);
            }
        }
        for c in (0..n).rev() {
            x[c] /= lu[c + c * n];
            let xc = x[c];
            if xc != 0.0 {
                hessenberg::axpy(-xc, &lu[c * n..c * n + c], &mut x[..c]);
            }
        }
    }
    out.iter().all(|x| x.is_finite()).then_some(out)
}

/// `V^-1 = P^-1 V_r^-1` and `cond_1(V)`.
fn inverse_basis(
    v: &DMatrix<Complex64>,
    vr: &[f64],
    n: usize,
    pair_first: &[bool],
    opts: &EigenOptions,
) -> Result<(DMatrix<Complex64>, f64), EigenError> {
    let defective = |condition: f64| EigenError::Defective { condition, limit: opts.max_condition };
    let wr = DMatrix::from_column_slice(n, n, &invert(vr, n).ok_or(defective(f64::INFINITY))?);
    let mut w = DMatrix::<Complex64>::zeros(n, n);
    let mut k = 0;
    while k < n {
        if pair_first[k] {
            for j in 0..n {
                let (x, y) = (wr[(k, j)], wr[(k + 1, j)]);
                w[(k, j)] = Complex64::new(0.5 * x, -0.5 * y);
                w[(k + 1, j)] = Complex64::new(0.5 * x, 0.5 * y);
            }
            k += 2;
        } else {
            for j in 0..n {
                w[(k, j)] = Complex64::new(wr[(k, j)], 0.0);
            }
            k += 1;
        }
    }
    let norm1 =
        |m: &DMatrix<Complex64>| m.column_iter().map(|c| c.iter().map(|z| cabs(*z)).sum::<f64>()).fold(0.0, f64::max);
    let condition = norm1(v) * norm1(&w);
    if !(condition <= opts.max_condition) {
        return Err(defective(condition));
    }
    Ok((w, condition))
}

#[cfg(test)]
mod tests;
