//! The standard figures of the analyses, built on [`super::plot`]: results
//! versus speed with the range above the critical speed shaded and the critical speed
//! marked, comfort bands, the stability figures (root locus with one colour
//! per branch, damping and frequency versus speed, every unstable interval shaded) and Bode diagrams of
//! receptances.

use super::plot::{stack, Along, Dash, Marker, Plot, PlotError, Series, PALETTE};
use crate::comfort::{nmv_lateral, EN12299_NMV_CLASSES, SPERLING_THRESHOLDS};
use crate::jobs::stability::Stability;
use crate::stability::StabilityCriterion;
use num_complex::Complex64;

/// Fill of the unstable speed range.
pub const UNSTABLE_FILL: &str = "#8c8c8c";
/// Legend text of the unstable ranges in the stability figures.
pub const UNSTABLE_LABEL: &str = "unstable (hunting)";
/// Colour of the critical-speed rule.
pub const CRITICAL_COLOR: &str = "#B22222";

/// Shades the speeds above `critical_kmh` (up to the top of the axis) as
/// unstable and marks the critical speed; `None` adds no shading. The x
/// axis covers `speeds_kmh` (the analysed range), also where no response
/// exists. Speeds in km/h, the unit of the speed axes.
pub fn with_stability(plot: Plot, critical_kmh: Option<f64>, speeds_kmh: (f64, f64)) -> Plot {
    let ranges: Vec<(f64, f64)> =
        critical_kmh.filter(|v| v.is_finite()).map(|v| (v, f64::INFINITY)).into_iter().collect();
    with_unstable_ranges(plot, &ranges, critical_kmh, speeds_kmh, "unstable (hunting): no stationary response")
}

/// Shades every unstable speed range `(from, to)` [km/h] (ends may be
/// infinite: open to the left or right of the grid), one band each, the
/// first carrying the legend entry `label`, and marks the critical speed
/// (the first onset) when it is finite. The x axis covers `speeds_kmh`.
pub fn with_unstable_ranges(
    plot: Plot,
    ranges_kmh: &[(f64, f64)],
    critical_kmh: Option<f64>,
    speeds_kmh: (f64, f64),
    label: &str,
) -> Plot {
    let mut plot = plot.include_x(speeds_kmh.0).include_x(speeds_kmh.1);
    for (k, &(lo, hi)) in ranges_kmh.iter().enumerate() {
        plot = plot.band(Along::X, lo, hi, if k == 0 { label } else { "" }, UNSTABLE_FILL);
    }
    match critical_kmh {
        Some(v) if v.is_finite() => plot.rule(Along::X, v, format!("critical speed {v:.1} km/h"), CRITICAL_COLOR),
        _ => plot,
    }
}

/// The unstable intervals of a sweep as speed ranges [km/h]: each from its
/// onset to its offset (bisected crossings), `-inf` for an interval already
/// unstable at the lowest grid speed and `+inf` for one still unstable at
/// the highest.
pub fn unstable_ranges_kmh(r: &Stability) -> Vec<(f64, f64)> {
    r.intervals
        .iter()
        .map(|i| {
            (
                i.onset.as_ref().map(|c| kmh(c.speed_m_s)).unwrap_or(f64::NEG_INFINITY),
                i.offset.as_ref().map(|c| kmh(c.speed_m_s)).unwrap_or(f64::INFINITY),
            )
        })
        .collect()
}

/// Speeds [km/h] to mark along the root-locus branches: the multiples of a
/// round step (1, 2 or 5 times a power of ten, giving 3-6 marks) strictly
/// inside the swept range, each moved to the nearest grid speed (the
/// eigenvalues exist only there); duplicates removed. Returns grid indices.
pub fn locus_marks(speeds_kmh: &[f64]) -> Vec<usize> {
    let (Some(&lo), Some(&hi)) = (speeds_kmh.first(), speeds_kmh.last()) else { return Vec::new() };
    if !(hi > lo) || speeds_kmh.len() < 3 {
        return Vec::new();
    }
    let span = hi - lo;
    let raw = span / 4.0;
    let p = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 5.0, 10.0].iter().map(|m| m * p).find(|s| span / s <= 6.0).unwrap_or(10.0 * p);
    let mut out: Vec<usize> = Vec::new();
    let mut m = (lo / step).floor() * step + step;
    while m < hi {
        let s = (0..speeds_kmh.len())
            .min_by(|&a, &b| (speeds_kmh[a] - m).abs().total_cmp(&(speeds_kmh[b] - m).abs()))
            .unwrap_or(0);
        if s > 0 && s + 1 < speeds_kmh.len() && !out.contains(&s) {
            out.push(s);
        }
        m += step;
    }
    out
}

/// Sperling Wz thresholds 2.5, 3, 3.5 as labelled lines
/// ([`SPERLING_THRESHOLDS`]).
pub fn with_sperling(mut plot: Plot) -> Plot {
    for (wz, label) in SPERLING_THRESHOLDS {
        plot = plot.rule(Along::Y, wz, label, "#555555");
    }
    plot
}

/// EN 12299 comfort classes as shaded bands on an `a_wd` [m/s^2] axis,
/// with the class bounds of N_MV mapped through the lateral-only lower
/// bound `N = 6 a_wd` ([`nmv_lateral`]).
pub fn with_en12299(mut plot: Plot) -> Plot {
    let fills = ["#009E73", "#56B4E9", "#E69F00", "#CC79A7", "#D55E00"];
    let scale = 1.0 / nmv_lateral(1.0);
    for ((lo, hi, name), fill) in EN12299_NMV_CLASSES.iter().zip(fills) {
        let label = if hi.is_finite() { format!("N {lo}-{hi}: {name}") } else { format!("N >= {lo}: {name}") };
        plot = plot.band(Along::Y, lo * scale, hi * scale, label, fill);
    }
    plot
}

/// A mode followed over the speed grid.
#[derive(Clone, Debug)]
pub struct Branch {
    /// Label of the mode at the first speed of the branch.
    pub label: String,
    /// (speed [m/s], eigenvalue [1/s], damping ratio, damped frequency [Hz]).
    pub points: Vec<(f64, Complex64, f64, f64)>,
}

/// The oscillatory parts of the tracked branches of the sweep
/// ([`crate::stability::Tracks`], the one mode tracking: MAC on the
/// displacement shapes times eigenvalue continuity): one branch per tracked
/// eigenvalue with `Im > 0` somewhere, holding the speeds where it is
/// oscillatory (a complex pair, zeta < 0.99, above 0.01 Hz, not neutral by
/// the sweep's criterion). Real roots and neutral modes are left out.
pub fn branches(r: &Stability) -> Vec<Branch> {
    let t = &r.tracks;
    let crit = StabilityCriterion { neutral_tolerance: r.neutral_tolerance, ..StabilityCriterion::default() };
    let nb = t.label.len();
    let mut out = Vec::new();
    for b in 0..nb {
        let mut points = Vec::new();
        for (s, &v) in r.speeds_m_s.iter().enumerate() {
            let Some(l) = t.eigenvalue.get(s).and_then(|row| row.get(b)).map(|z| z.0) else { continue };
            let scale = r.spectral_scale_per_s.get(s).copied().unwrap_or(0.0);
            let mag = l.norm();
            let zeta = if mag > 0.0 { -l.re / mag } else { 0.0 };
            let f = l.im / (2.0 * std::f64::consts::PI);
            if l.im > 0.0 && zeta < 0.99 && f > 0.01 && !crit.is_neutral(l, scale) {
                points.push((v, l, zeta, f));
            }
        }
        if !points.is_empty() {
            out.push(Branch { label: t.label[b].clone(), points });
        }
    }
    out
}

/// Branches with a colour and a legend entry in the stability figures.
pub const MAX_NAMED_BRANCHES: usize = 8;

/// Colour and dash of branch `i`: the palette, then the palette dashed.
fn branch_style(s: Series, i: usize) -> Series {
    let dash = [Dash::Solid, Dash::Dashed, Dash::DashDot, Dash::Dotted][(i / PALETTE.len()) % 4];
    s.color(PALETTE[i % PALETTE.len()]).dash(dash)
}

fn kmh(v: f64) -> f64 {
    v * 3.6
}

/// The three stability figures of a speed sweep: (file stem, plot) for the
/// damping ratio and the damped frequency versus speed (one line per
/// branch, every unstable range shaded) and the root locus (branches with
/// zeta < 0.5 somewhere, lowest speed marked by a circle and highest by a
/// triangle, a few round speeds ([`locus_marks`]) by crosses with the speed
/// written beside them, rays of constant damping 5, 10 and 20 %, the
/// hunting eigenvalue as a diamond). Every unstable interval is shaded.
pub fn stability_figures(r: &Stability) -> Vec<(&'static str, Plot)> {
    let model = r.about.model.as_str();
    let br = branches(r);
    let vc = r.critical_speed_m_s.map(kmh);
    let ranges = unstable_ranges_kmh(r);
    let (v_lo, v_hi) =
        (r.speeds_m_s.first().map(|&v| kmh(v)).unwrap_or(0.0), r.speeds_m_s.last().map(|&v| kmh(v)).unwrap_or(0.0));
    let mut damping = with_unstable_ranges(
        Plot::new(
            format!("{model}: damping ratio of the oscillatory modes versus speed"),
            "speed v [km/h]",
            "damping ratio zeta [-]",
        ),
        &ranges,
        vc,
        (v_lo, v_hi),
        UNSTABLE_LABEL,
    )
    .rule(Along::Y, 0.0, "zeta = 0", "#333333");
    let mut freq = with_unstable_ranges(
        Plot::new(format!("{model}: damped natural frequencies versus speed"), "speed v [km/h]", "frequency f [Hz]"),
        &ranges,
        vc,
        (v_lo, v_hi),
        UNSTABLE_LABEL,
    );
    let mut locus = Plot::new(
        format!("{model}: root locus, {v_lo:.0}-{v_hi:.0} km/h (modes with zeta < 0.5)"),
        "Re(lambda) [1/s]",
        "Im(lambda) [rad/s]",
    )
    .rule(Along::X, 0.0, "Re = 0: stability boundary", "#333333");
    let mut im_max: f64 = 0.0;
    // The least damped branches get colours and legend entries; the rest
    // are drawn thin and grey under one entry, so the legend stays short.
    let min_zeta = |b: &Branch| b.points.iter().map(|p| p.2).fold(f64::INFINITY, f64::min);
    let mut order: Vec<usize> = (0..br.len()).collect();
    order.sort_by(|&a, &b| min_zeta(&br[a]).total_cmp(&min_zeta(&br[b])));
    let (mut others_named_d, mut others_named_l) = (false, false);
    let speeds: Vec<f64> = r.speeds_m_s.clone();
    let speeds_kmh: Vec<f64> = speeds.iter().map(|&v| kmh(v)).collect();
    let marks = locus_marks(&speeds_kmh);
    let mut marks_named = false;
    for (rank, &bi) in order.iter().enumerate() {
        let b = &br[bi];
        let dz: Vec<(f64, f64)> = b.points.iter().map(|p| (kmh(p.0), p.2)).collect();
        let fr: Vec<(f64, f64)> = b.points.iter().map(|p| (kmh(p.0), p.3)).collect();
        let mark = if b.points.len() == 1 { Marker::Circle } else { Marker::None };
        let style = |s: Series, named: &mut bool| -> Series {
            if rank < MAX_NAMED_BRANCHES {
                branch_style(s, rank)
            } else {
                let s = Series { name: if *named { String::new() } else { "other modes (more damped)".into() }, ..s };
                *named = true;
                s.color("#b0b0b0").width(1.0)
            }
        };
        damping = damping.with(style(Series::line(b.label.clone(), dz).width(1.6).marker(mark), &mut others_named_d));
        let mut unnamed = true;
        freq = freq.with(style(Series::line("", fr).width(1.6).marker(mark), &mut unnamed));
        if b.points.iter().any(|p| p.2 < 0.5) {
            let pts: Vec<(f64, f64)> = b.points.iter().map(|p| (p.1.re, p.1.im)).collect();
            im_max = pts.iter().map(|p| p.1).fold(im_max, f64::max);
            let line = style(Series::line(b.label.clone(), pts).width(1.6), &mut others_named_l);
            // Speed marks: a cross at each marked grid speed on the branch,
            // with the speed as text on the coloured (named) branches.
            let on: Vec<(f64, f64, f64)> = b
                .points
                .iter()
                .filter(|p| marks.iter().any(|&s| speeds[s] == p.0))
                .map(|p| (p.1.re, p.1.im, kmh(p.0)))
                .collect();
            let color = line.color.clone().unwrap_or_else(|| "#000000".into());
            locus = locus.with(line);
            if !on.is_empty() {
                let name = if marks_named { String::new() } else { "speed marks [km/h]".to_string() };
                marks_named = true;
                let labels = if rank < MAX_NAMED_BRANCHES {
                    on.iter().enumerate().map(|(k, p)| (k, format!("{:.0}", p.2))).collect()
                } else {
                    Vec::new()
                };
                locus = locus.with(
                    Series::scatter(name, on.iter().map(|p| (p.0, p.1)).collect())
                        .marker(Marker::Cross)
                        .color(color)
                        .point_labels(labels),
                );
            }
        }
    }
    let ends = |first: bool| -> Vec<(f64, f64)> {
        br.iter()
            .filter(|b| b.points.iter().any(|p| p.2 < 0.5))
            .filter_map(|b| if first { b.points.first() } else { b.points.last() })
            .map(|p| (p.1.re, p.1.im))
            .collect()
    };
    locus = locus
        .with(Series::scatter(format!("at {v_lo:.0} km/h"), ends(true)).color("#000000").marker(Marker::Circle))
        .with(Series::scatter(format!("at {v_hi:.0} km/h"), ends(false)).color("#000000").marker(Marker::Triangle));
    for (j, z) in [0.05f64, 0.1, 0.2].into_iter().enumerate() {
        let r = im_max * 1.05 / (1.0 - z * z).sqrt();
        let name =
            if j == 0 { "constant damping zeta = 0.05, 0.1, 0.2 (steepest: 0.05)".to_string() } else { String::new() };
        locus = locus.with(
            Series::line(name, vec![(0.0, 0.0), (-z * r, (1.0 - z * z).sqrt() * r)])
                .color("#888888")
                .dash(Dash::Dotted)
                .width(1.2)
                .no_range(),
        );
    }
    if let Some(h) = &r.hunting_mode {
        locus = locus.with(
            Series::scatter("hunting mode at the critical speed", vec![(h.eigenvalue.0.re, h.eigenvalue.0.im)])
                .color(CRITICAL_COLOR)
                .marker(Marker::Diamond),
        );
    }
    vec![("damping", damping), ("root_locus", locus), ("frequency", freq)]
}

/// A Bode diagram of one receptance `h` over `f_hz` [Hz]: magnitude (log-
/// log, in `unit`) above phase (degrees, wrapped to (-180, 180]), stacked in
/// one SVG. Phase is that of `q = Re(H U e^{i w t})`: positive leads the
/// input.
pub fn bode(title: &str, f_hz: &[f64], h: &[Complex64], unit: &str) -> Result<String, PlotError> {
    let mag: Vec<(f64, f64)> = f_hz.iter().zip(h).map(|(f, z)| (*f, z.norm())).collect();
    let mut phase: Vec<(f64, f64)> = Vec::with_capacity(h.len());
    for (f, z) in f_hz.iter().zip(h) {
        let p = z.arg().to_degrees();
        // Break the line where the wrapped phase jumps by a full turn.
        if let Some(last) = phase.last() {
            if (p - last.1).abs() > 180.0 {
                phase.push((f64::NAN, f64::NAN));
            }
        }
        phase.push((*f, p));
    }
    let top = Plot::new(format!("{title}: magnitude"), "frequency f [Hz]", format!("|H| [{unit}]"))
        .log_x()
        .log_y()
        .with(Series::line("", mag))
        .size(900.0, 300.0);
    let bottom = Plot::new(format!("{title}: phase"), "frequency f [Hz]", "phase [deg]")
        .log_x()
        .with(Series::line("", phase))
        .y_range(-180.0, 180.0)
        .y_step(90.0)
        .size(900.0, 200.0);
    stack(&[top, bottom])
}

/// Writes each `(file name, plot)` into `dir` as SVG (and PNG when `png`);
/// a plot with no finite data is skipped. Returns the SVG paths.
pub fn write_all(
    dir: &std::path::Path,
    plots: Vec<(String, Plot)>,
    png: bool,
) -> Result<Vec<std::path::PathBuf>, PlotError> {
    std::fs::create_dir_all(dir).map_err(|e| PlotError::Write {
        title: plots.first().map(|p| p.1.title.clone()).unwrap_or_default(),
        path: dir.display().to_string(),
        message: e.to_string(),
    })?;
    let mut out = Vec::new();
    for (name, plot) in plots {
        let path = dir.join(name);
        match plot.write(&path, png) {
            Ok(()) => out.push(path),
            Err(PlotError::NoData(_)) => {}
            Err(e) => return Err(e),
        }
    }
    Ok(out)
}

/// A column label with its unit: `f4 [Hz]` from `f4_hz`, `k_px [N/m]`.
fn axis_label(name: &str, unit: &str) -> String {
    let bare = ["_m_s2", "_m_s", "_hz"].iter().find_map(|suf| name.strip_suffix(suf)).unwrap_or(name);
    if unit.is_empty() {
        bare.to_string()
    } else {
        format!("{bare} [{unit}]")
    }
}

/// The study plot: the quantity the study chose ([`crate::jobs::study::Study::plotted`])
/// against the first parameter, axes with units; with a second grid
/// parameter one line per value of it (a carpet), for samples a scatter.
pub fn study(r: &crate::jobs::study::Study, grid: bool) -> Plot {
    let j = r.plotted;
    let q = r.quantities.get(j).cloned().unwrap_or_default();
    let unit = |v: &[String], i: usize| v.get(i).cloned().unwrap_or_default();
    let title = format!("{}: {q} over {}", r.about.model, r.parameters.join(", "));
    let mut plot = Plot::new(
        title,
        axis_label(&r.parameters[0], &unit(&r.parameter_units, 0)),
        axis_label(&q, &unit(&r.quantity_units, j)),
    );
    let col = |name: &str| r.columns.get(name).cloned().unwrap_or_default();
    let (x, y) = (col(&r.parameters[0]), col(&q));
    let point = |k: usize| (x[k].unwrap_or(f64::NAN), y[k].unwrap_or(f64::NAN));
    let n = x.len();
    if grid && r.parameters.len() >= 2 {
        let second = col(&r.parameters[1]);
        let mut seconds: Vec<f64> = Vec::new();
        for s in second.iter().flatten() {
            if !seconds.contains(s) {
                seconds.push(*s);
            }
        }
        for s in seconds {
            let pts = (0..n).filter(|&k| second[k] == Some(s)).map(point).filter(|p| p.1.is_finite());
            plot = plot.with(Series::line(format!("{} = {s:.4e}", r.parameters[1]), pts.collect()));
        }
    } else if grid {
        plot = plot.with(Series::line(q, (0..n).map(point).filter(|p| p.1.is_finite()).collect()));
    } else {
        plot = plot.with(Series::scatter(q, (0..n).map(point).filter(|p| p.1.is_finite()).collect()));
    }
    plot
}

/// The plots of a simulation: displacement and acceleration of each output
/// versus time (`output<k>_displacement.svg`, ...) and the first two track
/// inputs (`track.svg`); long records are decimated when drawn
/// ([`super::plot::decimate`]).
pub fn simulation(r: &crate::jobs::simulate::Simulation) -> Vec<(String, Plot)> {
    let kmh = r.speed_m_s * 3.6;
    let pts = |y: &[f64]| -> Vec<(f64, f64)> { r.t_s.iter().copied().zip(y.iter().copied()).collect() };
    let mut outputs: Vec<&str> = r.channels.iter().map(|c| c.output.as_str()).collect();
    outputs.dedup();
    let mut plots = Vec::new();
    for (idx, o) in outputs.iter().enumerate() {
        for q in ["displacement", "acceleration"] {
            let Some(c) = r.channels.iter().find(|c| c.output == *o && c.quantity == q) else { continue };
            plots.push((
                format!("output{}_{q}.svg", idx + 1),
                Plot::new(format!("{o} {q} at {kmh:.1} km/h ({})", r.path), "time t [s]", format!("{q} [{}]", c.unit))
                    .with(Series::line(*o, pts(&c.values))),
            ));
        }
    }
    let mut track = Plot::new(format!("track irregularity at the wheelsets, {kmh:.1} km/h"), "time t [s]", "u [m]");
    for i in r.inputs.iter().take(2) {
        track = track.with(Series::line(i.name.as_str(), pts(&i.u_m)));
    }
    plots.push(("track.svg".into(), track));
    plots
}

/// The plots of a fit: the normalized residuals before and after, one
/// point per measured value (`residuals.svg`), and the singular values of
/// the weighted, scaled sensitivity matrix at the start and at the optimum
/// with the threshold of a determined combination (`singular_values.svg`).
pub fn fit(r: &crate::jobs::fit::FitResult) -> Vec<(String, Plot)> {
    let pts = |f: &dyn Fn(&crate::jobs::fit::ResidualRow) -> f64| -> Vec<(f64, f64)> {
        r.residuals.iter().enumerate().map(|(i, x)| ((i + 1) as f64, f(x))).collect()
    };
    let residuals = Plot::new(
        format!("{}: residuals before and after the fit to {}", r.about.model, r.data_name),
        "measured value (data-file order)",
        "residual [standard deviations]",
    )
    .with(Series::scatter("before", pts(&|x| x.normalized_before)).marker(Marker::Circle))
    .with(Series::scatter("after", pts(&|x| x.normalized_after)).marker(Marker::Diamond))
    .rule(Along::Y, 2.0, "+2", "#888888")
    .rule(Along::Y, -2.0, "-2", "#888888")
    .x_range(0.5, r.residuals.len() as f64 + 0.5);
    let sv = |s: &[f64]| -> Vec<(f64, f64)> {
        s.iter().enumerate().filter(|(_, x)| **x > 0.0).map(|(i, x)| ((i + 1) as f64, *x)).collect()
    };
    let threshold = crate::analysis::fit::identify::Z95 / r.identifiability_after.within;
    let k = r.parameters.len() as f64;
    let singular = Plot::new(
        format!("{}: singular values of the weighted sensitivity matrix", r.about.model),
        "singular direction",
        "singular value [sigma per 100 % change]",
    )
    .log_y()
    .with(Series::line("at the start", sv(&r.identifiability_before.singular_values)).marker(Marker::Circle))
    .with(Series::line("at the optimum", sv(&r.identifiability_after.singular_values)).marker(Marker::Diamond))
    .with(
        Series::line(
            format!("determined above 1.96/{}", r.identifiability_after.within),
            vec![(0.5, threshold), (k + 0.5, threshold)],
        )
        .dashed()
        .color("#888888"),
    )
    .x_range(0.5, k + 0.5);
    vec![("residuals.svg".into(), residuals), ("singular_values.svg".into(), singular)]
}

/// The plots of `rail contact` (lengths mm, angles deg, as the profile
/// files): `delta_r.svg` (Delta r(y) with the contact-point jumps),
/// `contact_angles.svg`, `roll.svg`, `contact_points.svg` (positions on
/// wheel and rail: the jumps show), `conicity.svg` (the three methods over
/// the amplitudes that have an oscillation) and `profiles.svg` (the right
/// wheel and rail of the centred wheelset with the contact point).
pub fn contact(c: &crate::jobs::contact::Contact) -> Vec<(String, Plot)> {
    use crate::inputs::profile::geometry::{ContactState, Side};
    let r = &c.report;
    let title = r.short_label();
    let jumps = |f: &dyn Fn(&ContactState) -> f64| -> Vec<(f64, f64)> {
        r.sweep.jumps.iter().flat_map(|j| [(j.before.y, f(&j.before)), (j.after.y, f(&j.after))]).collect()
    };
    let deg = 1.0_f64.to_degrees();
    let mut plots = vec![
        (
            "delta_r.svg".to_string(),
            Plot::new(
                format!("Rolling-radius difference: {title}"),
                "lateral shift y [mm]",
                "Delta r = r_R - r_L [mm]",
            )
            .with(Series::line("Delta r", r.sweep.samples(|s| s.delta_r())))
            .with(Series::scatter("contact-point jumps", jumps(&|s| s.delta_r()))),
        ),
        (
            "contact_angles.svg".to_string(),
            Plot::new(format!("Contact angles: {title}"), "lateral shift y [mm]", "contact angle [deg]")
                .with(Series::line("left", r.sweep.samples(|s| s.left.contact_angle * deg)))
                .with(Series::line("right", r.sweep.samples(|s| s.right.contact_angle * deg))),
        ),
        (
            "roll.svg".to_string(),
            Plot::new(format!("Wheelset roll: {title}"), "lateral shift y [mm]", "roll [mrad] (right side down +)")
                .with(Series::line("roll", r.sweep.samples(|s| s.roll * 1000.0))),
        ),
        (
            "contact_points.svg".to_string(),
            Plot::new(format!("Contact points: {title}"), "lateral shift y [mm]", "position on the profile [mm]")
                .with(Series::line("right wheel u", r.sweep.samples(|s| s.right.wheel_u)))
                .with(Series::line("right rail v", r.sweep.samples(|s| s.right.rail_v)))
                .with(Series::line("left wheel u", r.sweep.samples(|s| s.left.wheel_u)))
                .with(Series::line("left rail v", r.sweep.samples(|s| s.left.rail_v))),
        ),
    ];
    let ok: Vec<_> = r.conicity.iter().filter_map(|(a, c)| c.computed().map(|c| (*a, c))).collect();
    if !ok.is_empty() {
        plots.push((
            "conicity.svg".to_string(),
            Plot::new(format!("Equivalent conicity: {title}"), "amplitude [mm]", "tan gamma_e [-]")
                .with(Series::line("EN 15302 integration", ok.iter().map(|(a, c)| (*a, c.tan_gamma_e)).collect()))
                .with(Series::line("linear regression", ok.iter().map(|(a, c)| (*a, c.regression)).collect()))
                .with(Series::line("harmonic linearisation", ok.iter().map(|(a, c)| (*a, c.harmonic)).collect())),
        ));
    }
    // The right wheel and rail at y = 0 in track coordinates (z up in the
    // plot: -Z), with the contact point.
    let g = &r.geometry;
    let pl = g.placement();
    let rail_pts: Vec<(f64, f64)> =
        g.rail(Side::Right).points.iter().map(|p| (pl.rail_origin[1] + p[0], -(p[1] - pl.rail_top[1]))).collect();
    let mut profiles = Plot::new(format!("Right wheel and rail, centred: {title}"), "track y [mm]", "height [mm]")
        .with(Series::line("rail (inclined)", rail_pts));
    if let Ok(s) = g.solve(0.0) {
        let (cs, sn) = (s.roll.cos(), s.roll.sin());
        let r0 = g.nominal_radius()[1];
        let wheel_pts: Vec<(f64, f64)> = g
            .wheel(Side::Right)
            .points
            .iter()
            .map(|p| {
                let (pp, q) = (pl.wheel_origin[1] + p[0], r0 + p[1]);
                (s.y + pp * cs - q * sn, -(s.axle_z + pp * sn + q * cs))
            })
            .collect();
        profiles = profiles
            .with(Series::line("wheel", wheel_pts))
            .with(Series::scatter("contact", vec![(s.right.track_y, -s.right.rail_z)]));
    }
    plots.push(("profiles.svg".to_string(), profiles));
    plots
}

/// The bifurcation diagram of a ramp, with the linear and nonlinear critical speeds.
pub fn bifurcation(r: &crate::jobs::hunting::Hunting) -> Plot {
    let pts: Vec<(f64, f64)> = r.points.iter().map(|p| (p.speed_m_s * 3.6, p.amplitude_m * 1e3)).collect();
    let top = pts.iter().map(|p| p.1).fold(0.0, f64::max).max(1e-3);
    let mut plot = Plot::new(
        format!("{}: ramp {:.0} -> {:.0} km/h, mu = {}", r.about.model, r.from_m_s * 3.6, r.to_m_s * 3.6, r.mu),
        "speed [km/h]",
        "limit-cycle amplitude, max |y| of the wheelsets [mm]",
    )
    .with(Series::scatter("ramp (nonlinear)", pts));
    if let Some(vc) = r.linear_critical_speed_m_s {
        plot = plot.with(Series::line(
            format!("linear critical {:.1} km/h", vc * 3.6),
            vec![(vc * 3.6, 0.0), (vc * 3.6, top)],
        ));
    }
    if let Some(vn) = r.nonlinear_critical_speed_m_s {
        plot = plot.with(Series::line(
            format!("nonlinear critical {:.1} km/h", vn * 3.6),
            vec![(vn * 3.6, 0.0), (vn * 3.6, top)],
        ));
    }
    plot
}

/// The continuation's bifurcation diagram: the largest wheelset amplitude
/// of each run against speed, per branch, with the critical speeds.
pub fn bifurcation_continuation(r: &crate::jobs::hunting::HuntingContinuation) -> Plot {
    let pick = |pts: &[crate::simulate::continuation::BranchPoint]| -> Vec<(f64, f64)> {
        pts.iter().map(|p| (p.speed_m_s * 3.6, p.max_amplitude_m() * 1e3)).collect()
    };
    let (down, up) = (pick(&r.diagram.down), pick(&r.diagram.up));
    let top = down.iter().chain(&up).map(|p| p.1).fold(0.0, f64::max).max(1e-3);
    let mut plot = Plot::new(
        format!("{}: constant-speed continuation on straight track", r.about.model),
        "speed [km/h]",
        "amplitude, max over the wheelsets of half peak-to-peak y [mm]",
    )
    .with(Series::scatter("down branch (from a limit cycle)", down))
    .with(Series::scatter("up branch (from the centred running)", up));
    for (name, v) in [
        ("nonlinear critical", r.diagram.nonlinear_critical_m_s),
        ("linearised critical", r.linearised_critical_speed_m_s),
    ] {
        if let Some(v) = v {
            plot = plot.with(Series::line(format!("{name} {:.1} km/h", v * 3.6), vec![(v * 3.6, 0.0), (v * 3.6, top)]));
        }
    }
    plot
}

/// The speed-versus-conicity map: each wheel profile's nonlinear critical
/// speed, onset and linearised critical speed against its EN 15302
/// conicity at the first amplitude (a wheel without conicity there, or a
/// speed not found, is left out).
pub fn conicity_map(r: &crate::jobs::hunting::ConicityMap) -> Plot {
    let a = r.amplitudes_m.first().copied().unwrap_or(0.0) * 1e3;
    let pick = |f: &dyn Fn(&crate::jobs::hunting::HuntingContinuation) -> Option<f64>| -> Vec<(f64, f64)> {
        r.rows.iter().filter_map(|row| Some((row.conicity.first()?.en15302?, f(&row.hunting)? * 3.6))).collect()
    };
    Plot::new(
        format!("{}: critical speed against equivalent conicity", r.about.model),
        format!("equivalent conicity tan(gamma_e) at {} mm (EN 15302)", super::csv::display(a)),
        "speed [km/h]",
    )
    .with(Series::scatter("nonlinear critical (lowest limit cycle)", pick(&|h| h.diagram.nonlinear_critical_m_s)))
    .with(Series::scatter("onset (a small disturbance grows)", pick(&|h| h.diagram.onset_m_s)))
    .with(Series::scatter("linearised (centred running)", pick(&|h| h.linearised_critical_speed_m_s)))
}

/// The displacement and acceleration PSDs of a response (acceleration in
/// g^2/Hz for a translation).
pub fn psds(r: &crate::jobs::response::Response) -> [Plot; 2] {
    let title = format!("{} at {} km/h, {} ({})", r.output, super::csv::display(r.speed_m_s * 3.6), r.input, r.psd);
    let g = crate::response::G;
    let scale = if r.rotation { 1.0 } else { 1.0 / (g * g) };
    let d: Vec<(f64, f64)> = r.f_hz.iter().copied().zip(r.displacement_psd.iter().copied()).collect();
    let a: Vec<(f64, f64)> = r.f_hz.iter().copied().zip(r.acceleration_psd.iter().map(|x| x * scale)).collect();
    let u = &r.output_unit;
    [
        Plot::new(format!("displacement PSD, {title}"), "frequency f [Hz]", format!("S_x [{u}^2/Hz]"))
            .log_x()
            .log_y()
            .with(Series::line(r.formula.as_str(), d)),
        Plot::new(
            format!("acceleration PSD, {title}"),
            "frequency f [Hz]",
            if r.rotation { "S_a [(rad/s^2)^2/Hz]" } else { "S_a [g^2/Hz]" },
        )
        .log_x()
        .log_y()
        .with(Series::line(r.formula.as_str(), a)),
    ]
}

/// A track spectrum versus wavenumber.
pub fn track(t: &crate::jobs::track::Track) -> Plot {
    let pts: Vec<(f64, f64)> =
        t.wavenumber_cycles_per_m.iter().copied().zip(t.psd_m2_per_cycle_per_m.iter().copied()).collect();
    Plot::new(format!("{} (one-sided)", t.description), "wavenumber n [cycles/m]", "S(n) [m^2/(cycle/m)]")
        .log_x()
        .log_y()
        .with(Series::line(t.name.as_str(), pts))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::jobs::stability::Tracks;
    use crate::jobs::{About, C64};

    /// Two tracked loci give two branches (their conjugates and the real
    /// root, zeta = 1, give none).
    #[test]
    fn branches_follow_the_tracks() {
        // The tracked eigenvalues (all 2n, conjugates included) that
        // `stability::root_locus` would give.
        let eigenvalue: Vec<Vec<C64>> = (0..5)
            .map(|i| {
                let s = i as f64;
                let (y, r) = (Complex64::new(-2.0 + 0.4 * s, 30.0 + s), Complex64::new(-1.0 - 0.2 * s, 10.0));
                [y, y.conj(), r, r.conj(), Complex64::new(-400.0, 0.0)].into_iter().map(C64).collect()
            })
            .collect();
        let label = ["yaw", "yaw", "roll", "roll", "real"].iter().map(|s| s.to_string()).collect();
        let r = Stability {
            about: About { model: "t".into(), ..About::default() },
            dofs: vec!["w.y".into()],
            status: "stable on the whole grid".into(),
            criterion: String::new(),
            neutral_tolerance: crate::stability::NEUTRAL_TOLERANCE,
            speed_tolerance_m_s: 1e-3,
            critical_speed_m_s: None,
            critical_speed_bracket_m_s: None,
            hunting_frequency_hz: None,
            hunting_speed_m_s: None,
            hunting_mode: None,
            modes_at_hunting_speed: None,
            intervals: Vec::new(),
            speeds_m_s: (0..5).map(|i| 10.0 * (i as f64 + 1.0)).collect(),
            unstable: vec![false; 5],
            max_real_per_s: vec![None; 5],
            spectral_scale_per_s: vec![400.0; 5],
            least_damped: vec![Vec::new(); 5],
            neutral_at_first_speed: 0,
            tracks: Tracks { eigenvalue, label, shape_checks: 0, full_decompositions: 0 },
            shapes_at: Vec::new(),
        };
        let b = branches(&r);
        assert_eq!(b.len(), 2);
        let yaw = b.iter().find(|x| x.label == "yaw").expect("yaw branch");
        assert_eq!(yaw.points.len(), 5);
        assert!(yaw.points.iter().all(|p| p.1.im >= 30.0));
        for (_, p) in stability_figures(&r) {
            let f = super::super::check::check_svg(&p.to_svg().expect("svg")).expect("parses");
            assert!(f.problems.is_empty(), "{:#?}", f.problems);
        }
    }

    /// A single-DOF receptance 1/(k - w^2 m + i w c): the Bode diagram's
    /// two panels pass the layout checks.
    #[test]
    fn bode_of_one_dof_passes_the_checks() {
        let f: Vec<f64> = (0..300).map(|i| 0.1 * 1000f64.powf(i as f64 / 299.0)).collect();
        let h: Vec<Complex64> = f
            .iter()
            .map(|&x| {
                let w = 2.0 * std::f64::consts::PI * x;
                Complex64::new(1.0, 0.0) / Complex64::new(1e6 - w * w * 1e3, w * 2e3)
            })
            .collect();
        let svg = bode("one DOF", &f, &h, "m/N").expect("svg");
        let found = super::super::check::check_svg(&svg).expect("parses");
        assert_eq!(found.plots, 2);
        assert!(found.problems.is_empty(), "{:#?}", found.problems);
    }
}
