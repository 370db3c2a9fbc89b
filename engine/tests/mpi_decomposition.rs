//! Run under `mpiexec -n R` (feature `mpi`): the decomposition and the halo
//! lists that the ranks compute together are those of one process holding
//! every particle, however the particles start out spread over the ranks.

use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64;
use spmhd_engine::decomposition::{Decomposition, KeyFrame, collective, domain_boxes, halo};
use spmhd_engine::domain::Domain;
use spmhd_engine::prelude::DVec3;

const SUPPORT: f64 = 2.0;
const LEVEL: u32 = 3;

fn main() {
    let universe = mpi::initialize().expect("MPI is initialised once");
    spmhd_engine::ranks::mpi::abort_on_panic();
    let world = universe.world();
    use mpi::traits::Communicator;
    let (rank, size) = (world.rank() as usize, world.size() as usize);
    let ranks = spmhd_engine::ranks::mpi::MpiRanks::ranks(world.duplicate());

    // 3000 particles in a periodic box, a third in a clump with small h.
    let domain = Domain::periodic_box(3, DVec3::ZERO, DVec3::ONE);
    // The same seed on every rank: every rank makes the same set.
    let n = 3000u64;
    let mut rng = Pcg64::seed_from_u64(1);
    let (mut pos, mut h) = (Vec::new(), Vec::new());
    for i in 0..n {
        let x = DVec3::new(rng.random(), rng.random(), rng.random());
        let c = DVec3::new(0.7, 0.3, 0.6);
        pos.push(domain.wrap(if i % 3 == 0 { c + 0.1 * (x - 0.5) } else { x }));
        h.push((if i % 3 == 0 { 0.01 } else { 0.04 }) * (1.0 + rng.random::<f64>()));
    }
    let work: Vec<f64> = (0..n)
        .map(|i| 1.0 + (i % 3 == 0) as u8 as f64 * 9.0)
        .collect();
    let keys = KeyFrame::of(&domain, &pos).keys(&pos);

    // What one process holding everything computes.
    let serial = Decomposition::balanced(&keys, &work, size);
    let serial_halo = halo(&serial, &keys, &pos, &h, SUPPORT, &domain, LEVEL);

    // Each rank starts with every size-th particle, unrelated to space.
    let start: Vec<usize> = (rank..n as usize).step_by(size).collect();
    let pick = |v: &[u64], from: &[usize]| from.iter().map(|&i| v[i]).collect::<Vec<u64>>();
    let pick_f = |v: &[f64], from: &[usize]| from.iter().map(|&i| v[i]).collect::<Vec<f64>>();
    let d = collective::decompose(&ranks, &pick(&keys, &start), &pick_f(&work, &start));
    assert_eq!(
        d, serial,
        "rank {rank}: the decomposition differs from one process's"
    );

    // The particles this rank owns (taken from the full set: moving them
    // between ranks is not written yet), their boxes, and what it exports.
    let owned: Vec<usize> = (0..n as usize)
        .filter(|&i| d.rank_of(keys[i]) == rank)
        .collect();
    let own_pos: Vec<DVec3> = owned.iter().map(|&i| pos[i]).collect();
    let own_h = pick_f(&h, &owned);
    let mut boxes = domain_boxes(&d, &pick(&keys, &owned), &own_pos, &own_h, LEVEL);
    let all_boxes = collective::rank_boxes(&ranks, &boxes.swap_remove(rank));
    let exports = all_boxes.exports(&vec![rank; owned.len()], &own_pos, &own_h, SUPPORT, &domain);

    // Every rank's exports to rank r, gathered: rank r's imports.
    for (r, expected) in serial_halo.iter().enumerate() {
        let sent: Vec<u64> = exports[r]
            .iter()
            .map(|&k| owned[k as usize] as u64)
            .collect();
        let mut imports = ranks.gather(&sent);
        imports.sort_unstable();
        let expected: Vec<u64> = expected.iter().map(|&j| j as u64).collect();
        assert_eq!(imports, expected, "rank {r}'s halo, seen from rank {rank}");
    }
    println!(
        "rank {rank} of {size}: decomposition and halos agree with one process \
         (owns {}, imports {})",
        owned.len(),
        serial_halo[rank].len()
    );
}
