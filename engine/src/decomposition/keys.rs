//! Morton keys of positions in a fixed frame (the box, when any axis is
//! periodic, so that a key changes only when its particle moves; the particles'
//! bounding box otherwise).

use crate::domain::Domain;
use crate::neighbours::morton::{BITS, spread};
use glam::DVec3;
use rayon::prelude::*;

/// The frame the keys are quantised in: `BITS` bits per axis over a cube.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct KeyFrame {
    lo: DVec3,
    /// Key units per length unit.
    scale: f64,
}

impl KeyFrame {
    /// The box of `domain` if any axis is periodic, else the bounding box of
    /// `positions` (an isolated collapse may occupy a small part of its box).
    pub fn of(domain: &Domain, positions: &[DVec3]) -> KeyFrame {
        if domain.periodic.iter().any(|&p| p) {
            KeyFrame::spanning(domain.lo, domain.hi)
        } else {
            KeyFrame::over(positions)
        }
    }

    /// The frame of the bounding box of `positions`.
    pub fn over(positions: &[DVec3]) -> KeyFrame {
        let (lo, hi) = bounds(positions);
        KeyFrame::spanning(lo, hi)
    }

    /// The frame of the box from `lo` to `hi` (its longest side sets the scale).
    pub fn spanning(lo: DVec3, hi: DVec3) -> KeyFrame {
        let extent = (hi - lo).max_element().max(f64::MIN_POSITIVE);
        KeyFrame {
            lo,
            scale: ((1u64 << BITS) - 1) as f64 / extent,
        }
    }

    /// The Morton key of `x` (positions outside the frame are clamped to it).
    pub fn key(&self, x: DVec3) -> u64 {
        let q = |v: f64| ((v * self.scale).max(0.0) as u64).min((1 << BITS) - 1);
        let d = x - self.lo;
        spread(q(d.x)) | spread(q(d.y)) << 1 | spread(q(d.z)) << 2
    }

    /// The keys of `positions`.
    pub fn keys(&self, positions: &[DVec3]) -> Vec<u64> {
        positions.par_iter().map(|&x| self.key(x)).collect()
    }
}

/// The smallest and largest coordinates of `positions` (∞ and −∞ for none).
pub fn bounds(positions: &[DVec3]) -> (DVec3, DVec3) {
    positions.iter().fold(
        (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY)),
        |(lo, hi), &x| (lo.min(x), hi.max(x)),
    )
}

/// The index of the Morton cell of `level` (2^level cells per axis) holding key `k`.
pub fn cell_of(k: u64, level: u32) -> u64 {
    k >> (3 * (BITS - level.min(BITS)))
}
