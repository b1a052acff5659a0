//! Validation of the suspension elements beyond the linear spring and
//! damper (`[[spring]]`/`[[damper]]` with `characteristic` or
//! `series_stiffness`, `[[bump_stop]]`, `[[friction]]`, `[[air_spring]]`),
//! each error at its place in the file. The IR and the force laws are in
//! `model/elements.rs`; the keys in docs/model-format.md.

use super::super::characteristic::{Characteristic, Extrapolation, Interpolation};
use super::super::diagnostics::{Location, ModelError};
use super::super::dims::Role;
use super::super::elements::{ElementKind, NormalLoadFrom, Rate, Sides, SuspensionElement};
use super::super::ir::{Body, DofKind, Element};
use super::super::schema::{RawAirSpring, RawBumpStop, RawCharacteristic, RawElement, RawFriction, SExpr, SName};
use super::{Builder, Scope};
use crate::symbolic::Expr;
use crate::units::Dimension;
use indexmap::IndexMap;
use toml::Spanned;

/// Where an element acts, from [`Builder::placement`].
#[derive(Clone)]
pub(crate) struct Placement {
    /// The element's name (its `name`, else `kind A-B`).
    pub(crate) name: String,
    /// `kind 'name'`, for messages.
    pub(crate) what: String,
    /// The two bodies (`None`: the ground).
    pub(crate) bodies: [Option<usize>; 2],
    /// The axis.
    pub(crate) direction: DofKind,
    /// The attachment points after `mirror`.
    pub(crate) points: Vec<[Expr; 3]>,
    /// `count`, if given.
    pub(crate) count: Option<Expr>,
    /// Where the table's direction (or bodies) is written.
    pub(crate) location: Location,
}

/// Which column a characteristic's abscissa is.
#[derive(Clone, Copy, PartialEq)]
enum Column {
    Deflection,
    Velocity,
    Penetration,
}

impl Column {
    fn key(self) -> &'static str {
        match self {
            Column::Deflection => "deflection",
            Column::Velocity => "velocity",
            Column::Penetration => "penetration",
        }
    }
}

impl Placement {
    /// One [`SuspensionElement`] per point.
    fn elements(&self, kind: ElementKind, source: &Option<String>) -> Vec<SuspensionElement> {
        self.points
            .iter()
            .map(|p| SuspensionElement {
                name: self.name.clone(),
                bodies: self.bodies,
                point: p.clone(),
                direction: self.direction,
                count: self.count.clone().unwrap_or(Expr::Num(1.0)),
                kind: kind.clone(),
                location: self.location.clone(),
                source: source.clone(),
            })
            .collect()
    }

    /// One linear [`Element`] per point along `direction`, coefficient times `count`.
    fn linear(&self, name: &str, direction: DofKind, coefficient: Expr) -> Vec<Element> {
        let c = match &self.count {
            Some(n) => Expr::mul(vec![n.clone(), coefficient]),
            None => coefficient,
        };
        self.points
            .iter()
            .map(|p| Element {
                name: name.to_string(),
                bodies: self.bodies,
                point: p.clone(),
                direction,
                coefficient: c.clone(),
                location: self.location.clone(),
            })
            .collect()
    }
}

/// Every expression of a role: parsed and dimension-checked.
macro_rules! role_expr {
    ($b:expr, $v:expr, $pindex:expr, $what:expr, $role:expr) => {{
        let e = $b.expr($v, Scope::Params($pindex), &$what)?;
        $b.check_role(&e, $v.span(), &$what, &$role)?;
        e
    }};
}

impl Builder<'_> {
    /// A unit column's SI factor: the unit's dimension must be `want`
    /// (or `alt`, the rotational counterpart is given by the caller).
    fn column_unit(&self, unit: &Option<Spanned<String>>, want: Dimension, what: &str) -> Result<f64, ModelError> {
        let Some(u) = unit else { return Ok(1.0) };
        let parsed = crate::units::parse_unit(u.get_ref()).map_err(|m| self.src.error(u.span(), m))?;
        if parsed.dimension != want {
            return Err(self.src.error(
                u.span(),
                format!(
                    "{what}: unit '{}' has dimension {} but the column needs {want}",
                    u.get_ref(),
                    parsed.dimension
                ),
            ));
        }
        Ok(parsed.factor)
    }

    /// A characteristic table with abscissa `col` for an element along
    /// `direction` (module docs of `model/characteristic.rs`).
    fn characteristic(
        &self,
        raw: &Spanned<RawCharacteristic>,
        col: Column,
        direction: DofKind,
        what: &str,
    ) -> Result<Characteristic, ModelError> {
        let src = self.src;
        let r = raw.get_ref();
        let cols = [
            (Column::Deflection, &r.deflection),
            (Column::Velocity, &r.velocity),
            (Column::Penetration, &r.penetration),
        ];
        for (c, v) in cols {
            if c != col {
                if let Some(v) = v {
                    return Err(src.error(
                        v.span(),
                        format!("{what}: its characteristic is force against `{}`, not `{}`", col.key(), c.key()),
                    ));
                }
            }
        }
        let (xs, unit) = match col {
            Column::Deflection => (&r.deflection, &r.deflection_unit),
            Column::Velocity => (&r.velocity, &r.velocity_unit),
            Column::Penetration => (&r.penetration, &r.penetration_unit),
        };
        for (c, u) in [
            (Column::Deflection, &r.deflection_unit),
            (Column::Velocity, &r.velocity_unit),
            (Column::Penetration, &r.penetration_unit),
        ] {
            if c != col {
                if let Some(u) = u {
                    return Err(src.error(u.span(), format!("{what}: the table has no `{}` column", c.key())));
                }
            }
        }
        let Some(xs) = xs else {
            return Err(src.error(
                raw.span(),
                format!("{what}: the characteristic needs `{}` = [...] and `force` = [...]", col.key()),
            ));
        };
        let rot = direction.is_rotation();
        let xdim = match (col, rot) {
            (Column::Velocity, false) => Dimension::SPEED,
            (Column::Velocity, true) => Dimension::FREQUENCY,
            (_, false) => Dimension::LENGTH,
            (_, true) => Dimension::NONE,
        };
        let fdim = if rot { Dimension::MOMENT } else { Dimension::FORCE };
        let xf = self.column_unit(unit, xdim, what)?;
        let ff = self.column_unit(&r.force_unit, fdim, what)?;
        let x: Vec<f64> = xs.get_ref().iter().map(|v| v.get_ref() * xf).collect();
        let y: Vec<f64> = r.force.get_ref().iter().map(|v| v.get_ref() * ff).collect();
        let interpolation = match &r.interpolation {
            None => Interpolation::Linear,
            Some(s) => match s.get_ref().as_str() {
                "linear" => Interpolation::Linear,
                "monotone" => Interpolation::Monotone,
                other => {
                    let hint = super::super::diagnostics::did_you_mean(other, &["linear", "monotone"]);
                    return Err(src.error(
                        s.span(),
                        format!("unknown interpolation '{other}'{hint}: expected 'linear' or 'monotone' (Fritsch-Carlson monotone cubic)"),
                    ));
                }
            },
        };
        let extrapolation = match &r.extrapolation {
            None => Extrapolation::Linear,
            Some(s) => match s.get_ref().as_str() {
                "linear" => Extrapolation::Linear,
                "constant" => Extrapolation::Constant,
                other => {
                    let hint = super::super::diagnostics::did_you_mean(other, &["linear", "constant"]);
                    return Err(src.error(
                        s.span(),
                        format!("unknown extrapolation '{other}'{hint}: expected 'linear' (the end slope) or 'constant' (the end value)"),
                    ));
                }
            },
        };
        Characteristic::new(x, y, interpolation, extrapolation).map_err(|e| {
            let span = match e.index {
                Some(i) => xs.get_ref().get(i).map(|v| v.span()).unwrap_or(xs.span()),
                None => raw.span(),
            };
            src.error(span, format!("{what}: {}", e.message))
        })
    }

    /// A `[[spring]]` or `[[damper]]` with a `characteristic` or a
    /// `series_stiffness`; `coef` is its `k` or `c`, if given.
    pub(super) fn table_element(
        &self,
        re: &RawElement,
        spring: bool,
        coef: Option<&SExpr>,
        place: &Placement,
        pindex: &IndexMap<String, usize>,
    ) -> Result<Vec<SuspensionElement>, ModelError> {
        let src = self.src;
        let what = &place.what;
        let dir = place.direction;
        let key = if spring { "k" } else { "c" };
        if let (Some(c), Some(t)) = (coef, &re.characteristic) {
            let _ = t;
            return Err(src.error(
                c.span(),
                format!("{what}: give `{key}` (a constant rate) or `characteristic` (a table), not both"),
            ));
        }
        if spring {
            if let Some(s) = &re.series_stiffness {
                return Err(src.error(
                    s.span(),
                    format!("{what}: `series_stiffness` is a damper's key (two springs in series are one spring of rate k1 k2 / (k1 + k2))"),
                ));
            }
            let Some(t) = &re.characteristic else {
                let s = re.static_deflection.as_ref().map(|s| s.span()).unwrap_or(re.direction.span());
                return Err(
                    src.error(s, format!("{what}: `static_deflection` belongs to a spring with a `characteristic`"))
                );
            };
            let law = self.characteristic(t, Column::Deflection, dir, what)?;
            let role = if dir.is_rotation() {
                Role::new(Dimension::NONE, "an angle", "rad")
            } else {
                Role::new(Dimension::LENGTH, "a deflection", "m")
            };
            let static_deflection = match &re.static_deflection {
                Some(d) => role_expr!(self, d, pindex, format!("the static deflection of {what}"), role),
                None => Expr::Num(0.0),
            };
            return Ok(place.elements(ElementKind::Spring { law, static_deflection }, &re.source));
        }
        if let Some(d) = &re.static_deflection {
            return Err(src.error(d.span(), format!("{what}: `static_deflection` is a spring's key")));
        }
        let table = match &re.characteristic {
            Some(t) => {
                let law = self.characteristic(t, Column::Velocity, dir, what)?;
                let f0 = law.value(0.0);
                let big = law.forces().iter().fold(0.0f64, |m, y| m.max(y.abs()));
                if f0.abs() > 1e-12 * big {
                    return Err(src.error(
                        t.span(),
                        format!("{what}: a damper's characteristic must give no force at zero velocity (the static position), but f(0) = {f0} N"),
                    ));
                }
                Some((law, t.span()))
            }
            None => None,
        };
        match &re.series_stiffness {
            None => {
                let (law, _) = table.ok_or_else(|| src.error(re.direction.span(), format!("{what} has no `c`")))?;
                Ok(place.elements(ElementKind::Damper { law }, &re.source))
            }
            Some(ks) => {
                let stiffness =
                    role_expr!(self, ks, pindex, format!("the series stiffness of {what}"), Role::rate(true, dir));
                let damper = match (table, coef) {
                    (Some((law, span)), _) => {
                        if !law.strictly_increasing() {
                            return Err(src.error(
                                span,
                                format!("{what}: the damper of a Maxwell element (series_stiffness) must be strictly increasing, with linear extrapolation (its velocity is found from its force)"),
                            ));
                        }
                        Rate::Table(law)
                    }
                    (None, Some(c)) => Rate::Linear(role_expr!(self, c, pindex, what.clone(), Role::rate(false, dir))),
                    (None, None) => {
                        return Err(src.error(
                            ks.span(),
                            format!("{what}: a damper with `series_stiffness` needs `c` or `characteristic`"),
                        ))
                    }
                };
                Ok(place.elements(ElementKind::Maxwell { stiffness, damper }, &re.source))
            }
        }
    }

    /// `[[bump_stop]]` tables.
    pub(super) fn bump_stops(
        &self,
        raws: &[RawBumpStop],
        pindex: &IndexMap<String, usize>,
        bindex: &IndexMap<String, usize>,
        bodies: &[Body],
        warnings: &mut Vec<String>,
        out: &mut Vec<SuspensionElement>,
    ) -> Result<(), ModelError> {
        let src = self.src;
        for r in raws {
            let place = self.placement(
                "bump stop",
                &r.name,
                &r.bodies,
                &r.direction,
                &r.at,
                &r.mirror,
                &r.count,
                pindex,
                bindex,
                bodies,
                warnings,
            )?;
            let what = &place.what;
            let dir = place.direction;
            let role = if dir.is_rotation() {
                Role::new(Dimension::NONE, "an angle", "rad")
            } else {
                Role::new(Dimension::LENGTH, "a clearance", "m")
            };
            let clearance = role_expr!(self, &r.clearance, pindex, format!("the clearance of {what}"), role);
            let law = match (&r.k, &r.characteristic) {
                (Some(k), None) => Rate::Linear(role_expr!(self, k, pindex, what.clone(), Role::rate(true, dir))),
                (None, Some(t)) => {
                    let c = self.characteristic(t, Column::Penetration, dir, what)?;
                    if c.knots()[0] != 0.0 || c.forces()[0] != 0.0 {
                        return Err(src.error(
                            t.span(),
                            format!("{what}: the characteristic must start at penetration 0 with force 0 (the stop's first contact), got ({}, {})", c.knots()[0], c.forces()[0]),
                        ));
                    }
                    if let Some(i) = c.forces().iter().position(|f| *f < 0.0) {
                        return Err(src.error(t.span(), format!("{what}: force {i} is negative; a stop pushes back")));
                    }
                    Rate::Table(c)
                }
                (Some(k), Some(_)) => {
                    return Err(src.error(
                        k.span(),
                        format!("{what}: give `k` (a rate beyond the clearance) or `characteristic`, not both"),
                    ))
                }
                (None, None) => {
                    return Err(src.error(
                        r.direction.span(),
                        format!("{what} needs `k` or `characteristic` (force against penetration)"),
                    ))
                }
            };
            let sides = match &r.sides {
                None => Sides::Both,
                Some(s) => match s.get_ref().as_str() {
                    "both" => Sides::Both,
                    "positive" => Sides::Positive,
                    "negative" => Sides::Negative,
                    other => {
                        return Err(src.error(
                            s.span(),
                            format!(
                                "unknown side '{other}': expected 'both', 'positive' (delta > clearance) or 'negative'"
                            ),
                        ))
                    }
                },
            };
            out.extend(place.elements(ElementKind::BumpStop { clearance, law, sides }, &r.source));
        }
        Ok(())
    }

    /// `[[friction]]` tables; `springs` and `elements` are every element
    /// built so far, for `normal_load_from`.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn frictions(
        &self,
        raws: &[RawFriction],
        pindex: &IndexMap<String, usize>,
        bindex: &IndexMap<String, usize>,
        bodies: &[Body],
        warnings: &mut Vec<String>,
        springs: &[Element],
        elements: &mut Vec<SuspensionElement>,
    ) -> Result<(), ModelError> {
        let src = self.src;
        for r in raws {
            let place = self.placement(
                "friction element",
                &r.name,
                &r.bodies,
                &r.direction,
                &r.at,
                &r.mirror,
                &r.count,
                pindex,
                bindex,
                bodies,
                warnings,
            )?;
            let what = &place.what;
            if place.direction.is_rotation() {
                return Err(src.error(
                    r.direction.span(),
                    format!("{what}: friction acts along x, y or z at its contact point; write a rotational friction (e.g. side bearers in yaw) as translational elements at the bearers"),
                ));
            }
            let mu = role_expr!(self, &r.mu, pindex, format!("the friction coefficient of {what}"), Role::count());
            let normal_load = role_expr!(
                self,
                &r.normal_load,
                pindex,
                format!("the normal load of {what}"),
                Role::new(Dimension::FORCE, "a force", "N")
            );
            let velocity_scale = match &r.velocity_scale {
                Some(v) => role_expr!(
                    self,
                    v,
                    pindex,
                    format!("the velocity scale of {what}"),
                    Role::new(Dimension::SPEED, "a velocity", "m/s")
                ),
                None => Expr::Num(DEFAULT_VELOCITY_SCALE),
            };
            let from = match (&r.normal_load_from, &r.normal_load_factor) {
                (None, Some(f)) => {
                    return Err(
                        src.error(f.span(), format!("{what}: `normal_load_factor` goes with `normal_load_from`"))
                    )
                }
                (None, None) => None,
                (Some(n), f) => {
                    let factor = match f {
                        Some(f) => {
                            role_expr!(self, f, pindex, format!("the normal load factor of {what}"), Role::count())
                        }
                        None => Expr::Num(1.0),
                    };
                    Some((self.normal_source(n, springs, elements, place.points.len(), what)?, factor))
                }
            };
            let kind = |k: usize| ElementKind::Friction {
                mu: mu.clone(),
                normal_load: normal_load.clone(),
                normal_from: from.as_ref().map(|(v, f)| (v[k.min(v.len() - 1)].clone(), f.clone())),
                velocity_scale: velocity_scale.clone(),
            };
            for (k, e) in place.elements(kind(0), &r.source).into_iter().enumerate() {
                elements.push(SuspensionElement { kind: kind(k), ..e });
            }
        }
        Ok(())
    }

    /// The element copies named `name` whose force loads a friction with
    /// `copies` copies: one (shared) or as many as the friction has.
    fn normal_source(
        &self,
        name: &SName,
        springs: &[Element],
        elements: &[SuspensionElement],
        copies: usize,
        what: &str,
    ) -> Result<Vec<NormalLoadFrom>, ModelError> {
        let n = name.get_ref();
        let mut found: Vec<NormalLoadFrom> =
            springs.iter().enumerate().filter(|(_, s)| s.name == *n).map(|(i, _)| NormalLoadFrom::Spring(i)).collect();
        found.extend(
            elements
                .iter()
                .enumerate()
                .filter(|(_, e)| e.name == *n && !matches!(e.kind, ElementKind::Friction { .. }))
                .map(|(i, _)| NormalLoadFrom::Element(i)),
        );
        if found.is_empty() {
            let mut names: Vec<&str> = springs.iter().map(|s| s.name.as_str()).collect();
            names.extend(elements.iter().map(|e| e.name.as_str()));
            names.dedup();
            let hint = super::super::diagnostics::did_you_mean(n, &names);
            return Err(self.src.error(
                name.span(),
                format!("{what}: normal_load_from names '{n}', which is no [[spring]] or element with a force{hint}"),
            ));
        }
        if found.len() != 1 && found.len() != copies {
            return Err(self.src.error(
                name.span(),
                format!(
                    "{what}: '{n}' has {} copies (mirror) and the friction {copies}: they must match, or the source must be one element",
                    found.len()
                ),
            ));
        }
        Ok(found)
    }

    /// `[[air_spring]]` tables: the vertical three-parameter model
    /// (docs/suspension.md, "Air spring") as a static spring `k1` and a
    /// Maxwell branch `(k2, c)`, and the bellows' shear stiffness
    /// (and damping) laterally and longitudinally.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn air_springs(
        &self,
        raws: &[RawAirSpring],
        pindex: &IndexMap<String, usize>,
        bindex: &IndexMap<String, usize>,
        bodies: &[Body],
        warnings: &mut Vec<String>,
        springs: &mut Vec<Element>,
        dampers: &mut Vec<Element>,
        elements: &mut Vec<SuspensionElement>,
    ) -> Result<(), ModelError> {
        let src = self.src;
        for r in raws {
            let vertical: SName = Spanned::new(r.bodies.span(), "z".to_string());
            let place = self.placement(
                "air spring",
                &r.name,
                &r.bodies,
                &vertical,
                &r.at,
                &r.mirror,
                &r.count,
                pindex,
                bindex,
                bodies,
                warnings,
            )?;
            let what = place.what.clone();
            let z = DofKind::Z;
            let direct = [&r.k1, &r.k2, &r.c];
            let physical = [
                &r.area,
                &r.pressure,
                &r.bag_volume,
                &r.reservoir_volume,
                &r.polytropic_index,
                &r.area_gradient,
                &r.orifice_resistance,
                &r.atmospheric_pressure,
            ];
            let first = |v: &[&Option<SExpr>]| v.iter().find_map(|x| x.as_ref().map(|e| e.span()));
            let (k1, branch) = match (first(&direct), first(&physical)) {
                (Some(_), Some(p)) => {
                    return Err(src.error(
                        p,
                        format!("{what}: give the three parameters k1, k2, c or the physical data (area, pressure, volumes, orifice), not both"),
                    ))
                }
                (Some(_), None) => {
                    let Some(k1) = &r.k1 else {
                        return Err(src.error(r.bodies.span(), format!("{what}: `k2` and `c` need `k1`, the static stiffness")));
                    };
                    let k1 = role_expr!(self, k1, pindex, format!("k1 of {what}"), Role::rate(true, z));
                    let branch = match (&r.k2, &r.c) {
                        (Some(k2), Some(c)) => Some((
                            role_expr!(self, k2, pindex, format!("k2 of {what}"), Role::rate(true, z)),
                            role_expr!(self, c, pindex, format!("c of {what}"), Role::rate(false, z)),
                        )),
                        (None, None) => None,
                        (Some(s), None) | (None, Some(s)) => {
                            return Err(src.error(s.span(), format!("{what}: `k2` and `c` go together (the reservoir branch)")))
                        }
                    };
                    (k1, branch)
                }
                (None, Some(_)) => self.air_physics(r, pindex, &what)?,
                (None, None) => {
                    return Err(src.error(
                        r.bodies.span(),
                        format!("{what}: give k1 (and k2, c), or area, pressure, bag_volume, polytropic_index (and reservoir_volume, orifice_resistance)"),
                    ))
                }
            };
            springs.extend(place.linear(&format!("{} (vertical, static)", place.name), z, k1));
            if let Some((k2, c)) = branch {
                let p = Placement { name: format!("{} (vertical, reservoir)", place.name), ..place.clone() };
                elements.extend(p.elements(ElementKind::Maxwell { stiffness: k2, damper: Rate::Linear(c) }, &r.source));
            }
            let ky = role_expr!(
                self,
                &r.lateral_stiffness,
                pindex,
                format!("the lateral stiffness of {what}"),
                Role::rate(true, DofKind::Y)
            );
            for (d, word) in [(DofKind::Y, "lateral"), (DofKind::X, "longitudinal")] {
                springs.extend(place.linear(&format!("{} ({word})", place.name), d, ky.clone()));
            }
            if let Some(cy) = &r.lateral_damping {
                let cy = role_expr!(
                    self,
                    cy,
                    pindex,
                    format!("the lateral damping of {what}"),
                    Role::rate(false, DofKind::Y)
                );
                for (d, word) in [(DofKind::Y, "lateral"), (DofKind::X, "longitudinal")] {
                    dampers.extend(place.linear(&format!("{} ({word})", place.name), d, cy.clone()));
                }
            }
        }
        Ok(())
    }

    /// k1 and the branch (k2, c) of an air spring from its physical data
    /// (docs/suspension.md, "Air spring"): bag stiffness `k_b = n p_a A^2 /
    /// V_b`, reservoir `k_r = n p_a A^2 / V_r`, effective-area term `k_a =
    /// p dA/dz`, orifice `c_o = R A^2`, `p_a = p + p_atm`; then `k1 = k_a +
    /// k_b k_r / (k_b + k_r)`, `k2 = k_b^2 / (k_b + k_r)`, `c = c_o k_b^2 /
    /// (k_b + k_r)^2`.
    fn air_physics(
        &self,
        r: &RawAirSpring,
        pindex: &IndexMap<String, usize>,
        what: &str,
    ) -> Result<(Expr, Option<(Expr, Expr)>), ModelError> {
        let src = self.src;
        fn need<'a>(
            src: &crate::model::Source,
            r: &RawAirSpring,
            v: &'a Option<SExpr>,
            key: &str,
            what: &str,
        ) -> Result<&'a SExpr, ModelError> {
            v.as_ref().ok_or_else(|| src.error(r.bodies.span(), format!("{what}: the physical model needs `{key}`")))
        }
        let need = |v, key| need(src, r, v, key, what);
        let dim = |kg, m, s| Dimension::new(kg, m, s);
        let area = need(&r.area, "area")?;
        let area =
            role_expr!(self, area, pindex, format!("the area of {what}"), Role::new(dim(0, 2, 0), "an area", "m^2"));
        let p = need(&r.pressure, "pressure")?;
        let p = role_expr!(
            self,
            p,
            pindex,
            format!("the gauge pressure of {what}"),
            Role::new(dim(1, -1, -2), "a pressure", "Pa")
        );
        let vb = need(&r.bag_volume, "bag_volume")?;
        let vol = || Role::new(dim(0, 3, 0), "a volume", "m^3");
        let vb = role_expr!(self, vb, pindex, format!("the bag volume of {what}"), vol());
        let n = need(&r.polytropic_index, "polytropic_index")?;
        let n = role_expr!(self, n, pindex, format!("the polytropic index of {what}"), Role::count());
        let p_atm = match &r.atmospheric_pressure {
            Some(a) => role_expr!(
                self,
                a,
                pindex,
                format!("the atmospheric pressure of {what}"),
                Role::new(dim(1, -1, -2), "a pressure", "Pa")
            ),
            None => Expr::Num(STANDARD_ATMOSPHERE_PA),
        };
        let ka = match &r.area_gradient {
            Some(g) => Expr::mul(vec![
                p.clone(),
                role_expr!(
                    self,
                    g,
                    pindex,
                    format!("the area gradient of {what}"),
                    Role::new(Dimension::LENGTH, "an area per deflection", "m")
                ),
            ]),
            None => Expr::Num(0.0),
        };
        let pa = Expr::add(vec![p, p_atm]);
        let a2 = Expr::pow(area.clone(), Expr::Num(2.0));
        let kb = Expr::div(Expr::mul(vec![n.clone(), pa.clone(), a2.clone()]), vb);
        match (&r.reservoir_volume, &r.orifice_resistance) {
            (None, None) => Ok((Expr::add(vec![ka, kb]).simplify(), None)),
            (Some(vr), Some(ro)) => {
                let vr = role_expr!(self, vr, pindex, format!("the reservoir volume of {what}"), vol());
                let ro = role_expr!(
                    self,
                    ro,
                    pindex,
                    format!("the orifice resistance of {what}"),
                    Role::new(dim(1, -4, -1), "a pressure loss per volume flow", "Pa s/m^3")
                );
                let kr = Expr::div(Expr::mul(vec![n, pa, a2.clone()]), vr);
                let sum = Expr::add(vec![kb.clone(), kr.clone()]);
                let k1 = Expr::add(vec![ka, Expr::div(Expr::mul(vec![kb.clone(), kr]), sum.clone())]);
                let k2 = Expr::div(Expr::pow(kb.clone(), Expr::Num(2.0)), sum.clone());
                let c =
                    Expr::div(Expr::mul(vec![ro, a2, Expr::pow(kb, Expr::Num(2.0))]), Expr::pow(sum, Expr::Num(2.0)));
                Ok((k1.simplify(), Some((k2.simplify(), c.simplify()))))
            }
            (Some(s), None) | (None, Some(s)) => Err(src.error(
                s.span(),
                format!(
                    "{what}: `reservoir_volume` and `orifice_resistance` go together (a reservoir behind an orifice)"
                ),
            )),
        }
    }
}

/// The default velocity scale of a friction element's regularisation [m/s].
pub const DEFAULT_VELOCITY_SCALE: f64 = 1e-3;

/// The standard atmosphere [Pa] (ISO 2533:1975), the default ambient pressure of an air spring.
pub const STANDARD_ATMOSPHERE_PA: f64 = 101_325.0;

#[cfg(test)]
mod tests {
    use crate::model::elements::{ElementKind, Rate, Sides};
    use crate::model::{Model, ModelError};

    const BASE: &str = r#"
[model]
name = "one"

[parameters]
m = { value = 1000, unit = "kg", source = "test" }
k = { value = 1e6, unit = "N/m", source = "test" }
c = { value = 2e4, unit = "N s/m", source = "test" }
ks = { value = 5e6, unit = "N/m", source = "test" }

[[body]]
name = "b"
mass = "m"
dofs = ["y"]

[[spring]]
name = "main"
bodies = ["b", "ground"]
at = {}
direction = "y"
k = "k"
"#;

    fn model(extra: &str) -> Result<Model, ModelError> {
        Model::from_str(&format!("{BASE}{extra}"), "one.toml")
    }

    fn err(extra: &str) -> (String, usize) {
        let e = model(extra).expect_err("must fail");
        let line = e.location().map(|l| l.line).unwrap_or(0);
        (e.to_string(), line)
    }

    /// Line of `needle` in the combined file (1-based).
    fn line_of(extra: &str, needle: &str) -> usize {
        format!("{BASE}{extra}").lines().position(|l| l.contains(needle)).expect("needle") + 1
    }

    #[test]
    fn every_element_kind_builds() {
        let m = model(
            r#"
[[damper]]
name = "maxwell"
bodies = ["b", "ground"]
at = {}
direction = "y"
c = "c"
series_stiffness = "ks"

[[damper]]
name = "knee"
bodies = ["b", "ground"]
at = {}
direction = "y"
characteristic = { velocity = [-0.3, -0.05, 0, 0.05, 0.3], force = [-12, -10, 0, 10, 12], force_unit = "kN", interpolation = "monotone" }

[[bump_stop]]
name = "stop"
bodies = ["b", "ground"]
at = {}
direction = "y"
clearance = 0.02
characteristic = { penetration = [0, 5, 10], penetration_unit = "mm", force = [0, 1, 5], force_unit = "kN" }
sides = "positive"

[[friction]]
name = "wedge"
bodies = ["b", "ground"]
at = {}
direction = "y"
mu = 0.3
normal_load = 1000
normal_load_from = "main"
normal_load_factor = 0.5
velocity_scale = 0.001

[[air_spring]]
name = "air"
bodies = ["b", "ground"]
at = {}
area = 0.2
pressure = 4e5
bag_volume = 0.05
reservoir_volume = 0.1
polytropic_index = 1.4
orifice_resistance = 1e6
lateral_stiffness = 2e5
"#,
        )
        .expect("model");
        assert_eq!(m.elements.len(), 5, "maxwell, knee, air reservoir, stop, wedge");
        assert_eq!(m.ninternal(), 2);
        assert_eq!(m.nstate(), 4);
        assert_eq!(m.internal_names(), vec!["z[maxwell]", "z[air (vertical, reservoir)]"]);
        assert!(m.has_nonlinear_elements());
        let ElementKind::BumpStop { law: Rate::Table(t), sides, .. } = &m.elements[3].kind else { panic!("stop") };
        assert_eq!((t.knots()[1], t.forces()[2], *sides), (0.005, 5000.0, Sides::Positive));
        // The air spring: static vertical spring, lateral and longitudinal shear.
        let names: Vec<&str> = m.springs.iter().map(|s| s.name.as_str()).collect();
        assert_eq!(names, vec!["main", "air (vertical, static)", "air (lateral)", "air (longitudinal)"]);
        // k1 = n p_a A^2 / (V_b + V_r), the static stiffness with the
        // reservoir connected (no area gradient): 1.4 * 501325 * 0.04 / 0.15.
        let v = m.parameter_values(&[]).expect("values");
        let lookup = |n: &str| m.parameter_index(n).map(|j| v[j]);
        let k1 = m.springs[1].coefficient.eval(&lookup).expect("k1");
        assert!((k1 - 1.4 * 501_325.0 * 0.04 / 0.15).abs() < 1e-9 * k1, "{k1}");
    }

    #[test]
    fn errors_point_at_the_place() {
        let table = r#"
[[damper]]
name = "d"
bodies = ["b", "ground"]
at = {}
direction = "y"
characteristic = { velocity = [0, 0.1, 0.1], force = [0, 1, 2] }
"#;
        let (e, line) = err(table);
        assert!(e.contains("does not increase"), "{e}");
        assert_eq!(line, line_of(table, "characteristic"));
        let (e, _) = err(&table.replace("[0, 0.1, 0.1], force = [0, 1, 2]", "[-0.1, 0.1], force = [1, 2]"));
        assert!(e.contains("no force at zero velocity"), "{e}");
        let (e, _) = err(&table.replace("force = [0, 1, 2] }", "force = [0, 1, 2], interpolation = \"monotonic\" }"));
        assert!(e.contains("unknown interpolation 'monotonic'") && e.contains("did you mean 'monotone'"), "{e}");
        let (e, _) = err(&table.replace("velocity = ", "deflection = "));
        assert!(e.contains("force against `velocity`, not `deflection`"), "{e}");
        let maxwell = r#"
[[damper]]
name = "md"
bodies = ["b", "ground"]
at = {}
direction = "y"
c = "c"
series_stiffness = "c"
"#;
        let (e, line) = err(maxwell);
        assert!(e.contains("series stiffness") && e.contains("N/m"), "{e}");
        assert_eq!(line, line_of(maxwell, "series_stiffness"));
        let (e, _) = err(&maxwell.replace("[[damper]]", "[[spring]]").replace("c = \"c\"", "k = \"k\""));
        assert!(e.contains("`series_stiffness` is a damper's key"), "{e}");
        let stop = r#"
[[bump_stop]]
bodies = ["b", "ground"]
at = {}
direction = "y"
clearance = "m"
k = "k"
"#;
        let (e, _) = err(stop);
        assert!(e.contains("clearance") && e.contains("kg"), "{e}");
        let (e, _) = err(&stop
            .replace("k = \"k\"", "characteristic = { penetration = [1, 2], force = [0, 1] }")
            .replace("\"m\"", "0.01"));
        assert!(e.contains("start at penetration 0 with force 0"), "{e}");
        let fr = r#"
[[friction]]
bodies = ["b", "ground"]
at = {}
direction = "y"
mu = 0.3
normal_load = 1000
normal_load_from = "mian"
"#;
        let (e, line) = err(fr);
        assert!(e.contains("no [[spring]] or element") && e.contains("did you mean 'main'"), "{e}");
        assert_eq!(line, line_of(fr, "normal_load_from"));
        let air = r#"
[[air_spring]]
bodies = ["b", "ground"]
at = {}
k1 = "k"
area = 0.1
lateral_stiffness = "k"
"#;
        let (e, _) = err(air);
        assert!(e.contains("not both"), "{e}");
    }

    /// `series_stiffness = "inf"` is the plain damper, to the last bit.
    #[test]
    fn infinite_series_stiffness_is_the_plain_damper() {
        let d = "\n[[damper]]\nname = \"d\"\nbodies = [\"b\", \"ground\"]\nat = {}\ndirection = \"y\"\nc = \"c\"\n";
        let plain = model(d).expect("plain");
        let inf = model(&format!("{d}series_stiffness = \"inf\"\n")).expect("inf");
        assert!(inf.elements.is_empty());
        assert_eq!(inf.dampers.len(), 1);
        assert_eq!(inf.dampers[0].coefficient, plain.dampers[0].coefficient);
    }
}

#[cfg(test)]
mod anti_roll_bar {
    use crate::assemble::SymbolicSystem;
    use crate::model::Model;

    /// An anti-roll bar is a rotational spring between two bodies: its
    /// deflection is the difference of their roll angles, so it adds
    /// `k [1 -1; -1 1]` on the two roll DOFs (docs/model-format.md).
    #[test]
    fn a_rotational_spring_between_two_bodies_is_an_anti_roll_bar() {
        let src = r#"
[model]
name = "arb"
[parameters]
m = { value = 1000, unit = "kg", source = "test" }
J = { value = 500, unit = "kg m^2", source = "test" }
k_arb = { value = 2e6, unit = "N m/rad", source = "test" }
[[body]]
name = "c"
mass = "m"
inertia = { roll = "J" }
dofs = ["roll"]
[[body]]
name = "b"
mass = "m"
inertia = { roll = "J" }
dofs = ["roll"]
[[spring]]
name = "anti-roll bar"
bodies = ["c", "b"]
direction = "roll"
k = "k_arb"
"#;
        let m = Model::from_str(src, "arb.toml").expect("model");
        let s = SymbolicSystem::new(&m);
        let v = m.parameter_values(&[]).expect("values");
        let lookup = |n: &str| m.parameter_index(n).map(|j| v[j]);
        let k = |i, j| s.k_susp.get(i, j).eval(&lookup).expect("entry");
        assert_eq!([k(0, 0), k(0, 1), k(1, 0), k(1, 1)], [2e6, -2e6, -2e6, 2e6]);
    }
}
