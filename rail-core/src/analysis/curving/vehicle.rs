//! A model in the track-following frame: its suspension with the full
//! rigid-body kinematics of every body (so that the track's own motion
//! under each body, and the reactions on DOFs a body does not have, are
//! exact), its inertia, the linear contact forces that are not wheel-rail
//! laws, and one [`WheelRail`] per `[[wheelset]]` body (docs/curving.md
//! sections 2-5).
//!
//! Each body's coordinates are taken relative to the design track under
//! its own cg (the track-following frame of that body). A suspension
//! element between two bodies deflects by their relative motion *plus* the
//! relative motion of their track frames: the centreline at body `i` is
//! offset by `Y_i` and turned by `Psi_i` from the tangent at the reference
//! (`TrackDesign::relative_position`), and rolled by the cant `theta_i` about
//! the rail-level centreline. So the track frame of body `i` moves it by the
//! rigid-body displacement `t_i = (y: Y_i - theta_i z_i, z: theta_i y_i,
//! roll: theta_i, yaw: Psi_i)` (z_i, y_i its cg), on every one of its six
//! motions, declared or not: a body without a roll DOF still rolls with the
//! cant of its track. A rigid motion of the whole vehicle deflects nothing,
//! so in a steady curve with constant cant only `Y_i` and `Psi_i` differ
//! between bodies.

use crate::analysis::wheelrail::creep::CreepLaw;
use crate::analysis::wheelrail::profile::{ContactModelOptions, ProfileWheelRail};
use crate::analysis::wheelrail::{
    linear::LinearWheelRail, RailPositions, RailSupport, TrackLocal, VerticalSupport, WheelRail, WheelRailError,
    WheelsetForces, WheelsetLoad, WheelsetMotion,
};
use crate::assemble::Assembler;
use crate::inputs::geometry::DesignPoint;
use crate::model::{Dof, DofKind, Model, StateRef};
use nalgebra::DMatrix;
use rail_model::profile::{TableOptions, WheelsetTable};
use std::sync::Arc;

/// Standard gravity [m/s^2] (CGPM 1901).
pub const G: f64 = 9.80665;

/// One body: where it is and what it weighs.
#[derive(Clone, Debug, PartialEq)]
pub struct BodyInfo {
    /// The body's name.
    pub name: String,
    /// Its cg in the model frame [m].
    pub cg_m: [f64; 3],
    /// Mass [kg].
    pub mass_kg: f64,
    /// Inertias about the cg, roll, pitch, yaw [kg m^2] (0 where none).
    pub inertia_kg_m2: [f64; 3],
    /// The matrix index of each of its motions x, y, z, roll, pitch, yaw, where declared.
    pub dofs: [Option<usize>; 6],
}

/// A suspension element as a gradient over the full motions (six per body).
#[derive(Clone, Debug, PartialEq)]
struct ElementGrad {
    coefficient: f64,
    /// `(body * 6 + kind, d delta / d motion)`.
    full: Vec<(usize, f64)>,
}

/// One wheel-rail law on its wheelset body.
pub struct WheelsetSlot {
    /// Body index.
    pub body: usize,
    /// The body's name.
    pub name: String,
    /// DOF indices of y and yaw, and of z and roll where declared.
    pub y: usize,
    /// See `y`.
    pub yaw: usize,
    /// See `y`.
    pub z: Option<usize>,
    /// See `y`.
    pub roll: Option<usize>,
    /// The force law.
    pub law: Box<dyn WheelRail>,
    /// Static axle load W [N] (the sum of its wheel loads on level track).
    pub axle_load_n: f64,
    /// Half the contact-point distance [m] (the cant base's default: 2 l_0).
    pub l_0: f64,
}

/// A linear contact term that is not a wheel-rail law.
#[derive(Clone, Debug)]
struct OtherTerm {
    dof: usize,
    state: StateRef,
    coefficient: crate::symbolic::Expr,
}

/// The model, ready for the curving equations.
pub struct Vehicle {
    /// The model's name.
    pub model: String,
    /// DOF names in matrix order.
    pub dof_names: Vec<String>,
    /// Number of DOFs.
    pub n: usize,
    /// Diagonal of M [kg, kg m^2].
    pub mass: Vec<f64>,
    /// The bodies.
    pub bodies: Vec<BodyInfo>,
    springs: Vec<ElementGrad>,
    dampers: Vec<ElementGrad>,
    /// The suspension's stiffness and damping (the model's K_susp, C_susp).
    pub k_susp: DMatrix<f64>,
    /// See `k_susp`.
    pub c_susp: DMatrix<f64>,
    other: Vec<OtherTerm>,
    params: Vec<f64>,
    param_index: std::collections::HashMap<String, usize>,
    /// The wheelsets.
    pub wheelsets: Vec<WheelsetSlot>,
    /// The index in `bodies` of the car body (the heaviest body with a y DOF).
    pub car: Option<usize>,
    /// The lateral support of the rails under every wheelset, if the track
    /// is laterally flexible ([`RailSupport`]; `None`: rigid rails). The
    /// nonlinear time-domain runs then carry four more states per wheelset,
    /// two on massless rail heads ([`Vehicle::rail_states`]).
    pub rail_support: Option<RailSupport>,
    /// The vertically flexible track under wheelsets that stand on their
    /// Hertz contacts (`None`: vertically rigid): two more states per
    /// wheelset after the lateral ones ([`Vehicle::vertical_rail_states`]).
    pub vertical_support: Option<VerticalSupport>,
}

/// The wheel-rail law of each wheelset: `(body index, law)`.
pub type Laws = Vec<(usize, Box<dyn WheelRail>)>;

/// The wheel-rail law of every `[[wheelset]]` body of `model`: the one
/// place that chooses the contact law of the curving, the curve stability
/// and the whole-track runs.
///
/// - A wheelset whose table names `profiles`: the profile contact
///   ([`ProfileWheelRail`]) on the pair's contact table
///   (`WheelsetTable::build` with its default options, +-12 mm in 0.02 mm
///   steps), the table's creep law (FASTSIM unless `creep` names another),
///   friction `mu` or [`PROFILE_MU_DEFAULT`], the element's axle load; the
///   flange is the profiles' (`flange` is not used).
/// - Otherwise the linear element, its creep saturated at `mu` if given,
///   with `flange` replacing the element's own if given.
pub fn laws_of(
    model: &Model,
    params: &[f64],
    mu: Option<f64>,
    flange: Option<crate::analysis::wheelrail::linear::LinearFlange>,
) -> Result<Laws, String> {
    let mut laws: Laws = Vec::new();
    // Wheelsets with the same pair share one table.
    let mut tables: Vec<(String, Arc<WheelsetTable>)> = Vec::new();
    for e in &model.wheelsets {
        let linear = LinearWheelRail::from_element(model, params, e)?;
        if let Some(p) = &e.profiles {
            let table = match tables.iter().find(|(d, _)| *d == p.description) {
                Some((_, t)) => t.clone(),
                None => {
                    let t = WheelsetTable::build(&p.geometry, &TableOptions::default(), p.description.clone())
                        .map_err(|err| format!("wheelset '{}': contact table of {}: {err}", e.name, p.description))?;
                    let t = Arc::new(t);
                    tables.push((p.description.clone(), t.clone()));
                    t
                }
            };
            let law = CreepLaw::parse(&p.creep_law).map_err(|m| format!("wheelset '{}': {m}", e.name))?;
            let w = linear.axle_load_n;
            let c =
                ProfileWheelRail::new(table, law, mu.unwrap_or(PROFILE_MU_DEFAULT), w, ContactModelOptions::default())
                    .map_err(|err| format!("wheelset '{}': {err}", e.name))?;
            laws.push((e.body, Box::new(c)));
            continue;
        }
        let mut law = linear.with_friction(mu);
        if flange.is_some() {
            law = law.with_flange(flange);
        }
        laws.push((e.body, Box::new(law)));
    }
    Ok(laws)
}

/// The friction coefficient of the profile contact where `--mu` is not
/// given: 0.3, the Manchester Contact Benchmark's (Shackleton & Iwnicki,
/// Vehicle System Dynamics 46 (2008) 129-149), dry rail.
pub const PROFILE_MU_DEFAULT: f64 = 0.3;

/// The law the model's linear matrices stand for: the linear element of
/// every `[[wheelset]]` body, no saturation, no flange (a linear run's
/// force histories).
pub fn linear_laws_of(model: &Model, params: &[f64]) -> Result<Laws, String> {
    let mut laws: Laws = Vec::new();
    for e in &model.wheelsets {
        laws.push((e.body, Box::new(LinearWheelRail::from_element(model, params, e)?.with_flange(None))));
    }
    Ok(laws)
}

/// Index of a DOF kind in the six motions x, y, z, roll, pitch, yaw.
pub fn kind_index(k: DofKind) -> usize {
    DofKind::ALL.iter().position(|x| *x == k).unwrap_or(0)
}

const Y: usize = 1;
const Z: usize = 2;
const ROLL: usize = 3;
const YAW: usize = 5;

impl Vehicle {
    /// The vehicle of `asm` at `params`, each wheelset body with its law
    /// from [`laws_of`]: the linear `[[wheelset]]` element saturated at
    /// `mu` if given, or the profile contact (friction `mu` or
    /// [`PROFILE_MU_DEFAULT`]) of a wheelset that names profiles. Errors
    /// when the model has no `[[wheelset]]`.
    pub fn linear(asm: &Assembler, params: &[f64], mu: Option<f64>) -> Result<Vehicle, String> {
        Vehicle::new(asm, params, laws_of(&asm.model, params, mu, None)?)
    }

    /// The vehicle of `asm` at `params` with the wheel-rail law of each
    /// wheelset body given (`(body, law)`, e.g. a profile contact).
    pub fn new(asm: &Assembler, params: &[f64], laws: Vec<(usize, Box<dyn WheelRail>)>) -> Result<Vehicle, String> {
        let model = &asm.model;
        if laws.is_empty() {
            return Err(format!(
                "model '{}' has no [[wheelset]] element: the curving equations need the wheel-rail forces of each wheelset (a [[wheelset]] table, docs/model-format.md), not [[contact]] expressions",
                model.name
            ));
        }
        if !model.elements.is_empty() {
            // The curving equations take the suspension's forces from the
            // linear springs and dampers in full kinematics; the elements'
            // characteristics and internal states (x = [q; q'; z]) are not
            // in them, so a result would silently leave those out.
            let names: Vec<&str> = model.elements.iter().map(|e| e.name.as_str()).collect();
            return Err(format!(
                "model '{}' has suspension elements with characteristics or internal states ({}): curving, stability in a curve and the whole-track run do not include them yet (their suspension is the linear [[spring]] and [[damper]] tables in full kinematics); use a model without them",
                model.name,
                names.join(", ")
            ));
        }
        let lookup = |n: &str| model.parameter_index(n).map(|j| params[j]);
        let ev = |e: &crate::symbolic::Expr, what: &str| -> Result<f64, String> {
            let v = e.eval(&lookup).map_err(|m| format!("{what}: {m}"))?;
            if v.is_finite() {
                Ok(v)
            } else {
                Err(format!("{what} = {v}: expected a finite value"))
            }
        };
        let mats = asm.evaluate(params, None).map_err(|e| e.to_string())?;
        let n = model.ndof();
        let mut bodies = Vec::new();
        for (bi, b) in model.bodies.iter().enumerate() {
            let mut cg = [0.0; 3];
            for (k, c) in b.cg.iter().enumerate() {
                cg[k] = ev(c, &format!("the cg of '{}'", b.name))?;
            }
            let mut inertia = [0.0; 3];
            for (k, j) in b.inertia.iter().enumerate() {
                if let Some(j) = j {
                    inertia[k] = ev(j, &format!("the inertia of '{}'", b.name))?;
                }
            }
            let mut dofs = [None; 6];
            for (i, d) in model.dofs.iter().enumerate() {
                if d.body == bi {
                    dofs[kind_index(d.kind)] = Some(i);
                }
            }
            bodies.push(BodyInfo {
                name: b.name.clone(),
                cg_m: cg,
                mass_kg: ev(&b.mass, &format!("the mass of '{}'", b.name))?,
                inertia_kg_m2: inertia,
                dofs,
            });
        }
        // Full kinematics: every body with all six motions.
        let full_dofs: Vec<Dof> =
            (0..bodies.len()).flat_map(|b| DofKind::ALL.into_iter().map(move |kind| Dof { body: b, kind })).collect();
        let grads = |list: &[crate::model::Element]| -> Result<Vec<ElementGrad>, String> {
            let mut out = Vec::new();
            for e in list {
                let mut g: Vec<(usize, f64)> = Vec::new();
                for (side, sign) in [(0usize, 1.0), (1, -1.0)] {
                    let Some(body) = e.bodies[side] else { continue };
                    if e.direction.is_rotation() {
                        g.push((body * 6 + kind_index(e.direction), sign));
                    } else {
                        let mut r = [0.0; 3];
                        for (k, rk) in r.iter_mut().enumerate() {
                            *rk = ev(&e.point[k], &e.name)? - bodies[body].cg_m[k];
                        }
                        for (i, x) in
                            rail_model::kinematics::point_participation(&full_dofs, body, e.direction.axis(), &r)
                        {
                            g.push((i, sign * x));
                        }
                    }
                }
                out.push(ElementGrad { coefficient: ev(&e.coefficient, &e.name)?, full: g });
            }
            Ok(out)
        };
        let springs = grads(&model.springs)?;
        let dampers = grads(&model.dampers)?;
        let mut slots = Vec::new();
        for (body, law) in laws {
            let e = model.wheelsets.iter().find(|w| w.body == body);
            let b = &bodies[body];
            let (Some(y), Some(yaw)) = (b.dofs[Y], b.dofs[YAW]) else {
                return Err(format!("wheelset body '{}' needs the y and yaw DOFs", b.name));
            };
            let (axle, l_0) = match e {
                Some(e) => {
                    (e.axle_load.as_ref().map(|w| ev(w, "axle load")).transpose()?.unwrap_or(0.0), ev(&e.l_0, "l_0")?)
                }
                None => (0.0, 0.0),
            };
            if !(axle > 0.0) {
                return Err(format!(
                    "wheelset '{}' has no axle load: the curving equations need the static wheel loads (give `axle_load` or `normal_load`)",
                    b.name
                ));
            }
            slots.push(WheelsetSlot {
                body,
                name: b.name.clone(),
                y,
                yaw,
                z: b.dofs[Z],
                roll: b.dofs[ROLL],
                law,
                axle_load_n: axle,
                l_0,
            });
        }
        // The contact terms the wheel-rail laws do not stand for: those not
        // written by the [[wheelset]] elements of the slots' bodies.
        let mut other = Vec::new();
        for c in &model.contacts {
            let body = model.dofs[c.dof].body;
            let by_element = model.wheelsets.iter().any(|w| w.body == body && w.location == c.location)
                && slots.iter().any(|s| s.body == body);
            if by_element {
                continue;
            }
            for (state, coefficient) in &c.terms {
                other.push(OtherTerm { dof: c.dof, state: *state, coefficient: coefficient.clone() });
            }
        }
        let car = Self::heaviest(model, &bodies);
        Ok(Vehicle {
            model: model.name.clone(),
            dof_names: model.dof_names(),
            n,
            mass: (0..n).map(|i| mats.m[(i, i)]).collect(),
            bodies,
            springs,
            dampers,
            k_susp: mats.k_susp,
            c_susp: mats.c_susp,
            other,
            params: params.to_vec(),
            param_index: model.parameters.iter().enumerate().map(|(i, p)| (p.name.clone(), i)).collect(),
            wheelsets: slots,
            car,
            rail_support: None,
            vertical_support: None,
        })
    }

    fn heaviest(model: &Model, bodies: &[BodyInfo]) -> Option<usize> {
        let _ = model;
        let mut best: Option<usize> = None;
        for (i, b) in bodies.iter().enumerate() {
            if b.dofs[Y].is_none() {
                continue;
            }
            if best.is_none_or(|j| b.mass_kg > bodies[j].mass_kg) {
                best = Some(i);
            }
        }
        best
    }

    /// The stiffness and damping of the contact terms that are not
    /// wheel-rail laws, at speed `v` [m/s] (their input terms are not used
    /// here: curving has no irregularity).
    pub fn other_matrices(&self, v: f64) -> Result<(DMatrix<f64>, DMatrix<f64>), String> {
        let n = self.n;
        let (mut k, mut c) = (DMatrix::zeros(n, n), DMatrix::zeros(n, n));
        let lookup = |s: &str| if s == "v" { Some(v) } else { self.param_index.get(s).map(|&j| self.params[j]) };
        for t in &self.other {
            let a = t.coefficient.eval(&lookup).map_err(|m| format!("contact coefficient: {m}"))?;
            match t.state {
                StateRef::Displacement(j) => k[(t.dof, j)] -= a,
                StateRef::Rate(j) => c[(t.dof, j)] -= a,
                StateRef::Input(_) | StateRef::InputRate(_) => {}
            }
        }
        Ok((k, c))
    }

    /// Whether any contact term besides the wheel-rail laws exists.
    pub fn has_other_contact(&self) -> bool {
        !self.other.is_empty()
    }

    /// The full motions (six per body) of the declared DOFs `q`.
    pub fn spread(&self, q: &[f64]) -> Vec<f64> {
        let mut x = vec![0.0; 6 * self.bodies.len()];
        for (b, info) in self.bodies.iter().enumerate() {
            for (k, d) in info.dofs.iter().enumerate() {
                if let Some(i) = d {
                    x[6 * b + k] = q[*i];
                }
            }
        }
        x
    }

    /// The rigid motion of body `b`'s track frame (module docs): the track
    /// at the body, its centreline offset `y_track` and heading `psi_track`
    /// from the reference tangent [m, rad] and its cant angle [rad].
    pub fn track_motion(&self, b: usize, y_track: f64, psi_track: f64, cant_rad: f64, out: &mut [f64]) {
        let cg = self.bodies[b].cg_m;
        let t = &mut out[6 * b..6 * b + 6];
        t[Y] = y_track - cant_rad * cg[2];
        t[Z] = cant_rad * cg[1];
        t[ROLL] = cant_rad;
        t[YAW] = psi_track;
    }

    /// Adds the elastic (`damping = false`: springs, with `x` the total
    /// motions) or viscous (`damping = true`: dampers, `x` the total rates)
    /// forces on every motion of every body to `out` (full, six per body).
    pub fn suspension_full(&self, x: &[f64], damping: bool, out: &mut [f64]) {
        let list = if damping { &self.dampers } else { &self.springs };
        for e in list {
            let delta: f64 = e.full.iter().map(|(j, g)| g * x[*j]).sum();
            let f = e.coefficient * delta;
            for (j, g) in &e.full {
                out[*j] -= g * f;
            }
        }
    }

    /// The d'Alembert forces of the track frame's motion on every body
    /// (full, six per body), at the design `d` under each body and speed `v`
    /// (docs/curving.md section 3): in-plane lateral
    /// `m (g sin theta - v^2 kappa cos theta)` at the cg and the yaw moment
    /// `-J_z v^2 d(kappa)/ds` of a transition.
    pub fn inertial_full(&self, design: &[DesignPoint], v: f64, out: &mut [f64]) {
        for (b, info) in self.bodies.iter().enumerate() {
            let d = &design[b];
            out[6 * b + Y] += info.mass_kg * (G * d.cant_rad.sin() - v * v * d.curvature_1_m * d.cant_rad.cos());
            out[6 * b + YAW] -= info.inertia_kg_m2[2] * v * v * d.curvature_rate_1_m2;
        }
    }

    /// The generalized forces on the declared DOFs of full forces `f`.
    pub fn project(&self, f: &[f64]) -> Vec<f64> {
        let mut out = vec![0.0; self.n];
        for (b, info) in self.bodies.iter().enumerate() {
            for (k, d) in info.dofs.iter().enumerate() {
                if let Some(i) = d {
                    out[*i] = f[6 * b + k];
                }
            }
        }
        out
    }

    /// This vehicle on a laterally flexible track (`Some`) or on rigid rails.
    pub fn with_rail_support(mut self, support: Option<RailSupport>) -> Result<Vehicle, String> {
        if let Some(s) = &support {
            s.check()?;
        }
        self.rail_support = support;
        Ok(self)
    }

    /// This vehicle on a vertically flexible track (`Some`) or a vertically
    /// rigid one. Errors when no wheelset stands on its Hertz contacts (the
    /// normal problem of a wheelset without its own vertical DOF holds it on
    /// its rails: a rail that gives way vertically changes nothing there).
    pub fn with_vertical_support(mut self, support: Option<VerticalSupport>) -> Result<Vehicle, String> {
        if let Some(s) = &support {
            s.check()?;
            if !self.wheelsets.iter().any(|w| (w.z.is_some() || w.roll.is_some()) && w.law.hertz_standing()) {
                return Err("a vertically flexible track needs wheelsets that stand on their Hertz contacts: profile \
                            wheelsets with their own z or roll DOF (e.g. models/emu17_lv_s1002.toml)"
                    .into());
            }
        }
        self.vertical_support = support;
        Ok(self)
    }

    /// The track under this vehicle's nonlinear runs, for reports: `rigid
    /// rails`, or the lateral and vertical supports' values.
    pub fn describe_track_support(&self) -> String {
        match self.vertical_support {
            Some(vs) => format!("{}; {}", RailSupport::describe_track(self.rail_support), vs.describe()),
            None => RailSupport::describe_track(self.rail_support),
        }
    }

    /// Number of states of the nonlinear time-domain runs: `x = [q; q']`,
    /// then, on a laterally flexible track, per wheelset `k` the rail states
    /// [`Vehicle::rail_states`], and on a vertically flexible one the
    /// vertical rail states [`Vehicle::vertical_rail_states`].
    pub fn nstate(&self) -> usize {
        2 * self.n
            + self.rail_support.map_or(0, |r| r.states_per_wheelset() * self.wheelsets.len())
            + self.vertical_support.map_or(0, |v| v.states_per_wheelset() * self.wheelsets.len())
    }

    /// Where wheelset `k`'s vertical rail states start, on a vertically
    /// flexible track: `[z_left, z_right]`, each rail's deflection under its
    /// wheel about the static one [m, down], then on a rail with mass
    /// `[z_left', z_right']` [m/s] ([`VerticalSupport`]).
    pub fn vertical_rail_states(&self, k: usize) -> Option<usize> {
        let lateral = self.rail_support.map_or(0, |r| r.states_per_wheelset() * self.wheelsets.len());
        self.vertical_support.map(|v| 2 * self.n + lateral + v.states_per_wheelset() * k)
    }

    /// The state `x = [q; q'; 0]` ([`Vehicle::nstate`] long) of the vehicle
    /// riding on the rails' lateral line: with `line[b] = [y, psi, y',
    /// psi']` the rails' centre under body `b`, its heading and their rates
    /// [m, rad, m/s, rad/s], every wheelset displaced and yawed by its own
    /// (centred on its rails, moving with them: no creepage), and the other
    /// DOFs where the suspension carries no force with the wheelsets held
    /// there, `K_ff q_f = -K_fw q_w` (and the same for the rates); the rail
    /// states at rest. A run started here from an irregular track has no
    /// force jump at t = 0: started from `x = 0` the wheelsets sit off their
    /// rails by the irregularity's first value. (Each body on its own line,
    /// heading included, would not do: a car body yawed by the slope under
    /// its centre puts its bogie pivots millimetres off the line at +-7 m.)
    /// Where `K_ff` is singular (a DOF the suspension does not hold) the
    /// other bodies take their lines' lateral values and rates, unyawed.
    pub fn riding_on(&self, line: &[[f64; 4]]) -> Vec<f64> {
        let n = self.n;
        let mut x = vec![0.0; self.nstate()];
        let mut held = vec![false; n];
        for w in &self.wheelsets {
            let l = line.get(w.body).copied().unwrap_or_default();
            for (dof, value, rate) in [(w.y, l[0], l[2]), (w.yaw, l[1], l[3])] {
                x[dof] = value;
                x[n + dof] = rate;
                held[dof] = true;
            }
            for dof in [w.z, w.roll].into_iter().flatten() {
                held[dof] = true;
            }
        }
        let free: Vec<usize> = (0..n).filter(|i| !held[*i]).collect();
        if free.is_empty() {
            return x;
        }
        let kff = DMatrix::from_fn(free.len(), free.len(), |r, c| self.k_susp[(free[r], free[c])]);
        let rhs = |offset: usize| {
            nalgebra::DVector::from_fn(free.len(), |r, _| {
                -(0..n).filter(|j| held[*j]).map(|j| self.k_susp[(free[r], j)] * x[offset + j]).sum::<f64>()
            })
        };
        let lu = kff.lu();
        let solved = lu.solve(&rhs(0)).zip(lu.solve(&rhs(n)));
        match solved {
            Some((q, qd)) if q.iter().chain(qd.iter()).all(|v| v.is_finite()) => {
                for (r, &i) in free.iter().enumerate() {
                    x[i] = q[r];
                    x[n + i] = qd[r];
                }
            }
            _ => {
                for (info, l) in self.bodies.iter().zip(line) {
                    if let Some(i) = info.dofs[Y].filter(|i| !held[*i]) {
                        x[i] = l[0];
                        x[n + i] = l[2];
                    }
                }
            }
        }
        x
    }

    /// Where wheelset `k`'s rail states start in the state vector, if the
    /// track is flexible: `[y_left, y_right, y_left', y_right']`, each rail
    /// head's lateral deflection [m] and its rate [m/s]; a massless rail
    /// head has only `[y_left, y_right]` ([`RailSupport::massless`]).
    pub fn rail_states(&self, k: usize) -> Option<usize> {
        self.rail_support.map(|r| 2 * self.n + r.states_per_wheelset() * k)
    }

    /// The wheel-rail forces of wheelset `k` (as [`Vehicle::wheelset_forces`],
    /// `x = [q; q'; rail states]`) on its rails `rails` (the irregularities)
    /// moved by the rail states where `x` has them (the linear runs' states
    /// have none), and the rails' deflection rates `[left, right]` [m/s]:
    /// the states' on a rail with mass, zero on rigid rails, and on a
    /// massless rail head the solution of `c_r y' + k_r y = P(y')` (the
    /// contact's lateral creep force depends on the rail's velocity): Newton
    /// steps with the derivative by a difference of 1e-6 m/s, to a residual
    /// of 1e-11 of the load plus 1e-8 N (tight enough for the Jacobian's
    /// forward differences of the rates, whose steps are 1e-7 of a state);
    /// then, on a vertically flexible track, the derivatives of the rails'
    /// last vertical states `[left, right]`: on a massless rail the
    /// deflection rates [m/s] from `c_v z' + k_v z = Q - W/2`, on a rail
    /// with mass the accelerations [m/s^2] from `m_v z'' + c_v z' + k_v z =
    /// Q - W/2` ([`VerticalSupport`]; zero on a vertically rigid track), the
    /// rails lowered by their deflections for the contact.
    #[allow(clippy::too_many_arguments)]
    pub fn supported_forces(
        &self,
        k: usize,
        x: &[f64],
        rails: RailPositions,
        local: &TrackLocal,
        v: f64,
        f_full: &[f64],
        load_factor: f64,
    ) -> Result<(WheelsetForces, [f64; 2], [f64; 2]), WheelRailError> {
        let mut rails = rails;
        // The vertically flexible track: the rails lowered by their
        // deflections, whose rates follow from the wheel loads.
        let vertical = match (self.vertical_support, self.vertical_rail_states(k)) {
            (Some(vs), Some(o)) if x.len() >= o + vs.states_per_wheelset() => {
                rails.vertical_m[0] += x[o];
                rails.vertical_m[1] += x[o + 1];
                let dz = if vs.massless() { [0.0; 2] } else { [x[o + 2], x[o + 3]] };
                Some((vs, [x[o], x[o + 1]], dz))
            }
            _ => None,
        };
        let n = self.n;
        let (q, qd) = (&x[..n], &x[n..2 * n]);
        let at = |rails: &RailPositions| self.wheelset_forces(k, q, qd, rails, local, v, f_full, load_factor);
        let (f, dy) = self.laterally_supported(k, x, rails, at)?;
        let dz = match vertical {
            Some((vs, z, dz)) => {
                let q = VerticalSupport::rail_loads_n(&f);
                let static_q = 0.5 * self.wheelsets[k].axle_load_n;
                let unbalanced = |s: usize| q[s] - static_q - vs.stiffness_n_m * z[s];
                if vs.massless() {
                    [0, 1].map(|s| unbalanced(s) / vs.damping_n_s_m)
                } else {
                    [0, 1].map(|s| (unbalanced(s) - vs.damping_n_s_m * dz[s]) / vs.mass_kg)
                }
            }
            None => [0.0; 2],
        };
        Ok((f, dy, dz))
    }

    /// [`Vehicle::supported_forces`] on the lateral support alone, with
    /// `at` the wheelset's forces on given rails.
    fn laterally_supported(
        &self,
        k: usize,
        x: &[f64],
        rails: RailPositions,
        at: impl Fn(&RailPositions) -> Result<WheelsetForces, WheelRailError>,
    ) -> Result<(WheelsetForces, [f64; 2]), WheelRailError> {
        let (Some(r), Some(o)) = (self.rail_support, self.rail_states(k)) else {
            return Ok((at(&rails)?, [0.0; 2]));
        };
        if x.len() < o + r.states_per_wheelset() {
            return Ok((at(&rails)?, [0.0; 2]));
        }
        let y = [x[o], x[o + 1]];
        if !r.massless() {
            let dy = [x[o + 2], x[o + 3]];
            return Ok((at(&rails.deflected(y, dy))?, dy));
        }
        let (c, kr) = (r.damping_n_s_m, r.stiffness_n_m);
        let mut dy = [0.0; 2];
        let h = 1e-6;
        for _ in 0..20 {
            let f = at(&rails.deflected(y, dy))?;
            let p = RailSupport::rail_loads_n(&f);
            let g = [c * dy[0] + kr * y[0] - p[0], c * dy[1] + kr * y[1] - p[1]];
            let tol = |s: usize| 1e-11 * (p[s].abs() + kr * y[s].abs()) + 1e-8;
            if g[0].abs() <= tol(0) && g[1].abs() <= tol(1) {
                return Ok((f, dy));
            }
            let ph = RailSupport::rail_loads_n(&at(&rails.deflected(y, [dy[0] + h, dy[1] + h]))?);
            for s in 0..2 {
                // g' = c - dP/dy'; the creep force opposes the rail's
                // slip, so dP/dy' <= 0 and g' >= c (kept there).
                let dg = (c - (ph[s] - p[s]) / h).max(c);
                dy[s] -= g[s] / dg;
            }
        }
        Err(WheelRailError::OutOfRange(format!(
            "wheelset {}: the massless rail heads' rates did not converge in 20 Newton steps",
            self.wheelsets[k].name
        )))
    }

    /// The motion of wheelset `w` from the states `q`, `qd`.
    pub fn motion(&self, w: &WheelsetSlot, q: &[f64], qd: &[f64]) -> WheelsetMotion {
        WheelsetMotion {
            y: q[w.y],
            dy: qd[w.y],
            yaw: q[w.yaw],
            dyaw: qd[w.yaw],
            z: w.z.map(|i| (q[i], qd[i])),
            roll: w.roll.map(|i| (q[i], qd[i])),
        }
    }

    /// The wheel-rail forces of wheelset `k` under the suspension's full
    /// forces `f_full` (vertical change and roll moment on its body), at
    /// the track `local` with normal-acceleration factor `load_factor`.
    #[allow(clippy::too_many_arguments)]
    pub fn wheelset_forces(
        &self,
        k: usize,
        q: &[f64],
        qd: &[f64],
        rails: &RailPositions,
        local: &TrackLocal,
        v: f64,
        f_full: &[f64],
        load_factor: f64,
    ) -> Result<WheelsetForces, WheelRailError> {
        let w = &self.wheelsets[k];
        let load = WheelsetLoad {
            static_n: w.axle_load_n * load_factor,
            vertical_change_n: f_full[6 * w.body + Z],
            roll_moment_n_m: f_full[6 * w.body + ROLL],
        };
        w.law.forces_loaded(&self.motion(w, q, qd), rails, local, v, &load)
    }

    /// Adds the forces of a wheelset to the generalized forces `out`.
    pub fn add_wheelset(&self, k: usize, f: &WheelsetForces, out: &mut [f64]) {
        let w = &self.wheelsets[k];
        out[w.y] += f.force_y_n;
        out[w.yaw] += f.moment_z_n_m;
        if let Some(z) = w.z {
            out[z] += f.force_z_n;
        }
        if let Some(r) = w.roll {
            out[r] += f.moment_x_n_m;
        }
    }

    /// The cant base a track should use when it gives none: the rail-head
    /// distance `2 l_0` of the first wheelset [m].
    pub fn rail_head_distance_m(&self) -> Option<f64> {
        self.wheelsets.first().map(|w| 2.0 * w.l_0).filter(|d| *d > 0.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The full-kinematics suspension is the model's K_susp on the declared
    /// DOFs (the same sums of k g g^T), and a rigid motion of the whole
    /// vehicle (a translation, a yaw about the origin, a roll about the
    /// rail-level centreline) deflects nothing.
    #[test]
    fn full_kinematics_is_the_models_suspension() {
        let (asm, p) = crate::test_models::load(crate::models::EMU17, "emu17.toml");
        let veh = Vehicle::linear(&asm, &p, None).expect("vehicle");
        let n = veh.n;
        for j in 0..n {
            let mut q = vec![0.0; n];
            q[j] = 1e-3;
            let mut f = vec![0.0; 6 * veh.bodies.len()];
            veh.suspension_full(&veh.spread(&q), false, &mut f);
            let g = veh.project(&f);
            for (i, gi) in g.iter().enumerate() {
                let want = -veh.k_susp[(i, j)] * 1e-3;
                assert!((gi - want).abs() <= 1e-9 * veh.k_susp.amax() * 1e-3, "({i}, {j}): {gi} vs {want}");
            }
        }
        let mut t = vec![0.0; 6 * veh.bodies.len()];
        for b in 0..veh.bodies.len() {
            let x = veh.bodies[b].cg_m[0];
            // Lateral 2 mm, yaw 3 mrad about the origin, roll 5 mrad about the rail-level axis.
            veh.track_motion(b, 0.002 + 0.003 * x, 0.003, 0.005, &mut t);
        }
        let mut f = vec![0.0; t.len()];
        veh.suspension_full(&t, false, &mut f);
        let worst = f.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        assert!(worst < 1e-6, "a rigid motion loads the suspension: {worst} N");
    }
}
