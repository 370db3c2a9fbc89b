//! A run: [`Simulation`] sets up, evaluates the initial rates and steps
//! ([`initialise`](Simulation::initialise), [`step`](Simulation::step)); the
//! run loop (`run_loop.rs`) steps it to `TEnd` landing on the outputs
//! (`cadence.rs`), writing the recording, `Energy.dat` (`outputs.rs`) and
//! `summary.json` (`summary.rs`).

mod cadence;
mod log;
mod outputs;
mod run_loop;
mod summary;

pub use summary::RunSummary;

use crate::components::{Frozen, ParticleId};
use crate::decomposition::HaloParticle;
use crate::diagnostics::EnergyReport;
use crate::params::Params;
use crate::plugin::CorePlugin;
use crate::ranks::Ranks;
use crate::recording::collect_snapshot;
use crate::relaxation::relax_positions;
use crate::restart::{RestartValues, RestoreFrom, RunState};
pub use crate::run_error::{RunError, SetupError, StepFailure};
use crate::run_guards::Guards;
use crate::schedule::{Measure, Setup, Step};
use crate::time::{SimClock, TimestepLimit, WorkCounters};
use bevy_app::{App, Plugins};
use bevy_ecs::prelude::*;
use std::sync::atomic::{AtomicBool, Ordering};

/// Progress reporting, implemented by the front end (a progress bar).
pub trait Progress {
    fn begin(&mut self, _t_end: f64) {}
    /// Before each of the `of` quenched steps of `Mode.RelaxationSteps`
    /// (`done` of them finished), which come before t = 0 and the first output.
    fn relaxing(&mut self, _done: usize, _of: usize) {}
    /// After every step (a terminal's bar redraws).
    fn advance(&mut self, _step: u64, _t: f64, _dt: f64) {}
    /// Every `IO.LogInterval` s of wall time: one line on the run's state
    /// (step, t, dt, energy error, wall time, ETA), also written to `RunName.log`.
    fn line(&mut self, _text: &str) {}
    fn end(&mut self) {}
    /// Something the user must hear of while the run goes on.
    fn warn(&mut self, message: &str) {
        eprintln!("warning: {message}");
    }
}

/// No progress output.
pub struct Silent;
impl Progress for Silent {}

/// Where a run's files go; `None` runs in memory (benchmarks, tests).
#[derive(Clone, Debug)]
pub enum Output {
    /// Into `IO.OutDir`; an existing recording is replaced only if `overwrite`.
    Files {
        overwrite: bool,
    },
    None,
}

static STOP: AtomicBool = AtomicBool::new(false);

/// Asks the running run loop to stop after the current step, write its state
/// and close its files (signal handlers call this).
pub fn request_stop() {
    STOP.store(true, Ordering::SeqCst);
}

/// Whether a stop was asked for (and not yet taken by a run loop): long
/// set-up work (e.g. relaxing a glass) checks it to give up early.
pub fn stop_requested() -> bool {
    STOP.load(Ordering::SeqCst)
}

/// A configured run: the bevy `App` with the core plugin, to which the
/// physics plugins and one problem plugin are added.
pub struct Simulation {
    pub app: App,
    problem: String,
    state: RunState,
    /// (t, E_tot) of the last in-step measurement ([`EnergyReport::in_step`]),
    /// which the summary's energy error is taken from.
    in_step_energy: (f64, f64),
}

impl Simulation {
    pub fn new(problem: &str, params: Params) -> Simulation {
        let mut app = App::empty();
        app.insert_resource(params);
        app.add_plugins(CorePlugin);
        Simulation {
            app,
            problem: problem.to_string(),
            state: RunState::default(),
            in_step_energy: (0.0, f64::NAN),
        }
    }

    /// A run that continues from a recorded state instead of setting up.
    pub fn resume_from(&mut self, from: RestoreFrom) -> &mut Self {
        self.app.insert_resource(from);
        self
    }

    pub fn add_plugins<M>(&mut self, plugins: impl Plugins<M>) -> &mut Self {
        self.app.add_plugins(plugins);
        self
    }

    /// The problem's name.
    pub fn problem(&self) -> &str {
        &self.problem
    }

    pub fn world(&self) -> &World {
        self.app.world()
    }

    pub fn world_mut(&mut self) -> &mut World {
        self.app.world_mut()
    }

    /// Runs the problem's setup and the first rate evaluation (a step with
    /// dt = 0), or restores a recorded state.
    pub fn initialise(&mut self) -> Result<(), RunError> {
        self.initialise_with(&mut Silent)
    }

    /// [`Self::initialise`], telling `progress` how the relaxation goes; a
    /// stop request (SIGINT/SIGTERM) ends the relaxation and the set-up.
    pub fn initialise_with(&mut self, progress: &mut dyn Progress) -> Result<(), RunError> {
        self.app.finish();
        self.app.cleanup();
        let world = self.app.world_mut();
        world
            .try_run_schedule(Setup)
            .map_err(|e| RunError::Setup(format!("setup failed: {e}")))?;
        if let Some(err) = world.remove_resource::<SetupError>() {
            return Err(RunError::Setup(err.0));
        }
        let n = world.query::<&ParticleId>().iter(world).count();
        if n == 0 {
            return Err(RunError::Setup(format!(
                "problem {} created no particles",
                self.problem
            )));
        }
        if let Some(from) = world.get_resource::<RestoreFrom>().cloned() {
            let mut clock = world.resource_mut::<SimClock>();
            (clock.t, clock.step, clock.dt) =
                (from.snapshot.time, from.snapshot.step, from.snapshot.dt);
            world
                .resource_mut::<TimestepLimit>()
                .propose(from.state.dt_next, "the recorded state");
            // The recorded count is every rank's: rank 0 carries it on, the
            // others count their own from here (the totals add them).
            let first = world.get_resource::<Ranks>().is_none_or(|r| r.rank() == 0);
            world.resource_mut::<WorkCounters>().particle_updates = if first {
                from.state.particle_updates
            } else {
                0
            };
            world.run_schedule(Measure);
            self.state = from.state;
        } else {
            world.resource_mut::<SimClock>().dt = 0.0;
            world.run_schedule(Step);
            let relax = world.resource::<Params>().usize("Mode", "RelaxationSteps");
            if relax > 0 {
                let done = relax_positions(world, relax, &mut |done| {
                    progress.relaxing(done, relax);
                    !stop_requested()
                });
                if done < relax {
                    return Err(RunError::Setup(format!(
                        "interrupted while relaxing the initial positions (after {done} of \
                         Mode.RelaxationSteps = {relax}); nothing was recorded"
                    )));
                }
                world.run_schedule(Step);
            }
            if let Some(StepFailure(why)) = world.remove_resource::<StepFailure>() {
                return Err(RunError::Unstable(format!(
                    "the initial state cannot be evolved: {why}"
                )));
            }
            world.run_schedule(Measure);
            let report = world.resource::<EnergyReport>();
            let dt = world.resource::<TimestepLimit>().get();
            self.state = RunState {
                e_tot0: report.e_tot(),
                e_scale0: Guards::energy_scale(report),
                momentum0: report.momentum.to_array(),
                dt_first: dt,
                dt_min: f64::INFINITY,
                dt_next: dt,
                n_negative: report.n_negative,
                particle_updates: 0,
                next_out: 1,
                values: Default::default(),
            };
        }
        self.note_in_step_energy();
        Ok(())
    }

    /// |E_tot − E₀|/|E₀| at the last in-step measurement (between the block
    /// ends of individual time steps E_tot is approximate, `EnergyReport::in_step`).
    pub fn energy_error(&self) -> f64 {
        let e0 = self.state.e_tot0;
        (self.in_step_energy.1 - e0).abs() / e0.abs()
    }

    /// Keeps (t, E_tot) of the current measurement if it is in step.
    fn note_in_step_energy(&mut self) {
        let world = self.app.world();
        let report = world.resource::<EnergyReport>();
        if report.in_step {
            self.in_step_energy = (world.resource::<SimClock>().t, report.e_tot());
        }
    }

    /// Advances by one step of length `dt` and measures the new state.
    pub fn step(&mut self, dt: f64) {
        let world = self.app.world_mut();
        world.resource_mut::<SimClock>().dt = dt;
        world.run_schedule(Step);
        let mut clock = world.resource_mut::<SimClock>();
        clock.t += dt;
        clock.step += 1;
        world.run_schedule(Measure);
        self.note_in_step_energy();
    }

    /// Fluid particles and frozen boundary particles (of every rank).
    pub fn particle_counts(&mut self) -> (usize, usize) {
        let ranks = self.ranks();
        let world = self.app.world_mut();
        let mut q =
            world.query_filtered::<Has<Frozen>, (With<ParticleId>, Without<HaloParticle>)>();
        let boundary = q.iter(world).filter(|&frozen| frozen).count();
        let all = q.iter(world).count();
        match ranks {
            Some(r) => {
                let (all, boundary) = (r.total(all as u64), r.total(boundary as u64));
                ((all - boundary) as usize, boundary as usize)
            }
            None => (all - boundary, boundary),
        }
    }

    /// The run's ranks, when it has several.
    pub fn ranks(&self) -> Option<Ranks> {
        self.world()
            .get_resource::<Ranks>()
            .filter(|r| r.size() > 1)
            .cloned()
    }

    /// The CPU seconds of every rank together (`local`: this one's).
    /// The summary's `ranks` entry of a distributed run (None on one rank):
    /// the halo fraction and the collective calls' traffic of the steps and
    /// outputs so far, over all ranks. Every rank must call it.
    fn ranks_entry(&self) -> Option<serde_json::Value> {
        let r = self.ranks()?;
        // Before the reductions below add their own.
        let t = r.traffic();
        let halo = self
            .world()
            .get_resource::<crate::decomposition::step::HaloStats>()
            .copied()
            .unwrap_or_default();
        let (own_rows, halo_rows) = (r.total(halo.own), r.total(halo.halo));
        // Every rank's seconds per set, and of them those in collective
        // calls: where the ranks wait for each other, and for which.
        let timings = self.world().resource::<crate::step_timing::StepTimings>();
        let by_rank = |v: &[f64]| -> Vec<serde_json::Value> {
            r.gather(v)
                .chunks_exact(v.len())
                .map(crate::step_timing::StepTimings::named)
                .collect()
        };
        let (sets, waits) = (by_rank(&timings.seconds), by_rank(&timings.collective));
        Some(serde_json::json!({
            "size": r.size(),
            "exchanges": halo.exchanges,
            "cuts": halo.cuts,
            "halo_fraction": halo_rows as f64 / own_rows.max(1) as f64,
            "collective_calls": t.calls,
            "bytes_sent": r.total(t.bytes_sent),
            "collective_seconds_rank0": r.gather(&[t.seconds])[0],
            "collective_seconds_max": r.max(t.seconds),
            "step_set_seconds_by_rank": sets,
            "step_set_collective_seconds_by_rank": waits,
        }))
    }

    fn all_ranks_cpu(&self, local: f64) -> f64 {
        match self.ranks() {
            Some(r) => r.exact_sums(&[[local].into_iter().collect()])[0],
            None => local,
        }
    }

    /// Whether `local` holds on any rank (itself on one rank).
    fn on_any_rank(&self, local: bool) -> bool {
        match self.ranks() {
            Some(r) => !r.all(!local),
            None => local,
        }
    }

    /// The first particle (in id order) with a non-finite value or h, m ≤ 0:
    /// (id, field), the same test every reader applies to a recorded frame.
    fn first_unusable(&mut self) -> Option<(u64, String)> {
        collect_snapshot(self.world_mut()).first_unusable()
    }

    /// The run loop's state now (stored with every snapshot).
    fn run_state(&self) -> RunState {
        let world = self.world();
        RunState {
            dt_next: world.resource::<TimestepLimit>().get(),
            particle_updates: world.resource::<WorkCounters>().particle_updates,
            values: world.resource::<RestartValues>().0.clone(),
            ..self.state.clone()
        }
    }
}

/// User + system CPU time of the whole process (all threads).
pub fn cpu_seconds() -> f64 {
    // SAFETY: getrusage only writes into the struct we pass.
    unsafe {
        let mut u: libc::rusage = std::mem::zeroed();
        if libc::getrusage(libc::RUSAGE_SELF, &mut u) != 0 {
            return 0.0;
        }
        let tv = |t: libc::timeval| t.tv_sec as f64 + t.tv_usec as f64 * 1e-6;
        tv(u.ru_utime) + tv(u.ru_stime)
    }
}
