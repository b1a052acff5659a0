//! Writes one test module per file in models/ into OUT_DIR (included by
//! tests/integration/generated.rs), so that every model is compiled through
//! #[derive(RailModel)] and checked against the runtime path without anyone
//! writing a test for it. Cheap: it lists a directory and writes text.

use std::fmt::Write;
use std::path::Path;

/// The largest `Const<N>` nalgebra maps to a type number (`ToTypenum`).
const MAX_TYPENUM: usize = 127;

fn main() {
    println!("cargo:rerun-if-changed=models");
    println!("cargo:rerun-if-changed=build.rs");
    let dir = Path::new(&std::env::var("CARGO_MANIFEST_DIR").expect("set by cargo")).join("models");
    let mut files: Vec<String> = std::fs::read_dir(&dir)
        .map(|rd| {
            rd.filter_map(|e| e.ok())
                .map(|e| e.file_name().to_string_lossy().into_owned())
                .filter(|n| n.ends_with(".toml"))
                .collect()
        })
        .unwrap_or_default();
    files.sort();
    let mut out = String::new();
    for f in &files {
        let stem = &f[..f.len() - ".toml".len()];
        let module: String =
            stem.chars().map(|c| if c.is_ascii_alphanumeric() { c.to_ascii_lowercase() } else { '_' }).collect();
        println!("cargo:rerun-if-changed=models/{f}");
        // nalgebra's fixed-size decompositions need type numbers, which end
        // at 127: a larger model is checked on its matrices only. A file
        // that does not load is left to the macro, whose error is the test.
        let loaded = rail_model::model::Model::from_path(&dir.join(f));
        let ndof = loaded.as_ref().map(|m| m.ndof()).unwrap_or(0);
        // A model with elements the generator refuses (internal states,
        // nonlinear characteristics: docs/derive.md) is checked for that
        // refusal instead.
        if loaded.as_ref().is_ok_and(|m| !m.elements.is_empty()) {
            let _ = writeln!(
                out,
                "#[allow(non_snake_case)]\nmod model_{module} {{\n    #[test]\n    fn generator_refuses_it_and_runtime_takes_it() {{\n        crate::util::generated::check_refused(\"models/{f}\");\n    }}\n}}\n"
            );
            continue;
        }
        let check = if ndof > MAX_TYPENUM { "check_model_matrices" } else { "check_model" };
        let _ = writeln!(
            out,
            "#[allow(non_snake_case)]\nmod model_{module} {{\n    #[derive(::rail_derive::RailModel)]\n    #[rail(model = \"models/{f}\")]\n    pub struct Model;\n\n    #[test]\n    fn generated_matches_runtime() {{\n        crate::util::generated::{check}::<Model, {{ Model::NDOF }}, {{ Model::NINPUT }}>(\"models/{f}\");\n    }}\n}}\n"
        );
    }
    let _ = writeln!(
        out,
        "/// Model files covered, for a test that none is skipped.\npub const MODEL_FILES: [&str; {}] = [{}];",
        files.len(),
        files.iter().map(|f| format!("\"models/{f}\"")).collect::<Vec<_>>().join(", ")
    );
    let dest = Path::new(&std::env::var("OUT_DIR").expect("set by cargo")).join("generated_models.rs");
    if let Err(e) = std::fs::write(&dest, out) {
        println!("cargo:warning=cannot write {}: {e}", dest.display());
    }
}
