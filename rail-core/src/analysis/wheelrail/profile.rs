//! The wheel-rail forces of one wheelset from its contact table (wheel and
//! rail profiles) and a named creep law: the [`WheelRail`] of wheelsets
//! whose `[[wheelset]]` names `profiles`.
//!
//! # Per contact
//!
//! Frame and signs of [`super`] (track-following frame x forward, y right,
//! z down; side sign `s = -1` left, `+1` right). The wheelset's shift
//! relative to each rail `y_s = y - u_s` (`u_s` that rail's lateral
//! position) selects that wheel's contacts from the table; the roll is the
//! one at which each wheel's nominal circle is at its own rail's
//! rigid-contact height (`phi(y_s)` when the two shifts are equal), its rate
//! from the shifts' rates relative to the rails (`ProfileWheelRail::rigid_roll`).
//! For each
//! contact `i` with rolling radius `r_i`, contact angle `delta_i` and lever
//! `(l_y, l_z)` from the axle centre (`l_z` the depth below the axle, about
//! `r_i`), the wheel rolling at `Omega = v / r0` (`r0` the mean nominal
//! radius), yaw `psi`, curvature `kappa` (the frame turns at `v kappa`):
//!
//! ```text
//! xi_i   = (r_m - r_i) / r_m - l_y (psi' + v kappa) / v              longitudinal
//! eta_i  = (y'/v - psi l_z / r0 - phi' y' l_z / v) / cos(delta_i)       lateral, in the contact plane
//! phi_i  = -s sin(delta_i) / r0 + (psi'/v + kappa - phi/r0) cos(delta_i)   spin [1/m]
//! ```
//!
//! (the lateral slip of the wheel material at the contact over `v`, taken in
//! the contact plane: the rigid-contact constraint makes the normal slip
//! zero, hence `1/cos delta`; the spin is the wheel's angular velocity
//! about the contact normal, the linear element's `phi_R,L` of
//! docs/theory-contact.md section 7.2 without its small-angle steps). The
//! normal forces come from [`super::normal`] (or, for a wheelset with its
//! own vertical and roll DOFs, from its states: below), the tangential forces
//! `[T_x, T_y]` from the creep law with the contact's Hertz ellipse at its
//! normal force (`a = a1 N^(1/3)`, `b = b1 N^(1/3)`) and Kalker's
//! coefficients from the table. The creep forces' components normal to the
//! track plane change the normal forces, so the two are solved in two
//! passes: the normal problem without creep forces, the law's `T_y,i` at
//! those normal forces, then the normal problem again with those creep
//! forces (Newton started from the first's solution, which changes the
//! result only within the solve's tolerance), and the law once more at the
//! new normal forces; the forces on the wheelset take the law's second
//! creep forces.
//!
//! **The second normal problem on a flank.** Holding the creep force
//! there (plain substitution) makes the fixed point oscillate: on a flank,
//! where `tan delta` ~ 2.4 and `T_y` is a third of `N`, with a factor of
//! about `-mu tan delta` per pass, and two passes leave the wheel's
//! vertical balance 45 % short at the Manchester benchmark's 6.5 mm flange
//! contact (the flank's N 8.5 kN against CONTACT's 15.4 kN; `mbench`). The
//! default, [`ContactModelOptions::proportional_creep`], takes each lateral
//! creep force in proportion to its normal force in the second normal
//! problem (`T_y,i = (T_y,i / N_i) N`,
//! [`super::normal::NormalContact::creep_ratio`]), Newton's step for a law
//! proportional to `N` (exact near full slip), at the same cost: the
//! wheel's vertical balance is then within 25 N of its 10 kN with FASTSIM
//! and SHE and 100 N with Polach, whose spin part is not proportional.
//! It became the default once the curving Newton converged with it: it
//! stalled on `emu17_s1002` in canted and uncanted curves at a step of
//! these forces near 0.28 mm shift, where the left wheel's second tread
//! minimum vanishes inside the Hertz approach; the table now fades such a
//! contact across its cell (rail-model `profile::table`, "Interpolation";
//! docs/curving.md section 6). Holding the force remains available
//! (`proportional_creep: false`) for comparison.
//!
//! The wheels turn at `Omega = v / r_m`, `r_m` the mean of the two wheels'
//! (first) rolling radii at the wheelset's shift
//! ([`ContactModelOptions::free_wheel_speed`]): the models have no pitch
//! DOF, and a freely rolling axle takes the speed at which its two wheels'
//! longitudinal creep forces cancel, which for equal creep coefficients is
//! `v / r_m`. With `Omega = v / r0` instead, a profile whose mean rolling
//! radius rises with the shift (S1002: 0.15 mm at 1 mm) carries a common
//! longitudinal creepage, a braking or driving force the lateral models
//! have no DOF to take, and a free wheelset in a curve at balance speed
//! misses the pure-rolling `Delta r = 2 r0 l_0 / R` by 7-8 % (0.1 % with
//! `r_m`: `free_wheelset_on_profiles_steers_radially`). For a coned profile
//! `r_m = r0` and the two agree. It is off by default: in flange contact
//! `r_m` (of the first contact of each wheel) is not the free axle's speed
//! (that follows from the longitudinal force balance of all contacts), and
//! the coach's curving equilibrium at 600 m with it was not plausible
//! (leading wheelset yawed inwards); a pitch DOF or the force balance is
//! the proper treatment.
//!
//! # On the wheelset
//!
//! The rail's force on the wheel at `i`, track frame:
//! `F = N (0, -s sin delta, -cos delta) + T_x (1, 0, 0) + T_y (0, cos delta, -s sin delta)`;
//! the yaw moment `M_z = sum x_i F_y,i - l_y,i F_x,i` with the contact's
//! longitudinal position on the yawed wheel `x_i = -(l_y,i - s l_z,i tan
//! delta_i) psi_rel,s` (`psi_rel,s = psi - u_s'/v`, the yaw relative to that
//! rail; the contact of a yawed wheel moves along the rail, which gives the
//! gravitational yaw stiffness), the roll moment `M_x = sum l_y F_z - l_z F_y`.
//! The gravitational stiffness and the flange force are the lateral
//! components of the normal forces: nothing else is added.
//!
//! # A wheelset with vertical and roll DOFs
//!
//! Where the model gives the wheelset its own `z` (down) and `roll` (right
//! side down) DOFs, the normal problem is not solved: the states press each
//! contact in. With the table's rigid contact at wheel `s`'s shift relative
//! to its own rail, `y_s = y - u_s` (axle height `Z(y_s)`, roll `phi(y_s)`),
//! and the states about the centred wheelset's static equilibrium, contact
//! `i` of wheel `s` at lever `l_y,i` has the approach
//!
//! ```text
//! d_i = d0_s + (z - (Z(y_s) - Z(0))) + l_y,i (phi - (phi(y_s) - phi(0))) - u_z,s
//! ```
//!
//! Each wheel's own shift, not the mean's: where the two rails' lateral
//! positions differ (a gauge deviation, a laterally flexible track pushed
//! out by a flange) the mean's rigid contact belongs to neither wheel, and
//! near the flange `Z` rises by about 16 mm per mm of shift (S1002/UIC60),
//! so the mean's would press a flange in by millimetres.
//!
//! (`d0_s` the wheel's approach of the centred wheelset at rest under `W`,
//! the normal problem without creep forces; `u_z,s` the rail's vertical
//! position) and `N_i` from it by Hertz ([`super::normal::NormalContact::hertz`]).
//! The creep forces follow once at those `N_i`, and the lateral creepage
//! takes the contact point's own velocity in the contact plane, `((y' - v
//! psi l_z / r0 - l_z phi') cos delta - s sin delta (z' + l_y phi' - u_z,s')) /
//! v`, since no rigid constraint makes its normal slip zero (with the rigid
//! constraint's vertical velocity it is the form above). The vertical
//! force on the wheelset is the contacts' plus `W` (the model's equations
//! are about the static equilibrium, where the rails carry `W`), the roll
//! moment the contacts'. A missing one of the two DOFs follows the rigid
//! contact. The contact points, angles, radii and curvatures stay the
//! table's at the shift: the departure from the rigid contact is of the
//! order of the Hertz approach (tens of microns, microradians), within
//! which they barely move. At the states where the free wheelset is at rest
//! on its contacts the forces are the normal problem's (suite test).
//!
//! # Options
//!
//! [`ContactModelOptions::roll_rate_creepage`] and
//! [`ContactModelOptions::load_transfer`] can be turned off to pose the
//! problem as the linear `[[wheelset]]` element does (it leaves out the
//! roll-rate part of the lateral creepage and carries `W/2` on each wheel);
//! the small-amplitude checks use that to compare like with like.

use super::creep::{CreepInput, CreepLaw};
use super::normal::{self, NormalContact, NormalOptions};
use super::{ContactPoint, RailPositions, TrackLocal, WheelRail, WheelRailError, WheelsetForces, WheelsetMotion};
use rail_model::profile::{Side, TableContact, TableState, WheelsetTable};
use std::sync::Arc;

/// What the profile contact includes (module docs).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContactModelOptions {
    /// The roll rate `phi' dy/dt` in the lateral creepage.
    pub roll_rate_creepage: bool,
    /// Load transfer between the wheels from the roll equilibrium.
    pub load_transfer: bool,
    /// The wheels turn at `v / r_m`, `r_m` the mean rolling radius at the
    /// shift (module docs), rather than at `v / r0`.
    pub free_wheel_speed: bool,
    /// The second normal problem takes each lateral creep force in
    /// proportion to its normal force instead of holding it (module docs):
    /// a flange contact's normal force then balances the wheel's load. On
    /// by default.
    pub proportional_creep: bool,
}

impl Default for ContactModelOptions {
    /// The roll-rate creepage, the load transfer and the creep force in
    /// proportion to the normal force in the second normal problem on; the
    /// wheel speed `v / r0` (`free_wheel_speed` off: see the module docs
    /// for why).
    fn default() -> Self {
        ContactModelOptions {
            roll_rate_creepage: true,
            load_transfer: true,
            free_wheel_speed: false,
            proportional_creep: true,
        }
    }
}

impl ContactModelOptions {
    /// The assumptions of the linear `[[wheelset]]` element: all off.
    pub const LINEAR_ELEMENT: ContactModelOptions = ContactModelOptions {
        roll_rate_creepage: false,
        load_transfer: false,
        free_wheel_speed: false,
        proportional_creep: false,
    };
}

/// The profile contact of one wheelset (module docs).
#[derive(Clone, Debug)]
pub struct ProfileWheelRail {
    /// The contact table of the wheelset's profiles.
    pub table: Arc<WheelsetTable>,
    /// The creep law.
    pub law: CreepLaw,
    /// Friction coefficient.
    pub mu: f64,
    /// The vertical load the rails carry, `W` [N] (axle load).
    pub axle_load_n: f64,
    /// What is included.
    pub options: ContactModelOptions,
    /// The wheels' approaches `[d_L, d_R]` [m] of the centred wheelset at
    /// rest under `W` (the normal problem without creep forces), and the
    /// rigid contact's axle height and roll at zero shift [m, rad]: the
    /// static equilibrium `z = 0, roll = 0` of a wheelset with its own
    /// vertical and roll DOFs (module docs, "A wheelset with vertical and
    /// roll DOFs"); `None` where the centred wheelset does not stand on both
    /// rails of the table.
    reference: Option<([f64; 2], (f64, f64))>,
    /// Table source for the name.
    label: String,
}

impl ProfileWheelRail {
    /// The profile contact with its table, law, friction and axle load.
    pub fn new(
        table: Arc<WheelsetTable>,
        law: CreepLaw,
        mu: f64,
        axle_load_n: f64,
        options: ContactModelOptions,
    ) -> Result<Self, WheelRailError> {
        if !(mu.is_finite() && mu > 0.0) {
            return Err(WheelRailError::OutOfRange(format!("friction coefficient mu = {mu}: expected > 0")));
        }
        if !(axle_load_n.is_finite() && axle_load_n > 0.0) {
            return Err(WheelRailError::OutOfRange(format!("axle load W = {axle_load_n} N: expected > 0")));
        }
        let label = table.source.clone();
        // The elastic mode's reference, where the centred wheelset stands on
        // both rails (a table without it leaves the mode unavailable, and
        // only a wheelset with its own vertical DOF asks for it).
        let reference = table.at(0.0).and_then(|centred| {
            let mut nc = [NormalContact::default(); normal::MAX_CONTACTS];
            let mut len = 0;
            for (side, contacts) in centred.contacts.iter().enumerate() {
                for c in contacts.iter().flatten().take(normal::MAX_CONTACTS / 2) {
                    nc[len] = normal_contact(side, c, 0.0, centred.axle_z_m);
                    len += 1;
                }
            }
            let sol = normal::solve(&nc[..len], axle_load_n, NormalOptions { load_transfer: options.load_transfer });
            let standing = !sol.lifted.iter().any(|l| *l) && sol.approach_m.iter().all(|d| d.is_finite() && *d > 0.0);
            standing.then_some((sol.approach_m, (centred.axle_z_m, centred.roll_rad)))
        });
        Ok(ProfileWheelRail { table, law, mu, axle_load_n, options, reference, label })
    }

    /// With the wheelset's own vertical or roll DOF (either, or both),
    /// its departure `(dz, droll)` [m, rad] from the rigid contact at the
    /// table state `st`: `dz = z - (Z(y) - Z(0))`, `droll = phi - (phi(y) -
    /// phi(0))` (module docs); a missing DOF follows the rigid contact (0).
    /// `None` without either DOF: the normal problem then holds the
    /// wheelset on its rails.
    fn elastic_departure(&self, m: &WheelsetMotion, st: &TableState) -> Option<(f64, f64)> {
        if m.z.is_none() && m.roll.is_none() {
            return None;
        }
        let centre = self.reference.map_or((0.0, 0.0), |(_, c)| c);
        let dz = m.z.map_or(0.0, |(z, _)| z - (st.axle_z_m - centre.0));
        let droll = m.roll.map_or(0.0, |(r, _)| r - (st.roll_rad - centre.1));
        Some((dz, droll))
    }

    /// The roll [rad] and roll rate [rad/s] of a wheelset held on its rails
    /// (`states` the table's rigid contact at each wheel's own shift
    /// `y_s`): each wheel's contact height at its nominal circle, `H_s =
    /// Z(y_s) + s b phi(y_s)` (`b` the half spacing, `s = -1` left, `+1`
    /// right), is its own rail's, so `phi = (H_r - H_l) / (2 b)` and `phi' =
    /// (H_r' - H_l') / (2 b)` with `H_s' = (Z'(y_s) + s b phi'(y_s)) (y' -
    /// u_s')`. With equal shifts that is `phi(y_s)` and `phi'(y_s) (y' -
    /// u')`: the roll follows the shift relative to the rails, so its rate
    /// takes the rails' lateral rate (`v a'` on an alignment). Not a
    /// flexible track's deflection rate, though: `u_s'` is the rate of the
    /// rails' prescribed positions alone. With it, near the flange (`phi'`
    /// of several rad/m) the creep forces' dependence on a massless rail
    /// head's rate through this roll rate (an estimate: a lateral creep
    /// coefficient of about 1e7 N times `phi' l_z / (2 b v)`, some 1e6 N
    /// s/m at 100 km/h) exceeds the rail's damping of 80.5 kN s/m, so the
    /// rail's rate equation has no stable root (its Newton solve failed on
    /// `emu17_s1002` at 1.3 s): the held wheelset has no roll inertia to
    /// keep it from following the rail head's velocity. Where the shifts
    /// differ the mean shift's roll would be neither wheel's: near the
    /// flange `phi(y)` jumps by milliradians at the tread-flange jump, and
    /// its slope there is several rad/m.
    fn rigid_roll(&self, states: [&TableState; 2], rails: &RailPositions, dy: f64) -> (f64, f64) {
        let b = self.table.half_spacing_m;
        let height = |k: usize| {
            let (st, s) = (states[k], if k == 0 { -1.0 } else { 1.0 });
            let rate = (st.axle_z_slope + s * b * st.roll_slope_rad_m) * (dy - rails.prescribed_rate_m_s(k));
            (st.axle_z_m + s * b * st.roll_rad, rate)
        };
        let ((hl, dhl), (hr, dhr)) = (height(0), height(1));
        ((hr - hl) / (2.0 * b), (dhr - dhl) / (2.0 * b))
    }

    fn r0(&self) -> f64 {
        0.5 * (self.table.nominal_radius_m[0] + self.table.nominal_radius_m[1])
    }
}

/// The normal problem's view of table contact `c` of wheel `side` on a
/// wheelset shifted by `ys` [m] relative to that rail, axle at `axle_z`
/// [m, down]: the lever from the axle centre (module docs), no creep force.
fn normal_contact(side: usize, c: &TableContact, ys: f64, axle_z: f64) -> NormalContact {
    NormalContact {
        side,
        gap_m: c.gap_m,
        angle_rad: c.contact_angle_rad,
        approach1: c.approach1,
        share: c.share,
        lever_y_m: c.track_y_m - ys,
        lever_z_m: c.track_z_m - axle_z,
        creep_y_n: 0.0,
        creep_ratio: 0.0,
    }
}

/// One contact while the forces are formed.
#[derive(Clone, Copy, Default)]
struct Work {
    side: usize,
    c: TableContact,
    /// `(sin, cos)` of the contact angle.
    trig: (f64, f64),
    lever: (f64, f64),
    creepage: [f64; 3],
    psi_rel: f64,
    lateral_offset: f64,
    /// The axle height of the wheel's table state [m] (the lever's origin).
    axle_z: f64,
}

impl WheelRail for ProfileWheelRail {
    fn name(&self) -> String {
        format!("profiles {}, {}, mu = {}", self.label, self.law.name(), self.mu)
    }

    /// The friction coefficient of the creep law's saturation.
    fn friction(&self) -> Option<f64> {
        Some(self.mu)
    }

    fn hertz_standing(&self) -> bool {
        true
    }

    /// The largest contact angle of the table (the flange flank's, where
    /// the table reaches flange contact).
    fn flange_angle_rad(&self) -> Option<f64> {
        let max = self
            .table
            .states()
            .iter()
            .flat_map(|st| st.contacts.iter().flat_map(|side| side.iter().flatten()))
            .map(|c| c.contact_angle_rad.abs())
            .fold(0.0f64, f64::max);
        (max > 0.0).then_some(max)
    }

    fn forces(
        &self,
        m: &WheelsetMotion,
        rails: &RailPositions,
        track: &TrackLocal,
        v: f64,
    ) -> Result<WheelsetForces, WheelRailError> {
        if !(v.is_finite() && v > 0.0) {
            return Err(WheelRailError::OutOfRange(format!("speed {v} m/s: the creepages need v > 0")));
        }
        for (what, x) in [("y", m.y), ("dy", m.dy), ("yaw", m.yaw), ("dyaw", m.dyaw)] {
            if !x.is_finite() {
                return Err(WheelRailError::NotFinite(what));
            }
        }
        let out = |y: f64| {
            let (lo, hi) = self.table.range();
            WheelRailError::OutOfRange(format!(
                "lateral shift {:.3} mm outside the contact table ({:.3} .. {:.3} mm): the flange climbs or the \
                 profiles end",
                y * 1e3,
                lo * 1e3,
                hi * 1e3
            ))
        };
        // One lookup per distinct shift: on a track without gauge
        // deviation the mean and both rails' shifts are the same.
        let lookup = |y: f64| self.table.at(y).ok_or_else(|| out(y));
        let ym = m.y - rails.alignment_m();
        let ys = [m.y - rails.lateral_m[0], m.y - rails.lateral_m[1]];
        let mean = lookup(ym)?;
        let left = if ys[0] == ym { mean } else { lookup(ys[0])? };
        let right = if ys[1] == ys[0] {
            left
        } else if ys[1] == ym {
            mean
        } else {
            lookup(ys[1])?
        };
        let (phi, dphi) = match m.roll {
            // The roll DOF's state is about the centred wheelset's roll.
            Some((r, dr)) => (r + self.reference.map_or(0.0, |(_, c)| c.1), dr),
            None => self.rigid_roll([&left, &right], rails, m.dy),
        };
        // With its own vertical or roll DOF the wheelset's vertical
        // velocity (the axle's, and the rigid contact's without the DOF).
        let free = self.elastic_departure(m, &mean).is_some();
        let dz = m.z.map_or(mean.axle_z_slope * (m.dy - rails.prescribed_alignment_rate_m_s()), |(_, dz)| dz);
        let r0 = self.r0();
        // The wheel speed's radius (module docs).
        let rm = if self.options.free_wheel_speed {
            let (sum, count) = mean
                .contacts
                .iter()
                .filter_map(|s| s[0])
                .fold((0.0, 0usize), |(s, k), c| (s + c.rolling_radius_m, k + 1));
            if count == 0 {
                r0
            } else {
                sum / count as f64
            }
        } else {
            r0
        };
        let kappa = track.curvature_1_m;
        let mut work = [Work::default(); normal::MAX_CONTACTS];
        let mut len = 0;
        for (side, st) in [left, right].iter().enumerate() {
            let sg = if side == 0 { -1.0 } else { 1.0 };
            let ys = ys[side];
            let psi_rel = m.yaw - rails.lateral_rate_m_s[side] / v;
            for c in st.contacts[side].iter().flatten() {
                let ly = c.track_y_m - ys;
                let lz = c.track_z_m - st.axle_z_m;
                let (sd, cd) = c.contact_angle_rad.sin_cos();
                let xi = (rm - c.rolling_radius_m) / rm - ly * (m.dyaw + v * kappa) / v;
                let roll_rate = if self.options.roll_rate_creepage || free { dphi * lz / v } else { 0.0 };
                let lateral = m.dy / v - m.yaw * lz / r0 - roll_rate;
                let eta = if free {
                    // The contact point's slip in the contact plane from
                    // its lateral and vertical velocities (no rigid
                    // constraint to make the normal slip zero).
                    lateral * cd - sg * sd * (dz + ly * dphi - rails.vertical_rate_m_s[side]) / v
                } else {
                    lateral / cd
                };
                let spin = -sg * sd / r0 + (m.dyaw / v + kappa - phi / r0) * cd;
                work[len] = Work {
                    side,
                    c: *c,
                    trig: (sd, cd),
                    lever: (ly, lz),
                    creepage: [xi, eta, spin],
                    psi_rel,
                    lateral_offset: rails.lateral_m[side],
                    axle_z: st.axle_z_m,
                };
                len += 1;
            }
        }
        let work = &work[..len];
        let material = self.table.material;
        let g = material.shear_modulus_pa();
        let mut nc = [NormalContact::default(); normal::MAX_CONTACTS];
        let mut trig = [(0.0, 0.0); normal::MAX_CONTACTS];
        for ((c, t), w) in nc.iter_mut().zip(trig.iter_mut()).zip(work) {
            *c = normal_contact(w.side, &w.c, ys[w.side], w.axle_z);
            *t = w.trig;
        }
        let (nc, trig) = (&mut nc[..len], &trig[..len]);
        let creep_at = |w: &Work, n: f64, n3: f64| {
            self.law.forces(&CreepInput {
                creepage: w.creepage,
                a_m: w.c.a1 * n3,
                b_m: w.c.b1 * n3,
                normal_n: n,
                mu: self.mu,
                shear_modulus_pa: g,
                kalker: w.c.kalker,
            })
        };
        let mut creep = [[0.0f64; 2]; normal::MAX_CONTACTS];
        let mut normal_n = [0.0f64; normal::MAX_CONTACTS];
        let lifted = if free {
            // The wheelset's own vertical and roll DOFs: each contact's
            // approach from the states, its normal force from Hertz, the
            // creep forces once (module docs).
            let Some((static_approach, _)) = self.reference else {
                return Err(WheelRailError::OutOfRange(format!(
                    "contact table {}: the centred wheelset does not stand on both rails under W = {} N, so a \
                     wheelset with its own vertical DOF has no static equilibrium to start from",
                    self.label, self.axle_load_n
                )));
            };
            // Each wheel departs from the rigid contact at its own shift
            // relative to its rail: where the two rails' shifts differ (a
            // gauge deviation, a laterally flexible track) the mean's
            // rigid contact is not either wheel's, and near the flange its
            // axle height moves by about 16 mm per mm of shift.
            let side_departure = |st: &TableState| self.elastic_departure(m, st).unwrap_or_default();
            let departure = [side_departure(&left), side_departure(&right)];
            let mut loaded = [false; 2];
            for (k, (c, w)) in nc.iter().zip(work).enumerate() {
                let (dz, droll) = departure[c.side];
                let d = static_approach[c.side] + dz + c.lever_y_m * droll - rails.vertical_m[c.side];
                let (n, n3) = c.hertz(d, w.trig.1);
                normal_n[k] = n;
                creep[k] = creep_at(w, n, n3);
                loaded[c.side] |= n > 0.0;
            }
            [!loaded[0], !loaded[1]]
        } else {
            let nopts = NormalOptions { load_transfer: self.options.load_transfer };
            let mut sol = normal::solve_with(nc, trig, self.axle_load_n, nopts, None);
            for pass in 0..2 {
                for (k, w) in work.iter().enumerate() {
                    creep[k] = creep_at(w, sol.normal_n()[k], sol.normal_cbrt()[k]);
                }
                if pass == 0 {
                    // The lateral creep forces held, or in proportion to the
                    // normal forces (module docs).
                    for (k, c) in nc.iter_mut().enumerate() {
                        let n = sol.normal_n()[k];
                        if self.options.proportional_creep {
                            c.creep_ratio = if n > 0.0 { creep[k][1] / n } else { 0.0 };
                        } else {
                            c.creep_y_n = creep[k][1];
                        }
                    }
                    sol = normal::solve_with(nc, trig, self.axle_load_n, nopts, Some(sol.approach_m));
                }
            }
            normal_n[..len].copy_from_slice(sol.normal_n());
            sol.lifted
        };
        // The forces on the wheelset take the law's second creep forces.
        for (c, t) in nc.iter_mut().zip(&creep) {
            c.creep_y_n = t[1];
            c.creep_ratio = 0.0;
        }
        let mut f = WheelsetForces { contacts: Vec::with_capacity(len), ..WheelsetForces::default() };
        for (k, w) in work.iter().enumerate() {
            let n = normal_n[k];
            let [tx, ty] = creep[k];
            let (fy, fz) = nc[k].force_with(n, w.trig);
            let sg = if w.side == 0 { -1.0 } else { 1.0 };
            let (ly, lz) = w.lever;
            let x = -(ly - sg * lz * w.trig.0 / w.trig.1) * w.psi_rel;
            f.force_y_n += fy;
            f.force_z_n += fz;
            f.moment_z_n_m += x * fy - ly * tx;
            f.moment_x_n_m += ly * fz - lz * fy;
            let [xi, eta, _] = w.creepage;
            f.contacts.push(ContactPoint {
                side: if w.side == 0 { Side::Left } else { Side::Right },
                normal_force_n: n,
                contact_angle_rad: w.c.contact_angle_rad,
                rolling_radius_m: w.c.rolling_radius_m,
                lateral_position_m: w.c.track_y_m + w.lateral_offset,
                creepage: w.creepage,
                creep_force_n: [tx, ty],
                force_track_n: [tx, fy, fz],
                wear_number_n: (tx * xi).abs() + (ty * eta).abs(),
            });
        }
        if m.z.is_some() {
            // The DOF's equation is about the static equilibrium, where the
            // rails carry W (the model's matrices leave out W and its
            // reaction).
            f.force_z_n += self.axle_load_n;
        }
        if !(f.force_y_n.is_finite() && f.moment_z_n_m.is_finite() && f.force_z_n.is_finite()) {
            return Err(WheelRailError::NotFinite("contact force"));
        }
        f.lifted = lifted;
        Ok(f)
    }
}
