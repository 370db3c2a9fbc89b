//! The Brio–Wu shock tube (`mhd_shock_tube`) against the Athena++ solution at
//! 4096 cells (`docs/reference/athena/brio_wu`): the plateau between the slow
//! shock and the fast rarefaction on the light side, where a grid code has
//! ρ 0.1170 and v_x −0.240.
//!
//! The seed's induction equation is the Powell-like difference form. It misses
//! the B_y jump at the slow shock, and the plateau moves 20% too fast. The
//! conservative form (`Hydro.ConservativeInduction`) mends most of that (see
//! the scheme notes). Either way the plateau lies on the fast rarefaction
//! from the light gas: v_x and B_y are what that simple wave has at the
//! plateau's density, so the v_x error is a density error amplified ~15×.

use spmhd_tests::run;

const REF_RHO: f64 = 0.1170;
const REF_VX: f64 = -0.2397;

fn plateau(conservative: bool) -> (f64, f64) {
    let s = run(
        "mhd_shock_tube",
        &[
            "Mode.NParticles=400",
            &format!("Hydro.ConservativeInduction={conservative}"),
        ],
    );
    let (rho, vx) = (s.f64("plateau_rho").unwrap(), s.f64("plateau_vx").unwrap());
    // The plateau is the state the fast rarefaction from the light gas has
    // at that density: its v_x error is its density error, amplified ~15×.
    let (vx_fan, by, by_fan) = (
        s.f64("plateau_vx_fan").unwrap(),
        s.f64("plateau_by").unwrap(),
        s.f64("plateau_by_fan").unwrap(),
    );
    eprintln!("rho {rho:.5} vx {vx:.4} (fan {vx_fan:.4}) By {by:.4} (fan {by_fan:.4})");
    assert!(
        (vx / vx_fan - 1.0).abs() < 0.03,
        "v_x {vx:.4} against the fan's {vx_fan:.4}"
    );
    assert!(
        (by / by_fan - 1.0).abs() < 0.003,
        "B_y {by:.4} against the fan's {by_fan:.4}"
    );
    (rho, vx)
}

#[test]
fn the_conservative_induction_brings_the_plateau_closer_to_the_grid_code() {
    let (rho_seed, vx_seed) = plateau(false);
    let (rho_cons, vx_cons) = plateau(true);
    eprintln!(
        "400 x 6 plateau: seed form rho {rho_seed:.4} vx {vx_seed:.4}, conservative rho {rho_cons:.4} vx {vx_cons:.4}"
    );
    // The density is close either way: the fast rarefaction maps a 1% density
    // error onto a 16% velocity error (c_f ≈ 3.7).
    for rho in [rho_seed, rho_cons] {
        assert!((rho / REF_RHO - 1.0).abs() < 0.02, "plateau rho {rho:.4}");
    }
    let (err_seed, err_cons) = ((vx_seed - REF_VX).abs(), (vx_cons - REF_VX).abs());
    assert!(
        err_seed < 0.3 * REF_VX.abs(),
        "seed form's plateau v_x {vx_seed:.4}"
    );
    // Measured at 400 × 6: −0.282 against −0.214 (errors 0.042 and 0.026); at
    // 800 × 12 −0.278 against −0.254.
    assert!(
        err_cons < 0.7 * err_seed,
        "conservative plateau v_x {vx_cons:.4} against the seed form's {vx_seed:.4} (reference {REF_VX})"
    );
}
