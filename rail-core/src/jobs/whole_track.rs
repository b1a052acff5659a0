//! `rail simulate --track FILE | --curve R`: a model over a whole track in
//! time (`simulate::whole_track`, docs/curving.md section 9), one result
//! for every view: the text summary, `--json`, `--npz`/`--mat`, and the
//! files `whole_track.csv`, `track_record.csv` and the plots
//! (`report::whole_track`).

use super::{finish, About, JobError};
use crate::simulate::whole_track::{self, Integration, WholeTrackJob, WholeTrackRun};
use serde::Serialize;

/// The result of a whole-track run: what it is ([`About`]), the time
/// histories (Y, Q, Y/Q per wheel, Sum Y per wheelset, the outputs, as
/// `whole_track.csv` has them) and the statistics.
#[derive(Clone, Debug, Serialize)]
pub struct WholeTrack {
    /// Model, provenance (contact laws, irregularities, integration), notes, warnings.
    #[serde(flatten)]
    pub about: About,
    /// The run.
    #[serde(flatten)]
    pub run: WholeTrackRun,
}

/// Runs `job` (module docs).
pub fn run(job: &WholeTrackJob) -> Result<WholeTrack, JobError> {
    let run = whole_track::run(job)?;
    let mut about = match job.integration {
        Integration::Linear => About::linear(job.asm),
        Integration::Nonlinear(_) => About::full_characteristics(job.asm),
    };
    about = about
        .from_(format!("track '{}'; irregularities: {}", run.track, run.irregularities))
        .from_(format!("integration: {}", run.integration));
    for c in &run.contact {
        about = about.from_(format!("contact {c}"));
    }
    about = about.from_(format!("track support: {}", run.track_support));
    about.notes.extend(run.notes.iter().cloned());
    let lifted: usize = run.wheels.iter().map(|w| w.lifted).sum();
    if lifted > 0 {
        about.warnings.push(format!("{lifted} wheel samples with the wheel lifted (Q <= 0; Y/Q set to 0 there)"));
    }
    // Wheelsets standing on their Hertz contacts with their own bounce or
    // roll DOF (analysis/wheelrail/profile.rs, "A wheelset with vertical and
    // roll DOFs").
    let standing: Vec<&str> = job
        .vehicle
        .wheelsets
        .iter()
        .filter(|w| (w.z.is_some() || w.roll.is_some()) && w.law.hertz_standing())
        .map(|w| w.name.as_str())
        .collect();
    if matches!(job.integration, Integration::Nonlinear(_))
        && !standing.is_empty()
        && job.vehicle.vertical_support.is_none()
    {
        about.warnings.push(format!(
            "wheelsets {} stand on their Hertz contacts with their own vertical and roll DOFs: on this vertically \
             rigid track their bounce and roll modes (a few hundred Hz) are damped only by the suspension, so Q rings \
             about its static value and a wheel may lift for a few milliseconds; compare the Q peaks and lifted samples \
             with a run at --rtol 1e-6 --atol 1e-9, and see --rail-vertical-stiffness and --rail-vertical-damping \
             (docs/simulation.md, \"A wheelset with vertical and roll DOFs\")",
            standing.join(", ")
        ));
    }
    let above: usize = run.wheels.iter().map(|w| w.above_nadal).sum();
    if above > 0 {
        let largest = run.wheels.iter().flat_map(|w| w.y_over_q.iter().copied()).fold(0.0f64, f64::max);
        let rail = if !standing.is_empty() {
            "follows the climb with the wheelsets' own vertical and roll DOFs only as far as the contact table reaches"
        } else if job.vehicle.rail_support.is_some() {
            "keeps it on its rail (the rail moves laterally, but the wheelsets have no vertical or roll DOF to climb)"
        } else {
            "keeps it on a rigid rail (the wheelsets have no vertical or roll DOF; --rail-mass, --rail-stiffness and --rail-damping make the track laterally flexible)"
        };
        about.warnings.push(format!(
            "{above} wheel samples with Y/Q above Nadal's limit (the flange angle's, with the contact's friction; largest Y/Q {largest:.2}): \
             a wheel would climb its flange there, but the model {rail}, \
             so the wheel forces and safety indices past that point are not credible (docs/simulation.md, \"Forces past the tread-flange jump\")"
        ));
    }
    finish("simulate --track", WholeTrack { about, run })
}
