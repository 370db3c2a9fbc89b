//! Recordings survive the run: SIGKILL keeps every finished snapshot, SIGINT
//! closes the file cleanly, a run resumed from a snapshot ends bitwise where the
//! uninterrupted one does, user initial conditions are checked, and nothing is
//! overwritten silently.

use ndarray::{Array1, Array2};
use ndarray_npy::NpzWriter;
use spmhd_tools::commands::growth::EnergyTable;
use spmhd_tools::recording::{FrameChoice, Recording};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

mod common;
use common::{engine, engine_ok};

fn scratch() -> PathBuf {
    common::scratch("rec")
}

fn summary(dir: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap()
}

fn frames(path: &Path) -> (usize, bool) {
    match Recording::open(path) {
        Ok(r) => (r.snapshots().map(|s| s.len()).unwrap_or(0), r.complete),
        Err(_) => (0, false),
    }
}

/// Starts a long Alfvén run and waits until its recording holds `k` snapshots.
fn start_and_wait(dir: &Path, k: usize) -> std::process::Child {
    let set = format!("IO.OutDir={}", dir.display());
    let child = Command::new(env!("CARGO_BIN_EXE_engine"))
        .args([
            "--problem",
            "mhd_alfven",
            "--set",
            "Mode.NParticles=24",
            "--set",
            "Time.TEnd=50",
            "--set",
            "IO.OutputFileNumber=2000",
        ])
        .args(["--set", &set, "--quiet", "--threads", "1"])
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let rec = dir.join("mhd_alfven.mcap");
    let t0 = Instant::now();
    while frames(&rec).0 < k {
        assert!(
            t0.elapsed() < Duration::from_secs(120),
            "no {k} snapshots after 2 minutes"
        );
        std::thread::sleep(Duration::from_millis(100));
    }
    child
}

#[test]
fn sigkill_keeps_every_written_snapshot() {
    let dir = scratch();
    let mut child = start_and_wait(&dir, 3);
    child.kill().unwrap(); // SIGKILL
    child.wait().unwrap();
    let rec = dir.join("mhd_alfven.mcap");
    let (n, complete) = frames(&rec);
    assert!(n >= 3 && !complete, "{n} frames, complete = {complete}");
    let r = engine_ok(&["replay", &rec.display().to_string(), "--json"]);
    let doc: serde_json::Value = serde_json::from_slice(&r.stdout).unwrap();
    assert_eq!(doc["complete"], false);
    assert!(doc["frames"].as_array().unwrap().len() >= 3);
    assert_eq!(doc["frames"][1]["particles"], 24 * 48);
}

#[test]
fn sigint_finishes_the_files_and_says_so() {
    let dir = scratch();
    let child = start_and_wait(&dir, 2);
    // SAFETY: sending a signal to our own child process.
    unsafe { libc::kill(child.id() as i32, libc::SIGINT) };
    let out = child.wait_with_output().unwrap();
    assert_eq!(
        out.status.code(),
        Some(130),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(String::from_utf8_lossy(&out.stderr).contains("interrupted at t ="));
    assert_eq!(summary(&dir)["interrupted"], true);
    assert!(
        frames(&dir.join("mhd_alfven.mcap")).1,
        "the recording is closed properly"
    );
}

#[test]
fn resume_from_the_middle_is_bitwise_the_uninterrupted_run() {
    let dir = scratch();
    let full = dir.join("full");
    let set = format!("IO.OutDir={}", full.display());
    let base = [
        "--problem",
        "mhd_alfven",
        "--set",
        "Mode.NParticles=32",
        "--set",
        "Time.TEnd=0.3",
        "--set",
        "IO.OutputFileNumber=6",
    ];
    let mut args = base.to_vec();
    args.extend(["--set", &set, "--quiet", "--threads", "1"]);
    engine_ok(&args);
    let want = summary(&full)["final_state_hash"].clone();
    let rec = full.join("mhd_alfven.mcap").display().to_string();
    for threads in ["1", "2"] {
        let out = dir.join(format!("resumed_{threads}"));
        let set = format!("IO.OutDir={}", out.display());
        engine_ok(&[
            "--resume",
            &rec,
            "--frame",
            "3",
            "--set",
            &set,
            "--threads",
            threads,
            "--quiet",
        ]);
        let s = summary(&out);
        assert_eq!(
            s["final_state_hash"], want,
            "resumed on {threads} thread(s)"
        );
        assert_eq!(s["resumed"], true);
    }
    let r = engine(&["--resume", &rec, "--frame", "99", "--quiet"]);
    assert_eq!(r.status.code(), Some(2));
    assert!(
        String::from_utf8_lossy(&r.stderr).contains("--frame 99: the recording has frames 0..6")
    );
}

/// Runs `run` into `dir/full`, then resumes its recording `name` from frame
/// `frame` into `dir/resumed` with the `extra` arguments; the two folders.
fn run_then_resume(
    dir: &Path,
    run: &[&str],
    name: &str,
    frame: &str,
    extra: &[&str],
) -> (PathBuf, PathBuf) {
    let (full, resumed) = (dir.join("full"), dir.join("resumed"));
    let into = |d: &Path| format!("IO.OutDir={}", d.display());
    let (full_set, resumed_set) = (into(&full), into(&resumed));
    let mut args = run.to_vec();
    args.extend(["--set", &full_set, "--quiet"]);
    engine_ok(&args);
    let rec = full.join(name).display().to_string();
    let mut args = vec!["--resume", &rec, "--frame", frame];
    args.extend(extra);
    args.extend(["--set", &resumed_set, "--quiet"]);
    engine_ok(&args);
    (full, resumed)
}

#[test]
fn an_individual_step_run_resumes_bitwise() {
    // The integrator's bins, their ticks and the half-step states are store
    // columns, restored with the block: the resumed run takes the same steps.
    let dir = scratch();
    let run = [
        "--problem",
        "mhd_blast",
        "--set",
        "Mode.NParticles=32",
        "--set",
        "Time.TEnd=0.01",
        "--set",
        "Time.IndividualTimeSteps=true",
        "--set",
        "IO.OutputFileNumber=4",
    ];
    let (full, resumed) = run_then_resume(&dir, &run, "mhd_blast.mcap", "2", &[]);
    assert_eq!(
        summary(&resumed)["final_state_hash"],
        summary(&full)["final_state_hash"]
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn an_individual_step_run_resumed_with_an_earlier_end_lands_on_it() {
    // A snapshot's block was planned to end on the recorded next output: with
    // a TEnd inside it, the resumed run once panicked when the run loop cut a
    // sub-step short to land on TEnd. A small collapse (a rough glass of
    // ~1000) has its steps spread over several bins by t = 0.3.
    let dir = scratch();
    let glass = dir.join("sphere.npz").display().to_string();
    engine_ok(&[
        "glass",
        "--n",
        "1000",
        "--max-steps",
        "50",
        "--tolerance",
        "0.5",
        "--out",
        &glass,
    ]);
    let ic = format!("Mode.ICFFile={glass}");
    let run = [
        "--problem",
        "mhd_collapse",
        "--set",
        &ic,
        "--set",
        "Time.TEnd=0.5",
        "--set",
        "IO.OutputFileNumber=10",
    ];
    let earlier = ["--set", "Time.TEnd=0.33"];
    let (_, resumed) = run_then_resume(&dir, &run, "mhd_collapse.mcap", "6", &earlier);
    let t_end = summary(&resumed)["t_end"].as_f64().unwrap();
    assert!((t_end - 0.33).abs() < 1e-12, "ended at t = {t_end}");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn resume_with_another_end_time_lands_on_its_outputs() {
    // The recorded output index belongs to the recorded TEnd: resuming from
    // t = 0.15 with TEnd = 0.2 (outputs every 0.0333) once took a negative step
    // to the recorded next output at 0.2 × 4/6 = 0.133 (individual steps panicked).
    let dir = scratch();
    let full = dir.join("full");
    let set = format!("IO.OutDir={}", full.display());
    engine_ok(&[
        "--problem",
        "mhd_alfven",
        "--set",
        "Mode.NParticles=16",
        "--set",
        "Time.TEnd=0.3",
        "--set",
        "IO.OutputFileNumber=6",
        "--set",
        &set,
        "--quiet",
    ]);
    let out = dir.join("resumed");
    let set = format!("IO.OutDir={}", out.display());
    engine_ok(&[
        "--resume",
        &full.join("mhd_alfven.mcap").display().to_string(),
        "--frame",
        "3",
        "--set",
        "Time.TEnd=0.2",
        "--set",
        "Time.IndividualTimeSteps=true",
        "--set",
        &set,
        "--quiet",
    ]);
    let rec = Recording::open(&out.join("mhd_alfven.mcap")).unwrap();
    let times: Vec<f64> = rec
        .frames(FrameChoice::All)
        .unwrap()
        .iter()
        .map(|(_, s)| s.time)
        .collect();
    let want = [0.2 * 5.0 / 6.0, 0.2];
    assert_eq!(times.len(), 2, "{times:?}");
    for (t, w) in times.iter().zip(want) {
        assert!((t - w).abs() < 1e-12, "{times:?}");
    }
}

#[test]
fn recordings_are_never_overwritten_silently() {
    let dir = scratch();
    let set = format!("IO.OutDir={}", dir.display());
    let args = [
        "--problem",
        "mhd_alfven",
        "--set",
        "Mode.NParticles=8",
        "--set",
        "Time.TEnd=0.01",
        "--set",
        &set,
        "--quiet",
    ];
    engine_ok(&args);
    let rec = dir.join("mhd_alfven.mcap");
    let before = std::fs::read(&rec).unwrap();
    let again = engine(&args);
    assert_eq!(again.status.code(), Some(2));
    assert!(
        String::from_utf8_lossy(&again.stderr)
            .contains("exists: refusing to overwrite a recording (use --overwrite")
    );
    assert_eq!(std::fs::read(&rec).unwrap(), before, "nothing overwritten");
    let mut forced = args.to_vec();
    forced.push("--overwrite");
    engine_ok(&forced);
}

#[test]
fn broken_recordings_are_refused_with_one_line() {
    let dir = scratch();
    let junk = dir.join("junk.mcap");
    std::fs::write(&junk, b"\x89MCAP0\r\n this is not a recording at all").unwrap();
    let text = dir.join("text.mcap");
    std::fs::write(&text, "hello").unwrap();
    let tiny = dir.join("tiny.mcap");
    std::fs::write(&tiny, [0x89u8, b'M', b'C']).unwrap();
    for (file, needle) in [
        (&junk, "not a readable MCAP"),
        (&text, "not a readable MCAP"),
        (&tiny, "not a readable MCAP"),
    ] {
        for cmd in [
            vec!["replay"],
            vec!["plot"],
            vec!["export", "--out", "/tmp/never.npz"],
        ] {
            let mut args = cmd.clone();
            args.insert(1, file.to_str().unwrap());
            let o = engine(&args);
            let err = String::from_utf8_lossy(&o.stderr);
            assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
            assert!(
                err.contains(needle) && err.lines().count() == 1,
                "{args:?}: {err}"
            );
        }
        let o = engine(&["--resume", file.to_str().unwrap()]);
        assert_eq!(o.status.code(), Some(2));
    }
}

/// A Brio–Wu-like tube written the way docs/initial_conditions.md's Python example does.
fn write_tube(path: &Path, nx: usize, edit: impl FnOnce(&mut Tube)) {
    let ny = 6;
    let (lx, ly) = (2.0, 0.03);
    let n = nx * ny;
    let mut t = Tube {
        pos: Array2::zeros((n, 3)),
        vel: Array2::zeros((n, 3)),
        mass: Array1::zeros(n),
        p: Array1::zeros(n),
        b: Array2::zeros((n, 3)),
        skip: None,
    };
    for k in 0..n {
        let (x, y) = (
            ((k % nx) as f64 + 0.5) * lx / nx as f64,
            ((k / nx) as f64 + 0.5) * ly / ny as f64,
        );
        let left = x > 0.5 && x < 1.5;
        t.pos[[k, 0]] = x;
        t.pos[[k, 1]] = y;
        t.mass[k] = if left { 1.0 } else { 0.125 } * lx * ly / n as f64;
        t.p[k] = if left { 1.0 } else { 0.1 };
        t.b[[k, 0]] = 0.75;
        t.b[[k, 1]] = if left { 1.0 } else { -1.0 };
    }
    edit(&mut t);
    let mut npz = NpzWriter::new(std::fs::File::create(path).unwrap());
    for (name, a) in [("pos", &t.pos), ("vel", &t.vel), ("B", &t.b)] {
        if t.skip != Some(name) {
            npz.add_array(name, a).unwrap();
        }
    }
    for (name, a) in [("mass", &t.mass), ("P", &t.p)] {
        if t.skip != Some(name) {
            npz.add_array(name, a).unwrap();
        }
    }
    npz.finish().unwrap();
}

struct Tube {
    pos: Array2<f64>,
    vel: Array2<f64>,
    mass: Array1<f64>,
    p: Array1<f64>,
    b: Array2<f64>,
    skip: Option<&'static str>,
}

fn tube_params(dir: &Path) -> PathBuf {
    let p = dir.join("tube.toml");
    std::fs::write(
        &p,
        format!(
            "[Domain]\nDim = 2\nXMax = 2.0\nYMax = 0.03\n[Hydro]\nGamma = 2.0\n[Time]\nTEnd = 0.02\n[IO]\nOutDir = \"{}\"\nOutputFileNumber = 1\n",
            dir.join("out").display()
        ),
    )
    .unwrap();
    p
}

#[test]
fn user_initial_conditions_run_and_bad_ones_are_named() {
    let dir = scratch();
    let params = tube_params(&dir).display().to_string();
    let good = dir.join("good.npz");
    write_tube(&good, 200, |_| {});
    engine_ok(&[
        "--ic",
        good.to_str().unwrap(),
        "--param",
        &params,
        "--quiet",
    ]);
    let s = summary(&dir.join("out"));
    assert_eq!(s["problem"], "user_ic");
    assert_eq!(s["n_particles"], 1200);
    assert_eq!(s["n_negative"], 0);
    std::fs::remove_dir_all(dir.join("out")).unwrap();
    type Edit = Box<dyn FnOnce(&mut Tube)>;
    let cases: Vec<(&str, Edit, &str)> = vec![
        (
            "missing",
            Box::new(|t: &mut Tube| t.skip = Some("vel")),
            "missing array 'vel'",
        ),
        (
            "noenergy",
            Box::new(|t: &mut Tube| t.skip = Some("P")),
            "missing array 'u' or 'P'",
        ),
        (
            "shape",
            Box::new(|t: &mut Tube| t.b = Array2::zeros((1200, 2))),
            "array 'B' has shape [1200, 2]; expected [1200, 3]",
        ),
        (
            "nan",
            Box::new(|t: &mut Tube| t.mass[7] = f64::NAN),
            "array 'mass' has a non-finite value (element 7)",
        ),
        (
            "negmass",
            Box::new(|t: &mut Tube| t.mass[3] = -1.0),
            "mass[3] = -1 must be > 0",
        ),
        (
            "negp",
            Box::new(|t: &mut Tube| t.p[5] = -0.5),
            "P[5] = -0.5 must be ≥ 0",
        ),
        (
            "outside",
            Box::new(|t: &mut Tube| t.pos[[9, 0]] = 2.5),
            "particle 9 at (2.5, ",
        ),
    ];
    for (name, edit, needle) in cases {
        let f = dir.join(format!("{name}.npz"));
        write_tube(&f, 200, edit);
        let o = engine(&["--ic", f.to_str().unwrap(), "--param", &params, "--quiet"]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{name}: {err}");
        assert!(
            err.contains(needle) && err.lines().count() == 1,
            "{name}: {err}"
        );
        assert!(!dir.join("out").exists(), "{name}: output folder created");
    }
    let o = engine(&["--ic", "/nonexistent/ic.npz", "--param", &params, "--quiet"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        String::from_utf8_lossy(&o.stderr)
            .contains("cannot read initial conditions '/nonexistent/ic.npz'")
    );
    let text = dir.join("text.npz");
    std::fs::write(&text, "not a zip").unwrap();
    let o = engine(&[
        "--ic",
        text.to_str().unwrap(),
        "--param",
        &params,
        "--quiet",
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("is not an .npz archive"));
}

#[test]
fn foxglove_point_cloud_mirrors_every_snapshot() {
    use foxglove::Decode;
    let dir = scratch();
    let set = format!("IO.OutDir={}", dir.display());
    engine_ok(
        &[
            "--problem",
            "mhd_alfven",
            "--set",
            "Mode.NParticles=12",
            "--set",
            "Time.TEnd=0.1",
        ]
        .into_iter()
        .chain(["--set", "IO.OutputFileNumber=3", "--set", &set, "--quiet"])
        .collect::<Vec<_>>(),
    );
    let path = dir.join("mhd_alfven.mcap");
    let bytes = std::fs::read(&path).unwrap();
    let mut clouds = Vec::new();
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        if m.channel.topic == spmhd_engine::recording::TOPIC_POINT_CLOUD {
            let schema = m
                .channel
                .schema
                .as_ref()
                .expect("the point-cloud channel has a schema");
            assert_eq!(
                (schema.name.as_str(), schema.encoding.as_str()),
                ("foxglove.PointCloud", "protobuf")
            );
            assert_eq!(m.channel.message_encoding, "protobuf");
            clouds.push((
                m.log_time,
                foxglove::schemas::PointCloud::decode(&m.data[..]).unwrap(),
            ));
        }
    }
    let snaps = Recording::open(&path).unwrap().snapshots().unwrap();
    assert_eq!(clouds.len(), snaps.len());
    for ((log_time, cloud), snap) in clouds.iter().zip(&snaps) {
        assert_eq!(cloud.timestamp.unwrap().total_nanos(), *log_time);
        let Some(spmhd_engine::recording::Column::Vec3(pos)) = snap.column("pos") else {
            panic!()
        };
        let Some(spmhd_engine::recording::Column::F64(rho)) = snap.column("rho") else {
            panic!()
        };
        assert_eq!(cloud.data.len(), 48 * pos.len());
        for (i, p) in pos.iter().enumerate() {
            let f = |k: usize| {
                f64::from_le_bytes(
                    cloud.data[48 * i + 8 * k..48 * i + 8 * k + 8]
                        .try_into()
                        .unwrap(),
                )
            };
            assert_eq!([f(0), f(1), f(2), f(3)], [p.x, p.y, p.z, rho[i]]);
        }
    }
    std::fs::remove_dir_all(&dir).ok();
}

/// A recording holds no gravitational potential: the resumed run must evaluate
/// it, or its first `Energy.dat` row would lack E_grav (and E_tot with it).
#[test]
fn a_resumed_self_gravity_run_starts_with_the_recorded_energies() {
    let dir = scratch();
    let glass = dir.join("glass.npz").display().to_string();
    engine_ok(&["glass", "--n", "2000", "--out", &glass, "--threads", "1"]);
    let full = dir.join("collapse_full");
    let (ic, out) = (
        format!("Mode.ICFFile={glass}"),
        format!("IO.OutDir={}", full.display()),
    );
    engine_ok(&[
        "--problem",
        "mhd_collapse",
        "--set",
        &ic,
        "--set",
        "Time.TEnd=0.1",
        "--set",
        "IO.OutputFileNumber=2",
        "--set",
        &out,
        "--quiet",
        "--threads",
        "1",
    ]);
    let resumed = dir.join("collapse_resumed");
    let rec = full.join("mhd_collapse.mcap").display().to_string();
    let out = format!("IO.OutDir={}", resumed.display());
    engine_ok(&[
        "--resume",
        &rec,
        "--frame",
        "1",
        "--set",
        &out,
        "--quiet",
        "--threads",
        "1",
    ]);
    // (t, E_tot, E_grav) of every row, by the columns' names.
    let rows = |d: &Path| -> Vec<[f64; 3]> {
        let table = EnergyTable::read(&d.join("Energy.dat")).unwrap();
        let col = |name: &str| table.column(name).unwrap();
        let (t, e_tot, e_grav) = (col("t"), col("E_tot"), col("E_grav"));
        (0..t.len()).map(|k| [t[k], e_tot[k], e_grav[k]]).collect()
    };
    let first = rows(&resumed)[0];
    let same_t = rows(&full).into_iter().find(|r| r[0] == first[0]).unwrap();
    assert!(
        first[2] < 0.0,
        "E_grav {} in the resumed run's first row",
        first[2]
    );
    for k in 1..3 {
        assert!(
            (first[k] - same_t[k]).abs() <= 1e-12 * same_t[k].abs(),
            "column {k}: resumed {} against {} at t = {}",
            first[k],
            same_t[k],
            first[0]
        );
    }
    std::fs::remove_dir_all(&dir).ok();
}

/// Rows of an Energy.dat-format file as their text fields.
fn energy_rows(path: &Path) -> Vec<Vec<String>> {
    std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .filter(|l| !l.starts_with('#'))
        .map(|l| l.split_whitespace().map(String::from).collect())
        .collect()
}

#[test]
fn measuring_the_recorded_frames_again_repeats_their_energy_rows() {
    let dir = scratch();
    let set = format!("IO.OutDir={}", dir.display());
    engine_ok(&[
        "--problem",
        "mhd_alfven",
        "--set",
        "Mode.NParticles=16",
        "--set",
        "Time.TEnd=0.2",
        "--set",
        "IO.OutputFileNumber=4",
        "--set",
        &set,
        "--quiet",
        "--threads",
        "1",
    ]);
    let out = dir.join("measured.dat");
    let rec = dir.join("mhd_alfven.mcap").display().to_string();
    engine_ok(&["replay", &rec, "--measure", &out.display().to_string()]);
    let run = energy_rows(&dir.join("Energy.dat"));
    let measured = energy_rows(&out);
    assert_eq!(measured.len(), 5, "t = 0 and four outputs");
    for row in &measured {
        // The run's last row at that time (a landing step writes one).
        let ran = run.iter().rev().find(|r| r[0] == row[0]).unwrap();
        assert_eq!(row, ran, "t = {}", row[0]);
    }
}

/// Starts `engine ARGS`, waits for its first stderr line, sends SIGINT and
/// returns that line, the rest of stderr and the exit status.
fn interrupt_after_first_line(args: &[&str], glass_dir: &Path) -> (String, String, Option<i32>) {
    let mut child = Command::new(env!("CARGO_BIN_EXE_engine"))
        .args(args)
        .env("SPMHD_GLASS_DIR", glass_dir)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut err = std::io::BufReader::new(child.stderr.take().unwrap());
    let mut line = String::new();
    std::io::BufRead::read_line(&mut err, &mut line).unwrap();
    // SAFETY: sending a signal to our own child process.
    unsafe { libc::kill(child.id() as i32, libc::SIGINT) };
    let mut rest = String::new();
    std::io::Read::read_to_string(&mut err, &mut rest).unwrap();
    (line, rest, child.wait().unwrap().code())
}

#[test]
fn sigint_stops_a_glass_relaxation_without_writing_it() {
    let dir = scratch();
    let out = dir.join("glass.npz");
    let out_arg = out.display().to_string();
    let (line, rest, status) = interrupt_after_first_line(
        &["glass", "--n", "2e5", "--threads", "1", "--out", &out_arg],
        &dir,
    );
    assert!(line.starts_with("step 0"), "{line}");
    assert_eq!(status, Some(130), "{rest}");
    assert!(rest.contains("interrupted at step"), "{rest}");
    assert!(!out.exists());
}

#[test]
fn sigint_while_a_run_makes_its_glass_is_an_interruption() {
    let dir = scratch();
    let set = format!("IO.OutDir={}", dir.join("run").display());
    let (line, rest, status) = interrupt_after_first_line(
        &[
            "--problem",
            "mhd_collapse",
            "--set",
            "Mode.ICFFile=2e5_sphere.bin",
            "--set",
            &set,
            "--threads",
            "1",
            "--quiet",
        ],
        &dir,
    );
    assert!(line.contains("making the glass sphere"), "{line}");
    assert_eq!(status, Some(130), "{rest}");
    assert!(rest.contains("interrupted while relaxing"), "{rest}");
    let cached = std::fs::read_dir(&dir)
        .unwrap()
        .filter(|e| e.as_ref().unwrap().path().extension() == Some("npz".as_ref()))
        .count();
    assert_eq!(cached, 0, "nothing is cached");
}

#[test]
fn a_relaxation_before_t0_reports_progress_and_stops_on_sigint() {
    let dir = scratch();
    let run = dir.join("run");
    let set = format!("IO.OutDir={}", run.display());
    // stderr is a pipe, as in a batch job: the relaxation's first line comes
    // before any step of the run.
    let (line, rest, status) = interrupt_after_first_line(
        &[
            "--problem",
            "mhd_kh",
            "--set",
            "Mode.NParticles=32",
            "--set",
            "Mode.RelaxationSteps=100000",
            "--set",
            &set,
            "--threads",
            "1",
        ],
        &dir,
    );
    assert_eq!(
        line.trim_end(),
        "progress: relaxing the initial positions before t = 0: step 0 of 100000 (Mode.RelaxationSteps)"
    );
    assert_eq!(status, Some(130), "{rest}");
    assert!(
        rest.contains("interrupted while relaxing the initial positions"),
        "{rest}"
    );
    assert!(!run.join("mhd_kh.mcap").exists(), "nothing is recorded");
}
