//! Reading a glTF file and its buffers: `.glb` (the BIN chunk), base64 `data:` URIs and external
//! files next to the document, all within [`MAX_GLTF_BYTES`].

use std::path::{Path, PathBuf};

use super::base64;
use super::import::ImportError;
use crate::read::{ReadError, read_bounded};

/// Most bytes an import reads: the file plus every external buffer it names (256 MiB).
pub const MAX_GLTF_BYTES: u64 = 256 * 1024 * 1024;

/// A parsed and validated glTF document with its buffers loaded.
#[derive(Debug)]
pub struct GltfFile {
    /// The file it was read from.
    pub path: PathBuf,
    /// The document (nodes, skins, animations, accessors).
    pub document: ::gltf::Document,
    /// The contents of each buffer, by buffer index.
    pub buffers: Vec<Vec<u8>>,
}

impl GltfFile {
    /// Reads `path` (`.gltf` JSON or `.glb` binary) and every buffer it uses, reading at most
    /// `max_bytes` in all (see [`MAX_GLTF_BYTES`]).
    ///
    /// External buffers must be relative paths inside the document's folder (no `..`, no other
    /// URI scheme than `data:`).
    pub fn open(path: &Path, max_bytes: u64) -> Result<Self, ImportError> {
        let file = path.display().to_string();
        let io = |error: std::io::Error| ImportError::Io {
            file: file.clone(),
            error,
        };
        let data = read_bounded(path, max_bytes).map_err(|e| match e {
            ReadError::Io(error) => io(error),
            ReadError::NotAFile(kind) => ImportError::NotAFile {
                file: file.clone(),
                kind,
            },
            ReadError::TooLarge { bytes, limit } => ImportError::TooLarge {
                file: file.clone(),
                bytes,
                limit,
            },
        })?;
        let bytes = data.len() as u64;
        let parse = |e: ::gltf::Error| ImportError::Parse {
            file: file.clone(),
            message: e.to_string(),
        };
        // The crate's own validation indexes a primitive's POSITION accessor unchecked: check
        // that first, then validate.
        super::checks::check_glb_header(&file, &data)?;
        let unvalidated = ::gltf::Gltf::from_slice_without_validation(&data).map_err(parse)?;
        super::checks::check_before_validation(&file, unvalidated.document.as_json())?;
        let gltf = ::gltf::Gltf {
            document: ::gltf::Document::from_json(unvalidated.document.into_json())
                .map_err(parse)?,
            blob: unvalidated.blob,
        };
        super::checks::check_document(&file, &gltf.document)?;
        let folder = path.parent().unwrap_or(Path::new("."));
        let mut total = bytes;
        let mut blob = gltf.blob;
        let document = gltf.document;
        let mut buffers = Vec::with_capacity(document.buffers().len());
        for buffer in document.buffers() {
            let index = buffer.index();
            let bad = |reason: String| ImportError::Buffer {
                file: file.clone(),
                buffer: index,
                reason,
            };
            let contents = match buffer.source() {
                ::gltf::buffer::Source::Bin => blob.take().ok_or_else(|| {
                    bad("uses the binary chunk, which the file does not have (or another buffer took it)".into())
                })?,
                ::gltf::buffer::Source::Uri(uri) => {
                    if let Some(rest) = uri.strip_prefix("data:") {
                        let (_, payload) = rest.split_once(";base64,").ok_or_else(|| {
                            bad("a data: URI must be base64 (`data:...;base64,...`)".into())
                        })?;
                        base64::decode(payload).map_err(|e| bad(e.to_string()))?
                    } else {
                        let external = external_path(folder, uri).map_err(&bad)?;
                        let contents = read_bounded(&external, max_bytes.saturating_sub(total)).map_err(|e| {
                            match e {
                                ReadError::TooLarge { bytes, .. } => ImportError::TooLarge {
                                    file: file.clone(),
                                    bytes: total + bytes,
                                    limit: max_bytes,
                                },
                                e => bad(format!("{}: {e}", external.display())),
                            }
                        })?;
                        total += contents.len() as u64;
                        contents
                    }
                }
            };
            if contents.len() < buffer.length() {
                return Err(bad(format!(
                    "declares {} bytes but holds {}",
                    buffer.length(),
                    contents.len()
                )));
            }
            buffers.push(contents);
        }
        Ok(Self {
            path: path.to_owned(),
            document,
            buffers,
        })
    }

    /// The file name for messages.
    pub fn name(&self) -> String {
        self.path.display().to_string()
    }

    /// The bytes of buffer `buffer`, for the `gltf` crate's readers.
    pub(crate) fn buffer_data(&self, buffer: ::gltf::Buffer<'_>) -> Option<&[u8]> {
        self.buffers.get(buffer.index()).map(Vec::as_slice)
    }
}

/// The file an external buffer URI names, relative to `folder`: percent-escapes decoded, and
/// refused when absolute, with a scheme, or climbing out of the folder.
fn external_path(folder: &Path, uri: &str) -> Result<PathBuf, String> {
    if uri.contains("://") || uri.starts_with('/') || uri.starts_with('\\') {
        return Err(format!(
            "external buffer {uri:?}: only relative paths next to the file and data: URIs are read"
        ));
    }
    let decoded = percent_decode(uri).ok_or_else(|| format!("bad percent-escape in {uri:?}"))?;
    let relative = Path::new(&decoded);
    if relative.components().any(|c| {
        !matches!(
            c,
            std::path::Component::Normal(_) | std::path::Component::CurDir
        )
    }) {
        return Err(format!(
            "external buffer {uri:?}: the path must stay inside the file's folder"
        ));
    }
    let joined = folder.join(relative);
    // The text stays inside; a symlink on the way may still lead out. Compare where both
    // really are.
    let real_folder = folder
        .canonicalize()
        .map_err(|e| format!("{}: {e}", folder.display()))?;
    let real = joined
        .canonicalize()
        .map_err(|e| format!("external buffer {uri:?}: {}: {e}", joined.display()))?;
    if !real.starts_with(&real_folder) {
        return Err(format!(
            "external buffer {uri:?} leads to {} through a symlink, outside the file's folder",
            real.display()
        ));
    }
    Ok(real)
}

/// Decodes `%XX` escapes of a URI path; `None` for a malformed escape or non-UTF-8 result.
fn percent_decode(s: &str) -> Option<String> {
    let bytes = s.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        if bytes[i] == b'%' {
            let hex = std::str::from_utf8(bytes.get(i + 1..i + 3)?).ok()?;
            out.push(u8::from_str_radix(hex, 16).ok()?);
            i += 3;
        } else {
            out.push(bytes[i]);
            i += 1;
        }
    }
    String::from_utf8(out).ok()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn external_paths_stay_in_the_folder() {
        let dir = std::env::temp_dir().join(format!("sinew-external-{}", std::process::id()));
        let folder = dir.join("models");
        std::fs::create_dir_all(&folder).unwrap();
        std::fs::write(folder.join("a b.bin"), b"inside").unwrap();
        std::fs::write(dir.join("secret.bin"), b"outside").unwrap();
        let real = folder.canonicalize().unwrap();
        assert_eq!(
            external_path(&folder, "a%20b.bin").unwrap(),
            real.join("a b.bin")
        );
        #[cfg(unix)]
        {
            let link = folder.join("link.bin");
            let _ = std::fs::remove_file(&link);
            std::os::unix::fs::symlink("../secret.bin", &link).unwrap();
            let e = external_path(&folder, "link.bin").unwrap_err();
            assert!(e.contains("through a symlink"), "{e}");
        }
        let folder = folder.as_path();
        for bad in [
            "../x.bin",
            "/etc/x.bin",
            "http://host/x.bin",
            "a/../../x.bin",
        ] {
            assert!(external_path(folder, bad).is_err(), "{bad} was accepted");
        }
        assert!(percent_decode("%zz").is_none());
    }
}
