//! The simulator: scenarios, integration, driven coordinates, impacts and load pulses.

pub mod integrate;
pub mod report;
pub mod run;
pub mod scenario;
