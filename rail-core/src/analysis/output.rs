//! Response outputs `x = c^T q + d^T u`: the one resolver that turns what
//! a user names (a declared `[[output]]`, a DOF `c.y`, a point
//! `c.y@7.315,0,-0.497`, or nothing: the model's default) into output
//! coefficients. Every command and the Python module call
//! [`Output::resolve`] (or [`Output::parse`] for a given name).
//!
//! Kinematics (small rotations, vehicle frame x forward, y right, z down):
//! a point P of a body moves by `u(P) = u + theta x (P - cg)`, so the
//! lateral displacement of P is `y + psi (X - x_cg) - phi (Z - z_cg)`
//! (`rail_model::kinematics`). A relative output subtracts the same motion
//! of another body at the same point, or the track irregularity `u` [m] the
//! body sees (the `d^T u` term, a direct feedthrough of the input).

use crate::model::{DeclaredOutput, DofKind, Model, Relative};
use crate::response::{ResponseError, MAX_POINT_DISTANCE_M};
use nalgebra::DVector;

/// A response output `x = c^T q + d^T u`: a DOF, a point of a body, or a
/// declared output (possibly relative to another body or to the track).
#[derive(Clone, Debug, PartialEq)]
pub struct Output {
    /// The name as given (declared name or spec), e.g. `car_lateral`, `c.y`, `c.y@7.315,0,-0.497`.
    pub name: String,
    /// Human description, e.g. `car lateral at cg`.
    pub description: String,
    /// Sparse `c`: (dof index, coefficient).
    pub coeffs: Vec<(usize, f64)>,
    /// Sparse `d`: (input index, coefficient) of the track inputs `u` [m]
    /// that enter directly (outputs relative to the track); empty otherwise.
    pub input_coeffs: Vec<(usize, f64)>,
    /// The direction of the output: a translation (m) or a rotation (rad).
    pub direction: DofKind,
    /// `true` for an angle (rad), `false` for a displacement (m); `direction.is_rotation()`.
    pub rotation: bool,
}

/// Where an output came from, for messages (`rail response` prints it).
pub const FALLBACK_RULE: &str =
    "the model declares no [[output]]: the lateral (y) displacement at the cg of its heaviest body with a y DOF";

impl Output {
    /// The SI unit of the displacement-type output.
    pub fn unit(&self) -> &'static str {
        crate::statespace::Quantity::Displacement.unit(self.rotation)
    }

    /// A dense coefficient vector of length `n`.
    pub fn dense(&self, n: usize) -> DVector<f64> {
        let mut c = DVector::zeros(n);
        for &(i, a) in &self.coeffs {
            if i < n {
                c[i] += a;
            }
        }
        c
    }

    /// The dense feedthrough `d` of the `ni` track inputs.
    pub fn dense_inputs(&self, ni: usize) -> Vec<f64> {
        let mut d = vec![0.0; ni];
        for &(i, a) in &self.input_coeffs {
            if i < ni {
                d[i] += a;
            }
        }
        d
    }

    /// The output a command uses: `spec` when given ([`Output::parse`]),
    /// else the model's default ([`Output::default_for`]).
    pub fn resolve(model: &Model, params: &[f64], spec: Option<&str>) -> Result<Output, ResponseError> {
        match spec {
            Some(s) => Output::parse(model, params, s),
            None => Output::default_for(model, params),
        }
    }

    /// The model's default output: its declared default (`default = true`,
    /// else the first `[[output]]`); with none declared, [`FALLBACK_RULE`]:
    /// the lateral DOF of the heaviest body that has one (the car body of a
    /// vehicle, the body ride comfort is judged on; the first in file order
    /// on a tie). A model with no lateral DOF at all must name its output.
    pub fn default_for(model: &Model, params: &[f64]) -> Result<Output, ResponseError> {
        if let Some(d) = model.default_output() {
            return Output::from_declared(model, params, d);
        }
        let lookup = |n: &str| model.parameter_index(n).map(|j| params[j]);
        let mut best: Option<(usize, f64)> = None;
        for (bi, b) in model.bodies.iter().enumerate() {
            if !b.dofs.contains(&DofKind::Y) {
                continue;
            }
            let m = b.mass.eval(&lookup).map_err(|m| ResponseError::Output {
                spec: "(default)".into(),
                message: format!("the mass of body '{}': {m}", b.name),
            })?;
            if best.is_none_or(|(_, bm)| m > bm) {
                best = Some((bi, m));
            }
        }
        let Some((bi, _)) = best else {
            return Err(ResponseError::Output {
                spec: "(default)".into(),
                message: format!(
                    "model '{}' declares no [[output]] and no body has a lateral (y) DOF: give --output (a DOF such as {}) or declare an [[output]] (docs/model-format.md)",
                    model.name,
                    model.dof_names().first().map(String::as_str).unwrap_or("body.dof")
                ),
            });
        };
        let mut o = Output::parse(model, params, &format!("{}.y", model.bodies[bi].name))?;
        o.description = format!("{} (default: {FALLBACK_RULE})", o.description);
        Ok(o)
    }

    /// Parses an output name against a model:
    ///
    /// * `NAME`, a declared `[[output]]` of the model;
    /// * `BODY.DOF`, a DOF of the model, e.g. `c.y`, `w1.yaw`;
    /// * `BODY.AXIS@X,Y,Z`, the displacement along AXIS (`x`, `y` or `z`)
    ///   of the point (X, Y, Z) [m] of BODY, in the model frame (x forward,
    ///   y right, z down; the frame of the bodies' `cg`). Small rotations:
    ///   `u(P) = u + theta x (P - cg)`, so the lateral displacement is
    ///   `y + psi (X - x_cg) - phi (Z - z_cg)`; DOFs the body does not have
    ///   contribute nothing.
    pub fn parse(model: &Model, params: &[f64], spec: &str) -> Result<Output, ResponseError> {
        let err = |m: String| ResponseError::Output { spec: spec.to_string(), message: m };
        let s = spec.trim();
        if let Some(d) = model.output(s) {
            return Output::from_declared(model, params, d);
        }
        let (head, point) = match s.split_once('@') {
            Some((h, p)) => (h.trim(), Some(p.trim())),
            None => (s, None),
        };
        let Some(pt) = point else {
            let i = model.dof_index(head).ok_or_else(|| {
                let declared: Vec<&str> = model.outputs.iter().map(|o| o.name.as_str()).collect();
                let mut names = declared.clone();
                let dofs = model.dof_names();
                names.extend(dofs.iter().map(String::as_str));
                let hint = crate::model::did_you_mean(head, &names);
                err(if declared.is_empty() {
                    format!("no such DOF; expected one of {}{hint}", dofs.join(", "))
                } else {
                    format!(
                        "no such DOF or declared output; declared outputs: {}; DOFs: {}{hint}",
                        declared.join(", "),
                        dofs.join(", ")
                    )
                })
            })?;
            let kind = model.dofs[i].kind;
            return Ok(Output {
                name: s.to_string(),
                description: format!("{} (DOF)", model.dof_label(i)),
                coeffs: vec![(i, 1.0)],
                input_coeffs: Vec::new(),
                direction: kind,
                rotation: kind.is_rotation(),
            });
        };
        let (bname, axis) =
            head.split_once('.').ok_or_else(|| err("expected BODY.AXIS@X,Y,Z, e.g. c.y@7.315,0,-0.497".into()))?;
        let body = model.body_index(bname).ok_or_else(|| {
            err(format!(
                "no body '{bname}'; expected one of {}",
                model.bodies.iter().map(|b| b.name.as_str()).collect::<Vec<_>>().join(", ")
            ))
        })?;
        let kind = DofKind::from_key(axis)
            .filter(|k| !k.is_rotation())
            .ok_or_else(|| err(format!("axis '{axis}' must be x, y or z for a point output")))?;
        let coords: Vec<f64> = pt
            .split(',')
            .map(|t| {
                t.trim().parse::<f64>().map_err(|_| err(format!("'{t}' is not a number (point coordinates in m)")))
            })
            .collect::<Result<_, _>>()?;
        if coords.len() != 3 || coords.iter().any(|x| !x.is_finite()) {
            return Err(err("expected three finite coordinates X,Y,Z in m".into()));
        }
        let p = [coords[0], coords[1], coords[2]];
        let coeffs = point_coeffs(model, params, body, kind, &p).map_err(err)?;
        if coeffs.is_empty() {
            return Err(err(format!("body '{bname}' has no DOF that moves the point along {axis}")));
        }
        Ok(Output {
            name: s.to_string(),
            description: format!(
                "{} {}-displacement at ({}, {}, {}) m",
                model.bodies[body].label, axis, coords[0], coords[1], coords[2]
            ),
            coeffs,
            input_coeffs: Vec::new(),
            direction: kind,
            rotation: false,
        })
    }

    /// The coefficients of a declared output at the parameter values `params`.
    pub fn from_declared(model: &Model, params: &[f64], d: &DeclaredOutput) -> Result<Output, ResponseError> {
        let err = |m: String| ResponseError::Output { spec: d.name.clone(), message: format!("{m} ({})", d.location) };
        let b = &model.bodies[d.body];
        let lookup = |n: &str| model.parameter_index(n).map(|j| params[j]);
        let mut coeffs = Vec::new();
        let mut at_text = String::new();
        if d.direction.is_rotation() {
            let rot = |body: usize| model.dofs.iter().position(|q| q.body == body && q.kind == d.direction);
            let i = rot(d.body).ok_or_else(|| err(format!("body '{}' has no {} DOF", b.name, d.direction.key())))?;
            coeffs.push((i, 1.0));
            if let Relative::Body(o) = d.relative {
                let j = rot(o)
                    .ok_or_else(|| err(format!("body '{}' has no {} DOF", model.bodies[o].name, d.direction.key())))?;
                coeffs.push((j, -1.0));
            }
        } else {
            let mut p = [0.0; 3];
            for ((pk, at), cg) in p.iter_mut().zip(&d.at).zip(&b.cg) {
                *pk = at.as_ref().unwrap_or(cg).eval(&lookup).map_err(|m| err(format!("the point: {m}")))?;
            }
            if d.at.iter().any(Option::is_some) {
                at_text = format!(" at ({}, {}, {}) m", p[0], p[1], p[2]);
            } else {
                at_text = " at the cg".into();
            }
            coeffs = point_coeffs(model, params, d.body, d.direction, &p).map_err(&err)?;
            if let Relative::Body(o) = d.relative {
                for (j, a) in point_coeffs(model, params, o, d.direction, &p).map_err(&err)? {
                    coeffs.push((j, -a));
                }
            }
            if coeffs.is_empty() {
                return Err(err(format!(
                    "no DOF moves the point{at_text} of body '{}' along {}",
                    b.name,
                    d.direction.key()
                )));
            }
        }
        let input_coeffs = match d.relative {
            Relative::Track(i) => vec![(i, -1.0)],
            _ => Vec::new(),
        };
        let against = match d.relative {
            Relative::Absolute => String::new(),
            Relative::Body(o) => format!(" relative to {}", model.bodies[o].label),
            Relative::Track(_) => " relative to the track (minus u)".into(),
        };
        let description = d.description.clone().unwrap_or_else(|| {
            if d.direction.is_rotation() {
                format!("{} {}{against}", b.label, d.direction.word())
            } else {
                format!("{} {}{at_text}{against}", b.label, d.direction.word())
            }
        });
        Ok(Output {
            name: d.name.clone(),
            description,
            coeffs,
            input_coeffs,
            direction: d.direction,
            rotation: d.direction.is_rotation(),
        })
    }
}

/// `(dof, coefficient)` of the displacement along `kind` (a translation) of
/// the point `p` [m, vehicle frame] of body `body`.
fn point_coeffs(
    model: &Model,
    params: &[f64],
    body: usize,
    kind: DofKind,
    p: &[f64; 3],
) -> Result<Vec<(usize, f64)>, String> {
    if let Some(c) = p.iter().find(|x| x.abs() > MAX_POINT_DISTANCE_M) {
        return Err(format!(
            "coordinate {c:e} m is more than {MAX_POINT_DISTANCE_M:e} m from the model origin: expected a point on the vehicle"
        ));
    }
    let lookup = |n: &str| model.parameter_index(n).map(|j| params[j]);
    let b = &model.bodies[body];
    let mut cg = [0.0; 3];
    for (k, e) in b.cg.iter().enumerate() {
        cg[k] = e.eval(&lookup).map_err(|m| format!("body cg: {m}"))?;
    }
    let r = [p[0] - cg[0], p[1] - cg[1], p[2] - cg[2]];
    Ok(rail_model::kinematics::point_participation(&model.dofs, body, kind.axis(), &r))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::assemble::Assembler;
    use crate::response::{self, GridSpec, InputGeometry, Method, ModelSetup, Spacing};

    fn emu17() -> (Assembler, Vec<f64>) {
        let model = Model::from_str(crate::models::EMU17, "emu17.toml").expect("model");
        let asm = Assembler::new(model).expect("asm");
        let p = asm.parameters(&[]).expect("params");
        (asm, p)
    }

    fn same(a: &[(usize, f64)], b: &[(usize, f64)], n: usize) {
        let dense = |c: &[(usize, f64)]| {
            let mut v = vec![0.0; n];
            for &(i, x) in c {
                v[i] += x;
            }
            v
        };
        let (da, db) = (dense(a), dense(b));
        for (x, y) in da.iter().zip(&db) {
            assert!((x - y).abs() <= 1e-12 * x.abs().max(y.abs()).max(1.0), "{da:?} vs {db:?}");
        }
    }

    /// Each declared output of emu17.toml resolves to the coefficients of
    /// the equivalent spec (rel 1e-12): the default is `c.y` exactly; a
    /// point is `c.y@X,Y,Z` at the cg's other coordinates; a stroke is the
    /// difference of the two bodies' point outputs; `w1_track` is `w1.y`
    /// with the feedthrough -1 of w1's input.
    #[test]
    fn declared_outputs_equal_their_specs() {
        let (asm, p) = emu17();
        let m = &asm.model;
        let n = m.ndof();
        let val = |name: &str| p[m.parameter_index(name).expect("param")];
        let d = Output::resolve(m, &p, None).expect("default");
        assert_eq!(d.name, "car_lateral");
        assert_eq!(d.coeffs, Output::parse(m, &p, "c.y").expect("c.y").coeffs);
        assert!(d.input_coeffs.is_empty() && d.direction == DofKind::Y);
        let zc = -val("z_c");
        let above = Output::parse(m, &p, "car_lateral_above_bogie1").expect("declared");
        let spec = Output::parse(m, &p, &format!("c.y@{},0,{zc}", val("l_c"))).expect("spec");
        same(&above.coeffs, &spec.coeffs, n);
        let pt = format!("{},{},{}", val("l_c"), val("l_s"), -val("z_ss"));
        let stroke = Output::parse(m, &p, "secondary_lateral_stroke_1").expect("stroke");
        let car = Output::parse(m, &p, &format!("c.y@{pt}")).expect("car");
        let bogie = Output::parse(m, &p, &format!("b1.y@{pt}")).expect("bogie");
        let mut diff = car.coeffs.clone();
        diff.extend(bogie.coeffs.iter().map(|&(i, a)| (i, -a)));
        same(&stroke.coeffs, &diff, n);
        let track = Output::parse(m, &p, "w1_track").expect("track");
        assert_eq!(track.coeffs, Output::parse(m, &p, "w1.y").expect("w1.y").coeffs);
        let w1 = m.inputs.iter().position(|i| m.bodies[i.body].name == "w1").expect("w1 input");
        assert_eq!(track.input_coeffs, vec![(w1, -1.0)]);
        let roll = Output::parse(m, &p, "car_roll").expect("roll");
        assert!(roll.rotation && roll.unit() == "rad" && roll.direction == DofKind::Roll);
        let e = Output::parse(m, &p, "car_lateal").expect_err("typo");
        assert!(e.to_string().contains("did you mean 'car_lateral'"), "{e}");
    }

    /// The response of a declared output equals that of its spec exactly
    /// (same coefficients, same route); and the wheelset relative to the
    /// track follows the track at low frequency: at 0.1 Hz (wavelength
    /// 83 m at 30 km/h, 30 times the wheelbase) |w1.y - u|^2 / S_u is below
    /// 1 % of |w1.y|^2 / S_u (about 1, 1.14 measured: the vehicle rides the long
    /// wave), the feedthrough entering with the right sign.
    #[test]
    fn responses_of_declared_outputs() {
        let (asm, p) = emu17();
        let m = &asm.model;
        let geometry = InputGeometry::from_model(m, &p).expect("geometry");
        let spectrum = crate::track::TrackSpectrum::by_name("fra5-alignment").expect("psd");
        let grid = GridSpec { start_hz: 0.1, stop_hz: 20.0, points: 200, spacing: Spacing::Log, refine: 1.0 };
        let run = |o: &Output| {
            let s = ModelSetup {
                asm: &asm,
                params: &p,
                geometry: &geometry,
                output: o,
                excitation: &crate::response::Excitation::alignment(spectrum.clone()),
                grid,
                formula: response::Formula::Exact,
                method: Method::Modal,
            };
            response::analyze_model(&s, 30.0 / 3.6).expect("response")
        };
        let a = run(&Output::resolve(m, &p, None).expect("default"));
        let b = run(&Output::parse(m, &p, "c.y").expect("c.y"));
        assert_eq!(a.psd.displacement, b.psd.displacement);
        assert_eq!(a.rms, b.rms);
        let abs = run(&Output::parse(m, &p, "w1.y").expect("w1.y"));
        let rel = run(&Output::parse(m, &p, "w1_track").expect("w1_track"));
        assert!((abs.psd.gain[0] - 1.0).abs() < 0.25, "{}", abs.psd.gain[0]);
        assert!(rel.psd.gain[0] < 1e-2 * abs.psd.gain[0], "{} vs {}", rel.psd.gain[0], abs.psd.gain[0]);
    }

    /// A model with no [[output]] falls back to the heaviest body's lateral DOF.
    #[test]
    fn fallback_is_the_heaviest_lateral_body() {
        let model = Model::from_str(include_str!("../../../models/bogie.toml"), "bogie.toml").expect("model");
        let asm = Assembler::new(model).expect("asm");
        let p = asm.parameters(&[]).expect("params");
        let o = Output::resolve(&asm.model, &p, None).expect("fallback");
        assert_eq!(o.name, "b.y");
        assert!(o.description.contains("declares no [[output]]"), "{}", o.description);
    }
}
