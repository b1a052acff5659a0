//! The eigen-solver on every shipped model, a coupled two-coach train and a
//! model with two unstable intervals (issue 9).

use nalgebra::DMatrix;
use num_complex::Complex64;
use rail_core::assemble::Assembler;
use rail_core::damped;
use rail_core::model::Model;
use rail_core::stability::*;
use std::path::PathBuf;

fn load_path(path: &std::path::Path) -> (Assembler, Vec<f64>) {
    let model = Model::from_path(path).unwrap_or_else(|e| panic!("{e}"));
    let asm = Assembler::new(model).unwrap_or_else(|e| panic!("{e}"));
    let p = asm.parameters(&[]).unwrap_or_else(|e| panic!("{e}"));
    (asm, p)
}

fn shipped() -> Vec<PathBuf> {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../models");
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .expect("models/")
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    files.sort();
    files
}

/// The first-order A at v, the suspension elements' internal states
/// included (the stability module's construction).
fn state(asm: &Assembler, p: &[f64], v: f64) -> DMatrix<f64> {
    let mats = asm.evaluate(p, Some(v)).expect("matrices");
    rail_core::stability::state_matrix(&mats).expect("A")
}

/// Every shipped model, 1 to 500 km/h in 1 km/h steps: the full
/// decomposition (vectors and `V^-1`) succeeds at every speed with every
/// residual at most 1e-12 relative (the issue-9 target) and `V^-1 V = I` to
/// `cond^2 1e-15` (module docs of linalg::eigen's tests).
#[test]
fn every_shipped_model_every_speed() {
    let files = shipped();
    assert!(files.len() >= 8, "{files:?}");
    for path in files {
        let (asm, p) = load_path(&path);
        if asm.model.ndof() > 68 {
            // The eight-coach train (136 DOF) has its own test below: it is
            // nearly defective at some speeds, and 500 decompositions of
            // 272 x 272 would be most of this test's time.
            continue;
        }
        let mut worst = 0.0f64;
        for kmh in 1..=500 {
            let v = kmh as f64 / 3.6;
            let a = state(&asm, &p, v);
            let d = damped::eigen(&a).unwrap_or_else(|e| panic!("{} at {kmh} km/h: {e}", path.display()));
            worst = worst.max(d.residuals.iter().copied().fold(0.0, f64::max));
            let n = a.nrows();
            let eye = (&d.inverse * &d.vectors - DMatrix::<Complex64>::identity(n, n)).norm();
            assert!(eye <= d.condition * d.condition * 1e-15 * n as f64, "{} {kmh} km/h: {eye:e}", path.display());
        }
        assert!(worst <= 1e-12, "{}: residual {worst:e}", path.display());
    }
}

/// Two emu17 coaches coupled at the car bodies (models/emu17_x2.toml, the
/// train benches/make_train.py writes, declared with `[[vehicle]]`; the old
/// solver failed on this train at 200 km/h): decomposes at every speed
/// 10-400 km/h, the repeated pairs of the identical bogies included, and the
/// sweep finds a critical speed.
#[test]
fn coupled_two_coach_train() {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../models/emu17_x2.toml");
    let (asm, p) = load_path(&path);
    assert_eq!(asm.model.ndof(), 34);
    for kmh in (10..=400).step_by(10) {
        let a = state(&asm, &p, kmh as f64 / 3.6);
        let d = damped::eigen(&a).unwrap_or_else(|e| panic!("train at {kmh} km/h: {e}"));
        assert!(d.residuals.iter().all(|r| *r <= 1e-12), "{kmh} km/h");
    }
    let grid: Vec<f64> = (1..=20).map(|i| i as f64 * 20.0 / 3.6).collect();
    let r = root_locus(&asm, &p, &grid, &StabilityCriterion::default(), &mut |_, _| {}).expect("sweep");
    assert!(r.critical_speed().is_some(), "{:?}", r.verdict);
    assert_eq!(r.tracks.values.len(), 20);
    assert!(r.tracks.values.iter().all(|row| row.len() == 68));
}

/// Two unstable intervals from a shipped model with a documented override:
/// wagon2 (models/wagon2.toml) with a stiff longitudinal primary, k_px = 0.8
/// MN/m (an ICF axle guide may be stiffer than the coil shear rate, the
/// file's doubtful point 4), and worn-profile conicity lambda_e = 0.1. On
/// 10:400:10 km/h the car lateral mode is unstable from 72.9 to 86.0 km/h,
/// and car yaw + lateral from 92.7 km/h on (measured with this code, with
/// the [[wheelset]] element's forces; the hand-typed forces before it, with
/// the roll half of the spin only and no gravitational yaw stiffness, gave
/// 73.4, 85.6 and 93.0 km/h; the
/// check below is independent of the bisection: the eigenvalues at speeds
/// inside and between the intervals).
#[test]
fn two_unstable_intervals_on_the_wagon() {
    let (asm, p, grid) = crate::util::wagon2_two_intervals();
    let crit = StabilityCriterion::default();
    let r = root_locus(&asm, &p, &grid, &crit, &mut |_, _| {}).expect("sweep");
    assert_eq!(r.intervals.len(), 2, "{:?}", r.intervals);
    let (a, b) = (&r.intervals[0], &r.intervals[1]);
    let on1 = a.from.as_ref().expect("onset 1").speed;
    let off1 = a.to.as_ref().expect("offset 1").speed;
    let on2 = b.from.as_ref().expect("onset 2").speed;
    assert!(b.to.is_none());
    assert!(on1 < off1 && off1 < on2, "{on1} {off1} {on2}");
    assert_eq!(r.critical_speed(), Some(on1));
    let unstable = |v: f64| crit.unstable(&damped::eigenvalues(&state(&asm, &p, v)).expect("values"));
    for (v, want) in [(on1 - 0.01, false), (on1 + 0.01, true), (off1 - 0.01, true), (off1 + 0.01, false)] {
        assert_eq!(unstable(v), want, "at {} km/h", v * 3.6);
    }
    assert!(!unstable(0.5 * (off1 + on2)) && unstable(on2 + 0.01) && unstable(390.0 / 3.6));
    assert!((on1 * 3.6 - 72.9).abs() < 0.1 && (off1 * 3.6 - 86.0).abs() < 0.1 && (on2 * 3.6 - 92.7).abs() < 0.1);
    // Each onset carries its hunting mode.
    assert!(a.from.as_ref().is_some_and(|c| c.mode.frequency_hz > 0.0 && c.mode.label.contains("car")));
}

/// No tolerance can make the bisection loop: 1e-300 m/s ends at the ulps
/// floor (4 eps v), well within the iteration cap.
#[test]
fn tiny_tolerance_terminates() {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../models/wheelset_restrained.toml");
    let (asm, p) = load_path(&path);
    let grid: Vec<f64> = (1..=40).map(|i| i as f64 * 10.0 / 3.6).collect();
    let r =
        root_locus(&asm, &p, &grid, &StabilityCriterion::with_speed_tolerance(1e-300), &mut |_, _| {}).expect("sweep");
    let Verdict::Critical { speed, bracket } = r.verdict else { panic!("{:?}", r.verdict) };
    assert!(bracket.1 - bracket.0 <= 8.0 * f64::EPSILON * speed, "{bracket:?}");
}

/// The eight-coach train (models/emu17_x8.toml, 136 DOF): the stability
/// sweep (eigenvalues, tracked) finds the onset on a coarse grid. At 131
/// km/h the eigenvector basis is nearly defective: eight identical coaches
/// give near-repeated pairs that come close to coalescing, and cond_1(V)
/// sits at the 1e7 limit of `damped::eigen` (docs/stability.md): 4.3e7,
/// refused, when the file was added; 8.8e6, accepted, after the Hessenberg
/// reduction was rewritten as one rank-2 update per reflector (20 Dec), so
/// round-off decides the side. Pinned here: either a clear "not a basis"
/// error, or a basis with cond_1(V) above 1e6 (near-defective, as stated)
/// and within the limit, whose residuals pass 1e-12. The sweep does not
/// need V^-1, the modal response does.
#[test]
fn eight_coach_train() {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../models/emu17_x8.toml");
    let (asm, p) = load_path(&path);
    assert_eq!(asm.model.ndof(), 136);
    let grid: Vec<f64> = (3..=8).map(|i| i as f64 * 20.0 / 3.6).collect();
    let r = root_locus(&asm, &p, &grid, &StabilityCriterion::default(), &mut |_, _| {}).expect("sweep");
    let vc = r.critical_speed().expect("an onset in 60-160 km/h");
    assert!(vc > grid[0] && vc < grid[5], "{vc} m/s");
    assert!(r.tracks.values.iter().all(|row| row.len() == 272));
    match damped::eigen(&state(&asm, &p, 131.0 / 3.6)) {
        Err(e) => assert!(e.to_string().contains("do not form a basis"), "{e}"),
        Ok(d) => {
            assert!(d.condition > 1e6 && d.condition <= 1e7, "cond {:e}", d.condition);
            assert!(d.residuals.iter().all(|r| *r <= 1e-12), "{:?}", d.residuals);
        }
    }
}
