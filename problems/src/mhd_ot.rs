//! Orszag–Tang vortex (seed §2.2.2; Orszag & Tang 1979).
//!
//! Unit box, periodic, square lattice of `NParticles`² equal-mass particles;
//! γ = 5/3, ρ = 25/(36π), P = 5/(12π), v = (−sin 2πy, sin 2πx, 0),
//! B = (−sin 2πy, sin 4πx, 0)/√(4π). No exact solution: a demonstration of
//! shocks interacting in a magnetised flow, run to t = 0.5.
//!
//! `Problem.Dim = 3` makes it a thin periodic slab, the 3-D Orszag–Tang of
//! particle codes (and the `ot3d_slab` benchmark): a close-packed lattice of
//! `NParticles` per row, the even number of rows nearest NParticles·2/√3 and
//! `Problem.SlabLayers` layers, over the unit square × a z-extent of
//! SlabLayers·√(2/3)/NParticles (the lattice's own layer spacing); the flow
//! does not depend on z.

use crate::Problem;
use crate::lattice;
use spmhd_engine::params::{Check, ParamSchema, ParamSpec, ParamValue::Float, ParamValue::Int};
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
        s.declare(
            ParamSpec::new(
                "Problem",
                "Dim",
                Int(2),
                "Dimension: 2, or 3 for a thin periodic slab on a close-packed lattice.",
            )
            .check(Check::IntOneOf(&[2, 3], "2 or 3")),
        )
        .declare(
            ParamSpec::new(
                "Problem",
                "SlabLayers",
                Int(24),
                "Lattice layers across the slab (Dim = 3 only; even, so z is periodic).",
            )
            .check(Check::EvenIntRange(2, 1000)),
        );
    }

    fn particle_count(&self, params: &Params) -> Option<(f64, String)> {
        let nx = params.usize("Mode", "NParticles");
        let [_, ny, nz] = lattice_counts(params);
        Some(((nx * ny * nz) as f64, format!("Mode.NParticles = {nx}")))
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

/// Particles along x, y and z: the square lattice, or the slab's close packing.
fn lattice_counts(params: &Params) -> [usize; 3] {
    let n = params.usize("Mode", "NParticles");
    if params.i64("Problem", "Dim") == 2 {
        return [n, n, 1];
    }
    let rows = (n as f64 * 2.0 / 3f64.sqrt() / 2.0).round().max(1.0) as usize * 2;
    [n, rows, params.usize("Problem", "SlabLayers")]
}

fn spawn(mut commands: Commands, params: Res<Params>, mut domain: ResMut<Domain>) {
    let [nx, ny, nz] = lattice_counts(&params);
    let slab = params.i64("Problem", "Dim") == 3;
    let thickness = nz as f64 * (2.0f64 / 3.0).sqrt() / nx as f64;
    let (pos, dim, size) = if slab {
        let size = DVec3::new(1.0, 1.0, thickness);
        (lattice::close_packed(nx, ny, nz, size), 3, size)
    } else {
        let size = DVec3::new(1.0, 1.0, 0.0);
        (
            lattice::cartesian(2, [nx, ny, 1], DVec3::ZERO, DVec3::ONE),
            2,
            size,
        )
    };
    *domain = Domain::periodic_box(dim, DVec3::ZERO, size);
    let (rho, p) = (25.0 / (36.0 * PI), 5.0 / (12.0 * PI));
    let gamma = params.f64("Hydro", "Gamma");
    let u = p / ((gamma - 1.0) * rho);
    let volume = domain.measure();
    let mass = rho * volume / pos.len() as f64;
    let spacing = (volume / pos.len() as f64).powf(1.0 / dim as f64);
    let h = params.f64("Hydro", "KernelEta") * spacing;
    let b0 = 1.0 / (4.0 * PI).sqrt();
    commands.spawn_batch(pos.into_iter().enumerate().map(move |(id, x)| {
        let (sx, sy) = ((2.0 * PI * x.x).sin(), (2.0 * PI * x.y).sin());
        let v = DVec3::new(-sy, sx, 0.0);
        let b = b0 * DVec3::new(-sy, (4.0 * PI * x.x).sin(), 0.0);
        ParticleBundle::new(id as u64, mass, x, v, u, b, h)
    }));
}
