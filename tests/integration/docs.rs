//! Docs that cannot drift (issue 20, item 5): every performance table in
//! README.md and docs/*.md is a block rendered from a results file that a
//! bench script writes (benches/run_all.py -> benches/results/NAME.json):
//!
//! ```text
//! <!-- results benches/results/NAME.json -->
//! (the rendered caption and table)
//! <!-- end results -->
//! ```
//!
//! The test renders each block from its file and fails when the text in
//! the doc differs (a figure edited by hand, or a results file rerun and
//! the doc not re-rendered), and when a time (a number followed by ms, us
//! or µs) appears outside a block in README.md or docs/benchmarks.md (the
//! other docs still quote dated measurements in their text: docs/response.md,
//! simulation.md and contact-geometry.md, to be moved into blocks).
//! `RAIL_UPDATE_DOCS=1 cargo test --test integration docs_` rewrites the
//! blocks from the files.

use std::path::{Path, PathBuf};

const OPEN: &str = "<!-- results ";
const CLOSE: &str = "<!-- end results -->";

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// A cell: numbers as serde_json prints them (the file's own digits),
/// strings as they are, null as "-".
fn cell(v: &serde_json::Value) -> String {
    match v {
        serde_json::Value::Null => "-".into(),
        serde_json::Value::String(s) => s.clone(),
        other => other.to_string(),
    }
}

/// The caption and table of one results file.
fn render(file: &Path) -> String {
    let text = std::fs::read_to_string(file).unwrap_or_else(|e| panic!("{}: {e}", file.display()));
    let r: serde_json::Value = serde_json::from_str(&text).unwrap_or_else(|e| panic!("{}: {e}", file.display()));
    let m = &r["machine"];
    let la = &r["load_average"];
    let note = r["note"].as_str().filter(|n| !n.is_empty()).map(|n| format!(" {n}")).unwrap_or_default();
    let mut out = format!(
        "`{}`: {}, commit {}, {} ({} CPUs), load average {} before, {} after.{note}\n\n",
        r["command"].as_str().unwrap_or(""),
        r["date"].as_str().unwrap_or(""),
        r["commit"].as_str().unwrap_or(""),
        m["cpu"].as_str().unwrap_or(""),
        m["nproc"],
        la["before"],
        la["after"],
    );
    let cols: Vec<(String, String)> = r["columns"]
        .as_array()
        .expect("columns")
        .iter()
        .map(|c| (c[0].as_str().unwrap_or("").to_string(), c[1].as_str().unwrap_or("").to_string()))
        .collect();
    out.push_str(&format!("| {} |\n", cols.iter().map(|c| c.1.as_str()).collect::<Vec<_>>().join(" | ")));
    out.push_str(&format!("|{}\n", "---|".repeat(cols.len())));
    for row in r["rows"].as_array().expect("rows") {
        let cells: Vec<String> = cols.iter().map(|(k, _)| cell(&row[k.as_str()])).collect();
        out.push_str(&format!("| {} |\n", cells.join(" | ")));
    }
    out
}

/// A number directly followed by a time unit: `12.4 ms`, `226us`, `5 µs`.
fn has_time(line: &str) -> Option<String> {
    let b: Vec<char> = line.chars().collect();
    for i in 0..b.len() {
        if !b[i].is_ascii_digit() {
            continue;
        }
        let mut j = i + 1;
        if j < b.len() && b[j] == ' ' {
            j += 1;
        }
        for unit in ["ms", "us", "µs"] {
            let u: Vec<char> = unit.chars().collect();
            if b.len() >= j + u.len() && b[j..j + u.len()] == u[..] {
                let after = b.get(j + u.len());
                if after.is_none_or(|c| !c.is_alphanumeric()) {
                    return Some(b[i.saturating_sub(20)..(j + u.len()).min(b.len())].iter().collect());
                }
            }
        }
    }
    None
}

fn docs() -> Vec<PathBuf> {
    let mut v = vec![root().join("README.md")];
    let mut d: Vec<PathBuf> = std::fs::read_dir(root().join("docs"))
        .expect("docs")
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "md"))
        .collect();
    d.sort();
    v.extend(d);
    v
}

#[test]
fn docs_quote_the_bench_results_files() {
    let update = std::env::var_os("RAIL_UPDATE_DOCS").is_some();
    let mut blocks = 0;
    let mut problems = Vec::new();
    for doc in docs() {
        let text = std::fs::read_to_string(&doc).expect("doc");
        let mut out = String::new();
        let mut rest = text.as_str();
        let mut outside = String::new();
        while let Some(i) = rest.find(OPEN) {
            let (before, from) = rest.split_at(i);
            outside.push_str(before);
            out.push_str(before);
            let end_of_open = from.find("-->").expect("an open marker ends with -->") + 3;
            let marker = &from[..end_of_open];
            let file = marker[OPEN.len()..marker.len() - 3].trim();
            let body_start = end_of_open + 1;
            let close = from.find(CLOSE).unwrap_or_else(|| panic!("{}: {marker} is not closed", doc.display()));
            let body = &from[body_start.min(close)..close];
            let want = render(&root().join(file));
            if body != want {
                problems.push(format!("{}: the block of {file} differs from the file's rendering", doc.display()));
            }
            out.push_str(marker);
            out.push('\n');
            out.push_str(&want);
            out.push_str(CLOSE);
            rest = &from[close + CLOSE.len()..];
            blocks += 1;
        }
        outside.push_str(rest);
        out.push_str(rest);
        let strict = doc.ends_with("README.md") || doc.ends_with("benchmarks.md");
        for (k, line) in outside.lines().enumerate().filter(|_| strict) {
            if let Some(t) = has_time(line) {
                problems.push(format!("{}:{}: a time outside a results block: '{t}'", doc.display(), k + 1));
            }
        }
        if update && out != text {
            std::fs::write(&doc, out).expect("write doc");
        }
    }
    assert!(blocks >= 5, "the bench results are quoted in the docs ({blocks} blocks found)");
    if !update {
        assert!(problems.is_empty(), "{} problem(s):\n{}", problems.len(), problems.join("\n"));
    }
}

/// Every results file has the fields the renderer and readers need.
#[test]
fn docs_results_files_are_complete() {
    let dir = root().join("benches/results");
    let mut n = 0;
    for e in std::fs::read_dir(&dir).expect("benches/results") {
        let p = e.expect("entry").path();
        if p.extension().is_none_or(|x| x != "json") {
            continue;
        }
        let r: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&p).expect("read")).expect("json");
        for k in ["bench", "command", "date", "commit", "machine", "load_average", "columns", "rows"] {
            assert!(!r[k].is_null(), "{}: no '{k}'", p.display());
        }
        assert!(r["machine"]["cpu"].is_string() && r["machine"]["nproc"].is_number(), "{}", p.display());
        assert!(r["rows"].as_array().is_some_and(|a| !a.is_empty()), "{}: no row", p.display());
        n += 1;
    }
    assert!(n >= 5, "one results file per bench, found {n}");
    assert_eq!(has_time("took 12.4 ms."), Some("took 12.4 ms".into()));
    assert_eq!(has_time("5 mss"), None);
}
