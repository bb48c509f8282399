//! The import entry points: a skin and its clips from a file, or merged into a scene.

use std::path::Path;

use super::merge::{MergeReport, merge_clips};
use super::source::{GltfFile, MAX_GLTF_BYTES};
use super::warning::ImportWarning;
use super::{clips, skeleton};
use crate::deform::{Deformer, Skin};
use crate::scene::{MAX_DEFORMERS, Scene};
use crate::validate::{FieldPath, Validate, ValidationError};

/// Why a glTF file could not be imported. Every message starts with the file's path.
#[derive(Debug, thiserror::Error)]
pub enum ImportError {
    /// The file (or an external buffer) could not be read.
    #[error("{file}: {error}")]
    Io {
        /// The file.
        file: String,
        /// What the system said (in the message, not as a separate source, so that it is not
        /// printed twice).
        error: std::io::Error,
    },
    /// The file and its external buffers are larger than the limit.
    #[error("{file}: the file and its buffers hold {bytes} bytes; imports read at most {limit}")]
    TooLarge {
        /// The file.
        file: String,
        /// Bytes found (so far).
        bytes: u64,
        /// The limit ([`MAX_GLTF_BYTES`] unless the caller chose another).
        limit: u64,
    },
    /// The file is not valid glTF 2.0 (JSON, GLB layout, or the document's own rules).
    #[error("{file}: not a valid glTF 2.0 file: {message}")]
    Parse {
        /// The file.
        file: String,
        /// What the glTF reader said.
        message: String,
    },
    /// A buffer could not be loaded.
    #[error("{file}: buffer {buffer} {reason}")]
    Buffer {
        /// The file.
        file: String,
        /// The buffer index.
        buffer: usize,
        /// What is wrong.
        reason: String,
    },
    /// The file has no skin, so there is no skeleton to import.
    #[error("{file}: the file has no skins, so there is no skeleton to import")]
    NoSkins {
        /// The file.
        file: String,
    },
    /// The requested skin does not exist.
    #[error("{file}: skin {index} was asked for, but the file has {count} skins (0 to {})", count.saturating_sub(1))]
    SkinIndex {
        /// The file.
        file: String,
        /// The index asked for.
        index: usize,
        /// Skins in the file.
        count: usize,
    },
    /// The skin lists no joints.
    #[error("{file}: skin {skin} has no joints")]
    NoJoints {
        /// The file.
        file: String,
        /// The skin index.
        skin: usize,
    },
    /// Animations were required, and the file has none this skin can play.
    #[error("{file}: the file has no animations of skin {skin}'s joints")]
    NoAnimations {
        /// The file.
        file: String,
        /// The skin index.
        skin: usize,
    },
    /// The path names a FIFO, a device, a folder or another non-regular file.
    #[error("{file}: {kind} is not read; give a regular .gltf or .glb file")]
    NotAFile {
        /// The path.
        file: String,
        /// What it is instead.
        kind: &'static str,
    },
    /// The document's graph breaks a rule the readers rely on (a node with two parents, a
    /// channel targeting a missing node, too many joints, …).
    #[error("{file}: {reason}")]
    Graph {
        /// The file.
        file: String,
        /// What is wrong, naming the node, skin or channel.
        reason: String,
    },
    /// The node tree is not a tree (a node is its own ancestor).
    #[error("{file}: the node hierarchy has a cycle through node {node}")]
    Cycle {
        /// The file.
        file: String,
        /// A node on the cycle.
        node: usize,
    },
    /// An accessor's data is missing or has the wrong count or values.
    #[error("{file}: {what}: {reason}")]
    Accessor {
        /// The file.
        file: String,
        /// What was being read (e.g. `skin 0 inverse bind matrices`).
        what: String,
        /// What is wrong.
        reason: String,
    },
    /// The imported skeleton breaks a rule of sinew's skeletons.
    #[error("{file}: the imported skeleton is not valid: {error}")]
    Invalid {
        /// The file.
        file: String,
        /// The field and what is wrong.
        error: ValidationError,
    },
    /// Merging by joint name found nothing to add: none of the file's clips animate a joint of
    /// the scene's skin.
    #[error(
        "{file}: none of the file's clips animate a joint of the scene's skin (deformers[{deformer}]); joint names must match"
    )]
    NothingToMerge {
        /// The file.
        file: String,
        /// Index of the scene's skin deformer.
        deformer: usize,
    },
    /// The scene has no room for another deformer.
    #[error("{file}: the scene already has {MAX_DEFORMERS} deformers; no room for a skin")]
    NoRoom {
        /// The file.
        file: String,
    },
}

/// What to import.
#[derive(Debug, Clone, PartialEq)]
pub struct ImportOptions {
    /// Which of the file's skins (0 for the first).
    pub skin: usize,
    /// Whether a file without animations of the skin is an error.
    pub require_animations: bool,
    /// Most bytes to read (the file plus its external buffers).
    pub max_bytes: u64,
}

impl Default for ImportOptions {
    fn default() -> Self {
        Self {
            skin: 0,
            require_animations: false,
            max_bytes: MAX_GLTF_BYTES,
        }
    }
}

/// A skeleton and its clips as read from a file.
#[derive(Debug, Clone, PartialEq)]
pub struct ImportedSkin {
    /// Joints (parents before children, unique names) and clips; valid by
    /// [`Skin`]'s validation.
    pub skin: Skin,
    /// The glTF node index of each joint, in `skin.joints` order.
    pub nodes: Vec<usize>,
    /// What could not be carried over exactly.
    pub warnings: Vec<ImportWarning>,
}

/// Reads skin `options.skin` of the glTF file at `path`: its joints and every animation of them.
///
/// Rest transforms come from the inverse bind matrices when the skin has them (the bind pose),
/// the authored pose (`posed`) from the nodes' transforms; see `docs/gltf.md` for every rule.
pub fn import_skin(path: &Path, options: &ImportOptions) -> Result<ImportedSkin, ImportError> {
    let file = GltfFile::open(path, options.max_bytes)?;
    let count = file.document.skins().len();
    if count == 0 {
        return Err(ImportError::NoSkins { file: file.name() });
    }
    if options.skin >= count {
        return Err(ImportError::SkinIndex {
            file: file.name(),
            index: options.skin,
            count,
        });
    }
    let mut warnings = Vec::new();
    let skeleton = skeleton::read_skeleton(&file, options.skin, &mut warnings)?;
    let clips = clips::read_clips(&file, &skeleton, &mut warnings)?;
    if options.require_animations && clips.is_empty() {
        return Err(ImportError::NoAnimations {
            file: file.name(),
            skin: options.skin,
        });
    }
    let mut skin = skeleton.skin;
    skin.clips = clips;
    skin.validate(&FieldPath::root())
        .map_err(|error| ImportError::Invalid {
            file: file.name(),
            error,
        })?;
    Ok(ImportedSkin {
        skin,
        nodes: skeleton.nodes,
        warnings,
    })
}

/// What [`import_into_scene`] did.
#[derive(Debug, Clone, PartialEq)]
pub struct ImportReport {
    /// Index of the skin deformer in `scene.deformers` that received the import.
    pub deformer: usize,
    /// Whether that skin was created (the scene had none) rather than merged into.
    pub created: bool,
    /// Joints in the file's skin.
    pub joints: usize,
    /// Names and durations (seconds) of the clips added to the scene.
    pub clips: Vec<(String, f32)>,
    /// Everything that could not be carried over exactly, import and merge together.
    pub warnings: Vec<ImportWarning>,
}

/// Imports the file's skeleton and clips into `scene`: into its first skin deformer by joint name
/// ([`merge_clips`]), or, when the scene has no skin, as a new skin deformer appended to
/// `scene.deformers`.
///
/// The scene is changed only when the whole import succeeds and the scene stays valid; a merge
/// that would add no clip is an error ([`ImportError::NothingToMerge`]).
pub fn import_into_scene(
    scene: &mut Scene,
    path: &Path,
    options: &ImportOptions,
) -> Result<ImportReport, ImportError> {
    let imported = import_skin(path, options)?;
    let file = path.display().to_string();
    let mut out = scene.clone();
    let existing = out
        .deformers
        .iter()
        .position(|d| matches!(d, Deformer::Skin(_)));
    let joints = imported.skin.joints.len();
    let mut warnings = imported.warnings.clone();
    let (deformer, created, clips) = match existing {
        Some(index) => {
            let Deformer::Skin(target) = &mut out.deformers[index] else {
                unreachable!("position found a skin here");
            };
            let MergeReport {
                clips,
                warnings: merged,
            } = merge_clips(target, &imported);
            if clips.is_empty() {
                return Err(ImportError::NothingToMerge {
                    file,
                    deformer: index,
                });
            }
            warnings.extend(merged);
            (index, false, clips)
        }
        None => {
            if out.deformers.len() >= MAX_DEFORMERS {
                return Err(ImportError::NoRoom { file });
            }
            let clips = imported.skin.clips.iter().map(|c| c.name.clone()).collect();
            out.deformers.push(Deformer::Skin(imported.skin));
            (out.deformers.len() - 1, true, clips)
        }
    };
    out.validate(&FieldPath::root())
        .map_err(|error| ImportError::Invalid {
            file: file.clone(),
            error,
        })?;
    let Deformer::Skin(skin) = &out.deformers[deformer] else {
        unreachable!("the import target is a skin");
    };
    let clips = clips
        .into_iter()
        .map(|name: String| {
            let duration = skin
                .clip_index(&name)
                .map_or(0.0, |c| skin.clips[c].duration());
            (name, duration)
        })
        .collect();
    *scene = out;
    Ok(ImportReport {
        deformer,
        created,
        joints,
        clips,
        warnings,
    })
}
