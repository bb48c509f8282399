//! What a live viewport pays per frame on the GPU backend through the live interface
//! (`GpuRenderer::render_view` over a held `CompiledScene` and `HullStages`), on the Kelvinlet
//! creature (`assets/deformed/creature-grab.ron`), each case against `plain` in the same run:
//!
//! - `plain`: a frame with every stage already built.
//! - `orbit`: the camera moves; no hull is built or deformed (subdivision for the view is off
//!   by default; on, it would be rebuilt on the CPU).
//! - `parameter change`: the Kelvinlet's centre moves; `CompiledScene::update` (constants only),
//!   and the kept undeformed hull deformed again by the GPU's hull deformation pass.
//!
//! Before timing, the bench prints each case's split of one frame into hull time (CPU) and GPU
//! time (buffers, passes and readback) and the pipelines the renderer built, which a parameter
//! change must not add to. The size comes from `SINEW_BENCH_SIZE` (default 128: on lavapipe a
//! frame takes about a second at 256²).

use criterion::{Criterion, criterion_group, criterion_main};
use glam::{Quat, Vec3};
use sinew_core::deform::Deformer;
use sinew_core::live::{CompiledScene, HullStages, Viewport};
use sinew_core::scene::Scene;
use sinew_core::trace::method::{CurveOptions, Method};
use sinew_core::trace::nlst::NlstSettings;
use sinew_gpu::{GpuContext, GpuRender, GpuRenderer};
use std::path::Path;
use std::time::Duration;

fn size() -> u32 {
    std::env::var("SINEW_BENCH_SIZE")
        .ok()
        .map(|s| s.parse().expect("SINEW_BENCH_SIZE is a number of pixels"))
        .unwrap_or(128)
}

fn creature(size: u32) -> Scene {
    let path =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/deformed/creature-grab.ron");
    let mut scene = Scene::load(&path).unwrap_or_else(|e| panic!("{e}"));
    scene.render.width = size;
    scene.render.height = size;
    scene
}

fn split(name: &str, frame: &GpuRender, renderer: &GpuRenderer) {
    let ms = |d: Duration| d.as_secs_f64() * 1e3;
    let total = ms(frame.hull_time) + ms(frame.gpu_time);
    let share = |d: Duration| 100.0 * ms(d) / total;
    println!(
        "{name}: {total:.1} ms = hull {:.2} ms on the CPU ({:.3} %) + buffers and recording {:.2} ms \
         ({:.3} %) + passes + readback {:.2} ms ({:.3} %); {} pipelines built so far",
        ms(frame.hull_time),
        share(frame.hull_time),
        ms(frame.record_time),
        share(frame.record_time),
        ms(frame.readback_time),
        share(frame.readback_time),
        renderer.pipelines_built()
    );
}

fn live(c: &mut Criterion) {
    let size = size();
    let context = GpuContext::new().unwrap_or_else(|e| panic!("{e}"));
    let renderer = GpuRenderer::new(&context).unwrap_or_else(|e| panic!("{e}"));
    let scene = creature(size);
    let method = Method::Nlst(NlstSettings::default());
    let curve = CurveOptions::for_scene(&scene);
    let mut group = c.benchmark_group(format!(
        "live frame {size}x{size} ({})",
        renderer.adapter_name()
    ));
    group.sample_size(10);
    group.measurement_time(Duration::from_secs(4));
    group.warm_up_time(Duration::from_millis(500));

    let compiled = CompiledScene::new(&scene, &[]).unwrap();
    let view = Viewport::of_scene(&scene, method);
    let mut hulls = HullStages::new(curve.clone());
    let first = renderer.render_view(&compiled, &mut hulls, &view).unwrap();
    split("first frame", &first, &renderer);
    let plain = renderer.render_view(&compiled, &mut hulls, &view).unwrap();
    split("plain", &plain, &renderer);
    group.bench_function("plain", |b| {
        b.iter(|| renderer.render_view(&compiled, &mut hulls, &view).unwrap())
    });

    let mut views = [view, view];
    let turn = Quat::from_rotation_y(10f32.to_radians());
    views[1].camera.eye = view.camera.target + turn * (view.camera.eye - view.camera.target);
    let mut hulls = HullStages::new(curve.clone());
    renderer
        .render_view(&compiled, &mut hulls, &views[0])
        .unwrap();
    let orbit = renderer
        .render_view(&compiled, &mut hulls, &views[1])
        .unwrap();
    split("orbit", &orbit, &renderer);
    let mut k = 0;
    group.bench_function("orbit", |b| {
        b.iter(|| {
            k += 1;
            renderer
                .render_view(&compiled, &mut hulls, &views[k % 2])
                .unwrap()
        })
    });
    println!("orbit: {:?} over {k} frames", hulls.builds());

    let pipelines = renderer.pipelines_built();
    let mut hulls = HullStages::new(curve);
    let mut live = CompiledScene::new(&scene, &[]).unwrap();
    let mut edited = scene.clone();
    let mut k = 0;
    let mut edit = |live: &mut CompiledScene, k: usize| {
        if let Some(Deformer::Kelvinlet(kelvinlet)) = edited.deformers.first_mut() {
            kelvinlet.centre += Vec3::new(0.0, if k.is_multiple_of(2) { 0.01 } else { -0.01 }, 0.0);
        }
        live.update(&edited, &[]).unwrap();
    };
    renderer.render_view(&live, &mut hulls, &view).unwrap();
    edit(&mut live, 1);
    let changed = renderer.render_view(&live, &mut hulls, &view).unwrap();
    split("parameter change", &changed, &renderer);
    group.bench_function("parameter change", |b| {
        b.iter(|| {
            k += 1;
            edit(&mut live, k);
            renderer.render_view(&live, &mut hulls, &view).unwrap()
        })
    });
    println!(
        "parameter change: {:?} over {k} frames; {} hull deformations on the GPU so far",
        hulls.builds(),
        renderer.hull_deformations()
    );
    assert_eq!(
        renderer.pipelines_built(),
        pipelines,
        "a parameter change built a pipeline"
    );
    group.finish();
}

criterion_group!(benches, live);
criterion_main!(benches);
