//! Hyperbolic divergence cleaning (Dedner et al. 2002 GLM, Lagrangian form;
//! seed eqs. 1.13–1.14):
//!
//! dB_i/dt ∋ −ρ_i Σ_j m_j ψ*_ij (a_i + a_j) e_ij, a_i = |∂W(h_i)/∂r|/(Ω_iρ_i²),
//! dψ_i/dt = −c_h² (∇·B)_i − ψ_i/τ_i + v_i·(∇ψ)_i,  τ_i = h_i/(σ c_h),
//!
//! with (∇·B)_i and (∇ψ)_i in the difference form and c_h the largest fast
//! magnetosonic speed. The interface value is the solution of the (B∥, ψ)
//! Riemann problem (Dedner et al. 2002, eq. 42): ψ* = ψ̄ − (c_h/2)[B·e],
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

use crate::eos::AdiabaticIndex;
use crate::gspmhd::force::PairFluxes;
use crate::gspmhd::pair::fast_speeds;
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
            .add_systems(Measure, report_cleaned_energy.after(measure_energies))
            .add_systems(
                Setup,
                restore_cleaned_energy
                    .in_set(SetupSet::Prepare)
                    .run_if(resource_exists::<RestoreFrom>),
            );
    }
}

pub fn clean_divergence(
    mut arr: ResMut<ParticleArrays>,
    gamma: Res<AdiabaticIndex>,
    glm: Res<GlmCleaning>,
    fluxes: Res<PairFluxes>,
    clock: Res<SimClock>,
    mut cleaned: ResMut<CleanedEnergy>,
) {
    let c_h = fast_speeds(&arr, gamma.0).into_iter().fold(0.0, f64::max);
    let a = &*arr;
    let out: Vec<(f64, DVec3, f64)> = (0..a.len())
        .into_par_iter()
        .with_min_len(64)
        .map(|i| cleaning_rates(a, &fluxes, c_h, glm.sigma, i))
        .collect();
    let mut rate = 0.0;
    for (i, (divb, db, dpsi)) in out.into_iter().enumerate() {
        arr.divb[i] = divb;
        arr.dbdt[i] += db;
        arr.dpsidt[i] = dpsi;
        rate -= arr.mass[i] * arr.b[i].dot(db) / arr.rho[i];
    }
    cleaned.removed += 0.5 * (cleaned.rate + rate) * clock.dt;
    cleaned.rate = rate;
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

fn cleaning_rates(
    a: &ParticleArrays,
    fluxes: &PairFluxes,
    c_h: f64,
    sigma: f64,
    i: usize,
) -> (f64, DVec3, f64) {
    let (xi, bi, psii, rhoi, hi) = (a.pos[i], a.b[i], a.psi[i], a.rho[i], a.h[i]);
    let fac_i = 1.0 / (a.omega[i] * rhoi * rhoi);
    let mut divb = 0.0;
    let mut grad_psi = DVec3::ZERO;
    let mut grad_psi_sym = DVec3::ZERO;
    for kk in a.pairs.range(i) {
        let j = a.pairs.neighbours[kk] as usize;
        let dx = image_dx(xi, a.pos[j], a.grid.shift(a.pairs.images[kk]));
        let (wi, wj) = (a.pairs.grad_i[kk], a.pairs.grad_j[kk]);
        let e = dx * -a.pairs.inv_r[kk];
        // Volume-weighted as in the force: m_i a_i and (m_j²/m_i) a_j.
        let mi = a.mass[i];
        divb += mi * (a.b[j] - bi).dot(e) * wi;
        grad_psi += (mi * (a.psi[j] - psii) * wi) * e;
        let ci = mi * wi * fac_i;
        let cj = a.mass[j] * (a.mass[j] / mi) * wj / (a.omega[j] * a.rho[j] * a.rho[j]);
        // Interface ψ*: the symmetric ψ part and the jump term −(c_h/2)[B·e].
        let jump = 0.5 * c_h * fluxes.of_entry(&a.pairs, kk).bn_jump * (ci + cj);
        grad_psi_sym += (psii * ci + a.psi[j] * cj - jump) * e;
    }
    let norm = 1.0 / (a.omega[i] * rhoi);
    divb *= norm;
    grad_psi *= norm;
    let dbdt = -rhoi * grad_psi_sym;
    let dpsi = -c_h * c_h * divb - sigma * c_h * psii / hi + a.vel[i].dot(grad_psi);
    (divb, dbdt, dpsi)
}
