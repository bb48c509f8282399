//! Animation clips: keyframed joint rotations (and translations) that pose a [`Skin`]'s skeleton
//! over time.
//!
//! A [`Clip`] holds one [`Track`] per animated joint, named by the joint's name, each with its
//! own key times (as glTF stores them). Sampling a clip at a time `t` gives every animated joint
//! its local rotation (slerp between the keys around `t`, or the earlier key for
//! [`Interpolation::Step`]) and, where the track has them, its local translation (lerp). Times
//! before the first key take the first key, times after the last take the last. Joints the clip
//! does not animate keep the skin's authored `posed` transform.

use glam::{Quat, Vec3};
use serde::{Deserialize, Serialize};

use crate::deform::Skin;
use crate::validate::{FieldPath, ValidationError};

/// Most keys one track may hold (a limit on scene size, as for brushes).
pub const MAX_TRACK_KEYS: usize = 100_000;

/// How a track's values change between keys.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
pub enum Interpolation {
    /// Rotations slerp and translations lerp between the two keys around the time.
    #[default]
    Linear,
    /// The value of the last key at or before the time holds until the next key.
    Step,
}

/// The keys of one joint in a clip.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
#[serde(default)]
pub struct Track {
    /// Name of the joint this track moves (a [`Joint::name`](crate::deform::Joint::name)).
    pub joint: String,
    /// How values change between keys.
    pub interpolation: Interpolation,
    /// Key times in seconds, strictly increasing.
    pub times: Vec<f32>,
    /// The joint's local rotation (relative to its parent) at each key; empty when the track
    /// leaves the rotation alone. Any nonzero length (they are normalized).
    pub rotations: Vec<Quat>,
    /// The joint's local translation at each key; empty when the track leaves it alone (usual
    /// for every joint but the root).
    pub translations: Vec<Vec3>,
}

/// A named animation: tracks that pose the skeleton over time.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
#[serde(default)]
pub struct Clip {
    /// A name for people and for `--clip`; unique within the skin.
    pub name: String,
    /// One track per animated joint.
    pub tracks: Vec<Track>,
}

/// Where a time falls among a track's keys: the two keys around it and the fraction between.
fn locate(times: &[f32], time: f32, interpolation: Interpolation) -> (usize, usize, f32) {
    let last = times.len() - 1;
    if time <= times[0] {
        return (0, 0, 0.0);
    }
    if time >= times[last] {
        return (last, last, 0.0);
    }
    // The first key after `time`; it is in 1..=last because of the checks above.
    let next = times.partition_point(|&t| t <= time);
    let prev = next - 1;
    match interpolation {
        Interpolation::Step => (prev, prev, 0.0),
        Interpolation::Linear => {
            let span = times[next] - times[prev];
            (prev, next, ((time - times[prev]) / span).clamp(0.0, 1.0))
        }
    }
}

impl Track {
    /// The rotation at `time`, or `None` when the track has no rotations.
    pub fn rotation_at(&self, time: f32) -> Option<Quat> {
        if self.rotations.is_empty() || self.times.is_empty() {
            return None;
        }
        let (a, b, s) = locate(&self.times, time, self.interpolation);
        let qa = self.rotations[a].normalize();
        let qb = self.rotations[b].normalize();
        // `slerp` takes the short way round (it flips `qb` when the dot product is negative).
        Some(qa.slerp(qb, s).normalize())
    }

    /// The translation at `time`, or `None` when the track has no translations.
    pub fn translation_at(&self, time: f32) -> Option<Vec3> {
        if self.translations.is_empty() || self.times.is_empty() {
            return None;
        }
        let (a, b, s) = locate(&self.times, time, self.interpolation);
        Some(self.translations[a].lerp(self.translations[b], s))
    }

    /// Checks the keys: finite, strictly increasing times, one value per key.
    pub(crate) fn validate_keys(&self, path: &FieldPath) -> Result<(), ValidationError> {
        let times = path.field("times");
        if self.times.is_empty() {
            return Err(times.error("a track needs at least one key"));
        }
        if self.times.len() > MAX_TRACK_KEYS {
            return Err(times.error(format!(
                "at most {MAX_TRACK_KEYS} keys are allowed, found {}",
                self.times.len()
            )));
        }
        for (i, pair) in self.times.windows(2).enumerate() {
            if pair[1].partial_cmp(&pair[0]) != Some(std::cmp::Ordering::Greater) {
                return Err(times.index(i + 1).error(format!(
                    "key times must increase strictly, found {} after {}",
                    pair[1], pair[0]
                )));
            }
        }
        for (i, &t) in self.times.iter().enumerate() {
            if !t.is_finite() {
                return Err(times.index(i).error(format!("must be finite, found {t}")));
            }
        }
        if self.rotations.is_empty() && self.translations.is_empty() {
            return Err(path.error("a track needs rotations, translations or both"));
        }
        for (name, len) in [
            ("rotations", self.rotations.len()),
            ("translations", self.translations.len()),
        ] {
            if len != 0 && len != self.times.len() {
                return Err(path.field(name).error(format!(
                    "needs one value per key time ({}), found {len}",
                    self.times.len()
                )));
            }
        }
        let rotations = path.field("rotations");
        for (i, q) in self.rotations.iter().enumerate() {
            if !q.is_finite() || q.length() < 1e-6 {
                return Err(rotations
                    .index(i)
                    .error(format!("must be a finite, nonzero quaternion, found {q}")));
            }
        }
        let translations = path.field("translations");
        for (i, t) in self.translations.iter().enumerate() {
            translations.index(i).finite_vec(*t)?;
        }
        Ok(())
    }
}

impl Clip {
    /// The time of the clip's last key, in seconds (0 for a clip without keys).
    pub fn duration(&self) -> f32 {
        self.tracks
            .iter()
            .filter_map(|t| t.times.last().copied())
            .fold(0.0, f32::max)
    }
}

impl Skin {
    /// The index of the clip named `name`.
    pub fn clip_index(&self, name: &str) -> Option<usize> {
        self.clips.iter().position(|c| c.name == name)
    }

    /// This skin posed by clip `clip` at `time` seconds: animated joints take the clip's local
    /// rotation and translation, the others keep their authored `posed` transform.
    ///
    /// # Panics
    /// When `clip` is out of range.
    pub fn posed_at(&self, clip: usize, time: f32) -> Skin {
        let mut out = self.clone();
        for track in &self.clips[clip].tracks {
            let Some(joint) = out.joints.iter_mut().find(|j| j.name == track.joint) else {
                continue;
            };
            if let Some(rotation) = track.rotation_at(time) {
                joint.posed.rotation = rotation;
            }
            if let Some(translation) = track.translation_at(time) {
                joint.posed.translation = translation;
            }
        }
        out
    }
}

#[cfg(test)]
mod tests;
