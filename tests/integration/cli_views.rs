//! One result, many views (issue 20): for every command with arrays, the
//! CLI's `--json` and its `--npz` file hold the same keys and the same
//! values, because both render one `rail_core::jobs` result (the JSON
//! through serde_json, the arrays through `rail_core::export::tree`). The
//! JSON is mapped to arrays by the same documented rules (a list of
//! objects is a struct of arrays, `outer__inner` names, `null` is NaN,
//! complex numbers are `[re, im]` pairs) and compared bit for bit with the
//! file read back by a reader written here from the NPY/ZIP format.
//! Also: the bounded stability output, and the non-finite result that
//! the construction check now refuses.

use crate::util::*;
use rail_core::export::{to_arrays, Data};
use std::collections::BTreeMap;

/// One array read from an `.npz`: shape and values.
#[derive(Debug)]
struct Npy {
    shape: Vec<usize>,
    data: Data,
}

fn u16_at(b: &[u8], i: usize) -> usize {
    u16::from_le_bytes([b[i], b[i + 1]]) as usize
}

fn u32_at(b: &[u8], i: usize) -> usize {
    u32::from_le_bytes([b[i], b[i + 1], b[i + 2], b[i + 3]]) as usize
}

/// The arrays of an uncompressed `.npz` (numpy.savez's layout: ZIP local
/// headers, stored members, NPY 1.0 each).
fn read_npz(path: &std::path::Path) -> BTreeMap<String, Npy> {
    let b = std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut out = BTreeMap::new();
    let mut i = 0;
    while i + 30 <= b.len() && u32_at(&b, i) == 0x0403_4b50 {
        let size = u32_at(&b, i + 18);
        let (nlen, xlen) = (u16_at(&b, i + 26), u16_at(&b, i + 28));
        let name = std::str::from_utf8(&b[i + 30..i + 30 + nlen]).expect("name").trim_end_matches(".npy").to_string();
        let data = &b[i + 30 + nlen + xlen..i + 30 + nlen + xlen + size];
        assert_eq!(&data[..8], b"\x93NUMPY\x01\x00", "{name}: NPY 1.0");
        let hlen = u16_at(data, 8);
        let header = std::str::from_utf8(&data[10..10 + hlen]).expect("header");
        let descr = header.split("'descr': '").nth(1).and_then(|x| x.split('\'').next()).expect("descr");
        let shape_text = header.split("'shape': (").nth(1).and_then(|x| x.split(')').next()).expect("shape");
        let shape: Vec<usize> = shape_text.split(',').filter_map(|x| x.trim().parse().ok()).collect();
        let body = &data[10 + hlen..];
        let f64s = |k: usize| f64::from_le_bytes(body[8 * k..8 * k + 8].try_into().expect("8 bytes"));
        let n: usize = shape.iter().product();
        let data = match descr {
            "<f8" => Data::Real((0..n).map(f64s).collect()),
            "<c16" => {
                Data::Complex((0..n).map(|k| num_complex::Complex64::new(f64s(2 * k), f64s(2 * k + 1))).collect())
            }
            u if u.starts_with("<U") => {
                let w: usize = u[2..].parse().expect("width");
                Data::Text(
                    (0..n)
                        .map(|k| {
                            (0..w)
                                .filter_map(|c| char::from_u32(u32_at(body, 4 * (k * w + c)) as u32))
                                .filter(|c| *c != '\0')
                                .collect()
                        })
                        .collect(),
                )
            }
            other => panic!("{name}: dtype {other}"),
        };
        out.insert(name, Npy { shape, data });
        i += 30 + nlen + xlen + size;
    }
    assert!(!out.is_empty(), "{}: no array", path.display());
    out
}

/// Equal to the last bits: serde_json prints the shortest round-trip form,
/// and its default parser (this test's reader; without the `float_roundtrip`
/// feature) may miss the correctly rounded double by a few ulps (2 seen);
/// 4 ulps, about 1e-15 relative, allowed here. Python's json and numpy read
/// the text back exactly, and python/tests compares bit for bit.
fn same_f64(a: f64, b: f64) -> bool {
    a.to_bits() == b.to_bits()
        || (a.is_nan() && b.is_nan())
        || (a.is_finite() && b.is_finite() && a.signum() == b.signum() && a.to_bits().abs_diff(b.to_bits()) <= 4)
}

/// `rail ARGS --json --npz FILE`: the two views hold the same arrays.
fn json_equals_npz(name: &str, args: &[&str]) -> serde_json::Value {
    let dir = tmp(&format!("views-{name}"));
    let npz = dir.join("r.npz");
    let mut all: Vec<&str> = args.to_vec();
    let (out, npz_s) = (dir.to_str().expect("utf-8"), npz.to_str().expect("utf-8"));
    all.extend(["--json", "--npz", npz_s]);
    if ["stability", "simulate", "contact", "hunting", "analyze"].contains(&args[0]) {
        all.extend(["--out", out]);
    }
    if ["frf", "track", "study"].contains(&args[0]) {
        let plot = dir.join("p.svg");
        let plot: &'static str = Box::leak(plot.to_str().expect("utf-8").to_string().into_boxed_str());
        all.extend(["--plot", plot]);
    }
    let j = json(&all);
    let from_json = to_arrays(&j).expect("the JSON maps to arrays");
    let file = read_npz(&npz);
    let names: Vec<&str> = from_json.arrays.iter().map(|a| a.name.as_str()).collect();
    let mut want: Vec<&str> = names.clone();
    want.sort_unstable();
    let got: Vec<&str> = file.keys().map(String::as_str).collect();
    assert_eq!(got, want, "{name}: the npz variables are the JSON's keys");
    for a in &from_json.arrays {
        let f = &file[&a.name];
        match (&f.data, &a.data) {
            (Data::Real(x), Data::Real(y)) => {
                assert_eq!(f.shape, a.shape, "{name}: {}", a.name);
                let bad = x.iter().zip(y).find(|(p, q)| !same_f64(**p, **q));
                assert!(bad.is_none(), "{name}: {} differs: {bad:?}", a.name);
            }
            // JSON holds a complex number as [re, im]: one more dimension of 2.
            (Data::Complex(x), Data::Real(y)) => {
                assert_eq!([f.shape.clone(), vec![2]].concat(), a.shape, "{name}: {}", a.name);
                let pairs = x.iter().flat_map(|z| [z.re, z.im]);
                assert!(pairs.zip(y).all(|(p, q)| same_f64(p, *q)), "{name}: {} differs", a.name);
            }
            (Data::Text(x), Data::Text(y)) => assert_eq!((x, &f.shape), (y, &a.shape), "{name}: {}", a.name),
            // An empty list: no element tells its type.
            (_, Data::Real(y)) if y.is_empty() && f.data.is_empty() => {}
            (x, y) => panic!("{name}: {}: kinds differ: {x:?} vs {y:?}", a.name),
        }
    }
    j
}

#[test]
fn json_and_npz_agree_for_every_command() {
    json_equals_npz("modes", &["modes", "emu17"]);
    json_equals_npz("matrices", &["matrices", "emu17", "--speed", "100km/h"]);
    json_equals_npz("damped", &["damped", "emu17", "--speed", "120km/h"]);
    let s =
        json_equals_npz("stability", &["stability", "emu17", "--speeds", "60:160:20km/h", "--shapes-at", "100km/h"]);
    assert_eq!(s["shapes_at"][0]["modes"][0]["shape"].as_array().map(|a| a.len()), Some(17));
    json_equals_npz("statespace", &["statespace", "emu17", "--speed", "80km/h", "--outputs", "c.y;acc(c.y)"]);
    json_equals_npz("response", &["response", "emu17", "--speed", "80km/h", "--points", "200"]);
    json_equals_npz("sweep", &["sweep", "emu17", "--speeds", "40:120:40km/h", "--points", "200"]);
    json_equals_npz("sensitivity", &["sensitivity", "emu17"]);
    json_equals_npz(
        "sensitivity_v",
        &["sensitivity", "wheelset_restrained.toml", "--of", "critical-speed", "--speeds", "100:400:50km/h"].map(|a| {
            if a.ends_with(".toml") {
                "models/wheelset_restrained.toml"
            } else {
                a
            }
        }),
    );
    json_equals_npz("frf", &["frf", "emu17", "--speed", "80km/h", "--input", "w1.u", "--points", "50"]);
    json_equals_npz("track", &["track", "fra5-alignment"]);
    json_equals_npz("study", &["study", "emu17", "--of", "modes", "--vary", "k_px=2e5,2e6"]);
    json_equals_npz("simulate", &["simulate", "emu17", "--speed", "80km/h", "--length", "100m"]);
    json_equals_npz("contact", &["contact", "s1002", "uic60", "--points", "201"]);
    json_equals_npz(
        "hunting",
        &[
            "hunting",
            "models/wheelset_restrained.toml",
            "--from",
            "400km/h",
            "--to",
            "330km/h",
            "--ramp-rate",
            "35km/h",
            "--mu",
            "0.3",
            "--flange-clearance",
            "0.008",
            "--flange-stiffness",
            "1e7",
        ],
    );
    json_equals_npz(
        "analyze",
        &["analyze", "emu17", "--speeds", "40:80:40km/h", "--points", "100", "--speed", "40km/h"],
    );
}

/// The defect of the fuzz run: `--speeds=1e-300:1e-299:1e-300m/s`
/// on the free wheelset made the per-speed mode shapes NaN, written as
/// `null` with exit 0. The default JSON now holds no shapes but the
/// onsets' (finite here: the tracked eigenvalues), and where shapes are
/// asked for at such a speed the result's construction check refuses
/// them: exit 1, the place of the first non-finite number named, nothing
/// on stdout.
#[test]
fn a_non_finite_result_is_refused_not_written() {
    let args = ["stability", "models/wheelset_free.toml", "--speeds=1e-300:1e-299:1e-300m/s", "--out"];
    let dir = tmp("nonfinite");
    let out = dir.to_str().expect("utf-8");
    let v = json(&[&args[..], &[out, "--json"]].concat());
    assert_eq!(v["tracks"]["eigenvalue"].as_array().map(|a| a.len()), Some(10));
    let o = rail(&[&args[..], &[out, "--json", "--shapes-at", "1e-300m/s"]].concat());
    let (so, se) = text(&o);
    assert_eq!(o.status.code(), Some(1), "{so}{se}");
    assert!(so.is_empty() && se.contains("shapes_at[0].modes[") && se.contains("is not finite"), "{se}");
    let lines = dir.join("all.jsonl");
    fails_with(&[&args[..], &[out, "--all-shapes", lines.to_str().expect("utf-8")]].concat(), "is not finite");
}

/// `rail stability --json` of every cheap shipped model on the default
/// grid stays under 1 MB (docs/stability.md lists the sizes of all of
/// them, the trains measured); every shape at every speed only with
/// `--all-shapes`, one JSON line per speed.
#[test]
fn stability_json_is_bounded() {
    let dir = tmp("bounded");
    let out = dir.to_str().expect("utf-8");
    for m in ["emu17", "emu17_paper", "models/bogie.toml", "models/wheelset.toml", "models/wagon2.toml"] {
        let so = ok(&["stability", m, "--json", "--out", out]);
        assert!(so.len() < 1_000_000, "{m}: {} bytes", so.len());
        parse_json(&so);
    }
    let lines = dir.join("shapes.jsonl");
    ok(&[
        "stability",
        "models/wheelset.toml",
        "--speeds",
        "50:200:50km/h",
        "--out",
        out,
        "--all-shapes",
        lines.to_str().expect("utf-8"),
    ]);
    let text = std::fs::read_to_string(&lines).expect("shapes written");
    assert_eq!(text.lines().count(), 4, "one line per grid speed");
    for l in text.lines() {
        let v = parse_json(l);
        assert!(v["modes"][0]["shape"].as_array().is_some_and(|a| !a.is_empty()), "{l}");
    }
}

/// Issue 20, item 6: with a mixed-radix FFT the synthesized period is the
/// length asked for. At 1456.4 m (80 km/h, 1 kHz) the radix-2 transform
/// made a 2912.7 m period of which the run used half, and the car RMS
/// came out 9 % below the spectral value; at 1456 m it was within 2e-4.
/// Both lengths now give a full period and agree with `rail response`
/// (the same band 0.1-50 Hz) within 2e-3: the harmonics' spacing 1/1456 m
/// against the coach's lightly damped car modes, as at 1456 m before.
#[test]
fn synthesized_period_equals_the_requested_length() {
    let dir = tmp("period");
    let spectral = json(&["response", "emu17", "--speed", "80km/h", "--json"]);
    let want = spectral["rms_displacement"].as_f64().expect("rms");
    for length in ["1456m", "1456.4m"] {
        let v = json(&[
            "simulate",
            "emu17",
            "--speed",
            "80km/h",
            "--length",
            length,
            "--out",
            dir.to_str().expect("utf-8"),
            "--no-csv",
            "--json",
        ]);
        let period = v["record_period_m"].as_f64().expect("period");
        let asked: f64 = length.trim_end_matches('m').parse().expect("length");
        assert!(period >= asked && period < asked + 0.03, "{length}: period {period} m");
        let rms = v["channels"][0]["rms"].as_f64().expect("rms");
        assert!((rms / want - 1.0).abs() < 2e-3, "{length}: time RMS {rms} vs spectral {want}");
    }
}
