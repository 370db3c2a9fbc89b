//! Density and smoothing length, solved together per particle by Newton
//! iteration (`KernelEvaluationType = 1`; seed eq. 1.12, DESIGN §2):
//! ρ_i = Σ_j m_j W(x_ij, h_i) and h_i = η (m_i/ρ_i)^(1/d), with the grad-h
//! term Ω_i = 1 + (h_i/(d ρ_i)) Σ_j m_j ∂W/∂h (Springel & Hernquist 2002).

use rayon::prelude::*;
use spmhd_engine::prelude::*;

/// Relative change of h below which the Newton iteration has converged.
const TOLERANCE: f64 = 1e-10;
const MAX_ITERATIONS: usize = 100;
/// Neighbour candidates are collected this far beyond the current support so
/// that h can grow a little without a new search.
const SEARCH_MARGIN: f64 = 1.2;

pub fn compute_density(
    mut arr: ResMut<ParticleArrays>,
    kernel: Res<KernelChoice>,
    domain: Res<Domain>,
    eta: Res<KernelEta>,
) {
    with_kernel!(kernel.0, K => solve_all::<K>(&mut arr, domain.dim, eta.0));
}

fn solve_all<K: Kernel>(arr: &mut ParticleArrays, dim: usize, eta: f64) {
    let k = KernelEval::<K>::new(dim);
    let n = arr.len();
    let (pos, mass, h0, grid) = (&arr.pos, &arr.mass, &arr.h, &arr.grid);
    let out: Vec<(f64, f64, f64)> = (0..n)
        .into_par_iter()
        .with_min_len(64)
        .map_init(Vec::new, |buf, i| {
            solve_one(
                &k,
                dim,
                eta,
                mass[i],
                h0[i],
                |radius, buf: &mut Vec<(f64, f64)>| {
                    buf.clear();
                    grid.for_each_within(pos, pos[i], radius, |j, _, _, r2| {
                        buf.push((r2.sqrt(), mass[j as usize]))
                    });
                },
                buf,
            )
        })
        .collect();
    for (i, (h, rho, omega)) in out.into_iter().enumerate() {
        arr.h[i] = h;
        arr.rho[i] = rho;
        arr.omega[i] = omega;
    }
}

/// Solves one particle; `collect(radius, buf)` fills `buf` with (r, m_j) of all
/// neighbours (the particle itself included) within `radius`.
fn solve_one<K: Kernel>(
    k: &KernelEval<K>,
    dim: usize,
    eta: f64,
    mi: f64,
    h_guess: f64,
    collect: impl Fn(f64, &mut Vec<(f64, f64)>),
    buf: &mut Vec<(f64, f64)>,
) -> (f64, f64, f64) {
    let d = dim as f64;
    let mut h = h_guess;
    let mut reach = SEARCH_MARGIN * k.support(h);
    collect(reach, buf);
    let (mut rho, mut drho_dh) = (0.0, 0.0);
    for _ in 0..MAX_ITERATIONS {
        if k.support(h) > reach {
            reach = SEARCH_MARGIN * k.support(h);
            collect(reach, buf);
        }
        rho = 0.0;
        drho_dh = 0.0;
        for &(r, mj) in buf.iter() {
            let (w, dwdh) = k.w_and_dw_dh(r, h);
            rho += mj * w;
            drho_dh += mj * dwdh;
        }
        let rho_h = mi * (eta / h).powi(dim as i32);
        let f = rho - rho_h;
        let fp = drho_dh + d * rho_h / h;
        // Newton step, kept within a factor of the current h; where the
        // derivative misbehaves, fall back to the fixed-point update.
        let mut h_new = if fp > 0.0 {
            h - f / fp
        } else {
            eta * (mi / rho.max(1e-300)).powf(1.0 / d)
        };
        h_new = h_new.clamp(0.7 * h, 1.4 * h);
        if (h_new - h).abs() < TOLERANCE * h {
            break;
        }
        h = h_new;
    }
    let omega = 1.0 + h / (d * rho) * drho_dh;
    (h, rho, omega)
}
