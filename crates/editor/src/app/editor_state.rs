//! The editor's own state: what is selected, hidden and looked at, which panels are open. It is
//! never written to the scene file; the panel toggles and recent files persist through eframe's
//! storage between runs.

use super::brush_path::{BrushPath, all_paths, brush, visible_scene};
use super::orbit::OrbitCamera;
use super::overlays::Overlays;
use serde::{Deserialize, Serialize};
use sinew_core::brush::BrushId;
use sinew_core::id::DeformerId;
use sinew_core::scene::Scene;
use sinew_core::validate::ValidationError;
use std::collections::{BTreeMap, BTreeSet};
use std::path::PathBuf;

/// Most recent files remembered.
pub const MAX_RECENT: usize = 8;

/// Which panels are shown.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Panels {
    /// The brush list on the left.
    pub outliner: bool,
    /// The selected brush's fields on the right.
    pub properties: bool,
    /// The undo steps (View → History; missing in storage written before it existed).
    #[serde(default)]
    pub history: bool,
    /// The deformer stack (View → Deformers; missing in storage written before it existed).
    #[serde(default)]
    pub deformers: bool,
    /// The animation timeline above the status bar (View → Timeline; missing in storage
    /// written before it existed).
    #[serde(default)]
    pub timeline: bool,
}

impl Default for Panels {
    fn default() -> Self {
        Self {
            outliner: true,
            properties: true,
            history: false,
            deformers: false,
            timeline: false,
        }
    }
}

/// What the editor remembers between runs.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Persisted {
    /// Which panels are shown.
    pub panels: Panels,
    /// Recently opened or saved files, newest first.
    pub recent: Vec<PathBuf>,
    /// Which viewport overlays are on (missing in storage written before they existed).
    #[serde(default)]
    pub overlays: Overlays,
    /// How often the project is autosaved for recovery.
    #[serde(default)]
    pub autosave: super::recovery::AutosaveInterval,
}

/// Selection, visibility, view and the messages the panels show.
#[derive(Debug, Clone)]
pub struct EditorState {
    /// The active brush: the one the properties panel shows and edits act on.
    pub selection: Option<BrushPath>,
    /// Brushes selected besides the active one (Shift+click); never holds the active one.
    pub also_selected: BTreeSet<BrushPath>,
    /// The 3D cursor, where Add puts new brushes (Shift+right click places it).
    pub cursor: glam::Vec3,
    /// Brushes left out of the viewport (the file still holds them).
    pub hidden: BTreeSet<BrushPath>,
    /// The viewport camera.
    pub camera: OrbitCamera,
    /// What persists between runs.
    pub persisted: Persisted,
    /// The last value the properties panel refused, with the loader's message.
    pub field_error: Option<ValidationError>,
    /// A message for the status bar (a refused edit, a failed save).
    pub notice: Option<String>,
    /// The deformer the deformer panel shows and edits.
    pub deformer: Option<DeformerId>,
    /// The last value the deformer panel refused, with the loader's message.
    pub deformer_error: Option<ValidationError>,
    /// Deformers left out of the viewport (the file still holds them, and renders apply them).
    pub hidden_deformers: BTreeSet<DeformerId>,
    /// Object, or a skin's edit or pose mode (Tab, Ctrl+Tab).
    pub rig_mode: super::rig::RigMode,
    /// The selected joints of the rigged skin.
    pub selected_joints: BTreeSet<sinew_core::id::JointId>,
    /// The animation timeline: the clip that poses the drawn scene, the current time, playback.
    pub timeline: super::timeline::Timeline,
}

impl EditorState {
    /// The state for a freshly opened `scene`: nothing selected, the scene's own camera.
    pub fn for_scene(scene: &Scene, persisted: Persisted) -> Self {
        Self {
            selection: None,
            also_selected: BTreeSet::new(),
            cursor: glam::Vec3::ZERO,
            hidden: BTreeSet::new(),
            camera: OrbitCamera::from_camera(&scene.camera),
            persisted,
            field_error: None,
            notice: None,
            deformer: None,
            deformer_error: None,
            hidden_deformers: BTreeSet::new(),
            rig_mode: super::rig::RigMode::Object,
            selected_joints: BTreeSet::new(),
            timeline: super::timeline::Timeline::default(),
        }
    }

    /// Selects `path` alone (or nothing), forgetting a refused value shown for the old
    /// selection.
    pub fn select(&mut self, path: Option<BrushPath>) {
        self.set_active(path);
        self.also_selected.clear();
    }

    /// Makes `path` the active brush, keeping the rest of the selection.
    fn set_active(&mut self, path: Option<BrushPath>) {
        if self.selection != path {
            self.field_error = None;
        }
        self.selection = path;
    }

    /// Shift+click: adds `path` to the selection as the active brush, or, when it is selected
    /// already, takes it out (the most recently listed other brush becomes active).
    pub fn toggle_selected(&mut self, path: BrushPath) {
        let was_active = self.selection.as_ref() == Some(&path);
        if was_active || self.also_selected.remove(&path) {
            if was_active {
                let next = self.also_selected.pop_last();
                self.set_active(next);
            }
            return;
        }
        if let Some(old) = self.selection.take() {
            self.also_selected.insert(old);
        }
        self.set_active(Some(path));
    }

    /// Every selected brush, the active one first.
    pub fn selected(&self) -> impl Iterator<Item = &BrushPath> {
        self.selection.iter().chain(&self.also_selected)
    }

    /// Moves the selection and hidden marks from `before` to `after` (undo or redo changed the
    /// tree) by brush identity: each mark follows its brush to where `after` has it, and marks
    /// of brushes `after` lacks are dropped. When the active brush is gone, the most recently
    /// listed other selected brush becomes active.
    pub fn follow_brushes(&mut self, before: &Scene, after: &Scene) {
        let now: BTreeMap<BrushId, BrushPath> = all_paths(after)
            .into_iter()
            .filter_map(|p| Some((brush(after, &p)?.id, p)))
            .collect();
        let follow = |p: &BrushPath| brush(before, p).and_then(|b| now.get(&b.id)).cloned();
        self.hidden = self.hidden.iter().filter_map(follow).collect();
        self.also_selected = self.also_selected.iter().filter_map(follow).collect();
        let active = self.selection.as_ref().and_then(follow);
        let active = active.or_else(|| self.also_selected.pop_last());
        self.set_active(active);
    }

    /// The scene the viewport draws: hidden brushes and hidden deformers left out, the
    /// timeline's skin posed by its clip at the current time, the rigged skin at rest in edit
    /// mode; `None` when every brush is hidden.
    pub fn drawn_scene(&self, scene: &Scene) -> Option<Scene> {
        let mut drawn = visible_scene(scene, &self.hidden)?;
        drawn
            .deformers
            .retain(|d| !self.hidden_deformers.contains(&d.id()));
        self.timeline.pose(scene, self.deformer, &mut drawn);
        super::rig::show_rest(&mut drawn, self.rig_mode);
        Some(drawn)
    }

    /// Puts `path` first in the recent files.
    pub fn remember(&mut self, path: PathBuf) {
        let recent = &mut self.persisted.recent;
        recent.retain(|p| *p != path);
        recent.insert(0, path);
        recent.truncate(MAX_RECENT);
    }

    /// Shifts the selection and hidden marks after the brush at `removed` was taken out of
    /// its list: brushes after it move up by one, the brush and its children are forgotten.
    pub fn after_remove(&mut self, removed: &BrushPath) {
        let shift = |p: &BrushPath| reindex(p, removed, false);
        self.hidden = self.hidden.iter().filter_map(shift).collect();
        self.also_selected = self.also_selected.iter().filter_map(shift).collect();
        let selection = self.selection.as_ref().and_then(shift);
        self.set_active(selection);
    }

    /// Shifts the selection and hidden marks after a brush was inserted at `inserted`.
    pub fn after_insert(&mut self, inserted: &BrushPath) {
        let shift = |p: &BrushPath| reindex(p, inserted, true);
        self.hidden = self.hidden.iter().filter_map(shift).collect();
        self.also_selected = self.also_selected.iter().filter_map(shift).collect();
        self.selection = self.selection.as_ref().and_then(shift);
    }
}

/// `path` after a brush was inserted at or removed from `at`; `None` when `path` was removed.
fn reindex(path: &BrushPath, at: &BrushPath, inserted: bool) -> Option<BrushPath> {
    let depth = at.indices().len() - 1;
    let (p, a) = (path.indices(), at.indices());
    // Only paths through the same list, at or after the changed index, move.
    if p.len() <= depth || p[..depth] != a[..depth] || p[depth] < a[depth] {
        return Some(path.clone());
    }
    let mut moved = p.to_vec();
    if inserted {
        moved[depth] += 1;
    } else if p[depth] == a[depth] {
        return None;
    } else {
        moved[depth] -= 1;
    }
    let mut out = BrushPath::top(moved[0]);
    for &i in &moved[1..] {
        out = out.child(i);
    }
    Some(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn removing_a_brush_moves_later_marks_up_and_forgets_its_own() {
        let mut state = EditorState::for_scene(&Scene::default_scene(), Persisted::default());
        state.hidden = [
            BrushPath::top(1),
            BrushPath::top(3),
            BrushPath::top(3).child(0),
            BrushPath::top(5),
        ]
        .into();
        state.select(Some(BrushPath::top(5)));
        state.after_remove(&BrushPath::top(3));
        assert_eq!(state.hidden, [BrushPath::top(1), BrushPath::top(4)].into());
        assert_eq!(state.selection, Some(BrushPath::top(4)));
        state.after_insert(&BrushPath::top(2));
        assert_eq!(state.hidden, [BrushPath::top(1), BrushPath::top(5)].into());
        assert_eq!(state.selection, Some(BrushPath::top(5)));
    }

    #[test]
    fn marks_follow_their_brushes_through_a_change_of_the_tree() {
        let before = Scene::default_scene();
        let mut after = before.clone();
        after.brushes.remove(1);
        let mut state = EditorState::for_scene(&before, Persisted::default());
        state.hidden = [BrushPath::top(1), BrushPath::top(3)].into();
        state.select(Some(BrushPath::top(1)));
        state.toggle_selected(BrushPath::top(5));
        // The active brush (5) follows to 4; brush 1 is gone, so its marks go.
        state.follow_brushes(&before, &after);
        assert_eq!(state.hidden, [BrushPath::top(2)].into());
        assert_eq!(state.selection, Some(BrushPath::top(4)));
        assert!(state.also_selected.is_empty());
        // Back again: each mark returns to its brush.
        state.follow_brushes(&after, &before);
        assert_eq!(state.hidden, [BrushPath::top(3)].into());
        assert_eq!(state.selection, Some(BrushPath::top(5)));
    }

    #[test]
    fn shift_click_adds_to_and_takes_from_the_selection() {
        let mut state = EditorState::for_scene(&Scene::default_scene(), Persisted::default());
        state.select(Some(BrushPath::top(1)));
        state.toggle_selected(BrushPath::top(4));
        assert_eq!(
            state.selection,
            Some(BrushPath::top(4)),
            "the added one is active"
        );
        assert_eq!(state.also_selected, [BrushPath::top(1)].into());
        state.toggle_selected(BrushPath::top(4));
        assert_eq!(
            state.selection,
            Some(BrushPath::top(1)),
            "the other one takes over"
        );
        assert!(state.also_selected.is_empty());
        state.toggle_selected(BrushPath::top(2));
        state.after_remove(&BrushPath::top(0));
        assert_eq!(state.selection, Some(BrushPath::top(1)));
        assert_eq!(state.also_selected, [BrushPath::top(0)].into());
        state.select(None);
        assert_eq!(state.selected().count(), 0);
    }

    #[test]
    fn recent_files_are_unique_newest_first_and_bounded() {
        let mut state = EditorState::for_scene(&Scene::default_scene(), Persisted::default());
        for i in 0..MAX_RECENT + 3 {
            state.remember(PathBuf::from(format!("{i}.ron")));
        }
        state.remember(PathBuf::from("5.ron"));
        let recent = &state.persisted.recent;
        assert_eq!(recent.len(), MAX_RECENT);
        assert_eq!(recent[0], PathBuf::from("5.ron"));
        assert_eq!(
            recent
                .iter()
                .filter(|p| p.as_path() == std::path::Path::new("5.ron"))
                .count(),
            1
        );
    }
}
