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

use super::predicted_density::{self, VelocityDivergence};
use crate::integrator::ParticleSteps;
use rayon::prelude::*;
use spmhd_engine::prelude::*;

/// Relative change of h below which the Newton iteration has converged.
const TOLERANCE: f64 = 1e-10;
const MAX_ITERATIONS: usize = 100;
/// Neighbour candidates are collected this far beyond the current support so
/// that h can grow a little without a new search.
const SEARCH_MARGIN: f64 = 1.05;

/// The smallest η for which h = η n^(−1/d) can be solved: below it a
/// particle's own kernel term W(0, h) alone exceeds the number density η asks
/// for at every h (both scale as h^(−d)). With 5% to spare.
pub fn smallest_eta(kernel: KernelKind, dim: usize) -> f64 {
    with_kernel!(kernel, K => {
        let w0 = KernelEval::<K>::new(dim).w(0.0, 1.0);
        1.05 * w0.powf(1.0 / dim as f64)
    })
}

/// Refuses a `Hydro.KernelEta` that no smoothing length can satisfy.
pub fn check_kernel_eta(
    domain: Res<Domain>,
    kernel: Res<KernelChoice>,
    eta: Res<KernelEta>,
    earlier: Option<Res<SetupError>>,
    mut commands: Commands,
) {
    let least = smallest_eta(kernel.0, domain.dim);
    if earlier.is_none() && eta.0 < least {
        commands.insert_resource(SetupError(format!(
            "Hydro.KernelEta = {}: too small for the {} kernel in {}-D (below {least:.3} a particle's \
             own kernel alone outweighs the density η asks for, so no h solves it); the default is 1.2",
            eta.0,
            kernel.0.name(),
            domain.dim
        )));
    }
}

/// Solves every particle, or with individual time steps the rated (active)
/// ones from their predicted h and the boundary ones, the others keeping their predicted h and ρ
/// ([`predicted_density`]). A particle whose h has
/// no solution stops the run ([`StepFailure`]).
pub fn compute_density(
    mut sorted: Sorted<&VelocityDivergence>,
    steps: ParticleSteps,
    kernel: Res<KernelChoice>,
    domain: Res<Domain>,
    eta: Res<KernelEta>,
    mut commands: Commands,
) {
    if steps.individual() {
        predicted_density::predict(&mut sorted, &steps, domain.dim);
    }
    let arr = sorted.arrays_mut();
    let failed = with_kernel!(kernel.0, K => {
        if arr.all_rated() {
            solve_where::<K>(arr, domain.dim, eta.0, |_, _| true)
        } else {
            // Boundary particles are never rated (they take no steps) but
            // are solved every evaluation, as in a global step: the walls'
            // ρ and P push on the fluid next to them.
            solve_where::<K>(arr, domain.dim, eta.0, |a, i| a.density_solved(i))
        }
    });
    if let Some(why) = failed {
        commands.insert_resource(StepFailure(why));
    }
}

/// A particle's (h, ρ, Ω), or why it has none.
type Solved = Result<(f64, f64, f64), String>;

/// Solves the particles `which` selects; on failure, what failed (for the
/// lowest particle id among the failures) and how many did.
fn solve_where<K: Kernel>(
    arr: &mut ParticleArrays,
    dim: usize,
    eta: f64,
    which: impl Fn(&ParticleArrays, usize) -> bool + Sync,
) -> Option<String> {
    let k = KernelEval::<K>::new(dim);
    let n = arr.len();
    let a = &*arr;
    let (pos, mass, h0, search) = (&a.pos, &a.mass, &a.h, a.search());
    // The kernel may not reach past the images the search can code.
    let h_cap = search.max_radius() / (SEARCH_MARGIN * K::RADIUS);
    let out: Vec<Option<Solved>> = (0..n)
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
            let solved = solve_one(&k, dim, eta, h0[i], h_cap, collect, buf);
            Some(solved.map(|(h, n, omega)| (h, mass[i] * n, omega)))
        })
        .collect();
    let mut failure: Option<(u64, String)> = None;
    let mut failures = 0usize;
    for (i, solved) in out.into_iter().enumerate() {
        match solved {
            Some(Ok((h, rho, omega))) => {
                arr.h[i] = h;
                arr.rho[i] = rho;
                arr.omega[i] = omega;
            }
            Some(Err(why)) => {
                failures += 1;
                if failure.as_ref().is_none_or(|f| arr.id[i] < f.0) {
                    let x = arr.pos[i];
                    let at = format!(
                        "particle id {} at ({:.4e}, {:.4e}, {:.4e})",
                        arr.id[i], x.x, x.y, x.z
                    );
                    failure = Some((arr.id[i], format!("{at}: {why}")));
                }
            }
            None => {}
        }
    }
    failure.map(|(_, why)| format!("density: {why} ({failures} particle(s) failed)"))
}

/// Solves one particle for (h, n, Ω); `collect(radius, buf)` fills `buf` with
/// the distances of all neighbours (the particle itself included) within
/// `radius`. An h that cannot be solved for (it collapses onto the particle
/// alone, grows past `h_cap`, or does not settle) is an error saying which.
fn solve_one<K: Kernel>(
    k: &KernelEval<K>,
    dim: usize,
    eta: f64,
    h_guess: f64,
    h_cap: f64,
    collect: impl Fn(f64, &mut Vec<f64>),
    buf: &mut Vec<f64>,
) -> Result<(f64, f64, f64), String> {
    if !(h_guess.is_finite() && h_guess > 0.0) {
        return Err(format!(
            "smoothing length h = {h_guess:e} is not a positive number"
        ));
    }
    let d = dim as f64;
    let mut h = h_guess.min(h_cap);
    let mut reach = SEARCH_MARGIN * k.support(h);
    collect(reach, buf);
    let (mut n, mut dn_dh) = (0.0, 0.0);
    let mut converged = false;
    let mut residual = 0.0;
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
        residual = f / n_h;
        let fp = dn_dh + d * n_h / h;
        // Newton step, kept within a factor of the current h; where the
        // derivative misbehaves, fall back to the fixed-point update.
        let mut h_new = if fp > 0.0 {
            h - f / fp
        } else {
            eta * (1.0 / n.max(1e-300)).powf(1.0 / d)
        };
        h_new = h_new.clamp(0.7 * h, 1.4 * h).min(h_cap);
        if (h_new - h).abs() < TOLERANCE * h {
            converged = true;
            break;
        }
        h = h_new;
    }
    // Unsettled after every iteration with the density still far off: no h
    // solves this particle (a settled or nearly settled h is used as before).
    let settled = residual.abs() < 0.5; // false for a NaN residual too
    if !converged && !settled {
        let why = if buf.len() <= 1 {
            format!(
                "no neighbour within its kernel as h shrank to {h:.3e} (Hydro.KernelEta = {eta} \
                 is too small for this kernel, or the particle is isolated)"
            )
        } else if h >= h_cap {
            format!(
                "h grew to {h:.3e}, where its kernel spans several periodic boxes (too few \
                 particles or too low a density for the box)"
            )
        } else {
            format!(
                "h does not settle (h = {h:.3e}, {} neighbours, number density {n:.3e} against \
                 the {:.3e} that η asks for: coincident particles?)",
                buf.len() - 1,
                (eta / h).powi(dim as i32)
            )
        };
        return Err(why);
    }
    let omega = 1.0 + h / (d * n) * dn_dh;
    Ok((h, n, omega))
}
