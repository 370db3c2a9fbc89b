//! `final_state_hash`: a digest of every particle's position, velocity, B and
//! u bit patterns in particle-id order. Equal hashes mean bitwise-equal states.

use crate::components::*;
use bevy_ecs::prelude::*;
use sha2::{Digest, Sha256};

pub fn state_hash(world: &mut World) -> String {
    let mut q = world.query::<(
        &ParticleId,
        &Position,
        &Velocity,
        &MagneticField,
        &InternalEnergy,
    )>();
    let mut rows: Vec<_> = q
        .iter(world)
        .map(|(id, x, v, b, u)| (id.0, x.0, v.0, b.0, u.0))
        .collect();
    rows.sort_by_key(|r| r.0);
    let mut h = Sha256::new();
    for (id, x, v, b, u) in rows {
        h.update(id.to_le_bytes());
        for c in [x.x, x.y, x.z, v.x, v.y, v.z, b.x, b.y, b.z, u] {
            h.update(c.to_bits().to_le_bytes());
        }
    }
    h.finalize()
        .iter()
        .take(16)
        .map(|b| format!("{b:02x}"))
        .collect()
}
