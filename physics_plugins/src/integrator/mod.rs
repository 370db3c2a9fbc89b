//! Time integration: kick–drift–kick leap-frog with a global CFL step.

pub mod leapfrog;
pub mod timestep;

pub use leapfrog::{HalfStepState, LeapfrogPlugin};
