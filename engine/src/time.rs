//! Simulation time and the time-step proposals systems make.

use bevy_ecs::prelude::*;

/// Current time, the step being taken, and how many steps have been taken.
/// During a step `t` is the time at its start; the run loop advances it after.
#[derive(Resource, Clone, Copy, Debug, Default)]
pub struct SimClock {
    pub t: f64,
    pub dt: f64,
    pub step: u64,
    /// True during the relaxation of the initial positions
    /// ([`relaxation`](crate::relaxation)): step 0 is repeated with v = 0, and
    /// systems that impose the set-up's state on the first evaluation do so again.
    pub relaxing: bool,
}

/// The smallest time step any system asked for during the last step; the run
/// loop takes the next step's dt from it (clipped to output times and TEnd).
#[derive(Resource, Clone, Copy, Debug)]
pub struct TimestepLimit {
    dt: f64,
    /// Who asked for the smallest step, for error messages.
    pub limited_by: &'static str,
    /// The step was planned to land on the [`LandingTimes`] already (individual
    /// time steps): the run loop takes it as it is.
    pub exact: bool,
}

impl Default for TimestepLimit {
    fn default() -> Self {
        TimestepLimit {
            dt: f64::INFINITY,
            limited_by: "nothing",
            exact: false,
        }
    }
}

impl TimestepLimit {
    pub fn reset(&mut self) {
        *self = TimestepLimit::default();
    }

    pub fn propose(&mut self, dt: f64, by: &'static str) {
        if dt < self.dt || dt.is_nan() {
            self.dt = dt;
            self.limited_by = by;
        }
    }

    /// The one step a planning integrator has chosen; it replaces any other proposal.
    pub fn propose_exact(&mut self, dt: f64, by: &'static str) {
        self.dt = dt;
        self.limited_by = by;
        self.exact = true;
    }

    pub fn get(&self) -> f64 {
        self.dt
    }
}

/// The times the run loop must land on exactly (outputs and TEnd), ascending;
/// empty when steps are taken by hand (benchmarks, tests).
#[derive(Resource, Clone, Debug, Default)]
pub struct LandingTimes(pub Vec<f64>);

impl LandingTimes {
    /// The first landing after `t` (beyond round-off), if any.
    pub fn after(&self, t: f64) -> Option<f64> {
        self.0
            .iter()
            .copied()
            .find(|&l| l > t + 1e-12 * l.abs().max(f64::MIN_POSITIVE))
    }
}

/// Work done so far, for speed figures.
#[derive(Resource, Clone, Copy, Debug, Default)]
pub struct WorkCounters {
    /// Particle force evaluations (one per active particle per step).
    pub particle_updates: u64,
}
