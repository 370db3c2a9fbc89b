//! What a run writes besides the run loop's own state: the recording's
//! `/run/info`, each step's `Energy.dat` row and `/diagnostics` message, and
//! snapshots.

use super::Simulation;
use crate::decomposition::collective::gather_snapshot;
use crate::diagnostics::EnergyReport;
use crate::domain::Domain;
use crate::params::Params;
use crate::plugin::RunMetadata;
use crate::recording::collect_snapshot;
use crate::run_error::RunError;
use crate::run_files::RunFiles;
use crate::time::SimClock;

/// The recording's `/run/info`: the problem, the box and the parameters.
pub(super) fn run_info(sim: &Simulation, params: &Params) -> serde_json::Value {
    let world = sim.world();
    let domain = world.resource::<Domain>();
    let mut info = serde_json::json!({
        "problem": sim.problem(),
        "engine_version": env!("CARGO_PKG_VERSION"),
        "dim": domain.dim,
        "box_lo": domain.lo.to_array(),
        "box_hi": domain.hi.to_array(),
        "periodic": domain.periodic,
        "params": params.to_json(),
        "param_toml": params.to_toml(),
    });
    for (k, v) in &world.resource::<RunMetadata>().0 {
        info[k] = v.clone();
    }
    info
}

/// Writes the step's `Energy.dat` row and `/diagnostics` message.
pub(super) fn record(files: &mut RunFiles, sim: &Simulation) -> Result<(), RunError> {
    let world = sim.world();
    let clock = world.resource::<SimClock>();
    let r = world.resource::<EnergyReport>();
    files.energy_row(clock.t, clock.dt, r)?;
    let mut row = serde_json::json!({"t": clock.t, "step": clock.step, "dt": clock.dt});
    for (k, v) in r.columns() {
        row[k] = v.into();
    }
    files.diagnostics(clock.t, &row)
}

/// Writes the current state, with the run loop's, as a snapshot (on several
/// ranks every rank must call it: rank 0 writes the merged particles).
pub(super) fn snapshot(files: &mut Option<RunFiles>, sim: &mut Simulation) -> Result<(), RunError> {
    let mut run_state = sim.run_state();
    if let Some(r) = sim.ranks() {
        // Each rank counts its own particles' updates.
        run_state.particle_updates = r.total(run_state.particle_updates);
    }
    let state = serde_json::to_value(run_state).expect("run state serialises");
    let snap = match sim.ranks() {
        Some(r) => gather_snapshot(&r, sim.world_mut()).map_err(RunError::Setup)?,
        None => files.is_some().then(|| collect_snapshot(sim.world_mut())),
    };
    match (files.as_mut(), snap) {
        (Some(f), Some(mut snap)) => {
            snap.restart = state;
            f.snapshot(&snap)
        }
        _ => Ok(()),
    }
}
