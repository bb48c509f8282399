//! Does the Newton start refinement make camera-dependent hull subdivision unnecessary?
//!
//! For each deformed benchmark scene without a skin (skins need weights), renders
//! `nlst` with the default subdivision (1 px), a finer one (0.25 px) and none, with Newton start
//! refinement, plus the default subdivision without Newton, at `SINEW_SIZE`² (default 384) and scores each
//! against the ground truth. Prints one table row per render; `docs/nlst.md` quotes the result.
//!
//! `cargo run --release -p sinew-eval --example subdivision_need` (`SINEW_SCENES=a,b` picks
//! scenes).

use sinew_core::image::metrics::accuracy_against;
use sinew_core::trace::method::{CurveOptions, Method, render_scene};
use sinew_core::trace::nlst::NlstSettings;
use std::time::Instant;

fn main() {
    let size: u32 = std::env::var("SINEW_SIZE")
        .ok()
        .map(|s| s.parse().expect("SINEW_SIZE is a number"))
        .unwrap_or(384);
    println!(
        "| scene | subdivision | Newton start | triangles (before → drawn) | mismatch | depth p99 / diagonal | PSNR | frame |"
    );
    println!("| --- | --- | --- | --- | --- | --- | --- | --- |");
    let scenes = std::env::var("SINEW_SCENES")
        .unwrap_or_else(|_| "twisted-bar,bent-bar,creature-grab,creature-ffd".into());
    for name in scenes.split(',') {
        let asset = sinew_eval::assets::find_in("deformed", name)
            .unwrap_or_else(|| panic!("{name} is a built-in benchmark scene"));
        let mut scene = asset.scene().unwrap_or_else(|e| panic!("{e}"));
        scene.render.width = size;
        scene.render.height = size;
        let diagonal = scene.compile().unwrap().bounds.size().length() as f64;
        let truth = render_scene(
            &scene,
            Method::GroundTruth,
            &CurveOptions::for_scene(&scene),
            &[],
            &|_| {},
        )
        .unwrap_or_else(|e| panic!("{name}: {e}"));
        for (subdivision, newton) in [(1.0, true), (0.25, true), (0.0, true), (1.0, false)] {
            let curve = CurveOptions {
                subdivision_px: subdivision,
                ..CurveOptions::for_scene(&scene)
            };
            let settings = NlstSettings {
                newton_start: newton,
                ..NlstSettings::default()
            };
            let started = Instant::now();
            let r = render_scene(&scene, Method::Nlst(settings), &curve, &[], &|_| {})
                .unwrap_or_else(|e| panic!("{name}: {e}"));
            let wall = started.elapsed();
            let a = accuracy_against(diagonal, &r.render, &truth.render);
            println!(
                "| {name} | {} | {} | {} → {} | {:.3} % | {:.2e} | {:.1} dB | {:.0} ms |",
                if subdivision > 0.0 {
                    format!("{subdivision} px")
                } else {
                    "off".into()
                },
                if newton { "on" } else { "off" },
                r.triangles_before_subdivision,
                r.triangles,
                a.mismatch_pct,
                a.depth_p99_rel,
                a.psnr_db,
                wall.as_secs_f64() * 1e3
            );
        }
    }
}
