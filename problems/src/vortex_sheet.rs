//! Linear growth of a compressible MHD vortex sheet with the field along the
//! flow: the Kelvin–Helmholtz rate of `mhd_kh` once compressibility is kept,
//! which lowers it below the incompressible one of seed eq. 2.2.
//!
//! Each half-space j (density ρ_j, flow U_j along x, sound speed c_j, Alfvén
//! speed v_j = B0/√ρ_j) carries a perturbation ∝ e^{i(kx − ωt)} e^{−m_j|y|}. With
//! the Doppler-shifted frequency Ω_j = ω − kU_j, ideal MHD gives
//!
//!   m_j² = k² − Ω_j⁴ / ((c_j² + v_j²) Ω_j² − k² c_j² v_j²),
//!
//! and continuity of the displacement and of the total pressure across the sheet
//!
//!   Σ_j ρ_j (Ω_j² − k² v_j²) / m_j = 0,   Re m_j > 0
//!
//! (derived here from the linearised equations; for B0 = 0 it is the compressible
//! vortex sheet of Miles 1958, for c_j → ∞ Chandrasekhar's incompressible relation,
//! which the tests check). The growing root is found by Newton iteration from a
//! grid of starting points.

use num_complex::Complex64;

/// One side of the sheet.
#[derive(Clone, Copy, Debug)]
pub struct Layer {
    pub rho: f64,
    /// Flow speed along the sheet (and along B).
    pub u: f64,
    pub sound_speed: f64,
}

/// A growing mode: e^{Γt} with phase speed `frequency / k`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Mode {
    pub growth: f64,
    pub frequency: f64,
}

/// The dispersion function whose roots are the modes.
fn dispersion(layers: &[Layer; 2], b0: f64, k: f64, w: Complex64) -> Complex64 {
    layers
        .iter()
        .map(|l| {
            let (cs2, va2) = (l.sound_speed * l.sound_speed, b0 * b0 / l.rho);
            let om = w - k * l.u;
            let om2 = om * om;
            let m2 = k * k - om2 * om2 / ((cs2 + va2) * om2 - k * k * cs2 * va2);
            // The principal root has Re m ≥ 0: the branch that decays away from the sheet.
            l.rho * (om2 - k * k * va2) / m2.sqrt()
        })
        .sum()
}

/// The fastest-growing mode of wavenumber `k` for the field `b0` along the flow,
/// or `None` if Newton finds no growing root (the sheet is stable).
pub fn fastest_mode(layers: [Layer; 2], b0: f64, k: f64) -> Option<Mode> {
    let scale = k * (layers[1].u - layers[0].u).abs();
    if scale == 0.0 {
        return None;
    }
    let mut best: Option<Complex64> = None;
    for a in 0..7 {
        for b in 0..8 {
            let start = Complex64::new(
                scale * (a as f64 - 3.0) / 12.0,
                scale * (0.04 + 0.52 * b as f64 / 7.0),
            );
            if let Some(w) = newton(&layers, b0, k, start, scale)
                && w.im > 1e-8 * scale
                && best.is_none_or(|x| w.im > x.im)
            {
                best = Some(w);
            }
        }
    }
    best.map(|w| Mode {
        growth: w.im,
        frequency: w.re,
    })
}

fn newton(layers: &[Layer; 2], b0: f64, k: f64, mut w: Complex64, scale: f64) -> Option<Complex64> {
    let f = |w| dispersion(layers, b0, k, w);
    for _ in 0..100 {
        let fw = f(w);
        let d = 1e-7 * scale;
        let slope = (f(w + d) - fw) / d;
        if !slope.is_finite() || slope.norm() == 0.0 {
            return None;
        }
        let step = fw / slope;
        w -= step;
        if !w.is_finite() {
            return None;
        }
        if step.norm() < 1e-13 * scale {
            // Accept only a true root, not a stall near a branch point.
            let size = layers.iter().map(|l| l.rho * scale).sum::<f64>();
            return (f(w).norm() < 1e-9 * size).then_some(w);
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    /// `mhd_kh`'s layers for a uniform pressure p (γ = 5/3).
    fn kh(p: f64) -> [Layer; 2] {
        let c = |rho: f64| (5.0 / 3.0 * p / rho).sqrt();
        [
            Layer {
                rho: 1.0,
                u: -0.5,
                sound_speed: c(1.0),
            },
            Layer {
                rho: 2.0,
                u: 0.5,
                sound_speed: c(2.0),
            },
        ]
    }

    fn incompressible(b0: f64) -> f64 {
        let s = 2.0 / 9.0 - 2.0 * b0 * b0 / 3.0;
        4.0 * PI * s.max(0.0).sqrt()
    }

    #[test]
    fn stiff_gas_gives_the_incompressible_rate() {
        for b0 in [0.0, 0.2, 0.4, 0.5] {
            let m = fastest_mode(kh(1e7), b0, 4.0 * PI).expect("unstable below B_crit");
            let exact = incompressible(b0);
            assert!(
                (m.growth - exact).abs() < 1e-4 * exact,
                "B0 = {b0}: {} vs {exact}",
                m.growth
            );
        }
    }

    #[test]
    fn compressibility_lowers_the_rate_and_the_critical_field_holds() {
        // P = 2.5, the seed's: Γ 5.57 at B0 = 0 against 5.92 incompressible.
        let m = fastest_mode(kh(2.5), 0.0, 4.0 * PI).unwrap();
        assert!((m.growth - 5.5696).abs() < 1e-3, "{m:?}");
        let mut last = f64::INFINITY;
        for b0 in [0.1, 0.2, 0.3, 0.4, 0.5] {
            let g = fastest_mode(kh(2.5), b0, 4.0 * PI).unwrap().growth;
            assert!(g < incompressible(b0) && g < last, "B0 = {b0}: {g}");
            last = g;
        }
        assert_eq!(fastest_mode(kh(2.5), 0.6, 4.0 * PI), None);
        assert_eq!(fastest_mode(kh(2.5), 0.8, 4.0 * PI), None);
    }
}
