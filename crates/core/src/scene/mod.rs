//! The scene file: what a person authored, saved as versioned RON, and nothing derived.
//!
//! [`Scene::from_ron`] parses and validates (errors name line and column, or the field path);
//! [`Scene::save`] writes atomically; [`Scene::compile`] turns the brushes into a flat program.

mod file;
mod preserve;
mod ron_tree;
mod settings;

pub use file::{SceneError, write_atomic};
pub use settings::{
    DEFAULT_FRAME_RATE, HULL_RESOLUTION_RANGE, Light, MAX_ITERATIONS_LIMIT, MAX_RESOLUTION,
    RenderSettings, check_resolution,
};

use crate::brush::{Brush, Shape};
use crate::camera::Camera;
use crate::deform::Deformer;
use crate::ir::{CompileError, Program, compile_brushes, compile_edits};
use crate::validate::{FieldPath, Validate, ValidationError};
use serde::{Deserialize, Serialize};

/// The scene format version this build reads and writes.
pub const SCENE_VERSION: u32 = 1;
/// Most brushes a scene may hold, counting those inside groups.
pub const MAX_BRUSHES: usize = 1024;
/// Most deformers a scene's stack may hold.
pub const MAX_DEFORMERS: usize = 64;
/// Largest scene file, in bytes, that loading accepts.
pub const MAX_FILE_BYTES: u64 = 16 * 1024 * 1024;

/// The embedded default scene: a small dinosaur-like creature.
pub const DEFAULT_SCENE_RON: &str = include_str!("../../../../assets/scenes/creature.ron");

/// One project: brushes, camera, light and render settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scene {
    /// Format version; must be [`SCENE_VERSION`].
    pub version: u32,
    /// The camera renders look through.
    #[serde(default)]
    pub camera: Camera,
    /// Key light, sky and background.
    #[serde(default)]
    pub light: Light,
    /// Image size and tracing limits.
    #[serde(default)]
    pub render: RenderSettings,
    /// The brushes, joined in order.
    pub brushes: Vec<Brush>,
    /// Deformations applied to the shape, in order (`deformers[0]` acts first).
    #[serde(default)]
    pub deformers: Vec<Deformer>,
    /// Brushes that live in deformed space, joined in order (each by its own op and blend) onto
    /// the deformed shape: geometry added to a posed shape.
    #[serde(default)]
    pub deformed_brushes: Vec<Brush>,
}

impl Scene {
    /// The embedded default scene.
    ///
    /// # Panics
    /// Never in a released build: a test checks that the embedded file loads.
    pub fn default_scene() -> Self {
        Self::from_ron(DEFAULT_SCENE_RON, "<embedded default>")
            .expect("the embedded default scene is valid (checked by a test)")
    }

    /// Compiles the brushes into a flat program.
    pub fn compile(&self) -> Result<Program, CompileError> {
        compile_brushes(&self.brushes, &FieldPath::root().field("brushes"))
    }

    /// Compiles the deformed-space brushes into a program whose input is the deformed shape's
    /// value; `None` when there are none.
    pub fn compile_edits(&self) -> Result<Option<Program>, CompileError> {
        if self.deformed_brushes.is_empty() {
            return Ok(None);
        }
        compile_edits(
            &self.deformed_brushes,
            &FieldPath::root().field("deformed_brushes"),
        )
        .map(Some)
    }

    /// Number of brushes, counting those inside groups (groups count as brushes too).
    pub fn brush_count(&self) -> usize {
        fn count(list: &[Brush]) -> usize {
            list.iter()
                .map(|b| match &b.shape {
                    Shape::Group { brushes } => 1 + count(brushes),
                    _ => 1,
                })
                .sum()
        }
        count(&self.brushes) + count(&self.deformed_brushes)
    }
}

impl Validate for Scene {
    fn validate(&self, path: &FieldPath) -> Result<(), ValidationError> {
        if self.version != SCENE_VERSION {
            return Err(path.field("version").error(format!(
                "this build reads version {SCENE_VERSION} scenes, found version {}",
                self.version
            )));
        }
        self.camera.validate(&path.field("camera"))?;
        self.light.validate(&path.field("light"))?;
        self.render.validate(&path.field("render"))?;
        let brushes = path.field("brushes");
        if self.brushes.is_empty() {
            return Err(brushes.error("a scene needs at least one brush"));
        }
        let n = self.brush_count();
        if n > MAX_BRUSHES {
            return Err(brushes.error(format!(
                "at most {MAX_BRUSHES} brushes are allowed, found {n}"
            )));
        }
        for (i, brush) in self.brushes.iter().enumerate() {
            brush.validate(&brushes.index(i))?;
        }
        let edits = path.field("deformed_brushes");
        for (i, brush) in self.deformed_brushes.iter().enumerate() {
            brush.validate(&edits.index(i))?;
        }
        let deformers = path.field("deformers");
        if self.deformers.len() > MAX_DEFORMERS {
            return Err(deformers.error(format!(
                "at most {MAX_DEFORMERS} deformers are allowed, found {}",
                self.deformers.len()
            )));
        }
        for (i, deformer) in self.deformers.iter().enumerate() {
            deformer.validate(&deformers.index(i))?;
        }
        Ok(())
    }
}
