//! The views of a steady-state curving table ([`crate::jobs::curving::CurvingResult`]):
//! text, CSV and plots of
//! each index versus speed (one line per radius) and versus radius (one
//! line per speed).

use crate::jobs::curving::{CurveStabilityResult, CurvingResult};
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
                format!("{}: {label}, curves to the {}, cant {:.0} mm", r.about.model, r.direction, r.cant_m * 1e3),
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
                Plot::new(format!("{}: {label}, cant {:.0} mm", r.about.model, r.cant_m * 1e3), "radius [m]", label);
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

/// The table as text: one line per (radius, speed), the leading
/// wheelset's and the worst indices.
pub fn text(r: &CurvingResult) -> String {
    let mut s = String::new();
    s.push_str(&format!(
        "model {}: steady-state curving, curves to the {}, cant {:.0} mm over {:.0} mm ({})\n",
        r.about.model,
        r.direction,
        r.cant_m * 1e3,
        r.cant_base_m * 1e3,
        r.cant_base_source
    ));
    for c in &r.contact {
        s.push_str(&format!("  contact {c}\n"));
    }
    s.push_str(&format!(
        "{:>8} {:>7} {:>8} {:>8} {:>8} {:>8} {:>8} {:>7} {:>7} {:>9} {:>7}\n",
        "R [m]", "km/h", "I [mm]", "a_q", "a_car", "y1 [mm]", "aoa1", "Y/Q max", "Y/Q lim", "SumY max", "T_g max"
    ));
    s.push_str(&format!(
        "{:>8} {:>7} {:>8} {:>8} {:>8} {:>8} {:>8} {:>7} {:>7} {:>9} {:>7}\n",
        "", "", "", "[m/s2]", "[m/s2]", "", "[mrad]", "", "", "[kN]", "[N]"
    ));
    for p in &r.points {
        match &p.state {
            Some(st) => {
                let w1 = &st.wheelsets[0];
                let lim = st.wheelsets.iter().flat_map(|w| w.wheels.iter().filter_map(|x| x.nadal_limit)).next();
                let sumy = st.wheelsets.iter().map(|w| w.sum_y_n.abs()).fold(0.0, f64::max);
                let tg = st.wheelsets.iter().flat_map(|w| w.wheels.iter().map(|x| x.wear_number_n)).fold(0.0, f64::max);
                s.push_str(&format!(
                    "{:>8.0} {:>7.1} {:>8.1} {:>8.3} {:>8} {:>8.2} {:>8.2} {:>7.3} {:>7} {:>9.2} {:>7.1}\n",
                    p.radius_m,
                    p.speed_m_s * 3.6,
                    st.cant_deficiency_m * 1e3,
                    st.track_plane_acceleration_m_s2,
                    st.car_body_acceleration_m_s2.map(|a| format!("{a:.3}")).unwrap_or_else(|| "-".into()),
                    w1.lateral_position_m * 1e3,
                    w1.angle_of_attack_rad * 1e3,
                    st.max_y_over_q,
                    lim.map(|l| format!("{l:.3}")).unwrap_or_else(|| "-".into()),
                    sumy / 1e3,
                    tg
                ));
            }
            None => s.push_str(&format!(
                "{:>8.0} {:>7.1}  no equilibrium: {}\n",
                p.radius_m,
                p.speed_m_s * 3.6,
                p.error.as_deref().unwrap_or("")
            )),
        }
    }
    for n in &r.about.notes {
        s.push_str(&format!("note: {n}\n"));
    }
    for w in &r.about.warnings {
        s.push_str(&format!("warning: {w}\n"));
    }
    s
}

/// The per-wheel table as CSV (one row per point, wheelset and wheel;
/// headers `name [unit]`).
pub fn csv(r: &CurvingResult) -> String {
    let mut s = String::from(
        "radius [m],speed [m/s],wheelset,wheel,lateral_position [m],angle_of_attack [rad],Y [N],Q [N],Y/Q [-],nadal_limit [-],flange_contact,creep_x [N],creep_y [N],wear_number [N],sum_Y [N],prudhomme_limit [N],cant_deficiency [m],car_body_acceleration [m/s^2]\n",
    );
    let opt = |x: Option<f64>| x.map(|x| format!("{x:e}")).unwrap_or_default();
    for p in &r.points {
        let Some(st) = &p.state else { continue };
        for w in &st.wheelsets {
            for wh in &w.wheels {
                s.push_str(&format!(
                    "{:e},{:e},{},{},{:e},{:e},{:e},{:e},{},{},{},{:e},{:e},{:e},{:e},{:e},{:e},{}\n",
                    p.radius_m,
                    p.speed_m_s,
                    w.body,
                    wh.side,
                    w.lateral_position_m,
                    w.angle_of_attack_rad,
                    wh.y_n,
                    wh.q_n,
                    opt(wh.y_over_q),
                    opt(wh.nadal_limit),
                    wh.flange_contact,
                    wh.creep_force_n[0],
                    wh.creep_force_n[1],
                    wh.wear_number_n,
                    w.sum_y_n,
                    w.prudhomme_limit_n,
                    st.cant_deficiency_m,
                    opt(st.car_body_acceleration_m_s2)
                ));
            }
        }
    }
    s
}

/// The result as text.
pub fn stability_text(r: &CurveStabilityResult) -> String {
    let mut s = format!(
        "model {}: stability in a {:.0} m curve to the {}, cant {:.0} mm over {:.0} mm\n",
        r.about.model,
        r.radius_m,
        r.direction,
        r.cant_m * 1e3,
        r.cant_base_m * 1e3
    );
    for c in &r.contact {
        s.push_str(&format!("  contact {c}\n"));
    }
    s.push_str(&format!("{:>9} {:>9} {:>9} {:>10}  least damped mode\n", "v [km/h]", "stable", "f [Hz]", "zeta"));
    for p in &r.speeds {
        let (f, z, l) = p
            .least_damped
            .as_ref()
            .map(|m| (format!("{:.3}", m.frequency_hz), format!("{:+.4}", m.damping_ratio), m.label.clone()))
            .unwrap_or_default();
        s.push_str(&format!(
            "{:>9.1} {:>9} {:>9} {:>10}  {}\n",
            p.speed_m_s * 3.6,
            if p.unstable { "no" } else { "yes" },
            f,
            z,
            l
        ));
    }
    match (r.critical_speed_m_s, &r.critical_mode) {
        (Some(v), Some(m)) => s.push_str(&format!(
            "critical speed in the curve: {:.1} km/h ({:.3} m/s), {:.3} Hz, {}\n",
            v * 3.6,
            v,
            m.frequency_hz,
            m.label
        )),
        _ => s.push_str("no stability change on the speed grid\n"),
    }
    if let Some(v) = r.straight_critical_speed_m_s {
        s.push_str(&format!("the same contact on straight track: critical speed {:.1} km/h\n", v * 3.6));
    }
    for n in &r.about.notes {
        s.push_str(&format!("note: {n}\n"));
    }
    s
}
