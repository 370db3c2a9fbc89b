//! Speed against error: the convergence series' error against its CPU seconds,
//! on log–log axes, beside a grid code's table of the same problem
//! (Athena++'s `cpaw_errors.txt` for the Alfvén wave).

use crate::plot::save::Chart;
use crate::plot::style;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;

/// One resolution of a series: (CPU seconds, error, resolution label).
pub type Point = (f64, f64, usize);

/// A labelled series of points, in increasing resolution.
#[derive(Debug)]
pub struct Series {
    pub label: String,
    pub points: Vec<Point>,
}

/// Reads Athena++'s CPAW table (`# ...` comments, then rows
/// `grid N nx1 nx2 ncycle RMS L1_d L1_M1 L1_M2 L1_M3 L1_E L1_B1c L1_B2c L1_B3c wall_s user_s ...`):
/// one series per grid kind, error = L1 of B_z (the column our ε_Bz compares
/// with), cost = user CPU seconds.
pub fn read_athena_cpaw(path: &Path) -> Result<Vec<Series>, String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let mut out: Vec<Series> = Vec::new();
    for (line_no, line) in text.lines().enumerate() {
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let cols: Vec<&str> = line.split_whitespace().collect();
        let bad = || {
            format!(
                "{}:{}: expected 'grid N nx1 nx2 ncycle RMS L1_d L1_M1 L1_M2 L1_M3 L1_E \
                 L1_B1c L1_B2c L1_B3c wall_s user_s ...', got '{line}'",
                path.display(),
                line_no + 1
            )
        };
        if cols.len() < 16 {
            return Err(bad());
        }
        let n: usize = cols[1].parse().map_err(|_| bad())?;
        let err: f64 = cols[13].parse().map_err(|_| bad())?;
        let cpu: f64 = cols[15].parse().map_err(|_| bad())?;
        let label = format!("Athena++ ({} grid)", cols[0]);
        match out.iter_mut().find(|s| s.label == label) {
            Some(s) => s.points.push((cpu, err, n)),
            None => out.push(Series {
                label,
                points: vec![(cpu, err, n)],
            }),
        }
    }
    Ok(out)
}

/// Every series against CPU seconds (ours first, solid with markers; the
/// references dashed), log-log, with the legend beside the chart.
pub struct CostError<'a> {
    pub title: &'a str,
    pub error_name: &'a str,
    pub series: &'a [Series],
}

/// The figure's size in pixels.
pub const SIZE: (u32, u32) = (900 + style::LEGEND_WIDTH, 650);

impl Chart for CostError<'_> {
    fn draw_on<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        let (title, error_name, series) = (self.title, self.error_name, self.series);
        let err = |e: &dyn std::fmt::Debug| format!("drawing failed: {e:?}");
        let pts = || {
            series
                .iter()
                .flat_map(|s| &s.points)
                .filter(|p| p.0 > 0.0 && p.1 > 0.0)
        };
        if pts().next().is_none() {
            return Err("nothing to draw: no point with positive cost and error".into());
        }
        let (x0, x1, y0, y1) = pts().fold(
            (f64::INFINITY, 0.0f64, f64::INFINITY, 0.0f64),
            |(a, b, c, d), p| (a.min(p.0), b.max(p.0), c.min(p.1), d.max(p.1)),
        );
        root.fill(&WHITE).map_err(|e| err(&e))?;
        let (main, side) = root.split_horizontally(900);
        let mut chart = ChartBuilder::on(&main)
            .caption(title, (style::FONT, 20))
            .margin(14)
            .x_label_area_size(44)
            .y_label_area_size(80)
            .build_cartesian_2d(
                (x0 * 0.5..x1 * 2.0)
                    .log_scale()
                    .with_key_points(style::log_ticks(x0 * 0.5, x1 * 2.0)),
                (y0 * 0.5..y1 * 2.0)
                    .log_scale()
                    .with_key_points(style::log_ticks(y0 * 0.5, y1 * 2.0)),
            )
            .map_err(|e| err(&e))?;
        chart
            .configure_mesh()
            .x_desc("CPU seconds")
            .y_desc(error_name)
            .x_label_formatter(&|v| style::log_tick_label(*v))
            .y_label_formatter(&|v| style::log_tick_label(*v))
            .label_style((style::FONT, 14))
            .axis_desc_style((style::FONT, 16))
            .light_line_style(RGBColor(235, 235, 235))
            .draw()
            .map_err(|e| err(&e))?;
        for (k, s) in series.iter().enumerate() {
            let c = Palette99::pick(k).to_rgba();
            let line: Vec<(f64, f64)> = s
                .points
                .iter()
                .filter(|p| p.0 > 0.0 && p.1 > 0.0)
                .map(|p| (p.0, p.1))
                .collect();
            let drawn = if k == 0 {
                chart.draw_series(LineSeries::new(line.clone(), c.stroke_width(2)))
            } else {
                chart.draw_series(DashedLineSeries::new(line.clone(), 6, 4, c.stroke_width(2)))
            };
            drawn.map_err(|e| err(&e))?;
            chart
                .draw_series(line.iter().map(|&p| Circle::new(p, 4, c.filled())))
                .map_err(|e| err(&e))?;
            chart
                .draw_series(s.points.iter().filter(|p| p.0 > 0.0 && p.1 > 0.0).map(|p| {
                    Text::new(
                        format!("N={}", p.2),
                        (p.0, p.1),
                        (style::FONT, 12).into_font().color(&c),
                    )
                }))
                .map_err(|e| err(&e))?;
        }
        let entries: Vec<style::Entry> = series
            .iter()
            .enumerate()
            .map(|(k, s)| style::Entry {
                label: s.label.clone(),
                colour: Palette99::pick(k).to_rgba(),
                dashed: k > 0,
            })
            .collect();
        style::legend_strip(&side, &entries).map_err(|e| err(&e))?;
        root.present().map_err(|e| err(&e))
    }
}

#[cfg(test)]
mod tests {
    use super::read_athena_cpaw;

    #[test]
    fn reads_the_cpaw_table_by_grid_kind_and_names_a_bad_line() {
        let dir = std::env::temp_dir().join(format!("cost_error_{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let f = dir.join("cpaw_errors.txt");
        std::fs::write(
            &f,
            "# comment\nsq 16 18 32 47 1e-2 0 0 0 0 0 0 0 5.7e-3 0.15 0.03 27072 9e5\n\
             sq 32 37 64 93 3e-3 0 0 0 0 0 0 0 1.6e-3 0.96 0.23 220224 9e5\n\
             NxN 16 16 16 38 1e-2 0 0 0 0 0 0 0 7.2e-3 0.05 0.01 9728 9e5\n",
        )
        .unwrap();
        let s = read_athena_cpaw(&f).unwrap();
        assert_eq!(s.len(), 2);
        assert_eq!(s[0].points, vec![(0.03, 5.7e-3, 16), (0.23, 1.6e-3, 32)]);
        assert_eq!(s[1].points, vec![(0.01, 7.2e-3, 16)]);
        std::fs::write(&f, "sq 16 18\n").unwrap();
        let e = read_athena_cpaw(&f).unwrap_err();
        assert!(e.contains("cpaw_errors.txt:1"), "{e}");
        std::fs::remove_dir_all(&dir).ok();
    }
}
