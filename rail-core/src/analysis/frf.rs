//! Receptances: the harmonic response per unit input,
//! `H(w) = (K - w^2 M + i w C)^-1 (B + i w B_rate)` [m (or rad) per m of
//! input], with `q(t) = Re(H(w) U e^{i w t})`.
//!
//! One implementation, generic over the nalgebra dimension, serves the
//! dynamic (`DMatrix`) and the fixed-size (`SMatrix`) paths.

use nalgebra::allocator::Allocator;
use nalgebra::{DefaultAllocator, Dim, DimMin, OMatrix};
use num_complex::Complex64;

/// Errors of the receptance computation.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum FrfError {
    /// The frequency [Hz] is not finite and > 0.
    #[error("frequency must be finite and > 0, got {0} Hz (f = 0 is singular when the model has rigid-body modes)")]
    BadFrequency(f64),
    /// `Z(w)` has no LU inverse at this frequency [Hz].
    #[error("the dynamic stiffness K - w^2 M + i w C is singular at {0} Hz")]
    Singular(f64),
}

/// Dynamic stiffness `Z(w) = K - w^2 M + i w C` at circular frequency `w` [rad/s].
pub fn dynamic_stiffness<D: Dim>(
    m: &OMatrix<f64, D, D>,
    c: &OMatrix<f64, D, D>,
    k: &OMatrix<f64, D, D>,
    w: f64,
) -> OMatrix<Complex64, D, D>
where
    DefaultAllocator: Allocator<D, D>,
{
    let (nr, nc) = m.shape_generic();
    OMatrix::from_fn_generic(nr, nc, |i, j| Complex64::new(k[(i, j)] - w * w * m[(i, j)], w * c[(i, j)]))
}

/// Circular frequency `w = 2 pi f` [rad/s] of a valid frequency `f_hz` > 0.
pub fn circular_frequency(f_hz: f64) -> Result<f64, FrfError> {
    if !(f_hz.is_finite() && f_hz > 0.0) {
        return Err(FrfError::BadFrequency(f_hz));
    }
    Ok(2.0 * std::f64::consts::PI * f_hz)
}

/// Complex forcing per unit input, `B + i w B_rate` (no rate term when
/// `b_rate` is `None`).
pub fn forcing<D: Dim, I: Dim>(
    b: &OMatrix<f64, D, I>,
    b_rate: Option<&OMatrix<f64, D, I>>,
    w: f64,
) -> OMatrix<Complex64, D, I>
where
    DefaultAllocator: Allocator<D, I>,
{
    let (nr, nc) = b.shape_generic();
    OMatrix::from_fn_generic(nr, nc, |i, j| Complex64::new(b[(i, j)], b_rate.map(|br| w * br[(i, j)]).unwrap_or(0.0)))
}

/// `Err(Singular)` if a solved receptance holds a non-finite entry.
pub fn check_finite<D: Dim, I: Dim>(
    h: OMatrix<Complex64, D, I>,
    f_hz: f64,
) -> Result<OMatrix<Complex64, D, I>, FrfError>
where
    DefaultAllocator: Allocator<D, I>,
{
    if h.iter().any(|x| !x.re.is_finite() || !x.im.is_finite()) {
        return Err(FrfError::Singular(f_hz));
    }
    Ok(h)
}

/// Receptance matrix at frequency `f_hz` [Hz], through a complex LU with
/// partial pivoting. `b_rate` is the input-rate matrix (forces per m/s of
/// input), if the model has one.
pub fn receptance<D: DimMin<D, Output = D>, I: Dim>(
    m: &OMatrix<f64, D, D>,
    c: &OMatrix<f64, D, D>,
    k: &OMatrix<f64, D, D>,
    b: &OMatrix<f64, D, I>,
    b_rate: Option<&OMatrix<f64, D, I>>,
    f_hz: f64,
) -> Result<OMatrix<Complex64, D, I>, FrfError>
where
    DefaultAllocator: Allocator<D, D> + Allocator<D, I> + Allocator<D>,
{
    let w = circular_frequency(f_hz)?;
    let lu = dynamic_stiffness(m, c, k, w).lu();
    let h = lu.solve(&forcing(b, b_rate, w)).ok_or(FrfError::Singular(f_hz))?;
    check_finite(h, f_hz)
}

/// [`receptance`] of a system whose suspension elements have internal
/// states: `Z(w) = K - w^2 M + i w C + K_qq - K_qz (K_zz + i w C_zz)^-1
/// K_zq` ([`crate::system::Internal::dynamic_stiffness`]), the internal
/// states eliminated at each frequency. The dense receptance's one home;
/// the state-space resolvent `C (i w I - A)^-1 B` of the same system is
/// checked against it (statespace tests).
pub fn receptance_internal(
    m: &nalgebra::DMatrix<f64>,
    c: &nalgebra::DMatrix<f64>,
    k: &nalgebra::DMatrix<f64>,
    internal: &crate::system::Internal,
    b: &nalgebra::DMatrix<f64>,
    b_rate: Option<&nalgebra::DMatrix<f64>>,
    f_hz: f64,
) -> Result<nalgebra::DMatrix<Complex64>, FrfError> {
    if internal.is_empty() {
        return receptance(m, c, k, b, b_rate, f_hz);
    }
    let w = circular_frequency(f_hz)?;
    let extra = internal.dynamic_stiffness(w).ok_or(FrfError::Singular(f_hz))?;
    let z = dynamic_stiffness(m, c, k, w) + extra;
    let h = z.lu().solve(&forcing(b, b_rate, w)).ok_or(FrfError::Singular(f_hz))?;
    check_finite(h, f_hz)
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{DMatrix, SMatrix};

    /// 1-dof oscillator driven through a spring k_b from a moving base u:
    /// H = k_b / (k - w^2 m + i w c), the textbook receptance (e.g. Rao,
    /// Mechanical Vibrations, sec. 3.6).
    #[test]
    fn one_dof_closed_form() {
        let (m, c, k, kb) = (10.0, 3.0, 4.0e3, 1.5e3);
        for f in [0.5, 3.0, 3.2, 10.0] {
            let w = 2.0 * std::f64::consts::PI * f;
            let want = Complex64::new(kb, 0.0) / Complex64::new(k - w * w * m, w * c);
            let h = receptance(
                &SMatrix::<f64, 1, 1>::new(m),
                &SMatrix::<f64, 1, 1>::new(c),
                &SMatrix::<f64, 1, 1>::new(k),
                &SMatrix::<f64, 1, 1>::new(kb),
                None,
                f,
            )
            .expect("solvable");
            assert!((h[(0, 0)] - want).norm() < 1e-14 * want.norm(), "f={f}");
        }
    }

    #[test]
    fn fixed_and_dynamic_agree_and_rates_enter_with_iw() {
        let m = SMatrix::<f64, 2, 2>::new(2.0, 0.0, 0.0, 1.0);
        let c = SMatrix::<f64, 2, 2>::new(0.4, -0.1, -0.1, 0.3);
        let k = SMatrix::<f64, 2, 2>::new(300.0, -100.0, -100.0, 100.0);
        let b = SMatrix::<f64, 2, 1>::new(0.0, 100.0);
        let br = SMatrix::<f64, 2, 1>::new(0.0, 0.3);
        let hs = receptance(&m, &c, &k, &b, Some(&br), 1.7).expect("fixed");
        let to_d = |x: &SMatrix<f64, 2, 2>| DMatrix::from_column_slice(2, 2, x.as_slice());
        let hd = receptance(
            &to_d(&m),
            &to_d(&c),
            &to_d(&k),
            &DMatrix::from_column_slice(2, 1, b.as_slice()),
            Some(&DMatrix::from_column_slice(2, 1, br.as_slice())),
            1.7,
        )
        .expect("dynamic");
        for i in 0..2 {
            assert!((hs[(i, 0)] - hd[(i, 0)]).norm() < 1e-14 * hs[(i, 0)].norm());
        }
        // Z H = B + i w B_rate
        let w = 2.0 * std::f64::consts::PI * 1.7;
        let z = dynamic_stiffness(&m, &c, &k, w);
        let r = z * hs;
        assert!((r[(1, 0)] - Complex64::new(100.0, 0.3 * w)).norm() < 1e-10);
    }

    #[test]
    fn zero_frequency_is_refused() {
        let one = SMatrix::<f64, 1, 1>::new(1.0);
        assert_eq!(receptance(&one, &one, &one, &one, None, 0.0).map(|_| ()), Err(FrfError::BadFrequency(0.0)));
    }
}
