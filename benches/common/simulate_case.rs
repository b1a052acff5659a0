//! The job that `benches/simulate.rs` and `examples/simulate_cpu_time.rs`
//! time: 100 s of the seed paper's coach at 60 km/h (below its 71 km/h
//! critical speed), 1 kHz, FRA class 5 alignment 0.1-50 Hz delayed at the
//! four wheelsets, car cg lateral displacement, velocity and acceleration.

use rail_core::assemble::Assembler;
use rail_core::inputs::synthesis::{Amplitudes, SynthesisSpec, TrackRecord, WheelsetInputs};
use rail_core::model::Model;
use rail_core::response::{InputGeometry, Output, System};
use rail_core::system::FixedSystem;
use rail_core::track::TrackSpectrum;
use rail_derive::RailModel;

/// The seed paper's coach, compiled in.
#[derive(RailModel)]
#[rail(model = "models/emu17_paper.toml")]
pub struct Emu17Paper;

/// Speed [m/s].
pub const V: f64 = 60.0 / 3.6;
/// Time step [s].
pub const H: f64 = 1e-3;
/// Samples, 0 .. 100 s.
pub const STEPS: usize = 100_001;

/// The matrices (runtime and generated), the output and the inputs.
pub struct Case {
    /// Runtime assembly.
    pub sys: System,
    /// Generated (`#[derive(RailModel)]`) assembly.
    pub fixed: System,
    /// Car cg lateral.
    pub outputs: Vec<Output>,
    /// The delayed irregularity at the wheelsets.
    pub inputs: WheelsetInputs,
}

/// Builds the case (outside any timing).
pub fn case() -> Case {
    let model = Model::from_str(rail_core::models::EMU17_PAPER, "emu17_paper.toml").expect("model");
    let asm = Assembler::new(model).expect("assembler");
    let p = asm.parameters(&[]).expect("parameters");
    let sys = asm.system_at(&p, V).expect("matrices");
    let fixed = FixedSystem::<17, 4>::assemble::<Emu17Paper>(&Default::default(), V).to_dynamic();
    let geo = InputGeometry::from_model(&asm.model, &p).expect("geometry");
    let spectrum = TrackSpectrum::by_name("fra5-alignment").expect("spectrum");
    let spec = SynthesisSpec {
        band: (0.1 / V, 50.0 / V),
        length_m: V * 100.0,
        step_m: V * H,
        amplitudes: Amplitudes::Deterministic,
        seed: 1,
    };
    let record = TrackRecord::synthesize(&spectrum, &spec).expect("record");
    let inputs = WheelsetInputs::new(&record, &geo, V, STEPS).expect("inputs");
    let outputs = vec![Output::parse(&asm.model, &p, "c.y").expect("output")];
    Case { sys, fixed, outputs, inputs }
}
