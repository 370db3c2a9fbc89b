//! Conservation on a randomly perturbed periodic MHD box: the pairwise
//! exchanges are antisymmetric, so without the (non-conservative) Børve term
//! total momentum is conserved to round-off.

use spmhd_engine::prelude::*;
use spmhd_tests::{initialised, momentum};

const PERTURBED: [&str; 4] = [
    "Problem.PositionJitter=0.2",
    "Problem.VelocityPerturbation=0.3",
    "Problem.FieldPerturbation=0.3",
    "Problem.Seed=7",
];

fn momentum_drift(dim: &str, kernel: &str, xi: &str, steps: usize) -> (f64, f64) {
    momentum_drift_with(&[dim, kernel, xi], steps)
}

fn momentum_drift_with(extra: &[&str], steps: usize) -> (f64, f64) {
    let mut sets = vec!["Mode.NParticles=12"];
    sets.extend(extra);
    sets.extend(PERTURBED);
    let mut sim = initialised("mhd_box", &sets);
    let (p0, scale) = momentum(&mut sim);
    for _ in 0..steps {
        let dt = sim.world().resource::<TimestepLimit>().get();
        sim.step(dt);
    }
    let (p1, _) = momentum(&mut sim);
    ((p1 - p0).length(), scale)
}

#[test]
fn momentum_is_conserved_to_round_off_without_the_borve_term() {
    for (dim, kernel) in [
        ("Problem.Dim=2", "Hydro.SelectKernelType=5"),
        ("Problem.Dim=3", "Hydro.SelectKernelType=1"),
    ] {
        let (dp, scale) = momentum_drift(dim, kernel, "Hydro.FacSrcTermDivB=0", 50);
        // 50 steps of N ~ 1e3 particles: a few hundred ulps of Σ m|v|.
        assert!(
            dp < 1e-13 * scale,
            "{dim}: |ΔP| = {dp:.3e} with Σm|v| = {scale:.3e}"
        );
    }
}

#[test]
fn interpolated_volume_conserves_momentum_to_round_off() {
    // V²_ij is the same number seen from either particle of the pair.
    let (dp, scale) = momentum_drift_with(
        &[
            "Problem.Dim=2",
            "Hydro.FacSrcTermDivB=0",
            "Hydro.InterpolatedVolume=true",
        ],
        50,
    );
    assert!(
        dp < 1e-13 * scale,
        "|ΔP| = {dp:.3e} with Σm|v| = {scale:.3e}"
    );
}

#[test]
fn borve_term_breaks_momentum_conservation_measurably() {
    // The check above can fail: with ξ = 0.5 the same run loses momentum
    // conservation by many orders of magnitude.
    let (dp, scale) = momentum_drift(
        "Problem.Dim=2",
        "Hydro.SelectKernelType=5",
        "Hydro.FacSrcTermDivB=0.5",
        50,
    );
    assert!(dp > 1e-8 * scale, "|ΔP| = {dp:.3e}");
}

fn energy_error(cfl: &str, extra: &[&str]) -> (f64, u64) {
    let mut sets = vec![
        "Mode.NParticles=16",
        "Time.TEnd=0.2",
        "Hydro.FacSrcTermDivB=0",
        cfl,
    ];
    sets.extend(PERTURBED);
    sets.extend(extra);
    let s = spmhd_tests::run("mhd_box", &sets);
    (
        s.f64("energy_rel_error").unwrap(),
        s.json["steps"].as_u64().unwrap(),
    )
}

#[test]
fn energy_error_is_time_integration_error_only() {
    // With the cleaning's removal booked as E_cleaned and ξ = 0 the semi-discrete
    // equations conserve E_tot, so its error must fall with the step like dt^p,
    // p near 2 (kick–drift–kick); a semi-discrete leak would make it plateau.
    // Measured: 5.04e-5 -> 5.11e-6 over 65 -> 243 steps, p = 1.74; with
    // InterpolatedVolume's compression work left on 1/ρ² weights (a leak) p = 1.35.
    assert_energy_error_converges(&[]);
}

#[test]
fn interpolated_volume_keeps_energy_conserved_by_the_semi_discrete_equations() {
    // V²_ij replaces 1/ρ² in the pressure force, its work and the compression
    // work together (and leaves the magnetic terms alone); a mismatch between
    // them would leave a semi-discrete leak on this jittered box, whose
    // densities vary from particle to particle.
    assert_energy_error_converges(&["Hydro.InterpolatedVolume=true"]);
}

fn assert_energy_error_converges(extra: &[&str]) {
    let (e_coarse, n_coarse) = energy_error("Hydro.CFL=0.2", extra);
    let (e_fine, n_fine) = energy_error("Hydro.CFL=0.05", extra);
    let order = (e_coarse / e_fine).ln() / (n_fine as f64 / n_coarse as f64).ln();
    assert!(e_coarse < 1e-3, "{extra:?}: energy error {e_coarse:.3e}");
    assert!(
        order > 1.6,
        "{extra:?}: energy error {e_coarse:.3e} -> {e_fine:.3e} over {n_coarse} -> {n_fine} steps: order {order:.2}"
    );
}

/// (relative energy error, largest u) of a short KH run with conductivity α_u.
fn conducted_kh(alpha_u: &str) -> (f64, f64) {
    let (mut sim, s) = spmhd_tests::run_keeping_state(
        "mhd_kh",
        &[
            "Mode.NParticles=24",
            "Time.TEnd=0.05",
            "Problem.InitialFieldStrength=0",
            alpha_u,
        ],
    );
    let world = sim.world_mut();
    let mut q = world.query::<&InternalEnergy>();
    let u_max = q.iter(world).map(|u| u.0).fold(0.0, f64::max);
    (s.f64("energy_rel_error").unwrap(), u_max)
}

#[test]
fn thermal_conductivity_moves_heat_across_the_contact_and_conserves_energy() {
    // The KH sheets separate u = 3.75 (light gas) from 1.875 (dense) at one P.
    // A strong conductivity must carry heat into the dense gas (the hottest
    // particles cool measurably) while the pair terms, antisymmetric, leave
    // the total energy to the time integration (~1e-7 here with or without).
    let (e_off, u_off) = conducted_kh("Hydro.ThermalConductivity=0");
    let (e_on, u_on) = conducted_kh("Hydro.ThermalConductivity=20");
    assert!(u_on < u_off - 0.05, "u_max {u_off:.4} -> {u_on:.4}");
    assert!(
        e_off < 1e-6 && e_on < 1e-6,
        "energy errors {e_off:.2e}, {e_on:.2e}"
    );
}

#[test]
fn the_upwind_heat_split_leaks_no_energy_into_walls() {
    // A wall particle does not integrate its u, and beside it the interface
    // velocity v* is not zero at rest (its hydrostatic pressure is not
    // reconstructed), so an upwind share of the pair's heat would heat or cool
    // the gas along the wall. Pairs with a wall particle keep equal shares.
    // Measured (RT, 16 × 64, t = 0.1): 3.3e-6 with equal shares everywhere,
    // 3.3e-6 with the upwind split, 2.3e-5 with it at the walls too.
    let error = |split: &str| {
        let set = format!("Hydro.HeatSplit={split}");
        let s = spmhd_tests::run("mhd_rt", &["Mode.NParticles=16", "Time.TEnd=0.1", &set]);
        s.f64("energy_rel_error").unwrap().abs()
    };
    let (upwind, equal) = (error("upwind"), error("equal"));
    assert!(
        upwind < 1.5 * equal,
        "energy error {upwind:.3e} with the upwind split, {equal:.3e} with equal shares"
    );
}

/// Σ m B/ρ, the particles' magnetic flux content, after `steps` steps of the
/// perturbed 2-D box, relative to its start (and Σ m|B|/ρ for scale).
fn flux_content_drift(extra: &str, steps: usize) -> f64 {
    let mut sets = vec!["Mode.NParticles=12", "Problem.Dim=2", extra];
    sets.extend(PERTURBED);
    let mut sim = initialised("mhd_box", &sets);
    let content = |sim: &mut Simulation| {
        let world = sim.world_mut();
        let mut q = world.query::<(&Mass, &Density, &MagneticField)>();
        q.iter(world)
            .fold((DVec3::ZERO, 0.0), |(f, s), (m, rho, b)| {
                (f + (m.0 / rho.0) * b.0, s + (m.0 / rho.0) * b.0.length())
            })
    };
    let (f0, scale) = content(&mut sim);
    for _ in 0..steps {
        let dt = sim.world().resource::<TimestepLimit>().get();
        sim.step(dt);
    }
    let (f1, _) = content(&mut sim);
    (f1 - f0).length() / scale
}

#[test]
fn the_conservative_induction_keeps_the_flux_content_that_the_seed_form_makes() {
    // The conservative form's pair terms are antisymmetric: Σ m B/ρ moves only
    // through the time integration (B is advanced with dρ/dt from the
    // continuity sum, not with the re-solved ρ). The seed's form adds
    // −v_i (∇·B)_i per particle, which the disordered box makes nonzero.
    let seed = flux_content_drift("Hydro.ConservativeInduction=false", 50);
    let conservative = flux_content_drift("Hydro.ConservativeInduction=true", 50);
    eprintln!("relative drift of Σ m B/ρ: seed form {seed:.3e}, conservative {conservative:.3e}");
    assert!(
        conservative < 0.1 * seed,
        "conservative {conservative:.3e} against the seed form's {seed:.3e}"
    );
}
