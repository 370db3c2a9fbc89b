//! Helpers shared by the integration tests: build, run and inspect problems in
//! memory (no files written).

use spmhd_engine::params::Params;
use spmhd_engine::prelude::*;

/// The effective parameters of `problem` with `Section.Key=VALUE` overrides.
pub fn params(problem: &str, sets: &[&str]) -> Params {
    let p = spmhd_problems::find(problem).unwrap_or_else(|| panic!("no problem {problem}"));
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    spmhd_problems::schema_for(p)
        .resolve(None, &sets)
        .expect("valid parameters")
}

/// A simulation of `problem`, set up and with its first rates evaluated.
pub fn initialised(problem: &str, sets: &[&str]) -> Simulation {
    let p = spmhd_problems::find(problem).unwrap();
    let mut sim = spmhd_problems::simulation(p, params(problem, sets));
    sim.initialise().expect("setup succeeds");
    sim
}

/// Runs `problem` to TEnd in memory.
pub fn run(problem: &str, sets: &[&str]) -> RunSummary {
    run_keeping_state(problem, sets).1
}

/// Runs `problem` to TEnd in memory and keeps the simulation for inspection.
pub fn run_keeping_state(problem: &str, sets: &[&str]) -> (Simulation, RunSummary) {
    let p = spmhd_problems::find(problem).unwrap();
    let mut sim = spmhd_problems::simulation(p, params(problem, sets));
    let s = sim.run(Output::None, &mut Silent).expect("run succeeds");
    (sim, s)
}

/// Runs `problem` on a pool of `threads` workers.
pub fn run_on_threads(problem: &str, sets: &[&str], threads: usize) -> RunSummary {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    pool.install(|| run(problem, sets))
}

/// (Σ m v, Σ m |v|) over all particles.
pub fn momentum(sim: &mut Simulation) -> (DVec3, f64) {
    let world = sim.world_mut();
    let mut q = world.query::<(&Mass, &Velocity)>();
    q.iter(world).fold((DVec3::ZERO, 0.0), |(p, a), (m, v)| {
        (p + m.0 * v.0, a + m.0 * v.0.length())
    })
}

/// Densities of all particles.
pub fn densities(sim: &mut Simulation) -> Vec<f64> {
    let world = sim.world_mut();
    let mut q = world.query::<&Density>();
    q.iter(world).map(|d| d.0).collect()
}

/// Steps `problem` to TEnd in memory and returns (t, E_kin_y) after every step
/// (t = 0 first) and the simulation.
pub fn kinetic_y_series(problem: &str, sets: &[&str]) -> (Vec<(f64, f64)>, Simulation) {
    let mut sim = initialised(problem, sets);
    let t_end = sim.world().resource::<Params>().f64("Time", "TEnd");
    let mut series = vec![(0.0, sim.world().resource::<EnergyReport>().e_kin_y)];
    loop {
        let t = sim.world().resource::<SimClock>().t;
        if t >= t_end {
            break;
        }
        let dt = sim.world().resource::<TimestepLimit>().get().min(t_end - t);
        sim.step(dt);
        let r = sim.world().resource::<EnergyReport>();
        assert!(
            r.is_finite(),
            "{problem}: state became non-finite at t = {t}"
        );
        series.push((t + dt, r.e_kin_y));
    }
    (series, sim)
}

/// Largest |v| of the fluid (non-frozen) particles.
pub fn max_speed(sim: &mut Simulation) -> f64 {
    let world = sim.world_mut();
    let mut q = world.query_filtered::<&Velocity, Without<Frozen>>();
    q.iter(world).map(|v| v.0.length()).fold(0.0, f64::max)
}
