//! A figure as PDF: the SVG that plotters draws, converted by svg2pdf with
//! the figure's font (DejaVu Sans, embedded) so that its text stays text.

use super::style;
use std::path::Path;
use std::sync::Arc;

/// Converts the SVG text `svg` and writes it to `path` as PDF.
pub fn write(svg: &str, path: &Path) -> Result<(), String> {
    let mut fonts = svg2pdf::usvg::fontdb::Database::new();
    fonts.load_font_data(dejavu::sans::regular().to_vec());
    fonts.load_font_data(dejavu::sans::bold().to_vec());
    // Plotters names the family "sans-serif": that is DejaVu Sans here.
    fonts.set_sans_serif_family("DejaVu Sans");
    let options = svg2pdf::usvg::Options {
        font_family: style::FONT.to_string(),
        fontdb: Arc::new(fonts),
        ..Default::default()
    };
    let tree = svg2pdf::usvg::Tree::from_str(svg, &options)
        .map_err(|e| format!("the figure's SVG does not parse: {e}"))?;
    let pdf = svg2pdf::to_pdf(&tree, Default::default(), Default::default())
        .map_err(|e| format!("converting to PDF failed: {e}"))?;
    std::fs::write(path, pdf).map_err(|e| format!("cannot write {}: {e}", path.display()))
}
