//! A whole track: its design geometry ([`crate::inputs::geometry`]) and the
//! irregularities of its two rails, synthesized from named spectra or read
//! from a measured record (docs/track-file.md).
//!
//! The irregularities become one [`TrackRecord`] per channel (alignment,
//! gauge, vertical profile, cross-level; docs/model-format.md, "Track
//! inputs"), all on one spatial step and one period, so that every
//! wheelset samples each channel at its own distance exactly (a harmonic
//! sum, [`crate::inputs::synthesis`]). A measured record is brought to the
//! same form: resampled by linear interpolation onto the run's step,
//! its mean removed, padded with zeros to the period, transformed, and
//! (optionally) cut to a wavelength band; then it is a sum of harmonics
//! like a synthesized one, so a record that *is* a synthesized track
//! written out ([`ChannelRecords::to_csv`]) gives the synthesized run back
//! (test `measured_record_of_a_synthesized_track_is_that_track`).

use super::geometry::{ElementKind, ElementSpec, GeometryError, TrackDesign};
use super::synthesis::{Amplitudes, SynthesisError, SynthesisSpec, TrackRecord};
use crate::model::{ModelError, Source, TrackChannel};
use crate::track::{TrackError, TrackSpectrum};
use crate::units::Dimension;
use serde::Deserialize;
use std::ops::Range;
use std::path::{Path, PathBuf};
use toml::Spanned;

/// Errors of a track description.
#[derive(Debug, thiserror::Error)]
pub enum TrackFileError {
    /// An error at a place in the track file (file:line:column).
    #[error("{0}")]
    At(ModelError),
    /// A track that is not valid as a whole (what was expected is in the message).
    #[error("track: {0}")]
    Spec(String),
    /// The design geometry.
    #[error("{0}")]
    Geometry(#[from] GeometryError),
    /// A spectrum.
    #[error("{0}")]
    Spectrum(#[from] TrackError),
    /// The synthesis.
    #[error("{0}")]
    Synthesis(#[from] SynthesisError),
    /// A file that cannot be read.
    #[error(transparent)]
    File(#[from] rail_model::files::FileError),
}

/// The wavelength band [m] a track's irregularities are cut to by default:
/// 3 m to 150 m, the D1 (3-25 m), D2 (25-70 m) and D3 (70-150 m,
/// longitudinal level) wavelength ranges of EN 13848-1/-2 together.
pub const DEFAULT_WAVELENGTHS_M: (f64, f64) = (3.0, 150.0);

/// One synthesized channel.
#[derive(Clone, Debug, PartialEq)]
pub struct SynthChannel {
    /// Which irregularity.
    pub channel: TrackChannel,
    /// Its spectrum.
    pub spectrum: TrackSpectrum,
    /// Its seed (each channel its own: independent processes).
    pub seed: u64,
}

/// A measured record: distance and up to four channels, in m.
#[derive(Clone, Debug, PartialEq)]
pub struct MeasuredRecord {
    /// Where it was read from.
    pub file: String,
    /// Distance of each sample [m], strictly increasing.
    pub distance_m: Vec<f64>,
    /// The channels it holds [m] (per-rail columns already combined).
    pub channels: Vec<(TrackChannel, Vec<f64>)>,
}

/// The irregularities of a track.
#[derive(Clone, Debug, PartialEq)]
pub enum Irregularities {
    /// None: the design track only.
    None,
    /// Synthesized from spectra, each channel with its own seed.
    Synthesized {
        /// The channels.
        channels: Vec<SynthChannel>,
        /// Amplitude model of the harmonics.
        amplitudes: Amplitudes,
    },
    /// A measured record.
    Measured(MeasuredRecord),
}

/// A whole track.
#[derive(Clone, Debug, PartialEq)]
pub struct Track {
    /// Its name.
    pub name: String,
    /// Where it comes from, if said.
    pub source: Option<String>,
    /// The design geometry.
    pub design: TrackDesign,
    /// The irregularities.
    pub irregularities: Irregularities,
    /// Wavelength band [m] (shortest, longest) the irregularities are cut to;
    /// `None` for a measured record kept whole.
    pub wavelengths_m: Option<(f64, f64)>,
    /// Whether the file gave the cant base (else the caller may choose one,
    /// e.g. the model's rail-head distance).
    pub cant_base_given: bool,
}

/// The irregularities as records, ready to sample.
#[derive(Clone, Debug)]
pub struct ChannelRecords {
    /// One record per channel present (a missing channel is zero).
    pub records: Vec<(TrackChannel, TrackRecord)>,
    /// Spatial step [m].
    pub step_m: f64,
    /// Period [m] of every record.
    pub period_m: f64,
    /// The wavenumber band the records hold [cycles/m].
    pub band_cycles_m: (f64, f64),
    /// How they were made (synthesis or measured, resampling, band).
    pub note: String,
}

impl ChannelRecords {
    /// The record of `channel`, if present.
    pub fn get(&self, channel: TrackChannel) -> Option<&TrackRecord> {
        self.records.iter().find(|(c, _)| *c == channel).map(|(_, r)| r)
    }

    /// The records as a measured-record CSV (docs/track-file.md): distance
    /// and one column per channel over one period, shortest round-trip
    /// floats (reading it back gives the same samples bit for bit).
    pub fn to_csv(&self) -> Result<String, SynthesisError> {
        let n = self.records.first().map_or(0, |(_, r)| r.samples);
        let mut cols = Vec::new();
        for (c, r) in &self.records {
            cols.push((*c, r.sample(0.0, n)?.0));
        }
        let mut out = String::from("# rail track record: one period of the irregularities, in m\n");
        out.push_str(&crate::report::csv::header(
            &std::iter::once(("distance", "m")).chain(cols.iter().map(|(c, _)| (c.key(), "m"))).collect::<Vec<_>>(),
        ));
        out.push('\n');
        for k in 0..n {
            out.push_str(&format!("{:e}", k as f64 * self.step_m));
            for (_, v) in &cols {
                out.push_str(&format!(",{:e}", v[k]));
            }
            out.push('\n');
        }
        Ok(out)
    }
}

impl Irregularities {
    /// The records on spatial step `step_m` covering at least `length_m`,
    /// holding the wavelengths `wavelengths_m` (shortest, longest) [m].
    pub fn records(
        &self,
        step_m: f64,
        length_m: f64,
        wavelengths_m: Option<(f64, f64)>,
    ) -> Result<ChannelRecords, TrackFileError> {
        let band = wavelengths_m.map(|(lo, hi)| (1.0 / hi, 1.0 / lo));
        match self {
            Irregularities::None => Ok(ChannelRecords {
                records: Vec::new(),
                step_m,
                period_m: f64::INFINITY,
                band_cycles_m: (0.0, 0.0),
                note: "no irregularities: the design track only".into(),
            }),
            Irregularities::Synthesized { channels, amplitudes } => {
                let band = band.unwrap_or((1.0 / DEFAULT_WAVELENGTHS_M.1, 1.0 / DEFAULT_WAVELENGTHS_M.0));
                let mut records = Vec::new();
                for c in channels {
                    let spec = SynthesisSpec {
                        band,
                        length_m: length_m.max(1.0 / band.0),
                        step_m,
                        amplitudes: *amplitudes,
                        seed: c.seed,
                    };
                    records.push((c.channel, TrackRecord::synthesize(&c.spectrum, &spec)?));
                }
                let period_m = records.first().map_or(f64::INFINITY, |(_, r)| r.period_m());
                let names: Vec<String> = channels
                    .iter()
                    .map(|c| format!("{} {} (seed {})", c.channel.word(), c.spectrum.name(), c.seed))
                    .collect();
                Ok(ChannelRecords {
                    records,
                    step_m,
                    period_m,
                    band_cycles_m: band,
                    note: format!(
                        "synthesized ({:?} amplitudes), wavelengths {:.3}-{:.1} m: {}",
                        amplitudes,
                        1.0 / band.1,
                        1.0 / band.0,
                        names.join("; ")
                    ),
                })
            }
            Irregularities::Measured(m) => m.records(step_m, length_m, wavelengths_m),
        }
    }
}

impl MeasuredRecord {
    /// Resampled onto `step_m` from the record's first distance, mean
    /// removed, zero-padded to a period of at least `length_m` and the
    /// record (whole steps: the FFT takes any length), transformed; harmonics outside the
    /// wavelengths `(shortest, longest)` [m] dropped (module docs; 0 and
    /// infinity leave that end at the record's limits).
    pub fn records(
        &self,
        step_m: f64,
        length_m: f64,
        wavelengths_m: Option<(f64, f64)>,
    ) -> Result<ChannelRecords, TrackFileError> {
        let err = |m: String| TrackFileError::Spec(format!("measured record '{}': {m}", self.file));
        if !(step_m.is_finite() && step_m > 0.0) {
            return Err(err(format!("step {step_m} m: expected > 0")));
        }
        let d = &self.distance_m;
        let (d0, d1) = (d[0], d[d.len() - 1]);
        let count = (((d1 - d0) / step_m) * (1.0 + 1e-12)).floor() as usize + 1;
        let want = (length_m / step_m).ceil() as usize;
        let samples = count.max(want).max(8);
        if samples > 1 << 26 {
            return Err(err(format!("{samples} samples at {step_m} m: expected at most 2^26")));
        }
        // The record's own step: resampling is the identity when it equals
        // the run's (a record written by `to_csv`).
        let own = (d1 - d0) / (d.len() - 1) as f64;
        let same_grid = (own / step_m - 1.0).abs() < 1e-9
            && d.iter().enumerate().all(|(k, x)| (x - d0 - k as f64 * step_m).abs() <= 1e-9 * step_m.max(x.abs()));
        let period = samples as f64 * step_m;
        let nyquist = 0.5 / step_m;
        let (shortest, longest) = wavelengths_m.unwrap_or((0.0, f64::INFINITY));
        if shortest > 0.0 && 1.0 / shortest >= nyquist {
            return Err(err(format!(
                "the shortest wavelength {shortest} m is not above twice the step {step_m} m: expected a step < {} m",
                0.5 * shortest
            )));
        }
        let n1 = if longest.is_finite() { (1.0 / longest).max(1.0 / period) } else { 1.0 / period };
        let n2 = if shortest > 0.0 { 1.0 / shortest } else { nyquist * (1.0 - 1e-9) };
        if !(n1 > 0.0 && n2 > n1) {
            return Err(err(format!("wavelengths [{shortest}, {longest}] m: expected 0 < shortest < longest")));
        }
        let mut records = Vec::new();
        for (channel, values) in &self.channels {
            let mut x: Vec<f64> = if same_grid {
                values.clone()
            } else {
                (0..count).map(|k| interpolate(d, values, d0 + k as f64 * step_m)).collect()
            };
            let mean = x.iter().sum::<f64>() / x.len() as f64;
            x.iter_mut().for_each(|v| *v -= mean);
            x.resize(samples, 0.0);
            let rec = TrackRecord::from_samples(&format!("{} ({})", self.file, channel.key()), &x, step_m, (n1, n2))?;
            records.push((*channel, rec));
        }
        Ok(ChannelRecords {
            records,
            step_m,
            period_m: period,
            band_cycles_m: (n1, n2),
            note: format!(
                "measured record {} ({} samples over {:.1} m{}), mean removed, zero-padded to a {:.1} m period, wavelengths {:.3}-{:.1} m kept",
                self.file,
                d.len(),
                d1 - d0,
                if same_grid { String::new() } else { format!(", resampled linearly from {own:.4} m to {step_m:.4} m") },
                period,
                1.0 / n2,
                1.0 / n1
            ),
        })
    }

    /// Parses a record CSV (docs/track-file.md). `file` names it in messages.
    pub fn from_csv_str(text: &str, file: &str) -> Result<MeasuredRecord, TrackFileError> {
        let at = |line: usize, m: String| TrackFileError::Spec(format!("{file}:{line}: {m}"));
        let text = text.strip_prefix('\u{feff}').unwrap_or(text);
        let mut header: Option<Vec<(Column, f64)>> = None;
        let mut rows: Vec<Vec<f64>> = Vec::new();
        let mut header_line = 0;
        for (idx, raw) in text.lines().enumerate() {
            let line = idx + 1;
            let t = raw.trim();
            if t.is_empty() || t.starts_with('#') {
                continue;
            }
            let fields: Vec<&str> = t.split(',').map(str::trim).collect();
            match &header {
                None => {
                    let mut cols = Vec::new();
                    for f in &fields {
                        cols.push(parse_column(f).map_err(|m| at(line, m))?);
                    }
                    if cols.first().map(|c| c.0) != Some(Column::Distance) {
                        return Err(at(line, "the first column must be the distance, e.g. 'distance [m]'".into()));
                    }
                    for (i, c) in cols.iter().enumerate() {
                        if cols[..i].iter().any(|o| o.0 == c.0) {
                            return Err(at(line, format!("column '{}' appears twice", fields[i])));
                        }
                    }
                    header = Some(cols);
                    header_line = line;
                }
                Some(cols) => {
                    if fields.len() != cols.len() {
                        return Err(at(
                            line,
                            format!("{} fields: expected {} (as the header)", fields.len(), cols.len()),
                        ));
                    }
                    let mut row = Vec::with_capacity(fields.len());
                    for (f, (_, scale)) in fields.iter().zip(cols) {
                        let v: f64 = f.parse().map_err(|_| at(line, format!("'{f}': expected a number")))?;
                        if !v.is_finite() {
                            return Err(at(line, format!("'{f}': expected a finite number")));
                        }
                        row.push(v * scale);
                    }
                    if let Some(prev) = rows.last() {
                        if row[0] <= prev[0] {
                            return Err(at(
                                line,
                                format!("distance {} m: expected strictly increasing distances", row[0]),
                            ));
                        }
                    }
                    rows.push(row);
                }
            }
        }
        let Some(cols) = header else {
            return Err(at(
                0,
                "no header: expected e.g. 'distance [m],alignment [m],gauge [m],vertical_profile [m],cross_level [m]'"
                    .into(),
            ));
        };
        if rows.len() < 2 {
            return Err(at(header_line, format!("{} data rows: expected at least 2", rows.len())));
        }
        let column = |k: usize| rows.iter().map(|r| r[k]).collect::<Vec<f64>>();
        let find = |c: Column| cols.iter().position(|x| x.0 == c);
        let mut channels = Vec::new();
        let per_rail = [Column::LeftLateral, Column::RightLateral, Column::LeftVertical, Column::RightVertical];
        let has_rail = per_rail.iter().any(|c| find(*c).is_some());
        let has_combo = TrackChannel::ALL.iter().any(|c| find(Column::Channel(*c)).is_some());
        if has_rail && has_combo {
            return Err(at(
                header_line,
                "give either the four combinations (alignment, gauge, vertical_profile, cross_level) or the rails' positions (left_lateral, right_lateral, left_vertical, right_vertical), not both".into(),
            ));
        }
        if has_rail {
            let get = |c: Column| find(c).map(column);
            // Lateral or vertical per-rail columns come in pairs.
            for (l, r, mean_ch, diff_ch) in [
                (Column::LeftLateral, Column::RightLateral, TrackChannel::Alignment, TrackChannel::Gauge),
                (Column::LeftVertical, Column::RightVertical, TrackChannel::VerticalProfile, TrackChannel::CrossLevel),
            ] {
                match (get(l), get(r)) {
                    (Some(a), Some(b)) => {
                        channels.push((mean_ch, a.iter().zip(&b).map(|(a, b)| 0.5 * (a + b)).collect()));
                        channels.push((diff_ch, a.iter().zip(&b).map(|(a, b)| b - a).collect()));
                    }
                    (None, None) => {}
                    _ => {
                        return Err(at(header_line, "the per-rail columns come in left/right pairs".into()));
                    }
                }
            }
        } else {
            for c in TrackChannel::ALL {
                if let Some(k) = find(Column::Channel(c)) {
                    channels.push((c, column(k)));
                }
            }
        }
        channels.sort_by_key(|(c, _)| *c);
        if channels.is_empty() {
            return Err(at(header_line, "no irregularity column besides the distance".into()));
        }
        Ok(MeasuredRecord { file: file.to_string(), distance_m: column(0), channels })
    }

    /// Reads a record CSV file.
    pub fn from_csv_file(path: &Path) -> Result<MeasuredRecord, TrackFileError> {
        let shown = path.display().to_string();
        let text = rail_model::files::read_text(path, &shown, "track record CSV", rail_model::files::MAX_TABLE_BYTES)?;
        MeasuredRecord::from_csv_str(&text, &shown)
    }
}

/// Linear interpolation of `(d, v)` at `x` (constant beyond the ends).
fn interpolate(d: &[f64], v: &[f64], x: f64) -> f64 {
    let k = d.partition_point(|&di| di <= x);
    if k == 0 {
        return v[0];
    }
    if k >= d.len() {
        return v[v.len() - 1];
    }
    let t = (x - d[k - 1]) / (d[k] - d[k - 1]);
    v[k - 1] + t * (v[k] - v[k - 1])
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Column {
    Distance,
    Channel(TrackChannel),
    LeftLateral,
    RightLateral,
    LeftVertical,
    RightVertical,
}

/// A header cell `name [unit]` or `name_unit` (unit m or mm) -> the column and its factor to m.
fn parse_column(cell: &str) -> Result<(Column, f64), String> {
    let c = cell.trim().to_ascii_lowercase();
    let (name, unit) = if let Some((n, u)) = c.split_once('[') {
        (n.trim().to_string(), u.trim_end_matches(']').trim().to_string())
    } else if let Some(n) = c.strip_suffix("_mm") {
        (n.to_string(), "mm".to_string())
    } else if let Some(n) = c.strip_suffix("_m") {
        (n.to_string(), "m".to_string())
    } else {
        return Err(format!("column '{cell}' has no unit: write e.g. '{cell} [m]' or '{cell} [mm]'"));
    };
    let scale = match unit.as_str() {
        "m" => 1.0,
        "mm" => 1e-3,
        other => return Err(format!("column '{cell}': unit '{other}', expected m or mm")),
    };
    let col = match name.as_str() {
        "distance" | "s" => Column::Distance,
        "left_lateral" => Column::LeftLateral,
        "right_lateral" => Column::RightLateral,
        "left_vertical" => Column::LeftVertical,
        "right_vertical" => Column::RightVertical,
        other => match TrackChannel::from_key(other) {
            Some(ch) => Column::Channel(ch),
            None => {
                return Err(format!(
                    "unknown column '{cell}': expected distance, alignment, gauge, vertical_profile, cross_level, or left_lateral, right_lateral, left_vertical, right_vertical"
                ))
            }
        },
    };
    Ok((col, scale))
}

// ---------------------------------------------------------------- the file

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawTrackFile {
    track: RawMeta,
    #[serde(default, rename = "element")]
    elements: Vec<RawElement>,
    #[serde(default)]
    irregularities: Option<RawIrregularities>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawMeta {
    name: String,
    #[serde(default)]
    description: Option<String>,
    #[serde(default)]
    source: Option<String>,
    #[serde(default)]
    cant_base: Option<Spanned<toml::Value>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawElement {
    #[serde(rename = "type")]
    kind: Spanned<String>,
    length: Spanned<toml::Value>,
    #[serde(default)]
    radius: Option<Spanned<toml::Value>>,
    #[serde(default)]
    direction: Option<Spanned<String>>,
    #[serde(default)]
    cant: Option<Spanned<toml::Value>>,
    #[serde(default)]
    gauge_widening: Option<Spanned<toml::Value>>,
    #[serde(default)]
    #[allow(dead_code)]
    note: Option<String>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawIrregularities {
    #[serde(default)]
    class: Option<Spanned<String>>,
    #[serde(default)]
    seed: Option<u64>,
    #[serde(default)]
    amplitudes: Option<Spanned<String>>,
    #[serde(default)]
    shortest_wavelength: Option<Spanned<toml::Value>>,
    #[serde(default)]
    longest_wavelength: Option<Spanned<toml::Value>>,
    #[serde(default)]
    alignment: Option<RawChannel>,
    #[serde(default)]
    gauge: Option<RawChannel>,
    #[serde(default)]
    vertical_profile: Option<RawChannel>,
    #[serde(default)]
    cross_level: Option<RawChannel>,
    #[serde(default)]
    measured: Option<Spanned<String>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawChannel {
    spectrum: Spanned<String>,
    #[serde(default)]
    seed: Option<u64>,
}

struct Reader<'a> {
    src: &'a Source,
    base: Option<&'a Path>,
}

impl Reader<'_> {
    fn err(&self, span: Range<usize>, m: impl Into<String>) -> TrackFileError {
        TrackFileError::At(self.src.error(span, m))
    }

    /// A quantity: a number in SI, or a string with a unit of `want`.
    fn quantity(&self, v: &Spanned<toml::Value>, want: Dimension, what: &str) -> Result<f64, TrackFileError> {
        let x = match v.get_ref() {
            toml::Value::Integer(i) => *i as f64,
            toml::Value::Float(f) => *f,
            toml::Value::String(s) => crate::units::parse_si(s, want, what).map_err(|m| self.err(v.span(), m))?,
            other => {
                return Err(self.err(
                    v.span(),
                    format!(
                        "{what}: expected a number (SI) or a quantity with a unit such as \"300m\", got {}",
                        other.type_str()
                    ),
                ))
            }
        };
        if !x.is_finite() {
            return Err(self.err(v.span(), format!("{what} {x}: expected a finite value")));
        }
        Ok(x)
    }

    fn positive(&self, v: &Spanned<toml::Value>, want: Dimension, what: &str) -> Result<f64, TrackFileError> {
        let x = self.quantity(v, want, what)?;
        if x <= 0.0 {
            return Err(self.err(v.span(), format!("{what} {x}: expected > 0")));
        }
        Ok(x)
    }
}

impl Track {
    /// A straight track of `length_m` [m] whose two rails carry one
    /// alignment synthesized from `spectrum` with `seed`, cut to
    /// `wavelengths_m` (shortest, longest) [m]: the plain `rail simulate
    /// --nonlinear` of a model whose wheelsets name profiles.
    pub fn straight_alignment(
        length_m: f64,
        spectrum: TrackSpectrum,
        seed: u64,
        amplitudes: crate::inputs::synthesis::Amplitudes,
        wavelengths_m: (f64, f64),
    ) -> Result<Track, TrackFileError> {
        let (lo, hi) = wavelengths_m;
        if !(lo > 0.0 && hi > lo && hi.is_finite()) {
            return Err(TrackFileError::Spec(format!(
                "wavelengths {lo}-{hi} m: expected 0 < shortest < longest (a band that leaves some waves)"
            )));
        }
        Ok(Track {
            name: format!("straight, {length_m} m, alignment {}", spectrum.name()),
            source: None,
            design: TrackDesign::straight(length_m)?,
            irregularities: Irregularities::Synthesized {
                channels: vec![SynthChannel { channel: TrackChannel::Alignment, spectrum, seed }],
                amplitudes,
            },
            wavelengths_m: Some(wavelengths_m),
            cant_base_given: false,
        })
    }

    /// [`Track::straight_alignment`] for a run at `speed_m_s` [m/s] with
    /// the irregularity's band `band_hz` (lowest, highest) [Hz]: the band's
    /// wavelengths kept inside 3-70 m, the D1 and D2 alignment ranges of
    /// EN 13848-1 (longer waves move the rails by more than the flangeway
    /// clearance, and the run starts centred). The one home of that choice,
    /// for `rail simulate --nonlinear` on profiles and the Python package's
    /// `simulate`.
    pub fn straight_alignment_at(
        length_m: f64,
        spectrum: TrackSpectrum,
        seed: u64,
        amplitudes: crate::inputs::synthesis::Amplitudes,
        band_hz: (f64, f64),
        speed_m_s: f64,
    ) -> Result<Track, TrackFileError> {
        let (f_min, f_max) = band_hz;
        if !(f_min > 0.0 && f_max > f_min && f_max.is_finite()) {
            return Err(TrackFileError::Spec(format!(
                "irregularity band f_min = {f_min} Hz, f_max = {f_max} Hz (--f-min, --f-max): expected 0 < f_min < f_max"
            )));
        }
        if !(speed_m_s.is_finite() && speed_m_s > 0.0) {
            return Err(TrackFileError::Spec(format!("speed {speed_m_s} m/s: expected > 0")));
        }
        let band = ((speed_m_s / f_max).max(3.0), (speed_m_s / f_min).min(70.0));
        Track::straight_alignment(length_m, spectrum, seed, amplitudes, band)
    }

    /// Parses a track file (TOML, docs/track-file.md); `file` names it in
    /// messages, `base` is the folder a measured record's path is relative
    /// to. `default_cant_base_m` is used when the file gives none.
    pub fn from_str(
        text: &str,
        file: &str,
        base: Option<&Path>,
        default_cant_base_m: f64,
    ) -> Result<Track, TrackFileError> {
        let src = Source::new(file, text);
        let raw: RawTrackFile = toml::from_str(text)
            .map_err(|e| TrackFileError::At(src.error(e.span().unwrap_or(0..0), e.message().trim().to_string())))?;
        let r = Reader { src: &src, base };
        let cant_base_m = match &raw.track.cant_base {
            Some(v) => r.positive(v, Dimension::LENGTH, "cant_base")?,
            None => default_cant_base_m,
        };
        let mut specs = Vec::new();
        for e in &raw.elements {
            let kind = match e.kind.get_ref().trim().to_ascii_lowercase().as_str() {
                "straight" => ElementKind::Straight,
                "transition" | "clothoid" => ElementKind::Transition,
                "curve" => ElementKind::Curve,
                other => {
                    return Err(
                        r.err(e.kind.span(), format!("element type '{other}': expected straight, transition or curve"))
                    )
                }
            };
            let length_m = r.positive(&e.length, Dimension::LENGTH, "length")?;
            let only_curve = |x: &Option<Spanned<toml::Value>>, key: &str| -> Result<(), TrackFileError> {
                match (x, kind) {
                    (Some(v), ElementKind::Straight | ElementKind::Transition) => Err(r.err(
                        v.span(),
                        format!("`{key}` belongs to a curve: a {} takes its values from its neighbours", kind.key()),
                    )),
                    _ => Ok(()),
                }
            };
            only_curve(&e.radius, "radius")?;
            only_curve(&e.cant, "cant")?;
            only_curve(&e.gauge_widening, "gauge_widening")?;
            let mut spec = match kind {
                ElementKind::Straight => ElementSpec::straight(length_m),
                ElementKind::Transition => ElementSpec::transition(length_m),
                ElementKind::Curve => {
                    let Some(rad) = &e.radius else {
                        return Err(r.err(e.kind.span(), "a curve needs its `radius`"));
                    };
                    let radius = r.positive(rad, Dimension::LENGTH, "radius")?;
                    let right = match &e.direction {
                        None => {
                            return Err(
                                r.err(e.kind.span(), "a curve needs its `direction`: \"right\" (+y) or \"left\"")
                            )
                        }
                        Some(d) => match d.get_ref().trim().to_ascii_lowercase().as_str() {
                            "right" => true,
                            "left" => false,
                            other => {
                                return Err(r.err(d.span(), format!("direction '{other}': expected right or left")))
                            }
                        },
                    };
                    let cant = match &e.cant {
                        Some(c) => {
                            let h = r.quantity(c, Dimension::LENGTH, "cant")?;
                            if !(0.0..cant_base_m).contains(&h) {
                                return Err(r.err(
                                    c.span(),
                                    format!("cant {h} m: expected 0 <= cant < the cant base {cant_base_m} m"),
                                ));
                            }
                            h
                        }
                        None => 0.0,
                    };
                    ElementSpec::curve(length_m, radius, right, cant)
                }
            };
            if let Some(w) = &e.gauge_widening {
                spec.gauge_widening_m = r.quantity(w, Dimension::LENGTH, "gauge_widening")?;
                if spec.gauge_widening_m < 0.0 {
                    return Err(r.err(w.span(), "gauge_widening: expected >= 0"));
                }
            }
            if kind != ElementKind::Curve && e.direction.is_some() {
                let d = e.direction.as_ref().map_or(0..0, |d| d.span());
                return Err(r.err(d, format!("`direction` belongs to a curve, not a {}", kind.key())));
            }
            specs.push(spec);
        }
        if specs.is_empty() {
            return Err(r.err(
                0..0,
                "the track has no [[element]]: give at least one, e.g. type = \"straight\", length = \"1km\"",
            ));
        }
        let design = TrackDesign::new(&specs, cant_base_m)?;
        let (irregularities, wavelengths_m) = match &raw.irregularities {
            None => (Irregularities::None, None),
            Some(ir) => r.irregularities(ir)?,
        };
        let _ = &raw.track.description;
        Ok(Track {
            name: raw.track.name,
            source: raw.track.source,
            design,
            irregularities,
            wavelengths_m,
            cant_base_given: raw.track.cant_base.is_some(),
        })
    }

    /// Reads a track file.
    pub fn from_path(path: &Path, default_cant_base_m: f64) -> Result<Track, TrackFileError> {
        let shown = path.display().to_string();
        let text = rail_model::files::read_text(path, &shown, "track file", rail_model::files::MAX_MODEL_BYTES)?;
        Track::from_str(&text, &shown, path.parent(), default_cant_base_m)
    }

    /// The same track with another cant base (when the file gave none).
    pub fn with_cant_base(mut self, cant_base_m: f64) -> Result<Track, TrackFileError> {
        let specs: Vec<ElementSpec> = self
            .design
            .elements
            .iter()
            .map(|e| ElementSpec {
                kind: e.kind,
                length_m: e.length_m,
                radius_m: (e.kind == ElementKind::Curve).then(|| 1.0 / e.curvature_1_m[0].abs()),
                right: e.curvature_1_m[0] >= 0.0,
                cant_m: e.cant_m[0].abs(),
                gauge_widening_m: e.gauge_widening_m[0],
            })
            .collect();
        self.design = TrackDesign::new(&specs, cant_base_m)?;
        Ok(self)
    }
}

impl Reader<'_> {
    fn irregularities(&self, ir: &RawIrregularities) -> Result<(Irregularities, Option<(f64, f64)>), TrackFileError> {
        let lo = ir
            .shortest_wavelength
            .as_ref()
            .map(|v| self.positive(v, Dimension::LENGTH, "shortest_wavelength"))
            .transpose()?;
        let hi = ir
            .longest_wavelength
            .as_ref()
            .map(|v| self.positive(v, Dimension::LENGTH, "longest_wavelength"))
            .transpose()?;
        if let (Some(a), Some(b)) = (lo, hi) {
            if a >= b {
                let span = ir.longest_wavelength.as_ref().map_or(0..0, |v| v.span());
                return Err(
                    self.err(span, format!("longest_wavelength {b} m: expected more than shortest_wavelength {a} m"))
                );
            }
        }
        if let Some(m) = &ir.measured {
            for (given, key) in [
                (ir.class.is_some(), "class"),
                (ir.alignment.is_some(), "alignment"),
                (ir.gauge.is_some(), "gauge"),
                (ir.vertical_profile.is_some(), "vertical_profile"),
                (ir.cross_level.is_some(), "cross_level"),
            ] {
                if given {
                    return Err(
                        self.err(m.span(), format!("a measured record and `{key}` (a spectrum) both given: give one"))
                    );
                }
            }
            let rel = PathBuf::from(m.get_ref());
            let path = match self.base {
                Some(b) if rel.is_relative() => b.join(&rel),
                _ => rel,
            };
            let rec = MeasuredRecord::from_csv_file(&path).map_err(|e| self.err(m.span(), e.to_string()))?;
            // An open end of the band is the record's own limit (0: the
            // step's Nyquist wavelength; infinite: the period).
            let band = (lo.is_some() || hi.is_some()).then(|| (lo.unwrap_or(0.0), hi.unwrap_or(f64::INFINITY)));
            return Ok((Irregularities::Measured(rec), band));
        }
        let seed0 = ir.seed.unwrap_or(1);
        let mut channels: Vec<SynthChannel> = Vec::new();
        if let Some(c) = &ir.class {
            let e = crate::inputs::excitation::Excitation::class(c.get_ref())
                .map_err(|x| self.err(c.span(), x.to_string()))?;
            for (k, (channel, spectrum)) in e.processes().iter().enumerate() {
                channels.push(SynthChannel { channel: *channel, spectrum: spectrum.clone(), seed: seed0 + k as u64 });
            }
        }
        for (raw, channel) in [
            (&ir.alignment, TrackChannel::Alignment),
            (&ir.gauge, TrackChannel::Gauge),
            (&ir.vertical_profile, TrackChannel::VerticalProfile),
            (&ir.cross_level, TrackChannel::CrossLevel),
        ] {
            let Some(rc) = raw else { continue };
            let name = rc.spectrum.get_ref();
            let path = self.base.map(|b| b.join(name)).filter(|p| p.exists());
            let spectrum = match path {
                Some(p) => TrackSpectrum::from_csv_file(&p),
                None => TrackSpectrum::load(name),
            }
            .map_err(|e| self.err(rc.spectrum.span(), e.to_string()))?;
            let k = TrackChannel::ALL.iter().position(|c| *c == channel).unwrap_or(0) as u64;
            let seed = rc.seed.unwrap_or(seed0 + k);
            channels.retain(|c| c.channel != channel);
            channels.push(SynthChannel { channel, spectrum, seed });
        }
        channels.sort_by_key(|c| c.channel);
        for (i, a) in channels.iter().enumerate() {
            if let Some(b) = channels[..i].iter().find(|b| b.seed == a.seed) {
                return Err(TrackFileError::Spec(format!(
                    "the {} and {} irregularities have the same seed {}: independent processes need their own seeds",
                    b.channel.word(),
                    a.channel.word(),
                    a.seed
                )));
            }
        }
        let amplitudes = match &ir.amplitudes {
            Some(a) => Amplitudes::parse(a.get_ref()).map_err(|m| self.err(a.span(), m))?,
            None => Amplitudes::Deterministic,
        };
        let band = (lo.unwrap_or(DEFAULT_WAVELENGTHS_M.0), hi.unwrap_or(DEFAULT_WAVELENGTHS_M.1));
        if channels.is_empty() {
            return Ok((Irregularities::None, None));
        }
        Ok((Irregularities::Synthesized { channels, amplitudes }, Some(band)))
    }
}

/// The short form of a single curve (the command line's `--curve 300m
/// --cant 150mm --transition 60m`): a straight, a transition, the curve,
/// a transition and a straight.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ShortCurve {
    /// Radius [m]; `right` gives the direction.
    pub radius_m: f64,
    /// `true` for a curve to the right.
    pub right: bool,
    /// Cant [m].
    pub cant_m: f64,
    /// Transition length [m] (0: none).
    pub transition_m: f64,
    /// Length of the circular curve [m].
    pub curve_m: f64,
    /// Straight before and after [m].
    pub straight_m: f64,
}

/// The default length of a short-form curve's circular part [m]: 200 m,
/// about ten coach lengths, for a run to settle in the curve body.
pub const SHORT_CURVE_M: f64 = 200.0;
/// The default straight before and after a short-form curve [m].
pub const SHORT_STRAIGHT_M: f64 = 100.0;

impl ShortCurve {
    /// The elements.
    pub fn elements(&self) -> Vec<ElementSpec> {
        let mut v = vec![ElementSpec::straight(self.straight_m)];
        if self.transition_m > 0.0 {
            v.push(ElementSpec::transition(self.transition_m));
        }
        v.push(ElementSpec::curve(self.curve_m, self.radius_m, self.right, self.cant_m));
        if self.transition_m > 0.0 {
            v.push(ElementSpec::transition(self.transition_m));
        }
        v.push(ElementSpec::straight(self.straight_m));
        v
    }

    /// The track, with the irregularities given.
    pub fn track(&self, cant_base_m: f64, irregularities: Irregularities) -> Result<Track, TrackFileError> {
        Ok(Track {
            name: format!(
                "{} m curve to the {}, cant {} mm, transitions {} m",
                self.radius_m,
                if self.right { "right" } else { "left" },
                self.cant_m * 1e3,
                self.transition_m
            ),
            source: Some("command-line short form".into()),
            design: TrackDesign::new(&self.elements(), cant_base_m)?,
            irregularities,
            wavelengths_m: None,
            cant_base_given: false,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const FILE: &str = r#"
[track]
name = "reverse curves"
cant_base = "1500mm"

[[element]]
type = "straight"
length = "100m"

[[element]]
type = "transition"
length = "60m"

[[element]]
type = "curve"
radius = "300m"
direction = "right"
cant = "150mm"
gauge_widening = "10mm"
length = 200

[[element]]
type = "transition"
length = "60m"

[[element]]
type = "curve"
radius = "0.5km"
direction = "left"
cant = "100mm"
length = "150m"

[[element]]
type = "transition"
length = "50m"

[irregularities]
class = "fra5"
seed = 7
shortest_wavelength = "3m"
longest_wavelength = "70m"
vertical_profile = { spectrum = "fra6-vertical", seed = 42 }
"#;

    #[test]
    fn a_track_file_reads() {
        let t = Track::from_str(FILE, "t.toml", None, 1.5).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(t.design.length_m(), 620.0);
        let p = t.design.at(260.0);
        assert_eq!((p.curvature_1_m, p.cant_m, p.gauge_widening_m), (1.0 / 300.0, 0.15, 0.01));
        assert!(t.design.at(500.0).curvature_1_m < 0.0);
        let Irregularities::Synthesized { channels, .. } = &t.irregularities else { panic!("synthesized") };
        let seeds: Vec<(&str, u64)> = channels.iter().map(|c| (c.spectrum.name(), c.seed)).collect();
        assert_eq!(seeds, [("fra5-alignment", 7), ("fra5-gauge", 8), ("fra6-vertical", 42), ("fra5-cross-level", 10)]);
        assert_eq!(t.wavelengths_m, Some((3.0, 70.0)));
        let recs = t.irregularities.records(0.25, 700.0, t.wavelengths_m).expect("records");
        assert_eq!(recs.records.len(), 4);
        assert!(recs.period_m >= 700.0);
    }

    /// Errors point at the value in the file.
    #[test]
    fn bad_track_files_are_located() {
        let cases = [
            (FILE.replace("radius = \"300m\"", "radius = \"300kg\""), "dimension", 16),
            (FILE.replace("direction = \"right\"", "direction = \"up\""), "expected right or left", 17),
            (FILE.replace("type = \"straight\"", "type = \"spiral\""), "expected straight, transition or curve", 7),
            (FILE.replace("cant = \"150mm\"", "cant = \"2m\""), "cant base", 18),
            (FILE.replace("length = \"100m\"", "length = \"-1m\""), "expected > 0", 8),
            (FILE.replace("class = \"fra5\"", "class = \"fra9\""), "fra5", 38),
            (
                FILE.replace(
                    "length = \"60m\"\n\n[[element]]\ntype = \"curve\"\nradius = \"0.5km\"",
                    "length = \"60m\"\nradius = \"1m\"\n\n[[element]]\ntype = \"curve\"\nradius = \"0.5km\"",
                ),
                "belongs to a curve",
                25,
            ),
        ];
        for (text, needle, line) in cases {
            let e = Track::from_str(&text, "t.toml", None, 1.5).expect_err(needle);
            let msg = e.to_string();
            assert!(msg.contains(needle), "{needle}: {msg}");
            match e {
                TrackFileError::At(m) => assert_eq!(m.location().map(|l| l.line), Some(line), "{msg}"),
                other => panic!("not located: {other}"),
            }
        }
        let same_seed = FILE.replace("seed = 42", "seed = 8");
        let e = Track::from_str(&same_seed, "t.toml", None, 1.5).expect_err("seed");
        assert!(e.to_string().contains("same seed 8"), "{e}");
    }

    /// A record written out and read back is the same track: the samples
    /// bit for bit, and the harmonics (the FFT of one period) to round-off.
    #[test]
    fn measured_record_of_a_synthesized_track_is_that_track() {
        let t = Track::from_str(FILE, "t.toml", None, 1.5).expect("track");
        let recs = t.irregularities.records(0.25, 500.0, t.wavelengths_m).expect("records");
        let csv = recs.to_csv().expect("csv");
        let m = MeasuredRecord::from_csv_str(&csv, "rec.csv").expect("record");
        assert_eq!(m.channels.len(), 4);
        let back = m.records(0.25, 500.0, Some((3.0, 70.0))).expect("records");
        assert_eq!(back.period_m, recs.period_m);
        for ((c, a), (d, b)) in recs.records.iter().zip(&back.records) {
            assert_eq!(c, d);
            let scale = a.variance().sqrt();
            for x in [0.0, 3.3, 17.125, -40.0, 611.0] {
                assert!((a.value(x) - b.value(x)).abs() < 1e-12 * scale, "{c:?} at {x} m");
            }
        }
        // Per-rail columns combine into the four channels.
        let rails = "distance [m],left_lateral [mm],right_lateral [mm],left_vertical [m],right_vertical [m]\n0,1,3,0.001,0.002\n1,2,2,0,0\n";
        let m = MeasuredRecord::from_csv_str(rails, "r.csv").expect("rails");
        let get = |c: TrackChannel| m.channels.iter().find(|x| x.0 == c).map(|x| x.1[0]).expect("channel");
        assert!(
            (get(TrackChannel::Alignment) - 0.002).abs() < 1e-15 && (get(TrackChannel::Gauge) - 0.002).abs() < 1e-15
        );
        assert!(
            (get(TrackChannel::VerticalProfile) - 0.0015).abs() < 1e-15
                && (get(TrackChannel::CrossLevel) - 0.001).abs() < 1e-15
        );
        for (bad, needle) in [
            ("distance [m],alignment [m]\n0,1\n0,2\n", "strictly increasing"),
            ("alignment [m],distance [m]\n0,1\n1,2\n", "first column"),
            ("distance [m],alignment\n0,1\n1,2\n", "no unit"),
            ("distance [m],alignment [m]\n0,1\n1,x\n", "expected a number"),
            ("distance [m],alignment [m],left_lateral [m]\n0,1,1\n1,2,1\n", "not both"),
        ] {
            let e = MeasuredRecord::from_csv_str(bad, "b.csv").expect_err(needle).to_string();
            assert!(e.contains(needle) && e.contains("b.csv:"), "{needle}: {e}");
        }
    }
}
