//! Click to select: the brush under a pixel of the viewport.
//!
//! The pixel's ray is traced by core's [`pick_on_cpu`], the very trace that draws the pixel: the
//! straight ray for an undeformed view, the curved ray through the deformed hull for a deformed
//! one. The hit's undeformed point then says whose field decides the surface there
//! ([`brush_at`]): the top-level brush whose own field is nearest zero, and inside a group the
//! child whose field is, down to a single brush.
//!
//! An undeformed view is picked at once on the UI thread (one straight ray). A deformed view
//! needs its deformed hull, so the [`Picker`] traces it on a thread of its own, keeping the
//! compiled scene and hull stages between clicks; its answer arrives a frame or more later.

use super::brush_path::{BrushPath, brush};
use super::render_worker::{SceneStages, moves_nothing};
use eframe::egui;
use glam::Vec3;
use sinew_core::brush::{Brush, CsgOp, Shape};
use sinew_core::camera::Camera;
use sinew_core::ir::compile_brushes;
use sinew_core::live::{Quality, SurfacePick, Viewport, pick_on_cpu};
use sinew_core::scene::Scene;
use sinew_core::validate::FieldPath;
use std::collections::{BTreeSet, VecDeque};
use std::sync::Arc;
use std::sync::mpsc::{Receiver, Sender, channel};
use std::thread::JoinHandle;
use std::time::Duration;

/// What a pick is for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PickPurpose {
    /// Select the brush under the pointer; `add` (Shift) adds it to the selection.
    Select {
        /// Add to the selection instead of replacing it.
        add: bool,
    },
    /// Put the 3D cursor on the surface under the pointer.
    Cursor,
    /// Start a Kelvinlet grab at the (deformed) surface point under the pointer.
    KelvinletGrab,
}

/// One pixel to pick, and the view it is in.
#[derive(Debug, Clone)]
pub struct PickRequest {
    /// The drawn scene (hidden brushes and deformers left out).
    pub scene: Arc<Scene>,
    /// The view's camera.
    pub camera: Camera,
    /// The view's size in pixels.
    pub size: (u32, u32),
    /// The pixel.
    pub pixel: (u32, u32),
    /// What the answer is for.
    pub purpose: PickPurpose,
}

/// The surface a [`PickRequest`] found.
#[derive(Debug, Clone)]
pub struct PickAnswer {
    /// The request it answers.
    pub request: PickRequest,
    /// The surface under the pixel; `Ok(None)` on the background, `Err` when the scene could
    /// not be traced.
    pub hit: Result<Option<SurfacePick>, String>,
}

/// The surface under `request`'s pixel, traced with `stages` (brought to the request's scene).
fn trace(stages: &mut SceneStages, request: &PickRequest) -> Result<Option<SurfacePick>, String> {
    stages.bring_to(&request.scene)?;
    let SceneStages {
        current: Some(c),
        hulls,
        ..
    } = stages
    else {
        return Ok(None);
    };
    let view = Viewport {
        camera: request.camera,
        width: request.size.0,
        height: request.size.1,
        method: c.method,
        quality: Quality::FULL,
    };
    pick_on_cpu(&c.compiled, hulls, &view, request.pixel, &|| false).map_err(|e| e.to_string())
}

/// The surface under `request`'s pixel when its scene moves nothing, traced here and now; `None`
/// when the scene is deformed (ask the [`Picker`]).
pub fn pick_now(request: &PickRequest) -> Option<Result<Option<SurfacePick>, String>> {
    moves_nothing(&request.scene).then(|| trace(&mut SceneStages::new(), request))
}

/// The brush of `scene` whose own field decides the surface at undeformed `x_hat`, hidden
/// brushes left out: the top-level brush whose field is nearest zero there and, inside a group,
/// the child whose field (in the group's frame) is, down to a single brush.
pub fn brush_at(scene: &Scene, hidden: &BTreeSet<BrushPath>, x_hat: Vec3) -> Option<BrushPath> {
    let mut best = nearest(
        scene,
        hidden,
        (0..scene.brushes.len()).map(BrushPath::top),
        x_hat,
    )?;
    while let Some(Shape::Group { brushes }) = brush(scene, &best).map(|b| &b.shape) {
        let children = (0..brushes.len()).map(|i| best.child(i));
        match nearest(scene, hidden, children, x_hat) {
            Some(child) => best = child,
            None => break,
        }
    }
    Some(best)
}

/// Of `paths`, the shown one whose own field is nearest zero at `x_hat`.
fn nearest(
    scene: &Scene,
    hidden: &BTreeSet<BrushPath>,
    paths: impl Iterator<Item = BrushPath>,
    x_hat: Vec3,
) -> Option<BrushPath> {
    paths
        .filter(|path| !hidden.contains(path))
        .filter_map(|path| Some((own_distance(scene, &path, x_hat)?.abs(), path)))
        .min_by(|a, b| a.0.total_cmp(&b.0))
        .map(|(_, path)| path)
}

/// The field of the brush at `path` alone at `x_hat`, in the frames of the groups around it: the
/// brush inside copies of its groups that hold it alone (a list's first brush ignores its op).
fn own_distance(scene: &Scene, path: &BrushPath, x_hat: Vec3) -> Option<f32> {
    let indices = path.indices();
    let mut alone: Brush = brush(scene, path)?.clone();
    for depth in (1..indices.len()).rev() {
        let group_path = BrushPath::top(indices[0]);
        let group_path = indices[1..depth]
            .iter()
            .fold(group_path, |p, &i| p.child(i));
        let mut group = brush(scene, &group_path)?.clone();
        group.shape = Shape::Group {
            brushes: vec![alone],
        };
        group.op = CsgOp::Union;
        alone = group;
    }
    let program = compile_brushes(std::slice::from_ref(&alone), &FieldPath::root()).ok()?;
    Some(program.distance(x_hat))
}

/// The thread that picks deformed views, and the channels to it.
pub struct Picker {
    jobs: Option<Sender<PickRequest>>,
    answers: Receiver<PickAnswer>,
    /// Answers taken off the channel by [`Picker::wait`], not yet handed out.
    ready: VecDeque<PickAnswer>,
    /// Requests sent whose answers have not been taken off the channel.
    pending: usize,
    thread: Option<JoinHandle<()>>,
}

impl std::fmt::Debug for Picker {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Picker")
            .field("pending", &self.pending)
            .finish_non_exhaustive()
    }
}

impl Picker {
    /// Starts the thread; `repaint` is called from it after each answer.
    pub fn spawn(repaint: impl Fn() + Send + 'static) -> Self {
        let (jobs, job_rx) = channel::<PickRequest>();
        let (answer_tx, answers) = channel();
        let thread = std::thread::Builder::new()
            .name("sinew viewport pick".into())
            .spawn(move || {
                let mut stages = SceneStages::new();
                while let Ok(request) = job_rx.recv() {
                    let hit = trace(&mut stages, &request);
                    if answer_tx.send(PickAnswer { request, hit }).is_err() {
                        return;
                    }
                    repaint();
                }
            })
            .expect("the OS can start a thread");
        Self {
            jobs: Some(jobs),
            answers,
            ready: VecDeque::new(),
            pending: 0,
            thread: Some(thread),
        }
    }

    /// Asks for `request` to be picked; the answer comes through [`Picker::try_recv`].
    pub fn submit(&mut self, request: PickRequest) {
        if let Some(jobs) = &self.jobs
            && jobs.send(request).is_ok()
        {
            self.pending += 1;
        }
    }

    /// Whether a request has not been answered yet.
    pub fn is_busy(&self) -> bool {
        self.pending > 0
    }

    /// The next answer, if one is waiting.
    pub fn try_recv(&mut self) -> Option<PickAnswer> {
        if let Some(answer) = self.ready.pop_front() {
            return Some(answer);
        }
        let answer = self.answers.try_recv().ok()?;
        self.pending = self.pending.saturating_sub(1);
        Some(answer)
    }

    /// Waits until every request sent has its answer (kept for [`Picker::try_recv`]), at most
    /// `timeout`; whether they all came. For tests and benches, never the UI thread.
    pub fn wait(&mut self, timeout: Duration) -> bool {
        let deadline = std::time::Instant::now() + timeout;
        while self.pending > 0 {
            let left = deadline.saturating_duration_since(std::time::Instant::now());
            match self.answers.recv_timeout(left) {
                Ok(answer) => {
                    self.pending -= 1;
                    self.ready.push_back(answer);
                }
                Err(_) => return false,
            }
        }
        true
    }
}

impl Drop for Picker {
    fn drop(&mut self) {
        // Closing the job channel ends the loop after the pick in hand.
        self.jobs = None;
        if let Some(thread) = self.thread.take() {
            let _ = thread.join();
        }
    }
}

/// The selection change a pick for `purpose` asks for: the brush at the hit, added with Shift;
/// the background clears the selection, or keeps it with Shift.
pub fn selection_action(
    scene: &Scene,
    hidden: &BTreeSet<BrushPath>,
    hit: Option<&SurfacePick>,
    add: bool,
) -> Option<super::actions::Action> {
    use super::actions::Action;
    let picked = hit
        .and_then(|h| h.undeformed)
        .and_then(|x_hat| brush_at(scene, hidden, x_hat));
    match picked {
        Some(path) if add => Some(Action::ToggleSelected(path)),
        None if add => None,
        picked => Some(Action::Select(picked)),
    }
}

/// The pixel of a `size` view drawn in `rect` (at `ppp` pixels per point) under the pointer at
/// `pos`.
pub fn pixel_at(pos: egui::Pos2, rect: egui::Rect, ppp: f32, (w, h): (u32, u32)) -> (u32, u32) {
    let px = (pos - rect.min) * ppp;
    (
        (px.x.max(0.0) as u32).min(w.saturating_sub(1)),
        (px.y.max(0.0) as u32).min(h.saturating_sub(1)),
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use sinew_core::brush::Brush;
    use sinew_core::deform::{Deformer, Kelvinlet, KelvinletBrush};

    /// Two balls side by side, seen from the front.
    fn two_balls() -> (Scene, Camera) {
        let mut scene = Scene::default_scene();
        scene.deformers.clear();
        scene.deformed_brushes.clear();
        scene.brushes = vec![
            Brush::new(Shape::Sphere { radius: 0.5 }).at(Vec3::new(-1.0, 0.0, 0.0)),
            Brush::new(Shape::Sphere { radius: 0.5 }).at(Vec3::new(1.0, 0.0, 0.0)),
        ];
        let camera = Camera {
            eye: Vec3::new(0.0, 0.0, 5.0),
            target: Vec3::ZERO,
            up: Vec3::Y,
            fov_y: 40.0,
        };
        (scene, camera)
    }

    const SIZE: (u32, u32) = (200, 100);

    fn request(scene: &Scene, camera: Camera, pixel: (u32, u32)) -> PickRequest {
        PickRequest {
            scene: Arc::new(scene.clone()),
            camera,
            size: SIZE,
            pixel,
            purpose: PickPurpose::Select { add: false },
        }
    }

    /// The brush an undeformed view shows at `pixel`.
    fn pick(
        scene: &Scene,
        hidden: &BTreeSet<BrushPath>,
        camera: Camera,
        pixel: (u32, u32),
    ) -> Option<BrushPath> {
        let drawn = super::super::brush_path::visible_scene(scene, hidden)?;
        let hit = pick_now(&request(&drawn, camera, pixel))
            .expect("undeformed")
            .unwrap()?;
        brush_at(scene, hidden, hit.undeformed?)
    }

    #[test]
    fn a_click_picks_the_ball_under_it_and_nothing_on_the_background() {
        let (scene, camera) = two_balls();
        let none = BTreeSet::new();
        // The balls' centres project to columns 72.5 and 127.5 of the middle row: x = ±1 at
        // distance 5 with a half-width of 5·tan 20°·2 = 3.64.
        assert_eq!(
            pick(&scene, &none, camera, (73, 50)),
            Some(BrushPath::top(0))
        );
        assert_eq!(
            pick(&scene, &none, camera, (127, 50)),
            Some(BrushPath::top(1))
        );
        assert_eq!(pick(&scene, &none, camera, (100, 5)), None, "sky");
    }

    #[test]
    fn a_hidden_brush_is_seen_through() {
        let (mut scene, camera) = two_balls();
        // A third ball in front of the left one; column 65 sees it (x = -0.89 at distance 3.5)
        // and, behind it, the left ball (x = -1.27 at distance 5).
        scene
            .brushes
            .push(Brush::new(Shape::Sphere { radius: 0.3 }).at(Vec3::new(-1.0, 0.0, 1.5)));
        let shown = BTreeSet::new();
        assert_eq!(
            pick(&scene, &shown, camera, (65, 50)),
            Some(BrushPath::top(2))
        );
        let hidden: BTreeSet<_> = [BrushPath::top(2)].into();
        assert_eq!(
            pick(&scene, &hidden, camera, (65, 50)),
            Some(BrushPath::top(0))
        );
    }

    #[test]
    fn a_click_inside_a_group_picks_the_child_under_it_in_the_groups_frame() {
        let (mut scene, camera) = two_balls();
        // The balls grouped, the group moved up by 0.5 and scaled by 0.8: the picked child is
        // the one whose surface is under the pointer in the world, not in the group's frame.
        let balls = std::mem::take(&mut scene.brushes);
        let mut group = Brush::new(Shape::Group { brushes: balls }).at(Vec3::new(0.0, 0.5, 0.0));
        group.transform.scale = 0.8;
        scene.brushes = vec![
            group,
            Brush::new(Shape::Sphere { radius: 0.3 }).at(Vec3::new(0.0, -1.0, 0.0)),
        ];
        let none = BTreeSet::new();
        // The right ball's centre, (0.8, 0.5, 0), is at column 122, row 36.
        assert_eq!(
            pick(&scene, &none, camera, (122, 37)),
            Some(BrushPath::top(0).child(1))
        );
        assert_eq!(
            pick(&scene, &none, camera, (78, 37)),
            Some(BrushPath::top(0).child(0))
        );
        // The small ball at (0, -1, 0): row 50 + 1 / 3.64 · 100 ≈ 77.
        assert_eq!(
            pick(&scene, &none, camera, (100, 77)),
            Some(BrushPath::top(1))
        );
        // Straight down the middle, between the grouped balls: nothing.
        assert_eq!(pick(&scene, &none, camera, (100, 36)), None);
    }

    #[test]
    fn a_deformed_view_is_picked_along_the_curved_ray_on_the_picker_thread() {
        let (mut scene, camera) = two_balls();
        // A broad Kelvinlet grab lifts the left ball by 0.6 at its centre (its top by about
        // half that); the straight ray through the undeformed field would see the ball where
        // it was, below.
        scene.deformers = vec![Deformer::Kelvinlet(Kelvinlet {
            centre: Vec3::new(-1.0, 0.0, 0.0),
            brush: KelvinletBrush::Grab {
                displacement: Vec3::new(0.0, 0.6, 0.0),
            },
            radius: 1.5,
            ..Kelvinlet::default()
        })];
        assert!(
            pick_now(&request(&scene, camera, (73, 50))).is_none(),
            "deformed"
        );
        let mut picker = Picker::spawn(|| {});
        let none = BTreeSet::new();
        let mut ask = |pixel| {
            picker.submit(request(&scene, camera, pixel));
            assert!(picker.is_busy());
            assert!(picker.wait(Duration::from_secs(60)), "an answer");
            assert!(!picker.is_busy());
            let answer = picker.try_recv().unwrap();
            assert_eq!(answer.request.pixel, pixel);
            answer.hit.unwrap()
        };
        // Row 28 looks at y ≈ 1.82 · (50 − 28) / 50 = 0.8 by the left ball: above its top at
        // rest (0.5, row 36), on it once lifted.
        let straight = trace(
            &mut SceneStages::new(),
            &request(
                &Scene {
                    deformers: Vec::new(),
                    ..scene.clone()
                },
                camera,
                (73, 28),
            ),
        );
        assert_eq!(straight, Ok(None), "the ball at rest is below row 28");
        let lifted = ask((73, 28)).expect("the lifted ball");
        assert!(lifted.point.y > 0.6, "{lifted:?}");
        let x_hat = lifted.undeformed.unwrap();
        assert!(
            x_hat.y <= 0.51,
            "the undeformed point is on the ball at rest: {x_hat}"
        );
        assert_eq!(brush_at(&scene, &none, x_hat), Some(BrushPath::top(0)));
        // The right ball is barely moved.
        let right = ask((127, 50)).expect("the right ball");
        assert_eq!(
            brush_at(&scene, &none, right.undeformed.unwrap()),
            Some(BrushPath::top(1))
        );
        // Above the lifted ball: sky.
        assert_eq!(ask((73, 2)), None);
    }
}
