//! The transverse part of the pair problem by the method of characteristics
//! (Iwasaki & Inutsuka 2011; DESIGN §2): along the Alfvén characteristics the
//! Riemann invariants v⊥ ∓ B⊥/√ρ are carried from each side, giving the
//! interface transverse velocity and field.

use glam::DVec3;

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Transverse {
    /// Interface transverse velocity v⊥*.
    pub v: DVec3,
    /// Interface transverse field B⊥*.
    pub b: DVec3,
    /// The upwind part of v⊥*: sgn(B∥)(B⊥R − B⊥L)/(√ρL + √ρR). It is the same
    /// vector whichever particle is called L; the induction equation uses it.
    pub upwind: DVec3,
}

/// sgn(x), with sgn(0) = 0 so that an unmagnetised pair gets no upwinding.
#[inline(always)]
pub fn sign(x: f64) -> f64 {
    if x > 0.0 {
        1.0
    } else if x < 0.0 {
        -1.0
    } else {
        0.0
    }
}

/// v⊥* = (√ρL v⊥L + √ρR v⊥R + sgn(B∥)(B⊥R − B⊥L)) / (√ρL + √ρR),
/// B⊥* = (√ρR B⊥L + √ρL B⊥R + sgn(B∥)√(ρLρR)(v⊥R − v⊥L)) / (√ρL + √ρR).
#[inline(always)]
pub fn solve(
    rho_l: f64,
    rho_r: f64,
    v_l: DVec3,
    v_r: DVec3,
    b_l: DVec3,
    b_r: DVec3,
    b_par: f64,
) -> Transverse {
    let sl = rho_l.sqrt();
    let sr = rho_r.sqrt();
    let inv = 1.0 / (sl + sr);
    let s = sign(b_par);
    let upwind = (s * inv) * (b_r - b_l);
    Transverse {
        v: (sl * v_l + sr * v_r) * inv + upwind,
        b: (sr * b_l + sl * b_r + (s * sl * sr) * (v_r - v_l)) * inv,
        upwind,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn alfven_wave_travelling_right_is_carried_from_the_left() {
        // A right-going Alfvén wave (along +B∥) has v⊥ = −B⊥/√ρ: its invariant
        // v⊥ + B⊥/√ρ is zero on both sides, and the interface takes the left state.
        let (rho, b_par) = (1.0, 1.0);
        let b_l = DVec3::new(0.0, 0.3, 0.1);
        let b_r = DVec3::new(0.0, -0.2, 0.05);
        let t = solve(rho, rho, -b_l, -b_r, b_l, b_r, b_par);
        assert!((t.b - b_l).length() < 1e-15, "{:?}", t.b);
        assert!((t.v + b_l).length() < 1e-15, "{:?}", t.v);
    }

    #[test]
    fn unmagnetised_pair_averages() {
        let t = solve(1.0, 4.0, DVec3::X, DVec3::Y, DVec3::ZERO, DVec3::ZERO, 0.0);
        assert!((t.v - (DVec3::X + 2.0 * DVec3::Y) / 3.0).length() < 1e-15);
        assert_eq!(t.upwind, DVec3::ZERO);
    }

    #[test]
    fn relabelling_the_pair_keeps_the_interface_state_bitwise() {
        let (rl, rr) = (1.3, 0.6);
        let (vl, vr) = (DVec3::new(0.1, 0.2, -0.3), DVec3::new(-0.4, 0.0, 0.25));
        let (bl, br) = (DVec3::new(0.0, 1.1, 0.2), DVec3::new(0.5, -0.3, 0.0));
        let a = solve(rl, rr, vl, vr, bl, br, 0.7);
        let b = solve(rr, rl, vr, vl, br, bl, -0.7);
        assert_eq!(a.upwind, b.upwind);
        assert!((a.v - b.v).length() < 1e-15 && (a.b - b.b).length() < 1e-15);
    }
}
