//! Skinning over a skeleton: linear blend (LBS) or dual-quaternion (DQS), with the weight
//! gradients' share of the Jacobian.
//!
//! The scene holds the skeleton ([`Skin`]); [`SkinDeformer`] pairs it with a [`WeightField`] at
//! run time, since weights are derived data.

use glam::{DMat3, DQuat, DVec3, Mat3, Quat, Vec3};
use serde::{Deserialize, Serialize};

use super::{Deform, Evaluation, Support, WeightField, outer};
use crate::id::{DeformerId, JointId, partial_eq_ignoring_id};
use crate::rig::{Clip, WeightSettings};
use crate::validate::{FieldPath, Validate, ValidationError};

/// A rigid transform, `p ↦ rotation · p + translation`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[serde(default)]
pub struct Pose {
    /// Translation, applied after the rotation.
    pub translation: Vec3,
    /// Rotation as a quaternion; any nonzero length (it is normalized).
    pub rotation: Quat,
}

impl Default for Pose {
    fn default() -> Self {
        Self {
            translation: Vec3::ZERO,
            rotation: Quat::IDENTITY,
        }
    }
}

/// One joint of a skeleton, placed relative to its parent.
///
/// In a scene file `posed` may be left out: the joint then stays at its rest transform.
#[derive(Debug, Clone, Serialize, Deserialize, Default)]
#[serde(from = "JointFile", into = "JointFile")]
pub struct Joint {
    /// Which joint this is (runtime only: never saved, ignored by equality).
    pub id: JointId,
    /// The joint's name, unique within its skeleton; clips and glTF files name joints by it.
    pub name: String,
    /// Index of the parent joint, which must come earlier in the list; `None` for a root.
    pub parent: Option<u32>,
    /// The joint's transform relative to its parent in the rest pose (the undeformed shape).
    pub rest: Pose,
    /// The joint's transform relative to its parent in the posed skeleton.
    pub posed: Pose,
}

partial_eq_ignoring_id!(Joint {
    name,
    parent,
    rest,
    posed
});

/// A [`Joint`] as the scene file spells it: `posed` is optional and defaults to `rest`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
#[serde(default)]
#[serde(rename = "Joint")]
struct JointFile {
    name: String,
    parent: Option<u32>,
    rest: Pose,
    #[serde(skip_serializing_if = "Option::is_none", with = "implicit_some")]
    posed: Option<Pose>,
}

/// `posed: Pose(…)` in the file rather than `posed: Some(Pose(…))`; left out means `None`.
mod implicit_some {
    use super::Pose;
    use serde::{Deserialize, Deserializer, Serialize, Serializer};

    pub fn serialize<S: Serializer>(value: &Option<Pose>, s: S) -> Result<S::Ok, S::Error> {
        match value {
            Some(pose) => pose.serialize(s),
            None => s.serialize_none(),
        }
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Option<Pose>, D::Error> {
        Pose::deserialize(d).map(Some)
    }
}

impl From<JointFile> for Joint {
    fn from(f: JointFile) -> Self {
        Self {
            id: JointId::fresh(),
            name: f.name,
            parent: f.parent,
            rest: f.rest,
            posed: f.posed.unwrap_or(f.rest),
        }
    }
}

impl From<Joint> for JointFile {
    fn from(j: Joint) -> Self {
        Self {
            name: j.name,
            parent: j.parent,
            rest: j.rest,
            posed: (j.posed != j.rest).then_some(j.posed),
        }
    }
}

/// How joint transforms are blended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub enum SkinMode {
    /// Linear blend skinning: a weighted sum of the joints' transformed points.
    #[default]
    Lbs,
    /// Dual-quaternion skinning: blend the joints' dual quaternions, normalize, then transform;
    /// avoids LBS's collapsing joints.
    Dqs,
}

/// A skeleton that deforms space: each joint carries the space near it from its rest transform
/// to its posed transform.
#[derive(Debug, Clone, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
#[serde(default)]
pub struct Skin {
    /// Which deformer this is (runtime only: never saved, ignored by equality).
    #[serde(skip)]
    pub id: DeformerId,
    /// The joints, parents before children.
    pub joints: Vec<Joint>,
    /// How the joints' transforms are blended.
    pub mode: SkinMode,
    /// Animation clips that pose the joints over time (`sinew render --frame`).
    pub clips: Vec<Clip>,
    /// How finely the skinning weights are computed (the weights are derived, never stored).
    #[serde(skip_serializing_if = "is_default")]
    pub weights: WeightSettings,
}

partial_eq_ignoring_id!(Skin {
    joints,
    mode,
    clips,
    weights
});

fn is_default(w: &WeightSettings) -> bool {
    *w == WeightSettings::default()
}

impl Validate for Pose {
    fn validate(&self, path: &FieldPath) -> Result<(), ValidationError> {
        path.field("translation").finite_vec(self.translation)?;
        let rotation = path.field("rotation");
        if !self.rotation.is_finite() {
            return Err(rotation.error(format!(
                "must have finite components, found {}",
                self.rotation
            )));
        }
        if self.rotation.length() < 1e-6 {
            return Err(rotation.error(format!(
                "must not be a zero quaternion, found {}",
                self.rotation
            )));
        }
        Ok(())
    }
}

/// Most joints a skin may have: more than any rig sinew is meant for (the sample fox has 24), and
/// the bound on the work and memory that skinning weights take per grid node. Scene loading and
/// glTF import both refuse more.
pub const MAX_JOINTS: usize = 256;

/// Bones shorter than this (a child's rest offset from its parent) are an error: a bone of
/// zero length has no direction to weigh space along.
pub const MIN_BONE_LENGTH: f32 = 1e-5;

impl Validate for Skin {
    fn validate(&self, path: &FieldPath) -> Result<(), ValidationError> {
        let joints = path.field("joints");
        if self.joints.len() > MAX_JOINTS {
            return Err(joints.error(format!(
                "a skin may have at most {MAX_JOINTS} joints, found {}",
                self.joints.len()
            )));
        }
        for (index, joint) in self.joints.iter().enumerate() {
            let at = joints.index(index);
            if joint.name.trim().is_empty() {
                return Err(at.field("name").error("a joint needs a name"));
            }
            if let Some(first) = self.joints[..index]
                .iter()
                .position(|j| j.name == joint.name)
            {
                return Err(at.field("name").error(format!(
                    "duplicate joint name {:?} (also joint {first})",
                    joint.name
                )));
            }
            if let Some(parent) = joint.parent {
                let parent_at = at.field("parent");
                if parent as usize >= self.joints.len() {
                    return Err(parent_at.error(format!(
                        "names joint {parent}, but there are only {} joints",
                        self.joints.len()
                    )));
                }
                if parent as usize >= index {
                    return Err(parent_at.error(match self.cycle_from(index) {
                        Some(cycle) => format!("the parents form a cycle: {cycle}"),
                        None => format!(
                            "must name an earlier joint (below {index}), found {parent}: list parents before their children"
                        ),
                    }));
                }
                if joint.rest.translation.length() < MIN_BONE_LENGTH {
                    return Err(at.field("rest").field("translation").error(format!(
                        "the bone from {:?} to {:?} has zero length; place the joint away from its parent",
                        self.joints[parent as usize].name, joint.name
                    )));
                }
            }
            joint.rest.validate(&at.field("rest"))?;
            joint.posed.validate(&at.field("posed"))?;
        }
        self.weights.validate(&path.field("weights"))?;
        let clips = path.field("clips");
        for (c, clip) in self.clips.iter().enumerate() {
            let at = clips.index(c);
            if let Some(first) = self.clips[..c].iter().position(|o| o.name == clip.name) {
                return Err(at.field("name").error(format!(
                    "duplicate clip name {:?} (also clip {first})",
                    clip.name
                )));
            }
            let tracks = at.field("tracks");
            for (t, track) in clip.tracks.iter().enumerate() {
                let track_at = tracks.index(t);
                if !self.joints.iter().any(|j| j.name == track.joint) {
                    return Err(track_at.field("joint").error(format!(
                        "names joint {:?}, which the skeleton does not have",
                        track.joint
                    )));
                }
                if let Some(first) = clip.tracks[..t].iter().position(|o| o.joint == track.joint) {
                    return Err(track_at.field("joint").error(format!(
                        "joint {:?} already has a track in this clip (track {first})",
                        track.joint
                    )));
                }
                track.validate_keys(&track_at)?;
            }
        }
        Ok(())
    }
}

impl Skin {
    /// Whether every joint's posed transform equals its rest transform, so the skin moves no
    /// point (whatever its weights).
    pub fn is_at_rest(&self) -> bool {
        self.joints.iter().all(|j| j.posed == j.rest)
    }

    /// The chain of names around a parent cycle through joint `start`, if there is one.
    fn cycle_from(&self, start: usize) -> Option<String> {
        let mut seen = vec![start];
        let mut at = start;
        while let Some(parent) = self.joints[at].parent {
            let parent = parent as usize;
            if parent >= self.joints.len() {
                return None;
            }
            if let Some(pos) = seen.iter().position(|&s| s == parent) {
                let mut names: Vec<&str> = seen[pos..]
                    .iter()
                    .map(|&i| self.joints[i].name.as_str())
                    .collect();
                names.push(self.joints[parent].name.as_str());
                return Some(names.join(" → "));
            }
            seen.push(parent);
            at = parent;
        }
        None
    }
}

/// Why a skin could not be paired with its weights.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SkinError {
    /// The skeleton holds a value that is not allowed.
    #[error(transparent)]
    Invalid(#[from] ValidationError),
    /// The weight field refers to a different number of joints than the skeleton has.
    #[error("the skeleton has {skin} joints but the weight field has {weights}")]
    JointCount {
        /// Joints in the skeleton.
        skin: usize,
        /// Joints in the weight field.
        weights: usize,
    },
}

/// A quaternion as scalar and vector parts, for arithmetic on quaternions that need not be unit.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
struct Q {
    w: f32,
    v: Vec3,
}

impl Q {
    fn from_quat(q: Quat) -> Self {
        Self {
            w: q.w,
            v: Vec3::new(q.x, q.y, q.z),
        }
    }

    fn mul(self, o: Self) -> Self {
        Self {
            w: self.w * o.w - self.v.dot(o.v),
            v: o.v * self.w + self.v * o.w + self.v.cross(o.v),
        }
    }

    fn conj(self) -> Self {
        Self {
            w: self.w,
            v: -self.v,
        }
    }

    fn dot(self, o: Self) -> f32 {
        self.w * o.w + self.v.dot(o.v)
    }

    fn add_scaled(&mut self, o: Self, k: f32) {
        self.w += o.w * k;
        self.v += o.v * k;
    }

    /// The matrix of `x ↦ vec(q x q*)`: `|q|²` times the rotation of `q / |q|`.
    fn sandwich(self) -> Mat3 {
        let (w, v) = (self.w, self.v);
        Mat3::from_diagonal(Vec3::splat(w * w - v.dot(v)))
            + outer(v, v * 2.0)
            + Mat3::from_cols(
                Vec3::new(0.0, v.z, -v.y),
                Vec3::new(-v.z, 0.0, v.x),
                Vec3::new(v.y, -v.x, 0.0),
            ) * (2.0 * w)
    }

    /// `vec(a x b*)` for a point `x`.
    fn sandwich2(a: Self, x: Vec3, b: Self) -> Vec3 {
        a.mul(Self { w: 0.0, v: x }).mul(b.conj()).v
    }
}

/// One joint's motion from rest to posed space, in both forms.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Motion {
    matrix: Mat3,
    translation: Vec3,
    real: Q,
    dual: Q,
}

/// A skeleton paired with its weight field: the runtime form of a [`Skin`].
#[derive(Debug, Clone)]
pub struct SkinDeformer<W> {
    motions: Vec<Motion>,
    mode: SkinMode,
    weights: W,
}

impl<W: WeightField> SkinDeformer<W> {
    /// Validates the skeleton and computes each joint's motion `posed ∘ rest⁻¹` (in f64, so that a
    /// joint at rest gets the identity to within f32 rounding).
    pub fn new(skin: &Skin, weights: W) -> Result<Self, SkinError> {
        skin.validate(&FieldPath::root())?;
        if weights.joint_count() != skin.joints.len() {
            return Err(SkinError::JointCount {
                skin: skin.joints.len(),
                weights: weights.joint_count(),
            });
        }
        let global = |pose: fn(&Joint) -> &Pose| {
            let mut out: Vec<(DQuat, DVec3)> = Vec::with_capacity(skin.joints.len());
            for joint in &skin.joints {
                let local = pose(joint);
                let rotation = local.rotation.as_dquat().normalize();
                let translation = local.translation.as_dvec3();
                out.push(match joint.parent {
                    Some(parent) => {
                        let (pr, pt) = out[parent as usize];
                        (pr * rotation, pr * translation + pt)
                    }
                    None => (rotation, translation),
                });
            }
            out
        };
        let rest = global(|j| &j.rest);
        let posed = global(|j| &j.posed);
        let mut motions: Vec<Motion> = rest
            .iter()
            .zip(&posed)
            .map(|(&(rr, rt), &(pr, pt))| {
                // posed ∘ rest⁻¹: p ↦ pr (rr⁻¹ (p − rt)) + pt.
                let rotation = (pr * rr.conjugate()).normalize();
                let translation = pt - rotation * rt;
                let real = Q::from_quat(rotation.as_quat());
                let t = translation.as_vec3();
                let dual = Q { w: 0.0, v: t }.mul(real);
                Motion {
                    matrix: DMat3::from_quat(rotation).as_mat3(),
                    translation: t,
                    real,
                    dual: Q {
                        w: dual.w * 0.5,
                        v: dual.v * 0.5,
                    },
                }
            })
            .collect();
        // Put every rotation in the hemisphere of the first joint's, so blends take the short way
        // and the sign choice never changes from point to point (which keeps the map smooth).
        if let Some(reference) = motions.first().map(|m| m.real) {
            for m in &mut motions {
                if m.real.dot(reference) < 0.0 {
                    m.real = Q {
                        w: -m.real.w,
                        v: -m.real.v,
                    };
                    m.dual = Q {
                        w: -m.dual.w,
                        v: -m.dual.v,
                    };
                }
            }
        }
        Ok(Self {
            motions,
            mode: skin.mode,
            weights,
        })
    }

    /// Joint `j`'s motion from rest to posed space as a matrix and translation
    /// (`p ↦ matrix · p + translation`), as uploaded for LBS.
    pub fn joint_transform(&self, j: usize) -> (Mat3, Vec3) {
        (self.motions[j].matrix, self.motions[j].translation)
    }

    /// Joint `j`'s motion as a unit dual quaternion `(real, dual)`, as uploaded for DQS.
    pub fn joint_dual_quaternion(&self, j: usize) -> (Quat, Quat) {
        let q = |q: Q| Quat::from_xyzw(q.v.x, q.v.y, q.v.z, q.w);
        (q(self.motions[j].real), q(self.motions[j].dual))
    }

    /// The weight field.
    pub fn weights(&self) -> &W {
        &self.weights
    }

    fn eval_lbs(&self, p: Vec3) -> Evaluation {
        // D = Σ wⱼ yⱼ with yⱼ = Aⱼ x̂ + tⱼ; J = Σ wⱼ Aⱼ + Σ yⱼ ∇wⱼᵀ.
        let mut position = Vec3::ZERO;
        let mut jacobian = Mat3::ZERO;
        self.weights.weights(p, &mut |w| {
            let m = &self.motions[w.joint as usize];
            let y = m.matrix * p + m.translation;
            position += y * w.weight;
            jacobian += m.matrix * w.weight + outer(y, w.gradient);
        });
        Evaluation { position, jacobian }
    }

    fn eval_dqs(&self, p: Vec3) -> Evaluation {
        // Blend b = Σ wⱼ qⱼ and its gradient ∂b/∂x̂ₖ = Σ ∂ₖwⱼ qⱼ (real and dual parts).
        let (mut real, mut dual) = (Q::default(), Q::default());
        let mut d_real = [Q::default(); 3];
        let mut d_dual = [Q::default(); 3];
        self.weights.weights(p, &mut |w| {
            let m = &self.motions[w.joint as usize];
            real.add_scaled(m.real, w.weight);
            dual.add_scaled(m.dual, w.weight);
            for k in 0..3 {
                d_real[k].add_scaled(m.real, w.gradient[k]);
                d_dual[k].add_scaled(m.dual, w.gradient[k]);
            }
        });
        // D = (vec(b x̂ b*) + 2 vec(b_d b*)) / |b|², the normalized blend applied to x̂.
        let norm = real.dot(real);
        let sandwich = real.sandwich();
        let numerator = sandwich * p + dual.mul(real.conj()).v * 2.0;
        let position = numerator / norm;
        let mut columns = [Vec3::ZERO; 3];
        for k in 0..3 {
            let (dr, dd) = (d_real[k], d_dual[k]);
            let d_numerator = Q::sandwich2(dr, p, real)
                + Q::sandwich2(real, p, dr)
                + (dd.mul(real.conj()).v + dual.mul(dr.conj()).v) * 2.0;
            let d_norm = 2.0 * real.dot(dr);
            columns[k] = (d_numerator - position * d_norm) / norm;
        }
        Evaluation {
            position,
            jacobian: sandwich / norm + Mat3::from_cols(columns[0], columns[1], columns[2]),
        }
    }
}

impl<W: WeightField> Deform for SkinDeformer<W> {
    /// A weight lookup and a blend over the joints: 6.6 M DQS evaluations a second with 4
    /// joints (150 ns), taken as 16 + 14 a joint.
    fn eval_cost(&self) -> u64 {
        16 + 14 * self.motions.len() as u64
    }

    fn eval(&self, p: Vec3) -> Evaluation {
        match self.mode {
            SkinMode::Lbs => self.eval_lbs(p),
            SkinMode::Dqs => self.eval_dqs(p),
        }
    }

    fn support(&self) -> Support {
        Support::Everywhere
    }
}

#[cfg(test)]
mod tests;
