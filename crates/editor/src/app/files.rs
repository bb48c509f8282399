//! Open and Save As dialogs (rfd) on their own thread, so the UI keeps drawing while one is open.

use super::actions::Action;
use std::path::PathBuf;
use std::sync::mpsc::{Receiver, TryRecvError, channel};

/// What a dialog is for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Purpose {
    /// Pick a scene to open.
    Open,
    /// Pick where to save.
    SaveAs,
}

/// The dialog open now, if any.
#[derive(Debug, Default)]
pub struct FileDialogs {
    pending: Option<(Purpose, Receiver<Option<PathBuf>>)>,
}

impl FileDialogs {
    /// Shows a dialog for `purpose` unless one is already open; `start_in` is the folder it
    /// starts in. `repaint` wakes the UI when the person picks a file.
    pub fn show(
        &mut self,
        purpose: Purpose,
        start_in: Option<PathBuf>,
        repaint: impl Fn() + Send + 'static,
    ) {
        if self.pending.is_some() {
            return;
        }
        let kind = match purpose {
            Purpose::Open => DialogKind::OpenScene,
            Purpose::SaveAs => DialogKind::SaveScene,
        };
        if let Some(rx) = spawn_dialog(kind, start_in, repaint) {
            self.pending = Some((purpose, rx));
        }
    }

    /// The action the closed dialog asks for: opening or saving the picked file.
    pub fn poll(&mut self) -> Option<Action> {
        let (purpose, rx) = self.pending.as_ref()?;
        let picked = match rx.try_recv() {
            Ok(picked) => picked,
            Err(TryRecvError::Empty) => return None,
            Err(TryRecvError::Disconnected) => None,
        };
        let purpose = *purpose;
        self.pending = None;
        let path = picked?;
        Some(match purpose {
            Purpose::Open => Action::OpenPath(path),
            Purpose::SaveAs => Action::SaveAsPath(with_ron_extension(path)),
        })
    }
}

/// Which file dialog: its filter, its default file name, and whether it picks or saves.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DialogKind {
    /// Pick a scene (`.ron`) to open.
    OpenScene,
    /// Choose where to save a scene (`.ron`).
    SaveScene,
    /// Choose where to write a PNG image.
    SavePng,
    /// Choose where to write a binary glTF mesh (`.glb`).
    SaveGlb,
    /// Pick the folder a frame sequence goes to.
    PickFolder,
    /// Pick a glTF file (`.gltf` or `.glb`) to import a skeleton from.
    OpenGltf,
}

/// Shows the rfd dialog `kind` on a thread of its own, starting in `start_in`; the receiver gets
/// the picked path (`None`: cancelled), and `repaint` wakes the UI then. `None` when no thread
/// could be started.
pub fn spawn_dialog(
    kind: DialogKind,
    start_in: Option<PathBuf>,
    repaint: impl Fn() + Send + 'static,
) -> Option<Receiver<Option<PathBuf>>> {
    let (tx, rx) = channel();
    std::thread::Builder::new()
        .name("sinew file dialog".into())
        .spawn(move || {
            let mut dialog = match kind {
                DialogKind::OpenScene | DialogKind::SaveScene => {
                    rfd::FileDialog::new().add_filter("sinew scene", &["ron"])
                }
                DialogKind::SavePng => rfd::FileDialog::new().add_filter("PNG image", &["png"]),
                DialogKind::SaveGlb => rfd::FileDialog::new().add_filter("binary glTF", &["glb"]),
                DialogKind::PickFolder => rfd::FileDialog::new(),
                DialogKind::OpenGltf => rfd::FileDialog::new().add_filter("glTF", &["gltf", "glb"]),
            };
            if let Some(dir) = start_in {
                dialog = dialog.set_directory(dir);
            }
            let picked = match kind {
                DialogKind::OpenScene | DialogKind::OpenGltf => dialog.pick_file(),
                DialogKind::SaveScene => dialog.set_file_name("scene.ron").save_file(),
                DialogKind::SavePng => dialog.set_file_name("render.png").save_file(),
                DialogKind::SaveGlb => dialog.set_file_name("mesh.glb").save_file(),
                DialogKind::PickFolder => dialog.pick_folder(),
            };
            let _ = tx.send(picked);
            repaint();
        })
        .ok()?;
    Some(rx)
}

/// `path` with `.ron` added when it has no extension.
fn with_ron_extension(path: PathBuf) -> PathBuf {
    with_extension(path, "ron")
}

/// `path` with `.extension` added when it has none.
pub fn with_extension(path: PathBuf, extension: &str) -> PathBuf {
    if path.extension().is_some() {
        path
    } else {
        path.with_extension(extension)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_saved_name_without_extension_gets_ron() {
        assert_eq!(with_ron_extension("a/b".into()), PathBuf::from("a/b.ron"));
        assert_eq!(
            with_ron_extension("a/b.txt".into()),
            PathBuf::from("a/b.txt")
        );
    }
}
