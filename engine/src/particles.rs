//! The gathered particle arrays: spatially sorted copies of the components that
//! neighbour loops read (DESIGN §6–7). The ECS stays the source of truth:
//! [`gather_particles`] copies in at the start of the rate evaluation,
//! [`scatter_particles`] writes the results back.

use crate::components::*;
use crate::decomposition::HaloParticle;
use crate::domain::Domain;
use crate::kernels::KernelChoice;
use crate::neighbours::{CellGrid, NeighbourTree, PairList, Search, morton_order};
use bevy_ecs::prelude::*;
use glam::DVec3;
use rayon::prelude::*;

/// Sorted particle columns. Index `s` is the sorted index; loops use it.
#[derive(Resource, Default)]
pub struct ParticleArrays {
    /// Entity of each sorted particle.
    pub entity: Vec<Entity>,
    pub id: Vec<u64>,
    pub mass: Vec<f64>,
    pub pos: Vec<DVec3>,
    pub vel: Vec<DVec3>,
    pub u: Vec<f64>,
    pub b: Vec<DVec3>,
    pub psi: Vec<f64>,
    /// Smoothing length: the guess on gather, the solution after `Density`.
    pub h: Vec<f64>,
    pub rho: Vec<f64>,
    /// Grad-h correction Ω = 1 + (h/(dρ)) ∂ρ/∂h.
    pub omega: Vec<f64>,
    pub pressure: Vec<f64>,
    pub sound_speed: Vec<f64>,
    pub acc: Vec<DVec3>,
    pub dudt: Vec<f64>,
    pub dbdt: Vec<DVec3>,
    pub dpsidt: Vec<f64>,
    pub divb: Vec<f64>,
    /// Largest signal speed over the particle's pairs (for the time step).
    pub vsig: Vec<f64>,
    /// Boundary particles ([`Frozen`]): neighbours only.
    pub frozen: Vec<bool>,
    /// Copies of another rank's particles ([`HaloParticle`]): neighbours
    /// only, with their owner's h, ρ and Ω (never solved or rated here).
    pub halo: Vec<bool>,
    /// Whether the particle has a pair list this evaluation: all, or with
    /// individual time steps the rated and boundary particles (all their
    /// neighbours) and their neighbours (only their rated and boundary
    /// partners); set by [`build_pair_list`].
    pub near: Vec<bool>,
    /// Whether this evaluation solved the particle's density and computed its
    /// rates (all, unless an integrator with individual time steps evaluates
    /// only its active particles): `Scatter` writes h, ρ, Ω, the rates and ∇·B
    /// back only for these, the others keep those of their last evaluation
    /// (a density plugin may predict h and ρ from them for the step). Boundary
    /// particles are never rated then, but their density is solved every
    /// evaluation and `Scatter` writes their h, ρ and Ω.
    pub rated: Vec<bool>,
    pub grid: CellGrid,
    /// The octree of a box with no periodic axis (None otherwise): searches
    /// use it instead of the grid ([`search`](Self::search)).
    pub tree: Option<NeighbourTree>,
    pub pairs: PairList,
    /// sorted index by entity index at the last gather (u32::MAX: none).
    sorted_of_entity: Vec<u32>,
}

impl ParticleArrays {
    pub fn len(&self) -> usize {
        self.pos.len()
    }

    pub fn is_empty(&self) -> bool {
        self.pos.is_empty()
    }

    /// The neighbour search of this step: the tree if the box has one, else the grid.
    pub fn search(&self) -> Search<'_> {
        Search::of(&self.grid, self.tree.as_ref())
    }

    /// The sorted index of entity `e` at the last gather, if it was gathered.
    pub fn sorted_index(&self, e: Entity) -> Option<usize> {
        let s = *self.sorted_of_entity.get(e.index_u32() as usize)? as usize;
        (self.entity.get(s) == Some(&e)).then_some(s)
    }

    /// Whether this evaluation solves particle s's density: the rated ones
    /// and the boundary ones (never rated with individual steps, but solved
    /// every time); never a halo row (its owner solves it, and a share
    /// brings the result).
    pub fn density_solved(&self, s: usize) -> bool {
        (self.rated[s] || self.frozen[s]) && !self.halo[s]
    }

    /// Whether every particle is rated (a global step).
    pub fn all_rated(&self) -> bool {
        self.rated.iter().all(|&r| r)
    }
}

type GatherData = (
    Entity,
    &'static ParticleId,
    &'static Mass,
    &'static Position,
    &'static Velocity,
    &'static InternalEnergy,
    &'static MagneticField,
    &'static Psi,
    &'static SmoothingLength,
    &'static Density,
    &'static GradH,
    Has<Frozen>,
    Has<HaloParticle>,
);

/// The scale of the neighbour grid when it must not depend on which
/// particles this process holds (one of several ranks): the largest h and
/// the particle count of the whole run. With it every rank cuts the box
/// into the same cells, so the sorted order — by cell, then particle id —
/// puts any two particles in the same order on every rank, and each sum
/// over a particle's neighbours runs in one process's order. Without it
/// (one process) the gather takes both from its own particles.
#[derive(Resource, Clone, Copy, Debug, PartialEq)]
pub struct SharedGridScale {
    pub h_max: f64,
    pub particles: usize,
}

/// Cell width in kernel supports of the largest h: about two cells per
/// support, so a search skips the cells beyond its radius (measured, box3d
/// and alfven2d: 0.3–2.5% faster than one cell of 1.1 supports; 1/3 support
/// is slower, the per-row overhead wins).
const CELL_MARGIN: f64 = 0.55;

/// Copies the state components into spatially sorted arrays and builds the grid.
pub fn gather_particles(
    q: Query<GatherData>,
    domain: Res<Domain>,
    kernel: Res<KernelChoice>,
    shared: Option<Res<SharedGridScale>>,
    mut arr: ResMut<ParticleArrays>,
) {
    // Each table's columns as slices (one table, unless e.g. boundary
    // particles form another); a row is (table, index in it).
    let tables: Vec<_> = q
        .contiguous_iter()
        .expect("the particle components are stored in tables")
        .collect();
    let mut rows: Vec<(u32, u32)> = tables
        .iter()
        .enumerate()
        .flat_map(|(c, t)| (0..t.0.len() as u32).map(move |k| (c as u32, k)))
        .collect();
    let id = |&(c, k): &(u32, u32)| tables[c as usize].1[k as usize].0;
    // In particle-id order, whatever order the ECS iterates its tables in (it
    // changes with the archetypes, e.g. of boundary particles, and with
    // unrelated code): the grid's sort breaks ties by this order, and so fixes
    // every summation order. Already sorted with one table: a check only.
    if !rows.par_windows(2).all(|w| id(&w[0]) < id(&w[1])) {
        rows.par_sort_unstable_by_key(id);
    }
    let n = rows.len();
    let pos_rows: Vec<DVec3> = rows
        .par_iter()
        .map(|&(c, k)| tables[c as usize].3[k as usize].0)
        .collect();
    let (h_max, count) = match shared {
        Some(s) => (s.h_max, s.particles),
        None => (
            rows.par_iter()
                .map(|&(c, k)| tables[c as usize].8[k as usize].0)
                .reduce(|| 0.0, f64::max),
            n,
        ),
    };
    // Boxes without periodic axes get the octree (h may span decades there),
    // and the particles its spatial (Morton) order; the grid is then one cell.
    let use_tree = !domain.periodic.iter().any(|&p| p);
    let (grid, perm) = if use_tree {
        (
            CellGrid::build(&domain, &pos_rows, f64::INFINITY).0,
            morton_order(&pos_rows),
        )
    } else {
        CellGrid::build_for(
            &domain,
            &pos_rows,
            kernel.0.radius() * h_max * CELL_MARGIN,
            count,
        )
    };
    // The (table, index) of each sorted particle.
    let source: Vec<(u32, u32)> = perm.par_iter().map(|&r| rows[r as usize]).collect();
    let a = &mut *arr;
    a.grid = grid;
    fn fill<T: Send>(
        dst: &mut Vec<T>,
        source: &[(u32, u32)],
        f: impl Fn(usize, usize) -> T + Sync,
    ) {
        dst.clear();
        dst.par_extend(
            source
                .par_iter()
                .with_min_len(1024)
                .map(|&(c, k)| f(c as usize, k as usize)),
        );
    }
    fill(&mut a.entity, &source, |c, k| tables[c].0[k]);
    fill(&mut a.id, &source, |c, k| tables[c].1[k].0);
    fill(&mut a.mass, &source, |c, k| tables[c].2[k].0);
    fill(&mut a.pos, &source, |c, k| tables[c].3[k].0);
    fill(&mut a.vel, &source, |c, k| tables[c].4[k].0);
    fill(&mut a.u, &source, |c, k| tables[c].5[k].0);
    fill(&mut a.b, &source, |c, k| tables[c].6[k].0);
    fill(&mut a.psi, &source, |c, k| tables[c].7[k].0);
    fill(&mut a.h, &source, |c, k| tables[c].8[k].0);
    fill(&mut a.frozen, &source, |c, _| tables[c].11);
    fill(&mut a.halo, &source, |c, _| tables[c].12);
    // The last solve's ρ and Ω: what particles the density system skips keep.
    fill(&mut a.rho, &source, |c, k| tables[c].9[k].0);
    fill(&mut a.omega, &source, |c, k| tables[c].10[k].0);
    // Everything but the halo is rated here (an integrator with individual
    // steps narrows it to the active particles).
    a.rated.clear();
    a.rated.extend(a.halo.iter().map(|&h| !h));
    a.near.clear();
    a.near.resize(n, true);
    let last_index = a.entity.iter().map(|e| e.index_u32() as usize + 1).max();
    a.sorted_of_entity.clear();
    a.sorted_of_entity.resize(last_index.unwrap_or(0), u32::MAX);
    for (s, e) in a.entity.iter().enumerate() {
        a.sorted_of_entity[e.index_u32() as usize] = s as u32;
    }
    for v in [
        &mut a.pressure,
        &mut a.sound_speed,
        &mut a.dudt,
        &mut a.dpsidt,
        &mut a.divb,
        &mut a.vsig,
    ] {
        v.clear();
        v.resize(n, 0.0);
    }
    for v in [&mut a.acc, &mut a.dbdt] {
        v.clear();
        v.resize(n, DVec3::ZERO);
    }
    a.pairs.clear();
    a.tree = use_tree.then(|| NeighbourTree::build(&a.pos, &a.h));
}

/// Builds the pair list (and its kernel gradients) from the solved smoothing
/// lengths: the lists of every particle in a global step; with individual
/// time steps those of the rated and boundary particles, and for every
/// particle in their lists a list of its partners among them (these are then
/// the [`near`](ParticleArrays::near) ones).
pub fn build_pair_list(
    mut arr: ResMut<ParticleArrays>,
    kernel: Res<KernelChoice>,
    domain: Res<Domain>,
) {
    let a = &mut *arr;
    // The density solve changed h since the tree was built.
    if let Some(tree) = a.tree.as_mut() {
        tree.refresh_h(&a.h);
    }
    let search = Search::of(&a.grid, a.tree.as_ref());
    // No pair of two halo rows is used (their rates, gradients and densities
    // are their owners'): a halo row lists only this rank's particles.
    let apart = a.halo.contains(&true).then_some(&a.halo[..]);
    crate::with_kernel!(kernel.0, K => {
        let k = crate::kernels::KernelEval::<K>::new(domain.dim);
        if a.all_rated() {
            a.pairs.rebuild(search, &a.pos, &a.h, &a.near, apart, &k)
        } else {
            // Boundary particles are never rated but keep full lists: their
            // gradients are summed afresh (they have no last evaluation).
            let full: Vec<bool> = a.rated.iter().zip(&a.frozen).map(|(&r, &f)| r || f).collect();
            a.near = a.pairs.rebuild_around(search, &a.pos, &a.h, &full, apart, &k);
        }
    });
}

type ScatterData = (
    Entity,
    &'static mut SmoothingLength,
    &'static mut Density,
    &'static mut GradH,
    &'static mut Pressure,
    &'static mut SoundSpeed,
    &'static mut Acceleration,
    &'static mut EnergyRate,
    &'static mut InductionRate,
    &'static mut PsiRate,
    &'static mut DivergenceB,
);

/// Writes the rate evaluation's results back into the components (h, ρ, Ω
/// and the rates only of the particles it [`rated`](ParticleArrays::rated), and
/// h, ρ, Ω of the boundary particles, which a density system solves every time):
/// in a global step one field at a time over each table's contiguous
/// columns, in parallel; with individual steps row by row for the rated ones.
pub fn scatter_particles(mut q: Query<ScatterData>, arr: Res<ParticleArrays>) {
    let a = &*arr;
    let tables = q
        .contiguous_iter_mut()
        .expect("the particle components are stored in tables");
    for (
        rows,
        mut h,
        mut rho,
        mut omega,
        mut p,
        mut cs,
        mut acc,
        mut du,
        mut db,
        mut dpsi,
        mut divb,
    ) in tables
    {
        // Each row's sorted index through the gather's entity map.
        let sorted: Vec<Option<usize>> = rows.par_iter().map(|&e| a.sorted_index(e)).collect();
        let sorted = &sorted[..];
        put(&mut p, sorted, |s| Some(Pressure(a.pressure[s])));
        put(&mut cs, sorted, |s| Some(SoundSpeed(a.sound_speed[s])));
        if a.all_rated() {
            put(&mut h, sorted, |s| Some(SmoothingLength(a.h[s])));
            put(&mut rho, sorted, |s| Some(Density(a.rho[s])));
            put(&mut omega, sorted, |s| Some(GradH(a.omega[s])));
            put(&mut acc, sorted, |s| Some(Acceleration(a.acc[s])));
            put(&mut du, sorted, |s| Some(EnergyRate(a.dudt[s])));
            put(&mut db, sorted, |s| Some(InductionRate(a.dbdt[s])));
            put(&mut dpsi, sorted, |s| Some(PsiRate(a.dpsidt[s])));
            put(&mut divb, sorted, |s| Some(DivergenceB(a.divb[s])));
            continue;
        }
        // Only the rated ones (with individual steps a few): the others' h
        // and ρ were predicted from these, not solved, and their rates kept.
        // Boundary particles are solved every evaluation: their h, ρ, Ω too.
        let solved: Vec<(usize, usize)> = sorted
            .iter()
            .enumerate()
            .filter_map(|(k, s)| s.filter(|&s| a.density_solved(s)).map(|s| (k, s)))
            .collect();
        // One slice each: every deref of a column marks all its rows changed.
        let (h, rho, omega, acc) = (&mut *h, &mut *rho, &mut *omega, &mut *acc);
        let (du, db, dpsi, divb) = (&mut *du, &mut *db, &mut *dpsi, &mut *divb);
        for (k, s) in solved {
            h[k] = SmoothingLength(a.h[s]);
            rho[k] = Density(a.rho[s]);
            omega[k] = GradH(a.omega[s]);
            if !a.rated[s] {
                continue;
            }
            acc[k] = Acceleration(a.acc[s]);
            du[k] = EnergyRate(a.dudt[s]);
            db[k] = InductionRate(a.dbdt[s]);
            dpsi[k] = PsiRate(a.dpsidt[s]);
            divb[k] = DivergenceB(a.divb[s]);
        }
    }
}

/// `dst[k] = value(s)` for rows k gathered as sorted particle s, where that is Some, in parallel.
fn put<T: Send>(
    dst: &mut [T],
    sorted: &[Option<usize>],
    value: impl Fn(usize) -> Option<T> + Sync,
) {
    dst.par_iter_mut()
        .with_min_len(4096)
        .zip(sorted.par_iter())
        .for_each(|(d, s)| {
            if let Some(v) = s.and_then(&value) {
                *d = v;
            }
        });
}
