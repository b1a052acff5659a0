//! Model updating: fit uncertain parameters to measured modes, receptances
//! or a measured critical speed by weighted least squares, with the
//! Jacobian from the exact symbolic sensitivities, and say which
//! parameters the data can identify (docs/fit.md).
//!
//! **Variables.** Each varied parameter `p_j` (set as `--set` does: its
//! own inputs stay fixed, the parameters that use it follow) is scaled by
//! `s_j = |p_j0|`, its start value's magnitude (1 SI unit, or the bound
//! width, when it starts at 0): `x_j = (p_j - p_j0) / s_j`, so x = 0.1 is
//! +10 %. The start values are the model file's (with `--set`).
//!
//! **Residuals.** One per measured value, in standard deviations:
//! `r_i = (y_i(p) - y_i,meas) / sigma_i` for frequencies, damping ratios,
//! speeds and phases (a phase difference wrapped to (-pi, pi]); for a
//! receptance magnitude, `r_i = ln(|H| / |H|_meas) / (sigma_i / |H|_meas)`
//! (the relative error, the same to first order, and symmetric for the
//! decades an FRF spans). With a prior weight w, one more residual per
//! parameter, `w x_j`: a Gaussian prior centred on the start value with a
//! relative standard deviation `1/w`. The fit minimizes `S = sum r^2` by
//! Levenberg-Marquardt with bounds ([`lm`]).
//!
//! **Jacobian.** `J_ij = (d y_i / d p_j) s_j / sigma_i` (for a magnitude,
//! `(d|H|/dp_j) / |H|` over the relative sigma), with `d y / d p` from
//! [`crate::sensitivity`]: the matrix derivatives chained through the
//! derived parameters (`system_derivatives`, with every varied and every
//! `--set` parameter held constant, as the evaluation does), then
//!
//! * natural frequencies: `df = phi^T (dK_susp - omega^2 dM) phi / (8 pi^2 f)`;
//! * damped modes at a speed: `d lambda = w^T dA x / w^T x`, so
//!   `df = Im(d lambda) / 2 pi` and `d zeta = -(d Re |lambda| - Re d|lambda|) / |lambda|^2`;
//! * receptances: `dH = Z^-1 (dF - dZ H)` with `Z = K - w^2 M + i w C`,
//!   `F = B + i w B_rate`; `d|x| = Re(conj(x) dx) / |x|`, `d arg x = Im(dx / x)`
//!   for the output `x = c^T H e_input + d`; the output coefficients c
//!   (lever arms, linear in the point coordinates) by a central difference
//!   of the output resolver, the one difference quotient of the fit;
//! * critical speed: the root of `Re lambda(v) = 0` of the hunting mode,
//!   found by [`stability::root_locus`] and polished by Newton on that
//!   root (so that it is smooth in p to round-off, not to the bisection
//!   bracket); `dv/dp = -Re(d lambda/dp) / Re(d lambda/dv)`, and the hunting
//!   frequency `f = Im lambda / 2 pi` along the boundary,
//!   `df/dp = (Im d lambda/dp + Im d lambda/dv dv/dp) / 2 pi`.
//!
//! **Pairing.** At every evaluation each measured mode is paired with a
//! model mode (natural modes for `[[natural]]`, the damped modes at the
//! speed for `[[damped]]`) by the cost `|f - f_meas| / f_meas` (if a
//! frequency is measured) `+ |zeta - zeta_meas|` (if a damping ratio is)
//! `+ (1 - MAC)` (if a shape is), greedily in ascending cost, one model
//! mode per measured one. MAC is `|a^T conj(b)|^2 / (|a|^2 |b|^2)` between
//! the measured amplitudes a and the model shape b at the same coordinates.
//! The pairing is re-done at every trial point; the fit reports it at the
//! start, at the end, and every iteration at which it changed.

pub mod data;
pub mod identify;
pub mod lm;
pub mod rewrite;

use crate::assemble::Assembler;
use crate::model::{Model, ModelError};
use crate::output::Output;
use crate::sensitivity::{self, SensitivityError};
use crate::stability::{self, StabilityCriterion, StabilityError};
use crate::{modal, units};
use data::{Measured, MeasuredData, Quantity, ShapeCoordinate};
use nalgebra::{DMatrix, DVector};
use num_complex::Complex64;
use std::f64::consts::PI;

/// Why a fit could not be set up or run.
#[derive(Debug, thiserror::Error)]
pub enum FitError {
    /// The model or a parameter value is invalid.
    #[error("{0}")]
    Model(#[from] ModelError),
    /// The data file refers to something the model does not have, or
    /// asks for something that cannot be computed (message at file:line:column).
    #[error("{0}")]
    Data(ModelError),
    /// A bad option (`--vary`, `--bounds`, `--prior-weight`).
    #[error("{0}")]
    Spec(String),
    /// A sensitivity could not be computed.
    #[error("{0}")]
    Sensitivity(#[from] SensitivityError),
    /// A stability computation failed.
    #[error("{0}")]
    Stability(#[from] StabilityError),
    /// The natural modes could not be computed.
    #[error("{0}")]
    Modal(#[from] modal::ModalError),
    /// Something that cannot be evaluated at these parameter values.
    #[error("{0}")]
    Numeric(String),
}

/// One varied parameter.
#[derive(Clone, Debug, PartialEq)]
pub struct Varied {
    /// Index in `model.parameters`.
    pub index: usize,
    /// Its name.
    pub name: String,
    /// Its SI unit (`-` when none is declared).
    pub unit: String,
    /// The start value = the prior's centre [SI].
    pub start: f64,
    /// The scale `s` [SI]: `x = (p - start) / s`.
    pub scale: f64,
    /// Whether the scale is the start value's magnitude (relative changes).
    pub relative: bool,
    /// Lower bound [SI] (may be -inf).
    pub lower: f64,
    /// Upper bound [SI] (may be +inf).
    pub upper: f64,
}

/// What a residual row measures.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum RowKind {
    /// Natural frequency of (M, K_susp) [Hz].
    NaturalFrequency,
    /// Damped frequency at a speed [Hz].
    DampedFrequency,
    /// Damping ratio at a speed [-].
    DampingRatio,
    /// Receptance magnitude [output unit per m].
    FrfMagnitude,
    /// Receptance phase [rad].
    FrfPhase,
    /// Linear critical speed [m/s].
    CriticalSpeed,
    /// Hunting frequency at the critical speed [Hz].
    HuntingFrequency,
}

impl RowKind {
    /// A phrase for tables.
    pub fn describe(self) -> &'static str {
        match self {
            RowKind::NaturalFrequency => "natural frequency",
            RowKind::DampedFrequency => "damped frequency",
            RowKind::DampingRatio => "damping ratio",
            RowKind::FrfMagnitude => "receptance magnitude",
            RowKind::FrfPhase => "receptance phase",
            RowKind::CriticalSpeed => "critical speed",
            RowKind::HuntingFrequency => "hunting frequency",
        }
    }
}

/// One measured value (a residual row).
#[derive(Clone, Debug, PartialEq)]
pub struct Row {
    /// The measured item it belongs to (index in `data.items`).
    pub item: usize,
    /// What it measures.
    pub kind: RowKind,
    /// A name for tables: the item's kind and number (`natural 3`).
    pub name: String,
    /// The item's `label` in the data file, if any.
    pub label: Option<String>,
    /// The SI unit of `measured`.
    pub unit: String,
    /// The measured value [SI].
    pub measured: f64,
    /// Its standard deviation [SI].
    pub sigma: f64,
    /// The frequency of a receptance point [Hz].
    pub at_frequency_hz: Option<f64>,
}

/// The model mode a measured mode was paired with.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Pair {
    /// The measured item (index in `data.items`).
    pub item: usize,
    /// The model mode: its 1-based number in `rail modes` order (natural
    /// modes) or in the damped modes sorted by frequency (damped).
    pub mode: usize,
    /// Its label (dominant DOFs).
    pub label: String,
    /// Its frequency [Hz].
    pub frequency_hz: f64,
    /// Its damping ratio [-] (damped modes).
    pub damping_ratio: Option<f64>,
    /// MAC with the measured shape, when one was given.
    pub mac: Option<f64>,
}

/// The model at one point: the predicted values and their derivatives.
#[derive(Clone, Debug)]
pub struct Evaluation {
    /// All parameter values [SI].
    pub params: Vec<f64>,
    /// `y_i` per row [SI; a magnitude linear].
    pub values: Vec<f64>,
    /// `d y_i / d p_j` [SI per SI], rows x varied.
    pub derivatives: DMatrix<f64>,
    /// The pairing of every measured mode.
    pub pairs: Vec<Pair>,
}

/// A measured item resolved against the model.
#[derive(Clone, Debug)]
enum Resolved {
    Natural { shape: Vec<ShapeCoordinate> },
    Damped { speed: f64, shape: Vec<ShapeCoordinate> },
    Frf { speed: f64, output: String, input: usize, feedthrough: f64 },
    Critical { grid: Vec<f64> },
}

/// The default range of the critical-speed search when the data file
/// gives none: 10 km/h to the larger of 400 km/h and twice the measured
/// speed, in 5 km/h steps (as `rail stability`'s default grid, widened).
fn default_grid(measured: Option<f64>) -> Vec<f64> {
    let top = (400.0 / 3.6f64).max(2.0 * measured.unwrap_or(0.0)).min(crate::model::MAX_SPEED);
    let step = 5.0 / 3.6;
    let n = ((top - 10.0 / 3.6) / step).ceil() as usize;
    (0..=n).map(|i| 10.0 / 3.6 + i as f64 * step).collect()
}

/// The fit problem: a model, the data, the varied parameters.
pub struct Problem<'a> {
    asm: &'a Assembler,
    data: &'a MeasuredData,
    /// The varied parameters.
    pub varied: Vec<Varied>,
    overrides: Vec<(String, f64)>,
    fixed: Vec<usize>,
    /// The measured values, one per residual row (priors excluded).
    pub rows: Vec<Row>,
    /// The prior weight w (residuals `w x_j`), if any.
    pub prior_weight: Option<f64>,
    resolved: Vec<Resolved>,
}

impl<'a> Problem<'a> {
    /// Sets up a fit of the parameters `vary` of `asm` to `data`, with
    /// optional bounds `(name, lower, upper)` [SI] (default: within a
    /// factor 100 of the start value, keeping its sign; none for a
    /// parameter that starts at 0), `--set` style `overrides` and an
    /// optional prior weight.
    pub fn new(
        asm: &'a Assembler,
        data: &'a MeasuredData,
        vary: &[String],
        bounds: &[(String, f64, f64)],
        overrides: &[(String, f64)],
        prior_weight: Option<f64>,
    ) -> Result<Problem<'a>, FitError> {
        let model = &asm.model;
        if vary.is_empty() {
            return Err(FitError::Spec("--vary: name at least one parameter to fit".into()));
        }
        if let Some(w) = prior_weight {
            if !(w.is_finite() && w > 0.0) {
                return Err(FitError::Spec(format!("--prior-weight must be finite and > 0, got {w}")));
            }
        }
        let start = model.parameter_values(overrides)?;
        let names: Vec<&str> = model.parameters.iter().map(|p| p.name.as_str()).collect();
        let mut varied = Vec::new();
        for v in vary {
            let v = v.trim();
            let Some(index) = model.parameter_index(v) else {
                return Err(FitError::Spec(format!(
                    "--vary {v}: model '{}' has no parameter '{v}'{}",
                    model.name,
                    crate::model::did_you_mean(v, &names)
                )));
            };
            if varied.iter().any(|x: &Varied| x.index == index) {
                return Err(FitError::Spec(format!("--vary {v}: named twice")));
            }
            let s = start[index];
            if !s.is_finite() {
                return Err(FitError::Spec(format!("--vary {v}: its value {s} is not finite")));
            }
            let (mut lower, mut upper) = if s > 0.0 {
                (s / 100.0, s * 100.0)
            } else if s < 0.0 {
                (s * 100.0, s / 100.0)
            } else {
                (f64::NEG_INFINITY, f64::INFINITY)
            };
            if let Some((_, lo, hi)) = bounds.iter().find(|b| b.0.trim() == v) {
                if !(lo < hi) || lo.is_nan() || hi.is_nan() {
                    return Err(FitError::Spec(format!(
                        "--bounds {v}: the lower bound {lo} must be below the upper {hi}"
                    )));
                }
                if !(s >= *lo && s <= *hi) {
                    return Err(FitError::Spec(format!(
                        "--bounds {v}={lo}:{hi}: the start value {s} is outside the bounds (set it inside with --set)"
                    )));
                }
                (lower, upper) = (*lo, *hi);
            }
            let (scale, relative) = if s != 0.0 {
                (s.abs(), true)
            } else if (upper - lower).is_finite() {
                (upper - lower, false)
            } else {
                (1.0, false)
            };
            varied.push(Varied {
                index,
                name: v.to_string(),
                unit: model.parameters[index].si_unit().unwrap_or_else(|| "-".into()),
                start: s,
                scale,
                relative,
                lower,
                upper,
            });
        }
        if let Some((n, _, _)) = bounds.iter().find(|b| !varied.iter().any(|v| v.name == b.0.trim())) {
            return Err(FitError::Spec(format!("--bounds {n}: '{n}' is not a varied parameter (--vary)")));
        }
        let mut fixed: Vec<usize> = varied.iter().map(|v| v.index).collect();
        for (n, _) in overrides {
            if let Some(i) = model.parameter_index(n) {
                if !fixed.contains(&i) {
                    fixed.push(i);
                }
            }
        }
        let mut rows = Vec::new();
        let mut resolved = Vec::new();
        let mut count = [0usize; 4];
        for (item, m) in data.items.iter().enumerate() {
            let kind_index = match m.quantity {
                Quantity::Natural { .. } => 0,
                Quantity::Damped { .. } => 1,
                Quantity::Frf { .. } => 2,
                Quantity::CriticalSpeed { .. } => 3,
            };
            count[kind_index] += 1;
            let name = item_name(m, count[kind_index]);
            let row = |kind, unit: &str, meas: &data::Measurement, at: Option<f64>| Row {
                item,
                kind,
                name: name.clone(),
                label: m.label.clone(),
                unit: unit.to_string(),
                measured: meas.value,
                sigma: meas.sigma,
                at_frequency_hz: at,
            };
            match &m.quantity {
                Quantity::Natural { frequency_hz, shape } => {
                    check_shape(model, &start, data, shape)?;
                    rows.push(row(RowKind::NaturalFrequency, "Hz", frequency_hz, None));
                    resolved.push(Resolved::Natural { shape: shape.clone() });
                }
                Quantity::Damped { speed_m_s, frequency_hz, damping_ratio, shape } => {
                    check_shape(model, &start, data, shape)?;
                    if let Some(f) = frequency_hz {
                        rows.push(row(RowKind::DampedFrequency, "Hz", f, None));
                    }
                    if let Some(z) = damping_ratio {
                        rows.push(row(RowKind::DampingRatio, "-", z, None));
                    }
                    resolved.push(Resolved::Damped { speed: *speed_m_s, shape: shape.clone() });
                }
                Quantity::Frf { output, output_span, input, input_span, speed_m_s, points } => {
                    let out = Output::parse(model, &start, output)
                        .map_err(|e| FitError::Data(data.error(output_span.clone(), e.to_string())))?;
                    let iu = model
                        .inputs
                        .iter()
                        .position(|u| u.name == *input || model.bodies[u.body].name == *input)
                        .ok_or_else(|| {
                            let names: Vec<&str> = model.inputs.iter().map(|u| u.name.as_str()).collect();
                            FitError::Data(data.error(
                                input_span.clone(),
                                format!(
                                    "input '{input}': model '{}' has the track inputs {}",
                                    model.name,
                                    if names.is_empty() { "(none)".to_string() } else { names.join(", ") }
                                ),
                            ))
                        })?;
                    let want = if out.rotation { units::Dimension::new(0, -1, 0) } else { units::Dimension::NONE };
                    let unit = format!("{}/m", out.unit());
                    for p in points {
                        if let Some(d) = p.magnitude_dimension {
                            if d != want {
                                return Err(FitError::Data(data.error(
                                    p.span.clone(),
                                    format!(
                                        "magnitude has dimension {d} but output '{output}' per m of input has {want} ({unit})"
                                    ),
                                )));
                            }
                        }
                        rows.push(row(RowKind::FrfMagnitude, &unit, &p.magnitude, Some(p.frequency_hz)));
                        if let Some(ph) = &p.phase_rad {
                            rows.push(row(RowKind::FrfPhase, "rad", ph, Some(p.frequency_hz)));
                        }
                    }
                    let feedthrough = out.dense_inputs(model.ninput())[iu];
                    resolved.push(Resolved::Frf { speed: *speed_m_s, output: output.clone(), input: iu, feedthrough });
                }
                Quantity::CriticalSpeed { speed_m_s, hunting_frequency_hz, grid_m_s } => {
                    if !model.has_creep() {
                        return Err(FitError::Data(data.error(
                            m.span.clone(),
                            format!("model '{}' has no creep terms, so no critical speed", model.name),
                        )));
                    }
                    if let Some(v) = speed_m_s {
                        rows.push(row(RowKind::CriticalSpeed, "m/s", v, None));
                    }
                    if let Some(f) = hunting_frequency_hz {
                        rows.push(row(RowKind::HuntingFrequency, "Hz", f, None));
                    }
                    let grid = match grid_m_s {
                        Some(g) => g.clone(),
                        None => default_grid(speed_m_s.map(|v| v.value)),
                    };
                    resolved.push(Resolved::Critical { grid });
                }
            }
        }
        Ok(Problem { asm, data, varied, overrides: overrides.to_vec(), fixed, rows, prior_weight, resolved })
    }

    /// The model.
    pub fn model(&self) -> &Model {
        &self.asm.model
    }

    /// The data.
    pub fn data(&self) -> &MeasuredData {
        self.data
    }

    /// The `--set` overrides given (without the varied parameters).
    pub fn overrides(&self) -> &[(String, f64)] {
        &self.overrides
    }

    /// The varied parameters' values [SI] at the scaled point x.
    pub fn values_at(&self, x: &[f64]) -> Vec<f64> {
        self.varied.iter().zip(x).map(|(v, xi)| v.start + v.scale * xi).collect()
    }

    /// The overrides that set the model at the scaled point x.
    pub fn overrides_at(&self, x: &[f64]) -> Vec<(String, f64)> {
        let mut o = self.overrides.clone();
        for (v, p) in self.varied.iter().zip(self.values_at(x)) {
            o.push((v.name.clone(), p));
        }
        o
    }

    /// The scaled bounds (lower, upper).
    pub fn scaled_bounds(&self) -> (Vec<f64>, Vec<f64>) {
        let lo = self.varied.iter().map(|v| (v.lower - v.start) / v.scale).collect();
        let hi = self.varied.iter().map(|v| (v.upper - v.start) / v.scale).collect();
        (lo, hi)
    }

    /// Every predicted value and its derivatives at the scaled point x.
    pub fn evaluate(&self, x: &[f64]) -> Result<Evaluation, FitError> {
        let params = self.asm.parameters(&self.overrides_at(x))?;
        let k = self.varied.len();
        let vidx: Vec<usize> = self.varied.iter().map(|v| v.index).collect();
        let mut values = vec![f64::NAN; self.rows.len()];
        let mut derivs = DMatrix::from_element(self.rows.len(), k, f64::NAN);
        let mut pairs = Vec::new();
        let row_of = |item: usize, kind: RowKind| self.rows.iter().position(|r| r.item == item && r.kind == kind);
        let mut set = |row: Option<usize>, y: f64, dy: &[f64]| {
            if let Some(r) = row {
                values[r] = y;
                for (j, d) in dy.iter().enumerate() {
                    derivs[(r, j)] = *d;
                }
            }
        };

        // Natural modes: one solve for every [[natural]] item.
        let natural: Vec<usize> =
            (0..self.resolved.len()).filter(|&i| matches!(self.resolved[i], Resolved::Natural { .. })).collect();
        if !natural.is_empty() {
            let mats = self.asm.evaluate(&params, None)?;
            let lm = modal::labelled_modes(self.model(), &params, &mats.m, &mats.k_susp)?;
            let d = sensitivity::system_derivatives(self.asm, &params, None, &vidx, &self.fixed)?;
            let cands = sensitivity::natural_frequency_derivatives(&lm.modes, &d);
            let mut meas = Vec::new();
            for &i in &natural {
                let Resolved::Natural { shape } = &self.resolved[i] else { continue };
                let Quantity::Natural { frequency_hz, .. } = &self.data.items[i].quantity else { continue };
                meas.push(MeasuredMode { frequency: Some(frequency_hz.value), damping: None, shape: shape.clone() });
            }
            let model_modes: Vec<ModelMode> = cands
                .iter()
                .map(|c| ModelMode {
                    frequency: c.frequency_hz,
                    damping: None,
                    shape: lm.modes.shapes.column(c.mode).map(|x| Complex64::new(x, 0.0)),
                })
                .collect();
            let assign = pair(self.model(), &params, &meas, &model_modes)
                .map_err(|m| self.item_error(natural[0], &format!("natural modes: {m}")))?;
            for (a, &i) in natural.iter().enumerate() {
                let (c, mac) = assign[a];
                let cand = &cands[c];
                set(row_of(i, RowKind::NaturalFrequency), cand.frequency_hz, &cand.derivative);
                pairs.push(Pair {
                    item: i,
                    mode: cand.mode + 1,
                    label: lm.labels[cand.mode].clone(),
                    frequency_hz: cand.frequency_hz,
                    damping_ratio: None,
                    mac,
                });
            }
        }

        // Damped modes, grouped by speed.
        let mut speeds: Vec<f64> = self
            .resolved
            .iter()
            .filter_map(|r| if let Resolved::Damped { speed, .. } = r { Some(*speed) } else { None })
            .collect();
        speeds.sort_by(f64::total_cmp);
        speeds.dedup();
        for v in speeds {
            let items: Vec<usize> = (0..self.resolved.len())
                .filter(|&i| matches!(self.resolved[i], Resolved::Damped { speed, .. } if speed == v))
                .collect();
            let (pt, dec, mats) = stability::analyse(self.asm, &params, v)?;
            let crit = StabilityCriterion::default();
            let mut modes: Vec<&stability::Mode> =
                pt.modes.iter().filter(|m| !crit.is_rigid(m.eigenvalue, pt.scale)).collect();
            modes.sort_by(|a, b| a.frequency_hz.total_cmp(&b.frequency_hz));
            let mut meas = Vec::new();
            for &i in &items {
                let Resolved::Damped { shape, .. } = &self.resolved[i] else { continue };
                let Quantity::Damped { frequency_hz, damping_ratio, .. } = &self.data.items[i].quantity else {
                    continue;
                };
                meas.push(MeasuredMode {
                    frequency: frequency_hz.map(|f| f.value),
                    damping: damping_ratio.map(|z| z.value),
                    shape: shape.clone(),
                });
            }
            let model_modes: Vec<ModelMode> = modes
                .iter()
                .map(|m| ModelMode {
                    frequency: m.frequency_hz,
                    damping: Some(m.damping_ratio),
                    shape: m.shape.clone(),
                })
                .collect();
            let assign = pair(self.model(), &params, &meas, &model_modes)
                .map_err(|m| self.item_error(items[0], &format!("damped modes at {:.2} km/h: {m}", v * 3.6)))?;
            let d = sensitivity::system_derivatives(self.asm, &params, Some(v), &vidx, &self.fixed)?;
            let idx: Vec<usize> = assign.iter().map(|(c, _)| modes[*c].index).collect();
            let eds = sensitivity::eigenvalue_derivatives(&dec, &idx, &mats, &d)?;
            for (a, &i) in items.iter().enumerate() {
                let (c, mac) = assign[a];
                let mode = modes[c];
                let ed = &eds[a];
                let l = ed.eigenvalue;
                let mag = l.norm();
                let df: Vec<f64> = ed.d_dp.iter().map(|dl| dl.im / (2.0 * PI)).collect();
                let dz: Vec<f64> = ed
                    .d_dp
                    .iter()
                    .map(|dl| {
                        let dmag = (l.re * dl.re + l.im * dl.im) / mag;
                        -(dl.re * mag - l.re * dmag) / (mag * mag)
                    })
                    .collect();
                set(row_of(i, RowKind::DampedFrequency), l.im / (2.0 * PI), &df);
                set(row_of(i, RowKind::DampingRatio), -l.re / mag, &dz);
                pairs.push(Pair {
                    item: i,
                    mode: c + 1,
                    label: mode.label.clone(),
                    frequency_hz: mode.frequency_hz,
                    damping_ratio: Some(mode.damping_ratio),
                    mac,
                });
            }
        }

        // Receptances.
        for (i, r) in self.resolved.iter().enumerate() {
            let Resolved::Frf { speed, output, input, feedthrough } = r else { continue };
            let Quantity::Frf { points, .. } = &self.data.items[i].quantity else { continue };
            let mats = self.asm.evaluate(&params, Some(*speed))?;
            let d = sensitivity::system_derivatives(self.asm, &params, Some(*speed), &vidx, &self.fixed)?;
            let n = self.model().ndof();
            let c =
                Output::parse(self.model(), &params, output).map_err(|e| FitError::Numeric(e.to_string()))?.dense(n);
            let dc = self.output_derivatives(x, output)?;
            let mag_rows: Vec<usize> = self
                .rows
                .iter()
                .enumerate()
                .filter(|(_, r)| r.item == i && r.kind == RowKind::FrfMagnitude)
                .map(|(a, _)| a)
                .collect();
            for (pi, p) in points.iter().enumerate() {
                let (h, dh) = sensitivity::receptance_derivatives(&mats, &d, p.frequency_hz)?;
                let col = h.column(*input);
                let xval: Complex64 = c.iter().zip(col.iter()).map(|(a, b)| b * *a).sum::<Complex64>()
                    + Complex64::new(*feedthrough, 0.0);
                let dx: Vec<Complex64> = (0..k)
                    .map(|j| {
                        let dcol = dh[j].column(*input);
                        let a: Complex64 = c.iter().zip(dcol.iter()).map(|(a, b)| b * *a).sum();
                        let b: Complex64 = dc[j].iter().zip(col.iter()).map(|(a, b)| b * *a).sum();
                        a + b
                    })
                    .collect();
                let mag = xval.norm();
                if !(mag > 0.0) {
                    return Err(FitError::Numeric(format!(
                        "{}: the model's receptance is 0 at {} Hz",
                        self.data.items[i].location, p.frequency_hz
                    )));
                }
                let dmag: Vec<f64> = dx.iter().map(|z| (xval.conj() * z).re / mag).collect();
                let dph: Vec<f64> = dx.iter().map(|z| (z / xval).im).collect();
                let mr = mag_rows[pi];
                set(Some(mr), mag, &dmag);
                if p.phase_rad.is_some() {
                    set(Some(mr + 1), xval.arg(), &dph);
                }
            }
        }

        // The critical speed.
        for (i, r) in self.resolved.iter().enumerate() {
            let Resolved::Critical { grid } = r else { continue };
            let (vc, l, dl_dv, dl_dp) = self.critical(&params, grid, &vidx, i)?;
            let dv: Vec<f64> = dl_dp.iter().map(|d| -d.re / dl_dv.re).collect();
            let df: Vec<f64> = dl_dp.iter().zip(&dv).map(|(d, v)| (d.im + dl_dv.im * v) / (2.0 * PI)).collect();
            set(row_of(i, RowKind::CriticalSpeed), vc, &dv);
            set(row_of(i, RowKind::HuntingFrequency), l.im / (2.0 * PI), &df);
        }

        if let Some(r) = values.iter().position(|y| !y.is_finite()) {
            return Err(FitError::Numeric(format!("{}: the model value is not finite", self.rows[r].name)));
        }
        Ok(Evaluation { params, values, derivatives: derivs, pairs })
    }

    /// The critical speed [m/s] of the hunting mode, its eigenvalue there,
    /// d lambda / dv and d lambda / dp (module documentation).
    fn critical(
        &self,
        params: &[f64],
        grid: &[f64],
        vidx: &[usize],
        item: usize,
    ) -> Result<(f64, Complex64, Complex64, Vec<Complex64>), FitError> {
        let crit = StabilityCriterion::default();
        let res = stability::root_locus(self.asm, params, grid, &crit, &mut |_, _| {})?;
        let (Some(mid), Some(h)) = (res.critical_speed(), res.hunting.as_ref()) else {
            let what = match res.verdict {
                stability::Verdict::StableUpTo(v) => format!("stable up to {:.1} km/h", v * 3.6),
                stability::Verdict::UnstableFrom(v) => format!("already unstable at {:.1} km/h", v * 3.6),
                stability::Verdict::Critical { .. } => "no hunting mode".into(),
            };
            return Err(FitError::Numeric(format!(
                "{}: the model has no critical speed on the search grid ({what}); give `speeds` in [critical_speed]",
                self.data.items[item].location
            )));
        };
        let mut v = mid;
        let mut target = h.eigenvalue;
        let mut last = None;
        for _ in 0..8 {
            let (_, dec, mats) = stability::analyse(self.asm, params, v)?;
            let i = stability::nearest_eigenvalue(&dec.values, target)
                .ok_or_else(|| FitError::Numeric("no eigenvalues at the critical speed".into()))?;
            let d = sensitivity::system_derivatives(self.asm, params, Some(v), vidx, &self.fixed)?;
            let ed = sensitivity::eigenvalue_derivatives(&dec, &[i], &mats, &d)?.remove(0);
            let dl_dv = ed.d_dv.unwrap_or_default();
            if !(dl_dv.re.abs() > 0.0) {
                return Err(FitError::Numeric(format!(
                    "{}: d Re(lambda)/dv = {} at the critical speed: the crossing is tangent",
                    self.data.items[item].location, dl_dv.re
                )));
            }
            let step = -ed.eigenvalue.re / dl_dv.re;
            // A Newton step far beyond the bisection bracket means another
            // eigenvalue was picked: keep the last good point.
            if !step.is_finite() || step.abs() > 0.01 * v {
                break;
            }
            last = Some((v + step, ed.eigenvalue + dl_dv * step, dl_dv, ed.d_dp));
            target = ed.eigenvalue + dl_dv * step;
            let done = step.abs() <= 1e-13 * v;
            v += step;
            if done {
                break;
            }
        }
        last.ok_or_else(|| {
            FitError::Numeric(format!(
                "{}: the critical speed could not be refined by Newton on Re(lambda) = 0",
                self.data.items[item].location
            ))
        })
    }

    /// `d c / d p_j` of an output's coefficients, by a central difference
    /// of the output resolver (the coefficients are lever arms, linear in
    /// the point coordinates: the difference is exact to round-off for
    /// coordinates linear in the parameter; zero when they do not depend on it).
    fn output_derivatives(&self, x: &[f64], spec: &str) -> Result<Vec<DVector<f64>>, FitError> {
        let n = self.model().ndof();
        let mut out = Vec::with_capacity(x.len());
        for j in 0..x.len() {
            let h = 1e-6;
            let at = |xj: f64| -> Result<DVector<f64>, FitError> {
                let mut xs = x.to_vec();
                xs[j] = xj;
                let p = self.asm.parameters(&self.overrides_at(&xs))?;
                Ok(Output::parse(self.model(), &p, spec).map_err(|e| FitError::Numeric(e.to_string()))?.dense(n))
            };
            let (up, dn) = (at(x[j] + h)?, at(x[j] - h)?);
            out.push((up - dn) / (2.0 * h * self.varied[j].scale));
        }
        Ok(out)
    }

    /// The weighted, scaled residuals and Jacobian of an evaluation (data
    /// rows, then one prior row per parameter when a prior weight is set).
    pub fn residuals(&self, e: &Evaluation, x: &[f64]) -> (DVector<f64>, DMatrix<f64>) {
        let m = self.rows.len();
        let k = self.varied.len();
        let extra = if self.prior_weight.is_some() { k } else { 0 };
        let mut r = DVector::zeros(m + extra);
        let mut jac = DMatrix::zeros(m + extra, k);
        for (i, row) in self.rows.iter().enumerate() {
            let y = e.values[i];
            let (ri, scale) = match row.kind {
                RowKind::FrfMagnitude => {
                    let rel = row.sigma / row.measured;
                    ((y / row.measured).ln() / rel, 1.0 / (y * rel))
                }
                RowKind::FrfPhase => (wrap(y - row.measured) / row.sigma, 1.0 / row.sigma),
                _ => ((y - row.measured) / row.sigma, 1.0 / row.sigma),
            };
            r[i] = ri;
            for j in 0..k {
                jac[(i, j)] = e.derivatives[(i, j)] * self.varied[j].scale * scale;
            }
        }
        if let Some(w) = self.prior_weight {
            for j in 0..k {
                r[m + j] = w * x[j];
                jac[(m + j, j)] = w;
            }
        }
        (r, jac)
    }

    fn item_error(&self, item: usize, message: &str) -> FitError {
        FitError::Numeric(format!("{}: {message}", self.data.items[item].location))
    }
}

/// A name for an item's rows: `natural 2`, `critical speed`.
fn item_name(m: &Measured, number: usize) -> String {
    match m.quantity {
        Quantity::Natural { .. } => format!("natural {number}"),
        Quantity::Damped { .. } => format!("damped {number}"),
        Quantity::Frf { .. } => format!("frf {number}"),
        Quantity::CriticalSpeed { .. } => "critical speed".to_string(),
    }
}

/// `a` wrapped to (-pi, pi].
pub fn wrap(a: f64) -> f64 {
    let w = a.rem_euclid(2.0 * PI);
    if w > PI {
        w - 2.0 * PI
    } else {
        w
    }
}

/// Every shape coordinate must resolve to an output of the model.
fn check_shape(model: &Model, params: &[f64], data: &MeasuredData, shape: &[ShapeCoordinate]) -> Result<(), FitError> {
    for c in shape {
        Output::parse(model, params, &c.name).map_err(|e| FitError::Data(data.error(c.span.clone(), e.to_string())))?;
    }
    Ok(())
}

struct MeasuredMode {
    frequency: Option<f64>,
    damping: Option<f64>,
    shape: Vec<ShapeCoordinate>,
}

struct ModelMode {
    frequency: f64,
    damping: Option<f64>,
    shape: DVector<Complex64>,
}

/// `|a^T conj(b)|^2 / (|a|^2 |b|^2)` (0 when b vanishes at the coordinates).
pub fn mac(a: &[f64], b: &[Complex64]) -> f64 {
    let num: Complex64 = a.iter().zip(b).map(|(x, y)| y.conj() * *x).sum();
    let na: f64 = a.iter().map(|x| x * x).sum();
    let nb: f64 = b.iter().map(|y| y.norm_sqr()).sum();
    if na > 0.0 && nb > 0.0 {
        num.norm_sqr() / (na * nb)
    } else {
        0.0
    }
}

/// Pairs measured with model modes (module documentation); returns, per
/// measured mode, the model mode's index and the MAC (if a shape was given).
fn pair(
    model: &Model,
    params: &[f64],
    meas: &[MeasuredMode],
    modes: &[ModelMode],
) -> Result<Vec<(usize, Option<f64>)>, String> {
    if meas.len() > modes.len() {
        return Err(format!("{} measured modes but the model has only {} to pair them with", meas.len(), modes.len()));
    }
    let n = model.ndof();
    let mut costs = Vec::with_capacity(meas.len() * modes.len());
    let mut macs = vec![vec![None; modes.len()]; meas.len()];
    for (a, mm) in meas.iter().enumerate() {
        let coords: Vec<(f64, DVector<f64>)> = mm
            .shape
            .iter()
            .map(|c| Ok((c.amplitude, Output::parse(model, params, &c.name).map_err(|e| e.to_string())?.dense(n))))
            .collect::<Result<_, String>>()?;
        for (b, md) in modes.iter().enumerate() {
            let mut cost = 0.0;
            if let Some(f) = mm.frequency {
                cost += (md.frequency - f).abs() / f;
            }
            if let (Some(z), Some(zm)) = (mm.damping, md.damping) {
                cost += (zm - z).abs();
            }
            if !coords.is_empty() {
                let amp: Vec<f64> = coords.iter().map(|c| c.0).collect();
                let at: Vec<Complex64> = coords
                    .iter()
                    .map(|c| c.1.iter().zip(md.shape.iter()).map(|(w, s)| s * *w).sum::<Complex64>())
                    .collect();
                let m = mac(&amp, &at);
                macs[a][b] = Some(m);
                cost += 1.0 - m;
            }
            costs.push((cost, a, b));
        }
    }
    costs.sort_by(|x, y| x.0.total_cmp(&y.0).then(x.1.cmp(&y.1)).then(x.2.cmp(&y.2)));
    let mut out = vec![None; meas.len()];
    let mut taken = vec![false; modes.len()];
    for (_, a, b) in costs {
        if out[a].is_none() && !taken[b] {
            out[a] = Some((b, macs[a][b]));
            taken[b] = true;
        }
    }
    out.into_iter().map(|o| o.ok_or_else(|| "pairing failed".to_string())).collect()
}
