//! `sinew render`: load a scene, sphere-trace it on the CPU, write the image and side outputs.

use crate::heatmap;
use anyhow::{Context, Result};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use sinew_core::scene::{Scene, check_resolution};
use sinew_core::trace::{RenderJob, render};
use sinew_core::validate::FieldPath;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

/// Arguments of `sinew render`.
#[derive(clap::Args)]
pub struct RenderArgs {
    /// Scene file (RON); without one, the embedded default creature is rendered.
    scene: Option<PathBuf>,
    /// Where to write the image (PNG).
    #[arg(long, default_value = "render.png")]
    out: PathBuf,
    /// Image width in pixels (overrides the scene's).
    #[arg(long)]
    width: Option<u32>,
    /// Image height in pixels (overrides the scene's).
    #[arg(long)]
    height: Option<u32>,
    /// Also write the distance from the eye per pixel as a grayscale PFM (+inf for a miss).
    #[arg(long)]
    depth: Option<PathBuf>,
    /// Also write render statistics as JSON.
    #[arg(long)]
    stats: Option<PathBuf>,
    /// Also write SDF evaluations per pixel as a colour map with a legend (PNG).
    #[arg(long)]
    heatmap: Option<PathBuf>,
}

/// Runs `sinew render`.
pub fn run(args: &RenderArgs) -> Result<()> {
    let mut scene = match &args.scene {
        Some(path) => Scene::load(path)?,
        None => Scene::default_scene(),
    };
    if let Some(w) = args.width {
        scene.render.width = w;
    }
    if let Some(h) = args.height {
        scene.render.height = h;
    }
    check_resolution(&FieldPath::root(), scene.render.width, scene.render.height)
        .map_err(|e| anyhow::anyhow!("--{e}"))?;
    let program = scene.compile()?;
    let job = RenderJob::from_scene(&scene, &program);

    let rows = scene.render.height;
    let bar = ProgressBar::with_draw_target(Some(rows as u64), ProgressDrawTarget::hidden());
    bar.set_style(
        ProgressStyle::with_template("{spinner} rendering [{bar:40}] {pos}/{len} rows, {eta} left")
            .expect("the progress template is valid")
            .progress_chars("=> "),
    );
    let start = Instant::now();
    let shown = AtomicBool::new(false);
    let image = render(&job, &|done| {
        // Only renders that take longer than a second show a bar.
        if start.elapsed() > Duration::from_secs(1) && !shown.swap(true, Ordering::Relaxed) {
            bar.set_draw_target(ProgressDrawTarget::stderr());
        }
        bar.set_position(done as u64);
    });
    let wall_ms = start.elapsed().as_secs_f64() * 1e3;
    bar.finish_and_clear();

    write_png(&args.out, image.width, image.height, &image.to_srgb8())?;
    if let Some(path) = &args.depth {
        write_file(path, &image.depth_pfm())?;
    }
    if let Some(path) = &args.stats {
        let stats = image.stats("sphere", wall_ms);
        let json =
            serde_json::to_string_pretty(&stats).context("could not encode the statistics")?;
        write_file(path, json.as_bytes())?;
    }
    if let Some(path) = &args.heatmap {
        let (w, h, rgb) = heatmap::draw(image.width, image.height, &image.evals);
        write_png(path, w, h, &rgb)?;
    }
    eprintln!(
        "wrote {} ({}x{}, {:.0} ms)",
        args.out.display(),
        image.width,
        image.height,
        wall_ms
    );
    Ok(())
}

fn write_png(path: &Path, w: u32, h: u32, rgb: &[u8]) -> Result<()> {
    image::save_buffer(path, rgb, w, h, image::ExtendedColorType::Rgb8)
        .with_context(|| format!("could not write the image {}", path.display()))
}

fn write_file(path: &Path, bytes: &[u8]) -> Result<()> {
    std::fs::write(path, bytes).with_context(|| format!("could not write {}", path.display()))
}
