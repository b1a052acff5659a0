//! `rail hunting`: the nonlinear critical speed by the ramp method and its
//! bifurcation diagram, beside the linear critical speed
//! (`rail_core::jobs::hunting`).

use super::common::{prepare, print_json, ExportArgs, ModelArgs};
use super::simulate::ContactArgs;
use clap::Args;
use rail_core::jobs::hunting::{self, Request};
use rail_core::simulate::nonlinear::RampSpec;
use rail_core::units::parse_speed;
use std::path::PathBuf;

#[derive(Args, Clone)]
pub struct HuntingArgs {
    #[command(flatten)]
    m: ModelArgs,
    /// Start speed of the ramp (above the linear critical speed).
    #[arg(long = "from")]
    from: String,
    /// End speed of the ramp.
    #[arg(long = "to")]
    to: String,
    /// Speed lost per second, with a unit (e.g. 1km/h).
    #[arg(long, default_value = "1km/h")]
    ramp_rate: String,
    /// Initial lateral displacement of the first wheelset [m].
    #[arg(long, default_value_t = 3e-3)]
    disturbance: f64,
    /// Amplitude window [s].
    #[arg(long, default_value_t = 2.0)]
    window: f64,
    /// The limit cycle is dead below this fraction of the peak amplitude.
    #[arg(long, default_value_t = 0.1)]
    threshold: f64,
    /// Folder for bifurcation.csv and bifurcation.svg.
    #[arg(long, default_value = "out/hunting")]
    out: PathBuf,
    /// Also write the plots as PNG beside the SVG (embedded font).
    #[arg(long)]
    png: bool,
    /// Print JSON.
    #[arg(long)]
    json: bool,
    #[command(flatten)]
    contact: ContactArgs,
    #[command(flatten)]
    export: ExportArgs,
}

/// Runs `rail hunting`.
pub fn run(a: &HuntingArgs) -> anyhow::Result<()> {
    let (asm, p) = prepare(&a.m)?;
    let v0 = parse_speed(&a.from).map_err(|e| anyhow::anyhow!("--from: {e}"))?;
    let v1 = parse_speed(&a.to).map_err(|e| anyhow::anyhow!("--to: {e}"))?;
    let rate = parse_speed(&a.ramp_rate).map_err(|e| anyhow::anyhow!("--ramp-rate: {e}"))?;
    let ramp = RampSpec {
        v_start: v0,
        v_end: v1,
        deceleration: rate,
        disturbance_m: a.disturbance,
        window_s: a.window,
        update_s: 0.05,
        threshold_fraction: a.threshold,
    };
    let r = hunting::run(&asm, &p, &Request { ramp, contact: a.contact.contact(), linear_step_m_s: 5.0 / 3.6 })?;
    a.export.write(&r)?;
    std::fs::create_dir_all(&a.out).map_err(|e| anyhow::anyhow!("cannot create '{}': {e}", a.out.display()))?;
    let csv = a.out.join("bifurcation.csv");
    std::fs::write(&csv, rail_core::report::csv::bifurcation(&r))
        .map_err(|e| anyhow::anyhow!("cannot write '{}': {e}", csv.display()))?;
    let mut files = vec![csv];
    files.extend(rail_core::report::figures::write_all(
        &a.out,
        vec![("bifurcation.svg".into(), rail_core::report::figures::bifurcation(&r))],
        a.png,
    )?);
    if a.json {
        return print_json(&r);
    }
    println!(
        "model {}: ramp {:.1} -> {:.1} km/h at {:.2} km/h per s, mu = {}, contact half-distance {} m, normal load {} N{}",
        r.about.model,
        v0 * 3.6,
        v1 * 3.6,
        rate * 3.6,
        r.mu,
        r.contact_half_distance_m,
        r.normal_load_n,
        match (r.flange_clearance_m, r.flange_stiffness_n_m) {
            (Some(c), Some(k)) => format!(", flange: clearance {c} m, stiffness {k} N/m"),
            _ => ", no flange contact".into(),
        }
    );
    match r.linear_critical_speed_m_s {
        Some(v) => println!("linear critical speed: {:.1} km/h", v * 3.6),
        None => println!("linear critical speed: none between {:.1} and {:.1} km/h", v1 * 3.6, v0 * 3.6),
    }
    match r.nonlinear_critical_speed_m_s {
        Some(v) => println!(
            "nonlinear critical speed (ramp): {:.1} km/h (amplitude below {} x the peak {:.2} mm)",
            v * 3.6,
            a.threshold,
            r.peak_amplitude_m * 1e3
        ),
        None => println!(
            "nonlinear critical speed (ramp): not found (peak amplitude {:.3} mm; the limit cycle did not die on the ramp, or never formed)",
            r.peak_amplitude_m * 1e3
        ),
    }
    println!("integration: {} steps ({} rejected), {} LU, {:.2} s", r.steps, r.rejected, r.lu, r.seconds);
    for f in &files {
        println!("wrote {}", f.display());
    }
    Ok(())
}
