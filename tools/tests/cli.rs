//! The `engine` command's contract: bad input gives one line on stderr and exit
//! status 2 without creating the output folder; a good run writes its outputs.

use std::path::{Path, PathBuf};

mod common;
use common::{engine, engine_ok, small_run};

fn scratch() -> PathBuf {
    common::scratch("cli")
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
            "KernelEta = 0.0 must lie in (0, 4]",
        ),
        (
            "[Time]\nTEnd = -1.0\n",
            "TEnd = -1.0 must be a finite number > 0",
        ),
        (
            "[IO]\nOutputFileNumber = 0\n",
            "OutputFileNumber = 0 must lie in [1, 100000]",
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
        (
            vec!["--problem", "mhd_kh", "--set", "Hydro.SlopeLimiter=3"],
            "is not allowed: use one of 1 (the seed's), 2 (van Leer)",
        ),
    ] {
        assert_bad_input(&args, needle);
    }
}

#[test]
fn a_missing_glass_file_and_bad_glass_options_are_refused_with_one_line() {
    assert_bad_input(
        &[
            "--problem",
            "mhd_collapse",
            "--set",
            "Mode.ICFFile=/nonexistent/sphere.npz",
        ],
        "Mode.ICFFile = \"/nonexistent/sphere.npz\": /nonexistent/sphere.npz:",
    );
    let out = scratch().join("glass.npz");
    let o = engine(&["glass", "--n", "50", "--out", &out.display().to_string()]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.starts_with("error: --n 50: give a particle count"),
        "{err}"
    );
    assert!(!out.exists());
}

#[test]
fn optional_physics_is_listed_and_its_limits_are_refused_with_one_line() {
    let o = engine(&["--list-physics"]);
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success() && out.starts_with("ohmic "), "{out}");
    assert_bad_input(
        &[
            "--problem",
            "ohmic_decay",
            "--set",
            "Time.IndividualTimeSteps=true",
            "--set",
            "Physics.OhmicSTS=true",
        ],
        "Physics.OhmicSTS = true needs Time.IndividualTimeSteps = false",
    );
    assert_bad_input(
        &["--problem", "mhd_ot", "--set", "Physics.OhmicEta=-1"],
        "Physics.OhmicEta = -1",
    );
}

#[test]
fn print_params_is_a_complete_param_file() {
    let o = engine_ok(&["--problem", "mhd_alfven", "--print-params"]);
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
    let o = engine_ok(&[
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

/// Wall seconds of a progress line ("…, 1.2 s so far, …").
fn wall_of(line: &str) -> f64 {
    let before = line.split(" s so far").next().unwrap();
    before.rsplit(", ").next().unwrap().parse().unwrap()
}

#[test]
fn a_batch_run_prints_progress_lines_at_the_interval_and_keeps_a_log() {
    let dir = scratch().join("run");
    let set = format!("IO.OutDir={}", dir.display());
    // stderr is a pipe here, as in a batch job.
    let o = engine_ok(&[
        "--problem",
        "mhd_ot",
        "--set",
        "Mode.NParticles=64",
        "--set",
        "Time.TEnd=0.1",
        "--set",
        "IO.LogInterval=0.1",
        "--set",
        &set,
    ]);
    let stderr = String::from_utf8_lossy(&o.stderr);
    let lines: Vec<&str> = stderr
        .lines()
        .filter_map(|l| l.strip_prefix("progress: "))
        .collect();
    assert!(lines.len() >= 3, "progress lines: {stderr}");
    for l in &lines {
        for part in ["step ", "% of TEnd", "dt = ", "energy error ", "ETA "] {
            assert!(l.contains(part), "{l:?} lacks {part:?}");
        }
    }
    for w in lines.windows(2) {
        assert!(wall_of(w[1]) >= wall_of(w[0]), "{w:?}");
    }
    let log = std::fs::read_to_string(dir.join("mhd_ot.log")).unwrap();
    let rows: Vec<&str> = log.lines().collect();
    assert!(rows[0].starts_with("start ") && rows[0].contains("problem mhd_ot, 4096 particles"));
    let logged: Vec<&str> = rows
        .iter()
        .filter_map(|l| l.strip_prefix("progress: "))
        .collect();
    assert_eq!(logged, lines, "the log holds the same progress lines");
    let last = rows.last().unwrap();
    assert!(
        last.starts_with("end ") && last.contains("reached TEnd at step"),
        "{last}"
    );
    // One line per interval at most (94 steps here: not a line per step).
    let wall: f64 = last
        .split("; ")
        .nth(1)
        .unwrap()
        .split(" s wall")
        .next()
        .unwrap()
        .parse()
        .unwrap();
    assert!(
        lines.len() as f64 <= wall / 0.1 + 1.0,
        "{} lines in {wall} s",
        lines.len()
    );
}

fn assert_real_png(path: &Path, size: (u32, u32)) {
    let img = image::open(path)
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()))
        .to_rgb8();
    assert_eq!(img.dimensions(), size, "{}", path.display());
    let mut colours: Vec<[u8; 3]> = img.pixels().map(|p| p.0).collect();
    colours.sort();
    colours.dedup();
    assert!(
        colours.len() > 50,
        "{}: only {} colours",
        path.display(),
        colours.len()
    );
}

#[test]
fn plots_are_pngs_of_the_asked_size_with_content() {
    let rec = small_run("mhd_blast", &["Mode.NParticles=24", "Time.TEnd=0.002"]);
    let out = scratch().join("plots");
    let (r, o) = (rec.display().to_string(), out.display().to_string());
    for t in ["0", "1"] {
        engine_ok(&["plot", &r, "--type", t, "--size", "900x420", "--out", &o]);
        assert_real_png(&out.join(format!("mhd_blast_type{t}_0002.png")), (900, 420));
    }
    engine_ok(&["plot", &r, "--frame", "all", "--type", "1", "--out", &o]);
    for f in 0..3 {
        assert!(
            out.join(format!("mhd_blast_type1_{f:04}.png")).exists(),
            "frame {f}"
        );
    }
    let alf = small_run("mhd_alfven", &["Mode.NParticles=8", "Time.TEnd=0.02"]);
    engine_ok(&[
        "plot",
        &alf.display().to_string(),
        "--type",
        "0",
        "--size",
        "1000x500",
        "--out",
        &o,
    ]);
    assert_real_png(&out.join("mhd_alfven_type0_0002.png"), (1000, 500));
}

#[test]
fn the_seeds_plot_file_is_understood() {
    let rec = small_run("mhd_alfven", &["Mode.NParticles=8", "Time.TEnd=0.02"]);
    let out = scratch().join("seedplots");
    let file = param_file(&format!(
        "[Mode]\nPlotType = 9\nWriteMode = 0\nShowTime = 1\n[TargetFiles]\nFileStart = 1\nFileEnd = 100\n\
         [AlfvenWave]\nOutDir = \"{}\"\nFileName = \"alfvenwave\"\nDataDir = \"{}\"\nPlotType = 0\nGridSize = 32\n",
        out.display(),
        rec.parent().unwrap().display()
    ));
    engine_ok(&["plot", "--param", &file.display().to_string()]);
    // WriteMode = 0 is PDF: text as text in the embedded font, maps as images.
    for f in [1, 2] {
        let pdf = std::fs::read(out.join(format!("alfvenwave_type0_{f:04}.pdf"))).unwrap();
        let text = String::from_utf8_lossy(&pdf);
        assert!(pdf.starts_with(b"%PDF-"), "frame {f} is not PDF");
        assert!(
            text.contains("DejaVuSans")
                && text.contains("/FontFile2")
                && text.contains("/Subtype /Image"),
            "frame {f}: no embedded font or image"
        );
    }
    assert!(
        !out.join("alfvenwave_type0_0000.pdf").exists(),
        "FileStart = 1 skips frame 0"
    );
    let bad = param_file("[AlfvenWave]\nGridsize = 32\n");
    let res = engine(&[
        "plot",
        "--param",
        &bad.display().to_string(),
        &rec.display().to_string(),
    ]);
    let err = String::from_utf8_lossy(&res.stderr);
    assert_eq!(res.status.code(), Some(2));
    assert!(
        err.contains("unknown key AlfvenWave.Gridsize; did you mean AlfvenWave.GridSize?"),
        "{err}"
    );
}

#[test]
fn export_writes_the_asked_grid() {
    let rec = small_run("mhd_ot", &["Mode.NParticles=16", "Time.TEnd=0.01"]);
    let out = scratch().join("ot.npz");
    engine_ok(&[
        "export",
        &rec.display().to_string(),
        "--frame",
        "last",
        "--grid",
        "20x10",
        "--fields",
        "rho,Bz",
        "--out",
        &out.display().to_string(),
    ]);
    // An .npz is a zip of .npy files: check the members and one array's header.
    let bytes = std::fs::read(&out).unwrap();
    assert_eq!(&bytes[..2], b"PK");
    let text = String::from_utf8_lossy(&bytes);
    for name in ["rho.npy", "Bz.npy", "x.npy", "y.npy", "time.npy"] {
        assert!(text.contains(name), "missing {name}");
    }
    assert!(
        text.contains("'shape': (10, 20)"),
        "rho is (NY, NX) = (10, 20)"
    );
}

#[test]
fn export_of_a_3d_run_says_which_plane_it_took() {
    let rec = small_run(
        "mhd_box",
        &["Problem.Dim=3", "Mode.NParticles=8", "Time.TEnd=0.01"],
    );
    let out = scratch().join("box.npz");
    let o = engine_ok(&[
        "export",
        &rec.display().to_string(),
        "--grid",
        "8",
        "--fields",
        "rho",
        "--out",
        &out.display().to_string(),
    ]);
    let said = String::from_utf8_lossy(&o.stdout);
    assert!(
        said.contains("(the x–y plane z = 0.5, the box's mid-plane)"),
        "{said}"
    );
    let bytes = std::fs::read(&out).unwrap();
    assert!(
        String::from_utf8_lossy(&bytes).contains("z.npy"),
        "the npz keeps z"
    );
}

#[test]
fn version_names_the_commit_and_build_and_plot_help_every_type() {
    let o = engine_ok(&["--version"]);
    let v = String::from_utf8_lossy(&o.stdout);
    let commit = v.split("commit ").nth(1).and_then(|r| r.split(',').next());
    assert!(
        commit.is_some_and(
            |c| c == "unknown" || (c.len() == 12 && c.chars().all(|x| x.is_ascii_hexdigit()))
        ),
        "{v}"
    );
    assert!(v.trim_end().ends_with(" build)"), "{v}");
    let o = engine_ok(&["plot", "--help"]);
    let help = String::from_utf8_lossy(&o.stdout);
    assert!(help.contains("--type <0|1|2>"), "{help}");
    for t in ["0: particles", "1: gridded maps", "2: ρ, P, v_x, B_y"] {
        assert!(help.contains(t), "plot --help lacks type {t}");
    }
}

#[test]
fn collapse_runs_report_physical_units_and_plot_the_meridional_slice() {
    let dir = scratch();
    let run = dir.join("run");
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_engine"))
        .env("SPMHD_GLASS_DIR", dir.join("glass"))
        .args([
            "--problem",
            "mhd_collapse",
            "--set",
            "Mode.ICFFile=1e3_sphere.bin",
            "--set",
            "Time.TEnd=0.005",
            "--set",
            "IO.OutputFileNumber=1",
            "--set",
            &format!("IO.OutDir={}", run.display()),
            "--quiet",
        ])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(run.join("summary.json")).unwrap()).unwrap();
    // ρ0 of the default cloud (M0 = 1 Msun, c_s = 0.188 km/s, α = 0.3): 5.3e-18 g/cm³.
    let rho0 = summary["units"]["density_g_cm3"].as_f64().unwrap();
    assert!((rho0 / 5.25e-18 - 1.0).abs() < 0.02, "rho0 = {rho0}");
    let ratio =
        summary["rho_max_cgs"].as_f64().unwrap() / summary["rho_max_over_rho0"].as_f64().unwrap();
    assert!((ratio / rho0 - 1.0).abs() < 1e-12);
    let (rec, out) = (run.join("mhd_collapse.mcap"), dir.join("plots"));
    for t in ["0", "1"] {
        engine_ok(&[
            "plot",
            &rec.display().to_string(),
            "--type",
            t,
            "--size",
            "800x400",
            "--out",
            &out.display().to_string(),
        ]);
        assert_real_png(
            &out.join(format!("mhd_collapse_type{t}_0001.png")),
            (800, 400),
        );
        let svg = common::svg::plot_svg(&rec, t, &out, &format!("mhd_collapse_type{t}_0001.svg"));
        common::svg::assert_labelled_axes(&svg, &format!("collapse type {t}"), (2, 1), &[1, 1]);
    }
    std::fs::remove_dir_all(dir).ok();
}

#[test]
fn growth_reads_a_run_folder_kept_without_its_recording() {
    // An archived run keeps Energy.dat, summary.json and effective_param.toml;
    // `engine growth` must read B0 and the theory from those as from the recording.
    let rec = small_run(
        "mhd_kh",
        &[
            "Mode.NParticles=16",
            "Mode.RelaxationSteps=0",
            "Time.TEnd=0.2",
            "Problem.InitialFieldStrength=0.3",
        ],
    );
    let dir = rec.parent().unwrap().to_path_buf();
    let growth = |dir: &Path| {
        let d = dir.display().to_string();
        let o = engine_ok(&["growth", &d, "--window", "0.05:0.2"]);
        String::from_utf8_lossy(&o.stdout).into_owned()
    };
    let with_recording = growth(&dir);
    assert!(with_recording.contains("B0 = 0.3000"), "{with_recording}");
    // A window after the run's end has no fit, which is not "stable".
    let o = engine(&["growth", &dir.display().to_string(), "--window", "0.5:1"]);
    let late = String::from_utf8_lossy(&o.stdout);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        late.contains("no fit: too few samples in t = 0.5..1") && !late.contains("stable"),
        "{late}"
    );
    assert!(String::from_utf8_lossy(&o.stderr).contains("has the run reached the window?"));
    std::fs::remove_file(&rec).unwrap();
    let archived = growth(&dir);
    // Identical output, the run-folder line included.
    assert_eq!(archived, with_recording);
    std::fs::remove_file(dir.join("effective_param.toml")).unwrap();
    let o = engine(&["growth", &dir.display().to_string()]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("no .mcap recording"), "{err}");
    assert!(err.contains("effective_param.toml"), "{err}");
}

/// Rows (case, N, measure) → value of a `frontier.csv`.
fn frontier_values(csv: &Path) -> Vec<(String, usize, String, f64)> {
    let text = std::fs::read_to_string(csv).unwrap();
    let mut lines = text.lines();
    assert_eq!(
        lines.next(),
        Some("case,NParticles,particles,cpu_seconds,measure,value,reference")
    );
    lines
        .map(|l| {
            let c: Vec<&str> = l.split(',').collect();
            (
                c[0].to_string(),
                c[1].parse().unwrap(),
                c[4].to_string(),
                c[5].parse().unwrap(),
            )
        })
        .collect()
}

#[test]
fn the_frontier_tabulates_errors_that_fall_with_resolution() {
    let dir = scratch().join("frontier");
    let reference = Path::new(env!("CARGO_MANIFEST_DIR")).join("../docs/reference/athena");
    engine_ok(&[
        "frontier",
        "--cases",
        "alfven,brio_wu",
        "--alfven-n",
        "8,16",
        "--brio-wu-n",
        "100,200",
        "--reference",
        &reference.display().to_string(),
        "--out",
        &dir.display().to_string(),
        "--quiet",
    ]);
    let rows = frontier_values(&dir.join("frontier.csv"));
    let value = |case: &str, n: usize, measure: &str| {
        rows.iter()
            .find(|r| r.0 == case && r.1 == n && r.2 == measure)
            .unwrap_or_else(|| panic!("no row {case} {n} {measure}: {rows:?}"))
            .3
    };
    // The Alfvén wave converges at about second order: 8 → 16 more than halves it.
    let (coarse, fine) = (
        value("alfven", 8, "l1_error_bz"),
        value("alfven", 16, "l1_error_bz"),
    );
    assert!(fine > 0.0 && fine < 0.5 * coarse, "ε_Bz {coarse} → {fine}");
    // Brio–Wu against the grid code: small, and smaller at twice the particles.
    for field in ["rho", "P", "By"] {
        let key = format!("L1_{field}");
        let (coarse, fine) = (value("brio_wu", 100, &key), value("brio_wu", 200, &key));
        assert!(
            fine > 0.0 && fine < coarse && coarse < 0.2,
            "{key} {coarse} → {fine}"
        );
    }
    let vx = value("brio_wu", 200, "plateau_vx");
    assert!((-0.35..-0.2).contains(&vx), "plateau v_x {vx}");
    std::fs::remove_dir_all(dir).ok();
}
