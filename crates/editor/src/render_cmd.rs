//! `sinew render`: load a scene, pose it from its animation, give its skins their weights,
//! render it with the chosen method (one image or a numbered sequence), write the image and side
//! outputs.

pub(crate) mod animation;
pub(crate) mod shared;

use crate::backend::{self, Backend};
use animation::{FrameRange, pose};
use anyhow::{Context, Result};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use sinew_core::deform::SharedWeights;
use sinew_core::hull::MAX_HULL_RESOLUTION;
use sinew_core::image::heatmap;
use sinew_core::scene::{HULL_RESOLUTION_RANGE, Scene, check_resolution};
use sinew_core::trace::RenderControl;
use sinew_core::trace::antialias::{Antialiased, DEFAULT_SAMPLES, MAX_SAMPLES};
use sinew_core::trace::method::{CurveOptions, MAX_SUBDIVISION_LEVELS, Method};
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
    /// Where to write the image (PNG; default render.png), or with --frames the folder the
    /// numbered frames go to.
    #[arg(long)]
    out: Option<PathBuf>,
    /// The animation clip to pose the scene from (default: each skin's first clip).
    #[arg(long)]
    clip: Option<String>,
    /// Pose the scene at frame N of its animation: time N / the scene's render.frame_rate.
    #[arg(long, conflicts_with_all = ["time", "frames"])]
    frame: Option<u32>,
    /// Pose the scene at T seconds into its animation.
    #[arg(long, conflicts_with = "frames", allow_negative_numbers = true)]
    time: Option<f32>,
    /// Render frames A..B (both included) to --out DIR/frame_0000.png, frame_0001.png, …
    #[arg(long, value_name = "A..B")]
    frames: Option<String>,
    /// Image width in pixels (overrides the scene's).
    #[arg(long)]
    width: Option<u32>,
    /// Image height in pixels (overrides the scene's).
    #[arg(long)]
    height: Option<u32>,
    /// How to draw the (deformed) shape.
    #[arg(long, value_enum, default_value = "auto")]
    method: MethodName,
    /// Where to render: `gpu`, `cpu`, or `auto` (the GPU when a hardware adapter exists and the
    /// method runs there; a software adapter such as llvmpipe is slower than the CPU path).
    #[arg(long, value_enum, default_value = "auto")]
    backend: Backend,
    /// Step scale of `small-step`, in (0, 1].
    #[arg(long, default_value_t = 0.25)]
    step_scale: f32,
    /// Grid cells along the longest axis for `mesh` (1 to 256).
    #[arg(long, default_value_t = 128,
          value_parser = clap::value_parser!(u32).range(1..=i64::from(MAX_HULL_RESOLUTION)))]
    mesh_res: u32,
    /// Grid cells along the longest axis of the hull the curved methods start from, 4 to 256
    /// (default: the scene's render.hull_resolution, else chosen from the shape's deformation,
    /// 32 to 128: see docs/hull.md).
    #[arg(long, value_parser = clap::value_parser!(u32).range(
        i64::from(*HULL_RESOLUTION_RANGE.start())..=i64::from(*HULL_RESOLUTION_RANGE.end())))]
    hull_res: Option<u32>,
    /// Subdivide hull triangles whose start-point error exceeds this many pixels (0: never, the
    /// default: the Newton start refinement removes that error; see docs/nlst.md).
    #[arg(long, default_value_t = CurveOptions::default().subdivision_px)]
    subdiv_px: f32,
    /// Most hull subdivision levels (each splits a triangle into up to four; at most 6).
    #[arg(long, default_value_t = CurveOptions::default().subdivision_levels,
          value_parser = clap::value_parser!(u32).range(0..=i64::from(MAX_SUBDIVISION_LEVELS)))]
    subdiv_levels: u32,
    /// Turn off the Newton refinement of the start points of nlst and nlst-plus (on by default).
    #[arg(long)]
    no_newton_start: bool,
    /// Runge–Kutta tolerance of `nlst`, as a fraction of the hit distance.
    #[arg(long)]
    rk_tol: Option<f32>,
    /// Antialiasing: K×K samples per pixel where a pixel's samples disagree (silhouettes, shadow
    /// and occlusion edges), 1 to 4; 1 turns it off. Depth, --stats, --heatmap and --error-map
    /// stay per pixel centre. Costs about K² times the evaluations of a plain render; fewer samples
    /// are taken where K times the size would pass 8192 pixels a side.
    #[arg(long, value_name = "K", default_value_t = DEFAULT_SAMPLES,
          value_parser = clap::value_parser!(u32).range(1..=i64::from(MAX_SAMPLES)))]
    antialias: u32,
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
            MethodName::Auto if crate::drawn::moves_nothing(scene) => Method::Undeformed,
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

    fn curve_options(&self, scene: &Scene) -> CurveOptions {
        let scene_options = CurveOptions::for_scene(scene);
        let options = CurveOptions {
            subdivision_px: self.subdiv_px.max(0.0),
            subdivision_levels: self.subdiv_levels,
            ..scene_options
        };
        match self.hull_res {
            Some(resolution) => options.with_hull_resolution(resolution),
            None => options,
        }
    }
}

/// A progress bar over `len` steps that stays hidden for the first second.
fn delayed_bar(len: u64, template: &str) -> ProgressBar {
    let bar = ProgressBar::with_draw_target(Some(len), ProgressDrawTarget::hidden());
    bar.set_style(
        ProgressStyle::with_template(template)
            .expect("the progress template is valid")
            .progress_chars("=> "),
    );
    bar
}

/// The weight fields of the scene's skins, from the cache or computed (with a progress bar when
/// that takes over a second). `export-mesh` uses it too.
pub(crate) fn weights(scene: &Scene, file: &str) -> Result<Vec<SharedWeights>> {
    let bar = delayed_bar(
        1000,
        "{spinner} skinning weights [{bar:40}] {percent} %, {eta} left",
    );
    let start = Instant::now();
    let mut shown = false;
    let weights = crate::drawn::weights(scene, &mut |f| {
        if !shown && start.elapsed() > Duration::from_secs(1) {
            shown = true;
            bar.set_draw_target(ProgressDrawTarget::stderr());
        }
        bar.set_position((f.clamp(0.0, 1.0) * 1000.0) as u64);
    })
    .with_context(|| file.to_string())?;
    bar.finish_and_clear();
    Ok(weights)
}

/// Runs `sinew render`.
pub fn run(args: &RenderArgs) -> Result<()> {
    let (mut scene, file) = match &args.scene {
        Some(path) => (Scene::load(path)?, path.display().to_string()),
        None => (Scene::default_scene(), "<embedded default>".to_owned()),
    };
    if let Some(w) = args.width {
        scene.render.width = w;
    }
    if let Some(h) = args.height {
        scene.render.height = h;
    }
    check_resolution(&FieldPath::root(), scene.render.width, scene.render.height)
        .map_err(|e| anyhow::anyhow!("--{e}"))?;
    if let Some(range) = &args.frames {
        let range = FrameRange::parse(range)?;
        return run_frames(args, scene, &file, range);
    }
    let time = match (args.frame, args.time) {
        (Some(frame), _) => Some(scene.render.frame_time(frame)),
        (None, Some(time)) => Some(time),
        (None, None) => args.clip.as_ref().map(|_| 0.0),
    };
    // The method first, on the posed scene; then the weights of what it draws.
    let (scene, method) = shared::posed(&scene, &file, args.clip.as_deref(), time, &|s| {
        args.method(s)
    })?;
    let weights = weights(&scene, &file)?;
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("render.png"));
    let outputs: Vec<(&str, &Path)> = [
        ("--out", Some(out.as_path())),
        ("--depth", args.depth.as_deref()),
        ("--stats", args.stats.as_deref()),
        ("--heatmap", args.heatmap.as_deref()),
        ("--error-map", args.error_map.as_deref()),
    ]
    .into_iter()
    .filter_map(|(flag, path)| path.map(|p| (flag, p)))
    .collect();
    let inputs: Vec<(&str, &Path)> = args
        .scene
        .as_deref()
        .map(|p| ("the scene", p))
        .into_iter()
        .collect();
    crate::outputs::check_distinct(&inputs, &outputs)?;
    for path in [
        Some(out.as_path()),
        args.heatmap.as_deref(),
        args.error_map.as_deref(),
    ]
    .into_iter()
    .flatten()
    {
        crate::outputs::check_png_path(path)?;
    }

    let rows = backend::still_rows(scene.render.width, scene.render.height, args.antialias);
    let bar = delayed_bar(
        rows as u64,
        "{spinner} rendering [{bar:40}] {pos}/{len} rows, {eta} left",
    );
    let context = backend::open(args.backend, method)?;
    let renderer = context.as_ref().map(backend::renderer).transpose()?;
    let start = Instant::now();
    let shown = AtomicBool::new(false);
    let progress = |done: u32| {
        // Only renders that take longer than a second show a bar.
        if start.elapsed() > Duration::from_secs(1) && !shown.swap(true, Ordering::Relaxed) {
            bar.set_draw_target(ProgressDrawTarget::stderr());
        }
        bar.set_position(done as u64);
    };
    let curve = args.curve_options(&scene);
    let result = backend::render_still(
        renderer.as_ref(),
        &scene,
        method,
        &curve,
        &weights,
        args.antialias,
        &RenderControl::new(&progress),
    )
    .with_context(|| format!("{file}: could not render with method {}", method.name()))?;
    let wall_ms = start.elapsed().as_secs_f64() * 1e3;
    bar.finish_and_clear();

    let mut result = result;
    if args.debug_failures {
        result.render.render.mark_failures();
    }
    shared::write_still(&out, &result)?;
    let image = &result.render.render;
    if let Some(path) = &args.depth {
        crate::outputs::write_file(path, &image.depth_pfm())?;
    }
    if let Some(path) = &args.stats {
        let adapter = renderer.as_ref().map(|r| r.adapter_name());
        let json = stats_json(&result, wall_ms, adapter.as_deref())?;
        crate::outputs::write_file(path, json.as_bytes())?;
    }
    if let Some(path) = &args.heatmap {
        let (w, h, rgb) = heatmap::draw(image.width, image.height, &image.evals);
        crate::outputs::write_png(path, w, h, &rgb)?;
    }
    if let Some(path) = &args.error_map {
        let errors = result.render.start_error.as_ref().with_context(|| {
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
        crate::outputs::write_png(path, w, h, &rgb)?;
    }
    if let Some(reason) = &result.skipped {
        eprintln!("not antialiased: {reason} (`--antialias 1` leaves the samples out)");
    }
    eprintln!(
        "wrote {} ({}x{}, {}, {:.0} ms)",
        out.display(),
        image.width,
        image.height,
        method.name(),
        wall_ms
    );
    Ok(())
}

/// `--frames A..B`: one posed render per frame into the `--out` folder, weights computed once.
fn run_frames(args: &RenderArgs, scene: Scene, file: &str, range: FrameRange) -> Result<()> {
    let dir = args
        .out
        .as_ref()
        .context("--frames needs --out DIR/, the folder the numbered frames go to")?;
    let single = [
        ("--depth", args.depth.is_some()),
        ("--stats", args.stats.is_some()),
        ("--heatmap", args.heatmap.is_some()),
        ("--error-map", args.error_map.is_some()),
    ];
    if let Some((flag, _)) = single.iter().find(|(_, set)| *set) {
        anyhow::bail!("{flag} writes one file and cannot be used with --frames");
    }
    // Check the clip before computing weights, so a typo fails at once.
    pose(&mut scene.clone(), file, args.clip.as_deref(), 0.0)?;
    let weights = weights(&scene, file)?;
    let context = backend::open(args.backend, args.method(&scene)?)?;
    let renderer = context.as_ref().map(backend::renderer).transpose()?;
    let curve = args.curve_options(&scene);
    let bar = ProgressBar::new(range.len());
    bar.set_style(
        ProgressStyle::with_template("{spinner} frames [{bar:40}] {pos}/{len}, {eta} left")
            .expect("the progress template is valid")
            .progress_chars("=> "),
    );
    let start = Instant::now();
    let mut render = |posed: &Scene, method: Method| -> Result<Antialiased> {
        let mut still = backend::render_still(
            renderer.as_ref(),
            posed,
            method,
            &curve,
            &weights,
            args.antialias,
            &RenderControl::silent(),
        )?;
        if args.debug_failures {
            still.render.render.mark_failures();
        }
        if let Some(reason) = &still.skipped {
            bar.suspend(|| eprintln!("a frame is not antialiased: {reason}"));
        }
        Ok(still)
    };
    shared::write_frames(
        &scene,
        file,
        args.clip.as_deref(),
        range,
        dir,
        &|s| args.method(s),
        &mut render,
        &mut |_| {
            bar.inc(1);
            true
        },
    )?;
    bar.finish_and_clear();
    eprintln!(
        "wrote {} to {} ({:.1} s)",
        crate::counted::counted(range.len(), "frame", "frames"),
        dir.display(),
        start.elapsed().as_secs_f64()
    );
    Ok(())
}

/// The `--stats` JSON: the render's summary (per pixel centre) plus what the method cost beyond
/// S evaluations, what antialiasing added, and where it ran (`backend`, and the GPU `adapter`'s
/// name when it ran there; the counts then come back from the GPU).
fn stats_json(still: &Antialiased, wall_ms: f64, adapter: Option<&str>) -> Result<String> {
    let result = &still.render;
    let stats = result.render.stats(result.method.name(), wall_ms);
    let mut value = serde_json::to_value(&stats).context("could not encode the statistics")?;
    let extra = serde_json::json!({
        "deformer_evals_total": result.deformer_evals_total,
        "deformer_evals_per_pixel_mean":
            result.deformer_evals_total as f64 / (stats.width as f64 * stats.height as f64),
        "hull_triangles": result.triangles,
        "hull_triangles_before_subdivision": result.triangles_before_subdivision,
        "inverse_failures": result.inverse_failures,
        "fold_over_pixels": result.fold_over_pixels,
        "antialias_samples": still.samples,
        "antialias_resolved_pixels": still.resolved_pixels,
        "antialias_sample_evals_total": still.sample_evals_total,
        "backend": if adapter.is_some() { "gpu" } else { "cpu" },
        "adapter": adapter,
    });
    if let (Some(map), serde_json::Value::Object(extra)) = (value.as_object_mut(), extra) {
        map.extend(extra);
    }
    serde_json::to_string_pretty(&value).context("could not encode the statistics")
}
