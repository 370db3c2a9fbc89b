//! Drawing the panels of a figure: particle scatter, gridded map with field
//! lines and velocity arrows, 1-D profile, and their colour bars.

use super::style::{self, FONT, colour, range};
use crate::gridding::GridSpec;
use glam::DVec3;
use plotters::coord::Shift;
use plotters::prelude::*;

pub type PlotResult = Result<(), String>;

/// A panel's data coordinates: x and y in plot units.
type Plane =
    Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>;

fn err<E: std::fmt::Debug>(e: E) -> String {
    format!("drawing failed: {e:?}")
}

/// Width of a colour bar with its tick labels and its label, in pixels.
pub const BAR_WIDTH: u32 = 104;

/// Plot region of a figure: x and y extent, and how its axes are labelled.
#[derive(Clone, Copy, Debug)]
pub struct Bounds {
    pub xmin: f64,
    pub xmax: f64,
    pub ymin: f64,
    pub ymax: f64,
    pub axes: Axes,
}

/// Axis names.
#[derive(Clone, Copy, Debug)]
pub struct Axes {
    pub names: [&'static str; 2],
}

impl Default for Axes {
    fn default() -> Self {
        Axes { names: ["x", "y"] }
    }
}

impl Bounds {
    pub fn of(spec: &GridSpec) -> Bounds {
        Bounds {
            xmin: spec.xmin,
            xmax: spec.xmax,
            ymin: spec.ymin,
            ymax: spec.ymax,
            axes: Axes::default(),
        }
    }

    /// Pixel size of a plot area of about `long` pixels on its longer side.
    pub fn area_pixels(&self, long: u32) -> (u32, u32) {
        let a = (self.ymax - self.ymin) / (self.xmax - self.xmin);
        let (w, h) = if a >= 1.0 {
            (long as f64 / a, long as f64)
        } else {
            (long as f64, long as f64 * a)
        };
        (w.max(120.0) as u32, h.max(120.0) as u32)
    }
}

/// Extra layers of a map: field lines and velocity arrows.
#[derive(Default)]
pub struct Overlay {
    pub lines: Vec<Vec<(f64, f64)>>,
    pub arrows: Vec<((f64, f64), (f64, f64))>,
    /// The arrows' scale: an arrow of `length` (plot units) is a speed `label`.
    pub arrow_key: Option<(f64, String)>,
}

/// The largest font size (18 down to 9 px) at which `text` fits `width` pixels.
fn fitting_size<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, text: &str, width: u32) -> u32 {
    (9..=18)
        .rev()
        .find(|&s| {
            area.estimate_text_size(text, &(FONT, s).into_text_style(area))
                .is_ok_and(|(w, _)| w + 6 <= width)
        })
        .unwrap_or(9)
}

fn axes<'a, DB: DrawingBackend>(
    area: &'a DrawingArea<DB, Shift>,
    b: Bounds,
    caption: &str,
) -> Result<ChartContext<'a, DB, Plane>, String> {
    // A caption wider than a narrow panel would be cut at both ends.
    let width = area.dim_in_pixel().0;
    let mut chart = ChartBuilder::on(area)
        .caption(caption, (FONT, fitting_size(area, caption, width)))
        .margin(8)
        .x_label_area_size(38)
        .y_label_area_size(52)
        .build_cartesian_2d(b.xmin..b.xmax, b.ymin..b.ymax)
        .map_err(err)?;
    let (x_tick, y_tick) = (
        |v: &f64| style::linear_tick_label(*v, b.xmax - b.xmin),
        |v: &f64| style::linear_tick_label(*v, b.ymax - b.ymin),
    );
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc(b.axes.names[0])
        .y_desc(b.axes.names[1])
        .x_label_formatter(&x_tick)
        .y_label_formatter(&y_tick)
        .label_style((FONT, 13))
        .axis_desc_style((FONT, 15))
        // About 60 px per x label, so that they never overlap.
        .x_labels(((width / 60) as usize).clamp(2, 6))
        .y_labels(6)
        .draw()
        .map_err(err)?;
    Ok(chart)
}

/// Particles coloured by `values`, each a square of its own size `side`
/// (√(m/ρ), so the particles tile the plane), with a colour bar on the right.
pub fn scatter_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    b: Bounds,
    pos: &[DVec3],
    side: &[f64],
    values: &[f64],
    (caption, bar_label): (&str, &str),
) -> PlotResult {
    let (map, bar) = area.split_horizontally(area.dim_in_pixel().0.saturating_sub(BAR_WIDTH));
    let (lo, hi) = range(values.iter().copied());
    let chart = axes(&map, b, caption)?;
    let inside = |x: &DVec3| x.x >= b.xmin && x.x <= b.xmax && x.y >= b.ymin && x.y <= b.ymax;
    raster_layer(&chart, b, |canvas| {
        paint_particles(canvas, b, pos, side, values, (lo, hi), &inside)
    })?;
    colour_bar(&bar, lo, hi, bar_label)
}

/// Paints a layer of many small shapes (particles, grid cells) into an image
/// of the chart's plot area, which the figure then holds whole: a vector
/// figure (SVG) keeps its axes and text as vectors, not 10⁵ rectangles.
fn raster_layer<DB: DrawingBackend>(
    chart: &ChartContext<'_, DB, Plane>,
    b: Bounds,
    paint: impl FnOnce(&DrawingArea<BitMapBackend<'_>, Plane>) -> PlotResult,
) -> PlotResult {
    let (px, py) = chart.plotting_area().get_pixel_range();
    let (w, h) = (
        (px.end - px.start).max(1) as u32,
        (py.end - py.start).max(1) as u32,
    );
    let mut image = vec![255u8; (w * h * 3) as usize];
    {
        let canvas = BitMapBackend::with_buffer(&mut image, (w, h))
            .into_drawing_area()
            .apply_coord_spec(Plane::new(
                b.xmin..b.xmax,
                b.ymin..b.ymax,
                // As a chart maps them: y grows upwards, pixel rows downwards.
                (0..w as i32 - 1, h as i32 - 1..0),
            ));
        paint(&canvas)?;
        canvas.present().map_err(err)?;
    }
    let element = BitMapElement::with_owned_buffer((b.xmin, b.ymax), (w, h), image)
        .ok_or("layer image of the wrong size")?;
    chart.plotting_area().draw(&element).map_err(err)
}

/// The particles as squares of their own size on `canvas`.
fn paint_particles<DB: DrawingBackend>(
    canvas: &DrawingArea<DB, Plane>,
    b: Bounds,
    pos: &[DVec3],
    side: &[f64],
    values: &[f64],
    (lo, hi): (f64, f64),
    inside: &dyn Fn(&DVec3) -> bool,
) -> PlotResult {
    for square in pos
        .iter()
        .zip(side)
        .zip(values)
        .filter(|((x, _), _)| inside(x))
        .map(|((x, &s), &v)| {
            // 1.5× the particle's own size: sheared particles still cover the plane.
            let (hx, hy) = (0.75 * s, 0.75 * s);
            let corner = |sx: f64, sy: f64| {
                (
                    (x.x + sx).clamp(b.xmin, b.xmax),
                    (x.y + sy).clamp(b.ymin, b.ymax),
                )
            };
            Rectangle::new(
                [corner(-hx, -hy), corner(hx, hy)],
                colour(v, lo, hi).filled(),
            )
        })
    {
        canvas.draw(&square).map_err(err)?;
    }
    Ok(())
}

/// A gridded field as coloured cells, with optional field lines and arrows.
pub fn map_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    spec: &GridSpec,
    axes_of: Axes,
    values: &[f64],
    (caption, bar_label): (&str, &str),
    overlay: &Overlay,
) -> PlotResult {
    let (map, bar) = area.split_horizontally(area.dim_in_pixel().0.saturating_sub(BAR_WIDTH));
    let (lo, hi) = range(values.iter().copied());
    let bounds = Bounds {
        axes: axes_of,
        ..Bounds::of(spec)
    };
    let mut chart = axes(&map, bounds, caption)?;
    let dx = (spec.xmax - spec.xmin) / spec.nx as f64;
    let dy = (spec.ymax - spec.ymin) / spec.ny as f64;
    raster_layer(&chart, bounds, |canvas| {
        for j in 0..spec.ny {
            for i in 0..spec.nx {
                let (x0, y0) = (spec.xmin + i as f64 * dx, spec.ymin + j as f64 * dy);
                canvas
                    .draw(&Rectangle::new(
                        [(x0, y0), (x0 + dx, y0 + dy)],
                        colour(values[j * spec.nx + i], lo, hi).filled(),
                    ))
                    .map_err(err)?;
            }
        }
        Ok(())
    })?;
    let line_style = RGBColor(255, 255, 255).mix(0.75).stroke_width(1);
    for l in &overlay.lines {
        chart
            .draw_series(std::iter::once(PathElement::new(l.clone(), line_style)))
            .map_err(err)?;
    }
    let arrow_style = RGBColor(230, 30, 30).stroke_width(1);
    for &((x0, y0), (x1, y1)) in &overlay.arrows {
        // Shaft plus a two-stroke head at a quarter of the length.
        let (ux, uy) = (x1 - x0, y1 - y0);
        let head = |s: f64| (x1 - 0.3 * ux + s * 0.18 * uy, y1 - 0.3 * uy - s * 0.18 * ux);
        chart
            .draw_series([
                PathElement::new(vec![(x0, y0), (x1, y1)], arrow_style),
                PathElement::new(vec![head(1.0), (x1, y1), head(-1.0)], arrow_style),
            ])
            .map_err(err)?;
    }
    if let Some((length, label)) = &overlay.arrow_key {
        arrow_key(&chart, spec, *length, label, arrow_style)?;
    }
    colour_bar(&bar, lo, hi, bar_label)
}

/// The arrows' scale in the map's upper right corner: one arrow of `length`
/// (plot units) and the speed it stands for, on a white box.
fn arrow_key<DB: DrawingBackend>(
    chart: &ChartContext<'_, DB, Plane>,
    spec: &GridSpec,
    length: f64,
    label: &str,
    style: ShapeStyle,
) -> PlotResult {
    let area = chart.plotting_area();
    let (right, top) = chart.backend_coord(&(spec.xmax, spec.ymax));
    let (left, _) = chart.backend_coord(&(spec.xmax - length, spec.ymax));
    let arrow_px = (right - left).max(8);
    let font = (FONT, 12).into_font();
    let (text_w, _) = area
        .estimate_text_size(label, &font.clone().into_text_style(area))
        .map_err(err)?;
    let box_w = arrow_px + text_w as i32 + 18;
    let (x0, y0) = (right - box_w - 4, top + 4);
    let root = area.strip_coord_spec();
    let (ox, oy) = area.get_base_pixel();
    let at = |x: i32, y: i32| (x - ox, y - oy);
    root.draw(&Rectangle::new(
        [at(x0, y0), at(x0 + box_w, y0 + 20)],
        WHITE.mix(0.85).filled(),
    ))
    .map_err(err)?;
    let (ax, ay) = (x0 + 6, y0 + 10);
    root.draw(&PathElement::new(
        vec![at(ax, ay), at(ax + arrow_px, ay)],
        style,
    ))
    .map_err(err)?;
    root.draw(&PathElement::new(
        vec![
            at(ax + arrow_px - 5, ay - 3),
            at(ax + arrow_px, ay),
            at(ax + arrow_px - 5, ay + 3),
        ],
        style,
    ))
    .map_err(err)?;
    root.draw(&Text::new(
        label.to_string(),
        at(ax + arrow_px + 6, ay - 7),
        font,
    ))
    .map_err(err)
}

/// A vertical colour bar from `lo` to `hi`, drawn in pixels: the bar at the
/// left of `area`, ticks and labels to its right.
pub fn colour_bar<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    lo: f64,
    hi: f64,
    label: &str,
) -> PlotResult {
    let (_, h) = area.dim_in_pixel();
    let (top, bottom) = (42i32, h as i32 - 46);
    let (x0, x1) = (6i32, 26i32);
    let span = (bottom - top).max(1);
    // The gradient as one image (a row of pixels per colour).
    let bar_w = (x1 - x0) as usize;
    let gradient: Vec<u8> = (0..span)
        .flat_map(|k| {
            let v = hi - (hi - lo) * (k as f64 + 0.5) / span as f64;
            let c = colour(v, lo, hi);
            std::iter::repeat_n([c.0, c.1, c.2], bar_w).flatten()
        })
        .collect();
    let image = BitMapElement::with_owned_buffer((x0, top), (bar_w as u32, span as u32), gradient)
        .ok_or("colour bar image of the wrong size")?;
    area.draw(&image).map_err(err)?;
    area.draw(&Rectangle::new(
        [(x0, top), (x1, bottom)],
        BLACK.stroke_width(1),
    ))
    .map_err(err)?;
    for v in style::nice_ticks(lo, hi, 6) {
        let y = bottom - (((v - lo) / (hi - lo)) * span as f64).round() as i32;
        area.draw(&PathElement::new(
            vec![(x1, y), (x1 + 4, y)],
            BLACK.stroke_width(1),
        ))
        .map_err(err)?;
        let text = Text::new(format_value(v, hi - lo), (x1 + 7, y - 7), (FONT, 13));
        area.draw(&text).map_err(err)?;
    }
    // The quantity and its unit, along the bar's right edge.
    let size = fitting_size(area, label, span as u32).min(14);
    let font = (FONT, size).into_font().transform(FontTransform::Rotate270);
    let (w, _) = area
        .estimate_text_size(label, &(FONT, size).into_text_style(area))
        .map_err(err)?;
    let mid = top + span / 2;
    area.draw(&Text::new(
        label.to_string(),
        (BAR_WIDTH as i32 - 20, mid + w as i32 / 2),
        font,
    ))
    .map_err(err)
}

/// A colour-bar tick on a bar spanning `span`: as many digits as tell the
/// ticks apart (0.2215 and 0.222 on a bar from 0.2205 to 0.2225), in
/// exponent form far from 1.
fn format_value(v: f64, span: f64) -> String {
    let a = v.abs();
    if a != 0.0 && !(1e-3..1e5).contains(&a) {
        let digits = (a.log10().floor() - span.log10().floor() + 2.0).clamp(1.0, 8.0) as usize;
        return style::exponent_label(v, digits);
    }
    style::linear_tick_label(v, span)
}

/// Points (particles) against a curve (the exact solution).
pub fn profile_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    points: &[(f64, f64)],
    curve: &[(f64, f64)],
    caption: &str,
    labels: (&str, &str),
    x_range: (f64, f64),
) -> PlotResult {
    let (lo, hi) = range(points.iter().map(|p| p.1).chain(curve.iter().map(|p| p.1)));
    let pad = 0.08 * (hi - lo);
    let (x_tick, y_tick) = (
        |v: &f64| style::linear_tick_label(*v, x_range.1 - x_range.0),
        |v: &f64| style::linear_tick_label(*v, hi - lo + 2.0 * pad),
    );
    // Room for the widest tick label (0.999892 on a nearly flat profile) and
    // the axis description beside it.
    let widest = style::nice_ticks(lo - pad, hi + pad, 10)
        .iter()
        .map(|v| y_tick(v).chars().count())
        .max()
        .unwrap_or(4);
    let mut chart = ChartBuilder::on(area)
        .caption(caption, (FONT, 18))
        .margin(10)
        .x_label_area_size(40)
        .y_label_area_size(30 + 8 * widest as u32)
        .build_cartesian_2d(x_range.0..x_range.1, (lo - pad)..(hi + pad))
        .map_err(err)?;
    chart
        .configure_mesh()
        .x_desc(labels.0)
        .y_desc(labels.1)
        .x_label_formatter(&x_tick)
        .y_label_formatter(&y_tick)
        .label_style((FONT, 13))
        .axis_desc_style((FONT, 15))
        .light_line_style(RGBColor(235, 235, 235))
        .draw()
        .map_err(err)?;
    let exact = RGBColor(200, 30, 30);
    chart
        .draw_series(LineSeries::new(
            curve.iter().copied(),
            exact.stroke_width(2),
        ))
        .map_err(err)?
        .label("exact")
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], exact.stroke_width(2)));
    chart
        .draw_series(
            points
                .iter()
                .map(|&p| Circle::new(p, 1, RGBColor(20, 60, 160).filled())),
        )
        .map_err(err)?
        .label("particles")
        .legend(|(x, y)| Circle::new((x + 10, y), 3, RGBColor(20, 60, 160).filled()));
    if !curve.is_empty() {
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .label_font((FONT, 13))
            .draw()
            .map_err(err)?;
    }
    Ok(())
}

/// Fills the root, writes the figure title and returns the area below it.
pub fn titled<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
) -> Result<DrawingArea<DB, Shift>, String> {
    root.fill(&WHITE).map_err(err)?;
    let (top, rest) = root.split_vertically(36);
    top.draw(&Text::new(
        title.to_string(),
        (12, 8),
        (FONT, 20).into_font().style(FontStyle::Bold),
    ))
    .map_err(err)?;
    Ok(rest)
}

pub fn present<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>) -> PlotResult {
    root.present().map_err(err)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_raster_layer_lands_where_its_vector_shapes_would() {
        // Red in the upper left quarter of [0, 1]², drawn as an image.
        let (w, h) = (200u32, 200u32);
        let mut buf = vec![0u8; (w * h * 3) as usize];
        {
            let root = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
            root.fill(&WHITE).unwrap();
            let chart = ChartBuilder::on(&root)
                .build_cartesian_2d(0.0..1.0, 0.0..1.0)
                .unwrap();
            let b = Bounds {
                xmin: 0.0,
                xmax: 1.0,
                ymin: 0.0,
                ymax: 1.0,
                axes: Axes::default(),
            };
            raster_layer(&chart, b, |canvas| {
                canvas
                    .draw(&Rectangle::new([(0.0, 0.5), (0.5, 1.0)], RED.filled()))
                    .map_err(err)
            })
            .unwrap();
            root.present().unwrap();
        }
        let at = |x: u32, y: u32| {
            let k = ((y * w + x) * 3) as usize;
            [buf[k], buf[k + 1], buf[k + 2]]
        };
        assert_eq!(at(50, 50), [255, 0, 0], "upper left is red");
        assert_eq!(at(150, 50), [255, 255, 255], "upper right is white");
        assert_eq!(at(50, 150), [255, 255, 255], "lower left is white");
    }
}
