//! On a regular lattice the summation density must reproduce the set-up density.

use spmhd_tests::{densities, initialised};

fn max_rel_error(problem: &str, sets: &[&str], rho0: f64) -> f64 {
    let mut sim = initialised(problem, sets);
    densities(&mut sim)
        .iter()
        .map(|r| (r / rho0 - 1.0).abs())
        .fold(0.0, f64::max)
}

#[test]
fn triangular_lattice_gives_rho0() {
    // Wendland C2 (2) is left out: at η = 1.2 it carries a known density bias of
    // ~2% (Dehnen & Aly 2012) and needs η ≈ 2 to meet this tolerance.
    for kernel in ["5", "1"] {
        let k = format!("Hydro.SelectKernelType={kernel}");
        let e = max_rel_error("mhd_alfven", &["Mode.NParticles=16", &k], 1.0);
        assert!(e < 1e-3, "kernel {kernel}: max |rho/rho0 - 1| = {e:.3e}");
    }
}

#[test]
fn square_and_cubic_lattices_give_rho0() {
    for (dim, kernel) in [("2", "5"), ("2", "1"), ("3", "1"), ("3", "5")] {
        let sets = [
            &format!("Problem.Dim={dim}") as &str,
            &format!("Hydro.SelectKernelType={kernel}"),
            "Mode.NParticles=12",
        ];
        let e = max_rel_error("mhd_box", &sets, 1.0);
        assert!(
            e < 1e-3,
            "{dim}-D kernel {kernel}: max |rho/rho0 - 1| = {e:.3e}"
        );
    }
}
