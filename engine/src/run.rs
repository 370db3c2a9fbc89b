//! The run loop: set up, evaluate the initial rates, step to `TEnd`, write the
//! recording, `Energy.dat`, `effective_param.toml` and `summary.json`.

use crate::components::{Frozen, ParticleId};
use crate::diagnostics::{EnergyReport, SummaryExtras};
use crate::domain::Domain;
use crate::hash::state_hash;
use crate::params::Params;
use crate::plugin::{CorePlugin, RunMetadata};
use crate::recording::collect_snapshot;
use crate::relaxation::relax_positions;
use crate::restart::{RestartValues, RestoreFrom, RunState};
pub use crate::run_error::{RunError, SetupError, StepFailure};
use crate::run_files::{Claim, RunFiles};
use crate::run_guards::Guards;
use crate::schedule::{Finalize, Measure, Setup, Step};
use crate::time::{LandingTimes, SimClock, TimestepLimit, WorkCounters};
use bevy_app::{App, Plugins};
use bevy_ecs::prelude::*;
use glam::DVec3;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

/// Progress reporting, implemented by the front end (a progress bar).
pub trait Progress {
    fn begin(&mut self, _t_end: f64) {}
    fn advance(&mut self, _step: u64, _t: f64, _dt: f64) {}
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

    pub fn world(&self) -> &World {
        self.app.world()
    }

    pub fn world_mut(&mut self) -> &mut World {
        self.app.world_mut()
    }

    /// Runs the problem's setup and the first rate evaluation (a step with
    /// dt = 0), or restores a recorded state.
    pub fn initialise(&mut self) -> Result<(), RunError> {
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
            world.resource_mut::<WorkCounters>().particle_updates = from.state.particle_updates;
            world.run_schedule(Measure);
            self.state = from.state;
        } else {
            world.resource_mut::<SimClock>().dt = 0.0;
            world.run_schedule(Step);
            let relax = world.resource::<Params>().usize("Mode", "RelaxationSteps");
            if relax > 0 {
                relax_positions(world, relax);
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

    /// Fluid particles (boundary particles not counted).
    pub fn n_particles(&mut self) -> usize {
        let world = self.app.world_mut();
        world
            .query_filtered::<&ParticleId, Without<Frozen>>()
            .iter(world)
            .count()
    }

    /// Frozen boundary particles.
    pub fn n_boundary(&mut self) -> usize {
        let world = self.app.world_mut();
        world
            .query_filtered::<&ParticleId, With<Frozen>>()
            .iter(world)
            .count()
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

    /// Runs to `Time.TEnd`, writing outputs if `output` is `Files`.
    pub fn run(
        &mut self,
        output: Output,
        progress: &mut dyn Progress,
    ) -> Result<RunSummary, RunError> {
        let wall0 = Instant::now();
        let cpu0 = cpu_seconds();
        let params = self.world().resource::<Params>().clone();
        // The folder is locked and checked before the (possibly long) set-up.
        let claim = match output {
            Output::Files { overwrite } => Some(Claim::take(&params, overwrite)?),
            Output::None => None,
        };
        let t_end = params.f64("Time", "TEnd");
        let mut guards = Guards::new(&params);
        let n_out = params.usize("IO", "OutputFileNumber");
        let every_steps = params.usize("IO", "dNstepOutput");
        let t_out = |k: usize| t_end * k as f64 / n_out as f64;
        // Known before the first rate evaluation, for integrators that plan ahead.
        let landings = if every_steps > 1 {
            vec![t_end]
        } else {
            (1..=n_out).map(t_out).collect()
        };
        self.world_mut().insert_resource(LandingTimes(landings));
        self.initialise()?;
        if !self.world().resource::<EnergyReport>().is_finite() {
            let culprit = self
                .first_unusable()
                .map(|(id, field)| {
                    format!(": particle id {id} has a non-finite or non-positive {field}")
                })
                .unwrap_or_default();
            return Err(RunError::Setup(format!(
                "the initial state is not finite{culprit}"
            )));
        }
        let n = self.n_particles();
        let n_boundary = self.n_boundary();
        let resumed = self.world().contains_resource::<RestoreFrom>();
        if resumed {
            // The recorded output index counts the recorded TEnd and
            // OutputFileNumber; a resume may change them: the next output is
            // the first one after t (with them unchanged, the recorded one).
            let t = self.world().resource::<SimClock>().t;
            self.state.next_out = (1..=n_out).find(|&k| t_out(k) > t).unwrap_or(n_out);
        }

        let mut files = match claim {
            Some(c) => {
                let report0 = self.world().resource::<EnergyReport>().clone();
                Some(c.open(&run_info(self, &params), &params, &report0)?)
            }
            None => None,
        };
        if let Some(f) = files.as_mut() {
            record(f, self)?;
            if !resumed {
                snapshot(f, self)?;
            }
        }

        progress.begin(t_end);
        let mut interrupted = false;
        let mut wall_limited = false;
        loop {
            let (t, step) = {
                let c = self.world().resource::<SimClock>();
                (c.t, c.step)
            };
            if t >= t_end * (1.0 - 1e-12) {
                break;
            }
            if STOP.swap(false, Ordering::SeqCst) {
                interrupted = true;
                if let Some(f) = files.as_mut() {
                    snapshot(f, self)?;
                }
                break;
            }
            if guards.wall_limit_reached(wall0) {
                wall_limited = true;
                if let Some(f) = files.as_mut() {
                    snapshot(f, self)?;
                }
                break;
            }
            let limit = *self.world().resource::<TimestepLimit>();
            let mut dt = limit.get();
            if !(dt.is_finite() && dt > 0.0) || dt < 1e-12 * self.state.dt_first {
                let msg = format!(
                    "time step collapsed at step {step}, t = {t:.6e}: dt = {dt:.3e} (limited by {}); \
                     outputs so far are kept — try Hydro.FacSrcTermDivB = 1 or a smaller Hydro.CFL",
                    limit.limited_by
                );
                return Err(self.abort(files, msg, true));
            }
            if let Some(why) = guards.stalled(dt, t, t_end) {
                let msg = format!("step {step}, t = {t:.6e}: {why}; outputs so far are kept");
                return Err(self.abort(files, msg, true));
            }
            // Land exactly on output times and on TEnd.
            let target = if every_steps > 1 {
                t_end
            } else {
                t_out(self.state.next_out).min(t_end)
            };
            // The smallest step the physics asked for (not the landing steps).
            self.state.dt_min = self.state.dt_min.min(dt);
            let mut landed = false;
            let remaining = target - t;
            // Within round-off of t itself (≈ 1e-16 t per step, summed) a step
            // lands: a relative test on `remaining` alone missed targets just
            // ahead after short steps (individual steps then had to take a
            // sliver of 1e-16).
            if dt >= remaining - 1e-12 * target.abs().max(remaining) {
                dt = remaining;
                landed = true;
            } else if 2.0 * dt > remaining && !limit.exact {
                // Two equal steps to the target rather than one step and a sliver.
                dt = 0.5 * remaining;
            }
            self.step(dt);
            if landed {
                self.world_mut().resource_mut::<SimClock>().t = target;
            }
            let clock = *self.world().resource::<SimClock>();
            if let Some(StepFailure(why)) = self.world_mut().remove_resource::<StepFailure>() {
                let msg = format!(
                    "stopped at step {}, t = {:.6e}: {why}; outputs so far are kept",
                    clock.step, clock.t
                );
                return Err(self.abort(files, msg, false));
            }
            let report = self.world().resource::<EnergyReport>().clone();
            if !report.is_finite() {
                let culprit = self
                    .first_unusable()
                    .map(|(id, field)| format!(" (particle id {id}, {field})"))
                    .unwrap_or_default();
                let msg = format!(
                    "state became non-finite at step {}, t = {:.6e}{culprit}; the last finite snapshot and the outputs before it are kept",
                    clock.step, clock.t
                );
                return Err(self.abort(files, msg, false));
            }
            self.state.n_negative += report.n_negative;
            let total = self.state.n_negative;
            match guards.negative(self.world_mut(), report.n_negative, total) {
                Err(why) => {
                    let msg = format!(
                        "stopped at step {}, t = {:.6e}: {why}; the state and the outputs before it are kept",
                        clock.step, clock.t
                    );
                    return Err(self.abort(files, msg, true));
                }
                Ok(Some(warning)) => progress.warn(&format!(
                    "step {}, t = {:.6e}: {warning}",
                    clock.step, clock.t
                )),
                Ok(None) => {}
            }
            let scale = if self.state.e_scale0 > 0.0 {
                self.state.e_scale0
            } else {
                self.state.e_tot0.abs()
            };
            if let Some(why) = guards.energy_runaway(&report, self.state.e_tot0, scale) {
                let msg = format!(
                    "stopped at step {}, t = {:.6e}: {why}; the state and the outputs before it are kept",
                    clock.step, clock.t
                );
                return Err(self.abort(files, msg, true));
            }
            if landed && every_steps <= 1 {
                self.state.next_out += 1;
            }
            progress.advance(clock.step, clock.t, dt);
            if let Some(f) = files.as_mut() {
                record(f, self)?;
                let due = if every_steps > 1 {
                    clock.step.is_multiple_of(every_steps as u64)
                        || clock.t >= t_end * (1.0 - 1e-12)
                } else {
                    landed
                };
                if due {
                    snapshot(f, self)?;
                }
            }
        }
        progress.end();

        self.world_mut().run_schedule(Finalize);
        let state = self.run_state();
        let world = self.app.world_mut();
        let report = world.resource::<EnergyReport>().clone();
        let clock = *world.resource::<SimClock>();
        let domain = world.resource::<Domain>().clone();
        let extras = world.resource::<SummaryExtras>().clone();
        let hash = state_hash(world);
        let e0 = state.e_tot0;
        let mut json = serde_json::Map::new();
        let mut put = |k: &str, v: serde_json::Value| {
            json.insert(k.to_string(), v);
        };
        put("problem", self.problem.clone().into());
        put("run_name", params.str("IO", "RunName").into());
        put("dim", domain.dim.into());
        put("n_particles", n.into());
        put("n_boundary", n_boundary.into());
        put("steps", clock.step.into());
        put("t_end", clock.t.into());
        put("wall_seconds", wall0.elapsed().as_secs_f64().into());
        put("cpu_seconds", (cpu_seconds() - cpu0).into());
        put("particle_updates", state.particle_updates.into());
        put(
            "step_set_seconds",
            world
                .resource::<crate::step_timing::StepTimings>()
                .to_json(),
        );
        // From the last in-step row: between the block ends of individual
        // time steps E_tot is approximate (EnergyReport::in_step).
        let (t_checked, e_checked) = self.in_step_energy;
        put(
            "energy_rel_error",
            ((e_checked - e0).abs() / e0.abs()).into(),
        );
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
        put("interrupted", interrupted.into());
        if wall_limited {
            put("wall_limit_reached", true.into());
        }
        if resumed {
            put("resumed", true.into());
        }
        for (k, v) in extras.0 {
            json.insert(k, v);
        }
        let out_dir = files.as_ref().map(|f| f.dir().to_path_buf());
        let summary = RunSummary {
            json,
            out_dir,
            interrupted,
            wall_limited,
        };
        if let Some(f) = files {
            f.finish(Some(&summary.json))?;
        }
        Ok(summary)
    }

    /// Closes the outputs of a failed run and returns its error.
    /// `write_state`: the state is sound and helps to see what broke (a
    /// collapsed step); a non-finite or failed one is never written.
    fn abort(&mut self, files: Option<RunFiles>, msg: String, write_state: bool) -> RunError {
        if let Some(mut f) = files {
            if write_state && self.world().resource::<EnergyReport>().is_finite() {
                let _ = snapshot(&mut f, self);
            }
            if let Err(e) = f.finish(None) {
                return e;
            }
        }
        RunError::Unstable(msg)
    }
}

/// The recording's `/run/info`: the problem, the box and the parameters.
fn run_info(sim: &Simulation, params: &Params) -> serde_json::Value {
    let world = sim.world();
    let domain = world.resource::<Domain>();
    let mut info = serde_json::json!({
        "problem": sim.problem,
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
fn record(files: &mut RunFiles, sim: &Simulation) -> Result<(), RunError> {
    let world = sim.world();
    let clock = world.resource::<SimClock>();
    let r = world.resource::<EnergyReport>();
    files.energy_row(clock.t, clock.dt, r)?;
    let mut row = serde_json::json!({
        "t": clock.t, "step": clock.step, "dt": clock.dt,
        "E_kin": r.e_kin, "E_th": r.e_th, "E_mag": r.e_mag, "E_tot": r.e_tot(),
        "E_kin_y": r.e_kin_y, "E_mag_y": r.e_mag_y, "divB_mean": r.divb_mean, "divB_max": r.divb_max,
    });
    for (k, v) in r.extra.iter().chain(&r.diagnostics) {
        row[*k] = (*v).into();
    }
    files.diagnostics(clock.t, &row)
}

/// Writes the current state, with the run loop's, as a snapshot.
fn snapshot(files: &mut RunFiles, sim: &mut Simulation) -> Result<(), RunError> {
    let state = serde_json::to_value(sim.run_state()).expect("run state serialises");
    let mut snap = collect_snapshot(sim.world_mut());
    snap.restart = state;
    files.snapshot(&snap)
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
