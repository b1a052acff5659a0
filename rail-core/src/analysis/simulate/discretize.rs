//! Exact discretization of the first-order system with a first-order hold
//! (FOH) on the input.
//!
//! # Continuous system
//!
//! ```text
//! x = [q; q'],   x' = A x + G u + G_rate u',
//! A = [0 I; -M^-1 K  -M^-1 C],   G = [0; M^-1 B],   G_rate = [0; M^-1 B_rate]
//! ```
//!
//! ([`crate::statespace::Plant`], whose `b` and `b_rate` are `G` and
//! `G_rate` here; the same `A` as the damped modes and the modal
//! receptances). With the suspension elements' internal states (Maxwell
//! elements) `x = [q; q'; z]` and A is the (2n + m) square of
//! [`crate::damped::state_matrix_with`]: the discretisation below is exact
//! for it as for any linear A.
//!
//! # First-order hold
//!
//! Between samples the input is taken as linear, `u(t_k + s) = u_k + (s/h)
//! (u_{k+1} - u_k)` for `0 <= s <= h`, so `u'` is the constant
//! `(u_{k+1} - u_k) / h` there. Then, exactly,
//!
//! ```text
//! x_{k+1} = Phi x_k + Gamma_0 u_k + Gamma_1 u_{k+1},
//! Phi = e^{A h},   Psi_0 = int_0^h e^{A s} ds,   Psi_1 = int_0^h e^{A (h - s)} (s/h) ds,
//! Gamma_1 = Psi_1 G + Psi_0 G_rate / h,   Gamma_0 = Psi_0 G - Gamma_1,
//! ```
//!
//! all read off one matrix exponential of an augmented matrix (C. F. Van
//! Loan, "Computing integrals involving the matrix exponential", IEEE
//! Trans. Automatic Control 23 (1978) 395-404; Franklin, Powell & Workman,
//! *Digital Control of Dynamic Systems*, 3rd ed., 1998, sec. 6.3.2, for the
//! FOH form):
//!
//! ```text
//!     [ A h   G h   G_rate ]            [ Phi   Psi_0 G   Psi_1 G + Psi_0 G_rate / h ]
//! exp [ 0     0     I      ]       =    [ 0     I         I                        ]
//!     [ 0     0     0      ]            [ 0     0         I                        ]
//! ```
//!
//! (the augmented ODE `x' = A x + G u + G_rate w / h`, `u' = w / h`,
//! `w' = 0`, integrated over one step from `(x_k, u_k, w = u_{k+1} - u_k)`).
//! The exponential is nalgebra's `Matrix::exp`, the scaling-and-squaring
//! Padé algorithm of Al-Mohy & Higham (SIAM J. Matrix Anal. Appl. 31 (2009)
//! 970-989, a refinement of Higham, SIAM J. Matrix Anal. Appl. 26 (2005)
//! 1179-1193), ported from SciPy's `expm`, the same algorithm as
//! `scipy.signal.cont2discrete`.
//!
//! The result is exact for piecewise-linear inputs, whatever the stiffness:
//! the creep terms at low speed put eigenvalues near `-1.7e4 1/s`, and a 1 ms
//! step maps them to `e^{-17}`, not to an unstable explicit-integrator
//! amplification. (A zero-order hold cannot carry `u'`, which is a train
//! of impulses for a staircase input; the FOH is the simplest hold that
//! does.) For a smooth input the only error is the hold itself: for a
//! harmonic of circular frequency `w` the piecewise-linear interpolant's
//! fundamental is `sinc^2(w h / 2) = 1 - (w h)^2 / 12 + ...` of the
//! harmonic, plus aliases at `w + 2 pi j / h`.

use super::SimulationError;
use crate::statespace::Plant;
use nalgebra::DMatrix;

/// `x_{k+1} = Phi x_k + Gamma_0 u_k + Gamma_1 u_{k+1}` at step `h` (module docs).
#[derive(Clone, Debug, PartialEq)]
pub struct Discrete {
    /// Time step [s].
    pub h: f64,
    /// State transition `Phi = e^{A h}`.
    pub phi: DMatrix<f64>,
    /// Input matrix of `u_k`, `Gamma_0 = Psi_0 G - Gamma_1`.
    pub gamma0: DMatrix<f64>,
    /// Input matrix of `u_{k+1}`, `Gamma_1 = Psi_1 G + Psi_0 G_rate / h`.
    pub gamma1: DMatrix<f64>,
}

/// FOH discretization of `ss` at step `h` [s] (module docs).
pub fn first_order_hold(ss: &Plant, h: f64) -> Result<Discrete, SimulationError> {
    if !(h.is_finite() && h > 0.0) {
        return Err(SimulationError::Spec(format!("time step {h} s: expected a finite step > 0")));
    }
    let (ns, ni) = (ss.nstate(), ss.ninput());
    if ss.a.iter().chain(ss.b.iter()).chain(ss.b_rate.iter()).any(|x| !x.is_finite()) {
        return Err(SimulationError::NonFinite("state matrices".into()));
    }
    let dim = ns + 2 * ni;
    let mut big = DMatrix::zeros(dim, dim);
    big.view_mut((0, 0), (ns, ns)).copy_from(&(&ss.a * h));
    big.view_mut((0, ns), (ns, ni)).copy_from(&(&ss.b * h));
    big.view_mut((0, ns + ni), (ns, ni)).copy_from(&ss.b_rate);
    for i in 0..ni {
        big[(ns + i, ns + ni + i)] = 1.0;
    }
    let e = big.exp();
    if e.iter().any(|x| !x.is_finite()) {
        return Err(SimulationError::NonFinite(format!("the matrix exponential at h = {h} s")));
    }
    let phi = e.view((0, 0), (ns, ns)).into_owned();
    let psi0g = e.view((0, ns), (ns, ni)).into_owned();
    let gamma1 = e.view((0, ns + ni), (ns, ni)).into_owned();
    let gamma0 = &psi0g - &gamma1;
    Ok(Discrete { h, phi, gamma0, gamma1 })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::response::System;
    use nalgebra::DVector;
    use num_complex::Complex64;

    fn one(x: f64) -> DMatrix<f64> {
        DMatrix::from_element(1, 1, x)
    }

    /// 1-dof oscillator `m q'' + c q' + k q = b u + b_r u'`: Phi against the
    /// closed form of the underdamped free response, and the FOH step
    /// against the exact solution for the ramp `u = t` (exact for any h,
    /// since the ramp is piecewise linear): `q = q_p + homogeneous`,
    /// `q_p(t) = (b t + b_r)/k - b c / k^2`.
    #[test]
    fn oscillator_closed_forms() {
        let (m, c, k, b, br) = (2.0, 3.0, 800.0, 5.0, 0.7);
        let sys = System::new(one(m), one(c), one(k), one(b), Some(one(br))).expect("sys");
        let ss = Plant::from_system(&sys).expect("ss");
        let h = 0.013;
        let d = first_order_hold(&ss, h).expect("foh");
        // Free response: q = e^{-s t}(q0 cos wd t + (v0 + s q0)/wd sin wd t).
        let s = c / (2.0 * m);
        let wd = (k / m - s * s).sqrt();
        let (e, cs, sn) = ((-s * h).exp(), (wd * h).cos(), (wd * h).sin());
        let phi = [[e * (cs + s / wd * sn), e * sn / wd], [-e * (k / m) / wd * sn, e * (cs - s / wd * sn)]];
        for (i, row) in phi.iter().enumerate() {
            for (j, want) in row.iter().enumerate() {
                assert!((d.phi[(i, j)] - want).abs() < 1e-13 * want.abs().max(1.0), "Phi[{i}{j}]");
            }
        }
        // Ramp from the particular solution's state at t = 0.
        let qp = |t: f64| (b * t + br) / k - b * c / (k * k);
        let mut x = DVector::from_vec(vec![qp(0.0), b / k]);
        for step in 0..50 {
            let (t0, t1) = (step as f64 * h, (step + 1) as f64 * h);
            x = &d.phi * &x + &d.gamma0 * t0 + &d.gamma1 * t1;
            assert!((x[0] - qp(t1)).abs() < 1e-13, "step {step}: {} vs {}", x[0], qp(t1));
            assert!((x[1] - b / k).abs() < 1e-12);
        }
    }

    /// A stiff 4-state matrix with known eigenvalues (-1.7e4, -3, -0.05 +-
    /// 6i: the spread of the coach's creep and car-body modes at low speed)
    /// and a non-orthogonal eigenvector basis: `e^{A h} = V e^{Lambda h}
    /// V^-1`, at h = 1 ms and 10 ms, to 1e-12 of ||Phi||.
    #[test]
    fn stiff_exponential_matches_the_eigen_form() {
        let lam = [
            Complex64::new(-1.7e4, 0.0),
            Complex64::new(-3.0, 0.0),
            Complex64::new(-0.05, 6.0),
            Complex64::new(-0.05, -6.0),
        ];
        let vr = DMatrix::from_row_slice(
            4,
            4,
            &[1.0, 0.2, 0.3, 0.0, -0.4, 1.0, 0.1, 0.5, 0.25, 0.1, 1.0, 0.0, 0.0, -0.3, 0.2, 1.0],
        );
        // Real block form of the complex pair: columns 2, 3 are Re and Im of
        // the eigenvector, the block [[-0.05, 6], [-6, -0.05]].
        let mut blk = DMatrix::zeros(4, 4);
        blk[(0, 0)] = lam[0].re;
        blk[(1, 1)] = lam[1].re;
        blk[(2, 2)] = -0.05;
        blk[(3, 3)] = -0.05;
        blk[(2, 3)] = 6.0;
        blk[(3, 2)] = -6.0;
        let vinv = vr.clone().try_inverse().expect("invertible");
        let a = &vr * &blk * &vinv;
        for h in [1e-3, 1e-2] {
            let ss = Plant { a: a.clone(), b: DMatrix::zeros(4, 1), b_rate: DMatrix::zeros(4, 1), ndof: 2 };
            let d = first_order_hold(&ss, h).expect("foh");
            let mut eb = DMatrix::zeros(4, 4);
            eb[(0, 0)] = (lam[0].re * h).exp();
            eb[(1, 1)] = (lam[1].re * h).exp();
            let (r, w) = ((-0.05 * h).exp(), 6.0 * h);
            eb[(2, 2)] = r * w.cos();
            eb[(3, 3)] = r * w.cos();
            eb[(2, 3)] = r * w.sin();
            eb[(3, 2)] = -r * w.sin();
            let want = &vr * eb * &vinv;
            let err = (&d.phi - &want).norm() / want.norm();
            assert!(err < 1e-12, "h = {h}: relative error {err:e}");
        }
        let bad = Plant {
            a: DMatrix::from_element(1, 1, f64::NAN),
            b: DMatrix::zeros(1, 1),
            b_rate: DMatrix::zeros(1, 1),
            ndof: 0,
        };
        assert!(first_order_hold(&bad, 1e-3).is_err());
        let ok = Plant { a: DMatrix::zeros(1, 1), b: DMatrix::zeros(1, 1), b_rate: DMatrix::zeros(1, 1), ndof: 0 };
        assert!(first_order_hold(&ok, 0.0).is_err());
    }
}
