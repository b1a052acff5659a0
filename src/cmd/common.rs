//! What every command shares: loading a model (a file or a built-in),
//! `--set` overrides, the `--npz`/`--mat` files and `--json` of a result.

use clap::Args;
use rail_core::assemble::Assembler;
use rail_core::model::Model;

#[derive(Args, Clone)]
pub(crate) struct ModelArgs {
    /// Model file, or the name of a built-in model (emu17_paper, emu17).
    /// Default: the seed paper's coach, emu17_paper.
    pub(crate) model: Option<String>,
    /// Override a parameter, NAME=VALUE: a number with a unit (k_px=500kN/m)
    /// or in SI units (repeatable).
    #[arg(long = "set", value_name = "NAME=VALUE")]
    pub(crate) set: Vec<String>,
    /// How nonlinear suspension elements (tables, bump stops, friction)
    /// enter the linear analyses: `tangent` (at the static position) or
    /// `amplitude=5mm[,angle=2mrad][,frequency=1.5Hz]` (describing
    /// functions, docs/suspension.md).
    #[arg(long, default_value = "tangent", value_name = "RULE")]
    pub(crate) linearize: String,
}

/// The assembler of `model` with `--linearize`; says on stderr how the
/// model's nonlinear elements are linearised, if it has any (the results
/// carry the same note, `rail_core::jobs::About::linear`).
pub(crate) fn assembler(model: Model, m: &ModelArgs) -> anyhow::Result<Assembler> {
    linearized(model, &m.linearize)
}

/// The assembler of `model` with the `--linearize` rule `rule`.
pub(crate) fn linearized(model: Model, rule: &str) -> anyhow::Result<Assembler> {
    let rule =
        rail_core::model::elements::Linearization::parse(rule).map_err(|e| anyhow::anyhow!("--linearize: {e}"))?;
    let asm = Assembler::new(model)?.with_linearization(rule);
    if let Some(note) = asm.linearization_note() {
        eprintln!(
            "note: linear analyses: {note}; `simulate --nonlinear` and `hunting` integrate the full characteristics"
        );
    }
    Ok(asm)
}

pub(crate) fn load(spec: Option<&str>) -> anyhow::Result<Model> {
    Ok(rail_core::models::load(spec.unwrap_or("emu17_paper"))?)
}

/// `--set NAME=VALUE` options, each parsed by [`Model::parse_set`]: a
/// number with a unit (`500kN/m`, converted to SI and checked against the
/// parameter's dimension) or a bare number in SI units.
pub(crate) fn parse_sets(model: &Model, sets: &[String]) -> anyhow::Result<Vec<(String, f64)>> {
    Ok(sets.iter().map(|s| model.parse_set(s)).collect::<Result<_, _>>()?)
}

/// Clap parser of frequency options: `50`, `50Hz`, `0.05kHz` -> Hz.
pub(crate) fn hz(s: &str) -> Result<f64, String> {
    rail_core::units::parse_frequency(s)
}

/// Clap parser of length options: `0.01`, `10mm` -> m (bare numbers are m).
pub(crate) fn metres(s: &str) -> Result<f64, String> {
    rail_core::units::parse_si(s, rail_core::units::Dimension::LENGTH, "length")
}

/// Clap parser of stiffness options: `1e7`, `10kN/mm` -> N/m (bare numbers are N/m).
pub(crate) fn newtons_per_metre(s: &str) -> Result<f64, String> {
    rail_core::units::parse_si(s, rail_core::units::Dimension::STIFFNESS, "stiffness")
}

pub(crate) fn prepare(m: &ModelArgs) -> anyhow::Result<(Assembler, Vec<f64>)> {
    prepare_with(m, |_| Ok(()))
}

/// `--creep LAW`: every wheelset on profiles of `model` takes that creep
/// law ([`Model::set_creep_law`]; nothing without the option).
pub(crate) fn apply_creep(model: &mut Model, creep: Option<&str>) -> anyhow::Result<()> {
    if let Some(c) = creep {
        model.set_creep_law(c).map_err(|m| anyhow::anyhow!("--creep {c}: {m}"))?;
    }
    Ok(())
}

/// [`prepare`] with the model changed by `edit` before it is assembled
/// (a command's override of the model's meaning, e.g. `--creep`).
pub(crate) fn prepare_with(
    m: &ModelArgs,
    edit: impl FnOnce(&mut Model) -> anyhow::Result<()>,
) -> anyhow::Result<(Assembler, Vec<f64>)> {
    let mut model = load(m.model.as_deref())?;
    edit(&mut model)?;
    let sets = parse_sets(&model, &m.set)?;
    let asm = assembler(model, m)?;
    let p = asm.parameters(&sets)?;
    Ok((asm, p))
}

/// `--npz FILE` and `--mat FILE`: the command's arrays written to NumPy
/// and MATLAB files (variable names in docs/export.md).
#[derive(Args, Clone, Default)]
pub(crate) struct ExportArgs {
    /// Also write the arrays to a NumPy .npz file (variables: docs/export.md).
    #[arg(long, value_name = "FILE")]
    npz: Option<std::path::PathBuf>,
    /// Also write the arrays to a MATLAB level-5 .mat file (variables: docs/export.md).
    #[arg(long, value_name = "FILE")]
    mat: Option<std::path::PathBuf>,
}

impl ExportArgs {
    /// Whether a file was asked for (so the arrays are worth building).
    pub(crate) fn any(&self) -> bool {
        self.npz.is_some() || self.mat.is_some()
    }

    /// Writes the arrays of `result` (`rail_core::export::to_arrays`) to
    /// every file asked for, and says so on stderr.
    pub(crate) fn write<T: serde::Serialize>(&self, result: &T) -> anyhow::Result<()> {
        use rail_core::export::Format;
        if !self.any() {
            return Ok(());
        }
        let arrays = rail_core::export::to_arrays(result)?;
        for (path, format) in [(&self.npz, Format::Npz), (&self.mat, Format::Mat)] {
            if let Some(p) = path {
                arrays.write(p, format)?;
                eprintln!("wrote {}", p.display());
            }
        }
        Ok(())
    }
}

/// Prints `result` as JSON (`rail_core::report::json`: the same value the
/// other views render).
pub(crate) fn print_json<T: serde::Serialize>(result: &T) -> anyhow::Result<()> {
    Ok(rail_core::report::json::print(result)?)
}

/// Parses a speed option with its name in the error.
pub(crate) fn speed(option: &str, s: &str) -> anyhow::Result<f64> {
    rail_core::units::parse_speed(s).map_err(|e| anyhow::anyhow!("{option}: {e}"))
}

/// A progress bar on stderr counting `unit`, hidden when stderr is not a terminal.
pub(crate) fn progress_bar(n: usize, msg: &str, unit: &str) -> indicatif::ProgressBar {
    use std::io::IsTerminal;
    if !std::io::stderr().is_terminal() {
        return indicatif::ProgressBar::hidden();
    }
    let pb = indicatif::ProgressBar::new(n as u64);
    if let Ok(st) =
        indicatif::ProgressStyle::with_template(&format!("{{msg}} [{{bar:30}}] {{pos}}/{{len}} {unit} {{eta}}"))
    {
        pb.set_style(st.progress_chars("=> "));
    }
    pb.set_message(msg.to_string());
    pb
}
