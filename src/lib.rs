//! kanegen: Kane's equations of multibody systems, derived symbolically from YAML model
//! files and emitted as specialized Rust at build time.
//!
//! This root package holds the command-line program and the library behind it. The
//! generated models live in [`kanegen_models`] (one module per `models/*.yaml`), the
//! generator in [`kanegen_derive`].
//!
//! ```
//! let out = kanegen::eval::evaluate(&kanegen::eval::EvalRequest {
//!     model: "double_pendulum".into(),
//!     q: vec![0.1, 0.2],
//!     ..Default::default()
//! })
//! .unwrap();
//! assert_eq!(out["coordinates"], serde_json::json!(["q1", "q2"]));
//! ```

pub mod analysis;
pub mod cli;
pub mod diagnose;
pub mod eval;
pub mod formulas;
pub mod generic;
pub mod resonance;
pub mod source;

pub use kanegen_derive;
pub use kanegen_frontend;
pub use kanegen_models;
pub mod sim;
pub mod view;
