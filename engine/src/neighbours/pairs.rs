use super::grid::CellGrid;
use glam::DVec3;
use rayon::prelude::*;
use std::ops::Range;

/// Every interacting pair, seen from both sides: particle i's neighbours are
/// `neighbours[offsets[i]..offsets[i+1]]` with their periodic image codes, all
/// j with |x_i − x_j| < R·max(h_i, h_j). Built once per step after the density
/// solve and shared by the gradient, force and cleaning loops.
#[derive(Clone, Debug, Default)]
pub struct PairList {
    pub offsets: Vec<u32>,
    pub neighbours: Vec<u32>,
    pub images: Vec<u16>,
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

    /// Builds the list from sorted positions and smoothing lengths; `radius`
    /// is the kernel support in units of h.
    pub fn build(grid: &CellGrid, pos: &[DVec3], h: &[f64], radius: f64) -> PairList {
        let n = pos.len();
        let h_max = h.iter().cloned().fold(0.0, f64::max);
        let chunks: Vec<(Vec<u32>, Vec<u32>, Vec<u16>)> = (0..n.div_ceil(CHUNK))
            .into_par_iter()
            .map(|c| {
                let range = c * CHUNK..((c + 1) * CHUNK).min(n);
                let mut counts = Vec::with_capacity(range.len());
                let mut nb = Vec::new();
                let mut im = Vec::new();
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
                            let s = radius * hi.max(h[j as usize]);
                            if r2 < s * s {
                                nb.push(j);
                                im.push(code);
                            }
                        },
                    );
                    counts.push((nb.len() - before) as u32);
                }
                (counts, nb, im)
            })
            .collect();
        let total: usize = chunks.iter().map(|c| c.1.len()).sum();
        let mut list = PairList {
            offsets: Vec::with_capacity(n + 1),
            neighbours: Vec::with_capacity(total),
            images: Vec::with_capacity(total),
        };
        list.offsets.push(0);
        let mut acc = 0u32;
        for (counts, nb, im) in chunks {
            for c in counts {
                acc += c;
                list.offsets.push(acc);
            }
            list.neighbours.extend_from_slice(&nb);
            list.images.extend_from_slice(&im);
        }
        list
    }
}
