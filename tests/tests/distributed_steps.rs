//! A run spread over several ranks — here threads of one process, each with
//! its own world, talking through `ThreadRanks` — gives bitwise the state of
//! one process: every own particle sees its halo with the owners' values and
//! sums over its neighbours in one process's order.

use spmhd_engine::prelude::*;
use spmhd_engine::ranks::Ranks;
use spmhd_engine::ranks::threads::ThreadRanks;
use spmhd_tests::params;

const STEPS: usize = 12;

/// Every particle's (id, x, v, B, u) bits after `STEPS` steps of `problem`
/// on `ranks` ranks, with how many each rank held at the end and each rank's
/// diagnostics then (the `Energy.dat` columns' bits).
type Run = (Vec<[u64; 11]>, Vec<usize>, Vec<Vec<(String, u64)>>);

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
        for _ in 0..STEPS {
            let dt = sim.world().resource::<TimestepLimit>().get();
            sim.step(dt);
            if let Some(f) = sim.world().get_resource::<StepFailure>() {
                panic!("{problem}: {}", f.0);
            }
        }
        let report = sim.world().resource::<EnergyReport>().columns();
        let report = report
            .iter()
            .map(|(k, v)| (k.to_string(), v.to_bits()))
            .collect();
        (rows(sim.world_mut()), report)
    });
    let mut all = Vec::new();
    let mut held = Vec::new();
    let mut reports = Vec::new();
    for h in handles {
        let (rows, report) = h.join().expect("a rank failed");
        held.push(rows.len());
        all.extend(rows);
        reports.push(report);
    }
    all.sort_unstable_by_key(|r| r[0]);
    (all, held, reports)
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

fn check(problem: &'static str, sets: &'static [&'static str]) {
    let (one, _, one_report) = run_on_ranks(problem, sets, 1);
    for ranks in [2, 3, 4] {
        let (many, held, reports) = run_on_ranks(problem, sets, ranks);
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

static GLASS: std::sync::LazyLock<&'static str> = std::sync::LazyLock::new(|| {
    let path =
        std::env::temp_dir().join(format!("spmhd_test_glass_ranks_{}.npz", std::process::id()));
    let g = spmhd_problems::glass::make_glass_sphere(500, 5, 0.02, 100, |_, _| true);
    spmhd_problems::glass::write_npz(&g, &path).unwrap();
    Box::leak(format!("Mode.ICFFile={}", path.display()).into_boxed_str())
});

/// What does not run on several ranks yet (individual steps; an isolated
/// collapse with self-gravity) stops the set-up on every rank with a message
/// naming it, instead of running wrong.
#[test]
fn what_cannot_run_on_ranks_yet_is_refused_by_name() {
    for (problem, sets, named) in [
        (
            "mhd_alfven",
            &["Mode.NParticles=8", "Time.IndividualTimeSteps=true"][..],
            "Time.IndividualTimeSteps",
        ),
        (
            "mhd_collapse",
            Box::leak(Box::new([*GLASS])),
            "several ranks",
        ),
    ] {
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
