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

/// Every rank's boxes, and each rank's boxes joined (most particles are far
/// from a rank, and one test of its outer box says so).
pub struct RankBoxes {
    boxes: Vec<Vec<DomainBox>>,
    outer: Vec<DomainBox>,
}

impl RankBoxes {
    /// From each rank's boxes, in rank order.
    pub fn new(boxes: Vec<Vec<DomainBox>>) -> RankBoxes {
        let outer = boxes
            .iter()
            .map(|bs| {
                let mut all = DomainBox::empty();
                bs.iter().for_each(|b| all.join(b));
                all
            })
            .collect();
        RankBoxes { boxes, outer }
    }

    pub fn ranks(&self) -> usize {
        self.boxes.len()
    }

    /// The ranks other than `own` that need a particle at `x` with
    /// smoothing length `h` (`support`: the kernel's radius in units of h).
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
            .filter(|&r| r != own && near(&self.outer[r]) && self.boxes[r].iter().any(near))
            .collect()
    }

    /// Which of `positions` (with `h`, held by rank `own`) each rank needs:
    /// per rank, ascending indices into `positions` (none for `own`).
    /// The same lists as [`wanted_by`](Self::wanted_by) of every particle,
    /// but each particle tests only the boxes of its cell of a [`BoxGrid`].
    pub fn exports(
        &self,
        own: &[usize],
        positions: &[DVec3],
        h: &[f64],
        support: f64,
        domain: &Domain,
    ) -> Vec<Vec<u32>> {
        let h_max = h.iter().copied().fold(0.0, f64::max);
        let grid = BoxGrid::new(self, support, h_max, domain);
        let wanted_by: Vec<Vec<usize>> = (0..positions.len())
            .into_par_iter()
            .with_min_len(256)
            .map(|j| {
                let mut ranks: Vec<usize> = grid
                    .candidates(positions[j])
                    .iter()
                    .filter(|&&(r, _)| r as usize != own[j])
                    .filter(|&&(r, b)| {
                        self.boxes[r as usize][b as usize].within_reach(
                            positions[j],
                            h[j],
                            support,
                            domain,
                        )
                    })
                    .map(|&(r, _)| r as usize)
                    .collect();
                ranks.dedup();
                ranks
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

/// The boxes of every rank binned on a grid over the domain: each cell lists
/// (in rank order, then box order) the boxes that a particle in the cell
/// can be within reach of, so a particle tests a few dozen boxes, not all
/// (a 262k-particle box on 2 ranks spent 0.3 s per exchange testing them all).
struct BoxGrid {
    lo: DVec3,
    cell: DVec3,
    cells: [usize; 3],
    /// Where each cell's entries start in `entries` (CSR), and the entries:
    /// (rank, box index).
    start: Vec<u32>,
    entries: Vec<(u32, u32)>,
}

/// Cells per axis at most (3-D: 32 768 cells).
const BOX_GRID_CELLS: usize = 32;

impl BoxGrid {
    /// The grid for particles of smoothing length up to `h_max`.
    fn new(boxes: &RankBoxes, support: f64, h_max: f64, domain: &Domain) -> BoxGrid {
        let box_h = boxes
            .boxes
            .iter()
            .flatten()
            .map(|b| b.h_max)
            .fold(0.0, f64::max);
        let reach = support * h_max.max(box_h);
        let size = domain.size();
        let mut cells = [1usize; 3];
        for a in 0..domain.dim {
            let n = if reach > 0.0 {
                (size[a] / reach).floor()
            } else {
                1.0
            };
            cells[a] = (n as usize).clamp(1, BOX_GRID_CELLS);
        }
        let cell = DVec3::new(
            size.x / cells[0] as f64,
            size.y / cells[1] as f64,
            size.z / cells[2] as f64,
        );
        let total = cells[0] * cells[1] * cells[2];
        // The cells each box, grown by the reach, covers (wrapped on periodic axes).
        let covered = |b: &DomainBox| -> Vec<usize> {
            let mut span = [(0i64, 0i64); 3];
            for a in 0..3 {
                let n = cells[a] as i64;
                if a >= domain.dim || n == 1 {
                    continue;
                }
                let at = |v: f64| ((v - domain.lo[a]) / cell[a]).floor() as i64;
                // A margin far above rounding: no rounding at a cell's edge
                // (or of a periodic image) can drop a box.
                let grow = reach + 1e-9 * size[a];
                let (from, to) = (at(b.lo[a] - grow), at(b.hi[a] + grow));
                span[a] = if !domain.periodic[a] {
                    (from.clamp(0, n - 1), to.clamp(0, n - 1))
                } else if to - from + 1 >= n {
                    (0, n - 1)
                } else {
                    (from, to)
                };
            }
            let wrap = |i: i64, a: usize| i.rem_euclid(cells[a] as i64) as usize;
            let mut out = Vec::new();
            for i in span[0].0..=span[0].1 {
                for j in span[1].0..=span[1].1 {
                    for k in span[2].0..=span[2].1 {
                        out.push(wrap(i, 0) + cells[0] * (wrap(j, 1) + cells[1] * wrap(k, 2)));
                    }
                }
            }
            out
        };
        let mut pairs: Vec<(usize, u32, u32)> = Vec::new();
        for (r, bs) in boxes.boxes.iter().enumerate() {
            for (k, b) in bs.iter().enumerate().filter(|(_, b)| b.lo.x <= b.hi.x) {
                for c in covered(b) {
                    pairs.push((c, r as u32, k as u32));
                }
            }
        }
        pairs.sort_unstable();
        pairs.dedup();
        let mut start = vec![0u32; total + 1];
        for &(c, _, _) in &pairs {
            start[c + 1] += 1;
        }
        for c in 0..total {
            start[c + 1] += start[c];
        }
        let entries = pairs.into_iter().map(|(_, r, k)| (r, k)).collect();
        BoxGrid {
            lo: domain.lo,
            cell,
            cells,
            start,
            entries,
        }
    }

    /// The boxes a particle at x may be within reach of, by rank.
    fn candidates(&self, x: DVec3) -> &[(u32, u32)] {
        let at = |a: usize| {
            let i = ((x[a] - self.lo[a]) / self.cell[a]).floor();
            (i.max(0.0) as usize).min(self.cells[a] - 1)
        };
        let c = at(0) + self.cells[0] * (at(1) + self.cells[1] * at(2));
        &self.entries[self.start[c] as usize..self.start[c + 1] as usize]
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
