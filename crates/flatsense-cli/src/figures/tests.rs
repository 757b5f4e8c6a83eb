//! The figures end to end: every entry point renders and writes its files, labels escaped,
//! degenerate inputs drawn without a panic.

use super::*;
use crate::testing::{names, unique_dir};
use std::fs;
use std::path::Path;

const PNG_SIGNATURE: [u8; 8] = [0x89, b'P', b'N', b'G', 0x0D, 0x0A, 0x1A, 0x0A];

fn bar(label: &str, mean: f64, std: f64, annotation: Option<&str>) -> Bar {
    Bar { label: label.to_owned(), mean, std, annotation: annotation.map(str::to_owned) }
}

fn letter_like_panels() -> Vec<Panel> {
    vec![
        Panel {
            title: "RMS(e_f)".to_owned(),
            y_label: "RMS(e_f) [m, rad]".to_owned(),
            bars: vec![
                bar("random", 0.52, 0.21, None),
                bar("as", 0.34, 0.08, Some("+34.6 %")),
                bar("as-fl", 0.33, 0.09, Some("+36.5 %")),
            ],
        },
        Panel {
            title: "lambda_min(P^-1(t_f))".to_owned(),
            y_label: "lambda_min [1/m^2]".to_owned(),
            bars: vec![
                bar("random", 41.0, 12.0, None),
                bar("as", 88.0, 9.5, Some("+114.6 %")),
                bar("as-fl", 86.0, 10.1, Some("+109.8 %")),
            ],
        },
        Panel {
            title: "solve time".to_owned(),
            y_label: "time [s]".to_owned(),
            bars: vec![bar("as", 2.4, 0.6, None), bar("as-fl", 0.9, 0.2, Some("+62.5 %"))],
        },
    ]
}

/// The SVG is one `<svg>` element with balanced `<text>` elements and no raw `<` in text.
fn assert_svg_like(svg: &str) {
    assert!(svg.starts_with("<svg"), "{}", &svg[..svg.len().min(80)]);
    assert!(svg.trim_end().ends_with("</svg>"));
    assert_eq!(svg.matches("<svg").count(), 1);
    assert_eq!(svg.matches("<text").count(), svg.matches("</text>").count());
    assert!(svg.matches("<text").count() > 0);
}

fn assert_png(path: &Path) {
    let bytes = fs::read(path).unwrap();
    assert!(bytes.len() > 1000, "{} bytes", bytes.len());
    assert_eq!(bytes[..8], PNG_SIGNATURE);
}

fn assert_only_files(dir: &Path, expected: &[&str]) {
    let mut expected: Vec<String> = expected.iter().map(|s| (*s).to_owned()).collect();
    expected.sort();
    assert_eq!(names(dir), expected);
}

#[test]
fn fig1_writes_svg_with_labels_and_png() {
    let dir = unique_dir("figures-fig1");
    let (svg_path, png_path) = (dir.join("fig1.svg"), dir.join("fig1.png"));
    fig1(&letter_like_panels()).unwrap().write("--out", &svg_path, &png_path).unwrap();
    let svg = fs::read_to_string(&svg_path).unwrap();
    assert_svg_like(&svg);
    for label in [
        "RMS(e_f)",
        "lambda_min(P^-1(t_f))",
        "solve time",
        "time [s]",
        "random",
        "as-fl",
        "+34.6 %",
        "+114.6 %",
        "+62.5 %",
    ] {
        assert!(svg.contains(label), "{label} missing");
    }
    // Bars in the methods' colours: as blue, as-fl orange, random grey.
    for color in ["#1F77B4", "#FF7F0E", "#7F7F7F"] {
        assert!(svg.to_uppercase().contains(color), "{color} missing");
    }
    assert_png(&png_path);
    assert_only_files(&dir, &["fig1.png", "fig1.svg"]);
    fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn fig1_escapes_labels() {
    let dir = unique_dir("figures-escape");
    let panels = vec![Panel {
        title: "a<b & c".to_owned(),
        y_label: "y".to_owned(),
        bars: vec![bar("x<y", 1.0, 0.1, Some("<1 %"))],
    }];
    fig1(&panels).unwrap().write("--out", &dir.join("f.svg"), &dir.join("f.png")).unwrap();
    let svg = fs::read_to_string(dir.join("f.svg")).unwrap();
    assert_svg_like(&svg);
    assert!(svg.contains("a&lt;b &amp; c") && svg.contains("x&lt;y") && svg.contains("&lt;1 %"));
    assert!(!svg.contains("a<b") && !svg.contains("<1 %"));
    fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn fig1_degenerate_inputs_do_not_panic() {
    let dir = unique_dir("figures-degenerate");
    let panels = vec![
        Panel { title: "empty".to_owned(), y_label: "y".to_owned(), bars: vec![] },
        Panel {
            title: "zeros".to_owned(),
            y_label: "y".to_owned(),
            bars: vec![bar("random", 0.0, 0.0, Some("0 %")), bar("as", 0.0, 0.0, None)],
        },
        Panel {
            title: "odd".to_owned(),
            y_label: "y".to_owned(),
            bars: vec![
                bar("random", f64::NAN, 1.0, Some("+1 %")),
                bar("as", f64::INFINITY, 0.0, None),
                bar("as-fl", -2.0, f64::NAN, Some("-3 %")),
                bar("unknown-method", 1e9, 1e9, None),
                bar("as-fl-corrected", 3.0, -0.5, None),
            ],
        },
    ];
    let (svg_path, png_path) = (dir.join("d.svg"), dir.join("d.png"));
    fig1(&panels).unwrap().write("--out", &svg_path, &png_path).unwrap();
    let svg = fs::read_to_string(&svg_path).unwrap();
    assert_svg_like(&svg);
    assert!(svg.contains("no data"));
    assert_eq!(svg.matches(">n/a<").count() + svg.matches(">\nn/a\n<").count(), 2, "NaN and inf means print n/a");
    assert_png(&png_path);
    assert!(fig1(&[]).is_err());
    assert_only_files(&dir, &["d.png", "d.svg"]);
    fs::remove_dir_all(&dir).unwrap();
}

fn circle(center: [f64; 2], radius: f64, phase: f64) -> Vec<[f64; 2]> {
    (0..=100)
        .map(|k| {
            let t = phase + k as f64 * 0.06;
            [center[0] + radius * t.cos(), center[1] + radius * t.sin()]
        })
        .collect()
}

#[test]
fn paths_figure_writes_svg_and_png() {
    let dir = unique_dir("figures-paths");
    let sets = vec![
        PathSet {
            method: "random".to_owned(),
            paths: (0..5).map(|i| circle([8.0, 5.0], 2.0 + i as f64, 0.0)).collect(),
        },
        PathSet { method: "as".to_owned(), paths: (0..3).map(|i| circle([6.0, 4.0], 4.0, i as f64)).collect() },
        PathSet { method: "as-fl".to_owned(), paths: vec![circle([5.0, 5.0], 3.0, 0.5)] },
    ];
    let markers = [[0.0, 0.0], [0.0, 5.0]];
    let (svg_path, png_path) = (dir.join("paths.svg"), dir.join("paths.png"));
    paths_figure(&sets, &markers, ([0.0, 15.0], [0.0, 15.0])).unwrap().write("--out", &svg_path, &png_path).unwrap();
    let svg = fs::read_to_string(&svg_path).unwrap();
    assert_svg_like(&svg);
    for label in ["random (5 paths)", "as (3 paths)", "as-fl (1 path)", "x [m]", "y [m]"] {
        assert!(svg.contains(label), "{label} missing");
    }
    // Two markers in each of the three panels.
    assert_eq!(svg.matches("<circle").count(), 6);
    assert_png(&png_path);
    assert_only_files(&dir, &["paths.png", "paths.svg"]);
    fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn paths_figure_degenerate_inputs_do_not_panic() {
    let dir = unique_dir("figures-paths-degenerate");
    let sets = vec![
        PathSet { method: "random".to_owned(), paths: vec![] },
        PathSet {
            method: "as".to_owned(),
            paths: vec![vec![], vec![[1.0, 1.0]], vec![[1.0, 1.0], [f64::NAN, 2.0], [3.0, 3.0], [4.0, 2.0]]],
        },
    ];
    let (svg_path, png_path) = (dir.join("p.svg"), dir.join("p.png"));
    // Invalid bounds fall back to the data.
    paths_figure(&sets, &[], ([5.0, 5.0], [f64::NAN, 1.0])).unwrap().write("--out", &svg_path, &png_path).unwrap();
    assert_svg_like(&fs::read_to_string(&svg_path).unwrap());
    assert_png(&png_path);
    // No data at all.
    let empty = [PathSet { method: "x".to_owned(), paths: vec![] }];
    paths_figure(&empty, &[], ([1.0, 0.0], [0.0, 0.0])).unwrap().write("--out", &svg_path, &png_path).unwrap();
    assert!(paths_figure(&[], &[], ([0.0, 1.0], [0.0, 1.0])).is_err());
    assert_only_files(&dir, &["p.png", "p.svg"]);
    fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn plan_figure_has_legend_and_dashes() {
    let dir = unique_dir("figures-plan");
    let path = dir.join("plan.svg");
    let guess: Vec<[f64; 2]> = (0..=20).map(|k| [14.0 - 0.5 * k as f64, 1.0 + 0.2 * k as f64]).collect();
    let figure =
        plan_figure(&circle([8.0, 4.0], 3.0, 0.0), &guess, &[[0.0, 0.0], [0.0, 5.0]], ([0.0, 15.0], [0.0, 15.0]))
            .unwrap();
    assert!(figure.png.is_none(), "the plan figure is SVG only");
    crate::output::commit(vec![figure.stage_svg("--svg", &path).unwrap()]).unwrap();
    let svg = fs::read_to_string(&path).unwrap();
    assert_svg_like(&svg);
    assert!(svg.contains("planned") && svg.contains("initial guess"));
    // The dashed guess is many short segments; the planned path one polyline.
    assert!(svg.matches("<polyline").count() > 10);
    assert_only_files(&dir, &["plan.svg"]);
    fs::remove_dir_all(&dir).unwrap();
}
