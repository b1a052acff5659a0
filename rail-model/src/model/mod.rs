//! The model language: TOML schema, validated intermediate representation
//! (IR) and parameter evaluation.
//!
//! Conventions (see `docs/model-format.md`): SI units; a right-handed vehicle
//! frame with x forward (direction of travel), y to the right, z down. Roll
//! is positive about +x (right side goes down), pitch about +y (nose goes
//! up), yaw about +z (nose turns to the right). Positions are in that frame,
//! at rest, with the origin anywhere the file chooses (the coach files put it
//! at the car centre, on the secondary spring plane).
//!
//! The IR is the single source of truth for a model's meaning: the runtime
//! assembly ([`crate::assemble`]) and the compile-time generator both start
//! from [`Model`].

mod build;
pub mod characteristic;
mod diagnostics;
mod dims;
pub mod elements;
mod ir;
mod output;
mod schema;
mod set;
mod train;
mod unit_values;

pub use diagnostics::{closest, did_you_mean, Location, ModelError, Source};
pub use ir::*;
pub use output::{DeclaredOutput, Relative};
pub use schema::Reference;

#[cfg(test)]
mod tests {
    use super::*;

    const MINI: &str = r#"
[model]
name = "mini"

[parameters]
m = { value = 1000, unit = "kg", source = "test" }
k = { value = "2*k0", unit = "N/m", source = "test" }
k0 = { value = 5e5, source = "test" }
J = { value = 800, source = "test" }

[[body]]
name = "w"
mass = "m"
inertia = { yaw = "J" }
dofs = ["y", "yaw"]

[[spring]]
bodies = ["w", "ground"]
direction = "y"
at = { x = 0.5 }
k = "k"
"#;

    #[test]
    fn parses_a_minimal_model() {
        let m = Model::from_str(MINI, "mini.toml").expect("valid");
        assert_eq!(m.dof_names(), vec!["w.y", "w.yaw"]);
        let v = m.parameter_values(&[]).expect("values");
        assert_eq!(v[m.parameter_index("k").expect("k")], 1e6);
        let v2 = m.parameter_values(&[("k0".into(), 1.0)]).expect("values");
        assert_eq!(v2[m.parameter_index("k").expect("k")], 2.0);
    }

    fn err(src: &str) -> ModelError {
        Model::from_str(src, "bad.toml").expect_err("must fail")
    }

    #[test]
    fn unknown_parameter_points_at_the_name() {
        let e = err(&MINI.replace("\"2*k0\"", "\"2*kk0\""));
        let loc = e.location().expect("location");
        assert_eq!((loc.line, loc.column), (7, 18), "{e}");
        assert!(e.message().contains("unknown parameter 'kk0'") && e.message().contains("did you mean 'k0'"), "{e}");
    }

    #[test]
    fn cycles_are_reported() {
        let e = err(&MINI.replace("5e5", "\"k/2\""));
        assert!(e.message().contains("cycle"), "{e}");
    }

    #[test]
    fn non_positive_mass_is_rejected() {
        let e = err(&MINI.replace("value = 1000", "value = -1"));
        assert!(e.message().contains("mass must be finite and positive"), "{e}");
        assert_eq!(e.location().map(|l| l.line), Some(13));
    }
}

#[cfg(test)]
mod unit_tests;
