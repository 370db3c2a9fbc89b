//! What the MPI tests share: one particle set, made the same on every rank.

use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64;
use spmhd_engine::decomposition::KeyFrame;
use spmhd_engine::prelude::*;

spmhd_engine::particle_column!(pub struct Carried(f64) as "test.carried");

pub const N: u64 = 3000;

/// The periodic unit box the set lies in.
pub fn domain() -> Domain {
    Domain::periodic_box(3, DVec3::ZERO, DVec3::ONE)
}

/// A particle's work for the decomposition: 10 in the clump, 1 elsewhere.
pub fn work_of(id: u64) -> f64 {
    if id.is_multiple_of(3) { 10.0 } else { 1.0 }
}

/// The set's Morton keys, by particle id.
pub fn keys() -> Vec<u64> {
    let positions: Vec<DVec3> = generated().iter().map(|p| p.0.position.0).collect();
    KeyFrame::of(&domain(), &positions).keys(&positions)
}

/// The same particle set on every rank: a third in a clump, every field set.
pub fn generated() -> Vec<(ParticleBundle, Carried, bool)> {
    let mut rng = Pcg64::seed_from_u64(2);
    let domain = domain();
    let v3 = |rng: &mut Pcg64| DVec3::new(rng.random(), rng.random(), rng.random());
    (0..N)
        .map(|i| {
            let x = v3(&mut rng);
            let c = DVec3::new(0.7, 0.3, 0.6);
            let pos = domain.wrap(if i % 3 == 0 { c + 0.1 * (x - 0.5) } else { x });
            let mut b = ParticleBundle::new(
                i,
                rng.random(),
                pos,
                v3(&mut rng),
                rng.random(),
                v3(&mut rng),
                0.01 + 0.03 * rng.random::<f64>(),
            );
            b.density = Density(rng.random());
            b.grad_h = GradH(1.0 + 0.1 * rng.random::<f64>());
            b.acceleration = Acceleration(v3(&mut rng));
            b.energy_rate = EnergyRate(rng.random());
            (b, Carried(rng.random()), i % 7 == 0)
        })
        .collect()
}

pub fn world_with(particles: impl Iterator<Item = (ParticleBundle, Carried, bool)>) -> App {
    let mut app = App::new();
    app.add_particle_column::<Carried>(Persistence::Restored);
    for (b, c, frozen) in particles {
        let mut e = app.world_mut().spawn((b, c));
        if frozen {
            e.insert(Frozen);
        }
    }
    app
}

/// The particles of `world` as (id, entity, position), in id order.
pub fn held(world: &mut World) -> Vec<(u64, Entity, DVec3)> {
    let mut rows: Vec<_> = world
        .query::<(Entity, &ParticleId, &Position)>()
        .iter(world)
        .map(|(e, id, x)| (id.0, e, x.0))
        .collect();
    rows.sort_unstable_by_key(|r| r.0);
    rows
}
