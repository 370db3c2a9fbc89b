//! A uniform periodic MHD box, optionally perturbed at random: the test bed of
//! conservation tests and the 3-D benchmark (`box3d`: 64³ with the cubic spline).
//!
//! Unit box \[0,1\]^d on a square/cubic lattice of `NParticles` per side; ρ = 1,
//! P = `Problem.Pressure`, B = B0 (cos α, sin α, 0) with α = 30°. The random
//! perturbations (fixed `Problem.Seed`) jitter positions by `PositionJitter`
//! lattice spacings and add uniform random velocities and fields of amplitude
//! `VelocityPerturbation` and `FieldPerturbation`.

use crate::Problem;
use crate::lattice;
use rand::{Rng, SeedableRng};
use spmhd_engine::params::{Check, ParamSchema, ParamSpec, ParamValue::Float, ParamValue::Int};
use spmhd_engine::prelude::*;

pub struct MhdBox;

impl Problem for MhdBox {
    fn name(&self) -> &'static str {
        "mhd_box"
    }

    fn summary(&self) -> &'static str {
        "uniform periodic MHD box in 2-D or 3-D, optionally randomly perturbed (tests, benchmarks)"
    }

    fn declare_params(&self, s: &mut ParamSchema) {
        s.set_default("Mode", "NParticles", Int(32))
            .set_default("Time", "TEnd", Float(0.1));
        s.declare(
            ParamSpec::new("Problem", "Dim", Int(2), "Dimension: 2 or 3.")
                .check(Check::IntOneOf(&[2, 3], "2 or 3")),
        )
        .declare(
            ParamSpec::new("Problem", "Pressure", Float(1.0), "Gas pressure.")
                .check(Check::FloatAbove(0.0)),
        )
        .declare(
            ParamSpec::new("Problem", "InitialFieldStrength", Float(1.0), "B0.")
                .check(Check::FloatAtLeast(0.0)),
        )
        .declare(
            ParamSpec::new(
                "Problem",
                "PositionJitter",
                Float(0.0),
                "Random displacement, in lattice spacings.",
            )
            .check(Check::FloatRange(0.0, 0.5)),
        )
        .declare(
            ParamSpec::new(
                "Problem",
                "VelocityPerturbation",
                Float(0.0),
                "Amplitude of random velocities.",
            )
            .check(Check::FloatAtLeast(0.0)),
        )
        .declare(
            ParamSpec::new(
                "Problem",
                "FieldPerturbation",
                Float(0.0),
                "Amplitude of random field components.",
            )
            .check(Check::FloatAtLeast(0.0)),
        )
        .declare(
            ParamSpec::new(
                "Problem",
                "Seed",
                Int(1),
                "Seed of the random perturbations.",
            )
            .check(Check::IntAtLeast(0)),
        );
    }

    fn particle_count(&self, params: &Params) -> Option<(f64, String)> {
        let n = params.i64("Mode", "NParticles") as f64;
        Some((
            n.powi(params.i64("Problem", "Dim") as i32),
            format!("Mode.NParticles = {}", params.i64("Mode", "NParticles")),
        ))
    }

    fn add_to(&self, sim: &mut Simulation) {
        sim.add_plugins(BoxPlugin);
    }
}

struct BoxPlugin;

impl Plugin for BoxPlugin {
    fn build(&self, app: &mut App) {
        app.add_systems(Setup, spawn.in_set(SetupSet::Spawn));
    }
}

fn spawn(mut commands: Commands, params: Res<Params>, mut domain: ResMut<Domain>) {
    let dim = params.usize("Problem", "Dim");
    let n = params.usize("Mode", "NParticles");
    *domain = Domain::periodic_box(
        dim,
        DVec3::ZERO,
        if dim == 3 {
            DVec3::ONE
        } else {
            DVec3::new(1.0, 1.0, 0.0)
        },
    );
    let spacing = 1.0 / n as f64;
    let pos = lattice::cartesian(dim, [n, n, n], DVec3::ZERO, DVec3::ONE);
    let mass = 1.0 / pos.len() as f64;
    let gamma = params.f64("Hydro", "Gamma");
    let eta = params.f64("Hydro", "KernelEta");
    let u = params.f64("Problem", "Pressure") / (gamma - 1.0);
    let b0 = params.f64("Problem", "InitialFieldStrength");
    let (jit, dv, db) = (
        params.f64("Problem", "PositionJitter"),
        params.f64("Problem", "VelocityPerturbation"),
        params.f64("Problem", "FieldPerturbation"),
    );
    let mut rng = rand_pcg::Pcg64::seed_from_u64(params.i64("Problem", "Seed") as u64);
    let mut rnd = |amp: f64| -> DVec3 {
        let mut v = DVec3::new(
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
        );
        if dim == 2 {
            v.z *= 0.0;
        }
        amp * v
    };
    let b_mean = b0 * DVec3::new(30f64.to_radians().cos(), 30f64.to_radians().sin(), 0.0);
    let h = eta * spacing;
    let dom = domain.clone();
    let particles: Vec<ParticleBundle> = pos
        .into_iter()
        .enumerate()
        .map(|(id, x)| {
            let x = dom.wrap(x + rnd(jit * spacing));
            let mut v = rnd(dv);
            let mut b = b_mean + rnd(db);
            if dim == 2 {
                // Keep the out-of-plane components too: 2.5-D MHD.
                v.z = rnd(dv).x;
                b.z = rnd(db).x;
            }
            ParticleBundle::new(id as u64, mass, x, v, u, b, h)
        })
        .collect();
    commands.spawn_batch(particles);
}
