//! Hierarchical individual time steps (DESIGN §2, the seed's multi-step
//! leap-frog), switched on by `Time.IndividualTimeSteps`.
//!
//! Time runs in blocks. At the start of a block every particle is active; the
//! block's length is the largest power-of-two multiple of the shortest step
//! any particle asks for that is at most the longest (and at most 2²⁰ times the
//! shortest, and ending on the next output or TEnd), and each particle
//! takes the power-of-two fraction of it (its bin) that is at most its own
//! CFL step. Within the block time is counted in ticks of block/2^[`MAX_BIN`];
//! each step of the run loop goes to the next tick at which some particle's
//! step ends. All particles drift every step and are predicted to its end
//! (inactive ones with the rates of their last evaluation); the active ones and
//! the pairs they are in are evaluated, and kicked pair by pair
//! ([`active_set`](super::active_set)).
//!
//! A particle moves to a finer bin whenever it is active and to a coarser one
//! only where the tick is a multiple of the coarser step. The neighbour limiter
//! of Saitoh & Makino (2009) keeps a particle's step within 4× the steps of its
//! neighbours: an active particle takes at most 4× its neighbours' steps, and
//! an inactive neighbour whose step is longer than 4× an active particle's new
//! step is woken at once: it is evaluated at that particle's next step.
//! A woken particle's pairs were opened for a longer step than they get: the
//! mismatch is a first-order error of those pairs, not a loss of conservation.

use super::active_set::{ActiveSet, KickSums, StateDelta};
use super::leapfrog::{Evolved, HalfStepState};
use super::step_limits::ParticleStepLimits;
use super::timestep::{Cfl, particle_timestep};
use rayon::prelude::*;
use spmhd_engine::decomposition::step::{EvaluatedThisStep, EvaluationRate, HaloRows};
use spmhd_engine::prelude::*;
use spmhd_engine::ranks::AllRanks;

/// Levels of halving within a block (ticks per block = 2^MAX_BIN).
pub const MAX_BIN: u32 = 40;
const END: u64 = 1 << MAX_BIN;
/// Bins a block may span at its start; the rest is room for shorter steps later.
const START_SPREAD: u32 = 20;
/// The limiter's bound: a step is at most 2^LIMITER_BINS times a neighbour's.
const LIMITER_BINS: u32 = 2;

fn span(bin: u32) -> u64 {
    END >> bin
}

/// A particle's place in the block: its bin and the ticks of its last and next
/// evaluation.
#[derive(Component, Clone, Copy, Debug, Default)]
pub struct TimeBin {
    pub bin: u32,
    pub last: u64,
    pub next: u64,
    /// Its state at its last evaluation, from which (with the rates of that
    /// evaluation) it is predicted.
    pub base: HalfStepState,
}

/// The current block.
#[derive(Resource, Clone, Copy, Debug, Default)]
pub struct Block {
    dt: f64,
    tick: u64,
    /// The tick the next step goes to.
    planned: u64,
    /// False until the first block starts (and after a dt = 0 evaluation).
    started: bool,
    /// Restored from a recording and not yet stepped: the run loop's first
    /// step may differ from the planned one (another TEnd or output cadence
    /// moves the landings), and then the block starts afresh.
    resumed: bool,
}

impl Block {
    fn tau(&self) -> f64 {
        self.dt / END as f64
    }

    /// Whether a fluid particle whose step ends at tick `next` is active in
    /// this step (all are before the first block).
    fn due(&self, next: u64) -> bool {
        !self.started || next == self.tick
    }
}

/// Per-particle bins in sorted order, during a step.
#[derive(Resource, Default)]
struct SortedBins {
    bin: Vec<u32>,
    last: Vec<u64>,
    next: Vec<u64>,
}

pub(super) fn add_systems(app: &mut App) {
    record_particle_state(app);
    app.init_resource::<Block>()
        .init_resource::<ActiveSet>()
        .init_resource::<KickSums>()
        .init_resource::<SortedBins>()
        .init_resource::<ParticleStepLimits>()
        .insert_resource(EvaluatedThisStep(evaluated_this_step))
        .insert_resource(EvaluationRate(evaluation_rate))
        .add_systems(Measure, keep_block.in_set(MeasureSet::Extra))
        .add_systems(
            Setup,
            restore_block
                .in_set(SetupSet::Prepare)
                .run_if(resource_exists::<RestoreFrom>),
        )
        .add_systems(Step, begin_step.in_set(StepSet::OpeningKick))
        .add_systems(Step, drift_and_predict.in_set(StepSet::Drift))
        .add_systems(Step, mark_active.in_set(GatherSet::Select))
        .add_systems(Step, assign_steps.in_set(TimestepSet::Assign))
        .add_systems(Step, apply_kicks.in_set(ClosingKickSet::Kick));
}

/// Every particle's bin, its last and next tick, its state at its last
/// evaluation and its half-step state are recorded and restored by the store
/// (and the block by [`keep_block`]), so a run resumed from any snapshot, even
/// one taken inside a block (an interrupt), continues bitwise.
fn record_particle_state(app: &mut App) {
    use Persistence::Restored;
    // A halo row arrives drifted and predicted by its owner, and only the
    // owner kicks it: it reads its bin and ticks, not the base and
    // half-step state.
    let owned = Restored.owner_only();
    app.add_particle_field::<TimeBin, u64>(
        "steps.bin",
        Restored,
        |t| t.bin as u64,
        |t, v| t.bin = v as u32,
    )
    .add_particle_field::<TimeBin, u64>("steps.last", Restored, |t| t.last, |t, v| t.last = v)
    .add_particle_field::<TimeBin, u64>("steps.next", Restored, |t| t.next, |t, v| t.next = v)
    .add_particle_field::<TimeBin, DVec3>(
        "steps.base_vel",
        owned,
        |t| t.base.v,
        |t, v| t.base.v = v,
    )
    .add_particle_field::<TimeBin, f64>("steps.base_u", owned, |t| t.base.u, |t, v| t.base.u = v)
    .add_particle_field::<TimeBin, DVec3>("steps.base_B", owned, |t| t.base.b, |t, v| t.base.b = v)
    .add_particle_field::<TimeBin, f64>(
        "steps.base_psi",
        owned,
        |t| t.base.psi,
        |t, v| t.base.psi = v,
    )
    .add_particle_field::<HalfStepState, DVec3>("steps.half_vel", owned, |s| s.v, |s, v| s.v = v)
    .add_particle_field::<HalfStepState, f64>("steps.half_u", owned, |s| s.u, |s, v| s.u = v)
    .add_particle_field::<HalfStepState, DVec3>("steps.half_B", owned, |s| s.b, |s, v| s.b = v)
    .add_particle_field::<HalfStepState, f64>(
        "steps.half_psi",
        owned,
        |s| s.psi,
        |s, v| s.psi = v,
    );
}

const BLOCK_KEYS: [&str; 4] = [
    "steps.block_dt",
    "steps.block_tick",
    "steps.block_planned",
    "steps.block_started",
];

/// Keeps the block in the restart values (ticks are below 2^53: exact as f64).
fn keep_block(block: Res<Block>, mut keep: ResMut<RestartValues>) {
    let values = [
        block.dt,
        block.tick as f64,
        block.planned as f64,
        block.started as u8 as f64,
    ];
    for (k, v) in BLOCK_KEYS.iter().zip(values) {
        keep.0.insert(k.to_string(), v);
    }
}

/// The recorded block (a recording without it resumes with a global step).
fn restore_block(from: Res<RestoreFrom>, mut block: ResMut<Block>) {
    if let [Some(dt), Some(tick), Some(planned), Some(started)] = BLOCK_KEYS.map(|k| from.value(k))
    {
        *block = Block {
            dt,
            tick: tick as u64,
            planned: planned as u64,
            started: started != 0.0,
            resumed: true,
        };
    }
}

fn plus(s: &HalfStepState, d: StateDelta, f: f64) -> HalfStepState {
    HalfStepState {
        v: s.v + f * d.v,
        u: s.u + f * d.u,
        b: s.b + f * d.b,
        psi: s.psi + f * d.psi,
    }
}

/// Advances the block's tick to the planned one. A dt = 0 step (the first
/// evaluation, relaxation) restarts the blocks; the first step after a resume
/// is one global kick–drift–kick step of the recorded length.
fn begin_step(
    mut q: Query<(&mut HalfStepState, &mut TimeBin, Evolved), Without<Frozen>>,
    clock: Res<SimClock>,
    landings: Option<Res<LandingTimes>>,
    mut block: ResMut<Block>,
) {
    if clock.dt == 0.0 {
        block.started = false;
        for (mut s, _, e) in &mut q {
            *s = e.now();
        }
        return;
    }
    if std::mem::take(&mut block.resumed) {
        let planned_dt = (block.planned - block.tick) as f64 * block.tau();
        // The resumed run may land elsewhere (another TEnd or output
        // cadence): a block that ends past its next landing starts afresh.
        let block_end = clock.t + (END - block.tick) as f64 * block.tau();
        let lands_inside = landings
            .as_ref()
            .and_then(|l| l.after(clock.t))
            .is_some_and(|l| l < block_end - 1e-9 * block.dt);
        if (clock.dt - planned_dt).abs() > 1e-9 * planned_dt || lands_inside {
            block.started = false;
        }
    }
    if !block.started {
        *block = Block {
            dt: clock.dt,
            tick: 0,
            planned: END,
            started: true,
            resumed: false,
        };
        let h = 0.5 * clock.dt;
        for (mut s, mut tb, e) in &mut q {
            let now = e.now();
            *s = e.kicked(&now, h);
            *tb = TimeBin {
                bin: 0,
                last: 0,
                next: END,
                base: now,
            };
        }
    }
    let planned_dt = (block.planned - block.tick) as f64 * block.tau();
    assert!(
        (clock.dt - planned_dt).abs() <= 1e-9 * planned_dt,
        "individual time steps: the run loop took dt = {:e}, the step planned was {planned_dt:e}",
        clock.dt
    );
    block.tick = block.planned;
}

/// Drifts every particle with its kicked velocity and predicts its state at
/// the end of the step from its state and rates at its last evaluation (the
/// kicks of its faster pairs since are not in the prediction: its rates hold
/// those pairs' terms already).
fn drift_and_predict(
    mut q: Query<(&HalfStepState, &TimeBin, &mut Position, Evolved), Without<Frozen>>,
    clock: Res<SimClock>,
    block: Res<Block>,
    domain: Res<Domain>,
) {
    if clock.dt == 0.0 {
        return;
    }
    let (tau, tick, dt) = (block.tau(), block.tick, clock.dt);
    let domain = &*domain;
    // Every sub-step moves all N particles: over each table's columns, in parallel.
    let tables = q
        .contiguous_iter_mut()
        .expect("the particle components are stored in tables");
    for (hs, tb, mut x, mut e) in tables {
        let (x, v, u, b, psi) = (&mut *x, &mut *e.v, &mut *e.u, &mut *e.b, &mut *e.psi);
        let (a, du, db, dpsi) = (e.a, e.du, e.db, e.dpsi);
        x.par_chunks_mut(DRIFT_CHUNK)
            .zip(v.par_chunks_mut(DRIFT_CHUNK))
            .zip(u.par_chunks_mut(DRIFT_CHUNK))
            .zip(b.par_chunks_mut(DRIFT_CHUNK))
            .zip(psi.par_chunks_mut(DRIFT_CHUNK))
            .enumerate()
            .for_each(|(c, ((((x, v), u), b), psi))| {
                for k in 0..x.len() {
                    let g = c * DRIFT_CHUNK + k;
                    x[k].0 = domain.displace(x[k].0, dt * hs[g].v);
                    // Its state at its last evaluation, kicked by its rates since.
                    let elapsed = (tick - tb[g].last) as f64 * tau;
                    let rates = StateDelta {
                        v: a[g].0,
                        u: du[g].0,
                        b: db[g].0,
                        psi: dpsi[g].0,
                    };
                    let p = plus(&tb[g].base, rates, elapsed);
                    (v[k].0, u[k].0, b[k].0, psi[k].0) = (p.v, p.u, p.b, p.psi);
                }
            });
    }
}

/// Particles per parallel work item of the drift.
const DRIFT_CHUNK: usize = 4096;

/// Whether the step (its tick already advanced) evaluates particle `e`: as
/// [`mark_active`] will mark it, boundary particles included (their density
/// is solved every step). The halo exchange asks this before the gather.
fn evaluated_this_step(world: &World, e: Entity) -> bool {
    let block = world.resource::<Block>();
    world.get::<Frozen>(e).is_some() || world.get::<TimeBin>(e).is_none_or(|tb| block.due(tb.next))
}

/// How often particle `e` is evaluated: 2^bin (every particle alike
/// before the first block).
fn evaluation_rate(world: &World, e: Entity) -> f64 {
    let started = world.resource::<Block>().started;
    match world.get::<TimeBin>(e) {
        Some(tb) if started => (tb.bin as f64).exp2(),
        _ => 1.0,
    }
}

/// Which sorted particles are active, and the time since their last evaluation.
fn mark_active(
    mut sorted: Sorted<&TimeBin>,
    block: Res<Block>,
    mut set: ResMut<ActiveSet>,
    mut bins: ResMut<SortedBins>,
) {
    let n = sorted.arrays().len();
    let tau = block.tau();
    let set = &mut *set;
    let bins = &mut *bins;
    for v in [&mut bins.last, &mut bins.next] {
        v.clear();
        v.resize(n, 0);
    }
    bins.bin.clear();
    bins.bin.resize(n, 0);
    sorted.for_each_mut(|_, s, tb| {
        (bins.bin[s], bins.last[s], bins.next[s]) = (tb.bin, tb.last, tb.next);
    });
    set.active.clear();
    set.since.clear();
    set.rows.clear();
    let arr = sorted.arrays_mut();
    for s in 0..n {
        let frozen = arr.frozen[s];
        let active = !frozen && block.due(bins.next[s]);
        set.active.push(active);
        set.since.push(if frozen {
            f64::INFINITY
        } else if block.started {
            (block.tick - bins.last[s]) as f64 * tau
        } else {
            0.0
        });
        if active {
            set.rows.push(s as u32);
        }
        arr.rated[s] = active;
    }
    set.until.clear();
    set.until.resize(n, f64::INFINITY);
}

/// The smallest bin whose step (block/2^bin) is at most `dt`.
fn bin_for(dt: f64, block_dt: f64) -> u32 {
    let mut bin = 0;
    while bin < MAX_BIN && block_dt / (1u64 << bin) as f64 > dt {
        bin += 1;
    }
    bin
}

/// New steps for the active particles (and wake-ups), the next step of the
/// run loop, and the time to every particle's next evaluation. Plugins'
/// [`ParticleStepLimits`] are proposed before it, in `TimestepSet::Propose`.
///
/// On several ranks each rank assigns the steps of its own particles (a halo
/// particle's rates are its owner's to know) and the halo rows get their
/// owners' bins: after the raw bins, after each sweep of the limiter and
/// after the wake-ups, so each rank sees what one process would.
#[allow(clippy::too_many_arguments)]
fn assign_steps(
    arr: Res<ParticleArrays>,
    cfl: Res<Cfl>,
    clock: Res<SimClock>,
    landings: Option<Res<LandingTimes>>,
    ranks: AllRanks,
    halo: HaloRows,
    mut block: ResMut<Block>,
    mut set: ResMut<ActiveSet>,
    mut bins: ResMut<SortedBins>,
    mut limit: ResMut<TimestepLimit>,
    mut limits: ResMut<ParticleStepLimits>,
    mut sums: ResMut<KickSums>,
) {
    let n = arr.len();
    let set = &mut *set;
    let bins = &mut *bins;
    let limits_now = &*limits;
    let own = |i: usize| !arr.halo[i];
    // The active own particles (all fluid ones at a block's end), with their wanted steps.
    let active: Vec<usize> = set
        .rows
        .iter()
        .map(|&i| i as usize)
        .filter(|&i| own(i))
        .collect();
    let wanted: Vec<f64> = active
        .par_iter()
        .with_min_len(256)
        .map(|&i| particle_timestep(&arr, i, cfl.0).min(limits_now.get(i)))
        .collect();
    limits.clear();
    let n_fluid = (0..n).filter(|&i| !arr.frozen[i] && own(i)).count();
    let sync = ranks.all(active.len() == n_fluid);
    if sync {
        // A new block from now on.
        let t_now = clock.t + clock.dt;
        let longest = ranks.max(wanted.iter().copied().fold(0.0, f64::max));
        let shortest = ranks.min(wanted.iter().copied().fold(f64::INFINITY, f64::min));
        // The largest power-of-two multiple of the shortest step up to the
        // longest: the shortest takes its own step exactly (with nearly equal
        // steps the block is the global step).
        let mut levels = 0;
        while levels < START_SPREAD && shortest * (2u64 << levels) as f64 <= longest {
            levels += 1;
        }
        let mut dt = shortest * (1u64 << levels) as f64;
        if let Some(l) = landings.as_ref().and_then(|l| l.after(t_now)) {
            dt = dt.min(l - t_now);
        }
        *block = Block {
            dt,
            tick: 0,
            planned: 0,
            started: true,
            resumed: false,
        };
    }
    let tick = block.tick;
    // Raw new bins of the active particles: finer at once, coarser only where aligned.
    let mut raw: Vec<f64> = bins.bin.iter().map(|&b| b as f64).collect();
    for (&i, &wanted) in active.iter().zip(&wanted) {
        let want = bin_for(wanted, block.dt);
        raw[i] = if sync || want >= bins.bin[i] {
            want
        } else {
            let mut b = bins.bin[i];
            while b > want && tick.is_multiple_of(span(b - 1)) {
                b -= 1;
            }
            b
        } as f64;
    }
    halo.share(&arr, &mut raw);
    // Limiter (Saitoh & Makino 2009): at most 4× the neighbours' steps, repeated
    // until it holds among the active particles too (a finer step can spread).
    // Each sweep only raises bins, from the last sweep's: the sweeps end at the
    // least bins that satisfy it, whatever the order (so they run in parallel,
    // and on several ranks).
    loop {
        let swept: Vec<u32> = active
            .par_iter()
            .with_min_len(64)
            .map(|&i| {
                let mut b = raw[i] as u32;
                for k in arr.pairs.range(i) {
                    let j = arr.pairs.neighbours[k] as usize;
                    if !arr.frozen[j] {
                        b = b.max((raw[j] as u32).saturating_sub(LIMITER_BINS));
                    }
                }
                // A step starts on a multiple of its length (a woken particle's
                // may not), so that every step ends within the block.
                let mut b = b.min(MAX_BIN);
                while !tick.is_multiple_of(span(b)) {
                    b += 1;
                }
                b
            })
            .collect();
        let mut changed = false;
        for (&i, &b) in active.iter().zip(&swept) {
            changed |= b as f64 != raw[i];
            raw[i] = b as f64;
        }
        if ranks.all(!changed) {
            break;
        }
        halo.share(&arr, &mut raw);
    }
    // Every active particle's new step, the halo's from their owners' bins.
    for i in (0..n).filter(|&i| set.active[i]) {
        bins.bin[i] = raw[i] as u32;
        bins.last[i] = tick;
        bins.next[i] = tick + span(raw[i] as u32);
    }
    // Wake inactive neighbours whose step is more than 4× an active particle's
    // new one: they are evaluated at that particle's next step. Every active
    // partner of an inactive particle is in its list (rated ones are).
    let bins_now = &*bins;
    let woken: Vec<(usize, u32, u64)> = (0..n)
        .into_par_iter()
        .with_min_len(1024)
        .filter_map(|j| {
            if arr.frozen[j] || set.active[j] || !own(j) {
                return None;
            }
            let mut w = (0u32, END);
            for k in arr.pairs.range(j) {
                let i = arr.pairs.neighbours[k] as usize;
                if set.active[i] && bins_now.bin[i] > bins_now.bin[j] + LIMITER_BINS {
                    w = (
                        w.0.max(bins_now.bin[i] - LIMITER_BINS),
                        w.1.min(bins_now.next[i]),
                    );
                }
            }
            (w.0 > bins_now.bin[j]).then_some((j, w.0, w.1))
        })
        .collect();
    for (j, bin, next) in woken {
        bins.bin[j] = bin;
        bins.next[j] = bins.next[j].min(next);
    }
    share_woken(&halo, &arr, bins);
    let tau = block.tau();
    let mut planned = END;
    for i in (0..n).filter(|&i| !arr.frozen[i]) {
        set.until[i] = (bins.next[i] - tick) as f64 * tau;
        planned = planned.min(bins.next[i]);
    }
    // Ticks are below 2^53: exact as f64.
    block.planned = ranks.min(planned as f64) as u64;
    let set_now = &*set;
    let short: Vec<bool> = (0..n)
        .into_par_iter()
        .with_min_len(1024)
        .map(|i| set_now.active[i] && own(i) && set_now.any_shortfall(&arr.pairs, i))
        .collect();
    set.short = short;
    sums.reset(&arr);
    limit.propose_exact((block.planned - tick) as f64 * tau, "individual time steps");
}

/// The halo rows' bins after their owners' wake-ups.
fn share_woken(halo: &HaloRows, arr: &ParticleArrays, bins: &mut SortedBins) {
    let mut rows: Vec<[f64; 2]> = (0..arr.len())
        .map(|i| [bins.bin[i] as f64, bins.next[i] as f64])
        .collect();
    halo.share(arr, &mut rows);
    for i in (0..arr.len()).filter(|&i| arr.halo[i]) {
        bins.bin[i] = rows[i][0] as u32;
        bins.next[i] = rows[i][1] as u64;
    }
}

/// Applies the kicks the rate plugins summed: the active particles get their
/// state at the end of the step (closing half) and every touched particle its
/// kicked state for the next drift (both halves).
fn apply_kicks(
    set: Res<ActiveSet>,
    sums: Res<KickSums>,
    bins: Res<SortedBins>,
    mut sorted: Sorted<(&mut HalfStepState, &mut TimeBin, Evolved), Without<Frozen>>,
) {
    // Only the near particles' bins can have changed (the active ones and
    // the neighbours they woke).
    sorted.for_each_mut_where(KickSums::kicked, |_, s, (mut hs, mut tb, mut e)| {
        let before = *hs;
        let k = sums.slot[s] as usize;
        let mut both = sums.close[k];
        both += sums.open[k];
        *hs = plus(&before, both, 1.0);
        if set.active[s] {
            tb.base = plus(&before, sums.close[k], 1.0);
            e.set(&tb.base);
        }
        tb.bin = bins.bin[s];
        tb.last = bins.last[s];
        tb.next = bins.next[s];
    });
}
