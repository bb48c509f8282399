//! The evaluation's charts (plotters, PNG and SVG): error against cost, log–log, one panel per
//! scene, one curve per method, the Pareto front over all methods marked.

use crate::Row;
use anyhow::{Result, anyhow};
use plotters::coord::Shift;
use plotters::prelude::*;
use sinew_core::image::metrics::{BAR_MISMATCH, BAR_P99};
use std::path::Path;
use std::sync::Once;

/// DejaVu Sans (Bitstream Vera licence, see `assets/fonts/DejaVuSans-LICENSE.txt`): plotters'
/// `ab_glyph` text needs a registered font, and bundling one makes the charts the same on every
/// machine.
const FONT: &[u8] = include_bytes!("../assets/fonts/DejaVuSans.ttf");

/// Registers the bundled font as plotters' `sans-serif` (once).
pub fn register_font() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        plotters::style::register_font("sans-serif", FontStyle::Normal, FONT)
            .unwrap_or_else(|_| panic!("the bundled font is a valid TrueType font"));
    });
}

/// The methods drawn, with their colours.
const METHODS: [(&str, RGBColor); 5] = [
    ("naive", RGBColor(214, 39, 40)),
    ("small-step", RGBColor(255, 127, 14)),
    ("mesh", RGBColor(148, 103, 189)),
    ("nlst", RGBColor(31, 119, 180)),
    ("nlst-plus", RGBColor(44, 160, 44)),
];

/// Smallest value drawn on a log axis (zero errors are drawn here).
const FLOOR: f64 = 1e-6;

struct Spec {
    file: &'static str,
    x_desc: &'static str,
    y_desc: &'static str,
    x: fn(&Row) -> Option<f64>,
    y: fn(&Row) -> Option<f64>,
    /// The bar on the y axis, in its units.
    bar: f64,
    /// Draw undeformed's x as the cost floor.
    floor: bool,
}

fn p99_pct(r: &Row) -> Option<f64> {
    r.depth_p99_rel.map(|v| (v * 100.0).max(FLOOR))
}

fn mismatch_pct(r: &Row) -> Option<f64> {
    r.mismatch_pct.map(|v| v.max(1e-3))
}

/// A short tick label: integers as such, small values with two significant digits.
fn compact(v: f64) -> String {
    if v >= 1e5 || (v > 0.0 && v < 1e-3) {
        format!("{v:.0e}")
    } else if v >= 10.0 {
        format!("{v:.0}")
    } else {
        let digits = (1.0 - v.log10().floor()).max(0.0) as usize;
        format!("{v:.digits$}")
    }
}

fn positive(v: f64) -> Option<f64> {
    (v > 0.0).then_some(v)
}

/// Draws every chart into `out`, as `NAME.png` and `NAME.svg`.
pub fn draw_all(out: &Path, rows: &[Row]) -> Result<()> {
    register_font();
    let specs = [
        Spec {
            file: "error_vs_evals",
            x_desc: "S evaluations per pixel (mean)",
            y_desc: "p99 depth error (% of diagonal)",
            x: |r| positive(r.sdf_evals_mean),
            y: p99_pct,
            bar: BAR_P99 * 100.0,
            floor: true,
        },
        Spec {
            file: "error_vs_wall",
            x_desc: "CPU wall time (ms)",
            y_desc: "p99 depth error (% of diagonal)",
            x: |r| positive(r.wall_ms),
            y: p99_pct,
            bar: BAR_P99 * 100.0,
            floor: true,
        },
        Spec {
            file: "error_vs_triangles",
            x_desc: "hull / mesh triangles",
            y_desc: "p99 depth error (% of diagonal)",
            x: |r| positive(r.triangles as f64),
            y: p99_pct,
            bar: BAR_P99 * 100.0,
            floor: false,
        },
        Spec {
            file: "mismatch_vs_evals",
            x_desc: "S evaluations per pixel (mean)",
            y_desc: "hit/miss mismatch (% of pixels)",
            x: |r| positive(r.sdf_evals_mean),
            y: mismatch_pct,
            bar: BAR_MISMATCH * 100.0,
            floor: true,
        },
    ];
    let mut scenes: Vec<&str> = Vec::new();
    for r in rows {
        if !scenes.contains(&r.scene.as_str()) {
            scenes.push(&r.scene);
        }
    }
    let cols = scenes.len().clamp(1, 3);
    let grid = (scenes.len().div_ceil(cols), cols);
    let size = (520 * grid.1 as u32, 400 * grid.0 as u32);
    for spec in &specs {
        let png = out.join(format!("{}.png", spec.file));
        let root = BitMapBackend::new(&png, size).into_drawing_area();
        draw(&root, grid, &scenes, rows, spec)?;
        root.present()
            .map_err(|e| anyhow!("{}: {e}", png.display()))?;
        drop(root);
        let svg = out.join(format!("{}.svg", spec.file));
        let root = SVGBackend::new(&svg, size).into_drawing_area();
        draw(&root, grid, &scenes, rows, spec)?;
        root.present()
            .map_err(|e| anyhow!("{}: {e}", svg.display()))?;
    }
    Ok(())
}

fn draw<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    grid: (usize, usize),
    scenes: &[&str],
    rows: &[Row],
    spec: &Spec,
) -> Result<()>
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE).map_err(|e| anyhow!("{e}"))?;
    for (panel, scene) in root.split_evenly(grid).iter().zip(scenes) {
        panel_chart(panel, scene, rows, spec).map_err(|e| anyhow!("{scene}: {e}"))?;
    }
    Ok(())
}

/// The Pareto front of `points` (lower cost and lower error are better), sorted by cost.
pub fn pareto(points: &[(f64, f64)]) -> Vec<(f64, f64)> {
    let mut sorted = points.to_vec();
    sorted.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1)));
    let mut front: Vec<(f64, f64)> = Vec::new();
    for p in sorted {
        if front.last().is_none_or(|last| p.1 < last.1) {
            front.push(p);
        }
    }
    front
}

fn panel_chart<DB: DrawingBackend>(
    panel: &DrawingArea<DB, Shift>,
    scene: &str,
    rows: &[Row],
    spec: &Spec,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let rows: Vec<&Row> = rows.iter().filter(|r| r.scene == scene).collect();
    let points = |method: &str, primary_only: bool| -> Vec<(f64, f64)> {
        let mut p: Vec<(f64, f64)> = rows
            .iter()
            .filter(|r| r.method == method && (!primary_only || r.primary))
            .filter_map(|r| Some(((spec.x)(r)?, (spec.y)(r)?)))
            .collect();
        p.sort_by(|a, b| a.0.total_cmp(&b.0));
        p
    };
    let all: Vec<(f64, f64)> = METHODS.iter().flat_map(|(m, _)| points(m, false)).collect();
    let floor_x = spec
        .floor
        .then(|| rows.iter().find(|r| r.method == "undeformed"))
        .flatten()
        .and_then(|r| (spec.x)(r));
    let xs = all.iter().map(|p| p.0).chain(floor_x);
    let (x0, x1) = xs.fold((f64::MAX, f64::MIN), |(a, b), x| (a.min(x), b.max(x)));
    let ys = all.iter().map(|p| p.1).chain([spec.bar]);
    let (y0, y1) = ys.fold((f64::MAX, f64::MIN), |(a, b), y| (a.min(y), b.max(y)));
    let (x0, x1) = if x0 <= x1 {
        (x0 / 1.5, x1 * 1.5)
    } else {
        (1.0, 10.0)
    };
    let (y0, y1) = (y0 / 2.0, y1 * 2.0);

    let mut chart = ChartBuilder::on(panel)
        .caption(scene, ("sans-serif", 18))
        .margin(10)
        .x_label_area_size(40)
        .y_label_area_size(64)
        .build_cartesian_2d((x0..x1).log_scale(), (y0..y1).log_scale())?;
    chart
        .configure_mesh()
        .x_desc(spec.x_desc)
        .y_desc(spec.y_desc)
        .label_style(("sans-serif", 12))
        .axis_desc_style(("sans-serif", 13))
        .x_labels(6)
        .y_labels(6)
        .x_label_formatter(&|v| compact(*v))
        .y_label_formatter(&|v| compact(*v))
        .light_line_style(WHITE)
        .draw()?;

    let grey = RGBColor(120, 120, 120);
    chart
        .draw_series(DashedLineSeries::new(
            [(x0, spec.bar), (x1, spec.bar)],
            6,
            4,
            grey.stroke_width(1),
        ))?
        .label("accuracy bar")
        .legend(move |(x, y)| PathElement::new([(x, y), (x + 18, y)], grey));
    if let Some(fx) = floor_x {
        chart
            .draw_series(DashedLineSeries::new(
                [(fx, y0), (fx, y1)],
                2,
                3,
                BLACK.stroke_width(1),
            ))?
            .label("undeformed (floor)")
            .legend(|(x, y)| PathElement::new([(x, y), (x + 18, y)], BLACK));
    }
    for (method, color) in METHODS {
        let all = points(method, false);
        if all.is_empty() {
            continue;
        }
        let line = points(method, true);
        chart
            .draw_series(LineSeries::new(line, color.stroke_width(2)))?
            .label(method)
            .legend(move |(x, y)| PathElement::new([(x, y), (x + 18, y)], color.stroke_width(2)));
        chart.draw_series(all.iter().map(|&p| Circle::new(p, 3, color.filled())))?;
    }
    let front = pareto(&all);
    chart
        .draw_series(
            front
                .iter()
                .map(|&p| Circle::new(p, 7, BLACK.stroke_width(1))),
        )?
        .label("Pareto front")
        .legend(|(x, y)| Circle::new((x + 9, y), 5, BLACK.stroke_width(1)));
    chart
        .configure_series_labels()
        .label_font(("sans-serif", 11))
        .background_style(WHITE.mix(0.85))
        .border_style(grey)
        .position(SeriesLabelPosition::UpperRight)
        .draw()?;
    Ok(())
}
