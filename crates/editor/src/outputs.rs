//! Where the command-line tools write: every output is checked against the inputs and the other
//! outputs before any work starts (so `export-mesh s.ron --out s.ron` cannot replace the scene
//! and `--out a.png --depth a.png` cannot keep only one), images are encoded in memory before a
//! file is made (an unsupported name leaves no empty file behind), missing folders are made, and
//! every file is written atomically.

use anyhow::{Context, Result, bail};
use std::path::{Path, PathBuf};

/// Where `path` really is: the file itself when it exists (symlinks resolved), else its
/// resolved folder and name.
fn identity(path: &Path) -> PathBuf {
    if let Ok(real) = path.canonicalize() {
        return real;
    }
    let folder = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let folder = folder.canonicalize().unwrap_or(folder);
    match path.file_name() {
        Some(name) => folder.join(name),
        None => folder,
    }
}

/// Refuses an output that is one of the inputs or another output; each is named by the flag
/// that gave it (`--out`, `--depth`, the scene argument).
pub(crate) fn check_distinct(inputs: &[(&str, &Path)], outputs: &[(&str, &Path)]) -> Result<()> {
    let known: Vec<(&str, &Path, PathBuf)> = inputs
        .iter()
        .map(|&(flag, path)| (flag, path, identity(path)))
        .collect();
    let mut seen = known.clone();
    for &(flag, path) in outputs {
        let id = identity(path);
        if let Some((other, other_path, _)) = seen.iter().find(|(_, _, o)| *o == id) {
            let is_input = known.iter().any(|(_, _, k)| *k == id);
            bail!(
                "{flag} {} is the same file as {} {}{}: choose another name",
                path.display(),
                other,
                other_path.display(),
                if is_input {
                    ", an input it would overwrite"
                } else {
                    ""
                }
            );
        }
        seen.push((flag, path, id));
    }
    Ok(())
}

/// Checks, before any work, that a PNG can be written at `path`: not a folder, a `.png` name.
pub(crate) fn check_png_path(path: &Path) -> Result<()> {
    check_not_folder(path)?;
    let is_png = path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("png"));
    if !is_png {
        bail!(
            "{}: sinew writes PNG images; give a name ending in .png",
            path.display()
        );
    }
    Ok(())
}

fn check_not_folder(path: &Path) -> Result<()> {
    if path.is_dir() {
        bail!(
            "{} is a folder; give a file name (e.g. {})",
            path.display(),
            path.join("render.png").display()
        );
    }
    Ok(())
}

/// Writes an 8-bit RGB image as PNG: the name must end in `.png`.
pub(crate) fn write_png(path: &Path, width: u32, height: u32, rgb: &[u8]) -> Result<()> {
    check_png_path(path)?;
    let mut bytes = Vec::new();
    image::ImageEncoder::write_image(
        image::codecs::png::PngEncoder::new(&mut bytes),
        rgb,
        width,
        height,
        image::ExtendedColorType::Rgb8,
    )
    .with_context(|| format!("could not encode the image {}", path.display()))?;
    write_file(path, &bytes)
}

/// Writes `bytes` to `path` atomically, making missing folders first; a folder at `path` is
/// refused by name. A device or pipe (`/dev/stdout`, `/dev/null`) is written in place: renaming
/// over it would replace the device itself.
pub(crate) fn write_file(path: &Path, bytes: &[u8]) -> Result<()> {
    check_not_folder(path)?;
    if let Ok(meta) = std::fs::metadata(path)
        && !meta.is_file()
    {
        use std::io::Write;
        return std::fs::OpenOptions::new()
            .write(true)
            .open(path)
            .and_then(|mut f| f.write_all(bytes))
            .with_context(|| format!("could not write {}", path.display()));
    }
    if let Some(folder) = path.parent().filter(|p| !p.as_os_str().is_empty()) {
        std::fs::create_dir_all(folder)
            .with_context(|| format!("could not make the folder {}", folder.display()))?;
    }
    sinew_core::scene::write_atomic(path, bytes)
        .with_context(|| format!("could not write {}", path.display()))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn temp(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("sinew-outputs-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        dir
    }

    #[test]
    fn an_output_may_not_be_an_input_or_another_output() {
        let dir = temp("distinct");
        let scene = dir.join("s.ron");
        std::fs::write(&scene, "x").unwrap();
        let e = check_distinct(&[("the scene", &scene)], &[("--out", &dir.join("./s.ron"))])
            .unwrap_err()
            .to_string();
        assert!(e.contains("an input it would overwrite"), "{e}");
        let a = dir.join("a.png");
        let e = check_distinct(&[], &[("--out", &a), ("--depth", &a)])
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("--depth") && e.contains("same file as --out"),
            "{e}"
        );
        check_distinct(
            &[("the scene", &scene)],
            &[("--out", &a), ("--depth", &dir.join("d.pfm"))],
        )
        .unwrap();
    }

    #[test]
    fn images_make_their_folder_and_no_empty_file_on_a_bad_name() {
        let dir = temp("png");
        let e = write_png(&dir.join("x.jpg"), 1, 1, &[0, 0, 0])
            .unwrap_err()
            .to_string();
        assert!(e.contains("give a name ending in .png"), "{e}");
        assert!(!dir.join("x.jpg").exists(), "a refused image left a file");
        let nested = dir.join("new/folder/x.png");
        write_png(&nested, 1, 1, &[255, 0, 0]).unwrap();
        assert_eq!(
            image::open(&nested).unwrap().to_rgb8().get_pixel(0, 0).0,
            [255, 0, 0]
        );
        let e = write_file(&dir, b"x").unwrap_err().to_string();
        assert!(e.contains("is a folder"), "{e}");
        // A device is written, not replaced.
        write_file(Path::new("/dev/null"), b"x").unwrap();
        assert!(!std::fs::metadata("/dev/null").unwrap().is_file());
    }
}
