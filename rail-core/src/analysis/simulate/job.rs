//! The whole simulation jobs behind `rail simulate` and `rail hunting`:
//! from a model, a track spectrum and a speed to time histories, their RMS
//! and comfort indices; and the ramp method's bifurcation diagram beside
//! the linear critical speed. Nothing is written here: the result types of
//! `crate::jobs::simulate` and `crate::jobs::hunting` are rendered by the
//! views (CSV and SVG: `crate::report`).

use super::linear::{Channel, Quantity};
use super::nonlinear::{
    ramp, NonlinearOptions, NonlinearSystem, RampResult, RampSpec, Rosenbrock23, SampledInput, Stats,
};
use super::{simulate_linear_with, LinearRequest, SimulationError, Start, TimeHistory};
use crate::assemble::Assembler;
use crate::comfort_time::{self, Floor};
use crate::inputs::synthesis::{Amplitudes, SynthesisSpec, TrackRecord, WheelsetInputs};
use crate::model::Model;
use crate::response::{InputGeometry, Output, System};
use crate::stability;
use crate::track::TrackSpectrum;
use nalgebra::allocator::Allocator;
use nalgebra::{DefaultAllocator, Dim};

/// A contact option's value in SI: a parameter of the model by name (whose
/// dimension, where the model knows it, must be `want`), a number with a
/// unit of dimension `want` (`0.75m`, `750mm`, `63.8kN`), or a bare number
/// in SI units.
pub fn resolve_value(
    model: &Model,
    params: &[f64],
    spec: &str,
    what: &str,
    want: crate::units::Dimension,
) -> Result<f64, SimulationError> {
    let t = spec.trim();
    if let Some(j) = model.parameter_index(t) {
        let p = &model.parameters[j];
        return match p.dimension {
            Some(d) if d != want => Err(SimulationError::Spec(format!(
                "{what} '{spec}': parameter '{t}' has dimension {d} but {what} needs {want}"
            ))),
            _ => Ok(params[j]),
        };
    }
    crate::units::parse_si(t, want, what).map_err(|m| {
        SimulationError::Spec(format!(
            "{what} '{spec}': expected a number (SI, or with a unit) or the name of a parameter of model '{}' ({m})",
            model.name
        ))
    })
}

/// The nonlinear integration of a job.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NonlinearRun {
    /// Contact parameters.
    pub options: NonlinearOptions,
    /// Integrator tolerances.
    pub integrator: Rosenbrock23,
}

/// What `rail simulate` does (see [`simulate`]).
pub struct SimulateJob<'a> {
    /// The model and its parameter values.
    pub asm: &'a Assembler,
    /// Parameter values (with overrides).
    pub params: &'a [f64],
    /// The matrices at a speed: the runtime assembler, or a generated
    /// (compiled-in) model's.
    pub system_at: &'a dyn Fn(f64) -> Result<System, SimulationError>,
    /// Track spectrum.
    pub spectrum: &'a TrackSpectrum,
    /// Speed [m/s].
    pub speed_m_s: f64,
    /// Track length [m] to simulate (the record's period is this length,
    /// rounded up to a whole step, and at least the longest wavelength `v / f1`).
    pub length_m: f64,
    /// Output rate [Hz]: the time step is `1 / rate`, the spatial step `v / rate`.
    pub rate_hz: f64,
    /// Frequency band [Hz] of the irregularity (`f = v n`).
    pub band_hz: (f64, f64),
    /// Amplitude model and seed.
    pub amplitudes: Amplitudes,
    /// Seed of the record.
    pub seed: u64,
    /// Output names (declared outputs, DOFs or body points); empty: the model's default.
    pub outputs: &'a [String],
    /// Start of the linear run.
    pub start: Start,
    /// `Some`: the nonlinear contact instead of the linear simulation.
    pub nonlinear: Option<NonlinearRun>,
    /// The stepping path's name for the report (`fixed` or `dynamic`).
    pub path_name: &'static str,
}

/// RMS and peak of a channel.
#[derive(Clone, Debug, PartialEq)]
pub struct ChannelStats {
    /// The channel.
    pub channel: Channel,
    /// Root mean square over the record [SI].
    pub rms: f64,
    /// Largest absolute value [SI].
    pub peak: f64,
}

/// Comfort of one output's acceleration (lateral: Wd; vertical: Wb).
#[derive(Clone, Debug, PartialEq)]
pub struct OutputComfort {
    /// The output spec.
    pub output: String,
    /// `x`, `y` or `z`.
    pub axis: char,
    /// `N_MV` of this direction alone (`6 a_P95`).
    pub n_mv: f64,
    /// 95th percentile of the weighted 5-s RMS [m/s^2].
    pub p95: f64,
    /// Number of 5-s blocks.
    pub blocks: usize,
    /// Sperling Wz with the axis's factor (lateral or vertical; none for x).
    pub wz: Option<f64>,
}

/// The result of [`simulate`].
#[derive(Clone, Debug)]
pub struct SimulateReport {
    /// Time histories (three channels per output).
    pub history: TimeHistory,
    /// The synthesized record's period [m], its RMS and the band's target RMS [m].
    pub record_period_m: f64,
    /// Record RMS [m] (mean square over the period).
    pub record_rms_m: f64,
    /// The spectrum's band RMS [m].
    pub band_rms_m: f64,
    /// Per-channel statistics.
    pub channels: Vec<ChannelStats>,
    /// Comfort of the translational outputs along x, y, z.
    pub comfort: Vec<OutputComfort>,
    /// `linear (fixed)`, `linear (dynamic)` or `nonlinear`.
    pub path: String,
    /// Nonlinear integration statistics and wall time [s].
    pub nonlinear_stats: Option<(Stats, f64)>,
}

/// Runs the job: synthesizes the record, simulates (linear with `Stepper<S,
/// I>`, or nonlinear), computes RMS, peaks and comfort.
pub fn simulate<S: Dim, I: Dim>(job: &SimulateJob, s: S, i: I) -> Result<SimulateReport, SimulationError>
where
    DefaultAllocator: Allocator<S, S>,
{
    let v = job.speed_m_s;
    if !(v.is_finite() && v > 0.0) {
        return Err(SimulationError::Spec(format!("speed {v} m/s: expected a finite speed > 0")));
    }
    if !(job.rate_hz.is_finite() && job.rate_hz > 0.0) {
        return Err(SimulationError::Spec(format!("output rate {} Hz: expected a finite rate > 0", job.rate_hz)));
    }
    let (f1, f2) = job.band_hz;
    if !(f1 > 0.0 && f2 > f1 && f2 < 0.5 * job.rate_hz) {
        return Err(SimulationError::Spec(format!(
            "frequency band [{f1}, {f2}] Hz at {} Hz: expected 0 < f1 < f2 < rate/2",
            job.rate_hz
        )));
    }
    let model = &job.asm.model;
    // No output named: the model's default (Output::default_for).
    let outputs: Vec<Output> = if job.outputs.is_empty() {
        vec![Output::default_for(model, job.params)?]
    } else {
        job.outputs.iter().map(|o| Output::parse(model, job.params, o)).collect::<Result<_, _>>()?
    };
    let geo = InputGeometry::from_model(model, job.params)?;
    let spec = SynthesisSpec {
        band: (f1 / v, f2 / v),
        // The period must hold the longest wavelength v / f1, even when the
        // simulated stretch is shorter.
        length_m: job.length_m.max(v / f1),
        step_m: v / job.rate_hz,
        amplitudes: job.amplitudes,
        seed: job.seed,
    };
    let record = TrackRecord::synthesize(job.spectrum, &spec)?;
    let sys = (job.system_at)(v)?;
    let steps = ((job.length_m / spec.step_m).round() as usize + 1).min(record.samples);
    let (history, path, nl_stats) = match &job.nonlinear {
        None => {
            // Above the critical speed the linear response grows without
            // bound: refuse, as `rail response` does.
            crate::response::check_stable(&crate::response::state_eigenvalues(&sys)?, v)
                .map_err(SimulationError::Unstable)?;
            let req = LinearRequest {
                outputs: &outputs,
                record: &record,
                speed_m_s: v,
                steps: Some(steps),
                start: job.start,
            };
            (simulate_linear_with(&sys, &geo, &req, s, i)?, format!("linear ({})", job.path_name), None)
        }
        Some(nl) => {
            let (h, st, secs) = simulate_nonlinear(model, job.params, &sys, nl, &outputs, &record, &geo, v, steps)?;
            (h, "nonlinear".to_string(), Some((st, secs)))
        }
    };
    let channels: Vec<ChannelStats> = history
        .channels
        .iter()
        .zip(&history.data)
        .map(|(c, d)| ChannelStats {
            channel: c.clone(),
            rms: TimeHistory::rms(d),
            peak: d.iter().fold(0.0, |m, x| m.max(x.abs())),
        })
        .collect();
    let fs = 1.0 / history.step_s;
    let mut comfort = Vec::new();
    for out in &outputs {
        // The axis decides the weightings (comfort::RideAxis); angles get none.
        let (Ok(ride_axis), Some(acc)) =
            (crate::comfort::RideAxis::of(out.direction), history.channel(&out.name, Quantity::Acceleration))
        else {
            continue;
        };
        if acc.len() < (5.0 * fs) as usize {
            continue;
        }
        let axis = out.direction.key().chars().next().unwrap_or('y');
        let floor = match ride_axis {
            crate::comfort::RideAxis::Longitudinal => Floor { x: Some(acc), y: None, z: None, fs },
            crate::comfort::RideAxis::Lateral => Floor { x: None, y: Some(acc), z: None, fs },
            crate::comfort::RideAxis::Vertical => Floor { x: None, y: None, z: Some(acc), fs },
        };
        let mc = comfort_time::mean_comfort(&floor)?;
        let k = out.direction.axis();
        let wz = comfort_time::sperling_from_record(ride_axis, acc, fs).ok();
        comfort.push(OutputComfort {
            output: out.name.clone(),
            axis,
            n_mv: mc.n_mv,
            p95: mc.p95[k],
            blocks: mc.blocks,
            wz,
        });
    }
    Ok(SimulateReport {
        record_period_m: record.period_m(),
        record_rms_m: record.variance().sqrt(),
        band_rms_m: record.band_variance().sqrt(),
        channels,
        comfort,
        path,
        nonlinear_stats: nl_stats,
        history,
    })
}

/// Nonlinear run sampled at the record's time step: adaptive Rosenbrock
/// steps, cubic Hermite interpolation of the state at the sample times,
/// accelerations from the nonlinear right-hand side there.
#[allow(clippy::too_many_arguments)]
fn simulate_nonlinear(
    model: &Model,
    params: &[f64],
    sys: &System,
    nl: &NonlinearRun,
    outputs: &[Output],
    record: &TrackRecord,
    geo: &InputGeometry,
    v: f64,
    steps: usize,
) -> Result<(TimeHistory, Stats, f64), SimulationError> {
    let started = std::time::Instant::now();
    let nsys = NonlinearSystem::new(model, params, v, sys, nl.options)?;
    let inputs = WheelsetInputs::new(record, geo, v, steps.max(2))?;
    let h = inputs.step_s;
    let n = model.ndof();
    let cs: Vec<_> = outputs.iter().map(|o| o.dense(n)).collect();
    let mut channels = Vec::new();
    for o in outputs {
        for q in [Quantity::Displacement, Quantity::Velocity, Quantity::Acceleration] {
            channels.push(Channel { output: o.name.clone(), quantity: q, unit: q.unit(o.rotation) });
        }
    }
    let mut data: Vec<Vec<f64>> = vec![Vec::with_capacity(steps); channels.len()];
    let ni = nsys.ss.ninput();
    let input = SampledInput(&inputs);
    let (mut u, mut du, mut f) = (vec![0.0; ni], vec![0.0; ni], vec![0.0; nsys.nstate()]);
    let mut prev: Option<(f64, Vec<f64>, Vec<f64>)> = None;
    let mut next_k = 0usize;
    let mut push = |k: usize, x: &[f64], data: &mut Vec<Vec<f64>>| {
        use super::nonlinear::InputSignal;
        input.at(k as f64 * h, &mut u, &mut du);
        nsys.rhs(x, &u, &du, &mut f);
        for (o, c) in cs.iter().enumerate() {
            let d: f64 = (0..n).map(|j| c[j] * x[j]).sum();
            let vv: f64 = (0..n).map(|j| c[j] * x[n + j]).sum();
            let a: f64 = (0..n).map(|j| c[j] * f[n + j]).sum();
            data[3 * o].push(d);
            data[3 * o + 1].push(vv);
            data[3 * o + 2].push(a);
        }
    };
    let mut obs = |t: f64, x: &[f64], dx: &[f64], _fs: super::nonlinear::ForceState| {
        if let Some((t0, x0, d0)) = &prev {
            let dt = t - t0;
            while next_k < steps && (next_k as f64 * h) <= t + 1e-12 * h {
                let s = ((next_k as f64 * h - t0) / dt).clamp(0.0, 1.0);
                let (h00, h10, h01, h11) = (
                    2.0 * s.powi(3) - 3.0 * s * s + 1.0,
                    s.powi(3) - 2.0 * s * s + s,
                    -2.0 * s.powi(3) + 3.0 * s * s,
                    s.powi(3) - s * s,
                );
                let xs: Vec<f64> =
                    (0..x.len()).map(|j| h00 * x0[j] + h10 * dt * d0[j] + h01 * x[j] + h11 * dt * dx[j]).collect();
                push(next_k, &xs, &mut data);
                next_k += 1;
            }
        } else if next_k == 0 {
            push(0, x, &mut data);
            next_k = 1;
        }
        prev = Some((t, x.to_vec(), dx.to_vec()));
    };
    let t_end = (steps - 1) as f64 * h;
    let (_, stats, _) = nl.integrator.integrate(&nsys, &input, (0.0, &vec![0.0; nsys.nstate()]), t_end, h, &mut obs)?;
    let secs = started.elapsed().as_secs_f64();
    Ok((
        TimeHistory {
            speed_m_s: v,
            step_s: h,
            channels,
            data,
            inputs,
            start: Start::Rest,
            note: Some("nonlinear runs start at rest".into()),
        },
        stats,
        secs,
    ))
}

/// What `rail hunting` does (see [`hunting`]).
pub struct HuntingJob<'a> {
    /// The model.
    pub asm: &'a Assembler,
    /// Parameter values (with overrides).
    pub params: &'a [f64],
    /// Nonlinear contact and integrator.
    pub run: NonlinearRun,
    /// The ramp.
    pub ramp: RampSpec,
    /// Grid step of the linear critical-speed sweep [m/s].
    pub linear_step_m_s: f64,
}

/// The result of [`hunting`].
#[derive(Clone, Debug)]
pub struct HuntingReport {
    /// The ramp and its bifurcation diagram.
    pub ramp: RampResult,
    /// The linear critical speed [m/s] over the ramp's speed range, if any.
    pub linear_critical_m_s: Option<f64>,
    /// Wall time of the ramp [s].
    pub seconds: f64,
}

/// The nonlinear critical speed by the ramp method with its bifurcation
/// diagram, beside the linear critical speed (`stability::root_locus`
/// between the ramp's end and start speeds).
pub fn hunting(job: &HuntingJob) -> Result<HuntingReport, SimulationError> {
    let (asm, p) = (job.asm, job.params);
    let build = |v: f64| -> Result<NonlinearSystem, SimulationError> {
        NonlinearSystem::new(&asm.model, p, v, &asm.system_at(p, v)?, job.run.options)
    };
    let started = std::time::Instant::now();
    let r = ramp(&build, &job.ramp, &job.run.integrator)?;
    let seconds = started.elapsed().as_secs_f64();
    let (lo, hi) = (job.ramp.v_end, job.ramp.v_start);
    if !(job.linear_step_m_s.is_finite() && job.linear_step_m_s > 0.0) {
        return Err(SimulationError::Spec(format!("linear sweep step {}: expected > 0", job.linear_step_m_s)));
    }
    let n = ((hi - lo) / job.linear_step_m_s).ceil().max(1.0) as usize;
    let grid: Vec<f64> = (0..=n).map(|k| lo + (hi - lo) * k as f64 / n as f64).collect();
    let lin = stability::root_locus(asm, p, &grid, &stability::StabilityCriterion::default(), &mut |_, _| {})
        .map_err(Box::new)?;
    Ok(HuntingReport { linear_critical_m_s: lin.critical_speed(), ramp: r, seconds })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::units::Dimension;

    /// `--contact-half-distance` and `--normal-load`: a parameter by name,
    /// a number with a unit of the option's dimension, or bare SI.
    #[test]
    fn contact_options_take_units_or_parameters() {
        let model = Model::from_str(crate::models::EMU17_PAPER, "emu17_paper.toml").expect("model");
        let p = model.parameter_values(&[]).expect("values");
        let l_b = p[model.parameter_index("l_b").expect("l_b")];
        let len = |s: &str| resolve_value(&model, &p, s, "--contact-half-distance", Dimension::LENGTH);
        assert_eq!(len("l_b").expect("name"), l_b);
        assert_eq!(len("750mm").expect("mm"), 0.75);
        assert_eq!(len("0.75").expect("bare"), 0.75);
        let e = len("5kN").expect_err("a force is not a length").to_string();
        assert!(e.contains("dimension"), "{e}");
        let e = len("N_w").expect_err("a load is not a length").to_string();
        assert!(e.contains("parameter 'N_w' has dimension"), "{e}");
        let force = resolve_value(&model, &p, "63.8kN", "--normal-load", Dimension::FORCE).expect("kN");
        assert!((force - 63800.0).abs() < 1e-9, "{force}");
    }
}
