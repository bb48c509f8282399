//! Light and render settings of a scene.

use crate::validate::{FieldPath, Validate, ValidationError};
use glam::Vec3;
use serde::{Deserialize, Serialize};

/// Largest image width or height a scene may ask for.
pub const MAX_RESOLUTION: u32 = 8192;
/// Most sphere-tracing iterations a scene may ask for per ray.
pub const MAX_ITERATIONS_LIMIT: u32 = 100_000;

/// The key light, sky and background.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[serde(default)]
pub struct Light {
    /// Direction *towards* the key light (need not be unit length).
    pub direction: Vec3,
    /// Linear RGB colour of the key light.
    pub color: Vec3,
    /// Key light strength.
    pub intensity: f32,
    /// Linear RGB of the sky light that fills shadows.
    pub sky_color: Vec3,
    /// Penumbra sharpness of soft shadows (larger is harder); 0 turns shadows off.
    pub shadow_hardness: f32,
    /// Whether to darken creases by ambient occlusion.
    pub ambient_occlusion: bool,
    /// Background colour at the horizon (linear RGB).
    pub background_horizon: Vec3,
    /// Background colour straight up (linear RGB).
    pub background_zenith: Vec3,
}

impl Default for Light {
    fn default() -> Self {
        Self {
            direction: Vec3::new(0.6, 1.0, 0.5),
            color: Vec3::new(1.0, 0.95, 0.85),
            intensity: 1.1,
            sky_color: Vec3::new(0.35, 0.45, 0.6),
            shadow_hardness: 12.0,
            ambient_occlusion: true,
            background_horizon: Vec3::new(0.75, 0.78, 0.82),
            background_zenith: Vec3::new(0.32, 0.42, 0.58),
        }
    }
}

/// Image size and sphere-tracing limits.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[serde(default)]
pub struct RenderSettings {
    /// Image width in pixels.
    pub width: u32,
    /// Image height in pixels.
    pub height: u32,
    /// Most sphere-tracing iterations per ray before it is counted as out of iterations.
    pub max_iterations: u32,
    /// A ray hits when its safe step falls below this many pixel footprints at its distance.
    pub hit_threshold: f32,
    /// Rays stop at this distance from the eye.
    pub max_distance: f32,
    /// Frames per second of animation: `sinew render --frame N` poses the scene at time
    /// `N / frame_rate` seconds.
    pub frame_rate: f32,
    /// Grid cells along the longest axis of the hull the curved methods start from, when the
    /// scene needs a finer hull than the default (thin parts bent far, such as a tail curled
    /// onto the head); `sinew render --hull-res` overrides it.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub hull_resolution: Option<u32>,
}

/// The range `RenderSettings::hull_resolution` must lie in.
pub const HULL_RESOLUTION_RANGE: std::ops::RangeInclusive<u32> = 4..=256;

/// The frame rate of scenes that do not set one.
pub const DEFAULT_FRAME_RATE: f32 = 24.0;

impl RenderSettings {
    /// The animation time, in seconds, of frame `frame`.
    pub fn frame_time(&self, frame: u32) -> f32 {
        (f64::from(frame) / f64::from(self.frame_rate)) as f32
    }
}

impl Default for RenderSettings {
    fn default() -> Self {
        Self {
            width: 512,
            height: 512,
            max_iterations: 256,
            hit_threshold: 0.5,
            max_distance: 100.0,
            frame_rate: DEFAULT_FRAME_RATE,
            hull_resolution: None,
        }
    }
}

fn check_color(path: &FieldPath, c: Vec3) -> Result<(), ValidationError> {
    path.finite_vec(c)?;
    if c.min_element() < 0.0 {
        return Err(path.error(format!("colour channels must not be negative, found {c}")));
    }
    Ok(())
}

impl Validate for Light {
    fn validate(&self, path: &FieldPath) -> Result<(), ValidationError> {
        path.field("direction").nonzero_vec(self.direction)?;
        check_color(&path.field("color"), self.color)?;
        path.field("intensity").non_negative(self.intensity)?;
        check_color(&path.field("sky_color"), self.sky_color)?;
        path.field("shadow_hardness")
            .non_negative(self.shadow_hardness)?;
        check_color(&path.field("background_horizon"), self.background_horizon)?;
        check_color(&path.field("background_zenith"), self.background_zenith)?;
        Ok(())
    }
}

/// Checks an image size against [`MAX_RESOLUTION`].
pub fn check_resolution(path: &FieldPath, width: u32, height: u32) -> Result<(), ValidationError> {
    for (name, v) in [("width", width), ("height", height)] {
        if v == 0 || v > MAX_RESOLUTION {
            return Err(path.field(name).error(format!(
                "must be between 1 and {MAX_RESOLUTION} pixels, found {v}"
            )));
        }
    }
    Ok(())
}

impl Validate for RenderSettings {
    fn validate(&self, path: &FieldPath) -> Result<(), ValidationError> {
        check_resolution(path, self.width, self.height)?;
        let it = path.field("max_iterations");
        if self.max_iterations == 0 || self.max_iterations > MAX_ITERATIONS_LIMIT {
            return Err(it.error(format!(
                "must be between 1 and {MAX_ITERATIONS_LIMIT}, found {}",
                self.max_iterations
            )));
        }
        path.field("hit_threshold").positive(self.hit_threshold)?;
        path.field("max_distance").positive(self.max_distance)?;
        path.field("frame_rate").positive(self.frame_rate)?;
        if let Some(r) = self.hull_resolution
            && !HULL_RESOLUTION_RANGE.contains(&r)
        {
            return Err(path.field("hull_resolution").error(format!(
                "must be within {}..={}, found {r}",
                HULL_RESOLUTION_RANGE.start(),
                HULL_RESOLUTION_RANGE.end()
            )));
        }
        Ok(())
    }
}
