//! Normal forces of the contacts of one wheelset from its vertical and roll
//! equilibrium, with the elastic (Hertz) approach sharing the load where a
//! wheel touches at two points.
//!
//! # Equations
//!
//! The wheelset carries the load `W` [N] (down, at the axle centre: the
//! wheelset's weight and the static suspension load) and has no vertical or
//! roll freedom of its own in the models (one that has takes its normal
//! forces from its states instead: [`super::profile`], "A wheelset with
//! vertical and roll DOFs"): its height and roll are those of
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
//!
//! **A wheel that lifts.** Where Newton's step would take a wheel's
//! approach below 0 (the roll moment of the lateral forces more than the
//! load's lever can balance, or only a transient overshoot of an early
//! step), the solve goes over to the bracketed form of the same equations:
//! the left wheel's vertical force `Q_L` in `[0, W]` (the right's `W -
//! Q_L`), each wheel's approach from its own vertical balance (monotone in
//! `d`, safeguarded Newton), and the roll equation `M(Q_L) = 0` by
//! bisection-secant on the bracket. A root inside is the equilibrium with
//! both wheels loaded, however the Newton path got there. Without one the
//! unbalanced moment would roll the wheelset, and the wheel it raises has
//! lifted (`M > 0`, right side down: the left wheel): `d_s = 0`, the other
//! carries `W` vertically alone, the roll moment stays unbalanced (the
//! models have no roll DOF to take it: that is the wheel lift, reported by
//! [`NormalSolution::lifted`]). Such states lie beyond the rigid-table
//! model's validity: on a flank with the creep force saturated against the
//! climb, `cos delta - mu sin delta` is small (0.06 at 70 deg, mu = 0.3), so
//! the flank carries little vertical load per unit of normal force and the
//! lateral force far exceeds Nadal's limit (a flange climbing, which a
//! wheelset without its own roll and vertical DOFs cannot follow).

/// One contact for the normal problem.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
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

    /// `(N, N^(1/3))` [N, N^(1/3)] at the wheel's approach `d` [m], with
    /// `c = cos(delta)`: Hertz, `N = w (max(p, 0) / delta1)^(3/2)` with
    /// `p = (d - g) cos(delta)` (module docs), for a wheelset whose
    /// vertical and roll DOFs give the approach.
    pub fn hertz(&self, d: f64, c: f64) -> (f64, f64) {
        let p = (d - self.gap_m) * c;
        if !(p > 0.0 && self.approach1 > 0.0) {
            return (0.0, 0.0);
        }
        let x = p / self.approach1;
        let n = self.share * x * x.sqrt();
        let cbrt = if self.share == 1.0 { x.sqrt() } else { n.cbrt() };
        (n, cbrt)
    }

    /// `(F_y, F_z)` [N] of the rail on the wheel for normal force `n` (module docs).
    pub fn force(&self, n: f64) -> (f64, f64) {
        self.force_with(n, self.angle_rad.sin_cos())
    }

    /// [`NormalContact::force`] with the angle's `(sin, cos)` given.
    pub fn force_with(&self, n: f64, (s, c): (f64, f64)) -> (f64, f64) {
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

/// The most contacts one normal problem has: the contact table's two per
/// wheel (rail-model `profile::table`).
pub const MAX_CONTACTS: usize = 4;

/// The solution of the normal problem.
#[derive(Clone, Debug, PartialEq)]
pub struct NormalSolution {
    /// Normal force of each contact [N], in the order given (the first
    /// `len` entries).
    normal: [f64; MAX_CONTACTS],
    /// `N^(1/3)` of each contact (the Hertz semi-axes' factor).
    cbrt: [f64; MAX_CONTACTS],
    len: usize,
    /// The approach of each wheel `[left, right]` [m].
    pub approach_m: [f64; 2],
    /// A wheel lifted off its rail (`[left, right]`).
    pub lifted: [bool; 2],
}

impl NormalSolution {
    /// Normal force of each contact [N], in the order given.
    pub fn normal_n(&self) -> &[f64] {
        &self.normal[..self.len]
    }

    /// `N^(1/3)` of each contact [N^(1/3)], in the order given: the factor
    /// of the Hertz semi-axes `a = a1 N^(1/3)`.
    pub fn normal_cbrt(&self) -> &[f64] {
        &self.cbrt[..self.len]
    }
}

/// Solves the normal problem (module docs) for the load `w` [N] (> 0), at
/// most [`MAX_CONTACTS`] contacts.
pub fn solve(contacts: &[NormalContact], w: f64, opts: NormalOptions) -> NormalSolution {
    assert!(contacts.len() <= MAX_CONTACTS, "{} contacts: at most {MAX_CONTACTS}", contacts.len());
    let mut trig = [(0.0, 0.0); MAX_CONTACTS];
    for (t, c) in trig.iter_mut().zip(contacts) {
        *t = c.angle_rad.sin_cos();
    }
    solve_with(contacts, &trig[..contacts.len()], w, opts, None)
}

/// [`solve`] with the contact angles' `(sin, cos)` given (the caller has
/// them) and Newton's method started from the approaches `start` where
/// both are positive (a nearby solution: the first normal problem's for the
/// second of the same evaluation, `profile`), else from each wheel carrying
/// `W/2` on its first contact. Either start converges to the same tolerance,
/// so the result is the same to that: Newton stops where both equations
/// are within `1e-10 W`, or after a step below `1e-5` of each approach
/// (quadratic convergence on `N ~ d^(3/2)` leaves a relative error of
/// about `(dd/d)^2 / 4` in `d`, `4e-11 W` in the load: the same tolerance
/// one evaluation of the equations earlier).
pub fn solve_with(
    contacts: &[NormalContact],
    trig: &[(f64, f64)],
    w: f64,
    opts: NormalOptions,
    start: Option<[f64; 2]>,
) -> NormalSolution {
    assert!(contacts.len() <= MAX_CONTACTS && trig.len() == contacts.len(), "{} contacts", contacts.len());
    let mut d = [0.0f64; 2];
    match start {
        Some(s) if s[0] > 0.0 && s[1] > 0.0 => d = s,
        _ => {
            // Each wheel carrying W/2 on its first contact.
            for (s, ds) in d.iter_mut().enumerate() {
                if let Some(c) =
                    contacts.iter().find(|c| c.side == s && c.gap_m == 0.0).or(contacts.iter().find(|c| c.side == s))
                {
                    let cs = c.angle_rad.cos().max(1e-3);
                    *ds = c.gap_m + c.approach1 * (0.5 * w / cs).powf(2.0 / 3.0) / cs;
                }
            }
        }
    }
    let side_vertical = |s: usize, d: f64| side_vertical(contacts, trig, s, d);
    let mut terms = [Terms::default(); MAX_CONTACTS];
    for ((t, c), &cs) in terms.iter_mut().zip(contacts).zip(trig) {
        *t = Terms::of(c, cs);
    }
    let terms = &terms[..contacts.len()];
    let mut lifted = [false; 2];
    for _ in 0..30 {
        if opts.load_transfer && d.iter().any(|x| *x < 0.0) {
            return solve_bracketed(contacts, trig, w);
        }
        if opts.load_transfer {
            let ([vl, vr], [dvl, dvr], m, dm) = balance(terms, d);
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
            if dd0.abs() <= 1e-5 * d[0] && dd1.abs() <= 1e-5 * d[1] {
                break;
            }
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
        if !opts.load_transfer {
            for (s, ds) in d.iter_mut().enumerate() {
                if *ds < 0.0 {
                    *ds = 0.0;
                    lifted[s] = true;
                }
            }
        }
    }
    if opts.load_transfer && d.iter().any(|x| *x < 0.0) {
        return solve_bracketed(contacts, trig, w);
    }
    solution(contacts, trig, d, lifted)
}

/// The solution at the approaches `d`.
fn solution(contacts: &[NormalContact], trig: &[(f64, f64)], d: [f64; 2], lifted: [bool; 2]) -> NormalSolution {
    let mut normal = [0.0; MAX_CONTACTS];
    let mut cbrt = [0.0; MAX_CONTACTS];
    for (((n, r), c), &(_, cs)) in normal.iter_mut().zip(cbrt.iter_mut()).zip(contacts).zip(trig) {
        *n = c.normal_with(d[c.side], cs).0;
        // N = w x^(3/2): N^(1/3) = sqrt(x) at full share, without a cube root.
        *r = if *n > 0.0 && c.share == 1.0 { ((d[c.side] - c.gap_m) * cs / c.approach1).sqrt() } else { n.cbrt() };
    }
    NormalSolution { normal, cbrt, len: contacts.len(), approach_m: d, lifted }
}

/// One contact's part of the two equations, constant during a solve:
/// with `x = (d - g) k`, `k = cos(delta) / delta1`, the normal force is
/// `N = w x^(3/2)` (`x > 0`) and the contact adds `C N + D` to its
/// wheel's upward force ([`side_vertical`]) and `A N + B` to the roll
/// moment ([`roll_moment`]): the lateral tangential force `T_y = T + r N`
/// makes both affine in `N`.
#[derive(Clone, Copy, Debug, Default)]
struct Terms {
    side: usize,
    gap: f64,
    k: f64,
    share: f64,
    /// `(C, D)`.
    up: (f64, f64),
    /// `(A, B)`.
    roll: (f64, f64),
}

impl Terms {
    fn of(c: &NormalContact, (sn, cs): (f64, f64)) -> Terms {
        let sg = c.sign();
        let (dfy, dfz) = c.force_slope((sn, cs));
        let (fy0, fz0) = c.force_with(0.0, (sn, cs));
        Terms {
            side: c.side,
            gap: c.gap_m,
            // A contact without a Hertz approach carries nothing (`normal_with`).
            k: if c.approach1 > 0.0 { cs / c.approach1 } else { 0.0 },
            share: c.share,
            up: (cs + sg * c.creep_ratio * sn, sg * c.creep_y_n * sn),
            roll: (c.lever_y_m * dfz - c.lever_z_m * dfy, c.lever_y_m * fz0 - c.lever_z_m * fy0),
        }
    }
}

/// Both equations at the approaches `d` in one pass over the contacts:
/// each wheel's upward force and its slope, the roll moment and its slopes
/// ([`Terms`]).
fn balance(terms: &[Terms], d: [f64; 2]) -> ([f64; 2], [f64; 2], f64, [f64; 2]) {
    let (mut v, mut dv, mut m, mut dm) = ([0.0; 2], [0.0; 2], 0.0, [0.0; 2]);
    for t in terms {
        let s = t.side;
        let x = (d[s] - t.gap) * t.k;
        let (n, dn) = if x > 0.0 {
            let r = x.sqrt();
            (t.share * x * r, t.share * 1.5 * r * t.k)
        } else {
            (0.0, 0.0)
        };
        v[s] += t.up.0 * n + t.up.1;
        dv[s] += t.up.0 * dn;
        m += t.roll.0 * n + t.roll.1;
        dm[s] += t.roll.0 * dn;
    }
    (v, dv, m, dm)
}

/// The roll moment about the axle centre at the approaches `d` and its
/// slopes in `d` (module docs).
fn roll_moment(contacts: &[NormalContact], trig: &[(f64, f64)], d: [f64; 2]) -> (f64, [f64; 2]) {
    let mut m = 0.0;
    let mut dm = [0.0; 2];
    for (c, &(sn, cs)) in contacts.iter().zip(trig) {
        let (n, dn) = c.normal_with(d[c.side], cs);
        let (fy, fz) = c.force_with(n, (sn, cs));
        m += c.lever_y_m * fz - c.lever_z_m * fy;
        let (dfy, dfz) = c.force_slope((sn, cs));
        dm[c.side] += dn * (c.lever_y_m * dfz - c.lever_z_m * dfy);
    }
    (m, dm)
}

/// The upward force of wheel `s` at approach `d` and its slope (module docs).
fn side_vertical(contacts: &[NormalContact], trig: &[(f64, f64)], s: usize, d: f64) -> (f64, f64) {
    let mut v = 0.0;
    let mut dv = 0.0;
    for (c, &(sn, cs)) in contacts.iter().zip(trig).filter(|(c, _)| c.side == s) {
        let (n, dn) = c.normal_with(d, cs);
        v += n * cs + c.sign() * (c.creep_y_n + c.creep_ratio * n) * sn;
        dv += dn * (cs + c.sign() * c.creep_ratio * sn);
    }
    (v, dv)
}

/// The approach at which wheel `s` carries `q` [N] vertically (0 for
/// `q <= 0`; `None` if the wheel has no contact that can carry it).
fn approach_for(contacts: &[NormalContact], trig: &[(f64, f64)], s: usize, q: f64, w: f64) -> Option<f64> {
    if q <= 0.0 {
        return Some(0.0);
    }
    let (mut lo, mut hi) = (0.0f64, 0.0f64);
    // The upper end: the largest approach of one contact carrying q alone, doubled until the wheel carries q.
    let first = contacts.iter().zip(trig).filter(|(c, _)| c.side == s && c.approach1 > 0.0 && c.share > 0.0);
    for (c, &(_, cs)) in first {
        hi = hi.max(c.gap_m + c.approach1 * (q / (c.share * cs.max(1e-3))).powf(2.0 / 3.0) / cs.max(1e-3));
    }
    if !(hi > 0.0) {
        return None;
    }
    let mut k = 0;
    while side_vertical(contacts, trig, s, hi).0 < q {
        hi *= 2.0;
        k += 1;
        if k > 60 {
            return None;
        }
    }
    let mut d = hi;
    for _ in 0..100 {
        let (v, dv) = side_vertical(contacts, trig, s, d);
        let r = v - q;
        if r.abs() <= 1e-12 * w {
            break;
        }
        if r > 0.0 {
            hi = d;
        } else {
            lo = d;
        }
        let newton = d - r / dv;
        d = if dv > 0.0 && newton > lo && newton < hi { newton } else { 0.5 * (lo + hi) };
        if hi - lo <= 1e-15 {
            break;
        }
    }
    Some(d)
}

/// The bracketed form of the problem with load transfer (module docs,
/// "A wheel that lifts").
fn solve_bracketed(contacts: &[NormalContact], trig: &[(f64, f64)], w: f64) -> NormalSolution {
    // The roll moment with the left wheel carrying q_l vertically.
    let at = |q_l: f64| -> Option<([f64; 2], f64)> {
        let d = [approach_for(contacts, trig, 0, q_l, w)?, approach_for(contacts, trig, 1, w - q_l, w)?];
        Some((d, roll_moment(contacts, trig, d).0))
    };
    let finish = |d: [f64; 2], lifted: [bool; 2]| solution(contacts, trig, d, lifted);
    // A wheel without a contact that can carry load leaves it to the other.
    let (ends_l, ends_r) = (at(0.0), at(w));
    let (Some((d0, m0)), Some((d1, m1))) = (ends_l, ends_r) else {
        return match (ends_l, ends_r) {
            (Some((d, _)), None) => finish(d, [true, false]),
            (None, Some((d, _))) => finish(d, [false, true]),
            _ => finish([0.0; 2], [false; 2]),
        };
    };
    if m0 == 0.0 {
        return finish(d0, [true, false]);
    }
    if m0.signum() == m1.signum() {
        // No root in [0, W]: the unbalanced moment rolls the wheelset, and
        // the wheel it raises lifts (M > 0 puts the right side down).
        return if m0 > 0.0 { finish(d0, [true, false]) } else { finish(d1, [false, true]) };
    }
    // Illinois regula falsi on M(q_l), bracket kept.
    let (mut a, mut fa, mut b, mut fb) = (0.0, m0, w, m1);
    let mut best = (d0, m0);
    let mut side = 0;
    for _ in 0..100 {
        let q = (a * fb - b * fa) / (fb - fa);
        let q = if q > a && q < b { q } else { 0.5 * (a + b) };
        let Some((d, m)) = at(q) else { break };
        best = (d, m);
        if m.abs() <= 1e-10 * w || b - a <= 1e-12 * w {
            break;
        }
        if m.signum() == fa.signum() {
            a = q;
            fa = m;
            if side == -1 {
                fb *= 0.5;
            }
            side = -1;
        } else {
            b = q;
            fb = m;
            if side == 1 {
                fa *= 0.5;
            }
            side = 1;
        }
    }
    finish(best.0, [false; 2])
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
            for n in s.normal_n() {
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
        for (k, n) in s.normal_n().iter().enumerate() {
            let (fy, f) = c[k].force(*n);
            fz += f;
            mx += c[k].lever_y_m * f - c[k].lever_z_m * fy;
        }
        assert!((fz + w).abs() < 1e-6 * w && mx.abs() < 1e-6 * w, "{fz} {mx} {s:?}");
        // Both contacts of the right wheel carry load, the steeper one more
        // normal force per unit of vertical load.
        assert!(s.normal_n()[1] > 0.0 && s.normal_n()[2] > 0.0, "{s:?}");
        // A second contact still 1 mm clear carries nothing.
        c[2].gap_m = 1e-3;
        let s = solve(&c, w, NormalOptions::default());
        assert_eq!(s.normal_n()[2], 0.0);
    }

    /// A flange (right wheel, 1.1 rad) whose lateral force tips the
    /// wheelset: with a large enough creep force the left wheel lifts (the
    /// roll moment has no root with both wheels loaded), and
    /// then the right wheel alone carries the load vertically (to 1e-9 W),
    /// the left carries nothing, and `lifted` says so. Before the lift the
    /// roll moment balances as well. Before the bracketed form (module
    /// docs) the clamped 2x2 Newton returned 222 kN vertically against the
    /// 120 kN load here.
    #[test]
    fn a_lifted_wheel_leaves_the_load_to_the_other() {
        let w = 120e3;
        let (mut lifted, mut loaded) = (0, 0);
        for k in 0..40 {
            // The flank's normal force alone balances the left tread's roll
            // moment with 7 % of the load on the left; the creep force on
            // the flank adds its own moment, until the left wheel lifts.
            let mut c = vec![contact(0, 0.0, 0.02, -0.75), contact(1, 0.0, 1.1, 0.72)];
            c[1].lever_z_m = 0.3;
            c[1].creep_y_n = -5e3 * k as f64;
            let s = solve(&c, w, NormalOptions::default());
            let (mut fz, mut mx) = (0.0, 0.0);
            for (j, n) in s.normal_n().iter().enumerate() {
                let (fy, f) = c[j].force(*n);
                fz += f;
                mx += c[j].lever_y_m * f - c[j].lever_z_m * fy;
            }
            assert!((fz + w).abs() < 1e-9 * w, "creep {}: vertical {fz} against {w} ({s:?})", c[1].creep_y_n);
            if s.lifted[0] {
                lifted += 1;
                assert_eq!(s.normal_n()[0], 0.0, "{s:?}");
                assert!(!s.lifted[1] && s.normal_n()[1] > 0.0, "{s:?}");
            } else {
                loaded += 1;
                assert!(mx.abs() < 1e-9 * w, "creep {}: roll moment {mx} ({s:?})", c[1].creep_y_n);
            }
        }
        assert!(lifted > 0 && loaded > 0, "lifted in {lifted} of 40 cases");
    }

    /// A wheel comes back: the same contacts solved from a case that lifts
    /// and from one that does not give each its own answer (the solve keeps
    /// no state), and the bracketed form agrees with Newton's where both
    /// wheels are loaded.
    #[test]
    fn the_bracketed_form_agrees_with_newton_where_both_wheels_carry_load() {
        let w = 120e3;
        let mut c = vec![contact(0, 0.0, 0.02, -0.75), contact(1, 0.0, 0.9, 0.72)];
        c[1].creep_y_n = -20e3;
        let trig: Vec<(f64, f64)> = c.iter().map(|c| c.angle_rad.sin_cos()).collect();
        let newton = solve(&c, w, NormalOptions::default());
        assert!(!newton.lifted[0] && !newton.lifted[1], "{newton:?}");
        let bracketed = solve_bracketed(&c, &trig, w);
        for (a, b) in newton.normal_n().iter().zip(bracketed.normal_n()) {
            assert!((a - b).abs() < 1e-6 * w, "{newton:?} {bracketed:?}");
        }
    }

    /// A start near the solution (the second normal problem's, from the
    /// first's approaches) gives the same normal forces as the cold start
    /// to the solve's tolerance, on a flange with two-point contact and a
    /// creep force in proportion to the normal force; and `normal_cbrt` is
    /// the cube root of each normal force (taken from the approach for a
    /// contact at full share, by the cube root for a fading one).
    #[test]
    fn a_nearby_start_gives_the_same_solution() {
        let w = 120e3;
        let mut c = vec![contact(0, 0.0, 0.02, -0.75), contact(1, 0.0, 0.05, 0.74), contact(1, 2e-5, 1.2, 0.72)];
        c[2].creep_ratio = -0.25;
        c[1].share = 0.6;
        let trig: Vec<(f64, f64)> = c.iter().map(|c| c.angle_rad.sin_cos()).collect();
        let cold = solve_with(&c, &trig, w, NormalOptions::default(), None);
        assert!(cold.normal_n().iter().all(|n| *n > 0.0), "{cold:?}");
        for f in [0.9, 0.999, 1.0, 1.01, 1.3] {
            let start = [cold.approach_m[0] * f, cold.approach_m[1] / f];
            let warm = solve_with(&c, &trig, w, NormalOptions::default(), Some(start));
            for (a, b) in cold.normal_n().iter().zip(warm.normal_n()) {
                assert!((a - b).abs() < 1e-9 * w, "start x {f}: {cold:?} {warm:?}");
            }
        }
        for (n, r) in cold.normal_n().iter().zip(cold.normal_cbrt()) {
            assert!((r / n.cbrt() - 1.0).abs() < 1e-12, "{n} {r}");
        }
    }
}
