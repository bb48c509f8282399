//! Reading an input file with a bound: only regular files (a FIFO, a device or a folder given as
//! a scene or a glTF buffer is refused, never read or waited on), and never more than a limit,
//! whatever the file claims its size is.

use std::fs::File;
use std::io::Read;
use std::path::Path;

/// Why a bounded read failed.
#[derive(Debug, thiserror::Error)]
pub enum ReadError {
    /// The operating system refused (missing file, no permission, …).
    #[error(transparent)]
    Io(#[from] std::io::Error),
    /// The path names something other than a regular file.
    #[error("not a regular file but {0}; only regular files are read")]
    NotAFile(&'static str),
    /// The file holds more than the limit.
    #[error("the file is {bytes} bytes; at most {limit} are read")]
    TooLarge {
        /// Its size (at least `limit + 1` where it grew while being read).
        bytes: u64,
        /// The limit.
        limit: u64,
    },
}

/// The contents of the regular file at `path` (symlinks followed), at most `limit` bytes.
///
/// The file is opened without blocking (a FIFO swapped in after a check cannot hang the open),
/// checked to be a regular file on the opened handle, and read through a `take(limit + 1)`, so
/// a file that grows while it is read is refused too.
pub fn read_bounded(path: &Path, limit: u64) -> Result<Vec<u8>, ReadError> {
    let mut options = std::fs::OpenOptions::new();
    options.read(true);
    #[cfg(unix)]
    {
        use std::os::unix::fs::OpenOptionsExt;
        options.custom_flags(libc::O_NONBLOCK);
    }
    // A folder opens on Unix; its metadata below refuses it.
    let file: File = options.open(path)?;
    let meta = file.metadata()?;
    if !meta.is_file() {
        return Err(ReadError::NotAFile(kind(&meta.file_type())));
    }
    if meta.len() > limit {
        return Err(ReadError::TooLarge {
            bytes: meta.len(),
            limit,
        });
    }
    let mut data = Vec::with_capacity(meta.len() as usize);
    file.take(limit.saturating_add(1)).read_to_end(&mut data)?;
    if data.len() as u64 > limit {
        return Err(ReadError::TooLarge {
            bytes: data.len() as u64,
            limit,
        });
    }
    Ok(data)
}

/// What a non-regular file is, for messages.
fn kind(file_type: &std::fs::FileType) -> &'static str {
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        if file_type.is_fifo() {
            return "a FIFO (named pipe)";
        }
        if file_type.is_char_device() || file_type.is_block_device() {
            return "a device";
        }
        if file_type.is_socket() {
            return "a socket";
        }
    }
    if file_type.is_dir() {
        "a folder"
    } else {
        "not a regular file"
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn temp(name: &str) -> std::path::PathBuf {
        let dir = std::env::temp_dir().join(format!("sinew-read-{}-{name}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        dir
    }

    #[test]
    fn a_regular_file_is_read_up_to_its_limit() {
        let dir = temp("regular");
        let path = dir.join("a.txt");
        std::fs::write(&path, b"hello").unwrap();
        assert_eq!(read_bounded(&path, 5).unwrap(), b"hello");
        let e = read_bounded(&path, 4).unwrap_err();
        assert!(
            matches!(e, ReadError::TooLarge { bytes: 5, limit: 4 }),
            "{e}"
        );
        assert!(matches!(
            read_bounded(&dir, 10),
            Err(ReadError::NotAFile("a folder"))
        ));
    }

    #[cfg(unix)]
    #[test]
    fn devices_and_fifos_are_refused_without_reading_or_waiting() {
        // /dev/zero claims no size and never ends; a read without the check would fill memory.
        let e = read_bounded(Path::new("/dev/zero"), 1 << 20).unwrap_err();
        assert!(matches!(e, ReadError::NotAFile("a device")), "{e}");
        // A FIFO with no writer would block an ordinary open forever.
        let fifo = temp("fifo").join("pipe");
        let _ = std::fs::remove_file(&fifo);
        let made = std::process::Command::new("mkfifo")
            .arg(&fifo)
            .status()
            .unwrap();
        assert!(made.success(), "mkfifo failed");
        let e = read_bounded(&fifo, 1 << 20).unwrap_err();
        assert!(
            matches!(e, ReadError::NotAFile("a FIFO (named pipe)")),
            "{e}"
        );
    }
}
