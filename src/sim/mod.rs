//! The simulator: scenarios, integration, driven coordinates, impacts and load pulses.

pub mod integrate;
