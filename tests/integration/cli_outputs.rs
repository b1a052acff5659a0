//! Declared outputs, comfort by axis and the CSV/JSON conventions through
//! the CLI (issue 11, items 3, 4 and 7).

use crate::util::{fails, json, ok, tmp};

/// numpy's `genfromtxt(names=True)` names (rail_core::report::csv::numpy_name)
/// of a header line are distinct identifiers, and every cell is `name` or
/// `name [unit]` with a lower-case snake-case name.
fn check_header(header: &str) {
    let cells: Vec<&str> = header.split(',').collect();
    let names: Vec<String> = cells.iter().map(|c| rail_core::report::csv::numpy_name(c)).collect();
    for (c, n) in cells.iter().zip(&names) {
        let name = c.split(" [").next().unwrap_or("");
        assert!(
            !name.is_empty() && name.chars().all(|ch| ch.is_ascii_lowercase() || ch.is_ascii_digit() || ch == '_'),
            "cell '{c}' in {header}"
        );
        assert!(c.split_once(" [").is_none_or(|(_, u)| u.ends_with(']') && !u.contains(',')), "cell '{c}'");
        assert!(n.chars().next().is_some_and(|ch| ch.is_ascii_alphabetic()), "numpy name '{n}' of '{c}'");
    }
    let mut sorted = names.clone();
    sorted.sort();
    sorted.dedup();
    assert_eq!(sorted.len(), names.len(), "numpy names collide: {names:?}");
}

/// `rail analyze` runs on every shipped model (exit 0, report and tables
/// written); Table 1 and the paper's figures appear only for a model with
/// `[model.reference]`.
#[test]
fn analyze_runs_on_every_shipped_model() {
    let mut n = 0;
    for entry in std::fs::read_dir("models").expect("models/") {
        let path = entry.expect("entry").path();
        if path.extension().is_none_or(|x| x != "toml") {
            continue;
        }
        n += 1;
        if path.ends_with("emu17_x8.toml") {
            // Eight emu17_x2-like coaches: the two-coach train stands for
            // the trains here; the 136-DOF analysis (root locus over the
            // default grid) would be minutes of a test build.
            continue;
        }
        let stem = path.file_stem().and_then(|s| s.to_str()).unwrap_or("model").to_string();
        let d = tmp(&format!("analyze-{stem}"));
        let text = std::fs::read_to_string(&path).expect("model text");
        let seed = text.contains("reference = {") || text.contains("[model.reference]");
        let out = ok(&[
            "analyze",
            path.to_str().expect("path"),
            "--out",
            d.to_str().expect("dir"),
            "--speeds",
            "30:40:10km/h",
            "--points",
            "200",
        ]);
        for f in ["report.html", "rms_vs_speed.csv"] {
            assert!(d.join(f).exists(), "{stem}: {f} missing");
        }
        assert_eq!(out.contains("Table 1"), seed, "{stem}: Table 1 only with a reference");
        assert_eq!(d.join("table1_modes.csv").exists(), seed, "{stem}");
        assert_eq!(d.join("modes.csv").exists(), !seed, "{stem}");
        assert_eq!(d.join("fig9_acceleration_rms.svg").exists(), seed, "{stem}");
        let csv = std::fs::read_to_string(d.join("rms_vs_speed.csv")).expect("csv");
        let header = csv.lines().next().unwrap_or("");
        check_header(header);
        assert!(header.starts_with("speed [km/h],input,stable,rms_displacement ["), "{stem}: {header}");
        // Speeds as given: 30 and 40, not 30.000000000000004.
        let speeds: Vec<&str> = csv.lines().skip(1).map(|l| l.split(',').next().unwrap_or("")).collect();
        assert_eq!(speeds, ["30", "40", "30", "40"], "{stem}");
        let _ = std::fs::remove_dir_all(&d);
    }
    assert!(n >= 8, "{n} shipped models");
}

/// The declared default of emu17 is `c.y` to the last digit, and a named
/// output resolves the same way in `response` and `sweep`.
#[test]
fn declared_outputs_match_their_specs() {
    let base = ["response", "emu17", "--speed", "30km/h", "--json", "--points", "300"];
    let d = json(&base);
    let s = json(&[&base[..], &["--output", "c.y"]].concat());
    let n = json(&[&base[..], &["--output", "car_lateral"]].concat());
    assert_eq!(d["output"], "car_lateral");
    for key in ["displacement_psd", "velocity_psd", "acceleration_psd"] {
        assert_eq!(d[key], s[key], "{key}");
        assert_eq!(n[key], s[key], "{key}");
    }
    assert_eq!(d["rms_acceleration"], s["rms_acceleration"]);
    assert_eq!(d["weighting"], "Wd");
    // The velocity PSD is in the JSON as in the CSV: w^2 S_x.
    let f = d["f_hz"].as_array().expect("f");
    let (sx, sv) = (d["displacement_psd"].as_array().expect("x"), d["velocity_psd"].as_array().expect("v"));
    for i in [0, f.len() / 2, f.len() - 1] {
        let w = 2.0 * std::f64::consts::PI * f[i].as_f64().expect("f");
        let (x, v) = (sx[i].as_f64().expect("x"), sv[i].as_f64().expect("v"));
        assert!((v / (w * w * x) - 1.0).abs() < 1e-12, "{v} vs {}", w * w * x);
    }
    let sw = json(&["sweep", "emu17", "--speeds", "30:60:30km/h", "--json", "--points", "300", "--output", "w1_track"]);
    assert_eq!(sw["output"], "w1_track");
    let e = fails(&["response", "emu17", "--speed", "30km/h", "--output", "car_lateal"]);
    assert!(e.contains("did you mean 'car_lateral'"), "{e}");
}

/// A vertical output (a point off the centre line moved by roll) gets Wb
/// and Sperling's vertical factor; an angle gets no ride index and no g.
#[test]
fn comfort_follows_the_output_axis() {
    let v =
        json(&["response", "emu17", "--speed", "30km/h", "--json", "--points", "300", "--output", "c.z@0,1.4,-1.5"]);
    assert_eq!(v["weighting"], "Wb");
    assert_eq!(v["ride_axis"], "vertical");
    assert!(v["a_w_m_s2"].as_f64().is_some_and(|x| x > 0.0) && v["sperling_wz"].is_number());
    let text = ok(&["response", "emu17", "--speed", "30km/h", "--points", "300", "--output", "c.z@0,1.4,-1.5"]);
    assert!(text.contains("ride (vertical): Wb-weighted") && text.contains("vertical factor"), "{text}");
    let r = json(&["response", "emu17", "--speed", "30km/h", "--json", "--points", "300", "--output", "car_roll"]);
    assert!(r["a_w_m_s2"].is_null() && r["ride_note"].as_str().is_some_and(|s| s.contains("no ride index")));
    assert!(r["rms_acceleration_g"].is_null());
    let text = ok(&["response", "emu17", "--speed", "30km/h", "--points", "300", "--output", "car_roll"]);
    assert!(text.contains("ride: no ride index for a roll output") && !text.contains(" g)"), "{text}");
}

/// CSV headers: `name [unit]`, loadable by numpy and pandas; the PSD grid
/// has no near-duplicate frequencies; sweep speeds print as given.
#[test]
fn csv_headers_and_values() {
    let csv = ok(&["response", "emu17", "--speed", "30km/h", "--csv", "--points", "400"]);
    let header = csv.lines().next().unwrap_or("");
    assert_eq!(
        header,
        "f [Hz],input_psd [m^2/Hz],displacement_psd [m^2/Hz],velocity_psd [(m/s)^2/Hz],acceleration_psd [(m/s^2)^2/Hz]"
    );
    check_header(header);
    let f: Vec<f64> = csv.lines().skip(1).map(|l| l.split(',').next().unwrap_or("").parse().expect("f")).collect();
    for p in f.windows(2) {
        assert!(p[1] - p[0] > 1e-9 * p[1], "near-duplicate frequencies {p:?}");
    }
    let sw = ok(&["sweep", "emu17", "--speeds", "30km/h,60km/h", "--csv", "--points", "300"]);
    let header = sw.lines().next().unwrap_or("");
    assert_eq!(
        header,
        "speed [km/h],stable,rms_displacement [mm],rms_velocity [m/s],rms_acceleration [m/s^2],a_w [m/s^2],sperling_wz"
    );
    check_header(header);
    let speeds: Vec<&str> = sw.lines().skip(1).map(|l| l.split(',').next().unwrap_or("")).collect();
    assert_eq!(speeds, ["30", "60"]);
}
