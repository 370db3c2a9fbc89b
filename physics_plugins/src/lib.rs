//! Physics plugins of the SPMHD engine. Each is a bevy `Plugin` that adds its
//! systems to the core's step sets; [`GodunovSpmhdPlugins`] is the set a
//! Godunov SPMHD run needs.
//!
//! | plugin | sets | file |
//! |---|---|---|
//! | [`gspmhd::GodunovSpmhdPlugin`] | Density, Gradients, Force (and Kick) | `gspmhd/` |
//! | [`cleaning::GlmCleaningPlugin`] (reads the pair fluxes of `gspmhd`) | Cleaning (and Kick) | `cleaning.rs` |
//! | [`eos::ideal::IdealGasPlugin`] (or another EOS, the problem's choice) | Eos | `eos/ideal.rs` |
//! | [`eos::barotropic::BarotropicPlugin`] (the collapse) | Eos | `eos/barotropic.rs` |
//! | [`integrator::LeapfrogPlugin`] | OpeningKick, Drift, Timestep, ClosingKick (and Gather) | `integrator/` |
//! | [`gravity::ConstantGravityPlugin`] (added by problems that need it) | Sources (and Kick), Diagnostics | `gravity/constant.rs` |
//! | [`gravity::SelfGravityPlugin`] (added by problems that need it) | Sources (and Kick), Scatter, Diagnostics | `gravity/self_gravity.rs` |
//! | [`resistivity::OhmicResistivityPlugin`] (any run, `Physics.Ohmic`) | Sources, Timestep (or ClosingKick with super-steps) | `resistivity/` |
//!
//! Optional physics that any problem can switch on from `param.toml` is a
//! [`extension::PhysicsExtension`]: its keys are declared for every run and it
//! adds its plugin when they switch it on ([`extension::builtin`]).
//!
//! The terms that change the evolved variables (the force, cleaning, gravity,
//! resistivity, a user's cooling) are [`integrator::RateTerm`]s: each says what
//! it adds to a particle, and the integrator applies it with a global step or
//! with individual steps (the sets in brackets), books its energy and takes its
//! step limit ([`integrator::rate_terms`]).

pub mod cleaning;
pub mod eos;
pub mod extension;
pub mod gravity;
pub mod gspmhd;
pub mod integrator;
pub mod resistivity;
#[cfg(test)]
mod test_particles;

use spmhd_engine::params::{
    Check, ParamSchema, ParamSpec, ParamValue::Bool, ParamValue::Float, ParamValue::Int,
    ParamValue::Str,
};
use spmhd_engine::prelude::*;

/// The keys these plugins read (in `[Hydro]`, `[Gravity]`, and `Time.IndividualTimeSteps`).
pub fn declare_params(schema: &mut ParamSchema) {
    schema
        .declare(
            ParamSpec::new(
                "Hydro",
                "FacSrcTermDivB",
                Float(0.5),
                "xi of the Borve source term -xi B (div B) that removes the tensile instability; 1 for the hardest cases, 0 conserves momentum exactly.",
            )
            .check(Check::FloatRange(0.0, 1.0)),
        )
        .declare(
            ParamSpec::new(
                "Hydro",
                "DivergenceCleaningDampingParameter",
                Float(0.2),
                "sigma of the GLM damping time tau = h/(sigma c_h); 0 switches damping off.",
            )
            .check(Check::FloatAtLeast(0.0)),
        )
        .declare(ParamSpec::new(
            "Hydro",
            "LowMachCorrection",
            Bool(false),
            "Scale each pair's normal-velocity jump by its Mach number min(1, |v_i - v_j|/c) in the Riemann problem (Thornber et al. 2008): far less dissipation of slow shear and buoyant flows (KH, RT), shocks unchanged.",
        ))
        .declare(ParamSpec::new(
            "Hydro",
            "BalsaraSwitch",
            Bool(false),
            "Scale each pair's normal- and transverse-velocity jumps by the larger Balsara factor |div v|/(|div v| + |curl v|) of the two: no dissipation of pure shear (KH), shocks unchanged.",
        ))
        .declare(
            ParamSpec::new(
                "Hydro",
                "BalsaraFloor",
                Float(0.0),
                "With BalsaraSwitch: lower bound of the Balsara factor of the normal-velocity jump, so that particle-scale noise on shear layers is still damped.",
            )
            .check(Check::FloatRange(0.0, 1.0)),
        )
        .declare(
            ParamSpec::new(
                "Hydro",
                "BalsaraFloorTransverse",
                Float(0.0),
                "With BalsaraSwitch: lower bound of the Balsara factor of the transverse-velocity jump, whose dissipation is an Alfvenic shear viscosity ~ |B.e| sqrt(rho) growing with the field.",
            )
            .check(Check::FloatRange(0.0, 1.0)),
        )
        .declare(
            ParamSpec::new(
                "Hydro",
                "ThermalConductivity",
                Float(0.0),
                "alpha_u of the artificial thermal conductivity (Price 2008): smooths the internal energy where the pressure jumps at a contact, removing the spurious surface tension that holds back KH roll-up; 0 = off.",
            )
            .check(Check::FloatAtLeast(0.0)),
        )
        .declare(
            ParamSpec::new(
                "Hydro",
                "SlopeLimiter",
                Int(1),
                "Limiter of the MUSCL reconstruction to the pair midpoint, in r = (grad q_i . x_ij)/(q_j - q_i): 1 = the seed's (linear value if it stays between the two particles' values, else first order), 2 = van Leer phi = 2r/(1+r) (continuous in r: steep gradients keep most of their increment).",
            )
            .check(Check::IntOneOf(
                &gspmhd::reconstruction::SlopeLimiter::NUMBERS,
                "1 (the seed's), 2 (van Leer)",
            )),
        )
        .declare(ParamSpec::new(
            "Hydro",
            "InterpolatedVolume",
            Bool(false),
            "Use Inutsuka's (2002) interpolated specific volume V_ij^2 = h^2 C^2/4 + D^2 of the pair (linear in 1/rho) instead of 1/rho_i^2 and 1/rho_j^2 in the pressure force and its work: even pair weights across a contact, no spurious push on a uniform pressure there (KH with a density jump).",
        ))
        .declare(ParamSpec::new(
            "Hydro",
            "ConservativeInduction",
            Bool(false),
            "Add v_i (div B)_i to the seed's induction equation (1.13), making it pairwise conservative in sum m B/rho: the right B jumps at shocks (Brio-Wu at 800x12: plateau v_x -0.254 against -0.278, reference -0.240) at the cost of Galilean invariance where div B != 0 (the seed's form is the Powell-like one).",
        ))
        .declare(
            ParamSpec::new(
                "Hydro",
                "HeatSplit",
                Str("auto".into()),
                "How each pair's dissipated energy goes to its two particles: \"auto\" (\"upwind\", or \"equal\" where the EOS ignores u, as the barotropic collapse's does: the split cannot change that flow and equal shares are cheaper), \"upwind\" (the gas pressure's work by the interface velocity of the pair's Riemann problem, as in Inutsuka 2002, the magnetic part half each: no negative pressure next to a strong pressure jump) or \"equal\" (all of it half each, the scheme before 2026-12-20).",
            )
            .check(Check::StrOneOf(&gspmhd::force::HeatSplit::NAMES)),
        )
        .declare(
            ParamSpec::new("Hydro", "CFL", Float(0.3), "Courant number: dt = CFL min(h/v_sig, sqrt(h/|a|)) (Monaghan 1997's signal speed).")
                .check(Check::FloatAboveAtMost(0.0, 1.0)),
        )
        .declare(ParamSpec::new(
            "Time",
            "IndividualTimeSteps",
            Bool(false),
            "Hierarchical power-of-two individual time steps (the seed's multi-step leap-frog) instead of one global step: each particle takes its own CFL step, neighbours within a factor 4; momentum still conserved to round-off.",
        ))
        .declare(
            ParamSpec::new(
                "Gravity",
                "OpeningAngle",
                Float(gravity::DEFAULT_OPENING_ANGLE),
                "Barnes-Hut opening angle theta of the self-gravity tree (problems with self-gravity only): a node of side l is used whole when farther than l/theta from the target; smaller is more accurate and slower.",
            )
            .check(Check::FloatAboveAtMost(0.0, 1.0)),
        )
        .declare(
            ParamSpec::new("Hydro", "Gamma", Float(5.0 / 3.0), "Adiabatic index of the ideal gas.")
                .check(Check::FloatAbove(1.0)),
        );
}

/// Everything a Godunov SPMHD run needs but its equation of state (add one
/// of [`eos`], e.g. [`eos::ideal::IdealGasPlugin`]).
pub struct GodunovSpmhdPlugins;

impl Plugin for GodunovSpmhdPlugins {
    fn build(&self, app: &mut App) {
        app.add_plugins((
            gspmhd::GodunovSpmhdPlugin,
            cleaning::GlmCleaningPlugin,
            integrator::LeapfrogPlugin,
        ));
    }
}
