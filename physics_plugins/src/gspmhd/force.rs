//! The Godunov SPMHD rates of every particle (seed eq. 1.13, DESIGN §2):
//!
//! * momentum: dv_i/dt = −Σ_j m_j g_ij T*_ij·e_ij − ξ B_i (∇·B)_i/ρ_i,
//!   g_ij = |∂W(h_i)|/(Ω_iρ_i²) + |∂W(h_j)|/(Ω_jρ_j²), e_ij = (x_j − x_i)/|x_j − x_i|;
//! * energy: de_i/dt = −Σ_j m_j g_ij e_ij·T*_ij·v*_ij (the Børve term's work
//!   cancels in u); the code evolves u = e − v²/2 − B²/(2ρ), so
//!   du_i/dt = de_i/dt − v_i·dv_i/dt − d(B²/2ρ)_i/dt with the magnetic rate taken
//!   from the induction and continuity equations below: the semi-discrete total
//!   energy is conserved exactly and time-integration errors do not land in u;
//! * induction: d(B/ρ)_i/dt = (1/(Ω_iρ_i²)) Σ_j m_j (v_j − v_i)(B_i·∇_iW(h_i)) +
//!   Σ_j m_j U_ij (B_i·∇_iW(h_i)/(Ω_iρ_i²) + B_j·∇_iW(h_j)/(Ω_jρ_j²)), with U_ij
//!   the upwind part of the characteristics' v⊥*; then
//!   dB/dt = ρ d(B/ρ)/dt + (B/ρ) dρ/dt with dρ_i/dt = (1/Ω_i) Σ_j m_j (v_i − v_j)·∇_iW(h_i).
//!
//! Each pair is solved from both sides with the same orientation (L = the lower
//! sorted index), so the two sides get bitwise-opposite momentum and energy
//! exchanges: momentum is conserved to round-off when ξ = 0.

use super::gradients::PrimitiveField;
use super::pair::{fast_speed_max, pair_flux};
use super::reconstruction::reconstruct;
use crate::eos::AdiabaticIndex;
use rayon::prelude::*;
use spmhd_engine::neighbours::{CellGrid, image_dx};
use spmhd_engine::prelude::*;

/// ξ of the Børve et al. (2001) tensile-instability term (`Hydro.FacSrcTermDivB`).
#[derive(Resource, Clone, Copy, Debug)]
pub struct BorveSourceTerm(pub f64);

#[derive(Clone, Copy, Default)]
struct Rates {
    acc: DVec3,
    dudt: f64,
    dbdt: DVec3,
    vsig: f64,
}

pub fn compute_forces(
    mut arr: ResMut<ParticleArrays>,
    field: Res<PrimitiveField>,
    kernel: Res<KernelChoice>,
    domain: Res<Domain>,
    gamma: Res<AdiabaticIndex>,
    borve: Res<BorveSourceTerm>,
    mut work: ResMut<WorkCounters>,
) {
    let g = gamma.0;
    let cf: Vec<f64> = (0..arr.len())
        .map(|i| fast_speed_max(g, arr.pressure[i], arr.rho[i], arr.b[i].length_squared()))
        .collect();
    let rates: Vec<Rates> = with_kernel!(kernel.0, K => {
        let k = KernelEval::<K>::new(domain.dim);
        let a = &*arr;
        (0..a.len())
            .into_par_iter()
            .with_min_len(32)
            .map(|i| particle_rates(&k, a, &field, &cf, g, borve.0, i))
            .collect()
    });
    for (i, r) in rates.into_iter().enumerate() {
        arr.acc[i] = r.acc;
        arr.dudt[i] = r.dudt;
        arr.dbdt[i] = r.dbdt;
        arr.vsig[i] = r.vsig;
    }
    work.particle_updates += arr.len() as u64;
}

#[inline]
fn particle_rates<K: Kernel>(
    k: &KernelEval<K>,
    a: &ParticleArrays,
    field: &PrimitiveField,
    cf: &[f64],
    gamma: f64,
    xi_borve: f64,
    i: usize,
) -> Rates {
    let (xi, vi, bi, rhoi, hi) = (a.pos[i], a.vel[i], a.b[i], a.rho[i], a.h[i]);
    let fac_i = 1.0 / (a.omega[i] * rhoi * rhoi);
    let (qi, gi) = (&field.state[i], &field.grad[i]);
    let mut acc = DVec3::ZERO;
    let mut de = 0.0; // de_i/dt from the pair fluxes
    let mut work_v = 0.0; // v_i · dv_i/dt from the pair fluxes
    let mut db_main = DVec3::ZERO;
    let mut db_upwind = DVec3::ZERO;
    let mut divb_sym = 0.0; // (∇·B)_i/ρ_i, symmetric form
    let mut drho = 0.0;
    let mut vsig = 2.0 * cf[i];
    for kk in a.pairs.range(i) {
        let j = a.pairs.neighbours[kk] as usize;
        let code = a.pairs.images[kk];
        let dx = image_dx(xi, a.pos[j], a.grid.shift(code));
        let r = dx.length();
        let wi = -k.dw_dr(r, hi);
        let wj = -k.dw_dr(r, a.h[j]);
        let ai = wi * fac_i;
        let aj = wj / (a.omega[j] * a.rho[j] * a.rho[j]);
        let gij = ai + aj;
        if gij == 0.0 {
            continue;
        }
        let e = dx * (-1.0 / r);
        let half = dx * -0.5;
        let (qj, gj) = (&field.state[j], &field.grad[j]);
        let mid_i = reconstruct(qi, gi, qj, half);
        let mid_j = reconstruct(qj, gj, qi, -half);
        let i_left = i < j || (i == j && code > CellGrid::NO_SHIFT);
        let flux = if i_left {
            pair_flux(&mid_i, &mid_j, e, gamma)
        } else {
            pair_flux(&mid_j, &mid_i, -e, gamma)
        };
        let (traction, eflux) = if i_left {
            (flux.traction, flux.energy_flux)
        } else {
            (-flux.traction, -flux.energy_flux)
        };
        let mj = a.mass[j];
        let mg = mj * gij;
        acc -= mg * traction;
        de -= mg * eflux;
        work_v -= mg * traction.dot(vi);

        let bj = a.b[j];
        let bracket = bi.dot(e) * ai + bj.dot(e) * aj;
        divb_sym += mj * bracket;
        db_upwind += (mj * bracket) * flux.upwind;
        let dv = a.vel[j] - vi;
        db_main += (mj * bi.dot(e) * wi) * dv;
        drho -= mj * dv.dot(e) * wi;
        let w = dv.dot(e);
        vsig = vsig.max(cf[i] + cf[j] - 3.0 * w.min(0.0));
    }
    acc -= (xi_borve * divb_sym) * bi;
    let drho_dt = drho / a.omega[i];
    let db_over_rho = fac_i * db_main + db_upwind;
    let dbdt = rhoi * db_over_rho + (drho_dt / rhoi) * bi;
    let mag_rate = bi.dot(dbdt) / rhoi - 0.5 * bi.length_squared() * drho_dt / (rhoi * rhoi);
    Rates {
        acc,
        dudt: (de - work_v) - mag_rate,
        dbdt,
        vsig,
    }
}
