//! kanegen-derive: from a model YAML to Kane's equations and emitted Rust.
#![warn(missing_docs)]

pub mod symbolic;
