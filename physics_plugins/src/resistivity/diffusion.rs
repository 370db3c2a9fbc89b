//! The SPH Ohmic diffusion operator and its Joule heating.
//!
//! dB_i/dt = −2η Σ_j (m_j/ρ_j) (B_i − B_j) F_ij,  F_ij = ½(|W′(r_ij, h_i)| + |W′(r_ij, h_j)|)/r_ij ≥ 0
//!
//! (Brookshaw 1985's second derivative, the form of Price 2012, JCP 231, 759,
//! eq. 117 with a uniform η). Summed over pairs with the weights m_i/ρ_i of the
//! magnetic energy E_mag = Σ ½ (m_i/ρ_i) |B_i|², it is symmetric and negative:
//! for any field X,
//!
//! Σ_i (m_i/ρ_i) X_i·dB_i/dt = −η Σ_ij (m_i m_j/ρ_iρ_j) (X_i − X_j)·(B_i − B_j) F_ij.
//!
//! The heating du_i/dt = (η/ρ_i) Σ_j (m_j/ρ_j) (X_i − X_j)·(B_i − B_j) F_ij thus
//! returns to the gas exactly the magnetic energy removed: with X = B for the
//! rates (to the time integration's order), and with X = ½(B_old + B_new) for an
//! explicit sub-step of the field, exactly (the change of ½|B|² is
//! ½(B_old + B_new)·ΔB).

use spmhd_engine::prelude::*;

/// C of the explicit step C h²/η. The operator's largest eigenvalue is about
/// 8πW(0)η (a mode alternating between neighbours), e.g. 11.4 η/h² for the
/// 2-D cubic spline, so forward Euler is stable up to 2/λ ≈ 0.17 h²/η there;
/// 0.1 leaves room for the 3-D kernels.
pub const DEFAULT_COURANT: f64 = 0.1;

/// dB_i/dt and du_i/dt of particle i for the field `b` and the heating's
/// pair products (X_i − X_j)·(B_i − B_j) with `x` (both in sorted order), once
/// for each of the `W` weights `weights(j)` of pair (i, j) (pairs with all
/// weights zero are skipped): 1 for the rates, the pair's half steps for the
/// kicks of individual time steps.
#[inline]
pub fn ohmic_terms<const W: usize>(
    a: &ParticleArrays,
    b: &[DVec3],
    x: &[DVec3],
    eta: f64,
    i: usize,
    weights: impl Fn(usize) -> [f64; W],
) -> [(DVec3, f64); W] {
    let (bi, xi) = (b[i], x[i]);
    let mut db = [DVec3::ZERO; W];
    let mut du = [0.0; W];
    for k in a.pairs.range(i) {
        let j = a.pairs.neighbours[k] as usize;
        let w = weights(j);
        if w == [0.0; W] {
            continue;
        }
        let c = a.mass[j] / a.rho[j] * pair_factor(a, k);
        let dbij = bi - b[j];
        let heat = c * (xi - x[j]).dot(dbij);
        for q in 0..W {
            db[q] += (w[q] * c) * dbij;
            du[q] += w[q] * heat;
        }
    }
    std::array::from_fn(|q| (-2.0 * eta * db[q], eta * du[q] / a.rho[i]))
}

/// The rates [`ohmic_terms`] with unit weight.
#[inline]
pub fn ohmic_rates(
    a: &ParticleArrays,
    b: &[DVec3],
    x: &[DVec3],
    eta: f64,
    i: usize,
) -> (DVec3, f64) {
    ohmic_terms(a, b, x, eta, i, |_| [1.0])[0]
}

/// F_ij of entry k: the same bitwise from both sides of the pair.
#[inline(always)]
fn pair_factor(a: &ParticleArrays, k: usize) -> f64 {
    0.5 * (a.pairs.grad_i[k] + a.pairs.grad_j[k]) * a.pairs.inv_r[k]
}

/// The explicit diffusion step C min_i h_i²/η over fluid particles (∞ if η = 0).
pub fn explicit_step(a: &ParticleArrays, eta: f64, courant: f64) -> f64 {
    if eta <= 0.0 {
        return f64::INFINITY;
    }
    let h_min = (0..a.len())
        .filter(|&i| !a.frozen[i])
        .map(|i| a.h[i])
        .fold(f64::INFINITY, f64::min);
    courant * h_min * h_min / eta
}
