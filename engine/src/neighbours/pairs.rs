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

    /// The entry of the pair (j → i) for every entry (i → j), in one sequential
    /// sweep: each particle's neighbours are sorted by (index, image code), so
    /// taking i in increasing order, the entries of j's list that point back to
    /// i come next in j's list (all lower indices have been matched already).
    fn find_reverse(&self) -> Vec<u32> {
        let n = self.offsets.len() - 1;
        let mut cursor: Vec<u32> = self.offsets[..n].to_vec();
        let mut reverse = vec![0u32; self.neighbours.len()];
        for i in 0..n {
            let r = self.range(i);
            let mut k = r.start;
            while k < r.end {
                let j = self.neighbours[k] as usize;
                // The entries i → j (one per periodic image; usually one).
                let group = (k..r.end)
                    .take_while(|&q| self.neighbours[q] as usize == j)
                    .count();
                let back = cursor[j] as usize;
                for (rev, &code) in reverse[k..k + group]
                    .iter_mut()
                    .zip(&self.images[k..k + group])
                {
                    let want = CellGrid::reverse_code(code);
                    let found = (back..back + group)
                        .find(|&b| self.images[b] == want)
                        .expect("the pair list is symmetric");
                    debug_assert_eq!(self.neighbours[found] as usize, i);
                    *rev = found as u32;
                }
                cursor[j] += group as u32;
                k += group;
            }
        }
        reverse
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
        // Per chunk: neighbour counts, then (j, image, r) of every entry, each
        // particle's entries sorted by (j, image) for the reverse search.
        type Chunk = (Vec<u32>, Vec<(u32, u16, f64)>);
        let chunks: Vec<Chunk> = (0..n.div_ceil(CHUNK))
            .into_par_iter()
            .map(|c| {
                let range = c * CHUNK..((c + 1) * CHUNK).min(n);
                let mut counts = Vec::with_capacity(range.len());
                let mut entries: Vec<(u32, u16, f64)> = Vec::new();
                for i in range {
                    let before = entries.len();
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
                                entries.push((j, code, r2.sqrt()));
                            }
                        },
                    );
                    entries[before..].sort_unstable_by_key(|e| (e.0, e.1));
                    counts.push((entries.len() - before) as u32);
                }
                (counts, entries)
            })
            .collect();
        let total: usize = chunks.iter().map(|c| c.1.len()).sum();
        let mut list = PairList {
            offsets: Vec::with_capacity(n + 1),
            neighbours: Vec::with_capacity(total),
            images: Vec::with_capacity(total),
            grad_i: Vec::new(),
            grad_j: Vec::new(),
            reverse: Vec::new(),
        };
        let mut dist = Vec::with_capacity(total);
        list.offsets.push(0);
        let mut acc = 0u32;
        for (counts, entries) in chunks {
            for c in counts {
                acc += c;
                list.offsets.push(acc);
            }
            for (j, code, r) in entries {
                list.neighbours.push(j);
                list.images.push(code);
                dist.push(r);
            }
        }
        list.reverse = list.find_reverse();
        // Kernel gradients once per pair, by its owner; the reverse entry takes
        // the same two with i and j swapped (r_ij is the same bitwise from both sides).
        let mut grads: Vec<(f64, f64)> = (0..n)
            .into_par_iter()
            .with_min_len(CHUNK)
            .flat_map_iter(|i| {
                let (list, dist) = (&list, &dist);
                list.range(i).map(move |k| {
                    let j = list.neighbours[k] as usize;
                    if PairList::owns(i, j, list.images[k]) {
                        (-kernel.dw_dr(dist[k], h[i]), -kernel.dw_dr(dist[k], h[j]))
                    } else {
                        (0.0, 0.0)
                    }
                })
            })
            .collect();
        for i in 0..n {
            for k in list.range(i) {
                if !PairList::owns(i, list.neighbours[k] as usize, list.images[k]) {
                    let (gi, gj) = grads[list.reverse[k] as usize];
                    grads[k] = (gj, gi);
                }
            }
        }
        (list.grad_i, list.grad_j) = grads.into_iter().unzip();
        list
    }
}
