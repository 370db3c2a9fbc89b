//! Strong-field MHD blast wave (seed §2.2.3; Londrillo & Del Zanna 2000).
//!
//! Unit box, periodic, square lattice of `NParticles`² equal-mass particles;
//! ρ = 1, γ = 1.4, P = `PressureAmbient` (1) outside and `PressureHot` (100)
//! inside r < `Radius` (0.125) about the centre; uniform B of strength
//! `InitialFieldStrength` (10, β = 2P/B² = 0.02) at 45°. The hard case of the
//! seed: a stronger field can make the time step collapse (raise
//! `Hydro.FacSrcTermDivB` to 1 then).

use crate::Problem;
use crate::lattice;
use spmhd_engine::params::{Check, ParamSchema, ParamSpec, ParamValue::Float, ParamValue::Int};
use spmhd_engine::prelude::*;

pub struct MhdBlast;

impl Problem for MhdBlast {
    fn name(&self) -> &'static str {
        "mhd_blast"
    }

    fn summary(&self) -> &'static str {
        "strong-field MHD blast wave, beta = 0.02, 2-D periodic (seed §2.2.3)"
    }

    fn declare_params(&self, s: &mut ParamSchema) {
        s.set_default("Mode", "NParticles", Int(256))
            .set_default("Time", "TEnd", Float(0.02))
            .set_default("Hydro", "Gamma", Float(1.4));
        s.declare(
            ParamSpec::new(
                "Problem",
                "InitialFieldStrength",
                Float(10.0),
                "B0, the uniform field at 45 degrees.",
            )
            .check(Check::FloatAtLeast(0.0)),
        )
        .declare(
            ParamSpec::new(
                "Problem",
                "PressureAmbient",
                Float(1.0),
                "P0 outside the hot region.",
            )
            .check(Check::FloatAbove(0.0)),
        )
        .declare(
            ParamSpec::new(
                "Problem",
                "PressureHot",
                Float(100.0),
                "Phot inside r < Radius.",
            )
            .check(Check::FloatAbove(0.0)),
        )
        .declare(
            ParamSpec::new("Problem", "Radius", Float(0.125), "r0 of the hot region.")
                .check(Check::FloatRange(0.0, 0.5)),
        )
        .declare(
            ParamSpec::new("Problem", "Density", Float(1.0), "Uniform density.")
                .check(Check::FloatAbove(0.0)),
        );
    }

    fn particle_count(&self, params: &Params) -> Option<(f64, String)> {
        let n = params.i64("Mode", "NParticles") as f64;
        Some((
            n * n,
            format!("Mode.NParticles = {}", params.i64("Mode", "NParticles")),
        ))
    }

    fn add_to(&self, sim: &mut Simulation) {
        sim.add_plugins(BlastPlugin);
    }
}

struct BlastPlugin;

impl Plugin for BlastPlugin {
    fn build(&self, app: &mut App) {
        app.add_systems(Setup, spawn.in_set(SetupSet::Spawn));
    }
}

fn spawn(mut commands: Commands, params: Res<Params>, mut domain: ResMut<Domain>) {
    let n = params.usize("Mode", "NParticles");
    *domain = Domain::periodic_box(2, DVec3::ZERO, DVec3::new(1.0, 1.0, 0.0));
    let gamma = params.f64("Hydro", "Gamma");
    let rho = params.f64("Problem", "Density");
    let (p0, p_hot) = (
        params.f64("Problem", "PressureAmbient"),
        params.f64("Problem", "PressureHot"),
    );
    let r0 = params.f64("Problem", "Radius");
    let b = params.f64("Problem", "InitialFieldStrength") * DVec3::new(1.0, 1.0, 0.0).normalize();
    let pos = lattice::cartesian(2, [n, n, 1], DVec3::ZERO, DVec3::ONE);
    let mass = rho / pos.len() as f64;
    let h = params.f64("Hydro", "KernelEta") / n as f64;
    let centre = DVec3::new(0.5, 0.5, 0.0);
    commands.spawn_batch(pos.into_iter().enumerate().map(move |(id, x)| {
        let p = if (x - centre).length() < r0 {
            p_hot
        } else {
            p0
        };
        ParticleBundle::new(
            id as u64,
            mass,
            x,
            DVec3::ZERO,
            p / ((gamma - 1.0) * rho),
            b,
            h,
        )
    }));
}
