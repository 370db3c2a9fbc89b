//! Density and smoothing length, solved together per particle by Newton
//! iteration (`KernelEvaluationType = 1`; seed eq. 1.12, DESIGN §2), from the
//! number density n_i = Σ_j W(x_ij, h_i): ρ_i = m_i n_i and h_i = η n_i^(−1/d),
//! with the grad-h term Ω_i = 1 + (h_i/(d n_i)) Σ_j ∂W/∂h (Springel & Hernquist 2002).
//!
//! For equal masses ρ_i = m_i n_i is the seed's Σ_j m_j W_ij. Where masses
//! differ (the Rayleigh–Taylor set-up: a regular lattice, m ∝ ρ(y)) the
//! mass-weighted sum smears the mass jump at a contact over a kernel width and
//! the pair forces across it do not balance a uniform pressure (measured:
//! |a_y| up to 12 against g = 0.5 at the interface); with the number density the
//! lattice density is exact and the contact stays sharp (the volume-element
//! choice of Saitoh & Makino 2013 and Hopkins 2013 with unit weights).

use rayon::prelude::*;
use spmhd_engine::prelude::*;

/// Relative change of h below which the Newton iteration has converged.
const TOLERANCE: f64 = 1e-10;
const MAX_ITERATIONS: usize = 100;
/// Neighbour candidates are collected this far beyond the current support so
/// that h can grow a little without a new search.
const SEARCH_MARGIN: f64 = 1.05;

/// Solves every particle, or with individual time steps the rated (active)
/// ones first and then their neighbours ([`ParticleArrays::mark_near`], which
/// needs the active particles' solved h); the others keep their last solve.
pub fn compute_density(
    mut arr: ResMut<ParticleArrays>,
    kernel: Res<KernelChoice>,
    domain: Res<Domain>,
    eta: Res<KernelEta>,
) {
    with_kernel!(kernel.0, K => {
        if arr.all_rated() {
            solve_where::<K>(&mut arr, domain.dim, eta.0, |_, _| true);
        } else {
            solve_where::<K>(&mut arr, domain.dim, eta.0, |a, i| a.rated[i]);
            arr.mark_near(kernel.0.radius());
            solve_where::<K>(&mut arr, domain.dim, eta.0, |a, i| a.near[i] && !a.rated[i]);
        }
    });
}

fn solve_where<K: Kernel>(
    arr: &mut ParticleArrays,
    dim: usize,
    eta: f64,
    which: impl Fn(&ParticleArrays, usize) -> bool + Sync,
) {
    let k = KernelEval::<K>::new(dim);
    let n = arr.len();
    let a = &*arr;
    let (pos, mass, h0, search) = (&a.pos, &a.mass, &a.h, a.search());
    let out: Vec<Option<(f64, f64, f64)>> = (0..n)
        .into_par_iter()
        .with_min_len(64)
        .map_init(Vec::new, |buf, i| {
            if !which(a, i) {
                return None;
            }
            let collect = |radius: f64, buf: &mut Vec<f64>| {
                buf.clear();
                search.for_each_within(pos, pos[i], radius, |_, _, _, r2| buf.push(r2.sqrt()));
            };
            let (h, n, omega) = solve_one(&k, dim, eta, h0[i], collect, buf);
            Some((h, mass[i] * n, omega))
        })
        .collect();
    for (i, solved) in out.into_iter().enumerate() {
        if let Some((h, rho, omega)) = solved {
            arr.h[i] = h;
            arr.rho[i] = rho;
            arr.omega[i] = omega;
        }
    }
}

/// Solves one particle for (h, n, Ω); `collect(radius, buf)` fills `buf` with
/// the distances of all neighbours (the particle itself included) within `radius`.
fn solve_one<K: Kernel>(
    k: &KernelEval<K>,
    dim: usize,
    eta: f64,
    h_guess: f64,
    collect: impl Fn(f64, &mut Vec<f64>),
    buf: &mut Vec<f64>,
) -> (f64, f64, f64) {
    let d = dim as f64;
    let mut h = h_guess;
    let mut reach = SEARCH_MARGIN * k.support(h);
    collect(reach, buf);
    let (mut n, mut dn_dh) = (0.0, 0.0);
    for _ in 0..MAX_ITERATIONS {
        if k.support(h) > reach {
            reach = SEARCH_MARGIN * k.support(h);
            collect(reach, buf);
        }
        n = 0.0;
        dn_dh = 0.0;
        for &r in buf.iter() {
            let (w, dwdh) = k.w_and_dw_dh(r, h);
            n += w;
            dn_dh += dwdh;
        }
        let n_h = (eta / h).powi(dim as i32);
        let f = n - n_h;
        let fp = dn_dh + d * n_h / h;
        // Newton step, kept within a factor of the current h; where the
        // derivative misbehaves, fall back to the fixed-point update.
        let mut h_new = if fp > 0.0 {
            h - f / fp
        } else {
            eta * (1.0 / n.max(1e-300)).powf(1.0 / d)
        };
        h_new = h_new.clamp(0.7 * h, 1.4 * h);
        if (h_new - h).abs() < TOLERANCE * h {
            break;
        }
        h = h_new;
    }
    let omega = 1.0 + h / (d * n) * dn_dh;
    (h, n, omega)
}
