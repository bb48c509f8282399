//! The GPU viewport (an `egui_wgpu` paint callback on the GPU renderer) driven through kittest
//! on lavapipe, forced with `ViewportChoice::Gpu` (auto picks the CPU on a software adapter):
//! it draws a deformed scene as the CPU viewport does, and edits build no pipeline, and no
//! undeformed hull where only a deformer changed.
//!
//! The paint callback records a frame when kittest renders, so these tests render each step.
//! Run through `scripts/test` (or with lavapipe set up as it does).

use egui_kittest::Harness;
use egui_kittest::kittest::Queryable;
use sinew_core::brush::Shape;
use sinew_core::deform::Deformer;
use sinew_core::scene::Scene;
use sinew_editor::app::{GpuCounters, Persisted, Project, SinewApp, ViewportChoice};
use std::time::{Duration, Instant};

/// Small, so a frame on lavapipe takes well under a second, and wide enough that the viewport's
/// toolbar (which wraps onto more rows in a narrower view) leaves the bar in sight; panels off,
/// so the viewport is most of it.
const SIZE: [f32; 2] = [360.0, 240.0];

fn twisted_bar() -> Scene {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../assets/deformed/twisted-bar.ron"
    );
    Scene::load(std::path::Path::new(path)).unwrap()
}

/// The editor on `scene` with the viewport on `choice`, rendered on kittest's wgpu device.
fn harness(scene: Scene, choice: ViewportChoice) -> Harness<'static, SinewApp> {
    harness_with(scene, choice, |_| {})
}

/// [`harness`] with `adjust` applied to the editor state it starts with.
fn harness_with(
    scene: Scene,
    choice: ViewportChoice,
    adjust: impl FnOnce(&mut Persisted),
) -> Harness<'static, SinewApp> {
    let mut persisted = Persisted::default();
    persisted.panels.outliner = false;
    persisted.panels.properties = false;
    // The ground grid is composited by the CPU worker only; off, the two images compare.
    persisted.overlays.grid = false;
    adjust(&mut persisted);
    let project = Project::new(scene);
    Harness::builder()
        .with_size(SIZE)
        .with_max_steps(64)
        .wgpu()
        .with_render_cursor(false)
        .build_eframe(move |cc| SinewApp::with_backend(cc, project, persisted, choice))
}

/// Steps and renders until the viewport shows the full-resolution frame of the newest request
/// (a cold Mesa shader cache compiles the GPU pipelines for about a minute first); returns the
/// last image.
/// Renders `h` on its wgpu device. kittest waits at most 10 s for a frame's submission; with a
/// cold Mesa shader cache lavapipe compiles the GPU viewport's shaders while it runs the first
/// frames that use them (about 40 s each), so a timed-out wait is waited out by rendering again
/// (the submission keeps running), for up to 5 minutes.
fn render(h: &mut Harness<'_, SinewApp>) -> image::RgbaImage {
    let start = Instant::now();
    loop {
        match h.render() {
            Ok(image) => return image,
            Err(e) if e.contains("timed out") && start.elapsed() < Duration::from_secs(300) => {}
            Err(e) => panic!("kittest renders on wgpu: {e}"),
        }
    }
}

fn render_until_refined(h: &mut Harness<'_, SinewApp>) -> image::RgbaImage {
    let start = Instant::now();
    // kittest waits at most 10 s for a frame's submission; the renderer's warm-up frames hold
    // the shared queue far longer with a cold shader cache, so no frame is rendered before the
    // warm-up is done.
    while !h.state().gpu_viewport_started() {
        assert!(
            start.elapsed() < Duration::from_secs(300),
            "the GPU viewport's renderer did not start within 5 minutes"
        );
        h.step();
        std::thread::sleep(Duration::from_millis(100));
    }
    loop {
        h.step();
        let image = render(h);
        if h.state_mut().wait_for_full_render(Duration::ZERO) {
            // One more frame paints what the last one recorded, with its status.
            h.step();
            return render(h);
        }
        drop(image);
        assert!(
            start.elapsed() < Duration::from_secs(240),
            "no full-resolution GPU frame within 4 minutes; status: {:?}",
            h.state().state().notice
        );
    }
}

fn counters(h: &Harness<'_, SinewApp>) -> GpuCounters {
    h.state()
        .gpu_counters()
        .expect("the GPU viewport's renderer is in the callback resources")
}

/// The viewport's part of `image`: below the menu bar, above the status bar.
fn viewport_pixels(image: &image::RgbaImage) -> Vec<[u8; 4]> {
    let (w, h) = image.dimensions();
    (30..h - 30)
        .flat_map(|y| (0..w).map(move |x| (x, y)))
        .map(|(x, y)| image.get_pixel(x, y).0)
        .collect()
}

#[test]
fn the_gpu_viewport_draws_a_deformed_scene_as_the_cpu_viewport_does() {
    let mut gpu = harness(twisted_bar(), ViewportChoice::Gpu);
    let gpu_image = render_until_refined(&mut gpu);
    // The status bar names the backend and the adapter (kittest panics if no label matches).
    gpu.get_by_label_contains("GPU (Vulkan): llvmpipe");
    assert_eq!(gpu.state().viewport_shown().unwrap().method, "nlst");

    let pixels = viewport_pixels(&gpu_image);
    // The bar is brown (0.7, 0.55, 0.35); the background, the overlays and the toolbar are
    // grey or blue.
    let bar = pixels
        .iter()
        .filter(|p| p[0] > p[1] && p[1] > p[2] && p[0] - p[2] > 40)
        .count();
    assert!(
        bar * 50 > pixels.len(),
        "the bar covers more than 2 % of the viewport ({bar} of {} pixels)",
        pixels.len()
    );

    let mut cpu = harness(twisted_bar(), ViewportChoice::Cpu);
    assert!(
        cpu.state_mut()
            .wait_for_full_render(Duration::from_secs(120))
    );
    cpu.run();
    let cpu_image = cpu.render().expect("kittest renders on wgpu");
    // Tolerance: both paths trace the same hull and field (the parity test finds 0 % hit/miss
    // mismatch and 90 dB on this scene at 128²); the GPU blit writes linear colour into the
    // sRGB target where the CPU image goes through an sRGB texture, one 8-bit level apart at
    // most. 12 levels allow for lavapipe's ulps in shading; 1 % of the pixels for a silhouette
    // pixel that flips, far fewer than a missing or misplaced bar would change.
    let differing = viewport_pixels(&cpu_image)
        .iter()
        .zip(&pixels)
        .filter(|(c, g)| (0..3).any(|k| c[k].abs_diff(g[k]) > 12))
        .count();
    assert!(
        differing * 100 <= pixels.len(),
        "{differing} of {} viewport pixels differ from the CPU viewport's",
        pixels.len()
    );
}

#[test]
fn parameter_edits_build_no_pipeline_and_a_deformer_edit_no_undeformed_hull() {
    let mut h = harness(twisted_bar(), ViewportChoice::Gpu);
    render_until_refined(&mut h);
    let first = counters(&h);

    // A slider step on the end cap's radius, as the properties panel makes it.
    let scene = &mut h.state_mut().project_mut().scene;
    scene.brushes[2].shape = Shape::Cylinder {
        radius: 0.42,
        half_height: 0.06,
    };
    render_until_refined(&mut h);
    let resized = counters(&h);
    assert!(resized.frames > first.frames, "the edit was drawn");
    assert_eq!(
        resized.pipelines_built, first.pipelines_built,
        "a brush edit builds no pipeline"
    );
    assert!(
        resized.hull_builds.undeformed > first.hull_builds.undeformed,
        "a brush edit rebuilds the undeformed hull (the counter counts)"
    );

    // A deformer-only step: the twist's rate.
    let scene = &mut h.state_mut().project_mut().scene;
    let Deformer::Twist(twist) = &mut scene.deformers[0] else {
        panic!("the twisted bar is twisted")
    };
    twist.rate += 0.3;
    render_until_refined(&mut h);
    let twisted = counters(&h);
    assert!(twisted.frames > resized.frames, "the edit was drawn");
    assert_eq!(
        twisted.pipelines_built, first.pipelines_built,
        "a deformer edit builds no pipeline"
    );
    assert_eq!(
        twisted.hull_builds.undeformed, resized.hull_builds.undeformed,
        "a deformer edit builds no undeformed hull"
    );
}

#[test]
fn the_gpu_viewport_shows_the_hull_and_hands_the_heatmap_to_the_cpu_worker() {
    let mut h = harness_with(twisted_bar(), ViewportChoice::Gpu, |p| {
        p.overlays.hull = true
    });
    render_until_refined(&mut h);
    // The wireframe comes from the callback's hull stages (deformed on the CPU for the overlay).
    let start = Instant::now();
    while h
        .state()
        .viewport_shown()
        .and_then(|s| s.overlay.hull.as_ref())
        .is_none()
    {
        assert!(
            start.elapsed() < Duration::from_secs(60),
            "no hull wireframe"
        );
        h.step();
        render(&mut h);
    }
    let wire = h
        .state()
        .viewport_shown()
        .unwrap()
        .overlay
        .hull
        .clone()
        .unwrap();
    assert!(wire.triangles > 100, "{} triangles", wire.triangles);
    assert_eq!(
        h.state().viewport_shown().unwrap().evals_per_pixel,
        None,
        "drawn on the GPU"
    );
    // The heatmap is coloured from per-pixel counts only the CPU worker has: it draws then.
    h.get_by_label("Overlays").click();
    h.run();
    h.get_by_label("S-evaluation heatmap").click();
    h.run();
    assert!(h.state().state().persisted.overlays.heatmap);
    assert!(h.state_mut().wait_for_full_render(Duration::from_secs(120)));
    h.run();
    let shown = h.state().viewport_shown().unwrap();
    assert!(
        shown.evals_per_pixel.is_some(),
        "the CPU worker drew the heatmap"
    );
    h.get_by_label_contains("overlay image on the CPU");
}

#[test]
fn a_gpu_device_fault_falls_back_to_the_cpu_worker_with_a_message() {
    let mut h = harness(twisted_bar(), ViewportChoice::Gpu);
    render_until_refined(&mut h);
    assert_eq!(
        h.state().viewport_shown().unwrap().evals_per_pixel,
        None,
        "on the GPU"
    );
    h.state().inject_gpu_fault();
    // The faulting frame, then the frame whose poll sees the fault and hands over.
    for _ in 0..3 {
        h.step();
        render(&mut h);
    }
    assert!(
        h.state_mut().wait_for_full_render(Duration::from_secs(120)),
        "the CPU worker draws after the fault"
    );
    h.run();
    let shown = h.state().viewport_shown().unwrap();
    assert!(shown.evals_per_pixel.is_some(), "drawn by the CPU worker");
    assert_eq!(shown.method, "nlst");
    h.get_by_label("the GPU failed (device lost: injected by a test); drawing on the CPU");
}
