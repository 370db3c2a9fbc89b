//! Regular particle lattices for problem set-ups.

use glam::DVec3;

/// Equilateral triangular lattice in [0, lx) × [0, ly): `nx` particles per row,
/// `ny` rows (even, so the lattice is periodic), odd rows shifted by half a spacing.
pub fn triangular(nx: usize, ny: usize, lx: f64, ly: f64) -> Vec<DVec3> {
    let (dx, dy) = (lx / nx as f64, ly / ny as f64);
    let mut out = Vec::with_capacity(nx * ny);
    for j in 0..ny {
        let shift = if j % 2 == 0 { 0.25 } else { 0.75 };
        for i in 0..nx {
            out.push(DVec3::new(
                (i as f64 + shift) * dx,
                (j as f64 + 0.5) * dy,
                0.0,
            ));
        }
    }
    out
}

/// Cell-centred square (2-D) or cubic (3-D) lattice with `n[a]` points along axis a.
pub fn cartesian(dim: usize, n: [usize; 3], lo: DVec3, hi: DVec3) -> Vec<DVec3> {
    let d = (hi - lo) / DVec3::new(n[0] as f64, n[1] as f64, n[2].max(1) as f64);
    let nz = if dim == 3 { n[2] } else { 1 };
    let mut out = Vec::with_capacity(n[0] * n[1] * nz);
    for k in 0..nz {
        for j in 0..n[1] {
            for i in 0..n[0] {
                let z = if dim == 3 {
                    lo.z + (k as f64 + 0.5) * d.z
                } else {
                    0.0
                };
                out.push(DVec3::new(
                    lo.x + (i as f64 + 0.5) * d.x,
                    lo.y + (j as f64 + 0.5) * d.y,
                    z,
                ));
            }
        }
    }
    out
}

/// Close-packed (hcp, AB-stacked) lattice in [0, lx) × [0, ly) × [0, lz):
/// `nz` layers of the [`triangular`] lattice (`nx` per row, `ny` rows, both
/// periodic when `ny` and `nz` are even), every second layer shifted by
/// (dx/2, dy/3) so each particle sits over a hollow of the layer below.
pub fn close_packed(nx: usize, ny: usize, nz: usize, size: DVec3) -> Vec<DVec3> {
    let layer = triangular(nx, ny, size.x, size.y);
    let (dx, dy, dz) = (size.x / nx as f64, size.y / ny as f64, size.z / nz as f64);
    let mut out = Vec::with_capacity(layer.len() * nz);
    for k in 0..nz {
        let shift = if k % 2 == 0 {
            DVec3::ZERO
        } else {
            DVec3::new(0.5 * dx, dy / 3.0, 0.0)
        };
        let z = (k as f64 + 0.5) * dz;
        out.extend(layer.iter().map(|&p| {
            let q = p + shift;
            DVec3::new(q.x % size.x, q.y % size.y, z)
        }));
    }
    out
}
