//! `rail contact` through the real binary, and a model taking its conicity
//! from profiles.

use crate::util::*;

/// The EN 15302 value of the S1002/UIC60 pair at 3 mm computed by this code
/// (rail-core suite `manchester_pair_contact_jumps_and_conicity`; no
/// published value for the pair could be retrieved, see
/// docs/contact-geometry.md).
const LAMBDA_3MM: f64 = 0.1837;

#[test]
fn contact_json_has_jumps_conicity_parameters_and_plots() {
    let dir = tmp("contact-json");
    let out = dir.to_string_lossy().into_owned();
    let v = json(&["contact", "s1002", "uic60", "--json", "--out", &out]);
    let jumps: Vec<f64> =
        v["jumps"].as_array().expect("jumps").iter().filter_map(|j| j["y_m"].as_f64().map(|y| y * 1e3)).collect();
    assert_eq!(jumps.len(), 6, "{jumps:?}");
    assert!((jumps[3] - 0.2080).abs() < 1e-3 && (jumps[5] - 6.2504).abs() < 1e-3, "{jumps:?}");
    let c3 =
        v["conicity"].as_array().expect("conicity").iter().find(|c| c["amplitude_m"] == 0.003).expect("3 mm").clone();
    assert!((c3["en15302"].as_f64().expect("en15302") - LAMBDA_3MM).abs() < 5e-4, "{c3}");
    let p = &v["parameters"];
    assert_eq!(p["lambda_e"], c3["en15302"]);
    assert!(p["sigma"].as_f64().expect("sigma") > 0.0 && p["epsilon"].as_f64().expect("epsilon") > 0.0);
    // The shifts: y from -12 to 12 mm, Delta r odd.
    let y = v["y_m"].as_array().expect("y");
    let dr = v["delta_r_m"].as_array().expect("dr");
    assert_eq!(y.len(), dr.len());
    let (first, last) = (dr[0].as_f64().expect("dr"), dr[dr.len() - 1].as_f64().expect("dr"));
    assert!((first + last).abs() < 1e-12 && last > 0.020, "{first} {last}");
    for f in ["delta_r.svg", "contact_angles.svg", "roll.svg", "profiles.svg"] {
        let svg = std::fs::read_to_string(dir.join(f)).expect("plot written");
        assert!(svg.starts_with("<svg"), "{f}");
    }
    assert!(dir.join("contact.csv").exists() && dir.join("delta_r.svg").exists());
    assert!(assert_layout_ok(&[&dir]) >= 3, "the contact plots pass the layout checks");
}

#[test]
fn contact_csv_and_text() {
    let dir = tmp("contact-csv");
    let out = dir.to_string_lossy().into_owned();
    let csv = ok(&["contact", "s1002", "uic60", "--csv", "--points", "201", "--out", &out]);
    let rows: Vec<&str> = csv.lines().collect();
    assert!(rows[0].starts_with("y_mm,delta_r_mm,roll_rad"), "{}", rows[0]);
    // 201 shifts plus the two states of each of the 6 jumps.
    assert_eq!(rows.len(), 1 + 201 + 12, "{}", rows.len());
    let text = ok(&["contact", "s1002", "uic60", "--points", "201", "--out", &out]);
    assert!(text.contains("jump of the right contact at y = +4.847"), "{text}");
    assert!(text.contains("EN 15302") && text.contains("wrote"), "{text}");
}

#[test]
fn contact_toml_lines_load_into_a_model() {
    let dir = tmp("contact-toml");
    let out = dir.to_string_lossy().into_owned();
    let lines = ok(&["contact", "s1002", "uic60", "--toml", "--out", &out]);
    assert!(lines.contains("lambda_e = { value = 0.18") && lines.contains("source = \"EN 15302"), "{lines}");
    // Replace the coach wheelset's contact-geometry parameters by the lines.
    let base = std::fs::read_to_string("models/wheelset.toml").expect("wheelset model");
    // Only in [parameters]: the [[wheelset]] table has keys of the same names.
    let (params, tables) = base.split_at(base.find("[[body]]").expect("a [[body]] table"));
    let kept: Vec<&str> = params
        .lines()
        .filter(|l| !["r0 =", "lambda_e =", "sigma =", "l_0 ="].iter().any(|k| l.starts_with(k)))
        .collect();
    let text = kept.join("\n").replacen("[parameters]", &format!("[parameters]\n{lines}"), 1) + "\n" + tables;
    let model = dir.join("wheelset_s1002.toml");
    std::fs::write(&model, text).expect("write model");
    let s = ok(&["check", &model.to_string_lossy()]);
    assert!(s.contains("ok: model 'wheelset'"), "{s}");
}

#[test]
fn a_model_takes_its_conicity_from_profile_files_next_to_it() {
    let dir = tmp("contact-model");
    std::fs::create_dir_all(dir.join("profiles")).expect("mkdir");
    std::fs::copy("models/profiles/MBench_S1002_v3.prw", dir.join("profiles/s1002.prw")).expect("copy");
    let base = std::fs::read_to_string("models/wheelset.toml").expect("wheelset model");
    // Only in [parameters]: the [[wheelset]] table has a `lambda_e` key too.
    let (params, tables) = base.split_at(base.find("[[body]]").expect("a [[body]] table"));
    let text: String = params
        .lines()
        .map(|l| {
            if l.starts_with("lambda_e =") {
                "lambda_e = { value = \"conicity('profiles/s1002.prw', 'uic60', 1.435, 1/40, 0.003)\", unit = \"-\" }"
                    .to_string()
            } else {
                l.to_string()
            }
        })
        .collect::<Vec<_>>()
        .join("\n")
        + "\n"
        + tables;
    let model = dir.join("m.toml");
    std::fs::write(&model, &text).expect("write model");
    let m = model.to_string_lossy().into_owned();
    ok(&["check", &m]);
    // The generated code holds the literal and the provenance.
    let code = ok(&["codegen", &m]);
    let lit = code.lines().find(|l| l.trim_start().starts_with("lambda_e: 0.18")).expect("lambda_e literal");
    let v: f64 = lit
        .trim()
        .trim_start_matches("lambda_e:")
        .trim()
        .trim_end_matches(',')
        .trim_end_matches("_f64")
        .parse()
        .expect("number");
    assert!((v - LAMBDA_3MM).abs() < 5e-4, "{lit}");
    assert!(code.contains("EN 15302 kinematic integration") && code.contains("s1002.prw"));
    // A missing file is an error at the call, naming the built-ins.
    std::fs::write(&model, text.replace("profiles/s1002.prw", "profiles/none.prw")).expect("write model");
    let e = fails(&["check", &m]);
    assert!(e.contains("m.toml:") && e.contains("neither a file nor a built-in") && e.contains("^^^"), "{e}");
}

#[test]
fn contact_refuses_bad_input_with_clear_messages() {
    let dir = tmp("contact-bad");
    let out = dir.to_string_lossy().into_owned();
    fails_with(&["contact", "s1003", "uic60", "--out", &out], "neither a file nor a built-in");
    fails_with(&["contact", "uic60", "s1002", "--out", &out], "is a rail profile");
    fails_with(&["contact", "s1002", "uic60", "--gauge", "1435", "--out", &out], "needs a unit");
    fails_with(&["contact", "s1002", "uic60", "--inclination", "steep", "--out", &out], "is not a slope");
    // A wheelset far too narrow for the track: the wheels miss the rails.
    fails_with(&["contact", "s1002", "uic60", "--back-to-back", "1000mm", "--out", &out], "no contact possible");
    // An unsorted text profile: its file and line.
    let bad = dir.join("bad.txt");
    std::fs::write(&bad, "-20 1\n-10 0.5\n0 0\n-5 0.2\n10 -0.5\n20 -1\n").expect("write");
    fails_with(&["contact", &bad.to_string_lossy(), "uic60", "--out", &out], "bad.txt:4:1: error");
    // A self-intersecting one: the line of the crossing segment.
    let cross = dir.join("cross.txt");
    std::fs::write(&cross, "-20 0\n0 0\n10 1\n-10 -1\n-5 2\n20 3\n").expect("write");
    let e = fails(&["contact", &cross.to_string_lossy(), "uic60", "--out", &out]);
    assert!(e.contains("cross.txt:4:1: error") && e.contains("crosses itself"), "{e}");
    // Too few points, and a profile in metres read as mm: the file and the hint.
    let few = dir.join("few.txt");
    std::fs::write(&few, "-10 0.5\n0 0\n10 -0.5\n").expect("write");
    let e = fails(&["contact", &few.to_string_lossy(), "uic60", "--out", &out]);
    assert!(e.contains("few.txt:") && e.contains("only 3 profile point(s)"), "{e}");
    let metres = dir.join("metres.txt");
    std::fs::write(&metres, "-0.03 0.001\n-0.01 0.0002\n0 0\n0.01 -0.0002\n0.03 -0.001\n").expect("write");
    let e = fails(&["contact", &metres.to_string_lossy(), "uic60", "--out", &out]);
    assert!(e.contains("metres.txt:") && e.contains("metres"), "{e}");
}

/// The EN 15302 reference profiles (models/profiles/en15302, z upwards in
/// the files), placed as the benchmark does: 1435.16 mm gauge, the rail file
/// in its track position, roll held at zero.
fn en15302(case: &[&str], out: &str) -> serde_json::Value {
    let d = concat!(env!("CARGO_MANIFEST_DIR"), "/models/profiles/en15302/");
    let (wheel, rail) = (format!("{d}{}", case[0]), format!("{d}SUIC519A.dat"));
    let mut args = vec![
        "contact",
        &wheel,
        &rail,
        "--mirror-z",
        "--inclination",
        "0",
        "--gauge",
        "1435.16mm",
        "--roll",
        "zero",
        "--shift",
        "7.1mm",
        "--points",
        "143",
        "--json",
        "--out",
        out,
    ];
    let extra: Vec<String> = case[1..].iter().map(|s| s.replace("@", d)).collect();
    args.extend(extra.iter().map(|s| s.as_str()));
    json(&args)
}

#[test]
fn en15302_hollow_wheel_reports_no_oscillation_per_amplitude_and_computes_the_rest() {
    // Case E4 (wheel I, hollow): Delta r is zero for |y| < 1.7 mm, so no
    // kinematic oscillation exists below 1.7 mm (the reference reports 0 up
    // to 1.7 mm); 2 and 3 mm are computed (reference 0.293 and 0.489, band
    // +-0.05: models/profiles/en15302/ben_E4.dat). The command does not fail.
    let dir = tmp("contact-e4");
    let v = en15302(&["RUIC519I.dat", "--amplitudes", "1mm,2mm,3mm", "--amplitude", "1mm"], &dir.to_string_lossy());
    let c = v["conicity"].as_array().expect("conicity");
    assert_eq!(c.len(), 3, "{c:?}");
    assert_eq!(c[0]["no_oscillation"], true, "{}", c[0]);
    let smallest = c[0]["smallest_amplitude_m"].as_f64().expect("smallest") * 1e3;
    assert!((smallest - 1.7).abs() < 0.1, "{smallest}");
    assert!(c[0]["en15302"].is_null() && c[0]["error"].is_string(), "{}", c[0]);
    // The model parameters at 1 mm do not exist either: null, with the reason.
    assert!(v["parameters"].is_null(), "{}", v["parameters"]);
    assert!(v["parameters_error"].as_str().expect("reason").contains("1 mm"), "{}", v["parameters_error"]);
    for (row, want) in [(&c[1], 0.293), (&c[2], 0.489)] {
        let t = row["en15302"].as_f64().expect("computed");
        assert!((t - want).abs() < 0.05, "{row}");
    }
    assert_eq!(v["roll"], "zero");
    assert_eq!(c[1]["no_oscillation"], false);
}

#[test]
fn en15302_mixed_pair_and_radii_from_the_cli() {
    // E9: wheel A right, wheel B left (reference 0.132 at 3 mm); E5: wheel A
    // both, left radius 459 mm (reference 0.261 at 3 mm). Band +-0.05.
    let dir = tmp("contact-e9");
    let out = dir.to_string_lossy().into_owned();
    let v = en15302(&["RUIC519A.dat", "--left-wheel", "@RUIC519B.dat", "--amplitudes", "3mm"], &out);
    let t = v["conicity"][0]["en15302"].as_f64().expect("E9");
    assert!((t - 0.132).abs() < 0.05, "{t}");
    assert!(v["left"]["wheel"].as_str().expect("name").contains("RUIC519B"), "{}", v["left"]);
    let v = en15302(&["RUIC519A.dat", "--left-radius", "459mm", "--amplitudes", "3mm"], &out);
    let t = v["conicity"][0]["en15302"].as_f64().expect("E5");
    assert!((t - 0.261).abs() < 0.05, "{t}");
    assert_eq!(v["nominal_radius_m"][0], 0.459);
    // The centre of the motion moves with the radius difference: Delta r(0) = +1 mm.
    assert!(v["conicity"][0]["centre_m"].as_f64().expect("centre") < -1e-3, "{}", v["conicity"][0]);
}
