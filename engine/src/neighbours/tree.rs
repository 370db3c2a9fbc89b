//! An octree over the sorted particles, for neighbour search in boxes with no
//! periodic axis, where h can span orders of magnitude (a cloud collapsing in
//! vacuum): a uniform grid has cells as wide as the largest kernel, so a
//! dense core falls into a few cells and every search there visits all of
//! them. Each node keeps the tight bounding box of its particles and their
//! largest h, so a search for the pairs |x_i − x_j| < R·max(h_i, h_j) opens
//! only nodes within R·max(h_i, node's largest h) of x_i.
//!
//! Nodes are stored depth first with the index past their subtree (`skip`),
//! so a walk needs no stack; it visits the particles in a fixed order.

use super::grid::{CellGrid, image_dx};
use glam::DVec3;

/// Particles per leaf: enough to amortise a node test, few enough to prune.
const LEAF: usize = 12;
/// Deeper than this only coincident particles remain: keep them in one leaf.
const MAX_DEPTH: u32 = 48;

#[derive(Clone, Copy, Debug)]
struct Node {
    lo: DVec3,
    hi: DVec3,
    h_max: f64,
    /// The node's particles are `order[start..end]`.
    start: u32,
    end: u32,
    /// Index of the next node outside this subtree.
    skip: u32,
    leaf: bool,
}

/// The leaves near a group of sorted particles (a run of them, close in
/// space in Morton order), found by one walk; each member then skips the
/// leaves whose box it cannot reach before its distance tests. Kept between
/// groups for its buffer.
#[derive(Default)]
pub struct NearLeaves {
    /// (start, end) in the tree's order, bounding box and largest h.
    leaves: Vec<(u32, u32, DVec3, DVec3, f64)>,
}

impl NearLeaves {
    /// Sorted particles per group (measured on the 2e4 collapse's pair list).
    pub const GROUP: usize = 16;

    /// The leaves within `radius`·max(h_i, leaf's h_max) of the box of the
    /// members i of `group` with `rows[i]` (none if there are none).
    pub fn fill(
        &mut self,
        tree: &NeighbourTree,
        pos: &[DVec3],
        h: &[f64],
        group: std::ops::Range<usize>,
        rows: &[bool],
        radius: f64,
    ) {
        self.leaves.clear();
        let (mut lo, mut hi, mut h_group) = (
            DVec3::splat(f64::INFINITY),
            DVec3::splat(f64::NEG_INFINITY),
            0.0f64,
        );
        for i in group.filter(|&i| rows[i]) {
            (lo, hi, h_group) = (lo.min(pos[i]), hi.max(pos[i]), h_group.max(h[i]));
        }
        if h_group <= 0.0 {
            return;
        }
        tree.for_each_leaf_node(
            lo,
            hi,
            |h_node| radius * h_group.max(h_node),
            |n, _| {
                self.leaves.push((n.start, n.end, n.lo, n.hi, n.h_max));
            },
        );
    }

    /// Calls `f(j, r²)` for every j ≠ i of these leaves with
    /// r_ij < `radius`·max(h_i, h_j), in tree order.
    #[inline]
    pub fn for_each_neighbour(
        &self,
        tree: &NeighbourTree,
        pos: &[DVec3],
        h: &[f64],
        i: usize,
        radius: f64,
        mut f: impl FnMut(u32, f64),
    ) {
        let (x, h_i) = (pos[i], h[i]);
        for &(start, end, lo, hi, h_leaf) in &self.leaves {
            let r = radius * h_i.max(h_leaf);
            let gap = (lo - x).max(x - hi).max(DVec3::ZERO);
            if gap.length_squared() >= r * r {
                continue;
            }
            for &j in &tree.order[start as usize..end as usize] {
                let r2 = image_dx(x, pos[j as usize], DVec3::ZERO).length_squared();
                let r = radius * h_i.max(h[j as usize]);
                if j as usize != i && r2 < r * r {
                    f(j, r2);
                }
            }
        }
    }
}

#[derive(Clone, Debug, Default)]
pub struct NeighbourTree {
    nodes: Vec<Node>,
    /// Sorted particle indices in tree order.
    order: Vec<u32>,
}

impl NeighbourTree {
    /// Builds the tree over `pos` (sorted order) with smoothing lengths `h`.
    pub fn build(pos: &[DVec3], h: &[f64]) -> NeighbourTree {
        let mut order: Vec<u32> = (0..pos.len() as u32).collect();
        let mut nodes = Vec::with_capacity(2 * pos.len() / LEAF + 1);
        if !pos.is_empty() {
            split(&mut nodes, pos, &mut order, 0, 0, &mut Vec::new());
        }
        let mut t = NeighbourTree { nodes, order };
        t.refresh_h(h);
        t
    }

    /// Sets every node's largest h from `h` (after the density solve changed
    /// them; the geometry is that of the build).
    pub fn refresh_h(&mut self, h: &[f64]) {
        // Children follow their parent: one backward sweep sees them first.
        for k in (0..self.nodes.len()).rev() {
            let n = self.nodes[k];
            let h_max = if n.leaf {
                self.order[n.start as usize..n.end as usize]
                    .iter()
                    .map(|&j| h[j as usize])
                    .fold(0.0, f64::max)
            } else {
                let mut m = 0.0f64;
                let mut c = k + 1;
                while c < n.skip as usize {
                    m = m.max(self.nodes[c].h_max);
                    c = self.nodes[c].skip as usize;
                }
                m
            };
            self.nodes[k].h_max = h_max;
        }
    }

    /// Calls `f(j, NO_SHIFT, dx, r²)` for every particle j of a node that
    /// `reach(node h_max)` of x reaches, with r² below that reach squared;
    /// the caller applies its exact criterion.
    #[inline]
    fn walk<F: FnMut(u32, u16, DVec3, f64)>(
        &self,
        pos: &[DVec3],
        x: DVec3,
        reach: impl Fn(f64) -> f64,
        mut f: F,
    ) {
        self.for_each_leaf_node(x, x, reach, |leaf, r| {
            for &j in &self.order[leaf.start as usize..leaf.end as usize] {
                let dx = image_dx(x, pos[j as usize], DVec3::ZERO);
                let r2 = dx.length_squared();
                if r2 < r * r {
                    f(j, CellGrid::NO_SHIFT, dx, r2);
                }
            }
        });
    }

    /// Calls `f(leaf node, its reach)` for every leaf that `reach(leaf's h_max)` of some
    /// point of the box [lo, hi] reaches: for each point of the box, a
    /// superset of the leaves a walk from that point reaches (one walk for a
    /// group of nearby particles).
    #[inline]
    fn for_each_leaf_node(
        &self,
        lo: DVec3,
        hi: DVec3,
        reach: impl Fn(f64) -> f64,
        mut f: impl FnMut(&Node, f64),
    ) {
        let mut k = 0;
        while k < self.nodes.len() {
            let n = &self.nodes[k];
            let r = reach(n.h_max);
            let d = (n.lo - hi).max(lo - n.hi).max(DVec3::ZERO);
            if d.length_squared() >= r * r {
                k = n.skip as usize;
            } else if n.leaf {
                f(n, r);
                k = n.skip as usize;
            } else {
                k += 1;
            }
        }
    }

    /// Every particle with |x − x_j| < radius.
    pub fn for_each_within<F: FnMut(u32, u16, DVec3, f64)>(
        &self,
        pos: &[DVec3],
        x: DVec3,
        radius: f64,
        f: F,
    ) {
        self.walk(pos, x, |_| radius, f);
    }

    /// A superset of the particles j with |x − x_j| < `radius`·max(`h`, h_j):
    /// those within `radius`·max(`h`, largest h of j's leaf).
    pub fn for_each_pair_candidate<F: FnMut(u32, u16, DVec3, f64)>(
        &self,
        pos: &[DVec3],
        x: DVec3,
        h: f64,
        radius: f64,
        f: F,
    ) {
        self.walk(pos, x, |h_node| radius * h.max(h_node), f);
    }
}

/// Subtrees with at least this many particles near the root are built in
/// parallel (the result is the serial one: children are appended in order).
const PARALLEL_SPLIT: usize = 16384;

/// Appends to `nodes` the node of `order` (the tree's particles
/// `offset..offset + order.len()`) and its subtree, depth first; `skip`
/// indices are positions in `nodes`. `scratch` is the counting sort's
/// buffer, shared down the recursion.
fn split(
    nodes: &mut Vec<Node>,
    pos: &[DVec3],
    order: &mut [u32],
    offset: usize,
    depth: u32,
    scratch: &mut Vec<u32>,
) {
    let (mut lo, mut hi) = (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY));
    for &j in order.iter() {
        lo = lo.min(pos[j as usize]);
        hi = hi.max(pos[j as usize]);
    }
    let me = nodes.len();
    let leaf = order.len() <= LEAF || depth >= MAX_DEPTH || lo == hi;
    nodes.push(Node {
        lo,
        hi,
        h_max: 0.0,
        start: offset as u32,
        end: (offset + order.len()) as u32,
        skip: 0,
        leaf,
    });
    if !leaf {
        // Eight octants about the box's centre, by a counting sort.
        let c = 0.5 * (lo + hi);
        let octant = |x: DVec3| {
            (x.x >= c.x) as usize | ((x.y >= c.y) as usize) << 1 | ((x.z >= c.z) as usize) << 2
        };
        let mut count = [0usize; 8];
        for &j in order.iter() {
            count[octant(pos[j as usize])] += 1;
        }
        let mut first = [0usize; 9];
        for o in 0..8 {
            first[o + 1] = first[o] + count[o];
        }
        let mut fill = first;
        scratch.clear();
        scratch.resize(order.len(), 0);
        for &j in order.iter() {
            let o = octant(pos[j as usize]);
            scratch[fill[o]] = j;
            fill[o] += 1;
        }
        order.copy_from_slice(scratch);
        let parallel = order.len() >= PARALLEL_SPLIT;
        // The children's particle ranges, in octant order.
        let mut parts = Vec::with_capacity(8);
        let mut rest = order;
        for o in 0..8 {
            let (part, tail) = rest.split_at_mut(count[o]);
            rest = tail;
            if count[o] > 0 {
                parts.push((offset + first[o], part));
            }
        }
        if parallel {
            use rayon::prelude::*;
            let subtrees: Vec<Vec<Node>> = parts
                .into_par_iter()
                .map(|(start, part)| {
                    let mut sub = Vec::new();
                    split(&mut sub, pos, part, start, depth + 1, &mut Vec::new());
                    sub
                })
                .collect();
            for sub in subtrees {
                let base = nodes.len() as u32;
                nodes.extend(sub.into_iter().map(|mut n| {
                    n.skip += base;
                    n
                }));
            }
        } else {
            for (start, part) in parts {
                split(nodes, pos, part, start, depth + 1, scratch);
            }
        }
    }
    nodes[me].skip = nodes.len() as u32;
}
