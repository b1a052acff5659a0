//! Helpers shared by the integration tests: running the real binary, and
//! the generated-against-runtime model checks.

#![allow(dead_code)]

pub mod generated;
#[path = "../../../rail-core/tests/suite/util/paper.rs"]
pub mod paper;

use std::path::PathBuf;
use std::process::{Command, Output};

/// Runs the real `rail` binary from the crate root (so `models/...` paths
/// resolve).
pub fn rail(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_rail"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("rail runs")
}

/// Standard output and standard error as text.
pub fn text(o: &Output) -> (String, String) {
    (String::from_utf8_lossy(&o.stdout).into_owned(), String::from_utf8_lossy(&o.stderr).into_owned())
}

/// Runs a command that must succeed; returns stdout.
pub fn ok(args: &[&str]) -> String {
    let out = rail(args);
    let (stdout, stderr) = text(&out);
    assert!(
        out.status.success(),
        "rail {args:?} failed ({:?}):\nstdout:\n{stdout}\nstderr:\n{stderr}",
        out.status.code()
    );
    stdout
}

/// Runs a command that must fail with a message (exit code 1, no panic);
/// returns stderr.
pub fn fails(args: &[&str]) -> String {
    let out = rail(args);
    let (stdout, stderr) = text(&out);
    assert!(!out.status.success(), "rail {args:?} should fail but succeeded:\n{stdout}");
    assert_eq!(out.status.code(), Some(1), "rail {args:?}: exit code; stderr:\n{stderr}");
    assert!(!stderr.contains("panicked"), "rail {args:?} panicked:\n{stderr}");
    stderr
}

/// Runs a command that must fail, with `needle` in its stderr.
pub fn fails_with(args: &[&str], needle: &str) {
    let err = fails(args);
    assert!(err.contains(needle), "{args:?}: expected '{needle}' in:\n{err}");
}

/// Parses JSON text, with the text in the panic message.
pub fn parse_json(s: &str) -> serde_json::Value {
    serde_json::from_str(s).unwrap_or_else(|e| panic!("not JSON ({e}):\n{s}"))
}

/// Runs a command that must succeed and print JSON.
pub fn json(args: &[&str]) -> serde_json::Value {
    parse_json(&ok(args))
}

/// A fresh, empty temporary directory for one test.
pub fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("rail-it-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).expect("tmp dir");
    d
}

/// Asserts that every SVG file in `paths` (a file, or a folder whose `.svg`
/// files are all checked) passes the layout checks of
/// `rail_core::report::check` (text inside the canvas, labelled ends of
/// log axes, legend disjoint from the data) and, when `each_has_a_plot`,
/// holds at least one plot area (mode-shape drawings have none); returns
/// the number of SVG files checked, which must be at least one.
pub fn assert_layout_ok_with(paths: &[&std::path::Path], each_has_a_plot: bool) -> usize {
    let mut files = Vec::new();
    for p in paths {
        if p.is_dir() {
            for entry in std::fs::read_dir(p).unwrap_or_else(|e| panic!("{}: {e}", p.display())) {
                let path = entry.expect("entry").path();
                if path.extension().is_some_and(|x| x == "svg") {
                    files.push(path);
                }
            }
        } else {
            files.push(p.to_path_buf());
        }
    }
    assert!(!files.is_empty(), "no SVG in {paths:?}");
    for f in &files {
        let svg = std::fs::read_to_string(f).unwrap_or_else(|e| panic!("{}: {e}", f.display()));
        let found = rail_core::report::check::check_svg(&svg).unwrap_or_else(|e| panic!("{}: {e}", f.display()));
        assert!(found.problems.is_empty(), "{}: {:#?}", f.display(), found.problems);
        assert!(!each_has_a_plot || found.plots >= 1, "{}: no plot area found", f.display());
    }
    files.len()
}

/// [`assert_layout_ok_with`] for plots: every file holds a plot area.
pub fn assert_layout_ok(paths: &[&std::path::Path]) -> usize {
    assert_layout_ok_with(paths, true)
}
