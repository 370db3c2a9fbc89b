//! The Python example of docs/outputs.md (the `spmhd` package of `python/`), run
//! as written on a complete and on a killed recording, where Python has the
//! package (`.ci/run` installs it; skipped, with a note, elsewhere: the
//! package's own tests are in `python/tests`).

mod common;

use std::path::PathBuf;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

fn readme_python() -> String {
    let readme = std::fs::read_to_string(
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../docs/outputs.md"),
    )
    .unwrap();
    let start = readme
        .find("```python\nimport spmhd")
        .expect("the Python example of docs/outputs.md")
        + "```python\n".len();
    let end = start + readme[start..].find("```").unwrap();
    readme[start..end].to_string()
}

fn frames_read(code: &str, recording: &std::path::Path) -> usize {
    let code = code.replace(
        "runs/mhd_alfven/mhd_alfven.mcap",
        &recording.display().to_string(),
    );
    let out = Command::new("python3")
        .args(["-c", &code])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).lines().count()
}

#[test]
fn the_readme_python_reader_reads_complete_and_killed_recordings() {
    if !common::python_can_import("spmhd") {
        eprintln!(
            "note: python3 with the spmhd package (pip install ./python) not available; docs/outputs.md's example not run"
        );
        return;
    }
    let code = readme_python();
    let dir = std::env::temp_dir().join(format!("spmhd_py_{}", std::process::id()));
    let engine = env!("CARGO_BIN_EXE_engine");
    let run = |sub: &str, t_end: &str, n_out: &str| {
        Command::new(engine)
            .args([
                "--problem",
                "mhd_alfven",
                "--set",
                "Mode.NParticles=12",
                "--set",
                &format!("Time.TEnd={t_end}"),
            ])
            .args([
                "--set",
                &format!("IO.OutputFileNumber={n_out}"),
                "--set",
                &format!("IO.OutDir={}", dir.join(sub).display()),
            ])
            .args(["--quiet", "--threads", "1"])
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .unwrap()
    };
    assert!(run("complete", "0.1", "4").wait().unwrap().success());
    assert_eq!(frames_read(&code, &dir.join("complete/mhd_alfven.mcap")), 5);
    let mut child = run("killed", "100", "5000");
    let rec = dir.join("killed/mhd_alfven.mcap");
    let t0 = Instant::now();
    while spmhd_tools::recording::Recording::open(&rec)
        .and_then(|r| r.snapshots())
        .map(|s| s.len())
        .unwrap_or(0)
        < 4
    {
        assert!(t0.elapsed() < Duration::from_secs(120));
        std::thread::sleep(Duration::from_millis(100));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    let on_disk = spmhd_tools::recording::Recording::open(&rec)
        .unwrap()
        .snapshots()
        .unwrap()
        .len();
    assert_eq!(
        frames_read(&code, &rec),
        on_disk,
        "Python reads every snapshot the killed run wrote"
    );
    std::fs::remove_dir_all(&dir).ok();
}
