//! Wheel and rail profiles and the wheelset-track contact geometry computed
//! from them: contact points, rolling-radius difference `Delta r(y)`, contact
//! angles, roll, contact-point jumps and the equivalent conicity per
//! EN 15302.
//!
//! The code is plain `std` and lives in the model crate because the model
//! language calls it: `conicity('s1002', 'uic60', 1.435, 1/40, 0.003)` in a
//! parameter is evaluated when the model is loaded, at run time and inside
//! `#[derive(RailModel)]` alike (see [`model_function`]). `rail-core`
//! re-exports it as `rail_core::inputs::profile`, with the report and plots
//! of `rail contact`.
//!
//! * [`read`]: SIMPACK `.prw`/`.prr` files and two-column text/CSV, with
//!   validation (file:line errors) and the built-in profiles;
//! * [`spline`]: the cubic smoothing spline behind every profile;
//! * [`geometry`]: the wheelset on the track: placement from gauge and
//!   flange-back distance, the rigid contact search with roll, jumps;
//! * [`conicity`]: EN 15302 equivalent conicity (kinematic-motion
//!   integration), the linear-regression and the harmonic-linearisation
//!   values;
//! * [`table`]: contact tables (geometry, Hertz ellipse per unit load and
//!   Kalker's coefficients of every contact) for the nonlinear dynamics.
//!
//! # Profile coordinates
//!
//! Every profile is stored in its own *side-local* frame, the same for the
//! left and the right side: `u` lateral, **positive towards the field side**
//! (away from the track centre), `z` vertical, **positive downwards**, both in
//! mm. A wheel's origin is the point of its tape (nominal rolling) circle: the
//! rolling radius at a contact point `(u, z_w(u))` is `r0 + z_w(u)`. The flange
//! is at negative `u`. A rail's origin is arbitrary; the top of rail is found
//! from the points. This is the orientation of a SIMPACK right-side profile
//! after its `mirror.y`/`inversion` flags are applied (CONTACT, `m_profile.f90`:
//! "y-coordinates are ascending for rails, descending for wheels" for the
//! right side); points are kept in ascending `u`.

pub mod conicity;
pub mod geometry;
pub mod model_function;
pub mod read;
pub mod spline;
pub mod table;

pub use conicity::{conicity_curve, equivalent_conicity, Conicity, ConicityError, DeltaR};
pub use geometry::{
    ContactGeometry, ContactJump, ContactState, ContactSweep, GeometryError, Placement, RollMode, SearchOptions, Side,
    TrackGeometry, WheelContact, WheelsetGeometry,
};
pub use read::{builtin, builtin_names, load, read_file, ProfileError, ProfileOptions};
pub use spline::CubicSpline;
pub use table::{Material, TableContact, TableError, TableExport, TableOptions, TableState, WheelsetTable};

/// Wheel or rail.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ProfileKind {
    /// A wheel tread and flange.
    Wheel,
    /// A rail head.
    Rail,
}

impl ProfileKind {
    /// `"wheel"` or `"rail"`.
    pub fn name(self) -> &'static str {
        match self {
            ProfileKind::Wheel => "wheel",
            ProfileKind::Rail => "rail",
        }
    }
}

/// The surface `z(u)` used by the contact search.
#[derive(Clone, Debug)]
pub(crate) enum Shape {
    /// The smoothing spline through the profile points.
    Spline(CubicSpline),
    /// An exact circular arc (`z = zc + s sqrt(R^2 - (u - uc)^2)`, `s = +1`
    /// for the lower half, a wheel; `s = -1` for the upper half, a rail head),
    /// for closed-form checks; `domain` is the arc's `u` range.
    Circle { uc: f64, zc: f64, radius: f64, lower: bool, domain: (f64, f64) },
}

impl Shape {
    /// `[z, z', z'']` at `u`. The spline arm is inlined into the contact
    /// search's gap evaluation (its hot path); the circle is a test shape.
    #[inline]
    pub(crate) fn eval(&self, u: f64) -> Option<[f64; 3]> {
        match self {
            Shape::Spline(s) => s.eval(u),
            Shape::Circle { .. } => self.eval_circle(u),
        }
    }

    /// Whether `eval(u)` is defined, without evaluating a spline.
    #[inline]
    pub(crate) fn covers(&self, u: f64) -> bool {
        match self {
            Shape::Spline(s) => {
                let (lo, hi) = s.domain();
                u >= lo && u <= hi
            }
            Shape::Circle { .. } => self.eval_circle(u).is_some(),
        }
    }

    /// The spline's domain, on which `eval` is defined exactly (`None` for
    /// a circle, defined only where its square root is).
    #[inline]
    pub(crate) fn spline_domain(&self) -> Option<(f64, f64)> {
        match self {
            Shape::Spline(s) => Some(s.domain()),
            Shape::Circle { .. } => None,
        }
    }

    #[inline(never)]
    fn eval_circle(&self, u: f64) -> Option<[f64; 3]> {
        let Shape::Circle { uc, zc, radius, lower, domain } = self else {
            return None;
        };
        if !(u >= domain.0 && u <= domain.1) {
            return None;
        }
        let d = u - uc;
        let s2 = radius * radius - d * d;
        if s2 <= 0.0 {
            return None;
        }
        let s = s2.sqrt();
        let sg = if *lower { 1.0 } else { -1.0 };
        Some([zc + sg * s, -sg * d / s, -sg * radius * radius / (s2 * s)])
    }

    pub(crate) fn domain(&self) -> (f64, f64) {
        match self {
            Shape::Spline(s) => s.domain(),
            Shape::Circle { domain, .. } => *domain,
        }
    }
}

/// A wheel or rail profile: its points, where they came from, and the
/// fitted surface.
#[derive(Clone, Debug)]
pub struct Profile {
    /// Wheel or rail.
    pub kind: ProfileKind,
    /// Short name (built-in name or file name).
    pub name: String,
    /// Where the data came from, for the record (path, or built-in with its
    /// origin and licence).
    pub source: String,
    /// The file's own comment, if any.
    pub comment: Option<String>,
    /// The processed points `[u, z]` in mm, side-local frame, `u` strictly
    /// increasing (before trimming of steep ends).
    pub points: Vec<[f64; 2]>,
    /// The source line of each point (0 for generated points).
    pub lines: Vec<usize>,
    /// Rails: the inclination already contained in the points, rad (e.g.
    /// `atan(1/40)` for a canted rail file). Wheels: 0.
    pub cant: f64,
    /// Wheels: `u` of the flange back (inner face), mm, if the profile
    /// knows it (the built-in S1002: -70 mm).
    pub flange_back: Option<f64>,
    /// Remarks made while reading (ignored keys, trimmed ends, ...).
    pub notes: Vec<String>,
    /// How the surface was fitted.
    pub options: ProfileOptions,
    pub(crate) shape: Shape,
}

/// The part `a..=b` of rotated points that is strictly increasing in `u`
/// around the top (smallest `z`), if every cut end begins with a segment
/// steeper than `max_slope_deg` (which the fit trims anyway); otherwise the
/// whole range, for the fit to report the fold at its line.
fn unfolded_run(points: &[[f64; 2]], max_slope_deg: f64) -> (usize, usize) {
    let n = points.len();
    let whole = (0, n.saturating_sub(1));
    let Some(top) = (0..n).min_by(|&i, &j| points[i][1].total_cmp(&points[j][1])) else {
        return whole;
    };
    let (mut a, mut b) = (top, top);
    while a > 0 && points[a - 1][0] < points[a][0] {
        a -= 1;
    }
    while b + 1 < n && points[b + 1][0] > points[b][0] {
        b += 1;
    }
    let steep = |k: usize| read::steeper_than(points, k, max_slope_deg);
    let start_ok = a == 0 || (a + 1 < n && steep(a));
    let end_ok = b + 1 == n || (b > 0 && steep(b - 1));
    if start_ok && end_ok {
        (a, b)
    } else {
        whole
    }
}

impl Profile {
    /// `[z, z', z'']` at `u` (mm, side-local), `None` outside the part of the
    /// profile used for contact.
    pub fn eval(&self, u: f64) -> Option<[f64; 3]> {
        self.shape.eval(u)
    }

    /// The `u` range used for contact (the points without their steep ends).
    pub fn domain(&self) -> (f64, f64) {
        self.shape.domain()
    }

    /// An exact circular profile for closed-form checks: radius `radius`
    /// (mm), convex towards the other body (a wheel bulges downwards, a rail
    /// head upwards), lowest (wheel) or highest (rail) point at `(0, 0)`,
    /// spanning `u` in `[-half_width, half_width]`.
    pub fn circle(kind: ProfileKind, radius: f64, half_width: f64) -> Result<Profile, ProfileError> {
        if !(radius.is_finite() && radius > 0.0 && half_width > 0.0 && half_width < radius) {
            return Err(ProfileError::General(format!(
                "circular profile: need 0 < half width ({half_width}) < radius ({radius})"
            )));
        }
        let lower = kind == ProfileKind::Wheel;
        let zc = if lower { -radius } else { radius };
        let shape = Shape::Circle { uc: 0.0, zc, radius, lower, domain: (-half_width, half_width) };
        let n = 2001;
        let points: Vec<[f64; 2]> = (0..n)
            .map(|i| {
                let u = -half_width + 2.0 * half_width * i as f64 / (n - 1) as f64;
                [u, shape.eval(u).map_or(f64::NAN, |e| e[0])]
            })
            .collect();
        Ok(Profile {
            kind,
            name: format!("circle_r{radius}"),
            source: format!("exact circle, radius {radius} mm"),
            comment: None,
            lines: vec![0; points.len()],
            points,
            cant: 0.0,
            flange_back: None,
            notes: Vec::new(),
            options: ProfileOptions::default(),
            shape,
        })
    }

    /// The same profile rotated about its origin by `angle` (rad), positive
    /// raising the field side (`u > 0`): `u' = u cos a + z sin a`,
    /// `z' = -u sin a + z cos a`. A rail inclined towards the track centre by
    /// `atan(1/40)` is the upright rail rotated by `+atan(1/40)`. The
    /// spline is refitted to the rotated points.
    pub fn rotated(&self, angle: f64) -> Result<Profile, ProfileError> {
        let (s, c) = angle.sin_cos();
        let rot = |u: f64, z: f64| [u * c + z * s, -u * s + z * c];
        let mut out = self.clone();
        out.points = self.points.iter().map(|p| rot(p[0], p[1])).collect();
        out.cant = self.cant + angle;
        out.shape = match &self.shape {
            Shape::Circle { uc, zc, radius, lower, domain } => {
                let [ucn, zcn] = rot(*uc, *zc);
                // The arc's end points rotate with it; the domain is their new u range.
                let ends = [domain.0, domain.1].map(|u| {
                    let z = self.shape.eval(u).map_or(*zc, |e| e[0]);
                    rot(u, z)[0]
                });
                Shape::Circle {
                    uc: ucn,
                    zc: zcn,
                    radius: *radius,
                    lower: *lower,
                    domain: (ends[0].min(ends[1]), ends[0].max(ends[1])),
                }
            }
            Shape::Spline(_) => {
                // Rotation by a small angle keeps u monotone for slopes below
                // cot(angle); a steep end (a rail's gauge face or field side,
                // near 90 deg) can pass the vertical and fold back. Such an
                // end is trimmed as steeper than the limit anyway, so it is
                // cut here; `fit_shape` re-validates the rest.
                out.notes.retain(|n| !n.starts_with("trimmed"));
                let (a, b) = unfolded_run(&out.points, out.options.max_slope_deg);
                if a > 0 || b + 1 < out.points.len() {
                    out.notes.push(format!(
                        "rotated by {angle:.5} rad: cut {} point(s) at the start and {} at the end where the steep \
                         ends fold back past the vertical",
                        a,
                        out.points.len() - 1 - b
                    ));
                    out.points = out.points[a..=b].to_vec();
                    out.lines = out.lines[a..=b].to_vec();
                }
                let (shape, notes) = read::fit_shape(&out.points, &out.lines, &out.options, &out.name)?;
                out.notes.extend(notes);
                shape
            }
        };
        Ok(out)
    }

    /// Top of rail: the highest point (smallest `z`) of the points, `[u, z]`.
    pub fn top(&self) -> [f64; 2] {
        self.points.iter().copied().fold([f64::NAN, f64::INFINITY], |a, p| if p[1] < a[1] { p } else { a })
    }
}
