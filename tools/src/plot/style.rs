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

/// Pixels a line chart's legend strip takes, to the right of the chart.
pub const LEGEND_WIDTH: u32 = 230;

/// One line of a legend.
pub struct Entry {
    pub label: String,
    pub colour: RGBAColor,
    pub dashed: bool,
}

/// The legend of a line chart in its own strip `area` beside the chart, so
/// that it never covers a curve (plotters' legend sits inside the plot area):
/// one entry per row, its line then its label.
pub fn legend_strip<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    entries: &[Entry],
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    for (k, e) in entries.iter().enumerate() {
        let y = 40 + 22 * k as i32;
        let line = e.colour.stroke_width(2);
        let pieces: &[(i32, i32)] = if e.dashed {
            &[(8, 14), (17, 23), (26, 32)]
        } else {
            &[(8, 32)]
        };
        for &(x0, x1) in pieces {
            area.draw(&PathElement::new(vec![(x0, y), (x1, y)], line))?;
        }
        area.draw(&Text::new(e.label.clone(), (40, y - 8), (FONT, 14)))?;
    }
    Ok(())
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

/// Ticks of a log axis over [lo, hi]: the decades, or 1-2-5 in each decade
/// where it spans few, or 1…9 where it spans about one, or round linear
/// values where it spans less: at least two labelled ticks (three, mostly) on
/// any axis with hi > lo (plotters' own log ticks label only powers of ten).
pub fn log_ticks(lo: f64, hi: f64) -> Vec<f64> {
    if !(lo > 0.0 && hi > lo && hi.is_finite()) {
        return vec![];
    }
    let (k0, k1) = (lo.log10().floor() as i32, hi.log10().ceil() as i32);
    let within = |mults: &[f64]| -> Vec<f64> {
        (k0..=k1)
            .flat_map(|k| mults.iter().map(move |m| m * 10f64.powi(k)))
            .filter(|v| (lo..=hi).contains(v))
            .collect()
    };
    for mults in [
        &[1.0][..],
        &[1.0, 2.0, 5.0],
        &[1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0],
    ] {
        let t = within(mults);
        if t.len() >= 3 {
            // Many decades: every few, at most about 8 labels.
            let every = t.len().div_ceil(8);
            return t.into_iter().step_by(every).collect();
        }
    }
    // Less than a factor of ~1.5: round values on a linear scale.
    nice_ticks(lo, hi, 3)
}

/// Round tick values inside [lo, hi], about `n` of them (steps of 1, 2, 2.5
/// or 5 times a power of ten).
pub fn nice_ticks(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    let raw = (hi - lo) / n as f64;
    if raw.is_nan() || raw <= 0.0 {
        return vec![lo];
    }
    let mag = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 2.5, 5.0, 10.0]
        .iter()
        .map(|m| m * mag)
        .find(|s| *s >= raw)
        .unwrap_or(10.0 * mag);
    let first = (lo / step).ceil() as i64;
    let last = (hi / step).floor() as i64;
    // k·step may round past an end that is itself a multiple of step.
    (first..=last)
        .map(|k| (k as f64 * step).clamp(lo, hi))
        .collect()
}

/// `v` with three significant digits, trailing zeros dropped (plain
/// decimals: for values not far from 1).
pub fn three_digits(v: f64) -> String {
    let a = v.abs();
    let decimals = if a == 0.0 {
        0
    } else {
        (2 - a.log10().floor() as i32).max(0) as usize
    };
    let s = format!("{v:.decimals$}");
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

/// `v` in exponent form with up to `digits` decimals of the mantissa,
/// trailing zeros dropped: 2e-5, 3.25e6.
pub fn exponent_label(v: f64, digits: usize) -> String {
    let s = format!("{v:.digits$e}");
    let (m, e) = s.split_once('e').expect("exponent form");
    format!("{}e{e}", m.trim_end_matches('0').trim_end_matches('.'))
}

/// A tick label of a log axis: 0.02, 5, 300, or 2e-5 / 3e6 outside
/// [0.01, 1e4); up to three significant digits, never "-0".
pub fn log_tick_label(v: f64) -> String {
    let a = v.abs();
    let s = if a != 0.0 && !(1e-2..1e4).contains(&a) {
        exponent_label(v, 2)
    } else {
        three_digits(v)
    };
    if s == "-0" { "0".into() } else { s }
}

/// A tick value of a linear axis with the decimals its axis span needs
/// (0.25 on a unit axis, 2000 on one of 6000 au), trailing zeros dropped,
/// never "-0".
pub fn linear_tick_label(v: f64, span: f64) -> String {
    let decimals = (2.0 - span.abs().log10().floor()).clamp(0.0, 12.0) as usize;
    let s = format!("{v:.decimals$}");
    let s = if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.')
    } else {
        &s
    };
    if s == "-0" { "0".into() } else { s.into() }
}

/// A colour bar's label from its panel's caption: the quantity (the caption
/// up to its first comma), in code units unless it names its own unit.
pub fn bar_label(caption: &str) -> String {
    let quantity = caption.split(", ").next().unwrap_or(caption);
    if quantity.contains('[') {
        quantity.to_string()
    } else {
        format!("{quantity} (code units)")
    }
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
    use super::{log_tick_label, log_ticks, range};

    #[test]
    fn every_log_axis_gets_two_or_more_labelled_ticks() {
        for (lo, hi) in [
            (1e-6, 1e3),
            (2e-3, 8e-3),
            (0.3, 0.9),
            (1.0, 1.3),
            (1.0e-4, 1.02e-4),
            (5e-12, 7e3),
            (3.3, 3.4),
        ] {
            let t = log_ticks(lo, hi);
            assert!(t.len() >= 2 && t.len() <= 12, "[{lo}, {hi}]: {t:?}");
            assert!(
                t.iter().all(|v| (lo..=hi).contains(v)),
                "[{lo}, {hi}]: {t:?}"
            );
            let labels: Vec<String> = t.iter().map(|v| log_tick_label(*v)).collect();
            let mut distinct = labels.clone();
            distinct.dedup();
            assert_eq!(distinct.len(), labels.len(), "[{lo}, {hi}]: {labels:?}");
        }
        assert_eq!(log_tick_label(2e-5), "2e-5");
        assert_eq!(log_tick_label(0.05), "0.05");
        assert_eq!(log_tick_label(300.0), "300");
        assert_eq!(log_tick_label(-0.0), "0");
    }

    #[test]
    fn colour_ranges_of_flat_fields_are_readable() {
        assert_eq!(range([0.0, 0.0].into_iter()), (0.0, 1.0));
        let (lo, hi) = range([2.0, 2.0].into_iter());
        assert!(lo < 2.0 && hi > 2.0 && (hi - lo - 0.2).abs() < 1e-12);
        assert_eq!(range([1.0, f64::NAN, 3.0].into_iter()), (1.0, 3.0));
    }
}
