//! The small-amplitude limit of the profile contact (tests only): a coned
//! tread on circular rail heads (models/wheelset_cone.toml: the restrained
//! wheelset on a 1:20 cone and 300 mm crowns) through the contact tables and
//! through the linear `[[wheelset]]` element carrying the same pair's
//! numbers (`rail contact --toml`), posed alike: Kalker's linear law
//! ([`CreepLaw::Linear`]) and [`ContactModelOptions::LINEAR_ELEMENT`] (no
//! roll-rate creepage, `W/2` per wheel). docs/contact-geometry.md,
//! "Small-amplitude limit", explains each difference below.

use super::creep::CreepLaw;
use super::linear::LinearWheelRail;
use super::profile::{ContactModelOptions, ProfileWheelRail};
use super::{RailPositions, TrackLocal, WheelRail, WheelsetMotion};
use crate::analysis::curving::vehicle::{Laws, Vehicle};
use crate::analysis::curving::{self, Conditions, Newton};
use crate::analysis::stability::StabilityCriterion;
use crate::assemble::Assembler;
use rail_model::profile::{TableOptions, WheelsetTable};
use std::sync::Arc;

fn cone() -> (Assembler, Vec<f64>) {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../models/wheelset_cone.toml");
    let model = crate::model::Model::from_path(&path).expect("model");
    let asm = Assembler::new(model).expect("asm");
    let p = asm.parameters(&[]).expect("params");
    (asm, p)
}

fn table(asm: &Assembler) -> Arc<WheelsetTable> {
    let pair = asm.model.wheelsets[0].profiles.as_ref().expect("profiles");
    Arc::new(WheelsetTable::build(&pair.geometry, &TableOptions::default(), "cone").expect("table"))
}

fn element(asm: &Assembler, p: &[f64]) -> LinearWheelRail {
    LinearWheelRail::from_element(&asm.model, p, &asm.model.wheelsets[0]).expect("element").with_flange(None)
}

fn profile(asm: &Assembler, p: &[f64], law: &str, opts: ContactModelOptions) -> ProfileWheelRail {
    let w = element(asm, p).axle_load_n;
    ProfileWheelRail::new(table(asm), CreepLaw::parse(law).expect("law"), 0.3, w, opts).expect("law")
}

/// `[F_y, M_z]` by central differences in `(y, psi, dy, dpsi)` at the
/// centred running, steps `h`.
fn jacobian(law: &dyn WheelRail, v: f64, h: [f64; 4]) -> [[f64; 4]; 2] {
    let at = |k: usize, s: f64| {
        let mut x = [0.0; 4];
        x[k] = s * h[k];
        let m = WheelsetMotion { y: x[0], yaw: x[1], dy: x[2], dyaw: x[3], ..WheelsetMotion::default() };
        let f = law.forces(&m, &RailPositions::default(), &TrackLocal::default(), v).expect("forces");
        [f.force_y_n, f.moment_z_n_m]
    };
    let mut j = [[0.0; 4]; 2];
    for k in 0..4 {
        let (a, b) = (at(k, 1.0), at(k, -1.0));
        for i in 0..2 {
            j[i][k] = (a[i] - b[i]) / (2.0 * h[k]);
        }
    }
    j
}

fn critical_kmh(asm: &Assembler, p: &[f64], laws: Laws) -> Option<f64> {
    let veh = Vehicle::new(asm, p, laws).expect("vehicle");
    let grid: Vec<f64> = (0..=30).map(|k| (150.0 + 10.0 * k as f64) / 3.6).collect();
    let (_, c) = curving::stability::critical_speed(
        &asm.model,
        &veh,
        &Conditions::straight,
        &grid,
        &StabilityCriterion::default(),
        &Newton::default(),
    )
    .expect("linearised");
    c.map(|(v, _)| v * 3.6)
}

/// The forces' first derivatives at the centred running, 30 m/s:
///
/// * the creep terms (`F_y` in `dy`, `psi`, `dpsi`; `M_z` in `y`, `dpsi`:
///   Kalker's coefficients times the creepages of section 7) agree within
///   0.3 % (measured 0.08-0.27 %): the tables carry each wheel's load as
///   `N cos(delta) = W/2`, so `f11, f22` (~ `N^(2/3)`) are `sec(delta0)^(2/3)`
///   = 1.0008 times the element's, and the lateral creepage is taken in the
///   contact plane (`delta0^2` = 0.25 %);
/// * the gravitational stiffness, the normal forces' lateral components
///   alone, is the element's `W epsilon / l_0` within 0.3 % (measured
///   0.17 %: the tables' `tan(delta)` and the spin creep forces' vertical
///   components in each wheel's balance, against the element's small
///   angles);
/// * the total `F_y` in `y` is 6.9 % below the element's: the centred
///   running already carries a spin creep force `-f23 sin(delta0)/r0`
///   (2.5 kN on each wheel, opposite), which grows with each wheel's Hertz
///   ellipse as its rolling radius changes; the element's coefficients are
///   fixed at `r0`. Pinned at 5-9 %.
#[test]
fn coned_tables_give_the_linear_elements_creep_and_gravitational_terms() {
    let (asm, p) = cone();
    let v = 30.0;
    let h = [1e-6, 1e-6, 1e-4, 1e-4];
    let el = element(&asm, &p);
    let pr = profile(&asm, &p, "linear", ContactModelOptions::LINEAR_ELEMENT);
    let (je, jp) = (jacobian(&el, v, h), jacobian(&pr, v, h));
    let rel = |a: f64, b: f64| (a - b).abs() / b.abs();
    for (i, k, what) in [(0, 1, "F_y/psi"), (0, 2, "F_y/dy"), (0, 3, "F_y/dpsi"), (1, 0, "M_z/y"), (1, 3, "M_z/dpsi")] {
        assert!(rel(jp[i][k], je[i][k]) < 3e-3, "{what}: tables {} against the element's {}", jp[i][k], je[i][k]);
    }
    // The normal forces' lateral components alone, by central difference.
    let normal_y = |y: f64| {
        let m = WheelsetMotion { y, ..WheelsetMotion::default() };
        let f = pr.forces(&m, &RailPositions::default(), &TrackLocal::default(), v).expect("forces");
        f.contacts.iter().map(|c| c.force_track_n[1] - c.creep_force_n[1] * c.contact_angle_rad.cos()).sum::<f64>()
    };
    let k_grav = (normal_y(h[0]) - normal_y(-h[0])) / (2.0 * h[0]);
    let want = -el.axle_load_n * el.epsilon / el.l_0;
    assert!(rel(k_grav, want) < 3e-3, "gravitational stiffness {k_grav} N/m against W epsilon / l_0 = {want}");
    let spin_share = 1.0 - jp[0][0] / je[0][0];
    assert!((0.05..0.09).contains(&spin_share), "F_y/y: tables {} against {} ({spin_share})", jp[0][0], je[0][0]);
}

/// The critical speed of the tables linearised about the centred running
/// (`curving::stability`, eigenvalues of the Jacobian) against that of the
/// model's linear matrices (`stability::critical_speed`), 0.5 % (the
/// issue's tolerance; measured 0.05 %, the terms of the test above). The
/// element's own law through the same linearisation gives the matrices'
/// speed to 1e-4 (two routes to one model).
#[test]
fn coned_tables_linearised_give_the_linear_critical_speed() {
    let (asm, p) = cone();
    let speeds: Vec<f64> = (1..=60).map(|k| k as f64 * 10.0 / 3.6).collect();
    let lin = crate::analysis::stability::critical_speed(&asm, &p, &speeds, &StabilityCriterion::default())
        .expect("critical speed");
    let crate::analysis::stability::Verdict::Critical { speed, .. } = lin.verdict else {
        panic!("a linear critical speed below 600 km/h: {:?}", lin.verdict)
    };
    let v_lin = 3.6 * speed;
    let body = asm.model.wheelsets[0].body;
    let el: Laws = vec![(body, Box::new(element(&asm, &p)))];
    let v_el = critical_kmh(&asm, &p, el).expect("element");
    assert!((v_el - v_lin).abs() < 1e-4 * v_lin, "element linearised {v_el} km/h, matrices {v_lin} km/h");
    let pr: Laws = vec![(body, Box::new(profile(&asm, &p, "linear", ContactModelOptions::LINEAR_ELEMENT)))];
    let v_pr = critical_kmh(&asm, &p, pr).expect("tables");
    assert!((v_pr - v_lin).abs() < 5e-3 * v_lin, "tables linearised {v_pr} km/h, matrices {v_lin} km/h");
}
