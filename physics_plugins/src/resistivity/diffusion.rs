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

/// η∇²B of particle i for the field `b` (in sorted order).
#[inline]
pub fn field_rate(a: &ParticleArrays, b: &[DVec3], eta: f64, i: usize) -> DVec3 {
    let bi = b[i];
    let mut sum = DVec3::ZERO;
    for k in a.pairs.range(i) {
        let j = a.pairs.neighbours[k] as usize;
        sum += (a.mass[j] / a.rho[j] * pair_factor(a, k)) * (bi - b[j]);
    }
    -2.0 * eta * sum
}

/// The Joule heating du_i/dt for the pair products (X_i − X_j)·(B_i − B_j).
#[inline]
pub fn heating_rate(a: &ParticleArrays, b: &[DVec3], x: &[DVec3], eta: f64, i: usize) -> f64 {
    let (bi, xi) = (b[i], x[i]);
    let mut sum = 0.0;
    for k in a.pairs.range(i) {
        let j = a.pairs.neighbours[k] as usize;
        sum += a.mass[j] / a.rho[j] * pair_factor(a, k) * (xi - x[j]).dot(bi - b[j]);
    }
    eta * sum / a.rho[i]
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
