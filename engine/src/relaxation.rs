//! Relaxation of the initial particle positions before t = 0
//! (`Mode.RelaxationSteps`).
//!
//! Where a set-up joins two lattices (the equal-mass sheets of Kelvin–Helmholtz)
//! the particles at the join do not feel a force-free pressure, and the first
//! steps turn that error into sound waves: at N = 64 the unperturbed KH sheets
//! reach E_kin_y ≈ 1e-3 within t = 0.01, as large as the seeded mode. Here the
//! positions are first relaxed by quenched steps: each step starts from v = 0,
//! so a particle moves by ½ a dt² along its force, while the physics plugins
//! re-impose the set-up's thermal state (they see [`SimClock::relaxing`]).
//! Afterwards velocities, B and ψ are put back to their set-up values; the run
//! starts at t = 0 from the relaxed positions. The cost counts as particle-updates.

use crate::components::{MagneticField, Psi, Velocity};
use crate::schedule::Step;
use crate::time::{SimClock, TimestepLimit};
use bevy_ecs::prelude::*;
use glam::DVec3;

/// Runs up to `steps` quenched steps on a world whose rates have been
/// evaluated once. `go_on(done)` is asked before each step (after `done`
/// steps): returning false stops the relaxation there (an interrupt), and the
/// number of steps done is returned.
pub fn relax_positions(
    world: &mut World,
    steps: usize,
    go_on: &mut dyn FnMut(usize) -> bool,
) -> usize {
    let mut q = world.query::<(&mut Velocity, &mut MagneticField, &mut Psi)>();
    // The steps change no archetype, so the query's order is kept.
    let kept: Vec<(DVec3, DVec3, f64)> = q.iter(world).map(|(v, b, p)| (v.0, b.0, p.0)).collect();
    world.resource_mut::<SimClock>().relaxing = true;
    let mut done = 0;
    while done < steps && go_on(done) {
        for (mut v, _, _) in q.iter_mut(world) {
            v.0 = DVec3::ZERO;
        }
        let dt = world.resource::<TimestepLimit>().get();
        world.resource_mut::<SimClock>().dt = dt;
        world.run_schedule(Step);
        done += 1;
    }
    for ((mut v, mut b, mut p), kept) in q.iter_mut(world).zip(kept) {
        (v.0, b.0, p.0) = kept;
    }
    let mut clock = world.resource_mut::<SimClock>();
    (clock.t, clock.step, clock.dt, clock.relaxing) = (0.0, 0, 0.0, false);
    done
}
