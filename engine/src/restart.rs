//! What a snapshot carries besides the particles so that a run resumed from it
//! continues bitwise as the uninterrupted run would ([`RunState`]), and the
//! restoring of a recorded state ([`RestoreFrom`]).
//!
//! A recorded state is taken after a completed step: positions, velocities,
//! u, B, ψ, h and the last rates of every particle, plus the next time step
//! the physics asked for. Resuming restores exactly that and does not
//! re-evaluate the rates, so the next step is the same step.

use crate::components::*;
use crate::domain::Domain;
use crate::recording::{Column, Snapshot};
use bevy_ecs::prelude::*;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// The run loop's own state, stored in every snapshot's header.
#[derive(Clone, Debug, Default, Serialize, Deserialize, PartialEq)]
pub struct RunState {
    /// Total energy and momentum at t = 0 (for the summary's errors).
    pub e_tot0: f64,
    /// The initial energy terms' summed magnitudes (what energy errors are
    /// relative to; 0 in recordings made before it was kept).
    #[serde(default)]
    pub e_scale0: f64,
    pub momentum0: [f64; 3],
    /// The first and the smallest time step the physics asked for (∞ before
    /// the first step, which JSON writes as null).
    pub dt_first: f64,
    #[serde(deserialize_with = "infinite_if_null")]
    pub dt_min: f64,
    /// The time step the physics asks for next.
    pub dt_next: f64,
    /// Particle-steps with a negative pressure or density so far.
    pub n_negative: u64,
    /// Force evaluations so far.
    pub particle_updates: u64,
    /// Index of the next time-based output.
    pub next_out: usize,
    /// Scalar state of plugins ([`RestartValues`]).
    #[serde(default)]
    pub values: BTreeMap<String, f64>,
}

fn infinite_if_null<'de, D: serde::Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::INFINITY))
}

/// Scalars plugins keep across a restart (e.g. the energy removed by cleaning),
/// written in `Measure` and read back from `RestoreFrom::value` in `Setup`.
#[derive(Resource, Clone, Debug, Default)]
pub struct RestartValues(pub BTreeMap<String, f64>);

/// Present when a run resumes from a recorded snapshot instead of setting up.
#[derive(Resource, Clone, Debug)]
pub struct RestoreFrom {
    pub snapshot: Snapshot,
    pub state: RunState,
    pub domain: Domain,
}

impl RestoreFrom {
    pub fn value(&self, key: &str) -> Option<f64> {
        self.state.values.get(key).copied()
    }
}

/// Every particle of a snapshot as the bundle it was recorded from, and
/// whether it is a boundary particle.
pub fn particles_of(s: &Snapshot) -> Result<Vec<(ParticleBundle, bool)>, String> {
    let bundles = ParticleBundle::all_of_snapshot(s)?;
    let frozen = match s.column("frozen") {
        Some(Column::U64(f)) => f.clone(),
        _ => vec![0; bundles.len()],
    };
    Ok(bundles
        .into_iter()
        .zip(frozen)
        .map(|(b, f)| (b, f != 0))
        .collect())
}

/// Spawns the recorded particles in id order (the order of the original spawn,
/// so the ECS tables and every summation order come out the same).
pub fn restore_particles(
    mut commands: Commands,
    from: Res<RestoreFrom>,
    mut domain: ResMut<Domain>,
) {
    *domain = from.domain.clone();
    let Ok(particles) = particles_of(&from.snapshot) else {
        commands.insert_resource(crate::run_error::SetupError(
            "the recording's snapshot is incomplete".into(),
        ));
        return;
    };
    for (bundle, frozen) in particles {
        if frozen {
            commands.spawn((bundle, Frozen));
        } else {
            commands.spawn(bundle);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_state_before_the_first_step_survives_json() {
        // dt_min is ∞ until a step is taken; JSON has no ∞ and writes null.
        let state = RunState {
            dt_first: 1e-3,
            dt_min: f64::INFINITY,
            next_out: 1,
            ..Default::default()
        };
        let back: RunState = serde_json::from_value(serde_json::to_value(&state).unwrap()).unwrap();
        assert_eq!(back, state);
    }
}
