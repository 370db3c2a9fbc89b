//! Fonts (DejaVu Sans, embedded: a fresh machine needs no font library) and
//! the colour map.

use plotters::prelude::*;
use plotters::style::colors::colormaps::ViridisRGB;
use std::sync::Once;

pub const FONT: &str = "sans-serif";

/// Registers the embedded font once; plotters cannot draw text without it.
pub fn init_fonts() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        // The bytes are a valid TrueType font shipped by the dejavu crate.
        let _ = plotters::style::register_font(FONT, FontStyle::Normal, dejavu::sans::regular());
        let _ = plotters::style::register_font(FONT, FontStyle::Bold, dejavu::sans::bold());
    });
}

/// The series legend of a line chart: white box, black border, `FONT` at 14 px.
pub fn draw_legend<'a, DB: DrawingBackend + 'a, CT: plotters::coord::CoordTranslate>(
    chart: &mut ChartContext<'a, DB, CT>,
    position: SeriesLabelPosition,
) -> Result<(), String> {
    chart
        .configure_series_labels()
        .position(position)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font((FONT, 14))
        .draw()
        .map_err(|e| format!("drawing failed: {e:?}"))
}

/// Viridis colour of `v` on the scale [lo, hi] (clamped; NaN is grey).
pub fn colour(v: f64, lo: f64, hi: f64) -> RGBColor {
    if !v.is_finite() {
        return RGBColor(128, 128, 128);
    }
    let t = if hi > lo {
        ((v - lo) / (hi - lo)).clamp(0.0, 1.0)
    } else {
        0.5
    };
    ViridisRGB.get_color(t as f32)
}

/// The finite range of `values`, widened a little if flat.
pub fn range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = values
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        });
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    if hi == 0.0 && lo == 0.0 {
        // An identically zero field (|B| of a hydro run): a plain 0..1 bar, not ±1e-13.
        return (0.0, 1.0);
    }
    if hi - lo <= 1e-12 * lo.abs().max(1e-300) {
        let pad = 0.05 * lo.abs().max(1e-12);
        return (lo - pad, hi + pad);
    }
    (lo, hi)
}

/// Axis label of a field.
pub fn label(field: &str) -> &'static str {
    match field {
        "rho" => "density ρ",
        "bmag" => "|B|",
        "P" => "pressure P",
        "Bz" => "B_z",
        "vmag" => "|v|",
        "logrho" => "log₁₀ ρ",
        _ => "value",
    }
}

#[cfg(test)]
mod tests {
    use super::range;

    #[test]
    fn colour_ranges_of_flat_fields_are_readable() {
        assert_eq!(range([0.0, 0.0].into_iter()), (0.0, 1.0));
        let (lo, hi) = range([2.0, 2.0].into_iter());
        assert!(lo < 2.0 && hi > 2.0 && (hi - lo - 0.2).abs() < 1e-12);
        assert_eq!(range([1.0, f64::NAN, 3.0].into_iter()), (1.0, 3.0));
    }
}
