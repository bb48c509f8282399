//! What the `gltf` crate's accessors and readers assume of a document, checked before they run:
//! they `unwrap` an animation channel's target node and property (which the crate's validation
//! does not look at), reach `unreachable!` for an output accessor of an unexpected component
//! type, and panic on sparse accessors with too few values and on accessors of no elements.
//! [`check_document`] runs once when a file is opened; [`check_accessor`] before each read.

use ::gltf::accessor::{DataType, Dimensions};
use ::gltf::json::validation::Checked;

use super::import::ImportError;
use crate::deform::MAX_JOINTS;

/// What a read expects of an accessor: its shape and the component types it can decode.
#[derive(Debug, Clone, Copy)]
pub(super) struct Expected {
    pub(super) dimensions: Dimensions,
    pub(super) types: &'static [DataType],
}

/// Float components only.
pub(super) const FLOATS: &[DataType] = &[DataType::F32];
/// Floats or normalized integers (rotations and morph weights).
pub(super) const FLOATS_OR_NORMALIZED: &[DataType] = &[
    DataType::F32,
    DataType::I8,
    DataType::U8,
    DataType::I16,
    DataType::U16,
];

/// Checks the node graph (every node the child of at most one other, no node its own
/// ancestor), the skins' joint counts, and each animation channel's target and property, so
/// that the crate's accessors never meet an index out of range or an unknown property.
pub(super) fn check_document(file: &str, doc: &::gltf::Document) -> Result<(), ImportError> {
    let graph = |reason: String| ImportError::Graph {
        file: file.to_owned(),
        reason,
    };
    let nodes = doc.nodes().len();
    let mut parent: Vec<Option<usize>> = vec![None; nodes];
    for node in doc.nodes() {
        for child in node.children() {
            let c = child.index();
            if c == node.index() {
                return Err(graph(format!("node {c} is its own child")));
            }
            if let Some(first) = parent[c].replace(node.index()) {
                return Err(graph(format!(
                    "node {c} is a child of both node {first} and node {}: nodes must form trees",
                    node.index()
                )));
            }
        }
    }
    for start in 0..nodes {
        let mut at = start;
        for _ in 0..=nodes {
            match parent[at] {
                Some(p) if p == start => {
                    return Err(ImportError::Cycle {
                        file: file.to_owned(),
                        node: start,
                    });
                }
                Some(p) => at = p,
                None => break,
            }
        }
    }
    for skin in doc.skins() {
        let joints = skin.joints().len();
        if joints > MAX_JOINTS {
            return Err(graph(format!(
                "skin {} has {joints} joints; sinew reads skins of at most {MAX_JOINTS}",
                skin.index()
            )));
        }
    }
    let json = doc.as_json();
    for (a, animation) in json.animations.iter().enumerate() {
        for (c, channel) in animation.channels.iter().enumerate() {
            let at = || format!("animation {a} channel {c}");
            let node = channel.target.node.value();
            if node >= nodes {
                return Err(graph(format!(
                    "{} targets node {node}, but the file has {nodes} nodes",
                    at()
                )));
            }
            if !matches!(channel.target.path, Checked::Valid(_)) {
                return Err(graph(format!(
                    "{} animates an unknown property (glTF 2.0 knows translation, rotation, scale \
                     and weights)",
                    at()
                )));
            }
            if !matches!(
                animation.samplers.get(channel.sampler.value()),
                Some(s) if matches!(s.interpolation, Checked::Valid(_))
            ) {
                return Err(graph(format!(
                    "{} names a missing sampler or one with an unknown interpolation",
                    at()
                )));
            }
        }
    }
    Ok(())
}

/// Length of the binary glTF header: magic, version, total length.
const GLB_HEADER_BYTES: u32 = 12;

/// Checks what the crate's binary reader assumes of a GLB file (`data` starting with `glTF`):
/// that the total length in its header is at least the header's 12 bytes (the reader subtracts
/// them unchecked, an overflow in debug builds: found by fuzzing).
pub(super) fn check_glb_header(file: &str, data: &[u8]) -> Result<(), ImportError> {
    let Some(length) = data
        .strip_prefix(b"glTF")
        .and_then(|rest| rest.get(4..8))
        .map(|b| u32::from_le_bytes([b[0], b[1], b[2], b[3]]))
    else {
        return Ok(());
    };
    if length < GLB_HEADER_BYTES {
        return Err(ImportError::Parse {
            file: file.to_owned(),
            message: format!(
                "the GLB header gives a total length of {length} bytes, shorter than the \
                 {GLB_HEADER_BYTES}-byte header itself"
            ),
        });
    }
    Ok(())
}

/// Checks what the crate's own validation assumes: every mesh primitive's `POSITION`
/// accessor exists (its validation reads that accessor's bounds without a range check).
pub(super) fn check_before_validation(
    file: &str,
    json: &::gltf::json::Root,
) -> Result<(), ImportError> {
    let accessors = json.accessors.len();
    for (m, mesh) in json.meshes.iter().enumerate() {
        for (p, primitive) in mesh.primitives.iter().enumerate() {
            for (semantic, index) in &primitive.attributes {
                if index.value() >= accessors {
                    let semantic = serde_json::to_string(semantic).unwrap_or_default();
                    return Err(ImportError::Graph {
                        file: file.to_owned(),
                        reason: format!(
                            "mesh {m} primitive {p}: attribute {semantic} names accessor {}, \
                             but the file has {accessors} accessors",
                            index.value()
                        ),
                    });
                }
            }
        }
    }
    Ok(())
}

/// Checks that `accessor` can be read as `expected`: its shape and component type, at least one
/// element, and no sparse storage (which sinew does not read).
pub(super) fn check_accessor(
    accessor: &::gltf::Accessor<'_>,
    expected: Expected,
) -> Result<(), String> {
    let index = accessor.index();
    if accessor.count() == 0 {
        return Err(format!("accessor {index} has no elements"));
    }
    if accessor.sparse().is_some() {
        return Err(format!(
            "accessor {index} is sparse, which sinew does not read"
        ));
    }
    if accessor.dimensions() != expected.dimensions {
        return Err(format!(
            "accessor {index} holds {:?} elements; {:?} are expected here",
            accessor.dimensions(),
            expected.dimensions
        ));
    }
    if !expected.types.contains(&accessor.data_type()) {
        return Err(format!(
            "accessor {index} has {:?} components; {} expected here",
            accessor.data_type(),
            names(expected.types)
        ));
    }
    let Some(view) = accessor.view() else {
        return Err(format!("accessor {index} has no buffer view"));
    };
    // The readers assert each element fits in what is left of the view: check the strides and
    // extents they would meet.
    let element = accessor.size();
    let stride = view.stride().unwrap_or(element);
    if stride < element {
        return Err(format!(
            "accessor {index}: its buffer view's stride of {stride} bytes is shorter than an \
             element ({element} bytes)"
        ));
    }
    let needed = (accessor.count() - 1)
        .checked_mul(stride)
        .and_then(|n| n.checked_add(element))
        .and_then(|n| n.checked_add(accessor.offset()));
    if needed.is_none_or(|n| n > view.length()) {
        return Err(format!(
            "accessor {index} reaches past the end of buffer view {} ({} bytes)",
            view.index(),
            view.length()
        ));
    }
    if view
        .offset()
        .checked_add(view.length())
        .is_none_or(|end| end > view.buffer().length())
    {
        return Err(format!(
            "buffer view {} reaches past the end of buffer {}",
            view.index(),
            view.buffer().index()
        ));
    }
    Ok(())
}

fn names(types: &[DataType]) -> String {
    let names: Vec<String> = types.iter().map(|t| format!("{t:?}")).collect();
    names.join(" or ")
}
