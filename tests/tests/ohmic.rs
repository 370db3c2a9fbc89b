//! Ohmic resistivity (the `Physics.Ohmic` extension): resistive decay of
//! B_y = B0 sin kx against e^{−ηk²t} at the default resolution, explicit and
//! super-time-stepped, with the magnetic energy lost returned as heat; and the
//! extension switched on in another problem.

use spmhd_engine::prelude::*;
use spmhd_tests::{run, run_keeping_state};

fn check_decay(s: &spmhd_engine::run::RunSummary, label: &str) {
    let (rate_err, amp_err, heat) = (
        s.f64("decay_rate_rel_error").unwrap(),
        s.f64("amplitude_max_rel_error").unwrap(),
        s.f64("heat_balance_rel_error").unwrap(),
    );
    eprintln!(
        "{label}: {} steps, decay rate {:.5} (exact {:.5}, rel error {rate_err:.2e}), max amplitude error {amp_err:.2e}, |dE_tot|/|dE_mag| {heat:.2e}",
        s.json["steps"],
        s.f64("decay_rate").unwrap(),
        s.f64("decay_rate_exact").unwrap()
    );
    assert!(
        amp_err < 0.01,
        "{label}: amplitude off exp(-eta k^2 t) by {amp_err:.2e}"
    );
    assert!(rate_err < 0.01, "{label}: decay rate off by {rate_err:.2e}");
    assert!(
        heat < 1e-3,
        "{label}: heat gained differs from field energy lost by {heat:.2e}"
    );
}

#[test]
fn sinusoidal_field_decays_at_eta_k_squared_with_and_without_super_steps() {
    let explicit = run("ohmic_decay", &[]);
    check_decay(&explicit, "explicit");
    let sts = run("ohmic_decay", &["Physics.OhmicSTS=true"]);
    check_decay(&sts, "super-steps");
    // The super-steps let the MHD step lead: the step count falls by > 3.
    let (n_exp, n_sts) = (
        explicit.json["steps"].as_u64().unwrap(),
        sts.json["steps"].as_u64().unwrap(),
    );
    assert!(
        n_exp > 3 * n_sts,
        "steps: explicit {n_exp}, super-steps {n_sts}"
    );
}

#[test]
fn resistivity_switched_on_in_the_blast_wave_dissipates_field_into_heat() {
    let base = ["Mode.NParticles=32", "Time.TEnd=0.005"];
    let energies = |sets: &[&str]| {
        let (sim, s) = run_keeping_state("mhd_blast", sets);
        let r = sim.world().resource::<EnergyReport>();
        (
            r.e_mag,
            r.e_th,
            s.f64("energy_rel_error").unwrap(),
            s.json["n_negative"].clone(),
        )
    };
    let (mag_ideal, th_ideal, err_ideal, _) = energies(&base);
    let mut sets = base.to_vec();
    sets.extend(["Physics.Ohmic=true", "Physics.OhmicEta=0.01"]);
    let (mag, th, err, negative) = energies(&sets);
    eprintln!(
        "blast at t = 0.005: E_mag {mag_ideal:.6} ideal, {mag:.6} resistive; E_th {th_ideal:.6}, {th:.6}; energy error {err_ideal:.2e}, {err:.2e}"
    );
    assert!(
        mag < mag_ideal && th > th_ideal,
        "no dissipation of field into heat"
    );
    assert!(err < 1e-3, "energy error with resistivity {err:.2e}");
    assert_eq!(negative, 0);
}

#[test]
fn super_steps_refuse_individual_time_steps_naming_the_keys() {
    let p = spmhd_problems::find("ohmic_decay").unwrap();
    let params = spmhd_tests::params(
        "ohmic_decay",
        &["Time.IndividualTimeSteps=true", "Physics.OhmicSTS=true"],
    );
    let err = spmhd_problems::simulation(p, params)
        .initialise()
        .unwrap_err();
    let msg = err.to_string();
    assert!(
        msg.contains("Physics.OhmicSTS") && msg.contains("Time.IndividualTimeSteps"),
        "{msg}"
    );
}

#[test]
fn resistivity_with_individual_time_steps_keeps_the_energy_balance() {
    // The blast's steps span several bins: the pair kicks must still return
    // the field's energy as heat.
    let sets = [
        "Mode.NParticles=32",
        "Time.TEnd=0.005",
        "Time.IndividualTimeSteps=true",
        "Physics.Ohmic=true",
        "Physics.OhmicEta=0.01",
    ];
    let ideal = run("mhd_blast", &sets[..3]);
    let resistive = run("mhd_blast", &sets);
    let (e0, e1) = (
        ideal.f64("energy_rel_error").unwrap(),
        resistive.f64("energy_rel_error").unwrap(),
    );
    eprintln!("blast, individual steps: energy error ideal {e0:.2e}, resistive {e1:.2e}");
    assert!(
        e1 < 1e-3 && e1 < 2.0 * e0 + 1e-6,
        "energy error {e1:.2e} against {e0:.2e} ideal"
    );
    assert_eq!(resistive.json["n_negative"], 0);
}

#[test]
fn every_lattice_problem_runs_with_resistivity_switched_on() {
    for (problem, n) in [
        ("mhd_alfven", "16"),
        ("mhd_ot", "32"),
        ("mhd_kh", "32"),
        ("mhd_rt", "32"),
        ("mhd_box", "16"),
    ] {
        let sets = [
            &format!("Mode.NParticles={n}")[..],
            "Mode.RelaxationSteps=0",
            "Time.TEnd=0.01",
            "Physics.Ohmic=true",
            "Physics.OhmicEta=0.001",
        ];
        let s = run(problem, &sets);
        let err = s.f64("energy_rel_error").unwrap();
        eprintln!(
            "{problem}: {} steps, energy error {err:.2e}",
            s.json["steps"]
        );
        assert_eq!(s.json["n_negative"], 0, "{problem}");
        assert!(err < 1e-3, "{problem}: energy error {err:.2e}");
    }
}
