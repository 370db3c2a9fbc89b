//! `summary.json`: what a finished (or cleanly stopped) run reports.

use super::Simulation;
use crate::diagnostics::{EnergyReport, SummaryExtras};
use crate::domain::Domain;
use crate::hash::state_hash;
use crate::params::Params;
use crate::step_timing::StepTimings;
use crate::time::SimClock;
use glam::DVec3;
use std::path::PathBuf;

/// What `summary.json` holds.
#[derive(Clone, Debug)]
pub struct RunSummary {
    pub json: serde_json::Map<String, serde_json::Value>,
    pub out_dir: Option<PathBuf>,
    /// The run was stopped by SIGINT/SIGTERM before TEnd.
    pub interrupted: bool,
    /// The run stopped cleanly at `Time.WallLimit` before TEnd.
    pub wall_limited: bool,
}

impl RunSummary {
    pub fn f64(&self, key: &str) -> Option<f64> {
        self.json.get(key).and_then(|v| v.as_f64())
    }
}

/// Why the loop ended before TEnd without an error.
#[derive(Clone, Copy, Default)]
pub(super) struct Stopped {
    pub interrupted: bool,
    pub wall_limited: bool,
}

/// How the run went, as the run loop saw it.
pub(super) struct RunFacts {
    pub n_particles: usize,
    pub n_boundary: usize,
    pub wall_seconds: f64,
    pub cpu_seconds: f64,
    pub stopped: Stopped,
    pub resumed: bool,
    /// A distributed run's halo and traffic (`Simulation::ranks_entry`).
    pub ranks: Option<serde_json::Value>,
}

/// The summary's entries (see docs/outputs.md), the problem's own last.
pub(super) fn summary_json(
    sim: &mut Simulation,
    params: &Params,
    facts: &RunFacts,
) -> serde_json::Map<String, serde_json::Value> {
    let state = sim.run_state();
    let (t_checked, energy_error) = (sim.in_step_energy.0, sim.energy_error());
    let problem = sim.problem().to_string();
    let world = sim.world_mut();
    let report = world.resource::<EnergyReport>().clone();
    let clock = *world.resource::<SimClock>();
    let domain = world.resource::<Domain>().clone();
    let extras = world.resource::<SummaryExtras>().clone();
    let set_seconds = world.resource::<StepTimings>().to_json();
    let hash = state_hash(world);
    let mut json = serde_json::Map::new();
    let mut put = |k: &str, v: serde_json::Value| {
        json.insert(k.to_string(), v);
    };
    put("problem", problem.into());
    put("run_name", params.str("IO", "RunName").into());
    put("dim", domain.dim.into());
    put("n_particles", facts.n_particles.into());
    put("n_boundary", facts.n_boundary.into());
    put("steps", clock.step.into());
    put("t_end", clock.t.into());
    put("wall_seconds", facts.wall_seconds.into());
    put("cpu_seconds", facts.cpu_seconds.into());
    put("particle_updates", state.particle_updates.into());
    put("step_set_seconds", set_seconds);
    // From the last in-step row: between the block ends of individual
    // time steps E_tot is approximate (EnergyReport::in_step).
    put("energy_rel_error", energy_error.into());
    put("energy_error_t", t_checked.into());
    put(
        "momentum_abs_error",
        (report.momentum - DVec3::from_array(state.momentum0))
            .length()
            .into(),
    );
    put("divb_mean", report.divb_mean.into());
    put("divb_max", report.divb_max.into());
    put("dt_first", state.dt_first.into());
    put(
        "dt_min_over_dt_first",
        (state.dt_min / state.dt_first).into(),
    );
    put("n_negative", state.n_negative.into());
    put("final_state_hash", hash.into());
    put("threads", rayon::current_num_threads().into());
    if let Some(r) = &facts.ranks {
        put("ranks", r.clone());
    }
    put("interrupted", facts.stopped.interrupted.into());
    if facts.stopped.wall_limited {
        put("wall_limit_reached", true.into());
    }
    if facts.resumed {
        put("resumed", true.into());
    }
    for (k, v) in extras.0 {
        json.insert(k, v);
    }
    json
}
