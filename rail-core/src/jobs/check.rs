//! `rail check`: validate model files, their DOFs and matrix sizes.

use super::{finish, JobError};
use crate::assemble::Assembler;
use serde::Serialize;

/// The structure of one model that loads.
#[derive(Clone, Debug, Serialize)]
pub struct CheckedModel {
    /// The model file (or `<builtin>/NAME.toml`).
    pub file: String,
    /// The model's name.
    pub model: String,
    /// DOF names.
    pub dofs: Vec<String>,
    /// Track input names.
    pub inputs: Vec<String>,
    /// Number of parameters.
    pub parameters: usize,
    /// Structurally non-zero entries per matrix.
    pub matrices: Vec<MatrixEntries>,
    /// Whether some contact force depends on the speed (creep).
    pub creep: bool,
    /// Number of first-order states `2 n + m` (`x = [q; q'; z]`).
    pub states: usize,
    /// Names of the m internal states `z` of the suspension elements
    /// (`z[yaw damper #2]`), in state order; empty for a `[q; q']` model.
    pub internal_states: Vec<String>,
    /// The nonlinear suspension elements, one entry per element name
    /// (the linear analyses use their `--linearize` equivalents).
    pub nonlinear_elements: Vec<NonlinearElement>,
    /// The model's warnings.
    pub warnings: Vec<String>,
}

/// The structurally non-zero entries of one matrix.
#[derive(Clone, Debug, Serialize)]
pub struct MatrixEntries {
    /// Matrix name (`M`, `K_contact`, ...).
    pub name: String,
    /// Number of structurally non-zero entries.
    pub entries: usize,
}

/// A nonlinear suspension element of a model (its mirrored copies counted once).
#[derive(Clone, Debug, Serialize)]
pub struct NonlinearElement {
    /// The element's name.
    pub name: String,
    /// What it is (`bump stop`, `tabulated damper`, ...).
    pub kind: String,
    /// How many copies the model holds (mirrors).
    pub copies: usize,
}

/// The nonlinear elements of `m`, in file order, one entry per name.
fn nonlinear_elements(m: &crate::model::Model) -> Vec<NonlinearElement> {
    let mut out: Vec<NonlinearElement> = Vec::new();
    for e in m.elements.iter().filter(|e| e.equivalent().is_some()) {
        if !out.iter().any(|o| o.name == e.name) {
            let copies = m.elements.iter().filter(|o| o.name == e.name).count();
            out.push(NonlinearElement { name: e.name.clone(), kind: e.kind_word().into(), copies });
        }
    }
    out
}

/// One model of `rail check`: loaded, or why not.
#[derive(Clone, Debug, Serialize)]
pub struct Checked {
    /// The file or built-in name as given.
    pub spec: String,
    /// The model, when it loads.
    pub ok: Option<CheckedModel>,
    /// The error chain, when it does not.
    pub error: Option<String>,
}

/// The result of `rail check`.
#[derive(Clone, Debug, Serialize)]
pub struct Check {
    /// One entry per model, in the order given.
    pub models: Vec<Checked>,
    /// How many failed.
    pub failed: usize,
}

/// Loads and assembles every model of `specs` (files or built-in names).
pub fn run(specs: &[String]) -> Result<Check, JobError> {
    let models: Vec<Checked> = specs
        .iter()
        .map(|spec| {
            let loaded = crate::models::load(spec).map_err(JobError::from).and_then(|m| Ok(Assembler::new(m)?));
            match loaded {
                Ok(asm) => {
                    let m = &asm.model;
                    Checked {
                        spec: spec.clone(),
                        ok: Some(CheckedModel {
                            file: m.file.clone(),
                            model: m.name.clone(),
                            dofs: m.dof_names(),
                            inputs: m.inputs.iter().map(|i| i.name.clone()).collect(),
                            parameters: m.parameters.len(),
                            matrices: asm
                                .system
                                .matrices()
                                .into_iter()
                                .map(|(k, mat)| MatrixEntries {
                                    name: k.name().to_string(),
                                    entries: mat.entries.len(),
                                })
                                .collect(),
                            creep: m.has_creep(),
                            states: m.nstate(),
                            internal_states: m.internal_names(),
                            nonlinear_elements: nonlinear_elements(m),
                            warnings: m.warnings.clone(),
                        }),
                        error: None,
                    }
                }
                Err(e) => Checked { spec: spec.clone(), ok: None, error: Some(e.to_string()) },
            }
        })
        .collect();
    let failed = models.iter().filter(|m| m.ok.is_none()).count();
    finish("check", Check { models, failed })
}
