//! Independent numeric reference implementations (test oracles) of the
//! double pendulum (closed form) and of system B, `soft_capture` (Lagrange's
//! equations with forward-mode automatic differentiation).

pub mod double_pendulum;
pub mod soft_capture;

pub mod bian2017;
mod cantilever;
mod dual;
pub mod flexible_two_link;
mod quadrature;
pub mod spatial_beam;
