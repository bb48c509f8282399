//! `sinew render`: load a scene, render it with the chosen method, write the image and side
//! outputs.

use crate::heatmap;
use anyhow::{Context, Result};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use sinew_core::hull::HullSettings;
use sinew_core::scene::{Scene, check_resolution};
use sinew_core::trace::method::{CurveOptions, Method, MethodRender, render_scene};
use sinew_core::trace::nlst::NlstSettings;
use sinew_core::trace::volume::VolumeSettings;
use sinew_core::validate::FieldPath;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

/// The names `--method` accepts.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum MethodName {
    /// `nlst` when the scene has deformers, `undeformed` otherwise.
    Auto,
    /// Plain sphere tracing of the undeformed shape (deformers ignored).
    Undeformed,
    /// One Euler step per SDF evaluation along the curved ray.
    Naive,
    /// `naive` with each step scaled by `--step-scale`.
    SmallStep,
    /// The deformed isosurface mesh at `--mesh-res`, ray-cast.
    Mesh,
    /// Non-linear sphere tracing.
    Nlst,
    /// `nlst` with Newton start refinement and drift correction.
    NlstPlus,
    /// The slow reference the others are checked against.
    GroundTruth,
    /// Volume mode: the shape as a soft density (compressed regions denser), along curved rays.
    Volume,
}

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
    /// How to draw the (deformed) shape.
    #[arg(long, value_enum, default_value = "auto")]
    method: MethodName,
    /// Step scale of `small-step`, in (0, 1].
    #[arg(long, default_value_t = 0.25)]
    step_scale: f32,
    /// Grid cells along the longest axis for `mesh`.
    #[arg(long, default_value_t = 128)]
    mesh_res: u32,
    /// Grid cells along the longest axis of the hull the curved methods start from.
    #[arg(long, default_value_t = HullSettings::default().resolution)]
    hull_res: u32,
    /// Subdivide hull triangles whose start-point error exceeds this many pixels (0: never).
    #[arg(long, default_value_t = 1.0)]
    subdiv_px: f32,
    /// Most hull subdivision levels.
    #[arg(long, default_value_t = 4)]
    subdiv_levels: u32,
    /// Turn off the Newton refinement of the start points of nlst and nlst-plus (on by default).
    #[arg(long)]
    no_newton_start: bool,
    /// Runge–Kutta tolerance of `nlst`, as a fraction of the hit distance.
    #[arg(long)]
    rk_tol: Option<f32>,
    /// Also write the distance from the eye per pixel as a grayscale PFM (+inf for a miss).
    #[arg(long)]
    depth: Option<PathBuf>,
    /// Also write render statistics as JSON.
    #[arg(long)]
    stats: Option<PathBuf>,
    /// Also write SDF evaluations per pixel as a colour map with a legend (PNG).
    #[arg(long)]
    heatmap: Option<PathBuf>,
    /// Paint pixels whose trace failed: magenta out of iterations, orange fold-over, cyan
    /// Newton failure.
    #[arg(long)]
    debug_failures: bool,
    /// Also write the start points' linearization error E(p), in 1/100 pixel, as a colour map
    /// with a legend (PNG; curved methods only).
    #[arg(long)]
    error_map: Option<PathBuf>,
}

impl RenderArgs {
    fn method(&self, scene: &Scene) -> Result<Method> {
        let mut nlst = NlstSettings::default();
        if let Some(tol) = self.rk_tol {
            anyhow::ensure!(
                tol.is_finite() && tol > 0.0,
                "--rk-tol must be positive, found {tol}"
            );
            nlst.rk_tolerance = tol;
        }
        nlst.newton_start = !self.no_newton_start;
        let method = match self.method {
            MethodName::Auto if scene.deformers.is_empty() => Method::Undeformed,
            MethodName::Auto | MethodName::Nlst => Method::Nlst(nlst),
            MethodName::NlstPlus => Method::Nlst(NlstSettings {
                rk_tolerance: nlst.rk_tolerance,
                newton_start: nlst.newton_start,
                ..NlstSettings::plus()
            }),
            MethodName::Undeformed => Method::Undeformed,
            MethodName::Naive => Method::Naive,
            MethodName::SmallStep => {
                anyhow::ensure!(
                    self.step_scale > 0.0 && self.step_scale <= 1.0,
                    "--step-scale must be in (0, 1], found {}",
                    self.step_scale
                );
                Method::SmallStep {
                    step_scale: self.step_scale,
                }
            }
            MethodName::Mesh => Method::Mesh {
                resolution: self.mesh_res,
            },
            MethodName::GroundTruth => Method::GroundTruth,
            MethodName::Volume => Method::Volume(VolumeSettings::default()),
        };
        Ok(method)
    }

    fn curve_options(&self) -> CurveOptions {
        CurveOptions {
            hull: HullSettings {
                resolution: self.hull_res,
                ..HullSettings::default()
            },
            subdivision_px: self.subdiv_px.max(0.0),
            subdivision_levels: self.subdiv_levels,
        }
    }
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
    let method = args.method(&scene)?;

    let rows = scene.render.height;
    let bar = ProgressBar::with_draw_target(Some(rows as u64), ProgressDrawTarget::hidden());
    bar.set_style(
        ProgressStyle::with_template("{spinner} rendering [{bar:40}] {pos}/{len} rows, {eta} left")
            .expect("the progress template is valid")
            .progress_chars("=> "),
    );
    let start = Instant::now();
    let shown = AtomicBool::new(false);
    let result = render_scene(&scene, method, &args.curve_options(), &[], &|done| {
        // Only renders that take longer than a second show a bar.
        if start.elapsed() > Duration::from_secs(1) && !shown.swap(true, Ordering::Relaxed) {
            bar.set_draw_target(ProgressDrawTarget::stderr());
        }
        bar.set_position(done as u64);
    })
    .with_context(|| format!("could not render with method {}", method.name()))?;
    let wall_ms = start.elapsed().as_secs_f64() * 1e3;
    bar.finish_and_clear();

    let mut result = result;
    if args.debug_failures {
        result.render.mark_failures();
    }
    let image = &result.render;
    write_png(&args.out, image.width, image.height, &image.to_srgb8())?;
    if let Some(path) = &args.depth {
        write_file(path, &image.depth_pfm())?;
    }
    if let Some(path) = &args.stats {
        let json = stats_json(&result, wall_ms)?;
        write_file(path, json.as_bytes())?;
    }
    if let Some(path) = &args.heatmap {
        let (w, h, rgb) = heatmap::draw(image.width, image.height, &image.evals);
        write_png(path, w, h, &rgb)?;
    }
    if let Some(path) = &args.error_map {
        let errors = result.start_error.as_ref().with_context(|| {
            format!(
                "--error-map needs a curved method (nlst, nlst-plus, naive, small-step), not {}",
                method.name()
            )
        })?;
        // In hundredths of a pixel.
        let centi_px: Vec<u32> = errors
            .iter()
            .map(|e| (100.0 * e).round().min(1e6) as u32)
            .collect();
        let (w, h, rgb) = heatmap::draw(image.width, image.height, &centi_px);
        write_png(path, w, h, &rgb)?;
    }
    eprintln!(
        "wrote {} ({}x{}, {}, {:.0} ms)",
        args.out.display(),
        image.width,
        image.height,
        method.name(),
        wall_ms
    );
    Ok(())
}

/// The `--stats` JSON: the render's summary plus what the method cost beyond S evaluations.
fn stats_json(result: &MethodRender, wall_ms: f64) -> Result<String> {
    let stats = result.render.stats(result.method.name(), wall_ms);
    let mut value = serde_json::to_value(&stats).context("could not encode the statistics")?;
    let extra = serde_json::json!({
        "deformer_evals_total": result.deformer_evals_total,
        "deformer_evals_per_pixel_mean":
            result.deformer_evals_total as f64 / (stats.width as f64 * stats.height as f64),
        "hull_triangles": result.triangles,
        "hull_triangles_before_subdivision": result.triangles_before_subdivision,
        "inverse_failures": result.inverse_failures,
    });
    if let (Some(map), serde_json::Value::Object(extra)) = (value.as_object_mut(), extra) {
        map.extend(extra);
    }
    serde_json::to_string_pretty(&value).context("could not encode the statistics")
}

fn write_png(path: &Path, w: u32, h: u32, rgb: &[u8]) -> Result<()> {
    image::save_buffer(path, rgb, w, h, image::ExtendedColorType::Rgb8)
        .with_context(|| format!("could not write the image {}", path.display()))
}

fn write_file(path: &Path, bytes: &[u8]) -> Result<()> {
    std::fs::write(path, bytes).with_context(|| format!("could not write {}", path.display()))
}
