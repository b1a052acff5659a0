//! `rail contact`: wheel-rail contact geometry from profiles (Delta r(y),
//! contact angles, roll, contact-point jumps, EN 15302 conicity) with
//! plots, JSON (SI), arrays, CSV (mm) and model-parameter lines
//! (`rail_core::jobs::contact`).

use anyhow::Context as _;
use clap::Args;
use rail_core::inputs::profile::report::ContactRequest;
use rail_core::inputs::profile::{ProfileOptions, RollMode, TrackGeometry, WheelsetGeometry};
use rail_core::units::{parse_length, parse_length_range, parse_ratio};
use std::path::PathBuf;

#[derive(Args, Clone)]
pub struct ContactArgs {
    /// Wheel profile: a built-in name (s1002, circ_r100) or a file (SIMPACK
    /// .prw, or two-column text/CSV "y z" in mm, y towards the field side,
    /// z down, origin on the tape circle).
    wheel: String,
    /// Rail profile: a built-in name (uic60, circ_r300) or a file (.prr or
    /// two-column text/CSV).
    rail: String,
    /// Track gauge, measured --gauge-height below the top of rail.
    #[arg(long, default_value = "1435mm")]
    gauge: String,
    /// Depth below the top of rail at which the gauge is measured (14 mm for
    /// standard gauge, EN 13848-1).
    #[arg(long, default_value = "14mm")]
    gauge_height: String,
    /// Rail inclination towards the track centre (1:40, 1:20, 0).
    #[arg(long, default_value = "1:40")]
    inclination: String,
    /// Inclination already contained in the rail file (the built-in uic60 is
    /// canted 1:40); default: upright for files.
    #[arg(long)]
    rail_cant: Option<String>,
    /// Flange-back (back-to-back) distance of the wheelset.
    #[arg(long, default_value = "1360mm")]
    back_to_back: String,
    /// Flange-back position in the wheel profile's coordinates, if the
    /// profile does not know it (S1002: -70 mm).
    #[arg(long, default_value = "-70mm", allow_hyphen_values = true)]
    flange_back: String,
    /// Nominal rolling radius at the wheel profile's origin (both wheels).
    #[arg(long, default_value = "460mm")]
    radius: String,
    /// Another wheel profile on the left wheel (negative y).
    #[arg(long)]
    left_wheel: Option<String>,
    /// Another wheel profile on the right wheel (positive y).
    #[arg(long)]
    right_wheel: Option<String>,
    /// Another rail profile on the left rail.
    #[arg(long)]
    left_rail: Option<String>,
    /// Another rail profile on the right rail.
    #[arg(long)]
    right_rail: Option<String>,
    /// Nominal rolling radius of the left wheel (default --radius).
    #[arg(long)]
    left_radius: Option<String>,
    /// Nominal rolling radius of the right wheel (default --radius).
    #[arg(long)]
    right_radius: Option<String>,
    /// The wheelset roll: equilibrium (solved so that both wheels touch) or
    /// zero (held, each wheel on its own rail: the convention of the
    /// EN 15302 Annex E reference Delta r functions).
    #[arg(long, default_value = "equilibrium")]
    roll: String,
    /// Amplitude for the model parameters (lambda_e, sigma, epsilon, ...).
    #[arg(long, default_value = "3mm")]
    amplitude: String,
    /// Amplitudes of the conicity table: a list (1mm,2mm) or a range
    /// START:STOP:STEP with a unit (1:7.5:0.1mm).
    #[arg(long, default_value = "1:6:1mm")]
    amplitudes: String,
    /// Lateral shifts from -SHIFT to +SHIFT.
    #[arg(long, default_value = "12mm")]
    shift: String,
    /// Number of lateral shifts.
    #[arg(long, default_value_t = 2001)]
    points: usize,
    /// Spline smoothing parameter for measured profiles, mm^3 (0: interpolate).
    #[arg(long, default_value_t = 0.0)]
    smoothing: f64,
    /// Mirror the profile files' y axis (a file with y towards the track centre).
    #[arg(long)]
    mirror_y: bool,
    /// Mirror the profile files' z axis (a file with z upwards, such as the
    /// EN 15302 reference profiles).
    #[arg(long)]
    mirror_z: bool,
    /// Length unit of two-column profile files (default mm; SIMPACK files
    /// carry their own).
    #[arg(long)]
    unit: Option<String>,
    /// Print JSON (all shifts, jumps, conicity, parameters; SI units).
    #[arg(long, conflicts_with_all = ["csv", "toml"])]
    json: bool,
    /// Print one CSV row per shift.
    #[arg(long, conflicts_with = "toml")]
    csv: bool,
    /// Print model parameter lines (lambda_e, sigma, epsilon, ...) with their source.
    #[arg(long)]
    toml: bool,
    /// Folder for the SVG plots and contact.csv.
    #[arg(long, default_value = "out/contact")]
    out: PathBuf,
    /// Also write the plots as PNG beside the SVG (embedded font).
    #[arg(long)]
    png: bool,
    #[command(flatten)]
    export: super::common::ExportArgs,
}

fn mm(s: &str) -> anyhow::Result<f64> {
    parse_length(s).map(|m| m * 1000.0).map_err(anyhow::Error::msg)
}

/// Runs `rail contact`.
pub fn run(a: &ContactArgs) -> anyhow::Result<()> {
    let profile = ProfileOptions {
        length_unit_mm: a.unit.as_deref().map(mm).transpose()?,
        mirror_y: a.mirror_y,
        mirror_z: a.mirror_z,
        smoothing: a.smoothing,
        rail_cant: a.rail_cant.as_deref().map(parse_ratio).transpose().map_err(anyhow::Error::msg)?.map(f64::atan),
        ..ProfileOptions::default()
    };
    let radius = mm(&a.radius)?;
    let side_radius = |r: &Option<String>| r.as_deref().map_or(Ok(radius), mm);
    let roll = match a.roll.trim() {
        "equilibrium" => RollMode::Equilibrium,
        "zero" => RollMode::Zero,
        r => anyhow::bail!("--roll '{r}': expected 'equilibrium' or 'zero'"),
    };
    let amplitudes = parse_length_range(&a.amplitudes)
        .map_err(|e| anyhow::anyhow!("--amplitudes: {e}"))?
        .into_iter()
        .map(|m| m * 1000.0)
        .collect();
    let req = ContactRequest {
        wheel: a.wheel.clone(),
        rail: a.rail.clone(),
        side_wheel: [a.left_wheel.clone(), a.right_wheel.clone()],
        side_rail: [a.left_rail.clone(), a.right_rail.clone()],
        roll,
        amplitudes,
        base: None,
        profile,
        track: TrackGeometry {
            gauge: mm(&a.gauge)?,
            gauge_height: mm(&a.gauge_height)?,
            inclination: parse_ratio(&a.inclination).map_err(anyhow::Error::msg)?.atan(),
        },
        wheelset: WheelsetGeometry {
            back_to_back: mm(&a.back_to_back)?,
            flange_back: mm(&a.flange_back)?,
            nominal_radius: [side_radius(&a.left_radius)?, side_radius(&a.right_radius)?],
        },
        shift: mm(&a.shift)?,
        points: a.points,
        amplitude: mm(&a.amplitude)?,
    };
    let c = rail_core::jobs::contact::run(&req)?;
    let report = &c.report;
    let plots = rail_core::report::figures::write_all(&a.out, rail_core::report::figures::contact(&c), a.png)?;
    let csv = report.csv();
    let csv_path = a.out.join("contact.csv");
    std::fs::write(&csv_path, &csv).with_context(|| format!("cannot write '{}'", csv_path.display()))?;
    a.export.write(&c)?;
    if a.json {
        super::common::print_json(&c)?;
    } else if a.csv {
        print!("{csv}");
    } else if a.toml {
        print!("{}", report.toml());
    } else {
        print!("{}", report.text(&plots));
        println!("  wrote {}", csv_path.display());
    }
    Ok(())
}
