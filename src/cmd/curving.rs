//! `rail curving`: steady-state curving over a table of radii and speeds
//! (`rail_core::jobs::curving`, docs/curving.md): Y, Q, Y/Q against Nadal,
//! Sum Y against Prud'homme, angle of attack, lateral position, creep
//! forces, T gamma, cant deficiency and the car body's quasi-static
//! lateral acceleration; text, CSV, JSON and plots.

use super::common::{apply_creep, prepare_with, print_json, ExportArgs, ModelArgs};
use clap::Args;
use rail_core::analysis::curving::{Limits, Newton};
use rail_core::analysis::wheelrail::linear::LinearFlange;
use rail_core::inputs::geometry::ElementKind;
use rail_core::jobs::curving::{curving, CurvingJob};
use rail_core::report::curving as view;
use rail_core::units::{parse_length, parse_si, parse_speed_range, Dimension};
use std::path::PathBuf;

#[derive(Args, Clone)]
pub struct CurvingArgs {
    #[command(flatten)]
    m: ModelArgs,
    /// Curve radius with a unit (300m); repeatable, or a list (300m,500m,1km).
    #[arg(long = "radius", visible_alias = "curve")]
    radius: Vec<String>,
    /// Cant, the outer rail's height above the inner (150mm).
    #[arg(long, default_value = "0mm")]
    cant: String,
    /// The distance the cant is measured over (default: the model's
    /// rail-head distance 2 l_0).
    #[arg(long)]
    cant_base: Option<String>,
    /// Gauge widening in the curve (10mm).
    #[arg(long, default_value = "0mm")]
    gauge_widening: String,
    /// Curves to the left (default: to the right, +y).
    #[arg(long)]
    left: bool,
    /// Take the sharpest curve of a track file (radius, cant, direction,
    /// gauge widening, cant base; docs/track-file.md).
    #[arg(long)]
    track: Option<PathBuf>,
    /// Speeds: START:STOP:STEP with a unit (40:120:20km/h) or a list.
    #[arg(long, default_value = "40:120:20km/h")]
    speeds: String,
    /// Friction coefficient of the creep saturation (Shen-Hedrick-Elkins);
    /// without it the creep is linear.
    #[arg(long)]
    mu: Option<f64>,
    /// Creep-force law of every wheelset on profiles, instead of the
    /// model's `creep`: fastsim, polach, shen or linear.
    #[arg(long, value_name = "LAW")]
    creep: Option<String>,
    /// Flangeway clearance of every wheelset (9mm), with --flange-angle and
    /// --flange-stiffness (replaces the model's flange = { ... }).
    #[arg(long, value_parser = super::common::metres)]
    flange_clearance: Option<f64>,
    /// Flange angle (70deg; a bare number is rad).
    #[arg(long)]
    flange_angle: Option<String>,
    /// Flange contact stiffness (50kN/mm).
    #[arg(long, value_parser = super::common::newtons_per_metre)]
    flange_stiffness: Option<f64>,
    /// Friction coefficient in Nadal's formula (the flange contact's).
    #[arg(long, default_value_t = 0.3)]
    nadal_mu: f64,
    /// Prud'homme's factor alpha (0.85 in his formula; EN 14363: 1 for
    /// passenger vehicles, 0.85 for freight wagons).
    #[arg(long, default_value_t = 0.85)]
    prudhomme_alpha: f64,
    /// Print JSON.
    #[arg(long, conflicts_with = "csv")]
    json: bool,
    /// Print the per-wheel table as CSV.
    #[arg(long)]
    csv: bool,
    /// Write the plots (SVG) to this folder.
    #[arg(long)]
    plot: Option<PathBuf>,
    /// Also write the plots as PNG.
    #[arg(long)]
    png: bool,
    #[command(flatten)]
    export: ExportArgs,
}

fn lengths(list: &[String]) -> anyhow::Result<Vec<f64>> {
    let mut out = Vec::new();
    for item in list {
        for part in item.split(',').map(str::trim).filter(|s| !s.is_empty()) {
            out.push(parse_length(part).map_err(anyhow::Error::msg)?);
        }
    }
    Ok(out)
}

/// Runs `rail curving`.
pub fn run(a: &CurvingArgs) -> anyhow::Result<()> {
    let (asm, p) = prepare_with(&a.m, |m| apply_creep(m, a.creep.as_deref()))?;
    let mut radii = lengths(&a.radius)?;
    let mut cant = parse_length(&a.cant).map_err(anyhow::Error::msg)?;
    let mut widening = parse_length(&a.gauge_widening).map_err(anyhow::Error::msg)?;
    let mut right = !a.left;
    let mut cant_base = a.cant_base.as_deref().map(parse_length).transpose().map_err(anyhow::Error::msg)?;
    if let Some(path) = &a.track {
        let t = rail_core::track_file::Track::from_path(path, cant_base.unwrap_or(1.5))?;
        let Some(e) = t.design.sharpest() else {
            anyhow::bail!("track '{}' has no curve", path.display());
        };
        debug_assert_eq!(e.kind, ElementKind::Curve);
        radii = vec![1.0 / e.curvature_1_m[0].abs()];
        cant = e.cant_m[0].abs();
        right = e.curvature_1_m[0] > 0.0;
        widening = e.gauge_widening_m[0];
        if t.cant_base_given {
            cant_base = Some(t.design.cant_base_m);
        }
    }
    if radii.is_empty() {
        anyhow::bail!("give the curve: --radius 300m (repeatable or a list), or --track FILE");
    }
    let speeds = parse_speed_range(&a.speeds).map_err(anyhow::Error::msg)?;
    let flange = match (a.flange_clearance, &a.flange_angle, a.flange_stiffness) {
        (Some(c), Some(g), Some(k)) => Some(LinearFlange {
            clearance_m: c,
            angle_rad: parse_si(g, Dimension::NONE, "flange angle").map_err(anyhow::Error::msg)?,
            stiffness_n_m: k,
        }),
        (None, None, None) => None,
        _ => anyhow::bail!("--flange-clearance, --flange-angle and --flange-stiffness go together"),
    };
    if let Some(mu) = a.mu {
        if !(mu.is_finite() && mu > 0.0) {
            anyhow::bail!("--mu {mu}: expected a finite friction coefficient > 0");
        }
    }
    let job = CurvingJob {
        asm: &asm,
        params: &p,
        radii_m: radii,
        right,
        cant_m: cant,
        gauge_widening_m: widening,
        cant_base_m: cant_base,
        speeds_m_s: speeds,
        mu: a.mu,
        flange,
        limits: Limits { nadal_mu: a.nadal_mu, prudhomme_alpha: a.prudhomme_alpha },
        newton: Newton::default(),
    };
    let r = curving(&job)?;
    a.export.write(&r)?;
    if let Some(dir) = &a.plot {
        for f in rail_core::report::curving::write_plots(&r, dir, a.png)? {
            eprintln!("wrote {}", f.display());
        }
    }
    if a.json {
        print_json(&r)?;
    } else if a.csv {
        print!("{}", view::csv(&r));
    } else {
        print!("{}", view::text(&r));
    }
    Ok(())
}

/// The curve of `rail stability --radius ...` (linearised about the
/// curving equilibrium, docs/curving.md 8).
#[derive(Args, Clone)]
pub struct CurveArgs {
    /// Stability about the curving equilibrium in a curve of this radius (1000m).
    #[arg(long = "radius")]
    pub(crate) radius: Option<String>,
    /// Cant of that curve (100mm).
    #[arg(long, default_value = "0mm", requires = "radius")]
    pub(crate) cant: String,
    /// Cant base (default: the model's 2 l_0).
    #[arg(long, requires = "radius")]
    pub(crate) cant_base: Option<String>,
    /// A curve to the left.
    #[arg(long, requires = "radius")]
    pub(crate) left: bool,
    /// Creep saturation friction (without it the creep is linear and the
    /// curve does not change the linearised equations).
    #[arg(long = "curve-mu", requires = "radius")]
    pub(crate) mu: Option<f64>,
    /// Creep-force law of every wheelset on profiles in that curve,
    /// instead of the model's `creep`: fastsim, polach, shen or linear.
    #[arg(long, value_name = "LAW", requires = "radius")]
    pub(crate) creep: Option<String>,
}

/// Runs `rail stability --radius ...`.
pub(crate) fn stability_in_curve(
    asm: &rail_core::assemble::Assembler,
    p: &[f64],
    c: &CurveArgs,
    speeds: &[f64],
    tolerance_m_s: f64,
    json: bool,
    export: &ExportArgs,
) -> anyhow::Result<()> {
    let radius = parse_length(c.radius.as_deref().unwrap_or("")).map_err(anyhow::Error::msg)?;
    let job = rail_core::jobs::curving::CurveStabilityJob {
        asm,
        params: p,
        radius_m: radius,
        right: !c.left,
        cant_m: parse_length(&c.cant).map_err(anyhow::Error::msg)?,
        cant_base_m: c.cant_base.as_deref().map(parse_length).transpose().map_err(anyhow::Error::msg)?,
        speeds_m_s: speeds.to_vec(),
        mu: c.mu,
        flange: None,
        criterion: rail_core::stability::StabilityCriterion::with_speed_tolerance(tolerance_m_s),
    };
    let r = rail_core::jobs::curving::curve_stability(&job)?;
    export.write(&r)?;
    if json {
        print_json(&r)?;
    } else {
        print!("{}", view::stability_text(&r));
    }
    Ok(())
}
