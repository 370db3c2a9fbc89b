//! `Energy.dat`: one whitespace-separated row per step for gnuplot users.

use crate::diagnostics::EnergyReport;
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::Path;

pub struct EnergyLog {
    out: BufWriter<File>,
}

impl EnergyLog {
    /// Creates the file with a `#` header naming the columns: t, the report's
    /// core columns, dt, its extra energies and diagnostics, and `in_step` last.
    pub fn create(path: &Path, report: &EnergyReport) -> std::io::Result<EnergyLog> {
        let mut out = BufWriter::new(File::create(path)?);
        let names: Vec<&str> = Self::layout(report, "t", "dt", "in_step", |c| c.0);
        writeln!(
            out,
            "# divB = h|div B|/|B| over magnetised particles; energies are sums of m q (volume integrals)"
        )?;
        let numbered: Vec<String> = names
            .iter()
            .enumerate()
            .map(|(i, n)| format!("[{}]{}", i + 1, n))
            .collect();
        writeln!(out, "# {}", numbered.join(" "))?;
        Ok(EnergyLog { out })
    }

    pub fn row(&mut self, t: f64, dt: f64, r: &EnergyReport) -> std::io::Result<()> {
        let in_step = if r.in_step { 1.0 } else { 0.0 };
        let vals: Vec<f64> = Self::layout(r, t, dt, in_step, |c| c.1);
        let line: Vec<String> = vals.iter().map(|v| format!("{v:.12e}")).collect();
        writeln!(self.out, "{}", line.join(" "))
    }

    /// The row's order: t, the core columns, dt, the rest, in_step.
    fn layout<T: Copy>(
        r: &EnergyReport,
        t: T,
        dt: T,
        in_step: T,
        pick: impl Fn(&(&'static str, f64)) -> T,
    ) -> Vec<T> {
        let columns = r.columns();
        let (core, rest) = columns.split_at(EnergyReport::CORE_COLUMNS);
        let mut out = vec![t];
        out.extend(core.iter().map(&pick));
        out.push(dt);
        out.extend(rest.iter().map(&pick));
        out.push(in_step);
        out
    }

    pub fn flush(&mut self) -> std::io::Result<()> {
        self.out.flush()
    }
}
