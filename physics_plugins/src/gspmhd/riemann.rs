//! The longitudinal part of the pair Riemann problem: total pressure
//! P_tot = P + B⊥²/2 and the normal velocity across the interface, in the
//! Lagrangian frame (Inutsuka 2002 §3; van Leer 1979 for the wave speeds).
//!
//! Each side's nonlinear Lagrangian wave speed W = ρ × (wave speed) follows
//! the shock adiabat with the side's effective index γ_eff (two-shock
//! approximation); the fast magnetosonic speed plays the role of the sound speed. A fixed number of fixed-point sweeps keeps the cost and the
//! result independent of the data order.

/// One side of the longitudinal problem.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LagrangianState {
    pub rho: f64,
    /// Velocity along the pair axis e (from L to R).
    pub v: f64,
    /// Total pressure P + B⊥²/2.
    pub p: f64,
    /// Lagrangian signal speed ρ c_f (c_f: fast magnetosonic speed along e).
    pub c: f64,
    /// d ln P_tot / d ln ρ for compression across the pair axis.
    pub gamma: f64,
}

/// Interface total pressure and normal velocity.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Interface {
    pub p: f64,
    pub v: f64,
}

const SWEEPS: usize = 3;

/// W(P*)/C = √(1 + (γ+1)/(2γ) (P*/P − 1)): the shock branch of van Leer (1979,
/// eq. 60), used for rarefactions too (the two-shock approximation; Toro 2009
/// §9.4.2). It needs no power function and stays ≥ √((γ−1)/(2γ)) as P* → 0.
#[inline(always)]
fn wave_factor(p_star: f64, p: f64, g: f64) -> f64 {
    (1.0 + (g + 1.0) / (2.0 * g) * (p_star / p - 1.0))
        .max(0.0)
        .sqrt()
}

#[inline(always)]
fn interface_pressure(l: &LagrangianState, r: &LagrangianState, wl: f64, wr: f64) -> f64 {
    (wr * l.p + wl * r.p + wl * wr * (l.v - r.v)) / (wl + wr)
}

/// Solves for (P*, v*). P* ≥ 0: a cavitating pair gets vacuum pressure.
#[inline]
pub fn solve(l: &LagrangianState, r: &LagrangianState) -> Interface {
    let (mut wl, mut wr) = (l.c, r.c);
    let mut p = interface_pressure(l, r, wl, wr);
    for _ in 0..SWEEPS {
        let ps = p.max(0.0);
        wl = l.c * wave_factor(ps, l.p, l.gamma);
        wr = r.c * wave_factor(ps, r.p, r.gamma);
        p = interface_pressure(l, r, wl, wr);
    }
    // Two sides with no pressure and no field (wl = wr = 0) move with their mean.
    let v = if wl + wr > 0.0 {
        (wl * l.v + wr * r.v + (l.p - r.p)) / (wl + wr)
    } else {
        0.5 * (l.v + r.v)
    };
    Interface { p: p.max(0.0), v }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn gas(rho: f64, v: f64, p: f64, gamma: f64) -> LagrangianState {
        LagrangianState {
            rho,
            v,
            p,
            c: (gamma * p * rho).sqrt(),
            gamma,
        }
    }

    #[test]
    fn uniform_state_is_its_own_solution() {
        let s = gas(1.3, 0.4, 2.0, 1.4);
        let i = solve(&s, &s);
        assert!((i.p - 2.0).abs() < 1e-14 && (i.v - 0.4).abs() < 1e-14);
    }

    #[test]
    fn symmetric_compression_raises_pressure_and_stops_the_flow() {
        let i = solve(&gas(1.0, 1.0, 1.0, 1.4), &gas(1.0, -1.0, 1.0, 1.4));
        assert_eq!(i.v, 0.0);
        // Two-shock solution of this problem: exact P* = 3.5826 (Toro 2009, test of
        // colliding streams has P* solving W(P*)·1 = P* − 1); the sweeps get close.
        let g: f64 = 1.4;
        let w = |p: f64| (g * 1.0 * (1.0 + (g + 1.0) / (2.0 * g) * (p - 1.0))).sqrt();
        let residual = i.p - 1.0 - w(i.p);
        assert!(
            i.p > 2.5 && residual.abs() < 0.05 * i.p,
            "P* = {}, residual {residual}",
            i.p
        );
    }

    #[test]
    fn strong_expansion_keeps_pressure_non_negative() {
        let i = solve(
            &gas(1.0, -20.0, 0.01, 5.0 / 3.0),
            &gas(1.0, 20.0, 0.01, 5.0 / 3.0),
        );
        assert!(i.p >= 0.0 && i.p < 0.01, "P* = {}", i.p);
        assert_eq!(i.v, 0.0);
    }

    #[test]
    fn sod_like_pair_matches_exact_interface_within_a_few_percent() {
        // Sod (1978): rho 1/0.125, P 1/0.1, γ = 1.4 → exact P* = 0.30313, v* = 0.92745.
        let i = solve(&gas(1.0, 0.0, 1.0, 1.4), &gas(0.125, 0.0, 0.1, 1.4));
        assert!((i.p - 0.30313).abs() < 0.03 * 0.30313, "P* = {}", i.p);
        assert!((i.v - 0.92745).abs() < 0.05 * 0.92745, "v* = {}", i.v);
    }

    #[test]
    fn cold_unmagnetised_sides_meet_at_their_mean_velocity() {
        let cold = |v: f64| LagrangianState {
            rho: 1.0,
            v,
            p: 0.0,
            c: 0.0,
            gamma: 5.0 / 3.0,
        };
        let i = solve(&cold(0.25), &cold(-0.75));
        assert_eq!((i.p, i.v), (0.0, -0.25));
    }

    #[test]
    fn swapping_sides_mirrors_the_solution_bitwise() {
        let a = gas(1.7, 0.3, 2.2, 1.4);
        let b = gas(0.4, -0.9, 0.3, 5.0 / 3.0);
        let i = solve(&a, &b);
        let flip = |s: LagrangianState| LagrangianState { v: -s.v, ..s };
        let j = solve(&flip(b), &flip(a));
        assert_eq!(i.p, j.p);
        assert_eq!(i.v, -j.v);
    }
}
