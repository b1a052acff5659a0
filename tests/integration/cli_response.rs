//! CLI tests of `rail track`, `rail response`, `rail sweep`, `rail analyze`:
//! they run the real binary.

use crate::util::*;
#[test]
fn bad_inputs_give_clear_errors() {
    let err = fails(&["response", "--speed", "30km/h", "--psd", "fra9-alignment"]);
    assert!(err.contains("unknown track spectrum 'fra9-alignment'") && err.contains("fra5-alignment"), "{err}");

    let d = tmp("bad");
    let bad = d.join("bad.csv");
    std::fs::write(&bad, "wavenumber_cycles_per_m,psd_m2_per_cycle_per_m\n0.1,1e-5\n0.05,1e-6\n").expect("write");
    let err = fails(&["response", "--speed", "30km/h", "--psd", bad.to_str().expect("path")]);
    assert!(err.contains("line 3") && err.contains("strictly increasing"), "{err}");
    let hdr = d.join("hdr.csv");
    std::fs::write(&hdr, "n,S\n0.1,1e-5\n1,1e-6\n").expect("write");
    let err = fails(&["track", hdr.to_str().expect("path")]);
    assert!(err.contains("line 1"), "{err}");

    // A table over 0.1-1 cycles/m cannot cover 0.1-50 Hz at 30 km/h
    // (n = f/v = 0.012-6 cycles/m): a clear error, no extrapolation.
    let short = d.join("short.csv");
    std::fs::write(&short, "wavenumber_cycles_per_m,psd_m2_per_cycle_per_m\n0.1,1e-5\n1,1e-8\n").expect("write");
    let sp = short.to_str().expect("path");
    let err = fails(&["response", "--speed", "30km/h", "--psd", sp]);
    assert!(err.contains("outside the tabulated range") && err.contains("narrow the frequency band"), "{err}");
    let err = fails(&["track", sp, "--band", "0.01:0.5", "--plot", d.join("s.svg").to_str().expect("path")]);
    assert!(err.contains("outside the tabulated range"), "{err}");
    // Inside the table it works: 0.9-8 Hz at 30 km/h is n = 0.108-0.96.
    ok(&["response", "--speed", "30km/h", "--psd", sp, "--f-min", "0.9", "--f-max", "8"]);

    for s in ["--speed=0km/h", "--speed=-5km/h"] {
        let err = fails(&["response", s]);
        assert!(err.contains("> 0"), "{s}: {err}");
    }
    let err = fails(&["response", "--speed", "30"]);
    assert!(err.contains("needs a unit"), "{err}");
    let err = fails(&["response", "--speed", "30km/h", "--f-min", "0"]);
    assert!(err.contains("f = 0 is singular"), "{err}");
    let err = fails(&["response", "--speed", "30km/h", "--output", "c.q"]);
    assert!(err.contains("no such DOF"), "{err}");
    let err = fails(&["response", "--speed", "30km/h", "--formula", "approx"]);
    assert!(err.contains("expected 'exact' or 'paper'"), "{err}");
    let err = fails(&["response", "--speed", "100km/h"]);
    assert!(err.contains("not asymptotically stable"), "{err}");
    let err = fails(&["sweep", "--speeds", "0:20:10km/h"]);
    assert!(err.contains("> 0"), "{err}");
    let _ = std::fs::remove_dir_all(&d);
}

/// `rail response --json`: the lags come from the coach geometry (the
/// paper's b1, b2, b3 of Fig. 4), the leading wheelset is w4 (largest x),
/// and tau_i = d_i / v.
#[test]
fn response_json_geometry_and_rms() {
    let j = parse_json(&ok(&["response", "--speed", "30km/h", "--json", "--points", "500"]));
    assert_eq!(j["leading_input"], "w4.u");
    let names: Vec<String> =
        j["inputs"].as_array().expect("inputs").iter().map(|x| x.as_str().unwrap_or("").to_string()).collect();
    let d: Vec<f64> = j["distance_behind_leader_m"].as_array().expect("d").iter().filter_map(|x| x.as_f64()).collect();
    let lags: Vec<f64> = j["lags_s"].as_array().expect("lags").iter().filter_map(|x| x.as_f64()).collect();
    let want = [("w1.u", 17.526), ("w2.u", 14.63), ("w3.u", 2.896), ("w4.u", 0.0)];
    for (n, w) in want {
        let i = names.iter().position(|x| x == n).expect("input");
        assert!((d[i] - w).abs() < 1e-9, "{n}: {} vs {w}", d[i]);
        assert!((lags[i] - w / (30.0 / 3.6)).abs() < 1e-12);
    }
    assert_eq!(j["psd"], "fra5-alignment");
    assert_eq!(j["psd_constants_verified"], false);
    let rms = j["rms_displacement"].as_f64().expect("rms");
    assert!(rms.is_finite() && rms > 0.0);
    // --plot FILE writes the two PSD plots, FILE with _displacement and
    // _acceleration suffixes, both passing the layout checks.
    let d = tmp("response-plot");
    ok(&["response", "--speed", "30km/h", "--points", "300", "--plot", d.join("psd.svg").to_str().expect("path")]);
    assert_eq!(assert_layout_ok(&[&d]), 2);
    let _ = std::fs::remove_dir_all(&d);
}

/// At the car cg of emu17_paper the four receptances coincide (bogie yaw
/// is decoupled from the car's lateral motion in eqs (1)-(4), and the coach
/// is fore-aft symmetric: docs/response.md), so eq (9) is exact there; at
/// a car point above the leading wheelset car yaw enters and the formulas
/// differ by more than 1 % in RMS acceleration.
#[test]
fn exact_and_paper_formula_on_the_coach() {
    let rms = |out: &str, formula: &str| {
        let j = parse_json(&ok(&[
            "response",
            "--speed",
            "30km/h",
            "--json",
            "--points",
            "800",
            "--output",
            out,
            "--formula",
            formula,
        ]));
        j["rms_acceleration"].as_f64().expect("rms")
    };
    let (e, p) = (rms("c.y", "exact"), rms("c.y", "paper"));
    assert!((e / p - 1.0).abs() < 1e-7, "car cg: {e} vs {p}");
    let pt = "c.y@8.763,0,-1.2871";
    let (e, p) = (rms(pt, "exact"), rms(pt, "paper"));
    assert!((e / p - 1.0).abs() > 0.01, "point: {e} vs {p}");
}

/// Sweep: the coach as printed is stable at 60 and 70 km/h and hunts at
/// 80 km/h (critical speed about 71 km/h); unstable rows say so. RMS
/// grows with speed below the critical speed (the paper's conclusion).
/// No progress bar when stderr is not a terminal.
#[test]
fn sweep_csv_rows() {
    let o = rail(&["sweep", "--speeds", "40:80:20km/h", "--csv", "--points", "500"]);
    assert!(o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).trim().is_empty(), "no progress bar on a pipe");
    let text = String::from_utf8_lossy(&o.stdout).into_owned();
    let rows: Vec<Vec<String>> = text.lines().skip(1).map(|l| l.split(',').map(|s| s.to_string()).collect()).collect();
    assert_eq!(rows.len(), 3);
    assert_eq!(rows[0][1], "true");
    assert_eq!(rows[1][1], "true");
    assert_eq!(rows[2][1], "false");
    let acc = |r: &Vec<String>| r[3].parse::<f64>().expect("number");
    assert!(acc(&rows[1]) > acc(&rows[0]));
}

#[test]
fn track_band_rms_matches_the_library() {
    let d = tmp("track");
    let plot = d.join("fra5.svg");
    let j = parse_json(&ok(&["track", "fra5-alignment", "--json", "--plot", plot.to_str().expect("path")]));
    let lib = rail_core::track::TrackSpectrum::by_name("fra5-alignment")
        .expect("spectrum")
        .band_rms(0.024, 0.333)
        .expect("rms");
    assert!((j["band_rms_m"].as_f64().expect("rms") - lib).abs() <= 1e-15 * lib);
    assert_eq!(j["constants_verified"], false);
    let svg = std::fs::read_to_string(&plot).expect("svg");
    assert!(svg.contains("[cycles/m]") && svg.contains("m^2/(cycle/m)"));
    assert_layout_ok(&[&plot]);
    let text = ok(&["track", "erri-high-alignment", "--band", "0.02:0.2", "--plot", plot.to_str().expect("path")]);
    assert!(text.contains("RMS over 0.02-0.2 cycles/m") && text.contains("verified"));
    let _ = std::fs::remove_dir_all(&d);
}

/// `rail analyze` writes the Table 1 CSV, Figs 2-3 and 5-10 equivalents
/// and the ride-index plots, with units on the axes.
#[test]
fn analyze_writes_the_figures() {
    let d = tmp("analyze");
    let out =
        ok(&["analyze", "--out", d.to_str().expect("path"), "--speeds", "30:40:10km/h", "--points", "400", "--png"]);
    assert!(
        out.contains("Table 1")
            && out.contains("fra5-alignment")
            && out.contains("UNVERIFIED")
            && out.contains("leading wheelset: w4.u")
    );
    for (f, unit) in [
        ("fig5_displacement_alignment.svg", "[m^2/Hz]"),
        ("fig6_acceleration_alignment.svg", "[g^2/Hz]"),
        ("fig7_displacement_gauge.svg", "[m^2/Hz]"),
        ("fig8_acceleration_gauge.svg", "[g^2/Hz]"),
        ("fig9_acceleration_rms.svg", "[g]"),
        ("fig10_displacement_rms.svg", "[mm]"),
        ("ride_sperling_wz.svg", "[km/h]"),
        ("ride_en12299_awd.svg", "[m/s^2]"),
        ("formula_exact_vs_paper.svg", "[Hz]"),
    ] {
        let svg = std::fs::read_to_string(d.join(f)).unwrap_or_else(|_| panic!("{f} missing"));
        assert!(svg.contains(unit), "{f} lacks {unit}");
    }
    // Every figure passes the layout checks (text inside the canvas, labels
    // at both ends of log axes, legend off the data); mode shapes have no
    // plot area.
    let svgs = assert_layout_ok_with(&[&d], false);
    // 9 above, 3 stability figures, 6 natural mode shapes.
    assert!(svgs >= 18, "{svgs} SVG files");
    // PNGs with text: the embedded font was used.
    let (w, h, ink) =
        rail_core::report::png::ink_pixels(&std::fs::read(d.join("fig9_acceleration_rms.png")).expect("png"))
            .expect("decodes");
    assert!(w == 1800 && h > 600 && ink > 5000, "{w} x {h}, {ink} ink pixels");
    // The report: self-contained, every figure inline, links to files that exist.
    let html = std::fs::read_to_string(d.join("report.html")).expect("report.html");
    assert!(html.matches("<svg").count() >= svgs && !html.contains("<script") && !html.contains("src="));
    for csv in ["table1_modes.csv", "rms_vs_speed.csv", "psd_alignment_30kmh.csv"] {
        assert!(html.contains(&format!("href=\"{csv}\"")) && d.join(csv).exists(), "{csv}");
    }
    assert!(html.contains("Parameters") && html.contains("Appendix") && html.contains("Sensitivities"));
    let csv = std::fs::read_to_string(d.join("rms_vs_speed.csv")).expect("csv");
    assert_eq!(csv.lines().count(), 1 + 2 * 2);
    assert!(std::fs::read_to_string(d.join("table1_modes.csv")).expect("t1").lines().count() == 18);
    let _ = std::fs::remove_dir_all(&d);
}

/// `rail frf`: the receptance CSV at 30 km/h is finite and peaks near the
/// lowest car mode, the Bode plot passes the layout checks, and a wrong
/// input name is an error naming the model's inputs.
#[test]
fn frf_writes_a_bode_plot() {
    let d = tmp("frf");
    let plot = d.join("frf.svg");
    let csv = ok(&[
        "frf",
        "models/emu17.toml",
        "--speed",
        "30km/h",
        "--input",
        "w1.u",
        "--output",
        "c.y",
        "--csv",
        "--points",
        "200",
        "--plot",
        plot.to_str().expect("path"),
    ]);
    let rows: Vec<Vec<f64>> =
        csv.lines().skip(1).map(|l| l.split(',').map(|x| x.parse().expect("number")).collect()).collect();
    assert_eq!(rows.len(), 200);
    assert!(rows.iter().all(|r| r.iter().all(|x| x.is_finite())));
    // |H| at the lowest frequency: the car follows the track, order 0.1-1 m/m.
    assert!(rows[0][1] > 0.05 && rows[0][1] < 2.0, "{}", rows[0][1]);
    let found = rail_core::report::check::check_svg(&std::fs::read_to_string(&plot).expect("svg")).expect("parses");
    assert!(found.problems.is_empty() && found.plots == 2, "{:#?}", found.problems);
    let err = fails(&[
        "frf",
        "models/emu17.toml",
        "--speed",
        "30km/h",
        "--input",
        "w9",
        "--plot",
        plot.to_str().expect("path"),
    ]);
    assert!(err.contains("w1.u, w2.u, w3.u, w4.u"), "{err}");
    let _ = std::fs::remove_dir_all(&d);
}
