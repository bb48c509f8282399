//! glTF 2.0 in and out: skeletons and animation clips from `.gltf`/`.glb` files, and the
//! (posed or skinned) surface as a `.glb` mesh.
//!
//! Import reads a file with its buffers ([`GltfFile`], size-limited), turns one skin's joints into
//! a [`Skin`](crate::deform::Skin) (`skeleton`), its animations into [`Clip`](crate::rig::Clip)s
//! (`clips`), and either returns the new skin or maps the clips onto a scene's skin by joint name
//! (`merge`). Export polygonises the shape (`mesh`), packs attributes into a binary buffer
//! (`glb`), and writes either the posed surface or the rest surface with skin weights, joints and
//! animations (`export`, `skinning`). The mapping rules are in `docs/gltf.md`.

mod base64;
mod checks;
mod clips;
mod export;
mod fit;
mod glb;
mod import;
mod merge;
mod mesh;
mod skeleton;
mod skinning;
mod source;
mod warning;

#[cfg(test)]
mod tests;

pub use export::{
    ExportError, ExportOptions, Exported, MAX_EXPORT_VERTICES, export_scene, save_glb,
};
pub use fit::SkeletonFit;
pub use import::{
    ImportError, ImportOptions, ImportReport, ImportedSkin, import_into_scene, import_skin,
};
pub use merge::{MergeReport, merge_clips};
pub use source::{GltfFile, MAX_GLTF_BYTES};
pub use warning::ImportWarning;
