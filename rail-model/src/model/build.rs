//! Validation: the raw schema becomes the IR, every name resolved and every
//! expression checked, each error pointing at its place in the file.

use super::diagnostics::{did_you_mean, ModelError, Source};
use super::dims::Role;
use super::elements::SuspensionElement;
use super::ir::*;
use super::schema::*;
use super::train;
use crate::profile;
use crate::symbolic::{self, linear_in, CallArg, Expr, ExprError, NameKind};
use indexmap::IndexMap;
use std::collections::BTreeSet;
use std::ops::Range;
use toml::Spanned;

mod elements;
mod wheelset;

pub(crate) use elements::Placement;

/// The track input `u` (or its rate `du`, `rate`) of body `bi`, named
/// `name`: its column, made on the body's first use (in order of first
/// use; sorted into body order once every contact term is read).
fn input_ref(inputs: &mut Vec<Input>, bi: usize, name: &str, rate: bool) -> StateRef {
    let ii = match inputs.iter().position(|inp| inp.body == bi) {
        Some(ii) => ii,
        None => {
            inputs.push(Input { name: format!("{name}.u"), body: bi });
            inputs.len() - 1
        }
    };
    if rate {
        StateRef::InputRate(ii)
    } else {
        StateRef::Input(ii)
    }
}

pub(crate) struct Builder<'a> {
    pub(crate) src: &'a Source,
    /// Folder that relative file arguments (profiles of `conicity`) are
    /// relative to: the model file's.
    pub(crate) base: Option<&'a std::path::Path>,
    /// Where load-time function values came from, gathered while a
    /// parameter's expression is parsed.
    pub(crate) provenance: std::cell::RefCell<Vec<String>>,
    /// How many `[[vehicle]]` includes led to this file (0 for the file
    /// the user named).
    pub(crate) depth: usize,
    /// What is known of each parameter's dimension, filled once the
    /// parameters are sorted (see `unit_values.rs`).
    pub(crate) dims: std::cell::RefCell<super::unit_values::ParamDims>,
}

/// Which names an expression may use.
#[derive(Clone, Copy)]
pub(super) enum Scope<'m> {
    /// Parameters only.
    Params(&'m IndexMap<String, usize>),
    /// Parameters, `v`, and the states and input of one body.
    Contact(&'m IndexMap<String, usize>, &'m [DofKind]),
}

impl Builder<'_> {
    /// Span of the expression text inside the TOML value at `span`.
    fn inner_offset(&self, span: &Range<usize>) -> usize {
        let raw = self.src.text.get(span.clone()).unwrap_or("");
        if raw.starts_with("\"\"\"") || raw.starts_with("'''") {
            span.start + 3
        } else if raw.starts_with('"') || raw.starts_with('\'') {
            span.start + 1
        } else {
            span.start
        }
    }

    pub(super) fn expr(&self, v: &SExpr, scope: Scope, what: &str) -> Result<Expr, ModelError> {
        let span = v.span();
        match v.get_ref() {
            ExprValue::Num(x) => {
                if x.is_nan() {
                    return Err(self.src.error(span, format!("{what}: NaN is not a value")));
                }
                Ok(Expr::Num(*x))
            }
            ExprValue::Text(t) => self.parse_text(t, span, scope, what),
        }
    }

    fn parse_text(&self, t: &str, span: Range<usize>, scope: Scope, what: &str) -> Result<Expr, ModelError> {
        let base = self.inner_offset(&span);
        let resolve = |name: &str| -> Result<NameKind, String> {
            if let Some(c) = constant(name) {
                return Ok(NameKind::Value(Expr::Num(c)));
            }
            let params = match scope {
                Scope::Params(p) | Scope::Contact(p, _) => p,
            };
            if params.contains_key(name) {
                return Ok(NameKind::Symbol);
            }
            if let Scope::Contact(_, dofs) = scope {
                if name == "v" || name == "u" || name == "du" {
                    return Ok(NameKind::Symbol);
                }
                for d in DofKind::ALL {
                    if name == d.symbol() || name.strip_prefix('d') == Some(d.symbol()) {
                        if dofs.contains(&d) {
                            return Ok(NameKind::Symbol);
                        }
                        return Err(format!(
                            "'{name}' refers to the {} DOF, which this body does not declare (its dofs: {})",
                            d.key(),
                            dofs.iter().map(|d| d.key()).collect::<Vec<_>>().join(", ")
                        ));
                    }
                }
            } else if name == "v" {
                return Err(format!("the speed 'v' may appear only in contact terms, not in {what}"));
            }
            let names: Vec<&str> = params.keys().map(|s| s.as_str()).collect();
            let hint = did_you_mean(name, &names);
            Err(format!("unknown parameter '{name}' in {what}{hint}"))
        };
        let load = |f: symbolic::Func, args: &[CallArg], at: Range<usize>| -> Result<Expr, ExprError> {
            self.load_call(f, args, at)
        };
        symbolic::parse_with(t, &resolve, &load).map(|e| e.simplify()).map_err(|ExprError { span: s, message }| {
            let start = (base + s.start).min(span.end.max(base));
            let end = (base + s.end).max(start);
            self.src.error(start..end.max(start + usize::from(s.is_empty()).min(1)), message)
        })
    }

    /// Evaluates a load-time call (`conicity`) to its number.
    fn load_call(&self, f: symbolic::Func, args: &[CallArg], at: Range<usize>) -> Result<Expr, ExprError> {
        let text = |i: usize| match args.get(i) {
            Some(CallArg::Text(t, _)) => Ok(t.clone()),
            Some(CallArg::Value(_, sp)) => Err(ExprError {
                span: sp.clone(),
                message: format!("argument {} of {} must be a quoted profile name or file", i + 1, f.name()),
            }),
            None => Err(ExprError { span: at.clone(), message: format!("{} lacks argument {}", f.name(), i + 1) }),
        };
        let value = |i: usize| match args.get(i) {
            Some(CallArg::Value(v, _)) => Ok(*v),
            Some(CallArg::Text(_, sp)) => Err(ExprError {
                span: sp.clone(),
                message: format!("argument {} of {} must be a number", i + 1, f.name()),
            }),
            None => Err(ExprError { span: at.clone(), message: format!("{} lacks argument {}", f.name(), i + 1) }),
        };
        let (wheel, rail) = (text(0)?, text(1)?);
        let (gauge, incl, amp) = (value(2)?, value(3)?, value(4)?);
        let full = args.first().map_or(at.start, |a| match a {
            CallArg::Text(_, s) | CallArg::Value(_, s) => s.start,
        });
        let end = args.last().map_or(at.end, |a| match a {
            CallArg::Text(_, s) | CallArg::Value(_, s) => s.end,
        });
        let (v, prov) = profile::model_function::conicity(&wheel, &rail, gauge, incl, amp, self.base)
            .map_err(|message| ExprError { span: full.min(at.start)..end, message })?;
        self.provenance.borrow_mut().push(prov);
        Ok(Expr::Num(v))
    }

    fn body_ref(&self, name: &SName, bodies: &IndexMap<String, usize>) -> Result<Option<usize>, ModelError> {
        let n = name.get_ref();
        if n == "ground" {
            return Ok(None);
        }
        bodies.get(n.as_str()).copied().map(Some).ok_or_else(|| {
            let names: Vec<&str> = bodies.keys().map(|s| s.as_str()).collect();
            let hint = did_you_mean(n, &names);
            self.src.error(name.span(), format!("unknown body '{n}'; bodies are: {}, ground{hint}", names.join(", ")))
        })
    }

    fn point(
        &self,
        p: &Option<RawPoint>,
        params: &IndexMap<String, usize>,
        what: &str,
    ) -> Result<[Expr; 3], ModelError> {
        let mut out = [Expr::Num(0.0), Expr::Num(0.0), Expr::Num(0.0)];
        if let Some(p) = p {
            for (i, c) in [&p.x, &p.y, &p.z].into_iter().enumerate() {
                if let Some(c) = c {
                    out[i] = self.expr(c, Scope::Params(params), what)?;
                    self.check_role(&out[i], c.span(), what, &Role::position())?;
                }
            }
        }
        Ok(out)
    }

    pub(crate) fn build(&self, raw: RawModel) -> Result<Model, ModelError> {
        let src = self.src;
        let mut warnings = Vec::new();
        let mut train_src = src.clone();
        let mut vehicles = train::load(&raw.vehicles, src, &mut train_src, self.base, self.depth)?;

        // Parameters: names first, so that any may refer to any other.
        let mut pindex: IndexMap<String, usize> = IndexMap::new();
        for (i, (name, _)) in raw.parameters.iter().enumerate() {
            let n = name.get_ref();
            if RESERVED.contains(&n.as_str()) {
                return Err(src.error(
                    name.span(),
                    format!("'{n}' is a reserved name (speed, state, input or constant) and cannot be a parameter"),
                ));
            }
            if symbolic::Func::from_name(n).is_some() {
                return Err(src.error(
                    name.span(),
                    format!("'{n}' is the name of a built-in function and cannot be a parameter"),
                ));
            }
            pindex.insert(n.clone(), i);
        }
        for v in &vehicles {
            for p in &v.model.parameters {
                let n = format!("{}{}", v.prefix, p.name);
                if pindex.contains_key(&n) || RESERVED.contains(&n.as_str()) || symbolic::Func::from_name(&n).is_some()
                {
                    return Err(src.error(
                        v.prefix_span.clone(),
                        format!(
                            "vehicle '{}': its parameter '{}' becomes '{n}', which is already a name here",
                            v.prefix, p.name
                        ),
                    ));
                }
                pindex.insert(n, pindex.len());
            }
        }
        let mut parameters = Vec::new();
        for (name, p) in &raw.parameters {
            let n = name.get_ref().clone();
            let inner = p.get_ref();
            let Some(value) = &inner.value else {
                return Err(src.error(p.span(), format!("parameter '{n}' has no value")));
            };
            // A short-form parameter's value span is the whole table value.
            let value =
                if value.span() == (0..0) { Spanned::new(p.span(), value.get_ref().clone()) } else { value.clone() };
            let what = format!("parameter '{n}'");
            let expr = self.expr(&value, Scope::Params(&pindex), &what)?;
            let expr = self.to_si(&n, expr, &value, inner.unit.as_ref())?;
            let computed: Vec<String> = self.provenance.borrow_mut().drain(..).collect();
            let source = match (inner.source.clone(), computed.is_empty()) {
                (s, true) => s,
                (None, false) => Some(computed.join("; ")),
                (Some(s), false) => Some(format!("{s}; {}", computed.join("; "))),
            };
            if source.is_none() {
                warnings.push(format!("{}: parameter '{n}' has no source", src.location(name.span().start)));
            }
            let text = match value.get_ref() {
                ExprValue::Num(x) => symbolic::fmt_num(*x),
                ExprValue::Text(t) => t.clone(),
            };
            parameters.push(Parameter {
                name: n,
                expr,
                text,
                unit: inner.unit.as_ref().map(|u| u.get_ref().clone()),
                dimension: None,
                description: inner.description.clone(),
                source,
                location: src.location(name.span().start),
                span: value.span(),
            });
        }
        for v in &vehicles {
            parameters.extend(v.parameters());
        }
        let eval_order = self.topological(&parameters, &pindex)?;
        let mut offsets = Vec::new();
        for rv in &raw.vehicles {
            let what = format!("the x offset of vehicle '{}'", rv.prefix.get_ref());
            offsets.push(match &rv.x {
                Some(x) => self.expr(x, Scope::Params(&pindex), &what)?,
                None => Expr::Num(0.0),
            });
        }
        self.parameter_dimensions(&raw.parameters, &mut parameters, &eval_order)?;

        // Bodies and their DOFs.
        let mut bindex: IndexMap<String, usize> = IndexMap::new();
        let mut bodies = Vec::new();
        for rb in &raw.bodies {
            let name = rb.name.get_ref().clone();
            if name == "ground" {
                return Err(
                    src.error(rb.name.span(), "'ground' is reserved for the fixed reference and cannot name a body")
                );
            }
            if !name.chars().next().is_some_and(|c| c.is_ascii_alphabetic())
                || !name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_')
            {
                return Err(src.error(
                    rb.name.span(),
                    format!("body name '{name}' must start with a letter and hold only letters, digits and '_'"),
                ));
            }
            if bindex.contains_key(&name) {
                return Err(src.error(rb.name.span(), format!("duplicate body name '{name}'")));
            }
            let mut dofs = Vec::new();
            for d in rb.dofs.get_ref() {
                let Some(kind) = DofKind::from_key(d.get_ref()) else {
                    return Err(src.error(
                        d.span(),
                        format!("unknown DOF '{}': expected one of x, y, z, roll, pitch, yaw", d.get_ref()),
                    ));
                };
                if dofs.contains(&kind) {
                    return Err(src.error(d.span(), format!("duplicate DOF '{}' in body '{name}'", d.get_ref())));
                }
                dofs.push(kind);
            }
            if dofs.is_empty() {
                return Err(src.error(rb.dofs.span(), format!("body '{name}' declares no DOFs")));
            }
            let what = format!("the mass of '{name}'");
            let mass = self.expr(&rb.mass, Scope::Params(&pindex), &what)?;
            self.check_role(&mass, rb.mass.span(), &what, &Role::mass())?;
            let mut inertia: [Option<Expr>; 3] = [None, None, None];
            let mut inertia_span = [0..0, 0..0, 0..0];
            if let Some(ri) = &rb.inertia {
                for (ax, j) in [&ri.roll, &ri.pitch, &ri.yaw].into_iter().enumerate() {
                    if let Some(j) = j {
                        let what = format!("the inertia of '{name}'");
                        let e = self.expr(j, Scope::Params(&pindex), &what)?;
                        self.check_role(&e, j.span(), &what, &Role::inertia())?;
                        inertia[ax] = Some(e);
                        inertia_span[ax] = j.span();
                    }
                }
            }
            for d in &dofs {
                if d.is_rotation() && inertia[d.axis()].is_none() {
                    return Err(src.error(
                        rb.name.span(),
                        format!("body '{name}' has the {} DOF but no `inertia.{}`", d.key(), d.key()),
                    ));
                }
            }
            for (ax, key) in ["roll", "pitch", "yaw"].into_iter().enumerate() {
                if inertia[ax].is_some() && !dofs.iter().any(|d| d.is_rotation() && d.axis() == ax) {
                    warnings.push(format!(
                        "{}: body '{name}' gives `inertia.{key}` but has no {key} DOF, so the inertia is not used",
                        src.location(inertia_span[ax].start)
                    ));
                }
            }
            let cg = self.point(&rb.cg, &pindex, &format!("the cg of '{name}'"))?;
            bindex.insert(name.clone(), bodies.len());
            bodies.push(Body {
                label: rb.label.clone().unwrap_or_else(|| name.clone()),
                name,
                mass,
                inertia,
                dofs,
                cg,
                location: src.location(rb.name.span().start),
                mass_span: rb.mass.span(),
                inertia_span,
            });
        }
        for (v, x) in vehicles.iter_mut().zip(&offsets) {
            v.body_offset = bodies.len();
            for b in v.bodies(x) {
                if bindex.contains_key(&b.name) {
                    return Err(src.error(
                        v.prefix_span.clone(),
                        format!("vehicle '{}': its body '{}' is already a body here", v.prefix, b.name),
                    ));
                }
                bindex.insert(b.name.clone(), bodies.len());
                bodies.push(b);
            }
        }
        if bodies.is_empty() {
            return Err(src.error(0..0, "the model declares no [[body]]"));
        }

        let mut declared: Vec<Dof> = Vec::new();
        for (bi, b) in bodies.iter().enumerate() {
            for &kind in &b.dofs {
                declared.push(Dof { body: bi, kind });
            }
        }
        let dofs = match &raw.dof_order {
            None => declared,
            Some(order) => {
                let mut out: Vec<Dof> = Vec::new();
                for entry in order.get_ref() {
                    let text = entry.get_ref();
                    let Some((bn, dn)) = text.split_once('.') else {
                        return Err(
                            src.error(entry.span(), format!("dof_order entry '{text}' must be BODY.DOF, e.g. 'car.y'"))
                        );
                    };
                    let Some(&bi) = bindex.get(bn) else {
                        return Err(src.error(entry.span(), format!("dof_order: unknown body '{bn}'")));
                    };
                    let Some(kind) = DofKind::from_key(dn) else {
                        return Err(src.error(
                            entry.span(),
                            format!("dof_order: unknown DOF '{dn}': expected x, y, z, roll, pitch or yaw"),
                        ));
                    };
                    if !bodies[bi].dofs.contains(&kind) {
                        return Err(
                            src.error(entry.span(), format!("dof_order: body '{bn}' does not declare the DOF '{dn}'"))
                        );
                    }
                    let dof = Dof { body: bi, kind };
                    if out.contains(&dof) {
                        return Err(src.error(entry.span(), format!("dof_order: duplicate DOF '{text}'")));
                    }
                    out.push(dof);
                }
                if let Some(missing) = declared.iter().find(|d| !out.contains(d)) {
                    return Err(src.error(
                        order.span(),
                        format!("dof_order does not list '{}.{}'", bodies[missing.body].name, missing.kind.key()),
                    ));
                }
                out
            }
        };
        let dof_of = |body: usize, kind: DofKind| dofs.iter().position(|d| d.body == body && d.kind == kind);

        // Suspension elements.
        let mut extra = Vec::new();
        let mut springs = self.elements(&raw.springs, &pindex, &bindex, &bodies, true, &mut warnings, &mut extra)?;
        let mut dampers = self.elements(&raw.dampers, &pindex, &bindex, &bodies, false, &mut warnings, &mut extra)?;
        self.air_springs(
            &raw.air_springs,
            &pindex,
            &bindex,
            &bodies,
            &mut warnings,
            &mut springs,
            &mut dampers,
            &mut extra,
        )?;
        self.bump_stops(&raw.bump_stops, &pindex, &bindex, &bodies, &mut warnings, &mut extra)?;
        let mut new_elements = extra;
        for (v, x) in vehicles.iter().zip(&offsets) {
            // Indices of an included vehicle's springs and elements (the
            // friction normal loads) shift by those before them.
            let (spring_offset, element_offset) = (springs.len(), new_elements.len());
            springs.extend(v.elements(&v.model.springs, x));
            dampers.extend(v.elements(&v.model.dampers, x));
            new_elements.extend(v.suspension_elements(x, spring_offset, element_offset));
        }
        // Friction last: its normal load may come from any element above.
        self.frictions(&raw.frictions, &pindex, &bindex, &bodies, &mut warnings, &springs, &mut new_elements)?;

        // Contact terms: forces linear in the body's states and its input.
        let mut inputs: Vec<Input> = Vec::new();
        let mut contacts = Vec::new();
        self.wheelsets(&raw.wheelsets, &pindex, &bindex, &bodies, &dofs, &mut inputs, &mut contacts)?;
        for rc in &raw.contacts {
            let mut seen = BTreeSet::new();
            for bname in rc.bodies.get_ref() {
                let Some(bi) = self.body_ref(bname, &bindex)? else {
                    return Err(src.error(bname.span(), "a contact term acts on a body, not on 'ground'"));
                };
                if !seen.insert(bi) {
                    return Err(src.error(bname.span(), format!("body '{}' is listed twice", bname.get_ref())));
                }
                let b = &bodies[bi];
                let mut vars: Vec<(String, StateRef)> = Vec::new();
                for &k in &b.dofs {
                    let Some(di) = dof_of(bi, k) else { continue };
                    vars.push((k.symbol().to_string(), StateRef::Displacement(di)));
                    vars.push((format!("d{}", k.symbol()), StateRef::Rate(di)));
                }
                for (key, value) in &rc.forces {
                    let Some(kind) = DofKind::from_key(key.get_ref()) else {
                        return Err(src.error(
                            key.span(),
                            format!("unknown DOF '{}' in forces: expected x, y, z, roll, pitch or yaw", key.get_ref()),
                        ));
                    };
                    let Some(target) = dof_of(bi, kind) else {
                        return Err(src.error(
                            key.span(),
                            format!(
                                "contact force on '{}' acts on DOF '{}', which the body does not declare",
                                b.name,
                                kind.key()
                            ),
                        ));
                    };
                    let what = format!("the contact force on {}.{}", b.name, kind.key());
                    let e = self.expr(value, Scope::Contact(&pindex, &b.dofs), &what)?;
                    let mut names: Vec<&str> = vars.iter().map(|(n, _)| n.as_str()).collect();
                    names.push("u");
                    names.push("du");
                    let lin = linear_in(&e, &names).map_err(|nl| {
                        src.error(
                            value.span(),
                            format!(
                                "{what} is not linear in the states: its coefficient of '{}' is '{}', which still depends on a state or input",
                                nl.variable, nl.coefficient
                            ),
                        )
                    })?;
                    if !lin.constant.is_zero() {
                        return Err(src.error(
                            value.span(),
                            format!("{what} has a constant part '{}': a linear model takes forces proportional to the states only", lin.constant),
                        ));
                    }
                    self.check_contact_terms(&lin.terms, value.span(), &what, kind)?;
                    let mut terms = Vec::new();
                    for (var, coeff) in lin.terms {
                        let r = if var == "u" || var == "du" {
                            input_ref(&mut inputs, bi, &b.name, var == "du")
                        } else {
                            match vars.iter().find(|(n, _)| *n == var) {
                                Some((_, r)) => *r,
                                None => continue,
                            }
                        };
                        terms.push((r, coeff));
                    }
                    let text = match value.get_ref() {
                        ExprValue::Num(x) => symbolic::fmt_num(*x),
                        ExprValue::Text(t) => t.clone(),
                    };
                    contacts.push(ContactForce {
                        name: rc.name.clone().unwrap_or_else(|| "contact".into()),
                        dof: target,
                        terms,
                        text,
                        source: rc.source.clone(),
                        location: src.location(value.span().start),
                    });
                }
            }
        }

        for v in &mut vehicles {
            v.input_offset = inputs.len();
            inputs.extend(v.inputs());
            contacts.extend(v.contacts(&dof_of)?);
            warnings.extend(v.model.warnings.iter().cloned());
        }
        // Inputs in body order, as docs/model-format.md says (they were
        // made in order of first use above).
        let mut order: Vec<usize> = (0..inputs.len()).collect();
        order.sort_by_key(|&i| inputs[i].body);
        let mut new_index = vec![0; inputs.len()];
        for (new, &old) in order.iter().enumerate() {
            new_index[old] = new;
        }
        let inputs: Vec<Input> = order.iter().map(|&i| inputs[i].clone()).collect();
        for c in &mut contacts {
            for (r, _) in &mut c.terms {
                if let StateRef::Input(i) | StateRef::InputRate(i) = r {
                    *i = new_index[*i];
                }
            }
        }

        let mut outputs = super::output::build(self, &raw.outputs, &pindex, &bindex, &bodies, &inputs)?;
        let own_default = outputs.iter().any(|o| o.explicit_default);
        for (k, (v, x)) in vehicles.iter().zip(&offsets).enumerate() {
            for mut o in v.outputs(x, k == 0 && !own_default) {
                if let super::output::Relative::Track(i) = &mut o.relative {
                    *i = new_index[*i];
                }
                outputs.push(o);
            }
        }

        let model = Model {
            name: raw.model.name,
            description: raw.model.description,
            source: raw.model.source,
            notes: raw.model.notes,
            reference: raw.model.reference.map(|r| Reference { frequencies_hz: r.frequencies_hz, source: r.source }),
            file: src.file.clone(),
            parameters,
            eval_order,
            bodies,
            dofs,
            inputs,
            springs,
            dampers,
            elements: new_elements,
            contacts,
            outputs,
            warnings,
            src: train_src,
        };
        // Default values must make a physical model.
        model.parameter_values(&[])?;
        Ok(model)
    }

    fn topological(&self, params: &[Parameter], pindex: &IndexMap<String, usize>) -> Result<Vec<usize>, ModelError> {
        // 0 = unvisited, 1 = on the stack, 2 = done.
        let mut state = vec![0u8; params.len()];
        let mut order = Vec::with_capacity(params.len());
        fn visit(
            i: usize,
            params: &[Parameter],
            pindex: &IndexMap<String, usize>,
            state: &mut [u8],
            order: &mut Vec<usize>,
            stack: &mut Vec<usize>,
        ) -> Result<(), Vec<usize>> {
            if state[i] == 2 {
                return Ok(());
            }
            if state[i] == 1 {
                let from = stack.iter().position(|&j| j == i).unwrap_or(0);
                return Err(stack[from..].to_vec());
            }
            state[i] = 1;
            stack.push(i);
            for s in params[i].expr.symbols() {
                if let Some(&j) = pindex.get(&s) {
                    visit(j, params, pindex, state, order, stack)?;
                }
            }
            stack.pop();
            state[i] = 2;
            order.push(i);
            Ok(())
        }
        for i in 0..params.len() {
            let mut stack = Vec::new();
            visit(i, params, pindex, &mut state, &mut order, &mut stack).map_err(|cycle| {
                let names: Vec<&str> = cycle.iter().map(|&j| params[j].name.as_str()).collect();
                let first = &params[cycle[0]];
                self.src.error(
                    first.span.clone(),
                    format!("parameters depend on each other in a cycle: {} -> {}", names.join(" -> "), names[0]),
                )
            })?;
        }
        Ok(order)
    }

    /// Where an element acts: its bodies, axis, points after `mirror`
    /// expansion and `count`, with the checks and messages every element
    /// table shares (`kind` names the table in messages).
    #[allow(clippy::too_many_arguments)]
    pub(super) fn placement(
        &self,
        kind: &str,
        name: &Option<String>,
        bodies_raw: &Spanned<Vec<SName>>,
        direction_raw: &SName,
        at: &Option<RawPoint>,
        mirror: &Option<Spanned<OneOrMany>>,
        count: &Option<SExpr>,
        pindex: &IndexMap<String, usize>,
        bindex: &IndexMap<String, usize>,
        bodies: &[Body],
        warnings: &mut Vec<String>,
    ) -> Result<Placement, ModelError> {
        let src = self.src;
        let ends = bodies_raw.get_ref();
        if ends.len() != 2 {
            return Err(src.error(
                bodies_raw.span(),
                format!("a {kind} joins exactly two bodies (one may be \"ground\"), got {}", ends.len()),
            ));
        }
        let a = self.body_ref(&ends[0], bindex)?;
        let b = self.body_ref(&ends[1], bindex)?;
        if a == b {
            return Err(src.error(bodies_raw.span(), format!("a {kind} must join two different bodies")));
        }
        let Some(direction) = DofKind::from_key(direction_raw.get_ref()) else {
            return Err(src.error(
                direction_raw.span(),
                format!(
                    "unknown direction '{}': expected x, y, z (translational) or roll, pitch, yaw (rotational)",
                    direction_raw.get_ref()
                ),
            ));
        };
        if let (Some(m), true) = (mirror, direction.is_rotation()) {
            return Err(src.error(
                m.span(),
                format!(
                    "`mirror` copies an element to mirrored points, but a rotational {kind} ({}) acts the same wherever it is attached, so the copy would only double it: write `count = 2` if there are two",
                    direction.key()
                ),
            ));
        }
        let name = name.clone().unwrap_or_else(|| format!("{kind} {}-{}", ends[0].get_ref(), ends[1].get_ref()));
        let what = format!("{kind} '{name}'");
        let count = match count {
            Some(c) => {
                let n = self.expr(c, Scope::Params(pindex), &what)?;
                self.check_role(&n, c.span(), &format!("the count of {what}"), &Role::count())?;
                Some(n)
            }
            None => None,
        };
        if at.is_none() && !direction.is_rotation() {
            return Err(src.error(
                direction_raw.span(),
                format!("translational {kind} '{name}' needs its attachment point `at`"),
            ));
        }
        let point = self.point(at, pindex, &what)?;
        let mut mirrors: Vec<usize> = Vec::new();
        if let Some(m) = mirror {
            let list = match m.get_ref() {
                OneOrMany::One(s) => vec![s.clone()],
                OneOrMany::Many(v) => v.clone(),
            };
            for s in list {
                let ax = match s.as_str() {
                    "x" => 0,
                    "y" => 1,
                    "z" => 2,
                    _ => return Err(src.error(m.span(), format!("mirror axis '{s}' must be x, y or z"))),
                };
                mirrors.push(ax);
            }
        }
        // Does the element see any declared DOF?
        let sees = [a, b].iter().flatten().any(|&bi| {
            let body = &bodies[bi];
            if direction.is_rotation() {
                body.dofs.contains(&direction)
            } else {
                body.dofs.iter().any(|d| !d.is_rotation() && d.axis() == direction.axis())
                    || body.dofs.iter().any(|d| d.is_rotation() && d.axis() != direction.axis())
            }
        });
        if !sees {
            warnings.push(format!(
                "{}: {what} acts along {} but no body it joins has a DOF that moves that way",
                src.location(direction_raw.span().start),
                direction.key()
            ));
        }
        let mut points = vec![point];
        for ax in mirrors {
            let mut more = Vec::new();
            for p in &points {
                let mut q = p.clone();
                q[ax] = Expr::neg(q[ax].clone());
                more.push(q);
            }
            points.extend(more);
        }
        Ok(Placement {
            name,
            what,
            bodies: [a, b],
            direction,
            points,
            count,
            location: src.location(direction_raw.span().start),
        })
    }

    /// The `[[spring]]` (`spring`) or `[[damper]]` tables: linear ones
    /// become [`Element`]s; those with a `characteristic` or a
    /// `series_stiffness` go to `extra` (`build/elements.rs`).
    #[allow(clippy::too_many_arguments)]
    fn elements(
        &self,
        raws: &[RawElement],
        pindex: &IndexMap<String, usize>,
        bindex: &IndexMap<String, usize>,
        bodies: &[Body],
        spring: bool,
        warnings: &mut Vec<String>,
        extra: &mut Vec<SuspensionElement>,
    ) -> Result<Vec<Element>, ModelError> {
        let src = self.src;
        let kind = if spring { "spring" } else { "damper" };
        let mut out = Vec::new();
        for re in raws {
            let place = self.placement(
                kind,
                &re.name,
                &re.bodies,
                &re.direction,
                &re.at,
                &re.mirror,
                &re.count,
                pindex,
                bindex,
                bodies,
                warnings,
            )?;
            let (coef, other, key) = if spring { (&re.k, &re.c, "k") } else { (&re.c, &re.k, "c") };
            if let Some(o) = other {
                return Err(
                    src.error(o.span(), format!("a {kind} takes `{key}`, not `{}`", if spring { "c" } else { "k" }))
                );
            }
            // `series_stiffness = "inf"` (written so) is the plain damper:
            // the limit of a Maxwell element as its spring stiffens.
            let rigid_series = re.series_stiffness.as_ref().is_some_and(|ks| match ks.get_ref() {
                ExprValue::Num(x) => *x == f64::INFINITY,
                ExprValue::Text(t) => t.trim() == "inf",
            });
            let plain_series = rigid_series && re.characteristic.is_none() && !spring;
            if re.characteristic.is_some()
                || (re.series_stiffness.is_some() && !plain_series)
                || re.static_deflection.is_some()
            {
                extra.extend(self.table_element(re, spring, coef.as_ref(), &place, pindex)?);
                continue;
            }
            let Some(coef) = coef else {
                return Err(src.error(
                    re.direction.span(),
                    format!("{kind} has no `{key}` (or `characteristic`, a tabulated force)"),
                ));
            };
            let what = &place.what;
            let mut coefficient = self.expr(coef, Scope::Params(pindex), what)?;
            self.check_role(&coefficient, coef.span(), what, &Role::rate(spring, place.direction))?;
            if let Some(n) = &place.count {
                coefficient = Expr::mul(vec![n.clone(), coefficient]);
            }
            let _ = (&re.source, &re.note);
            for point in place.points {
                out.push(Element {
                    name: place.name.clone(),
                    bodies: place.bodies,
                    point,
                    direction: place.direction,
                    coefficient: coefficient.clone(),
                    location: place.location.clone(),
                });
            }
        }
        Ok(out)
    }
}
