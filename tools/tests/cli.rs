//! The `engine` command's contract: bad input gives one line on stderr and exit
//! status 2 without creating the output folder; a good run writes its outputs.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::atomic::{AtomicUsize, Ordering};

fn engine(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_engine"))
        .args(args)
        .output()
        .expect("engine runs")
}

fn scratch() -> PathBuf {
    static N: AtomicUsize = AtomicUsize::new(0);
    let d = std::env::temp_dir().join(format!(
        "spmhd_cli_{}_{}",
        std::process::id(),
        N.fetch_add(1, Ordering::SeqCst)
    ));
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Runs `args` (plus an OutDir inside a scratch folder) and checks the bad-input contract.
fn assert_bad_input(args: &[&str], needle: &str) {
    let dir = scratch();
    let out_dir = dir.join("must_not_exist");
    let set = format!("IO.OutDir={}", out_dir.display());
    let mut all: Vec<&str> = args.to_vec();
    all.extend(["--set", &set, "--quiet"]);
    let o = engine(&all);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(
        o.status.code(),
        Some(2),
        "{args:?}: status {:?}, stderr {err}",
        o.status
    );
    assert_eq!(err.lines().count(), 1, "{args:?}: not one line: {err}");
    assert!(
        err.starts_with("error: ") && err.contains(needle),
        "{args:?}: {err}"
    );
    assert!(!err.contains("panicked"), "{args:?}: {err}");
    assert!(!out_dir.exists(), "{args:?} created {}", out_dir.display());
    std::fs::remove_dir_all(dir).ok();
}

fn param_file(text: &str) -> PathBuf {
    let p = scratch().join("param.toml");
    std::fs::write(&p, text).unwrap();
    p
}

#[test]
fn bad_parameter_files_are_refused_with_one_line() {
    let alf = ["--problem", "mhd_alfven", "--param"];
    for (text, needle) in [
        (
            "[Hydor]\nKernelEta = 1.2\n",
            "unknown section [Hydor]; did you mean [Hydro]?",
        ),
        (
            "[Hydro]\nKernelEtta = 1.2\n",
            "unknown key Hydro.KernelEtta; did you mean Hydro.KernelEta?",
        ),
        (
            "[Mode]\nNParticles = \"many\"\n",
            "NParticles = \"many\" has the wrong type",
        ),
        ("[Mode]\nNParticles = 3\n", "NParticles = 3 must be ≥ 4"),
        (
            "[Hydro]\nKernelEta = 0.0\n",
            "KernelEta = 0.0 must be a finite number > 0",
        ),
        (
            "[Time]\nTEnd = -1.0\n",
            "TEnd = -1.0 must be a finite number > 0",
        ),
        (
            "[IO]\nOutputFileNumber = 0\n",
            "OutputFileNumber = 0 must be ≥ 1",
        ),
        (
            "[Hydro]\nSelectKernelType = 4\n",
            "use one of 1 (cubic spline), 2 (Wendland C2), 5 (Gaussian)",
        ),
        ("[Mode]\nNParticles = \n", "not valid TOML"),
    ] {
        let f = param_file(text);
        let mut args = alf.to_vec();
        let fs = f.display().to_string();
        args.push(&fs);
        assert_bad_input(&args, needle);
    }
}

#[test]
fn bad_files_problems_and_overrides_are_refused_with_one_line() {
    let dir = scratch();
    let binary = dir.join("binary.toml");
    std::fs::write(&binary, [0xffu8, 0xfe, 0x00, 0x41]).unwrap();
    let (b, d) = (binary.display().to_string(), dir.display().to_string());
    for (args, needle) in [
        (
            vec![
                "--problem",
                "mhd_alfven",
                "--param",
                "/nonexistent/param.toml",
            ],
            "cannot read parameter file '/nonexistent/param.toml': no such file",
        ),
        (vec!["--problem", "mhd_alfven", "--param", &b], "not UTF-8"),
        (
            vec!["--problem", "mhd_alfven", "--param", &d],
            "cannot read parameter file",
        ),
        (
            vec!["--problem", "mhd_alfvn"],
            "unknown problem 'mhd_alfvn'; did you mean 'mhd_alfven'?",
        ),
        (vec![], "no problem given"),
        (
            vec!["--problem", "mhd_alfven", "--set", "Hydro.KernelEta=abc"],
            "'abc' is not a number",
        ),
        (
            vec!["--problem", "mhd_alfven", "--set", "Hydro.Kernel=1"],
            "unknown key Hydro.Kernel",
        ),
        (
            vec!["--problem", "mhd_alfven", "--set", "Mode.NParticles=2"],
            "must be ≥ 4",
        ),
        (
            vec!["--problem", "mhd_alfven", "--threads", "0"],
            "--threads 0",
        ),
    ] {
        assert_bad_input(&args, needle);
    }
}

#[test]
fn print_params_is_a_complete_param_file() {
    let o = engine(&["--problem", "mhd_alfven", "--print-params"]);
    assert!(o.status.success());
    let text = String::from_utf8(o.stdout).unwrap();
    for key in [
        "[Mode]",
        "NParticles = 64",
        "[IO]",
        "OutputFileNumber",
        "dNstepOutput",
        "[Time]",
        "TEnd = 1.0",
        "[Hydro]",
        "SelectKernelType = 5",
        "KernelEvaluationType = 1",
        "KernelEta = 1.2",
        "FacSrcTermDivB = 0.5",
        "DivergenceCleaningDampingParameter = 0.2",
        "CFL",
        "[Problem]",
        "InitialFieldStrength",
    ] {
        assert!(text.contains(key), "missing {key} in\n{text}");
    }
    let f = param_file(&text);
    let again = engine(&[
        "--problem",
        "mhd_alfven",
        "--param",
        &f.display().to_string(),
        "--print-params",
    ]);
    assert_eq!(String::from_utf8(again.stdout).unwrap(), text);
    let listed = String::from_utf8(engine(&["--list-problems"]).stdout).unwrap();
    assert!(listed.contains("mhd_alfven") && listed.contains("mhd_box"));
}

fn snapshot_times(path: &Path) -> Vec<f64> {
    let data = std::fs::read(path).unwrap();
    let mut times = Vec::new();
    for m in mcap::MessageStream::new(&data).unwrap() {
        let m = m.unwrap();
        if m.channel.topic == "/snapshot" {
            times.push(m.log_time as f64 * 1e-9);
        }
    }
    times
}

#[test]
fn a_run_writes_recording_energy_log_and_summary() {
    let dir = scratch().join("run");
    let set = format!("IO.OutDir={}", dir.display());
    let o = engine(&[
        "--problem",
        "mhd_alfven",
        "--set",
        "Mode.NParticles=8",
        "--set",
        "Time.TEnd=0.05",
        "--set",
        "IO.OutputFileNumber=2",
        "--set",
        &set,
        "--quiet",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(o.stderr.is_empty(), "--quiet prints nothing");
    let times = snapshot_times(&dir.join("mhd_alfven.mcap"));
    assert_eq!(times.len(), 3, "t = 0 plus OutputFileNumber snapshots");
    for (t, want) in times.iter().zip([0.0, 0.025, 0.05]) {
        assert!((t - want).abs() < 1e-9, "snapshot at {t}, want {want}");
    }
    let energy = std::fs::read_to_string(dir.join("Energy.dat")).unwrap();
    let header = energy.lines().find(|l| l.contains("[1]t")).unwrap();
    for col in [
        "E_kin",
        "E_th",
        "E_mag",
        "E_tot",
        "E_kin_y",
        "E_mag_y",
        "divB_mean",
        "divB_max",
    ] {
        assert!(header.contains(col), "Energy.dat lacks {col}");
    }
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    for key in [
        "problem",
        "dim",
        "n_particles",
        "steps",
        "t_end",
        "wall_seconds",
        "cpu_seconds",
        "particle_updates",
        "energy_rel_error",
        "momentum_abs_error",
        "divb_mean",
        "divb_max",
        "final_state_hash",
        "l1_error_bz",
        "l1_error_vz",
    ] {
        assert!(summary.get(key).is_some(), "summary.json lacks {key}");
    }
    assert_eq!(summary["problem"], "mhd_alfven");
    assert_eq!(summary["dim"], 2);
    assert!((summary["t_end"].as_f64().unwrap() - 0.05).abs() < 1e-12);
}
