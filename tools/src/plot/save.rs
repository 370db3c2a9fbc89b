//! One way to write a figure: PNG, SVG or PDF by the file's extension, for
//! every plot command (`plot`, `history`, `scan`, `convergence`).

use super::pdf;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;

/// A figure that draws itself on any plotters backend.
pub trait Chart {
    fn draw_on<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String>;
}

/// The figure formats the plot commands write.
#[derive(Clone, Copy, Debug, Default, PartialEq, clap::ValueEnum)]
pub enum Format {
    #[default]
    Png,
    Svg,
    Pdf,
}

impl Format {
    pub fn extension(self) -> &'static str {
        match self {
            Format::Png => "png",
            Format::Svg => "svg",
            Format::Pdf => "pdf",
        }
    }
}

/// Writes `chart` of `size` pixels at `path`: SVG for `.svg`, PDF (the SVG
/// converted, text kept as text) for `.pdf`, PNG otherwise.
pub fn save(chart: &impl Chart, path: &Path, size: (u32, u32)) -> Result<(), String> {
    super::style::init_fonts();
    let drawn = match path.extension().and_then(|e| e.to_str()) {
        Some("svg") => chart.draw_on(&SVGBackend::new(path, size).into_drawing_area()),
        Some("pdf") => svg_text(chart, size).and_then(|svg| pdf::write(&svg, path)),
        _ => chart.draw_on(&BitMapBackend::new(path, size).into_drawing_area()),
    };
    drawn.map_err(|e| format!("{}: {e}", path.display()))
}

/// The SVG text of `chart`, which the PDF is converted from.
pub fn svg_text(chart: &impl Chart, size: (u32, u32)) -> Result<String, String> {
    super::style::init_fonts();
    let mut svg = String::new();
    // The backend writes into `svg` when it is dropped, at the end of this statement.
    chart.draw_on(&SVGBackend::with_string(&mut svg, size).into_drawing_area())?;
    Ok(svg)
}
