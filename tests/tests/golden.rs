//! Golden images: every asset scene rendered at 96×96 must match its PNG in `tests/golden/`.
//!
//! Metric: 8-bit sRGB channels. A render passes when the mean absolute channel difference is at
//! most 0.5 and at most 0.5 % of pixels differ by more than 24 in any channel. Renders are
//! bit-identical run to run on one machine; the allowance covers other CPUs, whose `sin`/`powf`
//! may differ in the last bits and move a few silhouette pixels. Set `UPDATE_GOLDEN=1` to rewrite
//! the images after an intended change; on failure the new render is written as `NAME.new.png`.

use sinew_core::scene::Scene;
use sinew_core::trace::{RenderJob, render};
use std::path::{Path, PathBuf};

const SIZE: u32 = 96;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn compare(name: &str) -> Result<(), String> {
    let scene_path = root().join("assets/scenes").join(format!("{name}.ron"));
    let mut scene = Scene::load(&scene_path).map_err(|e| e.to_string())?;
    scene.render.width = SIZE;
    scene.render.height = SIZE;
    let program = scene.compile().map_err(|e| e.to_string())?;
    let image = render(
        &RenderJob::from_scene(&scene, &program),
        &sinew_core::trace::RenderControl::silent(),
    );
    let rgb = image.to_srgb8();
    let golden_path = root().join("tests/golden").join(format!("{name}.png"));
    if std::env::var_os("UPDATE_GOLDEN").is_some() {
        image::save_buffer(
            &golden_path,
            &rgb,
            SIZE,
            SIZE,
            image::ExtendedColorType::Rgb8,
        )
        .map_err(|e| e.to_string())?;
        return Ok(());
    }
    let golden = image::open(&golden_path)
        .map_err(|e| {
            format!(
                "{}: {e} (run with UPDATE_GOLDEN=1 to create it)",
                golden_path.display()
            )
        })?
        .to_rgb8();
    if golden.dimensions() != (SIZE, SIZE) {
        return Err(format!(
            "{name}: golden image is {:?}, expected {SIZE}x{SIZE}",
            golden.dimensions()
        ));
    }
    let g = golden.as_raw();
    let total: u64 = rgb.iter().zip(g).map(|(a, b)| a.abs_diff(*b) as u64).sum();
    let mean = total as f64 / rgb.len() as f64;
    let bad = rgb
        .chunks_exact(3)
        .zip(g.chunks_exact(3))
        .filter(|(a, b)| a.iter().zip(b.iter()).any(|(x, y)| x.abs_diff(*y) > 24))
        .count();
    let bad_fraction = bad as f64 / (SIZE * SIZE) as f64;
    if mean > 0.5 || bad_fraction > 0.005 {
        let new_path = golden_path.with_extension("new.png");
        let _ = image::save_buffer(&new_path, &rgb, SIZE, SIZE, image::ExtendedColorType::Rgb8);
        return Err(format!(
            "{name}: mean channel difference {mean:.3} (limit 0.5), {:.2} % of pixels off by > 24 \
             (limit 0.5 %); new render at {}",
            bad_fraction * 100.0,
            new_path.display()
        ));
    }
    Ok(())
}

#[test]
fn asset_scenes_match_their_golden_images() {
    let mut names: Vec<String> = std::fs::read_dir(root().join("assets/scenes"))
        .unwrap()
        .filter_map(|e| {
            let p = e.unwrap().path();
            (p.extension()? == "ron").then(|| p.file_stem().unwrap().to_string_lossy().into_owned())
        })
        .collect();
    names.sort();
    assert!(
        names.len() >= 4,
        "expected at least four asset scenes, found {names:?}"
    );
    let failures: Vec<String> = names.iter().filter_map(|n| compare(n).err()).collect();
    assert!(failures.is_empty(), "\n{}", failures.join("\n"));
}
