//! The editor's file chores each frame: autosave, the recovery offer at start-up, and files
//! dropped on the window.

use super::SinewApp;
use super::actions::Action;
use super::project::Project;
use super::recovery::{self, AutosaveInterval, Autosaver, Recovered};
use eframe::egui;
use std::path::{Path, PathBuf};

/// Autosave and recovery state (none when recovery is off, as in tests that do not ask for it).
#[derive(Default)]
pub struct FileTasks {
    autosave: Option<Autosaver>,
    /// A recovery file found at start-up, waiting for Recover or Discard.
    offer: Option<Recovered>,
    /// An interval that overrides the persisted one (`$SINEW_AUTOSAVE_SECS`).
    interval_override: Option<AutosaveInterval>,
}

impl SinewApp {
    /// Turns autosave on into `dir` and, when `dir` holds a recovery file, offers to recover it
    /// (a dialog: Recover / Discard). Autosave waits until the offer is answered.
    pub fn with_recovery_dir(mut self, dir: PathBuf) -> Self {
        let files = &mut self.runtime.files;
        files.interval_override = recovery::interval_from_env();
        match recovery::find(&dir) {
            Some(Ok(found)) => files.offer = Some(found),
            Some(Err(e)) => {
                self.state.notice = Some(format!("could not read the recovery file: {e}"))
            }
            None => {}
        }
        let interval = self.autosave_interval();
        self.runtime.files.autosave = Some(Autosaver::new(dir, interval));
        self
    }

    /// The recovery file waiting to be recovered or discarded, if any.
    pub fn recovery_offer(&self) -> Option<&Recovered> {
        self.runtime.files.offer.as_ref()
    }

    /// The interval in force: `$SINEW_AUTOSAVE_SECS` when set, else the persisted setting.
    fn autosave_interval(&self) -> AutosaveInterval {
        self.runtime
            .files
            .interval_override
            .unwrap_or(self.state.persisted.autosave)
    }

    /// This frame's file chores; returns the actions dropped files ask for.
    pub(super) fn file_tasks_ui(&mut self, ctx: &egui::Context) -> Vec<Action> {
        if let Some(offer) = &self.runtime.files.offer {
            if let Some(recover) = recovery::offer_ui(ctx, offer) {
                let offer = self.runtime.files.offer.take().expect("shown");
                if recover {
                    let project = Project::recovered(offer.scene, offer.original);
                    self.replace_project(project);
                } else if let Some(saver) = &mut self.runtime.files.autosave {
                    saver.discard();
                }
            }
        } else {
            let interval = self.autosave_interval();
            let next = self
                .runtime
                .files
                .autosave
                .as_mut()
                .and_then(|saver| saver.tick(&self.project, interval));
            if let Some(next) = next {
                ctx.request_repaint_after(next);
            }
        }
        let dropped: Option<PathBuf> = ctx.input(|i| {
            let mut paths = i.raw.dropped_files.iter().map(|f| f.path().to_owned());
            paths.find(|p| !p.as_os_str().is_empty())
        });
        let mut actions = Vec::new();
        if let Some(path) = dropped {
            match dropped_action(&path) {
                Ok(action) => actions.push(action),
                Err(message) => self.state.notice = Some(message),
            }
        }
        actions
    }

    /// The clean quit: the recovery file goes, unless its offer was never answered.
    pub(super) fn files_on_exit(&mut self) {
        let files = &mut self.runtime.files;
        if files.offer.is_none()
            && let Some(saver) = &mut files.autosave
        {
            saver.finish();
        }
    }
}

/// What dropping `path` on the window does: open a `.ron` scene (asking first when there are
/// unsaved changes, as Open does), or a message saying why not.
fn dropped_action(path: &Path) -> Result<Action, String> {
    let is_ron = path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("ron"));
    if is_ron {
        Ok(Action::OpenPath(path.to_owned()))
    } else {
        Err(format!(
            "{} is not a scene: drop a .ron scene file to open it",
            path.file_name().map_or_else(
                || path.display().to_string(),
                |n| n.to_string_lossy().into_owned()
            )
        ))
    }
}
