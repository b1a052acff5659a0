//! The design geometry of a track along its distance `s`: straights,
//! clothoid transitions and circular curves with cant and gauge widening
//! (docs/track-file.md, docs/curving.md section 1).
//!
//! # Signs (those of [`crate::wheelrail`])
//!
//! * Curvature `kappa = 1/R` [1/m] is positive for a curve to the right
//!   (the centreline turns towards +y); the outer rail of a right curve is
//!   the left one.
//! * Cant `h` [m] is the height of the outer rail above the inner one; here
//!   it is *signed* like the roll of the track plane: positive lowers the
//!   right rail, so a right curve has `h > 0` and a left curve `h < 0`. The
//!   cant angle is `theta = asin(h / b)` with `b` the cant base, the
//!   distance between the rails' contact points the cant is measured over
//!   (1500 mm for standard gauge, EN 13803; 1750 mm on Indian broad gauge).
//! * Gauge widening `w` [m] (>= 0) widens the gauge symmetrically: the left
//!   rail moves by `-w/2`, the right by `+w/2` (the gauge channel, `u_g`).
//!
//! # Elements
//!
//! A straight has `kappa = h = w = 0`. A curve has constant
//! `kappa = +-1/R`, `h` and `w`. A transition is a clothoid with a linear
//! cant ramp: `kappa`, `h` and `w` change linearly in `s` from the end
//! values of the element before it to the start values of the element
//! after it (0 at either end of the track), so reverse curves are a right
//! curve, a transition and a left curve.

use crate::wheelrail::TrackLocal;
use serde::Serialize;

/// What kind of element.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ElementKind {
    /// Straight track.
    Straight,
    /// Clothoid transition with a linear cant ramp.
    Transition,
    /// Circular curve.
    Curve,
}

impl ElementKind {
    /// The name in track files.
    pub fn key(self) -> &'static str {
        match self {
            ElementKind::Straight => "straight",
            ElementKind::Transition => "transition",
            ElementKind::Curve => "curve",
        }
    }
}

/// One element as specified: the curve values, unsigned, with a direction.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ElementSpec {
    /// The kind.
    pub kind: ElementKind,
    /// Length along the centreline [m] (> 0).
    pub length_m: f64,
    /// Curve radius [m] (curves only, > 0).
    pub radius_m: Option<f64>,
    /// `true` for a curve to the right (+y), `false` to the left.
    pub right: bool,
    /// Cant, the outer rail's height above the inner [m] (curves, >= 0).
    pub cant_m: f64,
    /// Gauge widening [m] (curves, >= 0).
    pub gauge_widening_m: f64,
}

impl ElementSpec {
    /// A straight of `length_m`.
    pub fn straight(length_m: f64) -> ElementSpec {
        ElementSpec {
            kind: ElementKind::Straight,
            length_m,
            radius_m: None,
            right: true,
            cant_m: 0.0,
            gauge_widening_m: 0.0,
        }
    }

    /// A transition of `length_m`.
    pub fn transition(length_m: f64) -> ElementSpec {
        ElementSpec { kind: ElementKind::Transition, ..ElementSpec::straight(length_m) }
    }

    /// A curve of `radius_m` to the right (`right`) or left, with cant.
    pub fn curve(length_m: f64, radius_m: f64, right: bool, cant_m: f64) -> ElementSpec {
        ElementSpec {
            kind: ElementKind::Curve,
            radius_m: Some(radius_m),
            right,
            cant_m,
            ..ElementSpec::straight(length_m)
        }
    }
}

/// One element of a built design, with its signed values at both ends.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Element {
    /// The kind.
    pub kind: ElementKind,
    /// Distance of its start [m].
    pub start_m: f64,
    /// Its length [m].
    pub length_m: f64,
    /// Curvature at start and end [1/m] (positive to the right).
    pub curvature_1_m: [f64; 2],
    /// Signed cant at start and end [m] (positive lowers the right rail).
    pub cant_m: [f64; 2],
    /// Gauge widening at start and end [m].
    pub gauge_widening_m: [f64; 2],
}

/// The design track at one distance.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct DesignPoint {
    /// Curvature [1/m], positive to the right.
    pub curvature_1_m: f64,
    /// Its rate along the track d(kappa)/ds [1/m^2].
    pub curvature_rate_1_m2: f64,
    /// Signed cant [m].
    pub cant_m: f64,
    /// Cant angle `asin(h / b)` [rad], the roll of the track plane.
    pub cant_rad: f64,
    /// Its rate along the track d(theta)/ds [rad/m].
    pub cant_rate_rad_m: f64,
    /// Gauge widening [m].
    pub gauge_widening_m: f64,
}

impl DesignPoint {
    /// The local design track in the terms of [`crate::wheelrail`].
    pub fn local(&self) -> TrackLocal {
        TrackLocal {
            curvature_1_m: self.curvature_1_m,
            cant_rad: self.cant_rad,
            cant_gradient_rad_m: self.cant_rate_rad_m,
        }
    }
}

/// Why a design cannot be built.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum GeometryError {
    /// A value out of range, with the element's number (1-based) and what was expected.
    #[error("track element {element} ({kind}): {message}")]
    Element {
        /// 1-based element number.
        element: usize,
        /// Its kind's key.
        kind: &'static str,
        /// What is wrong.
        message: String,
    },
    /// The cant base is not finite and > 0.
    #[error("cant base {0} m: expected a finite distance > 0 between the rails' contact points")]
    CantBase(f64),
    /// No elements.
    #[error("the track has no elements")]
    Empty,
}

/// The most a track may hold: 1e6 elements, 1e7 m (10 000 km).
pub const MAX_TRACK_LENGTH_M: f64 = 1e7;

/// A design track: elements end to end from `s = 0`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct TrackDesign {
    /// The elements, in order.
    pub elements: Vec<Element>,
    /// The cant base [m] the cant heights are measured over.
    pub cant_base_m: f64,
}

impl TrackDesign {
    /// Builds a design from its elements (module docs for the transitions).
    pub fn new(specs: &[ElementSpec], cant_base_m: f64) -> Result<TrackDesign, GeometryError> {
        if !(cant_base_m.is_finite() && cant_base_m > 0.0) {
            return Err(GeometryError::CantBase(cant_base_m));
        }
        if specs.is_empty() {
            return Err(GeometryError::Empty);
        }
        let bad =
            |i: usize, k: ElementKind, m: String| GeometryError::Element { element: i + 1, kind: k.key(), message: m };
        // Signed constant values of the non-transition elements.
        let mut values: Vec<Option<(f64, f64, f64)>> = Vec::with_capacity(specs.len());
        let mut total = 0.0;
        for (i, e) in specs.iter().enumerate() {
            if !(e.length_m.is_finite() && e.length_m > 0.0) {
                return Err(bad(i, e.kind, format!("length {} m: expected a finite length > 0", e.length_m)));
            }
            total += e.length_m;
            if total > MAX_TRACK_LENGTH_M {
                return Err(bad(i, e.kind, format!("the track is longer than {MAX_TRACK_LENGTH_M:e} m")));
            }
            values.push(match e.kind {
                ElementKind::Straight => Some((0.0, 0.0, 0.0)),
                ElementKind::Transition => {
                    if i > 0 && specs[i - 1].kind == ElementKind::Transition {
                        return Err(bad(
                            i,
                            e.kind,
                            "two transitions in a row: a transition runs from the element before it to the one after it, so join them into one".into(),
                        ));
                    }
                    None
                }
                ElementKind::Curve => {
                    let r = e.radius_m.unwrap_or(f64::NAN);
                    if !(r.is_finite() && r > 0.0) {
                        return Err(bad(i, e.kind, format!("radius {r} m: expected a finite radius > 0")));
                    }
                    if !(e.cant_m.is_finite() && e.cant_m >= 0.0 && e.cant_m < cant_base_m) {
                        return Err(bad(
                            i,
                            e.kind,
                            format!("cant {} m: expected 0 <= cant < the cant base {cant_base_m} m", e.cant_m),
                        ));
                    }
                    if !(e.gauge_widening_m.is_finite() && e.gauge_widening_m >= 0.0) {
                        return Err(bad(i, e.kind, format!("gauge widening {} m: expected >= 0", e.gauge_widening_m)));
                    }
                    let sgn = if e.right { 1.0 } else { -1.0 };
                    Some((sgn / r, sgn * e.cant_m, e.gauge_widening_m))
                }
            });
        }
        let mut elements = Vec::with_capacity(specs.len());
        let mut s = 0.0;
        for (i, e) in specs.iter().enumerate() {
            let (a, b) = match values[i] {
                Some(v) => (v, v),
                None => {
                    let before = if i == 0 { (0.0, 0.0, 0.0) } else { values[i - 1].unwrap_or((0.0, 0.0, 0.0)) };
                    let after = values.get(i + 1).copied().flatten().unwrap_or((0.0, 0.0, 0.0));
                    (before, after)
                }
            };
            elements.push(Element {
                kind: e.kind,
                start_m: s,
                length_m: e.length_m,
                curvature_1_m: [a.0, b.0],
                cant_m: [a.1, b.1],
                gauge_widening_m: [a.2, b.2],
            });
            s += e.length_m;
        }
        Ok(TrackDesign { elements, cant_base_m })
    }

    /// Straight track of `length_m`.
    pub fn straight(length_m: f64) -> Result<TrackDesign, GeometryError> {
        TrackDesign::new(&[ElementSpec::straight(length_m)], 1.5)
    }

    /// The total length [m].
    pub fn length_m(&self) -> f64 {
        self.elements.last().map_or(0.0, |e| e.start_m + e.length_m)
    }

    /// The index of the element holding `s` (the first one before the
    /// track, the last one beyond it).
    fn element_at(&self, s: f64) -> usize {
        let k = self.elements.partition_point(|e| e.start_m <= s);
        k.saturating_sub(1)
    }

    /// The design at distance `s` [m]. Before the track the first element's
    /// start values hold, beyond it the last element's end values (a track
    /// starts and ends straight unless it says otherwise).
    pub fn at(&self, s: f64) -> DesignPoint {
        let Some(e) = self.elements.get(self.element_at(s)) else { return DesignPoint::default() };
        let t = ((s - e.start_m) / e.length_m).clamp(0.0, 1.0);
        let inside = s >= e.start_m && s <= e.start_m + e.length_m;
        let lerp = |v: [f64; 2]| v[0] + t * (v[1] - v[0]);
        let rate = |v: [f64; 2]| if inside { (v[1] - v[0]) / e.length_m } else { 0.0 };
        let cant_m = lerp(e.cant_m);
        let b = self.cant_base_m;
        let cant_rad = (cant_m / b).asin();
        // d(asin(h/b))/ds = h'/(b cos theta)
        let cant_rate_rad_m = rate(e.cant_m) / (b * cant_rad.cos());
        DesignPoint {
            curvature_1_m: lerp(e.curvature_1_m),
            curvature_rate_1_m2: rate(e.curvature_1_m),
            cant_m,
            cant_rad,
            cant_rate_rad_m,
            gauge_widening_m: lerp(e.gauge_widening_m),
        }
    }

    /// The centreline at `s` relative to the tangent at `s_ref`, in the
    /// small-angle form the vehicle's suspension sees (docs/curving.md 2):
    /// lateral offset `Y = integral_{s_ref}^{s} (s - xi) kappa(xi) dxi` [m]
    /// (towards +y) and heading `Psi = integral kappa` [rad]. Exact for the
    /// piecewise-linear curvature (two-point Gauss per piece).
    pub fn relative_position(&self, s_ref: f64, s: f64) -> (f64, f64) {
        if s == s_ref {
            return (0.0, 0.0);
        }
        let (lo, hi, sign) = if s > s_ref { (s_ref, s, 1.0) } else { (s, s_ref, -1.0) };
        // Break points: the element boundaries inside (lo, hi).
        let mut pts = vec![lo];
        for e in &self.elements {
            if e.start_m > lo && e.start_m < hi {
                pts.push(e.start_m);
            }
        }
        pts.push(hi);
        let g = 0.5 / 3f64.sqrt();
        let (mut y, mut psi) = (0.0, 0.0);
        for w in pts.windows(2) {
            let (a, b) = (w[0], w[1]);
            let h = b - a;
            for x in [0.5 - g, 0.5 + g].map(|t| a + t * h) {
                let k = self.at(x).curvature_1_m;
                psi += 0.5 * h * k;
                y += 0.5 * h * (s - x) * k;
            }
        }
        // For s < s_ref the integrals run backwards: Psi = -int_s^{s_ref} kappa,
        // Y = int_{s_ref}^{s} (s - xi) kappa dxi = +int_s^{s_ref} (xi - s) kappa.
        (if sign > 0.0 { y } else { -y }, sign * psi)
    }

    /// The largest curvature magnitude [1/m] and its element.
    pub fn sharpest(&self) -> Option<&Element> {
        self.elements
            .iter()
            .filter(|e| e.kind == ElementKind::Curve)
            .max_by(|a, b| a.curvature_1_m[0].abs().total_cmp(&b.curvature_1_m[0].abs()))
    }

    /// The stretch `[start, end]` [m] of the `k`-th curve (0-based), its body
    /// without the transitions.
    pub fn curve_body(&self, k: usize) -> Option<(f64, f64)> {
        self.elements
            .iter()
            .filter(|e| e.kind == ElementKind::Curve)
            .nth(k)
            .map(|e| (e.start_m, e.start_m + e.length_m))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn reverse() -> TrackDesign {
        TrackDesign::new(
            &[
                ElementSpec::straight(50.0),
                ElementSpec::transition(60.0),
                ElementSpec { gauge_widening_m: 0.01, ..ElementSpec::curve(100.0, 300.0, true, 0.15) },
                ElementSpec::transition(40.0),
                ElementSpec::curve(80.0, 500.0, false, 0.1),
                ElementSpec::transition(30.0),
            ],
            1.5,
        )
        .expect("design")
    }

    /// Values along a reverse curve, by hand from the element table.
    #[test]
    fn reverse_curve_values() {
        let d = reverse();
        assert_eq!(d.length_m(), 360.0);
        let p = d.at(80.0); // half way through the first transition
        assert!((p.curvature_1_m - 0.5 / 300.0).abs() < 1e-15);
        assert!((p.cant_m - 0.075).abs() < 1e-15 && (p.gauge_widening_m - 0.005).abs() < 1e-15);
        assert!((p.curvature_rate_1_m2 - 1.0 / (300.0 * 60.0)).abs() < 1e-15);
        assert!((p.cant_rad - (0.075f64 / 1.5).asin()).abs() < 1e-15);
        let p = d.at(150.0);
        assert_eq!((p.curvature_1_m, p.cant_m, p.curvature_rate_1_m2), (1.0 / 300.0, 0.15, 0.0));
        // The reverse transition passes through zero curvature and cant.
        let mid = 210.0 + 40.0 * (1.0 / 300.0) / (1.0 / 300.0 + 1.0 / 500.0);
        assert!(d.at(mid).curvature_1_m.abs() < 1e-15);
        let p = d.at(260.0);
        assert_eq!((p.curvature_1_m, p.cant_m), (-1.0 / 500.0, -0.1));
        assert!(p.cant_rad < 0.0);
        // The last transition runs out to straight track; beyond the end too.
        assert_eq!(d.at(360.0).curvature_1_m, 0.0);
        assert_eq!(d.at(1e4), DesignPoint { cant_rad: 0.0, ..DesignPoint::default() });
        assert_eq!(d.curve_body(1), Some((250.0, 330.0)));
    }

    /// Inside a circular curve the centreline is the parabola
    /// `Y = kappa d^2 / 2` (small angles) and turns by `kappa d`; across a
    /// clothoid starting at s_ref, `Y = kappa' d^3 / 6`.
    #[test]
    fn relative_position_closed_forms() {
        let d = reverse();
        let k = 1.0 / 300.0;
        let (y, psi) = d.relative_position(120.0, 170.0);
        assert!((y - k * 2500.0 / 2.0).abs() < 1e-12 && (psi - 50.0 * k).abs() < 1e-15, "{y} {psi}");
        let (y, psi) = d.relative_position(170.0, 120.0);
        assert!((y - k * 2500.0 / 2.0).abs() < 1e-12 && (psi + 50.0 * k).abs() < 1e-15, "{y} {psi}");
        let kp = k / 60.0;
        let (y, psi) = d.relative_position(50.0, 80.0);
        assert!((y - kp * 27000.0 / 6.0).abs() < 1e-12 && (psi - kp * 900.0 / 2.0).abs() < 1e-15);
    }

    #[test]
    fn bad_designs_are_errors() {
        let e =
            TrackDesign::new(&[ElementSpec::transition(10.0), ElementSpec::transition(10.0)], 1.5).expect_err("two");
        assert!(e.to_string().contains("element 2") && e.to_string().contains("two transitions"), "{e}");
        let e = TrackDesign::new(&[ElementSpec::curve(10.0, 300.0, true, 2.0)], 1.5).expect_err("cant");
        assert!(e.to_string().contains("cant"), "{e}");
        assert!(TrackDesign::new(&[ElementSpec::curve(10.0, -3.0, true, 0.0)], 1.5).is_err());
        assert!(TrackDesign::new(&[ElementSpec::straight(f64::NAN)], 1.5).is_err());
        assert!(TrackDesign::new(&[], 1.5).is_err());
        assert!(TrackDesign::new(&[ElementSpec::straight(1.0)], 0.0).is_err());
    }
}
