//! Plots of a steady-state curving table ([`crate::jobs::curving::CurvingResult`]):
//! each index versus speed (one line per radius) and versus radius (one
//! line per speed).

use crate::jobs::curving::CurvingResult;
use crate::plot::{Along, Plot, PlotError, Series};
use std::path::{Path, PathBuf};

/// One plotted index: its file stem, axis label and value at a point.
type Index = (&'static str, &'static str, fn(&crate::analysis::curving::CurvingState) -> Option<f64>);

const INDICES: [Index; 5] = [
    ("y_over_q", "largest Y/Q [-]", |s| Some(s.max_y_over_q)),
    ("sum_y_ratio", "largest Sum Y / Prud'homme limit [-]", |s| Some(s.max_sum_y_ratio)),
    ("car_body_acceleration", "car body quasi-static lateral acceleration [m/s^2]", |s| s.car_body_acceleration_m_s2),
    ("angle_of_attack", "leading wheelset angle of attack [mrad]", |s| {
        s.wheelsets.first().map(|w| w.angle_of_attack_rad * 1e3)
    }),
    ("lateral_position", "leading wheelset lateral position [mm]", |s| {
        s.wheelsets.first().map(|w| w.lateral_position_m * 1e3)
    }),
];

/// Writes `curving_<index>_vs_speed.svg` (and `_vs_radius.svg` with more
/// than one radius) to `dir`; returns the files.
pub fn write_plots(r: &CurvingResult, dir: &Path, png: bool) -> Result<Vec<PathBuf>, PlotError> {
    std::fs::create_dir_all(dir).map_err(|e| PlotError::Write {
        title: "curving".into(),
        path: dir.display().to_string(),
        message: e.to_string(),
    })?;
    let ns = r.speeds_m_s.len();
    let mut files = Vec::new();
    let nadal = r
        .points
        .iter()
        .filter_map(|p| p.state.as_ref())
        .flat_map(|s| s.wheelsets.iter().flat_map(|w| w.wheels.iter().filter_map(|x| x.nadal_limit)))
        .next();
    for (stem, label, value) in INDICES {
        if ns > 1 {
            let mut plot = Plot::new(
                format!("{}: {label}, curves to the {}, cant {:.0} mm", r.model, r.direction, r.cant_m * 1e3),
                "speed [km/h]",
                label,
            );
            for (i, radius) in r.radii_m.iter().enumerate() {
                let pts: Vec<(f64, f64)> = r.points[i * ns..(i + 1) * ns]
                    .iter()
                    .filter_map(|p| p.state.as_ref().and_then(value).map(|y| (p.speed_m_s * 3.6, y)))
                    .collect();
                if !pts.is_empty() {
                    plot = plot.with(Series::line(format!("R = {radius:.0} m"), pts));
                }
            }
            if stem == "y_over_q" {
                if let Some(l) = nadal {
                    plot = plot.rule(Along::Y, l, format!("Nadal {l:.2}"), "#c0392b");
                }
            }
            if stem == "sum_y_ratio" {
                plot = plot.rule(Along::Y, 1.0, "Prud'homme", "#c0392b");
            }
            let path = dir.join(format!("curving_{stem}_vs_speed.svg"));
            plot.write(&path, png)?;
            files.push(path);
        }
        if r.radii_m.len() > 1 {
            let mut plot =
                Plot::new(format!("{}: {label}, cant {:.0} mm", r.model, r.cant_m * 1e3), "radius [m]", label);
            for (j, v) in r.speeds_m_s.iter().enumerate() {
                let pts: Vec<(f64, f64)> = (0..r.radii_m.len())
                    .filter_map(|i| {
                        let p = &r.points[i * ns + j];
                        p.state.as_ref().and_then(value).map(|y| (p.radius_m, y))
                    })
                    .collect();
                if !pts.is_empty() {
                    plot = plot.with(Series::line(format!("{:.0} km/h", v * 3.6), pts));
                }
            }
            let path = dir.join(format!("curving_{stem}_vs_radius.svg"));
            plot.write(&path, png)?;
            files.push(path);
        }
    }
    Ok(files)
}
