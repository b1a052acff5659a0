//! The crossing refinement by Newton's method on the crossing mode and the
//! critical speed at the cost of the crossing (issue 21, docs/stability.md
//! section 2): the critical speeds of every shipped model and train equal
//! the ones the bisection by decompositions gave before the change, and the
//! fast path (`critical_speed`) equals the root locus to the bit.
//!
//! The pinned speeds are `rail stability MODEL --json` (`critical_speed_m_s`)
//! of the release build of commit 1bc3733, before this change (grid
//! 20:400:5 km/h unless stated, tolerance 0.001 km/h). Each was the midpoint
//! of a final bracket of width at most the tolerance holding the crossing,
//! and so is the new one: two such midpoints differ by at most the
//! tolerance, which is the check.

use nalgebra::DMatrix;
use num_complex::Complex64;
use rail_core::assemble::Assembler;
use rail_core::damped;
use rail_core::model::Model;
use rail_core::stability::*;
use std::path::PathBuf;

fn load(name: &str, sets: &[(&str, f64)]) -> (Assembler, Vec<f64>) {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../models").join(format!("{name}.toml"));
    let model = Model::from_path(&path).unwrap_or_else(|e| panic!("{e}"));
    let asm = Assembler::new(model).unwrap_or_else(|e| panic!("{e}"));
    let sets: Vec<(String, f64)> = sets.iter().map(|(k, v)| (k.to_string(), *v)).collect();
    let p = asm.parameters(&sets).unwrap_or_else(|e| panic!("{e}"));
    (asm, p)
}

fn kmh_grid(lo: f64, hi: f64, step: f64) -> Vec<f64> {
    let n = ((hi - lo) / step).round() as usize;
    (0..=n).map(|i| (lo + step * i as f64) / 3.6).collect()
}

const TOL: f64 = DEFAULT_SPEED_TOLERANCE;

/// `critical_speed` and `root_locus` on the same grid: the same verdict,
/// critical speed and hunting frequency, to the bit.
fn same_as_root_locus(asm: &Assembler, p: &[f64], grid: &[f64]) -> CriticalSpeed {
    let crit = StabilityCriterion::default();
    let fast = critical_speed(asm, p, grid, &crit).expect("critical speed");
    let full = root_locus(asm, p, grid, &crit, &mut |_, _| {}).expect("root locus");
    assert_eq!(fast.verdict, full.verdict, "{}", asm.model.name);
    assert_eq!(fast.hunting_frequency_hz(), full.hunting.as_ref().map(|h| h.frequency_hz), "{}", asm.model.name);
    fast
}

/// Every shipped model but the eight-coach train (below), default grid:
/// the critical speed within the tolerance of the pinned one, the bracket
/// narrowed by following the crossing mode (no fallback), and the root
/// locus on a coarser grid (20 km/h steps, so that the 68-state train stays
/// cheap) equal to the fast path on that grid.
#[test]
fn critical_speeds_equal_the_pinned_ones() {
    let pinned: [(&str, Option<f64>); 9] = [
        ("bogie", Some(66.64215618023832)),
        ("bogie_rigid", Some(6.499842270703793)),
        ("emu17", Some(29.30005838246406)),
        ("emu17_paper", Some(19.709514514490735)),
        ("emu17_x2", Some(30.102237576795392)),
        ("wagon2", Some(26.803045531404432)),
        ("wheelset", Some(94.83576737869318)),
        // Unstable from the lowest grid speed (20 km/h): no onset.
        ("wheelset_free", None),
        ("wheelset_restrained", Some(94.89679491143231)),
    ];
    let crit = StabilityCriterion::default();
    for (name, want) in pinned {
        let (asm, p) = load(name, &[]);
        let got = critical_speed(&asm, &p, &kmh_grid(20.0, 400.0, 5.0), &crit).expect("critical speed");
        match want {
            Some(w) => {
                let v = got.speed().unwrap_or_else(|| panic!("{name}: {:?}", got.verdict));
                assert!((v - w).abs() <= TOL, "{name}: {v} m/s against the pinned {w} m/s");
                assert!(
                    matches!(got.narrowing, Some(Narrowing::Tracked { .. })),
                    "{name}: fell back: {:?}",
                    got.narrowing
                );
            }
            None => assert_eq!(got.verdict, Verdict::UnstableFrom(20.0 / 3.6), "{name}"),
        }
        same_as_root_locus(&asm, &p, &kmh_grid(20.0, 400.0, 20.0));
    }
}

/// A model with internal states (the Maxwell yaw dampers of
/// models/emu17_yaw_dampers.toml: x = [q; q'; z], A of order 2n + m): the
/// crossing is still followed by Newton on its eigenpair (the velocity
/// elimination needs only A's kinematic rows [0 I 0]), to docs/suspension.md's
/// 114.5 km/h (the root locus's value, quoted to 0.1 km/h), and the fast
/// path equals the root locus on the same grid to the bit.
#[test]
fn a_model_with_internal_states_is_followed_too() {
    let (asm, p) = load("emu17_yaw_dampers", &[]);
    let grid = kmh_grid(20.0, 400.0, 5.0);
    let got = same_as_root_locus(&asm, &p, &grid);
    let v = got.speed().unwrap_or_else(|| panic!("{:?}", got.verdict)) * 3.6;
    assert!((v - 114.5).abs() <= 0.05, "{v} km/h against docs/suspension.md's 114.5 km/h");
    assert!(matches!(got.narrowing, Some(Narrowing::Tracked { .. })), "fell back: {:?}", got.narrowing);
}

/// The trains of benches/make_train.py: eight coaches (models/emu17_x8.toml,
/// 272 states; pinned 30.684594150147785 m/s on the default grid) on the
/// two grid speeds around its onset only, and two unstable intervals of
/// the wagon with a stiff longitudinal primary (docs/stability.md section
/// 7; pinned onsets 20.252144213145385 and 25.76380927640559 m/s, offset
/// 23.893522455853965 m/s on 10:400:10 km/h), every crossing followed.
#[test]
fn trains_and_two_intervals_equal_the_pinned_ones() {
    let (asm, p) = load("emu17_x8", &[]);
    let got = same_as_root_locus(&asm, &p, &kmh_grid(110.0, 115.0, 5.0));
    let v = got.speed().expect("onset");
    assert!((v - 30.684594150147785).abs() <= TOL, "{v}");
    assert!(matches!(got.narrowing, Some(Narrowing::Tracked { .. })), "{:?}", got.narrowing);

    let (asm, p) = load("wagon2", &[("k_px", 8e5), ("lambda_e", 0.1)]);
    let r = root_locus(&asm, &p, &kmh_grid(10.0, 400.0, 10.0), &StabilityCriterion::default(), &mut |_, _| {})
        .expect("root locus");
    let ends: Vec<f64> = r.crossings().map(|c| c.speed).collect();
    let want = [20.252144213145385, 23.893522455853965, 25.76380927640559];
    assert_eq!(ends.len(), 3, "{ends:?}");
    for (g, w) in ends.iter().zip(want) {
        assert!((g - w).abs() <= TOL, "{g} against the pinned {w}");
    }
    assert_eq!(r.fallbacks(), 0);
}

/// Two identical restrained wheelsets side by side: the crossing mode is
/// exactly repeated (gap 0 to round-off), so following it is ambiguous and
/// the bracket falls back to the bisection by decompositions, which still
/// finds the single wheelset's critical speed (docs/stability.md 3.3, the
/// Hurwitz closed form; pinned 94.89679491143231 m/s).
#[test]
fn a_repeated_crossing_mode_falls_back() {
    let text = include_str!("../../../models/wheelset_restrained.toml");
    let (head, bodies) = text.split_at(text.find("[[body]]").expect("bodies"));
    let copy = |k: usize| {
        bodies
            .replace("name = \"w\"", &format!("name = \"w{k}\""))
            .replace("[\"w\"", &format!("[\"w{k}\""))
            .replace("restraint\"", &format!("restraint {k}\""))
            .replace("only\"", &format!("only {k}\""))
    };
    let model = Model::from_str(&format!("{head}{}\n{}", copy(1), copy(2)), "two_wheelsets.toml").expect("model");
    let asm = Assembler::new(model).expect("assembles");
    let p = asm.parameters(&[]).expect("parameters");
    let got = same_as_root_locus(&asm, &p, &kmh_grid(20.0, 400.0, 20.0));
    let v = got.speed().expect("onset");
    assert!((v - 94.89679491143231).abs() <= TOL, "{v}");
    match got.narrowing {
        Some(Narrowing::Fallback { ref reason, decompositions }) => {
            assert!(reason.contains("ambiguous"), "{reason}");
            assert!(decompositions > 0);
        }
        other => panic!("expected a fallback: {other:?}"),
    }
}

/// The eigenvalue-only QR and the decomposition with vectors give the same
/// eigenvalues to the bit (the same arithmetic on the active block; the
/// root locus and `critical_speed` rely on it), on every shipped model but
/// the eight-coach train at three speeds.
#[test]
fn eigenvalues_alone_equal_those_of_the_decomposition() {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../models");
    for name in ["bogie", "emu17", "emu17_paper", "emu17_x2", "wagon2", "wheelset_free", "wheelset_restrained"] {
        let model = Model::from_path(&dir.join(format!("{name}.toml"))).expect("model");
        let asm = Assembler::new(model).expect("asm");
        let p = asm.parameters(&[]).expect("p");
        for kmh in [20.0, 105.0, 300.0] {
            let mats = asm.evaluate(&p, Some(kmh / 3.6)).expect("mats");
            let a: DMatrix<f64> = damped::state_matrix(&mats.m, &mats.c(), &mats.k()).expect("A").0;
            let alone: Vec<Complex64> = damped::eigenvalues(&a).expect("values");
            let with = damped::right_eigen(&a).expect("eigen").values;
            assert_eq!(alone, with, "{name} at {kmh} km/h");
        }
    }
}

/// The labels of a whole spectrum at once (`modal::label_complex_modes`,
/// M times all shapes as one product) equal the labels mode by mode, on
/// every shipped model but the eight-coach train at 105 km/h.
#[test]
fn labels_of_a_spectrum_equal_the_per_mode_ones() {
    use rail_core::modal;
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../models");
    for name in ["bogie", "emu17", "emu17_paper", "emu17_x2", "wagon2", "wheelset_restrained"] {
        let model = Model::from_path(&dir.join(format!("{name}.toml"))).expect("model");
        let asm = Assembler::new(model).expect("asm");
        let p = asm.parameters(&[]).expect("p");
        let (_, e, mats) = modes_at(&asm, &p, 105.0 / 3.6, &StabilityCriterion::default()).expect("modes");
        let shapes: Vec<nalgebra::DVector<Complex64>> =
            damped::modes_of(&e.values, &e.vectors, asm.model.ndof()).into_iter().map(|(_, m)| m.shape).collect();
        let one_by_one: Vec<String> =
            shapes.iter().map(|s| modal::label_complex_mode(&asm.model, &mats.m, s)).collect();
        assert_eq!(modal::label_complex_modes(&asm.model, &mats.m, &shapes), one_by_one, "{name}");
    }
}
