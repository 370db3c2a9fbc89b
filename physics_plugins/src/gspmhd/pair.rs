//! The interface state of one particle pair and the fluxes it gives:
//! longitudinal Riemann problem ([`super::riemann`]) plus transverse
//! characteristics ([`super::characteristics`]), combined into
//! the interface traction T*·e (DESIGN §1–2, seed eq. 1.13).

use super::characteristics;
use super::reconstruction::Primitive;
use super::riemann::{self, LagrangianState};
use crate::eos::Gammas;
use glam::DVec3;
use rayon::prelude::*;
use std::ops::{Add, Mul, Sub};

/// What a pair exchanges, for the orientation e = L → R.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PairFlux {
    /// T*·e = (P*_tot − B∥²/2) e − B∥ B⊥*. Flips sign with e.
    pub traction: DVec3,
    /// sgn(B∥)(B⊥R − B⊥L)/(√ρL + √ρR); independent of the orientation.
    pub upwind: DVec3,
    /// (B_R − B_L)·e of the reconstructed states, the jump that the (B∥, ψ)
    /// Riemann problem of the cleaning upwinds; independent of the orientation.
    pub bn_jump: f64,
    /// v*·e, the interface's normal velocity of the longitudinal problem. Flips sign with e.
    pub v_star: f64,
}

impl PairFlux {
    pub const ZERO: PairFlux = PairFlux {
        traction: DVec3::ZERO,
        upwind: DVec3::ZERO,
        bn_jump: 0.0,
        v_star: 0.0,
    };
}

/// Fast magnetosonic speed along a direction with normal field `bn`:
/// c_f² = ½[a² + b² + √((a² + b²)² − 4a² bn²/ρ)], a² = γP/ρ, b² = B²/ρ.
#[inline(always)]
pub fn fast_speed_along(gamma: f64, p: f64, rho: f64, b2: f64, bn: f64) -> f64 {
    let a2 = gamma * p / rho;
    let s = a2 + b2 / rho;
    let disc = (s * s - 4.0 * a2 * bn * bn / rho).max(0.0);
    (0.5 * (s + disc.sqrt())).sqrt()
}

/// Largest fast speed over directions, √(c_s² + v_A²).
#[inline(always)]
pub fn fast_speed_max(gamma: f64, p: f64, rho: f64, b2: f64) -> f64 {
    ((gamma * p + b2) / rho).sqrt()
}

/// √(c_s² + v_A²) of every particle in the arrays (sorted order).
pub fn fast_speeds(arr: &spmhd_engine::particles::ParticleArrays, gamma: Gammas) -> Vec<f64> {
    (0..arr.len())
        .into_par_iter()
        .with_min_len(1024)
        .map(|i| {
            fast_speed_max(
                gamma.of(i),
                arr.pressure[i],
                arr.rho[i],
                arr.b[i].length_squared(),
            )
        })
        .collect()
}

#[inline(always)]
fn lagrangian_side(q: &Primitive, vn: f64, bn: f64, bt: DVec3, gamma: f64) -> LagrangianState {
    let bt2 = bt.length_squared();
    let p_tot = q.p + 0.5 * bt2;
    let cf = fast_speed_along(gamma, q.p, q.rho, bn * bn + bt2, bn);
    LagrangianState {
        rho: q.rho,
        v: vn,
        p: p_tot,
        c: q.rho * cf,
        // Perpendicular compression: d P_tot / d ln ρ = γP + B⊥² (B⊥ ∝ ρ).
        gamma: (gamma * q.p + bt2) / p_tot,
    }
}

/// Mach number of a pair, min(1, |v_L − v_R|/c) with c the smaller fast speed
/// of the two sides: the factor by which the low-Mach correction scales the
/// normal-velocity jump. After Thornber et al. (2008, JCP 227, 4873), who scale
/// the reconstructed jump by the local Mach number; the relative velocity keeps
/// it Galilean invariant, as a Lagrangian scheme needs.
#[inline(always)]
fn pair_mach(l: &Primitive, r: &Primitive, gamma: f64) -> f64 {
    let c = fast_speed_max(gamma, l.p, l.rho, l.b.length_squared()).min(fast_speed_max(
        gamma,
        r.p,
        r.rho,
        r.b.length_squared(),
    ));
    ((l.v - r.v).length() / c).min(1.0)
}

/// How a pair's velocity jumps are scaled before the pair problem.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JumpScale {
    /// Multiply the normal jump by `pair_mach` (`Hydro.LowMachCorrection`).
    pub low_mach: bool,
    /// A further factor in [0, 1] of the normal-velocity jump, the pair's shear
    /// switch with its floor (1 = none).
    pub normal: f64,
    /// The factor in [0, 1] of the transverse-velocity jump that the
    /// characteristics turn into B⊥*, the Alfvénic part of the pair's shear
    /// viscosity: the shear switch with its own, lower floor (1 = none).
    pub transverse: f64,
}

impl JumpScale {
    /// The seed's scheme: jumps as reconstructed.
    pub const NONE: JumpScale = JumpScale {
        low_mach: false,
        normal: 1.0,
        transverse: 1.0,
    };

    /// The scaling of a pair whose larger Balsara factor is `f`, each jump's
    /// factor kept above its floor.
    pub fn switched(low_mach: bool, f: f64, floors: BalsaraFloors) -> JumpScale {
        JumpScale {
            low_mach,
            normal: f.max(floors.normal),
            transverse: f.max(floors.transverse),
        }
    }
}

/// Lower bounds of the Balsara factor of the two velocity jumps
/// (`Hydro.BalsaraFloor`, `Hydro.BalsaraFloorTransverse`). They are there to
/// damp the particle-scale velocity noise of sheared lattices. On the
/// transverse jump a floor is an Alfvénic shear viscosity ~ |B∥|√ρ that grows
/// with the field, so it is kept lower (KH at N = 64, B0 = 0.5: Γ 0.72 of
/// Athena++'s with 0.25 on both jumps, 0.82 with 0.1 on the transverse one, 0.86
/// with none; but with none, B0 = 0.8 at N = 48 bursts to 1.4 E_kin,y(0)).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BalsaraFloors {
    pub normal: f64,
    pub transverse: f64,
}

/// a and b moved towards their mean so that b − a becomes z (b − a).
#[inline(always)]
fn scale_jump<T>(a: T, b: T, z: f64) -> (T, T)
where
    T: Copy + Add<Output = T> + Sub<Output = T> + Mul<f64, Output = T>,
{
    if z < 1.0 {
        let mean = (a + b) * 0.5;
        (mean + (a - mean) * z, mean + (b - mean) * z)
    } else {
        (a, b)
    }
}

/// Solves the pair problem between reconstructed states `l` and `r`, e from L to R.
/// With `scale.low_mach`, the normal velocities enter the longitudinal problem with
/// their jump scaled by `pair_mach`: the interface pressure's dissipative part
/// ρc Δv∥ becomes ~ρ |Δv| Δv∥, so slow shear and buoyant flows (KH, RT) are not
/// damped at the sound speed while shocks (|Δv| ≳ c) are solved as before.
/// `scale.normal` multiplies the jump further (the Balsara switch of the pair),
/// and `scale.transverse` the transverse-velocity jump of the characteristics: B⊥* carries
/// sgn(B∥)√(ρLρR)(v⊥R − v⊥L)/(√ρL + √ρR), so the traction −B∥B⊥* holds a shear
/// viscosity ~ ρ|B∥|/√ρ Δv⊥. Across a KH sheet with B along the flow, a grid's
/// faces parallel to the sheet have B∥ = 0 and no such term; SPH's oblique pairs
/// have B∥ ≠ 0 and Δv⊥ ≠ 0 and damp the sheet more the stronger the field.
#[inline]
pub fn pair_flux(l: &Primitive, r: &Primitive, e: DVec3, gamma: f64, scale: JumpScale) -> PairFlux {
    let bn_l = l.b.dot(e);
    let bn_r = r.b.dot(e);
    // B∥ is continuous across the pair: take the mean of the two sides.
    let bn = 0.5 * (bn_l + bn_r);
    let bt_l = l.b - bn_l * e;
    let bt_r = r.b - bn_r * e;
    let (vn_l, vn_r) = (l.v.dot(e), r.v.dot(e));
    let vt_l = l.v - vn_l * e;
    let vt_r = r.v - vn_r * e;
    let z = if scale.low_mach {
        pair_mach(l, r, gamma) * scale.normal
    } else {
        scale.normal
    };
    let (vn_l, vn_r) = scale_jump(vn_l, vn_r, z);
    let (vt_l, vt_r) = scale_jump(vt_l, vt_r, scale.transverse);

    let star = riemann::solve(
        &lagrangian_side(l, vn_l, bn, bt_l, gamma),
        &lagrangian_side(r, vn_r, bn, bt_r, gamma),
    );
    let t = characteristics::solve(l.rho, r.rho, vt_l, vt_r, bt_l, bt_r, bn);
    let p_eff = star.p - 0.5 * bn * bn;
    PairFlux {
        traction: p_eff * e - bn * t.b,
        upwind: t.upwind,
        bn_jump: bn_r - bn_l,
        v_star: star.v,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const G: f64 = 5.0 / 3.0;

    fn state(rho: f64, p: f64, v: DVec3, b: DVec3) -> Primitive {
        Primitive { rho, p, v, b }
    }

    #[test]
    fn pure_shear_pair_exchanges_only_pressure() {
        let e = DVec3::X;
        let l = state(1.0, 1.0, DVec3::new(0.0, 1.0, 0.0), DVec3::ZERO);
        let r = state(1.0, 1.0, DVec3::new(0.0, -1.0, 0.5), DVec3::ZERO);
        let f = pair_flux(&l, &r, e, G, JumpScale::NONE);
        assert!((f.traction - DVec3::X).length() < 1e-14, "{:?}", f.traction);
        assert_eq!(f.upwind, DVec3::ZERO);
    }

    #[test]
    fn symmetric_compression_pushes_apart_along_the_axis() {
        let e = DVec3::new(0.6, 0.8, 0.0);
        let b = DVec3::new(0.0, 0.0, 0.7);
        let l = state(1.0, 1.0, e, b);
        let r = state(1.0, 1.0, -e, b);
        let f = pair_flux(&l, &r, e, G, JumpScale::NONE);
        let p_tot = 1.0 + 0.5 * 0.49;
        let along = f.traction.dot(e);
        assert!(along > 1.5 * p_tot, "compression must raise P_tot: {along}");
        assert!((f.traction - along * e).length() < 1e-14);
    }

    #[test]
    fn strongly_magnetised_states_keep_positive_pressure() {
        // β ~ 1e-4 across a compressive and an expanding pair.
        let e = DVec3::X;
        let b = DVec3::new(3.0, 30.0, -10.0);
        for dv in [-5.0, -1.0, 1.0, 5.0] {
            let l = state(1.0, 0.01, DVec3::new(dv, 0.5, 0.0), b);
            let r = state(0.3, 0.002, DVec3::new(-dv, -0.5, 0.0), b * 1.1);
            let f = pair_flux(&l, &r, e, G, JumpScale::NONE);
            let bn = 0.5 * (l.b.x + r.b.x);
            let p_star = f.traction.dot(e) + 0.5 * bn * bn;
            assert!(p_star >= 0.0 && f.traction.is_finite() && f.upwind.is_finite());
        }
    }

    #[test]
    fn reversing_the_pair_negates_the_fluxes() {
        let l = state(
            1.2,
            0.8,
            DVec3::new(0.1, -0.2, 0.3),
            DVec3::new(0.5, 1.0, -0.2),
        );
        let r = state(
            0.7,
            1.1,
            DVec3::new(-0.3, 0.1, 0.0),
            DVec3::new(0.4, 0.8, 0.1),
        );
        let e = DVec3::new(0.8, -0.6, 0.0);
        // With and without the low-Mach correction.
        for low_mach in [false, true] {
            let scale = JumpScale {
                low_mach,
                normal: 0.7,
                transverse: 0.6,
            };
            let a = pair_flux(&l, &r, e, G, scale);
            let b = pair_flux(&r, &l, -e, G, scale);
            assert!((a.traction + b.traction).length() < 1e-14);
            assert!((a.upwind - b.upwind).length() < 1e-14);
            assert!((a.bn_jump - b.bn_jump).abs() < 1e-14);
        }
    }

    #[test]
    fn low_mach_correction_scales_slow_dissipation_and_leaves_shocks_alone() {
        let e = DVec3::X;
        let b = DVec3::ZERO;
        let p_star = |dv: f64, low_mach: bool| {
            let l = state(1.0, 1.0, DVec3::new(dv, 0.2, 0.0), b);
            let r = state(1.0, 1.0, DVec3::new(-dv, 0.2, 0.0), b);
            let scale = JumpScale {
                low_mach,
                ..JumpScale::NONE
            };
            pair_flux(&l, &r, e, G, scale).traction.x
        };
        let cs = G.sqrt();
        // Slow compression: the excess over P = 1 shrinks by z = 2 dv / c_s (to the
        // nonlinearity of the two-shock wave speeds).
        let dv = 0.01;
        let ratio = (p_star(dv, true) - 1.0) / (p_star(dv, false) - 1.0);
        assert!((ratio - 2.0 * dv / cs).abs() < 0.02 * ratio, "{ratio}");
        // Colliding at more than the sound speed: the same strong shock as before.
        assert_eq!(p_star(1.0, true), p_star(1.0, false));
    }

    #[test]
    fn shear_switch_removes_the_alfvenic_shear_viscosity() {
        // Oblique field, transverse velocities ±0.5: the characteristics add
        // −B∥ sgn(B∥)√ρ Δv⊥/2 to the traction unless the shear factor is 0.
        let e = DVec3::X;
        let b = DVec3::new(0.4, 0.3, 0.0);
        let l = state(1.0, 1.0, DVec3::new(0.0, -0.5, 0.0), b);
        let r = state(1.0, 1.0, DVec3::new(0.0, 0.5, 0.0), b);
        let still = state(1.0, 1.0, DVec3::ZERO, b);
        // A pure shear (f = 0) with no transverse floor: some normal-jump
        // dissipation is kept, none of the Alfvénic one.
        let floors = BalsaraFloors {
            normal: 0.25,
            transverse: 0.0,
        };
        let off = JumpScale::switched(false, 0.0, floors);
        assert_eq!((off.normal, off.transverse), (0.25, 0.0));
        let at_rest = pair_flux(&still, &still, e, G, JumpScale::NONE).traction;
        let sheared = pair_flux(&l, &r, e, G, JumpScale::NONE).traction;
        let switched = pair_flux(&l, &r, e, G, off).traction;
        let viscous = -0.4 * 0.5 * DVec3::Y;
        assert!(
            (sheared - at_rest - viscous).length() < 1e-14,
            "{sheared:?}"
        );
        assert!((switched - at_rest).length() < 1e-14, "{switched:?}");
    }

    #[test]
    fn fast_speed_limits() {
        // Along B: max(c_s, v_A); across B: √(c_s² + v_A²).
        let (p, rho) = (0.6, 1.0);
        let cs = (G * p / rho).sqrt();
        assert!((fast_speed_along(G, p, rho, 4.0, 2.0) - 2.0f64.max(cs)).abs() < 1e-14);
        assert!((fast_speed_along(G, p, rho, 4.0, 0.0) - (cs * cs + 4.0).sqrt()).abs() < 1e-14);
    }
}
