//! Hyperbolic divergence cleaning (Dedner et al. 2002 GLM, Lagrangian form;
//! seed eqs. 1.13–1.14) in the variables of Tricco, Price & Bate (2016, JCP
//! 322, 326): each particle carries ψ̃ = ψ/c_h (DESIGN §1: the seed's discrete
//! ψ equation carries one factor c_h, i.e. it evolves ψ/c_h), and
//!
//! dB_i/dt ∋ −ρ_i Σ_j m_j (c_hψ̃)*_ij (a_i + a_j) e_ij, a_i = |∂W(h_i)/∂r|/(Ω_iρ_i²),
//! dψ̃_i/dt = −c_h,i (∇·B)_i − ψ̃_i/τ_i − ½ ψ̃_i (∇·v)_i,  τ_i = h_i/(σ c_h,i),
//!
//! with (∇·B)_i and (∇·v)_i in the difference form and c_h the largest fast
//! magnetosonic speed (with individual time steps: the largest the particle's
//! own step resolves, see `cleaning_speeds`, the larger of the two in a pair's
//! jump term). Why ψ̃: the exchange between B and ψ̃ then conserves
//! E_mag + E_ψ, E_ψ = Σ m ψ̃²/(2ρ), for any c_h that varies between particles and
//! in time, and the ½ψ̃∇·v term (in place of the seed's v·∇ψ) keeps E_ψ unchanged
//! under compression, so cleaning can only remove energy. With ψ itself, a
//! per-particle c_h breaks that balance (Tricco et al. show the runaway). The
//! interface value is the solution of the (B∥, ψ) Riemann problem (Dedner et al.
//! 2002, eq. 42): (c_hψ̃)* = mean − (c_h/2)[B·e], with the mean taken in the
//! energy-conjugate symmetric form (c_h,i ψ̃_i a_i + c_h,j ψ̃_j a_j)/(a_i + a_j)
//! and [B·e] the jump of the states the pair's Riemann problem reconstructed to
//! the midpoint ([`PairFlux::bn_jump`](crate::gspmhd::pair::PairFlux::bn_jump)).
//! The jump term diffuses ∇·B itself.
//! Why the reconstructed jump and not B_j − B_i: summed over all pair
//! orientations the raw jump is a resistivity ~ c_h h (c_h the fastest signal
//! speed anywhere) acting on all of B, not only on its divergent part; it
//! reconnected the field lines bent by the 40 × 80 Rayleigh–Taylor spike at B0 = 0.1
//! (E_kin_y grew to 4.1× its start where field tension stops the growth; 1.0× with
//! the term off). The reconstructed jump is second order in smooth flow and
//! stays first order at discontinuities. The cleaning term moves magnetic energy into ψ̃ (and the
//! damping removes it); that energy is not returned to the gas. It is booked as
//! `E_cleaned`, the running integral of −Σ m B·(dB/dt)_clean/ρ, which enters
//! E_tot and has its own `Energy.dat` column, so E_tot stays conserved; the
//! `E_psi` column is the part of it still held in ψ̃ (E_cleaned − E_psi is what the
//! damping and the jump term dissipated, and never falls).

use crate::eos::{Gamma, Gammas};
use crate::gspmhd::force::PairFluxes;
use crate::gspmhd::pair::fast_speeds;
use crate::integrator::timestep::Cfl;
use crate::integrator::{ActiveSet, StateDelta};
use rayon::prelude::*;
use spmhd_engine::neighbours::image_dx;
use spmhd_engine::prelude::*;

/// σ of τ = h/(σ c_h) (`Hydro.DivergenceCleaningDampingParameter`).
#[derive(Resource, Clone, Copy, Debug)]
pub struct GlmCleaning {
    pub sigma: f64,
}

/// Magnetic energy removed by cleaning so far, and the removal rate of the
/// last rate evaluation (integrated with the trapezoidal rule, as the kicks do).
#[derive(Resource, Clone, Copy, Debug, Default)]
pub struct CleanedEnergy {
    pub removed: f64,
    pub rate: f64,
}

pub struct GlmCleaningPlugin;

impl Plugin for GlmCleaningPlugin {
    fn build(&self, app: &mut App) {
        let sigma = app
            .world()
            .resource::<Params>()
            .f64("Hydro", "DivergenceCleaningDampingParameter");
        app.insert_resource(GlmCleaning { sigma })
            .init_resource::<CleanedEnergy>()
            .add_systems(Step, clean_divergence.in_set(StepSet::Cleaning))
            .add_systems(
                Step,
                kick_cleaning
                    .in_set(KickSet::Cleaning)
                    .run_if(resource_exists::<ActiveSet>),
            )
            .add_systems(Measure, report_cleaned_energy.in_set(MeasureSet::Cleaning))
            .add_systems(
                Setup,
                restore_cleaned_energy
                    .in_set(SetupSet::Prepare)
                    .run_if(resource_exists::<RestoreFrom>),
            );
    }
}

#[allow(clippy::too_many_arguments)]
pub fn clean_divergence(
    mut arr: ResMut<ParticleArrays>,
    gamma: Gamma,
    glm: Res<GlmCleaning>,
    fluxes: Res<PairFluxes>,
    clock: Res<SimClock>,
    cfl: Res<Cfl>,
    individual: Option<Res<ActiveSet>>,
    mut cleaned: ResMut<CleanedEnergy>,
) {
    let c_h = cleaning_speeds(&arr, gamma.get(), individual.as_deref().map(|s| (s, cfl.0)));
    let a = &*arr;
    let out: Vec<Option<CleaningRates>> = (0..a.len())
        .into_par_iter()
        .with_min_len(64)
        .map(|i| {
            a.rated[i].then(|| cleaning_rates(a, &fluxes, &c_h, glm.sigma, i, |_| [1.0], [1.0])[0])
        })
        .collect();
    let mut rate = 0.0;
    for (i, r) in out.into_iter().enumerate() {
        let Some(r) = r else { continue };
        arr.divb[i] = r.divb;
        arr.dbdt[i] += r.db;
        arr.dpsidt[i] = r.dpsi;
        rate -= arr.mass[i] * arr.b[i].dot(r.db) / arr.rho[i];
    }
    // With individual steps the removed energy is booked from the kicks instead.
    if individual.is_none() {
        cleaned.removed += 0.5 * (cleaned.rate + rate) * clock.dt;
        cleaned.rate = rate;
    }
}

/// With individual time steps: the cleaning's kicks of every touched particle
/// (pair terms with the pair's half steps, the damping with the particle's own),
/// and the magnetic energy they remove.
pub fn kick_cleaning(
    arr: Res<ParticleArrays>,
    gamma: Gamma,
    glm: Res<GlmCleaning>,
    fluxes: Res<PairFluxes>,
    cfl: Res<Cfl>,
    mut set: ResMut<ActiveSet>,
    mut cleaned: ResMut<CleanedEnergy>,
) {
    let a = &*arr;
    let c_h = cleaning_speeds(a, gamma.get(), Some((&*set, cfl.0)));
    let s = &*set;
    let kicks: Vec<Option<[CleaningRates; 2]>> = (0..a.len())
        .into_par_iter()
        .with_min_len(64)
        .map(|i| {
            (a.near[i] && !a.frozen[i]).then(|| {
                cleaning_rates(
                    a,
                    &fluxes,
                    &c_h,
                    glm.sigma,
                    i,
                    |j| s.pair_weights(i, j),
                    s.own_weights(i),
                )
            })
        })
        .collect();
    for (i, k) in kicks.into_iter().enumerate() {
        let Some(halves) = k else { continue };
        let kick = halves.map(|r| StateDelta {
            b: r.db,
            psi: r.dpsi,
            ..Default::default()
        });
        cleaned.removed -= a.mass[i] * a.b[i].dot(kick[0].b + kick[1].b) / a.rho[i];
        set.add_kick(i, kick);
    }
}

fn report_cleaned_energy(
    cleaned: Res<CleanedEnergy>,
    psi: Query<(&Mass, &Density, &Psi)>,
    mut report: ResMut<EnergyReport>,
    mut keep: ResMut<RestartValues>,
) {
    report.extra.push(("E_cleaned", cleaned.removed));
    // In query order, which is fixed for a given setup (thread-count independent).
    let e_psi = psi
        .iter()
        .map(|(m, rho, p)| 0.5 * m.0 * p.0 * p.0 / rho.0)
        .sum::<f64>();
    report.diagnostics.push(("E_psi", e_psi));
    keep.0.insert("cleaning.removed".into(), cleaned.removed);
    keep.0.insert("cleaning.rate".into(), cleaned.rate);
}

fn restore_cleaned_energy(from: Res<RestoreFrom>, mut cleaned: ResMut<CleanedEnergy>) {
    cleaned.removed = from.value("cleaning.removed").unwrap_or(0.0);
    cleaned.rate = from.value("cleaning.rate").unwrap_or(0.0);
}

/// The cleaning speed c_h of every particle: the largest fast speed anywhere,
/// or with individual time steps CFL · h_i/Δt_i, the speed of a signal that
/// crosses CFL smoothing lengths in the particle's step (as v_sig does in the
/// CFL step), capped at the global value: a global c_h would need every
/// particle to take the global step. It is never below the fastest speed in
/// the particle's neighbourhood (Δt_i ≤ CFL h_i/v_sig,i, v_sig,i ≥ c_f,i + c_f,j).
/// Measured on the Sedov-like blast at 128²: mean h|∇·B|/|B| 3.9e-3, against
/// 4.5e-3 with half this speed.
fn cleaning_speeds(a: &ParticleArrays, gamma: Gammas, steps: Option<(&ActiveSet, f64)>) -> Speeds {
    let c = fast_speeds(a, gamma).into_iter().fold(0.0, f64::max);
    let Some((set, cfl)) = steps else {
        return Speeds::Global(c);
    };
    Speeds::Local(
        (0..a.len())
            .map(|i| {
                let dt = set.step_of(i);
                if dt > 0.0 {
                    c.min(cfl * a.h[i] / dt)
                } else {
                    c
                }
            })
            .collect(),
    )
}

/// c_h: one for all particles, or one per particle.
enum Speeds {
    Global(f64),
    Local(Vec<f64>),
}

impl Speeds {
    #[inline(always)]
    fn at(&self, i: usize) -> f64 {
        match self {
            Speeds::Global(c) => *c,
            Speeds::Local(c) => c[i],
        }
    }
}

/// ∇·B, the cleaning part of dB/dt and dψ̃/dt of particle i.
#[derive(Clone, Copy, Default)]
struct CleaningRates {
    divb: f64,
    db: DVec3,
    dpsi: f64,
}

/// The cleaning rates of particle i, once for each of the `W` weights:
/// `weights(j)` of pair (i, j) (pairs with all weights zero are skipped) and
/// `own` of the damping term.
fn cleaning_rates<const W: usize>(
    a: &ParticleArrays,
    fluxes: &PairFluxes,
    c_h: &Speeds,
    sigma: f64,
    i: usize,
    weights: impl Fn(usize) -> [f64; W],
    own: [f64; W],
) -> [CleaningRates; W] {
    let (xi, bi, vi, psii, rhoi, hi) = (a.pos[i], a.b[i], a.vel[i], a.psi[i], a.rho[i], a.h[i]);
    let fac_i = 1.0 / (a.omega[i] * rhoi * rhoi);
    let ch_i = c_h.at(i);
    let mut divb = [0.0; W];
    let mut divv = [0.0; W];
    let mut grad_psi_sym = [DVec3::ZERO; W];
    for kk in a.pairs.range(i) {
        let j = a.pairs.neighbours[kk] as usize;
        let w = weights(j);
        if w == [0.0; W] {
            continue;
        }
        let dx = image_dx(xi, a.pos[j], a.grid.shift(a.pairs.images[kk]));
        let (wi, wj) = (a.pairs.grad_i[kk], a.pairs.grad_j[kk]);
        let e = dx * -a.pairs.inv_r[kk];
        // Volume-weighted as in the force: m_i a_i and (m_j²/m_i) a_j.
        let mi = a.mass[i];
        let d_divb = mi * (a.b[j] - bi).dot(e) * wi;
        let d_divv = mi * (a.vel[j] - vi).dot(e) * wi;
        let ci = mi * wi * fac_i;
        let cj = a.mass[j] * (a.mass[j] / mi) * wj / (a.omega[j] * a.rho[j] * a.rho[j]);
        // Interface (c_h ψ̃)*: the symmetric part and the jump term −(c_h/2)[B·e].
        let ch_j = c_h.at(j);
        let jump = 0.5 * ch_i.max(ch_j) * fluxes.of_entry(&a.pairs, kk).bn_jump * (ci + cj);
        let d_sym = (ch_i * psii * ci + ch_j * a.psi[j] * cj - jump) * e;
        for k in 0..W {
            divb[k] += w[k] * d_divb;
            divv[k] += w[k] * d_divv;
            grad_psi_sym[k] += w[k] * d_sym;
        }
    }
    let norm = 1.0 / (a.omega[i] * rhoi);
    std::array::from_fn(|k| {
        let divb = divb[k] * norm;
        CleaningRates {
            divb,
            db: -rhoi * grad_psi_sym[k],
            dpsi: -ch_i * divb - own[k] * (sigma * ch_i * psii / hi) - 0.5 * psii * divv[k] * norm,
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use spmhd_engine::kernels::CubicSpline;
    use spmhd_engine::neighbours::{CellGrid, PairList, Search};

    /// A deterministic pseudo-random number in [0, 1).
    fn uniform(k: u64) -> f64 {
        let x = k
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((x >> 11) as f64) / (1u64 << 53) as f64
    }

    /// 300 particles of unequal masses and densities in a periodic 2-D box, at
    /// rest, with random B and ψ̃; fluxes zero (no jump term).
    fn particles() -> ParticleArrays {
        let domain = Domain::periodic_box(2, DVec3::ZERO, DVec3::ONE);
        let n: u64 = 300;
        let pos: Vec<DVec3> = (0..n)
            .map(|i| DVec3::new(uniform(3 * i), uniform(3 * i + 1), 0.0))
            .collect();
        let (grid, perm) = CellGrid::build(&domain, &pos, 0.2);
        let mut a = ParticleArrays::default();
        a.pos = perm.iter().map(|&p| pos[p as usize]).collect();
        a.h = (0..n).map(|i| 0.07 + 0.02 * uniform(7 * i)).collect();
        let kernel = KernelEval::<CubicSpline>::new(2);
        a.pairs = PairList::build(Search::Grid(&grid), &a.pos, &a.h, &kernel);
        a.grid = grid;
        let r = |k: u64| uniform(k) - 0.5;
        for i in 0..n {
            a.mass.push((1.0 + r(11 * i)) / n as f64);
            a.rho.push(1.0 + r(13 * i));
            a.omega.push(1.0 + 0.2 * r(17 * i));
            a.vel.push(DVec3::ZERO);
            a.b.push(DVec3::new(r(19 * i), r(23 * i), r(29 * i)));
            a.psi.push(0.1 * r(31 * i));
        }
        a
    }

    /// dE/dt of the cleaning terms: Σ m B·dB/ρ (E_mag) and Σ m ψ̃ dψ̃/ρ (E_ψ).
    fn energy_rates(a: &ParticleArrays, c_h: &Speeds, sigma: f64) -> (f64, f64, f64) {
        let fluxes = PairFluxes::zeros(a.pairs.pair_count());
        let (mut mag, mut psi, mut scale) = (0.0, 0.0, 0.0);
        for i in 0..a.len() {
            let r = cleaning_rates(a, &fluxes, c_h, sigma, i, |_| [1.0], [1.0])[0];
            let (dm, dp) = (
                a.mass[i] * a.b[i].dot(r.db) / a.rho[i],
                a.mass[i] * a.psi[i] * r.dpsi / a.rho[i],
            );
            mag += dm;
            psi += dp;
            scale += dm.abs() + dp.abs();
        }
        (mag, psi, scale)
    }

    #[test]
    fn exchange_with_psi_conserves_energy_for_per_particle_speeds() {
        let a = particles();
        // c_h over a factor 10 between neighbours, as with individual steps.
        let c_h = Speeds::Local(
            (0..a.len() as u64)
                .map(|i| 0.5 + 4.5 * uniform(37 * i))
                .collect(),
        );
        let (mag, psi, scale) = energy_rates(&a, &c_h, 0.0);
        assert!(
            mag.abs() > 1e-3 * scale,
            "the exchange acts: {mag:.3e} of {scale:.3e}"
        );
        assert!(
            (mag + psi).abs() < 1e-13 * scale,
            "dE_mag/dt {mag:.6e} + dE_psi/dt {psi:.6e}"
        );
        // The damping only removes energy.
        let (mag, psi, _) = energy_rates(&a, &c_h, 0.5);
        assert!(mag + psi < -1e-3 * scale, "with damping: {:.3e}", mag + psi);
    }
}
