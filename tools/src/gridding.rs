//! Particle fields mapped to a grid with the normalised SPH interpolation of
//! the seed's appendix A:
//! Q(x) = Σ_j (m_j/ρ_j) Q_j W(x − x_j, h_j) / Σ_j (m_j/ρ_j) W(x − x_j, h_j).

use crate::Failure;
use glam::DVec3;
use rayon::prelude::*;
use spmhd_engine::domain::Domain;
use spmhd_engine::kernels::{Kernel, KernelEval, KernelKind};
use spmhd_engine::neighbours::CellGrid;
use spmhd_engine::recording::{Column, Snapshot};
use spmhd_engine::with_kernel;

/// Quantities that can be gridded, derived from a snapshot's columns.
pub const FIELDS: [&str; 14] = [
    "rho", "P", "u", "bmag", "vmag", "vx", "vy", "vz", "Bx", "By", "Bz", "psi", "divB", "h",
];

/// Per-particle values of `field` (one of [`FIELDS`]).
pub fn particle_values(s: &Snapshot, field: &str) -> Result<Vec<f64>, Failure> {
    let scalar = |name: &str| match s.column(name) {
        Some(Column::F64(v)) => Ok(v.clone()),
        _ => Err(Failure::input(format!(
            "the snapshot has no column '{name}'"
        ))),
    };
    let vector = |name: &str| match s.column(name) {
        Some(Column::Vec3(v)) => Ok(v.clone()),
        _ => Err(Failure::input(format!(
            "the snapshot has no column '{name}'"
        ))),
    };
    let comp = |name: &str, a: usize| vector(name).map(|v| v.iter().map(|x| x[a]).collect());
    match field {
        "rho" | "P" | "u" | "psi" | "divB" | "h" => scalar(field),
        "bmag" => vector("B").map(|v| v.iter().map(|b| b.length()).collect()),
        "vmag" => vector("vel").map(|v| v.iter().map(|b| b.length()).collect()),
        "vx" => comp("vel", 0),
        "vy" => comp("vel", 1),
        "vz" => comp("vel", 2),
        "Bx" => comp("B", 0),
        "By" => comp("B", 1),
        "Bz" => comp("B", 2),
        other => Err(Failure::input(format!(
            "unknown field '{other}' (fields: {})",
            FIELDS.join(", ")
        ))),
    }
}

/// A rectangular region of the plane z = `z` (2-D runs: z = 0), cell-centred.
#[derive(Clone, Copy, Debug)]
pub struct GridSpec {
    pub nx: usize,
    pub ny: usize,
    pub xmin: f64,
    pub xmax: f64,
    pub ymin: f64,
    pub ymax: f64,
    pub z: f64,
}

impl GridSpec {
    /// The whole box of `domain` (its mid-plane in 3-D).
    pub fn whole(domain: &Domain, nx: usize, ny: usize) -> GridSpec {
        GridSpec {
            nx,
            ny,
            xmin: domain.lo.x,
            xmax: domain.hi.x,
            ymin: domain.lo.y,
            ymax: domain.hi.y,
            z: if domain.dim == 3 {
                0.5 * (domain.lo.z + domain.hi.z)
            } else {
                0.0
            },
        }
    }

    pub fn x(&self) -> Vec<f64> {
        (0..self.nx)
            .map(|i| self.xmin + (i as f64 + 0.5) * (self.xmax - self.xmin) / self.nx as f64)
            .collect()
    }

    pub fn y(&self) -> Vec<f64> {
        (0..self.ny)
            .map(|j| self.ymin + (j as f64 + 0.5) * (self.ymax - self.ymin) / self.ny as f64)
            .collect()
    }
}

/// Gridded fields: `values[k][j * nx + i]` is field k at (x_i, y_j); NaN where no
/// particle's kernel reaches.
pub struct Gridded {
    pub spec: GridSpec,
    pub names: Vec<String>,
    pub values: Vec<Vec<f64>>,
}

impl Gridded {
    pub fn field(&self, name: &str) -> Option<&[f64]> {
        self.names
            .iter()
            .position(|n| n == name)
            .map(|k| self.values[k].as_slice())
    }
}

/// Interpolates `fields` of snapshot `s` (taken in `domain` with `kernel`) onto `spec`.
pub fn grid_fields(
    s: &Snapshot,
    domain: &Domain,
    kernel: KernelKind,
    spec: GridSpec,
    fields: &[String],
) -> Result<Gridded, Failure> {
    let (
        Some(Column::Vec3(pos)),
        Some(Column::F64(h)),
        Some(Column::F64(m)),
        Some(Column::F64(rho)),
    ) = (
        s.column("pos"),
        s.column("h"),
        s.column("mass"),
        s.column("rho"),
    )
    else {
        return Err(Failure::input("the snapshot lacks pos, h, mass or rho"));
    };
    let q: Vec<Vec<f64>> = fields
        .iter()
        .map(|f| particle_values(s, f))
        .collect::<Result<_, _>>()?;
    let vol: Vec<f64> = m.iter().zip(rho).map(|(m, r)| m / r).collect();
    let h_max = h.iter().cloned().fold(0.0, f64::max);
    let (grid, perm) = CellGrid::build(domain, pos, kernel.radius() * h_max);
    let sp: Vec<DVec3> = perm.iter().map(|&p| pos[p as usize]).collect();
    let sorted = |v: &[f64]| -> Vec<f64> { perm.iter().map(|&p| v[p as usize]).collect() };
    let (sh, sv) = (sorted(h), sorted(&vol));
    let sq: Vec<Vec<f64>> = q.iter().map(|v| sorted(v)).collect();
    let (xs, ys) = (spec.x(), spec.y());
    let rows: Vec<Vec<Vec<f64>>> = with_kernel!(kernel, K => {
        let k = KernelEval::<K>::new(domain.dim);
        ys.par_iter()
            .map(|&y| {
                xs.iter()
                    .map(|&x| {
                        let at = domain.wrap(DVec3::new(x, y, spec.z));
                        let mut norm = 0.0;
                        let mut acc = vec![0.0; sq.len()];
                        grid.for_each_within(&sp, at, K::RADIUS * h_max, |j, _, _, r2| {
                            let j = j as usize;
                            let w = sv[j] * k.w(r2.sqrt(), sh[j]);
                            norm += w;
                            for (a, qv) in acc.iter_mut().zip(&sq) {
                                *a += w * qv[j];
                            }
                        });
                        acc.into_iter().map(|a| if norm > 0.0 { a / norm } else { f64::NAN }).collect()
                    })
                    .collect()
            })
            .collect()
    });
    let mut values = vec![Vec::with_capacity(spec.nx * spec.ny); fields.len()];
    for row in rows {
        for cell in row {
            for (k, v) in cell.into_iter().enumerate() {
                values[k].push(v);
            }
        }
    }
    Ok(Gridded {
        spec,
        names: fields.to_vec(),
        values,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use spmhd_engine::recording::Column;
    use std::f64::consts::PI;

    /// A lattice snapshot of n² particles in the unit box with P = f(x, y).
    fn lattice(n: usize, f: impl Fn(f64, f64) -> f64) -> (Snapshot, Domain) {
        let d = 1.0 / n as f64;
        let pos: Vec<DVec3> = (0..n * n)
            .map(|k| DVec3::new(((k % n) as f64 + 0.5) * d, ((k / n) as f64 + 0.5) * d, 0.0))
            .collect();
        let p = pos.iter().map(|x| f(x.x, x.y)).collect();
        let s = Snapshot {
            time: 0.0,
            step: 0,
            dt: 0.0,
            columns: vec![
                ("pos".into(), Column::Vec3(pos)),
                ("mass".into(), Column::F64(vec![d * d; n * n])),
                ("rho".into(), Column::F64(vec![1.0; n * n])),
                ("h".into(), Column::F64(vec![1.2 * d; n * n])),
                ("P".into(), Column::F64(p)),
            ],
            restart: serde_json::Value::Null,
        };
        (
            s,
            Domain::periodic_box(2, DVec3::ZERO, DVec3::new(1.0, 1.0, 0.0)),
        )
    }

    #[test]
    fn analytic_field_on_a_lattice_is_reproduced() {
        let f = |x: f64, y: f64| (2.0 * PI * x).sin() * (2.0 * PI * y).cos() + 0.3 * x;
        let (s, domain) = lattice(256, f);
        let spec = GridSpec {
            nx: 40,
            ny: 30,
            ..GridSpec::whole(&domain, 40, 30)
        };
        let g = grid_fields(&s, &domain, KernelKind::Gaussian, spec, &["P".to_string()]).unwrap();
        let (xs, ys) = (spec.x(), spec.y());
        let mut worst = 0.0f64;
        for (j, &y) in ys.iter().enumerate() {
            for (i, &x) in xs.iter().enumerate() {
                // The linear part is not periodic: compare away from the x seam.
                if x > 0.05 && x < 0.95 {
                    worst = worst.max((g.values[0][j * spec.nx + i] - f(x, y)).abs());
                }
            }
        }
        assert!(worst < 1e-3, "max |Q_grid − Q| = {worst:.3e}");
    }

    #[test]
    fn unknown_fields_are_named() {
        let (s, domain) = lattice(8, |_, _| 1.0);
        let e = grid_fields(
            &s,
            &domain,
            KernelKind::Gaussian,
            GridSpec::whole(&domain, 4, 4),
            &["rhoo".to_string()],
        );
        assert!(e.err().unwrap().message.contains("unknown field 'rhoo'"));
    }
}
