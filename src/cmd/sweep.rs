//! `rail sweep`: RMS response and ride indices versus speed
//! (`rail_core::jobs::sweep`).

use super::common::{print_json, progress_bar, ExportArgs};
use super::response::{header, unit_words, ResponseArgs};
use clap::Args;
use rail_core::report::csv;
use rail_core::response::G;
use rail_core::units::parse_speed_range;

#[derive(Args, Clone)]
pub struct SweepCmd {
    #[command(flatten)]
    a: ResponseArgs,
    /// Speeds: START:STOP:STEP with a unit (10:120:10km/h) or a list.
    #[arg(long, default_value = "10:120:10km/h")]
    speeds: String,
    /// Print CSV.
    #[arg(long, conflicts_with = "json")]
    csv: bool,
    /// Print JSON.
    #[arg(long)]
    json: bool,
    #[command(flatten)]
    export: ExportArgs,
}

/// Runs `rail sweep`.
pub fn run(c: &SweepCmd) -> anyhow::Result<()> {
    let speeds = parse_speed_range(&c.speeds).map_err(anyhow::Error::msg)?;
    let (asm, p, pr) = c.a.prepare()?;
    let pb = progress_bar(speeds.len(), "sweep", "speeds");
    let r = rail_core::jobs::sweep::run(&asm, &p, &pr, &speeds, &|| pb.inc(1))?;
    pb.finish_and_clear();
    c.export.write(&r)?;
    if c.json {
        return print_json(&r);
    }
    let (du, df, au) = unit_words(r.rotation);
    let n = r.speeds_m_s.len();
    if c.csv {
        // The JSON's fields; speeds in km/h as given, the displacement in
        // the display unit, each named in its header.
        let vu = format!("{}/s", r.output_unit);
        println!(
            "{}",
            csv::header(&[
                ("speed", "km/h"),
                ("stable", ""),
                ("rms_displacement", du),
                ("rms_velocity", vu.as_str()),
                ("rms_acceleration", au),
                ("a_w", "m/s^2"),
                ("sperling_wz", ""),
            ])
        );
        let opt = |x: Option<f64>| x.map(|x| format!("{x:e}")).unwrap_or_default();
        for k in 0..n {
            let kmh = csv::display(r.speeds_m_s[k] * 3.6);
            if r.stable[k] {
                println!(
                    "{kmh},true,{},{},{},{},{}",
                    opt(r.rms_displacement[k].map(|x| x * df)),
                    opt(r.rms_velocity[k]),
                    opt(r.rms_acceleration[k]),
                    opt(r.a_w_m_s2[k]),
                    opt(r.sperling_wz[k])
                );
            } else {
                println!("{kmh},false,,,,,");
            }
        }
        return Ok(());
    }
    println!("{}", header(&r.about.model, &pr));
    println!("RMS over {}-{} Hz", r.band_hz[0], r.band_hz[1]);
    println!(
        "{:>8}  {:>12}  {:>12}  {:>10}  {:>10}  {:>7}",
        "km/h",
        format!("disp [{du}]"),
        format!("acc [{au}]"),
        "acc [g]",
        r.weighting.as_ref().map(|w| format!("a_{} [m/s^2]", w.to_lowercase())).unwrap_or_else(|| "a_w".into()),
        "Wz"
    );
    for k in 0..n {
        let kmh = r.speeds_m_s[k] * 3.6;
        match (r.rms_displacement[k], r.rms_acceleration[k]) {
            (Some(d), Some(a)) => println!(
                "{:>8.1}  {:>12.4}  {:>12.4e}  {:>10}  {:>10}  {:>7}",
                kmh,
                d * df,
                a,
                if r.rotation { "-".into() } else { format!("{:.3e}", a / G) },
                r.a_w_m_s2[k].map(|x| format!("{x:.3e}")).unwrap_or_else(|| "-".into()),
                r.sperling_wz[k].map(|w| format!("{w:.3}")).unwrap_or_else(|| "-".into())
            ),
            _ => println!("{kmh:>8.1}  unstable: no stationary random response (least-damped mode has zeta <= 0)"),
        }
    }
    Ok(())
}
