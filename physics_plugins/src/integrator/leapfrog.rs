//! Kick–drift–kick leap-frog (DESIGN §2). The half-step values live in the
//! integrator's own component; the state components always hold the state at
//! the time the rates are evaluated (predicted during a step, corrected after).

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
        let cfl = app.world().resource::<Params>().f64("Hydro", "CFL");
        app.insert_resource(Cfl(cfl))
            .add_systems(Setup, attach_half_step_state.in_set(SetupSet::Prepare))
            .add_systems(Step, opening_kick.in_set(StepSet::OpeningKick))
            .add_systems(Step, drift.in_set(StepSet::Drift))
            .add_systems(Step, closing_kick.in_set(StepSet::ClosingKick))
            .add_systems(Step, propose_timestep.in_set(StepSet::Timestep));
    }
}

fn attach_half_step_state(
    mut commands: Commands,
    q: Query<Entity, (With<ParticleId>, Without<HalfStepState>)>,
) {
    for e in &q {
        commands.entity(e).insert(HalfStepState::default());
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

fn opening_kick(mut q: Query<Evolved>, clock: Res<SimClock>) {
    let h = 0.5 * clock.dt;
    for (mut s, v, u, b, psi, a, du, db, dpsi) in &mut q {
        s.v = v.0 + h * a.0;
        s.u = u.0 + h * du.0;
        s.b = b.0 + h * db.0;
        s.psi = psi.0 + h * dpsi.0;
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
fn drift(mut q: Query<Drifted>, clock: Res<SimClock>, domain: Res<Domain>) {
    let dt = clock.dt;
    let h = 0.5 * dt;
    for (s, mut x, mut v, mut u, mut b, mut psi, a, du, db, dpsi) in &mut q {
        x.0 = domain.displace(x.0, dt * s.v);
        v.0 = s.v + h * a.0;
        u.0 = s.u + h * du.0;
        b.0 = s.b + h * db.0;
        psi.0 = s.psi + h * dpsi.0;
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

fn closing_kick(mut q: Query<Kicked>, clock: Res<SimClock>) {
    let h = 0.5 * clock.dt;
    for (s, mut v, mut u, mut b, mut psi, a, du, db, dpsi) in &mut q {
        v.0 = s.v + h * a.0;
        u.0 = s.u + h * du.0;
        b.0 = s.b + h * db.0;
        psi.0 = s.psi + h * dpsi.0;
    }
}
