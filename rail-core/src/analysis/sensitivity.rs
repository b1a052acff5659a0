//! Parameter sensitivities of the natural frequencies and of the hunting
//! critical speed, from exact symbolic derivatives of the matrix entries.
//!
//! **Parameters through derived parameters.** Each parameter `p_k` is
//! defined by an expression `e_k` in other parameters. The sensitivity to
//! a parameter `p_j` treats `p_j` as the quantity varied, as `--set p_j=...`
//! does: its own inputs stay fixed and every parameter that uses it follows.
//! The total derivatives `T_jk = d p_k / d p_j` come by forward chain rule
//! in the model's evaluation order (`model.eval_order`):
//!
//! ```text
//! T_jj = 1,   T_jk = sum_s (d e_k / d p_s) T_js   (k after j),   else 0,
//! ```
//!
//! with `d e_k / d p_s` from [`Expr::diff`] evaluated at the nominal values.
//! The contact functions `kalker_*` have no symbolic derivative: for an
//! expression containing one, the partial `d e_k / d p_s` is a central
//! finite difference of that expression alone, with step
//! `h = 1e-6 max(|p_s|, 1e-6)` (truncation error ~ h^2, round-off
//! ~ 1e-16/h: about 1e-10 relative). A parameter whose value is not finite
//! (e.g. `R_w = inf`) is not differentiated (its sensitivities are NaN).
//!
//! **Matrix derivatives.** For every entry `a(p, v)` of M, K = K_susp +
//! K_contact, C = C_susp + C_contact and K_susp, the partials `d a / d p_s`
//! and `d a / d v` are exact symbolic derivatives (finite differences only
//! for an entry that itself calls a `kalker_*` function), and
//! `d A / d p_j = sum_s (d A / d p_s) T_js`.
//!
//! **Natural modes** of (M, K_susp), mass-normalized shapes `phi`:
//! `d(omega^2)/dp = phi^T (dK_susp/dp - omega^2 dM/dp) phi` and
//! `df/dp = d(omega^2)/dp / (8 pi^2 f)`. For a cluster of repeated
//! frequencies (relative gap in omega^2 below 1e-6) the individual
//! derivatives are not defined; the derivative of the cluster's mean,
//! `trace(Phi_c^T (dK - omega^2 dM) Phi_c) / n_c`, is reported for each
//! member. Rigid modes (f = 0) are skipped.
//!
//! **Critical speed**: implicit function theorem on `Re lambda(v, p) = 0`,
//! `dv/dp = -(d Re lambda / dp) / (d Re lambda / dv)`, with the eigenvalue
//! derivative `d lambda = w^T (dA) x / (w^T x)` from the right eigenvector x
//! and the left eigenvector w (a row of V^-1), and
//! `dA = [0 0; -M^-1 (dK - dM M^-1 K)  -M^-1 (dC - dM M^-1 C)]`, and with
//! the suspension elements' internal states the blocks of
//! `eigenvalue_derivative` (the whole (2n + m) first-order system).
//!
//! **Linearised elements.** A nonlinear element enters the matrices through
//! its linear equivalent `eq[i]` (tangent or describing function), a
//! function of the parameters its law uses (count, clearance, normal load,
//! velocity scale ...) but not symbolic: its partials are central
//! differences of the linearisation rule, step `1e-6 max(|p|, 1e-6)`,
//! chained into the entries' symbolic derivatives. Table values are
//! numbers, not parameters, and have no sensitivity.
//!
//! **Receptances** `H = Z^-1 F` with `Z = K - w^2 M + i w C`, `F = B + i w
//! B_rate`: `dH/dp = Z^-1 (dF/dp - dZ/dp H)` ([`receptance_derivatives`]).
//! The pieces are public for model updating (`analysis::fit`):
//! [`system_derivatives`] (every matrix, chosen parameters, the speed),
//! [`natural_frequency_derivatives`], [`eigenvalue_derivatives`].
//!
//! Normalized sensitivities `(p / y) dy/dp` are unit-free: the relative
//! change of y per relative change of p.

use crate::assemble::{equivalent_index, Assembler, Matrices, SymMatrix};
use crate::damped::{self, Decomposition};
use crate::modal::{self, NaturalModes};
use crate::model::{Model, ModelError};
use crate::stability::{self, StabilityError, StabilityResult};
use crate::symbolic::Expr;
use crate::system::Internal;
use nalgebra::{DMatrix, DVector};
use num_complex::Complex64;
use std::collections::BTreeMap;

/// Errors of the sensitivity analysis.
#[derive(Debug, thiserror::Error)]
pub enum SensitivityError {
    /// The model or a parameter override is invalid.
    #[error("{0}")]
    Model(#[from] ModelError),
    /// The stability sweep behind the critical-speed sensitivity failed.
    #[error("{0}")]
    Stability(#[from] StabilityError),
    /// A derivative or eigen-computation failed; the message says which.
    #[error("{0}")]
    Numeric(String),
    /// The natural modes could not be computed.
    #[error(transparent)]
    Modal(#[from] crate::modal::ModalError),
    /// The state matrix could not be formed.
    #[error(transparent)]
    Damped(#[from] crate::damped::DampedError),
    /// The sweep found no critical speed; the field is the sweep's verdict.
    #[error("no critical speed on the speed grid ({0}), so there is no critical-speed sensitivity")]
    NoCriticalSpeed(String),
}

/// Central-difference step for the value `x`.
fn fd_step(x: f64) -> f64 {
    1e-6 * x.abs().max(1e-6)
}

/// `d e / d s` at the values given by `lookup`, symbolic when possible,
/// else a central difference of `e` in `s` alone.
fn partial(e: &Expr, s: &str, lookup: &dyn Fn(&str) -> Option<f64>) -> Result<f64, String> {
    match e.diff(s) {
        Ok(d) => d.eval(lookup),
        Err(_) => {
            let x = lookup(s).ok_or_else(|| format!("no value for '{s}'"))?;
            let h = fd_step(x);
            let at = |xs: f64| e.eval(&|n: &str| if n == s { Some(xs) } else { lookup(n) });
            Ok((at(x + h)? - at(x - h)?) / (2.0 * h))
        }
    }
}

/// `T[j][k] = d p_k / d p_j` (see the module documentation); row j is NaN
/// for a parameter whose value is not finite.
pub fn parameter_jacobian(model: &Model, values: &[f64]) -> Result<Vec<Vec<f64>>, SensitivityError> {
    parameter_jacobian_fixed(model, values, &[])
}

/// [`parameter_jacobian`] when the parameters `fixed` (indices) are set to
/// constants, as `--set` does: a fixed parameter no longer follows its
/// inputs, so no chain runs through it (`T[j][k] = 0` for every `j != k`
/// when k is fixed). A fit varies several parameters at once and so fixes
/// them all; `--set` overrides of derived parameters are fixed too.
pub fn parameter_jacobian_fixed(
    model: &Model,
    values: &[f64],
    fixed: &[usize],
) -> Result<Vec<Vec<f64>>, SensitivityError> {
    let all: Vec<usize> = (0..model.parameters.len()).collect();
    Ok(jacobian_rows(model, values, &all, fixed)?.0)
}

/// The rows `params` of [`parameter_jacobian_fixed`] (in that order), and
/// which parameters depend on some of them (the others' columns are 0).
/// Only the partials of those dependents are taken, so a fit of a few
/// stiffnesses does not difference the `kalker_*` coefficients.
fn jacobian_rows(
    model: &Model,
    values: &[f64],
    params: &[usize],
    fixed: &[usize],
) -> Result<(Vec<Vec<f64>>, Vec<bool>), SensitivityError> {
    let np = model.parameters.len();
    let index: std::collections::HashMap<&str, usize> =
        model.parameters.iter().enumerate().map(|(i, p)| (p.name.as_str(), i)).collect();
    let lookup = |n: &str| index.get(n).map(|&j| values[j]);
    let symbols: Vec<Vec<(String, usize)>> = model
        .parameters
        .iter()
        .map(|p| p.expr.symbols().into_iter().filter_map(|s| index.get(s.as_str()).map(|&i| (s, i))).collect())
        .collect();
    let is_fixed = |k: usize| fixed.contains(&k);
    let mut reach = vec![false; np];
    for &j in params {
        reach[j] = true;
    }
    for &k in &model.eval_order {
        if !reach[k] && !is_fixed(k) && symbols[k].iter().any(|(_, s)| reach[*s]) {
            reach[k] = true;
        }
    }
    // Local partials: local[k] = [(s, d e_k / d p_s)].
    let mut local: Vec<Vec<(usize, f64)>> = vec![Vec::new(); np];
    for (k, p) in model.parameters.iter().enumerate() {
        if is_fixed(k) || !reach[k] {
            continue;
        }
        for (s, si) in &symbols[k] {
            if !values[*si].is_finite() || !reach[*si] {
                continue;
            }
            let d = partial(&p.expr, s, &lookup)
                .map_err(|e| SensitivityError::Numeric(format!("d {} / d {s}: {e}", p.name)))?;
            local[k].push((*si, d));
        }
    }
    let mut rows = Vec::with_capacity(params.len());
    for &j in params {
        if !values[j].is_finite() {
            rows.push(vec![f64::NAN; np]);
            continue;
        }
        let mut t = vec![0.0; np];
        t[j] = 1.0;
        for &k in &model.eval_order {
            if k == j || !reach[k] {
                continue;
            }
            t[k] = local[k].iter().map(|&(si, d)| if d == 0.0 { 0.0 } else { d * t[si] }).sum();
        }
        rows.push(t);
    }
    Ok((rows, reach))
}

/// The nonlinear elements' linear equivalents `eq[i]` at the nominal
/// values and their partial derivatives with respect to the parameters
/// their laws use, by central differences (step [`fd_step`]) of the
/// linearisation rule (a table or describing function has no symbolic
/// derivative).
struct Equivalents {
    values: Vec<Option<f64>>,
    partials: Vec<Vec<(usize, f64)>>,
}

impl Equivalents {
    fn new(asm: &Assembler, values: &[f64]) -> Result<Equivalents, SensitivityError> {
        let model = &asm.model;
        let nominal = asm.equivalents(values)?;
        let mut partials = vec![Vec::new(); model.elements.len()];
        for (i, e) in model.elements.iter().enumerate() {
            if nominal[i].is_none() {
                continue;
            }
            for s in e.law_symbols() {
                let Some(k) = model.parameter_index(&s) else { continue };
                if !values[k].is_finite() {
                    continue;
                }
                let h = fd_step(values[k]);
                let at = |x: f64| -> Result<f64, SensitivityError> {
                    let mut p = values.to_vec();
                    p[k] = x;
                    Ok(crate::assemble::equivalents_at(model, &p, asm.linearization())?[i].unwrap_or(f64::NAN))
                };
                partials[i].push((k, (at(values[k] + h)? - at(values[k] - h)?) / (2.0 * h)));
            }
        }
        Ok(Equivalents { values: nominal, partials })
    }
}

/// Numeric partial derivatives of one symbolic matrix: slot -> matrix,
/// slot `np` being the speed `v`, in the parameters `wanted` marks (all
/// when `None`) and v. An entry's linear equivalent `eq[i]` of a nonlinear
/// element contributes through its own partials (chain rule).
fn matrix_partials(
    model: &Model,
    sym: &SymMatrix,
    values: &[f64],
    v: Option<f64>,
    eq: &Equivalents,
    wanted: Option<&[bool]>,
) -> Result<BTreeMap<usize, DMatrix<f64>>, SensitivityError> {
    let np = model.parameters.len();
    let lookup = |n: &str| {
        if n == "v" {
            v
        } else if let Some(i) = equivalent_index(n) {
            eq.values.get(i).copied().flatten()
        } else {
            model.parameter_index(n).map(|j| values[j])
        }
    };
    let mut out: BTreeMap<usize, DMatrix<f64>> = BTreeMap::new();
    for ((i, j), e) in &sym.entries {
        for s in e.symbols() {
            if let Some(el) = equivalent_index(&s) {
                let d = partial(e, &s, &lookup)
                    .map_err(|m| SensitivityError::Numeric(format!("d [{i}, {j}] / d {s}: {m}")))?;
                for &(k, de) in eq.partials[el].iter().filter(|(k, _)| wanted.is_none_or(|w| w[*k])) {
                    out.entry(k).or_insert_with(|| DMatrix::zeros(sym.rows, sym.cols))[(*i, *j)] += d * de;
                }
                continue;
            }
            let slot = if s == "v" {
                np
            } else {
                match model.parameter_index(&s) {
                    Some(k) => k,
                    None => continue,
                }
            };
            if slot == np && v.is_none() {
                continue;
            }
            if slot < np && (!values[slot].is_finite() || wanted.is_some_and(|w| !w[slot])) {
                continue;
            }
            let d = partial(e, &s, &lookup).map_err(|m| {
                let name = |k: usize| if k < model.ndof() { model.dof_name(k) } else { k.to_string() };
                SensitivityError::Numeric(format!("d [{}, {}] / d {s}: {m}", name(*i), name(*j)))
            })?;
            out.entry(slot).or_insert_with(|| DMatrix::zeros(sym.rows, sym.cols))[(*i, *j)] += d;
        }
    }
    Ok(out)
}

/// `d Mat / d p_j = sum_s partials[s] T[j][s]` (+ `dv` times the speed
/// partial), an `n x n` matrix ([`total_shaped`] for other shapes).
fn total(partials: &BTreeMap<usize, DMatrix<f64>>, t_row: &[f64], dv: f64, n: usize) -> DMatrix<f64> {
    total_shaped(partials, t_row, dv, n, n)
}

/// [`total`] for a matrix of `rows x cols` (the input matrices are n x ni).
fn total_shaped(
    partials: &BTreeMap<usize, DMatrix<f64>>,
    t_row: &[f64],
    dv: f64,
    rows: usize,
    cols: usize,
) -> DMatrix<f64> {
    let np = t_row.len();
    let mut out = DMatrix::zeros(rows, cols);
    for (&s, d) in partials {
        let w = if s == np { dv } else { t_row[s] };
        if w != 0.0 && w.is_finite() {
            out += d * w;
        }
    }
    out
}

/// Sensitivities of one natural frequency.
#[derive(Clone, Debug)]
pub struct FrequencySensitivity {
    /// Mode number (0-based, ascending frequency, rigid modes included).
    pub mode: usize,
    /// Natural frequency [Hz].
    pub frequency_hz: f64,
    /// Mode label (dominant DOFs by energy).
    pub label: String,
    /// Size of the cluster of repeated frequencies this mode belongs to
    /// (1: simple); for a cluster the derivative is that of its mean.
    pub cluster: usize,
    /// `df/dp_j` [Hz per unit of p_j], one per parameter (NaN if p_j is not finite).
    pub derivative: Vec<f64>,
    /// `(p_j / f) df/dp_j` [-].
    pub normalized: Vec<f64>,
}

/// Relative gap in omega^2 below which natural frequencies form a cluster.
pub const CLUSTER_TOLERANCE: f64 = 1e-6;

/// d f / d p for every non-rigid natural mode of (M, K_susp) and every parameter.
pub fn frequency_sensitivities(asm: &Assembler, values: &[f64]) -> Result<Vec<FrequencySensitivity>, SensitivityError> {
    let model = &asm.model;
    let mats = asm.evaluate(values, None)?;
    let lm = modal::labelled_modes(model, values, &mats.m, &mats.k_susp)?;
    let np = model.parameters.len();
    let finite: Vec<usize> = (0..np).filter(|&j| values[j].is_finite()).collect();
    let d = system_derivatives(asm, values, None, &finite, &[])?;
    let out = natural_frequency_derivatives(&lm.modes, &d)
        .into_iter()
        .map(|nf| {
            let mut derivative = vec![f64::NAN; np];
            let mut normalized = vec![f64::NAN; np];
            for (&j, &df) in finite.iter().zip(&nf.derivative) {
                derivative[j] = df;
                normalized[j] = values[j] * df / nf.frequency_hz;
            }
            FrequencySensitivity {
                mode: nf.mode,
                frequency_hz: nf.frequency_hz,
                label: lm.labels[nf.mode].clone(),
                cluster: nf.cluster,
                derivative,
                normalized,
            }
        })
        .collect();
    Ok(out)
}

/// Total derivatives of every system matrix with respect to chosen
/// parameters (and the speed), chained through the derived parameters.
#[derive(Clone, Debug)]
pub struct SystemDerivatives {
    /// The parameters differentiated (indices into `model.parameters`).
    pub parameters: Vec<usize>,
    /// `d_dp[k]`: the derivative of each matrix with respect to
    /// `parameters[k]` [matrix unit per unit of the parameter].
    pub d_dp: Vec<Matrices>,
    /// The derivative with respect to the speed v [matrix unit per m/s],
    /// when a speed was given.
    pub d_dv: Option<Matrices>,
}

/// `d A / d p_j = sum_s (d A / d p_s) T_js` for every matrix A of the
/// system and every j in `params` (module documentation), at the speed
/// `speed` [m/s] (without a speed, the speed-dependent contact matrices are
/// left zero, as [`Assembler::evaluate`] does), with the parameters `fixed`
/// held constant ([`parameter_jacobian_fixed`]). Every parameter in
/// `params` must have a finite value.
pub fn system_derivatives(
    asm: &Assembler,
    values: &[f64],
    speed: Option<f64>,
    params: &[usize],
    fixed: &[usize],
) -> Result<SystemDerivatives, SensitivityError> {
    let model = &asm.model;
    let np = model.parameters.len();
    if let Some(&j) = params.iter().find(|&&j| j >= np || !values[j].is_finite()) {
        let name = model.parameters.get(j).map(|p| p.name.as_str()).unwrap_or("?");
        return Err(SensitivityError::Numeric(format!("parameter '{name}' has no finite value to differentiate at")));
    }
    let (t, reach) = jacobian_rows(model, values, params, fixed)?;
    let (n, ni, nz) = (model.ndof(), model.ninput(), model.ninternal());
    let sys = &asm.system;
    let eq = Equivalents::new(asm, values)?;
    let parts = |sym: &SymMatrix| -> Result<BTreeMap<usize, DMatrix<f64>>, SensitivityError> {
        if speed.is_none() && !sym.independent_of("v") {
            return Ok(BTreeMap::new());
        }
        matrix_partials(model, sym, values, speed, &eq, Some(&reach))
    };
    let pm = parts(&sys.m)?;
    let pks = parts(&sys.k_susp)?;
    let pcs = parts(&sys.c_susp)?;
    let pkc = parts(&sys.k_contact)?;
    let pcc = parts(&sys.c_contact)?;
    let pb = parts(&sys.b)?;
    let pbr = parts(&sys.b_rate)?;
    let internal = if nz > 0 {
        let int = &sys.internal;
        Some((parts(&int.k_qq)?, parts(&int.k_qz)?, parts(&int.k_zz)?, parts(&int.c_zz)?))
    } else {
        None
    };
    let build = |row: &[f64], dv: f64| Matrices {
        m: total(&pm, row, dv, n),
        k_susp: total(&pks, row, dv, n),
        c_susp: total(&pcs, row, dv, n),
        k_contact: total(&pkc, row, dv, n),
        c_contact: total(&pcc, row, dv, n),
        b: total_shaped(&pb, row, dv, n, ni),
        b_rate: total_shaped(&pbr, row, dv, n, ni),
        internal: match &internal {
            Some((pqq, pqz, pzz, pcz)) => Internal {
                k_qq: total(pqq, row, dv, n),
                k_qz: total_shaped(pqz, row, dv, n, nz),
                k_zz: total(pzz, row, dv, nz),
                c_zz: total(pcz, row, dv, nz),
                equivalents: Vec::new(),
            },
            None => Internal::default(),
        },
    };
    let d_dp = t.iter().map(|row| build(row, 0.0)).collect();
    let d_dv = speed.map(|_| build(&vec![0.0; np], 1.0));
    Ok(SystemDerivatives { parameters: params.to_vec(), d_dp, d_dv })
}

/// The derivative of one natural frequency of (M, K_susp).
#[derive(Clone, Debug)]
pub struct NaturalFrequencyDerivative {
    /// Mode number (0-based, ascending frequency, rigid modes included).
    pub mode: usize,
    /// Natural frequency [Hz].
    pub frequency_hz: f64,
    /// Size of the cluster of repeated frequencies this mode belongs to
    /// (1: simple); for a cluster the derivative is that of its mean.
    pub cluster: usize,
    /// `df/dp` [Hz per unit of the parameter], one per parameter of the
    /// [`SystemDerivatives`], in its order.
    pub derivative: Vec<f64>,
}

/// `df/dp = phi^T (dK_susp - omega^2 dM) phi / (8 pi^2 f)` for every
/// non-rigid, not statically unstable mode of `modes` (the natural modes of
/// the M and K_susp that `d` differentiates; mass-normalized shapes), with
/// the cluster rule of the module documentation. Rigid modes are skipped.
pub fn natural_frequency_derivatives(modes: &NaturalModes, d: &SystemDerivatives) -> Vec<NaturalFrequencyDerivative> {
    let nm = modes.len();
    // Clusters of consecutive modes with equal omega^2.
    let mut cluster_of: Vec<(usize, usize)> = Vec::with_capacity(nm); // (start, len)
    let mut i = 0;
    while i < nm {
        let mut j = i + 1;
        while j < nm && (modes.omega2[j] - modes.omega2[i]).abs() <= CLUSTER_TOLERANCE * modes.omega2[i].abs() {
            j += 1;
        }
        for _ in i..j {
            cluster_of.push((i, j - i));
        }
        i = j;
    }
    // Rigid modes (and every mode of a model without suspension
    // stiffness, where max omega^2 = 0) have no frequency to differentiate.
    let max_w2 = modes.omega2.iter().fold(0.0f64, |a, b| a.max(*b));
    let mut out = Vec::new();
    for (mode, &(start, len)) in cluster_of.iter().enumerate().take(nm) {
        if modes.rigid[mode] || !(modes.omega2[mode] > modal::RIGID_TOLERANCE * max_w2) {
            continue;
        }
        let w2 = modes.omega2[mode];
        let f = modes.frequency_hz(mode);
        let derivative = d
            .d_dp
            .iter()
            .map(|dj| {
                let dk = &dj.k_susp - &dj.m * w2;
                let mut dw2 = 0.0;
                for c in start..start + len {
                    let phi = modes.shapes.column(c);
                    dw2 += phi.dot(&(&dk * phi));
                }
                dw2 /= len as f64;
                dw2 / (8.0 * std::f64::consts::PI.powi(2) * f)
            })
            .collect();
        out.push(NaturalFrequencyDerivative { mode, frequency_hz: f, cluster: len, derivative });
    }
    out
}

/// Sensitivities of the critical speed.
#[derive(Clone, Debug)]
pub struct CriticalSpeedSensitivity {
    /// Critical speed [m/s] at which the derivatives are taken.
    pub speed: f64,
    /// Hunting eigenvalue at that speed [1/s].
    pub eigenvalue: Complex64,
    /// `d Re(lambda) / dv` [1/m] (positive: the mode loses damping with speed).
    pub d_re_dv: f64,
    /// `dv_crit / dp_j` [m/s per unit of p_j]; NaN if p_j is not finite.
    pub derivative: Vec<f64>,
    /// `(p_j / v_crit) dv_crit/dp_j` [-].
    pub normalized: Vec<f64>,
}

/// The first-order matrices the eigenvalue derivative is taken about:
/// `M^-1` and its products with the stiffness and damping, and with
/// internal states `C_zz^-1` and its products (module docs).
struct Base {
    minv: DMatrix<f64>,
    /// `M^-1 (K + K_qq)`, `M^-1 C`, `M^-1 K_qz`.
    x_k: DMatrix<f64>,
    x_c: DMatrix<f64>,
    x_qz: DMatrix<f64>,
    /// `C_zz^-1`, `C_zz^-1 K_zq`, `C_zz^-1 K_zz`.
    czinv: DMatrix<f64>,
    y_q: DMatrix<f64>,
    y_z: DMatrix<f64>,
}

impl Base {
    fn new(mats: &Matrices) -> Result<Base, SensitivityError> {
        let (_, minv) = damped::state_matrix(&mats.m, &mats.c(), &mats.k())?;
        let int = &mats.internal;
        let czinv = if int.is_empty() {
            DMatrix::zeros(0, 0)
        } else {
            int.c_zz.clone().lu().try_inverse().ok_or(damped::DampedError::SingularInternalDamping)?
        };
        let k = if int.is_empty() { mats.k() } else { mats.k() + &int.k_qq };
        Ok(Base {
            x_k: &minv * k,
            x_c: &minv * mats.c(),
            x_qz: &minv * &int.k_qz,
            y_q: &czinv * int.k_qz.transpose(),
            y_z: &czinv * &int.k_zz,
            czinv,
            minv,
        })
    }
}

/// `d lambda = w^T dA x / (w^T x)` for the change `d` of the system
/// matrices (a derivative of [`Matrices`], internal blocks included; module
/// docs; with internal states, `dA` also has the rows `-C_zz^-1 (dK_zq -
/// dC_zz C_zz^-1 K_zq)`, `-C_zz^-1 (dK_zz - dC_zz C_zz^-1 K_zz)` and the q''
/// row block `-M^-1 (dK_qz - dM M^-1 K_qz)`).
fn eigenvalue_derivative(b: &Base, right: &DVector<Complex64>, left: &DVector<Complex64>, d: &Matrices) -> Complex64 {
    let n = b.minv.nrows();
    let nz = b.czinv.nrows();
    let c = |a: DMatrix<f64>| a.map(|x| Complex64::new(x, 0.0));
    let dint = &d.internal;
    let dk = if dint.is_empty() { d.k() } else { d.k() + &dint.k_qq };
    let bk = c(-(&b.minv * (dk - &d.m * &b.x_k)));
    let bc = c(-(&b.minv * (d.c() - &d.m * &b.x_c)));
    let xu = right.rows(0, n).into_owned();
    let xl = right.rows(n, n).into_owned();
    let mut r = bk * &xu + bc * xl;
    let mut num: Complex64 = Complex64::new(0.0, 0.0);
    if nz > 0 {
        // A derivative with no internal blocks (none of them depends on
        // the parameter) is zero there.
        let zeros = |r: usize, c: usize| DMatrix::zeros(r, c);
        let (dkqz, dkzz, dczz) = if dint.is_empty() {
            (zeros(n, nz), zeros(nz, nz), zeros(nz, nz))
        } else {
            (dint.k_qz.clone(), dint.k_zz.clone(), dint.c_zz.clone())
        };
        let xz = right.rows(2 * n, nz).into_owned();
        r += c(-(&b.minv * (&dkqz - &d.m * &b.x_qz))) * &xz;
        let rz =
            c(-(&b.czinv * (dkqz.transpose() - &dczz * &b.y_q))) * &xu + c(-(&b.czinv * (dkzz - &dczz * &b.y_z))) * xz;
        let wz = left.rows(2 * n, nz).into_owned();
        num += wz.iter().zip(rz.iter()).map(|(a, b)| a * b).sum::<Complex64>();
    }
    let wl = left.rows(n, n).into_owned();
    num += wl.iter().zip(r.iter()).map(|(a, b)| a * b).sum::<Complex64>();
    let den: Complex64 = left.iter().zip(right.iter()).map(|(a, b)| a * b).sum();
    num / den
}

/// dv_crit/dp for every parameter, at the critical speed found by `result`
/// (implicit function theorem; see the module documentation).
pub fn critical_speed_sensitivities(
    asm: &Assembler,
    values: &[f64],
    result: &StabilityResult,
) -> Result<CriticalSpeedSensitivity, SensitivityError> {
    let model = &asm.model;
    let (Some(vc), Some(h)) = (result.critical_speed(), result.hunting.as_ref()) else {
        return Err(SensitivityError::NoCriticalSpeed(format!("{:?}", result.verdict)));
    };
    let (_, dec, mats) = stability::analyse(asm, values, vc)?;
    let i = stability::nearest_eigenvalue(&dec.values, h.eigenvalue)
        .ok_or_else(|| SensitivityError::Numeric("no eigenvalues".into()))?;
    let lambda = dec.values[i];
    let right: DVector<Complex64> = dec.vectors.column(i).into_owned();
    let left: DVector<Complex64> = dec.inverse.row(i).transpose().into_owned();
    let base = Base::new(&mats)?;
    let np = model.parameters.len();
    let finite: Vec<usize> = (0..np).filter(|&j| values[j].is_finite()).collect();
    let d = system_derivatives(asm, values, Some(vc), &finite, &[])?;
    let d_dv = d.d_dv.as_ref().ok_or_else(|| SensitivityError::Numeric("no speed derivative".into()))?;
    let dl_dv = eigenvalue_derivative(&base, &right, &left, d_dv);
    if !(dl_dv.re.abs() > 0.0) {
        return Err(SensitivityError::Numeric(format!(
            "d Re(lambda)/dv = {} at the critical speed: the crossing is tangent",
            dl_dv.re
        )));
    }
    let mut derivative = vec![f64::NAN; np];
    let mut normalized = vec![f64::NAN; np];
    for (&j, dj) in finite.iter().zip(&d.d_dp) {
        let dl = eigenvalue_derivative(&base, &right, &left, dj);
        derivative[j] = -dl.re / dl_dv.re;
        normalized[j] = values[j] * derivative[j] / vc;
    }
    Ok(CriticalSpeedSensitivity { speed: vc, eigenvalue: lambda, d_re_dv: dl_dv.re, derivative, normalized })
}

/// The derivatives of one eigenvalue of the state matrix A(v).
#[derive(Clone, Debug)]
pub struct EigenvalueDerivative {
    /// The eigenvalue `lambda` [1/s].
    pub eigenvalue: Complex64,
    /// `d lambda / d p` [1/s per unit of the parameter], one per parameter
    /// of the [`SystemDerivatives`], in its order.
    pub d_dp: Vec<Complex64>,
    /// `d lambda / d v` [1/m], when the derivatives were taken at a speed.
    pub d_dv: Option<Complex64>,
}

/// `d lambda = w^T (dA) x / (w^T x)` (module documentation) for the
/// eigenvalues `indices` of a decomposed state matrix `dec` of the matrices
/// `mats`, for every parameter of `d` (and the speed, if `d` has it).
pub fn eigenvalue_derivatives(
    dec: &Decomposition,
    indices: &[usize],
    mats: &Matrices,
    d: &SystemDerivatives,
) -> Result<Vec<EigenvalueDerivative>, SensitivityError> {
    let base = Base::new(mats)?;
    let mut out = Vec::with_capacity(indices.len());
    for &i in indices {
        if i >= dec.values.len() {
            return Err(SensitivityError::Numeric(format!("no eigenvalue {i} in the decomposition")));
        }
        let right: DVector<Complex64> = dec.vectors.column(i).into_owned();
        let left: DVector<Complex64> = dec.inverse.row(i).transpose().into_owned();
        let dl = |x: &Matrices| eigenvalue_derivative(&base, &right, &left, x);
        out.push(EigenvalueDerivative {
            eigenvalue: dec.values[i],
            d_dp: d.d_dp.iter().map(dl).collect(),
            d_dv: d.d_dv.as_ref().map(dl),
        });
    }
    Ok(out)
}

/// The receptance `H = Z^-1 F` (n x ni, [`crate::frf`]) at `f_hz` [Hz]
/// and its derivatives, exact:
///
/// ```text
/// Z = K - w^2 M + i w C,   F = B + i w B_rate,
/// dH/dp = Z^-1 (dF/dp - dZ/dp H),   dZ/dp = dK/dp - w^2 dM/dp + i w dC/dp
/// ```
///
/// (the derivative of `Z H = F`), from one LU of Z; one matrix per
/// parameter of `d`, in its order. `mats` and `d` must be at one speed.
pub fn receptance_derivatives(
    mats: &Matrices,
    d: &SystemDerivatives,
    f_hz: f64,
) -> Result<(DMatrix<Complex64>, Vec<DMatrix<Complex64>>), SensitivityError> {
    let w = crate::frf::circular_frequency(f_hz).map_err(|e| SensitivityError::Numeric(e.to_string()))?;
    let singular = || SensitivityError::Numeric(format!("the dynamic stiffness is singular at {f_hz} Hz"));
    let internal = InternalStiffness::new(&mats.internal, w).ok_or_else(singular)?;
    let mut z = crate::frf::dynamic_stiffness(&mats.m, &mats.c(), &mats.k(), w);
    if let Some(int) = &internal {
        z += &int.value;
    }
    let lu = z.lu();
    let h = lu.solve(&crate::frf::forcing(&mats.b, Some(&mats.b_rate), w)).ok_or_else(singular)?;
    let h = crate::frf::check_finite(h, f_hz).map_err(|e| SensitivityError::Numeric(e.to_string()))?;
    let mut out = Vec::with_capacity(d.d_dp.len());
    for dj in &d.d_dp {
        let mut dz = crate::frf::dynamic_stiffness(&dj.m, &dj.c(), &dj.k(), w);
        if let Some(int) = &internal {
            dz += int.derivative(&mats.internal, &dj.internal, w);
        }
        let df = crate::frf::forcing(&dj.b, Some(&dj.b_rate), w);
        let rhs = df - dz * &h;
        out.push(lu.solve(&rhs).ok_or_else(singular)?);
    }
    Ok((h, out))
}

/// The internal states eliminated from the dynamic stiffness at `w`
/// ([`Internal::dynamic_stiffness`]): `K_int = K_qq - K_qz X`, `X = Z_z^-1
/// K_zq`, `Z_z = K_zz + i w C_zz`, kept with `X` and the LU of `Z_z` for
/// its derivative `dK_int = dK_qq - dK_qz X - K_qz Z_z^-1 (dK_zq - dZ_z X)`.
struct InternalStiffness {
    value: DMatrix<Complex64>,
    x: DMatrix<Complex64>,
    zz: nalgebra::LU<Complex64, nalgebra::Dyn, nalgebra::Dyn>,
}

impl InternalStiffness {
    /// `Ok(None)` without internal states; `None` inside when `Z_z` is singular.
    fn new(int: &Internal, w: f64) -> Option<Option<InternalStiffness>> {
        if int.is_empty() {
            return Some(None);
        }
        let c = |m: &DMatrix<f64>| m.map(|x| Complex64::new(x, 0.0));
        let zz =
            DMatrix::from_fn(int.len(), int.len(), |i, j| Complex64::new(int.k_zz[(i, j)], w * int.c_zz[(i, j)])).lu();
        let x = zz.solve(&c(&int.k_qz).transpose())?;
        let value = c(&int.k_qq) - c(&int.k_qz) * &x;
        Some(Some(InternalStiffness { value, x, zz }))
    }

    /// `dK_int` for the derivative `d` of the blocks `int` (zero when `d` is empty).
    fn derivative(&self, int: &Internal, d: &Internal, w: f64) -> DMatrix<Complex64> {
        let n = self.value.nrows();
        if d.is_empty() {
            return DMatrix::zeros(n, n);
        }
        let c = |m: &DMatrix<f64>| m.map(|x| Complex64::new(x, 0.0));
        let dzz = DMatrix::from_fn(d.len(), d.len(), |i, j| Complex64::new(d.k_zz[(i, j)], w * d.c_zz[(i, j)]));
        let rhs = c(&d.k_qz).transpose() - dzz * &self.x;
        // Z_z was solved once in `new`, so it is not singular here.
        let y = self.zz.solve(&rhs).unwrap_or_else(|| DMatrix::zeros(rhs.nrows(), rhs.ncols()));
        c(&d.k_qq) - c(&d.k_qz) * &self.x - c(&int.k_qz) * y
    }
}

/// Parameter indices ranked by decreasing |normalized| (NaN last).
pub fn ranking(normalized: &[f64]) -> Vec<usize> {
    let mut idx: Vec<usize> = (0..normalized.len()).collect();
    let key = |i: usize| if normalized[i].is_finite() { normalized[i].abs() } else { -1.0 };
    idx.sort_by(|&a, &b| key(b).total_cmp(&key(a)));
    idx
}
