//! The seed's hard 2-D cases at low resolution: they must reach TEnd without a
//! negative pressure or density, a collapsing time step, or a runaway ∇·B.

use spmhd_tests::run;

#[test]
fn orszag_tang_reaches_t_half_cleanly() {
    let s = run("mhd_ot", &["Mode.NParticles=64"]);
    assert!((s.f64("t_end").unwrap() - 0.5).abs() < 1e-12);
    assert_eq!(s.json["n_negative"], 0, "negative pressure or density");
    let divb = s.f64("divb_mean").unwrap();
    assert!(divb <= 1e-2, "divb_mean {divb:.3e}");
}

#[test]
fn strong_field_blast_reaches_its_end_without_collapse() {
    let s = run("mhd_blast", &["Mode.NParticles=64"]);
    assert!((s.f64("t_end").unwrap() - 0.02).abs() < 1e-12);
    assert_eq!(s.json["n_negative"], 0, "negative pressure or density");
    let ratio = s.f64("dt_min_over_dt_first").unwrap();
    assert!(ratio >= 0.05, "dt_min/dt_first = {ratio:.3}");
    let divb = s.f64("divb_mean").unwrap();
    assert!(divb <= 1e-2, "divb_mean {divb:.3e}");
}

/// A pressure jump of 10⁴ : 1 at the edge of the hot disc (the bench's
/// Sedov-like blast at 32²): no particle may reach P < 0, with either
/// integrator. With `Hydro.HeatSplit = "equal"` (half of each pair's
/// dissipation to each side) 4 464 and 5 436 particle-steps do.
#[test]
fn a_pressure_jump_of_ten_thousand_leaves_no_negative_pressure() {
    for individual in ["false", "true"] {
        let steps = format!("Time.IndividualTimeSteps={individual}");
        let s = run(
            "mhd_blast",
            &[
                "Mode.NParticles=32",
                "Problem.InitialFieldStrength=0.1",
                "Problem.PressureHot=1e4",
                "Hydro.NegativePressure=warn",
                "Time.TEnd=0.002",
                &steps,
            ],
        );
        assert_eq!(
            s.json["n_negative"], 0,
            "{steps}: particle-steps with P < 0"
        );
    }
}

/// The MHD rotor at 64² (ρ 10 : 1 with a sharp edge, not the default taper,
/// rim speed 2) to its end, t = 0.15: no negative pressure, ∇·B kept small.
#[test]
fn the_rotor_reaches_its_end_cleanly() {
    let s = run(
        "mhd_rotor",
        &["Mode.NParticles=64", "Problem.TaperRadius=0"],
    );
    assert!((s.f64("t_end").unwrap() - 0.15).abs() < 1e-12);
    assert_eq!(s.json["n_negative"], 0, "negative pressure or density");
    let divb = s.f64("divb_mean").unwrap();
    assert!(divb <= 1e-2, "divb_mean {divb:.3e}");
}
