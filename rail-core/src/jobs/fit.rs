//! `rail fit`: model updating (docs/fit.md). One library function,
//! [`run`], returns one result, [`FitResult`], that every view renders
//! (the CLI's tables, `--json`, `--npz`/`--mat`, the plots of
//! `report::figures::fit`, the Python dict of `Model.fit`);
//! [`updated_model`] writes the model file with the fitted values and
//! their sources.

use super::{finish, About, JobError};
use crate::analysis::fit::identify::{self, Identifiability, Z95};
use crate::analysis::fit::lm::{self, LeastSquares};
use crate::analysis::fit::rewrite::{self, Update};
use crate::analysis::fit::{data::MeasuredData, Evaluation, FitError, Pair, Problem, RowKind};
use crate::assemble::Assembler;
use crate::model::Model;
use nalgebra::{DMatrix, DVector};
use serde::Serialize;

/// What to fit and how.
#[derive(Clone, Debug, PartialEq)]
pub struct FitOptions {
    /// The parameters to fit, by name.
    pub vary: Vec<String>,
    /// Bounds `(name, lower, upper)` [SI]; a varied parameter without one
    /// stays within a factor 100 of its start value, keeping its sign.
    pub bounds: Vec<(String, f64, f64)>,
    /// `--set` overrides of the model (not fitted).
    pub overrides: Vec<(String, f64)>,
    /// Prior weight w: residual `w (p - p_start) / |p_start|` per
    /// parameter, a Gaussian prior of relative standard deviation 1/w.
    pub prior_weight: Option<f64>,
    /// Most Levenberg-Marquardt iterations.
    pub max_iterations: usize,
    /// A parameter (or combination) is identified when its 95 % half-width
    /// is at most this fraction of its value (default 1: 100 %).
    pub identified_within: f64,
    /// A parameter to profile (re-fit the others with it held at each
    /// of `profile_points` values).
    pub profile: Option<String>,
    /// Number of profile points (odd numbers include the optimum).
    pub profile_points: usize,
}

impl Default for FitOptions {
    fn default() -> Self {
        FitOptions {
            vary: Vec::new(),
            bounds: Vec::new(),
            overrides: Vec::new(),
            prior_weight: None,
            max_iterations: 200,
            identified_within: 1.0,
            profile: None,
            profile_points: 11,
        }
    }
}

/// How much one measured item moved a parameter.
#[derive(Clone, Debug, Serialize)]
pub struct Influence {
    /// The measured item (index into the data file's items).
    pub item: usize,
    /// Its name (`natural 3`).
    pub name: String,
    /// The change of the parameter it accounts for [SI], linearized at
    /// the optimum: `-(J^T J)^+ J^T r_start` restricted to its rows.
    pub change_si: f64,
    /// Its share of the sum of the absolute changes over all items.
    pub share: f64,
}

/// One fitted parameter.
#[derive(Clone, Debug, Serialize)]
pub struct FittedParameter {
    /// Name.
    pub name: String,
    /// SI unit of the values.
    pub unit: String,
    /// The start value (the model file's, with `--set`) [SI].
    pub start_value_si: f64,
    /// The fitted value [SI].
    pub fitted_value_si: f64,
    /// `fitted / start - 1`, `None` when the start is 0.
    pub change_ratio: Option<f64>,
    /// The scale of the fit variable [SI] (the start's magnitude, or 1 or the bound width at 0).
    pub scale_si: f64,
    /// Lower bound [SI], `None` for none.
    pub lower_bound_si: Option<f64>,
    /// Upper bound [SI], `None` for none.
    pub upper_bound_si: Option<f64>,
    /// `Some("lower")`/`Some("upper")` when the fitted value is on a bound.
    pub at_bound: Option<String>,
    /// Whether the data identify it (see `status`).
    pub identified: bool,
    /// Standard deviation [SI] (linearized, from the measurement
    /// uncertainties, with the prior if any); `None` when not identified.
    pub std_dev_si: Option<f64>,
    /// The 95 % confidence interval `value +- 1.96 sd` [SI]; `None` when
    /// not identified or on a bound.
    pub interval_95_si: Option<[f64; 2]>,
    /// The data-only standard deviation relative to the fitted value; `None`
    /// when infinite (structurally unidentifiable).
    pub data_std_dev_relative: Option<f64>,
    /// "identified", or why not, in words.
    pub status: String,
    /// The measured items that moved it, largest share first (shares of 5 % and more).
    pub moved_by: Vec<Influence>,
    /// The parameter's value text and source in the model file before the fit.
    pub text_before: String,
    /// The `source` before the fit.
    pub source_before: Option<String>,
}

/// One measured value before and after.
#[derive(Clone, Debug, Serialize)]
pub struct ResidualRow {
    /// The measured item (index into the data file's items).
    pub item: usize,
    /// Its name (`natural 3`).
    pub name: String,
    /// The item's `label` in the data file, if any.
    pub label: Option<String>,
    /// What it is.
    pub quantity: RowKind,
    /// The SI unit of the values.
    pub unit: String,
    /// The frequency of a receptance point [Hz].
    pub at_frequency_hz: Option<f64>,
    /// Measured value [SI].
    pub measured: f64,
    /// Its standard deviation [SI].
    pub sigma: f64,
    /// The model's value at the start [SI].
    pub model_before: f64,
    /// The model's value after the fit [SI].
    pub model_after: f64,
    /// The residual at the start in standard deviations (the fit's
    /// definition: relative for a magnitude, wrapped for a phase).
    pub normalized_before: f64,
    /// The residual after the fit in standard deviations.
    pub normalized_after: f64,
}

/// The pairing at one iteration where it changed.
#[derive(Clone, Debug, Serialize)]
pub struct PairingChange {
    /// The iteration (1-based) after which this pairing holds.
    pub iteration: usize,
    /// The pairing.
    pub pairs: Vec<Pair>,
}

/// One accepted Levenberg-Marquardt iteration.
#[derive(Clone, Debug, Serialize)]
pub struct IterationRecord {
    /// 1-based.
    pub iteration: usize,
    /// `S = sum r^2` after it (data and prior).
    pub cost: f64,
    /// The damping of the accepted step.
    pub mu: f64,
    /// `max |dx|` of the step (relative units).
    pub step_relative: f64,
    /// Trial points rejected before it.
    pub rejected: usize,
}

/// A profile of the cost over one parameter.
#[derive(Clone, Debug, Serialize)]
pub struct Profile {
    /// The profiled parameter.
    pub parameter: String,
    /// Its unit.
    pub unit: String,
    /// The values it was held at [SI].
    pub values_si: Vec<f64>,
    /// The minimum cost over the other parameters at each, minus the
    /// optimum's (`None` where the re-fit failed).
    pub delta_cost: Vec<Option<f64>>,
    /// Where `delta_cost <= 3.841` (chi-square, 1 degree of freedom, 95 %),
    /// by linear interpolation; an end is `None` when the profile does not
    /// rise that far inside the range.
    pub interval_95_si: [Option<f64>; 2],
}

/// A `--set` override of a parameter that is not fitted.
#[derive(Clone, Debug, Serialize)]
pub struct Override {
    /// The parameter.
    pub name: String,
    /// Its value [SI].
    pub value_si: f64,
}

/// The result of `rail fit`.
#[derive(Clone, Debug, Serialize)]
pub struct FitResult {
    /// Model name and file, provenance (the method: least squares,
    /// Levenberg-Marquardt, Jacobian, scaling, pairing, intervals), notes
    /// (undetermined combinations, the linearisation of nonlinear
    /// elements) and warnings (no convergence, poor fit, weak pairing).
    #[serde(flatten)]
    pub about: About,
    /// `[data] name`.
    pub data_name: String,
    /// `[data] source`.
    pub data_source: String,
    /// The data file.
    pub data_file: String,
    /// The prior weight, if any.
    pub prior_weight: Option<f64>,
    /// The `--set` overrides (not fitted).
    pub overrides: Vec<Override>,
    /// Whether the iteration converged.
    pub converged: bool,
    /// Why it stopped.
    pub stop_reason: String,
    /// Accepted iterations.
    pub iterations: usize,
    /// Model evaluations.
    pub evaluations: usize,
    /// `S` at the start (data and prior).
    pub cost_before: f64,
    /// `S` after the fit.
    pub cost_after: f64,
    /// Chi-square of the data alone at the start.
    pub data_chi2_before: f64,
    /// Chi-square of the data alone after.
    pub data_chi2_after: f64,
    /// Number of measured values.
    pub measured_values: usize,
    /// Measured values minus varied parameters.
    pub degrees_of_freedom: i64,
    /// `data_chi2_after / degrees_of_freedom` (about 1 when the model fits
    /// within the stated uncertainties); `None` without degrees of freedom.
    pub reduced_chi2_after: Option<f64>,
    /// The varied parameters.
    pub parameters: Vec<FittedParameter>,
    /// Every measured value, before and after.
    pub residuals: Vec<ResidualRow>,
    /// The mode pairing at the start.
    pub pairing_before: Vec<Pair>,
    /// The mode pairing after the fit.
    pub pairing_after: Vec<Pair>,
    /// The iterations at which the pairing changed.
    pub pairing_changes: Vec<PairingChange>,
    /// Identifiability from the start's sensitivities.
    pub identifiability_before: Identifiability,
    /// Identifiability from the optimum's sensitivities.
    pub identifiability_after: Identifiability,
    /// The accepted iterations.
    pub history: Vec<IterationRecord>,
    /// The profile, if asked for.
    pub profile: Option<Profile>,
}

/// The problem as the LM sees it, recording the pairing as it changes.
struct Adapter<'p, 'a> {
    problem: &'p Problem<'a>,
    fixed: Option<(usize, f64)>,
    last: Option<Evaluation>,
    accepted_pairs: Vec<(usize, usize)>,
    changes: Vec<PairingChange>,
}

fn pair_keys(p: &[Pair]) -> Vec<(usize, usize)> {
    p.iter().map(|p| (p.item, p.mode)).collect()
}

impl LeastSquares for Adapter<'_, '_> {
    fn evaluate(&mut self, x: &[f64]) -> Result<(DVector<f64>, DMatrix<f64>), String> {
        let e = self.problem.evaluate(x).map_err(|e| e.to_string())?;
        let (r, mut j) = self.problem.residuals(&e, x);
        if let Some((c, _)) = self.fixed {
            j.column_mut(c).fill(0.0);
        }
        self.last = Some(e);
        Ok((r, j))
    }
    fn accepted(&mut self, iteration: usize) {
        if let Some(e) = &self.last {
            let keys = pair_keys(&e.pairs);
            if keys != self.accepted_pairs {
                self.accepted_pairs = keys;
                self.changes.push(PairingChange { iteration, pairs: e.pairs.clone() });
            }
        }
    }
}

/// `(J^T J + w^2 I)^+` on the directions with singular values above the
/// rank tolerance (with a prior every direction is kept).
fn covariance(j_data: &DMatrix<f64>, prior: Option<f64>) -> DMatrix<f64> {
    let k = j_data.ncols();
    let mut a = j_data.transpose() * j_data;
    if let Some(w) = prior {
        for i in 0..k {
            a[(i, i)] += w * w;
        }
        return a.clone().try_inverse().unwrap_or_else(|| pinv_sym(&a));
    }
    let (s, v) = identify::full_svd(j_data);
    identify::range_covariance(&s, &v)
}

fn pinv_sym(a: &DMatrix<f64>) -> DMatrix<f64> {
    let e = a.clone().symmetric_eigen();
    let max = e.eigenvalues.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    let mut out = DMatrix::zeros(a.nrows(), a.ncols());
    for i in 0..a.nrows() {
        let l = e.eigenvalues[i];
        if l.abs() > 1e-16 * max && max > 0.0 {
            let v: DVector<f64> = e.eigenvectors.column(i).into_owned();
            out += &v * v.transpose() / l;
        }
    }
    out
}

fn chi2(r: &DVector<f64>, m: usize) -> f64 {
    r.rows(0, m).norm_squared()
}

/// Fits the parameters `options.vary` of `asm` to `data` (docs/fit.md).
/// Nonlinear suspension elements enter by `asm`'s linearisation rule.
pub fn run(asm: &Assembler, data: &MeasuredData, options: &FitOptions) -> Result<FitResult, JobError> {
    let problem = Problem::new(asm, data, &options.vary, &options.bounds, &options.overrides, options.prior_weight)?;
    if !(options.identified_within.is_finite() && options.identified_within > 0.0) {
        return Err(JobError::Spec(format!(
            "the identification threshold must be finite and > 0, got {}",
            options.identified_within
        )));
    }
    let model = &asm.model;
    let k = problem.varied.len();
    let m = problem.rows.len();
    let mut warnings = Vec::new();
    if let Some(dm) = &data.model {
        if dm != &model.name {
            warnings.push(format!("the data file is for model '{dm}', fitted to model '{}'", model.name));
        }
    }
    let x0 = vec![0.0; k];
    let e0 = problem.evaluate(&x0)?;
    let (r0, j0) = problem.residuals(&e0, &x0);
    let names: Vec<String> = problem.varied.iter().map(|v| v.name.clone()).collect();
    let relative: Vec<bool> = problem.varied.iter().map(|v| v.relative).collect();
    let units: Vec<String> = problem.varied.iter().map(|v| v.unit.clone()).collect();
    let within = options.identified_within;
    let id_before = identify::analyse(&j0.rows(0, m).into_owned(), &names, &relative, &units, within);
    let (lo, hi) = problem.scaled_bounds();
    let mut adapter = Adapter {
        problem: &problem,
        fixed: None,
        last: None,
        accepted_pairs: pair_keys(&e0.pairs),
        changes: Vec::new(),
    };
    let lm_opts = lm::Options { max_iterations: options.max_iterations, ..lm::Options::default() };
    let out = lm::minimize(&mut adapter, &x0, &lo, &hi, &lm_opts).map_err(FitError::Numeric)?;
    let pairing_changes = std::mem::take(&mut adapter.changes);
    let e1 = problem.evaluate(&out.x)?;
    let (r1, j1) = problem.residuals(&e1, &out.x);
    let j_data = j1.rows(0, m).into_owned();
    // Identifiability per relative change of the current values (so that
    // a singular vector names a power product of the parameters there).
    let mut j_here = j_data.clone();
    for (c, v) in problem.varied.iter().enumerate() {
        if v.relative {
            let f = (v.start + v.scale * out.x[c]).abs() / v.scale;
            j_here.column_mut(c).scale_mut(f);
        }
    }
    let id_after = identify::analyse(&j_here, &names, &relative, &units, within);
    let cov = covariance(&j_data, options.prior_weight);
    // Influence: dx = -G r0 with G = cov J_data^T (data rows; the prior's
    // residuals are 0 at the start).
    let g = &cov * j_data.transpose();
    let fitted = problem.values_at(&out.x);
    let mut parameters = Vec::with_capacity(k);
    for (j, v) in problem.varied.iter().enumerate() {
        let p = &model.parameters[v.index];
        let value = fitted[j];
        let at_bound = if out.x[j] <= lo[j] && lo[j].is_finite() {
            Some("lower".to_string())
        } else if out.x[j] >= hi[j] && hi[j].is_finite() {
            Some("upper".to_string())
        } else {
            None
        };
        let data_sd = id_after.std_dev_relative[j];
        let identified = id_after.identified[j] && at_bound.is_none();
        let sd = identified.then(|| cov[(j, j)].max(0.0).sqrt() * v.scale);
        let interval = sd.map(|s| [value - Z95 * s, value + Z95 * s]);
        let combos: Vec<&str> = id_after
            .combinations
            .iter()
            .filter(|c| c.determined && c.coefficients[j].abs() > 0.05)
            .map(|c| c.text.as_str())
            .collect();
        let status = if let Some(b) = &at_bound {
            format!("on the {b} bound: the data push it beyond; no interval")
        } else if identified {
            "identified".to_string()
        } else {
            match data_sd {
                None if combos.is_empty() => "not identified: the data do not depend on it".to_string(),
                None => format!("not identified: it enters the data only through {}", combos.join("; ")),
                Some(s) => format!(
                    "not identified: the data determine it only to +-{:.0} % (95 %), beyond the {:.0} % threshold",
                    100.0 * Z95 * s,
                    100.0 * within
                ),
            }
        };
        // With a prior, say what holds a parameter the data do not.
        let status = match options.prior_weight {
            Some(_) if !identified && at_bound.is_none() => format!(
                "{status}; with the prior: +-{:.0} % (95 %, data and prior together)",
                100.0 * Z95 * cov[(j, j)].max(0.0).sqrt() * v.scale / value.abs().max(f64::MIN_POSITIVE)
            ),
            _ => status,
        };
        // Per-item share of the linearized change.
        let mut by_item: Vec<(usize, f64)> = Vec::new();
        for (i, row) in problem.rows.iter().enumerate() {
            let c = -g[(j, i)] * r0[i] * v.scale;
            match by_item.iter_mut().find(|b| b.0 == row.item) {
                Some(b) => b.1 += c,
                None => by_item.push((row.item, c)),
            }
        }
        let total: f64 = by_item.iter().map(|b| b.1.abs()).sum();
        let mut moved_by: Vec<Influence> = by_item
            .iter()
            .filter(|b| total > 0.0 && b.1.abs() >= 0.05 * total)
            .map(|&(item, c)| Influence {
                item,
                name: problem.rows.iter().find(|r| r.item == item).map(|r| r.name.clone()).unwrap_or_default(),
                change_si: c,
                share: c.abs() / total,
            })
            .collect();
        moved_by.sort_by(|a, b| b.share.total_cmp(&a.share));
        let text_before = match &p.unit {
            Some(u) => format!("{} {u}", p.text),
            None => p.text.clone(),
        };
        parameters.push(FittedParameter {
            name: v.name.clone(),
            unit: v.unit.clone(),
            start_value_si: v.start,
            fitted_value_si: value,
            change_ratio: (v.start != 0.0).then(|| value / v.start - 1.0),
            scale_si: v.scale,
            lower_bound_si: v.lower.is_finite().then_some(v.lower),
            upper_bound_si: v.upper.is_finite().then_some(v.upper),
            at_bound,
            identified,
            std_dev_si: sd,
            interval_95_si: interval,
            data_std_dev_relative: data_sd,
            status,
            moved_by,
            text_before,
            source_before: p.source.clone(),
        });
    }
    let residuals = problem
        .rows
        .iter()
        .enumerate()
        .map(|(i, row)| ResidualRow {
            item: row.item,
            name: row.name.clone(),
            label: row.label.clone(),
            quantity: row.kind,
            unit: row.unit.clone(),
            at_frequency_hz: row.at_frequency_hz,
            measured: row.measured,
            sigma: row.sigma,
            model_before: e0.values[i],
            model_after: e1.values[i],
            normalized_before: r0[i],
            normalized_after: r1[i],
        })
        .collect();
    let dof = m as i64 - k as i64;
    let data_chi2_after = chi2(&r1, m);
    if !out.stop.converged() {
        warnings.push(format!("the fit did not converge: {}", out.stop.describe()));
    }
    if dof > 0 && data_chi2_after / dof as f64 > 4.0 {
        warnings.push(format!(
            "chi-square per degree of freedom is {:.1}: the model does not fit the data within the stated uncertainties (or the uncertainties are too small); the intervals assume it does",
            data_chi2_after / dof as f64
        ));
    }
    for p in &e1.pairs {
        if let Some(mac) = p.mac.filter(|m| *m < 0.8) {
            let row = problem.rows.iter().find(|r| r.item == p.item);
            warnings.push(format!(
                "{}: paired with model mode {} ({}) at MAC {mac:.2} only",
                row.map(|r| r.name.as_str()).unwrap_or("?"),
                p.mode,
                p.label
            ));
        }
    }
    for par in &parameters {
        if !par.identified && par.at_bound.is_none() {
            warnings.push(format!("{}: {}", par.name, par.status));
        }
    }
    let not_determined: Vec<&str> =
        id_after.combinations.iter().filter(|c| !c.determined).map(|c| c.text.as_str()).collect();
    let mut notes = Vec::new();
    if !not_determined.is_empty() {
        notes.push(format!(
            "combinations the data do not determine (scaled singular vectors; see identifiability): {}",
            not_determined.join("; ")
        ));
    }
    if !options.overrides.is_empty() {
        notes.push(
            "the --set values of parameters that are not varied are used in the fit but not written to the updated model"
                .into(),
        );
    }
    let profile = match &options.profile {
        Some(name) => Some(profile(&problem, name, &out, &parameters, options)?),
        None => None,
    };
    let method = vec![
        "weighted least squares, S = sum ((y_model - y_measured) / sigma)^2, magnitudes as relative errors, phases wrapped".into(),
        "Levenberg-Marquardt with box bounds (Levenberg damping mu I, Nielsen's update)".into(),
        "Jacobian: exact symbolic sensitivities of M, C, K, B chained through the derived parameters (rail_core::sensitivity); output lever arms by central difference".into(),
        "variables scaled by the start values' magnitudes: x = (p - p_start) / |p_start|".into(),
        "modes paired at every evaluation by |df|/f + |dzeta| + (1 - MAC), greedy, one model mode per measured one".into(),
        format!(
            "intervals: +-1.96 sd from the linearized covariance (J^T J{})^-1 with the stated measurement sigmas (not rescaled by chi-square); a parameter is identified when its data-only 95 % half-width is within {:.0} % of its value",
            if options.prior_weight.is_some() { " + w^2 I" } else { "" },
            100.0 * within
        ),
    ];
    let mut about = About::linear(asm);
    about.provenance.extend(method);
    about.notes.extend(notes);
    about.warnings.extend(warnings);
    let result = FitResult {
        about,
        data_name: data.name.clone(),
        data_source: data.source.clone(),
        data_file: data.file.clone(),
        prior_weight: options.prior_weight,
        overrides: options.overrides.iter().map(|(name, v)| Override { name: name.clone(), value_si: *v }).collect(),
        converged: out.stop.converged(),
        stop_reason: out.stop.describe().to_string(),
        iterations: out.history.len(),
        evaluations: out.evaluations + 2,
        cost_before: r0.norm_squared(),
        cost_after: r1.norm_squared(),
        data_chi2_before: chi2(&r0, m),
        data_chi2_after,
        measured_values: m,
        degrees_of_freedom: dof,
        reduced_chi2_after: (dof > 0).then(|| data_chi2_after / dof as f64),
        parameters,
        residuals,
        pairing_before: e0.pairs,
        pairing_after: e1.pairs,
        pairing_changes,
        identifiability_before: id_before,
        identifiability_after: id_after,
        history: out
            .history
            .iter()
            .enumerate()
            .map(|(i, h)| IterationRecord {
                iteration: i + 1,
                cost: h.cost,
                mu: h.mu,
                step_relative: h.step,
                rejected: h.rejected,
            })
            .collect(),
        profile,
    };
    finish("fit", result)
}

/// The profile of the cost over one varied parameter (module `Profile`).
fn profile(
    problem: &Problem,
    name: &str,
    opt: &lm::Outcome,
    parameters: &[FittedParameter],
    options: &FitOptions,
) -> Result<Profile, FitError> {
    let j = problem
        .varied
        .iter()
        .position(|v| v.name == name)
        .ok_or_else(|| FitError::Spec(format!("--profile {name}: not a varied parameter (--vary)")))?;
    let v = &problem.varied[j];
    let n = options.profile_points.clamp(3, 101);
    let (lo, hi) = problem.scaled_bounds();
    // +-3 standard deviations where known, else +-50 % of the scale.
    let half = parameters[j].std_dev_si.map(|s| 3.0 * s / v.scale).unwrap_or(0.5);
    let (a, b) = ((opt.x[j] - half).max(lo[j]), (opt.x[j] + half).min(hi[j]));
    let mut values_si = Vec::with_capacity(n);
    let mut delta_cost = Vec::with_capacity(n);
    let lm_opts = lm::Options { max_iterations: options.max_iterations, ..lm::Options::default() };
    for i in 0..n {
        let xj = a + (b - a) * i as f64 / (n - 1) as f64;
        let (mut l, mut h) = (lo.clone(), hi.clone());
        l[j] = xj;
        h[j] = xj;
        let mut start = opt.x.clone();
        start[j] = xj;
        let mut ad =
            Adapter { problem, fixed: Some((j, xj)), last: None, accepted_pairs: Vec::new(), changes: Vec::new() };
        let c = lm::minimize(&mut ad, &start, &l, &h, &lm_opts).ok().map(|o| o.cost - opt.cost);
        values_si.push(v.start + v.scale * xj);
        delta_cost.push(c.filter(|c| c.is_finite()).map(|c| c.max(0.0)));
    }
    // The 95 % profile interval: where delta_cost crosses 3.841 on each side of the minimum.
    const CHI2_95_1: f64 = 3.841_458_820_694_124;
    let imin = (0..n)
        .min_by(|&p, &q| delta_cost[p].unwrap_or(f64::INFINITY).total_cmp(&delta_cost[q].unwrap_or(f64::INFINITY)));
    let cross = |i0: usize, i1: usize| -> Option<f64> {
        let (c0, c1) = (delta_cost[i0]?, delta_cost[i1]?);
        if (c0 - CHI2_95_1) * (c1 - CHI2_95_1) > 0.0 || c0 == c1 {
            return None;
        }
        let t = (CHI2_95_1 - c0) / (c1 - c0);
        Some(values_si[i0] + t * (values_si[i1] - values_si[i0]))
    };
    let mut interval = [None, None];
    if let Some(im) = imin {
        interval[0] = (0..im).rev().find_map(|i| cross(i + 1, i));
        interval[1] = (im..n - 1).find_map(|i| cross(i, i + 1));
    }
    Ok(Profile { parameter: name.to_string(), unit: v.unit.clone(), values_si, delta_cost, interval_95_si: interval })
}

/// The model file rewritten with the fitted values.
#[derive(Clone, Debug)]
pub struct UpdatedModel {
    /// The new file text.
    pub text: String,
    /// The largest difference between a value the rewritten model
    /// predicts and the fit's, in standard deviations of the measurement
    /// (a check that the file reproduces the fit; the values are written
    /// to 9 significant digits).
    pub reproduction_sigma: f64,
}

/// The model file of `model` with every varied parameter set to its
/// fitted value and a `source` citing the fit (docs/fit.md), every other
/// byte unchanged; then loaded again and checked to reproduce the fitted
/// values.
pub fn updated_model(asm: &Assembler, data: &MeasuredData, result: &FitResult) -> Result<UpdatedModel, JobError> {
    Ok(updated(asm, data, result)?)
}

fn updated(asm: &Assembler, data: &MeasuredData, result: &FitResult) -> Result<UpdatedModel, FitError> {
    let model = &asm.model;
    let updates: Vec<Update> = result
        .parameters
        .iter()
        .map(|p| Update { name: p.name.clone(), value_si: p.fitted_value_si, source: source_line(p, result) })
        .collect();
    let text = rewrite::rewrite(model.source_text(), &model.file, &updates).map_err(FitError::Spec)?;
    let base = std::path::Path::new(&model.file).parent();
    let reloaded = Model::from_str_in(&text, &model.file, base)
        .map_err(|e| FitError::Numeric(format!("the rewritten model does not load: {e}")))?;
    // The same linearisation of nonlinear elements as the fit's.
    let asm2 = Assembler::new(reloaded)?.with_linearization(asm.linearization().clone());
    let vary: Vec<String> = result.parameters.iter().map(|p| p.name.clone()).collect();
    let overrides: Vec<(String, f64)> = result.overrides.iter().map(|o| (o.name.clone(), o.value_si)).collect();
    let prob = Problem::new(&asm2, data, &vary, &[], &overrides, None)?;
    let e = prob.evaluate(&vec![0.0; vary.len()])?;
    let reproduction_sigma = result
        .residuals
        .iter()
        .zip(&e.values)
        .map(|(r, y)| {
            let d = match r.quantity {
                RowKind::FrfMagnitude => (y / r.model_after).ln() * r.measured / r.sigma,
                RowKind::FrfPhase => crate::analysis::fit::wrap(y - r.model_after) / r.sigma,
                _ => (y - r.model_after) / r.sigma,
            };
            d.abs()
        })
        .fold(0.0, f64::max);
    Ok(UpdatedModel { text, reproduction_sigma })
}

/// The `source` of a fitted parameter in the updated model file.
fn source_line(p: &FittedParameter, r: &FitResult) -> String {
    // Four significant digits: an interval's ends need no more.
    let num = |x: f64| format!("{:.4e}", x).parse::<f64>().map(rewrite::number).unwrap_or_else(|_| rewrite::number(x));
    let what = if let Some([a, b]) = p.interval_95_si {
        let by: Vec<String> =
            p.moved_by.iter().take(3).map(|m| format!("{} {:.0} %", m.name, 100.0 * m.share)).collect();
        format!(
            "95 % interval [{}, {}] {}{}",
            num(a),
            num(b),
            p.unit,
            if by.is_empty() { String::new() } else { format!(", moved by {}", by.join(", ")) }
        )
    } else {
        format!("{} (value kept from the fit, not a confident one)", p.status.to_uppercase())
    };
    let before = match &p.source_before {
        Some(s) => format!("was {} ({s})", p.text_before),
        None => format!("was {}", p.text_before),
    };
    format!("rail fit to {} ({}; {}): {what}; {before}", r.data_file, r.data_name, r.data_source)
}
