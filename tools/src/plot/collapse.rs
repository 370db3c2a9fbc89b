//! The seed's collapse figures (§2.2.6, PlotType 0 and 1): the plane y = y_c
//! through the cloud's centre, seen as x–z, with log₁₀ ρ on the left and the
//! toroidal field B_φ (about the z axis through the centre) on the right.
//! Type 0 shows the particles with |y − y_c| ≤ h; type 1 the fields gridded on
//! the plane, with poloidal field lines (contours of the axisymmetric flux
//! ∫ R B_z dR) and poloidal velocity arrows (v_x, v_z). Axes are in au from the
//! centre and the colours in g cm⁻³ and μG when the recording carries the
//! run's `physical_units`, in code units otherwise.

use super::figure::{Axes, Bounds};
use super::{Content, Overlay, arrows, fieldlines, style};
use crate::Failure;
use crate::gridding::{GridSpec, grid_fields};
use crate::recording::Recording;
use glam::DVec3;
use spmhd_engine::recording::{Column, Snapshot};

/// Code-to-physical factors of the plot: length (au), density, field (μG).
struct Units {
    length: f64,
    density: f64,
    field: f64,
    time_yr: Option<f64>,
    velocity_kms: Option<f64>,
}

fn units(rec: &Recording) -> Units {
    let u = &rec.info["physical_units"];
    let get = |k: &str| u[k].as_f64();
    match (
        get("length_au"),
        get("density_g_cm3"),
        get("field_microgauss"),
    ) {
        (Some(length), Some(density), Some(field)) => Units {
            length,
            density,
            field,
            time_yr: get("time_yr"),
            velocity_kms: get("velocity_kms"),
        },
        _ => Units {
            length: 1.0,
            density: 1.0,
            field: 1.0,
            time_yr: None,
            velocity_kms: None,
        },
    }
}

fn centre(rec: &Recording) -> DVec3 {
    let d = rec.domain();
    0.5 * (d.lo + d.hi)
}

/// "mhd_collapse  t = 0.5200 = 0.96 t_ff = 2.3e4 yr".
pub(super) fn title(rec: &Recording, snap: &Snapshot, show_time: bool) -> String {
    let mut t = rec.problem().to_string();
    if show_time {
        let t_ff = (3.0 * std::f64::consts::PI / 32.0).sqrt();
        t.push_str(&format!(
            "   t = {:.4} = {:.3} t_ff",
            snap.time,
            snap.time / t_ff
        ));
        if let Some(yr) = units(rec).time_yr {
            t.push_str(&format!(" = {:.3e} yr", snap.time * yr));
        }
    }
    t
}

fn vec3(s: &Snapshot, name: &str) -> Result<Vec<DVec3>, Failure> {
    match s.column(name) {
        Some(Column::Vec3(v)) => Ok(v.clone()),
        _ => Err(Failure::input(format!(
            "the snapshot has no column '{name}'"
        ))),
    }
}

fn scalar(s: &Snapshot, name: &str) -> Result<Vec<f64>, Failure> {
    match s.column(name) {
        Some(Column::F64(v)) => Ok(v.clone()),
        _ => Err(Failure::input(format!(
            "the snapshot has no column '{name}'"
        ))),
    }
}

/// B_φ about the z axis through `c`.
fn b_phi(x: DVec3, b: DVec3, c: DVec3) -> f64 {
    let phi = (x.y - c.y).atan2(x.x - c.x);
    -b.x * phi.sin() + b.y * phi.cos()
}

/// (x, y, z) → (x, z, y): the plane y = y_c becomes the gridder's plane z = y_c.
fn swap(v: DVec3) -> DVec3 {
    DVec3::new(v.x, v.z, v.y)
}

/// The figure's content and its bounds in drawing coordinates; `spec` is the
/// region in code-unit (x, z) with its plane at the box centre.
pub(super) fn content(
    rec: &Recording,
    snap: &Snapshot,
    spec: GridSpec,
    plot_type: u8,
) -> Result<(Content, Bounds), Failure> {
    let (c, u) = (centre(rec), units(rec));
    let (pos, vel, b) = (vec3(snap, "pos")?, vec3(snap, "vel")?, vec3(snap, "B")?);
    let (mass, rho, h) = (
        scalar(snap, "mass")?,
        scalar(snap, "rho")?,
        scalar(snap, "h")?,
    );
    let bphi: Vec<f64> = pos.iter().zip(&b).map(|(x, b)| b_phi(*x, *b, c)).collect();
    let physical = u.length != 1.0;
    let axes = Axes {
        names: if physical {
            ["x − x_c [au]", "z − z_c [au]"]
        } else {
            ["x − x_c", "z − z_c"]
        },
    };
    // Drawing coordinates: from the centre, in au (or code units).
    let draw = |(x, z): (f64, f64)| ((x - c.x) * u.length, (z - c.z) * u.length);
    let (x0, y0) = draw((spec.xmin, spec.ymin));
    let (x1, y1) = draw((spec.xmax, spec.ymax));
    let shown = GridSpec {
        xmin: x0,
        xmax: x1,
        ymin: y0,
        ymax: y1,
        ..spec
    };
    let bounds = Bounds {
        axes,
        ..Bounds::of(&shown)
    };
    let (rho_caption, bphi_caption) = if physical {
        ("log₁₀ ρ [g cm⁻³]", "B_φ [μG]")
    } else {
        ("log₁₀ ρ", "B_φ")
    };
    let log_rho = |r: f64| (r * u.density).log10();
    if plot_type == 0 {
        let near: Vec<usize> = (0..pos.len())
            .filter(|&i| (pos[i].y - c.y).abs() <= h[i])
            .collect();
        let content = Content::Particles {
            pos: near
                .iter()
                .map(|&i| {
                    let (x, z) = draw((pos[i].x, pos[i].z));
                    DVec3::new(x, z, 0.0)
                })
                .collect(),
            side: near
                .iter()
                .map(|&i| (mass[i] / rho[i]).cbrt() * u.length)
                .collect(),
            panels: [
                (
                    near.iter().map(|&i| log_rho(rho[i])).collect(),
                    format!("{rho_caption}, |y − y_c| ≤ h"),
                ),
                (
                    near.iter().map(|&i| bphi[i] * u.field).collect(),
                    bphi_caption.to_string(),
                ),
            ],
        };
        return Ok((content, bounds));
    }
    // Only the particles whose kernels reach the plane, in swapped axes.
    let radius = rec.kernel().radius();
    let keep: Vec<usize> = (0..pos.len())
        .filter(|&i| (pos[i].y - c.y).abs() < radius * h[i])
        .collect();
    let pick = |v: &[f64]| -> Vec<f64> { keep.iter().map(|&i| v[i]).collect() };
    let pick3 = |v: &[DVec3]| -> Vec<DVec3> { keep.iter().map(|&i| swap(v[i])).collect() };
    let slab = Snapshot {
        time: snap.time,
        step: snap.step,
        dt: snap.dt,
        columns: vec![
            ("pos".into(), Column::Vec3(pick3(&pos))),
            ("vel".into(), Column::Vec3(pick3(&vel))),
            ("B".into(), Column::Vec3(pick3(&b))),
            ("mass".into(), Column::F64(pick(&mass))),
            ("rho".into(), Column::F64(pick(&rho))),
            ("h".into(), Column::F64(pick(&h))),
            // B_φ rides in the slab's ψ column, the gridder's scalar slot.
            ("psi".into(), Column::F64(pick(&bphi))),
        ],
        restart: serde_json::Value::Null,
    };
    let names: Vec<String> = ["rho", "psi", "By", "vx", "vy"].map(String::from).to_vec();
    let spec = GridSpec { z: c.y, ..spec };
    let g = grid_fields(&slab, &rec.domain(), rec.kernel(), spec, &names)?;
    let get = |n: &str| g.field(n).unwrap().to_vec();
    let psi = fieldlines::axisymmetric_flux(&spec, &get("By"), c.x);
    // No lines across the vacuum, where Ψ is only carried along the rows.
    let gas: Vec<bool> = get("rho").iter().map(|r| r.is_finite()).collect();
    let lines = fieldlines::clip_to_cells(&spec, fieldlines::contour_lines(&spec, &psi, 16), &gas);
    let (arrow_list, key) = arrows(&spec, &get("vx"), &get("vy"));
    let overlay = Overlay {
        lines: lines
            .into_iter()
            .map(|l| l.into_iter().map(draw).collect())
            .collect(),
        arrows: arrow_list
            .into_iter()
            .map(|(a, b)| (draw(a), draw(b)))
            .collect(),
        arrow_key: key.map(|(length, v)| {
            let label = match u.velocity_kms {
                Some(kms) => format!("|v| = {} km/s", style::log_tick_label(v * kms)),
                None => format!("|v| = {}", style::log_tick_label(v)),
            };
            (length * u.length, label)
        }),
    };
    let content = Content::Maps {
        spec: shown,
        panels: [
            (
                get("rho").into_iter().map(log_rho).collect(),
                format!("{rho_caption}, field lines, velocity"),
            ),
            (
                get("psi").into_iter().map(|v| v * u.field).collect(),
                format!("{bphi_caption}, field lines"),
            ),
        ],
        overlay,
    };
    Ok((content, bounds))
}
