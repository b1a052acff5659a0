//! `rail modes`: natural frequencies and mode shapes of (M, K_suspension)
//! (`rail_core::jobs::modes`), as a table, JSON or arrays.

use super::common::{prepare, print_json, ExportArgs, ModelArgs};
use rail_core::jobs::modes::{self, Modes};

/// Arguments of `rail modes`.
#[derive(clap::Args, Clone)]
pub struct ModesArgs {
    #[command(flatten)]
    m: ModelArgs,
    /// Print JSON instead of a table.
    #[arg(long)]
    json: bool,
    #[command(flatten)]
    export: ExportArgs,
}

/// Runs `rail modes`.
pub fn run(a: &ModesArgs) -> anyhow::Result<()> {
    let (asm, p) = prepare(&a.m)?;
    let r = modes::run(&asm, &p)?;
    a.export.write(&r)?;
    if a.json {
        return print_json(&r);
    }
    print!("{}", text(&r, asm.model.ndof()));
    Ok(())
}

/// The mode table of `rail modes` (and of `rail analyze`).
pub(crate) fn text(r: &Modes, ndof: usize) -> String {
    use std::fmt::Write as _;
    let mut o = String::new();
    let _ = writeln!(o, "model {}: {ndof} DOFs, {} rigid-body mode(s)", r.about.model, r.rigid_count);
    if let Some(d) = &r.description {
        let _ = writeln!(o, "  {d}");
    }
    if r.statically_unstable_count > 0 {
        let _ = writeln!(
            o,
            "  {} statically unstable mode(s): omega^2 < 0 (a negative stiffness wins), imaginary frequency f = i sqrt(-omega^2)/(2 pi); the motion grows as e^(2 pi |f| t)",
            r.statically_unstable_count
        );
    }
    let _ = writeln!(o);
    match &r.reference {
        Some(_) => {
            let _ = writeln!(o, "{:>4}  {:>11}  {:>9}  {:>6}  mode", "#", "f [Hz]", "ref [Hz]", "diff");
        }
        None => {
            let _ = writeln!(o, "{:>4}  {:>11}  mode", "#", "f [Hz]");
        }
    }
    for (i, m) in r.modes.iter().enumerate() {
        let f = m.frequency_hz.unwrap_or(0.0);
        let fs = match m.imaginary_frequency_hz {
            Some(fi) => format!("{fi:.3}i"),
            None if m.rigid => "0 (rigid)".to_string(),
            None => format!("{f:.3}"),
        };
        if r.reference.is_some() {
            let (rs, ds) = match m.reference_hz {
                Some(x) => (format!("{x:.2}"), format!("{:+.0}%", (f / x - 1.0) * 100.0)),
                None => ("-".into(), "".into()),
            };
            let _ = writeln!(o, "{:>4}  {:>11}  {:>9}  {:>6}  {}", i + 1, fs, rs, ds, m.label);
        } else {
            let _ = writeln!(o, "{:>4}  {:>11}  {}", i + 1, fs, m.label);
        }
    }
    if let Some(rf) = &r.reference {
        let _ = writeln!(
            o,
            "\nref: {}; paired in ascending order by least |ln(f/ref)|, no pair beyond a factor of 3.",
            rf.source
        );
        if !rf.unpaired_hz.is_empty() {
            let u: Vec<String> = rf.unpaired_hz.iter().map(|x| format!("{x:.2}")).collect();
            let _ = writeln!(o, "ref values with no computed counterpart: {}", u.join(", "));
        }
    }
    let _ = writeln!(
        o,
        "max relative eigen residual ||K phi - w^2 M phi|| / (||K|| ||phi||) = {:.1e}",
        r.max_relative_residual
    );
    let _ = writeln!(
        o,
        "rigid: omega^2 < {:.0e} x max omega^2; labels: DOFs holding most of the kinetic energy",
        r.rigid_tolerance
    );
    o
}
