//! Kick–drift–kick leap-frog (DESIGN §2) with one global step; the plugin
//! switches to [`individual`](super::individual) steps if
//! `Time.IndividualTimeSteps`. The half-step values live in the integrator's
//! own component; the state components always hold the state at the time the
//! rates are evaluated (predicted during a step, corrected after).

use super::timestep::{Cfl, propose_timestep};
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
        app.insert_resource(Cfl(cfl))
            .add_systems(Setup, attach::<HalfStepState>.in_set(SetupSet::Prepare));
        if individual {
            super::individual::add_systems(app);
        } else {
            app.add_systems(Step, opening_kick.in_set(StepSet::OpeningKick))
                .add_systems(Step, drift.in_set(StepSet::Drift))
                .add_systems(Step, closing_kick.in_set(ClosingKickSet::Kick))
                .add_systems(Step, propose_timestep.in_set(StepSet::Timestep));
        }
    }
}

/// Gives every particle without one a default `C` (the integrators' own state).
pub(crate) fn attach<C: Component + Default>(
    mut commands: Commands,
    q: Query<Entity, (With<ParticleId>, Without<C>)>,
) {
    for e in &q {
        commands.entity(e).insert(C::default());
    }
}

type Evolved = (
    &'static mut HalfStepState,
    &'static Velocity,
    &'static InternalEnergy,
    &'static MagneticField,
    &'static Psi,
    &'static Acceleration,
    &'static EnergyRate,
    &'static InductionRate,
    &'static PsiRate,
);

impl HalfStepState {
    /// The evolved variables of a particle's components.
    pub(super) fn of(v: &Velocity, u: &InternalEnergy, b: &MagneticField, psi: &Psi) -> Self {
        HalfStepState {
            v: v.0,
            u: u.0,
            b: b.0,
            psi: psi.0,
        }
    }

    /// This state advanced by `h` with the given rates.
    #[inline]
    pub(super) fn kicked(
        &self,
        h: f64,
        a: &Acceleration,
        du: &EnergyRate,
        db: &InductionRate,
        dpsi: &PsiRate,
    ) -> HalfStepState {
        HalfStepState {
            v: self.v + h * a.0,
            u: self.u + h * du.0,
            b: self.b + h * db.0,
            psi: self.psi + h * dpsi.0,
        }
    }

    pub(super) fn store(
        &self,
        v: &mut Velocity,
        u: &mut InternalEnergy,
        b: &mut MagneticField,
        psi: &mut Psi,
    ) {
        v.0 = self.v;
        u.0 = self.u;
        b.0 = self.b;
        psi.0 = self.psi;
    }
}

fn opening_kick(mut q: Query<Evolved, Without<Frozen>>, clock: Res<SimClock>) {
    let h = 0.5 * clock.dt;
    for (mut s, v, u, b, psi, a, du, db, dpsi) in &mut q {
        *s = HalfStepState::of(v, u, b, psi).kicked(h, a, du, db, dpsi);
    }
}

type Drifted = (
    &'static HalfStepState,
    &'static mut Position,
    &'static mut Velocity,
    &'static mut InternalEnergy,
    &'static mut MagneticField,
    &'static mut Psi,
    &'static Acceleration,
    &'static EnergyRate,
    &'static InductionRate,
    &'static PsiRate,
);

/// Moves particles with the half-step velocity and predicts the state at t + dt
/// with the old rates, for the rate evaluation.
fn drift(mut q: Query<Drifted, Without<Frozen>>, clock: Res<SimClock>, domain: Res<Domain>) {
    let dt = clock.dt;
    let h = 0.5 * dt;
    for (s, mut x, mut v, mut u, mut b, mut psi, a, du, db, dpsi) in &mut q {
        x.0 = domain.displace(x.0, dt * s.v);
        s.kicked(h, a, du, db, dpsi)
            .store(&mut v, &mut u, &mut b, &mut psi);
    }
}

type Kicked = (
    &'static HalfStepState,
    &'static mut Velocity,
    &'static mut InternalEnergy,
    &'static mut MagneticField,
    &'static mut Psi,
    &'static Acceleration,
    &'static EnergyRate,
    &'static InductionRate,
    &'static PsiRate,
);

pub(crate) fn closing_kick(mut q: Query<Kicked, Without<Frozen>>, clock: Res<SimClock>) {
    // The first rate evaluation (dt = 0) must keep what it set up (e.g. u from
    // an initial pressure) instead of restoring the half-step copy.
    if clock.dt == 0.0 {
        return;
    }
    let h = 0.5 * clock.dt;
    for (s, mut v, mut u, mut b, mut psi, a, du, db, dpsi) in &mut q {
        s.kicked(h, a, du, db, dpsi)
            .store(&mut v, &mut u, &mut b, &mut psi);
    }
}
