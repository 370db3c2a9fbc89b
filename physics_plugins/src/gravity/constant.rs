//! Uniform gravitational acceleration g (seed eqs. 2.10–2.11): dv/dt += g for
//! every fluid particle. Its work on the gas is the kinetic-energy change the
//! kicks already make (u is untouched); the potential energy −Σ m g·x is
//! reported as `E_grav` and counts in E_tot.

use crate::integrator::{ActiveSet, StateDelta};
use spmhd_engine::prelude::*;

#[derive(Resource, Clone, Copy, Debug)]
pub struct ConstantGravity(pub DVec3);

/// Adds the acceleration `g` (e.g. (0, −0.5, 0)).
pub struct ConstantGravityPlugin {
    pub g: DVec3,
}

impl Plugin for ConstantGravityPlugin {
    fn build(&self, app: &mut App) {
        app.insert_resource(ConstantGravity(self.g))
            .add_systems(Step, accelerate.in_set(StepSet::Sources))
            .add_systems(
                Step,
                kick.in_set(KickSet::Sources)
                    .run_if(resource_exists::<ActiveSet>),
            )
            .add_systems(Measure, report_potential_energy.in_set(MeasureSet::Gravity));
        app.world_mut().resource_mut::<RunMetadata>().0.insert(
            "gravity".into(),
            serde_json::json!({"constant": self.g.to_array()}),
        );
    }
}

fn accelerate(mut arr: ResMut<ParticleArrays>, g: Res<ConstantGravity>) {
    let a = &mut *arr;
    for (acc, &frozen) in a.acc.iter_mut().zip(&a.frozen) {
        if !frozen {
            *acc += g.0;
        }
    }
}

/// With individual time steps: g kicks each active particle with its own half steps.
fn kick(arr: Res<ParticleArrays>, g: Res<ConstantGravity>, mut set: ResMut<ActiveSet>) {
    for i in (0..arr.len()).filter(|&i| !arr.frozen[i]) {
        set.kick_own(
            i,
            StateDelta {
                v: g.0,
                ..Default::default()
            },
        );
    }
}

fn report_potential_energy(
    q: Query<(&Mass, &Position), Without<Frozen>>,
    g: Res<ConstantGravity>,
    mut report: ResMut<EnergyReport>,
) {
    let e: f64 = q.iter().map(|(m, x)| -m.0 * g.0.dot(x.0)).sum();
    report.extra.push(("E_grav", e));
}
