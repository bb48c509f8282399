//! glTF import and export on the real sample models in `tests/data/gltf/` (see its README for
//! their licences), every export re-read with the `gltf` crate, and the two CLI commands.

use glam::{Mat4, Quat, Vec3};
use sinew_core::brush::{Brush, Shape, Transform};
use sinew_core::deform::{
    Deformer, DeformerStack, GridWeights, MIN_BONE_LENGTH, SharedWeights, Skin,
};
use sinew_core::gltf::{
    ExportError, ExportOptions, GltfFile, ImportOptions, ImportWarning, export_scene,
    import_into_scene, import_skin, merge_clips,
};
use sinew_core::rig::{Clip, Interpolation, Track, scene_weights};
use sinew_core::scene::Scene;
use sinew_core::trace::RenderJob;
use sinew_core::trace::mesh::deformed_surface_mesh;
use sinew_core::validate::{FieldPath, Validate};
use std::path::{Path, PathBuf};
use std::sync::Arc;

#[path = "gltf/cli.rs"]
mod cli;
#[path = "gltf/export.rs"]
mod export;
#[path = "gltf/hostile.rs"]
mod hostile;
#[path = "gltf/import.rs"]
mod import;

fn data(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("data/gltf")
        .join(name)
}

/// A fresh folder under the system's temporary directory, removed by the caller.
fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("sinew-gltf-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// The file read by the reference reader: document and the bytes of each buffer.
struct Reference {
    doc: gltf::Document,
    buffers: Vec<Vec<u8>>,
}

impl Reference {
    /// Reads a `.glb` whose only buffer is its BIN chunk (sinew's exports, Fox.glb).
    fn glb(bytes: &[u8]) -> Self {
        let g = gltf::Gltf::from_slice(bytes).expect("the reference reader accepts the file");
        let blob = g.blob.clone().unwrap_or_default();
        Self {
            doc: g.document,
            buffers: vec![blob],
        }
    }

    fn data<'s>(&'s self) -> impl Clone + Fn(gltf::Buffer<'_>) -> Option<&'s [u8]> + 's {
        move |b| self.buffers.get(b.index()).map(Vec::as_slice)
    }
}

/// Global node matrices of a document, from its node tree.
fn node_globals(doc: &gltf::Document) -> Vec<Mat4> {
    let mut parent = vec![None; doc.nodes().len()];
    for n in doc.nodes() {
        for c in n.children() {
            parent[c.index()] = Some(n.index());
        }
    }
    let local: Vec<Mat4> = doc
        .nodes()
        .map(|n| Mat4::from_cols_array_2d(&n.transform().matrix()))
        .collect();
    (0..local.len())
        .map(|mut i| {
            let mut m = local[i];
            while let Some(p) = parent[i] {
                m = local[p] * m;
                i = p;
            }
            m
        })
        .collect()
}

/// Rest (or posed) global positions of a sinew skeleton.
fn joint_positions(skin: &Skin, posed: bool) -> Vec<Vec3> {
    let mut globals: Vec<(Quat, Vec3)> = Vec::new();
    for j in &skin.joints {
        let pose = if posed { j.posed } else { j.rest };
        let local = (pose.rotation.normalize(), pose.translation);
        globals.push(match j.parent {
            Some(p) => {
                let (r, t) = globals[p as usize];
                (r * local.0, r * local.1 + t)
            }
            None => local,
        });
    }
    globals.into_iter().map(|(_, t)| t).collect()
}

fn fox() -> sinew_core::gltf::ImportedSkin {
    import_skin(&data("Fox.glb"), &ImportOptions::default()).unwrap_or_else(|e| panic!("{e}"))
}

/// A plain scene with no deformers.
fn bar_scene() -> Scene {
    Scene::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("../assets/scenes/bar.ron")).unwrap()
}

/// The arm with its two-joint skin (elbow bent 60°) and a clip that swings the elbow and moves
/// the shoulder, weights on a coarse grid.
fn animated_arm() -> Scene {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../assets/deformed/arm-skin.ron");
    let mut scene = Scene::load(&path).unwrap();
    let Deformer::Skin(skin) = &mut scene.deformers[0] else {
        panic!("the arm has a skin")
    };
    skin.weights.resolution = 16;
    skin.clips.push(Clip {
        name: "wave".into(),
        tracks: vec![
            Track {
                joint: "elbow".into(),
                interpolation: Interpolation::Linear,
                times: vec![0.0, 0.5, 1.0],
                rotations: vec![
                    Quat::IDENTITY,
                    Quat::from_rotation_z(0.8),
                    Quat::from_rotation_z(0.2),
                ],
                translations: vec![],
            },
            Track {
                joint: "shoulder".into(),
                interpolation: Interpolation::Step,
                times: vec![0.0, 0.75],
                rotations: vec![],
                translations: vec![Vec3::ZERO, Vec3::new(0.0, 0.2, 0.0)],
            },
        ],
    });
    scene
}

fn weights(scene: &Scene) -> Vec<SharedWeights> {
    scene_weights(scene, None, &mut |_| {}).unwrap_or_else(|e| panic!("{e}"))
}

/// Positions, normals and colours of the one primitive of a re-read export.
fn attributes(reference: &Reference) -> (Vec<Vec3>, Vec<Vec3>, Vec<Vec3>, Vec<u32>) {
    let mesh = reference.doc.meshes().next().expect("one mesh");
    assert_eq!(mesh.primitives().len(), 1);
    let primitive = mesh.primitives().next().unwrap();
    let reader = primitive.reader(reference.data());
    let positions: Vec<Vec3> = reader.read_positions().unwrap().map(Vec3::from).collect();
    let normals: Vec<Vec3> = reader.read_normals().unwrap().map(Vec3::from).collect();
    let colors: Vec<Vec3> = reader
        .read_colors(0)
        .unwrap()
        .into_rgb_f32()
        .map(Vec3::from)
        .collect();
    let indices: Vec<u32> = reader.read_indices().unwrap().into_u32().collect();
    // POSITION's bounds (required by glTF) are those of the data.
    let accessor = primitive.get(&gltf::Semantic::Positions).unwrap();
    let bound = |v: Option<gltf::json::Value>| -> Vec3 {
        let v: Vec<f32> = serde_json::from_value(v.expect("POSITION has min and max")).unwrap();
        Vec3::from_slice(&v)
    };
    let (lo, hi) = positions
        .iter()
        .fold((Vec3::INFINITY, Vec3::NEG_INFINITY), |(a, b), p| {
            (a.min(*p), b.max(*p))
        });
    assert_eq!(bound(accessor.min()), lo);
    assert_eq!(bound(accessor.max()), hi);
    (positions, normals, colors, indices)
}

/// Normals are unit length and agree with the triangles' orientation (area-weighted face normals
/// of the written positions): a mean cosine above 0.9 rules out flipped or garbled normals.
fn check_normals(positions: &[Vec3], normals: &[Vec3], indices: &[u32]) {
    for n in normals {
        assert!(
            (n.length() - 1.0).abs() < 1e-5,
            "normal {n} is not unit length"
        );
    }
    let mut faces = vec![Vec3::ZERO; positions.len()];
    for t in indices.chunks(3) {
        let [a, b, c] = [0, 1, 2].map(|k| positions[t[k] as usize]);
        let n = (b - a).cross(c - a);
        for &i in t {
            faces[i as usize] += n;
        }
    }
    let mean = faces
        .iter()
        .zip(normals)
        .map(|(f, n)| f.normalize_or_zero().dot(*n))
        .sum::<f32>()
        / normals.len() as f32;
    assert!(
        mean > 0.9,
        "normals disagree with the faces: mean cosine {mean}"
    );
}

/// Runs the CLI; an error comes back as its full message (with context).
fn run(args: &[&std::ffi::OsStr]) -> Result<(), String> {
    let mut all: Vec<&std::ffi::OsStr> = vec!["sinew".as_ref()];
    all.extend_from_slice(args);
    sinew_editor::run(all).map_err(|e| format!("{e:#}"))
}
