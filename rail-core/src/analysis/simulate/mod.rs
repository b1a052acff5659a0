//! Time-domain simulation of a model on a synthesized track.
//!
//! * [`discretize`]: exact discretization (matrix exponential, first-order
//!   hold) of `x' = A x + G u + G_rate u'`;
//! * [`linear`]: the stepping loop (generic over nalgebra dimensions, so
//!   the fixed-size generated path and the dynamic path share it) and the
//!   output equation for displacement, velocity and acceleration;
//! * this module: [`simulate_linear`], one call from a model's matrices, a
//!   [`TrackRecord`] and a speed to the time histories.
//!
//! # Start: the periodic steady state
//!
//! A synthesized record is periodic ([`crate::inputs::synthesis`]), and so
//! is the input at every wheelset. The simulation starts by default in the
//! exact periodic steady state of the discrete system, from the record's
//! harmonics ([`linear::periodic_state_from_harmonics`]) or, when `Phi`'s
//! eigenvectors are ill-conditioned, as `x_0 = (I - Phi^P)^-1 x_P`, `x_P`
//! the state reached after one period `P` from rest
//! ([`linear::Stepper::periodic_state`]): there is no transient
//! to discard, even for the coach's bogie-roll mode with zeta = 2e-5, whose
//! transient would outlast any practical record. The time average of a
//! squared output over one period is then exactly the sum over the
//! harmonics of `|H(f_m)|^2 |c_m|^2 / 2`, the discrete counterpart of the
//! spectral RMS of `response`. Models with a rigid-body mode have no such
//! state (`I - Phi^P` is singular); they start at rest, and the result says
//! so.

pub mod continuation;
pub mod discretize;
pub mod elements;
pub mod job;
pub mod linear;
pub mod nonlinear;
pub mod whole_track;

use crate::damped::DampedError;
use crate::inputs::synthesis::{SynthesisError, TrackRecord, WheelsetInputs};
use crate::response::{InputGeometry, Output, ResponseError, System};
use crate::statespace::{Plant, StateSpaceError};
use discretize::first_order_hold;
use linear::{Channel, OutputMap, Quantity, Stepper};
use nalgebra::allocator::Allocator;
use nalgebra::{DefaultAllocator, Dim, Dyn};

/// Errors of the simulation; every message says what was expected.
#[derive(Debug, thiserror::Error)]
pub enum SimulationError {
    #[error("simulation: {0}")]
    /// Invalid request (what was expected is in the message).
    Spec(String),
    #[error("simulation: {0}; the nonlinear contact (--nonlinear) bounds the motion")]
    /// The linear system is not asymptotically stable at the requested
    /// speed ([`crate::response::check_stable`]), so its response grows
    /// without bound.
    Unstable(#[source] ResponseError),
    #[error("simulation: non-finite values in {0}")]
    /// Non-finite numbers where finite ones were expected.
    NonFinite(String),
    #[error("simulation: no periodic steady state: {0}")]
    /// The periodic steady state does not exist.
    NoPeriodicState(String),
    #[error("state matrix: {0}")]
    /// The state matrix could not be formed.
    Damped(#[from] DampedError),
    #[error("{0}")]
    /// A comfort evaluation of the records failed.
    Comfort(#[from] crate::comfort_time::ComfortError),
    #[error("linear critical speed: {0}")]
    /// The linear stability sweep beside the ramp failed.
    Stability(#[from] Box<crate::stability::StabilityError>),
    #[error("{0}")]
    /// The model's matrices could not be evaluated.
    Model(#[from] crate::model::ModelError),
    #[error("{0}")]
    /// The first-order form could not be formed.
    StateSpace(#[from] StateSpaceError),
    #[error("{0}")]
    /// The track record could not be synthesized.
    Synthesis(#[from] SynthesisError),
    #[error("{0}")]
    /// A response-module error (outputs, geometry).
    Response(#[from] ResponseError),
}

/// How the simulation starts.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Start {
    /// The exact periodic steady state for the periodic input (module docs).
    Periodic,
    /// At rest, `x_0 = 0` (a transient follows).
    Rest,
}

/// What to simulate besides the system.
#[derive(Clone, Copy, Debug)]
pub struct LinearRequest<'a> {
    /// The outputs (DOFs or body points); each gives three channels.
    pub outputs: &'a [Output],
    /// The track (its step `ds` and the speed fix the time step `ds / v`).
    pub record: &'a TrackRecord,
    /// Running speed [m/s].
    pub speed_m_s: f64,
    /// Samples to return; `None`: one period of the record.
    pub steps: Option<usize>,
    /// How to start.
    pub start: Start,
}

/// Time histories of the output channels.
#[derive(Clone, Debug, PartialEq)]
pub struct TimeHistory {
    /// Running speed [m/s].
    pub speed_m_s: f64,
    /// Time step [s]; sample k is at `t = k h`, the leading wheelset at
    /// track position `v t`.
    pub step_s: f64,
    /// The channels, three per output.
    pub channels: Vec<Channel>,
    /// `data[channel][k]`, SI units as in `channels`.
    pub data: Vec<Vec<f64>>,
    /// The inputs at every wheelset.
    pub inputs: WheelsetInputs,
    /// How the run started (the request's start, or `Rest` if the periodic
    /// state does not exist; see `note`).
    pub start: Start,
    /// Why the start differs from the request, if it does.
    pub note: Option<String>,
}

impl TimeHistory {
    /// Number of samples.
    pub fn len(&self) -> usize {
        self.data.first().map_or(0, |d| d.len())
    }

    /// `true` when there are no samples.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The samples of `output`'s `quantity`, if it was simulated.
    pub fn channel(&self, output: &str, quantity: Quantity) -> Option<&[f64]> {
        self.channels.iter().position(|c| c.output == output && c.quantity == quantity).map(|i| self.data[i].as_slice())
    }

    /// Root mean square of a sample series.
    pub fn rms(x: &[f64]) -> f64 {
        (x.iter().map(|v| v * v).sum::<f64>() / x.len().max(1) as f64).sqrt()
    }
}

/// The linear simulation on the dynamic path ([`simulate_linear_with`] with
/// `Dyn` dimensions).
pub fn simulate_linear(
    sys: &System,
    geometry: &InputGeometry,
    req: &LinearRequest,
) -> Result<TimeHistory, SimulationError> {
    simulate_linear_with(sys, geometry, req, Dyn(sys.nstate()), Dyn(sys.ninput()))
}

/// Simulates `sys` (`M q'' + C q' + K q = B u + B_rate u'` at the request's
/// speed) on the request's track, stepping with a `Stepper<S, I>` (`s`, `i`:
/// `Dyn(2n)`, `Dyn(inputs)`, or `Const` for a compiled-in model).
pub fn simulate_linear_with<S: Dim, I: Dim>(
    sys: &System,
    geometry: &InputGeometry,
    req: &LinearRequest,
    s: S,
    i: I,
) -> Result<TimeHistory, SimulationError>
where
    DefaultAllocator: Allocator<S, S>,
{
    let v = req.speed_m_s;
    if !(v.is_finite() && v > 0.0) {
        return Err(SimulationError::Spec(format!("speed {v} m/s: expected a finite speed > 0")));
    }
    if geometry.behind.len() != sys.ninput() {
        return Err(SimulationError::Spec(format!(
            "{} input positions for a system with {} inputs",
            geometry.behind.len(),
            sys.ninput()
        )));
    }
    let period = req.record.samples;
    let steps = req.steps.unwrap_or(period);
    if steps == 0 {
        return Err(SimulationError::Spec("0 samples requested: expected at least 1".into()));
    }
    let h = req.record.spec.step_m / v;
    let ss = Plant::from_system(sys)?;
    let disc = first_order_hold(&ss, h)?;
    let map = OutputMap::new(req.outputs, &ss)?;
    let stepper = Stepper::new(&disc, &map, s, i)?;
    let inputs = WheelsetInputs::new(req.record, geometry, v, steps.max(period + 1))?;
    let (x0, start, note) = match req.start {
        Start::Rest => (vec![0.0; ss.nstate()], Start::Rest, None),
        Start::Periodic => match periodic_state(&stepper, &disc, req.record, geometry, &inputs, period) {
            Ok(x) => (x, Start::Periodic, None),
            Err(SimulationError::NoPeriodicState(m)) => {
                (vec![0.0; ss.nstate()], Start::Rest, Some(format!("started at rest: {m}")))
            }
            Err(e) => return Err(e),
        },
    };
    let nc = stepper.nchannel();
    let mut out = vec![0.0; steps * nc];
    stepper.run(&x0, &inputs.u, &inputs.du, steps, Some(&mut out))?;
    let data = (0..nc).map(|c| (0..steps).map(|k| out[k * nc + c]).collect()).collect();
    Ok(TimeHistory { speed_m_s: v, step_s: h, channels: map.channels, data, inputs, start, note })
}

/// The periodic steady state at sample 0 (the record's period is the
/// inputs' period): from the record's harmonics
/// ([`linear::periodic_state_from_harmonics`]) when `Phi` has a
/// well-conditioned eigenvector basis, else by the time-domain solve over
/// one period ([`linear::Stepper::periodic_state`]).
fn periodic_state<S: Dim, I: Dim>(
    stepper: &Stepper<S, I>,
    disc: &discretize::Discrete,
    record: &TrackRecord,
    geometry: &InputGeometry,
    inputs: &WheelsetInputs,
    period: usize,
) -> Result<Vec<f64>, SimulationError>
where
    DefaultAllocator: Allocator<S, S>,
{
    let driven = crate::inputs::synthesis::driven_inputs(geometry);
    let harmonics = record.harmonic_indices();
    match linear::periodic_state_from_harmonics(disc, harmonics, record.samples, record.period_m(), &driven) {
        Some(x) => Ok(x),
        None => stepper.periodic_state(&inputs.u, &inputs.du, period),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::inputs::synthesis::{Amplitudes, SynthesisSpec};
    use crate::track::TrackSpectrum;
    use nalgebra::Const;
    use num_complex::Complex64;
    use std::f64::consts::PI;

    use crate::test_models::coach;

    /// The periodic steady state on the coach (30 km/h, 35 harmonics over
    /// 0.42-2.5 Hz, h = 1 ms) equals, sample by sample over a whole
    /// period, the frequency-domain steady state
    /// `y(t) = Re sum_m (sum_i alpha_i(f_m) e^{-i w_m tau_i}) c_m e^{i w_m t}`
    /// with the dense receptances of `response` (acceleration: times
    /// `-w_m^2`). The only difference is the hold: `(w h)^2 / 12 = 2e-5` of
    /// the highest harmonic, so the tolerance is 1e-4 of the RMS. The
    /// fixed-size stepper gives the same numbers to 1e-12.
    /// The paper coach at `kmh` on 16384 samples (h = 1 ms) of the ERRI
    /// high-level alignment in the wavenumber `band` [cycles/m], with
    /// deterministic amplitudes: `(asm, p, v [m/s], system, geometry, record)`.
    fn coach_on_record(
        kmh: f64,
        band: (f64, f64),
        seed: u64,
    ) -> (crate::assemble::Assembler, Vec<f64>, f64, System, InputGeometry, TrackRecord) {
        let (asm, p) = coach();
        let v = kmh / 3.6;
        let sys = asm.system_at(&p, v).expect("mats");
        let geo = InputGeometry::from_model(&asm.model, &p).expect("geometry");
        let spectrum = TrackSpectrum::by_name("erri-high-alignment").expect("spectrum");
        let spec = SynthesisSpec {
            band,
            // 16384 samples: the period any FFT length allows, kept from
            // the radix-2 days so that the expected values stay those measured.
            length_m: 16384.0 * v * 1e-3,
            step_m: v * 1e-3,
            amplitudes: Amplitudes::Deterministic,
            seed,
        };
        let record = TrackRecord::synthesize(&spectrum, &spec).expect("record");
        assert_eq!(record.samples, 16384);
        (asm, p, v, sys, geo, record)
    }

    #[test]
    fn periodic_state_matches_the_frequency_response() {
        let (asm, p, v, sys, geo, record) = coach_on_record(30.0, (0.05, 0.3), 4);
        let outputs = vec![
            Output::parse(&asm.model, &p, "c.y").expect("out"),
            Output::parse(&asm.model, &p, "c.y@8.763,0,-1.2871").expect("out"),
        ];
        let req =
            LinearRequest { outputs: &outputs, record: &record, speed_m_s: v, steps: None, start: Start::Periodic };
        let th = simulate_linear(&sys, &geo, &req).expect("simulate");
        assert_eq!(th.start, Start::Periodic);
        assert_eq!(th.len(), 16384);
        let tau = geo.lags(v);
        for out in &outputs {
            let c = out.dense(17);
            let harm: Vec<(f64, Complex64)> = record
                .harmonics()
                .iter()
                .map(|&(n, cm)| {
                    let f = n * v;
                    let alpha = sys.receptances_dense(&c, f).expect("receptance");
                    let w = 2.0 * PI * f;
                    let hsum: Complex64 = alpha.iter().zip(&tau).map(|(a, t)| a * Complex64::cis(-w * t)).sum();
                    (w, hsum * cm)
                })
                .collect();
            for (q, pow) in [(Quantity::Displacement, 0), (Quantity::Acceleration, 2)] {
                let sim = th.channel(&out.name, q).expect("channel");
                let exact: Vec<f64> = (0..sim.len())
                    .map(|k| {
                        let t = k as f64 * th.step_s;
                        harm.iter().map(|(w, z)| (z * Complex64::cis(w * t) * (-w * w).powi(pow / 2)).re).sum()
                    })
                    .collect();
                let rms = TimeHistory::rms(&exact);
                let err = sim.iter().zip(&exact).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
                assert!(err < 1e-4 * rms, "{} {}: max error {err:e}, rms {rms:e}", out.name, q.name());
            }
        }
        let fixed = simulate_linear_with(&sys, &geo, &req, Const::<34>, Const::<4>).expect("fixed");
        for (a, b) in fixed.data.iter().flatten().zip(th.data.iter().flatten()) {
            assert!((a - b).abs() <= 1e-12 * b.abs().max(1e-3));
        }
        assert!(simulate_linear_with(&sys, &geo, &req, Const::<30>, Const::<4>).is_err());
    }

    /// The periodic state from the record's harmonics equals the
    /// time-domain solve `(I - Phi^P)^-1 x_P` over one period (the coach at
    /// 60 km/h, below its critical speed; 16384 samples of 16.7 mm,
    /// 0.02-0.5 cycles/m: 133 harmonics). Both are exact in exact
    /// arithmetic; 1e-9 of the state's size bounds their round-off
    /// (measured: 1.0e-11); a wrong sign of the lag showed as 1.4 and a
    /// `Gamma_1` term without its `z_m` as 2e-3 of it (both tried). A `Phi`
    /// with a mode on the unit
    /// circle has no such state: `None`, so the caller solves in time.
    #[test]
    fn periodic_state_from_harmonics_equals_the_time_domain_solve() {
        let (asm, p, v, sys, geo, record) = coach_on_record(60.0, (0.02, 0.5), 11);
        let period = record.samples;
        let ss = Plant::from_system(&sys).expect("plant");
        let disc = first_order_hold(&ss, 1e-3).expect("disc");
        let outputs = vec![Output::parse(&asm.model, &p, "c.y").expect("out")];
        let map = OutputMap::new(&outputs, &ss).expect("map");
        let stepper = Stepper::new(&disc, &map, Dyn(34), Dyn(4)).expect("stepper");
        let inputs = WheelsetInputs::new(&record, &geo, v, period + 1).expect("inputs");
        let time = stepper.periodic_state(&inputs.u, &inputs.du, period).expect("time domain");
        let driven = crate::inputs::synthesis::driven_inputs(&geo);
        assert_eq!(driven.len(), 4);
        assert!(record.harmonic_indices().len() > 120);
        let spectral = linear::periodic_state_from_harmonics(
            &disc,
            record.harmonic_indices(),
            record.samples,
            record.period_m(),
            &driven,
        )
        .expect("a well-conditioned basis");
        let size = time.iter().fold(0.0f64, |a, x| a.max(x.abs()));
        let err = time.iter().zip(&spectral).fold(0.0f64, |a, (x, y)| a.max((x - y).abs()));
        assert!(size > 1e-3 && err <= 1e-9 * size, "max difference {err:e} of a state of size {size:e}");
        let neutral = discretize::Discrete { phi: nalgebra::DMatrix::identity(34, 34), ..disc };
        assert!(linear::periodic_state_from_harmonics(
            &neutral,
            record.harmonic_indices(),
            record.samples,
            record.period_m(),
            &driven
        )
        .is_none());
    }
}

#[cfg(test)]
mod monte_carlo {
    use super::*;
    use crate::inputs::synthesis::{Amplitudes, SynthesisSpec};
    use crate::linalg::fft::{chi_square_quantile, Z_975};
    use crate::response::{self, integrate, Formula, GridSpec, Method, Setup};
    use crate::track::TrackSpectrum;
    use num_complex::Complex64;
    use std::f64::consts::PI;

    struct Case {
        spectral: response::Rms,
        /// Effective bandwidth `(int S)^2 / int S^2` [Hz] of the displacement and acceleration PSDs.
        be: (f64, f64),
        /// Exact relative sd of the period mean square for Rayleigh amplitudes, `sqrt(sum p^2) / sum p`.
        cv_exact: (f64, f64),
        /// The discrete Parseval sum `sum p_m` (the exact period mean square of the steady state).
        parseval: (f64, f64),
        /// Time RMS: deterministic amplitudes, then each Rayleigh seed.
        det: (f64, f64),
        ray: Vec<(f64, f64)>,
        period_s: f64,
    }

    fn run(text: &str, file: &str, kmh: f64, seeds: u64) -> Case {
        let (asm, p) = crate::test_models::load(text, file);
        let v = kmh / 3.6;
        let geo = InputGeometry::from_model(&asm.model, &p).expect("geometry");
        let out = Output::parse(&asm.model, &p, "c.y").expect("output");
        let c = out.dense(asm.model.ndof());
        let spectrum = TrackSpectrum::by_name("fra5-alignment").expect("spectrum");
        let sys_at = |v: f64| asm.system_at(&p, v).map_err(ResponseError::from);
        let grid = GridSpec::default_analysis();
        let setup = Setup {
            system_at: &sys_at,
            geometry: &geo,
            output: &c,
            feedthrough: &[],
            excitation: &crate::response::Excitation::alignment(spectrum.clone()),
            grid,
            formula: Formula::Exact,
            method: Method::Modal,
        };
        let r = response::analyze_speed(&setup, v).expect("spectral response");
        let (sd, sa) = (r.psd.displacement.clone(), r.psd.acceleration());
        let be = |s: &[f64]| {
            integrate(&r.psd.f_hz, s).powi(2) / integrate(&r.psd.f_hz, &s.iter().map(|x| x * x).collect::<Vec<_>>())
        };
        let sys = sys_at(v).expect("system");
        let h = 1e-3;
        let spec = |amplitudes, seed| SynthesisSpec {
            band: (grid.start_hz / v, grid.stop_hz / v),
            // T = 65.536 s (2^16 steps), the period of the documented measurements.
            length_m: 65_536.0 * v * h,
            step_m: v * h,
            amplitudes,
            seed,
        };
        let outputs = [out.clone()];
        let time_rms = |rec: &TrackRecord| {
            let req =
                LinearRequest { outputs: &outputs, record: rec, speed_m_s: v, steps: None, start: Start::Periodic };
            let th = simulate_linear(&sys, &geo, &req).expect("simulate");
            assert_eq!(th.start, Start::Periodic);
            let d = TimeHistory::rms(th.channel("c.y", Quantity::Displacement).expect("d"));
            let a = TimeHistory::rms(th.channel("c.y", Quantity::Acceleration).expect("a"));
            (d, a)
        };
        let det_rec = TrackRecord::synthesize(&spectrum, &spec(Amplitudes::Deterministic, 1)).expect("record");
        let det = time_rms(&det_rec);
        // Expected power of each harmonic, p_m = |H(f_m)|^2 sigma_m^2.
        let tau = geo.lags(v);
        let (mut s1, mut s2) = ((0.0, 0.0), (0.0, 0.0));
        for ((n, _), var) in det_rec.harmonics().iter().zip(det_rec.cell_variances()) {
            let f = n * v;
            let w = 2.0 * PI * f;
            let alpha = sys.receptances_dense(&c, f).expect("receptance");
            let hs: Complex64 = alpha.iter().zip(&tau).map(|(a, t)| a * Complex64::cis(-w * t)).sum();
            let pd = hs.norm_sqr() * var;
            let pa = pd * w.powi(4);
            s1 = (s1.0 + pd, s1.1 + pa);
            s2 = (s2.0 + pd * pd, s2.1 + pa * pa);
        }
        let ray = (1..=seeds)
            .map(|seed| {
                time_rms(&TrackRecord::synthesize(&spectrum, &spec(Amplitudes::Rayleigh, seed)).expect("record"))
            })
            .collect();
        Case {
            spectral: r.rms,
            be: (be(&sd), be(&sa)),
            cv_exact: (s2.0.sqrt() / s1.0, s2.1.sqrt() / s1.1),
            parseval: s1,
            det,
            ray,
            period_s: det_rec.samples as f64 * h,
        }
    }

    fn check(name: &str, kmh: f64, case: &Case) {
        let k = case.ray.len() as f64;
        for (what, spectral, det, be, cv_exact, parseval, ray) in [
            (
                "displacement",
                case.spectral.displacement,
                case.det.0,
                case.be.0,
                case.cv_exact.0,
                case.parseval.0,
                case.ray.iter().map(|x| x.0).collect::<Vec<_>>(),
            ),
            (
                "acceleration",
                case.spectral.acceleration,
                case.det.1,
                case.be.1,
                case.cv_exact.1,
                case.parseval.1,
                case.ray.iter().map(|x| x.1).collect(),
            ),
        ] {
            let cv_bw = 1.0 / (be * case.period_s).sqrt();
            let nu = 2.0 * be * case.period_s * k;
            let (lo, hi) = (chi_square_quantile(nu, -Z_975) / nu, chi_square_quantile(nu, Z_975) / nu);
            let ms = ray.iter().map(|x| x * x).sum::<f64>() / k / (spectral * spectral);
            eprintln!(
                "{name} {kmh} km/h {what}: spectral {spectral:.4e}, deterministic {:.5} (sim/parseval {:.2e}), rayleigh mean-square ratio {ms:.4} in [{lo:.4}, {hi:.4}], B_e {be:.3} Hz, cv bw {cv_bw:.4} exact {cv_exact:.4}",
                det / spectral,
                det * det / parseval - 1.0
            );
            assert!((det * det / parseval - 1.0).abs() < 2e-5, "{name} {kmh} {what}: simulation vs Parseval sum");
            assert!((det / spectral - 1.0).abs() < 0.015, "{name} {kmh} {what}: deterministic time RMS vs spectral");
            assert!(ms > lo && ms < hi, "{name} {kmh} {what}: Rayleigh mean square ratio {ms} outside [{lo}, {hi}]");
            assert!((cv_bw / cv_exact - 1.0).abs() < 0.1, "{name} {kmh} {what}: cv {cv_bw} vs exact {cv_exact}");
        }
    }

    /// Monte Carlo check of the time simulation against `rail response`:
    /// the car-cg lateral displacement and acceleration of the paper coach
    /// (30, 60 km/h; hunting above 71 km/h) and of the complete coach emu17
    /// (30, 80 km/h; critical 105.5 km/h), FRA class 5 alignment, the
    /// response's default band 0.1-50 Hz (track band 0.1/v .. 50/v
    /// cycles/m), h = 1 ms, records of one period T = 65.5 s, started in
    /// the periodic steady state. Three checks per case (docs/simulation.md):
    ///
    /// 1. The simulation is exact: the period mean square of the
    ///    deterministic-amplitude run equals the discrete Parseval sum
    ///    `sum |H(f_m)|^2 sigma_m^2` within 2e-5 (measured <= 9e-6: the
    ///    hold's `(w h)^2 / 6` on the variance at the ~1 Hz car modes).
    /// 2. Deterministic amplitudes: the time RMS equals the spectral RMS
    ///    within 1.5 %. The difference is the harmonic sum's spacing
    ///    1/T = 0.015 Hz against the half-widths of the paper coach's
    ///    lightly damped car modes (no dampers): measured 0.3-1.1 % for
    ///    emu17_paper, < 2e-4 for emu17; for emu17_paper at 30 km/h the sum
    ///    moves to 1e-5 of the spectral value at T = 240 s (checked once,
    ///    not in the test: 4x the time).
    /// 3. Rayleigh amplitudes (Gaussian records), seeds 1-4: the mean of
    ///    the four mean squares, over the spectral variance, lies in the
    ///    95 % interval `[chi2_0.025(nu)/nu, chi2_0.975(nu)/nu]`,
    ///    `nu = 2 B_e T K` (K = 4 records, `B_e = (int S)^2 / int S^2` from
    ///    the spectral PSD); and the relative sd of one record's mean square,
    ///    `1 / sqrt(B_e T)`, matches the exact `sqrt(sum p_m^2) / sum p_m`
    ///    within 10 % (measured 0-4 %).
    ///
    /// The fixed seeds make the test deterministic; a correct simulation
    /// falls outside a 95 % interval for 5 % of seed sets, and these seeds
    /// were not chosen (1-4, the first tried).
    #[test]
    fn time_rms_agrees_with_the_spectral_rms() {
        for (text, file, speeds) in
            [(crate::models::EMU17_PAPER, "emu17_paper", [30.0, 60.0]), (crate::models::EMU17, "emu17", [30.0, 80.0])]
        {
            for kmh in speeds {
                let case = run(text, file, kmh, 4);
                check(file, kmh, &case);
            }
        }
    }
}
