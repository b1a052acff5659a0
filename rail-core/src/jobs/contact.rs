//! `rail contact`: wheel-rail contact geometry from profiles
//! ([`crate::inputs::profile::report::contact_report`]) as one result in
//! SI units (lengths in m, angles in rad).

use super::{finish, finite, About, JobError};
use crate::inputs::profile::builtin_names;
use crate::inputs::profile::geometry::{ContactJump, ContactState};
use crate::inputs::profile::report::{contact_report, AmplitudeConicity, ContactReport, ContactRequest};
use crate::inputs::profile::Profile;
use serde::Serialize;

/// The result of `rail contact`.
#[derive(Clone, Debug, Serialize)]
pub struct Contact {
    /// `model`: the pair (`s1002/uic60`, or the sides' names where they
    /// differ); `provenance`: the profiles' sources and the methods;
    /// `notes`: remarks on the profiles and their placement.
    #[serde(flatten)]
    pub about: About,
    /// Wheel profile name (`A (left) / B (right)` where the sides differ).
    pub wheel: String,
    /// Rail profile name (likewise).
    pub rail: String,
    /// The left wheel and rail (negative y).
    pub left: SidePair,
    /// The right wheel and rail (positive y).
    pub right: SidePair,
    /// How the roll is found: `equilibrium` (solved so that both wheels
    /// touch) or `zero` (held; the EN 15302 Annex E reference convention).
    pub roll: String,
    /// Conventions of the result.
    pub units: String,
    /// Track gauge [m].
    pub gauge_m: f64,
    /// Depth of the gauge measurement below the top of rail [m].
    pub gauge_height_m: f64,
    /// Rail inclination (slope, tan).
    pub inclination: f64,
    /// Flange-back distance [m].
    pub back_to_back_m: f64,
    /// Nominal rolling radii, left and right [m].
    pub nominal_radius_m: [f64; 2],
    /// Lateral shifts [m] (the jumps' two sides included).
    pub y_m: Vec<f64>,
    /// Rolling-radius difference r_R - r_L [m].
    pub delta_r_m: Vec<f64>,
    /// Wheelset roll [rad], right side down positive.
    pub roll_rad: Vec<f64>,
    /// Axle height change [m], z down.
    pub axle_z_m: Vec<f64>,
    /// Contact angle, left [rad].
    pub contact_angle_left_rad: Vec<f64>,
    /// Contact angle, right [rad].
    pub contact_angle_right_rad: Vec<f64>,
    /// Contact point on the left wheel profile [m].
    pub wheel_u_left_m: Vec<f64>,
    /// Contact point on the right wheel profile [m].
    pub wheel_u_right_m: Vec<f64>,
    /// Contact point on the left rail profile [m].
    pub rail_v_left_m: Vec<f64>,
    /// Contact point on the right rail profile [m].
    pub rail_v_right_m: Vec<f64>,
    /// Contact-point jumps.
    pub jumps: Vec<Jump>,
    /// Equivalent conicity per amplitude.
    pub conicity: Vec<ConicityAt>,
    /// The linear model parameters at the request's amplitude; `None` when
    /// that amplitude has no kinematic oscillation (`parameters_error` says why).
    pub parameters: Option<Parameters>,
    /// Why there are no parameters.
    pub parameters_error: Option<String>,
    /// The full report, for the text, CSV, TOML and plot views.
    #[serde(skip)]
    pub report: ContactReport,
}

/// The profiles of one side.
#[derive(Clone, Debug, Serialize)]
pub struct SidePair {
    /// Wheel profile name.
    pub wheel: String,
    /// Where the wheel profile comes from.
    pub wheel_source: String,
    /// Rail profile name.
    pub rail: String,
    /// Where the rail profile comes from.
    pub rail_source: String,
}

impl SidePair {
    fn of(w: &Profile, r: &Profile) -> SidePair {
        SidePair {
            wheel: w.name.clone(),
            wheel_source: w.source.clone(),
            rail: r.name.clone(),
            rail_source: r.source.clone(),
        }
    }
}

/// A contact-point jump.
#[derive(Clone, Debug, Serialize)]
pub struct Jump {
    /// `left` or `right`.
    pub side: String,
    /// Where [m].
    pub y_m: f64,
    /// Delta r before and after [m].
    pub delta_r_m: [f64; 2],
    /// Wheel contact point before and after [m].
    pub wheel_u_m: [f64; 2],
    /// Rail contact point before and after [m].
    pub rail_v_m: [f64; 2],
    /// Contact angle before and after [rad].
    pub contact_angle_rad: [f64; 2],
}

/// The conicity at one amplitude, or why there is none.
#[derive(Clone, Debug, Serialize)]
pub struct ConicityAt {
    /// Amplitude [m].
    pub amplitude_m: f64,
    /// EN 15302 kinematic integration.
    pub en15302: Option<f64>,
    /// Linear regression.
    pub regression: Option<f64>,
    /// Harmonic linearisation.
    pub harmonic: Option<f64>,
    /// Kinematic wavelength [m].
    pub wavelength_m: Option<f64>,
    /// Centre of the oscillation [m].
    pub centre_m: Option<f64>,
    /// No kinematic oscillation of this amplitude exists (a flat or
    /// falling Delta r at the centre, e.g. a hollow-worn wheel; EN 15302
    /// Annex E reports 0 there): the values are `None`, the others computed.
    pub no_oscillation: bool,
    /// The smallest amplitude that has an oscillation [m], when `no_oscillation`.
    pub smallest_amplitude_m: Option<f64>,
    /// Why this amplitude has no conicity.
    pub error: Option<String>,
}

/// Linear parameters at one amplitude (module docs of the profile report).
#[derive(Clone, Debug, Serialize)]
pub struct Parameters {
    /// Amplitude [m].
    pub amplitude_m: f64,
    /// EN 15302 equivalent conicity.
    pub lambda_e: f64,
    /// By linear regression.
    pub lambda_e_regression: f64,
    /// By harmonic linearisation.
    pub lambda_e_harmonic: f64,
    /// Roll coefficient.
    pub sigma: f64,
    /// Contact-angle parameter.
    pub epsilon: f64,
    /// Contact angle of the centred wheelset [rad].
    pub delta_0_rad: f64,
    /// Gravitational stiffness per axle load [1/m].
    pub k_grav_per_load_per_m: f64,
    /// Half the distance between the nominal rolling circles [m].
    pub l0_m: f64,
    /// Mean nominal rolling radius [m].
    pub r0_m: f64,
}

/// The contact geometry of the request (lengths of the request in mm).
pub fn run(req: &ContactRequest) -> Result<Contact, JobError> {
    let r = contact_report(req)
        .map_err(|e| JobError::Spec(format!("{e} (built-in profiles: {})", builtin_names().join(", "))))?;
    let m = |x: f64| x / 1000.0;
    let st = r.sweep.ordered_states();
    let col = |f: &dyn Fn(&ContactState) -> f64| st.iter().map(|s| f(s)).collect::<Vec<f64>>();
    let pair = |j: &ContactJump, f: &dyn Fn(&ContactState) -> f64| [f(&j.before), f(&j.after)];
    let t = &r.request.track;
    let nr = r.geometry.nominal_radius();
    let [wl, wr] = &r.wheels;
    let [rl, rr] = &r.rails;
    let mut about = About {
        model: format!("{}/{}", ContactReport::pair_name(&r.wheels), ContactReport::pair_name(&r.rails)),
        ..About::default()
    };
    for (side, w, rail) in [("left", wl, rl), ("right", wr, rr)] {
        about.provenance.push(format!("{side} wheel: {}", w.source));
        about.provenance.push(format!("{side} rail: {}", rail.source));
    }
    about.provenance.push(format!(
        "roll {}; conicity: EN 15302 kinematic integration, linear regression and harmonic linearisation of Delta r",
        r.request.roll.name()
    ));
    for n in wl.notes.iter().chain(&wr.notes).chain(&rl.notes).chain(&rr.notes).chain(&r.geometry.notes) {
        if !about.notes.contains(n) {
            about.notes.push(n.clone());
        }
    }
    let (parameters, parameters_error) = match &r.parameters {
        Ok(p) => (
            Some(Parameters {
                amplitude_m: m(p.amplitude),
                lambda_e: p.conicity.tan_gamma_e,
                lambda_e_regression: p.conicity.regression,
                lambda_e_harmonic: p.conicity.harmonic,
                sigma: p.sigma,
                epsilon: p.epsilon,
                delta_0_rad: p.delta_0,
                k_grav_per_load_per_m: p.k_grav_per_load,
                l0_m: m(p.l0),
                r0_m: m(p.r0),
            }),
            None,
        ),
        Err(e) => (None, Some(e.clone())),
    };
    finish(
        "contact",
        Contact {
            about,
            wheel: ContactReport::pair_name(&r.wheels),
            rail: ContactReport::pair_name(&r.rails),
            left: SidePair::of(wl, rl),
            right: SidePair::of(wr, rr),
            roll: r.request.roll.name().into(),
            units: "lengths m, angles rad; y positive right, z down, roll positive right side down".into(),
            gauge_m: m(t.gauge),
            gauge_height_m: m(t.gauge_height),
            inclination: t.inclination.tan(),
            back_to_back_m: m(r.request.wheelset.back_to_back),
            nominal_radius_m: [m(nr[0]), m(nr[1])],
            y_m: col(&|s| m(s.y)),
            delta_r_m: col(&|s| m(s.delta_r())),
            roll_rad: col(&|s| s.roll),
            axle_z_m: col(&|s| m(s.axle_z)),
            contact_angle_left_rad: col(&|s| s.left.contact_angle),
            contact_angle_right_rad: col(&|s| s.right.contact_angle),
            wheel_u_left_m: col(&|s| m(s.left.wheel_u)),
            wheel_u_right_m: col(&|s| m(s.right.wheel_u)),
            rail_v_left_m: col(&|s| m(s.left.rail_v)),
            rail_v_right_m: col(&|s| m(s.right.rail_v)),
            jumps: r
                .sweep
                .jumps
                .iter()
                .map(|j| Jump {
                    side: j.side.name().into(),
                    y_m: m(j.y),
                    delta_r_m: pair(j, &|s| m(s.delta_r())),
                    wheel_u_m: pair(j, &|s| m(s.side(j.side).wheel_u)),
                    rail_v_m: pair(j, &|s| m(s.side(j.side).rail_v)),
                    contact_angle_rad: pair(j, &|s| s.side(j.side).contact_angle),
                })
                .collect(),
            conicity: r.conicity.iter().map(|(a, c)| conicity_at(*a, c)).collect(),
            parameters,
            parameters_error,
            report: r,
        },
    )
}

/// One amplitude of a conicity table (`a_mm` in mm) as the views show it.
pub fn conicity_at(a_mm: f64, c: &AmplitudeConicity) -> ConicityAt {
    let m = |x: f64| x * 1e-3;
    match c {
        AmplitudeConicity::Computed(c) => ConicityAt {
            amplitude_m: m(a_mm),
            en15302: finite(c.tan_gamma_e),
            regression: finite(c.regression),
            harmonic: finite(c.harmonic),
            wavelength_m: finite(m(c.wavelength)),
            centre_m: finite(m(c.centre)),
            no_oscillation: false,
            smallest_amplitude_m: None,
            error: None,
        },
        other => ConicityAt {
            amplitude_m: m(a_mm),
            en15302: None,
            regression: None,
            harmonic: None,
            wavelength_m: None,
            centre_m: None,
            no_oscillation: matches!(other, AmplitudeConicity::NoOscillation { .. }),
            smallest_amplitude_m: match other {
                AmplitudeConicity::NoOscillation { smallest_mm, .. } => finite(m(*smallest_mm)),
                _ => None,
            },
            error: other.reason().map(str::to_string),
        },
    }
}
