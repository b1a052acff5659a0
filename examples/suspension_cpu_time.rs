//! CPU time of a 100 s nonlinear run (`rail simulate --nonlinear`: creep
//! saturation, Rosenbrock 2(3), FRA class 5 alignment, output at 500 Hz)
//! of the coach with its suspension elements (models/emu17_yaw_dampers.toml:
//! 4 Maxwell yaw dampers with a blow-off table, 2 lateral bump stops)
//! against the same run of the plain coach (models/emu17.toml), issue 23's
//! performance target (within 1.5x). Also the ratio per Rosenbrock step.
//! CPU time of the process, best of 3 (docs/suspension.md section 7). Run:
//! `cargo run --release --example suspension_cpu_time [SPEED_KMH]`
//! (default 100 km/h, below both linear critical speeds).

use rail_core::assemble::Assembler;
use rail_core::inputs::synthesis::Amplitudes;
use rail_core::model::Model;
use rail_core::nalgebra::Dyn;
use rail_core::response::System;
use rail_core::simulate::job::{simulate, NonlinearRun, SimulateJob, SimulateReport};
use rail_core::simulate::nonlinear::{NonlinearOptions, Rosenbrock23};
use rail_core::simulate::{SimulationError, Start};
use rail_core::track::TrackSpectrum;

fn cpu_seconds() -> f64 {
    let mut ts = libc::timespec { tv_sec: 0, tv_nsec: 0 };
    // SAFETY: clock_gettime writes the timespec it is given.
    unsafe { libc::clock_gettime(libc::CLOCK_PROCESS_CPUTIME_ID, &mut ts) };
    ts.tv_sec as f64 + ts.tv_nsec as f64 * 1e-9
}

fn run(file: &str, kmh: f64) -> (f64, SimulateReport) {
    let asm = Assembler::new(Model::from_path(std::path::Path::new(file)).expect("model")).expect("assembler");
    let p = asm.parameters(&[]).expect("parameters");
    let at = |n: &str| p[asm.model.parameter_index(n).expect("parameter")];
    let spectrum = TrackSpectrum::by_name("fra5-alignment").expect("spectrum");
    let system_at = |v: f64| -> Result<System, SimulationError> { Ok(asm.system_at(&p, v)?) };
    let v = kmh / 3.6;
    let job = SimulateJob {
        asm: &asm,
        params: &p,
        system_at: &system_at,
        spectrum: &spectrum,
        speed_m_s: v,
        length_m: 100.0 * v,
        rate_hz: 500.0,
        band_hz: (0.1, 50.0),
        amplitudes: Amplitudes::Deterministic,
        seed: 1,
        outputs: &[],
        start: Start::Rest,
        nonlinear: Some(NonlinearRun {
            options: NonlinearOptions {
                mu: 0.3,
                normal_load_n: at("N_w"),
                contact_half_distance_m: at("l_0"),
                flange: None,
            },
            integrator: Rosenbrock23 { rtol: 1e-4, atol: 1e-7, h_max: 1.0 / 500.0 },
        }),
        path_name: "dynamic",
    };
    let mut best = f64::INFINITY;
    let mut last = None;
    for _ in 0..3 {
        let c0 = cpu_seconds();
        let r = simulate(&job, Dyn(asm.model.nstate()), Dyn(asm.model.ninput())).expect("simulate");
        best = best.min(cpu_seconds() - c0);
        last = Some(r);
    }
    (best, last.expect("ran"))
}

fn main() {
    let kmh: f64 = std::env::args().nth(1).and_then(|s| s.parse().ok()).unwrap_or(100.0);
    let mut rows = Vec::new();
    for file in ["models/emu17.toml", "models/emu17_yaw_dampers.toml"] {
        let (cpu, r) = run(file, kmh);
        let (st, _) = r.nonlinear_stats.expect("nonlinear");
        let rms = r.channels.iter().find(|c| c.channel.quantity.name() == "displacement").map_or(0.0, |c| c.rms);
        println!(
            "{file}: {cpu:.3} s CPU (best of 3), {} steps, {} rejected, {} f evals, {} LU; car lateral RMS {:.4} mm",
            st.steps,
            st.rejected,
            st.f_evals,
            st.lu,
            rms * 1e3
        );
        rows.push((cpu, st.steps + st.rejected));
    }
    println!(
        "with / without the elements at {kmh} km/h: {:.2}x CPU, {:.2}x per attempted step",
        rows[1].0 / rows[0].0,
        (rows[1].0 / rows[1].1 as f64) / (rows[0].0 / rows[0].1 as f64)
    );
}
