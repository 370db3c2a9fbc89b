//! Figures a referee accepts, read from the SVG each plot command writes:
//! every axis and colour bar carries at least two distinct labelled ticks
//! (never "-0"), colour bars name their quantity and unit, arrows have a key,
//! 3-D slices name their plane, legends sit beside the curves, and particles
//! are one embedded image rather than a rectangle each.

use std::path::Path;

mod common;
use common::svg::{assert_labelled_axes, plot_svg, texts};
use common::{engine_ok, small_run};

fn read(path: &Path) -> String {
    std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

#[test]
fn every_plot_type_labels_its_axes_and_colour_bars() {
    // A plot type, its layout (cols, rows) and the colour bars of each panel.
    type Layout<'a> = (&'a str, (usize, usize), &'a [usize]);
    let cases: [(&str, &[&str], &[Layout]); 5] = [
        (
            "mhd_ot",
            &["Mode.NParticles=16", "Time.TEnd=0.01"],
            &[
                ("0", (2, 1), &[1, 1]),
                ("1", (2, 1), &[1, 1]),
                ("2", (2, 2), &[0; 4]),
            ],
        ),
        (
            "mhd_alfven",
            &["Mode.NParticles=8", "Time.TEnd=0.02"],
            &[("0", (2, 1), &[0, 1]), ("1", (2, 1), &[1, 1])],
        ),
        (
            "mhd_rt",
            &["Mode.NParticles=16", "Time.TEnd=0.01"],
            &[("0", (2, 1), &[1, 1]), ("1", (2, 1), &[1, 1])],
        ),
        (
            "ohmic_decay",
            &["Mode.NParticles=16", "Time.TEnd=0.05"],
            &[("2", (2, 2), &[0; 4])],
        ),
        (
            "mhd_box",
            &["Problem.Dim=3", "Mode.NParticles=8", "Time.TEnd=0.01"],
            &[("0", (2, 1), &[1, 1]), ("1", (2, 1), &[1, 1])],
        ),
    ];
    for (problem, sets, types) in cases {
        let rec = small_run(problem, sets);
        let out = rec.parent().unwrap().join("plots");
        for &(t, layout, bars) in types {
            let svg = plot_svg(&rec, t, &out, &format!("{problem}_type{t}_0002.svg"));
            assert_labelled_axes(&svg, &format!("{problem} type {t}"), layout, bars);
        }
    }
}

#[test]
fn maps_label_their_colour_bars_and_arrows_and_say_their_plane() {
    for (problem, sets, plane) in [
        (
            "mhd_rt",
            vec!["Mode.NParticles=16", "Time.TEnd=0.01"],
            false,
        ),
        (
            "mhd_box",
            vec!["Problem.Dim=3", "Mode.NParticles=8", "Time.TEnd=0.01"],
            true,
        ),
    ] {
        let rec = small_run(problem, &sets);
        let out = rec.parent().unwrap().join("plots");
        for t in ["0", "1"] {
            let svg = plot_svg(&rec, t, &out, &format!("{problem}_type{t}_0002.svg"));
            // Particles, grid cells and colour bars are embedded images, not
            // a rectangle per particle, cell or colour.
            let rects = svg.matches("<rect").count();
            assert!(
                rects < 100 && svg.contains("<image"),
                "{problem} type {t}: {rects} rectangles"
            );
            let texts = texts(&svg);
            let bars = texts
                .iter()
                .filter(|x| x.text.ends_with("(code units)"))
                .count();
            assert_eq!(
                bars, 2,
                "{problem} type {t}: colour bar labels in {texts:?}"
            );
            if t == "1" && problem == "mhd_rt" {
                assert!(
                    texts.iter().any(|x| x.text.starts_with("|v| = ")),
                    "{problem}: no arrow key"
                );
            }
            assert_eq!(
                texts.iter().any(|x| x.text.contains("(the plane z = 0.5)")),
                plane,
                "{problem} type {t}: which plane"
            );
        }
    }
}

#[test]
fn history_panels_carry_labelled_ticks_on_narrow_log_axes() {
    let rec = small_run("mhd_ot", &["Mode.NParticles=16", "Time.TEnd=0.05"]);
    let dir = rec.parent().unwrap();
    let out = dir.join("h.svg");
    // Both columns span less than a decade from t = 0.02 on: plotters' own log
    // axes label one tick there, or none.
    engine_ok(&[
        "history",
        &dir.display().to_string(),
        "--y",
        "E_kin,divB_mean",
        "--log",
        "E_kin,divB_mean",
        "--from",
        "0.02",
        "--out",
        &out.display().to_string(),
    ]);
    assert_labelled_axes(&read(&out), "history", (1, 2), &[0, 0]);
    // Two runs: their legend sits beside the panels, not on the curves.
    let out2 = dir.join("h2.svg");
    let d = dir.display().to_string();
    engine_ok(&[
        "history",
        &d,
        &d,
        "--y",
        "E_kin",
        "--out",
        &out2.display().to_string(),
    ]);
    let texts = texts(&read(&out2));
    let run = dir.file_name().unwrap().to_string_lossy().to_string();
    let keys: Vec<_> = texts.iter().filter(|t| t.text == run).collect();
    assert_eq!(keys.len(), 2, "{texts:?}");
    assert!(
        keys.iter().all(|t| t.x > 900.0),
        "legend inside the panels: {keys:?}"
    );
}

#[test]
fn convergence_and_scan_figures_label_their_axes_and_come_as_pdf() {
    let dir = common::scratch("figures");
    let conv = dir.join("conv");
    let c = conv.display().to_string();
    let args = [
        "convergence",
        "--problem",
        "mhd_alfven",
        "--n",
        "8,16",
        "--set",
        "Time.TEnd=0.05",
        "--out",
        &c,
        "--quiet",
        "--format",
    ];
    engine_ok(&[&args[..], &["svg"]].concat());
    assert_labelled_axes(
        &read(&conv.join("cost_error.svg")),
        "cost_error",
        (1, 1),
        &[0],
    );
    engine_ok(&[&args[..], &["pdf", "--overwrite"]].concat());
    let pdf = std::fs::read(conv.join("cost_error.pdf")).unwrap();
    assert!(pdf.starts_with(b"%PDF-"), "cost_error.pdf is not a PDF");

    // Two field strengths, without an Athena++ reference: the legend names
    // only what is drawn.
    let scan = dir.join("scan");
    engine_ok(&[
        "scan",
        "--problem",
        "mhd_kh",
        "--b0",
        "0,0.1",
        "--set",
        "Mode.NParticles=16",
        "--set",
        "Time.TEnd=0.2",
        "--window",
        "0.05:0.2",
        "--reference",
        &dir.join("none").display().to_string(),
        "--format",
        "svg",
        "--out",
        &scan.display().to_string(),
        "--quiet",
    ]);
    let svg = read(&scan.join("mhd_kh_ekiny.svg"));
    assert_labelled_axes(&svg, "scan", (1, 1), &[0]);
    let texts = texts(&svg);
    assert!(
        !texts.iter().any(|t| t.text.contains("Athena")),
        "a legend claims an absent reference: {texts:?}"
    );
    std::fs::remove_dir_all(dir).ok();
}
