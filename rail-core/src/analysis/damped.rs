//! Damped (complex) modes of the first-order system
//!
//! ```text
//! x = [q; q'],   x' = A x + G u + G_rate u',
//! A = [0 I; -M^-1 K  -M^-1 C],   G = [0; M^-1 B],   G_rate = [0; M^-1 B_rate]
//! ```
//!
//! extended to `x = [q; q'; z]` by the internal states of the suspension
//! elements ([`state_matrix_with`]).
//!
//! where the creep terms make C proportional to 1/v and K non-symmetric.
//!
//! The eigenvalues and vectors of A come from [`crate::linalg::eigen`],
//! the one eigen-solver (Hessenberg, Francis QR with LAPACK-grade
//! safeguards, back-substituted eigenvectors, every column's residual
//! checked, `V^-1` from the real representation; no balancing). This
//! module only builds A and reads the modes off the decomposition.

use crate::linalg::eigen::{self as solver, EigenOptions};
use crate::system::Internal;
use nalgebra::{DMatrix, DVector};
use num_complex::Complex64;

pub use crate::linalg::eigen::{Decomposition, Eigen, EigenError};

/// Why the damped modes could not be computed.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum DampedError {
    /// M cannot be inverted, so A does not exist.
    #[error("the mass matrix is singular")]
    SingularMass,
    /// M, C or K has a NaN or infinite entry.
    #[error("non-finite entry in the system matrices")]
    NonFinite,
    /// An internal state has no damping (C_zz singular), so its rate is undefined.
    #[error("the damping of the suspension elements' internal states (C_zz) is singular")]
    SingularInternalDamping,
    /// The eigen-solver's error (no convergence, residual, defective basis).
    #[error("{0}")]
    Eigen(#[from] EigenError),
}

/// State matrix `A = [0 I; -M^-1 K  -M^-1 C]` (2n x 2n) and `M^-1`, of a
/// system without internal states ([`state_matrix_with`] with none).
pub fn state_matrix(
    m: &DMatrix<f64>,
    c: &DMatrix<f64>,
    k: &DMatrix<f64>,
) -> Result<(DMatrix<f64>, DMatrix<f64>), DampedError> {
    state_matrix_with(m, c, k, &Internal::default())
}

/// The one home of the first-order state matrix: `x = [q; q'; z]` with
/// the m internal states z of the suspension elements
/// ([`crate::system::Internal`]), (2n + m) x (2n + m):
///
/// ```text
///     [ 0                   I          0             ]
/// A = [ -M^-1 (K + K_qq)    -M^-1 C    -M^-1 K_qz    ]
///     [ -C_zz^-1 K_zq       0          -C_zz^-1 K_zz ]
/// ```
///
/// and `M^-1`. Without internal states it is `[0 I; -M^-1 K  -M^-1 C]`;
/// the mode shapes are the first n rows of the eigenvectors either way.
pub fn state_matrix_with(
    m: &DMatrix<f64>,
    c: &DMatrix<f64>,
    k: &DMatrix<f64>,
    internal: &Internal,
) -> Result<(DMatrix<f64>, DMatrix<f64>), DampedError> {
    if m.iter().chain(c.iter()).chain(k.iter()).any(|x| !x.is_finite()) {
        return Err(DampedError::NonFinite);
    }
    let n = m.nrows();
    let nz = internal.len();
    let minv = m.clone().lu().try_inverse().ok_or(DampedError::SingularMass)?;
    let mut a = DMatrix::zeros(2 * n + nz, 2 * n + nz);
    for i in 0..n {
        a[(i, n + i)] = 1.0;
    }
    let mc = -(&minv * c);
    a.view_mut((n, n), (n, n)).copy_from(&mc);
    if nz == 0 {
        let mk = -(&minv * k);
        a.view_mut((n, 0), (n, n)).copy_from(&mk);
        return Ok((a, minv));
    }
    let blocks = [&internal.k_qq, &internal.k_qz, &internal.k_zz, &internal.c_zz];
    if blocks.iter().any(|b| b.iter().any(|x| !x.is_finite())) {
        return Err(DampedError::NonFinite);
    }
    let czinv = internal.c_zz.clone().lu().try_inverse().ok_or(DampedError::SingularInternalDamping)?;
    a.view_mut((n, 0), (n, n)).copy_from(&(-(&minv * (k + &internal.k_qq))));
    a.view_mut((n, 2 * n), (n, nz)).copy_from(&(-(&minv * &internal.k_qz)));
    a.view_mut((2 * n, 0), (nz, n)).copy_from(&(-(&czinv * internal.k_qz.transpose())));
    a.view_mut((2 * n, 2 * n), (nz, nz)).copy_from(&(-(&czinv * &internal.k_zz)));
    Ok((a, minv))
}

/// `A = V diag(lambda) V^-1` with the default [`EigenOptions`]
/// (residuals <= 1e-12 relative, `cond_1(V) <= 1e7`).
pub fn eigen(a: &DMatrix<f64>) -> Result<Decomposition, DampedError> {
    Ok(solver::decompose(a, &EigenOptions::default())?)
}

/// Right eigenvectors only (no `V^-1`, so a defective matrix is no error):
/// what mode shapes and tracking need.
pub fn right_eigen(a: &DMatrix<f64>) -> Result<Eigen, DampedError> {
    Ok(solver::eigen(a, &EigenOptions::default())?)
}

/// Eigenvalues only, in Schur order.
pub fn eigenvalues(a: &DMatrix<f64>) -> Result<Vec<Complex64>, DampedError> {
    Ok(solver::eigenvalues(a, &EigenOptions::default())?)
}

/// One damped mode of the second-order system.
#[derive(Clone, Debug)]
pub struct DampedMode {
    /// Eigenvalue `lambda = -zeta w_n + i w_d` [1/s].
    pub eigenvalue: Complex64,
    /// Damped frequency `Im(lambda) / 2 pi` [Hz].
    pub frequency_hz: f64,
    /// Damping ratio `-Re(lambda) / |lambda|` (negative: unstable).
    pub damping_ratio: f64,
    /// Displacement part of the eigenvector (n entries), unit 2-norm,
    /// largest entry real and positive.
    pub shape: DVector<Complex64>,
}

/// Damped modes of `M q'' + C q' + K q = 0`: one per complex-conjugate pair
/// (the one with Im >= 0) and one per real eigenvalue, sorted by damping
/// ratio, least damped first.
pub fn damped_modes(
    m: &DMatrix<f64>,
    c: &DMatrix<f64>,
    k: &DMatrix<f64>,
) -> Result<(Vec<DampedMode>, Decomposition), DampedError> {
    let (a, _) = state_matrix(m, c, k)?;
    let dec = eigen(&a)?;
    let mut modes: Vec<DampedMode> =
        modes_of(&dec.values, &dec.vectors, m.nrows()).into_iter().map(|(_, mode)| mode).collect();
    modes.sort_by(|x, y| x.damping_ratio.total_cmp(&y.damping_ratio));
    Ok((modes, dec))
}

/// The modes of a decomposed state matrix of an n-DOF system (eigenvalues
/// and right eigenvectors of A): one per conjugate pair (the eigenvalue
/// with Im >= 0) and one per real eigenvalue, each with its column index,
/// in the decomposition's order.
pub fn modes_of(values: &[Complex64], vectors: &DMatrix<Complex64>, n: usize) -> Vec<(usize, DampedMode)> {
    let mut modes = Vec::new();
    for (i, &l) in values.iter().enumerate() {
        if l.im < 0.0 {
            continue;
        }
        let column: Vec<Complex64> = vectors.column(i).rows(0, n).iter().copied().collect();
        let shape = displacement_shape(&column, n);
        let (frequency_hz, damping_ratio) = frequency_and_damping(l);
        modes.push((i, DampedMode { eigenvalue: l, frequency_hz, damping_ratio, shape }));
    }
    modes
}

/// `(Im(lambda) / 2 pi [Hz], -Re(lambda) / |lambda| [-])` of one
/// eigenvalue (damping ratio 0 for `lambda = 0`).
pub fn frequency_and_damping(l: Complex64) -> (f64, f64) {
    let mag = l.norm();
    (l.im / (2.0 * std::f64::consts::PI), if mag > 0.0 { -l.re / mag } else { 0.0 })
}

/// Displacement part (first n entries) of a right eigenvector of A, unit
/// 2-norm, largest entry real and positive (the shapes of [`modes_of`]).
pub fn displacement_shape(vector: &[Complex64], n: usize) -> DVector<Complex64> {
    let mut shape = DVector::from_column_slice(&vector[..n]);
    let nrm = shape.norm();
    if nrm > 0.0 {
        shape /= Complex64::new(nrm, 0.0);
    }
    let (imax, big) =
        shape.iter().enumerate().fold((0, 0.0), |acc, (j, z)| if z.norm() > acc.1 { (j, z.norm()) } else { acc });
    if big > 0.0 {
        let ph = shape[imax] / Complex64::new(big, 0.0);
        shape /= ph;
    }
    shape
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cplx(a: &DMatrix<f64>) -> DMatrix<Complex64> {
        a.map(|x| Complex64::new(x, 0.0))
    }

    /// 1-dof: lambda = -zeta wn +- i wn sqrt(1 - zeta^2).
    #[test]
    fn one_dof_damped_oscillator() {
        let (m, c, k) = (2.0, 0.8, 200.0);
        let (modes, _) = damped_modes(
            &DMatrix::from_element(1, 1, m),
            &DMatrix::from_element(1, 1, c),
            &DMatrix::from_element(1, 1, k),
        )
        .expect("modes");
        let wn: f64 = (k / m).sqrt();
        let zeta = c / (2.0 * (k * m).sqrt());
        assert_eq!(modes.len(), 1);
        assert!((modes[0].damping_ratio - zeta).abs() < 1e-12);
        assert!((modes[0].frequency_hz - wn * (1.0 - zeta * zeta).sqrt() / (2.0 * std::f64::consts::PI)).abs() < 1e-12);
    }

    /// Repeated eigenvalues (two identical uncoupled oscillators) still give
    /// an invertible eigenvector basis.
    #[test]
    fn repeated_modes_give_a_basis() {
        let m = DMatrix::identity(2, 2);
        let c = DMatrix::identity(2, 2) * 0.1;
        let k = DMatrix::identity(2, 2) * 50.0;
        let (a, _) = state_matrix(&m, &c, &k).expect("A");
        let dec = eigen(&a).expect("eigen");
        let recon = &dec.vectors * DMatrix::from_diagonal(&DVector::from_vec(dec.values.clone())) * &dec.inverse;
        assert!((recon - cplx(&a)).norm() < 1e-10 * a.norm());
    }

    /// A non-symmetric (circulatory) stiffness, as creep gives: the
    /// decomposition reconstructs A.
    #[test]
    fn non_symmetric_reconstructs() {
        let m = DMatrix::from_diagonal(&DVector::from_vec(vec![1.0, 2.0, 0.5]));
        let c = DMatrix::from_row_slice(3, 3, &[0.3, 0.0, 0.1, 0.0, 0.2, 0.0, 0.1, 0.0, 0.4]);
        let k = DMatrix::from_row_slice(3, 3, &[100.0, -30.0, 5.0, -10.0, 80.0, 0.0, 20.0, 0.0, 60.0]);
        let (a, _) = state_matrix(&m, &c, &k).expect("A");
        let dec = eigen(&a).expect("eigen");
        let recon = &dec.vectors * DMatrix::from_diagonal(&DVector::from_vec(dec.values.clone())) * &dec.inverse;
        assert!((recon - cplx(&a)).norm() < 1e-10 * a.norm());
    }
}
