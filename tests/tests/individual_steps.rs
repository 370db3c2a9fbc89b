//! Hierarchical individual time steps (`Time.IndividualTimeSteps`) on a small
//! Sedov-like blast, where the hot centre needs steps ~100× shorter than the
//! cold gas: conservation, agreement with the global step, the neighbour
//! limiter, and independence of the thread count.

use spmhd_engine::prelude::*;
use spmhd_physics::integrator::individual::TimeBin;
use spmhd_tests::{momentum, run_keeping_state, run_on_threads};

/// A pressure contrast of 1e4 : 1 (with `Hydro.HeatSplit = "equal"` it needs
/// `Hydro.NegativePressure = "warn"`: thousands of particle-steps go to u < 0).
const BLAST: [&str; 6] = [
    "Mode.NParticles=32",
    "Problem.InitialFieldStrength=0.1",
    "Problem.PressureHot=1e4",
    "Hydro.FacSrcTermDivB=0",
    "Time.TEnd=0.002",
    "IO.OutputFileNumber=2",
];

fn blast(individual: bool) -> (Simulation, RunSummary) {
    let mut sets = BLAST.to_vec();
    sets.push(if individual {
        "Time.IndividualTimeSteps=true"
    } else {
        "Time.IndividualTimeSteps=false"
    });
    run_keeping_state("mhd_blast", &sets)
}

/// Densities ordered by particle id.
fn densities_by_id(sim: &mut Simulation) -> Vec<f64> {
    let world = sim.world_mut();
    let mut q = world.query::<(&ParticleId, &Density)>();
    let mut v: Vec<(u64, f64)> = q.iter(world).map(|(id, d)| (id.0, d.0)).collect();
    v.sort_by_key(|p| p.0);
    v.into_iter().map(|p| p.1).collect()
}

#[test]
fn individual_steps_conserve_momentum_and_agree_with_the_global_step() {
    let (mut global, g) = blast(false);
    let (mut indiv, s) = blast(true);
    let updates = |s: &RunSummary| s.json["particle_updates"].as_u64().unwrap();

    // Pairwise kicks with weights shared by both particles: momentum to round-off.
    let (_, scale) = momentum(&mut indiv);
    let dp = s.f64("momentum_abs_error").unwrap();
    assert!(dp < 1e-13 * scale, "|ΔP| = {dp:.3e}, Σm|v| = {scale:.3e}");

    // The steps really differ: far fewer force evaluations than the global step.
    assert!(
        updates(&s) * 2 < updates(&g),
        "updates: individual {} vs global {}",
        updates(&s),
        updates(&g)
    );

    // Energy: within a few times the global scheme's time-integration error.
    let (e_i, e_g) = (
        s.f64("energy_rel_error").unwrap(),
        g.f64("energy_rel_error").unwrap(),
    );
    assert!(
        e_i.abs() < 1e-3 && e_i.abs() < 10.0 * e_g.abs().max(1e-6),
        "energy error: individual {e_i:.3e}, global {e_g:.3e}"
    );

    // The same flow: densities particle by particle within a few per cent (L1).
    let (rg, ri) = (densities_by_id(&mut global), densities_by_id(&mut indiv));
    let l1: f64 =
        rg.iter().zip(&ri).map(|(a, b)| (a - b).abs()).sum::<f64>() / rg.iter().sum::<f64>();
    eprintln!(
        "updates {} vs {}, energy error {e_i:.3e} vs {e_g:.3e}, |ΔP| {dp:.3e}, L1(ρ) {l1:.3e}",
        updates(&s),
        updates(&g)
    );
    assert!(l1 < 0.03, "L1 density difference {l1:.3e}");
}

#[test]
fn neighbour_steps_stay_within_a_factor_four() {
    let mut sets = BLAST.to_vec();
    sets.push("Time.IndividualTimeSteps=true");
    let mut sim = spmhd_tests::initialised("mhd_blast", &sets);
    let mut widest = 0;
    for _ in 0..60 {
        let dt = sim.world().resource::<TimestepLimit>().get();
        sim.step(dt);
        let world = sim.world_mut();
        let arr = world.resource::<ParticleArrays>();
        let entities = arr.entity.clone();
        let rated = arr.rated.clone();
        let pairs: Vec<(usize, usize)> = (0..arr.len())
            .filter(|&i| rated[i])
            .flat_map(|i| arr.pairs.range(i).map(move |k| (i, k)))
            .map(|(i, k)| (i, arr.pairs.neighbours[k] as usize))
            .collect();
        let bins: Vec<u32> = entities
            .iter()
            .map(|&e| world.get::<TimeBin>(e).unwrap().bin)
            .collect();
        widest = widest.max(bins.iter().max().unwrap() - bins.iter().min().unwrap());
        for (i, j) in pairs {
            assert!(
                bins[i].abs_diff(bins[j]) <= 2,
                "active particle in bin {} next to one in bin {}",
                bins[i],
                bins[j]
            );
        }
    }
    // The check can fail: the blast does spread the steps over several bins.
    assert!(widest >= 4, "bins spread over only {widest} levels");
}

#[test]
fn individual_steps_do_not_depend_on_the_thread_count() {
    let mut sets = BLAST.to_vec();
    sets.push("Time.IndividualTimeSteps=true");
    let a = run_on_threads("mhd_blast", &sets, 1);
    let b = run_on_threads("mhd_blast", &sets, 2);
    assert!(a.json["steps"].as_u64().unwrap() > 20);
    assert_eq!(a.json["final_state_hash"], b.json["final_state_hash"]);
}

/// Σ ½ m v_y² of the fluid.
fn kinetic_energy_y(sim: &mut Simulation) -> f64 {
    let world = sim.world_mut();
    let mut q = world.query_filtered::<(&Mass, &Velocity), Without<Frozen>>();
    q.iter(world).map(|(m, v)| 0.5 * m.0 * v.0.y * v.0.y).sum()
}

/// Walls (boundary particles) with individual steps: they take no steps, but
/// their density is solved at every evaluation, so the fluid next to them
/// feels their pressure from the first one (their ρ was never solved before,
/// and the run stopped at its first evaluation).
#[test]
fn individual_steps_run_between_walls_and_agree_with_the_global_step() {
    let rt = |individual: &str| {
        run_keeping_state(
            "mhd_rt",
            &[
                "Mode.NParticles=32",
                "Time.TEnd=0.5",
                &format!("Time.IndividualTimeSteps={individual}"),
            ],
        )
    };
    let (mut global, g) = rt("false");
    let (mut indiv, s) = rt("true");
    let e = s.f64("energy_rel_error").unwrap();
    assert!(e.abs() < 1e-3, "energy error {e:.3e}");
    let (kg, ki) = (kinetic_energy_y(&mut global), kinetic_energy_y(&mut indiv));
    eprintln!(
        "E_kin_y global {kg:.6e}, individual {ki:.6e}; energy error {e:.3e} against {:.3e}",
        g.f64("energy_rel_error").unwrap()
    );
    assert!(
        kg > 0.0 && (ki / kg - 1.0).abs() < 0.01,
        "E_kin_y {kg:.6e} against {ki:.6e}"
    );
}
