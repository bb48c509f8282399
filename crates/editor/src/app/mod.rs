//! The editor window: an eframe app over the live rendering seams of `sinew-core`.
//!
//! State is kept apart three ways: the [`Project`] (the scene, its file, unsaved changes: what is
//! saved), the [`EditorState`] (selection, hidden brushes, camera, panels: never in the file;
//! panels and recent files persist through eframe), and the runtime (the render worker, the
//! viewport texture, open dialogs: never saved).
//!
//! Each frame, the panels draw from the project and state and return [`Action`]s or edit the
//! scene through the loader's validation; then the actions are applied, the [`History`] settles
//! the frame's change into one undo step, and the viewport sends the render worker a new request
//! if the scene or view changed.

mod actions;
mod add_menu;
pub mod axis_handles;
mod brush_path;
mod change_label;
mod check;
mod deformer_panel;
mod editor_state;
pub mod export_render;
mod ffd_tool;
mod file_tasks;
mod files;
mod gpu_viewport;
mod history;
mod history_panel;
pub mod import_skeleton;
mod kelvinlet_tool;
mod menu_bar;
pub mod mirror;
mod orbit;
mod outliner;
mod overlays;
mod pick;
mod project;
mod properties;
mod recovery;
mod render_worker;
pub mod rig;
mod shortcuts;
mod status_bar;
pub mod timeline;
pub mod transform;
mod viewport;
mod viewport_handles;

pub use actions::Action;
pub use add_menu::primitives;
pub use brush_path::BrushPath;
pub use deformer_panel::DeformerKind;
pub use editor_state::{EditorState, Panels, Persisted};
pub use gpu_viewport::{GpuCounters, VIEWPORT_ENV, ViewportChoice};
pub use history::{History, MAX_BYTES, MAX_STEPS};
pub use orbit::{AxisView, OrbitCamera};
pub use outliner::Drop;
pub use overlays::Overlays;
pub use project::Project;
pub use recovery::{AutosaveInterval, Recovered};
pub use render_worker::{RenderRequest, RenderWorker, RenderedFrame, WorkerEvent};
pub use shortcuts::{Command, SHORTCUTS};
pub use viewport::ShownFrame;

use eframe::egui;
use files::FileDialogs;
use sinew_core::scene::{Scene, SceneError};
use std::path::{Path, PathBuf};
use std::time::Duration;
use viewport::ViewportRuntime;

/// The eframe storage key of [`Persisted`].
const STORAGE_KEY: &str = "sinew-editor";

/// What the editor holds that is neither saved nor persisted.
struct Runtime {
    viewport: ViewportRuntime,
    dialogs: FileDialogs,
    /// Autosave, the recovery offer and dropped files.
    files: file_tasks::FileTasks,
    /// The gizmo, keyboard transforms and mirror editing.
    sculpt: transform::Sculpt,
    /// The Kelvinlet tool's grab and the selected Kelvinlet's gizmo.
    kelvinlet: kelvinlet_tool::KelvinletTool,
    /// The selected twist's or bend's handles.
    axis_handles: axis_handles::AxisHandles,
    /// The FFD tool's selected control points and their move.
    ffd: ffd_tool::FfdTool,
    /// The rigging modes: bones, joint selection and joint transforms.
    rig: rig::Rig,
    /// Where the Shift+A popup is open.
    add_popup: Option<egui::Pos2>,
    /// File → Export…: its dialog and the export in flight.
    export: export_render::ExportRender,
    /// File → Import glTF skeleton…: its dialog, read and fitting window.
    import: import_skeleton::ImportSkeleton,
    /// An action that waits for the person to confirm discarding unsaved changes.
    confirm: Option<Action>,
    /// The title last sent to the window.
    title: String,
    /// Set once closing was confirmed (or nothing was unsaved).
    allow_close: bool,
    /// Close once the first full-resolution image is shown (`sinew edit --exit-after-render`).
    exit_after_render: bool,
}

/// The editor app.
pub struct SinewApp {
    project: Project,
    history: History,
    state: EditorState,
    runtime: Runtime,
}

impl SinewApp {
    /// The editor on `project`, with the persisted panels and recent files from eframe's storage.
    pub fn new(cc: &eframe::CreationContext<'_>, project: Project) -> Self {
        let persisted = cc
            .storage
            .and_then(|s| eframe::get_value(s, STORAGE_KEY))
            .unwrap_or_default();
        let app = Self::with_persisted(&cc.egui_ctx, project, persisted);
        match recovery::default_dir() {
            Some(dir) => app.with_recovery_dir(dir),
            None => app,
        }
    }

    /// The editor on `project` with the given persisted state.
    pub fn with_persisted(ctx: &egui::Context, project: Project, persisted: Persisted) -> Self {
        let repaint = ctx.clone();
        let state = EditorState::for_scene(&project.scene, persisted);
        Self {
            history: History::new(&project.scene),
            state,
            runtime: Runtime {
                viewport: ViewportRuntime::new(move || repaint.request_repaint()),
                dialogs: FileDialogs::default(),
                files: file_tasks::FileTasks::default(),
                sculpt: transform::Sculpt::default(),
                kelvinlet: kelvinlet_tool::KelvinletTool::default(),
                axis_handles: axis_handles::AxisHandles::default(),
                ffd: ffd_tool::FfdTool::default(),
                rig: rig::Rig::default(),
                add_popup: None,
                export: export_render::ExportRender::default(),
                import: import_skeleton::ImportSkeleton::default(),
                confirm: None,
                title: String::new(),
                allow_close: false,
                exit_after_render: false,
            },
            project,
        }
    }

    /// The project being edited.
    pub fn project(&self) -> &Project {
        &self.project
    }

    /// The editor state (selection, camera, panels).
    pub fn state(&self) -> &EditorState {
        &self.state
    }

    /// The editor state, to set up as the UI would (tests and benches: the 3D cursor where a
    /// Shift+right click would put it).
    pub fn state_mut(&mut self) -> &mut EditorState {
        &mut self.state
    }

    /// The project, to edit as a panel would (tests and benches); the frame after settles it.
    pub fn project_mut(&mut self) -> &mut Project {
        &mut self.project
    }

    /// The viewport image shown now and what drew it.
    pub fn viewport_shown(&self) -> Option<&ShownFrame> {
        self.runtime.viewport.shown()
    }

    /// The undo history.
    pub fn history(&self) -> &History {
        &self.history
    }

    /// The transform tools (gizmo, keyboard transforms, mirror editing).
    pub fn sculpt(&self) -> &transform::Sculpt {
        &self.runtime.sculpt
    }

    /// The FFD tool's selected control points (indices of the lattice's offsets).
    pub fn ffd_selected(&self) -> &std::collections::BTreeSet<usize> {
        self.runtime.ffd.selected()
    }

    /// The rigging modes' runtime (the skin's weights among it).
    pub fn rig(&self) -> &rig::Rig {
        &self.runtime.rig
    }

    /// File → Import glTF skeleton…'s dialog, read and fitting window (tests read and set its
    /// controls as the window would).
    pub fn skeleton_import_mut(&mut self) -> &mut import_skeleton::ImportSkeleton {
        &mut self.runtime.import
    }

    /// The transform tools, to pick a tool or mirror axis.
    pub fn sculpt_mut(&mut self) -> &mut transform::Sculpt {
        &mut self.runtime.sculpt
    }

    /// Opens the scene file at `path`, replacing the project (no confirmation: callers ask).
    pub fn open(&mut self, path: &Path) -> Result<(), SceneError> {
        let project = Project::open(path)?;
        self.replace_project(project);
        self.state.remember(path.to_owned());
        Ok(())
    }

    /// Saves the project to `path` atomically and makes it the project's file.
    pub fn save_as(&mut self, path: &Path) -> Result<(), SceneError> {
        // Whatever the frame changed so far is one step before the save.
        self.history.settle(&self.project.scene);
        self.project.save_as(path)?;
        self.state.remember(path.to_owned());
        Ok(())
    }

    /// Blocks until the viewport's full-resolution image of the current scene and view has
    /// arrived from the render worker, or `timeout` passed; returns whether it arrived. For tests
    /// and benches: the UI itself never waits for a render. The image is shown from the next
    /// frame on.
    pub fn wait_for_full_render(&mut self, timeout: Duration) -> bool {
        self.runtime.viewport.wait_for_full(timeout)
    }

    /// Makes the GPU viewport's next frame fail as a lost device does, to test the fallback to
    /// the CPU worker.
    pub fn inject_gpu_fault(&self) {
        self.runtime.viewport.inject_gpu_fault();
    }

    /// Blocks until every click in a deformed view has its pick (applied by the next frame) or
    /// `timeout` passed; whether they all came. For tests, never the UI thread.
    pub fn wait_for_picks(&mut self, timeout: Duration) -> bool {
        self.runtime.viewport.wait_for_picks(timeout)
    }

    /// Whether the FFD tool is on.
    fn points_tool(&self) -> bool {
        self.runtime.sculpt.tool == transform::Tool::Ffd
    }

    fn replace_project(&mut self, project: Project) {
        self.history = History::new(&project.scene);
        self.state = EditorState::for_scene(&project.scene, self.state.persisted.clone());
        self.project = project;
    }

    /// The confirmation asked before unsaved changes are thrown away.
    fn confirm_ui(&mut self, ctx: &egui::Context) -> Option<Action> {
        let pending = self.runtime.confirm.clone()?;
        let mut decided = None;
        egui::Modal::new(egui::Id::unique("sinew discard changes")).show(ctx, |ui| {
            ui.heading("Discard unsaved changes?");
            ui.label(format!(
                "{} has changes that are not saved.",
                self.project.file_name()
            ));
            ui.horizontal(|ui| {
                if ui.button("Discard changes").clicked() {
                    decided = Some(true);
                }
                if ui.button("Cancel").clicked() {
                    decided = Some(false);
                }
            });
        });
        match decided {
            Some(discard) => {
                self.runtime.confirm = None;
                discard.then_some(pending)
            }
            None => None,
        }
    }
}

impl eframe::App for SinewApp {
    fn ui(&mut self, ui: &mut egui::Ui, _frame: &mut eframe::Frame) {
        let ctx = ui.ctx().clone();
        let mut actions: Vec<Action> = Vec::new();
        actions.extend(self.runtime.dialogs.poll());
        self.runtime.viewport.poll(&ctx);
        let shown = self
            .runtime
            .viewport
            .shown()
            .map(|s| (s.request, s.downscale));
        timeline::tick(&ctx, &self.project.scene, &mut self.state, shown);
        let closing = ctx.input(|i| i.viewport().close_requested());
        if closing && !self.runtime.allow_close && self.project.is_dirty() {
            ctx.send_viewport_cmd(egui::ViewportCommand::CancelClose);
            self.runtime.confirm = Some(Action::Quit);
        }
        if self.runtime.confirm.is_none() {
            let (view, points_tool) = (self.runtime.sculpt.view(), self.points_tool());
            let (scene, state) = (&mut self.project.scene, &mut self.state);
            self.runtime.rig.keys(&ctx, scene, state);
            self.runtime.ffd.keys(&ctx, view, scene, state, points_tool);
            self.runtime.sculpt.keys(&ctx, scene, state);
            self.runtime.kelvinlet.keys(&ctx, scene, state);
            self.runtime.axis_handles.keys(&ctx, scene);
            timeline::keys(&ctx, scene, state);
            actions.extend(shortcuts::shortcuts(&ctx, &self.state));
        }

        egui::Panel::top("menu bar").show(ui, |ui| {
            actions.extend(menu_bar::menu_bar_ui(
                ui,
                &self.project,
                &self.history,
                &mut self.state,
            ));
        });
        egui::Panel::bottom("status bar").show(ui, |ui| {
            status_bar::status_bar_ui(ui, &self.runtime.viewport, &self.state, &self.project.scene);
        });
        if self.state.persisted.panels.timeline {
            egui::Panel::bottom("timeline").show(ui, |ui| {
                timeline::timeline_ui(ui, &mut self.project.scene, &mut self.state);
            });
        }
        if self.state.persisted.panels.outliner {
            egui::Panel::left("outliner")
                .resizable(true)
                .default_size(250.0)
                .show(ui, |ui| {
                    actions.extend(outliner::outliner_ui(
                        ui,
                        &mut self.project.scene,
                        &mut self.state,
                    ));
                });
        }
        if self.state.persisted.panels.properties {
            egui::Panel::right("properties")
                .resizable(true)
                .default_size(280.0)
                .show(ui, |ui| {
                    let (scene, state) = (&mut self.project.scene, &mut self.state);
                    properties::properties_ui(ui, scene, state, self.runtime.rig.weights_mut());
                });
        }
        if self.state.persisted.panels.deformers {
            egui::Panel::right("deformers")
                .resizable(true)
                .default_size(300.0)
                .show(ui, |ui| {
                    deformer_panel::deformer_panel_ui(ui, &mut self.project.scene, &mut self.state);
                });
        }
        if self.state.persisted.panels.history {
            egui::Panel::right("history")
                .resizable(true)
                .default_size(180.0)
                .show(ui, |ui| {
                    actions.extend(history_panel::history_ui(ui, &self.history));
                });
        }
        egui::CentralPanel::no_frame().show(ui, |ui| {
            let grab_tool = self.runtime.sculpt.tool == transform::Tool::Kelvinlet;
            let points_tool = self.points_tool();
            actions.extend(viewport::viewport_ui(
                ui,
                &mut self.runtime.viewport,
                &self.project.scene,
                &mut self.state,
                (grab_tool, points_tool),
            ));
            let rect = ui.max_rect();
            let scene = &mut self.project.scene;
            self.runtime
                .sculpt
                .viewport_ui(ui, rect, scene, &self.state);
            if let Some((rect, view)) = self.runtime.sculpt.view() {
                let picked = self.runtime.viewport.take_grab_pick();
                let state = &mut self.state;
                self.runtime
                    .kelvinlet
                    .viewport_ui(ui, rect, view, scene, state, picked, grab_tool);
                let ffd = &mut self.runtime.ffd;
                ffd.viewport_ui(ui, rect, view, scene, &mut self.state, points_tool);
                let axes = &mut self.runtime.axis_handles;
                axes.viewport_ui(ui, rect, view, scene, &mut self.state);
            }
            let (scene, state) = (&mut self.project.scene, &mut self.state);
            let tool = (self.runtime.sculpt.tool, self.runtime.sculpt.local);
            self.runtime.rig.viewport_ui(ui, rect, scene, state, tool);
            self.runtime.import.preview_ui(ui, rect, &self.state);
        });
        actions.extend(add_menu::add_popup_ui(&ctx, &mut self.runtime.add_popup));
        let confirmed = self.confirm_ui(&ctx);
        actions.extend(self.file_tasks_ui(&ctx));
        self.runtime
            .export
            .ui(&ctx, &self.project.scene, &self.state.timeline);
        let (scene, state) = (&mut self.project.scene, &mut self.state);
        self.runtime.import.ui(&ctx, scene, state);
        self.runtime.sculpt.mirror_edits(&mut self.project.scene);

        for action in actions {
            self.apply(&ctx, action);
        }
        if let Some(action) = confirmed {
            self.apply_confirmed(&ctx, action);
        }
        // A change made while a pointer button is held (a slider, a colour drag) settles into
        // one undo step when the button is released.
        let interacting = ctx.input(|i| i.pointer.any_down())
            || ctx.dragged_id().is_some()
            || self.runtime.sculpt.is_busy()
            || self.runtime.rig.is_busy()
            || self.runtime.kelvinlet.is_dragging()
            || self.runtime.axis_handles.is_dragging()
            || self.runtime.ffd.is_busy();
        if !interacting {
            self.history.settle(&self.project.scene);
        }
        let (scene, state) = (&self.project.scene, &self.state);
        self.runtime.sculpt.end_frame(scene, state, interacting);
        let weights_view = self.runtime.rig.weights_view();
        self.runtime.viewport.set_weights_view(weights_view);
        self.runtime
            .viewport
            .request(&self.project.scene, &self.state);
        if self.runtime.exit_after_render && self.runtime.viewport.is_refined() {
            if let Some(shown) = self.runtime.viewport.shown() {
                println!(
                    "sinew: drew {} ({}) at full resolution ({}x{}) in {:.0} ms",
                    self.project.file_name(),
                    shown.method,
                    shown.size[0],
                    shown.size[1],
                    shown.elapsed.as_secs_f64() * 1e3
                );
            }
            self.runtime.exit_after_render = false;
            self.apply_confirmed(&ctx, Action::Quit);
        }
        let title = self.project.title();
        if title != self.runtime.title {
            ctx.send_viewport_cmd(egui::ViewportCommand::Title(title.clone()));
            self.runtime.title = title;
        }
    }

    fn save(&mut self, storage: &mut dyn eframe::Storage) {
        eframe::set_value(storage, STORAGE_KEY, &self.state.persisted);
    }

    fn on_exit(&mut self) {
        self.files_on_exit();
    }
}

/// Opens the editor window on the scene file at `path`, or on the embedded default scene; with
/// `exit_after_render`, closes it once the first full-resolution image is shown. `viewport`
/// (else `$SINEW_VIEWPORT`) picks the viewport's renderer.
pub fn run(
    path: Option<PathBuf>,
    exit_after_render: bool,
    viewport: Option<ViewportChoice>,
) -> anyhow::Result<()> {
    let project = match &path {
        Some(path) => Project::open(path)?,
        None => Project::new(Scene::default_scene()),
    };
    let options = eframe::NativeOptions {
        viewport: egui::ViewportBuilder::default()
            .with_inner_size([1280.0, 800.0])
            .with_title(project.title()),
        ..Default::default()
    };
    eframe::run_native(
        "sinew",
        options,
        Box::new(move |cc| {
            let choice = ViewportChoice::resolve(viewport);
            let mut app = SinewApp::new(cc, project).with_viewport_backend(
                &cc.egui_ctx,
                cc.wgpu_render_state.as_ref(),
                choice,
            );
            if let Some(path) = path {
                app.state.remember(path);
            }
            app.runtime.exit_after_render = exit_after_render;
            Ok(Box::new(app))
        }),
    )
    .map_err(|e| anyhow::anyhow!("could not open the editor window: {e}"))
}
