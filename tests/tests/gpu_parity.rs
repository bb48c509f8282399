//! The GPU renderer against the CPU reference on the benchmark scenes of the NLST issue.
//!
//! Bar (from the GPU issue): at 128×128, GPU `nlst` against CPU `nlst`: pixels whose hit/miss
//! differs ≤ 0.2 %, depth difference p99 ≤ 0.05 % of the scene diagonal on common hits, and S
//! evaluations per pixel within 5 % on average. Both sides trace the same hull (built once, on the
//! CPU, by `HullStages::curved`), with the same settings as the accuracy tests (hit threshold 0.005 pixel
//! footprints, 1024 iterations).
//!
//! These tests need an adapter and FAIL without one (the error says what to install); they never
//! skip. `scripts/test` installs Mesa's software Vulkan.

use sinew_core::deform::SharedWeights;
use sinew_core::image::metrics::accuracy_against;
use sinew_core::scene::Scene;
use sinew_core::trace::method::{CurveOptions, Method, render_scene};
use sinew_core::trace::nlst::NlstSettings;
use sinew_gpu::{GpuContext, GpuRenderer};
use std::path::Path;
use std::sync::{Mutex, MutexGuard, OnceLock};

const SIZE: u32 = 128;

fn context() -> GpuContext {
    GpuContext::new().unwrap_or_else(|e| panic!("{e}"))
}

/// Serializes the GPU work of this binary's tests. Measured on lavapipe: the twelve tests take
/// 46 s one after another (each alone, set-up included) but 175 s run two at a time, as the
/// software rasterizer's threads and the CPU reference's contend for two cores.
fn gpu_lock() -> MutexGuard<'static, ()> {
    static LOCK: Mutex<()> = Mutex::new(());
    // A failed test poisons the lock; the others still run.
    LOCK.lock().unwrap_or_else(|poisoned| poisoned.into_inner())
}

/// The renderer every parity test shares, built once per binary (its six pipelines take ~2.5 s
/// on lavapipe, longer than most frames here), held with [`gpu_lock`]. Tests that count
/// pipelines build their own.
fn shared_renderer() -> (MutexGuard<'static, ()>, &'static GpuRenderer<'static>) {
    static CONTEXT: OnceLock<GpuContext> = OnceLock::new();
    static RENDERER: OnceLock<GpuRenderer<'static>> = OnceLock::new();
    let lock = gpu_lock();
    let renderer = RENDERER.get_or_init(|| {
        GpuRenderer::new(CONTEXT.get_or_init(context)).unwrap_or_else(|e| panic!("{e}"))
    });
    (lock, renderer)
}

fn load(name: &str) -> Scene {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../assets/deformed")
        .join(format!("{name}.ron"));
    let mut scene = Scene::load(&path).unwrap_or_else(|e| panic!("{e}"));
    scene.render.width = SIZE;
    scene.render.height = SIZE;
    scene.render.hit_threshold = 0.005;
    scene.render.max_iterations = 1024;
    scene
}

/// The parity figures of one scene.
struct Parity {
    mismatch: f64,
    p99: f64,
    evals_ratio: f64,
    psnr_db: f64,
}

fn parity(renderer: &GpuRenderer<'_>, name: &str, method: Method) -> Parity {
    parity_of(
        renderer,
        name,
        &load(name),
        &sinew_eval::weights_for(name),
        method,
    )
}

fn parity_of(
    renderer: &GpuRenderer<'_>,
    name: &str,
    scene: &Scene,
    weights: &[SharedWeights],
    method: Method,
) -> Parity {
    let curve = CurveOptions::default();
    let cpu = render_scene(scene, method, &curve, weights, &|_| {})
        .unwrap_or_else(|e| panic!("{name} on the CPU: {e}"));
    let gpu = renderer
        .render(scene, method, &curve, weights)
        .unwrap_or_else(|e| panic!("{name} on the GPU: {e}"));
    let diagonal = scene.compile().unwrap().bounds.size().length() as f64;
    let score = accuracy_against(diagonal, &gpu.render, &cpu.render);
    let mean = |evals: &[u32]| evals.iter().map(|&e| e as f64).sum::<f64>() / evals.len() as f64;
    let parity = Parity {
        mismatch: score.mismatch_pct / 100.0,
        p99: score.depth_p99_rel,
        evals_ratio: mean(&gpu.render.evals) / mean(&cpu.render.evals),
        psnr_db: score.psnr_db,
    };
    println!(
        "{name} ({}): mismatch {:.4} %, depth p99 {:.5} % of the diagonal, S evals GPU/CPU {:.4}, PSNR {:.1} dB",
        method.name(),
        100.0 * parity.mismatch,
        100.0 * parity.p99,
        parity.evals_ratio,
        score.psnr_db
    );
    parity
}

/// Colour bar for scenes whose shadow rays take the same path on both sides: 60 dB (an RMS
/// difference of 0.1 % of full scale). Measured 90–99 dB; a wrong shading term (a missing
/// fresnel, specular or occlusion factor, a swapped light vector) costs far more than 30 dB.
const PSNR_DB: f64 = 60.0;

fn assert_parity(name: &str, method: Method, min_psnr_db: f64) {
    let (_gpu, renderer) = shared_renderer();
    check_parity(name, parity(renderer, name, method), min_psnr_db);
}

/// The parity bars of the module docs, and a colour bar.
fn check_parity(name: &str, p: Parity, min_psnr_db: f64) {
    assert!(
        p.mismatch <= 0.002,
        "{name}: hit/miss differs on {:.3} %",
        100.0 * p.mismatch
    );
    assert!(
        p.p99 <= 0.0005,
        "{name}: depth p99 {:.4} % of the diagonal",
        100.0 * p.p99
    );
    assert!(
        (p.evals_ratio - 1.0).abs() <= 0.05,
        "{name}: S evaluations GPU/CPU = {:.3}",
        p.evals_ratio
    );
    assert!(
        p.psnr_db >= min_psnr_db,
        "{name}: colour PSNR {:.1} dB < {min_psnr_db} dB",
        p.psnr_db
    );
}

fn nlst() -> Method {
    Method::Nlst(NlstSettings::default())
}

#[test]
fn twisted_bar_matches_the_cpu() {
    assert_parity("twisted-bar", nlst(), PSNR_DB);
}

#[test]
fn bent_bar_matches_the_cpu() {
    assert_parity("bent-bar", nlst(), PSNR_DB);
}

#[test]
fn kelvinlet_creature_matches_the_cpu() {
    assert_parity("creature-grab", nlst(), PSNR_DB);
}

#[test]
fn ffd_creature_matches_the_cpu() {
    assert_parity("creature-ffd", nlst(), PSNR_DB);
}

#[test]
fn nlst_plus_matches_the_cpu() {
    assert_parity("twisted-bar", Method::Nlst(NlstSettings::plus()), PSNR_DB);
}

#[test]
fn skinned_arm_matches_the_cpu() {
    // The GPU follows shadow rays along their curve everywhere while the CPU skips the gaps
    // between hull intervals (docs/gpu.md), so a few shadow edges differ: measured 42 dB.
    assert_parity("arm-skin", nlst(), 38.0);
}

/// The default creature's 24-joint skin (DQS) posed at walk frame 6, where grid nodes hold more
/// than four weights before pruning: when the CPU skinned with every joint's weight and the GPU
/// with each node's four largest, the depth p99 was 0.10 % of the diagonal (mismatch 0.08 %,
/// 32 dB); with both sampling the one pruned grid, 3.5e-6 of it (0.006 %, 43 dB).
#[test]
fn walking_creature_matches_the_cpu() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../assets/scenes/creature.ron");
    let mut scene = Scene::load(&path).unwrap_or_else(|e| panic!("{e}"));
    scene.render.width = SIZE;
    scene.render.height = SIZE;
    scene.render.hit_threshold = 0.005;
    scene.render.max_iterations = 1024;
    let time = scene.render.frame_time(6);
    sinew_core::rig::pose_scene(&mut scene, Some("walk"), time).unwrap();
    let cache = sinew_core::rig::default_cache_dir();
    let weights = sinew_core::rig::scene_weights(&scene, cache.as_deref(), &mut |_| {})
        .unwrap_or_else(|e| panic!("{e}"));
    let (_gpu, renderer) = shared_renderer();
    let p = parity_of(renderer, "walking creature", &scene, &weights, nlst());
    // Shadow rays cross the space between the legs, where the two sides take different paths
    // (as on the skinned arm, docs/gpu.md): measured 43 dB.
    check_parity("walking creature", p, 38.0);
}

#[test]
fn undeformed_matches_the_cpu() {
    assert_parity("creature-grab", Method::Undeformed, PSNR_DB);
}

#[test]
fn small_step_matches_the_cpu() {
    assert_parity("bent-bar", Method::SmallStep { step_scale: 0.5 }, PSNR_DB);
}

#[test]
fn a_moved_brush_rebuilds_no_pipeline() {
    let _gpu = gpu_lock();
    let context = context();
    assert_eq!(
        context.pipelines_built(),
        0,
        "a fresh context has built nothing"
    );
    let renderer = GpuRenderer::new(&context).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(
        renderer.pipelines_built(),
        2,
        "a renderer builds its two hull raster pipelines, counted where they are made"
    );
    let mut scene = load("bent-bar");
    scene.render.width = 32;
    scene.render.height = 32;
    let curve = CurveOptions::default();
    let gpu = nlst();
    let before = renderer.render(&scene, gpu, &curve, &[]).unwrap();
    let built = renderer.pipelines_built();
    assert_eq!(
        built, 5,
        "the first nlst frame builds the hull deformation, curved trace and shading passes"
    );
    // A numbers-only change: the first brush grows.
    let brush = &mut scene.brushes[0];
    brush.transform.scale *= 1.2;
    let after = renderer.render(&scene, gpu, &curve, &[]).unwrap();
    assert_eq!(
        renderer.pipelines_built(),
        built,
        "a parameter change rebuilt pipelines"
    );
    let hits = |r: &sinew_gpu::GpuRender| r.render.depth.iter().filter(|d| d.is_finite()).count();
    assert!(
        hits(&after) > hits(&before),
        "the bigger brush covers more pixels ({} → {})",
        hits(&before),
        hits(&after)
    );
}

#[test]
fn volume_matches_the_cpu() {
    let settings = sinew_core::trace::volume::VolumeSettings::default();
    assert_parity("creature-grab", Method::Volume(settings), PSNR_DB);
}

#[test]
fn the_cli_renders_on_the_gpu_and_reports_its_counts() {
    let _gpu = gpu_lock();
    let dir = std::env::temp_dir().join(format!("sinew-gpu-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let scene = Path::new(env!("CARGO_MANIFEST_DIR")).join("../assets/deformed/bent-bar.ron");
    let (out, stats) = (dir.join("bar.png"), dir.join("stats.json"));
    let arg = |p: &Path| p.to_str().unwrap().to_owned();
    sinew_editor::run([
        "sinew".to_owned(),
        "render".into(),
        arg(&scene),
        "--backend".into(),
        "gpu".into(),
        "--width".into(),
        "48".into(),
        "--height".into(),
        "32".into(),
        "--out".into(),
        arg(&out),
        "--stats".into(),
        arg(&stats),
    ])
    .unwrap_or_else(|e| panic!("{e:#}"));
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&stats).unwrap()).unwrap();
    assert_eq!(json["backend"], "gpu", "{json}");
    assert!(
        json["adapter"].as_str().is_some_and(|a| !a.is_empty()),
        "{json}"
    );
    assert_eq!(json["width"], 48, "{json}");
    assert!(json["deformer_evals_total"].as_u64().unwrap() > 0, "{json}");
    assert!(image::open(&out).unwrap().width() == 48);
    // A method the GPU does not run is a clear error with --backend gpu.
    let error = sinew_editor::run([
        "sinew".to_owned(),
        "render".into(),
        arg(&scene),
        "--backend".into(),
        "gpu".into(),
        "--method".into(),
        "mesh".into(),
        "--out".into(),
        arg(&out),
    ])
    .unwrap_err();
    assert!(format!("{error:#}").contains("CPU only"), "{error:#}");
    std::fs::remove_dir_all(&dir).ok();
}

/// Deformed-space brushes on the bent bar: a knob smoothly joined onto its bend, a ball
/// subtracted from it, and a ball far outside the hull (traced in the gap between intervals).
fn bent_bar_with_edits() -> Scene {
    use glam::Vec3;
    use sinew_core::brush::{Brush, CsgOp, Shape};
    let mut scene = load("bent-bar");
    scene.deformed_brushes = vec![
        Brush::new(Shape::Box {
            half_size: Vec3::splat(0.25),
        })
        .at(Vec3::new(-0.6, 0.4, 0.2))
        .joined(CsgOp::Union, 0.15),
        Brush::new(Shape::Sphere { radius: 0.3 })
            .at(Vec3::new(1.0, 1.4, 0.3))
            .joined(CsgOp::Subtract, 0.05),
        Brush::new(Shape::Sphere { radius: 0.4 })
            .at(Vec3::new(-1.5, 2.8, 0.0))
            .joined(CsgOp::Union, 0.0),
    ];
    scene
}

#[test]
fn deformed_space_brushes_match_the_cpu() {
    let (_gpu, renderer) = shared_renderer();
    let scene = bent_bar_with_edits();
    let curve = CurveOptions::default();
    let settings = NlstSettings::default();
    let cpu = render_scene(&scene, Method::Nlst(settings), &curve, &[], &|_| {}).unwrap();
    let gpu = renderer
        .render(&scene, Method::Nlst(settings), &curve, &[])
        .unwrap();
    let diagonal = scene.compile().unwrap().bounds.size().length() as f64;
    let score = accuracy_against(diagonal, &gpu.render, &cpu.render);
    let mean = |evals: &[u32]| evals.iter().map(|&e| e as f64).sum::<f64>() / evals.len() as f64;
    let ratio = mean(&gpu.render.evals) / mean(&cpu.render.evals);
    println!(
        "bent bar with edits: mismatch {:.4} %, depth p99 {:.5} % of the diagonal, S evals GPU/CPU {ratio:.4}, PSNR {:.1} dB",
        score.mismatch_pct,
        100.0 * score.depth_p99_rel,
        score.psnr_db
    );
    assert!(score.mismatch_pct <= 0.2, "{}", score.mismatch_pct);
    assert!(score.depth_p99_rel <= 0.0005, "{}", score.depth_p99_rel);
    // With hit refinement a ray that grazes an edit's rim may round to a hit on one backend and a
    // miss on the other (the mismatch bar above allows 0.2 %): whether its value still falls at
    // its closest approach is decided by the last bits of two nearly equal distances. One such
    // pixel of 128² alone costs about 45 dB, so the colour bar here is 40 dB, not PSNR_DB
    // (measured on lavapipe: 5 pixels, 0.03 %, 41.2 dB; before graze samples stopped counting as
    // hits, 1 pixel, 48.5 dB).
    assert!(score.psnr_db >= 40.0, "colour PSNR {:.1} dB", score.psnr_db);
    assert!((ratio - 1.0).abs() <= 0.05, "{ratio}");
    // The edits must show: the far ball is hit by some pixels, which the bar alone never is.
    let plain = renderer
        .render(&load("bent-bar"), Method::Nlst(settings), &curve, &[])
        .unwrap();
    let hits = |r: &sinew_core::image::Render| r.depth.iter().filter(|d| d.is_finite()).count();
    assert!(hits(&gpu.render) > hits(&plain.render));
}

/// The CPU and GPU tracers behind the one `Tracer` trait draw the same view from the same compiled
/// scene and hull stages: a camera orbit between frames rebuilds no undeformed or deformed hull
/// for either, and both frames agree to the parity bars.
#[test]
fn both_tracers_draw_a_live_view_from_the_same_stages() {
    use sinew_core::live::{CompiledScene, CpuTracer, HullStages, Tracer, Viewport};
    use sinew_core::trace::RenderControl;
    let (_gpu, renderer) = shared_renderer();
    let scene = load("twisted-bar");
    let compiled = CompiledScene::new(&scene, &[]).unwrap();
    let mut hulls = HullStages::new(CurveOptions::for_scene(&scene));
    let mut view = sinew_core::live::Viewport::of_scene(&scene, nlst());
    let mut gpu_tracer = renderer;
    let mut tracers: [&mut dyn Tracer; 2] = [&mut CpuTracer, &mut gpu_tracer];
    let diagonal = compiled.program.bounds.size().length() as f64;
    for orbit in [0.0f32, 15.0] {
        let turn = glam::Quat::from_rotation_y(orbit.to_radians());
        let eye = scene.camera.target + turn * (scene.camera.eye - scene.camera.target);
        view = Viewport {
            camera: sinew_core::camera::Camera { eye, ..view.camera },
            ..view
        };
        let [cpu, gpu] = tracers.each_mut().map(|tracer| {
            let rows = std::sync::atomic::AtomicU32::new(0);
            let on_rows = |done: u32| rows.store(done, std::sync::atomic::Ordering::Relaxed);
            let frame = tracer
                .trace(&compiled, &mut hulls, &view, &RenderControl::new(&on_rows))
                .unwrap_or_else(|e| panic!("{}: {e}", tracer.backend()));
            assert_eq!(
                rows.into_inner(),
                SIZE,
                "{} reported its rows",
                tracer.backend()
            );
            frame
        });
        let score = accuracy_against(diagonal, &gpu.render, &cpu.render);
        println!(
            "orbit {orbit}°: mismatch {:.4} %, depth p99 {:.5} % of the diagonal, PSNR {:.1} dB",
            score.mismatch_pct,
            100.0 * score.depth_p99_rel,
            score.psnr_db
        );
        assert!(score.mismatch_pct <= 0.2, "{}", score.mismatch_pct);
        assert!(score.depth_p99_rel <= 0.0005, "{}", score.depth_p99_rel);
        assert!(score.psnr_db >= PSNR_DB, "{}", score.psnr_db);
    }
    let builds = hulls.builds();
    assert_eq!(
        (builds.undeformed, builds.deformed),
        (1, 1),
        "four frames from one stage set: {builds:?}"
    );
}

/// The renderer runs on wgpu's GL backend too (llvmpipe through EGL here), which cannot render
/// to float formats: the hull layers rasterized there (integer targets holding f32 bits) give the
/// frame Vulkan gives, to the parity bars. Volume mode is drawn because it reads the layers in its one compute
/// pass, which compiles in ~10 s on llvmpipe where the curved trace and shading passes take
/// ~85 s cold; the curved passes share the layers and the rest of their inputs.
#[test]
fn the_gl_backend_draws_what_vulkan_draws() {
    let _gpu = gpu_lock();
    let gl = GpuContext::with_backends(sinew_gpu::wgpu::Backends::GL)
        .unwrap_or_else(|e| panic!("no GL adapter: {e}"));
    assert_eq!(gl.backend(), sinew_gpu::wgpu::Backend::Gl);
    let mut scene = load("creature-grab");
    scene.render.width = 48;
    scene.render.height = 32;
    let curve = CurveOptions::default();
    let volume = Method::Volume(sinew_core::trace::volume::VolumeSettings::default());
    let gl_frame = GpuRenderer::new(&gl)
        .and_then(|r| r.render(&scene, volume, &curve, &[]))
        .unwrap_or_else(|e| panic!("on GL ({}): {e}", gl.adapter_name()));
    drop(_gpu);
    let (_gpu, vulkan) = shared_renderer();
    let vk_frame = vulkan.render(&scene, volume, &curve, &[]).unwrap();
    // The two rasterizers may cover a silhouette pixel differently (measured: 2 of 1536).
    let differing = (gl_frame.render.evals.iter())
        .zip(&vk_frame.render.evals)
        .filter(|(a, b)| a != b)
        .count();
    assert!(
        differing * 500 <= gl_frame.render.evals.len(),
        "{differing} pixels march differently"
    );
    assert!(
        gl_frame.render.evals.iter().any(|&e| e > 0),
        "the volume was marched"
    );
    let diagonal = scene.compile().unwrap().bounds.size().length() as f64;
    let score = accuracy_against(diagonal, &gl_frame.render, &vk_frame.render);
    assert!(
        score.mismatch_pct <= 0.2 && score.depth_p99_rel <= 0.0005,
        "{score:?}"
    );
    assert!(score.psnr_db >= PSNR_DB, "{}", score.psnr_db);
}

/// GPU errors are typed: a scene that cannot be drawn (a skin without its weights) and a frame
/// larger than the device allows are told apart, and the message says what to do.
#[test]
fn gpu_errors_say_what_is_wrong() {
    use sinew_gpu::GpuError;
    let (_gpu, renderer) = shared_renderer();
    let curve = CurveOptions::default();
    let error = renderer
        .render(&load("arm-skin"), nlst(), &curve, &[])
        .unwrap_err();
    assert!(matches!(error, GpuError::Scene(_)), "{error:?}");
    let mut huge = load("creature-grab");
    huge.render.width = 16384;
    huge.render.height = 16384;
    let error = renderer
        .render(&huge, Method::Undeformed, &curve, &[])
        .unwrap_err();
    assert!(matches!(error, GpuError::DeviceLimit(_)), "{error:?}");
    assert!(error.to_string().contains("--backend cpu"), "{error}");
    let error = renderer
        .render(&load("bent-bar"), Method::GroundTruth, &curve, &[])
        .unwrap_err();
    assert!(
        matches!(error, GpuError::CpuOnly("ground-truth")),
        "{error:?}"
    );
}

/// `--antialias` on the GPU: both renders (the pixel centres and the 3×3 samples) run on the GPU
/// and are resolved by the same [`antialiased`] as on the CPU, so the still keeps the parity bars
/// (depth and counts are the pixel centres'; colours within the colour bar).
#[test]
fn antialiased_stills_match_the_cpu() {
    use sinew_core::trace::antialias::antialiased;
    type AnyError = Box<dyn std::error::Error>;
    let (_gpu, renderer) = shared_renderer();
    let mut scene = load("bent-bar");
    scene.render.width = 48;
    scene.render.height = 48;
    let (method, curve) = (nlst(), CurveOptions::default());
    // The CPU traces only the edge pixels' samples; the GPU traces them all.
    let cpu = antialiased(
        &scene,
        3,
        |s, mask| -> Result<_, AnyError> {
            let control = sinew_core::trace::RenderControl::silent();
            control.trace_only(mask.cloned());
            Ok(sinew_core::trace::method::render_scene_controlled(
                s,
                method,
                &curve,
                &[],
                &control,
            )?)
        },
        |_| false,
    )
    .unwrap();
    let gpu = antialiased(
        &scene,
        3,
        |s, _| -> Result<_, AnyError> {
            Ok(renderer
                .render(s, method, &curve, &[])?
                .into_method_render(method))
        },
        |_| false,
    )
    .unwrap();
    assert!(cpu.resolved_pixels > 0 && gpu.resolved_pixels > 0);
    let diagonal = scene.compile().unwrap().bounds.size().length() as f64;
    let score = accuracy_against(diagonal, &gpu.render.render, &cpu.render.render);
    println!(
        "antialiased bent-bar: mismatch {:.4} %, depth p99 {:.5} %, PSNR {:.1} dB, resolved {} / {} pixels",
        score.mismatch_pct,
        100.0 * score.depth_p99_rel,
        score.psnr_db,
        gpu.resolved_pixels,
        cpu.resolved_pixels
    );
    assert!(score.mismatch_pct <= 0.2, "{}", score.mismatch_pct);
    assert!(score.depth_p99_rel <= 0.0005, "{}", score.depth_p99_rel);
    assert!(score.psnr_db >= PSNR_DB, "{}", score.psnr_db);
}

/// The stress scene `name` at 64², with its authored hit threshold and iterations.
fn stress(name: &str) -> Scene {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../assets/stress")
        .join(format!("{name}.ron"));
    let mut scene = Scene::load(&path).unwrap_or_else(|e| panic!("{e}"));
    scene.render.width = 64;
    scene.render.height = 64;
    scene
}

/// Per pixel, the deformer each backend says folds space on the pixel's path
/// (`Render::fold`), for `nlst` on the stress scene `name`: (CPU, GPU).
fn folds(renderer: &GpuRenderer<'_>, name: &str) -> (Vec<Option<u32>>, Vec<Option<u32>>) {
    let scene = stress(name);
    let curve = CurveOptions::default();
    let cpu = render_scene(&scene, nlst(), &curve, &[], &|_| {})
        .unwrap_or_else(|e| panic!("{name} on the CPU: {e}"));
    let gpu = renderer
        .render(&scene, nlst(), &curve, &[])
        .unwrap_or_else(|e| panic!("{name} on the GPU: {e}"));
    (cpu.render.fold, gpu.render.fold)
}

#[test]
fn folds_are_flagged_as_on_the_cpu() {
    let (_gpu, renderer) = shared_renderer();
    for name in ["scale-fold", "ffd-fold"] {
        let (cpu, gpu) = folds(renderer, name);
        let count = |f: &[Option<u32>]| f.iter().filter(|f| f.is_some()).count();
        let differ = cpu.iter().zip(&gpu).filter(|(a, b)| a != b).count();
        println!(
            "{name}: folded pixels CPU {}, GPU {}, differing {differ}",
            count(&cpu),
            count(&gpu)
        );
        assert!(count(&cpu) > 0, "{name}: the CPU flags no fold");
        // The only deformer is the one that folds.
        assert!(cpu.iter().chain(&gpu).all(|f| matches!(f, None | Some(0))));
        // A pixel whose curve grazes the fold's edge may meet it on one side only.
        assert!(
            differ * 10 <= count(&cpu),
            "{name}: the backends differ on {differ} of {} folded pixels",
            count(&cpu)
        );
    }
    let (cpu, gpu) = folds(renderer, "ffd-shear");
    assert!(
        cpu.iter().chain(&gpu).all(Option::is_none),
        "ffd-shear folds nowhere"
    );
}
