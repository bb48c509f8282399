//! Frame times of the GPU renderer against the CPU reference in the same run, for the default
//! creature undeformed and under each deformer kind (twist, bend, Kelvinlet, FFD, its own skin
//! posed by its first clip), at 512×512 and 1920×1080.
//!
//! Each criterion sample is a whole `render` call after a parameter change: hull built on the CPU
//! (and subdivided), uploaded, rasterized, traced and shaded, pixels read back — the time from a
//! gizmo drag to the new frame. Before timing, the bench prints the split of one GPU frame into
//! hull time (CPU) and GPU time (submit to pixels back), with the adapter's name.
//!
//! The sizes come from `SINEW_BENCH_SIZES` (default `512x512,1920x1080`). On a software adapter a
//! 512×512 frame takes about a minute (lavapipe runs the interpreter's divergent loops eight lanes
//! at a time), so `SINEW_BENCH_SIZES=128x128` is the size to use there.

use criterion::{Criterion, criterion_group, criterion_main};
use glam::Vec3;
use sinew_core::deform::{Bend, Deformer, SharedWeights, Twist};
use sinew_core::rig::{default_cache_dir, pose_scene, scene_weights};
use sinew_core::scene::Scene;
use sinew_core::trace::method::{CurveOptions, Method, render_scene};
use sinew_core::trace::nlst::NlstSettings;
use sinew_gpu::{GpuContext, GpuRenderer};
use std::path::Path;
use std::time::Duration;

fn asset(name: &str) -> Scene {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../assets/deformed")
        .join(format!("{name}.ron"));
    Scene::load(&path).unwrap_or_else(|e| panic!("{e}"))
}

/// The default creature undeformed and with one deformer of each kind, and the skin weights
/// each needs (bounded biharmonic weights from the on-disk cache, computed on first use).
fn scenes() -> Vec<(&'static str, Scene, Vec<SharedWeights>)> {
    let rigged = Scene::default_scene();
    let mut creature = rigged.clone();
    creature.deformers.clear();
    let mut twisted = creature.clone();
    twisted.deformers = vec![Deformer::Twist(Twist {
        id: Default::default(),
        origin: Vec3::ZERO,
        axis: Vec3::X,
        rate: 0.6,
    })];
    let mut bent = creature.clone();
    bent.deformers = vec![Deformer::Bend(Bend {
        axis: Vec3::X,
        towards: Vec3::Y,
        rate: 0.25,
        ..Bend::default()
    })];
    let mut skinned = rigged;
    pose_scene(&mut skinned, None, 0.5).unwrap_or_else(|e| panic!("posing the creature: {e}"));
    let weights = scene_weights(&skinned, default_cache_dir().as_deref(), &mut |_| {})
        .unwrap_or_else(|e| panic!("the creature's weights: {e}"));
    vec![
        ("undeformed", creature, Vec::new()),
        ("twist", twisted, Vec::new()),
        ("bend", bent, Vec::new()),
        ("kelvinlet", asset("creature-grab"), Vec::new()),
        ("ffd", asset("creature-ffd"), Vec::new()),
        ("skin", skinned, weights),
    ]
}

fn bench(c: &mut Criterion, width: u32, height: u32) {
    let context = GpuContext::new().unwrap_or_else(|e| panic!("{e}"));
    let renderer = GpuRenderer::new(&context).unwrap_or_else(|e| panic!("{e}"));
    let adapter = renderer.adapter_name();
    let curve = CurveOptions::default();
    let mut group = c.benchmark_group(format!("frame {width}x{height} ({adapter})"));
    group.sample_size(10);
    group.measurement_time(Duration::from_secs(2));
    group.warm_up_time(Duration::from_millis(200));
    for (name, mut scene, weights) in scenes() {
        scene.render.width = width;
        scene.render.height = height;
        let method = if scene.deformers.is_empty() {
            Method::Undeformed
        } else {
            Method::Nlst(NlstSettings::default())
        };
        let frame = renderer
            .render(&scene, method, &curve, &weights)
            .unwrap_or_else(|e| panic!("{name}: {e}"));
        println!(
            "{name} {width}x{height}: hull {:.1} ms (CPU), GPU {:.1} ms, {} hull triangles ({adapter})",
            frame.hull_time.as_secs_f64() * 1e3,
            frame.gpu_time.as_secs_f64() * 1e3,
            frame.triangles
        );
        group.bench_function(format!("{name}/gpu"), |b| {
            b.iter(|| renderer.render(&scene, method, &curve, &weights).unwrap())
        });
        group.bench_function(format!("{name}/cpu"), |b| {
            b.iter(|| render_scene(&scene, method, &curve, &weights, &|_| {}).unwrap())
        });
    }
    group.finish();
}

/// The frame sizes to bench, from `SINEW_BENCH_SIZES` (`WxH,WxH,…`).
fn sizes() -> Vec<(u32, u32)> {
    let spec = std::env::var("SINEW_BENCH_SIZES").unwrap_or_else(|_| "512x512,1920x1080".into());
    spec.split(',')
        .map(|item| {
            let (w, h) = item
                .trim()
                .split_once('x')
                .unwrap_or_else(|| panic!("SINEW_BENCH_SIZES: {item:?} is not WxH"));
            let parse = |v: &str| {
                v.parse::<u32>()
                    .unwrap_or_else(|_| panic!("SINEW_BENCH_SIZES: {item:?} is not WxH"))
            };
            (parse(w), parse(h))
        })
        .collect()
}

fn frames(c: &mut Criterion) {
    for (w, h) in sizes() {
        bench(c, w, h);
    }
}

criterion_group!(benches, frames);
criterion_main!(benches);
