//! Structured-mutation fuzzing of the model loader and of the library
//! functions the CLI commands call (issue 10): every shipped model's TOML
//! text (and the reproducers in `tests/fuzz-corpus/`) is mutated token- and
//! line-wise (delete, duplicate, replace tokens; huge, tiny and non-finite
//! numbers; deep nesting; stray characters; truncation), then loaded,
//! assembled, solved for modes, damped modes, a response and code. Every
//! step must return a result or an error: no panic, no hang (a case has
//! 60 s), no NaN or inf in a result.
//!
//! `cargo test` runs `RAIL_FUZZ_CASES` cases (default 64, a few seconds);
//! docs/robustness.md describes the long run (`RAIL_FUZZ_CASES=1000000`).

use proptest::prelude::*;
use proptest::test_runner::{Config, TestRunner};
use rail_core::assemble::Assembler;
use rail_core::model::Model;
use rail_core::response::{self, Formula, GridSpec, InputGeometry, Method, Output, Setup, Spacing};
use rail_core::track::TrackSpectrum;
use std::path::Path;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::mpsc;
use std::time::Duration;

/// Numbers that probe the ranges: zero, signs, the f64 limits, beyond them.
const NUMBERS: [&str; 16] = [
    "0",
    "-1",
    "1e-320",
    "5e-324",
    "1e-400",
    "1e308",
    "1e999",
    "-1e308",
    "nan",
    "inf",
    "-inf",
    "1e200",
    "1e-200",
    "2.2250738585072014e-308",
    "0.0",
    "1e15",
];

/// Text that probes the expression parser when inserted into a string.
const FRAGMENTS: [&str; 12] = ["(", ")", "^", "-", "/0", "*0", "sqrt(-1)", "ln(0)", "1e200*1e200*", "0/0", "inf", "é"];

/// A mutation: what to do, where (a fraction of the text's tokens or
/// lines) and with what (an index into a table).
#[derive(Clone, Debug)]
struct Mutation {
    kind: u8,
    at: u32,
    arg: u32,
}

fn mutation() -> impl Strategy<Value = Mutation> {
    (0u8..11, any::<u32>(), any::<u32>()).prop_map(|(kind, at, arg)| Mutation { kind, at, arg })
}

/// Byte ranges of the tokens of a TOML text: runs of word characters, and
/// each punctuation character on its own.
fn tokens(text: &str) -> Vec<(usize, usize)> {
    let mut out = Vec::new();
    let mut start = None;
    for (i, c) in text.char_indices() {
        let word = c.is_alphanumeric() || "_.+-".contains(c);
        match (word, start) {
            (true, None) => start = Some(i),
            (false, Some(s)) => {
                out.push((s, i));
                start = None;
            }
            _ => {}
        }
        if !word && !c.is_whitespace() {
            out.push((i, i + c.len_utf8()));
        }
    }
    if let Some(s) = start {
        out.push((s, text.len()));
    }
    out
}

fn is_number(t: &str) -> bool {
    t.parse::<f64>().is_ok() && t.bytes().any(|b| b.is_ascii_digit())
}

/// Applies one mutation to `text`.
fn apply(text: &str, m: &Mutation) -> String {
    let toks = tokens(text);
    let lines: Vec<&str> = text.lines().collect();
    if toks.is_empty() || lines.is_empty() {
        return text.to_string();
    }
    let t = toks[m.at as usize % toks.len()];
    let other = toks[m.arg as usize % toks.len()];
    let splice = |range: (usize, usize), with: &str| format!("{}{}{}", &text[..range.0], with, &text[range.1..]);
    match m.kind {
        0 => splice(t, ""),
        1 => splice(t, &format!("{0} {0}", &text[t.0..t.1])),
        2 => splice(t, &text[other.0..other.1]),
        3 => {
            // A number token, replaced by a probing number.
            let nums: Vec<_> = toks.iter().filter(|r| is_number(&text[r.0..r.1])).collect();
            match nums.get(m.at as usize % nums.len().max(1)) {
                Some(r) => splice(**r, NUMBERS[m.arg as usize % NUMBERS.len()]),
                None => text.to_string(),
            }
        }
        4 => {
            // Deep nesting around the content of a quoted expression.
            let quotes: Vec<usize> = text.match_indices('"').map(|(i, _)| i).collect();
            if quotes.len() < 2 {
                return text.to_string();
            }
            let q = (m.at as usize % (quotes.len() / 2)) * 2;
            let (a, b) = (quotes[q] + 1, quotes[q + 1]);
            let depth = [10, 255, 256, 257, 1000, 20_000][m.arg as usize % 6];
            let (open, close) = match (m.arg / 6) % 4 {
                0 => ("(".repeat(depth), ")".repeat(depth)),
                1 => ("-".repeat(depth), String::new()),
                2 => ("1^".repeat(depth), String::new()),
                _ => ("abs(".repeat(depth), ")".repeat(depth)),
            };
            format!("{}{open}{}{close}{}", &text[..a], &text[a..b], &text[b..])
        }
        5 => lines
            .iter()
            .enumerate()
            .filter(|(i, _)| *i != m.at as usize % lines.len())
            .map(|x| *x.1)
            .collect::<Vec<_>>()
            .join("\n"),
        6 => {
            let i = m.at as usize % lines.len();
            let mut l = lines.clone();
            l.insert(i, lines[i]);
            l.join("\n")
        }
        7 => {
            let mut l = lines.clone();
            l.swap(m.at as usize % lines.len(), m.arg as usize % lines.len());
            l.join("\n")
        }
        8 => {
            // A parser-probing fragment inside a token.
            splice((t.1, t.1), FRAGMENTS[m.arg as usize % FRAGMENTS.len()])
        }
        9 => {
            let mut cut = m.at as usize % text.len();
            while !text.is_char_boundary(cut) {
                cut -= 1;
            }
            text[..cut].to_string()
        }
        _ => splice((t.0, t.0), ["\"", "'", "[", "]", "{", "}", "=", "#", "\n", "\\", "\u{0}"][m.arg as usize % 11]),
    }
}

/// The texts mutations start from: the shipped models and the saved
/// reproducers.
fn corpus() -> Vec<(String, String)> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut out = Vec::new();
    for dir in [root.join("../models"), root.join("tests/fuzz-corpus")] {
        let Ok(entries) = std::fs::read_dir(&dir) else { continue };
        let mut files: Vec<_> = entries.filter_map(|e| e.ok()).map(|e| e.path()).collect();
        files.sort();
        for f in files.into_iter().filter(|f| f.extension().is_some_and(|x| x == "toml")) {
            if let Ok(t) = std::fs::read_to_string(&f) {
                out.push((f.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default(), t));
            }
        }
    }
    assert!(out.len() >= 8, "the shipped models are the corpus");
    out
}

fn finite(what: &str, xs: impl IntoIterator<Item = f64>) -> Result<(), String> {
    match xs.into_iter().find(|x| !x.is_finite()) {
        Some(x) => Err(format!("{what} holds {x}")),
        None => Ok(()),
    }
}

/// How many cases reached each stage: loaded, assembled, natural modes,
/// matrices at a speed, damped modes, response (printed by the test, to
/// show the mutations reach the solvers).
static STAGES: [AtomicUsize; 6] = [const { AtomicUsize::new(0) }; 6];

fn reached(stage: usize) {
    STAGES[stage].fetch_add(1, Ordering::Relaxed);
}

/// Loads a (mutated) model and runs what the commands run; `Err` is a
/// robustness failure (a non-finite result), an error of the library is
/// the expected answer to bad input and ends the case.
fn exercise(text: &str) -> Result<(), String> {
    let Ok(model) = Model::from_str(text, "fuzz.toml") else { return Ok(()) };
    reached(0);
    let _ = rail_core::codegen::generate(&model, "Fuzz");
    let Ok(asm) = Assembler::new(model) else { return Ok(()) };
    let Ok(p) = asm.parameters(&[]) else { return Ok(()) };
    reached(1);
    if p.iter().any(|x| x.is_nan()) {
        return Err("a parameter value is NaN".into());
    }
    if let Ok(mats) = asm.evaluate(&p, None) {
        finite("M", mats.m.iter().copied())?;
        finite("K_suspension", mats.k_susp.iter().copied())?;
        if let Ok(lm) = rail_core::modal::labelled_modes(&asm.model, &p, &mats.m, &mats.k_susp) {
            reached(2);
            finite("omega^2", lm.modes.omega2.iter().copied())?;
            finite("mode shapes", lm.modes.shapes.iter().copied())?;
        }
    }
    let v = 20.0;
    let Ok(mats) = asm.evaluate(&p, Some(v)) else { return Ok(()) };
    reached(3);
    finite("K", mats.k().iter().copied())?;
    finite("C", mats.c().iter().copied())?;
    if asm.model.has_creep() {
        if let Ok(r) = rail_core::stability::root_locus(
            &asm,
            &p,
            &[10.0, 30.0],
            &rail_core::stability::StabilityCriterion::with_speed_tolerance(1.0),
            &mut |_, _| {},
        ) {
            reached(4);
            for pt in &r.points {
                finite("eigenvalues", pt.roots.iter().flat_map(|m| [m.eigenvalue.re, m.eigenvalue.im]))?;
            }
        }
    }
    if asm.model.ninput() > 0 {
        let (Ok(geometry), Ok(out)) =
            (InputGeometry::from_model(&asm.model, &p), Output::parse(&asm.model, &p, &asm.model.dof_name(0)))
        else {
            return Ok(());
        };
        let spectrum = TrackSpectrum::by_name("fra5-alignment").map_err(|e| e.to_string())?;
        let sys_at = |v: f64| asm.system_at(&p, v).map_err(response::ResponseError::from);
        let c = out.dense(asm.model.ndof());
        let setup = Setup {
            system_at: &sys_at,
            geometry: &geometry,
            output: &c,
            excitation: &rail_core::response::Excitation::alignment(spectrum.clone()),
            grid: GridSpec { start_hz: 0.1, stop_hz: 50.0, points: 60, spacing: Spacing::Log, refine: 0.0 },
            formula: Formula::Exact,
            method: Method::Modal,
            feedthrough: &[],
        };
        if let Ok(r) = response::analyze_speed(&setup, v) {
            reached(5);
            finite("RMS", [r.rms.displacement, r.rms.velocity, r.rms.acceleration])?;
        }
    }
    Ok(())
}

/// Runs one case on its own thread (8 MiB, the main thread's stack) with a
/// time limit, turning a panic or a hang into a failure.
fn run_case(text: String) -> Result<(), String> {
    let (tx, rx) = mpsc::channel();
    std::thread::Builder::new()
        .stack_size(8 << 20)
        .spawn(move || {
            let r = std::panic::catch_unwind(|| exercise(&text)).unwrap_or_else(|p| {
                Err(format!(
                    "panic: {}",
                    p.downcast_ref::<String>()
                        .cloned()
                        .or(p.downcast_ref::<&str>().map(|s| s.to_string()))
                        .unwrap_or_default()
                ))
            });
            let _ = tx.send(r);
        })
        .map_err(|e| e.to_string())?;
    rx.recv_timeout(Duration::from_secs(60)).unwrap_or_else(|_| Err("no answer within 60 s (a hang)".into()))
}

fn cases() -> u32 {
    std::env::var("RAIL_FUZZ_CASES").ok().and_then(|s| s.parse().ok()).unwrap_or(64)
}

#[test]
fn mutated_models_give_a_result_or_an_error() {
    let corpus = corpus();
    let n = corpus.len();
    let mut runner = TestRunner::new(Config { cases: cases(), failure_persistence: None, ..Config::default() });
    let strategy = (0..n, prop::collection::vec(mutation(), 1..4));
    let result = runner.run(&strategy, |(i, muts)| {
        let mut text = corpus[i].1.clone();
        for m in &muts {
            text = apply(&text, m);
        }
        if let Err(why) = run_case(text.clone()) {
            let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../target/fuzz-failures");
            let _ = std::fs::create_dir_all(&dir);
            let file = dir.join(format!("{}-{:016x}.toml", corpus[i].0.trim_end_matches(".toml"), fxhash(&text)));
            let _ = std::fs::write(&file, &text);
            return Err(TestCaseError::fail(format!(
                "{why} (from {} by {muts:?}; text in {})",
                corpus[i].0,
                file.display()
            )));
        }
        Ok(())
    });
    let stages: Vec<usize> = STAGES.iter().map(|s| s.load(Ordering::Relaxed)).collect();
    println!(
        "fuzz: {} cases; loaded {}, assembled {}, natural modes {}, matrices at 20 m/s {}, damped modes {}, response {}",
        cases(),
        stages[0],
        stages[1],
        stages[2],
        stages[3],
        stages[4],
        stages[5]
    );
    if let Err(e) = result {
        panic!("{e}");
    }
}

/// A short content hash for failure file names.
fn fxhash(s: &str) -> u64 {
    s.bytes().fold(0xcbf2_9ce4_8422_2325, |h, b| (h ^ b as u64).wrapping_mul(0x0100_0000_01b3))
}

/// Each mutation kind changes the text as documented (the fuzzer's own
/// test: a mutation that did nothing would test nothing).
#[test]
fn mutations_change_the_text() {
    let text = "[parameters]\nk = { value = \"2*k0\" }\nk0 = { value = 5e5 }\n";
    for kind in 0..11 {
        let m = Mutation { kind, at: 3, arg: 4 };
        assert_ne!(apply(text, &m), text, "mutation kind {kind} left the text unchanged");
    }
    let deep = apply(text, &Mutation { kind: 4, at: 0, arg: 3 });
    assert!(deep.contains(&format!("{}2*k0{}", "(".repeat(257), ")".repeat(257))), "{deep}");
}

/// Every saved reproducer is refused with an error that has a location.
#[test]
fn corpus_reproducers_are_refused_with_a_location() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fuzz-corpus");
    let mut n = 0;
    for entry in std::fs::read_dir(&dir).expect("tests/fuzz-corpus") {
        let path = entry.expect("entry").path();
        let e = Model::from_path(&path).expect_err(&path.display().to_string());
        assert!(e.location().is_some(), "{}: {e}", path.display());
        n += 1;
    }
    assert!(n >= 4, "the reproducers of issue 10");
}
