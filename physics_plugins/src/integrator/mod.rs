//! Time integration: kick–drift–kick leap-frog, with one global CFL step or
//! with hierarchical individual steps (`Time.IndividualTimeSteps`).

pub mod active_set;
pub mod individual;
pub mod leapfrog;
pub mod rate_terms;
pub mod step_limits;
pub mod timestep;

pub use active_set::{ActiveSet, ParticleSteps, StateDelta};
pub use leapfrog::{HalfStepState, LeapfrogPlugin};
pub use rate_terms::{
    AddRateTerm, Booking, HalfSteps, RateTerm, Rates, Shortfalls, TermKind, TermSet, Weights,
    part_of, weighted_parts,
};
pub use step_limits::ParticleStepLimits;
