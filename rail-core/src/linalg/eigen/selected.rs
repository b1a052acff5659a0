//! Eigenvalues with the Hessenberg form kept, and the right eigenvectors
//! of chosen eigenvalues by inverse iteration on it (LAPACK's dhsein and
//! dlaein method; Golub & Van Loan, *Matrix Computations*, 4th ed.,
//! §7.6.1).
//!
//! A speed grid needs every eigenvalue at every speed but only a few
//! vectors: the labels of the least damped modes, and the shapes where the
//! tracking between speeds is ambiguous. [`spectrum`] is the
//! eigenvalue-only QR of [`super::eigenvalues`] (the same balancing,
//! reduction and QR, so the same eigenvalues to the bit; tested) that also
//! keeps `H` and the reduction's reflectors. [`Spectrum::vector`] then
//! costs `O(n^2)` per eigenvalue: one LU of the Hessenberg `H - lambda I`
//! (partial pivoting between neighbouring rows), one or two triangular
//! solves, `x = D Q y` (the reflectors, then the balancing scale), where
//! the full decomposition spends `15 n^3` flops on Schur vectors and
//! back-substitution for all of them. Every vector's residual
//! `||A x - lambda x|| / (||A||_F ||x||)` is checked on the original A
//! against [`EigenOptions::residual_tolerance`], as [`super::eigen`]
//! checks its columns; a failing one is an error, for the caller to fall
//! back to the full decomposition.
//!
//! For an eigenvalue of multiplicity above one (identical bogies) the
//! vector is one vector of its eigenspace, as from the full decomposition;
//! which one is not defined by either.

use super::hessenberg::{self, Reflector};
use super::{balance, cabs, check, no_convergence, schur, unit_phase, EigenError, EigenOptions};
use nalgebra::DMatrix;
use num_complex::Complex64;

/// The eigenvalues of a real square matrix (Schur order, a complex pair as
/// `(+Im, -Im)`) and what [`Spectrum::vector`] needs: the Hessenberg form of
/// the balanced matrix, its reflectors and the balancing scale.
#[derive(Clone, Debug)]
pub struct Spectrum {
    /// The eigenvalues, equal to [`super::eigenvalues`]'s to the bit.
    pub values: Vec<Complex64>,
    /// Upper Hessenberg `H = Q^T D^-1 A D Q`, column-major.
    h: Vec<f64>,
    /// The reflectors of Q ([`hessenberg::reflect`]).
    reflectors: Vec<Reflector>,
    /// The balancing `D` (powers of two); `None` when A was not balanced.
    scale: Option<Vec<f64>>,
    /// `||H||_1`, for the perturbation of exactly singular pivots.
    hnorm: f64,
}

/// Eigenvalues of `a`, with the Hessenberg form kept (module documentation).
pub fn spectrum(a: &DMatrix<f64>, opts: &EigenOptions) -> Result<Spectrum, EigenError> {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: the CPU supports AVX2 (checked just above).
        return unsafe { spectrum_avx2(a, opts) };
    }
    spectrum_baseline(a, opts)
}

/// [`spectrum_baseline`] compiled for AVX2 (the eigen module's "SIMD").
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn spectrum_avx2(a: &DMatrix<f64>, opts: &EigenOptions) -> Result<Spectrum, EigenError> {
    spectrum_baseline(a, opts)
}

/// The steps of [`super::eigenvalues_baseline`], in the same order, with H
/// copied before the QR overwrites it.
#[inline(always)]
fn spectrum_baseline(a: &DMatrix<f64>, opts: &EigenOptions) -> Result<Spectrum, EigenError> {
    check(a)?;
    let n = a.nrows();
    if opts.balance {
        let mut b = a.as_slice().to_vec();
        let d = balance::balance(&mut b, n);
        if let Ok(s) = reduced(b, n, Some(d), opts) {
            return Ok(s);
        }
    }
    reduced(a.as_slice().to_vec(), n, None, opts).map_err(|e| no_convergence(e, n, opts))
}

#[inline(always)]
fn reduced(
    mut h: Vec<f64>,
    n: usize,
    scale: Option<Vec<f64>>,
    opts: &EigenOptions,
) -> Result<Spectrum, schur::NotConverged> {
    let reflectors = hessenberg::reflect(&mut h, n);
    let mut t = h.clone();
    let values = schur::francis_qr(&mut t, n, None, false, opts.iterations_per_eigenvalue)?;
    let hnorm =
        (0..n).map(|j| h[j * n..(j * n + (j + 2).min(n))].iter().map(|x| x.abs()).sum::<f64>()).fold(0.0, f64::max);
    Ok(Spectrum { values, h, reflectors, scale, hnorm })
}

impl Spectrum {
    /// Order of the matrix.
    pub fn order(&self) -> usize {
        self.values.len()
    }

    /// The right eigenvector of `values[k]` of the matrix `a` this spectrum
    /// was computed from: unit 2-norm, largest entry (first on ties) real
    /// and positive, as [`super::eigen`]'s columns. Inverse iteration on H
    /// (module documentation); [`EigenError::Residual`] when its residual on
    /// `a` exceeds the tolerance.
    pub fn vector(&self, a: &DMatrix<f64>, k: usize, opts: &EigenOptions) -> Result<Vec<Complex64>, EigenError> {
        let n = self.order();
        let lambda = self.values[k];
        let mut x = self.inverse_iteration(lambda);
        hessenberg::apply_q(&self.reflectors, &mut x);
        if let Some(d) = &self.scale {
            for (xi, di) in x.iter_mut().zip(d) {
                *xi *= *di;
            }
        }
        unit_phase(&mut x);
        let residual = residual(a.as_slice(), n, lambda, &x);
        if residual <= opts.residual_tolerance {
            Ok(x)
        } else {
            Err(EigenError::Residual { index: k, eigenvalue: lambda, residual, tolerance: opts.residual_tolerance })
        }
    }

    /// `y` with `(H - lambda I) y = 0` to round-off, by dlaein's method:
    /// LU of the Hessenberg `H - lambda I` with row interchanges between
    /// neighbours (an exactly zero pivot replaced by `eps ||H||_1`), the
    /// first solve with U alone on a vector of ones (taking `L^-1` of it as
    /// the start), accepted once its 1-norm has grown by `0.1 / sqrt(n)`
    /// over `eps ||H||_1`; otherwise up to two more steps with L and U.
    fn inverse_iteration(&self, lambda: Complex64) -> Vec<Complex64> {
        let n = self.order();
        let zero = Complex64::new(0.0, 0.0);
        if n == 0 {
            return Vec::new();
        }
        let eps3 = (self.hnorm * f64::EPSILON).max(f64::MIN_POSITIVE);
        // U column-major (upper triangle used), L as the multipliers and swaps.
        let mut u = vec![zero; n * n];
        for j in 0..n {
            for i in 0..(j + 2).min(n) {
                u[i + j * n] = Complex64::new(self.h[i + j * n], 0.0);
            }
            u[j + j * n] -= lambda;
        }
        let mut mult = vec![zero; n.saturating_sub(1)];
        let mut swap = vec![false; n.saturating_sub(1)];
        for i in 0..n - 1 {
            if cabs(u[i + i * n]) < cabs(u[i + 1 + i * n]) {
                swap[i] = true;
                for j in i..n {
                    u.swap(i + j * n, i + 1 + j * n);
                }
            }
            if u[i + i * n] == zero {
                u[i + i * n] = Complex64::new(eps3, 0.0);
            }
            let m = u[i + 1 + i * n] / u[i + i * n];
            mult[i] = m;
            u[i + 1 + i * n] = zero;
            if m != zero {
                for j in i + 1..n {
                    let t = u[i + j * n];
                    u[i + 1 + j * n] -= m * t;
                }
            }
        }
        if u[n - 1 + (n - 1) * n] == zero {
            u[n - 1 + (n - 1) * n] = Complex64::new(eps3, 0.0);
        }
        let back = |y: &mut [Complex64]| {
            for j in (0..n).rev() {
                let yj = y[j] / u[j + j * n];
                y[j] = yj;
                for (yi, uij) in y[..j].iter_mut().zip(&u[j * n..j * n + j]) {
                    *yi -= uij * yj;
                }
            }
        };
        let growto = 0.1 / (n as f64).sqrt();
        let norm1 = |y: &[Complex64]| y.iter().map(|z| z.re.abs() + z.im.abs()).sum::<f64>();
        let mut y = vec![Complex64::new(1.0, 0.0); n];
        back(&mut y);
        for _ in 0..2 {
            let s = norm1(&y);
            if !(s.is_finite() && s > 0.0) || s * eps3 >= growto {
                break;
            }
            for z in y.iter_mut() {
                *z /= s;
            }
            for i in 0..n - 1 {
                if swap[i] {
                    y.swap(i, i + 1);
                }
                let t = y[i];
                y[i + 1] -= mult[i] * t;
            }
            back(&mut y);
        }
        y
    }
}

/// `||A x - lambda x|| / (||A||_F ||x||)`, `a` real n x n column-major;
/// infinite when not finite (a failed vector must not pass).
fn residual(a: &[f64], n: usize, lambda: Complex64, x: &[Complex64]) -> f64 {
    let mut r: Vec<Complex64> = x.iter().map(|xi| -lambda * xi).collect();
    for (j, xj) in x.iter().enumerate() {
        if *xj == Complex64::new(0.0, 0.0) {
            continue;
        }
        for (ri, aij) in r.iter_mut().zip(&a[j * n..(j + 1) * n]) {
            *ri += xj * *aij;
        }
    }
    let rn = r.iter().map(|z| z.norm_sqr()).sum::<f64>().sqrt();
    let xn = x.iter().map(|z| z.norm_sqr()).sum::<f64>().sqrt();
    let out = rn / (hessenberg::norm2(a).max(f64::MIN_POSITIVE) * xn);
    if out.is_finite() {
        out
    } else {
        f64::INFINITY
    }
}
