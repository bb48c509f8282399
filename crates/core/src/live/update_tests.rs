//! [`CompiledScene::update`] against a full recompile, for every kind of number a person edits.

use super::*;
use crate::brush::{Brush, Shape};
use crate::deform::{Deform, Deformer, Ffd, GridWeights, Kelvinlet, KelvinletBrush, SharedWeights};
use crate::ir::Program;
use crate::scene::Scene;
use glam::{Quat, Vec3};
use std::sync::Arc;

/// The default creature (with its 24-joint skin) behind a Kelvinlet grab and an FFD lattice,
/// with one deformed-space brush: every kind of editable number is present.
fn every_kind() -> (Scene, Vec<SharedWeights>) {
    let mut scene = Scene::default_scene();
    let Some(Deformer::Skin(skin)) = scene.deformers.first().cloned() else {
        panic!("the default creature's first deformer is its skin");
    };
    let joints = skin.joints.len();
    let mut ffd = Ffd::at_rest(
        Vec3::new(-2.0, -0.5, -1.5),
        Vec3::new(2.5, 2.5, 1.5),
        [4, 4, 4],
    );
    let interior = ffd.index(1, 2, 1);
    ffd.offsets[interior] = Vec3::new(0.0, 0.2, 0.1);
    scene.deformers = vec![
        Deformer::Skin(skin),
        Deformer::Kelvinlet(Kelvinlet {
            centre: Vec3::new(1.5, 1.8, 0.0),
            brush: KelvinletBrush::Grab {
                displacement: Vec3::new(0.0, 0.3, 0.0),
            },
            radius: 0.6,
            ..Kelvinlet::default()
        }),
        Deformer::Ffd(ffd),
    ];
    scene.deformed_brushes = vec![
        Brush::new(Shape::Sphere { radius: 0.2 })
            .at(Vec3::new(0.0, 1.6, 0.0))
            .joined(crate::brush::CsgOp::Union, 0.05),
    ];
    // Any fixed weights do: each node leans on the joint its x position picks.
    let weights = GridWeights::from_fn(
        Vec3::splat(-3.0),
        Vec3::splat(3.0),
        [6, 6, 6],
        joints,
        |p, w| {
            let j = (((p.x + 3.0) / 6.0 * joints as f32) as usize).min(joints - 1);
            w[j] = 1.0;
        },
    )
    .expect("the test weights are valid");
    (scene, vec![Arc::new(weights) as SharedWeights])
}

fn bits(p: &Program) -> (Vec<crate::ir::Instr>, Vec<u32>, u32, [u32; 6]) {
    let b = p.bounds;
    (
        p.instrs.clone(),
        p.consts.iter().map(|c| c.to_bits()).collect(),
        p.lipschitz.to_bits(),
        [b.min, b.max]
            .map(|v| v.to_array().map(f32::to_bits))
            .as_flattened()[..6]
            .try_into()
            .unwrap(),
    )
}

/// The stack's map and Jacobian at a lattice of points, as bits.
fn stack_bits(c: &CompiledScene) -> Vec<u32> {
    let mut out = Vec::new();
    for i in 0..6 {
        for j in 0..6 {
            for k in 0..4 {
                let p = Vec3::new(
                    -2.0 + 0.8 * i as f32,
                    -0.3 + 0.5 * j as f32,
                    -1.0 + 0.6 * k as f32,
                );
                let e = c.stack.eval(p);
                out.extend(e.position.to_array().map(f32::to_bits));
                out.extend(e.jacobian.to_cols_array().map(f32::to_bits));
            }
        }
    }
    out
}

/// `update` to the edited scene must say `Constants` and leave exactly what a fresh compile of
/// the edited scene gives.
fn assert_constants_update(name: &str, edit: impl Fn(&mut Scene)) {
    let (scene, weights) = every_kind();
    let mut live = CompiledScene::new(&scene, &weights).unwrap();
    let before = (bits(&live.program), stack_bits(&live), live.keys);
    let mut edited = scene.clone();
    edit(&mut edited);
    assert_eq!(
        live.update(&edited, &weights).unwrap(),
        Update::Constants,
        "{name}: a number changed, not the topology"
    );
    let fresh = CompiledScene::new(&edited, &weights).unwrap();
    assert_eq!(bits(&live.program), bits(&fresh.program), "{name}: field");
    assert_eq!(
        live.edits.as_ref().map(bits),
        fresh.edits.as_ref().map(bits),
        "{name}: edits"
    );
    assert_eq!(stack_bits(&live), stack_bits(&fresh), "{name}: deformers");
    assert_eq!(live.keys, fresh.keys, "{name}: keys");
    assert_eq!(live.scene, edited, "{name}: scene");
    // The edit must have changed something a tracer reads, or the comparison proves nothing.
    let after = (bits(&live.program), stack_bits(&live), live.keys);
    assert!(
        before.0 != after.0
            || before.1 != after.1
            || live.edits != CompiledScene::new(&scene, &weights).unwrap().edits,
        "{name}: the edit changed nothing"
    );
}

fn brush<'a>(scene: &'a mut Scene, name: &str) -> &'a mut Brush {
    scene
        .brushes
        .iter_mut()
        .find(|b| b.name == name)
        .unwrap_or_else(|| panic!("the creature has a brush named {name}"))
}

#[test]
fn a_shape_parameter_updates_constants_only() {
    assert_constants_update("capsule radius", |s| {
        if let Shape::Capsule { radius, .. } = &mut brush(s, "neck").shape {
            *radius += 0.03;
        }
    });
}

#[test]
fn a_transform_updates_constants_only() {
    assert_constants_update("translation", |s| {
        brush(s, "belly").transform.translation.y += 0.05
    });
    assert_constants_update("rotation", |s| {
        brush(s, "belly").transform.rotation = Vec3::new(0.0, 0.0, 12.0)
    });
    assert_constants_update("scale", |s| brush(s, "belly").transform.scale *= 1.1);
}

#[test]
fn a_blend_and_a_colour_update_constants_only() {
    assert_constants_update("blend", |s| brush(s, "neck").blend = 0.25);
    assert_constants_update("colour", |s| {
        brush(s, "belly").color = Vec3::new(0.9, 0.2, 0.1)
    });
    assert_constants_update("deformed-space brush", |s| {
        s.deformed_brushes[0].transform.translation.x += 0.1
    });
}

#[test]
fn deformer_data_updates_constants_only() {
    assert_constants_update("Kelvinlet centre", |s| {
        if let Deformer::Kelvinlet(k) = &mut s.deformers[1] {
            k.centre.x -= 0.2;
        }
    });
    assert_constants_update("FFD offset", |s| {
        if let Deformer::Ffd(f) = &mut s.deformers[2] {
            let i = f.index(2, 1, 2);
            f.offsets[i] = Vec3::new(0.1, -0.1, 0.0);
        }
    });
    assert_constants_update("joint pose", |s| {
        if let Deformer::Skin(skin) = &mut s.deformers[0] {
            let joint = &mut skin.joints[3];
            joint.posed.rotation *= Quat::from_rotation_x(0.3);
        }
    });
}

#[test]
fn a_new_op_or_brush_or_deformer_kind_recompiles() {
    let (scene, weights) = every_kind();
    type Change = fn(&mut Scene);
    let changes: [(&str, Change); 3] = [
        ("a sharp join", |s| s.brushes[2].blend = 0.0),
        ("a new brush", |s| {
            s.brushes.push(Brush::new(Shape::Sphere { radius: 0.1 }))
        }),
        ("a deformer removed", |s| {
            s.deformers.pop();
        }),
    ];
    for (name, change) in changes {
        let mut live = CompiledScene::new(&scene, &weights).unwrap();
        let mut edited = scene.clone();
        change(&mut edited);
        assert_eq!(
            live.update(&edited, &weights).unwrap(),
            Update::Topology,
            "{name}"
        );
        let fresh = CompiledScene::new(&edited, &weights).unwrap();
        assert_eq!(bits(&live.program), bits(&fresh.program), "{name}");
        assert_eq!(live.keys, fresh.keys, "{name}");
    }
    let mut live = CompiledScene::new(&scene, &weights).unwrap();
    assert_eq!(
        live.update(&scene.clone(), &weights).unwrap(),
        Update::Unchanged
    );
}

#[test]
fn an_edit_changes_only_the_constants_in_its_brush_span() {
    let (scene, weights) = every_kind();
    let live = CompiledScene::new(&scene, &weights).unwrap();
    for name in ["belly", "neck", "tail tip"] {
        let mut edited = scene.clone();
        let Some(b) = edited.brushes.iter_mut().find(|b| b.name == name) else {
            continue;
        };
        b.transform.translation.z += 0.07;
        let id = b.id;
        let (field, span) = live.brush_constants(id).expect("every brush has a span");
        assert_eq!(field, Field::Undeformed);
        let fresh = CompiledScene::new(&edited, &weights).unwrap();
        let changed: Vec<usize> = (0..live.program.consts.len())
            .filter(|&i| live.program.consts[i].to_bits() != fresh.program.consts[i].to_bits())
            .collect();
        assert!(!changed.is_empty(), "{name}: moving it changed no constant");
        assert!(
            changed.iter().all(|i| span.contains(i)),
            "{name}: constants {changed:?} changed outside its span {span:?}"
        );
    }
}

#[test]
fn deformer_and_joint_ids_follow_their_things_through_a_reorder_and_an_update() {
    let (scene, weights) = every_kind();
    let mut live = CompiledScene::new(&scene, &weights).unwrap();
    let kelvinlet = scene.deformers[1].id();
    let ffd = scene.deformers[2].id();
    let Deformer::Skin(skin) = &scene.deformers[0] else {
        unreachable!("every_kind starts with the skin")
    };
    let joint = skin.joints[3].id;
    assert_eq!(live.deformer_layer(kelvinlet), Some(1));
    assert_eq!(live.joint(joint), Some((0, 3)));

    // Reordering keeps each identity on its deformer, and the compiled scene follows.
    let mut reordered = scene.clone();
    reordered.deformers.swap(1, 2);
    live.update(&reordered, &weights).unwrap();
    assert_eq!(live.deformer_layer(kelvinlet), Some(2));
    assert_eq!(live.deformer_layer(ffd), Some(1));
    assert_eq!(live.joint(joint), Some((0, 3)));
    assert!(matches!(live.scene.deformers[2], Deformer::Kelvinlet(_)));

    // A duplicate gets fresh identities; nothing of the original's is found in it.
    let copy = reordered.deformers[0].clone().with_fresh_ids();
    let Deformer::Skin(copied) = &copy else {
        unreachable!()
    };
    assert_ne!(copy.id(), reordered.deformers[0].id());
    assert!(copied.joints.iter().all(|j| live.joint(j.id).is_none()));
    assert_eq!(
        copy, reordered.deformers[0],
        "identities do not count in equality"
    );
}

#[test]
fn a_reloaded_scene_has_new_ids_but_equal_content_and_keys() {
    let (scene, weights) = every_kind();
    let reloaded = Scene::from_ron(&scene.to_ron().unwrap(), "<reloaded>").unwrap();
    assert_ne!(reloaded.deformers[1].id(), scene.deformers[1].id());
    assert_eq!(reloaded, scene);
    let (a, b) = (
        CompiledScene::new(&scene, &weights).unwrap(),
        CompiledScene::new(&reloaded, &weights).unwrap(),
    );
    assert_eq!(a.keys, b.keys, "identities must not change a stage key");
}
