//! The example plugin through the library API: a uniform box at rest cools as
//! u(t) = u_eq + (u0 − u_eq) e^{−t/t_cool}, and E_tot (with E_radiated) holds.

use spmhd_engine::prelude::*;
use spmhd_example_cooling::NewtonianCooling;
use spmhd_tools::Engine;

const SETS: [&str; 7] = [
    "Problem.Dim=2",
    "Mode.NParticles=16",
    "Problem.InitialFieldStrength=0",
    "Problem.Pressure=1",
    "Cooling.Enabled=true",
    "Cooling.EquilibriumEnergy=0.5",
    "Time.TEnd=0.1",
];

/// Largest |u/u_exact − 1| over the particles at TEnd, and the energy error.
fn cooled(extra: &[&str]) -> (f64, f64) {
    let engine = Engine::new().physics(&NewtonianCooling);
    let sets: Vec<&str> = SETS.iter().chain(extra).copied().collect();
    let mut sim = engine
        .simulation("mhd_box", &sets)
        .expect("valid parameters");
    let t_cool = engine
        .params("mhd_box", &sets)
        .unwrap()
        .f64("Cooling", "Time");
    let summary = sim
        .run(Output::None, &mut Silent)
        .expect("the run succeeds");
    let t = summary.f64("t_end").unwrap();
    let u0 = 1.0 / (5.0 / 3.0 - 1.0);
    let exact = 0.5 + (u0 - 0.5) * (-t / t_cool).exp();
    let world = sim.world_mut();
    let err = world
        .query::<&InternalEnergy>()
        .iter(world)
        .map(|u| (u.0 / exact - 1.0).abs())
        .fold(0.0, f64::max);
    (err, summary.f64("energy_rel_error").unwrap())
}

#[test]
fn cooling_converges_at_second_order_and_books_its_energy() {
    // Two cooling times, 20 and 40 steps.
    let (coarse, e1) = cooled(&["Cooling.Time=0.05", "Cooling.StepFraction=0.1"]);
    let (fine, e2) = cooled(&["Cooling.Time=0.05", "Cooling.StepFraction=0.05"]);
    eprintln!(
        "max |u/u_exact - 1|: {coarse:.3e} (dt = t_cool/10), {fine:.3e} (t_cool/20); energy errors {e1:.1e}, {e2:.1e}"
    );
    assert!(coarse < 3e-3, "{coarse:.2e}");
    assert!(coarse / fine > 3.5, "order: ratio {:.2}", coarse / fine);
    assert!(e1.max(e2) < 1e-12, "energy error {:.2e}", e1.max(e2));
}

#[test]
fn cooling_with_individual_time_steps() {
    // The cooling limit (t_cool/10) is shorter than the CFL step: the same
    // steps, and so the same error, as the global run.
    let ind = ["Cooling.Time=0.05", "Time.IndividualTimeSteps=true"];
    let (err, energy) = cooled(&ind);
    let (global, _) = cooled(&ind[..1]);
    eprintln!(
        "individual steps: max |u/u_exact - 1| = {err:.2e} (global {global:.2e}), energy error {energy:.2e}"
    );
    assert!(
        (err / global - 1.0).abs() < 0.05,
        "u error {err:.2e} against {global:.2e}"
    );
    assert!(energy < 1e-12, "energy error {energy:.2e}");
}

#[test]
fn the_extension_is_off_unless_enabled_and_its_keys_are_checked() {
    let engine = Engine::new().physics(&NewtonianCooling);
    let quiet = [
        "Mode.NParticles=8",
        "Time.TEnd=0.01",
        "Problem.InitialFieldStrength=0",
    ];
    let s = engine.run_in_memory("mhd_box", &quiet).unwrap();
    assert!(s.f64("energy_rel_error").unwrap() < 1e-12);
    assert_eq!(s.json.get("E_radiated"), None);
    let bad = engine.params("mhd_box", &["Cooling.Time=0"]).unwrap_err();
    assert!(bad.message.contains("Cooling.Time"), "{}", bad.message);
}

/// Runs the example's own binary; panics with its stderr unless it succeeds.
fn engine_cooling(args: &[&str]) {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_engine_cooling"))
        .args(args)
        .output()
        .expect("engine_cooling runs");
    assert!(
        out.status.success(),
        "engine_cooling {args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
}

fn energy_rows(dir: &std::path::Path) -> Vec<String> {
    std::fs::read_to_string(dir.join("Energy.dat"))
        .unwrap()
        .lines()
        .filter(|l| !l.starts_with('#'))
        .map(String::from)
        .collect()
}

#[test]
fn a_resumed_cooling_run_with_individual_steps_is_bitwise_the_uninterrupted_one() {
    // The plugin's per-particle column (the opening halves of its kicks, part
    // of E_radiated) is recorded and restored by the store.
    let dir = std::env::temp_dir().join(format!("cooling_resume_{}", std::process::id()));
    std::fs::remove_dir_all(&dir).ok();
    let (full, resumed) = (dir.join("full"), dir.join("resumed"));
    let mut args: Vec<String> = ["--problem", "mhd_box", "--quiet"]
        .iter()
        .map(|s| s.to_string())
        .collect();
    for set in SETS.iter().chain(&[
        "Cooling.Time=0.05",
        "Time.IndividualTimeSteps=true",
        "Problem.VelocityPerturbation=0.3",
        "IO.OutputFileNumber=4",
    ]) {
        args.extend(["--set".to_string(), set.to_string()]);
    }
    args.extend(["--set".into(), format!("IO.OutDir={}", full.display())]);
    engine_cooling(&args.iter().map(String::as_str).collect::<Vec<_>>());
    let rec = full.join("mhd_box.mcap").display().to_string();
    let out = format!("IO.OutDir={}", resumed.display());
    engine_cooling(&["--resume", &rec, "--frame", "2", "--set", &out, "--quiet"]);

    let summary = |d: &std::path::Path| -> serde_json::Value {
        serde_json::from_str(&std::fs::read_to_string(d.join("summary.json")).unwrap()).unwrap()
    };
    assert_eq!(
        summary(&resumed)["final_state_hash"],
        summary(&full)["final_state_hash"]
    );
    let (a, b) = (energy_rows(&full), energy_rows(&resumed));
    // Every row of the resumed run, from the restored frame on, E_radiated included.
    let tail = &a[a.len() - b.len()..];
    assert_eq!(tail, &b[..], "Energy.dat rows after the resume");
    std::fs::remove_dir_all(&dir).ok();
}
