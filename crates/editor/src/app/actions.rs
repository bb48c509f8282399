//! Everything a menu, a shortcut or a panel can ask the editor to do, and how it is done.

use super::SinewApp;
use super::add_menu::kind_name;
use super::brush_path::{self, BrushPath};
use super::check;
use super::editor_state::EditorState;
use super::files::Purpose;
use super::orbit::AxisView;
use super::outliner;
use super::overlays::world_bounds;
use super::project::Project;
use super::transform::frame_inside;
use super::transform::math::{ParentFrame, transform_in};
use eframe::egui;
use sinew_core::bounds::Aabb;
use sinew_core::brush::{Brush, Shape, Transform};
use sinew_core::scene::Scene;
use std::collections::BTreeSet;
use std::path::PathBuf;

/// One request to the editor.
#[derive(Debug, Clone, PartialEq)]
pub enum Action {
    /// Start a new project from the default scene.
    New,
    /// Ask for a file to open.
    Open,
    /// Open this file.
    OpenPath(PathBuf),
    /// Save to the project's file (asks for one if it has none).
    Save,
    /// Ask where to save.
    SaveAs,
    /// Save to this file and make it the project's file.
    SaveAsPath(PathBuf),
    /// Show the Export dialog for a render, frames, or a mesh.
    Export(super::export_render::ExportKind),
    /// File → Import glTF skeleton…: pick a file, then fit it in its window.
    ImportSkeleton,
    /// Undo the last change.
    Undo,
    /// Redo the last undone change.
    Redo,
    /// Add a brush of this shape at the 3D cursor and select it.
    Add(Shape),
    /// Add a deformer of this kind at the end of the stack and select it.
    AddDeformer(super::deformer_panel::DeformerKind),
    /// Delete the selected brushes.
    Delete,
    /// Duplicate the selected brushes.
    Duplicate,
    /// Hide or show the brush in the viewport; a selected brush takes the whole selection with
    /// it (all hidden, or all shown when it was hidden).
    ToggleHidden(BrushPath),
    /// Show every hidden brush again.
    UnhideAll,
    /// Select a brush, or nothing.
    Select(Option<BrushPath>),
    /// Add the brush to the selection as the active one, or take it out (Shift+click).
    ToggleSelected(BrushPath),
    /// Move a brush in the tree (an outliner drag): reorder, or into or out of a group.
    MoveBrush(BrushPath, outliner::Drop),
    /// Frame the selected brushes (the whole scene when nothing is selected).
    FrameSelected,
    /// Frame the whole scene.
    FrameAll,
    /// Look along an axis; `true` looks from the opposite side.
    AxisView(AxisView, bool),
    /// Open the Add popup at this point.
    AddPopup(egui::Pos2),
    /// Close the window.
    Quit,
}

impl Action {
    /// Whether the action throws the project away, so unsaved changes need a confirmation.
    fn discards_project(&self) -> bool {
        matches!(self, Action::New | Action::OpenPath(_) | Action::Quit)
    }
}

impl SinewApp {
    /// Does `action`, asking first when it would throw away unsaved changes.
    pub fn apply(&mut self, ctx: &egui::Context, action: Action) {
        if action.discards_project() && self.project.is_dirty() {
            self.runtime.confirm = Some(action);
            return;
        }
        self.apply_confirmed(ctx, action);
    }

    /// Does `action` without asking.
    pub(super) fn apply_confirmed(&mut self, ctx: &egui::Context, action: Action) {
        let state = &mut self.state;
        let scene = &mut self.project.scene;
        match action {
            Action::New => self.replace_project(Project::new(Scene::default_scene())),
            Action::Open => {
                let dir = self.start_dir();
                let ctx = ctx.clone();
                self.runtime
                    .dialogs
                    .show(Purpose::Open, dir, move || ctx.request_repaint());
            }
            Action::OpenPath(path) => {
                if let Err(e) = self.open(&path) {
                    self.state.notice = Some(format!("could not open: {e}"));
                }
            }
            Action::Save => match self.project.path.clone() {
                Some(path) => self.save_or_notice(path),
                None => self.apply_confirmed(ctx, Action::SaveAs),
            },
            Action::SaveAs => {
                let dir = self.start_dir();
                let ctx = ctx.clone();
                self.runtime
                    .dialogs
                    .show(Purpose::SaveAs, dir, move || ctx.request_repaint());
            }
            Action::SaveAsPath(path) => self.save_or_notice(path),
            Action::Export(kind) => self.runtime.export.open(kind),
            Action::ImportSkeleton => {
                let start = self.start_dir();
                self.runtime.import.open(start, ctx);
            }
            Action::Undo => {
                let before = scene.clone();
                if self.history.undo(scene) {
                    state.follow_brushes(&before, scene);
                }
            }
            Action::Redo => {
                let before = scene.clone();
                if self.history.redo(scene) {
                    state.follow_brushes(&before, scene);
                }
            }
            Action::Add(shape) => add_brush(scene, state, shape),
            Action::AddDeformer(kind) => super::deformer_panel::add_deformer(scene, state, kind),
            Action::Delete => delete_selected(scene, state),
            Action::Duplicate => duplicate_selected(scene, state),
            Action::ToggleHidden(path) => {
                let hide = !state.hidden.contains(&path);
                let targets: Vec<BrushPath> = if state.selected().any(|p| *p == path) {
                    state.selected().cloned().collect()
                } else {
                    vec![path]
                };
                for target in targets {
                    if hide {
                        state.hidden.insert(target);
                    } else {
                        state.hidden.remove(&target);
                    }
                }
            }
            Action::UnhideAll => state.hidden.clear(),
            Action::Select(path) => state.select(path),
            Action::ToggleSelected(path) => state.toggle_selected(path),
            Action::MoveBrush(from, to) => outliner::move_brush(scene, state, &from, &to),
            Action::FrameSelected => {
                let bounds = match state.selection {
                    Some(_) => selection_bounds(scene, state),
                    None => scene.compile().ok().map(|p| p.bounds),
                };
                if let Some(bounds) = bounds {
                    state.camera.frame(&bounds);
                }
            }
            Action::FrameAll => {
                if let Ok(program) = scene.compile() {
                    state.camera.frame(&program.bounds);
                }
            }
            Action::AxisView(view, opposite) => state.camera.axis_view(view, opposite),
            Action::AddPopup(pos) => self.runtime.add_popup = Some(pos),
            Action::Quit => {
                self.runtime.allow_close = true;
                ctx.send_viewport_cmd(egui::ViewportCommand::Close);
            }
        }
    }

    /// The folder dialogs start in: the project file's.
    fn start_dir(&self) -> Option<PathBuf> {
        self.project
            .path
            .as_ref()
            .and_then(|p| p.parent())
            .map(PathBuf::from)
    }

    fn save_or_notice(&mut self, path: PathBuf) {
        match self.save_as(&path) {
            Ok(()) => self.state.notice = Some(format!("saved {}", path.display())),
            Err(e) => self.state.notice = Some(format!("could not save: {e}")),
        }
    }
}

/// The box holding every selected brush, each by its own world box (a brush inside a group
/// placed by the groups above it, as the bounds overlay draws it); unbounded brushes (planes)
/// are left out. Framing and new deformers fit it.
pub(super) fn selection_bounds(scene: &Scene, state: &EditorState) -> Option<Aabb> {
    state
        .selected()
        .filter_map(|p| world_bounds(scene, p))
        .reduce(|a, b| a.union(&b))
}

/// The group a new brush goes into: the active brush when it is a group, else the group
/// holding it; `None` (the top level) when nothing or a top-level brush that is no group is
/// selected.
fn add_target(scene: &Scene, state: &EditorState) -> Option<BrushPath> {
    let active = state.selection.as_ref()?;
    match brush_path::brush(scene, active)?.shape {
        Shape::Group { .. } => Some(active.clone()),
        _ => active.parent(),
    }
}

/// Adds a brush of `shape` at the 3D cursor, last in the group [`add_target`] names (its
/// transform there computed through the group's frame, so it sits at the cursor in the world,
/// unturned and at scale 1) or at the top level, through the loader's check; the new brush
/// becomes the selection. A refused brush leaves the project as it was and says why.
fn add_brush(scene: &mut Scene, state: &mut EditorState, shape: Shape) {
    let group = add_target(scene, state);
    let mut brush = new_brush(scene, shape, state.cursor);
    if let Some(g) = &group {
        let at_cursor = Transform {
            translation: state.cursor,
            ..Transform::default()
        };
        brush.transform = transform_in(frame_inside(scene, g), ParentFrame::of(&at_cursor));
    }
    let mut at = None;
    let added = check::commit(scene, |trial| {
        let list = match &group {
            None => Some(&mut trial.brushes),
            Some(g) => match brush_path::brush_mut(trial, g).map(|b| &mut b.shape) {
                Some(Shape::Group { brushes }) => Some(brushes),
                _ => None,
            },
        };
        if let Some(list) = list {
            list.push(brush);
            let index = list.len() - 1;
            at = Some(
                group
                    .as_ref()
                    .map_or(BrushPath::top(index), |g| g.child(index)),
            );
        }
    });
    match (added, at) {
        (Ok(()), Some(at)) => state.select(Some(at)),
        (Err(e), _) => state.notice = Some(format!("cannot add the brush: {e}")),
        (Ok(()), None) => {}
    }
}

/// Deletes every selected brush (a brush inside a selected group goes with the group) in one
/// edit, so one undo step; a refused delete (a list left empty) deletes none and says why.
fn delete_selected(scene: &mut Scene, state: &mut EditorState) {
    let targets = brush_path::outermost(state.selected());
    match brush_path::remove_all(scene, &targets) {
        Ok(removed) => removed.iter().for_each(|p| state.after_remove(p)),
        Err(e) => state.notice = Some(e.to_string()),
    }
}

/// Duplicates every selected brush (a brush inside a selected group is copied with the group)
/// in one edit; the copies become the selection, the active brush's copy active.
fn duplicate_selected(scene: &mut Scene, state: &mut EditorState) {
    let Some(active) = state.selection.clone() else {
        return;
    };
    let targets = brush_path::outermost(state.selected());
    let inserted = match brush_path::duplicate_all(scene, &targets) {
        Ok(inserted) => inserted,
        Err(e) => {
            state.notice = Some(e.to_string());
            return;
        }
    };
    // The copies' identities, the active one's (or its group's) first; paths are looked up
    // once every copy is in, as later insertions move earlier copies.
    let mut ids: Vec<_> = inserted
        .iter()
        .map(|c| (!active.starts_with(&c.original), c.id))
        .collect();
    ids.sort_by_key(|(not_active, _)| *not_active);
    for copy in &inserted {
        state.after_insert(&copy.at);
    }
    let mut copies = ids
        .iter()
        .filter_map(|(_, id)| brush_path::path_of_id(scene, *id));
    state.select(copies.next());
    state.also_selected.extend(copies);
}

/// A brush of `shape` at `at`, named after its kind and numbered to be unique in `scene`
/// (groups' brushes included).
fn new_brush(scene: &Scene, shape: Shape, at: glam::Vec3) -> Brush {
    let kind = kind_name(&shape).1;
    let names: BTreeSet<&str> = brush_path::all_paths(scene)
        .iter()
        .filter_map(|p| brush_path::brush(scene, p))
        .map(|b| b.name.as_str())
        .collect();
    let taken = |name: &str| names.contains(name);
    let name = (1..)
        .map(|i| {
            if i == 1 {
                kind.to_owned()
            } else {
                format!("{kind} {i}")
            }
        })
        .find(|n| !taken(n))
        .expect("some number is free");
    let mut brush = Brush::new(shape).at(at);
    brush.name = name;
    brush
}
