//! Ideal gas: P = (γ − 1) ρ u, c_s = √(γP/ρ) (`Hydro.Gamma`).

use super::{AdiabaticIndex, InitialPressure};
use rayon::prelude::*;
use spmhd_engine::decomposition::step::HaloRows;
use spmhd_engine::prelude::*;

pub struct IdealGasPlugin;

impl Plugin for IdealGasPlugin {
    fn build(&self, app: &mut App) {
        let gamma = app.world().resource::<Params>().f64("Hydro", "Gamma");
        app.add_particle_field::<InitialPressure, f64>(
            "eos.initial_pressure",
            // A halo row's u is shared once its owner has set it.
            Persistence::Carried.owner_only(),
            |p| p.0,
            |p, v| p.0 = v,
        );
        app.insert_resource(AdiabaticIndex(gamma)).add_systems(
            Step,
            (apply_initial_pressure, ideal_gas_eos)
                .chain()
                .in_set(StepSet::Eos),
        );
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

/// On the first rate evaluation (and every relaxation step before it): u from
/// the asked pressure and the SPH density.
fn apply_initial_pressure(
    mut sorted: Sorted<(&InitialPressure, &mut InternalEnergy)>,
    gamma: Res<AdiabaticIndex>,
    clock: Res<SimClock>,
    halo: HaloRows,
) {
    if clock.step != 0 || (clock.dt != 0.0 && !clock.relaxing) {
        return;
    }
    let mut set = Vec::new();
    sorted.for_each_mut(|a, s, (p, mut u)| {
        if p.0.is_nan() {
            return;
        }
        u.0 = p.0 / ((gamma.0 - 1.0) * a.rho[s]);
        set.push((s, u.0));
    });
    let a = sorted.arrays_mut();
    for (s, u) in set {
        a.u[s] = u;
    }
    // On several ranks the halo's u was sent before its owner set it.
    let mut u = std::mem::take(&mut a.u);
    halo.share(a, &mut u);
    a.u = u;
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
