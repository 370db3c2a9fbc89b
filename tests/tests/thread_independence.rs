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
