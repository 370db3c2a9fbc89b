//! Barnes–Hut octree for self-gravity (Barnes & Hut 1986, Nature 324, 446):
//! nodes carry mass, centre of mass and the traceless quadrupole about it; a
//! walk uses a node's multipole expansion when it looks small enough and lies
//! outside every kernel support it could soften, and sums its particles
//! directly (kernel-softened, [`Softening`]) otherwise.
//!
//! Opening criterion (per node, Salmon & Warren 1994's safe form of the
//! geometric one): open if d < l/θ + δ, with d the distance to the node's
//! centre of mass, l its side, δ the offset of its centre of mass from its
//! geometric centre; and open if the node's particle bounding box comes
//! closer than R·max(h_i, h_max of the node), so that softened pairs are never
//! approximated.
//!
//! Targets walk the tree in groups (a subtree each); the group's far nodes
//! are summed once into a local Taylor expansion about its centre (as
//! Phantom's and Gadget-4's trees do for their node–node terms) and that
//! expansion is evaluated at each target.
//!
//! Nodes are stored depth first with a skip index (the next node after the
//! subtree), so a walk is a loop without a stack. Each target's sum runs in a
//! fixed order, so results do not depend on the thread count.

use super::softening::Softening;
use glam::DVec3;
use rayon::prelude::*;

mod essential;
pub use essential::TargetBox;

/// Particles per leaf.
const LEAF_SIZE: usize = 8;
/// Particles per group of targets that share a walk ([`Octree::fields_where`]).
/// Measured on 553 steps of the 2e4 collapse's core phase (1 thread, CPU s),
/// before the local expansion: a walk per particle 36.1, groups of 8 31.8,
/// 32 28.6–31.5, 128 26.3. With it (2e4 collapse to 0.986 t_ff, wall s of
/// the Sources set): 128 14.5 (at 6 radii), 64 12.8, 32 13.1 (at 7 radii).
const GROUP_SIZE: usize = 64;
/// A group with at least this many targets sums its far nodes into a
/// [`LocalExpansion`] (cheaper than a multipole per target from about here).
const EXPANSION_MIN_TARGETS: usize = 4;
/// A closed node goes into the group's local expansion when its centre of
/// mass is at least this many group radii from the group's centre. The
/// expansion's truncation error is ~(radius/distance)³ of the node's field;
/// on the clumpy sphere of the tests (groups of 64) the rms force error is
/// 2.2e-4 at 7 radii, 7.9e-4 at 5, and 1.8e-4 with no expansion.
const EXPANSION_DISTANCE: f64 = 7.0;
/// Deeper than this, coincident particles share a leaf.
const MAX_DEPTH: usize = 48;
/// `start` and `end` of a node of an essential tree whose subtree was left
/// out: closed for every target that walks it.
const PRUNED: u32 = u32::MAX;

#[derive(Clone, Debug)]
pub(super) struct Node {
    com: DVec3,
    mass: f64,
    /// Traceless Q_ab = Σ m (3 y_a y_b − |y|² δ_ab), y relative to the centre of
    /// mass, as (xx, xy, xz, yy, yz, zz).
    quad: [f64; 6],
    /// Bounding box of the node's particles.
    lo: DVec3,
    hi: DVec3,
    /// Largest softening radius R h of the node's particles.
    soft: f64,
    /// (l/θ + δ)²: open the node when the target is closer than this to the com.
    open2: f64,
    /// Index of the next node after this subtree.
    skip: u32,
    /// Particle range (in tree order) of a leaf; empty for an internal node.
    start: u32,
    end: u32,
}

/// A point the field is wanted at: position, smoothing length, and the
/// particle (input index) left out of the sum.
#[derive(Clone, Copy, Debug)]
struct Target {
    x: DVec3,
    h: f64,
    skip: Option<u32>,
}

/// The field at a point: acceleration and potential per unit G.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Field {
    pub acc: DVec3,
    pub potential: f64,
}

/// An octree over particles with positions, masses and smoothing lengths.
pub struct Octree {
    nodes: Vec<Node>,
    /// Input index of the particle at each tree position.
    order: Vec<u32>,
    pos: Vec<DVec3>,
    mass: Vec<f64>,
    h: Vec<f64>,
    softening_radius: f64,
}

impl Octree {
    /// Builds the tree of the particles `(pos, mass, h)` for opening angle `theta`.
    pub fn build(
        pos: &[DVec3],
        mass: &[f64],
        h: &[f64],
        softening: &Softening,
        theta: f64,
    ) -> Octree {
        let n = pos.len();
        let mut tree = Octree {
            nodes: Vec::with_capacity(2 * n / LEAF_SIZE + 16),
            order: (0..n as u32).collect(),
            pos: Vec::new(),
            mass: Vec::new(),
            h: Vec::new(),
            softening_radius: softening.radius(),
        };
        if n == 0 {
            return tree;
        }
        let (lo, hi) = bounds(pos.iter().copied());
        let half = 0.5 * (hi - lo).max_element() * (1.0 + 1e-12) + 1e-300;
        let centre = 0.5 * (lo + hi);
        let mut scratch = vec![0u32; n];
        tree.split(pos, &mut scratch, 0, n, centre, half, 0);
        tree.pos = tree.order.iter().map(|&i| pos[i as usize]).collect();
        tree.mass = tree.order.iter().map(|&i| mass[i as usize]).collect();
        tree.h = tree.order.iter().map(|&i| h[i as usize]).collect();
        tree.compute_moments(0, theta);
        tree
    }

    /// Creates the node of `order[start..end]` (a cube of half side `half`) and its subtree.
    #[allow(clippy::too_many_arguments)]
    fn split(
        &mut self,
        pos: &[DVec3],
        scratch: &mut [u32],
        start: usize,
        end: usize,
        centre: DVec3,
        half: f64,
        depth: usize,
    ) {
        let me = self.nodes.len();
        let leaf = end - start <= LEAF_SIZE || depth >= MAX_DEPTH;
        self.nodes.push(Node {
            com: centre,
            mass: 0.0,
            quad: [0.0; 6],
            lo: centre,
            hi: centre,
            soft: 0.0,
            open2: 2.0 * half,
            skip: 0,
            start: start as u32,
            end: if leaf { end as u32 } else { start as u32 },
        });
        if !leaf {
            let octant = |x: DVec3| -> usize {
                (x.x >= centre.x) as usize
                    | (((x.y >= centre.y) as usize) << 1)
                    | (((x.z >= centre.z) as usize) << 2)
            };
            // Counting sort of the range by octant (stable, so deterministic).
            let mut count = [0usize; 9];
            for &i in &self.order[start..end] {
                count[octant(pos[i as usize]) + 1] += 1;
            }
            for o in 0..8 {
                count[o + 1] += count[o];
            }
            let bucket = count;
            let mut next = count;
            for &i in &self.order[start..end] {
                let o = octant(pos[i as usize]);
                scratch[start + next[o]] = i;
                next[o] += 1;
            }
            self.order[start..end].copy_from_slice(&scratch[start..end]);
            for o in 0..8 {
                let (a, b) = (start + bucket[o], start + bucket[o + 1]);
                if a < b {
                    let sign = |bit: usize| if o & bit != 0 { 0.5 } else { -0.5 };
                    let c = centre + half * DVec3::new(sign(1), sign(2), sign(4));
                    self.split(pos, scratch, a, b, c, 0.5 * half, depth + 1);
                }
            }
        }
        self.nodes[me].skip = self.nodes.len() as u32;
    }

    /// Fills the moments of node `k` and its subtree; returns the next node index.
    fn compute_moments(&mut self, k: usize, theta: f64) -> usize {
        let node = self.nodes[k].clone();
        let side = node.open2; // the side length, stored there by `split`
        let centre = node.com;
        let skip = node.skip as usize;
        let mut mass = 0.0;
        let mut msum = DVec3::ZERO;
        let mut lo = DVec3::splat(f64::INFINITY);
        let mut hi = DVec3::splat(f64::NEG_INFINITY);
        let mut soft: f64 = 0.0;
        let mut quad = [0.0; 6];
        let com = if node.end > node.start {
            let range = node.start as usize..node.end as usize;
            for t in range.clone() {
                mass += self.mass[t];
                msum += self.mass[t] * self.pos[t];
                lo = lo.min(self.pos[t]);
                hi = hi.max(self.pos[t]);
                soft = soft.max(self.softening_radius * self.h[t]);
            }
            let com = if mass > 0.0 { msum / mass } else { centre };
            for t in range {
                add_quadrupole(&mut quad, self.mass[t], self.pos[t] - com, &[0.0; 6]);
            }
            com
        } else {
            let mut children = Vec::with_capacity(8);
            let mut c = k + 1;
            while c < skip {
                children.push(c);
                c = self.compute_moments(c, theta);
            }
            for &c in &children {
                let n = &self.nodes[c];
                mass += n.mass;
                msum += n.mass * n.com;
                lo = lo.min(n.lo);
                hi = hi.max(n.hi);
                soft = soft.max(n.soft);
            }
            let com = if mass > 0.0 { msum / mass } else { centre };
            for &c in &children {
                let n = &self.nodes[c];
                add_quadrupole(&mut quad, n.mass, n.com - com, &n.quad);
            }
            com
        };
        let delta = (com - centre).length();
        let open = side / theta + delta;
        let n = &mut self.nodes[k];
        (n.mass, n.com, n.quad, n.lo, n.hi, n.soft, n.open2) =
            (mass, com, quad, lo, hi, soft, open * open);
        skip
    }

    /// Field per unit G at `x` for a target of smoothing length `h`; the
    /// particle `skip` (the target itself, by input index) is left out.
    pub fn field_at(&self, x: DVec3, h: f64, skip: Option<u32>, soft: &Softening) -> Field {
        let mut f = [Field::default()];
        self.walk_group(&[], &[Target { x, h, skip }], soft, &mut f);
        f[0]
    }

    /// The field at every particle (by input index) for which `wanted` holds,
    /// zero elsewhere, each leaving itself out. The wanted particles of each
    /// group of the tree (a subtree of at most `GROUP_SIZE`) share one walk,
    /// which opens a node unless it would be left closed for every point of
    /// the group's bounding box: at least as accurate as a walk per particle,
    /// with the node tests done once per group. Each particle's sum runs in
    /// tree order, so the result does not depend on the thread count.
    pub fn fields_where(
        &self,
        wanted: impl Fn(usize) -> bool + Sync,
        soft: &Softening,
    ) -> Vec<Field> {
        self.fields_with(&[], wanted, soft)
    }

    /// [`fields_where`](Self::fields_where) with the other ranks' essential
    /// trees `imported` added to every walk (after this tree, in their order).
    pub fn fields_with(
        &self,
        imported: &[Octree],
        wanted: impl Fn(usize) -> bool + Sync,
        soft: &Softening,
    ) -> Vec<Field> {
        let groups = self.groups();
        let per_group: Vec<Vec<(u32, Field)>> = groups
            .par_iter()
            .map(|r| {
                let targets: Vec<Target> = r
                    .clone()
                    .filter(|&t| wanted(self.order[t] as usize))
                    .map(|t| Target {
                        x: self.pos[t],
                        h: self.h[t],
                        skip: Some(self.order[t]),
                    })
                    .collect();
                let mut f = vec![Field::default(); targets.len()];
                if !targets.is_empty() {
                    self.walk_group(imported, &targets, soft, &mut f);
                }
                targets.iter().map(|t| t.skip.unwrap()).zip(f).collect()
            })
            .collect();
        let mut out = vec![Field::default(); self.order.len()];
        for (i, f) in per_group.into_iter().flatten() {
            out[i as usize] = f;
        }
        out
    }

    /// Tree-order ranges of the groups: the largest subtrees of at most
    /// [`GROUP_SIZE`] particles (or leaves, which may hold more at MAX_DEPTH).
    fn groups(&self) -> Vec<std::ops::Range<usize>> {
        self.subtrees_of(GROUP_SIZE)
    }

    /// Tree-order ranges of the largest subtrees of at most `size`
    /// particles (or leaves, which may hold more at MAX_DEPTH).
    fn subtrees_of(&self, size: usize) -> Vec<std::ops::Range<usize>> {
        let n = self.order.len();
        let end_of = |k: usize| {
            let s = self.nodes[k].skip as usize;
            if s < self.nodes.len() {
                self.nodes[s].start as usize
            } else {
                n
            }
        };
        let mut groups = Vec::new();
        let mut k = 0;
        while k < self.nodes.len() {
            let node = &self.nodes[k];
            let (a, b) = (node.start as usize, end_of(k));
            if b - a <= size || node.end > node.start {
                groups.push(a..b);
                k = node.skip as usize;
            } else {
                k += 1;
            }
        }
        groups
    }

    /// Adds to `out[k]` the field at `targets[k]`, for one group's targets in
    /// one walk of this tree and then of each of `imported` (other ranks'
    /// essential trees, [`super::essential`]), in that order.
    ///
    /// A closed node far enough from the group (its distance from the centre
    /// of the group's box at least [`EXPANSION_DISTANCE`] times the group's
    /// radius) adds to one [`LocalExpansion`] about that centre instead of to
    /// each target, when the group has enough targets for that to pay.
    fn walk_group(
        &self,
        imported: &[Octree],
        targets: &[Target],
        soft: &Softening,
        out: &mut [Field],
    ) {
        let group = Group::of(targets, self.softening_radius);
        let mut local = LocalExpansion::default();
        for tree in std::iter::once(self).chain(imported) {
            tree.walk_tree(&group, targets, soft, out, &mut local);
        }
        if group.far2.is_finite() {
            for (f, t) in out.iter_mut().zip(targets) {
                local.add_to(f, t.x - group.centre);
            }
        }
    }

    /// One tree's part of [`walk_group`](Self::walk_group): the far nodes
    /// into `local`, the rest into `out`.
    #[inline(always)]
    fn walk_tree(
        &self,
        group: &Group,
        targets: &[Target],
        soft: &Softening,
        out: &mut [Field],
        local: &mut LocalExpansion,
    ) {
        let mut k = 0;
        while k < self.nodes.len() {
            let n = &self.nodes[k];
            let (open, softened) = group.opens(n);
            // A pruned node is closed for every target of the box it was
            // exported to, so for every group inside it (`essential`).
            if !open || n.start == PRUNED {
                let d = group.centre - n.com;
                let d2 = d.length_squared();
                if d2 >= group.far2 {
                    local.add_node(d, d2, n.mass, &n.quad);
                } else {
                    for (f, t) in out.iter_mut().zip(targets) {
                        let d = t.x - n.com;
                        add_multipole(f, d, d.length_squared(), n.mass, &n.quad);
                    }
                }
                k = n.skip as usize;
            } else if n.end > n.start {
                let leaf = n.start as usize..n.end as usize;
                for (f, t) in out.iter_mut().zip(targets) {
                    if softened {
                        self.add_leaf(f, t, leaf.clone(), soft);
                    } else {
                        self.add_leaf_point_masses(f, t, leaf.clone());
                    }
                }
                k = n.skip as usize;
            } else {
                k += 1;
            }
        }
    }

    /// The softened direct sum of a leaf's particles at target `t`.
    #[inline(always)]
    fn add_leaf(&self, f: &mut Field, t: &Target, leaf: std::ops::Range<usize>, soft: &Softening) {
        for s in leaf {
            if Some(self.order[s]) == t.skip {
                continue;
            }
            let dx = t.x - self.pos[s];
            let r = dx.length();
            let m = self.mass[s];
            if r == 0.0 {
                // A coincident particle pulls in no direction but still
                // binds: its softened φ at r = 0.
                f.potential +=
                    m * 0.5 * (soft.potential(0.0, t.h) + soft.potential(0.0, self.h[s]));
                continue;
            }
            let (g_over_r, phi) = soft.pair(r, t.h, self.h[s]);
            f.acc -= (m * g_over_r) * dx;
            f.potential += m * phi;
        }
    }

    /// [`add_leaf`](Self::add_leaf) for a leaf outside every softening radius
    /// of the group and of its own particles (so not holding the target
    /// either): the same sums, without the per-particle tests.
    #[inline(always)]
    fn add_leaf_point_masses(&self, f: &mut Field, t: &Target, leaf: std::ops::Range<usize>) {
        for s in leaf {
            let dx = t.x - self.pos[s];
            let inv_r = 1.0 / dx.length();
            let m = self.mass[s];
            f.acc -= (m * (inv_r * inv_r * inv_r)) * dx;
            f.potential += m * -inv_r;
        }
    }

    /// Number of nodes (for diagnostics and tests).
    pub fn n_nodes(&self) -> usize {
        self.nodes.len()
    }
}

/// Where a walk's targets are: their bounding box, the largest softening
/// radius among them, and the squared distance beyond which a closed node
/// goes into the local expansion (∞: none).
#[derive(Clone)]
pub(super) struct Group {
    pub lo: DVec3,
    pub hi: DVec3,
    pub centre: DVec3,
    pub s_own: f64,
    pub far2: f64,
}

impl Group {
    fn of(targets: &[Target], softening_radius: f64) -> Group {
        let (lo, hi) = bounds(targets.iter().map(|t| t.x));
        let s_own = targets.iter().map(|t| t.h).fold(0.0, f64::max) * softening_radius;
        let centre = 0.5 * (lo + hi);
        let radius2 = targets
            .iter()
            .map(|t| (t.x - centre).length_squared())
            .fold(0.0, f64::max);
        let far2 = if targets.len() >= EXPANSION_MIN_TARGETS {
            EXPANSION_DISTANCE * EXPANSION_DISTANCE * radius2
        } else {
            f64::INFINITY
        };
        Group {
            lo,
            hi,
            centre,
            s_own,
            far2,
        }
    }

    /// Whether node `n` must be opened for some point of the box (its com
    /// within the opening radius, or its particles within a softening
    /// radius), and whether the second holds. Both can only turn false as
    /// the box shrinks or `s_own` falls: a node closed for a box is closed
    /// for every group inside it.
    #[inline(always)]
    pub(super) fn opens(&self, n: &Node) -> (bool, bool) {
        let to_com = (self.lo - n.com).max(n.com - self.hi).max(DVec3::ZERO);
        let gap = (n.lo - self.hi).max(self.lo - n.hi).max(DVec3::ZERO);
        let reach = self.s_own.max(n.soft);
        let softened = gap.length_squared() < reach * reach;
        (to_com.length_squared() < n.open2 || softened, softened)
    }
}

fn bounds(points: impl Iterator<Item = DVec3>) -> (DVec3, DVec3) {
    points.fold(
        (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY)),
        |(lo, hi), x| (lo.min(x), hi.max(x)),
    )
}

/// Adds a mass m with its own quadrupole `q` at offset y (parallel-axis theorem).
fn add_quadrupole(quad: &mut [f64; 6], m: f64, y: DVec3, q: &[f64; 6]) {
    let y2 = y.length_squared();
    quad[0] += q[0] + m * (3.0 * y.x * y.x - y2);
    quad[1] += q[1] + m * 3.0 * y.x * y.y;
    quad[2] += q[2] + m * 3.0 * y.x * y.z;
    quad[3] += q[3] + m * (3.0 * y.y * y.y - y2);
    quad[4] += q[4] + m * 3.0 * y.y * y.z;
    quad[5] += q[5] + m * (3.0 * y.z * y.z - y2);
}

/// A symmetric 3×3 matrix stored as (xx, xy, xz, yy, yz, zz) times v.
#[inline(always)]
fn symmetric_times(m: &[f64; 6], v: DVec3) -> DVec3 {
    DVec3::new(
        m[0] * v.x + m[1] * v.y + m[2] * v.z,
        m[1] * v.x + m[3] * v.y + m[4] * v.z,
        m[2] * v.x + m[4] * v.y + m[5] * v.z,
    )
}

/// Monopole and quadrupole terms of a node at separation d = x − com:
/// φ = −M/r − dᵀQd/(2r⁵), a = −∇φ = −M d/r³ + Qd/r⁵ − (5/2)(dᵀQd) d/r⁷.
#[inline(always)]
fn add_multipole(f: &mut Field, d: DVec3, r2: f64, m: f64, q: &[f64; 6]) {
    let inv_r2 = 1.0 / r2;
    let inv_r = inv_r2.sqrt();
    let inv_r3 = inv_r * inv_r2;
    let inv_r5 = inv_r3 * inv_r2;
    let qd = symmetric_times(q, d);
    let dqd = d.dot(qd);
    f.acc += -m * inv_r3 * d + inv_r5 * qd - 2.5 * dqd * inv_r5 * inv_r2 * d;
    f.potential += -m * inv_r - 0.5 * dqd * inv_r5;
}

/// The far field of a group's closed nodes about the group's centre, to
/// second order in the offset y from it (Taylor series of the nodes'
/// monopole and quadrupole potential, the quadrupole's third derivatives
/// left out: they are smaller by (l/d)² than the monopole's):
/// φ(y) = φ₀ + g·y + ½ yᵀHy + ⅙ T[y,y,y], a(y) = −(g + Hy + ½ T[y,y]).
#[derive(Default)]
struct LocalExpansion {
    phi: f64,
    /// ∇φ.
    g: DVec3,
    /// ∂²φ as (xx, xy, xz, yy, yz, zz).
    h: [f64; 6],
    /// ∂³φ as (xxx, xxy, xxz, xyy, xyz, xzz, yyy, yyz, yzz, zzz).
    t: [f64; 10],
}

impl LocalExpansion {
    /// Adds a node of mass m and quadrupole q whose centre of mass is at −d
    /// from the expansion centre (d = centre − com, d2 = |d|²).
    #[inline(always)]
    fn add_node(&mut self, d: DVec3, d2: f64, m: f64, q: &[f64; 6]) {
        let u2 = 1.0 / d2;
        let u = u2.sqrt();
        let u3 = u * u2;
        let u5 = u3 * u2;
        let u7 = u5 * u2;
        let qd = symmetric_times(q, d);
        let dqd = d.dot(qd);
        // φ = −m/r − ½ dᵀQd/r⁵ and its derivatives.
        self.phi += -m * u - 0.5 * dqd * u5;
        self.g += (m * u3 + 2.5 * dqd * u7) * d - u5 * qd;
        let diag = m * u3 + 2.5 * dqd * u7;
        let dd = -3.0 * m * u5 - 17.5 * dqd * u7 * u2;
        let c = 5.0 * u7;
        let pairs = [(0, 0), (0, 1), (0, 2), (1, 1), (1, 2), (2, 2)];
        for (k, &(a, b)) in pairs.iter().enumerate() {
            let delta = if a == b { diag } else { 0.0 };
            self.h[k] += delta + dd * d[a] * d[b] - u5 * q[k] + c * (qd[a] * d[b] + qd[b] * d[a]);
        }
        // Monopole only: ∂³(−m/r) = m[15 dᵢdⱼdₖ/r⁷ − 3(dᵢδⱼₖ + dⱼδᵢₖ + dₖδᵢⱼ)/r⁵].
        let a7 = 15.0 * m * u7;
        let a5 = -3.0 * m * u5;
        let (x, y, z) = (d.x, d.y, d.z);
        self.t[0] += a7 * x * x * x + 3.0 * a5 * x;
        self.t[1] += a7 * x * x * y + a5 * y;
        self.t[2] += a7 * x * x * z + a5 * z;
        self.t[3] += a7 * x * y * y + a5 * x;
        self.t[4] += a7 * x * y * z;
        self.t[5] += a7 * x * z * z + a5 * x;
        self.t[6] += a7 * y * y * y + 3.0 * a5 * y;
        self.t[7] += a7 * y * y * z + a5 * z;
        self.t[8] += a7 * y * z * z + a5 * y;
        self.t[9] += a7 * z * z * z + 3.0 * a5 * z;
    }

    /// Adds the expansion's field at offset y from its centre to `f`.
    #[inline(always)]
    fn add_to(&self, f: &mut Field, y: DVec3) {
        let (h, t) = (&self.h, &self.t);
        let hy = symmetric_times(h, y);
        let (xx, xy, xz, yy, yz, zz) = (
            y.x * y.x,
            y.x * y.y,
            y.x * y.z,
            y.y * y.y,
            y.y * y.z,
            y.z * y.z,
        );
        let tyy = DVec3::new(
            t[0] * xx + 2.0 * (t[1] * xy + t[2] * xz + t[4] * yz) + t[3] * yy + t[5] * zz,
            t[1] * xx + 2.0 * (t[3] * xy + t[4] * xz + t[7] * yz) + t[6] * yy + t[8] * zz,
            t[2] * xx + 2.0 * (t[4] * xy + t[5] * xz + t[8] * yz) + t[7] * yy + t[9] * zz,
        );
        f.acc -= self.g + hy + 0.5 * tyy;
        f.potential += self.phi + y.dot(self.g) + 0.5 * y.dot(hy) + y.dot(tyy) / 6.0;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use spmhd_engine::kernels::CubicSpline;

    /// Direct sum of the same softened pair forces.
    pub(super) fn direct(
        pos: &[DVec3],
        mass: &[f64],
        h: &[f64],
        i: usize,
        soft: &Softening,
    ) -> Field {
        let mut f = Field::default();
        for j in (0..pos.len()).filter(|&j| j != i) {
            let dx = pos[i] - pos[j];
            let r = dx.length();
            let g = 0.5 * (soft.force(r, h[i]) + soft.force(r, h[j]));
            f.acc -= (mass[j] * g / r) * dx;
            f.potential += 0.5 * mass[j] * (soft.potential(r, h[i]) + soft.potential(r, h[j]));
        }
        f
    }

    /// 10⁴ particles: a uniform sphere plus a dense clump (the kind of
    /// distribution a collapse makes), small smoothing lengths.
    pub(super) fn cloud(n: usize) -> (Vec<DVec3>, Vec<f64>, Vec<f64>) {
        let mut rng = rand_pcg::Pcg64::seed_from_u64(7);
        let mut pos = Vec::with_capacity(n);
        while pos.len() < n {
            let x = DVec3::new(rng.random(), rng.random(), rng.random()) * 2.0 - 1.0;
            if x.length() <= 1.0 {
                let clump = pos.len() % 4 == 0;
                pos.push(if clump {
                    0.1 * x + DVec3::new(0.3, 0.0, 0.0)
                } else {
                    x
                });
            }
        }
        let mass = vec![1.0 / n as f64; n];
        let h = pos.iter().map(|x| 0.02 + 0.03 * x.length()).collect();
        (pos, mass, h)
    }

    #[test]
    fn tree_forces_match_direct_summation_to_1e_3_rms_at_the_default_angle() {
        let (pos, mass, h) = cloud(10_000);
        let soft = Softening::of_kernel::<CubicSpline>();
        let tree = Octree::build(&pos, &mass, &h, &soft, super::super::DEFAULT_OPENING_ANGLE);
        // Every third particle left out: groups of part-filled boxes, as with
        // individual time steps.
        let wanted = |i: usize| i % 3 != 1;
        let grouped = tree.fields_where(wanted, &soft);
        let (mut sum2, mut pot2, mut single2, mut n) = (0.0, 0.0, 0.0, 0.0);
        for i in (0..pos.len()).filter(|&i| wanted(i)) {
            let t = grouped[i];
            let single = tree.field_at(pos[i], h[i], Some(i as u32), &soft);
            let d = direct(&pos, &mass, &h, i, &soft);
            sum2 += ((t.acc - d.acc).length() / d.acc.length()).powi(2);
            single2 += ((single.acc - d.acc).length() / d.acc.length()).powi(2);
            pot2 += ((t.potential - d.potential) / d.potential).powi(2);
            n += 1.0;
        }
        assert!(
            grouped[1] == Field::default(),
            "unwanted particles get no field"
        );
        let rms = (sum2 / n).sqrt();
        let rms_single = (single2 / n).sqrt();
        let rms_pot = (pot2 / n).sqrt();
        eprintln!(
            "rms relative force error {rms:.3e} (a walk per particle: {rms_single:.3e}), potential {rms_pot:.3e}"
        );
        assert!(rms <= 1e-3, "rms relative force error {rms:.3e}");
        // A group's walk opens at least the nodes a lone target's does, and
        // its local expansion does not give that accuracy back.
        assert!(rms <= rms_single, "{rms:.3e} against {rms_single:.3e}");
        assert!(
            rms_pot <= 1e-4,
            "rms relative potential error {rms_pot:.3e}"
        );
    }

    /// The local expansion of a node's multipole field: exact at its
    /// centre, and its error shrinks as |y|³ (a point mass) or at least as
    /// |y|² (l/d)² (the quadrupole's third derivatives left out).
    #[test]
    fn the_local_expansion_converges_to_the_multipole_field() {
        let field = |d: DVec3, m: f64, q: &[f64; 6]| {
            let mut f = Field::default();
            add_multipole(&mut f, d, d.length_squared(), m, q);
            f
        };
        let error = |m: f64, q: &[f64; 6], y: DVec3| {
            let d = DVec3::new(1.0, 0.4, -0.3);
            let mut local = LocalExpansion::default();
            local.add_node(d, d.length_squared(), m, q);
            let mut f = Field::default();
            local.add_to(&mut f, y);
            let exact = field(d + y, m, q);
            (
                (f.acc - exact.acc).length() / exact.acc.length(),
                ((f.potential - exact.potential) / exact.potential).abs(),
            )
        };
        let y = DVec3::new(0.1, -0.07, 0.05);
        let none = [0.0; 6];
        assert!(error(2.0, &none, DVec3::ZERO).0 < 1e-15);
        let (coarse, fine) = (error(2.0, &none, y), error(2.0, &none, 0.5 * y));
        assert!(coarse.0 < 5e-3 && coarse.1 < 1e-4, "{coarse:?}");
        assert!(coarse.0 / fine.0 > 7.0, "acc: {coarse:?} then {fine:?}");
        assert!(
            coarse.1 / fine.1 > 14.0,
            "potential: {coarse:?} then {fine:?}"
        );
        // A node of side l = 0.2 has |Q| ~ m l²: its left-out terms are small.
        let mut q = [0.0; 6];
        for x in [DVec3::new(0.1, 0.0, 0.05), DVec3::new(-0.1, 0.02, -0.05)] {
            add_quadrupole(&mut q, 1.0, x, &[0.0; 6]);
        }
        let (with_q, with_q_fine) = (error(2.0, &q, y), error(2.0, &q, 0.5 * y));
        assert!(with_q.0 < 1.5 * coarse.0, "{with_q:?} against {coarse:?}");
        assert!(
            with_q.0 / with_q_fine.0 > 3.5,
            "{with_q:?} then {with_q_fine:?}"
        );
    }

    #[test]
    fn a_closed_tree_is_exact_and_momentum_conserving() {
        // θ → 0 opens every node: the walk is the direct sum, pairs antisymmetric.
        let (pos, mass, h) = cloud(500);
        let soft = Softening::of_kernel::<CubicSpline>();
        let tree = Octree::build(&pos, &mass, &h, &soft, 1e-6);
        let mut p = DVec3::ZERO;
        let grouped = tree.fields_where(|_| true, &soft);
        for i in 0..pos.len() {
            let t = grouped[i];
            let d = direct(&pos, &mass, &h, i, &soft);
            assert!((t.acc - d.acc).length() <= 1e-12 * d.acc.length());
            p += mass[i] * t.acc;
        }
        assert!(p.length() < 1e-13, "net force {p}");
    }
}
