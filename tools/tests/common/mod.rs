//! Helpers shared by the `engine` binary's integration tests.
// Each test file uses a part of them.
#![allow(dead_code)]

pub mod svg;

use std::path::PathBuf;
use std::process::{Command, Output};
use std::sync::atomic::{AtomicUsize, Ordering};

/// Runs the `engine` binary with `args` and collects its output.
pub fn engine(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_engine"))
        .args(args)
        .output()
        .expect("engine runs")
}

/// Runs the `engine` binary with `args` and asserts that it succeeded,
/// showing its stderr if not.
pub fn engine_ok(args: &[&str]) -> Output {
    let o = engine(args);
    assert!(
        o.status.success(),
        "engine {args:?}: {:?}\n{}",
        o.status,
        String::from_utf8_lossy(&o.stderr)
    );
    o
}

/// Starts the `engine` binary with `args`, its output discarded.
pub fn spawn_engine(args: &[String]) -> std::process::Child {
    Command::new(env!("CARGO_BIN_EXE_engine"))
        .args(args)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .expect("engine starts")
}

/// Whether `python3` can import `modules` (e.g. "numpy, mcap"): the tests
/// that run the docs' Python skip, with a note, where it cannot.
pub fn python_can_import(modules: &str) -> bool {
    Command::new("python3")
        .args(["-c", &format!("import {modules}")])
        .output()
        .is_ok_and(|o| o.status.success())
}

/// A fresh folder under the temp dir, unique per process and call.
pub fn scratch(tag: &str) -> PathBuf {
    static N: AtomicUsize = AtomicUsize::new(0);
    let d = std::env::temp_dir().join(format!(
        "spmhd_{tag}_{}_{}",
        std::process::id(),
        N.fetch_add(1, Ordering::SeqCst)
    ));
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// A short recorded run to plot: 2 snapshots after t = 0.
pub fn small_run(problem: &str, sets: &[&str]) -> PathBuf {
    let dir = scratch("run");
    let set = format!("IO.OutDir={}", dir.display());
    let mut args = vec![
        "--problem",
        problem,
        "--set",
        "IO.OutputFileNumber=2",
        "--set",
        &set,
        "--quiet",
    ];
    for s in sets {
        args.extend(["--set", s]);
    }
    engine_ok(&args);
    dir.join(format!("{problem}.mcap"))
}
