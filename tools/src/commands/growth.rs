//! `engine growth RUN_DIR [--window 0.1:0.5]`: the exponential growth rate Γ of
//! an instability, fitted to E_kin_y ∝ e^{2Γt} over a time window (least squares
//! on ln E_kin_y), beside the problem's linear-theory rate for the run's parameters.

use crate::Failure;
use crate::commands::run::find_problem;
use crate::recording::Recording;
use clap::Args;
use spmhd_engine::params::Params;
use spmhd_problems::Problem;
use std::path::{Path, PathBuf};

#[derive(Args, Debug)]
pub struct GrowthArgs {
    /// The run's output folder (with Energy.dat and the recording, or
    /// summary.json and effective_param.toml in its place).
    pub run_dir: PathBuf,
    /// Fit window T0:T1.
    #[arg(long, default_value = "0.1:0.5")]
    pub window: Window,
}

/// `T0:T1`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Window(pub f64, pub f64);

impl std::str::FromStr for Window {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        let bad = || format!("'{s}' is not a window: use T0:T1 with T0 < T1, e.g. 0.1:0.5");
        let (a, b) = s.split_once(':').ok_or_else(bad)?;
        let (a, b): (f64, f64) = (a.parse().map_err(|_| bad())?, b.parse().map_err(|_| bad())?);
        if a.is_nan() || b.is_nan() || a >= b || a < 0.0 {
            return Err(bad());
        }
        Ok(Window(a, b))
    }
}

/// Columns of an `Energy.dat`, by their header names.
pub struct EnergyTable {
    pub names: Vec<String>,
    pub rows: Vec<Vec<f64>>,
}

impl EnergyTable {
    pub fn read(path: &Path) -> Result<EnergyTable, Failure> {
        let text = spmhd_engine::input_file::require_regular_file(path)
            .and_then(|()| std::fs::read_to_string(path))
            .map_err(|e| Failure::input(format!("cannot read {}: {e}", path.display())))?;
        let header = text
            .lines()
            .find(|l| l.starts_with("# [1]"))
            .ok_or_else(|| Failure::input(format!("{}: no column header", path.display())))?;
        let names = header[2..]
            .split_whitespace()
            .map(|c| c.split(']').nth(1).unwrap_or(c).to_string())
            .collect();
        let rows = text
            .lines()
            .filter(|l| !l.starts_with('#') && !l.trim().is_empty())
            .map(|l| {
                l.split_whitespace()
                    .filter_map(|v| v.parse().ok())
                    .collect()
            })
            .collect();
        Ok(EnergyTable { names, rows })
    }

    pub fn column(&self, name: &str) -> Option<Vec<f64>> {
        let k = self.names.iter().position(|n| n == name)?;
        Some(self.rows.iter().filter_map(|r| r.get(k).copied()).collect())
    }
}

/// Γ from a least-squares line through (t, ln E) for t in the window: E ∝ e^{2Γt}.
pub fn fit_growth(t: &[f64], e: &[f64], w: Window) -> Option<(f64, usize)> {
    let pts: Vec<(f64, f64)> = t
        .iter()
        .zip(e)
        .filter(|(t, e)| **t >= w.0 && **t <= w.1 && **e > 0.0)
        .map(|(t, e)| (*t, e.ln()))
        .collect();
    let n = pts.len();
    if n < 3 {
        return None;
    }
    let (mt, my) = (
        pts.iter().map(|p| p.0).sum::<f64>() / n as f64,
        pts.iter().map(|p| p.1).sum::<f64>() / n as f64,
    );
    let sxy: f64 = pts.iter().map(|p| (p.0 - mt) * (p.1 - my)).sum();
    let sxx: f64 = pts.iter().map(|p| (p.0 - mt) * (p.0 - mt)).sum();
    Some((0.5 * sxy / sxx, n))
}

/// Fitted and linear-theory rates of a finished (or running) run.
pub struct Growth {
    pub fitted: Option<f64>,
    pub points: usize,
    pub theory: Option<f64>,
    /// The same with compressibility kept, where the problem has it.
    pub theory_compressible: Option<f64>,
    pub b0: Option<f64>,
    pub t: Vec<f64>,
    pub e_kin_y: Vec<f64>,
}

pub fn analyse(run_dir: &Path, w: Window) -> Result<Growth, Failure> {
    let table = EnergyTable::read(&run_dir.join("Energy.dat"))?;
    let (Some(t), Some(e)) = (table.column("t"), table.column("E_kin_y")) else {
        return Err(Failure::input(format!(
            "{}: Energy.dat lacks t or E_kin_y",
            run_dir.display()
        )));
    };
    let (problem, params) = run_params(run_dir)?;
    let fit = fit_growth(&t, &e, w);
    Ok(Growth {
        fitted: fit.map(|f| f.0),
        points: fit.map(|f| f.1).unwrap_or(0),
        theory: problem.linear_growth_rate(&params),
        theory_compressible: problem.compressible_growth_rate(&params),
        b0: params.to_json()["Problem"]["InitialFieldStrength"].as_f64(),
        t,
        e_kin_y: e,
    })
}

/// The problem and effective parameters of a run folder: from its recording,
/// or, in a folder kept without one (an archived run: `Energy.dat`,
/// `summary.json`, `effective_param.toml`), from the summary's problem and those parameters.
fn run_params(run_dir: &Path) -> Result<(&'static dyn Problem, Params), Failure> {
    let (name, text, source) = match find_recording(run_dir) {
        Ok(recording) => {
            let rec = Recording::open(&recording)?;
            let text = rec.info["param_toml"]
                .as_str()
                .unwrap_or_default()
                .to_string();
            (rec.problem().to_string(), text, recording)
        }
        Err(no_recording) => {
            let (summary, toml) = (
                run_dir.join("summary.json"),
                run_dir.join("effective_param.toml"),
            );
            if !(summary.exists() && toml.exists()) {
                return Err(Failure::input(format!(
                    "{}, nor the summary.json and effective_param.toml \
                     of an archived run",
                    no_recording.message
                )));
            }
            let read = |p: &Path| {
                std::fs::read_to_string(p)
                    .map_err(|e| Failure::input(format!("cannot read {}: {e}", p.display())))
            };
            let json: serde_json::Value = serde_json::from_str(&read(&summary)?)
                .map_err(|e| Failure::input(format!("{}: {e}", summary.display())))?;
            let Some(name) = json["problem"].as_str() else {
                return Err(Failure::input(format!(
                    "{}: no \"problem\" entry",
                    summary.display()
                )));
            };
            (name.to_string(), read(&toml)?, toml)
        }
    };
    let problem = find_problem(&name)?;
    let schema = crate::app::catalogue().schema_for(problem);
    let mut params = schema.defaults();
    schema.apply_toml(&mut params, &text, &source.display().to_string())?;
    Ok((problem, params))
}

pub fn find_recording(dir: &Path) -> Result<PathBuf, Failure> {
    let mut found: Vec<PathBuf> = std::fs::read_dir(dir)
        .map_err(|e| Failure::input(format!("cannot read run folder '{}': {e}", dir.display())))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "mcap"))
        .collect();
    found.sort();
    found
        .into_iter()
        .next()
        .ok_or_else(|| Failure::input(format!("'{}' holds no .mcap recording", dir.display())))
}

pub fn run(a: &GrowthArgs) -> Result<(), Failure> {
    let g = analyse(&a.run_dir, a.window)?;
    let fmt = |v: Option<f64>| v.map(|v| format!("{v:.4}")).unwrap_or_else(|| "-".into());
    println!("run: {}   B0 = {}", a.run_dir.display(), fmt(g.b0));
    println!(
        "fitted Γ = {} over t = {}..{} ({} points, E_kin_y ∝ exp(2Γt))",
        fmt(g.fitted),
        a.window.0,
        a.window.1,
        g.points
    );
    println!("linear theory Γ = {}", fmt(g.theory));
    match (g.fitted, g.theory) {
        (Some(f), Some(th)) if th > 0.0 => println!("ratio fitted/theory = {:.3}", f / th),
        (None, Some(th)) if th > 0.0 => println!(
            "ratio fitted/theory: - (no fit: too few samples in t = {}..{})",
            a.window.0, a.window.1
        ),
        (_, Some(_)) => println!("ratio fitted/theory: - (theory says stable)"),
        _ => println!("ratio: - (no linear theory for this problem)"),
    }
    if let Some(c) = g.theory_compressible {
        let ratio = g
            .fitted
            .filter(|_| c > 0.0)
            .map(|f| format!(", ratio fitted/compressible = {:.3}", f / c));
        println!(
            "compressible linear theory Γ = {c:.4}{}",
            ratio.unwrap_or_default()
        );
    }
    if g.fitted.is_none() {
        return Err(Failure::input(format!(
            "fewer than 3 positive E_kin_y samples in t = {}..{}: has the run reached the window?",
            a.window.0, a.window.1
        )));
    }
    Ok(())
}
