//! `rail.contact`: the profile contact geometry of `rail contact`
//! (`rail_core::inputs::profile::report::contact_report`) as numpy arrays.
//! The library works in mm; the package is SI, so every length is
//! returned in m (the library's mm value divided by 1000) and angles in rad.

use crate::{to_dict, RailError, Spec};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use rail_core::export::Arrays;
use rail_core::inputs::profile::geometry::ContactState;
use rail_core::inputs::profile::read::{load, ProfileError as IrProfileError};
use rail_core::inputs::profile::report::{contact_report, ContactReport, ContactRequest};
use rail_core::inputs::profile::{builtin_names, ProfileKind, ProfileOptions, TrackGeometry, WheelsetGeometry};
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

/// The request of `rail contact` from the keyword arguments (the CLI's
/// defaults where None).
#[allow(clippy::too_many_arguments)]
fn request(
    wheel: &str,
    rail: &str,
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
    unit: Option<&Spec>,
) -> PyResult<ContactRequest> {
    let profile = ProfileOptions {
        length_unit_mm: unit.map(|u| mm("unit", Some(u), "")).transpose()?,
        mirror_y,
        smoothing,
        rail_cant: angle("rail_cant", rail_cant, None)?,
        ..ProfileOptions::default()
    };
    let r = mm("radius", radius, "460mm")?;
    let defaults = ContactRequest::default();
    Ok(ContactRequest {
        wheel: wheel.to_string(),
        rail: rail.to_string(),
        side_wheel: defaults.side_wheel,
        side_rail: defaults.side_rail,
        roll: defaults.roll,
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
            nominal_radius: [r, r],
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

/// The report as arrays: lengths in m (mm / 1000), angles in rad.
fn arrays(r: &ContactReport) -> Arrays {
    let m = |x: f64| x / 1000.0;
    let st = r.sweep.ordered_states();
    let col = |f: &dyn Fn(&ContactState) -> f64| st.iter().map(|s| f(s)).collect::<Vec<f64>>();
    let mut a = Arrays::new();
    a.text("wheel", &r.wheels[1].name)
        .text("rail", &r.rails[1].name)
        .text("wheel_source", &r.wheels[1].source)
        .text("rail_source", &r.rails[1].source);
    let notes: Vec<&String> = r.wheels[1].notes.iter().chain(&r.rails[1].notes).chain(&r.geometry.notes).collect();
    a.texts("notes", &notes);
    let t = &r.request.track;
    a.scalar("gauge_m", m(t.gauge))
        .scalar("gauge_height_m", m(t.gauge_height))
        .scalar("inclination", t.inclination.tan());
    a.vector("nominal_radius_m", &r.geometry.nominal_radius().map(m));
    // The states over the shifts, the jumps' two sides included.
    a.vector("y_m", &col(&|s| m(s.y)))
        .vector("delta_r_m", &col(&|s| m(s.delta_r())))
        .vector("roll_rad", &col(&|s| s.roll))
        .vector("axle_z_m", &col(&|s| m(s.axle_z)))
        .vector("contact_angle_left_rad", &col(&|s| s.left.contact_angle))
        .vector("contact_angle_right_rad", &col(&|s| s.right.contact_angle))
        .vector("wheel_u_left_m", &col(&|s| m(s.left.wheel_u)))
        .vector("wheel_u_right_m", &col(&|s| m(s.right.wheel_u)))
        .vector("rail_v_left_m", &col(&|s| m(s.left.rail_v)))
        .vector("rail_v_right_m", &col(&|s| m(s.right.rail_v)));
    let j = &r.sweep.jumps;
    let jc =
        |f: &dyn Fn(&rail_core::inputs::profile::geometry::ContactJump) -> f64| j.iter().map(f).collect::<Vec<_>>();
    a.texts("jump_side", &j.iter().map(|j| j.side.name()).collect::<Vec<_>>())
        .vector("jump_y_m", &jc(&|j| m(j.y)))
        .vector("jump_delta_r_before_m", &jc(&|j| m(j.before.delta_r())))
        .vector("jump_delta_r_after_m", &jc(&|j| m(j.after.delta_r())))
        .vector("jump_wheel_u_before_m", &jc(&|j| m(j.before.side(j.side).wheel_u)))
        .vector("jump_wheel_u_after_m", &jc(&|j| m(j.after.side(j.side).wheel_u)))
        .vector("jump_rail_v_before_m", &jc(&|j| m(j.before.side(j.side).rail_v)))
        .vector("jump_rail_v_after_m", &jc(&|j| m(j.after.side(j.side).rail_v)))
        .vector("jump_contact_angle_before_rad", &jc(&|j| j.before.side(j.side).contact_angle))
        .vector("jump_contact_angle_after_rad", &jc(&|j| j.after.side(j.side).contact_angle));
    // Conicity per amplitude by each method; NaN (and the reason in
    // `conicity_errors`) where the amplitude leaves the lateral range.
    let cc = |f: &dyn Fn(&rail_core::inputs::profile::conicity::Conicity) -> f64| {
        r.conicity.iter().map(|(_, c)| c.computed().map_or(f64::NAN, f)).collect::<Vec<_>>()
    };
    a.vector("amplitudes_m", &r.conicity.iter().map(|(x, _)| m(*x)).collect::<Vec<_>>())
        .vector("conicity_en15302", &cc(&|c| c.tan_gamma_e))
        .vector("conicity_regression", &cc(&|c| c.regression))
        .vector("conicity_harmonic", &cc(&|c| c.harmonic))
        .vector("wavelength_m", &cc(&|c| m(c.wavelength)))
        .vector("conicity_centre_m", &cc(&|c| m(c.centre)))
        .texts(
            "conicity_errors",
            &r.conicity.iter().map(|(_, c)| c.reason().unwrap_or_default().to_string()).collect::<Vec<_>>(),
        );
    let Ok(p) = &r.parameters else {
        return a;
    };
    a.scalar("amplitude_m", m(p.amplitude))
        .scalar("lambda_e", p.conicity.tan_gamma_e)
        .scalar("lambda_e_regression", p.conicity.regression)
        .scalar("lambda_e_harmonic", p.conicity.harmonic)
        .scalar("sigma", p.sigma)
        .scalar("epsilon", p.epsilon)
        .scalar("delta_0_rad", p.delta_0)
        .scalar("k_grav_per_load_per_m", p.k_grav_per_load)
        .scalar("l0_m", m(p.l0))
        .scalar("r0_m", m(p.r0));
    a
}

/// Wheel-rail contact geometry of a symmetric wheelset on its track, as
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
/// length unit of two-column files (default mm).
///
/// Returns a dict, lengths in m and angles in rad: `y_m`, `delta_r_m`,
/// `roll_rad`, `axle_z_m`, `contact_angle_left_rad`,
/// `contact_angle_right_rad`, `wheel_u_*_m`, `rail_v_*_m` (one per shift);
/// `jump_side`, `jump_y_m`, `jump_*_before/after_*`; `amplitudes_m`,
/// `conicity_en15302`, `conicity_regression`, `conicity_harmonic`,
/// `wavelength_m`, `conicity_centre_m`, `conicity_errors`; `lambda_e`,
/// `sigma`, `epsilon`, `delta_0_rad`, `k_grav_per_load_per_m`, `l0_m`,
/// `r0_m` at `amplitude_m`. Raises `rail.ProfileError` (with file, line,
/// column) for a profile that cannot be read, `rail.RailError` otherwise.
#[pyfunction]
#[allow(clippy::too_many_arguments)]
#[pyo3(signature = (wheel = "s1002", rail = "uic60", gauge = None, gauge_height = None, inclination = None, rail_cant = None, back_to_back = None, flange_back = None, radius = None, amplitude = None, amplitudes = None, shift = None, points = 2001, smoothing = 0.0, mirror_y = false, unit = None))]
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
) -> PyResult<Bound<'py, PyDict>> {
    let req = request(
        wheel,
        rail,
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
        unit.as_ref(),
    )?;
    let report = py.detach(|| contact_report(&req));
    match report {
        Ok(r) => to_dict(py, &arrays(&r)),
        Err(msg) => {
            // contact_report gives the message only; a profile that does
            // not load is read again for its structured error (file, line, column).
            for (name, kind) in [(&req.wheel, ProfileKind::Wheel), (&req.rail, ProfileKind::Rail)] {
                if let Err(e) = load(name, None, Some(kind), &req.profile) {
                    return Err(profile_err(&e));
                }
            }
            Err(RailError::new_err(msg))
        }
    }
}

/// Names of the built-in wheel and rail profiles.
#[pyfunction]
pub(crate) fn profile_names() -> Vec<&'static str> {
    builtin_names()
}
