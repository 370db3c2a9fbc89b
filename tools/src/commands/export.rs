//! `engine export RUN.mcap --frame N|last --grid NX[xNY] --fields rho,P --out FILE.npz`:
//! a snapshot mapped to a grid (appendix A) as float64 arrays of shape (NY, NX),
//! row j = y index, cell-centred, plus `x`, `y`, the frame's `time` and, of a
//! 3-D run, the `z` of the x–y plane taken (the box's mid-plane).

use crate::Failure;
use crate::gridding::{GridSpec, grid_fields};
use crate::recording::{FrameChoice, Recording};
use clap::Args;
use ndarray::{Array1, Array2, arr0};
use ndarray_npy::NpzWriter;
use std::path::{Path, PathBuf};

#[derive(Args, Debug)]
pub struct ExportArgs {
    /// The run's recording (RunName.mcap).
    pub recording: PathBuf,
    /// Snapshot: its index, `last`, or `all` (then FILE_0000.npz, FILE_0001.npz, ...).
    #[arg(long, default_value = "last")]
    pub frame: FrameChoice,
    /// Grid size NX or NXxNY (NY defaults to keep cells square).
    #[arg(long, default_value = "256")]
    pub grid: GridSize,
    /// Fields, comma separated: rho, P, u, bmag, vmag, vx, vy, vz, Bx, By, Bz, psi, divB, h.
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "rho,P,bmag,vx,vy,Bx,By,Bz"
    )]
    pub fields: Vec<String>,
    /// Output file (.npz).
    #[arg(long)]
    pub out: PathBuf,
    /// Read a damaged recording's intact frames, skipping the damage.
    #[arg(long)]
    pub salvage: bool,
}

/// `NX` or `NXxNY`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GridSize {
    pub nx: usize,
    pub ny: Option<usize>,
}

/// The most cells along a side of a grid (8192² float64 cells are 512 MiB a field).
pub const MAX_GRID: usize = 8192;

impl std::str::FromStr for GridSize {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        let bad = || {
            format!(
                "'{s}' is not a grid size: use NX or NXxNY with sizes 2 to {MAX_GRID}, e.g. 256 or 128x256"
            )
        };
        let mut it = s.split('x');
        let nx: usize = it.next().and_then(|v| v.parse().ok()).ok_or_else(bad)?;
        let ny: Option<usize> = match it.next() {
            Some(v) => Some(v.parse().map_err(|_| bad())?),
            None => None,
        };
        let fits = |n: usize| (2..=MAX_GRID).contains(&n);
        if it.next().is_some() || !fits(nx) || ny.is_some_and(|n| !fits(n)) {
            return Err(bad());
        }
        Ok(GridSize { nx, ny })
    }
}

impl GridSize {
    /// The full grid over the recording's box.
    pub fn spec(&self, rec: &Recording) -> GridSpec {
        let d = rec.domain();
        let l = d.size();
        let ny = self.ny.unwrap_or(
            ((self.nx as f64) * l.y / l.x)
                .round()
                .clamp(2.0, MAX_GRID as f64) as usize,
        );
        GridSpec::whole(&d, self.nx, ny)
    }
}

fn numbered(out: &Path, index: usize) -> PathBuf {
    let stem = out.file_stem().and_then(|s| s.to_str()).unwrap_or("export");
    out.with_file_name(format!("{stem}_{index:04}.npz"))
}

pub fn run(a: &ExportArgs) -> Result<(), Failure> {
    let rec = Recording::open_with(&a.recording, a.salvage)?;
    let spec = a.grid.spec(&rec);
    let frames = rec.frames(a.frame)?;
    let many = frames.len() > 1;
    let plane = if rec.domain().dim == 3 {
        format!(" (the x–y plane z = {}, the box's mid-plane)", spec.z)
    } else {
        String::new()
    };
    for (index, snap) in frames {
        let g = grid_fields(&snap, &rec.domain(), rec.kernel(), spec, &a.fields)?;
        let path = if many {
            numbered(&a.out, index)
        } else {
            a.out.clone()
        };
        write_npz(&path, &g, snap.time, rec.domain().dim == 3)?;
        println!(
            "frame {index} (t = {:.6}) -> {}{plane}",
            snap.time,
            path.display()
        );
    }
    Ok(())
}

fn write_npz(
    path: &Path,
    g: &crate::gridding::Gridded,
    time: f64,
    three_d: bool,
) -> Result<(), Failure> {
    let fail =
        |e: &dyn std::fmt::Display| Failure::run(format!("cannot write {}: {e}", path.display()));
    // Built in memory and written in one go: a full disk or a missing folder
    // is then one plain I/O error, and no half-written archive is left behind.
    let mut npz = NpzWriter::new(std::io::Cursor::new(Vec::new()));
    let (nx, ny) = (g.spec.nx, g.spec.ny);
    for (name, v) in g.names.iter().zip(&g.values) {
        let a = Array2::from_shape_vec((ny, nx), v.clone()).expect("grid of NY × NX values");
        npz.add_array(name.as_str(), &a).map_err(|e| fail(&e))?;
    }
    npz.add_array("x", &Array1::from(g.spec.x()))
        .map_err(|e| fail(&e))?;
    npz.add_array("y", &Array1::from(g.spec.y()))
        .map_err(|e| fail(&e))?;
    npz.add_array("time", &arr0(time)).map_err(|e| fail(&e))?;
    if three_d {
        npz.add_array("z", &arr0(g.spec.z)).map_err(|e| fail(&e))?;
    }
    let bytes = npz.finish().map_err(|e| fail(&e))?.into_inner();
    if let Some(parent) = path.parent().filter(|p| !p.as_os_str().is_empty()) {
        std::fs::create_dir_all(parent).map_err(|e| fail(&e))?;
    }
    // A device or a pipe is written as it is; a file is replaced whole.
    if path.exists() && !path.is_file() {
        return std::fs::write(path, &bytes).map_err(|e| fail(&e));
    }
    let partial = path.with_extension("npz.partial");
    std::fs::write(&partial, &bytes)
        .and_then(|()| std::fs::rename(&partial, path))
        .map_err(|e| {
            let _ = std::fs::remove_file(&partial);
            fail(&e)
        })
}
