//! `rail hunting`: the nonlinear critical speed by the ramp method and its
//! bifurcation diagram, beside the linear critical speed
//! (`rail_core::simulate::job::hunting`).

use super::common::{prepare, ModelArgs};
use super::simulate::ContactArgs;
use clap::Args;
use rail_core::simulate::job::{self, HuntingJob};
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
    #[command(flatten)]
    contact: ContactArgs,
}

/// Runs `rail hunting`.
pub fn run(a: &HuntingArgs) -> anyhow::Result<()> {
    let (asm, p) = prepare(&a.m)?;
    let v0 = parse_speed(&a.from).map_err(|e| anyhow::anyhow!("--from: {e}"))?;
    let v1 = parse_speed(&a.to).map_err(|e| anyhow::anyhow!("--to: {e}"))?;
    let rate = parse_speed(&a.ramp_rate).map_err(|e| anyhow::anyhow!("--ramp-rate: {e}"))?;
    let run = a.contact.run(&asm, &p, 5e-3)?;
    let ramp = RampSpec {
        v_start: v0,
        v_end: v1,
        deceleration: rate,
        disturbance_m: a.disturbance,
        window_s: a.window,
        update_s: 0.05,
        threshold_fraction: a.threshold,
    };
    let r = job::hunting(&HuntingJob {
        asm: &asm,
        params: &p,
        run,
        ramp,
        linear_step_m_s: 5.0 / 3.6,
        out_dir: Some(&a.out),
        png: a.png,
    })?;
    println!(
        "model {}: ramp {:.1} -> {:.1} km/h at {:.2} km/h per s, mu = {}, contact half-distance {} m, normal load {} N{}",
        asm.model.name,
        v0 * 3.6,
        v1 * 3.6,
        rate * 3.6,
        run.options.mu,
        run.options.contact_half_distance_m,
        run.options.normal_load_n,
        match run.options.flange {
            Some(f) => format!(", flange: clearance {} m, stiffness {} N/m", f.clearance_m, f.stiffness_n_per_m),
            None => ", no flange contact".into(),
        }
    );
    match r.linear_critical_m_s {
        Some(v) => println!("linear critical speed: {:.1} km/h", v * 3.6),
        None => println!("linear critical speed: none between {:.1} and {:.1} km/h", v1 * 3.6, v0 * 3.6),
    }
    match r.ramp.critical_speed_m_s {
        Some(v) => println!(
            "nonlinear critical speed (ramp): {:.1} km/h (amplitude below {} x the peak {:.2} mm)",
            v * 3.6,
            a.threshold,
            r.ramp.peak_amplitude_m * 1e3
        ),
        None => println!(
            "nonlinear critical speed (ramp): not found (peak amplitude {:.3} mm; the limit cycle did not die on the ramp, or never formed)",
            r.ramp.peak_amplitude_m * 1e3
        ),
    }
    let st = r.ramp.stats;
    println!("integration: {} steps ({} rejected), {} LU, {:.2} s", st.steps, st.rejected, st.lu, r.seconds);
    for f in &r.files {
        println!("wrote {}", f.display());
    }
    Ok(())
}
