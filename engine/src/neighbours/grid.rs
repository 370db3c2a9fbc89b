use crate::domain::Domain;
use glam::DVec3;
use rayon::prelude::*;

/// Uniform cell grid over the box. Particles are counting-sorted by cell, so
/// neighbour loops walk contiguous memory. Periodic axes wrap; a search radius
/// larger than the box visits several images of the same particle, each once.
#[derive(Clone, Debug, Default)]
pub struct CellGrid {
    dim: usize,
    lo: DVec3,
    len: DVec3,
    periodic: [bool; 3],
    nc: [i64; 3],
    width: DVec3,
    /// Sorted particles of cell c are `cell_start[c]..cell_start[c + 1]`.
    cell_start: Vec<u32>,
}

/// The largest h of each cell's particles: a pair search, which reaches
/// radius·max(h_i, h_j), visits a cell only if it lies within radius·max(h_i,
/// the cell's largest h) ([`CellGrid::for_each_pair_candidate`]). Where h varies
/// (a blast's hot centre has h 2.5× the median) this spares most particles the
/// search out to the largest h of the box.
#[derive(Clone, Debug, Default)]
pub struct CellReach {
    h_max: Vec<f64>,
    all: f64,
}

const WRAP_BIAS: i64 = 16;
const WRAP_BITS: u32 = 5;

/// Separation used by every loop: `(x_i − x_j) − shift`, with `shift` the
/// periodic image offset of j. Evaluated the same way everywhere so that a
/// pair seen from both sides gives exactly negated vectors.
#[inline(always)]
pub fn image_dx(xi: DVec3, xj: DVec3, shift: DVec3) -> DVec3 {
    (xi - xj) - shift
}

impl CellGrid {
    /// Sorts `positions` into cells no narrower than `min_cell`. Returns the
    /// permutation `perm[sorted] = input index`; the caller reorders its
    /// arrays with it before searching.
    pub fn build(domain: &Domain, positions: &[DVec3], min_cell: f64) -> (CellGrid, Vec<u32>) {
        Self::build_for(domain, positions, min_cell, positions.len())
    }

    /// [`build`](Self::build) with the cell count capped for `particles`
    /// particles instead of `positions.len()`: on one of several ranks, the
    /// whole run's count, so that every rank cuts the box into the same cells.
    pub fn build_for(
        domain: &Domain,
        positions: &[DVec3],
        min_cell: f64,
        particles: usize,
    ) -> (CellGrid, Vec<u32>) {
        let len = domain.size();
        let n = positions.len();
        // Cap the cell count near the particle count: more cells only cost memory.
        let max_cells = (4 * particles).max(64) as f64;
        let mut width = min_cell.max(1e-300);
        let cells = |w: f64| -> [i64; 3] {
            let mut nc = [1i64; 3];
            for (a, c) in nc.iter_mut().enumerate().take(domain.dim) {
                *c = ((len[a] / w).floor() as i64).max(1);
            }
            nc
        };
        // In floats: a tiny width (a collapsed h) overflows an integer product.
        let count = |nc: [i64; 3]| nc.iter().map(|&c| c as f64).product::<f64>();
        let mut nc = cells(width);
        while count(nc) > max_cells {
            width *= 1.25;
            nc = cells(width);
        }
        let mut grid = CellGrid {
            dim: domain.dim,
            lo: domain.lo,
            len,
            periodic: domain.periodic,
            nc,
            width: DVec3::new(
                len.x / nc[0] as f64,
                len.y / nc[1] as f64,
                if domain.dim == 3 {
                    len.z / nc[2] as f64
                } else {
                    f64::INFINITY
                },
            ),
            cell_start: Vec::new(),
        };
        let ncell = (nc[0] * nc[1] * nc[2]) as usize;
        let cell_of: Vec<u32> = positions
            .par_iter()
            .map(|&x| grid.cell_index(grid.cell_coord(x)) as u32)
            .collect();
        let mut start = vec![0u32; ncell + 1];
        for &c in &cell_of {
            start[c as usize + 1] += 1;
        }
        for c in 0..ncell {
            start[c + 1] += start[c];
        }
        let mut fill = start.clone();
        let mut perm = vec![0u32; n];
        for (i, &c) in cell_of.iter().enumerate() {
            perm[fill[c as usize] as usize] = i as u32;
            fill[c as usize] += 1;
        }
        grid.cell_start = start;
        (grid, perm)
    }

    /// The largest search radius whose images `encode` can code:
    /// half the coded range of box lengths on the shortest periodic axis.
    pub fn max_radius(&self) -> f64 {
        (0..self.dim)
            .filter(|&a| self.periodic[a])
            .map(|a| 0.5 * (WRAP_BIAS - 1) as f64 * self.len[a])
            .fold(f64::INFINITY, f64::min)
    }

    fn cell_coord(&self, x: DVec3) -> [i64; 3] {
        let mut c = [0i64; 3];
        for (a, ca) in c.iter_mut().enumerate().take(self.dim) {
            let v = ((x[a] - self.lo[a]) / self.width[a]).floor();
            *ca = (v as i64).clamp(0, self.nc[a] - 1);
        }
        c
    }

    fn cell_index(&self, c: [i64; 3]) -> usize {
        (c[0] + self.nc[0] * (c[1] + self.nc[1] * c[2])) as usize
    }

    /// Periodic offset of the image with shift code `code`.
    #[inline(always)]
    pub fn shift(&self, code: u16) -> DVec3 {
        if code == Self::NO_SHIFT {
            return DVec3::ZERO;
        }
        let mask = (1u16 << WRAP_BITS) - 1;
        let w = |s: u32| ((code >> s) & mask) as i64 - WRAP_BIAS;
        DVec3::new(
            w(0) as f64 * self.len.x,
            w(WRAP_BITS) as f64 * self.len.y,
            w(2 * WRAP_BITS) as f64 * self.len.z,
        )
    }

    /// The code of the opposite image (−shift): what j sees of i.
    #[inline(always)]
    pub fn reverse_code(code: u16) -> u16 {
        let mask = (1u16 << WRAP_BITS) - 1;
        let flip = |s: u32| (2 * WRAP_BIAS as u16 - ((code >> s) & mask)) << s;
        flip(0) | flip(WRAP_BITS) | flip(2 * WRAP_BITS)
    }

    /// The code of the unshifted image.
    pub const NO_SHIFT: u16 =
        (WRAP_BIAS | (WRAP_BIAS << WRAP_BITS) | (WRAP_BIAS << (2 * WRAP_BITS))) as u16;

    fn encode(w: [i64; 3]) -> u16 {
        assert!(
            w.iter().all(|&v| (-WRAP_BIAS..WRAP_BIAS).contains(&v)),
            "search radius spans more than {WRAP_BIAS} periodic boxes"
        );
        ((w[0] + WRAP_BIAS)
            | ((w[1] + WRAP_BIAS) << WRAP_BITS)
            | ((w[2] + WRAP_BIAS) << (2 * WRAP_BITS))) as u16
    }

    /// The largest h of each cell (`h` in sorted order).
    pub fn cell_reach(&self, h: &[f64]) -> CellReach {
        let ncell = self.cell_start.len().saturating_sub(1);
        let h_max: Vec<f64> = (0..ncell)
            .into_par_iter()
            .with_min_len(4096)
            .map(|c| {
                let (s, e) = (self.cell_start[c] as usize, self.cell_start[c + 1] as usize);
                h[s..e].iter().copied().fold(0.0, f64::max)
            })
            .collect();
        let all = h_max.iter().copied().fold(0.0, f64::max);
        CellReach { h_max, all }
    }

    /// Calls `f(j, shift_code, dx, r²)` for every particle image j with
    /// |dx| < radius, dx = image_dx(x, pos_j, shift) with pos_j = `pos[j]`. `pos` is in sorted order.
    /// The order of calls is deterministic.
    #[inline]
    pub fn for_each_within<F: FnMut(u32, u16, DVec3, f64)>(
        &self,
        pos: &[DVec3],
        x: DVec3,
        radius: f64,
        f: F,
    ) {
        self.walk::<false, F>(pos, x, radius, |_| radius, f);
    }

    /// A superset (in a fixed order) of the particle images j with
    /// |dx| < radius·max(h, h_j), `reach` holding the cells' largest h_j: the
    /// particles of [`for_each_within`](Self::for_each_within) out to
    /// radius·max(h, the largest h) less those of cells beyond
    /// radius·max(h, the cell's largest h).
    #[inline]
    pub fn for_each_pair_candidate<F: FnMut(u32, u16, DVec3, f64)>(
        &self,
        pos: &[DVec3],
        x: DVec3,
        h: f64,
        reach: &CellReach,
        radius: f64,
        f: F,
    ) {
        let cell_radius = |c: usize| radius * h.max(reach.h_max[c]);
        self.walk::<true, F>(pos, x, radius * h.max(reach.all), cell_radius, f);
    }

    /// The cells within `radius` of x, in a fixed order; with `PER_CELL`, only
    /// those also within `cell_radius(cell)`.
    #[inline(always)]
    fn walk<const PER_CELL: bool, F: FnMut(u32, u16, DVec3, f64)>(
        &self,
        pos: &[DVec3],
        x: DVec3,
        radius: f64,
        cell_radius: impl Fn(usize) -> f64,
        mut f: F,
    ) {
        let c = self.cell_coord(x);
        let r2max = radius * radius;
        // Cells whose box lies beyond the radius are skipped (with cells
        // narrower than the radius, most corners of the cube of cells are).
        let mut range = [(0i64, 0i64); 3];
        for (a, ra) in range.iter_mut().enumerate() {
            if a >= self.dim {
                *ra = (0, 0);
                continue;
            }
            let k = (radius / self.width[a]).ceil() as i64;
            *ra = if self.periodic[a] {
                (c[a] - k, c[a] + k)
            } else {
                ((c[a] - k).max(0), (c[a] + k).min(self.nc[a] - 1))
            };
        }
        for oz in range[2].0..=range[2].1 {
            let gz = self.gap2(2, oz, x);
            if gz >= r2max {
                continue;
            }
            let (cz, wz) = self.wrap_axis(2, oz);
            for oy in range[1].0..=range[1].1 {
                let gzy = gz + self.gap2(1, oy, x);
                if gzy >= r2max {
                    continue;
                }
                let (cy, wy) = self.wrap_axis(1, oy);
                // The cells of this row within reach form one interval of x
                // offsets; its particles are contiguous in memory except where
                // the interval wraps (a new image, a new run).
                let (ox_lo, ox_hi) = self.x_interval(x, (r2max - gzy).sqrt(), range[0]);
                let row = self.cell_index([0, cy, cz]);
                let mut ox = ox_lo;
                while ox <= ox_hi {
                    let (cx, wx) = self.wrap_axis(0, ox);
                    let run_end = ox_hi.min(ox + (self.nc[0] - 1 - cx));
                    let code = Self::encode([wx, wy, wz]);
                    let shift = self.shift(code);
                    let first = row + cx as usize;
                    let last = first + (run_end - ox) as usize;
                    let mut visit = |s: u32, e: u32| {
                        for j in s..e {
                            let dx = image_dx(x, pos[j as usize], shift);
                            let r2 = dx.length_squared();
                            if r2 < r2max {
                                f(j, code, dx, r2);
                            }
                        }
                    };
                    if PER_CELL {
                        for (k, cell) in (first..=last).enumerate() {
                            // Widened like the x interval: rounding never drops a cell.
                            let d = cell_radius(cell) * (1.0 + 1e-12);
                            if gzy + self.gap2(0, ox + k as i64, x) < d * d {
                                visit(self.cell_start[cell], self.cell_start[cell + 1]);
                            }
                        }
                    } else {
                        visit(self.cell_start[first], self.cell_start[last + 1]);
                    }
                    ox = run_end + 1;
                }
            }
        }
    }

    /// The (unwrapped) x offsets of the cells within `reach` of x along x,
    /// inside `range`. The reach is widened by a relative 1e-12 so that rounding
    /// never drops a cell holding a neighbour (an extra cell costs only checks);
    /// on a non-periodic axis the cells are clamped as the particles are.
    #[inline(always)]
    fn x_interval(&self, x: DVec3, reach: f64, range: (i64, i64)) -> (i64, i64) {
        let d = reach * (1.0 + 1e-12);
        let cell = |v: f64| {
            let c = ((v - self.lo.x) / self.width.x).floor() as i64;
            if self.periodic[0] {
                c
            } else {
                c.clamp(0, self.nc[0] - 1)
            }
        };
        (cell(x.x - d).max(range.0), cell(x.x + d).min(range.1))
    }

    /// Squared distance along axis a from x to the slab of (unwrapped) cell cc.
    /// On a non-periodic axis the first and last cells reach to infinity: they
    /// also hold the particles beyond the box (e.g. wall layers), clamped in.
    #[inline(always)]
    fn gap2(&self, a: usize, cc: i64, x: DVec3) -> f64 {
        if a >= self.dim {
            return 0.0;
        }
        let open = !self.periodic[a];
        let lo = if open && cc == 0 {
            f64::NEG_INFINITY
        } else {
            self.lo[a] + cc as f64 * self.width[a]
        };
        let hi = if open && cc == self.nc[a] - 1 {
            f64::INFINITY
        } else {
            self.lo[a] + (cc + 1) as f64 * self.width[a]
        };
        let d = (lo - x[a]).max(x[a] - hi).max(0.0);
        d * d
    }

    #[inline(always)]
    fn wrap_axis(&self, a: usize, cc: i64) -> (i64, i64) {
        if a < self.dim && self.periodic[a] {
            (cc.rem_euclid(self.nc[a]), cc.div_euclid(self.nc[a]))
        } else {
            (cc, 0)
        }
    }
}
