use super::Kernel;
use std::f64::consts::PI;

/// Gaussian W = (1/(√π h))^d exp(−r²/h²), truncated at r = 3h and renormalised
/// so that the truncated kernel integrates to one (DESIGN §3). The step at 3h is
/// e⁻⁹ ≈ 1.2e-4 of the peak.
#[derive(Clone, Copy, Debug, Default)]
pub struct Gaussian;

/// erf(3), to double precision.
const ERF_3: f64 = 0.999_977_909_503_001_4;

impl Kernel for Gaussian {
    const NAME: &'static str = "Gaussian";
    const RADIUS: f64 = 3.0;

    #[inline(always)]
    fn shape(q: f64) -> f64 {
        if q < 3.0 { (-q * q).exp() } else { 0.0 }
    }

    #[inline(always)]
    fn dshape(q: f64) -> f64 {
        if q < 3.0 {
            -2.0 * q * (-q * q).exp()
        } else {
            0.0
        }
    }

    fn norm(dim: usize) -> f64 {
        // Fraction of the untruncated Gaussian's mass inside q < 3: the regularised
        // lower incomplete gamma P(d/2, 9).
        let e9 = (-9.0f64).exp();
        let inside = match dim {
            2 => 1.0 - e9,
            3 => ERF_3 - 6.0 / PI.sqrt() * e9,
            _ => ERF_3,
        };
        1.0 / (PI.powf(dim as f64 / 2.0) * inside)
    }
}
