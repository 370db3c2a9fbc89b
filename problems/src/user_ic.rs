//! A run from the user's own particles (`engine --ic FILE.npz --param param.toml`).
//!
//! The `.npz` holds float64 arrays: `pos` (N,3), `vel` (N,3), `mass` (N),
//! `u` (N) *or* `P` (N), `B` (N,3), and optionally `h` (N) (a first guess; the
//! density solve finds h anyway). The box, its boundaries and the dimension come
//! from `[Domain]`, γ from `Hydro.Gamma`. With `P` given, u is set from the
//! pressure and the SPH density on the first evaluation ([`InitialPressure`]).
//! In 2-D `pos[:, 2]` must be 0; v_z and B_z evolve (2.5-D).

use crate::Problem;
use ndarray::{ArrayD, IxDyn};
use ndarray_npy::NpzReader;
use spmhd_engine::params::{
    Check, ParamSchema, ParamSpec, ParamValue::Bool, ParamValue::Float, ParamValue::Int,
    ParamValue::Str,
};
use spmhd_engine::prelude::*;
use spmhd_physics::eos::InitialPressure;
use std::path::Path;

pub struct UserIc;

impl Problem for UserIc {
    fn name(&self) -> &'static str {
        "user_ic"
    }

    fn summary(&self) -> &'static str {
        "the user's particles from an .npz (engine --ic FILE.npz; box and boundaries in [Domain])"
    }

    fn declare_params(&self, s: &mut ParamSchema) {
        s.declare(ParamSpec::new(
            "Mode",
            "ICFFile",
            Str(String::new()),
            "The .npz of initial particles (set by --ic).",
        ));
        s.declare(
            ParamSpec::new("Domain", "Dim", Int(2), "Dimension: 2 or 3.")
                .check(Check::IntOneOf(&[2, 3], "2 or 3")),
        );
        for (key, default, doc) in [
            ("XMin", 0.0, "Lower x edge of the box."),
            ("XMax", 1.0, "Upper x edge of the box."),
            ("YMin", 0.0, "Lower y edge of the box."),
            ("YMax", 1.0, "Upper y edge of the box."),
            ("ZMin", 0.0, "Lower z edge of the box (3-D)."),
            ("ZMax", 1.0, "Upper z edge of the box (3-D)."),
        ] {
            s.declare(ParamSpec::new("Domain", key, Float(default), doc));
        }
        for axis in ["X", "Y", "Z"] {
            let key: &'static str = match axis {
                "X" => "PeriodicX",
                "Y" => "PeriodicY",
                _ => "PeriodicZ",
            };
            s.declare(ParamSpec::new(
                "Domain",
                key,
                Bool(true),
                "Periodic along this axis (false: open).",
            ));
        }
    }

    fn add_to(&self, sim: &mut Simulation) {
        sim.add_plugins(UserIcPlugin);
    }
}

struct UserIcPlugin;

impl Plugin for UserIcPlugin {
    fn build(&self, app: &mut App) {
        app.add_systems(Setup, spawn.in_set(SetupSet::Spawn));
    }
}

/// The box described by `[Domain]`, or why it is not one.
pub fn domain_of(p: &Params) -> Result<Domain, String> {
    let dim = p.usize("Domain", "Dim");
    // The corner XMin, YMin(, ZMin) or XMax, ...; z = 0 in 2-D.
    let corner = |end: &str| {
        let c = |axis: &str| p.f64("Domain", &format!("{axis}{end}"));
        DVec3::new(c("X"), c("Y"), if dim == 3 { c("Z") } else { 0.0 })
    };
    let (lo, hi) = (corner("Min"), corner("Max"));
    for (a, name) in ["X", "Y", "Z"].iter().enumerate().take(dim) {
        if hi[a].is_nan() || lo[a].is_nan() || hi[a] <= lo[a] {
            return Err(format!(
                "[Domain] {name}Max = {} must exceed {name}Min = {}",
                hi[a], lo[a]
            ));
        }
    }
    Ok(Domain {
        dim,
        lo,
        hi,
        periodic: [
            p.bool("Domain", "PeriodicX"),
            p.bool("Domain", "PeriodicY"),
            dim == 3 && p.bool("Domain", "PeriodicZ"),
        ],
    })
}

/// The particles of an `.npz`, checked against `domain`.
pub fn read_particles(
    path: &Path,
    domain: &Domain,
    gamma: f64,
    eta: f64,
) -> Result<Vec<(ParticleBundle, Option<f64>)>, String> {
    let name = path.display().to_string();
    let file = std::fs::File::open(path)
        .map_err(|e| format!("cannot read initial conditions '{name}': {e}"))?;
    let mut npz =
        NpzReader::new(file).map_err(|e| format!("'{name}' is not an .npz archive: {e}"))?;
    let names = npz.names().map_err(|e| format!("'{name}': {e}"))?;
    let need = "needs pos (N,3), vel (N,3), mass (N), u (N) or P (N), B (N,3); optional h (N)";
    let mut read = |key: &str| -> Result<Option<ArrayD<f64>>, String> {
        if !names.iter().any(|n| n == key) {
            return Ok(None);
        }
        npz.by_name::<ndarray::OwnedRepr<f64>, IxDyn>(key)
            .map(Some)
            .map_err(|e| format!("'{name}': array '{key}' is not a float64 array: {e}"))
    };
    let required = |a: Option<ArrayD<f64>>, key: &str| {
        a.ok_or_else(|| format!("'{name}': missing array '{key}' ({need})"))
    };
    let pos = required(read("pos")?, "pos")?;
    let vel = required(read("vel")?, "vel")?;
    let mass = required(read("mass")?, "mass")?;
    let b = required(read("B")?, "B")?;
    let (u, p) = (read("u")?, read("P")?);
    let h = read("h")?;
    let n = mass.len();
    let shape = |a: &ArrayD<f64>, key: &str, width: Option<usize>| -> Result<(), String> {
        let want: Vec<usize> = match width {
            Some(w) => vec![n, w],
            None => vec![n],
        };
        if a.shape() != want.as_slice() {
            return Err(format!(
                "'{name}': array '{key}' has shape {:?}; expected {want:?} (N = {n} from 'mass')",
                a.shape()
            ));
        }
        if let Some(i) = a.iter().position(|v| !v.is_finite()) {
            return Err(format!(
                "'{name}': array '{key}' has a non-finite value (element {i})"
            ));
        }
        Ok(())
    };
    shape(&pos, "pos", Some(3))?;
    shape(&vel, "vel", Some(3))?;
    shape(&b, "B", Some(3))?;
    shape(&mass, "mass", None)?;
    if n == 0 {
        return Err(format!("'{name}': no particles"));
    }
    let energy = match (&u, &p) {
        (Some(_), Some(_)) => {
            return Err(format!(
                "'{name}': both 'u' and 'P' are given: give one (u, the specific internal \
                 energy, or P, the pressure)"
            ));
        }
        (Some(u), _) => {
            shape(u, "u", None)?;
            u
        }
        (None, Some(p)) => {
            shape(p, "P", None)?;
            p
        }
        (None, None) => return Err(format!("'{name}': missing array 'u' or 'P' ({need})")),
    };
    let which = if u.is_some() { "u" } else { "P" };
    if let Some(h) = &h {
        shape(h, "h", None)?;
    }
    let volume = domain.measure() / n as f64;
    // A first guess for h must be usable: between a millionth of the mean
    // spacing and the box's largest side.
    let spacing = volume.powf(1.0 / domain.dim as f64);
    let h_range = (1e-6 * spacing, domain.size().max_element());
    let mut out = Vec::with_capacity(n);
    for i in 0..n {
        let x = DVec3::new(pos[[i, 0]], pos[[i, 1]], pos[[i, 2]]);
        if mass[[i]] <= 0.0 {
            return Err(format!("'{name}': mass[{i}] = {} must be > 0", mass[[i]]));
        }
        if energy[[i]] < 0.0 {
            return Err(format!(
                "'{name}': {which}[{i}] = {} must be ≥ 0",
                energy[[i]]
            ));
        }
        if domain.dim == 2 && x.z != 0.0 {
            return Err(format!(
                "'{name}': pos[{i}, 2] = {} but [Domain] Dim = 2 needs z = 0",
                x.z
            ));
        }
        if !domain.contains(x) {
            return Err(format!(
                "'{name}': particle {i} at ({}, {}, {}) lies outside the [Domain] box {:?}..{:?}",
                x.x,
                x.y,
                x.z,
                domain.lo.to_array(),
                domain.hi.to_array()
            ));
        }
        let hi = match h.as_ref().map(|h| h[[i]]) {
            Some(hi) if !(hi >= h_range.0 && hi <= h_range.1) => {
                return Err(format!(
                    "'{name}': h[{i}] = {hi:e} is no usable first guess: it must lie in \
                     [{:.3e}, {:.3e}] (a millionth of the mean spacing to the box's largest side); \
                     omit 'h' and the engine guesses it",
                    h_range.0, h_range.1
                ));
            }
            Some(hi) => hi,
            None => eta * spacing,
        };
        let v = DVec3::new(vel[[i, 0]], vel[[i, 1]], vel[[i, 2]]);
        let bf = DVec3::new(b[[i, 0]], b[[i, 1]], b[[i, 2]]);
        // With P, a provisional u from the mean density; fixed on the first evaluation.
        let (ui, p_target) = if u.is_some() {
            (energy[[i]], None)
        } else {
            (
                energy[[i]] / ((gamma - 1.0) * mass[[i]] / volume),
                Some(energy[[i]]),
            )
        };
        out.push((
            ParticleBundle::new(i as u64, mass[[i]], x, v, ui, bf, hi),
            p_target,
        ));
    }
    Ok(out)
}

fn spawn(mut commands: Commands, params: Res<Params>, mut domain: ResMut<Domain>) {
    let file = params.str("Mode", "ICFFile").to_string();
    let result = domain_of(&params).and_then(|d| {
        if file.is_empty() {
            return Err("no initial conditions: give --ic FILE.npz (or Mode.ICFFile)".to_string());
        }
        read_particles(
            Path::new(&file),
            &d,
            params.f64("Hydro", "Gamma"),
            params.f64("Hydro", "KernelEta"),
        )
        .map(|p| (d, p))
    });
    match result {
        Err(e) => commands.insert_resource(SetupError(e)),
        Ok((d, particles)) => {
            *domain = d;
            for (bundle, p) in particles {
                match p {
                    Some(p) => commands.spawn((bundle, InitialPressure(p))),
                    None => commands.spawn(bundle),
                };
            }
        }
    }
}
