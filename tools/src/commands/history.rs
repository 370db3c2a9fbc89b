//! `engine history RUN_DIR --y COL[,COL…] [--x COL] [--log COL,…]`: columns of
//! a run's `Energy.dat` against one of them (default `t`), one panel per
//! column on a shared x axis, as a PNG: e.g. the collapse's central density
//! against t/t_ff and its outflow mass and speed against time.

use crate::Failure;
use crate::commands::growth::EnergyTable;
use crate::plot::style;
use clap::Args;
use plotters::coord::ranged1d::ValueFormatter;
use plotters::prelude::*;
use std::path::{Path, PathBuf};

#[derive(Args, Debug)]
pub struct HistoryArgs {
    /// The run's output folder (or its Energy.dat).
    pub run: PathBuf,
    /// Columns to plot, by their Energy.dat header names, one panel each.
    #[arg(long, value_delimiter = ',', required = true)]
    pub y: Vec<String>,
    /// The column along x.
    #[arg(long, default_value = "t")]
    pub x: String,
    /// Columns (of --y) drawn on a logarithmic axis; only their positive values are drawn.
    #[arg(long, value_delimiter = ',')]
    pub log: Vec<String>,
    /// The PNG to write [default: RUN_DIR/history.png].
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

pub fn run(a: &HistoryArgs) -> Result<(), Failure> {
    let file = if a.run.is_dir() {
        a.run.join("Energy.dat")
    } else {
        a.run.clone()
    };
    let table = EnergyTable::read(&file)?;
    let (xs, cols) = select(&table, &a.x, &a.y, &a.log)
        .map_err(|m| Failure::input(format!("{}: {m}", file.display())))?;
    let out = a
        .out
        .clone()
        .unwrap_or_else(|| file.parent().unwrap_or(Path::new(".")).join("history.png"));
    draw(&out, &a.x, &a.y, &a.log, &xs, &cols).map_err(Failure::run)?;
    println!(
        "{}: {} rows, {} panels",
        out.display(),
        xs.len(),
        cols.len()
    );
    Ok(())
}

fn draw(
    path: &Path,
    x_name: &str,
    names: &[String],
    log: &[String],
    xs: &[f64],
    cols: &[Vec<f64>],
) -> Result<(), String> {
    style::init_fonts();
    let err = |e: &dyn std::fmt::Debug| format!("drawing {} failed: {e:?}", path.display());
    let (x0, x1) = style::range(xs.iter().copied());
    let root = BitMapBackend::new(path, (900, 240 * cols.len() as u32 + 40)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| err(&e))?;
    for ((panel, name), ys) in root
        .split_evenly((cols.len(), 1))
        .iter()
        .zip(names)
        .zip(cols)
    {
        let pts: Vec<(f64, f64)> = xs.iter().copied().zip(ys.iter().copied()).collect();
        let logged = log.contains(name);
        let shown = || {
            pts.iter()
                .filter(move |p| p.1.is_finite() && (!logged || p.1 > 0.0))
                .copied()
        };
        let mut chart = ChartBuilder::on(panel);
        chart.margin(10).x_label_area_size(36).y_label_area_size(80);
        let line = Palette99::pick(0).to_rgba().stroke_width(2);
        if logged {
            let (lo, hi) = style::range(shown().map(|p| p.1));
            let lo = if lo > 0.0 { lo } else { hi.max(1e-300) * 1e-3 };
            let mut c = chart
                .build_cartesian_2d(x0..x1, (lo * 0.8..hi.max(lo) * 1.25).log_scale())
                .map_err(|e| err(&e))?;
            mesh(&mut c, x_name, name, true).map_err(|e| err(&e))?;
            c.draw_series(LineSeries::new(shown(), line))
                .map_err(|e| err(&e))?;
        } else {
            let (lo, hi) = style::range(shown().map(|p| p.1));
            let pad = 0.05 * (hi - lo);
            let mut c = chart
                .build_cartesian_2d(x0..x1, lo - pad..hi + pad)
                .map_err(|e| err(&e))?;
            mesh(&mut c, x_name, name, false).map_err(|e| err(&e))?;
            c.draw_series(LineSeries::new(shown(), line))
                .map_err(|e| err(&e))?;
        }
    }
    root.present().map_err(|e| err(&e))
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
    let sci = |v: &f64| format!("{v:.2e}");
    let plain = |v: &f64| format!("{v:.4}");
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
