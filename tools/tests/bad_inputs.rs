//! A hostile user's inputs: bad parameters, initial-condition files and
//! recordings, each refused with one line and the documented exit status (2
//! bad input, 1 a run that cannot go on), never a panic, an abort or a hang;
//! and a run killed at seeded moments resumes to the uninterrupted end state.

use ndarray::{Array1, Array2};
use ndarray_npy::NpzWriter;
use spmhd_engine::glam::DVec3;
use spmhd_engine::recording::{Column, RecordingWriter as Writer};
use spmhd_tools::recording::Recording;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

// Its scratch folders and spawning are used here.
mod common;

/// The small blast, into `dir`.
fn blast(dir: &Path) -> Vec<String> {
    let out = format!("IO.OutDir={}", dir.display());
    [
        "--problem",
        "mhd_blast",
        "--quiet",
        "--set",
        "Mode.NParticles=16",
        "--set",
        "Time.TEnd=0.002",
        "--set",
        &out,
    ]
    .map(String::from)
    .to_vec()
}

/// Runs `args`, bounded to 60 s (a hang fails), and returns (status, stderr).
fn run_bounded(args: &[String]) -> (Option<i32>, String) {
    let mut child = Command::new(env!("CARGO_BIN_EXE_engine"))
        .args(args)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let t0 = Instant::now();
    loop {
        if let Some(status) = child.try_wait().unwrap() {
            let mut err = String::new();
            std::io::Read::read_to_string(child.stderr.as_mut().unwrap(), &mut err).unwrap();
            return (status.code(), err);
        }
        if t0.elapsed() > Duration::from_secs(60) {
            let _ = child.kill();
            panic!("engine {args:?} still running after 60 s");
        }
        std::thread::sleep(Duration::from_millis(10));
    }
}

/// Asserts status and a one-line message holding `needle` (status 0: only
/// that the message holds it).
fn expect(args: &[String], status: i32, needle: &str) {
    let (code, err) = run_bounded(args);
    assert_eq!(code, Some(status), "{args:?}: {err}");
    assert!(
        err.contains(needle),
        "{args:?}: wanted '{needle}' in: {err}"
    );
    if status != 0 {
        assert_eq!(err.lines().count(), 1, "{args:?}: not one line: {err}");
    }
}

fn with(mut base: Vec<String>, extra: &[&str]) -> Vec<String> {
    base.extend(extra.iter().map(|s| s.to_string()));
    base
}

#[test]
fn bad_parameters_are_refused_or_stop_the_run_with_one_line() {
    let root = common::scratch("bad_params");
    let cases: &[(&[&str], i32, &str)] = &[
        (
            &["--set", "Hydro.KernelEta=0.5"],
            2,
            "too small for the Gaussian kernel in 2-D",
        ),
        (
            &[
                "--set",
                "Hydro.SelectKernelType=2",
                "--set",
                "Hydro.KernelEta=0.7",
            ],
            2,
            "Wendland C2 kernel",
        ),
        (
            &["--set", "Problem.Density=1e-300"],
            2,
            "initial state is not finite",
        ),
        (
            &["--set", "Mode.NParticles=10000000"],
            2,
            "more than the 2^32",
        ),
        (
            &["--set", "Mode.NParticles=9223372036854775807"],
            2,
            "more than the 2^32",
        ),
        (&["--set", "Mode.NParticles=60000"], 2, "GiB of memory"),
        (
            // Half of each pair's dissipation to each side: a jump of 10⁶ : 1
            // leaves cold particles with u < 0 at step 1 (the default split does not).
            &[
                "--set",
                "Problem.PressureHot=1e6",
                "--set",
                "Hydro.HeatSplit=equal",
            ],
            1,
            "with negative pressure or density: the worst is particle id",
        ),
        (
            &["--set", "Hydro.NegativePressure=maybe"],
            2,
            "use one of \"stop\", \"warn\"",
        ),
        (
            &["--set", "Hydro.FacSrcTermDivB=1e6"],
            2,
            "must lie in [0, 1]",
        ),
        (
            &["--set", "IO.OutputFileNumber=1000000000"],
            2,
            "must lie in [1, 100000]",
        ),
        (
            &["--set", "Time.MaxEnergyError=1e-9"],
            1,
            "the energy error reached",
        ),
        (
            &["--set", "Time.TEnd=0.05", "--set", "Time.StallSteps=5"],
            1,
            "the run stalled",
        ),
        (
            &["--set", "Time.WallLimit=-1"],
            2,
            "Time.WallLimit = -1 must be",
        ),
        (
            &["--set", "Time.TEnd=0"],
            2,
            "TEnd = 0 must be a finite number > 0",
        ),
        (&["--set", "Hydro.CFL=2"], 2, "CFL = 2 must lie in (0, 1]"),
        (
            &["--set", "Hydro.Gamma=1"],
            2,
            "Gamma = 1 must be a finite number > 1",
        ),
        (&["--set", "Hydro.KernelEta=nan"], 2, "KernelEta"),
        (
            &["--set", "Hydro.NoSuchKey=1"],
            2,
            "unknown key Hydro.NoSuchKey",
        ),
        (
            &["--set", "IO.RunName=../../x"],
            2,
            "IO.RunName '../../x': it holds a path separator",
        ),
        (&["--threads", "100000"], 2, "--threads 100000: at most"),
        (&["--threads", "0"], 2, "need at least 1 thread"),
        (
            &["--frame", "3"],
            2,
            "--frame applies to --resume RUN.mcap only",
        ),
        (
            &["--salvage"],
            2,
            "--salvage applies to --resume RUN.mcap only",
        ),
        (&["--param", "/nonexistent/param.toml"], 2, "cannot read"),
    ];
    for (k, (extra, status, needle)) in cases.iter().enumerate() {
        let dir = root.join(format!("case{k}"));
        expect(&with(blast(&dir), extra), *status, needle);
        if *status == 2 {
            assert!(!dir.exists(), "{extra:?}: refused input left a folder");
        } else {
            // A stopped run's log ends with why.
            let log = std::fs::read_to_string(dir.join("mhd_blast.log")).unwrap();
            let last = log.lines().last().unwrap();
            assert!(
                last.starts_with("stopped ") && last.contains(needle),
                "{extra:?}: the log ends with {last:?}"
            );
        }
    }
    // Go on with "warn": it says so while running and at the end, exit 0.
    let dir = root.join("warn");
    let args = with(
        blast(&dir),
        &[
            "--set",
            "Problem.PressureHot=1e6",
            "--set",
            "Hydro.HeatSplit=equal",
            "--set",
            "Hydro.NegativePressure=warn",
        ],
    );
    let (code, err) = run_bounded(&args);
    assert_eq!(code, Some(0), "{err}");
    assert!(
        err.contains("warning: step 1,") && err.contains("particle-steps had negative pressure"),
        "{err}"
    );
    let log = std::fs::read_to_string(dir.join("mhd_blast.log")).unwrap();
    assert!(
        log.contains("\nwarning: step 1,"),
        "the log keeps the warnings: {log}"
    );
    // A wall-clock limit ends cleanly with a resumable last frame, exit 0.
    let dir = root.join("wall");
    let args = with(
        blast(&dir),
        &["--set", "Time.TEnd=100", "--set", "Time.WallLimit=0.5"],
    );
    let (code, err) = run_bounded(&args);
    assert_eq!(code, Some(0), "{err}");
    assert!(err.contains("reached Time.WallLimit"), "{err}");
    let log = std::fs::read_to_string(dir.join("mhd_blast.log")).unwrap();
    let last = log.lines().last().unwrap();
    assert!(
        last.starts_with("end ") && last.contains("Time.WallLimit (resumable"),
        "{last}"
    );
    let summary: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["wall_limit_reached"], true);
    let t_stop = summary["t_end"].as_f64().unwrap();
    let rec = Recording::open(&dir.join("mhd_blast.mcap")).unwrap();
    let frames = rec.snapshots().unwrap();
    assert_eq!(frames.last().unwrap().time, t_stop);
    assert!(
        frames.windows(2).all(|w| w[0].step < w[1].step),
        "no frame is written twice"
    );
}

/// Particles for `--ic`: a 24 × 24 lattice in the unit box, P = 1, B = 0.1 x̂.
struct Ic {
    pos: Array2<f64>,
    vel: Array2<f64>,
    b: Array2<f64>,
    mass: Array1<f64>,
    scalars: Vec<(&'static str, Array1<f64>)>,
}

impl Ic {
    fn lattice() -> Ic {
        let (nx, n) = (24, 24 * 24);
        let mut ic = Ic {
            pos: Array2::zeros((n, 3)),
            vel: Array2::zeros((n, 3)),
            b: Array2::zeros((n, 3)),
            mass: Array1::from_elem(n, 1.0 / n as f64),
            scalars: vec![("P", Array1::from_elem(n, 1.0))],
        };
        for k in 0..n {
            ic.pos[[k, 0]] = ((k % nx) as f64 + 0.5) / nx as f64;
            ic.pos[[k, 1]] = ((k / nx) as f64 + 0.5) / nx as f64;
            ic.b[[k, 0]] = 0.1;
        }
        ic
    }

    fn write(&self, path: &Path, compressed: bool) {
        let file = std::fs::File::create(path).unwrap();
        let mut npz = if compressed {
            NpzWriter::new_compressed(file)
        } else {
            NpzWriter::new(file)
        };
        for (name, a) in [("pos", &self.pos), ("vel", &self.vel), ("B", &self.b)] {
            npz.add_array(name, a).unwrap();
        }
        npz.add_array("mass", &self.mass).unwrap();
        for (name, a) in &self.scalars {
            npz.add_array(*name, a).unwrap();
        }
        npz.finish().unwrap();
    }
}

/// A name, an edit of the good lattice, the exit status and the message.
type IcCase<'a> = (&'a str, Box<dyn Fn(&mut Ic) + 'a>, i32, &'a str);

#[test]
fn bad_initial_conditions_are_refused_or_stop_the_run_with_one_line() {
    let root = common::scratch("bad_ic");
    let param = root.join("ic.toml");
    std::fs::write(&param, "[Time]\nTEnd = 0.01\n[IO]\nOutputFileNumber = 2\n").unwrap();
    let n = 24 * 24;
    let cases: Vec<IcCase<'_>> = vec![
        ("good", Box::new(|_| {}), 0, ""),
        (
            "both_u_and_p",
            Box::new(|ic| ic.scalars.push(("u", Array1::from_elem(n, 1.5)))),
            2,
            "both 'u' and 'P' are given",
        ),
        (
            "tiny_h",
            Box::new(|ic| ic.scalars.push(("h", Array1::from_elem(n, 1e-300)))),
            2,
            "h[0] = 1e-300 is no usable first guess",
        ),
        (
            "huge_h",
            Box::new(|ic| ic.scalars.push(("h", Array1::from_elem(n, 10.0)))),
            2,
            "h[0] = 1e1 is no usable first guess",
        ),
        (
            "one_point",
            Box::new(|ic| {
                ic.pos
                    .map_inplace(|x| *x = if *x == 0.0 { 0.0 } else { 0.5 })
            }),
            1,
            "density: particle id 0",
        ),
        (
            "huge_pressure",
            Box::new(|ic| ic.scalars[0].1[7] = 1e300),
            1,
            "the run stalled",
        ),
        (
            "nan_position",
            Box::new(|ic| ic.pos[[3, 1]] = f64::NAN),
            2,
            "array 'pos' has a non-finite value (element 10)",
        ),
        (
            "negative_mass",
            Box::new(|ic| ic.mass[5] = -1.0),
            2,
            "mass[5] = -1 must be > 0",
        ),
        (
            "outside",
            Box::new(|ic| ic.pos[[2, 0]] = 1.5),
            2,
            "particle 2 at (1.5, ",
        ),
        (
            "negative_pressure",
            Box::new(|ic| ic.scalars[0].1[1] = -1.0),
            2,
            "P[1] = -1 must be ≥ 0",
        ),
        (
            "short_array",
            Box::new(|ic| ic.mass = Array1::from_elem(n - 1, 1.0)),
            2,
            "has shape",
        ),
    ];
    let ic_args = |file: &Path, name: &str| {
        let out = format!("IO.OutDir={}", root.join(format!("out_{name}")).display());
        let (file, param) = (file.display().to_string(), param.display().to_string());
        [
            "--ic",
            &file,
            "--param",
            &param,
            "--set",
            &out,
            "--quiet",
            "--threads",
            "1",
        ]
        .map(String::from)
        .to_vec()
    };
    for (name, edit, status, needle) in &cases {
        let mut ic = Ic::lattice();
        edit(&mut ic);
        let file = root.join(format!("{name}.npz"));
        ic.write(&file, false);
        expect(&ic_args(&file, name), *status, needle);
    }
    // np.savez_compressed files (deflate) read as well.
    let file = root.join("compressed.npz");
    Ic::lattice().write(&file, true);
    expect(&ic_args(&file, "compressed"), 0, "");
    let not_npz = root.join("text.npz");
    std::fs::write(&not_npz, "hello").unwrap();
    let args = ["--ic", not_npz.to_str().unwrap(), "--quiet"]
        .map(String::from)
        .to_vec();
    expect(&args, 2, "is not an .npz archive");
}

/// A complete blast recording in `dir`.
fn recording(dir: &Path) -> PathBuf {
    let (code, err) = run_bounded(&blast(dir));
    assert_eq!(code, Some(0), "{err}");
    dir.join("mhd_blast.mcap")
}

#[test]
fn bad_resumes_exports_and_frames_are_refused_with_one_line() {
    let root = common::scratch("bad_resume");
    let rec = recording(&root.join("run"));
    let r = rec.display().to_string();
    let s = |v: &[&str]| v.iter().map(|s| s.to_string()).collect::<Vec<_>>();
    let out = root.join("new").join("sub").join("x.npz");
    let o = out.display().to_string();
    for (args, status, needle) in [
        (
            s(&["--resume", &r, "--set", "Mode.NParticles=32"]),
            2,
            "so Mode.NParticles cannot change",
        ),
        (
            s(&["--resume", &r, "--set", "Time.TEnd=0.0001"]),
            2,
            "Time.TEnd = 0.0001 is not after frame 10",
        ),
        (
            s(&["--resume", &r, "--frame", "99"]),
            2,
            "--frame 99: the recording has frames 0..10",
        ),
        (
            s(&["--resume", &r, "--frame", "all"]),
            2,
            "resume from one frame",
        ),
        (
            s(&["--resume", "/nonexistent.mcap"]),
            2,
            "cannot read recording",
        ),
        (
            s(&["export", &r, "--frame", "99", "--out", &o]),
            2,
            "--frame 99",
        ),
        (s(&["export", &r, "--out", &o]), 0, ""),
        (
            s(&["--problem", "mhd_blsat"]),
            2,
            "did you mean 'mhd_blast'",
        ),
    ] {
        expect(&args, status, needle);
    }
    assert!(out.exists(), "export made its folder");

    // A frame with a non-finite value (as an engine that wrote one would
    // have left) is refused by every reader that needs it.
    let good = Recording::open(&rec).unwrap();
    let mut frames = good.snapshots().unwrap();
    if let Some((_, Column::Vec3(pos))) = frames[1].columns.iter_mut().find(|c| c.0 == "pos") {
        pos[4] = DVec3::new(f64::NAN, 0.5, 0.0);
    }
    let bad = root.join("nan.mcap");
    let mut w = Writer::create(&bad, &good.info).unwrap();
    for f in &frames {
        w.snapshot(f).unwrap();
    }
    w.finish().unwrap();
    let b = bad.display().to_string();
    for args in [
        s(&["export", &b, "--frame", "1", "--out", &o]),
        s(&[
            "plot",
            &b,
            "--frame",
            "1",
            "--out",
            root.join("plots").to_str().unwrap(),
        ]),
        s(&["--resume", &b, "--frame", "1"]),
    ] {
        expect(
            &args,
            2,
            "frame 1 (t = 2.000000e-4): particle id 4 has a non-finite or non-positive pos",
        );
    }
}

#[test]
fn a_run_killed_at_seeded_moments_resumes_to_the_uninterrupted_end() {
    let root = common::scratch("kill_resume");
    let args = |dir: &Path| {
        let more = [
            "--threads",
            "1",
            "--set",
            "Mode.NParticles=32",
            "--set",
            "Time.TEnd=0.004",
        ];
        with(
            with(blast(dir), &more),
            &["--set", "IO.OutputFileNumber=40"],
        )
    };
    let hash = |dir: &Path| {
        let s: serde_json::Value =
            serde_json::from_slice(&std::fs::read(dir.join("summary.json")).unwrap()).unwrap();
        s["final_state_hash"].clone()
    };
    let whole = root.join("whole");
    assert_eq!(run_bounded(&args(&whole)).0, Some(0));
    let reference = hash(&whole);
    // Killed once the recording holds 3, 11 and 23 frames (a seeded draw).
    let mut resumed_runs = 0;
    for frames in [3usize, 11, 23] {
        let dir = root.join(format!("killed_{frames}"));
        let mut child = common::spawn_engine(&args(&dir));
        let rec = dir.join("mhd_blast.mcap");
        let t0 = Instant::now();
        while Recording::open(&rec)
            .and_then(|r| r.snapshots())
            .map_or(0, |s| s.len())
            < frames
        {
            assert!(t0.elapsed() < Duration::from_secs(60));
            std::thread::sleep(Duration::from_millis(5));
        }
        child.kill().unwrap();
        child.wait().unwrap();
        if dir.join("summary.json").exists() {
            continue; // it finished before the kill: nothing to resume
        }
        let r = rec.display().to_string();
        let resumed = [
            "--resume",
            &r,
            "--frame",
            "last",
            "--quiet",
            "--threads",
            "1",
        ]
        .map(String::from)
        .to_vec();
        let (code, err) = run_bounded(&resumed);
        assert_eq!(code, Some(0), "{err}");
        let entries: Vec<PathBuf> = std::fs::read_dir(&dir)
            .unwrap()
            .flatten()
            .map(|e| e.path())
            .filter(|p| {
                p.file_name()
                    .unwrap()
                    .to_string_lossy()
                    .starts_with("resume_from_")
            })
            .collect();
        assert_eq!(entries.len(), 1);
        assert_eq!(hash(&entries[0]), reference, "killed after {frames} frames");
        resumed_runs += 1;
    }
    assert!(
        resumed_runs >= 2,
        "only {resumed_runs} runs were killed before their end"
    );
}
