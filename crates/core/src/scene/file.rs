//! Reading and writing scene files: RON with line/column errors, validation, atomic saves.

use super::{MAX_FILE_BYTES, Scene};
use crate::read::{ReadError, read_bounded};
use crate::validate::{FieldPath, Validate, ValidationError};

use std::io::Write;
use std::path::{Path, PathBuf};

/// Why a scene could not be loaded or saved.
#[derive(Debug, thiserror::Error)]
pub enum SceneError {
    /// The file could not be read or written.
    #[error("{file}: {error}")]
    Io {
        /// The file.
        file: String,
        /// What the system said (in the message, not as a separate cause, so a report of the
        /// chain says it once).
        error: std::io::Error,
    },
    /// The file is larger than [`MAX_FILE_BYTES`].
    #[error("{file}: the file is {bytes} bytes; scene files may be at most {MAX_FILE_BYTES} bytes")]
    TooLarge {
        /// The file.
        file: String,
        /// Its size.
        bytes: u64,
    },
    /// The path names a FIFO, a device, a folder or another non-regular file.
    #[error("{file}: {kind} is not read; give a scene file (.ron)")]
    NotAFile {
        /// The path.
        file: String,
        /// What it is instead.
        kind: &'static str,
    },
    /// The file is not UTF-8 text.
    #[error(
        "{file}:{line}:{column}: the file is not UTF-8 text (byte {offset} is not valid UTF-8); \
         save it as UTF-8"
    )]
    Encoding {
        /// The file.
        file: String,
        /// 1-based line of the first bad byte.
        line: usize,
        /// 1-based column (in characters) of the first bad byte.
        column: usize,
        /// Its offset in bytes from the start of the file.
        offset: usize,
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

/// `data` as UTF-8 text, or the position of the first bad byte.
fn utf8_text(data: Vec<u8>, file: &str) -> Result<String, SceneError> {
    String::from_utf8(data).map_err(|e| {
        let offset = e.utf8_error().valid_up_to();
        let good = String::from_utf8_lossy(&e.as_bytes()[..offset]);
        let line = good.matches('\n').count() + 1;
        let column = good.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
        SceneError::Encoding {
            file: file.to_owned(),
            line,
            column,
            offset,
        }
    })
}

/// Most nested values the scene parser follows: deep enough for [`crate::ir::MAX_STACK_DEPTH`]
/// nested groups (about seven parser levels each), shallow enough that a hostile file cannot
/// overflow the stack.
const RECURSION_LIMIT: usize = 320;

impl Scene {
    /// Parses and validates scene text; `file` names the source in errors. A leading
    /// byte-order mark (which some Windows editors write) is skipped.
    pub fn from_ron(text: &str, file: &str) -> Result<Self, SceneError> {
        let text = text.strip_prefix('\u{feff}').unwrap_or(text);
        let syntax = |e: ron::error::SpannedError, path: String| SceneError::Syntax {
            file: file.to_owned(),
            line: e.span.start.line,
            column: e.span.start.col,
            path,
            message: match e.code {
                // ron's own text advises a crate to the programmer; say what the file does.
                ron::Error::ExceededRecursionLimit => format!(
                    "the scene nests deeper than a file may ({RECURSION_LIMIT} parser levels; \
                     groups may nest at most {} deep)",
                    crate::ir::MAX_STACK_DEPTH
                ),
                code => code.to_string(),
            },
        };
        let options = ron::Options::default().with_recursion_limit(RECURSION_LIMIT);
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
        let io = |error| SceneError::Io {
            file: file.clone(),
            error,
        };
        let data = read_bounded(path, MAX_FILE_BYTES).map_err(|e| match e {
            ReadError::Io(error) => io(error),
            ReadError::NotAFile(kind) => SceneError::NotAFile {
                file: file.clone(),
                kind,
            },
            ReadError::TooLarge { bytes, .. } => SceneError::TooLarge {
                file: file.clone(),
                bytes,
            },
        })?;
        let text = utf8_text(data, &file)?;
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
        write_atomic(path, text.as_bytes()).map_err(|error| SceneError::Io { file, error })?;
        Ok(text)
    }
}

/// Writes `bytes` to `path` atomically: a temporary file beside it is written, flushed to disk
/// and renamed over `path`, so a failed write leaves the previous file as it was.
///
/// The temporary file has an unpredictable name and is created exclusively (`O_EXCL`), so a
/// file or symlink planted beside the target cannot redirect the write. Where `path` itself is
/// a symlink, the rename replaces the link with the new file; the file the link pointed to is
/// left as it was.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let (tmp, mut f) = create_temp_beside(path)?;
    let mut write = || -> std::io::Result<()> {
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

/// A new file beside `path` (same folder, so the rename stays on one file system) with a name
/// no one can predict, created exclusively.
fn create_temp_beside(path: &Path) -> std::io::Result<(PathBuf, std::fs::File)> {
    use std::hash::{BuildHasher, Hasher};
    use std::sync::atomic::{AtomicU64, Ordering};
    static COUNTER: AtomicU64 = AtomicU64::new(0);
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "scene.ron".into());
    let mut last = None;
    for _ in 0..16 {
        // RandomState is seeded from the system's randomness once per process.
        let mut hasher = std::collections::hash_map::RandomState::new().build_hasher();
        hasher.write_u64(COUNTER.fetch_add(1, Ordering::Relaxed));
        hasher.write_u32(std::process::id());
        let tmp = path.with_file_name(format!(".{name}.{:016x}.tmp", hasher.finish()));
        match std::fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&tmp)
        {
            Ok(file) => return Ok((tmp, file)),
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => last = Some(e),
            Err(e) => return Err(e),
        }
    }
    Err(last.expect("the loop ran"))
}

#[cfg(test)]
mod tests {
    #[test]
    fn non_files_bad_utf8_and_a_byte_order_mark() {
        use super::*;
        let dir = std::env::temp_dir().join(format!("sinew-scene-read-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let e = Scene::load(&dir).unwrap_err();
        assert!(
            matches!(
                e,
                SceneError::NotAFile {
                    kind: "a folder",
                    ..
                }
            ),
            "{e}"
        );
        #[cfg(unix)]
        {
            let e = Scene::load(Path::new("/dev/zero")).unwrap_err();
            assert!(e.to_string().contains("a device is not read"), "{e}");
        }
        let path = dir.join("latin1.ron");
        std::fs::write(&path, b"// caf\xe9\n(version: 1)").unwrap();
        let e = Scene::load(&path).unwrap_err().to_string();
        assert!(
            e.contains("latin1.ron:1:7: the file is not UTF-8 text (byte 6"),
            "{e}"
        );
        let bom = format!("\u{feff}{}", crate::scene::DEFAULT_SCENE_RON);
        let path = dir.join("bom.ron");
        std::fs::write(&path, &bom).unwrap();
        assert_eq!(Scene::load(&path).unwrap(), Scene::default_scene());
    }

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
        // A non-empty folder at the target makes the rename fail.
        let path = dir.join("keep.ron");
        std::fs::create_dir_all(&path).unwrap();
        std::fs::write(path.join("inside"), "previous contents").unwrap();
        let err = Scene::default_scene().save(&path).unwrap_err();
        assert!(matches!(err, SceneError::Io { .. }), "{err}");
        assert_eq!(
            std::fs::read_to_string(path.join("inside")).unwrap(),
            "previous contents"
        );
        let left: Vec<_> = std::fs::read_dir(&dir).unwrap().collect();
        assert_eq!(left.len(), 1, "the temporary file was left behind");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[cfg(unix)]
    #[test]
    fn a_planted_symlink_cannot_redirect_a_save() {
        let dir = std::env::temp_dir().join(format!("sinew-planted-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        let victim = dir.join("victim.txt");
        std::fs::write(&victim, "keep me").unwrap();
        // The old fixed temporary name, planted as a link to another file.
        let path = dir.join("scene.ron");
        std::os::unix::fs::symlink(&victim, dir.join(".scene.ron.tmp")).unwrap();
        Scene::default_scene().save(&path).unwrap();
        assert_eq!(std::fs::read_to_string(&victim).unwrap(), "keep me");
        assert_eq!(Scene::load(&path).unwrap(), Scene::default_scene());
        // A save over a symlink replaces the link, not the file it points to.
        let link = dir.join("link.ron");
        std::os::unix::fs::symlink(&victim, &link).unwrap();
        Scene::default_scene().save(&link).unwrap();
        assert_eq!(std::fs::read_to_string(&victim).unwrap(), "keep me");
        assert!(!std::fs::symlink_metadata(&link).unwrap().is_symlink());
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
