//! A run spread over several ranks — here threads of one process, each with
//! its own world, talking through `ThreadRanks` — gives bitwise the state of
//! one process: every own particle sees its halo with the owners' values and
//! sums over its neighbours in one process's order.

use glam::DVec3;
use spmhd_engine::prelude::*;
use spmhd_engine::ranks::Ranks;
use spmhd_engine::ranks::threads::ThreadRanks;
use spmhd_physics::integrator::ActiveSet;
use spmhd_tests::params;

const STEPS: usize = 12;

/// Every particle's (id, x, v, B, u) bits after `STEPS` steps of `problem`
/// on `ranks` ranks, with how many each rank held at the end and each rank's
/// diagnostics then (the `Energy.dat` columns' bits), and in how many steps
/// some particle of rank 0 was inactive (individual time steps).
type Run = (Vec<[u64; 11]>, Vec<usize>, Vec<Vec<(String, u64)>>, usize);

/// `then(simulation)` on `ranks` threads, each with the simulation of
/// `problem` on its rank (not yet set up); the results by rank.
fn on_thread_ranks<T: Send + 'static>(
    problem: &'static str,
    sets: &'static [&'static str],
    ranks: usize,
    then: fn(&'static str, Simulation) -> T,
) -> Vec<std::thread::JoinHandle<T>> {
    ThreadRanks::set(ranks)
        .into_iter()
        .map(|r: Ranks| {
            std::thread::spawn(move || {
                let p = spmhd_problems::find(problem).unwrap();
                let mut sim = spmhd_problems::simulation(p, params(problem, sets));
                sim.world_mut().insert_resource(r);
                then(problem, sim)
            })
        })
        .collect()
}

/// One step of the largest allowed dt; a failed step panics with its message.
fn step_or_panic(sim: &mut Simulation, problem: &str) {
    let dt = sim.world().resource::<TimestepLimit>().get();
    sim.step(dt);
    if let Some(f) = sim.world().get_resource::<StepFailure>() {
        panic!("{problem}: {}", f.0);
    }
}

fn run_on_ranks(problem: &'static str, sets: &'static [&'static str], ranks: usize) -> Run {
    let handles = on_thread_ranks(problem, sets, ranks, |problem, mut sim| {
        sim.initialise().expect("setup succeeds");
        let mut partial = 0;
        for _ in 0..STEPS {
            step_or_panic(&mut sim, problem);
            let arr = sim.world().resource::<ParticleArrays>();
            if let Some(set) = sim.world().get_resource::<ActiveSet>() {
                partial += (0..arr.len()).any(|s| !set.active[s] && !arr.frozen[s]) as usize;
            }
        }
        let report = sim.world().resource::<EnergyReport>().columns();
        let report = report
            .iter()
            .map(|(k, v)| (k.to_string(), v.to_bits()))
            .collect();
        (rows(sim.world_mut()), report, partial)
    });
    let mut all = Vec::new();
    let mut held = Vec::new();
    let mut reports = Vec::new();
    let mut partial_steps = 0;
    for (r, h) in handles.into_iter().enumerate() {
        let (rows, report, partial) = h.join().expect("a rank failed");
        if r == 0 {
            partial_steps = partial;
        }
        held.push(rows.len());
        all.extend(rows);
        reports.push(report);
    }
    all.sort_unstable_by_key(|r| r[0]);
    (all, held, reports, partial_steps)
}

fn rows(world: &mut World) -> Vec<[u64; 11]> {
    let mut q = world.query::<(
        &ParticleId,
        &Position,
        &Velocity,
        &MagneticField,
        &InternalEnergy,
    )>();
    q.iter(world)
        .map(|(id, x, v, b, u)| {
            let f = [
                x.0.x, x.0.y, x.0.z, v.0.x, v.0.y, v.0.z, b.0.x, b.0.y, b.0.z, u.0,
            ];
            let mut r = [id.0; 11];
            for (k, c) in f.iter().enumerate() {
                r[k + 1] = c.to_bits();
            }
            r
        })
        .collect()
}

/// Checks `problem` on 2, 3 and 4 ranks against one; returns in how many of
/// the one-rank run's steps some particle was inactive.
fn check(problem: &'static str, sets: &'static [&'static str]) -> usize {
    let (one, _, one_report, partial) = run_on_ranks(problem, sets, 1);
    for ranks in [2, 3, 4] {
        let (many, held, reports, _) = run_on_ranks(problem, sets, ranks);
        for (r, report) in reports.iter().enumerate() {
            assert_eq!(
                report, &one_report[0],
                "{problem} on {ranks} ranks: rank {r}'s diagnostics are not one rank's"
            );
        }
        assert_eq!(
            many.len(),
            one.len(),
            "{problem} on {ranks} ranks: particle count"
        );
        assert!(
            held.iter().all(|&n| n > 0),
            "{problem} on {ranks} ranks: a rank held nothing ({held:?})"
        );
        let differ: Vec<u64> = one
            .iter()
            .zip(&many)
            .filter(|(a, b)| a != b)
            .map(|(a, _)| a[0])
            .take(5)
            .collect();
        assert!(
            differ.is_empty(),
            "{problem} on {ranks} ranks ({held:?} particles each): the state differs from one rank's, first at ids {differ:?}"
        );
        eprintln!("{problem}: {ranks} ranks ({held:?}) give one rank's state after {STEPS} steps");
    }
    partial
}

/// Each hydro problem of the engine at a small size (two of them with walls
/// of boundary particles, one with resistivity, one relaxed before t = 0),
/// on 2, 3 and 4 ranks.
#[test]
fn every_hydro_problem_on_two_to_four_ranks_is_one_ranks_run() {
    for (problem, sets) in [
        ("mhd_alfven", &["Mode.NParticles=16"][..]),
        ("mhd_ot", &["Mode.NParticles=24"]),
        ("mhd_blast", &["Mode.NParticles=24"]),
        ("mhd_kh", &["Mode.NParticles=24"]),
        ("mhd_rt", &["Mode.NParticles=16"]),
        ("ohmic_decay", &["Mode.NParticles=24"]),
        ("mhd_rotor", &["Mode.NParticles=24"]),
        ("mhd_shock_tube", &["Mode.NParticles=64"]),
    ] {
        check(problem, sets);
    }
}

/// The same with individual time steps: each rank assigns its own
/// particles' bins, the halo's come from their owners, and the kicks of the
/// pairs across a border are the same bits on both sides.
#[test]
fn individual_time_steps_on_two_to_four_ranks_are_one_ranks_run() {
    for (problem, sets) in [
        (
            "mhd_alfven",
            &["Mode.NParticles=16", "Time.IndividualTimeSteps=true"][..],
        ),
        (
            "mhd_ot",
            &["Mode.NParticles=24", "Time.IndividualTimeSteps=true"],
        ),
        (
            "mhd_blast",
            &["Mode.NParticles=24", "Time.IndividualTimeSteps=true"],
        ),
        (
            "mhd_kh",
            &["Mode.NParticles=24", "Time.IndividualTimeSteps=true"],
        ),
        (
            "mhd_rt",
            &["Mode.NParticles=16", "Time.IndividualTimeSteps=true"],
        ),
        (
            "ohmic_decay",
            &["Mode.NParticles=24", "Time.IndividualTimeSteps=true"],
        ),
        (
            "mhd_rotor",
            &["Mode.NParticles=24", "Time.IndividualTimeSteps=true"],
        ),
        (
            "mhd_shock_tube",
            &["Mode.NParticles=64", "Time.IndividualTimeSteps=true"],
        ),
    ] {
        let partial = check(problem, sets);
        eprintln!("{problem}: {partial} of {STEPS} steps had inactive particles");
        // Where the steps differ (measured: 5–8 of the 12), so the halo's
        // bins and the kicks across a border are exercised.
        if ["mhd_ot", "mhd_kh", "mhd_rotor", "mhd_shock_tube"].contains(&problem) {
            assert!(
                partial > 0,
                "{problem}: every particle active in every step"
            );
        }
    }
}

static GLASS: std::sync::LazyLock<&'static str> = std::sync::LazyLock::new(|| {
    let path =
        std::env::temp_dir().join(format!("spmhd_test_glass_ranks_{}.npz", std::process::id()));
    let g = spmhd_problems::glass::make_glass_sphere(500, 5, 0.02, 100, |_, _| true);
    spmhd_problems::glass::write_npz(&g, &path).unwrap();
    Box::leak(format!("Mode.ICFFile={}", path.display()).into_boxed_str())
});

/// Each particle's velocity and the run's (t, E_tot, E_grav) after `STEPS`
/// steps of the 500-particle collapse on `ranks` ranks, with `sets` added.
fn collapse_on_ranks(ranks: usize, sets: [&'static str; 2]) -> (Vec<(u64, DVec3)>, [f64; 3]) {
    let sets = Box::leak(Box::new([*GLASS, sets[0], sets[1]]));
    let handles = on_thread_ranks("mhd_collapse", sets, ranks, |_, mut sim| {
        sim.initialise().expect("setup succeeds");
        for _ in 0..STEPS {
            step_or_panic(&mut sim, "mhd_collapse");
        }
        let report = sim.world().resource::<EnergyReport>();
        let e_grav = report
            .extra
            .iter()
            .find(|e| e.0 == "E_grav")
            .expect("E_grav")
            .1;
        let figures = [sim.world().resource::<SimClock>().t, report.e_tot(), e_grav];
        let w = sim.world_mut();
        let mut q = w.query::<(&ParticleId, &Velocity)>();
        (
            q.iter(w).map(|(id, v)| (id.0, v.0)).collect::<Vec<_>>(),
            figures,
        )
    });
    let mut all = Vec::new();
    let mut figures = Vec::new();
    for h in handles {
        let (rows, f) = h.join().expect("a rank failed");
        all.extend(rows);
        figures.push(f);
    }
    assert!(
        figures.iter().all(|f| f == &figures[0]),
        "the ranks disagree: {figures:?}"
    );
    all.sort_unstable_by_key(|r| r.0);
    (all, figures[0])
}

/// How far the collapse on 2 and 3 ranks is from one rank's after `STEPS`
/// steps with `sets`: the largest relative differences of (velocities, as a
/// fraction of their rms; t; E_tot; E_grav).
fn collapse_differences(sets: [&'static str; 2]) -> [f64; 4] {
    let (one, [t1, e1, g1]) = collapse_on_ranks(1, sets);
    let rms = |v: &mut dyn Iterator<Item = f64>| {
        let (s, n) = v.fold((0.0, 0.0), |(s, n), x| (s + x * x, n + 1.0));
        (s / n).sqrt()
    };
    let v_rms = rms(&mut one.iter().map(|r| r.1.length()));
    let mut worst = [0.0f64; 4];
    for ranks in [2, 3] {
        let (many, [t, e, g]) = collapse_on_ranks(ranks, sets);
        assert_eq!(
            many.iter().map(|r| r.0).collect::<Vec<_>>(),
            one.iter().map(|r| r.0).collect::<Vec<_>>(),
            "{ranks} ranks: the particles"
        );
        let dv = rms(&mut one.iter().zip(&many).map(|(a, b)| (a.1 - b.1).length())) / v_rms;
        let d = [dv, (t - t1) / t1, (e - e1) / e1, (g - g1) / g1];
        eprintln!(
            "collapse with {sets:?} on {ranks} ranks after {STEPS} steps, relative to one rank's: \
             velocities {:.2e} (of their rms), t {:.2e}, E_tot {:.2e}, E_grav {:.2e}",
            d[0], d[1], d[2], d[3]
        );
        for (w, x) in worst.iter_mut().zip(d) {
            *w = w.max(x.abs());
        }
    }
    worst
}

/// The collapse (an isolated box; self-gravity from each rank's own tree and
/// the others' essential trees) on 2 and 3 ranks. With every tree node
/// opened (θ = 0.01: a direct sum) it is one rank's run to round-off, so the
/// halo, the decomposition of an isolated box and the exported particles
/// are complete; at the default θ = 0.5 with individual time steps it
/// differs by the tree's error (the nodes depend on the split), measured
/// 1.2e-4 of the velocities' rms after 12 steps, and E_tot and E_grav by
/// 7e-6 of their value.
#[test]
fn the_collapse_on_two_and_three_ranks_follows_one_ranks_run() {
    let [dv, dt, de, dg] = collapse_differences([
        "Gravity.OpeningAngle=0.01",
        "Time.IndividualTimeSteps=false",
    ]);
    assert!(
        dv < 1e-12 && dt < 1e-12,
        "θ = 0.01: velocities {dv:.2e}, t {dt:.2e}"
    );
    assert!(
        de < 1e-12 && dg < 1e-12,
        "θ = 0.01: E_tot {de:.2e}, E_grav {dg:.2e}"
    );
    let [dv, dt, de, dg] =
        collapse_differences(["Gravity.OpeningAngle=0.5", "Time.IndividualTimeSteps=true"]);
    assert!(
        dv < 1e-3 && dt < 1e-4,
        "θ = 0.5: velocities {dv:.2e}, t {dt:.2e}"
    );
    // The last row is inside a block: the inactive particles' φ is that of
    // their last evaluation, also for those that changed rank since (measured
    // 7e-6 for both; 1.8e-3 and 1.1e-2 on 2 and 3 ranks when a particle
    // that moved lost its φ).
    assert!(
        de < 1e-4 && dg < 1e-4,
        "θ = 0.5: E_tot {de:.2e}, E_grav {dg:.2e}"
    );
    std::fs::remove_file(GLASS.trim_start_matches("Mode.ICFFile=")).ok();
}
