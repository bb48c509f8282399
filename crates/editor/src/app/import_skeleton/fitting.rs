//! The fitting controls of a glTF skeleton import: uniform scale, up-axis conversion, a turn
//! about the up axis in quarter turns, and a translation, as one [`SkeletonFit`]; "Fit to
//! shape", which scales and places the skeleton's bounds inside the shape's; and how many
//! joints land inside the shape (the field below zero at the joint, on the CPU).

use crate::app::rig::skeleton::{self, Space};
use glam::{Quat, Vec3};
use sinew_core::bounds::Aabb;
use sinew_core::deform::Skin;
use sinew_core::gltf::SkeletonFit;
use sinew_core::ir::Program;
use std::f32::consts::FRAC_PI_2;

/// "Fit to shape" leaves this fraction of the shape's box around the skeleton's (its bounds take
/// 80 % of the shape's on the tightest axis), since a shape's box is larger than the shape.
pub const FIT_MARGIN: f32 = 0.8;
/// Skeleton extents below this (in the file's units) are flat: that axis does not limit the scale.
const FLAT: f32 = 1e-6;
/// The smallest and largest scale the window offers.
pub const SCALE_RANGE: std::ops::RangeInclusive<f32> = 1e-4..=1e4;

/// How the file's up axis becomes sinew's (+y up).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum UpAxis {
    /// As the file has it (glTF is +y up, as sinew).
    #[default]
    AsIs,
    /// The file's +y becomes +z (a quarter turn about x).
    YToZ,
    /// The file's +z becomes +y (a file authored z-up).
    ZToY,
}

impl UpAxis {
    /// Every choice, in the order the window lists them.
    pub const ALL: [UpAxis; 3] = [UpAxis::AsIs, UpAxis::YToZ, UpAxis::ZToY];

    /// The window's name of the choice.
    pub fn label(self) -> &'static str {
        match self {
            UpAxis::AsIs => "As in the file",
            UpAxis::YToZ => "Y-up to Z-up",
            UpAxis::ZToY => "Z-up to Y-up",
        }
    }

    /// The rotation that converts the axes.
    pub fn rotation(self) -> Quat {
        match self {
            UpAxis::AsIs => Quat::IDENTITY,
            UpAxis::YToZ => Quat::from_rotation_x(FRAC_PI_2),
            UpAxis::ZToY => Quat::from_rotation_x(-FRAC_PI_2),
        }
    }
}

/// What the fitting window's controls hold.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FitControls {
    /// Uniform scale.
    pub scale: f32,
    /// The up-axis conversion.
    pub up: UpAxis,
    /// Quarter turns about sinew's up axis (+y), 0 to 3, after the conversion.
    pub quarter_turns: u8,
    /// Where the file's origin goes, after the scale and turns.
    pub translation: Vec3,
}

impl Default for FitControls {
    fn default() -> Self {
        Self {
            scale: 1.0,
            up: UpAxis::AsIs,
            quarter_turns: 0,
            translation: Vec3::ZERO,
        }
    }
}

impl FitControls {
    /// The rotation of the conversion and the turns.
    pub fn rotation(&self) -> Quat {
        Quat::from_rotation_y(f32::from(self.quarter_turns % 4) * FRAC_PI_2) * self.up.rotation()
    }

    /// The fit these controls make.
    pub fn fit(&self) -> SkeletonFit {
        SkeletonFit {
            scale: self.scale,
            rotation: self.rotation(),
            translation: self.translation,
        }
    }

    /// Sets the scale and translation so the bounds of `joints` (world rest positions in the
    /// file, turned as the controls turn them) sit centred in `shape`, taking [`FIT_MARGIN`] of
    /// it on the tightest axis. `false` (nothing changed) when the shape's box is not finite or
    /// the skeleton has no extent.
    pub fn fit_to(&mut self, joints: &[Vec3], shape: &Aabb) -> bool {
        if !shape.is_finite() || shape.is_empty() || joints.is_empty() {
            return false;
        }
        let rotation = self.rotation();
        let turned = joints.iter().fold(Aabb::empty(), |b, p| {
            b.union(&Aabb::new(rotation * *p, rotation * *p))
        });
        let (have, want) = (turned.size(), shape.size());
        let scale = (0..3)
            .filter(|&a| have[a] > FLAT)
            .map(|a| FIT_MARGIN * want[a] / have[a])
            .reduce(f32::min);
        let Some(scale) = scale.filter(|s| s.is_finite() && *s > 0.0) else {
            return false;
        };
        self.scale = scale.clamp(*SCALE_RANGE.start(), *SCALE_RANGE.end());
        self.translation = shape.center() - turned.center() * self.scale;
        true
    }
}

/// The world rest positions of `skin`'s joints.
pub fn rest_positions(skin: &Skin) -> Vec<Vec3> {
    skeleton::world_frames(skin, Space::Rest)
        .into_iter()
        .map(|(_, p)| p)
        .collect()
}

/// Which of `points` lie inside the shape `program` draws (its field below zero there).
pub fn inside(program: &Program, points: &[Vec3]) -> Vec<bool> {
    points.iter().map(|p| program.distance(*p) < 0.0).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fit_to_centres_the_skeleton_in_the_shape_with_the_margin_on_the_tight_axis() {
        // A skeleton 2 tall and 1 wide at x = 10, flat in z; a shape 1 × 4 × 1 around (0, 2, 0).
        let joints = [Vec3::new(10.0, 0.0, 0.0), Vec3::new(11.0, 2.0, 0.0)];
        let shape = Aabb::new(Vec3::new(-0.5, 0.0, -0.5), Vec3::new(0.5, 4.0, 0.5));
        let mut c = FitControls::default();
        assert!(c.fit_to(&joints, &shape));
        // x limits it: 0.8 · 1 / 1 (y would allow 0.8 · 4 / 2 = 1.6).
        assert!((c.scale - 0.8).abs() < 1e-6, "{}", c.scale);
        let fit = c.fit();
        let mid = fit.point(Vec3::new(10.5, 1.0, 0.0));
        assert!((mid - shape.center()).length() < 1e-5, "{mid}");
        for p in joints {
            assert!(shape.contains(fit.point(p)));
        }
    }

    #[test]
    fn the_turns_and_axis_conversion_compose_about_the_up_axis() {
        let c = FitControls {
            up: UpAxis::ZToY,
            quarter_turns: 1,
            ..FitControls::default()
        };
        // The file's +z becomes +y; a quarter turn about y then takes +x to −z.
        assert!((c.rotation() * Vec3::Z - Vec3::Y).length() < 1e-6);
        assert!((c.rotation() * Vec3::X - Vec3::NEG_Z).length() < 1e-6);
        assert!((UpAxis::YToZ.rotation() * Vec3::Y - Vec3::Z).length() < 1e-6);
        let mut flat = FitControls::default();
        assert!(!flat.fit_to(&[Vec3::ONE, Vec3::ONE], &Aabb::new(Vec3::ZERO, Vec3::ONE)));
        assert!(!flat.fit_to(&[Vec3::ZERO, Vec3::ONE], &Aabb::everything()));
    }
}
