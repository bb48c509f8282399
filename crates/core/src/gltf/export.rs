//! The export entry point: a scene's posed surface, or its rest surface skinned, as `.glb` bytes.

use std::path::Path;

use glam::Vec3;
use serde_json::{Value, json};

use super::glb::{BufferBuilder, Target, min_max};
use super::mesh::{SurfaceMesh, surface_mesh};
use super::skinning;
use crate::deform::{DeformerStack, SharedWeights, StackError};
use crate::hull::{HullError, MAX_HULL_RESOLUTION};
use crate::ir::CompileError;
use crate::scene::Scene;
use crate::trace::RenderJob;

/// Most vertices an export writes (4 Mi; about 200 MiB of attributes).
pub const MAX_EXPORT_VERTICES: usize = 1 << 22;

/// Why a scene could not be exported.
#[derive(Debug, thiserror::Error)]
pub enum ExportError {
    /// The brushes did not compile.
    #[error(transparent)]
    Compile(#[from] CompileError),
    /// The deformer stack could not be built (bad values, or a skin without weights).
    #[error(transparent)]
    Stack(#[from] StackError),
    /// The surface could not be extracted (unbounded shape, bad resolution).
    #[error(transparent)]
    Hull(#[from] HullError),
    /// The resolution is zero or above [`MAX_HULL_RESOLUTION`].
    #[error("the export resolution must be between 1 and {MAX_HULL_RESOLUTION} cells, found {0}")]
    Resolution(u32),
    /// The surface has more vertices than the limit.
    #[error(
        "the surface has {vertices} vertices, more than the {limit} an export writes: lower --resolution"
    )]
    TooManyVertices {
        /// Vertices of the extracted surface.
        vertices: usize,
        /// The limit ([`MAX_EXPORT_VERTICES`] unless the caller chose another).
        limit: usize,
    },
    /// The shape has no surface at this resolution.
    #[error("the shape has no surface at resolution {resolution}: nothing to export")]
    EmptySurface {
        /// Cells along the longest axis.
        resolution: u32,
    },
    /// A skinned export needs a skin deformer.
    #[error("a skinned export needs a Skin deformer, and the scene has none")]
    NoSkin,
    /// glTF skinning applies one skin last: the scene's stack cannot be written as one.
    #[error(
        "deformers[{index}] comes after the skin (or is a second skin); a skinned glTF can only hold deformers before one skin: export without --skinned"
    )]
    AfterSkin {
        /// Index of the deformer that cannot be expressed.
        index: usize,
    },
    /// The skeleton has more joints than glTF's 16-bit joint indices address.
    #[error("the skin has {0} joints; a skinned export holds at most 65536")]
    TooManyJoints(usize),
    /// The file could not be written.
    #[error("{file}: {error}")]
    Write {
        /// The file.
        file: String,
        /// What the system said (in the message, not as a separate source).
        error: std::io::Error,
    },
}

/// What to export.
#[derive(Debug, Clone, PartialEq)]
pub struct ExportOptions {
    /// Grid cells along the longest axis of the shape's bounds for the isosurface.
    pub resolution: u32,
    /// Write the rest surface with skin weights, the skeleton and the clips, instead of the posed
    /// surface.
    pub skinned: bool,
    /// Most vertices to write.
    pub max_vertices: usize,
}

impl Default for ExportOptions {
    fn default() -> Self {
        Self {
            resolution: 128,
            skinned: false,
            max_vertices: MAX_EXPORT_VERTICES,
        }
    }
}

/// An exported `.glb` and what it holds.
#[derive(Debug, Clone)]
pub struct Exported {
    /// The file's bytes.
    pub bytes: Vec<u8>,
    /// Vertices of the mesh.
    pub vertices: usize,
    /// Triangles of the mesh.
    pub triangles: usize,
    /// Smallest corner of the written positions (the POSITION accessor's `min`).
    pub min: Vec3,
    /// Largest corner of the written positions.
    pub max: Vec3,
    /// Joints written (0 unless skinned).
    pub joints: usize,
    /// Animations written (0 unless skinned).
    pub animations: usize,
    /// JOINTS_n/WEIGHTS_n sets written (0 unless skinned): enough for the vertex with the most
    /// joints, so every vertex carries every weight the scene's skin blends there.
    pub influence_sets: usize,
    /// Vertices whose normal is area-weighted rather than `J⁻ᵀ ∇S` (see `docs/gltf.md`).
    pub normal_fallbacks: usize,
}

/// Exports `scene` as a `.glb`; `weights` holds one weight field per skin deformer, in order (as
/// for rendering).
///
/// Without `skinned`: the surface of the whole deformer stack as the scene stands (pose it first
/// with [`pose_scene`](crate::rig::pose_scene)), with POSITION, NORMAL, COLOR_0 and indices.
/// With `skinned`: the surface of the deformers before the skin (the rest shape) with every
/// vertex's weights in JOINTS_n/WEIGHTS_n sets of four (largest first), the skeleton as nodes placed in the scene's posed transforms, inverse bind matrices
/// from the rest transforms, and every clip as an animation. Deformed-space brushes are not
/// exported.
pub fn export_scene(
    scene: &Scene,
    weights: &[SharedWeights],
    options: &ExportOptions,
) -> Result<Exported, ExportError> {
    if !(1..=MAX_HULL_RESOLUTION).contains(&options.resolution) {
        return Err(ExportError::Resolution(options.resolution));
    }
    let program = scene.compile()?;
    let job = RenderJob::from_scene(scene, &program);
    let mut builder = BufferBuilder::default();
    let mut root = json!({
        "asset": {
            "version": "2.0",
            "generator": concat!("sinew ", env!("CARGO_PKG_VERSION")),
        },
        "scene": 0,
        "materials": [{
            "name": "sinew",
            "pbrMetallicRoughness": {
                "baseColorFactor": [1.0, 1.0, 1.0, 1.0],
                "metallicFactor": 0.0,
                "roughnessFactor": 0.6,
            },
        }],
    });
    let (mesh, joints, animations, influence_sets) = if options.skinned {
        let parts = skinning::split(scene, weights)?;
        let prefix = DeformerStack::new(&scene.deformers[..parts.index], &[])?;
        let mesh = surface_mesh(&job, &prefix, options.resolution, options.max_vertices)?;
        let primitive = primitive(&mut builder, &mesh);
        let written = skinning::write_skin(&mut builder, &mut root, &parts, &mesh, primitive)?;
        (
            mesh,
            written.joints,
            written.animations,
            written.influence_sets,
        )
    } else {
        let stack = DeformerStack::new(&scene.deformers, weights)?;
        let mesh = surface_mesh(&job, &stack, options.resolution, options.max_vertices)?;
        let primitive = primitive(&mut builder, &mesh);
        root["meshes"] = json!([{ "name": "sinew surface", "primitives": [primitive] }]);
        root["nodes"] = json!([{ "name": "sinew surface", "mesh": 0 }]);
        root["scenes"] = json!([{ "nodes": [0] }]);
        (mesh, 0, 0, 0)
    };
    let (min, max) = min_max(&mesh.positions);
    Ok(Exported {
        bytes: builder.finish(root),
        vertices: mesh.positions.len(),
        triangles: mesh.triangles.len(),
        min,
        max,
        joints,
        animations,
        influence_sets,
        normal_fallbacks: mesh.normal_fallbacks,
    })
}

/// Packs the mesh's attributes and indices; returns the primitive's JSON.
fn primitive(builder: &mut BufferBuilder, mesh: &SurfaceMesh) -> Value {
    let position = builder.vec3(&mesh.positions, Target::Vertices, true);
    let normal = builder.vec3(&mesh.normals, Target::Vertices, false);
    let color = builder.vec3(&mesh.colors, Target::Vertices, false);
    let indices = builder.indices(&mesh.triangles);
    json!({
        "attributes": { "POSITION": position, "NORMAL": normal, "COLOR_0": color },
        "indices": indices,
        "material": 0,
        "mode": 4,
    })
}

/// Writes `bytes` to `path` atomically ([`crate::scene::write_atomic`]), so a reader never sees
/// half a file.
pub fn save_glb(path: &Path, bytes: &[u8]) -> Result<(), ExportError> {
    crate::scene::write_atomic(path, bytes).map_err(|error| ExportError::Write {
        file: path.display().to_string(),
        error,
    })
}
