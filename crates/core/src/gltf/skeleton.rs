//! A glTF skin's joints as a sinew skeleton: hierarchy, names, rest and authored transforms.
//!
//! Globals are composed in f64 from the node tree. A joint's parent is its nearest ancestor node
//! that is also a joint of the skin (nodes in between are folded into the transform). Positions and
//! rotations are taken from the global matrices, so scales on the way are baked into bone
//! lengths; sinew joints keep no scale.

use std::collections::HashMap;

use glam::{DMat4, DQuat, DVec3, Quat, Vec3};

use super::checks::{Expected, FLOATS, check_accessor};
use super::import::ImportError;
use super::source::GltfFile;
use super::warning::ImportWarning;
use crate::deform::{Joint, MIN_BONE_LENGTH, Pose, Skin};
use ::gltf::accessor::Dimensions;

/// Scales within this of 1 (per axis) count as no scale.
const SCALE_TOLERANCE: f64 = 1e-3;
/// Bind and node poses agree when joints are within this fraction of the skeleton's extent (and
/// [`ROTATION_TOLERANCE`] radians).
const POSE_TOLERANCE: f64 = 1e-4;
/// Rotation agreement between bind and node poses, radians.
const ROTATION_TOLERANCE: f64 = 1e-3;
/// A zero-length bone is lengthened to this fraction of the skeleton's extent.
pub(super) const NUDGE_FRACTION: f32 = 1e-4;

/// A rigid global transform: position and rotation, with the scale it carried.
#[derive(Debug, Clone, Copy)]
struct Frame {
    position: DVec3,
    rotation: DQuat,
    scale: DVec3,
}

impl Frame {
    fn from_matrix(m: &DMat4) -> Self {
        let (scale, rotation, position) = m.to_scale_rotation_translation();
        Self {
            position,
            rotation: rotation.normalize(),
            scale,
        }
    }

    /// `other` relative to `self`, as a sinew pose (no scale).
    fn local(&self, other: &Frame) -> Pose {
        let inverse = self.rotation.conjugate();
        Pose {
            translation: (inverse * (other.position - self.position)).as_vec3(),
            rotation: (inverse * other.rotation).normalize().as_quat(),
        }
    }
}

/// Maps a joint node's local glTF TRS (as its channels key it) to the sinew joint's local pose.
#[derive(Debug, Clone, Copy)]
pub(super) struct KeyMap {
    /// Node-parent space to joint-parent space (affine, scale included).
    point: DMat4,
    /// The rotation part of the same map.
    rotation: DQuat,
}

impl KeyMap {
    /// The sinew local translation of a node translation key.
    pub(super) fn translation(&self, t: [f32; 3]) -> Vec3 {
        self.point
            .transform_point3(Vec3::from(t).as_dvec3())
            .as_vec3()
    }

    /// The sinew local rotation of a node rotation key (`[x, y, z, w]`).
    pub(super) fn rotation(&self, q: [f32; 4]) -> Quat {
        let q = DQuat::from_xyzw(q[0].into(), q[1].into(), q[2].into(), q[3].into());
        (self.rotation * q.normalize()).normalize().as_quat()
    }
}

/// The skeleton of one skin, with what clips need to map channels onto it.
#[derive(Debug, Clone)]
pub(super) struct Skeleton {
    /// Joints only (no clips yet).
    pub skin: Skin,
    /// glTF node of each joint.
    pub nodes: Vec<usize>,
    /// Joint index of each joint node.
    pub joint_of_node: HashMap<usize, usize>,
    /// Per joint, how its channels' keys map to sinew local poses.
    pub key_maps: Vec<KeyMap>,
}

/// The parent of every node (`None` for scene roots), from the children lists.
fn node_parents(doc: &::gltf::Document) -> Vec<Option<usize>> {
    let mut parents = vec![None; doc.nodes().len()];
    for node in doc.nodes() {
        for child in node.children() {
            parents[child.index()].get_or_insert(node.index());
        }
    }
    parents
}

/// The global (scene) matrix of every node from its local TRS, in f64.
fn node_globals(file: &GltfFile, parents: &[Option<usize>]) -> Result<Vec<DMat4>, ImportError> {
    let locals: Vec<DMat4> = file
        .document
        .nodes()
        .map(|n| {
            let m = n.transform().matrix();
            DMat4::from_cols_array_2d(&m.map(|c| c.map(f64::from)))
        })
        .collect();
    let mut globals: Vec<Option<DMat4>> = vec![None; locals.len()];
    for start in 0..locals.len() {
        // Walk up to the first node with a known global, then come back down.
        let mut chain = vec![start];
        let mut at = start;
        while globals[at].is_none() {
            match parents[at] {
                Some(p) if globals[p].is_none() => {
                    if chain.len() > locals.len() {
                        return Err(ImportError::Cycle {
                            file: file.name(),
                            node: start,
                        });
                    }
                    chain.push(p);
                    at = p;
                }
                _ => break,
            }
        }
        for &n in chain.iter().rev() {
            if globals[n].is_none() {
                let parent = parents[n]
                    .and_then(|p| globals[p])
                    .unwrap_or(DMat4::IDENTITY);
                globals[n] = Some(parent * locals[n]);
            }
        }
    }
    Ok(globals
        .into_iter()
        .map(|g| g.unwrap_or(DMat4::IDENTITY))
        .collect())
}

/// Reads skin `index` of `file` (which exists) as a skeleton.
pub(super) fn read_skeleton(
    file: &GltfFile,
    index: usize,
    warnings: &mut Vec<ImportWarning>,
) -> Result<Skeleton, ImportError> {
    let doc = &file.document;
    let skin = doc
        .skins()
        .nth(index)
        .expect("the caller checked the skin index");
    let listed: Vec<usize> = skin.joints().map(|n| n.index()).collect();
    if listed.is_empty() {
        return Err(ImportError::NoJoints {
            file: file.name(),
            skin: index,
        });
    }
    let parents = node_parents(doc);
    let globals = node_globals(file, &parents)?;
    let listed_index: HashMap<usize, usize> =
        listed.iter().enumerate().map(|(i, &n)| (n, i)).collect();
    if listed_index.len() != listed.len() {
        return Err(ImportError::Accessor {
            file: file.name(),
            what: format!("skin {index} joints"),
            reason: "a node is listed twice".into(),
        });
    }

    // The nearest joint ancestor of each listed joint.
    let joint_parent = |node: usize| -> Option<usize> {
        let mut at = parents[node];
        let mut steps = 0;
        while let Some(p) = at {
            if listed_index.contains_key(&p) {
                return Some(p);
            }
            steps += 1;
            if steps > parents.len() {
                return None;
            }
            at = parents[p];
        }
        None
    };

    // Parents before children, otherwise in the file's order.
    let mut order: Vec<usize> = Vec::with_capacity(listed.len());
    let mut placed: HashMap<usize, usize> = HashMap::new();
    for &node in &listed {
        let mut pending = vec![node];
        let mut up = joint_parent(node);
        while let Some(p) = up {
            if placed.contains_key(&p) || pending.contains(&p) {
                break;
            }
            pending.push(p);
            up = joint_parent(p);
        }
        for &n in pending.iter().rev() {
            if let std::collections::hash_map::Entry::Vacant(slot) = placed.entry(n) {
                slot.insert(order.len());
                order.push(n);
            }
        }
    }

    let binds = read_binds(file, &skin, index, &listed)?;
    if binds.is_none() {
        warnings.push(ImportWarning::NoInverseBindMatrices);
    }
    let node_frame: Vec<Frame> = order
        .iter()
        .map(|&n| Frame::from_matrix(&globals[n]))
        .collect();
    let rest_frame: Vec<Frame> = match &binds {
        Some(b) => order
            .iter()
            .map(|n| Frame::from_matrix(&b[listed_index[n]]))
            .collect(),
        None => node_frame.clone(),
    };

    let names = joint_names(doc, &order, warnings);
    let parent_of: Vec<Option<usize>> = order
        .iter()
        .map(|&n| joint_parent(n).map(|p| placed[&p]))
        .collect();

    for (j, frame) in node_frame.iter().chain(&rest_frame).enumerate() {
        let s = frame.scale;
        if (s - DVec3::ONE).abs().max_element() > SCALE_TOLERANCE {
            let name = &names[j % order.len()];
            if !warnings
                .iter()
                .any(|w| matches!(w, ImportWarning::Scale { joint, .. } if joint == name))
            {
                warnings.push(ImportWarning::Scale {
                    joint: name.clone(),
                    scale: s.as_vec3().to_array(),
                    non_uniform: s.max_element() - s.min_element()
                        > SCALE_TOLERANCE * s.abs().max_element(),
                });
            }
        }
    }

    let extent = extent(&rest_frame).max(extent(&node_frame));
    // When the bind pose agrees with the nodes, the nodes' own values (exact, as written) are the
    // rest pose too; otherwise the bind pose is.
    let bind_differs =
        binds.is_some() && compare_poses(&rest_frame, &node_frame, &names, extent, warnings);

    let key_maps: Vec<KeyMap> = order
        .iter()
        .zip(&parent_of)
        .map(|(&node, parent)| {
            let from = parents[node].map_or(DMat4::IDENTITY, |p| globals[p]);
            let to = parent.map_or(
                Frame {
                    position: DVec3::ZERO,
                    rotation: DQuat::IDENTITY,
                    scale: DVec3::ONE,
                },
                |p| node_frame[p],
            );
            let to_parent =
                DMat4::from_quat(to.rotation.conjugate()) * DMat4::from_translation(-to.position);
            let point = to_parent * from;
            KeyMap {
                point,
                rotation: (to.rotation.conjugate() * Frame::from_matrix(&from).rotation)
                    .normalize(),
            }
        })
        .collect();

    let nodes: Vec<::gltf::Node<'_>> = doc.nodes().collect();
    let mut joints: Vec<Joint> = (0..order.len())
        .map(|j| {
            // The node's own TRS through its key map: exact for a joint whose parent node is its
            // parent joint, and the same map its animation keys take.
            let (t, r, _) = nodes[order[j]].transform().decomposed();
            let posed = Pose {
                translation: key_maps[j].translation(t),
                rotation: key_maps[j].rotation(r),
            };
            let rest = if bind_differs {
                match parent_of[j] {
                    Some(p) => rest_frame[p].local(&rest_frame[j]),
                    None => Pose {
                        translation: rest_frame[j].position.as_vec3(),
                        rotation: rest_frame[j].rotation.as_quat(),
                    },
                }
            } else {
                posed
            };
            Joint {
                id: Default::default(),
                name: names[j].clone(),
                parent: parent_of[j].map(|p| p as u32),
                rest,
                posed,
            }
        })
        .collect();
    nudge_zero_length_bones(&mut joints, &rest_frame, extent as f32, warnings);

    Ok(Skeleton {
        skin: Skin {
            joints,
            ..Skin::default()
        },
        joint_of_node: placed,
        nodes: order,
        key_maps,
    })
}

/// The bind matrices (inverses of the inverse bind matrices) in the skin's joint order, or `None`
/// when the skin has none.
fn read_binds(
    file: &GltfFile,
    skin: &::gltf::Skin<'_>,
    index: usize,
    listed: &[usize],
) -> Result<Option<Vec<DMat4>>, ImportError> {
    if skin.inverse_bind_matrices().is_none() {
        return Ok(None);
    }
    let what = format!("skin {index} inverse bind matrices");
    let bad = |reason: String| ImportError::Accessor {
        file: file.name(),
        what: what.clone(),
        reason,
    };
    if let Some(accessor) = skin.inverse_bind_matrices() {
        check_accessor(
            &accessor,
            Expected {
                dimensions: Dimensions::Mat4,
                types: FLOATS,
            },
        )
        .map_err(&bad)?;
    }
    let reader = skin.reader(|b| file.buffer_data(b));
    let matrices: Vec<[[f32; 4]; 4]> = reader
        .read_inverse_bind_matrices()
        .ok_or_else(|| bad("the accessor's data is missing".into()))?
        .collect();
    if matrices.len() < listed.len() {
        return Err(bad(format!(
            "{} matrices for {} joints",
            matrices.len(),
            listed.len()
        )));
    }
    matrices
        .iter()
        .take(listed.len())
        .enumerate()
        .map(|(j, m)| {
            let m = DMat4::from_cols_array_2d(&m.map(|c| c.map(f64::from)));
            let det = m.determinant();
            if !det.is_finite() || det.abs() < 1e-12 {
                return Err(bad(format!(
                    "matrix {j} (node {}) is not invertible",
                    listed[j]
                )));
            }
            Ok(m.inverse())
        })
        .collect::<Result<Vec<_>, _>>()
        .map(Some)
}

/// Joint names: the node's name, `node N` for an unnamed node, `NAME (node N)` for a repeat.
fn joint_names(
    doc: &::gltf::Document,
    order: &[usize],
    warnings: &mut Vec<ImportWarning>,
) -> Vec<String> {
    let nodes: Vec<::gltf::Node<'_>> = doc.nodes().collect();
    let mut names: Vec<String> = Vec::with_capacity(order.len());
    for &n in order {
        let given = nodes[n].name().map(str::trim).filter(|s| !s.is_empty());
        let mut name = match given {
            Some(s) if !names.iter().any(|m| m == s) => s.to_owned(),
            Some(s) => format!("{s} (node {n})"),
            None => format!("node {n}"),
        };
        let mut k = 2;
        while names.contains(&name) {
            name = format!("node {n} #{k}");
            k += 1;
        }
        if given != Some(name.as_str()) {
            warnings.push(ImportWarning::Renamed {
                node: n,
                name: name.clone(),
            });
        }
        names.push(name);
    }
    names
}

/// Diagonal of the box around the joints' positions.
fn extent(frames: &[Frame]) -> f64 {
    let (lo, hi) = frames.iter().fold(
        (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY)),
        |(lo, hi), f| (lo.min(f.position), hi.max(f.position)),
    );
    if frames.is_empty() {
        0.0
    } else {
        (hi - lo).length()
    }
}

/// Warns, and returns `true`, when the bind pose and the nodes' pose place joints apart.
fn compare_poses(
    rest: &[Frame],
    node: &[Frame],
    names: &[String],
    extent: f64,
    warnings: &mut Vec<ImportWarning>,
) -> bool {
    let tolerance = POSE_TOLERANCE * extent + 1e-6;
    let mut differing = 0;
    let mut first = None;
    let mut distance: f64 = 0.0;
    for (j, (r, n)) in rest.iter().zip(node).enumerate() {
        let d = (r.position - n.position).length();
        let angle = r.rotation.angle_between(n.rotation);
        if d > tolerance || angle > ROTATION_TOLERANCE {
            differing += 1;
            first.get_or_insert(j);
            distance = distance.max(d);
        }
    }
    if let Some(first) = first {
        warnings.push(ImportWarning::BindPoseDiffers {
            joints: differing,
            first: names[first].clone(),
            distance: distance as f32,
        });
        return true;
    }
    false
}

/// Lengthens every bone shorter than [`MIN_BONE_LENGTH`] to `NUDGE_FRACTION · extent` (at least
/// ten times the minimum), towards the centroid of the joint's children in the rest pose, or along
/// its parent's +Y (glTF exporters point bones along +Y) when that gives no direction. The posed
/// transform moves the same way when it too sits at the parent's origin.
fn nudge_zero_length_bones(
    joints: &mut [Joint],
    rest: &[Frame],
    extent: f32,
    warnings: &mut Vec<ImportWarning>,
) {
    let by = (NUDGE_FRACTION * extent).max(10.0 * MIN_BONE_LENGTH);
    for j in 0..joints.len() {
        let Some(parent) = joints[j].parent.map(|p| p as usize) else {
            continue;
        };
        if joints[j].rest.translation.length() >= MIN_BONE_LENGTH {
            continue;
        }
        let children: Vec<DVec3> = joints
            .iter()
            .enumerate()
            .filter(|(_, c)| c.parent == Some(j as u32))
            .map(|(c, _)| rest[c].position)
            .collect();
        let towards = if children.is_empty() {
            DVec3::ZERO
        } else {
            children.iter().sum::<DVec3>() / children.len() as f64 - rest[j].position
        };
        let local = rest[parent].rotation.conjugate() * towards;
        let direction = local.try_normalize().unwrap_or(DVec3::Y).as_vec3();
        let offset = direction * by;
        if joints[j].posed.translation.length() < MIN_BONE_LENGTH {
            joints[j].posed.translation = offset;
        }
        joints[j].rest.translation = offset;
        warnings.push(ImportWarning::Nudged {
            joint: joints[j].name.clone(),
            parent: joints[parent].name.clone(),
            by,
        });
    }
}
