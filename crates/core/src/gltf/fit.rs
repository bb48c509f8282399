//! Fitting an imported skeleton to a sculpt: one uniform scale, one rotation and one translation
//! applied to the whole skeleton and its clips, so a file authored in other units, another up axis
//! or elsewhere lands inside the shape.

use glam::{Quat, Vec3};

use crate::deform::{Pose, Skin};

/// A similarity `x ↦ scale · rotation · x + translation` in the world, applied to a skeleton.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SkeletonFit {
    /// Uniform scale (positive).
    pub scale: f32,
    /// Rotation about the world origin, applied before the translation.
    pub rotation: Quat,
    /// Translation, applied last.
    pub translation: Vec3,
}

impl Default for SkeletonFit {
    fn default() -> Self {
        Self {
            scale: 1.0,
            rotation: Quat::IDENTITY,
            translation: Vec3::ZERO,
        }
    }
}

impl SkeletonFit {
    /// Where the world point `p` goes.
    pub fn point(&self, p: Vec3) -> Vec3 {
        self.rotation * (p * self.scale) + self.translation
    }

    /// Moves `skin`'s skeleton by the fit: every joint's world position `p` (rest and posed) goes
    /// to [`point`](Self::point)`(p)` and every world rotation is turned by `rotation`. Roots take
    /// the whole fit; other joints only scale their local translation (their parent carries the
    /// turn). Clip keys follow the same rule (a root's translation keys take the whole fit, its
    /// rotation keys the turn; other joints' translation keys scale), so the clips play the same
    /// motion, fitted.
    pub fn apply(&self, skin: &mut Skin) {
        let rotation = self.rotation.normalize();
        let mut roots = Vec::new();
        for joint in &mut skin.joints {
            let root = joint.parent.is_none();
            for pose in [&mut joint.rest, &mut joint.posed] {
                self.pose(pose, root, rotation);
            }
            if root {
                roots.push(joint.name.clone());
            }
        }
        for clip in &mut skin.clips {
            for track in &mut clip.tracks {
                let root = roots.contains(&track.joint);
                for t in &mut track.translations {
                    *t = if root {
                        self.point(*t)
                    } else {
                        *t * self.scale
                    };
                }
                if root {
                    for r in &mut track.rotations {
                        *r = rotation * *r;
                    }
                }
            }
        }
    }

    fn pose(&self, pose: &mut Pose, root: bool, rotation: Quat) {
        if root {
            pose.translation = self.point(pose.translation);
            pose.rotation = rotation * pose.rotation;
        } else {
            pose.translation *= self.scale;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::deform::Joint;
    use crate::rig::{Clip, Interpolation, Track};

    /// A root at (1, 0, 0) turned 90° about z, and a child one unit along its parent's x.
    fn chain() -> Skin {
        let joint = |name: &str, parent, translation, rotation| {
            let pose = Pose {
                translation,
                rotation,
            };
            Joint {
                name: name.into(),
                parent,
                rest: pose,
                posed: pose,
                ..Joint::default()
            }
        };
        let turn = Quat::from_rotation_z(std::f32::consts::FRAC_PI_2);
        Skin {
            joints: vec![
                joint("root", None, Vec3::X, turn),
                joint("tip", Some(0), Vec3::X, Quat::IDENTITY),
            ],
            clips: vec![Clip {
                name: "move".into(),
                tracks: vec![
                    Track {
                        joint: "root".into(),
                        interpolation: Interpolation::Linear,
                        times: vec![0.0],
                        rotations: vec![turn],
                        translations: vec![Vec3::Y],
                    },
                    Track {
                        joint: "tip".into(),
                        interpolation: Interpolation::Linear,
                        times: vec![0.0],
                        rotations: vec![Quat::IDENTITY],
                        translations: vec![Vec3::Z],
                    },
                ],
            }],
            ..Skin::default()
        }
    }

    /// World positions of the rest joints, composed by hand.
    fn world(skin: &Skin) -> Vec<Vec3> {
        let root = &skin.joints[0].rest;
        let tip = &skin.joints[1].rest;
        vec![
            root.translation,
            root.rotation * tip.translation + root.translation,
        ]
    }

    #[test]
    fn every_joint_lands_where_the_fit_takes_its_world_position() {
        let mut skin = chain();
        let before = world(&skin);
        assert!((before[1] - Vec3::new(1.0, 1.0, 0.0)).length() < 1e-6);
        let fit = SkeletonFit {
            scale: 2.0,
            rotation: Quat::from_rotation_x(std::f32::consts::FRAC_PI_2),
            translation: Vec3::new(0.0, 0.0, 5.0),
        };
        fit.apply(&mut skin);
        let after = world(&skin);
        // (1, 1, 0) scaled to (2, 2, 0), turned about x to (2, 0, 2), moved up z to (2, 0, 7).
        assert!(
            (after[1] - Vec3::new(2.0, 0.0, 7.0)).length() < 1e-5,
            "{after:?}"
        );
        for (b, a) in before.iter().zip(&after) {
            assert!((fit.point(*b) - *a).length() < 1e-5);
        }
        assert_eq!(skin.joints[0].rest, skin.joints[0].posed);
        let keys = &skin.clips[0].tracks;
        assert!((keys[0].translations[0] - fit.point(Vec3::Y)).length() < 1e-6);
        assert!(
            (keys[0].rotations[0] - fit.rotation * chain().joints[0].rest.rotation).length() < 1e-6
        );
        assert_eq!(keys[1].translations[0], Vec3::Z * 2.0);
        assert_eq!(keys[1].rotations[0], Quat::IDENTITY);
    }

    #[test]
    fn the_default_fit_changes_nothing() {
        let mut skin = chain();
        SkeletonFit::default().apply(&mut skin);
        assert_eq!(skin, chain());
    }
}
