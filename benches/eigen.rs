//! The eigen-solver and the stability computations, in process.
//!
//! `eigen_emu17_34x34`: one damped eigen-decomposition of the emu17 coach's
//! 34 x 34 state matrix `A(v) = [0 I; -M^-1 K(v), -M^-1 C(v)]`
//! (models/emu17.toml, 17 DOFs) at 100 km/h:
//!
//! - `new_decompose`: `rail_core::linalg::eigen::decompose` (Hessenberg,
//!   Francis QR, back-substituted vectors, residual check, `V^-1`);
//! - `new_eigen`: the same without `V^-1` (`eigen`);
//! - `new_eigenvalues`: eigenvalues only (`eigenvalues`);
//! - `old_damped_eigen`: the solver it replaced, `damped::eigen` before
//!   issue 9, kept in `benches/support/old_eigen.rs` (balancing, nalgebra's
//!   Schur, one complex LU of inverse iteration per eigenvalue, `V^-1` by a
//!   complex LU).
//!
//! `eigen_trains`: the same for the trains of benches/make_train.py,
//! models/emu17_x2.toml (68 states) and models/emu17_x8.toml (272 states,
//! the blocked Hessenberg reduction), at 100 km/h, plus `spectrum` (the
//! eigenvalues with H kept) and `one_vector` (one eigenvector from it by
//! inverse iteration on H, what the stability grid computes per label).
//!
//! `stability_compute`: the library calls behind `rail stability` and
//! `rail study` without start-up, plots or JSON: `root_locus` of emu17 and
//! of the eight-coach train on 20:400:20 km/h (vectors, labels, tracking,
//! every crossing), and `critical_speed` of emu17 on the default grid
//! 20:400:5 km/h (what `rail study --of critical-speed` computes per
//! variant), all at 0.001 km/h, on one thread (rayon's pool of 1).
//!
//! Targets (issue 21): `new_decompose` <= 0.7 of numpy's dgeev + inverse on
//! the same matrix (`benches/eigen_peer.py`); `critical_speed` of emu17 <= 4
//! ms. Run with `cargo bench --bench eigen`.

#[path = "support/old_eigen.rs"]
mod old_eigen;

use criterion::{criterion_group, criterion_main, Criterion};
use rail_core::assemble::Assembler;
use rail_core::damped;
use rail_core::linalg::eigen::{decompose, eigen, eigenvalues, spectrum, EigenOptions};
use rail_core::model::Model;
use rail_core::stability::{critical_speed, root_locus, StabilityCriterion};
use std::hint::black_box;
use std::path::Path;

fn load(file: &str) -> (Assembler, Vec<f64>) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("models").join(file);
    let model = Model::from_path(&path).expect("model");
    let asm = Assembler::new(model).expect("assembler");
    let p = asm.parameters(&[]).expect("parameters");
    (asm, p)
}

fn state_matrix(asm: &Assembler, p: &[f64], v: f64) -> nalgebra::DMatrix<f64> {
    let mats = asm.evaluate(p, Some(v)).expect("matrices");
    damped::state_matrix(&mats.m, &mats.c(), &mats.k()).expect("A").0
}

fn kmh(lo: f64, hi: f64, step: f64) -> Vec<f64> {
    let n = ((hi - lo) / step).round() as usize;
    (0..=n).map(|i| (lo + step * i as f64) / 3.6).collect()
}

fn bench(c: &mut Criterion) {
    let (coach, pc) = load("emu17.toml");
    let a = state_matrix(&coach, &pc, 100.0 / 3.6);
    let opts = EigenOptions::default();
    let mut g = c.benchmark_group("eigen_emu17_34x34");
    g.bench_function("new_decompose", |b| b.iter(|| black_box(decompose(black_box(&a), &opts).expect("decompose"))));
    g.bench_function("new_eigen", |b| b.iter(|| black_box(eigen(black_box(&a), &opts).expect("eigen"))));
    g.bench_function("new_eigenvalues", |b| b.iter(|| black_box(eigenvalues(black_box(&a), &opts).expect("values"))));
    g.bench_function("old_damped_eigen", |b| b.iter(|| black_box(old_eigen::eigen(black_box(&a)).expect("old"))));
    g.finish();

    let mut g = c.benchmark_group("eigen_trains");
    g.sample_size(20);
    for (file, label) in [("emu17_x2.toml", "68x68"), ("emu17_x8.toml", "272x272")] {
        let (asm, p) = load(file);
        let a = state_matrix(&asm, &p, 100.0 / 3.6);
        g.bench_function(format!("eigen_{label}"), |b| {
            b.iter(|| black_box(eigen(black_box(&a), &opts).expect("eigen")))
        });
        g.bench_function(format!("eigenvalues_{label}"), |b| {
            b.iter(|| black_box(eigenvalues(black_box(&a), &opts).expect("values")))
        });
        g.bench_function(format!("spectrum_{label}"), |b| {
            b.iter(|| black_box(spectrum(black_box(&a), &opts).expect("spectrum")))
        });
        let s = spectrum(&a, &opts).expect("spectrum");
        g.bench_function(format!("one_vector_{label}"), |b| {
            b.iter(|| black_box(s.vector(black_box(&a), 0, &opts).expect("vector")))
        });
    }
    g.finish();

    let one = rayon::ThreadPoolBuilder::new().num_threads(1).build().expect("pool");
    let crit = StabilityCriterion::default();
    let mut g = c.benchmark_group("stability_compute");
    g.sample_size(10);
    let coarse = kmh(20.0, 400.0, 20.0);
    let default_grid = kmh(20.0, 400.0, 5.0);
    g.bench_function("root_locus_emu17_20_speeds", |b| {
        b.iter(|| one.install(|| black_box(root_locus(&coach, &pc, &coarse, &crit, &mut |_, _| {}).expect("locus"))))
    });
    g.bench_function("critical_speed_emu17_default_grid", |b| {
        b.iter(|| black_box(critical_speed(&coach, &pc, &default_grid, &crit).expect("critical speed")))
    });
    let (train, pt) = load("emu17_x8.toml");
    g.bench_function("root_locus_emu17_x8_20_speeds", |b| {
        b.iter(|| one.install(|| black_box(root_locus(&train, &pt, &coarse, &crit, &mut |_, _| {}).expect("locus"))))
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
