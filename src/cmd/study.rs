//! `rail study`: a parameter study (grid, Latin hypercube or random
//! sample) evaluated in parallel on every core (`rail_core::jobs::study`).

use super::common::{parse_sets, print_json, progress_bar, ExportArgs};
use super::response::ResponseArgs;
use super::stability::DEFAULT_SPEEDS;
use clap::{Args, ValueEnum};
use rail_core::jobs::study::{self, Quantity, Request};
use rail_core::study::Sampling;
use rail_core::units::{parse_speed, parse_speed_range};
use std::path::PathBuf;

/// What each variant computes.
#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum OfArg {
    /// The hunting critical speed (as `rail stability`).
    CriticalSpeed,
    /// The natural frequencies of (M, K_suspension).
    Modes,
    /// RMS response and ride indices at --speed (as `rail response`).
    Rms,
}

/// How the variants are chosen.
#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum SampleArg {
    /// Full factorial of every --vary's N values.
    Grid,
    /// Latin hypercube of --n points over the --vary ranges.
    Lhs,
    /// --n uniform random points over the --vary ranges.
    Random,
}

/// Arguments of `rail study`.
#[derive(Args, Clone)]
pub struct StudyArgs {
    #[command(flatten)]
    r: ResponseArgs,
    /// A varied parameter: NAME=LO:HI:N (N values, LO and HI included) or
    /// NAME=V1,V2,... in SI units (repeatable).
    #[arg(long, required = true)]
    vary: Vec<String>,
    /// The quantity computed per variant.
    #[arg(long, value_enum, default_value = "critical-speed")]
    of: OfArg,
    /// grid, lhs or random.
    #[arg(long, value_enum, default_value = "grid")]
    sample: SampleArg,
    /// Number of points of an lhs or random sample.
    #[arg(long, default_value_t = 100)]
    n: usize,
    /// Seed of an lhs or random sample.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Speed grid of --of critical-speed (as for `rail stability`).
    #[arg(long, default_value = DEFAULT_SPEEDS)]
    speeds: String,
    /// Bisection tolerance of the critical speed.
    #[arg(long, default_value = "0.001km/h")]
    tolerance: String,
    /// Speed of --of rms, e.g. 120km/h.
    #[arg(long)]
    speed: Option<String>,
    /// Also the derivatives of the first quantity with respect to each
    /// varied parameter (exact symbolic sensitivities; critical-speed, modes).
    #[arg(long)]
    gradient: bool,
    /// Worker threads (0 = one per core).
    #[arg(long, default_value_t = 0)]
    jobs: usize,
    /// Print JSON instead of the CSV table.
    #[arg(long)]
    json: bool,
    /// Also write the CSV table to FILE.
    #[arg(long, value_name = "FILE")]
    csv: Option<PathBuf>,
    /// SVG plot of the first quantity that is not a round-off zero (rigid-body modes are skipped) against the first parameter.
    #[arg(long, default_value = "out/study/study.svg")]
    plot: PathBuf,
    /// Also write the plot as PNG beside the SVG (embedded font).
    #[arg(long)]
    png: bool,
    #[command(flatten)]
    export: ExportArgs,
}

/// Runs `rail study`.
pub fn run(a: &StudyArgs) -> anyhow::Result<()> {
    let (asm, _, pr) = a.r.prepare()?;
    let sampling = match a.sample {
        SampleArg::Grid => Sampling::Grid,
        SampleArg::Lhs => Sampling::Lhs { n: a.n, seed: a.seed },
        SampleArg::Random => Sampling::Random { n: a.n, seed: a.seed },
    };
    let of = match a.of {
        OfArg::CriticalSpeed => Quantity::CriticalSpeed {
            speeds_m_s: parse_speed_range(&a.speeds).map_err(|e| anyhow::anyhow!("--speeds: {e}"))?,
            tolerance_m_s: parse_speed(&a.tolerance).map_err(|e| anyhow::anyhow!("--tolerance: {e}"))?,
        },
        OfArg::Modes => Quantity::Modes,
        OfArg::Rms => {
            let s =
                a.speed.as_deref().ok_or_else(|| anyhow::anyhow!("--of rms needs --speed, e.g. --speed 120km/h"))?;
            Quantity::Rms(Box::new(pr), parse_speed(s).map_err(|e| anyhow::anyhow!("--speed: {e}"))?)
        }
    };
    let req = Request {
        vary: a.vary.clone(),
        of,
        sampling,
        base: parse_sets(&asm.model, &a.r.m.set)?,
        gradient: a.gradient,
        threads: a.jobs,
    };
    let pb = progress_bar(0, "study", "variants");
    let r = study::run(&asm, &req, &|| pb.inc(1))?;
    pb.finish_and_clear();
    for n in &r.about.notes {
        eprintln!("{n}");
    }
    if let Some(dir) = a.plot.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|e| anyhow::anyhow!("cannot create '{}': {e}", dir.display()))?;
    }
    match rail_core::report::figures::study(&r, sampling == Sampling::Grid).write(&a.plot, a.png) {
        Ok(()) => eprintln!("wrote {}", a.plot.display()),
        Err(rail_core::plot::PlotError::NoData(_)) => eprintln!("no plot: no variant has a finite result"),
        Err(e) => return Err(e.into()),
    }
    let table = rail_core::report::csv::study(&r);
    if let Some(path) = &a.csv {
        std::fs::write(path, &table).map_err(|e| anyhow::anyhow!("cannot write '{}': {e}", path.display()))?;
        eprintln!("wrote {}", path.display());
    }
    a.export.write(&r)?;
    if a.json {
        print_json(&r)
    } else {
        print!("{table}");
        Ok(())
    }
}
