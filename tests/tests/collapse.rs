//! Self-gravity and the collapse problem (seed §2.2.6): free fall of a
//! pressure-free sphere against the exact solution.

use spmhd_engine::prelude::*;
use spmhd_problems::glass;
use spmhd_tests::initialised;
use std::path::PathBuf;

/// A glass sphere of about `n` particles in a temporary file (the cache of
/// `COUNT_sphere.bin` names is not touched).
fn glass_file(n: usize, tag: &str) -> PathBuf {
    let path =
        std::env::temp_dir().join(format!("spmhd_test_glass_{tag}_{}.npz", std::process::id()));
    let g = glass::make_glass_sphere(n, 11, 0.0075, 1000, |_, _| {});
    glass::write_npz(&g, &path).unwrap();
    path
}

/// Mass-weighted rms distance from the cloud's centre.
fn rms_radius(sim: &mut Simulation, centre: DVec3) -> f64 {
    let world = sim.world_mut();
    let mut q = world.query::<(&Mass, &Position)>();
    let (mut m, mut s) = (0.0, 0.0);
    for (mi, x) in q.iter(world) {
        m += mi.0;
        s += mi.0 * (x.0 - centre).length_squared();
    }
    (s / m).sqrt()
}

/// A uniform sphere without pressure contracts homologously along the
/// cycloid r = R cos²η, t = t_ff (η + ½ sin 2η)/(π/2) (t_ff = √(3π/32) for
/// G = ρ0 = 1): it reaches r = R/5 at t = 0.9594 t_ff.
#[test]
fn a_pressure_free_sphere_reaches_a_fifth_of_its_radius_on_the_cycloid() {
    let file = glass_file(4000, "freefall");
    let ic = format!("Mode.ICFFile={}", file.display());
    // α = 1e-4: thermal energy 1e-4 of the gravitational one.
    let mut sim = initialised(
        "mhd_collapse",
        &[
            &ic,
            "Problem.Eth2Egrv=1e-4",
            "Problem.Erot2Egrv=0",
            "Problem.Emag2Egrv=0",
        ],
    );
    let cloud = *sim
        .world()
        .resource::<spmhd_problems::mhd_collapse::Cloud>();
    let r0 = rms_radius(&mut sim, cloud.centre);
    let eta = (0.2f64).sqrt().acos();
    let t_exact = cloud.t_ff * (eta + 0.5 * (2.0 * eta).sin()) / std::f64::consts::FRAC_PI_2;
    let (mut t_prev, mut ratio_prev) = (0.0, 1.0);
    let t_cross = loop {
        let t = sim.world().resource::<SimClock>().t;
        assert!(t < 1.2 * t_exact, "no collapse to R/5 by t = {t}");
        let dt = sim.world().resource::<TimestepLimit>().get();
        sim.step(dt);
        let t = t + dt;
        let ratio = rms_radius(&mut sim, cloud.centre) / r0;
        if ratio <= 0.2 {
            break t_prev + (t - t_prev) * (ratio_prev - 0.2) / (ratio_prev - ratio);
        }
        (t_prev, ratio_prev) = (t, ratio);
    };
    let _ = std::fs::remove_file(&file);
    let err = t_cross / t_exact - 1.0;
    eprintln!("r_rms = R/5 at t = {t_cross:.5} against {t_exact:.5} (relative {err:.2e})");
    assert!(
        err.abs() < 0.02,
        "t = {t_cross} against the cycloid's {t_exact}"
    );
}
