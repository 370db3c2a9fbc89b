//! `engine frontier`: speed against error on the problems where the scheme's
//! largest known errors are, each at several resolutions, so that a scheme
//! change (`--set Hydro.…`, applied to every run) is judged on both at once:
//!
//! * `alfven`: the travelling Alfvén wave's L1 error of B_z (`mhd_alfven`);
//! * `brio_wu`: the Brio–Wu tube (`mhd_shock_tube`) against Athena++ at 4096
//!   cells, the L1 of ρ, P, v_x and B_y over x − 1.5 ∈ [−0.5, 0.5] (the profile
//!   averaged over y on a grid of NParticles × 2 cells, as in
//!   `docs/validation/shock_tube.md`) and the light-side plateau's v_x;
//! * `kh`: the Kelvin–Helmholtz growth rate Γ (`mhd_kh` at its default B0, to
//!   t = the fit window's end) over Athena++'s fitted to its history of the
//!   same B0 in the same window.
//!
//! Prints one row per run and measure and writes them to `frontier.csv`.

use super::convergence::write_csv;
use super::growth::{Window, analyse, fit_growth};
use super::scan::{athena_history, b0_label};
use crate::Failure;
use crate::cli::{RunArgs, with_threads};
use crate::commands::run::{find_problem, resolve_params};
use crate::gridding::{GridSpec, grid_fields};
use crate::progress::Bar;
use crate::recording::{FrameChoice, Recording};
use clap::{Args, ValueEnum};
use spmhd_engine::params::{ParamValue, Params};
use spmhd_engine::run::Output;
use std::path::{Path, PathBuf};

#[derive(Args, Debug)]
pub struct FrontierArgs {
    /// The problems, comma separated.
    #[arg(
        long,
        value_enum,
        value_delimiter = ',',
        default_value = "alfven,brio_wu,kh"
    )]
    pub cases: Vec<Case>,
    /// Mode.NParticles of the Alfvén runs.
    #[arg(long, value_delimiter = ',', default_value = "16,32,64")]
    pub alfven_n: Vec<usize>,
    /// Mode.NParticles (particles along x) of the Brio–Wu runs.
    #[arg(long, value_delimiter = ',', default_value = "200,400,800")]
    pub brio_wu_n: Vec<usize>,
    /// Mode.NParticles of the Kelvin–Helmholtz runs.
    #[arg(long, value_delimiter = ',', default_value = "64,128")]
    pub kh_n: Vec<usize>,
    /// The KH fit window T0:T1 (the runs end at T1).
    #[arg(long, default_value = "0.1:0.5")]
    pub kh_window: Window,
    /// Parameter overrides applied to every run.
    #[arg(long = "set", value_name = "Section.Key=VALUE")]
    pub set: Vec<String>,
    /// Folder of the Athena++ references (brio_wu/solution.tsv, kh/kh_B0.1.hst, ...).
    #[arg(long, default_value = "docs/reference/athena")]
    pub reference: PathBuf,
    /// Where the runs and the table go.
    #[arg(long, value_name = "DIR", default_value = "runs/frontier")]
    pub out: PathBuf,
    /// Measure runs whose summary.json already exists instead of running them again.
    #[arg(long)]
    pub reuse: bool,
    /// Run again where a folder already holds a recording.
    #[arg(long)]
    pub overwrite: bool,
    #[arg(long, value_name = "N")]
    pub threads: Option<usize>,
    #[arg(long)]
    pub quiet: bool,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum Case {
    Alfven,
    #[value(name = "brio_wu")]
    BrioWu,
    Kh,
}

impl Case {
    fn problem(self) -> &'static str {
        match self {
            Case::Alfven => "mhd_alfven",
            Case::BrioWu => "mhd_shock_tube",
            Case::Kh => "mhd_kh",
        }
    }

    fn label(self) -> &'static str {
        match self {
            Case::Alfven => "alfven",
            Case::BrioWu => "brio_wu",
            Case::Kh => "kh",
        }
    }
}

/// One measure of one run.
struct Row {
    case: Case,
    n: usize,
    particles: u64,
    cpu_seconds: f64,
    measure: String,
    value: f64,
    reference: Option<f64>,
}

const HEADER: &str = "case,NParticles,particles,cpu_seconds,measure,value,reference";

impl Row {
    fn csv(&self) -> String {
        format!(
            "{},{},{},{:.3},{},{:.6e},{}",
            self.case.label(),
            self.n,
            self.particles,
            self.cpu_seconds,
            self.measure,
            self.value,
            self.reference
                .map(|r| format!("{r:.6e}"))
                .unwrap_or_default()
        )
    }

    fn print(&self) {
        let reference = self
            .reference
            .map(|r| format!("{r:.4e}"))
            .unwrap_or_else(|| "-".into());
        println!(
            "{:>8} {:>6} {:>9} {:>9.2} {:>14} {:>12.4e} {:>12}",
            self.case.label(),
            self.n,
            self.particles,
            self.cpu_seconds,
            self.measure,
            self.value,
            reference
        );
    }
}

pub fn run(a: &FrontierArgs) -> Result<(), Failure> {
    let brio_wu = if a.cases.contains(&Case::BrioWu) {
        Some(read_brio_wu(&a.reference.join("brio_wu/solution.tsv"))?)
    } else {
        None
    };
    println!(
        "{:>8} {:>6} {:>9} {:>9} {:>14} {:>12} {:>12}",
        "case", "N", "particles", "cpu_s", "measure", "value", "reference"
    );
    let mut rows = Vec::new();
    for &case in &a.cases {
        let ns = match case {
            Case::Alfven => &a.alfven_n,
            Case::BrioWu => &a.brio_wu_n,
            Case::Kh => &a.kh_n,
        };
        for &n in ns {
            let dir = a.out.join(case.label()).join(format!("N{n}"));
            let (summary, params) = run_case(a, case, n, &dir)?;
            let found = |key: &str| summary[key].as_f64().unwrap_or(f64::NAN);
            let row = |measure: &str, value: f64, reference: Option<f64>| Row {
                case,
                n,
                particles: summary["n_particles"].as_u64().unwrap_or(0),
                cpu_seconds: found("cpu_seconds"),
                measure: measure.into(),
                value,
                reference,
            };
            let mut new = Vec::new();
            match case {
                Case::Alfven => {
                    let key = find_problem(case.problem())?
                        .error_key()
                        .expect("mhd_alfven has an exact solution");
                    new.push(row(key, found(key), None));
                }
                Case::BrioWu => {
                    let reference = brio_wu.as_ref().expect("read when the case is asked for");
                    for (name, l1) in brio_wu_l1(&dir, n, reference)? {
                        new.push(row(&format!("L1_{name}"), l1, None));
                    }
                    new.push(row("plateau_vx", found("plateau_vx"), Some(PLATEAU_VX)));
                }
                Case::Kh => {
                    let g = analyse(&dir, a.kh_window)?;
                    let b0 = params.f64("Problem", "InitialFieldStrength");
                    let file = a.reference.join(format!("kh/kh_B{}.hst", b0_label(b0)));
                    let athena = athena_history(&file)
                        .and_then(|(t, e)| fit_growth(&t, &e, a.kh_window))
                        .map(|f| f.0);
                    if athena.is_none() {
                        println!(
                            "# no Athena++ growth rate for B0 = {b0} ({})",
                            file.display()
                        );
                    }
                    new.push(row("gamma", g.fitted.unwrap_or(f64::NAN), athena));
                }
            }
            for r in &new {
                r.print();
            }
            rows.extend(new);
        }
    }
    write_csv(
        &a.out.join("frontier.csv"),
        HEADER,
        rows.iter().map(Row::csv),
    )
}

/// Athena++'s light-side plateau v_x (`mhd_shock_tube`'s module documentation).
const PLATEAU_VX: f64 = -0.240;

/// Runs (or with `--reuse` finds) one run of `case`; its summary and parameters.
fn run_case(
    a: &FrontierArgs,
    case: Case,
    n: usize,
    dir: &Path,
) -> Result<(serde_json::Value, Params), Failure> {
    let problem = find_problem(case.problem())?;
    let base = resolve_params(
        problem,
        &RunArgs {
            set: a.set.clone(),
            ..Default::default()
        },
    )?;
    let mut params = base
        .with("Mode", "NParticles", ParamValue::Int(n as i64))?
        .with("IO", "OutDir", ParamValue::Str(dir.display().to_string()))?;
    if case == Case::Kh {
        params = params.with("Time", "TEnd", ParamValue::Float(a.kh_window.1))?;
    }
    let summary = dir.join("summary.json");
    if !(a.reuse && summary.exists()) {
        let (quiet, overwrite, p) = (a.quiet, a.overwrite, params.clone());
        with_threads(a.threads, move || {
            crate::app::catalogue()
                .simulation(problem, p)
                .run(Output::Files { overwrite }, &mut Bar::new(quiet))
        })??;
    }
    let text = std::fs::read_to_string(&summary)
        .map_err(|e| Failure::run(format!("cannot read {}: {e}", summary.display())))?;
    let json = serde_json::from_str(&text)
        .map_err(|e| Failure::run(format!("{}: {e}", summary.display())))?;
    Ok((json, params))
}

/// The reference's columns x, ρ, P, v_x, B_y (x about the interface).
struct Profile {
    x: Vec<f64>,
    fields: [Vec<f64>; 4],
}

const FIELDS: [&str; 4] = ["rho", "P", "vx", "By"];

/// Athena++'s Brio–Wu table (header `x rho P vx vy Bx By`, tab-separated).
fn read_brio_wu(path: &Path) -> Result<Profile, Failure> {
    let text = std::fs::read_to_string(path).map_err(|e| {
        Failure::input(format!(
            "{}: {e} (the Brio–Wu reference; give --reference DIR)",
            path.display()
        ))
    })?;
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap_or("").split_whitespace().collect();
    let col = |name: &str| {
        header.iter().position(|h| *h == name).ok_or_else(|| {
            Failure::input(format!(
                "{}: no column '{name}' in its header",
                path.display()
            ))
        })
    };
    let x_col = col("x")?;
    let cols = [col("rho")?, col("P")?, col("vx")?, col("By")?];
    let mut p = Profile {
        x: Vec::new(),
        fields: Default::default(),
    };
    for (k, line) in lines.enumerate() {
        let v: Vec<f64> = line
            .split_whitespace()
            .map(|s| s.parse::<f64>())
            .collect::<Result<_, _>>()
            .map_err(|e| Failure::input(format!("{}:{}: {e}", path.display(), k + 2)))?;
        if v.len() < header.len() {
            return Err(Failure::input(format!(
                "{}:{}: {} values, the header names {}",
                path.display(),
                k + 2,
                v.len(),
                header.len()
            )));
        }
        p.x.push(v[x_col]);
        for (f, &c) in p.fields.iter_mut().zip(&cols) {
            f.push(v[c]);
        }
    }
    if p.x.len() < 2 || p.x.windows(2).any(|w| w[0] >= w[1]) {
        return Err(Failure::input(format!(
            "{}: x must increase over two or more rows",
            path.display()
        )));
    }
    Ok(p)
}

/// Linear interpolation of (xs, ys) at x (clamped to the ends).
fn interpolate(xs: &[f64], ys: &[f64], x: f64) -> f64 {
    let k = xs.partition_point(|&v| v < x).clamp(1, xs.len() - 1);
    let w = ((x - xs[k - 1]) / (xs[k] - xs[k - 1])).clamp(0.0, 1.0);
    ys[k - 1] + w * (ys[k] - ys[k - 1])
}

/// L1 of ρ, P, v_x, B_y of the run's last frame against the reference over
/// x − 1.5 ∈ [−0.5, 0.5], Σ|ours − theirs| / Σ|theirs| on the grid's cells.
fn brio_wu_l1(
    dir: &Path,
    n: usize,
    reference: &Profile,
) -> Result<Vec<(&'static str, f64)>, Failure> {
    let rec = Recording::open(&dir.join("mhd_shock_tube.mcap"))?;
    let (_, snap) = rec
        .frames(FrameChoice::Last)?
        .pop()
        .ok_or_else(|| Failure::run(format!("{}: no frame", dir.display())))?;
    let ny = 2;
    let spec = GridSpec::whole(&rec.domain(), n, ny);
    let names: Vec<String> = FIELDS.iter().map(|s| s.to_string()).collect();
    let g = grid_fields(&snap, &rec.domain(), rec.kernel(), spec, &names)?;
    let xs = g.spec.x();
    let mut out = Vec::new();
    for (k, name) in FIELDS.iter().enumerate() {
        let v = g.field(name).expect("gridded by name");
        let (mut diff, mut norm) = (0.0, 0.0);
        for (c, &x) in xs.iter().enumerate() {
            let x = x - 1.5;
            if x.abs() > 0.5 {
                continue;
            }
            let ours = (0..ny).map(|r| v[r * xs.len() + c]).sum::<f64>() / ny as f64;
            let theirs = interpolate(&reference.x, &reference.fields[k], x);
            diff += (ours - theirs).abs();
            norm += theirs.abs();
        }
        out.push((*name, diff / norm));
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::interpolate;

    #[test]
    fn interpolation_is_linear_inside_and_clamped_outside() {
        let (xs, ys) = ([0.0, 1.0, 3.0], [1.0, 3.0, 7.0]);
        assert_eq!(interpolate(&xs, &ys, 0.5), 2.0);
        assert_eq!(interpolate(&xs, &ys, 2.0), 5.0);
        assert_eq!(interpolate(&xs, &ys, -1.0), 1.0);
        assert_eq!(interpolate(&xs, &ys, 4.0), 7.0);
    }
}
