//! `engine replay RUN.mcap [--json]`: what a recording holds — its frames
//! (time, step, particles), its diagnostics and whether it is complete (a run
//! that was killed leaves a recording without its end, readable up to there).

use crate::Failure;
use crate::recording::Recording;
use clap::Args;
use std::path::PathBuf;

#[derive(Args, Debug)]
pub struct ReplayArgs {
    pub recording: PathBuf,
    /// Print {"frames": [{"index", "time", "step", "particles"}], "complete": bool} instead.
    #[arg(long)]
    pub json: bool,
}

pub fn run(a: &ReplayArgs) -> Result<(), Failure> {
    let rec = Recording::open(&a.recording)?;
    let snaps = rec.snapshots()?;
    let diagnostics = rec.diagnostics_count()?;
    let frames: Vec<serde_json::Value> = snaps
        .iter()
        .enumerate()
        .map(|(i, s)| serde_json::json!({"index": i, "time": s.time, "step": s.step, "particles": s.n()}))
        .collect();
    if a.json {
        let doc = serde_json::json!({
            "problem": rec.problem(), "frames": frames, "diagnostics": diagnostics, "complete": rec.complete,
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
        if rec.complete {
            "complete"
        } else {
            "incomplete (the run did not finish the file: read up to its last complete chunk)"
        }
    );
    println!(
        "{:>6} {:>14} {:>8} {:>10}",
        "frame", "time", "step", "particles"
    );
    for (i, s) in snaps.iter().enumerate() {
        println!("{:>6} {:>14.6e} {:>8} {:>10}", i, s.time, s.step, s.n());
    }
    Ok(())
}
