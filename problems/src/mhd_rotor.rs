//! The MHD rotor (Balsara & Spicer 1999, JCP 149, 270; the "first rotor
//! problem" of Tóth 2000, JCP 161, 605, §6.3.3).
//!
//! Unit box, periodic, square lattice of `NParticles`² particles whose masses
//! carry the density: ρ = `DensityInside` (10) within r < `Radius` (0.1) of the
//! centre, rotating rigidly with v = ω (−(y − ½), x − ½), ω = `AngularVelocity`
//! (20, so the rim moves at 2), and ρ = 1 at rest outside, with Tóth's linear
//! taper of ρ and v between r = 0.1 and `TaperRadius` (0.115; 0 for a sharp
//! edge, whose rim breaks into knots: the shear and the deceleration of the
//! dense rim grow from particle-scale seeds, while a disc at rest with the
//! same sharp edge stays in equilibrium to round-off);
//! P = `Pressure` (1) everywhere, γ = 1.4, B = (`InitialFieldStrength`,
//! 0, 0) with the default 5/√(4π) (in units where the magnetic pressure is
//! B²/2). Run to t = 0.15, when torsional Alfvén waves have spun the ambient gas
//! up and the dense disc has been squeezed into an oblate ring.
//! No exact solution: compared with itself at higher resolution and with grid
//! codes' figures.

use crate::Problem;
use crate::lattice;
use spmhd_engine::params::{Check, ParamSchema, ParamSpec, ParamValue::Float, ParamValue::Int};
use spmhd_engine::prelude::*;
use std::f64::consts::PI;

pub struct MhdRotor;

impl Problem for MhdRotor {
    fn name(&self) -> &'static str {
        "mhd_rotor"
    }

    fn summary(&self) -> &'static str {
        "MHD rotor, a dense spinning disc in a magnetised gas, 2-D periodic (Balsara & Spicer 1999)"
    }

    fn declare_params(&self, s: &mut ParamSchema) {
        s.set_default("Mode", "NParticles", Int(256))
            .set_default("Time", "TEnd", Float(0.15))
            .set_default("Hydro", "Gamma", Float(1.4));
        s.declare(
            ParamSpec::new(
                "Problem",
                "InitialFieldStrength",
                Float(5.0 / (4.0 * PI).sqrt()),
                "B_x of the uniform initial field (5/sqrt(4 pi): Balsara & Spicer's B_x = 5 in Gaussian units).",
            )
            .check(Check::FloatAtLeast(0.0)),
        )
        .declare(
            ParamSpec::new(
                "Problem",
                "DensityInside",
                Float(10.0),
                "Density of the rotating disc (1 outside).",
            )
            .check(Check::FloatAbove(0.0)),
        )
        .declare(
            ParamSpec::new("Problem", "Radius", Float(0.1), "Radius of the disc.")
                .check(Check::FloatAboveAtMost(0.0, 0.5)),
        )
        .declare(
            ParamSpec::new(
                "Problem",
                "AngularVelocity",
                Float(20.0),
                "omega of the disc's rigid rotation (rim speed omega * Radius).",
            )
            .check(Check::FloatAtLeast(0.0)),
        )
        .declare(
            ParamSpec::new("Problem", "Pressure", Float(1.0), "Uniform initial pressure.")
                .check(Check::FloatAbove(0.0)),
        )
        .declare(
            ParamSpec::new(
                "Problem",
                "TaperRadius",
                Float(0.115),
                "Outer radius r1 of Toth's (2000) taper: between Radius and r1 the density and the rotation fall linearly to the ambient gas's, f = (r1 - r)/(r1 - Radius), rho = 1 + (DensityInside - 1) f, v = f omega (-(y - 1/2), x - 1/2) (his 0.115); 0 = the sharp edge.",
            )
            .check(Check::FloatAtLeast(0.0)),
        );
    }

    fn particle_count(&self, params: &Params) -> Option<(f64, String)> {
        let n = params.i64("Mode", "NParticles");
        Some(((n * n) as f64, format!("Mode.NParticles = {n}")))
    }

    fn add_to(&self, sim: &mut Simulation) {
        sim.add_plugins(RotorPlugin);
    }
}

struct RotorPlugin;

impl Plugin for RotorPlugin {
    fn build(&self, app: &mut App) {
        app.add_systems(Setup, spawn.in_set(SetupSet::Spawn));
    }
}

fn spawn(mut commands: Commands, params: Res<Params>, mut domain: ResMut<Domain>) {
    let n = params.usize("Mode", "NParticles");
    *domain = Domain::periodic_box(2, DVec3::ZERO, DVec3::new(1.0, 1.0, 0.0));
    let gamma = params.f64("Hydro", "Gamma");
    let rho_in = params.f64("Problem", "DensityInside");
    let r0 = params.f64("Problem", "Radius");
    let omega = params.f64("Problem", "AngularVelocity");
    let p = params.f64("Problem", "Pressure");
    let b = DVec3::new(params.f64("Problem", "InitialFieldStrength"), 0.0, 0.0);
    let pos = lattice::cartesian(2, [n, n, 1], DVec3::ZERO, DVec3::ONE);
    // Each particle stands for one lattice cell: its mass is ρ times the cell area.
    let cell = 1.0 / pos.len() as f64;
    let h = params.f64("Hydro", "KernelEta") / n as f64;
    let centre = DVec3::new(0.5, 0.5, 0.0);
    let r1 = params.f64("Problem", "TaperRadius");
    if r1 != 0.0 && r1 <= r0 {
        commands.insert_resource(SetupError(format!(
            "Problem.TaperRadius = {r1}: the taper runs from Radius = {r0} outwards, so it must be \
             larger than Radius (Toth's is 0.115 for Radius 0.1), or 0 for a sharp edge"
        )));
        return;
    }
    // Toth's taper: the share f of the disc's density excess and rotation.
    let share = move |r: f64| {
        if r < r0 {
            1.0
        } else if r < r1 {
            (r1 - r) / (r1 - r0)
        } else {
            0.0
        }
    };
    commands.spawn_batch(pos.into_iter().enumerate().map(move |(id, x)| {
        let d = x - centre;
        let f = share(d.length());
        let spin = omega * DVec3::new(-d.y, d.x, 0.0);
        let (rho, v) = if f == 1.0 {
            (rho_in, spin)
        } else if f > 0.0 {
            (1.0 + (rho_in - 1.0) * f, f * spin)
        } else {
            (1.0, DVec3::ZERO)
        };
        ParticleBundle::new(id as u64, rho * cell, x, v, p / ((gamma - 1.0) * rho), b, h)
    }));
}
