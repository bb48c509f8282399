//! File → Export: a render (PNG at a chosen size, method and antialiasing, posed at the timeline's
//! clip and time when one is chosen), a frame sequence (a clip's frames as numbered PNGs), the
//! posed mesh and the skinned mesh with its clips (binary glTF). Each runs on a thread of its own
//! with a progress bar and a Cancel button and writes what `sinew render`, `sinew render --frames`
//! and `sinew export-mesh` write for the same scene and options: both call the same functions
//! (`jobs`), and tests compare the files.
//!
//! The export draws the project as it is saved: brushes hidden in the viewport are drawn (hiding
//! is editor state, not part of the scene).

mod jobs;
#[cfg(test)]
mod tests;

pub use jobs::TimelinePose;

use super::timeline::Timeline;
use eframe::egui;
use sinew_core::gltf::ExportOptions;
use sinew_core::hull::MAX_HULL_RESOLUTION;
use sinew_core::scene::{MAX_RESOLUTION, Scene};
use sinew_core::trace::CancelToken;
use sinew_core::trace::antialias::{DEFAULT_SAMPLES, MAX_SAMPLES};
use sinew_core::trace::method::Method;
use sinew_core::trace::nlst::NlstSettings;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicU32, Ordering};
use std::sync::mpsc::{Receiver, channel};
use std::time::Instant;

/// Which tracer an export uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ExportMethod {
    /// As the viewport chooses: plain sphere tracing when nothing is deformed, else `nlst`.
    Automatic,
    /// Non-linear sphere tracing.
    Nlst,
    /// `nlst` with Newton start refinement and drift correction.
    NlstPlus,
    /// Plain sphere tracing of the undeformed shape.
    Undeformed,
}

impl ExportMethod {
    const ALL: [(ExportMethod, &'static str); 4] = [
        (ExportMethod::Automatic, "automatic (as the viewport)"),
        (ExportMethod::Nlst, "nlst"),
        (ExportMethod::NlstPlus, "nlst-plus"),
        (ExportMethod::Undeformed, "undeformed"),
    ];

    fn label(self) -> &'static str {
        Self::ALL
            .iter()
            .find(|(m, _)| *m == self)
            .map_or("", |(_, label)| label)
    }

    /// The method to draw with, given the one the viewport would choose.
    fn method(self, automatic: Method) -> Method {
        match self {
            Self::Automatic => automatic,
            Self::Nlst => Method::Nlst(NlstSettings::default()),
            Self::NlstPlus => Method::Nlst(NlstSettings::plus()),
            Self::Undeformed => Method::Undeformed,
        }
    }
}

/// What an export writes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ExportKind {
    /// One PNG (`sinew render`).
    Render,
    /// A clip's frames as numbered PNGs in a folder (`sinew render --frames`).
    Frames,
    /// The posed surface as a binary glTF mesh (`sinew export-mesh`).
    PosedMesh,
    /// The rest surface with its skeleton, weights and clips (`sinew export-mesh --skinned`).
    SkinnedMesh,
}

impl ExportKind {
    /// The File menu's entry and the window's title.
    pub fn title(self) -> &'static str {
        match self {
            Self::Render => "Export Render",
            Self::Frames => "Export Frames",
            Self::PosedMesh => "Export Posed Mesh",
            Self::SkinnedMesh => "Export Skinned Mesh",
        }
    }

    /// Every kind, in menu order.
    pub const ALL: [ExportKind; 4] = [
        ExportKind::Render,
        ExportKind::Frames,
        ExportKind::PosedMesh,
        ExportKind::SkinnedMesh,
    ];

    fn draws_an_image(self) -> bool {
        matches!(self, Self::Render | Self::Frames)
    }
}

/// What the export dialog asks for.
#[derive(Debug, Clone, PartialEq)]
pub struct ExportSettings {
    /// What is written.
    pub kind: ExportKind,
    /// Image width in pixels (render, frames).
    pub width: u32,
    /// Image height in pixels (render, frames).
    pub height: u32,
    /// The tracer (render, frames).
    pub method: ExportMethod,
    /// Samples along each axis of a pixel where it is antialiased; 1: off (render, frames).
    pub antialias: u32,
    /// Where the PNG of a render goes.
    pub png: String,
    /// The folder a frame sequence goes to.
    pub folder: String,
    /// The first frame of a sequence.
    pub first_frame: u32,
    /// The last frame of a sequence (included).
    pub last_frame: u32,
    /// Where a mesh goes (`.glb`).
    pub glb: String,
    /// Grid cells along the longest axis of the shape's bounds for a mesh.
    pub mesh_resolution: u32,
    /// Pose a render or posed mesh at the timeline's clip and time (when a clip is chosen).
    pub at_timeline: bool,
}

impl Default for ExportSettings {
    fn default() -> Self {
        Self {
            kind: ExportKind::Render,
            width: 1280,
            height: 720,
            method: ExportMethod::Automatic,
            antialias: DEFAULT_SAMPLES,
            png: "render.png".into(),
            folder: "frames".into(),
            first_frame: 0,
            last_frame: 23,
            glb: "mesh.glb".into(),
            mesh_resolution: ExportOptions::default().resolution,
            at_timeline: true,
        }
    }
}

impl ExportSettings {
    /// The timeline's pose this export is drawn at: its clip, at its time for a render or a posed
    /// mesh (a frame sequence takes the clip's frames, a skinned mesh every clip).
    pub fn pose(&self, timeline: &Timeline) -> Option<TimelinePose> {
        let clip = timeline.clip.clone()?;
        let time = match self.kind {
            ExportKind::Render | ExportKind::PosedMesh if self.at_timeline => timeline.time,
            ExportKind::Frames => 0.0,
            _ => return None,
        };
        Some(TimelinePose { clip, time })
    }

    /// How many steps the progress bar counts: rows of a render, frames of a sequence, none
    /// for a mesh.
    fn steps(&self) -> u32 {
        match self.kind {
            ExportKind::Render => {
                crate::backend::still_rows(self.width, self.height, self.antialias)
            }
            ExportKind::Frames => self.last_frame.saturating_sub(self.first_frame) + 1,
            ExportKind::PosedMesh | ExportKind::SkinnedMesh => 0,
        }
    }
}

/// An export running.
struct ExportJob {
    cancel: CancelToken,
    done: Arc<AtomicU32>,
    steps: u32,
    started: Instant,
    result: Receiver<Result<String, String>>,
}

/// The export dialog and the export in flight.
#[derive(Default)]
pub struct ExportRender {
    open: bool,
    settings: ExportSettings,
    job: Option<ExportJob>,
    /// What the last export ended with (written, cancelled or why it failed).
    outcome: Option<String>,
    /// The Browse… dialog open now, if any.
    browse: Option<Receiver<Option<PathBuf>>>,
}

impl ExportRender {
    /// Shows the dialog for `kind`.
    pub fn open(&mut self, kind: ExportKind) {
        self.open = true;
        self.settings.kind = kind;
    }

    /// Whether an export is running.
    pub fn is_running(&self) -> bool {
        self.job.is_some()
    }

    /// What the last export ended with.
    pub fn outcome(&self) -> Option<&str> {
        self.outcome.as_deref()
    }

    /// Starts exporting `scene` with `settings`, posed at `pose`, on a thread of its own
    /// (cancelling any export in flight); `repaint` wakes the UI when it ends.
    pub fn start(
        &mut self,
        scene: &Scene,
        settings: ExportSettings,
        pose: Option<TimelinePose>,
        repaint: impl Fn() + Send + 'static,
    ) {
        self.cancel();
        self.outcome = None;
        let (tx, result) = channel();
        let cancel = CancelToken::new();
        let done = Arc::new(AtomicU32::new(0));
        let job = ExportJob {
            cancel: cancel.clone(),
            done: Arc::clone(&done),
            steps: settings.steps(),
            started: Instant::now(),
            result,
        };
        let mut scene = scene.clone();
        if settings.kind.draws_an_image() {
            scene.render.width = settings.width;
            scene.render.height = settings.height;
        }
        self.settings = settings.clone();
        let spawned = std::thread::Builder::new()
            .name("sinew export".into())
            .spawn(move || {
                let outcome = jobs::run(&scene, &settings, pose.as_ref(), &cancel, &done);
                let _ = tx.send(outcome);
                repaint();
            });
        match spawned {
            Ok(_) => self.job = Some(job),
            Err(e) => self.outcome = Some(format!("could not start the export: {e}")),
        }
    }

    /// Stops the export in flight, if any.
    pub fn cancel(&mut self) {
        if let Some(job) = &self.job {
            job.cancel.cancel();
        }
    }

    /// Takes the finished export's outcome, if it has ended.
    pub fn poll(&mut self) -> Option<&str> {
        let job = self.job.as_ref()?;
        let ended = job.result.try_recv().ok()?;
        self.job = None;
        self.outcome = Some(match ended {
            Ok(message) | Err(message) => message,
        });
        self.outcome.as_deref()
    }

    /// The dialog (when open) and the progress of the export in flight.
    pub fn ui(&mut self, ctx: &egui::Context, scene: &Scene, timeline: &Timeline) {
        self.poll();
        self.take_browsed();
        if !self.open {
            return;
        }
        let mut open = self.open;
        let mut start = None;
        egui::Window::new(self.settings.kind.title())
            .id(egui::Id::unique("sinew export window"))
            .open(&mut open)
            .collapsible(false)
            .resizable(false)
            .show(ctx, |ui| {
                ui.horizontal(|ui| {
                    for kind in ExportKind::ALL {
                        let title = kind.title().trim_start_matches("Export ");
                        ui.selectable_value(&mut self.settings.kind, kind, title);
                    }
                });
                egui::Grid::new("export settings").show(ui, |ui| {
                    self.settings_ui(ui, ctx, timeline);
                });
                match &self.job {
                    Some(job) => {
                        progress_ui(ui, job);
                        if ui.button("Cancel").clicked() {
                            job.cancel.cancel();
                        }
                        ctx.request_repaint_after(std::time::Duration::from_millis(100));
                    }
                    None => {
                        if ui.button("Export").clicked() {
                            start = Some(self.settings.clone());
                        }
                    }
                }
                if let Some(outcome) = &self.outcome {
                    ui.label(outcome);
                }
            });
        self.open = open;
        if let Some(settings) = start {
            let ctx = ctx.clone();
            let pose = settings.pose(timeline);
            self.start(scene, settings, pose, move || ctx.request_repaint());
        }
    }

    /// The rows of the settings grid the chosen kind uses.
    fn settings_ui(&mut self, ui: &mut egui::Ui, ctx: &egui::Context, timeline: &Timeline) {
        let kind = self.settings.kind;
        let s = &mut self.settings;
        if kind.draws_an_image() {
            for (name, value) in [("Width", &mut s.width), ("Height", &mut s.height)] {
                ui.label(name);
                ui.add(
                    egui::DragValue::new(value)
                        .range(1..=MAX_RESOLUTION)
                        .suffix(" px"),
                );
                ui.end_row();
            }
            let label = ui.label("Method");
            egui::ComboBox::from_id_salt("export method")
                .selected_text(s.method.label())
                .show_ui(ui, |ui| {
                    for (method, label) in ExportMethod::ALL {
                        ui.selectable_value(&mut s.method, method, label);
                    }
                })
                .response
                .labelled_by(label.id);
            ui.end_row();
            let label = ui.label("Antialiasing");
            ui.add(
                egui::DragValue::new(&mut s.antialias)
                    .range(1..=MAX_SAMPLES)
                    .custom_formatter(|k, _| match k as u32 {
                        1 => "off".into(),
                        k => format!("{k}×{k} samples"),
                    }),
            )
            .labelled_by(label.id)
            .on_hover_text(
                "where a pixel's samples disagree (silhouettes, shadow and occlusion edges) its \
                 colour is their mean; about K² times the work of a plain render",
            );
            ui.end_row();
        }
        if kind == ExportKind::Frames {
            ui.label("Frames");
            ui.horizontal(|ui| {
                ui.add(egui::DragValue::new(&mut s.first_frame).prefix("from "));
                let first = s.first_frame;
                ui.add(
                    egui::DragValue::new(&mut s.last_frame)
                        .range(first..=u32::MAX)
                        .prefix("to "),
                );
            });
            ui.end_row();
        }
        if matches!(kind, ExportKind::PosedMesh | ExportKind::SkinnedMesh) {
            let label = ui.label("Resolution");
            ui.add(
                egui::DragValue::new(&mut s.mesh_resolution)
                    .range(1..=MAX_HULL_RESOLUTION)
                    .suffix(" cells"),
            )
            .labelled_by(label.id)
            .on_hover_text("grid cells along the longest axis of the shape's bounds");
            ui.end_row();
        }
        if kind != ExportKind::SkinnedMesh {
            ui.label("Pose");
            pose_ui(ui, s, timeline);
            ui.end_row();
        }
        self.path_ui(ui, ctx);
        ui.end_row();
    }

    /// The output path with its Browse… button.
    fn path_ui(&mut self, ui: &mut egui::Ui, ctx: &egui::Context) {
        let (name, hint, dialog) = match self.settings.kind {
            ExportKind::Render => (
                "File",
                "a .png path; missing folders are made",
                super::files::DialogKind::SavePng,
            ),
            ExportKind::Frames => (
                "Folder",
                "frame_0000.png, frame_0001.png, … go here; it is made when missing",
                super::files::DialogKind::PickFolder,
            ),
            ExportKind::PosedMesh | ExportKind::SkinnedMesh => {
                ("File", "a .glb path", super::files::DialogKind::SaveGlb)
            }
        };
        let label = ui.label(name);
        let can_browse = self.browse.is_none();
        let path = self.path_mut();
        let start_in = Path::new(path.as_str())
            .parent()
            .filter(|p| p.is_dir())
            .map(Path::to_path_buf);
        let mut browse = false;
        ui.horizontal(|ui| {
            ui.add(egui::TextEdit::singleline(path).desired_width(220.0))
                .labelled_by(label.id)
                .on_hover_text(hint);
            browse = ui
                .add_enabled(can_browse, egui::Button::new("Browse…"))
                .on_hover_text("choose it in a dialog")
                .clicked();
        });
        if browse {
            let ctx = ctx.clone();
            self.browse =
                super::files::spawn_dialog(dialog, start_in, move || ctx.request_repaint());
        }
    }

    /// The path the chosen kind writes to.
    fn path_mut(&mut self) -> &mut String {
        let s = &mut self.settings;
        match s.kind {
            ExportKind::Render => &mut s.png,
            ExportKind::Frames => &mut s.folder,
            ExportKind::PosedMesh | ExportKind::SkinnedMesh => &mut s.glb,
        }
    }

    /// Takes the path a closed Browse… dialog picked.
    fn take_browsed(&mut self) {
        let Some(picked) = self.browse.as_ref().and_then(|rx| rx.try_recv().ok()) else {
            return;
        };
        self.browse = None;
        let Some(path) = picked else {
            return;
        };
        let path = match self.settings.kind {
            ExportKind::Render => super::files::with_extension(path, "png"),
            ExportKind::Frames => path,
            ExportKind::PosedMesh | ExportKind::SkinnedMesh => {
                super::files::with_extension(path, "glb")
            }
        };
        *self.path_mut() = path.display().to_string();
    }
}

/// Which pose the export takes from the timeline.
fn pose_ui(ui: &mut egui::Ui, s: &mut ExportSettings, timeline: &Timeline) {
    let Some(clip) = &timeline.clip else {
        ui.label(match s.kind {
            ExportKind::Frames => "each skin's first clip (choose a clip in the timeline)",
            _ => "as authored (choose a clip in the timeline to pose it)",
        });
        return;
    };
    if s.kind == ExportKind::Frames {
        ui.label(format!("clip “{clip}”"));
        return;
    }
    ui.checkbox(
        &mut s.at_timeline,
        format!("at the timeline: “{clip}”, {:.2} s", timeline.time),
    );
}

/// The progress bar of the export running.
fn progress_ui(ui: &mut egui::Ui, job: &ExportJob) {
    let seconds = job.started.elapsed().as_secs_f32();
    if job.steps == 0 {
        ui.horizontal(|ui| {
            ui.spinner();
            ui.label(format!("polygonising, {seconds:.1} s"));
        });
        return;
    }
    let done = job.done.load(Ordering::Relaxed).min(job.steps);
    ui.add(
        egui::ProgressBar::new(done as f32 / job.steps as f32)
            .show_percentage()
            .text(format!("{done}/{} done, {seconds:.1} s", job.steps)),
    );
}
