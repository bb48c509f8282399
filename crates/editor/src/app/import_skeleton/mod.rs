//! File → Import glTF skeleton…: pick a `.gltf`/`.glb` file (rfd, on its own thread), read it on
//! a worker thread ([`import_skin`]), then fit it to the sculpt in a window with a live preview
//! of the imported joints over the viewport ([`fitting`]), and on Accept add it as a new Skin
//! deformer or, when the scene has a skin, merge its clips into that skin through a joint-name
//! mapping ([`mapping`]). Accept is one undo step through the loader's check; Cancel changes
//! nothing.

pub mod fitting;
pub mod mapping;

use super::actions::selection_bounds;
use super::brush_path::BrushPath;
use super::check;
use super::editor_state::EditorState;
use super::files::{DialogKind, spawn_dialog};
use super::overlays::{Projection, world_bounds};
use super::rig::bones::{self, Highlight};
use super::rig::skeleton::{self, Space};
use super::viewport::fit_width;
use crate::counted::counted;
use eframe::egui::{self, Color32};
use fitting::{FitControls, SCALE_RANGE, UpAxis};
use mapping::JointMapping;
use sinew_core::bounds::Aabb;
use sinew_core::deform::{Deformer, Skin};
use sinew_core::gltf::{ImportOptions, ImportedSkin, import_skin};
use sinew_core::ir::Program;
use sinew_core::scene::{MAX_DEFORMERS, Scene};
use std::path::{Path, PathBuf};
use std::sync::mpsc::{Receiver, TryRecvError, channel};
use std::time::Duration;

/// A joint the preview shows inside the shape.
const INSIDE_COLOUR: Color32 = Color32::from_rgb(90, 220, 120);
/// A joint the preview shows outside the shape.
const OUTSIDE_COLOUR: Color32 = Color32::from_rgb(240, 80, 80);

/// A file read, waiting to be fitted.
pub struct Fitting {
    /// The file.
    pub path: PathBuf,
    /// What was read from it, as the file has it.
    pub imported: ImportedSkin,
    /// The window's controls.
    pub controls: FitControls,
    /// When the scene has a skin: its index in the deformers and the joint mapping into it.
    pub merge: Option<(usize, JointMapping)>,
    /// The joints alone (no clips), as the file has them: what the preview fits each frame.
    joints: Skin,
    /// The rest shape's field, for the joints-inside count (`None` when it does not compile).
    program: Option<Program>,
    /// The box "Fit to shape" fits into: the selection's, else every brush's.
    shape_box: Option<Aabb>,
    /// Why the last Accept was refused.
    refused: Option<String>,
}

impl Fitting {
    fn new(path: PathBuf, imported: ImportedSkin, scene: &Scene, state: &EditorState) -> Self {
        let program = scene.compile().ok();
        let shape_box = selection_bounds(scene, state)
            .or_else(|| shape_bounds(scene))
            .filter(|b| b.is_finite() && !b.is_empty());
        let merge = scene
            .deformers
            .iter()
            .enumerate()
            .find_map(|(i, d)| match d {
                Deformer::Skin(s) => Some((i, JointMapping::by_name(&imported.skin, s))),
                _ => None,
            });
        let joints = Skin {
            clips: Vec::new(),
            ..imported.skin.clone()
        };
        Self {
            path,
            imported,
            controls: FitControls::default(),
            merge,
            joints,
            program,
            shape_box,
            refused: None,
        }
    }

    /// The imported joints as the controls fit them now (no clips).
    pub fn fitted_joints(&self) -> Skin {
        let mut skin = self.joints.clone();
        self.controls.fit().apply(&mut skin);
        skin
    }

    /// How many of the fitted joints lie inside the shape, of how many.
    pub fn inside_count(&self) -> (usize, usize) {
        let points = fitting::rest_positions(&self.fitted_joints());
        let inside = self.program.as_ref().map_or(0, |p| {
            fitting::inside(p, &points).iter().filter(|i| **i).count()
        });
        (inside, points.len())
    }

    /// "Fit to shape": scale and place the skeleton in the shape's box (the selection's when
    /// brushes are selected); whether there was a box to fit into.
    pub fn fit_to_shape(&mut self) -> bool {
        let Some(shape) = self.shape_box else {
            return false;
        };
        let joints = fitting::rest_positions(&self.joints);
        self.controls.fit_to(&joints, &shape)
    }

    /// Applies the import to a copy of `scene` and puts it in place when it passes the loader's
    /// check: a new skin deformer, or the clips merged into the existing skin through the
    /// mapping. On refusal `scene` is left as it was and the reason returned.
    fn accept(&self, scene: &mut Scene) -> Result<String, String> {
        let mut fitted = self.imported.clone();
        self.controls.fit().apply(&mut fitted.skin);
        let name = file_name(&self.path);
        match &self.merge {
            Some((index, mapping)) => {
                if let Some(joint) = mapping.conflict() {
                    return Err(format!("two imported joints map to {joint}"));
                }
                let mut trial = scene.clone();
                let Some(Deformer::Skin(target)) = trial.deformers.get_mut(*index) else {
                    return Err(format!("deformers[{index}] is no longer a skin"));
                };
                let report = mapping.merge(target, &fitted);
                if report.clips.is_empty() {
                    return Err("none of the file's clips animate a mapped joint".to_owned());
                }
                check::check(&trial).map_err(|e| e.to_string())?;
                *scene = trial;
                Ok(format!(
                    "merged {} of {name} into deformers[{index}]",
                    counted(report.clips.len(), "clip", "clips")
                ))
            }
            None => {
                if scene.deformers.len() >= MAX_DEFORMERS {
                    return Err(format!("the scene already has {MAX_DEFORMERS} deformers"));
                }
                let joints = fitted.skin.joints.len();
                check::commit(scene, |trial| {
                    trial.deformers.push(Deformer::Skin(fitted.skin));
                })
                .map_err(|e| e.to_string())?;
                Ok(format!("added {name} as a skin of {joints} joints"))
            }
        }
    }
}

/// The box holding every top-level brush, each by its own world box (tighter than the compiled
/// program's bounds, which pad the blends); planes are left out.
fn shape_bounds(scene: &Scene) -> Option<Aabb> {
    (0..scene.brushes.len())
        .filter_map(|i| world_bounds(scene, &BrushPath::top(i)))
        .reduce(|a, b| a.union(&b))
}

fn file_name(path: &Path) -> String {
    path.file_name().map_or_else(
        || path.display().to_string(),
        |n| n.to_string_lossy().into_owned(),
    )
}

/// The import's dialog, its read in flight, and the fitting window.
#[derive(Default)]
pub struct ImportSkeleton {
    dialog: Option<Receiver<Option<PathBuf>>>,
    reading: Option<(PathBuf, Receiver<Result<ImportedSkin, String>>)>,
    fitting: Option<Fitting>,
}

impl ImportSkeleton {
    /// Shows the file dialog (unless a dialog, read or fitting is already open), starting in
    /// `start_in`.
    pub fn open(&mut self, start_in: Option<PathBuf>, ctx: &egui::Context) {
        if self.is_open() {
            return;
        }
        let repaint = ctx.clone();
        self.dialog = spawn_dialog(DialogKind::OpenGltf, start_in, move || {
            repaint.request_repaint()
        });
    }

    /// Whether a dialog, a read or the fitting window is open.
    pub fn is_open(&self) -> bool {
        self.dialog.is_some() || self.reading.is_some() || self.fitting.is_some()
    }

    /// Reads `path` on a worker thread, as after the dialog picked it.
    pub fn read(&mut self, path: PathBuf, ctx: &egui::Context) {
        let (tx, rx) = channel();
        let (file, repaint) = (path.clone(), ctx.clone());
        let spawned = std::thread::Builder::new()
            .name("sinew glTF import".into())
            .spawn(move || {
                let read = import_skin(&file, &ImportOptions::default()).map_err(|e| e.to_string());
                let _ = tx.send(read);
                repaint.request_repaint();
            });
        if spawned.is_ok() {
            self.reading = Some((path, rx));
        }
    }

    /// The fitting window's state, while it is open.
    pub fn fitting(&self) -> Option<&Fitting> {
        self.fitting.as_ref()
    }

    /// The fitting window's state, to set as its controls would (tests).
    pub fn fitting_mut(&mut self) -> Option<&mut Fitting> {
        self.fitting.as_mut()
    }

    /// Blocks until the read in flight is done or `timeout` passed; whether it is done. For
    /// tests, never the UI thread.
    pub fn wait(&mut self, timeout: Duration) -> bool {
        let Some((path, rx)) = self.reading.take() else {
            return true;
        };
        match rx.recv_timeout(timeout) {
            Ok(read) => {
                let (tx, again) = channel();
                let _ = tx.send(read);
                self.reading = Some((path, again));
                true
            }
            Err(_) => {
                self.reading = Some((path, rx));
                false
            }
        }
    }

    /// This frame's dialog and read results; a finished read opens the fitting window.
    fn poll(&mut self, ctx: &egui::Context, scene: &Scene, state: &mut EditorState) {
        if let Some(rx) = &self.dialog {
            match rx.try_recv() {
                Err(TryRecvError::Empty) => {}
                Ok(picked) => {
                    self.dialog = None;
                    if let Some(path) = picked {
                        self.read(path, ctx);
                    }
                }
                Err(TryRecvError::Disconnected) => self.dialog = None,
            }
        }
        let Some((path, rx)) = &self.reading else {
            return;
        };
        let read = match rx.try_recv() {
            Err(TryRecvError::Empty) => return,
            Ok(read) => read,
            Err(TryRecvError::Disconnected) => Err("the import stopped".to_owned()),
        };
        let path = path.clone();
        self.reading = None;
        match read {
            Ok(imported) => self.fitting = Some(Fitting::new(path, imported, scene, state)),
            Err(e) => state.notice = Some(format!("could not import: {e}")),
        }
    }

    /// The fitting window: its controls, the joints-inside count, the mapping when merging,
    /// Accept and Cancel. Accept edits `scene` (one change, through the loader's check).
    pub fn ui(&mut self, ctx: &egui::Context, scene: &mut Scene, state: &mut EditorState) {
        self.poll(ctx, scene, state);
        let Some(fitting) = &mut self.fitting else {
            return;
        };
        let mut decided = None;
        egui::Window::new("Import glTF skeleton")
            .id(egui::Id::unique("sinew import skeleton"))
            .collapsible(false)
            .resizable(false)
            .default_pos(ctx.content_rect().left_top() + egui::vec2(40.0, 60.0))
            .show(ctx, |ui| decided = window_ui(ui, fitting));
        match decided {
            Some(true) => match fitting.accept(scene) {
                Ok(message) => {
                    state.notice = Some(message);
                    self.fitting = None;
                }
                Err(e) => fitting.refused = Some(e),
            },
            Some(false) => self.fitting = None,
            None => {}
        }
    }

    /// Draws the fitted joints over the viewport at `rect`, each joint green inside the shape
    /// and red outside.
    pub fn preview_ui(&self, ui: &egui::Ui, rect: egui::Rect, state: &EditorState) {
        let Some(fitting) = &self.fitting else {
            return;
        };
        let ppp = ui.ctx().pixels_per_point();
        let px = |v: f32| (v * ppp).round().max(1.0) as u32;
        let pixels = [px(rect.width()), px(rect.height())];
        let camera = fit_width(state.camera.camera(), pixels[0], pixels[1]);
        let projection = Projection::new(&camera, pixels, rect);
        let skin = fitting.fitted_joints();
        let drawn: Vec<_> = skeleton::bones(&skin, Space::Rest)
            .into_iter()
            .map(|b| (b, Highlight::Chain))
            .collect();
        let painter = ui.painter_at(rect);
        bones::paint(&painter, &projection, &drawn);
        let points = fitting::rest_positions(&skin);
        let inside = fitting
            .program
            .as_ref()
            .map(|p| fitting::inside(p, &points));
        for (i, p) in points.iter().enumerate() {
            if let Some(at) = projection.point(*p) {
                let within = inside.as_ref().is_some_and(|v| v[i]);
                let colour = if within {
                    INSIDE_COLOUR
                } else {
                    OUTSIDE_COLOUR
                };
                painter.circle_filled(at, 2.5, colour);
            }
        }
    }
}

/// The window's contents; `Some(true)` for Accept, `Some(false)` for Cancel.
fn window_ui(ui: &mut egui::Ui, fitting: &mut Fitting) -> Option<bool> {
    let skin = &fitting.imported.skin;
    ui.label(format!(
        "{}: {}, {}",
        file_name(&fitting.path),
        counted(skin.joints.len(), "joint", "joints"),
        counted(skin.clips.len(), "clip", "clips")
    ));
    if !fitting.imported.warnings.is_empty() {
        ui.label(format!(
            "{} (see docs/gltf.md): {}",
            counted(fitting.imported.warnings.len(), "warning", "warnings"),
            fitting.imported.warnings[0]
        ));
    }
    let c = &mut fitting.controls;
    egui::Grid::new("sinew import fit")
        .num_columns(2)
        .show(ui, |ui| {
            let label = ui.label("Scale");
            ui.add(
                egui::DragValue::new(&mut c.scale)
                    .range(SCALE_RANGE)
                    .speed(0.01)
                    .max_decimals(5),
            )
            .labelled_by(label.id);
            ui.end_row();
            let label = ui.label("Up axis");
            egui::ComboBox::from_id_salt("sinew import up")
                .selected_text(c.up.label())
                .show_ui(ui, |ui| {
                    for up in UpAxis::ALL {
                        ui.selectable_value(&mut c.up, up, up.label());
                    }
                })
                .response
                .labelled_by(label.id);
            ui.end_row();
            ui.label("Turn about up");
            ui.horizontal(|ui| {
                for k in 0..4u8 {
                    ui.selectable_value(&mut c.quarter_turns, k, format!("{}°", u32::from(k) * 90));
                }
            });
            ui.end_row();
            ui.label("Move");
            ui.horizontal(|ui| {
                for (axis, v) in ["x", "y", "z"].iter().zip(c.translation.as_mut()) {
                    let label = ui.label(*axis);
                    ui.add(egui::DragValue::new(v).speed(0.01).max_decimals(4))
                        .labelled_by(label.id);
                }
            });
            ui.end_row();
        });
    ui.horizontal(|ui| {
        let can_fit = fitting.shape_box.is_some();
        if ui
            .add_enabled(can_fit, egui::Button::new("Fit to shape"))
            .on_hover_text("Scale and move the skeleton so its bounds sit inside the shape's (the selection's when brushes are selected)")
            .clicked()
        {
            fitting.fit_to_shape();
        }
        let (inside, all) = fitting.inside_count();
        ui.label(format!("{inside} of {all} joints inside the shape"));
    });
    ui.separator();
    match &mut fitting.merge {
        Some((index, mapping)) => mapping_ui(ui, *index, mapping),
        None => {
            ui.label("The scene has no skin: the import is added as a new Skin deformer.");
        }
    }
    if let Some(refused) = &fitting.refused {
        ui.colored_label(OUTSIDE_COLOUR, format!("not imported: {refused}"));
    }
    let mut decided = None;
    ui.horizontal(|ui| {
        if ui.button("Accept").clicked() {
            decided = Some(true);
        }
        if ui.button("Cancel").clicked() {
            decided = Some(false);
        }
    });
    decided
}

/// The mapping table: each imported joint's existing joint, a combo per row.
fn mapping_ui(ui: &mut egui::Ui, index: usize, mapping: &mut JointMapping) {
    ui.label(format!(
        "Merging the clips into the scene's skin (deformers[{index}]); its joints stay as they are."
    ));
    egui::ScrollArea::vertical()
        .max_height(180.0)
        .show(ui, |ui| {
            egui::Grid::new("sinew import mapping")
                .num_columns(2)
                .striped(true)
                .show(ui, |ui| {
                    let existing = &mapping.existing;
                    for (row, (name, target)) in mapping
                        .imported
                        .iter()
                        .zip(&mut mapping.targets)
                        .enumerate()
                    {
                        let label = ui.label(name);
                        let shown = target.map_or("(none)", |t| existing[t].as_str());
                        egui::ComboBox::from_id_salt(("sinew import map", row))
                            .selected_text(shown)
                            .show_ui(ui, |ui| {
                                ui.selectable_value(target, None, "(none)");
                                for (k, e) in existing.iter().enumerate() {
                                    ui.selectable_value(target, Some(k), e);
                                }
                            })
                            .response
                            .labelled_by(label.id);
                        ui.end_row();
                    }
                });
        });
    let unmapped = mapping.unmapped();
    if unmapped.is_empty() {
        ui.label("Every imported joint is mapped.");
    } else {
        ui.label(format!(
            "{} unmapped (their tracks are dropped): {}",
            unmapped.len(),
            unmapped.join(", ")
        ));
    }
    if let Some(joint) = mapping.conflict() {
        ui.colored_label(
            OUTSIDE_COLOUR,
            format!("two imported joints map to {joint}"),
        );
    }
}
