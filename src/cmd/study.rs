//! `rail study`: a parameter study (grid, Latin hypercube or random
//! sample) evaluated in parallel on every core (`rail_core::study`).

use super::common::{parse_sets, ExportArgs};
use super::response::{prepare_response, ResponseArgs};
use super::stability::DEFAULT_SPEEDS;
use super::sweep::progress_bar;
use clap::{Args, ValueEnum};
use rail_core::study::{self, Of, RmsSpec, Sampling, Study, Vary};
use rail_core::units::{parse_speed, parse_speed_range};
use serde_json::json;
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
    let pr = prepare_response(&a.r)?;
    let asm = &pr.asm;
    let varies: Vec<Vary> = a.vary.iter().map(|s| Vary::parse(s, asm)).collect::<Result<_, _>>()?;
    let sampling = match a.sample {
        SampleArg::Grid => Sampling::Grid,
        SampleArg::Lhs => Sampling::Lhs { n: a.n, seed: a.seed },
        SampleArg::Random => Sampling::Random { n: a.n, seed: a.seed },
    };
    let of = match a.of {
        OfArg::CriticalSpeed => Of::CriticalSpeed {
            speeds: parse_speed_range(&a.speeds).map_err(|e| anyhow::anyhow!("--speeds: {e}"))?,
            tolerance: parse_speed(&a.tolerance).map_err(|e| anyhow::anyhow!("--tolerance: {e}"))?,
        },
        OfArg::Modes => Of::Modes,
        OfArg::Rms => {
            let s =
                a.speed.as_deref().ok_or_else(|| anyhow::anyhow!("--of rms needs --speed, e.g. --speed 120km/h"))?;
            Of::Rms(Box::new(RmsSpec {
                output: pr.output.name.clone(),
                spectrum: pr.spectrum.clone(),
                grid: pr.grid,
                formula: pr.formula,
                method: pr.method,
                speed: parse_speed(s).map_err(|e| anyhow::anyhow!("--speed: {e}"))?,
            }))
        }
    };
    if a.gradient && matches!(of, Of::Rms(_)) {
        anyhow::bail!("--gradient is available for --of critical-speed and --of modes");
    }
    let plan = study::plan(&varies, sampling)?;
    let spec = Study { of, varies, base: parse_sets(&asm.model, &a.r.m.set)?, gradient: a.gradient };
    let pool = rayon::ThreadPoolBuilder::new().num_threads(a.jobs).build()?;
    let pb = progress_bar(plan.len(), "study", "variants");
    let start = std::time::Instant::now();
    let result = pool.install(|| study::run(asm, &spec, &plan, &|| pb.inc(1)));
    let secs = start.elapsed().as_secs_f64();
    pb.finish_and_clear();
    let failed = result.rows.iter().filter(|r| r.note.is_some()).count();
    eprintln!(
        "{} variants in {secs:.2} s on {} thread(s): {:.1} ms per variant per thread; {failed} without a result",
        plan.len(),
        pool.current_num_threads(),
        1e3 * secs * pool.current_num_threads() as f64 / plan.len().max(1) as f64
    );
    if let Some(dir) = a.plot.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|e| anyhow::anyhow!("cannot create '{}': {e}", dir.display()))?;
    }
    match result.plot(&asm.model.name, sampling == Sampling::Grid).write(&a.plot, a.png) {
        Ok(()) => eprintln!("wrote {}", a.plot.display()),
        Err(rail_core::plot::PlotError::NoData(_)) => eprintln!("no plot: no variant has a finite result"),
        Err(e) => return Err(e.into()),
    }
    if let Some(path) = &a.csv {
        std::fs::write(path, result.to_csv()).map_err(|e| anyhow::anyhow!("cannot write '{}': {e}", path.display()))?;
        eprintln!("wrote {}", path.display());
    }
    if a.export.any() {
        let mut arrays = result.to_arrays();
        arrays.text("model", &asm.model.name);
        a.export.write(&arrays)?;
    }
    if a.json {
        let num = |x: f64| if x.is_finite() { json!(x) } else { json!(null) };
        let rows: Vec<_> = result
            .rows
            .iter()
            .map(|r| {
                let mut o = serde_json::Map::new();
                for (n, x) in result.parameters.iter().zip(&r.values).chain(result.quantities.iter().zip(&r.results)) {
                    o.insert(n.clone(), num(*x));
                }
                o.insert("note".into(), json!(r.note));
                serde_json::Value::Object(o)
            })
            .collect();
        let out = json!({"model": asm.model.name, "parameters": result.parameters, "quantities": result.quantities,
            "seconds": secs, "threads": pool.current_num_threads(), "rows": rows});
        println!("{}", serde_json::to_string_pretty(&out)?);
    } else {
        print!("{}", result.to_csv());
    }
    Ok(())
}
