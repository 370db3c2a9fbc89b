//! [`Simulation::run`]: set up, step to `TEnd` landing on every output time,
//! check each step, write the outputs, and summarise.

use super::cadence::{Cadence, step_towards};
use super::log::{ProgressLines, Say, Status, end_record, say, start_record, stop_record};
use super::outputs::{record, run_info, snapshot};
use super::summary::{RunFacts, RunSummary, Stopped, summary_json};
use super::{Output, Progress, STOP, Simulation, cpu_seconds};
use crate::diagnostics::EnergyReport;
use crate::params::Params;
use crate::restart::RestoreFrom;
use crate::run_error::{RunError, StepFailure};
use crate::run_files::{Claim, RunFiles};
use crate::run_guards::Guards;
use crate::schedule::Finalize;
use crate::time::{LandingTimes, SimClock, TimestepLimit};
use std::sync::atomic::Ordering;
use std::time::Instant;

/// Why the stepping ended early: a failed write (returned as it is), or the
/// physics, with the message and whether the state is sound enough to write.
enum Halt {
    Write(RunError),
    Stop(String, bool),
}

impl From<RunError> for Halt {
    fn from(e: RunError) -> Halt {
        Halt::Write(e)
    }
}

impl Simulation {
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
        // On several ranks rank 0 writes what all send it.
        let writer = self.ranks().is_none_or(|r| r.rank() == 0);
        let claim = match output {
            Output::Files { overwrite } if writer => Some(Claim::take(&params, overwrite)?),
            _ => None,
        };
        let cadence = Cadence::of(&params);
        let mut guards = Guards::new(&params);
        self.world_mut()
            .insert_resource(LandingTimes(cadence.landings()));
        self.initialise_with(progress)?;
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
        let (n_particles, n_boundary) = self.particle_counts();
        let resumed = self.world().contains_resource::<RestoreFrom>();
        if resumed {
            let t = self.world().resource::<SimClock>().t;
            self.state.next_out = cadence.next_after(t);
        }
        let mut files = match claim {
            Some(c) => {
                let report0 = self.world().resource::<EnergyReport>().clone();
                Some(c.open(&run_info(self, &params), &params, &report0)?)
            }
            None => None,
        };
        let t_start = self.world().resource::<SimClock>().t;
        if let Some(f) = files.as_mut() {
            let counts = (n_particles, n_boundary);
            f.log(&start_record(
                self.problem(),
                counts,
                (t_start, cadence.t_end()),
                resumed,
            ))?;
            record(f, self)?;
        }
        if !resumed {
            snapshot(&mut files, self)?;
        }

        progress.begin(cadence.t_end());
        let mut lines = ProgressLines::new(
            params.f64("IO", "LogInterval"),
            wall0,
            t_start,
            cadence.t_end(),
        );
        let stepped = self.step_to_end(&cadence, &mut guards, &mut files, &mut lines, progress);
        let stopped = match stepped {
            Ok(stopped) => stopped,
            Err(Halt::Write(e)) => return Err(e),
            Err(Halt::Stop(msg, write_state)) => return Err(self.abort(files, msg, write_state)),
        };
        progress.end();
        let ranks_entry = self.ranks_entry();

        // The problems' final figures and the summary see every particle:
        // on several ranks they all move to rank 0 for it.
        if let Some(r) = self.ranks() {
            crate::decomposition::collective::gather_particles_on_first(&r, self.world_mut())
                .map_err(RunError::Setup)?;
            let mut work = self.world_mut().resource_mut::<crate::time::WorkCounters>();
            work.particle_updates = r.total(work.particle_updates);
        }
        if writer {
            self.world_mut().run_schedule(Finalize);
        }
        let facts = RunFacts {
            n_particles,
            n_boundary,
            wall_seconds: wall0.elapsed().as_secs_f64(),
            cpu_seconds: self.all_ranks_cpu(cpu_seconds() - cpu0),
            stopped,
            resumed,
            ranks: ranks_entry,
        };
        let json = summary_json(self, &params, &facts);
        let summary = RunSummary {
            json,
            out_dir: files.as_ref().map(|f| f.dir().to_path_buf()),
            interrupted: stopped.interrupted,
            wall_limited: stopped.wall_limited,
        };
        if let Some(mut f) = files {
            let clock = *self.world().resource::<SimClock>();
            f.log(&end_record(
                &facts,
                (clock.step, clock.t),
                self.energy_error(),
            ))?;
            f.finish(Some(&summary.json))?;
        }
        Ok(summary)
    }

    /// Steps until TEnd, an interrupt or the wall limit. An error is the
    /// message to stop with and whether the state is sound enough to write.
    fn step_to_end(
        &mut self,
        cadence: &Cadence,
        guards: &mut Guards,
        files: &mut Option<RunFiles>,
        lines: &mut ProgressLines,
        progress: &mut dyn Progress,
    ) -> Result<Stopped, Halt> {
        loop {
            let (t, step) = {
                let c = self.world().resource::<SimClock>();
                (c.t, c.step)
            };
            if cadence.finished(t) {
                return Ok(Stopped::default());
            }
            // Every rank stops where any is asked to.
            let interrupted = self.on_any_rank(STOP.swap(false, Ordering::SeqCst));
            let wall_limited =
                !interrupted && self.on_any_rank(guards.wall_limit_reached(lines.began()));
            if interrupted || wall_limited {
                snapshot(files, self)?;
                return Ok(Stopped {
                    interrupted,
                    wall_limited,
                });
            }
            let limit = *self.world().resource::<TimestepLimit>();
            let dt = limit.get();
            if !(dt.is_finite() && dt > 0.0) || dt < 1e-12 * self.state.dt_first {
                return Err(Halt::Stop(
                    format!(
                        "time step collapsed at step {step}, t = {t:.6e}: dt = {dt:.3e} (limited by {}); \
                         outputs so far are kept — try Hydro.FacSrcTermDivB = 1 or a smaller Hydro.CFL",
                        limit.limited_by
                    ),
                    true,
                ));
            }
            if let Some(why) = guards.stalled(dt, t, cadence.t_end()) {
                return Err(Halt::Stop(
                    format!("step {step}, t = {t:.6e}: {why}; outputs so far are kept"),
                    true,
                ));
            }
            // The smallest step the physics asked for (not the landing steps).
            self.state.dt_min = self.state.dt_min.min(dt);
            let target = cadence.target(self.state.next_out);
            let (dt, landed) = step_towards(dt, t, target, limit.exact);
            self.step(dt);
            if landed {
                self.world_mut().resource_mut::<SimClock>().t = target;
            }
            self.check_step(guards, files, progress)?;
            let clock = *self.world().resource::<SimClock>();
            if landed && cadence.counts_landings() {
                self.state.next_out += 1;
            }
            progress.advance(clock.step, clock.t, dt);
            let status = Status {
                step: clock.step,
                t: clock.t,
                dt,
                energy_error: self.energy_error(),
            };
            if let Some(line) = lines.due(&status) {
                say(files, progress, Say::Progress(&line))?;
            }
            if let Some(f) = files.as_mut() {
                record(f, self)?;
            }
            if cadence.snapshot_due(clock.step, clock.t, landed) {
                snapshot(files, self)?;
            }
        }
    }

    /// What stops a run after a step: a physics failure, a non-finite state,
    /// negative pressures (unless only warned of), an energy runaway.
    fn check_step(
        &mut self,
        guards: &mut Guards,
        files: &mut Option<RunFiles>,
        progress: &mut dyn Progress,
    ) -> Result<(), Halt> {
        let clock = *self.world().resource::<SimClock>();
        let at = format!("step {}, t = {:.6e}", clock.step, clock.t);
        let failure = self.world_mut().remove_resource::<StepFailure>();
        if self.on_any_rank(failure.is_some()) {
            let why = failure.map_or(
                "a step failed on another rank (see its message)".into(),
                |f| f.0,
            );
            return Err(Halt::Stop(
                format!("stopped at {at}: {why}; outputs so far are kept"),
                false,
            ));
        }
        let report = self.world().resource::<EnergyReport>().clone();
        if !report.is_finite() {
            let culprit = self
                .first_unusable()
                .map(|(id, field)| format!(" (particle id {id}, {field})"))
                .unwrap_or_default();
            return Err(Halt::Stop(
                format!(
                    "state became non-finite at {at}{culprit}; the last finite snapshot and the outputs before it are kept"
                ),
                false,
            ));
        }
        let kept = "the state and the outputs before it are kept";
        self.state.n_negative += report.n_negative;
        let total = self.state.n_negative;
        match guards.negative(self.world_mut(), report.n_negative, total) {
            Err(why) => return Err(Halt::Stop(format!("stopped at {at}: {why}; {kept}"), true)),
            Ok(Some(warning)) => say(files, progress, Say::Warning(&format!("{at}: {warning}")))?,
            Ok(None) => {}
        }
        let scale = if self.state.e_scale0 > 0.0 {
            self.state.e_scale0
        } else {
            self.state.e_tot0.abs()
        };
        if let Some(why) = guards.energy_runaway(&report, self.state.e_tot0, scale) {
            return Err(Halt::Stop(format!("stopped at {at}: {why}; {kept}"), true));
        }
        Ok(())
    }

    /// Closes the outputs of a failed run and returns its error.
    /// `write_state`: the state is sound and helps to see what broke (a
    /// collapsed step); a non-finite or failed one is never written.
    fn abort(&mut self, mut files: Option<RunFiles>, msg: String, write_state: bool) -> RunError {
        if let Some(f) = files.as_mut() {
            let _ = f.log(&stop_record(&msg));
        }
        // The report is global: every rank decides alike.
        if write_state && self.world().resource::<EnergyReport>().is_finite() {
            let _ = snapshot(&mut files, self);
        }
        if let Some(f) = files
            && let Err(e) = f.finish(None)
        {
            return e;
        }
        RunError::Unstable(msg)
    }
}
