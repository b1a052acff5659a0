//! `rail matrices`: the system matrices at a speed, numeric or symbolic.

use super::{finish, rows, About, JobError};
use crate::assemble::{Assembler, MatrixKind};
use crate::model::Model;
use serde::Serialize;

/// The result of `rail matrices`: `M q'' + C q' + K q = B u + B_rate u'`.
#[derive(Clone, Debug, Serialize)]
pub struct Matrices {
    /// Model, provenance, notes, warnings.
    #[serde(flatten)]
    pub about: About,
    /// Speed [m/s].
    pub speed_m_s: f64,
    /// DOF names (rows and columns of M, C, K; rows of B).
    pub dofs: Vec<String>,
    /// Track input names (columns of B, B_rate).
    pub inputs: Vec<String>,
    /// Mass matrix [kg, kg m^2].
    #[serde(rename = "M")]
    pub m: Vec<Vec<f64>>,
    /// Suspension stiffness [N/m, N m/rad].
    #[serde(rename = "K_suspension")]
    pub k_suspension: Vec<Vec<f64>>,
    /// Suspension damping [N s/m, N m s/rad].
    #[serde(rename = "C_suspension")]
    pub c_suspension: Vec<Vec<f64>>,
    /// Contact (creep, gravitational) stiffness at the speed.
    #[serde(rename = "K_contact")]
    pub k_contact: Vec<Vec<f64>>,
    /// Contact (creep) damping at the speed.
    #[serde(rename = "C_contact")]
    pub c_contact: Vec<Vec<f64>>,
    /// `K = K_suspension + K_contact`.
    #[serde(rename = "K")]
    pub k: Vec<Vec<f64>>,
    /// `C = C_suspension + C_contact`.
    #[serde(rename = "C")]
    pub c: Vec<Vec<f64>>,
    /// Input matrix [N/m per m of irregularity].
    #[serde(rename = "B")]
    pub b: Vec<Vec<f64>>,
    /// Rate input matrix [N s/m]; zero unless a contact term uses u'.
    #[serde(rename = "B_rate")]
    pub b_rate: Vec<Vec<f64>>,
}

/// The numeric matrices at speed `v` [m/s].
pub fn run(asm: &Assembler, p: &[f64], v: f64) -> Result<Matrices, JobError> {
    Model::check_speed(v)?;
    let model = &asm.model;
    let mats = asm.evaluate(p, Some(v))?;
    let get = |k: MatrixKind| rows(mats.get(k));
    finish(
        "matrices",
        Matrices {
            about: About::linear(asm)
                .from_("matrices: the model's symbolic entries evaluated at the parameters and speed"),
            speed_m_s: v,
            dofs: model.dof_names(),
            inputs: model.inputs.iter().map(|i| i.name.clone()).collect(),
            m: get(MatrixKind::Mass),
            k_suspension: get(MatrixKind::StiffnessSuspension),
            c_suspension: get(MatrixKind::DampingSuspension),
            k_contact: get(MatrixKind::StiffnessContact),
            c_contact: get(MatrixKind::DampingContact),
            k: rows(&mats.k()),
            c: rows(&mats.c()),
            b: get(MatrixKind::Input),
            b_rate: get(MatrixKind::InputRate),
        },
    )
}

/// One structurally non-zero symbolic entry.
#[derive(Clone, Debug, Serialize)]
pub struct Entry {
    /// Matrix name (`M`, `K_contact`, ...).
    pub matrix: String,
    /// Row DOF.
    pub row: String,
    /// Column DOF (or input for B, B_rate).
    pub column: String,
    /// The expression in the parameters and the speed `v`.
    pub expression: String,
}

/// The result of `rail matrices --symbolic`.
#[derive(Clone, Debug, Serialize)]
pub struct Symbolic {
    /// The model's name.
    pub model: String,
    /// Every structurally non-zero entry, matrix by matrix.
    pub entries: Vec<Entry>,
}

/// The symbolic entries of every matrix.
pub fn symbolic(asm: &Assembler) -> Result<Symbolic, JobError> {
    let model = &asm.model;
    let mut entries = Vec::new();
    for (kind, mat) in asm.system.matrices() {
        for ((i, j), e) in &mat.entries {
            let column = if kind.is_input() { model.inputs[*j].name.clone() } else { model.dof_name(*j) };
            entries.push(Entry {
                matrix: kind.name().to_string(),
                row: model.dof_name(*i),
                column,
                expression: e.to_string(),
            });
        }
    }
    finish("matrices", Symbolic { model: model.name.clone(), entries })
}
