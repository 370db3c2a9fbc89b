//! What a run says while it goes: one progress line every `IO.LogInterval`
//! seconds of wall time, handed to the front end (a batch job's stderr) and
//! written with start, warning and end records to `OutDir/RunName.log` (as
//! Phantom's `.log` and SWIFT's per-step lines), so a run can be watched and
//! later read back without a terminal.

use super::Progress;
use super::summary::RunFacts;
use crate::run_error::RunError;
use crate::run_files::RunFiles;
use std::time::{Duration, Instant, SystemTime};

/// The run's state for its progress line.
pub(super) struct Status {
    pub step: u64,
    pub t: f64,
    pub dt: f64,
    /// |E − E₀|/|E₀| at the last in-step measurement.
    pub energy_error: f64,
}

/// The cadence and format of the progress lines.
pub(super) struct ProgressLines {
    every: Duration,
    began: Instant,
    /// When stepping began: the ETA leaves out the set-up (a glass, a
    /// relaxation) that came before it.
    stepping: Instant,
    last: Instant,
    /// The run's span in t, from its first time (a resumed run's frame).
    t_start: f64,
    t_end: f64,
}

impl ProgressLines {
    pub fn new(every_seconds: f64, began: Instant, t_start: f64, t_end: f64) -> Self {
        ProgressLines {
            every: Duration::from_secs_f64(every_seconds),
            began,
            stepping: Instant::now(),
            last: Instant::now(),
            t_start,
            t_end,
        }
    }

    /// When the run began (wall clock).
    pub fn began(&self) -> Instant {
        self.began
    }

    /// The line to write now, if one is due.
    pub fn due(&mut self, s: &Status) -> Option<String> {
        if self.last.elapsed() < self.every {
            return None;
        }
        self.last = Instant::now();
        let done = (s.t - self.t_start) / (self.t_end - self.t_start);
        let wall = self.began.elapsed().as_secs_f64();
        let eta = if done > 0.0 {
            let stepped = self.stepping.elapsed().as_secs_f64();
            format!("{:.1} s", stepped * (1.0 / done - 1.0))
        } else {
            "unknown".to_string()
        };
        Some(format!(
            "step {}, t = {:.6e} ({:.1}% of TEnd), dt = {:.3e}, energy error {:.2e}, {wall:.1} s so far, ETA {eta}",
            s.step,
            s.t,
            100.0 * s.t / self.t_end,
            s.dt,
            s.energy_error
        ))
    }
}

/// The time of day as RFC 3339 (UTC), for the log's records.
fn now() -> String {
    humantime::format_rfc3339_seconds(SystemTime::now()).to_string()
}

/// The log's first line: what runs, on what, over which span of t.
pub(super) fn start_record(
    problem: &str,
    (n_particles, n_boundary): (usize, usize),
    (t_start, t_end): (f64, f64),
    resumed: bool,
) -> String {
    format!(
        "start {}: engine {}, problem {problem}, {n_particles} particles ({n_boundary} boundary), \
         {} threads, from t = {t_start} to TEnd = {t_end}{}",
        now(),
        env!("CARGO_PKG_VERSION"),
        rayon::current_num_threads(),
        if resumed { " (resumed)" } else { "" }
    )
}

/// The log's last line of a run that ended without a failure.
pub(super) fn end_record(facts: &RunFacts, (step, t): (u64, f64), energy_error: f64) -> String {
    let how = if facts.stopped.interrupted {
        "interrupted (resumable from its last snapshot)"
    } else if facts.stopped.wall_limited {
        "stopped at Time.WallLimit (resumable from its last snapshot)"
    } else {
        "reached TEnd"
    };
    format!(
        "end {}: {how} at step {step}, t = {t:.6e}; {:.1} s wall, {:.1} s CPU, energy error {energy_error:.2e}",
        now(),
        facts.wall_seconds,
        facts.cpu_seconds,
    )
}

/// The log's last line of a run that a failure stopped.
pub(super) fn stop_record(why: &str) -> String {
    format!("stopped {}: {why}", now())
}

/// What the run tells its user while it goes.
pub(super) enum Say<'a> {
    Progress(&'a str),
    Warning(&'a str),
}

/// Hands `what` to the front end and writes it to the run's log.
pub(super) fn say(
    files: &mut Option<RunFiles>,
    progress: &mut dyn Progress,
    what: Say,
) -> Result<(), RunError> {
    let (text, tag) = match what {
        Say::Progress(text) => {
            progress.line(text);
            (text, "progress")
        }
        Say::Warning(text) => {
            progress.warn(text);
            (text, "warning")
        }
    };
    match files.as_mut() {
        Some(f) => f.log(&format!("{tag}: {text}")),
        None => Ok(()),
    }
}
