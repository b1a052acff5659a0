//! Contact tables for the nonlinear dynamics: the rigid contact geometry of
//! one wheelset on its track, precomputed against the lateral shift `y` of
//! the wheelset relative to the track, with the Hertz ellipse per unit load
//! and Kalker's coefficients of every contact, in SI units (m, rad).
//!
//! # What is tabulated
//!
//! At each shift (a uniform grid of [`TableOptions::step_mm`] over the
//! reach, plus the two states of every contact-point jump, 1e-12 m apart)
//! the wheelset's roll and axle height (the rigid contact with the roll
//! solved, [`super::geometry`]) and, for each wheel, up to two possible
//! contacts ([`TableContact`]): the contact (the lowest local minimum of the
//! gap) and the next-lowest minimum when its vertical clearance is below
//! [`TableOptions::second_within_mm`] (the flange root approaching the
//! gauge corner, or the tread while the flange touches). Two-point contact
//! is two contacts, never averaged: the force law loads each by its own
//! elastic approach (rail-core `analysis::wheelrail::normal`).
//!
//! Per contact: the positions on wheel and rail and in the track frame,
//! rolling radius, contact angle, the principal relative curvatures
//! `A = 1/(2 r)` (rolling) and `B = (k_w + k_r)/2` (lateral, the transverse
//! curvatures of wheel and rail profiles, convex positive), the Hertz
//! semi-axes and approach at 1 N (`a = a1 N^(1/3)`, `b = b1 N^(1/3)`,
//! `delta = delta1 N^(2/3)`, [`crate::contact::hertz_from_curvatures`]) and
//! Kalker's `C11, C22, C23` for that ellipse ([`crate::contact`]). A
//! conformal or hollow contact (`B <= A / CURVATURE_RATIO_LIMIT`) has no
//! Hertz ellipse and takes `B = A / CURVATURE_RATIO_LIMIT`; an ellipse beyond
//! Kalker's table (`a/b` outside 0.1..10, e.g. a flange root on the gauge
//! corner) takes the coefficients at the table's end. The table counts and
//! notes such samples (Hertz and Kalker's linear theory are approximations
//! there; CONTACT's non-Hertzian solution is the reference).
//!
//! # Interpolation
//!
//! Linear in `y` between samples, every quantity. A jump is two samples
//! 1e-12 m apart, so it stays a step: inside a jump interval the nearer
//! sample is returned whole, never a blend of tread and flange. A second
//! contact is interpolated only when both samples have it on the same branch
//! (wheel points within 1 mm). Where it is on one sample only (a minimum of
//! the gap born or merging with a maximum inside the cell: a tread minimum
//! of S1002/UIC60 near the centre vanishes so, 24 um above the contact and
//! inside the Hertz approach) or changes branch, it fades: the sample's
//! contact is taken with [`TableContact::share`] falling linearly to 0
//! across the cell (to 0 at its middle, and the other branch's rising from
//! there, for a change of branch), so that the force law, which scales
//! that contact's Hertz load by its share, stays continuous. Next to a
//! contact-point jump the cell is made at least one grid step wide (the grid
//! sample nearer the jump than a step is dropped), so that the fade's width
//! does not depend on where the jump falls in the grid. Without it the
//! multi-Hertz model's load steps by the vanishing contact's (2 kN per
//! wheel on the coach near the centre) and Newton's method in the curving
//! equilibrium stalls at the step. This is a regularisation over one cell
//! (0.02 mm by default), not contact mechanics: the two patches have
//! merged into one non-elliptic patch there, for which the reference is a
//! non-Hertzian solution (CONTACT; Kik & Piotrowski's method). The
//! lookup is O(1) (a uniform index over the grid). The interpolation error
//! is that of linear interpolation, `h^2 |f''| / 8` on a smooth branch: the
//! test `the_contact_table_interpolates_within_its_stated_error` bounds it
//! against the direct contact search at the midpoints (section
//! "Contact tables" of docs/contact-geometry.md gives the figures).

use super::geometry::{ContactGeometry, ContactState, GeometryError, WheelContact};
use crate::contact::{hertz_from_curvatures, kalker_coefficients, ContactError};

/// A lateral curvature sum `B` below `A / CURVATURE_RATIO_LIMIT` is raised
/// to it (module docs); at that ratio the Hertz ellipse has `a/b` of about
/// 9.4, inside Kalker's table (0.1 .. 10).
pub const CURVATURE_RATIO_LIMIT: f64 = 28.0;

/// Elastic constants of wheel and rail (the same steel for both).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Material {
    /// Young's modulus [Pa].
    pub youngs_modulus_pa: f64,
    /// Poisson's ratio [-].
    pub poisson: f64,
}

impl Default for Material {
    /// E = 210 GPa, nu = 0.3 (EN 1993-1-1 section 3.2.6, the values of
    /// docs/theory-contact.md).
    fn default() -> Self {
        Material { youngs_modulus_pa: 2.1e11, poisson: 0.3 }
    }
}

impl Material {
    /// Shear modulus `G = E / (2 (1 + nu))` [Pa].
    pub fn shear_modulus_pa(&self) -> f64 {
        self.youngs_modulus_pa / (2.0 * (1.0 + self.poisson))
    }
}

/// How a table is built.
#[derive(Clone, Debug, PartialEq)]
pub struct TableOptions {
    /// Largest lateral shift either side, mm (the sweep stops earlier on a
    /// side where the contact leaves the profiles).
    pub reach_mm: f64,
    /// Grid step, mm.
    pub step_mm: f64,
    /// A second local minimum of the gap within this vertical clearance of
    /// the contact (mm) is kept as a second possible contact.
    pub second_within_mm: f64,
    /// Elastic constants for the Hertz ellipses.
    pub material: Material,
}

impl Default for TableOptions {
    /// +-12 mm in 0.02 mm steps; second contacts within 1 mm; steel.
    fn default() -> Self {
        TableOptions { reach_mm: 12.0, step_mm: 0.02, second_within_mm: 1.0, material: Material::default() }
    }
}

/// One possible contact of one wheel (SI units; frames of
/// [`super::geometry`]: track `Y` right, `Z` down from the plane of the
/// tops of rail).
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct TableContact {
    /// Contact point on the wheel profile, `u` [m] (side-local, field side +).
    pub wheel_u_m: f64,
    /// Contact point on the rail profile, `v` [m] (inclined, side-local).
    pub rail_v_m: f64,
    /// Lateral track coordinate of the contact point `Y` [m].
    pub track_y_m: f64,
    /// Depth of the contact point below the plane of the tops of rail `Z` [m].
    pub track_z_m: f64,
    /// Rolling radius [m] (distance from the axle axis).
    pub rolling_radius_m: f64,
    /// Contact angle to the track plane [rad] (positive: the rail pushes
    /// the wheel towards the track centre).
    pub contact_angle_rad: f64,
    /// Transverse curvature of the wheel profile [1/m], convex positive.
    pub wheel_curvature_1_m: f64,
    /// Transverse curvature of the rail profile [1/m], convex positive.
    pub rail_curvature_1_m: f64,
    /// Vertical clearance above the wheel's contact [m] (0 for the contact
    /// itself, > 0 for a second possible contact).
    pub gap_m: f64,
    /// Hertz semi-axis in the rolling direction at 1 N, `a1` [m N^(-1/3)].
    pub a1: f64,
    /// Hertz semi-axis in the lateral direction at 1 N, `b1` [m N^(-1/3)].
    pub b1: f64,
    /// Hertz approach at 1 N, `delta1` [m N^(-2/3)]: `delta = delta1 N^(2/3)`.
    pub approach1: f64,
    /// Kalker's `C11`, `C22`, `C23` for `a/b` and nu (Table E.3).
    pub kalker: [f64; 3],
    /// Share of its Hertz load this contact carries [-]: 1 at every
    /// sample, below 1 only where a lookup fades a second contact across a
    /// cell in which it appears, vanishes or changes branch (module docs).
    #[serde(default = "full_share")]
    pub share: f64,
}

fn full_share() -> f64 {
    1.0
}

impl TableContact {
    /// Semi-axes `(a, b)` [m] at normal load `n` [N].
    pub fn semi_axes(&self, n: f64) -> (f64, f64) {
        let c = n.max(0.0).cbrt();
        (self.a1 * c, self.b1 * c)
    }

    /// Two samples' contacts are on the same branch of the profile (wheel
    /// points within 1 mm), so [`WheelsetTable::at`] interpolates between
    /// them rather than fading one out and the other in.
    fn same_branch(&self, o: &TableContact) -> bool {
        (self.wheel_u_m - o.wheel_u_m).abs() < 1e-3
    }

    fn faded(mut self, share: f64) -> TableContact {
        self.share *= share;
        self
    }

    fn lerp(&self, o: &TableContact, t: f64) -> TableContact {
        let l = |p: f64, q: f64| p + t * (q - p);
        TableContact {
            wheel_u_m: l(self.wheel_u_m, o.wheel_u_m),
            rail_v_m: l(self.rail_v_m, o.rail_v_m),
            track_y_m: l(self.track_y_m, o.track_y_m),
            track_z_m: l(self.track_z_m, o.track_z_m),
            rolling_radius_m: l(self.rolling_radius_m, o.rolling_radius_m),
            contact_angle_rad: l(self.contact_angle_rad, o.contact_angle_rad),
            wheel_curvature_1_m: l(self.wheel_curvature_1_m, o.wheel_curvature_1_m),
            rail_curvature_1_m: l(self.rail_curvature_1_m, o.rail_curvature_1_m),
            gap_m: l(self.gap_m, o.gap_m),
            a1: l(self.a1, o.a1),
            b1: l(self.b1, o.b1),
            approach1: l(self.approach1, o.approach1),
            kalker: [l(self.kalker[0], o.kalker[0]), l(self.kalker[1], o.kalker[1]), l(self.kalker[2], o.kalker[2])],
            share: l(self.share, o.share),
        }
    }
}

/// The table at one shift: the wheelset's position and the possible
/// contacts of each wheel, `[left, right]`, the contact first.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct TableState {
    /// Lateral shift relative to the track [m].
    pub y_m: f64,
    /// Roll [rad] (right side down positive) of the rigid contact.
    pub roll_rad: f64,
    /// `d roll / dy` [rad/m] on this segment (for the roll rate `roll' dy/dt`).
    pub roll_slope_rad_m: f64,
    /// Axle-centre height `Z` [m] (down, about `-r0`).
    pub axle_z_m: f64,
    /// `d axle_z / dy` [-] on this segment.
    pub axle_z_slope: f64,
    /// `[left, right]` wheel: `[contact, second possible contact]`.
    pub contacts: [[Option<TableContact>; 2]; 2],
}

/// A contact table (module docs).
#[derive(Clone, Debug, PartialEq)]
pub struct WheelsetTable {
    y: Vec<f64>,
    states: Vec<TableState>,
    /// Grid origin and inverse step of the uniform index [m, 1/m].
    grid: (f64, f64),
    /// The grid step [m] (exactly, for the export).
    step_m: f64,
    /// `index[k]`: the last sample with `y <= y0 + k h`.
    index: Vec<u32>,
    /// Nominal rolling radii `[left, right]` [m].
    pub nominal_radius_m: [f64; 2],
    /// Half the distance between the nominal rolling circles [m].
    pub half_spacing_m: f64,
    /// Elastic constants used.
    pub material: Material,
    /// Where the table came from (profiles, track, wheelset, options).
    pub source: String,
    /// Remarks (clamped curvature ratios, a side stopped short of the reach).
    pub notes: Vec<String>,
    /// The contact-point jumps, `(side index, y [m])`.
    pub jumps: Vec<(usize, f64)>,
}

/// Everything a [`WheelsetTable`] holds, in SI units, for use outside
/// rail (the scipy peer of `benches/nonlinear_peer.py` reads it as JSON):
/// the states in increasing `y` (a jump's two sides 1e-13 m or more apart)
/// and the grid step of the uniform index. [`WheelsetTable::at`]'s lookup
/// (module docs, "Interpolation") on these states is the whole table.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct TableExport {
    /// Grid step of the sweep [m].
    pub step_m: f64,
    /// Nominal rolling radii `[left, right]` [m].
    pub nominal_radius_m: [f64; 2],
    /// Half the distance between the nominal rolling circles [m].
    pub half_spacing_m: f64,
    /// Elastic constants of the Hertz ellipses.
    pub material: Material,
    /// Where the table came from.
    pub source: String,
    /// The table's remarks.
    pub notes: Vec<String>,
    /// The contact-point jumps, `(side index, y [m])`.
    pub jumps: Vec<(usize, f64)>,
    /// The tabulated states.
    pub states: Vec<TableState>,
}

/// Why a table could not be built.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum TableError {
    /// The contact geometry failed at the centre.
    #[error(transparent)]
    Geometry(#[from] GeometryError),
    /// Options out of range.
    #[error("contact table: {0}")]
    Options(String),
    /// A Hertz or Kalker evaluation failed.
    #[error("contact table at y = {y_mm:.3} mm: {source}")]
    Contact {
        /// Shift, mm.
        y_mm: f64,
        /// The failure.
        source: ContactError,
    },
}

impl WheelsetTable {
    /// Sweeps the geometry from the centre outwards (module docs) and
    /// tabulates it; `source` describes the pair for the record.
    pub fn build(g: &ContactGeometry, opts: &TableOptions, source: impl Into<String>) -> Result<Self, TableError> {
        let ok = |x: f64| x.is_finite() && x > 0.0;
        if !(ok(opts.reach_mm) && ok(opts.step_mm) && opts.step_mm < opts.reach_mm && ok(opts.second_within_mm)) {
            return Err(TableError::Options(format!(
                "reach {} mm, step {} mm, second contacts within {} mm: expected 0 < step < reach and a positive window",
                opts.reach_mm, opts.step_mm, opts.second_within_mm
            )));
        }
        let m = &opts.material;
        if !(ok(m.youngs_modulus_pa) && (0.0..0.5).contains(&m.poisson)) {
            return Err(TableError::Options(format!(
                "E = {} Pa, nu = {}: expected E > 0 and 0 <= nu < 0.5",
                m.youngs_modulus_pa, m.poisson
            )));
        }
        let (sweep, stopped) = g.sweep_outward(opts.reach_mm, opts.step_mm)?;
        let mut notes = Vec::new();
        for (side, why) in ["negative", "positive"].iter().zip(&stopped) {
            if let Some(e) = why {
                notes.push(format!("the {side} side stops short of {} mm: {e}", opts.reach_mm));
            }
        }
        let r0 = g.nominal_radius();
        let mut clamped = 0usize;
        let mut rows = Vec::new();
        let ordered = sweep.ordered_states();
        for st in &ordered {
            rows.push(tabulate(st, opts, &mut clamped)?);
        }
        // Jump pairs 1e-9 mm apart become 1e-12 m apart: keep them distinct
        // and ordered.
        for k in 1..rows.len() {
            if rows[k].y_m <= rows[k - 1].y_m {
                rows[k].y_m = rows[k - 1].y_m + 1e-13;
            }
        }
        let mut rows = widen_fades_at_jumps(rows, opts.step_mm * 1e-3);
        // Slopes per segment (roll rate, vertical velocity); a jump interval
        // takes the slope of the segment before it (the position is continuous).
        let n = rows.len();
        for k in 0..n {
            let (a, b) = if k + 1 < n { (k, k + 1) } else { (k - 1, k) };
            let dy = rows[b].y_m - rows[a].y_m;
            if dy > 1e-10 {
                rows[k].roll_slope_rad_m = (rows[b].roll_rad - rows[a].roll_rad) / dy;
                rows[k].axle_z_slope = (rows[b].axle_z_m - rows[a].axle_z_m) / dy;
            } else if k > 0 {
                rows[k].roll_slope_rad_m = rows[k - 1].roll_slope_rad_m;
                rows[k].axle_z_slope = rows[k - 1].axle_z_slope;
            }
        }
        if clamped > 0 {
            notes.push(format!(
                "{clamped} contact sample(s) outside Hertz/Kalker's range: a conformal or hollow contact (B <= A/\
                 {CURVATURE_RATIO_LIMIT}) takes B = A/{CURVATURE_RATIO_LIMIT}; an ellipse beyond a/b = 0.1..10 takes \
                 Kalker's coefficients at the table's end"
            ));
        }
        let jumps = sweep.jumps.iter().map(|j| (super::geometry::side_index(j.side), j.y * 1e-3)).collect();
        Ok(Self::indexed(TableExport {
            step_m: opts.step_mm * 1e-3,
            nominal_radius_m: [r0[0] * 1e-3, r0[1] * 1e-3],
            half_spacing_m: g.half_contact_spacing() * 1e-3,
            material: opts.material,
            source: source.into(),
            notes,
            jumps,
            states: rows,
        }))
    }

    /// The table of `e` (states ascending, at least two) with the uniform
    /// index of its grid step that makes [`WheelsetTable::at`] O(1).
    fn indexed(e: TableExport) -> Self {
        let (rows, h) = (e.states, e.step_m);
        let y: Vec<f64> = rows.iter().map(|r| r.y_m).collect();
        let n = y.len();
        let y0 = y[0];
        let cells = ((y[n - 1] - y0) / h).ceil() as usize + 1;
        let mut index = Vec::with_capacity(cells + 1);
        let mut k = 0usize;
        for c in 0..=cells {
            let yc = y0 + c as f64 * h;
            while k + 1 < n && y[k + 1] <= yc {
                k += 1;
            }
            index.push(k as u32);
        }
        WheelsetTable {
            y,
            states: rows,
            grid: (y0, 1.0 / h),
            step_m: h,
            index,
            nominal_radius_m: e.nominal_radius_m,
            half_spacing_m: e.half_spacing_m,
            material: e.material,
            source: e.source,
            notes: e.notes,
            jumps: e.jumps,
        }
    }

    /// The table's content for use outside rail ([`TableExport`]).
    pub fn export(&self) -> TableExport {
        TableExport {
            step_m: self.step_m,
            nominal_radius_m: self.nominal_radius_m,
            half_spacing_m: self.half_spacing_m,
            material: self.material,
            source: self.source.clone(),
            notes: self.notes.clone(),
            jumps: self.jumps.clone(),
            states: self.states.clone(),
        }
    }

    /// The table of an export (the same lookups as the table exported).
    pub fn from_export(e: TableExport) -> Result<Self, TableError> {
        let bad = |m: String| Err(TableError::Options(format!("table export: {m}")));
        if !(e.step_m.is_finite() && e.step_m > 0.0) {
            return bad(format!("grid step {} m: expected > 0", e.step_m));
        }
        if e.states.len() < 2 {
            return bad(format!("{} state(s): expected at least two", e.states.len()));
        }
        if let Some(w) = e.states.windows(2).find(|w| !(w[1].y_m > w[0].y_m)) {
            return bad(format!("shifts {} m then {} m: expected increasing, finite shifts", w[0].y_m, w[1].y_m));
        }
        let (lo, hi) = (e.states[0].y_m, e.states[e.states.len() - 1].y_m);
        if !(lo.is_finite() && hi.is_finite()) || (hi - lo) / e.step_m > 1e7 {
            return bad(format!(
                "range {lo} .. {hi} m with step {} m: expected a finite range of at most 1e7 steps",
                e.step_m
            ));
        }
        Ok(Self::indexed(e))
    }

    /// The tabulated states, in increasing `y` (the jumps' two sides included).
    pub fn states(&self) -> &[TableState] {
        &self.states
    }

    /// The lateral range covered [m].
    pub fn range(&self) -> (f64, f64) {
        (self.y[0], self.y[self.y.len() - 1])
    }

    /// The table at shift `y` [m] (module docs); `None` outside the range
    /// (no extrapolation: beyond it the flange may climb).
    pub fn at(&self, y: f64) -> Option<TableState> {
        let (lo, hi) = self.range();
        if !(y >= lo && y <= hi) {
            return None;
        }
        let n = self.y.len();
        let cell = (((y - self.grid.0) * self.grid.1) as usize).min(self.index.len() - 1);
        let mut k = (self.index[cell] as usize).min(n - 2);
        while k + 2 < n && self.y[k + 1] <= y {
            k += 1;
        }
        while k > 0 && self.y[k] > y {
            k -= 1;
        }
        let (a, b) = (&self.states[k], &self.states[k + 1]);
        let dy = b.y_m - a.y_m;
        if dy < 1e-10 {
            // Inside a jump: the nearer side, whole.
            let mut s = if y - a.y_m < b.y_m - y { *a } else { *b };
            s.y_m = y;
            return Some(s);
        }
        let t = ((y - a.y_m) / dy).clamp(0.0, 1.0);
        let l = |p: f64, q: f64| p + t * (q - p);
        let near = if t < 0.5 { a } else { b };
        let mut contacts = near.contacts;
        for (c, (pa, pb)) in contacts.iter_mut().zip(a.contacts.iter().zip(&b.contacts)) {
            if let (Some(p), Some(q)) = (pa[0], pb[0]) {
                c[0] = Some(p.lerp(&q, t));
            }
            c[1] = match (pa[1], pb[1]) {
                (Some(p), Some(q)) if p.same_branch(&q) => Some(p.lerp(&q, t)),
                // A change of branch: the old one out by the middle, the new one in from there.
                (Some(p), Some(q)) => Some(if t < 0.5 { p.faded(1.0 - 2.0 * t) } else { q.faded(2.0 * t - 1.0) }),
                (Some(p), None) => Some(p.faded(1.0 - t)),
                (None, Some(q)) => Some(q.faded(t)),
                (None, None) => None,
            };
        }
        Some(TableState {
            y_m: y,
            roll_rad: l(a.roll_rad, b.roll_rad),
            roll_slope_rad_m: a.roll_slope_rad_m,
            axle_z_m: l(a.axle_z_m, b.axle_z_m),
            axle_z_slope: a.axle_z_slope,
            contacts,
        })
    }

    /// `Delta r = r_R - r_L` [m] of the contacts at `y` [m].
    pub fn delta_r(&self, y: f64) -> Option<f64> {
        let s = self.at(y)?;
        Some(s.contacts[1][0]?.rolling_radius_m - s.contacts[0][0]?.rolling_radius_m)
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.y.len()
    }

    /// `true` if the table has no samples (never, once built).
    pub fn is_empty(&self) -> bool {
        self.y.is_empty()
    }
}

/// `true` when a second contact is on one of the two states only, or on
/// different branches (the cases [`WheelsetTable::at`] fades across a cell).
fn second_contacts_differ(a: &TableState, b: &TableState) -> bool {
    a.contacts.iter().zip(&b.contacts).any(|(p, q)| match (p[1], q[1]) {
        (Some(p), Some(q)) => !p.same_branch(&q),
        (None, None) => false,
        _ => true,
    })
}

/// A second contact that [`WheelsetTable::at`] fades in or out over the
/// cell next to a contact-point jump fades over at least one grid step
/// (`step` [m]): the grid sample nearer the jump than a step is dropped, so
/// that cell spans between one and two steps. Without it the fade's width is
/// wherever the jump falls in the grid: on S1002/UIC60 the flange-root
/// contact that carries 124 kN just after the 6.238 mm jump (the coach's
/// wheelset, 100 km/h) vanished within 1.8 um, a step of 170 kN in the
/// lateral force that the integrator met as a discontinuity.
fn widen_fades_at_jumps(rows: Vec<TableState>, step: f64) -> Vec<TableState> {
    let n = rows.len();
    let is_jump = |k: usize| k + 1 < n && rows[k + 1].y_m - rows[k].y_m < 1e-10;
    let mut keep = vec![true; n];
    for k in (0..n).filter(|&k| is_jump(k)) {
        // After the jump: the pair's second state k + 1 and the next sample.
        let j = k + 2;
        if j + 1 < n
            && !is_jump(j)
            && rows[j].y_m - rows[k + 1].y_m < step * (1.0 - 1e-9)
            && second_contacts_differ(&rows[k + 1], &rows[j])
        {
            keep[j] = false;
        }
        // Before it: the sample before the pair's first state k.
        if k >= 2
            && !is_jump(k - 2)
            && rows[k].y_m - rows[k - 1].y_m < step * (1.0 - 1e-9)
            && second_contacts_differ(&rows[k - 1], &rows[k])
        {
            keep[k - 1] = false;
        }
    }
    rows.into_iter().zip(keep).filter_map(|(r, k)| k.then_some(r)).collect()
}

/// One row of the table from a state of the sweep (mm -> m).
fn tabulate(st: &ContactState, opts: &TableOptions, clamped: &mut usize) -> Result<TableState, TableError> {
    let mm = 1e-3;
    let mut contacts = [[None; 2]; 2];
    for (side, (first, second)) in [(&st.left, &st.second[0]), (&st.right, &st.second[1])].into_iter().enumerate() {
        contacts[side][0] = Some(contact(first, 0.0, st.y, opts, clamped)?);
        if let Some(s) = second {
            let gap = s.clearance.unwrap_or(f64::INFINITY);
            if gap.is_finite() && gap <= opts.second_within_mm {
                contacts[side][1] = Some(contact(s, gap.max(0.0) * mm, st.y, opts, clamped)?);
            }
        }
    }
    Ok(TableState {
        y_m: st.y * mm,
        roll_rad: st.roll,
        roll_slope_rad_m: 0.0,
        axle_z_m: st.axle_z * mm,
        axle_z_slope: 0.0,
        contacts,
    })
}

fn contact(
    c: &WheelContact,
    gap_m: f64,
    y_mm: f64,
    opts: &TableOptions,
    clamped: &mut usize,
) -> Result<TableContact, TableError> {
    let mm = 1e-3;
    let r = c.rolling_radius * mm;
    // Transverse curvatures [1/m] (radii in mm; a straight generator has an
    // infinite radius and zero curvature).
    let kw = if c.wheel_radius.is_finite() { 1.0 / (c.wheel_radius * mm) } else { 0.0 };
    let kr = if c.rail_radius.is_finite() { 1.0 / (c.rail_radius * mm) } else { 0.0 };
    let ca = 0.5 / r;
    let mut cb = 0.5 * (kw + kr);
    let lim = CURVATURE_RATIO_LIMIT;
    // A conformal or hollow contact (B <= 0, or nearly) has no Hertz ellipse:
    // the lateral curvature is raised to A / limit.
    if !(cb >= ca / lim) {
        *clamped += 1;
        cb = ca / lim;
    }
    let m = &opts.material;
    let err = |source| TableError::Contact { y_mm, source };
    let h = hertz_from_curvatures(1.0, ca, cb, m.youngs_modulus_pa, m.poisson).map_err(err)?;
    // Kalker's table ends at a/b = 0.1 and 10 (a flange root on a gauge
    // corner reaches a/b ~ 16): its end values beyond, noted.
    let ratio = h.a / h.b;
    if !(0.1..=10.0).contains(&ratio) {
        *clamped += 1;
    }
    let k = kalker_coefficients(ratio.clamp(0.1, 10.0), m.poisson).map_err(err)?;
    Ok(TableContact {
        wheel_u_m: c.wheel_u * mm,
        rail_v_m: c.rail_v * mm,
        track_y_m: c.track_y * mm,
        track_z_m: c.rail_z * mm,
        rolling_radius_m: r,
        contact_angle_rad: c.contact_angle,
        wheel_curvature_1_m: kw,
        rail_curvature_1_m: kr,
        gap_m,
        a1: h.a,
        b1: h.b,
        approach1: h.approach,
        kalker: [k.c11, k.c22, k.c23],
        share: 1.0,
    })
}
