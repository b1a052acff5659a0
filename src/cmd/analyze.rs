//! `rail analyze`: the whole analysis of a model (`rail_core::jobs::analyze`:
//! natural frequencies and mode shapes, random response PSDs, RMS and
//! ride indices versus speed, stability, sensitivities) rendered into CSV
//! and SVG files and an HTML report. The seed paper's parts (Table 1 beside
//! the published frequencies, the figure numbers, the paper's eq (9) beside
//! the exact formula) appear only for a model that carries reference values
//! (`[model.reference]`).

use super::common::{prepare, print_json, progress_bar, ExportArgs, ModelArgs};
use super::response::{ride_text, unit_words, BandArgs};
use anyhow::Context as _;
use clap::Args;
use rail_core::jobs::analyze::{self, Analysis, Request};
use rail_core::jobs::response::{Request as ResponseRequest, Response, DEFAULT_ALIGNMENT_PSD, DEFAULT_GAUGE_PSD};
use rail_core::jobs::sweep::Sweep;
use rail_core::plot::{write_image, Dash, Marker, Plot, Series, PALETTE};
use rail_core::report::csv;
use rail_core::report::figures::{stability_figures, with_en12299, with_sperling, with_stability};
use rail_core::report::html::Report;
use rail_core::report::modeshape::{damped_mode_svg, natural_mode_svg, VehicleGeometry};
use rail_core::response::G;
use rail_core::units::{parse_speed, parse_speed_range};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// The summary on stdout, or on stderr when stdout carries `--json`.
macro_rules! say {
    ($c:expr) => {
        if $c.json { eprintln!() } else { println!() }
    };
    ($c:expr, $($t:tt)*) => {
        if $c.json { eprintln!($($t)*) } else { println!($($t)*) }
    };
}

#[derive(Args, Clone)]
pub struct AnalyzeCmd {
    #[command(flatten)]
    m: ModelArgs,
    /// Output folder for CSV and SVG files.
    #[arg(long, default_value = "out/analyze")]
    out: PathBuf,
    /// Speed of the PSD figures (paper: 30 km/h).
    #[arg(long, default_value = "30km/h")]
    speed: String,
    /// Speeds of the RMS-versus-speed figures.
    #[arg(long, default_value = "10:120:10km/h")]
    speeds: String,
    /// Alignment spectrum (name or CSV).
    #[arg(long, default_value = DEFAULT_ALIGNMENT_PSD)]
    alignment_psd: String,
    /// Gauge spectrum (name or CSV).
    #[arg(long, default_value = DEFAULT_GAUGE_PSD)]
    gauge_psd: String,
    #[command(flatten)]
    band: BandArgs,
    /// Output of the response figures: a declared [[output]] name, a DOF or
    /// a point; default: the model's default output.
    #[arg(long)]
    output: Option<String>,
    /// Also write every plot as PNG (rendered with the embedded font).
    #[arg(long)]
    png: bool,
    /// The HTML report (default: report.html in the output folder; it is
    /// always written).
    #[arg(long, num_args = 0..=1, default_missing_value = "")]
    html: Option<PathBuf>,
    /// Also print the whole result as JSON (after the summary on stderr).
    #[arg(long)]
    json: bool,
    #[command(flatten)]
    export: ExportArgs,
}

/// Writes `svg` as `dir/name` (and its PNG when asked) and returns it.
fn save(dir: &Path, name: &str, svg: String, png: bool) -> anyhow::Result<String> {
    write_image(&svg, &dir.join(name), png).map_err(|(p, m)| anyhow::anyhow!("cannot write '{p}': {m}"))?;
    Ok(svg)
}

fn link(name: &str) -> (String, String) {
    (name.to_string(), name.to_string())
}

fn write(path: &Path, text: &str) -> anyhow::Result<()> {
    std::fs::write(path, text).with_context(|| format!("cannot write '{}'", path.display()))
}

/// Runs `rail analyze`.
pub fn run(c: &AnalyzeCmd) -> anyhow::Result<()> {
    let v30 = parse_speed(&c.speed).map_err(anyhow::Error::msg)?;
    let speeds = parse_speed_range(&c.speeds).map_err(anyhow::Error::msg)?;
    let (asm, p) = prepare(&c.m)?;
    let req = Request {
        speed_m_s: v30,
        speeds_m_s: speeds,
        alignment_psd: c.alignment_psd.clone(),
        gauge_psd: c.gauge_psd.clone(),
        band: ResponseRequest {
            output: c.output.clone(),
            f_min_hz: c.band.f_min,
            f_max_hz: c.band.f_max,
            points: c.band.points,
            ..ResponseRequest::default()
        },
    };
    let seed = asm.model.reference.is_some();
    let pb = progress_bar(req.speeds_m_s.len() * if seed { 4 } else { 2 }, "sweeps", "speeds");
    let r = analyze::run(&asm, &p, &req, &|| pb.inc(1))?;
    pb.finish_and_clear();
    std::fs::create_dir_all(&c.out).with_context(|| format!("cannot create '{}'", c.out.display()))?;
    let geom = VehicleGeometry::from_model(&asm.model, &p).map_err(anyhow::Error::msg)?;
    let html_path = render(&r, c, &asm.model, &geom)?;
    c.export.write(&r)?;
    if c.json {
        print_json(&r)?;
    }
    match r.stability.critical_speed_m_s {
        Some(v) => say!(c, "\ncritical speed: {:.1} km/h (least damping ratio = 0, as `rail stability`); above it the model hunts and has no stationary random response", v * 3.6),
        None => say!(c, "\nall speeds {:.0}-{:.0} km/h are stable", first(&r.stability.speeds_m_s) * 3.6, last(&r.stability.speeds_m_s) * 3.6),
    }
    say!(c, "PSDs are one-sided per Hz. Default spectra are FRA class 5 (the paper's Indian track data, Iyengar & Jaiswal, are not available); gauge enters through the same lateral input as alignment (the paper's assumption, docs/response.md).");
    say!(c, "wrote CSV and SVG files to {}; report: {}", c.out.display(), html_path.display());
    Ok(())
}

fn first(v: &[f64]) -> f64 {
    v.iter().copied().fold(f64::INFINITY, f64::min)
}

fn last(v: &[f64]) -> f64 {
    v.iter().copied().fold(0.0, f64::max)
}

/// Everything `rail analyze` writes and prints, from the result.
fn render(
    r: &Analysis,
    c: &AnalyzeCmd,
    model: &rail_core::model::Model,
    geom: &VehicleGeometry,
) -> anyhow::Result<PathBuf> {
    let out = |name: &str| c.out.join(name);
    let seed = r.seed;
    let fig = |n: u32| if seed { format!("Fig. {n}: ") } else { String::new() };
    // File names carry the paper's figure numbers for the seed model only.
    let fname = |n: u32, rest: &str| if seed { format!("fig{n}_{rest}") } else { rest.to_string() };
    say!(c, "== {}natural frequencies of (M, K_suspension) ==", if seed { "Table 1: " } else { "" });
    say!(c, "{}", super::modes::text(&r.modes, r.modes.dofs.len()).trim_end());
    let mut t1 = if seed {
        csv::header(&[("mode", ""), ("frequency", "Hz"), ("rigid", ""), ("reference", "Hz"), ("label", "")])
    } else {
        csv::header(&[("mode", ""), ("frequency", "Hz"), ("rigid", ""), ("label", "")])
    };
    t1.push('\n');
    for (i, m) in r.modes.modes.iter().enumerate() {
        let reference = if seed {
            format!("{},", m.reference_hz.map(|x| x.to_string()).unwrap_or_default())
        } else {
            String::new()
        };
        let f = m.frequency_hz.unwrap_or(f64::NAN);
        let _ = writeln!(t1, "{},{},{},{reference}\"{}\"", i + 1, f, m.rigid, m.label);
    }
    let modes_csv = if seed { "table1_modes.csv" } else { "modes.csv" };
    write(&out(modes_csv), &t1)?;
    let mut rep = Report::new(
        format!("rail analyze: {}", r.about.model),
        format!(
            "{} ({}); {} DOFs, {} bodies; written by rail {}",
            r.description.clone().unwrap_or_default(),
            r.about.model_file,
            r.modes.dofs.len(),
            r.bodies,
            env!("CARGO_PKG_VERSION")
        ),
    );
    {
        let sec = rep.section("model", "Model and parameter sources");
        sec.para(format!(
            "Model '{}' from {}. Source: {}.",
            r.about.model,
            r.about.model_file,
            model.source.clone().unwrap_or_else(|| "not given".into())
        ));
        if let Some(n) = &r.model_notes {
            sec.para(n.clone());
        }
        let rows: Vec<Vec<String>> = r
            .parameters
            .iter()
            .map(|q| {
                vec![
                    q.name.clone(),
                    q.value.map(|v| format!("{v:.6e}")).unwrap_or_else(|| "inf".into()),
                    q.unit.clone(),
                    q.definition.clone(),
                    q.source.clone().unwrap_or_else(|| "(no source given)".into()),
                ]
            })
            .collect();
        sec.table(
            "Parameters (values as used, SI units; --set overrides included)",
            &["name", "value", "unit", "definition", "source"],
            rows,
        );
        sec.provenance(vec![(
            "values".into(),
            "evaluated from the definitions in the model file, in dependency order".into(),
        )]);
    }
    {
        let sec = rep.section("table1", if seed { "Natural frequencies (Table 1)" } else { "Natural frequencies" });
        let rows: Vec<Vec<String>> = r
            .modes
            .modes
            .iter()
            .enumerate()
            .map(|(i, m)| {
                let mut row = vec![(i + 1).to_string(), format!("{:.4}", m.frequency_hz.unwrap_or(f64::NAN))];
                if seed {
                    row.push(m.reference_hz.map(|x| format!("{x:.4}")).unwrap_or_else(|| "-".into()));
                }
                row.push(if m.rigid { "rigid".into() } else { String::new() });
                row.push(m.label.clone());
                row
            })
            .collect();
        if seed {
            sec.table(
                "Natural frequencies of (M, K_suspension) beside the reference",
                &["mode", "f [Hz]", "reference f [Hz]", "", "label (kinetic-energy shares)"],
                rows,
            );
        } else {
            sec.table(
                "Natural frequencies of (M, K_suspension)",
                &["mode", "f [Hz]", "", "label (kinetic-energy shares)"],
                rows,
            );
        }
        sec.links(vec![link(modes_csv)]);
        // The first six flexible modes (the rest are in the CSV).
        for (i, m) in r.modes.modes.iter().enumerate().filter(|(_, m)| !m.rigid).take(6) {
            let title = format!("natural mode {}: {:.3} Hz, {}", i + 1, m.frequency_hz.unwrap_or(f64::NAN), m.label);
            let svg = save(
                &c.out,
                &format!("mode_{:02}.svg", i + 1),
                natural_mode_svg(geom, model, &m.shape, &title),
                c.png,
            )?;
            sec.figure(svg, format!("Mode {} seen from above and from behind.", i + 1));
        }
        let mut prov = vec![(
            "frequencies".into(),
            "generalized eigenproblem K_susp phi = omega^2 M phi (rail_core::modal::labelled_modes)".into(),
        )];
        if let Some(rf) = &r.modes.reference {
            prov.push(("reference".into(), rf.source.clone()));
        }
        if !geom.defaults.is_empty() {
            prov.push(("outline dimensions".into(), format!("defaults: {}", geom.defaults.join("; "))));
        }
        prov.push(("outlines".into(), "sizes from the model positions, rules in rail_core::report::modeshape".into()));
        sec.provenance(prov);
    }

    // The output every response figure shows.
    let shown = &r.inputs[0].sweep;
    let what = format!(
        "{} ({})",
        r.inputs[0].at_speed.as_ref().map(|x| x.output_description.clone()).unwrap_or_else(|| shown.output.clone()),
        shown.output
    );
    let (du, df, au) = unit_words(shown.rotation);
    let (ag, a_scale) = if shown.rotation { (au, 1.0) } else { ("g", 1.0 / G) };
    let kmh_text = csv::display(r.speed_m_s * 3.6);
    say!(c, "\n== Random response of {what}, one-sided PSDs, band {}-{} Hz ==", c.band.f_min, c.band.f_max);
    if let Some(re) = r.inputs.iter().find_map(|p| p.at_speed.as_ref()) {
        let lead = re.inputs.iter().position(|n| *n == re.leading_input).unwrap_or(0);
        say!(
            c,
            "leading wheelset: {} (largest x = {:.3} m; x = direction of travel)",
            re.leading_input,
            re.input_x_m[lead]
        );
        let lags: Vec<String> =
            re.inputs.iter().zip(&re.distance_behind_leader_m).map(|(n, d)| format!("{n} {d:.3} m")).collect();
        say!(c, "distances behind the leader: {}", lags.join(", "));
    }
    let figs = [(5, 6, 2), (7, 8, 3)];
    for (part, (fd, fa, ft)) in r.inputs.iter().zip(figs) {
        let input = part.input.as_str();
        say!(c, "{input}: PSD '{}', {}", part.sweep.psd, verified(part.sweep.psd_constants_verified));
        let Some(re) = &part.at_speed else {
            let msg = part.at_speed_message.clone().unwrap_or_default();
            say!(c, "{input}: no PSD figures at {kmh_text} km/h: {msg}");
            rep.section(&format!("psd_{input}"), format!("Track {input}: response PSDs at {kmh_text} km/h"))
                .para(format!("No stationary random response at {kmh_text} km/h: {msg}"));
            continue;
        };
        let rp = part.at_speed_paper.as_ref();
        let psd_name = format!("psd_{input}_{}kmh.csv", kmh_text.replace('.', "p"));
        write(&out(&psd_name), &csv::psd(re))?;
        let pts = |r: &Response, x: &[f64], s: f64| -> Vec<(f64, f64)> {
            r.f_hz.iter().copied().zip(x.iter().map(|y| y * s)).collect()
        };
        let track_plot = Plot::new(
            format!("{}track {input} PSD at {kmh_text} km/h ({})", fig(ft), re.psd),
            "frequency f [Hz]",
            "S_u [m^2/Hz]",
        )
        .log_x()
        .log_y()
        .with(Series::line(re.psd.as_str(), pts(re, &re.input_psd, 1.0)));
        let u = &re.output_unit;
        let mut disp_plot = Plot::new(
            format!("{}displacement PSD of {what}, {input}, {kmh_text} km/h", fig(fd)),
            "frequency f [Hz]",
            format!("S_x [{u}^2/Hz]"),
        )
        .log_x()
        .log_y()
        .with(Series::line("exact", pts(re, &re.displacement_psd, 1.0)).width(2.8));
        let mut acc_plot = Plot::new(
            format!("{}acceleration PSD of {what}, {input}, {kmh_text} km/h", fig(fa)),
            "frequency f [Hz]",
            format!("S_a [{ag}^2/Hz]"),
        )
        .log_x()
        .log_y()
        .with(Series::line("exact", pts(re, &re.acceleration_psd, a_scale * a_scale)).width(2.8));
        if let Some(rp) = rp {
            disp_plot =
                disp_plot.with(Series::line("paper eq (9)", pts(rp, &rp.displacement_psd, 1.0)).dashed().width(1.6));
            acc_plot = acc_plot.with(
                Series::line("paper eq (9)", pts(rp, &rp.acceleration_psd, a_scale * a_scale)).dashed().width(1.6),
            );
        }
        let sec = rep
            .section(&format!("psd_{input}"), format!("Track {input} spectrum and response PSDs at {kmh_text} km/h"));
        sec.para(format!("Spectrum '{}': {}. {}.", re.psd, re.psd_description, verified(re.psd_constants_verified)));
        for (plot, name, what) in [
            (&track_plot, fname(ft, &format!("track_{input}.svg")), "input PSD seen at the wheelset at this speed"),
            (&disp_plot, fname(fd, &format!("displacement_{input}.svg")), "displacement PSD of the output"),
            (&acc_plot, fname(fa, &format!("acceleration_{input}.svg")), "acceleration PSD of the output"),
        ] {
            let svg = save(&c.out, &name, plot.to_svg()?, c.png)?;
            sec.figure(svg, format!("{what} ({name})"));
        }
        sec.links(vec![link(&psd_name)]);
        let paper_note = rp
            .map(|rp| {
                format!(
                    " (paper formula {:.3} {du}, {:.4} {ag})",
                    rp.rms_displacement * df,
                    rp.rms_acceleration * a_scale
                )
            })
            .unwrap_or_default();
        say!(
            c,
            "  {kmh_text} km/h: RMS displacement {:.3} {du}, acceleration {:.4} {ag}{paper_note}; {}",
            re.rms_displacement * df,
            re.rms_acceleration * a_scale,
            ride_text(&re.ride)
        );
        let col = |x: Option<String>| x.unwrap_or_else(|| "-".into());
        let mut rows = vec![
            vec![
                "RMS displacement".into(),
                format!("{:.4}", re.rms_displacement * df),
                col(rp.map(|rp| format!("{:.4}", rp.rms_displacement * df))),
                du.into(),
            ],
            vec![
                "RMS acceleration".into(),
                format!("{:.5}", re.rms_acceleration * a_scale),
                col(rp.map(|rp| format!("{:.5}", rp.rms_acceleration * a_scale))),
                ag.into(),
            ],
        ];
        if let (Some(aw), Some(axis)) = (re.ride.a_w_m_s2, &re.ride.ride_axis) {
            rows.push(vec![
                format!("a_w (EN 12299 {}, {axis})", re.ride.weighting.as_deref().unwrap_or("")),
                format!("{aw:.5}"),
                "-".into(),
                "m/s^2".into(),
            ]);
            rows.push(vec![
                format!("Sperling Wz ({axis})"),
                col(re.ride.sperling_wz.map(|w| format!("{w:.3}"))),
                "-".into(),
                "-".into(),
            ]);
        }
        if !seed {
            for row in &mut rows {
                row.remove(2);
            }
        }
        let head: &[&str] =
            if seed { &["quantity", "exact", "paper eq (9)", "unit"] } else { &["quantity", "value", "unit"] };
        sec.table(format!("RMS over {}-{} Hz at {kmh_text} km/h", c.band.f_min, c.band.f_max), head, rows);
        sec.provenance(vec![
            ("PSDs".into(), "seed paper eqs (8)-(10): S_out = sum_ij alpha_i conj(alpha_j) S_u e^{-i w (tau_i - tau_j)} (exact) or the paper's eq (9); receptances by modal superposition (rail_core::response)".into()),
            ("RMS".into(), "integral of the one-sided PSD over the band (rail_core::response::integrate)".into()),
            ("ride indices".into(), "EN 12299 weighting by the output's axis (Wd lateral/longitudinal, Wb vertical; ISO 8041 parameters) and Sperling's lateral or vertical weighting; none for an angle (rail_core::comfort::RideAxis)".into()),
        ]);
    }

    if let Some(fc) = &r.formula_comparison {
        let (re, rp) = (&fc.exact, &fc.paper);
        let kmh = r.speed_m_s * 3.6;
        let series = |x: &Response| -> Vec<(f64, f64)> {
            x.f_hz.iter().copied().zip(x.acceleration_psd.iter().map(|y| y / (G * G))).collect()
        };
        let spec = &fc.output;
        let plot = Plot::new(format!("exact vs paper eq (9): car lateral acceleration PSD above the leading wheelset ({spec}), alignment, {kmh:.0} km/h"), "frequency f [Hz]", "S_a [g^2/Hz]")
            .log_x()
            .log_y()
            .with(Series::line("exact", series(re)).width(2.8))
            .with(Series::line("paper eq (9)", series(rp)).dashed().width(1.6));
        let svg = save(&c.out, "formula_exact_vs_paper.svg", plot.to_svg()?, c.png)?;
        rep.section("formula", "Exact formula versus the paper's eq (9)")
            .para(format!("At a car point above the leading wheelset ({spec}) car yaw enters, and the phases that eq (9) drops matter: RMS acceleration {:.4e} (exact) vs {:.4e} m/s^2 (eq 9), {:+.1} %.", re.rms_acceleration, rp.rms_acceleration, (rp.rms_acceleration / re.rms_acceleration - 1.0) * 100.0))
            .figure(svg, "formula_exact_vs_paper.svg");
        say!(c,
            "exact vs paper eq (9) at {spec} (car above the leading wheelset), alignment, {kmh:.0} km/h: RMS acceleration {:.4e} vs {:.4e} m/s^2 ({:+.1} %), displacement {:.3} vs {:.3} mm",
            re.rms_acceleration,
            rp.rms_acceleration,
            (rp.rms_acceleration / re.rms_acceleration - 1.0) * 100.0,
            re.rms_displacement * 1e3,
            rp.rms_displacement * 1e3
        );
    }

    speed_section(r, c, &mut rep, &what, (du, df, au), (ag, a_scale))?;
    stability_section(r, c, &mut rep, model, geom)?;

    if let Some(sens) = &r.sensitivity {
        let rows: Vec<Vec<String>> = sens
            .modes
            .iter()
            .map(|m| {
                let top: Vec<String> = m
                    .ranking
                    .iter()
                    .filter(|&&j| m.normalized[j].is_some())
                    .take(3)
                    .map(|&j| format!("{} {:+.3}", sens.parameters.parameters[j], m.normalized[j].unwrap_or(0.0)))
                    .collect();
                vec![m.mode.to_string(), format!("{:.4}", m.frequency_hz), m.label.clone(), top.join(", ")]
            })
            .collect();
        rep.section("sensitivity", "Sensitivities of the natural frequencies")
            .table("Largest normalized sensitivities (p/f) df/dp per mode", &["mode", "f [Hz]", "label", "top parameters"], rows)
            .provenance(vec![("derivatives".into(), "exact symbolic derivatives of M and K_susp, first-order eigenvalue perturbation (rail_core::sensitivity::frequency_sensitivities)".into())]);
    }
    let html_path = match &c.html {
        Some(p) if !p.as_os_str().is_empty() => p.clone(),
        _ => out("report.html"),
    };
    rep.write(&html_path).map_err(anyhow::Error::msg)?;
    Ok(html_path)
}

fn verified(v: bool) -> &'static str {
    if v {
        "constants verified against a cited source"
    } else {
        "constants UNVERIFIED (see docs/track-spectra.md)"
    }
}

/// The RMS and ride indices versus speed: table, CSV, figures.
fn speed_section(
    r: &Analysis,
    c: &AnalyzeCmd,
    rep: &mut Report,
    what: &str,
    (du, df, au): (&str, f64, &str),
    (ag, a_scale): (&str, f64),
) -> anyhow::Result<()> {
    let seed = r.seed;
    let fig = |n: u32| if seed { format!("Fig. {n}: ") } else { String::new() };
    let fname = |n: u32, rest: &str| if seed { format!("fig{n}_{rest}") } else { rest.to_string() };
    let shown = &r.inputs[0].sweep;
    let vu = format!("{}/s", shown.output_unit);
    let mut cells: Vec<(&str, &str)> = vec![
        ("speed", "km/h"),
        ("input", ""),
        ("stable", ""),
        ("rms_displacement", du),
        ("rms_velocity", vu.as_str()),
        ("rms_acceleration", au),
    ];
    if seed {
        cells.extend([("rms_displacement_paper_formula", du), ("rms_acceleration_paper_formula", au)]);
    }
    cells.extend([("a_w", "m/s^2"), ("sperling_wz", "")]);
    let ncols = cells.len();
    let mut table = csv::header(&cells);
    table.push('\n');
    say!(
        c,
        "\n== {}RMS and ride indices versus speed (exact formula; band {}-{} Hz) ==",
        if seed { "Figs 9-10: " } else { "" },
        c.band.f_min,
        c.band.f_max
    );
    say!(
        c,
        "{:>7}  {:<9}  {:>10}  {:>10}  {:>10}  {:>10}  {:>10}  {:>6}",
        "km/h",
        "input",
        format!("disp {du}"),
        format!("acc {ag}"),
        if seed { "disp(eq9)" } else { "" },
        if seed { "acc(eq9)" } else { "" },
        "a_w m/s2",
        "Wz"
    );
    let mut fig9 = Plot::new(
        format!("{}RMS acceleration of {what} versus speed", fig(9)),
        "speed v [km/h]",
        format!("RMS acceleration [{ag}]"),
    );
    let mut fig10 = Plot::new(
        format!("{}RMS displacement of {what} versus speed", fig(10)),
        "speed v [km/h]",
        format!("RMS displacement [{du}]"),
    );
    let axis_word = r.inputs[0].at_speed.as_ref().and_then(|x| x.ride.ride_axis.clone()).unwrap_or_else(|| {
        if shown.rotation {
            String::new()
        } else {
            shown.output_direction.clone()
        }
    });
    let weighting = shown.weighting.clone().unwrap_or_default();
    let mut figwz =
        Plot::new(format!("Sperling ride index Wz ({axis_word}) of {what} versus speed"), "speed v [km/h]", "Wz [-]");
    let mut figwd = Plot::new(
        format!("EN 12299 {weighting}-weighted RMS {axis_word} acceleration of {what}"),
        "speed v [km/h]",
        "a_w [m/s^2]",
    );
    let opt = |x: Option<f64>| x.map(|x| x.to_string()).unwrap_or_default();
    let dash_opt = |x: Option<f64>, p: usize| x.map(|x| format!("{x:.p$}")).unwrap_or_else(|| "-".into());
    for (k, part) in r.inputs.iter().enumerate() {
        let (re, rp): (&Sweep, Option<&Sweep>) = (&part.sweep, part.sweep_paper.as_ref());
        let input = part.input.as_str();
        let color = PALETTE[k % PALETTE.len()];
        let marker = if k == 0 { Marker::Circle } else { Marker::Square };
        let (mut s9, mut s10, mut swz, mut swd, mut s9p, mut s10p) = (vec![], vec![], vec![], vec![], vec![], vec![]);
        for j in 0..re.speeds_m_s.len() {
            let kmh = re.speeds_m_s[j] * 3.6;
            let kmh_text = csv::display(kmh);
            let q = rp
                .filter(|rp| rp.stable.get(j) == Some(&true))
                .map(|rp| (rp.rms_displacement[j], rp.rms_acceleration[j]));
            match (re.rms_displacement[j], re.rms_acceleration[j]) {
                (Some(d), Some(a)) => {
                    let paper = if seed {
                        format!("{},{},", opt(q.and_then(|q| q.0).map(|x| x * df)), opt(q.and_then(|q| q.1)))
                    } else {
                        String::new()
                    };
                    let _ = writeln!(
                        table,
                        "{kmh_text},{input},true,{},{},{},{paper}{},{}",
                        d * df,
                        re.rms_velocity[j].unwrap_or(f64::NAN),
                        a,
                        opt(re.a_w_m_s2[j]),
                        opt(re.sperling_wz[j])
                    );
                    say!(
                        c,
                        "{kmh:>7.1}  {input:<9}  {:>10.3}  {:>10.4}  {:>10}  {:>10}  {:>10}  {:>6}",
                        d * df,
                        a * a_scale,
                        dash_opt(q.and_then(|q| q.0).map(|x| x * df), 3),
                        dash_opt(q.and_then(|q| q.1).map(|x| x * a_scale), 4),
                        dash_opt(re.a_w_m_s2[j], 4),
                        dash_opt(re.sperling_wz[j], 2)
                    );
                    s9.push((kmh, a * a_scale));
                    s10.push((kmh, d * df));
                    if let Some((Some(qd), Some(qa))) = q {
                        s9p.push((kmh, qa * a_scale));
                        s10p.push((kmh, qd * df));
                    }
                    if let Some(w) = re.sperling_wz[j] {
                        swz.push((kmh, w));
                    }
                    if let Some(x) = re.a_w_m_s2[j] {
                        swd.push((kmh, x));
                    }
                }
                _ => {
                    let _ = writeln!(table, "{kmh_text},{input},false{}", ",".repeat(ncols - 3));
                    say!(c, "{kmh:>7.1}  {input:<9}  unstable: no stationary response");
                }
            }
        }
        fig9 = fig9.with(Series::line(format!("{input}, exact"), s9).color(color));
        fig10 = fig10.with(Series::line(format!("{input}, exact"), s10).color(color));
        if seed {
            fig9 = fig9.with(Series::scatter(format!("{input}, paper eq (9)"), s9p).color(color).marker(marker));
            fig10 = fig10.with(Series::scatter(format!("{input}, paper eq (9)"), s10p).color(color).marker(marker));
        }
        let dash = if k == 0 { Dash::Solid } else { Dash::Dashed };
        figwz = figwz.with(Series::line(input, swz).color(color).dash(dash).marker(marker));
        figwd = figwd.with(Series::line(input, swd).color(color).dash(dash).marker(marker));
    }
    write(&c.out.join("rms_vs_speed.csv"), &table)?;
    let speeds = &r.stability.speeds_m_s;
    let vck = r.stability.critical_speed_m_s.map(|v| v * 3.6);
    let range = (first(speeds) * 3.6, last(speeds) * 3.6);
    let fig9 = with_stability(fig9, vck, range);
    let fig10 = with_stability(fig10, vck, range);
    let figwz = with_sperling(with_stability(figwz, vck, range));
    let figwd = with_en12299(with_stability(figwd, vck, range));
    let sec = rep.section(
        "speed",
        if seed {
            "RMS response and ride comfort versus speed (Figs 9-10)"
        } else {
            "RMS response and ride comfort versus speed"
        },
    );
    sec.para(match vck {
        Some(v) => format!("Linear critical speed {v:.1} km/h (first onset of instability, rail_core::stability::root_locus, the routine of rail stability, the crossing bracketed to 0.001 km/h by following the crossing mode (docs/stability.md)): above it the model hunts and has no stationary random response; the shaded range marks it."),
        None => format!("All speeds {:.0}-{:.0} km/h are stable.", range.0, range.1),
    });
    // Ride figures only for a translational output (an angle has no ride index).
    let ride_figs = !shown.rotation;
    for (plot, name) in [
        (&fig9, fname(9, "acceleration_rms.svg")),
        (&fig10, fname(10, "displacement_rms.svg")),
        (&figwz, "ride_sperling_wz.svg".to_string()),
        (&figwd, "ride_en12299_awd.svg".to_string()),
    ]
    .into_iter()
    .filter(|(_, n)| ride_figs || !n.starts_with("ride_"))
    {
        match plot.to_svg() {
            Ok(svg) => {
                let svg = save(&c.out, &name, svg, c.png)?;
                sec.figure(svg, name);
            }
            // No stable speed at all: say so instead of failing the analysis.
            Err(x) => say!(c, "note: {x}"),
        }
    }
    sec.links(vec![link("rms_vs_speed.csv")]);
    sec.provenance(vec![
        ("Sperling thresholds".into(), "Wz 2.5 / 3 / 3.5 (scale in rail_core::comfort, Urban Rail Transit 2015 Table 4)".into()),
        ("EN 12299 bands".into(), "EN 12299:2009 comfort scale of N_MV (<1 very comfortable, 1-2 comfortable, 2-4 medium, 4-5 uncomfortable, >5 very uncomfortable) drawn at a_wd = N/6: the lateral term of N_MV = 6 sqrt(sum a_P95^2) with the 95th percentile replaced by the stationary RMS, a lower bound; indicative only".into()),
    ]);
    Ok(())
}

/// Damped modes and stability over the sweep's speeds.
fn stability_section(
    r: &Analysis,
    c: &AnalyzeCmd,
    rep: &mut Report,
    model: &rail_core::model::Model,
    geom: &VehicleGeometry,
) -> anyhow::Result<()> {
    let sr = &r.stability;
    let sec = rep.section("stability", "Damped modes and stability");
    let verdict = match (sr.critical_speed_m_s, sr.critical_speed_bracket_m_s) {
        (Some(v), Some(b)) => {
            format!("critical speed {:.2} km/h, bracket [{:.2}, {:.2}] km/h", v * 3.6, b[0] * 3.6, b[1] * 3.6)
        }
        _ if sr.status == "unstable from the lowest speed" => {
            format!("unstable already at {:.1} km/h", first(&sr.speeds_m_s) * 3.6)
        }
        _ => format!("no critical speed up to {:.1} km/h", last(&sr.speeds_m_s) * 3.6),
    };
    sec.para(format!("Eigenvalues of the state matrix A(v) over {} speeds: {verdict}.", sr.speeds_m_s.len()));
    for (stem, plot) in stability_figures(sr) {
        let name = format!("stability_{stem}.svg");
        if let Ok(svg) = plot.to_svg() {
            sec.figure(save(&c.out, &name, svg, c.png)?, name);
        }
    }
    if let (Some(h), Some(hv)) = (&sr.hunting_mode, sr.hunting_speed_m_s) {
        let shape: Vec<_> = h.shape.iter().map(|z| z.0).collect();
        let title = format!(
            "hunting mode at {:.1} km/h: {:.3} Hz, zeta {:+.2e}, {}",
            hv * 3.6,
            h.frequency_hz,
            h.damping_ratio,
            h.label
        );
        sec.figure(
            save(&c.out, "mode_hunting.svg", damped_mode_svg(geom, model, &shape, &title), c.png)?,
            "The hunting mode at four phases, a quarter period apart.",
        );
        let rows: Vec<Vec<String>> = sr
            .modes_at_hunting_speed
            .iter()
            .flat_map(|at| at.modes.iter())
            .filter(|m| !m.neutral)
            .map(|m| {
                vec![
                    format!("{:.3}", m.frequency_hz),
                    format!("{:+.4}", m.damping_ratio),
                    format!("{:.4e} {:+.4e}i", m.eigenvalue.0.re, m.eigenvalue.0.im),
                    m.label.clone(),
                ]
            })
            .collect();
        sec.table(
            format!("Damped modes at {:.1} km/h (non-neutral, least damped first)", hv * 3.6),
            &["f [Hz]", "zeta", "lambda [1/s]", "mode"],
            rows,
        );
    }
    sec.provenance(vec![("eigenvalues".into(), "balanced Hessenberg-QR of A(v) = [0 I; -M^-1 K(v) -M^-1 C(v)] (rail_core::damped), critical speed: the onset bracketed to the tolerance by following the crossing mode with Newton on its eigenpair, decompositions at the ends (rail_core::stability::root_locus, docs/stability.md)".into())]);
    Ok(())
}
