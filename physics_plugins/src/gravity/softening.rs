//! Gravity softened with the SPH kernel itself (Price & Monaghan 2007, MNRAS
//! 374, 1347): each particle is a mass spread as its kernel W(r, h), so gravity
//! and hydrodynamics are softened consistently and the force is Newtonian
//! beyond the kernel's support.
//!
//! With q = r/h and the enclosed mass fraction M(q) = 4πσ ∫₀^q f(s) s² ds
//! (Gauss's law), the softened potential and its radial derivative per unit
//! G m are φ(r, h) = Φ(q)/h and ∂φ/∂r = g(q)/h², where
//!   g(q) = M(q)/q²,   Φ(q) = −M(q)/q − 4πσ ∫_q^R f(s) s ds   (q < R),
//! and −1/r, 1/r² beyond the support R. Both are tabulated once per kernel from
//! the kernel's own shape, so every kernel of the engine has its softening
//! (for the cubic spline the table matches Price & Monaghan's closed form,
//! see the tests).

use spmhd_engine::kernels::Kernel;
use std::f64::consts::PI;

/// Table intervals over [0, R]: linear interpolation error ~ (R/N)² g''/8 ≈ 1e-7.
const TABLE_INTERVALS: usize = 4096;
/// Simpson sub-intervals per table interval for the integrals.
const QUADRATURE_STEPS: usize = 8;

/// The softened potential and force of one kernel, per unit G m.
#[derive(Clone, Debug)]
pub struct Softening {
    radius: f64,
    inv_dq: f64,
    /// g(q) at q = k dq.
    force: Vec<f64>,
    /// Φ(q) at q = k dq.
    potential: Vec<f64>,
}

impl Softening {
    /// Tabulates the softening of kernel `K` in 3-D.
    pub fn of_kernel<K: Kernel>() -> Self {
        let radius = K::RADIUS;
        let sigma = K::norm(3);
        let dq = radius / TABLE_INTERVALS as f64;
        // Simpson's rule of F over [a, a + dq].
        let simpson = |a: f64, f: &dyn Fn(f64) -> f64| -> f64 {
            let n = 2 * QUADRATURE_STEPS;
            let h = dq / n as f64;
            let mut s = f(a) + f(a + dq);
            for k in 1..n {
                s += f(a + k as f64 * h) * if k % 2 == 1 { 4.0 } else { 2.0 };
            }
            s * h / 3.0
        };
        let mass_density = |s: f64| 4.0 * PI * sigma * K::shape(s) * s * s;
        let shell = |s: f64| 4.0 * PI * sigma * K::shape(s) * s;
        let mut enclosed = vec![0.0; TABLE_INTERVALS + 1];
        for k in 0..TABLE_INTERVALS {
            enclosed[k + 1] = enclosed[k] + simpson(k as f64 * dq, &mass_density);
        }
        // Outer integral ∫_q^R f s ds, summed from the edge inwards.
        let mut outer = vec![0.0; TABLE_INTERVALS + 1];
        for k in (0..TABLE_INTERVALS).rev() {
            outer[k] = outer[k + 1] + simpson(k as f64 * dq, &shell);
        }
        // Normalise so that the mass is exactly 1 at the edge (the tables then
        // join −1/r and 1/r² continuously, whatever the quadrature error).
        let total = enclosed[TABLE_INTERVALS];
        let force = (0..=TABLE_INTERVALS)
            .map(|k| {
                let q = k as f64 * dq;
                if k == 0 {
                    0.0
                } else {
                    enclosed[k] / total / (q * q)
                }
            })
            .collect();
        let potential = (0..=TABLE_INTERVALS)
            .map(|k| {
                let q = k as f64 * dq;
                let inner = if k == 0 { 0.0 } else { enclosed[k] / total / q };
                -inner - outer[k] / total
            })
            .collect();
        Softening {
            radius,
            inv_dq: 1.0 / dq,
            force,
            potential,
        }
    }

    /// Support radius in units of h: softening acts only within R h.
    pub fn radius(&self) -> f64 {
        self.radius
    }

    #[inline(always)]
    fn lookup(&self, table: &[f64], q: f64) -> f64 {
        let x = q * self.inv_dq;
        let k = (x as usize).min(TABLE_INTERVALS - 1);
        let t = x - k as f64;
        table[k] + t * (table[k + 1] - table[k])
    }

    /// ∂φ/∂r per unit G m (positive: attraction), at separation r for smoothing length h.
    #[inline(always)]
    pub fn force(&self, r: f64, h: f64) -> f64 {
        let q = r / h;
        if q >= self.radius {
            1.0 / (r * r)
        } else {
            self.lookup(&self.force, q) / (h * h)
        }
    }

    /// ∂φ/∂h per unit G m at fixed r: −[Φ(q) + q g(q)]/h² (Φ′ = g), zero beyond
    /// the support, where φ = −1/r does not depend on h.
    #[inline(always)]
    pub fn potential_dh(&self, r: f64, h: f64) -> f64 {
        let q = r / h;
        if q >= self.radius {
            0.0
        } else {
            -(self.lookup(&self.potential, q) + q * self.lookup(&self.force, q)) / (h * h)
        }
    }

    /// The pair of particles with smoothing lengths h_i and h_j, softened
    /// symmetrically: (½[g(r, h_i) + g(r, h_j)]/r, ½[φ(r, h_i) + φ(r, h_j)])
    /// per unit G m. Most pairs a tree walk sums directly lie beyond both
    /// supports, where this is (1/r³, −1/r) with one division.
    #[inline(always)]
    pub fn pair(&self, r: f64, h_i: f64, h_j: f64) -> (f64, f64) {
        let inv_r = 1.0 / r;
        if r >= self.radius * h_i.max(h_j) {
            (inv_r * inv_r * inv_r, -inv_r)
        } else {
            (
                0.5 * (self.force(r, h_i) + self.force(r, h_j)) * inv_r,
                0.5 * (self.potential(r, h_i) + self.potential(r, h_j)),
            )
        }
    }

    /// φ per unit G m (negative), at separation r for smoothing length h.
    #[inline(always)]
    pub fn potential(&self, r: f64, h: f64) -> f64 {
        let q = r / h;
        if q >= self.radius {
            -1.0 / r
        } else {
            self.lookup(&self.potential, q) / h
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use spmhd_engine::kernels::{CubicSpline, Gaussian, WendlandC2};

    #[test]
    fn the_h_derivative_of_the_potential_matches_finite_differences() {
        let s = Softening::of_kernel::<CubicSpline>();
        for &(r, h) in &[(0.3, 1.0), (1.1, 0.8), (0.05, 0.4), (1.9, 1.0)] {
            let d = 1e-6 * h;
            let fd = (s.potential(r, h + d) - s.potential(r, h - d)) / (2.0 * d);
            let an = s.potential_dh(r, h);
            assert!(
                (an - fd).abs() < 1e-4 * (1.0 + fd.abs()),
                "r {r} h {h}: {an} against {fd}"
            );
        }
        assert_eq!(s.potential_dh(2.5, 1.0), 0.0);
    }

    /// Price & Monaghan (2007), appendix: the cubic spline's closed forms (h = 1).
    fn cubic_force(q: f64) -> f64 {
        if q < 1.0 {
            4.0 / 3.0 * q - 1.2 * q.powi(3) + 0.5 * q.powi(4)
        } else if q < 2.0 {
            8.0 / 3.0 * q - 3.0 * q * q + 1.2 * q.powi(3) - q.powi(4) / 6.0 - 1.0 / (15.0 * q * q)
        } else {
            1.0 / (q * q)
        }
    }

    fn cubic_potential(q: f64) -> f64 {
        if q < 1.0 {
            2.0 / 3.0 * q * q - 0.3 * q.powi(4) + 0.1 * q.powi(5) - 1.4
        } else if q < 2.0 {
            4.0 / 3.0 * q * q - q.powi(3) + 0.3 * q.powi(4) - q.powi(5) / 30.0 - 1.6
                + 1.0 / (15.0 * q)
        } else {
            -1.0 / q
        }
    }

    #[test]
    fn the_pair_is_the_mean_of_both_softenings() {
        let s = Softening::of_kernel::<CubicSpline>();
        for &(r, hi, hj) in &[
            (0.3, 1.0, 0.2),
            (1.5, 0.5, 1.0),
            (2.5, 1.0, 1.2),
            (3.0, 1.0, 1.4),
        ] {
            let (g_over_r, phi) = s.pair(r, hi, hj);
            let g = 0.5 * (s.force(r, hi) + s.force(r, hj));
            let p = 0.5 * (s.potential(r, hi) + s.potential(r, hj));
            assert!((g_over_r * r - g).abs() <= 1e-14 * g, "force at r {r}");
            assert!((phi - p).abs() <= 1e-14 * p.abs(), "potential at r {r}");
        }
    }

    #[test]
    fn the_cubic_spline_table_matches_the_closed_form() {
        let s = Softening::of_kernel::<CubicSpline>();
        let h = 0.7;
        for k in 0..=300 {
            let r = k as f64 * 0.01 * h + 1e-9;
            let q = r / h;
            let f = cubic_force(q) / (h * h);
            let p = cubic_potential(q) / h;
            assert!(
                (s.force(r, h) - f).abs() <= 1e-6 * f.abs().max(1e-3),
                "force at q = {q}"
            );
            assert!(
                (s.potential(r, h) - p).abs() <= 1e-7 * p.abs(),
                "potential at q = {q}"
            );
        }
    }

    #[test]
    fn every_kernel_is_newtonian_at_its_edge_and_consistent_inside() {
        fn check<K: Kernel>() {
            let s = Softening::of_kernel::<K>();
            let r_edge = K::RADIUS * (1.0 - 1e-9);
            assert!(
                (s.force(r_edge, 1.0) * r_edge * r_edge - 1.0).abs() < 1e-6,
                "{}",
                K::NAME
            );
            assert!(
                (s.potential(r_edge, 1.0) * r_edge + 1.0).abs() < 1e-6,
                "{}",
                K::NAME
            );
            // The force is the derivative of the potential (central differences
            // over many table intervals: error ~ e² Φ'''/6).
            for k in 1..40 {
                let r = k as f64 * K::RADIUS / 40.0;
                let e = 1e-2;
                let dphi = (s.potential(r + e, 1.0) - s.potential(r - e, 1.0)) / (2.0 * e);
                assert!(
                    (dphi - s.force(r, 1.0)).abs() < 1e-4,
                    "{} at r = {r}",
                    K::NAME
                );
            }
        }
        check::<CubicSpline>();
        check::<WendlandC2>();
        check::<Gaussian>();
    }
}
