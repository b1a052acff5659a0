//! Symbolic matrix entries of a model: the one assembly both the runtime
//! evaluator (`rail_core::assemble::Assembler`) and the code generator use.
//!
//! Equation of motion (paper eq. 7-8), DOF order as in the model:
//!
//! ```text
//! M q'' + (C_susp + C_creep(v)) q' + (K_susp + K_creep(v)) q = B u + B_rate u'
//! ```
//!
//! - M is diagonal: body mass for translations, the inertia about the cg for
//!   rotations.
//! - Each suspension element with coefficient k and deflection
//!   `delta = n . (u_A(P) - u_B(P))`, where `u(P) = u + theta x (P - cg)` over
//!   the active DOFs, adds `k g g^T` with `g = d delta / d q`; so K_susp and
//!   C_susp are symmetric positive semi-definite by construction and the
//!   h_c, h_b, h_w, l_c, l_b couplings of eqs (1)-(4) come from the geometry.
//! - Each nonlinear element (`crate::model::elements`) adds `n eq[i] g g^T`
//!   to K_susp or C_susp, `eq[i]` its linear equivalent (a symbol that the
//!   evaluator resolves by the linearisation rule); elements with internal
//!   states add the blocks of [`InternalBlocks`].
//! - A contact force `Q_j = sum_k a_k s_k`, linear in the states, adds
//!   `-a_k` to K (for a displacement), to C (for a rate), and `+a_k` to B or
//!   B_rate (for the input u or its rate). Creep makes K non-symmetric.

use crate::kinematics;
use crate::model::elements::{ElementKind, Equivalent, Rate};
use crate::model::{Dof, DofKind, Element, Model, ModelError, StateRef};
use crate::symbolic::Expr;
use std::collections::BTreeMap;

/// A sparse symbolic matrix: `(row, col) -> expression` in the parameters
/// and `v`, holding only structurally non-zero entries.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SymMatrix {
    /// Number of rows.
    pub rows: usize,
    /// Number of columns.
    pub cols: usize,
    /// The structurally non-zero entries, by `(row, col)`.
    pub entries: BTreeMap<(usize, usize), Expr>,
}

impl SymMatrix {
    fn new(rows: usize, cols: usize) -> Self {
        SymMatrix { rows, cols, entries: BTreeMap::new() }
    }

    fn from_terms(rows: usize, cols: usize, terms: BTreeMap<(usize, usize), Vec<Expr>>) -> Self {
        let mut m = SymMatrix::new(rows, cols);
        for (ij, t) in terms {
            let e = Expr::add(t);
            if !e.is_zero() {
                m.entries.insert(ij, e);
            }
        }
        m
    }

    /// Entry `(i, j)`, `0` where none is stored.
    pub fn get(&self, i: usize, j: usize) -> Expr {
        self.entries.get(&(i, j)).cloned().unwrap_or(Expr::Num(0.0))
    }

    /// Whether every entry is free of the symbol `name`.
    pub fn independent_of(&self, name: &str) -> bool {
        self.entries.values().all(|e| !e.depends_on(name))
    }
}

/// The symbolic system matrices of a model.
#[derive(Clone, Debug, PartialEq)]
pub struct SymbolicSystem {
    /// Number of DOFs n.
    pub ndof: usize,
    /// Number of track inputs (columns of B).
    pub ninput: usize,
    /// Mass matrix M [kg, kg m^2]: diagonal, the mass for translations and the inertia about the cg for rotations.
    pub m: SymMatrix,
    /// Suspension stiffness K_susp = sum k g g^T [N/m, N m/rad], symmetric positive semi-definite.
    pub k_susp: SymMatrix,
    /// Suspension damping C_susp = sum c g g^T [N s/m, N m s/rad], symmetric positive semi-definite.
    pub c_susp: SymMatrix,
    /// Contact (creep and gravitational) stiffness; may depend on `v`.
    pub k_contact: SymMatrix,
    /// Contact (creep) damping; proportional to 1/v for creep.
    pub c_contact: SymMatrix,
    /// Displacement input matrix [N/m]: forces per metre of irregularity.
    pub b: SymMatrix,
    /// Rate input matrix [N s/m]; empty when no contact term uses `du`.
    pub b_rate: SymMatrix,
    /// The internal-state blocks of elements with internal states (empty
    /// for a model without any).
    pub internal: InternalBlocks,
}

/// Partial derivatives of a point's displacement along `axis` with respect
/// to the body's DOFs: small-rotation kinematics `u + theta x r`
/// ([`crate::kinematics`]).
fn point_participation(model: &Model, body: usize, point: &[Expr; 3], axis: usize) -> Vec<(usize, Expr)> {
    let b = &model.bodies[body];
    // The offset along `axis` itself has no lever about any axis
    // (`kinematics::rotation_lever`), so it is not formed.
    let r: [Expr; 3] =
        std::array::from_fn(|i| if i == axis { Expr::Num(0.0) } else { Expr::sub(point[i].clone(), b.cg[i].clone()) });
    kinematics::point_participation(&model.dofs, body, axis, &r)
}

/// `g = d delta / d q` of one element, as sparse `(dof, expr)`.
pub fn element_gradient(model: &Model, e: &Element) -> Vec<(usize, Expr)> {
    gradient(model, &e.bodies, &e.point, e.direction)
}

/// `g = d delta / d q` of an element between `bodies` at `point` along
/// `direction` (the kinematics of every element kind).
pub fn gradient(
    model: &Model,
    bodies: &[Option<usize>; 2],
    point: &[Expr; 3],
    direction: DofKind,
) -> Vec<(usize, Expr)> {
    let mut g: BTreeMap<usize, Vec<Expr>> = BTreeMap::new();
    for (side, sign) in [(0usize, 1.0), (1, -1.0)] {
        let Some(body) = bodies[side] else { continue };
        let parts = if direction.is_rotation() {
            model
                .dofs
                .iter()
                .enumerate()
                .filter(|(_, d)| d.body == body && d.kind == direction)
                .map(|(i, _)| (i, Expr::Num(1.0)))
                .collect()
        } else {
            point_participation(model, body, point, direction.axis())
        };
        for (di, x) in parts {
            g.entry(di).or_default().push(Expr::mul(vec![Expr::Num(sign), x]));
        }
    }
    g.into_iter().map(|(i, t)| (i, Expr::add(t))).filter(|(_, x)| !x.is_zero()).collect()
}

/// `sum coefficient g g^T` over `elements` (gradient, coefficient).
fn add_elements(elements: impl Iterator<Item = (Vec<(usize, Expr)>, Expr)>, n: usize) -> SymMatrix {
    let mut terms: BTreeMap<(usize, usize), Vec<Expr>> = BTreeMap::new();
    for (g, coefficient) in elements {
        for (i, gi) in &g {
            for (j, gj) in &g {
                terms.entry((*i, *j)).or_default().push(Expr::mul(vec![coefficient.clone(), gi.clone(), gj.clone()]));
            }
        }
    }
    SymMatrix::from_terms(n, n, terms)
}

/// The symbol of element `i`'s linear equivalent in the matrix entries
/// (`eq[3]`): not a parameter name, resolved by the runtime assembler from
/// the element's law and the linearisation rule ([`Linearization`]).
pub fn equivalent_symbol(i: usize) -> String {
    format!("eq[{i}]")
}

/// The element index of an [`equivalent_symbol`], if `name` is one.
pub fn equivalent_index(name: &str) -> Option<usize> {
    name.strip_prefix("eq[")?.strip_suffix(']')?.parse().ok()
}

/// The internal-state blocks of the suspension elements with internal
/// states (Maxwell branches: a damper's series stiffness, an air spring's
/// reservoir), over `[q; z]` (docs/suspension.md, "State vector"):
///
/// ```text
/// M q'' + C q' + (K + K_qq) q + K_qz z = B u + B_rate u'
///                  C_zz z' + K_zq q + K_zz z = 0,      K_zq = K_qz^T
/// ```
///
/// A branch with stiffness k and damping c on the deflection `g^T q`,
/// its state z the damper's deflection, adds `k g g^T` to K_qq, `-k g` to
/// column z of K_qz, k to K_zz and c to C_zz; its force is `k (g^T q - z)`.
/// All four are empty (m = 0) for a model without internal states. At zero
/// frequency (z in equilibrium) the branches carry no static force
/// (`K_qq - K_qz K_zz^-1 K_zq = 0`), so the natural modes of
/// (M, K_suspension) are those of the static limit.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct InternalBlocks {
    /// K_qq (n x n), symmetric.
    pub k_qq: SymMatrix,
    /// K_qz (n x m).
    pub k_qz: SymMatrix,
    /// K_zz (m x m), diagonal.
    pub k_zz: SymMatrix,
    /// C_zz (m x m), diagonal, positive.
    pub c_zz: SymMatrix,
    /// The element index in [`Model::elements`] of each internal state.
    pub elements: Vec<usize>,
}

impl InternalBlocks {
    /// Number of internal states m.
    pub fn len(&self) -> usize {
        self.elements.len()
    }
    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.elements.is_empty()
    }
    /// The four blocks with their names (`K_qq`, `K_qz`, `K_zz`, `C_zz`).
    pub fn blocks(&self) -> [(&'static str, &SymMatrix); 4] {
        [("K_qq", &self.k_qq), ("K_qz", &self.k_qz), ("K_zz", &self.k_zz), ("C_zz", &self.c_zz)]
    }
}

fn internal_blocks(model: &Model, n: usize) -> InternalBlocks {
    let states: Vec<usize> = (0..model.elements.len()).filter(|&i| model.elements[i].internal_states() > 0).collect();
    let m = states.len();
    let (mut qq, mut qz, mut zz, mut cz) = (BTreeMap::new(), BTreeMap::new(), BTreeMap::new(), BTreeMap::new());
    for (j, &i) in states.iter().enumerate() {
        let e = &model.elements[i];
        let ElementKind::Maxwell { stiffness, damper } = &e.kind else { continue };
        let k = Expr::mul(vec![e.count.clone(), stiffness.clone()]);
        let c = match damper {
            Rate::Linear(c) => Expr::mul(vec![e.count.clone(), c.clone()]),
            Rate::Table(_) => Expr::mul(vec![e.count.clone(), Expr::sym(&equivalent_symbol(i))]),
        };
        let g = gradient(model, &e.bodies, &e.point, e.direction);
        for (a, ga) in &g {
            for (b, gb) in &g {
                qq.entry((*a, *b)).or_insert_with(Vec::new).push(Expr::mul(vec![k.clone(), ga.clone(), gb.clone()]));
            }
            qz.entry((*a, j)).or_insert_with(Vec::new).push(Expr::mul(vec![Expr::Num(-1.0), k.clone(), ga.clone()]));
        }
        zz.insert((j, j), vec![k]);
        cz.insert((j, j), vec![c]);
    }
    InternalBlocks {
        k_qq: SymMatrix::from_terms(n, n, qq),
        k_qz: SymMatrix::from_terms(n, m, qz),
        k_zz: SymMatrix::from_terms(m, m, zz),
        c_zz: SymMatrix::from_terms(m, m, cz),
        elements: states,
    }
}

impl SymbolicSystem {
    /// Assembles every matrix of `model` symbolically (see the module documentation).
    pub fn new(model: &Model) -> SymbolicSystem {
        let n = model.ndof();
        let ni = model.ninput();
        let mut m = SymMatrix::new(n, n);
        for (i, Dof { body, kind }) in model.dofs.iter().enumerate() {
            let b = &model.bodies[*body];
            let e = if kind.is_rotation() {
                b.inertia[kind.axis()].clone().unwrap_or(Expr::Num(0.0))
            } else {
                b.mass.clone()
            };
            m.entries.insert((i, i), e);
        }
        // Linear springs and dampers, then each nonlinear element's linear
        // equivalent `count eq[i] g g^T` in K or C (its symbol resolved at
        // evaluation by the linearisation rule).
        let linear = |list: &'_ [Element]| {
            list.iter().map(|e| (element_gradient(model, e), e.coefficient.clone())).collect::<Vec<_>>()
        };
        let equivalents = |want: Equivalent| {
            model
                .elements
                .iter()
                .enumerate()
                .filter(move |(_, e)| e.equivalent() == Some(want))
                .map(|(i, e)| {
                    (
                        gradient(model, &e.bodies, &e.point, e.direction),
                        Expr::mul(vec![e.count.clone(), Expr::sym(&equivalent_symbol(i))]),
                    )
                })
                .collect::<Vec<_>>()
        };
        let k_susp = add_elements(linear(&model.springs).into_iter().chain(equivalents(Equivalent::Stiffness)), n);
        let c_susp = add_elements(linear(&model.dampers).into_iter().chain(equivalents(Equivalent::Damping)), n);
        let internal = internal_blocks(model, n);
        let mut kc: BTreeMap<(usize, usize), Vec<Expr>> = BTreeMap::new();
        let mut cc: BTreeMap<(usize, usize), Vec<Expr>> = BTreeMap::new();
        let mut b: BTreeMap<(usize, usize), Vec<Expr>> = BTreeMap::new();
        let mut br: BTreeMap<(usize, usize), Vec<Expr>> = BTreeMap::new();
        for f in &model.contacts {
            for (s, a) in &f.terms {
                let neg = || Expr::neg(a.clone());
                match *s {
                    StateRef::Displacement(k) => kc.entry((f.dof, k)).or_default().push(neg()),
                    StateRef::Rate(k) => cc.entry((f.dof, k)).or_default().push(neg()),
                    StateRef::Input(k) => b.entry((f.dof, k)).or_default().push(a.clone()),
                    StateRef::InputRate(k) => br.entry((f.dof, k)).or_default().push(a.clone()),
                }
            }
        }
        SymbolicSystem {
            ndof: n,
            ninput: ni,
            m,
            k_susp,
            c_susp,
            k_contact: SymMatrix::from_terms(n, n, kc),
            c_contact: SymMatrix::from_terms(n, n, cc),
            b: SymMatrix::from_terms(n, ni, b),
            b_rate: SymMatrix::from_terms(n, ni, br),
            internal,
        }
    }

    /// The symbolic matrix of one kind.
    pub fn matrix(&self, kind: MatrixKind) -> &SymMatrix {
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

    /// Every matrix with its kind, in [`MatrixKind::ALL`] order.
    pub fn matrices(&self) -> [(MatrixKind, &SymMatrix); 7] {
        MatrixKind::ALL.map(|k| (k, self.matrix(k)))
    }
}

/// The matrices of `M q'' + (C_susp + C_contact) q' + (K_susp + K_contact) q
/// = B u + B_rate u'` that a model assembles: the one list that reports,
/// the runtime evaluator and the code generator share.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum MatrixKind {
    /// M [kg, kg m^2], diagonal.
    Mass,
    /// K_susp, symmetric positive semi-definite: N/m between translations,
    /// N m/rad between rotations, N (= N/rad = N m/m) where they couple.
    StiffnessSuspension,
    /// C_susp, symmetric positive semi-definite: N s/m, N m s/rad, and N s
    /// in the translation-rotation terms.
    DampingSuspension,
    /// K_contact: creep and gravitational stiffness, not symmetric; may
    /// depend on the speed v.
    StiffnessContact,
    /// C_contact: creep damping, proportional to 1/v.
    DampingContact,
    /// B [N/m per m of irregularity]: forces B u of the track input u.
    Input,
    /// B_rate [N s/m]: forces B_rate u' of the input's rate.
    InputRate,
}

impl std::fmt::Display for MatrixKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.pad(self.name())
    }
}

impl MatrixKind {
    /// Every kind, in the order reports and generated code list them.
    pub const ALL: [MatrixKind; 7] = [
        MatrixKind::Mass,
        MatrixKind::StiffnessSuspension,
        MatrixKind::DampingSuspension,
        MatrixKind::StiffnessContact,
        MatrixKind::DampingContact,
        MatrixKind::Input,
        MatrixKind::InputRate,
    ];

    /// The name in reports and JSON: `M`, `K_suspension`, ..., `B_rate`.
    pub fn name(self) -> &'static str {
        match self {
            MatrixKind::Mass => "M",
            MatrixKind::StiffnessSuspension => "K_suspension",
            MatrixKind::DampingSuspension => "C_suspension",
            MatrixKind::StiffnessContact => "K_contact",
            MatrixKind::DampingContact => "C_contact",
            MatrixKind::Input => "B",
            MatrixKind::InputRate => "B_rate",
        }
    }

    /// The name of the generated assembly function (`mass`, `input_rate`, ...).
    pub fn fn_name(self) -> &'static str {
        match self {
            MatrixKind::Mass => "mass",
            MatrixKind::StiffnessSuspension => "stiffness_suspension",
            MatrixKind::DampingSuspension => "damping_suspension",
            MatrixKind::StiffnessContact => "stiffness_contact",
            MatrixKind::DampingContact => "damping_contact",
            MatrixKind::Input => "input",
            MatrixKind::InputRate => "input_rate",
        }
    }

    /// One line of documentation, with units.
    pub fn doc(self) -> &'static str {
        match self {
            MatrixKind::Mass => "Mass matrix M [kg, kg m^2], diagonal.",
            MatrixKind::StiffnessSuspension => {
                "Suspension stiffness K_susp, symmetric [N/m; N m/rad; N in translation-rotation terms]."
            }
            MatrixKind::DampingSuspension => {
                "Suspension damping C_susp, symmetric [N s/m; N m s/rad; N s in translation-rotation terms]."
            }
            MatrixKind::StiffnessContact => "Contact (creep, gravitational) stiffness at speed `v` [m/s].",
            MatrixKind::DampingContact => "Contact (creep) damping at speed `v` [m/s].",
            MatrixKind::Input => "Input matrix B [N/m per m of irregularity] at speed `v` [m/s]: forces B u.",
            MatrixKind::InputRate => "Rate input matrix B_rate [N s/m] at speed `v` [m/s]: forces B_rate u'.",
        }
    }

    /// Whether the columns are the inputs (n x n_input) rather than the DOFs.
    pub fn is_input(self) -> bool {
        matches!(self, MatrixKind::Input | MatrixKind::InputRate)
    }

    /// Whether entries may depend on the speed `v` (the contact and input
    /// matrices; the suspension and mass matrices never do).
    pub fn may_depend_on_speed(self) -> bool {
        !matches!(self, MatrixKind::Mass | MatrixKind::StiffnessSuspension | MatrixKind::DampingSuspension)
    }

    /// Number of columns for a model with `ndof` DOFs and `ninput` inputs.
    pub fn cols(self, ndof: usize, ninput: usize) -> usize {
        if self.is_input() {
            ninput
        } else {
            ndof
        }
    }
}

/// x-position [m] of each input's body (its cg), for time lags.
pub fn input_positions(model: &Model, params: &[f64]) -> Result<Vec<f64>, ModelError> {
    let lookup = |n: &str| model.parameter_index(n).map(|j| params[j]);
    model.inputs.iter().map(|inp| model.bodies[inp.body].cg[0].eval(&lookup).map_err(ModelError::General)).collect()
}
