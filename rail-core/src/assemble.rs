//! Runtime evaluation of a model's symbolic matrices (the dynamic path).
//!
//! The symbolic entries come from [`rail_model::assemble::SymbolicSystem`];
//! this module compiles them once and evaluates them at a parameter set and
//! speed into nalgebra matrices.

pub use rail_model::assemble::*;

use crate::model::elements::Linearization;
use crate::model::{Model, ModelError};
use crate::symbolic::Compiled;
pub use crate::system::Internal;
use nalgebra::DMatrix;

/// The linear equivalent of each element of `model.elements` at the
/// parameter values `params` by `rule` (`None` for a linear element); the
/// error names the element and its place in the file.
pub fn equivalents_at(model: &Model, params: &[f64], rule: &Linearization) -> Result<Vec<Option<f64>>, ModelError> {
    let lookup = |n: &str| model.parameter_index(n).map(|j| params[j]);
    model
        .elements
        .iter()
        .map(|e| {
            if e.equivalent().is_none() {
                return Ok(None);
            }
            let at = |m: String| ModelError::General(format!("{}: {m}", e.location));
            let law = e.law(&lookup).map_err(at)?;
            let v = law.equivalent(rule, &e.name).map_err(at)?;
            match v {
                Some(x) if !x.is_finite() => Err(at(format!("the linear equivalent of '{}' is {x}", e.name))),
                v => Ok(v),
            }
        })
        .collect()
}

/// Numeric matrices at one parameter set (and speed, for the contact part).
#[derive(Clone, Debug, PartialEq)]
pub struct Matrices {
    /// Mass matrix M [kg, kg m^2], diagonal.
    pub m: DMatrix<f64>,
    /// Suspension stiffness K_susp [N/m, N m/rad], symmetric.
    pub k_susp: DMatrix<f64>,
    /// Suspension damping C_susp [N s/m, N m s/rad], symmetric.
    pub c_susp: DMatrix<f64>,
    /// Contact (creep, gravitational) stiffness K_contact(v); non-symmetric with creep.
    pub k_contact: DMatrix<f64>,
    /// Contact (creep) damping C_contact(v), proportional to 1/v.
    pub c_contact: DMatrix<f64>,
    /// Input matrix B [N/m per m of irregularity], n x ni.
    pub b: DMatrix<f64>,
    /// Rate input matrix B_rate [N s/m per m of irregularity], n x ni (zero when no force uses `du`).
    pub b_rate: DMatrix<f64>,
    /// The suspension elements' internal-state blocks and linear equivalents.
    pub internal: Internal,
}

impl Matrices {
    /// The numeric matrix of one kind.
    pub fn get(&self, kind: MatrixKind) -> &DMatrix<f64> {
        match kind {
            MatrixKind::Mass => &self.m,
            MatrixKind::StiffnessSuspension => &self.k_susp,
            MatrixKind::DampingSuspension => &self.c_susp,
            MatrixKind::StiffnessContact => &self.k_contact,
            MatrixKind::DampingContact => &self.c_contact,
            MatrixKind::Input => &self.b,
            MatrixKind::InputRate => &self.b_rate,
        }
    }

    /// Total stiffness K = K_susp + K_contact.
    pub fn k(&self) -> DMatrix<f64> {
        &self.k_susp + &self.k_contact
    }
    /// Total damping C = C_susp + C_contact.
    pub fn c(&self) -> DMatrix<f64> {
        &self.c_susp + &self.c_contact
    }
}

/// A model compiled for repeated runtime evaluation (the dynamic path).
#[derive(Clone, Debug)]
pub struct Assembler {
    /// The validated model.
    pub model: Model,
    /// Its symbolic matrices.
    pub system: SymbolicSystem,
    compiled: Vec<Vec<((usize, usize), Compiled)>>,
    /// The internal-state blocks, in [`InternalBlocks::blocks`] order.
    compiled_internal: Vec<Vec<((usize, usize), Compiled)>>,
    speed_slot: usize,
    /// How the nonlinear elements enter the matrices.
    linearization: Linearization,
}

type CompiledMatrix = Vec<((usize, usize), Compiled)>;

/// Compiles the entries of `m` (named `name` in errors) with `slot`.
fn compile(name: &str, m: &SymMatrix, slot: &dyn Fn(&str) -> Option<usize>) -> Result<CompiledMatrix, ModelError> {
    let mut entries = Vec::with_capacity(m.entries.len());
    for (ij, e) in &m.entries {
        let c = Compiled::new(e, slot)
            .map_err(|s| ModelError::General(format!("{name}[{ij:?}]: unresolved symbol '{s}'")))?;
        entries.push((*ij, c));
    }
    Ok(entries)
}

impl Assembler {
    /// Assembles `model` symbolically and compiles every entry; `Err` for an unresolved symbol.
    /// Nonlinear elements are linearised by the default rule, their tangent
    /// at the static position ([`Assembler::with_linearization`]).
    pub fn new(model: Model) -> Result<Assembler, ModelError> {
        let system = SymbolicSystem::new(&model);
        let np = model.parameters.len();
        // `Model::parameter_index` by hashing: a train has hundreds of
        // parameters and its entries thousands of symbols. The first of
        // equal names wins, as there.
        let mut index: std::collections::HashMap<&str, usize> = std::collections::HashMap::with_capacity(np);
        for (i, p) in model.parameters.iter().enumerate() {
            index.entry(p.name.as_str()).or_insert(i);
        }
        let slot = |n: &str| {
            if n == "v" {
                Some(np)
            } else if let Some(i) = equivalent_index(n) {
                Some(np + 1 + i)
            } else {
                index.get(n).copied()
            }
        };
        let mut compiled = Vec::new();
        for (kind, m) in system.matrices() {
            compiled.push(compile(kind.name(), m, &slot)?);
        }
        let mut compiled_internal = Vec::new();
        for (name, m) in system.internal.blocks() {
            compiled_internal.push(compile(name, m, &slot)?);
        }
        Ok(Assembler {
            model,
            system,
            compiled,
            compiled_internal,
            speed_slot: np,
            linearization: Linearization::default(),
        })
    }

    /// The same assembler with the nonlinear elements linearised by `rule`.
    pub fn with_linearization(mut self, rule: Linearization) -> Assembler {
        self.linearization = rule;
        self
    }

    /// The linearisation rule of the nonlinear elements.
    pub fn linearization(&self) -> &Linearization {
        &self.linearization
    }

    /// What every linear analysis of this model should say about its
    /// nonlinear elements (`None` when it has none): the rule used.
    pub fn linearization_note(&self) -> Option<String> {
        self.model.has_nonlinear_elements().then(|| self.linearization.describe())
    }

    /// The linear equivalent of each element of `Model::elements` at
    /// `params` by the assembler's rule (per element, before `count`;
    /// `None` for a linear one).
    pub fn equivalents(&self, params: &[f64]) -> Result<Vec<Option<f64>>, ModelError> {
        equivalents_at(&self.model, params, &self.linearization)
    }

    /// Parameter values with `--set` style overrides.
    pub fn parameters(&self, overrides: &[(String, f64)]) -> Result<Vec<f64>, ModelError> {
        self.model.parameter_values(overrides)
    }

    /// The system `M q'' + C(v) q' + K(v) q = B u + B_rate u'` at speed `v`
    /// [m/s]: every matrix evaluated, with the suspension and contact parts
    /// of C and K summed. The one way the analyses get a model's system at a
    /// speed.
    pub fn system_at(&self, params: &[f64], v: f64) -> Result<crate::response::System, ModelError> {
        Ok(crate::response::System::from_matrices(&self.evaluate(params, Some(v))?))
    }

    /// Evaluates all matrices. `speed` [m/s] is needed only when a contact
    /// entry depends on `v`; with `None` those entries are left zero.
    pub fn evaluate(&self, params: &[f64], speed: Option<f64>) -> Result<Matrices, ModelError> {
        if let Some(v) = speed {
            Model::check_speed(v)?;
        }
        let equivalents = self.equivalents(params)?;
        let mut slots = params.to_vec();
        slots.push(speed.unwrap_or(f64::NAN));
        slots.extend(equivalents.iter().map(|e| e.unwrap_or(f64::NAN)));
        let (n, ni) = (self.system.ndof, self.system.ninput);
        let mut out: Vec<DMatrix<f64>> = Vec::with_capacity(MatrixKind::ALL.len());
        for ((kind, sym), entries) in self.system.matrices().into_iter().zip(&self.compiled) {
            let mut mat = DMatrix::zeros(n, kind.cols(n, ni));
            if !kind.may_depend_on_speed() || speed.is_some() || sym.independent_of("v") {
                for ((i, j), c) in entries {
                    let val = c.eval(&slots).map_err(ModelError::General)?;
                    if !val.is_finite() {
                        return Err(self.entry_error(kind, *i, *j, &format!("evaluates to {val}"), &slots));
                    }
                    mat[(*i, *j)] = val;
                }
            }
            out.push(mat);
        }
        // The solvers work with M^-1 K and M^-1 C (M is diagonal): a ratio
        // beyond the f64 range would surface there as a bare "non-finite
        // entry"; name the entry here instead.
        for kind in [
            MatrixKind::StiffnessSuspension,
            MatrixKind::DampingSuspension,
            MatrixKind::StiffnessContact,
            MatrixKind::DampingContact,
        ] {
            let index = |k: MatrixKind| MatrixKind::ALL.iter().position(|x| *x == k).unwrap_or(0);
            let mat = &out[index(kind)];
            for ((i, j), x) in mat.iter().enumerate().map(|(ix, x)| ((ix % n, ix / n), x)) {
                let mii = out[index(MatrixKind::Mass)][(i, i)];
                if *x != 0.0 && mii > 0.0 && !(x / mii).is_finite() {
                    let what = format!(
                        "divided by the mass or inertia M[{0}, {0}] = {mii:e} overflows",
                        self.model.dof_name(i)
                    );
                    return Err(self.entry_error(kind, i, j, &what, &slots));
                }
            }
        }
        let internal = self.evaluate_internal(&slots, equivalents)?;
        let mut it = out.into_iter();
        let mut next = || it.next().unwrap_or_else(|| DMatrix::zeros(0, 0));
        Ok(Matrices {
            m: next(),
            k_susp: next(),
            c_susp: next(),
            k_contact: next(),
            c_contact: next(),
            b: next(),
            b_rate: next(),
            internal,
        })
    }

    /// The internal-state blocks at the slot values (`K_qq` is 0 x 0 when
    /// there are no internal states, so nothing is allocated).
    fn evaluate_internal(&self, slots: &[f64], equivalents: Vec<Option<f64>>) -> Result<Internal, ModelError> {
        let blocks = self.system.internal.blocks();
        if self.system.internal.is_empty() {
            return Ok(Internal { equivalents, ..Internal::default() });
        }
        let mut out = Vec::with_capacity(4);
        for ((name, sym), entries) in blocks.iter().zip(&self.compiled_internal) {
            let mut mat = DMatrix::zeros(sym.rows, sym.cols);
            for ((i, j), c) in entries {
                let val = c.eval(slots).map_err(ModelError::General)?;
                if !val.is_finite() {
                    return Err(ModelError::General(format!(
                        "{name}[{i}, {j}] of the internal states ({}) evaluates to {val}: check the element's parameters: {}",
                        self.model.internal_names().get(if *name == "K_qq" { 0 } else { *j }).cloned().unwrap_or_default(),
                        sym.get(*i, *j)
                    )));
                }
                mat[(*i, *j)] = val;
            }
            out.push(mat);
        }
        let mut it = out.into_iter();
        let mut next = || it.next().unwrap_or_else(|| DMatrix::zeros(0, 0));
        Ok(Internal { k_qq: next(), k_qz: next(), k_zz: next(), c_zz: next(), equivalents })
    }

    /// Index of the speed `v` in the slot vector: parameters first, then
    /// `v`, then the linear equivalents `eq[i]` of the elements.
    pub fn speed_slot(&self) -> usize {
        self.speed_slot
    }

    /// The error for entry (i, j) of the matrix `kind`: its name, its
    /// expression and the values of the parameters it uses.
    fn entry_error(&self, kind: MatrixKind, i: usize, j: usize, what: &str, slots: &[f64]) -> ModelError {
        let expr = self.system.matrix(kind).get(i, j);
        let col = if kind.is_input() { self.model.inputs[j].name.clone() } else { self.model.dof_name(j) };
        let uses: Vec<String> = expr
            .symbols()
            .iter()
            .filter_map(|s| {
                let slot = if s == "v" { Some(self.speed_slot) } else { self.model.parameter_index(s) };
                slot.and_then(|x| slots.get(x)).map(|x| format!("{s} = {x:e}"))
            })
            .collect();
        ModelError::General(format!(
            "{}[{}, {col}] {what}: check the parameters it uses ({}): {expr}",
            kind.name(),
            self.model.dof_name(i),
            uses.join(", ")
        ))
    }
}
