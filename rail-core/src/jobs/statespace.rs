//! `rail statespace`: `x' = A x + B u + B_rate u'`, `y = C x + D u + D_rate u'`.

use super::{finish, rows, About, JobError};
use crate::assemble::Assembler;
use crate::statespace::{self, StateOutput};
use serde::Serialize;

/// The result of `rail statespace` (docs/export.md, "The state-space form").
#[derive(Clone, Debug, Serialize)]
pub struct StateSpace {
    /// Model, provenance, notes, warnings.
    #[serde(flatten)]
    pub about: About,
    /// Speed [m/s].
    pub speed_m_s: f64,
    /// The equations.
    pub form: String,
    /// State names, `x = [q; q']` and then the suspension elements' internal states.
    pub states: Vec<String>,
    /// Input names.
    pub inputs: Vec<String>,
    /// Output specs.
    pub outputs: Vec<String>,
    /// Unit of each output.
    pub output_units: Vec<String>,
    /// State matrix.
    #[serde(rename = "A")]
    pub a: Vec<Vec<f64>>,
    /// Input matrix.
    #[serde(rename = "B")]
    pub b: Vec<Vec<f64>>,
    /// Input-rate matrix.
    #[serde(rename = "B_rate")]
    pub b_rate: Vec<Vec<f64>>,
    /// Output matrix.
    #[serde(rename = "C")]
    pub c: Vec<Vec<f64>>,
    /// Feedthrough.
    #[serde(rename = "D")]
    pub d: Vec<Vec<f64>>,
    /// Rate feedthrough.
    #[serde(rename = "D_rate")]
    pub d_rate: Vec<Vec<f64>>,
    /// `B + A B_rate` (the realization without u').
    #[serde(rename = "B0")]
    pub b0: Vec<Vec<f64>>,
    /// `D + C B_rate`.
    #[serde(rename = "D0")]
    pub d0: Vec<Vec<f64>>,
}

/// The state-space form at `v` [m/s] with `outputs` (specs; empty: every
/// DOF's displacement).
pub fn run(asm: &Assembler, p: &[f64], v: f64, outputs: &[String]) -> Result<StateSpace, JobError> {
    let outs: Vec<StateOutput> = outputs
        .iter()
        .filter(|s| !s.trim().is_empty())
        .map(|s| StateOutput::parse(&asm.model, p, s).map_err(|e| JobError::Spec(format!("--outputs: {e}"))))
        .collect::<Result<_, _>>()?;
    let ss = statespace::state_space(asm, p, v, &outs)?;
    finish(
        "statespace",
        StateSpace {
            about: About::linear(asm).from_("rail_core::statespace::state_space"),
            speed_m_s: v,
            form: "x' = A x + B u + B_rate u', y = C x + D u + D_rate u'; x = [q; q'] and the suspension elements' internal states, if any; without u': z = x - B_rate u, \
                   z' = A z + B0 u, y = C z + D0 u + D_rate u'"
                .into(),
            states: ss.states,
            inputs: ss.inputs,
            outputs: ss.outputs,
            output_units: ss.output_units,
            a: rows(&ss.a),
            b: rows(&ss.b),
            b_rate: rows(&ss.b_rate),
            c: rows(&ss.c),
            d: rows(&ss.d),
            d_rate: rows(&ss.d_rate),
            b0: rows(&ss.b0),
            d0: rows(&ss.d0),
        },
    )
}
