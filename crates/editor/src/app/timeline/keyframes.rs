//! Key edits on a skin's clip, as the timeline makes them: the key times it draws, a key for some
//! joints at a time, moving and deleting the keys at one time, and a name for a new clip. Each
//! edit works on a copy; the caller checks the scene with the loader's validation before it
//! enters the project.

use glam::{Quat, Vec3};
use sinew_core::deform::Skin;
use sinew_core::rig::{Clip, Interpolation, Track};

/// Keys closer than this many seconds are at the same time (one tick on the bar).
pub const SAME_TIME: f32 = 1e-4;

/// Why a key edit was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum KeyError {
    /// Moving a joint's key onto another key of the same joint.
    #[error("{joint:?} already has a key at {time:.3} s")]
    Occupied {
        /// The joint whose track has both keys.
        joint: String,
        /// The time of the key in the way.
        time: f32,
    },
    /// No track of the clip has a key at this time.
    #[error("no key at {0:.3} s")]
    NoKey(f32),
}

/// Every time at which some track of `clip` has a key, increasing, keys within [`SAME_TIME`]
/// of each other counted once.
pub fn key_times(clip: &Clip) -> Vec<f32> {
    let mut times: Vec<f32> = clip
        .tracks
        .iter()
        .flat_map(|t| t.times.iter().copied())
        .collect();
    times.sort_by(f32::total_cmp);
    times.dedup_by(|b, a| (*b - *a).abs() < SAME_TIME);
    times
}

/// The index of `track`'s key at `time` (within [`SAME_TIME`]).
fn key_at(track: &Track, time: f32) -> Option<usize> {
    track
        .times
        .iter()
        .position(|&t| (t - time).abs() < SAME_TIME)
}

/// Puts a key with `rotation` and `translation` into `track` at `time`, in time order; a key
/// already there takes the new values. Only the channels the track animates are written (a new,
/// empty track animates both).
fn put_key(track: &mut Track, time: f32, rotation: Quat, translation: Vec3) {
    let both = track.times.is_empty();
    if let Some(i) = key_at(track, time) {
        if !track.rotations.is_empty() {
            track.rotations[i] = rotation;
        }
        if !track.translations.is_empty() {
            track.translations[i] = translation;
        }
        return;
    }
    let i = track.times.partition_point(|&t| t < time);
    track.times.insert(i, time);
    if both || !track.rotations.is_empty() {
        track.rotations.insert(i, rotation);
    }
    if both || !track.translations.is_empty() {
        track.translations.insert(i, translation);
    }
}

/// `skin` with a key at `time` in clip `clip` for each joint in `joints` (indices), holding the
/// pose the joint is drawn in at that time: the clip's value where it animates the joint, the
/// authored `posed` transform elsewhere. A joint without a track gets one (linear, rotation and
/// translation). A key already at that time is overwritten.
///
/// # Panics
/// When `clip` or a joint index is out of range.
pub fn insert_key(skin: &Skin, clip: usize, joints: &[usize], time: f32) -> Skin {
    let drawn = skin.posed_at(clip, time);
    let mut out = skin.clone();
    let tracks = &mut out.clips[clip].tracks;
    for &j in joints {
        let joint = &drawn.joints[j];
        let track = match tracks.iter().position(|t| t.joint == joint.name) {
            Some(i) => &mut tracks[i],
            None => {
                tracks.push(Track {
                    joint: joint.name.clone(),
                    interpolation: Interpolation::Linear,
                    ..Track::default()
                });
                tracks.last_mut().expect("just pushed")
            }
        };
        put_key(track, time, joint.posed.rotation, joint.posed.translation);
    }
    out
}

/// Moves every key of `clip` at `from` to `to`, keeping each track in time order. Refused when a
/// track with a key at `from` already has another at `to`, or no track has a key at `from`.
pub fn move_keys(clip: &mut Clip, from: f32, to: f32) -> Result<(), KeyError> {
    if (to - from).abs() < SAME_TIME {
        return Ok(());
    }
    let mut moved = clip.clone();
    let mut any = false;
    for track in &mut moved.tracks {
        let Some(i) = key_at(track, from) else {
            continue;
        };
        if let Some(j) = key_at(track, to) {
            return Err(KeyError::Occupied {
                joint: track.joint.clone(),
                time: track.times[j],
            });
        }
        any = true;
        track.times.remove(i);
        let rotation = (!track.rotations.is_empty()).then(|| track.rotations.remove(i));
        let translation = (!track.translations.is_empty()).then(|| track.translations.remove(i));
        let k = track.times.partition_point(|&t| t < to);
        track.times.insert(k, to);
        if let Some(r) = rotation {
            track.rotations.insert(k, r);
        }
        if let Some(t) = translation {
            track.translations.insert(k, t);
        }
    }
    if !any {
        return Err(KeyError::NoKey(from));
    }
    *clip = moved;
    Ok(())
}

/// Deletes every key of `clip` at `at`; a track left without keys is removed (a track needs at
/// least one). Returns how many keys went; refused when there were none.
pub fn delete_keys(clip: &mut Clip, at: f32) -> Result<usize, KeyError> {
    let mut removed = 0;
    for track in &mut clip.tracks {
        let Some(i) = key_at(track, at) else {
            continue;
        };
        removed += 1;
        track.times.remove(i);
        if !track.rotations.is_empty() {
            track.rotations.remove(i);
        }
        if !track.translations.is_empty() {
            track.translations.remove(i);
        }
    }
    if removed == 0 {
        return Err(KeyError::NoKey(at));
    }
    clip.tracks.retain(|t| !t.times.is_empty());
    Ok(removed)
}

/// A clip name not yet taken in `skin`: "clip", else "clip 2", "clip 3", …
pub fn new_clip_name(skin: &Skin) -> String {
    (1..)
        .map(|i| {
            if i == 1 {
                "clip".to_owned()
            } else {
                format!("clip {i}")
            }
        })
        .find(|name| skin.clip_index(name).is_none())
        .expect("some number is free")
}

#[cfg(test)]
mod tests {
    use super::*;
    use sinew_core::deform::{Joint, Pose};
    use sinew_core::validate::{FieldPath, Validate};

    /// Two joints; the clip turns the elbow about z from 0 to 90° over one second.
    fn arm() -> Skin {
        let rest = Pose {
            translation: Vec3::X,
            rotation: Quat::IDENTITY,
        };
        Skin {
            joints: vec![
                Joint {
                    name: "shoulder".into(),
                    ..Joint::default()
                },
                Joint {
                    name: "elbow".into(),
                    parent: Some(0),
                    rest,
                    posed: rest,
                    ..Joint::default()
                },
            ],
            clips: vec![Clip {
                name: "bend".into(),
                tracks: vec![Track {
                    joint: "elbow".into(),
                    times: vec![0.0, 1.0],
                    rotations: vec![
                        Quat::IDENTITY,
                        Quat::from_rotation_z(std::f32::consts::FRAC_PI_2),
                    ],
                    ..Track::default()
                }],
            }],
            ..Skin::default()
        }
    }

    fn valid(skin: &Skin) {
        skin.validate(&FieldPath::root()).unwrap();
    }

    #[test]
    fn a_key_holds_the_drawn_pose_and_new_tracks_key_both_channels() {
        let skin = arm();
        let keyed = insert_key(&skin, 0, &[0, 1], 0.5);
        valid(&keyed);
        let tracks = &keyed.clips[0].tracks;
        // The elbow's track keeps its rotation-only channels and gets the interpolated value.
        assert_eq!(tracks[0].times, vec![0.0, 0.5, 1.0]);
        assert!(tracks[0].translations.is_empty());
        let half = Quat::from_rotation_z(std::f32::consts::FRAC_PI_4);
        assert!(tracks[0].rotations[1].angle_between(half) < 1e-5);
        // The shoulder had no track: it gets one holding its authored pose.
        assert_eq!(tracks[1].joint, "shoulder");
        assert_eq!(tracks[1].times, vec![0.5]);
        assert_eq!(tracks[1].rotations, vec![Quat::IDENTITY]);
        assert_eq!(tracks[1].translations, vec![Vec3::ZERO]);
        // Keying the same time again overwrites instead of adding.
        let again = insert_key(&keyed, 0, &[1], 0.5 + SAME_TIME / 2.0);
        assert_eq!(again.clips[0].tracks[0].times.len(), 3);
        assert_eq!(key_times(&again.clips[0]), vec![0.0, 0.5, 1.0]);
    }

    #[test]
    fn moving_keys_keeps_tracks_in_order_and_refuses_a_collision() {
        let mut clip = insert_key(&arm(), 0, &[1], 0.5).clips[0].clone();
        let value = clip.tracks[0].rotations[1];
        // Past the last key: the track is re-sorted, its value goes along.
        move_keys(&mut clip, 0.5, 1.5).unwrap();
        assert_eq!(clip.tracks[0].times, vec![0.0, 1.0, 1.5]);
        assert_eq!(clip.tracks[0].rotations[2], value);
        let before = clip.clone();
        let err = move_keys(&mut clip, 1.5, 1.0).unwrap_err();
        assert_eq!(
            err,
            KeyError::Occupied {
                joint: "elbow".into(),
                time: 1.0
            }
        );
        assert_eq!(clip, before, "a refused move changes nothing");
        assert_eq!(move_keys(&mut clip, 0.25, 0.3), Err(KeyError::NoKey(0.25)));
    }

    #[test]
    fn deleting_the_last_key_of_a_track_removes_the_track() {
        let mut clip = insert_key(&arm(), 0, &[0], 0.5).clips[0].clone();
        assert_eq!(clip.tracks.len(), 2);
        assert_eq!(delete_keys(&mut clip, 0.5), Ok(1));
        assert_eq!(clip.tracks.len(), 1, "the shoulder's only key went");
        assert_eq!(delete_keys(&mut clip, 0.0), Ok(1));
        assert_eq!(clip.tracks[0].times, vec![1.0]);
        assert_eq!(delete_keys(&mut clip, 0.0), Err(KeyError::NoKey(0.0)));
        let mut skin = arm();
        skin.clips[0] = clip;
        valid(&skin);
    }

    #[test]
    fn new_clip_names_are_unique() {
        let mut skin = arm();
        assert_eq!(new_clip_name(&skin), "clip");
        skin.clips.push(Clip {
            name: "clip".into(),
            tracks: Vec::new(),
        });
        assert_eq!(new_clip_name(&skin), "clip 2");
    }
}
