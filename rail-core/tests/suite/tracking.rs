//! The speed grid of the root locus without eigenvectors (issue 21,
//! docs/stability.md, "Tracked modes"): eigenvalues only at each speed,
//! branches continued by eigenvalue continuity where it is unambiguous,
//! shapes by inverse iteration where it is not, every shape where most
//! branches are ambiguous.
//!
//! The reference is the tracking with every shape known at every speed
//! (full decompositions, every branch scored by MAC and closeness: the
//! tracking of rail before this change), built here from the library's
//! own `assign_branches` and `by_shape`.

use nalgebra::DMatrix;
use num_complex::Complex64;
use rail_core::assemble::Assembler;
use rail_core::damped;
use rail_core::model::Model;
use rail_core::stability::*;
use std::path::PathBuf;

fn load(name: &str) -> (Assembler, Vec<f64>) {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../models").join(format!("{name}.toml"));
    let model = Model::from_path(&path).unwrap_or_else(|e| panic!("{e}"));
    let asm = Assembler::new(model).unwrap_or_else(|e| panic!("{e}"));
    let p = asm.parameters(&[]).unwrap_or_else(|e| panic!("{e}"));
    (asm, p)
}

fn kmh(lo: f64, hi: f64, step: f64) -> Vec<f64> {
    let n = ((hi - lo) / step).round() as usize;
    (0..=n).map(|i| (lo + step * i as f64) / 3.6).collect()
}

fn state(asm: &Assembler, p: &[f64], v: f64) -> DMatrix<f64> {
    state_matrix(&asm.evaluate(p, Some(v)).expect("matrices")).expect("A")
}

/// The tracks with every shape at every speed (module documentation).
fn reference(asm: &Assembler, p: &[f64], grid: &[f64]) -> Vec<Vec<Complex64>> {
    let n = asm.model.ndof();
    let mut out: Vec<Vec<Complex64>> = Vec::new();
    let mut prev: Vec<Vec<Complex64>> = Vec::new();
    for (s, &v) in grid.iter().enumerate() {
        let e = damped::right_eigen(&state(asm, p, v)).expect("eigen");
        let shapes: Vec<Vec<Complex64>> =
            e.vectors.column_iter().map(|c| c.rows(0, n).iter().copied().collect()).collect();
        let w = e.values;
        if s == 0 {
            let mut order: Vec<usize> = (0..w.len()).collect();
            order.sort_by(|&i, &j| {
                w[i].norm().total_cmp(&w[j].norm()).then(w[j].im.total_cmp(&w[i].im)).then(i.cmp(&j))
            });
            out.push(order.iter().map(|&i| w[i]).collect());
            prev = order.iter().map(|&i| shapes[i].clone()).collect();
            continue;
        }
        let last = &out[s - 1];
        let pred: Vec<Complex64> = if s >= 2 {
            let r = (v - grid[s - 1]) / (grid[s - 1] - grid[s - 2]);
            last.iter().zip(&out[s - 2]).map(|(l, b)| l + (l - b) * r).collect()
        } else {
            last.clone()
        };
        let mac = |a: &[Complex64], b: &[Complex64]| {
            let ab: Complex64 = a.iter().zip(b).map(|(x, y)| x.conj() * y).sum();
            let aa: f64 = a.iter().map(|x| x.norm_sqr()).sum();
            let bb: f64 = b.iter().map(|x| x.norm_sqr()).sum();
            ab.norm_sqr() / (aa * bb)
        };
        let (idx, _) =
            assign_branches::<()>(&pred, &w, &by_shape(&pred, &w), &mut |b, j| Ok(mac(&prev[b], &shapes[j])))
                .expect("assign");
        out.push(idx.iter().map(|&j| w[j]).collect());
        prev = idx.iter().map(|&j| shapes[j].clone()).collect();
    }
    out
}

/// Largest and summed squared relative error of each branch against its
/// own linear extrapolation from the two previous speeds: a branch that
/// jumps to another mode's eigenvalue shows up here.
fn roughness(tracks: &[Vec<Complex64>], grid: &[f64]) -> (f64, f64) {
    let (mut worst, mut sum) = (0.0f64, 0.0);
    for s in 2..tracks.len() {
        let r = (grid[s] - grid[s - 1]) / (grid[s - 1] - grid[s - 2]);
        for ((now, last), before) in tracks[s].iter().zip(&tracks[s - 1]).zip(&tracks[s - 2]) {
            let pred = last + (last - before) * r;
            let e = (now - pred).norm() / now.norm().max(f64::MIN_POSITIVE);
            worst = worst.max(e);
            sum += e * e;
        }
    }
    (worst, sum)
}

fn bits(values: &[Complex64]) -> Vec<(u64, u64)> {
    let mut b: Vec<(u64, u64)> = values.iter().map(|z| (z.re.to_bits(), z.im.to_bits())).collect();
    b.sort_unstable();
    b
}

/// On a 1 km/h grid (fine enough for continuity) of the coach and the
/// two-coach train: every tracked row is the spectrum at its speed to the
/// bit (a permutation of the eigenvalue-only QR's); far fewer shapes than
/// branches are checked and few speeds need every vector; and the tracks
/// are as smooth as the reference: the same worst jump against the
/// extrapolation (to 1e-12) and a summed squared error within 5 % of it
/// (swaps inside a cluster of nearly repeated eigenvalues, within 1e-4 of
/// |lambda|, move it by about 2 % on the two-coach train, measured).
#[test]
fn continuity_on_a_fine_grid_tracks_as_the_shapes_do() {
    for name in ["emu17", "emu17_x2"] {
        let (asm, p) = load(name);
        let grid = kmh(80.0, 200.0, 1.0);
        let r = root_locus(&asm, &p, &grid, &StabilityCriterion::default(), &mut |_, _| {}).expect("locus");
        for (s, &v) in grid.iter().enumerate() {
            let w = damped::eigenvalues(&state(&asm, &p, v)).expect("values");
            assert_eq!(bits(&r.tracks.values[s]), bits(&w), "{name} at {:.1} km/h", v * 3.6);
        }
        let branches = r.tracks.values[0].len();
        assert!(
            r.tracks.shape_checks < branches * grid.len() / 4,
            "{name}: {} shape checks over {} branch steps",
            r.tracks.shape_checks,
            branches * grid.len()
        );
        assert!(r.tracks.full_decompositions < grid.len() / 4, "{name}: {} full", r.tracks.full_decompositions);
        let (worst, sum) = roughness(&r.tracks.values, &grid);
        let (worst_ref, sum_ref) = roughness(&reference(&asm, &p, &grid), &grid);
        assert!((worst - worst_ref).abs() <= 1e-12 * worst_ref.max(1.0), "{name}: worst {worst} against {worst_ref}");
        assert!(sum <= 1.05 * sum_ref, "{name}: summed squared error {sum} against {sum_ref}");
    }
}

/// On the default-style coarse grid (20 km/h steps) continuity is
/// ambiguous for most branches, so every speed is decomposed in full and
/// the tracks equal the reference to the bit.
#[test]
fn a_coarse_grid_is_tracked_by_shapes() {
    for name in ["emu17", "wagon2", "bogie"] {
        let (asm, p) = load(name);
        let grid = kmh(20.0, 400.0, 20.0);
        let r = root_locus(&asm, &p, &grid, &StabilityCriterion::default(), &mut |_, _| {}).expect("locus");
        assert_eq!(r.tracks.values, reference(&asm, &p, &grid), "{name}");
    }
}

/// The two least damped modes of every grid speed (eigenvalue, damping
/// ratio, label) equal those of the full decomposition at that speed
/// (`modes_at`), eigenvalues to the bit: the shapes by inverse iteration
/// give the same labels.
#[test]
fn least_damped_modes_equal_the_full_decomposition() {
    let (asm, p) = load("emu17");
    let grid = kmh(60.0, 160.0, 2.0);
    let crit = StabilityCriterion::default();
    let r = root_locus(&asm, &p, &grid, &crit, &mut |_, _| {}).expect("locus");
    for (pt, &v) in r.points.iter().zip(&grid) {
        let (full, _, _) = modes_at(&asm, &p, v, &crit).expect("modes");
        let want: Vec<&Mode> = full.modes.iter().filter(|m| !m.neutral && m.eigenvalue.im > 0.0).take(2).collect();
        assert_eq!(pt.least_damped.len(), want.len());
        for (a, b) in pt.least_damped.iter().zip(want) {
            assert_eq!(a.eigenvalue, b.eigenvalue, "{:.1} km/h", v * 3.6);
            assert_eq!(a.label, b.label, "{:.1} km/h", v * 3.6);
            let m: Complex64 = a.shape.iter().zip(b.shape.iter()).map(|(x, y)| x.conj() * y).sum();
            assert!(m.norm_sqr() > 1.0 - 1e-9, "shape MAC {} at {:.1} km/h", m.norm_sqr(), v * 3.6);
        }
    }
}
