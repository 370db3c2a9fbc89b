use super::Kernel;
use std::f64::consts::PI;

/// Wendland C2 with support 2h: f(q) = (1 − q/2)⁴ (1 + 2q) (Dehnen & Aly 2012, H = 2h).
#[derive(Clone, Copy, Debug, Default)]
pub struct WendlandC2;

impl Kernel for WendlandC2 {
    const NAME: &'static str = "Wendland C2";
    const RADIUS: f64 = 2.0;

    #[inline(always)]
    fn shape(q: f64) -> f64 {
        if q < 2.0 {
            let t = 1.0 - 0.5 * q;
            let t2 = t * t;
            t2 * t2 * (1.0 + 2.0 * q)
        } else {
            0.0
        }
    }

    #[inline(always)]
    fn dshape(q: f64) -> f64 {
        if q < 2.0 {
            let t = 1.0 - 0.5 * q;
            -5.0 * q * t * t * t
        } else {
            0.0
        }
    }

    fn norm(dim: usize) -> f64 {
        match dim {
            2 => 7.0 / (4.0 * PI),
            _ => 21.0 / (16.0 * PI),
        }
    }
}
