//! What the rate plugins need to know of individual time steps, in the sorted
//! order of the [`ParticleArrays`]: which particles are active, and the kick
//! weights of each pair.
//!
//! Every pair term is integrated with the pair's own leap-frog: a pair is
//! evaluated whenever one of its two particles is active, and at each
//! evaluation both particles get the pair's kick F_ij · ½(Δ⁻ + Δ⁺), with
//! Δ⁻ = t − (the pair's last evaluation) = min(since_i, since_j) and
//! Δ⁺ = (its next evaluation) − t = min(until_i, until_j). Both particles use the
//! same weights, so an antisymmetric pair term (the momentum flux) is
//! conserved to round-off however the steps differ; with equal steps this is
//! kick–drift–kick. Terms of one particle alone (damping of ψ, gravity) are
//! kicked with the particle's own ½(Δ⁻ + Δ⁺) when it is active.
//! (The pairwise form is that of the conservative individual steps of
//! moving-mesh and meshless finite-volume codes, Springel 2010, Hopkins 2015.)

use bevy_ecs::system::SystemParam;
use spmhd_engine::neighbours::PairList;
use spmhd_engine::prelude::*;

/// A change of the evolved variables: a kick.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StateDelta {
    pub v: DVec3,
    pub u: f64,
    pub b: DVec3,
    pub psi: f64,
}

impl StateDelta {
    /// A change of v alone.
    pub fn dv(v: DVec3) -> Self {
        StateDelta {
            v,
            ..Default::default()
        }
    }

    /// A change of u alone.
    pub fn du(u: f64) -> Self {
        StateDelta {
            u,
            ..Default::default()
        }
    }

    /// This change times f.
    pub fn scaled(self, f: f64) -> Self {
        StateDelta {
            v: f * self.v,
            u: f * self.u,
            b: f * self.b,
            psi: f * self.psi,
        }
    }
}

impl std::ops::AddAssign for StateDelta {
    fn add_assign(&mut self, o: StateDelta) {
        self.v += o.v;
        self.u += o.u;
        self.b += o.b;
        self.psi += o.psi;
    }
}

/// Present only when the run uses individual time steps.
#[derive(Resource, Default)]
pub struct ActiveSet {
    /// Evaluated at this time: its own step ends now.
    pub active: Vec<bool>,
    /// The active particles' sorted indices, in order (what a sub-step's
    /// loops over its active particles walk, instead of all N).
    pub(super) rows: Vec<u32>,
    /// Time since the particle's last evaluation (∞ for boundary particles).
    pub(super) since: Vec<f64>,
    /// Time to its next evaluation (∞ for boundary particles); set by the
    /// time-step assignment, before the kicks.
    pub(super) until: Vec<f64>,
    /// Whether an active particle has a pair whose kick weights fall short of
    /// its own ([`pair_shortfall`](Self::pair_shortfall) not zero): only these
    /// need the second sum over their pairs. Set with `until`.
    pub(super) short: Vec<bool>,
}

/// The closing half (½Δ⁻ terms) and the opening half (½Δ⁺ terms) of this
/// evaluation's kicks, summed from the rate terms in `StepSet::Kick`, for
/// the particles it touches only (a sub-step costs what it touches, not N).
#[derive(Resource, Default)]
pub(crate) struct KickSums {
    /// The own fluid particles with a list ([`near`](ParticleArrays::near)),
    /// in sorted order: the ones kicked (a halo row's kicks are its owner's).
    pub rows: Vec<u32>,
    /// The place in `rows` of sorted particle s (stale for the others).
    pub slot: Vec<u32>,
    pub close: Vec<StateDelta>,
    pub open: Vec<StateDelta>,
}

impl KickSums {
    /// Whether sorted particle s is kicked this evaluation: an own fluid
    /// particle with a list.
    pub fn kicked(a: &ParticleArrays, s: usize) -> bool {
        a.near[s] && !a.frozen[s] && !a.halo[s]
    }

    /// Empty sums for this evaluation's kicked particles.
    pub fn reset(&mut self, a: &ParticleArrays) {
        self.rows.clear();
        self.rows
            .extend((0..a.len() as u32).filter(|&s| Self::kicked(a, s as usize)));
        self.slot.resize(a.len(), u32::MAX);
        for (k, &s) in self.rows.iter().enumerate() {
            self.slot[s as usize] = k as u32;
        }
        for v in [&mut self.close, &mut self.open] {
            v.clear();
            v.resize(self.rows.len(), StateDelta::default());
        }
    }
}

/// The particles' own steps with individual time steps (none with a global
/// step), for a term that scales with them (the cleaning speed).
#[derive(SystemParam)]
pub struct ParticleSteps<'w> {
    set: Option<Res<'w, ActiveSet>>,
}

impl ParticleSteps<'_> {
    /// Whether the run takes individual time steps.
    pub fn individual(&self) -> bool {
        self.set.is_some()
    }

    /// The longest of particle i's last and next step known so far (0 at the
    /// first evaluation); None with a global step.
    pub fn step_of(&self, i: usize) -> Option<f64> {
        self.set.as_ref().map(|s| s.step_of(i))
    }

    /// Time since particle i's last evaluation (∞ for boundary particles, 0
    /// when a block starts); None with a global step.
    pub fn since(&self, i: usize) -> Option<f64> {
        self.set.as_ref().map(|s| s.since[i])
    }
}

impl ActiveSet {
    #[inline(always)]
    pub fn pair_active(&self, i: usize, j: usize) -> bool {
        self.active[i] || self.active[j]
    }

    /// [½Δ⁻, ½Δ⁺] of pair (i, j); zero if neither particle is active.
    #[inline(always)]
    pub fn pair_weights(&self, i: usize, j: usize) -> [f64; 2] {
        if !self.pair_active(i, j) {
            return [0.0; 2];
        }
        [
            0.5 * self.since[i].min(self.since[j]),
            0.5 * self.until[i].min(self.until[j]),
        ]
    }

    /// [½Δ⁻, ½Δ⁺] of particle i's own terms; zero unless it is active.
    #[inline(always)]
    pub fn own_weights(&self, i: usize) -> [f64; 2] {
        if !self.active[i] {
            return [0.0; 2];
        }
        [0.5 * self.since[i], 0.5 * self.until[i]]
    }

    /// How much pair (i, j)'s weights fall short of active particle i's own:
    /// [½Δ⁻, ½Δ⁺] of the pair minus i's. Zero unless j's last or next
    /// evaluation is nearer than i's, so an active particle's kick halves are
    /// its rates times its own weights plus these few pairs' terms.
    #[inline(always)]
    pub fn pair_shortfall(&self, i: usize, j: usize) -> [f64; 2] {
        let (pair, own) = (self.pair_weights(i, j), self.own_weights(i));
        [pair[0] - own[0], pair[1] - own[1]]
    }

    /// Whether active particle i has a pair with a nonzero shortfall: one
    /// whose partner's last or next evaluation is nearer than its own.
    pub(super) fn any_shortfall(&self, pairs: &PairList, i: usize) -> bool {
        pairs.range(i).any(|k| {
            let j = pairs.neighbours[k] as usize;
            self.since[j] < self.since[i] || self.until[j] < self.until[i]
        })
    }

    /// The longest of particle i's last and next step known so far (0 at the
    /// first evaluation).
    pub fn step_of(&self, i: usize) -> f64 {
        let finite = |t: f64| if t.is_finite() { t } else { 0.0 };
        finite(self.since[i]).max(finite(self.until[i]))
    }
}
