//! The points of a step where the ranks of a distributed run meet
//! ([`Ranks`] present, more than one rank):
//!
//! * before the gather ([`GatherSet::Exchange`]): particles move to the rank
//!   of their key range and each rank receives its halo — the others'
//!   particles within reach of its own, with what a neighbour reads of their
//!   state ([`Part::Halo`](crate::store::transfer::Part));
//! * after the density ([`StepSet::ShareDensity`]): the owners' solved h, ρ
//!   and Ω are copied into the halo's rows of the arrays;
//! * after the gradients ([`StepSet::ShareGradients`]): a scheme copies the
//!   gradients it made into the halo rows with [`share_rows`];
//! * after the time-step proposals ([`TimestepSet::Agree`]): the smallest
//!   step of any rank;
//! * after the scatter: the halo is dropped, so between steps each rank holds
//!   only its own particles.
//!
//! Every own particle then sees all its neighbours with their owners' values,
//! in the order one process would (the shared grid scale and the sorted
//! order by cell and id), so its sums — and the run — are bitwise those of
//! one process.
//!
//! [`GatherSet::Exchange`]: crate::schedule::GatherSet::Exchange
//! [`StepSet::ShareDensity`]: crate::schedule::StepSet::ShareDensity
//! [`StepSet::ShareGradients`]: crate::schedule::StepSet::ShareGradients
//! [`TimestepSet::Agree`]: crate::schedule::TimestepSet::Agree

use super::collective::{decompose, despawn_halo, exchange_halo, migrate, rank_boxes};
use super::{HaloParticle, KeyFrame, domain_boxes};
use crate::components::{ParticleId, Position, SmoothingLength};
use crate::domain::Domain;
use crate::kernels::KernelChoice;
use crate::particles::{ParticleArrays, SharedGridScale};
use crate::ranks::{Ranks, from_wire, to_wire};
use crate::run_error::{SetupError, StepFailure};
use crate::time::{SimClock, TimestepLimit};
use bevy_ecs::prelude::*;
use bevy_ecs::system::SystemParam;
use glam::DVec3;

/// How far past its h at the exchange a particle's neighbours are sent:
/// the density solve may grow h (and its Newton iterates look 5% past the
/// support of each h they pass), up to `HALO_REACH / 1.05` times the guess.
pub const HALO_REACH: f64 = 1.25;

/// The reach of the first evaluation, whose guesses are the set-up's h
/// (measured: 1.27× off next to the walls of `mhd_rt`), not a last solve.
pub const FIRST_HALO_REACH: f64 = 2.0;

/// Morton level of the boxes that describe a rank's domain to the others.
const BOX_LEVEL: u32 = 4;

/// Which of this rank's own particles this step evaluates (solves or rates),
/// where an integrator evaluates only some (individual time steps): the
/// others then get the neighbours of these and, of the rest, only those
/// this step evaluates (an inactive neighbour takes its half of each pair
/// with them). Absent: every particle, every step.
#[derive(Resource, Clone, Copy)]
pub struct EvaluatedThisStep(pub fn(&World, Entity) -> bool);

/// How often each own particle is evaluated, relative to the others (with
/// individual time steps 2^bin; absent: all alike). The cut balances
/// `1 + EVALUATION_WORK · rate / (the largest rate of any rank)` per
/// particle: the rows every sub-step touches, and the evaluations.
#[derive(Resource, Clone, Copy)]
pub struct EvaluationRate(pub fn(&World, Entity) -> f64);

/// What an evaluation weighs against a row's share of one sub-step's
/// bookkeeping (its gather, drift, export test). On the 2e4 collapse's core
/// phase on 2 ranks, 0 left rank 0 with 1.21× rank 1's evaluations, 32 with
/// 1.02× (and 0.91× its rows): docs/notes/distributed_runs.md.
pub const EVALUATION_WORK: f64 = 32.0;

/// Which own particles this rank sent to each rank, and the halo it got (in
/// rank order, each owner's in its export order): the rows a share fills.
#[derive(Resource, Default)]
pub struct HaloLinks {
    pub sent: Vec<Vec<Entity>>,
    pub came: Vec<Entity>,
    /// The halo holds the neighbours of every own particle whose solved h is
    /// at most `reach / 1.05` times its h at the exchange.
    pub reach: f64,
}

/// This rank's halo over the run: how many exchanges, how many of them cut
/// the curve afresh, and the own and halo particles they summed (the halo
/// fraction, for the cost of a run on more ranks:
/// docs/notes/distributed_runs.md).
#[derive(Resource, Clone, Copy, Debug, Default)]
pub struct HaloStats {
    pub exchanges: u64,
    pub cuts: u64,
    pub own: u64,
    pub halo: u64,
}

/// A per-particle value that [`share_rows`] copies as f64s.
pub trait Shared: Copy + Send + Sync {
    const LEN: usize;
    fn write(&self, out: &mut Vec<f64>);
    fn read(v: &[f64]) -> Self;
}

impl Shared for f64 {
    const LEN: usize = 1;
    fn write(&self, out: &mut Vec<f64>) {
        out.push(*self);
    }
    fn read(v: &[f64]) -> f64 {
        v[0]
    }
}

impl Shared for DVec3 {
    const LEN: usize = 3;
    fn write(&self, out: &mut Vec<f64>) {
        out.extend(self.to_array());
    }
    fn read(v: &[f64]) -> DVec3 {
        DVec3::new(v[0], v[1], v[2])
    }
}

impl<const N: usize> Shared for [f64; N] {
    const LEN: usize = N;
    fn write(&self, out: &mut Vec<f64>) {
        out.extend(self);
    }
    fn read(v: &[f64]) -> [f64; N] {
        v.try_into().expect("N values")
    }
}

/// Overwrites the halo rows of `column` (a per-row quantity of the arrays'
/// sorted order) with the values their owners hold in theirs. Every rank
/// must call it at the same point of the step.
pub fn share_rows<T: Shared>(
    ranks: &Ranks,
    links: &HaloLinks,
    arr: &ParticleArrays,
    column: &mut [T],
) {
    let row = |e: Entity| {
        arr.sorted_index(e)
            .expect("a linked particle is in the arrays")
    };
    let parcels: Vec<Vec<u8>> = links
        .sent
        .iter()
        .map(|to| {
            let mut values = Vec::with_capacity(to.len() * T::LEN);
            to.iter().for_each(|&e| column[row(e)].write(&mut values));
            to_wire(&values)
        })
        .collect();
    let came: Vec<f64> = ranks
        .0
        .all_to_all(&parcels)
        .iter()
        .flat_map(|b| from_wire::<f64>(b))
        .collect();
    assert_eq!(
        came.len(),
        links.came.len() * T::LEN,
        "rank {}: a share brought values for another halo",
        ranks.rank()
    );
    for (&e, v) in links.came.iter().zip(came.chunks_exact(T::LEN)) {
        column[row(e)] = T::read(v);
    }
}

/// The halo of a distributed run's step, for a system that fills its rows
/// with their owners' values ([`share`](Self::share)); nothing to do on one rank.
#[derive(SystemParam)]
pub struct HaloRows<'w> {
    ranks: Option<Res<'w, Ranks>>,
    links: Option<Res<'w, HaloLinks>>,
}

impl HaloRows<'_> {
    /// [`share_rows`] of `column` on several ranks (every rank must call it
    /// at the same point); nothing on one.
    pub fn share<T: Shared>(&self, arr: &ParticleArrays, column: &mut [T]) {
        if let (Some(ranks), Some(links)) = (self.ranks.as_deref(), self.links.as_deref())
            && ranks.size() > 1
        {
            share_rows(ranks, links, arr, column);
        }
    }
}

/// Whether this run has several ranks.
pub fn distributed(ranks: Option<Res<Ranks>>) -> bool {
    ranks.is_some_and(|r| r.size() > 1)
}

/// A set-up system for what a plugin cannot do on several ranks yet: on a
/// distributed run it stops the set-up with `why` (what and what to do).
pub fn refuse_on_ranks(why: &'static str) -> impl FnMut(Option<Res<Ranks>>, Commands) {
    move |ranks, mut commands| {
        if let Some(r) = ranks.filter(|r| r.size() > 1) {
            commands.insert_resource(SetupError(format!(
                "{why} (this run has {} ranks)",
                r.size()
            )));
        }
    }
}

/// At setup every rank holds the whole set (each spawned or restored the
/// same particles): each keeps those of its key range, cut as the first
/// step's exchange cuts them, so nothing needs to move then.
pub fn keep_own_range(world: &mut World) {
    let ranks = world.resource::<Ranks>().clone();
    let domain = world.resource::<Domain>().clone();
    let all = own_particles(world);
    let pos: Vec<DVec3> = all.iter().map(|p| p.2).collect();
    let keys = KeyFrame::of(&domain, &pos).keys(&pos);
    let d = super::Decomposition::balanced(&keys, &vec![1.0; keys.len()], ranks.size());
    for (p, &k) in all.iter().zip(&keys) {
        if d.rank_of(k) != ranks.rank() {
            world.despawn(p.1);
        }
    }
}

/// The keys' frame of this step, the same on every rank: the box, or in a
/// box with no periodic axis the bounding box of every rank's particles (as
/// [`keep_own_range`] sees it, every rank holding all of them then).
fn key_frame(ranks: &Ranks, domain: &Domain, own: &[DVec3]) -> KeyFrame {
    if domain.periodic.iter().any(|&p| p) {
        return KeyFrame::of(domain, own);
    }
    let (lo, hi) = super::keys::bounds(own);
    // Negated highs: one gather of minima gives both corners.
    let corners = ranks.gather(&[lo.x, lo.y, lo.z, -hi.x, -hi.y, -hi.z]);
    let min = |a: usize| {
        corners
            .iter()
            .skip(a)
            .step_by(6)
            .copied()
            .fold(f64::INFINITY, f64::min)
    };
    KeyFrame::spanning(
        DVec3::new(min(0), min(1), min(2)),
        -DVec3::new(min(3), min(4), min(5)),
    )
}

/// Moves the particles to their ranks and brings each rank its halo (see
/// the module's page); sets the grid scale of the whole run.
pub fn exchange_for_step(world: &mut World) {
    let ranks = world.resource::<Ranks>().clone();
    if let Err(why) = exchange(world, &ranks) {
        world.insert_resource(StepFailure(why));
    }
}

fn own_particles(world: &mut World) -> Vec<(u64, Entity, DVec3, f64)> {
    let mut q = world.query_filtered::<(Entity, &ParticleId, &Position, &SmoothingLength), Without<HaloParticle>>();
    let mut own: Vec<_> = q
        .iter(world)
        .map(|(e, id, x, h)| (id.0, e, x.0, h.0))
        .collect();
    own.sort_unstable_by_key(|p| p.0);
    own
}

fn exchange(world: &mut World, ranks: &Ranks) -> Result<(), String> {
    let domain = world.resource::<Domain>().clone();
    // Each particle to the rank of its key range (work: one per particle).
    let own = own_particles(world);
    let pos: Vec<DVec3> = own.iter().map(|p| p.2).collect();
    let frame = key_frame(ranks, &domain, &pos);
    let keys = frame.keys(&pos);
    let work = particle_work(world, ranks, &own);
    let d = cut_for_step(world, ranks, &keys, &work);
    let me = ranks.rank();
    let leaving: Vec<(Entity, usize)> = own
        .iter()
        .zip(&keys)
        .map(|(p, &k)| (p.1, d.rank_of(k)))
        .filter(|&(_, r)| r != me)
        .collect();
    migrate(ranks, world, &leaving)?;
    // The halo: the others' particles within `reach` supports of the h of
    // this rank's own and of their own.
    let clock = world.resource::<SimClock>();
    let first = clock.step == 0 && (clock.dt == 0.0 || clock.relaxing);
    let reach = if first { FIRST_HALO_REACH } else { HALO_REACH };
    let own = own_particles(world);
    let entities: Vec<Entity> = own.iter().map(|p| p.1).collect();
    let pos: Vec<DVec3> = own.iter().map(|p| p.2).collect();
    let reaches: Vec<f64> = own.iter().map(|p| reach * p.3).collect();
    let keys = frame.keys(&pos);
    let support = world.resource::<KernelChoice>().0.radius();
    let evaluated = world.get_resource::<EvaluatedThisStep>().map(|f| {
        entities
            .iter()
            .map(|&e| (f.0)(world, e))
            .collect::<Vec<bool>>()
    });
    let mine = vec![me; own.len()];
    let all_boxes = rank_boxes(ranks, &own_boxes(&d, me, &keys, &pos, &reaches, None));
    let exports = match evaluated {
        None => all_boxes.exports(&mine, &pos, &reaches, support, &domain),
        Some(evaluated) => {
            // What the others' evaluated particles need (the neighbours of
            // their boxes), and this rank's evaluated ones near any of theirs.
            let evaluated_boxes = own_boxes(&d, me, &keys, &pos, &reaches, Some(&evaluated));
            let evaluated_boxes = rank_boxes(ranks, &evaluated_boxes);
            let near = evaluated_boxes.exports(&mine, &pos, &reaches, support, &domain);
            let active =
                all_boxes.exports_of(&mine, &pos, &reaches, support, &domain, |j| evaluated[j]);
            near.into_iter()
                .zip(active)
                .map(|(a, b)| union(a, b))
                .collect()
        }
    };
    let came = exchange_halo(ranks, world, &entities, &exports)?;
    let sent = exports
        .iter()
        .map(|list| list.iter().map(|&k| entities[k as usize]).collect())
        .collect();
    let mut stats = world.get_resource_or_init::<HaloStats>();
    stats.exchanges += 1;
    stats.own += own.len() as u64;
    stats.halo += came.len() as u64;
    world.insert_resource(HaloLinks { sent, came, reach });
    let h_max = own.iter().map(|p| p.3).fold(0.0, f64::max);
    world.insert_resource(SharedGridScale {
        h_max: ranks.max(h_max),
        particles: ranks.total(own.len() as u64) as usize,
    });
    Ok(())
}

/// The cut of the last step that made one, kept while it stays balanced
/// ([`REBALANCE_AT`]): a new cut all-gathers and sorts every particle's key.
#[derive(Resource, Clone, Debug)]
pub struct KeptCut(pub super::Decomposition);

/// The imbalance (the largest rank's work over the mean) above which a step
/// cuts the curve afresh; below it the last cut stays and only the
/// particles whose keys left their rank's range move. Where the cut lies
/// changes no result (every sum runs in one process's order), only the
/// time the ranks take.
pub const REBALANCE_AT: f64 = 1.03;

/// The kept cut if, with this step's keys and work, no rank holds more than
/// [`REBALANCE_AT`] times the mean work; otherwise a new balanced cut (kept).
/// Every rank takes the same decision: it is made from every rank's sums.
fn cut_for_step(
    world: &mut World,
    ranks: &Ranks,
    keys: &[u64],
    work: &[f64],
) -> super::Decomposition {
    let size = ranks.size();
    if let Some(kept) = world
        .get_resource::<KeptCut>()
        .filter(|k| k.0.ranks() == size)
    {
        let mine = kept
            .0
            .work_by_rank(keys.iter().copied().zip(work.iter().copied()));
        // Row q: rank q's work by the rank that will hold it.
        let all = ranks.gather(&mine);
        let sums: Vec<f64> = (0..size)
            .map(|r| (0..size).map(|q| all[q * size + r]).sum())
            .collect();
        let mean = sums.iter().sum::<f64>() / size as f64;
        let largest = sums.iter().copied().fold(0.0, f64::max);
        if largest <= REBALANCE_AT * mean {
            return kept.0.clone();
        }
    }
    let d = decompose(ranks, keys, work);
    world.insert_resource(KeptCut(d.clone()));
    world.get_resource_or_init::<HaloStats>().cuts += 1;
    d
}

/// Each own particle's work for the cut (see [`EvaluationRate`]).
fn particle_work(world: &World, ranks: &Ranks, own: &[(u64, Entity, DVec3, f64)]) -> Vec<f64> {
    let Some(rate) = world.get_resource::<EvaluationRate>().copied() else {
        return vec![1.0; own.len()];
    };
    let rates: Vec<f64> = own.iter().map(|p| (rate.0)(world, p.1)).collect();
    let fastest = ranks.max(rates.iter().copied().fold(0.0, f64::max));
    rates
        .iter()
        .map(|&r| 1.0 + EVALUATION_WORK * r / fastest.max(f64::MIN_POSITIVE))
        .collect()
}

/// This rank's boxes of its own particles (those `only` marks, if given).
fn own_boxes(
    d: &super::Decomposition,
    me: usize,
    keys: &[u64],
    pos: &[DVec3],
    reaches: &[f64],
    only: Option<&[bool]>,
) -> Vec<super::DomainBox> {
    let mut boxes = match only {
        None => domain_boxes(d, keys, pos, reaches, BOX_LEVEL),
        Some(only) => domain_boxes(
            d,
            &picked(keys, only),
            &picked(pos, only),
            &picked(reaches, only),
            BOX_LEVEL,
        ),
    };
    boxes.swap_remove(me)
}

/// The values of `v` that `only` marks, in order.
fn picked<T: Copy>(v: &[T], only: &[bool]) -> Vec<T> {
    v.iter().zip(only).filter(|p| *p.1).map(|p| *p.0).collect()
}

/// The ascending union of two ascending index lists.
fn union(a: Vec<u32>, b: Vec<u32>) -> Vec<u32> {
    let mut all: Vec<u32> = a.into_iter().chain(b).collect();
    all.sort_unstable();
    all.dedup();
    all
}

/// The owners' h, ρ and Ω into the halo rows; a particle whose h grew past
/// the halo's reach stops the step on every rank (its neighbours may be
/// missing).
pub fn share_density(
    ranks: Res<Ranks>,
    links: Option<Res<HaloLinks>>,
    mut arr: ResMut<ParticleArrays>,
    guesses: Query<&SmoothingLength, Without<HaloParticle>>,
    mut commands: Commands,
) {
    // No links: the exchange failed, and the step with it.
    let Some(links) = links else { return };
    let a = &mut *arr;
    let grown = (0..a.len()).find(|&s| {
        !a.halo[s]
            && guesses
                .get(a.entity[s])
                .is_ok_and(|h0| 1.05 * a.h[s] > links.reach * h0.0)
    });
    if !ranks.all(grown.is_none()) {
        let why = match grown {
            Some(s) => format!(
                "rank {}: particle {}'s h grew from {:.4e} to {:.4e} in one step, \
                 past the halo's reach ({}× its h; the set-up's h may be far off)",
                ranks.rank(),
                a.id[s],
                guesses.get(a.entity[s]).map_or(f64::NAN, |h| h.0),
                a.h[s],
                links.reach / 1.05
            ),
            None => "another rank's particle grew past the halo's reach (see its message)".into(),
        };
        commands.insert_resource(StepFailure(why));
        return;
    }
    let mut rows: Vec<[f64; 3]> = (0..a.len())
        .map(|s| [a.h[s], a.rho[s], a.omega[s]])
        .collect();
    share_rows(&ranks, &links, a, &mut rows);
    for &e in &links.came {
        let s = a.sorted_index(e).expect("a halo particle is in the arrays");
        [a.h[s], a.rho[s], a.omega[s]] = rows[s];
    }
}

/// The smallest step any rank proposed (its reason, where it is this rank's).
pub fn agree_on_timestep(ranks: Res<Ranks>, mut limit: ResMut<TimestepLimit>) {
    let dt = ranks.min(limit.get());
    if dt < limit.get() {
        let exact = limit.exact;
        limit.reset();
        limit.propose(dt, "a limit on another rank");
        limit.exact = exact;
    }
}

/// Removes the halo after the scatter: between steps a rank holds its own
/// particles only.
pub fn drop_halo(world: &mut World) {
    despawn_halo(world);
    world.remove_resource::<HaloLinks>();
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ranks::threads::ThreadRanks;

    /// Each of two thread-ranks holds 100 particles of keys 100r..100r+99;
    /// `heavy` multiplies rank 0's work. Returns each rank's cuts made so
    /// far and the cut's rank of key 70 after each of three steps.
    fn three_steps(heavy: [f64; 3]) -> Vec<Vec<(u64, usize)>> {
        let handles: Vec<_> = ThreadRanks::set(2)
            .into_iter()
            .map(|ranks| {
                std::thread::spawn(move || {
                    let mut world = World::new();
                    let me = ranks.rank() as u64;
                    let keys: Vec<u64> = (100 * me..100 * me + 100).collect();
                    heavy
                        .iter()
                        .map(|&f| {
                            let w = if me == 0 { f } else { 1.0 };
                            let d = cut_for_step(&mut world, &ranks, &keys, &vec![w; 100]);
                            (world.resource::<HaloStats>().cuts, d.rank_of(70))
                        })
                        .collect()
                })
            })
            .collect();
        handles.into_iter().map(|h| h.join().unwrap()).collect()
    }

    #[test]
    fn a_cut_is_kept_while_balanced_and_made_afresh_when_not() {
        // Balanced: the first step's cut (between the ranks' keys) stays.
        for rank in three_steps([1.0, 1.0, 1.02]) {
            assert_eq!(rank, vec![(1, 0), (1, 0), (1, 0)]);
        }
        // Rank 0's work tripled in the third step: a new cut (near key 67)
        // moves its last keys to rank 1, on both ranks alike.
        for rank in three_steps([1.0, 1.0, 3.0]) {
            assert_eq!(rank, vec![(1, 0), (1, 0), (2, 1)]);
        }
    }
}
