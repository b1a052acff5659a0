//! `rail_core::jobs::fit` (docs/fit.md): synthetic truth, coverage of the
//! 95 % intervals under noise of known sigma, unidentifiable parameters and
//! products, the fit's Jacobian against finite differences of its own
//! residuals, the rewritten model file, and the shipped example data.
//!
//! Every "measured" value here is synthetic: computed by rail from a
//! shipped model with stated parameter changes (and, for the coverage
//! test, Gaussian noise of the stated sigma from a seeded generator).

use rail_core::analysis::fit::data::MeasuredData;
use rail_core::analysis::fit::{identify::Z95, Problem};
use rail_core::assemble::Assembler;
use rail_core::jobs::fit::{self, FitOptions, FitResult};
use rail_core::model::Model;
use rail_core::output::Output;
use rail_core::{modal, stability};
use std::fmt::Write as _;

const BOGIE: &str = include_str!("../../../models/bogie.toml");
const RESTRAINED: &str = include_str!("../../../models/wheelset_restrained.toml");
const EMU17: &str = include_str!("../../../models/emu17.toml");

fn asm(text: &str, name: &str) -> Assembler {
    Assembler::new(Model::from_str(text, name).expect("model")).expect("assembles")
}

fn sets(pairs: &[(&str, f64)]) -> Vec<(String, f64)> {
    pairs.iter().map(|(n, v)| (n.to_string(), *v)).collect()
}

fn value(asm: &Assembler, p: &[f64], name: &str) -> f64 {
    p[asm.model.parameter_index(name).expect("parameter")]
}

/// SplitMix64 (`rail_core::synthesis::splitmix64`: Steele, Lea & Flood,
/// OOPSLA 2014) as uniforms in (0, 1), and Box-Muller normals.
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> f64 {
        let z = rail_core::synthesis::splitmix64(&mut self.0);
        ((z >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    }
    fn normal(&mut self) -> f64 {
        let (u, v) = (self.next(), self.next());
        (-2.0 * u.ln()).sqrt() * (2.0 * std::f64::consts::PI * v).cos()
    }
}

/// A data file of the natural frequencies (modes by their 0-based number
/// in `rail modes` order) of `asm` at `truth`, each with the shape at
/// `coords` and the relative sigma `rel`, plus `noise` standard normals
/// times sigma (when given).
fn natural_data(
    asm: &Assembler,
    truth: &[(String, f64)],
    modes: &[usize],
    coords: &[&str],
    rel: f64,
    noise: Option<&mut Rng>,
) -> String {
    natural_data_as(asm, truth, modes, coords, rel, noise, None)
}

/// [`natural_data`], or, with `rounded` (a generator of shape noise),
/// as a test report would give it: frequencies and sigmas to 0.1 mHz,
/// shapes scaled to a largest amplitude of 1, with noise of sd 0.02 from
/// the generator, given to 0.001.
fn natural_data_as(
    asm: &Assembler,
    truth: &[(String, f64)],
    modes: &[usize],
    coords: &[&str],
    rel: f64,
    noise: Option<&mut Rng>,
    mut rounded: Option<&mut Rng>,
) -> String {
    let p = asm.parameters(truth).expect("truth");
    let mats = asm.evaluate(&p, None).expect("matrices");
    let lm = modal::labelled_modes(&asm.model, &p, &mats.m, &mats.k_susp).expect("modes");
    let mut s = String::from("[data]\nname = \"synthetic\"\nsource = \"synthetic: rail, perturbed parameters\"\n");
    let mut noise = noise;
    for &i in modes {
        let f = lm.modes.frequency_hz(i);
        let sigma = rel * f;
        let meas = f + noise.as_deref_mut().map(|r| r.normal() * sigma).unwrap_or(0.0);
        if rounded.is_some() {
            let _ = write!(
                s,
                "\n[[natural]]\nlabel = \"{}\"\nfrequency = \"{meas:.4} Hz\"\nsigma = \"{sigma:.4} Hz\"\n",
                lm.labels[i]
            );
        } else {
            let _ = write!(
                s,
                "\n[[natural]]\nlabel = \"{}\"\nfrequency = \"{meas:e} Hz\"\nsigma = \"{sigma:e} Hz\"\n",
                lm.labels[i]
            );
        }
        if !coords.is_empty() {
            let phi = lm.modes.shapes.column(i);
            let at: Vec<f64> = coords
                .iter()
                .map(|c| Output::parse(&asm.model, &p, c).expect("coordinate").dense(asm.model.ndof()).dot(&phi))
                .collect();
            let big = at.iter().fold(0.0f64, |m, x| if x.abs() > m.abs() { *x } else { m });
            let shape_noise: Vec<f64> =
                at.iter().map(|_| rounded.as_deref_mut().map(|r| 0.02 * r.normal()).unwrap_or(0.0)).collect();
            let amps: Vec<String> = coords
                .iter()
                .zip(at.iter().zip(&shape_noise))
                .map(|(c, (x, e))| {
                    if rounded.is_some() {
                        let r = ((x / big + e) * 1000.0).round() / 1000.0;
                        format!("\"{c}\" = {}", if r == 0.0 { 0.0 } else { r })
                    } else {
                        format!("\"{c}\" = {x:e}")
                    }
                })
                .collect();
            let _ = writeln!(s, "shape = {{ {} }}", amps.join(", "));
        }
    }
    s
}

fn data(text: &str) -> MeasuredData {
    MeasuredData::from_str(text, "synthetic.toml").unwrap_or_else(|e| panic!("{e}\n{text}"))
}

fn options(vary: &[&str]) -> FitOptions {
    FitOptions { vary: vary.iter().map(|s| s.to_string()).collect(), ..FitOptions::default() }
}

fn fitted(r: &FitResult, name: &str) -> f64 {
    r.parameters.iter().find(|p| p.name == name).expect("fitted parameter").fitted_value_si
}

/// The emu17 coach, six estimated parameters, ten natural frequencies
/// with shapes at eight DOFs, computed with the parameters changed by
/// -12 % ... +15 %: the fit from the file's values returns the changed
/// values to 1e-7 relative (noise-free data; the LM stops at a step of
/// 1e-10 relative, the frequencies' round-off is about 1e-15 relative).
/// Also the issue's performance case (docs/fit.md measures it).
#[test]
fn synthetic_truth_emu17() {
    let a = asm(EMU17, "emu17.toml");
    let p0 = a.parameters(&[]).expect("p");
    let change = [("J_cz", 0.88), ("J_cx", 1.10), ("k_sy", 1.15), ("J_bz", 0.90), ("k_px", 1.12), ("k_py", 0.92)];
    let truth: Vec<(String, f64)> = change.iter().map(|(n, f)| (n.to_string(), value(&a, &p0, n) * f)).collect();
    let coords = ["c.y", "c.roll", "c.yaw", "b1.y", "b1.yaw", "b2.yaw", "w1.y", "w1.yaw"];
    let modes = [2, 3, 5, 6, 7, 11, 12, 13, 14, 15];
    let d = data(&natural_data(&a, &truth, &modes, &coords, 0.005, None));
    let names: Vec<&str> = change.iter().map(|c| c.0).collect();
    let r = fit::run(&a, &d, &options(&names)).expect("fit");
    assert!(r.converged, "{}", r.stop_reason);
    for (n, v) in &truth {
        let got = fitted(&r, n);
        assert!((got / v - 1.0).abs() < 1e-7, "{n}: fitted {got}, truth {v}");
    }
    assert!(r.data_chi2_after < 1e-10, "chi2 {}", r.data_chi2_after);
    assert!(
        r.parameters.iter().all(|p| p.identified),
        "{:?}",
        r.parameters.iter().map(|p| &p.status).collect::<Vec<_>>()
    );
    assert_eq!(r.identifiability_after.rank, 6);
    // The MAC of every pair is 1 at the truth (the shapes are the model's own).
    for p in &r.pairing_after {
        assert!(p.mac.unwrap_or(0.0) > 1.0 - 1e-9, "{p:?}");
    }
}

/// The bogie: natural frequencies, a damped mode at 150 km/h and the
/// critical speed with its hunting frequency, all from the model with
/// k_px +20 %, k_sy -10 %, lambda_e +25 % (the critical speed by the
/// root locus, refined to round-off by the secant method on the hunting
/// mode's real part); fitted back to 1e-7.
#[test]
fn synthetic_truth_bogie_damped_and_critical_speed() {
    let a = asm(BOGIE, "bogie.toml");
    let p0 = a.parameters(&[]).expect("p");
    let truth = sets(&[
        ("k_px", value(&a, &p0, "k_px") * 1.2),
        ("k_sy", value(&a, &p0, "k_sy") * 0.9),
        ("lambda_e", value(&a, &p0, "lambda_e") * 1.25),
    ]);
    let pt = a.parameters(&truth).expect("truth");
    let mut text = natural_data(&a, &truth, &[0, 1, 2, 3, 4, 5], &[], 0.005, None);
    let v = 150.0 / 3.6;
    let (point, _, _) = stability::analyse(&a, &pt, v).expect("damped");
    let least = point
        .modes
        .iter()
        .filter(|m| m.frequency_hz > 0.5)
        .min_by(|x, y| x.damping_ratio.total_cmp(&y.damping_ratio))
        .expect("mode");
    let _ = write!(
        text,
        "\n[[damped]]\nspeed = \"150 km/h\"\nfrequency = \"{:e} Hz\"\nsigma_frequency = \"0.01 Hz\"\ndamping_ratio = {:e}\nsigma_damping = 0.002\n",
        least.frequency_hz, least.damping_ratio
    );
    let speeds: Vec<f64> = (2..=80).map(|i| i as f64 * 5.0 / 3.6).collect();
    let crit = stability::root_locus(&a, &pt, &speeds, &stability::StabilityCriterion::default(), &mut |_, _| {})
        .expect("locus");
    // The root of Re(lambda) = 0 of the hunting mode to round-off, by the
    // secant method on the bisection's bracket (eigenvalues only, not the
    // fit's Newton step with its derivatives).
    let stability::Verdict::Critical { bracket, .. } = crit.verdict.clone() else { panic!("no critical speed") };
    let mut target = crit.hunting.as_ref().expect("hunting").eigenvalue;
    let mut at = |v: f64| {
        let (_, dec, _) = stability::analyse(&a, &pt, v).expect("analyse");
        let i = stability::nearest_eigenvalue(&dec.values, target).expect("eigenvalue");
        target = dec.values[i];
        dec.values[i]
    };
    let (mut v0, mut v1) = bracket;
    let (mut f0, mut f1) = (at(v0).re, at(v1).re);
    for _ in 0..30 {
        if (v1 - v0).abs() <= 1e-13 * v1 || f1 == f0 {
            break;
        }
        let v2 = v1 - f1 * (v1 - v0) / (f1 - f0);
        (v0, f0) = (v1, f1);
        v1 = v2;
        f1 = at(v1).re;
    }
    let vc = v1;
    let fh = at(vc).im / (2.0 * std::f64::consts::PI);
    let _ = write!(
        text,
        "\n[critical_speed]\nspeed = \"{vc:e} m/s\"\nsigma = \"1 km/h\"\nhunting_frequency = \"{fh:e} Hz\"\nsigma_frequency = \"0.02 Hz\"\n"
    );
    let d = data(&text);
    let r = fit::run(&a, &d, &options(&["k_px", "k_sy", "lambda_e"])).expect("fit");
    assert!(r.converged, "{}", r.stop_reason);
    for (n, v) in &truth {
        let got = fitted(&r, n);
        assert!((got / v - 1.0).abs() < 1e-7, "{n}: fitted {got}, truth {v}");
    }
    let row = r.residuals.iter().find(|x| x.quantity == rail_core::analysis::fit::RowKind::CriticalSpeed).expect("row");
    assert!(row.normalized_after.abs() < 1e-6, "{row:?}");
}

/// The bogie's receptance of the frame's lateral motion per unit
/// lateral irregularity at wheelset 1, 100 km/h, at five frequencies
/// (magnitude and phase, `rail_core::frf::receptance` at the truth with
/// k_py -15 %, k_sy +10 %): fitted back to 1e-7.
#[test]
fn synthetic_truth_bogie_receptance() {
    let a = asm(BOGIE, "bogie.toml");
    let p0 = a.parameters(&[]).expect("p");
    let truth = sets(&[("k_py", value(&a, &p0, "k_py") * 0.85), ("k_sy", value(&a, &p0, "k_sy") * 1.1)]);
    let pt = a.parameters(&truth).expect("truth");
    let v = 100.0 / 3.6;
    let mats = a.evaluate(&pt, Some(v)).expect("matrices");
    let c = Output::parse(&a.model, &pt, "b.y").expect("output").dense(a.model.ndof());
    let mut text = String::from(
        "[data]\nname = \"frf\"\nsource = \"synthetic\"\n\n[[frf]]\noutput = \"b.y\"\ninput = \"w1.u\"\nspeed = \"100 km/h\"\npoints = [\n",
    );
    for f in [0.5, 1.5, 3.0, 6.0, 9.0] {
        let h = rail_core::frf::receptance(&mats.m, &mats.c(), &mats.k(), &mats.b, Some(&mats.b_rate), f).expect("H");
        let x: num_complex::Complex64 = c.iter().zip(h.column(0).iter()).map(|(a, b)| b * *a).sum();
        let _ = writeln!(
            text,
            "  {{ frequency = {f}, magnitude = {:e}, sigma = \"3 %\", phase = {:e}, sigma_phase = \"2 deg\" }},",
            x.norm(),
            x.arg()
        );
    }
    text.push_str("]\n");
    let r = fit::run(&a, &data(&text), &options(&["k_py", "k_sy"])).expect("fit");
    assert!(r.converged, "{}", r.stop_reason);
    for (n, v) in &truth {
        let got = fitted(&r, n);
        assert!((got / v - 1.0).abs() < 1e-7, "{n}: fitted {got}, truth {v}");
    }
}

/// Noise of known sigma (0.5 % of each frequency), 200 seeds, the bogie's
/// six natural frequencies, four stiffnesses fitted from starts 10 % off:
/// each parameter's 95 % interval must cover its true value in 95 % of the
/// seeds. For 200 independent seeds the count is binomial(200, 0.95): mean
/// 190, sd 3.08; the test accepts 181..=199 (about +-3 sd; 95 % +- 4.6 %).
/// Measured: see docs/fit.md (the count of each parameter is printed).
#[test]
fn intervals_cover_the_truth_at_95_percent() {
    coverage(200);
}

/// The same with 2000 seeds (sd of the count 9.7 around 1900), run with
/// `cargo test --release -- --ignored coverage_2000`.
#[test]
#[ignore]
fn coverage_2000() {
    coverage(2000);
}

fn coverage(seeds: u64) {
    let a = asm(BOGIE, "bogie.toml");
    let p0 = a.parameters(&[]).expect("p");
    let names = ["k_py", "k_px", "k_sy", "k_sx"];
    let truth: Vec<(String, f64)> = names.iter().map(|n| (n.to_string(), value(&a, &p0, n))).collect();
    let mut covered = [0usize; 4];
    let mut rng = Rng(20240917);
    for seed in 0..seeds {
        let text =
            natural_data(&a, &truth, &[0, 1, 2, 3, 4, 5], &["b.y", "b.yaw", "w1.y", "w1.yaw"], 0.005, Some(&mut rng));
        let d = data(&text);
        let start: Vec<(String, f64)> = truth
            .iter()
            .enumerate()
            .map(|(i, (n, v))| (n.clone(), v * if (seed as usize + i).is_multiple_of(2) { 1.1 } else { 0.9 }))
            .collect();
        let opts = FitOptions { overrides: start, ..options(&names) };
        let r = fit::run(&a, &d, &opts).expect("fit");
        assert!(r.converged, "seed {seed}: {}", r.stop_reason);
        for (i, (n, v)) in truth.iter().enumerate() {
            let p = r.parameters.iter().find(|p| &p.name == n).expect("p");
            let [lo, hi] = p.interval_95_si.unwrap_or_else(|| panic!("seed {seed}: {n} {}", p.status));
            if lo <= *v && *v <= hi {
                covered[i] += 1;
            }
        }
    }
    println!("coverage over {seeds} seeds: {names:?} {covered:?}");
    let mean = 0.95 * seeds as f64;
    let sd = (seeds as f64 * 0.95 * 0.05).sqrt();
    for (n, c) in names.iter().zip(covered) {
        assert!(
            (c as f64 - mean).abs() <= 3.0 * sd,
            "{n}: covered in {c} of {seeds} (expected {mean} +- {:.1})",
            3.0 * sd
        );
    }
}

/// A parameter that moves no measured mode: the restrained wheelset's yaw
/// stiffness when only its lateral mode is measured. Reported not
/// identified, without an interval; the lateral stiffness is identified.
#[test]
fn a_parameter_the_data_cannot_see_is_unidentifiable() {
    let a = asm(RESTRAINED, "wheelset_restrained.toml");
    let p = a.parameters(&[]).expect("p");
    let mats = a.evaluate(&p, None).expect("m");
    let lm = modal::labelled_modes(&a.model, &p, &mats.m, &mats.k_susp).expect("modes");
    let lateral = (0..2).find(|&i| lm.labels[i].contains("lateral")).expect("lateral mode");
    let d = data(&natural_data(&a, &[], &[lateral], &[], 0.01, None));
    let r = fit::run(&a, &d, &options(&["k_y", "k_psi"])).expect("fit");
    let k_psi = &r.parameters[1];
    assert!(!k_psi.identified && k_psi.interval_95_si.is_none() && k_psi.std_dev_si.is_none(), "{k_psi:?}");
    assert_eq!(k_psi.status, "not identified: the data do not depend on it");
    assert_eq!(k_psi.fitted_value_si, k_psi.start_value_si, "an unseen parameter does not move");
    assert!(r.parameters[0].identified);
    assert_eq!(r.identifiability_after.rank, 1);
    assert_eq!(r.identifiability_after.combinations[1].text, "k_psi");
    assert!(!r.identifiability_after.combinations[1].determined);
    assert!(r.about.warnings.iter().any(|w| w.starts_with("k_psi: not identified")), "{:?}", r.about.warnings);
}

/// A pair that enters only as a product: the yaw stiffness 2 k_px l_p^2 of
/// the restrained wheelset, with only its yaw frequency measured. The data
/// determine one combination, k_px l_p^2 (singular vector (1, 2)/sqrt 5 in
/// relative units), and not the orthogonal k_px^2 / l_p; neither parameter
/// is identified alone, and each says through which combination it enters.
#[test]
fn a_product_is_reported_as_one_combination() {
    let a = asm(RESTRAINED, "wheelset_restrained.toml");
    let p = a.parameters(&[]).expect("p");
    let mats = a.evaluate(&p, None).expect("m");
    let lm = modal::labelled_modes(&a.model, &p, &mats.m, &mats.k_susp).expect("modes");
    let yaw = (0..2).find(|&i| lm.labels[i].contains("yaw")).expect("yaw mode");
    let d = data(&natural_data(&a, &sets(&[("k_px", value(&a, &p, "k_px") * 1.1)]), &[yaw], &[], 0.01, None));
    let r = fit::run(&a, &d, &options(&["k_px", "l_p"])).expect("fit");
    let id = &r.identifiability_after;
    assert_eq!(id.rank, 1);
    assert_eq!(id.combinations[0].text, "l_p^2 * k_px");
    assert!(id.combinations[0].determined);
    let c = &id.combinations[0].coefficients;
    assert!((c[0].abs() - 1.0 / 5f64.sqrt()).abs() < 1e-9 && (c[1].abs() - 2.0 / 5f64.sqrt()).abs() < 1e-9, "{c:?}");
    assert_eq!(id.combinations[1].text, "k_px^2 * l_p^-1");
    assert!(!id.combinations[1].determined && id.combinations[1].std_dev_relative.is_none());
    for p in &r.parameters {
        assert!(!p.identified && p.interval_95_si.is_none(), "{p:?}");
        assert_eq!(p.status, "not identified: it enters the data only through l_p^2 * k_px");
    }
    // The product itself is fitted: k_px l_p^2 is 10 % above the start.
    let prod = |k: f64, l: f64| k * l * l;
    let before = prod(r.parameters[0].start_value_si, r.parameters[1].start_value_si);
    let after = prod(r.parameters[0].fitted_value_si, r.parameters[1].fitted_value_si);
    assert!((after / before - 1.1).abs() < 1e-8, "{}", after / before);
}

/// The fit's Jacobian against central differences of its own residuals
/// (`Problem::evaluate` then `Problem::residuals`, the path the LM uses),
/// step 1e-6 in the scaled variables, on the bogie with every kind of
/// measured quantity: natural and damped modes, a receptance (magnitude
/// and phase) at a declared output whose point moves with a varied
/// parameter, the critical speed and the hunting frequency. The varied
/// parameters chain through derived ones: p_d through the Haringx rates,
/// m_axle through the Kalker coefficients (whose partial is itself a
/// central difference), m_w into the inertia J_wz, l_b into the geometry
/// and the output. Tolerance 1e-5 of each row's largest entry: the
/// difference quotient's round-off is about 1e-16 |r| / 1e-6 and the
/// critical speed's Newton root is good to 1e-13 relative.
#[test]
fn jacobian_equals_finite_differences_through_the_fit() {
    let text = format!("{BOGIE}\n[[output]]\nname = \"frame_corner\"\nbody = \"b\"\ndirection = \"y\"\nat = {{ x = \"l_b\", y = \"l_p\" }}\n");
    let a = asm(&text, "bogie_out.toml");
    let d = data(
        r#"[data]
name = "fd"
source = "arbitrary values near the bogie's (the test differentiates the model, not the data)"

[[natural]]
frequency = "2.5 Hz"
sigma = "1 %"
shape = { "w1.y" = 1.0, "w2.y" = 1.0 }

[[natural]]
frequency = "8.8 Hz"
sigma = "1 %"

[[damped]]
speed = "150 km/h"
frequency = "3.5 Hz"
sigma_frequency = "1 %"
damping_ratio = 0.05
sigma_damping = 0.01

[[frf]]
output = "frame_corner"
input = "w1.u"
speed = "100 km/h"
points = [
  { frequency = "1 Hz", magnitude = 0.5, sigma = "5 %", phase = "-10 deg", sigma_phase = "3 deg" },
  { frequency = "3 Hz", magnitude = 0.8, sigma = "5 %", phase = "-60 deg", sigma_phase = "3 deg" },
]

[critical_speed]
speed = "240 km/h"
sigma = "3 %"
hunting_frequency = "3.6 Hz"
sigma_frequency = "2 %"
"#,
    );
    let vary: Vec<String> = ["p_d", "m_axle", "m_w", "l_b", "lambda_e", "k_sy"].iter().map(|s| s.to_string()).collect();
    let prob = Problem::new(&a, &d, &vary, &[], &[], None).expect("problem");
    let x0 = vec![0.0; vary.len()];
    let e = prob.evaluate(&x0).expect("evaluate");
    let (_, jac) = prob.residuals(&e, &x0);
    let h = 1e-6;
    for j in 0..vary.len() {
        let key =
            |e: &rail_core::analysis::fit::Evaluation| e.pairs.iter().map(|p| (p.item, p.mode)).collect::<Vec<_>>();
        let at = |s: f64| {
            let mut x = x0.clone();
            x[j] = s;
            let ex = prob.evaluate(&x).expect("evaluate");
            assert_eq!(key(&ex), key(&e), "the pairing is the same at the difference points");
            prob.residuals(&ex, &x).0
        };
        let fd = (at(h) - at(-h)) / (2.0 * h);
        for i in 0..jac.nrows() {
            let scale = jac.row(i).iter().fold(0.0f64, |m, x| m.max(x.abs()));
            assert!(
                (jac[(i, j)] - fd[i]).abs() <= 1e-5 * scale,
                "row {i} ({}), d/d {}: J = {}, FD = {} (row max {scale})",
                prob.rows[i].name,
                vary[j],
                jac[(i, j)],
                fd[i]
            );
        }
    }
}

/// The model file rewritten with the fitted values: only the varied
/// parameters' lines change, it loads, and it reproduces the fitted
/// frequencies (values written to 9 significant digits: 1e-8 sigma here).
#[test]
fn the_rewritten_model_reproduces_the_fit() {
    let a = asm(BOGIE, "bogie.toml");
    let p0 = a.parameters(&[]).expect("p");
    let truth = sets(&[("k_px", value(&a, &p0, "k_px") * 1.3), ("J_bz", value(&a, &p0, "J_bz") * 0.8)]);
    let d = data(&natural_data(&a, &truth, &[0, 1, 2, 3, 4, 5], &[], 0.005, None));
    let r = fit::run(&a, &d, &options(&["k_px", "J_bz"])).expect("fit");
    let up = fit::updated_model(&a, &d, &r).expect("rewrite");
    assert!(up.reproduction_sigma < 1e-5, "{}", up.reproduction_sigma);
    let changed: Vec<(&str, &str)> = BOGIE.lines().zip(up.text.lines()).filter(|(x, y)| x != y).collect();
    assert_eq!(up.text.lines().count(), BOGIE.lines().count());
    assert_eq!(changed.len(), 2, "{changed:#?}");
    for (old, new) in changed {
        assert!(old.starts_with("k_px = {") || old.starts_with("J_bz = {"), "{old}");
        assert!(new.contains("source = \"rail fit to synthetic.toml (synthetic; synthetic: rail, perturbed parameters): 95 % interval ["), "{new}");
    }
    let m2 = Model::from_str(&up.text, "bogie.fitted.toml").expect("loads");
    let p2 = m2.parameter_values(&[]).expect("values");
    let k = p2[m2.parameter_index("k_px").expect("k_px")];
    assert!((k / truth[0].1 - 1.0).abs() < 1e-8, "{k}");
}

/// Measured data that do not fit the model refer to it: errors at the
/// data file's line and column.
#[test]
fn data_errors_point_into_the_data_file() {
    let a = asm(BOGIE, "bogie.toml");
    let head = "[data]\nname = \"t\"\nsource = \"s\"\n";
    let run = |body: &str| {
        let d = MeasuredData::from_str(&format!("{head}{body}"), "d.toml").expect("parses");
        fit::run(&a, &d, &options(&["k_px"])).expect_err("refused").to_string()
    };
    let e = run("[[natural]]\nfrequency = 2\nsigma = 0.1\nshape = { \"c.y\" = 1 }\n");
    assert!(e.starts_with("d.toml:7:11") && e.contains("output 'c.y'"), "{e}");
    let e = run("[[frf]]\noutput = \"b.y\"\ninput = \"w9\"\nspeed = \"30 km/h\"\npoints = [{ frequency = 1, magnitude = 1, sigma = 0.1 }]\n");
    assert!(e.starts_with("d.toml:6:9") && e.contains("track inputs w1.u, w2.u"), "{e}");
    let e = run("[[frf]]\noutput = \"b.yaw\"\ninput = \"w1\"\nspeed = \"30 km/h\"\npoints = [{ frequency = 1, magnitude = \"1 mm/m\", sigma = 0.1 }]\n");
    assert!(e.starts_with("d.toml:8:11") && e.contains("dimension 1 (a pure number"), "{e}");
    let d = MeasuredData::from_str(&format!("{head}[[natural]]\nfrequency = 2\nsigma = 0.1\n"), "d.toml").expect("d");
    let e = fit::run(&a, &d, &options(&["k_pz"])).expect_err("refused").to_string();
    assert!(e.contains("no parameter 'k_pz'") && e.contains("did you mean"), "{e}");
    let opts = FitOptions { bounds: vec![("k_px".into(), 1.0, 2.0)], ..options(&["k_px"]) };
    let e = fit::run(&a, &d, &opts).expect_err("refused").to_string();
    assert!(e.contains("outside the bounds"), "{e}");
}

/// The interval of an identified parameter is `value +- Z95 sd`, and the
/// profile likelihood agrees with it where the model is nearly linear in
/// the parameter over the interval (0.5 % frequency sigmas, a 95 %
/// half-width of a few %): its delta chi-square = 3.84 ends lie within 5 %
/// of the half-width of the linearized ends.
#[test]
fn intervals_and_the_profile_agree() {
    let a = asm(BOGIE, "bogie.toml");
    let mut rng = Rng(7);
    let d = data(&natural_data(&a, &[], &[0, 1, 2, 3, 4, 5], &[], 0.005, Some(&mut rng)));
    let opts = FitOptions { profile: Some("k_px".into()), profile_points: 13, ..options(&["k_px", "k_sy"]) };
    let r = fit::run(&a, &d, &opts).expect("fit");
    for p in &r.parameters {
        let [lo, hi] = p.interval_95_si.expect("interval");
        let sd = p.std_dev_si.expect("sd");
        assert!(((hi - lo) / 2.0 / (Z95 * sd) - 1.0).abs() < 1e-12);
    }
    let prof = r.profile.as_ref().expect("profile");
    let [lo, hi] = r.parameters[0].interval_95_si.expect("interval");
    let half = (hi - lo) / 2.0;
    let (plo, phi) = (prof.interval_95_si[0].expect("lower end"), prof.interval_95_si[1].expect("upper end"));
    assert!((plo - lo).abs() < 0.05 * half && (phi - hi).abs() < 0.05 * half, "profile [{plo}, {phi}] vs [{lo}, {hi}]");
}

/// The worked example of docs/fit.md: docs/examples/emu17_modal.toml.
/// Synthetic: the natural frequencies and shapes of models/emu17.toml with
/// the parameters of `EXAMPLE_TRUTH` changed, sigma 0.5 % of each frequency,
/// and Gaussian noise of that sigma from `Rng(EXAMPLE_SEED)`.
const EXAMPLE_TRUTH: [(&str, f64); 6] =
    [("J_cz", 0.88), ("J_cx", 1.10), ("k_sy", 1.15), ("J_bz", 0.90), ("k_px", 1.12), ("k_py", 0.92)];
const EXAMPLE_SEED: u64 = 25;
const EXAMPLE_MODES: [usize; 10] = [2, 3, 5, 6, 7, 11, 12, 13, 14, 15];
const EXAMPLE_COORDS: [&str; 8] = ["c.y", "c.roll", "c.yaw", "b1.y", "b1.yaw", "b2.yaw", "w1.y", "w1.yaw"];

fn example_text() -> String {
    let a = asm(EMU17, "emu17.toml");
    let p0 = a.parameters(&[]).expect("p");
    let truth: Vec<(String, f64)> = EXAMPLE_TRUTH.iter().map(|(n, f)| (n.to_string(), value(&a, &p0, n) * f)).collect();
    let body = natural_data_as(
        &a,
        &truth,
        &EXAMPLE_MODES,
        &EXAMPLE_COORDS,
        0.005,
        Some(&mut Rng(EXAMPLE_SEED)),
        Some(&mut Rng(EXAMPLE_SEED + 1)),
    );
    let changes: Vec<String> = EXAMPLE_TRUTH.iter().map(|(n, f)| format!("{n} x {f}")).collect();
    let modes: Vec<String> = EXAMPLE_MODES.iter().map(|m| (m + 1).to_string()).collect();
    let head = format!(
        "# SYNTHETIC measured data for the worked example of docs/fit.md: not a\n\
         # measurement. Computed by rail from models/emu17.toml with\n\
         #   {}\n\
         # (the 'truth'): the natural frequencies of modes {} (`rail modes`\n\
         # numbers) with their shapes at {}\n\
         # (scaled to a largest amplitude of 1), sigma 0.5 % of each frequency,\n\
         # Gaussian noise of that sigma added to the frequencies (SplitMix64 seed\n\
         # {EXAMPLE_SEED}, Box-Muller) and of sd 0.02 to the amplitudes (seed {}),\n\
         # then rounded to 0.1 mHz and 0.001. The labels are the model's at the truth.\n\
         # Regenerated and compared by rail-core/tests/suite/fit.rs\n\
         # (example_data_is_what_the_docs_say).\n",
        changes.join(", "),
        modes.join(", "),
        EXAMPLE_COORDS.join(", "),
        EXAMPLE_SEED + 1
    );
    let body = body.replacen(
        "[data]\nname = \"synthetic\"\nsource = \"synthetic: rail, perturbed parameters\"\n",
        "[data]\nname = \"emu17 synthetic modal test\"\nsource = \"SYNTHETIC: computed by rail from models/emu17.toml with changed parameters and noise (header comment)\"\nmodel = \"emu17\"\n",
        1,
    );
    format!("{head}\n{body}")
}

/// The shipped example data file is exactly what its header says
/// (regenerated here; `cargo test -- --ignored write_example_data` writes it).
#[test]
fn example_data_is_what_the_docs_say() {
    let shipped = include_str!("../../../docs/examples/emu17_modal.toml");
    assert_eq!(shipped, example_text(), "docs/examples/emu17_modal.toml differs from its generator");
}

#[test]
#[ignore]
fn write_example_data() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../docs/examples/emu17_modal.toml");
    std::fs::write(path, example_text()).expect("write");
}
