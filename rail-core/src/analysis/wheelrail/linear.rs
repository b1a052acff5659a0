//! The linear `[[wheelset]]` element as a [`WheelRail`]: the creepages and
//! forces of docs/theory-contact.md section 7 written per wheel and per
//! rail, with the curving terms of the track-following frame
//! (docs/curving.md section 4), an optional creep saturation and an
//! optional flange described by its clearance, angle and stiffness.
//!
//! # Per wheel (frame and signs of [`super`])
//!
//! With the wheelset's displacement relative to each rail
//! `rel_L = y - y_L`, `rel_R = y - y_R`, the yaw rate in the inertial
//! sense `Omega = dpsi + v kappa` (the frame turns at `v kappa` in a curve):
//!
//! ```text
//! r_R = r0 + lambda_e rel_R,            r_L = r0 - lambda_e rel_L
//! xi_x,R = -(l_0 Omega / v + lambda_e rel_R / r0),   xi_x,L = l_0 Omega / v + lambda_e rel_L / r0
//! xi_y = dy / v - psi
//! delta_R = delta_0 + epsilon rel_R / l_0,   delta_L = delta_0 - epsilon rel_L / l_0
//! phi_w = -sigma (rel_R + rel_L) / (2 l_0)                          (kinematic axle roll)
//! spin_R = Omega / v - (delta_R - delta_0 + phi_w) / r0,   spin_L = Omega / v + (delta_L - delta_0 - phi_w) / r0
//! T_x = -f11 xi_x,   T_y = -f22 xi_y - f23 spin,   M_s = f23 xi_y - f33 spin        (on the wheel)
//! ```
//!
//! and on the wheelset (rail on wheel, summed):
//!
//! ```text
//! F_y = sum (T_y + N0 (delta_L - delta_R)) + flange + W u_c/(2 l_0) (roll DOF)
//! M_z = l_0 (T_x,L - T_x,R) + sum M_s + W l_0 delta_0 (psi - u'/v)
//! ```
//!
//! with `N0` the static wheel load (`W/2`, times the normal acceleration's
//! factor in a curve: the load transfer's product with delta is dropped, as
//! section 7 drops it). With linear creep these are exactly the element's
//! matrices (tested entry by entry against `rail matrices`); on
//! straight track `kappa = 0`, and a symmetric gauge change
//! (`rel_L - rel_R` only) leaves both sums unchanged. In a curve the
//! longitudinal creepages carry `-+ l_0 kappa` and the spins `kappa`; a free
//! wheelset rolls without longitudinal creep at `rel = -r0 l_0 kappa /
//! lambda_e` (the radial position: rolling radii `r0 -+ r0 l_0 / R`).
//!
//! # Normal forces
//!
//! [`WheelRail::forces_loaded`] takes the wheel loads from the wheelset's
//! vertical and roll equilibrium under the applied [`WheelsetLoad`]
//! (docs/curving.md section 5): `N_L + N_R = P - V_f` and
//! `N_L - N_R = V_f,R - V_f,L + (r0 F_y - M_a) / l_0`, `P` the vertical
//! load, `M_a` the applied roll moment, `V_f` the flanges' vertical
//! components, `F_y` the rails' lateral force at rail level (r0 below the
//! centre). A wheelset with the `z` or `roll` DOF has its loads from its
//! contact springs instead: `N = P_static/2 + k_v Delta + c_v dDelta`.
//!
//! # Saturation and flange
//!
//! With a friction coefficient `mu`, each wheel's creep forces (and spin
//! moment) are scaled by the Johnson-Vermeulen / Shen-Hedrick-Elkins factor
//! of `e = |T| / (mu N)` ([`crate::simulate::nonlinear::saturation_factor`]).
//! The flange is a frictionless lateral spring `k_f` beyond the clearance
//! `c` on the wheelset's displacement relative to that rail: the left
//! flange touches when `-rel_L > c`, the right when `rel_R > c`; its normal
//! leans at the flange angle `gamma`, so a lateral force `F_f` comes with
//! the vertical component `F_f / tan(gamma)` (two-point contact: a second
//! contact point on that wheel).

use super::{
    ContactPoint, RailPositions, TrackLocal, WheelRail, WheelRailError, WheelsetForces, WheelsetLoad, WheelsetMotion,
    LEFT, RIGHT,
};
use crate::model::{Model, WheelsetElement};
use crate::simulate::nonlinear::saturation_factor;
use rail_model::profile::Side;

/// A flange described by what Nadal's limit and the flange contact need.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LinearFlange {
    /// Flangeway clearance [m]: lateral displacement relative to a rail at
    /// which the flange touches it.
    pub clearance_m: f64,
    /// Flange angle [rad], the contact angle of the flange contact.
    pub angle_rad: f64,
    /// Lateral contact stiffness [N/m].
    pub stiffness_n_m: f64,
}

/// The linear `[[wheelset]]` element of one wheelset, its data evaluated.
#[derive(Clone, Debug, PartialEq)]
pub struct LinearWheelRail {
    /// The element's name, for reports.
    pub name: String,
    /// Equivalent conicity [-].
    pub lambda_e: f64,
    /// Half the contact-point distance [m].
    pub l_0: f64,
    /// Rolling radius [m].
    pub r0: f64,
    /// Kalker coefficients per wheel [N, N, N m, N m^2].
    pub f: [f64; 4],
    /// Roll coefficient sigma, contact-angle parameter epsilon [-], centred contact angle delta_0 [rad].
    pub sigma: f64,
    /// See `sigma`.
    pub epsilon: f64,
    /// See `sigma`.
    pub delta_0: f64,
    /// Axle load W [N] (0 when the element has none: no gravitational terms).
    pub axle_load_n: f64,
    /// Whether the lateral gravitational stiffness acts.
    pub gravitational_lateral: bool,
    /// Whether the yaw gravitational stiffness acts.
    pub gravitational_yaw: bool,
    /// Vertical contact stiffness and damping per wheel [N/m, N s/m].
    pub vertical_stiffness_n_m: f64,
    /// See `vertical_stiffness_n_m`.
    pub vertical_damping_n_s_m: f64,
    /// The flange, if described.
    pub flange: Option<LinearFlange>,
    /// Friction coefficient of the creep saturation; `None`: linear creep.
    pub mu: Option<f64>,
}

fn finite(x: f64, what: &'static str) -> Result<f64, WheelRailError> {
    if x.is_finite() {
        Ok(x)
    } else {
        Err(WheelRailError::NotFinite(what))
    }
}

impl LinearWheelRail {
    /// The element `e` of `model` at the parameter values `params`.
    pub fn from_element(model: &Model, params: &[f64], e: &WheelsetElement) -> Result<LinearWheelRail, String> {
        let lookup = |n: &str| model.parameter_index(n).map(|j| params[j]);
        let ev = |x: &crate::symbolic::Expr, what: &str| -> Result<f64, String> {
            let v = x.eval(&lookup).map_err(|m| format!("wheelset '{}' {what}: {m}", e.name))?;
            if v.is_finite() {
                Ok(v)
            } else {
                Err(format!("wheelset '{}': {what} = {v}, expected a finite value", e.name))
            }
        };
        let flange = match &e.flange {
            None => None,
            Some(f) => {
                let fl = LinearFlange {
                    clearance_m: ev(&f.clearance, "flange clearance")?,
                    angle_rad: ev(&f.angle, "flange angle")?,
                    stiffness_n_m: ev(&f.stiffness, "flange stiffness")?,
                };
                if !(fl.clearance_m > 0.0
                    && fl.angle_rad > 0.0
                    && fl.angle_rad < 0.5 * std::f64::consts::PI
                    && fl.stiffness_n_m > 0.0)
                {
                    return Err(format!(
                        "wheelset '{}': flange clearance {} m, angle {} rad, stiffness {} N/m: expected clearance > 0, 0 < angle < pi/2, stiffness > 0",
                        e.name, fl.clearance_m, fl.angle_rad, fl.stiffness_n_m
                    ));
                }
                Some(fl)
            }
        };
        let w = match &e.axle_load {
            Some(x) => ev(x, "axle load")?,
            None => 0.0,
        };
        Ok(LinearWheelRail {
            name: format!("linear [[wheelset]] '{}' (Kalker, docs/theory-contact.md 7)", e.name),
            lambda_e: ev(&e.lambda_e, "lambda_e")?,
            l_0: ev(&e.l_0, "l_0")?,
            r0: ev(&e.r0, "r0")?,
            f: [ev(&e.f11, "f11")?, ev(&e.f22, "f22")?, ev(&e.f23, "f23")?, ev(&e.f33, "f33")?],
            sigma: ev(&e.sigma, "sigma")?,
            epsilon: ev(&e.epsilon, "epsilon")?,
            delta_0: ev(&e.delta_0, "delta_0")?,
            axle_load_n: w,
            gravitational_lateral: e.gravitational_lateral && w != 0.0,
            gravitational_yaw: e.gravitational_yaw && w != 0.0,
            vertical_stiffness_n_m: e
                .vertical_stiffness
                .as_ref()
                .map(|x| ev(x, "vertical stiffness"))
                .transpose()?
                .unwrap_or(0.0),
            vertical_damping_n_s_m: e
                .vertical_damping
                .as_ref()
                .map(|x| ev(x, "vertical damping"))
                .transpose()?
                .unwrap_or(0.0),
            flange,
            mu: None,
        })
    }

    /// With creep saturation at friction `mu` (or linear creep, `None`).
    pub fn with_friction(mut self, mu: Option<f64>) -> LinearWheelRail {
        self.mu = mu;
        self
    }

    /// With this flange (replacing the element's).
    pub fn with_flange(mut self, flange: Option<LinearFlange>) -> LinearWheelRail {
        self.flange = flange;
        self
    }

    /// The forces with the normal forces `n` of the tread contacts (or, with
    /// `load`, solved from the wheelset's equilibrium: module docs).
    fn compute(
        &self,
        m: &WheelsetMotion,
        rails: &RailPositions,
        track: &TrackLocal,
        v: f64,
        load: Option<&WheelsetLoad>,
    ) -> Result<WheelsetForces, WheelRailError> {
        if !(v.is_finite() && v > 0.0) {
            return Err(WheelRailError::NotFinite("speed"));
        }
        for (x, what) in
            [(m.y, "lateral displacement"), (m.dy, "lateral velocity"), (m.yaw, "yaw"), (m.dyaw, "yaw rate")]
        {
            finite(x, what)?;
        }
        let (l0, r0, lam) = (self.l_0, self.r0, self.lambda_e);
        let [f11, f22, f23, f33] = self.f;
        let rel = [m.y - rails.lateral_m[LEFT], m.y - rails.lateral_m[RIGHT]];
        let omega = m.dyaw + v * track.curvature_1_m;
        let xi_y = m.dy / v - m.yaw;
        let xi_x = [l0 * omega / v + lam * rel[LEFT] / r0, -(l0 * omega / v + lam * rel[RIGHT] / r0)];
        let delta = [self.delta_0 - self.epsilon * rel[LEFT] / l0, self.delta_0 + self.epsilon * rel[RIGHT] / l0];
        let phi_w = -self.sigma * (rel[LEFT] + rel[RIGHT]) / (2.0 * l0);
        // The spins without their constant parts -+delta_0/r0, which section
        // 7 leaves out (equal and opposite lateral forces of a coned
        // wheelset): kept, they would also use up part of the adhesion of a
        // saturated law on straight track.
        let spin = [
            omega / v + (delta[LEFT] - self.delta_0 - phi_w) / r0,
            omega / v - (delta[RIGHT] - self.delta_0 + phi_w) / r0,
        ];
        let radius = [r0 - lam * rel[LEFT], r0 + lam * rel[RIGHT]];
        // Flanges: lateral force on the wheel (towards the track centre) and its vertical part.
        let mut flange_f = [0.0; 2];
        if let Some(fl) = &self.flange {
            let over_l = -rel[LEFT] - fl.clearance_m;
            let over_r = rel[RIGHT] - fl.clearance_m;
            if over_l > 0.0 {
                flange_f[LEFT] = fl.stiffness_n_m * over_l;
            }
            if over_r > 0.0 {
                flange_f[RIGHT] = -fl.stiffness_n_m * over_r;
            }
        }
        let flange_v = |i: usize| self.flange.map_or(0.0, |fl| flange_f[i].abs() / fl.angle_rad.tan());
        let w = self.axle_load_n;
        let cross = rails.vertical_m[RIGHT] - rails.vertical_m[LEFT];
        let cross_rate = rails.vertical_rate_m_s[RIGHT] - rails.vertical_rate_m_s[LEFT];
        // The vertical contact springs' compressions (z down) where the DOFs exist.
        let (z, dz) = m.z.unwrap_or((0.0, 0.0));
        let (phi, dphi) = m.roll.unwrap_or((0.0, 0.0));
        let compress = [z - l0 * phi - rails.vertical_m[LEFT], z + l0 * phi - rails.vertical_m[RIGHT]];
        let compress_rate =
            [dz - l0 * dphi - rails.vertical_rate_m_s[LEFT], dz + l0 * dphi - rails.vertical_rate_m_s[RIGHT]];
        let springs = m.z.is_some() || m.roll.is_some();
        let (kv, cv) = (self.vertical_stiffness_n_m, self.vertical_damping_n_s_m);
        let spring_n = |i: usize| kv * compress[i] + cv * compress_rate[i];
        // Creep forces on each wheel for normal forces n (saturated if asked).
        let creep = |n: [f64; 2]| -> [(f64, f64, f64, f64); 2] {
            let mut out = [(0.0, 0.0, 0.0, 1.0); 2];
            for i in [LEFT, RIGHT] {
                let tx = -f11 * xi_x[i];
                let ty = -f22 * xi_y - f23 * spin[i];
                let ms = f23 * xi_y - f33 * spin[i];
                let s = match self.mu {
                    Some(mu) if n[i] > 0.0 => saturation_factor((tx * tx + ty * ty).sqrt() / (mu * n[i])),
                    Some(_) => 0.0,
                    None => 1.0,
                };
                out[i] = (s * tx, s * ty, s * ms, s);
            }
            out
        };
        let half = 0.5 * w;
        // The normal forces' lateral components use the static wheel load
        // (section 7 drops the products of delta with the load transfer;
        // so the linearisation stays the element's matrices).
        let n_static = load.map_or(half, |l| 0.5 * l.static_n);
        let lateral = |c: &[(f64, f64, f64, f64); 2]| -> [f64; 2] {
            let mut fy = [0.0; 2];
            for i in [LEFT, RIGHT] {
                let normal = if self.gravitational_lateral {
                    // The normal force leans towards the centre at delta.
                    if i == LEFT {
                        n_static * delta[i]
                    } else {
                        -n_static * delta[i]
                    }
                } else {
                    0.0
                };
                let tilt =
                    if m.roll.is_some() && self.gravitational_lateral { n_static * cross / (2.0 * l0) } else { 0.0 };
                fy[i] = c[i].1 + normal + tilt + flange_f[i];
            }
            fy
        };
        let mut n = [half, half];
        if springs {
            let base = load.map_or(half, |l| 0.5 * l.static_n);
            n = [base + spring_n(LEFT), base + spring_n(RIGHT)];
        } else if let Some(l) = load {
            // Fixed point on the weak coupling of the normal forces to the
            // lateral forces (about r0 delta_0 / l_0 = 3 % per pass on the coach).
            let p = l.static_n + l.vertical_change_n;
            for _ in 0..12 {
                let c = creep(n);
                let fy = lateral(&c);
                let vf = [flange_v(LEFT), flange_v(RIGHT)];
                let sum = p - vf[LEFT] - vf[RIGHT];
                let diff = vf[RIGHT] - vf[LEFT] + (r0 * (fy[LEFT] + fy[RIGHT]) - l.roll_moment_n_m) / l0;
                n = [0.5 * (sum + diff), 0.5 * (sum - diff)];
            }
        }
        let c = creep(n);
        let fy = lateral(&c);
        let yaw_rel = m.yaw - 0.5 * (rails.lateral_rate_m_s[LEFT] + rails.lateral_rate_m_s[RIGHT]) / v;
        let mut mz = l0 * (c[LEFT].0 - c[RIGHT].0) + c[LEFT].2 + c[RIGHT].2;
        if self.gravitational_yaw {
            mz += w * l0 * self.delta_0 * yaw_rel;
        }
        let (mut fz, mut mx) = (0.0, 0.0);
        if springs {
            // The contact springs and the flanges' vertical components carry
            // the wheelset; the rails' lateral forces act at rail level (r0
            // below the centre).
            let vf = [flange_v(LEFT), flange_v(RIGHT)];
            if m.z.is_some() {
                fz = -(spring_n(LEFT) + spring_n(RIGHT)) - (vf[LEFT] + vf[RIGHT]);
            }
            if m.roll.is_some() {
                mx = -l0 * (spring_n(RIGHT) - spring_n(LEFT)) + l0 * (vf[LEFT] - vf[RIGHT])
                    - r0 * (fy[LEFT] + fy[RIGHT]);
            }
        }
        let _ = cross_rate;
        let mut contacts = Vec::with_capacity(4);
        for (i, side) in [(LEFT, Side::Left), (RIGHT, Side::Right)] {
            let y_pos = if i == LEFT { -l0 } else { l0 } + rails.lateral_m[i];
            let (tx, ty, _, _) = c[i];
            contacts.push(ContactPoint {
                side,
                normal_force_n: n[i].max(0.0),
                contact_angle_rad: delta[i],
                rolling_radius_m: radius[i],
                lateral_position_m: y_pos,
                creepage: [xi_x[i], xi_y, spin[i]],
                creep_force_n: [tx, ty],
                force_track_n: [tx, fy[i] - flange_f[i], -n[i]],
                wear_number_n: (tx * xi_x[i]).abs() + (ty * xi_y).abs(),
            });
            if flange_f[i] != 0.0 {
                let fl = self.flange.as_ref().map_or(1.0, |f| f.angle_rad);
                contacts.push(ContactPoint {
                    side,
                    normal_force_n: flange_f[i].abs() / fl.sin(),
                    contact_angle_rad: fl,
                    rolling_radius_m: radius[i],
                    lateral_position_m: y_pos,
                    creepage: [0.0; 3],
                    creep_force_n: [0.0; 2],
                    force_track_n: [0.0, flange_f[i], -flange_v(i)],
                    wear_number_n: 0.0,
                });
            }
        }
        let forces = WheelsetForces {
            force_y_n: fy[LEFT] + fy[RIGHT],
            moment_z_n_m: mz,
            force_z_n: fz,
            moment_x_n_m: mx,
            contacts,
            lifted: [false; 2],
        };
        for (x, what) in [(forces.force_y_n, "lateral force"), (forces.moment_z_n_m, "yaw moment")] {
            finite(x, what)?;
        }
        Ok(forces)
    }
}

impl WheelRail for LinearWheelRail {
    fn name(&self) -> String {
        let mut s = self.name.clone();
        if let Some(mu) = self.mu {
            s.push_str(&format!(", creep saturated at mu = {mu} (Shen-Hedrick-Elkins)"));
        }
        if let Some(f) = &self.flange {
            s.push_str(&format!(
                ", flange: clearance {:.1} mm, angle {:.1} deg, {:.3e} N/m",
                f.clearance_m * 1e3,
                f.angle_rad.to_degrees(),
                f.stiffness_n_m
            ));
        }
        s
    }

    fn forces(
        &self,
        motion: &WheelsetMotion,
        rails: &RailPositions,
        track: &TrackLocal,
        speed_m_s: f64,
    ) -> Result<WheelsetForces, WheelRailError> {
        self.compute(motion, rails, track, speed_m_s, None)
    }

    fn forces_loaded(
        &self,
        motion: &WheelsetMotion,
        rails: &RailPositions,
        track: &TrackLocal,
        speed_m_s: f64,
        load: &WheelsetLoad,
    ) -> Result<WheelsetForces, WheelRailError> {
        self.compute(motion, rails, track, speed_m_s, Some(load))
    }

    fn flange_angle_rad(&self) -> Option<f64> {
        self.flange.map(|f| f.angle_rad)
    }

    fn friction(&self) -> Option<f64> {
        self.mu
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::assemble::Assembler;

    fn emu17() -> (Assembler, Vec<f64>) {
        crate::test_models::load(crate::models::EMU17, "emu17.toml")
    }

    fn element(asm: &Assembler, p: &[f64], k: usize) -> LinearWheelRail {
        LinearWheelRail::from_element(&asm.model, p, &asm.model.wheelsets[k]).expect("element")
    }

    /// The forces' derivatives at the centred wheelset on straight track are
    /// the element's matrix entries: K = -dF/dq, C = -dF/dq', B = dF/du,
    /// B_rate = dF/du' (central differences, step 1e-6 of a state scale: the
    /// forces are linear, so only round-off remains, 1e-7 relative).
    #[test]
    fn linearisation_is_the_element_matrices() {
        let (asm, p) = emu17();
        let v = 25.0;
        let mats = asm.evaluate(&p, Some(v)).expect("matrices");
        let w = element(&asm, &p, 0);
        let y = asm.model.dof_index("w1.y").expect("y");
        let yaw = asm.model.dof_index("w1.yaw").expect("yaw");
        let f = |m: WheelsetMotion, r: RailPositions| {
            let x = w.forces(&m, &r, &TrackLocal::default(), v).expect("forces");
            [x.force_y_n, x.moment_z_n_m]
        };
        let h = 1e-6;
        let zero = WheelsetMotion::default();
        type At<'a> = Box<dyn Fn(f64) -> (WheelsetMotion, RailPositions) + 'a>;
        let cases: [(&str, At, f64, [f64; 2]); 6] = [
            (
                "y",
                Box::new(|e| (WheelsetMotion { y: e, ..zero }, RailPositions::default())),
                -1.0,
                [mats.k_contact[(y, y)], mats.k_contact[(yaw, y)]],
            ),
            (
                "yaw",
                Box::new(|e| (WheelsetMotion { yaw: e, ..zero }, RailPositions::default())),
                -1.0,
                [mats.k_contact[(y, yaw)], mats.k_contact[(yaw, yaw)]],
            ),
            (
                "dy",
                Box::new(|e| (WheelsetMotion { dy: e, ..zero }, RailPositions::default())),
                -1.0,
                [mats.c_contact[(y, y)], mats.c_contact[(yaw, y)]],
            ),
            (
                "dyaw",
                Box::new(|e| (WheelsetMotion { dyaw: e, ..zero }, RailPositions::default())),
                -1.0,
                [mats.c_contact[(y, yaw)], mats.c_contact[(yaw, yaw)]],
            ),
            ("u", Box::new(|e| (zero, RailPositions::alignment(e, 0.0))), 1.0, [mats.b[(y, 0)], mats.b[(yaw, 0)]]),
            (
                "du",
                Box::new(|e| (zero, RailPositions::alignment(0.0, e))),
                1.0,
                [mats.b_rate[(y, 0)], mats.b_rate[(yaw, 0)]],
            ),
        ];
        for (what, at, sign, want) in cases {
            let (mp, rp) = at(h);
            let (mm, rm) = at(-h);
            let (a, b) = (f(mp, rp), f(mm, rm));
            for k in 0..2 {
                let d = sign * (a[k] - b[k]) / (2.0 * h);
                let scale = want[k].abs().max(1.0);
                assert!(
                    (d - want[k]).abs() <= 1e-7 * scale.max(mats.k_contact.amax() * 1e-9),
                    "{what} row {k}: {d} vs {}",
                    want[k]
                );
            }
        }
        // A symmetric gauge change moves neither sum.
        let g = RailPositions { lateral_m: [-0.004, 0.004], ..RailPositions::default() };
        let fg = f(zero, g);
        let f0 = f(zero, RailPositions::default());
        assert_eq!(fg, f0, "gauge: {fg:?}");
    }

    /// In a curve a free wheelset has no longitudinal creepage at the radial
    /// position `y = -r0 l_0 kappa / lambda_e` with no yaw (its rolling radii
    /// r0 -+ r0 l_0 / R, the closed form of e.g. Wickens 2003 ch. 2): both
    /// wheels' xi_x vanish there, to round-off.
    #[test]
    fn radial_position_rolls_without_longitudinal_creep() {
        let (asm, p) = emu17();
        let w = element(&asm, &p, 0);
        let r = 300.0;
        let kappa = 1.0 / r;
        let y = -w.r0 * w.l_0 * kappa / w.lambda_e;
        let f = w
            .forces(
                &WheelsetMotion { y, ..WheelsetMotion::default() },
                &RailPositions::default(),
                &TrackLocal { curvature_1_m: kappa, ..TrackLocal::default() },
                20.0,
            )
            .expect("forces");
        for c in &f.contacts {
            assert!(c.creepage[0].abs() < 1e-15, "{:?}: xi_x {}", c.side, c.creepage[0]);
        }
        let dr = f.contacts[0].rolling_radius_m - f.contacts[1].rolling_radius_m;
        assert!((dr - 2.0 * w.r0 * w.l_0 / r).abs() < 1e-15, "outer minus inner radius {dr}");
    }

    /// Flange contact and saturation: beyond the clearance the flange
    /// pushes the wheelset back with k_f (over - clearance), its vertical
    /// component is F_f / tan(gamma) (a second contact point), and a
    /// saturated wheel's creep force stays below mu N.
    #[test]
    fn flange_and_saturation() {
        let (asm, p) = emu17();
        let fl = LinearFlange { clearance_m: 0.009, angle_rad: 70f64.to_radians(), stiffness_n_m: 5e7 };
        let w = element(&asm, &p, 0).with_flange(Some(fl)).with_friction(Some(0.3));
        let m = WheelsetMotion { y: -0.010, yaw: 0.01, ..WheelsetMotion::default() };
        let load = WheelsetLoad { static_n: w.axle_load_n, ..WheelsetLoad::default() };
        let f = w.forces_loaded(&m, &RailPositions::default(), &TrackLocal::default(), 20.0, &load).expect("forces");
        let left: Vec<&ContactPoint> = f.contacts.iter().filter(|c| c.side == Side::Left).collect();
        assert_eq!(left.len(), 2, "two-point contact on the left wheel");
        let ff = left[1].force_track_n[1];
        assert!((ff - 5e7 * 0.001).abs() < 1e-6 * ff, "flange force {ff}");
        assert!((left[1].force_track_n[2] + ff / fl.angle_rad.tan()).abs() < 1e-9 * ff);
        for c in f.contacts.iter().filter(|c| c.creepage[0] != 0.0) {
            let t = c.creep_force_n[0].hypot(c.creep_force_n[1]);
            assert!(t <= 0.3 * c.normal_force_n * (1.0 + 1e-12), "{:?}: {t} > mu N", c.side);
        }
        // Vertical equilibrium: the wheel loads carry the axle load.
        let q = f.wheel_load_n(Side::Left) + f.wheel_load_n(Side::Right);
        assert!((q - w.axle_load_n).abs() < 1e-9 * q, "{q}");
        // The flanging (left) wheel is pushed outwards by its rail's reaction: Y > 0.
        assert!(f.guiding_force_n(Side::Left) > 0.5 * ff, "Y_L {}", f.guiding_force_n(Side::Left));
    }
}
