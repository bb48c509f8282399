//! The skinned part of an export: per-vertex joints and weights, the skeleton as nodes, inverse
//! bind matrices and the clips as animations.

use glam::{DMat4, DQuat, Mat4};
use serde_json::{Value, json};

use super::export::ExportError;
use super::glb::BufferBuilder;
use super::mesh::SurfaceMesh;
use crate::deform::{Deformer, DeformerStack, SharedWeights, Skin, StackError, WeightField};
use crate::rig::Interpolation;
use crate::scene::Scene;

/// The skin a skinned export writes, with its weights.
pub(super) struct SkinParts<'a> {
    /// Index of the skin in the scene's deformers; the ones before it shape the rest mesh.
    pub index: usize,
    /// The skin.
    pub skin: &'a Skin,
    /// Its weight field.
    pub weights: &'a SharedWeights,
}

/// Finds the scene's skin and checks that glTF can hold the stack: deformers before one skin,
/// nothing after it.
pub(super) fn split<'a>(
    scene: &'a Scene,
    weights: &'a [SharedWeights],
) -> Result<SkinParts<'a>, ExportError> {
    let index = scene
        .deformers
        .iter()
        .position(|d| matches!(d, Deformer::Skin(_)))
        .ok_or(ExportError::NoSkin)?;
    if index + 1 < scene.deformers.len() {
        return Err(ExportError::AfterSkin { index: index + 1 });
    }
    // Validates the deformers and pairs the skin with its field (joint counts must agree).
    DeformerStack::new(&scene.deformers, weights)?;
    let Deformer::Skin(skin) = &scene.deformers[index] else {
        unreachable!("position found a skin here");
    };
    let weights = weights
        .first()
        .ok_or(StackError::MissingWeights { index, given: 0 })?;
    if skin.joints.len() > usize::from(u16::MAX) + 1 {
        return Err(ExportError::TooManyJoints(skin.joints.len()));
    }
    Ok(SkinParts {
        index,
        skin,
        weights,
    })
}

/// Every joint with a positive weight in `field` at `p`, largest first (ties to the lower joint),
/// renormalised to sum to 1 (joint 0 with weight 1 where the field gives none). These are the
/// weights the scene's own skin blends at `p`, all of them: a point between grid nodes mixes the
/// (up to four) joints of each of its eight corners.
pub(super) fn influences(field: &dyn WeightField, p: glam::Vec3) -> Vec<(u16, f32)> {
    let mut all: Vec<(u32, f32)> = Vec::new();
    field.weights(p, &mut |w| {
        if w.weight > 0.0 {
            match all.iter_mut().find(|(j, _)| *j == w.joint) {
                Some(entry) => entry.1 += w.weight,
                None => all.push((w.joint, w.weight)),
            }
        }
    });
    all.sort_by(|a, b| b.1.total_cmp(&a.1).then(a.0.cmp(&b.0)));
    let sum: f32 = all.iter().map(|(_, w)| w).sum();
    if !(sum.is_finite() && sum > 0.0) {
        return vec![(0, 1.0)];
    }
    all.into_iter().map(|(j, w)| (j as u16, w / sum)).collect()
}

/// Slots `4·set .. 4·set + 4` of one vertex's influences as a glTF JOINTS/WEIGHTS pair (empty
/// slots: joint 0, weight 0).
pub(super) fn influence_set(influences: &[(u16, f32)], set: usize) -> ([u16; 4], [f32; 4]) {
    let (mut joints, mut weights) = ([0u16; 4], [0.0f32; 4]);
    for (slot, &(j, w)) in influences.iter().skip(4 * set).take(4).enumerate() {
        joints[slot] = j;
        weights[slot] = w;
    }
    (joints, weights)
}

/// Counts of what [`write_skin`] wrote.
pub(super) struct Written {
    pub joints: usize,
    pub animations: usize,
    pub influence_sets: usize,
}

/// Adds JOINTS_n/WEIGHTS_n to `primitive` (as many sets of four as the vertex with the most
/// influences needs, the largest weights in set 0), and the mesh, joint nodes, skin and
/// animations to `root`.
pub(super) fn write_skin(
    builder: &mut BufferBuilder,
    root: &mut Value,
    parts: &SkinParts<'_>,
    mesh: &SurfaceMesh,
    mut primitive: Value,
) -> Result<Written, ExportError> {
    let skin = parts.skin;
    let field: &dyn WeightField = parts.weights.as_ref();
    let per_vertex: Vec<Vec<(u16, f32)>> = mesh
        .positions
        .iter()
        .map(|&p| influences(field, p))
        .collect();
    let most = per_vertex.iter().map(Vec::len).max().unwrap_or(1);
    let influence_sets = most.div_ceil(4).max(1);
    for set in 0..influence_sets {
        let (joints, weights): (Vec<[u16; 4]>, Vec<[f32; 4]>) =
            per_vertex.iter().map(|v| influence_set(v, set)).unzip();
        primitive["attributes"][format!("JOINTS_{set}")] = json!(builder.joints(&joints));
        primitive["attributes"][format!("WEIGHTS_{set}")] =
            json!(builder.vec4(&weights, super::glb::Target::Vertices));
    }
    root["meshes"] = json!([{ "name": "sinew rest surface", "primitives": [primitive] }]);

    let n = skin.joints.len();
    let mut nodes: Vec<Value> = skin
        .joints
        .iter()
        .map(|j| {
            json!({
                "name": j.name,
                "translation": j.posed.translation.to_array(),
                "rotation": j.posed.rotation.normalize().to_array(),
            })
        })
        .collect();
    let mut roots: Vec<usize> = Vec::new();
    for (i, j) in skin.joints.iter().enumerate() {
        match j.parent {
            Some(p) => {
                let children = &mut nodes[p as usize]["children"];
                if children.is_null() {
                    *children = json!([]);
                }
                if let Some(list) = children.as_array_mut() {
                    list.push(json!(i));
                }
            }
            None => roots.push(i),
        }
    }
    nodes.push(json!({ "name": "sinew rest surface", "mesh": 0, "skin": 0 }));
    // glTF wants a skin's joints under one common root: several root joints get a plain parent
    // node (the identity, so no transform changes).
    let skeleton = match roots.as_slice() {
        [only] => *only,
        _ => {
            nodes.push(json!({ "name": "sinew skeleton", "children": roots }));
            n + 1
        }
    };
    root["nodes"] = Value::Array(nodes);
    root["scenes"] = json!([{ "nodes": [skeleton, n] }]);

    let inverse_binds = builder.mat4(&inverse_bind_matrices(skin));
    root["skins"] = json!([{
        "name": "sinew skeleton",
        "joints": (0..n).collect::<Vec<_>>(),
        "inverseBindMatrices": inverse_binds,
        "skeleton": skeleton,
    }]);

    let animations = animations(builder, skin);
    let count = animations.len();
    if count > 0 {
        root["animations"] = Value::Array(animations);
    }
    Ok(Written {
        joints: n,
        animations: count,
        influence_sets,
    })
}

/// Each joint's inverse rest global transform, composed in f64.
pub(super) fn inverse_bind_matrices(skin: &Skin) -> Vec<Mat4> {
    let mut globals: Vec<DMat4> = Vec::with_capacity(skin.joints.len());
    for joint in &skin.joints {
        let rotation = joint.rest.rotation.as_dquat().normalize();
        let local = DMat4::from_rotation_translation(
            if rotation.is_finite() {
                rotation
            } else {
                DQuat::IDENTITY
            },
            joint.rest.translation.as_dvec3(),
        );
        let global = match joint.parent {
            Some(p) => globals[p as usize] * local,
            None => local,
        };
        globals.push(global);
    }
    globals.iter().map(|g| g.inverse().as_mat4()).collect()
}

/// The skin's clips as glTF animations (clips without tracks are left out: glTF animations need a
/// channel).
fn animations(builder: &mut BufferBuilder, skin: &Skin) -> Vec<Value> {
    let mut out = Vec::new();
    for clip in &skin.clips {
        let (mut samplers, mut channels) = (Vec::new(), Vec::new());
        for track in &clip.tracks {
            let Some(node) = skin.joints.iter().position(|j| j.name == track.joint) else {
                continue;
            };
            let input = builder.times(&track.times);
            let interpolation = match track.interpolation {
                Interpolation::Linear => "LINEAR",
                Interpolation::Step => "STEP",
            };
            let mut channel = |output: usize, path: &str| {
                samplers.push(json!({
                    "input": input,
                    "output": output,
                    "interpolation": interpolation,
                }));
                channels.push(json!({
                    "sampler": samplers.len() - 1,
                    "target": { "node": node, "path": path },
                }));
            };
            if !track.rotations.is_empty() {
                let output = builder.quats(&track.rotations);
                channel(output, "rotation");
            }
            if !track.translations.is_empty() {
                let output = builder.vec3(&track.translations, super::glb::Target::Other, false);
                channel(output, "translation");
            }
        }
        if channels.is_empty() {
            continue;
        }
        out.push(json!({ "name": clip.name, "samplers": samplers, "channels": channels }));
    }
    out
}
