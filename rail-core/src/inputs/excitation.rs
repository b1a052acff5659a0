//! The track irregularities that excite a vehicle, as independent random
//! processes: alignment, gauge, vertical profile and cross-level, each with
//! its own spectrum (docs/track-spectra.md, "Four irregularities").
//!
//! The four are the usual description of track geometry: every rail
//! position is a combination of them (the rails `[left, right]`, lateral
//! `y` positive towards +y, vertical `z` positive downwards, as in
//! [`crate::wheelrail::RailPositions`]):
//!
//! ```text
//! y_L = a - g/2,   y_R = a + g/2,   z_L = p - c/2,   z_R = p + c/2
//! ```
//!
//! with `a` the alignment, `g` the gauge deviation, `p` the vertical profile
//! and `c` the cross-level. Taken as independent processes with one-sided
//! PSDs `S_a, S_g, S_p, S_c`, the per-rail cross-spectral matrix at one
//! point follows as `S_rails = T diag(S_a, S_g, S_p, S_c) T^T` with the
//! matrix `T` of the combination above; at two wheelsets a distance `d`
//! apart every entry carries the phase `e^{-i 2 pi n d}` of the lag. A
//! model's inputs are the combinations themselves (`u`, `u_g`, `u_z`, `u_c`,
//! docs/model-format.md), so the response to each process is that of its
//! own input columns, and the responses to the processes add.

use crate::model::TrackChannel;
use crate::track::{TrackError, TrackSpectrum};

/// One spectrum per irregularity channel; a channel without one is not excited.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Excitation {
    /// `(channel, spectrum)`, at most one per channel, in [`TrackChannel::ALL`] order.
    processes: Vec<(TrackChannel, TrackSpectrum)>,
}

impl Excitation {
    /// No irregularity.
    pub fn new() -> Excitation {
        Excitation::default()
    }

    /// The alignment alone, with spectrum `s` (the single-input analyses of
    /// the seed paper).
    pub fn alignment(s: TrackSpectrum) -> Excitation {
        Excitation::new().with(TrackChannel::Alignment, s)
    }

    /// This excitation with `channel` driven by `s` (replacing its former spectrum).
    pub fn with(mut self, channel: TrackChannel, s: TrackSpectrum) -> Excitation {
        self.set(channel, s);
        self
    }

    /// Drives `channel` by `s` (replacing its former spectrum).
    pub fn set(&mut self, channel: TrackChannel, s: TrackSpectrum) {
        self.processes.retain(|(c, _)| *c != channel);
        self.processes.push((channel, s));
        self.processes.sort_by_key(|(c, _)| *c);
    }

    /// The spectrum of `channel`, if it is excited.
    pub fn get(&self, channel: TrackChannel) -> Option<&TrackSpectrum> {
        self.processes.iter().find(|(c, _)| *c == channel).map(|(_, s)| s)
    }

    /// The processes, in channel order.
    pub fn processes(&self) -> &[(TrackChannel, TrackSpectrum)] {
        &self.processes
    }

    /// Whether no channel is excited.
    pub fn is_empty(&self) -> bool {
        self.processes.is_empty()
    }

    /// All four irregularities of a track class: `fra5` or `fra6` (the FRA
    /// classes with all four spectra built in: `fraN-alignment`,
    /// `fraN-gauge`, `fraN-vertical`, `fraN-cross-level`).
    pub fn class(name: &str) -> Result<Excitation, TrackError> {
        let key = name.trim().to_ascii_lowercase();
        if !matches!(key.as_str(), "fra5" | "fra6") {
            return Err(TrackError::UnknownName { name: name.to_string(), valid: vec!["fra5", "fra6"] });
        }
        let mut e = Excitation::new();
        for (channel, suffix) in [
            (TrackChannel::Alignment, "alignment"),
            (TrackChannel::Gauge, "gauge"),
            (TrackChannel::VerticalProfile, "vertical"),
            (TrackChannel::CrossLevel, "cross-level"),
        ] {
            e.set(channel, TrackSpectrum::by_name(&format!("{key}-{suffix}"))?);
        }
        Ok(e)
    }

    /// One line per process, `channel: spectrum name`.
    pub fn describe(&self) -> Vec<String> {
        self.processes.iter().map(|(c, s)| format!("{}: {}", c.word(), s.name())).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn classes_give_all_four_and_channels_are_unique() {
        let e = Excitation::class("FRA5").expect("class");
        let names: Vec<&str> = e.processes().iter().map(|(_, s)| s.name()).collect();
        assert_eq!(names, ["fra5-alignment", "fra5-gauge", "fra5-vertical", "fra5-cross-level"]);
        assert!(Excitation::class("fra4").is_err());
        let a = TrackSpectrum::by_name("fra6-alignment").expect("s");
        let e = e.with(TrackChannel::Alignment, a);
        assert_eq!(e.processes().len(), 4);
        assert_eq!(e.get(TrackChannel::Alignment).map(|s| s.name()), Some("fra6-alignment"));
    }
}
