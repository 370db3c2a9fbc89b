//! `engine replay RUN.mcap [--json]`: what a recording holds — its frames
//! (time, step, particles), its diagnostics and whether it is complete (a run
//! that was killed leaves a recording without its end, readable up to there).
//!
//! `engine replay RUN.mcap --measure FILE.dat`: every frame restored as a
//! resumed run would restore it and measured by this build's diagnostics, one
//! `Energy.dat` row per frame — so diagnostics added after a run apply to it.

use crate::Failure;
use crate::app::catalogue;
use crate::cli::with_threads;
use crate::commands::run::{find_problem, restore_point};
use crate::recording::Recording;
use clap::Args;
use spmhd_engine::diagnostics::EnergyReport;
use spmhd_engine::recording::EnergyLog;
use spmhd_engine::time::SimClock;
use std::path::{Path, PathBuf};

#[derive(Args, Debug)]
pub struct ReplayArgs {
    pub recording: PathBuf,
    /// Print {"frames": [{"index", "time", "step", "particles"}], "complete": bool} instead.
    #[arg(long)]
    pub json: bool,
    /// Measure every frame with this build's diagnostics into FILE (Energy.dat columns, one row per frame).
    #[arg(long, value_name = "FILE", conflicts_with = "json")]
    pub measure: Option<PathBuf>,
    /// Read a damaged recording's intact frames, skipping the damage.
    #[arg(long)]
    pub salvage: bool,
    /// With --measure: threads (default: all cores).
    #[arg(long)]
    pub threads: Option<usize>,
}

pub fn run(a: &ReplayArgs) -> Result<(), Failure> {
    let rec = Recording::open_with(&a.recording, a.salvage)?;
    if let Some(out) = &a.measure {
        return with_threads(a.threads, || measure(&rec, out))?;
    }
    let snaps = rec.frame_headers()?;
    let diagnostics = rec.diagnostics_count()?;
    let frames: Vec<serde_json::Value> = snaps
        .iter()
        .enumerate()
        .map(|(i, s)| serde_json::json!({"index": i, "time": s.time, "step": s.step, "particles": s.particles}))
        .collect();
    if a.json {
        let doc = serde_json::json!({
            "problem": rec.problem(), "frames": frames, "diagnostics": diagnostics, "complete": rec.complete,
            "damage": rec.damage.iter().map(|d| serde_json::json!({"at": d.at, "resumed_at": d.resumed_at, "why": d.why})).collect::<Vec<_>>(),
        });
        println!(
            "{}",
            serde_json::to_string_pretty(&doc).expect("serialises")
        );
        return Ok(());
    }
    println!(
        "{}: problem {}, {} frames, {} diagnostic rows, {}",
        a.recording.display(),
        rec.problem(),
        snaps.len(),
        diagnostics,
        rec.state(snaps.len())
    );
    println!(
        "{:>6} {:>14} {:>8} {:>10}",
        "frame", "time", "step", "particles"
    );
    for (i, s) in snaps.iter().enumerate() {
        println!(
            "{:>6} {:>14.6e} {:>8} {:>10}",
            i, s.time, s.step, s.particles
        );
    }
    Ok(())
}

/// One `Energy.dat` row per frame of `rec`, measured after restoring it.
fn measure(rec: &Recording, out: &Path) -> Result<(), Failure> {
    let problem = find_problem(rec.problem())?;
    let fail = |e: std::io::Error| Failure::run(format!("cannot write {}: {e}", out.display()));
    let mut log: Option<EnergyLog> = None;
    rec.for_each_snapshot(|index, snapshot| {
        let (params, from) = restore_point(rec, index, snapshot)?;
        let mut sim = catalogue().simulation(problem, params);
        sim.resume_from(from);
        sim.initialise()
            .map_err(|e| Failure::run(format!("frame {index}: {e}")))?;
        let world = sim.world();
        let (clock, report) = (
            world.resource::<SimClock>(),
            world.resource::<EnergyReport>(),
        );
        if log.is_none() {
            log = Some(EnergyLog::create(out, report).map_err(fail)?);
        }
        let log = log.as_mut().expect("created above");
        log.row(clock.t, clock.dt, report).map_err(fail)?;
        eprintln!("frame {index}: t = {:.6}", clock.t);
        Ok::<(), Failure>(())
    })?;
    match log {
        Some(mut log) => log.flush().map_err(fail),
        None => Err(Failure::input(format!(
            "'{}' holds no snapshot",
            rec.path.display()
        ))),
    }
}
