//! Ideal gas: P = (γ − 1) ρ u, c_s = √(γP/ρ) (`Hydro.Gamma`).

use super::AdiabaticIndex;
use rayon::prelude::*;
use spmhd_engine::prelude::*;

pub struct IdealGasPlugin;

impl Plugin for IdealGasPlugin {
    fn build(&self, app: &mut App) {
        let gamma = app.world().resource::<Params>().f64("Hydro", "Gamma");
        app.insert_resource(AdiabaticIndex(gamma))
            .add_systems(Step, ideal_gas_eos.in_set(StepSet::Eos));
        app.world_mut()
            .resource_mut::<RunMetadata>()
            .0
            .insert("gamma".into(), gamma.into());
        app.world_mut()
            .resource_mut::<RunMetadata>()
            .0
            .insert("eos".into(), "ideal".into());
    }
}

pub fn ideal_gas_eos(mut arr: ResMut<ParticleArrays>, gamma: Res<AdiabaticIndex>) {
    let g = gamma.0;
    let a = &mut *arr;
    a.pressure
        .par_iter_mut()
        .zip(a.sound_speed.par_iter_mut())
        .zip(a.rho.par_iter().zip(a.u.par_iter()))
        .for_each(|((p, cs), (&rho, &u))| {
            *p = (g - 1.0) * rho * u;
            *cs = (g * p.max(0.0) / rho).sqrt();
        });
}
