//! Morton (Z-order) keys: the spatial order of the sorted particles in a box
//! with no periodic axis, where the neighbour search uses the octree. Particles
//! close in space are then close in memory at every density (a uniform grid's
//! cells are as wide as the largest kernel, so a collapsed core would sit in
//! one cell, in id order).

use glam::DVec3;
use rayon::prelude::*;

/// Bits per axis of a key (3 × 21 = 63).
pub(crate) const BITS: u32 = 21;

/// Spreads the low 21 bits of `v` to every third bit.
pub(crate) fn spread(v: u64) -> u64 {
    let mut x = v & 0x1f_ffff;
    x = (x | x << 32) & 0x1f00000000ffff;
    x = (x | x << 16) & 0x1f0000ff0000ff;
    x = (x | x << 8) & 0x100f00f00f00f00f;
    x = (x | x << 4) & 0x10c30c30c30c30c3;
    (x | x << 2) & 0x1249249249249249
}

/// The permutation that puts `positions` in Morton order over their bounding
/// box (ties, e.g. coincident particles, in input order).
pub fn morton_order(positions: &[DVec3]) -> Vec<u32> {
    let (lo, hi) = positions.iter().fold(
        (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY)),
        |(lo, hi), &x| (lo.min(x), hi.max(x)),
    );
    let scale = ((1u64 << BITS) - 1) as f64 / (hi - lo).max_element().max(f64::MIN_POSITIVE);
    let q = |v: f64| ((v * scale) as u64).min((1 << BITS) - 1);
    let mut keyed: Vec<(u64, u32)> = positions
        .par_iter()
        .enumerate()
        .map(|(i, &x)| {
            let d = x - lo;
            (
                spread(q(d.x)) | spread(q(d.y)) << 1 | spread(q(d.z)) << 2,
                i as u32,
            )
        })
        .collect();
    // The (key, index) pairs are distinct: any sort gives the same order.
    keyed.par_sort_unstable();
    keyed.into_par_iter().map(|(_, i)| i).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spread_interleaves_bits() {
        assert_eq!(spread(0b1011), 0b1_000_001_001);
        assert_eq!(spread(0x1f_ffff).count_ones(), 21);
    }

    #[test]
    fn the_order_is_a_permutation_that_keeps_octants_together() {
        // 8³ points on a lattice: each octant of the cube is one contiguous run.
        let pts: Vec<DVec3> = (0..512)
            .map(|i| DVec3::new((i % 8) as f64, ((i / 8) % 8) as f64, (i / 64) as f64))
            .collect();
        let order = morton_order(&pts);
        let mut seen = order.clone();
        seen.sort_unstable();
        assert_eq!(seen, (0..512).collect::<Vec<u32>>());
        let octant =
            |p: DVec3| (p.x >= 4.0) as u8 | ((p.y >= 4.0) as u8) << 1 | ((p.z >= 4.0) as u8) << 2;
        for run in order.chunks(64) {
            let o = octant(pts[run[0] as usize]);
            assert!(run.iter().all(|&i| octant(pts[i as usize]) == o));
        }
    }
}
