//! `rail check`: validate model files, print their DOFs and matrix sizes
//! (`rail_core::jobs::check`).

use super::common::print_json;

/// Arguments of `rail check`.
#[derive(clap::Args, Clone)]
pub struct CheckArgs {
    /// Model files (or built-in names).
    #[arg(required = true)]
    models: Vec<String>,
    /// Print JSON instead of text.
    #[arg(long)]
    json: bool,
}

/// Runs `rail check`.
pub fn run(a: &CheckArgs) -> anyhow::Result<()> {
    let r = rail_core::jobs::check::run(&a.models)?;
    if a.json {
        print_json(&r)?;
    } else {
        for c in &r.models {
            match (&c.ok, &c.error) {
                (Some(m), _) => {
                    println!(
                        "{}: ok: model '{}', {} DOFs, {} input(s), {} parameters",
                        m.file,
                        m.model,
                        m.dofs.len(),
                        m.inputs.len(),
                        m.parameters
                    );
                    println!("  DOFs:   {}", m.dofs.join(" "));
                    if !m.inputs.is_empty() {
                        println!("  inputs: {}", m.inputs.join(" "));
                    }
                    println!(
                        "  M, K_suspension, C_suspension, K_contact, C_contact: {n}x{n}; B, B_rate: {n}x{ni}",
                        n = m.dofs.len(),
                        ni = m.inputs.len()
                    );
                    for e in &m.matrices {
                        println!("  {:<13} {} structurally non-zero entries", e.name, e.entries);
                    }
                    println!("  creep terms: {}", if m.creep { "yes (speed-dependent)" } else { "none" });
                    if !m.internal_states.is_empty() {
                        println!(
                            "  internal states: {} (x = [q; q'; z], {} states): {}",
                            m.internal_states.len(),
                            m.states,
                            m.internal_states.join(" ")
                        );
                    }
                    for e in &m.nonlinear_elements {
                        let s = if e.copies == 1 { "y" } else { "ies" };
                        println!("  nonlinear: {} '{}' ({} cop{s})", e.kind, e.name, e.copies);
                    }
                    for w in &m.warnings {
                        println!("  warning: {w}");
                    }
                }
                (None, e) => eprintln!("error: {}", e.as_deref().unwrap_or("unknown")),
            }
        }
    }
    if r.failed > 0 {
        anyhow::bail!("{} of {} model(s) failed", r.failed, r.models.len());
    }
    Ok(())
}
