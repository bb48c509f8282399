//! A file's animations as clips of an imported skeleton: one track per joint, from the joint's
//! rotation and translation channels.

use std::collections::BTreeMap;

use glam::{Quat, Vec3};

use super::checks::{Expected, FLOATS, FLOATS_OR_NORMALIZED, check_accessor};
use super::import::ImportError;
use super::skeleton::Skeleton;
use super::source::GltfFile;
use super::warning::ImportWarning;
use crate::rig::{Clip, Interpolation, MAX_TRACK_KEYS, Track};
use ::gltf::accessor::Dimensions;
use ::gltf::animation::{Interpolation as GltfInterpolation, Property, util::ReadOutputs};

/// One channel's keys, mapped to sinew's local joint space.
#[derive(Debug, Clone)]
struct Channel<T> {
    times: Vec<f32>,
    values: Vec<T>,
    interpolation: Interpolation,
}

/// The rotation and translation channels of one joint.
#[derive(Debug, Default)]
struct JointChannels {
    rotation: Option<Channel<Quat>>,
    translation: Option<Channel<Vec3>>,
}

/// Reads every animation of `file` that moves a joint of `skeleton`.
pub(super) fn read_clips(
    file: &GltfFile,
    skeleton: &Skeleton,
    warnings: &mut Vec<ImportWarning>,
) -> Result<Vec<Clip>, ImportError> {
    let mut clips: Vec<Clip> = Vec::new();
    for animation in file.document.animations() {
        let index = animation.index();
        let given = animation.name().map(str::trim).filter(|s| !s.is_empty());
        let mut name = match given {
            Some(s) => s.to_owned(),
            None => format!("animation {index}"),
        };
        if clips.iter().any(|c| c.name == name) {
            name = format!("{name} ({index})");
        }
        if given != Some(name.as_str()) {
            warnings.push(ImportWarning::ClipRenamed {
                animation: index,
                name: name.clone(),
            });
        }
        let mut channels: BTreeMap<usize, JointChannels> = BTreeMap::new();
        let (mut outside, mut morph) = (0, 0);
        for channel in animation.channels() {
            let node = channel.target().node().index();
            let Some(&joint) = skeleton.joint_of_node.get(&node) else {
                outside += 1;
                continue;
            };
            let joint_name = skeleton.skin.joints[joint].name.clone();
            let what = format!(
                "animation {name:?} channel {} ({joint_name:?})",
                channel.index()
            );
            let bad = |reason: String| ImportError::Accessor {
                file: file.name(),
                what: what.clone(),
                reason,
            };
            let sampler = channel.sampler();
            check_accessor(
                &sampler.input(),
                Expected {
                    dimensions: Dimensions::Scalar,
                    types: FLOATS,
                },
            )
            .map_err(&bad)?;
            let output = match channel.target().property() {
                Property::Translation | Property::Scale => Expected {
                    dimensions: Dimensions::Vec3,
                    types: FLOATS,
                },
                Property::Rotation => Expected {
                    dimensions: Dimensions::Vec4,
                    types: FLOATS_OR_NORMALIZED,
                },
                Property::MorphTargetWeights => Expected {
                    dimensions: Dimensions::Scalar,
                    types: FLOATS_OR_NORMALIZED,
                },
            };
            check_accessor(&sampler.output(), output).map_err(&bad)?;
            let reader = channel.reader(|b| file.buffer_data(b));
            let times: Vec<f32> = reader
                .read_inputs()
                .ok_or_else(|| bad("the key times' data is missing".into()))?
                .collect();
            check_times(&times).map_err(bad)?;
            let cubic = channel.sampler().interpolation() == GltfInterpolation::CubicSpline;
            let interpolation = match channel.sampler().interpolation() {
                GltfInterpolation::Step => Interpolation::Step,
                GltfInterpolation::Linear | GltfInterpolation::CubicSpline => Interpolation::Linear,
            };
            // Cubic splines store (in-tangent, value, out-tangent) per key: keep the values.
            let pick = |i: usize| if cubic { 3 * i + 1 } else { i };
            let stride = if cubic { 3 } else { 1 };
            let outputs = reader
                .read_outputs()
                .ok_or_else(|| bad("the key values' data is missing".into()))?;
            let map = skeleton.key_maps[joint];
            let entry = channels.entry(joint).or_default();
            let duplicate = ImportWarning::DuplicateChannel {
                clip: name.clone(),
                joint: joint_name.clone(),
            };
            match (channel.target().property(), outputs) {
                (Property::Rotation, ReadOutputs::Rotations(r)) => {
                    let raw: Vec<[f32; 4]> = r.into_f32().collect();
                    check_count(raw.len(), times.len() * stride).map_err(bad)?;
                    if entry.rotation.is_some() {
                        warnings.push(duplicate);
                        continue;
                    }
                    let values = (0..times.len())
                        .map(|i| map.rotation(raw[pick(i)]))
                        .collect();
                    entry.rotation = Some(Channel {
                        times,
                        values,
                        interpolation,
                    });
                }
                (Property::Translation, ReadOutputs::Translations(t)) => {
                    let raw: Vec<[f32; 3]> = t.collect();
                    check_count(raw.len(), times.len() * stride).map_err(bad)?;
                    if entry.translation.is_some() {
                        warnings.push(duplicate);
                        continue;
                    }
                    let values = (0..times.len())
                        .map(|i| map.translation(raw[pick(i)]))
                        .collect();
                    entry.translation = Some(Channel {
                        times,
                        values,
                        interpolation,
                    });
                }
                (Property::Scale, _) => {
                    warnings.push(ImportWarning::ScaleChannel {
                        clip: name.clone(),
                        joint: joint_name,
                    });
                    continue;
                }
                (Property::MorphTargetWeights, _) => {
                    morph += 1;
                    continue;
                }
                _ => return Err(bad("the values do not match the animated property".into())),
            }
            if cubic {
                warnings.push(ImportWarning::CubicSpline {
                    clip: name.clone(),
                    joint: joint_name,
                });
            }
        }
        if outside > 0 {
            warnings.push(ImportWarning::NonJointChannels {
                clip: name.clone(),
                channels: outside,
            });
        }
        if morph > 0 {
            warnings.push(ImportWarning::MorphWeights {
                clip: name.clone(),
                channels: morph,
            });
        }
        let tracks: Vec<Track> = channels
            .into_iter()
            .filter_map(|(joint, c)| {
                let joint_name = &skeleton.skin.joints[joint].name;
                track(joint_name, c, &name, warnings)
            })
            .collect();
        if tracks.is_empty() {
            warnings.push(ImportWarning::EmptyClip { clip: name });
            continue;
        }
        clips.push(Clip { name, tracks });
    }
    Ok(clips)
}

fn check_times(times: &[f32]) -> Result<(), String> {
    if times.is_empty() {
        return Err("a channel needs at least one key".into());
    }
    if times.len() > MAX_TRACK_KEYS {
        return Err(format!(
            "{} keys; at most {MAX_TRACK_KEYS} are allowed",
            times.len()
        ));
    }
    if let Some(t) = times.iter().find(|t| !t.is_finite()) {
        return Err(format!("key time {t} is not finite"));
    }
    if let Some(i) = times.windows(2).position(|w| w[1] <= w[0]) {
        return Err(format!(
            "key times must increase strictly, found {} after {} (key {})",
            times[i + 1],
            times[i],
            i + 1
        ));
    }
    Ok(())
}

fn check_count(found: usize, expected: usize) -> Result<(), String> {
    if found != expected {
        return Err(format!("{found} key values for {expected} expected"));
    }
    Ok(())
}

/// One track from a joint's channels, resampling when their keys differ.
fn track(
    joint: &str,
    channels: JointChannels,
    clip: &str,
    warnings: &mut Vec<ImportWarning>,
) -> Option<Track> {
    let JointChannels {
        rotation,
        translation,
    } = channels;
    let single = |times: Vec<f32>, interpolation, rotations, translations| Track {
        joint: joint.to_owned(),
        interpolation,
        times,
        rotations,
        translations,
    };
    match (rotation, translation) {
        (None, None) => None,
        (Some(r), None) => Some(single(r.times, r.interpolation, r.values, Vec::new())),
        (None, Some(t)) => Some(single(t.times, t.interpolation, Vec::new(), t.values)),
        (Some(r), Some(t)) if r.times == t.times && r.interpolation == t.interpolation => {
            Some(single(r.times, r.interpolation, r.values, t.values))
        }
        (Some(r), Some(t)) => {
            let both_step =
                r.interpolation == Interpolation::Step && t.interpolation == Interpolation::Step;
            let step_as_linear = !both_step
                && (r.interpolation == Interpolation::Step
                    || t.interpolation == Interpolation::Step);
            warnings.push(ImportWarning::Resampled {
                clip: clip.to_owned(),
                joint: joint.to_owned(),
                step_as_linear,
            });
            let mut times: Vec<f32> = r.times.iter().chain(&t.times).copied().collect();
            times.sort_by(f32::total_cmp);
            times.dedup();
            let rotation_track = single(r.times, r.interpolation, r.values, Vec::new());
            let translation_track = single(t.times, t.interpolation, Vec::new(), t.values);
            let rotations = times
                .iter()
                .map(|&s| rotation_track.rotation_at(s).unwrap_or(Quat::IDENTITY))
                .collect();
            let translations = times
                .iter()
                .map(|&s| translation_track.translation_at(s).unwrap_or(Vec3::ZERO))
                .collect();
            let interpolation = if both_step {
                Interpolation::Step
            } else {
                Interpolation::Linear
            };
            Some(single(times, interpolation, rotations, translations))
        }
    }
}
