//! Reading a figure's labels from the SVG plotters writes: its axes, their
//! ticks and its colour bars.

use std::collections::BTreeMap;
use std::path::Path;

/// `engine plot REC --type T --format svg --out OUT` and the SVG it writes,
/// `OUT/FILE` (e.g. `mhd_ot_type1_0002.svg`).
pub fn plot_svg(rec: &Path, plot_type: &str, out: &Path, file: &str) -> String {
    super::engine_ok(&[
        "plot",
        &rec.display().to_string(),
        "--type",
        plot_type,
        "--format",
        "svg",
        "--out",
        &out.display().to_string(),
    ]);
    let path = out.join(file);
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// One text of an SVG: where it is anchored, how, and what it says.
#[derive(Debug, Clone)]
pub struct Text {
    pub x: f64,
    pub y: f64,
    pub anchor: String,
    pub text: String,
    pub size: f64,
    /// Drawn turned by 270° (a y axis's description).
    pub rotated: bool,
}

/// Every text of an SVG written by plotters.
pub fn texts(svg: &str) -> Vec<Text> {
    let attr = |tag: &str, name: &str| -> String {
        tag.split(&format!(" {name}=\""))
            .nth(1)
            .map(|r| r.split('"').next().unwrap().to_string())
            .unwrap_or_default()
    };
    svg.split("<text")
        .skip(1)
        .map(|part| {
            let (tag, rest) = part.split_once('>').unwrap();
            let text = rest.split("</text>").next().unwrap().trim().to_string();
            let num = |n: &str| attr(tag, n).parse::<f64>().unwrap();
            Text {
                x: num("x"),
                y: num("y"),
                anchor: attr(tag, "text-anchor"),
                size: num("font-size"),
                rotated: attr(tag, "transform").starts_with("rotate(270"),
                text,
            }
        })
        .collect()
}

fn is_number(t: &str) -> bool {
    t.parse::<f64>().is_ok()
}

/// Numeric labels sharing one coordinate: the ticks of one axis or bar.
fn groups(texts: &[Text], anchor: &str, by_x: bool) -> Vec<Vec<String>> {
    let mut g: BTreeMap<i64, Vec<String>> = BTreeMap::new();
    for t in texts
        .iter()
        .filter(|t| t.anchor == anchor && is_number(&t.text))
    {
        let key = if by_x { t.x } else { t.y };
        g.entry(key.round() as i64)
            .or_default()
            .push(t.text.clone());
    }
    g.into_values().collect()
}

/// The width and height an SVG declares.
fn size(svg: &str) -> (f64, f64) {
    let get = |name: &str| -> f64 {
        svg.split(&format!("{name}=\""))
            .nth(1)
            .and_then(|r| r.split('"').next())
            .and_then(|v| v.parse().ok())
            .unwrap_or_else(|| panic!("no {name} in the SVG"))
    };
    (get("width"), get("height"))
}

/// Checks a figure laid out as `cols` × `rows` equal cells, each one chart
/// (with `bars[k]` colour bars in cell k, row by row): in each cell the y axis (right-aligned numbers in
/// a column), the x axis (centred numbers in a row) and every colour bar
/// (left-aligned numbers in a column) has at least two ticks, all different,
/// and none reads "-0"; and no y tick label reaches into its axis's
/// description (a label is taken as 0.6 of its font size wide per character).
pub fn assert_labelled_axes(svg: &str, what: &str, (cols, rows): (usize, usize), bars: &[usize]) {
    assert_eq!(bars.len(), cols * rows, "one colour-bar count per cell");
    let (w, h) = size(svg);
    let all = texts(svg);
    for r in 0..rows {
        for c in 0..cols {
            let (x0, y0) = (w * c as f64 / cols as f64, h * r as f64 / rows as f64);
            let (x1, y1) = (x0 + w / cols as f64, y0 + h / rows as f64);
            let cell: Vec<Text> = all
                .iter()
                .filter(|t| t.x >= x0 && t.x < x1 && t.y >= y0 && t.y < y1)
                .cloned()
                .collect();
            let y_ticks: Vec<&Text> = cell
                .iter()
                .filter(|t| t.anchor == "end" && is_number(&t.text))
                .collect();
            let axis_x = y_ticks.iter().map(|t| t.x).fold(f64::INFINITY, f64::min);
            // The description is the turned text left of the ticks (a colour
            // bar's label is turned too, but right of them).
            let desc = cell
                .iter()
                .filter(|t| t.rotated && t.x < axis_x)
                .map(|t| t.x + 0.6 * t.size);
            if let Some(desc_right) = desc.reduce(f64::max) {
                let label_left = y_ticks
                    .iter()
                    .map(|t| t.x - 0.6 * t.size * t.text.chars().count() as f64)
                    .fold(f64::INFINITY, f64::min);
                assert!(
                    label_left > desc_right,
                    "{what}, panel ({c}, {r}): y tick labels reach x = {label_left:.0}, into the \
                     axis description ending at {desc_right:.0}"
                );
            }
            for (kind, anchor, by_x, want) in [
                ("y axis", "end", true, 1),
                ("x axis", "middle", false, 1),
                ("colour bar", "start", true, bars[r * cols + c]),
            ] {
                let g = groups(&cell, anchor, by_x);
                assert_eq!(g.len(), want, "{what}, panel ({c}, {r}): {kind}: {g:?}");
                for ticks in &g {
                    let mut distinct = ticks.clone();
                    distinct.sort();
                    distinct.dedup();
                    assert!(
                        ticks.len() >= 2 && distinct.len() == ticks.len(),
                        "{what}, panel ({c}, {r}): {kind} with ticks {ticks:?}"
                    );
                    assert!(
                        !ticks.iter().any(|t| t == "-0" || t == "-0.0"),
                        "{what}, panel ({c}, {r}): a -0 tick in {ticks:?}"
                    );
                }
            }
        }
    }
}
