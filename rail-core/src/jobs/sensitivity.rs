//! `rail sensitivity`: exact parameter sensitivities of the natural
//! frequencies or of the critical speed ([`crate::sensitivity`]).

use super::{finish, finite, About, JobError, C64};
use crate::assemble::Assembler;
use crate::sensitivity::{self, ranking};
use crate::stability::Verdict;
use serde::Serialize;

/// The parameters the derivatives are taken with respect to.
#[derive(Clone, Debug, Serialize)]
pub struct Parameters {
    /// Names, in the model's order (the columns of every derivative).
    pub parameters: Vec<String>,
    /// SI units ("-" where the model declares none).
    pub units: Vec<String>,
    /// Values as used [SI]; `None` where a value is not finite (JSON has
    /// no infinity: `R_w = inf`, the straight generator of a coned tread).
    pub values: Vec<Option<f64>>,
}

fn parameters(asm: &Assembler, p: &[f64]) -> Parameters {
    Parameters {
        parameters: asm.model.parameters.iter().map(|q| q.name.clone()).collect(),
        units: asm.model.parameters.iter().map(|q| q.si_unit().unwrap_or_else(|| "-".into())).collect(),
        values: p.iter().copied().map(finite).collect(),
    }
}

/// The sensitivities of one flexible natural mode.
#[derive(Clone, Debug, Serialize)]
pub struct ModeSensitivity {
    /// The mode's number among all modes (1-based).
    pub mode: usize,
    /// Its frequency [Hz].
    pub frequency_hz: f64,
    /// Its label.
    pub label: String,
    /// Size of its repeated-frequency cluster (the derivative is the cluster mean's).
    pub cluster: usize,
    /// df/dp [Hz per unit of p]; `None` where undefined.
    pub derivative: Vec<Option<f64>>,
    /// (p/f) df/dp [-].
    pub normalized: Vec<Option<f64>>,
    /// Parameter indices by decreasing |normalized|.
    pub ranking: Vec<usize>,
}

/// The result of `rail sensitivity --of modes`.
#[derive(Clone, Debug, Serialize)]
pub struct Frequencies {
    /// Model, provenance, notes, warnings.
    #[serde(flatten)]
    pub about: About,
    /// The columns.
    #[serde(flatten)]
    pub parameters: Parameters,
    /// One entry per flexible mode.
    pub modes: Vec<ModeSensitivity>,
}

/// The natural frequencies' sensitivities.
pub fn frequencies(asm: &Assembler, p: &[f64]) -> Result<Frequencies, JobError> {
    let s = sensitivity::frequency_sensitivities(asm, p)?;
    let modes = s
        .iter()
        .map(|m| ModeSensitivity {
            mode: m.mode + 1,
            frequency_hz: m.frequency_hz,
            label: m.label.clone(),
            cluster: m.cluster,
            derivative: m.derivative.iter().copied().map(finite).collect(),
            normalized: m.normalized.iter().copied().map(finite).collect(),
            ranking: ranking(&m.normalized).into_iter().filter(|&j| m.derivative[j].is_finite()).collect(),
        })
        .collect();
    finish(
        "sensitivity",
        Frequencies {
            about: About::linear(asm).from_(
                "exact symbolic derivatives of M and K_susp, first-order eigenvalue perturbation \
                 (rail_core::sensitivity::frequency_sensitivities); normalized = (p/f) df/dp",
            ),
            parameters: parameters(asm, p),
            modes,
        },
    )
}

/// The result of `rail sensitivity --of critical-speed`.
#[derive(Clone, Debug, Serialize)]
pub struct CriticalSpeed {
    /// Model, provenance, notes, warnings.
    #[serde(flatten)]
    pub about: About,
    /// The columns.
    #[serde(flatten)]
    pub parameters: Parameters,
    /// The critical speed [m/s].
    pub critical_speed_m_s: f64,
    /// The hunting eigenvalue there [1/s].
    pub hunting_eigenvalue: C64,
    /// dRe(lambda)/dv [1/m].
    pub d_re_lambda_dv_per_m: f64,
    /// dv_crit/dp [m/s per unit of p]; `None` where undefined.
    pub derivative: Vec<Option<f64>>,
    /// (p/v_crit) dv_crit/dp [-].
    pub normalized: Vec<Option<f64>>,
    /// Parameter indices by decreasing |normalized|.
    pub ranking: Vec<usize>,
}

/// The critical speed's sensitivities, on the grid `speeds` [m/s] (the
/// bracket narrowed to 1e-3 of the default, so the derivative is taken at Re = 0).
pub fn critical_speed(asm: &Assembler, p: &[f64], speeds: &[f64]) -> Result<CriticalSpeed, JobError> {
    crate::stability::require_creep(&asm.model)?;
    let r =
        super::stability::root_locus(asm, p, speeds, crate::stability::DEFAULT_SPEED_TOLERANCE * 1e-3, &mut |_, _| {})?;
    let s = sensitivity::critical_speed_sensitivities(asm, p, &r).map_err(|e| {
        let what = match r.verdict {
            Verdict::StableUpTo(v) => format!("no critical speed up to {:.1} km/h", v * 3.6),
            Verdict::UnstableFrom(v) => format!("unstable already at {:.1} km/h", v * 3.6),
            Verdict::Critical { .. } => e.to_string(),
        };
        JobError::Spec(format!("cannot differentiate the critical speed of '{}': {what}", asm.model.name))
    })?;
    finish(
        "sensitivity",
        CriticalSpeed {
            about: About::linear(asm).from_(
                "implicit function theorem on Re(lambda) = 0, left/right eigenvectors, exact symbolic derivatives \
                 of M, C, K (rail_core::sensitivity::critical_speed_sensitivities)",
            ),
            parameters: parameters(asm, p),
            critical_speed_m_s: s.speed,
            hunting_eigenvalue: C64(s.eigenvalue),
            d_re_lambda_dv_per_m: s.d_re_dv,
            derivative: s.derivative.iter().copied().map(finite).collect(),
            normalized: s.normalized.iter().copied().map(finite).collect(),
            ranking: ranking(&s.normalized).into_iter().filter(|&j| s.derivative[j].is_finite()).collect(),
        },
    )
}
