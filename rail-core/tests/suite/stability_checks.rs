//! Analytical checks of `rail_core::stability` (docs/stability.md sections
//! 2-4) and finite-difference checks of `rail_core::sensitivity`, on the
//! model files in models/ with their sourced parameters. Here, in the root
//! package, so that `cargo test` at the workspace root runs them.

use rail_core::assemble::Assembler;
use rail_core::modal;
use rail_core::model::Model;
use rail_core::sensitivity::*;
use rail_core::stability::*;
use std::f64::consts::PI;

fn load(text: &str, name: &str) -> (Assembler, Vec<f64>) {
    let model = Model::from_str(text, name).expect("valid model");
    let asm = Assembler::new(model).expect("assembles");
    let p = asm.parameters(&[]).expect("parameters");
    (asm, p)
}

fn param(asm: &Assembler, p: &[f64], name: &str) -> f64 {
    p[asm.model.parameter_index(name).expect("parameter exists")]
}

const FREE: &str = include_str!("../../../models/wheelset_free.toml");
const RESTRAINED: &str = include_str!("../../../models/wheelset_restrained.toml");
const BOGIE: &str = include_str!("../../../models/bogie_rigid.toml");

/// The lowest-frequency oscillatory mode at speed v.
fn kinematic_mode(asm: &Assembler, p: &[f64], v: f64) -> Mode {
    let (pt, _, _) = analyse(asm, p, v).expect("modes");
    pt.modes
        .into_iter()
        .filter(|m| m.frequency_hz > 0.0)
        .min_by(|a, b| a.frequency_hz.total_cmp(&b.frequency_hz))
        .expect("an oscillatory mode")
}

/// Klingel (1883): a free wheelset rolling without slip oscillates with
/// wavelength 2 pi sqrt(r0 l_0 / lambda_e), f = v/(2 pi) sqrt(lambda_e/(r0 l_0))
/// (Wickens 2003, ch. 2). With inertia the frequency departs from it by
/// a relative amount of order m v^2 / (f22 L) (docs/stability.md 2),
/// about 1e-6 at 1 m/s for the coach's wheelset: tolerance 1e-4.
#[test]
fn free_wheelset_follows_klingel() {
    // The file's contact is the [[wheelset]] element, so this checks the element too.
    assert!(FREE.contains("[[wheelset]]") && !FREE.contains("[[contact]]"));
    let (asm, p) = load(FREE, "wheelset_free.toml");
    let (lam, r0, l0) = (param(&asm, &p, "lambda_e"), param(&asm, &p, "r0"), param(&asm, &p, "l_0"));
    for v in [0.5, 1.0, 2.0] {
        let m = kinematic_mode(&asm, &p, v);
        let want = v / (2.0 * PI) * (lam / (r0 * l0)).sqrt();
        assert!((m.frequency_hz / want - 1.0).abs() < 1e-4, "v = {v}: {} Hz vs Klingel {want} Hz", m.frequency_hz);
        assert!(m.label.contains("wheelset"), "{}", m.label);
    }
    // Pure creep, no restraint: unstable at every speed (Wickens 2003,
    // ch. 2; the Hurwitz condition of section 4 with k_y = k_psi = 0
    // gives v_crit = 0).
    let r = root_locus(
        &asm,
        &p,
        &[0.5, 1.0, 10.0, 50.0],
        &StabilityCriterion::with_speed_tolerance(DEFAULT_SPEED_TOLERANCE),
        &mut |_, _| {},
    )
    .expect("sweep");
    assert_eq!(r.verdict, Verdict::UnstableFrom(0.5));
    assert!(r.points.iter().all(|pt| pt.unstable()));
}

/// Routh-Hurwitz closed form for M = diag(m, J), C = diag(alpha, gamma)/v,
/// K = [[k_y, -k12], [k21, k_psi]] (docs/stability.md section 4):
/// v_crit^2 = P Q alpha gamma / D, omega^2 = Q / P at v_crit, with
/// P = m gamma + J alpha, Q = alpha k_psi + gamma k_y,
/// D = P^2 (k_y k_psi + k12 k21) - Q (m^2 gamma k_psi + J^2 alpha k_y).
fn hurwitz(m: f64, j: f64, alpha: f64, gamma: f64, ky: f64, kpsi: f64, k12k21: f64) -> (f64, f64) {
    let pp = m * gamma + j * alpha;
    let q = alpha * kpsi + gamma * ky;
    let d = pp * pp * (ky * kpsi + k12k21) - q * (m * m * gamma * kpsi + j * j * alpha * ky);
    assert!(d > 0.0, "the closed form predicts no critical speed");
    ((pp * q * alpha * gamma / d).sqrt(), (q / pp).sqrt() / (2.0 * PI))
}

/// The restrained wheelset's critical speed and hunting frequency
/// against the closed form. Bisection to 1e-6 m/s; the neutrality
/// tolerance shifts the crossing by less than that, so the relative
/// tolerance on v is 1e-6 and on the frequency (evaluated 1e-6 m/s
/// above v_crit) 1e-6.
#[test]
fn restrained_wheelset_matches_hurwitz() {
    assert!(RESTRAINED.contains("[[wheelset]]") && !RESTRAINED.contains("[[contact]]"));
    let (asm, p) = load(RESTRAINED, "wheelset_restrained.toml");
    let g = |n: &str| param(&asm, &p, n);
    let (f11, f22, l0, r0, lam) = (g("f11"), g("f22"), g("l_0"), g("r0"), g("lambda_e"));
    let (vc, fc) = hurwitz(
        g("m_w"),
        g("J_wz"),
        2.0 * f22,
        2.0 * f11 * l0 * l0,
        g("k_y"),
        g("k_psi"),
        2.0 * f22 * 2.0 * f11 * l0 * lam / r0,
    );
    let grid: Vec<f64> = (1..=100).map(|i| i as f64 * 2.0).collect();
    let r =
        root_locus(&asm, &p, &grid, &StabilityCriterion::with_speed_tolerance(1e-6), &mut |_, _| {}).expect("sweep");
    let v = r.critical_speed().expect("a critical speed");
    assert!((v / vc - 1.0).abs() < 1e-6, "critical speed {v} m/s vs closed form {vc} m/s");
    let h = r.hunting.expect("hunting mode");
    assert!((h.frequency_hz / fc - 1.0).abs() < 1e-6, "hunting {} Hz vs closed form {fc} Hz", h.frequency_hz);
}

/// The rigid bogie (docs/stability.md section 3): kinematic wavelength
/// at low speed, L = 2 pi sqrt(r0 (f11 l_0^2 + f22 l_b^2)/(f11 l_0 lambda_e)),
/// which is Wickens' L = 2 pi sqrt(r0 l_0 (1 + (l_b/l_0)^2)/lambda_e) for
/// f11 = f22; and its critical speed against the same Hurwitz closed form
/// with k_y = 2 W lambda_e / l_0 (gravitational stiffness), k_psi = 0.
/// Wavelength: gravitational stiffness set to 0 (W_a = 0), v = 1 m/s,
/// inertia correction of order m v^2/(f22 L) ~ 1e-6: tolerance 1e-4.
#[test]
fn rigid_bogie_wavelength_and_critical_speed() {
    let model = Model::from_str(BOGIE, "bogie_rigid.toml").expect("valid");
    let asm = Assembler::new(model).expect("assembles");
    let p0 = asm.parameters(&[]).expect("parameters");
    let g = |n: &str| param(&asm, &p0, n);
    let (f11, f22, l0, lb, r0, lam) = (g("f11"), g("f22"), g("l_0"), g("l_b"), g("r0"), g("lambda_e"));
    let v = 1.0;
    let p = asm.parameters(&[("W_a".into(), 0.0)]).expect("parameters");
    let m = kinematic_mode(&asm, &p, v);
    let want_l = 2.0 * PI * (r0 * (f11 * l0 * l0 + f22 * lb * lb) / (f11 * l0 * lam)).sqrt();
    assert!((v / m.frequency_hz / want_l - 1.0).abs() < 1e-4, "wavelength {} m vs {want_l} m", v / m.frequency_hz);
    // Wickens' form, equal creep coefficients.
    let p = asm.parameters(&[("W_a".into(), 0.0), ("f22".into(), f11)]).expect("parameters");
    let m = kinematic_mode(&asm, &p, v);
    let wickens = 2.0 * PI * (r0 * l0 * (1.0 + (lb / l0).powi(2)) / lam).sqrt();
    assert!(
        (v / m.frequency_hz / wickens - 1.0).abs() < 1e-4,
        "wavelength {} m vs Wickens {wickens} m",
        v / m.frequency_hz
    );

    let ky = 2.0 * g("W_a") * lam / l0;
    let (vc, fc) = hurwitz(
        g("m_rb"),
        g("J_rb"),
        4.0 * f22,
        4.0 * (f11 * l0 * l0 + f22 * lb * lb),
        ky,
        0.0,
        4.0 * f22 * 4.0 * f11 * l0 * lam / r0,
    );
    let grid: Vec<f64> = (1..=60).map(|i| i as f64 * 5.0).collect();
    let r =
        root_locus(&asm, &p0, &grid, &StabilityCriterion::with_speed_tolerance(1e-6), &mut |_, _| {}).expect("sweep");
    let v = r.critical_speed().expect("a critical speed");
    assert!((v / vc - 1.0).abs() < 1e-6, "critical speed {v} m/s vs closed form {vc} m/s");
    let h = r.hunting.expect("hunting mode");
    assert!((h.frequency_hz / fc - 1.0).abs() < 1e-6, "hunting {} Hz vs closed form {fc} Hz", h.frequency_hz);
}

/// An exactly undamped mode (an extra mass on a spring, uncoupled from
/// the wheelset) has Re(lambda) of round-off size: it is neutral and does
/// not trigger the criterion below the wheelset's critical speed, and
/// the critical speed is unchanged (relative 1e-9, twice the bisection
/// tolerance over v).
#[test]
fn undamped_modes_are_neutral() {
    let extra = "\n[[body]]\nname = \"x\"\nmass = \"m_w\"\ndofs = [\"y\"]\ncg = { x = 5 }\n\n[[spring]]\nbodies = [\"x\", \"ground\"]\nat = { x = 5 }\ndirection = \"y\"\nk = \"k_y\"\n";
    let text = RESTRAINED.replace("[[wheelset]]", &format!("{extra}\n[[wheelset]]"));
    let (asm, p) = load(&text, "restrained_plus_oscillator.toml");
    let (base, pb) = load(RESTRAINED, "wheelset_restrained.toml");
    let grid: Vec<f64> = (1..=50).map(|i| i as f64 * 4.0).collect();
    let r =
        root_locus(&asm, &p, &grid, &StabilityCriterion::with_speed_tolerance(1e-7), &mut |_, _| {}).expect("sweep");
    let rb =
        root_locus(&base, &pb, &grid, &StabilityCriterion::with_speed_tolerance(1e-7), &mut |_, _| {}).expect("sweep");
    let (v, vb) = (r.critical_speed().expect("critical"), rb.critical_speed().expect("critical"));
    assert!((v - vb).abs() < 2e-7, "{v} vs {vb}");
    let (pt, _, _) = modes_at(&asm, &p, grid[0], &StabilityCriterion::with_speed_tolerance(1e-7)).expect("modes");
    let osc: Vec<&Mode> = pt.modes.iter().filter(|m| m.label.starts_with("x ")).collect();
    assert_eq!(osc.len(), 1);
    assert!(osc[0].neutral && osc[0].eigenvalue.re.abs() < 1e-12 * osc[0].eigenvalue.norm(), "{:?}", osc[0].eigenvalue);
    // The grid's eigenvalues (no shapes) hold it as neutral too.
    assert!(r.points[0].roots.iter().any(|m| m.neutral && m.eigenvalue == osc[0].eigenvalue));
}

#[test]
fn bad_grids_and_no_creep_are_errors() {
    let (asm, p) = load(RESTRAINED, "wheelset_restrained.toml");
    assert!(matches!(
        root_locus(&asm, &p, &[], &StabilityCriterion::with_speed_tolerance(0.01), &mut |_, _| {}),
        Err(StabilityError::EmptyGrid)
    ));
    assert!(matches!(
        root_locus(&asm, &p, &[1.0, 0.0], &StabilityCriterion::with_speed_tolerance(0.01), &mut |_, _| {}),
        Err(StabilityError::BadSpeed(_))
    ));
    assert!(matches!(
        root_locus(&asm, &p, &[-3.0], &StabilityCriterion::with_speed_tolerance(0.01), &mut |_, _| {}),
        Err(StabilityError::BadSpeed(_))
    ));
    let no_creep = RESTRAINED.split("[[wheelset]]").next().unwrap_or("");
    let (asm2, p2) = load(no_creep, "no_creep.toml");
    // Without creep the damped modes are reported (they do not depend on
    // v), stable here; only a critical speed requires creep.
    let r = root_locus(&asm2, &p2, &[10.0, 20.0], &StabilityCriterion::default(), &mut |_, _| {}).expect("no creep");
    assert_eq!(r.verdict, Verdict::StableUpTo(20.0));
    assert_eq!(r.points[0].roots.len(), 2);
    let e = require_creep(&asm2.model).expect_err("no creep");
    assert!(e.to_string().contains("no creep terms"), "{e}");
}

/// The chain through derived parameters: k_y = 2 k_py, k_py = 2 k_py1,
/// so d k_y / d k_py1 = 4 exactly; and d k_y / d p_d (through the
/// Haringx formula) against a central difference of the whole parameter
/// evaluation with relative step 1e-5 (truncation ~1e-10): tolerance 1e-6.
#[test]
fn jacobian_follows_derived_parameters() {
    let (asm, p) = load(include_str!("../../../models/wheelset_restrained.toml"), "wheelset_restrained.toml");
    let m = &asm.model;
    let ix = |n: &str| m.parameter_index(n).expect("parameter");
    let t = parameter_jacobian(m, &p).expect("jacobian");
    assert!((t[ix("k_py1")][ix("k_y")] - 4.0).abs() < 1e-12);
    assert_eq!(t[ix("k_y")][ix("k_py1")], 0.0, "inputs of a varied parameter stay fixed");
    let h = 1e-5 * p[ix("p_d")];
    let at = |x: f64| m.parameter_values(&[("p_d".into(), x)]).expect("values")[ix("k_y")];
    let fd = (at(p[ix("p_d")] + h) - at(p[ix("p_d")] - h)) / (2.0 * h);
    assert!((t[ix("p_d")][ix("k_y")] / fd - 1.0).abs() < 1e-6, "{} vs {fd}", t[ix("p_d")][ix("k_y")]);
    // Through kalker_f22 (finite-difference partial): d f22 / d N_w.
    let h = 1e-4 * p[ix("N_w")];
    let at = |x: f64| m.parameter_values(&[("N_w".into(), x)]).expect("values")[ix("f22")];
    let fd = (at(p[ix("N_w")] + h) - at(p[ix("N_w")] - h)) / (2.0 * h);
    assert!((t[ix("N_w")][ix("f22")] / fd - 1.0).abs() < 1e-5, "{} vs {fd}", t[ix("N_w")][ix("f22")]);
}

/// Natural-frequency sensitivities of emu17_paper against central
/// differences of the eigenvalue solve (relative step 1e-5 of the
/// parameter; truncation ~1e-10, round-off ~1e-11/1e-5): tolerance 1e-5
/// relative, on the parameters with the largest effect on each checked mode.
#[test]
fn frequency_sensitivities_match_finite_differences() {
    let (asm, p) = load(rail_core::models::EMU17_PAPER, "emu17_paper.toml");
    let sens = frequency_sensitivities(&asm, &p).expect("sensitivities");
    let freqs = |x: &[f64]| -> Vec<f64> {
        let mats = asm.evaluate(x, None).expect("matrices");
        modal::natural_modes(&mats.m, &mats.k_susp).expect("modes").frequencies_hz()
    };
    let mut checked = 0;
    for s in sens.iter().filter(|s| s.cluster == 1) {
        for &j in ranking(&s.normalized).iter().take(2) {
            let name = asm.model.parameters[j].name.clone();
            let h = 1e-5 * p[j];
            let up = freqs(&asm.parameters(&[(name.clone(), p[j] + h)]).expect("p"))[s.mode];
            let dn = freqs(&asm.parameters(&[(name.clone(), p[j] - h)]).expect("p"))[s.mode];
            let fd = (up - dn) / (2.0 * h);
            assert!(
                (s.derivative[j] - fd).abs() <= 1e-5 * fd.abs(),
                "mode {} ({}) d/d {name}: {} vs FD {fd}",
                s.mode,
                s.label,
                s.derivative[j]
            );
            checked += 1;
        }
    }
    assert!(checked >= 6, "checked {checked}");
}

/// Critical-speed sensitivities of the restrained wheelset against
/// central differences of the bisected critical speed (relative step
/// 1e-4, bisection to 1e-9 m/s: error ~1e-9/(2e-4 v) relative plus
/// truncation ~1e-8): tolerance 1e-4 relative, for every parameter with
/// a normalized sensitivity above 1e-3.
#[test]
fn critical_speed_sensitivities_match_finite_differences() {
    let (asm, p) = load(include_str!("../../../models/wheelset_restrained.toml"), "wheelset_restrained.toml");
    let grid: Vec<f64> = (1..=100).map(|i| i as f64 * 2.0).collect();
    let vc = |x: &[f64]| {
        root_locus(&asm, x, &grid, &StabilityCriterion::with_speed_tolerance(1e-9), &mut |_, _| {})
            .expect("sweep")
            .critical_speed()
            .expect("critical")
    };
    let r =
        root_locus(&asm, &p, &grid, &StabilityCriterion::with_speed_tolerance(1e-9), &mut |_, _| {}).expect("sweep");
    let s = critical_speed_sensitivities(&asm, &p, &r).expect("sensitivities");
    let mut checked = 0;
    #[allow(clippy::needless_range_loop)] // j indexes p, s.normalized and the parameters
    for j in 0..p.len() {
        if !(s.normalized[j].abs() > 1e-3) {
            continue;
        }
        let name = asm.model.parameters[j].name.clone();
        let h = 1e-4 * p[j];
        let fd = (vc(&asm.parameters(&[(name.clone(), p[j] + h)]).expect("p"))
            - vc(&asm.parameters(&[(name.clone(), p[j] - h)]).expect("p")))
            / (2.0 * h);
        assert!((s.derivative[j] - fd).abs() <= 1e-4 * fd.abs(), "dv/d {name}: {} vs FD {fd}", s.derivative[j]);
        checked += 1;
    }
    assert!(checked >= 5, "checked {checked}");
}

/// The coach (emu17: dampers, f23, gravitational stiffness, 17 DOFs):
/// critical-speed sensitivities to conicity, primary wire diameter (through
/// the Haringx chain) and the secondary damper rate against central
/// differences of the bisected critical speed. Relative step 1e-3
/// (truncation ~1e-6), bisection to 1e-10 m/s: the bracket error over the
/// difference 2 h dv/dp is below 2e-6 even for the weakest of the three
/// (c_s, normalized sensitivity 1e-3, dv ~ 7e-5 m/s): tolerance 1e-4 relative.
#[test]
fn coach_critical_speed_sensitivities_match_finite_differences() {
    let (asm, p) = load(rail_core::models::EMU17, "emu17.toml");
    let grid: Vec<f64> = (18..=26).map(|i| i as f64 * 5.0 / 3.6).collect();
    let vc = |x: &[f64]| {
        root_locus(&asm, x, &grid, &StabilityCriterion::with_speed_tolerance(1e-10), &mut |_, _| {})
            .expect("sweep")
            .critical_speed()
            .expect("critical")
    };
    let r =
        root_locus(&asm, &p, &grid, &StabilityCriterion::with_speed_tolerance(1e-10), &mut |_, _| {}).expect("sweep");
    let s = critical_speed_sensitivities(&asm, &p, &r).expect("sensitivities");
    for name in ["lambda_e", "p_d", "c_s"] {
        let j = asm.model.parameter_index(name).expect("parameter");
        let h = 1e-3 * p[j];
        let fd = (vc(&asm.parameters(&[(name.into(), p[j] + h)]).expect("p"))
            - vc(&asm.parameters(&[(name.into(), p[j] - h)]).expect("p")))
            / (2.0 * h);
        assert!((s.derivative[j] - fd).abs() <= 1e-4 * fd.abs(), "dv/d {name}: {} vs FD {fd}", s.derivative[j]);
    }
}

/// Energy shares of a complex shape: |phi_i|^2 m_ii / sum (docs/stability.md
/// section 1). M = diag(2, 1), phi = [1, 1i]: shares 2/3 and 1/3, whatever
/// the phase; exact to round-off.
#[test]
fn complex_shape_energy_shares() {
    use nalgebra::{DMatrix, DVector};
    type Complex64 = nalgebra::Complex<f64>;
    let m = DMatrix::from_diagonal(&DVector::from_vec(vec![2.0, 1.0]));
    for ph in [0.0, 0.7, 2.0] {
        let z = Complex64::from_polar(1.0, ph);
        let phi = DVector::from_vec(vec![z, z * Complex64::new(0.0, 1.0)]);
        let e = modal::complex_energy_fractions(&m, &phi);
        assert!((e[0] - 2.0 / 3.0).abs() < 1e-15 && (e[1] - 1.0 / 3.0).abs() < 1e-15, "{e:?}");
    }
}
