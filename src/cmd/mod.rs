//! One file per command: each parses its arguments into validated values
//! and calls the library; no physics lives here.

pub mod analyze;
pub mod check;
pub mod codegen;
pub mod common;
pub mod contact;
pub mod damped;
pub mod fit;
pub mod frf;
pub mod hunting;
pub mod matrices;
pub mod modes;
pub mod response;
pub mod sensitivity;
pub mod simulate;
pub mod stability;
pub mod statespace;
pub mod study;
pub mod sweep;
pub mod track;

use clap::Subcommand;

/// The subcommands of `rail`.
#[derive(Subcommand)]
pub enum Command {
    /// Natural frequencies and mode shapes of (M, K_suspension).
    Modes(modes::ModesArgs),
    /// Validate model files and print their DOFs and matrix sizes.
    Check(check::CheckArgs),
    /// Dump the system matrices at a speed.
    Matrices(matrices::MatricesArgs),
    /// Damped modes versus speed (root locus) and the hunting critical speed.
    Stability(stability::StabilityArgs),
    /// Every damped mode at one speed: frequency, damping ratio, eigenvalue, label, shape with phase.
    Damped(damped::DampedArgs),
    /// State-space matrices A, B, B_rate, C, D at a speed, for control work.
    Statespace(statespace::StateSpaceArgs),
    /// A parameter study (grid or sample) on all cores: table, NPZ/MAT, plot.
    Study(study::StudyArgs),
    /// Parameter sensitivities of the natural frequencies or of the critical speed.
    Sensitivity(sensitivity::SensitivityArgs),
    /// Print a track irregularity spectrum, its band RMS, and plot it (SVG).
    Track(track::TrackCmd),
    /// Random response PSDs and RMS at one speed (seed paper eqs 8-10).
    Response(response::ResponseCmd),
    /// RMS response and ride indices versus speed.
    Sweep(sweep::SweepCmd),
    /// The seed paper's whole analysis: Table 1, Figs 5-10, ride indices.
    Analyze(analyze::AnalyzeCmd),
    /// A receptance (output per unit track input) at one speed: Bode plot, CSV or JSON.
    Frf(frf::FrfArgs),
    /// Print the Rust code that #[derive(RailModel)] generates for a model.
    Codegen(codegen::CodegenArgs),
    /// Time-domain simulation on a synthesized track (linear, or --nonlinear).
    Simulate(simulate::SimulateArgs),
    /// Nonlinear critical speed by the ramp method, bifurcation diagram.
    Hunting(hunting::HuntingArgs),
    /// Wheel-rail contact geometry from profiles: Delta r(y), contact angles,
    /// roll, contact-point jumps, EN 15302 conicity, model parameters.
    Contact(contact::ContactArgs),
    /// Fit parameters to measured modes, receptances or a critical speed; identifiability; the updated model.
    Fit(fit::FitArgs),
}

impl Command {
    /// Runs the command.
    pub fn run(&self) -> anyhow::Result<()> {
        match self {
            Command::Modes(a) => modes::run(a),
            Command::Check(a) => check::run(a),
            Command::Matrices(a) => matrices::run(a),
            Command::Stability(a) => stability::run(a),
            Command::Damped(a) => damped::run(a),
            Command::Statespace(a) => statespace::run(a),
            Command::Study(a) => study::run(a),
            Command::Sensitivity(a) => sensitivity::run(a),
            Command::Track(a) => track::run(a),
            Command::Response(a) => response::run(a),
            Command::Sweep(a) => sweep::run(a),
            Command::Analyze(a) => analyze::run(a),
            Command::Frf(a) => frf::run(a),
            Command::Codegen(a) => codegen::run(a),
            Command::Simulate(a) => simulate::run(a),
            Command::Hunting(a) => hunting::run(a),
            Command::Contact(a) => contact::run(a),
            Command::Fit(a) => fit::run(a),
        }
    }
}
