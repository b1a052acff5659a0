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
