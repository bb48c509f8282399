//! The viewport's CPU renderer on its own thread.
//!
//! The UI thread [`submits`](RenderWorker::submit) a request (a scene snapshot and a view) and
//! never waits: the worker compiles the scene when it changed, keeps its [`HullStages`] across
//! requests, traces a coarse image first and then refines to full resolution, sending each image
//! back as a [`WorkerEvent`]. A new request cancels the one in flight through its
//! [`CancelToken`] once that one has sent its first (coarse) image; before that, the coarse image
//! is finished and only its refinement is dropped, so a continuous drag, which sends a request
//! every frame, still sees a new image every preview instead of none. The worker then skips
//! straight to the newest request waiting.

use super::overlays::{FrameOverlay, Overlays, WeightsView, WireCache, worker_image};
use sinew_core::camera::Camera;
use sinew_core::deform::{DeformerStack, SharedWeights};
use sinew_core::hull::HullMesh;
use sinew_core::image::Render;
use sinew_core::live::{
    CompiledScene, CpuTracer, HullStages, Quality, TraceError, Tracer, Viewport,
};
use sinew_core::scene::Scene;
use sinew_core::trace::method::{CurveOptions, Method};
use sinew_core::trace::nlst::NlstSettings;
use sinew_core::trace::{CancelToken, RenderControl};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{Receiver, Sender, channel};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// Pixels of the view per traced pixel in the first, coarse image after a change.
pub const COARSE_DOWNSCALE: u32 = 8;
/// Views with more pixels than this get an intermediate image at half resolution.
const INTERMEDIATE_ABOVE_PIXELS: u32 = 400_000;

/// What the viewport wants drawn.
#[derive(Debug, Clone, PartialEq)]
pub struct RenderRequest {
    /// The scene to draw (hidden brushes already left out); `None` draws the background only.
    pub scene: Option<Arc<Scene>>,
    /// Where the view looks from.
    pub camera: Camera,
    /// Size of the view in physical pixels.
    pub width: u32,
    /// Height of the view in physical pixels.
    pub height: u32,
    /// The overlays the worker draws ([`Overlays::for_worker`]): a change of these alone
    /// recolours the last full-resolution render without tracing again.
    pub overlays: Overlays,
    /// The weights view: the surface coloured by one bone's weight (a change of it alone
    /// recolours too).
    pub weights_view: Option<WeightsView>,
}

impl RenderRequest {
    /// Whether `other` asks for the same trace (scene, camera, size), whatever its overlays.
    fn same_trace(&self, other: &RenderRequest) -> bool {
        self.camera == other.camera
            && self.width == other.width
            && self.height == other.height
            && self.scene == other.scene
    }
}

/// One finished image of a request.
#[derive(Debug, Clone)]
pub struct RenderedFrame {
    /// The request it answers.
    pub request: u64,
    /// The image, `downscale` times smaller than the view along each axis.
    pub image: eframe::egui::ColorImage,
    /// Pixels of the view per traced pixel (1: full resolution).
    pub downscale: u32,
    /// Wall time of the trace (compiling and hull building included).
    pub elapsed: Duration,
    /// Mean S evaluations per traced pixel.
    pub evals_per_pixel: f64,
    /// The method that drew it (`undeformed`, `nlst`).
    pub method: &'static str,
    /// What the overlays need of it (legend ranges, the hull's edges).
    pub overlay: FrameOverlay,
}

/// What the worker sends back.
#[derive(Debug, Clone)]
pub enum WorkerEvent {
    /// An image of a request: coarse first, then finer ones.
    Frame(RenderedFrame),
    /// A request could not be drawn; the message says why.
    Failed {
        /// The request.
        request: u64,
        /// What went wrong, for the status bar.
        message: String,
    },
}

/// The render thread and the channels to it.
pub struct RenderWorker {
    jobs: Option<Sender<Job>>,
    events: Receiver<WorkerEvent>,
    latest: u64,
    in_flight: Option<InFlight>,
    thread: Option<JoinHandle<()>>,
}

/// What the UI keeps of the request in flight, to stop it when a newer one comes.
struct InFlight {
    cancel: CancelToken,
    /// Set when a newer request came before the first image was sent: send it, then stop.
    superseded: Arc<AtomicBool>,
    /// Set by the worker once the request's first image is sent.
    first_sent: Arc<AtomicBool>,
}

impl std::fmt::Debug for RenderWorker {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("RenderWorker")
            .field("latest", &self.latest)
            .finish_non_exhaustive()
    }
}

struct Job {
    id: u64,
    request: RenderRequest,
    cancel: CancelToken,
    superseded: Arc<AtomicBool>,
    first_sent: Arc<AtomicBool>,
}

impl RenderWorker {
    /// Starts the render thread; `repaint` is called (from that thread) after each image is
    /// sent, so the UI wakes up to show it.
    pub fn spawn(repaint: impl Fn() + Send + 'static) -> Self {
        let (jobs, job_rx) = channel::<Job>();
        let (event_tx, events) = channel();
        let thread = std::thread::Builder::new()
            .name("sinew viewport render".into())
            .spawn(move || worker_loop(&job_rx, &event_tx, &repaint))
            .expect("the OS can start a thread");
        Self {
            jobs: Some(jobs),
            events,
            latest: 0,
            in_flight: None,
            thread: Some(thread),
        }
    }

    /// Asks for `request` to be drawn, stopping the request before it (at once when it has
    /// shown its first image, else after that image); returns its id.
    pub fn submit(&mut self, request: RenderRequest) -> u64 {
        if let Some(previous) = self.in_flight.take() {
            previous.superseded.store(true, Ordering::SeqCst);
            if previous.first_sent.load(Ordering::SeqCst) {
                previous.cancel.cancel();
            }
        }
        self.latest += 1;
        let in_flight = InFlight {
            cancel: CancelToken::new(),
            superseded: Arc::default(),
            first_sent: Arc::default(),
        };
        let job = Job {
            id: self.latest,
            request,
            cancel: in_flight.cancel.clone(),
            superseded: Arc::clone(&in_flight.superseded),
            first_sent: Arc::clone(&in_flight.first_sent),
        };
        self.in_flight = Some(in_flight);
        if let Some(jobs) = &self.jobs {
            // A send fails only when the thread ended (it panicked); the viewport then keeps
            // its last image and the status bar says the renderer stopped.
            let _ = jobs.send(job);
        }
        self.latest
    }

    /// The id of the newest request.
    pub fn latest(&self) -> u64 {
        self.latest
    }

    /// Whether the render thread is still running.
    pub fn is_running(&self) -> bool {
        self.thread.as_ref().is_some_and(|t| !t.is_finished())
    }

    /// The next event, if one is waiting.
    pub fn try_recv(&self) -> Option<WorkerEvent> {
        self.events.try_recv().ok()
    }

    /// The next event, waiting at most `timeout` (for tests and benches, never the UI thread).
    pub fn recv_timeout(&self, timeout: Duration) -> Option<WorkerEvent> {
        self.events.recv_timeout(timeout).ok()
    }
}

impl Drop for RenderWorker {
    fn drop(&mut self) {
        if let Some(in_flight) = self.in_flight.take() {
            in_flight.cancel.cancel();
        }
        // Closing the job channel ends the loop once the cancelled trace returns.
        self.jobs = None;
        if let Some(thread) = self.thread.take() {
            let _ = thread.join();
        }
    }
}

/// The scene as compiled for the current requests, with what it was compiled from.
pub(super) struct Compiled {
    /// The scene it was compiled from (hidden brushes and deformers left out).
    pub scene: Arc<Scene>,
    /// The method that draws it ([`prepare`]).
    pub method: Method,
    /// The compiled scene.
    pub compiled: CompiledScene,
}

/// The last full-resolution render, kept to recolour it when only the overlays change.
struct LastFull {
    request: RenderRequest,
    render: Render,
    elapsed: Duration,
    method: &'static str,
    hull: Option<Arc<HullMesh>>,
}

/// The frame of `render` for `job` at `downscale`, coloured for the job's overlays (and its
/// weights view, whose undeformed points go back through `stack`: the drawn deformers, `None`
/// for an undeformed view).
#[allow(clippy::too_many_arguments)]
fn frame_of(
    job: &Job,
    render: &Render,
    downscale: u32,
    elapsed: Duration,
    method: &'static str,
    hull: Option<&Arc<HullMesh>>,
    wires: &mut WireCache,
    stack: Option<&DeformerStack>,
) -> RenderedFrame {
    let pixels = (render.width as usize * render.height as usize).max(1);
    let evals: u64 = render.evals.iter().map(|&e| u64::from(e)).sum();
    // A preview is traced through the same camera at a smaller size.
    let weights = job.request.weights_view.as_ref().map(|view| (view, stack));
    let (image, mut overlay) =
        worker_image(render, &job.request.camera, job.request.overlays, weights);
    if job.request.overlays.hull {
        overlay.hull = hull.map(|h| wires.wire(h));
    }
    overlay.folds = super::overlays::fold::folds(render, job.request.scene.as_deref());
    RenderedFrame {
        request: job.id,
        image,
        downscale,
        elapsed,
        evals_per_pixel: evals as f64 / pixels as f64,
        method,
        overlay,
    }
}

fn worker_loop(jobs: &Receiver<Job>, events: &Sender<WorkerEvent>, repaint: &dyn Fn()) {
    let mut stages = SceneStages::new();
    let mut last_full: Option<LastFull> = None;
    let mut wires = WireCache::default();
    while let Ok(mut job) = jobs.recv() {
        // Only the newest request matters.
        while let Ok(newer) = jobs.try_recv() {
            job = newer;
        }
        if job.cancel.is_cancelled() {
            continue;
        }
        let start = Instant::now();
        if let Some(last) = last_full
            .as_mut()
            .filter(|l| l.request.same_trace(&job.request))
        {
            // Only the overlays changed: recolour the kept render (an undeformed scene's hull
            // is built when the hull overlay is first asked for).
            if job.request.overlays.hull
                && last.hull.is_none()
                && let SceneStages {
                    current: Some(c),
                    hulls,
                    ..
                } = &mut stages
            {
                let view = full_view(&job.request, c.method);
                last.hull = shown_hull(c, hulls, &view, true, &job.cancel);
            }
            let stack = stages.current.as_ref().and_then(deformed_stack);
            let frame = frame_of(
                &job,
                &last.render,
                1,
                last.elapsed,
                last.method,
                last.hull.as_ref(),
                &mut wires,
                stack,
            );
            last.request = job.request.clone();
            if events.send(WorkerEvent::Frame(frame)).is_err() {
                return;
            }
            repaint();
            continue;
        }
        let Some(scene) = job.request.scene.clone() else {
            let frame = background_frame(&job);
            if events.send(WorkerEvent::Frame(frame)).is_err() {
                return;
            }
            repaint();
            continue;
        };
        if let Err(message) = stages.bring_to(&scene) {
            if events
                .send(WorkerEvent::Failed {
                    request: job.id,
                    message,
                })
                .is_err()
            {
                return;
            }
            repaint();
            continue;
        }
        let SceneStages {
            current: Some(c),
            hulls,
            ..
        } = &mut stages
        else {
            continue;
        };
        for downscale in levels(job.request.width, job.request.height) {
            if job.cancel.is_cancelled() {
                break;
            }
            let view = Viewport {
                camera: job.request.camera,
                width: job.request.width,
                height: job.request.height,
                method: c.method,
                quality: Quality::preview(downscale),
            };
            // A preview may keep an undeformed hull that provably still encloses the edited
            // shape; the full-resolution frame equals a fresh render bit for bit.
            hulls.set_reuse_enclosing(downscale > 1);
            let control = RenderControl::silent().cancelled_by(&job.cancel);
            let event = match CpuTracer.trace(&c.compiled, hulls, &view, &control) {
                Ok(result) => {
                    let wanted = job.request.overlays.hull && downscale == 1;
                    let hull = shown_hull(c, hulls, &view, wanted, &job.cancel);
                    let elapsed = start.elapsed();
                    let method = c.method.name();
                    let frame = frame_of(
                        &job,
                        &result.render,
                        downscale,
                        elapsed,
                        method,
                        hull.as_ref(),
                        &mut wires,
                        deformed_stack(c),
                    );
                    if downscale == 1 {
                        last_full = Some(LastFull {
                            request: job.request.clone(),
                            render: result.render,
                            elapsed,
                            method,
                            hull,
                        });
                    }
                    WorkerEvent::Frame(frame)
                }
                Err(TraceError::Cancelled) => break,
                Err(e) => WorkerEvent::Failed {
                    request: job.id,
                    message: e.to_string(),
                },
            };
            let failed = matches!(event, WorkerEvent::Failed { .. });
            if events.send(event).is_err() {
                return;
            }
            job.first_sent.store(true, Ordering::SeqCst);
            repaint();
            // A newer request came while this image was traced: it waits for no refinement.
            if failed || job.superseded.load(Ordering::SeqCst) {
                break;
            }
        }
    }
}

/// The deformers `c` is drawn through, `None` when it is sphere-traced undeformed.
fn deformed_stack(c: &Compiled) -> Option<&DeformerStack> {
    (c.method != Method::Undeformed).then_some(&c.compiled.stack)
}

/// The full-resolution view of `request` drawn with `method`.
fn full_view(request: &RenderRequest, method: Method) -> Viewport {
    Viewport {
        camera: request.camera,
        width: request.width,
        height: request.height,
        method,
        quality: Quality::FULL,
    }
}

/// The hull the overlays show for `view` of `c`: the curved methods' deformed hull, from the
/// stages the trace just used (cached); for an undeformed scene, when `wanted` (the hull overlay
/// is on), the hull curved rays would start from, built here on the worker once per field
/// (`cancel` stops the build).
fn shown_hull(
    c: &Compiled,
    hulls: &mut HullStages,
    view: &Viewport,
    wanted: bool,
    cancel: &CancelToken,
) -> Option<Arc<HullMesh>> {
    if c.method != Method::Undeformed {
        return hulls.curved(&c.compiled, view).ok().map(|(hull, _)| hull);
    }
    wanted
        .then(|| {
            hulls
                .undeformed_curved_cancellable(&c.compiled, &|| cancel.is_cancelled())
                .ok()
        })
        .flatten()
}

/// The downscales a request is drawn at, coarse first, ending at full resolution.
pub fn levels(width: u32, height: u32) -> Vec<u32> {
    let mut levels = Vec::with_capacity(3);
    if width.max(height) >= 2 * COARSE_DOWNSCALE {
        levels.push(COARSE_DOWNSCALE);
    }
    if width.saturating_mul(height) > INTERMEDIATE_ABOVE_PIXELS {
        levels.push(2);
    }
    levels.push(1);
    levels
}

pub(super) use crate::drawn::moves_nothing;

/// What the viewport draws of `scene`: with `undeformed` when nothing is deformed (the
/// deformers dropped, so skins need no weights), else with `nlst` and the skins' weights, from
/// the cache or computed here on the worker.
pub(super) fn prepare(scene: &Scene) -> Result<(Method, Scene, Vec<SharedWeights>), String> {
    let method = crate::drawn::automatic(scene, NlstSettings::default());
    let (drawn, weights) = crate::drawn::prepare(scene, method, &mut |_| {})
        .map_err(|e| super::rig::weights::explain(&e, scene))?;
    Ok((method, drawn, weights))
}

/// The compiled scene and the hull stages built for it, brought up to each new scene: the render
/// worker's and the picker's.
pub(super) struct SceneStages {
    /// The scene as compiled for the latest request; `None` before the first or after a failure.
    pub current: Option<Compiled>,
    /// The hull stages, kept across requests (made anew when the scene's hull resolution changes).
    pub hulls: HullStages,
    hull_resolution: Option<u32>,
}

impl SceneStages {
    /// Nothing compiled yet.
    pub fn new() -> Self {
        Self {
            current: None,
            hulls: HullStages::new(CurveOptions::default()),
            hull_resolution: None,
        }
    }

    /// Brings the compiled scene to `scene` (nothing to do when it is the same scene); on an error
    /// nothing stays compiled.
    pub fn bring_to(&mut self, scene: &Arc<Scene>) -> Result<(), String> {
        let stale = self
            .current
            .as_ref()
            .is_none_or(|c| !Arc::ptr_eq(&c.scene, scene) && *c.scene != **scene);
        if !stale {
            return Ok(());
        }
        if scene.render.hull_resolution != self.hull_resolution {
            self.hull_resolution = scene.render.hull_resolution;
            self.hulls = HullStages::new(CurveOptions::for_scene(scene));
        }
        compile(&mut self.current, scene).inspect_err(|_| self.current = None)
    }
}

/// Brings `current` to `scene`: a constants-only update of the compiled scene when the method
/// stays (the instructions are kept when only numbers changed), a fresh compile otherwise.
fn compile(current: &mut Option<Compiled>, scene: &Arc<Scene>) -> Result<(), String> {
    let (method, drawn, weights) = prepare(scene)?;
    match current {
        Some(c) if c.method == method => {
            c.compiled
                .update(&drawn, &weights)
                .map_err(|e| e.to_string())?;
            c.scene = scene.clone();
        }
        _ => {
            *current = Some(Compiled {
                scene: scene.clone(),
                method,
                compiled: CompiledScene::new(&drawn, &weights).map_err(|e| e.to_string())?,
            });
        }
    }
    Ok(())
}

/// A frame of the background colour, for a view with every brush hidden.
fn background_frame(job: &Job) -> RenderedFrame {
    // The same horizon colour the tracer paints behind the shape, at 1×1: the viewport
    // stretches it over the view.
    let light = sinew_core::scene::Light::default();
    let c = light.background_horizon;
    let px = [c.x, c.y, c.z].map(sinew_core::image::linear_to_srgb8);
    RenderedFrame {
        request: job.id,
        image: eframe::egui::ColorImage::from_rgb([1, 1], &px),
        downscale: job.request.width.max(job.request.height).max(1),
        elapsed: Duration::ZERO,
        evals_per_pixel: 0.0,
        method: "none",
        overlay: FrameOverlay::default(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn request(scene: Scene, size: u32) -> RenderRequest {
        RenderRequest {
            camera: scene.camera,
            scene: Some(Arc::new(scene)),
            width: size,
            height: size,
            overlays: Overlays::default().for_worker(),
            weights_view: None,
        }
    }

    /// Collects the frames of request `id` until its full-resolution image.
    fn frames_until_full(worker: &RenderWorker, id: u64) -> Vec<RenderedFrame> {
        let mut frames = Vec::new();
        while let Some(event) = worker.recv_timeout(Duration::from_secs(60)) {
            match event {
                WorkerEvent::Frame(f) if f.request == id => {
                    let full = f.downscale == 1;
                    frames.push(f);
                    if full {
                        return frames;
                    }
                }
                WorkerEvent::Frame(_) => {}
                WorkerEvent::Failed { message, .. } => panic!("render failed: {message}"),
            }
        }
        panic!("no full-resolution frame within a minute");
    }

    #[test]
    fn a_request_comes_back_coarse_first_then_at_full_resolution() {
        let mut worker = RenderWorker::spawn(|| {});
        let id = worker.submit(request(Scene::default_scene(), 64));
        let frames = frames_until_full(&worker, id);
        let sizes: Vec<_> = frames.iter().map(|f| (f.downscale, f.image.size)).collect();
        assert_eq!(sizes, vec![(8, [8, 8]), (1, [64, 64])]);
        assert!(frames[1].evals_per_pixel > 0.0);
        assert_eq!(frames[1].method, "undeformed");
    }

    #[test]
    fn a_newer_request_supersedes_the_one_in_flight() {
        let mut worker = RenderWorker::spawn(|| {});
        // A large first request, replaced at once: its full image never arrives.
        let first = worker.submit(request(Scene::default_scene(), 512));
        let mut moved = Scene::default_scene();
        moved.camera.eye.x += 1.0;
        let second = worker.submit(request(moved, 48));
        let frames = frames_until_full(&worker, second);
        assert_eq!(frames.last().unwrap().image.size, [48, 48]);
        // Whatever of the first request was traced before the cancel, none of it is full size.
        while let Some(WorkerEvent::Frame(f)) = worker.recv_timeout(Duration::from_millis(200)) {
            assert!(
                !(f.request == first && f.downscale == 1),
                "the cancelled request finished"
            );
        }
    }

    #[test]
    fn a_continuous_drag_still_shows_previews() {
        let mut worker = RenderWorker::spawn(|| {});
        let scene = Scene::default_scene();
        let mut ids = Vec::new();
        let mut shown = Vec::new();
        // A drag: a new request every millisecond for half a second, far faster than a
        // preview traces; each must not cancel the preview before it is shown.
        let started = Instant::now();
        while started.elapsed() < Duration::from_millis(500) {
            let mut moved = scene.clone();
            moved.brushes[0].transform.translation.y += 1e-3 * ids.len() as f32;
            ids.push(worker.submit(request(moved, 400)));
            while let Some(WorkerEvent::Frame(f)) = worker.try_recv() {
                shown.push(f.request);
            }
            std::thread::sleep(Duration::from_millis(1));
        }
        let last = *ids.last().unwrap();
        while let Some(WorkerEvent::Frame(f)) = worker.recv_timeout(Duration::from_secs(30)) {
            shown.push(f.request);
            if f.request == last && f.downscale == 1 {
                break;
            }
        }
        let during: Vec<u64> = shown.iter().copied().filter(|&id| id != last).collect();
        assert!(
            !during.is_empty(),
            "no image of the {} requests of the drag was shown before its end",
            ids.len()
        );
    }

    #[test]
    fn a_deformed_scene_is_drawn_with_nlst_and_edits_update_it() {
        let path = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../assets/deformed/twisted-bar.ron"
        );
        let scene = Scene::load(std::path::Path::new(path)).unwrap();
        let mut worker = RenderWorker::spawn(|| {});
        let id = worker.submit(request(scene.clone(), 40));
        let first = frames_until_full(&worker, id).pop().unwrap();
        assert_eq!(first.method, "nlst");
        let mut edited = scene;
        edited.brushes[0].transform.translation.y += 0.3;
        let id = worker.submit(request(edited, 40));
        let second = frames_until_full(&worker, id).pop().unwrap();
        assert_ne!(first.image.pixels, second.image.pixels, "the edit shows");
    }

    #[test]
    fn an_empty_view_draws_the_background() {
        let mut worker = RenderWorker::spawn(|| {});
        let id = worker.submit(RenderRequest {
            scene: None,
            camera: Camera::default(),
            width: 32,
            height: 32,
            overlays: Overlays::default(),
            weights_view: None,
        });
        let Some(WorkerEvent::Frame(f)) = worker.recv_timeout(Duration::from_secs(10)) else {
            panic!("no frame")
        };
        assert_eq!((f.request, f.image.size), (id, [1, 1]));
    }

    #[test]
    fn levels_go_coarse_to_full() {
        assert_eq!(levels(8, 8), vec![1]);
        assert_eq!(levels(320, 240), vec![8, 1]);
        assert_eq!(levels(1000, 800), vec![8, 2, 1]);
    }
}
