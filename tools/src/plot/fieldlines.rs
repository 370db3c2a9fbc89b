//! In 2-D the field lines are the contours of the flux function A_z
//! (B = ∇ × (A_z ẑ): ∂A_z/∂y = B_x, ∂A_z/∂x = −B_y), integrated on the grid.

use crate::gridding::GridSpec;

/// A_z on the grid: along the first row from −B_y, then up each column from B_x
/// (trapezoidal sums). With ∇·B ≠ 0 the result depends slightly on the path,
/// which is invisible in a plot.
pub fn flux_function(spec: &GridSpec, bx: &[f64], by: &[f64]) -> Vec<f64> {
    let (nx, ny) = (spec.nx, spec.ny);
    let dx = (spec.xmax - spec.xmin) / nx as f64;
    let dy = (spec.ymax - spec.ymin) / ny as f64;
    let at = |v: &[f64], i: usize, j: usize| {
        let x = v[j * nx + i];
        if x.is_finite() { x } else { 0.0 }
    };
    let mut a = vec![0.0; nx * ny];
    for i in 1..nx {
        a[i] = a[i - 1] - 0.5 * dx * (at(by, i - 1, 0) + at(by, i, 0));
    }
    for j in 1..ny {
        for i in 0..nx {
            a[j * nx + i] = a[(j - 1) * nx + i] + 0.5 * dy * (at(bx, i, j - 1) + at(bx, i, j));
        }
    }
    a
}

/// Polylines of `levels` evenly spaced contours of `a` in plot coordinates.
pub fn contour_lines(spec: &GridSpec, a: &[f64], levels: usize) -> Vec<Vec<(f64, f64)>> {
    let (lo, hi) = a
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), &v| {
            (l.min(v), h.max(v))
        });
    if hi.partial_cmp(&lo) != Some(std::cmp::Ordering::Greater) {
        return Vec::new();
    }
    let dx = (spec.xmax - spec.xmin) / spec.nx as f64;
    let dy = (spec.ymax - spec.ymin) / spec.ny as f64;
    let thresholds: Vec<f64> = (0..levels)
        .map(|k| lo + (hi - lo) * (k as f64 + 0.5) / levels as f64)
        .collect();
    let builder = contour::ContourBuilder::new(spec.nx, spec.ny, true)
        .x_origin(spec.xmin + 0.5 * dx)
        .y_origin(spec.ymin + 0.5 * dy)
        .x_step(dx)
        .y_step(dy);
    let Ok(lines) = builder.lines(a, &thresholds) else {
        return Vec::new();
    };
    // The builder closes rings around the outside of the grid (and bends them
    // on its edge); keep only the runs of each line strictly inside the hull of
    // the cell centres.
    let (x0, x1) = (spec.xmin + 0.5 * dx, spec.xmax - 0.5 * dx);
    let (y0, y1) = (spec.ymin + 0.5 * dy, spec.ymax - 0.5 * dy);
    let tol = 1e-9 * (dx + dy);
    let inside = |x: f64, y: f64| x > x0 + tol && x < x1 - tol && y > y0 + tol && y < y1 - tol;
    let mut out = Vec::new();
    for l in &lines {
        for ls in &l.geometry().0 {
            push_runs(&mut out, ls.0.iter().map(|c| (c.x, c.y)), |(x, y)| {
                inside(x, y)
            });
        }
    }
    out
}

/// Appends to `out` the runs of at least two consecutive points of `line` that
/// satisfy `keep`.
fn push_runs(
    out: &mut Vec<Vec<(f64, f64)>>,
    line: impl IntoIterator<Item = (f64, f64)>,
    keep: impl Fn((f64, f64)) -> bool,
) {
    let mut run = Vec::new();
    for p in line {
        if keep(p) {
            run.push(p);
        } else if run.len() > 1 {
            out.push(std::mem::take(&mut run));
        } else {
            run.clear();
        }
    }
    if run.len() > 1 {
        out.push(run);
    }
}

/// The poloidal flux Ψ of an axisymmetric field in a plane through its axis
/// x = `axis` (plot x is the signed cylindrical radius R, plot y is z):
/// Ψ(R, z) = ∫₀^R R′ B_z dR′, integrated outwards from the axis along each
/// row. Its contours are the poloidal field lines exactly where the field is
/// axisymmetric (the Cartesian A_z would bend them: ∂B_x/∂x + ∂B_z/∂z ≠ 0 in
/// the plane).
pub fn axisymmetric_flux(spec: &GridSpec, bz: &[f64], axis: f64) -> Vec<f64> {
    let nx = spec.nx;
    let dx = (spec.xmax - spec.xmin) / nx as f64;
    let x: Vec<f64> = spec.x();
    let f = |j: usize, i: usize| {
        let b = bz[j * nx + i];
        if b.is_finite() {
            (x[i] - axis).abs() * b
        } else {
            0.0
        }
    };
    let start = x.iter().position(|&xi| xi >= axis).unwrap_or(nx).min(nx);
    let mut psi = vec![0.0; nx * spec.ny];
    for j in 0..spec.ny {
        // The first cells on either side: from the axis to their centres.
        if start < nx {
            psi[j * nx + start] = 0.5 * (x[start] - axis) * f(j, start);
        }
        if start > 0 {
            psi[j * nx + start - 1] = 0.5 * (axis - x[start - 1]) * f(j, start - 1);
        }
        for i in start + 1..nx {
            psi[j * nx + i] = psi[j * nx + i - 1] + 0.5 * dx * (f(j, i - 1) + f(j, i));
        }
        for i in (0..start.saturating_sub(1)).rev() {
            psi[j * nx + i] = psi[j * nx + i + 1] + 0.5 * dx * (f(j, i + 1) + f(j, i));
        }
    }
    psi
}

/// The parts of `lines` over cells where `valid` holds (e.g. where any
/// particle's kernel reaches), split where they leave them.
pub fn clip_to_cells(
    spec: &GridSpec,
    lines: Vec<Vec<(f64, f64)>>,
    valid: &[bool],
) -> Vec<Vec<(f64, f64)>> {
    let dx = (spec.xmax - spec.xmin) / spec.nx as f64;
    let dy = (spec.ymax - spec.ymin) / spec.ny as f64;
    let ok = |(x, y): (f64, f64)| {
        let i = (((x - spec.xmin) / dx) as usize).min(spec.nx - 1);
        let j = (((y - spec.ymin) / dy) as usize).min(spec.ny - 1);
        valid[j * spec.nx + i]
    };
    let mut out = Vec::new();
    for line in lines {
        push_runs(&mut out, line, ok);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn uniform_field_gives_straight_lines_along_b() {
        let spec = GridSpec {
            nx: 32,
            ny: 32,
            xmin: 0.0,
            xmax: 1.0,
            ymin: 0.0,
            ymax: 1.0,
            z: 0.0,
        };
        let (bx, by) = (vec![1.0; 32 * 32], vec![1.0; 32 * 32]);
        let a = flux_function(&spec, &bx, &by);
        // A_z = y − x + const: constant along the field direction (1, 1).
        assert!((a[5 * 32 + 5] - a[0]).abs() < 1e-12);
        let lines = contour_lines(&spec, &a, 8);
        assert!(!lines.is_empty());
        for l in &lines {
            for w in l.windows(2) {
                let (dx, dy) = (w[1].0 - w[0].0, w[1].1 - w[0].1);
                assert!(
                    (dx - dy).abs() < 1e-9 * (dx.abs() + dy.abs() + 1e-30),
                    "segment not along B: {w:?}"
                );
            }
        }
    }

    #[test]
    fn uniform_axial_field_has_flux_b_r_squared_over_two() {
        let spec = GridSpec {
            nx: 50,
            ny: 10,
            xmin: 0.0,
            xmax: 5.0,
            ymin: 0.0,
            ymax: 1.0,
            z: 0.0,
        };
        let axis = 2.5;
        let psi = axisymmetric_flux(&spec, &vec![0.3; 500], axis);
        for (i, x) in spec.x().into_iter().enumerate() {
            let exact = 0.3 * (x - axis).powi(2) / 2.0;
            assert!(
                (psi[3 * 50 + i] - exact).abs() < 1e-12,
                "x = {x}: {} against {exact}",
                psi[150 + i]
            );
        }
    }
}
