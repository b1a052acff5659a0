//! `rail sweep`: RMS response and ride indices versus speed.

use super::common::ExportArgs;
use super::response::{prepare_response, ride, unit_words, Prepared, ResponseArgs};
use clap::Args;
use rail_core::comfort::RideIndices;
use rail_core::report::csv;
use rail_core::response::{self, ResponseError, G};
use rail_core::units::parse_speed_range;
use serde_json::{json, Value};
use std::io::IsTerminal;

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

/// One row of a speed sweep (`None`: no stationary response, with why).
pub(crate) struct Row {
    pub(crate) v: f64,
    pub(crate) r: Result<(response::Rms, Option<RideIndices>), String>,
}

pub(crate) fn progress(n: usize, msg: &str) -> indicatif::ProgressBar {
    progress_bar(n, msg, "speeds")
}

/// A progress bar on stderr counting `unit`, hidden when stderr is not a terminal.
pub(crate) fn progress_bar(n: usize, msg: &str, unit: &str) -> indicatif::ProgressBar {
    if !std::io::stderr().is_terminal() {
        return indicatif::ProgressBar::hidden();
    }
    let pb = indicatif::ProgressBar::new(n as u64);
    if let Ok(st) =
        indicatif::ProgressStyle::with_template(&format!("{{msg}} [{{bar:30}}] {{pos}}/{{len}} {unit} {{eta}}"))
    {
        pb.set_style(st.progress_chars("=> "));
    }
    pb.set_message(msg.to_string());
    pb
}

pub(crate) fn sweep_rows(pr: &Prepared, speeds: &[f64], pb: &indicatif::ProgressBar) -> anyhow::Result<Vec<Row>> {
    if let Some(v) = speeds.iter().find(|v| !(**v > 0.0)) {
        anyhow::bail!("speed {v} m/s: speeds must be > 0");
    }
    let mut rows = Vec::new();
    // The speeds in parallel (response::analyze_speeds), in order.
    for (&v, r) in speeds.iter().zip(response::analyze_speeds(&pr.setup(), speeds, &|| pb.inc(1))) {
        let r = match r {
            Ok(r) => Ok((r.rms, ride(&pr.output, &r)?)),
            Err(x @ ResponseError::Unstable { .. }) => Err(x.to_string()),
            Err(x) => return Err(x.into()),
        };
        rows.push(Row { v, r });
    }
    Ok(rows)
}

/// The arrays of a sweep (docs/export.md): `speeds_m_s`, `stable` (1/0),
/// `rms_displacement`, `rms_velocity`, `rms_acceleration`, `a_w_m_s2`,
/// `sperling_wz` (NaN where unstable or undefined), `output`, `output_unit`, `psd`, `model`.
fn sweep_arrays(pr: &Prepared, rows: &[Row]) -> rail_core::export::Arrays {
    let col = |f: &dyn Fn(&response::Rms, &Option<RideIndices>) -> f64| -> Vec<f64> {
        rows.iter().map(|r| r.r.as_ref().map(|(rms, ri)| f(rms, ri)).unwrap_or(f64::NAN)).collect()
    };
    let mut a = rail_core::export::Arrays::new();
    a.text("model", &pr.asm.model.name)
        .text("output", &pr.output.name)
        .text("output_unit", pr.output.unit())
        .text("psd", pr.spectrum.name())
        .vector("speeds_m_s", &rows.iter().map(|r| r.v).collect::<Vec<_>>())
        .vector("stable", &rows.iter().map(|r| f64::from(u8::from(r.r.is_ok()))).collect::<Vec<_>>())
        .vector("rms_displacement", &col(&|rms, _| rms.displacement))
        .vector("rms_velocity", &col(&|rms, _| rms.velocity))
        .vector("rms_acceleration", &col(&|rms, _| rms.acceleration))
        .vector("a_w_m_s2", &col(&|_, ri| ri.map_or(f64::NAN, |r| r.a_w)))
        .vector("sperling_wz", &col(&|_, ri| ri.and_then(|r| r.wz).unwrap_or(f64::NAN)));
    a
}

/// Runs `rail sweep`.
pub fn run(c: &SweepCmd) -> anyhow::Result<()> {
    let speeds = parse_speed_range(&c.speeds).map_err(anyhow::Error::msg)?;
    let pr = prepare_response(&c.a)?;
    let pb = progress(speeds.len(), "sweep");
    let rows = sweep_rows(&pr, &speeds, &pb)?;
    pb.finish_and_clear();
    if c.export.any() {
        c.export.write(&sweep_arrays(&pr, &rows))?;
    }
    let (du, df, au) = unit_words(&pr.output);
    let weighting = rail_core::comfort::RideAxis::of(pr.output.direction).ok().map(|a| a.weighting().name);
    if c.json {
        let out: Vec<Value> = rows
            .iter()
            .map(|row| match &row.r {
                Ok((rms, ri)) => json!({"speed_m_s": row.v, "stable": true, "rms_displacement": rms.displacement, "rms_velocity": rms.velocity, "rms_acceleration": rms.acceleration, "a_w_m_s2": ri.map(|r| r.a_w), "sperling_wz": ri.and_then(|r| r.wz)}),
                Err(m) => json!({"speed_m_s": row.v, "stable": false, "message": m}),
            })
            .collect();
        let j = json!({"model": pr.asm.model.name, "output": pr.output.name, "output_unit": pr.output.unit(), "output_direction": pr.output.direction.key(), "weighting": weighting, "input": pr.input, "psd": pr.spectrum.name(),
            "psd_constants_verified": pr.spectrum.constants_verified(), "formula": pr.formula.name(), "band_hz": [pr.grid.start_hz, pr.grid.stop_hz], "rows": out});
        println!("{}", serde_json::to_string_pretty(&j)?);
        return Ok(());
    }
    if c.csv {
        // The JSON's fields; speeds in km/h as given, the displacement in
        // the display unit, each named in its header.
        let vu = format!("{}/s", pr.output.unit());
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
        for row in &rows {
            match &row.r {
                Ok((rms, ri)) => println!(
                    "{},true,{:e},{:e},{:e},{},{}",
                    csv::display(row.v * 3.6),
                    rms.displacement * df,
                    rms.velocity,
                    rms.acceleration,
                    opt(ri.map(|r| r.a_w)),
                    opt(ri.and_then(|r| r.wz))
                ),
                Err(_) => println!("{},false,,,,,", csv::display(row.v * 3.6)),
            }
        }
        return Ok(());
    }
    println!("{}", pr.header());
    println!("RMS over {}-{} Hz", pr.grid.start_hz, pr.grid.stop_hz);
    println!(
        "{:>8}  {:>12}  {:>12}  {:>10}  {:>10}  {:>7}",
        "km/h",
        format!("disp [{du}]"),
        format!("acc [{au}]"),
        "acc [g]",
        weighting.map(|w| format!("a_{} [m/s^2]", w.to_lowercase())).unwrap_or_else(|| "a_w".into()),
        "Wz"
    );
    for row in &rows {
        match &row.r {
            Ok((rms, ri)) => println!(
                "{:>8.1}  {:>12.4}  {:>12.4e}  {:>10}  {:>10}  {:>7}",
                row.v * 3.6,
                rms.displacement * df,
                rms.acceleration,
                if pr.output.rotation { "-".into() } else { format!("{:.3e}", rms.acceleration / G) },
                ri.map(|r| format!("{:.3e}", r.a_w)).unwrap_or_else(|| "-".into()),
                ri.and_then(|r| r.wz).map(|w| format!("{w:.3}")).unwrap_or_else(|| "-".into())
            ),
            Err(_) => println!(
                "{:>8.1}  unstable: no stationary random response (least-damped mode has zeta <= 0)",
                row.v * 3.6
            ),
        }
    }
    Ok(())
}

// -------------------------------------------------------------- rail analyze
