//! Suspension elements beyond the linear spring and damper: their IR,
//! their force laws with the parameters evaluated, and the rule that
//! linearises them for the linear analyses. The keys are in
//! docs/model-format.md ("Elements with internal states and nonlinear
//! characteristics"); the theory is in docs/suspension.md.
//!
//! Every element acts along one axis between two bodies (or a body and the
//! ground), with the deflection `delta = n . (u_A(P) - u_B(P))` and its
//! rate, as a linear spring does ([`crate::assemble::element_gradient`]).
//! `F` below is the element's force resisting a positive deflection; the
//! generalized force on the DOFs is `Q = -g F`, `g = d delta / d q`.
//!
//! | element | force law | internal state | linearised as |
//! |---|---|---|---|
//! | spring with a table | `F = n [f(d0 + delta) - f(d0)]` | none | stiffness |
//! | damper with a table | `F = n f(delta')` | none | damping |
//! | damper with `series_stiffness` (Maxwell) | `F = n k (delta - z)`, `k (delta - z) = c z'` (or `= f(z')`) | z, the damper's own deflection | linear, or its damper's damping |
//! | bump stop | `F = n sgn(delta) f(|delta| - s)` beyond the clearance s, else 0 | none | stiffness |
//! | friction | `F = n mu N tanh(delta' / v_s)`, `N = max(0, N_0 + a F_other)` | none | damping |
//!
//! `n` is the element's `count`. The static position is the reference of
//! every deflection (the model's coordinates are motions about it), so a
//! damper's table must give no force at zero velocity and a spring table's
//! preload `f(d0)` is balanced by the static loads.

use super::characteristic::Characteristic;
use super::diagnostics::Location;
use super::DofKind;
use crate::symbolic::Expr;
use std::f64::consts::PI;

/// Which side of a bump stop acts (a stop on one side of the clearance).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Sides {
    /// Both: `delta > s` and `delta < -s`.
    Both,
    /// Only `delta > s`.
    Positive,
    /// Only `delta < -s`.
    Negative,
}

impl Sides {
    /// The name in model files.
    pub fn key(self) -> &'static str {
        match self {
            Sides::Both => "both",
            Sides::Positive => "positive",
            Sides::Negative => "negative",
        }
    }
}

/// A linear coefficient or a tabulated characteristic.
#[derive(Clone, Debug, PartialEq)]
pub enum Rate {
    /// A constant rate (N/m, N s/m, ...), an expression in the parameters.
    Linear(Expr),
    /// A tabulated force characteristic (SI).
    Table(Characteristic),
}

/// Where a friction element's normal load comes from besides its constant part.
#[derive(Clone, Debug, PartialEq)]
pub enum NormalLoadFrom {
    /// The force `k delta` of the linear spring with this index in [`super::Model::springs`].
    Spring(usize),
    /// The force of the element with this index in [`super::Model::elements`].
    Element(usize),
}

/// What an element is, with its expressions (module docs).
#[derive(Clone, Debug, PartialEq)]
pub enum ElementKind {
    /// A `[[spring]]` with a `characteristic`: force against deflection.
    Spring {
        /// `f(delta)` [N or N m] against the deflection [m or rad].
        law: Characteristic,
        /// The deflection at the static position `d0` [m or rad].
        static_deflection: Expr,
    },
    /// A `[[damper]]` with a `characteristic`: force against velocity.
    Damper {
        /// `f(delta')` [N or N m] against the rate [m/s or rad/s], `f(0) = 0`.
        law: Characteristic,
    },
    /// A `[[damper]]` with `series_stiffness`: a spring `k` in series with
    /// the damper (Maxwell element), one internal state.
    Maxwell {
        /// The series stiffness k [N/m or N m/rad].
        stiffness: Expr,
        /// The damper: c [N s/m or N m s/rad] or a strictly increasing table.
        damper: Rate,
    },
    /// A `[[bump_stop]]`.
    BumpStop {
        /// The clearance s >= 0 [m or rad].
        clearance: Expr,
        /// The stiffness beyond the clearance: a rate, or force against penetration.
        law: Rate,
        /// Which side acts.
        sides: Sides,
    },
    /// A `[[friction]]`.
    Friction {
        /// Friction coefficient mu [-].
        mu: Expr,
        /// The constant part N_0 of the normal load [N].
        normal_load: Expr,
        /// The element whose force adds to the normal load, with its factor `a`.
        normal_from: Option<(NormalLoadFrom, Expr)>,
        /// Velocity scale of the regularisation v_s [m/s].
        velocity_scale: Expr,
    },
}

/// One element after `mirror` expansion: one position.
#[derive(Clone, Debug, PartialEq)]
pub struct SuspensionElement {
    /// Name for messages.
    pub name: String,
    /// The two bodies; `None` is the ground.
    pub bodies: [Option<usize>; 2],
    /// Attachment point [m] in the vehicle frame.
    pub point: [Expr; 3],
    /// The axis of the deflection.
    pub direction: DofKind,
    /// Multiplicity (`count`): parallel identical elements.
    pub count: Expr,
    /// What it is.
    pub kind: ElementKind,
    /// Where its table is in the model file.
    pub location: Location,
    /// Its `source`.
    pub source: Option<String>,
}

/// Where a linearised element's equivalent coefficient goes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Equivalent {
    /// A stiffness `k_eq g g^T` in K_suspension.
    Stiffness,
    /// A damping `c_eq g g^T` in C_suspension.
    Damping,
    /// The damping of a Maxwell element's damper (its internal state stays).
    SeriesDamping,
}

impl SuspensionElement {
    /// The element's kind as a word, for messages.
    pub fn kind_word(&self) -> &'static str {
        match &self.kind {
            ElementKind::Spring { .. } => "tabulated spring",
            ElementKind::Damper { .. } => "tabulated damper",
            ElementKind::Maxwell { .. } => "damper with series stiffness",
            ElementKind::BumpStop { .. } => "bump stop",
            ElementKind::Friction { .. } => "friction element",
        }
    }

    /// Number of internal states (1 for a Maxwell element, else 0).
    pub fn internal_states(&self) -> usize {
        usize::from(matches!(self.kind, ElementKind::Maxwell { .. }))
    }

    /// Whether the force law is nonlinear, and where its linear equivalent
    /// goes; `None` for a linear element (a Maxwell element with a constant c).
    pub fn equivalent(&self) -> Option<Equivalent> {
        match &self.kind {
            ElementKind::Spring { .. } | ElementKind::BumpStop { .. } => Some(Equivalent::Stiffness),
            ElementKind::Damper { .. } | ElementKind::Friction { .. } => Some(Equivalent::Damping),
            ElementKind::Maxwell { damper: Rate::Table(_), .. } => Some(Equivalent::SeriesDamping),
            ElementKind::Maxwell { damper: Rate::Linear(_), .. } => None,
        }
    }

    /// Every expression the element uses (for renaming in trains).
    pub fn map_exprs(&self, f: &dyn Fn(&Expr) -> Expr) -> SuspensionElement {
        let mut e = self.clone();
        e.point = self.point.clone().map(|p| f(&p));
        e.count = f(&self.count);
        let rate = |r: &Rate| match r {
            Rate::Linear(x) => Rate::Linear(f(x)),
            t => t.clone(),
        };
        e.kind = match &self.kind {
            ElementKind::Spring { law, static_deflection } => {
                ElementKind::Spring { law: law.clone(), static_deflection: f(static_deflection) }
            }
            ElementKind::Damper { law } => ElementKind::Damper { law: law.clone() },
            ElementKind::Maxwell { stiffness, damper } => {
                ElementKind::Maxwell { stiffness: f(stiffness), damper: rate(damper) }
            }
            ElementKind::BumpStop { clearance, law, sides } => {
                ElementKind::BumpStop { clearance: f(clearance), law: rate(law), sides: *sides }
            }
            ElementKind::Friction { mu, normal_load, normal_from, velocity_scale } => ElementKind::Friction {
                mu: f(mu),
                normal_load: f(normal_load),
                normal_from: normal_from.as_ref().map(|(w, a)| (w.clone(), f(a))),
                velocity_scale: f(velocity_scale),
            },
        };
        e
    }

    /// The parameters the element's law uses (not its geometry: the
    /// point's and the gradient's symbols enter the matrices directly).
    pub fn law_symbols(&self) -> std::collections::BTreeSet<String> {
        let out = std::cell::RefCell::new(std::collections::BTreeSet::new());
        let mut probe = self.clone();
        probe.point = [Expr::Num(0.0), Expr::Num(0.0), Expr::Num(0.0)];
        probe.map_exprs(&|e| {
            out.borrow_mut().extend(e.symbols());
            e.clone()
        });
        out.into_inner()
    }

    /// The force law with every expression evaluated (`lookup` gives the
    /// parameter values); errors name the element and the value.
    pub fn law(&self, lookup: &dyn Fn(&str) -> Option<f64>) -> Result<Law, String> {
        let ev = |e: &Expr, what: &str| -> Result<f64, String> {
            let x = e.eval(lookup).map_err(|m| format!("{} '{}': {what}: {m}", self.kind_word(), self.name))?;
            if x.is_finite() {
                Ok(x)
            } else {
                Err(format!("{} '{}': {what} = {x}, expected a finite value", self.kind_word(), self.name))
            }
        };
        let positive = |e: &Expr, what: &str| -> Result<f64, String> {
            let x = ev(e, what)?;
            if x > 0.0 {
                Ok(x)
            } else {
                Err(format!("{} '{}': {what} = {x}, expected a value > 0", self.kind_word(), self.name))
            }
        };
        let count = ev(&self.count, "count")?;
        let kind = match &self.kind {
            ElementKind::Spring { law, static_deflection } => {
                LawKind::Spring { table: law.clone(), d0: ev(static_deflection, "static deflection")? }
            }
            ElementKind::Damper { law } => LawKind::Damper { table: law.clone() },
            ElementKind::Maxwell { stiffness, damper } => LawKind::Maxwell {
                k: positive(stiffness, "series stiffness")?,
                damper: match damper {
                    Rate::Linear(c) => LawRate::Linear(positive(c, "damping")?),
                    Rate::Table(t) => LawRate::Table(t.clone()),
                },
            },
            ElementKind::BumpStop { clearance, law, sides } => {
                let s = ev(clearance, "clearance")?;
                if s < 0.0 {
                    return Err(format!("bump stop '{}': clearance = {s}, expected a value >= 0", self.name));
                }
                LawKind::BumpStop {
                    clearance: s,
                    stop: match law {
                        Rate::Linear(k) => LawRate::Linear(positive(k, "stiffness")?),
                        Rate::Table(t) => LawRate::Table(t.clone()),
                    },
                    sides: *sides,
                }
            }
            ElementKind::Friction { mu, normal_load, normal_from, velocity_scale } => {
                let n0 = ev(normal_load, "normal load")?;
                if n0 < 0.0 {
                    return Err(format!("friction element '{}': normal load = {n0} N, expected >= 0", self.name));
                }
                LawKind::Friction {
                    mu: positive(mu, "friction coefficient")?,
                    n0,
                    factor: match normal_from {
                        Some((_, a)) => ev(a, "normal load factor")?,
                        None => 0.0,
                    },
                    v_s: positive(velocity_scale, "velocity scale")?,
                }
            }
        };
        Ok(Law { count, kind, rotational: self.direction.is_rotation() })
    }
}

/// A linear rate or a table, evaluated.
#[derive(Clone, Debug, PartialEq)]
pub enum LawRate {
    /// Constant rate.
    Linear(f64),
    /// Force characteristic.
    Table(Characteristic),
}

impl LawRate {
    fn force(&self, x: f64) -> f64 {
        match self {
            LawRate::Linear(k) => k * x,
            LawRate::Table(t) => t.value(x),
        }
    }
    fn slope(&self, x: f64) -> f64 {
        match self {
            LawRate::Linear(k) => *k,
            LawRate::Table(t) => t.slope(x),
        }
    }
    fn integral(&self, a: f64, b: f64) -> f64 {
        match self {
            LawRate::Linear(k) => 0.5 * k * (b * b - a * a),
            LawRate::Table(t) => t.integral(a, b),
        }
    }
    fn knots(&self) -> &[f64] {
        match self {
            LawRate::Linear(_) => &[],
            LawRate::Table(t) => t.knots(),
        }
    }
}

/// The evaluated force law of one element (module docs), per unit `count`.
#[derive(Clone, Debug, PartialEq)]
pub enum LawKind {
    /// `f(d0 + delta) - f(d0)`.
    Spring {
        /// The characteristic.
        table: Characteristic,
        /// Static deflection [m or rad].
        d0: f64,
    },
    /// `f(delta')`.
    Damper {
        /// The characteristic.
        table: Characteristic,
    },
    /// `k (delta - z)` with `k (delta - z) = damper(z')`.
    Maxwell {
        /// Series stiffness [N/m or N m/rad].
        k: f64,
        /// The damper.
        damper: LawRate,
    },
    /// `sgn(delta) stop(|delta| - s)` beyond the clearance on the acting sides.
    BumpStop {
        /// Clearance s [m or rad].
        clearance: f64,
        /// Force against penetration.
        stop: LawRate,
        /// Acting sides.
        sides: Sides,
    },
    /// `mu N tanh(delta' / v_s)`, `N = max(0, n0 + factor F_other)`.
    Friction {
        /// Friction coefficient.
        mu: f64,
        /// Constant normal load [N].
        n0: f64,
        /// Factor on the other element's force.
        factor: f64,
        /// Velocity scale [m/s].
        v_s: f64,
    },
}

/// An element's evaluated law: `count` times the [`LawKind`].
#[derive(Clone, Debug, PartialEq)]
pub struct Law {
    /// Multiplicity.
    pub count: f64,
    /// The law per element.
    pub kind: LawKind,
    /// A rotational element (deflection in rad, force in N m).
    pub rotational: bool,
}

/// How nonlinear elements enter the linear analyses (docs/suspension.md).
#[derive(Clone, Debug, PartialEq, Default)]
pub enum Linearization {
    /// The tangent at the static position (deflection and rate 0; a
    /// spring table at its static deflection).
    #[default]
    Tangent,
    /// Equivalent linearisation: the describing function (the first
    /// harmonic's in-phase gain, A. Gelb and W. E. Vander Velde,
    /// *Multiple-Input Describing Functions and Nonlinear System Design*,
    /// McGraw-Hill, 1968, ch. 2) of each element for a harmonic deflection
    /// of the given amplitude, and for the velocity-dependent elements the
    /// velocity amplitude `2 pi f A`.
    Amplitude {
        /// Deflection amplitude of translational elements [m].
        translation_m: Option<f64>,
        /// Deflection amplitude of rotational elements [rad].
        rotation_rad: Option<f64>,
        /// Frequency of the motion [Hz], for the velocity amplitude.
        frequency_hz: Option<f64>,
    },
}

impl Linearization {
    /// `tangent`, or `amplitude=5mm[,angle=2mrad][,frequency=1.5Hz]` (each
    /// value with a unit; the amplitude may be left out when only
    /// rotational elements need one).
    pub fn parse(s: &str) -> Result<Linearization, String> {
        use crate::units::{parse_dimensioned, Dimension};
        let t = s.trim();
        if t == "tangent" {
            return Ok(Linearization::Tangent);
        }
        let (mut tr, mut rot, mut fr) = (None, None, None);
        for part in t.split(',') {
            let Some((k, v)) = part.split_once('=') else {
                return Err(format!(
                    "--linearize '{s}': expected 'tangent' or 'amplitude=5mm[,angle=2mrad][,frequency=1.5Hz]'"
                ));
            };
            let pos = |x: f64, what: &str| {
                if x > 0.0 && x.is_finite() {
                    Ok(x)
                } else {
                    Err(format!("--linearize: {what} must be finite and > 0, got {x}"))
                }
            };
            match k.trim() {
                "amplitude" => {
                    tr = Some(pos(parse_dimensioned(v, Dimension::LENGTH, "amplitude", "'5mm'")?, "amplitude")?)
                }
                "angle" => rot = Some(pos(parse_dimensioned(v, Dimension::NONE, "angle", "'2mrad'")?, "angle")?),
                "frequency" => {
                    fr = Some(pos(parse_dimensioned(v, Dimension::FREQUENCY, "frequency", "'1.5Hz'")?, "frequency")?)
                }
                other => {
                    return Err(format!(
                        "--linearize: unknown key '{other}'; expected amplitude, angle and frequency (or 'tangent')"
                    ))
                }
            }
        }
        if tr.is_none() && rot.is_none() {
            return Err(format!("--linearize '{s}': give amplitude=... (and/or angle=... for rotational elements)"));
        }
        Ok(Linearization::Amplitude { translation_m: tr, rotation_rad: rot, frequency_hz: fr })
    }

    /// One line for a command's notes.
    pub fn describe(&self) -> String {
        match self {
            Linearization::Tangent => {
                "nonlinear suspension elements linearised at their tangent at the static position (--linearize tangent)"
                    .into()
            }
            Linearization::Amplitude { translation_m, rotation_rad, frequency_hz } => {
                let mut parts = Vec::new();
                if let Some(a) = translation_m {
                    parts.push(format!("deflection amplitude {:.4} mm", a * 1e3));
                }
                if let Some(a) = rotation_rad {
                    parts.push(format!("angle amplitude {:.4} mrad", a * 1e3));
                }
                if let Some(f) = frequency_hz {
                    parts.push(format!("frequency {f} Hz"));
                }
                format!(
                    "nonlinear suspension elements replaced by their describing functions (equivalent linearisation, Gelb & Vander Velde 1968) at {}",
                    parts.join(", ")
                )
            }
        }
    }
}

/// 8-point Gauss-Legendre nodes and weights on [-1, 1] (Abramowitz &
/// Stegun, *Handbook of Mathematical Functions*, 1964, Table 25.4), with
/// the table's digits.
#[allow(clippy::excessive_precision)]
const GL8: [(f64, f64); 4] = [
    (0.183_434_642_495_649_8, 0.362_683_783_378_362_0),
    (0.525_532_409_916_329_0, 0.313_706_645_877_887_3),
    (0.796_666_477_413_626_7, 0.222_381_034_453_374_5),
    (0.960_289_856_497_536_3, 0.101_228_536_290_376_3),
];

/// The describing function (first-harmonic in-phase gain) of `f` at
/// amplitude `a` > 0: for the input `x = a sin(theta)`,
///
/// ```text
/// N(a) = (1 / (pi a)) int_0^{2 pi} f(a sin theta) sin theta dtheta
///      = (2 / (pi a)) int_{-pi/2}^{pi/2} f(a sin theta) sin theta dtheta
/// ```
///
/// (the two half-periods see the same values of x), by 8-point
/// Gauss-Legendre on panels of at most pi/16 between the angles where x
/// crosses a breakpoint of `f` (so every panel's integrand is smooth and
/// the rule converges to round-off).
pub fn describing_function(f: &dyn Fn(f64) -> f64, breaks: &[f64], a: f64) -> f64 {
    let mut th: Vec<f64> = vec![-PI / 2.0, PI / 2.0];
    th.extend(breaks.iter().filter(|b| b.abs() < a).map(|b| (b / a).asin()));
    th.sort_by(f64::total_cmp);
    th.dedup();
    let mut total = 0.0;
    for w in th.windows(2) {
        let panels = ((w[1] - w[0]) / (PI / 16.0)).ceil().max(1.0) as usize;
        let h = (w[1] - w[0]) / panels as f64;
        for p in 0..panels {
            let (lo, hi) = (w[0] + p as f64 * h, w[0] + (p + 1) as f64 * h);
            let (mid, half) = (0.5 * (lo + hi), 0.5 * (hi - lo));
            for (x, wt) in GL8 {
                for s in [-1.0, 1.0] {
                    let t = mid + s * x * half;
                    total += wt * half * f(a * t.sin()) * t.sin();
                }
            }
        }
    }
    2.0 * total / (PI * a)
}

impl Law {
    /// Force of a non-Maxwell element at deflection `delta`, rate `rate`,
    /// with `other` the force of the element a friction's normal load
    /// comes from (0 if none) [N or N m].
    pub fn force(&self, delta: f64, rate: f64, other: f64) -> f64 {
        self.count
            * match &self.kind {
                LawKind::Spring { table, d0 } => table.value(d0 + delta) - table.value(*d0),
                LawKind::Damper { table } => table.value(rate),
                LawKind::BumpStop { clearance, stop, sides } => bump(*clearance, stop, *sides, delta),
                LawKind::Friction { mu, n0, factor, v_s } => mu * (n0 + factor * other).max(0.0) * (rate / v_s).tanh(),
                // The Maxwell element's force is k (delta - z): see `maxwell_rate`.
                LawKind::Maxwell { .. } => 0.0,
            }
    }

    /// The partial derivatives of [`Self::force`] with respect to the
    /// deflection, the rate and the other element's force, `(dF/d delta,
    /// dF/d rate, dF/d other)` (one-sided on the far side of a kink).
    pub fn force_partials(&self, delta: f64, rate: f64, other: f64) -> (f64, f64, f64) {
        let n = self.count;
        match &self.kind {
            LawKind::Spring { table, d0 } => (n * table.slope(d0 + delta), 0.0, 0.0),
            LawKind::Damper { table } => (0.0, n * table.slope(rate), 0.0),
            LawKind::BumpStop { clearance, stop, sides } => match penetration(*clearance, *sides, delta) {
                Some(p) => (n * stop.slope(p), 0.0, 0.0),
                None => (0.0, 0.0, 0.0),
            },
            LawKind::Friction { mu, n0, factor, v_s } => {
                let normal = n0 + factor * other;
                if normal <= 0.0 {
                    return (0.0, 0.0, 0.0);
                }
                let th = (rate / v_s).tanh();
                (0.0, n * mu * normal * (1.0 - th * th) / v_s, n * mu * factor * th)
            }
            LawKind::Maxwell { .. } => (0.0, 0.0, 0.0),
        }
    }

    /// `d z' / d F` of a Maxwell element at the spring force `F = k (delta
    /// - z)`: `1/c`, or `1 / f'(z')` for a table.
    pub fn maxwell_compliance(&self, delta: f64, z: f64) -> Option<f64> {
        match &self.kind {
            LawKind::Maxwell { damper: LawRate::Linear(c), .. } => Some(1.0 / c),
            LawKind::Maxwell { damper: LawRate::Table(t), .. } => {
                let zr = self.maxwell_rate(delta, z)?;
                let s = t.slope(zr);
                (s > 0.0).then(|| 1.0 / s)
            }
            _ => None,
        }
    }

    /// Where the force law has a kink or a jump in slope that the time
    /// integration should step onto: the switching function of a bump
    /// stop, `|delta| - s` (its contact starts and ends at the zeros).
    pub fn switching(&self, delta: f64) -> Option<f64> {
        match &self.kind {
            LawKind::BumpStop { clearance, sides, .. } => Some(match sides {
                Sides::Both => delta.abs() - clearance,
                Sides::Positive => delta - clearance,
                Sides::Negative => -delta - clearance,
            }),
            _ => None,
        }
    }

    /// The potential energy stored at deflection `delta` [J] of a spring
    /// or bump stop (0 for the others): `int_0^delta F`.
    pub fn potential(&self, delta: f64) -> f64 {
        self.count
            * match &self.kind {
                LawKind::Spring { table, d0 } => table.integral(*d0, d0 + delta) - table.value(*d0) * delta,
                LawKind::BumpStop { clearance, stop, sides } => {
                    penetration(*clearance, *sides, delta).map_or(0.0, |p| stop.integral(0.0, p))
                }
                _ => 0.0,
            }
    }

    /// A Maxwell element's damper rate `z'` for the spring force `k (delta - z)`:
    /// `z' = F / c` or `f^-1(F)` (per element; `count` cancels).
    pub fn maxwell_rate(&self, delta: f64, z: f64) -> Option<f64> {
        match &self.kind {
            LawKind::Maxwell { k, damper } => {
                let f = k * (delta - z);
                match damper {
                    LawRate::Linear(c) => Some(f / c),
                    LawRate::Table(t) => t.inverse(f),
                }
            }
            _ => None,
        }
    }

    /// The equivalent linear coefficient under `rule` (module docs of
    /// [`Linearization`]): a stiffness for springs and bump stops, a damping
    /// for dampers, friction and a Maxwell element's damper, per element
    /// (the assembly multiplies by `count`). `None` for a linear element.
    pub fn equivalent(&self, rule: &Linearization, name: &str) -> Result<Option<f64>, String> {
        let (amp, vel) = match rule {
            Linearization::Tangent => (None, None),
            Linearization::Amplitude { translation_m, rotation_rad, frequency_hz } => {
                let a = if self.rotational { *rotation_rad } else { *translation_m };
                let what = if self.rotational { "angle=...rad" } else { "amplitude=...m" };
                let a = a.ok_or_else(|| {
                    format!("element '{name}' is {}: --linearize needs {what} for it", self.axis_word())
                })?;
                (Some(a), frequency_hz.map(|f| 2.0 * PI * f * a))
            }
        };
        let need_v = || {
            vel.ok_or_else(|| {
                format!(
                    "element '{name}' depends on the velocity: --linearize amplitude=... needs frequency=... too (its velocity amplitude is 2 pi f A)"
                )
            })
        };
        let k = match &self.kind {
            LawKind::Maxwell { damper: LawRate::Linear(_), .. } => return Ok(None),
            LawKind::Maxwell { damper: LawRate::Table(t), .. } => match amp {
                None => t.slope(0.0),
                Some(_) => describing_function(&|v| t.value(v), t.knots(), need_v()?),
            },
            LawKind::Spring { table, d0 } => match amp {
                None => table.slope(*d0),
                Some(a) => {
                    let breaks: Vec<f64> = table.knots().iter().map(|x| x - d0).collect();
                    describing_function(&|x| table.value(d0 + x) - table.value(*d0), &breaks, a)
                }
            },
            LawKind::Damper { table } => match amp {
                None => table.slope(0.0),
                Some(_) => describing_function(&|v| table.value(v), table.knots(), need_v()?),
            },
            LawKind::BumpStop { clearance, stop, sides } => match amp {
                // Inside the clearance the stop is free; at a zero
                // clearance the tangent is the stop's initial rate (per
                // acting side: a one-sided stop counts half, the mean of
                // its two one-sided slopes).
                None if *clearance > 0.0 => 0.0,
                None => match sides {
                    Sides::Both => stop.slope(0.0),
                    _ => 0.5 * stop.slope(0.0),
                },
                Some(a) => {
                    let mut breaks = vec![*clearance, -clearance];
                    for k in stop.knots() {
                        breaks.push(clearance + k);
                        breaks.push(-clearance - k);
                    }
                    describing_function(&|x| bump(*clearance, stop, *sides, x), &breaks, a)
                }
            },
            LawKind::Friction { mu, n0, v_s, .. } => {
                let fc = mu * n0;
                match amp {
                    None => fc / v_s,
                    Some(_) => {
                        let v = need_v()?;
                        let mut breaks = vec![0.0];
                        let mut b = *v_s;
                        while b < v {
                            breaks.push(b);
                            breaks.push(-b);
                            b *= 2.0;
                        }
                        describing_function(&|r| fc * (r / v_s).tanh(), &breaks, v)
                    }
                }
            }
        };
        Ok(Some(k))
    }

    fn axis_word(&self) -> &'static str {
        if self.rotational {
            "rotational"
        } else {
            "translational"
        }
    }
}

/// A bump stop's penetration `|x| - s` at deflection `x` when it is in
/// contact on an acting side, else `None`.
fn penetration(clearance: f64, sides: Sides, x: f64) -> Option<f64> {
    let p = x.abs() - clearance;
    let acts = match sides {
        Sides::Both => true,
        Sides::Positive => x > 0.0,
        Sides::Negative => x < 0.0,
    };
    (p > 0.0 && acts).then_some(p)
}

/// Bump-stop force per element at deflection `x` (module docs).
fn bump(clearance: f64, stop: &LawRate, sides: Sides, x: f64) -> f64 {
    penetration(clearance, sides, x).map_or(0.0, |p| x.signum() * stop.force(p))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::characteristic::{Extrapolation, Interpolation};

    fn law(kind: LawKind) -> Law {
        Law { count: 1.0, kind, rotational: false }
    }

    /// The describing function of a dead-zone spring (a bump stop with a
    /// linear rate k beyond the clearance d), against the closed form of
    /// Gelb & Vander Velde (1968), ch. 2 and Appendix B, "dead zone":
    /// `N(A) = k [1 - (2/pi) (asin(d/A) + (d/A) sqrt(1 - (d/A)^2))]` for
    /// A > d, 0 below; the ideal relay (Coulomb friction, v_s -> 0)
    /// `N(V) = 4 F / (pi V)`; the cubic `F = k3 x^3`, `N = 3 k3 A^2 / 4`
    /// (a monotone table through the cubic's values is not the cubic, so
    /// the cubic is checked on the function itself).
    #[test]
    fn describing_functions_against_closed_forms() {
        let (k, d) = (2.0e6, 0.02);
        let stop = law(LawKind::BumpStop { clearance: d, stop: LawRate::Linear(k), sides: Sides::Both });
        let rule = |a: f64| Linearization::Amplitude {
            translation_m: Some(a),
            rotation_rad: None,
            frequency_hz: Some(1.0 / (2.0 * PI)),
        };
        for a in [0.01, 0.02, 0.021, 0.03, 0.05, 0.2] {
            let got = stop.equivalent(&rule(a), "stop").expect("eq").expect("nonlinear");
            let want = if a <= d {
                0.0
            } else {
                let r = d / a;
                k * (1.0 - (2.0 / PI) * (r.asin() + r * (1.0 - r * r).sqrt()))
            };
            assert!((got - want).abs() <= 1e-12 * k, "A = {a}: {got} vs {want}");
        }
        let f0 = 1500.0;
        let fr = law(LawKind::Friction { mu: 0.3, n0: f0 / 0.3, factor: 0.0, v_s: 1e-7 });
        for v in [0.01, 0.1, 1.0] {
            // Frequency 1/(2 pi): the velocity amplitude equals the amplitude.
            let got = fr.equivalent(&rule(v), "friction").expect("eq").expect("nonlinear");
            let want = 4.0 * f0 / (PI * v);
            assert!((got / want - 1.0).abs() < 1e-5, "V = {v}: {got} vs {want}");
        }
        let k3 = 7.0e8;
        for a in [1e-3, 0.01, 0.05] {
            let got = describing_function(&|x| k3 * x * x * x, &[], a);
            assert!((got / (0.75 * k3 * a * a) - 1.0).abs() < 1e-13, "{got}");
        }
        assert_eq!(stop.equivalent(&Linearization::Tangent, "stop"), Ok(Some(0.0)));
    }

    /// The tangent rule: a spring table at its static deflection, a damper
    /// table at 0, a zero-clearance stop at its initial rate, friction
    /// `mu N / v_s`; `--linearize` parsing.
    #[test]
    fn tangents_and_parsing() {
        let t = Characteristic::new(
            vec![-0.1, 0.0, 0.1, 0.2],
            vec![-1e5, 0.0, 1e5, 4e5],
            Interpolation::Linear,
            Extrapolation::Linear,
        )
        .expect("table");
        let s = law(LawKind::Spring { table: t.clone(), d0: 0.15 });
        assert_eq!(s.equivalent(&Linearization::Tangent, "s"), Ok(Some(3e6)));
        assert_eq!(s.force(0.0, 0.0, 0.0), 0.0);
        assert!((s.force(0.05, 0.0, 0.0) - 1.5e5).abs() < 1e-9);
        let f = law(LawKind::Friction { mu: 0.25, n0: 4000.0, factor: 0.0, v_s: 1e-3 });
        assert_eq!(f.equivalent(&Linearization::Tangent, "f"), Ok(Some(1e6)));
        assert_eq!(Linearization::parse("tangent"), Ok(Linearization::Tangent));
        let a = Linearization::parse("amplitude=5mm,frequency=2Hz").expect("parse");
        assert_eq!(
            a,
            Linearization::Amplitude { translation_m: Some(0.005), rotation_rad: None, frequency_hz: Some(2.0) }
        );
        assert!(Linearization::parse("amplitude=5").unwrap_err().contains("unit"));
        let d = law(LawKind::Damper { table: t });
        let e = d.equivalent(&Linearization::parse("amplitude=5mm").expect("parse"), "yaw damper").unwrap_err();
        assert!(e.contains("frequency"), "{e}");
    }
}
