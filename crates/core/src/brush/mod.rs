//! SDF brushes as a person authors them: a primitive [`Shape`] with a rigid [`Transform`], a
//! colour, the CSG operation that joins it to the brushes before it, and optional modifiers.
//!
//! `sdf` holds the distance functions, `shape` the primitive parameters, and [`Brush`] the rest.
//! Brushes compile into a flat [`crate::ir::Program`]; nothing here is evaluated directly.

mod sdf;
mod shape;
mod transform;

pub use crate::id::BrushId;
pub use sdf::{
    box_distance, capsule_distance, cone_distance, cylinder_distance, ellipsoid_distance,
    rounded_box_distance, sphere_distance, torus_distance,
};
pub use shape::Shape;
pub use transform::Transform;

use crate::validate::{FieldPath, Validate, ValidationError};
use glam::{UVec3, Vec3};
use serde::{Deserialize, Serialize};

/// Most copies a [`Repeat`] may make along one axis on each side of the original.
pub const MAX_REPEAT_COUNT: u32 = 64;
/// Most octaves a [`Displace`] may sum.
pub const MAX_NOISE_OCTAVES: u32 = 6;

/// One brush: a shape placed in space with a colour, joined to the brushes before it.
///
/// Equality compares what was authored and ignores [`Brush::id`].
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Brush {
    /// Which brush this is, for selections, undo and compiled constant ranges; never saved
    /// (loading gives each brush a fresh one).
    #[serde(skip)]
    pub id: BrushId,
    /// A name for the outliner; not used by evaluation.
    #[serde(default)]
    pub name: String,
    /// What the brush is.
    pub shape: Shape,
    /// Where the brush is: rotation, uniform scale, translation.
    #[serde(default)]
    pub transform: Transform,
    /// Linear RGB material colour in [0, 1].
    #[serde(default = "default_color")]
    pub color: Vec3,
    /// How this brush joins the brushes listed before it (ignored for the first of a list).
    #[serde(default)]
    pub op: CsgOp,
    /// Smooth blend radius k of the join, in world units; 0 joins sharply.
    #[serde(default)]
    pub blend: f32,
    /// Finite copies of the shape on a grid, in the brush's own frame (applied first).
    #[serde(default)]
    pub repeat: Option<Repeat>,
    /// Bounded noise added to the distance for surface detail (applied after `repeat`).
    #[serde(default)]
    pub displace: Option<Displace>,
    /// Hollows the shape into a shell of this thickness in world units (applied last).
    #[serde(default)]
    pub shell: Option<f32>,
}

fn default_color() -> Vec3 {
    Vec3::splat(0.8)
}

impl Brush {
    /// A brush of `shape` at the origin, unioned, with the default colour and no modifiers.
    pub fn new(shape: Shape) -> Self {
        Self {
            id: BrushId::fresh(),
            name: String::new(),
            shape,
            transform: Transform::default(),
            color: default_color(),
            op: CsgOp::Union,
            blend: 0.0,
            repeat: None,
            displace: None,
            shell: None,
        }
    }

    /// This brush with a fresh identity, and fresh ones for the brushes of its group: a
    /// duplicate that a selection or undo step can tell apart from the original.
    pub fn with_fresh_ids(mut self) -> Self {
        self.refresh_ids();
        self
    }

    fn refresh_ids(&mut self) {
        self.id = BrushId::fresh();
        if let Shape::Group { brushes } = &mut self.shape {
            brushes.iter_mut().for_each(Brush::refresh_ids);
        }
    }

    /// This brush moved to `translation`.
    pub fn at(mut self, translation: Vec3) -> Self {
        self.transform.translation = translation;
        self
    }

    /// This brush with colour `color`.
    pub fn colored(mut self, color: Vec3) -> Self {
        self.color = color;
        self
    }

    /// This brush joined by `op` with blend radius `blend`.
    pub fn joined(mut self, op: CsgOp, blend: f32) -> Self {
        self.op = op;
        self.blend = blend;
        self
    }
}

impl PartialEq for Brush {
    fn eq(&self, other: &Self) -> bool {
        // Every field is named, so a new field cannot be left out of equality by accident.
        let Self {
            id: _,
            name,
            shape,
            transform,
            color,
            op,
            blend,
            repeat,
            displace,
            shell,
        } = self;
        *name == other.name
            && *shape == other.shape
            && *transform == other.transform
            && *color == other.color
            && *op == other.op
            && *blend == other.blend
            && *repeat == other.repeat
            && *displace == other.displace
            && *shell == other.shell
    }
}

/// How a brush joins the brushes before it in its list.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum CsgOp {
    /// Adds the brush: min of the distances.
    #[default]
    Union,
    /// Carves the brush away: max(a, −b).
    Subtract,
    /// Keeps only the overlap: max(a, b).
    Intersect,
}

/// Finite domain repetition: copies of the shape every `period` along each axis.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Repeat {
    /// Spacing of the copies along x, y, z in the brush's frame.
    pub period: Vec3,
    /// Copies on each side of the original along x, y, z (0 = no repetition on that axis).
    pub count: UVec3,
}

/// Bounded noise displacement: the distance plus at most `amplitude` of smooth noise.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Displace {
    /// Largest change of the distance, in world units.
    pub amplitude: f32,
    /// Spatial frequency of the first octave, in cycles per radian of the brush frame.
    pub frequency: f32,
    /// Number of octaves, each at twice the frequency and half the amplitude of the last.
    #[serde(default = "default_octaves")]
    pub octaves: u32,
    /// Seed that picks the orientation and phase of each octave.
    #[serde(default)]
    pub seed: u32,
}

fn default_octaves() -> u32 {
    3
}

impl Validate for Brush {
    fn validate(&self, path: &FieldPath) -> Result<(), ValidationError> {
        self.shape.validate(&path.field("shape"))?;
        self.transform.validate(&path.field("transform"))?;
        let color = path.field("color");
        color.finite_vec(self.color)?;
        if self.color.min_element() < 0.0 || self.color.max_element() > 1.0 {
            return Err(color.error(format!(
                "each channel must be in [0, 1], found {}",
                self.color
            )));
        }
        path.field("blend").non_negative(self.blend)?;
        if let Some(repeat) = &self.repeat {
            repeat.validate(&path.field("repeat"))?;
        }
        if let Some(displace) = &self.displace {
            displace.validate(&path.field("displace"))?;
        }
        if let Some(shell) = self.shell {
            path.field("shell").positive(shell)?;
        }
        Ok(())
    }
}

impl Validate for Repeat {
    fn validate(&self, path: &FieldPath) -> Result<(), ValidationError> {
        path.field("period").positive_vec(self.period)?;
        let count = path.field("count");
        if self.count.max_element() > MAX_REPEAT_COUNT {
            return Err(count.error(format!(
                "at most {MAX_REPEAT_COUNT} copies per side, found {}",
                self.count
            )));
        }
        Ok(())
    }
}

impl Validate for Displace {
    fn validate(&self, path: &FieldPath) -> Result<(), ValidationError> {
        path.field("amplitude").positive(self.amplitude)?;
        path.field("frequency").positive(self.frequency)?;
        let octaves = path.field("octaves");
        if self.octaves == 0 || self.octaves > MAX_NOISE_OCTAVES {
            return Err(octaves.error(format!(
                "must be between 1 and {MAX_NOISE_OCTAVES}, found {}",
                self.octaves
            )));
        }
        Ok(())
    }
}
