//! A skin's joints as the rigging modes see them: world frames (rest or posed), the bones drawn
//! between them, the selected chain, and the joint edits (add, move, delete, rename, turn) made on
//! a copy that the loader's validation must pass before it enters the project.

use crate::app::check;
use glam::{Quat, Vec3};
use sinew_core::deform::{Deformer, Joint, Pose, Skin};
use sinew_core::id::{DeformerId, JointId};
use sinew_core::scene::Scene;
use sinew_core::validate::ValidationError;
use std::collections::BTreeSet;

/// A leaf joint's bone continues its parent's bone by this fraction of its length, as the
/// skinning weights' bones do (`BbwSettings::leaf_length`).
pub const LEAF_LENGTH: f32 = 0.5;
/// The bone drawn for a root joint without children (it has no direction of its own): this long,
/// along +y.
pub const LONE_ROOT_LENGTH: f32 = 0.2;

/// Which transforms a skeleton is seen in.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Space {
    /// The rest pose (edit mode: the undeformed shape).
    Rest,
    /// The posed skeleton (pose mode).
    Posed,
}

/// The skin with runtime identity `id` in `scene`, with its index in the deformer list.
pub fn skin(scene: &Scene, id: DeformerId) -> Option<(usize, &Skin)> {
    scene
        .deformers
        .iter()
        .enumerate()
        .find_map(|(i, d)| match d {
            Deformer::Skin(s) if s.id == id => Some((i, s)),
            _ => None,
        })
}

fn skin_mut(scene: &mut Scene, id: DeformerId) -> Option<&mut Skin> {
    scene.deformers.iter_mut().find_map(|d| match d {
        Deformer::Skin(s) if s.id == id => Some(s),
        _ => None,
    })
}

/// Every joint's world frame (rotation, position) in `space`, parents composed before children.
pub fn world_frames(skin: &Skin, space: Space) -> Vec<(Quat, Vec3)> {
    let mut out: Vec<(Quat, Vec3)> = Vec::with_capacity(skin.joints.len());
    for joint in &skin.joints {
        let local = pose(joint, space);
        let rotation = local.rotation.normalize();
        out.push(match joint.parent.and_then(|p| out.get(p as usize)) {
            Some(&(pr, pt)) => (pr * rotation, pr * local.translation + pt),
            None => (rotation, local.translation),
        });
    }
    out
}

fn pose(joint: &Joint, space: Space) -> &Pose {
    match space {
        Space::Rest => &joint.rest,
        Space::Posed => &joint.posed,
    }
}

/// One bone as drawn: from `head` to `tail`, belonging to joint `joint` (the joint at its head).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bone {
    /// Index of the joint the bone belongs to.
    pub joint: usize,
    /// The joint's world position.
    pub head: Vec3,
    /// A child's world position, or where a leaf's bone ends.
    pub tail: Vec3,
}

/// The bones of `skin` in `space`: one from each joint to each of its children, and for a joint
/// without children a short one continuing its parent's direction (the bones the skinning
/// weights use), or for a lone root a short one along +y.
pub fn bones(skin: &Skin, space: Space) -> Vec<Bone> {
    let frames = world_frames(skin, space);
    let mut out = Vec::with_capacity(skin.joints.len());
    let mut has_child = vec![false; skin.joints.len()];
    for (j, joint) in skin.joints.iter().enumerate() {
        if let Some(p) = joint.parent.map(|p| p as usize).filter(|&p| p < j) {
            has_child[p] = true;
            out.push(Bone {
                joint: p,
                head: frames[p].1,
                tail: frames[j].1,
            });
        }
    }
    for (j, joint) in skin.joints.iter().enumerate() {
        if has_child[j] {
            continue;
        }
        let head = frames[j].1;
        let tail = match joint.parent.and_then(|p| frames.get(p as usize)) {
            Some(&(_, parent)) => head + (head - parent) * LEAF_LENGTH,
            None => head + frames[j].0 * Vec3::Y * LONE_ROOT_LENGTH,
        };
        out.push(Bone {
            joint: j,
            head,
            tail,
        });
    }
    out
}

/// The joints from the roots down to the selected ones (each selected joint and its ancestors):
/// the chain the overlay highlights.
pub fn chain(skin: &Skin, selected: &BTreeSet<JointId>) -> Vec<bool> {
    let mut on = vec![false; skin.joints.len()];
    for (j, joint) in skin.joints.iter().enumerate() {
        if !selected.contains(&joint.id) {
            continue;
        }
        let mut at = Some(j);
        while let Some(i) = at.filter(|&i| !on[i]) {
            on[i] = true;
            at = skin.joints[i].parent.map(|p| p as usize);
        }
    }
    on
}

/// Applies `edit` to a copy of the skin `id` and puts it in `scene` when the scene passes the
/// loader's validation; otherwise leaves `scene` as it was and returns the loader's error.
fn commit_skin(
    scene: &mut Scene,
    id: DeformerId,
    edit: impl FnOnce(&mut Skin),
) -> Result<(), ValidationError> {
    check::commit(scene, |trial| {
        if let Some(skin) = skin_mut(trial, id) {
            edit(skin);
        }
    })
}

/// A joint name not used in `skin`: "joint 1", "joint 2", …
fn fresh_name(skin: &Skin) -> String {
    (1..)
        .map(|n| format!("joint {n}"))
        .find(|name| skin.joints.iter().all(|j| j.name != *name))
        .unwrap_or_default()
}

/// Adds a joint at the rest-space world point `at` to the skin `id`, as a child of `parent` (a
/// root without one), at rest where it is posed (it follows its parent's pose); returns the new
/// joint's identity. Refused, with the loader's message, when the skin would not be valid (the
/// joint on top of its parent, too many joints).
pub fn add_joint(
    scene: &mut Scene,
    id: DeformerId,
    parent: Option<JointId>,
    at: Vec3,
) -> Result<JointId, ValidationError> {
    let joint_id = JointId::fresh();
    commit_skin(scene, id, |skin| {
        let frames = world_frames(skin, Space::Rest);
        let parent = parent.and_then(|p| skin.joints.iter().position(|j| j.id == p));
        let translation = match parent {
            Some(p) => {
                let (rotation, position) = frames[p];
                rotation.inverse() * (at - position)
            }
            None => at,
        };
        let rest = Pose {
            translation,
            rotation: Quat::IDENTITY,
        };
        skin.joints.push(Joint {
            id: joint_id,
            name: fresh_name(skin),
            parent: parent.map(|p| p as u32),
            rest,
            posed: rest,
        });
    })?;
    Ok(joint_id)
}

/// Deletes the joints `ids` from the skin `id`: each child of a deleted joint is given to the
/// deleted joint's parent, keeping its rest and posed place in the world; the clips' tracks of
/// the deleted joints go too. Refused when the skin would not be valid (a child left on top of
/// its new parent).
pub fn delete_joints(
    scene: &mut Scene,
    id: DeformerId,
    ids: &BTreeSet<JointId>,
) -> Result<(), ValidationError> {
    commit_skin(scene, id, |skin| {
        while let Some(d) = skin.joints.iter().position(|j| ids.contains(&j.id)) {
            remove_joint(skin, d);
        }
    })
}

/// Removes joint `d`, reparenting its children onto its parent.
fn remove_joint(skin: &mut Skin, d: usize) {
    let gone = skin.joints.remove(d);
    let name = gone.name;
    for joint in &mut skin.joints {
        match joint.parent.map(|p| p as usize) {
            Some(p) if p == d => {
                joint.rest = compose(&gone.rest, &joint.rest);
                joint.posed = compose(&gone.posed, &joint.posed);
                joint.parent = gone.parent;
            }
            Some(p) if p > d => joint.parent = Some(p as u32 - 1),
            _ => {}
        }
    }
    for clip in &mut skin.clips {
        clip.tracks.retain(|t| t.joint != name);
    }
}

/// `outer ∘ inner`: the pose of a child placed by `inner` in a frame placed by `outer`.
fn compose(outer: &Pose, inner: &Pose) -> Pose {
    let rotation = outer.rotation.normalize();
    Pose {
        translation: rotation * inner.translation + outer.translation,
        rotation: (rotation * inner.rotation.normalize()).normalize(),
    }
}

/// Renames joint `joint` of the skin `id` to `name`, in the clips' tracks too. Refused when the
/// name is empty or taken.
pub fn rename_joint(
    scene: &mut Scene,
    id: DeformerId,
    joint: JointId,
    name: &str,
) -> Result<(), ValidationError> {
    commit_skin(scene, id, |skin| {
        let Some(j) = skin.joints.iter_mut().find(|j| j.id == joint) else {
            return;
        };
        let old = std::mem::replace(&mut j.name, name.to_owned());
        for clip in &mut skin.clips {
            for track in &mut clip.tracks {
                if track.joint == old {
                    track.joint = name.to_owned();
                }
            }
        }
    })
}

/// Sets skin `id`'s weight grid resolution (cells along the shape's longest axis), if the loader
/// takes it.
pub fn set_weight_resolution(
    scene: &mut Scene,
    id: DeformerId,
    resolution: u32,
) -> Result<(), ValidationError> {
    commit_skin(scene, id, |skin| skin.weights.resolution = resolution)
}

/// The joints of `ids` none of whose ancestors is among them (turning or moving an ancestor
/// carries its descendants already).
fn topmost(skin: &Skin, ids: &BTreeSet<JointId>) -> Vec<usize> {
    let picked = |i: usize| ids.contains(&skin.joints[i].id);
    (0..skin.joints.len())
        .filter(|&j| {
            if !picked(j) {
                return false;
            }
            let mut at = skin.joints[j].parent;
            while let Some(p) = at.map(|p| p as usize).filter(|&p| p < skin.joints.len()) {
                if picked(p) {
                    return false;
                }
                at = skin.joints[p].parent;
            }
            true
        })
        .collect()
}

/// The world rotation of joint `j`'s parent in `frames` (of `skin`, [`world_frames`]); the
/// identity for a root.
fn parent_rotation(skin: &Skin, frames: &[(Quat, Vec3)], j: usize) -> Quat {
    skin.joints[j]
        .parent
        .and_then(|p| frames.get(p as usize))
        .map_or(Quat::IDENTITY, |f| f.0)
}

/// `start`'s skin `id` with the joints `ids` turned in the posed skeleton by `turn` (a world
/// rotation) about their own posed positions, written into `scene`; a joint with a selected
/// ancestor turns with it only.
pub fn turn_posed(
    scene: &mut Scene,
    start: &Skin,
    ids: &BTreeSet<JointId>,
    turn: impl Fn(usize) -> Quat,
) {
    let Some(skin) = skin_mut(scene, start.id) else {
        return;
    };
    let frames = world_frames(start, Space::Posed);
    let mut turned = start.clone();
    for j in topmost(start, ids) {
        let parent = parent_rotation(start, &frames, j);
        let local = start.joints[j].posed.rotation.normalize();
        turned.joints[j].posed.rotation = (parent.inverse() * turn(j) * parent * local).normalize();
    }
    *skin = turned;
}

/// `start`'s skin `id` with the joints `ids` moved by the world vector `delta` in the posed
/// skeleton, written into `scene` when the loader's validation passes: each joint's posed
/// translation changes in its parent's posed frame (a root's is the pose's translation), its
/// descendants follow, and a joint with a selected ancestor moves with it only. The rest pose is
/// left alone. Skins have no "connected" flag, so every joint moves as Blender's disconnected
/// bones do: moving a child stretches its parent's bone in the pose.
pub fn move_posed(
    scene: &mut Scene,
    start: &Skin,
    ids: &BTreeSet<JointId>,
    delta: Vec3,
) -> Result<(), ValidationError> {
    let frames = world_frames(start, Space::Posed);
    let mut moved = start.clone();
    for j in topmost(start, ids) {
        let parent = parent_rotation(start, &frames, j);
        moved.joints[j].posed.translation += parent.inverse() * delta;
    }
    commit_skin(scene, start.id, |skin| *skin = moved)
}

/// `start`'s skin with the joints `ids` moved by the world vector `delta` in the rest pose,
/// their children left where they were, written into `scene`.
pub fn move_rest(scene: &mut Scene, start: &Skin, ids: &BTreeSet<JointId>, delta: Vec3) {
    let Some(skin) = skin_mut(scene, start.id) else {
        return;
    };
    let frames = world_frames(start, Space::Rest);
    let mut moved = start.clone();
    let picked: Vec<usize> = (0..start.joints.len())
        .filter(|&j| ids.contains(&start.joints[j].id))
        .collect();
    for &j in &picked {
        let parent_turn = parent_rotation(start, &frames, j);
        let local = parent_turn.inverse() * delta;
        // A selected parent moves too: its move already carries this joint.
        let parent_moves = start.joints[j]
            .parent
            .is_some_and(|p| picked.contains(&(p as usize)));
        if !parent_moves {
            moved.joints[j].rest.translation += local;
            moved.joints[j].posed.translation += local;
        }
        for (c, child) in start.joints.iter().enumerate() {
            if child.parent == Some(j as u32) && !picked.contains(&c) {
                let back = frames[j].0.inverse() * delta;
                moved.joints[c].rest.translation -= back;
                moved.joints[c].posed.translation -= back;
            }
        }
    }
    *skin = moved;
}

#[cfg(test)]
mod tests {
    use super::*;

    fn creature() -> (Scene, DeformerId) {
        let scene = Scene::default_scene();
        let id = scene
            .deformers
            .iter()
            .find_map(|d| match d {
                Deformer::Skin(s) => Some(s.id),
                _ => None,
            })
            .unwrap();
        (scene, id)
    }

    fn joint_named(scene: &Scene, id: DeformerId, name: &str) -> usize {
        let (_, s) = skin(scene, id).unwrap();
        s.joints.iter().position(|j| j.name == name).unwrap()
    }

    #[test]
    fn world_frames_compose_parents_and_bones_reach_each_child() {
        let (scene, id) = creature();
        let (_, s) = skin(&scene, id).unwrap();
        let frames = world_frames(s, Space::Rest);
        // pelvis (-0.45, 1, 0), chest +(0.95, 0.1, 0).
        assert!((frames[1].1 - Vec3::new(0.5, 1.1, 0.0)).length() < 1e-6);
        let all = bones(s, Space::Rest);
        assert_eq!(
            all.iter().filter(|b| b.joint == 0).count(),
            4,
            "pelvis: chest, tail and two hips"
        );
        let snout = joint_named(&scene, id, "snout");
        let leaf = all.iter().find(|b| b.joint == snout).unwrap();
        let head = frames[snout - 1].1;
        assert!((leaf.tail - (leaf.head + (leaf.head - head) * LEAF_LENGTH)).length() < 1e-6);
    }

    #[test]
    fn an_added_joint_lands_at_its_world_point_and_deleting_reparents_in_place() {
        let (mut scene, id) = creature();
        let head = joint_named(&scene, id, "head");
        let head_id = skin(&scene, id).unwrap().1.joints[head].id;
        let at = Vec3::new(1.9, 2.0, 0.1);
        let new = add_joint(&mut scene, id, Some(head_id), at).unwrap();
        let (_, s) = skin(&scene, id).unwrap();
        let n = s.joints.iter().position(|j| j.id == new).unwrap();
        assert_eq!(s.joints[n].parent, Some(head as u32));
        assert_eq!(s.joints[n].name, "joint 1");
        assert!((world_frames(s, Space::Rest)[n].1 - at).length() < 1e-5);

        // Delete the head: the snout and the new joint stay where they were, under the neck.
        let before = world_frames(s, Space::Rest);
        let snout = joint_named(&scene, id, "snout");
        delete_joints(&mut scene, id, &[head_id].into()).unwrap();
        let (_, s) = skin(&scene, id).unwrap();
        let after = world_frames(s, Space::Rest);
        let neck = joint_named(&scene, id, "neck");
        assert_eq!(s.joints[snout - 1].parent, Some(neck as u32));
        assert!((after[snout - 1].1 - before[snout].1).length() < 1e-5);
        assert!((after[n - 1].1 - at).length() < 1e-5);
    }

    #[test]
    fn refused_edits_leave_the_scene_and_renames_follow_into_the_clips() {
        let (mut scene, id) = creature();
        let before = scene.clone();
        let pelvis = skin(&scene, id).unwrap().1.joints[0].clone();
        // On top of its parent: a bone of zero length.
        let err = add_joint(&mut scene, id, Some(pelvis.id), pelvis.rest.translation);
        assert!(err.unwrap_err().to_string().contains("zero length"));
        let chest = skin(&scene, id).unwrap().1.joints[1].id;
        let err = rename_joint(&mut scene, id, chest, "pelvis").unwrap_err();
        assert!(err.to_string().contains("duplicate joint name"), "{err}");
        assert_eq!(scene, before);
        rename_joint(&mut scene, id, pelvis.id, "hips").unwrap();
        let (_, s) = skin(&scene, id).unwrap();
        assert!(s.clips[0].tracks.iter().any(|t| t.joint == "hips"));
        // Deleting a joint takes its tracks out of the clips, so the skin stays valid.
        delete_joints(&mut scene, id, &[pelvis.id].into()).unwrap();
        let (_, s) = skin(&scene, id).unwrap();
        assert!(s.clips[0].tracks.iter().all(|t| t.joint != "hips"));
    }

    #[test]
    fn a_posed_turn_turns_the_joint_about_its_own_position_and_carries_its_children() {
        let (mut scene, id) = creature();
        let start = skin(&scene, id).unwrap().1.clone();
        let neck = joint_named(&scene, id, "neck");
        let ids = [start.joints[neck].id, start.joints[neck + 1].id].into();
        let quarter = Quat::from_rotation_z(std::f32::consts::FRAC_PI_2);
        turn_posed(&mut scene, &start, &ids, |_| quarter);
        let (_, s) = skin(&scene, id).unwrap();
        let (rest, posed) = (
            world_frames(&start, Space::Posed),
            world_frames(s, Space::Posed),
        );
        assert!(
            (posed[neck].1 - rest[neck].1).length() < 1e-6,
            "the pivot stays"
        );
        let arm = rest[neck + 1].1 - rest[neck].1;
        assert!(
            (posed[neck + 1].1 - posed[neck].1 - quarter * arm).length() < 1e-5,
            "the head turns once, with the neck (its own selection is carried, not doubled)"
        );
        assert_eq!(s.joints[neck + 1].posed, start.joints[neck + 1].posed);
        assert!(
            s.joints
                .iter()
                .zip(&start.joints)
                .all(|(a, b)| a.rest == b.rest),
            "the rest pose is left alone"
        );
    }

    #[test]
    fn a_posed_move_carries_the_descendants_once_and_leaves_the_rest_pose() {
        let (mut scene, id) = creature();
        let start = skin(&scene, id).unwrap().1.clone();
        let neck = joint_named(&scene, id, "neck");
        // The neck turned first, so its children's frames are not the world's.
        let quarter = Quat::from_rotation_z(std::f32::consts::FRAC_PI_2);
        turn_posed(&mut scene, &start, &[start.joints[neck].id].into(), |_| {
            quarter
        });
        let turned = skin(&scene, id).unwrap().1.clone();
        let head = neck + 1;
        let ids = [turned.joints[neck].id, turned.joints[head].id].into();
        let delta = Vec3::new(0.0, 0.25, -0.5);
        move_posed(&mut scene, &turned, &ids, delta).unwrap();
        let (_, s) = skin(&scene, id).unwrap();
        let (a, b) = (
            world_frames(&turned, Space::Posed),
            world_frames(s, Space::Posed),
        );
        let below: Vec<usize> = (0..a.len())
            .filter(|&j| chain(&turned, &[turned.joints[j].id].into())[neck])
            .collect();
        assert!(below.contains(&head) && below.len() >= 3, "{below:?}");
        for j in 0..a.len() {
            let want = if below.contains(&j) {
                a[j].1 + delta
            } else {
                a[j].1
            };
            assert!(
                (b[j].1 - want).length() < 1e-5,
                "joint {j}: {} {want}",
                b[j].1
            );
            assert_eq!(b[j].0, a[j].0, "no joint turns");
        }
        assert!(
            s.joints
                .iter()
                .zip(&turned.joints)
                .all(|(x, y)| x.rest == y.rest)
        );
        // A root's move is the pose's translation, to the bit.
        let root = [turned.joints[0].id].into();
        move_posed(&mut scene, &turned, &root, delta).unwrap();
        let (_, s) = skin(&scene, id).unwrap();
        assert_eq!(
            s.joints[0].posed.translation,
            turned.joints[0].posed.translation + delta
        );
    }

    #[test]
    fn moving_a_rest_joint_leaves_its_children_in_place() {
        let (mut scene, id) = creature();
        let start = skin(&scene, id).unwrap().1.clone();
        let chest = 1;
        let delta = Vec3::new(0.0, 0.2, 0.0);
        move_rest(&mut scene, &start, &[start.joints[chest].id].into(), delta);
        let (_, s) = skin(&scene, id).unwrap();
        let (a, b) = (
            world_frames(&start, Space::Rest),
            world_frames(s, Space::Rest),
        );
        for j in 0..a.len() {
            let want = if j == chest { a[j].1 + delta } else { a[j].1 };
            assert!((b[j].1 - want).length() < 1e-5, "joint {j}");
        }
    }

    #[test]
    fn the_chain_runs_from_the_selection_to_the_root() {
        let (scene, id) = creature();
        let (_, s) = skin(&scene, id).unwrap();
        let head = joint_named(&scene, id, "head");
        let on = chain(s, &[s.joints[head].id].into());
        let names: Vec<&str> = (0..on.len())
            .filter(|&i| on[i])
            .map(|i| s.joints[i].name.as_str())
            .collect();
        assert_eq!(names, ["pelvis", "chest", "neck", "head"]);
    }
}
