//! Progress: on a terminal a bar with step, t, dt and ETA, drawn by
//! indicatif; otherwise (a batch job's log) a line every half minute.

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use spmhd_engine::run::Progress;
use std::io::IsTerminal;
use std::time::{Duration, Instant};

pub struct Bar {
    bar: Option<ProgressBar>,
    /// Without a terminal: when the run began and when the last line went out.
    lines: Option<(Instant, Instant)>,
    t_end: f64,
}

/// How often a progress line goes to a stderr that is not a terminal.
const LINE_EVERY: Duration = Duration::from_secs(30);

/// Resolution of the bar: thousandths of TEnd.
const TICKS: u64 = 1000;

impl Bar {
    /// A bar on stderr, or nothing under `--quiet` or without a terminal.
    pub fn new(quiet: bool) -> Bar {
        let terminal = std::io::stderr().is_terminal();
        let now = Instant::now();
        Bar {
            bar: (!quiet && terminal)
                .then(|| ProgressBar::with_draw_target(Some(TICKS), ProgressDrawTarget::stderr())),
            lines: (!quiet && !terminal).then_some((now, now)),
            t_end: 1.0,
        }
    }
}

impl Progress for Bar {
    fn begin(&mut self, t_end: f64) {
        self.t_end = t_end;
        if let Some(b) = &self.bar {
            b.set_style(
                ProgressStyle::with_template("{bar:30} {percent:>3}% {msg} ETA {eta}")
                    .expect("valid template"),
            );
        }
    }

    fn advance(&mut self, step: u64, t: f64, dt: f64) {
        if let Some((began, last)) = &mut self.lines
            && last.elapsed() >= LINE_EVERY
        {
            *last = Instant::now();
            let done = t / self.t_end;
            let wall = began.elapsed().as_secs_f64();
            let eta = if done > 0.0 {
                wall * (1.0 / done - 1.0)
            } else {
                f64::NAN
            };
            eprintln!(
                "progress: step {step}, t = {t:.6e} ({:.1}% of TEnd), dt = {dt:.3e}, {wall:.0} s so far, ETA {eta:.0} s",
                100.0 * done
            );
        }
        if let Some(b) = &self.bar {
            b.set_position(((t / self.t_end) * TICKS as f64).round() as u64);
            b.set_message(format!("step {step} t {t:.4e} dt {dt:.3e}"));
        }
    }

    fn warn(&mut self, message: &str) {
        match &self.bar {
            Some(b) => b.suspend(|| eprintln!("warning: {message}")),
            None => eprintln!("warning: {message}"),
        }
    }

    fn end(&mut self) {
        if let Some(b) = &self.bar {
            b.finish_and_clear();
        }
    }
}
