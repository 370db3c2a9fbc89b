//! Kelvin–Helmholtz and Rayleigh–Taylor at low resolution: growth below the
//! critical field, none above it (seed §2.2.4–2.2.5; B_crit ≈ 0.577 for KH,
//! 0.0997 for RT), and a hydrostatic atmosphere that stays at rest.

use spmhd_tests::{kinetic_y_series, max_speed};
use spmhd_tools::commands::growth::{Window, fit_growth};
use spmhd_tools::commands::scan::athena_history;

/// E_kin_y(0), the largest E_kin_y after `t_from`, and E_kin_y at the end.
fn summary(series: &[(f64, f64)], t_from: f64) -> (f64, f64, f64) {
    let e0 = series[0].1;
    let late = series
        .iter()
        .filter(|p| p.0 >= t_from)
        .map(|p| p.1)
        .fold(0.0, f64::max);
    (e0, late, series.last().unwrap().1)
}

#[test]
fn kelvin_helmholtz_grows_without_field_and_not_above_b_crit() {
    // After the first 0.3 (the initial perturbation is no eigenmode) B0 = 0 must
    // have grown; B0 = 0.8 must have decayed below its start by t = 1, with no
    // transient above Athena++'s at B0 = 0.6 (1.25 E_kin_y(0)). Undamped particle
    // noise on the sheets (BalsaraFloor = 0) reaches 2.2 E_kin_y(0) at N = 48.
    // The stable case runs at N = 64: with the transverse floor at its default
    // 0.1 the noise at N = 48 still reaches 1.27 E_kin_y(0) after t = 0.3 (1.04 with
    // 0.25, which costs growth at every B0 > 0); at N = 64 it stays below 1.
    let (grow, _) = kinetic_y_series(
        "mhd_kh",
        &[
            "Mode.NParticles=48",
            "Time.TEnd=1",
            "Problem.InitialFieldStrength=0",
        ],
    );
    let (e0, late, _) = summary(&grow, 0.3);
    assert!(
        late > 1.5 * e0,
        "B0 = 0: max E_kin_y after t = 0.3 is {:.2} E_kin_y(0)",
        late / e0
    );
    let (stable, _) = kinetic_y_series(
        "mhd_kh",
        &[
            "Mode.NParticles=64",
            "Time.TEnd=1",
            "Problem.InitialFieldStrength=0.8",
        ],
    );
    let (e0, late, end) = summary(&stable, 0.3);
    assert!(
        end < e0,
        "B0 = 0.8: E_kin_y(1) = {:.2} E_kin_y(0)",
        end / e0
    );
    assert!(
        late < 1.25 * e0,
        "B0 = 0.8: E_kin_y after t = 0.3 reached {:.2} E_kin_y(0)",
        late / e0
    );
}

#[test]
fn relaxation_removes_the_start_up_noise_of_the_kh_sheets() {
    // No seeded mode and no field: all E_kin_y is noise from the lattice join.
    let noise = |relax: &str| {
        let (series, _) = kinetic_y_series(
            "mhd_kh",
            &[
                "Mode.NParticles=32",
                "Time.TEnd=0.1",
                "Problem.InitialFieldStrength=0",
                "Problem.PerturbationAmplitude=0",
                relax,
            ],
        );
        summary(&series, 0.0).1
    };
    let (raw, relaxed) = (
        noise("Mode.RelaxationSteps=0"),
        noise("Mode.RelaxationSteps=300"),
    );
    assert!(
        relaxed < 0.3 * raw,
        "max E_kin_y to t = 0.1: {relaxed:.3e} relaxed, {raw:.3e} not"
    );
}

#[test]
fn rayleigh_taylor_atmosphere_stays_at_rest() {
    let (_, mut sim) = kinetic_y_series(
        "mhd_rt",
        &[
            "Mode.NParticles=64",
            "Time.TEnd=1",
            "Problem.PerturbationVelocity=0",
        ],
    );
    let v = max_speed(&mut sim);
    assert!(v <= 1e-3, "max |v| at t = 1 is {v:.3e}");
}

#[test]
fn rayleigh_taylor_grows_without_field_and_not_above_b_crit() {
    let (grow, _) = kinetic_y_series(
        "mhd_rt",
        &[
            "Mode.NParticles=64",
            "Time.TEnd=3",
            "Problem.InitialFieldStrength=0",
        ],
    );
    let (e0, _, end) = summary(&grow, 0.0);
    assert!(
        end > 2.0 * e0,
        "B0 = 0: E_kin_y(3) = {:.2} E_kin_y(0)",
        end / e0
    );
    // The rate over t = 0.5–1.5 against Athena++'s on the same set-up (64 × 256
    // cells; ours 16 × 64 particles). Measured 1.02 against 1.044; the seed's
    // scheme (η = 1.2, no low-Mach correction) gives 0.27 here.
    let window = Window(0.5, 1.5);
    let (t, e): (Vec<f64>, Vec<f64>) = grow.iter().copied().unzip();
    let ours = fit_growth(&t, &e, window).unwrap().0;
    let hst = concat!(env!("CARGO_MANIFEST_DIR"), "/data/athena/rt_B0.0.hst");
    let (ta, ea) = athena_history(std::path::Path::new(hst)).expect("the Athena++ history");
    let athena = fit_growth(&ta, &ea, window).unwrap().0;
    assert!(
        (ours / athena - 1.0).abs() < 0.15,
        "B0 = 0: Γ = {ours:.3} over t = 0.5–1.5, Athena++ {athena:.3}"
    );
    for (b0, t_end) in [("0.3", "3"), ("0.1", "2.5")] {
        // B0 = 0.1 is just above B_crit: field-line tension alone holds it, as long
        // as the scheme does not reconnect the bent field (the cleaning's raw-jump
        // ψ* did: 3.3 E_kin_y(0) by t = 2.5; measured 0.9987 now, the first step's).
        let (stable, _) = kinetic_y_series(
            "mhd_rt",
            &[
                "Mode.NParticles=64",
                &format!("Time.TEnd={t_end}"),
                &format!("Problem.InitialFieldStrength={b0}"),
            ],
        );
        let (e0, late, _) = summary(&stable, 1e-9);
        assert!(
            late <= e0,
            "B0 = {b0}: E_kin_y reached {:.2} E_kin_y(0)",
            late / e0
        );
    }
}
