//! A run spread over several ranks — here threads of one process, each with
//! its own world, talking through `ThreadRanks` — gives bitwise the state of
//! one process: every own particle sees its halo with the owners' values and
//! sums over its neighbours in one process's order.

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

fn run_on_ranks(problem: &'static str, sets: &'static [&'static str], ranks: usize) -> Run {
    let handles = on_thread_ranks(problem, sets, ranks, |problem, mut sim| {
        sim.initialise().expect("setup succeeds");
        let mut partial = 0;
        for _ in 0..STEPS {
            let dt = sim.world().resource::<TimestepLimit>().get();
            sim.step(dt);
            if let Some(f) = sim.world().get_resource::<StepFailure>() {
                panic!("{problem}: {}", f.0);
            }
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

/// What does not run on several ranks yet (an isolated collapse with
/// self-gravity) stops the set-up on every rank with a message naming it,
/// instead of running wrong.
#[test]
fn what_cannot_run_on_ranks_yet_is_refused_by_name() {
    for (problem, sets, named) in [(
        "mhd_collapse",
        Box::leak(Box::new([*GLASS])),
        "several ranks",
    )] {
        let handles = on_thread_ranks(problem, sets, 2, |_, mut sim| {
            sim.initialise().map(|_| ()).map_err(|e| e.to_string())
        });
        for h in handles {
            let err = h.join().unwrap().expect_err("refused");
            assert!(err.contains(named), "{problem}: {err}");
            eprintln!("{problem}: {err}");
        }
    }
    std::fs::remove_file(GLASS.trim_start_matches("Mode.ICFFile=")).ok();
}
