//! Hyperbolic divergence cleaning (Dedner et al. 2002 GLM, Lagrangian form;
//! seed eqs. 1.13–1.14):
//!
//! dB_i/dt ∋ −ρ_i Σ_j m_j ψ*_ij (a_i + a_j) e_ij, a_i = |∂W(h_i)/∂r|/(Ω_iρ_i²),
//! dψ_i/dt = −c_h² (∇·B)_i − ψ_i/τ_i + v_i·(∇ψ)_i,  τ_i = h_i/(σ c_h),
//!
//! with (∇·B)_i and (∇ψ)_i in the difference form and c_h the largest fast
//! magnetosonic speed (with individual time steps: the largest the particle's
//! own step resolves, see `cleaning_speeds`, the larger of the two in a pair's ψ*). The
//! interface value is the solution of the (B∥, ψ) Riemann problem (Dedner et al. 2002, eq. 42): ψ* = ψ̄ − (c_h/2)[B·e],
//! with ψ̄ taken in the energy-conjugate symmetric form (ψ_i a_i + ψ_j a_j)/(a_i + a_j)
//! and [B·e] the jump of the states the pair's Riemann problem reconstructed to
//! the midpoint ([`PairFlux::bn_jump`](crate::gspmhd::pair::PairFlux::bn_jump)). The jump term diffuses ∇·B itself.
//! Why the reconstructed jump and not B_j − B_i: summed over all pair
//! orientations the raw jump is a resistivity ~ c_h h (c_h the fastest signal
//! speed anywhere) acting on all of B, not only on its divergent part; it
//! reconnected the field lines bent by the 40 × 80 Rayleigh–Taylor spike at B0 = 0.1
//! (E_kin_y grew to 4.1× its start where field tension stops the growth; 1.0× with
//! the term off). The reconstructed jump is second order in smooth flow and
//! stays first order at discontinuities. The cleaning term moves magnetic energy into ψ (and the
//! damping removes it); that energy is not returned to the gas. It is booked as
//! `E_cleaned`, the running integral of −Σ m B·(dB/dt)_clean/ρ, which enters
//! E_tot and has its own `Energy.dat` column, so E_tot stays conserved.

use crate::eos::{Gamma, Gammas};
use crate::gspmhd::force::PairFluxes;
use crate::gspmhd::pair::fast_speeds;
use crate::integrator::timestep::Cfl;
use crate::integrator::{ActiveSet, StateDelta};
use rayon::prelude::*;
use spmhd_engine::diagnostics::measure_energies;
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
                    .in_set(StepSet::Kick)
                    .after(crate::gspmhd::force::kick_forces)
                    .run_if(resource_exists::<ActiveSet>),
            )
            .add_systems(Measure, report_cleaned_energy.after(measure_energies))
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
    mut report: ResMut<EnergyReport>,
    mut keep: ResMut<RestartValues>,
) {
    report.extra.push(("E_cleaned", cleaned.removed));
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

/// ∇·B, the cleaning part of dB/dt and dψ/dt of particle i.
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
    let (xi, bi, psii, rhoi, hi) = (a.pos[i], a.b[i], a.psi[i], a.rho[i], a.h[i]);
    let fac_i = 1.0 / (a.omega[i] * rhoi * rhoi);
    let mut divb = [0.0; W];
    let mut grad_psi = [DVec3::ZERO; W];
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
        let d_grad_psi = (mi * (a.psi[j] - psii) * wi) * e;
        let ci = mi * wi * fac_i;
        let cj = a.mass[j] * (a.mass[j] / mi) * wj / (a.omega[j] * a.rho[j] * a.rho[j]);
        // Interface ψ*: the symmetric ψ part and the jump term −(c_h/2)[B·e].
        let jump =
            0.5 * c_h.at(i).max(c_h.at(j)) * fluxes.of_entry(&a.pairs, kk).bn_jump * (ci + cj);
        let d_sym = (psii * ci + a.psi[j] * cj - jump) * e;
        for k in 0..W {
            divb[k] += w[k] * d_divb;
            grad_psi[k] += w[k] * d_grad_psi;
            grad_psi_sym[k] += w[k] * d_sym;
        }
    }
    let norm = 1.0 / (a.omega[i] * rhoi);
    let c_h = c_h.at(i);
    std::array::from_fn(|k| {
        let divb = divb[k] * norm;
        let grad_psi = grad_psi[k] * norm;
        CleaningRates {
            divb,
            db: -rhoi * grad_psi_sym[k],
            dpsi: -c_h * c_h * divb - own[k] * (sigma * c_h * psii / hi) + a.vel[i].dot(grad_psi),
        }
    })
}
