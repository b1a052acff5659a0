//! The TOML schema of a model file: raw, spanned values as written, before
//! validation.

use indexmap::IndexMap;
use serde::de::{self, Deserializer, MapAccess, Visitor};
use serde::Deserialize;
use std::fmt;
use toml::Spanned;

/// A number or an expression string, as written in the file.
#[derive(Clone, Debug, PartialEq)]
pub(crate) enum ExprValue {
    Num(f64),
    Text(String),
}

impl<'de> Deserialize<'de> for ExprValue {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl Visitor<'_> for V {
            type Value = ExprValue;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a number or an expression string")
            }
            fn visit_i64<E>(self, v: i64) -> Result<ExprValue, E> {
                Ok(ExprValue::Num(v as f64))
            }
            fn visit_u64<E>(self, v: u64) -> Result<ExprValue, E> {
                Ok(ExprValue::Num(v as f64))
            }
            fn visit_f64<E>(self, v: f64) -> Result<ExprValue, E> {
                Ok(ExprValue::Num(v))
            }
            fn visit_str<E>(self, v: &str) -> Result<ExprValue, E> {
                Ok(ExprValue::Text(v.to_string()))
            }
        }
        d.deserialize_any(V)
    }
}

pub(crate) type SExpr = Spanned<ExprValue>;
pub(crate) type SName = Spanned<String>;

/// A parameter: `name = 1.0`, `name = "expr"`, or a table with `value` and
/// optional `unit`, `description`, `source`.
#[derive(Clone, Debug)]
pub(crate) struct RawParam {
    pub(crate) value: Option<SExpr>,
    pub(crate) unit: Option<Spanned<String>>,
    pub(crate) description: Option<String>,
    pub(crate) source: Option<String>,
}

impl<'de> Deserialize<'de> for RawParam {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = RawParam;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a number, an expression string, or a table with `value`")
            }
            fn visit_i64<E>(self, v: i64) -> Result<RawParam, E> {
                Ok(RawParam::short(ExprValue::Num(v as f64)))
            }
            fn visit_u64<E>(self, v: u64) -> Result<RawParam, E> {
                Ok(RawParam::short(ExprValue::Num(v as f64)))
            }
            fn visit_f64<E>(self, v: f64) -> Result<RawParam, E> {
                Ok(RawParam::short(ExprValue::Num(v)))
            }
            fn visit_str<E>(self, v: &str) -> Result<RawParam, E> {
                Ok(RawParam::short(ExprValue::Text(v.to_string())))
            }
            fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<RawParam, A::Error> {
                let mut p = RawParam { value: None, unit: None, description: None, source: None };
                while let Some(key) = map.next_key::<String>()? {
                    match key.as_str() {
                        "value" => p.value = Some(map.next_value()?),
                        "unit" => p.unit = Some(map.next_value()?),
                        "description" => p.description = Some(map.next_value()?),
                        "source" => p.source = Some(map.next_value()?),
                        other => {
                            return Err(unknown_key(
                                other,
                                "a parameter table",
                                &["value", "unit", "description", "source"],
                            ))
                        }
                    }
                }
                if p.value.is_none() {
                    return Err(de::Error::missing_field("value"));
                }
                Ok(p)
            }
        }
        d.deserialize_any(V)
    }
}

impl RawParam {
    fn short(v: ExprValue) -> RawParam {
        RawParam { value: Some(Spanned::new(0..0, v)), unit: None, description: None, source: None }
    }
}

#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawMeta {
    pub(crate) name: String,
    #[serde(default)]
    pub(crate) description: Option<String>,
    #[serde(default)]
    pub(crate) source: Option<String>,
    #[serde(default)]
    pub(crate) notes: Option<String>,
    #[serde(default)]
    pub(crate) reference: Option<RawReference>,
}

#[derive(Deserialize, Debug, Clone)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawReference {
    pub(crate) frequencies_hz: Vec<f64>,
    pub(crate) source: String,
}

/// Published natural frequencies to print beside the computed ones.
#[derive(Clone, Debug, PartialEq)]
pub struct Reference {
    /// The published frequencies [Hz].
    pub frequencies_hz: Vec<f64>,
    /// Where they are published.
    pub source: String,
}

/// A point [m]: `{ x = .., y = .., z = .. }` (any may be left out, 0) or
/// exactly three values `[x, y, z]`.
#[derive(Debug, Default)]
pub(crate) struct RawPoint {
    pub(crate) x: Option<SExpr>,
    pub(crate) y: Option<SExpr>,
    pub(crate) z: Option<SExpr>,
}

impl<'de> Deserialize<'de> for RawPoint {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = RawPoint;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str(
                    "a point: a table `{ x = .., y = .., z = .. }` or an array of exactly three values `[x, y, z]` (m)",
                )
            }
            fn visit_seq<A: de::SeqAccess<'de>>(self, mut seq: A) -> Result<RawPoint, A::Error> {
                let mut c: Vec<SExpr> = Vec::new();
                while let Some(v) = seq.next_element::<SExpr>()? {
                    c.push(v);
                    if c.len() > 3 {
                        return Err(de::Error::custom(
                            "a point has three coordinates [x, y, z]; this array has more than three",
                        ));
                    }
                }
                if c.len() != 3 {
                    return Err(de::Error::custom(format!(
                        "a point has three coordinates [x, y, z]; this array has {}",
                        c.len()
                    )));
                }
                let mut it = c.into_iter();
                Ok(RawPoint { x: it.next(), y: it.next(), z: it.next() })
            }
            fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<RawPoint, A::Error> {
                let mut p = RawPoint::default();
                while let Some(key) = map.next_key::<String>()? {
                    let slot = match key.as_str() {
                        "x" => &mut p.x,
                        "y" => &mut p.y,
                        "z" => &mut p.z,
                        other => return Err(unknown_key(other, "a point", &["x", "y", "z"])),
                    };
                    if slot.is_some() {
                        return Err(de::Error::custom(format!("the point gives `{key}` twice")));
                    }
                    *slot = Some(map.next_value()?);
                }
                Ok(p)
            }
        }
        d.deserialize_any(V)
    }
}

/// "unknown key `units` in a parameter table (did you mean `unit`?);
/// expected value, unit, ...": the message every hand-written table reader
/// gives for a key it does not know.
pub(crate) fn unknown_key<E: de::Error>(key: &str, table: &str, expected: &[&str]) -> E {
    let hint = match super::diagnostics::closest(key, expected) {
        Some(c) => format!(" (did you mean `{c}`?)"),
        None => String::new(),
    };
    E::custom(format!("unknown key `{key}` in {table}{hint}; expected {}", expected.join(", ")))
}

#[derive(Deserialize, Debug, Default)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawInertia {
    pub(crate) roll: Option<SExpr>,
    pub(crate) pitch: Option<SExpr>,
    pub(crate) yaw: Option<SExpr>,
}

#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawBody {
    pub(crate) name: SName,
    #[serde(default)]
    pub(crate) label: Option<String>,
    pub(crate) mass: SExpr,
    #[serde(default)]
    pub(crate) inertia: Option<RawInertia>,
    pub(crate) dofs: Spanned<Vec<SName>>,
    #[serde(default)]
    pub(crate) cg: Option<RawPoint>,
}

/// `mirror = "y"` or `mirror = ["x", "y"]`.
#[derive(Debug)]
pub(crate) enum OneOrMany {
    One(String),
    Many(Vec<String>),
}

impl<'de> Deserialize<'de> for OneOrMany {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = OneOrMany;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a mirror axis \"x\", \"y\" or \"z\", or a list of them such as [\"x\", \"y\"]")
            }
            fn visit_str<E: de::Error>(self, v: &str) -> Result<OneOrMany, E> {
                Ok(OneOrMany::One(v.to_string()))
            }
            fn visit_seq<A: de::SeqAccess<'de>>(self, mut seq: A) -> Result<OneOrMany, A::Error> {
                let mut v = Vec::new();
                while let Some(s) = seq.next_element::<String>()? {
                    v.push(s);
                }
                Ok(OneOrMany::Many(v))
            }
        }
        d.deserialize_any(V)
    }
}

#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawElement {
    #[serde(default)]
    pub(crate) name: Option<String>,
    pub(crate) bodies: Spanned<Vec<SName>>,
    #[serde(default)]
    pub(crate) at: Option<RawPoint>,
    pub(crate) direction: SName,
    #[serde(default)]
    pub(crate) k: Option<SExpr>,
    #[serde(default)]
    pub(crate) c: Option<SExpr>,
    #[serde(default)]
    pub(crate) count: Option<SExpr>,
    #[serde(default)]
    pub(crate) mirror: Option<Spanned<OneOrMany>>,
    #[serde(default)]
    pub(crate) source: Option<String>,
    #[serde(default)]
    pub(crate) note: Option<String>,
    /// A damper's series stiffness (Maxwell element, `build/elements.rs`).
    #[serde(default)]
    pub(crate) series_stiffness: Option<SExpr>,
    /// A tabulated force characteristic in place of `k` or `c`.
    #[serde(default)]
    pub(crate) characteristic: Option<Spanned<RawCharacteristic>>,
    /// A tabulated spring's deflection at the static position.
    #[serde(default)]
    pub(crate) static_deflection: Option<SExpr>,
}

/// A tabulated characteristic: force against deflection (`[[spring]]`),
/// velocity (`[[damper]]`) or penetration beyond the clearance
/// (`[[bump_stop]]`), with units and the interpolation (validated in
/// `build/elements.rs`).
#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawCharacteristic {
    #[serde(default)]
    pub(crate) deflection: Option<Spanned<Vec<Spanned<f64>>>>,
    #[serde(default)]
    pub(crate) velocity: Option<Spanned<Vec<Spanned<f64>>>>,
    #[serde(default)]
    pub(crate) penetration: Option<Spanned<Vec<Spanned<f64>>>>,
    pub(crate) force: Spanned<Vec<Spanned<f64>>>,
    #[serde(default)]
    pub(crate) deflection_unit: Option<Spanned<String>>,
    #[serde(default)]
    pub(crate) velocity_unit: Option<Spanned<String>>,
    #[serde(default)]
    pub(crate) penetration_unit: Option<Spanned<String>>,
    #[serde(default)]
    pub(crate) force_unit: Option<Spanned<String>>,
    #[serde(default)]
    pub(crate) interpolation: Option<SName>,
    #[serde(default)]
    pub(crate) extrapolation: Option<SName>,
    /// Free text for the reader; not used.
    #[serde(default)]
    #[allow(dead_code)]
    pub(crate) source: Option<String>,
}

/// `[[bump_stop]]`: a clearance, then a linear or tabulated stiffness.
#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawBumpStop {
    #[serde(default)]
    pub(crate) name: Option<String>,
    pub(crate) bodies: Spanned<Vec<SName>>,
    #[serde(default)]
    pub(crate) at: Option<RawPoint>,
    pub(crate) direction: SName,
    pub(crate) clearance: SExpr,
    #[serde(default)]
    pub(crate) k: Option<SExpr>,
    #[serde(default)]
    pub(crate) characteristic: Option<Spanned<RawCharacteristic>>,
    #[serde(default)]
    pub(crate) sides: Option<SName>,
    #[serde(default)]
    pub(crate) count: Option<SExpr>,
    #[serde(default)]
    pub(crate) mirror: Option<Spanned<OneOrMany>>,
    #[serde(default)]
    pub(crate) source: Option<String>,
    /// Free text for the reader; not used.
    #[serde(default)]
    #[allow(dead_code)]
    pub(crate) note: Option<String>,
}

/// `[[friction]]`: regularised Coulomb friction.
#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawFriction {
    #[serde(default)]
    pub(crate) name: Option<String>,
    pub(crate) bodies: Spanned<Vec<SName>>,
    #[serde(default)]
    pub(crate) at: Option<RawPoint>,
    pub(crate) direction: SName,
    pub(crate) mu: SExpr,
    pub(crate) normal_load: SExpr,
    #[serde(default)]
    pub(crate) normal_load_from: Option<SName>,
    #[serde(default)]
    pub(crate) normal_load_factor: Option<SExpr>,
    #[serde(default)]
    pub(crate) velocity_scale: Option<SExpr>,
    #[serde(default)]
    pub(crate) count: Option<SExpr>,
    #[serde(default)]
    pub(crate) mirror: Option<Spanned<OneOrMany>>,
    #[serde(default)]
    pub(crate) source: Option<String>,
    /// Free text for the reader; not used.
    #[serde(default)]
    #[allow(dead_code)]
    pub(crate) note: Option<String>,
}

/// `[[air_spring]]`: the three-parameter vertical model and the lateral
/// shear stiffness (`build/elements.rs`).
#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawAirSpring {
    #[serde(default)]
    pub(crate) name: Option<String>,
    pub(crate) bodies: Spanned<Vec<SName>>,
    #[serde(default)]
    pub(crate) at: Option<RawPoint>,
    #[serde(default)]
    pub(crate) k1: Option<SExpr>,
    #[serde(default)]
    pub(crate) k2: Option<SExpr>,
    #[serde(default)]
    pub(crate) c: Option<SExpr>,
    #[serde(default)]
    pub(crate) area: Option<SExpr>,
    #[serde(default)]
    pub(crate) pressure: Option<SExpr>,
    #[serde(default)]
    pub(crate) bag_volume: Option<SExpr>,
    #[serde(default)]
    pub(crate) reservoir_volume: Option<SExpr>,
    #[serde(default)]
    pub(crate) polytropic_index: Option<SExpr>,
    #[serde(default)]
    pub(crate) area_gradient: Option<SExpr>,
    #[serde(default)]
    pub(crate) orifice_resistance: Option<SExpr>,
    #[serde(default)]
    pub(crate) atmospheric_pressure: Option<SExpr>,
    pub(crate) lateral_stiffness: SExpr,
    #[serde(default)]
    pub(crate) lateral_damping: Option<SExpr>,
    #[serde(default)]
    pub(crate) count: Option<SExpr>,
    #[serde(default)]
    pub(crate) mirror: Option<Spanned<OneOrMany>>,
    #[serde(default)]
    pub(crate) source: Option<String>,
    /// Free text for the reader; not used.
    #[serde(default)]
    #[allow(dead_code)]
    pub(crate) note: Option<String>,
}

#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawContact {
    #[serde(default)]
    pub(crate) name: Option<String>,
    pub(crate) bodies: Spanned<Vec<SName>>,
    pub(crate) forces: IndexMap<SName, SExpr>,
    #[serde(default)]
    pub(crate) source: Option<String>,
    /// Free text for the reader; not used.
    #[serde(default)]
    #[allow(dead_code)]
    pub(crate) note: Option<String>,
}

/// `[[wheelset]]`: the built-in linear wheel-rail contact element
/// (expanded by `build/wheelset.rs`; keys in docs/model-format.md).
#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawWheelset {
    #[serde(default)]
    pub(crate) name: Option<String>,
    pub(crate) bodies: Spanned<Vec<SName>>,
    pub(crate) lambda_e: SExpr,
    pub(crate) l_0: SExpr,
    pub(crate) r0: SExpr,
    #[serde(default)]
    pub(crate) axle_load: Option<SExpr>,
    #[serde(default)]
    pub(crate) normal_load: Option<SExpr>,
    #[serde(default)]
    pub(crate) f11: Option<SExpr>,
    #[serde(default)]
    pub(crate) f22: Option<SExpr>,
    #[serde(default)]
    pub(crate) f23: Option<SExpr>,
    #[serde(default)]
    pub(crate) f33: Option<SExpr>,
    #[serde(default)]
    pub(crate) hertz: Option<Spanned<RawHertz>>,
    #[serde(default)]
    pub(crate) sigma: Option<SExpr>,
    #[serde(default)]
    pub(crate) epsilon: Option<SExpr>,
    #[serde(default)]
    pub(crate) delta_0: Option<SExpr>,
    #[serde(default)]
    pub(crate) gravitational_lateral: Option<bool>,
    #[serde(default)]
    pub(crate) gravitational_yaw: Option<bool>,
    /// Vertical contact stiffness per wheel [N/m], for bodies with z or roll.
    #[serde(default)]
    pub(crate) vertical_stiffness: Option<SExpr>,
    /// Vertical contact damping per wheel [N s/m].
    #[serde(default)]
    pub(crate) vertical_damping: Option<SExpr>,
    /// The flange (clearance, angle, stiffness) for curving and the
    /// nonlinear analyses.
    #[serde(default)]
    pub(crate) flange: Option<Spanned<RawFlange>>,
    /// Wheel and rail profiles for the analyses that take the contact from
    /// the geometry (curving, the whole-track run).
    #[serde(default)]
    pub(crate) profiles: Option<Spanned<RawProfiles>>,
    #[serde(default)]
    pub(crate) source: Option<String>,
    /// Free text for the reader; not used.
    #[serde(default)]
    #[allow(dead_code)]
    pub(crate) note: Option<String>,
}

/// `profiles = { wheel, rail, ... }` of a `[[wheelset]]`: the profile pair
/// and its placement, with the keys and defaults of `rail contact`.
#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawProfiles {
    pub(crate) wheel: SName,
    pub(crate) rail: SName,
    #[serde(default)]
    pub(crate) left_wheel: Option<SName>,
    #[serde(default)]
    pub(crate) right_wheel: Option<SName>,
    #[serde(default)]
    pub(crate) left_rail: Option<SName>,
    #[serde(default)]
    pub(crate) right_rail: Option<SName>,
    #[serde(default)]
    pub(crate) gauge: Option<SName>,
    #[serde(default)]
    pub(crate) gauge_height: Option<SName>,
    #[serde(default)]
    pub(crate) inclination: Option<SName>,
    #[serde(default)]
    pub(crate) back_to_back: Option<SName>,
    #[serde(default)]
    pub(crate) flange_back: Option<SName>,
    #[serde(default)]
    pub(crate) radius: Option<SName>,
    #[serde(default)]
    pub(crate) left_radius: Option<SName>,
    #[serde(default)]
    pub(crate) right_radius: Option<SName>,
    #[serde(default)]
    pub(crate) creep: Option<SName>,
    /// The profile files' z is up (e.g. the EN 15302 reference profiles):
    /// flip it to this code's z down.
    #[serde(default)]
    pub(crate) mirror_z: Option<bool>,
}

/// `flange = { clearance, angle, stiffness }` of a `[[wheelset]]`.
#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawFlange {
    pub(crate) clearance: SExpr,
    pub(crate) angle: SExpr,
    pub(crate) stiffness: SExpr,
}

/// `hertz = { R_w, R_r, E, nu }` of a `[[wheelset]]`: the inputs of
/// `kalker_f11/f22/f23` besides the normal load and the rolling radius.
#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
#[allow(non_snake_case)]
pub(crate) struct RawHertz {
    pub(crate) R_w: SExpr,
    pub(crate) R_r: SExpr,
    pub(crate) E: SExpr,
    pub(crate) nu: SExpr,
}

/// `[[vehicle]]`: another model file (or a built-in model) included as one
/// vehicle of a train, its names prefixed and its x positions shifted.
#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawVehicle {
    /// Path relative to this file, or a built-in model's name.
    pub(crate) model: SName,
    /// Prepended to every parameter, body and input name of the vehicle.
    pub(crate) prefix: SName,
    /// Shift of the vehicle's frame along x [m] (an expression in this file's parameters).
    #[serde(default)]
    pub(crate) x: Option<SExpr>,
    /// Free text for the reader; not used.
    #[serde(default)]
    #[allow(dead_code)]
    pub(crate) source: Option<String>,
}

#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawModel {
    pub(crate) model: RawMeta,
    #[serde(default)]
    pub(crate) parameters: IndexMap<SName, Spanned<RawParam>>,
    #[serde(default, rename = "body")]
    pub(crate) bodies: Vec<RawBody>,
    #[serde(default)]
    pub(crate) dof_order: Option<Spanned<Vec<SName>>>,
    #[serde(default, rename = "spring")]
    pub(crate) springs: Vec<RawElement>,
    #[serde(default, rename = "damper")]
    pub(crate) dampers: Vec<RawElement>,
    #[serde(default, rename = "contact")]
    pub(crate) contacts: Vec<RawContact>,
    #[serde(default, rename = "wheelset")]
    pub(crate) wheelsets: Vec<RawWheelset>,
    #[serde(default, rename = "output")]
    pub(crate) outputs: Vec<RawOutput>,
    #[serde(default, rename = "vehicle")]
    pub(crate) vehicles: Vec<RawVehicle>,
    #[serde(default, rename = "bump_stop")]
    pub(crate) bump_stops: Vec<RawBumpStop>,
    #[serde(default, rename = "friction")]
    pub(crate) frictions: Vec<RawFriction>,
    #[serde(default, rename = "air_spring")]
    pub(crate) air_springs: Vec<RawAirSpring>,
}

/// An `[[output]]` table (validated in `output.rs`).
#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawOutput {
    pub(crate) name: SName,
    #[serde(default)]
    pub(crate) description: Option<String>,
    pub(crate) body: SName,
    pub(crate) direction: SName,
    #[serde(default)]
    pub(crate) at: Option<Spanned<RawPoint>>,
    #[serde(default)]
    pub(crate) relative_to: Option<SName>,
    #[serde(default)]
    pub(crate) default: Option<Spanned<bool>>,
}

/// The plain keys a model file may have outside any table header.
const TOP_LEVEL_KEYS: [&str; 1] = ["dof_order"];

/// Rewrites serde's "unknown field `x`, expected one of `a`, `b`" (from the
/// derived table readers) in the words of a model file, with "did you
/// mean" and, for a top-level key written under a table header, where it
/// belongs.
pub(crate) fn explain(message: &str) -> String {
    let Some(rest) = message.strip_prefix("unknown field `") else { return message.to_string() };
    let Some((key, tail)) = rest.split_once('`') else { return message.to_string() };
    let expected: Vec<&str> = tail.split('`').skip(1).step_by(2).collect();
    if TOP_LEVEL_KEYS.contains(&key) {
        return format!(
            "`{key}` is a top-level key but is written under a table header here, so TOML puts it in that table: move it above the first [table] header"
        );
    }
    let hint =
        super::diagnostics::closest(key, &expected).map(|c| format!(" (did you mean `{c}`?)")).unwrap_or_default();
    if expected.is_empty() {
        format!("unknown key `{key}`{hint}")
    } else {
        format!("unknown key `{key}`{hint}; this table takes {}", expected.join(", "))
    }
}
