//! The project: the scene being edited, the file it came from and whether it has unsaved changes.
//! This is what is saved; nothing of the editor's own state is in it.
//!
//! The project keeps the text it was loaded from (or last saved as) and saves over it with
//! [`Scene::save_preserving`]: a hand-written file opened and saved unchanged comes back byte for
//! byte, and a small change makes a small diff with the comments kept.

use sinew_core::scene::{DEFAULT_SCENE_RON, Scene, SceneError};
use std::path::{Path, PathBuf};

/// The scene being edited and its file.
#[derive(Debug, Clone)]
pub struct Project {
    /// The scene as edited now.
    pub scene: Scene,
    /// The file it is saved to; `None` for a new or embedded scene.
    pub path: Option<PathBuf>,
    /// The scene as last loaded or saved, to tell unsaved changes; `None` when no file holds
    /// it (a recovered project), so it stays unsaved until saved.
    saved: Option<Scene>,
    /// The text the scene was loaded from or last saved as, which the next save edits.
    source: Option<String>,
}

impl Project {
    /// A project of `scene`, not saved anywhere yet (and not dirty). The embedded default
    /// scene keeps its file's text, so saving it keeps that layout and its comments.
    pub fn new(scene: Scene) -> Self {
        let source = (scene == Scene::default_scene()).then(|| DEFAULT_SCENE_RON.to_owned());
        Self {
            saved: Some(scene.clone()),
            scene,
            path: None,
            source,
        }
    }

    /// Loads and validates the scene file at `path`.
    pub fn open(path: &Path) -> Result<Self, SceneError> {
        let (scene, source) = Scene::load_with_source(path)?;
        Ok(Self {
            saved: Some(scene.clone()),
            scene,
            path: Some(path.to_owned()),
            source: Some(source),
        })
    }

    /// A recovered `scene`, unsaved, named after (and saving to) the file it was edited from;
    /// that file's text, when it still loads, is what saving edits.
    pub fn recovered(scene: Scene, original: Option<PathBuf>) -> Self {
        let source = original
            .as_deref()
            .and_then(|p| Scene::load_with_source(p).ok())
            .map(|(_, text)| text);
        Self {
            scene,
            path: original,
            saved: None,
            source,
        }
    }

    /// Saves atomically to `path` over the project's text ([`Scene::save_preserving`]) and
    /// makes it the project's file.
    pub fn save_as(&mut self, path: &Path) -> Result<(), SceneError> {
        let text = self.scene.save_preserving(path, self.source.as_deref())?;
        self.path = Some(path.to_owned());
        self.saved = Some(self.scene.clone());
        self.source = Some(text);
        Ok(())
    }

    /// The text the next save edits: what the scene was loaded from or last saved as.
    pub fn source(&self) -> Option<&str> {
        self.source.as_deref()
    }

    /// Whether the scene differs from what was last loaded or saved.
    pub fn is_dirty(&self) -> bool {
        self.saved.as_ref() != Some(&self.scene)
    }

    /// The file's name, or "untitled" for a project never saved.
    pub fn file_name(&self) -> String {
        self.path.as_deref().and_then(Path::file_name).map_or_else(
            || "untitled".to_owned(),
            |n| n.to_string_lossy().into_owned(),
        )
    }

    /// The window title: the file, an unsaved-changes mark, and the program.
    pub fn title(&self) -> String {
        let mark = if self.is_dirty() { " •" } else { "" };
        format!("{}{mark} — sinew", self.file_name())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn saving_clears_the_mark_and_reopening_gives_the_same_scene() {
        let dir = std::env::temp_dir().join(format!("sinew-project-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("shape.ron");
        let mut project = Project::new(Scene::default_scene());
        assert_eq!(project.title(), "untitled — sinew");
        project.scene.brushes[0].blend = 0.25;
        assert!(project.is_dirty());
        assert_eq!(project.title(), "untitled • — sinew");
        project.save_as(&path).unwrap();
        assert!(!project.is_dirty());
        assert_eq!(project.title(), "shape.ron — sinew");
        let again = Project::open(&path).unwrap();
        assert_eq!(again.scene, project.scene);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_hand_written_file_saved_unchanged_comes_back_byte_identical() {
        let dir = std::env::temp_dir().join(format!("sinew-project-same-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("creature.ron");
        std::fs::write(&path, DEFAULT_SCENE_RON).unwrap();
        let mut project = Project::open(&path).unwrap();
        project.save_as(&path).unwrap();
        assert_eq!(std::fs::read_to_string(&path).unwrap(), DEFAULT_SCENE_RON);
        // A recovered project is unsaved until saved, and saves over its file's text.
        let mut recovered = Project::recovered(project.scene.clone(), Some(path.clone()));
        assert!(recovered.is_dirty());
        assert_eq!(recovered.title(), "creature.ron • — sinew");
        recovered.save_as(&path).unwrap();
        assert!(!recovered.is_dirty());
        assert_eq!(std::fs::read_to_string(&path).unwrap(), DEFAULT_SCENE_RON);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
