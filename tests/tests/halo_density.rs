//! A rank that holds its own particles and a halo of the others' solves their
//! densities bit for bit as one process holding every particle does, once
//! the neighbour grid's scale is the whole run's ([`SharedGridScale`]): the
//! sorted order — by cell, then id — then puts any two particles in the same
//! order in both, so every sum over neighbours runs in the same order. This
//! is the order on which results independent of the rank count rest.

use bevy_ecs::system::RunSystemOnce;
use spmhd_engine::decomposition::{Decomposition, HaloParticle, KeyFrame, halo};
use spmhd_engine::particles::{SharedGridScale, gather_particles};
use spmhd_engine::prelude::*;
use spmhd_physics::gspmhd::density::compute_density;

const N: usize = 4000;
const RANKS: usize = 3;

/// A deterministic number in [0, 1).
fn uniform(k: u64) -> f64 {
    let x = (k ^ 0x9e37_79b9_7f4a_7c15)
        .wrapping_mul(6364136223846793005)
        .wrapping_add(1442695040888963407);
    let x = (x ^ (x >> 29)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    ((x ^ (x >> 32)) >> 11) as f64 / (1u64 << 53) as f64
}

/// 4000 particles in a periodic 2-D box, a third of them in a dense clump,
/// with masses that differ and a first guess of h that is off.
fn particles(domain: &Domain) -> Vec<ParticleBundle> {
    (0..N as u64)
        .map(|i| {
            let x = DVec3::new(uniform(3 * i), uniform(3 * i + 1), 0.0);
            let clump = DVec3::new(0.3, 0.6, 0.0) + 0.2 * (x - DVec3::new(0.5, 0.5, 0.0));
            let x = domain.wrap(if i % 3 == 0 { clump } else { x });
            let m = (1.0 + uniform(3 * i + 2)) / N as f64;
            let h = (1.0 + 2.0 * uniform(7 * i + 5)) / (N as f64).sqrt();
            ParticleBundle::new(i, m, x, DVec3::ZERO, 1.0, DVec3::X, h)
        })
        .collect()
}

fn world(domain: &Domain, scale: Option<SharedGridScale>) -> World {
    let mut w = World::new();
    w.insert_resource(domain.clone());
    w.insert_resource(KernelChoice(KernelKind::Gaussian));
    w.insert_resource(KernelEta(1.2));
    w.init_resource::<ParticleArrays>();
    if let Some(s) = scale {
        w.insert_resource(s);
    }
    w
}

/// (id → (h, ρ, Ω)) of the solved particles, and h_max of the guesses.
fn solve(w: &mut World) -> (Vec<Option<[u64; 3]>>, f64) {
    w.run_system_once(gather_particles).unwrap();
    let h_max = w
        .resource::<ParticleArrays>()
        .h
        .iter()
        .copied()
        .fold(0.0, f64::max);
    w.run_system_once(compute_density).unwrap();
    assert!(!w.contains_resource::<StepFailure>(), "a density failed");
    let a = w.resource::<ParticleArrays>();
    let mut out = vec![None; N];
    for s in 0..a.len() {
        if a.rated[s] {
            out[a.id[s] as usize] = Some([a.h[s], a.rho[s], a.omega[s]].map(f64::to_bits));
        }
    }
    (out, h_max)
}

#[test]
fn own_particles_with_a_halo_get_one_process_densities_bitwise() {
    let domain = Domain::periodic_box(2, DVec3::ZERO, DVec3::new(1.0, 1.0, 0.0));
    let all = particles(&domain);
    let mut one = world(&domain, None);
    one.spawn_batch(all.clone());
    let (everyone, h_max) = solve(&mut one);

    // The ranks' key ranges, and each one's halo: the others' particles
    // within 1.25 supports of max(h guess, h solved) of its own (the solve
    // looks 5% past the support of the h it is at).
    let pos: Vec<DVec3> = all.iter().map(|b| b.position.0).collect();
    let keys = KeyFrame::of(&domain, &pos).keys(&pos);
    let d = Decomposition::balanced(&keys, &vec![1.0; N], RANKS);
    let reach: Vec<f64> = all
        .iter()
        .enumerate()
        .map(|(i, b)| {
            b.smoothing_length
                .0
                .max(f64::from_bits(everyone[i].unwrap()[0]))
        })
        .collect();
    let halos = halo(&d, &keys, &pos, &reach, 1.25 * 3.0, &domain, 3);
    let scale = SharedGridScale {
        h_max,
        particles: N,
    };
    for (rank, imports) in halos.iter().enumerate() {
        let mut w = world(&domain, Some(scale));
        let own: Vec<usize> = (0..N).filter(|&i| d.rank_of(keys[i]) == rank).collect();
        w.spawn_batch(own.iter().map(|&i| all[i]));
        for &j in imports {
            let owner = d.rank_of(keys[j as usize]) as u32;
            w.spawn((all[j as usize], HaloParticle { owner }));
        }
        let (solved, _) = solve(&mut w);
        for &i in &own {
            assert_eq!(
                solved[i], everyone[i],
                "rank {rank} of {RANKS}: particle {i}'s (h, ρ, Ω) differ from one process's"
            );
        }
        let halo_solved = imports
            .iter()
            .filter(|&&j| solved[j as usize].is_some())
            .count();
        assert_eq!(halo_solved, 0, "rank {rank} solved halo particles");
        eprintln!("rank {rank}: {} own, {} halo", own.len(), imports.len());
    }
}

#[test]
fn the_bits_follow_the_grid_scale_so_every_rank_must_share_it() {
    // All particles in one process, once with the grid of their own largest
    // h and once with a grid of cells 1.5× as wide: the sums run in another
    // order and some bits change. So the test above holds because the ranks
    // share the scale, not because the order does not matter.
    let domain = Domain::periodic_box(2, DVec3::ZERO, DVec3::new(1.0, 1.0, 0.0));
    let all = particles(&domain);
    let mut own_scale = world(&domain, None);
    own_scale.spawn_batch(all.clone());
    let (reference, h_max) = solve(&mut own_scale);
    let wider = SharedGridScale {
        h_max: 1.5 * h_max,
        particles: N,
    };
    let mut other = world(&domain, Some(wider));
    other.spawn_batch(all);
    let (solved, _) = solve(&mut other);
    let differing = (0..N).filter(|&i| solved[i] != reference[i]).count();
    eprintln!("a grid of 1.5x wider cells: {differing} of {N} particles differ in some bit");
    assert!(differing > 0, "the grid's scale changed no bit");
}
