//! Orszag–Tang vortex (seed §2.2.2; Orszag & Tang 1979).
//!
//! Unit box, periodic, square lattice of `NParticles`² equal-mass particles;
//! γ = 5/3, ρ = 25/(36π), P = 5/(12π), v = (−sin 2πy, sin 2πx, 0),
//! B = (−sin 2πy, sin 4πx, 0)/√(4π). No exact solution: a demonstration of
//! shocks interacting in a magnetised flow, run to t = 0.5.

use crate::Problem;
use crate::lattice;
use spmhd_engine::params::{ParamSchema, ParamValue::Float, ParamValue::Int};
use spmhd_engine::prelude::*;
use std::f64::consts::PI;

pub struct MhdOt;

impl Problem for MhdOt {
    fn name(&self) -> &'static str {
        "mhd_ot"
    }

    fn summary(&self) -> &'static str {
        "Orszag–Tang vortex, 2-D periodic (seed §2.2.2)"
    }

    fn declare_params(&self, s: &mut ParamSchema) {
        s.set_default("Mode", "NParticles", Int(256))
            .set_default("Time", "TEnd", Float(0.5))
            .set_default("Hydro", "Gamma", Float(5.0 / 3.0));
    }

    fn particle_count(&self, params: &Params) -> Option<(f64, String)> {
        let n = params.i64("Mode", "NParticles") as f64;
        Some((
            n * n,
            format!("Mode.NParticles = {}", params.i64("Mode", "NParticles")),
        ))
    }

    fn add_to(&self, sim: &mut Simulation) {
        sim.add_plugins(OtPlugin);
    }
}

struct OtPlugin;

impl Plugin for OtPlugin {
    fn build(&self, app: &mut App) {
        app.add_systems(Setup, spawn.in_set(SetupSet::Spawn));
    }
}

fn spawn(mut commands: Commands, params: Res<Params>, mut domain: ResMut<Domain>) {
    let n = params.usize("Mode", "NParticles");
    *domain = Domain::periodic_box(2, DVec3::ZERO, DVec3::new(1.0, 1.0, 0.0));
    let (rho, p) = (25.0 / (36.0 * PI), 5.0 / (12.0 * PI));
    let gamma = params.f64("Hydro", "Gamma");
    let u = p / ((gamma - 1.0) * rho);
    let pos = lattice::cartesian(2, [n, n, 1], DVec3::ZERO, DVec3::ONE);
    let mass = rho / pos.len() as f64;
    let h = params.f64("Hydro", "KernelEta") / n as f64;
    let b0 = 1.0 / (4.0 * PI).sqrt();
    commands.spawn_batch(pos.into_iter().enumerate().map(move |(id, x)| {
        let (sx, sy) = ((2.0 * PI * x.x).sin(), (2.0 * PI * x.y).sin());
        let v = DVec3::new(-sy, sx, 0.0);
        let b = b0 * DVec3::new(-sy, (4.0 * PI * x.x).sin(), 0.0);
        ParticleBundle::new(id as u64, mass, x, v, u, b, h)
    }));
}
