//! The circularly polarised Alfvén wave (seed §2.2.1) against its exact solution.

use spmhd_tests::run;

#[test]
fn error_falls_at_second_order_and_energy_is_conserved() {
    let mut prev: Option<(f64, f64)> = None;
    for n in [16.0, 32.0, 64.0] {
        let s = run("mhd_alfven", &[&format!("Mode.NParticles={n}")]);
        let e = s.f64("l1_error_bz").unwrap();
        let de = s.f64("energy_rel_error").unwrap();
        assert!(de < 1e-3, "N = {n}: energy error {de:.3e}");
        if let Some((pn, pe)) = prev {
            let order = (pe / e).ln() / (n / pn).ln();
            assert!(
                order >= 1.5,
                "order between {pn} and {n}: {order:.2} ({pe:.3e} -> {e:.3e})"
            );
        }
        prev = Some((n, e));
    }
    let (_, e64) = prev.unwrap();
    assert!(e64 <= 2.0e-3, "l1_error_bz at N = 64: {e64:.3e}");
}

#[test]
fn momentum_is_conserved_to_round_off_without_the_borve_term() {
    let s = run(
        "mhd_alfven",
        &["Mode.NParticles=32", "Hydro.FacSrcTermDivB=0"],
    );
    let dp = s.f64("momentum_abs_error").unwrap();
    assert!(dp <= 1e-10, "momentum_abs_error {dp:.3e}");
}

#[test]
fn wave_stays_stable_for_four_periods() {
    // The seed's total-energy form, which gives each particle its own side of the
    // pair energy flux, blew up here at t = 3.69 (u went negative); the pairwise
    // split of the dissipated energy must keep the state close to the wave.
    let (mut sim, s) =
        spmhd_tests::run_keeping_state("mhd_alfven", &["Mode.NParticles=32", "Time.TEnd=4"]);
    let rho = spmhd_tests::densities(&mut sim);
    let spread = rho.iter().map(|r| (r - 1.0).abs()).fold(0.0, f64::max);
    assert!(
        spread < 5e-3,
        "max |rho - 1| = {spread:.3e} after 4 periods"
    );
    assert!(s.f64("energy_rel_error").unwrap() < 1e-4);
    assert!(
        s.f64("dt_min_over_dt_first").unwrap() > 0.5,
        "time step collapsed"
    );
}
