//! Self-gravity and the collapse problem (seed §2.2.6): free fall of a
//! pressure-free sphere against the exact solution.

use spmhd_engine::prelude::*;
use spmhd_problems::glass;
use spmhd_tests::initialised;
use std::path::PathBuf;

/// A glass sphere of about `n` particles in a temporary file (the cache of
/// `COUNT_sphere.bin` names is not touched).
fn glass_file(n: usize, tag: &str) -> PathBuf {
    glass_file_to(n, tag, 0.0075, 1000)
}

/// The same, relaxed to `tolerance` (at most `steps` steps).
fn glass_file_to(n: usize, tag: &str, tolerance: f64, steps: usize) -> PathBuf {
    let path =
        std::env::temp_dir().join(format!("spmhd_test_glass_{tag}_{}.npz", std::process::id()));
    let g = glass::make_glass_sphere(n, 11, tolerance, steps, |_, _| true);
    glass::write_npz(&g, &path).unwrap();
    path
}

/// Mass-weighted rms distance from the cloud's centre.
fn rms_radius(sim: &mut Simulation, centre: DVec3) -> f64 {
    let world = sim.world_mut();
    let mut q = world.query::<(&Mass, &Position)>();
    let (mut m, mut s) = (0.0, 0.0);
    for (mi, x) in q.iter(world) {
        m += mi.0;
        s += mi.0 * (x.0 - centre).length_squared();
    }
    (s / m).sqrt()
}

/// A uniform sphere without pressure contracts homologously along the
/// cycloid r = R cos²η, t = t_ff (η + ½ sin 2η)/(π/2) (t_ff = √(3π/32) for
/// G = ρ0 = 1): it reaches r = R/5 at t = 0.9594 t_ff.
#[test]
fn a_pressure_free_sphere_reaches_a_fifth_of_its_radius_on_the_cycloid() {
    let file = glass_file(4000, "freefall");
    let ic = format!("Mode.ICFFile={}", file.display());
    // α = 1e-4: thermal energy 1e-4 of the gravitational one.
    let mut sim = initialised(
        "mhd_collapse",
        &[
            &ic,
            "Problem.Eth2Egrv=1e-4",
            "Problem.Erot2Egrv=0",
            "Problem.Emag2Egrv=0",
        ],
    );
    let cloud = *sim
        .world()
        .resource::<spmhd_problems::mhd_collapse::Cloud>();
    let r0 = rms_radius(&mut sim, cloud.centre);
    let eta = (0.2f64).sqrt().acos();
    let t_exact = cloud.t_ff * (eta + 0.5 * (2.0 * eta).sin()) / std::f64::consts::FRAC_PI_2;
    let (mut t_prev, mut ratio_prev) = (0.0, 1.0);
    let t_cross = loop {
        let t = sim.world().resource::<SimClock>().t;
        assert!(t < 1.2 * t_exact, "no collapse to R/5 by t = {t}");
        let dt = sim.world().resource::<TimestepLimit>().get();
        sim.step(dt);
        let t = t + dt;
        let ratio = rms_radius(&mut sim, cloud.centre) / r0;
        if ratio <= 0.2 {
            break t_prev + (t - t_prev) * (ratio_prev - 0.2) / (ratio_prev - ratio);
        }
        (t_prev, ratio_prev) = (t, ratio);
    };
    let _ = std::fs::remove_file(&file);
    let err = t_cross / t_exact - 1.0;
    eprintln!("r_rms = R/5 at t = {t_cross:.5} against {t_exact:.5} (relative {err:.2e})");
    assert!(
        err.abs() < 0.02,
        "t = {t_cross} against the cycloid's {t_exact}"
    );
}

/// The seed's cloud at 2e4 particles, with the rotation of the seed's listed
/// Ω0 = 2.2e-13 s⁻¹ (β ≈ 0.01; at β = 0.4 rotation holds the centre near 14 ρ0):
/// the centre reaches 10³ ρ0 before 1.1 t_ff, with the octree neighbour search,
/// individual time steps and the barotropic EOS (measured: t = 0.529 = 0.975 t_ff,
/// 197 steps, on a glass of 0.75%).
#[test]
fn a_small_collapse_reaches_a_thousand_times_the_initial_density() {
    let file = glass_file_to(20_000, "core", 0.02, 400);
    let ic = format!("Mode.ICFFile={}", file.display());
    let mut sim = initialised("mhd_collapse", &[&ic, "Problem.Erot2Egrv=0.01"]);
    let _ = std::fs::remove_file(&file);
    let t_ff = (3.0 * std::f64::consts::PI / 32.0).sqrt();
    let rho_max = |sim: &Simulation| {
        let r = sim.world().resource::<EnergyReport>();
        r.diagnostics.iter().find(|d| d.0 == "rho_max").unwrap().1
    };
    let mut steps = 0;
    while rho_max(&sim) < 1e3 {
        let t = sim.world().resource::<SimClock>().t;
        assert!(t < 1.1 * t_ff, "rho_max = {} at t = {t}", rho_max(&sim));
        let dt = sim.world().resource::<TimestepLimit>().get();
        sim.step(dt);
        steps += 1;
        assert_eq!(sim.world().resource::<EnergyReport>().n_negative, 0);
    }
    let t = sim.world().resource::<SimClock>().t;
    eprintln!(
        "rho_max = {:.0} rho0 at t = {t:.4} = {:.3} t_ff after {steps} steps",
        rho_max(&sim),
        t / t_ff
    );
}

/// An n = 1 polytrope (γ = 2, P = Kρ², K = 2R²/π for G = 1) of unit mass and
/// radius: ρ = (π/4) sin(x)/x with x = πr/R, M(<r) = (sin x − x cos x)/π.
/// Made by stretching a glass sphere radially so that each particle keeps its
/// mass fraction.
struct Polytrope {
    glass: Vec<DVec3>,
}

impl Plugin for Polytrope {
    fn build(&self, app: &mut App) {
        let glass = self.glass.clone();
        let spawn =
            move |mut commands: Commands, params: Res<Params>, mut domain: ResMut<Domain>| {
                *domain = Domain {
                    dim: 3,
                    lo: DVec3::splat(-3.0),
                    hi: DVec3::splat(3.0),
                    periodic: [false; 3],
                };
                let pi = std::f64::consts::PI;
                let k = 2.0 / pi;
                let m = 1.0 / glass.len() as f64;
                let eta = params.f64("Hydro", "KernelEta");
                let particles: Vec<_> = glass
                    .iter()
                    .enumerate()
                    .map(|(id, &y)| {
                        let f = y.length().powi(3);
                        // Solve (sin x − x cos x)/π = f for x in (0, π] by bisection.
                        let (mut lo, mut hi) = (0.0, pi);
                        for _ in 0..60 {
                            let x = 0.5 * (lo + hi);
                            if (x.sin() - x * x.cos()) / pi < f {
                                lo = x
                            } else {
                                hi = x
                            }
                        }
                        let x = 0.5 * (lo + hi);
                        let r = x / pi;
                        let rho = 0.25 * pi * if x > 0.0 { x.sin() / x } else { 1.0 };
                        let pos = if y.length() > 0.0 {
                            y * (r / y.length())
                        } else {
                            y
                        };
                        let u = k * rho; // P/((γ − 1)ρ) with P = Kρ², γ = 2
                        let h = eta * (m / rho.max(0.05)).cbrt();
                        ParticleBundle::new(id as u64, m, pos, DVec3::ZERO, u, DVec3::ZERO, h)
                    })
                    .collect();
                commands.spawn_batch(particles);
            };
        app.add_systems(Setup, spawn.in_set(SetupSet::Spawn));
    }
}

/// The polytrope run over one dynamical time √(R³/GM) = 1 with global or
/// individual steps: E_grav(0), and per step (E_tot/E_tot(0) − 1, in step).
fn polytrope_run(individual: bool) -> (f64, Vec<(f64, bool)>) {
    let file = glass_file(4000, &format!("polytrope_{individual}"));
    let glass = glass::read_npz(&file).unwrap();
    let _ = std::fs::remove_file(&file);
    let steps = format!("Time.IndividualTimeSteps={individual}");
    let params = spmhd_tests::params(
        "mhd_collapse",
        &[
            "Hydro.Gamma=2",
            "Time.TEnd=1",
            &steps,
            "IO.OutputFileNumber=1",
        ],
    );
    let mut sim = Simulation::new("polytrope", params);
    sim.add_plugins(spmhd_physics::eos::ideal::IdealGasPlugin)
        .add_plugins(spmhd_physics::GodunovSpmhdPlugins)
        .add_plugins(spmhd_physics::gravity::SelfGravityPlugin)
        .add_plugins(Polytrope { glass });
    sim.initialise().expect("setup succeeds");
    let report = |sim: &Simulation| sim.world().resource::<EnergyReport>().clone();
    let r0 = report(&sim);
    let e0 = r0.e_tot();
    let grav0 = r0
        .extra
        .iter()
        .find(|e| e.0 == "E_grav")
        .expect("E_grav reported")
        .1;
    let mut rows = Vec::new();
    while sim.world().resource::<SimClock>().t < 1.0 {
        let t = sim.world().resource::<SimClock>().t;
        // Individual steps plan their own landing on TEnd (an exact limit).
        let limit = *sim.world().resource::<TimestepLimit>();
        let dt = if limit.exact {
            limit.get()
        } else {
            limit.get().min(1.0 - t)
        };
        sim.step(dt);
        let r = report(&sim);
        rows.push((r.e_tot() / e0 - 1.0, r.in_step));
    }
    (grav0, rows)
}

/// Gas and gravity together conserve energy: the polytrope over one dynamical
/// time √(R³/GM) = 1, to 5e-5 (the issue asks 1e-3) — which needs the
/// adaptive-softening term of the force (measured 7.9e-6 with it, 7.0e-4
/// without; 1.2e-6 with the tree's earlier groups of 128 targets).
#[test]
fn a_polytrope_in_equilibrium_conserves_energy_with_gravity() {
    let (grav0, rows) = polytrope_run(false);
    let err = rows.last().unwrap().0;
    eprintln!(
        "E_grav(0) = {grav0:.5} (exact -0.75); energy error {err:.3e} over {} steps",
        rows.len()
    );
    assert!(rows.iter().all(|r| r.1), "a global step is always in step");
    // The SPH density and the kernel softening smooth the centre and the edge.
    assert!((grav0 / -0.75 - 1.0).abs() < 0.02, "E_grav {grav0}");
    // With the adaptive-softening (ζ) term 7.9e-6; without it 7.0e-4.
    assert!(err.abs() < 5e-5, "energy error {err:.3e}");
}

/// With individual steps E_tot checks conservation at the block ends (every
/// particle evaluated, E_grav current); between them a particle's φ is that
/// of its last evaluation and the rows are flagged as not in step (measured:
/// 106 steps, 20 in step, worst error 4.5e-5 in step and 1.4e-3 between).
#[test]
fn individual_steps_conserve_energy_with_gravity_at_the_block_ends() {
    let (_, rows) = polytrope_run(true);
    let worst = |in_step: bool| {
        rows.iter()
            .filter(|r| r.1 == in_step)
            .map(|r| r.0.abs())
            .fold(0.0, f64::max)
    };
    let n_in = rows.iter().filter(|r| r.1).count();
    eprintln!(
        "{} steps, {n_in} in step: worst energy error {:.3e} in step, {:.3e} between",
        rows.len(),
        worst(true),
        worst(false)
    );
    assert!(
        n_in >= 2 && n_in < rows.len(),
        "{n_in} of {} in step",
        rows.len()
    );
    assert!(
        worst(true) < 2e-4,
        "energy error {:.3e} at block ends",
        worst(true)
    );
}
