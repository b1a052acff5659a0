//! `rail contact`: the contact geometry of a wheel/rail pair, from one call
//! to [`contact_report`] (its JSON and arrays: `crate::jobs::contact`; its
//! text, CSV and model-parameter lines: `crate::report::contact`; its
//! plots: `crate::report::figures::contact`).
//!
//! # Linear parameters for the models
//!
//! At the amplitude `A` of the request, by harmonic linearisation (the first
//! Fourier coefficient of the function over `y = y0 + A sin(theta)`, as for
//! `tan(gamma_e)` in [`super::conicity`]), with `l0` half the distance
//! between the nominal rolling circles:
//!
//! * `lambda_e`: EN 15302 equivalent conicity (kinematic integration);
//! * `sigma`: roll coefficient, `phi = -sigma y / l0` (roll positive right
//!   side down, `y` positive right); Garg & Dukkipati's `phi_w = sigma y_w /
//!   a` in their orientation, `sigma = lambda` for cones on knife-edge rails;
//! * `epsilon`: contact-angle parameter, `delta_R - delta_L = 2 epsilon y / l0`
//!   (Garg & Dukkipati's `delta_L,R = delta0 -+ epsilon y / a` in this
//!   orientation);
//! * `delta_0`: the contact angle of the centred wheelset (mean of both);
//! * `k_grav_per_load`: gravitational stiffness per axle load, `F_y / W =
//!   k y`, from virtual work on the rigid, frictionless contact: holding the
//!   loaded wheelset at `y` takes `F_y = W d(rise)/dy`, `rise` being the axle
//!   lift `-(z_axle(y) - z_axle(0))`.

use super::conicity::ConicityError;
use super::conicity::{equivalent_conicity, first_harmonic, Conicity, DeltaR};
use super::geometry::{ContactGeometry, ContactState, ContactSweep, RollMode, TrackGeometry, WheelsetGeometry};
use super::read::{load, ProfileOptions};
use super::{Profile, ProfileKind};
use std::path::PathBuf;

/// What `rail contact` computes (lengths in mm, angles in rad).
#[derive(Clone, Debug)]
pub struct ContactRequest {
    /// Wheel profile of both sides: built-in name or file.
    pub wheel: String,
    /// Rail profile of both sides: built-in name or file.
    pub rail: String,
    /// Another wheel profile on one side, `[left, right]` (EN 15302 case
    /// E9: a different profile on each wheel).
    pub side_wheel: [Option<String>; 2],
    /// Another rail profile on one side, `[left, right]`.
    pub side_rail: [Option<String>; 2],
    /// How the roll is found (the EN 15302 Annex E reference holds it at zero).
    pub roll: RollMode,
    /// Folder for relative profile paths.
    pub base: Option<PathBuf>,
    /// How profiles are read.
    pub profile: ProfileOptions,
    /// Gauge, its measuring height, rail inclination.
    pub track: TrackGeometry,
    /// Flange-back distance and position, nominal radii.
    pub wheelset: WheelsetGeometry,
    /// Lateral shifts from `-shift` to `+shift`, mm.
    pub shift: f64,
    /// Number of shifts.
    pub points: usize,
    /// Amplitude of the model parameters, mm.
    pub amplitude: f64,
    /// Amplitudes of the conicity table, mm.
    pub amplitudes: Vec<f64>,
}

impl Default for ContactRequest {
    /// The Manchester benchmark pair on its track, +-12 mm in 2001 shifts,
    /// conicity at 1-6 mm, parameters at 3 mm.
    fn default() -> Self {
        ContactRequest {
            wheel: "s1002".into(),
            rail: "uic60".into(),
            side_wheel: [None, None],
            side_rail: [None, None],
            roll: RollMode::Equilibrium,
            base: None,
            profile: ProfileOptions::default(),
            track: TrackGeometry::default(),
            wheelset: WheelsetGeometry::default(),
            shift: 12.0,
            points: 2001,
            amplitude: 3.0,
            amplitudes: vec![1.0, 2.0, 3.0, 4.0, 5.0, 6.0],
        }
    }
}

/// Linear parameters at one amplitude (see the module documentation).
#[derive(Clone, Debug, PartialEq)]
pub struct LinearParameters {
    /// Amplitude, mm.
    pub amplitude: f64,
    /// EN 15302 equivalent conicity, with the regression and harmonic values.
    pub conicity: Conicity,
    /// Roll coefficient `sigma`.
    pub sigma: f64,
    /// Contact-angle parameter `epsilon`.
    pub epsilon: f64,
    /// Contact angle of the centred wheelset, rad.
    pub delta_0: f64,
    /// Gravitational stiffness per axle load, 1/m.
    pub k_grav_per_load: f64,
    /// Half the distance between the nominal rolling circles, mm.
    pub l0: f64,
    /// Mean nominal rolling radius, mm.
    pub r0: f64,
}

/// The conicity of one amplitude: computed, or why not.
#[derive(Clone, Debug, PartialEq)]
pub enum AmplitudeConicity {
    /// The three values.
    Computed(Conicity),
    /// There is no kinematic oscillation of this amplitude (a flat or
    /// falling `Delta r` at the centre; EN 15302 Annex E reports 0):
    /// the smallest amplitude that has one [mm], and the reason.
    NoOscillation {
        /// Smallest amplitude of an oscillation about the centre, mm.
        smallest_mm: f64,
        /// The message.
        reason: String,
    },
    /// Not computed (e.g. the amplitude leaves the lateral range): the reason.
    Failed(String),
}

impl AmplitudeConicity {
    fn of(r: Result<Conicity, ConicityError>) -> AmplitudeConicity {
        match r {
            Ok(c) => AmplitudeConicity::Computed(c),
            Err(e @ ConicityError::NoOscillation { smallest, .. }) => {
                AmplitudeConicity::NoOscillation { smallest_mm: smallest, reason: e.to_string() }
            }
            Err(e) => AmplitudeConicity::Failed(e.to_string()),
        }
    }

    /// The values, if computed.
    pub fn computed(&self) -> Option<&Conicity> {
        match self {
            AmplitudeConicity::Computed(c) => Some(c),
            _ => None,
        }
    }

    /// Why there are no values, if there are none.
    pub fn reason(&self) -> Option<&str> {
        match self {
            AmplitudeConicity::Computed(_) => None,
            AmplitudeConicity::NoOscillation { reason, .. } | AmplitudeConicity::Failed(reason) => Some(reason),
        }
    }
}

/// Everything `rail contact` prints and plots.
#[derive(Clone, Debug)]
pub struct ContactReport {
    /// The request.
    pub request: ContactRequest,
    /// Wheel profiles as read, `[left, right]`.
    pub wheels: [Profile; 2],
    /// Rail profiles as read, `[left, right]`.
    pub rails: [Profile; 2],
    /// The placed geometry.
    pub geometry: ContactGeometry,
    /// The states over the shifts, with the jumps.
    pub sweep: ContactSweep,
    /// `tan(gamma_e)` at the requested amplitudes, each computed on its
    /// own: one amplitude without an oscillation or out of range does not
    /// stop the others.
    pub conicity: Vec<(f64, AmplitudeConicity)>,
    /// Parameters at the request's amplitude, or why there are none (no
    /// kinematic oscillation of that amplitude).
    pub parameters: Result<LinearParameters, String>,
}

/// Computes the contact geometry, the conicity table and the linear
/// parameters of a wheel/rail pair (different profiles and radii per side
/// where the request gives them).
pub fn contact_report(req: &ContactRequest) -> Result<ContactReport, String> {
    if !(req.shift > 0.0 && req.shift <= 40.0) {
        return Err(format!("the lateral range must be in (0, 40] mm, got {} mm", req.shift));
    }
    if req.points < 11 || req.points > 200_001 {
        return Err(format!("the number of shifts must be 11..200001, got {}", req.points));
    }
    if !(req.amplitude > 0.0) {
        return Err(format!("the amplitude must be positive, got {} mm", req.amplitude));
    }
    if let Some(a) = req.amplitudes.iter().find(|a| !(a.is_finite() && **a > 0.0)) {
        return Err(format!("the amplitudes must be positive, got {a} mm"));
    }
    let base = req.base.as_deref();
    let read = |name: &str, kind| load(name, base, Some(kind), &req.profile).map_err(|e| e.to_string());
    let both_w = read(&req.wheel, ProfileKind::Wheel)?;
    let both_r = read(&req.rail, ProfileKind::Rail)?;
    let side = |over: &Option<String>, both: &Profile, kind| match over {
        Some(n) => read(n, kind),
        None => Ok(both.clone()),
    };
    let wheels = [
        side(&req.side_wheel[0], &both_w, ProfileKind::Wheel)?,
        side(&req.side_wheel[1], &both_w, ProfileKind::Wheel)?,
    ];
    let rails =
        [side(&req.side_rail[0], &both_r, ProfileKind::Rail)?, side(&req.side_rail[1], &both_r, ProfileKind::Rail)?];
    let mut geometry =
        ContactGeometry::new([&wheels[0], &wheels[1]], [&rails[0], &rails[1]], &req.track, &req.wheelset)
            .map_err(|e| e.to_string())?;
    geometry.options.roll = req.roll;
    let ys: Vec<f64> =
        (0..req.points).map(|i| -req.shift + 2.0 * req.shift * i as f64 / (req.points - 1) as f64).collect();
    let sweep = geometry.sweep(&ys).map_err(|e| e.to_string())?;
    let dr = DeltaR::new(&sweep.samples(|s| s.delta_r())).map_err(|e| e.to_string())?;
    let conicity = conicity_table(&geometry, &dr, &req.amplitudes);
    let parameters = linear_parameters(&geometry, &sweep, &dr, req.amplitude);
    Ok(ContactReport { request: req.clone(), wheels, rails, geometry, sweep, conicity, parameters })
}

/// The EN 15302 conicity of `dr` (of `geometry`) at each amplitude (mm):
/// computed, or why not for that amplitude alone.
pub fn conicity_table(geometry: &ContactGeometry, dr: &DeltaR, amplitudes: &[f64]) -> Vec<(f64, AmplitudeConicity)> {
    let r0 = 0.5 * (geometry.nominal_radius()[0] + geometry.nominal_radius()[1]);
    let l0 = geometry.half_contact_spacing();
    amplitudes.iter().map(|&a| (a, AmplitudeConicity::of(equivalent_conicity(dr, r0, l0, a)))).collect()
}

/// The conicity table of a placed pair over `rail contact`'s default
/// sweep (+-12 mm in 2001 shifts, [`ContactRequest::default`]).
pub fn pair_conicity(geometry: &ContactGeometry, amplitudes: &[f64]) -> Result<Vec<(f64, AmplitudeConicity)>, String> {
    let d = ContactRequest::default();
    let ys: Vec<f64> = (0..d.points).map(|i| -d.shift + 2.0 * d.shift * i as f64 / (d.points - 1) as f64).collect();
    let sweep = geometry.sweep(&ys).map_err(|e| e.to_string())?;
    let dr = DeltaR::new(&sweep.samples(|s| s.delta_r())).map_err(|e| e.to_string())?;
    Ok(conicity_table(geometry, &dr, amplitudes))
}

/// The linear parameters at amplitude `a` (mm, module docs).
fn linear_parameters(
    geometry: &ContactGeometry,
    sweep: &ContactSweep,
    dr: &DeltaR,
    a: f64,
) -> Result<LinearParameters, String> {
    let r0 = 0.5 * (geometry.nominal_radius()[0] + geometry.nominal_radius()[1]);
    let l0 = geometry.half_contact_spacing();
    let main = equivalent_conicity(dr, r0, l0, a).map_err(|e| format!("amplitude {a} mm: {e}"))?;
    let y0 = main.centre;
    let harm = |f: &dyn Fn(&ContactState) -> f64| -> Result<f64, String> {
        let d = DeltaR::new(&sweep.samples(f)).map_err(|e| e.to_string())?;
        first_harmonic(&d, y0, a).ok_or_else(|| format!("amplitude {a} mm leaves the lateral range"))
    };
    let sigma = -l0 * harm(&|s| s.roll)? / a;
    let epsilon = l0 * harm(&|s| s.contact_angle_difference())? / (2.0 * a);
    let centre = geometry.solve(y0).map_err(|e| e.to_string())?;
    let delta_0 = 0.5 * (centre.left.contact_angle + centre.right.contact_angle);
    // d(rise)/dy between neighbouring samples, at their midpoints (1/1).
    let ordered = sweep.ordered_states();
    let slope: Vec<(f64, f64)> = ordered
        .windows(2)
        .filter(|w| w[1].y - w[0].y > 1e-6)
        .map(|w| (0.5 * (w[0].y + w[1].y), -(w[1].axle_z - w[0].axle_z) / (w[1].y - w[0].y)))
        .collect();
    let ds = DeltaR::new(&slope).map_err(|e| e.to_string())?;
    let k_grav_per_load = first_harmonic(&ds, y0, a).ok_or("amplitude leaves the lateral range")? / a * 1000.0;
    Ok(LinearParameters { amplitude: a, conicity: main, sigma, epsilon, delta_0, k_grav_per_load, l0, r0 })
}

impl ContactReport {
    /// `s1002` or `A (left) / B (right)` when the sides differ.
    pub fn pair_name(p: &[Profile; 2]) -> String {
        if p[0].name == p[1].name && p[0].source == p[1].source {
            p[0].name.clone()
        } else {
            format!("{} (left) / {} (right)", p[0].name, p[1].name)
        }
    }
}
