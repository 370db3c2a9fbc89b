//! Results must not depend on the number of threads: every reduction has a
//! fixed order, so 1 and 2 threads give bitwise-equal final states.

use spmhd_tests::run_on_threads;

#[test]
fn one_and_two_threads_give_the_same_state() {
    for (problem, sets) in [
        ("mhd_alfven", vec!["Mode.NParticles=16", "Time.TEnd=0.2"]),
        (
            "mhd_box",
            vec![
                "Mode.NParticles=12",
                "Time.TEnd=0.05",
                "Problem.PositionJitter=0.2",
                "Problem.VelocityPerturbation=0.2",
            ],
        ),
    ] {
        let a = run_on_threads(problem, &sets, 1);
        let b = run_on_threads(problem, &sets, 2);
        assert!(a.json["steps"].as_u64().unwrap() > 5);
        assert_eq!(
            a.json["final_state_hash"], b.json["final_state_hash"],
            "{problem}"
        );
    }
}

/// The isolated box's octree search, self-gravity and individual steps: a
/// small collapse on 1 and 2 threads.
#[test]
fn a_collapse_on_one_and_two_threads_gives_the_same_state() {
    let path = std::env::temp_dir().join(format!(
        "spmhd_test_glass_threads_{}.npz",
        std::process::id()
    ));
    let g = spmhd_problems::glass::make_glass_sphere(1500, 5, 0.02, 300, |_, _| true);
    spmhd_problems::glass::write_npz(&g, &path).unwrap();
    let ic = format!("Mode.ICFFile={}", path.display());
    let sets = vec![&ic[..], "Time.TEnd=0.05"];
    let a = run_on_threads("mhd_collapse", &sets, 1);
    let b = run_on_threads("mhd_collapse", &sets, 2);
    std::fs::remove_file(&path).ok();
    assert!(a.json["steps"].as_u64().unwrap() > 5);
    assert_eq!(a.json["final_state_hash"], b.json["final_state_hash"]);
}
