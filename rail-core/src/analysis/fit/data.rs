//! The measured-data file of `rail fit` (docs/fit.md, "The data file"):
//! TOML, one table per measured quantity, every value with its
//! uncertainty and units checked like a model file's, errors at
//! `file:line:column`.
//!
//! ```toml
//! [data]
//! name = "coach 1234, stationary modal test"
//! source = "where the measurements come from"
//!
//! [[natural]]                      # a natural mode of (M, K_suspension)
//! frequency = "1.46 Hz"
//! sigma = "0.01 Hz"                # or "1 %" (relative)
//! shape = { "c.y" = 1.0, "c.roll" = -0.4 }   # optional, for MAC pairing
//!
//! [[damped]]                       # a damped mode at a speed
//! speed = "80 km/h"
//! frequency = "1.2 Hz"
//! sigma_frequency = "0.02 Hz"
//! damping_ratio = 0.12
//! sigma_damping = 0.01
//!
//! [[frf]]                          # a receptance over a band
//! output = "car_lateral"
//! input = "w1.u"
//! speed = "100 km/h"
//! points = [{ frequency = "1 Hz", magnitude = 0.93, sigma = "5 %", phase = "-20 deg", sigma_phase = "3 deg" }]
//!
//! [critical_speed]                 # the linear critical speed, its hunting frequency
//! speed = "150 km/h"
//! sigma = "3 km/h"
//! hunting_frequency = "2.1 Hz"
//! sigma_frequency = "0.05 Hz"
//! ```
//!
//! Quantities are numbers in SI units or strings with a unit (`"1.46 Hz"`,
//! `"80 km/h"`, `"-20 deg"`); a speed needs its unit (km/h and m/s differ
//! by 3.6). An uncertainty is one standard deviation, absolute (with the
//! quantity's unit) or relative to the measured value (`"2 %"`).

use crate::model::{Location, ModelError, Source};
use crate::units::{parse_quantity, parse_speed_range, Dimension};
use indexmap::IndexMap;
use serde::de::{self, Deserializer, Visitor};
use serde::Deserialize;
use std::fmt;
use std::ops::Range;
use toml::Spanned;

/// A number or a string with a unit, as written.
#[derive(Clone, Debug)]
enum Raw {
    Num(f64),
    Text(String),
}

impl<'de> Deserialize<'de> for Raw {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl Visitor<'_> for V {
            type Value = Raw;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a number in SI units or a string with a unit, e.g. \"1.46 Hz\"")
            }
            fn visit_i64<E>(self, v: i64) -> Result<Raw, E> {
                Ok(Raw::Num(v as f64))
            }
            fn visit_u64<E>(self, v: u64) -> Result<Raw, E> {
                Ok(Raw::Num(v as f64))
            }
            fn visit_f64<E>(self, v: f64) -> Result<Raw, E> {
                Ok(Raw::Num(v))
            }
            fn visit_str<E: de::Error>(self, v: &str) -> Result<Raw, E> {
                Ok(Raw::Text(v.to_string()))
            }
        }
        d.deserialize_any(V)
    }
}

type SRaw = Spanned<Raw>;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawFile {
    data: RawMeta,
    #[serde(default)]
    natural: Vec<Spanned<RawNatural>>,
    #[serde(default)]
    damped: Vec<Spanned<RawDamped>>,
    #[serde(default)]
    frf: Vec<Spanned<RawFrf>>,
    #[serde(default)]
    critical_speed: Option<Spanned<RawCritical>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawMeta {
    name: String,
    source: String,
    #[serde(default)]
    model: Option<String>,
    #[serde(default)]
    description: Option<String>,
}

type RawShape = IndexMap<Spanned<String>, Spanned<f64>>;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawNatural {
    #[serde(default)]
    label: Option<String>,
    frequency: SRaw,
    sigma: SRaw,
    #[serde(default)]
    shape: Option<RawShape>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawDamped {
    #[serde(default)]
    label: Option<String>,
    speed: SRaw,
    #[serde(default)]
    frequency: Option<SRaw>,
    #[serde(default)]
    sigma_frequency: Option<SRaw>,
    #[serde(default)]
    damping_ratio: Option<SRaw>,
    #[serde(default)]
    sigma_damping: Option<SRaw>,
    #[serde(default)]
    shape: Option<RawShape>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawFrf {
    #[serde(default)]
    label: Option<String>,
    output: Spanned<String>,
    input: Spanned<String>,
    speed: SRaw,
    points: Vec<Spanned<RawFrfPoint>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawFrfPoint {
    frequency: SRaw,
    magnitude: SRaw,
    sigma: SRaw,
    #[serde(default)]
    phase: Option<SRaw>,
    #[serde(default)]
    sigma_phase: Option<SRaw>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawCritical {
    #[serde(default)]
    label: Option<String>,
    #[serde(default)]
    speed: Option<SRaw>,
    #[serde(default)]
    sigma: Option<SRaw>,
    #[serde(default)]
    hunting_frequency: Option<SRaw>,
    #[serde(default)]
    sigma_frequency: Option<SRaw>,
    #[serde(default)]
    speeds: Option<Spanned<String>>,
}

/// A measured value and its standard deviation, in SI units.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Measurement {
    /// The measured value [SI].
    pub value: f64,
    /// One standard deviation [SI, > 0].
    pub sigma: f64,
}

/// One coordinate of a measured mode shape: where (a DOF `c.y`, a
/// declared output, or a point `c.y@x,y,z`) and the amplitude there.
#[derive(Clone, Debug, PartialEq)]
pub struct ShapeCoordinate {
    /// The coordinate as written (resolved by [`crate::output::Output::parse`]).
    pub name: String,
    /// The measured amplitude (any common scale; real: a normal mode).
    pub amplitude: f64,
    /// The key's place in the data file, for errors.
    pub span: Range<usize>,
}

/// One point of a measured receptance.
#[derive(Clone, Debug, PartialEq)]
pub struct FrfPoint {
    /// Frequency [Hz], > 0.
    pub frequency_hz: f64,
    /// `|H|` [output unit per m of input] with its standard deviation.
    pub magnitude: Measurement,
    /// The phase of H [rad] with its standard deviation, if measured.
    pub phase_rad: Option<Measurement>,
    /// The dimension of the magnitude, when written with a unit.
    pub magnitude_dimension: Option<Dimension>,
    /// The point's place in the data file.
    pub span: Range<usize>,
}

/// What was measured.
#[derive(Clone, Debug, PartialEq)]
pub enum Quantity {
    /// An undamped natural frequency of (M, K_suspension) [Hz], with an
    /// optional shape for MAC pairing.
    Natural {
        /// The frequency [Hz].
        frequency_hz: Measurement,
        /// Measured shape coordinates (empty: pairing by frequency alone).
        shape: Vec<ShapeCoordinate>,
    },
    /// A damped mode of A(v) at a speed: frequency [Hz] and/or damping ratio.
    Damped {
        /// Speed [m/s].
        speed_m_s: f64,
        /// The damped frequency `Im(lambda)/2 pi` [Hz], if measured.
        frequency_hz: Option<Measurement>,
        /// The damping ratio `-Re(lambda)/|lambda|` [-], if measured.
        damping_ratio: Option<Measurement>,
        /// Measured shape coordinates.
        shape: Vec<ShapeCoordinate>,
    },
    /// A receptance of `output` per unit of track input `input` at a speed.
    Frf {
        /// The output (a declared output, a DOF, a point).
        output: String,
        /// Its place in the data file.
        output_span: Range<usize>,
        /// The track input (`w1.u`, or the body `w1`).
        input: String,
        /// Its place in the data file.
        input_span: Range<usize>,
        /// Speed [m/s].
        speed_m_s: f64,
        /// The measured points.
        points: Vec<FrfPoint>,
    },
    /// The linear critical speed [m/s] and/or the hunting frequency [Hz].
    CriticalSpeed {
        /// The critical speed [m/s], if measured.
        speed_m_s: Option<Measurement>,
        /// The hunting frequency at the critical speed [Hz], if measured.
        hunting_frequency_hz: Option<Measurement>,
        /// The speed grid of the search [m/s] (default: docs/fit.md).
        grid_m_s: Option<Vec<f64>>,
    },
}

/// One measured item (one table of the data file).
#[derive(Clone, Debug, PartialEq)]
pub struct Measured {
    /// The `label` as written, if any.
    pub label: Option<String>,
    /// Where the table starts in the data file.
    pub location: Location,
    /// The table's place in the data file, for errors.
    pub span: Range<usize>,
    /// What was measured.
    pub quantity: Quantity,
}

impl Measured {
    /// The kind as in the data file: `natural`, `damped`, `frf`, `critical_speed`.
    pub fn kind(&self) -> &'static str {
        match self.quantity {
            Quantity::Natural { .. } => "natural",
            Quantity::Damped { .. } => "damped",
            Quantity::Frf { .. } => "frf",
            Quantity::CriticalSpeed { .. } => "critical_speed",
        }
    }
}

/// A parsed and checked measured-data file.
#[derive(Clone, Debug)]
pub struct MeasuredData {
    /// `[data] name`.
    pub name: String,
    /// `[data] source`: where the measurements come from.
    pub source: String,
    /// `[data] model`: the model the data are for, if stated.
    pub model: Option<String>,
    /// `[data] description`.
    pub description: Option<String>,
    /// The file name used in messages.
    pub file: String,
    /// The measured items in file order: natural, damped, frf, critical speed.
    pub items: Vec<Measured>,
    src: Source,
}

/// The most measured items (FRF points count one each) a file may hold.
pub const MAX_ITEMS: usize = 100_000;

impl MeasuredData {
    /// Reads and checks a data file from disk.
    pub fn from_path(path: &std::path::Path) -> Result<MeasuredData, ModelError> {
        let shown = path.display().to_string();
        let text = crate::files::read_text(path, &shown, "measured-data file", crate::files::MAX_MODEL_BYTES)
            .map_err(|e| ModelError::General(e.to_string()))?;
        MeasuredData::from_str(&text, &shown)
    }

    /// Parses and checks the text of a data file named `file` in messages.
    #[allow(clippy::should_implement_trait)]
    pub fn from_str(text: &str, file: &str) -> Result<MeasuredData, ModelError> {
        let src = Source::new(file, text);
        let raw: RawFile =
            toml::from_str(text).map_err(|e| src.error(e.span().unwrap_or(0..0), e.message().trim().to_string()))?;
        let mut items = Vec::new();
        let q = Q { src: &src };
        for n in &raw.natural {
            let r = n.get_ref();
            let frequency_hz = q.measurement(&r.frequency, &r.sigma, Dimension::FREQUENCY, "frequency", false)?;
            q.positive(&r.frequency, frequency_hz.value, "a natural frequency")?;
            items.push(Measured {
                label: r.label.clone(),
                location: src.location(n.span().start),
                span: n.span(),
                quantity: Quantity::Natural { frequency_hz, shape: q.shape(r.shape.as_ref())? },
            });
        }
        for d in &raw.damped {
            let r = d.get_ref();
            let speed_m_s = q.speed(&r.speed)?;
            let frequency_hz = q.optional_pair(
                &r.frequency,
                &r.sigma_frequency,
                Dimension::FREQUENCY,
                ("frequency", "sigma_frequency"),
                d.span(),
            )?;
            if let (Some(f), Some(at)) = (frequency_hz, &r.frequency) {
                q.positive(at, f.value, "a damped frequency")?;
            }
            let damping_ratio = q.optional_pair(
                &r.damping_ratio,
                &r.sigma_damping,
                Dimension::NONE,
                ("damping_ratio", "sigma_damping"),
                d.span(),
            )?;
            if frequency_hz.is_none() && damping_ratio.is_none() {
                return Err(src.error(
                    d.span(),
                    "a [[damped]] mode needs `frequency` (with `sigma_frequency`) or `damping_ratio` (with `sigma_damping`), or both",
                ));
            }
            items.push(Measured {
                label: r.label.clone(),
                location: src.location(d.span().start),
                span: d.span(),
                quantity: Quantity::Damped {
                    speed_m_s,
                    frequency_hz,
                    damping_ratio,
                    shape: q.shape(r.shape.as_ref())?,
                },
            });
        }
        for f in &raw.frf {
            let r = f.get_ref();
            let speed_m_s = q.speed(&r.speed)?;
            if r.points.is_empty() {
                return Err(src.error(f.span(), "an [[frf]] needs at least one point in `points`"));
            }
            let mut points = Vec::with_capacity(r.points.len());
            for p in &r.points {
                let pr = p.get_ref();
                let frequency_hz = q.value(&pr.frequency, Dimension::FREQUENCY, "frequency")?;
                q.positive(&pr.frequency, frequency_hz, "a receptance frequency")?;
                let (magnitude, magnitude_dimension) = q.magnitude(&pr.magnitude)?;
                q.positive(&pr.magnitude, magnitude, "a receptance magnitude")?;
                let sigma = q.sigma(&pr.sigma, magnitude, magnitude_dimension.unwrap_or(Dimension::NONE), true)?;
                let phase_rad = match (&pr.phase, &pr.sigma_phase) {
                    (Some(ph), Some(sp)) => Some(q.measurement(ph, sp, Dimension::NONE, "phase", false)?),
                    (None, None) => None,
                    (Some(ph), None) => return Err(src.error(ph.span(), "a `phase` needs its `sigma_phase`")),
                    (None, Some(sp)) => return Err(src.error(sp.span(), "`sigma_phase` without a `phase`")),
                };
                points.push(FrfPoint {
                    frequency_hz,
                    magnitude: Measurement { value: magnitude, sigma },
                    phase_rad,
                    magnitude_dimension,
                    span: p.span(),
                });
            }
            items.push(Measured {
                label: r.label.clone(),
                location: src.location(f.span().start),
                span: f.span(),
                quantity: Quantity::Frf {
                    output: r.output.get_ref().trim().to_string(),
                    output_span: r.output.span(),
                    input: r.input.get_ref().trim().to_string(),
                    input_span: r.input.span(),
                    speed_m_s,
                    points,
                },
            });
        }
        if let Some(c) = &raw.critical_speed {
            let r = c.get_ref();
            let speed_m_s = match (&r.speed, &r.sigma) {
                (Some(v), Some(s)) => {
                    let x = q.speed(v)?;
                    Some(Measurement { value: x, sigma: q.sigma(s, x, Dimension::SPEED, false)? })
                }
                (None, None) => None,
                (Some(v), None) => return Err(src.error(v.span(), "a critical `speed` needs its `sigma`")),
                (None, Some(s)) => return Err(src.error(s.span(), "`sigma` without a critical `speed`")),
            };
            let hunting_frequency_hz = q.optional_pair(
                &r.hunting_frequency,
                &r.sigma_frequency,
                Dimension::FREQUENCY,
                ("hunting_frequency", "sigma_frequency"),
                c.span(),
            )?;
            if speed_m_s.is_none() && hunting_frequency_hz.is_none() {
                return Err(src.error(
                    c.span(),
                    "[critical_speed] needs `speed` (with `sigma`) or `hunting_frequency` (with `sigma_frequency`), or both",
                ));
            }
            let grid_m_s = match &r.speeds {
                Some(s) => {
                    Some(parse_speed_range(s.get_ref()).map_err(|e| src.error(s.span(), format!("speeds: {e}")))?)
                }
                None => None,
            };
            items.push(Measured {
                label: r.label.clone(),
                location: src.location(c.span().start),
                span: c.span(),
                quantity: Quantity::CriticalSpeed { speed_m_s, hunting_frequency_hz, grid_m_s },
            });
        }
        if items.is_empty() {
            return Err(src.error(
                0..0,
                "the data file measures nothing: add [[natural]], [[damped]], [[frf]] or [critical_speed] tables (docs/fit.md)",
            ));
        }
        let count: usize =
            items.iter().map(|i| if let Quantity::Frf { points, .. } = &i.quantity { points.len() } else { 1 }).sum();
        if count > MAX_ITEMS {
            return Err(src.error(0..0, format!("the data file holds {count} measured values, more than {MAX_ITEMS}")));
        }
        Ok(MeasuredData {
            name: raw.data.name,
            source: raw.data.source,
            model: raw.data.model,
            description: raw.data.description,
            file: file.to_string(),
            items,
            src,
        })
    }

    /// An error at byte range `span` of the data file (`file:line:column`
    /// and the line with a caret).
    pub fn error(&self, span: Range<usize>, message: impl Into<String>) -> ModelError {
        self.src.error(span, message)
    }

    /// The number of measured values (residual rows before priors).
    pub fn values(&self) -> usize {
        self.items
            .iter()
            .map(|i| match &i.quantity {
                Quantity::Natural { .. } => 1,
                Quantity::Damped { frequency_hz, damping_ratio, .. } => {
                    usize::from(frequency_hz.is_some()) + usize::from(damping_ratio.is_some())
                }
                Quantity::Frf { points, .. } => points.iter().map(|p| 1 + usize::from(p.phase_rad.is_some())).sum(),
                Quantity::CriticalSpeed { speed_m_s, hunting_frequency_hz, .. } => {
                    usize::from(speed_m_s.is_some()) + usize::from(hunting_frequency_hz.is_some())
                }
            })
            .sum()
    }
}

/// The value readers, with the source for errors.
struct Q<'a> {
    src: &'a Source,
}

impl Q<'_> {
    /// A value of dimension `want` in SI: a bare number (SI), or a string
    /// with a unit of that dimension.
    fn value(&self, r: &SRaw, want: Dimension, what: &str) -> Result<f64, ModelError> {
        let err = |m: String| self.src.error(r.span(), m);
        let x = match r.get_ref() {
            Raw::Num(x) => *x,
            Raw::Text(t) => {
                let (x, u) = parse_quantity(t).map_err(|e| err(format!("{what}: {e}")))?;
                if let Some(u) = u {
                    if u.dimension != want {
                        return Err(err(format!(
                            "{what} '{t}' has dimension {} but a {what} needs {want}",
                            u.dimension
                        )));
                    }
                }
                x
            }
        };
        if !x.is_finite() {
            return Err(err(format!("{what} must be finite, got {x}")));
        }
        Ok(x)
    }

    /// A speed: a string with a unit of speed (a bare number is refused).
    fn speed(&self, r: &SRaw) -> Result<f64, ModelError> {
        let v = match r.get_ref() {
            Raw::Num(x) => {
                return Err(self.src.error(
                    r.span(),
                    format!("speed {x}: write the unit, e.g. \"{x} km/h\" or \"{x} m/s\" (they differ by 3.6)"),
                ))
            }
            Raw::Text(_) => self.value(r, Dimension::SPEED, "speed")?,
        };
        crate::model::Model::check_speed(v).map_err(|e| self.src.error(r.span(), e.message().to_string()))?;
        Ok(v)
    }

    /// A magnitude: a bare number (SI) or with a unit of any dimension
    /// (checked against the output when the model is known).
    fn magnitude(&self, r: &SRaw) -> Result<(f64, Option<Dimension>), ModelError> {
        let err = |m: String| self.src.error(r.span(), m);
        let (x, d) = match r.get_ref() {
            Raw::Num(x) => (*x, None),
            Raw::Text(t) => {
                let (x, u) = parse_quantity(t).map_err(|e| err(format!("magnitude: {e}")))?;
                (x, u.map(|u| u.dimension))
            }
        };
        if !x.is_finite() {
            return Err(err(format!("magnitude must be finite, got {x}")));
        }
        Ok((x, d))
    }

    /// A standard deviation: like the value (`want`), or `"N %"` of
    /// `value`; finite and > 0.
    fn sigma(&self, r: &SRaw, value: f64, want: Dimension, any_unit: bool) -> Result<f64, ModelError> {
        let err = |m: String| self.src.error(r.span(), m);
        let s = match r.get_ref() {
            Raw::Text(t) if t.trim().ends_with('%') => {
                let num = t.trim().trim_end_matches('%').trim();
                let pct: f64 = num.parse().map_err(|_| err(format!("'{t}' is not a percentage such as \"2 %\"")))?;
                if value == 0.0 {
                    return Err(err("a relative uncertainty needs a non-zero measured value".into()));
                }
                pct / 100.0 * value.abs()
            }
            _ if any_unit => self.magnitude(r)?.0,
            _ => self.value(r, want, "uncertainty")?,
        };
        if !(s.is_finite() && s > 0.0) {
            return Err(err(format!("an uncertainty (one standard deviation) must be finite and > 0, got {s}")));
        }
        Ok(s)
    }

    fn measurement(
        &self,
        v: &SRaw,
        s: &SRaw,
        want: Dimension,
        what: &str,
        any_unit: bool,
    ) -> Result<Measurement, ModelError> {
        let value = self.value(v, want, what)?;
        Ok(Measurement { value, sigma: self.sigma(s, value, want, any_unit)? })
    }

    /// A value and its sigma, both or neither.
    fn optional_pair(
        &self,
        v: &Option<SRaw>,
        s: &Option<SRaw>,
        want: Dimension,
        names: (&str, &str),
        table: Range<usize>,
    ) -> Result<Option<Measurement>, ModelError> {
        match (v, s) {
            (Some(v), Some(s)) => Ok(Some(self.measurement(v, s, want, names.0, false)?)),
            (None, None) => Ok(None),
            (Some(v), None) => Err(self.src.error(v.span(), format!("`{}` needs its `{}`", names.0, names.1))),
            (None, Some(s)) => {
                let _ = table;
                Err(self.src.error(s.span(), format!("`{}` without a `{}`", names.1, names.0)))
            }
        }
    }

    fn positive(&self, r: &SRaw, x: f64, what: &str) -> Result<(), ModelError> {
        if x > 0.0 {
            Ok(())
        } else {
            Err(self.src.error(r.span(), format!("{what} must be > 0, got {x}")))
        }
    }

    fn shape(&self, s: Option<&RawShape>) -> Result<Vec<ShapeCoordinate>, ModelError> {
        let Some(s) = s else { return Ok(Vec::new()) };
        let mut out = Vec::with_capacity(s.len());
        for (k, v) in s {
            let a = *v.get_ref();
            if !a.is_finite() {
                return Err(self.src.error(v.span(), format!("shape amplitude must be finite, got {a}")));
            }
            out.push(ShapeCoordinate { name: k.get_ref().trim().to_string(), amplitude: a, span: k.span() });
        }
        if !out.is_empty() && out.iter().all(|c| c.amplitude == 0.0) {
            let span = s.keys().next().map(|k| k.span()).unwrap_or(0..0);
            return Err(self.src.error(span, "a measured shape with every amplitude 0 cannot pair a mode"));
        }
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const OK: &str = r#"[data]
name = "t"
source = "synthetic"

[[natural]]
frequency = "1.5 Hz"
sigma = "2 %"
shape = { "c.y" = 1.0, "c.yaw" = -0.5 }

[[damped]]
speed = "36 km/h"
frequency = 2.0
sigma_frequency = "0.01 Hz"

[[frf]]
output = "c.y"
input = "w1.u"
speed = "10 m/s"
points = [{ frequency = "1 Hz", magnitude = "0.9 mm/mm", sigma = "5 %", phase = "-30 deg", sigma_phase = "2 deg" }]

[critical_speed]
speed = "150 km/h"
sigma = "1 m/s"
"#;

    #[test]
    fn parses_units_and_relative_sigmas() {
        let d = MeasuredData::from_str(OK, "d.toml").expect("parses");
        assert_eq!(d.items.len(), 4);
        assert_eq!(d.values(), 1 + 1 + 2 + 1);
        let Quantity::Natural { frequency_hz, shape } = &d.items[0].quantity else { panic!("natural") };
        assert_eq!(frequency_hz.value, 1.5);
        assert!((frequency_hz.sigma - 0.03).abs() < 1e-15);
        assert_eq!(shape.len(), 2);
        let Quantity::Damped { speed_m_s, .. } = &d.items[1].quantity else { panic!("damped") };
        assert!((speed_m_s - 10.0).abs() < 1e-12);
        let Quantity::Frf { points, .. } = &d.items[2].quantity else { panic!("frf") };
        let ph = points[0].phase_rad.expect("phase");
        assert!((ph.value + 30f64.to_radians()).abs() < 1e-15 && (ph.sigma - 2f64.to_radians()).abs() < 1e-15);
        assert!((points[0].magnitude.value - 0.9).abs() < 1e-15 && (points[0].magnitude.sigma - 0.045).abs() < 1e-15);
        let Quantity::CriticalSpeed { speed_m_s: Some(v), .. } = &d.items[3].quantity else { panic!("critical") };
        assert!((v.value - 150.0 / 3.6).abs() < 1e-12 && v.sigma == 1.0);
        assert_eq!(d.items[1].location.line, 10);
    }

    fn err(text: &str) -> String {
        MeasuredData::from_str(text, "d.toml").expect_err("refused").to_string()
    }

    #[test]
    fn errors_point_at_the_value() {
        let head = "[data]\nname = \"t\"\nsource = \"s\"\n";
        let e = err(&format!("{head}[[natural]]\nfrequency = \"1.5 m\"\nsigma = 0.1\n"));
        assert!(e.starts_with("d.toml:5:13") && e.contains("dimension m but a frequency needs 1/s"), "{e}");
        let e = err(&format!("{head}[[natural]]\nfrequency = 1.5\nsigma = -0.1\n"));
        assert!(e.starts_with("d.toml:6:9") && e.contains("finite and > 0"), "{e}");
        let e = err(&format!("{head}[[damped]]\nspeed = 30\nfrequency = 1\nsigma_frequency = 0.1\n"));
        assert!(e.starts_with("d.toml:5:9") && e.contains("write the unit"), "{e}");
        let e = err(&format!("{head}[[natural]]\nfrequency = 1.5\nsigma = 0.1\nsigmaa = 1\n"));
        assert!(e.starts_with("d.toml:7:1") && e.contains("unknown field"), "{e}");
        let e = err(&format!("{head}[[damped]]\nspeed = \"30 km/h\"\nfrequency = 1\n"));
        assert!(e.contains("d.toml:6:13") && e.contains("needs its `sigma_frequency`"), "{e}");
        let e = err(head);
        assert!(e.contains("measures nothing"), "{e}");
        let e = err(&format!("{head}[[natural]]\nfrequency = \"1.5 Hz\"\nsigma = \"x %\"\n"));
        assert!(e.contains("d.toml:6:9") && e.contains("percentage"), "{e}");
        let e = err(&format!("{head}[[natural]]\nfrequency = 0\nsigma = 1\n"));
        assert!(e.contains("must be > 0"), "{e}");
        let e = err("[data]\nname = \"t\"\n");
        assert!(e.contains("source"), "{e}");
    }
}
