//! `rail study`: a parameter study (grid, Latin hypercube or random
//! sample) on every core ([`crate::study`]), as a tidy table of columns.

use super::response::Problem;
use super::{finish, finite, About, JobError};
use crate::assemble::Assembler;
use crate::study::{self, Of, RmsSpec, Sampling, Vary};
use indexmap::IndexMap;
use serde::Serialize;

/// What each variant computes.
#[derive(Clone, Debug)]
pub enum Quantity {
    /// The hunting critical speed on a grid [m/s], bisected to a tolerance [m/s].
    CriticalSpeed {
        /// Speed grid [m/s].
        speeds_m_s: Vec<f64>,
        /// Bracket width [m/s].
        tolerance_m_s: f64,
    },
    /// The natural frequencies.
    Modes,
    /// RMS response and ride indices of a response problem at a speed [m/s].
    Rms(Box<Problem>, f64),
}

/// What `rail study` computes.
#[derive(Clone, Debug)]
pub struct Request {
    /// `NAME=LO:HI:N` or `NAME=V1,V2,...` per varied parameter.
    pub vary: Vec<String>,
    /// What each variant computes.
    pub of: Quantity,
    /// How the variants are chosen.
    pub sampling: Sampling,
    /// Overrides of every variant (`--set`).
    pub base: Vec<(String, f64)>,
    /// Also the derivatives of the first quantity.
    pub gradient: bool,
    /// Worker threads (0: one per core).
    pub threads: usize,
}

/// The result of `rail study`: one entry per variant in every column.
#[derive(Clone, Debug, Serialize)]
pub struct Study {
    /// Model, provenance, notes, warnings.
    #[serde(flatten)]
    pub about: About,
    /// The varied parameters (the first columns).
    pub parameters: Vec<String>,
    /// Their SI units ("" where the model declares none).
    pub parameter_units: Vec<String>,
    /// The result columns.
    pub quantities: Vec<String>,
    /// Their SI units.
    pub quantity_units: Vec<String>,
    /// The column the study plot draws (index into `quantities`).
    pub plotted: usize,
    /// Wall time [s].
    pub seconds: f64,
    /// Worker threads used.
    pub threads: usize,
    /// Every column by name: the parameters, then the quantities (`None`:
    /// no result for that variant, or no such quantity, e.g. no critical speed).
    #[serde(flatten)]
    pub columns: IndexMap<String, Vec<Option<f64>>>,
    /// Why a variant has no result ("" where it has one).
    pub note: Vec<String>,
}

/// Runs the study; `progress` once per finished variant (from the workers).
pub fn run(asm: &Assembler, req: &Request, progress: &(dyn Fn() + Sync)) -> Result<Study, JobError> {
    let varies: Vec<Vary> = req.vary.iter().map(|s| Vary::parse(s, asm)).collect::<Result<_, _>>()?;
    let of = match &req.of {
        Quantity::CriticalSpeed { speeds_m_s, tolerance_m_s } => {
            Of::CriticalSpeed { speeds: speeds_m_s.clone(), tolerance: *tolerance_m_s }
        }
        Quantity::Modes => Of::Modes,
        Quantity::Rms(pr, v) => Of::Rms(Box::new(RmsSpec {
            output: pr.output.name.clone(),
            spectrum: pr.spectrum.clone(),
            grid: pr.grid,
            formula: pr.formula,
            method: pr.method,
            speed: *v,
        })),
    };
    if req.gradient && matches!(of, Of::Rms(_)) {
        return Err(JobError::Spec("--gradient is available for --of critical-speed and --of modes".into()));
    }
    let plan = study::plan(&varies, req.sampling)?;
    let spec = study::Study { of, varies, base: req.base.clone(), gradient: req.gradient };
    let pool = rayon::ThreadPoolBuilder::new().num_threads(req.threads).build().map_err(super::analysis)?;
    let start = std::time::Instant::now();
    let r = pool.install(|| study::run(asm, &spec, &plan, progress));
    let seconds = start.elapsed().as_secs_f64();
    let mut columns = IndexMap::new();
    for (j, p) in r.parameters.iter().enumerate() {
        columns.insert(p.clone(), r.rows.iter().map(|row| finite(row.values[j])).collect());
    }
    for (j, q) in r.quantities.iter().enumerate() {
        columns.insert(q.clone(), r.rows.iter().map(|row| row.results.get(j).copied().and_then(finite)).collect());
    }
    let failed = r.rows.iter().filter(|row| row.note.is_some()).count();
    let threads = pool.current_num_threads();
    let about = About::linear(asm)
        .from_("variants evaluated in parallel (rayon); each one as the single command does (rail_core::study)")
        .note(format!(
            "{} variants in {seconds:.2} s on {threads} thread(s): {:.1} ms per variant per thread; {failed} without a result",
            plan.len(),
            1e3 * seconds * threads as f64 / plan.len().max(1) as f64
        ));
    finish(
        "study",
        Study {
            about,
            plotted: r.plotted(),
            parameters: r.parameters.clone(),
            parameter_units: r.parameter_units.clone(),
            quantities: r.quantities.clone(),
            quantity_units: r.quantity_units.clone(),
            seconds,
            threads,
            columns,
            note: r.rows.iter().map(|row| row.note.clone().unwrap_or_default()).collect(),
        },
    )
}
