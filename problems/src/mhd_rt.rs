//! MHD Rayleigh–Taylor instability (seed §2.2.5).
//!
//! Box 1/4 × 1, periodic in x, walls at y = 0 and 1, gravity g = 0.5 along −y.
//! Heavy gas (ρ_h = 2 at the interface) above light gas (ρ_l = 1) at y = 1/2;
//! each layer isentropic, P = K_i ρ^γ with P0 = 10/7 at the interface, in
//! hydrostatic equilibrium: ρ(y) = ρ_i [1 − ((γ−1)/γ) g ρ_i (y − 1/2)/P0]^{1/(γ−1)}.
//! γ = 1.4, B = (B0, 0, 0), and the seed's eq. 2.8 perturbation
//! v_y = (δv/4)(1 + cos(2πx/L_x))(1 + cos(π(y − 1/2)/ΔL)) for |y − 1/2| ≤ ΔL.
//!
//! A regular square lattice (`NParticles` along y, a quarter of that along x)
//! with masses m = ρ(y) Δ². The walls are six rows of frozen particles beyond
//! y = 0 and y = 1 that continue the hydrostatic profile; every particle's u is
//! set from the hydrostatic pressure and its SPH density (`InitialPressure`).
//!
//! Linear theory (seed eq. 2.7): Γ² = gk ((ρ_h − ρ_l)/(ρ_h + ρ_l) − 2B0²k/(g(ρ_h + ρ_l))),
//! k = 2π/L_x; stable for B0 ≥ 0.0997.

use crate::Problem;
use crate::lattice;
use spmhd_engine::kernels::KernelKind;
use spmhd_engine::params::{
    Check, ParamSchema, ParamSpec, ParamValue::Bool, ParamValue::Float, ParamValue::Int,
};
use spmhd_engine::prelude::*;
use spmhd_physics::gravity::ConstantGravityPlugin;
use std::f64::consts::PI;

pub struct MhdRt;

const LX: f64 = 0.25;
/// Frozen rows at each wall: at least 8, and enough to fill the kernel support
/// of the first fluid rows with a 25% margin for h growing near the walls.
fn wall_rows(params: &Params) -> usize {
    let radius = KernelKind::from_number(params.i64("Hydro", "SelectKernelType"))
        .map_or(3.0, |k| k.radius());
    let eta = params.f64("Hydro", "KernelEta");
    ((1.25 * radius * eta).ceil() as usize + 1).max(8)
}

impl Problem for MhdRt {
    fn name(&self) -> &'static str {
        "mhd_rt"
    }

    fn summary(&self) -> &'static str {
        "MHD Rayleigh-Taylor instability, gravity, walls in y (seed §2.2.5)"
    }

    fn declare_params(&self, s: &mut ParamSchema) {
        s.set_default("Mode", "NParticles", Int(160))
            .set_default("Time", "TEnd", Float(5.0))
            .set_default("IO", "OutputFileNumber", Int(25))
            .set_default("Hydro", "Gamma", Float(1.4))
            // Slow buoyant / shear flow: without it the pair Riemann problems damp the mode at the sound speed.
            .set_default("Hydro", "LowMachCorrection", Bool(true))
            // More neighbours (Gaussian, ~90): a quieter interface. Measured at N = 160, B0 = 0:
            // E_kin_y(t = 3) / Athena++ 0.35, 0.42, 0.67 for eta = 1.2, 1.5, 1.8.
            .set_default("Hydro", "KernelEta", Float(1.8));
        s.declare(
            ParamSpec::new(
                "Problem",
                "InitialFieldStrength",
                Float(0.05),
                "B0 along x; growth is suppressed for B0 >= 0.0997.",
            )
            .check(Check::FloatAtLeast(0.0)),
        )
        .declare(
            ParamSpec::new("Problem", "Gravity", Float(0.5), "g, along -y.")
                .check(Check::FloatAtLeast(0.0)),
        )
        .declare(
            ParamSpec::new(
                "Problem",
                "DensityHeavy",
                Float(2.0),
                "rho_h just above the interface.",
            )
            .check(Check::FloatAbove(0.0)),
        )
        .declare(
            ParamSpec::new(
                "Problem",
                "DensityLight",
                Float(1.0),
                "rho_l just below the interface.",
            )
            .check(Check::FloatAbove(0.0)),
        )
        .declare(
            ParamSpec::new(
                "Problem",
                "PressureInterface",
                Float(10.0 / 7.0),
                "P0 at y = 1/2.",
            )
            .check(Check::FloatAbove(0.0)),
        )
        .declare(
            ParamSpec::new(
                "Problem",
                "PerturbationVelocity",
                Float(0.1),
                "delta v of eq. 2.8 (0: the equilibrium alone).",
            )
            .check(Check::FloatAtLeast(0.0)),
        )
        .declare(
            ParamSpec::new(
                "Problem",
                "PerturbationWidth",
                Float(0.2),
                "Delta L of eq. 2.8.",
            )
            .check(Check::FloatRange(1e-3, 0.5)),
        );
    }

    fn particle_count(&self, params: &Params) -> Option<(f64, String)> {
        let n = params.i64("Mode", "NParticles") as f64;
        Some((
            0.25 * n * n + 3.0 * n,
            format!("Mode.NParticles = {}", params.i64("Mode", "NParticles")),
        ))
    }

    fn add_to(&self, sim: &mut Simulation) {
        let g = sim.world().resource::<Params>().f64("Problem", "Gravity");
        sim.add_plugins((
            RtPlugin,
            ConstantGravityPlugin {
                g: DVec3::new(0.0, -g, 0.0),
            },
        ));
    }

    fn linear_growth_rate(&self, p: &Params) -> Option<f64> {
        let b0 = p.f64("Problem", "InitialFieldStrength");
        let g = p.f64("Problem", "Gravity");
        let (rh, rl) = (
            p.f64("Problem", "DensityHeavy"),
            p.f64("Problem", "DensityLight"),
        );
        let k = 2.0 * PI / LX;
        let g2 = g * k * ((rh - rl) / (rh + rl) - 2.0 * b0 * b0 * k / (g * (rh + rl)));
        Some(if g2 > 0.0 { g2.sqrt() } else { 0.0 })
    }
}

/// The hydrostatic isentropic layers.
#[derive(Clone, Copy)]
struct Atmosphere {
    gamma: f64,
    g: f64,
    p0: f64,
    rho_heavy: f64,
    rho_light: f64,
}

impl Atmosphere {
    /// (ρ, P) at height y.
    fn at(&self, y: f64) -> (f64, f64) {
        let rho_i = if y > 0.5 {
            self.rho_heavy
        } else {
            self.rho_light
        };
        let base = 1.0 - (self.gamma - 1.0) / self.gamma * self.g * rho_i * (y - 0.5) / self.p0;
        (
            rho_i * base.powf(1.0 / (self.gamma - 1.0)),
            self.p0 * base.powf(self.gamma / (self.gamma - 1.0)),
        )
    }
}

struct RtPlugin;

impl Plugin for RtPlugin {
    fn build(&self, app: &mut App) {
        app.add_systems(Setup, spawn.in_set(SetupSet::Spawn));
    }
}

fn spawn(mut commands: Commands, params: Res<Params>, mut domain: ResMut<Domain>) {
    let ny = params.usize("Mode", "NParticles").max(8);
    let nx = (ny / 4).max(2);
    let d = 1.0 / ny as f64;
    *domain = Domain {
        dim: 2,
        lo: DVec3::ZERO,
        hi: DVec3::new(LX, 1.0, 0.0),
        periodic: [true, false, false],
    };
    let atm = Atmosphere {
        gamma: params.f64("Hydro", "Gamma"),
        g: params.f64("Problem", "Gravity"),
        p0: params.f64("Problem", "PressureInterface"),
        rho_heavy: params.f64("Problem", "DensityHeavy"),
        rho_light: params.f64("Problem", "DensityLight"),
    };
    let (dv, dl) = (
        params.f64("Problem", "PerturbationVelocity"),
        params.f64("Problem", "PerturbationWidth"),
    );
    let b = DVec3::new(params.f64("Problem", "InitialFieldStrength"), 0.0, 0.0);
    let eta = params.f64("Hydro", "KernelEta");
    let fluid = lattice::cartesian(2, [nx, ny, 1], DVec3::ZERO, DVec3::new(LX, 1.0, 0.0));
    let wall_rows =
        (0..wall_rows(&params)).flat_map(|j| [-(j as f64 + 0.5) * d, 1.0 + (j as f64 + 0.5) * d]);
    let walls: Vec<DVec3> = wall_rows
        .flat_map(|y| (0..nx).map(move |i| DVec3::new((i as f64 + 0.5) * LX / nx as f64, y, 0.0)))
        .collect();
    let particle = |id: usize, x: DVec3, v: DVec3| {
        let (rho, p) = atm.at(x.y);
        let m = rho * (LX / nx as f64) * d;
        let u = p / ((atm.gamma - 1.0) * rho);
        ParticleBundle::new(id as u64, m, x, v, u, b, eta * d)
    };
    let mut id = 0;
    let fluid_particles: Vec<_> = fluid
        .into_iter()
        .map(|x| {
            let vy = if (x.y - 0.5).abs() <= dl {
                0.25 * dv
                    * (1.0 + (2.0 * PI * x.x / LX).cos())
                    * (1.0 + (PI * (x.y - 0.5) / dl).cos())
            } else {
                0.0
            };
            id += 1;
            particle(id - 1, x, DVec3::new(0.0, vy, 0.0))
        })
        .collect();
    let wall_particles: Vec<_> = walls
        .into_iter()
        .map(|x| {
            id += 1;
            (particle(id - 1, x, DVec3::ZERO), Frozen)
        })
        .collect();
    commands.spawn_batch(fluid_particles);
    commands.spawn_batch(wall_particles);
}
