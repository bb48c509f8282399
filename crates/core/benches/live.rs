//! What a live viewport pays per frame on the CPU backend, at 256×256 on the Kelvinlet creature
//! (`assets/deformed/creature-grab.ron`), each case against `plain` in the same run:
//!
//! - `plain`: a frame with every stage already built (compiled scene, hulls): the trace alone.
//! - `orbit`: the camera moves; no hull stage is rebuilt (subdivision for the view is off by
//!   default; on, it would be the one stage an orbit rebuilds).
//! - `deformer edit`: the Kelvinlet's centre moves; the compiled scene is updated
//!   ([`CompiledScene::update`], constants only) and the hull deformed again, the undeformed
//!   hull reused.
//! - `brush edit`: a brush grows; the undeformed hull is rebuilt too.
//! - `brush drag`: a brush moves by ±1 mm with [`HullStages::set_reuse_enclosing`] on, as the
//!   editor does during a drag: the undeformed hull is kept while it provably encloses the shape.
//! - `cancel`: a 512² frame cancelled after its first rows, from the cancel to the return.
//!
//! The bench prints the hull builds each case ran, read from [`HullStages::builds`].

use criterion::{Criterion, criterion_group, criterion_main};
use glam::{Quat, Vec3};
use sinew_core::deform::Deformer;
use sinew_core::live::{CompiledScene, CpuTracer, HullStages, Tracer, Viewport};
use sinew_core::scene::Scene;
use sinew_core::trace::method::{CurveOptions, Method};
use sinew_core::trace::nlst::NlstSettings;
use sinew_core::trace::{CancelToken, RenderControl};
use std::path::Path;
use std::time::{Duration, Instant};

const SIZE: u32 = 256;

fn creature() -> Scene {
    let path =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/deformed/creature-grab.ron");
    let mut scene = Scene::load(&path).unwrap_or_else(|e| panic!("{e}"));
    scene.render.width = SIZE;
    scene.render.height = SIZE;
    scene
}

fn method() -> Method {
    Method::Nlst(NlstSettings::default())
}

fn frame(compiled: &CompiledScene, hulls: &mut HullStages, view: &Viewport) {
    CpuTracer
        .trace(compiled, hulls, view, &RenderControl::silent())
        .unwrap();
}

fn live(c: &mut Criterion) {
    let scene = creature();
    let curve = CurveOptions::for_scene(&scene);
    let mut group = c.benchmark_group(format!("live frame {SIZE}x{SIZE} (cpu)"));
    group.sample_size(10);
    group.measurement_time(Duration::from_secs(4));

    let compiled = CompiledScene::new(&scene, &[]).unwrap();
    let view = Viewport::of_scene(&scene, method());
    let mut hulls = HullStages::new(curve.clone());
    frame(&compiled, &mut hulls, &view);
    group.bench_function("plain", |b| b.iter(|| frame(&compiled, &mut hulls, &view)));
    println!("plain: {:?}", hulls.builds());

    // Orbit: alternate between two eyes 10° apart.
    let mut hulls = HullStages::new(curve.clone());
    let mut views = [view, view];
    let turn = Quat::from_rotation_y(10f32.to_radians());
    views[1].camera.eye = view.camera.target + turn * (view.camera.eye - view.camera.target);
    let mut k = 0;
    group.bench_function("orbit", |b| {
        b.iter(|| {
            k += 1;
            frame(&compiled, &mut hulls, &views[k % 2]);
        })
    });
    println!("orbit: {:?} over {k} frames", hulls.builds());

    // Deformer edit: the Kelvinlet's centre moves back and forth.
    let mut hulls = HullStages::new(curve.clone());
    let mut edited = scene.clone();
    let mut live = CompiledScene::new(&scene, &[]).unwrap();
    let mut k = 0;
    group.bench_function("deformer edit", |b| {
        b.iter(|| {
            k += 1;
            if let Some(Deformer::Kelvinlet(kelvinlet)) = edited.deformers.first_mut() {
                kelvinlet.centre += Vec3::new(0.0, if k % 2 == 0 { 0.01 } else { -0.01 }, 0.0);
            }
            live.update(&edited, &[]).unwrap();
            frame(&live, &mut hulls, &view);
        })
    });
    println!("deformer edit: {:?} over {k} frames", hulls.builds());

    // Brush edit: the first brush grows and shrinks.
    let mut hulls = HullStages::new(curve.clone());
    let mut edited = scene.clone();
    let mut live = CompiledScene::new(&scene, &[]).unwrap();
    let mut k = 0;
    group.bench_function("brush edit", |b| {
        b.iter(|| {
            k += 1;
            edited.brushes[0].transform.scale *= if k % 2 == 0 { 1.01 } else { 1.0 / 1.01 };
            live.update(&edited, &[]).unwrap();
            frame(&live, &mut hulls, &view);
        })
    });
    println!("brush edit: {:?} over {k} frames", hulls.builds());

    let mut hulls = HullStages::new(curve.clone());
    hulls.set_reuse_enclosing(true);
    let mut edited = scene.clone();
    let mut live = CompiledScene::new(&scene, &[]).unwrap();
    let mut k = 0;
    group.bench_function("brush drag", |b| {
        b.iter(|| {
            k += 1;
            edited.brushes[1].transform.translation.y += if k % 2 == 0 { 0.001 } else { -0.001 };
            live.update(&edited, &[]).unwrap();
            frame(&live, &mut hulls, &view);
        })
    });
    println!(
        "brush drag: {:?} and {} kept hulls over {k} frames",
        hulls.builds(),
        hulls.reuses()
    );
    let mut k = 0;
    let mut live = CompiledScene::new(&scene, &[]).unwrap();
    let mut edited = scene.clone();
    group.bench_function("update alone", |b| {
        b.iter(|| {
            k += 1;
            edited.brushes[1].transform.translation.y += if k % 2 == 0 { 0.001 } else { -0.001 };
            live.update(&edited, &[]).unwrap()
        })
    });
    group.finish();

    // Cancellation latency on a 512² frame, five tries.
    let mut big = scene.clone();
    big.render.width = 512;
    big.render.height = 512;
    let compiled = CompiledScene::new(&big, &[]).unwrap();
    let view = Viewport::of_scene(&big, method());
    let mut hulls = HullStages::new(curve);
    frame(&compiled, &mut hulls, &view);
    let mut latencies = Vec::new();
    for _ in 0..5 {
        let token = CancelToken::new();
        let cancelled_at = std::sync::Mutex::new(None);
        let on_rows = |done: u32| {
            if done == 8 {
                *cancelled_at.lock().unwrap() = Some(Instant::now());
                token.cancel();
            }
        };
        let control = RenderControl::new(&on_rows).cancelled_by(&token);
        let result = CpuTracer.trace(&compiled, &mut hulls, &view, &control);
        let returned = Instant::now();
        assert!(result.is_err(), "the cancelled frame returned an image");
        let at = cancelled_at.lock().unwrap().expect("cancelled");
        latencies.push(returned - at);
    }
    latencies.sort();
    println!(
        "cancel 512x512: median {:?} from the cancel to the return (of {:?})",
        latencies[2], latencies
    );
}

criterion_group!(benches, live);
criterion_main!(benches);
