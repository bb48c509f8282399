//! The viewport on the GPU renderer, drawn inside egui's own render pass through an
//! `egui_wgpu` paint callback.
//!
//! The UI side ([`GpuViewport`]) writes the newest request (camera, size, whether a pointer drag
//! is in progress, the prepared scene) into a slot shared with the callback. Each frame the
//! callback's `prepare` (on the thread that renders, after the UI ran) brings its
//! [`CompiledScene`] up to the newest scene with [`CompiledScene::update`] (constants-only edits
//! keep the instructions), and records one frame with
//! [`GpuRenderer::record_view_when_ready`] into egui's encoder; `paint` draws the last recorded
//! frame with [`GpuRenderer::draw_recorded`]. Nothing here waits:
//! - the renderer is created and its compute pipelines built on a thread of their own at start
//!   (a cold driver cache takes seconds on a GPU, a minute on lavapipe);
//! - skin weights are computed on a thread of their own with the CPU worker's
//!   [`render_worker::prepare`] (scenes without skins need none and are prepared in place);
//! - the undeformed hull is built on a background thread by [`HullStages`]; until it is there
//!   the last frame stays and a repaint is asked for.
//!
//! On a hardware adapter a frame is drawn at full resolution, at half resolution first while a
//! pointer drag is in progress; on a software adapter (forced with `--viewport gpu`) it refines
//! as the CPU worker does, 1/8 first.

use super::Persisted;
use super::SinewApp;
use super::overlays::{FrameOverlay, WireCache};
use super::render_worker::{self, levels, moves_nothing};
use super::viewport::ShownFrame;
use eframe::egui;
use eframe::egui_wgpu::{self, wgpu};
use sinew_core::camera::Camera;
use sinew_core::deform::{Deformer, SharedWeights};
use sinew_core::live::{CompiledScene, HullBuilds, HullStages, Quality, Viewport};
use sinew_core::scene::Scene;
use sinew_core::trace::method::{CurveOptions, Method};
use sinew_gpu::{GpuContext, GpuError, GpuRenderer};
use std::sync::mpsc::{Receiver, Sender, channel};
use std::sync::{Arc, Mutex, MutexGuard};
use std::time::{Duration, Instant};

/// The environment variable that picks the viewport's backend (`gpu`, `cpu` or `auto`) when
/// `sinew edit --viewport` does not.
pub const VIEWPORT_ENV: &str = "SINEW_VIEWPORT";

/// Which renderer draws the viewport (`sinew edit --viewport`, or `$SINEW_VIEWPORT`).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, clap::ValueEnum)]
pub enum ViewportChoice {
    /// The GPU where the window's adapter is hardware, the CPU worker otherwise.
    #[default]
    Auto,
    /// The GPU renderer on the window's adapter, even a software one (lavapipe).
    Gpu,
    /// The CPU renderer on its worker thread.
    Cpu,
}

impl ViewportChoice {
    /// `flag` where given, else `$SINEW_VIEWPORT`, else [`ViewportChoice::Auto`]; an
    /// unreadable variable is reported and ignored.
    pub fn resolve(flag: Option<Self>) -> Self {
        if let Some(choice) = flag {
            return choice;
        }
        let Ok(value) = std::env::var(VIEWPORT_ENV) else {
            return Self::Auto;
        };
        <Self as clap::ValueEnum>::from_str(value.trim(), true).unwrap_or_else(|_| {
            eprintln!("sinew: ignoring {VIEWPORT_ENV}={value:?} (expected gpu, cpu or auto)");
            Self::Auto
        })
    }

    /// Whether the viewport draws on a GPU adapter of type `device` (`AdapterInfo::device_type`).
    pub fn uses_gpu(self, device: wgpu::DeviceType) -> bool {
        match self {
            Self::Auto => device != wgpu::DeviceType::Cpu,
            Self::Gpu => true,
            Self::Cpu => false,
        }
    }
}

impl SinewApp {
    /// Picks the viewport's renderer: the GPU viewport on `render_state`'s device where
    /// `choice` says so (see [`ViewportChoice::uses_gpu`]), the CPU worker otherwise (also where
    /// the window has no wgpu render state). `ctx` is woken when a GPU frame is ready.
    pub fn with_viewport_backend(
        mut self,
        ctx: &egui::Context,
        render_state: Option<&egui_wgpu::RenderState>,
        choice: ViewportChoice,
    ) -> Self {
        match render_state {
            Some(rs) if choice.uses_gpu(rs.adapter.get_info().device_type) => {
                self.runtime.viewport.use_gpu(GpuViewport::start(ctx, rs));
            }
            None if choice == ViewportChoice::Gpu => {
                self.state.notice =
                    Some("no wgpu device for the GPU viewport; drawing on the CPU".into());
            }
            _ => {}
        }
        self
    }

    /// The editor on `project` in a window whose creation context is `cc`, with the viewport
    /// backend `choice` (the kittest and bench entry point for the GPU viewport).
    pub fn with_backend(
        cc: &eframe::CreationContext<'_>,
        project: super::Project,
        persisted: Persisted,
        choice: ViewportChoice,
    ) -> Self {
        Self::with_persisted(&cc.egui_ctx, project, persisted).with_viewport_backend(
            &cc.egui_ctx,
            cc.wgpu_render_state.as_ref(),
            choice,
        )
    }

    /// The GPU viewport's counters, read from the renderer in egui's callback resources; `None`
    /// on the CPU backend or before the renderer is ready. For tests and benches.
    pub fn gpu_counters(&self) -> Option<GpuCounters> {
        self.runtime.viewport.gpu()?.counters()
    }

    /// Whether the GPU viewport's renderer has been built and warmed up (its start-up thread
    /// is done; with a cold shader cache that takes a minute on lavapipe). `false` on the CPU
    /// backend. For tests, which must not submit frames to the shared queue while the start-up
    /// thread's warm-up frames hold it.
    pub fn gpu_viewport_started(&self) -> bool {
        self.runtime
            .viewport
            .gpu()
            .is_some_and(GpuViewport::is_started)
    }
}

/// What the GPU viewport's renderer and hull stages have done so far.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct GpuCounters {
    /// Pipelines built on the device ([`GpuRenderer::pipelines_built`]).
    pub pipelines_built: u32,
    /// Hull builds of the viewport's stages ([`HullStages::builds`]).
    pub hull_builds: HullBuilds,
    /// Frames recorded by the paint callback.
    pub frames: u32,
}

/// A scene as the GPU draws it, from the newest version the UI sent.
enum Content {
    /// Every brush hidden: nothing to draw.
    Empty,
    /// The method, the scene it draws (deformers dropped for `undeformed`) and the skins'
    /// weights.
    Ready(Method, Box<Scene>, Vec<SharedWeights>),
    /// The weights could not be computed.
    Failed(String),
}

/// A prepared scene and the request that sent it.
struct Prepared {
    generation: u64,
    content: Content,
}

/// The newest request, written by the UI and read by the paint callback.
#[derive(Clone, Default)]
struct Wanted {
    request: u64,
    camera: Camera,
    width: u32,
    height: u32,
    dragging: bool,
    /// Whether the hull overlay is on: the callback then hands out the hull's wireframe.
    hull_overlay: bool,
    /// When the request was made.
    since: Option<Instant>,
    /// The request that last changed the scene.
    generation: u64,
    /// The newest prepared scene (it may lag `generation` while weights are computed).
    scene: Option<Arc<Prepared>>,
}

/// What the paint callback drew, for the status bar.
#[derive(Default)]
struct Drawn {
    /// The request and scene generation of the shown frame.
    key: Option<(u64, u64)>,
    shown: Option<ShownFrame>,
    /// The newest failure, with the request it belongs to.
    error: Option<(u64, String)>,
}

/// What the UI thread, the paint callback and the helper threads share.
struct Shared {
    ctx: egui::Context,
    wanted: Mutex<Wanted>,
    drawn: Mutex<Drawn>,
    /// The renderer, handed over by the start-up thread (an error if it could not be made).
    started: Mutex<Option<Result<GpuRenderer<'static>, String>>>,
    software: bool,
    /// Set once the device faulted (lost, out of memory), with what wgpu said: the viewport then
    /// draws on the CPU worker for the rest of the session.
    fault: Mutex<Option<String>>,
    /// Set by a test: the next frame fails as a device loss does.
    inject_fault: std::sync::atomic::AtomicBool,
}

fn lock<T>(m: &Mutex<T>) -> MutexGuard<'_, T> {
    m.lock().unwrap_or_else(|e| e.into_inner())
}

impl Shared {
    fn fail(&self, request: u64, message: String) {
        lock(&self.drawn).error = Some((request, message));
    }

    /// Reports `error` of a frame: a device fault ends the GPU viewport, anything else fails
    /// the frame of `request`.
    fn frame_failed(&self, request: u64, error: &GpuError) {
        if error.is_device_fault() {
            // wgpu's reason, without the command-line advice the error carries.
            let why = match error {
                GpuError::DeviceLost(why) => format!("device lost: {why}"),
                other => other.to_string(),
            };
            lock(&self.fault).get_or_insert(why);
            self.ctx.request_repaint();
        } else {
            self.fail(request, error.to_string());
        }
    }
}

/// The UI side of the GPU viewport.
pub struct GpuViewport {
    shared: Arc<Shared>,
    egui_renderer: Arc<egui::mutex::RwLock<egui_wgpu::Renderer>>,
    backend: String,
    weights: WeightsThread,
    /// What was last sent: the drawn scene, camera and size.
    sent: Option<(Option<Arc<Scene>>, Camera, u32, u32)>,
    latest: u64,
    generation: u64,
    shown: Option<ShownFrame>,
    error: Option<String>,
}

impl GpuViewport {
    /// The GPU viewport on `rs`'s device: inserts the callback's resources and starts the
    /// renderer's construction on a thread.
    ///
    /// The renderer borrows its [`GpuContext`] and egui's callback resources must be
    /// `'static`, so the context (three reference-counted wgpu handles) is leaked: one per
    /// editor started on a device, which lives as long as the window anyway.
    pub fn start(ctx: &egui::Context, rs: &egui_wgpu::RenderState) -> Self {
        let info = rs.adapter.get_info();
        let shared = Arc::new(Shared {
            ctx: ctx.clone(),
            wanted: Mutex::default(),
            drawn: Mutex::default(),
            started: Mutex::new(None),
            software: info.device_type == wgpu::DeviceType::Cpu,
            fault: Mutex::new(None),
            inject_fault: Default::default(),
        });
        rs.renderer
            .write()
            .callback_resources
            .insert(GpuViewportResources::new(rs.target_format));
        let (adapter, device, queue) = (rs.adapter.clone(), rs.device.clone(), rs.queue.clone());
        let to = Arc::clone(&shared);
        std::thread::Builder::new()
            .name("sinew gpu viewport start".into())
            .spawn(move || {
                let context: &'static GpuContext =
                    Box::leak(Box::new(GpuContext::from_parts(adapter, device, queue)));
                let renderer = GpuRenderer::new(context)
                    .and_then(|r| warm_up(&r).map(|()| r))
                    .map_err(|e| format!("the GPU viewport could not start: {e}"));
                *lock(&to.started) = Some(renderer);
                to.ctx.request_repaint();
            })
            .expect("the OS can start a thread");
        Self {
            weights: WeightsThread::spawn(Arc::clone(&shared)),
            shared,
            egui_renderer: Arc::clone(&rs.renderer),
            backend: format!("GPU ({:?}): {}", info.backend, info.name),
            sent: None,
            latest: 0,
            generation: 0,
            shown: None,
            error: None,
        }
    }

    /// The backend and adapter, for the status bar.
    pub fn backend_text(&self) -> &str {
        &self.backend
    }

    /// Whether the renderer's start-up thread is done (the renderer is built and warmed up, or
    /// failed to start).
    pub fn is_started(&self) -> bool {
        lock(&self.shared.started).is_some() || self.counters().is_some()
    }

    /// What wgpu said when the device faulted (lost, out of memory), if it did: the viewport
    /// then draws on the CPU.
    pub fn fault(&self) -> Option<String> {
        lock(&self.shared.fault).clone()
    }

    /// Makes the next GPU frame fail as a lost device does (for the fallback's test).
    pub fn inject_fault(&self) {
        self.shared
            .inject_fault
            .store(true, std::sync::atomic::Ordering::SeqCst);
        self.shared.ctx.request_repaint();
    }

    /// Takes what the callback drew since the last frame.
    pub fn poll(&mut self) {
        let drawn = lock(&self.shared.drawn);
        self.shown = drawn.shown.clone();
        self.error = drawn
            .error
            .as_ref()
            .filter(|(request, _)| *request >= self.generation)
            .map(|(_, message)| message.clone());
    }

    /// The frame shown now.
    pub fn shown(&self) -> Option<&ShownFrame> {
        self.shown.as_ref()
    }

    /// Why the newest scene could not be drawn.
    pub fn error(&self) -> Option<&str> {
        self.error.as_deref()
    }

    /// Whether the frame shown is the full-resolution one of the newest request and scene.
    pub fn is_refined(&self) -> bool {
        let drawn = lock(&self.shared.drawn);
        drawn.key == Some((self.latest, self.generation))
            && drawn.shown.as_ref().is_some_and(|s| s.downscale == 1)
    }

    /// Makes `scene` (hidden brushes left out), seen through `camera` at `width` × `height`,
    /// the newest request when anything changed; `hull_overlay` asks for the hull's wireframe.
    pub fn request(
        &mut self,
        scene: Option<Arc<Scene>>,
        camera: Camera,
        (width, height): (u32, u32),
        hull_overlay: bool,
    ) {
        let ctx = &self.shared.ctx;
        let dragging = ctx.input(|i| i.pointer.any_down()) || ctx.dragged_id().is_some();
        let scene_changed = self.sent.as_ref().is_none_or(|(s, ..)| *s != scene);
        let changed = scene_changed
            || self
                .sent
                .as_ref()
                .is_some_and(|(_, c, w, h)| (*c, *w, *h) != (camera, width, height));
        let mut wanted = lock(&self.shared.wanted);
        wanted.dragging = dragging;
        if wanted.hull_overlay != hull_overlay {
            wanted.hull_overlay = hull_overlay;
            ctx.request_repaint();
        }
        if !changed {
            return;
        }
        self.latest += 1;
        (wanted.request, wanted.camera) = (self.latest, camera);
        wanted.since = Some(Instant::now());
        (wanted.width, wanted.height) = (width, height);
        if scene_changed {
            self.generation = self.latest;
            wanted.generation = self.latest;
            // Posed skins need weights; every other scene is prepared here (a clone).
            let needs_weights = scene.as_ref().is_some_and(|s| {
                !moves_nothing(s) && s.deformers.iter().any(|d| matches!(d, Deformer::Skin(_)))
            });
            if needs_weights {
                drop(wanted);
                self.weights.send(self.latest, scene.clone());
            } else {
                wanted.scene = Some(Arc::new(Prepared {
                    generation: self.latest,
                    content: prepare_content(scene.as_deref()),
                }));
                drop(wanted);
            }
        } else {
            drop(wanted);
        }
        self.sent = Some((scene, camera, width, height));
        self.shared.ctx.request_repaint();
    }

    /// Adds the paint callback that draws the viewport into `rect`.
    pub fn paint(&self, painter: &egui::Painter, rect: egui::Rect) {
        painter.add(egui_wgpu::Callback::new_paint_callback(
            rect,
            ViewportCallback {
                shared: Arc::clone(&self.shared),
            },
        ));
    }

    /// The counters of the renderer in egui's callback resources.
    pub fn counters(&self) -> Option<GpuCounters> {
        let renderer = self.egui_renderer.read();
        let res = renderer.callback_resources.get::<GpuViewportResources>()?;
        let gpu = res.renderer.as_ref()?;
        Some(GpuCounters {
            pipelines_built: gpu.pipelines_built(),
            hull_builds: res.hulls.builds(),
            frames: res.frames,
        })
    }
}

/// `scene` as the viewport draws it, weights included (computed here: call it off the UI
/// thread where the scene has skins).
fn prepare_content(scene: Option<&Scene>) -> Content {
    match scene.map(render_worker::prepare) {
        None => Content::Empty,
        Some(Ok((method, drawn, weights))) => Content::Ready(method, Box::new(drawn), weights),
        Some(Err(message)) => Content::Failed(message),
    }
}

/// Builds every compute pipeline the viewport uses by drawing the default creature once with
/// each of its methods at one pixel, so the first real frame builds none on the UI thread.
fn warm_up(renderer: &GpuRenderer<'_>) -> Result<(), GpuError> {
    let mut scene = Scene::default_scene();
    scene.deformers.clear();
    let compiled = CompiledScene::new(&scene, &[])?;
    for method in [
        Method::Undeformed,
        Method::Nlst(sinew_core::trace::nlst::NlstSettings::default()),
    ] {
        let mut hulls = HullStages::new(CurveOptions::for_scene(&scene));
        let view = Viewport {
            width: 1,
            height: 1,
            ..Viewport::of_scene(&scene, method)
        };
        renderer.render_view(&compiled, &mut hulls, &view)?;
    }
    Ok(())
}

/// The thread that computes skin weights for the newest scene that has skins; it ends when
/// the viewport is dropped (its channel closes), and nobody waits for it.
struct WeightsThread {
    jobs: Sender<(u64, Option<Arc<Scene>>)>,
}

impl WeightsThread {
    fn spawn(shared: Arc<Shared>) -> Self {
        let (jobs, rx) = channel();
        std::thread::Builder::new()
            .name("sinew gpu viewport weights".into())
            .spawn(move || weights_loop(&rx, &shared))
            .expect("the OS can start a thread");
        Self { jobs }
    }

    fn send(&self, generation: u64, scene: Option<Arc<Scene>>) {
        // Fails only when the thread ended; the viewport then keeps its last frame.
        let _ = self.jobs.send((generation, scene));
    }
}

fn weights_loop(jobs: &Receiver<(u64, Option<Arc<Scene>>)>, shared: &Shared) {
    while let Ok(mut job) = jobs.recv() {
        while let Ok(newer) = jobs.try_recv() {
            job = newer;
        }
        let (generation, scene) = job;
        let content = prepare_content(scene.as_deref());
        let mut wanted = lock(&shared.wanted);
        if wanted.generation == generation {
            wanted.scene = Some(Arc::new(Prepared {
                generation,
                content,
            }));
            drop(wanted);
            shared.ctx.request_repaint();
        }
    }
}

/// The paint callback's state in egui's callback resources: the renderer, the compiled scene
/// and the hull stages, kept across frames.
pub struct GpuViewportResources {
    renderer: Option<GpuRenderer<'static>>,
    format: wgpu::TextureFormat,
    compiled: Option<(u64, Method, CompiledScene)>,
    hulls: HullStages,
    hull_resolution: Option<u32>,
    /// The request and scene generation last recorded, its downscale, and whether its hull
    /// was kept by reuse.
    recorded: Option<((u64, u64), u32, bool)>,
    /// The wireframe of the hull last shown by the hull overlay.
    wires: WireCache,
    /// Whether the renderer holds a frame to paint.
    has_frame: bool,
    frames: u32,
}

impl GpuViewportResources {
    fn new(format: wgpu::TextureFormat) -> Self {
        Self {
            renderer: None,
            format,
            compiled: None,
            hulls: HullStages::new(CurveOptions::default()),
            hull_resolution: None,
            recorded: None,
            wires: WireCache::default(),
            has_frame: false,
            frames: 0,
        }
    }

    /// Brings the compiled scene to `prepared`; `false` when there is nothing to draw.
    fn compile(&mut self, prepared: &Prepared, shared: &Shared) -> bool {
        if self
            .compiled
            .as_ref()
            .is_some_and(|(g, ..)| *g == prepared.generation)
        {
            return true;
        }
        let (method, scene, weights) = match &prepared.content {
            Content::Ready(method, scene, weights) => (*method, &**scene, weights),
            Content::Empty => {
                self.compiled = None;
                self.recorded = None;
                self.has_frame = false;
                return false;
            }
            Content::Failed(message) => {
                shared.fail(prepared.generation, message.clone());
                return false;
            }
        };
        if scene.render.hull_resolution != self.hull_resolution {
            self.hull_resolution = scene.render.hull_resolution;
            self.hulls = HullStages::new(CurveOptions::for_scene(scene));
        }
        let result = match &mut self.compiled {
            Some((g, m, compiled)) if *m == method => compiled.update(scene, weights).map(|_| {
                *g = prepared.generation;
            }),
            _ => CompiledScene::new(scene, weights)
                .map(|c| self.compiled = Some((prepared.generation, method, c))),
        };
        match result {
            Ok(()) => true,
            Err(e) => {
                shared.fail(prepared.generation, e.to_string());
                false
            }
        }
    }

    /// Hands the shown frame the wireframe of the hull for `wanted`'s view while the hull overlay
    /// is on: the deformed hull of the curved methods (deformed here on the CPU for the overlay:
    /// the renderer deforms its own copy on the GPU), the offset hull for an undeformed scene.
    /// Hull builds run in the background; until one is there, a repaint is asked for.
    fn show_hull(&mut self, shared: &Shared, wanted: &Wanted) {
        let Some((_, method, compiled)) = &self.compiled else {
            return;
        };
        let hull = if !wanted.hull_overlay {
            Ok(None)
        } else if *method == Method::Undeformed {
            self.hulls.undeformed_curved_in_background(compiled)
        } else {
            let view = Viewport {
                camera: wanted.camera,
                width: wanted.width,
                height: wanted.height,
                method: *method,
                quality: Quality::FULL,
            };
            self.hulls
                .curved_in_background(compiled, &view)
                .map(|h| h.map(|(hull, _)| hull))
        };
        let wire = match hull {
            Ok(Some(hull)) => Some(self.wires.wire(&hull)),
            Ok(None) if wanted.hull_overlay => {
                shared.ctx.request_repaint_after(Duration::from_millis(20));
                None
            }
            _ => None,
        };
        if let Some(shown) = &mut lock(&shared.drawn).shown {
            shown.overlay.hull = wire;
        }
    }

    /// Records the next frame the newest request needs, if any.
    fn prepare(&mut self, shared: &Shared, encoder: &mut wgpu::CommandEncoder) {
        if self.renderer.is_none() {
            match lock(&shared.started).take() {
                Some(Ok(renderer)) => self.renderer = Some(renderer),
                Some(Err(message)) => {
                    shared.fail(u64::MAX, message);
                    return;
                }
                None => return,
            }
        }
        if lock(&shared.fault).is_some() {
            return;
        }
        let wanted = lock(&shared.wanted).clone();
        if shared
            .inject_fault
            .swap(false, std::sync::atomic::Ordering::SeqCst)
        {
            let injected = GpuError::DeviceLost("injected by a test".into());
            shared.frame_failed(wanted.request, &injected);
            return;
        }
        let Some(prepared) = &wanted.scene else {
            return;
        };
        if !self.compile(prepared, shared) {
            return;
        }
        let key = (wanted.request, prepared.generation);
        self.show_hull(shared, &wanted);
        let sizes = if shared.software {
            levels(wanted.width, wanted.height)
        } else if wanted.dragging {
            vec![2, 1]
        } else {
            vec![1]
        };
        // A kept hull serves previews and drags; the still, full frame is drawn from a fresh one.
        let reuse = |downscale: u32| wanted.dragging || downscale > 1;
        let downscale = match self.recorded {
            Some((k, d, reused)) if k == key => match sizes.iter().position(|&s| s == d) {
                Some(i) if i + 1 < sizes.len() => sizes[i + 1],
                _ if d == 1 && reused && !reuse(1) => 1,
                _ => return,
            },
            _ => sizes[0],
        };
        let (Some(renderer), Some((_, method, compiled))) = (&self.renderer, &self.compiled) else {
            return;
        };
        self.hulls.set_reuse_enclosing(reuse(downscale));
        let view = Viewport {
            camera: wanted.camera,
            width: wanted.width,
            height: wanted.height,
            method: *method,
            quality: Quality::preview(downscale),
        };
        match renderer.record_view_when_ready(compiled, &mut self.hulls, &view, encoder) {
            Ok(Some(frame)) => {
                self.recorded = Some((key, downscale, reuse(downscale)));
                self.has_frame = true;
                self.frames += 1;
                let mut drawn = lock(&shared.drawn);
                drawn.key = Some(key);
                drawn.error = None;
                drawn.shown = Some(ShownFrame {
                    request: wanted.request,
                    downscale,
                    size: [frame.width as usize, frame.height as usize],
                    // From the request to its recording (weights and hull included), as the
                    // worker counts; the GPU's own time is not measured.
                    elapsed: wanted.since.map_or(Duration::ZERO, |t| t.elapsed()),
                    evals_per_pixel: None,
                    method: method.name(),
                    overlay: FrameOverlay {
                        hull: drawn.shown.as_ref().and_then(|s| s.overlay.hull.clone()),
                        ..FrameOverlay::default()
                    },
                });
                if downscale > 1 {
                    shared.ctx.request_repaint();
                }
            }
            // The hull is being built: keep the last frame, ask again soon.
            Ok(None) => shared.ctx.request_repaint_after(Duration::from_millis(5)),
            Err(e) => {
                self.recorded = Some((key, 1, false));
                shared.frame_failed(wanted.request, &e);
            }
        }
    }
}

/// The paint callback: records in `prepare`, paints in `paint`.
struct ViewportCallback {
    shared: Arc<Shared>,
}

impl egui_wgpu::CallbackTrait for ViewportCallback {
    fn prepare(
        &self,
        _device: &wgpu::Device,
        _queue: &wgpu::Queue,
        _screen: &egui_wgpu::ScreenDescriptor,
        encoder: &mut wgpu::CommandEncoder,
        resources: &mut egui_wgpu::CallbackResources,
    ) -> Vec<wgpu::CommandBuffer> {
        if let Some(res) = resources.get_mut::<GpuViewportResources>() {
            res.prepare(&self.shared, encoder);
        }
        Vec::new()
    }

    fn paint(
        &self,
        _info: egui::PaintCallbackInfo,
        pass: &mut wgpu::RenderPass<'static>,
        resources: &egui_wgpu::CallbackResources,
    ) {
        let Some(res) = resources.get::<GpuViewportResources>() else {
            return;
        };
        if lock(&self.shared.fault).is_some() {
            return;
        }
        if let Some(renderer) = res.renderer.as_ref().filter(|_| res.has_frame)
            && let Err(e) = renderer.draw_recorded(pass, res.format)
        {
            self.shared.frame_failed(u64::MAX, &e);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn auto_takes_the_gpu_on_hardware_adapters_only_and_the_others_force() {
        use wgpu::DeviceType::{Cpu, DiscreteGpu, IntegratedGpu};
        let picks = |choice: ViewportChoice| {
            [DiscreteGpu, IntegratedGpu, Cpu].map(|device| choice.uses_gpu(device))
        };
        assert_eq!(picks(ViewportChoice::Auto), [true, true, false]);
        assert_eq!(picks(ViewportChoice::Gpu), [true, true, true]);
        assert_eq!(picks(ViewportChoice::Cpu), [false, false, false]);
        assert_eq!(
            ViewportChoice::resolve(Some(ViewportChoice::Cpu)),
            ViewportChoice::Cpu,
            "the flag wins over the environment"
        );
    }
}
