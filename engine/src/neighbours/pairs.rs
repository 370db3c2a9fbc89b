use super::grid::CellGrid;
use crate::kernels::{Kernel, KernelEval};
use glam::DVec3;
use rayon::prelude::*;
use std::ops::Range;

/// Every interacting pair, seen from both sides: particle i's neighbours are
/// `neighbours[offsets[i]..offsets[i+1]]` with their periodic image codes, all
/// j with |x_i − x_j| < R·max(h_i, h_j). Built once per step after the density
/// solve and shared by the gradient, force and cleaning loops, with the kernel
/// gradients of every entry evaluated once: |∂W/∂r|(r_ij, h_i) and (r_ij, h_j).
#[derive(Clone, Debug, Default)]
pub struct PairList {
    pub offsets: Vec<u32>,
    pub neighbours: Vec<u32>,
    pub images: Vec<u16>,
    /// −∂W(r_ij, h_i)/∂r ≥ 0.
    pub grad_i: Vec<f64>,
    /// −∂W(r_ij, h_j)/∂r ≥ 0.
    pub grad_j: Vec<f64>,
    /// Index of the same pair seen from the neighbour's side.
    pub reverse: Vec<u32>,
}

/// Particles per parallel work item: big enough to amortise the per-chunk
/// buffers, small enough to balance two threads.
const CHUNK: usize = 256;

impl PairList {
    #[inline(always)]
    pub fn range(&self, i: usize) -> Range<usize> {
        self.offsets[i] as usize..self.offsets[i + 1] as usize
    }

    pub fn total_pairs(&self) -> usize {
        self.neighbours.len()
    }

    /// Whether particle i owns the pair of entry (i → j, image `code`): the
    /// lower index, or for a particle and its own periodic image the positive
    /// shift. Pair quantities are computed by the owner, once.
    #[inline(always)]
    pub fn owns(i: usize, j: usize, code: u16) -> bool {
        i < j || (i == j && code > CellGrid::NO_SHIFT)
    }

    fn find_reverse(&self) -> Vec<u32> {
        let n = self.offsets.len() - 1;
        let per_particle: Vec<Vec<u32>> = (0..n)
            .into_par_iter()
            .with_min_len(CHUNK)
            .map(|i| {
                self.range(i)
                    .map(|k| {
                        let j = self.neighbours[k] as usize;
                        let back = CellGrid::reverse_code(self.images[k]);
                        self.range(j)
                            .find(|&kk| {
                                self.neighbours[kk] as usize == i && self.images[kk] == back
                            })
                            .expect("the pair list is symmetric") as u32
                    })
                    .collect()
            })
            .collect();
        per_particle.concat()
    }

    /// Builds the list from sorted positions and smoothing lengths.
    pub fn build<K: Kernel>(
        grid: &CellGrid,
        pos: &[DVec3],
        h: &[f64],
        kernel: &KernelEval<K>,
    ) -> PairList {
        let radius = K::RADIUS;
        let n = pos.len();
        let h_max = h.iter().cloned().fold(0.0, f64::max);
        type Chunk = (Vec<u32>, Vec<u32>, Vec<u16>, Vec<f64>, Vec<f64>);
        let chunks: Vec<Chunk> = (0..n.div_ceil(CHUNK))
            .into_par_iter()
            .map(|c| {
                let range = c * CHUNK..((c + 1) * CHUNK).min(n);
                let mut counts = Vec::with_capacity(range.len());
                let mut nb = Vec::new();
                let mut im = Vec::new();
                let (mut gi, mut gj) = (Vec::new(), Vec::new());
                for i in range {
                    let before = nb.len();
                    let hi = h[i];
                    grid.for_each_within(
                        pos,
                        pos[i],
                        radius * hi.max(h_max),
                        |j, code, _dx, r2| {
                            if j as usize == i && code == CellGrid::NO_SHIFT {
                                return;
                            }
                            let hj = h[j as usize];
                            let s = radius * hi.max(hj);
                            if r2 < s * s {
                                let r = r2.sqrt();
                                nb.push(j);
                                im.push(code);
                                gi.push(-kernel.dw_dr(r, hi));
                                gj.push(-kernel.dw_dr(r, hj));
                            }
                        },
                    );
                    counts.push((nb.len() - before) as u32);
                }
                (counts, nb, im, gi, gj)
            })
            .collect();
        let total: usize = chunks.iter().map(|c| c.1.len()).sum();
        let mut list = PairList {
            offsets: Vec::with_capacity(n + 1),
            neighbours: Vec::with_capacity(total),
            images: Vec::with_capacity(total),
            grad_i: Vec::with_capacity(total),
            grad_j: Vec::with_capacity(total),
            reverse: Vec::new(),
        };
        list.offsets.push(0);
        let mut acc = 0u32;
        for (counts, nb, im, gi, gj) in chunks {
            for c in counts {
                acc += c;
                list.offsets.push(acc);
            }
            list.neighbours.extend_from_slice(&nb);
            list.images.extend_from_slice(&im);
            list.grad_i.extend_from_slice(&gi);
            list.grad_j.extend_from_slice(&gj);
        }
        list.reverse = list.find_reverse();
        list
    }
}
