//! CLI tests of the whole-track commands (issue 24): `rail curving`, the
//! per-rail response, whole-track `rail simulate`, `rail stability` in a
//! curve.

use crate::util::*;

/// `rail curving --json`: the table's shape, the indices' signs in a right
/// curve with cant excess and deficiency, the limits, the plots.
#[test]
fn curving_table_json_and_plots() {
    let d = tmp("curving");
    let j = json(&[
        "curving",
        "emu17",
        "--radius",
        "300m,600m",
        "--cant",
        "100mm",
        "--speeds",
        "40:100:30km/h",
        "--mu",
        "0.3",
        "--flange-clearance",
        "9mm",
        "--flange-angle",
        "70deg",
        "--flange-stiffness",
        "50kN/mm",
        "--json",
        "--plot",
        d.to_str().expect("path"),
    ]);
    assert_eq!(j["model"], "emu17");
    let pts = j["points"].as_array().expect("points");
    assert_eq!(pts.len(), 6);
    for p in pts {
        let s = &p["state"];
        assert!(p["error"].is_null(), "{p}");
        let w1 = &s["wheelsets"][0];
        assert_eq!(w1["body"], "w1");
        // The leading wheelset of a right curve moves outwards (-y) and
        // turns its nose outwards (negative yaw); the outer (left) wheel guides.
        assert!(w1["lateral_position_m"].as_f64().expect("y") < 0.0, "{w1}");
        assert!(w1["angle_of_attack_rad"].as_f64().expect("aoa") < 0.0);
        let yq = w1["wheels"][0]["y_over_q"].as_f64().expect("Y/Q");
        assert!(yq > 0.0 && yq < w1["wheels"][0]["nadal_limit"].as_f64().expect("lim"));
        assert!((w1["wheels"][0]["nadal_limit"].as_f64().expect("lim") - 1.3416).abs() < 1e-3);
        assert!((w1["prudhomme_limit_n"].as_f64().expect("lim") - 44_621.0).abs() < 1.0);
    }
    // Cant deficiency grows with speed; at 40 km/h in the 600 m curve the
    // cant is in excess.
    let i = |k: usize| pts[k]["state"]["cant_deficiency_m"].as_f64().expect("I");
    assert!(i(3) < 0.0 && i(3) < i(4) && i(4) < i(5));
    assert!(
        assert_layout_ok(&[&d.join("curving_y_over_q_vs_speed.svg"), &d.join("curving_sum_y_ratio_vs_radius.svg")]) > 0
    );
    let text = ok(&["curving", "emu17", "--curve", "300m", "--cant", "150mm", "--speeds", "60km/h"]);
    assert!(text.contains("steady-state curving") && text.contains("Y/Q"), "{text}");
    let err = fails(&["curving", "emu17", "--speeds", "60km/h"]);
    assert!(err.contains("--radius"), "{err}");
    let err = fails(&["curving", "emu17_paper", "--radius", "300m", "--speeds", "60km/h"]);
    assert!(err.contains("no [[wheelset]] element"), "{err}");
    let _ = std::fs::remove_dir_all(&d);
}

/// Lateral (Wd) and vertical (Wb) ride of the lateral-vertical coach from
/// one response run with all four FRA class 5 irregularities.
#[test]
fn response_gives_lateral_and_vertical_ride_in_one_run() {
    let j = json(&[
        "response",
        "models/emu17_lv.toml",
        "--speed",
        "60km/h",
        "--track-class",
        "fra5",
        "--output",
        "car_lateral",
        "--output",
        "car_vertical",
        "--points",
        "400",
        "--json",
    ]);
    let outs = j["outputs"].as_array().expect("outputs");
    assert_eq!(outs.len(), 2);
    assert_eq!(outs[0]["weighting"], "Wd");
    assert_eq!(outs[1]["weighting"], "Wb");
    for o in outs {
        assert!(o["a_w_m_s2"].as_f64().expect("a_w") > 0.01, "{o}");
    }
    // The first of `outputs` is the result's own output.
    assert_eq!(outs[0]["a_w_m_s2"], j["a_w_m_s2"]);
    let channels: Vec<&str> =
        j["irregularities"].as_array().expect("irr").iter().filter_map(|x| x["channel"].as_str()).collect();
    assert_eq!(channels, ["alignment", "gauge", "vertical_profile", "cross_level"]);
    assert_eq!(j["irregularities"][1]["inputs"], 0, "a symmetric linear coach has no gauge input");
}

/// `rail simulate` over a whole track: a short-form curve with the four
/// FRA 5 irregularities, the files, the section statistics, and a track
/// file with a measured record read back from the run's own record.
#[test]
fn simulate_over_a_whole_track() {
    let d = tmp("whole_track");
    let out = d.to_str().expect("path");
    let j = json(&[
        "simulate",
        "emu17",
        "--speed",
        "50km/h",
        "--rate",
        "100Hz",
        "--curve",
        "400m",
        "--cant",
        "80mm",
        "--transition",
        "40m",
        "--curve-length",
        "60m",
        "--straight",
        "30m",
        "--track-class",
        "fra5",
        "--out",
        out,
        "--json",
    ]);
    let sec = &j["sections"][0];
    assert!((sec["radius_m"].as_f64().expect("R") - 400.0).abs() < 1e-9, "{sec}");
    assert_eq!(sec["wheels"].as_array().expect("wheels").len(), 8);
    let p = &sec["wheels"][0]["y_over_q"];
    assert!(p["p50"].as_f64().expect("p50") <= p["p99_85"].as_f64().expect("p99.85"));
    assert!(j["notes"][0].as_str().expect("note").contains("not a certification"));
    // The histories are in the result (JSON and npz), one sample per distance.
    let n = j["distance_m"].as_array().expect("distance").len();
    assert!(n > 10);
    assert_eq!(j["wheels"].as_array().expect("wheels").len(), 8);
    assert_eq!(j["wheels"][0]["y_over_q"].as_array().expect("Y/Q").len(), n);
    assert_eq!(j["sum_y"][0]["sum_y_n"].as_array().expect("Sum Y").len(), n);
    for f in ["whole_track.csv", "track_record.csv", "y_over_q.svg", "sum_y.svg"] {
        assert!(d.join(f).exists(), "{f}");
    }
    assert!(assert_layout_ok(&[&d.join("y_over_q.svg"), &d.join("sum_y.svg")]) > 0);
    // The run's record as a measured record of a track file.
    let file = d.join("t.toml");
    std::fs::write(
        &file,
        "[track]\nname = \"measured\"\n[[element]]\ntype = \"straight\"\nlength = \"100m\"\n[irregularities]\nmeasured = \"track_record.csv\"\nshortest_wavelength = \"3m\"\n",
    )
    .expect("write");
    let text = ok(&[
        "simulate",
        "emu17",
        "--speed",
        "50km/h",
        "--rate",
        "100Hz",
        "--track",
        file.to_str().expect("p"),
        "--out",
        out,
    ]);
    assert!(text.contains("measured record") && text.contains("track_record.csv"), "{text}");
    let err = fails(&["simulate", "emu17", "--speed", "50km/h", "--curve", "300kg"]);
    assert!(err.contains("length"), "{err}");
    let _ = std::fs::remove_dir_all(&d);
}

/// The suspension elements' internal states (x = [q; q'; z]) and
/// characteristics are not in the curving equations: curving, stability in
/// a curve and the whole-track run refuse a model with them, naming the
/// elements, rather than leave them out silently.
#[test]
fn track_analyses_refuse_models_with_suspension_elements() {
    let m = "models/emu17_yaw_dampers.toml";
    for args in [
        vec!["curving", m, "--radius", "600m", "--speeds", "60km/h"],
        vec!["stability", m, "--radius", "1000m", "--speeds", "100km/h"],
        vec!["simulate", m, "--speed", "50km/h", "--curve", "300m", "--out", "out/refused"],
    ] {
        let err = fails(&args);
        assert!(err.contains("suspension elements") && err.contains("do not include them"), "{args:?}: {err}");
    }
}

/// The coach on S1002/UIC60 profile contact named in its model file
/// (issue 22; models/emu17_s1002.toml): curving in a canted 600 m curve and
/// a short nonlinear whole-track run. Checks: the provenance names the pair
/// and the law of every wheelset; the quasi-static force balance of the
/// whole vehicle in the track plane, `-sum(Sum Y) = M a_q` (M = 31 t: car
/// 19.8 t, two bogies 2.4 t, four wheelsets 1.6 t, the Appendix), to 1e-6
/// (Newton's residual forces are below 1e-3 N of 5.2 kN); the Nadal limit
/// from the table's largest contact angle, S1002's flange flank of about
/// 70 deg (EN 13715; 1.3416 at exactly 70 deg, mu 0.3), within 0.02; the
/// leading wheelset's shift the same order as the linear element's (the
/// same file without `profiles`, its numbers the pair's 3 mm
/// linearisation, saturated at the same mu): ratio within 0.5-2.
#[test]
fn curving_and_whole_track_with_profile_contact() {
    let m = "models/emu17_s1002.toml";
    let args = ["curving", m, "--radius", "600m", "--cant", "100mm", "--speeds", "80km/h", "--json"];
    let j = json(&args);
    let contact = j["contact"].as_array().expect("contact");
    assert_eq!(contact.len(), 4);
    for c in contact {
        let c = c.as_str().expect("str");
        assert!(
            c.contains("profiles s1002/uic60, gauge 1435 mm") && c.contains("FASTSIM") && c.contains("mu = 0.3"),
            "{c}"
        );
    }
    let s = &j["points"][0]["state"];
    let a_q = s["track_plane_acceleration_m_s2"].as_f64().expect("a_q");
    let ws = s["wheelsets"].as_array().expect("wheelsets");
    let sum: f64 = ws.iter().map(|w| w["sum_y_n"].as_f64().expect("Sum Y")).sum();
    let want = 31_000.0 * a_q;
    assert!(a_q > 0.1 && (-sum - want).abs() < 1e-6 * want, "Sum Y {sum} N, M a_q {want} N");
    let w1 = &ws[0];
    let lim = w1["wheels"][0]["nadal_limit"].as_f64().expect("Nadal");
    assert!((lim - 1.3416).abs() < 0.02, "Nadal limit {lim}");
    let yq = w1["wheels"][0]["y_over_q"].as_f64().expect("Y/Q");
    assert!(yq > 0.0 && yq < lim, "Y/Q {yq}");
    let y_profile = w1["lateral_position_m"].as_f64().expect("y");
    let d = tmp("profile_contact");
    let text = std::fs::read_to_string(m).expect("model");
    let linear = d.join("emu17_linear.toml");
    std::fs::write(&linear, text.lines().filter(|l| !l.starts_with("profiles =")).collect::<Vec<_>>().join("\n"))
        .expect("write");
    let lin = linear.to_str().expect("path");
    let jl =
        json(&["curving", lin, "--radius", "600m", "--cant", "100mm", "--speeds", "80km/h", "--mu", "0.3", "--json"]);
    assert!(jl["contact"][0].as_str().expect("str").contains("linear [[wheelset]]"), "{}", jl["contact"][0]);
    let y_linear = jl["points"][0]["state"]["wheelsets"][0]["lateral_position_m"].as_f64().expect("y");
    let ratio = y_profile / y_linear;
    assert!(y_profile < 0.0 && (0.5..2.0).contains(&ratio), "y1 profile {y_profile} m, linear {y_linear} m");
    // The nonlinear whole-track run on the profiles (Shen-Hedrick-Elkins,
    // the cheap law, named by the file's `creep` key): 65 m at 80 km/h.
    let shen = d.join("emu17_shen.toml");
    std::fs::write(&shen, text.replace("radius = \"476mm\" }", "radius = \"476mm\", creep = \"shen\" }"))
        .expect("write");
    let out = d.join("out");
    let js = json(&[
        "simulate",
        shen.to_str().expect("path"),
        "--nonlinear",
        "--speed",
        "80km/h",
        "--rate",
        "100Hz",
        "--curve",
        "600m",
        "--cant",
        "100mm",
        "--transition",
        "20m",
        "--curve-length",
        "20m",
        "--straight",
        "5m",
        "--out",
        out.to_str().expect("path"),
        "--json",
    ]);
    let c = js["contact"][0].as_str().expect("contact");
    assert!(c.contains("s1002/uic60") && c.contains("Shen-Hedrick-Elkins"), "{c}");
    // The leading outer wheel in the body of the curve against the
    // quasi-static curving of the same file: within 20 % (the curve body
    // with every wheelset on it is 2.5 m of a 20 m curve, entered from a
    // 20 m transition, so the transient has not died out; 9 % seen).
    let yq_run = js["sections"][0]["wheels"][0]["y_over_q"]["max"].as_f64().expect("Y/Q");
    let shen_path = shen.to_str().expect("path");
    let jq = json(&["curving", shen_path, "--radius", "600m", "--cant", "100mm", "--speeds", "80km/h", "--json"]);
    let yq_static = jq["points"][0]["state"]["wheelsets"][0]["wheels"][0]["y_over_q"].as_f64().expect("Y/Q");
    assert!((yq_run - yq_static).abs() < 0.2 * yq_static, "Y/Q run {yq_run}, quasi-static {yq_static}");
    // `--creep shen` on the file that names FASTSIM is the file that names
    // Shen-Hedrick-Elkins, to the bit.
    let jc =
        json(&["curving", m, "--radius", "600m", "--cant", "100mm", "--speeds", "80km/h", "--creep", "shen", "--json"]);
    assert!(jc["contact"][0].as_str().is_some_and(|c| c.contains("Shen-Hedrick-Elkins")), "{}", jc["contact"][0]);
    assert_eq!(jc["points"][0]["state"], jq["points"][0]["state"]);
    fails_with(
        &["stability", "emu17", "--radius", "600m", "--curve-mu", "0.3", "--creep", "polach"],
        "model 'emu17' has no wheelset on profiles",
    );
    // The synthesized-track nonlinear run of a model with profiles runs on
    // its contact tables: the whole-track run over a straight track.
    let jn = json(&[
        "simulate",
        m,
        "--nonlinear",
        "--mu",
        "0.3",
        "--speed",
        "100km/h",
        "--length",
        "20m",
        "--rate",
        "200Hz",
        "--out",
        out.to_str().expect("path"),
        "--json",
    ]);
    let contact = jn["contact"].as_array().expect("contact");
    assert_eq!(contact.len(), 4, "{contact:?}");
    assert!(contact.iter().all(|c| c.as_str().is_some_and(|t| t.contains("s1002/uic60"))), "{contact:?}");
    assert!(jn["track"].as_str().is_some_and(|t| t.starts_with("straight, 20 m")), "{}", jn["track"]);
    let _ = std::fs::remove_dir_all(&d);
}

/// `profiles` paths are relative to the model file, not to the working
/// directory, and a side may carry its own wheel (a copy of the S1002
/// file here, standing for a worn one); a missing file is an error at its
/// value with the path tried.
#[test]
fn profile_files_are_relative_to_the_model_file() {
    let d = tmp("profile_paths");
    std::fs::create_dir_all(d.join("sub")).expect("dir");
    std::fs::copy("models/profiles/MBench_S1002_v3.prw", d.join("sub/worn.prw")).expect("copy");
    let line = "gravitational_yaw = false\naxle_load = \"m_axle*g\"\nprofiles = { wheel = \"s1002\", right_wheel = \"sub/worn.prw\", rail = \"uic60\", radius = \"476mm\" }";
    let text =
        std::fs::read_to_string("models/wheelset_free.toml").expect("model").replace("gravitational_yaw = false", line);
    let m = d.join("m.toml");
    std::fs::write(&m, &text).expect("write");
    let path = m.to_str().expect("path");
    let args = ["curving", path, "--radius", "1200m", "--cant", "50mm", "--speeds", "60km/h", "--json"];
    let j = json(&args);
    let c = j["contact"][0].as_str().expect("contact");
    assert!(c.contains("left s1002/uic60, right worn.prw/uic60"), "{c}");
    assert!(j["points"][0]["error"].is_null(), "{}", j["points"][0]);
    std::fs::write(&m, text.replace("sub/worn.prw", "sub/wrn.prw")).expect("write");
    let err = fails(&args);
    assert!(
        err.contains("m.toml:") && err.contains("sub/wrn.prw") && err.contains("neither a file nor a built-in"),
        "{err}"
    );
    let _ = std::fs::remove_dir_all(&d);
}
