//! The Godunov SPMHD scheme of the seed §1.3 (Iwasaki & Inutsuka 2011):
//! density and h, gradients for MUSCL, the pair Riemann problem with the method
//! of characteristics for the transverse field, and the resulting rates.

pub mod characteristics;
pub mod density;
pub mod force;
pub mod gradients;
pub mod kept_gradients;
pub mod pair;
pub mod predicted_density;
pub mod reconstruction;
pub mod riemann;
pub mod shear_switch;

use crate::integrator::{AddRateTerm, TermKind, TermSet};
use spmhd_engine::prelude::*;

pub struct GodunovSpmhdPlugin;

impl Plugin for GodunovSpmhdPlugin {
    fn build(&self, app: &mut App) {
        let params = app.world().resource::<Params>();
        let xi = params.f64("Hydro", "FacSrcTermDivB");
        let low_mach = params.bool("Hydro", "LowMachCorrection");
        let balsara = params
            .bool("Hydro", "BalsaraSwitch")
            .then(|| pair::BalsaraFloors {
                normal: params.f64("Hydro", "BalsaraFloor"),
                transverse: params.f64("Hydro", "BalsaraFloorTransverse"),
            });
        let limiter = params.i64("Hydro", "SlopeLimiter");
        let limiter = reconstruction::SlopeLimiter::from_number(limiter)
            .expect("Hydro.SlopeLimiter is checked against SlopeLimiter::NUMBERS");
        let alpha_u = params.f64("Hydro", "ThermalConductivity");
        let interpolated_volume = params.bool("Hydro", "InterpolatedVolume");
        let conservative_induction = params.bool("Hydro", "ConservativeInduction");
        let individual = params.bool("Time", "IndividualTimeSteps");
        app.insert_resource(force::RateTerms {
            xi_borve: xi,
            alpha_u,
            interpolated_volume,
            conservative_induction,
            // chosen at setup, when the EOS is known (`choose_heat_split`)
            heat_split: force::HeatSplit::Upwind,
        })
        .insert_resource(force::PairScheme {
            limiter,
            low_mach,
            balsara,
        })
        .init_resource::<gradients::PrimitiveField>()
        .init_resource::<force::PairFluxes>()
        .add_systems(Setup, density::check_kernel_eta.in_set(SetupSet::Prepare))
        .add_systems(Setup, force::choose_heat_split.in_set(SetupSet::Prepare))
        .add_systems(Step, density::compute_density.in_set(StepSet::Density))
        .add_systems(
            Step,
            gradients::compute_gradients.in_set(StepSet::Gradients),
        )
        .add_systems(
            Step,
            gradients::share_gradients
                .in_set(StepSet::ShareGradients)
                .run_if(spmhd_engine::decomposition::step::distributed),
        )
        .init_resource::<force::FastSpeeds>()
        .add_systems(
            Step,
            force::solve_riemann_problems.in_set(TermSet::Prepare(TermKind::Hydro)),
        )
        .add_rate_term::<force::RateTerms>(TermKind::Hydro);
        if individual {
            predicted_density::add_systems(app);
            kept_gradients::add_systems(app);
        }
    }
}
