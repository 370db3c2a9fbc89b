//! Locally essential trees (Salmon 1991, PhD thesis, Caltech; Warren &
//! Salmon 1993, Supercomputing '93): on several ranks each rank builds the
//! tree of its own particles and sends every other rank the part of it that
//! the other's targets walk. That part is found by the grouped walk's own
//! opening test applied to the box of all the other rank's targets: a node
//! it leaves closed travels as its multipole (pruned below), a leaf it opens
//! with its particles.
//!
//! A node closed for the box is closed for every group inside it
//! ([`Group::opens`]), so walking an imported tree is walking the owner's
//! whole tree: a particle's field is the sum over ranks of such walks. It has
//! the single tree's accuracy but not its bits, since the nodes depend on how
//! the particles are split between ranks.

use super::{Group, Node, Octree, PRUNED};
use glam::DVec3;

/// The input index of an imported particle: never a target's own.
const FOREIGN: u32 = u32::MAX;
/// f64s per node and per particle on the wire.
const NODE_VALUES: usize = 21;
const PARTICLE_VALUES: usize = 5;

/// Targets per [`TargetBox`]: a rank describes its targets to the others as
/// the boxes of its tree's subtrees of at most this many particles, each with
/// its own largest softening radius, so that a dense core's small h is not
/// judged by the outskirts' large ones. Measured on the clumpy sphere of the
/// tests split in 2 (f64s exchanged): one box per rank 112 537, boxes of
/// 1024 targets 98 606, of 256 95 924, of 64 94 160 (the walks, and so the
/// fields, are the same bits whatever the boxes).
pub const TARGETS_PER_BOX: usize = 256;

/// Where some of a rank's targets are, for the other ranks' exports: their
/// bounding box and the largest softening radius among them.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TargetBox {
    pub lo: DVec3,
    pub hi: DVec3,
    pub s_own: f64,
}

impl TargetBox {
    /// The box of targets at `points` (position, h) for softening radius R (in h).
    pub fn of(points: impl Iterator<Item = (DVec3, f64)>, softening_radius: f64) -> TargetBox {
        let mut b = TargetBox {
            lo: DVec3::splat(f64::INFINITY),
            hi: DVec3::splat(f64::NEG_INFINITY),
            s_own: 0.0,
        };
        let mut h_max: f64 = 0.0;
        for (x, h) in points {
            b.lo = b.lo.min(x);
            b.hi = b.hi.max(x);
            h_max = h_max.max(h);
        }
        // As `Group::of` rounds it: the largest h times R.
        b.s_own = h_max * softening_radius;
        b
    }

    /// No targets: nothing to send.
    pub fn is_empty(&self) -> bool {
        self.lo.x > self.hi.x
    }

    /// Boxes as f64s, seven each.
    pub fn to_values(boxes: &[TargetBox]) -> Vec<f64> {
        boxes
            .iter()
            .flat_map(|b| {
                let (l, h) = (b.lo, b.hi);
                [l.x, l.y, l.z, h.x, h.y, h.z, b.s_own]
            })
            .collect()
    }

    /// The boxes of [`to_values`](Self::to_values).
    pub fn from_values(v: &[f64]) -> Vec<TargetBox> {
        v.chunks_exact(7)
            .map(|v| TargetBox {
                lo: DVec3::new(v[0], v[1], v[2]),
                hi: DVec3::new(v[3], v[4], v[5]),
                s_own: v[6],
            })
            .collect()
    }

    fn group(&self) -> Group {
        Group {
            lo: self.lo,
            hi: self.hi,
            centre: 0.5 * (self.lo + self.hi),
            s_own: self.s_own,
            far2: f64::INFINITY,
        }
    }
}

impl Octree {
    /// The boxes of this tree's particles (by input index) for which
    /// `wanted` holds, `TARGETS_PER_BOX` subtree by subtree; none if no
    /// particle is wanted. Every group of the tree's walks lies in one.
    pub fn target_boxes(&self, wanted: impl Fn(usize) -> bool) -> Vec<TargetBox> {
        self.subtrees_of(TARGETS_PER_BOX)
            .into_iter()
            .map(|r| {
                let targets = r.filter(|&t| wanted(self.order[t] as usize));
                TargetBox::of(
                    targets.map(|t| (self.pos[t], self.h[t])),
                    self.softening_radius,
                )
            })
            .filter(|b| !b.is_empty())
            .collect()
    }

    /// The part of this tree the targets in `boxes` walk: every node the
    /// walk of some box opens, with its children; below them, the first
    /// node of each branch no box opens, pruned; and the particles of every
    /// opened leaf. Empty for no boxes.
    pub fn essential_for(&self, boxes: &[TargetBox]) -> Octree {
        let mut out = Octree {
            nodes: Vec::new(),
            order: Vec::new(),
            pos: Vec::new(),
            mass: Vec::new(),
            h: Vec::new(),
            softening_radius: self.softening_radius,
        };
        let groups: Vec<Group> = boxes.iter().map(TargetBox::group).collect();
        if !self.nodes.is_empty() && !groups.is_empty() {
            self.copy_essential(0, &groups, &mut out);
        }
        out.order = vec![FOREIGN; out.pos.len()];
        out
    }

    /// Copies node `k` for the boxes that opened its parent (a box that
    /// closed the parent never reaches it).
    fn copy_essential(&self, k: usize, opening_parent: &[Group], out: &mut Octree) {
        let n = &self.nodes[k];
        let me = out.nodes.len();
        let mut node = n.clone();
        let opening: Vec<Group> = opening_parent
            .iter()
            .filter(|g| g.opens(n).0)
            .cloned()
            .collect();
        if opening.is_empty() {
            (node.start, node.end) = (PRUNED, PRUNED);
            out.nodes.push(node);
        } else if n.end > n.start {
            node.start = out.pos.len() as u32;
            for t in n.start as usize..n.end as usize {
                out.pos.push(self.pos[t]);
                out.mass.push(self.mass[t]);
                out.h.push(self.h[t]);
            }
            node.end = out.pos.len() as u32;
            out.nodes.push(node);
        } else {
            (node.start, node.end) = (0, 0);
            out.nodes.push(node);
            let mut c = k + 1;
            while c < n.skip as usize {
                self.copy_essential(c, &opening, out);
                c = self.nodes[c].skip as usize;
            }
        }
        out.nodes[me].skip = out.nodes.len() as u32;
    }

    /// The tree as f64s (exact: its u32 indices are whole numbers below 2⁵³).
    pub fn to_values(&self) -> Vec<f64> {
        let mut v = Vec::with_capacity(
            3 + NODE_VALUES * self.nodes.len() + PARTICLE_VALUES * self.pos.len(),
        );
        v.extend([
            self.nodes.len() as f64,
            self.pos.len() as f64,
            self.softening_radius,
        ]);
        for n in &self.nodes {
            v.extend(n.com.to_array());
            v.push(n.mass);
            v.extend(n.quad);
            v.extend(n.lo.to_array());
            v.extend(n.hi.to_array());
            v.extend([n.soft, n.open2, n.skip as f64, n.start as f64, n.end as f64]);
        }
        for t in 0..self.pos.len() {
            v.extend(self.pos[t].to_array());
            v.extend([self.mass[t], self.h[t]]);
        }
        v
    }

    /// The tree of [`to_values`](Self::to_values), its particles imported.
    pub fn from_values(v: &[f64]) -> Octree {
        let (n_nodes, n_pos) = (v[0] as usize, v[1] as usize);
        let at = |k: usize| DVec3::new(v[k], v[k + 1], v[k + 2]);
        let nodes = (0..n_nodes)
            .map(|k| {
                let o = 3 + NODE_VALUES * k;
                Node {
                    com: at(o),
                    mass: v[o + 3],
                    quad: v[o + 4..o + 10].try_into().expect("six values"),
                    lo: at(o + 10),
                    hi: at(o + 13),
                    soft: v[o + 16],
                    open2: v[o + 17],
                    skip: v[o + 18] as u32,
                    start: v[o + 19] as u32,
                    end: v[o + 20] as u32,
                }
            })
            .collect();
        let p0 = 3 + NODE_VALUES * n_nodes;
        let p = |t: usize| p0 + PARTICLE_VALUES * t;
        Octree {
            nodes,
            order: vec![FOREIGN; n_pos],
            pos: (0..n_pos).map(|t| at(p(t))).collect(),
            mass: (0..n_pos).map(|t| v[p(t) + 3]).collect(),
            h: (0..n_pos).map(|t| v[p(t) + 4]).collect(),
            softening_radius: v[2],
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::tests::{cloud, direct};
    use super::*;
    use crate::gravity::softening::Softening;
    use spmhd_engine::kernels::CubicSpline;

    /// The fields of a cloud split into `ranks` Morton ranges, each part's
    /// from its own tree and the others' essential trees for its box, by
    /// input index, with the f64s the parts exchanged.
    fn split_fields(
        pos: &[DVec3],
        mass: &[f64],
        h: &[f64],
        ranks: usize,
        theta: f64,
        soft: &Softening,
    ) -> (Vec<super::super::Field>, usize) {
        let frame = spmhd_engine::decomposition::KeyFrame::over(pos);
        let mut order: Vec<usize> = (0..pos.len()).collect();
        order.sort_by_key(|&i| (frame.key(pos[i]), i));
        let parts: Vec<&[usize]> = order.chunks(pos.len().div_ceil(ranks)).collect();
        let pick = |part: &[usize], v: &[f64]| part.iter().map(|&i| v[i]).collect::<Vec<_>>();
        let trees: Vec<Octree> = parts
            .iter()
            .map(|p| {
                let x: Vec<DVec3> = p.iter().map(|&i| pos[i]).collect();
                Octree::build(&x, &pick(p, mass), &pick(p, h), soft, theta)
            })
            .collect();
        let boxes: Vec<Vec<TargetBox>> = trees.iter().map(|t| t.target_boxes(|_| true)).collect();
        let mut out = vec![Default::default(); pos.len()];
        let mut sent = 0;
        for (r, p) in parts.iter().enumerate() {
            let imported: Vec<Octree> = (0..parts.len())
                .filter(|&q| q != r)
                .map(|q| {
                    let v = trees[q].essential_for(&boxes[r]).to_values();
                    sent += v.len();
                    Octree::from_values(&v)
                })
                .collect();
            let f = trees[r].fields_with(&imported, |_| true, soft);
            for (k, &i) in p.iter().enumerate() {
                out[i] = f[k];
            }
        }
        (out, sent)
    }

    /// Opening every node (θ → 0) makes each walk a direct sum: the
    /// essential trees must then carry every particle of the other ranks.
    #[test]
    fn with_every_node_opened_the_ranks_sum_every_particle() {
        let (pos, mass, h) = cloud(600);
        let soft = Softening::of_kernel::<CubicSpline>();
        for ranks in [2, 3] {
            let (f, _) = split_fields(&pos, &mass, &h, ranks, 1e-6, &soft);
            for (i, fi) in f.iter().enumerate() {
                let d = direct(&pos, &mass, &h, i, &soft);
                assert!(
                    (fi.acc - d.acc).length() <= 1e-12 * d.acc.length(),
                    "{ranks} ranks, particle {i}: {} against {}",
                    fi.acc,
                    d.acc
                );
                assert!((fi.potential - d.potential).abs() <= 1e-12 * d.potential.abs());
            }
        }
    }

    /// At the default angle the split tree is as accurate as the single
    /// one against direct summation, and close to it.
    #[test]
    fn split_trees_match_direct_summation_as_the_single_tree_does() {
        let (pos, mass, h) = cloud(10_000);
        let soft = Softening::of_kernel::<CubicSpline>();
        let theta = crate::gravity::DEFAULT_OPENING_ANGLE;
        let single = Octree::build(&pos, &mass, &h, &soft, theta).fields_where(|_| true, &soft);
        let exact: Vec<_> = (0..pos.len())
            .step_by(5)
            .map(|i| (i, direct(&pos, &mass, &h, i, &soft)))
            .collect();
        let stats = |f: &[super::super::Field], against: &dyn Fn(usize) -> DVec3| {
            let e: Vec<f64> = exact
                .iter()
                .map(|&(i, ref d)| (f[i].acc - against(i)).length() / d.acc.length())
                .collect();
            let rms = (e.iter().map(|x| x * x).sum::<f64>() / e.len() as f64).sqrt();
            (rms, e.iter().copied().fold(0.0, f64::max))
        };
        let by_direct = |i: usize| exact.iter().find(|e| e.0 == i).unwrap().1.acc;
        let (rms1, max1) = stats(&single, &by_direct);
        eprintln!("1 rank: rms {rms1:.3e}, max {max1:.3e} against direct summation");
        for ranks in [2, 3, 4] {
            let (f, sent) = split_fields(&pos, &mass, &h, ranks, theta, &soft);
            let (rms, max) = stats(&f, &by_direct);
            let (drms, dmax) = stats(&f, &|i| single[i].acc);
            eprintln!(
                "{ranks} ranks: rms {rms:.3e}, max {max:.3e} against direct summation; \
                 from the single tree rms {drms:.3e}, max {dmax:.3e}; {sent} f64s exchanged"
            );
            assert!(
                rms <= 1e-3 && rms <= 1.5 * rms1,
                "{ranks} ranks: rms {rms:.3e}"
            );
            assert!(max <= 2.0 * max1.max(1e-3), "{ranks} ranks: max {max:.3e}");
        }
    }
}
