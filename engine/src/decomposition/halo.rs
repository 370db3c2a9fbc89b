//! Which particles each rank must import: those of other ranks within the
//! interaction radius of one of its own.
//!
//! A rank's particles are covered by boxes, one per occupied Morton cell of a
//! chosen level, each the tight bounds of its particles with their largest h.
//! Particle j of another rank is imported when it is nearer to such a box than
//! R·max(h_j, h_box): every pair (i, j) with |x_i − x_j| < R·max(h_i, h_j) and
//! i in the box then has j imported (the gather-and-scatter radius of the
//! density and force loops), and a few more.

use super::keys::cell_of;
use super::split::Decomposition;
use crate::domain::Domain;
use bevy_ecs::prelude::*;
use glam::DVec3;
use rayon::prelude::*;

/// The bounds of some of one rank's particles and their largest h.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DomainBox {
    pub lo: DVec3,
    pub hi: DVec3,
    pub h_max: f64,
}

impl DomainBox {
    fn empty() -> DomainBox {
        DomainBox {
            lo: DVec3::splat(f64::INFINITY),
            hi: DVec3::splat(f64::NEG_INFINITY),
            h_max: 0.0,
        }
    }

    fn add(&mut self, x: DVec3, h: f64) {
        self.lo = self.lo.min(x);
        self.hi = self.hi.max(x);
        self.h_max = self.h_max.max(h);
    }

    fn join(&mut self, b: &DomainBox) {
        self.lo = self.lo.min(b.lo);
        self.hi = self.hi.max(b.hi);
        self.h_max = self.h_max.max(b.h_max);
    }

    /// The squared distance from x to the box, over the nearest periodic image.
    /// Whether a particle at x with smoothing length h is within reach of
    /// the box (`support`: the kernel's radius in units of h).
    fn within_reach(&self, x: DVec3, h: f64, support: f64, domain: &Domain) -> bool {
        let reach = support * h.max(self.h_max);
        self.lo.x <= self.hi.x && self.distance2(x, domain) < reach * reach
    }

    fn distance2(&self, x: DVec3, domain: &Domain) -> f64 {
        let len = domain.size();
        (0..domain.dim)
            .map(|a| {
                let gap = |v: f64| (self.lo[a] - v).max(v - self.hi[a]).max(0.0);
                let d = if domain.periodic[a] {
                    gap(x[a]).min(gap(x[a] - len[a])).min(gap(x[a] + len[a]))
                } else {
                    gap(x[a])
                };
                d * d
            })
            .sum()
    }
}

/// Marks a particle that another rank owns, held here as a neighbour of
/// this rank's own (a halo particle): its state is the owner's, sent at
/// each exchange; this rank never evolves it.
#[derive(Component, Clone, Copy, Debug, PartialEq, Eq)]
pub struct HaloParticle {
    pub owner: u32,
}

/// Each rank's boxes: one per occupied Morton cell of `level` (2^level cells
/// per axis), in key order.
pub fn domain_boxes(
    decomposition: &Decomposition,
    keys: &[u64],
    positions: &[DVec3],
    h: &[f64],
    level: u32,
) -> Vec<Vec<DomainBox>> {
    let mut cells: Vec<(usize, u64, u32)> = (0..keys.len() as u32)
        .map(|i| {
            let k = keys[i as usize];
            (decomposition.rank_of(k), cell_of(k, level), i)
        })
        .collect();
    cells.sort_unstable();
    let mut boxes = vec![Vec::new(); decomposition.ranks()];
    let mut last = None;
    for (rank, cell, i) in cells {
        if last != Some((rank, cell)) {
            boxes[rank].push(DomainBox::empty());
            last = Some((rank, cell));
        }
        let b = boxes[rank].last_mut().expect("just pushed");
        b.add(positions[i as usize], h[i as usize]);
    }
    boxes
}

/// Every rank's boxes, and over each rank's a tree of joined boxes: most
/// particles are far from a rank, and one test of its root says so; a
/// particle near one descends to a box in reach or prunes every branch
/// (a joined box holds its children and their largest h, so the test of
/// reach, `DomainBox::within_reach`, passes for it when it passes for any child).
pub struct RankBoxes {
    boxes: Vec<Vec<DomainBox>>,
    trees: Vec<BoxTree>,
}

/// A rank's boxes (in key order, so that neighbouring boxes are near in
/// space) as the leaves of a binary tree in heap layout: node 1 is the root,
/// node i has children 2i and 2i + 1, leaf k is node `leaves + k`.
struct BoxTree {
    leaves: usize,
    nodes: Vec<DomainBox>,
}

impl BoxTree {
    fn new(boxes: &[DomainBox]) -> BoxTree {
        let leaves = boxes.len().next_power_of_two();
        let mut nodes = vec![DomainBox::empty(); 2 * leaves];
        nodes[leaves..leaves + boxes.len()].copy_from_slice(boxes);
        for i in (1..leaves).rev() {
            let mut joined = nodes[2 * i];
            joined.join(&nodes[2 * i + 1]);
            nodes[i] = joined;
        }
        BoxTree { leaves, nodes }
    }

    /// Whether any leaf passes `near` (which must pass for a node whenever it
    /// passes for one of its children).
    fn any(&self, near: impl Fn(&DomainBox) -> bool) -> bool {
        let mut stack = vec![1usize];
        while let Some(i) = stack.pop() {
            if !near(&self.nodes[i]) {
                continue;
            }
            if i >= self.leaves {
                return true;
            }
            stack.extend([2 * i + 1, 2 * i]);
        }
        false
    }
}

impl RankBoxes {
    /// From each rank's boxes, in rank order.
    pub fn new(boxes: Vec<Vec<DomainBox>>) -> RankBoxes {
        let trees = boxes.iter().map(|bs| BoxTree::new(bs)).collect();
        RankBoxes { boxes, trees }
    }

    pub fn ranks(&self) -> usize {
        self.boxes.len()
    }

    /// The ranks other than `own` that need a particle at `x` with
    /// smoothing length `h` (`support`: the kernel's radius in units of h),
    /// by testing every box of every rank: what [`exports`](Self::exports)
    /// must agree with.
    pub fn wanted_by(
        &self,
        own: usize,
        x: DVec3,
        h: f64,
        support: f64,
        domain: &Domain,
    ) -> Vec<usize> {
        let near = |b: &DomainBox| b.within_reach(x, h, support, domain);
        (0..self.ranks())
            .filter(|&r| r != own && self.boxes[r].iter().any(near))
            .collect()
    }

    /// Which of `positions` (with `h`, held by rank `own`) each rank needs:
    /// per rank, ascending indices into `positions` (none for `own`). The
    /// same lists as [`wanted_by`](Self::wanted_by) of every particle, from
    /// a walk of each rank's tree of boxes.
    pub fn exports(
        &self,
        own: &[usize],
        positions: &[DVec3],
        h: &[f64],
        support: f64,
        domain: &Domain,
    ) -> Vec<Vec<u32>> {
        self.exports_of(own, positions, h, support, domain, |_| true)
    }

    /// [`exports`](Self::exports) of the particles `of` marks only.
    pub fn exports_of(
        &self,
        own: &[usize],
        positions: &[DVec3],
        h: &[f64],
        support: f64,
        domain: &Domain,
        of: impl Fn(usize) -> bool + Sync,
    ) -> Vec<Vec<u32>> {
        let wanted_by: Vec<Vec<usize>> = (0..positions.len())
            .into_par_iter()
            .with_min_len(256)
            .map(|j| {
                if !of(j) {
                    return Vec::new();
                }
                let near = |b: &DomainBox| b.within_reach(positions[j], h[j], support, domain);
                (0..self.ranks())
                    .filter(|&r| r != own[j] && self.trees[r].any(near))
                    .collect()
            })
            .collect();
        let mut lists = vec![Vec::new(); self.ranks()];
        for (j, ranks) in wanted_by.iter().enumerate() {
            for &r in ranks {
                lists[r].push(j as u32);
            }
        }
        lists
    }
}

/// For each rank, the particles of other ranks it imports (ascending index),
/// with `support` the kernel's radius in units of h: all particles in one
/// place (the distributed form is [`RankBoxes::exports`] of each rank's own).
pub fn halo(
    decomposition: &Decomposition,
    keys: &[u64],
    positions: &[DVec3],
    h: &[f64],
    support: f64,
    domain: &Domain,
    level: u32,
) -> Vec<Vec<u32>> {
    let boxes = RankBoxes::new(domain_boxes(decomposition, keys, positions, h, level));
    let own: Vec<usize> = keys.iter().map(|&k| decomposition.rank_of(k)).collect();
    boxes.exports(&own, positions, h, support, domain)
}
