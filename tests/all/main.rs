//! Integration tests of kanegen, one binary with topic modules (links faster than many).

mod analysis;
mod c_export;
mod cli;
mod codegen;
mod constraints;
mod corpus;
mod csv_files;
mod deps;
mod errors;
mod flexible;
mod fuzz;
mod generic;
mod limits;
mod mounts;
mod partials;
mod physics;
mod piecewise;
mod properties;
mod reference;
mod refusals;
mod run_errors;
mod simulate;
mod spatial_beams;
mod speeds;
mod support;
