//! `rail curving`: the steady-state curving of a model over a table of
//! radii and speeds (docs/curving.md), one result for every view.
//!
//! Each radius is a continuation in speed (each speed from the previous
//! one's equilibrium, the first from straight track by continuation in
//! curvature); the radii run in parallel (rayon). A point without an
//! equilibrium is an entry with its error, the others are still computed.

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
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct CurvingResult {
    /// The model's name.
    pub model: String,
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
    /// What the numbers mean and leave out.
    pub notes: Vec<String>,
    /// Points without an equilibrium, indices beyond their limits.
    pub warnings: Vec<String>,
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
pub fn curving(job: &CurvingJob) -> Result<CurvingResult, String> {
    let model = &job.asm.model;
    if job.radii_m.is_empty() || job.speeds_m_s.is_empty() {
        return Err("curving needs at least one radius and one speed".into());
    }
    for r in &job.radii_m {
        if !(r.is_finite() && *r > 0.0) {
            return Err(format!("radius {r} m: expected a finite radius > 0"));
        }
    }
    for w in job.speeds_m_s.windows(2) {
        if !(w[1] > w[0]) {
            return Err(format!("speeds must be strictly increasing ({} then {} m/s)", w[0], w[1]));
        }
    }
    for v in &job.speeds_m_s {
        crate::model::Model::check_speed(*v).map_err(|e| e.to_string())?;
    }
    let build = || -> Result<Vehicle, String> {
        Vehicle::new(job.asm, job.params, laws_of(model, job.params, job.mu, job.flange)?)
    };
    let veh = build()?;
    let (base, base_source) = match (job.cant_base_m, veh.rail_head_distance_m()) {
        (Some(b), _) => (b, "given".to_string()),
        (None, Some(b)) => (b, format!("the model's rail-head distance 2 l_0 = {b} m (the first [[wheelset]])")),
        (None, None) => (1.5, "1500 mm (EN 13803, standard gauge)".to_string()),
    };
    if !(job.cant_m >= 0.0 && job.cant_m < base) {
        return Err(format!("cant {} m: expected 0 <= cant < the cant base {base} m", job.cant_m));
    }
    let contact: Vec<String> = veh.wheelsets.iter().map(|w| format!("{}: {}", w.name, w.law.name())).collect();
    let theta = (job.cant_m / base).asin();
    let balance: Vec<f64> = job.radii_m.iter().map(|r| (curving::vehicle::G * theta.tan() * r).sqrt()).collect();
    // One vehicle per radius (a WheelRail is Send + Sync, but the laws are
    // cheap to build and each thread owns its own).
    let rows: Vec<Result<Vec<CurvingPoint>, String>> = job
        .radii_m
        .par_iter()
        .map(|&r| {
            let veh = build()?;
            let mut prev: Option<Equilibrium> = None;
            let mut out = Vec::with_capacity(job.speeds_m_s.len());
            for &v in &job.speeds_m_s {
                let mut c = Conditions::curve(r, job.right, job.cant_m, base, v);
                c.gauge_widening_m = job.gauge_widening_m;
                let solved = curving::solve(&veh, &c, prev.as_ref(), &job.newton)
                    .or_else(|_| curving::solve(&veh, &c, None, &job.newton));
                match solved {
                    Ok(eq) => {
                        let st = curving::state(&veh, &eq, job.cant_m, base, &job.limits).map_err(|e| e.to_string())?;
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
    let mut warnings = Vec::new();
    for p in &points {
        match (&p.state, &p.error) {
            (_, Some(e)) => warnings.push(e.clone()),
            (Some(s), None) => {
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
    let mut notes = vec![
        "quasi-static equilibrium in a circular curve (docs/curving.md): Newton on the nonlinear equations, continuation in curvature from straight track and in speed along each radius".to_string(),
        "Y: lateral force of the wheel on its rail, positive outwards; Q: its vertical force; Sum Y: the wheelset's net lateral force on the track (+y); angle of attack: yaw relative to the track tangent (nose right positive)".to_string(),
        format!("Nadal: (tan gamma - mu) / (1 + mu tan gamma) with the flange angle gamma and mu = {}; Prud'homme: {} (10 kN + P/3), P the static axle load", job.limits.nadal_mu, job.limits.prudhomme_alpha),
        "the car body's quasi-static lateral acceleration is that of the track plane seen in the car body's own frame (its roll relative to the track included), outwards positive".to_string(),
    ];
    if job.mu.is_none() {
        notes.push("linear creep (no saturation): in sharp curves the creep forces may exceed mu Q; give --mu for the saturated law".into());
    }
    if veh.wheelsets.iter().all(|w| w.law.flange_angle_rad().is_none()) {
        notes.push(
            "no flange described (the wheelsets' flange = { ... } or --flange-*): no flange contact, no Nadal limit"
                .into(),
        );
    }
    Ok(CurvingResult {
        model: model.name.clone(),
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
        notes,
        warnings,
    })
}

impl CurvingResult {
    /// The table as text: one line per (radius, speed), the leading
    /// wheelset's and the worst indices.
    pub fn text(&self) -> String {
        let mut s = String::new();
        s.push_str(&format!(
            "model {}: steady-state curving, curves to the {}, cant {:.0} mm over {:.0} mm ({})\n",
            self.model,
            self.direction,
            self.cant_m * 1e3,
            self.cant_base_m * 1e3,
            self.cant_base_source
        ));
        for c in &self.contact {
            s.push_str(&format!("  contact {c}\n"));
        }
        s.push_str(&format!(
            "{:>8} {:>7} {:>8} {:>8} {:>8} {:>8} {:>8} {:>7} {:>7} {:>9} {:>7}\n",
            "R [m]", "km/h", "I [mm]", "a_q", "a_car", "y1 [mm]", "aoa1", "Y/Q max", "Y/Q lim", "SumY max", "T_g max"
        ));
        s.push_str(&format!(
            "{:>8} {:>7} {:>8} {:>8} {:>8} {:>8} {:>8} {:>7} {:>7} {:>9} {:>7}\n",
            "", "", "", "[m/s2]", "[m/s2]", "", "[mrad]", "", "", "[kN]", "[N]"
        ));
        for p in &self.points {
            match &p.state {
                Some(st) => {
                    let w1 = &st.wheelsets[0];
                    let lim = st.wheelsets.iter().flat_map(|w| w.wheels.iter().filter_map(|x| x.nadal_limit)).next();
                    let sumy = st.wheelsets.iter().map(|w| w.sum_y_n.abs()).fold(0.0, f64::max);
                    let tg =
                        st.wheelsets.iter().flat_map(|w| w.wheels.iter().map(|x| x.wear_number_n)).fold(0.0, f64::max);
                    s.push_str(&format!(
                        "{:>8.0} {:>7.1} {:>8.1} {:>8.3} {:>8} {:>8.2} {:>8.2} {:>7.3} {:>7} {:>9.2} {:>7.1}\n",
                        p.radius_m,
                        p.speed_m_s * 3.6,
                        st.cant_deficiency_m * 1e3,
                        st.track_plane_acceleration_m_s2,
                        st.car_body_acceleration_m_s2.map(|a| format!("{a:.3}")).unwrap_or_else(|| "-".into()),
                        w1.lateral_position_m * 1e3,
                        w1.angle_of_attack_rad * 1e3,
                        st.max_y_over_q,
                        lim.map(|l| format!("{l:.3}")).unwrap_or_else(|| "-".into()),
                        sumy / 1e3,
                        tg
                    ));
                }
                None => s.push_str(&format!(
                    "{:>8.0} {:>7.1}  no equilibrium: {}\n",
                    p.radius_m,
                    p.speed_m_s * 3.6,
                    p.error.as_deref().unwrap_or("")
                )),
            }
        }
        for n in &self.notes {
            s.push_str(&format!("note: {n}\n"));
        }
        for w in &self.warnings {
            s.push_str(&format!("warning: {w}\n"));
        }
        s
    }

    /// The per-wheel table as CSV (one row per point, wheelset and wheel;
    /// headers `name [unit]`).
    pub fn csv(&self) -> String {
        let mut s = String::from(
            "radius [m],speed [m/s],wheelset,wheel,lateral_position [m],angle_of_attack [rad],Y [N],Q [N],Y/Q [-],nadal_limit [-],flange_contact,creep_x [N],creep_y [N],wear_number [N],sum_Y [N],prudhomme_limit [N],cant_deficiency [m],car_body_acceleration [m/s^2]\n",
        );
        let opt = |x: Option<f64>| x.map(|x| format!("{x:e}")).unwrap_or_default();
        for p in &self.points {
            let Some(st) = &p.state else { continue };
            for w in &st.wheelsets {
                for wh in &w.wheels {
                    s.push_str(&format!(
                        "{:e},{:e},{},{},{:e},{:e},{:e},{:e},{},{},{},{:e},{:e},{:e},{:e},{:e},{:e},{}\n",
                        p.radius_m,
                        p.speed_m_s,
                        w.body,
                        wh.side,
                        w.lateral_position_m,
                        w.angle_of_attack_rad,
                        wh.y_n,
                        wh.q_n,
                        opt(wh.y_over_q),
                        opt(wh.nadal_limit),
                        wh.flange_contact,
                        wh.creep_force_n[0],
                        wh.creep_force_n[1],
                        wh.wear_number_n,
                        w.sum_y_n,
                        w.prudhomme_limit_n,
                        st.cant_deficiency_m,
                        opt(st.car_body_acceleration_m_s2)
                    ));
                }
            }
        }
        s
    }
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
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct CurveStabilityResult {
    /// The model's name.
    pub model: String,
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
    /// What the numbers mean.
    pub notes: Vec<String>,
}

/// Modes and stability linearised about the curving equilibrium
/// (docs/curving.md section 8).
pub fn curve_stability(job: &CurveStabilityJob) -> Result<CurveStabilityResult, String> {
    let model = &job.asm.model;
    let veh = Vehicle::new(job.asm, job.params, laws_of(model, job.params, job.mu, job.flange)?)?;
    let base = job.cant_base_m.or(veh.rail_head_distance_m()).unwrap_or(1.5);
    if !(job.radius_m.is_finite() && job.radius_m > 0.0) {
        return Err(format!("radius {} m: expected a finite radius > 0", job.radius_m));
    }
    if !(job.cant_m >= 0.0 && job.cant_m < base) {
        return Err(format!("cant {} m: expected 0 <= cant < the cant base {base} m", job.cant_m));
    }
    let crit = &job.criterion;
    let newton = Newton::default();
    let curve = |v: f64| Conditions::curve(job.radius_m, job.right, job.cant_m, base, v);
    let (speeds, found) = curving::stability::critical_speed(model, &veh, &curve, &job.speeds_m_s, crit, &newton)
        .map_err(|e| e.to_string())?;
    let straight = |v: f64| Conditions { curvature_1_m: 0.0, cant_rad: 0.0, gauge_widening_m: 0.0, speed_m_s: v };
    let (_, straight_found) =
        curving::stability::critical_speed(model, &veh, &straight, &job.speeds_m_s, crit, &newton)
            .map_err(|e| e.to_string())?;
    let mut notes = vec![
        "modes of the equations linearised about the curving equilibrium at each speed (docs/curving.md 8); the criterion of rail stability".to_string(),
    ];
    if job.mu.is_none() && veh.wheelsets.iter().all(|w| w.law.flange_angle_rad().is_none()) {
        notes.push("linear creep and no flange: the linearised equations do not depend on the curve, so the critical speed is the straight track's; give --mu (saturated creep) or a flange for the curve to matter".into());
    }
    Ok(CurveStabilityResult {
        model: model.name.clone(),
        contact: veh.wheelsets.iter().map(|w| format!("{}: {}", w.name, w.law.name())).collect(),
        radius_m: job.radius_m,
        direction: if job.right { "right" } else { "left" },
        cant_m: job.cant_m,
        cant_base_m: base,
        speeds,
        critical_speed_m_s: found.as_ref().map(|f| f.0),
        critical_mode: found.map(|f| f.1),
        straight_critical_speed_m_s: straight_found.map(|f| f.0),
        notes,
    })
}

impl CurveStabilityResult {
    /// The result as text.
    pub fn text(&self) -> String {
        let mut s = format!(
            "model {}: stability in a {:.0} m curve to the {}, cant {:.0} mm over {:.0} mm\n",
            self.model,
            self.radius_m,
            self.direction,
            self.cant_m * 1e3,
            self.cant_base_m * 1e3
        );
        for c in &self.contact {
            s.push_str(&format!("  contact {c}\n"));
        }
        s.push_str(&format!("{:>9} {:>9} {:>9} {:>10}  least damped mode\n", "v [km/h]", "stable", "f [Hz]", "zeta"));
        for p in &self.speeds {
            let (f, z, l) = p
                .least_damped
                .as_ref()
                .map(|m| (format!("{:.3}", m.frequency_hz), format!("{:+.4}", m.damping_ratio), m.label.clone()))
                .unwrap_or_default();
            s.push_str(&format!(
                "{:>9.1} {:>9} {:>9} {:>10}  {}\n",
                p.speed_m_s * 3.6,
                if p.unstable { "no" } else { "yes" },
                f,
                z,
                l
            ));
        }
        match (self.critical_speed_m_s, &self.critical_mode) {
            (Some(v), Some(m)) => s.push_str(&format!(
                "critical speed in the curve: {:.1} km/h ({:.3} m/s), {:.3} Hz, {}\n",
                v * 3.6,
                v,
                m.frequency_hz,
                m.label
            )),
            _ => s.push_str("no stability change on the speed grid\n"),
        }
        if let Some(v) = self.straight_critical_speed_m_s {
            s.push_str(&format!("the same contact on straight track: critical speed {:.1} km/h\n", v * 3.6));
        }
        for n in &self.notes {
            s.push_str(&format!("note: {n}\n"));
        }
        s
    }
}
