//! The Brio & Wu (1988, JCP 75, 400) MHD shock tube, as a 2-D periodic slab.
//!
//! Box 2 × L_y (L_y = 2 × 3/200, periodic in both directions), a square-ish
//! lattice of `NParticles` × 3`NParticles`/200 particles whose masses carry the
//! density: ρ = 1, P = 1, B_y = +1 inside 0.5 < x < 1.5 and ρ = 0.125, P = 0.1,
//! B_y = −1 outside, B_x = 0.75 everywhere, γ = 2, at rest; run to t = 0.1. The
//! tube of interest is the interface at x = 1.5 (the one at x = 0.5 is its
//! mirror image; the two fans do not meet by t = 0.1). u is set from P and
//! the SPH density on the first evaluation, so the pressure jump is exact.
//!
//! There is no closed-form solution (the slow compound wave); the summary
//! reports the plateau between the slow shock and the fast rarefaction on the
//! light side (x − 1.5 in [0.2, 0.3]), where a grid code at 4096 cells has
//! ρ 0.1170, v_x −0.240, B_y −0.9025 (Athena++, `docs/reference/athena/brio_wu`).

use crate::Problem;
use crate::lattice;
use spmhd_engine::diagnostics::SummaryExtras;
use spmhd_engine::params::{ParamSchema, ParamValue::Float, ParamValue::Int};
use spmhd_engine::prelude::*;
use spmhd_physics::eos::InitialPressure;

pub struct MhdShockTube;

/// The light-side plateau's extent, in x minus the interface's position.
const PLATEAU: (f64, f64) = (0.2, 0.3);
/// Where the tube's interface starts.
const INTERFACE: f64 = 1.5;

impl Problem for MhdShockTube {
    fn name(&self) -> &'static str {
        "mhd_shock_tube"
    }

    fn summary(&self) -> &'static str {
        "Brio-Wu MHD shock tube as a periodic 2-D slab, masses carrying the 8:1 density (Brio & Wu 1988)"
    }

    fn declare_params(&self, s: &mut ParamSchema) {
        s.set_default("Mode", "NParticles", Int(800))
            .set_default("Time", "TEnd", Float(0.1))
            .set_default("Hydro", "Gamma", Float(2.0));
    }

    fn particle_count(&self, params: &Params) -> Option<(f64, String)> {
        let (nx, ny) = lattice_size(params);
        Some(((nx * ny) as f64, format!("Mode.NParticles = {nx}")))
    }

    fn add_to(&self, sim: &mut Simulation) {
        sim.add_plugins(ShockTubePlugin);
    }
}

/// Particles along x and y: 3 rows per 200 columns (at least 4 rows).
fn lattice_size(params: &Params) -> (usize, usize) {
    let nx = params.usize("Mode", "NParticles");
    (nx, (3 * nx / 200).max(4))
}

struct ShockTubePlugin;

impl Plugin for ShockTubePlugin {
    fn build(&self, app: &mut App) {
        app.add_systems(Setup, spawn.in_set(SetupSet::Spawn))
            .add_systems(Finalize, measure_plateau);
    }
}

fn spawn(mut commands: Commands, params: Res<Params>, mut domain: ResMut<Domain>) {
    let (nx, ny) = lattice_size(&params);
    let (lx, ly) = (2.0, 2.0 * ny as f64 / nx as f64);
    *domain = Domain::periodic_box(2, DVec3::ZERO, DVec3::new(lx, ly, 0.0));
    let pos = lattice::cartesian(2, [nx, ny, 1], DVec3::ZERO, DVec3::new(lx, ly, 1.0));
    let cell = lx * ly / pos.len() as f64;
    let h = params.f64("Hydro", "KernelEta") * lx / nx as f64;
    let gamma = params.f64("Hydro", "Gamma");
    commands.spawn_batch(pos.into_iter().enumerate().map(move |(id, x)| {
        let dense = x.x > 0.5 && x.x < INTERFACE;
        let (rho, p, by) = if dense {
            (1.0, 1.0, 1.0)
        } else {
            (0.125, 0.1, -1.0)
        };
        let b = DVec3::new(0.75, by, 0.0);
        let u = p / ((gamma - 1.0) * rho);
        let bundle = ParticleBundle::new(id as u64, rho * cell, x, DVec3::ZERO, u, b, h);
        (bundle, InitialPressure(p))
    }));
}

/// Mean ρ, v_x and B_y of the particles on the light-side plateau.
fn measure_plateau(
    q: Query<(&Position, &Density, &Velocity, &MagneticField)>,
    mut extras: ResMut<SummaryExtras>,
) {
    let (mut rho, mut vx, mut by, mut n) = (0.0, 0.0, 0.0, 0usize);
    for (x, d, v, b) in &q {
        let s = x.0.x - INTERFACE;
        if s > PLATEAU.0 && s < PLATEAU.1 {
            (rho, vx, by, n) = (rho + d.0, vx + v.0.x, by + b.0.y, n + 1);
        }
    }
    if n == 0 {
        return;
    }
    let n = n as f64;
    for (key, value) in [
        ("plateau_rho", rho / n),
        ("plateau_vx", vx / n),
        ("plateau_by", by / n),
    ] {
        extras.0.insert(key.into(), value.into());
    }
}
