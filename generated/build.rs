//! Runs the generator over every `../models/*.yaml` and writes one module each into
//! `OUT_DIR`, plus `models.rs`, the index that `src/lib.rs` includes. A model with an
//! error fails the build with the same message the CLI prints.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// Above this many operations in all of a model's emitted functions, the build warns.
const LARGE_MODEL_OPS: usize = 200_000;

fn write_if_changed(path: &Path, text: &str) {
    if std::fs::read_to_string(path).ok().as_deref() != Some(text)
        && let Err(e) = std::fs::write(path, text)
    {
        println!("cargo::error=cannot write {}: {e}", path.display());
    }
}

fn main() -> ExitCode {
    println!("cargo::rerun-if-changed=build.rs");
    println!("cargo::rerun-if-changed=../models");
    let out_dir = PathBuf::from(std::env::var("OUT_DIR").expect("cargo sets OUT_DIR"));
    let models = Path::new("../models");
    let mut files: Vec<PathBuf> = match std::fs::read_dir(models) {
        Ok(rd) => rd
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.extension().is_some_and(|x| x == "yaml"))
            .collect(),
        Err(e) => {
            eprintln!(
                "error: cannot read the models folder {}: {e}",
                models.display()
            );
            return ExitCode::FAILURE;
        }
    };
    files.sort();
    let mut index =
        String::from("/// Every built-in model.\npub static MODELS: &[&dyn Model] = &[\n");
    let mut mods = String::new();
    let mut failed = false;
    for path in &files {
        println!("cargo::rerun-if-changed={}", path.display());
        let stem = path
            .file_stem()
            .and_then(|s| s.to_str())
            .unwrap_or_default()
            .to_owned();
        let origin = format!("models/{stem}.yaml");
        let valid_ident = stem
            .chars()
            .next()
            .is_some_and(|c| c.is_ascii_lowercase() || c == '_')
            && stem
                .chars()
                .all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '_');
        if !valid_ident {
            eprintln!(
                "error: model file name `{stem}.yaml` must be a lowercase Rust identifier (letters, digits, `_`)\n  --> {origin}"
            );
            failed = true;
            continue;
        }
        let text = match std::fs::read_to_string(path) {
            Ok(t) => t,
            Err(e) => {
                eprintln!("error: cannot read {origin}: {e}");
                failed = true;
                continue;
            }
        };
        match kanegen_derive::generate_with_stats(&text, &origin) {
            Ok((code, stats)) => {
                // Very big emitted functions compile slowly: say so instead of a silent wait.
                let ops: usize = stats.functions.iter().map(|(_, c)| c.total()).sum();
                if ops > LARGE_MODEL_OPS {
                    println!(
                        "cargo::warning={origin} emits {ops} operations ({} KiB of Rust); compiling it may take minutes (fewer beam modes or coordinates make it smaller)",
                        code.len() / 1024
                    );
                }
                write_if_changed(&out_dir.join(format!("{stem}.rs")), &code);
                mods += &format!(
                    "#[doc = \"Generated from `{origin}`.\"]\n#[allow(clippy::all, clippy::pedantic, non_snake_case, unused_variables, unused_parens, reason = \"generated code\")]\npub mod {stem} {{\n    include!(concat!(env!(\"OUT_DIR\"), \"/{stem}.rs\"));\n    /// The model file this module was generated from.\n    pub const SOURCE: &str = include_str!(concat!(env!(\"CARGO_MANIFEST_DIR\"), \"/../{origin}\"));\n}}\n"
                );
                index += &format!("    &{stem}::MODEL,\n");
            }
            Err(errors) => {
                eprintln!("{errors}");
                failed = true;
            }
        }
    }
    index += "];\n";
    write_if_changed(&out_dir.join("models.rs"), &(mods + &index));
    if failed {
        ExitCode::FAILURE
    } else {
        ExitCode::SUCCESS
    }
}
