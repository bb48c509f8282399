use std::path::PathBuf;

use super::super::{WeightsSource, skin_weights, weights_key};
use super::*;
use crate::deform::Deformer;
use crate::scene::Scene;

/// An arm (one capsule) with a two-bone skin at a coarse weight grid, so each solve is quick.
fn arm(radius: f32, elbow_x: f32) -> Scene {
    let text = format!(
        "Scene(version: 1, brushes: [Brush(shape: Capsule(a: (-1.0, 0.0, 0.0), b: (1.0, 0.0, 0.0), radius: {radius}))],
         deformers: [Skin(Skin(weights: WeightSettings(resolution: 14), joints: [
           Joint(name: \"shoulder\", rest: Pose(translation: (-0.8, 0.0, 0.0))),
           Joint(name: \"elbow\", parent: Some(0), rest: Pose(translation: ({elbow_x}, 0.0, 0.0))),
         ]))])"
    );
    Scene::from_ron(&text, "arm.ron").unwrap()
}

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("sinew-cache-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

fn key_of(scene: &Scene) -> u128 {
    let Deformer::Skin(skin) = &scene.deformers[0] else {
        unreachable!("the arm's first deformer is its skin")
    };
    weights_key(&scene.compile().unwrap(), skin, &skin.weights.bbw())
}

#[test]
fn a_second_call_reads_identical_weights_from_the_cache() {
    let dir = temp_dir("hit");
    let scene = arm(0.3, 0.9);
    let mut calls = 0;
    let first = skin_weights(&scene, Some(&dir), &mut |_| calls += 1).unwrap();
    assert_eq!(first[0].source, WeightsSource::Computed);
    let computing_calls = calls;
    let path = first[0].path.clone().unwrap();
    assert!(path.is_file(), "{} was not written", path.display());
    // No temporary file is left next to it.
    assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 1);
    calls = 0;
    let second = skin_weights(&scene, Some(&dir), &mut |_| calls += 1).unwrap();
    assert_eq!(second[0].source, WeightsSource::Cache);
    assert_eq!(
        *second[0].weights, *first[0].weights,
        "cached weights differ"
    );
    // The solver reports many steps; a cache hit only the start and the end.
    assert!(calls < computing_calls, "{calls} vs {computing_calls}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn the_key_follows_the_shape_and_the_rest_skeleton_only() {
    let base = key_of(&arm(0.3, 0.9));
    assert_ne!(base, key_of(&arm(0.31, 0.9)), "brush radius");
    assert_ne!(base, key_of(&arm(0.3, 0.95)), "rest joint");
    let mut posed = arm(0.3, 0.9);
    let mut resolution = arm(0.3, 0.9);
    if let (Deformer::Skin(p), Deformer::Skin(r)) =
        (&mut posed.deformers[0], &mut resolution.deformers[0])
    {
        p.joints[1].posed.rotation = glam::Quat::from_rotation_z(1.0);
        p.joints[1].name = "forearm".into();
        r.weights.resolution = 15;
    }
    assert_eq!(
        base,
        key_of(&posed),
        "the pose and names do not change weights"
    );
    assert_ne!(base, key_of(&resolution), "resolution");
}

#[test]
fn corrupt_or_truncated_files_are_recomputed() {
    let dir = temp_dir("corrupt");
    let scene = arm(0.3, 0.9);
    let first = skin_weights(&scene, Some(&dir), &mut |_| {}).unwrap();
    let path = first[0].path.clone().unwrap();
    let good = std::fs::read(&path).unwrap();
    let mut flipped = good.clone();
    let last = flipped.len() - 3;
    flipped[last] ^= 0x10;
    // A file of the previous format (every joint's weight per node) is not taken either.
    let mut older = good.clone();
    older[8..12].copy_from_slice(&2u32.to_le_bytes());
    let damaged: [(&str, Vec<u8>); 5] = [
        ("format version 2", older),
        ("truncated", good[..good.len() - 5].to_vec()),
        ("header only", good[..40].to_vec()),
        ("flipped bit", flipped),
        ("garbage", vec![7u8; 1000]),
    ];
    for (what, bytes) in damaged {
        std::fs::write(&path, &bytes).unwrap();
        assert!(read(&path, first[0].key).is_none(), "{what} read as valid");
        let again = skin_weights(&scene, Some(&dir), &mut |_| {}).unwrap();
        assert_eq!(again[0].source, WeightsSource::Computed, "{what}");
        assert_eq!(*again[0].weights, *first[0].weights, "{what}");
        // And the good file is back.
        assert_eq!(std::fs::read(&path).unwrap(), good, "{what}");
    }
    // A file of another key is not taken.
    assert!(read(&path, first[0].key ^ 1).is_none());
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn without_a_cache_folder_weights_are_computed() {
    let scene = arm(0.3, 0.9);
    let w = skin_weights(&scene, None, &mut |_| {}).unwrap();
    assert_eq!(w[0].source, WeightsSource::Computed);
    assert!(w[0].path.is_none());
    let plain = Scene::from_ron(
        "Scene(version: 1, brushes: [Brush(shape: Sphere(radius: 1.0))])",
        "s.ron",
    )
    .unwrap();
    assert!(skin_weights(&plain, None, &mut |_| {}).unwrap().is_empty());
}
