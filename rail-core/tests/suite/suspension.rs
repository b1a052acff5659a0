//! Suspension elements with internal states and nonlinear characteristics
//! (issue 23, docs/suspension.md): closed-form checks of the Maxwell
//! element, the air spring, bump stops, Coulomb friction (Den Hartog
//! 1931), tables, and the extended first-order system in every linear
//! analysis. Each test names where its expected value comes from.

use nalgebra::{DMatrix, DVector};
use num_complex::Complex64;
use rail_core::assemble::Assembler;
use rail_core::damped;
use rail_core::model::elements::Linearization;
use rail_core::model::Model;
use rail_core::response::{self, ModalTransfer};
use rail_core::simulate::elements::static_equilibrium;
use rail_core::simulate::nonlinear::{ForceState, InputSignal, NonlinearOptions, NonlinearSystem, Rosenbrock23};
use rail_core::stability::{self, StabilityCriterion};
use rail_core::statespace::Plant;
use std::f64::consts::PI;

/// One body `b` with a lateral DOF on a spring `k0` to the ground, forced
/// through `kb u` (u: the input, a displacement), plus `extra` elements.
fn one_mass(m: f64, k0: f64, extra: &str) -> (Assembler, Vec<f64>) {
    let text = format!(
        r#"
[model]
name = "one mass"

[parameters]
m = {{ value = {m}, unit = "kg", source = "test" }}
k0 = {{ value = {k0}, unit = "N/m", source = "test" }}
kb = {{ value = 1.0, unit = "N/m", source = "test: the force per m of input" }}

[[body]]
name = "b"
mass = "m"
dofs = ["y"]

[[spring]]
name = "main"
bodies = ["b", "ground"]
at = {{}}
direction = "y"
k = "k0"

[[contact]]
name = "forcing"
bodies = ["b"]
forces = {{ y = "kb*u" }}
{extra}
"#
    );
    let model = Model::from_str(&text, "one_mass.toml").unwrap_or_else(|e| panic!("{e}"));
    let asm = Assembler::new(model).expect("assembler");
    let p = asm.parameters(&[]).expect("parameters");
    (asm, p)
}

fn element(kind: &str, keys: &str) -> String {
    format!("\n[[{kind}]]\nname = \"{kind} under test\"\nbodies = [\"b\", \"ground\"]\nat = {{}}\ndirection = \"y\"\n{keys}\n")
}

/// `C (i w I - A)^-1 B` of a plant's first state (the displacement).
fn resolvent(pl: &Plant, w: f64) -> Complex64 {
    let cx = |m: &DMatrix<f64>| m.map(|x| Complex64::new(x, 0.0));
    let ns = pl.nstate();
    let s = DMatrix::<Complex64>::identity(ns, ns) * Complex64::new(0.0, w) - cx(&pl.a);
    let x = s.lu().solve(&cx(&pl.b)).expect("i w I - A invertible");
    x[(0, 0)]
}

/// Maxwell element (spring ks in series with damper c) on one mass: the
/// receptance is `1 / (k0 - w^2 m + K(w))` with the Maxwell complex
/// stiffness `K(w) = ks c i w / (ks + c i w)` (the series law of
/// impedances). The three routes of the code give it: the dynamic
/// stiffness with the internal state eliminated (the dense home), the
/// (2n + m)-state resolvent of the state-space export, and the modal
/// superposition of the extended A. Tolerances: 1e-12 relative for the
/// closed-form algebra (a 2 x 2 LU), 1e-10 for the eigen route.
#[test]
fn maxwell_complex_stiffness_against_the_one_mass_receptance() {
    let (m, k0, c, ks) = (1000.0, 1.0e6, 2.0e4, 5.0e6);
    let (asm, p) = one_mass(m, k0, &element("damper", &format!("c = {c}\nseries_stiffness = {ks}")));
    assert_eq!(asm.model.nstate(), 3);
    let sys = asm.system_at(&p, 10.0).expect("system");
    assert_eq!(sys.nstate(), 3);
    let pl = Plant::from_system(&sys).expect("plant");
    let dec = response::decompose_system(&sys).expect("eigen");
    let mt = ModalTransfer::new(&sys, &DVector::from_element(1, 1.0), &dec).expect("modal");
    for f in [0.3, 2.0, 5.03, 12.0, 40.0] {
        let w = 2.0 * PI * f;
        let iw = Complex64::new(0.0, w);
        let kw = ks * c * iw / (ks + c * iw);
        let want = 1.0 / (k0 - w * w * m + kw);
        let dense = sys.receptance(f).expect("receptance")[(0, 0)];
        assert!((dense - want).norm() <= 1e-12 * want.norm(), "{f} Hz: dense {dense} vs {want}");
        let ss = resolvent(&pl, w);
        assert!((ss - want).norm() <= 1e-12 * want.norm(), "{f} Hz: resolvent {ss} vs {want}");
        let mut a = [Complex64::new(0.0, 0.0)];
        mt.receptances(f, &mut a);
        assert!((a[0] - want).norm() <= 1e-10 * want.norm(), "{f} Hz: modal {} vs {want}", a[0]);
    }
}

/// As the series stiffness grows the Maxwell element becomes the plain
/// damper: the 2n eigenvalues of the extended system approach those of
/// `m s^2 + c s + k0` with the first-order error
/// `delta lambda = c^2 lambda^2 / (ks (2 m lambda + c))` (expand
/// `ks c s / (ks + c s) = c s (1 - c s / ks + ...)` in the characteristic
/// equation), checked to 1 % at
/// ks = 1e9 and 1e10 N/m, and the extra eigenvalue tends to -ks/c. (At
/// `series_stiffness = "inf"` the element is the damper itself, bit for
/// bit: rail-model's build tests.) Round-off: |A| ~ ks/c = 5e5..5e6 1/s
/// puts 1e-16 |A| far below these errors.
#[test]
fn stiff_series_spring_gives_back_the_plain_damper() {
    let (m, k0, c) = (1000.0, 1.0e6, 2.0e4);
    let (plain, pp) = one_mass(m, k0, &element("damper", &format!("c = {c}")));
    let sp = plain.system_at(&pp, 10.0).expect("system");
    let lp = response::state_eigenvalues(&sp).expect("eigenvalues");
    let lam = lp.iter().copied().find(|l| l.im > 0.0).expect("oscillatory");
    for ks in [1e9, 1e10] {
        let (asm, p) = one_mass(m, k0, &element("damper", &format!("c = {c}\nseries_stiffness = {ks}")));
        let s = asm.system_at(&p, 10.0).expect("system");
        let l = response::state_eigenvalues(&s).expect("eigenvalues");
        assert_eq!(l.len(), 3);
        let near = l.iter().copied().min_by(|a, b| (a - lam).norm().total_cmp(&(b - lam).norm())).expect("near");
        let predicted = c * c * lam * lam / (ks * (2.0 * m * lam + c));
        let got = near - lam;
        assert!((got - predicted).norm() <= 0.01 * predicted.norm(), "ks = {ks}: {got} vs {predicted}");
        let fast = l.iter().copied().min_by(|a, b| a.re.total_cmp(&b.re)).expect("fast");
        assert!((fast.re / (-ks / c) - 1.0).abs() < 1e-3 && fast.im == 0.0, "{fast}");
    }
}

/// The air spring's vertical model (docs/suspension.md, "Air spring"): the
/// network of the linearised bag (k_b = n p_a A^2 / V_b), reservoir (k_r =
/// n p_a A^2 / V_r), orifice (c_o = R A^2) and effective-area term (k_a =
/// p dA/dz), `K(w) = k_a + k_b (k_r + i w c_o) / (k_b + k_r + i w c_o)`,
/// equals the tool's three-parameter form on one mass, to 1e-12; its
/// static limit is `k_a + n p_a A^2 / (V_b + V_r)`.
#[test]
fn air_spring_is_the_bag_reservoir_orifice_network() {
    let (a, p, vb, vr, n, ra, da) = (0.25, 4.5e5, 0.06, 0.12, 1.4, 4.0e5, 0.3);
    let keys = format!(
        "area = {a}\npressure = {p}\nbag_volume = {vb}\nreservoir_volume = {vr}\npolytropic_index = {n}\norifice_resistance = {ra}\narea_gradient = {da}\nlateral_stiffness = 1.5e5\n"
    );
    let text = format!(
        r#"
[model]
name = "air"
[parameters]
m = {{ value = 8000, unit = "kg", source = "test" }}
kb = {{ value = 1.0, unit = "N/m", source = "test" }}
[[body]]
name = "b"
mass = "m"
dofs = ["z"]
[[air_spring]]
name = "air"
bodies = ["b", "ground"]
at = {{}}
{keys}
[[contact]]
bodies = ["b"]
forces = {{ z = "kb*u" }}
"#
    );
    let model = Model::from_str(&text, "air.toml").unwrap_or_else(|e| panic!("{e}"));
    let asm = Assembler::new(model).expect("assembler");
    let pv = asm.parameters(&[]).expect("parameters");
    let sys = asm.system_at(&pv, 10.0).expect("system");
    let pa = p + 101_325.0;
    let (kbag, kres, co, ka) = (n * pa * a * a / vb, n * pa * a * a / vr, ra * a * a, p * da);
    let mats = asm.evaluate(&pv, None).expect("matrices");
    let k_static = ka + n * pa * a * a / (vb + vr);
    assert!((mats.k_susp[(0, 0)] / k_static - 1.0).abs() < 1e-12, "{} vs {k_static}", mats.k_susp[(0, 0)]);
    for f in [0.2, 1.0, 3.0, 10.0] {
        let w = 2.0 * PI * f;
        let iw = Complex64::new(0.0, w);
        let kw = ka + kbag * (kres + iw * co) / (kbag + kres + iw * co);
        let want = 1.0 / (kw - w * w * 8000.0);
        let h = sys.receptance(f).expect("receptance")[(0, 0)];
        assert!((h - want).norm() <= 1e-12 * want.norm(), "{f} Hz: {h} vs {want}");
    }
}

/// The constant input `u = 1` (a force of kb u = 1 N ... scaled by the
/// caller through kb).
struct Constant;
impl InputSignal for Constant {
    fn at(&self, _t: f64, u: &mut [f64], du: &mut [f64]) {
        u.iter_mut().for_each(|v| *v = 1.0);
        du.iter_mut().for_each(|v| *v = 0.0);
    }
}

/// A harmonic input `u = cos(w t + phi)`.
struct Harmonic {
    w: f64,
    phi: f64,
}
impl InputSignal for Harmonic {
    fn at(&self, t: f64, u: &mut [f64], du: &mut [f64]) {
        u[0] = (self.w * t + self.phi).cos();
        du[0] = -self.w * (self.w * t + self.phi).sin();
    }
}

fn nonlinear(asm: &Assembler, p: &[f64]) -> NonlinearSystem {
    let sys = asm.system_at(p, 10.0).expect("system");
    // No creep: the wheel-rail options are not used.
    let opts = NonlinearOptions { mu: 1.0, normal_load_n: 1.0, contact_half_distance_m: 1.0, flange: None };
    NonlinearSystem::new(&asm.model, p, 10.0, &sys, opts).expect("nonlinear system")
}

/// Bump stop, static load: a mass on k0 = 1 MN/m with a stop 10 mm away.
/// By hand: below the clearance `delta = F/k0`; beyond it, a linear stop
/// k_b = 4 MN/m gives `delta = (F + k_b s)/(k0 + k_b)` (15 kN: 11 mm), a
/// two-segment table (1 MN/m to 5 mm, then 4 MN/m) solves `k0 delta +
/// 5 kN + 4e6 (delta - s - 5 mm) = F` on its second segment (30 kN: 17
/// mm). Newton's result to 1e-12 m. Also the describing function of the
/// linear stop at 20 mm amplitude enters K_suspension as the dead-zone
/// formula of Gelb & Vander Velde (1968).
#[test]
fn bump_stop_static_load_by_hand() {
    let lin = element("bump_stop", "clearance = 0.01\nk = 4e6");
    for (extra, force, want) in [
        (lin.clone(), 5e3, 5e-3),
        (lin.clone(), 15e3, (15e3 + 4e6 * 0.01) / 5e6),
        (
            element(
                "bump_stop",
                "clearance = 0.01\ncharacteristic = { penetration = [0, 0.005, 0.02], force = [0, 5e3, 65e3] }",
            ),
            30e3,
            0.017,
        ),
    ] {
        let (asm, mut p) = one_mass(1000.0, 1e6, &extra);
        p[asm.model.parameter_index("kb").expect("kb")] = force;
        let nl = nonlinear(&asm, &p);
        let x = static_equilibrium(&nl, &[1.0], &[0.0, 0.0]).expect("equilibrium");
        assert!((x[0] - want).abs() < 1e-12, "F = {force}: {} vs {want}", x[0]);
    }
    let (asm, p) = one_mass(1000.0, 1e6, &lin);
    let a = 0.02;
    let asm = asm.with_linearization(Linearization::Amplitude {
        translation_m: Some(a),
        rotation_rad: None,
        frequency_hz: None,
    });
    let k = asm.evaluate(&p, None).expect("matrices").k_susp[(0, 0)] - 1e6;
    let r: f64 = 0.01 / a;
    let want = 4e6 * (1.0 - (2.0 / PI) * (r.asin() + r * (1.0 - r * r).sqrt()));
    assert!((k - want).abs() < 1e-9 * want, "{k} vs {want}");
    assert!(asm.linearization_note().is_some_and(|n| n.contains("describing function")));
}

/// A mass bouncing between two progressive bump stops (monotone table,
/// no damping) keeps its energy `m v^2 / 2 + k0 y^2 / 2 + V_stop(y)`
/// (`V_stop` the table's exact integral) within 1e-5 relative over 3 s
/// and 20 stop contacts, with rtol 1e-8: the Rosenbrock step control plus
/// the landing of each step just past a clearance crossing
/// (`simulate/elements.rs`). Measured 3.7e-6 (4.8e-6 without the
/// landing; with a linear 1e7 N/m stop 4.5e-7 against 7.1e-7): the drift
/// of a dissipative second-order method at this tolerance, of the order
/// of rtol per contact.
#[test]
fn bump_stop_crossing_keeps_the_energy() {
    let stop = element(
        "bump_stop",
        "clearance = 0.01\ncharacteristic = { penetration = [0, 0.004, 0.008, 0.012], force = [0, 800, 3200, 7200], interpolation = \"monotone\" }",
    );
    let (asm, p) = one_mass(1000.0, 1e5, &stop);
    let nl = nonlinear(&asm, &p);
    let lookup = |n: &str| asm.model.parameter_index(n).map(|j| p[j]);
    let law = asm.model.elements[0].law(&lookup).expect("law");
    let energy = |x: &[f64]| 0.5 * 1000.0 * x[1] * x[1] + 0.5 * 1e5 * x[0] * x[0] + law.potential(x[0]);
    struct NoForce;
    impl InputSignal for NoForce {
        fn at(&self, _t: f64, u: &mut [f64], du: &mut [f64]) {
            u[0] = 0.0;
            du[0] = 0.0;
        }
    }
    let x0 = [0.0, 0.5];
    let e0 = energy(&x0);
    let integ = Rosenbrock23 { rtol: 1e-8, atol: 1e-10, h_max: 1e-2 };
    let (mut worst, mut contacts, mut inside) = (0.0f64, 0, false);
    let mut obs = |_t: f64, x: &[f64], _dx: &[f64], _f: ForceState| {
        worst = worst.max((energy(x) / e0 - 1.0).abs());
        let now = x[0].abs() > 0.01;
        if now && !inside {
            contacts += 1;
        }
        inside = now;
    };
    let (_, stats, _) = integ.integrate(&nl, &NoForce, (0.0, &x0), 3.0, 1e-4, &mut obs).expect("integrate");
    assert!(contacts >= 10, "{contacts} contacts");
    assert!(
        worst < 1e-5,
        "energy error {worst:e} over {contacts} contacts ({} steps, {} rejected)",
        stats.steps,
        stats.rejected
    );
}

/// Den Hartog (1931), "Forced vibrations with combined Coulomb and viscous
/// friction", Trans. ASME 53, APM-53-9, 107-115, for Coulomb friction
/// alone: `m x'' + k x + F sgn(x') = P cos(w t)` has, without stops, the
/// steady amplitude `X = (P/k) sqrt(V0^2 - (F/P)^2 U^2)`, `V0 = 1/(1 -
/// r^2)`, `U = tan(pi / (2 r)) / r`, `r = w / w_n` (derived in
/// docs/suspension.md 4), and the mass restarts from each stop when `k X
/// r^2 > F`, i.e. without sticking for `F/P < |V0| / sqrt(U^2 + r^-4)`
/// (0.6466 at r = 1.5). Started on the closed-form solution (x = -X, x' =
/// 0 at the stop), the regularised friction (v_s = 1e-5 m/s, 1e-4 of the
/// velocity amplitude) keeps the amplitude within 1e-3 over 6 periods at
/// F/P = 0.3 and 0.55; at F/P = 0.75, above the boundary, the mass sticks
/// (|x'| below 1e-3 of the frictionless velocity amplitude `w |V0| P/k`)
/// for more than 5 % of each period, at 0.55 for less than 1 % (the
/// instants of passing through zero velocity at the stops).
#[test]
fn coulomb_friction_against_den_hartog() {
    let (m, k, pf, r) = (1.0, (2.0 * PI).powi(2), 1.0, 1.5);
    let wn = (k / m).sqrt();
    let w = r * wn;
    let v0 = 1.0 / (1.0 - r * r);
    let u = (PI / (2.0 * r)).tan() / r;
    assert!((v0.abs() / (u * u + r.powi(-4)).sqrt() - 0.6466).abs() < 1e-4);
    for (ratio, sticks) in [(0.3, false), (0.55, false), (0.75, true)] {
        let fr = ratio * pf;
        let (asm, mut p) = one_mass(
            m,
            k,
            &element("friction", &format!("mu = 0.5\nnormal_load = {}\nvelocity_scale = 1e-5", fr / 0.5)),
        );
        p[asm.model.parameter_index("kb").expect("kb")] = pf;
        let nl = nonlinear(&asm, &p);
        // The closed-form non-stick solution (docs/suspension.md 4), the
        // start of the run; above the boundary there is none: start at rest.
        let a = pf / (k * (1.0 - r * r));
        let x2 = a * a - (fr / k).powi(2) * (PI / (2.0 * r)).tan().powi(2) / (r * r);
        let (x_amp, phi) = if sticks {
            (0.0, 0.0)
        } else {
            let x_amp = x2.sqrt();
            ((x_amp), ((fr / k) * (PI / (2.0 * r)).tan() / (a * r)).atan2(-x_amp / a))
        };
        let v_scale = w * pf / k * v0.abs();
        let integ = Rosenbrock23 { rtol: 1e-8, atol: 1e-10, h_max: 2e-3 };
        let period = 2.0 * PI / w;
        let (mut amp, mut stuck, mut last_t) = (0.0f64, 0.0, 0.0);
        let mut obs = |t: f64, x: &[f64], _dx: &[f64], _f: ForceState| {
            if t > 2.0 * period {
                amp = amp.max(x[0].abs());
                if x[1].abs() < 1e-3 * v_scale {
                    stuck += t - last_t;
                }
            }
            last_t = t;
        };
        integ
            .integrate(&nl, &Harmonic { w, phi }, (0.0, &[-x_amp, 0.0]), 8.0 * period, 1e-4, &mut obs)
            .expect("integrate");
        let stuck_fraction = stuck / (6.0 * period);
        if sticks {
            assert!(stuck_fraction > 0.05, "F/P = {ratio}: sticks for {stuck_fraction:.3} of the period");
        } else {
            assert!((amp / x_amp - 1.0).abs() < 1e-3, "F/P = {ratio}: amplitude {amp:e} vs Den Hartog {x_amp:e}");
            assert!(stuck_fraction < 0.01, "F/P = {ratio}: sticks for {stuck_fraction:.3}");
        }
    }
}

/// A linear table is the linear spring: the same K_suspension to the last
/// bit (the tangent at the middle knot is the mean of two equal slopes),
/// the same natural frequency, and in the time domain a correction of
/// round-off size (<= 1e-15 of the force).
#[test]
fn a_linear_table_is_the_linear_element() {
    let k = 2.5e5;
    let (lin, pl) = one_mass(500.0, 1e6, &element("spring", &format!("k = {k}")));
    let (tab, pt) = one_mass(
        500.0,
        1e6,
        &element("spring", &format!("characteristic = {{ deflection = [-1, 0, 1], force = [{}, 0, {k}] }}", -k)),
    );
    let (a, b) = (lin.evaluate(&pl, None).expect("lin"), tab.evaluate(&pt, None).expect("tab"));
    assert_eq!(a.k_susp, b.k_susp);
    let nl = nonlinear(&tab, &pt);
    let e = nl.elements().expect("the table is nonlinear to the model");
    for y in [-0.3, -1e-3, 0.0, 2e-4, 0.7, 1.5] {
        let x = [y, 0.1];
        let mut out = [0.0, 0.0];
        e.add(&x, &mut out);
        assert!(out[1].abs() * 500.0 <= 1e-15 * k * y.abs().max(1e-300), "y = {y}: correction {}", out[1] * 500.0);
    }
    let _ = Constant;
}

/// The extended system in the linear analyses of the shipped coach with
/// yaw dampers (4 Maxwell states): the dense receptance (internal states
/// eliminated) equals the (2n + m)-state resolvent of the state-space
/// export and the modal route, 1e-8 relative (LU solves with condition
/// numbers to 1e6, as the coach's own test); the natural modes are those
/// of emu17 (a Maxwell element's static stiffness is 0, the stops are
/// inside their clearance: the rule of docs/suspension.md 2).
#[test]
fn coach_with_yaw_dampers_in_every_linear_route() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../models/emu17_yaw_dampers.toml");
    let model = Model::from_path(&path).unwrap_or_else(|e| panic!("{e}"));
    let asm = Assembler::new(model).expect("assembler");
    let p = asm.parameters(&[]).expect("parameters");
    assert_eq!((asm.model.ninternal(), asm.model.nstate()), (4, 38));
    let v = 100.0 / 3.6;
    let sys = asm.system_at(&p, v).expect("system");
    let pl = Plant::from_system(&sys).expect("plant");
    let dec = response::decompose_system(&sys).expect("eigen");
    response::check_stable(&dec.values, v).expect("stable at 100 km/h");
    let cy = DVector::from_fn(17, |i, _| if i == 0 { 1.0 } else { 0.0 });
    let mt = ModalTransfer::new(&sys, &cy, &dec).expect("modal");
    let cx = |m: &DMatrix<f64>| m.map(|x| Complex64::new(x, 0.0));
    for f in [0.4, 1.3, 6.0] {
        let w = 2.0 * PI * f;
        let h = sys.receptance(f).expect("dense");
        let s = DMatrix::<Complex64>::identity(38, 38) * Complex64::new(0.0, w) - cx(&pl.a);
        let rb = cx(&pl.b) + cx(&pl.b_rate) * Complex64::new(0.0, w);
        let x = s.lu().solve(&rb).expect("resolvent");
        let mut modal = vec![Complex64::new(0.0, 0.0); 4];
        mt.receptances(f, &mut modal);
        let scale = (0..4).map(|j| h[(0, j)].norm()).fold(0.0, f64::max);
        for j in 0..4 {
            assert!((x[(0, j)] - h[(0, j)]).norm() <= 1e-8 * scale, "{f} Hz input {j}: {} vs {}", x[(0, j)], h[(0, j)]);
            assert!((modal[j] - h[(0, j)]).norm() <= 1e-8 * scale, "{f} Hz input {j}: modal {}", modal[j]);
        }
    }
    let plain = Assembler::new(Model::from_str(rail_core::models::EMU17, "emu17.toml").expect("emu17")).expect("asm");
    let pp = plain.parameters(&[]).expect("p");
    let f = |a: &Assembler, p: &[f64]| {
        let m = a.evaluate(p, None).expect("matrices");
        rail_core::modal::natural_modes(&m.m, &m.k_susp).expect("modes").frequencies_hz()
    };
    for (a, b) in f(&asm, &p).iter().zip(f(&plain, &pp)) {
        assert!((a - b).abs() <= 1e-12 * b.max(1.0), "{a} vs {b}");
    }
}

/// The critical speed's sensitivity to the yaw dampers' series stiffness
/// (implicit function theorem on the extended A, with the internal-state
/// blocks' symbolic derivatives) against a central difference of two
/// root loci at k_yd +- 5 %, within 3 % (the bisection's 0.001 km/h on a
/// difference of about 0.3 km/h, and the curvature of v_crit(k_yd)).
#[test]
fn critical_speed_sensitivity_through_the_internal_states() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../models/emu17_yaw_dampers.toml");
    let asm = Assembler::new(Model::from_path(&path).expect("model")).expect("assembler");
    let p = asm.parameters(&[]).expect("parameters");
    let j = asm.model.parameter_index("k_yd").expect("k_yd");
    let grid: Vec<f64> = (0..4).map(|i| (100.0 + 10.0 * i as f64) / 3.6).collect();
    let crit = StabilityCriterion::default();
    let vc = |p: &[f64]| {
        stability::root_locus(&asm, p, &grid, &crit, &mut |_, _| {}).expect("locus").critical_speed().expect("critical")
    };
    let r = stability::root_locus(&asm, &p, &grid, &crit, &mut |_, _| {}).expect("locus");
    let s = rail_core::sensitivity::critical_speed_sensitivities(&asm, &p, &r).expect("sensitivity");
    let h = 0.05 * p[j];
    let (mut lo, mut hi) = (p.clone(), p.clone());
    lo[j] -= h;
    hi[j] += h;
    let fd = (vc(&hi) - vc(&lo)) / (2.0 * h);
    assert!((s.derivative[j] / fd - 1.0).abs() < 0.03, "dv/dk_yd: {:e} vs {fd:e}", s.derivative[j]);
    assert!(fd > 0.0, "stiffer mountings raise the critical speed");
    // The A of the stability module has the internal rows.
    let mats = asm.evaluate(&p, Some(30.0)).expect("matrices");
    assert_eq!(stability::state_matrix(&mats).expect("A").nrows(), 38);
    assert_eq!(damped::state_matrix(&mats.m, &mats.c(), &mats.k()).expect("A").0.nrows(), 34);
}

/// The linear simulation's exact discretisation of the extended A: one
/// mass with a Maxwell element on a synthesized periodic record (35
/// harmonics over 0.5-3 Hz at 10 m/s, deterministic amplitudes, 1 ms
/// steps), started in the periodic steady state: its mean square over one
/// period equals the discrete Parseval sum `sum |H(f_m)|^2 |c_m|^2 / 2`
/// with H the dense receptance (internal state eliminated) within 1e-4,
/// the first-order hold's `(w h)^2 / 6` at 3 Hz being 6e-5.
#[test]
fn linear_simulation_of_a_maxwell_element_is_exact() {
    use rail_core::inputs::synthesis::{Amplitudes, SynthesisSpec, TrackRecord};
    use rail_core::response::{InputGeometry, Output};
    use rail_core::simulate::linear::Quantity;
    use rail_core::simulate::{simulate_linear, LinearRequest, Start, TimeHistory};
    let (asm, p) = one_mass(1000.0, 1.0e6, &element("damper", "c = 2e4\nseries_stiffness = 5e6"));
    let v = 10.0;
    let sys = asm.system_at(&p, v).expect("system");
    let geo = InputGeometry::from_model(&asm.model, &p).expect("geometry");
    let spectrum = rail_core::track::TrackSpectrum::by_name("erri-high-alignment").expect("spectrum");
    let spec = SynthesisSpec {
        band: (0.05, 0.3),
        length_m: 100.0,
        step_m: v * 1e-3,
        amplitudes: Amplitudes::Deterministic,
        seed: 2,
    };
    let record = TrackRecord::synthesize(&spectrum, &spec).expect("record");
    let out = vec![Output::parse(&asm.model, &p, "b.y").expect("output")];
    let req = LinearRequest { outputs: &out, record: &record, speed_m_s: v, steps: None, start: Start::Periodic };
    let th = simulate_linear(&sys, &geo, &req).expect("simulate");
    assert_eq!(th.start, Start::Periodic);
    let x = th.channel("b.y", Quantity::Displacement).expect("channel");
    let ms = TimeHistory::rms(x).powi(2);
    let parseval: f64 = record
        .harmonics()
        .iter()
        .map(|&(n, c)| sys.receptance(n * v).expect("H")[(0, 0)].norm_sqr() * c.norm_sqr() / 2.0)
        .sum();
    assert!((ms / parseval - 1.0).abs() < 1e-4, "{ms:e} vs {parseval:e}");
}

/// Natural-frequency sensitivities run through the linear equivalents
/// (the bump stops' eq[i] symbols) and the coach with yaw dampers has those
/// of emu17 (same K_suspension at the static limit).
#[test]
fn frequency_sensitivities_with_elements() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../models/emu17_yaw_dampers.toml");
    let asm = Assembler::new(Model::from_path(&path).expect("model")).expect("assembler");
    let p = asm.parameters(&[]).expect("parameters");
    let plain = Assembler::new(Model::from_str(rail_core::models::EMU17, "emu17.toml").expect("emu17")).expect("asm");
    let pp = plain.parameters(&[]).expect("p");
    let a = rail_core::sensitivity::frequency_sensitivities(&asm, &p).expect("sensitivities");
    let b = rail_core::sensitivity::frequency_sensitivities(&plain, &pp).expect("sensitivities");
    assert_eq!(a.len(), b.len());
    let j = asm.model.parameter_index("k_sy").expect("k_sy");
    let jp = plain.model.parameter_index("k_sy").expect("k_sy");
    for (x, y) in a.iter().zip(&b) {
        assert!((x.derivative[j] - y.derivative[jp]).abs() <= 1e-9 * y.derivative[jp].abs().max(1e-30), "{}", x.label);
    }
    let s = asm.model.parameter_index("s_bs").expect("s_bs");
    assert!(a.iter().all(|x| x.derivative[s] == 0.0), "the stops' clearance does not move a tangent 0");
}

/// The time-domain contributions of every element kind at once (a table
/// spring with a static deflection, a blow-off damper, a Maxwell damper
/// with a table, a bump stop, friction whose normal load follows a
/// spring): the analytic Jacobian equals central differences of the
/// contributions (1e-6 relative: the differences' truncation at a 1e-7
/// step), and the friction force is `mu (N0 + a k delta) tanh(delta' /
/// v_s)` by hand.
#[test]
fn element_contributions_and_their_jacobian() {
    let extra = [
        element("spring", "characteristic = { deflection = [-0.02, 0, 0.01, 0.03], force = [-3e4, 0, 1e4, 5e4], interpolation = \"monotone\" }\nstatic_deflection = 0.004"),
        element("damper", "characteristic = { velocity = [-0.3, -0.05, 0, 0.05, 0.3], force = [-6e3, -5e3, 0, 5e3, 6e3] }"),
        element("damper", "characteristic = { velocity = [-0.3, -0.05, 0, 0.05, 0.3], force = [-6e3, -5e3, 0, 5e3, 6e3] }\nseries_stiffness = 2e6").replace("damper under test", "maxwell"),
        element("bump_stop", "clearance = 0.002\nk = 3e6"),
        element("friction", "mu = 0.3\nnormal_load = 2000\nnormal_load_from = \"main\"\nnormal_load_factor = 0.5\nvelocity_scale = 0.01"),
    ]
    .concat();
    let (asm, p) = one_mass(800.0, 1e6, &extra);
    assert_eq!(asm.model.nstate(), 3);
    let nl = nonlinear(&asm, &p);
    let e = nl.elements().expect("nonlinear");
    let x = [0.0031, -0.012, 0.0007];
    let contrib = |x: &[f64]| {
        let mut out = vec![0.0; 3];
        e.add(x, &mut out);
        out
    };
    let mut jac = DMatrix::zeros(3, 3);
    e.add_jacobian(&x, &mut jac);
    for c in 0..3 {
        let h = 1e-7 * x[c].abs().max(1e-4);
        let (mut xp, mut xm) = (x.to_vec(), x.to_vec());
        xp[c] += h;
        xm[c] -= h;
        let (fp, fm) = (contrib(&xp), contrib(&xm));
        for r in 0..3 {
            let fd = (fp[r] - fm[r]) / (2.0 * h);
            let scale = jac.column(c).amax().max(fd.abs()).max(1e-12);
            assert!((jac[(r, c)] - fd).abs() <= 1e-6 * scale, "J[{r},{c}] = {} vs {fd}", jac[(r, c)]);
        }
    }
    // Friction alone, by hand: the force on the mass is -F.
    let (asm, p) = one_mass(800.0, 1e6, &element("friction", "mu = 0.3\nnormal_load = 2000\nnormal_load_from = \"main\"\nnormal_load_factor = 0.5\nvelocity_scale = 0.01"));
    let nl = nonlinear(&asm, &p);
    let e = nl.elements().expect("nonlinear");
    let (y, v) = (0.004, 0.02);
    let mut out = [0.0, 0.0];
    e.add(&[y, v], &mut out);
    let lin = 0.3 * 2000.0 / 0.01; // the tangent the linear part holds
    let want = -(0.3 * (2000.0 + 0.5 * 1e6 * y) * (v / 0.01f64).tanh() - lin * v) / 800.0;
    assert!((out[1] - want).abs() <= 1e-12 * want.abs(), "{} vs {want}", out[1]);
}
