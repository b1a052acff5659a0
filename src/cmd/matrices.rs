//! `rail matrices`: the system matrices at a speed, numeric or symbolic
//! (`rail_core::jobs::matrices`).

use super::common::{prepare, print_json, speed, ExportArgs, ModelArgs};
use rail_core::jobs::matrices;

/// Arguments of `rail matrices`.
#[derive(clap::Args, Clone)]
pub struct MatricesArgs {
    #[command(flatten)]
    m: ModelArgs,
    /// Speed with a unit, e.g. 30km/h or 8.33m/s.
    #[arg(long, allow_hyphen_values = true)]
    speed: String,
    /// Print JSON (SI units, row-major).
    #[arg(long)]
    json: bool,
    /// Print the symbolic entries instead of numbers.
    #[arg(long, conflicts_with = "json")]
    symbolic: bool,
    #[command(flatten)]
    export: ExportArgs,
}

/// Runs `rail matrices`.
pub fn run(a: &MatricesArgs) -> anyhow::Result<()> {
    let v = speed("--speed", &a.speed)?;
    rail_core::model::Model::check_speed(v)?;
    let (asm, p) = prepare(&a.m)?;
    if a.symbolic {
        let s = matrices::symbolic(&asm)?;
        let mut current = "";
        for e in &s.entries {
            if e.matrix != current {
                println!("{}:", e.matrix);
                current = &e.matrix;
            }
            println!("  [{}, {}] = {}", e.row, e.column, e.expression);
        }
        return Ok(());
    }
    let r = matrices::run(&asm, &p, v)?;
    a.export.write(&r)?;
    if a.json {
        return print_json(&r);
    }
    println!("model {} at {:.3} m/s ({:.1} km/h); DOFs: {}", r.about.model, v, v * 3.6, r.dofs.join(" "));
    for (name, mat) in [
        ("M", &r.m),
        ("K_suspension", &r.k_suspension),
        ("C_suspension", &r.c_suspension),
        ("K", &r.k),
        ("C", &r.c),
        ("B", &r.b),
    ] {
        let m = rail_core::nalgebra::DMatrix::from_fn(mat.len(), mat.first().map_or(0, |x| x.len()), |i, j| mat[i][j]);
        println!("{name} ={m:.4e}");
    }
    Ok(())
}
