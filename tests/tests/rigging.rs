//! Rigging end to end: bounded biharmonic weights of the asset skeletons, posing from clips,
//! the weight cache through `sinew render`, and a posed arm against the ground truth.
//!
//! Accuracy bar (from the NLST issue, as in `nlst_accuracy.rs`): at 128×128, hit/miss
//! disagreement on at most 0.5 % of pixels and a 99th-percentile depth error on common hits of at
//! most 0.1 % of the scene's bounding diagonal, with a hit threshold of 0.005 pixel footprints.

use glam::{Quat, Vec3};
use sinew_core::deform::{Deformer, MAX_NODE_INFLUENCES, Skin, WeightField};
use sinew_core::image::metrics::accuracy_against;
use sinew_core::rig::{pose_scene, scene_weights};
use sinew_core::scene::Scene;
use sinew_core::trace::method::{CurveOptions, Method, render_scene};
use sinew_core::trace::nlst::NlstSettings;
use std::path::{Path, PathBuf};

fn asset(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..").join(rel)
}

fn load(rel: &str) -> Scene {
    Scene::load(&asset(rel)).unwrap_or_else(|e| panic!("{e}"))
}

fn skin(scene: &Scene) -> &Skin {
    scene
        .deformers
        .iter()
        .find_map(|d| match d {
            Deformer::Skin(s) => Some(s),
            _ => None,
        })
        .expect("the scene has a skin")
}

/// Each joint's world rest position.
fn rest_positions(skin: &Skin) -> Vec<Vec3> {
    let mut out: Vec<(Quat, Vec3)> = Vec::new();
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

fn weights_at(field: &dyn WeightField, p: Vec3) -> Vec<f32> {
    let mut w = vec![0.0; field.joint_count()];
    field.weights(p, &mut |jw| w[jw.joint as usize] += jw.weight);
    w
}

/// The default creature's weights: in [0, 1], summing to one inside the shape, each joint's own
/// weight the largest at its bone's middle, and at most four joints per grid node, the pruned
/// weights small.
#[test]
fn creature_weights_are_bounded_partitioned_and_peak_on_their_bones() {
    let scene = load("assets/scenes/creature.ron");
    let weights = &scene_weights(&scene, None, &mut |_| {}).unwrap()[0];
    let skin = skin(&scene);
    let program = scene.compile().unwrap();
    let positions = rest_positions(skin);
    // Grid nodes of a fine lattice inside the shape.
    let bounds = program.bounds;
    let mut inside = 0;
    for i in 0..56 {
        for j in 0..28 {
            for k in 0..20 {
                let t = Vec3::new(i as f32 / 55.0, j as f32 / 27.0, k as f32 / 19.0);
                let p = bounds.min + (bounds.max - bounds.min) * t;
                if program.distance(p) > 0.0 {
                    continue;
                }
                inside += 1;
                let w = weights_at(weights.as_ref(), p);
                let sum: f32 = w.iter().sum();
                assert!((sum - 1.0).abs() < 1e-4, "sum {sum} at {p}");
                assert!(
                    w.iter().all(|&x| (-1e-6..=1.0 + 1e-6).contains(&x)),
                    "{w:?} at {p}"
                );
            }
        }
    }
    assert!(inside > 500, "only {inside} samples inside the creature");
    for (j, joint) in skin.joints.iter().enumerate() {
        let Some(parent) = joint.parent else { continue };
        // The middle of the bone from the parent to this joint belongs to the parent.
        let mid = (positions[parent as usize] + positions[j]) * 0.5;
        if program.distance(mid) > 0.0 {
            continue;
        }
        let w = weights_at(weights.as_ref(), mid);
        let best = (0..w.len()).max_by(|&a, &b| w[a].total_cmp(&w[b])).unwrap();
        assert_eq!(
            best, parent as usize,
            "at the middle of the bone {:?} → {:?} the largest weight is {:?}'s: {w:?}",
            skin.joints[parent as usize].name, joint.name, skin.joints[best].name
        );
        assert!(w[parent as usize] > 0.5, "{}: {w:?}", joint.name);
    }
    // One weight model: every node keeps its four largest weights (what the GPU uploads and the
    // glTF export can hold per set), and the weights that pruning dropped are small.
    let solution =
        sinew_core::rig::solve_bbw(&program, skin, &skin.weights.bbw(), &mut |_| {}).unwrap();
    assert_eq!(
        weights.grid(),
        Some(&solution.weights),
        "the scene's field is the solver's grid"
    );
    let joints = solution.weights.joint_count();
    for row in solution.weights.values().chunks(joints) {
        let used = row.iter().filter(|&&w| w > 0.0).count();
        assert!((1..=MAX_NODE_INFLUENCES).contains(&used), "{row:?}");
    }
    let report = &solution.report;
    eprintln!(
        "creature: {} of {} active nodes had more than four joints; the most any lost was {:.4}",
        report.pruned_nodes, report.active_nodes, report.max_pruned_weight
    );
    assert!(
        report.pruned_nodes > 0,
        "the creature's skin needs no pruning"
    );
    // Four of 24 weights summing to one keep at least 1/6 of them; the creature's nodes keep far
    // more (measured: at most 0.43 dropped, more than 0.1 at 372 nodes).
    assert!(
        report.max_pruned_weight < 0.5,
        "pruning dropped {}",
        report.max_pruned_weight
    );
}

/// A posed arm bends smoothly at the elbow: nlst with bounded biharmonic weights matches the
/// ground truth to the NLST bar.
#[test]
fn posed_arm_with_bbw_weights_matches_ground_truth() {
    let mut scene = load("assets/deformed/arm-skin.ron");
    scene.render.width = 128;
    scene.render.height = 128;
    scene.render.hit_threshold = 0.005;
    scene.render.max_iterations = 1024;
    let weights = scene_weights(&scene, None, &mut |_| {}).unwrap();
    let render = |method| {
        render_scene(&scene, method, &CurveOptions::default(), &weights, &|_| {})
            .unwrap_or_else(|e| panic!("{}: {e}", method.name()))
    };
    let truth = render(Method::GroundTruth);
    let nlst = render(Method::Nlst(NlstSettings::default()));
    let diagonal = scene.compile().unwrap().bounds.size().length() as f64;
    let score = accuracy_against(diagonal, &nlst.render, &truth.render);
    let evals = nlst.render.stats("nlst", 0.0).sdf_evals_per_pixel_mean;
    eprintln!(
        "posed arm, BBW weights: mismatch {:.3} %, p99 depth error {:.4} % of diagonal, {evals:.2} S evals/pixel, {} fold-over pixels",
        score.mismatch_pct,
        score.depth_p99_rel * 100.0,
        nlst.fold_over_pixels
    );
    let hits = truth.render.depth.iter().filter(|d| d.is_finite()).count();
    assert!(hits > 500, "the ground truth sees only {hits} hit pixels");
    assert!(
        score.mismatch_pct <= 0.5,
        "mismatch {} %",
        score.mismatch_pct
    );
    assert!(
        score.depth_p99_rel <= 0.001,
        "p99 {} % of the diagonal",
        score.depth_p99_rel * 100.0
    );
    // Fold-over pixels (det J ≤ 0 met along the ray, in the blend outside the arm) count
    // against the same budget as mismatches.
    let pixels = (scene.render.width * scene.render.height) as f64;
    assert!(
        nlst.fold_over_pixels as f64 <= 0.005 * pixels,
        "{} fold-over pixels",
        nlst.fold_over_pixels
    );
    // Smooth at the elbow: just under the arm's surface (0.17 from its axis; the bones' own
    // nodes, on the axis, are pinned to 0 or 1 by the handle constraints) the elbow's weight
    // rises monotonically from 0 to 1 over a stretch wider than the forearm's radius (0.19).
    let field = &weights[0];
    let elbow = |x: f32| weights_at(field.as_ref(), Vec3::new(x, 0.17, 0.0))[1];
    let xs: Vec<f32> = (0..=220).map(|i| 0.0 + 0.01 * i as f32).collect();
    for pair in xs.windows(2) {
        assert!(
            elbow(pair[1]) >= elbow(pair[0]) - 1e-4,
            "the elbow weight falls from x = {} to {}",
            pair[0],
            pair[1]
        );
    }
    let first = |level: f32| xs.iter().copied().find(|&x| elbow(x) >= level).unwrap();
    let width = first(0.9) - first(0.1);
    eprintln!("elbow weight rises from 0.1 to 0.9 over {width:.2} along the arm");
    assert!(width > 0.19, "the elbow weight jumps within {width}");
    assert!(elbow(0.0) < 0.05 && elbow(2.2) > 0.95);
}

/// `pose_scene` on the creature's clips moves the joints the clips name and nothing else.
#[test]
fn creature_clips_pose_the_skeleton() {
    let rest = load("assets/scenes/creature.ron");
    let names: Vec<&str> = skin(&rest).clips.iter().map(|c| c.name.as_str()).collect();
    assert_eq!(names, ["walk", "tail wag"]);
    assert!(
        skin(&rest).is_at_rest(),
        "the creature's rest pose must be its authored shape"
    );
    let mut wag = rest.clone();
    pose_scene(&mut wag, Some("tail wag"), 0.5).unwrap();
    let (before, after) = (skin(&rest), skin(&wag));
    for (a, b) in before.joints.iter().zip(&after.joints) {
        let moved = a.posed != b.posed;
        assert_eq!(moved, a.name.starts_with("tail"), "{}", a.name);
    }
    let e = pose_scene(&mut rest.clone(), Some("run"), 0.0)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("no clip named \"run\"") && e.contains("\"walk\""),
        "{e}"
    );
}

/// `sinew render --frames 0..2` writes three numbered PNGs through the weight cache.
#[test]
fn cli_writes_a_numbered_frame_sequence() {
    let dir = std::env::temp_dir().join(format!("sinew-frames-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let scene = asset("assets/scenes/creature.ron");
    let out = dir.join("frames");
    let args = |extra: &[&str]| {
        let mut v: Vec<std::ffi::OsString> = vec!["sinew".into(), "render".into()];
        v.push(scene.clone().into());
        v.extend(["--width", "24", "--height", "24"].map(Into::into));
        v.extend(extra.iter().map(Into::into));
        v
    };
    let mut run_args = args(&["--clip", "walk", "--frames", "0..2", "--out"]);
    run_args.push(out.clone().into());
    sinew_editor::run(run_args).unwrap();
    for i in 0..3 {
        let path = out.join(format!("frame_{i:04}.png"));
        let img = image::open(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        assert_eq!((img.width(), img.height()), (24, 24));
    }
    assert!(!out.join("frame_0003.png").exists());
    // Clear errors.
    let err = |extra: &[&str]| format!("{:#}", sinew_editor::run(args(extra)).unwrap_err());
    let e = err(&["--frames", "3..1", "--out", "x"]);
    assert!(e.contains("--frames expects A..B"), "{e}");
    let e = err(&["--clip", "fly", "--frame", "1", "--out", "x.png"]);
    assert!(e.contains("creature.ron") && e.contains("fly"), "{e}");
    let e = err(&["--frame", "1", "--time", "0.5"]);
    assert!(e.contains("cannot be used with"), "{e}");
    let arm = asset("assets/scenes/arm.ron");
    let e = sinew_editor::run([
        "sinew".as_ref(),
        "render".as_ref(),
        arm.as_os_str(),
        "--frame".as_ref(),
        "2".as_ref(),
    ] as [&std::ffi::OsStr; 5])
    .unwrap_err();
    let e = format!("{e:#}");
    assert!(
        e.contains("arm.ron") && e.contains("no skeleton to pose"),
        "{e}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

/// The tail-to-head pose: det J > 0 wherever the creature is (locally invertible), yet a point of
/// the tail and a point of the head land on the same place (not one-to-one).
#[test]
fn tail_to_head_pose_is_locally_invertible_but_not_one_to_one() {
    use sinew_core::deform::{Deform, DeformerStack};
    let scene = load("assets/deformed/creature-tail-to-head.ron");
    let weights = scene_weights(&scene, None, &mut |_| {}).unwrap();
    let stack = DeformerStack::new(&scene.deformers, &weights).unwrap();
    let program = scene.compile().unwrap();
    let bounds = program.bounds;
    let (mut worst, mut worst_at, mut inside) = (f32::INFINITY, Vec3::ZERO, 0);
    let n = [56, 28, 20];
    for i in 0..n[0] {
        for j in 0..n[1] {
            for k in 0..n[2] {
                let t = Vec3::new(
                    i as f32 / (n[0] - 1) as f32,
                    j as f32 / (n[1] - 1) as f32,
                    k as f32 / (n[2] - 1) as f32,
                );
                let p = bounds.min + (bounds.max - bounds.min) * t;
                if program.distance(p) > 0.0 {
                    continue;
                }
                inside += 1;
                let det = stack.eval(p).jacobian.determinant();
                if det < worst {
                    (worst, worst_at) = (det, p);
                }
            }
        }
    }
    eprintln!("tail to head: smallest det J {worst} at {worst_at} over {inside} interior samples");
    assert!(worst > 0.0, "det J = {worst} at {worst_at}: the pose folds");
    // The tail's tip lands on the head (its snout).
    let skin = skin(&scene);
    let positions = rest_positions(skin);
    let tip = positions[skin
        .joints
        .iter()
        .position(|j| j.name == "tail 7")
        .expect("a tail tip")];
    let head = |p: Vec3| stack.eval(p).position;
    let landed = head(tip);
    let mut nearest = f32::INFINITY;
    for i in 0..40 {
        for j in 0..40 {
            for k in 0..40 {
                let p = Vec3::new(1.2, 1.6, -0.35)
                    + Vec3::new(i as f32, j as f32, k as f32) * (Vec3::new(1.1, 0.6, 0.7) / 39.0);
                if program.distance(p) < 0.0 {
                    nearest = nearest.min((head(p) - landed).length());
                }
            }
        }
    }
    eprintln!("the tail tip lands {nearest} from the nearest point of the head");
    assert!(nearest < 0.1, "the tail tip lands {nearest} from the head");
}

/// The skeleton example of `docs/scene-format.md` loads inside a scene and poses.
#[test]
fn the_skeleton_example_in_the_format_document_loads() {
    let doc = std::fs::read_to_string(asset("docs/scene-format.md")).unwrap();
    let section = &doc[doc
        .find("## Skeleton and clips")
        .expect("the skeleton section")..];
    let start = section.find("```ron\n").expect("a ron example") + 7;
    let end = start + section[start..].find("```").unwrap();
    let text = format!(
        "Scene(version: 1, brushes: [Brush(shape: Capsule(a: (0.0, 0.0, 0.0), b: (2.0, 0.0, 0.0), radius: 0.3))], deformers: [{}])",
        &section[start..end]
    );
    let mut scene =
        Scene::from_ron(&text, "docs/scene-format.md").unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(skin(&scene).weights.resolution, 48);
    pose_scene(&mut scene, Some("wave"), 0.5).unwrap();
    assert!(!skin(&scene).is_at_rest());
}

/// nlst draws the tail-to-head pose: against the forward-deformed isosurface mesh (the ground
/// truth's Newton continuation cannot referee a map that is not one-to-one). Bar: hit/miss
/// mismatch ≤ 1 % and depth p99 ≤ 1 % of the diagonal (the mesh's own facetting at 128 cells is
/// part of the difference). The scene sets no hull resolution: the tail's tip is about half a
/// default hull cell wide and bent far across one hull triangle, so the automatic choice
/// (`CurveOptions::auto_hull_resolution`) builds a finer hull; a hull held at the default 32 cells
/// misses the tail's arch.
#[test]
fn nlst_draws_the_tail_to_head_pose() {
    let mut scene = load("assets/deformed/creature-tail-to-head.ron");
    scene.render.width = 96;
    scene.render.height = 96;
    scene.render.hit_threshold = 0.005;
    scene.render.max_iterations = 1024;
    let weights = scene_weights(&scene, None, &mut |_| {}).unwrap();
    let render = |method, curve: &CurveOptions| {
        render_scene(&scene, method, curve, &weights, &|_| {})
            .unwrap_or_else(|e| panic!("{}: {e}", method.name()))
    };
    let own = CurveOptions::for_scene(&scene);
    assert!(own.auto_hull_resolution, "the scene chooses no resolution");
    let mesh = render(Method::Mesh { resolution: 128 }, &own);
    let nlst = render(Method::Nlst(NlstSettings::default()), &own);
    let fixed = CurveOptions::default().with_hull_resolution(own.hull.resolution);
    let coarse = render(Method::Nlst(NlstSettings::default()), &fixed);
    assert!(
        nlst.triangles > 2 * coarse.triangles,
        "the automatic choice built a finer hull: {} triangles against {} at {} cells",
        nlst.triangles,
        coarse.triangles,
        own.hull.resolution
    );
    let diagonal = scene.compile().unwrap().bounds.size().length() as f64;
    let score = accuracy_against(diagonal, &nlst.render, &mesh.render);
    let coarse_score = accuracy_against(diagonal, &coarse.render, &mesh.render);
    eprintln!(
        "tail to head, nlst (automatic hull, {} triangles) against the mesh: mismatch {:.3} %, \
         p99 {:.3} %; with a 32-cell hull ({} triangles): mismatch {:.3} %",
        nlst.triangles,
        score.mismatch_pct,
        100.0 * score.depth_p99_rel,
        coarse.triangles,
        coarse_score.mismatch_pct
    );
    assert!(
        score.mismatch_pct <= 1.0,
        "mismatch {} %",
        score.mismatch_pct
    );
    assert!(score.depth_p99_rel <= 0.01, "p99 {}", score.depth_p99_rel);
    assert!(coarse_score.mismatch_pct > score.mismatch_pct);
}
