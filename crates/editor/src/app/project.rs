//! The project: the scene being edited, the file it came from and whether it has unsaved changes.
//! This is what is saved; nothing of the editor's own state is in it.

use sinew_core::scene::{Scene, SceneError};
use std::path::{Path, PathBuf};

/// The scene being edited and its file.
#[derive(Debug, Clone)]
pub struct Project {
    /// The scene as edited now.
    pub scene: Scene,
    /// The file it is saved to; `None` for a new or embedded scene.
    pub path: Option<PathBuf>,
    /// The scene as last loaded or saved, to tell unsaved changes.
    saved: Scene,
}

impl Project {
    /// A project of `scene`, not saved anywhere yet (and not dirty).
    pub fn new(scene: Scene) -> Self {
        Self {
            saved: scene.clone(),
            scene,
            path: None,
        }
    }

    /// Loads and validates the scene file at `path`.
    pub fn open(path: &Path) -> Result<Self, SceneError> {
        let scene = Scene::load(path)?;
        Ok(Self {
            saved: scene.clone(),
            scene,
            path: Some(path.to_owned()),
        })
    }

    /// Saves atomically to `path` ([`Scene::save`]) and makes it the project's file.
    pub fn save_as(&mut self, path: &Path) -> Result<(), SceneError> {
        self.scene.save(path)?;
        self.path = Some(path.to_owned());
        self.saved = self.scene.clone();
        Ok(())
    }

    /// Whether the scene differs from what was last loaded or saved.
    pub fn is_dirty(&self) -> bool {
        self.scene != self.saved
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
}
