//! The simulation box: dimension, extent and which axes are periodic.

use bevy_ecs::prelude::*;
use glam::DVec3;

#[derive(Resource, Clone, Debug, PartialEq)]
pub struct Domain {
    /// 2 or 3. In 2-D, positions have z = 0 and the z axis is ignored.
    pub dim: usize,
    pub lo: DVec3,
    pub hi: DVec3,
    pub periodic: [bool; 3],
}

impl Default for Domain {
    fn default() -> Self {
        Domain::periodic_box(3, DVec3::ZERO, DVec3::ONE)
    }
}

impl Domain {
    pub fn periodic_box(dim: usize, lo: DVec3, hi: DVec3) -> Self {
        Domain {
            dim,
            lo,
            hi,
            periodic: [true, true, dim == 3],
        }
    }

    pub fn size(&self) -> DVec3 {
        self.hi - self.lo
    }

    /// Area (2-D) or volume (3-D) of the box.
    pub fn measure(&self) -> f64 {
        let s = self.size();
        if self.dim == 2 {
            s.x * s.y
        } else {
            s.x * s.y * s.z
        }
    }

    /// Moves a position by `dx` within the simulated dimensions (in 2-D the
    /// out-of-plane velocity of 2.5-D MHD does not move particles) and wraps it.
    pub fn displace(&self, x: DVec3, dx: DVec3) -> DVec3 {
        let dx = if self.dim == 2 {
            DVec3::new(dx.x, dx.y, 0.0)
        } else {
            dx
        };
        self.wrap(x + dx)
    }

    /// Maps a position back into the box along periodic axes.
    pub fn wrap(&self, mut x: DVec3) -> DVec3 {
        let len = self.size();
        for a in 0..self.dim {
            if self.periodic[a] {
                let l = len[a];
                let mut v = x[a] - self.lo[a];
                if !(0.0..l).contains(&v) {
                    v = v.rem_euclid(l);
                    // rem_euclid can round up to l itself.
                    if v >= l {
                        v = 0.0;
                    }
                }
                x[a] = self.lo[a] + v;
            }
        }
        x
    }

    /// True when the position lies inside the box (half-open on periodic axes).
    pub fn contains(&self, x: DVec3) -> bool {
        (0..self.dim).all(|a| {
            if self.periodic[a] {
                x[a] >= self.lo[a] && x[a] < self.hi[a]
            } else {
                x[a] >= self.lo[a] && x[a] <= self.hi[a]
            }
        })
    }
}
