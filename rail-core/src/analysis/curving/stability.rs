//! Linear analyses in a curve: the equations linearised about the
//! curving equilibrium (docs/curving.md section 8), their damped modes and
//! the critical speed in the curve.
//!
//! About an equilibrium `q*` the motion `q = q* + dq` obeys
//! `M dq'' + C* dq' + K* dq = 0` with `K* = -dR/dq` (the steady residual's
//! Jacobian: suspension, linear contact and the wheel-rail laws at their
//! operating point) and `C* = C_susp + C_contact - dF_wr/dq'` (the laws'
//! forces differentiated in the rates). For the linear element without
//! saturation and flange this is the straight-track system whatever the
//! curve (its forces are linear); with creep saturation (the creep forces
//! of a curving wheelset use up part of the adhesion, so their slopes fall)
//! or a flange in contact, the curve changes the modes and the critical
//! speed.

use super::vehicle::Vehicle;
use super::{jacobian, residual, solve, Conditions, CurvingError, Equilibrium, Newton};
use crate::analysis::damped;
use crate::analysis::modal;
use crate::analysis::stability::StabilityCriterion;
use crate::analysis::wheelrail::{RailPositions, TrackLocal};
use crate::model::Model;
use nalgebra::DMatrix;
use num_complex::Complex64;
use serde::Serialize;

/// The linearised matrices about an equilibrium.
#[derive(Clone, Debug)]
pub struct Linearised {
    /// Mass matrix (diagonal).
    pub m: DMatrix<f64>,
    /// `C*` [N s/m, ...].
    pub c: DMatrix<f64>,
    /// `K*` [N/m, ...].
    pub k: DMatrix<f64>,
}

/// `M`, `C*`, `K*` about `eq` (module docs). The rate derivatives by
/// central differences of step 1e-7 (m/s or rad/s).
pub fn linearise(veh: &Vehicle, eq: &Equilibrium) -> Result<Linearised, CurvingError> {
    let c = &eq.conditions;
    let (k_other, c_other) = veh.other_matrices(c.speed_m_s).map_err(CurvingError::Spec)?;
    let (r0, _) = residual(veh, &k_other, c, &eq.q)?;
    let k = -jacobian(veh, &k_other, c, &eq.q, &r0)?;
    let n = veh.n;
    let mut cm = &veh.c_susp + &c_other;
    // The suspension's full forces at the equilibrium (for the wheel loads).
    let mut x = veh.spread(&eq.q);
    let mut t = vec![0.0; x.len()];
    for b in 0..veh.bodies.len() {
        let xb = veh.bodies[b].cg_m[0];
        veh.track_motion(b, 0.5 * c.curvature_1_m * xb * xb, c.curvature_1_m * xb, c.cant_rad, &mut t);
    }
    for (xi, ti) in x.iter_mut().zip(&t) {
        *xi += ti;
    }
    let mut f = vec![0.0; x.len()];
    veh.suspension_full(&x, false, &mut f);
    veh.inertial_full(&vec![c.design(); veh.bodies.len()], c.speed_m_s, &mut f);
    let w = 0.5 * c.gauge_widening_m;
    let rails = RailPositions { lateral_m: [-w, w], ..RailPositions::default() };
    let local = TrackLocal { curvature_1_m: c.curvature_1_m, cant_rad: c.cant_rad, cant_gradient_rad_m: 0.0 };
    let h = 1e-7;
    for (k_ws, slot) in veh.wheelsets.iter().enumerate() {
        let dofs: Vec<usize> = [Some(slot.y), Some(slot.yaw), slot.z, slot.roll].into_iter().flatten().collect();
        for &j in &dofs {
            let mut qd = vec![0.0; n];
            let mut col = [vec![0.0; n], vec![0.0; n]];
            for (s, sign) in [(0usize, 1.0), (1, -1.0)] {
                qd[j] = sign * h;
                let fw = veh.wheelset_forces(k_ws, &eq.q, &qd, &rails, &local, c.speed_m_s, &f, c.load_factor())?;
                veh.add_wheelset(k_ws, &fw, &mut col[s]);
            }
            for i in 0..n {
                cm[(i, j)] -= (col[0][i] - col[1][i]) / (2.0 * h);
            }
        }
    }
    let m = DMatrix::from_diagonal(&nalgebra::DVector::from_vec(veh.mass.clone()));
    Ok(Linearised { m, c: cm, k })
}

/// One damped mode about the curving equilibrium.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct CurveMode {
    /// Damped frequency [Hz].
    pub frequency_hz: f64,
    /// Damping ratio [-] (negative: unstable).
    pub damping_ratio: f64,
    /// Eigenvalue, real and imaginary parts [1/s].
    pub eigenvalue: [f64; 2],
    /// Dominant DOFs by kinetic energy.
    pub label: String,
    /// Neutral by the stability criterion (rigid or undamped to round-off).
    pub neutral: bool,
}

/// The modes about the equilibrium `eq`, least damped first, and whether
/// it is unstable by `crit` (the criterion of `rail stability`).
pub fn modes(
    model: &Model,
    veh: &Vehicle,
    eq: &Equilibrium,
    crit: &StabilityCriterion,
) -> Result<(Vec<CurveMode>, bool), CurvingError> {
    let lin = linearise(veh, eq)?;
    let (a, _) = damped::state_matrix(&lin.m, &lin.c, &lin.k).map_err(|e| CurvingError::Spec(e.to_string()))?;
    let e = damped::right_eigen(&a).map_err(|e| CurvingError::Spec(e.to_string()))?;
    let unstable = crit.unstable(&e.values);
    let scale = crate::analysis::stability::spectral_scale(&e.values);
    let mut out: Vec<CurveMode> = damped::modes_of(&e.values, &e.vectors, veh.n)
        .into_iter()
        .map(|(_, m)| CurveMode {
            frequency_hz: m.frequency_hz,
            damping_ratio: m.damping_ratio,
            eigenvalue: [m.eigenvalue.re, m.eigenvalue.im],
            label: modal::label_complex_mode(model, &lin.m, &m.shape),
            neutral: crit.is_neutral(Complex64::new(m.eigenvalue.re, m.eigenvalue.im), scale),
        })
        .collect();
    out.sort_by(|x, y| x.damping_ratio.total_cmp(&y.damping_ratio));
    Ok((out, unstable))
}

/// The stability of the curving equilibrium at one speed.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct CurveSpeed {
    /// Speed [m/s].
    pub speed_m_s: f64,
    /// Whether a non-neutral mode grows.
    pub unstable: bool,
    /// The least damped non-neutral mode.
    pub least_damped: Option<CurveMode>,
}

/// The speeds of a curve sweep and the critical speed with its mode, if found.
pub type CurveSweep = (Vec<CurveSpeed>, Option<(f64, CurveMode)>);

/// The critical speed in a curve: the equilibrium at each speed of `speeds`
/// (ascending, each from the previous one), its modes, and the first
/// stable-to-unstable change bisected to `crit.speed_tolerance`.
pub fn critical_speed(
    model: &Model,
    veh: &Vehicle,
    curve: &dyn Fn(f64) -> Conditions,
    speeds: &[f64],
    crit: &StabilityCriterion,
    newton: &Newton,
) -> Result<CurveSweep, CurvingError> {
    let mut out = Vec::new();
    let mut prev: Option<Equilibrium> = None;
    let mut found = None;
    for (k, &v) in speeds.iter().enumerate() {
        let eq = solve(veh, &curve(v), prev.as_ref(), newton)?;
        let (found_modes, unstable) = modes(model, veh, &eq, crit)?;
        let least = found_modes.iter().find(|m| !m.neutral).cloned();
        out.push(CurveSpeed { speed_m_s: v, unstable, least_damped: least });
        if unstable && k > 0 && found.is_none() && !out[k - 1].unstable {
            let (mut lo, mut hi) = (speeds[k - 1], v);
            let mut lo_eq = prev.clone().ok_or_else(|| CurvingError::Spec("no equilibrium below".into()))?;
            let mut mode = None;
            for _ in 0..crit.max_bisections {
                if (hi - lo) <= crit.speed_tolerance {
                    break;
                }
                let mid = 0.5 * (lo + hi);
                let e = solve(veh, &curve(mid), Some(&lo_eq), newton)?;
                let (m, u) = modes(model, veh, &e, crit)?;
                if u {
                    hi = mid;
                    mode = m.into_iter().find(|m| !m.neutral);
                } else {
                    lo = mid;
                    lo_eq = e;
                }
            }
            let mode = mode.or_else(|| out[k].least_damped.clone());
            found = mode.map(|m| (0.5 * (lo + hi), m));
        }
        prev = Some(eq);
    }
    Ok((out, found))
}
