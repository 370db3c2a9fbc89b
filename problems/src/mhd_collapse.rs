//! Collapse of a magnetised, rotating cloud core and its outflow (seed §2.2.6).
//!
//! Units G = c_s = ρ0 = 1 (seed §2.2.6, DESIGN §4): time 1/√(Gρ0), length
//! c_s/√(Gρ0), B in √ρ0 c_s (code B carries no √(4π)). A uniform sphere of
//! radius R0 = √(15/(8πα)) and density 1 at the centre of the isolated box
//! [0, 5]³ (for the default α = 0.3; the box scales with R0 for other α, so
//! that it is always 3.54 R0 wide), rotating rigidly about z at Ω0 = 2√(πβ), threaded by B = B0 ẑ with
//! B0 = √(3Γ/α) (seed eq. 2.17), with α = `Eth2Egrv`, β = `Erot2Egrv`,
//! Γ = `Emag2Egrv`. Equal-mass particles on a glass sphere ([`glass`]), self-gravity
//! ([`SelfGravityPlugin`]) and the barotropic EOS P = ρ c_s² √(1 + (ρ/ρ_cri)^{4/3})
//! (seed eq. 2.16, [`BarotropicPlugin`]). Free-fall time t_ff = √(3π/32).
//!
//! Diagnostics per step (`Energy.dat`, recording): `rho_max` (central density),
//! `t_over_tff`, `L_z` (angular momentum about the centre), and the outflow:
//! gas within R0/2 of the centre moving away from the mid-plane faster than
//! the sound speed, v_z sign(z − z_c) > c_s — its mass `outflow_mass`,
//! largest speed `outflow_vmax` (|v|), momentum `outflow_momentum`
//! (Σ m v_z sign(z − z_c)), head `outflow_zmax` (largest |z − z_c|), and
//! what drives it: the mass-weighted `outflow_bphi_over_bp` (|B_φ|/|B_p|)
//! and `outflow_field_angle` (of B_p from the axis, degrees). (The radius
//! excludes the cloud's surface: the sphere sits in vacuum, and its outermost
//! particles stream off supersonically from the start, as an isothermal gas
//! expanding into vacuum does.) The summary adds these at the end and
//! `rho_max_over_rho0`.
//!
//! The same in physical units ([`PhysicalUnits`], from `Problem.CloudMass`
//! in M☉ and `Problem.SoundSpeed` in km/s): columns `t_yr`, `rho_max_cgs`
//! (g cm⁻³), `outflow_mass_msun`, `outflow_vmax_kms`,
//! `outflow_momentum_msun_kms`, `outflow_zmax_au`, also in the summary with
//! the `units` themselves (also in `/run/info` as `physical_units`, for plots).

use crate::Problem;
use crate::collapse_units::PhysicalUnits;
use crate::glass;
use spmhd_engine::exact_sum::ExactSum;
use spmhd_engine::params::{
    Check, ParamSchema, ParamSpec, ParamValue::Bool, ParamValue::Float, ParamValue::Int,
    ParamValue::Str,
};
use spmhd_engine::prelude::*;
use spmhd_engine::ranks::{AllRanks, Ranks};
use spmhd_physics::eos::barotropic::{Barotropic, BarotropicPlugin};
use spmhd_physics::gravity::SelfGravityPlugin;
use std::f64::consts::PI;
use std::path::PathBuf;

pub struct MhdCollapse;

/// Side of the box at the default α = 0.3 (seed): 3.54 R0.
const BOX: f64 = 5.0;
const ALPHA_DEFAULT: f64 = 0.3;
/// β = 0.01, the rotation of the seed's listed Ω0 = 2.2e-13 s⁻¹ (seed eq. 2.14
/// gives β = 0.011 for it at α = 0.3, M0 = 1 M☉); the seed's "β = 0.4" beside it
/// cannot collapse: in a rigidly rotating uniform sphere the centrifugal
/// acceleration Ω²ϖ over the gravity GMϖ/R³ in the mid-plane is
/// Ω²R³/(GM) = 3β, above 1 at β = 0.4, and an element that keeps its angular
/// momentum stops at 3β times its starting radius.
const BETA_DEFAULT: f64 = 0.01;
/// Glass relaxation: stop below this rms density fluctuation, under the 1%
/// asked for. The method's floor is ≈ 0.65%, but at 3e5 particles the last
/// tenths of a per cent take over a thousand steps (an hour on 2 cores) of a
/// first use.
const GLASS_TOLERANCE: f64 = 0.009;
const GLASS_MAX_STEPS: usize = 2000;
const GLASS_SEED: u64 = 20261214;
/// Cache generation of the glass files: version 1 (unnumbered) was relaxed with
/// the spline's own gradient and held close pairs (nearest neighbours down to
/// 0.01 of the mean spacing, some coincident to round-off, which broke a 3e5
/// collapse); version 2 uses the Thomas–Couchman gradient ([`glass`]).
const GLASS_VERSION: u32 = 2;

/// The cloud's parameters in code units.
#[derive(Resource, Clone, Copy, Debug)]
pub struct Cloud {
    pub radius: f64,
    pub omega: f64,
    pub b0: f64,
    /// Side of the box.
    pub side: f64,
    pub centre: DVec3,
    pub t_ff: f64,
    /// One code unit of each quantity in cgs.
    pub units: PhysicalUnits,
}

impl Cloud {
    pub fn from_params(params: &Params) -> Cloud {
        let alpha = params.f64("Problem", "Eth2Egrv");
        let beta = params.f64("Problem", "Erot2Egrv");
        let gamma = params.f64("Problem", "Emag2Egrv");
        Cloud {
            radius: (15.0 / (8.0 * PI * alpha)).sqrt(),
            omega: 2.0 * (PI * beta).sqrt(),
            b0: (3.0 * gamma / alpha).sqrt(),
            side: BOX * (ALPHA_DEFAULT / alpha).sqrt(),
            centre: DVec3::splat(0.5 * BOX * (ALPHA_DEFAULT / alpha).sqrt()),
            t_ff: (3.0 * PI / 32.0).sqrt(),
            units: PhysicalUnits::of_cloud(
                alpha,
                params.f64("Problem", "CloudMass"),
                params.f64("Problem", "SoundSpeed"),
            ),
        }
    }

    pub fn mass(&self) -> f64 {
        4.0 / 3.0 * PI * self.radius.powi(3)
    }
}

impl Problem for MhdCollapse {
    fn name(&self) -> &'static str {
        "mhd_collapse"
    }

    fn summary(&self) -> &'static str {
        "collapse of a magnetised rotating cloud core, self-gravity, barotropic EOS (seed §2.2.6)"
    }

    fn declare_params(&self, s: &mut ParamSchema) {
        s.set_default("Hydro", "SelectKernelType", Int(1))
            .set_default("Time", "TEnd", Float(0.8))
            .set_default("IO", "OutputFileNumber", Int(40))
            .set_default("Time", "IndividualTimeSteps", Bool(true));
        s.declare(ParamSpec::new(
            "Mode",
            "ICFFile",
            Str("3e5_sphere.bin".into()),
            "Glass sphere of the initial particles: COUNT_sphere.bin (e.g. 3e5_sphere.bin, 6e5_sphere.bin, 2e4_sphere.bin) is a glass of about COUNT particles, made on first use and cached (see docs/collapse.md); any other value is the path of an .npz with `pos` (N, 3) inside the unit sphere, as `engine glass` writes.",
        ))
        .declare(
            ParamSpec::new("Problem", "Eth2Egrv", Float(0.3), "alpha = E_th/|E_grav| (sets R0).")
                .check(Check::FloatAbove(0.0)),
        )
        .declare(
            // 0.01, not the 0.4 of the seed's list: see `BETA_DEFAULT`.
            ParamSpec::new("Problem", "Erot2Egrv", Float(BETA_DEFAULT), "beta = E_rot/|E_grav| (sets Omega0); below 1/3 for the mid-plane to be bound.")
                .check(Check::FloatAtLeast(0.0)),
        )
        .declare(
            ParamSpec::new("Problem", "Emag2Egrv", Float(0.001), "Gamma = E_mag/|E_grav| (sets B0).")
                .check(Check::FloatAtLeast(0.0)),
        )
        .declare(
            ParamSpec::new(
                "Problem",
                "CloudMass",
                Float(1.0),
                "M0 in solar masses: sets the physical units of the diagnostics and plots only (the run is in code units).",
            )
            .check(Check::FloatAbove(0.0)),
        )
        .declare(
            ParamSpec::new(
                "Problem",
                "SoundSpeed",
                Float(0.188),
                "c_s in km/s (10 K at mean molecular weight 2.34): physical units only, as CloudMass.",
            )
            .check(Check::FloatAbove(0.0)),
        )
        .declare(
            ParamSpec::new(
                "Problem",
                "CriticalDensity",
                Float(1e3),
                "rho_cri/rho0 of the barotropic EOS, where the gas turns adiabatic (seed eq. 2.16). Physical cores turn at ~1e-13 g/cm^3, ~2e4 rho0 for the default cloud; the default 1e3 stops the collapse earlier (larger first core, longer time steps) so the run stays affordable.",
            )
            .check(Check::FloatAbove(0.0)),
        );
    }

    fn add_eos(&self, sim: &mut Simulation) {
        let rho_cri = sim
            .world()
            .resource::<Params>()
            .f64("Problem", "CriticalDensity");
        sim.add_plugins(BarotropicPlugin(Barotropic {
            sound_speed: 1.0,
            critical_density: rho_cri,
        }));
    }

    fn particle_count(&self, params: &Params) -> Option<(f64, String)> {
        let name = params.str("Mode", "ICFFile");
        cached_glass_count(name).map(|n| (n as f64, format!("Mode.ICFFile = {name:?}")))
    }

    fn add_to(&self, sim: &mut Simulation) {
        sim.add_plugins((SelfGravityPlugin, CollapsePlugin));
    }
}

struct CollapsePlugin;

impl Plugin for CollapsePlugin {
    fn build(&self, app: &mut App) {
        let cloud = Cloud::from_params(app.world().resource::<Params>());
        app.world_mut()
            .resource_mut::<RunMetadata>()
            .0
            .insert("physical_units".into(), cloud.units.to_json());
        declare_units(app, &cloud.units.code_units());
        app.insert_resource(cloud)
            .add_systems(Setup, spawn.in_set(SetupSet::Spawn))
            .add_systems(Measure, measure_collapse.in_set(MeasureSet::Problem))
            .add_systems(Finalize, summarise);
    }
}

/// Where cached glass spheres live: `$SPMHD_GLASS_DIR`, else
/// `$XDG_CACHE_HOME/spmhd/glass`, else `~/.cache/spmhd/glass`.
pub fn glass_cache_dir() -> PathBuf {
    if let Some(d) = std::env::var_os("SPMHD_GLASS_DIR") {
        return PathBuf::from(d);
    }
    let base = std::env::var_os("XDG_CACHE_HOME")
        .map(PathBuf::from)
        .or_else(|| std::env::var_os("HOME").map(|h| PathBuf::from(h).join(".cache")))
        .unwrap_or_else(|| PathBuf::from("."));
    base.join("spmhd").join("glass")
}

/// The particle count of a `COUNT_sphere.bin` name (`3e5`, `20000`), if it is one.
pub fn cached_glass_count(name: &str) -> Option<usize> {
    let count = name.strip_suffix("_sphere.bin")?;
    let n: f64 = count.parse().ok()?;
    ((100.0..=1e8).contains(&n) && n.fract() == 0.0).then_some(n as usize)
}

/// The unit glass sphere `Mode.ICFFile` names, made and cached if needed.
pub fn load_glass(name: &str) -> Result<Vec<DVec3>, String> {
    let Some(n) = cached_glass_count(name) else {
        return glass::read_npz(std::path::Path::new(name)).map_err(|e| {
            format!("Mode.ICFFile = {name:?}: {e} (give COUNT_sphere.bin, e.g. 3e5_sphere.bin, for a cached glass)")
        });
    };
    let dir = glass_cache_dir();
    let path = dir.join(format!("glass_sphere_{n}_v{GLASS_VERSION}.npz"));
    if path.exists() {
        return glass::read_npz(&path);
    }
    // Measured on 2 cores: 2e4 particles in 0.5 min (278 steps), 3e5 in ~20.
    let minutes = 0.5 * (n as f64 / 2e4).powf(1.35);
    let cost = if minutes < 1.0 {
        "under a minute".to_string()
    } else {
        format!("about {minutes:.0} min")
    };
    eprintln!(
        "making the glass sphere of {n} particles ({name}; first use, {cost} on 2 cores; \
         cached as {}, later runs start at once)",
        path.display()
    );
    let sphere = glass::make_glass_sphere(
        n,
        GLASS_SEED,
        GLASS_TOLERANCE,
        GLASS_MAX_STEPS,
        |s, r| {
            if s % 50 == 0 {
                eprintln!(
                    "  glass step {s} (of at most {GLASS_MAX_STEPS}): rms density fluctuation {:.2}% (done below {:.2}%)",
                    100.0 * r,
                    100.0 * GLASS_TOLERANCE
                );
            }
            !spmhd_engine::run::stop_requested()
        },
    );
    if sphere.report.interrupted {
        return Err(format!(
            "interrupted while relaxing the glass of {n} particles (step {}, {:.2}% rms); nothing was cached",
            sphere.report.steps,
            100.0 * sphere.report.density_rms
        ));
    }
    if sphere.report.density_rms > 0.01 {
        return Err(format!(
            "the glass of {n} particles reached only {:.2}% rms density fluctuation",
            100.0 * sphere.report.density_rms
        ));
    }
    std::fs::create_dir_all(&dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    glass::write_npz(&sphere, &path)?;
    eprintln!(
        "  done: {} particles, {:.2}% rms after {} steps",
        sphere.pos.len(),
        100.0 * sphere.report.density_rms,
        sphere.report.steps
    );
    Ok(sphere.pos)
}

fn spawn(
    mut commands: Commands,
    params: Res<Params>,
    cloud: Res<Cloud>,
    mut domain: ResMut<Domain>,
) {
    let unit = match load_glass(params.str("Mode", "ICFFile")) {
        Ok(p) => p,
        Err(e) => {
            commands.insert_resource(SetupError(e));
            return;
        }
    };
    *domain = Domain {
        dim: 3,
        lo: DVec3::ZERO,
        hi: DVec3::splat(cloud.side),
        periodic: [false; 3],
    };
    let c = *cloud;
    let m = c.mass() / unit.len() as f64;
    let h = params.f64("Hydro", "KernelEta") * m.cbrt();
    let b = DVec3::new(0.0, 0.0, c.b0);
    // E_th = (3/2) M c_s² (seed eq. 2.12); the barotropic P does not use u.
    let u = 1.5;
    commands.spawn_batch(unit.into_iter().enumerate().map(move |(id, y)| {
        let r = c.radius * y;
        let v = DVec3::new(-c.omega * r.y, c.omega * r.x, 0.0);
        ParticleBundle::new(id as u64, m, c.centre + r, v, u, b, h)
    }));
}

/// The collapse's figures of the current state.
#[derive(Clone, Copy, Debug, Default)]
struct CollapseState {
    rho_max: f64,
    l_z: f64,
    outflow_mass: f64,
    outflow_vmax: f64,
    /// Σ m v_z sign(z − z_c) of the outflow.
    outflow_momentum: f64,
    /// Largest |z − z_c| of the outflow: its head, which climbs in a driven
    /// outflow and stays put in a bounce.
    outflow_zmax: f64,
    /// Mass-weighted ⟨|B_φ|/|B_p|⟩ of the outflow: ≫ 1 where the wound-up
    /// toroidal field's pressure drives it, ≲ 1 where the gas is flung along
    /// rigid poloidal lines (seed §2.2.6: magnetic-pressure vs
    /// magneto-centrifugal wind).
    outflow_bphi_over_bp: f64,
    /// Mass-weighted ⟨angle of B_p from the rotation axis⟩ of the outflow in
    /// degrees: cold gas is flung out along lines inclined by more than 30°
    /// (Blandford & Payne 1982).
    outflow_field_angle: f64,
}

/// Cylindrical radial and toroidal components (B_ϖ, B_φ) of `b` about the z
/// axis through the centre, at offset `d` from it.
fn cylindrical(d: DVec3, b: DVec3) -> (f64, f64) {
    let varpi = d.x.hypot(d.y);
    if varpi > 0.0 {
        (
            (b.x * d.x + b.y * d.y) / varpi,
            (b.y * d.x - b.x * d.y) / varpi,
        )
    } else {
        (b.x.hypot(b.y), 0.0)
    }
}

/// The collapse's figures over every particle: this process's, and with
/// `ranks` every rank's (sums exact, so the split does not change them).
fn collapse_state(
    q: &Query<(&Mass, &Position, &Velocity, &Density, &MagneticField), Without<Frozen>>,
    c: &Cloud,
    ranks: Option<&Ranks>,
) -> CollapseState {
    // L_z, outflow mass, momentum, Σ m |B_φ|/|B_p|, Σ m angle.
    let mut sums: [ExactSum; 5] = Default::default();
    // ρ_max, outflow v_max, z_max.
    let mut maxima = [0.0f64; 3];
    for (m, x, v, rho, b) in q {
        let d = x.0 - c.centre;
        maxima[0] = maxima[0].max(rho.0);
        sums[0].add(m.0 * (d.x * v.0.y - d.y * v.0.x));
        // Away from the mid-plane faster than c_s = 1, inside R0/2.
        let v_away = v.0.z * d.z.signum();
        if v_away > 1.0 && d.length() < 0.5 * c.radius {
            sums[1].add(m.0);
            maxima[1] = maxima[1].max(v.0.length());
            sums[2].add(m.0 * v_away);
            maxima[2] = maxima[2].max(d.z.abs());
            let (b_r, b_phi) = cylindrical(d, b.0);
            let b_p = b_r.hypot(b.0.z);
            if b_p > 0.0 {
                sums[3].add(m.0 * b_phi.abs() / b_p);
                sums[4].add(m.0 * b_r.abs().atan2(b.0.z.abs()));
            }
        }
    }
    let (t, maxima) = match ranks {
        Some(r) => (r.exact_sums(&sums), maxima.map(|x| r.max(x))),
        None => (sums.iter().map(ExactSum::value).collect(), maxima),
    };
    let mut s = CollapseState {
        rho_max: maxima[0],
        l_z: t[0],
        outflow_mass: t[1],
        outflow_vmax: maxima[1],
        outflow_momentum: t[2],
        outflow_zmax: maxima[2],
        ..Default::default()
    };
    if s.outflow_mass > 0.0 {
        s.outflow_bphi_over_bp = t[3] / s.outflow_mass;
        s.outflow_field_angle = t[4].to_degrees() / s.outflow_mass;
    }
    s
}

impl CollapseState {
    /// The `Energy.dat` columns: name and value, code units then physical.
    fn columns(&self, t: f64, cloud: &Cloud) -> [(&'static str, f64); 15] {
        let u = &cloud.units;
        [
            ("t_over_tff", t / cloud.t_ff),
            ("rho_max", self.rho_max),
            ("L_z", self.l_z),
            ("outflow_mass", self.outflow_mass),
            ("outflow_vmax", self.outflow_vmax),
            ("outflow_momentum", self.outflow_momentum),
            ("outflow_zmax", self.outflow_zmax),
            ("outflow_bphi_over_bp", self.outflow_bphi_over_bp),
            ("outflow_field_angle", self.outflow_field_angle),
            ("t_yr", t * u.time_yr()),
            ("rho_max_cgs", self.rho_max * u.density_g_cm3),
            ("outflow_mass_msun", self.outflow_mass * u.mass_msun()),
            ("outflow_vmax_kms", self.outflow_vmax * u.velocity_kms()),
            (
                "outflow_momentum_msun_kms",
                self.outflow_momentum * u.mass_msun() * u.velocity_kms(),
            ),
            ("outflow_zmax_au", self.outflow_zmax * u.length_au()),
        ]
    }
}

fn measure_collapse(
    q: Query<(&Mass, &Position, &Velocity, &Density, &MagneticField), Without<Frozen>>,
    cloud: Res<Cloud>,
    clock: Res<SimClock>,
    ranks: AllRanks,
    mut report: ResMut<EnergyReport>,
) {
    let s = collapse_state(&q, &cloud, ranks.ranks());
    report.diagnostics.extend(s.columns(clock.t, &cloud));
}

fn summarise(
    q: Query<(&Mass, &Position, &Velocity, &Density, &MagneticField), Without<Frozen>>,
    cloud: Res<Cloud>,
    clock: Res<SimClock>,
    mut extras: ResMut<SummaryExtras>,
) {
    // Every particle is on this process for the summary (rank 0's, on ranks).
    let s = collapse_state(&q, &cloud, None);
    extras
        .0
        .insert("rho_max_over_rho0".into(), s.rho_max.into());
    for (k, v) in s.columns(clock.t, &cloud) {
        extras.0.insert(k.into(), v.into());
    }
    extras.0.insert("units".into(), cloud.units.to_json());
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fields_split_into_radial_and_toroidal_about_the_axis() {
        // At 30° azimuth, a field along ϖ̂ and one along φ̂.
        let phi = PI / 6.0;
        let d = DVec3::new(2.0 * phi.cos(), 2.0 * phi.sin(), 0.7);
        let (r_hat, phi_hat) = (
            DVec3::new(phi.cos(), phi.sin(), 0.0),
            DVec3::new(-phi.sin(), phi.cos(), 0.0),
        );
        let (b_r, b_phi) = cylindrical(d, 3.0 * r_hat - 2.0 * phi_hat + DVec3::Z);
        assert!((b_r - 3.0).abs() < 1e-14 && (b_phi + 2.0).abs() < 1e-14);
        // On the axis there is no azimuth: all of B_xy counts as poloidal.
        assert_eq!(cylindrical(DVec3::Z, DVec3::new(3.0, 4.0, 1.0)), (5.0, 0.0));
    }
}
