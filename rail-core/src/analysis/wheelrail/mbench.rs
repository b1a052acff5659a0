//! The Manchester Contact Benchmark, case A-2.2 (Shackleton & Iwnicki,
//! Vehicle System Dynamics 46 (2008) 129-149): the profile contact
//! ([`ProfileWheelRail`] on the S1002/UIC60 table) against CONTACT's exact
//! theory (Kalker's complete theory, non-Hertzian, eve70a/CONTACT examples
//! `mbench_a22_left/right`, copied to `rail-core/tests/data/mbench_a22_contact.csv`
//! with its source, commit and licence).
//!
//! # Setup (the benchmark's, as CONTACT's input files state it)
//!
//! S1002 wheel on UIC60 rail (the file already canted 1:40), gauge 1435 mm
//! at 14 mm, flange backs 1360 mm apart with the flange back at -70 mm,
//! nominal radius 460 mm; lateral shift `y` = 0..10 mm in 0.5 mm steps with
//! the yaw 2.4 mrad per mm; V = 2 m/s; the wheels turn at the prescribed
//! `omega` (CONTACT's `VPITCH`: `V / omega` is the mean rolling radius of
//! the two wheels); 10 kN vertical load on each wheel; mu = 0.3, G = 82 GPa,
//! nu = 0.28. Here: the table with E = 2 G (1 + nu) and nu = 0.28, the
//! wheelset at `(y, psi)` with no velocities, each wheel carrying `W/2` =
//! 10 kN vertically (`load_transfer` off: CONTACT loads each wheel by 10 kN)
//! and the wheels turning at `V / r_m` (`free_wheel_speed`: `r_m` the mean
//! of this code's two rolling radii, the benchmark's rule with this code's
//! radii), the flank's normal and creep forces balanced by Newton's step
//! (`proportional_creep`: the second normal problem takes the creep force
//! in proportion to N; off by default, profile.rs).
//!
//! # Frames
//!
//! CONTACT prints forces on the rail and creepages of the opposite sign to
//! this code's (its `CKSI` is `+5e-4` where the wheel at the larger radius
//! has `xi = (r_m - r)/r_m < 0`); its spin is per mm and its right-wheel
//! contact angle is mirrored. So this code's `T_x = -FX`, `T_y = -FS`,
//! `[xi, eta, phi] = -[CKSI, CETA, 1000 CPHI]`, `delta = -s DELTCP` (`s` = -1
//! left, +1 right), lateral track position `= YCP(TR)` (both: y to the
//! right), wheel `u = s YCP(W)`, rolling radius `~ 460 + ZCP(W)` mm.
//!
//! # Regimes
//!
//! * `y = 0`: CONTACT finds one conformal patch 16 mm wide on each tread;
//!   this table has two Hertz contacts per wheel there (two minima of
//!   nearly equal gap, the central jump at 0.208 mm). Only the wheel's
//!   totals compare.
//! * `y = 0.5` mm, right wheel: this table is past that jump (flange side,
//!   wheel `u` -8.5 mm), CONTACT's patch still between the two minima
//!   (-6.0 mm): the geometry differs by 2.5 mm; only the totals compare.
//! * tread (contact angle < 0.2 rad): one patch and one contact.
//! * flange root (`y` = 5..6 mm, right wheel, 0.29-0.42 rad): at 5 mm
//!   CONTACT's one patch holds two slip areas, this table a loaded flange
//!   root and a lightly loaded tread contact (the principal contact, the
//!   most loaded, compares).
//! * flank (`y` >= 6.5 mm, right wheel, 0.8-1.16 rad).

use super::creep::CreepLaw;
use super::profile::{ContactModelOptions, ProfileWheelRail};
use super::{ContactPoint, RailPositions, TrackLocal, WheelRail, WheelsetMotion, LEFT, RIGHT};
use crate::analysis::wheelrail::creep::CreepInput;
use rail_model::profile::{
    builtin, ContactGeometry, Material, ProfileOptions, TableContact, TableOptions, TrackGeometry, WheelsetGeometry,
    WheelsetTable,
};
use std::sync::{Arc, OnceLock};

const DATA: &str = include_str!("../../../tests/data/mbench_a22_contact.csv");
const MU: f64 = 0.3;
const SPEED: f64 = 2.0;
/// Axle load [N]: 10 kN per wheel.
const W: f64 = 20e3;
const LAWS: [&str; 3] = ["fastsim", "polach", "shen"];

/// One row of the reference (CSV header for the columns and units).
#[derive(Clone, Debug)]
struct Reference {
    side: usize,
    case: usize,
    y_mm: f64,
    yaw: f64,
    roll: f64,
    omega: f64,
    ycp_tr: f64,
    deltcp: f64,
    ycp_w: f64,
    zcp_w: f64,
    cksi: f64,
    ceta: f64,
    cphi: f64,
    fn_n: f64,
    fx: f64,
    fs: f64,
    fy_tr: f64,
}

impl Reference {
    fn sign(&self) -> f64 {
        if self.side == LEFT {
            -1.0
        } else {
            1.0
        }
    }
    /// Contact angle in this code's convention.
    fn delta(&self) -> f64 {
        -self.sign() * self.deltcp
    }
    /// Creep forces of the rail on the wheel, this code's convention.
    fn creep(&self) -> [f64; 2] {
        [-self.fx, -self.fs]
    }
    /// Creepages in this code's convention [-, -, 1/m].
    fn creepage(&self) -> [f64; 3] {
        [-self.cksi, -self.ceta, -1e3 * self.cphi]
    }
    fn regime(&self) -> Regime {
        let d = self.delta().abs();
        if self.case == 1 || (self.case == 2 && self.side == RIGHT) {
            Regime::Conformal
        } else if d < 0.2 {
            Regime::Tread
        } else if d < 0.5 {
            Regime::Root
        } else {
            Regime::Flank
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Regime {
    /// `y = 0` and the right wheel at 0.5 mm (module docs): totals only.
    Conformal,
    Tread,
    Root,
    Flank,
}

fn references() -> Vec<Reference> {
    DATA.lines()
        .filter(|l| !l.starts_with('#') && !l.starts_with("wheel,") && !l.trim().is_empty())
        .map(|l| {
            let f: Vec<&str> = l.split(',').map(str::trim).collect();
            assert_eq!(f.len(), 18, "{l}");
            let n = |i: usize| f[i].parse::<f64>().unwrap_or_else(|e| panic!("{l}: column {i}: {e}"));
            Reference {
                side: match f[0] {
                    "left" => LEFT,
                    "right" => RIGHT,
                    other => panic!("wheel '{other}'"),
                },
                case: f[1].parse().expect("case"),
                y_mm: n(2),
                yaw: n(3),
                roll: n(4),
                omega: n(5),
                ycp_tr: n(6),
                deltcp: n(7),
                ycp_w: n(8),
                zcp_w: n(9),
                cksi: n(10),
                ceta: n(11),
                cphi: n(12),
                fn_n: n(13),
                fx: n(14),
                fs: n(15),
                fy_tr: n(17),
            }
        })
        .collect()
}

/// The benchmark's contact table (module docs).
fn table() -> &'static Arc<WheelsetTable> {
    static TABLE: OnceLock<Arc<WheelsetTable>> = OnceLock::new();
    TABLE.get_or_init(|| {
        let o = ProfileOptions::default();
        let w = builtin("s1002", &o).expect("s1002").expect("s1002");
        let r = builtin("uic60", &o).expect("uic60").expect("uic60");
        let g = ContactGeometry::symmetric(&w, &r, &TrackGeometry::default(), &WheelsetGeometry::default())
            .expect("geometry");
        let material = Material { youngs_modulus_pa: 2.0 * 82e9 * 1.28, poisson: 0.28 };
        let opts = TableOptions { reach_mm: 10.5, material, ..TableOptions::default() };
        Arc::new(WheelsetTable::build(&g, &opts, "MBench S1002/UIC60 1:40").expect("table"))
    })
}

/// What this code gives for one reference row with one law.
#[derive(Clone, Debug)]
struct Ours {
    /// This wheel's contacts, the most loaded first.
    contacts: Vec<ContactPoint>,
    /// Table roll at the shift [rad].
    roll: f64,
    /// The wheel's vertical force on its rail, sum over its contacts [N].
    wheel_load_n: f64,
    /// The lateral force of the rail on the wheel, track frame, sum [N].
    lateral_n: f64,
    /// The upward force of the rail on the wheel from each contact's normal
    /// force and the law's lateral creep force, `N cos + s T_y sin`, sum [N]
    /// (`force_track_n` holds the creep force the normal problem was
    /// solved with, which is the law's once the iteration has converged).
    vertical_n: f64,
    /// Wheel `u` of the principal contact [mm], from the table.
    wheel_u_mm: f64,
    /// The law alone: the principal contact's creep forces at CONTACT's
    /// creepages and normal force, with this table's ellipse.
    law_alone: [f64; 2],
}

impl Ours {
    fn principal(&self) -> &ContactPoint {
        &self.contacts[0]
    }
}

/// The options of the comparison (module docs).
const OPTIONS: ContactModelOptions = ContactModelOptions {
    roll_rate_creepage: false,
    load_transfer: false,
    free_wheel_speed: true,
    proportional_creep: true,
};

fn evaluate(law: &str, r: &Reference) -> Ours {
    evaluate_with(law, r, OPTIONS)
}

fn evaluate_with(law: &str, r: &Reference, opts: ContactModelOptions) -> Ours {
    let creep = CreepLaw::parse(law).expect("law");
    let wr = ProfileWheelRail::new(table().clone(), creep, MU, W, opts).expect("law");
    let m = WheelsetMotion { y: r.y_mm * 1e-3, yaw: r.yaw, ..WheelsetMotion::default() };
    let f = wr.forces(&m, &RailPositions::default(), &TrackLocal::default(), SPEED).expect("forces");
    let side = if r.side == LEFT { rail_model::profile::Side::Left } else { rail_model::profile::Side::Right };
    let mut contacts: Vec<ContactPoint> = f.contacts.iter().filter(|c| c.side == side).copied().collect();
    contacts.sort_by(|a, b| b.normal_force_n.total_cmp(&a.normal_force_n));
    let st = table().at(r.y_mm * 1e-3).expect("in the table");
    // The table contact that is the principal one (same rolling radius).
    let tc: TableContact = st.contacts[r.side]
        .iter()
        .flatten()
        .min_by(|a, b| {
            (a.rolling_radius_m - contacts[0].rolling_radius_m)
                .abs()
                .total_cmp(&(b.rolling_radius_m - contacts[0].rolling_radius_m).abs())
        })
        .copied()
        .expect("contact");
    let (a, b) = tc.semi_axes(r.fn_n);
    let input = CreepInput {
        creepage: r.creepage(),
        a_m: a,
        b_m: b,
        normal_n: r.fn_n,
        mu: MU,
        shear_modulus_pa: table().material.shear_modulus_pa(),
        kalker: tc.kalker,
    };
    Ours {
        roll: st.roll_rad,
        wheel_load_n: f.wheel_load_n(side),
        lateral_n: contacts.iter().map(|c| c.force_track_n[1]).sum(),
        vertical_n: contacts
            .iter()
            .map(|c| {
                let (sd, cd) = c.contact_angle_rad.sin_cos();
                c.normal_force_n * cd + r.sign() * c.creep_force_n[1] * sd
            })
            .sum(),
        wheel_u_mm: tc.wheel_u_m * 1e3,
        law_alone: creep.forces(&input),
        contacts,
    }
}

/// Every (law, reference, result), computed once.
fn runs() -> &'static Vec<(&'static str, Reference, Ours)> {
    static RUNS: OnceLock<Vec<(&'static str, Reference, Ours)>> = OnceLock::new();
    RUNS.get_or_init(|| {
        let refs = references();
        LAWS.iter().flat_map(|law| refs.iter().map(|r| (*law, r.clone(), evaluate(law, r)))).collect()
    })
}

fn rows_of(law: &str) -> impl Iterator<Item = &'static (&'static str, Reference, Ours)> + '_ {
    runs().iter().filter(move |(l, _, _)| *l == law)
}

/// `|T - T_ref| / (mu N_ref)`: the creep-force difference as a vector in
/// the contact plane, relative to the saturation force.
fn creep_error(t: [f64; 2], r: &Reference) -> f64 {
    let e = [t[0] - r.creep()[0], t[1] - r.creep()[1]];
    e[0].hypot(e[1]) / (MU * r.fn_n)
}

#[test]
fn the_reference_is_the_benchmark_and_its_transcription_is_consistent() {
    let refs = references();
    assert_eq!(refs.len(), 42);
    for r in &refs {
        // Case k: y = 0.5 (k - 1) mm, yaw 2.4 mrad per mm; the wheels turn
        // at about V / 460 mm.
        assert!((r.y_mm - 0.5 * (r.case - 1) as f64).abs() < 1e-12, "{r:?}");
        assert!((r.yaw - 2.4e-3 * r.y_mm).abs() < 1e-12, "{r:?}");
        assert!((459.0..472.0).contains(&(SPEED * 1e3 / r.omega)), "{r:?}");
        // The printed track force FY(TR) is the patch's FS and FN turned by
        // DELTCP: a wrong digit in FN, FS or DELTCP shows here (4 digits
        // printed: 2e-3 of each term).
        let (s, c) = r.deltcp.sin_cos();
        let fy = r.fs * c - r.fn_n * s;
        let tol = 2e-3 * (r.fs.abs() + (r.fn_n * s).abs()) + 0.1;
        assert!((fy - r.fy_tr).abs() <= tol, "case {} side {}: {fy} vs FY(TR) {}", r.case, r.side, r.fy_tr);
        // The wheel's vertical load is 10 kN: FN cos + FS sin (4 digits).
        let fz = r.fn_n * c + r.fs * s;
        assert!((fz - 1e4).abs() <= 2e-3 * (r.fn_n + r.fs.abs()), "case {} side {}: {fz}", r.case, r.side);
        // CONTACT's longitudinal creepage from omega and the rolling radius
        // 460 + ZCP(W) mm (short of the elastic approach, 0.016-0.036 mm):
        // the wheel's circumferential velocity projected on the track
        // (cos psi) less V, over the mean of the two velocities (CONTACT's
        // VELOC). On the flank the patch lies 12-17 mm ahead of the axle
        // (XCP(W)), where the wheel's radius to the contact differs more.
        let vw = r.omega * (460.0 + r.zcp_w) * r.yaw.cos();
        let xi = (vw - SPEED * 1e3) / (0.5 * (vw + SPEED * 1e3));
        let tol = if r.regime() == Regime::Flank { 5e-4 } else { 1e-4 };
        assert!((xi - r.cksi).abs() < tol, "case {} side {}: {xi} vs {}", r.case, r.side, r.cksi);
    }
    // Left and right mirror each other at y = 0.
    let (l, rr) = (&refs[0], &refs[21]);
    assert!(l.case == 1 && rr.case == 1 && l.ycp_tr == -rr.ycp_tr && l.fs == -rr.fs);
}

/// The largest of `f` over the rows of `law` in `regime` (cases in `skip` left out).
fn worst(law: &str, regime: Regime, skip: &[(usize, usize)], f: impl Fn(&Reference, &Ours) -> f64) -> f64 {
    rows_of(law)
        .filter(|(_, r, _)| r.regime() == regime && !skip.contains(&(r.side, r.case)))
        .map(|(_, r, x)| f(r, x))
        .fold(0.0, f64::max)
}

/// Tolerances of one quantity per regime `[tread, flange root, flank]`.
type PerRegime = [f64; 3];

/// Checks `f <= tol` on every single-contact row of `law` (except `skip`)
/// and reports the worst per regime.
fn check(law: &str, what: &str, tol: PerRegime, skip: &[(usize, usize)], f: impl Fn(&Reference, &Ours) -> f64) {
    for (k, regime) in [Regime::Tread, Regime::Root, Regime::Flank].into_iter().enumerate() {
        let w = worst(law, regime, skip, &f);
        assert!(w <= tol[k], "{law}, {what}, {regime:?}: worst {w:.4} > {}", tol[k]);
    }
    // `worst` folds with f64::max, which passes over a NaN: every value must be a number.
    for (_, r, x) in rows_of(law).filter(|(_, r, _)| r.regime() != Regime::Conformal) {
        assert!(f(r, x).is_finite(), "{law}, {what}: {r:?}");
    }
}

#[test]
fn contact_geometry_per_wheel_against_contact() {
    // The table's rigid contact point against CONTACT's patch reference
    // point. Tread: the S1002/UIC60 tread patches are 5-16 mm wide
    // (near-conformal, CONTACT's printed contact areas), the reference point
    // lies up to 0.4 mm from the rigid point (left wheel at 0.5-1 mm); flange
    // root: the patch at 5 mm spans the flange root and the tread; flank:
    // narrow patches, but the yaw of 15.6-24 mrad puts them 12-17 mm ahead
    // of the axle (XCP(W)), where the zero-yaw table does not look: the
    // flank angle differs by up to 1.5 % and the radius by 0.17 mm.
    let f = "fastsim";
    let pos = |r: &Reference, x: &Ours| (x.principal().lateral_position_m * 1e3 - r.ycp_tr).abs();
    check(f, "lateral position on the rail [mm]", [0.5, 0.7, 0.2], &[], pos);
    check(f, "lateral position on the wheel [mm]", [0.5, 0.7, 0.2], &[], |r, x| {
        (x.wheel_u_mm - r.sign() * r.ycp_w).abs()
    });
    let angle = |r: &Reference, x: &Ours| (x.principal().contact_angle_rad - r.delta()).abs();
    check(f, "contact angle [rad]", [0.002, 0.015, f64::INFINITY], &[], angle);
    check(f, "contact angle [relative]", [f64::INFINITY, f64::INFINITY, 0.025], &[], |r, x| {
        (x.principal().contact_angle_rad / r.delta() - 1.0).abs()
    });
    // 460 + ZCP(W) leaves out the elastic approach (0.016-0.036 mm).
    let radius = |r: &Reference, x: &Ours| (x.principal().rolling_radius_m * 1e3 - 460.0 - r.zcp_w).abs();
    check(f, "rolling radius [mm]", [0.06, 0.25, 0.25], &[], radius);
    // The table's roll (both wheels on their rails, zero yaw) against the
    // benchmark's prescribed roll.
    check(f, "roll [relative]", [0.08, 0.08, 0.08], &[], |r, x| (x.roll / r.roll - 1.0).abs());
    // Creepages: lateral and spin follow from yaw and contact angle (eta:
    // 1/cos delta of this code's steeper zero-yaw flank angle, and r/r0);
    // longitudinal from r_m, this code's mean radius (the left wheel at 5 mm:
    // 16 %, the right wheel on the flange root moves r_m; the left wheel at
    // 0.5 mm is left out: its r_m holds the right wheel's jump, below).
    let rel = |k: usize| move |r: &Reference, x: &Ours| (x.principal().creepage[k] / r.creepage()[k] - 1.0).abs();
    check(f, "longitudinal creepage [relative]", [0.20, 0.06, 0.06], &[(LEFT, 2)], rel(0));
    check(f, "lateral creepage [relative]", [0.04, 0.02, 0.08], &[], rel(1));
    check(f, "spin [relative]", [0.08, 0.05, 0.05], &[], rel(2));
}

#[test]
fn conformal_and_jump_cases_compare_in_their_totals() {
    // y = 0: one 16 mm wide conformal patch (CONTACT) against two Hertz
    // contacts per wheel here; the load-weighted contact angle
    // sum N sin(delta) / sum N (the gravitational lateral force per load)
    // agrees within 10 % (5 % seen). The right wheel at 0.5 mm (this table
    // past the 0.208 mm jump): the normal force still agrees (N ~ Q / cos).
    for (_, r, x) in rows_of("fastsim").filter(|(_, r, _)| r.regime() == Regime::Conformal) {
        let n: f64 = x.contacts.iter().map(|c| c.normal_force_n).sum();
        let ns: f64 = x.contacts.iter().map(|c| c.normal_force_n * c.contact_angle_rad.sin()).sum();
        if r.case == 1 {
            assert_eq!(x.contacts.len(), 2, "{r:?}");
            let (got, want) = (ns / n, r.delta().sin());
            assert!((got / want - 1.0).abs() < 0.10, "y = 0: {got} vs {want}");
        }
        assert!((n / r.fn_n - 1.0).abs() < 0.005, "{r:?}: N {n}");
    }
}

#[test]
fn normal_forces_and_the_vertical_balance_of_each_wheel() {
    for law in LAWS {
        // Each wheel carries its 10 kN (CONTACT's prescribed FZ), with the
        // law's creep forces (not only the held ones): the two passes of
        // profile.rs with `proportional_creep` (the creep force in
        // proportion to N in the second normal problem) balance it to 12 N
        // with FASTSIM (SHE alike), whose flank force is proportional to N
        // at full slip, and to 74 N with Polach, whose spin part is not.
        // Two plain passes (the default) leave it 4.5 kN short on the flank
        // (`the_default_leaves_the_flank_short`).
        let tol = if law == "polach" { 100.0 } else { 25.0 };
        for (_, r, x) in rows_of(law) {
            for q in [x.wheel_load_n, x.vertical_n] {
                assert!((q - 0.5 * W).abs() <= tol, "{law} {r:?}: Q = {q}");
            }
        }
        // N = (Q - T_y sin delta s) / cos delta: the tread to 0.3 % (0.1 %
        // seen), the flange root to 3 % (at 5 mm part of the load is on the
        // tread contact), the flank through the law's T_y (FASTSIM, SHE:
        // 1 %; Polach's lateral force is 10-17 % of mu N low there, so N
        // is 10 % high at 6.5 mm).
        let flank = if law == "polach" { 0.12 } else { 0.015 };
        check(law, "normal force [relative]", [0.003, 0.03, flank], &[], |r, x| {
            (x.principal().normal_force_n / r.fn_n - 1.0).abs()
        });
    }
}

#[test]
fn creep_forces_per_law_against_the_exact_theory() {
    // |T - T_ref| / (mu N_ref), the vector difference of [T_x, T_y] in the
    // contact plane relative to the saturation force. Almost every case is
    // near full slip (|T|/mu N 0.84-1.0 in CONTACT), so the force's
    // direction is what differs.
    //
    // The law alone (CONTACT's creepages and normal force, this table's
    // Hertz ellipse): FASTSIM, Kalker's simplified theory with the
    // parabolic bound, within 5 % of mu N of the exact theory (tread and
    // root), 5.6 % on the flank (non-Hertzian narrow patch); SHE, the
    // linear forces (spin through f23) saturated along their own direction,
    // 4 % on the tread, 8.5 % on the flank; Polach, whose spin part is an
    // approximation, 8 % on the tread and 15-18 % on the root and flank,
    // where the spin (0.6-2 1/m) dominates.
    let alone = |r: &Reference, x: &Ours| creep_error(x.law_alone, r);
    check("fastsim", "creep force, law alone", [0.06, 0.04, 0.07], &[], alone);
    check("polach", "creep force, law alone", [0.10, 0.18, 0.21], &[], alone);
    check("shen", "creep force, law alone", [0.05, 0.05, 0.10], &[], alone);
    // End to end (this code's geometry, creepages and normal forces): the
    // creepage differences add up to 2-3 % of mu N (the longitudinal
    // creepage through r_m). The left wheel at 0.5 mm is left out: its
    // creepage xi follows the right wheel's radius past its jump (this
    // code's r_m 460.14 mm, the benchmark's omega 460.04 mm: xi 6.0e-4
    // against 3.7e-4, 18 % of mu N).
    let e2e = |r: &Reference, x: &Ours| creep_error(x.principal().creep_force_n, r);
    let skip = [(LEFT, 2)];
    check("fastsim", "creep force, end to end", [0.09, 0.04, 0.10], &skip, e2e);
    check("polach", "creep force, end to end", [0.10, 0.17, 0.15], &skip, e2e);
    check("shen", "creep force, end to end", [0.09, 0.06, 0.13], &skip, e2e);
    // The lateral force of the rail on the wheel in the track frame (its
    // guiding force), relative to mu N: FASTSIM and SHE within 5 % on the
    // flank, Polach 39 % (its normal force, above).
    let fy = |r: &Reference, x: &Ours| (x.lateral_n + r.fy_tr).abs() / (MU * r.fn_n);
    check("fastsim", "wheel lateral force", [0.05, 0.03, 0.06], &skip, fy);
    check("polach", "wheel lateral force", [0.08, 0.20, 0.45], &skip, fy);
    check("shen", "wheel lateral force", [0.05, 0.03, 0.06], &skip, fy);
}

/// The rows the docs show: every case of the right wheel (tread, jump,
/// flange root, flank), the left wheel at a few shifts.
fn shown(r: &Reference) -> bool {
    r.side == RIGHT || [1, 3, 6, 11, 14, 17, 21].contains(&r.case)
}

/// A force rounded to 1 N, without a sign on zero.
fn newtons(x: f64) -> String {
    let s = format!("{x:.0}");
    if s == "-0" {
        "0".into()
    } else {
        s
    }
}

/// The markdown tables of docs/contact-geometry.md, "Manchester benchmark
/// A-2.2" (between the `mbench-a22` markers).
fn render_docs_tables() -> String {
    let mut out = String::new();
    out.push_str(
        "Geometry and normal force, this code (table, principal contact) / CONTACT (exact theory). `y_c`: lateral \
         track position of the contact [mm]; `delta` [rad]; `r`: rolling radius [mm] (CONTACT: 460 + ZCP(W)); `N` \
         [kN] with FASTSIM:\n\n",
    );
    out.push_str("| wheel | y [mm] | yaw [mrad] | regime | y_c | delta | r | N |\n|---|---|---|---|---|---|---|---|\n");
    for (_, r, x) in rows_of("fastsim").filter(|(_, r, _)| shown(r)) {
        let c = x.principal();
        let more = if x.contacts.len() > 1 { format!(" (+{})", x.contacts.len() - 1) } else { String::new() };
        out.push_str(&format!(
            "| {} | {:.1} | {:.1} | {} | {:.2} / {:.2} | {:.4} / {:.4} | {:.2} / {:.2} | {:.2}{more} / {:.2} |\n",
            ["left", "right"][r.side],
            r.y_mm,
            r.yaw * 1e3,
            format!("{:?}", r.regime()).to_lowercase(),
            c.lateral_position_m * 1e3,
            r.ycp_tr,
            c.contact_angle_rad,
            r.delta(),
            c.rolling_radius_m * 1e3,
            460.0 + r.zcp_w,
            c.normal_force_n * 1e-3,
            r.fn_n * 1e-3,
        ));
    }
    out.push_str(
        "\nWorst case per regime (tread / flange root / flank; the left wheel at 0.5 mm left out of the end-to-end \
         rows, see the text): creep force `|T - T_ref| / (mu N_ref)` with the law alone (CONTACT's creepages and \
         normal force, this table's ellipse) and end to end, the normal force's relative difference, the wheel's \
         lateral force in the track frame `|dF_y| / (mu N_ref)`:\n\n",
    );
    out.push_str("| law | law alone | end to end | N | F_y |\n|---|---|---|---|---|\n");
    let regimes = [Regime::Tread, Regime::Root, Regime::Flank];
    let skip = [(LEFT, 2)];
    for law in LAWS {
        let triple = |skip: &[(usize, usize)], f: &dyn Fn(&Reference, &Ours) -> f64| {
            regimes.iter().map(|g| format!("{:.3}", worst(law, *g, skip, f))).collect::<Vec<_>>().join(" / ")
        };
        out.push_str(&format!(
            "| {} | {} | {} | {} | {} |\n",
            CreepLaw::parse(law).expect("law").name(),
            triple(&[], &|r, x| creep_error(x.law_alone, r)),
            triple(&skip, &|r, x| creep_error(x.principal().creep_force_n, r)),
            triple(&[], &|r, x| (x.principal().normal_force_n / r.fn_n - 1.0).abs()),
            triple(&skip, &|r, x| (x.lateral_n + r.fy_tr).abs() / (MU * r.fn_n)),
        ));
    }
    out.push_str(
        "\nCreep forces of the rail on the wheel `[T_x, T_y]` [N] (contact plane, this code's signs), end to end, \
         per law, and CONTACT; `e` = `|T - T_ref| / (mu N_ref)`:\n\n",
    );
    out.push_str(
        "| wheel | y [mm] | FASTSIM | e | Polach | e | SHE | e | CONTACT |\n|---|---|---|---|---|---|---|---|---|\n",
    );
    for (_, r, _) in rows_of("fastsim").filter(|(_, r, _)| shown(r)) {
        let mut cells = Vec::new();
        for law in LAWS {
            let (_, _, x) = rows_of(law).find(|(_, q, _)| q.side == r.side && q.case == r.case).expect("row");
            let t = x.principal().creep_force_n;
            cells.push(format!("{}, {} | {:.3}", newtons(t[0]), newtons(t[1]), creep_error(t, r)));
        }
        let t = r.creep();
        out.push_str(&format!(
            "| {} | {:.1} | {} | {}, {} |\n",
            ["left", "right"][r.side],
            r.y_mm,
            cells.join(" | "),
            newtons(t[0]),
            newtons(t[1])
        ));
    }
    out
}

#[test]
fn the_docs_tables_are_this_tests_numbers() {
    // docs/contact-geometry.md quotes the comparison between the markers;
    // `RAIL_UPDATE_DOCS=1 cargo test -p rail-core --lib wheelrail::mbench`
    // rewrites it.
    const OPEN: &str = "<!-- mbench-a22: rendered by rail-core wheelrail::mbench -->\n";
    const CLOSE: &str = "<!-- end mbench-a22 -->";
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../docs/contact-geometry.md");
    let doc = std::fs::read_to_string(&path).expect("docs/contact-geometry.md");
    let (a, b) = match (doc.find(OPEN), doc.find(CLOSE)) {
        (Some(a), Some(b)) if a < b => (a + OPEN.len(), b),
        _ => panic!("{}: no mbench-a22 block", path.display()),
    };
    let want = render_docs_tables();
    if std::env::var_os("RAIL_UPDATE_DOCS").is_some() {
        std::fs::write(&path, format!("{}{want}{}", &doc[..a], &doc[b..])).expect("write docs");
    } else {
        assert!(
            doc[a..b] == want,
            "docs/contact-geometry.md's A-2.2 tables differ from the test's; rerun with RAIL_UPDATE_DOCS=1:\n{want}"
        );
    }
}

/// Holding the creep force in the second normal problem
/// (`proportional_creep` off, the default until the curving Newton
/// converged with it) leaves the flank at 6.5 mm short, profile.rs's
/// module docs say why; the default takes it in proportion.
#[test]
fn holding_the_creep_force_leaves_the_flank_short() {
    assert!(ContactModelOptions::default().proportional_creep);
    let r = references().into_iter().find(|r| r.side == RIGHT && r.case == 14).expect("case 14");
    let x = evaluate_with("fastsim", &r, ContactModelOptions { proportional_creep: false, ..OPTIONS });
    let (n, q) = (x.principal().normal_force_n, x.vertical_n);
    assert!(n < 0.6 * 15440.0 && q < 0.6 * 0.5 * W, "flank with the force held: N {n}, Q {q}");
    // On the tread the schemes differ by a share of the creep force's
    // vertical component, T_y sin(delta) < 0.3 x 0.15 N: within 1 % of N.
    for (_, r, x) in rows_of("fastsim").filter(|(_, r, _)| r.delta().abs() < 0.15) {
        let d = evaluate_with("fastsim", r, ContactModelOptions { proportional_creep: false, ..OPTIONS });
        for (a, b) in x.contacts.iter().zip(&d.contacts) {
            assert!((a.normal_force_n - b.normal_force_n).abs() < 0.01 * a.normal_force_n.max(1.0), "{r:?}");
        }
    }
}
