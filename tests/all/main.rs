//! Integration tests of kanegen, one binary with topic modules (links faster than many).

mod cli;
mod codegen;
mod errors;
mod flexible;
mod generic;
mod physics;
mod reference;
mod simulate;
mod support;
