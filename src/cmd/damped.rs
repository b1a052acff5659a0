//! `rail damped`: every damped mode of a model at one speed
//! (`rail_core::jobs::damped`). Any model, with or without creep.

use super::common::{prepare, print_json, speed, ExportArgs, ModelArgs};
use super::stability::{kmh, zeta_text};
use rail_core::jobs::damped::{DampedMode, ModeSummary};

/// Arguments of `rail damped`.
#[derive(clap::Args, Clone)]
pub struct DampedArgs {
    #[command(flatten)]
    m: ModelArgs,
    /// Speed with a unit, e.g. 120km/h or 33.3m/s.
    #[arg(long, allow_hyphen_values = true)]
    speed: String,
    /// Print JSON instead of a table.
    #[arg(long)]
    json: bool,
    #[command(flatten)]
    export: ExportArgs,
}

/// One row of a mode table.
pub(crate) fn mode_row(k: usize, m: &ModeSummary) -> String {
    let tag = if m.neutral { "  (neutral)" } else { "" };
    format!(
        "{:>4}  {:>9.3}  {:>10}  {:>11.4e} {:>+11.4e}i  {}{}",
        k + 1,
        m.frequency_hz,
        zeta_text(m.damping_ratio),
        m.eigenvalue.0.re,
        m.eigenvalue.0.im,
        m.label,
        tag
    )
}

/// The header of a mode table.
pub(crate) fn mode_header() -> String {
    format!("{:>4}  {:>9}  {:>10}  {:>24}  mode", "#", "f [Hz]", "zeta", "lambda [1/s]")
}

fn print_modes(modes: &[DampedMode], names: &[String]) {
    println!("{}", mode_header());
    for (k, m) in modes.iter().enumerate() {
        let s = ModeSummary {
            eigenvalue: m.eigenvalue,
            frequency_hz: m.frequency_hz,
            damping_ratio: m.damping_ratio,
            label: m.label.clone(),
            neutral: m.neutral,
        };
        println!("{}", mode_row(k, &s));
        let cells: Vec<String> = m
            .shape
            .iter()
            .zip(names)
            .filter(|(z, _)| z.0.norm() >= 0.05)
            .map(|(z, n)| format!("{n} {:.3}/{:+.0}deg", z.0.norm(), z.0.arg().to_degrees()))
            .collect();
        println!("        shape (|u| >= 0.05 of the unit vector, magnitude/phase): {}", cells.join(", "));
    }
}

/// Runs `rail damped`.
pub fn run(a: &DampedArgs) -> anyhow::Result<()> {
    let v = speed("--speed", &a.speed)?;
    let (asm, p) = prepare(&a.m)?;
    let r = rail_core::jobs::damped::run(&asm, &p, v)?;
    a.export.write(&r)?;
    if a.json {
        return print_json(&r);
    }
    let creep = if r.creep { "" } else { " (no creep terms: the modes do not depend on the speed)" };
    println!("model {}: {} DOFs, damped modes at {:.2} km/h ({v:.4} m/s){creep}", r.about.model, r.dofs.len(), kmh(v));
    println!(
        "{} (state matrix A(v)); largest relative eigenvector residual {:.1e}; \
         zeta = -Re(lambda)/|lambda|, f = Im(lambda)/2 pi",
        if r.unstable { "UNSTABLE" } else { "stable" },
        r.max_relative_residual
    );
    println!();
    print_modes(&r.modes, &r.dofs);
    Ok(())
}
