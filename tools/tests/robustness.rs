//! What a user can trust of a recording and an output folder: a cut file reads
//! the frames before the cut, a flipped bit is reported (never a silently
//! different frame), damage is told apart from a missing end, and no run of
//! ours destroys another run's files (a lock per folder, one run per folder,
//! `--overwrite` moving its files in only when it ends).

use spmhd_engine::prelude::*;
use spmhd_engine::recording::Snapshot;
use spmhd_tools::recording::Recording;
use std::path::{Path, PathBuf};
use std::time::Duration;

mod common;
use common::{engine, engine_ok};

/// The small blast: 256 particles, 11 frames.
fn blast_args(dir: &Path) -> Vec<String> {
    [
        "--problem",
        "mhd_blast",
        "--threads",
        "1",
        "--quiet",
        "--set",
        "Mode.NParticles=16",
        "--set",
        "Time.TEnd=0.002",
    ]
    .iter()
    .map(|s| s.to_string())
    .chain(["--set".into(), format!("IO.OutDir={}", dir.display())])
    .collect()
}

fn run_blast(dir: &Path, extra: &[&str]) -> std::process::Output {
    let mut args = blast_args(dir);
    args.extend(extra.iter().map(|s| s.to_string()));
    let refs: Vec<&str> = args.iter().map(|s| s.as_str()).collect();
    engine(&refs)
}

/// A complete recording of the blast: its path, bytes and frames.
fn fixture() -> (PathBuf, Vec<u8>, Vec<Snapshot>) {
    let dir = common::scratch("robust");
    let o = run_blast(&dir, &[]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let path = dir.join("mhd_blast.mcap");
    let bytes = std::fs::read(&path).unwrap();
    let rec = Recording::open(&path).unwrap();
    assert!(rec.complete);
    let frames = rec.snapshots().unwrap();
    assert_eq!(frames.len(), 11);
    (path, bytes, frames)
}

/// A seeded generator (xorshift64*), so a failing case can be replayed.
struct Rng(u64);
impl Rng {
    fn below(&mut self, n: usize) -> usize {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        (self.0.wrapping_mul(0x2545_f491_4f6c_dd1d) >> 11) as usize % n
    }
}

#[test]
fn every_cut_reads_the_frames_before_it() {
    let (path, bytes, frames) = fixture();
    let cut_file = path.with_file_name("cut.mcap");
    let mut rng = Rng(0x5eed_0001);
    let mut cuts: Vec<usize> = (1..=24).map(|k| k * bytes.len() / 25).collect();
    cuts.extend((0..12).map(|_| rng.below(bytes.len())));
    cuts.extend([bytes.len() - 1, bytes.len() - 8, bytes.len() - 30]);
    cuts.sort();
    let mut readable_before = 0;
    for cut in cuts {
        std::fs::write(&cut_file, &bytes[..cut]).unwrap();
        match Recording::open(&cut_file) {
            Ok(rec) => {
                assert!(!rec.complete, "cut at {cut} read as complete");
                let read = rec.snapshots().unwrap();
                assert_eq!(read[..], frames[..read.len()], "cut at {cut}");
                assert!(read.len() >= readable_before, "cut at {cut}");
                readable_before = read.len();
            }
            Err(f) => {
                // Only a cut before the first complete chunk leaves nothing.
                assert_eq!(readable_before, 0, "cut at {cut}: {}", f.0);
                assert!(f.0.contains("incomplete") || f.0.contains("MCAP magic"));
            }
        }
    }
    assert_eq!(
        readable_before,
        frames.len(),
        "a cut in the footer keeps every frame"
    );
}

#[test]
fn every_flipped_bit_is_reported_or_harmless() {
    let (path, bytes, frames) = fixture();
    let flipped = path.with_file_name("flipped.mcap");
    let mut rng = Rng(0x5eed_0002);
    let mut reported = 0;
    for _ in 0..64 {
        let (at, bit) = (rng.below(bytes.len()), rng.below(8));
        let mut b = bytes.clone();
        b[at] ^= 1 << bit;
        std::fs::write(&flipped, &b).unwrap();
        match Recording::open(&flipped) {
            Ok(rec) => {
                let read = rec.snapshots().unwrap();
                assert!(
                    rec.complete && read == frames,
                    "bit {bit} of byte {at}: read as {} frames, complete = {}, none reported",
                    read.len(),
                    rec.complete
                );
            }
            Err(f) => {
                assert!(
                    f.0.contains("corrupt at byte") || f.0.contains("not a readable"),
                    "bit {bit} of byte {at}: {}",
                    f.0
                );
                reported += 1;
            }
        }
    }
    // Every byte of the file is under a CRC or checked framing.
    assert_eq!(reported, 64);
}

#[test]
fn damage_in_the_middle_is_corruption_and_salvage_reads_around_it() {
    let (path, bytes, frames) = fixture();
    let damaged = path.with_file_name("damaged.mcap");
    let mut b = bytes.clone();
    let mid = bytes.len() / 2;
    b[mid] ^= 0x10;
    std::fs::write(&damaged, &b).unwrap();
    // The command line reports it as bad input (exit 2).
    let err: spmhd_tools::Failure = Recording::open(&damaged).err().expect("refused").into();
    assert_eq!(err.status, 2);
    assert!(err.message.contains("corrupt at byte"), "{}", err.message);
    let rec = Recording::open_salvaging(&damaged).unwrap();
    assert!(!rec.complete && rec.damage.len() == 1);
    let read = rec.snapshots().unwrap();
    // One frame lost, the frames on both sides of it read as written.
    assert_eq!(read.len(), frames.len() - 1);
    assert!(read.iter().all(|s| frames.contains(s)));
    assert_eq!(read.last(), frames.last());
    // Every reader refuses it with one line naming the byte; --salvage reads it.
    let d = damaged.display().to_string();
    let out = path.with_file_name("x.npz").display().to_string();
    for args in [
        vec!["replay", &d],
        vec!["export", &d, "--out", &out],
        vec!["plot", &d],
        vec!["--resume", &d, "--quiet"],
    ] {
        let o = engine(&args);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(
            err.contains("corrupt at byte") && err.lines().count() == 1,
            "{err}"
        );
    }
    let o = engine_ok(&["replay", &d, "--salvage"]);
    assert!(String::from_utf8_lossy(&o.stdout).contains("salvaged, 10 frames readable"));
}

/// Starts the blast with `extra` and kills it (SIGKILL) after `after`.
fn kill_after(dir: &Path, extra: &[&str], after: Duration) {
    let mut args = blast_args(dir);
    args.extend(extra.iter().map(|s| s.to_string()));
    let mut child = common::spawn_engine(&args);
    std::thread::sleep(after);
    let _ = child.kill();
    child.wait().unwrap();
}

#[test]
fn killing_an_overwrite_run_at_any_moment_keeps_the_earlier_run() {
    let dir = common::scratch("overwrite_kill");
    assert!(run_blast(&dir, &[]).status.success());
    let files = [
        "mhd_blast.mcap",
        "summary.json",
        "Energy.dat",
        "effective_param.toml",
    ];
    let before: Vec<Vec<u8>> = files
        .iter()
        .map(|f| std::fs::read(dir.join(f)).unwrap())
        .collect();
    // A longer replacement, killed while it sets up, steps and writes.
    for ms in [5, 60, 200, 400, 900] {
        kill_after(
            &dir,
            &[
                "--overwrite",
                "--set",
                "Mode.NParticles=48",
                "--set",
                "Time.TEnd=1",
            ],
            Duration::from_millis(ms),
        );
        for (f, b) in files.iter().zip(&before) {
            assert!(
                std::fs::read(dir.join(f)).unwrap() == *b,
                "{f} changed by an --overwrite run killed after {ms} ms"
            );
        }
        assert!(
            Recording::open(&dir.join("mhd_blast.mcap"))
                .unwrap()
                .complete
        );
    }
    // Once it ends, the new run's files are all in place, and its staging is gone.
    let o = run_blast(&dir, &["--overwrite", "--set", "Mode.NParticles=20"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let summary: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["n_particles"], 400);
    let rec = Recording::open(&dir.join("mhd_blast.mcap")).unwrap();
    assert_eq!(rec.snapshots().unwrap()[0].n(), 400);
    assert!(!dir.join(".incoming_mhd_blast").exists());
}

#[test]
fn a_second_engine_into_a_busy_folder_is_refused() {
    let dir = common::scratch("busy");
    let mut args = blast_args(&dir);
    args.extend(["--set", "Time.TEnd=0.2"].map(String::from));
    let mut first = common::spawn_engine(&args);
    // Wait for its recording to appear (it holds the lock from before then).
    let t0 = std::time::Instant::now();
    while !dir.join("mhd_blast.mcap").exists() {
        assert!(t0.elapsed() < Duration::from_secs(60));
        std::thread::sleep(Duration::from_millis(20));
    }
    let second = run_blast(&dir, &["--overwrite"]);
    let err = String::from_utf8_lossy(&second.stderr).to_string();
    let _ = first.kill();
    first.wait().unwrap();
    assert_eq!(second.status.code(), Some(2), "{err}");
    assert!(
        err.contains("in use by another engine")
            && err.contains(&format!("pid {}", first.id()))
            && err.lines().count() == 1,
        "{err}"
    );
}

#[test]
fn another_run_name_in_a_run_folder_is_refused() {
    let dir = common::scratch("runname");
    assert!(run_blast(&dir, &[]).status.success());
    let before = std::fs::read(dir.join("summary.json")).unwrap();
    for extra in [
        vec!["--set", "IO.RunName=second"],
        vec!["--set", "IO.RunName=second", "--overwrite"],
    ] {
        let o = run_blast(&dir, &extra);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{err}");
        assert!(err.contains("holds the files of another run"), "{err}");
        assert!(
            !err.contains("IO.RunName)"),
            "the advice must be safe: {err}"
        );
    }
    assert_eq!(std::fs::read(dir.join("summary.json")).unwrap(), before);
    assert!(!dir.join("second.mcap").exists());
    // The refusal of a second run of the same name gives only safe advice.
    let o = run_blast(&dir, &[]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("use --overwrite, or another IO.OutDir)"),
        "{err}"
    );
}

#[test]
fn bad_run_names_are_refused_before_any_folder_is_made() {
    let parent = common::scratch("badname");
    let dir = parent.join("out");
    let long = "x".repeat(5000);
    for name in [
        "a/b",
        "../../x",
        "..",
        ".hidden",
        "tab\there",
        long.as_str(),
    ] {
        let set = format!("IO.RunName={name}");
        let o = run_blast(&dir, &["--set", &set]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{name:.20}: {err}");
        assert!(
            err.contains("IO.RunName") && err.lines().count() == 1,
            "{err}"
        );
        assert!(!dir.exists(), "{name:.20}: a folder was made");
    }
    assert_eq!(std::fs::read_dir(&parent).unwrap().count(), 0);
}

/// Unmounts the scratch tmpfs when the test ends, however it ends.
struct Mounted(PathBuf);
impl Drop for Mounted {
    fn drop(&mut self) {
        let _ = std::process::Command::new("umount").arg(&self.0).status();
    }
}

#[test]
fn a_full_disk_is_named_and_what_was_written_stays_readable() {
    // A 120 KiB file system (needs root, as CI has): the blast's recording is 290 KiB.
    let dir = common::scratch("full_disk");
    let mounted = std::process::Command::new("mount")
        .args(["-t", "tmpfs", "-o", "size=120k", "tmpfs"])
        .arg(&dir)
        .stderr(std::process::Stdio::null())
        .status()
        .is_ok_and(|s| s.success());
    if !mounted {
        eprintln!("skipped: cannot mount a tmpfs here (not root)");
        return;
    }
    let _guard = Mounted(dir.clone());
    let o = run_blast(&dir.join("run"), &[]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(
        err.contains("No space left on device") && err.lines().count() == 1,
        "{err}"
    );
    let rec = Recording::open(&dir.join("run").join("mhd_blast.mcap")).unwrap();
    assert!(!rec.complete && !rec.snapshots().unwrap().is_empty());
}

/// Makes one particle's velocity NaN in the state of step 5 (as a scheme
/// that broke down would).
fn poison_at_step_5(clock: Res<SimClock>, mut q: Query<(&ParticleId, &mut Velocity)>) {
    if clock.step == 5 {
        for (id, mut v) in &mut q {
            if id.0 == 77 {
                v.0.x = f64::NAN;
            }
        }
    }
}

#[test]
fn a_state_that_turns_non_finite_is_named_and_never_written() {
    let dir = common::scratch("nan_state");
    let out = format!("IO.OutDir={}", dir.display());
    let sets = [
        "Mode.NParticles=16",
        "Time.TEnd=0.002",
        "IO.OutputFileNumber=20",
        &out,
    ];
    let mut sim = spmhd_tools::Engine::new()
        .simulation("mhd_blast", &sets)
        .unwrap();
    sim.app
        .add_systems(Measure, poison_at_step_5.before(MeasureSet::Core));
    let err = sim
        .run(Output::Files { overwrite: false }, &mut Silent)
        .expect_err("the run stops");
    let msg = err.to_string();
    assert!(
        msg.contains("state became non-finite at step 5") && msg.contains("particle id 77, vel"),
        "{msg}"
    );
    let rec = Recording::open(&dir.join("mhd_blast.mcap")).unwrap();
    let frames = rec.snapshots().unwrap();
    assert!(frames.iter().all(|s| s.first_unusable().is_none()));
    assert_eq!(
        frames.last().unwrap().step,
        4,
        "the last finite snapshot is kept"
    );
}
