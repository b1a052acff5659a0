//! Normal forces of the contacts of one wheelset from its vertical and roll
//! equilibrium, with the elastic (Hertz) approach sharing the load where a
//! wheel touches at two points.
//!
//! # Equations
//!
//! The wheelset carries the load `W` [N] (down, at the axle centre: the
//! wheelset's weight and the static suspension load) and has no vertical or
//! roll freedom of its own in the models: its height and roll are those of
//! the rigid contact (the table), and the contact forces must balance
//! `W` and have no roll moment about the axle centre (the primary
//! suspension acts at the axle and is symmetric). Each wheel `s` (sign `s
//! = -1` left, `+1` right) is pressed into its rail by an approach `d_s`
//! [m], vertical; its contact `i` has the vertical clearance `g_i` (0 for the
//! contact, > 0 for a second possible contact), contact angle `delta_i` and
//! Hertz approach `delta1_i` at 1 N, so its normal penetration and force are
//!
//! ```text
//! p_i = (d_s - g_i) cos(delta_i),      N_i = w_i (max(p_i, 0) / delta1_i)^(3/2),
//! ```
//!
//! with `w_i` the contact's share (1, except for a second contact fading
//! across a table cell where it appears or vanishes: rail-model
//! `profile::table`, "Interpolation").
//!
//! The rail's force on the wheel at `i` in the track frame (y right, z
//! down) is `F_i = N_i n_i + T_x,i x + T_y,i t_i` with the normal
//! `n_i = (0, -s sin delta_i, -cos delta_i)` and the lateral tangent
//! `t_i = (0, cos delta_i, -s sin delta_i)`. With the lever `(l_y,i, l_z,i)`
//! of the contact point from the axle centre, the two equations are
//!
//! ```text
//! sum_i (N_i cos delta_i + s T_y,i sin delta_i) = W                   (vertical)
//! sum_i (l_y,i F_z,i - l_z,i F_y,i)             = 0                   (roll about x)
//! ```
//!
//! solved for `(d_L, d_R)` by Newton's method with the tangential forces
//! held (the caller iterates: creep forces depend on `N`). Without the roll
//! equation ([`NormalOptions::load_transfer`] off, the assumption of the
//! linear `[[wheelset]]` element) each wheel carries `W/2` vertically.
//! A wheel whose approach would be negative has lifted: `d_s = 0`, the other
//! carries the load, and [`NormalSolution::lifted`] says so.
//!
//! **Known defect.** After a wheel lifts, the two-equation Newton keeps
//! iterating with that wheel clamped at `d = 0` and stops after 30
//! iterations without balancing the vertical load (a flank case of the
//! nonlinear bench: 142.6 kN against 127.5 kN). Solving the other wheel's
//! vertical balance alone once a wheel lifts was tried and reverted: with
//! the lift sticky, the curving equilibrium of emu17_s1002 at 600 m, 100 mm
//! cant, 80 km/h was lost (probably a transient overshoot in an early
//! iteration marking a wheel lifted for good; not verified). The fix must
//! let a wheel come back.

/// One contact for the normal problem.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NormalContact {
    /// `0` left, `1` right.
    pub side: usize,
    /// Vertical clearance above the wheel's contact [m].
    pub gap_m: f64,
    /// Contact angle [rad].
    pub angle_rad: f64,
    /// Hertz approach at 1 N [m N^(-2/3)].
    pub approach1: f64,
    /// Share `w` of the Hertz load the contact carries [-] (module docs; 1
    /// for a contact that is not fading).
    pub share: f64,
    /// Lever from the axle centre, lateral [m] (track y).
    pub lever_y_m: f64,
    /// Lever from the axle centre, vertical [m] (down, about the rolling radius).
    pub lever_z_m: f64,
    /// The tangential force of the rail on the wheel, lateral, in the
    /// contact plane [N] (held during the solve).
    pub creep_y_n: f64,
    /// A lateral tangential force proportional to the normal force, per
    /// newton of it [-], held during the solve: the lateral tangential
    /// force is `creep_y_n + creep_ratio N`. A creep law near saturation is
    /// proportional to `N`, and on a flank (`tan delta` ~ 2.4) holding the
    /// force itself instead makes the fixed point between the normal and
    /// the creep problem oscillate with a factor of about `-mu tan delta`.
    pub creep_ratio: f64,
}

impl NormalContact {
    fn sign(&self) -> f64 {
        if self.side == 0 {
            -1.0
        } else {
            1.0
        }
    }

    /// `N(d)` and `dN/dd` for the wheel's approach `d` [m], with
    /// `c = cos(delta)` given (the solver's Newton loop would otherwise take
    /// the same cosine dozens of times per call).
    fn normal_with(&self, d: f64, c: f64) -> (f64, f64) {
        let p = (d - self.gap_m) * c;
        if p <= 0.0 || self.approach1 <= 0.0 {
            return (0.0, 0.0);
        }
        let x = p / self.approach1;
        let n = x * x.sqrt();
        (self.share * n, self.share * 1.5 * x.sqrt() * c / self.approach1)
    }

    /// `(F_y, F_z)` [N] of the rail on the wheel for normal force `n` (module docs).
    pub fn force(&self, n: f64) -> (f64, f64) {
        self.force_with(n, self.angle_rad.sin_cos())
    }

    fn force_with(&self, n: f64, (s, c): (f64, f64)) -> (f64, f64) {
        let sg = self.sign();
        let t = self.creep_y_n + self.creep_ratio * n;
        (-sg * n * s + t * c, -n * c - sg * t * s)
    }

    /// `d(F_y, F_z)/dN` (module docs, with the proportional creep force).
    fn force_slope(&self, (s, c): (f64, f64)) -> (f64, f64) {
        let sg = self.sign();
        (-sg * s + self.creep_ratio * c, -c - sg * self.creep_ratio * s)
    }
}

/// How the normal problem is posed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NormalOptions {
    /// Solve the roll equilibrium (load transfer between the wheels by the
    /// lateral forces); off: `W/2` per wheel.
    pub load_transfer: bool,
}

impl Default for NormalOptions {
    fn default() -> Self {
        NormalOptions { load_transfer: true }
    }
}

/// The solution of the normal problem.
#[derive(Clone, Debug, PartialEq)]
pub struct NormalSolution {
    /// Normal force of each contact [N], in the order given.
    pub normal_n: Vec<f64>,
    /// The approach of each wheel `[left, right]` [m].
    pub approach_m: [f64; 2],
    /// A wheel lifted off its rail (`[left, right]`).
    pub lifted: [bool; 2],
}

/// Solves the normal problem (module docs) for the load `w` [N] (> 0).
pub fn solve(contacts: &[NormalContact], w: f64, opts: NormalOptions) -> NormalSolution {
    // The contact angles are fixed during the solve: their sines and cosines once.
    let trig: Vec<(f64, f64)> = contacts.iter().map(|c| c.angle_rad.sin_cos()).collect();
    // Start: each wheel carrying W/2 on its first contact.
    let mut d = [0.0f64; 2];
    for (s, ds) in d.iter_mut().enumerate() {
        if let Some(c) =
            contacts.iter().find(|c| c.side == s && c.gap_m == 0.0).or(contacts.iter().find(|c| c.side == s))
        {
            let cs = c.angle_rad.cos().max(1e-3);
            *ds = c.gap_m + c.approach1 * (0.5 * w / cs).powf(2.0 / 3.0) / cs;
        }
    }
    let side_vertical = |s: usize, d: f64| -> (f64, f64) {
        // Upward force of wheel s and its derivative in d.
        let mut v = 0.0;
        let mut dv = 0.0;
        for (c, &(sn, cs)) in contacts.iter().zip(&trig).filter(|(c, _)| c.side == s) {
            let (n, dn) = c.normal_with(d, cs);
            v += n * cs + c.sign() * (c.creep_y_n + c.creep_ratio * n) * sn;
            dv += dn * (cs + c.sign() * c.creep_ratio * sn);
        }
        (v, dv)
    };
    let roll_moment = |d: [f64; 2]| -> (f64, [f64; 2]) {
        let mut m = 0.0;
        let mut dm = [0.0; 2];
        for (c, &(sn, cs)) in contacts.iter().zip(&trig) {
            let (n, dn) = c.normal_with(d[c.side], cs);
            let (fy, fz) = c.force_with(n, (sn, cs));
            m += c.lever_y_m * fz - c.lever_z_m * fy;
            let (dfy, dfz) = c.force_slope((sn, cs));
            dm[c.side] += dn * (c.lever_y_m * dfz - c.lever_z_m * dfy);
        }
        (m, dm)
    };
    let mut lifted = [false; 2];
    for _ in 0..30 {
        if opts.load_transfer {
            let (vl, dvl) = side_vertical(0, d[0]);
            let (vr, dvr) = side_vertical(1, d[1]);
            let (m, dm) = roll_moment(d);
            let r = [vl + vr - w, m];
            if r[0].abs() <= 1e-10 * w && r[1].abs() <= 1e-10 * w {
                break;
            }
            // [dvl dvr; dm0 dm1] [dd0 dd1]' = -r
            let det = dvl * dm[1] - dvr * dm[0];
            if !(det.abs() > 0.0) || !det.is_finite() {
                break;
            }
            let dd0 = (-r[0] * dm[1] + r[1] * dvr) / det;
            let dd1 = (-r[1] * dvl + r[0] * dm[0]) / det;
            d[0] += dd0;
            d[1] += dd1;
        } else {
            let mut done = true;
            for (s, ds) in d.iter_mut().enumerate() {
                let (v, dv) = side_vertical(s, *ds);
                let r = v - 0.5 * w;
                if r.abs() > 1e-10 * w && dv > 0.0 {
                    *ds -= r / dv;
                    done = false;
                }
            }
            if done {
                break;
            }
        }
        for (s, ds) in d.iter_mut().enumerate() {
            if *ds < 0.0 {
                *ds = 0.0;
                lifted[s] = true;
            }
        }
    }
    let normal_n = contacts.iter().zip(&trig).map(|(c, &(_, cs))| c.normal_with(d[c.side], cs).0).collect();
    NormalSolution { normal_n, approach_m: d, lifted }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn contact(side: usize, gap: f64, angle: f64, ly: f64) -> NormalContact {
        // approach1 of a typical tread contact: 0.1 mm at 60 kN.
        NormalContact {
            side,
            gap_m: gap,
            angle_rad: angle,
            approach1: 1e-4 / 60e3f64.powf(2.0 / 3.0),
            share: 1.0,
            lever_y_m: ly,
            lever_z_m: 0.46,
            creep_y_n: 0.0,
            creep_ratio: 0.0,
        }
    }

    #[test]
    fn a_centred_wheelset_carries_half_the_load_on_each_wheel() {
        let c = [contact(0, 0.0, 0.05, -0.75), contact(1, 0.0, 0.05, 0.75)];
        for load_transfer in [false, true] {
            let s = solve(&c, 120e3, NormalOptions { load_transfer });
            for n in &s.normal_n {
                assert!((n * 0.05f64.cos() - 60e3).abs() < 1e-5, "{s:?}");
            }
        }
    }

    #[test]
    fn equilibrium_holds_with_a_flange_and_two_point_contact() {
        // Right wheel: tread (0.05 rad) and flange (1.2 rad) touching at once
        // (gap 0), with a lateral creep force on the flange; left: tread.
        let mut c = vec![contact(0, 0.0, 0.02, -0.75), contact(1, 0.0, 0.05, 0.74), contact(1, 0.0, 1.2, 0.72)];
        c[2].creep_y_n = 10e3;
        let w = 120e3;
        let s = solve(&c, w, NormalOptions::default());
        let (mut fz, mut mx) = (0.0, 0.0);
        for (k, n) in s.normal_n.iter().enumerate() {
            let (fy, f) = c[k].force(*n);
            fz += f;
            mx += c[k].lever_y_m * f - c[k].lever_z_m * fy;
        }
        assert!((fz + w).abs() < 1e-6 * w && mx.abs() < 1e-6 * w, "{fz} {mx} {s:?}");
        // Both contacts of the right wheel carry load, the steeper one more
        // normal force per unit of vertical load.
        assert!(s.normal_n[1] > 0.0 && s.normal_n[2] > 0.0, "{s:?}");
        // A second contact still 1 mm clear carries nothing.
        c[2].gap_m = 1e-3;
        let s = solve(&c, w, NormalOptions::default());
        assert_eq!(s.normal_n[2], 0.0);
    }
}
