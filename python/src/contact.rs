//! `rail.contact`: the profile contact geometry of `rail contact --json`
//! (`rail_core::jobs::contact`, SI: lengths in m, angles in rad) as a dict.

use crate::{to_dict, RailError, Spec};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use rail_core::inputs::profile::read::{load, ProfileError as IrProfileError};
use rail_core::inputs::profile::report::ContactRequest;
use rail_core::inputs::profile::{
    builtin_names, ProfileKind, ProfileOptions, RollMode, TrackGeometry, WheelsetGeometry,
};
use rail_core::units::{parse_length, parse_ratio};

pyo3::create_exception!(
    rail,
    ProfileError,
    pyo3::exceptions::PyValueError,
    "An error in a wheel or rail profile (a file that cannot be read, a bad line, an unknown built-in name). \
     Attributes: `file` (None for a name that is neither a file nor a built-in), `line`, `column` (1-based; \
     None when the error is not tied to a place in the file) and `message` (without the place)."
);

/// A length in mm as the CLI reads it: a string with a unit through
/// `parse_length` (as `rail contact` does), a number in m.
fn mm(what: &str, v: Option<&Spec>, default: &str) -> PyResult<f64> {
    let m = match v {
        None => parse_length(default),
        Some(Spec::Text(s)) => parse_length(s),
        Some(Spec::Si(x)) => Ok(*x),
    }
    .map_err(|e| RailError::new_err(format!("{what}: {e}")))?;
    Ok(m * 1000.0)
}

/// An inclination in rad: a slope string (`1:40`) or a number (the slope, tan).
fn angle(what: &str, v: Option<&Spec>, default: Option<&str>) -> PyResult<Option<f64>> {
    let slope = match (v, default) {
        (None, None) => return Ok(None),
        (None, Some(d)) => parse_ratio(d),
        (Some(Spec::Text(s)), _) => parse_ratio(s),
        (Some(Spec::Si(x)), _) => Ok(*x),
    }
    .map_err(|e| RailError::new_err(format!("{what}: {e}")))?;
    Ok(Some(slope.atan()))
}

/// The profile error with its place, as a `rail.ProfileError`.
fn profile_err(e: &IrProfileError) -> PyErr {
    let (file, line, column, message) = match e {
        IrProfileError::At { file, line, column, message } => {
            (Some(file.clone()), Some(*line), Some(*column), message.clone())
        }
        IrProfileError::File { file, message } => (Some(file.clone()), None, None, message.clone()),
        IrProfileError::General(m) => {
            (None, None, None, format!("{m} (built-in profiles: {})", builtin_names().join(", ")))
        }
    };
    let text = match (&file, line, column) {
        (Some(f), Some(l), Some(c)) => format!("{f}:{l}:{c}: {message}"),
        (Some(f), _, _) => format!("{f}: {message}"),
        _ => message.clone(),
    };
    Python::attach(|py| {
        let err = ProfileError::new_err(text);
        let v = err.value(py);
        let set = || -> PyResult<()> {
            v.setattr("file", file)?;
            v.setattr("line", line)?;
            v.setattr("column", column)?;
            v.setattr("message", message)
        };
        match set() {
            Ok(()) => err,
            Err(other) => other,
        }
    })
}

/// The profiles and radii of one side that differ from both sides'
/// (`--left-wheel`, `--right-rail`, `--left-radius`, ... of the CLI).
struct Sides<'a> {
    wheel: [Option<&'a str>; 2],
    rail: [Option<&'a str>; 2],
    radius: [Option<&'a Spec>; 2],
}

/// The request of `rail contact` from the keyword arguments (the CLI's
/// defaults where None).
#[allow(clippy::too_many_arguments)]
fn request(
    wheel: &str,
    rail: &str,
    sides: &Sides,
    roll: &str,
    gauge: Option<&Spec>,
    gauge_height: Option<&Spec>,
    inclination: Option<&Spec>,
    rail_cant: Option<&Spec>,
    back_to_back: Option<&Spec>,
    flange_back: Option<&Spec>,
    radius: Option<&Spec>,
    amplitude: Option<&Spec>,
    amplitudes: Option<&[Spec]>,
    shift: Option<&Spec>,
    points: usize,
    smoothing: f64,
    mirror_y: bool,
    mirror_z: bool,
    unit: Option<&Spec>,
) -> PyResult<ContactRequest> {
    let profile = ProfileOptions {
        length_unit_mm: unit.map(|u| mm("unit", Some(u), "")).transpose()?,
        mirror_y,
        mirror_z,
        smoothing,
        rail_cant: angle("rail_cant", rail_cant, None)?,
        ..ProfileOptions::default()
    };
    let r = mm("radius", radius, "460mm")?;
    let side_r = |i: usize, what: &str| sides.radius[i].map_or(Ok(r), |x| mm(what, Some(x), ""));
    let roll = match roll.trim() {
        "equilibrium" => RollMode::Equilibrium,
        "zero" => RollMode::Zero,
        o => return Err(RailError::new_err(format!("roll '{o}': expected 'equilibrium' or 'zero'"))),
    };
    let owned = |s: [Option<&str>; 2]| s.map(|x| x.map(str::to_string));
    let defaults = ContactRequest::default();
    Ok(ContactRequest {
        wheel: wheel.to_string(),
        rail: rail.to_string(),
        side_wheel: owned(sides.wheel),
        side_rail: owned(sides.rail),
        roll,
        base: None,
        profile,
        track: TrackGeometry {
            gauge: mm("gauge", gauge, "1435mm")?,
            gauge_height: mm("gauge_height", gauge_height, "14mm")?,
            inclination: angle("inclination", inclination, Some("1:40"))?.unwrap_or(0.0),
        },
        wheelset: WheelsetGeometry {
            back_to_back: mm("back_to_back", back_to_back, "1360mm")?,
            flange_back: mm("flange_back", flange_back, "-70mm")?,
            nominal_radius: [side_r(0, "left_radius")?, side_r(1, "right_radius")?],
        },
        shift: mm("shift", shift, "12mm")?,
        points,
        amplitude: mm("amplitude", amplitude, "3mm")?,
        amplitudes: match amplitudes {
            None => defaults.amplitudes,
            Some(a) => a.iter().map(|x| mm("amplitudes", Some(x), "")).collect::<PyResult<_>>()?,
        },
    })
}

/// Wheel-rail contact geometry of a wheelset on its track, as
/// `rail contact WHEEL RAIL --json`: the rolling-radius difference, contact
/// angles, roll and contact points over the lateral shifts, the
/// contact-point jumps, the equivalent conicity at each of `amplitudes`
/// (EN 15302 integration, linear regression, harmonic linearisation) and
/// the linear model parameters at `amplitude`.
///
/// `wheel`, `rail`: a built-in profile (`rail.profile_names()`: s1002,
/// uic60, ...) or a file (SIMPACK .prw/.prr, or two-column `y z` text/CSV).
/// Lengths are numbers in m or strings with a unit (`"1435mm"`), read as
/// the CLI reads them; None takes the CLI's default: gauge 1435mm at
/// gauge_height 14mm, back_to_back 1360mm, flange_back -70mm, radius
/// 460mm, amplitude 3mm, shift 12mm (shifts from -shift to +shift in
/// `points` steps), amplitudes 1..6 mm. `inclination` and `rail_cant`:
/// a slope (0.025) or a string (`"1:40"`, the default inclination).
/// `smoothing`: spline parameter [mm^3] for measured profiles. `unit`: the
/// length unit of two-column files (default mm). `left_wheel`,
/// `right_wheel`, `left_rail`, `right_rail`, `left_radius`, `right_radius`:
/// another profile or nominal radius on one side (EN 15302 cases E5-E9).
/// `roll`: `"equilibrium"` (solved, both wheels touch) or `"zero"` (held:
/// the EN 15302 Annex E reference convention). `mirror_z`: profile files
/// with z upwards (the EN 15302 reference profiles).
///
/// Returns the dict of `rail contact --json` (SI: lengths in m, angles in
/// rad): `y_m`, `delta_r_m`, `roll_rad`, `axle_z_m`,
/// `contact_angle_left_rad`, `contact_angle_right_rad`, `wheel_u_*_m`,
/// `rail_v_*_m` (one per shift); `jumps` (`side`, `y_m`, `delta_r_m`, ...:
/// before and after); `conicity` (`amplitude_m`, `en15302`, `regression`,
/// `harmonic`, `wavelength_m`, `centre_m`, `no_oscillation`,
/// `smallest_amplitude_m`, `error`; NaN where an amplitude has none);
/// `parameters` (`lambda_e`, `sigma`, `epsilon`, `delta_0_rad`,
/// `k_grav_per_load_per_m`, `l0_m`, `r0_m` at `amplitude_m`; None with
/// `parameters_error` when that amplitude has no kinematic oscillation);
/// `left`, `right` (each side's profiles and sources), `roll`. Raises
/// `rail.ProfileError` (with file, line, column) for a profile that cannot
/// be read, `rail.RailError` otherwise.
#[pyfunction]
#[allow(clippy::too_many_arguments)]
#[pyo3(signature = (wheel = "s1002", rail = "uic60", gauge = None, gauge_height = None, inclination = None, rail_cant = None, back_to_back = None, flange_back = None, radius = None, amplitude = None, amplitudes = None, shift = None, points = 2001, smoothing = 0.0, mirror_y = false, unit = None, left_wheel = None, right_wheel = None, left_rail = None, right_rail = None, left_radius = None, right_radius = None, roll = "equilibrium", mirror_z = false))]
pub(crate) fn contact<'py>(
    py: Python<'py>,
    wheel: &str,
    rail: &str,
    gauge: Option<Spec>,
    gauge_height: Option<Spec>,
    inclination: Option<Spec>,
    rail_cant: Option<Spec>,
    back_to_back: Option<Spec>,
    flange_back: Option<Spec>,
    radius: Option<Spec>,
    amplitude: Option<Spec>,
    amplitudes: Option<Vec<Spec>>,
    shift: Option<Spec>,
    points: usize,
    smoothing: f64,
    mirror_y: bool,
    unit: Option<Spec>,
    left_wheel: Option<&str>,
    right_wheel: Option<&str>,
    left_rail: Option<&str>,
    right_rail: Option<&str>,
    left_radius: Option<Spec>,
    right_radius: Option<Spec>,
    roll: &str,
    mirror_z: bool,
) -> PyResult<Bound<'py, PyDict>> {
    let sides = Sides {
        wheel: [left_wheel, right_wheel],
        rail: [left_rail, right_rail],
        radius: [left_radius.as_ref(), right_radius.as_ref()],
    };
    let req = request(
        wheel,
        rail,
        &sides,
        roll,
        gauge.as_ref(),
        gauge_height.as_ref(),
        inclination.as_ref(),
        rail_cant.as_ref(),
        back_to_back.as_ref(),
        flange_back.as_ref(),
        radius.as_ref(),
        amplitude.as_ref(),
        amplitudes.as_deref(),
        shift.as_ref(),
        points,
        smoothing,
        mirror_y,
        mirror_z,
        unit.as_ref(),
    )?;
    let report = py.detach(|| rail_core::jobs::contact::run(&req));
    match report {
        Ok(r) => to_dict(py, &r),
        Err(msg) => {
            // contact_report gives the message only; a profile that does
            // not load is read again for its structured error (file, line, column).
            let named = [(Some(&req.wheel), ProfileKind::Wheel), (Some(&req.rail), ProfileKind::Rail)]
                .into_iter()
                .chain(req.side_wheel.iter().map(|w| (w.as_ref(), ProfileKind::Wheel)))
                .chain(req.side_rail.iter().map(|r| (r.as_ref(), ProfileKind::Rail)));
            for (name, kind) in named.filter_map(|(n, k)| n.map(|n| (n, k))) {
                if let Err(e) = load(name, None, Some(kind), &req.profile) {
                    return Err(profile_err(&e));
                }
            }
            Err(RailError::new_err(msg.to_string()))
        }
    }
}

/// Names of the built-in wheel and rail profiles.
#[pyfunction]
pub(crate) fn profile_names() -> Vec<&'static str> {
    builtin_names()
}
