//! `rail stability`: damped modes versus speed (root locus), every unstable
//! interval and the hunting critical speed ([`crate::stability::root_locus`]).
//!
//! The result is bounded: its size grows with (speeds x 2n) for the
//! tracked eigenvalues and with n^2 only at the onsets and at the speeds
//! the user names ([`Request::shapes_at_m_s`]). Every shape at every speed
//! is [`stream_shapes`]: one JSON line per speed, written as it is
//! computed, never one document in memory.

use super::damped::{DampedMode, ModeSummary};
use super::{finish, About, JobError, C64};
use crate::assemble::Assembler;
use crate::stability::{self, StabilityCriterion, StabilityError, StabilityResult, Verdict};
use serde::Serialize;
use std::io::Write;

/// What `rail stability` computes.
#[derive(Clone, Debug)]
pub struct Request {
    /// The speed grid [m/s] (sorted and deduplicated by the sweep).
    pub speeds_m_s: Vec<f64>,
    /// Width of the final bisection bracket [m/s].
    pub tolerance_m_s: f64,
    /// Speeds [m/s] at which every mode is reported with its shape.
    pub shapes_at_m_s: Vec<f64>,
}

/// One end of an unstable interval, bisected.
#[derive(Clone, Debug, Serialize)]
pub struct Crossing {
    /// Midpoint of the final bracket [m/s].
    pub speed_m_s: f64,
    /// The final bracket [m/s].
    pub bracket_m_s: [f64; 2],
    /// The unstable end of the bracket, where `mode` was computed [m/s].
    pub mode_speed_m_s: f64,
    /// The crossing mode, with its shape.
    pub mode: DampedMode,
}

/// A speed range in which the model is unstable.
#[derive(Clone, Debug, Serialize)]
pub struct Interval {
    /// Onset [m/s]: the lowest grid speed when already unstable there.
    pub from_m_s: f64,
    /// Where it is stable again [m/s]; `None`: still unstable at the top of the grid.
    pub to_m_s: Option<f64>,
    /// The onset's crossing; `None` when already unstable at the lowest speed.
    pub onset: Option<Crossing>,
    /// The offset's crossing; `None` when still unstable at the highest speed.
    pub offset: Option<Crossing>,
}

/// The 2n eigenvalues followed from speed to speed
/// ([`crate::stability::Tracks`]): `eigenvalue[s][b]` is branch b at grid speed s.
#[derive(Clone, Debug, Serialize)]
pub struct Tracks {
    /// [1/s], n_speeds x 2n.
    pub eigenvalue: Vec<Vec<C64>>,
    /// One label per branch: its label at the first speed.
    pub label: Vec<String>,
    /// Branch steps that eigenvalue continuity left ambiguous, decided by
    /// the MAC of the shapes (docs/stability.md, "Tracked modes").
    pub shape_checks: usize,
    /// Grid speeds after the first decomposed with every eigenvector for
    /// the tracking (a coarse grid, or many ambiguous branches).
    pub full_decompositions: usize,
}

/// Every mode at one speed.
#[derive(Clone, Debug, Serialize)]
pub struct ModesAt<M> {
    /// Speed [m/s].
    pub speed_m_s: f64,
    /// The modes with Im >= 0, least damped first.
    pub modes: Vec<M>,
}

/// The result of `rail stability`.
#[derive(Clone, Debug, Serialize)]
pub struct Stability {
    /// Model, provenance, notes, warnings.
    #[serde(flatten)]
    pub about: About,
    /// DOF names (the entries of each shape).
    pub dofs: Vec<String>,
    /// `critical speed`, `stable on the whole grid` or `unstable from the lowest speed`.
    pub status: String,
    /// The criterion in words, with its tolerances.
    pub criterion: String,
    /// Relative neutrality tolerance of the criterion.
    pub neutral_tolerance: f64,
    /// Width of the final bisection bracket [m/s].
    pub speed_tolerance_m_s: f64,
    /// The first onset [m/s].
    pub critical_speed_m_s: Option<f64>,
    /// Its final bracket [m/s].
    pub critical_speed_bracket_m_s: Option<[f64; 2]>,
    /// The hunting mode's frequency [Hz].
    pub hunting_frequency_hz: Option<f64>,
    /// Where the hunting mode was computed [m/s].
    pub hunting_speed_m_s: Option<f64>,
    /// The hunting mode, with its shape.
    pub hunting_mode: Option<DampedMode>,
    /// Every mode at the hunting speed, without shapes.
    pub modes_at_hunting_speed: Option<ModesAt<ModeSummary>>,
    /// Every unstable interval, ascending.
    pub intervals: Vec<Interval>,
    /// The grid [m/s], ascending.
    pub speeds_m_s: Vec<f64>,
    /// Per grid speed: some non-neutral mode grows.
    pub unstable: Vec<bool>,
    /// Per grid speed: the largest real part over the non-neutral modes [1/s].
    pub max_real_per_s: Vec<Option<f64>>,
    /// Per grid speed: max |lambda| [1/s], the scale of the rigid-mode test.
    pub spectral_scale_per_s: Vec<f64>,
    /// Per grid speed: the two least damped oscillatory modes (no shapes).
    pub least_damped: Vec<Vec<ModeSummary>>,
    /// Neutral modes at the first speed.
    pub neutral_at_first_speed: usize,
    /// The tracked eigenvalues on the grid.
    pub tracks: Tracks,
    /// Every mode with its shape at the speeds asked for.
    pub shapes_at: Vec<ModesAt<DampedMode>>,
}

/// The criterion in words, with the tolerances in force.
pub fn criterion_text(c: &StabilityCriterion) -> String {
    format!(
        "unstable when a non-neutral eigenvalue of A(v) has Re(lambda) > 0; neutral (not unstable): \
         |Re(lambda)| <= {t:e} |lambda| (undamped to round-off) or |lambda| <= {t:e} max|lambda| (rigid-body); \
         each change of the verdict on the grid bisected to {:.3} km/h",
        c.speed_tolerance * 3.6,
        t = c.neutral_tolerance
    )
}

/// A failed decomposition with the motions nothing restrains named: the
/// usual cause is a stiffness set to 0 (`--set k_sy=0`).
pub fn explain(asm: &Assembler, p: &[f64], e: StabilityError) -> JobError {
    let StabilityError::Damped { speed, .. } = &e else { return e.into() };
    let Ok(mats) = asm.evaluate(p, Some(*speed)) else { return e.into() };
    let free = crate::modal::mechanisms(&asm.model, &mats.m, &mats.k(), &mats.c());
    if free.is_empty() {
        return e.into();
    }
    JobError::Spec(format!(
        "{e}: the model has a mechanism: {} is held by neither stiffness nor damping, so the state matrix has a \
         defective eigenvalue 0; give it a stiffness (was one set to 0 with --set?)",
        free.join("; ")
    ))
}

/// The sweep of the library ([`stability::root_locus`]) with the mechanism
/// hint on failure; `progress(done, total)` after each grid speed.
pub fn root_locus(
    asm: &Assembler,
    p: &[f64],
    speeds: &[f64],
    tolerance_m_s: f64,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<StabilityResult, JobError> {
    let crit = StabilityCriterion::with_speed_tolerance(tolerance_m_s);
    stability::root_locus(asm, p, speeds, &crit, progress).map_err(|e| explain(asm, p, e))
}

fn crossing(c: &stability::Crossing) -> Crossing {
    Crossing {
        speed_m_s: c.speed,
        bracket_m_s: [c.bracket.0, c.bracket.1],
        mode_speed_m_s: c.mode_speed,
        mode: DampedMode::of(&c.mode),
    }
}

/// The two least damped oscillatory (non-neutral, Im > 0) modes.
fn least_damped(pt: &stability::GridSpeed) -> Vec<ModeSummary> {
    pt.least_damped.iter().map(ModeSummary::of).collect()
}

/// The result of a sweep already done (`r`), with every mode at the
/// hunting speed and at `shapes_at_m_s`.
pub fn result(asm: &Assembler, p: &[f64], r: &StabilityResult, shapes_at_m_s: &[f64]) -> Result<Stability, JobError> {
    let model = &asm.model;
    let v0 = r.points.first().map(|pt| pt.speed).unwrap_or(0.0);
    let status = match r.verdict {
        Verdict::Critical { .. } => "critical speed",
        Verdict::StableUpTo(_) => "stable on the whole grid",
        Verdict::UnstableFrom(_) => "unstable from the lowest speed",
    };
    let modes_at_hunting_speed = match r.hunting_speed {
        Some(hv) => {
            let (pt, _, _) = stability::modes_at(asm, p, hv, &r.criterion).map_err(|e| explain(asm, p, e))?;
            Some(ModesAt { speed_m_s: hv, modes: pt.modes.iter().map(ModeSummary::of).collect() })
        }
        None => None,
    };
    let mut shapes_at = Vec::new();
    for &v in shapes_at_m_s {
        let (pt, _, _) = stability::modes_at(asm, p, v, &r.criterion).map_err(|e| explain(asm, p, e))?;
        shapes_at.push(ModesAt { speed_m_s: v, modes: pt.modes.iter().map(DampedMode::of).collect() });
    }
    let intervals = r
        .intervals
        .iter()
        .map(|i| Interval {
            from_m_s: i.from.as_ref().map(|c| c.speed).unwrap_or(v0),
            to_m_s: i.to.as_ref().map(|c| c.speed),
            onset: i.from.as_ref().map(crossing),
            offset: i.to.as_ref().map(crossing),
        })
        .collect();
    let about = About::linear(asm)
        .from_(
            "eigenvalues: balanced Hessenberg-QR of A(v) = [0 I; -M^-1 K(v) -M^-1 C(v)] (rail_core::damped); \
             critical speed by regula falsi on the crossing mode's real part (rail_core::stability::root_locus)",
        )
        .from_(
            "tracks: eigenvalue continuity, and the MAC of the displacement shapes where continuity is ambiguous \
             (docs/stability.md)",
        );
    finish(
        "stability",
        Stability {
            about,
            dofs: model.dof_names(),
            status: status.into(),
            criterion: criterion_text(&r.criterion),
            neutral_tolerance: r.criterion.neutral_tolerance,
            speed_tolerance_m_s: r.speed_tolerance(),
            critical_speed_m_s: r.critical_speed(),
            critical_speed_bracket_m_s: match r.verdict {
                Verdict::Critical { bracket, .. } => Some([bracket.0, bracket.1]),
                _ => None,
            },
            hunting_frequency_hz: r.hunting.as_ref().map(|h| h.frequency_hz),
            hunting_speed_m_s: r.hunting_speed,
            hunting_mode: r.hunting.as_ref().map(DampedMode::of),
            modes_at_hunting_speed,
            intervals,
            speeds_m_s: r.points.iter().map(|pt| pt.speed).collect(),
            unstable: r.points.iter().map(|pt| pt.unstable()).collect(),
            max_real_per_s: r.points.iter().map(|pt| pt.least_stable().map(|m| m.eigenvalue.re)).collect(),
            spectral_scale_per_s: r.points.iter().map(|pt| pt.scale).collect(),
            least_damped: r.points.iter().map(least_damped).collect(),
            neutral_at_first_speed: r
                .points
                .first()
                .map(|pt| pt.roots.iter().filter(|m| m.neutral).count())
                .unwrap_or(0),
            tracks: Tracks {
                eigenvalue: r.tracks.values.iter().map(|row| row.iter().copied().map(C64).collect()).collect(),
                label: r.tracks.labels.clone(),
                shape_checks: r.tracks.shape_checks,
                full_decompositions: r.tracks.full_decompositions,
            },
            shapes_at,
        },
    )
}

/// `rail stability`: the sweep and its [`Stability`] result.
pub fn run(
    asm: &Assembler,
    p: &[f64],
    req: &Request,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<(Stability, StabilityResult), JobError> {
    let r = root_locus(asm, p, &req.speeds_m_s, req.tolerance_m_s, progress)?;
    Ok((result(asm, p, &r, &req.shapes_at_m_s)?, r))
}

/// Every mode with its shape at every grid speed, written to `w` as JSON
/// lines (`{"speed_m_s": v, "modes": [...]}`), one per speed as it is
/// computed (the explicit `--all-shapes FILE` of `rail stability`); each
/// line is checked finite before it is written. Returns the number of lines.
pub fn stream_shapes(
    asm: &Assembler,
    p: &[f64],
    speeds: &[f64],
    tolerance_m_s: f64,
    w: &mut dyn Write,
) -> Result<usize, JobError> {
    let crit = StabilityCriterion::with_speed_tolerance(tolerance_m_s);
    let grid = stability::check_grid(speeds)?;
    for &v in &grid {
        let (pt, _, _) = stability::modes_at(asm, p, v, &crit).map_err(|e| explain(asm, p, e))?;
        let row = finish("stability", ModesAt { speed_m_s: v, modes: pt.modes.iter().map(DampedMode::of).collect() })?;
        serde_json::to_writer(&mut *w, &row).map_err(super::analysis)?;
        w.write_all(b"\n").map_err(|e| JobError::Spec(format!("cannot write the shapes: {e}")))?;
    }
    Ok(grid.len())
}
