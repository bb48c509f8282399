//! Mapping an imported skeleton's clips onto an existing skin by joint name.

use super::import::ImportedSkin;
use super::warning::ImportWarning;
use crate::deform::Skin;
use crate::rig::Clip;

/// What [`merge_clips`] did.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct MergeReport {
    /// Names of the clips added to (or replaced in) the target skin, in the file's order.
    pub clips: Vec<String>,
    /// Joints the target lacks, tracks dropped, clips replaced or left empty.
    pub warnings: Vec<ImportWarning>,
}

/// Adds `imported`'s clips to `target`, matching tracks to joints by name.
///
/// The target's joints and rest pose are left alone. Tracks of joints the target lacks are
/// dropped (a clip left with no track is skipped); a clip whose name the target already uses
/// replaces that clip. Keys are added as the file gives them (local to each joint's parent, in the
/// file's units), so a skeleton of other proportions plays the rotations faithfully and the
/// translations in the file's lengths.
pub fn merge_clips(target: &mut Skin, imported: &ImportedSkin) -> MergeReport {
    let mut report = MergeReport::default();
    let known = |name: &str| target.joints.iter().any(|j| j.name == name);
    for joint in &imported.skin.joints {
        if !known(&joint.name) {
            report.warnings.push(ImportWarning::MissingJoint {
                joint: joint.name.clone(),
            });
        }
    }
    let mut clips: Vec<Clip> = Vec::new();
    for clip in &imported.skin.clips {
        let mut tracks = Vec::with_capacity(clip.tracks.len());
        for track in &clip.tracks {
            if known(&track.joint) {
                tracks.push(track.clone());
            } else {
                report.warnings.push(ImportWarning::TrackDropped {
                    clip: clip.name.clone(),
                    joint: track.joint.clone(),
                });
            }
        }
        if tracks.is_empty() {
            report.warnings.push(ImportWarning::EmptyClip {
                clip: clip.name.clone(),
            });
            continue;
        }
        clips.push(Clip {
            name: clip.name.clone(),
            tracks,
        });
    }
    for clip in clips {
        report.clips.push(clip.name.clone());
        match target.clip_index(&clip.name) {
            Some(i) => {
                report.warnings.push(ImportWarning::ClipReplaced {
                    clip: clip.name.clone(),
                });
                target.clips[i] = clip;
            }
            None => target.clips.push(clip),
        }
    }
    report
}
