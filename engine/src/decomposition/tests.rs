use super::*;
use crate::domain::Domain;
use glam::DVec3;
use rand::seq::SliceRandom;
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64;

/// `n` numbers uniform in [0, 1), the same every run.
fn uniforms(n: usize, seed: u64) -> Vec<f64> {
    let mut rng = Pcg64::seed_from_u64(seed);
    (0..n).map(|_| rng.random()).collect()
}

/// `n` particles in the unit box: a third in a dense clump near (0.7, 0.3,
/// 0.6) with small h, the rest spread with h ∝ their spacing.
fn clumpy(n: usize, dim: usize) -> (Vec<DVec3>, Vec<f64>) {
    let mut rng = Pcg64::seed_from_u64(1);
    let (mut pos, mut h) = (Vec::new(), Vec::new());
    for i in 0..n {
        let z: f64 = rng.random();
        let x = DVec3::new(rng.random(), rng.random(), if dim == 3 { z } else { 0.0 });
        let r: f64 = rng.random();
        if i % 3 == 0 {
            let c = DVec3::new(0.7, 0.3, if dim == 3 { 0.6 } else { 0.0 });
            let d = x - DVec3::new(0.5, 0.5, if dim == 3 { 0.5 } else { 0.0 });
            pos.push(c + 0.1 * d);
            h.push(0.01 + 0.01 * r);
        } else {
            pos.push(x);
            h.push(0.03 + 0.03 * r);
        }
    }
    // Wrapped: the clump may reach past the box's edge.
    (pos, h)
}

fn boxes() -> Vec<Domain> {
    let mut isolated = Domain::periodic_box(3, DVec3::ZERO, DVec3::ONE);
    isolated.periodic = [false; 3];
    vec![
        Domain::periodic_box(3, DVec3::ZERO, DVec3::ONE),
        Domain::periodic_box(2, DVec3::ZERO, DVec3::ONE),
        isolated,
    ]
}

#[test]
fn the_cuts_balance_the_work_to_one_particle() {
    let (pos, _) = clumpy(5000, 3);
    let domain = &boxes()[0];
    let keys = KeyFrame::of(domain, &pos).keys(&pos);
    // Work as with individual steps: the clump's particles cost ten times more.
    let work: Vec<f64> = uniforms(pos.len(), 2)
        .into_iter()
        .enumerate()
        .map(|(i, r)| if i % 3 == 0 { 10.0 } else { 1.0 + r })
        .collect();
    let total: f64 = work.iter().sum();
    for ranks in 1..=5 {
        let d = Decomposition::balanced(&keys, &work, ranks);
        assert_eq!(d.ranks(), ranks);
        let sums = d.work_per_rank(&keys, &work);
        assert!((sums.iter().sum::<f64>() - total).abs() < 1e-9 * total);
        // No rank exceeds its share by more than the largest particle's work.
        let worst = sums.iter().cloned().fold(0.0, f64::max);
        assert!(
            worst <= total / ranks as f64 + 10.0,
            "{ranks} ranks: {sums:?}"
        );
        assert!(d.imbalance(&keys, &work) < 1.0 + 10.0 * ranks as f64 / total + 1e-12);
        // Contiguous in key order: the rank never decreases along the curve.
        let mut sorted = keys.clone();
        sorted.sort_unstable();
        assert!(
            sorted
                .windows(2)
                .all(|w| d.rank_of(w[0]) <= d.rank_of(w[1]))
        );
    }
}

#[test]
fn equal_keys_share_a_rank_and_spare_ranks_stay_empty() {
    let keys = vec![5, 5, 5, 5, 9];
    let work = vec![1.0; 5];
    let d = Decomposition::balanced(&keys, &work, 3);
    let ranks: Vec<usize> = keys.iter().map(|&k| d.rank_of(k)).collect();
    assert!(ranks[..4].iter().all(|&r| r == ranks[0]), "{ranks:?}");
    let d = Decomposition::balanced(&[1, 2], &[1.0, 1.0], 4);
    let sums = d.work_per_rank(&[1, 2], &[1.0, 1.0]);
    assert_eq!(sums.iter().sum::<f64>(), 2.0);
    assert_eq!(sums.iter().filter(|&&w| w > 0.0).count(), 2);
}

/// The squared distance of two positions over the nearest periodic image.
fn distance2(a: DVec3, b: DVec3, domain: &Domain) -> f64 {
    let len = domain.size();
    (0..domain.dim)
        .map(|k| {
            let mut d = (a[k] - b[k]).abs();
            if domain.periodic[k] {
                d = d.min(len[k] - d);
            }
            d * d
        })
        .sum()
}

#[test]
fn every_partner_across_a_border_is_in_the_halo() {
    let support = 2.0;
    for domain in boxes() {
        let (pos, h) = clumpy(1500, domain.dim);
        let pos: Vec<DVec3> = pos.iter().map(|&x| domain.wrap(x)).collect();
        let keys = KeyFrame::of(&domain, &pos).keys(&pos);
        let work: Vec<f64> = (0..pos.len())
            .map(|i| 1.0 + (i % 3 == 0) as u8 as f64)
            .collect();
        for ranks in [2, 3, 4] {
            let d = Decomposition::balanced(&keys, &work, ranks);
            for level in [2, 4] {
                let halos = halo(&d, &keys, &pos, &h, support, &domain, level);
                let rank = |i: usize| d.rank_of(keys[i]);
                for (r, list) in halos.iter().enumerate() {
                    assert!(list.windows(2).all(|w| w[0] < w[1]));
                    assert!(
                        list.iter().all(|&j| rank(j as usize) != r),
                        "own particle imported"
                    );
                    // A halo, not everything: the far side of the box stays out.
                    let others = (0..pos.len()).filter(|&j| rank(j) != r).count();
                    assert!(list.len() < others, "rank {r} imports all {others}");
                }
                for i in 0..pos.len() {
                    for j in 0..pos.len() {
                        let reach = support * h[i].max(h[j]);
                        if rank(i) != rank(j) && distance2(pos[i], pos[j], &domain) < reach * reach
                        {
                            assert!(
                                halos[rank(i)].binary_search(&(j as u32)).is_ok(),
                                "{}-D, {ranks} ranks, level {level}: {j} missing for {i}",
                                domain.dim
                            );
                        }
                    }
                }
            }
        }
    }
}

#[test]
fn the_same_for_any_number_of_threads() {
    let domain = &boxes()[0];
    let (pos, h) = clumpy(3000, 3);
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .expect("a thread pool");
        pool.install(|| {
            let keys = KeyFrame::of(domain, &pos).keys(&pos);
            let work: Vec<f64> = uniforms(pos.len(), 3).iter().map(|r| 1.0 + r).collect();
            let d = Decomposition::balanced(&keys, &work, 3);
            let halos = halo(&d, &keys, &pos, &h, 2.0, domain, 3);
            (d, halos)
        })
    };
    assert_eq!(run(1), run(3));
}

#[test]
fn the_cuts_do_not_depend_on_the_order_of_the_particles() {
    // Many equal keys with unequal work: the running sum meets them in an order
    // fixed by the keys and the work alone.
    let keys: Vec<u64> = (0..4000u64).map(|i| (i * 7919) % 97).collect();
    let work: Vec<f64> = uniforms(keys.len(), 4).iter().map(|r| 0.1 + r).collect();
    let d = Decomposition::balanced(&keys, &work, 4);
    let mut order: Vec<usize> = (0..keys.len()).collect();
    order.shuffle(&mut Pcg64::seed_from_u64(5));
    let shuffled = |v: &[f64]| order.iter().map(|&i| v[i]).collect::<Vec<f64>>();
    let keys2: Vec<u64> = order.iter().map(|&i| keys[i]).collect();
    let work2 = shuffled(&work);
    assert_eq!(d, Decomposition::balanced(&keys2, &work2, 4));
    let bits = |v: Vec<f64>| v.into_iter().map(f64::to_bits).collect::<Vec<u64>>();
    assert_eq!(
        bits(d.work_per_rank(&keys, &work)),
        bits(d.work_per_rank(&keys2, &work2))
    );
}

#[test]
fn the_tree_walks_exports_are_every_particles_brute_force_ranks() {
    let support = 2.0;
    for domain in boxes() {
        let (pos, h) = clumpy(2000, domain.dim);
        // Periodic boxes hold wrapped positions; the isolated one keeps the
        // clump reaching past its edge.
        let pos: Vec<DVec3> = match domain.periodic[0] {
            true => pos.iter().map(|&x| domain.wrap(x)).collect(),
            false => pos,
        };
        let keys = KeyFrame::of(&domain, &pos).keys(&pos);
        for ranks in [2, 3, 4] {
            let d = Decomposition::balanced(&keys, &vec![1.0; pos.len()], ranks);
            for level in [2, 4] {
                let boxes = RankBoxes::new(domain_boxes(&d, &keys, &pos, &h, level));
                let own: Vec<usize> = keys.iter().map(|&k| d.rank_of(k)).collect();
                let lists = boxes.exports(&own, &pos, &h, support, &domain);
                let mut brute = vec![Vec::new(); ranks];
                for j in 0..pos.len() {
                    for r in boxes.wanted_by(own[j], pos[j], h[j], support, &domain) {
                        brute[r].push(j as u32);
                    }
                }
                assert_eq!(
                    lists, brute,
                    "{}-D, {ranks} ranks, level {level}",
                    domain.dim
                );
            }
        }
    }
}
