//! Kick–drift–kick leap-frog (DESIGN §2) with one global step; the plugin
//! switches to [`individual`](super::individual) steps if
//! `Time.IndividualTimeSteps`. The half-step values live in the integrator's
//! own component; the state components always hold the state at the time the
//! rates are evaluated (predicted during a step, corrected after).

use super::timestep::{Cfl, propose_timestep};
use bevy_ecs::query::QueryData;
use spmhd_engine::prelude::*;

/// v, u, B, ψ after the opening half kick.
#[derive(Component, Clone, Copy, Debug, Default)]
pub struct HalfStepState {
    pub v: DVec3,
    pub u: f64,
    pub b: DVec3,
    pub psi: f64,
}

pub struct LeapfrogPlugin;

impl Plugin for LeapfrogPlugin {
    fn build(&self, app: &mut App) {
        let params = app.world().resource::<Params>();
        let cfl = params.f64("Hydro", "CFL");
        let individual = params.bool("Time", "IndividualTimeSteps");
        // The half-step state lives from the opening kick to the closing one:
        // a particle that changes rank in between takes it along. Only the
        // owner kicks a particle: its halo rows never need it.
        let carried = Persistence::Carried.owner_only();
        app.insert_resource(Cfl(cfl))
            .add_particle_field::<HalfStepState, DVec3>(
                "leapfrog.half_v",
                carried,
                |s| s.v,
                |s, v| s.v = v,
            )
            .add_particle_field::<HalfStepState, f64>(
                "leapfrog.half_u",
                carried,
                |s| s.u,
                |s, u| s.u = u,
            )
            .add_particle_field::<HalfStepState, DVec3>(
                "leapfrog.half_b",
                carried,
                |s| s.b,
                |s, b| s.b = b,
            )
            .add_particle_field::<HalfStepState, f64>(
                "leapfrog.half_psi",
                carried,
                |s| s.psi,
                |s, p| s.psi = p,
            );
        if individual {
            super::individual::add_systems(app);
        } else {
            app.add_systems(Step, opening_kick.in_set(StepSet::OpeningKick))
                .add_systems(Step, drift.in_set(StepSet::Drift))
                .add_systems(Step, closing_kick.in_set(ClosingKickSet::Kick))
                .add_systems(Step, propose_timestep.in_set(TimestepSet::Propose));
        }
    }
}

/// A particle's evolved variables and their rates, as the kicks read and write them.
#[derive(QueryData)]
#[query_data(mutable, contiguous(mutable))]
pub(super) struct Evolved {
    pub(super) v: &'static mut Velocity,
    pub(super) u: &'static mut InternalEnergy,
    pub(super) b: &'static mut MagneticField,
    pub(super) psi: &'static mut Psi,
    pub(super) a: &'static Acceleration,
    pub(super) du: &'static EnergyRate,
    pub(super) db: &'static InductionRate,
    pub(super) dpsi: &'static PsiRate,
}

impl EvolvedItem<'_, '_> {
    /// The evolved variables now.
    pub(super) fn now(&self) -> HalfStepState {
        HalfStepState {
            v: self.v.0,
            u: self.u.0,
            b: self.b.0,
            psi: self.psi.0,
        }
    }

    /// `from` advanced by `h` with the particle's rates.
    #[inline]
    pub(super) fn kicked(&self, from: &HalfStepState, h: f64) -> HalfStepState {
        HalfStepState {
            v: from.v + h * self.a.0,
            u: from.u + h * self.du.0,
            b: from.b + h * self.db.0,
            psi: from.psi + h * self.dpsi.0,
        }
    }

    /// Sets the evolved variables.
    pub(super) fn set(&mut self, s: &HalfStepState) {
        self.v.0 = s.v;
        self.u.0 = s.u;
        self.b.0 = s.b;
        self.psi.0 = s.psi;
    }
}

fn opening_kick(
    mut q: Query<(&mut HalfStepState, Evolved), Without<Frozen>>,
    clock: Res<SimClock>,
) {
    let h = 0.5 * clock.dt;
    for (mut s, e) in &mut q {
        *s = e.kicked(&e.now(), h);
    }
}

/// Moves particles with the half-step velocity and predicts the state at t + dt
/// with the old rates, for the rate evaluation.
fn drift(
    mut q: Query<(&HalfStepState, &mut Position, Evolved), Without<Frozen>>,
    clock: Res<SimClock>,
    domain: Res<Domain>,
) {
    let dt = clock.dt;
    let h = 0.5 * dt;
    for (s, mut x, mut e) in &mut q {
        x.0 = domain.displace(x.0, dt * s.v);
        let predicted = e.kicked(s, h);
        e.set(&predicted);
    }
}

fn closing_kick(mut q: Query<(&HalfStepState, Evolved), Without<Frozen>>, clock: Res<SimClock>) {
    // The first rate evaluation (dt = 0) must keep what it set up (e.g. u from
    // an initial pressure) instead of restoring the half-step copy.
    if clock.dt == 0.0 {
        return;
    }
    let h = 0.5 * clock.dt;
    for (s, mut e) in &mut q {
        let closed = e.kicked(s, h);
        e.set(&closed);
    }
}
