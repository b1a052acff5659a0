//! `rail analyze`: the whole analysis of a model (natural modes, response
//! PSDs at one speed, RMS and ride indices versus speed for alignment and
//! gauge, stability over the same speeds, frequency sensitivities) as one
//! result; the CSV files, figures and the HTML report render it
//! (`crate::report::analysis`). The seed paper's parts (eq 9 beside the
//! exact formula, the comparison at a car point) are computed for a model
//! that carries reference values (`[model.reference]`).

use super::modes::Modes;
use super::response::{Problem, Request as ResponseRequest, Response};
use super::sensitivity::Frequencies;
use super::stability::Stability;
use super::sweep::Sweep;
use super::{finish, About, JobError};
use crate::assemble::Assembler;
use crate::response::{InputGeometry, ResponseError};
use serde::Serialize;

/// What `rail analyze` computes.
#[derive(Clone, Debug)]
pub struct Request {
    /// Speed of the PSD figures [m/s] (paper: 30 km/h).
    pub speed_m_s: f64,
    /// Speeds of the versus-speed figures and of the stability sweep [m/s].
    pub speeds_m_s: Vec<f64>,
    /// Alignment spectrum (name or CSV).
    pub alignment_psd: String,
    /// Gauge spectrum (name or CSV).
    pub gauge_psd: String,
    /// Band and grid (the spectrum, input, formula and output are set per part).
    pub band: ResponseRequest,
}

/// One model parameter as used.
#[derive(Clone, Debug, Serialize)]
pub struct Parameter {
    /// Name.
    pub name: String,
    /// Value [SI]; `None` where it is not finite (`R_w = inf`: JSON has no infinity).
    pub value: Option<f64>,
    /// SI unit.
    pub unit: String,
    /// Its definition in the file.
    pub definition: String,
    /// Its source.
    pub source: Option<String>,
}

/// One irregularity (alignment or gauge) of the analysis.
#[derive(Clone, Debug, Serialize)]
pub struct InputPart {
    /// `alignment` or `gauge`.
    pub input: String,
    /// The response at the PSD speed (exact formula); `None` where the vehicle hunts there.
    pub at_speed: Option<Response>,
    /// The same with the paper's eq (9), for a model with reference values.
    pub at_speed_paper: Option<Response>,
    /// Why there is no response at the PSD speed.
    pub at_speed_message: Option<String>,
    /// RMS and ride indices versus speed (exact formula).
    pub sweep: Sweep,
    /// The same with eq (9), for a model with reference values.
    pub sweep_paper: Option<Sweep>,
}

/// Exact formula against eq (9) at a car point above the leading wheelset.
#[derive(Clone, Debug, Serialize)]
pub struct FormulaComparison {
    /// The output spec of the car point.
    pub output: String,
    /// Exact.
    pub exact: Response,
    /// Eq (9).
    pub paper: Response,
}

/// The result of `rail analyze`.
#[derive(Clone, Debug, Serialize)]
pub struct Analysis {
    /// Model, provenance, notes, warnings.
    #[serde(flatten)]
    pub about: About,
    /// The model's description.
    pub description: Option<String>,
    /// The model's own notes.
    pub model_notes: Option<String>,
    /// Number of bodies.
    pub bodies: usize,
    /// Whether the model carries published reference values (the seed paper's parts).
    pub seed: bool,
    /// The parameters as used.
    pub parameters: Vec<Parameter>,
    /// Natural modes.
    pub modes: Modes,
    /// The PSD speed [m/s].
    pub speed_m_s: f64,
    /// Alignment, then gauge.
    pub inputs: Vec<InputPart>,
    /// The paper's formula against the exact one (seed model only).
    pub formula_comparison: Option<FormulaComparison>,
    /// Stability over the sweep's speeds.
    pub stability: Stability,
    /// Frequency sensitivities (`None` when they cannot be computed).
    pub sensitivity: Option<Frequencies>,
}

fn problem(
    asm: &Assembler,
    p: &[f64],
    req: &Request,
    input: &str,
    psd: &str,
    formula: &str,
) -> Result<Problem, JobError> {
    let r = ResponseRequest { psd: Some(psd.into()), input: input.into(), formula: formula.into(), ..req.band.clone() };
    Problem::new(asm, p, &r)
}

/// The whole analysis; `progress` after each speed of the sweeps.
pub fn run(asm: &Assembler, p: &[f64], req: &Request, progress: &dyn Fn()) -> Result<Analysis, JobError> {
    let v = req.speed_m_s;
    if !(v > 0.0) {
        return Err(JobError::Spec(format!("--speed {v} m/s: the speed must be > 0")));
    }
    if let Some(bad) = req.speeds_m_s.iter().find(|v| !(**v > 0.0)) {
        return Err(JobError::Spec(format!("--speeds: speed {bad} m/s is not > 0")));
    }
    let model = &asm.model;
    let seed = model.reference.is_some();
    let modes = super::modes::run(asm, p)?;
    let mut inputs = Vec::new();
    for (input, psd) in [("alignment", req.alignment_psd.as_str()), ("gauge", req.gauge_psd.as_str())] {
        let ex = problem(asm, p, req, input, psd, "exact")?;
        let pa = if seed { Some(problem(asm, p, req, input, psd, "paper")?) } else { None };
        let (at_speed, at_speed_paper, at_speed_message) = match ex.at(asm, p, v) {
            Ok(r) => {
                let paper = match &pa {
                    Some(pa) => Some(super::response::run(asm, p, pa, v)?),
                    None => None,
                };
                (Some(super::response::of(asm, &ex, &r)?), paper, None)
            }
            Err(x @ ResponseError::Unstable { .. }) => (None, None, Some(x.to_string())),
            Err(x) => return Err(JobError::Spec(format!("{input} at {:.1} km/h: {x}", v * 3.6))),
        };
        let sweep = super::sweep::run(asm, p, &ex, &req.speeds_m_s, progress)?;
        let sweep_paper = match &pa {
            Some(pa) => Some(super::sweep::run(asm, p, pa, &req.speeds_m_s, progress)?),
            None => None,
        };
        inputs.push(InputPart { input: input.into(), at_speed, at_speed_paper, at_speed_message, sweep, sweep_paper });
    }
    // Where eq (9) and the exact form differ: at the car cg of the seed
    // model the four receptances coincide (docs/response.md), so compare at
    // a car point above the leading wheelset, at cg height.
    let mut formula_comparison = None;
    if let Some(ci) = model.body_index("c").filter(|_| seed) {
        let geo = InputGeometry::from_model(model, p)?;
        let lookup = |n: &str| model.parameter_index(n).map(|j| p[j]);
        let zc = model.bodies[ci].cg[2].eval(&lookup).map_err(JobError::Spec)?;
        let spec = format!("c.y@{},0,{}", geo.x[geo.lead], zc);
        let mk = |formula: &str| {
            let r = ResponseRequest {
                psd: Some(req.alignment_psd.clone()),
                input: "alignment".into(),
                formula: formula.into(),
                output: Some(spec.clone()),
                ..req.band.clone()
            };
            Problem::new(asm, p, &r)
        };
        let (ex, pa) = (mk("exact")?, mk("paper")?);
        if let (Ok(e), Ok(q)) = (super::response::run(asm, p, &ex, v), super::response::run(asm, p, &pa, v)) {
            formula_comparison = Some(FormulaComparison { output: spec, exact: e, paper: q });
        }
    }
    let (stability, _) = super::stability::run(
        asm,
        p,
        &super::stability::Request {
            speeds_m_s: req.speeds_m_s.clone(),
            tolerance_m_s: crate::stability::DEFAULT_SPEED_TOLERANCE,
            shapes_at_m_s: Vec::new(),
        },
        &mut |_, _| {},
    )
    .map_err(|e| JobError::Spec(format!("the stability sweep over --speeds failed: {e}")))?;
    let parameters = model
        .parameters
        .iter()
        .enumerate()
        .map(|(j, q)| Parameter {
            name: q.name.clone(),
            value: super::finite(p[j]),
            unit: q.si_unit().unwrap_or_default(),
            definition: q.text.clone(),
            source: q.source.clone(),
        })
        .collect();
    finish(
        "analyze",
        Analysis {
            about: About::linear(asm)
                .from_("parameter values: evaluated from the definitions in the model file, in dependency order"),
            description: model.description.clone(),
            model_notes: model.notes.clone(),
            bodies: model.bodies.len(),
            seed,
            parameters,
            modes,
            speed_m_s: v,
            inputs,
            formula_comparison,
            stability,
            sensitivity: super::sensitivity::frequencies(asm, p).ok(),
        },
    )
}
