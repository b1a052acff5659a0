//! `rail codegen`: the Rust that `#[derive(RailModel)]` generates.

use super::{finish, JobError};
use crate::model::Model;
use serde::Serialize;

/// The result of `rail codegen`.
#[derive(Clone, Debug, Serialize)]
pub struct Codegen {
    /// The model's name.
    pub model: String,
    /// The struct name the code is generated for.
    pub type_name: String,
    /// The generated code (the derive's expansion, without the struct).
    pub code: String,
}

/// The generated code of `model` for a struct named `name` (default: the
/// model name in CamelCase; a given name is checked).
pub fn run(model: &Model, name: Option<&str>) -> Result<Codegen, JobError> {
    let type_name = match name {
        Some(n) => {
            crate::codegen::check_type_name(n).map_err(|m| JobError::Spec(format!("--name: {m}")))?;
            n.to_string()
        }
        None => crate::codegen::type_name_for(&model.name),
    };
    let code = crate::codegen::generate(model, &type_name)?;
    finish("codegen", Codegen { model: model.name.clone(), type_name, code })
}
