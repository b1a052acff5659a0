//! Closed-form checks of the curving equilibrium (issue 24 item 7).

use super::vehicle::{Vehicle, G};
use super::*;
use crate::assemble::Assembler;

fn free_wheelset() -> (Assembler, Vec<f64>) {
    let file = include_str!("../../../../models/wheelset_free.toml")
        .replace("gravitational_yaw = false", "gravitational_yaw = false\naxle_load = \"m_axle*g\"");
    crate::test_models::load(&file, "wheelset_free.toml")
}

const LIMITS: Limits = Limits { nadal_mu: 0.3, prudhomme_alpha: 0.85 };

/// A free wheelset with linear creep (no gravitational stiffness) at the
/// balance speed of a canted curve: it takes the radial position
/// `y = -r0 l_0 / (lambda_e R)` with no yaw, where its rolling radii
/// differ by `2 r0 l_0 / R` (each wheel `r0 -+ r0 l_0 / R`, the
/// radial-steering closed form, Wickens 2003 ch. 2), and its two wheel
/// loads are equal, `W / (2 cos theta)` (the normal acceleration of the
/// track plane at balance is `g / cos theta`). Tolerance 1e-9 relative:
/// Newton stops at residual forces of 1e-10 W, which against the yaw creep
/// stiffness (1.5e6 N m per m) leaves about 1e-11 m of the 14 mm.
#[test]
fn free_wheelset_takes_the_radial_position_at_balance_speed() {
    let (asm, p) = free_wheelset();
    let veh = Vehicle::linear(&asm, &p, None).expect("vehicle");
    let (r, base, h) = (600.0, 1.748f64, 0.1f64);
    let theta = (h / base).asin();
    let vb = (G * theta.tan() * r).sqrt();
    let c = Conditions::curve(r, true, h, base, vb);
    let eq = solve(&veh, &c, None, &Newton::default()).expect("equilibrium");
    let st = state(&veh, &eq, h, base, &LIMITS).expect("state");
    let w = &st.wheelsets[0];
    let lin = super::super::wheelrail::linear::LinearWheelRail::from_element(&asm.model, &p, &asm.model.wheelsets[0])
        .expect("law");
    let y_radial = -lin.r0 * lin.l_0 / (lin.lambda_e * r);
    assert!((w.lateral_position_m - y_radial).abs() < 1e-9 * y_radial.abs(), "{} vs {y_radial}", w.lateral_position_m);
    assert!(w.angle_of_attack_rad.abs() < 1e-12, "yaw {}", w.angle_of_attack_rad);
    let dr = w.wheels[0].rolling_radius_m - w.wheels[1].rolling_radius_m;
    assert!((dr - 2.0 * lin.r0 * lin.l_0 / r).abs() < 1e-9 * dr, "radius difference {dr}");
    let q0 = lin.axle_load_n / (2.0 * theta.cos());
    for wheel in &w.wheels {
        assert!((wheel.q_n - q0).abs() < 1e-9 * q0, "{}: Q {} vs {q0}", wheel.side, wheel.q_n);
        assert!(wheel.creepage[0].abs() < 1e-9 * lin.l_0 / r, "pure rolling: xi_x {}", wheel.creepage[0]);
    }
    assert!(st.track_plane_acceleration_m_s2.abs() < 1e-12);
}

/// A rigid two-axle bogie (two wheelsets held to a frame by springs 1e12
/// N/m stiff) with linear creep f11, f22 only in a right curve of radius R
/// at balance speed. Its closed form (the rigid truck of Wickens 2003 ch. 8
/// / Iwnicki 2006 ch. 8, pure creep, no lateral load): the frame does not
/// yaw against the radial line through its centre, so each wheelset's
/// angle of attack is `-+ a / R` (leading, nose outwards: -a/R), and both
/// sit at `y = -(r0 / (lambda_e R)) (l_0 + f22 a^2 / (f11 l_0))` relative to
/// their track: the yaw moment of the lateral creep forces `-4 f22 a^2 / R`
/// balanced by the longitudinal creep of the rolling-radius difference.
/// The springs' flexibility leaves 1e-6 of the forces over the stiffness
/// (tolerance 1e-5). With a flange (clearance c) the bogie reaches its
/// flanges below the radius where that displacement reaches c: at 10 %
/// above it no flange touches, at 10 % below the leading outer wheel
/// flanges (its flange force yaws the bogie and the trailing wheelset moves
/// away from its flange, the usual picture of a rigid bogie in a curve).
#[test]
fn rigid_bogie_angle_of_attack_and_flange_contact() {
    let a = 1.448;
    let text = format!(
        r#"
[model]
name = "rigid bogie"
[parameters]
g = {{ value = 9.80665, source = "standard gravity" }}
m_w = {{ value = 1600, source = "emu17" }}
J_w = {{ value = 900, source = "emu17, estimate" }}
m_b = {{ value = 2400, source = "emu17" }}
J_b = {{ value = 4100, source = "emu17, estimate" }}
a = {{ value = {a}, source = "emu17: half wheelbase" }}
k = {{ value = 1e12, source = "test: a rigid frame" }}
W = {{ value = 127486, source = "emu17: 13 t axle load" }}
f11 = {{ value = 8.0e6, source = "test, coach magnitude" }}
f22 = {{ value = 7.0e6, source = "test, coach magnitude" }}
lam = {{ value = 0.05, source = "emu17" }}
l0 = {{ value = 0.874, source = "emu17" }}
r0 = {{ value = 0.476, source = "emu17" }}
[[body]]
name = "b"
mass = "m_b"
inertia = {{ yaw = "J_b" }}
dofs = ["y", "yaw"]
cg = {{ z = -0.7 }}
[[body]]
name = "w1"
mass = "m_w"
inertia = {{ yaw = "J_w" }}
dofs = ["y", "yaw"]
cg = {{ x = "a", z = "-r0" }}
[[body]]
name = "w2"
mass = "m_w"
inertia = {{ yaw = "J_w" }}
dofs = ["y", "yaw"]
cg = {{ x = "-a", z = "-r0" }}
[[spring]]
bodies = ["b", "w1"]
at = {{ x = "a", y = 1.0, z = "-r0" }}
mirror = "y"
direction = "x"
k = "k"
[[spring]]
bodies = ["b", "w1"]
at = {{ x = "a", z = "-r0" }}
direction = "y"
k = "k"
[[spring]]
bodies = ["b", "w2"]
at = {{ x = "-a", y = 1.0, z = "-r0" }}
mirror = "y"
direction = "x"
k = "k"
[[spring]]
bodies = ["b", "w2"]
at = {{ x = "-a", z = "-r0" }}
direction = "y"
k = "k"
[[wheelset]]
bodies = ["w1", "w2"]
lambda_e = "lam"
l_0 = "l0"
r0 = "r0"
f11 = "f11"
f22 = "f22"
axle_load = "W"
gravitational_lateral = false
gravitational_yaw = false
"#
    );
    let (asm, p) = crate::test_models::load(&text, "rigid_bogie.toml");
    let veh = Vehicle::linear(&asm, &p, None).expect("vehicle");
    let (f11, f22, lam, l0, r0) = (8.0e6, 7.0e6, 0.05, 0.874, 0.476);
    let y_of = |r: f64| -(r0 / (lam * r)) * (l0 + f22 * a * a / (f11 * l0));
    let (base, h) = (1.748f64, 0.05f64);
    let at = |r: f64| {
        let vb = (G * (h / base).asin().tan() * r).sqrt();
        Conditions::curve(r, true, h, base, vb)
    };
    let r = 3000.0;
    let eq = solve(&veh, &at(r), None, &Newton::default()).expect("equilibrium");
    let st = state(&veh, &eq, h, base, &LIMITS).expect("state");
    let (w1, w2) = (&st.wheelsets[0], &st.wheelsets[1]);
    assert_eq!((w1.body.as_str(), w2.body.as_str()), ("w1", "w2"));
    assert!((w1.angle_of_attack_rad + a / r).abs() < 1e-5 * a / r, "leading {}", w1.angle_of_attack_rad);
    assert!((w2.angle_of_attack_rad - a / r).abs() < 1e-5 * a / r, "trailing {}", w2.angle_of_attack_rad);
    for w in [w1, w2] {
        assert!(
            (w.lateral_position_m - y_of(r)).abs() < 1e-5 * y_of(r).abs(),
            "{}: {} vs {}",
            w.body,
            w.lateral_position_m,
            y_of(r)
        );
    }
    // Flange contact from the geometry of the clearance: the radius at
    // which the pure-creep displacement reaches it, with 10 % either side.
    let c = 0.009;
    let rc = (r0 / (lam * c)) * (l0 + f22 * a * a / (f11 * l0));
    let fl = super::super::wheelrail::linear::LinearFlange {
        clearance_m: c,
        angle_rad: 70f64.to_radians(),
        stiffness_n_m: 1e8,
    };
    let mut laws: Vec<(usize, Box<dyn super::super::wheelrail::WheelRail>)> = Vec::new();
    for e in &asm.model.wheelsets {
        let law = super::super::wheelrail::linear::LinearWheelRail::from_element(&asm.model, &p, e)
            .expect("law")
            .with_flange(Some(fl));
        laws.push((e.body, Box::new(law)));
    }
    let veh = Vehicle::new(&asm, &p, laws).expect("vehicle");
    for (r, flanging) in [(1.1 * rc, [false, false]), (0.9 * rc, [true, false]), (0.3 * rc, [true, false])] {
        let eq = solve(&veh, &at(r), None, &Newton::default()).expect("equilibrium");
        let st = state(&veh, &eq, h, base, &LIMITS).expect("state");
        for (w, fl) in st.wheelsets.iter().zip(flanging) {
            assert_eq!(w.wheels[0].flange_contact, fl, "R = {r:.0} m ({rc:.0}): {} outer (left) flange", w.body);
            assert!(!w.wheels[1].flange_contact, "inner flange at R = {r:.0}");
        }
        if r < 0.5 * rc {
            // Well inside flange contact the leading outer wheel guides: its
            // Y/Q is the largest, and Nadal's limit comes with its flange.
            let yq: Vec<f64> =
                st.wheelsets.iter().flat_map(|w| w.wheels.iter().map(|x| x.y_over_q.unwrap_or(f64::NAN))).collect();
            assert!(yq[0] > 0.0 && yq.iter().all(|x| *x <= yq[0]), "{yq:?}");
            assert!(st.wheelsets[0].wheels[0].nadal_limit.is_some());
        }
    }
}

/// Nadal's and Prud'homme's limits by hand: gamma = 70 deg, mu = 0.3:
/// (tan 70 - 0.3)/(1 + 0.3 tan 70) = (2.747477 - 0.3)/(1.824243) = 1.341640;
/// a 13 t axle (127.486 kN): 0.85 (10 + 127.486/3) kN = 44.621 kN.
#[test]
fn nadal_and_prudhomme_by_hand() {
    assert!((nadal_limit(70f64.to_radians(), 0.3) - 1.341_640).abs() < 1e-6);
    assert!((nadal_limit(70f64.to_radians(), 0.0) - 70f64.to_radians().tan()).abs() < 1e-12);
    assert!((prudhomme_limit_n(127_486.0, 0.85) - 44_621.03).abs() < 0.01);
}

/// The coach at the balance speed of a canted curve: no quasi-static
/// lateral acceleration of the car body and equal vertical loads on the
/// left and right rails over the vehicle (the wheelsets' curving forces
/// are internal: per wheelset the loads differ by the lateral forces'
/// moment, over the vehicle they cancel), to round-off: 1e-9 of g and of
/// the loads. Above balance speed the car body's acceleration is the track
/// plane's plus its roll outwards.
#[test]
fn coach_at_balance_speed() {
    let (asm, p) = crate::test_models::load(crate::models::EMU17, "emu17.toml");
    let veh = Vehicle::linear(&asm, &p, None).expect("vehicle");
    let (r, h) = (1000.0, 0.1);
    let base = veh.rail_head_distance_m().expect("base");
    let theta = (h / base).asin();
    let vb = (G * theta.tan() * r).sqrt();
    let eq = solve(&veh, &Conditions::curve(r, true, h, base, vb), None, &Newton::default()).expect("balance");
    let st = state(&veh, &eq, h, base, &LIMITS).expect("state");
    let a = st.car_body_acceleration_m_s2.expect("car");
    assert!(a.abs() < 1e-9 * G, "car body at balance: {a} m/s^2");
    let [ql, qr] = st.wheel_loads_left_right_n;
    assert!((ql - qr).abs() < 1e-9 * ql, "loads {ql} {qr}");
    assert!(st.cant_deficiency_m.abs() < 1e-12);
    let v = vb * 1.3;
    let eq = solve(&veh, &Conditions::curve(r, true, h, base, v), Some(&eq), &Newton::default()).expect("above");
    let st = state(&veh, &eq, h, base, &LIMITS).expect("state");
    let a = st.car_body_acceleration_m_s2.expect("car");
    assert!(a > st.track_plane_acceleration_m_s2 && st.track_plane_acceleration_m_s2 > 0.0, "{a}");
    let [ql, qr] = st.wheel_loads_left_right_n;
    assert!(ql > qr, "the outer (left) rail carries more: {ql} {qr}");
}

/// With saturated creep and no flange a coach cannot hold a large cant
/// deficiency (its lateral force exceeds mu times the wheel loads): a clear
/// error, not a wrong number.
#[test]
fn no_equilibrium_is_an_error() {
    let (asm, p) = free_wheelset();
    let veh = Vehicle::linear(&asm, &p, Some(0.3)).expect("vehicle");
    // The lateral force the wheelset's own mass needs, m a_y, above mu W.
    let c = Conditions::curve(100.0, true, 0.0, 1.5, 200.0);
    let e = solve(&veh, &c, None, &Newton::default()).expect_err("no equilibrium");
    let m = e.to_string();
    assert!(m.contains("no quasi-static equilibrium") && m.contains("R = 100"), "{m}");
}

/// Linearised about the curving equilibrium, the linear element without
/// saturation or flange gives the straight-track system: the coach's
/// critical speed in a 1000 m curve is `rail stability`'s (105.48 km/h,
/// docs/response.md) within the two bisections' brackets (0.05 km/h each).
/// With saturated creep (mu = 0.3) the curve moves it.
#[test]
fn critical_speed_in_a_curve() {
    let (asm, p) = crate::test_models::load(crate::models::EMU17, "emu17.toml");
    let crit = crate::stability::StabilityCriterion::with_speed_tolerance(0.05 / 3.6);
    let grid = [100.0 / 3.6, 110.0 / 3.6];
    let straight = crate::stability::root_locus(&asm, &p, &grid, &crit, &mut |_, _| {}).expect("locus");
    let vs = straight.critical_speed().expect("critical");
    let veh = Vehicle::linear(&asm, &p, None).expect("vehicle");
    let base = veh.rail_head_distance_m().expect("base");
    let curve = |v: f64| Conditions::curve(1000.0, true, 0.05, base, v);
    let (_, found) =
        stability::critical_speed(&asm.model, &veh, &curve, &grid, &crit, &Newton::default()).expect("curve");
    let (vc, mode) = found.expect("critical in the curve");
    assert!((vc - vs).abs() < 2.0 * crit.speed_tolerance, "curve {} km/h vs straight {} km/h", vc * 3.6, vs * 3.6);
    assert!(mode.label.contains("car yaw"), "{}", mode.label);
    let veh = Vehicle::linear(&asm, &p, Some(0.3)).expect("vehicle");
    let (_, found) =
        stability::critical_speed(&asm.model, &veh, &curve, &grid, &crit, &Newton::default()).expect("curve");
    let (vm, _) = found.expect("critical with saturation");
    assert!((vm - vs).abs() > 0.5 / 3.6, "saturated creep in the curve: {} km/h", vm * 3.6);
}

/// The wheel loads two ways: the lateral coach (wheelsets without vertical
/// DOFs, loads from each wheelset's vertical and roll equilibrium) and the
/// lateral-vertical one (wheelsets on their contact springs, loads from
/// the springs and the flanges' vertical components) give the same Y, Q
/// and Y/Q in a 300 m curve with flange contact, within 0.2 % of the loads
/// (the car body's bounce and pitch are free in one and not in the other).
#[test]
fn wheel_loads_from_equilibrium_and_from_contact_springs_agree() {
    let fl = super::super::wheelrail::linear::LinearFlange {
        clearance_m: 0.009,
        angle_rad: 70f64.to_radians(),
        stiffness_n_m: 5e7,
    };
    let run = |text: &str, file: &str| {
        let (asm, p) = crate::test_models::load(text, file);
        let mut laws: Vec<(usize, Box<dyn super::super::wheelrail::WheelRail>)> = Vec::new();
        for e in &asm.model.wheelsets {
            let l = super::super::wheelrail::linear::LinearWheelRail::from_element(&asm.model, &p, e)
                .expect("law")
                .with_friction(Some(0.3))
                .with_flange(Some(fl));
            laws.push((e.body, Box::new(l)));
        }
        let veh = Vehicle::new(&asm, &p, laws).expect("vehicle");
        let base = veh.rail_head_distance_m().expect("base");
        let eq =
            solve(&veh, &Conditions::curve(300.0, true, 0.1, base, 40.0 / 3.6), None, &Newton::default()).expect("eq");
        state(&veh, &eq, 0.1, base, &LIMITS).expect("state")
    };
    let a = run(crate::models::EMU17, "emu17.toml");
    let b = run(include_str!("../../../../models/emu17_lv.toml"), "emu17_lv.toml");
    assert!(a.wheelsets[0].wheels[0].flange_contact && b.wheelsets[0].wheels[0].flange_contact);
    for (wa, wb) in a.wheelsets.iter().zip(&b.wheelsets) {
        for (x, y) in wa.wheels.iter().zip(&wb.wheels) {
            let q = x.q_n;
            assert!((x.q_n - y.q_n).abs() < 2e-3 * q, "{} {}: Q {} vs {}", wa.body, x.side, x.q_n, y.q_n);
            assert!((x.y_n - y.y_n).abs() < 2e-3 * q, "{} {}: Y {} vs {}", wa.body, x.side, x.y_n, y.y_n);
        }
    }
}

/// A free wheelset on S1002/UIC60 profile contact (FASTSIM, mu = 0.3, the
/// defaults of `profiles = { ... }`, through `laws_of`) at the balance
/// speed of canted curves steers nearly radially: its rolling radii differ
/// by about the pure-rolling `2 r0 l_0 / R` (the closed form of the linear
/// test above; r0 = 476 mm, l_0 = 750 mm the pair's half distance of the
/// nominal rolling circles), the wheelset shifted outwards, on the tread.
///
/// With the wheels turning at `v / r0` (the default) Delta r is 7.1-8.3 %
/// above the closed form: the mean S1002 rolling radius at the shift is
/// about 0.15 mm above r0, so both wheels carry a common longitudinal
/// creepage, and with unequal creep coefficients on the two contacts the
/// yaw balance needs a differential creepage too (the same with mu = 1e6,
/// so not saturation); tolerance 10 %. With `free_wheel_speed` (wheels at
/// `v / r_m`, analysis/wheelrail/profile.rs) it is 0.01-0.1 %; tolerance
/// 1 % (the contacts' levers are the contact points', not the nominal
/// circles', and the spin creep leaves small longitudinal creepages).
#[test]
fn free_wheelset_on_profiles_steers_radially() {
    use crate::analysis::wheelrail::creep::CreepLaw;
    use crate::analysis::wheelrail::profile::{ContactModelOptions, ProfileWheelRail};
    use crate::analysis::wheelrail::WheelRail;
    let file = include_str!("../../../../models/wheelset_free.toml").replace(
        "gravitational_yaw = false",
        "gravitational_yaw = false\naxle_load = \"m_axle*g\"\nprofiles = { wheel = \"s1002\", rail = \"uic60\", radius = \"476mm\" }",
    );
    let (asm, p) = crate::test_models::load(&file, "wheelset_free.toml");
    let laws = vehicle::laws_of(&asm.model, &p, None, None).expect("laws");
    let name = laws[0].1.name();
    assert!(name.contains("s1002/uic60") && name.contains("FASTSIM") && name.contains("mu = 0.3"), "{name}");
    let e = &asm.model.wheelsets[0];
    let pair = e.profiles.as_ref().expect("profiles");
    let table =
        rail_model::profile::WheelsetTable::build(&pair.geometry, &Default::default(), "s1002/uic60").expect("table");
    let w = super::super::wheelrail::linear::LinearWheelRail::from_element(&asm.model, &p, e).expect("law").axle_load_n;
    let free = ContactModelOptions { free_wheel_speed: true, ..ContactModelOptions::default() };
    let law = ProfileWheelRail::new(std::sync::Arc::new(table), CreepLaw::parse("fastsim").expect("law"), 0.3, w, free)
        .expect("law");
    let free_laws: vehicle::Laws = vec![(e.body, Box::new(law) as Box<dyn WheelRail>)];
    let (r0, l0) = (0.476, 0.75);
    for (laws, tol) in [(laws, 0.10), (free_laws, 0.01)] {
        let veh = Vehicle::new(&asm, &p, laws).expect("vehicle");
        for (r, h) in [(1200.0, 0.05), (800.0, 0.08)] {
            let base = 1.5f64;
            let theta = (h / base).asin();
            let vb = (G * theta.tan() * r).sqrt();
            let c = Conditions::curve(r, true, h, base, vb);
            let eq = solve(&veh, &c, None, &Newton::default()).expect("equilibrium");
            let st = state(&veh, &eq, h, base, &LIMITS).expect("state");
            let w = &st.wheelsets[0];
            let dr = w.wheels[0].rolling_radius_m - w.wheels[1].rolling_radius_m;
            let want = 2.0 * r0 * l0 / r;
            assert!((dr - want).abs() < tol * want, "R {r}, tolerance {tol}: Delta r {dr} against {want}");
            assert!(
                w.lateral_position_m < -0.5e-3 && w.lateral_position_m > -4.8e-3,
                "R {r}: y {}",
                w.lateral_position_m
            );
            assert!(w.wheels.iter().all(|x| !x.flange_contact), "R {r}: flange contact");
        }
    }
}

/// The coach on S1002/UIC60 (models/emu17_s1002.toml, FASTSIM) converges
/// smoothly (to 1e-10 W, without `jump_tolerance`) where it used to stall:
/// the 11,000 m curve at 80 km/h crosses the shift near 0.28 mm where the
/// left wheel's second tread minimum vanishes inside the Hertz approach
/// (docs/curving.md section 6: a 2 kN step in its load before the table
/// faded it, rail-model `profile::table`), and with the flank's normal force
/// balancing the wheel load (`proportional_creep`, now the default) the
/// 300 m curve at 120 km/h, uncanted (3.7 m/s^2 of cant deficiency), has a
/// flange-contact equilibrium. Large radius: a small shift; 300 m: the
/// leading wheelset on its flange (beyond 6 mm).
#[test]
fn coach_on_profiles_converges_across_the_vanishing_tread_contact_and_in_flange_contact() {
    let (asm, p) = crate::test_models::load(include_str!("../../../../models/emu17_s1002.toml"), "emu17_s1002.toml");
    let veh = Vehicle::new(&asm, &p, vehicle::laws_of(&asm.model, &p, None, None).expect("laws")).expect("vehicle");
    let strict = Newton { jump_tolerance: 0.0, ..Newton::default() };
    let w = veh.wheelsets.iter().map(|w| w.axle_load_n).fold(0.0, f64::max);
    for (radius, speed_kmh, max_y) in [(11_000.0, 80.0, (0.0, 5e-4)), (300.0, 120.0, (6e-3, 9e-3))] {
        let c = Conditions::curve(radius, true, 0.0, 1.5, speed_kmh / 3.6);
        let eq = solve(&veh, &c, None, &strict).expect("converges");
        assert!(eq.residual <= 1e-10 * w, "R {radius}: residual {} N", eq.residual);
        let st = state(&veh, &eq, 0.0, 1.5, &LIMITS).expect("state");
        let y = st.wheelsets.iter().map(|ws| ws.lateral_position_m.abs()).fold(0.0, f64::max);
        assert!(y >= max_y.0 && y < max_y.1, "R {radius}: largest wheelset shift {y} m");
    }
}

#[test]
fn riding_on_the_rails_centres_the_wheelsets_and_unloads_the_suspension() {
    // emu17: the wheelsets take their rails' lateral line and heading with
    // the rates; every other DOF sits where the suspension exerts no force
    // on it (K_susp x vanishes on those rows, displacements and rates), so
    // the only forces at t = 0 are those on the wheelsets themselves.
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../models/emu17.toml");
    let asm = Assembler::new(crate::model::Model::from_path(&path).expect("model")).expect("asm");
    let p = asm.parameters(&[]).expect("params");
    let veh = Vehicle::linear(&asm, &p, None).expect("vehicle");
    let n = veh.n;
    let line: Vec<[f64; 4]> =
        (0..veh.bodies.len()).map(|b| [1e-3 * (b as f64 - 2.0), 2e-4 * b as f64, 0.03, -0.01 * b as f64]).collect();
    let x = veh.riding_on(&line);
    assert_eq!(x.len(), veh.nstate());
    let mut wheel_dofs = Vec::new();
    for w in &veh.wheelsets {
        let l = line[w.body];
        assert_eq!([x[w.y], x[w.yaw], x[n + w.y], x[n + w.yaw]], l, "{}", w.name);
        wheel_dofs.extend([w.y, w.yaw]);
    }
    let scale = veh.k_susp.iter().fold(0.0f64, |m, k| m.max(k.abs())) * 1e-3;
    for offset in [0, n] {
        for i in (0..n).filter(|i| !wheel_dofs.contains(i)) {
            let f: f64 = (0..n).map(|j| veh.k_susp[(i, j)] * x[offset + j]).sum();
            assert!(f.abs() < 1e-9 * scale, "{}: {f} (offset {offset})", veh.dof_names[i]);
        }
    }
    // Not the trivial solution: the car body follows the wheelsets.
    let car_y = veh.bodies.iter().position(|b| b.name == "c").and_then(|b| veh.bodies[b].dofs[1]).expect("c.y");
    assert!(x[car_y].abs() > 1e-4, "car body at {} m", x[car_y]);
}
