//! How fast the viewport's render worker answers an edit: the time from submitting a request
//! for an edited scene to its first (coarse) image and to its full-resolution image, for the
//! default creature at 800×600, as a slider drag would send them.
//!
//! `cargo run --release -p sinew-editor --example viewport_latency` (figures in docs/editor.md).

use sinew_core::scene::Scene;
use sinew_editor::app::{Overlays, RenderRequest, RenderWorker, WorkerEvent};
use std::sync::Arc;
use std::time::{Duration, Instant};

fn main() {
    let mut worker = RenderWorker::spawn(|| {});
    let mut scene = Scene::default_scene();
    let (mut coarse, mut full) = (Vec::new(), Vec::new());
    for step in 0..12 {
        // One slider step: the body's blend grows a little.
        scene.brushes[1].blend = 0.12 + 0.01 * step as f32;
        let start = Instant::now();
        let id = worker.submit(RenderRequest {
            scene: Some(Arc::new(scene.clone())),
            camera: scene.camera,
            width: 800,
            height: 600,
            overlays: Overlays::default().for_worker(),
            weights_view: None,
        });
        loop {
            match worker.recv_timeout(Duration::from_secs(120)) {
                Some(WorkerEvent::Frame(f)) if f.request == id => {
                    if f.downscale > 1 && coarse.len() == full.len() {
                        coarse.push(start.elapsed());
                    }
                    if f.downscale == 1 {
                        full.push(start.elapsed());
                        break;
                    }
                }
                Some(WorkerEvent::Failed { message, .. }) => panic!("{message}"),
                Some(_) => {}
                None => panic!("no image within two minutes"),
            }
        }
    }
    // The first request also compiles from scratch; report the others.
    let median = |v: &mut Vec<Duration>| {
        v.remove(0);
        v.sort();
        v[v.len() / 2]
    };
    println!(
        "800x600 default creature, {} threads: first image after an edit {:.1} ms (median), \
         full resolution {:.0} ms (median)",
        std::thread::available_parallelism().map_or(1, usize::from),
        median(&mut coarse).as_secs_f64() * 1e3,
        median(&mut full).as_secs_f64() * 1e3
    );
}
