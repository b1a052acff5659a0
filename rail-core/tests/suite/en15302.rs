//! The EN 15302 benchmark (Annex E cases E1-E9, Annex F tolerances) from the
//! shipped reference data (models/profiles/en15302/, MIT, Criogenox; see
//! its README for the frame and the origin of every file):
//!
//! 1. the standard's reference `Delta r` functions (`dr_ce_E*.dat`) through
//!    this code's EN 15302 integration give the reference conicities
//!    (`ben_E*.dat`) within the Annex F band, at every amplitude the table
//!    reaches (the hollow wheel E4's "no oscillation" amplitudes included);
//! 2. this code's `Delta r` from the reference profiles (roll held at zero,
//!    the convention the reference functions follow) lies within 0.1 mm of
//!    the reference, or within one 0.1 mm grid step laterally where
//!    `Delta r` is steep, at every reference sample on the tread and the
//!    flange root (|Delta r| < 10 mm);
//! 3. the conicity from that `Delta r` lies inside the reference's outer
//!    limits (columns 5-6) at every amplitude and inside the Annex F band
//!    (columns 3-4) at all but the few amplitudes where the reference
//!    itself jumps;
//! 4. with the roll solved (both wheels touching, the physical rigid
//!    wheelset) the flange is reached 0.2-0.4 mm earlier: the difference the
//!    issue reported, explained (docs/contact-geometry.md, "EN 15302").

use rail_core::inputs::profile::*;
use std::path::{Path, PathBuf};

fn dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../models/profiles/en15302")
}

/// One Annex E case: right and left wheel, right and left nominal radius
/// [mm], and the reference Delta r grid [mm] (README of the data).
struct Case {
    n: usize,
    right: &'static str,
    left: &'static str,
    radius: [f64; 2],
    grid: (f64, f64),
}

const CASES: [Case; 9] = [
    Case { n: 1, right: "A", left: "A", radius: [460.0, 460.0], grid: (-6.8, 6.8) },
    Case { n: 2, right: "B", left: "B", radius: [460.0, 460.0], grid: (-6.8, 6.8) },
    Case { n: 3, right: "H", left: "H", radius: [460.0, 460.0], grid: (-6.8, 6.8) },
    Case { n: 4, right: "I", left: "I", radius: [460.0, 460.0], grid: (-7.1, 7.1) },
    Case { n: 5, right: "A", left: "A", radius: [459.0, 460.0], grid: (-6.8, 6.8) },
    Case { n: 6, right: "B", left: "B", radius: [459.0, 460.0], grid: (-6.9, 6.8) },
    Case { n: 7, right: "H", left: "H", radius: [459.0, 460.0], grid: (-6.8, 6.7) },
    Case { n: 8, right: "I", left: "I", radius: [459.0, 460.0], grid: (-7.1, 7.0) },
    Case { n: 9, right: "A", left: "B", radius: [460.0, 460.0], grid: (-6.8, 6.8) },
];

impl Case {
    /// The reference Delta r samples `(y, Delta r)` [mm].
    fn reference(&self) -> Vec<(f64, f64)> {
        let text = std::fs::read_to_string(dir().join(format!("dr_ce_E{}.dat", self.n))).expect("dr_ce file");
        let v: Vec<f64> = text.split_whitespace().map(|t| t.parse().expect("number")).collect();
        let m = ((self.grid.1 - self.grid.0) / 0.1).round() as usize + 1;
        assert_eq!(v.len(), m, "E{}: {} values for the grid {:?}", self.n, v.len(), self.grid);
        (0..m).map(|k| (self.grid.0 + 0.1 * k as f64, v[k])).collect()
    }

    /// The reference conicity rows: amplitude, tan gamma_e, the Annex F
    /// band (upper, lower), the outer limits (upper, lower).
    fn conicity(&self) -> Vec<[f64; 6]> {
        let text = std::fs::read_to_string(dir().join(format!("ben_E{}.dat", self.n))).expect("ben file");
        text.lines()
            .filter(|l| !l.trim().is_empty())
            .map(|l| {
                let v: Vec<f64> = l.split_whitespace().map(|t| t.parse().expect("number")).collect();
                [v[0], v[1], v[2], v[3], v[4], v[5]]
            })
            .collect()
    }

    /// The wheelset on the track as the benchmark sets it: gauge 1435.16 mm
    /// at 14 mm, the rail file in its track position (no inclination added),
    /// flange backs 1360 mm apart, z of the files upwards.
    fn geometry(&self, roll: RollMode) -> ContactGeometry {
        let o = ProfileOptions { mirror_z: true, ..ProfileOptions::default() };
        let wheel = |w: &str| {
            read::read_file(&dir().join(format!("RUIC519{w}.dat")), Some(ProfileKind::Wheel), &o).expect("wheel")
        };
        let rail = read::read_file(&dir().join("SUIC519A.dat"), Some(ProfileKind::Rail), &o).expect("rail");
        let (l, r) = (wheel(self.left), wheel(self.right));
        let track = TrackGeometry { gauge: 1435.16, gauge_height: 14.0, inclination: 0.0 };
        let ws = WheelsetGeometry { back_to_back: 1360.0, flange_back: -70.0, nominal_radius: self.radius };
        let mut g = ContactGeometry::new([&l, &r], [&rail, &rail], &track, &ws).expect("placement");
        g.options.roll = roll;
        g
    }

    /// This code's Delta r on the reference grid.
    fn delta_r(&self, roll: RollMode) -> DeltaR {
        let ys: Vec<f64> = self.reference().iter().map(|p| p.0).collect();
        let sw = self.geometry(roll).sweep(&ys).expect("sweep");
        DeltaR::new(&sw.samples(|s| s.delta_r())).expect("Delta r")
    }
}

/// `None` where the amplitude leaves the table; `Some(0)` for no oscillation.
fn conicity(d: &DeltaR, a: f64) -> Option<f64> {
    match equivalent_conicity(d, 460.0, 750.0, a) {
        Ok(c) => Some(c.tan_gamma_e),
        Err(ConicityError::NoOscillation { .. }) => Some(0.0),
        Err(ConicityError::AmplitudeTooLarge { .. }) => None,
        Err(e) => panic!("{e}"),
    }
}

#[test]
fn the_reference_delta_r_gives_the_reference_conicity_within_annex_f() {
    // The band is the file's own (columns 3-4, +-min(0.05, 0.5 tan gamma_e));
    // 1e-9 absorbs the files' rounding of the band edges only. The reference
    // reports 0 where there is no kinematic oscillation (E4 below 1.8 mm):
    // NoOscillation here.
    let mut computed = 0;
    for case in &CASES {
        let d = DeltaR::new(&case.reference()).expect("reference Delta r");
        for row in case.conicity() {
            let Some(t) = conicity(&d, row[0]) else { continue };
            computed += 1;
            assert!(t <= row[2] + 1e-9 && t >= row[3] - 1e-9, "E{} at {} mm: {t} outside {:?}", case.n, row[0], row);
            // Closer than the band: the same integration of the same function.
            // Near the reference value, not only inside the band: within 0.01
            // (the files' rounding, 0.0005, for all cases but E5, whose values
            // scatter by up to 0.006 about a smoother reference: the
            // reference was apparently integrated from a finer Delta r than
            // the 0.1 mm table of its centre jump).
            assert!((t - row[1]).abs() <= 0.01, "E{} at {} mm: {t} against {}", case.n, row[0], row[1]);
        }
    }
    // 9 x 66 rows; the amplitudes the +-6.8 mm tables cannot reach about
    // their (offset) centres are skipped: 424 computed when written.
    assert!(computed >= 420, "{computed}");
}

#[test]
fn delta_r_from_the_reference_profiles_matches_the_reference() {
    // Tolerance: the reference value lies within 0.1 mm (vertically) of this
    // code's Delta r somewhere within one 0.1 mm grid step (laterally) of
    // its shift: a tube about this code's curve (a jump in Delta r can only
    // be placed to a grid step by a table at 0.1 mm). 0.1 mm is the
    // Annex F band in Delta r terms: an error delta over a motion of
    // amplitude A shifts tan gamma_e by about delta / (2 A), so the band
    // +-0.05 at the smallest tabulated amplitude, 1 mm, is delta = 0.1 mm.
    // Beyond |Delta r| = 10 mm (the last sample on the flange flank at each
    // end of E1, E3, E6, E7, E9) this code's Delta r lies 0.6-1.6 mm above
    // the reference: excluded and stated (docs/contact-geometry.md).
    let mut checked = 0;
    for case in &CASES {
        let ours = case.delta_r(RollMode::Zero);
        let (lo, hi) = ours.range();
        for (y, r) in case.reference() {
            if r.abs() >= 10.0 {
                continue;
            }
            let here = ours.eval(y).expect("in range");
            let (a, b) = (ours.eval((y - 0.1).max(lo)).expect("a"), ours.eval((y + 0.1).min(hi)).expect("b"));
            let inside = r >= here.min(a).min(b) - 0.1 && r <= here.max(a).max(b) + 0.1;
            assert!(inside, "E{} at y = {y:.1} mm: Delta r {here:.4} against {r:.4}", case.n);
            checked += 1;
        }
    }
    assert!(checked > 1200, "{checked}");
}

#[test]
fn conicity_from_the_reference_profiles_is_inside_the_reference_limits() {
    // The full chain: profiles -> Delta r -> tan gamma_e. Inside the outer
    // limits (columns 5-6) everywhere; outside the Annex F band (columns 3-4)
    // at 3 of 426 amplitudes when written, all where the reference itself
    // jumps with the amplitude (E3 at 2.5 and 2.6 mm, E4 at 1.8 mm), so that
    // a shift of the amplitude by a fraction of 0.1 mm crosses the band.
    let (mut inside, mut total) = (0, 0);
    for case in &CASES {
        let d = case.delta_r(RollMode::Zero);
        for row in case.conicity() {
            let Some(t) = conicity(&d, row[0]) else { continue };
            total += 1;
            assert!(t <= row[4] + 1e-9 && t >= row[5] - 1e-9, "E{} at {} mm: {t} outside {:?}", case.n, row[0], row);
            if t <= row[2] + 1e-9 && t >= row[3] - 1e-9 {
                inside += 1;
            }
        }
    }
    assert!(total >= 420, "{total}");
    assert!(total - inside <= 4, "{} of {total} outside the Annex F band", total - inside);
}

#[test]
fn with_the_roll_solved_the_flange_comes_early() {
    // E1: where |Delta r| first reaches 5 mm (the flange root), reference
    // against this code with the roll solved. The rolled wheelset turns the
    // flanging wheel's contact outwards by about r0 |phi| (460 mm x 0.6 mrad
    // = 0.3 mm at y = 6 mm), so it flanges earlier.
    let case = &CASES[0];
    let first = |pts: &[(f64, f64)]| pts.iter().find(|p| p.0 > 0.0 && p.1 >= 5.0).map(|p| p.0).expect("flange");
    let reference = first(&case.reference());
    let ys: Vec<f64> = (0..=140).map(|k| 0.05 * k as f64).collect();
    let rolled = case.geometry(RollMode::Equilibrium).sweep(&ys).expect("sweep");
    let held = case.geometry(RollMode::Zero).sweep(&ys).expect("sweep");
    let at = |sw: &ContactSweep| first(&sw.samples(|s| s.delta_r()));
    let (r, h) = (at(&rolled), at(&held));
    assert!((h - reference).abs() <= 0.1, "held {h} reference {reference}");
    assert!(reference - r >= 0.2 && reference - r <= 0.4, "rolled {r} reference {reference}");
}
