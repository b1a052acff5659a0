//! Wheelset-track contact geometry: where a rigid wheelset, shifted
//! laterally by `y` on a straight track at zero yaw, touches both rails.
//!
//! # Frames and signs
//!
//! Track frame: `Y` lateral, positive to the right, `Z` vertical, positive
//! down, both in mm, origin on the track centre line in the plane of the
//! tops of rail. The wheelset frame is rotated by the roll angle `phi`
//! (positive right side down, the project's convention) about the axle
//! centre, which sits at `(y, z_axle)`. A point `(p, q)` of the wheelset
//! (`p` along the axle, positive right; `q` down from the axle axis) is at
//!
//! ```text
//! Y = y + p cos(phi) - q sin(phi),     Z = z_axle + p sin(phi) + q cos(phi).
//! ```
//!
//! Profiles are side-local (`u` positive towards the field side, `z` down,
//! see the [module documentation](super)): with `s = +1` on the right and
//! `s = -1` on the left, wheel point `u` is `p = s (l_w + u)`,
//! `q = r0 + z_w(u)`, and rail point `v` is at `Y = s (Y_r + v)`,
//! `Z = z_r(v) - z_top`.
//!
//! # Placement (EN 13848-1 gauge, flange-back distance)
//!
//! The track gauge `G` is measured between the gauge faces at `h_g` below
//! the top of rail: 14 mm for standard gauge (EN 13848-1; the standard's
//! text was not available here; the figure is confirmed by
//! <http://www.eng.dieselloc.ru/railway-engineering/railway-track-gauge.html>,
//! "measured between the inner faces of the two rails at a point 14 mm below
//! the top of the rail", and is the gauge height CONTACT's `test_mbench.f90`
//! uses for the Manchester benchmark). Each rail is first inclined (rotated
//! by the track inclination minus the cant already in its file), its top
//! (highest point) put at `Z = 0`, and its gauge point `u_g` (the first point
//! `h_g` below the top on the track-centre side) put at `|Y| = G/2`:
//! `Y_r = G/2 - u_g`. Each wheel's flange back `u_f` (inner face, profile
//! coordinates) is put at `|p| = B/2` for the flange-back (back-to-back)
//! distance `B`: `l_w = B/2 - u_f`. CONTACT's Matlab script for the same
//! benchmark places the profiles the same way (flange back -70 mm at 1360/2,
//! gauge point 14 mm below the top at 1435/2; its gauge point of the UIC60
//! file is y = -43.031 mm, which the tests check).
//!
//! # Contact condition and search
//!
//! Rigid bodies touch where the vertical gap
//! `g(u) = Z_rail(Y(u)) - Z_wheel(u)` over the wheel point `u` is smallest:
//! at an interior minimum `g'(u) = 0`, i.e. wheel and rail have the same
//! slope (a common tangent, the contact plane). Both wheels touch when the
//! two smallest gaps are equal; `h(phi) = G_left(phi) - G_right(phi)` is
//! strictly increasing in `phi` (rolling right side down lowers the right
//! wheel and lifts the left one), so the roll is its unique root. For one
//! `y`:
//!
//! 1. every local minimum of `g` on each side is bracketed by a scan of
//!    `g'(u)` on the wheel points at [`SearchOptions::scan_step`] (sign change
//!    from - to +), and refined by safeguarded Newton on `g'(u) = 0` with the
//!    exact `g''(u)` from the spline curvatures;
//! 2. `phi` solves `h(phi) = 0` by safeguarded Newton with the exact
//!    derivative `dG/dphi = dg/dphi` at the minimiser (envelope theorem),
//!    refining every minimum again at each `phi`;
//! 3. `z_axle` is the common gap (the wheelset is lowered onto the rails).
//!
//! With [`RollMode::Zero`] the roll is held at zero instead (step 2 is
//! skipped): each wheel's contact is the lowest gap over its own rail and
//! `z_axle` the smaller of the two gaps (the first wheel to touch), the
//! convention of the EN 15302 Annex E reference `Delta r` functions
//! (docs/contact-geometry.md, "EN 15302 benchmark").
//!
//! A side's contact point is its lowest local minimum; the other minima
//! are reported as clearances (the flange approaching the gauge corner).
//! When the lowest minimum changes from one branch to another between two
//! shifts, the contact point **jumps**: the jump position is located by
//! bisection in `y` to 1e-9 mm and reported with the contact before and
//! after ([`ContactJump`]); at that `y` the wheel touches at two points. A
//! minimum at the end of a profile (the gap still falling where the profile
//! stops) is an error: the profiles do not cover the contact.
//!
//! # Output quantities
//!
//! For each wheel ([`WheelContact`]): rolling radius `r = r0 + z_w(u)` (the
//! distance of the contact point from the axle axis); contact angle
//! `delta = atan(-z_r'(v))`, the inclination of the contact plane to the
//! track plane, positive when the rail pushes the wheel towards the track
//! centre (tread contact on a coned wheel: `delta` = cone angle); the wheel
//! profile angle relative to the axle `gamma = atan(-z_w'(u))`, with
//! `delta_R = gamma_R - phi` and `delta_L = gamma_L + phi`; the transverse
//! radii of curvature (positive convex towards the other body, the sign
//! convention of [`crate::contact`]). `Delta r = r_R - r_L` (positive for a
//! shift to the right on coned wheels). Units: mm and rad.

use super::read::ProfileError;
use super::{Profile, ProfileKind, Shape};

/// Left or right wheel/rail.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Side {
    /// The left side (negative `Y`).
    Left,
    /// The right side (positive `Y`).
    Right,
}

impl Side {
    /// `-1` (left) or `+1` (right): the sign of `Y` on this side.
    pub fn sign(self) -> f64 {
        match self {
            Side::Left => -1.0,
            Side::Right => 1.0,
        }
    }
    /// `"left"` or `"right"`.
    pub fn name(self) -> &'static str {
        match self {
            Side::Left => "left",
            Side::Right => "right",
        }
    }
    /// Both sides, left first.
    pub const BOTH: [Side; 2] = [Side::Left, Side::Right];
    fn index(self) -> usize {
        match self {
            Side::Left => 0,
            Side::Right => 1,
        }
    }
}

/// The `[left, right]` array index of a side.
pub(crate) fn side_index(s: Side) -> usize {
    s.index()
}

/// The track: gauge, where it is measured, rail inclination.
#[derive(Clone, Debug, PartialEq)]
pub struct TrackGeometry {
    /// Track gauge `G`, mm (standard gauge 1435; Indian broad gauge 1676).
    pub gauge: f64,
    /// Depth below the top of rail at which the gauge is measured, mm
    /// (14 for standard gauge, EN 13848-1; see the module documentation).
    pub gauge_height: f64,
    /// Rail inclination (cant of the rail towards the track centre), rad:
    /// `atan(1/40)` for standard-gauge track, `atan(1/20)` for Indian broad
    /// gauge.
    pub inclination: f64,
}

impl Default for TrackGeometry {
    /// 1435 mm at 14 mm, 1:40 (the Manchester benchmark track).
    fn default() -> Self {
        TrackGeometry { gauge: 1435.0, gauge_height: 14.0, inclination: (1.0f64 / 40.0).atan() }
    }
}

/// The wheelset: flange-back distance, flange-back position, radii.
#[derive(Clone, Debug, PartialEq)]
pub struct WheelsetGeometry {
    /// Flange-back (back-to-back) distance `B`, mm.
    pub back_to_back: f64,
    /// `u` of the flange back in the wheel profiles' coordinates, mm, used
    /// when a profile does not know its own (S1002: -70 mm, the tape circle
    /// 70 mm from the inner face, as in CONTACT's `test_mbench.f90`).
    pub flange_back: f64,
    /// Nominal rolling radius `r0` of the left and right wheel, mm (the
    /// radius at the profile origin).
    pub nominal_radius: [f64; 2],
}

impl Default for WheelsetGeometry {
    /// The Manchester benchmark wheelset as CONTACT's `test_mbench.f90`
    /// sets it: B = 1360 mm, flange back -70 mm, r0 = 460 mm.
    fn default() -> Self {
        WheelsetGeometry { back_to_back: 1360.0, flange_back: -70.0, nominal_radius: [460.0, 460.0] }
    }
}

/// Where the profiles sit: lateral positions of the profile origins and the
/// height of each rail's top in its own coordinates (all mm).
#[derive(Clone, Debug, PartialEq)]
pub struct Placement {
    /// `Y_r`: distance from the track centre to each rail profile's origin
    /// (left, right), positive outwards.
    pub rail_origin: [f64; 2],
    /// `l_w`: distance from the wheelset centre to each wheel profile's
    /// origin (left, right), positive outwards; half the distance between the
    /// nominal rolling circles for symmetric wheels.
    pub wheel_origin: [f64; 2],
    /// `z_top` of each rail in its (inclined) profile coordinates.
    pub rail_top: [f64; 2],
    /// `u` of each rail's top (inclined profile coordinates).
    pub rail_top_u: [f64; 2],
    /// `u_g` of each rail's gauge point, if the placement came from a gauge.
    pub gauge_point_u: Option<[f64; 2]>,
}

/// How the wheelset's roll is found.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum RollMode {
    /// The rigid wheelset rolls until both wheels touch their rails (the
    /// roll solves `G_left(phi) = G_right(phi)`): the physical equilibrium,
    /// what the dynamics needs.
    #[default]
    Equilibrium,
    /// The roll is held at zero and each wheel's contact is the lowest gap
    /// over its own rail (the wheelset is lowered until the first wheel
    /// touches; the other keeps a vertical clearance). The EN 15302 Annex E
    /// reference `Delta r` functions are reproduced this way, not with the
    /// rolled wheelset (docs/contact-geometry.md, "EN 15302 benchmark").
    Zero,
}

impl RollMode {
    /// `"equilibrium"` or `"zero"`.
    pub fn name(self) -> &'static str {
        match self {
            RollMode::Equilibrium => "equilibrium",
            RollMode::Zero => "zero",
        }
    }
}

/// Numerical settings of the contact search.
#[derive(Clone, Debug, PartialEq)]
pub struct SearchOptions {
    /// Intervals of the coarse scan whose gap may come within this of the
    /// lowest sample (mm) are resolved at 1/`fine_divisions` of the step.
    pub refine_band: f64,
    /// Step of the coarse scan of the gap over the wheel, mm. Near the lowest
    /// gap the scan is `fine_divisions` times finer (and intervals where `g''` changes sign
    /// are halved twice more); two local minima closer than that may be seen
    /// as one.
    pub scan_step: f64,
    /// How the roll is found.
    pub roll: RollMode,
    /// Subdivisions of a coarse interval near the lowest gap (the fine
    /// rescan): 4, i.e. 0.25 mm at the 1 mm step. 8 (the value until
    /// issue 21) gave the same states to 1e-11 mm and the same jumps on
    /// S1002/UIC60 (2,000 shifts) and EN 15302 case E1 (1,361 shifts, 32
    /// jumps) with 27 % more gap evaluations; 2 moved a jump.
    pub fine_divisions: usize,
}

impl Default for SearchOptions {
    fn default() -> Self {
        SearchOptions { scan_step: 1.0, refine_band: 0.05, roll: RollMode::Equilibrium, fine_divisions: 4 }
    }
}

/// Why the contact geometry could not be computed.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum GeometryError {
    /// A profile could not be read or refitted.
    #[error(transparent)]
    Profile(#[from] ProfileError),
    /// Inconsistent or non-physical set-up values.
    #[error("{0}")]
    Setup(String),
    /// The wheel is nowhere above the rail.
    #[error("at y = {y} mm the {side} wheel is nowhere above the {side} rail: no contact possible (check gauge, flange-back distance and flange-back position)")]
    NoOverlap {
        /// `"left"`, `"right"` or `"either"`.
        side: &'static str,
        /// Lateral shift, mm.
        y: f64,
    },
    /// The gap is lowest at the end of a profile.
    #[error("at y = {y} mm the lowest gap on the {side} side is at the end of the {which} profile (u = {u:.3} mm): the profiles do not cover the contact; extend them or reduce the lateral shift")]
    ContactAtProfileEnd {
        /// `"left"` or `"right"`.
        side: &'static str,
        /// Lateral shift, mm.
        y: f64,
        /// `"wheel"` or `"rail"`: whose end.
        which: &'static str,
        /// Wheel point there, mm.
        u: f64,
    },
    /// The roll iteration failed.
    #[error("at y = {y} mm the wheelset roll did not converge (residual {residual:e} mm)")]
    NoRoll {
        /// Lateral shift, mm.
        y: f64,
        /// Last gap difference left minus right, mm.
        residual: f64,
    },
    /// The list of lateral shifts is unusable.
    #[error("lateral shifts must be finite, increasing and at least 2, got {0}")]
    BadShifts(String),
}

/// One wheel's contact point.
#[derive(Clone, Debug, PartialEq)]
pub struct WheelContact {
    /// Contact point on the wheel profile, `u` (mm, side-local).
    pub wheel_u: f64,
    /// Wheel profile height there, `z_w(u)` (mm).
    pub wheel_z: f64,
    /// Contact point on the rail profile, `v` (mm, inclined side-local).
    pub rail_v: f64,
    /// Height of the contact point below the top of rail, mm.
    pub rail_z: f64,
    /// Lateral track coordinate of the contact point, mm (positive right).
    pub track_y: f64,
    /// Rolling radius `r0 + z_w(u)`, mm.
    pub rolling_radius: f64,
    /// Contact angle `delta` to the track plane, rad (see module docs).
    pub contact_angle: f64,
    /// Wheel profile angle to the axle, `gamma = atan(-z_w'(u))`, rad.
    pub wheel_angle: f64,
    /// Transverse radius of the wheel profile, mm (positive convex, infinite
    /// for a cone, negative hollow).
    pub wheel_radius: f64,
    /// Transverse radius of the rail head, mm (positive convex).
    pub rail_radius: f64,
    /// Vertical gap at the next-lowest local minimum (a second possible
    /// contact, e.g. the flange root), mm; `None` if there is none.
    pub clearance: Option<f64>,
}

/// Both contacts of the wheelset at one lateral shift.
#[derive(Clone, Debug, PartialEq)]
pub struct ContactState {
    /// Lateral shift of the wheelset, mm (positive right).
    pub y: f64,
    /// Roll angle, rad (positive right side down).
    pub roll: f64,
    /// Height of the axle centre, mm, `Z` down from the plane of the tops of
    /// rail (about `-r0`).
    pub axle_z: f64,
    /// The left wheel's contact.
    pub left: WheelContact,
    /// The right wheel's contact.
    pub right: WheelContact,
    /// Each wheel's second possible contact `[left, right]`: the next-lowest
    /// local minimum of its gap (the flange root approaching the gauge
    /// corner, the tread while the flange touches), with `clearance` its
    /// vertical gap above the contact. Where it is 0 (at a jump) the wheel
    /// touches at two points.
    pub second: [Option<WheelContact>; 2],
}

impl ContactState {
    /// `Delta r = r_R - r_L`, mm.
    pub fn delta_r(&self) -> f64 {
        self.right.rolling_radius - self.left.rolling_radius
    }
    /// `delta_R - delta_L`, rad.
    pub fn contact_angle_difference(&self) -> f64 {
        self.right.contact_angle - self.left.contact_angle
    }
    /// The contact of one side.
    pub fn side(&self, s: Side) -> &WheelContact {
        match s {
            Side::Left => &self.left,
            Side::Right => &self.right,
        }
    }
}

/// A jump of one wheel's contact point between two branches of the gap
/// function (tread to flange root, for example). At `y` the wheel touches
/// at both points (two-point contact).
#[derive(Clone, Debug, PartialEq)]
pub struct ContactJump {
    /// The wheel whose contact point jumps.
    pub side: Side,
    /// Lateral shift of the jump, mm (located to ~1e-9 mm).
    pub y: f64,
    /// The state just below `y` (smaller shift).
    pub before: ContactState,
    /// The state just above `y`.
    pub after: ContactState,
}

/// The contact geometry over a range of lateral shifts.
#[derive(Clone, Debug, PartialEq)]
pub struct ContactSweep {
    /// One state per requested shift, in increasing `y`.
    pub states: Vec<ContactState>,
    /// The contact-point jumps found between the shifts, in increasing `y`.
    pub jumps: Vec<ContactJump>,
}

impl ContactSweep {
    /// The states in increasing `y` with the states on both sides of each
    /// jump inserted, so that piecewise-linear interpolation between them does
    /// not smear a jump over a shift step.
    pub fn ordered_states(&self) -> Vec<&ContactState> {
        let mut out: Vec<&ContactState> = self.states.iter().collect();
        for j in &self.jumps {
            out.push(&j.before);
            out.push(&j.after);
        }
        out.sort_by(|a, b| a.y.total_cmp(&b.y));
        out.dedup_by(|a, b| a.y == b.y);
        out
    }

    /// `(y, f(state))` over [`ContactSweep::ordered_states`].
    pub fn samples(&self, f: impl Fn(&ContactState) -> f64) -> Vec<(f64, f64)> {
        self.ordered_states().into_iter().map(|s| (s.y, f(s))).collect()
    }
}

/// Wheels and rails placed on the track, ready for the contact search.
#[derive(Clone, Debug)]
pub struct ContactGeometry {
    wheels: [Profile; 2],
    /// Inclined rails.
    rails: [Profile; 2],
    nominal_radius: [f64; 2],
    placement: Placement,
    /// Search settings.
    pub options: SearchOptions,
    /// Remarks made while placing the profiles (assumed values).
    pub notes: Vec<String>,
    /// Bounds of each spline wheel profile's height `z_w` (for
    /// [`ContactGeometry::over_rail_by_bounds`]).
    wheel_height: [Option<(f64, f64)>; 2],
}

/// A local minimum of one side's gap function (internal).
#[derive(Clone, Copy, Debug)]
struct Minimum {
    u: f64,
    lo: f64,
    hi: f64,
    gap: f64,
    dphi: f64,
}

/// One side's minima at a given `(y, phi)` (internal).
#[derive(Clone, Debug)]
struct SideMinima {
    minima: Vec<Minimum>,
    /// Ends of the profile where the gap still falls: `(u, gap, which)`.
    ends: Vec<(f64, f64, &'static str)>,
    /// Scan points where `g'` changes from + to - (local maxima), for basins.
    maxima: Vec<f64>,
}

impl SideMinima {
    fn lowest(&self) -> Option<usize> {
        (0..self.minima.len()).min_by(|&a, &b| self.minima[a].gap.total_cmp(&self.minima[b].gap))
    }
    /// The basin (between neighbouring local maxima) holding `u`.
    fn basin_of(&self, u: f64) -> (f64, f64) {
        let lo = self.maxima.iter().copied().filter(|m| *m < u).fold(f64::NEG_INFINITY, f64::max);
        let hi = self.maxima.iter().copied().filter(|m| *m > u).fold(f64::INFINITY, f64::min);
        (lo, hi)
    }
}

impl ContactGeometry {
    /// Places left/right wheels and rails on the track by gauge and
    /// flange-back distance (see the module documentation).
    pub fn new(
        wheels: [&Profile; 2],
        rails: [&Profile; 2],
        track: &TrackGeometry,
        wheelset: &WheelsetGeometry,
    ) -> Result<ContactGeometry, GeometryError> {
        check_kinds(wheels, rails)?;
        let bad = |what: &str, v: f64| GeometryError::Setup(format!("{what} must be finite and positive, got {v}"));
        if !(track.gauge.is_finite() && track.gauge > 0.0) {
            return Err(bad("the track gauge (mm)", track.gauge));
        }
        if !(track.gauge_height.is_finite() && track.gauge_height > 0.0) {
            return Err(bad("the gauge measuring height (mm)", track.gauge_height));
        }
        if !(track.inclination.is_finite() && track.inclination.abs() < 0.2) {
            return Err(GeometryError::Setup(format!(
                "the rail inclination must be a small angle (|i| < 0.2 rad), got {} rad",
                track.inclination
            )));
        }
        if !(wheelset.back_to_back.is_finite() && wheelset.back_to_back > 0.0) {
            return Err(bad("the flange-back distance (mm)", wheelset.back_to_back));
        }
        let mut notes = Vec::new();
        let mut inclined = Vec::with_capacity(2);
        let mut tops = [[0.0; 2]; 2];
        let mut gauge_u = [0.0; 2];
        for s in Side::BOTH {
            let r = rails[s.index()];
            let turn = track.inclination - r.cant;
            let rr = if turn.abs() > 1e-15 { r.rotated(turn)? } else { r.clone() };
            let top = top_of_rail(&rr);
            let ug = gauge_point(&rr, top, track.gauge_height).ok_or_else(|| {
                GeometryError::Setup(format!(
                    "the {} rail '{}' does not reach {} mm below its top on the track-centre side: the gauge \
                     point cannot be found",
                    s.name(),
                    rr.name,
                    track.gauge_height
                ))
            })?;
            tops[s.index()] = top;
            gauge_u[s.index()] = ug;
            inclined.push(rr);
        }
        let mut wheel_origin = [0.0; 2];
        for s in Side::BOTH {
            let w = wheels[s.index()];
            let uf = match w.flange_back {
                Some(f) => f,
                None => {
                    notes.push(format!(
                        "{} wheel '{}': flange-back position not known, {} mm assumed",
                        s.name(),
                        w.name,
                        wheelset.flange_back
                    ));
                    wheelset.flange_back
                }
            };
            wheel_origin[s.index()] = wheelset.back_to_back / 2.0 - uf;
        }
        let placement = Placement {
            rail_origin: [track.gauge / 2.0 - gauge_u[0], track.gauge / 2.0 - gauge_u[1]],
            wheel_origin,
            rail_top: [tops[0][1], tops[1][1]],
            rail_top_u: [tops[0][0], tops[1][0]],
            gauge_point_u: Some(gauge_u),
        };
        let rails: [Profile; 2] = [inclined[0].clone(), inclined[1].clone()];
        let g = ContactGeometry::with_placement_inner(wheels, rails, wheelset.nominal_radius, placement)?;
        Ok(ContactGeometry { notes, ..g })
    }

    /// Both sides with the same wheel and rail profile.
    pub fn symmetric(
        wheel: &Profile,
        rail: &Profile,
        track: &TrackGeometry,
        wheelset: &WheelsetGeometry,
    ) -> Result<ContactGeometry, GeometryError> {
        ContactGeometry::new([wheel, wheel], [rail, rail], track, wheelset)
    }

    /// Profiles at explicit positions (no inclination applied: the rails are
    /// used as given, with their top at `placement.rail_top`), for checks
    /// against closed forms and for users who know the positions.
    pub fn with_placement(
        wheels: [&Profile; 2],
        rails: [&Profile; 2],
        nominal_radius: [f64; 2],
        placement: Placement,
    ) -> Result<ContactGeometry, GeometryError> {
        check_kinds(wheels, rails)?;
        ContactGeometry::with_placement_inner(wheels, [rails[0].clone(), rails[1].clone()], nominal_radius, placement)
    }

    fn with_placement_inner(
        wheels: [&Profile; 2],
        rails: [Profile; 2],
        nominal_radius: [f64; 2],
        placement: Placement,
    ) -> Result<ContactGeometry, GeometryError> {
        for r in nominal_radius {
            if !(r.is_finite() && r > 0.0) {
                return Err(GeometryError::Setup(format!("the nominal rolling radius must be positive, got {r} mm")));
            }
        }
        let all = placement.rail_origin.iter().chain(&placement.wheel_origin).chain(&placement.rail_top);
        if all.clone().any(|v| !v.is_finite()) {
            return Err(GeometryError::Setup("the profile placement is not finite".into()));
        }
        let height = |p: &Profile| match &p.shape {
            Shape::Spline(s) => Some(s.value_bounds()),
            Shape::Circle { .. } => None,
        };
        Ok(ContactGeometry {
            wheel_height: [height(wheels[0]), height(wheels[1])],
            wheels: [wheels[0].clone(), wheels[1].clone()],
            rails,
            nominal_radius,
            placement,
            options: SearchOptions::default(),
            notes: Vec::new(),
        })
    }

    /// Where the profiles were put.
    pub fn placement(&self) -> &Placement {
        &self.placement
    }

    /// The nominal rolling radii (left, right), mm.
    pub fn nominal_radius(&self) -> [f64; 2] {
        self.nominal_radius
    }

    /// The wheel profile of a side.
    pub fn wheel(&self, s: Side) -> &Profile {
        &self.wheels[s.index()]
    }

    /// The (inclined) rail profile of a side.
    pub fn rail(&self, s: Side) -> &Profile {
        &self.rails[s.index()]
    }

    /// Half the distance between the nominal rolling circles, mm: the `l0`
    /// (`e0`) of the kinematic (Klingel) equations.
    pub fn half_contact_spacing(&self) -> f64 {
        0.5 * (self.placement.wheel_origin[0] + self.placement.wheel_origin[1])
    }

    /// Gap, slope, curvature and `d/dphi` of the gap at wheel point `u`.
    #[inline]
    fn gap(&self, s: Side, y: f64, cs: (f64, f64), u: f64) -> Option<[f64; 4]> {
        self.gap_over(s, y, cs, u, self.wheels[s.index()].shape.eval(u)?)
    }

    /// [`ContactGeometry::gap`] at each of `us`, into `out`: all the wheel
    /// points first, then all the rail points, so that the independent
    /// spline look-ups overlap in the processor instead of each waiting on
    /// the one before (the same arithmetic as `gap`, point by point).
    fn gaps(
        &self,
        s: Side,
        y: f64,
        cs: (f64, f64),
        us: &[f64],
        wheel: &mut Vec<Option<[f64; 3]>>,
        out: &mut Vec<Option<[f64; 4]>>,
    ) {
        let shape = &self.wheels[s.index()].shape;
        // The points at either end that are certainly beyond the rail (the
        // scan's padding) need no wheel evaluation.
        let beyond = |u: &&f64| self.over_rail_by_bounds(s, y, cs, **u) == Some(false);
        let head = us.iter().take_while(beyond).count();
        let tail = us.len() - head - us[head..].iter().rev().take_while(beyond).count();
        wheel.clear();
        wheel.extend(us.iter().enumerate().map(|(k, &u)| if k < head || k >= tail { None } else { shape.eval(u) }));
        out.clear();
        out.extend(us.iter().zip(wheel.iter()).map(|(&u, w)| self.gap_over(s, y, cs, u, (*w)?)));
    }

    /// The gap at wheel point `u` whose wheel profile `[z_w, z_w', z_w'']` is
    /// `wz` (see [`ContactGeometry::gap`]).
    #[inline]
    fn gap_over(&self, s: Side, y: f64, cs: (f64, f64), u: f64, wz: [f64; 3]) -> Option<[f64; 4]> {
        let i = s.index();
        let sg = s.sign();
        let (c, sn) = cs;
        let [w, w1, w2] = wz;
        let (p, q, v) = self.rail_point(s, y, cs, u, w);
        let zz = p * sn + q * c;
        let [zr, zr1, zr2] = self.rails[i].shape.eval(v)?;
        let y1 = sg * c - w1 * sn;
        let z1 = sg * sn + w1 * c;
        let y2 = -w2 * sn;
        let z2 = w2 * c;
        let g = zr - self.placement.rail_top[i] - zz;
        let g1 = zr1 * sg * y1 - z1;
        let g2 = zr2 * y1 * y1 + zr1 * sg * y2 - z2;
        let dy = -p * sn - q * c;
        let dz = p * c - q * sn;
        Some([g, g1, g2, zr1 * sg * dy - dz])
    }

    /// The wheel point `u` (profile height `w`) in the wheelset frame, `(p,
    /// q)`, and the rail point `v` below it (see the module documentation).
    #[inline]
    fn rail_point(&self, s: Side, y: f64, cs: (f64, f64), u: f64, w: f64) -> (f64, f64, f64) {
        let i = s.index();
        let sg = s.sign();
        let (c, sn) = cs;
        let p = sg * (self.placement.wheel_origin[i] + u);
        let q = self.nominal_radius[i] + w;
        let yy = y + p * c - q * sn;
        (p, q, sg * yy - self.placement.rail_origin[i])
    }

    /// Whether [`ContactGeometry::gap`] at `u` is defined (the wheel point
    /// is on the wheel profile and above the rail profile), from the wheel
    /// profile's height alone.
    fn over_rail(&self, s: Side, y: f64, cs: (f64, f64), u: f64) -> bool {
        if let Some(over) = self.over_rail_by_bounds(s, y, cs, u) {
            return over;
        }
        let Some([w, _, _]) = self.wheels[s.index()].shape.eval(u) else {
            return false;
        };
        self.rails[s.index()].shape.covers(self.rail_point(s, y, cs, u, w).2)
    }

    /// [`ContactGeometry::over_rail`] without evaluating the wheel profile,
    /// where the bounds of its height settle it (`None` where they do not,
    /// or for circles). The rail point `v` is monotone in the wheel height
    /// `w`, in floating point too (each operation from `w` to `v` is a
    /// correctly rounded add or multiply by a fixed value, so monotone): if
    /// the points of the lowest and the highest height are both on the rail
    /// spline's domain, or both beyond the same end, so is the point of the
    /// actual height.
    #[inline]
    fn over_rail_by_bounds(&self, s: Side, y: f64, cs: (f64, f64), u: f64) -> Option<bool> {
        let i = s.index();
        let (hlo, hhi) = self.wheel_height[i]?;
        let (rlo, rhi) = self.rails[i].shape.spline_domain()?;
        let (wlo, whi) = self.wheels[i].shape.domain();
        if !(u >= wlo && u <= whi) {
            return Some(false);
        }
        let (a, b) = (self.rail_point(s, y, cs, u, hlo).2, self.rail_point(s, y, cs, u, hhi).2);
        let (a, b) = (a.min(b), a.max(b));
        if b < rlo || a > rhi {
            Some(false)
        } else if a >= rlo && b <= rhi {
            Some(true)
        } else {
            None
        }
    }

    /// Scans one side at `(y, phi)` for the local minima of the gap.
    /// `cs` is `(cos phi, sin phi)`.
    fn scan(&self, s: Side, y: f64, phi: f64, cs: (f64, f64)) -> Result<SideMinima, GeometryError> {
        let i = s.index();
        let (wlo, whi) = self.wheels[i].shape.domain();
        // Only the part of the wheel above the rail can touch it: the rail's
        // range mapped to wheel points (u = v + Y_r - l_w - s y at small roll),
        // padded for the roll and slopes; points outside evaluate to None anyway.
        let (rlo, rhi) = self.rails[i].shape.domain();
        let shift = self.placement.rail_origin[i] - self.placement.wheel_origin[i] - s.sign() * y;
        let pad = 2.0 + 600.0 * phi.abs();
        let (lo, hi) = (wlo.max(rlo + shift - pad), whi.min(rhi + shift + pad));
        if !(hi > lo) {
            return Err(GeometryError::NoOverlap { side: s.name(), y });
        }
        let step = self.options.scan_step.max(1e-3);
        let n = ((hi - lo) / step).ceil().max(1.0) as usize;
        let mut out = SideMinima { minima: Vec::new(), ends: Vec::new(), maxima: Vec::new() };
        let wheel = &self.wheels[i];
        // The edge of the valid run (where the wheel point leaves the rail or
        // the wheel profile) between an invalid and a valid scan point, by
        // bisection to 1/512 of the step, so that a minimum next to an edge
        // is bracketed whatever the step. The bisection asks only whether
        // the gap is defined (`over_rail`: the wheel profile, not the rail's)
        // and evaluates the gap once, at the edge found.
        let edge = |bad: f64, good: (f64, [f64; 4])| -> (f64, [f64; 4]) {
            let (mut bad, mut good_u) = (bad, good.0);
            for _ in 0..9 {
                let m = 0.5 * (bad + good_u);
                if self.over_rail(s, y, cs, m) {
                    good_u = m;
                } else {
                    bad = m;
                }
            }
            match self.gap(s, y, cs, good_u) {
                Some(e) if good_u != good.0 => (good_u, e),
                _ => good,
            }
        };
        // Pass 1: the coarse samples, split into runs of valid points with
        // their exact edges.
        let mut runs: Vec<Vec<(f64, [f64; 4])>> = Vec::with_capacity(1);
        let mut run: Vec<(f64, [f64; 4])> = Vec::with_capacity(n + 3);
        let mut last_u = f64::NAN;
        SCAN_BUFFERS.with_borrow_mut(|(us, wz, gs)| {
            us.clear();
            us.extend((0..=n).map(|k| if k == n { hi } else { lo + k as f64 * step }));
            self.gaps(s, y, cs, us, wz, gs);
            for (&u, &e) in us.iter().zip(gs.iter()) {
                match e {
                    Some(e) => {
                        if run.is_empty() && last_u.is_finite() {
                            let start = edge(last_u, (u, e));
                            if start.0 < u {
                                run.push(start);
                            }
                        }
                        run.push((u, e));
                    }
                    None => {
                        if let Some(&p) = run.last() {
                            let end = edge(u, p);
                            if end.0 > p.0 {
                                run.push(end);
                            }
                            runs.push(std::mem::take(&mut run));
                        }
                    }
                }
                last_u = u;
            }
        });
        if !run.is_empty() {
            runs.push(run);
        }
        let best = runs.iter().flatten().map(|p| p.1[0]).fold(f64::INFINITY, f64::min);
        // Pass 2: intervals that may hold a gap within `refine_band` of the
        // lowest sample are resolved at step/`fine_divisions`; the others only by the signs
        // of g' at their ends.
        let band = self.options.refine_band;
        for run in &runs {
            let (first, last) = (run[0], run[run.len() - 1]);
            if first.1[1] > 0.0 {
                out.ends.push((first.0, first.1[0], end_name(wheel, first.0)));
            }
            for w in run.windows(2) {
                let (a, b) = (w[0], w[1]);
                let h = b.0 - a.0;
                let slack = 0.125 * h * h * (b.1[2] - a.1[2]).abs();
                // `hermite_floor` bounds `hermite_min` from below (1e-9 mm
                // covers their round-off): where it decides, the 9-point
                // sampling would decide the same and is skipped.
                if hermite_floor(a, b) - slack - 1e-9 > best + band || hermite_min(a, b) - slack > best + band {
                    self.classify(s, y, cs, a, b, u32::MAX, &mut out);
                    continue;
                }
                let mut p = a;
                let nf = self.options.fine_divisions.max(1);
                for j in 1..=nf {
                    let q = if j == nf {
                        b
                    } else {
                        let u = a.0 + h * j as f64 / nf as f64;
                        match self.gap(s, y, cs, u) {
                            Some(e) => (u, e),
                            None => continue,
                        }
                    };
                    self.classify(s, y, cs, p, q, 0, &mut out);
                    p = q;
                }
            }
            if last.1[1] < 0.0 {
                out.ends.push((last.0, last.1[0], end_name(wheel, last.0)));
            }
        }
        if out.minima.is_empty() && out.ends.is_empty() {
            return Err(GeometryError::NoOverlap { side: s.name(), y });
        }
        Ok(out)
    }

    /// Sorts the scan interval `[a, b]` into a minimum bracket (`g'` from -
    /// to +), a maximum (+ to -), or nothing. With the same sign at both
    /// ends a minimum-maximum pair can hide inside only where `g'` has an
    /// extremum (`g''` changes sign) and `|g'|` is smaller than the change the
    /// end curvatures allow over the interval; such intervals are halved (up
    /// to twice).
    #[allow(clippy::too_many_arguments)]
    fn classify(
        &self,
        s: Side,
        y: f64,
        cs: (f64, f64),
        a: (f64, [f64; 4]),
        b: (f64, [f64; 4]),
        depth: u32,
        out: &mut SideMinima,
    ) {
        let (ga, gb) = (a.1[1], b.1[1]);
        if ga < 0.0 && gb >= 0.0 {
            out.minima.push(Minimum { u: 0.5 * (a.0 + b.0), lo: a.0, hi: b.0, gap: f64::NAN, dphi: f64::NAN });
        } else if ga > 0.0 && gb <= 0.0 {
            out.maxima.push(0.5 * (a.0 + b.0));
        } else if depth < 2 && a.1[2].signum() != b.1[2].signum() {
            let reach = 0.5 * (b.0 - a.0) * a.1[2].abs().max(b.1[2].abs());
            if ga.abs().min(gb.abs()) < reach {
                let um = 0.5 * (a.0 + b.0);
                if let Some(em) = self.gap(s, y, cs, um) {
                    self.classify(s, y, cs, a, (um, em), depth + 1, out);
                    self.classify(s, y, cs, (um, em), b, depth + 1, out);
                }
            }
        }
    }

    /// Refines every minimum of `m` at `(y, phi)` (Newton on `g' = 0` in a
    /// bracket that is widened if the minimum moved out of it).
    fn refine(&self, s: Side, y: f64, cs: (f64, f64), m: &mut SideMinima) {
        let step = self.options.scan_step.max(1e-3);
        let g1 = |u: f64| self.gap(s, y, cs, u).map(|e| e[1]);
        m.minima.retain_mut(|mn| {
            let (mut a, mut b) = (mn.lo, mn.hi);
            let (mut ga, mut gb) = (g1(a), g1(b));
            for _ in 0..4 {
                match (ga, gb) {
                    (Some(x), Some(z)) if x < 0.0 && z >= 0.0 => break,
                    (Some(x), _) if x >= 0.0 => {
                        a -= step;
                        ga = g1(a);
                    }
                    _ => {
                        b += step;
                        gb = g1(b);
                    }
                }
            }
            let (Some(ga), Some(gb)) = (ga, gb) else {
                return false;
            };
            if !(ga < 0.0 && gb >= 0.0) {
                return false;
            }
            let mut x = mn.u.clamp(a, b);
            for _ in 0..100 {
                let Some(e) = self.gap(s, y, cs, x) else {
                    return false;
                };
                if e[1] < 0.0 {
                    a = x;
                } else {
                    b = x;
                }
                let newton = x - e[1] / e[2];
                let next = if e[2] > 0.0 && newton > a && newton < b { newton } else { 0.5 * (a + b) };
                let done = (next - x).abs() <= 1e-13 * (1.0 + x.abs()) || b - a <= 1e-13 * (1.0 + x.abs());
                x = next;
                if done {
                    break;
                }
            }
            let Some(e) = self.gap(s, y, cs, x) else {
                return false;
            };
            *mn = Minimum { u: x, lo: a.min(x - 0.5 * step), hi: b.max(x + 0.5 * step), gap: e[0], dphi: e[3] };
            true
        });
        for end in m.ends.iter_mut() {
            if let Some(e) = self.gap(s, y, cs, end.0) {
                end.1 = e[0];
            }
        }
    }

    /// Solves the roll at `y` starting from `phi0`; returns the minima of
    /// both sides at the solution.
    fn solve_inner(&self, y: f64, phi0: f64) -> Result<(f64, [SideMinima; 2]), GeometryError> {
        let scan_both = |phi: f64| -> Result<[SideMinima; 2], GeometryError> {
            let cs = (phi.cos(), phi.sin());
            Ok([self.scan(Side::Left, y, phi, cs)?, self.scan(Side::Right, y, phi, cs)?])
        };
        if self.options.roll == RollMode::Zero {
            let mut sides = scan_both(0.0)?;
            for s in Side::BOTH {
                self.refine(s, y, (1.0, 0.0), &mut sides[s.index()]);
            }
            return Ok((0.0, sides));
        }
        let mut sides = scan_both(phi0)?;
        let mut phi_scan = phi0;
        let (mut lo, mut hi) = (f64::NEG_INFINITY, f64::INFINITY);
        let mut phi = phi0;
        let mut residual = f64::NAN;
        for _ in 0..200 {
            let cs = (phi.cos(), phi.sin());
            for s in Side::BOTH {
                self.refine(s, y, cs, &mut sides[s.index()]);
            }
            let (Some(il), Some(ir)) = (sides[0].lowest(), sides[1].lowest()) else {
                if phi_scan == phi {
                    // A fresh scan without an interior minimum: the gap falls
                    // towards a profile end.
                    for s in Side::BOTH {
                        self.contact(s, y, phi, &sides[s.index()])?;
                    }
                    return Err(GeometryError::NoOverlap { side: "either", y });
                }
                sides = scan_both(phi)?;
                phi_scan = phi;
                continue;
            };
            let (ml, mr) = (sides[0].minima[il], sides[1].minima[ir]);
            let h = ml.gap - mr.gap;
            residual = h;
            let dh = ml.dphi - mr.dphi;
            let converged = h.abs() <= 1e-11;
            if converged || hi - lo <= 1e-16 {
                // The minima were bracketed at the scan's roll; at a roll far
                // from it a minimum may have been born or lost: confirm with a
                // scan at the solution.
                if (phi - phi_scan).abs() > 1e-6 {
                    sides = scan_both(phi)?;
                    phi_scan = phi;
                    lo = f64::NEG_INFINITY;
                    hi = f64::INFINITY;
                    continue;
                }
                if converged {
                    return Ok((phi, sides));
                }
                break;
            }
            if h < 0.0 {
                lo = lo.max(phi);
            } else {
                hi = hi.min(phi);
            }
            let newton = if dh > 0.0 { phi - h / dh } else { f64::NAN };
            let next = if newton.is_finite() && newton > lo && newton < hi && (newton - phi).abs() < 0.1 {
                newton
            } else if lo.is_finite() && hi.is_finite() {
                0.5 * (lo + hi)
            } else if h < 0.0 {
                phi + 0.01
            } else {
                phi - 0.01
            };
            phi = next;
            if (phi - phi_scan).abs() > 1e-4 {
                sides = scan_both(phi)?;
                phi_scan = phi;
            }
        }
        Err(GeometryError::NoRoll { y, residual })
    }

    fn contact(&self, s: Side, y: f64, phi: f64, m: &SideMinima) -> Result<WheelContact, GeometryError> {
        let low = m.lowest().map(|k| m.minima[k]);
        if let Some(end) = m.ends.iter().find(|e| low.is_none() || low.is_some_and(|l| e.1 < l.gap - 1e-9)) {
            return Err(GeometryError::ContactAtProfileEnd { side: s.name(), y, which: end.2, u: end.0 });
        }
        let Some(mn) = low else {
            return Err(GeometryError::NoOverlap { side: s.name(), y });
        };
        let clearance =
            m.minima.iter().filter(|o| (o.u - mn.u).abs() > 1e-9).map(|o| o.gap - mn.gap).min_by(|a, b| a.total_cmp(b));
        self.contact_at(s, y, phi, mn.u, clearance)
    }

    /// The next-lowest local minimum of a side (a second possible contact)
    /// as a contact, its `clearance` the vertical gap above the lowest.
    fn second_contact(&self, s: Side, y: f64, phi: f64, m: &SideMinima) -> Option<WheelContact> {
        let lowest = m.minima[m.lowest()?];
        let second =
            m.minima.iter().filter(|o| (o.u - lowest.u).abs() > 1e-9).min_by(|a, b| a.gap.total_cmp(&b.gap))?;
        self.contact_at(s, y, phi, second.u, Some(second.gap - lowest.gap)).ok()
    }

    /// The contact data of wheel point `u` at `(y, phi)`.
    fn contact_at(
        &self,
        s: Side,
        y: f64,
        phi: f64,
        u: f64,
        clearance: Option<f64>,
    ) -> Result<WheelContact, GeometryError> {
        let i = s.index();
        let sg = s.sign();
        let (c, sn) = (phi.cos(), phi.sin());
        let [w, w1, w2] = self.wheels[i].shape.eval(u).ok_or(GeometryError::NoOverlap { side: s.name(), y })?;
        let p = sg * (self.placement.wheel_origin[i] + u);
        let q = self.nominal_radius[i] + w;
        let yy = y + p * c - q * sn;
        let v = sg * yy - self.placement.rail_origin[i];
        let [zr, zr1, zr2] = self.rails[i].shape.eval(v).ok_or(GeometryError::NoOverlap { side: s.name(), y })?;
        let radius = |slope: f64, curv: f64| (1.0 + slope * slope).powf(1.5) / curv;
        Ok(WheelContact {
            wheel_u: u,
            wheel_z: w,
            rail_v: v,
            rail_z: zr - self.placement.rail_top[i],
            track_y: yy,
            rolling_radius: q,
            contact_angle: (-zr1).atan(),
            wheel_angle: (-w1).atan(),
            wheel_radius: -radius(w1, w2),
            rail_radius: radius(zr1, zr2),
            clearance,
        })
    }

    fn state(&self, y: f64, phi0: f64) -> Result<(ContactState, [SideMinima; 2]), GeometryError> {
        let (phi, sides) = match self.solve_inner(y, phi0) {
            // A minimum the scan missed at some roll makes the computed
            // h(phi) jump; a finer scan resolves it (rare: found only where
            // minima are born or die close to the contact).
            Err(GeometryError::NoRoll { .. }) if self.options.scan_step > 0.05 => {
                let mut fine = self.clone();
                fine.options.scan_step /= 4.0;
                fine.options.refine_band *= 4.0;
                return fine.state(y, phi0);
            }
            r => r?,
        };
        let left = self.contact(Side::Left, y, phi, &sides[0])?;
        let right = self.contact(Side::Right, y, phi, &sides[1])?;
        let second =
            [self.second_contact(Side::Left, y, phi, &sides[0]), self.second_contact(Side::Right, y, phi, &sides[1])];
        // The wheelset lowered onto the rails: with the roll solved both
        // gaps are equal; with the roll held, the first wheel to touch.
        let low = |m: &SideMinima| m.lowest().map_or(f64::NAN, |k| m.minima[k].gap);
        let axle_z = low(&sides[0]).min(low(&sides[1]));
        Ok((ContactState { y, roll: phi, axle_z, left, right, second }, sides))
    }

    /// The contact state at lateral shift `y` (mm).
    pub fn solve(&self, y: f64) -> Result<ContactState, GeometryError> {
        if !y.is_finite() {
            return Err(GeometryError::BadShifts(format!("y = {y}")));
        }
        self.state(y, 0.0).map(|s| s.0)
    }

    /// The contact states at the given increasing shifts (mm), with the
    /// contact-point jumps between them located and reported.
    pub fn sweep(&self, ys: &[f64]) -> Result<ContactSweep, GeometryError> {
        if ys.len() < 2 || ys.iter().any(|y| !y.is_finite()) || ys.windows(2).any(|w| w[1] <= w[0]) {
            return Err(GeometryError::BadShifts(format!("{} values", ys.len())));
        }
        self.sweep_monotone(ys, false).map(|(sw, _)| sw)
    }

    /// The states from `y = 0` outwards to `+-reach` (mm) in steps of `step`
    /// on each side, stopping on each side at the first shift that fails
    /// (the flange climbing off the profiles, a profile end): the sweep in
    /// increasing `y` over what could be computed, and the reason each side
    /// stopped (`[negative side, positive side]`, `None` if it reached
    /// `reach`).
    pub fn sweep_outward(
        &self,
        reach: f64,
        step: f64,
    ) -> Result<(ContactSweep, [Option<GeometryError>; 2]), GeometryError> {
        if !(reach.is_finite() && step.is_finite() && step > 0.0 && reach >= step && reach / step <= 1e6) {
            return Err(GeometryError::BadShifts(format!("reach {reach} mm in steps of {step} mm")));
        }
        let n = (reach / step).round() as usize;
        let side = |dir: f64| -> Vec<f64> { (0..=n).map(|k| dir * (k as f64 * step).min(reach)).collect() };
        let (neg, why_neg) = self.sweep_monotone(&side(-1.0), true)?;
        let (pos, why_pos) = self.sweep_monotone(&side(1.0), true)?;
        let mut states: Vec<ContactState> = neg.states.into_iter().rev().collect();
        states.pop();
        states.extend(pos.states);
        let mut jumps = neg.jumps;
        jumps.extend(pos.jumps);
        jumps.sort_by(|a, b| a.y.total_cmp(&b.y));
        Ok((ContactSweep { states, jumps }, [why_neg, why_pos]))
    }

    /// `sweep` over monotone shifts (increasing or decreasing); `tolerant`:
    /// stop at the first shift that fails and return its error beside the
    /// states before it (an error at the first shift is returned as such).
    fn sweep_monotone(
        &self,
        ys: &[f64],
        tolerant: bool,
    ) -> Result<(ContactSweep, Option<GeometryError>), GeometryError> {
        let mut states: Vec<ContactState> = Vec::with_capacity(ys.len());
        let mut jumps = Vec::new();
        let mut guess = 0.0;
        let mut stopped = None;
        for &y in ys {
            let (st, sides) = match self.state(y, guess) {
                Ok(r) => r,
                Err(e) if tolerant && !states.is_empty() => {
                    stopped = Some(e);
                    break;
                }
                Err(e) => return Err(e),
            };
            if let Some(pst) = states.last() {
                for s in Side::BOTH {
                    let (b0, b1) = sides[s.index()].basin_of(st.side(s).wheel_u);
                    let up = pst.side(s).wheel_u;
                    let moved = (st.side(s).wheel_u - up).abs() > JUMP_SUSPECT;
                    if moved || !(up > b0 && up < b1) {
                        let (a, b) = if pst.y < st.y { (pst.clone(), st.clone()) } else { (st.clone(), pst.clone()) };
                        match self.locate_jump(s, a, b) {
                            Ok(Some(j)) => jumps.push(j),
                            Ok(None) => {}
                            Err(e) if tolerant => {
                                stopped = Some(e);
                                break;
                            }
                            Err(e) => return Err(e),
                        }
                    }
                }
                if stopped.is_some() {
                    break;
                }
                guess = 2.0 * st.roll - pst.roll;
            } else {
                guess = st.roll;
            }
            states.push(st);
        }
        jumps.sort_by(|a, b| a.y.total_cmp(&b.y));
        Ok((ContactSweep { states, jumps }, stopped))
    }

    /// Bisection in `y` on the change of the contact point `u` between two
    /// states: the half holding most of the change is kept. A jump keeps its
    /// whole change in one half down to a 1e-9 mm interval; a fast but
    /// continuous motion splits between the halves at every level, and after
    /// five such splits the search stops (`None`).
    fn locate_jump(
        &self,
        s: Side,
        mut a: ContactState,
        mut b: ContactState,
    ) -> Result<Option<ContactJump>, GeometryError> {
        let u = |st: &ContactState| st.side(s).wheel_u;
        // A jump keeps its whole change in one half; a fast continuous
        // motion splits it. A few split levels are followed into the larger
        // half (a jump next to a fast motion of the contact, the flange root
        // running up to the flank, shows up after one or two), then the
        // change counts as continuous.
        let mut splits = 0;
        for _ in 0..80 {
            if b.y - a.y <= 1e-9 {
                break;
            }
            let total = (u(&b) - u(&a)).abs();
            let ym = 0.5 * (a.y + b.y);
            let (m, _) = self.state(ym, 0.5 * (a.roll + b.roll))?;
            let (left, right) = ((u(&m) - u(&a)).abs(), (u(&b) - u(&m)).abs());
            if left.max(right) < 0.75 * total {
                splits += 1;
                if splits > 4 || total < JUMP_MIN {
                    return Ok(None);
                }
            }
            if left > right {
                b = m;
            } else {
                a = m;
            }
        }
        if (u(&b) - u(&a)).abs() < JUMP_MIN {
            return Ok(None);
        }
        Ok(Some(ContactJump { side: s, y: 0.5 * (a.y + b.y), before: a, after: b }))
    }
}

/// The buffers of a scan's coarse pass (points, wheel profile, gaps), kept
/// between scans: a sweep makes thousands, and nothing in a scan starts
/// another.
type ScanBuffers = (Vec<f64>, Vec<Option<[f64; 3]>>, Vec<Option<[f64; 4]>>);
thread_local! {
    static SCAN_BUFFERS: std::cell::RefCell<ScanBuffers> =
        const { std::cell::RefCell::new((Vec::new(), Vec::new(), Vec::new())) };
}

/// A contact point moving more than this (mm on the wheel) between two
/// shifts of a sweep is checked for a jump.
const JUMP_SUSPECT: f64 = 0.25;
/// A change of the contact point that survives bisection to a 1e-9 mm shift
/// interval and is larger than this (mm) is a jump.
const JUMP_MIN: f64 = 1e-3;

/// The smallest value of the cubic Hermite interpolant of the gap on
/// `[a, b]` (values and slopes at the ends), sampled at 9 points: a cheap
/// estimate of how low the gap gets inside a scan interval.
fn hermite_min(a: (f64, [f64; 4]), b: (f64, [f64; 4])) -> f64 {
    let h = b.0 - a.0;
    let (ga, gb, ma, mb) = (a.1[0], b.1[0], h * a.1[1], h * b.1[1]);
    (1..10)
        .map(|k| {
            let t = k as f64 / 10.0;
            let (t2, t3) = (t * t, t * t * t);
            (2.0 * t3 - 3.0 * t2 + 1.0) * ga + (t3 - 2.0 * t2 + t) * ma + (-2.0 * t3 + 3.0 * t2) * gb + (t3 - t2) * mb
        })
        .fold(ga.min(gb), f64::min)
}

/// A lower bound of the cubic Hermite interpolant of [`hermite_min`] on all
/// of `[a, b]`, in a few operations: with `t` in `[0, 1]` the value weights
/// `(2t^3 - 3t^2 + 1, 3t^2 - 2t^3)` are non-negative and sum to 1, and the
/// slope weights are `t (1 - t)^2` in `[0, 4/27]` and `t^2 (t - 1)` in
/// `[-4/27, 0]`, so the interpolant is at least
/// `min(g_a, g_b) - 4/27 (max(0, -h g'_a) + max(0, h g'_b))`.
fn hermite_floor(a: (f64, [f64; 4]), b: (f64, [f64; 4])) -> f64 {
    let h = b.0 - a.0;
    a.1[0].min(b.1[0]) - 4.0 / 27.0 * ((-h * a.1[1]).max(0.0) + (h * b.1[1]).max(0.0))
}

fn check_kinds(wheels: [&Profile; 2], rails: [&Profile; 2]) -> Result<(), GeometryError> {
    for (p, k) in wheels.iter().map(|p| (p, ProfileKind::Wheel)).chain(rails.iter().map(|p| (p, ProfileKind::Rail))) {
        if p.kind != k {
            return Err(GeometryError::Setup(format!(
                "'{}' is a {} profile but is used as a {}",
                p.name,
                p.kind.name(),
                k.name()
            )));
        }
    }
    Ok(())
}

fn end_name(w: &Profile, u: f64) -> &'static str {
    let (lo, hi) = w.shape.domain();
    if (u - lo).abs() < 1e-9 || (u - hi).abs() < 1e-9 {
        "wheel"
    } else {
        "rail"
    }
}

/// Top of rail `[u, z]`: the highest point of the fitted surface (exact for
/// a circle; for a spline the smallest point refined by Newton on `z' = 0`).
fn top_of_rail(r: &Profile) -> [f64; 2] {
    if let Shape::Circle { uc, zc, radius, lower: false, domain } = r.shape {
        if uc >= domain.0 && uc <= domain.1 {
            return [uc, zc - radius];
        }
    }
    let t = r.top();
    let mut u = t[0];
    for _ in 0..50 {
        let Some([_, z1, z2]) = r.shape.eval(u) else {
            return t;
        };
        if z2 <= 0.0 {
            return t;
        }
        let du = z1 / z2;
        u -= du;
        if du.abs() < 1e-13 {
            break;
        }
    }
    match r.shape.eval(u) {
        Some([z, _, _]) if z <= t[1] => [u, z],
        _ => t,
    }
}

/// `u` of the gauge point: the first point `depth` below the top on the
/// track-centre side (`u < u_top`), from the profile points (which keep the
/// steep gauge face) by linear interpolation; exact for a circle.
fn gauge_point(r: &Profile, top: [f64; 2], depth: f64) -> Option<f64> {
    let target = top[1] + depth;
    if let Shape::Circle { uc, zc, radius, lower: false, domain } = r.shape {
        let dz = zc - target;
        let d = (radius * radius - dz * dz).sqrt();
        let u = uc - d;
        return (u >= domain.0 && dz > 0.0).then_some(u);
    }
    let k0 = r.points.iter().position(|p| p[0] >= top[0])?;
    (1..=k0).rev().find_map(|k| {
        let (a, b) = (r.points[k - 1], r.points[k]);
        (a[1] >= target && b[1] < target).then(|| a[0] + (target - a[1]) / (b[1] - a[1]) * (b[0] - a[0]))
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::profile::read::{builtin, ProfileOptions};

    #[test]
    fn placement_of_the_manchester_pair() {
        let o = ProfileOptions::default();
        let w = builtin("s1002", &o).unwrap().unwrap();
        let r = builtin("uic60", &o).unwrap().unwrap();
        let g = ContactGeometry::symmetric(&w, &r, &TrackGeometry::default(), &WheelsetGeometry::default()).unwrap();
        let pl = g.placement();
        // CONTACT's MBench script: gauge point of this file at y = -43.031 mm
        // (printed to 3 decimals), flange back -70 at 1360/2.
        let ug = pl.gauge_point_u.unwrap();
        assert!((ug[1] + 43.031).abs() < 6e-4, "{ug:?}");
        assert!((pl.wheel_origin[1] - 750.0).abs() < 1e-12);
        // The file is already canted 1:40: no rotation, top at the file's highest point.
        assert!((pl.rail_top[1] - 6.0323487e-5).abs() < 1e-4, "{:?}", pl.rail_top);
        // Wrong kinds are refused.
        assert!(ContactGeometry::symmetric(&r, &w, &TrackGeometry::default(), &WheelsetGeometry::default()).is_err());
    }

    #[test]
    fn a_canted_rail_file_recanted_to_1_in_20() {
        // The built-in UIC60 is canted 1:40 in its file; Indian broad gauge
        // lays rails at 1:20. The extra 0.025 rad turns the near-vertical
        // ends past the vertical: they are cut (noted), the head is kept,
        // and the rotation is exact on what is kept.
        let o = ProfileOptions::default();
        let w = builtin("s1002", &o).unwrap().unwrap();
        let r = builtin("uic60", &o).unwrap().unwrap();
        let turn = (1.0f64 / 20.0).atan() - r.cant;
        let rr = r.rotated(turn).unwrap();
        assert!((rr.cant - (1.0f64 / 20.0).atan()).abs() < 1e-15);
        assert!(rr.notes.iter().any(|n| n.contains("fold back")), "{:?}", rr.notes);
        assert!(rr.points.len() > r.points.len() / 2);
        let top = r.top();
        let (sn, cs) = turn.sin_cos();
        let want = [top[0] * cs + top[1] * sn, -top[0] * sn + top[1] * cs];
        assert!(rr.points.iter().any(|p| (p[0] - want[0]).abs() < 1e-12 && (p[1] - want[1]).abs() < 1e-12));
        let track = TrackGeometry { inclination: (1.0f64 / 20.0).atan(), ..TrackGeometry::default() };
        let g = ContactGeometry::symmetric(&w, &r, &track, &WheelsetGeometry::default()).unwrap();
        let ys: Vec<f64> = (0..=200).map(|k| -10.0 + 0.1 * k as f64).collect();
        let sw = g.sweep(&ys).unwrap();
        assert_eq!(sw.states.len(), ys.len());
        // A symmetric pair: Delta r is odd at every shift.
        for (k, st) in sw.states.iter().enumerate() {
            let mirror = &sw.states[ys.len() - 1 - k];
            assert!((st.delta_r() + mirror.delta_r()).abs() < 1e-6, "y {}", ys[k]);
        }
    }

    #[test]
    fn a_wheel_away_from_the_rail_is_an_error() {
        let o = ProfileOptions::default();
        let w = builtin("s1002", &o).unwrap().unwrap();
        let r = builtin("uic60", &o).unwrap().unwrap();
        let ws = WheelsetGeometry { back_to_back: 1000.0, ..WheelsetGeometry::default() };
        let g = ContactGeometry::symmetric(&w, &r, &TrackGeometry::default(), &ws).unwrap();
        let e = g.solve(0.0).unwrap_err().to_string();
        assert!(e.contains("nowhere above") || e.contains("end of the"), "{e}");
    }

    #[test]
    fn errors_at_profile_ends() {
        // A wheel profile cut to its tread (|u| <= 15 mm, no flange): shifted
        // 10 mm the gap still falls where the wheel profile stops, which is
        // reported, not taken as a contact at the cut.
        let o = ProfileOptions::default();
        let full = builtin("s1002", &o).unwrap().unwrap();
        let text: String =
            full.points.iter().filter(|p| p[0].abs() <= 15.0).map(|p| format!("{} {}\n", p[0], p[1])).collect();
        let w = crate::profile::read::parse_text(&text, "tread.txt", ProfileKind::Wheel, &o).unwrap();
        let r = builtin("uic60", &o).unwrap().unwrap();
        let g = ContactGeometry::symmetric(&w, &r, &TrackGeometry::default(), &WheelsetGeometry::default()).unwrap();
        assert!(g.solve(0.0).is_ok());
        let e = g.solve(10.0).unwrap_err().to_string();
        assert!(e.contains("end of the wheel profile") && e.contains("extend them"), "{e}");
    }

    /// Sums over the 2,001-shift sweep of the shipped pair, for
    /// `sweep_of_the_shipped_pair_is_pinned`: `[sum uL, sum uR, sum t uL,
    /// sum t uR, sum vL + vR, sum t 1000 roll, sum t Delta r, sum u of the
    /// second contacts]` (mm and mrad; `t = k/2000` weights the k-th shift so
    /// that two changes cannot cancel and the odd roll and Delta r do not sum
    /// to zero) and the number of second contacts.
    fn sweep_sums(sw: &ContactSweep) -> ([f64; 8], usize) {
        let mut s = [0.0; 8];
        let mut n2 = 0;
        for (k, st) in sw.states.iter().enumerate() {
            let t = k as f64 / 2000.0;
            s[0] += st.left.wheel_u;
            s[1] += st.right.wheel_u;
            s[2] += t * st.left.wheel_u;
            s[3] += t * st.right.wheel_u;
            s[4] += st.left.rail_v + st.right.rail_v;
            s[5] += t * 1000.0 * st.roll;
            s[6] += t * st.delta_r();
            for c in st.second.iter().flatten() {
                s[7] += c.wheel_u;
                n2 += 1;
            }
        }
        (s, n2)
    }

    #[test]
    fn sweep_of_the_shipped_pair_is_pinned() {
        // Values computed by this search before the issue-21 speed-ups of the
        // scan and the spline evaluation (commit e7bcf20), which must find the
        // same minima: every state enters the sums (a contact point moving by
        // more than about 1e-8 mm at any shift changes them by more than their
        // tolerance, 1e-8 mm, which is 2,001 states' round-off with margin);
        // the six jumps to 2e-9 mm in y (the bisection's 1e-9 mm interval) and
        // their contact points to 1e-9 mm, a few states to 1e-9 mm / 1e-12 rad.
        let o = ProfileOptions::default();
        let w = builtin("s1002", &o).unwrap().unwrap();
        let r = builtin("uic60", &o).unwrap().unwrap();
        let g = ContactGeometry::symmetric(&w, &r, &TrackGeometry::default(), &WheelsetGeometry::default()).unwrap();
        let ys: Vec<f64> = (0..=2000).map(|k| -12.0 + 24.0 * k as f64 / 2000.0).collect();
        let sw = g.sweep(&ys).unwrap();
        let (sums, n2) = sweep_sums(&sw);
        let want = [
            -13554.817686238364,
            -13554.817686238546,
            7320.403225773351,
            -20875.22091201185,
            -69118.32475688547,
            -3764.320127643112,
            8427.329286133803,
            -5880.298043216828,
        ];
        assert_eq!(n2, 348);
        for (i, (got, want)) in sums.iter().zip(want).enumerate() {
            assert!((got - want).abs() < 1e-8, "sum {i}: {got:.12} against {want:.12}");
        }
        let jumps = [
            (Side::Left, -6.2504117378, -38.397845728345, -35.223967917233),
            (Side::Left, -4.847049218774, -28.339723700912, -17.862265633001),
            (Side::Left, -0.207973411202, -8.039442486657, 2.177191570374),
            (Side::Right, 0.207973411202, 2.177191570374, -8.039442486657),
            (Side::Right, 4.847049218774, -17.862265633001, -28.339723700912),
            (Side::Right, 6.250411732793, -35.223967492272, -38.397845626212),
        ];
        assert_eq!(sw.jumps.len(), jumps.len());
        for (j, (side, y, u0, u1)) in sw.jumps.iter().zip(jumps) {
            let (b, a) = (j.before.side(side).wheel_u, j.after.side(side).wheel_u);
            assert!(j.side == side && (j.y - y).abs() < 2e-9, "jump at {} ({:?}), pinned {y}", j.y, j.side);
            assert!((b - u0).abs() < 1e-9 && (a - u1).abs() < 1e-9, "jump at {y}: u {b:.12} -> {a:.12}");
        }
        // (index, roll rad, uL, uR, Delta r mm)
        let states = [
            (0, 1.31466743407014e-2, -46.121991633526, 24.095441521888, -24.896803475956),
            (500, 6.513768172496695e-4, -31.246477782731, 14.410865612429, -4.680275729869),
            (990, 3.93647917843411e-6, 2.667056271931, 3.760803385292, -0.026689144943),
            (1000, 0.0, 3.248389546775, 3.248389546775, 0.0),
            (1017, -6.712972705612575e-6, 4.089237952613, 2.200841335421, 0.046449422051),
            (1400, -3.295082118085919e-4, 12.903578473461, -17.694918778509, 1.516028708758),
            (1530, -2.552129871439045e-3, 16.025409518727, -39.393166943963, 14.92009124873),
            (2000, -1.314667434070164e-2, 24.095441521888, -46.121991633526, 24.896803475956),
        ];
        for (k, roll, ul, ur, dr) in states {
            let st = &sw.states[k];
            assert!((st.roll - roll).abs() < 1e-12, "state {k}: roll {:e}", st.roll);
            assert!((st.left.wheel_u - ul).abs() < 1e-9 && (st.right.wheel_u - ur).abs() < 1e-9, "state {k}");
            assert!((st.delta_r() - dr).abs() < 1e-9, "state {k}: Delta r {}", st.delta_r());
        }
    }
}
