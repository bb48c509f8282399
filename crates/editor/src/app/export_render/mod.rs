//! File → Export Render…: the project drawn as a PNG at a chosen size and method, on a thread of
//! its own with a progress bar and a Cancel button, written atomically. The image is what
//! `sinew render` writes for the same scene, size and method (a test compares them).
//!
//! The export draws the project as it is saved: brushes hidden in the viewport are drawn (hiding
//! is editor state, not part of the scene).

use super::render_worker::prepare;
use eframe::egui;
use sinew_core::live::{CompiledScene, CpuTracer, HullStages, TraceError, Tracer, Viewport};
use sinew_core::scene::{MAX_RESOLUTION, Scene};
use sinew_core::trace::method::{CurveOptions, Method};
use sinew_core::trace::nlst::NlstSettings;
use sinew_core::trace::{CancelToken, RenderControl};
use std::path::PathBuf;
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

/// What the export dialog asks for.
#[derive(Debug, Clone, PartialEq)]
pub struct ExportSettings {
    /// Image width in pixels.
    pub width: u32,
    /// Image height in pixels.
    pub height: u32,
    /// The tracer.
    pub method: ExportMethod,
    /// Where the PNG goes.
    pub path: String,
}

/// An export being traced.
struct ExportJob {
    cancel: CancelToken,
    rows_done: Arc<AtomicU32>,
    rows: u32,
    started: Instant,
    result: Receiver<Result<String, String>>,
}

/// The export dialog and the export in flight.
pub struct ExportRender {
    open: bool,
    settings: ExportSettings,
    job: Option<ExportJob>,
    /// What the last export ended with (written, cancelled or why it failed).
    outcome: Option<String>,
    /// The Browse… dialog open now, if any.
    browse: Option<Receiver<Option<PathBuf>>>,
}

impl Default for ExportRender {
    fn default() -> Self {
        Self {
            open: false,
            settings: ExportSettings {
                width: 1280,
                height: 720,
                method: ExportMethod::Automatic,
                path: "render.png".into(),
            },
            job: None,
            outcome: None,
            browse: None,
        }
    }
}

impl ExportRender {
    /// Shows the dialog.
    pub fn open(&mut self) {
        self.open = true;
    }

    /// Whether an export is being traced.
    pub fn is_running(&self) -> bool {
        self.job.is_some()
    }

    /// What the last export ended with.
    pub fn outcome(&self) -> Option<&str> {
        self.outcome.as_deref()
    }

    /// Starts exporting `scene` with `settings` on a thread of its own (cancelling any export
    /// in flight); `repaint` wakes the UI when it ends.
    pub fn start(
        &mut self,
        scene: &Scene,
        settings: ExportSettings,
        repaint: impl Fn() + Send + 'static,
    ) {
        self.cancel();
        self.outcome = None;
        let (tx, result) = channel();
        let cancel = CancelToken::new();
        let rows_done = Arc::new(AtomicU32::new(0));
        let job = ExportJob {
            cancel: cancel.clone(),
            rows_done: Arc::clone(&rows_done),
            rows: settings.height,
            started: Instant::now(),
            result,
        };
        let mut scene = scene.clone();
        scene.render.width = settings.width;
        scene.render.height = settings.height;
        self.settings = settings.clone();
        let spawned = std::thread::Builder::new()
            .name("sinew export render".into())
            .spawn(move || {
                let outcome = export(&scene, &settings, &cancel, &rows_done);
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
    pub fn ui(&mut self, ctx: &egui::Context, scene: &Scene) {
        self.poll();
        if let Some(rx) = &self.browse
            && let Ok(picked) = rx.try_recv()
        {
            self.browse = None;
            if let Some(path) = picked {
                let path = super::files::with_extension(path, "png");
                self.settings.path = path.display().to_string();
            }
        }
        if !self.open {
            return;
        }
        let mut open = self.open;
        let mut start = None;
        egui::Window::new("Export Render")
            .open(&mut open)
            .collapsible(false)
            .resizable(false)
            .show(ctx, |ui| {
                let s = &mut self.settings;
                egui::Grid::new("export settings").show(ui, |ui| {
                    ui.label("Width");
                    ui.add(
                        egui::DragValue::new(&mut s.width)
                            .range(1..=MAX_RESOLUTION)
                            .suffix(" px"),
                    );
                    ui.end_row();
                    ui.label("Height");
                    ui.add(
                        egui::DragValue::new(&mut s.height)
                            .range(1..=MAX_RESOLUTION)
                            .suffix(" px"),
                    );
                    ui.end_row();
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
                    let label = ui.label("File");
                    ui.horizontal(|ui| {
                        ui.add(egui::TextEdit::singleline(&mut s.path).desired_width(220.0))
                            .labelled_by(label.id)
                            .on_hover_text("a .png path; missing folders are made");
                        let browse =
                            ui.add_enabled(self.browse.is_none(), egui::Button::new("Browse…"));
                        if browse
                            .on_hover_text("choose the file in a dialog")
                            .clicked()
                        {
                            let start_in = std::path::Path::new(&s.path)
                                .parent()
                                .filter(|p| p.is_dir())
                                .map(std::path::Path::to_path_buf);
                            let ctx = ctx.clone();
                            self.browse = super::files::spawn_dialog(
                                super::files::DialogKind::SavePng,
                                start_in,
                                move || ctx.request_repaint(),
                            );
                        }
                    });
                    ui.end_row();
                });
                match &self.job {
                    Some(job) => {
                        let done = job.rows_done.load(Ordering::Relaxed);
                        let fraction = done as f32 / job.rows.max(1) as f32;
                        ui.add(
                            egui::ProgressBar::new(fraction)
                                .show_percentage()
                                .text(format!(
                                    "{done}/{} rows, {:.1} s",
                                    job.rows,
                                    job.started.elapsed().as_secs_f32()
                                )),
                        );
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
            self.start(scene, settings, move || ctx.request_repaint());
        }
    }
}

/// Draws and writes one export; the message says what was written or why not.
fn export(
    scene: &Scene,
    settings: &ExportSettings,
    cancel: &CancelToken,
    rows_done: &AtomicU32,
) -> Result<String, String> {
    let started = Instant::now();
    let path = PathBuf::from(&settings.path);
    crate::outputs::check_png_path(&path).map_err(|e| format!("{e:#}"))?;
    let (automatic, prepared, weights) = prepare(scene)?;
    let method = settings.method.method(automatic);
    let (scene, weights) = if method == Method::Undeformed || prepared.deformers == scene.deformers
    {
        (prepared, weights)
    } else {
        // `prepare` dropped deformers that move nothing; a chosen curved method keeps them.
        (scene.clone(), weights)
    };
    let compiled = CompiledScene::new(&scene, &weights).map_err(|e| e.to_string())?;
    let mut hulls = HullStages::new(CurveOptions::for_scene(&scene));
    let view = Viewport::of_scene(&scene, method);
    let on_rows = |done: u32| rows_done.store(done, Ordering::Relaxed);
    let control = RenderControl::new(&on_rows).cancelled_by(cancel);
    let result = match CpuTracer.trace(&compiled, &mut hulls, &view, &control) {
        Ok(result) => result,
        Err(TraceError::Cancelled) => return Err("export cancelled; nothing was written".into()),
        Err(e) => return Err(format!("could not render: {e}")),
    };
    let image = &result.render;
    crate::outputs::write_png(&path, image.width, image.height, &image.to_srgb8())
        .map_err(|e| format!("{e:#}"))?;
    Ok(format!(
        "exported {} ({}×{}, {}, {:.1} s)",
        path.display(),
        image.width,
        image.height,
        method.name(),
        started.elapsed().as_secs_f32()
    ))
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::time::Duration;

    fn wait(export: &mut ExportRender) -> String {
        let started = Instant::now();
        while export.is_running() {
            export.poll();
            assert!(
                started.elapsed() < Duration::from_secs(120),
                "the export hangs"
            );
            std::thread::sleep(Duration::from_millis(5));
        }
        export.outcome().unwrap_or_default().to_owned()
    }

    #[test]
    fn an_export_writes_what_the_renderer_draws_and_a_cancel_stops_it() {
        let dir = std::env::temp_dir().join(format!("sinew-export-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let path = dir.join("out/creature.png");
        let scene = Scene::default_scene();
        let mut export = ExportRender::default();
        let settings = ExportSettings {
            width: 40,
            height: 30,
            method: ExportMethod::Undeformed,
            path: path.display().to_string(),
        };
        export.start(&scene, settings.clone(), || {});
        let outcome = wait(&mut export);
        assert!(outcome.starts_with("exported"), "{outcome}");
        // The same pixels `sinew render --method undeformed` writes for the same scene and size.
        let mut sized = scene.clone();
        sized.render.width = 40;
        sized.render.height = 30;
        let (_, prepared, weights) = prepare(&sized).unwrap();
        let reference = sinew_core::trace::method::render_scene(
            &prepared,
            Method::Undeformed,
            &CurveOptions::for_scene(&prepared),
            &weights,
            &|_| {},
        )
        .unwrap();
        let written = image::open(&path).unwrap().to_rgb8();
        assert_eq!(written.as_raw(), &reference.render.to_srgb8());

        // A large export cancelled at once ends early and writes nothing.
        let big = dir.join("big.png");
        export.start(
            &scene,
            ExportSettings {
                width: 2048,
                height: 2048,
                path: big.display().to_string(),
                ..settings
            },
            || {},
        );
        let started = Instant::now();
        export.cancel();
        let outcome = wait(&mut export);
        assert!(outcome.contains("cancelled"), "{outcome}");
        assert!(started.elapsed() < Duration::from_secs(20));
        assert!(!big.exists(), "a cancelled export wrote its file");
        let _ = std::fs::remove_dir_all(&dir);
    }
}
