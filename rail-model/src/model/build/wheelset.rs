//! `[[wheelset]]`: the built-in linear wheel-rail contact element.
//!
//! One table names wheelset bodies (each with the `y` and `yaw` DOFs) and
//! the contact data; this module writes, once for every model, the linear
//! creep and gravitational forces that a hand-typed `[[contact]]` would
//! hold, and splits them into the same [`ContactForce`] IR entries (same
//! states, same input `u` per body, same `linear_in` split), so that the
//! runtime assembly and the compile-time generator see no difference.
//!
//! The forces, derived in docs/theory-contact.md section 7 (frame x forward,
//! y right, z down; `rel = y - u` the wheelset's lateral displacement
//! relative to the track, `u` the track's lateral irregularity [m]):
//!
//! ```text
//! F_y = -2 f22 (dy/v - psi) - 2 f23 (dpsi/v - (epsilon - sigma) rel/(r0 l_0))
//!       - W epsilon rel / l_0                                    (gravitational_lateral)
//! M_z = -2 f11 l_0 (l_0 dpsi/v + lambda_e rel/r0) + 2 f23 (dy/v - psi)
//!       - 2 f33 (dpsi/v - (epsilon - sigma) rel/(r0 l_0))
//!       + W l_0 delta_0 (psi - du/v)                              (gravitational_yaw)
//! ```
//!
//! F_y [N] and M_z [N m] act on the wheelset from both rails; f11, f22 [N],
//! f23 [N m], f33 [N m^2] per wheel; W [N] the axle load; lambda_e, sigma,
//! epsilon, delta_0 dimensionless; l_0, r0 [m]; v [m/s].
//!
//! A wheelset body with the `z` or `roll` DOF stands on its rails through
//! the vertical contact stiffness `k_v` (and damping `c_v`) of each wheel,
//! excited by the vertical profile `u_z` and the cross-level `u_c` of its
//! rails (docs/theory-contact.md section 7.7):
//!
//! ```text
//! F_z = -2 k_v (z - u_z) - 2 c_v (dz - du_z)
//! M_x = -2 k_v l_0^2 (phi - u_c/(2 l_0)) - 2 c_v l_0^2 (dphi - du_c/(2 l_0)) - r0 F_y
//! F_y += W u_c / (2 l_0)                     (roll DOF, gravitational_lateral)
//! ```
//!
//! The last term is the lateral part of the normal forces on rails tilted by
//! the cross-level. Wheelsets with neither DOF get no vertical input: the
//! lateral models keep the one input `u` they always had.

use super::super::diagnostics::ModelError;
use super::super::ir::{
    Body, ContactForce, Dof, DofKind, FlangeData, Input, StateRef, TrackChannel, WheelsetElement, WheelsetProfiles,
};
use super::super::schema::{RawProfiles, RawWheelset, SExpr, SName};
use super::{Builder, Scope};
use crate::profile::{self, ProfileKind, ProfileOptions, TrackGeometry, WheelsetGeometry};
use crate::symbolic::{linear_in, Expr, Func};
use indexmap::IndexMap;

/// The state and input symbols a wheelset force is written in.
const VARS: [&str; 14] = ["y", "psi", "dy", "dpsi", "z", "dz", "phi", "dphi", "u", "du", "u_z", "du_z", "u_c", "du_c"];

/// A length in mm rounded to 1 nm for messages (a unit conversion leaves
/// 476.00000000000006).
/// The contact data of one `[[wheelset]]` table, as expressions in the parameters.
struct Data {
    lambda_e: Expr,
    l_0: Expr,
    r0: Expr,
    f11: Expr,
    f22: Expr,
    f23: Expr,
    f33: Expr,
    sigma: Expr,
    epsilon: Expr,
    delta_0: Expr,
    /// The axle load W [N] when a gravitational stiffness is wanted.
    axle_load: Option<Expr>,
    lateral: bool,
    yaw: bool,
    /// Vertical contact stiffness and damping per wheel, where given.
    vertical_stiffness: Option<Expr>,
    vertical_damping: Option<Expr>,
    flange: Option<FlangeData>,
}

impl Data {
    /// The lateral force F_y and yaw moment M_z on one wheelset (module docs).
    fn forces(&self) -> (Expr, Expr) {
        let s = Expr::sym;
        let n = Expr::Num;
        let v = || s("v");
        let rel = || Expr::sub(s("y"), s("u"));
        // Lateral creepage, the same on both wheels.
        let xi_y = || Expr::sub(Expr::div(s("dy"), v()), s("psi"));
        // Half the sum of the two wheels' spin creepages [1/m].
        let spin = || {
            Expr::sub(
                Expr::div(s("dpsi"), v()),
                Expr::div(
                    Expr::mul(vec![Expr::sub(self.epsilon.clone(), self.sigma.clone()), rel()]),
                    Expr::mul(vec![self.r0.clone(), self.l_0.clone()]),
                ),
            )
        };
        // The right wheel's longitudinal creepage is minus this, the left's plus.
        let xi_x = Expr::add(vec![
            Expr::div(Expr::mul(vec![self.l_0.clone(), s("dpsi")]), v()),
            Expr::div(Expr::mul(vec![self.lambda_e.clone(), rel()]), self.r0.clone()),
        ]);
        let mut fy = vec![
            Expr::mul(vec![n(-2.0), self.f22.clone(), xi_y()]),
            Expr::mul(vec![n(-2.0), self.f23.clone(), spin()]),
        ];
        let mut mz = vec![
            Expr::mul(vec![n(-2.0), self.f11.clone(), self.l_0.clone(), xi_x]),
            Expr::mul(vec![n(2.0), self.f23.clone(), xi_y()]),
            Expr::mul(vec![n(-2.0), self.f33.clone(), spin()]),
        ];
        if let Some(w) = &self.axle_load {
            if self.lateral {
                fy.push(Expr::neg(Expr::div(
                    Expr::mul(vec![w.clone(), self.epsilon.clone(), rel()]),
                    self.l_0.clone(),
                )));
            }
            if self.yaw {
                // Yaw relative to the track, whose direction is du/dx = du/v.
                let yaw_rel = Expr::sub(s("psi"), Expr::div(s("du"), v()));
                mz.push(Expr::mul(vec![w.clone(), self.l_0.clone(), self.delta_0.clone(), yaw_rel]));
            }
        }
        (Expr::add(fy), Expr::add(mz))
    }

    /// The vertical force F_z and the roll moment M_x from the vertical
    /// contact (module docs), and the cross-level's lateral term (added to
    /// F_y when the body has the roll DOF).
    fn vertical(&self) -> (Expr, Expr, Expr) {
        let s = Expr::sym;
        let n = Expr::Num;
        let k = self.vertical_stiffness.clone().unwrap_or(n(0.0));
        let c = self.vertical_damping.clone().unwrap_or(n(0.0));
        let fz = Expr::add(vec![
            Expr::mul(vec![n(-2.0), k.clone(), Expr::sub(s("z"), s("u_z"))]),
            Expr::mul(vec![n(-2.0), c.clone(), Expr::sub(s("dz"), s("du_z"))]),
        ]);
        let two_l = || Expr::mul(vec![n(2.0), self.l_0.clone()]);
        let l2 = Expr::pow(self.l_0.clone(), n(2.0));
        let mx = Expr::add(vec![
            Expr::mul(vec![n(-2.0), k, l2.clone(), Expr::sub(s("phi"), Expr::div(s("u_c"), two_l()))]),
            Expr::mul(vec![n(-2.0), c, l2, Expr::sub(s("dphi"), Expr::div(s("du_c"), two_l()))]),
        ]);
        let fy_c = match (&self.axle_load, self.lateral) {
            (Some(w), true) => Expr::div(Expr::mul(vec![w.clone(), s("u_c")]), two_l()),
            _ => n(0.0),
        };
        (fz, mx, fy_c)
    }
}

impl Builder<'_> {
    /// Expands every `[[wheelset]]` table into contact forces on the `y`
    /// and `yaw` DOFs of its bodies, allocating each body's input `u` in
    /// first-appearance order as the `[[contact]]` path does.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn wheelsets(
        &self,
        raws: &[RawWheelset],
        pindex: &IndexMap<String, usize>,
        bindex: &IndexMap<String, usize>,
        bodies: &[Body],
        dofs: &[Dof],
        inputs: &mut Vec<Input>,
        contacts: &mut Vec<ContactForce>,
        elements: &mut Vec<WheelsetElement>,
    ) -> Result<(), ModelError> {
        let src = self.src;
        let mut used: Vec<usize> = Vec::new();
        for rw in raws {
            let data = self.wheelset_data(rw, pindex)?;
            let profiles = rw.profiles.as_ref().map(|p| self.wheelset_profiles(p.get_ref())).transpose()?;
            if let (Some(p), None) = (&rw.profiles, &data.axle_load) {
                return Err(src.error(
                    p.span(),
                    "`profiles` needs the axle load the rails carry: give `axle_load` (W, both wheels) or `normal_load` (N, one wheel)",
                ));
            }
            let (fy_plane, mz) = data.forces();
            let (fz, mx, fy_c) = data.vertical();
            let name = rw.name.clone().unwrap_or_else(|| "wheelset".into());
            if rw.bodies.get_ref().is_empty() {
                return Err(src.error(rw.bodies.span(), "a [[wheelset]] lists no bodies"));
            }
            for bname in rw.bodies.get_ref() {
                let Some(bi) = self.body_ref(bname, bindex)? else {
                    return Err(src.error(bname.span(), "a wheelset is a body, not 'ground'"));
                };
                if used.contains(&bi) {
                    return Err(src.error(
                        bname.span(),
                        format!("body '{}' is already a wheelset: its contact would count twice", bname.get_ref()),
                    ));
                }
                used.push(bi);
                let b = &bodies[bi];
                let dof_of = |k: DofKind| dofs.iter().position(|d| d.body == bi && d.kind == k);
                let (Some(y), Some(yaw)) = (dof_of(DofKind::Y), dof_of(DofKind::Yaw)) else {
                    return Err(src.error(
                        bname.span(),
                        format!(
                            "wheelset body '{}' needs the y and yaw DOFs (its dofs: {})",
                            b.name,
                            b.dofs.iter().map(|d| d.key()).collect::<Vec<_>>().join(", ")
                        ),
                    ));
                };
                let (z, roll) = (dof_of(DofKind::Z), dof_of(DofKind::Roll));
                if (z.is_some() || roll.is_some()) && data.vertical_stiffness.is_none() {
                    return Err(src.error(
                        bname.span(),
                        format!(
                            "wheelset body '{}' has the {} DOF: give its vertical contact stiffness per wheel, `vertical_stiffness` (N/m), or the Hertz inputs `hertz = {{ R_w, R_r, E, nu }}` and a load, which compute it (hertz_stiffness)",
                            b.name,
                            if z.is_some() { "z" } else { "roll" }
                        ),
                    ));
                }
                let fy =
                    if roll.is_some() { Expr::add(vec![fy_plane.clone(), fy_c.clone()]) } else { fy_plane.clone() };
                // The rails' lateral forces act at rail level, r0 below the
                // centre: their roll moment -r0 F_y (a roll DOF only).
                let mx_total =
                    Expr::add(vec![mx.clone(), Expr::mul(vec![Expr::Num(-1.0), data.r0.clone(), fy.clone()])]);
                let mut forces = vec![(y, DofKind::Y, &fy), (yaw, DofKind::Yaw, &mz)];
                if let Some(z) = z {
                    forces.push((z, DofKind::Z, &fz));
                }
                if let Some(r) = roll {
                    forces.push((r, DofKind::Roll, &mx_total));
                }
                elements.push(WheelsetElement {
                    name: name.clone(),
                    body: bi,
                    lambda_e: data.lambda_e.clone(),
                    l_0: data.l_0.clone(),
                    r0: data.r0.clone(),
                    f11: data.f11.clone(),
                    f22: data.f22.clone(),
                    f23: data.f23.clone(),
                    f33: data.f33.clone(),
                    sigma: data.sigma.clone(),
                    epsilon: data.epsilon.clone(),
                    delta_0: data.delta_0.clone(),
                    axle_load: data.axle_load.clone(),
                    gravitational_lateral: data.lateral,
                    gravitational_yaw: data.yaw,
                    vertical_stiffness: data.vertical_stiffness.clone(),
                    vertical_damping: data.vertical_damping.clone(),
                    flange: data.flange.clone(),
                    profiles: profiles.clone(),
                    location: src.location(bname.span().start),
                });
                for (target, kind, e) in forces {
                    let lin = linear_in(e, &VARS).map_err(|nl| {
                        src.error(
                            bname.span(),
                            format!(
                                "wheelset '{name}': the force on {}.{} is not linear: its coefficient of '{}' is '{}'",
                                b.name,
                                kind.key(),
                                nl.variable,
                                nl.coefficient
                            ),
                        )
                    })?;
                    let mut terms = Vec::new();
                    for (var, coeff) in lin.terms {
                        let r = match (var.as_str(), z, roll) {
                            ("y", _, _) => StateRef::Displacement(y),
                            ("psi", _, _) => StateRef::Displacement(yaw),
                            ("dy", _, _) => StateRef::Rate(y),
                            ("dpsi", _, _) => StateRef::Rate(yaw),
                            ("z", Some(z), _) => StateRef::Displacement(z),
                            ("dz", Some(z), _) => StateRef::Rate(z),
                            ("phi", _, Some(r)) => StateRef::Displacement(r),
                            ("dphi", _, Some(r)) => StateRef::Rate(r),
                            (other, _, _) => match TrackChannel::of_symbol(other) {
                                Some((channel, rate)) => super::input_ref(inputs, bi, &b.name, channel, rate),
                                None => continue,
                            },
                        };
                        terms.push((r, coeff));
                    }
                    contacts.push(ContactForce {
                        name: name.clone(),
                        dof: target,
                        terms,
                        text: format!("{e}"),
                        source: Some(rw.source.clone().map_or_else(
                            || "[[wheelset]] element (docs/theory-contact.md section 7)".to_string(),
                            |s| format!("{s}; [[wheelset]] element (docs/theory-contact.md section 7)"),
                        )),
                        location: src.location(bname.span().start),
                    });
                }
            }
        }
        Ok(())
    }

    /// The profile pair of `profiles = { ... }`, loaded (built-in names or
    /// files relative to the model file) and placed on the track, with the
    /// defaults of `rail contact` (1435 mm gauge at 14 mm, 1:40, 1360 mm
    /// back-to-back, flange back -70 mm, radius 460 mm, FASTSIM).
    fn wheelset_profiles(&self, p: &RawProfiles) -> Result<WheelsetProfiles, ModelError> {
        let src = self.src;
        let mm = |v: &Option<SName>, default: f64, what: &str| -> Result<f64, ModelError> {
            match v {
                None => Ok(default),
                Some(s) => crate::units::parse_length(s.get_ref())
                    .map(|m| m * 1e3)
                    .map_err(|e| src.error(s.span(), format!("profiles `{what}`: {e}"))),
            }
        };
        let (td, wd) = (TrackGeometry::default(), WheelsetGeometry::default());
        let inclination = match &p.inclination {
            None => td.inclination,
            Some(s) => crate::units::parse_ratio(s.get_ref())
                .map(f64::atan)
                .map_err(|e| src.error(s.span(), format!("profiles `inclination`: {e}")))?,
        };
        let track = TrackGeometry {
            gauge: mm(&p.gauge, td.gauge, "gauge")?,
            gauge_height: mm(&p.gauge_height, td.gauge_height, "gauge_height")?,
            inclination,
        };
        let radius = mm(&p.radius, wd.nominal_radius[0], "radius")?;
        let wheelset = WheelsetGeometry {
            back_to_back: mm(&p.back_to_back, wd.back_to_back, "back_to_back")?,
            flange_back: mm(&p.flange_back, wd.flange_back, "flange_back")?,
            nominal_radius: [mm(&p.left_radius, radius, "left_radius")?, mm(&p.right_radius, radius, "right_radius")?],
        };
        let opts = ProfileOptions { mirror_z: p.mirror_z.unwrap_or(false), ..ProfileOptions::default() };
        let load = |s: &SName, kind: ProfileKind| {
            profile::load(s.get_ref(), self.base, Some(kind), &opts)
                .map_err(|e| src.error(s.span(), format!("profiles: {}", e.brief())))
        };
        let wheels = [
            load(p.left_wheel.as_ref().unwrap_or(&p.wheel), ProfileKind::Wheel)?,
            load(p.right_wheel.as_ref().unwrap_or(&p.wheel), ProfileKind::Wheel)?,
        ];
        let rails = [
            load(p.left_rail.as_ref().unwrap_or(&p.rail), ProfileKind::Rail)?,
            load(p.right_rail.as_ref().unwrap_or(&p.rail), ProfileKind::Rail)?,
        ];
        let creep_law = match &p.creep {
            None => "fastsim".to_string(),
            Some(c) => crate::model::creep_law_name(c.get_ref())
                .map_err(|m| src.error(c.span(), format!("profiles `creep`: {m}")))?,
        };
        let [left, right] = &wheels;
        WheelsetProfiles::place([left, right], rails, track, wheelset, creep_law, opts)
            .map_err(|e| src.error(p.wheel.span(), format!("profiles: {e}")))
    }

    /// The table's keys as expressions in the parameters, with the defaults
    /// and the either-or rules of docs/model-format.md.
    fn wheelset_data(&self, rw: &RawWheelset, pindex: &IndexMap<String, usize>) -> Result<Data, ModelError> {
        let src = self.src;
        let p = Scope::Params(pindex);
        let key = |v: &SExpr, k: &str| self.expr(v, p, &format!("wheelset key `{k}`"));
        let opt = |v: &Option<SExpr>, k: &str| v.as_ref().map(|v| key(v, k)).transpose();
        let at = rw.bodies.span();
        let lambda_e = key(&rw.lambda_e, "lambda_e")?;
        let l_0 = key(&rw.l_0, "l_0")?;
        let r0 = key(&rw.r0, "r0")?;
        let normal = opt(&rw.normal_load, "normal_load")?;
        let axle = opt(&rw.axle_load, "axle_load")?;
        if let (Some(_), Some(n)) = (&rw.axle_load, &rw.normal_load) {
            return Err(src.error(
                n.span(),
                "give `axle_load` (W, both wheels) or `normal_load` (N, one wheel), not both: W = 2 N",
            ));
        }
        let axle_load = axle.clone().or_else(|| normal.clone().map(|n| Expr::mul(vec![Expr::Num(2.0), n])));
        let wheel_load = normal.or_else(|| axle.map(|w| Expr::mul(vec![Expr::Num(0.5), w])));
        let (f11, f22, f23) = match &rw.hertz {
            Some(h) => {
                for (given, k) in [(&rw.f11, "f11"), (&rw.f22, "f22"), (&rw.f23, "f23")] {
                    if let Some(g) = given {
                        return Err(src.error(
                            g.span(),
                            format!("`{k}` and `hertz` both given: `hertz` computes f11, f22 and f23 (kalker_f11/f22/f23); give one"),
                        ));
                    }
                }
                let Some(n) = wheel_load.clone() else {
                    return Err(src.error(
                        h.span(),
                        "`hertz` needs the wheel load: give `normal_load` (N, one wheel) or `axle_load` (W, both)",
                    ));
                };
                let h = h.get_ref();
                let args = vec![
                    n,
                    r0.clone(),
                    key(&h.R_w, "hertz.R_w")?,
                    key(&h.R_r, "hertz.R_r")?,
                    key(&h.E, "hertz.E")?,
                    key(&h.nu, "hertz.nu")?,
                ];
                (
                    Expr::call(Func::KalkerF11, args.clone()),
                    Expr::call(Func::KalkerF22, args.clone()),
                    Expr::call(Func::KalkerF23, args),
                )
            }
            None => {
                let (Some(f11), Some(f22)) = (&rw.f11, &rw.f22) else {
                    return Err(src.error(
                        at,
                        "a [[wheelset]] needs the creep coefficients `f11` and `f22` (`f23`, `f33` optional) or the Hertz inputs `hertz = { R_w, R_r, E, nu }`",
                    ));
                };
                (key(f11, "f11")?, key(f22, "f22")?, opt(&rw.f23, "f23")?.unwrap_or(Expr::Num(0.0)))
            }
        };
        let f33 = opt(&rw.f33, "f33")?.unwrap_or(Expr::Num(0.0));
        let vertical_stiffness = match (opt(&rw.vertical_stiffness, "vertical_stiffness")?, &rw.hertz, &wheel_load) {
            (Some(k), _, _) => Some(k),
            (None, Some(h), Some(n)) => {
                let h = h.get_ref();
                Some(Expr::call(
                    Func::HertzStiffness,
                    vec![
                        n.clone(),
                        r0.clone(),
                        key(&h.R_w, "hertz.R_w")?,
                        key(&h.R_r, "hertz.R_r")?,
                        key(&h.E, "hertz.E")?,
                        key(&h.nu, "hertz.nu")?,
                    ],
                ))
            }
            _ => None,
        };
        if let (Some(k), Some(raw)) = (&vertical_stiffness, &rw.vertical_stiffness) {
            self.check_role(
                k,
                raw.span(),
                "wheelset key `vertical_stiffness`",
                &super::super::dims::Role::new(crate::units::Dimension::STIFFNESS, "a stiffness", "N/m"),
            )?;
        }
        let vertical_damping = opt(&rw.vertical_damping, "vertical_damping")?;
        if let (Some(c), Some(raw)) = (&vertical_damping, &rw.vertical_damping) {
            self.check_role(
                c,
                raw.span(),
                "wheelset key `vertical_damping`",
                &super::super::dims::Role::new(crate::units::Dimension::DAMPING, "a damping coefficient", "N s/m"),
            )?;
        }
        let flange = match &rw.flange {
            None => None,
            Some(f) => {
                let f = f.get_ref();
                let length = super::super::dims::Role::position();
                let clearance = key(&f.clearance, "flange.clearance")?;
                self.check_role(&clearance, f.clearance.span(), "wheelset key `flange.clearance`", &length)?;
                let angle = key(&f.angle, "flange.angle")?;
                self.check_role(
                    &angle,
                    f.angle.span(),
                    "wheelset key `flange.angle`",
                    &super::super::dims::Role::new(crate::units::Dimension::NONE, "an angle", "rad"),
                )?;
                let stiffness = key(&f.stiffness, "flange.stiffness")?;
                self.check_role(
                    &stiffness,
                    f.stiffness.span(),
                    "wheelset key `flange.stiffness`",
                    &super::super::dims::Role::new(crate::units::Dimension::STIFFNESS, "a stiffness", "N/m"),
                )?;
                Some(FlangeData { clearance, angle, stiffness })
            }
        };
        let lateral = rw.gravitational_lateral.unwrap_or(true);
        let yaw = rw.gravitational_yaw.unwrap_or(true);
        if (lateral || yaw) && axle_load.is_none() {
            return Err(src.error(
                at,
                "the gravitational stiffness needs the load: give `axle_load` (W) or `normal_load` (N per wheel), or set `gravitational_lateral = false` and `gravitational_yaw = false`",
            ));
        }
        Ok(Data {
            sigma: opt(&rw.sigma, "sigma")?.unwrap_or_else(|| lambda_e.clone()),
            epsilon: opt(&rw.epsilon, "epsilon")?.unwrap_or_else(|| lambda_e.clone()),
            delta_0: opt(&rw.delta_0, "delta_0")?.unwrap_or_else(|| lambda_e.clone()),
            lambda_e,
            l_0,
            r0,
            f11,
            f22,
            f23,
            f33,
            axle_load,
            lateral,
            yaw,
            vertical_stiffness,
            vertical_damping,
            flange,
        })
    }
}

#[cfg(test)]
mod tests {
    use crate::assemble::{MatrixKind, SymbolicSystem};
    use crate::model::Model;

    /// One wheelset, y and yaw, every key set to a distinct value so that
    /// no two terms can cancel by accident (values for the test only).
    const HEAD: &str = r#"
[model]
name = "one wheelset"
[parameters]
m = { value = 1600, source = "test" }
J = { value = 900, source = "test" }
lam = { value = 0.15, source = "test" }
l0 = { value = 0.75, source = "test" }
r = { value = 0.46, source = "test" }
W = { value = 1.2e5, source = "test" }
c11 = { value = 1.1e7, source = "test" }
c22 = { value = 9.0e6, source = "test" }
c23 = { value = 2.5e4, source = "test" }
c33 = { value = 70.0, source = "test" }
sig = { value = 0.07, source = "test" }
eps = { value = 0.31, source = "test" }
d0 = { value = 0.04, source = "test" }
[[body]]
name = "w"
mass = "m"
inertia = { yaw = "J" }
dofs = ["y", "yaw"]
"#;

    const ELEMENT: &str = r#"
[[wheelset]]
bodies = ["w"]
lambda_e = "lam"
l_0 = "l0"
r0 = "r"
axle_load = "W"
f11 = "c11"
f22 = "c22"
f23 = "c23"
f33 = "c33"
sigma = "sig"
epsilon = "eps"
delta_0 = "d0"
"#;

    fn model(body: &str) -> Model {
        Model::from_str(&format!("{HEAD}{body}"), "t.toml").unwrap_or_else(|e| panic!("{e}"))
    }

    fn value(m: &Model, kind: MatrixKind, i: usize, j: usize, v: f64) -> f64 {
        let p = m.parameter_values(&[]).expect("values");
        let sys = SymbolicSystem::new(m);
        let lookup = |n: &str| if n == "v" { Some(v) } else { m.parameter_index(n).map(|k| p[k]) };
        sys.matrix(kind).get(i, j).eval(&lookup).expect("eval")
    }

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() <= 1e-12 * a.abs().max(b.abs())
    }

    /// Every contact entry of the element against the matrix entries
    /// written out by hand from docs/theory-contact.md section 7 (rows and
    /// columns y = 0, yaw = 1; K = -dQ/dq, C = -dQ/dq', B = dQ/du,
    /// B_rate = dQ/du'). Relative 1e-12: the same sums, evaluated in a
    /// different order, round differently by a few ulp.
    #[test]
    fn element_matches_the_hand_derivation_entry_by_entry() {
        let m = model(ELEMENT);
        let (lam, l0, r, w) = (0.15, 0.75, 0.46, 1.2e5);
        let (f11, f22, f23, f33) = (1.1e7, 9.0e6, 2.5e4, 70.0);
        let (sig, eps, d0) = (0.07, 0.31, 0.04);
        let v = 37.0;
        let spin_y = (eps - sig) / (r * l0);
        use MatrixKind::*;
        let want = [
            (DampingContact, 0, 0, 2.0 * f22 / v),
            (DampingContact, 0, 1, 2.0 * f23 / v),
            (DampingContact, 1, 0, -2.0 * f23 / v),
            (DampingContact, 1, 1, 2.0 * f11 * l0 * l0 / v + 2.0 * f33 / v),
            (StiffnessContact, 0, 0, -2.0 * f23 * spin_y + w * eps / l0),
            (StiffnessContact, 0, 1, -2.0 * f22),
            (StiffnessContact, 1, 0, 2.0 * f11 * l0 * lam / r - 2.0 * f33 * spin_y),
            (StiffnessContact, 1, 1, 2.0 * f23 - w * l0 * d0),
            (Input, 0, 0, -2.0 * f23 * spin_y + w * eps / l0),
            (Input, 1, 0, 2.0 * f11 * l0 * lam / r - 2.0 * f33 * spin_y),
            (InputRate, 0, 0, 0.0),
            (InputRate, 1, 0, -w * l0 * d0 / v),
        ];
        for (kind, i, j, x) in want {
            let got = value(&m, kind, i, j, v);
            assert!(close(got, x), "{kind} ({i}, {j}): element {got} vs hand {x}");
        }
        assert_eq!(m.inputs.len(), 1);
        assert_eq!(m.inputs[0].name, "w.u");
    }

    /// A wheelset with the z and roll DOFs stands on its vertical contact
    /// springs: entries by hand from the module docs (rows y, yaw, z, roll;
    /// inputs u, u_z, u_c in that order, the wheelset's alignment first).
    #[test]
    fn vertical_contact_entries_by_hand() {
        let text = format!("{HEAD}{ELEMENT}vertical_stiffness = \"kv\"\nvertical_damping = \"cv\"\n")
            .replace("dofs = [\"y\", \"yaw\"]", "dofs = [\"y\", \"yaw\", \"z\", \"roll\"]")
            .replace("inertia = { yaw = \"J\" }", "inertia = { yaw = \"J\", roll = \"J\" }")
            .replace(
                "[[body]]",
                "kv = { value = 1.2e9, source = \"test\" }\ncv = { value = 3.0e4, source = \"test\" }\n[[body]]",
            );
        let m = Model::from_str(&text, "t.toml").unwrap_or_else(|e| panic!("{e}"));
        let names: Vec<&str> = m.inputs.iter().map(|i| i.name.as_str()).collect();
        assert_eq!(names, ["w.u", "w.u_z", "w.u_c"]);
        let (l0, w, kv, cv) = (0.75, 1.2e5, 1.2e9, 3.0e4);
        use MatrixKind::*;
        let want = [
            (StiffnessContact, 2, 2, 2.0 * kv),
            (DampingContact, 2, 2, 2.0 * cv),
            (StiffnessContact, 3, 3, 2.0 * kv * l0 * l0),
            (DampingContact, 3, 3, 2.0 * cv * l0 * l0),
            (Input, 2, 1, 2.0 * kv),
            (InputRate, 2, 1, 2.0 * cv),
            (Input, 3, 2, kv * l0 - 0.46 * w / (2.0 * l0)),
            (InputRate, 3, 2, cv * l0),
            // The cross-level tilts the normal forces: W u_c / (2 l_0) on y.
            (Input, 0, 2, w / (2.0 * l0)),
            (Input, 2, 0, 0.0),
            (Input, 0, 1, 0.0),
        ];
        for (kind, i, j, x) in want {
            let got = value(&m, kind, i, j, 20.0);
            assert!(close(got, x), "{kind} ({i}, {j}): element {got} vs hand {x}");
        }
        // The rails' lateral forces at rail level roll the wheelset: the
        // roll row holds -r0 times the lateral row (here K and C).
        let r0 = 0.46;
        for kind in [StiffnessContact, DampingContact] {
            for j in [0, 1] {
                let (fy, mx) = (value(&m, kind, 0, j, 20.0), value(&m, kind, 3, j, 20.0));
                assert!(close(mx, -r0 * fy), "{kind} (roll, {j}): {mx} vs {}", -r0 * fy);
            }
        }
        // The lateral and yaw entries are those of the lateral-only element.
        let lateral = model(ELEMENT);
        for kind in [StiffnessContact, DampingContact] {
            for (i, j) in [(0, 0), (0, 1), (1, 0), (1, 1)] {
                assert!(close(value(&m, kind, i, j, 20.0), value(&lateral, kind, i, j, 20.0)), "{kind} ({i}, {j})");
            }
        }
        // Without a vertical stiffness a z DOF is a located error.
        let bad = format!("{HEAD}{ELEMENT}").replace("dofs = [\"y\", \"yaw\"]", "dofs = [\"y\", \"yaw\", \"z\"]");
        let e = Model::from_str(&bad, "t.toml").expect_err("no stiffness");
        assert!(e.message().contains("vertical_stiffness") && e.location().is_some(), "{e}");
    }

    fn all_entries_equal(a: &Model, b: &Model, v: f64) {
        assert_eq!(a.ndof(), b.ndof());
        assert_eq!(a.ninput(), b.ninput());
        for kind in MatrixKind::ALL {
            for i in 0..a.ndof() {
                for j in 0..kind.cols(a.ndof(), a.ninput()) {
                    let (x, y) = (value(a, kind, i, j, v), value(b, kind, i, j, v));
                    assert!(close(x, y), "{kind} ({i}, {j}): {x} vs {y}");
                }
            }
        }
    }

    /// The hand-typed form the shipped emu17, wheelset, bogie and wagon2
    /// files held before the element (spin term `-2 f23 sigma (y - u)/(r0
    /// l_0)`, no gravitational yaw stiffness) is the element with the
    /// contact-angle change left out (`epsilon = 0` in the spin term) and
    /// without the yaw term: it kept only the axle-roll half of the spin.
    /// The element's default for a coned tread (epsilon = sigma = lambda_e)
    /// differs from it in exactly K(y, y), B(y) (by 2 f23 sigma/(r0 l_0))
    /// and in K(yaw, yaw), B_rate(yaw) (the yaw term): pinned here.
    #[test]
    fn shipped_hand_form_is_the_roll_half_of_the_spin() {
        let old = r#"
[[contact]]
bodies = ["w"]
[contact.forces]
y = "-2*c22*(dy/v - psi) - 2*c23*(dpsi/v + sig*(y - u)/(r*l0)) - W*lam/l0*(y - u)"
yaw = "-2*c11*l0*(l0*dpsi/v + lam*(y - u)/r) + 2*c23*(dy/v - psi)"
"#;
        let roll_only = r#"
[[wheelset]]
bodies = ["w"]
lambda_e = "lam"
l_0 = "l0"
r0 = "r"
axle_load = "W"
f11 = "c11"
f22 = "c22"
f23 = "c23"
sigma = "sig"
gravitational_yaw = false
"#;
        let v = 25.0;
        // The old lateral gravitational term uses lambda_e, the element
        // epsilon: with the spin's epsilon set to 0 both cannot hold at
        // once, so compare the spin and the gravity parts separately.
        let (h, e) = (model(old), model(roll_only));
        let (lam, l0, r, w, f23, sig) = (0.15, 0.75, 0.46, 1.2e5, 2.5e4, 0.07);
        use MatrixKind::*;
        // Element default (epsilon = lambda_e): spin term 2 f23 (lam - sig)/(r l0).
        let kyy_old = 2.0 * f23 * sig / (r * l0) + w * lam / l0;
        let kyy_new = -2.0 * f23 * (lam - sig) / (r * l0) + w * lam / l0;
        assert!(close(value(&h, StiffnessContact, 0, 0, v), kyy_old));
        assert!(close(value(&e, StiffnessContact, 0, 0, v), kyy_new));
        assert!(close(value(&h, Input, 0, 0, v), kyy_old));
        assert!(close(value(&e, Input, 0, 0, v), kyy_new));
        for (kind, i, j) in [
            (DampingContact, 0, 0),
            (DampingContact, 0, 1),
            (DampingContact, 1, 0),
            (DampingContact, 1, 1),
            (StiffnessContact, 0, 1),
            (StiffnessContact, 1, 0),
            (StiffnessContact, 1, 1),
            (Input, 1, 0),
            (InputRate, 0, 0),
            (InputRate, 1, 0),
        ] {
            let (x, y) = (value(&h, kind, i, j, v), value(&e, kind, i, j, v));
            assert!(close(x, y), "{kind} ({i}, {j}): hand {x} vs element {y}");
        }
        // The old form is the element with epsilon = 0 in the spin term
        // and the gravity on lambda_e: 2 f23 (0 - sig)/(r l0) reproduces it.
        let spin_roll_only = -2.0 * f23 * (0.0 - sig) / (r * l0) + w * lam / l0;
        assert!(close(spin_roll_only, kyy_old));
        // With a coned tread the spin's y term vanishes (epsilon = sigma).
        let cone = model(&roll_only.replace("sigma = \"sig\"", "sigma = \"lam\""));
        assert!(close(value(&cone, StiffnessContact, 0, 0, v), w * lam / l0));
    }

    /// The free and restrained wheelsets' hand form (f11, f22 only) is the
    /// element without f23 and without gravitational stiffness: equal entries.
    #[test]
    fn creep_only_element_equals_the_f11_f22_hand_form() {
        let hand = model(
            r#"
[[contact]]
bodies = ["w"]
[contact.forces]
y = "-2*c22*(dy/v - psi)"
yaw = "-2*c11*l0*(l0*dpsi/v + lam*(y - u)/r)"
"#,
        );
        let element = model(
            r#"
[[wheelset]]
bodies = ["w"]
lambda_e = "lam"
l_0 = "l0"
r0 = "r"
f11 = "c11"
f22 = "c22"
gravitational_lateral = false
gravitational_yaw = false
"#,
        );
        all_entries_equal(&hand, &element, 12.0);
    }

    /// `hertz = {...}` calls kalker_f11/f22/f23 with N = W/2 and r_w = r0:
    /// the same numbers as the coefficients given through those functions.
    #[test]
    fn hertz_inputs_call_the_contact_functions() {
        let extra = r#"
Rw = { value = "inf", source = "test" }
Rr = { value = 0.3, source = "test" }
E = { value = 2.1e11, source = "test" }
nu = { value = 0.3, source = "test" }
k11 = { value = "kalker_f11(W/2, r, Rw, Rr, E, nu)", source = "test" }
k22 = { value = "kalker_f22(W/2, r, Rw, Rr, E, nu)", source = "test" }
k23 = { value = "kalker_f23(W/2, r, Rw, Rr, E, nu)", source = "test" }
"#;
        let with = |body: &str| {
            let text = HEAD.replace("[[body]]", &format!("{extra}[[body]]"));
            Model::from_str(&format!("{text}{body}"), "t.toml").unwrap_or_else(|e| panic!("{e}"))
        };
        let common = "bodies = [\"w\"]\nlambda_e = \"lam\"\nl_0 = \"l0\"\nr0 = \"r\"\naxle_load = \"W\"\n";
        let a =
            with(&format!("[[wheelset]]\n{common}hertz = {{ R_w = \"Rw\", R_r = \"Rr\", E = \"E\", nu = \"nu\" }}\n"));
        let b = with(&format!("[[wheelset]]\n{common}f11 = \"k11\"\nf22 = \"k22\"\nf23 = \"k23\"\n"));
        all_entries_equal(&a, &b, 30.0);
    }

    fn err(body: &str) -> crate::model::ModelError {
        Model::from_str(&format!("{HEAD}{body}"), "t.toml").expect_err("must fail")
    }

    #[test]
    fn profiles_are_placed_and_bad_ones_located() {
        // The pair of `profiles = { ... }` is loaded and placed when the
        // file is read, with rail contact's defaults (1360 mm back-to-back,
        // flange back -70 mm: the nominal circles at +-750 mm).
        let line = "profiles = { wheel = \"s1002\", rail = \"uic60\", gauge = \"1435mm\", inclination = \"1:40\" }\n";
        let m = model(&format!("{ELEMENT}{line}"));
        let p = m.wheelsets[0].profiles.as_ref().expect("profiles");
        assert_eq!(p.creep_law, "fastsim");
        assert!(p.description.starts_with("s1002/uic60, gauge 1435 mm, inclination 1:40"), "{}", p.description);
        assert!((p.geometry.half_contact_spacing() - 750.0).abs() < 1e-9);
        // A profile name that is neither built in nor a file, and a gauge
        // that is not a length: at the value, file:line:column.
        let at = |from: &str, bad: &str, needle: &str| {
            let text = format!("{HEAD}{ELEMENT}{}", line.replace(from, bad));
            let e = Model::from_str(&text, "t.toml").expect_err(bad);
            assert!(e.message().contains(needle), "{e}");
            let loc = e.location().expect("located");
            let col = text.lines().last().and_then(|l| l.find(bad)).expect("col") + 1;
            assert_eq!((loc.line, loc.column), (text.lines().count(), col), "{e}");
        };
        at("\"s1002\"", "\"s1003\"", "neither a file nor a built-in profile");
        at("\"1435mm\"", "\"1435kg\"", "length");
        let e = err(&format!("{ELEMENT}{}", line.replace(" }", ", creep = \"kalker\" }")));
        assert!(e.message().contains("expected one of fastsim, polach, shen, linear"), "{e}");
        // `--creep`: every profile wheelset takes the law, by the same names.
        let mut over = m.clone();
        assert_eq!(over.set_creep_law(" Polach "), Ok(1));
        assert_eq!(over.wheelsets[0].profiles.as_ref().map(|p| p.creep_law.as_str()), Some("polach"));
        let e = over.set_creep_law("kalker").expect_err("unknown law");
        assert!(e.contains("expected one of fastsim, polach, shen, linear"), "{e}");
        assert_eq!(over.wheelsets[0].profiles.as_ref().map(|p| p.creep_law.as_str()), Some("polach"));
        let e = model(ELEMENT).set_creep_law("polach").expect_err("no profiles");
        assert!(e.contains("has no wheelset on profiles"), "{e}");
        let e = err(&format!(
            "{}{line}",
            ELEMENT.replace("axle_load = \"W\"\n", "gravitational_lateral = false\ngravitational_yaw = false\n")
        ));
        assert!(e.message().contains("needs the axle load"), "{e}");
    }

    #[test]
    fn bad_tables_are_located_errors() {
        // A body without yaw: at the body's name in `bodies`.
        let text = format!("{HEAD}{ELEMENT}").replace("dofs = [\"y\", \"yaw\"]", "dofs = [\"y\"]");
        let e = Model::from_str(&text.replace("inertia = { yaw = \"J\" }\n", ""), "t.toml").expect_err("no yaw");
        assert!(e.message().contains("needs the y and yaw DOFs"), "{e}");
        let loc = e.location().expect("located");
        assert_eq!(loc.column, 11, "{e}");
        // Neither creep coefficients nor Hertz inputs.
        let e = err(&ELEMENT.replace("f11 = \"c11\"\n", ""));
        assert!(e.message().contains("needs the creep coefficients"), "{e}");
        // Both the coefficients and the Hertz inputs.
        let e = err(&format!("{ELEMENT}hertz = {{ R_w = 1, R_r = 1, E = 1, nu = 0.3 }}\n"));
        assert!(e.message().contains("`f11` and `hertz` both given"), "{e}");
        // Gravity without a load.
        let e = err(&ELEMENT.replace("axle_load = \"W\"\n", ""));
        assert!(e.message().contains("needs the load"), "{e}");
        // Both loads.
        let e = err(&ELEMENT.replace("axle_load = \"W\"\n", "axle_load = \"W\"\nnormal_load = \"W/2\"\n"));
        assert!(e.message().contains("not both"), "{e}");
        // A state in a key, an unknown parameter, ground, a body twice.
        let e = err(&ELEMENT.replace("r0 = \"r\"", "r0 = \"y\""));
        assert!(e.message().contains("unknown parameter 'y'"), "{e}");
        let e = err(&ELEMENT.replace("r0 = \"r\"", "r0 = \"rr\""));
        assert!(e.message().contains("did you mean 'r'"), "{e}");
        let e = err(&ELEMENT.replace("bodies = [\"w\"]", "bodies = [\"ground\"]"));
        assert!(e.message().contains("not 'ground'"), "{e}");
        let e = err(&format!("{ELEMENT}{ELEMENT}"));
        assert!(e.message().contains("already a wheelset"), "{e}");
        let e = err(&format!("{ELEMENT}conicity = 0.1\n"));
        assert!(e.message().contains("unknown key `conicity`") && e.message().contains("lambda_e"), "{e}");
    }
}
