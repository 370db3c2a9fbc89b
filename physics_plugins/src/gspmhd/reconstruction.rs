//! MUSCL reconstruction of the primitive state from a particle to the pair
//! midpoint (x_i + x_j)/2, with the seed's monotonicity rule: a reconstructed
//! value that leaves the interval spanned by the two particles falls back to the
//! particle's own value (first order there).

use glam::DVec3;

/// Primitive state ρ, P, v, B.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Primitive {
    pub rho: f64,
    pub p: f64,
    pub v: DVec3,
    pub b: DVec3,
}

/// Gradients of every primitive component: ∇ρ, ∇P, ∇v_x, ∇v_y, ∇v_z, ∇B_x, ∇B_y, ∇B_z.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PrimitiveGradient {
    pub rho: DVec3,
    pub p: DVec3,
    pub v: [DVec3; 3],
    pub b: [DVec3; 3],
}

#[inline(always)]
fn limited(qi: f64, qj: f64, dq: f64) -> f64 {
    let q = qi + dq;
    if q >= qi.min(qj) && q <= qi.max(qj) {
        q
    } else {
        qi
    }
}

#[inline(always)]
fn limited_vec(qi: DVec3, qj: DVec3, g: &[DVec3; 3], half: DVec3) -> DVec3 {
    DVec3::new(
        limited(qi.x, qj.x, g[0].dot(half)),
        limited(qi.y, qj.y, g[1].dot(half)),
        limited(qi.z, qj.z, g[2].dot(half)),
    )
}

/// State of particle i at the midpoint, `half` = (x_j − x_i)/2 (image of j).
#[inline(always)]
pub fn reconstruct(
    qi: &Primitive,
    gi: &PrimitiveGradient,
    qj: &Primitive,
    half: DVec3,
) -> Primitive {
    Primitive {
        rho: limited(qi.rho, qj.rho, gi.rho.dot(half)),
        p: limited(qi.p, qj.p, gi.p.dot(half)),
        v: limited_vec(qi.v, qj.v, &gi.v, half),
        b: limited_vec(qi.b, qj.b, &gi.b, half),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn linear_field_is_reconstructed_exactly_and_extrema_fall_back() {
        let g = PrimitiveGradient {
            rho: DVec3::new(2.0, 0.0, 0.0),
            ..Default::default()
        };
        let qi = Primitive {
            rho: 1.0,
            p: 1.0,
            ..Default::default()
        };
        let qj = Primitive {
            rho: 1.2,
            p: 1.0,
            ..Default::default()
        };
        let half = DVec3::new(0.05, 0.0, 0.0);
        assert!((reconstruct(&qi, &g, &qj, half).rho - 1.1).abs() < 1e-15);
        // Gradient pointing the other way from the neighbour: first order.
        let qj = Primitive { rho: 0.9, ..qj };
        assert_eq!(reconstruct(&qi, &g, &qj, half).rho, 1.0);
    }
}
