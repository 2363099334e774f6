//! kanegen-frontend: from a model file to a validated [`model::ModelSpec`], shared by the
//! generator (`kanegen-derive`) and the runtime (the numeric solver, the simulator).
//!
//! The stages, in order: [`yaml`] reads the text keeping the location of every value;
//! [`schema`] reads typed fields from it and refuses unknown ones; [`model`] validates
//! and builds the model: parameters, bodies, joints as chains of elementary frames,
//! forces, beams with their assumed-mode [`shapes`], absorbers, named points, and the
//! registry of derived (bind-time) constants, all as expressions of the [`symbolic`]
//! engine with the frame algebra of [`geometry`]. Errors are collected with their spans
//! and rendered by [`diagnostics`].
//!
//! ```
//! let src = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../models/double_pendulum.yaml")).unwrap();
//! let model = kanegen_frontend::model::load(&src, "models/double_pendulum.yaml").unwrap();
//! assert_eq!(model.n_q(), 2);
//! ```
#![warn(missing_docs)]

pub mod diagnostics;
pub mod geometry;
pub mod model;
pub mod schema;
pub mod shapes;
pub mod symbolic;
pub mod yaml;

pub use diagnostics::{ModelError, ModelErrors};
