//! Steady-state curving: the quasi-static equilibrium of a vehicle in a
//! circular curve with cant (docs/curving.md), by Newton's method on the
//! nonlinear equations with continuation in curvature and speed, and the
//! safety and wear indices at the equilibrium: per wheel Y, Q, Y/Q against
//! Nadal's limit, per wheelset the track-shifting force Sum Y against
//! Prud'homme's limit, the angle of attack, the lateral position, the creep
//! forces and the wear number T gamma; the cant deficiency and the car
//! body's quasi-static lateral acceleration.
//!
//! Every wheel-rail force comes from the wheelsets' [`crate::wheelrail::WheelRail`]
//! laws ([`vehicle::Vehicle`]): the linear `[[wheelset]]` element here, the
//! profile contact of issue 22 where a model names profiles.

pub mod stability;
pub mod vehicle;

use crate::analysis::wheelrail::{RailPositions, TrackLocal, WheelRailError, WheelsetForces, LEFT, RIGHT};
use crate::inputs::geometry::DesignPoint;
use nalgebra::{DMatrix, DVector};
use rail_model::profile::Side;
use serde::Serialize;
use vehicle::{Vehicle, G};

/// Why no equilibrium was found.
#[derive(Debug, thiserror::Error)]
pub enum CurvingError {
    /// Newton's method with continuation did not reach the equilibrium.
    #[error(
        "no quasi-static equilibrium found at R = {radius_m} m, cant angle {:.2} mrad, {:.1} km/h: the continuation from {from} stopped at {:.1} % of the way ({reason}); the vehicle has no steady state there with this contact (e.g. the creep forces saturate with no flange to hold it, or a flange climbs)",
        cant_rad * 1e3,
        speed_m_s * 3.6,
        reached * 100.0
    )]
    NoEquilibrium {
        /// Radius [m].
        radius_m: f64,
        /// Cant angle [rad].
        cant_rad: f64,
        /// Speed [m/s].
        speed_m_s: f64,
        /// Where the continuation started.
        from: String,
        /// The fraction of the path reached.
        reached: f64,
        /// The last failure.
        reason: String,
    },
    /// The wheel-rail forces could not be evaluated.
    #[error("wheel-rail forces: {0}")]
    WheelRail(#[from] WheelRailError),
    /// A request or model that cannot be analysed (what was expected is in the message).
    #[error("curving: {0}")]
    Spec(String),
}

/// The conditions of one steady state.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Conditions {
    /// Curvature [1/m], positive for a curve to the right; 0 on straight track.
    pub curvature_1_m: f64,
    /// Cant angle [rad] (positive lowers the right rail).
    pub cant_rad: f64,
    /// Gauge widening [m].
    pub gauge_widening_m: f64,
    /// Speed [m/s].
    pub speed_m_s: f64,
}

impl Conditions {
    /// Straight, level track at `speed_m_s`.
    pub fn straight(speed_m_s: f64) -> Conditions {
        Conditions { curvature_1_m: 0.0, cant_rad: 0.0, gauge_widening_m: 0.0, speed_m_s }
    }

    /// A curve of radius `radius_m` (to the right if `right`), cant height
    /// `cant_m` over the cant base `cant_base_m`, at `speed_m_s`.
    pub fn curve(radius_m: f64, right: bool, cant_m: f64, cant_base_m: f64, speed_m_s: f64) -> Conditions {
        let s = if right { 1.0 } else { -1.0 };
        Conditions {
            curvature_1_m: s / radius_m,
            cant_rad: s * (cant_m / cant_base_m).asin(),
            gauge_widening_m: 0.0,
            speed_m_s,
        }
    }

    fn lerp(&self, to: &Conditions, t: f64) -> Conditions {
        let l = |a: f64, b: f64| a + t * (b - a);
        Conditions {
            curvature_1_m: l(self.curvature_1_m, to.curvature_1_m),
            cant_rad: l(self.cant_rad, to.cant_rad),
            gauge_widening_m: l(self.gauge_widening_m, to.gauge_widening_m),
            speed_m_s: l(self.speed_m_s, to.speed_m_s),
        }
    }

    /// The design point of these conditions (a circular curve).
    pub fn design(&self) -> DesignPoint {
        DesignPoint {
            curvature_1_m: self.curvature_1_m,
            cant_rad: self.cant_rad,
            gauge_widening_m: self.gauge_widening_m,
            ..DesignPoint::default()
        }
    }

    /// The normal acceleration of the track plane over g:
    /// `(g cos theta + v^2 kappa sin theta) / g`.
    pub fn load_factor(&self) -> f64 {
        let v = self.speed_m_s;
        (G * self.cant_rad.cos() + v * v * self.curvature_1_m * self.cant_rad.sin()) / G
    }

    /// The uncompensated lateral acceleration in the track plane, outwards
    /// of the curve [m/s^2]: `v^2 |kappa| cos theta - g sin |theta|` (signs
    /// with the curve's direction; on straight track `-g sin theta`, towards +y).
    pub fn uncompensated_acceleration_m_s2(&self) -> f64 {
        let v = self.speed_m_s;
        let s = if self.curvature_1_m >= 0.0 { 1.0 } else { -1.0 };
        s * (v * v * self.curvature_1_m * self.cant_rad.cos() - G * self.cant_rad.sin())
    }
}

/// Newton's settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Newton {
    /// Convergence: the largest residual force [N] (or moment [N m]) over
    /// the axle load, `max |R| <= tolerance W`.
    pub tolerance: f64,
    /// Iterations per solve.
    pub max_iterations: usize,
    /// Continuation: the smallest fraction of the path a step may take.
    pub min_step: f64,
    /// A point where Newton finds no descent (the residual is not smooth
    /// there: a contact jump of a profile table, where the rigid contact
    /// point switches between two tread points and the table's roll and
    /// contact angles step) is accepted when its largest residual is below
    /// `jump_tolerance W`; the state reports the residual (`residual_n`).
    pub jump_tolerance: f64,
}

impl Default for Newton {
    /// Convergence to 1e-10 W; at a contact jump 1e-3 W (130 N on the
    /// coach's 127 kN axle, under 1 % of a curving guiding force).
    fn default() -> Self {
        Newton { tolerance: 1e-10, max_iterations: 40, min_step: 1.0 / 4096.0, jump_tolerance: 1e-3 }
    }
}

/// A converged equilibrium.
#[derive(Clone, Debug, PartialEq)]
pub struct Equilibrium {
    /// The conditions.
    pub conditions: Conditions,
    /// The displacements of every DOF relative to its track frame [m, rad].
    pub q: Vec<f64>,
    /// Newton iterations, over all continuation steps.
    pub iterations: usize,
    /// Continuation steps taken.
    pub steps: usize,
    /// The largest residual [N or N m].
    pub residual: f64,
}

/// The design and track motion of every body in a steady curve: the
/// centreline at body `i` (x_i ahead of the origin) is offset by
/// `kappa x_i^2 / 2` and turned by `kappa x_i` from the tangent at the
/// origin (docs/curving.md 2); the cant is the same under every body.
fn steady_track(veh: &Vehicle, c: &Conditions) -> (Vec<DesignPoint>, Vec<f64>) {
    let d = c.design();
    let mut t = vec![0.0; 6 * veh.bodies.len()];
    for b in 0..veh.bodies.len() {
        let x = veh.bodies[b].cg_m[0];
        veh.track_motion(b, 0.5 * c.curvature_1_m * x * x, c.curvature_1_m * x, c.cant_rad, &mut t);
    }
    (vec![d; veh.bodies.len()], t)
}

/// The rails under a wheelset in a steady curve: the gauge widening only.
fn steady_rails(c: &Conditions) -> RailPositions {
    let w = 0.5 * c.gauge_widening_m;
    RailPositions { lateral_m: [-w, w], ..RailPositions::default() }
}

/// The residual of the steady equations (docs/curving.md 6): the sum of
/// the suspension, inertial, linear-contact and wheel-rail forces on every
/// DOF at `q` [N, N m], and each wheelset's forces.
pub fn residual(
    veh: &Vehicle,
    k_other: &DMatrix<f64>,
    c: &Conditions,
    q: &[f64],
) -> Result<(Vec<f64>, Vec<WheelsetForces>), CurvingError> {
    let (design, t) = steady_track(veh, c);
    let mut x = veh.spread(q);
    for (xi, ti) in x.iter_mut().zip(&t) {
        *xi += ti;
    }
    let mut f = vec![0.0; x.len()];
    veh.suspension_full(&x, false, &mut f);
    veh.inertial_full(&design, c.speed_m_s, &mut f);
    let mut r = veh.project(&f);
    for i in 0..veh.n {
        for j in 0..veh.n {
            let k = k_other[(i, j)];
            if k != 0.0 {
                r[i] -= k * q[j];
            }
        }
    }
    let zero = vec![0.0; veh.n];
    let rails = steady_rails(c);
    let local = TrackLocal { curvature_1_m: c.curvature_1_m, cant_rad: c.cant_rad, cant_gradient_rad_m: 0.0 };
    let mut forces = Vec::with_capacity(veh.wheelsets.len());
    for k in 0..veh.wheelsets.len() {
        let fw = veh.wheelset_forces(k, q, &zero, &rails, &local, c.speed_m_s, &f, c.load_factor())?;
        veh.add_wheelset(k, &fw, &mut r);
        forces.push(fw);
    }
    Ok((r, forces))
}

fn max_abs(x: &[f64]) -> f64 {
    x.iter().fold(0.0f64, |m, v| m.max(v.abs()))
}

/// The Jacobian `dR/dq` by forward differences (step 1e-8 m or rad: the
/// residual is piecewise smooth, its forces of order 1e4-1e5 N for steps of
/// 1e-3, so the difference is exact to about 1e-7 relative).
pub fn jacobian(
    veh: &Vehicle,
    k_other: &DMatrix<f64>,
    c: &Conditions,
    q: &[f64],
    r0: &[f64],
) -> Result<DMatrix<f64>, CurvingError> {
    let n = veh.n;
    let h = 1e-8;
    let mut jac = DMatrix::zeros(n, n);
    let mut x = q.to_vec();
    for j in 0..n {
        x[j] = q[j] + h;
        let (r, _) = residual(veh, k_other, c, &x)?;
        for i in 0..n {
            jac[(i, j)] = (r[i] - r0[i]) / h;
        }
        x[j] = q[j];
    }
    Ok(jac)
}

/// Newton's method at fixed conditions from `q0`; `Err` with the reason
/// when it does not converge.
fn newton(
    veh: &Vehicle,
    k_other: &DMatrix<f64>,
    c: &Conditions,
    q0: &[f64],
    opts: &Newton,
    scale: f64,
) -> Result<(Vec<f64>, usize, f64), String> {
    let tol = opts.tolerance * scale;
    let mut q = q0.to_vec();
    let (mut r, _) = residual(veh, k_other, c, &q).map_err(|e| e.to_string())?;
    let mut norm = max_abs(&r);
    for it in 0..opts.max_iterations {
        if norm <= tol {
            return Ok((q, it, norm));
        }
        let jac = jacobian(veh, k_other, c, &q, &r).map_err(|e| e.to_string())?;
        let rhs = DVector::from_iterator(veh.n, r.iter().map(|x| -x));
        let Some(dq) = jac.lu().solve(&rhs) else {
            return Err("singular Jacobian (an unrestrained motion)".into());
        };
        if dq.iter().any(|x| !x.is_finite()) {
            return Err("non-finite Newton step".into());
        }
        // Backtracking on the largest residual.
        let mut a = 1.0;
        loop {
            let trial: Vec<f64> = q.iter().zip(dq.iter()).map(|(x, d)| x + a * d).collect();
            match residual(veh, k_other, c, &trial) {
                Ok((rt, _)) if max_abs(&rt) < norm * (1.0 - 1e-4 * a) || max_abs(&rt) <= tol => {
                    q = trial;
                    r = rt;
                    norm = max_abs(&r);
                    break;
                }
                _ if a > 1e-6 => a *= 0.5,
                Ok(_) if norm <= opts.jump_tolerance * scale => return Ok((q, it, norm)),
                Ok((rt, _)) => {
                    return Err(format!(
                        "no descent: residual {:.3e} N after {it} iterations (line search down to {a:.1e}, {:.3e} N)",
                        norm,
                        max_abs(&rt)
                    ))
                }
                Err(e) => return Err(e.to_string()),
            }
        }
    }
    if norm <= tol {
        Ok((q, opts.max_iterations, norm))
    } else {
        Err(format!("{} iterations without convergence (residual {norm:.3e} N)", opts.max_iterations))
    }
}

/// The steady state at `target`, by continuation from a known equilibrium
/// `from` (by default the straight track at the target's speed, where every
/// displacement is zero): the conditions move along the straight line from
/// one to the other, a step halved where Newton fails and doubled where it
/// succeeds, until the target is reached or a step falls below
/// `opts.min_step` (then [`CurvingError::NoEquilibrium`]).
pub fn solve(
    veh: &Vehicle,
    target: &Conditions,
    from: Option<&Equilibrium>,
    opts: &Newton,
) -> Result<Equilibrium, CurvingError> {
    let v = target.speed_m_s;
    if !(v.is_finite() && v > 0.0 && target.curvature_1_m.is_finite() && target.cant_rad.is_finite()) {
        return Err(CurvingError::Spec(format!(
            "conditions {target:?}: expected a finite speed > 0, curvature and cant"
        )));
    }
    let scale = veh.wheelsets.iter().map(|w| w.axle_load_n).fold(0.0, f64::max).max(1.0);
    let straight = Conditions::straight(v);
    let (start, mut q) = match from {
        Some(e) => (e.conditions, e.q.clone()),
        None => (straight, vec![0.0; veh.n]),
    };
    let describe = |c: &Conditions| {
        if c.curvature_1_m == 0.0 {
            format!("straight track at {:.1} km/h", c.speed_m_s * 3.6)
        } else {
            format!("R = {:.1} m at {:.1} km/h", 1.0 / c.curvature_1_m.abs(), c.speed_m_s * 3.6)
        }
    };
    let (mut at, mut step) = (0.0f64, 1.0f64);
    let (mut iterations, mut steps, mut residual_n) = (0, 0, 0.0);
    let mut last = String::new();
    let mut k_other = veh.other_matrices(start.speed_m_s).map_err(CurvingError::Spec)?.0;
    let mut k_speed = start.speed_m_s;
    while at < 1.0 {
        let next = (at + step).min(1.0);
        let c = start.lerp(target, next);
        if c.speed_m_s != k_speed {
            k_other = veh.other_matrices(c.speed_m_s).map_err(CurvingError::Spec)?.0;
            k_speed = c.speed_m_s;
        }
        match newton(veh, &k_other, &c, &q, opts, scale) {
            Ok((qn, it, r)) => {
                q = qn;
                iterations += it;
                steps += 1;
                residual_n = r;
                at = next;
                step = (2.0 * step).min(1.0);
            }
            Err(m) => {
                last = m;
                step *= 0.5;
                if step < opts.min_step {
                    return Err(CurvingError::NoEquilibrium {
                        radius_m: 1.0 / target.curvature_1_m.abs(),
                        cant_rad: target.cant_rad,
                        speed_m_s: v,
                        from: describe(&start),
                        reached: at,
                        reason: last,
                    });
                }
            }
        }
    }
    let _ = last;
    Ok(Equilibrium { conditions: *target, q, iterations, steps, residual: residual_n })
}

/// One wheel at an equilibrium.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct WheelState {
    /// `left` or `right`.
    pub side: &'static str,
    /// Guiding force Y: the wheel's lateral force on its rail, positive
    /// outwards (towards the rail's field side) [N].
    pub y_n: f64,
    /// Wheel load Q, the vertical force on the rail [N].
    pub q_n: f64,
    /// Y/Q [-]; `None` for a wheel that has lifted (Q <= 0).
    pub y_over_q: Option<f64>,
    /// Nadal's limit of Y/Q from the flange angle (`None` without a flange).
    pub nadal_limit: Option<f64>,
    /// Whether the flange is in contact (two-point contact).
    pub flange_contact: bool,
    /// Tread creepages: longitudinal, lateral [-] and spin [1/m].
    pub creepage: [f64; 3],
    /// Tread creep forces on the wheel, longitudinal and lateral [N].
    pub creep_force_n: [f64; 2],
    /// Wear number T gamma = |T_x xi_x| + |T_y xi_y| [N] (frictional work per metre rolled).
    pub wear_number_n: f64,
    /// Rolling radius [m].
    pub rolling_radius_m: f64,
}

/// One wheelset at an equilibrium.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct WheelsetState {
    /// The body.
    pub body: String,
    /// Lateral displacement relative to the track centreline [m] (+y).
    pub lateral_position_m: f64,
    /// Angle of attack: yaw relative to the track tangent [rad] (nose to
    /// the right positive; a leading wheelset in a right curve turns its
    /// nose outwards: negative).
    pub angle_of_attack_rad: f64,
    /// Track-shifting force: the wheelset's net lateral force on the track [N] (+y).
    pub sum_y_n: f64,
    /// Prud'homme's limit `alpha (10 kN + P/3)` [N] (P the static axle load).
    pub prudhomme_limit_n: f64,
    /// `|Sum Y| / limit` [-].
    pub sum_y_ratio: f64,
    /// Left and right wheel.
    pub wheels: [WheelState; 2],
}

/// The indices at one equilibrium.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct CurvingState {
    /// Radius [m] (infinite on straight track is not reported: `None`).
    pub radius_m: Option<f64>,
    /// `right` or `left` (or `straight`).
    pub direction: &'static str,
    /// Cant height [m] over the cant base.
    pub cant_m: f64,
    /// Cant angle [rad].
    pub cant_rad: f64,
    /// Speed [m/s].
    pub speed_m_s: f64,
    /// Cant deficiency `b sin(atan(v^2 / (g R))) - h` [m], the cant the
    /// speed would need less the cant there is (`b v^2 / (g R) - h` to first
    /// order; negative: cant excess).
    pub cant_deficiency_m: f64,
    /// Uncompensated lateral acceleration in the track plane, outwards [m/s^2].
    pub track_plane_acceleration_m_s2: f64,
    /// The car body's quasi-static lateral acceleration in its own frame
    /// (its roll relative to the track included), outwards [m/s^2]; `None`
    /// when the model has no car body with a lateral DOF.
    pub car_body_acceleration_m_s2: Option<f64>,
    /// The car body's roll relative to the track [rad] (positive right side down).
    pub car_body_roll_rad: Option<f64>,
    /// Per wheelset.
    pub wheelsets: Vec<WheelsetState>,
    /// Sum of the left and right wheel loads over the vehicle [N].
    pub wheel_loads_left_right_n: [f64; 2],
    /// Largest Y/Q over the wheels that carry load, and the largest Sum Y ratio.
    pub max_y_over_q: f64,
    /// See `max_y_over_q`.
    pub max_sum_y_ratio: f64,
    /// Newton iterations and continuation steps.
    pub iterations: usize,
    /// See `iterations`.
    pub steps: usize,
    /// The largest residual force at the solution [N].
    pub residual_n: f64,
}

/// Limits of the indices.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Limits {
    /// Friction coefficient of the flange contact in Nadal's formula.
    pub nadal_mu: f64,
    /// Prud'homme's factor alpha (0.85 in his formula; EN 14363 uses 1 for
    /// passenger vehicles and 0.85 for freight wagons).
    pub prudhomme_alpha: f64,
}

/// Nadal's limit of Y/Q for a flange angle `gamma` [rad] and friction
/// `mu`: `(tan gamma - mu) / (1 + mu tan gamma)` (Nadal 1908; the wheel
/// climbs when the flange's friction can no longer hold it).
pub fn nadal_limit(gamma_rad: f64, mu: f64) -> f64 {
    let t = gamma_rad.tan();
    (t - mu) / (1.0 + mu * t)
}

/// Prud'homme's limit of the track-shifting force [N] for the static axle
/// load `p_n` [N]: `alpha (10 kN + P/3)` (Prud'homme 1967, as EN 14363 writes
/// it `alpha (10 + 2 Q0/3)` kN with Q0 = P/2).
pub fn prudhomme_limit_n(p_n: f64, alpha: f64) -> f64 {
    alpha * (10e3 + p_n / 3.0)
}

/// The indices at the equilibrium `eq` (`cant_m` and `cant_base_m` for
/// the cant deficiency).
pub fn state(
    veh: &Vehicle,
    eq: &Equilibrium,
    cant_m: f64,
    cant_base_m: f64,
    limits: &Limits,
) -> Result<CurvingState, CurvingError> {
    let c = &eq.conditions;
    let k_other = veh.other_matrices(c.speed_m_s).map_err(CurvingError::Spec)?.0;
    let (r, forces) = residual(veh, &k_other, c, &eq.q)?;
    let v = c.speed_m_s;
    let kappa = c.curvature_1_m;
    let mut wheelsets = Vec::new();
    let mut loads = [0.0; 2];
    let (mut max_yq, mut max_sy) = (0.0f64, 0.0f64);
    for (w, f) in veh.wheelsets.iter().zip(&forces) {
        let nadal = w.law.flange_angle_rad().map(|g| nadal_limit(g, limits.nadal_mu));
        let mut wheels = Vec::new();
        for (i, side) in [(LEFT, Side::Left), (RIGHT, Side::Right)] {
            let y = f.guiding_force_n(side);
            let q = f.wheel_load_n(side);
            loads[i] += q;
            let tread = f.contacts.iter().find(|p| p.side == side);
            let flange = f.contacts.iter().filter(|p| p.side == side).count() > 1;
            let yq = (q > 0.0).then(|| y / q);
            if let Some(x) = yq {
                max_yq = max_yq.max(x);
            }
            wheels.push(WheelState {
                side: if i == LEFT { "left" } else { "right" },
                y_n: y,
                q_n: q,
                y_over_q: yq,
                nadal_limit: nadal,
                flange_contact: flange,
                creepage: tread.map_or([0.0; 3], |p| p.creepage),
                creep_force_n: tread.map_or([0.0; 2], |p| p.creep_force_n),
                wear_number_n: f.contacts.iter().filter(|p| p.side == side).map(|p| p.wear_number_n).sum(),
                rolling_radius_m: tread.map_or(0.0, |p| p.rolling_radius_m),
            });
        }
        let sum_y = -f.force_y_n;
        let lim = prudhomme_limit_n(w.axle_load_n, limits.prudhomme_alpha);
        max_sy = max_sy.max(sum_y.abs() / lim);
        let [l, rw] = <[WheelState; 2]>::try_from(wheels).map_err(|_| CurvingError::Spec("two wheels".into()))?;
        wheelsets.push(WheelsetState {
            body: w.name.clone(),
            lateral_position_m: eq.q[w.y],
            angle_of_attack_rad: eq.q[w.yaw],
            sum_y_n: sum_y,
            prudhomme_limit_n: lim,
            sum_y_ratio: sum_y.abs() / lim,
            wheels: [l, rw],
        });
    }
    let sign = if kappa >= 0.0 { 1.0 } else { -1.0 };
    let (car_acc, car_roll) = match veh.car {
        Some(b) => {
            let phi = veh.bodies[b].dofs[3].map_or(0.0, |i| eq.q[i]);
            let th = c.cant_rad + phi;
            (Some(sign * (v * v * kappa * th.cos() - G * th.sin())), Some(phi))
        }
        None => (None, None),
    };
    let out = CurvingState {
        radius_m: (kappa != 0.0).then(|| 1.0 / kappa.abs()),
        direction: if kappa > 0.0 {
            "right"
        } else if kappa < 0.0 {
            "left"
        } else {
            "straight"
        },
        cant_m,
        cant_rad: c.cant_rad,
        speed_m_s: v,
        cant_deficiency_m: cant_base_m * (v * v * kappa.abs() / G).atan().sin() - cant_m,
        track_plane_acceleration_m_s2: c.uncompensated_acceleration_m_s2(),
        car_body_acceleration_m_s2: car_acc,
        car_body_roll_rad: car_roll,
        wheelsets,
        wheel_loads_left_right_n: loads,
        max_y_over_q: max_yq,
        max_sum_y_ratio: max_sy,
        iterations: eq.iterations,
        steps: eq.steps,
        residual_n: max_abs(&r),
    };
    Ok(out)
}

#[cfg(test)]
mod tests;
