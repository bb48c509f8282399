//! How long each GPU pass takes to build, the first time a frame needs it.
//!
//! `cargo run -p sinew-gpu --example pipeline_compile_times [vulkan|gl]`; set
//! `MESA_SHADER_CACHE_DIR` to an empty folder to time a cold start on Mesa's software drivers
//! (docs/gpu.md quotes these figures).

use sinew_core::scene::Scene;
use sinew_core::trace::method::{CurveOptions, Method};
use sinew_core::trace::nlst::NlstSettings;
use sinew_core::trace::volume::VolumeSettings;
use sinew_gpu::wgpu::Backends;
use sinew_gpu::{GpuContext, GpuRenderer};
use std::path::Path;
use std::time::Instant;

fn main() {
    let backends = match std::env::args().nth(1).as_deref() {
        Some("gl") => Backends::GL,
        _ => Backends::VULKAN,
    };
    let started = Instant::now();
    let context = GpuContext::with_backends(backends).unwrap_or_else(|e| panic!("{e}"));
    let renderer = GpuRenderer::new(&context).unwrap_or_else(|e| panic!("{e}"));
    println!(
        "{} ({:?}): renderer in {:?}",
        context.adapter_name(),
        context.backend(),
        started.elapsed()
    );
    let asset = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/deformed/bent-bar.ron");
    let mut scene = Scene::load(&asset).unwrap_or_else(|e| panic!("{e}"));
    scene.render.width = 8;
    scene.render.height = 8;
    // Each method's first frame builds the passes it adds: volume its trace, undeformed its
    // trace and the shading pass, nlst the curved trace.
    for method in [
        Method::Volume(VolumeSettings::default()),
        Method::Undeformed,
        Method::Nlst(NlstSettings::default()),
    ] {
        let started = Instant::now();
        renderer
            .render(&scene, method, &CurveOptions::default(), &[])
            .unwrap_or_else(|e| panic!("{e}"));
        println!("first {} frame: {:?}", method.name(), started.elapsed());
    }
}
