//! `rail codegen`: the Rust that `#[derive(RailModel)]` generates
//! (`rail_core::jobs::codegen`).

use super::common::load;

/// Arguments of `rail codegen`.
#[derive(clap::Args, Clone)]
pub struct CodegenArgs {
    /// Model file, or the name of a built-in model.
    model: Option<String>,
    /// Name of the struct (default: the model name in CamelCase).
    #[arg(long)]
    name: Option<String>,
}

/// Runs `rail codegen`.
pub fn run(a: &CodegenArgs) -> anyhow::Result<()> {
    let model = load(a.model.as_deref())?;
    let r = rail_core::jobs::codegen::run(&model, a.name.as_deref())?;
    println!("pub struct {};\n\n{}", r.type_name, r.code);
    Ok(())
}
