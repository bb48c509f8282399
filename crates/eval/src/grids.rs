//! Image grids in the manner of the method's figures: each method's render with its S-evaluation
//! heatmap beside it, and the start points' linearization error E(p) before and after adaptive
//! subdivision and with Newton refinement.

use crate::sweep::Variant;
use anyhow::{Context, Result, anyhow};
use plotters::prelude::*;
use sinew_core::deform::SharedWeights;
use sinew_core::image::heatmap;
use sinew_core::scene::Scene;
use sinew_core::trace::method::{CurveOptions, Method, MethodRender, render_scene};
use sinew_core::trace::nlst::NlstSettings;
use std::path::Path;

/// Height of the label strip above each cell.
const LABEL_H: u32 = 20;
/// Gap between cells.
const GAP: u32 = 6;
/// Narrowest cell, so that the labels fit.
const MIN_CELL_W: u32 = 320;
/// Cells per row of the grids.
const COLS: u32 = 2;

/// Whether the methods grid shows `v` (one representative setting per method).
pub fn shows(v: &Variant) -> bool {
    match v.method {
        Method::Undeformed | Method::Naive => true,
        Method::SmallStep { step_scale } => step_scale == 0.25,
        Method::Mesh { resolution } => resolution == 64,
        Method::Nlst(_) => v.setting == "rk_tol=0.1",
        _ => false,
    }
}

/// An RGB image cell with a label.
struct Cell {
    label: String,
    width: u32,
    height: u32,
    rgb: Vec<u8>,
}

/// Places `cells` in a grid, `COLS` per row, with their labels above, and writes a PNG.
fn compose(path: &Path, cells: &[Cell]) -> Result<()> {
    crate::charts::register_font();
    let cw = cells
        .iter()
        .map(|c| c.width)
        .max()
        .unwrap_or(1)
        .max(MIN_CELL_W);
    let ch = cells.iter().map(|c| c.height).max().unwrap_or(1) + LABEL_H;
    let cols = COLS.min(cells.len().max(1) as u32);
    let rows = (cells.len() as u32).div_ceil(cols);
    let (w, h) = (cols * cw + (cols + 1) * GAP, rows * ch + (rows + 1) * GAP);
    let mut rgb = vec![255u8; (w * h * 3) as usize];
    let origin = |k: u32| (GAP + (k % cols) * (cw + GAP), GAP + (k / cols) * (ch + GAP));
    for (k, cell) in cells.iter().enumerate() {
        let (x0, y0) = origin(k as u32);
        for y in 0..cell.height {
            let src = (y * cell.width * 3) as usize;
            let dst = (((y0 + LABEL_H + y) * w + x0) * 3) as usize;
            rgb[dst..dst + (cell.width * 3) as usize]
                .copy_from_slice(&cell.rgb[src..src + (cell.width * 3) as usize]);
        }
    }
    {
        let root = BitMapBackend::with_buffer(&mut rgb, (w, h)).into_drawing_area();
        let style = ("sans-serif", 12).into_font().color(&BLACK);
        for (k, cell) in cells.iter().enumerate() {
            let (x0, y0) = origin(k as u32);
            root.draw(&Text::new(
                cell.label.clone(),
                (x0 as i32 + 2, y0 as i32 + 3),
                style.clone(),
            ))
            .map_err(|e| anyhow!("could not draw a label: {e}"))?;
        }
        root.present()
            .map_err(|e| anyhow!("could not draw the grid: {e}"))?;
    }
    image::save_buffer(path, &rgb, w, h, image::ExtendedColorType::Rgb8)
        .with_context(|| format!("could not write {}", path.display()))
}

/// The render beside its S-evaluation heatmap (legend: evaluations, 0 to the maximum).
fn render_cell(label: &str, r: &MethodRender) -> Cell {
    let image = &r.render;
    let (hw, hh, hrgb) = heatmap::draw(image.width, image.height, &image.evals);
    let w = image.width + GAP + hw;
    let mut rgb = vec![255u8; (w * hh * 3) as usize];
    let color = image.to_srgb8();
    for y in 0..image.height {
        let src = (y * image.width * 3) as usize;
        let dst = (y * w * 3) as usize;
        rgb[dst..dst + (image.width * 3) as usize]
            .copy_from_slice(&color[src..src + (image.width * 3) as usize]);
        let src = (y * hw * 3) as usize;
        let dst = ((y * w + image.width + GAP) * 3) as usize;
        rgb[dst..dst + (hw * 3) as usize].copy_from_slice(&hrgb[src..src + (hw * 3) as usize]);
    }
    let mean = image.stats("", 0.0).sdf_evals_per_pixel_mean;
    Cell {
        label: format!("{label}: {mean:.1} S/px"),
        width: w,
        height: hh,
        rgb,
    }
}

/// Writes the methods grid: render and S-evaluation heatmap of each method.
pub fn methods(path: &Path, renders: &[(String, MethodRender)]) -> Result<()> {
    let cells: Vec<Cell> = renders
        .iter()
        .map(|(label, r)| render_cell(label.trim(), r))
        .collect();
    compose(path, &cells)
}

/// Writes the start-point grid: E(p) in 1/100 pixel (as `sinew render --error-map`) for the
/// hull alone, after adaptive subdivision (at 0.1 px: at the sweep's 128×128 the default 1 px
/// threshold subdivides nothing), and after subdivision with Newton refinement. Pixels whose
/// ray missed are measured at the camera's target distance.
pub fn start_points(path: &Path, scene: &Scene, weights: &[SharedWeights]) -> Result<()> {
    let cases = [
        ("hull only", 0.0, false),
        ("subdivided (0.1 px)", 0.1, false),
        ("subdivided + Newton", 0.1, true),
    ];
    let rays = scene.camera.rays(scene.render.width, scene.render.height);
    let target_distance = (scene.camera.target - scene.camera.eye).length();
    let mut cells = Vec::new();
    for (label, px, newton) in cases {
        let curve = CurveOptions {
            subdivision_px: px,
            ..CurveOptions::default()
        };
        let method = Method::Nlst(NlstSettings {
            newton_start: newton,
            ..NlstSettings::default()
        });
        let r = render_scene(scene, method, &curve, weights, &|_| {})
            .with_context(|| format!("could not render the start points ({label})"))?;
        let errors = r
            .start_error
            .as_ref()
            .context("nlst reports its start errors")?;
        let image = &r.render;
        let centi_px: Vec<u32> = errors
            .iter()
            .zip(&image.depth)
            .map(|(e, t)| {
                let footprint =
                    rays.pixel_angle() * if t.is_finite() { *t } else { target_distance };
                (100.0 * e / footprint).round().min(1e6) as u32
            })
            .collect();
        let max = centi_px.iter().copied().max().unwrap_or(0) as f64 / 100.0;
        let (w, h, rgb) = heatmap::draw(image.width, image.height, &centi_px);
        cells.push(Cell {
            label: format!("E(p) {label}: max {max:.2} px, {} tris", r.triangles),
            width: w,
            height: h,
            rgb,
        });
    }
    compose(path, &cells)
}
