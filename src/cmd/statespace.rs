//! `rail statespace`: the first-order form x' = A x + B u + B_rate u',
//! y = C x + D u + D_rate u' at one speed (`rail_core::jobs::statespace`).

use super::common::{prepare, print_json, speed, ExportArgs, ModelArgs};

/// Arguments of `rail statespace`.
#[derive(clap::Args, Clone)]
pub struct StateSpaceArgs {
    #[command(flatten)]
    m: ModelArgs,
    /// Speed with a unit, e.g. 100km/h.
    #[arg(long, allow_hyphen_values = true)]
    speed: String,
    /// Outputs, ';'-separated or repeated: a DOF (c.y), a point
    /// (c.y@7.3,0,-0.5), vel(...) or acc(...) of either. Default: every
    /// DOF's displacement.
    #[arg(long = "outputs", alias = "output", value_delimiter = ';')]
    outputs: Vec<String>,
    /// Print JSON (SI units, row-major matrices).
    #[arg(long)]
    json: bool,
    #[command(flatten)]
    export: ExportArgs,
}

/// Runs `rail statespace`.
pub fn run(a: &StateSpaceArgs) -> anyhow::Result<()> {
    let v = speed("--speed", &a.speed)?;
    let (asm, p) = prepare(&a.m)?;
    let ss = rail_core::jobs::statespace::run(&asm, &p, v, &a.outputs)?;
    a.export.write(&ss)?;
    if a.json {
        return print_json(&ss);
    }
    println!("model {} at {:.3} m/s ({:.1} km/h)", ss.about.model, v, v * 3.6);
    println!("x' = A x + B u + B_rate u',  y = C x + D u + D_rate u',  x = [q; q'] (q in DOF order, then the rates)");
    println!("equivalent without u': z = x - B_rate u,  z' = A z + B0 u,  y = C z + D0 u + D_rate u'");
    println!(
        "A {0}x{0}, B and B_rate {0}x{1}, C {2}x{0}, D and D_rate {2}x{1}",
        ss.a.len(),
        ss.inputs.len(),
        ss.c.len()
    );
    println!("states:  {}", ss.states.join(" "));
    println!("inputs:  {}", ss.inputs.join(" "));
    let outs: Vec<String> = ss.outputs.iter().zip(&ss.output_units).map(|(o, u)| format!("{o} [{u}]")).collect();
    println!("outputs: {}", outs.join(", "));
    if !a.export.any() {
        println!("(the matrices: --json, --npz FILE or --mat FILE)");
    }
    Ok(())
}
