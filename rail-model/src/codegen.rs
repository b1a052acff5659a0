//! Compile-time code generation: Rust source for statically sized system
//! matrices of a model.
//!
//! [`generate`] turns the *same* [`SymbolicSystem`] entries that the runtime
//! [`crate::assemble::Assembler`] evaluates into straight-line Rust: one
//! function per matrix that writes only the structurally non-zero entries of
//! a `nalgebra::SMatrix`, with every subexpression that occurs more than
//! once in a function (e.g. `1/v`, `2*f23*sigma/(r0*l_b)`) bound once by a
//! `let`. The `#[derive(RailModel)]` macro of the `rail-derive` crate is a
//! thin wrapper around [`generate_file`]; `rail codegen MODEL` prints the
//! same text.
//!
//! A model with an element that has an internal state or a nonlinear
//! characteristic (`rail_model::model::elements`) is refused with an error
//! that names the element (docs/derive.md).
//!
//! What is generated for `struct T` (see `docs/derive.md`):
//! - inherent constants `T::NDOF`, `T::NSTATE` (= 2 NDOF), `T::NINPUT`, one
//!   index per DOF (`T::PSI_W1` for `w1.yaw`: the DOF's state symbol, then
//!   the body name, upper case), one per input (`T::U_W1`), `T::DOF_NAMES`,
//!   `T::INPUT_NAMES`, `T::PARAM_NAMES`, `T::MODEL_NAME`;
//! - `TParams`: one `f64` field per parameter (SI units, as in the file),
//!   `Default` = the file's values, evaluated at build time by the same
//!   [`Model::parameter_values`] as `rail` uses;
//! - `TInputs`: one field per *independent* parameter (a plain number in
//!   the file); `TInputs::resolve_with(&[("name", value)])` recomputes the
//!   derived parameters in dependency order, with `--set` semantics (an
//!   overridden derived parameter becomes that constant and its dependents
//!   follow), and reports the runtime path's errors (unknown name, domain
//!   errors, non-positive mass) with the same messages and file locations;
//! - assembly functions `T::mass(&p)`, `T::stiffness(&p, v)`, ..., their
//!   in-place forms `T::mass_into(&p, &mut m)`, ... (only the structurally
//!   non-zero entries written), and an impl of [`crate::system::RailModel`].
//!
//! Numerics follow [`crate::symbolic::Compiled::eval`] operation for
//! operation (sums and products left to right, `powi` for integer exponents
//! up to 64, `powf` otherwise), so generated and runtime matrices agree to
//! the last bit or so. The generated assembly does not check `v` and does
//! not fail: a contact function (`kalker_*`) used directly inside a matrix
//! entry that cannot be evaluated yields NaN there (the runtime path
//! returns an error instead). Contact functions used in *parameters* (the
//! normal case) are evaluated by `resolve_with`, which returns the error.
//! `conicity(...)` (a load-time function) reaches the generator as the
//! number the loader computed from the profiles, with its provenance in the
//! parameter's source.

use crate::assemble::{MatrixKind, SymMatrix, SymbolicSystem};

/// The generated totals beside the [`MatrixKind`] functions: name, doc,
/// and the kinds they add up.
const TOTALS: [(&str, &str, [MatrixKind; 2]); 2] = [
    (
        "stiffness",
        "Total stiffness K = K_susp + K_contact at speed `v` [m/s].",
        [MatrixKind::StiffnessSuspension, MatrixKind::StiffnessContact],
    ),
    (
        "damping",
        "Total damping C = C_susp + C_contact at speed `v` [m/s].",
        [MatrixKind::DampingSuspension, MatrixKind::DampingContact],
    ),
];
use crate::model::{Model, ModelError};
use crate::symbolic::functions::Code;
use crate::symbolic::{Expr, Func};
use std::collections::HashMap;
use std::fmt::Write;
use std::ops::Range;
use std::path::Path;

/// Reads and validates the model at `path` (named `file` in messages) and
/// generates the code for a unit struct `type_name` declared by the user.
pub fn generate_file(path: &Path, file: &str, type_name: &str) -> Result<String, ModelError> {
    let model = Model::from_path_as(path, file)?;
    generate(&model, type_name)
}

/// Generates the items for `type_name` (a unit struct the caller declares).
/// `Err` for a name that cannot become a Rust identifier.
pub fn generate(model: &Model, type_name: &str) -> Result<String, ModelError> {
    check_type_name(type_name).map_err(ModelError::General)?;
    refuse_elements(model)?;
    Generator::new(model, type_name)?.run()
}

/// The generated code is the 2n-state linear form: a model with an
/// element that has an internal state or a nonlinear characteristic is
/// refused, naming the first such element and what the runtime path does
/// with it (docs/derive.md, "What the generator refuses").
fn refuse_elements(model: &Model) -> Result<(), ModelError> {
    let Some(e) = model.elements.first() else { return Ok(()) };
    let why = if e.internal_states() > 0 {
        "has an internal state (x = [q; q'; z])"
    } else {
        "has a nonlinear characteristic"
    };
    let more = model.elements.iter().filter(|o| o.name != e.name).count();
    let others = if more > 0 { format!(" (and {more} more such element copies)") } else { String::new() };
    Err(ModelError::General(format!(
        "{}: #[derive(RailModel)] generates the linear 2n-state form only, and {} '{}' {why}{others}; the runtime path takes it: load the file with rail_core::model::Model and rail_core::assemble::Assembler (or the `rail` CLI) for the linear analyses on x = [q; q'; z] with the tangent or describing-function linearisation, and `rail simulate --nonlinear` / `rail hunting` for the full characteristics",
        e.location,
        e.kind_word(),
        e.name
    )))
}

/// A type name the generated items can use: an ASCII Rust identifier (a
/// letter or `_`, then letters, digits or `_`) that is not a keyword.
pub fn check_type_name(name: &str) -> Result<(), String> {
    let mut cs = name.chars();
    let identifier = cs.next().is_some_and(|c| c.is_ascii_alphabetic() || c == '_')
        && cs.all(|c| c.is_ascii_alphanumeric() || c == '_');
    if !identifier || KEYWORDS.contains(&name) || NOT_RAW.contains(&name) {
        return Err(format!(
            "type name '{name}' is not a Rust identifier: expected a letter or '_' followed by letters, digits or '_', and not a keyword (e.g. {})",
            type_name_for(name)
        ));
    }
    Ok(())
}

/// CamelCase type name for a model name, e.g. `emu17_paper` -> `Emu17Paper`.
pub fn type_name_for(model_name: &str) -> String {
    let mut out = String::new();
    for part in model_name.split(|c: char| !c.is_ascii_alphanumeric()).filter(|s| !s.is_empty()) {
        let mut cs = part.chars();
        if let Some(c) = cs.next() {
            out.push(c.to_ascii_uppercase());
            out.extend(cs);
        }
    }
    if out.is_empty() || out.starts_with(|c: char| c.is_ascii_digit()) {
        out.insert_str(0, "Model");
    }
    out
}

const RC: &str = "::rail_core";

const KEYWORDS: [&str; 51] = [
    "as",
    "break",
    "const",
    "continue",
    "else",
    "enum",
    "extern",
    "false",
    "fn",
    "for",
    "if",
    "impl",
    "in",
    "let",
    "loop",
    "match",
    "mod",
    "move",
    "mut",
    "pub",
    "ref",
    "return",
    "static",
    "struct",
    "trait",
    "true",
    "type",
    "unsafe",
    "use",
    "where",
    "while",
    "async",
    "await",
    "dyn",
    "abstract",
    "become",
    "box",
    "do",
    "final",
    "macro",
    "override",
    "priv",
    "typeof",
    "unsized",
    "virtual",
    "yield",
    "try",
    "gen",
    "union",
    "macro_rules",
    "raw",
];
const NOT_RAW: [&str; 5] = ["self", "Self", "super", "crate", "_"];

/// A Rust literal for an f64, exactly round-tripping.
fn lit(x: f64) -> String {
    if x.is_nan() {
        "f64::NAN".into()
    } else if x == f64::INFINITY {
        "f64::INFINITY".into()
    } else if x == f64::NEG_INFINITY {
        "f64::NEG_INFINITY".into()
    } else if x < 0.0 || (x == 0.0 && x.is_sign_negative()) {
        format!("(-{:?}_f64)", -x)
    } else {
        format!("{x:?}_f64")
    }
}

fn strlit(s: &str) -> String {
    format!("{s:?}")
}

fn is_compound(e: &Expr) -> bool {
    !matches!(e, Expr::Num(_) | Expr::Sym(_))
}

fn key(e: &Expr) -> String {
    format!("{e:?}")
}

fn children(e: &Expr) -> Vec<&Expr> {
    match e {
        Expr::Num(_) | Expr::Sym(_) => vec![],
        Expr::Add(v) | Expr::Mul(v) | Expr::Call(_, v) => v.iter().collect(),
        Expr::Pow(b, x) => vec![b, x],
    }
}

/// Emits the entries of one function with common subexpressions bound once.
struct Cse<'a> {
    fields: &'a HashMap<String, String>,
    counts: HashMap<String, usize>,
    bound: HashMap<String, String>,
    lets: String,
    next: usize,
}

impl<'a> Cse<'a> {
    fn new(fields: &'a HashMap<String, String>, exprs: &[&Expr]) -> Cse<'a> {
        let mut c = Cse { fields, counts: HashMap::new(), bound: HashMap::new(), lets: String::new(), next: 0 };
        for e in exprs {
            c.count(e);
        }
        c
    }

    /// Counts references in the expression DAG: the children of a repeated
    /// node are counted once, since the node itself is bound once.
    fn count(&mut self, e: &Expr) {
        if !is_compound(e) {
            return;
        }
        let n = self.counts.entry(key(e)).or_insert(0);
        *n += 1;
        if *n == 1 {
            for c in children(e) {
                self.count(c);
            }
        }
    }

    fn emit(&mut self, e: &Expr) -> Result<String, String> {
        match e {
            Expr::Num(x) => return Ok(lit(*x)),
            Expr::Sym(n) if n == "v" => return Ok("v".into()),
            Expr::Sym(n) => {
                return self.fields.get(n).map(|f| format!("p.{f}")).ok_or_else(|| format!("unresolved symbol '{n}'"))
            }
            _ => {}
        }
        let k = key(e);
        if let Some(name) = self.bound.get(&k) {
            return Ok(name.clone());
        }
        let code = match e {
            Expr::Add(v) => format!("({})", v.iter().map(|t| self.emit(t)).collect::<Result<Vec<_>, _>>()?.join(" + ")),
            Expr::Mul(v) => match v.split_first() {
                Some((Expr::Num(c), rest)) if *c == -1.0 && !rest.is_empty() => {
                    format!("(-({}))", rest.iter().map(|t| self.emit(t)).collect::<Result<Vec<_>, _>>()?.join(" * "))
                }
                _ => format!("({})", v.iter().map(|t| self.emit(t)).collect::<Result<Vec<_>, _>>()?.join(" * ")),
            },
            Expr::Pow(b, x) => {
                let bc = self.emit(b)?;
                match x.as_num() {
                    Some(n) if n == n.trunc() && n.abs() <= 64.0 => {
                        if n == -1.0 {
                            format!("(1.0_f64 / {bc})")
                        } else {
                            format!("f64::powi({bc}, {})", n as i32)
                        }
                    }
                    _ => format!("f64::powf({bc}, {})", self.emit(x)?),
                }
            }
            Expr::Call(f, args) => {
                let (head, tail) = match f.spec().code {
                    Code::F64Method(m) => (format!("f64::{m}"), ""),
                    Code::Fallible(path) => (format!("{RC}::{path}"), ".unwrap_or(f64::NAN)"),
                    Code::Folded => return Err(load_time_error(*f)),
                };
                let a = args.iter().map(|t| self.emit(t)).collect::<Result<Vec<_>, _>>()?;
                format!("{head}({}){tail}", a.join(", "))
            }
            Expr::Num(_) | Expr::Sym(_) => unreachable_simple(),
        };
        if self.counts.get(&k).copied().unwrap_or(0) >= 2 {
            let name = format!("t{}", self.next);
            self.next += 1;
            let _ = writeln!(self.lets, "        let {name} = {code};");
            self.bound.insert(k, name.clone());
            Ok(name)
        } else {
            Ok(code)
        }
    }
}

/// A load-time function is folded to a number when the model is loaded
/// (the generated code holds that literal, the parameter's source says where
/// it came from); one reaching the generator is a bug, reported as such.
fn load_time_error(f: Func) -> String {
    format!("{}(...) should have been evaluated when the model was loaded; it cannot be generated", f.name())
}

fn unreachable_simple() -> String {
    // Numbers and symbols return early in `Cse::emit`.
    "f64::NAN".into()
}

struct Generator<'m> {
    model: &'m Model,
    sys: SymbolicSystem,
    ty: String,
    /// parameter name -> Rust field name (raw identifier for keywords).
    fields: HashMap<String, String>,
    field_list: Vec<String>,
    defaults: Vec<f64>,
}

impl<'m> Generator<'m> {
    fn new(model: &'m Model, ty: &str) -> Result<Generator<'m>, ModelError> {
        let mut fields = HashMap::new();
        let mut field_list = Vec::new();
        for p in &model.parameters {
            if NOT_RAW.contains(&p.name.as_str()) {
                return Err(model.src.error(
                    p.span.clone(),
                    format!("parameter name '{}' cannot be a Rust field name; rename it", p.name),
                ));
            }
            let f = if KEYWORDS.contains(&p.name.as_str()) { format!("r#{}", p.name) } else { p.name.clone() };
            fields.insert(p.name.clone(), f.clone());
            field_list.push(f);
        }
        let defaults = model.parameter_values(&[])?;
        Ok(Generator { model, sys: SymbolicSystem::new(model), ty: ty.to_string(), fields, field_list, defaults })
    }

    fn err(&self, msg: String) -> ModelError {
        ModelError::General(format!("{}: {msg}", self.model.file))
    }

    fn dof_const(&self, i: usize) -> String {
        let d = self.model.dofs[i];
        format!("{}_{}", d.kind.symbol().to_ascii_uppercase(), ident_upper(&self.model.bodies[d.body].name))
    }

    fn run(self) -> Result<String, ModelError> {
        let m = self.model;
        let (n, ni, np) = (m.ndof(), m.ninput(), m.parameters.len());
        let ty = &self.ty;
        let mut o = String::new();
        let w = &mut o;
        let _ = writeln!(w, "// Generated by rail_core::codegen from {} (model '{}'). Do not edit.", m.file, m.name);
        // Inherent constants.
        let _ = writeln!(w, "#[allow(dead_code)]\nimpl {ty} {{");
        let _ = writeln!(
            w,
            "    /// Model name, from `[model] name`.\n    pub const MODEL_NAME: &'static str = {};",
            strlit(&m.name)
        );
        let _ = writeln!(w, "    /// Number of degrees of freedom (matrix size).\n    pub const NDOF: usize = {n};");
        let _ = writeln!(w, "    /// Number of first-order states, 2 NDOF.\n    pub const NSTATE: usize = {};", 2 * n);
        let _ = writeln!(w, "    /// Number of track inputs (columns of B).\n    pub const NINPUT: usize = {ni};");
        let mut seen: HashMap<String, String> = HashMap::new();
        for i in 0..n {
            let c = self.dof_const(i);
            if let Some(other) = seen.insert(c.clone(), m.dof_name(i)) {
                return Err(self.err(format!(
                    "DOFs '{other}' and '{}' both map to the constant {ty}::{c}; rename a body",
                    m.dof_name(i)
                )));
            }
            let _ = writeln!(
                w,
                "    /// Index of DOF `{}` ({}).\n    pub const {c}: usize = {i};",
                m.dof_name(i),
                m.dof_label(i)
            );
        }
        for (k, inp) in m.inputs.iter().enumerate() {
            let c = format!("U_{}", ident_upper(&m.bodies[inp.body].name));
            if let Some(other) = seen.insert(c.clone(), inp.name.clone()) {
                return Err(self.err(format!(
                    "'{other}' and input '{}' both map to the constant {ty}::{c}; rename a body",
                    inp.name
                )));
            }
            let _ = writeln!(w, "    /// Column of input `{}` (track lateral irregularity at that body) in B.\n    pub const {c}: usize = {k};", inp.name);
        }
        let names = |v: Vec<String>| v.iter().map(|s| strlit(s)).collect::<Vec<_>>().join(", ");
        let _ = writeln!(
            w,
            "    /// DOF names `body.dof`, in matrix order.\n    pub const DOF_NAMES: [&'static str; {n}] = [{}];",
            names(m.dof_names())
        );
        let _ = writeln!(w, "    /// Input names `body.u`, in column order of B.\n    pub const INPUT_NAMES: [&'static str; {ni}] = [{}];", names(m.inputs.iter().map(|i| i.name.clone()).collect()));
        let _ = writeln!(
            w,
            "    /// Parameter names, in the order of `Model::parameters` (the runtime path's vector).\n    pub const PARAM_NAMES: [&'static str; {np}] = [{}];",
            names(m.parameters.iter().map(|p| p.name.clone()).collect())
        );
        let _ = writeln!(w, "}}\n");

        self.params_struct(w);
        self.inputs_struct(w)?;
        self.matrix_fns(w)?;
        self.trait_impl(w);
        Ok(o)
    }

    fn field_doc(&self, i: usize) -> String {
        let p = &self.model.parameters[i];
        let mut d = p.description.clone().unwrap_or_else(|| p.name.clone());
        if let Some(u) = &p.unit {
            let _ = write!(d, " [{u}]");
        }
        let _ = write!(d, ". File: `{} = {}`", p.name, p.text.replace('`', "'"));
        if let Some(s) = &p.source {
            let _ = write!(d, "; source: {s}");
        }
        d
    }

    fn params_struct(&self, w: &mut String) {
        let ty = &self.ty;
        let m = self.model;
        let _ = writeln!(
            w,
            "/// All parameters of model `{}` (SI units), derived ones included. `Default` holds\n/// the file's values; use [`{ty}Inputs::resolve_with`] to change inputs and recompute the\n/// derived parameters.",
            m.name
        );
        let _ = writeln!(w, "#[derive(Clone, Debug, PartialEq)]\n#[allow(non_snake_case)]\npub struct {ty}Params {{");
        for (i, f) in self.field_list.iter().enumerate() {
            let _ = writeln!(w, "    #[doc = {}]\n    pub {f}: f64,", strlit(&self.field_doc(i)));
        }
        let _ = writeln!(
            w,
            "}}\n\nimpl ::core::default::Default for {ty}Params {{\n    fn default() -> Self {{\n        {ty}Params {{"
        );
        for (f, x) in self.field_list.iter().zip(&self.defaults) {
            let _ = writeln!(w, "            {f}: {},", lit(*x));
        }
        let _ = writeln!(w, "        }}\n    }}\n}}\n");
        let _ = writeln!(w, "#[allow(dead_code)]\nimpl {ty}Params {{");
        let _ = writeln!(
            w,
            "    /// The file's values with `--set` style overrides `(name, value)`, derived\n    /// parameters recomputed: the same as `rail ... --set name=value`.\n    pub fn with(overrides: &[(&str, f64)]) -> ::core::result::Result<Self, {RC}::model::ModelError> {{\n        {ty}Inputs::default().resolve_with(overrides)\n    }}"
        );
        let _ = writeln!(w, "    /// The values in the order of `Model::parameters` (the runtime path's vector).\n    pub fn to_vec(&self) -> ::std::vec::Vec<f64> {{\n        ::std::vec![{}]\n    }}", self.field_list.iter().map(|f| format!("self.{f}")).collect::<Vec<_>>().join(", "));
        let _ = writeln!(w, "}}\n");
    }

    fn is_input(&self, i: usize) -> bool {
        self.model.parameters[i].expr.symbols().is_empty()
    }

    fn at_expr(&self, span: Range<usize>, message: &str) -> String {
        match self.model.src.error(span, "") {
            ModelError::At { location, snippet, .. } => {
                format!("at({}, {}, {}, {message})", location.line, location.column, strlit(&snippet))
            }
            ModelError::General(_) => format!("{RC}::model::ModelError::General({message})"),
        }
    }

    fn inputs_struct(&self, w: &mut String) -> Result<(), ModelError> {
        let ty = &self.ty;
        let m = self.model;
        let _ = writeln!(w, "/// The independent parameters of model `{}` (those the file gives as plain numbers),\n/// SI units; `Default` holds the file's values.", m.name);
        let _ = writeln!(w, "#[derive(Clone, Debug, PartialEq)]\n#[allow(non_snake_case)]\npub struct {ty}Inputs {{");
        for i in 0..m.parameters.len() {
            if self.is_input(i) {
                let _ =
                    writeln!(w, "    #[doc = {}]\n    pub {}: f64,", strlit(&self.field_doc(i)), self.field_list[i]);
            }
        }
        let _ = writeln!(
            w,
            "}}\n\nimpl ::core::default::Default for {ty}Inputs {{\n    fn default() -> Self {{\n        {ty}Inputs {{"
        );
        for i in 0..m.parameters.len() {
            if self.is_input(i) {
                let _ = writeln!(w, "            {}: {},", self.field_list[i], lit(self.defaults[i]));
            }
        }
        let _ = writeln!(w, "        }}\n    }}\n}}\n");
        let _ = writeln!(w, "#[allow(dead_code, unused_parens, non_snake_case, clippy::all)]\nimpl {ty}Inputs {{");
        let _ = writeln!(w, "    /// All parameters from these inputs, derived ones recomputed in dependency order.\n    pub fn resolve(&self) -> ::core::result::Result<{ty}Params, {RC}::model::ModelError> {{\n        self.resolve_with(&[])\n    }}");
        let _ = writeln!(
            w,
            "    /// As [`Self::resolve`], with `--set` style overrides `(name, value)` of any\n    /// parameter: an overridden derived parameter becomes that constant and its\n    /// dependents follow it. Errors as the runtime path's `Model::parameter_values`."
        );
        let _ = writeln!(w, "    pub fn resolve_with(&self, overrides: &[(&str, f64)]) -> ::core::result::Result<{ty}Params, {RC}::model::ModelError> {{");
        let _ = writeln!(w, "        use {RC}::model::{{Location, ModelError}};");
        let _ = writeln!(w, "        use {RC}::symbolic::Func;");
        let _ =
            writeln!(w, "        {RC}::model::check_overrides({}, &{ty}::PARAM_NAMES, overrides)?;", strlit(&m.name));
        let _ = writeln!(
            w,
            "        let ov = |name: &str| overrides.iter().rev().find(|(k, _)| *k == name).map(|(_, x)| *x);"
        );
        let _ = writeln!(
            w,
            "        let at = |line: usize, column: usize, snippet: &str, message: ::std::string::String| ModelError::At {{ location: Location {{ file: {}.to_string(), line, column }}, message, snippet: snippet.to_string() }};",
            strlit(&m.file)
        );
        let _ = writeln!(
            w,
            "        let mut p = {ty}Params {{ {} }};",
            self.field_list.iter().map(|f| format!("{f}: f64::NAN")).collect::<Vec<_>>().join(", ")
        );
        for &i in &m.eval_order {
            let par = &m.parameters[i];
            let f = &self.field_list[i];
            if self.is_input(i) {
                let _ = writeln!(w, "        p.{f} = ov({}).unwrap_or(self.{f});", strlit(&par.name));
                continue;
            }
            let err = self.at_expr(par.span.clone(), &format!("::std::format!(\"parameter '{}': {{m}}\")", par.name));
            let code =
                self.fallible(&par.expr, &format!("|m: ::std::string::String| {err}")).map_err(|e| self.err(e))?;
            // The runtime path's value check (`check_parameter_value`).
            let bad = self.at_expr(par.span.clone(), "m");
            let syms = par.expr.symbols();
            let used = syms.iter().map(|n| strlit(n)).collect::<Vec<_>>().join(", ");
            let values = syms
                .iter()
                .map(|n| self.fields.get(n).map(|f| format!("p.{f}")).unwrap_or_else(|| "0.0".into()))
                .collect::<Vec<_>>()
                .join(", ");
            let literal_inf = crate::model::inputs_infinite(&par.expr, &|_| None);
            let _ = writeln!(
                w,
                "        p.{f} = match ov({name}) {{\n            Some(x) => x,\n            None => {{\n                let x: f64 = {code};\n                let inf_in: bool = {literal_inf} || [{values}].iter().any(|v: &f64| v.is_infinite());\n                if let Err(m) = {RC}::model::check_parameter_value({name}, x, inf_in) {{\n                    let m = ::std::format!(\"{{m}}{{}}\", {RC}::model::set_note(&[{used}], overrides));\n                    return Err({bad});\n                }}\n                x\n            }}\n        }};",
                name = strlit(&par.name)
            );
        }
        // The runtime path's inertial checks.
        for b in &m.bodies {
            let mut checks: Vec<(&Expr, Range<usize>, String)> = vec![(
                &b.mass,
                b.mass_span.clone(),
                format!("body '{}': mass must be finite and positive, got {{val}} kg{{why}}{{note}}", b.name),
            )];
            for d in &b.dofs {
                if d.is_rotation() {
                    if let Some(j) = &b.inertia[d.axis()] {
                        checks.push((
                            j,
                            b.inertia_span[d.axis()].clone(),
                            format!(
                                "body '{}': {} inertia must be finite and positive, got {{val}} kg m^2{{why}}{{note}}",
                                b.name,
                                d.key()
                            ),
                        ));
                    }
                }
            }
            for (e, span, msg) in checks {
                let err = self.at_expr(span.clone(), "m");
                let code = self.fallible(e, &format!("|m: ::std::string::String| {err}")).map_err(|e| self.err(e))?;
                let bad = self.at_expr(span, &format!("::std::format!({})", strlit(&msg)));
                let used = e.symbols().iter().map(|n| strlit(n)).collect::<Vec<_>>().join(", ");
                let _ = writeln!(w, "        {{\n            let val: f64 = {code};\n            if let Err(why) = {RC}::model::check_inertial_value(val) {{\n                let note = {RC}::model::set_note(&[{used}], overrides);\n                return Err({bad});\n            }}\n        }}");
            }
        }
        let _ = writeln!(w, "        let _ = (&at, &ov);\n        Ok(p)\n    }}\n}}\n");
        Ok(())
    }

    /// Code for a parameter-only expression with the runtime path's
    /// evaluation ([`Expr::eval`]) and errors, inside a fn returning Result.
    fn fallible(&self, e: &Expr, on_err: &str) -> Result<String, String> {
        Ok(match e {
            Expr::Num(x) => lit(*x),
            Expr::Sym(n) => format!("p.{}", self.fields.get(n).ok_or_else(|| format!("unresolved symbol '{n}'"))?),
            Expr::Add(v) => {
                format!("({})", v.iter().map(|t| self.fallible(t, on_err)).collect::<Result<Vec<_>, _>>()?.join(" + "))
            }
            Expr::Mul(v) => {
                format!("({})", v.iter().map(|t| self.fallible(t, on_err)).collect::<Result<Vec<_>, _>>()?.join(" * "))
            }
            Expr::Pow(b, x) => {
                format!("{RC}::symbolic::powf({}, {})", self.fallible(b, on_err)?, self.fallible(x, on_err)?)
            }
            Expr::Call(f, _) if f.is_load_time() => return Err(load_time_error(*f)),
            Expr::Call(f, args) => {
                let a = args.iter().map(|t| self.fallible(t, on_err)).collect::<Result<Vec<_>, _>>()?;
                format!("Func::{f:?}.apply(&[{}]).map_err({on_err})?", a.join(", "))
            }
        })
    }

    /// One assembly function: `parts` are summed entry by entry in order.
    fn matrix_fn(
        &self,
        w: &mut String,
        name: &str,
        doc: &str,
        with_v: bool,
        cols: &str,
        parts: &[&SymMatrix],
    ) -> Result<(), String> {
        let exprs: Vec<&Expr> = parts.iter().flat_map(|m| m.entries.values()).collect();
        if !with_v && exprs.iter().any(|e| e.depends_on("v")) {
            return Err(format!("{name} depends on the speed v"));
        }
        let mut cse = Cse::new(&self.fields, &exprs);
        let mut body = String::new();
        let mut written: std::collections::BTreeSet<(usize, usize)> = Default::default();
        for m in parts {
            for ((i, j), e) in &m.entries {
                let code = cse.emit(e)?;
                let op = if written.insert((*i, *j)) { "=" } else { "+=" };
                let _ = writeln!(body, "        m[({i}, {j})] {op} {code};");
            }
        }
        let n = self.model.ndof();
        let sig = if with_v { format!("p: &{}Params, v: f64", self.ty) } else { format!("p: &{}Params", self.ty) };
        let _ = writeln!(
            w,
            "    {doc}\n    /// Writes only the structurally non-zero entries and leaves the others as\n    /// they are: start from zeros (or from this function's earlier output).\n    #[allow(unused_variables, unused_parens, clippy::all)]\n    #[inline]"
        );
        let _ = writeln!(w, "    pub fn {name}_into({sig}, m: &mut {RC}::nalgebra::SMatrix<f64, {n}, {cols}>) {{");
        let _ = write!(w, "{}", cse.lets);
        let _ = write!(w, "{body}");
        let _ = writeln!(w, "    }}");
        let _ = writeln!(w, "    {doc}\n    #[allow(unused_variables, unused_parens, clippy::all)]\n    #[inline]");
        let _ = writeln!(w, "    pub fn {name}({sig}) -> {RC}::nalgebra::SMatrix<f64, {n}, {cols}> {{");
        let _ = write!(w, "{}", cse.lets);
        let _ = writeln!(w, "        let mut m = {RC}::nalgebra::SMatrix::<f64, {n}, {cols}>::zeros();");
        let _ = write!(w, "{body}");
        let _ = writeln!(w, "        m\n    }}");
        Ok(())
    }

    fn matrix_fns(&self, w: &mut String) -> Result<(), ModelError> {
        let s = &self.sys;
        let (n, ni) = (self.model.ndof().to_string(), self.model.ninput().to_string());
        let _ = writeln!(w, "#[allow(dead_code)]\nimpl {} {{", self.ty);
        let cols = |k: MatrixKind| if k.is_input() { ni.clone() } else { n.clone() };
        let mut fns: Vec<(&str, String, bool, String, Vec<&SymMatrix>)> = MatrixKind::ALL
            .iter()
            .map(|&k| (k.fn_name(), format!("/// {}", k.doc()), k.may_depend_on_speed(), cols(k), vec![s.matrix(k)]))
            .collect();
        for (name, doc, parts) in TOTALS {
            fns.push((name, format!("/// {doc}"), true, n.clone(), parts.iter().map(|&k| s.matrix(k)).collect()));
        }
        for (name, doc, with_v, cols, parts) in fns.iter() {
            self.matrix_fn(w, name, doc, *with_v, cols, parts).map_err(|e| self.err(e))?;
        }
        let _ = writeln!(w, "}}\n");
        Ok(())
    }

    fn trait_impl(&self, w: &mut String) {
        let ty = &self.ty;
        let (n, ni) = (self.model.ndof(), self.model.ninput());
        let _ = writeln!(w, "impl {RC}::system::RailModel<{n}, {ni}> for {ty} {{");
        let _ = writeln!(w, "    type Params = {ty}Params;");
        let _ = writeln!(w, "    const MODEL_NAME: &'static str = {ty}::MODEL_NAME;");
        let _ = writeln!(w, "    const DOF_NAMES: [&'static str; {n}] = {ty}::DOF_NAMES;");
        let _ = writeln!(w, "    const INPUT_NAMES: [&'static str; {ni}] = {ty}::INPUT_NAMES;");
        let _ = writeln!(w, "    fn param_names() -> &'static [&'static str] {{\n        &{ty}::PARAM_NAMES\n    }}");
        let _ = writeln!(w, "    fn params_with(overrides: &[(&str, f64)]) -> ::core::result::Result<{ty}Params, {RC}::model::ModelError> {{\n        {ty}Params::with(overrides)\n    }}");
        let _ =
            writeln!(w, "    fn param_values(p: &{ty}Params) -> ::std::vec::Vec<f64> {{\n        p.to_vec()\n    }}");
        let kinds = MatrixKind::ALL.iter().map(|&k| (k.fn_name(), k.may_depend_on_speed(), k.cols(n, ni)));
        for (name, v, cols) in kinds.chain(TOTALS.iter().map(|t| (t.0, true, n))) {
            let (sig, call) =
                if v { (format!("p: &{ty}Params, v: f64"), "p, v") } else { (format!("p: &{ty}Params"), "p") };
            let _ = writeln!(w, "    #[inline]\n    fn {name}({sig}) -> {RC}::nalgebra::SMatrix<f64, {n}, {cols}> {{\n        {ty}::{name}({call})\n    }}");
            let _ = writeln!(w, "    #[inline]\n    fn {name}_into({sig}, m: &mut {RC}::nalgebra::SMatrix<f64, {n}, {cols}>) {{\n        {ty}::{name}_into({call}, m)\n    }}");
        }
        let _ = writeln!(w, "}}");
    }
}

fn ident_upper(s: &str) -> String {
    s.chars().map(|c| if c.is_ascii_alphanumeric() { c.to_ascii_uppercase() } else { '_' }).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn paper() -> Model {
        Model::from_str(crate::models::EMU17_PAPER, "models/emu17_paper.toml").expect("model")
    }

    #[test]
    fn generated_paper_code_has_the_layout_and_shared_terms() {
        let code = generate(&paper(), "Emu17Paper").expect("generate");
        assert!(code.contains("pub const NDOF: usize = 17;"));
        assert!(code.contains("pub const NSTATE: usize = 34;"));
        assert!(code.contains("pub const NINPUT: usize = 4;"));
        assert!(code.contains("pub const PSI_W1: usize = 13;"), "DOF constant");
        assert!(code.contains("impl ::rail_core::system::RailModel<17, 4> for Emu17Paper"));
        // 1/v occurs in the creep damping of all four wheelsets: bound once.
        let damping = code.split("pub fn damping_contact").nth(1).and_then(|s| s.split("pub fn").next()).expect("fn");
        assert_eq!(damping.matches("(1.0_f64 / v)").count(), 1, "{damping}");
        // Only structurally non-zero entries are written: 4 wheelsets x (y,y), (y,psi), (psi,psi).
        assert_eq!(damping.matches("m[(").count(), 12, "{damping}");
    }

    #[test]
    fn literals_round_trip() {
        for x in [0.1, -2.5e-300, 1e22, 19800.0, std::f64::consts::PI] {
            let l = lit(x);
            let t = l.trim_start_matches('(').trim_end_matches(')').trim_end_matches("_f64");
            let back: f64 = t.parse().expect(&l);
            assert_eq!(back, x, "{l}");
        }
        assert_eq!(lit(f64::INFINITY), "f64::INFINITY");
    }

    #[test]
    fn type_names() {
        assert_eq!(type_name_for("emu17_paper"), "Emu17Paper");
        assert_eq!(type_name_for("2axle-wagon"), "Model2axleWagon");
    }

    #[test]
    fn keyword_parameter_becomes_a_raw_field() {
        let src = "[model]\nname = \"k\"\n[parameters]\ntype = { value = 3.0, source = \"t\" }\n[[body]]\nname = \"w\"\nmass = \"type\"\ndofs = [\"y\"]\n[[spring]]\nbodies = [\"w\", \"ground\"]\ndirection = \"y\"\nat = {}\nk = \"2*type\"\n";
        let m = Model::from_str(src, "k.toml").expect("model");
        let code = generate(&m, "K").expect("generate");
        assert!(code.contains("pub r#type: f64"), "{code}");
        assert!(code.contains("m[(0, 0)] = (2.0_f64 * p.r#type);"), "{code}");
    }
}
