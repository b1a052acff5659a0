//! The validated intermediate representation (IR) of a model and the
//! evaluation of its parameters.

use super::build::Builder;
use super::diagnostics::{did_you_mean, Location, ModelError, Source};
use super::schema::{RawModel, Reference};
use crate::symbolic::Expr;
use std::ops::Range;

/// A degree of freedom of a rigid body, about or along the body's cg.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum DofKind {
    /// Longitudinal translation along x (forward) [m].
    X,
    /// Lateral translation along y (to the right) [m].
    Y,
    /// Vertical translation along z (down) [m].
    Z,
    /// Roll about +x [rad], positive right side down.
    Roll,
    /// Pitch about +y [rad], positive nose up.
    Pitch,
    /// Yaw about +z [rad], positive nose right.
    Yaw,
}

impl DofKind {
    /// Every kind: translations x, y, z, then rotations roll, pitch, yaw.
    pub const ALL: [DofKind; 6] = [DofKind::X, DofKind::Y, DofKind::Z, DofKind::Roll, DofKind::Pitch, DofKind::Yaw];

    /// The name used in files (`dofs = [...]`, `direction`, `forces` keys).
    pub fn key(self) -> &'static str {
        match self {
            DofKind::X => "x",
            DofKind::Y => "y",
            DofKind::Z => "z",
            DofKind::Roll => "roll",
            DofKind::Pitch => "pitch",
            DofKind::Yaw => "yaw",
        }
    }
    /// The displacement symbol inside contact expressions (rate: `d` + it).
    pub fn symbol(self) -> &'static str {
        match self {
            DofKind::X => "x",
            DofKind::Y => "y",
            DofKind::Z => "z",
            DofKind::Roll => "phi",
            DofKind::Pitch => "theta",
            DofKind::Yaw => "psi",
        }
    }
    /// A word for labels.
    pub fn word(self) -> &'static str {
        match self {
            DofKind::X => "longitudinal",
            DofKind::Y => "lateral",
            DofKind::Z => "vertical",
            DofKind::Roll => "roll",
            DofKind::Pitch => "pitch",
            DofKind::Yaw => "yaw",
        }
    }
    /// The kind named by a file key (`"y"`, `"yaw"`, ...), `None` for an unknown key.
    pub fn from_key(s: &str) -> Option<DofKind> {
        Self::ALL.into_iter().find(|d| d.key() == s)
    }
    /// Whether this is a rotation (roll, pitch, yaw; in rad) rather than a translation (in m).
    pub fn is_rotation(self) -> bool {
        matches!(self, DofKind::Roll | DofKind::Pitch | DofKind::Yaw)
    }
    /// Axis index 0..3 (x, y, z) of the translation or rotation.
    pub fn axis(self) -> usize {
        match self {
            DofKind::X | DofKind::Roll => 0,
            DofKind::Y | DofKind::Pitch => 1,
            DofKind::Z | DofKind::Yaw => 2,
        }
    }
}

/// A named model parameter.
#[derive(Clone, Debug)]
pub struct Parameter {
    /// Name as written in `[parameters]`, used in expressions and by `--set`.
    pub name: String,
    /// Defining expression in other parameters (a plain number for inputs).
    pub expr: Expr,
    /// The defining text as written in the file.
    pub text: String,
    /// The `unit` string as written; the value in [`Parameter::expr`] is
    /// already converted to SI (`docs/model-format.md`, "Units").
    pub unit: Option<String>,
    /// The dimension, from the `unit` or inferred from the expression;
    /// `None` when neither gives one (then nothing is checked against it).
    pub dimension: Option<crate::units::Dimension>,
    /// The `description` string as written.
    pub description: Option<String>,
    /// The `source` string as written (where the value comes from).
    pub source: Option<String>,
    /// Where the parameter is defined in the model file.
    pub location: Location,
    pub(crate) span: Range<usize>,
}

/// A rigid body: mass, inertia about its cg, active DOFs and cg position.
#[derive(Clone, Debug)]
pub struct Body {
    /// Name used in `bodies = [...]`, DOF names (`w1.yaw`) and generated constants.
    pub name: String,
    /// Human label for reports (`label`, else the name).
    pub label: String,
    /// Mass [kg], an expression in the parameters.
    pub mass: Expr,
    /// Moments of inertia about the cg: roll (x), pitch (y), yaw (z).
    pub inertia: [Option<Expr>; 3],
    /// The body's active DOFs, in the order declared.
    pub dofs: Vec<DofKind>,
    /// Centre of gravity [m] in the vehicle frame.
    pub cg: [Expr; 3],
    /// Where the `[[body]]` block is in the model file.
    pub location: Location,
    pub(crate) mass_span: Range<usize>,
    pub(crate) inertia_span: [Range<usize>; 3],
}

/// One matrix row/column: a DOF of a body.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Dof {
    /// Index of the body in [`Model::bodies`].
    pub body: usize,
    /// Which translation or rotation of that body.
    pub kind: DofKind,
}

/// A suspension element, after expansion of `mirror`: one physical
/// position, with the multiplicity folded into `coefficient`.
#[derive(Clone, Debug)]
pub struct Element {
    /// Name for messages: the block's `name`, else `spring A-B` / `damper A-B` from its bodies.
    pub name: String,
    /// The two bodies it joins; `None` is the ground.
    pub bodies: [Option<usize>; 2],
    /// Attachment point in the vehicle frame [m].
    pub point: [Expr; 3],
    /// A translation axis (x, y, z) or a rotation (roll, pitch, yaw).
    pub direction: DofKind,
    /// Stiffness [N/m or N m/rad] or damping [N s/m or N m s/rad], times the count.
    pub coefficient: Expr,
    /// Where the `[[spring]]` or `[[damper]]` block is in the model file.
    pub location: Location,
}

/// What a contact expression's coefficient multiplies.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StateRef {
    /// The displacement of the DOF with this matrix index (coefficient goes to K, negated).
    Displacement(usize),
    /// The rate of the DOF with this matrix index (coefficient goes to C, negated).
    Rate(usize),
    /// The track irregularity `u` [m] of the input with this index (coefficient goes to B).
    Input(usize),
    /// The rate `du` [m/s] of the input with this index (coefficient goes to B_rate).
    InputRate(usize),
}

/// A generalized force on one DOF from a contact term, split into its
/// linear coefficients: `Q = sum coeff * state`.
#[derive(Clone, Debug)]
pub struct ContactForce {
    /// Name of the `[[contact]]` block, for messages.
    pub name: String,
    /// The DOF (matrix index) the force acts on.
    pub dof: usize,
    /// `(state, coefficient)` pairs: `Q = sum coeff * state`; coefficients may depend on `v` [m/s].
    pub terms: Vec<(StateRef, Expr)>,
    /// The force as written, for reports.
    pub text: String,
    /// The `source` of its `[[contact]]` block.
    pub source: Option<String>,
    /// Where the force is written in the model file.
    pub location: Location,
}

/// Which irregularity of the two rails a track input carries
/// (docs/model-format.md, "Track inputs"). The four are the usual
/// independent processes of track geometry, each the combination of the
/// two rails' displacements that `rail_core::analysis::wheelrail::RailPositions`
/// defines (lateral positive towards +y, vertical positive downwards,
/// `[left, right]` = `[-y, +y]` rail):
///
/// | channel | symbol (rate) | from the rails |
/// |---|---|---|
/// | alignment | `u` (`du`) | `(y_L + y_R) / 2` |
/// | gauge | `u_g` (`du_g`) | `y_R - y_L` (wider than designed: > 0) |
/// | vertical profile | `u_z` (`du_z`) | `(z_L + z_R) / 2` (down: > 0) |
/// | cross-level | `u_c` (`du_c`) | `z_R - z_L` (right rail lower: > 0, the sign of a positive roll) |
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum TrackChannel {
    /// The mean lateral position of the two rails, `u` [m].
    Alignment,
    /// The gauge deviation `u_g` [m].
    Gauge,
    /// The mean vertical position of the two rails, `u_z` [m] (down).
    VerticalProfile,
    /// The cross-level deviation `u_c` [m], right rail minus left rail (down).
    CrossLevel,
}

impl TrackChannel {
    /// Every channel, in input-column order within a body.
    pub const ALL: [TrackChannel; 4] =
        [TrackChannel::Alignment, TrackChannel::Gauge, TrackChannel::VerticalProfile, TrackChannel::CrossLevel];

    /// The symbol in contact expressions (`u`, `u_g`, `u_z`, `u_c`) and in
    /// input names (`w1.u_z`).
    pub fn symbol(self) -> &'static str {
        match self {
            TrackChannel::Alignment => "u",
            TrackChannel::Gauge => "u_g",
            TrackChannel::VerticalProfile => "u_z",
            TrackChannel::CrossLevel => "u_c",
        }
    }

    /// The symbol of its rate (`du`, `du_g`, `du_z`, `du_c`) [m/s].
    pub fn rate_symbol(self) -> &'static str {
        match self {
            TrackChannel::Alignment => "du",
            TrackChannel::Gauge => "du_g",
            TrackChannel::VerticalProfile => "du_z",
            TrackChannel::CrossLevel => "du_c",
        }
    }

    /// The name in files and options (`alignment`, `gauge`,
    /// `vertical_profile`, `cross_level`).
    pub fn key(self) -> &'static str {
        match self {
            TrackChannel::Alignment => "alignment",
            TrackChannel::Gauge => "gauge",
            TrackChannel::VerticalProfile => "vertical_profile",
            TrackChannel::CrossLevel => "cross_level",
        }
    }

    /// Words for reports.
    pub fn word(self) -> &'static str {
        match self {
            TrackChannel::Alignment => "alignment",
            TrackChannel::Gauge => "gauge",
            TrackChannel::VerticalProfile => "vertical profile",
            TrackChannel::CrossLevel => "cross-level",
        }
    }

    /// The channel of a key (`alignment`, `gauge`, `vertical_profile` or
    /// `vertical`, `cross_level` or `crosslevel`; case and `-` ignored).
    pub fn from_key(s: &str) -> Option<TrackChannel> {
        match s.trim().to_ascii_lowercase().replace('-', "_").as_str() {
            "alignment" => Some(TrackChannel::Alignment),
            "gauge" => Some(TrackChannel::Gauge),
            "vertical_profile" | "vertical" | "profile" => Some(TrackChannel::VerticalProfile),
            "cross_level" | "crosslevel" => Some(TrackChannel::CrossLevel),
            _ => None,
        }
    }

    /// The channel and whether it is the rate, of an expression symbol
    /// (`u` -> (alignment, false), `du_c` -> (cross-level, true)).
    pub fn of_symbol(s: &str) -> Option<(TrackChannel, bool)> {
        Self::ALL.into_iter().find_map(|c| {
            if s == c.symbol() {
                Some((c, false))
            } else if s == c.rate_symbol() {
                Some((c, true))
            } else {
                None
            }
        })
    }

    /// The four input symbols and their rates.
    pub fn all_symbols() -> [&'static str; 8] {
        ["u", "du", "u_g", "du_g", "u_z", "du_z", "u_c", "du_c"]
    }
}

/// A track input: one irregularity channel of the two rails seen by one body.
#[derive(Clone, Debug)]
pub struct Input {
    /// Input name `body.symbol`, e.g. `w1.u`, `w1.u_z` (one column of B).
    pub name: String,
    /// Index of the body in [`Model::bodies`] that sees the irregularity.
    pub body: usize,
    /// Which irregularity it is.
    pub channel: TrackChannel,
}

/// The flange of a linear `[[wheelset]]` element (`flange = { ... }`):
/// what the curving and nonlinear analyses need where no wheel and rail
/// profiles give the flange contact from the geometry.
#[derive(Clone, Debug)]
pub struct FlangeData {
    /// Flangeway clearance: lateral displacement relative to the track at
    /// which a flange touches its rail [m].
    pub clearance: Expr,
    /// Flange angle, the largest contact angle on the flange [rad] (Nadal's limit).
    pub angle: Expr,
    /// Lateral contact stiffness of the flange against the rail [N/m].
    pub stiffness: Expr,
}

/// The creep laws a `profiles` table may name (`creep`): FASTSIM (Kalker
/// 1982), Polach (1999/2005), Shen-Hedrick-Elkins (1983) and Kalker's
/// linear theory unsaturated (`linear`, the small-amplitude check's law).
/// The one list: the model builder checks against it and
/// `rail_core::analysis::wheelrail::creep::CreepLaw::parse` maps each name.
pub const CREEP_LAW_NAMES: [&str; 4] = ["fastsim", "polach", "shen", "linear"];

/// The creep law's name as the model stores it (trimmed, lower case), if it
/// is one of [`CREEP_LAW_NAMES`]; else what was expected. The one check of
/// a law's name, for the model file's `creep` and for an override
/// ([`Model::set_creep_law`]).
pub fn creep_law_name(name: &str) -> Result<String, String> {
    let n = name.trim().to_ascii_lowercase();
    if CREEP_LAW_NAMES.contains(&n.as_str()) {
        Ok(n)
    } else {
        Err(format!("creep law '{name}': expected one of {}", CREEP_LAW_NAMES.join(", ")))
    }
}

/// The profile pair of a `[[wheelset]]` (`profiles = { ... }`), placed on
/// the track: the contact the nonlinear analyses take from the geometry
/// (curving, stability in a curve, the whole-track run); the linear
/// analyses keep the table's linear numbers.
#[derive(Clone, Debug)]
pub struct WheelsetProfiles {
    /// The placed profiles (mm, frames of [`crate::profile::geometry`]).
    pub geometry: crate::profile::geometry::ContactGeometry,
    /// The creep law's name, one of [`CREEP_LAW_NAMES`].
    pub creep_law: String,
    /// What the pair is, for provenance: profiles and their sources, gauge,
    /// inclination, flange-back distance, radii.
    pub description: String,
    /// The rails as read `[left, right]` (before the inclination): what
    /// [`WheelsetProfiles::with_wheels`] places other wheels on.
    pub rails: [crate::profile::Profile; 2],
    /// The track and wheelset settings of the placement.
    pub track: crate::profile::TrackGeometry,
    /// See `track`.
    pub wheelset: crate::profile::WheelsetGeometry,
    /// How the files were read (`mirror_z`): how other wheels are read.
    pub read_options: crate::profile::ProfileOptions,
}

impl WheelsetProfiles {
    /// `wheels` placed on `rails` with the settings `track`, `wheelset`,
    /// and the provenance text.
    pub fn place(
        wheels: [&crate::profile::Profile; 2],
        rails: [crate::profile::Profile; 2],
        track: crate::profile::TrackGeometry,
        wheelset: crate::profile::WheelsetGeometry,
        creep_law: String,
        read_options: crate::profile::ProfileOptions,
    ) -> Result<WheelsetProfiles, crate::profile::geometry::GeometryError> {
        let geometry = crate::profile::ContactGeometry::new(wheels, [&rails[0], &rails[1]], &track, &wheelset)?;
        let pair = |w: &crate::profile::Profile, r: &crate::profile::Profile| format!("{}/{}", w.name, r.name);
        let sides = if wheels[0].name == wheels[1].name && rails[0].name == rails[1].name {
            pair(wheels[0], &rails[0])
        } else {
            format!("left {}, right {}", pair(wheels[0], &rails[0]), pair(wheels[1], &rails[1]))
        };
        let round_um = |x: f64| (x * 1e6).round() / 1e6;
        let description = format!(
            "{sides}, gauge {} mm, inclination {}, back-to-back {} mm, radii {}/{} mm",
            round_um(track.gauge),
            if track.inclination == 0.0 {
                "0".to_string()
            } else {
                format!("1:{}", round_um(1.0 / track.inclination.tan()))
            },
            round_um(wheelset.back_to_back),
            round_um(wheelset.nominal_radius[0]),
            round_um(wheelset.nominal_radius[1])
        );
        Ok(WheelsetProfiles { geometry, creep_law, description, rails, track, wheelset, read_options })
    }

    /// The same rails, track, radii and creep law with other wheels (a
    /// worn pair for the conicity map of `rail hunting --wheels`).
    pub fn with_wheels(
        &self,
        wheels: [&crate::profile::Profile; 2],
    ) -> Result<WheelsetProfiles, crate::profile::geometry::GeometryError> {
        WheelsetProfiles::place(
            wheels,
            self.rails.clone(),
            self.track.clone(),
            self.wheelset.clone(),
            self.creep_law.clone(),
            self.read_options.clone(),
        )
    }
}

/// One body of a `[[wheelset]]` table, with the table's contact data as
/// expressions in the parameters (docs/model-format.md, "Wheelset element";
/// the forces are derived in docs/theory-contact.md section 7).
#[derive(Clone, Debug)]
pub struct WheelsetElement {
    /// The table's `name`, for messages.
    pub name: String,
    /// Index of the wheelset body in [`Model::bodies`].
    pub body: usize,
    /// Equivalent conicity lambda_e [-].
    pub lambda_e: Expr,
    /// Half the lateral distance between the contact points l_0 [m].
    pub l_0: Expr,
    /// Centred rolling radius r0 [m].
    pub r0: Expr,
    /// Kalker coefficients per wheel: f11, f22 [N], f23 [N m], f33 [N m^2].
    pub f11: Expr,
    /// See `f11`.
    pub f22: Expr,
    /// See `f11`.
    pub f23: Expr,
    /// See `f11`.
    pub f33: Expr,
    /// Roll coefficient sigma [-].
    pub sigma: Expr,
    /// Contact-angle parameter epsilon [-].
    pub epsilon: Expr,
    /// Centred contact angle delta_0 [rad].
    pub delta_0: Expr,
    /// Axle load W [N], if given.
    pub axle_load: Option<Expr>,
    /// Whether the lateral gravitational stiffness is written.
    pub gravitational_lateral: bool,
    /// Whether the yaw gravitational stiffness is written.
    pub gravitational_yaw: bool,
    /// Vertical contact stiffness per wheel [N/m] (wheelsets with z or roll DOFs).
    pub vertical_stiffness: Option<Expr>,
    /// Vertical contact damping per wheel [N s/m] (0 when not given).
    pub vertical_damping: Option<Expr>,
    /// The flange, if described.
    pub flange: Option<FlangeData>,
    /// The wheel and rail profiles, if named (`profiles = { ... }`).
    pub profiles: Option<WheelsetProfiles>,
    /// Where the body is named in the table.
    pub location: Location,
}

/// A validated model.
#[derive(Clone, Debug)]
pub struct Model {
    /// `[model] name`.
    pub name: String,
    /// `[model] description`.
    pub description: Option<String>,
    /// `[model] source`: where the vehicle data come from.
    pub source: Option<String>,
    /// `[model] notes`.
    pub notes: Option<String>,
    /// Published natural frequencies to print beside the computed ones (`[model.reference]`).
    pub reference: Option<Reference>,
    /// The file name used in messages (`file:line:column`).
    pub file: String,
    /// Parameters in file order (the order of the runtime parameter vector).
    pub parameters: Vec<Parameter>,
    /// Parameter indices in an order where each comes after what it uses.
    pub eval_order: Vec<usize>,
    /// Rigid bodies in file order.
    pub bodies: Vec<Body>,
    /// Matrix rows/columns: one entry per DOF, in `dof_order` or file order.
    pub dofs: Vec<Dof>,
    /// Track inputs, one column of B each, in body order (within a body,
    /// in [`TrackChannel::ALL`] order).
    pub inputs: Vec<Input>,
    /// The `[[wheelset]]` elements, for the analyses that ask for the
    /// wheel-rail forces of a wheelset rather than its matrices (curving,
    /// `rail_core::analysis::wheelrail::linear`).
    pub wheelsets: Vec<WheelsetElement>,
    /// Springs after `mirror` expansion (coefficients in N/m or N m/rad).
    pub springs: Vec<Element>,
    /// Dampers after `mirror` expansion (coefficients in N s/m or N m s/rad).
    pub dampers: Vec<Element>,
    /// Elements with internal states or nonlinear characteristics (tabulated
    /// springs and dampers, Maxwell dampers, bump stops, friction), after
    /// `mirror` expansion ([`super::elements`]).
    pub elements: Vec<super::elements::SuspensionElement>,
    /// Contact (creep and gravitational) forces, split into linear coefficients.
    pub contacts: Vec<ContactForce>,
    /// Declared outputs (`[[output]]`), in file order.
    pub outputs: Vec<super::output::DeclaredOutput>,
    /// Non-fatal findings (e.g. a parameter without a source).
    pub warnings: Vec<String>,
    pub(crate) src: Source,
}

/// Names with a fixed meaning that a parameter may not take.
pub const RESERVED: [&str; 24] = [
    "v", "u", "du", "pi", "inf", "ground", "x", "y", "z", "phi", "theta", "psi", "dx", "dy", "dz", "dphi", "dtheta",
    "dpsi", "u_g", "du_g", "u_z", "du_z", "u_c", "du_c",
];

/// The highest speed any analysis accepts [m/s]: 1000 m/s (3600 km/h),
/// over six times the wheel-rail speed record (574.8 km/h, TGV V150, 2007).
/// Far above it the creep damping (proportional to 1/v) vanishes against
/// round-off, and damping ratios near 1e-15 stop meaning anything.
pub const MAX_SPEED: f64 = 1000.0;

/// The most parameters a model may have: 20,000, a hundred times the
/// largest shipped model and ten cars of a thousand each. It bounds the
/// dependency sort, which recurses once per link of a chain of parameters
/// (a 300,000-link chain overflowed the 8 MiB main stack).
pub const MAX_PARAMETERS: usize = 20_000;

/// Above this many parameters the builder runs on its own thread with a
/// 256 MiB stack (reserved, not committed), which holds a chain of
/// `MAX_PARAMETERS` links with room to spare.
const LARGE_MODEL_PARAMETERS: usize = 1000;

/// The highest published natural frequency a model may quote [Hz]: 10 kHz,
/// far above the rigid-body and suspension modes (0.5-20 Hz) and the first
/// wheelset bending modes (about 80-150 Hz) a vehicle model describes.
pub const MAX_REFERENCE_HZ: f64 = 1e4;

pub(crate) fn constant(name: &str) -> Option<f64> {
    match name {
        "pi" => Some(std::f64::consts::PI),
        "inf" => Some(f64::INFINITY),
        _ => None,
    }
}

impl Model {
    /// Parses and validates a model file.
    pub fn from_str(text: &str, file: &str) -> Result<Model, ModelError> {
        Model::from_str_in(text, file, std::path::Path::new(file).parent())
    }

    /// [`Model::from_str`] with relative file arguments (the profiles of
    /// `conicity(...)`) resolved against `base`.
    pub fn from_str_in(text: &str, file: &str, base: Option<&std::path::Path>) -> Result<Model, ModelError> {
        Model::from_str_at(text, file, base, 0)
    }

    /// [`Model::from_str_in`] for a file included `depth` levels deep by
    /// `[[vehicle]]` tables.
    pub(crate) fn from_str_at(
        text: &str,
        file: &str,
        base: Option<&std::path::Path>,
        depth: usize,
    ) -> Result<Model, ModelError> {
        let src = Source::new(file, text);
        let raw: RawModel = toml::from_str(text).map_err(|e| {
            let span = e.span().unwrap_or(0..0);
            src.error(span, super::schema::explain(e.message().trim()))
        })?;
        if let Some((name, _)) = raw.parameters.iter().nth(MAX_PARAMETERS) {
            return Err(src.error(
                name.span(),
                format!(
                    "the model has {} parameters, more than the {MAX_PARAMETERS} a model may have",
                    raw.parameters.len()
                ),
            ));
        }
        let model = if raw.parameters.len() > LARGE_MODEL_PARAMETERS {
            // The dependency sort recurses once per link of a parameter
            // chain: give a large model a stack that holds MAX_PARAMETERS
            // links whatever the caller's stack (a 2 MiB test thread held
            // fewer than 20,000).
            let build = |raw| {
                Builder { src: &src, base, provenance: Default::default(), dims: Default::default(), depth }.build(raw)
            };
            std::thread::scope(|s| {
                match std::thread::Builder::new().stack_size(256 << 20).spawn_scoped(s, || build(raw)) {
                    Ok(h) => h.join().unwrap_or_else(|_| Err(ModelError::General("the model builder panicked".into()))),
                    Err(e) => Err(ModelError::General(format!("cannot start the model builder's thread: {e}"))),
                }
            })?
        } else {
            Builder { src: &src, base, provenance: Default::default(), dims: Default::default(), depth }.build(raw)?
        };
        model.check_reference()?;
        Ok(model)
    }

    /// Published natural frequencies must be frequencies: finite and in
    /// (0, [`MAX_REFERENCE_HZ`]]. The error points at the offending value.
    fn check_reference(&self) -> Result<(), ModelError> {
        let Some(r) = &self.reference else { return Ok(()) };
        let ok = |f: f64| f.is_finite() && f > 0.0 && f <= MAX_REFERENCE_HZ;
        let Some(bad) = r.frequencies_hz.iter().position(|f| !ok(*f)) else { return Ok(()) };
        // The IR keeps no spans for the list: find the value's place with a
        // second, partial parse (only on this error path).
        #[derive(serde::Deserialize)]
        struct File {
            model: Section,
        }
        #[derive(serde::Deserialize)]
        struct Section {
            reference: Refs,
        }
        #[derive(serde::Deserialize)]
        struct Refs {
            frequencies_hz: Vec<toml::Spanned<f64>>,
        }
        let span = toml::from_str::<File>(&self.src.text)
            .ok()
            .and_then(|f| f.model.reference.frequencies_hz.get(bad).map(|s| s.span()))
            .unwrap_or(0..0);
        Err(self.src.error(
            span,
            format!(
                "reference frequency {}: expected a natural frequency, finite and in (0, {MAX_REFERENCE_HZ:e}] Hz",
                r.frequencies_hz[bad]
            ),
        ))
    }

    /// Reads, parses and validates a model file from disk.
    pub fn from_path(path: &std::path::Path) -> Result<Model, ModelError> {
        Model::from_path_as(path, &path.display().to_string())
    }

    /// Reads the file at `path` but names it `file` in messages (the
    /// compile-time generator passes the path as the user wrote it, so that
    /// its errors read exactly like `rail check` run from the crate root).
    pub fn from_path_as(path: &std::path::Path, file: &str) -> Result<Model, ModelError> {
        let text = crate::files::read_text(path, file, "model file", crate::files::MAX_MODEL_BYTES)
            .map_err(|e| ModelError::General(e.to_string()))?;
        Model::from_str_in(&text, file, path.parent())
    }

    /// The files of the vehicles this model includes (`[[vehicle]]`), at
    /// every depth, as named in messages: the derive macro tracks them so
    /// that editing a coach rebuilds the train.
    pub fn included_files(&self) -> Vec<String> {
        self.src.included_files()
    }

    /// The model file's text, as parsed.
    pub fn source_text(&self) -> &str {
        &self.src.text
    }

    /// Number of DOFs n (the size of M, C and K).
    pub fn ndof(&self) -> usize {
        self.dofs.len()
    }

    /// Number of track inputs (the columns of B and B_rate).
    pub fn ninput(&self) -> usize {
        self.inputs.len()
    }

    /// Number of internal states m of the suspension elements (one per
    /// Maxwell element), the `z` of the state `x = [q; q'; z]`.
    pub fn ninternal(&self) -> usize {
        self.elements.iter().map(|e| e.internal_states()).sum()
    }

    /// Number of first-order states `2n + m`.
    pub fn nstate(&self) -> usize {
        2 * self.ndof() + self.ninternal()
    }

    /// Names of the internal states, `z[element name]` with the copy
    /// number of a mirrored element (`z[yaw damper #2]`), in state order.
    pub fn internal_names(&self) -> Vec<String> {
        let mut out = Vec::new();
        for (i, e) in self.elements.iter().enumerate() {
            if e.internal_states() == 0 {
                continue;
            }
            let copies = self.elements.iter().filter(|o| o.name == e.name).count();
            let k = self.elements[..i].iter().filter(|o| o.name == e.name).count() + 1;
            out.push(if copies > 1 { format!("z[{} #{k}]", e.name) } else { format!("z[{}]", e.name) });
        }
        out
    }

    /// Whether some element is nonlinear (then the linear analyses use a
    /// [`super::elements::Linearization`] of it).
    pub fn has_nonlinear_elements(&self) -> bool {
        self.elements.iter().any(|e| e.equivalent().is_some())
    }

    /// Every wheelset on profiles takes the creep law `name` (one of
    /// [`CREEP_LAW_NAMES`]) instead of its `creep`: what `--creep` does for
    /// the nonlinear runs. Returns how many wheelsets took it; an error for
    /// an unknown name or a model with no wheelset on profiles (the linear
    /// element's creep is Kalker's, saturated by `--mu`, and takes no law).
    pub fn set_creep_law(&mut self, name: &str) -> Result<usize, String> {
        let law = creep_law_name(name)?;
        let mut n = 0;
        for p in self.wheelsets.iter_mut().filter_map(|w| w.profiles.as_mut()) {
            p.creep_law = law.clone();
            n += 1;
        }
        if n == 0 {
            return Err(format!(
                "creep law '{law}': model '{}' has no wheelset on profiles (`profiles = {{ ... }}` in a [[wheelset]]); a creep law applies to the profile contact only",
                self.name
            ));
        }
        Ok(n)
    }

    /// `body.dof`, e.g. `w1.yaw`.
    pub fn dof_name(&self, i: usize) -> String {
        let d = self.dofs[i];
        format!("{}.{}", self.bodies[d.body].name, d.kind.key())
    }

    /// [`Self::dof_name`] of every DOF, in matrix order.
    pub fn dof_names(&self) -> Vec<String> {
        (0..self.ndof()).map(|i| self.dof_name(i)).collect()
    }

    /// Human label, e.g. `wheelset 3 yaw`.
    pub fn dof_label(&self, i: usize) -> String {
        let d = self.dofs[i];
        format!("{} {}", self.bodies[d.body].label, d.kind.word())
    }

    /// Matrix index of the DOF named `body.dof`, if any.
    pub fn dof_index(&self, name: &str) -> Option<usize> {
        (0..self.ndof()).find(|&i| self.dof_name(i) == name)
    }

    /// Index in [`Model::bodies`] of the body named `name`, if any.
    pub fn body_index(&self, name: &str) -> Option<usize> {
        self.bodies.iter().position(|b| b.name == name)
    }

    /// Index in [`Model::parameters`] of the parameter named `name`, if any.
    pub fn parameter_index(&self, name: &str) -> Option<usize> {
        self.parameters.iter().position(|p| p.name == name)
    }

    /// The declared output named `name`, if any.
    pub fn output(&self, name: &str) -> Option<&super::output::DeclaredOutput> {
        self.outputs.iter().find(|o| o.name == name)
    }

    /// The default declared output (`default = true`, else the first
    /// declared); `None` when the model declares no `[[output]]`.
    pub fn default_output(&self) -> Option<&super::output::DeclaredOutput> {
        super::output::default_output(&self.outputs)
    }

    /// Whether any contact term depends on the speed (creep terms do).
    pub fn has_creep(&self) -> bool {
        self.contacts.iter().any(|c| c.terms.iter().any(|(_, e)| e.depends_on("v")))
    }

    /// Evaluates every parameter with the file's values, replacing those in
    /// `overrides` (name, value); a derived parameter that is overridden
    /// becomes that constant and its dependents follow it.
    ///
    /// Every value must be a number: 0, a normal f64, or infinite only when
    /// an input is (`inf`, e.g. the transverse radius of a coned tread). NaN,
    /// an overflow to inf and a subnormal value are errors at the
    /// parameter's place in the file, naming the `--set` values it uses.
    pub fn parameter_values(&self, overrides: &[(String, f64)]) -> Result<Vec<f64>, ModelError> {
        let names: Vec<&str> = self.parameters.iter().map(|p| p.name.as_str()).collect();
        check_overrides(&self.name, &names, overrides)?;
        let mut values = vec![f64::NAN; self.parameters.len()];
        // A name index: `parameter_index` is a linear search, which made
        // this loop quadratic in the number of parameters.
        let index: std::collections::HashMap<&str, usize> = names.iter().enumerate().map(|(i, n)| (*n, i)).collect();
        for &i in &self.eval_order {
            let p = &self.parameters[i];
            if let Some((_, v)) = overrides.iter().rev().find(|(n, _)| *n == p.name) {
                values[i] = *v;
                continue;
            }
            let lookup = |n: &str| index.get(n).map(|&j| values[j]);
            let v = p
                .expr
                .eval(&lookup)
                .map_err(|m| self.src.error(p.span.clone(), format!("parameter '{}': {m}", p.name)))?;
            let infinite_input = inputs_infinite(&p.expr, &lookup);
            check_parameter_value(&p.name, v, infinite_input)
                .map_err(|m| self.src.error(p.span.clone(), format!("{m}{}", overridden_inputs(&p.expr, overrides))))?;
            values[i] = v;
        }
        self.check_inertial_values(&values, overrides)?;
        Ok(values)
    }

    /// Masses and the inertias of active rotations must be finite, normal
    /// and > 0 (a subnormal mass makes `M^-1` overflow).
    fn check_inertial_values(&self, values: &[f64], overrides: &[(String, f64)]) -> Result<(), ModelError> {
        let lookup = |n: &str| self.parameter_index(n).map(|j| values[j]);
        for b in &self.bodies {
            let m = b.mass.eval(&lookup).map_err(|e| self.src.error(b.mass_span.clone(), e))?;
            if let Err(why) = check_inertial_value(m) {
                return Err(self.src.error(
                    b.mass_span.clone(),
                    format!(
                        "body '{}': mass must be finite and positive, got {m} kg{why}{}",
                        b.name,
                        overridden_inputs(&b.mass, overrides)
                    ),
                ));
            }
            for d in &b.dofs {
                if d.is_rotation() {
                    let ax = d.axis();
                    let Some(j) = &b.inertia[ax] else { continue };
                    let val = j.eval(&lookup).map_err(|e| self.src.error(b.inertia_span[ax].clone(), e))?;
                    if let Err(why) = check_inertial_value(val) {
                        return Err(self.src.error(
                            b.inertia_span[ax].clone(),
                            format!(
                                "body '{}': {} inertia must be finite and positive, got {val} kg m^2{why}{}",
                                b.name,
                                d.key(),
                                overridden_inputs(j, overrides)
                            ),
                        ));
                    }
                }
            }
        }
        Ok(())
    }

    /// The error for a non-positive speed where the speed is needed.
    /// Speeds must be finite, > 0 and at most [`MAX_SPEED`].
    pub fn check_speed(v: f64) -> Result<(), ModelError> {
        if !(v.is_finite() && v > 0.0) {
            return Err(ModelError::General(format!(
                "speed must be finite and > 0 (the creep terms divide by v), got {v} m/s"
            )));
        }
        if v > MAX_SPEED {
            return Err(ModelError::General(format!(
                "speed {v:e} m/s ({:e} km/h) is beyond {MAX_SPEED} m/s ({} km/h), the range of a wheel-rail vehicle",
                v * 3.6,
                MAX_SPEED * 3.6
            )));
        }
        Ok(())
    }
}

/// Checks `--set` style overrides `(name, value)` against a model's
/// parameter names: every name must exist and every value be finite. Shared
/// by the runtime path and the generated code, so both report the same.
pub fn check_overrides<S: AsRef<str>>(
    model_name: &str,
    names: &[&str],
    overrides: &[(S, f64)],
) -> Result<(), ModelError> {
    for (name, value) in overrides {
        let name = name.as_ref();
        if !names.contains(&name) {
            let hint = did_you_mean(name, names);
            return Err(ModelError::General(format!(
                "--set {name}={value}: model '{model_name}' has no parameter '{name}'{hint}"
            )));
        }
        if !value.is_finite() {
            return Err(ModelError::General(format!("--set {name}: value {value} is not finite")));
        }
        if *value != 0.0 && !value.is_normal() {
            return Err(ModelError::General(format!(
                "--set {name}={value:e}: the value is subnormal (below the smallest normal f64, about 2.2e-308): too small to compute with; use 0 or a normal number"
            )));
        }
    }
    Ok(())
}

/// Checks the value of a parameter computed from its expression (shared
/// with the generated code): NaN is an error; so is an infinite value when
/// none of the expression's inputs is infinite (`infinite_input`), which is
/// an overflow or a division by zero; and a subnormal value.
pub fn check_parameter_value(name: &str, value: f64, infinite_input: bool) -> Result<(), String> {
    if value.is_nan() {
        return Err(format!("parameter '{name}' evaluates to NaN"));
    }
    if value.is_infinite() && !infinite_input {
        return Err(format!(
            "parameter '{name}' evaluates to {value}: an overflow beyond the f64 range (about 1.8e308) or a division by zero, though none of its inputs is infinite"
        ));
    }
    if value != 0.0 && !value.is_normal() && value.is_finite() {
        return Err(format!(
            "parameter '{name}' evaluates to {value:e}, a subnormal number (below the smallest normal f64, about 2.2e-308): too small to compute with"
        ));
    }
    Ok(())
}

/// Why a mass or inertia is not usable: `Ok` for finite, normal and > 0,
/// else the reason to append to "must be finite and positive, got x"
/// (empty when the value itself says it). Shared with the generated code.
pub fn check_inertial_value(value: f64) -> Result<(), &'static str> {
    if !(value.is_finite() && value > 0.0) {
        return Err("");
    }
    if !value.is_normal() {
        return Err(", a subnormal number (below the smallest normal f64, about 2.2e-308) that makes 1/m overflow");
    }
    Ok(())
}

/// Whether any input of `e` (a number in it, or the value `lookup` gives a
/// symbol it uses) is infinite: then an infinite value is no overflow.
pub fn inputs_infinite(e: &Expr, lookup: &dyn Fn(&str) -> Option<f64>) -> bool {
    let mut stack = vec![e];
    while let Some(e) = stack.pop() {
        match e {
            Expr::Num(x) if x.is_infinite() => return true,
            Expr::Num(_) => {}
            Expr::Sym(n) if lookup(n).is_some_and(f64::is_infinite) => return true,
            Expr::Sym(_) => {}
            Expr::Add(v) | Expr::Mul(v) | Expr::Call(_, v) => stack.extend(v.iter()),
            Expr::Pow(b, x) => {
                stack.push(b);
                stack.push(x);
            }
        }
    }
    false
}

/// " (it uses a = 1 from --set, ...)" for the overridden parameters that
/// `e` uses directly, so that an error says where its value came from.
fn overridden_inputs(e: &Expr, overrides: &[(String, f64)]) -> String {
    let syms = e.symbols();
    let used: Vec<&str> = syms.iter().map(String::as_str).collect();
    set_note(&used, overrides)
}

/// " (it uses a = 1 from --set, ...)" for those of the parameters `used`
/// that `overrides` sets (the last setting wins), or nothing. Shared with
/// the generated code.
pub fn set_note<S: AsRef<str>>(used: &[&str], overrides: &[(S, f64)]) -> String {
    let set: Vec<String> = used
        .iter()
        .filter_map(|s| {
            overrides.iter().rev().find(|(n, _)| n.as_ref() == *s).map(|(n, v)| format!("{} = {v:e}", n.as_ref()))
        })
        .collect();
    if set.is_empty() {
        String::new()
    } else {
        format!(" (it uses {} from --set)", set.join(", "))
    }
}
