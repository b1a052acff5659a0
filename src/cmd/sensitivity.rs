//! `rail sensitivity`: ranked parameter sensitivities of the natural
//! frequencies or of the critical speed (`rail_core::jobs::sensitivity`).

use super::common::{prepare, print_json, ExportArgs, ModelArgs};
use super::stability::{kmh, DEFAULT_SPEEDS};
use clap::{Args, ValueEnum};
use rail_core::jobs::sensitivity::{self, Parameters};
use rail_core::units::parse_speed_range;

#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Of {
    /// Natural frequencies of (M, K_suspension).
    Modes,
    /// The hunting critical speed.
    CriticalSpeed,
}

#[derive(Args, Clone)]
pub struct SensitivityArgs {
    #[command(flatten)]
    m: ModelArgs,
    /// What to differentiate.
    #[arg(long, value_enum, default_value = "modes")]
    of: Of,
    /// Speed grid for the critical speed (as for `rail stability`).
    #[arg(long, default_value = DEFAULT_SPEEDS)]
    speeds: String,
    /// Parameters to list per quantity in the table (JSON lists all).
    #[arg(long, default_value_t = 8)]
    top: usize,
    /// Print JSON instead of tables.
    #[arg(long)]
    json: bool,
    #[command(flatten)]
    export: ExportArgs,
}

fn rows(
    p: &Parameters,
    ranking: &[usize],
    normalized: &[Option<f64>],
    derivative: &[Option<f64>],
    top: usize,
    what: &str,
) {
    for &j in ranking.iter().take(top) {
        let (n, v, u) = (&p.parameters[j], p.values[j].unwrap_or(f64::INFINITY), &p.units[j]);
        println!(
            "  {:<12} {:>+10.4}   {what} = {:>+11.4e}   (value {v:.5e} {u})",
            n,
            normalized[j].unwrap_or(f64::NAN),
            derivative[j].unwrap_or(f64::NAN)
        );
    }
}

/// Runs `rail sensitivity`.
pub fn run(a: &SensitivityArgs) -> anyhow::Result<()> {
    let (asm, p) = prepare(&a.m)?;
    match a.of {
        Of::Modes => {
            let s = sensitivity::frequencies(&asm, &p)?;
            a.export.write(&s)?;
            if a.json {
                return print_json(&s);
            }
            println!(
                "model {}: sensitivities of the natural frequencies of (M, K_suspension), exact symbolic derivatives",
                s.about.model
            );
            println!(
                "normalized = (p/f) df/dp [-]; df/dp in Hz per unit of p; top {} per mode; rigid modes skipped",
                a.top
            );
            if s.modes.is_empty() {
                println!("\nno flexible natural mode: every mode of (M, K_suspension) is rigid");
            }
            for m in &s.modes {
                let note = if m.cluster > 1 {
                    format!("  [cluster of {}: derivative of the cluster mean]", m.cluster)
                } else {
                    String::new()
                };
                println!("\nmode {:>2}  {:.4} Hz  {}{}", m.mode, m.frequency_hz, m.label, note);
                rows(&s.parameters, &m.ranking, &m.normalized, &m.derivative, a.top, "df/dp");
            }
            Ok(())
        }
        Of::CriticalSpeed => {
            let speeds = parse_speed_range(&a.speeds).map_err(|e| anyhow::anyhow!("--speeds: {e}"))?;
            let s = sensitivity::critical_speed(&asm, &p, &speeds)?;
            a.export.write(&s)?;
            if a.json {
                return print_json(&s);
            }
            println!(
                "model {}: critical speed {:.2} km/h ({:.4} m/s), hunting {:.3} Hz, dRe(lambda)/dv = {:.4e} 1/m",
                s.about.model,
                kmh(s.critical_speed_m_s),
                s.critical_speed_m_s,
                s.hunting_eigenvalue.0.im / (2.0 * std::f64::consts::PI),
                s.d_re_lambda_dv_per_m
            );
            println!("implicit function theorem on Re(lambda) = 0, left/right eigenvectors, exact symbolic derivatives of M, C, K");
            println!("normalized = (p/v) dv/dp [-]; dv/dp in m/s per unit of p; top {}", a.top);
            println!();
            rows(&s.parameters, &s.ranking, &s.normalized, &s.derivative, a.top, "dv/dp");
            Ok(())
        }
    }
}
