//! Checks shared by the generated-model tests: a model generated at compile
//! time against the runtime (dynamic) path on the same file.

use rail_core::assemble::Assembler;
use rail_core::model::Model;
use rail_core::nalgebra::allocator::Allocator;
use rail_core::nalgebra::{Const, DMatrix, DefaultAllocator, DimDiff, DimMin, DimSub, Dyn, SMatrix, U1};
use rail_core::system::{self, FixedSystem, RailModel};
use rail_core::{frf, modal};
use std::path::Path;

/// Relative tolerance of generated against runtime values. Both evaluate
/// the same expressions with the same operations in the same order, so
/// they agree far below this; it leaves room for a compiler re-association.
pub const REL: f64 = 1e-12;

/// `|a - b| <= rel * max(|a|, |b|)`: structural zeros must be zero in both.
pub fn close(a: f64, b: f64, rel: f64) -> bool {
    a == b || (a - b).abs() <= rel * a.abs().max(b.abs())
}

pub fn assert_matrix<const R: usize, const C: usize>(what: &str, gen: &SMatrix<f64, R, C>, rt: &DMatrix<f64>) {
    assert_eq!((rt.nrows(), rt.ncols()), (R, C), "{what}: size");
    for i in 0..R {
        for j in 0..C {
            let (a, b) = (gen[(i, j)], rt[(i, j)]);
            assert!(close(a, b, REL), "{what}[{i},{j}]: generated {a:e} vs runtime {b:e}");
        }
    }
}

/// Everything a generated model exposes against the runtime path.
pub fn check_model<Mdl, const N: usize, const NI: usize>(file: &str)
where
    Mdl: RailModel<N, NI>,
    Const<N>: DimSub<U1> + DimMin<Const<N>, Output = Const<N>>,
    DefaultAllocator: Allocator<DimDiff<Const<N>, U1>>,
{
    check_model_matrices_here::<Mdl, N, NI>(file);
    let model = Model::from_path(Path::new(file)).expect(file);
    let asm = Assembler::new(model).expect("assembler");
    let rt = asm.parameters(&[]).expect("runtime parameters");
    let p = Mdl::Params::default();
    for v in [0.5, 30.0, 97.2] {
        let mats = asm.evaluate(&rt, Some(v)).expect("runtime matrices");
        let sys = FixedSystem::<N, NI>::assemble::<Mdl>(&p, v);
        // Receptance: fixed-size LU against the dynamic one.
        for f in [0.7, 3.1, 12.0] {
            let hd = frf::receptance::<Dyn, Dyn>(&mats.m, &mats.c(), &mats.k(), &mats.b, Some(&mats.b_rate), f)
                .expect("dynamic H");
            let hf = sys.receptance(f).expect("fixed H");
            let scale = hd.iter().map(|z| z.norm()).fold(0.0, f64::max);
            for i in 0..N {
                for j in 0..NI {
                    let d = (hf[(i, j)] - hd[(i, j)]).norm();
                    assert!(
                        d <= 1e-10 * scale,
                        "{file}: H[{i},{j}] at {f} Hz, {v} m/s: {} vs {}",
                        hf[(i, j)],
                        hd[(i, j)]
                    );
                }
            }
        }
    }
    check_modes::<Mdl, N, NI>(file, &asm, &rt, &p);
}

/// The part of [`check_model`] that any size can have: names, parameters,
/// `--set` semantics and the matrices at three speeds. The fixed-size
/// decompositions (LU receptance, symmetric eigen) need nalgebra's type
/// numbers, which stop at 127: rail's build.rs calls only this for a model
/// with more DOFs (the eight-coach train, 136).
///
/// It runs on a thread of its own with a 64 MiB stack: the fixed-size
/// matrices live on the stack (136 x 136 is 148 kB each), and an optimised
/// build keeps enough of them alive at once to overflow a test thread's
/// default 2 MiB (`cargo test --release` aborted with a stack overflow).
pub fn check_model_matrices<Mdl, const N: usize, const NI: usize>(file: &str)
where
    Mdl: RailModel<N, NI> + 'static,
{
    let owned = file.to_string();
    let run = std::thread::Builder::new()
        .name(format!("{file}: fixed-size matrices"))
        .stack_size(64 << 20)
        .spawn(move || check_model_matrices_here::<Mdl, N, NI>(&owned))
        .expect("spawn the check's thread");
    if let Err(panic) = run.join() {
        std::panic::resume_unwind(panic);
    }
}

fn check_model_matrices_here<Mdl, const N: usize, const NI: usize>(file: &str)
where
    Mdl: RailModel<N, NI>,
{
    let model = Model::from_path(Path::new(file)).expect(file);
    let asm = Assembler::new(model).expect("assembler");
    let m = &asm.model;
    assert_eq!(Mdl::DOF_NAMES.to_vec(), m.dof_names(), "{file}: DOF order");
    assert_eq!(
        Mdl::INPUT_NAMES.to_vec(),
        m.inputs.iter().map(|i| i.name.clone()).collect::<Vec<_>>(),
        "{file}: inputs"
    );
    assert_eq!(Mdl::param_names().to_vec(), m.parameters.iter().map(|p| p.name.as_str()).collect::<Vec<_>>());

    // Defaults are literals of the runtime values: exact.
    let rt = asm.parameters(&[]).expect("runtime parameters");
    let p = Mdl::Params::default();
    assert_eq!(Mdl::param_values(&p), rt, "{file}: Default");
    // Recomputing the derived parameters from the inputs reproduces them.
    let again = Mdl::param_values(&Mdl::params_with(&[]).expect("resolve"));
    for (i, (a, b)) in again.iter().zip(&rt).enumerate() {
        assert!(close(*a, *b, REL), "{file}: resolved {} = {a} vs {b}", m.parameters[i].name);
    }
    // `--set` semantics, one parameter at a time (inputs and derived ones):
    // same values, or the same error.
    for (i, par) in m.parameters.iter().enumerate() {
        let x = if rt[i].is_finite() && rt[i] != 0.0 { rt[i] * 1.07 } else { 0.5 };
        let want = m.parameter_values(&[(par.name.clone(), x)]);
        let got = Mdl::params_with(&[(par.name.as_str(), x)]).map(|q| Mdl::param_values(&q));
        match (want, got) {
            (Ok(w), Ok(g)) => {
                for (j, (a, b)) in g.iter().zip(&w).enumerate() {
                    assert!(close(*a, *b, REL), "{file}: --set {}: {} = {a} vs {b}", par.name, m.parameters[j].name);
                }
            }
            (Err(w), Err(g)) => assert_eq!(g.to_string(), w.to_string(), "{file}: --set {}", par.name),
            (w, g) => {
                panic!("{file}: --set {}: runtime {:?} vs generated {:?}", par.name, w.map(|_| ()), g.map(|_| ()))
            }
        }
    }
    let unknown = Mdl::params_with(&[("no_such_parameter", 1.0)]).expect_err("unknown name");
    assert_eq!(
        unknown.to_string(),
        m.parameter_values(&[("no_such_parameter".into(), 1.0)]).expect_err("rt").to_string()
    );

    // Matrices at three speeds [m/s].
    for v in [0.5, 30.0, 97.2] {
        let mats = asm.evaluate(&rt, Some(v)).expect("runtime matrices");
        assert_matrix("M", &Mdl::mass(&p), &mats.m);
        assert_matrix("K_susp", &Mdl::stiffness_suspension(&p), &mats.k_susp);
        assert_matrix("C_susp", &Mdl::damping_suspension(&p), &mats.c_susp);
        assert_matrix("K_contact", &Mdl::stiffness_contact(&p, v), &mats.k_contact);
        assert_matrix("C_contact", &Mdl::damping_contact(&p, v), &mats.c_contact);
        assert_matrix("K", &Mdl::stiffness(&p, v), &mats.k());
        assert_matrix("C", &Mdl::damping(&p, v), &mats.c());
        assert_matrix("B", &Mdl::input(&p, v), &mats.b);
        assert_matrix("B_rate", &Mdl::input_rate(&p, v), &mats.b_rate);

        // In-place re-assembly from another speed gives the same matrices.
        let sys = FixedSystem::<N, NI>::assemble::<Mdl>(&p, v);
        let mut upd = FixedSystem::<N, NI>::assemble::<Mdl>(&p, 2.0 * v + 1.0);
        upd.update::<Mdl>(&p, v);
        assert_eq!(upd, sys, "{file}: update at {v} m/s");
    }
}

/// Natural modes: fixed-size against dynamic.
fn check_modes<Mdl, const N: usize, const NI: usize>(file: &str, asm: &Assembler, rt: &[f64], p: &Mdl::Params)
where
    Mdl: RailModel<N, NI>,
    Const<N>: DimSub<U1> + DimMin<Const<N>, Output = Const<N>>,
    DefaultAllocator: Allocator<DimDiff<Const<N>, U1>>,
{
    let mats = asm.evaluate(rt, None).expect("runtime matrices");
    let dm = modal::natural_modes(&mats.m, &mats.k_susp).expect("dynamic modes");
    let fm = system::natural_modes::<Mdl, N, NI>(p).expect("fixed modes");
    let max = dm.omega2.iter().fold(0.0f64, |a, b| a.max(*b));
    assert_eq!(fm.rigid.to_vec(), dm.rigid, "{file}: rigid modes");
    for i in 0..N {
        assert!(
            (fm.omega2[i] - dm.omega2[i]).abs() <= 1e-12 * max,
            "{file}: omega^2[{i}] {} vs {}",
            fm.omega2[i],
            dm.omega2[i]
        );
        // Shapes of well-separated modes are unique up to sign.
        let gap = (0..N).filter(|&j| j != i).map(|j| (dm.omega2[j] - dm.omega2[i]).abs()).fold(f64::INFINITY, f64::min);
        if !dm.rigid[i] && gap > 1e-6 * max {
            let (a, b) = (fm.shapes.column(i), dm.shapes.column(i));
            let sign = if a.dot(&b) < 0.0 { -1.0 } else { 1.0 };
            let d = (0..N).map(|k| (a[k] - sign * b[k]).abs()).fold(0.0, f64::max);
            assert!(d <= 1e-9 * b.amax(), "{file}: mode {i} shape differs by {d:e}");
        }
    }
}

/// A model with elements the generator refuses (docs/derive.md): the
/// generator's error names the first such element and points to the
/// runtime path, which loads it and assembles the extended system.
pub fn check_refused(file: &str) {
    let model = Model::from_path(Path::new(file)).expect(file);
    let first = model.elements.first().expect("a refused model has elements").name.clone();
    let err = rail_core::codegen::generate(&model, "Model").expect_err("the generator must refuse it").to_string();
    assert!(err.contains("generates the linear 2n-state form only") && err.contains(&first), "{file}: {err}");
    assert!(err.contains("rail_core::assemble::Assembler") && err.contains("rail simulate --nonlinear"), "{err}");
    let asm = Assembler::new(model).expect("assembler");
    let p = asm.parameters(&[]).expect("parameters");
    let sys = asm.system_at(&p, 30.0).expect("system");
    assert_eq!(sys.nstate(), asm.model.nstate());
}
