//! Analysis: linearization and modes, internal-resonance tuning, optimization of
//! scenarios by particle swarm, and parameter sweeps.

pub mod commands;
pub mod linear;
pub mod optimize;
pub mod pso;
pub mod roots;
pub mod study;
pub mod sweep;
pub mod tune;
