//! `Energy.dat`: one whitespace-separated row per step for gnuplot users.

use crate::diagnostics::EnergyReport;
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::Path;

pub struct EnergyLog {
    out: BufWriter<File>,
}

impl EnergyLog {
    pub const COLUMNS: [&'static str; 10] = [
        "t",
        "E_kin",
        "E_th",
        "E_mag",
        "E_tot",
        "E_kin_y",
        "E_mag_y",
        "divB_mean",
        "divB_max",
        "dt",
    ];

    /// Creates the file with a `#` header naming the columns, the report's
    /// extra energy terms, the problem's diagnostics and `in_step` last.
    pub fn create(path: &Path, report: &EnergyReport) -> std::io::Result<EnergyLog> {
        let mut out = BufWriter::new(File::create(path)?);
        let mut names: Vec<String> = Self::COLUMNS.iter().map(|s| s.to_string()).collect();
        names.extend(report.extra.iter().map(|e| e.0.to_string()));
        names.extend(report.diagnostics.iter().map(|e| e.0.to_string()));
        names.push("in_step".into());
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
        let mut vals = vec![
            t,
            r.e_kin,
            r.e_th,
            r.e_mag,
            r.e_tot(),
            r.e_kin_y,
            r.e_mag_y,
            r.divb_mean,
            r.divb_max,
            dt,
        ];
        vals.extend(r.extra.iter().map(|e| e.1));
        vals.extend(r.diagnostics.iter().map(|e| e.1));
        vals.push(if r.in_step { 1.0 } else { 0.0 });
        let line: Vec<String> = vals.iter().map(|v| format!("{v:.12e}")).collect();
        writeln!(self.out, "{}", line.join(" "))
    }

    pub fn flush(&mut self) -> std::io::Result<()> {
        self.out.flush()
    }
}
