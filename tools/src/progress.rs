//! Progress: on a terminal a bar with step, t, dt and ETA, drawn by
//! indicatif; otherwise (a batch job's log) the run's progress lines, one
//! every `IO.LogInterval` seconds.

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use spmhd_engine::run::Progress;
use std::io::IsTerminal;

pub struct Bar {
    bar: Option<ProgressBar>,
    /// Without a terminal: the progress lines go to stderr.
    lines: bool,
    t_end: f64,
}

/// Resolution of the bar: thousandths of TEnd.
const TICKS: u64 = 1000;
/// Without a terminal, a relaxation line every this many steps (as the glass's).
const RELAX_LINE_EVERY: usize = 50;

impl Bar {
    /// A bar on stderr, or nothing under `--quiet` or without a terminal.
    pub fn new(quiet: bool) -> Bar {
        let terminal = std::io::stderr().is_terminal();
        Bar {
            bar: (!quiet && terminal)
                .then(|| ProgressBar::with_draw_target(Some(TICKS), ProgressDrawTarget::stderr())),
            lines: !quiet && !terminal,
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

    fn relaxing(&mut self, done: usize, of: usize) {
        if let Some(b) = &self.bar {
            if done == 0 {
                b.set_style(
                    ProgressStyle::with_template("{bar:30} {msg}").expect("valid template"),
                );
            }
            b.set_position((done * TICKS as usize / of.max(1)) as u64);
            b.set_message(format!(
                "relaxing the initial positions: step {done} of {of}"
            ));
        } else if self.lines && done.is_multiple_of(RELAX_LINE_EVERY) {
            eprintln!(
                "progress: relaxing the initial positions before t = 0: step {done} of {of} \
                 (Mode.RelaxationSteps)"
            );
        }
    }

    fn advance(&mut self, step: u64, t: f64, dt: f64) {
        if let Some(b) = &self.bar {
            b.set_position(((t / self.t_end) * TICKS as f64).round() as u64);
            b.set_message(format!("step {step} t {t:.4e} dt {dt:.3e}"));
        }
    }

    fn line(&mut self, text: &str) {
        if self.lines {
            eprintln!("progress: {text}");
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
