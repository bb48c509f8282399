//! The authored settings of a skin's weight computation (the weights themselves are derived).

use serde::{Deserialize, Serialize};

use super::BbwSettings;
use crate::validate::{FieldPath, Validate, ValidationError};

/// Fewest grid cells along the longest axis a skin may ask for.
pub const MIN_WEIGHT_RESOLUTION: u32 = 4;
/// Most grid cells along the longest axis a skin may ask for (128³ nodes take minutes).
pub const MAX_WEIGHT_RESOLUTION: u32 = 128;

/// How finely a skin's bounded biharmonic weights are computed: `weights:
/// WeightSettings(resolution: 48)` in a `Skin`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[serde(default)]
pub struct WeightSettings {
    /// Grid cells along the longest axis of the shape's bounds.
    pub resolution: u32,
}

impl Default for WeightSettings {
    fn default() -> Self {
        Self {
            resolution: BbwSettings::default().resolution,
        }
    }
}

impl WeightSettings {
    /// The solver settings these stand for (the solver's other settings at their defaults).
    pub fn bbw(&self) -> BbwSettings {
        BbwSettings {
            resolution: self.resolution,
            ..BbwSettings::default()
        }
    }
}

impl Validate for WeightSettings {
    fn validate(&self, path: &FieldPath) -> Result<(), ValidationError> {
        if !(MIN_WEIGHT_RESOLUTION..=MAX_WEIGHT_RESOLUTION).contains(&self.resolution) {
            return Err(path.field("resolution").error(format!(
                "must be between {MIN_WEIGHT_RESOLUTION} and {MAX_WEIGHT_RESOLUTION} cells, found {}",
                self.resolution
            )));
        }
        Ok(())
    }
}
