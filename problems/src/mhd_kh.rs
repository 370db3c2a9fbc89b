//! MHD Kelvin–Helmholtz instability (seed §2.2.4).
//!
//! Unit box, periodic. A dense layer (ρ_h = 2, v_x = +1/2) for |y − 1/2| ≤ 1/4
//! between light gas (ρ_l = 1, v_x = −1/2); P = 2.5, γ = 5/3, B = (B0, 0, 0);
//! v_y = −A sin(kx)[e^{−(y−3/4)²/w²} + e^{−(y−1/4)²/w²}], A = 0.125, k = 4π, w = 0.1.
//!
//! Equal-mass particles: square lattices of spacing 1/N in the light gas and
//! ≈ 1/(√2 N) in the dense layer, so the density jumps at the sheets
//! (N = `NParticles`). u is set from the pressure and the SPH density
//! ([`InitialPressure`]), so the sheets start in exact pressure balance.
//! The velocity jump is a tanh layer of width `ShearLayerWidth` (default 1/256,
//! one light-gas spacing at the default N; 0 gives the seed's sharp jump).
//!
//! Linear theory (Chandrasekhar 1961; seed eq. 2.2):
//! Γ = k √(Δv² ρ_hρ_l/(ρ_h+ρ_l)² − 2B0²/(ρ_h+ρ_l)), stable for B0 ≥ 0.577.
//! With compressibility kept ([`vortex_sheet`](crate::vortex_sheet)) the rate is
//! lower: 5.57 instead of 5.92 at B0 = 0 and the seed's P = 2.5.

use crate::Problem;
use crate::lattice;
use crate::vortex_sheet::{Layer, fastest_mode};
use spmhd_engine::params::{
    Check, ParamSchema, ParamSpec, ParamValue::Bool, ParamValue::Float, ParamValue::Int,
};
use spmhd_engine::prelude::*;
use spmhd_physics::eos::InitialPressure;
use std::f64::consts::PI;

pub struct MhdKh;

const RHO_HIGH: f64 = 2.0;
const RHO_LOW: f64 = 1.0;
const SHEAR: f64 = 1.0;
const K: f64 = 4.0 * PI;
/// Default δ of the velocity jump: one light-gas spacing at the default N = 256
/// (see [`shear_velocity`]).
const SHEAR_LAYER_WIDTH: f64 = 1.0 / 256.0;

impl Problem for MhdKh {
    fn name(&self) -> &'static str {
        "mhd_kh"
    }

    fn summary(&self) -> &'static str {
        "MHD Kelvin-Helmholtz instability, equal-mass particles, 2-D periodic (seed §2.2.4)"
    }

    fn declare_params(&self, s: &mut ParamSchema) {
        s.set_default("Mode", "NParticles", Int(256))
            .set_default("Time", "TEnd", Float(2.0))
            .set_default("IO", "OutputFileNumber", Int(20))
            .set_default("Hydro", "Gamma", Float(5.0 / 3.0))
            // The lattices meet at the sheets: relax the join before t = 0 (see `relaxation`).
            .set_default("Mode", "RelaxationSteps", Int(300))
            // Slow buoyant / shear flow: without it the pair Riemann problems damp the mode at the sound speed.
            .set_default("Hydro", "LowMachCorrection", Bool(true))
            // Oblique pairs across the sheets see normal- and transverse-velocity jumps: no shear viscosity from them.
            .set_default("Hydro", "BalsaraSwitch", Bool(true))
            // ...but the particle-scale noise on the sheets must still be damped.
            .set_default("Hydro", "BalsaraFloor", Float(0.25))
            // ...and the field's Alfvénic part less: it damps the mode more the stronger B0.
            .set_default("Hydro", "BalsaraFloorTransverse", Float(0.1))
            // The density jump at the sheets: even pair weights across it (no push on a uniform P*).
            .set_default("Hydro", "InterpolatedVolume", Bool(true))
            // Steep gradients at the sheets keep most of their increment instead of dropping to first order.
            .set_default("Hydro", "SlopeLimiter", Int(2));
        s.declare(
            ParamSpec::new(
                "Problem",
                "InitialFieldStrength",
                Float(0.1),
                "B0 along x; growth is suppressed for B0 >= 0.577.",
            )
            .check(Check::FloatAtLeast(0.0)),
        )
        .declare(
            ParamSpec::new("Problem", "Pressure", Float(2.5), "Uniform pressure.")
                .check(Check::FloatAbove(0.0)),
        )
        .declare(
            ParamSpec::new(
                "Problem",
                "PerturbationAmplitude",
                Float(0.125),
                "A of the v_y perturbation.",
            )
            .check(Check::FloatAtLeast(0.0)),
        )
        .declare(
            ParamSpec::new(
                "Problem",
                "PerturbationWidth",
                Float(0.1),
                "w of the v_y perturbation.",
            )
            .check(Check::FloatAbove(0.0)),
        )
        .declare(
            ParamSpec::new(
                "Problem",
                "ShearLayerWidth",
                Float(SHEAR_LAYER_WIDTH),
                "delta of v_x = +-1/2 tanh(d/delta) across each sheet (length units; 1/256, one light-gas spacing at the default N); 0 = the seed's sharp jump.",
            )
            .check(Check::FloatAtLeast(0.0)),
        );
    }

    fn particle_count(&self, params: &Params) -> Option<(f64, String)> {
        let n = params.i64("Mode", "NParticles") as f64;
        Some((
            3.0 * n * n,
            format!("Mode.NParticles = {}", params.i64("Mode", "NParticles")),
        ))
    }

    fn add_to(&self, sim: &mut Simulation) {
        sim.add_plugins(KhPlugin);
    }

    fn linear_growth_rate(&self, p: &Params) -> Option<f64> {
        let b0 = p.f64("Problem", "InitialFieldStrength");
        let (r1, r2) = (RHO_HIGH, RHO_LOW);
        let s = SHEAR * SHEAR * r1 * r2 / ((r1 + r2) * (r1 + r2)) - 2.0 * b0 * b0 / (r1 + r2);
        Some(if s > 0.0 { K * s.sqrt() } else { 0.0 })
    }

    fn compressible_growth_rate(&self, p: &Params) -> Option<f64> {
        let b0 = p.f64("Problem", "InitialFieldStrength");
        let (p0, gamma) = (p.f64("Problem", "Pressure"), p.f64("Hydro", "Gamma"));
        let layer = |rho: f64, u: f64| Layer {
            rho,
            u,
            sound_speed: (gamma * p0 / rho).sqrt(),
        };
        let layers = [layer(RHO_LOW, -0.5 * SHEAR), layer(RHO_HIGH, 0.5 * SHEAR)];
        Some(fastest_mode(layers, b0, K).map_or(0.0, |m| m.growth))
    }
}

/// The dense layer |y − ½| ≤ ¼: where ρ = ρ_h and, for a sharp jump, v_x = +½.
fn in_dense_layer(y: f64) -> bool {
    (y - 0.5).abs() <= 0.25
}

/// v_x at height y: +½ in the dense layer, −½ outside, the jumps at y = ¼ and
/// ¾ spread as tanh over `delta` (sharp for 0). A sharp vortex sheet is unstable
/// at every wavelength with a rate ∝ k: at N = 256 the modes of 2–8 spacings,
/// seeded by the particle noise, grow at Γ ≈ 70–80 and by t ≈ 0.2 hold a third
/// of the seeded mode's initial E_kin,y (README, KH). A tanh layer is stable
/// for kδ ≳ 1, so δ of one spacing stops them; the seeded k = 4π has kδ = 0.05.
fn shear_velocity(y: f64, delta: f64) -> f64 {
    if delta > 0.0 {
        0.5 * SHEAR * (((y - 0.25) / delta).tanh() - ((y - 0.75) / delta).tanh() - 1.0)
    } else if in_dense_layer(y) {
        0.5 * SHEAR
    } else {
        -0.5 * SHEAR
    }
}

struct KhPlugin;

impl Plugin for KhPlugin {
    fn build(&self, app: &mut App) {
        app.add_systems(Setup, spawn.in_set(SetupSet::Spawn));
    }
}

fn spawn(mut commands: Commands, params: Res<Params>, mut domain: ResMut<Domain>) {
    let n = params.usize("Mode", "NParticles").max(8);
    *domain = Domain::periodic_box(2, DVec3::ZERO, DVec3::new(1.0, 1.0, 0.0));
    let mass = RHO_LOW / (n * n) as f64;
    // Dense layer: √2 more particles along each axis, rows chosen for equal mass.
    let nx_h = ((2f64).sqrt() * n as f64).round() as usize;
    let ny_h = (((n * n) as f64) / nx_h as f64).round() as usize;
    let n_light = n / 4;
    let mut pos = Vec::new();
    for (y0, y1, nx, ny) in [
        (0.0, 0.25, n, n_light),
        (0.25, 0.75, nx_h, ny_h),
        (0.75, 1.0, n, n_light),
    ] {
        pos.extend(lattice::cartesian(
            2,
            [nx, ny, 1],
            DVec3::new(0.0, y0, 0.0),
            DVec3::new(1.0, y1, 0.0),
        ));
    }
    let b0 = params.f64("Problem", "InitialFieldStrength");
    let p0 = params.f64("Problem", "Pressure");
    let (amp, w) = (
        params.f64("Problem", "PerturbationAmplitude"),
        params.f64("Problem", "PerturbationWidth"),
    );
    let delta = params.f64("Problem", "ShearLayerWidth");
    let gamma = params.f64("Hydro", "Gamma");
    let eta = params.f64("Hydro", "KernelEta");
    let particles: Vec<_> = pos
        .into_iter()
        .enumerate()
        .map(|(id, x)| {
            let rho = if in_dense_layer(x.y) {
                RHO_HIGH
            } else {
                RHO_LOW
            };
            let bump = |yc: f64| (-(x.y - yc) * (x.y - yc) / (w * w)).exp();
            let vy = -amp * (K * x.x).sin() * (bump(0.75) + bump(0.25));
            let vx = shear_velocity(x.y, delta);
            let h = eta * (mass / rho).sqrt();
            let u = p0 / ((gamma - 1.0) * rho);
            (
                ParticleBundle::new(
                    id as u64,
                    mass,
                    x,
                    DVec3::new(vx, vy, 0.0),
                    u,
                    DVec3::new(b0, 0.0, 0.0),
                    h,
                ),
                InitialPressure(p0),
            )
        })
        .collect();
    commands.spawn_batch(particles);
}

#[cfg(test)]
mod tests {
    use super::shear_velocity;

    #[test]
    fn shear_profile_is_the_sharp_jump_far_from_the_sheets_and_zero_on_them() {
        for delta in [0.0, 0.004] {
            assert_eq!(shear_velocity(0.5, delta), 0.5);
            assert_eq!(shear_velocity(0.02, delta), -0.5);
            assert_eq!(shear_velocity(0.98, delta), -0.5);
        }
        assert!(shear_velocity(0.25, 0.004).abs() < 1e-12);
        assert!(shear_velocity(0.75, 0.004).abs() < 1e-12);
        // One δ into the dense layer: ½ tanh(1).
        let v = shear_velocity(0.254, 0.004);
        assert!((v - 0.5 * 1f64.tanh()).abs() < 1e-12, "{v}");
    }
}
