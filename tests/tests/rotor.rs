//! The MHD rotor (`mhd_rotor`): the field brakes the spinning disc. Torsional
//! Alfvén waves carry its angular momentum out into the ambient gas, which a
//! field-free rotor keeps (Balsara & Spicer 1999, their Fig. 1: by t = 0.15 the
//! ambient gas is spun up and the disc slowed).

use spmhd_engine::prelude::*;
use spmhd_tests::run_keeping_state;

/// Σ m (x × v)_z about the box centre of the disc's particles (the heavy ones, ρ > 5:
/// masses carry the 10 : 1 density) and of all particles.
fn angular_momentum(sim: &mut Simulation) -> (f64, f64) {
    let world = sim.world_mut();
    let mut q = world.query::<(&Mass, &Position, &Velocity)>();
    let rows: Vec<(f64, f64)> = q
        .iter(world)
        .map(|(m, x, v)| {
            let d = x.0 - DVec3::new(0.5, 0.5, 0.0);
            (m.0, m.0 * (d.x * v.0.y - d.y * v.0.x))
        })
        .collect();
    let m_min = rows.iter().map(|r| r.0).fold(f64::INFINITY, f64::min);
    let disc = rows.iter().filter(|r| r.0 > 5.0 * m_min).map(|r| r.1).sum();
    (disc, rows.iter().map(|r| r.1).sum())
}

#[test]
fn the_field_brakes_the_rotor_and_a_field_free_rotor_keeps_spinning() {
    let at = |b0: &str, t: &str| {
        let sets = [
            "Mode.NParticles=64",
            &format!("Problem.InitialFieldStrength={b0}"),
            &format!("Time.TEnd={t}"),
        ];
        let (mut sim, _) = run_keeping_state("mhd_rotor", &sets);
        angular_momentum(&mut sim)
    };
    let (l0, total0) = at("0", "1e-9");
    let (free, _) = at("0", "0.1");
    let (braked, total) = at("1.4104739588693906", "0.1");
    eprintln!(
        "disc L_z: start {l0:.4e}, B = 0 {free:.4e}, B = 5/sqrt(4 pi) {braked:.4e} (all {total:.4e} of {total0:.4e})"
    );
    // Measured at 64² to t = 0.1 (Tóth's taper): the field-free disc keeps
    // 0.89 of its L_z (shear at its edge), the magnetised one 0.64, and the gas
    // as a whole keeps it to 1%: the field moves L_z outwards, it does not
    // destroy it. (With the sharp edge: 0.88, 0.61.)
    assert!(l0 > 0.0);
    assert!(
        free > 0.8 * l0,
        "a field-free rotor kept only {:.3}",
        free / l0
    );
    assert!(
        braked < 0.7 * l0,
        "the field left the disc {:.3} of its L_z",
        braked / l0
    );
    assert!(
        (total / total0 - 1.0).abs() < 0.03,
        "all the gas: {:.4} of L_z(0)",
        total / total0
    );
}
