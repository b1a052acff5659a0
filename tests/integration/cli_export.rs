//! `--npz`/`--mat`, `rail statespace` and `rail study` through the real
//! binary: files written, JSON shapes, and clear errors for bad input.

use crate::util::*;

fn tmp(name: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("rail-cli-export-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    dir.join(name)
}

#[test]
fn matrices_writes_npz_and_mat() {
    let (npz, mat) = (tmp("m.npz"), tmp("m.mat"));
    let (n, m) = (npz.to_str().expect("utf-8"), mat.to_str().expect("utf-8"));
    ok(&["matrices", "emu17", "--speed", "100km/h", "--npz", n, "--mat", m]);
    let z = std::fs::read(&npz).expect("npz written");
    assert_eq!(&z[..4], b"PK\x03\x04", "a ZIP archive");
    let needle = b"K_suspension.npy";
    assert!(z.windows(needle.len()).any(|w| w == needle));
    let b = std::fs::read(&mat).expect("mat written");
    assert!(b.starts_with(b"MATLAB 5.0 MAT-file") && &b[126..128] == b"IM");
}

#[test]
fn statespace_json_has_the_documented_sizes() {
    let v =
        parse_json(&ok(&["statespace", "emu17", "--speed", "100km/h", "--outputs", "c.y;acc(c.y@7,0,-1.2)", "--json"]));
    let rows = |k: &str| v[k].as_array().map(|a| a.len()).unwrap_or(0);
    let cols = |k: &str| v[k][0].as_array().map(|a| a.len()).unwrap_or(0);
    assert_eq!((rows("A"), cols("A")), (34, 34));
    assert_eq!((rows("B"), cols("B")), (34, 4));
    assert_eq!((rows("C"), cols("C"), rows("D_rate")), (2, 34, 2));
    assert_eq!(v["states"][17], "c.y'");
    // x = [q; q']: the top right block of A is the identity.
    assert_eq!(v["A"][0][17], 1.0);
    assert_eq!(v["A"][0][18], 0.0);
    fails_with(&["statespace", "emu17", "--speed", "100km/h", "--outputs", "acc(c.y"], "closing ')'");
    fails_with(&["statespace", "emu17", "--speed", "100km/h", "--outputs", "c.q"], "no such DOF");
}

#[test]
fn study_of_modes_is_a_tidy_table() {
    let csv = ok(&[
        "study",
        "emu17",
        "--of",
        "modes",
        "--vary",
        "k_px=2e5:2e6:3",
        "--plot",
        tmp("s.svg").to_str().expect("utf-8"),
    ]);
    assert_layout_ok(&[&tmp("s.svg")]);
    let lines: Vec<&str> = csv.lines().collect();
    assert!(lines[0].starts_with("k_px,f1_hz,f2_hz,") && lines[0].ends_with(",note"), "{}", lines[0]);
    assert_eq!(lines.len(), 4, "header and three variants:\n{csv}");
    assert!(lines[1].starts_with("2e5,"), "{}", lines[1]);
    fails_with(&["study", "emu17", "--vary", "k_pz=1:2:3"], "no parameter 'k_pz'");
    fails_with(&["study", "emu17", "--vary", "k_px=1:2"], "LO:HI:N");
    fails_with(&["study", "emu17", "--of", "rms", "--vary", "k_px=1e6,2e6"], "needs --speed");
}
