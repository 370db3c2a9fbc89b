//! `engine scan --problem mhd_kh --b0 0,0.1,...`: runs a list of field strengths
//! B0 (`Problem.InitialFieldStrength`), fits each run's growth rate, and writes a
//! table (B0, Γ fitted, Γ of the Athena++ history of the same B0 where one
//! exists, Γ linear theory) and one PNG of E_kin_y(t) for all B0, overlaid with
//! the Athena++ histories (dashed). `--reuse` analyses runs already made.

use super::growth::{Window, analyse, fit_growth};
use crate::Failure;
use crate::cli::{RunArgs, with_threads};
use crate::commands::run::{find_problem, resolve_params};
use crate::plot::save::{Chart, Format, save};
use crate::plot::style;
use crate::progress::Bar;
use clap::Args;
use plotters::coord::Shift;
use plotters::prelude::*;
use spmhd_engine::params::ParamValue;
use spmhd_engine::run::Output;
use std::path::{Path, PathBuf};

#[derive(Args, Debug)]
pub struct ScanArgs {
    /// mhd_kh or mhd_rt (any problem with Problem.InitialFieldStrength).
    #[arg(long)]
    pub problem: String,
    /// Field strengths, comma separated.
    #[arg(long, value_delimiter = ',', required = true)]
    pub b0: Vec<f64>,
    #[arg(long, value_name = "FILE")]
    pub param: Option<PathBuf>,
    #[arg(long = "set", value_name = "Section.Key=VALUE")]
    pub set: Vec<String>,
    /// Fit window T0:T1.
    #[arg(long, default_value = "0.1:0.5")]
    pub window: Window,
    /// Times at which to compare E_kin_y with the Athena++ history (ratio columns), comma separated.
    #[arg(long, value_delimiter = ',', value_name = "T")]
    pub at: Vec<f64>,
    /// Folder of Athena++ reference histories (kh/kh_B0.1.hst, rt/rt_B0.05.hst, ...).
    #[arg(long, default_value = "docs/reference/athena")]
    pub reference: PathBuf,
    /// Where the runs, the table and the plot go [default: runs/scan_PROBLEM].
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Analyse runs whose summary.json already exists instead of running them again.
    #[arg(long)]
    pub reuse: bool,
    /// Run again where a folder already holds a recording.
    #[arg(long)]
    pub overwrite: bool,
    /// The figure's format.
    #[arg(long, value_enum, default_value_t = Format::Png)]
    pub format: Format,
    #[arg(long, value_name = "N")]
    pub threads: Option<usize>,
    #[arg(long)]
    pub quiet: bool,
}

/// "0.0", "0.05", "0.1": how the reference files name B0.
pub fn b0_label(b0: f64) -> String {
    let s = format!("{b0}");
    if s.contains('.') { s } else { format!("{s}.0") }
}

/// (t, 2-KE) of an Athena++ history file (columns: time, dt, mass, 3 momenta, 1-KE, 2-KE, ...).
pub fn athena_history(path: &Path) -> Option<(Vec<f64>, Vec<f64>)> {
    let text = std::fs::read_to_string(path).ok()?;
    let (mut t, mut e) = (Vec::new(), Vec::new());
    for l in text.lines().filter(|l| !l.starts_with('#')) {
        let v: Vec<f64> = l
            .split_whitespace()
            .filter_map(|x| x.parse().ok())
            .collect();
        if v.len() >= 8 {
            t.push(v[0]);
            e.push(v[7]);
        }
    }
    (!t.is_empty()).then_some((t, e))
}

/// e(t) at `at` by linear interpolation; None outside the series.
fn value_at(t: &[f64], e: &[f64], at: f64) -> Option<f64> {
    let k = t.partition_point(|&x| x < at);
    if k == t.len() || (k == 0 && t[0] > at) {
        return None;
    }
    if k == 0 || t[k] == at {
        return Some(e[k]);
    }
    let w = (at - t[k - 1]) / (t[k] - t[k - 1]);
    Some(e[k - 1] + w * (e[k] - e[k - 1]))
}

/// Ours over Athena++'s E_kin_y at each time of `at`.
fn ratios_at(
    run: &(Vec<f64>, Vec<f64>),
    reference: &Option<(Vec<f64>, Vec<f64>)>,
    at: &[f64],
) -> Vec<Option<f64>> {
    at.iter()
        .map(|&tt| {
            let (rt, re) = reference.as_ref()?;
            Some(value_at(&run.0, &run.1, tt)? / value_at(rt, re, tt)?)
        })
        .collect()
}

struct Row {
    b0: f64,
    fitted: Option<f64>,
    athena: Option<f64>,
    theory: Option<f64>,
    theory_compressible: Option<f64>,
    growth_max: f64,
    run: (Vec<f64>, Vec<f64>),
    reference: Option<(Vec<f64>, Vec<f64>)>,
}

pub fn run(a: &ScanArgs) -> Result<(), Failure> {
    let problem = find_problem(&a.problem)?;
    let base = resolve_params(
        problem,
        &RunArgs {
            param: a.param.clone(),
            set: a.set.clone(),
            ..Default::default()
        },
    )?;
    let out = a
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from(format!("runs/scan_{}", a.problem)));
    let short = a.problem.trim_start_matches("mhd_");
    let mut rows = Vec::new();
    for &b0 in &a.b0 {
        let dir = out.join(format!("B0_{}", b0_label(b0)));
        let params = base
            .clone()
            .with("Problem", "InitialFieldStrength", ParamValue::Float(b0))?
            .with("IO", "OutDir", ParamValue::Str(dir.display().to_string()))?;
        if !(a.reuse && dir.join("summary.json").exists()) {
            let (quiet, overwrite) = (a.quiet, a.overwrite);
            with_threads(a.threads, move || {
                crate::app::catalogue()
                    .simulation(problem, params)
                    .run(Output::Files { overwrite }, &mut Bar::new(quiet))
            })??;
        }
        let g = analyse(&dir, a.window)?;
        let reference = athena_history(
            &a.reference
                .join(short)
                .join(format!("{short}_B{}.hst", b0_label(b0))),
        );
        let athena = reference
            .as_ref()
            .and_then(|(t, e)| fit_growth(t, e, a.window))
            .map(|f| f.0);
        let e0 = g.e_kin_y.first().copied().unwrap_or(f64::NAN);
        let growth_max = g.e_kin_y.iter().cloned().fold(0.0, f64::max) / e0;
        rows.push(Row {
            b0,
            fitted: g.fitted,
            athena,
            theory: g.theory,
            theory_compressible: g.theory_compressible,
            growth_max,
            run: (g.t, g.e_kin_y),
            reference,
        });
    }
    let fmt = |v: Option<f64>| v.map(|v| format!("{v:.3}")).unwrap_or_else(|| "-".into());
    println!(
        "# {} B0 scan, Γ fitted to E_kin_y ∝ exp(2Γt) over t = {}..{}",
        a.problem, a.window.0, a.window.1
    );
    let at_head: String =
        a.at.iter()
            .map(|t| format!(" {:>12}", format!("E_ky/ath@{t}")))
            .collect();
    println!(
        "{:>6} {:>10} {:>10} {:>10} {:>10} {:>12} {:>16}{at_head}",
        "B0", "Γ_fit", "Γ_athena", "Γ_theory", "Γ_comp", "fit/athena", "max E_ky/E_ky0"
    );
    let at_csv: String =
        a.at.iter()
            .map(|t| format!(",ekiny_over_athena_at_{t}"))
            .collect();
    let mut csv = format!(
        "B0,gamma_fit,gamma_athena,gamma_theory,gamma_theory_compressible,fit_over_athena,max_ekiny_over_initial{at_csv}\n"
    );
    for r in &rows {
        let ratio = match (r.fitted, r.athena) {
            (Some(f), Some(at)) => Some(f / at),
            _ => None,
        };
        let at = ratios_at(&r.run, &r.reference, &a.at);
        let at_cols: String = at.iter().map(|v| format!(" {:>12}", fmt(*v))).collect();
        println!(
            "{:>6} {:>10} {:>10} {:>10} {:>10} {:>12} {:>16.3}{at_cols}",
            r.b0,
            fmt(r.fitted),
            fmt(r.athena),
            fmt(r.theory),
            fmt(r.theory_compressible),
            fmt(ratio),
            r.growth_max
        );
        let c = |v: Option<f64>| v.map(|v| format!("{v:.6}")).unwrap_or_default();
        let at_csv: String = at.iter().map(|v| format!(",{}", c(*v))).collect();
        csv.push_str(&format!(
            "{},{},{},{},{},{},{:.6}{at_csv}\n",
            r.b0,
            c(r.fitted),
            c(r.athena),
            c(r.theory),
            c(r.theory_compressible),
            c(ratio),
            r.growth_max
        ));
    }
    std::fs::create_dir_all(&out)
        .map_err(|e| Failure::run(format!("cannot create {}: {e}", out.display())))?;
    let table = out.join("growth.csv");
    std::fs::write(&table, csv)
        .map_err(|e| Failure::run(format!("cannot write {}: {e}", table.display())))?;
    let figure = out.join(format!("{}_ekiny.{}", a.problem, a.format.extension()));
    let chart = Overlay {
        problem: &a.problem,
        rows: &rows,
    };
    save(&chart, &figure, (1000 + style::LEGEND_WIDTH, 650)).map_err(Failure::run)?;
    if rows.iter().all(|r| r.reference.is_none()) {
        eprintln!(
            "note: no Athena++ history found under {}",
            a.reference.display()
        );
    }
    println!("# table: {}   plot: {}", table.display(), figure.display());
    Ok(())
}

/// E_kin,y(t) of every B0 on a log axis, with the Athena++ histories dashed.
struct Overlay<'a> {
    problem: &'a str,
    rows: &'a [Row],
}

impl Chart for Overlay<'_> {
    fn draw_on<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        let (problem, rows) = (self.problem, self.rows);
        let err = |e: &dyn std::fmt::Debug| format!("drawing failed: {e:?}");
        let t_max = rows
            .iter()
            .flat_map(|r| r.run.0.last().copied())
            .fold(0.0, f64::max);
        let positive = |v: &&f64| **v > 0.0;
        let all = rows.iter().flat_map(|r| {
            r.run
                .1
                .iter()
                .chain(r.reference.iter().flat_map(|x| x.1.iter()))
        });
        let (lo, hi) = all
            .filter(positive)
            .fold((f64::INFINITY, 0.0f64), |(l, h), &v| (l.min(v), h.max(v)));
        root.fill(&WHITE).map_err(|e| err(&e))?;
        let (main, side) = root.split_horizontally(1000);
        let mut chart = ChartBuilder::on(&main)
            .caption(
                if rows.iter().any(|r| r.reference.is_some()) {
                    format!("{problem}: E_kin,y(t) — solid: this engine, dashed: Athena++")
                } else {
                    format!("{problem}: E_kin,y(t) of this engine")
                },
                (style::FONT, 20),
            )
            .margin(14)
            .x_label_area_size(44)
            .y_label_area_size(80)
            .build_cartesian_2d(
                0.0..t_max.max(1e-9),
                (lo * 0.8..hi * 1.25)
                    .log_scale()
                    .with_key_points(style::log_ticks(lo * 0.8, hi * 1.25)),
            )
            .map_err(|e| err(&e))?;
        chart
            .configure_mesh()
            .x_desc("t")
            .y_desc("E_kin,y = Σ ½ m v_y²")
            .x_label_formatter(&|v| style::linear_tick_label(*v, t_max))
            .y_label_formatter(&|v| style::log_tick_label(*v))
            .label_style((style::FONT, 14))
            .axis_desc_style((style::FONT, 16))
            .light_line_style(RGBColor(235, 235, 235))
            .draw()
            .map_err(|e| err(&e))?;
        for (k, r) in rows.iter().enumerate() {
            let c = Palette99::pick(k).to_rgba();
            let pts = r
                .run
                .0
                .iter()
                .zip(&r.run.1)
                .filter(|p| *p.1 > 0.0)
                .map(|(t, e)| (*t, *e));
            chart
                .draw_series(LineSeries::new(pts, c.stroke_width(2)))
                .map_err(|e| err(&e))?;
            if let Some((t, e)) = &r.reference {
                let pts: Vec<(f64, f64)> = t
                    .iter()
                    .zip(e)
                    .filter(|p| *p.0 <= t_max && *p.1 > 0.0)
                    .map(|(t, e)| (*t, *e))
                    .collect();
                chart
                    .draw_series(DashedLineSeries::new(pts, 6, 4, c.stroke_width(1)))
                    .map_err(|e| err(&e))?;
            }
        }
        let mut entries: Vec<style::Entry> = rows
            .iter()
            .enumerate()
            .map(|(k, r)| style::Entry {
                label: format!("B0 = {}", r.b0),
                colour: Palette99::pick(k).to_rgba(),
                dashed: false,
            })
            .collect();
        if rows.iter().any(|r| r.reference.is_some()) {
            entries.push(style::Entry {
                label: "Athena++ (same colours)".into(),
                colour: BLACK.to_rgba(),
                dashed: true,
            });
        }
        style::legend_strip(&side, &entries).map_err(|e| err(&e))?;
        root.present().map_err(|e| err(&e))
    }
}

#[cfg(test)]
mod tests {
    use super::value_at;

    #[test]
    fn interpolates_inside_and_refuses_outside() {
        let (t, e) = ([0.0, 1.0, 2.0], [1.0, 3.0, 7.0]);
        assert_eq!(value_at(&t, &e, 0.5), Some(2.0));
        assert_eq!(value_at(&t, &e, 2.0), Some(7.0));
        assert_eq!(value_at(&t, &e, 0.0), Some(1.0));
        assert_eq!(value_at(&t, &e, 2.5), None);
        assert_eq!(value_at(&t, &e, -0.5), None);
    }
}
