//! The coach's response sweep: 2000 log-spaced frequencies 0.1-50 Hz x 12
//! speeds (10:120:10 km/h), exact formula, one output (car cg lateral).
//! `modal`: one eigen decomposition per speed (`response::decompose`),
//! then O(modes x inputs) per frequency; `dense`: one complex LU per frequency (the baseline).
//! Both include the matrix evaluation at each speed. Run with
//! `cargo bench --bench response`.

use criterion::{criterion_group, criterion_main, Criterion};
use rail_core::assemble::Assembler;
use rail_core::damped;
use rail_core::model::Model;
use rail_core::response::{
    combine, decompose, Formula, GridSpec, InputGeometry, ModalTransfer, Output, ReceptanceBlock, Spacing,
};
use std::hint::black_box;

struct Case {
    asm: Assembler,
    p: Vec<f64>,
    c: nalgebra::DVector<f64>,
    geo: InputGeometry,
    f: Vec<f64>,
    speeds: Vec<f64>,
}

fn case() -> Case {
    let model = Model::from_str(rail_core::models::EMU17_PAPER, "emu17_paper.toml").expect("model");
    let asm = Assembler::new(model).expect("assembler");
    let p = asm.parameters(&[]).expect("parameters");
    let c = Output::parse(&asm.model, &p, "c.y").expect("output").dense(asm.model.ndof());
    let geo = InputGeometry::from_model(&asm.model, &p).expect("geometry");
    let f = GridSpec { start_hz: 0.1, stop_hz: 50.0, points: 2000, spacing: Spacing::Log, refine: 0.0 }
        .base()
        .expect("grid");
    let speeds = (1..=12).map(|i| i as f64 * 10.0 / 3.6).collect();
    Case { asm, p, c, geo, f, speeds }
}

/// Sum of |combined receptance|^2 over the grid and speeds (the PSD up to
/// the input spectrum factor, which both routes share).
fn modal(cs: &Case) -> f64 {
    let mut acc = 0.0;
    let (mut blk, mut gain) = (ReceptanceBlock::new(), Vec::with_capacity(cs.f.len()));
    for &v in &cs.speeds {
        let sys = cs.asm.system_at(&cs.p, v).expect("matrices");
        let dec = decompose(&sys.m, &sys.c, &sys.k).expect("eigen");
        let mt = ModalTransfer::new(&sys, &cs.c, &dec).expect("modal");
        acc += sweep_one(cs, &mt, v, &mut blk, &mut gain);
    }
    acc
}

/// The per-speed part of `modal` alone: evaluation, eigen, participations.
fn decompose_all(cs: &Case) -> Vec<ModalTransfer> {
    cs.speeds
        .iter()
        .map(|&v| {
            let sys = cs.asm.system_at(&cs.p, v).expect("matrices");
            let dec = decompose(&sys.m, &sys.c, &sys.k).expect("eigen");
            ModalTransfer::new(&sys, &cs.c, &dec).expect("modal")
        })
        .collect()
}

/// The per-frequency part of `modal` alone.
fn frequencies(cs: &Case, mts: &[ModalTransfer]) -> f64 {
    let mut acc = 0.0;
    let (mut blk, mut gain) = (ReceptanceBlock::new(), Vec::with_capacity(cs.f.len()));
    for (mt, &v) in mts.iter().zip(&cs.speeds) {
        acc += sweep_one(cs, mt, v, &mut blk, &mut gain);
    }
    acc
}

/// One speed's frequencies, as `response::analyze_speed` does them: the
/// receptances of the whole grid as one block, then the combined gain.
fn sweep_one(cs: &Case, mt: &ModalTransfer, v: f64, blk: &mut ReceptanceBlock, gain: &mut Vec<f64>) -> f64 {
    mt.receptances_block(&cs.f, blk);
    gain.clear();
    blk.gain(&cs.f, &cs.geo.lags(v), Formula::Exact, gain);
    gain.iter().sum()
}

/// The receptances alone (no combination over the inputs), the whole grid
/// as one block per speed: the rest of `modal_frequencies_only` is the
/// combination over the inputs (phase factors, `sin_cos`).
fn receptances_only(cs: &Case, mts: &[ModalTransfer]) -> f64 {
    let mut blk = ReceptanceBlock::new();
    let mut acc = 0.0;
    for mt in mts {
        mt.receptances_block(&cs.f, &mut blk);
        acc += blk.re(0)[0];
    }
    acc
}

fn dense(cs: &Case) -> f64 {
    let mut acc = 0.0;
    for &v in &cs.speeds {
        let sys = cs.asm.system_at(&cs.p, v).expect("matrices");
        let tau = cs.geo.lags(v);
        for &f in &cs.f {
            let alpha = sys.receptances_dense(&cs.c, f).expect("dense");
            acc += combine(&alpha, &tau, f, Formula::Exact);
        }
    }
    acc
}

fn bench(c: &mut Criterion) {
    let cs = case();
    let (m, d) = (modal(&cs), dense(&cs));
    assert!((m / d - 1.0).abs() < 1e-9, "modal {m} vs dense {d}");
    let mut g = c.benchmark_group("response_sweep_2000f_x_12v");
    g.sample_size(10);
    g.bench_function("modal", |b| b.iter(|| black_box(modal(black_box(&cs)))));
    g.bench_function("dense", |b| b.iter(|| black_box(dense(black_box(&cs)))));
    g.bench_function("modal_decompose_only", |b| b.iter(|| black_box(decompose_all(black_box(&cs)))));
    let mats: Vec<nalgebra::DMatrix<f64>> = cs
        .speeds
        .iter()
        .map(|&v| {
            let sys = cs.asm.system_at(&cs.p, v).expect("matrices");
            damped::state_matrix(&sys.m, &sys.c, &sys.k).expect("A").0
        })
        .collect();
    g.bench_function("eigenvalues_only", |b| {
        b.iter(|| {
            for a in &mats {
                black_box(damped::eigenvalues(a).expect("eigenvalues"));
            }
        })
    });
    g.bench_function("evaluate_only", |b| {
        b.iter(|| {
            for &v in &cs.speeds {
                black_box(cs.asm.evaluate(&cs.p, Some(v)).expect("m"));
            }
        })
    });
    let mts = decompose_all(&cs);
    g.bench_function("modal_frequencies_only", |b| b.iter(|| black_box(frequencies(black_box(&cs), &mts))));
    g.bench_function("modal_receptances_only", |b| b.iter(|| black_box(receptances_only(black_box(&cs), &mts))));
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
