//! Circularly polarised Alfvén wave (seed §2.2.1; Tóth 2000).
//!
//! Box (1/cos θ) × (1/sin θ) = 2/√3 × 2 for θ = 30°, periodic; triangular lattice
//! with `NParticles` along x and about 2× as many rows; ρ0 = 1, P0 = 0.1, γ = 5/3,
//! B0 = 1 along ξ = x cos θ + y sin θ, amplitude A = 0.1, k = 2π (one wavelength
//! per box period along ξ), travelling at c_A = B0/√ρ0: t = 1 is one period.
//!
//! Exact solution, with φ = k(ξ − c_A t):
//! B = B0 ξ̂ + A sin φ η̂ + A cos φ ẑ,  v = −A sin φ η̂ − A cos φ ẑ.
//! The summary adds `l1_error_bz` and `l1_error_vz`: mean |Bz − Bz_exact(ξ_i, t)|
//! (and vz) over particles at the end.

use crate::Problem;
use crate::lattice;
use spmhd_engine::params::{Check, ParamSchema, ParamSpec, ParamValue::Float, ParamValue::Int};
use spmhd_engine::prelude::*;
use std::f64::consts::PI;

pub struct MhdAlfven;

impl Problem for MhdAlfven {
    fn name(&self) -> &'static str {
        "mhd_alfven"
    }

    fn summary(&self) -> &'static str {
        "circularly polarised Alfvén wave, 2-D periodic, exact solution (seed §2.2.1)"
    }

    fn declare_params(&self, s: &mut ParamSchema) {
        s.set_default("Mode", "NParticles", Int(64))
            .set_default("Time", "TEnd", Float(1.0))
            .set_default("Hydro", "Gamma", Float(5.0 / 3.0));
        s.declare(ParamSpec::new("Problem", "InitialFieldStrength", Float(1.0), "B0, the uniform field along xi.").check(Check::FloatAbove(0.0)))
            .declare(ParamSpec::new("Problem", "Amplitude", Float(0.1), "A, the wave amplitude of B and v.").check(Check::FloatAtLeast(0.0)))
            .declare(
                ParamSpec::new("Problem", "AngleDeg", Float(30.0), "theta, angle of xi to the x axis in degrees; the box is 1/cos(theta) x 1/sin(theta).")
                    .check(Check::FloatRange(5.0, 85.0)),
            )
            .declare(ParamSpec::new("Problem", "Density", Float(1.0), "rho0.").check(Check::FloatAbove(0.0)))
            .declare(ParamSpec::new("Problem", "Pressure", Float(0.1), "P0.").check(Check::FloatAbove(0.0)));
    }

    fn particle_count(&self, params: &Params) -> Option<(f64, String)> {
        let n = params.i64("Mode", "NParticles") as f64;
        Some((
            4.0 * n * n,
            format!("Mode.NParticles = {}", params.i64("Mode", "NParticles")),
        ))
    }

    fn add_to(&self, sim: &mut Simulation) {
        sim.add_plugins(AlfvenPlugin);
    }

    fn error_key(&self) -> Option<&'static str> {
        Some("l1_error_bz")
    }
}

/// The wave's parameters, kept for the error measurement.
#[derive(Resource, Clone, Copy, Debug)]
pub struct AlfvenWave {
    pub b0: f64,
    pub amplitude: f64,
    pub theta: f64,
    pub k: f64,
    pub rho0: f64,
}

impl AlfvenWave {
    fn from_params(p: &Params) -> Self {
        AlfvenWave {
            b0: p.f64("Problem", "InitialFieldStrength"),
            amplitude: p.f64("Problem", "Amplitude"),
            theta: p.f64("Problem", "AngleDeg").to_radians(),
            k: 2.0 * PI,
            rho0: p.f64("Problem", "Density"),
        }
    }

    pub fn speed(&self) -> f64 {
        self.b0 / self.rho0.sqrt()
    }

    fn phase(&self, x: DVec3, t: f64) -> f64 {
        let xi = x.x * self.theta.cos() + x.y * self.theta.sin();
        self.k * (xi - self.speed() * t)
    }

    /// Exact (v, B) at position x and time t.
    pub fn exact(&self, x: DVec3, t: f64) -> (DVec3, DVec3) {
        let (s, c) = self.phase(x, t).sin_cos();
        let (st, ct) = self.theta.sin_cos();
        let a = self.amplitude;
        let b = DVec3::new(self.b0 * ct - a * s * st, self.b0 * st + a * s * ct, a * c);
        let v = DVec3::new(a * s * st, -a * s * ct, -a * c);
        (v, b)
    }

    pub fn box_size(&self) -> DVec3 {
        DVec3::new(1.0 / self.theta.cos(), 1.0 / self.theta.sin(), 0.0)
    }
}

struct AlfvenPlugin;

impl Plugin for AlfvenPlugin {
    fn build(&self, app: &mut App) {
        let wave = AlfvenWave::from_params(app.world().resource::<Params>());
        app.insert_resource(wave)
            .add_systems(Setup, spawn.in_set(SetupSet::Spawn))
            .add_systems(Finalize, measure_errors);
    }
}

fn spawn(
    mut commands: Commands,
    params: Res<Params>,
    wave: Res<AlfvenWave>,
    mut domain: ResMut<Domain>,
) {
    let l = wave.box_size();
    let nx = params.usize("Mode", "NParticles");
    // Rows of an equilateral lattice are √3/2 spacings apart; keep their number even.
    let dx = l.x / nx as f64;
    let ny = (2.0 * (l.y / (dx * 3f64.sqrt() / 2.0) / 2.0).round()).max(2.0) as usize;
    *domain = Domain::periodic_box(2, DVec3::ZERO, l);
    let gamma = params.f64("Hydro", "Gamma");
    let eta = params.f64("Hydro", "KernelEta");
    let p0 = params.f64("Problem", "Pressure");
    let pos = lattice::triangular(nx, ny, l.x, l.y);
    let mass = wave.rho0 * l.x * l.y / pos.len() as f64;
    let h = eta * (mass / wave.rho0).sqrt();
    let u = p0 / ((gamma - 1.0) * wave.rho0);
    let wave = *wave;
    commands.spawn_batch(pos.into_iter().enumerate().map(move |(id, x)| {
        let (v, b) = wave.exact(x, 0.0);
        ParticleBundle::new(id as u64, mass, x, v, u, b, h)
    }));
}

fn measure_errors(
    q: Query<(&Position, &Velocity, &MagneticField)>,
    wave: Res<AlfvenWave>,
    clock: Res<SimClock>,
    mut extras: ResMut<SummaryExtras>,
) {
    let (mut eb, mut ev, mut n) = (0.0, 0.0, 0usize);
    for (x, v, b) in &q {
        let (ve, be) = wave.exact(x.0, clock.t);
        eb += (b.0.z - be.z).abs();
        ev += (v.0.z - ve.z).abs();
        n += 1;
    }
    extras
        .0
        .insert("l1_error_bz".into(), (eb / n as f64).into());
    extras
        .0
        .insert("l1_error_vz".into(), (ev / n as f64).into());
}
