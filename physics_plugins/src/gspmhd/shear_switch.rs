//! The Balsara (1995, J. Comput. Phys. 121, 357) switch of every particle,
//! f = |∇·v| / (|∇·v| + |∇×v| + 1e-4 c_s/h), from the MUSCL velocity gradients.
//!
//! With `Hydro.BalsaraSwitch` each pair's velocity jumps are scaled by
//! max(f_i, f_j) before the pair problem ([`pair_flux`](super::pair::pair_flux)).
//! In SPH a pure shear flow gives oblique pairs a normal-velocity jump
//! (Δv·e ≠ 0 with ∇·v = 0), and the pair problem dissipates it like a
//! compression: a shear viscosity that slows the Kelvin–Helmholtz mode. With a
//! field the characteristics turn the transverse-velocity jump into B⊥*, a
//! second shear viscosity ~ |B·e| √ρ that grows with B0; it is scaled too.
//! f ≈ 0 in shear and ≈ 1 in shocks. Measured on KH at N = 64, Γ over
//! t = 0.1–0.5: B0 = 0 from 2.73 to 3.35 (Athena++ 4.03); B0 = 0.5 from 1.14
//! (normal jump only) to 2.27 (Athena++ 2.21).
//!
//! `Hydro.BalsaraFloor` keeps the factor of the normal jump ≥ f_min, and
//! `Hydro.BalsaraFloorTransverse` that of the transverse jump
//! ([`JumpScale::switched`](super::pair::JumpScale::switched)). With f = 0 on the
//! sheets nothing damps the particle-scale velocity noise there (the lattices
//! slide past each other), and it grows into a mixing layer; a floor damps the
//! noise at every resolution alike, while its viscosity on a mode of wavenumber
//! k falls off like k h.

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
            let eps = 1e-4 * a.sound_speed[i] / a.h[i];
            if div + curl + eps > 0.0 {
                div / (div + curl + eps)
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
