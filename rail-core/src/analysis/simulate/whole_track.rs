//! A model run over a whole track in the time domain (docs/curving.md
//! section 9): the design geometry (curves, cant, transitions) under every
//! body, the irregularities of the rails at every wheelset, the wheel-rail
//! forces Y, Q, Y/Q and Sum Y of every wheel and wheelset as time
//! histories, and section statistics in the style of EN 14363.
//!
//! The leading wheelset starts at the track's distance 0 and the run ends
//! when the last one has left the track. Body `i` is at distance
//! `s_i(t) = v t - (x_lead - x_i)`. Every body starts on the rails' lateral
//! line under it (the alignment, its slope and their rates at `s_i(0)`:
//! [`Vehicle::riding_on`]), so the wheelsets start centred on their rails.
//!
//! * **Linear** (the default): the model's linear equations with two sets of
//!   inputs, its track inputs (the irregularities of each wheelset's rails,
//!   by channel) and one generalized force per DOF carrying the curve (the
//!   track's motion under the suspension, the inertial forces, the
//!   wheelsets' curving creep terms; docs/curving.md 2-4), stepped exactly
//!   with a first-order hold ([`super::discretize`]).
//! * **Nonlinear**: the same forces with the wheel-rail forces of each
//!   wheelset from its [`crate::wheelrail::WheelRail`] law (the linear
//!   element with creep saturation and flange here), integrated by
//!   [`super::nonlinear::Rosenbrock23`].
//!
//! The wheel forces are evaluated from the states at every sample with the
//! wheelsets' laws and their loads (docs/curving.md 5) in both cases.

use super::discretize::first_order_hold;
use super::linear::{OutputMap, Quantity, Stepper};
use super::nonlinear::{ForceState, InputSignal, OdeSystem, Rosenbrock23};
use super::SimulationError;
use crate::analysis::curving::vehicle::Vehicle;
use crate::analysis::wheelrail::{RailPositions, RailSupport, TrackLocal, WheelRail, WheelsetForces, LEFT, RIGHT};
use crate::assemble::Assembler;
use crate::inputs::geometry::DesignPoint;
use crate::inputs::track_file::{ChannelRecords, Track};
use crate::model::TrackChannel;
use crate::response::{Output, System};
use nalgebra::{DMatrix, Dyn};
use rail_model::profile::Side;
use serde::Serialize;

/// How to integrate.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Integration {
    /// The model's linear equations, stepped exactly.
    Linear,
    /// The wheelsets' wheel-rail laws, Rosenbrock steps.
    Nonlinear(Rosenbrock23),
}

impl Integration {
    /// The nonlinear run of `rail simulate --nonlinear` (and the Python
    /// package's `simulate`) at the output rate `rate_hz` [Hz]: Rosenbrock23
    /// at `rtol`, `atol`, its steps at most one output step.
    pub fn nonlinear_at_rate(rtol: f64, atol: f64, rate_hz: f64) -> Integration {
        Integration::Nonlinear(Rosenbrock23 { rtol, atol, h_max: 1.0 / rate_hz })
    }
}

/// A whole-track run (module docs).
pub struct WholeTrackJob<'a> {
    /// The model.
    pub asm: &'a Assembler,
    /// Parameter values.
    pub params: &'a [f64],
    /// The vehicle with its wheel-rail laws (the force histories, and the
    /// nonlinear run's forces).
    pub vehicle: &'a Vehicle,
    /// The track.
    pub track: &'a Track,
    /// Speed [m/s].
    pub speed_m_s: f64,
    /// Sample rate [Hz] (the time step is `1 / rate`).
    pub rate_hz: f64,
    /// Output names (declared, DOFs or points); empty: the model's default.
    pub outputs: &'a [String],
    /// Linear or nonlinear.
    pub integration: Integration,
}

/// Percentiles of one signal over a section.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Percentiles {
    /// Median.
    pub p50: f64,
    /// 0.15 % and 99.85 % (EN 14363's percentiles of the on-track tests).
    pub p0_15: f64,
    /// See `p0_15`.
    pub p99_85: f64,
    /// Smallest and largest.
    pub min: f64,
    /// See `min`.
    pub max: f64,
}

fn percentiles(x: &[f64]) -> Option<Percentiles> {
    if x.is_empty() {
        return None;
    }
    let mut v = x.to_vec();
    v.sort_by(|a, b| a.total_cmp(b));
    let q = |p: f64| {
        let r = p * (v.len() - 1) as f64;
        let (lo, hi) = (r.floor() as usize, r.ceil() as usize);
        v[lo] + (r - lo as f64) * (v[hi] - v[lo])
    };
    Some(Percentiles { p50: q(0.5), p0_15: q(0.0015), p99_85: q(0.9985), min: v[0], max: v[v.len() - 1] })
}

/// The 2 m sliding mean of a signal sampled every `ds` metres (EN 14363's
/// filter of Sum Y and Y/Q).
fn sliding_mean(x: &[f64], ds: f64) -> Vec<f64> {
    let w = ((2.0 / ds).round() as usize).max(1);
    if x.len() < w {
        return Vec::new();
    }
    let mut out = Vec::with_capacity(x.len() + 1 - w);
    let mut s: f64 = x[..w].iter().sum();
    out.push(s / w as f64);
    for k in w..x.len() {
        s += x[k] - x[k - w];
        out.push(s / w as f64);
    }
    out
}

/// One wheel's statistics over a section.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct WheelSection {
    /// Wheelset and side.
    pub wheelset: String,
    /// `left` or `right`.
    pub side: &'static str,
    /// Guiding force Y [N] (outwards positive).
    pub y_n: Percentiles,
    /// Wheel load Q [N].
    pub q_n: Percentiles,
    /// Y/Q [-] and its 2 m sliding mean.
    pub y_over_q: Percentiles,
    /// See `y_over_q`.
    pub y_over_q_2m: Option<Percentiles>,
}

/// One wheelset's track-shifting force over a section.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct WheelsetSection {
    /// The wheelset.
    pub wheelset: String,
    /// Sum Y [N] (+y) and its 2 m sliding mean.
    pub sum_y_n: Percentiles,
    /// See `sum_y_n`.
    pub sum_y_2m_n: Option<Percentiles>,
}

/// Statistics of the forces over one curve body: the samples where every
/// wheelset is on the circular part.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SectionStatistics {
    /// Which curve (0-based) and its radius [m].
    pub curve: usize,
    /// See `curve`.
    pub radius_m: f64,
    /// The section's distance range [m] (the leading wheelset's positions).
    pub from_m: f64,
    /// See `from_m`.
    pub to_m: f64,
    /// Number of samples.
    pub samples: usize,
    /// Per wheel.
    pub wheels: Vec<WheelSection>,
    /// Per wheelset.
    pub wheelsets: Vec<WheelsetSection>,
}

/// The histories of one wheel.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct WheelHistory {
    /// Wheelset body and side.
    pub wheelset: String,
    /// `left` or `right`.
    pub side: &'static str,
    /// Y [N], Q [N], Y/Q [-] (Q <= 0, a lifted wheel: Y/Q 0 and counted in `lifted`).
    pub y_n: Vec<f64>,
    /// See `y_n`.
    pub q_n: Vec<f64>,
    /// See `y_n`.
    pub y_over_q: Vec<f64>,
    /// Samples with the wheel lifted (Q <= 0).
    pub lifted: usize,
    /// Samples in flange contact.
    pub flange_samples: usize,
    /// Samples with Y/Q above Nadal's limit of the wheelset's contact
    /// ([`nadal_limit_of`]): where a wheel would climb its flange. The
    /// model keeps it on the rail (a rigid track, no vertical or roll DOF
    /// of the wheelset), so its forces there are not credible
    /// (docs/simulation.md, "Forces past the tread-flange jump"). 0 for a
    /// contact without a flange angle or a friction coefficient.
    pub above_nadal: usize,
    /// The lateral deflection of this wheel's rail head on a laterally
    /// flexible track [m], positive towards +y, per sample (empty on rigid
    /// rails; [`crate::analysis::wheelrail::RailSupport`]).
    pub rail_deflection_m: Vec<f64>,
    /// The vertical deflection of this wheel's rail on a vertically
    /// flexible track [m], down, about its static deflection `W/(2 k_v)`,
    /// per sample (empty on a vertically rigid track;
    /// [`crate::analysis::wheelrail::VerticalSupport`]): the state `z_s` of
    /// `m_v z_s'' + c_v z_s' + k_v z_s = Q_s - W/2` (`m_v = 0` on a massless
    /// rail).
    pub rail_vertical_deflection_m: Vec<f64>,
}

/// Nadal's limit of Y/Q for a wheelset's contact
/// ([`crate::analysis::curving::nadal_limit`] at its flange angle, with the
/// friction its creep forces saturate at); `None` when the contact model
/// has no flange or no friction coefficient.
pub fn nadal_limit_of(law: &dyn WheelRail) -> Option<f64> {
    Some(crate::analysis::curving::nadal_limit(law.flange_angle_rad()?, law.friction()?))
}

/// One output channel's history.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct OutputHistory {
    /// `output_quantity` (e.g. `c.y_acceleration`).
    pub channel: String,
    /// Its SI unit.
    pub unit: &'static str,
    /// The samples.
    pub values: Vec<f64>,
}

/// One wheelset's Sum Y history.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SumYHistory {
    /// The wheelset body.
    pub wheelset: String,
    /// Sum Y [N] (+y), the wheelset's net lateral force on the track.
    pub sum_y_n: Vec<f64>,
}

/// The RMS and peak of one output channel over the run.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ChannelStat {
    /// `output_quantity` (e.g. `c.y_acceleration`).
    pub channel: String,
    /// RMS over the run [SI].
    pub rms: f64,
    /// Largest absolute value [SI].
    pub peak: f64,
}

/// The result of [`run`].
#[derive(Clone, Debug, Serialize)]
pub struct WholeTrackRun {
    /// The track's name.
    pub track: String,
    /// The wheel-rail law of each wheelset.
    pub contact: Vec<String>,
    /// `linear` or `nonlinear (...)`.
    pub integration: String,
    /// The rails' lateral support: `rigid rails`, or the flexible track's
    /// values ([`RailSupport::describe`]; nonlinear runs only).
    pub track_support: String,
    /// Speed [m/s], time step [s], duration [s].
    pub speed_m_s: f64,
    /// See `speed_m_s`.
    pub step_s: f64,
    /// See `speed_m_s`.
    pub duration_s: f64,
    /// How the irregularities were made.
    pub irregularities: String,
    /// The leading wheelset's distance at each sample [m].
    pub distance_m: Vec<f64>,
    /// Output channels (an output's displacement, velocity, acceleration).
    pub channels: Vec<OutputHistory>,
    /// Per wheel.
    pub wheels: Vec<WheelHistory>,
    /// Per wheelset: Sum Y [N] (+y).
    pub sum_y: Vec<SumYHistory>,
    /// RMS and peak of each output channel.
    pub channel_stats: Vec<ChannelStat>,
    /// Statistics over each curve body.
    pub sections: Vec<SectionStatistics>,
    /// What the statistics are and are not (the job's `About` carries
    /// them in the result's views).
    #[serde(skip)]
    pub notes: Vec<String>,
    /// The records, for `track_record.csv` (a measured record of this run's
    /// irregularities).
    #[serde(skip)]
    pub records: Option<ChannelRecords>,
}

/// The packed inputs of one sample: per body the design and the track
/// motion and its rate (6 + 6), per wheelset the rails (8).
struct Samples {
    nb: usize,
    /// `[k][..]`.
    data: Vec<Vec<f64>>,
    h: f64,
}

const PER_BODY: usize = 3 + 12;
const PER_WHEELSET: usize = 8;

impl InputSignal for Samples {
    fn at(&self, t: f64, u: &mut [f64], du: &mut [f64]) {
        let n = self.data.len();
        let s = (t / self.h).max(0.0);
        let k = (s.floor() as usize).min(n.saturating_sub(2));
        let a = (s - k as f64).clamp(0.0, 1.0);
        let (p, q) = (&self.data[k], &self.data[(k + 1).min(n - 1)]);
        for i in 0..u.len() {
            u[i] = p[i] * (1.0 - a) + q[i] * a;
        }
        du.iter_mut().for_each(|x| *x = 0.0);
    }
}

/// Unpacks a sample.
struct Unpacked<'a> {
    u: &'a [f64],
    nb: usize,
}

impl Unpacked<'_> {
    fn design(&self, b: usize) -> DesignPoint {
        let o = b * PER_BODY;
        DesignPoint {
            curvature_1_m: self.u[o],
            curvature_rate_1_m2: self.u[o + 1],
            cant_rad: self.u[o + 2],
            ..DesignPoint::default()
        }
    }
    fn motion(&self, b: usize) -> &[f64] {
        &self.u[b * PER_BODY + 3..b * PER_BODY + 9]
    }
    fn rate(&self, b: usize) -> &[f64] {
        &self.u[b * PER_BODY + 9..b * PER_BODY + 15]
    }
    fn rails(&self, w: usize) -> RailPositions {
        let o = self.nb * PER_BODY + w * PER_WHEELSET;
        let r = &self.u[o..o + 8];
        RailPositions {
            lateral_m: [r[0], r[1]],
            vertical_m: [r[2], r[3]],
            lateral_rate_m_s: [r[4], r[5]],
            vertical_rate_m_s: [r[6], r[7]],
            deflection_rate_m_s: [0.0; 2],
        }
    }
}

/// The forces of the curve on the declared DOFs (suspension with the
/// track's motion, inertia) and the full forces (for the wheel loads), at
/// the states `q`, `qd` (zero for the linear run's forcing).
fn suspension_and_inertia(veh: &Vehicle, s: &Unpacked, v: f64, q: &[f64], qd: &[f64]) -> (Vec<f64>, Vec<f64>) {
    let nb = veh.bodies.len();
    let mut x = veh.spread(q);
    let mut xd = veh.spread(qd);
    for b in 0..nb {
        for k in 0..6 {
            x[6 * b + k] += s.motion(b)[k];
            xd[6 * b + k] += s.rate(b)[k];
        }
    }
    let mut f = vec![0.0; 6 * nb];
    veh.suspension_full(&x, false, &mut f);
    veh.suspension_full(&xd, true, &mut f);
    let design: Vec<DesignPoint> = (0..nb).map(|b| s.design(b)).collect();
    veh.inertial_full(&design, v, &mut f);
    (veh.project(&f), f)
}

/// The normal acceleration of the track plane over g at a design point.
fn load_factor(d: &DesignPoint, v: f64) -> f64 {
    let g = crate::analysis::curving::vehicle::G;
    (g * d.cant_rad.cos() + v * v * d.curvature_1_m * d.cant_rad.sin()) / g
}

fn local(s: &Unpacked, b: usize) -> TrackLocal {
    let d = s.design(b);
    TrackLocal { curvature_1_m: d.curvature_1_m, cant_rad: d.cant_rad, cant_gradient_rad_m: 0.0 }
}

/// The nonlinear whole-track system: `x = [q; q']`,
/// `M q'' = F_susp(q, q', track) + F_inertial - K_c q - C_c q' + sum F_wr`.
pub(super) struct WholeTrackOde<'a> {
    veh: &'a Vehicle,
    k_other: DMatrix<f64>,
    c_other: DMatrix<f64>,
    v: f64,
    ninput: usize,
}

impl<'a> WholeTrackOde<'a> {
    /// The system of `veh` at speed `v` [m/s]; its inputs are the packed
    /// samples of a track (all zero: straight, ideal track).
    pub(super) fn new(veh: &'a Vehicle, v: f64) -> Result<Self, SimulationError> {
        let (k_other, c_other) = veh.other_matrices(v).map_err(SimulationError::Spec)?;
        let ninput = veh.bodies.len() * PER_BODY + veh.wheelsets.len() * PER_WHEELSET;
        Ok(WholeTrackOde { veh, k_other, c_other, v, ninput })
    }
}

impl WholeTrackOde<'_> {
    /// The generalized accelerations `q''` at `x` and, per wheelset, the
    /// rails' loads and rates of [`WholeTrackOde::add_wheel_rail`].
    fn accelerations(&self, x: &[f64], u: &[f64]) -> (Vec<f64>, Vec<f64>, ForceState) {
        let n = self.veh.n;
        let (q, qd) = (&x[..n], &x[n..2 * n]);
        let s = Unpacked { u, nb: self.veh.bodies.len() };
        let (mut f, full) = suspension_and_inertia(self.veh, &s, self.v, q, qd);
        // Column by column (the matrices are column-major): each f_i still
        // takes its terms in the order of j.
        let (k, c) = (self.k_other.as_slice(), self.c_other.as_slice());
        for (j, (kj, cj)) in k.chunks_exact(n).zip(c.chunks_exact(n)).enumerate() {
            let (qj, qdj) = (q[j], qd[j]);
            for ((fi, kij), cij) in f.iter_mut().zip(kj).zip(cj) {
                *fi -= kij * qj + cij * qdj;
            }
        }
        let mut loads = vec![0.0; LOADS * self.veh.wheelsets.len()];
        let st = self.add_wheel_rail(x, u, &full, None, &mut f, &mut loads);
        (f.iter().zip(&self.veh.mass).map(|(f, m)| f / m).collect(), loads, st)
    }

    /// Adds the wheel-rail forces of every wheelset (or only of `only`) at
    /// `x` to `f`, with the wheel loads from the full suspension forces
    /// `full`, and per wheelset `k` the wheels' lateral loads on their
    /// rails and the rails' deflection rates to `loads[LOADS k..LOADS (k + 1)]`
    /// (`[P_left, P_right, y_left', y_right', z_left', z_right']`, the last two
    /// the vertical deflection rates; [`Vehicle::supported_forces`]).
    fn add_wheel_rail(
        &self,
        x: &[f64],
        u: &[f64],
        full: &[f64],
        only: Option<usize>,
        f: &mut [f64],
        loads: &mut [f64],
    ) -> ForceState {
        let s = Unpacked { u, nb: self.veh.bodies.len() };
        let mut st = ForceState::default();
        for (k, w) in self.veh.wheelsets.iter().enumerate() {
            if only.is_some_and(|o| o != k) {
                continue;
            }
            match self.veh.supported_forces(
                k,
                x,
                s.rails(k),
                &local(&s, w.body),
                self.v,
                full,
                load_factor(&s.design(w.body), self.v),
            ) {
                Ok((fw, rates, vertical)) => {
                    st.flange_contact |= fw.contacts.len() > 2;
                    st.wheel_lift |= fw.lifted[0] || fw.lifted[1];
                    self.veh.add_wheelset(k, &fw, f);
                    let p = RailSupport::rail_loads_n(&fw);
                    loads[LOADS * k..LOADS * (k + 1)].copy_from_slice(&[
                        p[LEFT],
                        p[RIGHT],
                        rates[LEFT],
                        rates[RIGHT],
                        vertical[LEFT],
                        vertical[RIGHT],
                    ]);
                }
                // The caller decides: the whole-track run's force histories
                // report the state, the continuation ends the speed there.
                Err(_) => st.contact_lost = true,
            }
        }
        st
    }
}

impl OdeSystem for WholeTrackOde<'_> {
    fn nstate(&self) -> usize {
        self.veh.nstate()
    }
    fn ndof(&self) -> usize {
        self.veh.n
    }
    fn ninput(&self) -> usize {
        self.ninput
    }
    fn rhs(&self, x: &[f64], u: &[f64], _du: &[f64], out: &mut [f64]) -> ForceState {
        let n = self.veh.n;
        let (a, loads, st) = self.accelerations(x, u);
        out[..n].copy_from_slice(&x[n..2 * n]);
        out[n..2 * n].copy_from_slice(&a);
        if let Some(r) = &self.veh.rail_support {
            for k in 0..self.veh.wheelsets.len() {
                let o = self.veh.rail_states(k).unwrap_or(2 * n);
                for s in 0..2 {
                    if r.massless() {
                        out[o + s] = loads[LOADS * k + 2 + s];
                    } else {
                        let (y, dy) = (x[o + s], x[o + 2 + s]);
                        out[o + s] = dy;
                        out[o + 2 + s] =
                            (loads[LOADS * k + s] - r.stiffness_n_m * y - r.damping_n_s_m * dy) / r.mass_kg;
                    }
                }
            }
        }
        if let Some(vs) = &self.veh.vertical_support {
            for k in 0..self.veh.wheelsets.len() {
                let o = self.veh.vertical_rail_states(k).unwrap_or(2 * n);
                // The loads give z' (massless) or z''; with a mass z' is a state.
                let last = o + vs.loaded_states();
                if !vs.massless() {
                    out[o] = x[o + 2];
                    out[o + 1] = x[o + 3];
                }
                out[last] = loads[LOADS * k + 4];
                out[last + 1] = loads[LOADS * k + 5];
            }
        }
        st
    }
    fn jacobian(&self, x: &[f64], u: &[f64], _du: &[f64]) -> DMatrix<f64> {
        // The linear part exactly, the wheel-rail laws by finite
        // differences over each wheelset's own states (and its rails').
        let n = self.veh.n;
        let ns = self.nstate();
        let mut j = DMatrix::zeros(ns, ns);
        for i in 0..n {
            j[(i, n + i)] = 1.0;
            let m = self.veh.mass[i];
            for c in 0..n {
                j[(n + i, c)] = -(self.veh.k_susp[(i, c)] + self.k_other[(i, c)]) / m;
                j[(n + i, n + c)] = -(self.veh.c_susp[(i, c)] + self.c_other[(i, c)]) / m;
            }
        }
        let support = self.veh.rail_support;
        if let Some(r) = support.filter(|r| !r.massless()) {
            for k in 0..self.veh.wheelsets.len() {
                let o = self.veh.rail_states(k).unwrap_or(2 * n);
                for s in 0..2 {
                    j[(o + s, o + 2 + s)] = 1.0;
                    j[(o + 2 + s, o + s)] = -r.stiffness_n_m / r.mass_kg;
                    j[(o + 2 + s, o + 2 + s)] = -r.damping_n_s_m / r.mass_kg;
                }
            }
        }
        if self.veh.vertical_support.is_some_and(|v| !v.massless()) {
            // z' = z' exactly; z'' from the loads by differences below (its
            // own -k_v/m_v and -c_v/m_v included).
            for k in 0..self.veh.wheelsets.len() {
                let o = self.veh.vertical_rail_states(k).unwrap_or(2 * n);
                for s in 0..2 {
                    j[(o + s, o + 2 + s)] = 1.0;
                }
            }
        }
        // The wheel loads held at their values at x (the load's change with
        // the wheelset's own states is left out of J: the formula is a
        // W-method, `OdeSystem::jacobian_reuse`).
        let (q, qd) = (&x[..n], &x[n..2 * n]);
        let (_, full) = suspension_and_inertia(self.veh, &Unpacked { u, nb: self.veh.bodies.len() }, self.v, q, qd);
        // Forward differences (one evaluation per column and one at x per
        // wheelset, 5-9 in all without rail states, not central
        // differences' 8-16): the formula needs no exact J, and a relative
        // step of 1e-7 leaves an error of that order, far below that of a J
        // reused over steps.
        let mut xp = x.to_vec();
        let nl = LOADS * self.veh.wheelsets.len();
        let (mut fp, mut f0) = (vec![0.0; n], vec![0.0; n]);
        let (mut pp, mut p0) = (vec![0.0; nl], vec![0.0; nl]);
        for (k, w) in self.veh.wheelsets.iter().enumerate() {
            f0.iter_mut().for_each(|v| *v = 0.0);
            p0.iter_mut().for_each(|v| *v = 0.0);
            self.add_wheel_rail(x, u, &full, Some(k), &mut f0, &mut p0);
            let dofs: Vec<usize> = [Some(w.y), Some(w.yaw), w.z, w.roll].into_iter().flatten().collect();
            let mut cols: Vec<usize> = dofs.iter().flat_map(|&d| [d, n + d]).collect();
            let rails = self.veh.rail_states(k);
            if let (Some(o), Some(r)) = (rails, &support) {
                cols.extend(o..o + r.states_per_wheelset());
            }
            // The vertical rail states and the row of their last ones'
            // derivatives (z' massless, z'' with a mass).
            let vertical = self.veh.vertical_support.zip(self.veh.vertical_rail_states(k)).map(|(vs, o)| {
                cols.extend(o..o + vs.states_per_wheelset());
                o + vs.loaded_states()
            });
            for col in cols {
                let h = 1e-7 * x[col].abs().max(1e-5);
                fp.iter_mut().for_each(|v| *v = 0.0);
                pp.iter_mut().for_each(|v| *v = 0.0);
                xp[col] = x[col] + h;
                self.add_wheel_rail(&xp, u, &full, Some(k), &mut fp, &mut pp);
                xp[col] = x[col];
                for r in 0..n {
                    j[(n + r, col)] += (fp[r] - f0[r]) / (h * self.veh.mass[r]);
                }
                if let (Some(o), Some(sup)) = (rails, &support) {
                    for s in 0..2 {
                        if sup.massless() {
                            // The rates solved at each state: y' = v(x).
                            j[(o + s, col)] += (pp[LOADS * k + 2 + s] - p0[LOADS * k + 2 + s]) / h;
                        } else {
                            j[(o + 2 + s, col)] += (pp[LOADS * k + s] - p0[LOADS * k + s]) / (h * sup.mass_kg);
                        }
                    }
                }
                if let Some(o) = vertical {
                    // z' (or z'') = v(x) from the wheel loads, the rail's own
                    // spring and damper included.
                    for s in 0..2 {
                        j[(o + s, col)] += (pp[LOADS * k + 4 + s] - p0[LOADS * k + 4 + s]) / h;
                    }
                }
            }
        }
        j
    }
    fn jacobian_reuse(&self) -> usize {
        // The wheel-rail part of J costs 5-9 wheelset evaluations per
        // wheelset, two to four times a step's function evaluations.
        JACOBIAN_REUSE
    }
}

/// Entries per wheelset of the rail loads and rates (`add_wheel_rail`).
const LOADS: usize = 6;

/// Accepted steps one Jacobian serves in the wheel-rail systems
/// (`OdeSystem::jacobian_reuse`).
pub(super) const JACOBIAN_REUSE: usize = 10;

/// Runs the model over the whole track (module docs).
pub fn run(job: &WholeTrackJob) -> Result<WholeTrackRun, SimulationError> {
    let v = job.speed_m_s;
    let model = &job.asm.model;
    let veh = job.vehicle;
    if !(v.is_finite() && v > 0.0) {
        return Err(SimulationError::Spec(format!("speed {v} m/s: expected a finite speed > 0")));
    }
    if !(job.rate_hz.is_finite() && job.rate_hz > 0.0) {
        return Err(SimulationError::Spec(format!("rate {} Hz: expected > 0", job.rate_hz)));
    }
    let h = 1.0 / job.rate_hz;
    let ds = v * h;
    let n = model.ndof();
    let nb = veh.bodies.len();
    let x_lead = veh.wheelsets.iter().map(|w| veh.bodies[w.body].cg_m[0]).fold(f64::NEG_INFINITY, f64::max);
    let x_last = veh.wheelsets.iter().map(|w| veh.bodies[w.body].cg_m[0]).fold(f64::INFINITY, f64::min);
    let length = job.track.design.length_m();
    let distance = length + (x_lead - x_last);
    let steps = (distance / ds).ceil() as usize + 1;
    if steps > 20_000_000 {
        return Err(SimulationError::Spec(format!(
            "{steps} samples ({length} m at {ds} m per sample): expected at most 2e7; lower the rate"
        )));
    }
    let records = job
        .track
        .irregularities
        .records(ds, distance + 1.0, job.track.wavelengths_m)
        .map_err(|e| SimulationError::Spec(e.to_string()))?;
    // Each record sampled at every body's distance (the wheelsets' rails).
    let channel_at = |c: TrackChannel, offset: f64| -> Result<(Vec<f64>, Vec<f64>), SimulationError> {
        match records.get(c) {
            Some(r) => {
                let (x, slope) = r.sample(offset, steps)?;
                Ok((x, slope.into_iter().map(|s| s * v).collect()))
            }
            None => Ok((vec![0.0; steps], vec![0.0; steps])),
        }
    };
    let behind = |b: usize| x_lead - veh.bodies[b].cg_m[0];
    // Per wheelset: the four channels at its distance. The start: every
    // body on the rails' lateral line under it (no force jump at t = 0,
    // [`Vehicle::riding_on`]), a wheelset's from its own alignment samples;
    // the heading's rate by the difference of the line's slope over one
    // sample.
    let mut rails: Vec<Vec<RailPositions>> = Vec::with_capacity(veh.wheelsets.len());
    let mut line = vec![[0.0; 4]; nb];
    let line_of = |a: &[f64], da: &[f64]| {
        let next = da.get(1).copied().unwrap_or(da[0]);
        [a[0], da[0] / v, da[0], (next - da[0]) / ds]
    };
    for w in &veh.wheelsets {
        let off = -behind(w.body);
        let (a, da) = channel_at(TrackChannel::Alignment, off)?;
        line[w.body] = line_of(&a, &da);
        let (g, dg) = channel_at(TrackChannel::Gauge, off)?;
        let (p, dp) = channel_at(TrackChannel::VerticalProfile, off)?;
        let (c, dc) = channel_at(TrackChannel::CrossLevel, off)?;
        let mut list = Vec::with_capacity(steps);
        for k in 0..steps {
            let s = k as f64 * ds + off;
            let wid = job.track.design.at(s).gauge_widening_m;
            let dwid = (job.track.design.at(s + 0.5 * ds).gauge_widening_m
                - job.track.design.at(s - 0.5 * ds).gauge_widening_m)
                / h;
            let (gg, dgg) = (g[k] + wid, dg[k] + dwid);
            list.push(RailPositions {
                lateral_m: [a[k] - 0.5 * gg, a[k] + 0.5 * gg],
                lateral_rate_m_s: [da[k] - 0.5 * dgg, da[k] + 0.5 * dgg],
                vertical_m: [p[k] - 0.5 * c[k], p[k] + 0.5 * c[k]],
                vertical_rate_m_s: [dp[k] - 0.5 * dc[k], dp[k] + 0.5 * dc[k]],
                deflection_rate_m_s: [0.0; 2],
            });
        }
        rails.push(list);
    }
    // The other bodies' lines (the start's fallback where the suspension
    // does not hold them, [`Vehicle::riding_on`]).
    if let Some(r) = records.get(TrackChannel::Alignment) {
        for (b, l) in line.iter_mut().enumerate().filter(|(b, _)| !veh.wheelsets.iter().any(|w| w.body == *b)) {
            let (a, slope) = r.sample(-behind(b), 2)?;
            *l = line_of(&a, &slope.iter().map(|s| s * v).collect::<Vec<_>>());
        }
    }
    let x0 = veh.riding_on(&line);
    // The packed samples: design, track motion and rate per body, rails per wheelset.
    let motion_at = |s0: f64, out: &mut [f64]| {
        for b in 0..nb {
            let sb = s0 + veh.bodies[b].cg_m[0];
            let (y, psi) = job.track.design.relative_position(s0, sb);
            veh.track_motion(b, y, psi, job.track.design.at(sb).cant_rad, out);
        }
    };
    let mut data = Vec::with_capacity(steps);
    let (mut tp, mut tm) = (vec![0.0; 6 * nb], vec![0.0; 6 * nb]);
    let mut t0 = vec![0.0; 6 * nb];
    for k in 0..steps {
        let s_origin = k as f64 * ds - x_lead;
        let mut u = vec![0.0; nb * PER_BODY + veh.wheelsets.len() * PER_WHEELSET];
        motion_at(s_origin, &mut t0);
        motion_at(s_origin + 0.5 * ds, &mut tp);
        motion_at(s_origin - 0.5 * ds, &mut tm);
        for b in 0..nb {
            let d = job.track.design.at(s_origin + veh.bodies[b].cg_m[0]);
            let o = b * PER_BODY;
            u[o] = d.curvature_1_m;
            u[o + 1] = d.curvature_rate_1_m2;
            u[o + 2] = d.cant_rad;
            for i in 0..6 {
                u[o + 3 + i] = t0[6 * b + i];
                u[o + 9 + i] = (tp[6 * b + i] - tm[6 * b + i]) / h;
            }
        }
        for (w, list) in rails.iter().enumerate() {
            let r = &list[k];
            let o = nb * PER_BODY + w * PER_WHEELSET;
            u[o..o + 8].copy_from_slice(&[
                r.lateral_m[0],
                r.lateral_m[1],
                r.vertical_m[0],
                r.vertical_m[1],
                r.lateral_rate_m_s[0],
                r.lateral_rate_m_s[1],
                r.vertical_rate_m_s[0],
                r.vertical_rate_m_s[1],
            ]);
        }
        data.push(u);
    }
    let samples = Samples { nb, data, h };
    // Every model input: its channel at its body's distance (the gauge with
    // the design's widening).
    let mut model_inputs = Vec::with_capacity(model.ninput());
    for inp in &model.inputs {
        let off = -behind(inp.body);
        let (mut x, mut dx) = channel_at(inp.channel, off)?;
        if inp.channel == TrackChannel::Gauge {
            for k in 0..steps {
                let s = k as f64 * ds + off;
                x[k] += job.track.design.at(s).gauge_widening_m;
                dx[k] += (job.track.design.at(s + 0.5 * ds).gauge_widening_m
                    - job.track.design.at(s - 0.5 * ds).gauge_widening_m)
                    / h;
            }
        }
        model_inputs.push((x, dx));
    }
    // Outputs: the user's and every DOF (for the wheel forces).
    let user: Vec<Output> = if job.outputs.is_empty() {
        vec![Output::default_for(model, job.params)?]
    } else {
        job.outputs.iter().map(|o| Output::parse(model, job.params, o)).collect::<Result<_, _>>()?
    };
    let sys = job.asm.system_at(job.params, v)?;
    let (states, accel_user, integration) = match job.integration {
        Integration::Linear => {
            crate::response::check_stable(&crate::response::state_eigenvalues(&sys)?, v)
                .map_err(SimulationError::Unstable)?;
            linear_states(job, &sys, &samples, &model_inputs, &user, steps, &x0[..2 * n])?
        }
        Integration::Nonlinear(integ) => {
            let ode = WholeTrackOde::new(veh, v)?;
            let st = nonlinear_states(&ode, &samples, &integ, steps, h, &x0)?;
            (st, None, format!("nonlinear (Rosenbrock23, rtol {}, atol {})", integ.rtol, integ.atol))
        }
    };
    // Output channels from the states.
    let mut channels = Vec::new();
    for (oi, o) in user.iter().enumerate() {
        let c = o.dense(n);
        for quantity in [Quantity::Displacement, Quantity::Velocity, Quantity::Acceleration] {
            let series: Vec<f64> = match quantity {
                Quantity::Displacement => states.iter().map(|x| (0..n).map(|j| c[j] * x[j]).sum()).collect(),
                Quantity::Velocity => states.iter().map(|x| (0..n).map(|j| c[j] * x[n + j]).sum()).collect(),
                Quantity::Acceleration => match &accel_user {
                    Some(a) => a[oi].clone(),
                    None => {
                        // Central differences of the velocity (nonlinear run).
                        let vel: Vec<f64> = states.iter().map(|x| (0..n).map(|j| c[j] * x[n + j]).sum()).collect();
                        (0..vel.len())
                            .map(|k| {
                                let (a, b) = (k.saturating_sub(1), (k + 1).min(vel.len() - 1));
                                (vel[b] - vel[a]) / ((b - a).max(1) as f64 * h)
                            })
                            .collect()
                    }
                },
            };
            channels.push(OutputHistory {
                channel: format!("{}_{}", o.name, quantity.name()),
                unit: quantity.unit(o.rotation),
                values: series,
            });
        }
    }
    // Wheel forces from the states.
    let mut wheels: Vec<WheelHistory> = Vec::new();
    for w in &veh.wheelsets {
        for side in ["left", "right"] {
            wheels.push(WheelHistory {
                wheelset: w.name.clone(),
                side,
                y_n: Vec::with_capacity(steps),
                q_n: Vec::with_capacity(steps),
                y_over_q: Vec::with_capacity(steps),
                lifted: 0,
                flange_samples: 0,
                above_nadal: 0,
                rail_deflection_m: Vec::new(),
                rail_vertical_deflection_m: Vec::new(),
            });
        }
    }
    let mut sum_y: Vec<(String, Vec<f64>)> =
        veh.wheelsets.iter().map(|w| (w.name.clone(), Vec::with_capacity(steps))).collect();
    let nadal: Vec<Option<f64>> = veh.wheelsets.iter().map(|w| nadal_limit_of(w.law.as_ref())).collect();
    for (k, x) in states.iter().enumerate() {
        let u = &samples.data[k];
        let s = Unpacked { u, nb };
        let (q, qd) = (&x[..n], &x[n..2 * n]);
        let (_, full) = suspension_and_inertia(veh, &s, v, q, qd);
        for (wi, w) in veh.wheelsets.iter().enumerate() {
            let lf = load_factor(&s.design(w.body), v);
            let (fw, _, _): (WheelsetForces, _, _) = veh
                .supported_forces(wi, x, s.rails(wi), &local(&s, w.body), v, &full, lf)
                .map_err(|e| SimulationError::Spec(format!("wheel-rail forces at t = {} s: {e}", k as f64 * h)))?;
            let rail = veh.rail_states(wi).filter(|o| x.len() >= o + 2);
            let vertical = veh.vertical_rail_states(wi).filter(|o| x.len() >= o + 2);
            for (i, side) in [(LEFT, Side::Left), (RIGHT, Side::Right)] {
                let wh = &mut wheels[2 * wi + i];
                if let Some(o) = rail {
                    wh.rail_deflection_m.push(x[o + i]);
                }
                if let Some(o) = vertical {
                    wh.rail_vertical_deflection_m.push(x[o + i]);
                }
                let (y, qq) = (fw.guiding_force_n(side), fw.wheel_load_n(side));
                wh.y_n.push(y);
                wh.q_n.push(qq);
                if qq > 0.0 {
                    let yq = y / qq;
                    wh.y_over_q.push(yq);
                    if nadal[wi].is_some_and(|lim| yq > lim) {
                        wh.above_nadal += 1;
                    }
                } else {
                    wh.lifted += 1;
                    wh.y_over_q.push(0.0);
                }
                if fw.contacts.iter().filter(|c| c.side == side).count() > 1 {
                    wh.flange_samples += 1;
                }
            }
            sum_y[wi].1.push(-fw.force_y_n);
        }
    }
    // Sections: each curve body, the samples with every wheelset on it.
    let mut sections = Vec::new();
    let mut k_curve = 0;
    while let Some((a, b)) = job.track.design.curve_body(k_curve) {
        let (from, to) = (a + (x_lead - x_last), b);
        let idx: Vec<usize> = (0..steps).filter(|&k| (k as f64 * ds) >= from && (k as f64 * ds) <= to).collect();
        if !idx.is_empty() {
            let pick = |x: &[f64]| idx.iter().map(|&k| x[k]).collect::<Vec<f64>>();
            let mut ws = Vec::new();
            for wh in &wheels {
                let (y, q, yq) = (pick(&wh.y_n), pick(&wh.q_n), pick(&wh.y_over_q));
                if let (Some(py), Some(pq), Some(pyq)) = (percentiles(&y), percentiles(&q), percentiles(&yq)) {
                    ws.push(WheelSection {
                        wheelset: wh.wheelset.clone(),
                        side: wh.side,
                        y_n: py,
                        q_n: pq,
                        y_over_q: pyq,
                        y_over_q_2m: percentiles(&sliding_mean(&yq, ds)),
                    });
                }
            }
            let mut wss = Vec::new();
            for (name, sy) in &sum_y {
                let x = pick(sy);
                if let Some(p) = percentiles(&x) {
                    wss.push(WheelsetSection {
                        wheelset: name.clone(),
                        sum_y_n: p,
                        sum_y_2m_n: percentiles(&sliding_mean(&x, ds)),
                    });
                }
            }
            let e = job
                .track
                .design
                .elements
                .iter()
                .filter(|e| e.kind == crate::inputs::geometry::ElementKind::Curve)
                .nth(k_curve);
            sections.push(SectionStatistics {
                curve: k_curve,
                radius_m: e.map_or(f64::NAN, |e| 1.0 / e.curvature_1_m[0].abs()),
                from_m: from,
                to_m: to,
                samples: idx.len(),
                wheels: ws,
                wheelsets: wss,
            });
        }
        k_curve += 1;
    }
    let channel_stats: Vec<ChannelStat> = channels
        .iter()
        .map(|OutputHistory { channel, values: x, .. }| ChannelStat {
            channel: channel.clone(),
            rms: super::TimeHistory::rms(x),
            peak: x.iter().fold(0.0f64, |m, v| m.max(v.abs())),
        })
        .collect();
    for c in &channel_stats {
        if !(c.rms.is_finite() && c.peak.is_finite()) {
            return Err(SimulationError::NonFinite(format!("output channel {}", c.channel)));
        }
    }
    let notes = vec![
        "section statistics in the style of EN 14363 (percentiles of Y, Q, Y/Q and Sum Y, raw and 2 m sliding means, over each curve body with every wheelset on it); not a certification: the standard's test conditions, zones and evaluation rules are not reproduced".to_string(),
        format!("the leading wheelset starts at s = 0, every body on the rails' lateral line under it and moving with it; the run ends when the last wheelset leaves the track ({:.1} m)", length),
    ];
    Ok(WholeTrackRun {
        track: job.track.name.clone(),
        contact: veh.wheelsets.iter().map(|w| format!("{}: {}", w.name, w.law.name())).collect(),
        integration,
        track_support: match job.integration {
            Integration::Nonlinear(_) => veh.describe_track_support(),
            Integration::Linear => RailSupport::describe_track(None),
        },
        speed_m_s: v,
        step_s: h,
        duration_s: (steps - 1) as f64 * h,
        irregularities: records.note.clone(),
        distance_m: (0..steps).map(|k| k as f64 * ds).collect(),
        channels,
        wheels,
        sum_y: sum_y.into_iter().map(|(wheelset, sum_y_n)| SumYHistory { wheelset, sum_y_n }).collect(),
        channel_stats,
        sections,
        notes,
        records: (!records.records.is_empty()).then_some(records),
    })
}

/// The linear run: the states `[q; q']` at every sample and the user
/// outputs' accelerations.
type LinearStates = (Vec<Vec<f64>>, Option<Vec<Vec<f64>>>, String);

fn linear_states(
    job: &WholeTrackJob,
    sys: &System,
    samples: &Samples,
    inputs: &[(Vec<f64>, Vec<f64>)],
    user: &[Output],
    steps: usize,
    x0: &[f64],
) -> Result<LinearStates, SimulationError> {
    let veh = job.vehicle;
    let model = &job.asm.model;
    let n = model.ndof();
    let ni = model.ninput();
    let v = job.speed_m_s;
    let h = samples.h;
    // The model's track inputs and one force input per DOF.
    let mut b = DMatrix::zeros(n, ni + n);
    let mut br = DMatrix::zeros(n, ni + n);
    b.columns_mut(0, ni).copy_from(&sys.b);
    br.columns_mut(0, ni).copy_from(&sys.b_rate);
    for i in 0..n {
        b[(i, ni + i)] = 1.0;
    }
    let ext = System::new(sys.m.clone(), sys.c.clone(), sys.k.clone(), b, Some(br))?;
    let plant = crate::statespace::Plant::from_system(&ext)?;
    let disc = first_order_hold(&plant, h)?;
    let mut outs: Vec<Output> = user.to_vec();
    for name in model.dof_names() {
        outs.push(Output::parse(model, job.params, &name)?);
    }
    let map = OutputMap::new(&outs, &plant)?;
    let stepper = Stepper::new(&disc, &map, Dyn(2 * n), Dyn(ni + n))?;
    // The track inputs, then the curve's forces.
    let mut u: Vec<Vec<f64>> = Vec::with_capacity(ni + n);
    let mut du: Vec<Vec<f64>> = Vec::with_capacity(ni + n);
    for (x, dx) in inputs {
        u.push(x.clone());
        du.push(dx.clone());
    }
    for _ in 0..n {
        u.push(vec![0.0; steps]);
        du.push(vec![0.0; steps]);
    }
    // The curve's forces on every DOF (the states' own forces are in the matrices).
    let zero = vec![0.0; n];
    for (k, sample) in samples.data.iter().enumerate().take(steps) {
        let s = Unpacked { u: sample, nb: samples.nb };
        let (mut f, _) = suspension_and_inertia(veh, &s, v, &zero, &zero);
        for (wi, w) in veh.wheelsets.iter().enumerate() {
            let fw = w
                .law
                .forces(&Default::default(), &RailPositions::default(), &local(&s, w.body), v)
                .map_err(|e| SimulationError::Spec(e.to_string()))?;
            veh.add_wheelset(wi, &fw, &mut f);
        }
        for (i, fi) in f.iter().enumerate() {
            u[ni + i][k] = *fi;
        }
    }
    let nc = stepper.nchannel();
    let mut out = vec![0.0; steps * nc];
    stepper.run(x0, &u, &du, steps, Some(&mut out))?;
    let nu = user.len();
    let col = |c: usize| (0..steps).map(|k| out[k * nc + c]).collect::<Vec<f64>>();
    let mut states = vec![vec![0.0; 2 * n]; steps];
    for j in 0..n {
        let (d, vel) = (col(3 * (nu + j)), col(3 * (nu + j) + 1));
        for k in 0..steps {
            states[k][j] = d[k];
            states[k][n + j] = vel[k];
        }
    }
    let acc: Vec<Vec<f64>> = (0..nu).map(|o| col(3 * o + 2)).collect();
    Ok((states, Some(acc), "linear (the model's matrices, first-order hold)".into()))
}

/// The nonlinear run: adaptive Rosenbrock steps, the states at the sample
/// times by cubic Hermite interpolation.
fn nonlinear_states(
    ode: &WholeTrackOde,
    samples: &Samples,
    integ: &Rosenbrock23,
    steps: usize,
    h: f64,
    x0: &[f64],
) -> Result<Vec<Vec<f64>>, SimulationError> {
    let mut states: Vec<Vec<f64>> = Vec::with_capacity(steps);
    let mut prev: Option<(f64, Vec<f64>, Vec<f64>)> = None;
    let mut obs = |t: f64, x: &[f64], dx: &[f64], _f: ForceState| {
        if let Some((t0, x0, d0)) = &prev {
            let dt = t - t0;
            while states.len() < steps && (states.len() as f64 * h) <= t + 1e-12 * h {
                let s = ((states.len() as f64 * h - t0) / dt).clamp(0.0, 1.0);
                let (h00, h10, h01, h11) = (
                    2.0 * s.powi(3) - 3.0 * s * s + 1.0,
                    s.powi(3) - 2.0 * s * s + s,
                    -2.0 * s.powi(3) + 3.0 * s * s,
                    s.powi(3) - s * s,
                );
                states.push(
                    (0..x.len()).map(|j| h00 * x0[j] + h10 * dt * d0[j] + h01 * x[j] + h11 * dt * dx[j]).collect(),
                );
            }
        } else if states.is_empty() {
            states.push(x.to_vec());
        }
        prev = Some((t, x.to_vec(), dx.to_vec()));
    };
    let t_end = (steps - 1) as f64 * h;
    integ.integrate(ode, samples, (0.0, x0), t_end, h, &mut obs)?;
    if states.len() < steps {
        return Err(SimulationError::Spec(format!(
            "the integration stopped after {} of {steps} samples",
            states.len()
        )));
    }
    Ok(states)
}
