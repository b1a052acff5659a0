//! Parameter studies: one analysis evaluated over many parameter sets, in
//! parallel on every core (rayon), as a tidy table (one row per variant).
//!
//! A study varies some parameters of a model (`NAME=LO:HI:N` or
//! `NAME=V1,V2,...`, SI units) and leaves the others at the file's values
//! (derived parameters follow, as with `--set`). The variants are
//!
//! * `grid`: the full factorial of every parameter's N values (linearly
//!   spaced from LO to HI inclusive), the last parameter varying fastest;
//! * `lhs`: a Latin hypercube of n points (McKay, Beckman & Conover,
//!   Technometrics 21, 1979): each parameter's range is cut into n equal
//!   strata, each stratum is used once, at a uniformly random point in it,
//!   the strata of different parameters paired by random permutations;
//! * `random`: n independent uniform points in the box.
//!
//! Random numbers come from SplitMix64 (Steele, Lea & Flood, "Fast
//! splittable pseudorandom number generators", OOPSLA 2014) seeded by the
//! user, so a study is reproducible on any machine and thread count (each
//! variant's values are drawn before the parallel evaluation).
//!
//! Each variant is independent: one that fails (a parameter set the model
//! refuses, no creep, an unstable speed for a response) is reported in its
//! row with NaN results and the message, and the study goes on.

use crate::assemble::Assembler;
use crate::modal;
use crate::response::{self, Formula, GridSpec, InputGeometry, Method, Output};
use crate::sensitivity;
use crate::stability::{self, Verdict};
use crate::track::TrackSpectrum;
use rayon::prelude::*;

/// Errors in a study's definition (not in one variant).
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum StudyError {
    /// A `--vary` spec that does not parse or names no parameter.
    #[error("--vary '{spec}': {message}")]
    Vary {
        /// The spec as given.
        spec: String,
        /// What was expected.
        message: String,
    },
    /// A sampling that cannot be done (no parameter, n = 0, too many variants).
    #[error("{0}")]
    Plan(String),
}

/// One varied parameter.
#[derive(Clone, Debug, PartialEq)]
pub struct Vary {
    /// The model parameter's name.
    pub name: String,
    /// The grid values (for `grid`), ascending as given.
    pub values: Vec<f64>,
    /// The range [lo, hi] that `lhs` and `random` sample.
    pub range: (f64, f64),
}

/// Largest number of variants a study may have (a typo such as `:2000000`
/// would otherwise run for days).
pub const MAX_VARIANTS: usize = 1_000_000;

impl Vary {
    /// Parses `NAME=LO:HI:N` (N >= 1 values, linearly spaced, LO and HI
    /// included) or `NAME=V1,V2,...`, and checks the name against the model.
    pub fn parse(spec: &str, asm: &Assembler) -> Result<Vary, StudyError> {
        let err = |m: String| StudyError::Vary { spec: spec.to_string(), message: m };
        let (name, rhs) = spec.split_once('=').ok_or_else(|| err("expected NAME=LO:HI:N or NAME=V1,V2,...".into()))?;
        let name = name.trim();
        if asm.model.parameter_index(name).is_none() {
            let names: Vec<&str> = asm.model.parameters.iter().map(|p| p.name.as_str()).collect();
            let hint = crate::model::did_you_mean(name, &names);
            return Err(err(format!("model '{}' has no parameter '{name}'{hint}", asm.model.name)));
        }
        // Each value as `--set` takes it: SI, or with a unit of the
        // parameter's dimension (500kN/m).
        let num = |t: &str| {
            let x: f64 = asm.model.parameter_value_of(name, t).map_err(|m| err(format!("'{}': {m}", t.trim())))?;
            if x.is_finite() {
                Ok(x)
            } else {
                Err(err(format!("'{t}' is not finite")))
            }
        };
        let values: Vec<f64> = if rhs.contains(':') {
            let parts: Vec<&str> = rhs.split(':').collect();
            if parts.len() != 3 {
                return Err(err("a range is LO:HI:N, e.g. 2e5:2e6:20".into()));
            }
            let (lo, hi) = (num(parts[0])?, num(parts[1])?);
            let n: usize =
                parts[2].trim().parse().ok().filter(|&n| (1..=MAX_VARIANTS).contains(&n)).ok_or_else(|| {
                    err(format!("N = '{}' must be a whole number from 1 to {MAX_VARIANTS}", parts[2]))
                })?;
            if n == 1 {
                vec![lo]
            } else {
                (0..n).map(|i| lo + (hi - lo) * i as f64 / (n - 1) as f64).collect()
            }
        } else {
            rhs.split(',').map(num).collect::<Result<_, _>>()?
        };
        let lo = values.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        Ok(Vary { name: name.to_string(), values, range: (lo, hi) })
    }
}

/// How the variants are chosen (module docs).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Sampling {
    /// Full factorial of the grid values.
    Grid,
    /// Latin hypercube of `n` points.
    Lhs {
        /// Number of points.
        n: usize,
        /// Seed of the random numbers.
        seed: u64,
    },
    /// `n` uniform random points.
    Random {
        /// Number of points.
        n: usize,
        /// Seed of the random numbers.
        seed: u64,
    },
}

/// SplitMix64: a 64-bit state advanced by the golden-ratio increment,
/// output through two xor-shift-multiply rounds (module docs).
struct SplitMix64(u64);

impl SplitMix64 {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform in [0, 1) with 53 random bits.
    fn uniform(&mut self) -> f64 {
        (self.next() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }
    /// Uniform integer in 0..=k (k small: the modulo bias is below 2^-40).
    fn below_or_equal(&mut self, k: usize) -> usize {
        (self.next() % (k as u64 + 1)) as usize
    }
}

/// The parameter values of every variant (rows, in the order of `varies`).
pub fn plan(varies: &[Vary], sampling: Sampling) -> Result<Vec<Vec<f64>>, StudyError> {
    if varies.is_empty() {
        return Err(StudyError::Plan("a study needs at least one --vary NAME=LO:HI:N".into()));
    }
    for (i, v) in varies.iter().enumerate() {
        if varies[..i].iter().any(|w| w.name == v.name) {
            return Err(StudyError::Plan(format!("parameter '{}' is varied twice", v.name)));
        }
    }
    let lerp = |v: &Vary, t: f64| v.range.0 + (v.range.1 - v.range.0) * t;
    match sampling {
        Sampling::Grid => {
            let total = varies.iter().try_fold(1usize, |acc, v| acc.checked_mul(v.values.len()));
            let total = total.filter(|&t| t <= MAX_VARIANTS).ok_or_else(|| {
                StudyError::Plan(format!("the grid has more than {MAX_VARIANTS} variants: use fewer points"))
            })?;
            Ok((0..total)
                .map(|mut k| {
                    let mut row = vec![0.0; varies.len()];
                    for (j, v) in varies.iter().enumerate().rev() {
                        row[j] = v.values[k % v.values.len()];
                        k /= v.values.len();
                    }
                    row
                })
                .collect())
        }
        Sampling::Lhs { n, seed } | Sampling::Random { n, seed } => {
            if !(1..=MAX_VARIANTS).contains(&n) {
                return Err(StudyError::Plan(format!("--n must be from 1 to {MAX_VARIANTS}, got {n}")));
            }
            let mut rng = SplitMix64(seed);
            let mut rows = vec![vec![0.0; varies.len()]; n];
            for (j, v) in varies.iter().enumerate() {
                if matches!(sampling, Sampling::Random { .. }) {
                    rows.iter_mut().for_each(|r| r[j] = lerp(v, rng.uniform()));
                    continue;
                }
                // Fisher-Yates shuffle of the strata 0..n.
                let mut strata: Vec<usize> = (0..n).collect();
                for i in (1..n).rev() {
                    strata.swap(i, rng.below_or_equal(i));
                }
                for (r, s) in rows.iter_mut().zip(strata) {
                    r[j] = lerp(v, (s as f64 + rng.uniform()) / n as f64);
                }
            }
            Ok(rows)
        }
    }
}

/// The response part of an `rms` study: everything but the parameters.
#[derive(Clone, Debug)]
pub struct RmsSpec {
    /// Output spec ([`Output::parse`]), parsed per variant (a point output
    /// moves with the body's cg when a geometry parameter is varied).
    pub output: String,
    /// Track irregularity spectrum.
    pub spectrum: TrackSpectrum,
    /// Frequency grid.
    pub grid: GridSpec,
    /// Exact or the paper's combination.
    pub formula: Formula,
    /// Modal or dense receptances.
    pub method: Method,
    /// Speed [m/s].
    pub speed: f64,
}

/// What each variant computes.
#[derive(Clone, Debug)]
pub enum Of {
    /// The hunting critical speed on a speed grid [m/s], bisected to a
    /// tolerance [m/s] (as `rail stability`).
    CriticalSpeed {
        /// Speed grid [m/s].
        speeds: Vec<f64>,
        /// Width of the final bisection bracket [m/s].
        tolerance: f64,
    },
    /// The natural frequencies of (M, K_suspension).
    Modes,
    /// RMS response and ride indices at one speed.
    Rms(Box<RmsSpec>),
}

/// A study: what to compute, over which parameters, from which base.
#[derive(Clone, Debug)]
pub struct Study {
    /// The analysis of each variant.
    pub of: Of,
    /// The varied parameters.
    pub varies: Vec<Vary>,
    /// Overrides applied to every variant before the varied values
    /// (`--set`); a varied parameter wins over a base override.
    pub base: Vec<(String, f64)>,
    /// Also the derivatives of the first quantity with respect to each
    /// varied parameter (exact symbolic sensitivities, [`crate::sensitivity`]).
    pub gradient: bool,
}

/// One row of the table.
#[derive(Clone, Debug, PartialEq)]
pub struct Row {
    /// The varied parameters' values, in the order of [`StudyResult::parameters`].
    pub values: Vec<f64>,
    /// The results, in the order of [`StudyResult::quantities`] (NaN if
    /// this variant failed or the quantity does not exist, e.g. no
    /// critical speed on the grid).
    pub results: Vec<f64>,
    /// Why the variant has no result, if it has none.
    pub note: Option<String>,
}

/// A finished study.
#[derive(Clone, Debug, PartialEq)]
pub struct StudyResult {
    /// Varied parameter names.
    pub parameters: Vec<String>,
    /// Result column names with their units, e.g. `critical_speed_m_s`.
    pub quantities: Vec<String>,
    /// The SI unit of each varied parameter (`N/m`), from its declared
    /// dimension; empty where the model declares no unit.
    pub parameter_units: Vec<String>,
    /// The SI unit of each result column (`Hz`, `m/s`, `-`).
    pub quantity_units: Vec<String>,
    /// One row per variant, in plan order.
    pub rows: Vec<Row>,
}

/// The SI unit of each column of [`quantities`] (same order): the
/// parameters' units from their declared dimensions, the RMS units from the
/// output's kind (m or rad), a gradient in result unit per parameter unit.
fn quantity_units(asm: &Assembler, of: &Of, gradient: bool, parameter_units: &[String]) -> Vec<String> {
    let mut u: Vec<String> = match of {
        Of::CriticalSpeed { .. } => vec!["m/s".into(), "Hz".into()],
        Of::Modes => vec!["Hz".into(); asm.model.ndof()],
        Of::Rms(spec) => {
            let rotation = asm
                .parameters(&[])
                .ok()
                .and_then(|p| Output::parse(&asm.model, &p, &spec.output).ok())
                .is_some_and(|o| o.rotation);
            let (d, a) = if rotation { ("rad", "rad/s^2") } else { ("m", "m/s^2") };
            vec![d.into(), a.into(), "m/s^2".into(), "-".into()]
        }
    };
    if gradient {
        let first = u[0].clone();
        u.extend(parameter_units.iter().map(|pu| {
            if pu.is_empty() {
                format!("{first} per unit")
            } else {
                format!("{first}/({pu})")
            }
        }));
    }
    u
}

/// The result columns of a study of `of` (`gradient`: the derivatives of
/// the first quantity with respect to each varied parameter follow).
pub fn quantities(asm: &Assembler, of: &Of, varies: &[Vary], gradient: bool) -> Vec<String> {
    let mut q: Vec<String> = match of {
        Of::CriticalSpeed { .. } => vec!["critical_speed_m_s".into(), "hunting_frequency_hz".into()],
        Of::Modes => (1..=asm.model.ndof()).map(|i| format!("f{i}_hz")).collect(),
        Of::Rms(_) => {
            vec!["rms_displacement".into(), "rms_acceleration".into(), "a_w_m_s2".into(), "sperling_wz".into()]
        }
    };
    if gradient {
        let first = q[0].clone();
        q.extend(varies.iter().map(|v| format!("d_{first}_d_{}", v.name)));
    }
    q
}

/// One variant: the base parameter set with `values` of the varied
/// parameters overridden.
fn evaluate(asm: &Assembler, study: &Study, values: &[f64]) -> Result<Vec<f64>, String> {
    let (of, varies, gradient) = (&study.of, &study.varies, study.gradient);
    let mut overrides = study.base.clone();
    overrides.extend(varies.iter().zip(values).map(|(v, &x)| (v.name.clone(), x)));
    let p = asm.parameters(&overrides).map_err(|e| e.to_string())?;
    let mut out = Vec::new();
    let mut grad = vec![f64::NAN; varies.len()];
    let index = |v: &Vary| asm.model.parameter_index(&v.name).unwrap_or(usize::MAX);
    match of {
        Of::CriticalSpeed { speeds, tolerance } => {
            // With gradients the bracket is narrowed 1000 times, as `rail
            // sensitivity` does, so that the derivative is taken at Re = 0.
            let tol = if gradient { tolerance * 1e-3 } else { *tolerance };
            let r = stability::root_locus(
                asm,
                &p,
                speeds,
                &stability::StabilityCriterion::with_speed_tolerance(tol),
                &mut |_, _| {},
            )
            .map_err(|e| e.to_string())?;
            let (vc, fh) = match r.verdict {
                Verdict::Critical { speed, .. } => (speed, r.hunting.as_ref().map(|h| h.frequency_hz)),
                _ => (f64::NAN, None),
            };
            out.extend([vc, fh.unwrap_or(f64::NAN)]);
            if gradient && vc.is_finite() {
                let s = sensitivity::critical_speed_sensitivities(asm, &p, &r).map_err(|e| e.to_string())?;
                grad = varies.iter().map(|v| s.derivative.get(index(v)).copied().unwrap_or(f64::NAN)).collect();
            }
        }
        Of::Modes => {
            let mats = asm.evaluate(&p, None).map_err(|e| e.to_string())?;
            let m = modal::natural_modes(&mats.m, &mats.k_susp).map_err(|e| e.to_string())?;
            out.extend(m.frequencies_hz());
            if gradient {
                let s = sensitivity::frequency_sensitivities(asm, &p).map_err(|e| e.to_string())?;
                if let Some(first) = s.iter().find(|f| f.mode == 0) {
                    grad = varies.iter().map(|v| first.derivative.get(index(v)).copied().unwrap_or(f64::NAN)).collect();
                }
            }
        }
        Of::Rms(spec) => {
            let geometry = InputGeometry::from_model(&asm.model, &p).map_err(|e| e.to_string())?;
            let output = Output::parse(&asm.model, &p, &spec.output).map_err(|e| e.to_string())?;
            let setup = response::ModelSetup {
                asm,
                params: &p,
                geometry: &geometry,
                output: &output,
                spectrum: &spec.spectrum,
                grid: spec.grid,
                formula: spec.formula,
                method: spec.method,
            };
            let r = response::analyze_model(&setup, spec.speed).map_err(|e| e.to_string())?;
            let axis = crate::comfort::RideAxis::of(output.direction)?;
            let ri = crate::comfort::ride_indices(axis, &r.psd.f_hz, &r.psd.acceleration());
            let wz = ri.wz.ok_or_else(|| axis.sperling_factor().err().unwrap_or_default())?;
            out.extend([r.rms.displacement, r.rms.acceleration, ri.a_w, wz]);
        }
    }
    if gradient {
        out.extend(grad);
    }
    Ok(out)
}

/// Runs every variant of `plan` in parallel on rayon's current pool (all
/// cores unless the caller installs a smaller pool); `progress` is called
/// once per finished variant, from the worker threads.
pub fn run(asm: &Assembler, study: &Study, plan: &[Vec<f64>], progress: &(dyn Fn() + Sync)) -> StudyResult {
    let quantities = quantities(asm, &study.of, &study.varies, study.gradient);
    let width = quantities.len();
    let rows = plan
        .par_iter()
        .map(|values| {
            let r = evaluate(asm, study, values);
            progress();
            match r {
                Ok(results) => Row { values: values.clone(), results, note: None },
                Err(e) => Row { values: values.clone(), results: vec![f64::NAN; width], note: Some(e) },
            }
        })
        .collect();
    let parameter_units: Vec<String> = study
        .varies
        .iter()
        .map(|v| {
            asm.model
                .parameters
                .iter()
                .find(|p| p.name == v.name)
                .and_then(|p| p.dimension)
                .map_or(String::new(), |d| d.to_string())
        })
        .collect();
    let quantity_units = quantity_units(asm, &study.of, study.gradient, &parameter_units);
    StudyResult {
        parameters: study.varies.iter().map(|v| v.name.clone()).collect(),
        quantities,
        parameter_units,
        quantity_units,
        rows,
    }
}

impl StudyResult {
    /// The result column [`StudyResult::plot`] draws: the first that is
    /// not a round-off zero in every row (its largest magnitude above 1e-9
    /// of the table's largest: the rigid-body modes of a free vehicle in
    /// `--of modes` come out at 0 or near 1e-13 Hz) and that varies over
    /// the study (a spread above 1e-9 of its magnitude: a mode the varied
    /// parameter does not touch is constant to round-off); failing that the
    /// first that is not a round-off zero, and the first column when all are.
    pub fn plotted(&self) -> usize {
        let stats: Vec<(f64, f64, f64)> = (0..self.quantities.len())
            .map(|j| {
                self.rows
                    .iter()
                    .filter_map(|r| r.results.get(j))
                    .filter(|x| x.is_finite())
                    .fold((0.0f64, f64::INFINITY, f64::NEG_INFINITY), |(m, lo, hi), &x| {
                        (m.max(x.abs()), lo.min(x), hi.max(x))
                    })
            })
            .collect();
        let top = stats.iter().map(|s| s.0).fold(0.0f64, f64::max);
        let nonzero = |s: &(f64, f64, f64)| s.0 > 1e-9 * top;
        stats
            .iter()
            .position(|s| nonzero(s) && s.2 - s.1 > 1e-9 * s.0)
            .or_else(|| stats.iter().position(nonzero))
            .unwrap_or(0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::Model;

    fn coach() -> Assembler {
        Assembler::new(Model::from_str(crate::models::EMU17_PAPER, "emu17_paper.toml").expect("model")).expect("asm")
    }

    #[test]
    fn vary_specs() {
        let asm = coach();
        let name = asm.model.parameters[0].name.clone();
        let v = Vary::parse(&format!("{name}=1:2:3"), &asm).expect("range");
        assert_eq!(v.values, vec![1.0, 1.5, 2.0]);
        let v = Vary::parse(&format!("{name}=3,1"), &asm).expect("list");
        assert_eq!((v.values.clone(), v.range), (vec![3.0, 1.0], (1.0, 3.0)));
        let e = Vary::parse("nonexistent=1:2:3", &asm).unwrap_err().to_string();
        assert!(e.contains("no parameter 'nonexistent'"), "{e}");
        assert!(Vary::parse(&format!("{name}=1:2:0"), &asm).unwrap_err().to_string().contains("whole number"));
        assert!(Vary::parse(&format!("{name}=1:x:3"), &asm)
            .unwrap_err()
            .to_string()
            .contains("does not start with a number"));
        // Values take units as --set does: 19.8 t = 19800 kg (m_c is kg).
        let v = Vary::parse("m_c=19.8t:20t:2", &asm).expect("tonnes");
        assert_eq!(v.values, vec![19800.0, 20000.0]);
        let e = Vary::parse("m_c=1N/m,2N/m", &asm).unwrap_err().to_string();
        assert!(e.contains("dimension"), "{e}");
    }

    fn vary(name: &str, lo: f64, hi: f64, n: usize) -> Vary {
        let values = (0..n).map(|i| lo + (hi - lo) * i as f64 / (n.max(2) - 1) as f64).collect();
        Vary { name: name.into(), values, range: (lo, hi) }
    }

    #[test]
    fn grid_is_the_full_factorial_last_fastest() {
        let rows = plan(&[vary("a", 0.0, 1.0, 2), vary("b", 10.0, 30.0, 3)], Sampling::Grid).expect("plan");
        assert_eq!(rows.len(), 6);
        assert_eq!(rows[0], vec![0.0, 10.0]);
        assert_eq!(rows[1], vec![0.0, 20.0]);
        assert_eq!(rows[3], vec![1.0, 10.0]);
        assert!(plan(&[vary("a", 0.0, 1.0, 2), vary("a", 0.0, 1.0, 2)], Sampling::Grid).is_err());
        assert!(plan(&[], Sampling::Grid).is_err());
    }

    /// Latin hypercube: every one of the n strata of every parameter holds
    /// exactly one point; the same seed gives the same plan.
    #[test]
    fn latin_hypercube_fills_every_stratum_once() {
        let vs = [vary("a", 0.0, 1.0, 2), vary("b", -5.0, 5.0, 2)];
        let n = 50;
        let rows = plan(&vs, Sampling::Lhs { n, seed: 7 }).expect("lhs");
        for (j, v) in vs.iter().enumerate() {
            let mut hits = vec![0; n];
            for r in &rows {
                let t = (r[j] - v.range.0) / (v.range.1 - v.range.0);
                hits[((t * n as f64) as usize).min(n - 1)] += 1;
            }
            assert!(hits.iter().all(|&h| h == 1), "{}: {hits:?}", v.name);
        }
        assert_eq!(rows, plan(&vs, Sampling::Lhs { n, seed: 7 }).expect("again"));
        assert_ne!(rows, plan(&vs, Sampling::Lhs { n, seed: 8 }).expect("other seed"));
        let rnd = plan(&vs, Sampling::Random { n, seed: 1 }).expect("random");
        assert!(rnd.iter().all(|r| (0.0..1.0).contains(&r[0]) && (-5.0..5.0).contains(&r[1])));
    }

    /// The first SplitMix64 outputs for seed 1234567, from the reference C
    /// implementation (splitmix64.c by S. Vigna, public domain).
    #[test]
    fn splitmix64_reference_values() {
        let mut g = SplitMix64(1234567);
        assert_eq!(g.next(), 6457827717110365317);
        assert_eq!(g.next(), 3203168211198807973);
    }

    /// The natural frequencies of a grid of two parameters equal those of
    /// the same parameter sets run one by one, in plan order, whatever the
    /// thread count; a refused parameter set gives a NaN row with a note.
    #[test]
    fn parallel_rows_equal_serial_ones() {
        let asm = coach();
        let name = asm.model.parameters.iter().find(|p| p.name.starts_with('k')).expect("a stiffness").name.clone();
        let p0 = asm.parameters(&[]).expect("p")[asm.model.parameter_index(&name).expect("idx")];
        let vs = vec![vary(&name, 0.5 * p0, 2.0 * p0, 4)];
        let mut rows = plan(&vs, Sampling::Grid).expect("plan");
        rows.push(vec![f64::NAN]);
        let count = std::sync::atomic::AtomicUsize::new(0);
        let study = Study { of: Of::Modes, varies: vs, base: vec![], gradient: false };
        let r = run(&asm, &study, &rows, &|| {
            count.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        });
        assert_eq!(count.into_inner(), 5);
        for (row, values) in r.rows.iter().zip(&rows).take(4) {
            let p = asm.parameters(&[(name.clone(), values[0])]).expect("p");
            let mats = asm.evaluate(&p, None).expect("mats");
            let f = modal::natural_modes(&mats.m, &mats.k_susp).expect("modes").frequencies_hz();
            assert_eq!(row.results, f);
        }
        assert!(r.rows[4].results.iter().all(|x| x.is_nan()));
        assert!(r.rows[4].note.as_deref().unwrap_or("").contains("not finite"), "{:?}", r.rows[4].note);
    }

    /// The study plot of shipped emu17 (free laterally on its suspension:
    /// rigid-body modes of (M, K_susp) at round-off frequencies) skips the
    /// round-off columns and labels both axes with units: the parameter's
    /// declared dimension and Hz.
    #[test]
    fn plotted_column_skips_rigid_body_modes_and_units_are_known() {
        let asm = Assembler::new(Model::from_str(crate::models::EMU17, "emu17.toml").expect("model")).expect("asm");
        let vs = vec![vary("k_px", 2e5, 2e6, 3)];
        let rows = plan(&vs, Sampling::Grid).expect("plan");
        let study = Study { of: Of::Modes, varies: vs, base: vec![], gradient: false };
        let r = run(&asm, &study, &rows, &|| {});
        let j = r.plotted();
        let top = r.rows.iter().flat_map(|row| row.results.iter().copied()).fold(0.0f64, f64::max);
        for row in &r.rows {
            assert!(row.results[j] > 1e-3, "the plotted mode is elastic: {row:?}");
        }
        // Every skipped column is a round-off zero or constant to round-off
        // (f3, the car's lateral mode on the secondary, does not depend on
        // the primary's k_px), and the plotted one varies.
        let spread = |k: usize| {
            let v: Vec<f64> = r.rows.iter().map(|row| row.results[k]).collect();
            let (lo, hi) = v.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| (a.min(x), b.max(x)));
            (hi - lo, lo.abs().max(hi.abs()))
        };
        for k in 0..j {
            let (d, m) = spread(k);
            assert!(m < 1e-9 * top || d <= 1e-9 * m, "column {k} skipped: spread {d} of {m}");
        }
        let (d, m) = spread(j);
        assert!(d > 1e-3 * m, "the plotted column varies: {d} of {m}");
        assert!(j > 0, "emu17 has rigid-body modes on its suspension");
        assert_eq!(r.quantity_units.len(), r.quantities.len());
        assert_eq!(r.parameter_units, vec!["N/m".to_string()]);
    }
}
