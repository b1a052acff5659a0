//! `rail curving`: the steady-state curving of a model over a table of
//! radii and speeds (docs/curving.md), one result for every view.
//!
//! Each radius is a continuation in speed (each speed from the previous
//! one's equilibrium, the first from straight track by continuation in
//! curvature); the radii run in parallel (rayon). A point without an
//! equilibrium is an entry with its error, the others are still computed.

use super::{finish, About, JobError};
use crate::analysis::curving::vehicle::{laws_of, Vehicle};
use crate::analysis::curving::{self, Conditions, CurvingState, Equilibrium, Limits, Newton};
use crate::analysis::wheelrail::linear::LinearFlange;
use crate::assemble::Assembler;
use rayon::prelude::*;
use serde::Serialize;

/// What `rail curving` computes.
#[derive(Clone, Debug)]
pub struct CurvingJob<'a> {
    /// The model.
    pub asm: &'a Assembler,
    /// Its parameter values.
    pub params: &'a [f64],
    /// Curve radii [m] (> 0).
    pub radii_m: Vec<f64>,
    /// `true` for curves to the right (+y).
    pub right: bool,
    /// Cant, the outer rail's height above the inner [m].
    pub cant_m: f64,
    /// Gauge widening [m].
    pub gauge_widening_m: f64,
    /// The cant base [m]; `None`: the model's rail-head distance `2 l_0`.
    pub cant_base_m: Option<f64>,
    /// Speeds [m/s] (> 0), ascending.
    pub speeds_m_s: Vec<f64>,
    /// Friction coefficient of the creep saturation; `None`: linear creep.
    pub mu: Option<f64>,
    /// A flange for every wheelset (replacing the model's), if given.
    pub flange: Option<LinearFlange>,
    /// Nadal's friction and Prud'homme's factor.
    pub limits: Limits,
    /// Newton's settings.
    pub newton: Newton,
}

/// One (radius, speed) of the table.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct CurvingPoint {
    /// Radius [m].
    pub radius_m: f64,
    /// Speed [m/s].
    pub speed_m_s: f64,
    /// The indices at the equilibrium; `None` when there is none.
    pub state: Option<CurvingState>,
    /// Why there is no equilibrium.
    pub error: Option<String>,
}

/// The result of [`curving`].
#[derive(Clone, Debug, Serialize)]
pub struct CurvingResult {
    /// Model, provenance (the contact laws, the cant base), notes (what the
    /// numbers mean and leave out) and warnings (points without an
    /// equilibrium, indices beyond their limits).
    #[serde(flatten)]
    pub about: About,
    /// The wheel-rail law of each wheelset (provenance).
    pub contact: Vec<String>,
    /// Curve direction, `right` or `left`.
    pub direction: &'static str,
    /// Cant [m].
    pub cant_m: f64,
    /// Gauge widening [m].
    pub gauge_widening_m: f64,
    /// The cant base [m] and where it comes from.
    pub cant_base_m: f64,
    /// See `cant_base_m`.
    pub cant_base_source: String,
    /// The balance speed of each radius [m/s] (`sqrt(g R tan theta)`; 0 without cant).
    pub balance_speed_m_s: Vec<f64>,
    /// Radii [m] and speeds [m/s] of the table.
    pub radii_m: Vec<f64>,
    /// See `radii_m`.
    pub speeds_m_s: Vec<f64>,
    /// Nadal's friction and Prud'homme's factor.
    pub limits: Limits,
    /// The table, radius-major: `points[i * speeds + j]`.
    pub points: Vec<CurvingPoint>,
}

fn finite_state(s: &CurvingState) -> Result<(), String> {
    let mut bad = Vec::new();
    let mut check = |x: f64, what: &str| {
        if !x.is_finite() {
            bad.push(format!("{what} = {x}"));
        }
    };
    check(s.cant_deficiency_m, "cant deficiency");
    check(s.track_plane_acceleration_m_s2, "track-plane acceleration");
    check(s.max_sum_y_ratio, "Sum Y ratio");
    check(s.max_y_over_q, "Y/Q");
    check(s.residual_n, "residual");
    if let Some(a) = s.car_body_acceleration_m_s2 {
        check(a, "car body acceleration");
    }
    for w in &s.wheelsets {
        check(w.lateral_position_m, "lateral position");
        check(w.angle_of_attack_rad, "angle of attack");
        check(w.sum_y_n, "Sum Y");
        for wh in &w.wheels {
            check(wh.y_n, "Y");
            check(wh.q_n, "Q");
            check(wh.wear_number_n, "T gamma");
            for c in wh.creep_force_n.iter().chain(&wh.creepage) {
                check(*c, "creep");
            }
        }
    }
    if bad.is_empty() {
        Ok(())
    } else {
        Err(format!("non-finite indices: {}", bad.join(", ")))
    }
}

/// The curving table of `job` (module docs).
pub fn curving(job: &CurvingJob) -> Result<CurvingResult, JobError> {
    let model = &job.asm.model;
    if job.radii_m.is_empty() || job.speeds_m_s.is_empty() {
        return Err(JobError::Spec("curving needs at least one radius and one speed".into()));
    }
    for r in &job.radii_m {
        if !(r.is_finite() && *r > 0.0) {
            return Err(JobError::Spec(format!("radius {r} m: expected a finite radius > 0")));
        }
    }
    for w in job.speeds_m_s.windows(2) {
        if !(w[1] > w[0]) {
            return Err(JobError::Spec(format!("speeds must be strictly increasing ({} then {} m/s)", w[0], w[1])));
        }
    }
    for v in &job.speeds_m_s {
        crate::model::Model::check_speed(*v)?;
    }
    let veh = Vehicle::new(job.asm, job.params, laws_of(model, job.params, job.mu, job.flange)?)?;
    let (base, base_source) = match (job.cant_base_m, veh.rail_head_distance_m()) {
        (Some(b), _) => (b, "given".to_string()),
        (None, Some(b)) => (b, format!("the model's rail-head distance 2 l_0 = {b} m (the first [[wheelset]])")),
        (None, None) => (1.5, "1500 mm (EN 13803, standard gauge)".to_string()),
    };
    if !(job.cant_m >= 0.0 && job.cant_m < base) {
        return Err(JobError::Spec(format!("cant {} m: expected 0 <= cant < the cant base {base} m", job.cant_m)));
    }
    let contact: Vec<String> = veh.wheelsets.iter().map(|w| format!("{}: {}", w.name, w.law.name())).collect();
    let theta = (job.cant_m / base).asin();
    let balance: Vec<f64> = job.radii_m.iter().map(|r| (curving::vehicle::G * theta.tan() * r).sqrt()).collect();
    // One vehicle for every radius: a WheelRail is Send + Sync and the
    // solver only reads it, so a profile pair's contact table is built once.
    let veh = &veh;
    let rows: Vec<Result<Vec<CurvingPoint>, String>> = job
        .radii_m
        .par_iter()
        .map(|&r| {
            let mut prev: Option<Equilibrium> = None;
            let mut out = Vec::with_capacity(job.speeds_m_s.len());
            for &v in &job.speeds_m_s {
                let mut c = Conditions::curve(r, job.right, job.cant_m, base, v);
                c.gauge_widening_m = job.gauge_widening_m;
                let solved = curving::solve(veh, &c, prev.as_ref(), &job.newton)
                    .or_else(|_| curving::solve(veh, &c, None, &job.newton));
                match solved {
                    Ok(eq) => {
                        let st = curving::state(veh, &eq, job.cant_m, base, &job.limits).map_err(|e| e.to_string())?;
                        finite_state(&st).map_err(|m| format!("R = {r} m, {:.1} km/h: {m}", v * 3.6))?;
                        out.push(CurvingPoint { radius_m: r, speed_m_s: v, state: Some(st), error: None });
                        prev = Some(eq);
                    }
                    Err(e) => {
                        out.push(CurvingPoint { radius_m: r, speed_m_s: v, state: None, error: Some(e.to_string()) })
                    }
                }
            }
            Ok(out)
        })
        .collect();
    let mut points = Vec::new();
    for r in rows {
        points.extend(r?);
    }
    let mut about = About::of(model);
    for c in &contact {
        about = about.from_(format!("contact {c}"));
    }
    about = about.from_(format!("cant base: {base_source}"));
    let warnings = &mut about.warnings;
    for p in &points {
        match (&p.state, &p.error) {
            (_, Some(e)) => warnings.push(e.clone()),
            (Some(s), None) => {
                // Newton converges to 1e-10 W, below 1e-3 N for any axle load
                // under 10 MN: a larger residual is `Newton::jump_tolerance`'s.
                if s.residual_n > 1e-3 {
                    warnings.push(format!(
                        "R = {} m, {:.1} km/h: equilibrium accepted with a residual of {:.1} N at a point where the \
                         contact forces are not smooth (a second contact point of a profile table appearing or \
                         vanishing inside the Hertz approach, docs/contact-geometry.md); the indices carry that error",
                        p.radius_m,
                        p.speed_m_s * 3.6,
                        s.residual_n
                    ));
                }
                for w in &s.wheelsets {
                    for wh in &w.wheels {
                        if let (Some(lim), Some(yq)) = (wh.nadal_limit, wh.y_over_q) {
                            if yq > lim {
                                warnings.push(format!(
                                    "R = {} m, {:.1} km/h: {} {} wheel Y/Q = {yq:.3} above Nadal's limit {lim:.3}",
                                    p.radius_m,
                                    p.speed_m_s * 3.6,
                                    w.body,
                                    wh.side
                                ));
                            }
                        }
                    }
                    if w.sum_y_ratio > 1.0 {
                        warnings.push(format!(
                            "R = {} m, {:.1} km/h: {} Sum Y = {:.1} kN above Prud'homme's limit {:.1} kN",
                            p.radius_m,
                            p.speed_m_s * 3.6,
                            w.body,
                            w.sum_y_n.abs() / 1e3,
                            w.prudhomme_limit_n / 1e3
                        ));
                    }
                }
            }
            (None, None) => {}
        }
    }
    let notes = &mut about.notes;
    notes.extend([
        "quasi-static equilibrium in a circular curve (docs/curving.md): Newton on the nonlinear equations, continuation in curvature from straight track and in speed along each radius".to_string(),
        "Y: lateral force of the wheel on its rail, positive outwards; Q: its vertical force; Sum Y: the wheelset's net lateral force on the track (+y); angle of attack: yaw relative to the track tangent (nose right positive)".to_string(),
        format!("Nadal: (tan gamma - mu) / (1 + mu tan gamma) with the flange angle gamma and mu = {}; Prud'homme: {} (10 kN + P/3), P the static axle load", job.limits.nadal_mu, job.limits.prudhomme_alpha),
        "the car body's quasi-static lateral acceleration is that of the track plane seen in the car body's own frame (its roll relative to the track included), outwards positive".to_string(),
    ]);
    if job.flange.is_some() && model.wheelsets.iter().any(|e| e.profiles.is_some()) {
        notes.push(
            "--flange-* are not used by the wheelsets with profiles: their flange contact comes from the geometry"
                .into(),
        );
    }
    if job.mu.is_none() && model.wheelsets.iter().any(|e| e.profiles.is_none()) {
        notes.push("linear creep (no saturation): in sharp curves the creep forces may exceed mu Q; give --mu for the saturated law".into());
    }
    if veh.wheelsets.iter().all(|w| w.law.flange_angle_rad().is_none()) {
        notes.push(
            "no flange described (the wheelsets' flange = { ... } or --flange-*): no flange contact, no Nadal limit"
                .into(),
        );
    }
    finish(
        "curving",
        CurvingResult {
            about,
            contact,
            direction: if job.right { "right" } else { "left" },
            cant_m: job.cant_m,
            gauge_widening_m: job.gauge_widening_m,
            cant_base_m: base,
            cant_base_source: base_source,
            balance_speed_m_s: balance,
            radii_m: job.radii_m.clone(),
            speeds_m_s: job.speeds_m_s.clone(),
            limits: job.limits,
            points,
        },
    )
}

/// What `rail stability --radius ...` computes: the modes about the
/// curving equilibrium over a speed grid and the critical speed in the
/// curve, beside the straight track's with the same contact.
#[derive(Clone, Debug)]
pub struct CurveStabilityJob<'a> {
    /// The model.
    pub asm: &'a Assembler,
    /// Its parameter values.
    pub params: &'a [f64],
    /// Curve radius [m].
    pub radius_m: f64,
    /// `true` for a curve to the right.
    pub right: bool,
    /// Cant [m].
    pub cant_m: f64,
    /// Cant base [m]; `None`: the model's `2 l_0`.
    pub cant_base_m: Option<f64>,
    /// Speeds [m/s], ascending.
    pub speeds_m_s: Vec<f64>,
    /// Creep saturation friction, if any.
    pub mu: Option<f64>,
    /// A flange for every wheelset, if given.
    pub flange: Option<LinearFlange>,
    /// The stability criterion (`rail stability`'s).
    pub criterion: crate::stability::StabilityCriterion,
}

/// The result of [`curve_stability`].
#[derive(Clone, Debug, Serialize)]
pub struct CurveStabilityResult {
    /// Model, provenance (the contact laws), notes.
    #[serde(flatten)]
    pub about: About,
    /// The wheel-rail law of each wheelset.
    pub contact: Vec<String>,
    /// Radius [m], direction, cant [m] and cant base [m].
    pub radius_m: f64,
    /// See `radius_m`.
    pub direction: &'static str,
    /// See `radius_m`.
    pub cant_m: f64,
    /// See `radius_m`.
    pub cant_base_m: f64,
    /// Per speed: stability and the least damped mode about the equilibrium.
    pub speeds: Vec<curving::stability::CurveSpeed>,
    /// The critical speed in the curve [m/s], if the grid crosses one.
    pub critical_speed_m_s: Option<f64>,
    /// Its mode.
    pub critical_mode: Option<curving::stability::CurveMode>,
    /// The same contact's critical speed on straight track [m/s].
    pub straight_critical_speed_m_s: Option<f64>,
}

/// Modes and stability linearised about the curving equilibrium
/// (docs/curving.md section 8).
pub fn curve_stability(job: &CurveStabilityJob) -> Result<CurveStabilityResult, JobError> {
    let model = &job.asm.model;
    let veh = Vehicle::new(job.asm, job.params, laws_of(model, job.params, job.mu, job.flange)?)?;
    let base = job.cant_base_m.or(veh.rail_head_distance_m()).unwrap_or(1.5);
    if !(job.radius_m.is_finite() && job.radius_m > 0.0) {
        return Err(JobError::Spec(format!("radius {} m: expected a finite radius > 0", job.radius_m)));
    }
    if !(job.cant_m >= 0.0 && job.cant_m < base) {
        return Err(JobError::Spec(format!("cant {} m: expected 0 <= cant < the cant base {base} m", job.cant_m)));
    }
    let crit = &job.criterion;
    let newton = Newton::default();
    let curve = |v: f64| Conditions::curve(job.radius_m, job.right, job.cant_m, base, v);
    let (speeds, found) = curving::stability::critical_speed(model, &veh, &curve, &job.speeds_m_s, crit, &newton)
        .map_err(|e| e.to_string())?;
    let straight = Conditions::straight;
    let (_, straight_found) =
        curving::stability::critical_speed(model, &veh, &straight, &job.speeds_m_s, crit, &newton)
            .map_err(|e| e.to_string())?;
    let mut notes = vec![
        "modes of the equations linearised about the curving equilibrium at each speed (docs/curving.md 8); the criterion of rail stability".to_string(),
    ];
    if job.mu.is_none() && veh.wheelsets.iter().all(|w| w.law.flange_angle_rad().is_none()) {
        notes.push("linear creep and no flange: the linearised equations do not depend on the curve, so the critical speed is the straight track's; give --mu (saturated creep) or a flange for the curve to matter".into());
    }
    let contact: Vec<String> = veh.wheelsets.iter().map(|w| format!("{}: {}", w.name, w.law.name())).collect();
    let mut about = About::of(model);
    for c in &contact {
        about = about.from_(format!("contact {c}"));
    }
    about.notes.extend(notes);
    finish(
        "stability in a curve",
        CurveStabilityResult {
            about,
            contact,
            radius_m: job.radius_m,
            direction: if job.right { "right" } else { "left" },
            cant_m: job.cant_m,
            cant_base_m: base,
            speeds,
            critical_speed_m_s: found.as_ref().map(|f| f.0),
            critical_mode: found.map(|f| f.1),
            straight_critical_speed_m_s: straight_found.map(|f| f.0),
        },
    )
}
