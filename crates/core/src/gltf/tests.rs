//! Unit tests of the glTF import on small files written here with the exporter's buffer builder
//! (the real sample models are tested in `tests/tests/gltf.rs`): scales above the skeleton,
//! cubic splines, step and mixed channels, names, channels the skeleton cannot play.

use glam::{Quat, Vec3};
use serde_json::{Value, json};

use super::glb::{BufferBuilder, Target};
use super::{ImportError, ImportOptions, ImportWarning, ImportedSkin, import_skin};
use crate::rig::Interpolation;

/// Writes `root` with `builder`'s buffer as a `.glb` in a fresh temporary folder and imports it.
fn import(
    name: &str,
    builder: BufferBuilder,
    root: Value,
    options: &ImportOptions,
) -> Result<ImportedSkin, ImportError> {
    let dir = std::env::temp_dir().join(format!("sinew-gltf-unit-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(format!("{name}.glb"));
    std::fs::write(&path, builder.finish(root)).unwrap();
    let out = import_skin(&path, options);
    std::fs::remove_dir_all(&dir).unwrap();
    out
}

/// An armature node (scale 0.01, turned 90° about Z) over two joints: `root` 100 units up its
/// local Y, an unnamed child 50 further; an animation with a cubic-spline rotation, a step
/// translation on other key times, a scale channel and a channel on the armature itself.
fn armature(builder: &mut BufferBuilder) -> Value {
    let turn = Quat::from_rotation_z(std::f32::consts::FRAC_PI_2);
    let times = builder.times(&[0.0, 1.0]);
    // Cubic spline: (in-tangent, value, out-tangent) per key.
    let key = Quat::from_rotation_x(0.5);
    let cubic = builder.quats(&[
        Quat::IDENTITY,
        Quat::IDENTITY,
        Quat::IDENTITY,
        Quat::IDENTITY,
        key,
        Quat::IDENTITY,
    ]);
    let step_times = builder.times(&[0.0, 0.5]);
    let steps = builder.vec3(
        &[Vec3::new(0.0, 50.0, 0.0), Vec3::new(0.0, 80.0, 0.0)],
        Target::Other,
        false,
    );
    let scales = builder.vec3(&[Vec3::ONE, Vec3::splat(2.0)], Target::Other, false);
    json!({
        "asset": { "version": "2.0" },
        "scene": 0,
        "scenes": [{ "nodes": [0] }],
        "nodes": [
            { "name": "Armature", "children": [1], "scale": [0.01, 0.01, 0.01], "rotation": turn.to_array() },
            { "name": "root", "children": [2], "translation": [0.0, 100.0, 0.0] },
            { "translation": [0.0, 50.0, 0.0] },
        ],
        "skins": [{ "joints": [2, 1] }],
        "animations": [{
            "name": "move",
            "samplers": [
                { "input": times, "output": cubic, "interpolation": "CUBICSPLINE" },
                { "input": step_times, "output": steps, "interpolation": "STEP" },
                { "input": times, "output": scales },
                { "input": step_times, "output": steps },
            ],
            "channels": [
                { "sampler": 0, "target": { "node": 2, "path": "rotation" } },
                { "sampler": 1, "target": { "node": 2, "path": "translation" } },
                { "sampler": 2, "target": { "node": 1, "path": "scale" } },
                { "sampler": 3, "target": { "node": 0, "path": "translation" } },
            ],
        }, {
            "samplers": [{ "input": step_times, "output": steps }],
            "channels": [{ "sampler": 0, "target": { "node": 0, "path": "translation" } }],
        }],
    })
}

#[test]
fn scales_above_the_skeleton_are_baked_into_lengths_and_keys() {
    let mut builder = BufferBuilder::default();
    let root = armature(&mut builder);
    let imported = import("armature", builder, root, &ImportOptions::default()).unwrap();
    let skin = &imported.skin;
    // Parents first, whatever the skin's order; the unnamed node gets its index as a name.
    let names: Vec<&str> = skin.joints.iter().map(|j| j.name.as_str()).collect();
    assert_eq!(names, ["root", "node 2"]);
    assert_eq!(imported.nodes, [1, 2]);
    assert_eq!(skin.joints[1].parent, Some(0));
    // The root sits 1 unit along the armature's turned Y (−X); the bone is 0.5 long.
    let root_at = skin.joints[0].rest.translation;
    assert!(
        (root_at - Vec3::new(-1.0, 0.0, 0.0)).length() < 1e-5,
        "{root_at}"
    );
    assert!(
        (skin.joints[0]
            .rest
            .rotation
            .normalize()
            .dot(Quat::from_rotation_z(std::f32::consts::FRAC_PI_2)))
        .abs()
            > 1.0 - 1e-6
    );
    assert!((skin.joints[1].rest.translation - Vec3::new(0.0, 0.5, 0.0)).length() < 1e-5);
    // The clip: one track, resampled at the union of the two channels' times, translation keys
    // scaled like the bone, cubic-spline values without their tangents.
    assert_eq!(
        skin.clips.len(),
        1,
        "the armature-only animation makes no clip"
    );
    let track = &skin.clips[0].tracks[0];
    assert_eq!(track.joint, "node 2");
    assert_eq!(track.times, [0.0, 0.5, 1.0]);
    assert_eq!(track.interpolation, Interpolation::Linear);
    assert!(
        (track.translations[1] - Vec3::new(0.0, 0.8, 0.0)).length() < 1e-5,
        "{:?}",
        track.translations
    );
    assert!(track.rotations[2].dot(Quat::from_rotation_x(0.5)).abs() > 1.0 - 1e-6);
    let w = &imported.warnings;
    let has = |f: &dyn Fn(&ImportWarning) -> bool| w.iter().any(f);
    assert!(
        has(&|x| matches!(x, ImportWarning::Renamed { node: 2, .. })),
        "{w:?}"
    );
    assert!(has(&|x| matches!(x, ImportWarning::NoInverseBindMatrices)));
    assert!(has(&|x| matches!(
        x,
        ImportWarning::Scale {
            non_uniform: false,
            ..
        }
    )));
    assert!(has(&|x| matches!(x, ImportWarning::CubicSpline { .. })));
    assert!(has(&|x| matches!(
        x,
        ImportWarning::Resampled {
            step_as_linear: true,
            ..
        }
    )));
    assert!(has(
        &|x| matches!(x, ImportWarning::ScaleChannel { joint, .. } if joint == "root")
    ));
    assert!(has(&|x| matches!(
        x,
        ImportWarning::NonJointChannels { channels: 1, .. }
    )));
    assert!(has(
        &|x| matches!(x, ImportWarning::EmptyClip { clip } if clip == "animation 1")
    ));
}

#[test]
fn non_uniform_scale_and_duplicate_names_are_reported() {
    let root = json!({
        "asset": { "version": "2.0" },
        "nodes": [
            { "name": "bone", "children": [1], "scale": [1.0, 2.0, 1.0] },
            { "name": "bone", "translation": [0.0, 1.0, 0.0] },
        ],
        "skins": [{ "joints": [0, 1] }],
    });
    let imported = import(
        "stretched",
        BufferBuilder::default(),
        root.clone(),
        &ImportOptions::default(),
    )
    .unwrap();
    assert_eq!(imported.skin.joints[1].name, "bone (node 1)");
    assert!((imported.skin.joints[1].rest.translation.y - 2.0).abs() < 1e-6);
    assert!(imported.warnings.iter().any(
        |w| matches!(w, ImportWarning::Scale { joint, non_uniform: true, .. } if joint == "bone")
    ));
    let required = ImportOptions {
        require_animations: true,
        ..ImportOptions::default()
    };
    let e = import("still", BufferBuilder::default(), root, &required).unwrap_err();
    assert!(
        matches!(e, ImportError::NoAnimations { skin: 0, .. }),
        "{e}"
    );
}

#[test]
fn bad_key_times_are_refused_with_the_clip_and_joint() {
    let mut builder = BufferBuilder::default();
    let times = builder.times(&[0.0, 1.0, 1.0]);
    let values = builder.quats(&[Quat::IDENTITY; 3]);
    let root = json!({
        "asset": { "version": "2.0" },
        "nodes": [{ "name": "a", "children": [1] }, { "name": "b", "translation": [1.0, 0.0, 0.0] }],
        "skins": [{ "joints": [0, 1] }],
        "animations": [{
            "name": "stutter",
            "samplers": [{ "input": times, "output": values }],
            "channels": [{ "sampler": 0, "target": { "node": 1, "path": "rotation" } }],
        }],
    });
    let e = import("stutter", builder, root, &ImportOptions::default()).unwrap_err();
    let text = e.to_string();
    assert!(
        text.contains("\"stutter\"")
            && text.contains("\"b\"")
            && text.contains("increase strictly"),
        "{text}"
    );
}
