//! Gradients of the primitive variables for the MUSCL reconstruction.
//!
//! Linearly exact SPH gradient: ∇Q_i = M_i⁻¹ Σ_j V_j (Q_j − Q_i) ∇_iW(h_i),
//! M_i = Σ_j V_j ∇_iW(h_i) ⊗ (x_j − x_i), V_j = m_j/ρ_j. Where M_i is
//! ill-conditioned the standard estimate (1/(Ω_iρ_i)) Σ_j m_j (Q_j − Q_i) ∇_iW is used.

use super::reconstruction::{Primitive, PrimitiveGradient};
use glam::{DMat3, DVec3};
use rayon::prelude::*;
use spmhd_engine::decomposition::step::{HaloRows, Shared};
use spmhd_engine::neighbours::image_dx;
use spmhd_engine::prelude::*;

/// Per-particle primitive states and their gradients, in sorted order: the
/// gradients of the rated particles (and of boundary ones) from
/// this evaluation; with individual time steps those of their other
/// neighbours from their last evaluation ([`kept_gradients`](super::kept_gradients)),
/// the others' are zero (no pair of theirs is solved).
#[derive(Resource, Default)]
pub struct PrimitiveField {
    pub state: Vec<Primitive>,
    pub grad: Vec<PrimitiveGradient>,
}

/// The owners' gradients into the halo rows (runs on several ranks): the
/// pairs across a rank border reconstruct from them.
pub fn share_gradients(
    halo: HaloRows,
    arr: Res<ParticleArrays>,
    mut field: ResMut<PrimitiveField>,
) {
    halo.share(&arr, &mut field.grad);
}

impl Shared for PrimitiveGradient {
    const LEN: usize = 24;
    fn write(&self, out: &mut Vec<f64>) {
        for g in [
            self.rho, self.p, self.v[0], self.v[1], self.v[2], self.b[0], self.b[1], self.b[2],
        ] {
            out.extend(g.to_array());
        }
    }
    fn read(v: &[f64]) -> PrimitiveGradient {
        let g = |k: usize| DVec3::from_slice(&v[3 * k..3 * k + 3]);
        PrimitiveGradient {
            rho: g(0),
            p: g(1),
            v: [g(2), g(3), g(4)],
            b: [g(5), g(6), g(7)],
        }
    }
}

pub fn compute_gradients(
    arr: Res<ParticleArrays>,
    domain: Res<Domain>,
    mut field: ResMut<PrimitiveField>,
) {
    let field = &mut *field;
    field.state.clear();
    field.state.extend((0..arr.len()).map(|i| Primitive {
        rho: arr.rho[i],
        p: arr.pressure[i],
        v: arr.vel[i],
        b: arr.b[i],
    }));
    let state = &field.state;
    // Into the existing buffer: no fresh 50 MB allocation (page faults) per 3-D step.
    (0..arr.len())
        .into_par_iter()
        .with_min_len(64)
        .map(|i| {
            // Only these have lists of all their neighbours; a halo row's
            // come from its owner (`share_gradients`).
            if (arr.rated[i] || arr.frozen[i]) && !arr.halo[i] {
                gradient_of(&arr, state, i, domain.dim)
            } else {
                PrimitiveGradient::default()
            }
        })
        .collect_into_vec(&mut field.grad);
}

fn gradient_of(
    arr: &ParticleArrays,
    state: &[Primitive],
    i: usize,
    dim: usize,
) -> PrimitiveGradient {
    let (xi, qi) = (arr.pos[i], state[i]);
    let mut m = DMat3::ZERO;
    let mut s = [DVec3::ZERO; 8];
    for kk in arr.pairs.range(i) {
        let j = arr.pairs.neighbours[kk] as usize;
        let dx = image_dx(xi, arr.pos[j], arr.grid.shift(arr.pairs.images[kk]));
        let dw = arr.pairs.grad_i[kk];
        if dw == 0.0 {
            continue;
        }
        // ∇_iW(h_i) = (x_i − x_j)/r ∂W/∂r, with ∂W/∂r = −dw.
        let grad_w = dx * (-dw * arr.pairs.inv_r[kk]);
        let vj = arr.mass[j] / arr.rho[j];
        let wv = vj * grad_w;
        // Outer product ∇W ⊗ (x_j − x_i): columns are ∇W scaled by −dx components.
        m += DMat3::from_cols(wv * -dx.x, wv * -dx.y, wv * -dx.z);
        let qj = state[j];
        let d = [
            qj.rho - qi.rho,
            qj.p - qi.p,
            qj.v.x - qi.v.x,
            qj.v.y - qi.v.y,
            qj.v.z - qi.v.z,
            qj.b.x - qi.b.x,
            qj.b.y - qi.b.y,
            qj.b.z - qi.b.z,
        ];
        for (sa, da) in s.iter_mut().zip(d) {
            *sa += da * wv;
        }
    }
    if dim == 2 {
        m.z_axis = DVec3::Z;
    }
    // M maps the true gradient g to the sum: S = M g, with M_ab = Σ V (∇W)_a (dx_ji)_b.
    let det = m.determinant();
    let scale =
        m.x_axis.length() * m.y_axis.length() * if dim == 3 { m.z_axis.length() } else { 1.0 };
    let g: [DVec3; 8] = if det.abs() > 1e-3 * scale && det.is_finite() {
        let inv = m.inverse();
        s.map(|v| inv * v)
    } else {
        // Standard estimate Σ m_j (Q_j − Q_i) ∇W / (Ω_i ρ_i), with m_j/ρ_i ≈ V_j.
        let f = 1.0 / arr.omega[i];
        s.map(|v| v * f)
    };
    PrimitiveGradient {
        rho: g[0],
        p: g[1],
        v: [g[2], g[3], g[4]],
        b: [g[5], g[6], g[7]],
    }
}
