use super::Search;
use super::grid::CellGrid;
use super::tree::NearLeaves;
use crate::kernels::{Kernel, KernelEval};
use glam::DVec3;
use rayon::prelude::*;
use std::ops::Range;

/// Every interacting pair, seen from both sides: particle i's neighbours are
/// `neighbours[offsets[i]..offsets[i+1]]` with their periodic image codes, all
/// j with |x_i − x_j| < R·max(h_i, h_j). Only the particles of the build's
/// `rows` mask have lists (all of them in a global step); an entry i → j whose j
/// has none has no reverse entry and, if j owns the pair, no pair number
/// ([`NONE`](Self::NONE)). Built once per step after the density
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
    /// 1/|x_i − x_j| of every entry, the same bitwise from both sides: the
    /// pair loops need the unit vector e_ij and would otherwise each pay a
    /// square root and a division per entry. 0 for coincident particles,
    /// whose pair has no direction (∇W(0) = 0): e_ij = 0 rather than NaN.
    pub inv_r: Vec<f64>,
    /// The pair of every entry, numbered 0.. in the order of the owners'
    /// entries ([`owns`](Self::owns)); both entries of a pair have the same.
    pub pair_of: Vec<u32>,
    /// Pairs owned by particles 0..i: `owned_offsets[i]..owned_offsets[i+1]`
    /// are the numbers of particle i's own pairs.
    pub owned_offsets: Vec<u32>,
    /// r_ij of every entry ([`distance`](Self::distance)), and the search's
    /// per-chunk buffers (kept for their capacity between builds).
    dist: Vec<f64>,
    scratch: Vec<ChunkScratch>,
    /// The second search of [`rebuild_around`](Self::rebuild_around).
    scratch_more: Vec<ChunkScratch>,
    owned_pair: Vec<u32>,
}

#[derive(Clone, Debug, Default)]
struct ChunkScratch {
    counts: Vec<u32>,
    entries: Vec<(u32, u16, f64)>,
}

/// Particles per parallel work item: big enough to amortise the per-chunk
/// buffers, small enough to balance two threads.
const CHUNK: usize = 256;

impl PairList {
    /// `reverse` and `pair_of` of an entry whose other side has no list.
    pub const NONE: u32 = u32::MAX;

    #[inline(always)]
    pub fn range(&self, i: usize) -> Range<usize> {
        self.offsets[i] as usize..self.offsets[i + 1] as usize
    }

    /// |x_i − x_j| of entry k.
    #[inline(always)]
    pub fn distance(&self, k: usize) -> f64 {
        self.dist[k]
    }

    pub fn total_pairs(&self) -> usize {
        self.offsets.last().map_or(0, |&c| c as usize)
    }

    /// Whether particle i owns the pair of entry (i → j, image `code`): the
    /// lower index, or for a particle and its own periodic image the positive
    /// shift. Pair quantities are computed by the owner, once.
    #[inline(always)]
    pub fn owns(i: usize, j: usize, code: u16) -> bool {
        i < j || (i == j && code > CellGrid::NO_SHIFT)
    }

    /// The entry of the pair (j → i) for every entry (i → j). Each particle's
    /// neighbours are sorted by (index, image code), so taking i in increasing
    /// order, the entries of j's list that point back to i come next in j's
    /// list: one sweep with a cursor per row. The rows are cut into one
    /// contiguous part per thread, each sweeping with its own cursors, which
    /// start by bisection where the part first meets a row (an entry's reverse
    /// is unique, so the parts give the same list on any number of threads).
    /// An entry whose j has no list (with a row mask) has none.
    fn find_reverse(&mut self) {
        let n = self.offsets.len() - 1;
        let mut reverse = std::mem::take(&mut self.reverse);
        reverse.resize(self.neighbours.len(), 0);
        let total = self.neighbours.len();
        let parts = rayon::current_num_threads().clamp(1, n.max(1));
        let mut bounds: Vec<usize> = (0..=parts)
            .map(|p| self.offsets[..n].partition_point(|&o| (o as usize) < total * p / parts))
            .collect();
        bounds[parts] = n;
        let mut rest = &mut reverse[..];
        let mut work = Vec::with_capacity(parts);
        for w in bounds.windows(2) {
            let len = (self.offsets[w[1]] - self.offsets[w[0]]) as usize;
            let (mine, tail) = std::mem::take(&mut rest).split_at_mut(len);
            work.push((w[0]..w[1], mine));
            rest = tail;
        }
        let list = &*self;
        work.into_par_iter().for_each(|(rows, out)| {
            let base = list.offsets[rows.start] as usize;
            let mut cursor = vec![u32::MAX; n];
            for i in rows {
                let r = list.range(i);
                let mut k = r.start;
                while k < r.end {
                    let j = list.neighbours[k] as usize;
                    // The entries i → j (one per periodic image; usually one).
                    let group = (k..r.end)
                        .take_while(|&q| list.neighbours[q] as usize == j)
                        .count();
                    let theirs = list.range(j);
                    if theirs.is_empty() {
                        out[k - base..k - base + group].fill(Self::NONE);
                        k += group;
                        continue;
                    }
                    let c = &mut cursor[j];
                    if *c == u32::MAX {
                        let first =
                            list.neighbours[theirs.clone()].partition_point(|&q| (q as usize) < i);
                        *c = (theirs.start + first) as u32;
                    }
                    // j's list may hold lower particles without lists, never matched.
                    while (list.neighbours[*c as usize] as usize) < i {
                        *c += 1;
                    }
                    let back = *c as usize;
                    for q in k..k + group {
                        let want = CellGrid::reverse_code(list.images[q]);
                        let found = (back..back + group)
                            .find(|&b| list.images[b] == want)
                            .expect("the pair list is symmetric");
                        debug_assert_eq!(list.neighbours[found] as usize, i);
                        out[q - base] = found as u32;
                    }
                    *c += group as u32;
                    k += group;
                }
            }
        });
        self.reverse = reverse;
    }

    /// `pair_of` and `owned_offsets`: owners number their pairs in entry
    /// order. Each chunk of particles numbers its owned entries from 0 in one
    /// pass (in parallel), the chunks' counts give each chunk's first number,
    /// and `pair_of` adds it: for an owned entry its own chunk's, for the
    /// other entry of a pair the owner's (that of its reverse entry's row).
    fn number_pairs(&mut self) {
        let n = self.offsets.len() - 1;
        let total = self.neighbours.len();
        let mut owned_pair = std::mem::take(&mut self.owned_pair);
        owned_pair.resize(total, 0);
        // Per row: its owned entries; per owned entry: its number in the chunk.
        let mut row_owned = std::mem::take(&mut self.owned_offsets);
        row_owned.clear();
        row_owned.resize(n + 1, 0);
        {
            let parts = self.chunk_slices(&mut owned_pair);
            let list = &*self;
            parts
                .into_par_iter()
                .zip(row_owned[1..].par_chunks_mut(CHUNK))
                .enumerate()
                .for_each(|(c, (mine, counts))| {
                    let base = list.offsets[c * CHUNK] as usize;
                    let mut next = 0u32;
                    for (r, i) in (c * CHUNK..((c + 1) * CHUNK).min(n)).enumerate() {
                        let first = next;
                        for k in list.range(i) {
                            if PairList::owns(i, list.neighbours[k] as usize, list.images[k]) {
                                mine[k - base] = next;
                                next += 1;
                            }
                        }
                        counts[r] = next - first;
                    }
                });
        }
        // Row counts to offsets; the first number of each chunk on the way.
        let mut chunk_first = Vec::with_capacity(n.div_ceil(CHUNK));
        let mut acc = 0u32;
        for (i, o) in row_owned.iter_mut().enumerate().skip(1) {
            if (i - 1).is_multiple_of(CHUNK) {
                chunk_first.push(acc);
            }
            acc += *o;
            *o = acc;
        }
        self.owned_offsets = row_owned;
        let mut pair_of = std::mem::take(&mut self.pair_of);
        pair_of.resize(total, 0);
        self.fill_per_entry(&mut pair_of, |i, k| {
            let j = self.neighbours[k] as usize;
            if PairList::owns(i, j, self.images[k]) {
                chunk_first[i / CHUNK] + owned_pair[k]
            } else if self.reverse[k] == Self::NONE {
                Self::NONE
            } else {
                chunk_first[j / CHUNK] + owned_pair[self.reverse[k] as usize]
            }
        });
        (self.pair_of, self.owned_pair) = (pair_of, owned_pair);
    }

    /// `v[k] = value(i, k)` for every entry k of every particle i, in parallel
    /// over chunks of particles.
    fn fill_per_entry<T: Send>(&self, v: &mut [T], value: impl Fn(usize, usize) -> T + Sync) {
        let n = self.offsets.len() - 1;
        let parts = self.chunk_slices(v);
        parts.into_par_iter().enumerate().for_each(|(c, mine)| {
            let base = self.offsets[c * CHUNK] as usize;
            for i in c * CHUNK..((c + 1) * CHUNK).min(n) {
                for k in self.range(i) {
                    mine[k - base] = value(i, k);
                }
            }
        });
    }

    /// `v` (one value per entry) cut into the entries of each chunk of
    /// `CHUNK` particles, for parallel loops that write per entry.
    fn chunk_slices<'a, T>(&self, v: &'a mut [T]) -> Vec<&'a mut [T]> {
        let n = self.offsets.len() - 1;
        let mut rest = v;
        let mut parts = Vec::with_capacity(n.div_ceil(CHUNK));
        for c in 0..n.div_ceil(CHUNK) {
            let len = (self.offsets[((c + 1) * CHUNK).min(n)] - self.offsets[c * CHUNK]) as usize;
            let (mine, tail) = std::mem::take(&mut rest).split_at_mut(len);
            parts.push(mine);
            rest = tail;
        }
        parts
    }

    /// Builds the list from sorted positions and smoothing lengths.
    pub fn build<K: Kernel>(
        search: Search<'_>,
        pos: &[DVec3],
        h: &[f64],
        kernel: &KernelEval<K>,
    ) -> PairList {
        let mut list = PairList::default();
        list.rebuild(search, pos, h, &vec![true; pos.len()], None, kernel);
        list
    }

    /// Marks the list stale (the particles were re-sorted), keeping its buffers.
    ///
    /// Only the offsets are emptied (so no particle has entries and any use
    /// before the next rebuild fails loudly); the per-entry buffers keep their
    /// length, so that the rebuild overwrites them instead of zeroing them
    /// first (~1 GB of memset per box3d step).
    pub fn clear(&mut self) {
        self.offsets.clear();
        self.owned_offsets.clear();
    }

    /// Number of distinct pairs (each seen by two entries).
    pub fn pair_count(&self) -> usize {
        self.owned_offsets.last().map_or(0, |&c| c as usize)
    }

    /// [`build`](Self::build) into this list for the particles of `rows`, reusing its buffers: the lists
    /// hold ~10⁷ entries in 3-D, and fresh allocations of that size cost a
    /// page fault per 4 KiB every step (measured: 15% of a box3d step).
    /// Particles marked in `apart` (copies of other ranks' particles) get
    /// no entries to each other: no pair of two of them is used here.
    pub fn rebuild<K: Kernel>(
        &mut self,
        search: Search<'_>,
        pos: &[DVec3],
        h: &[f64],
        rows: &[bool],
        apart: Option<&[bool]>,
        kernel: &KernelEval<K>,
    ) {
        let mut scratch = std::mem::take(&mut self.scratch);
        search_rows::<K>(&mut scratch, search, pos, h, rows, apart);
        self.scratch = scratch;
        self.assemble(pos.len(), h, kernel);
    }

    /// [`rebuild`](Self::rebuild) for the particles of `full`, plus a list
    /// for every particle in theirs (all j with |x_i − x_j| < R·max(h_i, h_j)
    /// of an i in `full`) that holds only its partners in `full`: the pair
    /// criterion is symmetric, so those lists are the full lists seen from the
    /// other side, and only the `full` rows are searched. Every entry then has
    /// its reverse. Returns the mask of particles with a list (`full` and
    /// their neighbours). `apart` as in [`rebuild`](Self::rebuild).
    pub fn rebuild_around<K: Kernel>(
        &mut self,
        search: Search<'_>,
        pos: &[DVec3],
        h: &[f64],
        full: &[bool],
        apart: Option<&[bool]>,
        kernel: &KernelEval<K>,
    ) -> Vec<bool> {
        let n = pos.len();
        let nchunks = n.div_ceil(CHUNK);
        let (mut first, mut more) = (
            std::mem::take(&mut self.scratch),
            std::mem::take(&mut self.scratch_more),
        );
        search_rows::<K>(&mut first, search, pos, h, full, apart);
        let near = transpose_rows(&first[..nchunks], &mut more, full, n);
        // Each row's entries come from one of the two.
        first[..nchunks]
            .par_iter_mut()
            .zip(&more[..nchunks])
            .for_each(|(a, b)| {
                if b.entries.is_empty() {
                    return;
                }
                let (mut ka, mut kb) = (0, 0);
                let mut entries = Vec::with_capacity(a.entries.len() + b.entries.len());
                for (ca, &cb) in a.counts.iter_mut().zip(&b.counts) {
                    let (ca_n, cb_n) = (*ca as usize, cb as usize);
                    entries.extend_from_slice(&a.entries[ka..ka + ca_n]);
                    entries.extend_from_slice(&b.entries[kb..kb + cb_n]);
                    (ka, kb) = (ka + ca_n, kb + cb_n);
                    *ca += cb;
                }
                a.entries = entries;
            });
        (self.scratch, self.scratch_more) = (first, more);
        self.assemble(n, h, kernel);
        near
    }

    /// The list from the per-chunk entries of the searched rows.
    fn assemble<K: Kernel>(&mut self, n: usize, h: &[f64], kernel: &KernelEval<K>) {
        let nchunks = n.div_ceil(CHUNK);
        let scratch = &self.scratch[..nchunks];
        self.offsets.clear();
        self.offsets.push(0);
        let mut acc = 0u32;
        for c in scratch.iter().flat_map(|s| &s.counts) {
            acc += c;
            self.offsets.push(acc);
        }
        let total = acc as usize;
        self.neighbours.resize(total, 0);
        self.images.resize(total, 0);
        self.dist.resize(total, 0.0);
        self.inv_r.resize(total, 0.0);
        {
            let mut rest = (
                &mut self.neighbours[..],
                &mut self.images[..],
                &mut self.dist[..],
                &mut self.inv_r[..],
            );
            let mut parts = Vec::with_capacity(nchunks);
            for s in scratch {
                let len = s.entries.len();
                let (nb, nr) = std::mem::take(&mut rest.0).split_at_mut(len);
                let (im, ir) = std::mem::take(&mut rest.1).split_at_mut(len);
                let (di, dr) = std::mem::take(&mut rest.2).split_at_mut(len);
                let (iv, vr) = std::mem::take(&mut rest.3).split_at_mut(len);
                parts.push((s, nb, im, di, iv));
                rest = (nr, ir, dr, vr);
            }
            parts.into_par_iter().for_each(|(s, nb, im, di, iv)| {
                for (k, &(j, code, r)) in s.entries.iter().enumerate() {
                    nb[k] = j;
                    im[k] = code;
                    di[k] = r;
                    iv[k] = if r > 0.0 { 1.0 / r } else { 0.0 };
                }
            });
        }
        self.find_reverse();
        self.number_pairs();
        self.fill_gradients(h, kernel);
    }

    /// Kernel gradients of every entry: |∂W/∂r|(r_ij, h_i) and (r_ij, h_j). Both
    /// sides of a pair get the same two values swapped, bitwise (r_ij is the
    /// same from both sides): each entry evaluates the kernel with its own h,
    /// and takes the other side's from its reverse entry (evaluating it only
    /// where the neighbour has no list), so a pair costs two evaluations.
    fn fill_gradients<K: Kernel>(&mut self, h: &[f64], kernel: &KernelEval<K>) {
        let total = self.neighbours.len();
        let (mut grad_i, mut grad_j) = (
            std::mem::take(&mut self.grad_i),
            std::mem::take(&mut self.grad_j),
        );
        grad_i.resize(total, 0.0);
        grad_j.resize(total, 0.0);
        self.fill_per_entry(&mut grad_i, |i, k| -kernel.dw_dr(self.dist[k], h[i]));
        self.fill_per_entry(&mut grad_j, |_, k| match self.reverse[k] {
            Self::NONE => -kernel.dw_dr(self.dist[k], h[self.neighbours[k] as usize]),
            rev => grad_i[rev as usize],
        });
        (self.grad_i, self.grad_j) = (grad_i, grad_j);
    }
}

/// The rows, in `out` (per chunk, as [`search_rows`] gives them), of the
/// particles that are not in `full` but in a row of `full_rows`: those
/// entries seen from their side (partner, reversed image code, the same r),
/// sorted by (partner, image). Returns the mask of `full` and named particles.
fn transpose_rows(
    full_rows: &[ChunkScratch],
    out: &mut Vec<ChunkScratch>,
    full: &[bool],
    n: usize,
) -> Vec<bool> {
    // The chunks of rows cut into one contiguous part per thread; each part
    // sorts its entries by partner with a counting sort (its rows come in
    // increasing i, so each partner's entries do too), and each partner's
    // row is its entries from the parts in order: increasing i again.
    let parts = rayon::current_num_threads().clamp(1, full_rows.len().max(1));
    let sorted: Vec<PartnerSort> = (0..parts)
        .into_par_iter()
        .map(|p| {
            let chunks = full_rows.len() * p / parts..full_rows.len() * (p + 1) / parts;
            PartnerSort::of(&full_rows[chunks.clone()], chunks.start * CHUNK, full, n)
        })
        .collect();
    let mut near = full.to_vec();
    for s in &sorted {
        for (j, w) in s.start.windows(2).enumerate() {
            near[j] |= w[1] > w[0];
        }
    }
    let nchunks = n.div_ceil(CHUNK);
    out.resize_with(nchunks, Default::default);
    out[..nchunks]
        .par_iter_mut()
        .enumerate()
        .for_each(|(c, s)| {
            s.counts.clear();
            s.entries.clear();
            for j in c * CHUNK..((c + 1) * CHUNK).min(n) {
                let at = s.entries.len();
                for part in &sorted {
                    s.entries.extend_from_slice(part.row(j));
                }
                // The periodic images of one partner: by their reversed codes
                // (a row already in order costs one pass).
                s.entries[at..].sort_unstable_by_key(|e| (e.0, e.1));
                s.counts.push((s.entries.len() - at) as u32);
            }
        });
    near
}

/// One part's entries to partners outside `full`, seen from the partner's
/// side and sorted by partner: partner j's are `seen[start[j]..start[j + 1]]`.
struct PartnerSort {
    start: Vec<u32>,
    seen: Vec<(u32, u16, f64)>,
}

impl PartnerSort {
    /// From the chunks of rows `rows`, whose first row is particle `first`.
    fn of(rows: &[ChunkScratch], first: usize, full: &[bool], n: usize) -> PartnerSort {
        let mut start = vec![0u32; n + 1];
        for s in rows {
            for &(j, _, _) in &s.entries {
                if !full[j as usize] {
                    start[j as usize + 1] += 1;
                }
            }
        }
        for j in 0..n {
            start[j + 1] += start[j];
        }
        let mut seen = vec![(0u32, 0u16, 0.0); start[n] as usize];
        let mut next = start.clone();
        for (c, s) in rows.iter().enumerate() {
            let mut k = 0;
            for (row, &count) in s.counts.iter().enumerate() {
                let i = (first + c * CHUNK + row) as u32;
                for &(j, code, r) in &s.entries[k..k + count as usize] {
                    if !full[j as usize] {
                        let slot = &mut next[j as usize];
                        seen[*slot as usize] = (i, CellGrid::reverse_code(code), r);
                        *slot += 1;
                    }
                }
                k += count as usize;
            }
        }
        PartnerSort { start, seen }
    }

    fn row(&self, j: usize) -> &[(u32, u16, f64)] {
        &self.seen[self.start[j] as usize..self.start[j + 1] as usize]
    }
}

/// Per chunk of `CHUNK` particles: each row's neighbour count (0 for a
/// particle not in `rows`), then (j, image, r) of every entry, each row's
/// entries sorted by (j, image) for the reverse search; none between two
/// particles of `apart`.
fn search_rows<K: Kernel>(
    scratch: &mut Vec<ChunkScratch>,
    search: Search<'_>,
    pos: &[DVec3],
    h: &[f64],
    rows: &[bool],
    apart: Option<&[bool]>,
) {
    // Whether j may be a partner of row i.
    let partner = |i: usize| {
        let apart_of_i = apart.filter(|a| a[i]);
        move |j: usize| apart_of_i.is_none_or(|a| !a[j])
    };
    let radius = K::RADIUS;
    let n = pos.len();
    let reach = search.cell_reach(h);
    let nchunks = n.div_ceil(CHUNK);
    scratch.resize_with(nchunks, Default::default);
    scratch[..nchunks]
        .par_iter_mut()
        .enumerate()
        .for_each(|(c, s)| {
            s.counts.clear();
            s.entries.clear();
            let rows_of = c * CHUNK..((c + 1) * CHUNK).min(n);
            if let Search::Tree(tree) = search {
                // Sorted neighbours are close in space (Morton order): one
                // tree walk per group, then each particle's exact test.
                let mut near = NearLeaves::default();
                for group in rows_of.clone().step_by(NearLeaves::GROUP) {
                    let members = group..(group + NearLeaves::GROUP).min(rows_of.end);
                    near.fill(tree, pos, h, members.clone(), rows, radius);
                    for i in members {
                        let before = s.entries.len();
                        if rows[i] {
                            let partner = partner(i);
                            near.for_each_neighbour(tree, pos, h, i, radius, |j, r2| {
                                if partner(j as usize) {
                                    s.entries.push((j, CellGrid::NO_SHIFT, r2.sqrt()))
                                }
                            });
                            s.entries[before..].sort_unstable_by_key(|e| (e.0, e.1));
                        }
                        s.counts.push((s.entries.len() - before) as u32);
                    }
                }
                return;
            }
            for i in rows_of {
                let before = s.entries.len();
                if !rows[i] {
                    s.counts.push(0);
                    continue;
                }
                let hi = h[i];
                let partner = partner(i);
                search.for_each_pair_candidate(
                    pos,
                    pos[i],
                    hi,
                    &reach,
                    radius,
                    |j, code, _dx, r2| {
                        if j as usize == i && code == CellGrid::NO_SHIFT {
                            return;
                        }
                        let r = radius * hi.max(h[j as usize]);
                        if r2 < r * r && partner(j as usize) {
                            s.entries.push((j, code, r2.sqrt()));
                        }
                    },
                );
                s.entries[before..].sort_unstable_by_key(|e| (e.0, e.1));
                s.counts.push((s.entries.len() - before) as u32);
            }
        });
}
