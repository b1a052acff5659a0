//! Declared outputs (`[[output]]`): named response quantities of a model,
//! validated once here so that every command resolves the same name to the
//! same quantity (docs/model-format.md, "Outputs").
//!
//! An output is the motion of one body along one direction: for a
//! translation (x, y, z) the displacement [m] of a point of the body
//! (its cg unless `at` is given), for a rotation (roll, pitch, yaw) the
//! body's angle [rad]. `relative_to` subtracts the same motion of another
//! body at the same point (a suspension stroke) or, with `"track"`, the
//! lateral track irregularity `u` the body sees (the wheelset's
//! displacement relative to the rails, `w1.y - u`).

use super::build::{Builder, Scope};
use super::ir::{Body, DofKind, Input, TrackChannel};
use super::schema::RawOutput;
use super::ModelError;
use crate::symbolic::Expr;
use indexmap::IndexMap;

/// What a declared output is measured against.
#[derive(Clone, Debug, PartialEq)]
pub enum Relative {
    /// The absolute motion (the vehicle frame, fixed to the track centre line).
    Absolute,
    /// Minus the same motion of this body (index in `Model::bodies`) at the same point.
    Body(usize),
    /// Minus the track irregularity `u` of this input (index in `Model::inputs`) [m].
    Track(usize),
}

/// A validated `[[output]]` table.
#[derive(Clone, Debug, PartialEq)]
pub struct DeclaredOutput {
    /// The name commands take (`--output NAME`): letters, digits and '_'.
    pub name: String,
    /// The `description` as written, if any.
    pub description: Option<String>,
    /// Index of the body in `Model::bodies`.
    pub body: usize,
    /// The direction: a translation (displacement of a point, m) or a rotation (angle, rad).
    pub direction: DofKind,
    /// The point [m, vehicle frame] for a translation; `None` entries are
    /// the body's cg coordinate (all `None`: the cg).
    pub at: [Option<Expr>; 3],
    /// What the motion is measured against.
    pub relative: Relative,
    /// Whether the table says `default = true`.
    pub explicit_default: bool,
    /// Where the `[[output]]` table's `name` is in the model file.
    pub location: super::Location,
}

/// Validates the `[[output]]` tables: unique identifier names, a known body
/// that has a DOF moving the output, `at` only for translations,
/// `relative_to` a different body or `"track"` (lateral, on a body with a
/// track input), and at most one `default = true`. Errors point at the key.
pub(crate) fn build(
    b: &Builder,
    raw: &[RawOutput],
    params: &IndexMap<String, usize>,
    bindex: &IndexMap<String, usize>,
    bodies: &[Body],
    inputs: &[Input],
) -> Result<Vec<DeclaredOutput>, ModelError> {
    let src = b.src;
    let mut out: Vec<DeclaredOutput> = Vec::new();
    let mut default_at: Option<String> = None;
    let body_names = || bodies.iter().map(|b| b.name.as_str()).collect::<Vec<_>>();
    for r in raw {
        let name = r.name.get_ref().clone();
        if !name.chars().next().is_some_and(|c| c.is_ascii_alphabetic())
            || !name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_')
        {
            return Err(src.error(
                r.name.span(),
                format!(
                    "output name '{name}' must start with a letter and hold only letters, digits and '_' (it must not look like a BODY.DOF spec)"
                ),
            ));
        }
        if out.iter().any(|o| o.name == name) {
            return Err(src.error(r.name.span(), format!("duplicate output name '{name}'")));
        }
        let bname = r.body.get_ref();
        let Some(&bi) = bindex.get(bname.as_str()) else {
            let names = body_names();
            return Err(src.error(
                r.body.span(),
                format!(
                    "output '{name}': unknown body '{bname}'; bodies are: {}{}",
                    names.join(", "),
                    super::did_you_mean(bname, &names)
                ),
            ));
        };
        let body = &bodies[bi];
        let dir = r.direction.get_ref();
        let Some(direction) = DofKind::from_key(dir) else {
            return Err(src.error(
                r.direction.span(),
                format!("output '{name}': unknown direction '{dir}': expected one of x, y, z, roll, pitch, yaw"),
            ));
        };
        let mut at: [Option<Expr>; 3] = [None, None, None];
        if let Some(p) = &r.at {
            if direction.is_rotation() {
                return Err(src.error(
                    p.span(),
                    format!(
                        "output '{name}': `at` gives a point, but a {} output is the body's angle, the same at every point",
                        direction.key()
                    ),
                ));
            }
            for (i, c) in [&p.get_ref().x, &p.get_ref().y, &p.get_ref().z].into_iter().enumerate() {
                if let Some(c) = c {
                    at[i] = Some(b.expr(c, Scope::Params(params), &format!("the point of output '{name}'"))?);
                }
            }
        }
        let moves = |bd: &Body| -> bool {
            if direction.is_rotation() || r.at.is_none() {
                bd.dofs.contains(&direction)
            } else {
                // A point off the cg also moves along an axis through the
                // rotations about the two other axes.
                bd.dofs.iter().any(|d| *d == direction || (d.is_rotation() && d.axis() != direction.axis()))
            }
        };
        if !moves(body) {
            let dofs: Vec<&str> = body.dofs.iter().map(|d| d.key()).collect();
            return Err(src.error(
                r.direction.span(),
                format!(
                    "output '{name}': body '{bname}' has no DOF that moves it along {dir} (its DOFs: {})",
                    dofs.join(", ")
                ),
            ));
        }
        let relative = match &r.relative_to {
            None => Relative::Absolute,
            Some(rel) if rel.get_ref() == "track" => {
                // y: minus the alignment u the body sees; z: minus its
                // vertical profile u_z.
                let channel = match direction {
                    DofKind::Y => TrackChannel::Alignment,
                    DofKind::Z => TrackChannel::VerticalProfile,
                    _ => {
                        return Err(src.error(
                            rel.span(),
                            format!(
                                "output '{name}': relative_to = \"track\" subtracts the lateral irregularity u (direction y) or the vertical profile u_z (direction z), not a {dir} motion"
                            ),
                        ))
                    }
                };
                let Some(ii) = inputs.iter().position(|i| i.body == bi && i.channel == channel) else {
                    return Err(src.error(
                        rel.span(),
                        format!(
                            "output '{name}': body '{bname}' sees no track input {} (no contact term of it uses {})",
                            channel.symbol(),
                            channel.symbol()
                        ),
                    ));
                };
                Relative::Track(ii)
            }
            Some(rel) => {
                let rn = rel.get_ref();
                let Some(&oi) = bindex.get(rn.as_str()) else {
                    let mut names = body_names();
                    names.push("track");
                    return Err(src.error(
                        rel.span(),
                        format!(
                            "output '{name}': relative_to '{rn}' is neither a body nor \"track\"; expected one of {}{}",
                            names.join(", "),
                            super::did_you_mean(rn, &names)
                        ),
                    ));
                };
                if oi == bi {
                    return Err(src.error(
                        rel.span(),
                        format!(
                            "output '{name}': relative_to names the output's own body '{rn}': the motion would be 0"
                        ),
                    ));
                }
                if !moves(&bodies[oi]) {
                    return Err(src.error(
                        rel.span(),
                        format!(
                            "output '{name}': body '{rn}' has no DOF that moves it along {dir}, so relative_to would subtract nothing"
                        ),
                    ));
                }
                Relative::Body(oi)
            }
        };
        let explicit_default = r.default.as_ref().is_some_and(|d| *d.get_ref());
        if explicit_default {
            if let (Some(first), Some(d)) = (&default_at, &r.default) {
                return Err(src.error(
                    d.span(),
                    format!("output '{name}': a second `default = true` (output '{first}' is already the default)"),
                ));
            }
            default_at = Some(name.clone());
        }
        out.push(DeclaredOutput {
            name,
            description: r.description.clone(),
            body: bi,
            direction,
            at,
            relative,
            explicit_default,
            location: src.location(r.name.span().start),
        });
    }
    Ok(out)
}

/// The default among `outputs`: the one with `default = true`, else the
/// first declared; `None` when the model declares none.
pub fn default_output(outputs: &[DeclaredOutput]) -> Option<&DeclaredOutput> {
    outputs.iter().find(|o| o.explicit_default).or(outputs.first())
}

#[cfg(test)]
mod tests {
    use crate::model::{DofKind, Model, ModelError, Relative};

    const BASE: &str = r#"
[model]
name = "two"

[parameters]
m = { value = 1000, source = "test" }
J = { value = 800, source = "test" }
k = { value = 1e6, source = "test" }
a = { value = 2.5, source = "test" }

[[body]]
name = "c"
mass = "m"
inertia = { yaw = "J" }
dofs = ["y", "yaw"]

[[body]]
name = "w"
mass = "m"
dofs = ["y"]

[[spring]]
bodies = ["c", "w"]
direction = "y"
at = { x = 0 }
k = "k"

[[contact]]
bodies = ["w"]
[contact.forces]
y = "-k*(y - u)"
"#;

    fn with(outputs: &str) -> Result<Model, ModelError> {
        Model::from_str(&format!("{BASE}\n{outputs}"), "out.toml")
    }

    /// The line and column of `needle`'s first character in the text of `with(outputs)`.
    fn place(outputs: &str, needle: &str) -> (usize, usize) {
        let text = format!("{BASE}\n{outputs}");
        // Searched in the output tables only (BASE holds `"yaw"` too).
        let at = BASE.len() + 1 + outputs.find(needle).expect("needle");
        let line = text[..at].matches('\n').count() + 1;
        let col = at - text[..at].rfind('\n').map_or(0, |i| i + 1) + 1;
        (line, col)
    }

    fn err_at(outputs: &str, needle: &str, message: &str) {
        let e = with(outputs).expect_err("must fail");
        let loc = e.location().unwrap_or_else(|| panic!("no location: {e}"));
        assert_eq!((loc.line, loc.column), place(outputs, needle), "{e}");
        assert!(e.message().contains(message), "{e}");
        assert!(e.to_string().starts_with("out.toml:"), "{e}");
    }

    #[test]
    fn outputs_parse_and_the_default_is_chosen() {
        let m = with(
            r#"
[[output]]
name = "car_front"
body = "c"
direction = "y"
at = { x = "a" }

[[output]]
name = "stroke"
body = "c"
relative_to = "w"
direction = "y"
default = true

[[output]]
name = "w_track"
body = "w"
relative_to = "track"
direction = "y"

[[output]]
name = "car_yaw"
body = "c"
direction = "yaw"
"#,
        )
        .expect("valid");
        assert_eq!(m.outputs.len(), 4);
        assert_eq!(m.default_output().map(|o| o.name.as_str()), Some("stroke"));
        assert_eq!(m.output("stroke").map(|o| o.relative.clone()), Some(Relative::Body(1)));
        assert_eq!(m.output("w_track").map(|o| o.relative.clone()), Some(Relative::Track(0)));
        assert_eq!(m.output("car_yaw").map(|o| o.direction), Some(DofKind::Yaw));
        assert!(m.output("car_front").is_some_and(|o| o.at[0].is_some() && o.at[2].is_none()));
        // Without `default = true` the first declared is the default; none declared: none.
        let first = with("[[output]]\nname = \"a1\"\nbody = \"w\"\ndirection = \"y\"\n").expect("valid");
        assert_eq!(first.default_output().map(|o| o.name.as_str()), Some("a1"));
        assert!(with("").expect("valid").default_output().is_none());
    }

    #[test]
    fn bad_output_tables_are_located() {
        let unknown = "[[output]]\nname = \"x1\"\nbody = \"car\"\ndirection = \"y\"\n";
        err_at(unknown, "\"car\"", "unknown body 'car'");
        let lacks = "[[output]]\nname = \"x1\"\nbody = \"w\"\ndirection = \"yaw\"\n";
        err_at(lacks, "\"yaw\"", "no DOF that moves it along yaw");
        let two = "[[output]]\nname = \"o1\"\nbody = \"w\"\ndirection = \"y\"\ndefault = true\n\n[[output]]\nname = \"o2\"\nbody = \"c\"\ndirection = \"y\"\ndefault = true\n";
        let e = with(two).expect_err("two defaults");
        assert!(e.message().contains("a second `default = true`") && e.message().contains("'o1'"), "{e}");
        assert_eq!(e.location().map(|l| l.line), Some(place(two, "name = \"o2\"").0 + 3), "{e}");
        let dup = "[[output]]\nname = \"o1\"\nbody = \"w\"\ndirection = \"y\"\n\n[[output]]\nname = \"o1\"\nbody = \"c\"\ndirection = \"y\"\n";
        let e = with(dup).expect_err("duplicate");
        assert!(e.message().contains("duplicate output name 'o1'"), "{e}");
        let dotted = "[[output]]\nname = \"c.y\"\nbody = \"c\"\ndirection = \"y\"\n";
        err_at(dotted, "\"c.y\"", "must start with a letter");
        let track = "[[output]]\nname = \"t\"\nbody = \"c\"\nrelative_to = \"track\"\ndirection = \"y\"\n";
        err_at(track, "\"track\"", "sees no track input");
        let track_yaw = "[[output]]\nname = \"t\"\nbody = \"c\"\nrelative_to = \"track\"\ndirection = \"yaw\"\n";
        err_at(track_yaw, "\"track\"", "(direction y) or the vertical profile u_z (direction z), not a yaw motion");
        let at_rot = "[[output]]\nname = \"t\"\nbody = \"c\"\ndirection = \"yaw\"\nat = { x = 1 }\n";
        err_at(at_rot, "{ x = 1 }", "`at` gives a point");
        let own = "[[output]]\nname = \"t\"\nbody = \"c\"\nrelative_to = \"c\"\ndirection = \"y\"\n";
        err_at(own, "\"c\"\ndirection", "the output's own body");
        let rel = "[[output]]\nname = \"t\"\nbody = \"c\"\nrelative_to = \"ww\"\ndirection = \"y\"\n";
        err_at(rel, "\"ww\"", "did you mean 'w'");
        let param = "[[output]]\nname = \"t\"\nbody = \"c\"\ndirection = \"y\"\nat = { x = \"b\" }\n";
        err_at(param, "b\" }", "unknown parameter 'b'");
        let key = "[[output]]\nname = \"t\"\nbody = \"c\"\ndirection = \"y\"\nrelative = \"w\"\n";
        let e = with(key).expect_err("unknown key");
        assert!(e.message().contains("relative") && e.location().is_some(), "{e}");
    }
}
