//! The real binary on `rail simulate` and `rail hunting`.

use crate::util::*;

/// A number after `key` on the first line containing `key`.
fn number_after(text: &str, key: &str) -> f64 {
    let line = text.lines().find(|l| l.contains(key)).unwrap_or_else(|| panic!("no '{key}' in:\n{text}"));
    let rest = &line[line.find(key).expect("key") + key.len()..];
    let tok: String = rest.trim_start().chars().take_while(|c| c.is_ascii_digit() || ".-+e".contains(*c)).collect();
    tok.parse().unwrap_or_else(|_| panic!("no number after '{key}' in: {line}"))
}

/// The RMS column of a channel row of the summary table.
fn rms_of(text: &str, channel: &str) -> f64 {
    let line =
        text.lines().find(|l| l.starts_with(channel)).unwrap_or_else(|| panic!("no row '{channel}' in:\n{text}"));
    line[channel.len()..].split_whitespace().next().and_then(|x| x.parse().ok()).expect("RMS")
}

/// The built-in paper coach on the generated fixed-size path: the CSV has
/// one row per sample and its columns reproduce the printed RMS; the
/// record's RMS is the spectrum's band RMS (deterministic amplitudes); the
/// time RMS of the car-cg displacement and acceleration is `rail
/// response`'s spectral RMS within 5 % (a 131-s record: the harmonic
/// spacing 1/T against the paper coach's lightly damped car modes gives
/// 1-2 %, see rail-core's Monte Carlo test); the model file on the dynamic
/// path gives the same numbers; the plots exist.
#[test]
fn simulate_linear_matches_response_and_writes_files() {
    let out = tmp("simulate");
    let dir = out.to_str().unwrap_or(".");
    let so = ok(&["simulate", "--speed", "30km/h", "--length", "1km", "--out", dir, "--png"]);
    assert!(so.contains("linear (fixed, generated emu17_paper)"), "{so}");
    assert!(so.contains("periodic steady state"), "{so}");
    let rec = number_after(&so, "record RMS");
    let band = number_after(&so, "band RMS of the spectrum");
    assert!((rec - band).abs() < 1e-3 * band, "{so}");
    let d = rms_of(&so, "car_lateral displacement");
    let a = rms_of(&so, "car_lateral acceleration");
    let spectral = ok(&["response", "--speed", "30km/h"]);
    let sd = number_after(&spectral, "displacement") * 1e-3;
    let sa = number_after(&spectral, "acceleration");
    assert!((d / sd - 1.0).abs() < 0.05 && (a / sa - 1.0).abs() < 0.05, "time {d} {a}, spectral {sd} {sa}");
    let csv = std::fs::read_to_string(out.join("simulation.csv")).expect("csv");
    let mut lines = csv.lines();
    let header = lines.next().expect("header");
    assert!(
        header.starts_with("t [s],track_position [m],w1.u [m],w2.u [m],w3.u [m],w4.u [m],car_lateral_displacement [m]"),
        "{header}"
    );
    let col: Vec<f64> = lines.map(|l| l.split(',').nth(6).and_then(|x| x.parse().ok()).expect("value")).collect();
    // One period of the record: 1 km at 1/120 m is 120,000 samples (the FFT takes any length).
    assert_eq!(col.len(), 120_000);
    let rms = (col.iter().map(|x| x * x).sum::<f64>() / col.len() as f64).sqrt();
    assert!((rms / d - 1.0).abs() < 1e-5, "CSV RMS {rms} vs printed {d}");
    for f in ["output1_displacement.svg", "output1_acceleration.svg", "track.svg"] {
        let svg = std::fs::read_to_string(out.join(f)).unwrap_or_default();
        assert!(svg.contains("<svg") && svg.contains("time t [s]"), "{f}");
    }
    assert_layout_ok(&[&out]);
    // --png: each plot also as PNG, with text drawn by the embedded font.
    let (w, h, ink) =
        rail_core::report::png::ink_pixels(&std::fs::read(out.join("track.png")).expect("track.png")).expect("decodes");
    assert!(w > 1000 && h > 500 && ink > 5000, "{w} x {h}, {ink} ink pixels");
    let dynamic = ok(&["simulate", "models/emu17_paper.toml", "--speed", "30km/h", "--length", "1km", "--out", dir]);
    assert!(dynamic.contains("linear (dynamic)"), "{dynamic}");
    for ch in ["car_lateral displacement", "car_lateral acceleration"] {
        assert!((rms_of(&dynamic, ch) / rms_of(&so, ch) - 1.0).abs() < 1e-5, "{ch}: fixed vs dynamic");
    }
    let _ = std::fs::remove_dir_all(&out);
}

/// Bad input: clear errors, no panic.
#[test]
fn simulate_errors() {
    fails_with(&["simulate", "--speed", "100km/h", "--length", "200m", "--out", "/tmp/x"], "not asymptotically stable");
    fails_with(&["simulate", "--speed", "30km/h", "--length", "2"], "needs a unit");
    fails_with(&["simulate", "--speed", "30km/h", "--length", "2 miles"], "unknown unit 'miles'");
    fails_with(&["simulate", "--speed", "30km/h", "--length", "200m", "--nonlinear"], "--mu");
    fails_with(&["simulate", "--speed", "30km/h", "--length", "200m", "--output", "c.q"], "no such DOF");
    fails_with(&["simulate", "--speed", "30km/h", "--length", "200m", "--f-max", "600"], "rate/2");
    fails_with(
        &["simulate", "--speed", "30km/h", "--nonlinear", "--mu", "0.3", "--flange-clearance", "0.01"],
        "go together",
    );
    fails_with(
        &["simulate", "--speed", "30km/h", "--nonlinear", "--mu", "0.3", "--contact-half-distance", "l_zz"],
        "expected a number (SI, or with a unit) or the name of a parameter",
    );
}

/// Test inputs of the nonlinear contact (not data): mu, flange clearance [m], flange stiffness [N/m].
const CONTACT: [&str; 6] = ["--mu", "0.3", "--flange-clearance", "0.008", "--flange-stiffness", "1e7"];

/// The nonlinear contact on the coach above its linear critical speed
/// (71 km/h): bounded by the flange, the run reports its steps; and the
/// ramp on the restrained wheelset prints the linear critical speed of the
/// closed form (341.6 km/h, docs/stability.md section 4) beside the
/// nonlinear one, which is lower with creep saturation and flange contact
/// (a subcritical bifurcation), and writes the bifurcation diagram. The
/// contact values are test inputs, not data: mu = 0.3, flange clearance
/// 8 mm, 10 MN/m.
#[test]
fn nonlinear_simulation_and_hunting() {
    let out = tmp("nonlinear");
    let dir = out.to_str().unwrap_or(".");
    let args = ["simulate", "--speed", "90km/h", "--length", "100m", "--nonlinear", "--contact-half-distance", "l_b"];
    let so = ok(&[&args[..], &CONTACT, &["--out", dir]].concat());
    assert!(so.starts_with("nonlinear:") && so.contains("steps ("), "{so}");
    let peak: f64 = so
        .lines()
        .find(|l| l.starts_with("car_lateral displacement"))
        .and_then(|l| l.split_whitespace().nth(3))
        .and_then(|x| x.parse().ok())
        .expect("peak");
    assert!(peak.is_finite() && peak < 0.1, "bounded: {peak} m");
    let args =
        ["hunting", "models/wheelset_restrained.toml", "--from", "400km/h", "--to", "250km/h", "--ramp-rate", "5km/h"];
    let h = ok(&[&args[..], &CONTACT, &["--out", dir]].concat());
    let lin = number_after(&h, "linear critical speed:");
    assert!((lin - 341.6).abs() < 0.11, "{h}");
    let nl = number_after(&h, "nonlinear critical speed (ramp):");
    assert!(nl > 250.0 && nl < lin, "{h}");
    let svg = std::fs::read_to_string(out.join("bifurcation.svg")).unwrap_or_default();
    assert!(svg.contains("<svg") && svg.contains("linear critical"), "bifurcation.svg");
    assert_layout_ok(&[&out.join("bifurcation.svg")]);
    let csv = std::fs::read_to_string(out.join("bifurcation.csv")).unwrap_or_default();
    assert!(csv.starts_with("t [s],speed [km/h],amplitude [m],max_creep_ratio,flange_contact\n"), "{csv}");
    let _ = std::fs::remove_dir_all(&out);
}

/// `rail hunting` on a model whose wheelset names profiles takes the
/// constant-speed continuation on the contact tables: the JSON carries the
/// diagram (the physics is checked in rail-core's
/// `continuation::tests`; here: the same numbers reach every view), the CSV
/// one row per run, the plot both branches; the ramp is refused for it
/// (it would run the linear expressions instead of the profiles).
#[test]
fn hunting_continuation_on_profiles() {
    let out = tmp("hunting-continuation");
    let dir = out.to_str().expect("dir");
    let args = [
        "hunting",
        "models/wheelset_s1002.toml",
        "--from",
        "240km/h",
        "--to",
        "120km/h",
        "--step",
        "40km/h",
        "--duration",
        "6",
        "--refine",
        "0km/h",
        "--out",
        dir,
    ];
    let v = json(&[&args[..], &["--json"]].concat());
    assert_eq!(v["model"], "wheelset_s1002");
    assert_eq!(v["character"], "subcritical", "{v}");
    let vn = v["nonlinear_critical_m_s"].as_f64().expect("nonlinear critical speed") * 3.6;
    let onset = v["onset_m_s"].as_f64().expect("onset") * 3.6;
    let lin = v["linearised_critical_speed_m_s"].as_f64().expect("linearised") * 3.6;
    assert!(vn < onset && lin <= onset && onset - 40.0 < lin, "{vn} {onset} {lin}");
    let (down, up) = (v["down"].as_array().expect("down"), v["up"].as_array().expect("up"));
    assert_eq!(down[0]["outcome"], "limit_cycle");
    assert!(v["contact"][0].as_str().is_some_and(|c| c.contains("s1002") && c.contains("Polach")), "{}", v["contact"]);
    let csv = std::fs::read_to_string(out.join("bifurcation.csv")).unwrap_or_default();
    assert!(
        csv.starts_with("branch,speed [km/h],outcome,frequency [Hz],two_point_contact,wheel_lift,amplitude_w [m]\n"),
        "{csv}"
    );
    // The flange cycles at 240 km/h (6.2 mm) lift a wheel (the flank's
    // saturated creep force), the tread cycles below do not; the CSV, JSON
    // and text say the same.
    assert_eq!(down[0]["wheel_lift"], true, "{}", down[0]);
    for p in down.iter().chain(up) {
        let flange = p["amplitude_m"][0].as_f64().unwrap_or(0.0) > 5e-3;
        assert_eq!(p["wheel_lift"], flange, "{p}");
    }
    assert!(csv.lines().nth(1).is_some_and(|l| l.starts_with("down,240") && l.contains(",true,true,")), "{csv}");
    assert_eq!(csv.lines().count(), 1 + down.len() + up.len(), "{csv}");
    let text = ok(&args);
    assert!(text.contains("bifurcation: subcritical"), "{text}");
    assert!(text.lines().any(|l| l.contains("240.0 km/h") && l.contains("wheel lift")), "{text}");
    let svg = std::fs::read_to_string(out.join("bifurcation.svg")).unwrap_or_default();
    assert!(svg.contains("down branch") && svg.contains("nonlinear critical"), "bifurcation.svg");
    assert_layout_ok(&[&out.join("bifurcation.svg")]);
    fails_with(
        &["hunting", "models/wheelset_s1002.toml", "--method", "ramp", "--from", "240km/h", "--to", "120km/h"],
        "rail hunting --method continuation",
    );
    let _ = std::fs::remove_dir_all(&out);
}

/// `rail hunting --wheels`: one continuation per wheel profile on the
/// model's rails, with each pair's conicity; JSON, CSV, text and plot carry
/// the same rows (the library test `conicity_map_*` checks the numbers).
#[test]
fn hunting_conicity_map_of_two_wheels() {
    let out = tmp("hunting-map");
    let dir = out.to_str().expect("dir");
    let args = [
        "hunting",
        "models/wheelset_worn.toml",
        "--from",
        "240km/h",
        "--to",
        "160km/h",
        "--step",
        "40km/h",
        "--duration",
        "4",
        "--refine",
        "0km/h",
        "--wheels",
        "models/profiles/en15302/RUIC519A.dat,models/profiles/en15302/RUIC519I.dat",
        "--conicity-amplitudes",
        "2mm,3mm",
        "--out",
        dir,
    ];
    let v = json(&[&args[..], &["--json"]].concat());
    let rows = v["rows"].as_array().expect("rows");
    assert_eq!(rows.len(), 2, "{v}");
    assert_eq!(rows[1]["wheel"], "RUIC519I.dat");
    let c3 = rows[1]["conicity"][1]["en15302"].as_f64().expect("conicity at 3 mm");
    assert!((c3 - 0.504).abs() < 1e-3, "{c3}");
    let csv = std::fs::read_to_string(out.join("conicity_map.csv")).unwrap_or_default();
    assert!(csv.starts_with("wheel,conicity_2mm,conicity_3mm,nonlinear_critical_speed [km/h],"), "{csv}");
    assert_eq!(csv.lines().count(), 3, "{csv}");
    let text = ok(&args);
    assert!(text.contains("speed-versus-conicity map, 2 wheel profiles") && text.contains("RUIC519A.dat"), "{text}");
    assert!(text.contains(&format!("{c3:.4}")), "{text}");
    assert_layout_ok(&[&out.join("conicity_map.svg")]);
    fails_with(
        &[
            "hunting",
            "models/wheelset_worn.toml",
            "--from",
            "240km/h",
            "--to",
            "160km/h",
            "--method",
            "ramp",
            "--wheels",
            "s1002",
        ],
        "--method ramp cannot take it",
    );
    fails_with(
        &["hunting", "models/wheelset_worn.toml", "--from", "160km/h", "--to", "240km/h"],
        "the grid's highest speed",
    );
    let _ = std::fs::remove_dir_all(&out);
}

/// `rail simulate --nonlinear` of a model with profiles and no track file
/// runs on the contact tables: the whole-track run over a straight track
/// of `--length` with the `--psd` alignment.
#[test]
fn simulate_nonlinear_on_profiles_runs_the_tables() {
    let out = tmp("simulate-profiles");
    let dir = out.to_str().expect("dir");
    let text = ok(&[&PROFILE_RUN[..], &["--out", dir]].concat());
    assert!(text.contains("over track 'straight, 20 m, alignment fra6-alignment'"), "{text}");
    assert!(text.contains("contact w: profiles") && text.contains("Polach"), "{text}");
    let rms = wheelset_rms(&text);
    // The wheelset follows an FRA class 6 alignment (band RMS of a few mm
    // over 3-70 m at most): bounded, and moving.
    assert!(rms > 1e-5 && rms < 0.01, "{rms} m\n{text}");
    let _ = std::fs::remove_dir_all(&out);
}

/// The run of [`simulate_nonlinear_on_profiles_runs_the_tables`]: the
/// restrained wheelset on S1002/UIC60 (Polach's law, the model's `creep`),
/// 20 m of the FRA class 6 alignment at 100 km/h.
const PROFILE_RUN: [&str; 11] = [
    "simulate",
    "models/wheelset_s1002.toml",
    "--nonlinear",
    "--speed",
    "100km/h",
    "--length",
    "20m",
    "--psd",
    "fra6-alignment",
    "--output",
    "w.y",
];

/// The RMS of the wheelset's lateral displacement in a run's summary [m].
fn wheelset_rms(text: &str) -> f64 {
    text.lines()
        .find(|l| l.trim_start().starts_with("w.y_displacement") || l.trim_start().starts_with("w_y_displacement"))
        .and_then(|l| l.split("RMS").nth(1))
        .and_then(|r| {
            r.trim_start().split(|c: char| c == ',' || c.is_whitespace()).next().and_then(|x| x.parse::<f64>().ok())
        })
        .unwrap_or_else(|| panic!("no displacement RMS in:\n{text}"))
}

/// `--creep LAW` puts every profile wheelset on that creep law instead of
/// the model's: the restrained wheelset's run on FASTSIM names it and
/// moves differently from Polach's, though little (the wheelset follows
/// the alignment: RMS 4.2072 against 4.2060 mm measured; FASTSIM's
/// simplified theory has its own creep coefficients, so not to round-off;
/// within 5 % is asked); the shen law runs too. The option needs the
/// profile contact of a nonlinear run, and an unknown name says which laws
/// there are.
#[test]
fn creep_option_chooses_the_profile_contacts_law() {
    let out = tmp("simulate-creep");
    let dir = out.to_str().expect("dir");
    let run = |law: &str| ok(&[&PROFILE_RUN[..], &["--creep", law, "--out", dir]].concat());
    let (polach, fastsim, shen) = (run("polach"), run("FASTSIM"), run("shen"));
    assert!(polach.contains("Polach (1999)") && !polach.contains("FASTSIM"), "{polach}");
    assert!(fastsim.contains("FASTSIM (Kalker 1982)") && !fastsim.contains("Polach"), "{fastsim}");
    assert!(shen.contains("Shen-Hedrick-Elkins (1983)"), "{shen}");
    let (rp, rf) = (wheelset_rms(&polach), wheelset_rms(&fastsim));
    assert!(rp != rf && (rf - rp).abs() < 0.05 * rp, "Polach {rp} m, FASTSIM {rf} m");
    // The model's own law is Polach: the option naming it changes nothing.
    assert_eq!(rp, wheelset_rms(&ok(&[&PROFILE_RUN[..], &["--out", dir]].concat())));
    fails_with(
        &[&PROFILE_RUN[..], &["--creep", "kalker", "--out", dir]].concat(),
        "--creep kalker: creep law 'kalker': expected one of fastsim, polach, shen, linear",
    );
    let linear_run = ["simulate", "models/wheelset_s1002.toml", "--speed", "100km/h", "--length", "20m"];
    fails_with(&[&linear_run[..], &["--creep", "polach", "--out", dir]].concat(), "it needs --nonlinear");
    fails_with(
        &["simulate", "emu17", "--nonlinear", "--mu", "0.3", "--speed", "100km/h", "--creep", "polach", "--out", dir],
        "model 'emu17' has no wheelset on profiles",
    );
    fails_with(
        &[
            "hunting",
            "models/wheelset_s1002.toml",
            "--method",
            "ramp",
            "--from",
            "240km/h",
            "--to",
            "120km/h",
            "--creep",
            "polach",
            "--out",
            dir,
        ],
        "it needs --method continuation",
    );
    let _ = std::fs::remove_dir_all(&out);
}

/// `--rail-mass`, `--rail-stiffness` and `--rail-damping` make the track
/// laterally flexible under the wheel-rail laws (docs/simulation.md,
/// "Lateral track flexibility"): the restrained wheelset on S1002/UIC60
/// at 200 km/h over 100 m of the default alignment hits its right flange.
/// Past the first 10 m rigid rails give a few flange impacts, the largest
/// 379 kN and Y/Q 2.9; the beam-on-foundation rails of that section give
/// way and take them to 55 kN and 0.67. The right rail head moves out by
/// 1.6 mm at most, less than the
/// static deflection under the largest force (an impact, which the rail's
/// mass and damper share); a massless rail head moves alike. The runs say
/// which track they had; the three options go together, need the
/// wheel-rail laws and a mass >= 0.
#[test]
fn simulate_on_a_laterally_flexible_track() {
    let out = tmp("simulate-flexible-track");
    let dir = out.to_str().expect("dir");
    let base = ["simulate", "models/wheelset_s1002.toml", "--nonlinear", "--speed", "200km/h", "--length", "100m"];
    let flexible = ["--rail-mass", "58.2kg", "--rail-stiffness", "32.2MN/m", "--rail-damping", "80.5kN*s/m"];
    let run = |extra: &[&str]| json(&[&base[..], extra, &["--json", "--out", dir]].concat());
    // The largest value, and the 99.85th percentile (EN 14363's), of a
    // wheel quantity over both wheels' samples past the first 10 m.
    let past_10m = |v: &serde_json::Value, key: &str| {
        let dist: Vec<f64> = v["distance_m"].as_array().expect("distance").iter().filter_map(|x| x.as_f64()).collect();
        let from = dist.iter().position(|s| *s >= 10.0).expect("10 m");
        let mut all: Vec<f64> = v["wheels"]
            .as_array()
            .expect("wheels")
            .iter()
            .flat_map(|w| {
                w[key]
                    .as_array()
                    .expect(key)
                    .iter()
                    .skip(from)
                    .filter_map(|x| x.as_f64())
                    .map(f64::abs)
                    .collect::<Vec<_>>()
            })
            .collect();
        all.sort_by(f64::total_cmp);
        all
    };
    let largest = |v: &serde_json::Value, key: &str| past_10m(v, key).last().copied().unwrap_or(0.0);
    let p9985 = |v: &serde_json::Value, key: &str| {
        let all = past_10m(v, key);
        all[(0.9985 * all.len() as f64) as usize]
    };
    let (rigid, soft) = (run(&[]), run(&flexible));
    assert_eq!(rigid["track_support"], "rigid rails");
    assert!(soft["track_support"]
        .as_str()
        .is_some_and(|s| s.contains("laterally flexible") && s.contains("32.20 MN/m")));
    // Measured (25 Dec, the run started on its rails, the held wheelset's
    // roll from each wheel's own shift and its rate relative to the rails):
    // on rigid rails three flange impacts of the quasi-static normal problem
    // past 10 m, largest Y 379 kN, three samples above 100 kN and three with
    // Y/Q above 1 (largest 2.9); on the flexible track largest Y 55 kN and
    // Y/Q 0.67, none above 100 kN or 1. (With the roll rate from dy/dt
    // alone, which leaves out the rails' v a', rigid rails had six impacts
    // and the flexible track 79 kN.) The impacts are single samples, a few
    // of 3,242, so the test counts them rather than taking percentiles.
    let count = |v: &serde_json::Value, key: &str, above: f64| past_10m(v, key).iter().filter(|x| **x > above).count();
    let (y0, y1) = (largest(&rigid, "y_n"), largest(&soft, "y_n"));
    assert!(y0 > 200e3 && y1 < 0.3 * y0, "largest Y: rigid {y0} N, flexible {y1} N");
    assert!(count(&rigid, "y_n", 100e3) >= 2 && count(&soft, "y_n", 100e3) == 0, "samples above 100 kN");
    let (q0, q1) = (largest(&rigid, "y_over_q"), largest(&soft, "y_over_q"));
    assert!(q0 > 1.5 && q1 < 1.0, "largest Y/Q: rigid {q0}, flexible {q1}");
    assert!(count(&rigid, "y_over_q", 1.0) >= 2 && count(&soft, "y_over_q", 1.0) == 0, "samples above Y/Q 1");
    // The run starts on its rails: the wheelset at the alignment's first
    // value (-6.68 mm for this seed; the run started from y = 0 struck the
    // flange with about 200 kN at t = 0) and moving with the rails, so the
    // first sample's forces are small (measured 0.3 and 0.6 kN).
    let first_y = rigid["channels"].as_array().and_then(|c| c.iter().find(|c| c["channel"] == "w.y_displacement"));
    let y_start = first_y.and_then(|c| c["values"][0].as_f64()).expect("w.y_displacement");
    let record = std::fs::read_to_string(out.join("track_record.csv")).expect("track record");
    let a0: f64 = record
        .lines()
        .find(|l| l.starts_with("0e0,"))
        .and_then(|l| l.split(',').nth(1))
        .and_then(|x| x.parse().ok())
        .expect("the alignment at 0 m");
    assert!(a0.abs() > 1e-3 && (y_start - a0).abs() < 1e-12, "start {y_start} m, alignment {a0} m");
    for w in rigid["wheels"].as_array().expect("wheels") {
        let y = w["y_n"][0].as_f64().expect("Y");
        assert!(y.abs() < 5e3, "first sample's Y {y} N");
    }
    // ... moving with them: lateral rate v a' and yaw rate v a'' at t = 0,
    // against the record's differences (one period, periodic; samples 55.6
    // mm apart): a' over the first sample, a'' at half a sample (the start
    // takes it over the first sample) as the mean of the central second
    // differences at 0 and 1 sample. Measured: 0.5 % and 1 %.
    let start = json(&[
        "simulate",
        "models/wheelset_s1002.toml",
        "--nonlinear",
        "--speed",
        "200km/h",
        "--length",
        "20m",
        "--output",
        "w.y",
        "--output",
        "w.yaw",
        "--json",
        "--out",
        dir,
    ]);
    let first = |name: &str| {
        start["channels"]
            .as_array()
            .and_then(|c| c.iter().find(|c| c["channel"] == name))
            .and_then(|c| c["values"][0].as_f64())
            .unwrap_or_else(|| panic!("{name}"))
    };
    let record = std::fs::read_to_string(out.join("track_record.csv")).expect("track record");
    let a: Vec<f64> = record
        .lines()
        .filter(|l| l.starts_with(|c: char| c.is_ascii_digit()))
        .filter_map(|l| l.split(',').nth(1).and_then(|x| x.parse().ok()))
        .collect();
    let (v, ds) = (200.0 / 3.6, 200.0 / 3.6 / 1000.0);
    let last = a[a.len() - 1];
    let slope = (a[1] - a[0]) / ds;
    let curvature = 0.5 * ((a[1] - 2.0 * a[0] + last) + (a[2] - 2.0 * a[1] + a[0])) / (ds * ds);
    let (dy, dpsi) = (first("w.y_velocity"), first("w.yaw_velocity"));
    assert!((dy / (v * slope) - 1.0).abs() < 0.02, "y' {dy} m/s, v a' {} m/s", v * slope);
    assert!((dpsi / (v * curvature) - 1.0).abs() < 0.05, "psi' {dpsi} rad/s, v a'' {} rad/s", v * curvature);
    // The right rail head gives way outwards (+y) under the flange, by
    // more than a millimetre but less than the static deflection of the
    // largest force (an impact: the rail's mass and damper carry part of
    // it); rigid rails have no deflection history.
    let right = soft["wheels"].as_array().and_then(|w| w.iter().find(|w| w["side"] == "right")).expect("right wheel");
    let d: Vec<f64> =
        right["rail_deflection_m"].as_array().expect("deflection").iter().filter_map(|x| x.as_f64()).collect();
    let d_max = d.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    assert!(d_max > 1e-3 && d_max < y1 / 32.2e6, "right rail deflection {d_max} m, largest Y {y1} N");
    assert!(rigid["wheels"][0]["rail_deflection_m"].as_array().is_some_and(|a| a.is_empty()));
    let text = ok(&[&base[..], &flexible, &["--out", dir]].concat());
    assert!(text.contains("track support: laterally flexible track, per rail head m_r = 58.2 kg"), "{text}");
    assert!(text.contains("largest rail deflection: "), "{text}");
    // A massless rail head (`--rail-mass 0kg`, first order): the same
    // deflection within 10 % (the rail's mode is far above the cycle's
    // 7 Hz), and the guiding force's 99.85th percentile within 10 %
    // (measured: 1.557 against 1.551 mm, 50.46 against 50.19 kN; the
    // largest values 53.5 against 54.8 kN).
    let light: Vec<&str> = flexible.iter().map(|a| if *a == "58.2kg" { "0kg" } else { a }).collect();
    let none = run(&light);
    let right0 = none["wheels"].as_array().and_then(|w| w.iter().find(|w| w["side"] == "right")).expect("right");
    let d0 = right0["rail_deflection_m"]
        .as_array()
        .expect("deflection")
        .iter()
        .filter_map(|x| x.as_f64())
        .fold(f64::NEG_INFINITY, f64::max);
    assert!((d0 / d_max - 1.0).abs() < 0.1, "massless {d0} m, with mass {d_max} m");
    let (p0, p1) = (p9985(&none, "y_n"), p9985(&soft, "y_n"));
    assert!((p0 / p1 - 1.0).abs() < 0.1, "99.85 % of Y: massless {p0} N, with mass {p1} N");
    fails_with(&[&base[..], &["--rail-mass", "58.2kg", "--out", dir]].concat(), "together");
    fails_with(
        &[&base[..], &["--rail-mass=-1kg", "--rail-stiffness", "32.2MN/m", "--rail-damping", "80kN*s/m"]].concat(),
        "expected a mass >= 0",
    );
    fails_with(
        &["simulate", "models/emu17.toml", "--speed", "100km/h", "--length", "100m", "--out", dir]
            .iter()
            .chain(&flexible)
            .copied()
            .collect::<Vec<_>>(),
        "need the wheelsets' wheel-rail laws",
    );
    fails_with(
        &["hunting", "models/emu17.toml", "--method", "ramp", "--from", "200km/h", "--to", "100km/h", "--mu", "0.3"]
            .iter()
            .chain(&flexible)
            .copied()
            .collect::<Vec<_>>(),
        "need --method continuation",
    );
    let _ = std::fs::remove_dir_all(&out);
}

/// `models/emu17_lv_s1002.toml`: the 31-dof coach on S1002/UIC60 whose
/// wheelsets have their own bounce and roll DOFs, so the nonlinear run takes
/// each contact's normal force from the wheelset's states (Hertz, the
/// contact table's approaches) instead of the quasi-static normal problem
/// (analysis/wheelrail/profile.rs; the static equivalence of the two is the
/// suite's `profiles::a_wheelset_with_its_own_vertical_and_roll_dofs...`).
/// Over 30 m at 100 km/h (measured, 25 Dec): every wheel's mean Q is W/2 =
/// 63.74 kN within 0.7 % (the DOFs' equations are about the static
/// equilibrium: were the rails' reaction of W missing the wheelsets would
/// fall through their rails, with a sign wrong they would diverge), the
/// first sample carries W/2 (the run starts at that equilibrium), and Q
/// rings about it with a standard deviation of 14-17 kN: the Hertz bounce
/// and roll modes of a wheelset on a vertically rigid track have only the
/// primary dampers (docs/simulation.md, "A wheelset with vertical and roll
/// DOFs"), and the run says so.
#[test]
fn simulate_wheelsets_standing_on_their_hertz_contacts() {
    let out = tmp("simulate-hertz-standing");
    let dir = out.to_str().expect("dir");
    // The 30 m run at 100 km/h with `extra` options.
    let standing = |extra: &[&str]| {
        let base = ["simulate", "models/emu17_lv_s1002.toml", "--nonlinear", "--speed", "100km/h", "--length", "30m"];
        json(&[&base[..], extra, &["--json", "--out", dir]].concat())
    };
    let v = standing(&[]);
    let half = 0.5 * 13000.0 * 9.80665;
    let wheels = v["wheels"].as_array().expect("wheels");
    assert_eq!(wheels.len(), 8);
    // A wheel's name, its Q history and that history's mean and standard deviation.
    let q_stats = |w: &serde_json::Value| {
        let q: Vec<f64> = w["q_n"].as_array().expect("Q").iter().filter_map(|x| x.as_f64()).collect();
        let mean = q.iter().sum::<f64>() / q.len() as f64;
        let sd = (q.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / q.len() as f64).sqrt();
        (format!("{} {}", w["wheelset"], w["side"]), q, mean, sd)
    };
    for w in wheels {
        let (name, q, mean, sd) = q_stats(w);
        assert!((mean / half - 1.0).abs() < 0.015, "{name}: mean Q {mean} N");
        assert!((q[0] / half - 1.0).abs() < 0.005, "{name}: first Q {} N", q[0]);
        assert!(sd > 0.05 * half && sd < 0.5 * half, "{name}: Q's standard deviation {sd} N");
        assert!(w["rail_vertical_deflection_m"].as_array().is_some_and(|a| a.is_empty()), "{name}: rigid track");
    }
    let warnings = v["warnings"].as_array().expect("warnings");
    assert!(
        warnings.iter().any(|w| w.as_str().is_some_and(|s| s.contains("w1, w2, w3, w4 stand on their Hertz contacts"))),
        "{warnings:?}"
    );
    // On a vertically flexible track (docs/simulation.md, "Vertical track
    // flexibility": 64.2 MN/m and 202 kN s/m per wheel) the ringing is gone:
    // measured Q standard deviations 3.0-5.1 kN, no lifted sample, the
    // means still W/2; no warning of ringing.
    // The 30 m run on the derived vertical track, with `extra` options.
    let on_vertical_track = |extra: &[&str]| {
        standing(
            &[&["--rail-vertical-stiffness", "64.2MN/m", "--rail-vertical-damping", "202kN*s/m"][..], extra].concat(),
        )
    };
    let flexible = on_vertical_track(&[]);
    assert!(flexible["track_support"]
        .as_str()
        .is_some_and(|s| s.contains("vertically flexible track, per wheel k_v = 64.2 MN/m")));
    for w in flexible["wheels"].as_array().expect("wheels") {
        let (name, q, mean, sd) = q_stats(w);
        assert!((mean / half - 1.0).abs() < 0.015, "{name}: mean Q {mean} N");
        assert!(sd < 0.12 * half, "{name}: Q's standard deviation {sd} N");
        assert_eq!(w["lifted"], 0, "{name}");
        // The rail's deflection history is the state of `c_v z' + k_v z =
        // Q - W/2`: over each 1 ms sample interval, `c_v dz` against the
        // trapezoid of `Q - W/2 - k_v z`. The median residual, relative to
        // the trapezoid of `|Q - W/2|`, measured 0.0024-0.0036 (the
        // intervals' Hertz impacts between samples, missed by the samples
        // of Q); the other wheel's rail, or the sign reversed, gives 2.0.
        let z: Vec<f64> =
            w["rail_vertical_deflection_m"].as_array().expect("z").iter().filter_map(|x| x.as_f64()).collect();
        assert_eq!(z.len(), q.len(), "{name}");
        let dt = flexible["step_s"].as_f64().expect("step");
        let (k_v, c_v) = (64.2e6, 202e3);
        let mut relative: Vec<f64> = (1..z.len())
            .map(|k| {
                let unbalanced = |i: usize| q[i] - half - k_v * z[i];
                let step = c_v * (z[k] - z[k - 1]) - 0.5 * dt * (unbalanced(k) + unbalanced(k - 1));
                step.abs() / (0.5 * dt * ((q[k] - half).abs() + (q[k - 1] - half).abs()))
            })
            .collect();
        relative.sort_by(f64::total_cmp);
        let median = relative[relative.len() / 2];
        assert!(median < 0.02, "{name}: median residual {median} of c_v z' + k_v z = Q - W/2");
        // A few kN of Q over 64 MN/m: tens of micrometres.
        let largest = z.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        assert!(largest > 1e-6 && largest < 5e-4, "{name}: largest |z| {largest} m");
    }
    let csv = std::fs::read_to_string(out.join("whole_track.csv")).expect("csv");
    let header = csv.lines().next().expect("header");
    assert!(header.contains("w1_left_rail_z") && header.contains("w4_right_rail_z"), "{header}");
    // With the rail's mass (83.6 kg, docs/simulation.md "Vertical track
    // flexibility"): the wheel loads still average W/2 (the static balance
    // holds with the mass), and the rail mass under the Hertz contact rings
    // at the flange impacts: measured Q standard deviations 4.2-8.3 kN
    // against 3.0-5.1 kN massless, the same to 0.01 kN at rtol 1e-6.
    let massive = on_vertical_track(&["--rail-vertical-mass", "83.6kg", "--no-csv"]);
    assert!(massive["track_support"].as_str().is_some_and(|s| s.contains("m_v = 83.6 kg, k_v = 64.2 MN/m")));
    let mut largest_sd = 0.0f64;
    for w in massive["wheels"].as_array().expect("wheels") {
        let (name, q, mean, sd) = q_stats(w);
        assert!((mean / half - 1.0).abs() < 0.015, "{name}: mean Q {mean} N");
        assert!(w["rail_vertical_deflection_m"].as_array().is_some_and(|a| a.len() == q.len()), "{name}");
        largest_sd = largest_sd.max(sd);
    }
    assert!(largest_sd > 6e3 && largest_sd < 0.2 * half, "largest standard deviation of Q {largest_sd} N");
    let warnings = flexible["warnings"].as_array().expect("warnings");
    assert!(!warnings.iter().any(|w| w.as_str().is_some_and(|s| s.contains("stand on their Hertz"))), "{warnings:?}");
    // The options go together, need wheelsets standing on their Hertz
    // contacts and a whole-track nonlinear run.
    let dir = out.to_str().expect("dir");
    let vertical = ["--rail-vertical-stiffness", "64.2MN/m", "--rail-vertical-damping", "202kN*s/m"];
    let base = ["--nonlinear", "--speed", "100km/h", "--length", "10m", "--out", dir];
    fails_with(
        &[&["simulate", "models/emu17_s1002.toml"][..], &base, &vertical].concat(),
        "needs wheelsets that stand on their Hertz contacts",
    );
    fails_with(
        &[&["simulate", "models/emu17_lv_s1002.toml"][..], &base, &vertical[..2]].concat(),
        "give both or neither",
    );
    fails_with(
        &[&["simulate", "models/emu17_lv_s1002.toml"][..], &base, &["--rail-vertical-mass", "83.6kg"]].concat(),
        "needs the vertical track's stiffness and damping",
    );
    fails_with(
        &[&["simulate", "models/emu17_lv_s1002.toml"][..], &base, &vertical, &["--rail-vertical-mass=-1kg"]].concat(),
        "expected a finite mass >= 0",
    );
    fails_with(
        &[
            &["hunting", "models/emu17_lv_s1002.toml", "--method", "ramp", "--from", "200km/h", "--to", "100km/h"][..],
            &vertical,
        ]
        .concat(),
        "need --method continuation",
    );
    // The continuation runs on it (a short one: 1 s per speed): the lead
    // wheelset's flange cycle at 200 km/h (6.27 mm over 6 s per speed on
    // the vertically rigid track, 6.26 mm on this one; docs/simulation.md,
    // "Vertical track flexibility"), the track named in the result.
    let hunting = json(
        &[
            &[
                "hunting",
                "models/emu17_lv_s1002.toml",
                "--method",
                "continuation",
                "--from",
                "200km/h",
                "--to",
                "150km/h",
                "--step",
                "50km/h",
                "--duration",
                "1",
                "--window",
                "0.25",
                "--refine",
                "0km/h",
                "--json",
                "--out",
                dir,
            ][..],
            &vertical,
        ]
        .concat(),
    );
    assert!(hunting["track_support"].as_str().is_some_and(|s| s.contains("vertically flexible track")), "{hunting}");
    let lead = hunting["down"][0]["amplitude_m"][0].as_f64().expect("amplitude");
    assert!((5.5e-3..7e-3).contains(&lead), "lead wheelset's amplitude at 200 km/h: {lead} m");
}
