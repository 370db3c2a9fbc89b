//! The seed's plot parameter file (`plot.out param_alf.toml`), read with the
//! same validation as `param.toml`: unknown sections or keys and bad values are
//! refused with one line naming them.

use super::Format;
use crate::Failure;
use spmhd_engine::params::{Check, ParamSchema, ParamSpec, ParamValue, Params};
use spmhd_engine::recording::Snapshot;
use std::path::{Path, PathBuf};

/// The seed's per-problem section names and our problems.
const SECTIONS: [(&str, &str); 6] = [
    ("AlfvenWave", "mhd_alfven"),
    ("OrszagTang", "mhd_ot"),
    ("BlastWave", "mhd_blast"),
    ("KelvinHelmholtz", "mhd_kh"),
    ("RayleighTaylor", "mhd_rt"),
    ("GravitationalCollapse", "mhd_collapse"),
];

fn schema() -> ParamSchema {
    use ParamValue::{Float, Int, Str};
    let mut s = ParamSchema::new();
    s.declare(ParamSpec::new(
        "Mode",
        "PlotType",
        Int(0),
        "The seed's problem selector; the problem is taken from the recording.",
    ))
    .declare(
        ParamSpec::new(
            "Mode",
            "WriteMode",
            Int(2),
            "0 pdf, 1 eps (written as SVG here), 2 png.",
        )
        .check(Check::IntOneOf(&[0, 1, 2], "0, 1 or 2")),
    )
    .declare(
        ParamSpec::new("Mode", "ShowTime", Int(1), "1: the time in the title.")
            .check(Check::IntOneOf(&[0, 1], "0 or 1")),
    )
    .declare(
        ParamSpec::new("TargetFiles", "FileStart", Int(0), "First frame.")
            .check(Check::IntAtLeast(0)),
    )
    .declare(
        ParamSpec::new("TargetFiles", "FileEnd", Int(100), "Last frame.")
            .check(Check::IntAtLeast(0)),
    );
    for (section, _) in SECTIONS {
        s.declare(ParamSpec::new(
            section,
            "OutDir",
            Str(String::new()),
            "Folder of the figures.",
        ))
        .declare(ParamSpec::new(
            section,
            "FileName",
            Str(String::new()),
            "Prefix of the figure files.",
        ))
        .declare(ParamSpec::new(
            section,
            "DataDir",
            Str(String::new()),
            "Folder holding the run's recording.",
        ))
        .declare(
            ParamSpec::new(section, "PlotType", Int(0), "0 particles, 1 gridded maps.")
                .check(Check::IntOneOf(&[0, 1], "0 or 1")),
        )
        .declare(ParamSpec::new(
            section,
            "Xmin",
            Float(f64::NAN),
            "Plot region (default: the box).",
        ))
        .declare(ParamSpec::new(
            section,
            "Xmax",
            Float(f64::NAN),
            "Plot region (default: the box).",
        ))
        .declare(ParamSpec::new(
            section,
            "Ymin",
            Float(f64::NAN),
            "Plot region (default: the box).",
        ))
        .declare(ParamSpec::new(
            section,
            "Ymax",
            Float(f64::NAN),
            "Plot region (default: the box).",
        ))
        .declare(
            ParamSpec::new(section, "GridSize", Int(64), "Grid cells along y.")
                .check(Check::IntAtLeast(2)),
        );
    }
    s
}

pub struct SeedPlotFile {
    params: Params,
    pub show_time: bool,
}

/// One problem section, with unset keys as `None`.
pub struct Section {
    pub plot_type: Option<u8>,
    pub out_dir: Option<PathBuf>,
    pub file_name: Option<String>,
    pub region: [Option<f64>; 4],
    pub grid_size: Option<usize>,
}

impl SeedPlotFile {
    pub fn read(path: &Path) -> Result<SeedPlotFile, Failure> {
        let params = schema().resolve(Some(path), &[])?;
        Ok(SeedPlotFile {
            show_time: params.i64("Mode", "ShowTime") == 1,
            params,
        })
    }

    pub fn section_for(&self, problem: &str) -> Section {
        let name = SECTIONS
            .iter()
            .find(|s| s.1 == problem)
            .map(|s| s.0)
            .unwrap_or("AlfvenWave");
        let p = &self.params;
        let text = |k: &str| Some(p.str(name, k).to_string()).filter(|s| !s.is_empty());
        let num = |k: &str| Some(p.f64(name, k)).filter(|v| v.is_finite());
        Section {
            plot_type: Some(p.i64(name, "PlotType") as u8),
            out_dir: text("OutDir").map(PathBuf::from),
            file_name: text("FileName"),
            region: [num("Xmin"), num("Xmax"), num("Ymin"), num("Ymax")],
            grid_size: Some(p.usize(name, "GridSize")),
        }
    }

    /// The recording in the DataDir of the first section that names one.
    pub fn recording_in_data_dir(&self) -> Result<PathBuf, Failure> {
        let dirs: Vec<PathBuf> = SECTIONS
            .iter()
            .filter_map(|(s, _)| {
                Some(self.params.str(s, "DataDir").to_string())
                    .filter(|d| !d.is_empty())
                    .map(PathBuf::from)
            })
            .collect();
        let dir = dirs
            .first()
            .ok_or_else(|| Failure::input("no recording given and no DataDir in the plot file"))?;
        let mut found: Vec<PathBuf> = std::fs::read_dir(dir)
            .map_err(|e| Failure::input(format!("DataDir '{}': {e}", dir.display())))?
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.extension().is_some_and(|x| x == "mcap"))
            .collect();
        found.sort();
        found.into_iter().next().ok_or_else(|| {
            Failure::input(format!(
                "DataDir '{}' holds no .mcap recording",
                dir.display()
            ))
        })
    }

    pub fn format(&self) -> Option<Format> {
        Some(match self.params.i64("Mode", "WriteMode") {
            0 => Format::Pdf,
            2 => Format::Png,
            _ => Format::Svg,
        })
    }

    pub fn format_note(&self) -> Option<String> {
        match self.params.i64("Mode", "WriteMode") {
            1 => Some("note: WriteMode = 1 asks for eps; writing SVG instead (vector, convertible to eps)".into()),
            _ => None,
        }
    }

    /// Frames FileStart..=FileEnd of those recorded.
    pub fn frame_range(&self, frames: Vec<(usize, Snapshot)>) -> Vec<(usize, Snapshot)> {
        let (a, b) = (
            self.params.usize("TargetFiles", "FileStart"),
            self.params.usize("TargetFiles", "FileEnd"),
        );
        frames
            .into_iter()
            .filter(|(i, _)| *i >= a && *i <= b)
            .collect()
    }
}
