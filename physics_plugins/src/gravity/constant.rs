//! Uniform gravitational acceleration g (seed eqs. 2.10–2.11): dv/dt += g for
//! every fluid particle. Its work on the gas is the kinetic-energy change the
//! kicks already make (u is untouched); the potential energy −Σ m g·x is
//! reported as `E_grav` and counts in E_tot.

use crate::integrator::{AddRateTerm, RateTerm, StateDelta, TermKind, Weights};
use spmhd_engine::prelude::*;
use spmhd_engine::ranks::AllRanks;

#[derive(Resource, Clone, Copy, Debug)]
pub struct ConstantGravity(pub DVec3);

/// Adds the acceleration `g` (e.g. (0, −0.5, 0)).
pub struct ConstantGravityPlugin {
    pub g: DVec3,
}

impl Plugin for ConstantGravityPlugin {
    fn build(&self, app: &mut App) {
        app.insert_resource(ConstantGravity(self.g))
            .add_rate_term::<ConstantGravity>(TermKind::Sources)
            .add_systems(Measure, report_potential_energy.in_set(MeasureSet::Gravity));
        app.world_mut().resource_mut::<RunMetadata>().0.insert(
            "gravity".into(),
            serde_json::json!({"constant": self.g.to_array()}),
        );
    }
}

/// g is every fluid particle's own term.
impl RateTerm for ConstantGravity {
    type Param = Res<'static, ConstantGravity>;
    type Aside = ();

    fn rates<const W: usize>(
        g: &Res<ConstantGravity>,
        _a: &ParticleArrays,
        _i: usize,
        w: &impl Weights<W>,
    ) -> ([StateDelta; W], ()) {
        (w.own().map(|w| StateDelta::dv(w * g.0)), ())
    }
}

fn report_potential_energy(
    q: Query<(&Mass, &Position), Without<Frozen>>,
    g: Res<ConstantGravity>,
    ranks: AllRanks,
    mut report: ResMut<EnergyReport>,
) {
    let e = ranks.sum(q.iter().map(|(m, x)| -m.0 * g.0.dot(x.0)));
    report.extra.push(("E_grav", e));
}
