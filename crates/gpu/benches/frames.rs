//! Frame times of the GPU renderer against the CPU reference in the same run, for the default
//! creature undeformed and under each deformer kind, at 512×512 and 1920×1080.
//!
//! Each criterion sample is a whole `render` call after a parameter change: hull built on the CPU
//! (and subdivided), uploaded, rasterized, traced and shaded, pixels read back — the time from a
//! gizmo drag to the new frame. Before timing, the bench prints the split of one GPU frame into
//! hull time (CPU) and GPU time (submit to pixels back), with the adapter's name.
//!
//! `cargo bench -p sinew-gpu --bench frames -- 512` runs the 512×512 group only; the 1080p
//! group is slow on a software adapter.

use criterion::{Criterion, criterion_group, criterion_main};
use glam::Vec3;
use sinew_core::deform::{Bend, Deformer, Twist};
use sinew_core::scene::Scene;
use sinew_core::trace::method::{CurveOptions, Method, render_scene};
use sinew_core::trace::nlst::NlstSettings;
use sinew_gpu::{GpuContext, GpuMethod, GpuRenderer};
use std::path::Path;
use std::time::Duration;

fn asset(name: &str) -> Scene {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../assets/deformed")
        .join(format!("{name}.ron"));
    Scene::load(&path).unwrap_or_else(|e| panic!("{e}"))
}

/// The default creature with one deformer of each kind (skins excepted: their weights are
/// computed per scene by the rigging code, and the skinned arm has its own parity test).
fn scenes() -> Vec<(&'static str, Scene)> {
    let creature = Scene::default_scene();
    let mut twisted = creature.clone();
    twisted.deformers = vec![Deformer::Twist(Twist {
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
    vec![
        ("undeformed", creature),
        ("twist", twisted),
        ("bend", bent),
        ("kelvinlet", asset("creature-grab")),
        ("ffd", asset("creature-ffd")),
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
    for (name, mut scene) in scenes() {
        scene.render.width = width;
        scene.render.height = height;
        let (method, gpu_method) = if scene.deformers.is_empty() {
            (Method::Undeformed, GpuMethod::Undeformed)
        } else {
            let s = NlstSettings::default();
            (Method::Nlst(s), GpuMethod::Nlst(s))
        };
        let frame = renderer
            .render(&scene, gpu_method, &curve, &[])
            .unwrap_or_else(|e| panic!("{name}: {e}"));
        println!(
            "{name} {width}x{height}: hull {:.1} ms (CPU), GPU {:.1} ms, {} hull triangles ({adapter})",
            frame.hull_time.as_secs_f64() * 1e3,
            frame.gpu_time.as_secs_f64() * 1e3,
            frame.triangles
        );
        group.bench_function(format!("{name}/gpu"), |b| {
            b.iter(|| renderer.render(&scene, gpu_method, &curve, &[]).unwrap())
        });
        group.bench_function(format!("{name}/cpu"), |b| {
            b.iter(|| render_scene(&scene, method, &curve, &[], &|_| {}).unwrap())
        });
    }
    group.finish();
}

fn frames_512(c: &mut Criterion) {
    bench(c, 512, 512);
}

fn frames_1080p(c: &mut Criterion) {
    bench(c, 1920, 1080);
}

criterion_group!(benches, frames_512, frames_1080p);
criterion_main!(benches);
