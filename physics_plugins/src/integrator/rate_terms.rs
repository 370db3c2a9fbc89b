//! The rate contract: a physics plugin says what its term adds to a particle's
//! evolved variables, and the integrator applies it, so no plugin knows which
//! integrator runs.
//!
//! A [`RateTerm`] gives, for particle i, the sum over its pairs of each pair's
//! term times a pair weight plus its own term times an own weight, once for
//! each of `W` weightings ([`Weights`]). The integrator asks for:
//!
//! * the rates (W = 1, every weight 1), for every particle this evaluation
//!   rates, added to the arrays' dv/dt, du/dt, dB/dt, dψ/dt: a global step
//!   kicks with them, individual steps predict with them;
//! * with individual time steps, the two kick halves (W = 2) of every particle
//!   the evaluation touches, with the pair weights ½(Δ⁻ + Δ⁺) of
//!   [`ActiveSet`] (and a particle's own ½ steps for its own term). An active
//!   particle's halves are its rates times its own ½Δ⁻ and ½Δ⁺ plus a second
//!   sum over only the pairs whose weights are smaller than its own
//!   ([`Shortfalls`]): the halves are linear in the weights, and most pairs
//!   share the active particle's steps. A term that says what each pair adds
//!   to its sums ([`RateTerm::PART_LEN`]) has those parts kept from its rates
//!   pass, and that second sum reads them instead of evaluating the pairs
//!   again ([`RateTerm::from_parts`]). The rates of [`TermKind::Cleaning`]
//!   depend on the steps (its c_h follows them), so with individual steps
//!   that kind is evaluated after the new steps are assigned: its rates and
//!   its kicks then see the same steps.
//!
//! It also books the energy the term removes from the gas ([`Booking`]: an
//! `Energy.dat` column that counts in E_tot, integrated as the kicks integrate
//! the rates, kept across `--resume`) and takes the term's time-step limit.
//!
//! ```
//! use spmhd_engine::prelude::*;
//! use spmhd_physics::integrator::{AddRateTerm, RateTerm, StateDelta, TermKind, Weights};
//!
//! /// A uniform heating rate.
//! #[derive(Resource)]
//! struct Heating(f64);
//!
//! impl RateTerm for Heating {
//!     type Param = Res<'static, Heating>;
//!     type Aside = ();
//!     fn rates<const W: usize>(
//!         heating: &Res<Heating>,
//!         _a: &ParticleArrays,
//!         _i: usize,
//!         w: &impl Weights<W>,
//!     ) -> ([StateDelta; W], ()) {
//!         (w.own().map(|w| StateDelta::du(w * heating.0)), ())
//!     }
//! }
//!
//! struct HeatingPlugin;
//!
//! impl Plugin for HeatingPlugin {
//!     fn build(&self, app: &mut App) {
//!         app.insert_resource(Heating(0.1))
//!             .add_rate_term::<Heating>(TermKind::Sources);
//!     }
//! }
//! # let mut schema = ParamSchema::new();
//! # spmhd_engine::params::declare_core_params(&mut schema);
//! # spmhd_physics::declare_params(&mut schema);
//! # let mut sim = Simulation::new("example", schema.defaults());
//! # sim.add_plugins((spmhd_physics::integrator::LeapfrogPlugin, HeatingPlugin));
//! ```

use super::active_set::{ActiveSet, KickSums, StateDelta};
use super::step_limits::ParticleStepLimits;
use bevy_ecs::system::{ReadOnlySystemParam, StaticSystemParam, SystemParamItem};
use rayon::prelude::*;
use spmhd_engine::exact_sum::ExactSum;
use spmhd_engine::prelude::*;
use spmhd_engine::ranks::AllRanks;
use std::marker::PhantomData;

/// The weights of one evaluation: [`Rates`] (all 1) or an individual-step
/// particle's kick halves ([`HalfSteps`]).
pub trait Weights<const W: usize>: Sync {
    /// The weights of pair (i, j), i the particle evaluated.
    fn pair(&self, j: usize) -> [f64; W];
    /// The weights of particle i's own term.
    fn own(&self) -> [f64; W];
}

/// Rates: every weight 1.
pub struct Rates;

impl Weights<1> for Rates {
    #[inline(always)]
    fn pair(&self, _j: usize) -> [f64; 1] {
        [1.0]
    }
    #[inline(always)]
    fn own(&self) -> [f64; 1] {
        [1.0]
    }
}

/// Particle i's closing and opening kick halves with individual time steps.
pub struct HalfSteps<'a> {
    pub set: &'a ActiveSet,
    pub i: usize,
}

impl Weights<2> for HalfSteps<'_> {
    #[inline(always)]
    fn pair(&self, j: usize) -> [f64; 2] {
        self.set.pair_weights(self.i, j)
    }
    #[inline(always)]
    fn own(&self) -> [f64; 2] {
        self.set.own_weights(self.i)
    }
}

/// How much each pair's kick halves fall short of an active particle's own
/// ½Δ⁻ and ½Δ⁺ ([`ActiveSet::pair_shortfall`]); its own term none.
pub struct Shortfalls<'a> {
    pub set: &'a ActiveSet,
    pub i: usize,
}

impl Weights<2> for Shortfalls<'_> {
    #[inline(always)]
    fn pair(&self, j: usize) -> [f64; 2] {
        self.set.pair_shortfall(self.i, j)
    }
    #[inline(always)]
    fn own(&self) -> [f64; 2] {
        [0.0; 2]
    }
}

/// Where a term's rates join the sums, in this order (it fixes every
/// summation order): the hydrodynamic force, divergence cleaning, sources.
/// With individual time steps the cleaning terms are evaluated after the
/// steps are assigned, in [`KickSet::Cleaning`] (their rates may read the new
/// steps with [`ParticleSteps`](super::ParticleSteps)); the others before,
/// in their [`StepSet`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum TermKind {
    Hydro,
    Cleaning,
    Sources,
}

impl TermKind {
    const ALL: [TermKind; 3] = [TermKind::Hydro, TermKind::Cleaning, TermKind::Sources];

    fn step_set(self) -> StepSet {
        match self {
            TermKind::Hydro => StepSet::Force,
            TermKind::Cleaning => StepSet::Cleaning,
            TermKind::Sources => StepSet::Sources,
        }
    }

    /// Whether, with individual steps, the kind is evaluated after the steps
    /// are assigned.
    fn follows_steps(self) -> bool {
        self == TermKind::Cleaning
    }

    fn kick_set(self) -> KickSet {
        match self {
            TermKind::Hydro => KickSet::Hydro,
            TermKind::Cleaning => KickSet::Cleaning,
            TermKind::Sources => KickSet::Sources,
        }
    }

    fn measure_set(self) -> MeasureSet {
        match self {
            TermKind::Cleaning => MeasureSet::Cleaning,
            _ => MeasureSet::Extra,
        }
    }
}

/// Sets of a term kind: a plugin puts what its rates need (pair fluxes, a
/// speed) in `Prepare`; the integrator evaluates in `Evaluate` and, with
/// individual time steps, sums the kicks in `Kick` (in the kind's
/// [`KickSet`], after the steps are assigned).
#[derive(SystemSet, Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum TermSet {
    Prepare(TermKind),
    Evaluate(TermKind),
    Kick(TermKind),
}

/// The energy a term removes from the gas, as an `Energy.dat` column that
/// counts in E_tot; `key` prefixes its restart values and its particle column.
#[derive(Clone, Copy, Debug)]
pub struct Booking {
    pub column: &'static str,
    pub key: &'static str,
}

impl Booking {
    pub const fn new(column: &'static str, key: &'static str) -> Self {
        Booking { column, key }
    }
}

/// A physics term (see the [module documentation](self)).
pub trait RateTerm: Send + Sync + 'static {
    /// What the rates read besides the arrays (resources; never the arrays).
    type Param: ReadOnlySystemParam;
    /// A by-product of the rate evaluation kept in the arrays (∇·B, v_sig), or `()`.
    type Aside: Copy + Send + Default;
    /// Its energy booking, if it removes energy from the gas.
    const BOOKED: Option<Booking> = None;
    /// Whether boundary particles are evaluated too (for their by-products;
    /// they are never kicked).
    const EVALUATES_BOUNDARY: bool = false;
    /// Why a step is limited by [`step_limit`](Self::step_limit).
    const LIMIT_REASON: &'static str = "a rate term's step condition";
    /// Particle i's change for each of the `W` weightings, and its by-product.
    fn rates<const W: usize>(
        p: &SystemParamItem<Self::Param>,
        a: &ParticleArrays,
        i: usize,
        w: &impl Weights<W>,
    ) -> ([StateDelta; W], Self::Aside);

    /// Doubles per entry of a particle's pair list that
    /// [`rates_keeping`](Self::rates_keeping) keeps (0: it keeps none). With
    /// individual steps the integrator keeps them for the active particles,
    /// so that a kick's second sum over the pairs whose weights fall short
    /// ([`Shortfalls`]) reads them instead of evaluating those pairs again.
    const PART_LEN: usize = 0;

    /// The rates (every weight 1) of particle i, as [`rates`](Self::rates)
    /// gives them, with what each pair adds to its sums, unweighted, in
    /// `parts`: `PART_LEN` doubles per entry of its pair list, in order.
    fn rates_keeping(
        p: &SystemParamItem<Self::Param>,
        a: &ParticleArrays,
        i: usize,
        _parts: &mut [f64],
    ) -> (StateDelta, Self::Aside) {
        let ([d], aside) = Self::rates(p, a, i, &Rates);
        (d, aside)
    }

    /// Particle i's change for the weights `w` from the `parts` that
    /// [`rates_keeping`](Self::rates_keeping) kept this evaluation: the same,
    /// to the bit, as [`rates`](Self::rates) with those weights.
    fn from_parts<const W: usize>(
        p: &SystemParamItem<Self::Param>,
        a: &ParticleArrays,
        i: usize,
        _parts: &[f64],
        w: &impl Weights<W>,
    ) -> [StateDelta; W] {
        Self::rates(p, a, i, w).0
    }

    /// Keeps a by-product of the rates in the arrays.
    fn keep_aside(_a: &mut ParticleArrays, _i: usize, _aside: Self::Aside) {}

    /// The energy the change `d` of particle i removes from the gas (with a
    /// [`Booking`]): by default −m (v·dv + du + B·dB/ρ), minus the change of its
    /// kinetic, thermal and magnetic energy.
    fn booked(
        _p: &SystemParamItem<Self::Param>,
        a: &ParticleArrays,
        i: usize,
        d: &StateDelta,
    ) -> f64 {
        -a.mass[i] * (a.vel[i].dot(d.v) + d.u + a.b[i].dot(d.b) / a.rho[i])
    }

    /// The longest step particle i may take for this term (∞: no limit).
    fn step_limit(_p: &SystemParamItem<Self::Param>, _a: &ParticleArrays, _i: usize) -> f64 {
        f64::INFINITY
    }
}

/// `App::add_rate_term`.
pub trait AddRateTerm {
    /// Has the integrator apply term `T` (after [`LeapfrogPlugin`](super::LeapfrogPlugin)).
    fn add_rate_term<T: RateTerm>(&mut self, kind: TermKind) -> &mut Self
    where
        for<'w, 's> SystemParamItem<'w, 's, T::Param>: Sync;
}

impl AddRateTerm for App {
    fn add_rate_term<T: RateTerm>(&mut self, kind: TermKind) -> &mut Self
    where
        for<'w, 's> SystemParamItem<'w, 's, T::Param>: Sync,
    {
        let individual = self
            .world()
            .resource::<Params>()
            .bool("Time", "IndividualTimeSteps");
        configure_term_sets(self, individual);
        self.add_systems(Step, evaluate::<T>.in_set(TermSet::Evaluate(kind)));
        if individual {
            if T::PART_LEN > 0 {
                self.init_resource::<KeptParts<T>>();
            }
            self.init_resource::<KeptRates<T>>()
                .add_systems(Step, kick::<T>.in_set(TermSet::Kick(kind)))
                .add_systems(Step, limit_particles::<T>.in_set(TimestepSet::Propose));
        } else {
            self.add_systems(Step, limit_global::<T>.in_set(TimestepSet::Propose));
        }
        if let Some(b) = T::BOOKED {
            self.init_resource::<Ledger<T>>()
                .add_systems(Measure, report::<T>.in_set(kind.measure_set()))
                .add_systems(
                    Setup,
                    restore_ledger::<T>
                        .in_set(SetupSet::Prepare)
                        .run_if(resource_exists::<RestoreFrom>),
                );
            if individual {
                let name: &'static str = Box::leak(format!("{}.opened", b.key).into_boxed_str());
                // Booked by the owner's kicks only.
                self.add_particle_field::<Opened<T>, f64>(
                    name,
                    Persistence::Restored.owner_only(),
                    |o| o.0,
                    |o, v| o.0 = v,
                );
            }
        }
        self
    }
}

/// Orders each kind's `Prepare`, `Evaluate` and `Kick`, once.
fn configure_term_sets(app: &mut App, individual: bool) {
    #[derive(Resource)]
    struct Configured;
    if app.world().contains_resource::<Configured>() {
        return;
    }
    app.insert_resource(Configured);
    for k in TermKind::ALL {
        if individual && k.follows_steps() {
            app.configure_sets(
                Step,
                (TermSet::Prepare(k), TermSet::Evaluate(k), TermSet::Kick(k))
                    .chain()
                    .in_set(k.kick_set()),
            );
            continue;
        }
        app.configure_sets(
            Step,
            (TermSet::Prepare(k), TermSet::Evaluate(k))
                .chain()
                .in_set(k.step_set()),
        )
        .configure_sets(Step, TermSet::Kick(k).in_set(k.kick_set()));
    }
}

/// The energy a term has removed so far, and its removal rate at the last
/// evaluation (a global step integrates it with the trapezoidal rule, as the
/// kicks integrate the rates).
#[derive(Resource)]
struct Ledger<T> {
    removed: f64,
    rate: f64,
    term: PhantomData<fn() -> T>,
}

impl<T> Default for Ledger<T> {
    fn default() -> Self {
        Ledger {
            removed: 0.0,
            rate: 0.0,
            term: PhantomData,
        }
    }
}

/// With individual time steps: the energy of a particle's kicks already
/// booked but not yet in its state (its opening halves, and all halves of
/// pairs kicked while it was inactive), recorded and restored by the store.
#[derive(Component)]
struct Opened<T: Send + Sync + 'static>(f64, PhantomData<fn() -> T>);

impl<T: Send + Sync + 'static> Default for Opened<T> {
    fn default() -> Self {
        Opened(0.0, PhantomData)
    }
}

/// With individual time steps: this evaluation's rates of the term for each
/// rated particle (sorted order), from which its kicks are taken.
#[derive(Resource)]
struct KeptRates<T>(Vec<StateDelta>, PhantomData<fn() -> T>);

impl<T> Default for KeptRates<T> {
    fn default() -> Self {
        KeptRates(Vec::new(), PhantomData)
    }
}

/// Whether this rank evaluates the term's rates of particle i (never of a
/// halo row: its owner does, and its kicks are its owner's).
fn evaluated<T: RateTerm>(a: &ParticleArrays, i: usize) -> bool {
    a.rated[i] && !a.halo[i] && (T::EVALUATES_BOUNDARY || !a.frozen[i])
}

/// Where [`RateTerm::rates_keeping`] puts the part of pair-list entry `kk` of
/// a particle whose list starts at entry `start`: `len` doubles each.
pub fn part_of(parts: &mut [f64], start: usize, kk: usize, len: usize) -> &mut [f64] {
    &mut parts[(kk - start) * len..(kk - start + 1) * len]
}

/// Particle i's kept `parts` (`len` doubles per entry of its pair list) of the
/// entries whose weights `w` are not all zero, with those weights, in list
/// order: what a [`RateTerm::from_parts`] sums.
pub fn weighted_parts<'p, const W: usize>(
    a: &'p ParticleArrays,
    i: usize,
    parts: &'p [f64],
    len: usize,
    w: &'p impl Weights<W>,
) -> impl Iterator<Item = ([f64; W], &'p [f64])> + 'p {
    a.pairs
        .range(i)
        .zip(parts.chunks_exact(len))
        .map(move |(kk, part)| (w.pair(a.pairs.neighbours[kk] as usize), part))
        .filter(|(w, _)| *w != [0.0; W])
}

/// With individual time steps: the pair parts ([`RateTerm::PART_LEN`]) of
/// this evaluation's active particles, if the term keeps any.
#[derive(Resource)]
struct KeptParts<T> {
    /// Where sorted particle s's parts start in `values` (usize::MAX: not
    /// kept); read only for this evaluation's active particles.
    at: Vec<usize>,
    values: Vec<f64>,
    term: PhantomData<fn() -> T>,
}

impl<T> Default for KeptParts<T> {
    fn default() -> Self {
        KeptParts {
            at: Vec::new(),
            values: Vec::new(),
            term: PhantomData,
        }
    }
}

/// At most this many doubles of parts are kept (1 GiB); beyond, the kicks
/// evaluate the pairs again (the same bits, more time).
const KEPT_PARTS_BUDGET: usize = 1 << 27;

impl<T: RateTerm> KeptParts<T> {
    /// Lays out the parts of `rows`' active particles, and gives each row
    /// its slice (empty: not kept).
    fn lay_out(&mut self, a: &ParticleArrays, set: &ActiveSet, rows: &[u32]) -> Vec<&mut [f64]> {
        let mut lens: Vec<usize> = rows
            .iter()
            .map(|&i| {
                let i = i as usize;
                let kept = set.active[i] && !a.frozen[i];
                if kept {
                    a.pairs.range(i).len() * T::PART_LEN
                } else {
                    0
                }
            })
            .collect();
        if lens.iter().sum::<usize>() > KEPT_PARTS_BUDGET {
            lens.fill(0);
        }
        self.at.resize(a.len(), usize::MAX);
        let mut total = 0;
        for (&i, &len) in rows.iter().zip(&lens) {
            self.at[i as usize] = if len > 0 { total } else { usize::MAX };
            total += len;
        }
        // Only grows: every kept slot is written before it is read.
        if self.values.len() < total {
            self.values.resize(total, 0.0);
        }
        let mut rest = &mut self.values[..total];
        lens.iter()
            .map(|&len| {
                let (mine, tail) = std::mem::take(&mut rest).split_at_mut(len);
                rest = tail;
                mine
            })
            .collect()
    }

    /// Active particle i's kept parts, if kept.
    fn of(&self, a: &ParticleArrays, i: usize) -> Option<&[f64]> {
        let at = *self.at.get(i).filter(|&&at| at != usize::MAX)?;
        Some(&self.values[at..at + a.pairs.range(i).len() * T::PART_LEN])
    }
}

/// The term's rates of every rated particle, added to the arrays.
#[allow(clippy::too_many_arguments)]
fn evaluate<T: RateTerm>(
    mut arr: ResMut<ParticleArrays>,
    p: StaticSystemParam<T::Param>,
    individual: Option<Res<ActiveSet>>,
    kept: Option<ResMut<KeptRates<T>>>,
    parts: Option<ResMut<KeptParts<T>>>,
    clock: Res<SimClock>,
    ledger: Option<ResMut<Ledger<T>>>,
    ranks: AllRanks,
) where
    for<'w, 's> SystemParamItem<'w, 's, T::Param>: Sync,
{
    let p = &*p;
    let a = &*arr;
    let mut kept = kept;
    // Only the rated particles' entries are read (by the kicks).
    if let Some(k) = kept.as_mut() {
        k.0.resize(a.len(), StateDelta::default());
    }
    let rows: Vec<u32> = (0..a.len() as u32)
        .filter(|&i| evaluated::<T>(a, i as usize))
        .collect();
    let rates = |i: u32| {
        let ([d], aside) = T::rates(p, a, i as usize, &Rates);
        (d, aside)
    };
    let mut parts = parts;
    let out: Vec<(StateDelta, T::Aside)> = match (parts.as_mut(), individual.as_ref()) {
        (Some(parts), Some(set)) => rows
            .par_iter()
            .zip(parts.lay_out(a, set, &rows))
            .with_min_len(64)
            .map(|(&i, parts)| match parts.is_empty() {
                true => rates(i),
                false => T::rates_keeping(p, a, i as usize, parts),
            })
            .collect(),
        _ => rows
            .par_iter()
            .with_min_len(64)
            .map(|&i| rates(i))
            .collect(),
    };
    let mut rate = ExactSum::new();
    for (&i, (d, aside)) in rows.iter().zip(out) {
        let i = i as usize;
        if T::BOOKED.is_some() {
            rate.add(T::booked(p, &arr, i, &d));
        }
        if let Some(k) = kept.as_mut() {
            k.0[i] = d;
        }
        let a = &mut *arr;
        a.acc[i] += d.v;
        a.dudt[i] += d.u;
        a.dbdt[i] += d.b;
        a.dpsidt[i] += d.psi;
        T::keep_aside(a, i, aside);
    }
    // With individual steps the kicks book it instead.
    if let (Some(mut ledger), None) = (ledger, individual) {
        // Summed exactly over the particles of every rank.
        let rate = ranks.total(&rate);
        ledger.removed += 0.5 * (ledger.rate + rate) * clock.dt;
        ledger.rate = rate;
    }
}

/// With individual time steps: the kick halves of every touched particle.
#[allow(clippy::too_many_arguments)]
fn kick<T: RateTerm>(
    mut sorted: Sorted<&mut Opened<T>>,
    p: StaticSystemParam<T::Param>,
    set: Res<ActiveSet>,
    kept: Res<KeptRates<T>>,
    parts: Option<Res<KeptParts<T>>>,
    mut sums: ResMut<KickSums>,
    ledger: Option<ResMut<Ledger<T>>>,
    ranks: AllRanks,
) where
    for<'w, 's> SystemParamItem<'w, 's, T::Param>: Sync,
{
    let p = &*p;
    let a = sorted.arrays();
    let s = &*set;
    // Every kicked particle is near and fluid (`KickSums::rows`).
    let halves = |i: usize| {
        if s.active[i] {
            // Linear in the weights: its rates at its own weights, plus
            // the pairs whose weights are smaller (if it has any).
            let [close, open] = s.own_weights(i);
            let short = Shortfalls { set: s, i };
            let [mut c, mut o] = if s.short[i] {
                match parts.as_ref().and_then(|k| k.of(a, i)) {
                    Some(kept) => T::from_parts(p, a, i, kept, &short),
                    None => T::rates(p, a, i, &short).0,
                }
            } else {
                [StateDelta::default(); 2]
            };
            c += kept.0[i].scaled(close);
            o += kept.0[i].scaled(open);
            [c, o]
        } else {
            T::rates(p, a, i, &HalfSteps { set: s, i }).0
        }
    };
    // Each particle's sums get this term's halves in place (one term at a
    // time, in the KickSet order, so the sums' order is fixed).
    let KickSums {
        rows,
        slot,
        close,
        open,
    } = &mut *sums;
    let pairs = close.par_iter_mut().zip(open.par_iter_mut()).zip(&*rows);
    let mut booked = vec![[0.0; 2]; if ledger.is_some() { rows.len() } else { 0 }];
    if ledger.is_some() {
        pairs
            .zip(booked.par_iter_mut())
            .with_min_len(64)
            .for_each(|(((close, open), &i), b)| {
                let i = i as usize;
                let h = halves(i);
                *b = h.map(|d| T::booked(p, a, i, &d));
                *close += h[0];
                *open += h[1];
            });
    } else {
        pairs.with_min_len(64).for_each(|((close, open), &i)| {
            let h = halves(i as usize);
            *close += h[0];
            *open += h[1];
        });
    }
    let Some(mut ledger) = ledger else { return };
    // Summed exactly over the own particles of every rank (the kicked rows).
    let own: ExactSum = booked.iter().map(|b| b[0] + b[1]).collect();
    ledger.removed += ranks.total(&own);
    sorted.for_each_mut_where(KickSums::kicked, |_, i, mut opened| {
        let [close, open] = booked[slot[i] as usize];
        // An active particle's state now holds all but this opening half.
        opened.0 = if set.active[i] {
            open
        } else {
            opened.0 + close + open
        };
    });
}

fn limit_global<T: RateTerm>(
    arr: Res<ParticleArrays>,
    p: StaticSystemParam<T::Param>,
    mut limit: ResMut<TimestepLimit>,
) {
    let dt = (0..arr.len())
        .filter(|&i| !arr.frozen[i] && !arr.halo[i])
        .map(|i| T::step_limit(&p, &arr, i))
        .fold(f64::INFINITY, f64::min);
    if dt.is_finite() {
        limit.propose(dt, T::LIMIT_REASON);
    }
}

fn limit_particles<T: RateTerm>(
    arr: Res<ParticleArrays>,
    p: StaticSystemParam<T::Param>,
    set: Res<ActiveSet>,
    mut limits: ResMut<ParticleStepLimits>,
) {
    for i in set
        .rows
        .iter()
        .map(|&i| i as usize)
        .filter(|&i| !arr.halo[i])
    {
        let dt = T::step_limit(&p, &arr, i);
        if dt.is_finite() {
            limits.propose(i, dt);
        }
    }
}

fn report<T: RateTerm>(
    ledger: Res<Ledger<T>>,
    opened: Query<&Opened<T>>,
    ranks: AllRanks,
    mut report: ResMut<EnergyReport>,
    mut keep: ResMut<RestartValues>,
) {
    let b = T::BOOKED.expect("reported with a booking only");
    // Booked but not yet in the particles' state (exact: the same bits for
    // any order of the particles and of the ranks).
    let pending = ranks.sum(opened.iter().map(|o| o.0));
    report.extra.push((b.column, ledger.removed - pending));
    keep.0.insert(format!("{}.removed", b.key), ledger.removed);
    keep.0.insert(format!("{}.rate", b.key), ledger.rate);
}

fn restore_ledger<T: RateTerm>(from: Res<RestoreFrom>, mut ledger: ResMut<Ledger<T>>) {
    let b = T::BOOKED.expect("restored with a booking only");
    ledger.removed = from.value(&format!("{}.removed", b.key)).unwrap_or(0.0);
    ledger.rate = from.value(&format!("{}.rate", b.key)).unwrap_or(0.0);
}
