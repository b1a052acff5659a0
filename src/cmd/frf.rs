//! `rail frf`: one receptance (output per unit track input) over a
//! frequency band at one speed (`rail_core::jobs::frf`): a table, CSV or
//! JSON and a Bode plot.

use super::common::{prepare, print_json, speed, ExportArgs, ModelArgs};
use clap::Args;
use rail_core::jobs::frf::{self, Request};
use rail_core::report::figures::bode;
use rail_core::report::plot::write_image;
use std::fmt::Write as _;
use std::path::PathBuf;

#[derive(Args, Clone)]
pub struct FrfArgs {
    #[command(flatten)]
    m: ModelArgs,
    /// Speed with a unit, e.g. 30km/h.
    #[arg(long)]
    speed: String,
    /// Track input: its name (w1.u) or the body that carries it (w1).
    #[arg(long)]
    input: String,
    /// Output: a declared [[output]] name, a DOF (c.y) or a point
    /// BODY.AXIS@X,Y,Z [m, model frame]; default: the model's default output.
    #[arg(long)]
    output: Option<String>,
    /// Lowest frequency [Hz] (> 0); a number in Hz or with a unit (0.1Hz).
    #[arg(long, default_value_t = 0.1, value_parser = super::common::hz)]
    f_min: f64,
    /// Highest frequency [Hz]; a number in Hz or with a unit (50Hz).
    #[arg(long, default_value_t = 50.0, value_parser = super::common::hz)]
    f_max: f64,
    /// Frequencies, log spaced.
    #[arg(long, default_value_t = 600)]
    points: usize,
    /// Print CSV (f, magnitude, phase, real, imaginary).
    #[arg(long, conflicts_with = "json")]
    csv: bool,
    /// Print JSON.
    #[arg(long)]
    json: bool,
    /// Bode plot file (SVG).
    #[arg(long, default_value = "out/frf/frf.svg")]
    plot: PathBuf,
    /// Also write the plot as PNG (same name, .png), rendered with the embedded font.
    #[arg(long)]
    png: bool,
    #[command(flatten)]
    export: ExportArgs,
}

/// Runs `rail frf`.
pub fn run(a: &FrfArgs) -> anyhow::Result<()> {
    let v = speed("--speed", &a.speed)?;
    if !(v > 0.0) {
        anyhow::bail!("--speed {}: the speed must be > 0", a.speed);
    }
    let (asm, p) = prepare(&a.m)?;
    let req = Request {
        speed_m_s: v,
        input: a.input.clone(),
        output: a.output.clone(),
        band_hz: (a.f_min, a.f_max, a.points),
        frequencies_hz: None,
    };
    let r = frf::run(&asm, &p, &req)?;
    a.export.write(&r)?;
    let h: Vec<_> = r.h.iter().map(|z| z.0).collect();
    let title = format!("{}: receptance {} / {} at {:.1} km/h", r.about.model, r.output, r.input, v * 3.6);
    let svg = bode(&title, &r.f_hz, &h, &r.unit)?;
    if let Some(dir) = a.plot.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|x| anyhow::anyhow!("cannot create '{}': {x}", dir.display()))?;
    }
    write_image(&svg, &a.plot, a.png).map_err(|(path, m)| anyhow::anyhow!("cannot write '{path}': {m}"))?;
    if a.csv {
        let u = r.unit.as_str();
        let mut s =
            rail_core::report::csv::header(&[("f", "Hz"), ("magnitude", u), ("phase", "deg"), ("re", u), ("im", u)]);
        s.push('\n');
        for (fi, z) in r.f_hz.iter().zip(&h) {
            let _ = writeln!(s, "{fi:e},{:e},{},{:e},{:e}", z.norm(), z.arg().to_degrees(), z.re, z.im);
        }
        print!("{s}");
        return Ok(());
    }
    if a.json {
        return print_json(&r);
    }
    println!("{title} [{}]", r.unit);
    println!("{:>10}  {:>12}  {:>9}", "f [Hz]", "|H|", "phase [deg]");
    for i in (0..r.f_hz.len()).step_by((r.f_hz.len() / 20).max(1)) {
        println!("{:>10.4}  {:>12.4e}  {:>9.1}", r.f_hz[i], h[i].norm(), h[i].arg().to_degrees());
    }
    if let (Some(f), Some(m)) = (r.peak_hz, r.peak_magnitude) {
        println!("largest |H| = {m:.4e} {} at {f:.3} Hz", r.unit);
    }
    println!("plot: {}", a.plot.display());
    Ok(())
}
