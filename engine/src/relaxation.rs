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

use crate::components::{MagneticField, ParticleId, Psi, Velocity};
use crate::ranks::Ranks;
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
    let mut q = world.query::<(&ParticleId, &mut Velocity, &mut MagneticField, &mut Psi)>();
    let (ids, kept): (Vec<u64>, Vec<[f64; 7]>) = q
        .iter(world)
        .map(|(id, v, b, p)| {
            let (v, b) = (v.0, b.0);
            (id.0, [v.x, v.y, v.z, b.x, b.y, b.z, p.0])
        })
        .unzip();
    world.resource_mut::<SimClock>().relaxing = true;
    let mut done = 0;
    while done < steps && go_on(done) {
        for (_, mut v, _, _) in q.iter_mut(world) {
            v.0 = DVec3::ZERO;
        }
        let dt = world.resource::<TimestepLimit>().get();
        world.resource_mut::<SimClock>().dt = dt;
        world.run_schedule(Step);
        done += 1;
    }
    // By id: on several ranks the particles may have moved between them.
    let (ids, kept) = match world.get_resource::<Ranks>() {
        Some(r) if r.size() > 1 => (r.gather(&ids), r.gather(kept.as_flattened())),
        _ => (ids, kept.into_flattened()),
    };
    let by_id: std::collections::HashMap<u64, &[f64]> =
        ids.into_iter().zip(kept.chunks_exact(7)).collect();
    for (id, mut v, mut b, mut p) in q.iter_mut(world) {
        let k = by_id[&id.0];
        (v.0, b.0, p.0) = (
            DVec3::new(k[0], k[1], k[2]),
            DVec3::new(k[3], k[4], k[5]),
            k[6],
        );
    }
    let mut clock = world.resource_mut::<SimClock>();
    (clock.t, clock.step, clock.dt, clock.relaxing) = (0.0, 0, 0.0, false);
    done
}
