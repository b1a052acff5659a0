//! `rail analyze`: the whole analysis of a model (natural frequencies and
//! mode shapes, random response PSDs, RMS and ride indices versus speed,
//! stability, sensitivities) into CSV and SVG files and an HTML report.
//! The seed paper's parts (Table 1 beside the published frequencies, the
//! figure numbers, the paper's eq (9) beside the exact formula) appear only
//! for a model that carries reference values (`[model.reference]`).

use super::common::{prepare, ModelArgs};
use super::modes::print_modes;
use super::response::{
    prepare_response, psd_csv, ride, ride_text, unit_words, BandArgs, ResponseArgs, DEFAULT_ALIGNMENT_PSD,
    DEFAULT_GAUGE_PSD,
};
use super::sweep::{progress, sweep_rows};
use super::track::verified_note;
use anyhow::Context as _;
use clap::Args;
use rail_core::modal;
use rail_core::plot::{write_image, Dash, Marker, Plot, Series, PALETTE};
use rail_core::report::csv;
use rail_core::report::figures::{stability_figures, with_en12299, with_sperling, with_stability};
use rail_core::report::html::Report;
use rail_core::report::modeshape::{damped_mode_svg, natural_mode_svg, VehicleGeometry};
use rail_core::response::{InputGeometry, ResponseError, SpeedResponse, G};
use rail_core::stability::StabilityCriterion;
use rail_core::units::{parse_speed, parse_speed_range};
use rail_core::{sensitivity, stability};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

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
}

/// Writes `svg` as `dir/name` (and its PNG when asked) and returns it.
fn save(dir: &Path, name: &str, svg: String, png: bool) -> anyhow::Result<String> {
    write_image(&svg, &dir.join(name), png).map_err(|(p, m)| anyhow::anyhow!("cannot write '{p}': {m}"))?;
    Ok(svg)
}

fn plot_svg(plot: &Plot) -> anyhow::Result<String> {
    Ok(plot.to_svg()?)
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
    if !(v30 > 0.0) {
        anyhow::bail!("--speed {}: the speed must be > 0", c.speed);
    }
    let speeds = parse_speed_range(&c.speeds).map_err(anyhow::Error::msg)?;
    if let Some(bad) = speeds.iter().find(|v| !(**v > 0.0)) {
        anyhow::bail!("--speeds {}: speed {bad} m/s is not > 0", c.speeds);
    }
    std::fs::create_dir_all(&c.out).with_context(|| format!("cannot create '{}'", c.out.display()))?;
    let out = |name: &str| c.out.join(name);

    // Natural frequencies: the same function and formatting as `rail
    // modes`; "Table 1" and its reference column only where the model
    // quotes published frequencies.
    let (asm, p) = prepare(&c.m)?;
    let seed = asm.model.reference.is_some();
    let fig = |n: u32| if seed { format!("Fig. {n}: ") } else { String::new() };
    // File names carry the paper's figure numbers for the seed model only.
    let fname = |n: u32, rest: &str| if seed { format!("fig{n}_{rest}") } else { rest.to_string() };
    let mats = asm.evaluate(&p, None)?;
    let lm = modal::labelled_modes(&asm.model, &p, &mats.m, &mats.k_susp)?;
    println!("== {}natural frequencies of (M, K_suspension) ==", if seed { "Table 1: " } else { "" });
    print_modes(&asm.model, &lm, &mats);
    let mut t1 = if seed {
        csv::header(&[("mode", ""), ("frequency", "Hz"), ("rigid", ""), ("reference", "Hz"), ("label", "")])
    } else {
        csv::header(&[("mode", ""), ("frequency", "Hz"), ("rigid", ""), ("label", "")])
    };
    t1.push('\n');
    let freqs = lm.modes.frequencies_hz();
    let partners =
        asm.model.reference.as_ref().map(|r| {
            rail_core::compare::reference_partners(&freqs, &lm.modes.without_frequency(), &r.frequencies_hz).0
        });
    for i in 0..lm.modes.len() {
        let refv = partners.as_ref().and_then(|p| p[i]);
        let reference =
            if seed { format!("{},", refv.map(|x| x.to_string()).unwrap_or_default()) } else { String::new() };
        let _ = writeln!(
            t1,
            "{},{},{},{reference}\"{}\"",
            i + 1,
            lm.modes.frequency_hz(i),
            lm.modes.rigid[i],
            lm.labels[i]
        );
    }
    let modes_csv = if seed { "table1_modes.csv" } else { "modes.csv" };
    write(&out(modes_csv), &t1)?;
    let model = &asm.model;
    let mut rep = Report::new(
        format!("rail analyze: {}", model.name),
        format!(
            "{} ({}); {} DOFs, {} bodies; written by rail {}",
            model.description.clone().unwrap_or_default(),
            model.file,
            model.ndof(),
            model.bodies.len(),
            env!("CARGO_PKG_VERSION")
        ),
    );
    {
        let sec = rep.section("model", "Model and parameter sources");
        sec.para(format!(
            "Model '{}' from {}. Source: {}.",
            model.name,
            model.file,
            model.source.clone().unwrap_or_else(|| "not given".into())
        ));
        if let Some(n) = &model.notes {
            sec.para(n.clone());
        }
        let rows: Vec<Vec<String>> = model
            .parameters
            .iter()
            .enumerate()
            .map(|(j, q)| {
                vec![
                    q.name.clone(),
                    format!("{:.6e}", p[j]),
                    q.si_unit().unwrap_or_default(),
                    q.text.clone(),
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
        let rows: Vec<Vec<String>> = (0..lm.modes.len())
            .map(|i| {
                let refv = partners.as_ref().and_then(|p| p[i]);
                let mut row = vec![(i + 1).to_string(), format!("{:.4}", lm.modes.frequency_hz(i))];
                if seed {
                    row.push(refv.map(|x| format!("{x:.4}")).unwrap_or_else(|| "-".into()));
                }
                row.push(if lm.modes.rigid[i] { "rigid".into() } else { String::new() });
                row.push(lm.labels[i].clone());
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
        let geom = VehicleGeometry::from_model(model, &p).map_err(anyhow::Error::msg)?;
        // The first six flexible modes (the rest are in table1_modes.csv).
        for i in (0..lm.modes.len()).filter(|&i| !lm.modes.rigid[i]).take(6) {
            let phi: Vec<f64> = lm.modes.shapes.column(i).iter().copied().collect();
            let title = format!("natural mode {}: {:.3} Hz, {}", i + 1, lm.modes.frequency_hz(i), lm.labels[i]);
            let svg =
                save(&c.out, &format!("mode_{:02}.svg", i + 1), natural_mode_svg(&geom, model, &phi, &title), c.png)?;
            sec.figure(svg, format!("Mode {} seen from above and from behind.", i + 1));
        }
        let mut prov = vec![(
            "frequencies".into(),
            "generalized eigenproblem K_susp phi = omega^2 M phi (rail_core::modal::labelled_modes)".into(),
        )];
        if let Some(r) = &model.reference {
            prov.push(("reference".into(), r.source.clone()));
        }
        if !geom.defaults.is_empty() {
            prov.push(("outline dimensions".into(), format!("defaults: {}", geom.defaults.join("; "))));
        }
        prov.push(("outlines".into(), "sizes from the model positions, rules in rail_core::report::modeshape".into()));
        sec.provenance(prov);
    }

    let base = |input: &str, psd: &str, formula: &str| ResponseArgs {
        m: c.m.clone(),
        psd: Some(psd.to_string()),
        input: input.to_string(),
        track_class: None,
        gauge_psd: None,
        vertical_psd: None,
        cross_level_psd: None,
        output: c.output.clone().into_iter().collect(),
        formula: formula.into(),
        band: c.band,
        spacing: "log".into(),
        refine: 1.0,
        dense: false,
    };
    let inputs = [("alignment", c.alignment_psd.as_str()), ("gauge", c.gauge_psd.as_str())];
    let mut summary = Vec::new();
    let figs = [("alignment", 5, 6, 2), ("gauge", 7, 8, 3)];
    // The output every response figure shows (the model's default unless --output).
    let shown = prepare_response(&base("alignment", &c.alignment_psd, "exact"))?.output;
    let what = format!("{} ({})", shown.description, shown.name);
    let (du, df, au) = unit_words(&shown);
    let (ag, a_scale) = if shown.rotation { (au, 1.0) } else { ("g", 1.0 / G) };
    println!("\n== Random response of {what}, one-sided PSDs, band {}-{} Hz ==", c.band.f_min, c.band.f_max);
    for ((input, psd), (_, fd, fa, ft)) in inputs.iter().zip(figs) {
        let ex = prepare_response(&base(input, psd, "exact"))?;
        // The paper's eq (9) beside the exact form: for the seed model only.
        let pa = if seed { Some(prepare_response(&base(input, psd, "paper"))?) } else { None };
        if summary.is_empty() {
            println!(
                "{}",
                ex.header()
                    .lines()
                    .filter(|l| l.starts_with("leading") || l.starts_with("distances"))
                    .collect::<Vec<_>>()
                    .join("\n")
            );
        }
        println!(
            "{input}: PSD '{}' ({}), {}",
            ex.spectrum.name(),
            ex.spectrum.description(),
            verified_note(&ex.spectrum)
        );
        let kmh_text = csv::display(v30 * 3.6);
        let re = match ex.run(v30) {
            Ok(a) => a,
            // No stationary response at this speed (the vehicle hunts):
            // say so and go on with the rest of the analysis.
            Err(x @ ResponseError::Unstable { .. }) => {
                println!("{input}: no PSD figures at {kmh_text} km/h: {x}");
                rep.section(&format!("psd_{input}"), format!("Track {input}: response PSDs at {kmh_text} km/h"))
                    .para(format!("No stationary random response at {kmh_text} km/h: {x}"));
                let pb = progress(speeds.len(), &format!("{input} sweep"));
                let rows_e = sweep_rows(&ex, &speeds, &pb)?;
                let rows_p = match &pa {
                    Some(pa) => Some(sweep_rows(pa, &speeds, &pb)?),
                    None => None,
                };
                pb.finish_and_clear();
                summary.push((input.to_string(), rows_e, rows_p));
                continue;
            }
            Err(x) => return Err(anyhow::Error::new(x).context(format!("{input} at {kmh_text} km/h"))),
        };
        let rp = match &pa {
            Some(pa) => {
                Some(pa.run(v30).map_err(|x| anyhow::Error::new(x).context(format!("{input} at {kmh_text} km/h")))?)
            }
            None => None,
        };
        let psd_name = format!("psd_{input}_{}kmh.csv", kmh_text.replace('.', "p"));
        write(&out(&psd_name), &psd_csv(&re, &ex.output))?;
        let f = &re.psd.f_hz;
        let pts = |x: &[f64], s: f64| -> Vec<(f64, f64)> { f.iter().copied().zip(x.iter().map(|y| y * s)).collect() };
        let ptsp = |r: &SpeedResponse, x: &[f64], s: f64| -> Vec<(f64, f64)> {
            r.psd.f_hz.iter().copied().zip(x.iter().map(|y| y * s)).collect()
        };
        let track_plot = Plot::new(
            format!("{}track {input} PSD at {kmh_text} km/h ({})", fig(ft), ex.spectrum.name()),
            "frequency f [Hz]",
            "S_u [m^2/Hz]",
        )
        .log_x()
        .log_y()
        .with(Series::line(ex.spectrum.name(), pts(&re.psd.input, 1.0)));
        let u = shown.unit();
        let mut disp_plot = Plot::new(
            format!("{}displacement PSD of {what}, {input}, {kmh_text} km/h", fig(fd)),
            "frequency f [Hz]",
            format!("S_x [{u}^2/Hz]"),
        )
        .log_x()
        .log_y()
        .with(Series::line("exact", pts(&re.psd.displacement, 1.0)).width(2.8));
        let mut acc_plot = Plot::new(
            format!("{}acceleration PSD of {what}, {input}, {kmh_text} km/h", fig(fa)),
            "frequency f [Hz]",
            format!("S_a [{ag}^2/Hz]"),
        )
        .log_x()
        .log_y()
        .with(Series::line("exact", pts(&re.psd.acceleration(), a_scale * a_scale)).width(2.8));
        if let Some(rp) = &rp {
            disp_plot =
                disp_plot.with(Series::line("paper eq (9)", ptsp(rp, &rp.psd.displacement, 1.0)).dashed().width(1.6));
            acc_plot = acc_plot.with(
                Series::line("paper eq (9)", ptsp(rp, &rp.psd.acceleration(), a_scale * a_scale)).dashed().width(1.6),
            );
        }
        let csv_name = psd_name.clone();
        let sec = rep
            .section(&format!("psd_{input}"), format!("Track {input} spectrum and response PSDs at {kmh_text} km/h"));
        sec.para(format!(
            "Spectrum '{}': {}. {}.",
            ex.spectrum.name(),
            ex.spectrum.description(),
            verified_note(&ex.spectrum)
        ));
        for (plot, name, what) in [
            (&track_plot, fname(ft, &format!("track_{input}.svg")), "input PSD seen at the wheelset at this speed"),
            (&disp_plot, fname(fd, &format!("displacement_{input}.svg")), "displacement PSD of the output"),
            (&acc_plot, fname(fa, &format!("acceleration_{input}.svg")), "acceleration PSD of the output"),
        ] {
            let svg = save(&c.out, &name, plot_svg(plot)?, c.png)?;
            sec.figure(svg, format!("{what} ({name})"));
        }
        sec.links(vec![link(&csv_name)]);
        let ri = ride(&ex.output, &re)?;
        let paper_note = rp
            .as_ref()
            .map(|rp| {
                format!(
                    " (paper formula {:.3} {du}, {:.4} {ag})",
                    rp.rms.displacement * df,
                    rp.rms.acceleration * a_scale
                )
            })
            .unwrap_or_default();
        println!(
            "  {kmh_text} km/h: RMS displacement {:.3} {du}, acceleration {:.4} {ag}{paper_note}; {}",
            re.rms.displacement * df,
            re.rms.acceleration * a_scale,
            ride_text(&ex.output, &ri)
        );
        let col = |x: Option<String>| x.unwrap_or_else(|| "-".into());
        let mut rows = vec![
            vec![
                "RMS displacement".into(),
                format!("{:.4}", re.rms.displacement * df),
                col(rp.as_ref().map(|rp| format!("{:.4}", rp.rms.displacement * df))),
                du.into(),
            ],
            vec![
                "RMS acceleration".into(),
                format!("{:.5}", re.rms.acceleration * a_scale),
                col(rp.as_ref().map(|rp| format!("{:.5}", rp.rms.acceleration * a_scale))),
                ag.into(),
            ],
        ];
        if let Some(ri) = &ri {
            rows.push(vec![
                format!("a_w (EN 12299 {}, {})", ri.weighting, ri.axis.word()),
                format!("{:.5}", ri.a_w),
                "-".into(),
                "m/s^2".into(),
            ]);
            rows.push(vec![
                format!("Sperling Wz ({})", ri.axis.word()),
                col(ri.wz.map(|w| format!("{w:.3}"))),
                "-".into(),
                "-".into(),
            ]);
        }
        if !seed {
            for r in &mut rows {
                r.remove(2);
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
        let pb = progress(speeds.len() * if seed { 2 } else { 1 }, &format!("{input} sweep"));
        let rows_e = sweep_rows(&ex, &speeds, &pb)?;
        let rows_p = match &pa {
            Some(pa) => Some(sweep_rows(pa, &speeds, &pb)?),
            None => None,
        };
        pb.finish_and_clear();
        summary.push((input.to_string(), rows_e, rows_p));
    }

    // Where eq (9) and the exact form differ: at the car cg of this model
    // the four receptances coincide (see docs/response.md), so show a car
    // point above the leading wheelset, at cg height, where car yaw enters.
    if let Some(ci) = asm.model.body_index("c").filter(|_| seed) {
        let geo = InputGeometry::from_model(&asm.model, &p)?;
        let lookup = |n: &str| asm.model.parameter_index(n).map(|j| p[j]);
        let zc = asm.model.bodies[ci].cg[2].eval(&lookup).map_err(anyhow::Error::msg)?;
        let spec = format!("c.y@{},0,{}", geo.x[geo.lead], zc);
        let mut a = base("alignment", &c.alignment_psd, "exact");
        a.output = vec![spec.clone()];
        let ex = prepare_response(&a)?;
        a.formula = "paper".into();
        let pa = prepare_response(&a)?;
        if let (Ok(re), Ok(rp)) = (ex.run(v30), pa.run(v30)) {
            let kmh = v30 * 3.6;
            let series = |r: &SpeedResponse| -> Vec<(f64, f64)> {
                r.psd.f_hz.iter().copied().zip(r.psd.acceleration().into_iter().map(|x| x / (G * G))).collect()
            };
            let plot = Plot::new(format!("exact vs paper eq (9): car lateral acceleration PSD above the leading wheelset ({spec}), alignment, {kmh:.0} km/h"), "frequency f [Hz]", "S_a [g^2/Hz]")
                .log_x()
                .log_y()
                .with(Series::line("exact", series(&re)).width(2.8))
                .with(Series::line("paper eq (9)", series(&rp)).dashed().width(1.6));
            let svg = save(&c.out, "formula_exact_vs_paper.svg", plot_svg(&plot)?, c.png)?;
            rep.section("formula", "Exact formula versus the paper's eq (9)")
                .para(format!("At a car point above the leading wheelset ({spec}) car yaw enters, and the phases that eq (9) drops matter: RMS acceleration {:.4e} (exact) vs {:.4e} m/s^2 (eq 9), {:+.1} %.", re.rms.acceleration, rp.rms.acceleration, (rp.rms.acceleration / re.rms.acceleration - 1.0) * 100.0))
                .figure(svg, "formula_exact_vs_paper.svg");
            println!(
                "exact vs paper eq (9) at {spec} (car above the leading wheelset), alignment, {kmh:.0} km/h: RMS acceleration {:.4e} vs {:.4e} m/s^2 ({:+.1} %), displacement {:.3} vs {:.3} mm",
                re.rms.acceleration,
                rp.rms.acceleration,
                (rp.rms.acceleration / re.rms.acceleration - 1.0) * 100.0,
                re.rms.displacement * 1e3,
                rp.rms.displacement * 1e3
            );
        }
    }

    // Critical speed: the RMS figures stop there. The one critical-speed
    // routine, the same criterion and tolerance as `rail stability`.
    let lo = speeds.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = speeds.iter().copied().fold(0.0, f64::max);
    let crit = StabilityCriterion::default();
    let stab = stability::root_locus(&asm, &p, &speeds, &crit, &mut |_, _| {});
    let vc = match &stab {
        Ok(r) => r.critical_speed(),
        Err(e) => anyhow::bail!("the stability sweep over --speeds failed: {e}"),
    };

    // The sweep table: the JSON-free twin of the figures, units in the headers.
    let vu = format!("{}/s", shown.unit());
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
    println!(
        "\n== {}RMS and ride indices versus speed (exact formula; band {}-{} Hz) ==",
        if seed { "Figs 9-10: " } else { "" },
        c.band.f_min,
        c.band.f_max
    );
    println!(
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
    let axis_word = rail_core::comfort::RideAxis::of(shown.direction).map(|a| a.word()).unwrap_or("");
    let weighting = rail_core::comfort::RideAxis::of(shown.direction).map(|a| a.weighting().name).unwrap_or("");
    let mut figwz =
        Plot::new(format!("Sperling ride index Wz ({axis_word}) of {what} versus speed"), "speed v [km/h]", "Wz [-]");
    let mut figwd = Plot::new(
        format!("EN 12299 {weighting}-weighted RMS {axis_word} acceleration of {what}"),
        "speed v [km/h]",
        "a_w [m/s^2]",
    );
    let opt = |x: Option<f64>| x.map(|x| x.to_string()).unwrap_or_default();
    let dash_opt = |x: Option<f64>, p: usize| x.map(|x| format!("{x:.p$}")).unwrap_or_else(|| "-".into());
    for (k, (input, re, rp)) in summary.iter().enumerate() {
        // One colour per input: the exact result as a line, eq (9) as markers.
        let color = PALETTE[k % PALETTE.len()];
        let marker = if k == 0 { Marker::Circle } else { Marker::Square };
        let (mut s9, mut s10, mut swz, mut swd, mut s9p, mut s10p) = (vec![], vec![], vec![], vec![], vec![], vec![]);
        for (j, a) in re.iter().enumerate() {
            let kmh = a.v * 3.6;
            let kmh_text = csv::display(kmh);
            let q = rp.as_ref().and_then(|rp| rp.get(j)).and_then(|b| b.r.as_ref().ok()).map(|(q, _)| q);
            match &a.r {
                Ok((r, ri)) => {
                    let paper = if seed {
                        format!("{},{},", opt(q.map(|q| q.displacement * df)), opt(q.map(|q| q.acceleration)))
                    } else {
                        String::new()
                    };
                    let _ = writeln!(
                        table,
                        "{kmh_text},{input},true,{},{},{},{paper}{},{}",
                        r.displacement * df,
                        r.velocity,
                        r.acceleration,
                        opt(ri.map(|x| x.a_w)),
                        opt(ri.and_then(|x| x.wz))
                    );
                    println!(
                        "{kmh:>7.1}  {input:<9}  {:>10.3}  {:>10.4}  {:>10}  {:>10}  {:>10}  {:>6}",
                        r.displacement * df,
                        r.acceleration * a_scale,
                        dash_opt(q.map(|q| q.displacement * df), 3),
                        dash_opt(q.map(|q| q.acceleration * a_scale), 4),
                        dash_opt(ri.map(|x| x.a_w), 4),
                        dash_opt(ri.and_then(|x| x.wz), 2)
                    );
                    s9.push((kmh, r.acceleration * a_scale));
                    s10.push((kmh, r.displacement * df));
                    if let Some(q) = q {
                        s9p.push((kmh, q.acceleration * a_scale));
                        s10p.push((kmh, q.displacement * df));
                    }
                    if let Some(w) = ri.and_then(|x| x.wz) {
                        swz.push((kmh, w));
                    }
                    if let Some(x) = ri {
                        swd.push((kmh, x.a_w));
                    }
                }
                _ => {
                    let _ = writeln!(table, "{kmh_text},{input},false{}", ",".repeat(ncols - 3));
                    println!("{kmh:>7.1}  {input:<9}  unstable: no stationary response");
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
        figwz = figwz.with(Series::line(input.clone(), swz).color(color).dash(dash).marker(marker));
        figwd = figwd.with(Series::line(input.clone(), swd).color(color).dash(dash).marker(marker));
    }
    write(&out("rms_vs_speed.csv"), &table)?;
    let vck = vc.map(|v| v * 3.6);
    let range = (lo * 3.6, hi * 3.6);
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
        Some(v) => format!("Linear critical speed {v:.1} km/h (first onset of instability, rail_core::stability::root_locus, the routine of rail stability, bisection to 0.001 km/h): above it the model hunts and has no stationary random response; the shaded range marks it."),
        None => format!("All speeds {:.0}-{:.0} km/h are stable.", lo * 3.6, hi * 3.6),
    });
    // Ride figures only for a translational output (an angle has no ride index).
    let ride_figs = !axis_word.is_empty();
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
            Err(x) => println!("note: {x}"),
        }
    }
    sec.links(vec![link("rms_vs_speed.csv")]);
    sec.provenance(vec![
        ("Sperling thresholds".into(), "Wz 2.5 / 3 / 3.5 (scale in rail_core::comfort, Urban Rail Transit 2015 Table 4)".into()),
        ("EN 12299 bands".into(), "EN 12299:2009 comfort scale of N_MV (<1 very comfortable, 1-2 comfortable, 2-4 medium, 4-5 uncomfortable, >5 very uncomfortable) drawn at a_wd = N/6: the lateral term of N_MV = 6 sqrt(sum a_P95^2) with the 95th percentile replaced by the stationary RMS, a lower bound; indicative only".into()),
    ]);

    // Damped modes and stability over the same speeds.
    let sec = rep.section("stability", "Damped modes and stability");
    // The same sweep as the critical speed above (one routine, one result).
    match &stab {
        Err(x) => {
            sec.para(format!("No stability sweep: {x}"));
        }
        Ok(sr) => {
            let verdict = match sr.verdict {
                stability::Verdict::Critical { speed, bracket } => format!(
                    "critical speed {:.2} km/h, bracket [{:.2}, {:.2}] km/h",
                    speed * 3.6,
                    bracket.0 * 3.6,
                    bracket.1 * 3.6
                ),
                stability::Verdict::StableUpTo(v) => format!("no critical speed up to {:.1} km/h", v * 3.6),
                stability::Verdict::UnstableFrom(v) => format!("unstable already at {:.1} km/h", v * 3.6),
            };
            sec.para(format!("Eigenvalues of the state matrix A(v) over {} speeds: {verdict}.", sr.points.len()));
            for (stem, plot) in stability_figures(&model.name, sr) {
                let name = format!("stability_{stem}.svg");
                if let Ok(svg) = plot.to_svg() {
                    sec.figure(save(&c.out, &name, svg, c.png)?, name);
                }
            }
            if let (Some(h), Some(hv)) = (&sr.hunting, sr.hunting_speed) {
                let shape: Vec<_> = h.shape.iter().copied().collect();
                let title = format!(
                    "hunting mode at {:.1} km/h: {:.3} Hz, zeta {:+.2e}, {}",
                    hv * 3.6,
                    h.frequency_hz,
                    h.damping_ratio,
                    h.label
                );
                sec.figure(
                    save(
                        &c.out,
                        "mode_hunting.svg",
                        damped_mode_svg(&geom_of(model, &p)?, model, &shape, &title),
                        c.png,
                    )?,
                    "The hunting mode at four phases, a quarter period apart.",
                );
                let rows: Vec<Vec<String>> = stability::analyse(&asm, &p, hv)
                    .map(|(pt, _, _)| {
                        pt.modes
                            .iter()
                            .filter(|m| !m.neutral)
                            .map(|m| {
                                vec![
                                    format!("{:.3}", m.frequency_hz),
                                    format!("{:+.4}", m.damping_ratio),
                                    format!("{:.4e} {:+.4e}i", m.eigenvalue.re, m.eigenvalue.im),
                                    m.label.clone(),
                                ]
                            })
                            .collect()
                    })
                    .unwrap_or_default();
                sec.table(
                    format!("Damped modes at {:.1} km/h (non-neutral, least damped first)", hv * 3.6),
                    &["f [Hz]", "zeta", "lambda [1/s]", "mode"],
                    rows,
                );
            }
            sec.provenance(vec![("eigenvalues".into(), "balanced Hessenberg-QR of A(v) = [0 I; -M^-1 K(v) -M^-1 C(v)] (rail_core::damped), critical speed by bisection on max Re(lambda) (rail_core::stability::root_locus)".into())]);
        }
    }

    // Sensitivities of the natural frequencies.
    if let Ok(sens) = sensitivity::frequency_sensitivities(&asm, &p) {
        let rows: Vec<Vec<String>> = sens
            .iter()
            .map(|m| {
                let top: Vec<String> = sensitivity::ranking(&m.normalized)
                    .into_iter()
                    .filter(|&j| m.normalized[j].is_finite())
                    .take(3)
                    .map(|j| format!("{} {:+.3}", model.parameters[j].name, m.normalized[j]))
                    .collect();
                vec![(m.mode + 1).to_string(), format!("{:.4}", m.frequency_hz), m.label.clone(), top.join(", ")]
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
    match vc {
        Some(v) => println!("\ncritical speed: {:.1} km/h (least damping ratio = 0, as `rail stability`); above it the model hunts and has no stationary random response", v * 3.6),
        None => println!("\nall speeds {:.0}-{:.0} km/h are stable", lo * 3.6, hi * 3.6),
    }
    println!("PSDs are one-sided per Hz. Default spectra are FRA class 5 (the paper's Indian track data, Iyengar & Jaiswal, are not available); gauge enters through the same lateral input as alignment (the paper's assumption, docs/response.md).");
    println!("wrote CSV and SVG files to {}; report: {}", c.out.display(), html_path.display());
    Ok(())
}

fn geom_of(model: &rail_core::model::Model, p: &[f64]) -> anyhow::Result<VehicleGeometry> {
    VehicleGeometry::from_model(model, p).map_err(anyhow::Error::msg)
}
