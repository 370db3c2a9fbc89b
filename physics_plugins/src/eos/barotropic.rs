//! Barotropic gas of a collapsing cloud core (seed eq. 2.16):
//! P = ρ c_s² √(1 + (ρ/ρ_cri)^{4/3}) — isothermal below ρ_cri, γ = 5/3 above.
//!
//! With x = (ρ/ρ_cri)^{4/3} and S = √(1 + x): c² = dP/dρ = c_s² (S + ⅔ x/S), so
//! Γ₁ = d ln P/d ln ρ = 1 + ⅔ x/(1 + x), which the Riemann solver gets per
//! particle ([`EffectiveGamma`]).
//!
//! P does not depend on u: u is still integrated by the scheme's energy
//! equation (compression work plus shock heating), so Σ m u is the work done on
//! the gas and E_tot stays a check of the integration, though a real
//! isothermal gas radiates that energy away. Expanding gas (the cloud's
//! surface streaming into vacuum) does work out of u, which then falls below
//! zero: u has no natural zero here, so its sign is not counted in
//! `n_negative` ([`PassiveInternalEnergy`]).

use super::{AdiabaticIndex, EffectiveGamma};
use rayon::prelude::*;
use spmhd_engine::diagnostics::PassiveInternalEnergy;
use spmhd_engine::prelude::*;

/// The EOS's constants (code units).
#[derive(Resource, Clone, Copy, Debug)]
pub struct Barotropic {
    /// Isothermal sound speed c_s.
    pub sound_speed: f64,
    /// ρ_cri, where the gas turns adiabatic.
    pub critical_density: f64,
}

impl Barotropic {
    /// (P, c, Γ₁) at density ρ.
    #[inline(always)]
    pub fn state(&self, rho: f64) -> (f64, f64, f64) {
        let x = (rho / self.critical_density).powf(4.0 / 3.0);
        let s = (1.0 + x).sqrt();
        let cs2 = self.sound_speed * self.sound_speed;
        let p = rho * cs2 * s;
        let c2 = cs2 * (s + 2.0 / 3.0 * x / s);
        (p, c2.sqrt(), 1.0 + 2.0 / 3.0 * x / (1.0 + x))
    }
}

/// Replaces the ideal gas: add it instead of [`IdealGasPlugin`](super::ideal::IdealGasPlugin).
pub struct BarotropicPlugin(pub Barotropic);

impl Plugin for BarotropicPlugin {
    fn build(&self, app: &mut App) {
        app.insert_resource(self.0)
            .insert_resource(AdiabaticIndex(1.0))
            .insert_resource(PassiveInternalEnergy)
            .init_resource::<EffectiveGamma>()
            .add_systems(Step, barotropic_eos.in_set(StepSet::Eos));
        let meta = &mut app.world_mut().resource_mut::<RunMetadata>().0;
        meta.insert("eos".into(), "barotropic".into());
        meta.insert(
            "barotropic".into(),
            serde_json::json!({"sound_speed": self.0.sound_speed, "critical_density": self.0.critical_density}),
        );
    }
}

fn barotropic_eos(
    mut arr: ResMut<ParticleArrays>,
    eos: Res<Barotropic>,
    mut gamma: ResMut<EffectiveGamma>,
) {
    let a = &mut *arr;
    gamma.0.resize(a.rho.len(), 1.0);
    a.pressure
        .par_iter_mut()
        .zip(a.sound_speed.par_iter_mut())
        .zip(gamma.0.par_iter_mut().zip(a.rho.par_iter()))
        .for_each(|((p, c), (g, &rho))| (*p, *c, *g) = eos.state(rho));
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn isothermal_below_and_five_thirds_above_the_critical_density() {
        let eos = Barotropic {
            sound_speed: 1.0,
            critical_density: 1e3,
        };
        let (p, c, g) = eos.state(1e-2);
        assert!((p / 1e-2 - 1.0).abs() < 1e-6 && (c - 1.0).abs() < 1e-6 && (g - 1.0).abs() < 1e-6);
        let (p, c, g) = eos.state(1e9);
        assert!((g - 5.0 / 3.0).abs() < 1e-5);
        assert!((c * c - g * p / 1e9).abs() < 1e-9 * c * c);
        // c² is dP/dρ.
        let rho = 2e3;
        let e = 1e-3;
        let dp = (eos.state(rho + e).0 - eos.state(rho - e).0) / (2.0 * e);
        assert!((eos.state(rho).1.powi(2) - dp).abs() < 1e-8 * dp);
    }
}
