//! The dependencies compiled for a program that uses kanegen as a library.

use std::process::Command;

/// The package names (one per line, deduplicated) of `cargo tree -p kanegen -e normal,build`
/// with `extra` arguments, or `None` (after a message) when `cargo tree` cannot run here.
fn tree(extra: &[&str]) -> Option<Vec<String>> {
    let out = Command::new(env!("CARGO"))
        .args([
            "tree",
            "-p",
            "kanegen",
            "-e",
            "normal,build",
            "--prefix",
            "none",
            "--offline",
        ])
        .args(extra)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output();
    let out = match out {
        Ok(out) if out.status.success() => out,
        Ok(out) => {
            eprintln!(
                "skipped: cargo tree failed: {}",
                String::from_utf8_lossy(&out.stderr)
            );
            return None;
        }
        Err(e) => {
            eprintln!("skipped: cannot run cargo tree: {e}");
            return None;
        }
    };
    let mut names: Vec<String> = String::from_utf8_lossy(&out.stdout)
        .lines()
        .filter_map(|l| l.split_whitespace().next())
        .map(str::to_owned)
        .collect();
    names.sort();
    names.dedup();
    Some(names)
}

fn present<'a>(names: &[String], banned: &[&'a str]) -> Vec<&'a str> {
    banned
        .iter()
        .copied()
        .filter(|b| names.iter().any(|n| n == b))
        .collect()
}

/// nalgebra is used without its macros and clap through its builder API: neither brings
/// a proc-macro crate.
#[test]
fn no_nalgebra_macros_or_clap_derive() {
    let Some(names) = tree(&[]) else { return };
    let found = present(&names, &["nalgebra-macros", "clap_derive"]);
    assert!(found.is_empty(), "kanegen depends on {found:?}");
}

/// Nothing in kanegen's dependencies, build dependencies included (the models' build
/// script runs the generator), compiles a code generator or proc-macro stack: the
/// generator writes Rust text itself.
#[test]
fn no_code_generator_dependencies() {
    let Some(names) = tree(&[]) else { return };
    let found = present(&names, &["syn", "quote", "prettyplease", "proc-macro2"]);
    assert!(found.is_empty(), "kanegen depends on {found:?}");
}
