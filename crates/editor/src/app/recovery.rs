//! Autosave and crash recovery.
//!
//! Every [`AutosaveInterval`] (60 s unless changed in File → Autosave; persisted with the other
//! editor settings), when the scene changed since the last autosave, the project is written to
//! `recovery.ron` in the recovery folder, atomically and on a thread of its own. A clean quit
//! removes the file; the next start that finds one offers to recover it.
//!
//! The folder is `$SINEW_RECOVERY_DIR` when set, else eframe's data folder for sinew
//! (`$XDG_DATA_HOME/sinew/recovery`, by default `~/.local/share/sinew/recovery` on Linux). The file
//! is a scene file that loads like any other; its first line, a comment, names the file the
//! project was edited from. One file is kept per user: two editors running at once share it.

use super::project::Project;
use serde::{Deserialize, Serialize};
use sinew_core::scene::{Scene, write_atomic};
use std::path::{Path, PathBuf};
use std::sync::mpsc::{Sender, channel};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// The environment variable that names the recovery folder (tests point it at a temporary one).
pub const DIR_ENV: &str = "SINEW_RECOVERY_DIR";
/// The environment variable that overrides the autosave interval in seconds (for tests).
pub const INTERVAL_ENV: &str = "SINEW_AUTOSAVE_SECS";
/// The recovery file's name in its folder.
pub const FILE_NAME: &str = "recovery.ron";
/// The first line's start in a recovery file; the original file's path follows.
const HEADER: &str = "// sinew recovery of ";
/// What the header says of a project that has no file.
const UNTITLED: &str = "an untitled project";

/// How often the project is autosaved; 0 turns autosave off.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct AutosaveInterval {
    /// Seconds between autosaves.
    pub secs: u32,
}

impl Default for AutosaveInterval {
    fn default() -> Self {
        Self { secs: 60 }
    }
}

/// The recovery folder: `$SINEW_RECOVERY_DIR`, else `recovery` in eframe's data folder for sinew.
pub fn default_dir() -> Option<PathBuf> {
    match std::env::var_os(DIR_ENV) {
        Some(dir) => Some(PathBuf::from(dir)),
        None => eframe::storage_dir("sinew").map(|d| d.join("recovery")),
    }
}

/// The interval `$SINEW_AUTOSAVE_SECS` asks for, if set to a number.
pub fn interval_from_env() -> Option<AutosaveInterval> {
    let secs = std::env::var(INTERVAL_ENV).ok()?.trim().parse().ok()?;
    Some(AutosaveInterval { secs })
}

/// A recovery file found at start-up.
#[derive(Debug, Clone)]
pub struct Recovered {
    /// The scene it holds.
    pub scene: Scene,
    /// The file the project was edited from, if it had one.
    pub original: Option<PathBuf>,
}

impl Recovered {
    /// The name the project had: its file's, or "untitled".
    pub fn name(&self) -> String {
        self.original
            .as_deref()
            .and_then(Path::file_name)
            .map_or_else(|| "untitled".into(), |n| n.to_string_lossy().into_owned())
    }
}

/// Reads the recovery file in `dir`: `None` when there is none, an error message when it is
/// there but does not load.
pub fn find(dir: &Path) -> Option<Result<Recovered, String>> {
    let file = dir.join(FILE_NAME);
    let text = std::fs::read_to_string(&file).ok()?;
    Some(parse(&text, &file.display().to_string()))
}

fn parse(text: &str, file: &str) -> Result<Recovered, String> {
    let first = text.lines().next().unwrap_or_default();
    let original = first
        .strip_prefix(HEADER)
        .filter(|rest| *rest != UNTITLED)
        .map(PathBuf::from);
    let scene = Scene::from_ron(text, file).map_err(|e| e.to_string())?;
    Ok(Recovered { scene, original })
}

/// The recovery file's text for `scene`, edited from `original` whose text is `source`.
fn recovery_text(scene: &Scene, source: Option<&str>, original: Option<&Path>) -> String {
    let body = match source {
        Some(source) => scene.to_ron_preserving(source),
        None => scene.to_ron().map(|t| t + "\n"),
    }
    .unwrap_or_default();
    let name = original.map_or_else(|| UNTITLED.to_owned(), |p| p.display().to_string());
    format!("{HEADER}{name}\n{body}")
}

enum Job {
    Write {
        scene: Box<Scene>,
        source: Option<String>,
        original: Option<PathBuf>,
    },
    Remove,
}

/// Writes the recovery file on its own thread when the scene changed and the interval passed.
pub struct Autosaver {
    jobs: Option<Sender<Job>>,
    worker: Option<JoinHandle<()>>,
    /// The scene last sent to be written.
    written: Option<Scene>,
    /// When the next autosave is due.
    due: Instant,
}

impl Autosaver {
    /// An autosaver writing into `dir`, first due one interval from now.
    pub fn new(dir: PathBuf, interval: AutosaveInterval) -> Self {
        let (tx, rx) = channel::<Job>();
        let target = dir.join(FILE_NAME);
        let folder = dir;
        let worker = std::thread::Builder::new()
            .name("sinew autosave".into())
            .spawn(move || {
                for job in rx {
                    match job {
                        Job::Write {
                            scene,
                            source,
                            original,
                        } => {
                            let text =
                                recovery_text(&scene, source.as_deref(), original.as_deref());
                            let written = std::fs::create_dir_all(&folder)
                                .and_then(|()| write_atomic(&target, text.as_bytes()));
                            if let Err(e) = written {
                                eprintln!("sinew: could not autosave to {}: {e}", target.display());
                            }
                        }
                        Job::Remove => {
                            let _ = std::fs::remove_file(&target);
                        }
                    }
                }
            })
            .ok();
        Self {
            jobs: worker.is_some().then_some(tx),
            worker,
            written: None,
            due: Instant::now() + Duration::from_secs(interval.secs.into()),
        }
    }

    /// Sends the project to be written when the interval has passed and the scene changed
    /// since the last autosave; returns how long until the next check is due (the UI asks for a
    /// repaint then), or `None` with autosave off. Never waits for the write.
    pub fn tick(&mut self, project: &Project, interval: AutosaveInterval) -> Option<Duration> {
        if interval.secs == 0 {
            return None;
        }
        let now = Instant::now();
        if now >= self.due {
            self.due = now + Duration::from_secs(interval.secs.into());
            if self.written.as_ref() != Some(&project.scene) {
                self.written = Some(project.scene.clone());
                if let Some(jobs) = &self.jobs {
                    let _ = jobs.send(Job::Write {
                        scene: Box::new(project.scene.clone()),
                        source: project.source().map(str::to_owned),
                        original: project.path.clone(),
                    });
                }
            }
        }
        Some(self.due.saturating_duration_since(now))
    }

    /// Removes the recovery file (nothing left to recover: the person discarded it).
    pub fn discard(&mut self) {
        self.written = None;
        if let Some(jobs) = &self.jobs {
            let _ = jobs.send(Job::Remove);
        }
    }

    /// Removes the recovery file after any write in flight and ends the thread: the clean quit.
    /// Called once the window has closed, so waiting for the thread holds up no frame.
    pub fn finish(&mut self) {
        if let Some(jobs) = self.jobs.take() {
            let _ = jobs.send(Job::Remove);
        }
        if let Some(worker) = self.worker.take() {
            let _ = worker.join();
        }
    }
}

/// The start-up dialog offering `offer`; `Some(true)` when the person picks Recover,
/// `Some(false)` for Discard.
pub fn offer_ui(ctx: &eframe::egui::Context, offer: &Recovered) -> Option<bool> {
    use eframe::egui;
    let mut picked = None;
    egui::Modal::new(egui::Id::unique("sinew recover")).show(ctx, |ui| {
        ui.heading("Recover unsaved work?");
        ui.label(format!(
            "sinew did not quit cleanly last time. An autosave of {} ({}) was found.",
            offer.name(),
            crate::counted::counted(offer.scene.brush_count(), "brush", "brushes")
        ));
        ui.label("Recover opens it as an unsaved project; Discard deletes the autosave.");
        ui.horizontal(|ui| {
            if ui.button("Recover").clicked() {
                picked = Some(true);
            }
            if ui.button("Discard").clicked() {
                picked = Some(false);
            }
        });
    });
    picked
}

/// The File menu's autosave setting: seconds between autosaves, 0 for off.
pub fn autosave_menu_ui(ui: &mut eframe::egui::Ui, interval: &mut AutosaveInterval) {
    use eframe::egui;
    ui.horizontal(|ui| {
        ui.label("Autosave every");
        ui.add(
            egui::DragValue::new(&mut interval.secs)
                .range(0..=3600)
                .suffix(" s"),
        )
        .on_hover_text("Seconds between autosaves to the recovery file; 0 turns autosave off");
    });
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_recovery_file_loads_as_a_scene_and_names_its_original() {
        let mut scene = Scene::default_scene();
        scene.brushes[0].blend = 0.3;
        let text = recovery_text(&scene, None, Some(Path::new("/a/b/shape.ron")));
        assert!(
            text.starts_with("// sinew recovery of /a/b/shape.ron\n"),
            "{text}"
        );
        let found = parse(&text, "recovery.ron").unwrap();
        assert_eq!(found.scene, scene);
        assert_eq!(found.name(), "shape.ron");
        let untitled = parse(&recovery_text(&scene, None, None), "r").unwrap();
        assert_eq!(untitled.name(), "untitled");
        assert_eq!(untitled.original, None);
    }

    #[test]
    fn the_autosaver_writes_when_due_and_a_clean_finish_removes_the_file() {
        let dir = std::env::temp_dir().join(format!("sinew-autosave-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let mut saver = Autosaver::new(dir.clone(), AutosaveInterval { secs: 0 });
        let project = Project::new(Scene::default_scene());
        assert_eq!(
            saver.tick(&project, AutosaveInterval { secs: 0 }),
            None,
            "off"
        );
        let on = AutosaveInterval { secs: 1 };
        saver.due = Instant::now();
        assert!(saver.tick(&project, on).is_some());
        let start = Instant::now();
        while find(&dir).is_none() {
            assert!(
                start.elapsed() < Duration::from_secs(20),
                "the write finished"
            );
            std::thread::sleep(Duration::from_millis(10));
        }
        let found = find(&dir).expect("a recovery file").unwrap();
        assert_eq!(found.scene, project.scene);
        saver.finish();
        assert!(find(&dir).is_none(), "a clean quit removes it");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
