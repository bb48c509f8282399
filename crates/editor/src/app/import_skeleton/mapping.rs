//! The joint-name mapping of a glTF import merged into an existing skin: each imported joint
//! names the skin's joint its clip tracks drive (pre-filled by exact, then case-insensitive,
//! name), or none (its tracks are dropped); the merge itself is core's [`merge_clips`].

use sinew_core::deform::Skin;
use sinew_core::gltf::{ImportedSkin, MergeReport, merge_clips};

/// Imported joint → the existing skin's joint, by index into each list.
#[derive(Debug, Clone, PartialEq)]
pub struct JointMapping {
    /// The imported joints' names, in the file's order.
    pub imported: Vec<String>,
    /// The existing skin's joint names.
    pub existing: Vec<String>,
    /// For each imported joint, the existing joint it maps to.
    pub targets: Vec<Option<usize>>,
}

impl JointMapping {
    /// The mapping pre-filled by name: an exact match first, else a case-insensitive one.
    pub fn by_name(imported: &Skin, existing: &Skin) -> Self {
        let existing: Vec<String> = existing.joints.iter().map(|j| j.name.clone()).collect();
        let imported: Vec<String> = imported.joints.iter().map(|j| j.name.clone()).collect();
        let targets = imported
            .iter()
            .map(|name| {
                existing.iter().position(|e| e == name).or_else(|| {
                    let lower = name.to_lowercase();
                    existing.iter().position(|e| e.to_lowercase() == lower)
                })
            })
            .collect();
        Self {
            imported,
            existing,
            targets,
        }
    }

    /// The imported joints mapped to nothing.
    pub fn unmapped(&self) -> Vec<&str> {
        self.imported
            .iter()
            .zip(&self.targets)
            .filter(|(_, t)| t.is_none())
            .map(|(n, _)| n.as_str())
            .collect()
    }

    /// An existing joint two imported joints map to (their tracks would collide), if any.
    pub fn conflict(&self) -> Option<&str> {
        let mut seen = vec![false; self.existing.len()];
        for t in self.targets.iter().flatten() {
            if std::mem::replace(&mut seen[*t], true) {
                return Some(&self.existing[*t]);
            }
        }
        None
    }

    /// Merges `imported`'s clips into `target` through the mapping: tracks of mapped joints are
    /// renamed to their target joint, tracks of unmapped ones dropped, and the rest is
    /// [`merge_clips`].
    pub fn merge(&self, target: &mut Skin, imported: &ImportedSkin) -> MergeReport {
        let target_of = |name: &str| {
            let i = self.imported.iter().position(|n| n == name)?;
            self.targets[i].map(|t| self.existing[t].clone())
        };
        let mut renamed = imported.clone();
        renamed
            .skin
            .joints
            .retain_mut(|j| match target_of(&j.name) {
                Some(name) => {
                    j.name = name;
                    true
                }
                None => false,
            });
        for clip in &mut renamed.skin.clips {
            clip.tracks.retain_mut(|t| match target_of(&t.joint) {
                Some(name) => {
                    t.joint = name;
                    true
                }
                None => false,
            });
        }
        merge_clips(target, &renamed)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use sinew_core::deform::Joint;
    use sinew_core::rig::{Clip, Interpolation, Track};

    fn skin(names: &[&str]) -> Skin {
        Skin {
            joints: names
                .iter()
                .enumerate()
                .map(|(i, n)| Joint {
                    name: (*n).into(),
                    parent: i.checked_sub(1).map(|p| p as u32),
                    ..Joint::default()
                })
                .collect(),
            ..Skin::default()
        }
    }

    #[test]
    fn exact_names_win_over_case_insensitive_ones_and_the_rest_are_unmapped() {
        let imported = skin(&["Hip", "spine", "tail"]);
        let existing = skin(&["hip", "Hip", "SPINE"]);
        let m = JointMapping::by_name(&imported, &existing);
        assert_eq!(m.targets, vec![Some(1), Some(2), None]);
        assert_eq!(m.unmapped(), vec!["tail"]);
        assert_eq!(m.conflict(), None);
        let mut twice = m.clone();
        twice.targets[2] = Some(2);
        assert_eq!(twice.conflict(), Some("SPINE"));
    }

    #[test]
    fn merging_renames_mapped_tracks_and_drops_unmapped_ones() {
        let track = |joint: &str| Track {
            joint: joint.into(),
            interpolation: Interpolation::Linear,
            times: vec![0.0],
            rotations: vec![glam::Quat::IDENTITY],
            translations: vec![],
        };
        let mut file = skin(&["a", "b"]);
        file.clips = vec![Clip {
            name: "wave".into(),
            tracks: vec![track("a"), track("b")],
        }];
        let imported = ImportedSkin {
            skin: file,
            nodes: vec![0, 1],
            warnings: vec![],
        };
        let mut target = skin(&["root", "b"]);
        let mut m = JointMapping::by_name(&imported.skin, &target);
        // "b" would match by name; mapping it to nothing drops its track, and "a" drives "root".
        m.targets = vec![Some(0), None];
        let report = m.merge(&mut target, &imported);
        assert_eq!(report.clips, vec!["wave".to_owned()]);
        assert!(report.warnings.is_empty(), "{:?}", report.warnings);
        let joints: Vec<&str> = target.clips[0]
            .tracks
            .iter()
            .map(|t| t.joint.as_str())
            .collect();
        assert_eq!(joints, vec!["root"]);
    }
}
