//! The Balsara (1995, J. Comput. Phys. 121, 357) switch of every particle,
//! f = |∇·v| / (|∇·v| + |∇×v| + 1e-4 c_s/h), from the MUSCL velocity gradients.
//!
//! With `Hydro.BalsaraSwitch` each pair's normal-velocity jump is scaled by
//! max(f_i, f_j) before the Riemann problem. In SPH a pure shear flow gives
//! oblique pairs a normal-velocity jump (Δv·e ≠ 0 with ∇·v = 0), and the pair
//! problem dissipates it like a compression: a shear viscosity that slows the
//! Kelvin–Helmholtz mode. f ≈ 0 in shear and ≈ 1 in shocks. Measured on KH at
//! B0 = 0, N = 64: Γ over t = 0.1–0.5 from 2.73 to 3.35 (Athena++ 4.03).

use super::gradients::PrimitiveField;
use glam::DVec3;
use rayon::prelude::*;
use spmhd_engine::particles::ParticleArrays;

/// f of every particle in the arrays (sorted order).
pub fn balsara_factors(a: &ParticleArrays, field: &PrimitiveField) -> Vec<f64> {
    (0..a.len())
        .into_par_iter()
        .with_min_len(256)
        .map(|i| {
            let g = &field.grad[i].v;
            let div = (g[0].x + g[1].y + g[2].z).abs();
            let curl = DVec3::new(g[2].y - g[1].z, g[0].z - g[2].x, g[1].x - g[0].y).length();
            let floor = 1e-4 * a.sound_speed[i] / a.h[i];
            if div + curl + floor > 0.0 {
                div / (div + curl + floor)
            } else {
                1.0
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::gspmhd::reconstruction::PrimitiveGradient;

    fn factor(grad_v: [DVec3; 3]) -> f64 {
        let mut a = ParticleArrays::default();
        a.sound_speed.push(1.0);
        a.h.push(0.1);
        a.pos.push(DVec3::ZERO);
        let field = PrimitiveField {
            state: vec![Default::default()],
            grad: vec![PrimitiveGradient {
                v: grad_v,
                ..Default::default()
            }],
        };
        balsara_factors(&a, &field)[0]
    }

    #[test]
    fn shear_is_switched_off_and_compression_kept() {
        // v = (y, 0, 0): pure shear; v = (−x, −y, 0): pure compression.
        let shear = factor([DVec3::Y, DVec3::ZERO, DVec3::ZERO]);
        let comp = factor([-DVec3::X, -DVec3::Y, DVec3::ZERO]);
        assert!(shear < 1e-12, "{shear}");
        assert!((comp - 1.0).abs() < 1e-3, "{comp}");
    }
}
