use super::*;
use crate::domain::Domain;
use glam::DVec3;

/// Brute-force list of (j, shift) images within `radius`, for comparison.
fn brute(domain: &Domain, pos: &[DVec3], x: DVec3, radius: f64) -> Vec<(usize, [i64; 3])> {
    let len = domain.size();
    let k = |a: usize| {
        if a < domain.dim && domain.periodic[a] {
            (radius / len[a]).ceil() as i64 + 1
        } else {
            0
        }
    };
    let mut out = Vec::new();
    for (j, &xj) in pos.iter().enumerate() {
        for wz in -k(2)..=k(2) {
            for wy in -k(1)..=k(1) {
                for wx in -k(0)..=k(0) {
                    let s = DVec3::new(wx as f64 * len.x, wy as f64 * len.y, wz as f64 * len.z);
                    if (x - xj - s).length() < radius {
                        out.push((j, [wx, wy, wz]));
                    }
                }
            }
        }
    }
    out.sort();
    out
}

fn pseudo_random_positions(domain: &Domain, n: usize) -> Vec<DVec3> {
    // A fixed low-discrepancy sequence: reproducible without an RNG.
    let g = [
        0.754_877_666_246_692_7,
        0.569_840_290_998_053_3,
        0.430_159_709_001_946_7,
    ];
    (0..n)
        .map(|i| {
            let mut x = domain.lo;
            for a in 0..domain.dim {
                x[a] += domain.size()[a] * ((0.5 + g[a] * i as f64) % 1.0);
            }
            x
        })
        .collect()
}

#[test]
fn grid_search_finds_particles_beyond_a_wall() {
    // Wall layers lie outside the box on a non-periodic axis; the grid clamps
    // them into the edge cells, and a search must still find them.
    let domain = Domain {
        periodic: [true, false, false],
        ..Domain::periodic_box(2, DVec3::ZERO, DVec3::new(0.25, 1.0, 0.0))
    };
    let mut pos = pseudo_random_positions(&domain, 200);
    for i in 0..40 {
        let x = 0.25 * (i as f64 + 0.5) / 40.0;
        pos.push(DVec3::new(x, -0.01 - 0.02 * (i % 4) as f64, 0.0));
        pos.push(DVec3::new(x, 1.01 + 0.02 * (i % 4) as f64, 0.0));
    }
    for cell in [0.02, 0.05, 0.1] {
        let (grid, perm) = CellGrid::build(&domain, &pos, cell);
        let sorted: Vec<DVec3> = perm.iter().map(|&p| pos[p as usize]).collect();
        for &x in &pos {
            for radius in [0.03, 0.08] {
                let mut found = Vec::new();
                grid.for_each_within(&sorted, x, radius, |j, code, _, _| {
                    let w = (grid.shift(code).x / 0.25).round() as i64;
                    found.push((perm[j as usize] as usize, [w, 0, 0]));
                });
                found.sort();
                assert_eq!(
                    found,
                    brute(&domain, &pos, x, radius),
                    "x {x}, radius {radius}"
                );
            }
        }
    }
}

#[test]
fn grid_search_matches_brute_force_with_images() {
    for (domain, radii) in [
        (
            Domain::periodic_box(2, DVec3::ZERO, DVec3::new(1.0, 2.0, 0.0)),
            vec![0.05, 0.3, 1.3],
        ),
        (
            Domain::periodic_box(3, DVec3::splat(-1.0), DVec3::ONE),
            vec![0.2, 0.7, 2.5],
        ),
        (
            Domain {
                periodic: [true, false, false],
                ..Domain::periodic_box(2, DVec3::ZERO, DVec3::ONE)
            },
            vec![0.1, 0.6],
        ),
    ] {
        let pos = pseudo_random_positions(&domain, 300);
        for &radius in &radii {
            let (grid, perm) = CellGrid::build(&domain, &pos, 0.15);
            let sorted: Vec<DVec3> = perm.iter().map(|&p| pos[p as usize]).collect();
            for &x in pos.iter().step_by(17) {
                let mut found = Vec::new();
                grid.for_each_within(&sorted, x, radius, |j, code, dx, r2| {
                    let s = grid.shift(code);
                    assert_eq!(dx, image_dx(x, sorted[j as usize], s));
                    assert!((dx.length_squared() - r2).abs() < 1e-15);
                    let len = domain.size();
                    let w = [
                        (s.x / len.x).round() as i64,
                        (s.y / len.y).round() as i64,
                        if domain.dim == 3 {
                            (s.z / len.z).round() as i64
                        } else {
                            0
                        },
                    ];
                    found.push((perm[j as usize] as usize, w));
                });
                found.sort();
                assert_eq!(found, brute(&domain, &pos, x, radius), "radius {radius}");
            }
        }
    }
}

#[test]
fn coincident_particles_pair_without_a_direction() {
    // Two particles at one point (round-off can merge close pairs): their
    // pair has r = 0 and no unit vector; 1/r would make e_ij NaN.
    let domain = Domain::periodic_box(2, DVec3::ZERO, DVec3::ONE);
    let mut pos = pseudo_random_positions(&domain, 100);
    pos[1] = pos[0];
    let h = vec![0.15; pos.len()];
    let (grid, perm) = CellGrid::build(&domain, &pos, 0.3);
    let sp: Vec<DVec3> = perm.iter().map(|&p| pos[p as usize]).collect();
    let list = PairList::build(
        Search::Grid(&grid),
        &sp,
        &h,
        &crate::kernels::KernelEval::<crate::kernels::CubicSpline>::new(2),
    );
    let zero: Vec<usize> = (0..list.total_pairs())
        .filter(|&k| list.distance(k) == 0.0)
        .collect();
    assert_eq!(zero.len(), 2, "one pair, seen from both sides");
    for k in zero {
        assert_eq!(list.inv_r[k], 0.0);
        assert_eq!(list.grad_i[k], 0.0);
    }
    assert!(list.inv_r.iter().all(|v| v.is_finite()));
}

#[test]
fn pair_list_is_symmetric() {
    let domain = Domain::periodic_box(2, DVec3::ZERO, DVec3::ONE);
    let pos = pseudo_random_positions(&domain, 400);
    let h: Vec<f64> = (0..pos.len())
        .map(|i| 0.03 + 0.02 * ((i * 7) % 5) as f64)
        .collect();
    let (grid, perm) = CellGrid::build(&domain, &pos, 0.1);
    let sp: Vec<DVec3> = perm.iter().map(|&p| pos[p as usize]).collect();
    let sh: Vec<f64> = perm.iter().map(|&p| h[p as usize]).collect();
    let list = PairList::build(
        Search::Grid(&grid),
        &sp,
        &sh,
        &crate::kernels::KernelEval::<crate::kernels::CubicSpline>::new(2),
    );
    assert_eq!(2 * list.pair_count(), list.total_pairs());
    let mut seen = vec![0u32; list.pair_count()];
    for k in 0..list.total_pairs() {
        seen[list.pair_of[k] as usize] += 1;
    }
    assert!(
        seen.iter().all(|&c| c == 2),
        "every pair has exactly two entries"
    );
    for i in 0..sp.len() {
        for k in list.range(i) {
            let j = list.neighbours[k] as usize;
            let kk = list.reverse[k] as usize;
            assert!(
                list.range(j).contains(&kk),
                "pair ({i},{j}) missing its reverse"
            );
            assert_eq!(list.neighbours[kk] as usize, i);
            assert_eq!(grid.shift(list.images[kk]), -grid.shift(list.images[k]));
            assert_eq!(list.reverse[kk] as usize, k);
            assert_ne!(
                PairList::owns(i, j, list.images[k]),
                PairList::owns(j, i, list.images[kk])
            );
            let r = image_dx(sp[i], sp[j], grid.shift(list.images[k])).length();
            let kern = crate::kernels::KernelEval::<crate::kernels::CubicSpline>::new(2);
            assert_eq!(list.grad_i[k], -kern.dw_dr(r, sh[i]));
            assert_eq!(list.grad_j[k], -kern.dw_dr(r, sh[j]));
            let dx = image_dx(sp[i], sp[j], grid.shift(list.images[k]));
            assert!(dx.length() < 2.0 * sh[i].max(sh[j]));
            assert_eq!(list.inv_r[k], 1.0 / r);
            assert_eq!(list.inv_r[kk], list.inv_r[k]);
            // Both entries name the same pair, and it is one of its owner's.
            assert_eq!(list.pair_of[k], list.pair_of[kk]);
            let owner = if PairList::owns(i, j, list.images[k]) {
                i
            } else {
                j
            };
            let own = list.owned_offsets[owner]..list.owned_offsets[owner + 1];
            assert!(own.contains(&list.pair_of[k]));
        }
    }
}

#[test]
fn rebuilding_a_used_list_equals_a_fresh_build() {
    // The rebuild overwrites stale buffers instead of zeroing them: a list that
    // held more entries before must not keep any of them.
    let domain = Domain::periodic_box(2, DVec3::ZERO, DVec3::ONE);
    let pos = pseudo_random_positions(&domain, 300);
    let (grid, perm) = CellGrid::build(&domain, &pos, 0.1);
    let sp: Vec<DVec3> = perm.iter().map(|&p| pos[p as usize]).collect();
    let kern = crate::kernels::KernelEval::<crate::kernels::CubicSpline>::new(2);
    let wide = vec![0.06; sp.len()];
    let narrow: Vec<f64> = (0..sp.len())
        .map(|i| 0.02 + 0.01 * (i % 3) as f64)
        .collect();
    let mut used = PairList::build(Search::Grid(&grid), &sp, &wide, &kern);
    used.clear();
    assert_eq!(used.total_pairs(), 0);
    used.rebuild(
        Search::Grid(&grid),
        &sp,
        &narrow,
        &vec![true; sp.len()],
        None,
        &kern,
    );
    let fresh = PairList::build(Search::Grid(&grid), &sp, &narrow, &kern);
    assert!(
        fresh.total_pairs() < PairList::build(Search::Grid(&grid), &sp, &wide, &kern).total_pairs()
    );
    assert_eq!(used.offsets, fresh.offsets);
    assert_eq!(used.neighbours, fresh.neighbours);
    assert_eq!(used.images, fresh.images);
    assert_eq!(used.grad_i, fresh.grad_i);
    assert_eq!(used.grad_j, fresh.grad_j);
    assert_eq!(used.reverse, fresh.reverse);
    assert_eq!(used.inv_r, fresh.inv_r);
    assert_eq!(used.pair_of, fresh.pair_of);
    assert_eq!(used.owned_offsets, fresh.owned_offsets);
}

#[test]
fn a_list_of_some_rows_matches_the_full_list_there() {
    // With individual time steps only some particles get lists: theirs must be
    // the full build's, with reverse entries (and pair numbers) exactly where the
    // other side has a list too.
    let domain = Domain::periodic_box(2, DVec3::ZERO, DVec3::ONE);
    let pos = pseudo_random_positions(&domain, 300);
    let (grid, perm) = CellGrid::build(&domain, &pos, 0.1);
    let sp: Vec<DVec3> = perm.iter().map(|&p| pos[p as usize]).collect();
    let kern = crate::kernels::KernelEval::<crate::kernels::CubicSpline>::new(2);
    let h: Vec<f64> = (0..sp.len())
        .map(|i| 0.03 + 0.01 * (i % 3) as f64)
        .collect();
    let rows: Vec<bool> = (0..sp.len()).map(|i| i % 3 != 0).collect();
    let full = PairList::build(Search::Grid(&grid), &sp, &h, &kern);
    let mut part = PairList::default();
    part.rebuild(Search::Grid(&grid), &sp, &h, &rows, None, &kern);
    let mut unmatched = 0;
    for i in 0..sp.len() {
        if !rows[i] {
            assert!(part.range(i).is_empty());
            continue;
        }
        let (a, b) = (full.range(i), part.range(i));
        assert_eq!(full.neighbours[a.clone()], part.neighbours[b.clone()]);
        assert_eq!(full.grad_j[a], part.grad_j[b.clone()]);
        for k in b {
            let j = part.neighbours[k] as usize;
            if rows[j] {
                let kk = part.reverse[k] as usize;
                assert_eq!(part.neighbours[kk] as usize, i);
                assert_eq!(part.pair_of[kk], part.pair_of[k]);
            } else {
                unmatched += 1;
                assert_eq!(part.reverse[k], PairList::NONE);
                let numbered = part.pair_of[k] != PairList::NONE;
                assert_eq!(numbered, PairList::owns(i, j, part.images[k]));
            }
        }
    }
    assert!(unmatched > 0, "the mask leaves some pairs half-listed");
}

/// A cloud with a dense core in an isolated box: h from 0.002 to 0.3.
fn clumpy_isolated(n: usize) -> (Domain, Vec<DVec3>, Vec<f64>) {
    let domain = Domain {
        dim: 3,
        lo: DVec3::ZERO,
        hi: DVec3::splat(5.0),
        periodic: [false; 3],
    };
    let u = pseudo_random_positions(&domain, n);
    let c = DVec3::splat(2.5);
    let (mut pos, mut h) = (Vec::new(), Vec::new());
    for (i, x) in u.iter().enumerate() {
        // Squeeze radially: r ∝ s³ puts most particles near the centre.
        let d = (*x - c) / 2.5;
        let s = d.length().min(1.0);
        let r = 2.0 * s * s * s;
        pos.push(c + d.normalize_or_zero() * r);
        h.push(0.002 + 0.3 * s * s * s + 1e-4 * (i % 7) as f64);
    }
    (domain, pos, h)
}

/// [`clumpy_isolated`] in the grid's sorted order, with its grid.
fn clumpy_isolated_sorted(n: usize) -> (CellGrid, Vec<DVec3>, Vec<f64>) {
    let (domain, pos, h) = clumpy_isolated(n);
    let h_max = h.iter().cloned().fold(0.0, f64::max);
    let (grid, perm) = CellGrid::build(&domain, &pos, 2.0 * h_max * 0.55);
    let sp = perm.iter().map(|&p| pos[p as usize]).collect();
    let sh = perm.iter().map(|&p| h[p as usize]).collect();
    (grid, sp, sh)
}

#[test]
fn the_octree_finds_the_same_pairs_and_neighbours_as_the_grid() {
    let (grid, sp, sh) = clumpy_isolated_sorted(3000);
    let tree = NeighbourTree::build(&sp, &sh);
    let kern = crate::kernels::KernelEval::<crate::kernels::CubicSpline>::new(3);
    let from_grid = PairList::build(Search::Grid(&grid), &sp, &sh, &kern);
    let from_tree = PairList::build(Search::Tree(&tree), &sp, &sh, &kern);
    assert!(from_grid.total_pairs() > 20 * sp.len());
    assert_eq!(from_grid.offsets, from_tree.offsets);
    assert_eq!(from_grid.neighbours, from_tree.neighbours);
    assert_eq!(from_grid.inv_r, from_tree.inv_r);
    assert_eq!(from_grid.pair_of, from_tree.pair_of);
    // Plain radius searches: the same set (in another order).
    for i in (0..sp.len()).step_by(37) {
        for radius in [2.0 * sh[i], 0.5] {
            let (mut a, mut b) = (Vec::new(), Vec::new());
            grid.for_each_within(&sp, sp[i], radius, |j, _, _, _| a.push(j));
            tree.for_each_within(&sp, sp[i], radius, |j, _, _, _| b.push(j));
            a.sort();
            b.sort();
            assert_eq!(a, b, "particle {i}, radius {radius}");
        }
    }
}

#[test]
fn the_lists_around_some_particles_hold_their_neighbours_by_tree_and_grid() {
    let (grid, sp, sh) = clumpy_isolated_sorted(3000);
    let tree = NeighbourTree::build(&sp, &sh);
    let kern = crate::kernels::KernelEval::<crate::kernels::CubicSpline>::new(3);
    let rated: Vec<bool> = (0..sp.len()).map(|i| i % 7 == 3).collect();
    // Brute force: the rated particles and all j with r < R·max(h_i, h_j).
    let r = <crate::kernels::CubicSpline as crate::kernels::Kernel>::RADIUS;
    let expected: Vec<bool> = (0..sp.len())
        .map(|j| (0..sp.len()).any(|i| rated[i] && (sp[i] - sp[j]).length() < r * sh[i].max(sh[j])))
        .collect();
    let count = |v: &[bool]| v.iter().filter(|&&b| b).count();
    assert!(
        count(&expected) > 2 * count(&rated),
        "the neighbours are marked too"
    );
    for search in [Search::Grid(&grid), Search::Tree(&tree)] {
        let mut around = PairList::default();
        let near = around.rebuild_around(search, &sp, &sh, &rated, None, &kern);
        assert_eq!(near, expected);
        // The rated rows as one search of those rows gives them; the other
        // rows those entries of theirs whose partner is rated.
        let mut once = PairList::default();
        once.rebuild(search, &sp, &sh, &near, None, &kern);
        for i in 0..sp.len() {
            let want: Vec<(u32, u16)> = once
                .range(i)
                .filter(|&k| rated[i] || rated[once.neighbours[k] as usize])
                .map(|k| (once.neighbours[k], once.images[k]))
                .collect();
            let got: Vec<(u32, u16)> = around
                .range(i)
                .map(|k| (around.neighbours[k], around.images[k]))
                .collect();
            assert_eq!(got, want, "row {i}");
        }
        // Every entry has its reverse, with the same r and swapped gradients.
        for i in 0..sp.len() {
            for k in around.range(i) {
                let back = around.reverse[k] as usize;
                assert_eq!(around.neighbours[back] as usize, i);
                assert_eq!(around.inv_r[back], around.inv_r[k]);
                assert_eq!(around.grad_j[k], around.grad_i[back]);
            }
        }
    }
}

#[test]
fn particles_kept_apart_list_no_pair_of_two_of_them() {
    let (grid, sp, sh) = clumpy_isolated_sorted(3000);
    let tree = NeighbourTree::build(&sp, &sh);
    let kern = crate::kernels::KernelEval::<crate::kernels::CubicSpline>::new(3);
    // A third of the particles are another rank's copies; some of every kind are rated.
    let apart: Vec<bool> = (0..sp.len()).map(|i| i % 3 == 1).collect();
    let rated: Vec<bool> = (0..sp.len()).map(|i| i % 5 < 2).collect();
    for search in [Search::Grid(&grid), Search::Tree(&tree)] {
        let mut free = PairList::default();
        let near_free = free.rebuild_around(search, &sp, &sh, &rated, None, &kern);
        let mut kept = PairList::default();
        let near_kept = kept.rebuild_around(search, &sp, &sh, &rated, Some(&apart), &kern);
        let mut between = 0;
        for i in 0..sp.len() {
            // The unrestricted list less its entries between two apart particles.
            let want: Vec<(u32, u16, f64)> = free
                .range(i)
                .filter(|&k| !(apart[i] && apart[free.neighbours[k] as usize]))
                .map(|k| (free.neighbours[k], free.images[k], free.grad_i[k]))
                .collect();
            between += free.range(i).len() - want.len();
            let got: Vec<(u32, u16, f64)> = kept
                .range(i)
                .map(|k| (kept.neighbours[k], kept.images[k], kept.grad_i[k]))
                .collect();
            assert_eq!(got, want, "row {i}");
            if !apart[i] {
                assert_eq!(near_kept[i], near_free[i], "row {i}");
            }
        }
        assert!(between > 1000, "the case has pairs between apart particles");
    }
}
