//! The 3D viewport: the render worker's latest image, and Blender's ways of moving the view.
//!
//! Middle drag orbits, Shift+middle drag pans, Ctrl+middle drag and the wheel zoom; Alt+left drag
//! stands in for the middle button on a trackpad (with Shift to pan).

use super::actions::Action;
use super::editor_state::EditorState;
use super::gpu_viewport::GpuViewport;
use super::overlays::{
    self, BoundsCache, FrameOverlay, PaintInput, Projection, WeightsView, place_cursor,
};
use super::pick::{
    PickAnswer, PickPurpose, PickRequest, Picker, pick_now, pixel_at, selection_action,
};
use super::render_worker::{RenderRequest, RenderWorker, RenderedFrame, WorkerEvent};
use eframe::egui;
use sinew_core::camera::Camera;
use sinew_core::scene::Scene;
use std::sync::Arc;
use std::time::{Duration, Instant};

/// Wheel points per zoom notch.
const POINTS_PER_NOTCH: f32 = 50.0;

/// What the shown image is.
#[derive(Debug, Clone)]
pub struct ShownFrame {
    /// The request it answers.
    pub request: u64,
    /// Pixels of the view per traced pixel (1: full resolution).
    pub downscale: u32,
    /// Size of the traced image.
    pub size: [usize; 2],
    /// How long it took.
    pub elapsed: Duration,
    /// Mean S evaluations per traced pixel (`None` from the GPU viewport, which does not read
    /// its frames back).
    pub evals_per_pixel: Option<f64>,
    /// The method that drew it.
    pub method: &'static str,
    /// What the overlays need of it.
    pub overlay: FrameOverlay,
}

/// The viewport's runtime resources: the worker, the texture and what was asked of them.
pub struct ViewportRuntime {
    worker: RenderWorker,
    texture: Option<egui::TextureHandle>,
    /// A received image not yet uploaded.
    next_image: Option<egui::ColorImage>,
    shown: Option<ShownFrame>,
    error: Option<String>,
    sent: Option<RenderRequest>,
    size_px: [u32; 2],
    bounds: BoundsCache,
    /// The GPU viewport, where it draws instead of the worker.
    gpu: Option<GpuViewport>,
    /// The thread that picks in deformed views.
    picker: Picker,
    /// The newest answer to a press of the Kelvinlet tool, for the tool to take.
    grab_pick: Option<PickAnswer>,
    /// Whether the CPU worker draws in place of the GPU viewport, for an overlay only it draws.
    cpu_overlay: bool,
    /// Why the GPU viewport stopped (its device faulted): the CPU worker draws from then on.
    gpu_failed: Option<String>,
    /// The weights view the rigging modes ask for (the CPU worker colours it).
    weights_view: Option<WeightsView>,
}

impl ViewportRuntime {
    /// Starts the render worker; `repaint` wakes the UI when an image arrives.
    pub fn new(repaint: impl Fn() + Clone + Send + 'static) -> Self {
        Self {
            worker: RenderWorker::spawn(repaint.clone()),
            picker: Picker::spawn(repaint),
            grab_pick: None,
            texture: None,
            next_image: None,
            shown: None,
            error: None,
            sent: None,
            size_px: [0, 0],
            bounds: BoundsCache::default(),
            gpu: None,
            cpu_overlay: false,
            gpu_failed: None,
            weights_view: None,
        }
    }

    /// Draws on the GPU viewport from now on (the worker stays idle).
    pub fn use_gpu(&mut self, gpu: GpuViewport) {
        self.gpu = Some(gpu);
    }

    /// The GPU viewport, where it draws.
    pub fn gpu(&self) -> Option<&GpuViewport> {
        self.gpu.as_ref()
    }

    /// The GPU viewport while it draws: not on the CPU backend, nor while an overlay only the
    /// CPU worker colours (the heatmap, the termination reasons) is on.
    fn drawing_gpu(&self) -> Option<&GpuViewport> {
        self.gpu.as_ref().filter(|_| !self.cpu_overlay)
    }

    /// Why the GPU viewport stopped and the CPU draws instead, if it did.
    pub fn gpu_failure(&self) -> Option<&str> {
        self.gpu_failed.as_deref()
    }

    /// Makes the GPU viewport's next frame fail as a lost device does (for the fallback's test).
    pub fn inject_gpu_fault(&self) {
        if let Some(gpu) = &self.gpu {
            gpu.inject_fault();
        }
    }

    /// The backend that draws, for the status bar.
    pub fn backend_text(&self) -> String {
        let cpu = super::status_bar::backend_text;
        match (&self.gpu, self.cpu_overlay) {
            (None, _) => cpu(),
            (Some(g), false) => g.backend_text().to_owned(),
            (Some(g), true) => format!("{} · overlay image on the {}", g.backend_text(), cpu()),
        }
    }

    /// The image shown now.
    pub fn shown(&self) -> Option<&ShownFrame> {
        match self.drawing_gpu() {
            Some(gpu) => gpu.shown(),
            None => self.shown.as_ref(),
        }
    }

    /// Why the latest request drew nothing, if it failed.
    pub fn error(&self) -> Option<&str> {
        match self.drawing_gpu() {
            Some(gpu) => gpu.error(),
            None => self.error.as_deref(),
        }
    }

    /// Whether the shown image is the full-resolution one of the newest request.
    pub fn is_refined(&self) -> bool {
        if let Some(gpu) = self.drawing_gpu() {
            return gpu.is_refined();
        }
        self.shown
            .as_ref()
            .is_some_and(|s| s.request == self.worker.latest() && s.downscale == 1)
    }

    /// Whether a click in a deformed view waits for its pick.
    pub fn picking(&self) -> bool {
        self.picker.is_busy()
    }

    /// Takes the answer to a press of the Kelvinlet tool, once it came.
    pub fn take_grab_pick(&mut self) -> Option<PickAnswer> {
        self.grab_pick.take()
    }

    /// Whether the worker thread is alive.
    pub fn worker_running(&self) -> bool {
        self.worker.is_running()
    }

    /// Takes the worker's events and uploads the newest image as the texture.
    pub fn poll(&mut self, ctx: &egui::Context) {
        if let Some(gpu) = &mut self.gpu {
            gpu.poll();
            if let Some(why) = gpu.fault() {
                // A device fault ends the GPU viewport: the worker draws the next request.
                self.gpu = None;
                self.cpu_overlay = false;
                self.sent = None;
                self.gpu_failed = Some(format!("the GPU failed ({why}); drawing on the CPU"));
            }
        }
        while let Some(event) = self.worker.try_recv() {
            self.accept(event);
        }
        if let Some(image) = self.next_image.take() {
            match &mut self.texture {
                Some(texture) => texture.set(image, egui::TextureOptions::LINEAR),
                None => {
                    self.texture =
                        Some(ctx.load_texture("viewport", image, egui::TextureOptions::LINEAR));
                }
            }
        }
    }

    fn accept(&mut self, event: WorkerEvent) {
        match event {
            WorkerEvent::Frame(frame) => {
                let newer = self.shown.as_ref().is_none_or(|s| {
                    frame.request > s.request
                        || (frame.request == s.request && frame.downscale <= s.downscale)
                });
                if newer {
                    if frame.request == self.worker.latest() {
                        self.error = None;
                    }
                    self.show(frame);
                }
            }
            WorkerEvent::Failed { request, message } => {
                if request == self.worker.latest() {
                    self.error = Some(message);
                }
            }
        }
    }

    fn show(&mut self, frame: RenderedFrame) {
        self.shown = Some(ShownFrame {
            request: frame.request,
            downscale: frame.downscale,
            size: frame.image.size,
            elapsed: frame.elapsed,
            evals_per_pixel: Some(frame.evals_per_pixel),
            method: frame.method,
            overlay: frame.overlay,
        });
        self.next_image = Some(frame.image);
    }

    /// Sends the worker a request when the drawn scene, the camera or the view's size changed
    /// since the last one.
    pub fn request(&mut self, scene: &Scene, state: &EditorState) {
        let [width, height] = self.size_px;
        if width == 0 || height == 0 {
            return;
        }
        let camera = fit_width(state.camera.camera(), width, height);
        let overlays = state.persisted.overlays.for_worker();
        // The diagnostic images are coloured from per-pixel counts the GPU viewport does not
        // read back: while one is on, the CPU worker draws.
        let weights_view = self.weights_view.clone();
        self.cpu_overlay = self.gpu.is_some()
            && (overlays.heatmap || overlays.termination || weights_view.is_some());
        if let Some(gpu) = self.gpu.as_mut().filter(|_| !self.cpu_overlay) {
            let drawn = state.drawn_scene(scene).map(Arc::new);
            gpu.request(drawn, camera, (width, height), overlays.hull);
            return;
        }
        let drawn = state.drawn_scene(scene);
        let unchanged = self.sent.as_ref().is_some_and(|s| {
            s.camera == camera
                && s.width == width
                && s.height == height
                && s.overlays == overlays
                && s.weights_view == weights_view
                && s.scene.as_deref() == drawn.as_ref()
        });
        if unchanged {
            return;
        }
        let request = RenderRequest {
            scene: drawn.map(Arc::new),
            camera,
            width,
            height,
            overlays,
            weights_view,
        };
        self.sent = Some(request.clone());
        self.worker.submit(request);
    }

    /// Colours the surface by a bone's weights from the next request on (`None`: shaded).
    pub fn set_weights_view(&mut self, view: Option<WeightsView>) {
        self.weights_view = view;
    }

    /// Blocks until every pick sent has its answer (applied by the next frame) or `timeout`
    /// passed; whether they all came. For tests, never the UI thread.
    pub fn wait_for_picks(&mut self, timeout: Duration) -> bool {
        self.picker.wait(timeout)
    }

    /// Blocks until the newest request's full-resolution image arrived or `timeout` passed.
    pub fn wait_for_full(&mut self, timeout: Duration) -> bool {
        if self.drawing_gpu().is_some() {
            // GPU frames are recorded as the UI renders: waiting here would never see one.
            return self.is_refined();
        }
        let deadline = Instant::now() + timeout;
        while !self.is_refined() {
            let left = deadline.saturating_duration_since(Instant::now());
            if left.is_zero() {
                return false;
            }
            match self.worker.recv_timeout(left) {
                Some(event) => self.accept(event),
                None => return self.is_refined(),
            }
            if self.error.is_some() {
                return false;
            }
        }
        true
    }
}

/// `camera` with its vertical field of view widened for a view taller than wide, so the view
/// always spans at least `fov_y` both ways (a scene framed for a square image stays in view in
/// a tall viewport, as Blender's automatic sensor fit does).
pub fn fit_width(mut camera: Camera, width: u32, height: u32) -> Camera {
    let aspect = width as f32 / height.max(1) as f32;
    if aspect < 1.0 {
        let half = camera.tan_half_fov() / aspect;
        camera.fov_y = (2.0 * half.atan()).to_degrees().min(170.0);
    }
    camera
}

/// Draws the viewport and moves the camera by the pointer; a click selects the brush under it
/// (or nothing, on the background). With the Kelvinlet tool (`grab_tool`) a press asks for the
/// surface under the pointer instead, for the tool to take (`ViewportRuntime::take_grab_pick`);
/// with the FFD tool (`points_tool`) clicks are the lattice's (`app::ffd_tool`).
pub fn viewport_ui(
    ui: &mut egui::Ui,
    runtime: &mut ViewportRuntime,
    scene: &Scene,
    state: &mut EditorState,
    (grab_tool, points_tool): (bool, bool),
) -> Option<Action> {
    let (rect, response) =
        ui.allocate_exact_size(ui.available_size(), egui::Sense::click_and_drag());
    let ppp = ui.ctx().pixels_per_point();
    runtime.size_px = [
        (rect.width() * ppp).round().max(0.0) as u32,
        (rect.height() * ppp).round().max(0.0) as u32,
    ];
    navigate(ui, &response, rect, state);
    let mut action = None;
    let modifiers = ui.input(|i| i.modifiers);
    let [w, h] = runtime.size_px;
    let camera = fit_width(state.camera.camera(), w, h);
    let clicked = response
        .clicked()
        .then(|| response.interact_pointer_pos())
        .flatten()
        .filter(|_| !modifiers.alt && !grab_tool && !points_tool)
        .map(|_| PickPurpose::Select {
            add: modifiers.shift,
        });
    let placed = response
        .secondary_clicked()
        .then(|| response.interact_pointer_pos())
        .flatten()
        .filter(|_| modifiers.shift)
        .map(|_| PickPurpose::Cursor);
    let pressed = ui.input(|i| i.pointer.primary_pressed());
    let grabbed = (grab_tool && pressed && !modifiers.alt && response.hovered())
        .then_some(PickPurpose::KelvinletGrab);
    let press = ui.input(|i| i.pointer.press_origin());
    if let Some(purpose) = clicked.or(placed).or(grabbed)
        && let Some(pos) = response.interact_pointer_pos().or(press)
    {
        let drawn = state.drawn_scene(scene);
        let shown = drawn.is_some();
        let request = PickRequest {
            scene: Arc::new(drawn.unwrap_or_else(|| scene.clone())),
            camera,
            size: (w, h),
            pixel: pixel_at(pos, rect, ppp, (w, h)),
            purpose,
        };
        // Nothing drawn: the background everywhere.
        let now = if shown {
            pick_now(&request)
        } else {
            Some(Ok(None))
        };
        match now {
            Some(hit) => action = accept_pick(runtime, scene, state, PickAnswer { request, hit }),
            None => runtime.picker.submit(request),
        }
    }
    while let Some(answer) = runtime.picker.try_recv() {
        action = accept_pick(runtime, scene, state, answer).or(action);
    }

    let painter = ui.painter_at(rect);
    painter.rect_filled(rect, 0.0, egui::Color32::from_gray(40));
    if let Some(gpu) = runtime.drawing_gpu() {
        gpu.paint(&painter, rect);
    } else if let Some(texture) = &runtime.texture {
        let uv = egui::Rect::from_min_max(egui::pos2(0.0, 0.0), egui::pos2(1.0, 1.0));
        painter.image(texture.id(), rect, uv, egui::Color32::WHITE);
    }
    let caption = match (runtime.error(), runtime.shown()) {
        (Some(error), _) => format!("cannot draw: {error}"),
        (None, None) => "rendering…".to_owned(),
        (None, Some(s)) if s.downscale == 1 => s.method.to_owned(),
        (None, Some(s)) => format!("{} · refining (1/{})", s.method, s.downscale),
    };
    painter.text(
        rect.left_top() + egui::vec2(8.0, 6.0),
        egui::Align2::LEFT_TOP,
        caption,
        egui::FontId::proportional(13.0),
        egui::Color32::from_gray(230),
    );
    let mut bounds = std::mem::take(&mut runtime.bounds);
    let input = PaintInput {
        scene,
        state,
        projection: Projection::new(&camera, [w, h], rect),
        frame: runtime.shown().map(|s| (&s.overlay, s.method)),
    };
    overlays::paint(ui, rect, &input, &mut bounds);
    runtime.bounds = bounds;
    if state.persisted.overlays.axes {
        axes_ui(&painter, rect, &state.camera.camera());
    }
    overlays::popover_ui(ui, rect, &mut state.persisted.overlays);
    action
}

/// Keeps the answer to a press of the Kelvinlet tool for the tool; applies any other.
fn accept_pick(
    runtime: &mut ViewportRuntime,
    scene: &Scene,
    state: &mut EditorState,
    answer: PickAnswer,
) -> Option<Action> {
    if answer.request.purpose == PickPurpose::KelvinletGrab {
        runtime.grab_pick = Some(answer);
        return None;
    }
    apply_pick(scene, state, answer)
}

/// What a pick's answer does: a selection change (returned), or the 3D cursor moved; a trace
/// failure goes to the status bar.
fn apply_pick(scene: &Scene, state: &mut EditorState, answer: PickAnswer) -> Option<Action> {
    let hit = match answer.hit {
        Ok(hit) => hit,
        Err(message) => {
            state.notice = Some(format!("cannot pick: {message}"));
            return None;
        }
    };
    let request = answer.request;
    match request.purpose {
        PickPurpose::Select { add } => selection_action(scene, &state.hidden, hit.as_ref(), add),
        PickPurpose::Cursor => {
            state.cursor = place_cursor(
                hit.map(|h| h.point),
                &request.camera,
                request.size,
                request.pixel,
                state.cursor,
            );
            None
        }
        // Taken by the Kelvinlet tool before it gets here (`accept_pick`).
        PickPurpose::KelvinletGrab => None,
    }
}

/// Orbit, pan and zoom from this frame's pointer input over the viewport.
fn navigate(ui: &egui::Ui, response: &egui::Response, rect: egui::Rect, state: &mut EditorState) {
    let modifiers = ui.input(|i| i.modifiers);
    let middle = response.dragged_by(egui::PointerButton::Middle);
    let alt_left = modifiers.alt && response.dragged_by(egui::PointerButton::Primary);
    if middle || alt_left {
        let d = response.drag_delta();
        if modifiers.shift {
            state.camera.pan(d.x, d.y, rect.height());
        } else if modifiers.command && middle {
            state.camera.zoom(-d.y / 20.0);
        } else {
            state.camera.orbit(d.x, d.y);
        }
    }
    if response.hovered() {
        let scroll = ui.input(|i| i.smooth_scroll_delta.y);
        if scroll != 0.0 {
            state.camera.zoom(scroll / POINTS_PER_NOTCH);
        }
    }
}

/// The world axes in the bottom-left corner, seen from the camera: X red, Y green, Z blue.
fn axes_ui(painter: &egui::Painter, rect: egui::Rect, camera: &Camera) {
    let [_, right, up] = camera.frame();
    let centre = rect.left_bottom() + egui::vec2(36.0, -36.0);
    let axes = [
        (glam::Vec3::X, "X", egui::Color32::from_rgb(230, 80, 80)),
        (glam::Vec3::Y, "Y", egui::Color32::from_rgb(110, 200, 80)),
        (glam::Vec3::Z, "Z", egui::Color32::from_rgb(80, 140, 240)),
    ];
    for (axis, name, color) in axes {
        let tip = centre + egui::vec2(axis.dot(right), -axis.dot(up)) * 24.0;
        painter.line_segment([centre, tip], egui::Stroke::new(2.0, color));
        painter.text(
            tip,
            egui::Align2::CENTER_CENTER,
            name,
            egui::FontId::proportional(11.0),
            color,
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_tall_view_keeps_the_field_of_view_across_its_width() {
        let camera = Camera {
            fov_y: 40.0,
            ..Camera::default()
        };
        assert_eq!(
            fit_width(camera, 400, 300),
            camera,
            "a wide view is left alone"
        );
        let tall = fit_width(camera, 300, 600);
        let across = 2.0 * ((tall.fov_y.to_radians() * 0.5).tan() * 0.5).atan();
        assert!((across.to_degrees() - 40.0).abs() < 1e-3, "{}", tall.fov_y);
    }
}
