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
        let (tx, rx) = channel();
        let spawned = std::thread::Builder::new()
            .name("sinew file dialog".into())
            .spawn(move || {
                let mut dialog = rfd::FileDialog::new().add_filter("sinew scene", &["ron"]);
                if let Some(dir) = start_in {
                    dialog = dialog.set_directory(dir);
                }
                let picked = match purpose {
                    Purpose::Open => dialog.pick_file(),
                    Purpose::SaveAs => dialog.set_file_name("scene.ron").save_file(),
                };
                let _ = tx.send(picked);
                repaint();
            });
        if spawned.is_ok() {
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

/// `path` with `.ron` added when it has no extension.
fn with_ron_extension(path: PathBuf) -> PathBuf {
    if path.extension().is_some() {
        path
    } else {
        path.with_extension("ron")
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
