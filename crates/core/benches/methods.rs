//! Cost of each rendering method on the deformed benchmark scenes: criterion times each method
//! at 128×128, and before timing the bench prints S evaluations per pixel for every method and
//! the ratio of `nlst` to plain sphere tracing of the same undeformed shape — both from the
//! bounding box (`undeformed`) and from the same hull (`nlst` under the identity), which isolates
//! what following curved rays costs.

use criterion::{Criterion, criterion_group, criterion_main};
use sinew_core::scene::Scene;
use sinew_core::trace::method::{CurveOptions, Method, MethodRender, render_scene};
use sinew_core::trace::nlst::NlstSettings;
use std::path::Path;
use std::time::Duration;

const SCENES: [&str; 4] = ["twisted-bar", "bent-bar", "creature-grab", "creature-ffd"];
const SIZE: u32 = 128;

fn load(name: &str) -> Scene {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../assets/deformed")
        .join(format!("{name}.ron"));
    let mut scene = Scene::load(&path).unwrap_or_else(|e| panic!("{e}"));
    scene.render.width = SIZE;
    scene.render.height = SIZE;
    scene
}

fn methods() -> [Method; 6] {
    [
        Method::Undeformed,
        Method::Naive,
        Method::SmallStep { step_scale: 0.25 },
        Method::Mesh { resolution: 128 },
        Method::Nlst(NlstSettings::default()),
        Method::Nlst(NlstSettings::plus()),
    ]
}

fn run(scene: &Scene, method: Method) -> MethodRender {
    render_scene(scene, method, &CurveOptions::default(), &[], &|_| {})
        .unwrap_or_else(|e| panic!("{}: {e}", method.name()))
}

fn evals_per_pixel(r: &MethodRender) -> f64 {
    r.render.stats("", 0.0).sdf_evals_per_pixel_mean
}

fn report() {
    println!("S evaluations per pixel at {SIZE}x{SIZE} (deformer evaluations per pixel):");
    for name in SCENES {
        let scene = load(name);
        let mut line = format!("  {name:14}");
        let mut nlst = 0.0;
        let mut floor = 0.0;
        for method in methods() {
            let r = run(&scene, method);
            let e = evals_per_pixel(&r);
            let d = r.deformer_evals_total as f64 / f64::from(SIZE * SIZE);
            line += &format!("  {} {e:.2} ({d:.1})", method.name());
            match method {
                Method::Undeformed => floor = e,
                Method::Nlst(s) if !s.drift_correction => nlst = e,
                _ => {}
            }
        }
        let identity = Scene {
            deformers: Vec::new(),
            ..scene.clone()
        };
        let from_hull = evals_per_pixel(&run(&identity, Method::Nlst(NlstSettings::default())));
        println!("{line}");
        println!(
            "  {name:14}  nlst / undeformed = {:.2}; nlst / (same shape traced from its hull) = {:.2}",
            nlst / floor,
            nlst / from_hull
        );
    }
}

fn bench(c: &mut Criterion) {
    report();
    for name in SCENES {
        let scene = load(name);
        let mut group = c.benchmark_group(name);
        group
            .sample_size(10)
            .measurement_time(Duration::from_secs(3))
            .warm_up_time(Duration::from_millis(500));
        for method in [
            Method::Undeformed,
            Method::Mesh { resolution: 128 },
            Method::Nlst(NlstSettings::default()),
        ] {
            group.bench_function(method.name(), |b| b.iter(|| run(&scene, method)));
        }
        group.finish();
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
