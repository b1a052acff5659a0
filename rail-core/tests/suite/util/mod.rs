//! Test support shared by the suites.

pub mod paper;

use rail_core::assemble::Assembler;
use rail_core::model::Model;

/// wagon2 with a soft longitudinal primary and a higher conicity (`k_px`
/// = 0.8 MN/m, `lambda_e` = 0.1; test values, not data, chosen so that the
/// wagon has two unstable intervals, 72.9-86.0 km/h and from 92.7 km/h on,
/// asserted in `eigen_models::two_unstable_intervals_on_the_wagon`), with
/// the grid 10:400:10 km/h [m/s]: the assembler, its parameter values and
/// the speeds.
pub fn wagon2_two_intervals() -> (Assembler, Vec<f64>, Vec<f64>) {
    let path = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../models/wagon2.toml");
    let model = Model::from_path(&path).expect("model");
    let asm = Assembler::new(model).expect("asm");
    let p = asm.parameters(&[("k_px".into(), 0.8e6), ("lambda_e".into(), 0.1)]).expect("params");
    let grid: Vec<f64> = (1..=40).map(|i| i as f64 * 10.0 / 3.6).collect();
    (asm, p, grid)
}
