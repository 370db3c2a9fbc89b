//! How a run reports what went wrong: [`RunError`] from the run loop,
//! [`SetupError`] from a problem's set-up, [`StepFailure`] from a system in a
//! step. Their own module, so the plugins and the restore code that raise them
//! need not import the run loop.

use bevy_ecs::prelude::*;
use std::fmt;

/// Why a run stopped early.
#[derive(Debug)]
pub enum RunError {
    /// The problem could not be set up from the parameters (bad input).
    Setup(String),
    /// Output could not be written.
    Io(String),
    /// The state cannot go on: non-finite, an unsolvable h, a negative
    /// pressure, a collapsed or stalled step, an energy runaway.
    Unstable(String),
}

impl fmt::Display for RunError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            RunError::Setup(m) | RunError::Io(m) | RunError::Unstable(m) => f.write_str(m),
        }
    }
}

impl std::error::Error for RunError {}

/// A system that finds the state unusable (a smoothing length that cannot
/// be solved, say) inserts this: the run stops after the step with its
/// message (naming the particle and the quantity), keeping the outputs
/// written so far and not writing the broken state.
#[derive(Resource, Debug)]
pub struct StepFailure(pub String);

/// A problem's setup reports bad input by inserting this resource.
#[derive(Resource, Debug)]
pub struct SetupError(pub String);
