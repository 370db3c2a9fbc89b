//! `engine history RUN_DIR… --y COL[,COL…] [--x COL] [--from X] [--log COL,…]`:
//! columns of runs' `Energy.dat` against one of them (default `t`), one panel
//! per column on a shared x axis, one colour per run, as a PNG (SVG or PDF by
//! the name given): e.g. the
//! collapse's central density against t/t_ff and its outflow mass and speed
//! against time, for two field strengths.

use crate::Failure;
use crate::commands::growth::EnergyTable;
use crate::plot::save::{Chart, save};
use crate::plot::style;
use clap::Args;
use plotters::coord::Shift;
use plotters::coord::ranged1d::ValueFormatter;
use plotters::prelude::*;
use std::path::{Path, PathBuf};

#[derive(Args, Debug)]
pub struct HistoryArgs {
    /// The runs' output folders (or their Energy.dat files), one colour each.
    #[arg(required = true, num_args = 1..)]
    pub runs: Vec<PathBuf>,
    /// Columns to plot, by their Energy.dat header names, one panel each.
    #[arg(long, value_delimiter = ',', required = true)]
    pub y: Vec<String>,
    /// The column along x.
    #[arg(long, default_value = "t")]
    pub x: String,
    /// Only the rows with x at least this.
    #[arg(long)]
    pub from: Option<f64>,
    /// Columns (of --y) drawn on a logarithmic axis; only their positive values are drawn.
    #[arg(long, value_delimiter = ',')]
    pub log: Vec<String>,
    /// The figure to write: PNG, or SVG or PDF for a `.svg` or `.pdf` name [default:
    /// history.png in the first run's folder].
    #[arg(long)]
    pub out: Option<PathBuf>,
}

/// The x values and each y column, checked against the table's header.
fn select(
    table: &EnergyTable,
    x: &str,
    ys: &[String],
    log: &[String],
) -> Result<(Vec<f64>, Vec<Vec<f64>>), String> {
    let column = |name: &str| {
        table.column(name).ok_or_else(|| {
            format!(
                "Energy.dat has no column '{name}'; it has: {}",
                table.names.join(", ")
            )
        })
    };
    if let Some(l) = log.iter().find(|l| !ys.contains(l)) {
        return Err(format!(
            "--log {l}: not one of the --y columns ({})",
            ys.join(", ")
        ));
    }
    let xs = column(x)?;
    let cols = ys
        .iter()
        .map(|y| column(y))
        .collect::<Result<Vec<_>, _>>()?;
    if xs.is_empty() {
        return Err("Energy.dat has no rows yet".into());
    }
    Ok((xs, cols))
}

/// The rows whose x is at least `from`.
fn rows_from(xs: &[f64], cols: &[Vec<f64>], from: f64) -> (Vec<f64>, Vec<Vec<f64>>) {
    let keep: Vec<bool> = xs.iter().map(|&x| x >= from).collect();
    let kept =
        |v: &[f64]| -> Vec<f64> { v.iter().zip(&keep).filter(|p| *p.1).map(|p| *p.0).collect() };
    (kept(xs), cols.iter().map(|c| kept(c)).collect())
}

/// One run's curves: its label, x and the --y columns.
struct Curves {
    label: String,
    xs: Vec<f64>,
    cols: Vec<Vec<f64>>,
}

pub fn run(a: &HistoryArgs) -> Result<(), Failure> {
    let files: Vec<PathBuf> = a
        .runs
        .iter()
        .map(|run| {
            if run.is_dir() {
                run.join("Energy.dat")
            } else {
                run.clone()
            }
        })
        .collect();
    let mut runs = Vec::new();
    for (run, file) in a.runs.iter().zip(&files) {
        let table = EnergyTable::read(file)?;
        let (mut xs, mut cols) = select(&table, &a.x, &a.y, &a.log)
            .map_err(|m| Failure::input(format!("{}: {m}", file.display())))?;
        if let Some(from) = a.from {
            (xs, cols) = rows_from(&xs, &cols, from);
            if xs.is_empty() {
                return Err(Failure::input(format!(
                    "{}: no row has {} >= {from}",
                    file.display(),
                    a.x
                )));
            }
        }
        let label = run
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_else(|| run.display().to_string());
        runs.push(Curves { label, xs, cols });
    }
    let out = a.out.clone().unwrap_or_else(|| {
        files[0]
            .parent()
            .unwrap_or(Path::new("."))
            .join("history.png")
    });
    draw(&out, &a.x, &a.y, &a.log, &runs).map_err(Failure::run)?;
    let rows: usize = runs.iter().map(|r| r.xs.len()).sum();
    println!(
        "{}: {} runs, {rows} rows, {} panels",
        out.display(),
        runs.len(),
        a.y.len()
    );
    Ok(())
}

/// The panels of `draw_on`, as a figure to save.
struct History<'a> {
    x_name: &'a str,
    names: &'a [String],
    log: &'a [String],
    runs: &'a [Curves],
}

impl Chart for History<'_> {
    fn draw_on<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        draw_on(root, self.x_name, self.names, self.log, self.runs)
            .map_err(|e| format!("drawing failed: {e:?}"))
    }
}

fn draw(
    path: &Path,
    x_name: &str,
    names: &[String],
    log: &[String],
    runs: &[Curves],
) -> Result<(), String> {
    // Several runs: their legend in a strip to the right of the panels.
    let legend = if runs.len() > 1 {
        style::LEGEND_WIDTH
    } else {
        0
    };
    let size = (900 + legend, 240 * names.len() as u32 + 40);
    let chart = History {
        x_name,
        names,
        log,
        runs,
    };
    save(&chart, path, size)
}

/// One panel per column on `root`, stacked.
fn draw_on<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    x_name: &str,
    names: &[String],
    log: &[String],
    runs: &[Curves],
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let (x0, x1) = style::range(runs.iter().flat_map(|r| r.xs.iter().copied()));
    root.fill(&WHITE)?;
    let (panels, side) = root.split_horizontally(900);
    if runs.len() > 1 {
        let entries: Vec<style::Entry> = runs
            .iter()
            .enumerate()
            .map(|(i, r)| style::Entry {
                label: r.label.clone(),
                colour: Palette99::pick(i).to_rgba(),
                dashed: false,
            })
            .collect();
        style::legend_strip(&side, &entries)?;
    }
    for (k, (panel, name)) in panels
        .split_evenly((names.len(), 1))
        .iter()
        .zip(names)
        .enumerate()
    {
        let logged = log.contains(name);
        // The points of run r drawn in this panel.
        let shown = |r: &Curves| -> Vec<(f64, f64)> {
            r.xs.iter()
                .copied()
                .zip(r.cols[k].iter().copied())
                .filter(|p| p.1.is_finite() && (!logged || p.1 > 0.0))
                .collect()
        };
        let all: Vec<f64> = runs.iter().flat_map(&shown).map(|p| p.1).collect();
        let (lo, hi) = style::range(all.iter().copied());
        let mut chart = ChartBuilder::on(panel);
        chart.margin(10).x_label_area_size(36).y_label_area_size(80);
        if logged {
            let lo = if lo > 0.0 { lo } else { hi.max(1e-300) * 1e-3 };
            let (y0, y1) = (lo * 0.8, hi.max(lo) * 1.25);
            let y = (y0..y1)
                .log_scale()
                .with_key_points(style::log_ticks(y0, y1));
            let mut c = chart.build_cartesian_2d(x0..x1, y)?;
            panel_curves(&mut c, (x_name, name), true, runs, &shown)?;
        } else {
            let pad = 0.05 * (hi - lo);
            let mut c = chart.build_cartesian_2d(x0..x1, lo - pad..hi + pad)?;
            panel_curves(&mut c, (x_name, name), false, runs, &shown)?;
        }
    }
    root.present()
}

/// One panel's axes, one line per run and, for several runs, the legend.
fn panel_curves<'a, DB: DrawingBackend + 'a, Y>(
    chart: &mut ChartContext<'a, DB, Cartesian2d<plotters::coord::types::RangedCoordf64, Y>>,
    (x_name, y_name): (&str, &str),
    logged: bool,
    runs: &[Curves],
    shown: &dyn Fn(&Curves) -> Vec<(f64, f64)>,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>>
where
    Y: Ranged<ValueType = f64> + ValueFormatter<f64>,
{
    mesh(chart, x_name, y_name, logged)?;
    let line = |i: usize| Palette99::pick(i).to_rgba().stroke_width(2);
    for (i, r) in runs.iter().enumerate() {
        chart.draw_series(LineSeries::new(shown(r), line(i)))?;
    }
    Ok(())
}

fn mesh<'a, DB: DrawingBackend + 'a, Y>(
    chart: &mut ChartContext<'a, DB, Cartesian2d<plotters::coord::types::RangedCoordf64, Y>>,
    x_name: &str,
    y_name: &str,
    logged: bool,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>>
where
    Y: Ranged<ValueType = f64> + ValueFormatter<f64>,
{
    let y = chart.as_coord_spec().y_spec().range();
    let span = y.end - y.start;
    let sci = |v: &f64| style::log_tick_label(*v);
    let plain = |v: &f64| style::linear_tick_label(*v, span);
    chart
        .configure_mesh()
        .x_desc(x_name)
        .y_desc(y_name)
        .y_label_formatter(if logged { &sci } else { &plain })
        .label_style((style::FONT, 13))
        .axis_desc_style((style::FONT, 15))
        .light_line_style(RGBColor(235, 235, 235))
        .draw()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn table() -> EnergyTable {
        EnergyTable {
            names: vec!["t".into(), "rho_max".into(), "outflow_mass".into()],
            rows: vec![vec![0.0, 1.0, 0.0], vec![0.5, 10.0, 0.1]],
        }
    }

    #[test]
    fn picks_the_named_columns() {
        let (x, ys) = select(&table(), "t", &["rho_max".into()], &[]).unwrap();
        assert_eq!(x, vec![0.0, 0.5]);
        assert_eq!(ys, vec![vec![1.0, 10.0]]);
    }

    #[test]
    fn from_keeps_the_rows_from_there_on() {
        let (x, ys) = rows_from(&[0.0, 0.5, 1.0], &[vec![1.0, 2.0, 3.0]], 0.5);
        assert_eq!((x, ys), (vec![0.5, 1.0], vec![vec![2.0, 3.0]]));
    }

    #[test]
    fn an_unknown_column_is_named_with_the_ones_there_are() {
        let e = select(&table(), "t", &["rho".into()], &[]).unwrap_err();
        assert!(
            e.contains("'rho'") && e.contains("rho_max, outflow_mass"),
            "{e}"
        );
        let e = select(&table(), "t", &["rho_max".into()], &["outflow_mass".into()]).unwrap_err();
        assert!(e.contains("--log outflow_mass"), "{e}");
    }
}
