//! Reading and writing scene files: RON with line/column errors, validation, atomic saves.

use super::{MAX_FILE_BYTES, Scene};
use crate::validate::{FieldPath, Validate, ValidationError};

use std::io::Write;
use std::path::{Path, PathBuf};

/// Why a scene could not be loaded or saved.
#[derive(Debug, thiserror::Error)]
pub enum SceneError {
    /// The file could not be read or written.
    #[error("{file}: {source}")]
    Io {
        /// The file.
        file: String,
        /// What the system said.
        source: std::io::Error,
    },
    /// The file is larger than [`MAX_FILE_BYTES`].
    #[error("{file}: the file is {bytes} bytes; scene files may be at most {MAX_FILE_BYTES} bytes")]
    TooLarge {
        /// The file.
        file: String,
        /// Its size.
        bytes: u64,
    },
    /// The text is not valid RON for a scene.
    #[error("{file}:{line}:{column}: {}{message}", if path.is_empty() { String::new() } else { format!("{path}: ") })]
    Syntax {
        /// The file.
        file: String,
        /// 1-based line of the error.
        line: usize,
        /// 1-based column of the error.
        column: usize,
        /// Field path at the error, when known (e.g. `brushes[2].shape`).
        path: String,
        /// What the parser expected.
        message: String,
    },
    /// The RON parsed, but a value is not allowed.
    #[error("{file}: {error}")]
    Invalid {
        /// The file.
        file: String,
        /// The field and what is wrong with it.
        error: ValidationError,
    },
    /// The scene could not be written as RON.
    #[error("{file}: could not write the scene as RON: {message}")]
    Serialize {
        /// The file.
        file: String,
        /// What the serializer said.
        message: String,
    },
}

impl Scene {
    /// Parses and validates scene text; `file` names the source in errors.
    pub fn from_ron(text: &str, file: &str) -> Result<Self, SceneError> {
        let syntax = |e: ron::error::SpannedError, path: String| SceneError::Syntax {
            file: file.to_owned(),
            line: e.span.start.line,
            column: e.span.start.col,
            path,
            message: e.code.to_string(),
        };
        // Deep enough for MAX_STACK_DEPTH nested groups (about seven parser levels each), shallow
        // enough that a hostile file cannot overflow the stack.
        let options = ron::Options::default().with_recursion_limit(320);
        let mut de = ron::Deserializer::from_str_with_options(text, &options)
            .map_err(|e| syntax(e, String::new()))?;
        let scene = match serde_path_to_error::deserialize::<_, Scene>(&mut de) {
            Ok(scene) => scene,
            Err(e) => {
                let path = field_path(e.path());
                return Err(syntax(de.span_error(e.into_inner()), path));
            }
        };
        de.end()
            .map_err(|e| syntax(de.span_error(e), String::new()))?;
        scene.check().map_err(|error| SceneError::Invalid {
            file: file.to_owned(),
            error,
        })?;
        Ok(scene)
    }

    /// Checks the scene by the rules loading applies after parsing: every field's own checks,
    /// then the rules of the whole that compiling enforces (overlapping repeats, nesting depth).
    /// The error names the field path, e.g. `brushes[3].shape.radius`. An editor runs it on an
    /// edited scene before the edit enters the project.
    pub fn check(&self) -> Result<(), ValidationError> {
        let invalid = |e| match e {
            crate::ir::CompileError::Invalid(error) => error,
        };
        self.validate(&FieldPath::root())?;
        self.compile().map_err(invalid)?;
        self.compile_edits().map_err(invalid)?;
        Ok(())
    }

    /// Reads, parses and validates the scene file at `path`.
    pub fn load(path: &Path) -> Result<Self, SceneError> {
        Self::load_with_source(path).map(|(scene, _)| scene)
    }

    /// Like [`Scene::load`], also returning the file's text (to save over with
    /// [`Scene::save_preserving`]).
    pub fn load_with_source(path: &Path) -> Result<(Self, String), SceneError> {
        let file = path.display().to_string();
        let io = |source| SceneError::Io {
            file: file.clone(),
            source,
        };
        let bytes = std::fs::metadata(path).map_err(io)?.len();
        if bytes > MAX_FILE_BYTES {
            return Err(SceneError::TooLarge { file, bytes });
        }
        let text = std::fs::read_to_string(path).map_err(io)?;
        Self::from_ron(&text, &file).map(|scene| (scene, text))
    }

    /// The scene as pretty RON text.
    pub fn to_ron(&self) -> Result<String, ron::Error> {
        let config = ron::ser::PrettyConfig::new()
            .depth_limit(12)
            .struct_names(true)
            .indentor("  ");
        ron::ser::to_string_pretty(self, config)
    }

    /// Writes the scene to `path` atomically: a temporary file beside it is written, flushed to
    /// disk and renamed over `path`, so a failed save leaves the previous file as it was.
    pub fn save(&self, path: &Path) -> Result<(), SceneError> {
        self.save_preserving(path, None).map(drop)
    }

    /// Like [`Scene::save`], but over `source`, the text the scene was loaded from (or last
    /// saved as): its comments and layout are kept wherever values did not change
    /// ([`Scene::to_ron_preserving`]); without a source, the canonical layout. Returns the text
    /// written, the source for the next save.
    pub fn save_preserving(&self, path: &Path, source: Option<&str>) -> Result<String, SceneError> {
        let file = path.display().to_string();
        let text = match source {
            Some(source) => self.to_ron_preserving(source),
            None => self.to_ron().map(|t| t + "\n"),
        }
        .map_err(|e| SceneError::Serialize {
            file: file.clone(),
            message: e.to_string(),
        })?;
        write_atomic(path, text.as_bytes()).map_err(|source| SceneError::Io { file, source })?;
        Ok(text)
    }
}

/// Writes `bytes` to `path` atomically: a temporary file beside it is written, flushed to disk
/// and renamed over `path`, so a failed write leaves the previous file as it was.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let tmp = temp_path(path);
    let write = || -> std::io::Result<()> {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        std::fs::rename(&tmp, path)
    };
    write().inspect_err(|_| {
        let _ = std::fs::remove_file(&tmp);
    })
}

/// The parser's path in the form validation uses (`brushes[1].shape`): enum variant names,
/// which serde lists as path segments, are left out.
fn field_path(path: &serde_path_to_error::Path) -> String {
    use serde_path_to_error::Segment;
    let mut out = FieldPath::root();
    for segment in path.iter() {
        out = match segment {
            Segment::Seq { index } => out.index(*index),
            Segment::Map { key } => out.field(key),
            Segment::Enum { .. } | Segment::Unknown => out,
        };
    }
    out.to_string()
}

/// `dir/.name.tmp` beside `path`: same directory, so the rename stays on one file system.
pub(crate) fn temp_path(path: &Path) -> PathBuf {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "scene.ron".into());
    path.with_file_name(format!(".{name}.tmp"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_scene_round_trips() {
        let scene = Scene::default_scene();
        let dir = std::env::temp_dir().join(format!("sinew-rt-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("a.ron");
        scene.save(&path).unwrap();
        let again = Scene::load(&path).unwrap();
        assert_eq!(scene, again);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn failed_save_keeps_previous_file() {
        let dir = std::env::temp_dir().join(format!("sinew-fail-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("keep.ron");
        std::fs::write(&path, "previous contents").unwrap();
        // A directory where the temporary file would go makes the write fail.
        std::fs::create_dir_all(temp_path(&path)).unwrap();
        let err = Scene::default_scene().save(&path).unwrap_err();
        assert!(matches!(err, SceneError::Io { .. }), "{err}");
        assert_eq!(std::fs::read_to_string(&path).unwrap(), "previous contents");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn syntax_error_names_line_and_column() {
        let err = Scene::from_ron(
            "Scene(\n  version: 1,\n  brushes: [Brush(shape: Blob(radius: 1.0))],\n)",
            "x.ron",
        )
        .unwrap_err()
        .to_string();
        assert!(err.starts_with("x.ron:3:"), "{err}");
        assert!(err.contains("brushes[0].shape"), "{err}");
        assert!(err.contains("Blob"), "{err}");
    }
}
