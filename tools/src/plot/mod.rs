//! `engine plot RUN.mcap --frame N|last|all --type 0|1|2 --out DIR`: the seed's
//! figures (its `plot.out`, appendix A):
//!
//! * type 0: particles coloured by ρ (left) and |B| (right), with colour bars;
//! * type 1: the same fields mapped to a grid, with field lines (contours of A_z)
//!   and velocity arrows;
//! * type 2: ρ, P, v_x and B_y of the particles against x (shock tubes);
//! * `mhd_alfven`, type 0: B_z along ξ against the exact solution, and the B_z map;
//! * `mhd_collapse`, types 0 and 1: the plane through the centre y = y_c seen as
//!   x–z, log ρ (left) and B_φ (right), in au, g cm⁻³ and μG (`plot/collapse.rs`).
//!
//! `--param plot.toml` accepts the seed's plot file: `[Mode] PlotType, WriteMode,
//! ShowTime`, `[TargetFiles] FileStart, FileEnd` and per-problem sections
//! (`[AlfvenWave]`, `[OrszagTang]`, `[BlastWave]`, …) with `OutDir, FileName,
//! DataDir, PlotType, Xmin, Xmax, Ymin, Ymax, GridSize`. WriteMode 0 is pdf,
//! 2 png; 1 (eps) is written as SVG, and the command says so.
//!
//! PDF figures are the SVG figure converted (`pdf.rs`).

mod collapse;
mod fieldlines;
mod figure;
mod pdf;
pub mod save;
mod seed_toml;
pub mod style;

use crate::Failure;
use crate::gridding::{GridSpec, grid_fields};
use crate::recording::{FrameChoice, Recording};
use clap::Args;
use figure::{BAR_WIDTH, Bounds, Overlay};
use plotters::coord::Shift;
use plotters::prelude::*;
use spmhd_engine::recording::{Column, Snapshot};
use std::path::{Path, PathBuf};

#[derive(Args, Debug, Default)]
pub struct PlotArgs {
    /// The run's recording (RunName.mcap); with --param, DataDir's recording by default.
    pub recording: Option<PathBuf>,
    /// Read a damaged recording's intact frames, skipping the damage.
    #[arg(long)]
    pub salvage: bool,
    /// A seed-style plot parameter file (plot.toml).
    #[arg(long, value_name = "FILE")]
    pub param: Option<PathBuf>,
    /// Snapshot: its index, `last` or `all` [default: last].
    #[arg(long)]
    pub frame: Option<FrameChoice>,
    /// 0: particles; 1: gridded maps with field lines and velocity arrows;
    /// 2: ρ, P, v_x, B_y of the particles against x (shock tubes) [default: 1].
    #[arg(long = "type", value_name = "0|1|2")]
    pub plot_type: Option<u8>,
    /// Output folder [default: plots].
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Grid cells along y for the maps [default: 200].
    #[arg(long, value_name = "N")]
    pub grid: Option<usize>,
    /// png, svg or pdf [default: png].
    #[arg(long)]
    pub format: Option<Format>,
    /// Figure size in pixels, WxH [default: from the box's aspect ratio].
    #[arg(long, value_name = "WxH")]
    pub size: Option<FigureSize>,
    /// Plot region in code units, XMIN:XMAX:YMIN:YMAX (for mhd_collapse the
    /// x–z plane) [default: the whole box].
    #[arg(long, value_name = "X0:X1:Y0:Y1")]
    pub region: Option<Region>,
}

/// `--region X0:X1:Y0:Y1`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Region(pub [f64; 4]);

impl std::str::FromStr for Region {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        let bad = || {
            format!(
                "'{s}' is not a region: use XMIN:XMAX:YMIN:YMAX with XMIN < XMAX and YMIN < YMAX, e.g. 2:3:2:3"
            )
        };
        let v: Vec<f64> = s
            .split(':')
            .map(|t| t.trim().parse::<f64>())
            .collect::<Result<_, _>>()
            .map_err(|_| bad())?;
        match v[..] {
            [x0, x1, y0, y1] if x0 < x1 && y0 < y1 && v.iter().all(|x| x.is_finite()) => {
                Ok(Region([x0, x1, y0, y1]))
            }
            _ => Err(bad()),
        }
    }
}

/// `--size WxH`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FigureSize(pub u32, pub u32);

impl std::str::FromStr for FigureSize {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        let bad = || {
            format!(
                "'{s}' is not a figure size: use WxH in pixels, each 200 to 8000, e.g. 1400x700"
            )
        };
        let (w, h) = s.split_once('x').ok_or_else(bad)?;
        let (w, h): (u32, u32) = (w.parse().map_err(|_| bad())?, h.parse().map_err(|_| bad())?);
        if !(200..=8000).contains(&w) || !(200..=8000).contains(&h) {
            return Err(bad());
        }
        Ok(FigureSize(w, h))
    }
}

pub use save::Format;

/// Everything one figure needs, resolved from the flags and plot.toml.
#[derive(Clone, Debug)]
pub struct PlotOptions {
    pub plot_type: u8,
    pub format: Format,
    pub show_time: bool,
    pub out_dir: PathBuf,
    pub prefix: Option<String>,
    pub grid_y: usize,
    pub region: [Option<f64>; 4],
    pub size: Option<FigureSize>,
}

pub fn run(a: &PlotArgs) -> Result<(), Failure> {
    let seed = match &a.param {
        Some(p) => Some(seed_toml::SeedPlotFile::read(p)?),
        None => None,
    };
    let recording = match (&a.recording, &seed) {
        (Some(r), _) => r.clone(),
        (None, Some(s)) => s.recording_in_data_dir()?,
        (None, None) => {
            return Err(Failure::input(
                "give the run's recording: engine plot RUN.mcap",
            ));
        }
    };
    let rec = Recording::open_with(&recording, a.salvage)?;
    let section = seed.as_ref().map(|s| s.section_for(rec.problem()));
    let opts = PlotOptions {
        plot_type: a
            .plot_type
            .or(section.as_ref().and_then(|s| s.plot_type))
            .unwrap_or(1),
        format: a
            .format
            .or(seed.as_ref().and_then(|s| s.format()))
            .unwrap_or(Format::Png),
        show_time: seed.as_ref().is_none_or(|s| s.show_time),
        out_dir: a
            .out
            .clone()
            .or(section.as_ref().and_then(|s| s.out_dir.clone()))
            .unwrap_or_else(|| PathBuf::from("plots")),
        prefix: section.as_ref().and_then(|s| s.file_name.clone()),
        grid_y: a
            .grid
            .or(section.as_ref().and_then(|s| s.grid_size))
            .unwrap_or(200),
        region: match a.region {
            Some(Region(r)) => r.map(Some),
            None => section.as_ref().map(|s| s.region).unwrap_or([None; 4]),
        },
        size: a.size,
    };
    if opts.plot_type > 2 {
        return Err(Failure::input(format!(
            "--type {}: plot types are 0 (particles), 1 (gridded maps) and 2 (profiles along x)",
            opts.plot_type
        )));
    }
    let most = crate::commands::export::MAX_GRID;
    if !(2..=most).contains(&opts.grid_y) {
        return Err(Failure::input(format!(
            "--grid {}: give 2 to {most} cells",
            opts.grid_y
        )));
    }
    if let Some(note) = seed.as_ref().and_then(|s| s.format_note()) {
        eprintln!("{note}");
    }
    let frames = match (a.frame, &seed) {
        (Some(f), _) => rec.frames(f)?,
        (None, Some(s)) => s.frame_range(rec.frames(FrameChoice::All)?),
        (None, None) => rec.frames(FrameChoice::Last)?,
    };
    std::fs::create_dir_all(&opts.out_dir)
        .map_err(|e| Failure::run(format!("cannot create {}: {e}", opts.out_dir.display())))?;
    for (index, snap) in &frames {
        let path = render(&rec, snap, *index, &opts)?;
        println!("frame {index} (t = {:.6}) -> {}", snap.time, path.display());
    }
    Ok(())
}

/// Draws one frame and returns the file written.
pub fn render(
    rec: &Recording,
    snap: &Snapshot,
    index: usize,
    opts: &PlotOptions,
) -> Result<PathBuf, Failure> {
    let run_name = rec.info["params"]["IO"]["RunName"]
        .as_str()
        .unwrap_or(rec.problem())
        .to_string();
    let prefix = opts.prefix.clone().unwrap_or(run_name);
    let path = opts.out_dir.join(format!(
        "{prefix}_type{}_{index:04}.{}",
        opts.plot_type,
        opts.format.extension()
    ));
    let fig = Figure::prepare(rec, snap, opts)?;
    let size = opts.size.map(|s| (s.0, s.1)).unwrap_or_else(|| fig.size());
    save::save(&fig, &path, size).map_err(Failure::run)?;
    Ok(path)
}

/// What a figure shows, computed before drawing.
enum Content {
    /// Particles (plot coordinates in x, y) coloured by two fields with their captions.
    Particles {
        pos: Vec<glam::DVec3>,
        side: Vec<f64>,
        panels: [(Vec<f64>, String); 2],
    },
    /// Two gridded fields with captions; field lines on both, arrows on the first.
    Maps {
        spec: GridSpec,
        panels: [(Vec<f64>, String); 2],
        overlay: Overlay,
    },
    Alfven {
        points: Vec<(f64, f64)>,
        exact: Vec<(f64, f64)>,
        spec: GridSpec,
        bz: Vec<f64>,
    },
    /// Particle values against x, four panels.
    Profiles {
        panels: Vec<(&'static str, Vec<(f64, f64)>)>,
        x_range: (f64, f64),
    },
}

struct Figure {
    title: String,
    bounds: Bounds,
    content: Content,
}

fn region_spec(rec: &Recording, opts: &PlotOptions) -> GridSpec {
    let d = rec.domain();
    let mut spec = GridSpec::whole(&d, 2, 2);
    let [x0, x1, y0, y1] = opts.region;
    spec.xmin = x0.unwrap_or(spec.xmin);
    spec.xmax = x1.unwrap_or(spec.xmax);
    spec.ymin = y0.unwrap_or(spec.ymin);
    spec.ymax = y1.unwrap_or(spec.ymax);
    spec.ny = opts.grid_y;
    spec.nx = ((opts.grid_y as f64) * (spec.xmax - spec.xmin) / (spec.ymax - spec.ymin))
        .round()
        .clamp(2.0, crate::commands::export::MAX_GRID as f64) as usize;
    spec
}

impl Figure {
    fn prepare(rec: &Recording, snap: &Snapshot, opts: &PlotOptions) -> Result<Figure, Failure> {
        let spec = region_spec(rec, opts);
        let mut title = rec.problem().to_string();
        if opts.show_time {
            title.push_str(&format!("   t = {:.4}", snap.time));
        }
        if rec.domain().dim == 3 && opts.plot_type != 2 {
            // What a map of a 3-D run shows (the collapse says its own).
            title.push_str(&format!("   (the plane z = {})", spec.z));
        }
        let values = |f: &str| crate::gridding::particle_values(snap, f);
        let content = if opts.plot_type == 2 {
            let Some(Column::Vec3(pos)) = snap.column("pos") else {
                return Err(Failure::input("the snapshot has no positions"));
            };
            let mut panels = Vec::new();
            for (field, label) in [
                ("rho", "density ρ"),
                ("P", "pressure P"),
                ("vx", "v_x"),
                ("By", "B_y"),
            ] {
                let v = values(field)?;
                panels.push((label, pos.iter().zip(v).map(|(x, v)| (x.x, v)).collect()));
            }
            Content::Profiles {
                panels,
                x_range: (spec.xmin, spec.xmax),
            }
        } else if rec.problem() == "mhd_collapse" {
            let (content, bounds) = collapse::content(rec, snap, spec, opts.plot_type)?;
            return Ok(Figure {
                title: collapse::title(rec, snap, opts.show_time),
                bounds,
                content,
            });
        } else if rec.problem() == "mhd_alfven" && opts.plot_type == 0 {
            alfven_content(rec, snap, spec)?
        } else if opts.plot_type == 0 {
            let Some(Column::Vec3(pos)) = snap.column("pos") else {
                return Err(Failure::input("the snapshot has no positions"));
            };
            let (Some(Column::F64(m)), rho) = (snap.column("mass"), values("rho")?) else {
                return Err(Failure::input("the snapshot has no masses"));
            };
            // Side of the area each particle stands for: (m/ρ)^(1/2) in 2-D.
            let side = m.iter().zip(&rho).map(|(m, r)| (m / r).sqrt()).collect();
            Content::Particles {
                pos: pos.clone(),
                side,
                panels: [
                    (rho, style::label("rho").to_string()),
                    (values("bmag")?, style::label("bmag").to_string()),
                ],
            }
        } else {
            let names: Vec<String> = ["rho", "bmag", "Bx", "By", "vx", "vy"]
                .map(String::from)
                .to_vec();
            let g = grid_fields(snap, &rec.domain(), rec.kernel(), spec, &names)?;
            let get = |n: &str| g.field(n).unwrap().to_vec();
            let a = fieldlines::flux_function(&spec, &get("Bx"), &get("By"));
            let (arrows, key) = arrows(&spec, &get("vx"), &get("vy"));
            let overlay = Overlay {
                lines: fieldlines::contour_lines(&spec, &a, 16),
                arrows,
                arrow_key: key
                    .map(|(length, v)| (length, format!("|v| = {}", style::log_tick_label(v)))),
            };
            Content::Maps {
                spec,
                panels: [
                    (get("rho"), "density ρ, field lines, velocity".to_string()),
                    (get("bmag"), "|B|, field lines".to_string()),
                ],
                overlay,
            }
        };
        Ok(Figure {
            title,
            bounds: Bounds::of(&spec),
            content,
        })
    }

    /// Two panels, each a plot area of about 480 px on its long side plus axes and bar.
    fn size(&self) -> (u32, u32) {
        if let Content::Profiles { .. } = self.content {
            return (1200, 800);
        }
        let (w, h) = self.bounds.area_pixels(480);
        let panel_w = match self.content {
            Content::Alfven { .. } => w.max(480),
            _ => w,
        } + BAR_WIDTH
            + 80;
        (2 * panel_w, h + 36 + 90)
    }
}

impl save::Chart for Figure {
    fn draw_on<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        let body = figure::titled(root, &self.title)?;
        let (w, _) = body.dim_in_pixel();
        let (left, right) = body.split_horizontally(w / 2);
        match &self.content {
            Content::Profiles { panels, x_range } => {
                let cells = body.split_evenly((2, 2));
                for (cell, (label, points)) in cells.iter().zip(panels) {
                    figure::profile_panel(cell, points, &[], label, ("x", label), *x_range)?;
                }
            }
            Content::Particles { pos, side, panels } => {
                for (area, (v, caption)) in [&left, &right].into_iter().zip(panels) {
                    let bar = style::bar_label(caption);
                    figure::scatter_panel(area, self.bounds, pos, side, v, (caption, &bar))?;
                }
            }
            Content::Maps {
                spec,
                panels: [(first, c1), (second, c2)],
                overlay,
            } => {
                let axes = self.bounds.axes;
                let (b1, b2) = (style::bar_label(c1), style::bar_label(c2));
                figure::map_panel(&left, spec, axes, first, (c1, &b1), overlay)?;
                let lines_only = Overlay {
                    lines: overlay.lines.clone(),
                    ..Overlay::default()
                };
                figure::map_panel(&right, spec, axes, second, (c2, &b2), &lines_only)?;
            }
            Content::Alfven {
                points,
                exact,
                spec,
                bz,
            } => {
                let (l, _) = left.split_horizontally(w / 2 - 10);
                figure::profile_panel(
                    &l,
                    points,
                    exact,
                    "B_z along ξ",
                    ("ξ = x cos θ + y sin θ (mod 1)", "B_z"),
                    (0.0, 1.0),
                )?;
                let axes = self.bounds.axes;
                let bar = style::bar_label("B_z");
                figure::map_panel(&right, spec, axes, bz, ("B_z", &bar), &Overlay::default())?;
            }
        }
        figure::present(root)
    }
}

/// About 16 velocity arrows along the longer side; the longest spans 90% of
/// their spacing. Also their key: that longest length and its speed.
type Arrows = (Vec<((f64, f64), (f64, f64))>, Option<(f64, f64)>);

fn arrows(spec: &GridSpec, vx: &[f64], vy: &[f64]) -> Arrows {
    let step = (spec.nx.max(spec.ny) / 16).max(1);
    let dx = (spec.xmax - spec.xmin) / spec.nx as f64;
    let dy = (spec.ymax - spec.ymin) / spec.ny as f64;
    let mut picks = Vec::new();
    for j in (step / 2..spec.ny).step_by(step) {
        for i in (step / 2..spec.nx).step_by(step) {
            let k = j * spec.nx + i;
            if vx[k].is_finite() && vy[k].is_finite() {
                picks.push((
                    spec.xmin + (i as f64 + 0.5) * dx,
                    spec.ymin + (j as f64 + 0.5) * dy,
                    vx[k],
                    vy[k],
                ));
            }
        }
    }
    let vmax = picks.iter().map(|p| p.2.hypot(p.3)).fold(0.0, f64::max);
    if vmax <= 0.0 {
        return (Vec::new(), None);
    }
    let scale = 0.9 * step as f64 * dx.min(dy) / vmax;
    let drawn = picks
        .into_iter()
        .map(|(x, y, u, v)| ((x, y), (x + scale * u, y + scale * v)))
        .collect();
    (drawn, Some((scale * vmax, vmax)))
}

fn alfven_content(rec: &Recording, snap: &Snapshot, spec: GridSpec) -> Result<Content, Failure> {
    let theta = rec
        .param("Problem", "AngleDeg")
        .unwrap_or(30.0)
        .to_radians();
    let amp = rec.param("Problem", "Amplitude").unwrap_or(0.1);
    let b0 = rec.param("Problem", "InitialFieldStrength").unwrap_or(1.0);
    let rho0 = rec.param("Problem", "Density").unwrap_or(1.0);
    let speed = b0 / rho0.sqrt();
    let (Some(Column::Vec3(pos)), Some(Column::Vec3(b))) = (snap.column("pos"), snap.column("B"))
    else {
        return Err(Failure::input("the snapshot has no positions or field"));
    };
    let stride = (pos.len() / 20_000).max(1);
    let points: Vec<(f64, f64)> = pos
        .iter()
        .zip(b)
        .step_by(stride)
        .map(|(x, b)| ((x.x * theta.cos() + x.y * theta.sin()).rem_euclid(1.0), b.z))
        .collect();
    let k = 2.0 * std::f64::consts::PI;
    let exact: Vec<(f64, f64)> = (0..=400)
        .map(|i| {
            let xi = i as f64 / 400.0;
            (xi, amp * (k * (xi - speed * snap.time)).cos())
        })
        .collect();
    let g = grid_fields(snap, &rec.domain(), rec.kernel(), spec, &["Bz".to_string()])?;
    Ok(Content::Alfven {
        points,
        exact,
        spec,
        bz: g.values[0].clone(),
    })
}

/// For tests: a PNG's width and height, from its header.
pub fn png_size(path: &Path) -> Option<(u32, u32)> {
    let b = std::fs::read(path).ok()?;
    if b.len() < 24 || &b[1..4] != b"PNG" {
        return None;
    }
    Some((
        u32::from_be_bytes(b[16..20].try_into().ok()?),
        u32::from_be_bytes(b[20..24].try_into().ok()?),
    ))
}
