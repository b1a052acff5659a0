//! The real binary on `rail stability`, `rail sensitivity` and on bad input.

use crate::util::*;
/// The coach: a critical speed with its hunting mode, and the SVG plots.
/// The lead measured the least-damped mode turning unstable between 100
/// and 150 km/h with these parameters (docs/stability.md section 6).
#[test]
fn coach_critical_speed_and_plots() {
    let out = tmp("emu17");
    let o =
        rail(&["stability", "models/emu17.toml", "--speeds", "20:300:10km/h", "--out", out.to_str().unwrap_or(".")]);
    let (so, se) = text(&o);
    assert!(o.status.success(), "{so}\n{se}");
    let line =
        so.lines().find(|l| l.starts_with("critical speed:")).unwrap_or_else(|| panic!("no critical speed in:\n{so}"));
    let kmh: f64 = line.split_whitespace().nth(2).and_then(|x| x.parse().ok()).expect("a number");
    assert!((100.0..150.0).contains(&kmh), "{line}");
    assert!(so.contains("hunting mode at"), "{so}");
    for f in ["damping.svg", "root_locus.svg", "frequency.svg"] {
        let svg = std::fs::read_to_string(out.join(f)).unwrap_or_default();
        assert!(
            svg.contains("<svg") && svg.contains("km/h") || f == "root_locus.svg" && svg.contains("Re(lambda)"),
            "{f}"
        );
    }
    assert_eq!(assert_layout_ok(&[&out]), 3, "damping, frequency, root locus");
    let _ = std::fs::remove_dir_all(&out);
}

/// JSON schema of `rail stability --json`, on the restrained wheelset
/// (whose closed-form critical speed is checked in rail-core).
#[test]
fn stability_json() {
    let out = tmp("json");
    let o = rail(&[
        "stability",
        "models/wheelset_restrained.toml",
        "--speeds",
        "10:400:10km/h",
        "--json",
        "--out",
        out.to_str().unwrap_or("."),
    ]);
    let (so, se) = text(&o);
    assert!(o.status.success(), "{se}");
    let v: serde_json::Value = serde_json::from_str(&so).expect("json");
    assert_eq!(v["model"], "wheelset_restrained");
    let vc = v["critical_speed_m_s"].as_f64().expect("a critical speed");
    let br = v["critical_speed_bracket_m_s"].as_array().expect("bracket");
    let (lo, hi) = (br[0].as_f64().unwrap_or(0.0), br[1].as_f64().unwrap_or(0.0));
    assert!(lo < vc && vc < hi && hi - lo <= 0.001 / 3.6 + 1e-12, "0.001 km/h bracket (the default)");
    assert!(v["hunting_frequency_hz"].as_f64().unwrap_or(0.0) > 0.0);
    // One unstable interval, open at the top, starting at the critical speed.
    let iv = v["intervals"].as_array().expect("intervals");
    assert_eq!(iv.len(), 1, "{iv:?}");
    assert_eq!(iv[0]["from_m_s"].as_f64(), Some(vc));
    assert!(iv[0]["to_m_s"].is_null() && iv[0]["offset"].is_null());
    assert!(iv[0]["onset"]["mode"]["frequency_hz"].as_f64().unwrap_or(0.0) > 0.0);
    assert_eq!(iv[0]["onset"]["mode"]["shape"].as_array().map(|a| a.len()), Some(2), "the onset's shape (2 DOFs)");
    // Rectangular tracked arrays: 40 speeds x 2n = 4 eigenvalues [re, im].
    let t = &v["tracks"];
    assert_eq!(v["speeds_m_s"].as_array().map(|a| a.len()), Some(40));
    let rows = t["eigenvalue"].as_array().expect("eigenvalue");
    assert_eq!(rows.len(), 40);
    assert!(rows.iter().all(|r| r.as_array().map(|a| a.len()) == Some(4)), "not 40 x 4");
    assert_eq!(t["label"].as_array().map(|a| a.len()), Some(4));
    // Tracking follows each branch continuously: from 100 km/h on, where a
    // 10 km/h step changes v by at most 10 % (the eigenvalues of this model
    // move at most about in proportion to v or 1/v), a branch moves by less
    // than half its magnitude and never jumps to its conjugate.
    let at = |s: usize, b: usize| (rows[s][b][0].as_f64().unwrap_or(0.0), rows[s][b][1].as_f64().unwrap_or(0.0));
    for s in 10..40 {
        for b in 0..4 {
            let (x0, y0) = at(s - 1, b);
            let (x1, y1) = at(s, b);
            assert!(y0.signum() == y1.signum() || y0 == 0.0 || y1 == 0.0, "branch {b} jumped to its conjugate at {s}");
            let step = ((x1 - x0).powi(2) + (y1 - y0).powi(2)).sqrt();
            let mag = (x0 * x0 + y0 * y0).sqrt();
            assert!(step < 0.5 * mag, "branch {b} jumps {step} at speed {s} (|lambda| {mag})");
        }
    }
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn free_wheelset_is_unstable_from_the_start() {
    let out = tmp("free");
    let o = rail(&[
        "stability",
        "models/wheelset_free.toml",
        "--speeds",
        "20:100:10km/h",
        "--out",
        out.to_str().unwrap_or("."),
    ]);
    let (so, se) = text(&o);
    assert!(o.status.success(), "{se}");
    assert!(so.contains("unstable already at the lowest speed"), "{so}");
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn stable_bogie_says_so() {
    let out = tmp("bogie");
    let o =
        rail(&["stability", "models/bogie_rigid.toml", "--speeds", "5:20:5km/h", "--out", out.to_str().unwrap_or(".")]);
    let (so, se) = text(&o);
    assert!(o.status.success(), "{se}");
    assert!(so.contains("no critical speed up to 20.0 km/h"), "{so}");
    let o = rail(&[
        "stability",
        "models/bogie_rigid.toml",
        "--speeds",
        "5:20:5km/h",
        "--json",
        "--out",
        out.to_str().unwrap_or("."),
    ]);
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).expect("json");
    assert!(v["critical_speed_m_s"].is_null() && v["hunting_frequency_hz"].is_null(), "{v}");
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn sensitivity_ranks_parameters() {
    let o = rail(&[
        "sensitivity",
        "models/wheelset_restrained.toml",
        "--of",
        "critical-speed",
        "--speeds",
        "10:400:10km/h",
        "--json",
    ]);
    let (so, se) = text(&o);
    assert!(o.status.success(), "{se}");
    let v: serde_json::Value = serde_json::from_str(&so).expect("json");
    let rank = v["ranking"].as_array().expect("ranking");
    assert!(rank.len() > 10);
    let at = |k: usize| v["normalized"][rank[k].as_u64().unwrap_or(0) as usize].as_f64().unwrap_or(0.0).abs();
    let (first, last) = (at(0), at(rank.len() - 1));
    assert!(first >= last && first > 0.01, "ranked by |normalized|");
    let o = rail(&["sensitivity", "emu17_paper", "--of", "modes"]);
    let (so, se) = text(&o);
    assert!(o.status.success(), "{se}");
    assert!(so.contains("cluster of 4"), "the four identical wheelset yaw modes form a cluster:\n{so}");
}

#[test]
fn bad_speed_grids_fail() {
    fails_with(&["stability", "emu17_paper", "--speeds", "100:20:5km/h"], "empty");
    fails_with(&["stability", "emu17_paper", "--speeds", "0:100:5km/h"], "finite and > 0");
    fails_with(&["stability", "emu17_paper", "--speeds=-20km/h"], "finite and > 0");
    fails_with(&["stability", "emu17_paper", "--speeds", "20:100:5"], "needs a unit");
}

/// A model with no creep terms: damped modes yes, a critical speed no.
#[test]
fn no_creep_fails() {
    let dir = tmp("nocreep");
    std::fs::create_dir_all(&dir).expect("dir");
    let toml_text = std::fs::read_to_string("models/wheelset_restrained.toml").expect("model");
    let cut = toml_text.split("[[wheelset]]").next().unwrap_or("").to_string();
    assert!(cut.len() < toml_text.len(), "models/wheelset_restrained.toml has a [[wheelset]] table to cut");
    let f = dir.join("no_creep.toml");
    std::fs::write(&f, cut).expect("write");
    // `rail stability` reports the damped modes of a model without creep
    // (they do not depend on v); only a critical speed needs creep.
    let o = rail(&[
        "stability",
        f.to_str().unwrap_or(""),
        "--speeds",
        "10:50:10km/h",
        "--out",
        dir.to_str().unwrap_or("."),
    ]);
    let (so, se) = text(&o);
    assert!(o.status.success(), "{se}");
    assert!(so.contains("no critical speed up to 50.0 km/h"), "{so}");
    let o = rail(&["damped", f.to_str().unwrap_or(""), "--speed", "30km/h"]);
    let (so, se) = text(&o);
    assert!(o.status.success() && so.contains("no creep terms"), "{so}{se}");
    fails_with(&["sensitivity", f.to_str().unwrap_or(""), "--of", "critical-speed"], "no creep terms");
    let _ = std::fs::remove_dir_all(&dir);
}

/// Non-physical contact geometry: `rail check` and `rail stability` must
/// fail with file:line:col pointing at the parameter that calls the contact
/// function (negative rail radius; Poisson ratio outside [0, 0.5)).
#[test]
fn bad_contact_geometry_fails_with_location() {
    let dir = tmp("contact");
    std::fs::create_dir_all(&dir).expect("dir");
    let text = std::fs::read_to_string("models/wheelset_restrained.toml").expect("model");
    let line_of = |needle: &str| text.lines().position(|l| l.starts_with(needle)).map(|i| i + 1).expect("line");
    let f11_line = line_of("f11 =");
    for (what, from, to, msg) in [
        (
            "neg_radius",
            "R_r = { value = 0.3,",
            "R_r = { value = -0.3,",
            "rail head radius R_r = -0.3 m must be positive",
        ),
        ("nu", "nu = { value = 0.3,", "nu = { value = 0.6,", "outside [0, 0.5)"),
    ] {
        assert!(text.contains(from));
        let f = dir.join(format!("{what}.toml"));
        std::fs::write(&f, text.replace(from, to)).expect("write");
        let path = f.to_str().unwrap_or("");
        fails_with(&["check", path], msg);
        fails_with(&["check", path], &format!("{path}:{f11_line}:"));
        fails_with(&["stability", path, "--speeds", "10:50:10km/h"], msg);
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// `rail damped` at one speed: every mode (17 DOFs of the coach give 17
/// to 34 entries with Im >= 0), each with f, zeta, lambda, label and a
/// 17-entry shape with magnitude and phase; the table prints the same.
#[test]
fn damped_modes_at_one_speed() {
    let v = json(&["damped", "emu17", "--speed", "120km/h", "--json"]);
    assert_eq!(v["model"], "emu17");
    assert!((v["speed_m_s"].as_f64().unwrap_or(0.0) - 120.0 / 3.6).abs() < 1e-12);
    let modes = v["modes"].as_array().expect("modes");
    assert!((17..=34).contains(&modes.len()), "{} modes", modes.len());
    for m in modes {
        assert_eq!(m["shape"].as_array().map(|a| a.len()), Some(17));
        assert!(m["label"].as_str().is_some_and(|l| !l.is_empty()));
        let (re, im) = (m["eigenvalue"][0].as_f64().unwrap_or(f64::NAN), m["eigenvalue"][1].as_f64().unwrap_or(-1.0));
        assert!(im >= 0.0 && re.is_finite());
    }
    // 120 km/h is above the coach's critical speed (105.5 km/h, see
    // coach_critical_speed_and_plots): unstable, least damped first.
    assert_eq!(v["unstable"], true);
    assert!(modes[0]["damping_ratio"].as_f64().unwrap_or(1.0) < 0.0);
    assert!(v["max_relative_residual"].as_f64().unwrap_or(1.0) < 1e-12);
    let table = ok(&["damped", "emu17", "--speed", "120km/h"]);
    assert!(table.contains("UNSTABLE") && table.contains("shape (|u| >= 0.05"), "{table}");
}

/// One owner for the critical speed: `rail stability` and `rail analyze`
/// print the same number for the paper's coach (issue 9 found 71.0 vs
/// 70.9 km/h from two bisections), on different speed grids.
#[test]
fn stability_and_analyze_agree() {
    let d = tmp("agree");
    let so = ok(&["stability", "emu17_paper", "--speeds", "20:200:5km/h", "--out", d.to_str().unwrap_or(".")]);
    let line = so.lines().find(|l| l.starts_with("critical speed:")).unwrap_or_else(|| panic!("{so}"));
    let a = ok(&["analyze", "--out", d.to_str().unwrap_or("."), "--speeds", "40:100:20km/h", "--points", "200"]);
    let aline = a.lines().find(|l| l.starts_with("critical speed:")).unwrap_or_else(|| panic!("{a}"));
    let num = |l: &str| l.split_whitespace().nth(2).map(str::to_string);
    assert_eq!(num(line), num(aline), "{line}\n{aline}");
    assert!(num(line).and_then(|x| x.parse::<f64>().ok()).is_some_and(|k| (60.0..80.0).contains(&k)), "{line}");
    let _ = std::fs::remove_dir_all(&d);
}
