//! Core of sinew: SDF brushes, the flat program they compile to, its CPU interpreter, deformers
//! and the CPU reference tracers. No GPU, no UI.
//!
//! ```
//! use sinew_core::scene::Scene;
//! let scene = Scene::default_scene();
//! let program = scene.compile().unwrap();
//! // The default creature is solid somewhere near the origin and empty far away.
//! assert!(program.distance(glam::Vec3::new(0.0, 50.0, 0.0)) > 10.0);
//! ```
#![warn(missing_docs)]

pub mod bounds;
pub mod brush;
pub mod camera;
pub mod deform;
pub mod eval;
pub mod gltf;
pub mod hull;
pub mod id;
pub mod image;
pub mod ir;
pub mod live;
pub mod noise;
pub mod read;
pub mod rig;
pub mod scene;
pub mod trace;
pub mod validate;
