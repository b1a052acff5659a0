//! CPU time (not wall time) of the jobs of `benches/eigen.rs`, best of N
//! runs each, on one thread (rayon's pool of one): a loaded, shared machine inflates wall time by
//! other sessions' work, not the CPU time of this process (CPU cache
//! contention still shows). Run:
//! `cargo run --release --example stability_cpu_time [-- --quick]`.
//!
//! - one decomposition of emu17's 34 x 34 A(100 km/h) with vectors and
//!   `V^-1` (`linalg::eigen::decompose`), eigenvalues only;
//! - `eigen` (vectors, no `V^-1`) of the 68- and 272-state trains;
//! - `stability::critical_speed` of emu17 on 20:400:5 km/h at 0.001 km/h
//!   (what `rail study --of critical-speed` computes per variant);
//! - `stability::root_locus` of emu17 and of the eight-coach train on
//!   20:400:20 km/h (the compute part of `rail stability`: vectors, labels,
//!   tracking, crossings; no start-up, plots or JSON), on a pool of one
//!   thread.

use rail_core::assemble::Assembler;
use rail_core::damped;
use rail_core::linalg::eigen::{decompose, eigen, eigenvalues, EigenOptions};
use rail_core::model::Model;
use rail_core::stability::{critical_speed, root_locus, StabilityCriterion};
use std::hint::black_box;
use std::path::Path;

/// CPU time of the process [s]: the pool of one thread does the parallel
/// parts, so the process's time is the work's.
fn cpu_seconds() -> f64 {
    let mut ts = libc::timespec { tv_sec: 0, tv_nsec: 0 };
    // SAFETY: clock_gettime writes the timespec it is given.
    unsafe { libc::clock_gettime(libc::CLOCK_PROCESS_CPUTIME_ID, &mut ts) };
    ts.tv_sec as f64 + ts.tv_nsec as f64 * 1e-9
}

fn best(label: &str, reps: usize, f: &mut dyn FnMut()) -> f64 {
    let mut b = f64::INFINITY;
    for _ in 0..reps {
        let c0 = cpu_seconds();
        f();
        b = b.min(cpu_seconds() - c0);
    }
    println!("{label:<48} {:>10.3} ms CPU (best of {reps})", b * 1e3);
    b
}

fn load(file: &str) -> (Assembler, Vec<f64>) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("models").join(file);
    let asm = Assembler::new(Model::from_path(&path).expect("model")).expect("assembler");
    let p = asm.parameters(&[]).expect("parameters");
    (asm, p)
}

fn state_matrix(asm: &Assembler, p: &[f64], v: f64) -> rail_core::nalgebra::DMatrix<f64> {
    let mats = asm.evaluate(p, Some(v)).expect("matrices");
    damped::state_matrix(&mats.m, &mats.c(), &mats.k()).expect("A").0
}

fn kmh(lo: f64, hi: f64, step: f64) -> Vec<f64> {
    let n = ((hi - lo) / step).round() as usize;
    (0..=n).map(|i| (lo + step * i as f64) / 3.6).collect()
}

fn main() {
    let quick = std::env::args().any(|a| a == "--quick");
    let r = |n: usize| if quick { n.div_ceil(10).max(1) } else { n };
    let opts = EigenOptions::default();
    let (coach, pc) = load("emu17.toml");
    let a = state_matrix(&coach, &pc, 100.0 / 3.6);
    best("decompose 34x34 (vectors, V^-1)", r(400), &mut || drop(black_box(decompose(&a, &opts))));
    best("eigenvalues 34x34", r(400), &mut || drop(black_box(eigenvalues(&a, &opts))));
    for (file, label) in [("emu17_x2.toml", "68x68"), ("emu17_x8.toml", "272x272")] {
        let (asm, p) = load(file);
        let a = state_matrix(&asm, &p, 100.0 / 3.6);
        best(&format!("eigen {label} (vectors)"), r(if label == "68x68" { 100 } else { 20 }), &mut || {
            drop(black_box(eigen(&a, &opts)))
        });
        best(&format!("eigenvalues {label}"), r(if label == "68x68" { 100 } else { 20 }), &mut || {
            drop(black_box(eigenvalues(&a, &opts)))
        });
    }
    let crit = StabilityCriterion::default();
    let one = rayon::ThreadPoolBuilder::new().num_threads(1).build().expect("pool");
    let (coarse, default_grid) = (kmh(20.0, 400.0, 20.0), kmh(20.0, 400.0, 5.0));
    best("critical_speed emu17, 20:400:5 km/h", r(100), &mut || {
        drop(black_box(critical_speed(&coach, &pc, &default_grid, &crit)))
    });
    best("root_locus emu17, 20:400:20 km/h", r(50), &mut || {
        one.install(|| drop(black_box(root_locus(&coach, &pc, &coarse, &crit, &mut |_, _| {}))))
    });
    let (train, pt) = load("emu17_x8.toml");
    best("root_locus emu17_x8, 20:400:20 km/h", r(3), &mut || {
        one.install(|| drop(black_box(root_locus(&train, &pt, &coarse, &crit, &mut |_, _| {}))))
    });
}
