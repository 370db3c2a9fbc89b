//! The front end: command-line parsing, progress display and the subcommands;
//! and the engine as a library ([`Engine`]): an application of your own with
//! extra problems and physics plugins and the same command line.

pub mod app;
pub mod cli;
pub mod commands;
pub mod gridding;
pub mod plot;
pub mod progress;
pub mod ranks;
pub mod recording;

pub use app::Engine;

/// A failure of a command: the message (one line) and the exit status.
#[derive(Debug)]
pub struct Failure {
    pub message: String,
    pub status: u8,
}

impl Failure {
    /// Bad input: exit status 2.
    pub fn input(message: impl Into<String>) -> Failure {
        Failure {
            message: message.into(),
            status: 2,
        }
    }

    /// Stopped by SIGINT/SIGTERM: exit status 130, as a shell reports Ctrl-C.
    pub fn interrupted(message: impl Into<String>) -> Failure {
        Failure {
            message: message.into(),
            status: 130,
        }
    }

    /// The run itself failed: exit status 1.
    pub fn run(message: impl Into<String>) -> Failure {
        Failure {
            message: message.into(),
            status: 1,
        }
    }
}

impl From<spmhd_engine::params::ParamError> for Failure {
    fn from(e: spmhd_engine::params::ParamError) -> Failure {
        Failure::input(e.0)
    }
}

impl From<spmhd_engine::run::RunError> for Failure {
    fn from(e: spmhd_engine::run::RunError) -> Failure {
        match e {
            // A set-up cut short by Ctrl-C (e.g. a glass relaxation) was
            // interrupted, not given bad input.
            spmhd_engine::run::RunError::Setup(m) if spmhd_engine::run::stop_requested() => {
                Failure::interrupted(m)
            }
            spmhd_engine::run::RunError::Setup(m) => Failure::input(m),
            other => Failure::run(other.to_string()),
        }
    }
}
