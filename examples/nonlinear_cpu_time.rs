//! The rail side of the `nonlinear` bench (issue 22 item 8; issue 21's
//! "table construction under 100 ms per profile pair"): CPU time (not wall
//! time) of
//!
//! * `WheelsetTable::build` for the pair of models/wheelset_s1002.toml
//!   (S1002 on UIC60 1:40, default `TableOptions`: +-12 mm in 0.02 mm),
//!   best of 10;
//! * the continuation's constant-speed run
//!   (`simulate::continuation::constant_speed_run`: straight ideal track,
//!   the leading wheelset displaced by the continuation's 3 mm, the
//!   continuation's integrator) of the restrained wheelset for 10 s at 100,
//!   180 and 240 km/h, with the states written at 1 kHz (cubic Hermite between
//!   the accepted steps, from the states and their rates), best of 10;
//! * with `--coach=SECONDS` and `--coach-fastsim=SECONDS`, the same for
//!   models/emu17_s1002.toml at 100 km/h (the issue's "100 s of the emu17
//!   coach at 1 kHz output: at most 2 s CPU") with Polach's creep law and
//!   with the model's own, FASTSIM (about 25 times Polach's cost per run),
//!   best of 3 (`--best-of=N`), no peer (`--only-coach` leaves out the
//!   wheelset's runs).
//!
//! It writes into DIR what benches/nonlinear_peer.py needs to pose the same
//! equations in numpy: `table.json` (the contact table,
//! `WheelsetTable::export`) and `rail.json` (M, K, C of the model, the
//! contact law's constants, `ProfileWheelRail::forces` at a few states for
//! the peer's force check, and per speed the CPU time, the integrator's
//! statistics and the 1 kHz series). Run:
//! `cargo run --release --example nonlinear_cpu_time -- DIR [--coach=SECONDS] [--coach-fastsim=SECONDS] [--coach-peer=SECONDS] [--only-coach] [--best-of=N] [--coach-rail=MASS,STIFFNESS,DAMPING] [--rtol=X] [--atol=X]`
//! (`--coach-peer`: the coach with Polach's law for `nonlinear_peer.py --coach`;
//! `--coach-rail`: the coach's runs on a laterally flexible track, per rail
//! head kg, N/m and N s/m, docs/simulation.md "Lateral track flexibility";
//! `--rtol`, `--atol`: the integrator's tolerances instead of the
//! continuation's, docs/simulation.md "What the tolerances cost").

#[path = "../benches/common/cpu_time.rs"]
mod cpu_time;

use anyhow::{anyhow, bail, Context, Result};
use cpu_time::{best, cpu_seconds};
use rail_core::assemble::Assembler;
use rail_core::curving::vehicle::{laws_of, Vehicle, PROFILE_MU_DEFAULT};
use rail_core::inputs::profile::{TableOptions, WheelsetTable};
use rail_core::model::Model;
use rail_core::simulate::continuation::{constant_speed_run, ContinuationSpec};
use rail_core::simulate::nonlinear::Rosenbrock23;
use rail_core::wheelrail::profile::ContactModelOptions;
use rail_core::wheelrail::{RailPositions, TrackLocal, WheelsetMotion};
use serde_json::{json, Value};
use std::hint::black_box;
use std::path::{Path, PathBuf};

/// The runs' speeds [km/h]: the motion dies on the tread (below the
/// nonlinear critical speed 130 km/h, docs/simulation.md 6b), a limit
/// cycle in the hysteresis band (the continuation's onset is 220 km/h),
/// and a flange cycle above the onset.
const SPEEDS_KMH: [f64; 3] = [100.0, 180.0, 240.0];

/// Output rate of the series [Hz] (the 1 kHz).
const RATE_HZ: f64 = 1000.0;

fn load(name: &str) -> Result<(Assembler, Vehicle)> {
    load_with(name, None)
}

/// The model's vehicle; with `law`, every profile wheelset takes that creep
/// law instead of the model's (`Model::set_creep_law`, what `--creep` does).
fn load_with(name: &str, law: Option<&str>) -> Result<(Assembler, Vehicle)> {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("models").join(name);
    let mut model = Model::from_path(&path).map_err(|e| anyhow!("{}: {e}", path.display()))?;
    if let Some(law) = law {
        model.set_creep_law(law).map_err(|e| anyhow!("{name}: {e}"))?;
    }
    let asm = Assembler::new(model).map_err(|e| anyhow!("{name}: {e}"))?;
    let p = asm.parameters(&[]).map_err(|e| anyhow!("{name}: {e}"))?;
    let laws = laws_of(&asm.model, &p, None, None).map_err(|e| anyhow!("{name}: {e}"))?;
    let veh = Vehicle::new(&asm, &p, laws).map_err(|e| anyhow!("{name}: {e}"))?;
    Ok((asm, veh))
}

/// The leading wheelset (largest x of its body), as the continuation.
fn lead(veh: &Vehicle) -> usize {
    let x = |k: usize| veh.bodies[veh.wheelsets[k].body].cg_m[0];
    (0..veh.wheelsets.len()).fold(0, |b, k| if x(k) > x(b) { k } else { b })
}

/// One run at `v` from the continuation's start: the 1 kHz series
/// (`[t][state]`), the accepted and rejected steps and right-hand sides.
fn run(veh: &Vehicle, v: f64, duration: f64, integ: &Rosenbrock23, x0: &[f64]) -> Result<(Vec<Vec<f64>>, Value)> {
    let ns = x0.len();
    let samples = (duration * RATE_HZ).round() as usize + 1;
    let mut out: Vec<Vec<f64>> = Vec::with_capacity(samples);
    let mut prev: Option<(f64, Vec<f64>, Vec<f64>)> = None;
    let mut lost = false;
    let mut observe = |t: f64, x: &[f64], dx: &[f64], fs: rail_core::simulate::nonlinear::ForceState| {
        lost |= fs.contact_lost;
        if let Some((t0, x0, d0)) = &prev {
            let h = t - t0;
            while out.len() < samples {
                let ts = out.len() as f64 / RATE_HZ;
                if ts > t + 1e-12 {
                    break;
                }
                // Cubic Hermite on [t0, t] from the states and their rates.
                let s = ((ts - t0) / h).clamp(0.0, 1.0);
                let (h00, h10, h01, h11) = (
                    (1.0 + 2.0 * s) * (1.0 - s) * (1.0 - s),
                    s * (1.0 - s) * (1.0 - s),
                    s * s * (3.0 - 2.0 * s),
                    s * s * (s - 1.0),
                );
                out.push((0..ns).map(|i| h00 * x0[i] + h10 * h * d0[i] + h01 * x[i] + h11 * h * dx[i]).collect());
            }
        } else {
            out.push(x.to_vec());
        }
        prev = Some((t, x.to_vec(), dx.to_vec()));
    };
    let (_, stats) = constant_speed_run(veh, v, x0, duration, integ, &mut observe).map_err(|e| anyhow!("{e}"))?;
    if lost {
        bail!("{} at {} km/h: a wheelset left its contact table", veh.model, v * 3.6);
    }
    if out.len() != samples {
        bail!("{} samples written, expected {samples}", out.len());
    }
    let st = json!({"steps": stats.steps, "rejected": stats.rejected, "f_evals": stats.f_evals, "lu": stats.lu, "jacobians": stats.jacobians});
    Ok((out, st))
}

/// The coach with Polach's law for the peer (`--coach-peer=SECONDS`, a
/// short run: Python takes minutes per simulated second of the coach): its
/// matrices at 100 km/h, each wheelset's DOFs and axle load, the run's CPU
/// time (best of 3) and every wheelset's `y` at 1 kHz.
fn coach_peer(seconds: f64, integ: &Rosenbrock23, disturbance_m: f64) -> Result<Value> {
    let (_, cv) = load_with("emu17_s1002.toml", Some("polach"))?;
    let v = 100.0 / 3.6;
    let mut x0 = vec![0.0; cv.nstate()];
    x0[cv.wheelsets[lead(&cv)].y] = disturbance_m;
    let mut res = None;
    let mut cpu = f64::INFINITY;
    for _ in 0..3 {
        let t = cpu_seconds();
        res = Some(run(&cv, v, seconds, integ, &x0));
        cpu = cpu.min(cpu_seconds() - t);
    }
    let (series, stats) = res.ok_or_else(|| anyhow!("no run"))??;
    println!("emu17_s1002 (Polach) {seconds} s at 100 km/h for the peer: {cpu:.3} s CPU (best of 3), {stats}");
    let (k_o, c_o) = cv.other_matrices(v).map_err(|e| anyhow!("{e}"))?;
    let ws: Vec<Value> = cv
        .wheelsets
        .iter()
        .map(|w| {
            let y: Vec<f64> = series.iter().map(|s| s[w.y]).collect();
            json!({"name": w.name, "y_index": w.y, "yaw_index": w.yaw, "axle_load_n": w.axle_load_n, "y": y,
                   "z": w.z, "roll": w.roll})
        })
        .collect();
    Ok(json!({"model": cv.model, "speed_m_s": v, "duration_s": seconds, "cpu_s": cpu, "stats": stats,
        "mass": cv.mass, "k_susp": matrix(&cv.k_susp), "c_susp": matrix(&cv.c_susp), "k_other": matrix(&k_o),
        "c_other": matrix(&c_o), "start": x0, "wheelsets": ws}))
}

/// The leading wheelset's frequency [Hz] over the last half of the run (at
/// most 10 s): upward crossings of the mean of `y` (linear between the 1
/// kHz samples), the number of whole periods between the first and the
/// last over the time between them; `None` with fewer than two.
fn lead_frequency_hz(series: &[Vec<f64>], y: usize, duration: f64) -> Option<f64> {
    let n = ((0.5 * duration).min(10.0) * RATE_HZ) as usize;
    let tail = &series[series.len().saturating_sub(n)..];
    let t0 = (series.len() - tail.len()) as f64 / RATE_HZ;
    let mean = tail.iter().map(|s| s[y]).sum::<f64>() / tail.len().max(1) as f64;
    let ups: Vec<f64> = tail
        .windows(2)
        .enumerate()
        .filter(|(_, w)| w[0][y] < mean && w[1][y] >= mean)
        .map(|(k, w)| t0 + (k as f64 + (mean - w[0][y]) / (w[1][y] - w[0][y])) / RATE_HZ)
        .collect();
    (ups.len() >= 2).then(|| (ups.len() - 1) as f64 / (ups[ups.len() - 1] - ups[0]))
}

fn matrix(m: &rail_core::nalgebra::DMatrix<f64>) -> Value {
    json!((0..m.nrows()).map(|i| (0..m.ncols()).map(|j| m[(i, j)]).collect::<Vec<f64>>()).collect::<Vec<_>>())
}

fn main() -> Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    // A positive number after `flag`, if given: `--coach=SECONDS` (Polach)
    // and `--coach-fastsim=SECONDS` (the model's FASTSIM), the coach's runs
    // and their lengths; `--rtol=X`, `--atol=X`, the integrator's
    // tolerances instead of the continuation's (rtol 1e-4, atol 1e-7).
    let positive = |flag: &str, what: &str| -> Result<Option<f64>> {
        match args.iter().find_map(|a| a.strip_prefix(flag)) {
            None => Ok(None),
            Some(s) => match s.parse::<f64>() {
                Ok(x) if x.is_finite() && x > 0.0 => Ok(Some(x)),
                _ => bail!("{flag}{s}: expected a positive {what}"),
            },
        }
    };
    let seconds = |flag: &str| positive(flag, "number of seconds");
    let known = [
        "--coach=",
        "--coach-fastsim=",
        "--coach-peer=",
        "--only-coach",
        "--best-of=",
        "--coach-rail=",
        "--rtol=",
        "--atol=",
    ];
    let (rtol, atol) = (positive("--rtol=", "tolerance")?, positive("--atol=", "tolerance")?);
    let coach_rail = match args.iter().find_map(|a| a.strip_prefix("--coach-rail=")) {
        None => None,
        Some(s) => {
            let x: Vec<f64> = s.split(',').filter_map(|t| t.parse().ok()).collect();
            if x.len() != 3 {
                bail!("--coach-rail={s}: expected MASS,STIFFNESS,DAMPING in kg, N/m, N s/m");
            }
            Some(rail_core::wheelrail::RailSupport { mass_kg: x[0], stiffness_n_m: x[1], damping_n_s_m: x[2] })
        }
    };
    // `--best-of=N`: the coach's runs per row (3 by default).
    let best_of = match args.iter().find_map(|a| a.strip_prefix("--best-of=")) {
        None => 3,
        Some(s) => match s.parse::<usize>() {
            Ok(k) if k > 0 => k,
            _ => bail!("--best-of={s}: expected a positive whole number"),
        },
    };
    if let Some(a) = args.iter().find(|a| a.starts_with("--") && !known.iter().any(|k| a.starts_with(k))) {
        bail!("unknown option {a}: expected one of {}", known.join(", "));
    }
    let coach = [(seconds("--coach-fastsim=")?, None), (seconds("--coach=")?, Some("polach"))];
    let dir = match args.iter().find(|a| !a.starts_with("--")) {
        Some(d) => PathBuf::from(d),
        None => bail!(
            "usage: nonlinear_cpu_time DIR [--coach=SECONDS] [--coach-fastsim=SECONDS] [--only-coach] [--best-of=N] [--rtol=X] [--atol=X]"
        ),
    };
    std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
    let (asm, veh) = load("wheelset_s1002.toml")?;
    let e = asm.model.wheelsets.first().ok_or_else(|| anyhow!("wheelset_s1002: no [[wheelset]]"))?;
    let p = e.profiles.as_ref().ok_or_else(|| anyhow!("wheelset_s1002: no profiles"))?;
    let opts = TableOptions::default();
    let mut table = None;
    let build_s = best("WheelsetTable::build s1002/uic60 (default options)", &mut || {
        table = Some(WheelsetTable::build(black_box(&p.geometry), &opts, p.description.clone()));
    });
    let table = table.ok_or_else(|| anyhow!("no table"))?.map_err(|e| anyhow!("{e}"))?;
    println!("table: {} states, {} jumps", table.len(), table.jumps.len());
    let path = dir.join("table.json");
    std::fs::write(&path, serde_json::to_string(&table.export())?).with_context(|| format!("{}", path.display()))?;

    // The same integrator and start as the continuation (rail hunting).
    let spec = ContinuationSpec::defaults(vec![1.0, 2.0]);
    let integ = Rosenbrock23 {
        rtol: rtol.unwrap_or(spec.integrator.rtol),
        atol: atol.unwrap_or(spec.integrator.atol),
        ..spec.integrator
    };
    let w = &veh.wheelsets[lead(&veh)];
    let n = veh.n;
    let mut x0 = vec![0.0; 2 * n];
    x0[w.y] = spec.disturbance_m;

    // The law's forces at a few states (centred, tread, flange, with yaw
    // and rates), for the peer's check of its transcription.
    let checks = [
        (0.0, 0.0, 0.0, 0.0),
        (2e-3, 0.0, 0.0, 0.0),
        (2e-3, 0.02, 1e-3, -0.01),
        (-4e-3, -0.03, -2e-3, 0.05),
        (7e-3, 0.0, 0.0, 0.0),
        (7e-3, 0.05, -1.5e-3, 0.1),
        (-7.5e-3, -0.1, 2e-3, -0.2),
    ];
    let mut forces = Vec::new();
    for v_kmh in [100.0, 180.0] {
        for &(y, dy, yaw, dyaw) in &checks {
            let m = WheelsetMotion { y, dy, yaw, dyaw, z: None, roll: None };
            let f = w
                .law
                .forces(&m, &RailPositions::default(), &TrackLocal::default(), v_kmh / 3.6)
                .map_err(|e| anyhow!("forces at y = {y}: {e}"))?;
            let contacts: Vec<Value> = f
                .contacts
                .iter()
                .map(|c| {
                    json!({"side": if c.side == rail_core::inputs::profile::Side::Left { 0 } else { 1 },
                       "normal_n": c.normal_force_n, "creepage": c.creepage, "creep_n": c.creep_force_n,
                       "angle_rad": c.contact_angle_rad})
                })
                .collect();
            forces.push(json!({"speed_m_s": v_kmh / 3.6, "y": y, "dy": dy, "yaw": yaw, "dyaw": dyaw,
                "force_y_n": f.force_y_n, "moment_z_n_m": f.moment_z_n_m, "contacts": contacts}));
        }
    }

    let mut runs = Vec::new();
    let only_coach = args.iter().any(|a| a == "--only-coach");
    for v_kmh in SPEEDS_KMH.into_iter().filter(|_| !only_coach) {
        let v = v_kmh / 3.6;
        let (k_o, c_o) = veh.other_matrices(v).map_err(|e| anyhow!("{e}"))?;
        let mut series = None;
        let cpu = best(&format!("wheelset_s1002 10 s at {v_kmh} km/h, 1 kHz output"), &mut || {
            series = Some(run(&veh, v, 10.0, &integ, &x0));
        });
        let (series, stats) = series.ok_or_else(|| anyhow!("no run"))??;
        runs.push(json!({"speed_m_s": v, "cpu_s": cpu, "stats": stats, "k_other": matrix(&k_o),
            "c_other": matrix(&c_o), "series": series}));
    }
    let rail = json!({
        "model": veh.model,
        "dof_names": veh.dof_names,
        "y_index": w.y, "yaw_index": w.yaw,
        "mass": veh.mass, "k_susp": matrix(&veh.k_susp), "c_susp": matrix(&veh.c_susp),
        "axle_load_n": w.axle_load_n, "mu": PROFILE_MU_DEFAULT,
        "law": w.law.name(), "options": format!("{:?}", ContactModelOptions::default()),
        "integrator": {"rtol": integ.rtol, "atol": integ.atol, "h_max": integ.h_max,
                       "rate_atol_factor": 2.0 * std::f64::consts::PI * 10.0},
        "start": x0, "duration_s": 10.0, "rate_hz": RATE_HZ,
        "table_build_cpu_s": build_s, "table_states": table.len(),
        "forces": forces, "runs": runs,
    });
    let mut doc = rail;
    if let Some(seconds) = seconds("--coach-peer=")? {
        doc["coach_peer"] = coach_peer(seconds, &integ, spec.disturbance_m)?;
    }
    // The coach with the model's creep law (FASTSIM, its default) and with
    // Polach's, the wheelset's: the law is most of the cost.
    let mut rows = Vec::new();
    for (duration, law) in coach.into_iter().filter_map(|(d, l)| d.map(|d| (d, l))) {
        {
            let (_, cv) = load_with("emu17_s1002.toml", law)?;
            let cv = cv.with_rail_support(coach_rail).map_err(|e| anyhow!("--coach-rail: {e}"))?;
            let cw = &cv.wheelsets[lead(&cv)];
            let mut x0 = vec![0.0; cv.nstate()];
            x0[cw.y] = spec.disturbance_m;
            let v = 100.0 / 3.6;
            let mut res = None;
            let (c0, mut best_cpu) = (cpu_seconds(), f64::INFINITY);
            for _ in 0..best_of {
                let t = cpu_seconds();
                res = Some(run(&cv, v, duration, &integ, &x0));
                best_cpu = best_cpu.min(cpu_seconds() - t);
            }
            let (series, stats) = res.ok_or_else(|| anyhow!("no run"))??;
            let y = series.iter().rev().take(2000).map(|s| s[cw.y]);
            let (lo, hi) = y.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), y| (a.min(y), b.max(y)));
            let freq = lead_frequency_hz(&series, cw.y, duration);
            let name = cw.law.name();
            println!(
                "emu17_s1002 ({name}; {}) {duration} s at 100 km/h, 1 kHz output: {best_cpu:.3} s CPU (best of {best_of}, \
                 {:.1} s in all), {stats}, lead amplitude {:.3} mm, {:?} Hz",
                coach_rail.map_or_else(|| "rigid rails".to_string(), |r| r.describe()),
                cpu_seconds() - c0,
                0.5 * (hi - lo) * 1e3,
                freq
            );
            rows.push(json!({"model": cv.model, "law": name, "speed_m_s": v, "duration_s": duration,
                "cpu_s": best_cpu, "stats": stats, "samples": series.len(), "rail_support": coach_rail,
                "lead_amplitude_last_2s_m": 0.5 * (hi - lo), "lead_frequency_hz": freq}));
        }
    }
    doc["coach"] = json!(rows);
    let path = dir.join("rail.json");
    std::fs::write(&path, serde_json::to_string(&doc)?).with_context(|| format!("{}", path.display()))?;
    println!("wrote {} and {}", dir.join("table.json").display(), path.display());
    Ok(())
}
