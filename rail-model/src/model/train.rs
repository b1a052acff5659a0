//! Trains: `[[vehicle]]` includes another model file (or a built-in model)
//! as one vehicle of a consist, with a name prefix and an x offset.
//!
//! An included vehicle is built on its own, with its own file's errors and
//! locations, and then merged into the including model: every parameter,
//! body and input name gets the prefix (`c1_` + `k_px` = `c1_k_px`, so each
//! vehicle's parameters can be set on their own), every x position (body
//! cgs, element points) is shifted by the vehicle's `x`, and every matrix
//! index is renumbered. The including file couples vehicles with ordinary
//! `[[spring]]` and `[[damper]]` tables between prefixed bodies. Track
//! inputs keep their body, so their lags follow from the shifted positions.

use super::diagnostics::{ModelError, Source};
use super::ir::*;
use super::schema::RawVehicle;
use crate::symbolic::Expr;
use std::collections::BTreeMap;
use std::ops::Range;
use std::path::{Path, PathBuf};

/// How deeply vehicles may include vehicles (a train of trains of ...):
/// a file that includes itself stops here with an error instead of
/// recursing without end.
pub(crate) const MAX_INCLUDE_DEPTH: usize = 4;

/// One included vehicle, built from its own file.
pub(crate) struct Vehicle {
    /// The vehicle's validated model.
    pub(crate) model: Model,
    /// Prepended to its parameter, body and input names.
    pub(crate) prefix: String,
    /// Where the `prefix` is written in the including file.
    pub(crate) prefix_span: Range<usize>,
    /// The offset of the vehicle's file in the train's [`Source`].
    pub(crate) base: usize,
    /// Its bodies' indices in the train's body list start here.
    pub(crate) body_offset: usize,
    /// Its inputs' indices in the train's input list start here.
    pub(crate) input_offset: usize,
    /// Parameter name -> prefixed name, as expressions.
    rename: BTreeMap<String, Expr>,
}

fn span_shift(s: &Range<usize>, base: usize) -> Range<usize> {
    // An empty 0..0 span means "no place"; keep it so.
    if s.start == 0 && s.end == 0 {
        0..0
    } else {
        s.start + base..s.end + base
    }
}

/// Reads and builds the vehicles of `raw` (in file order), adding their
/// files to `train_src`. `base` is the including file's folder, `depth`
/// the include depth of the including file.
pub(crate) fn load(
    raw: &[RawVehicle],
    src: &Source,
    train_src: &mut Source,
    base: Option<&Path>,
    depth: usize,
) -> Result<Vec<Vehicle>, ModelError> {
    let mut out: Vec<Vehicle> = Vec::new();
    // Each distinct file is built once: a consist repeats its coach, and
    // building one from the same text, folder and depth gives the same model.
    let mut specs: Vec<&str> = Vec::new();
    for rv in raw {
        let prefix = rv.prefix.get_ref();
        if !prefix.chars().next().is_some_and(|c| c.is_ascii_alphabetic())
            || !prefix.chars().all(|c| c.is_ascii_alphanumeric() || c == '_')
        {
            return Err(src.error(
                rv.prefix.span(),
                format!("vehicle prefix '{prefix}' must start with a letter and hold only letters, digits and '_' (e.g. 'c1_')"),
            ));
        }
        if out.iter().any(|v| v.prefix == *prefix) {
            return Err(src.error(rv.prefix.span(), format!("two vehicles have the prefix '{prefix}'")));
        }
        if depth + 1 > MAX_INCLUDE_DEPTH {
            return Err(src.error(
                rv.model.span(),
                format!("vehicles nested more than {MAX_INCLUDE_DEPTH} deep (does a file include itself?)"),
            ));
        }
        let spec = rv.model.get_ref().as_str();
        let model = match specs.iter().position(|s| *s == spec) {
            Some(j) => out[j].model.clone(),
            None => open_vehicle(spec, rv, src, base, depth)?,
        };
        specs.push(spec);
        let rename = renaming(&model, prefix);
        let base_off = train_src.include(model.src.clone());
        out.push(Vehicle {
            model,
            prefix: prefix.clone(),
            prefix_span: rv.prefix.span(),
            base: base_off,
            body_offset: 0,
            input_offset: 0,
            rename,
        });
    }
    Ok(out)
}

/// Builds the vehicle model that `rv` names (see [`open`]); an error inside
/// its file says which `[[vehicle]]` brought it in.
fn open_vehicle(
    spec: &str,
    rv: &RawVehicle,
    src: &Source,
    base: Option<&Path>,
    depth: usize,
) -> Result<Model, ModelError> {
    let prefix = rv.prefix.get_ref();
    open(spec, &src.file, base, depth + 1).map_err(|e| match e {
        // An error inside the vehicle's file points there; say which
        // `[[vehicle]]` brought it in.
        ModelError::At { location, message, snippet } => ModelError::At {
            location,
            message: format!("{message} (in vehicle '{prefix}', included at {})", src.location(rv.model.span().start)),
            snippet,
        },
        ModelError::General(m) => src.error(rv.model.span(), m),
    })
}

/// Parameter name -> the prefixed name, as expressions.
fn renaming(model: &Model, prefix: &str) -> BTreeMap<String, Expr> {
    model.parameters.iter().map(|p| (p.name.clone(), Expr::sym(&format!("{prefix}{}", p.name)))).collect()
}

/// The model a `[[vehicle]]` names: a file relative to the including
/// file's folder, else a built-in model of that name. The file is named in
/// messages relative to the including file's name (`models/emu17.toml`
/// from `models/emu17_x2.toml`), as the user would write it.
fn open(spec: &str, including: &str, base: Option<&Path>, depth: usize) -> Result<Model, ModelError> {
    let path: PathBuf = match base {
        Some(b) => b.join(spec),
        None => PathBuf::from(spec),
    };
    if path.is_file() {
        let file = match Path::new(including).parent() {
            Some(d) => d.join(spec).display().to_string(),
            None => spec.to_string(),
        };
        let text = crate::files::read_text(&path, &file, "model file", crate::files::MAX_MODEL_BYTES)
            .map_err(|e| ModelError::General(e.to_string()))?;
        return Model::from_str_at(&text, &file, path.parent(), depth);
    }
    let stem = spec.strip_suffix(".toml").unwrap_or(spec);
    if let Some((name, text)) = crate::models::BUILTIN.iter().find(|(n, _)| *n == stem) {
        return Model::from_str_at(text, &format!("<built-in {name}.toml>"), None, depth);
    }
    let names: Vec<&str> = crate::models::BUILTIN.iter().map(|b| b.0).collect();
    Err(ModelError::General(format!(
        "vehicle model '{spec}' is neither a file ({}) nor a built-in model ({})",
        path.display(),
        names.join(", ")
    )))
}

impl Vehicle {
    fn name(&self, n: &str) -> String {
        format!("{}{n}", self.prefix)
    }

    fn expr(&self, e: &Expr) -> Expr {
        e.substitute(&self.rename)
    }

    fn shift_x(&self, p: &[Expr; 3], x: &Expr) -> [Expr; 3] {
        [Expr::add(vec![self.expr(&p[0]), x.clone()]), self.expr(&p[1]), self.expr(&p[2])]
    }

    /// The vehicle's parameters, renamed, for index `param_offset` on.
    pub(crate) fn parameters(&self) -> Vec<Parameter> {
        self.model
            .parameters
            .iter()
            .map(|p| {
                let mut q = p.clone();
                q.name = self.name(&p.name);
                q.expr = self.expr(&p.expr);
                if q.expr.has_symbols() {
                    q.text = q.expr.to_string();
                }
                q.span = span_shift(&p.span, self.base);
                q
            })
            .collect()
    }

    /// The vehicle's bodies, renamed and shifted by `x` [m].
    pub(crate) fn bodies(&self, x: &Expr) -> Vec<Body> {
        self.model
            .bodies
            .iter()
            .map(|b| {
                let mut c = b.clone();
                c.name = self.name(&b.name);
                c.label = format!("{} {}", self.prefix.trim_end_matches('_'), b.label);
                c.mass = self.expr(&b.mass);
                c.inertia = b.inertia.clone().map(|j| j.map(|j| self.expr(&j)));
                c.cg = self.shift_x(&b.cg, x);
                c.mass_span = span_shift(&b.mass_span, self.base);
                c.inertia_span = b.inertia_span.clone().map(|s| span_shift(&s, self.base));
                c
            })
            .collect()
    }

    /// The vehicle's springs or dampers, on the train's body indices.
    pub(crate) fn elements(&self, list: &[Element], x: &Expr) -> Vec<Element> {
        list.iter()
            .map(|e| {
                let mut c = e.clone();
                c.name = format!("{}: {}", self.prefix.trim_end_matches('_'), e.name);
                c.bodies = e.bodies.map(|b| b.map(|b| b + self.body_offset));
                c.point = self.shift_x(&e.point, x);
                c.coefficient = self.expr(&e.coefficient);
                c
            })
            .collect()
    }

    /// The vehicle's elements with internal states or nonlinear
    /// characteristics, renamed and shifted as [`Self::elements`]; a
    /// friction's normal-load source is renumbered by the offsets of the
    /// vehicle's springs and elements in the train's lists.
    pub(crate) fn suspension_elements(
        &self,
        x: &Expr,
        spring_offset: usize,
        element_offset: usize,
    ) -> Vec<super::elements::SuspensionElement> {
        use super::elements::{ElementKind, NormalLoadFrom};
        self.model
            .elements
            .iter()
            .map(|e| {
                let mut c = e.map_exprs(&|x| self.expr(x));
                c.name = format!("{}: {}", self.prefix.trim_end_matches('_'), e.name);
                c.bodies = e.bodies.map(|b| b.map(|b| b + self.body_offset));
                c.point = self.shift_x(&e.point, x);
                if let ElementKind::Friction { normal_from: Some((from, _)), .. } = &mut c.kind {
                    *from = match from {
                        NormalLoadFrom::Spring(i) => NormalLoadFrom::Spring(*i + spring_offset),
                        NormalLoadFrom::Element(i) => NormalLoadFrom::Element(*i + element_offset),
                    };
                }
                c
            })
            .collect()
    }

    /// The vehicle's track inputs, renamed, on the train's body indices.
    pub(crate) fn inputs(&self) -> Vec<Input> {
        self.model
            .inputs
            .iter()
            .map(|i| Input { name: self.name(&i.name), body: i.body + self.body_offset, channel: i.channel })
            .collect()
    }

    /// The vehicle's `[[wheelset]]` elements, on the train's body indices,
    /// their expressions in the prefixed parameters.
    pub(crate) fn wheelsets(&self) -> Vec<WheelsetElement> {
        let e = |x: &Expr| self.expr(x);
        self.model
            .wheelsets
            .iter()
            .map(|w| WheelsetElement {
                name: format!("{}: {}", self.prefix.trim_end_matches('_'), w.name),
                body: w.body + self.body_offset,
                lambda_e: e(&w.lambda_e),
                l_0: e(&w.l_0),
                r0: e(&w.r0),
                f11: e(&w.f11),
                f22: e(&w.f22),
                f23: e(&w.f23),
                f33: e(&w.f33),
                sigma: e(&w.sigma),
                epsilon: e(&w.epsilon),
                delta_0: e(&w.delta_0),
                axle_load: w.axle_load.as_ref().map(e),
                gravitational_lateral: w.gravitational_lateral,
                gravitational_yaw: w.gravitational_yaw,
                vertical_stiffness: w.vertical_stiffness.as_ref().map(e),
                vertical_damping: w.vertical_damping.as_ref().map(e),
                flange: w.flange.as_ref().map(|f| FlangeData {
                    clearance: e(&f.clearance),
                    angle: e(&f.angle),
                    stiffness: e(&f.stiffness),
                }),
                profiles: w.profiles.clone(),
                location: w.location.clone(),
            })
            .collect()
    }

    /// The vehicle's declared outputs, renamed (`c1_car_lateral`), on the
    /// train's body and (unsorted) input indices and shifted by `x`. Its
    /// default stays a default only if `keep_default` (the first vehicle of
    /// a train that declares no default of its own).
    pub(crate) fn outputs(&self, x: &Expr, keep_default: bool) -> Vec<super::output::DeclaredOutput> {
        use super::output::Relative;
        self.model
            .outputs
            .iter()
            .map(|o| {
                let mut c = o.clone();
                c.name = self.name(&o.name);
                c.body = o.body + self.body_offset;
                c.at = [
                    o.at[0].as_ref().map(|e| Expr::add(vec![self.expr(e), x.clone()])),
                    o.at[1].as_ref().map(|e| self.expr(e)),
                    o.at[2].as_ref().map(|e| self.expr(e)),
                ];
                c.relative = match o.relative {
                    Relative::Absolute => Relative::Absolute,
                    Relative::Body(b) => Relative::Body(b + self.body_offset),
                    Relative::Track(i) => Relative::Track(i + self.input_offset),
                };
                c.explicit_default = keep_default && o.explicit_default;
                c
            })
            .collect()
    }

    /// The vehicle's contact forces on the train's DOF and input indices;
    /// `dof_of(body, kind)` is the train's DOF index.
    pub(crate) fn contacts(
        &self,
        dof_of: &dyn Fn(usize, DofKind) -> Option<usize>,
    ) -> Result<Vec<ContactForce>, ModelError> {
        let local = &self.model.dofs;
        let map = |i: usize| {
            let d = local[i];
            dof_of(d.body + self.body_offset, d.kind).ok_or_else(|| {
                ModelError::General(format!("internal error: vehicle '{}' lost a DOF in the merge", self.prefix))
            })
        };
        let mut out = Vec::new();
        for c in &self.model.contacts {
            let mut terms = Vec::new();
            for (r, e) in &c.terms {
                let r = match *r {
                    StateRef::Displacement(i) => StateRef::Displacement(map(i)?),
                    StateRef::Rate(i) => StateRef::Rate(map(i)?),
                    StateRef::Input(i) => StateRef::Input(i + self.input_offset),
                    StateRef::InputRate(i) => StateRef::InputRate(i + self.input_offset),
                };
                terms.push((r, self.expr(e)));
            }
            let mut f = c.clone();
            f.name = format!("{}: {}", self.prefix.trim_end_matches('_'), c.name);
            f.dof = map(c.dof)?;
            f.terms = terms;
            out.push(f);
        }
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    use super::super::{Model, ModelError};
    use crate::assemble::SymbolicSystem;
    use std::path::PathBuf;

    /// A restrained wheelset with a track input: the smallest vehicle with
    /// every kind of item (parameter, body, spring, contact, input).
    const WHEELSET: &str = r#"
[model]
name = "ws"
[parameters]
m = { value = 1500, unit = "kg", source = "test" }
J = { value = 800, unit = "kg m^2", source = "test" }
k = { value = 2e6, unit = "N/m", source = "test" }
a = { value = 0.5, unit = "m", source = "test" }
[[body]]
name = "w"
mass = "m"
inertia = { yaw = "J" }
dofs = ["y", "yaw"]
cg = { x = "a" }
[[spring]]
bodies = ["w", "ground"]
direction = "y"
at = { x = "a" }
k = "k"
[[contact]]
bodies = ["w"]
[contact.forces]
y = "-k*(y - u)"
"#;

    fn dir(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("rail-train-{}-{name}", std::process::id()));
        std::fs::create_dir_all(&d).expect("temp dir");
        std::fs::write(d.join("ws.toml"), WHEELSET).expect("write vehicle");
        d
    }

    fn train(name: &str, body: &str) -> Result<Model, ModelError> {
        let d = dir(name);
        let text = format!(
            "[model]\nname = \"t\"\n[parameters]\nL = {{ value = 10, unit = \"m\", source = \"test\" }}\nk_c = {{ value = 1e5, unit = \"N/m\", source = \"test\" }}\n{body}"
        );
        let f = d.join("train.toml");
        std::fs::write(&f, &text).expect("write train");
        Model::from_path(&f)
    }

    const TWO: &str = r#"
[[vehicle]]
model = "ws.toml"
prefix = "a_"
[[vehicle]]
model = "ws.toml"
prefix = "b_"
x = "-L"
[[spring]]
bodies = ["a_w", "b_w"]
direction = "y"
at = { x = "-L/2" }
k = "k_c"
"#;

    #[test]
    fn vehicles_are_renamed_shifted_and_coupled() {
        let m = train("two", TWO).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(m.dof_names(), ["a_w.y", "a_w.yaw", "b_w.y", "b_w.yaw"]);
        assert_eq!(m.inputs.iter().map(|i| i.name.as_str()).collect::<Vec<_>>(), ["a_w.u", "b_w.u"]);
        let p = m.parameter_values(&[]).expect("values");
        let lookup = |n: &str| m.parameter_index(n).map(|i| p[i]);
        // b's cg is its own x = a = 0.5 m, shifted by -L = -10 m.
        let cg_b = m.bodies[1].cg[0].eval(&lookup).expect("cg");
        assert_eq!((m.bodies[0].cg[0].eval(&lookup).expect("cg"), cg_b), (0.5, -9.5));
        // Two vehicle springs and the coupler.
        assert_eq!(m.springs.len(), 3);
        let sys = SymbolicSystem::new(&m);
        let ev = |m: &crate::assemble::SymMatrix, i, j| m.get(i, j).eval(&lookup).expect("entry");
        // K_susp[a_w.y, a_w.y] = k + k_c (own spring + coupler), the
        // coupling entry -k_c, the contact stiffness k on each wheelset and
        // the input column of each wheelset in its own row only.
        assert_eq!(ev(&sys.k_susp, 0, 0), 2e6 + 1e5);
        assert_eq!(ev(&sys.k_susp, 0, 2), -1e5);
        assert_eq!(ev(&sys.k_susp, 2, 2), 2e6 + 1e5);
        assert_eq!((ev(&sys.k_contact, 0, 0), ev(&sys.k_contact, 2, 2)), (2e6, 2e6));
        assert_eq!((ev(&sys.b, 0, 0), ev(&sys.b, 2, 1), ev(&sys.b, 0, 1), ev(&sys.b, 2, 0)), (2e6, 2e6, 0.0, 0.0));
    }

    #[test]
    fn one_vehicle_is_set_on_its_own() {
        let m = train("set", TWO).unwrap_or_else(|e| panic!("{e}"));
        let p = m.parameter_values(&[("b_k".into(), 1.0)]).expect("values");
        let at = |n: &str| p[m.parameter_index(n).expect(n)];
        assert_eq!((at("a_k"), at("b_k")), (2e6, 1.0));
        // An override that breaks a vehicle's mass points into the
        // vehicle's file, at the mass of its body.
        let e = m.parameter_values(&[("b_m".into(), -1.0)]).expect_err("negative mass");
        let loc = e.location().expect("located");
        assert!(loc.file.ends_with("ws.toml") && loc.line == 11, "{e}");
    }

    #[test]
    fn errors_point_at_the_vehicle_or_inside_it() {
        let msg = |body: &str, name: &str| train(name, body).expect_err("must fail").to_string();
        let e = msg("[[vehicle]]\nmodel = \"nope.toml\"\nprefix = \"a_\"\n", "missing");
        assert!(e.contains("train.toml:7:9") && e.contains("neither a file"), "{e}");
        let e = msg("[[vehicle]]\nmodel = \"ws.toml\"\nprefix = \"1a\"\n", "prefix");
        assert!(e.contains("must start with a letter"), "{e}");
        let e = msg(
            "[[vehicle]]\nmodel = \"ws.toml\"\nprefix = \"a_\"\n[[vehicle]]\nmodel = \"ws.toml\"\nprefix = \"a_\"\n",
            "dup",
        );
        assert!(e.contains("two vehicles have the prefix 'a_'"), "{e}");
        let e = msg(
            "[[body]]\nname = \"a_w\"\nmass = 1\ndofs = [\"y\"]\n[[vehicle]]\nmodel = \"ws.toml\"\nprefix = \"a_\"\n",
            "clash",
        );
        assert!(e.contains("its body 'a_w' is already a body here"), "{e}");
        let e = msg(
            "a_k = { value = 1, source = \"test\" }\n[[vehicle]]\nmodel = \"ws.toml\"\nprefix = \"a_\"\n",
            "pclash",
        );
        assert!(e.contains("becomes 'a_k', which is already a name here"), "{e}");
        // A file that includes itself stops at the depth limit.
        let e = msg("[[vehicle]]\nmodel = \"train.toml\"\nprefix = \"a_\"\n", "self");
        assert!(e.contains("nested more than 4 deep"), "{e}");
        // An error inside the vehicle's file is located there and names
        // the [[vehicle]] that brought it in.
        let d = dir("inner");
        std::fs::write(d.join("bad.toml"), WHEELSET.replace("mass = \"m\"", "mass = \"mm\"")).expect("write");
        std::fs::write(
            d.join("train.toml"),
            "[model]\nname = \"t\"\n[[vehicle]]\nmodel = \"bad.toml\"\nprefix = \"a_\"\n",
        )
        .expect("write");
        let e = Model::from_path(&d.join("train.toml")).expect_err("bad vehicle");
        let loc = e.location().expect("located");
        assert!(loc.file.ends_with("bad.toml") && loc.line == 11, "{e}");
        assert!(e.message().contains("unknown parameter 'mm'") && e.message().contains("in vehicle 'a_'"), "{e}");
    }
}
