//! The suspension elements' full characteristics in the nonlinear time
//! domain: the force contributions that [`super::nonlinear::NonlinearSystem`]
//! adds to its linear part.
//!
//! The linear part `x' = A x + ...` ([`crate::statespace::Plant`]) holds
//! every element linearised as the linear analyses have it (a nonlinear
//! element by its equivalent `n k_eq g g^T` in K or C, a Maxwell element by
//! its branch in the internal-state blocks, [`crate::system::Internal`]).
//! This module adds, for each nonlinear element with gradient g, deflection
//! `delta = g^T q` and rate `delta' = g^T q'`,
//!
//! ```text
//! q'' += -M^-1 g (F(delta, delta', F_other) - n k_eq delta)     springs and bump stops
//! q'' += -M^-1 g (F(delta, delta', F_other) - n c_eq delta')    dampers and friction
//! z'  +=  f^-1(k (delta - z)) - k (delta - z) / c_eq            a Maxwell element with a table
//! ```
//!
//! (`F` from [`rail_core::model::elements::Law::force`], `F_other` the
//! force of the element a friction's normal load comes from), so that the
//! sum is the element's full force law, whatever the linearisation rule of
//! the linear part. Its Jacobian is analytic
//! ([`rail_core::model::elements::Law::force_partials`]).
//!
//! **Clearances.** A bump stop's force has a kink at contact, where an
//! error-controlled step would straddle the kink and shrink until the
//! local error estimate allows it. [`ElementForces::event_fraction`] gives
//! the fraction of a step at which the first switching function
//! (`|delta| - s`) changes sign, by linear interpolation; the integrator
//! retakes the step to end just past the crossing (see
//! `Rosenbrock23::integrate`), so every step integrates a smooth force.

use super::SimulationError;
use crate::model::elements::{ElementKind, Law, LawKind, NormalLoadFrom};
use crate::model::Model;
use crate::response::System;
use nalgebra::DMatrix;

/// The static equilibrium of `sys` under the constant input `u`: the
/// state with `q' = 0`, `q'' = 0` and `z' = 0`, by Newton's method on
/// `(q, z)` from `x0` with the analytic Jacobian (a bump stop's kink makes
/// it semi-smooth Newton, which ends on the right segment in a few steps).
/// Stops when a step is below `1e-13` of the state's size.
pub fn static_equilibrium(
    sys: &super::nonlinear::NonlinearSystem,
    u: &[f64],
    x0: &[f64],
) -> Result<Vec<f64>, SimulationError> {
    let (ns, n) = (sys.nstate(), sys.ndof());
    if x0.len() != ns || u.len() != sys.ss.ninput() {
        return Err(SimulationError::Spec(format!(
            "static equilibrium: a state of {ns} and {} inputs expected",
            sys.ss.ninput()
        )));
    }
    let unknown: Vec<usize> = (0..n).chain(2 * n..ns).collect();
    let rows: Vec<usize> = (n..ns).collect();
    let du = vec![0.0; u.len()];
    let mut x = x0.to_vec();
    x[n..2 * n].iter_mut().for_each(|v| *v = 0.0);
    let mut f = vec![0.0; ns];
    for _ in 0..100 {
        sys.rhs(&x, u, &du, &mut f);
        let r = nalgebra::DVector::from_iterator(rows.len(), rows.iter().map(|&i| -f[i]));
        let jf = sys.jacobian(&x, u, &du);
        let j = DMatrix::from_fn(rows.len(), unknown.len(), |a, b| jf[(rows[a], unknown[b])]);
        let dx = j.lu().solve(&r).ok_or_else(|| {
            SimulationError::Spec("static equilibrium: the stiffness is singular (a free rigid-body motion)".into())
        })?;
        for (b, &c) in unknown.iter().enumerate() {
            x[c] += dx[b];
        }
        let size = unknown.iter().map(|&c| x[c] * x[c]).sum::<f64>().sqrt();
        if dx.norm() <= 1e-13 * size.max(f64::MIN_POSITIVE) {
            return Ok(x);
        }
    }
    Err(SimulationError::NonFinite("the static equilibrium (Newton did not converge in 100 steps)".into()))
}

/// The source of a friction element's extra normal load, evaluated.
#[derive(Clone, Debug)]
enum Normal {
    /// A linear spring: force `k g^T q`.
    Spring { k: f64, g: Vec<(usize, f64)> },
    /// Another element of [`ElementForces::items`] by index.
    Item(usize),
}

/// One element with its numeric gradient.
#[derive(Clone, Debug)]
struct Item {
    name: String,
    law: Law,
    /// `g = d delta / d q`, sparse.
    g: Vec<(usize, f64)>,
    /// The equivalent the linear part holds (per element, before count).
    lin: Option<f64>,
    /// The absolute state index of its internal state (Maxwell).
    z: Option<usize>,
    normal: Option<Normal>,
    /// Whether its force differs from the linear part's (else it is only a
    /// normal-load source).
    corrects: bool,
}

/// The element force contributions of one model at one parameter set (module docs).
#[derive(Clone, Debug)]
pub struct ElementForces {
    n: usize,
    items: Vec<Item>,
    minv: DMatrix<f64>,
}

impl Item {
    fn delta(&self, x: &[f64], n: usize) -> (f64, f64) {
        let d = self.g.iter().map(|&(j, a)| a * x[j]).sum();
        let r = self.g.iter().map(|&(j, a)| a * x[n + j]).sum();
        (d, r)
    }
}

impl ElementForces {
    /// The contributions of `model`'s nonlinear elements at `params`, for
    /// the linear part built from `sys` (whose `internal.equivalents` say how
    /// each element was linearised). `None` when no element is nonlinear
    /// (a linear Maxwell element is exact in the linear part).
    pub fn new(model: &Model, params: &[f64], sys: &System) -> Result<Option<ElementForces>, SimulationError> {
        if !model.has_nonlinear_elements() {
            return Ok(None);
        }
        let eq = &sys.internal.equivalents;
        if eq.len() != model.elements.len() {
            return Err(SimulationError::Spec(format!(
                "the system holds {} linear equivalents for {} suspension elements: it was not assembled from this model",
                eq.len(),
                model.elements.len()
            )));
        }
        let n = model.ndof();
        let lookup = |name: &str| model.parameter_index(name).map(|j| params[j]);
        let numeric =
            |g: Vec<(usize, crate::symbolic::Expr)>, what: &str| -> Result<Vec<(usize, f64)>, SimulationError> {
                g.into_iter()
                    .map(|(j, e)| {
                        let v = e.eval(&lookup).map_err(|m| SimulationError::Spec(format!("{what}: {m}")))?;
                        if v.is_finite() {
                            Ok((j, v))
                        } else {
                            Err(SimulationError::NonFinite(format!("the kinematics of {what}")))
                        }
                    })
                    .collect()
            };
        // Items: every element with a correction, plus those a friction's
        // normal load reads; indices by element.
        let mut index: Vec<Option<usize>> = vec![None; model.elements.len()];
        let mut items: Vec<Item> = Vec::new();
        let mut z_next = 2 * n;
        let mut z_of = vec![None; model.elements.len()];
        for (i, e) in model.elements.iter().enumerate() {
            if e.internal_states() > 0 {
                z_of[i] = Some(z_next);
                z_next += 1;
            }
        }
        let sources: Vec<usize> = model
            .elements
            .iter()
            .filter_map(|e| match &e.kind {
                ElementKind::Friction { normal_from: Some((NormalLoadFrom::Element(j), _)), .. } => Some(*j),
                _ => None,
            })
            .collect();
        for (i, e) in model.elements.iter().enumerate() {
            let corrects = e.equivalent().is_some();
            if !corrects && !sources.contains(&i) {
                continue;
            }
            let law = e.law(&lookup).map_err(|m| SimulationError::Spec(format!("{}: {m}", e.location)))?;
            let g = numeric(rail_model::assemble::gradient(model, &e.bodies, &e.point, e.direction), &e.name)?;
            index[i] = Some(items.len());
            items.push(Item { name: e.name.clone(), law, g, lin: eq[i], z: z_of[i], normal: None, corrects });
        }
        for (i, e) in model.elements.iter().enumerate() {
            let ElementKind::Friction { normal_from: Some((from, _)), .. } = &e.kind else { continue };
            let Some(it) = index[i] else { continue };
            items[it].normal = Some(match from {
                NormalLoadFrom::Spring(s) => {
                    let sp = &model.springs[*s];
                    let k = sp.coefficient.eval(&lookup).map_err(SimulationError::Spec)?;
                    Normal::Spring { k, g: numeric(rail_model::assemble::element_gradient(model, sp), &sp.name)? }
                }
                NormalLoadFrom::Element(j) => Normal::Item(index[*j].ok_or_else(|| {
                    SimulationError::Spec(format!("the normal-load source of '{}' was not built", e.name))
                })?),
            });
        }
        let minv = sys
            .m
            .clone()
            .lu()
            .try_inverse()
            .ok_or_else(|| SimulationError::Spec("the mass matrix is singular".into()))?;
        Ok(Some(ElementForces { n, items, minv }))
    }

    /// The force of item `i` at the state `x` (for a normal-load source).
    fn force_of(&self, i: usize, x: &[f64]) -> f64 {
        let it = &self.items[i];
        let (d, r) = it.delta(x, self.n);
        match (&it.law.kind, it.z) {
            (LawKind::Maxwell { k, .. }, Some(z)) => it.law.count * k * (d - x[z]),
            _ => it.law.force(d, r, 0.0),
        }
    }

    /// The extra normal load source's force at `x`, and its gradient as
    /// `(state index, dF/dx)` pairs.
    fn other(&self, it: &Item, x: &[f64]) -> (f64, Vec<(usize, f64)>) {
        match &it.normal {
            None => (0.0, Vec::new()),
            Some(Normal::Spring { k, g }) => {
                let d: f64 = g.iter().map(|&(j, a)| a * x[j]).sum();
                (k * d, g.iter().map(|&(j, a)| (j, k * a)).collect())
            }
            Some(Normal::Item(s)) => {
                let src = &self.items[*s];
                let f = self.force_of(*s, x);
                let (d, r) = src.delta(x, self.n);
                let mut grad = Vec::new();
                match (&src.law.kind, src.z) {
                    (LawKind::Maxwell { k, .. }, Some(z)) => {
                        let kk = src.law.count * k;
                        grad.extend(src.g.iter().map(|&(j, a)| (j, kk * a)));
                        grad.push((z, -kk));
                    }
                    _ => {
                        let (fd, fr, _) = src.law.force_partials(d, r, 0.0);
                        grad.extend(src.g.iter().map(|&(j, a)| (j, fd * a)));
                        grad.extend(src.g.iter().map(|&(j, a)| (self.n + j, fr * a)));
                    }
                }
                (f, grad)
            }
        }
    }

    /// Adds the contributions (module docs) at the state `x` (2n + m) to
    /// `out`, which holds the linear part's `x'`.
    pub fn add(&self, x: &[f64], out: &mut [f64]) {
        let n = self.n;
        for it in self.items.iter().filter(|it| it.corrects) {
            let (d, r) = it.delta(x, n);
            match (&it.law.kind, it.z) {
                (LawKind::Maxwell { k, .. }, Some(z)) => {
                    let lin = it.lin.unwrap_or(f64::NAN);
                    let f = k * (d - x[z]);
                    let full = it.law.maxwell_rate(d, x[z]).unwrap_or(f64::NAN);
                    out[z] += full - f / lin;
                }
                _ => {
                    let (other, _) = self.other(it, x);
                    let lin = it.law.count * it.lin.unwrap_or(0.0);
                    let lin_force = match it.law.kind {
                        LawKind::Spring { .. } | LawKind::BumpStop { .. } => lin * d,
                        _ => lin * r,
                    };
                    let df = it.law.force(d, r, other) - lin_force;
                    if df != 0.0 {
                        for &(k, gk) in &it.g {
                            for i in 0..n {
                                out[n + i] -= self.minv[(i, k)] * gk * df;
                            }
                        }
                    }
                }
            }
        }
    }

    /// Adds the Jacobian of [`Self::add`] at `x` to `j` ((2n + m) square).
    pub fn add_jacobian(&self, x: &[f64], jac: &mut DMatrix<f64>) {
        let n = self.n;
        for it in self.items.iter().filter(|it| it.corrects) {
            let (d, r) = it.delta(x, n);
            match (&it.law.kind, it.z) {
                (LawKind::Maxwell { k, .. }, Some(z)) => {
                    // z' = f^-1(k (delta - z)) - k (delta - z) / c_eq.
                    let lin = it.lin.unwrap_or(f64::NAN);
                    let comp = it.law.maxwell_compliance(d, x[z]).unwrap_or(f64::NAN);
                    let s = k * (comp - 1.0 / lin);
                    for &(c, gc) in &it.g {
                        jac[(z, c)] += s * gc;
                    }
                    jac[(z, z)] -= s;
                }
                _ => {
                    let (other, og) = self.other(it, x);
                    let (fd, fr, fo) = it.law.force_partials(d, r, other);
                    let lin = it.law.count * it.lin.unwrap_or(0.0);
                    let (fd, fr) = match it.law.kind {
                        LawKind::Spring { .. } | LawKind::BumpStop { .. } => (fd - lin, fr),
                        _ => (fd, fr - lin),
                    };
                    // d(dF)/dx as sparse (state, value).
                    let mut grad: Vec<(usize, f64)> = Vec::new();
                    if fd != 0.0 {
                        grad.extend(it.g.iter().map(|&(j, a)| (j, fd * a)));
                    }
                    if fr != 0.0 {
                        grad.extend(it.g.iter().map(|&(j, a)| (n + j, fr * a)));
                    }
                    if fo != 0.0 {
                        grad.extend(og.iter().map(|&(j, a)| (j, fo * a)));
                    }
                    for &(k, gk) in &it.g {
                        for i in 0..n {
                            let w = self.minv[(i, k)] * gk;
                            if w == 0.0 {
                                continue;
                            }
                            for &(c, v) in &grad {
                                jac[(n + i, c)] -= w * v;
                            }
                        }
                    }
                }
            }
        }
    }

    /// The fraction `theta` in (0, 1] of the step from `x0` to `x1` at which
    /// the first switching function (a bump stop's `|delta| - s`) changes
    /// sign, by linear interpolation; `None` when none does.
    pub fn event_fraction(&self, x0: &[f64], x1: &[f64]) -> Option<f64> {
        let mut first: Option<f64> = None;
        for it in &self.items {
            let (d0, _) = it.delta(x0, self.n);
            let (d1, _) = it.delta(x1, self.n);
            let (Some(s0), Some(s1)) = (it.law.switching(d0), it.law.switching(d1)) else { continue };
            if (s0 < 0.0) != (s1 < 0.0) && s0 != s1 {
                let th = (s0 / (s0 - s1)).clamp(0.0, 1.0);
                first = Some(first.map_or(th, |f: f64| f.min(th)));
            }
        }
        first
    }

    /// Whether some bump stop is in contact at `x`.
    pub fn in_contact(&self, x: &[f64]) -> bool {
        self.items.iter().any(|it| it.law.switching(it.delta(x, self.n).0).is_some_and(|s| s > 0.0))
    }

    /// The elements' names (for messages).
    pub fn names(&self) -> Vec<&str> {
        self.items.iter().map(|it| it.name.as_str()).collect()
    }
}
