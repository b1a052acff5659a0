//! First-order state-space form of a model at one speed, for control and
//! active-suspension work.
//!
//! From `M q'' + C(v) q' + K(v) q = B_q u + B_q,rate u'` (the model's
//! matrices, `u` the track inputs in the order of `Model::inputs`), with the
//! state `x = [q; q']` (the n displacements in DOF order, then their n
//! rates):
//!
//! ```text
//! x' = A x + B u + B_rate u'
//! y  = C x + D u + D_rate u'
//!
//! A = [0  I; -M^-1 K  -M^-1 C],   B = [0; M^-1 B_q],   B_rate = [0; M^-1 B_q,rate]
//! ```
//!
//! Each output row is a displacement `c^T q` (a DOF or a point of a body,
//! [`Output`]), its velocity `c^T q'`, or its acceleration
//! `c^T q'' = [0 c^T] (A x + B u + B_rate u')`:
//!
//! | output          | row of C         | D              | D_rate              |
//! |-----------------|------------------|----------------|---------------------|
//! | `c.y`           | `[c^T 0]`        | 0              | 0                   |
//! | `vel(c.y)`      | `[0 c^T]`        | 0              | 0                   |
//! | `acc(c.y)`      | `[0 c^T] A`      | `[0 c^T] B`    | `[0 c^T] B_rate`    |
//!
//! The input-derivative terms vanish in the equivalent form without `u'`
//! (the state `z = x - B_rate u`, valid for any B_rate):
//!
//! ```text
//! z' = A z + B0 u,   y = C z + D0 u + D_rate u',   B0 = B + A B_rate,   D0 = D + C B_rate
//! ```
//!
//! where `D_rate` is non-zero only for accelerations of models whose
//! contact forces depend on the input rate. The transfer function from `u`
//! to `y` at `s = i w` is `C (sI - A)^-1 (B + s B_rate) + D + s D_rate`;
//! for a displacement output it equals the receptance `c^T H(w)` of
//! [`crate::frf`].

use crate::assemble::Assembler;
use crate::damped::{self, DampedError};
use crate::model::ModelError;
use crate::response::{Output, ResponseError, System};
use nalgebra::DMatrix;

/// Which derivative of an output's displacement: the quantity of a
/// state-space output row and of a time-simulation channel.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Quantity {
    /// `c^T q` [m or rad].
    Displacement,
    /// `c^T q'` [m/s or rad/s].
    Velocity,
    /// `c^T q''` [m/s^2 or rad/s^2].
    Acceleration,
}

impl Quantity {
    /// The three, in the order of a simulation's channels.
    pub const ALL: [Quantity; 3] = [Quantity::Displacement, Quantity::Velocity, Quantity::Acceleration];

    /// `displacement`, `velocity`, `acceleration`.
    pub fn name(self) -> &'static str {
        match self {
            Quantity::Displacement => "displacement",
            Quantity::Velocity => "velocity",
            Quantity::Acceleration => "acceleration",
        }
    }

    /// The SI unit for an output that is an angle (`rotation`) or a length.
    pub fn unit(self, rotation: bool) -> &'static str {
        match (self, rotation) {
            (Quantity::Displacement, false) => "m",
            (Quantity::Velocity, false) => "m/s",
            (Quantity::Acceleration, false) => "m/s^2",
            (Quantity::Displacement, true) => "rad",
            (Quantity::Velocity, true) => "rad/s",
            (Quantity::Acceleration, true) => "rad/s^2",
        }
    }
}

/// One output of the state-space form: a displacement-type [`Output`] and
/// the derivative taken of it.
#[derive(Clone, Debug, PartialEq)]
pub struct StateOutput {
    /// The spec as given: `c.y`, `vel(c.y)`, `acc(c.y@7.315,0,-0.497)`.
    pub name: String,
    /// What is differentiated.
    pub output: Output,
    /// Which derivative.
    pub quantity: Quantity,
}

impl StateOutput {
    /// Parses `SPEC`, `vel(SPEC)` or `acc(SPEC)`, where SPEC is an
    /// [`Output`] spec (a DOF `c.y` or a point `BODY.AXIS@X,Y,Z`).
    pub fn parse(model: &crate::model::Model, params: &[f64], spec: &str) -> Result<StateOutput, ResponseError> {
        let s = spec.trim();
        let (quantity, inner) = [("vel(", Quantity::Velocity), ("acc(", Quantity::Acceleration)]
            .iter()
            .find_map(|(p, q)| s.strip_prefix(p).map(|rest| (*q, rest)))
            .map(|(q, rest)| {
                rest.strip_suffix(')').map(|x| (q, x)).ok_or_else(|| ResponseError::Output {
                    spec: s.to_string(),
                    message: "missing the closing ')' of vel(...) or acc(...)".into(),
                })
            })
            .unwrap_or(Ok((Quantity::Displacement, s)))?;
        let output = Output::parse(model, params, inner)?;
        if quantity == Quantity::Acceleration && !output.input_coeffs.is_empty() {
            return Err(ResponseError::Output {
                spec: s.to_string(),
                message: "the acceleration of an output relative to the track needs u'', which the state-space form has no input for; take its displacement or velocity".into(),
            });
        }
        Ok(StateOutput { name: s.to_string(), output, quantity })
    }

    /// The SI unit of the output.
    pub fn unit(&self) -> String {
        self.quantity.unit(self.output.rotation).to_string()
    }
}

/// Errors of [`state_space`] and [`Plant::from_system`].
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum StateSpaceError {
    /// The matrices could not be evaluated (bad speed or parameters).
    #[error("{0}")]
    Model(#[from] ModelError),
    /// The mass matrix is singular or an entry is not finite.
    #[error("state matrix: {0}")]
    Damped(#[from] DampedError),
    /// An input matrix has a non-finite entry.
    #[error("state space: non-finite values in {0}")]
    NonFinite(&'static str),
}

/// The plant `x' = A x + B u + B_rate u'` of `M q'' + C q' + K q = B_q u +
/// B_q,rate u'` with `x = [q; q']` (module docs): the first-order form that
/// the state-space export, the time simulation's discretization and its
/// nonlinear contact forces share.
#[derive(Clone, Debug, PartialEq)]
pub struct Plant {
    /// `A` ((2n + m) square: [`damped::state_matrix_with`]).
    pub a: DMatrix<f64>,
    /// `B = [0; M^-1 B_q; 0]` ((2n + m) x inputs).
    pub b: DMatrix<f64>,
    /// `B_rate = [0; M^-1 B_q,rate; 0]` ((2n + m) x inputs).
    pub b_rate: DMatrix<f64>,
    /// Number of DOFs n: the states are `[q; q'; z]`, n, n and m of them.
    pub ndof: usize,
}

impl Plant {
    /// The first-order form of the second-order system `sys`, internal
    /// states included: the one home of A, B, B_rate with
    /// [`damped::state_matrix_with`].
    pub fn from_system(sys: &System) -> Result<Plant, StateSpaceError> {
        let (a, minv) = damped::state_matrix_with(&sys.m, &sys.c, &sys.k, &sys.internal)?;
        if sys.b.iter().chain(sys.b_rate.iter()).any(|x| !x.is_finite()) {
            return Err(StateSpaceError::NonFinite("B or B_rate"));
        }
        let n = sys.ndof();
        let ns = sys.nstate();
        let lift = |x: &DMatrix<f64>| {
            let mut g = DMatrix::zeros(ns, x.ncols());
            g.view_mut((n, 0), (n, x.ncols())).copy_from(&(&minv * x));
            g
        };
        Ok(Plant { b: lift(&sys.b), b_rate: lift(&sys.b_rate), a, ndof: n })
    }

    /// Number of states `2n + m`.
    pub fn nstate(&self) -> usize {
        self.a.nrows()
    }

    /// Number of inputs.
    pub fn ninput(&self) -> usize {
        self.b.ncols()
    }

    /// The output equation `y = C x + D u + D_rate u'` of `outputs` (the
    /// table in the module docs), one row per output. An output relative
    /// to the track feeds `u` into its displacement row and `u'` into its
    /// velocity row; its acceleration would need `u''`, which the plant has
    /// no input for (callers refuse it: [`StateOutput::parse`]).
    pub fn output_rows(&self, outputs: &[(&Output, Quantity)]) -> (DMatrix<f64>, DMatrix<f64>, DMatrix<f64>) {
        let ns = self.nstate();
        let n = self.ndof;
        let ni = self.ninput();
        let rows = outputs.len();
        let (mut c, mut d, mut d_rate) = (DMatrix::zeros(rows, ns), DMatrix::zeros(rows, ni), DMatrix::zeros(rows, ni));
        for (r, (o, quantity)) in outputs.iter().enumerate() {
            let coeffs = o.dense(n);
            let feed = o.dense_inputs(ni);
            match quantity {
                Quantity::Displacement => {
                    c.view_mut((r, 0), (1, n)).copy_from(&coeffs.transpose());
                    for (k, x) in feed.iter().enumerate() {
                        d[(r, k)] += x;
                    }
                }
                Quantity::Velocity => {
                    c.view_mut((r, n), (1, n)).copy_from(&coeffs.transpose());
                    for (k, x) in feed.iter().enumerate() {
                        d_rate[(r, k)] += x;
                    }
                }
                Quantity::Acceleration => {
                    // c^T q'' = [0 c^T] (A x + B u + B_rate u'): the lower half.
                    let lower = coeffs.transpose();
                    c.set_row(r, &(&lower * self.a.rows(n, n)));
                    d.set_row(r, &(&lower * self.b.rows(n, n)));
                    d_rate.set_row(r, &(&lower * self.b_rate.rows(n, n)));
                }
            }
        }
        (c, d, d_rate)
    }
}

/// The state-space matrices of a model at one speed (module docs).
#[derive(Clone, Debug)]
pub struct StateSpace {
    /// Speed [m/s].
    pub speed: f64,
    /// (2n + m) x (2n + m).
    pub a: DMatrix<f64>,
    /// (2n + m) x n_inputs.
    pub b: DMatrix<f64>,
    /// (2n + m) x n_inputs: the input-rate matrix.
    pub b_rate: DMatrix<f64>,
    /// n_outputs x (2n + m).
    pub c: DMatrix<f64>,
    /// n_outputs x n_inputs.
    pub d: DMatrix<f64>,
    /// n_outputs x n_inputs: feedthrough of `u'` (accelerations only).
    pub d_rate: DMatrix<f64>,
    /// `B + A B_rate`: the input matrix of the form without `u'`.
    pub b0: DMatrix<f64>,
    /// `D + C B_rate`: the feedthrough of the form without `u'`.
    pub d0: DMatrix<f64>,
    /// `body.dof` for the first n states, `body.dof'` for the rates, then
    /// the internal states `z[element]` (the deflection of each Maxwell
    /// element's damper [m or rad]).
    pub states: Vec<String>,
    /// Input names, columns of B.
    pub inputs: Vec<String>,
    /// Output specs, rows of C.
    pub outputs: Vec<String>,
    /// SI unit of each output.
    pub output_units: Vec<String>,
}

/// The state-space form at speed `v` [m/s] with the given outputs; with no
/// outputs, every DOF's displacement (C = [I 0]).
pub fn state_space(
    asm: &Assembler,
    params: &[f64],
    v: f64,
    outputs: &[StateOutput],
) -> Result<StateSpace, StateSpaceError> {
    let model = &asm.model;
    let plant = Plant::from_system(&asm.system_at(params, v)?)?;
    let n = model.ndof();
    let all: Vec<StateOutput>;
    let outputs = if outputs.is_empty() {
        all = (0..n)
            .map(|i| StateOutput::parse(model, params, &model.dof_name(i)))
            .collect::<Result<_, _>>()
            .map_err(|e| ModelError::General(e.to_string()))?;
        &all
    } else {
        outputs
    };
    let rows: Vec<(&Output, Quantity)> = outputs.iter().map(|o| (&o.output, o.quantity)).collect();
    let (c, d, d_rate) = plant.output_rows(&rows);
    let Plant { a, b, b_rate, .. } = plant;
    let b0 = &b + &a * &b_rate;
    let d0 = &d + &c * &b_rate;
    let mut states = model.dof_names();
    states.extend(model.dof_names().into_iter().map(|s| format!("{s}'")));
    states.extend(model.internal_names());
    Ok(StateSpace {
        speed: v,
        a,
        b,
        b_rate,
        c,
        d,
        d_rate,
        b0,
        d0,
        states,
        inputs: model.inputs.iter().map(|i| i.name.clone()).collect(),
        outputs: outputs.iter().map(|o| o.name.clone()).collect(),
        output_units: outputs.iter().map(|o| o.unit()).collect(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::frf;
    use crate::model::Model;
    use num_complex::Complex64;

    fn coach() -> (Assembler, Vec<f64>) {
        let model = Model::from_str(crate::models::EMU17_PAPER, "emu17_paper.toml").expect("model");
        let asm = Assembler::new(model).expect("asm");
        let p = asm.parameters(&[]).expect("params");
        (asm, p)
    }

    /// `C (sI - A)^-1 (B + s B_rate) + D + s D_rate` at `s = i w`.
    fn transfer(ss: &StateSpace, w: f64, proper: bool) -> DMatrix<Complex64> {
        let cx = |m: &DMatrix<f64>| m.map(|x| Complex64::new(x, 0.0));
        let s = Complex64::new(0.0, w);
        let nx = ss.a.nrows();
        let si_a = DMatrix::<Complex64>::identity(nx, nx) * s - cx(&ss.a);
        let (bb, dd) = if proper { (cx(&ss.b0), cx(&ss.d0)) } else { (cx(&ss.b) + cx(&ss.b_rate) * s, cx(&ss.d)) };
        let x = si_a.lu().solve(&bb).expect("sI - A invertible off the eigenvalues");
        cx(&ss.c) * x + dd + cx(&ss.d_rate) * s
    }

    /// For a displacement output the state-space transfer function is the
    /// receptance c^T H of `frf` (same matrices, a different algebra:
    /// 2n-state resolvent against the n x n dynamic stiffness); velocity and
    /// acceleration are i w and -w^2 times it; the form without u' gives
    /// the same. Tolerance 1e-8 relative: both are LU solves of matrices
    /// with condition numbers near 1e4-1e6 at these frequencies.
    #[test]
    fn transfer_function_is_the_receptance() {
        let (asm, p) = coach();
        let v = 100.0 / 3.6;
        let outs: Vec<StateOutput> = ["c.y", "vel(c.y)", "acc(c.y)", "acc(w1.y)"]
            .iter()
            .map(|s| StateOutput::parse(&asm.model, &p, s).expect("output"))
            .collect();
        let ss = state_space(&asm, &p, v, &outs).expect("ss");
        assert_eq!(ss.a.nrows(), 2 * asm.model.ndof());
        assert_eq!(ss.states[asm.model.ndof()], format!("{}'", asm.model.dof_name(0)));
        let mats = asm.evaluate(&p, Some(v)).expect("mats");
        let cy = asm.model.dof_index("c.y").expect("c.y");
        let w1 = asm.model.dof_index("w1.y").expect("w1.y");
        for f in [0.3, 1.1, 4.0, 12.0] {
            let w = 2.0 * std::f64::consts::PI * f;
            let h = frf::receptance(&mats.m, &mats.c(), &mats.k(), &mats.b, Some(&mats.b_rate), f).expect("H");
            let iw = Complex64::new(0.0, w);
            for proper in [false, true] {
                let g = transfer(&ss, w, proper);
                for j in 0..ss.b.ncols() {
                    let want = [h[(cy, j)], iw * h[(cy, j)], iw * iw * h[(cy, j)], iw * iw * h[(w1, j)]];
                    for (r, want) in want.iter().enumerate() {
                        let scale = (0..ss.b.ncols()).map(|k| g[(r, k)].norm()).fold(0.0, f64::max);
                        assert!(
                            (g[(r, j)] - want).norm() <= 1e-8 * scale,
                            "f={f} output {} input {j} proper={proper}: {} vs {want}",
                            ss.outputs[r],
                            g[(r, j)]
                        );
                    }
                }
            }
        }
        assert_eq!(ss.output_units, vec!["m", "m/s", "m/s^2", "m/s^2"]);
    }

    #[test]
    fn default_outputs_and_bad_specs() {
        let (asm, p) = coach();
        let ss = state_space(&asm, &p, 20.0, &[]).expect("ss");
        let n = asm.model.ndof();
        assert_eq!(ss.c.nrows(), n);
        assert_eq!(ss.c.columns(0, n), DMatrix::<f64>::identity(n, n));
        assert!(StateOutput::parse(&asm.model, &p, "acc(c.y").unwrap_err().to_string().contains("closing"));
        assert!(StateOutput::parse(&asm.model, &p, "vel(c.q)").unwrap_err().to_string().contains("no such DOF"));
        assert!(state_space(&asm, &p, 0.0, &[]).unwrap_err().to_string().contains("speed"));
    }
}
