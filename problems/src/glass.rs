//! Glass initial conditions: an equal-mass, locally disordered particle
//! arrangement of uniform SPH density (no lattice directions), cut to a unit
//! sphere with exact mirror symmetry about the three mid-planes (seed §2.2.6).
//!
//! Method: particles start at random in the octant cube [0, 1]³, whose faces
//! are mirrors. Mirrors at 0 and 1 on every axis are the same as the 8 mirror
//! images of the octant filling [−1, 1]³, periodic with period 2 — so each
//! relaxation step builds that mirrored periodic set, computes the SPH density
//! of the octant's particles with the cubic spline (≈ 57 neighbours), and moves
//! them down the pressure gradient of an isothermal gas (a quenched step,
//! δx = κ h² a, a = −Σ m (1/ρ_i + 1/ρ_j) ∇W). Particles crossing a face are
//! reflected back. It stops once the rms density fluctuation is below
//! `tolerance` (measured on the mirrored periodic set: no surface). The sphere
//! is then the mirrored set cut at radius 1, so it is exactly symmetric.

use rand::{Rng, SeedableRng};
use rayon::prelude::*;
use spmhd_engine::kernels::{CubicSpline, Kernel, KernelEval};
use spmhd_engine::neighbours::CellGrid;
use spmhd_engine::prelude::*;
use std::path::Path;

/// Smoothing-length factor of the relaxation (cubic spline, ≈ 57 neighbours).
const ETA: f64 = 1.2;
/// Displacement per step in units of h² a.
const STEP: f64 = 0.1;
/// No particle moves more than this fraction of h in one step.
const MAX_MOVE: f64 = 0.1;
/// r/h of the cubic spline's steepest slope, inside which the relaxation
/// holds the slope (the Thomas–Couchman gradient).
const PAIRING_Q: f64 = 2.0 / 3.0;

/// What a relaxation reached.
#[derive(Clone, Debug)]
pub struct GlassReport {
    pub steps: usize,
    /// rms of ρ_i/⟨ρ⟩ − 1 over the periodic glass at the end.
    pub density_rms: f64,
    /// largest |ρ_i/⟨ρ⟩ − 1|.
    pub density_max: f64,
    /// The progress callback asked to stop before the tolerance was reached.
    pub interrupted: bool,
}

/// A glass sphere of unit radius centred on the origin.
#[derive(Clone, Debug)]
pub struct GlassSphere {
    pub pos: Vec<DVec3>,
    pub report: GlassReport,
}

/// Octant particles for a sphere of about `n` particles (the sphere takes
/// π/6 of the cube).
fn octant_count(n: usize) -> usize {
    ((n as f64 / 8.0) / (std::f64::consts::PI / 6.0))
        .ceil()
        .max(8.0) as usize
}

/// The octant's particles mirrored into [−1, 1]³ (8 images each, image k of
/// particle i at index 8i + k; image 0 is the particle itself).
fn mirrored(oct: &[DVec3]) -> Vec<DVec3> {
    oct.iter()
        .flat_map(|&x| {
            (0..8).map(move |k| {
                let s = |bit: usize| if k & bit != 0 { -1.0 } else { 1.0 };
                x * DVec3::new(s(1), s(2), s(4))
            })
        })
        .collect()
}

fn reflect_into_unit(mut v: f64) -> f64 {
    // Reflect at 0 and 1 (a move is far below 1, one reflection suffices).
    if v < 0.0 {
        v = -v;
    }
    if v > 1.0 {
        v = 2.0 - v;
    }
    v.clamp(0.0, 1.0)
}

/// Relaxes a glass of about `n` sphere particles (random start from `seed`)
/// until the rms density fluctuation is below `tolerance` or `max_steps`
/// steps have run; `progress(step, rms)` is called after every step and
/// stops the relaxation where it stands by returning false.
pub fn make_glass_sphere(
    n: usize,
    seed: u64,
    tolerance: f64,
    max_steps: usize,
    mut progress: impl FnMut(usize, f64) -> bool,
) -> GlassSphere {
    let n_oct = octant_count(n);
    let mut rng = rand_pcg::Pcg64::seed_from_u64(seed);
    let mut oct: Vec<DVec3> = (0..n_oct)
        .map(|_| DVec3::new(rng.random(), rng.random(), rng.random()))
        .collect();
    let domain = Domain::periodic_box(3, DVec3::splat(-1.0), DVec3::splat(1.0));
    // Uniform h: the glass has uniform density, ⟨ρ⟩ = 8 n_oct / 8 (m = 1).
    let n_total = 8 * n_oct;
    let h = ETA * (8.0 / n_total as f64).cbrt();
    let rho_mean = n_total as f64 / 8.0;
    let kernel = KernelEval::<CubicSpline>::new(3);
    let radius = CubicSpline::RADIUS * h;
    let mut steps = 0;
    let mut stats;
    let mut interrupted;
    loop {
        let all = mirrored(&oct);
        let wrapped: Vec<DVec3> = all.iter().map(|&x| domain.wrap(x)).collect();
        let (grid, perm) = CellGrid::build(&domain, &wrapped, radius);
        let sorted: Vec<DVec3> = perm.iter().map(|&r| wrapped[r as usize]).collect();
        let mut sorted_of = vec![0u32; perm.len()];
        for (s, &r) in perm.iter().enumerate() {
            sorted_of[r as usize] = s as u32;
        }
        let density = |x: DVec3| {
            let mut rho = 0.0;
            grid.for_each_within(&sorted, x, radius, |_, _, _, r2| {
                rho += kernel.w(r2.sqrt(), h)
            });
            rho
        };
        let rho_sorted: Vec<f64> = sorted.par_iter().map(|&x| density(x)).collect();
        let rho_oct: Vec<f64> = (0..n_oct)
            .map(|i| rho_sorted[sorted_of[8 * i] as usize])
            .collect();
        stats = fluctuation(&rho_oct, rho_mean);
        interrupted = !progress(steps, stats.0);
        if interrupted || stats.0 < tolerance || steps >= max_steps {
            break;
        }
        let moves: Vec<DVec3> = (0..n_oct)
            .into_par_iter()
            .map(|i| {
                let x = wrapped[8 * i];
                let rho_i = rho_oct[i];
                let mut acc = DVec3::ZERO;
                grid.for_each_within(&sorted, x, radius, |j, _, dx, r2| {
                    if r2 > 0.0 {
                        let r = r2.sqrt();
                        let rho_j = rho_sorted[j as usize];
                        // Thomas & Couchman (1992): |∂W/∂r| held at its peak
                        // (q = 2/3) inside it. The spline's own gradient
                        // vanishes as r → 0, so close pairs — above all a
                        // particle and its own mirror image across a face —
                        // felt almost no push apart and stayed paired.
                        let dw = kernel.dw_dr(r.max(PAIRING_Q * h), h);
                        acc -= (1.0 / rho_i + 1.0 / rho_j) * dw / r * dx;
                    }
                });
                // |a| ~ (δρ/ρ)/h, so the move is ~ STEP h δρ/ρ.
                let dx = STEP * h * h * acc;
                let cap = MAX_MOVE * h;
                if dx.length() > cap {
                    dx * (cap / dx.length())
                } else {
                    dx
                }
            })
            .collect();
        for (x, d) in oct.iter_mut().zip(moves) {
            let y = *x + d;
            *x = DVec3::new(
                reflect_into_unit(y.x),
                reflect_into_unit(y.y),
                reflect_into_unit(y.z),
            );
        }
        steps += 1;
    }
    let pos = mirrored(&oct)
        .into_iter()
        .filter(|x| x.length_squared() <= 1.0)
        .collect();
    GlassSphere {
        pos,
        report: GlassReport {
            steps,
            density_rms: stats.0,
            density_max: stats.1,
            interrupted,
        },
    }
}

/// (rms, max) of ρ/⟨ρ⟩ − 1.
fn fluctuation(rho: &[f64], mean: f64) -> (f64, f64) {
    let mut s2 = 0.0;
    let mut max: f64 = 0.0;
    for &r in rho {
        let d = r / mean - 1.0;
        s2 += d * d;
        max = max.max(d.abs());
    }
    ((s2 / rho.len() as f64).sqrt(), max)
}

/// Writes the sphere as an `.npz` with `pos` (N, 3), float64.
pub fn write_npz(sphere: &GlassSphere, path: &Path) -> Result<(), String> {
    use ndarray::Array2;
    use ndarray_npy::NpzWriter;
    let n = sphere.pos.len();
    let flat: Vec<f64> = sphere.pos.iter().flat_map(|x| x.to_array()).collect();
    let arr = Array2::from_shape_vec((n, 3), flat).map_err(|e| e.to_string())?;
    // A name of its own per writer: two runs making the same glass do not mix.
    static WRITER: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
    let k = WRITER.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let tmp = path.with_extension(format!("npz.{}.{k}.part", std::process::id()));
    let file = std::fs::File::create(&tmp).map_err(|e| format!("{}: {e}", tmp.display()))?;
    let mut npz = NpzWriter::new(file);
    npz.add_array("pos", &arr)
        .and_then(|_| npz.finish().map(|_| ()))
        .map_err(|e| format!("{}: {e}", tmp.display()))?;
    // Renamed into place only when complete: a killed run leaves no half file.
    std::fs::rename(&tmp, path).map_err(|e| format!("{}: {e}", path.display()))
}

/// Reads `pos` of a glass sphere written by [`write_npz`] (or any `.npz` with
/// a float64 `pos` of shape (N, 3) inside the unit sphere).
pub fn read_npz(path: &Path) -> Result<Vec<DVec3>, String> {
    use ndarray::Array2;
    use ndarray_npy::NpzReader;
    let file = std::fs::File::open(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let mut npz = NpzReader::new(file).map_err(|e| format!("{}: {e}", path.display()))?;
    let pos: Array2<f64> = npz
        .by_name("pos")
        .or_else(|_| npz.by_name("pos.npy"))
        .map_err(|e| {
            format!(
                "{}: no float64 array `pos` of shape (N, 3): {e}",
                path.display()
            )
        })?;
    if pos.ncols() != 3 {
        return Err(format!(
            "{}: `pos` has shape {:?}, expected (N, 3)",
            path.display(),
            pos.shape()
        ));
    }
    let out: Vec<DVec3> = pos
        .rows()
        .into_iter()
        .map(|r| DVec3::new(r[0], r[1], r[2]))
        .collect();
    if let Some(x) = out
        .iter()
        .find(|x| x.length().is_nan() || x.length() > 1.0 + 1e-9)
    {
        return Err(format!(
            "{}: a particle at {x} lies outside the unit sphere (a glass sphere file holds positions with |x| <= 1)",
            path.display()
        ));
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_small_glass_is_uniform_to_one_percent_and_exactly_mirror_symmetric() {
        let g = make_glass_sphere(4000, 3, 0.01, 400, |_, _| true);
        eprintln!("{:?}, {} particles", g.report, g.pos.len());
        assert!(g.report.density_rms < 0.01, "{:?}", g.report);
        let n = g.pos.len() as f64;
        assert!((n / 4000.0 - 1.0).abs() < 0.05, "{n} particles");
        // Exact symmetry: the mirror image of every particle is a particle.
        let key = |x: DVec3| x.to_array().map(f64::to_bits);
        let set: std::collections::HashSet<_> = g.pos.iter().map(|&x| key(x)).collect();
        for &x in &g.pos {
            for m in [
                DVec3::new(-1.0, 1.0, 1.0),
                DVec3::new(1.0, -1.0, 1.0),
                DVec3::new(1.0, 1.0, -1.0),
            ] {
                assert!(set.contains(&key(x * m)), "mirror of {x}");
            }
        }
        let com: DVec3 = g.pos.iter().copied().sum::<DVec3>() / n;
        assert!(com.length() < 1e-15, "centre of mass {com}");
        // No close pairs, across the mirror planes or elsewhere: a glass keeps
        // its particles about a spacing apart (the spline's own gradient
        // left pairs at 0.01 spacing and some coincident).
        let spacing = (4.0 / 3.0 * std::f64::consts::PI / n).cbrt();
        let closest = g
            .pos
            .iter()
            .enumerate()
            .flat_map(|(i, &x)| g.pos[i + 1..].iter().map(move |&y| (x - y).length()))
            .fold(f64::INFINITY, f64::min);
        assert!(
            closest > 0.4 * spacing,
            "closest pair {:.3} spacings",
            closest / spacing
        );
    }
}
