//! Draws the pictures of `docs/rigging.md`: the default creature's bounded biharmonic weight of
//! every joint on a slice through that joint (colour map inside the shape, grey outside, the
//! joint a white dot), and posed renders drawn by non-linear sphere tracing. Prints the weight
//! computation's figures. Run from the repository root:
//! `cargo run --release -p sinew-eval --example rigging_pictures`.

use glam::Vec3;
use sinew_core::deform::{Deformer, GridWeights, Skin, WeightField};
use sinew_core::image::heatmap;
use sinew_core::image::metrics::accuracy_against;
use sinew_core::rig::{pose_scene, solve_bbw};
use sinew_core::scene::Scene;
use sinew_core::trace::method::{CurveOptions, Method, render_scene};
use sinew_core::trace::nlst::NlstSettings;
use std::path::Path;
use std::time::Instant;

const WIDTH: u32 = 160;
const HEIGHT: u32 = 72;

/// World rest positions of the joints.
fn rest_positions(skin: &Skin) -> Vec<Vec3> {
    let mut out: Vec<(glam::Quat, Vec3)> = Vec::new();
    for j in &skin.joints {
        let local = (j.rest.rotation.normalize(), j.rest.translation);
        out.push(match j.parent {
            Some(p) => {
                let (pr, pt) = out[p as usize];
                (pr * local.0, pr * local.1 + pt)
            }
            None => local,
        });
    }
    out.into_iter().map(|(_, t)| t).collect()
}

fn weight_slice(scene: &Scene, weights: &GridWeights, joint: usize, at: Vec3) -> Vec<u8> {
    let program = scene.compile().expect("the creature compiles");
    let (lo, hi) = (Vec3::new(-3.1, -0.1, at.z), Vec3::new(2.5, 2.42, at.z));
    let mut rgb = Vec::with_capacity((WIDTH * HEIGHT * 3) as usize);
    for j in 0..HEIGHT {
        for i in 0..WIDTH {
            let p = Vec3::new(
                lo.x + (hi.x - lo.x) * (i as f32 + 0.5) / WIDTH as f32,
                hi.y - (hi.y - lo.y) * (j as f32 + 0.5) / HEIGHT as f32,
                at.z,
            );
            let pixel = (hi.x - lo.x) / WIDTH as f32;
            let colour = if (p - at).truncate().length() < 1.5 * pixel {
                [255, 255, 255]
            } else if program.distance(p) > 0.0 {
                [200, 200, 204]
            } else {
                let mut w = 0.0;
                weights.weights(p, &mut |jw| {
                    if jw.joint as usize == joint {
                        w = jw.weight;
                    }
                });
                heatmap::colormap(w.clamp(0.0, 1.0))
            };
            rgb.extend_from_slice(&colour);
        }
    }
    rgb
}

/// A posed render: scene name, picture name, and the clip and time that pose it (none: the
/// file's own pose).
type Posed = (&'static str, &'static str, Option<(&'static str, f32)>);

fn save(path: &Path, w: u32, h: u32, rgb: &[u8]) -> anyhow::Result<()> {
    image::save_buffer(path, rgb, w, h, image::ExtendedColorType::Rgb8)?;
    println!("wrote {}", path.display());
    Ok(())
}

fn main() -> anyhow::Result<()> {
    let out = Path::new("docs/images/rigging");
    std::fs::create_dir_all(out)?;
    let scene = Scene::load(Path::new("assets/scenes/creature.ron"))?;
    let Some(Deformer::Skin(skin)) = scene.deformers.first() else {
        anyhow::bail!("the creature's first deformer should be its skin");
    };
    let program = scene.compile()?;
    let start = Instant::now();
    let solution = solve_bbw(&program, skin, &skin.weights.bbw(), &mut |_| {})?;
    println!(
        "creature weights: {:.2} s, {:?}",
        start.elapsed().as_secs_f64(),
        solution.report
    );
    let positions = rest_positions(skin);
    for (j, joint) in skin.joints.iter().enumerate() {
        let rgb = weight_slice(&scene, &solution.weights, j, positions[j]);
        let name = joint.name.replace(' ', "-");
        save(
            &out.join(format!("weight-{j:02}-{name}.png")),
            WIDTH,
            HEIGHT,
            &rgb,
        )?;
    }
    let poses: [Posed; 3] = [
        ("creature", "walk", Some(("walk", 0.25))),
        ("creature", "tail-wag", Some(("tail wag", 0.5))),
        ("creature-tail-to-head", "tail-to-head", None),
    ];
    for (name, picture, clip) in poses {
        let path = if name == "creature" {
            Path::new("assets/scenes/creature.ron").to_path_buf()
        } else {
            Path::new("assets/deformed").join(format!("{name}.ron"))
        };
        let mut scene = Scene::load(&path)?;
        let weights = sinew_eval::weights_for(name);
        if let Some((clip, time)) = clip {
            pose_scene(&mut scene, Some(clip), time)?;
        }
        scene.render.width = 192;
        scene.render.height = 192;
        let method = Method::Nlst(NlstSettings::default());
        let r = render_scene(
            &scene,
            method,
            &CurveOptions::for_scene(&scene),
            &weights,
            &|_| {},
        )?;
        save(
            &out.join(format!("posed-{picture}.png")),
            192,
            192,
            &r.render.to_srgb8(),
        )?;
    }
    compare_tail_to_head(&sinew_eval::weights_for("creature-tail-to-head"))?;
    Ok(())
}

/// Prints how `nlst` and `mesh` compare with `ground-truth` on the tail-to-head pose at 96×96
/// (the accuracy tests' hit threshold), and what each method reports failing.
fn compare_tail_to_head(weights: &[sinew_core::deform::SharedWeights]) -> anyhow::Result<()> {
    let mut scene = Scene::load(Path::new("assets/deformed/creature-tail-to-head.ron"))?;
    scene.render.width = 96;
    scene.render.height = 96;
    scene.render.hit_threshold = 0.005;
    scene.render.max_iterations = 1024;
    let diagonal = scene.compile()?.bounds.size().length() as f64;
    let curve = CurveOptions::default();
    let render = |method: Method| {
        let start = Instant::now();
        let r = render_scene(&scene, method, &curve, weights, &|_| {});
        r.map(|r| (r, start.elapsed().as_secs_f64()))
    };
    let (truth, truth_s) = render(Method::GroundTruth)?;
    println!(
        "tail to head, 96 px: ground truth {truth_s:.1} s, {} inverse failures",
        truth.inverse_failures
    );
    let (mesh, mesh_s) = render(Method::Mesh { resolution: 128 })?;
    let (nlst, nlst_s) = render(Method::Nlst(NlstSettings::default()))?;
    for (name, r, secs) in [("mesh", &mesh, mesh_s), ("nlst", &nlst, nlst_s)] {
        let score = accuracy_against(diagonal, &r.render, &truth.render);
        println!(
            "  {name}: {secs:.1} s; against the ground truth: mismatch {:.2} %, p99 {:.3} % of the diagonal; {} fold-over pixels; {:.2} S evals/pixel",
            score.mismatch_pct,
            score.depth_p99_rel * 100.0,
            r.fold_over_pixels,
            r.render.stats("", 0.0).sdf_evals_per_pixel_mean
        );
    }
    let score = accuracy_against(diagonal, &nlst.render, &mesh.render);
    println!(
        "  nlst against mesh: mismatch {:.2} %, p99 {:.3} % of the diagonal",
        score.mismatch_pct,
        score.depth_p99_rel * 100.0
    );
    Ok(())
}
