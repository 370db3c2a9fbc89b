use super::Kernel;
use std::f64::consts::PI;

/// M4 cubic spline, support 2h (Monaghan & Lattanzio 1985).
#[derive(Clone, Copy, Debug, Default)]
pub struct CubicSpline;

impl Kernel for CubicSpline {
    const NAME: &'static str = "cubic spline";
    const RADIUS: f64 = 2.0;

    #[inline(always)]
    fn shape(q: f64) -> f64 {
        if q < 1.0 {
            1.0 - 1.5 * q * q + 0.75 * q * q * q
        } else if q < 2.0 {
            let t = 2.0 - q;
            0.25 * t * t * t
        } else {
            0.0
        }
    }

    #[inline(always)]
    fn dshape(q: f64) -> f64 {
        if q < 1.0 {
            q * (-3.0 + 2.25 * q)
        } else if q < 2.0 {
            let t = 2.0 - q;
            -0.75 * t * t
        } else {
            0.0
        }
    }

    fn norm(dim: usize) -> f64 {
        match dim {
            2 => 10.0 / (7.0 * PI),
            3 => 1.0 / PI,
            _ => 2.0 / 3.0,
        }
    }
}
