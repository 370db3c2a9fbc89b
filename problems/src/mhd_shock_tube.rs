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

/// Mean ρ, v_x and B_y of the particles on the light-side plateau, and the
/// v_x and B_y that the fast rarefaction from the light initial state has at
/// that ρ (`plateau_vx_fan`, `plateau_by_fan`): where the measured v_x agrees
/// with it, the plateau's v_x error is its density error, amplified.
fn measure_plateau(
    q: Query<(&Position, &Density, &Velocity, &MagneticField)>,
    params: Res<Params>,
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
    let fan = fast_rarefaction(params.f64("Hydro", "Gamma"), LIGHT, rho / n);
    for (key, value) in [
        ("plateau_rho", rho / n),
        ("plateau_vx", vx / n),
        ("plateau_by", by / n),
        ("plateau_vx_fan", fan.vx),
        ("plateau_by_fan", fan.by),
    ] {
        extras.0.insert(key.into(), value.into());
    }
}

/// A coplanar 1-D MHD state (B_x = 0.75 throughout).
#[derive(Clone, Copy, Debug)]
struct State {
    rho: f64,
    vx: f64,
    vy: f64,
    by: f64,
    p: f64,
}

/// The light gas at rest, ahead of the fast rarefaction.
const LIGHT: State = State {
    rho: 0.125,
    vx: 0.0,
    vy: 0.0,
    by: -1.0,
    p: 0.1,
};
const BX: f64 = 0.75;

/// The state behind a right-facing fast rarefaction from `ahead`, where the
/// density has fallen to `rho`: the fast simple wave's ODEs in ρ (isentropic;
/// e.g. Jeffrey & Taniuti 1964), dv_x = c_f dρ/ρ, dB_y = B_y c_f² dρ/(ρ(c_f² −
/// a_x²)), dv_y = −B_x dB_y/(ρ c_f), dP = c_s² dρ, integrated by RK4.
fn fast_rarefaction(gamma: f64, ahead: State, rho: f64) -> State {
    // y = (v_x, v_y, B_y, P) as functions of ρ.
    let slope = |r: f64, [_, _, by, p]: [f64; 4]| {
        let (cs2, ax2) = (gamma * p / r, BX * BX / r);
        let a2 = ax2 + by * by / r;
        let cf2 = 0.5 * (cs2 + a2 + ((cs2 + a2).powi(2) - 4.0 * cs2 * ax2).sqrt());
        let cf = cf2.sqrt();
        let dby = by * cf2 / (r * (cf2 - ax2));
        [cf / r, -BX * dby / (r * cf), dby, cs2]
    };
    let at =
        |y: [f64; 4], k: [f64; 4], h: f64| -> [f64; 4] { std::array::from_fn(|n| y[n] + h * k[n]) };
    let steps = 400;
    let h = (rho - ahead.rho) / steps as f64;
    let mut y = [ahead.vx, ahead.vy, ahead.by, ahead.p];
    for s in 0..steps {
        let r = ahead.rho + s as f64 * h;
        let k1 = slope(r, y);
        let k2 = slope(r + 0.5 * h, at(y, k1, 0.5 * h));
        let k3 = slope(r + 0.5 * h, at(y, k2, 0.5 * h));
        let k4 = slope(r + h, at(y, k3, h));
        y = std::array::from_fn(|n| y[n] + h / 6.0 * (k1[n] + 2.0 * k2[n] + 2.0 * k3[n] + k4[n]));
    }
    let [vx, vy, by, p] = y;
    State { rho, vx, vy, by, p }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The fan through the grid code's plateau density gives its v_x and B_y
    /// (Athena++ at 4096 cells: ρ 0.1170, v_x −0.2397, B_y −0.9025).
    #[test]
    fn the_fast_rarefaction_reaches_the_grid_codes_plateau() {
        let s = fast_rarefaction(2.0, LIGHT, 0.1170);
        assert!((s.rho - 0.1170).abs() < 1e-12, "ρ {}", s.rho);
        assert!((s.vx + 0.2397).abs() < 5e-4, "v_x {}", s.vx);
        assert!((s.by + 0.9025).abs() < 5e-4, "B_y {}", s.by);
        // A density 1% lower moves v_x by about 15%.
        let low = fast_rarefaction(2.0, LIGHT, 0.99 * 0.1170);
        assert!(((low.vx - s.vx) / s.vx - 0.15).abs() < 0.02, "{}", low.vx);
    }
}
