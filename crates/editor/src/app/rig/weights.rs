//! The rigged skin's bounded biharmonic weights, computed when the panel asks: on a thread of
//! its own with progress and a Cancel button, never on the UI thread.
//!
//! The weights are a runtime resource (never saved in the scene: scenes hold only what a person
//! authored). They are computed by core's [`compute_skin_weights`] over the drawn scene and
//! stored in the weight cache, where the renderers' [`scene_weights`] finds them under the same
//! key: the weights view shows the very field the skin deforms with. A change of the shape, the
//! rest skeleton or the grid resolution makes them stale (their key no longer matches).
//!
//! [`scene_weights`]: sinew_core::rig::scene_weights

use super::skeleton;
use crate::app::editor_state::EditorState;
use crate::app::overlays::WeightsView;
use sinew_core::deform::{Deformer, GridWeights};
use sinew_core::id::DeformerId;
use sinew_core::rig::{
    BbwError, RigError, SkinWeights, compute_skin_weights, default_cache_dir, weights_key,
};
use sinew_core::scene::Scene;
use sinew_core::trace::CancelToken;
use std::sync::Arc;
use std::sync::atomic::{AtomicU32, Ordering};
use std::sync::mpsc::{Receiver, channel};
use std::time::{Duration, Instant};

/// A computation in flight.
struct Job {
    skin: DeformerId,
    cancel: CancelToken,
    /// The fraction done, as `f32` bits.
    progress: Arc<AtomicU32>,
    started: Instant,
    /// The scene as it was computed for (for the error's joint names and resolution).
    scene_then: Scene,
    result: Receiver<Result<SkinWeights, RigError>>,
}

/// Weights that were computed.
#[derive(Debug, Clone)]
pub struct Computed {
    /// The skin they belong to.
    pub skin: DeformerId,
    /// Their cache key ([`weights_key`]): they are current while the scene's key is the same.
    pub key: u128,
    /// The field.
    pub weights: Arc<GridWeights>,
    /// How long the computation took.
    pub elapsed: Duration,
}

/// The weights runtime: the computation in flight, the last result, the last error, and
/// whether the weights view is on.
#[derive(Default)]
pub struct Weights {
    job: Option<Job>,
    computed: Option<Computed>,
    /// The last computation's error, summarised with what to do about it.
    error: Option<String>,
    /// Whether a cancel ended the last computation.
    cancelled: bool,
    /// A cancelled computation whose thread has not answered yet.
    stopping: Option<Job>,
    /// Whether the last cancelled thread answered that it stopped (rather than finished).
    stop_confirmed: bool,
    /// Colour the surface by the selected bone's weight.
    pub show: bool,
    /// The drawn scene's weight inputs and key, last computed (the key needs a compile).
    key_memo: Option<(Scene, u128)>,
}

impl std::fmt::Debug for Weights {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Weights")
            .field("running", &self.job.is_some())
            .field("computed", &self.computed.as_ref().map(|c| c.key))
            .field("error", &self.error)
            .finish_non_exhaustive()
    }
}

/// What the panel shows of the weights.
#[derive(Debug, Clone, PartialEq)]
pub enum Status {
    /// Nothing computed for this skin.
    None,
    /// Computing: the fraction done.
    Running(f32),
    /// Computed and current.
    Current,
    /// Computed for an earlier shape, skeleton or resolution.
    Stale,
    /// The last computation was cancelled.
    Cancelled,
    /// The last computation failed: what to do about it.
    Failed(String),
}

impl Weights {
    /// Starts computing the weights of skin `id` over the drawn scene (a running computation is
    /// cancelled first).
    pub fn start(&mut self, scene: &Scene, state: &EditorState, id: DeformerId) {
        self.cancel();
        let Some(drawn) = state.drawn_scene(scene) else {
            self.error = Some("every brush is hidden: there is no shape to weigh".to_owned());
            return;
        };
        let Some((index, _)) = skeleton::skin(&drawn, id) else {
            return;
        };
        let scene_then = drawn.clone();
        let cancel = CancelToken::new();
        let progress = Arc::new(AtomicU32::new(0));
        let (tx, result) = channel();
        let (token, fraction) = (cancel.clone(), Arc::clone(&progress));
        std::thread::Builder::new()
            .name("sinew weights".into())
            .spawn(move || {
                let cache = default_cache_dir();
                let mut report = |f: f32| fraction.store(f.to_bits(), Ordering::Relaxed);
                let stop = || token.is_cancelled();
                let computed =
                    compute_skin_weights(&drawn, index, cache.as_deref(), &mut report, &stop);
                // The receiver is gone only when the editor dropped the job: nothing to tell.
                let _ = tx.send(computed);
            })
            .expect("the OS can start a thread");
        self.error = None;
        self.cancelled = false;
        self.job = Some(Job {
            skin: id,
            cancel,
            progress,
            started: Instant::now(),
            scene_then,
            result,
        });
    }

    /// Stops the computation in flight (its thread ends within one solver iteration).
    pub fn cancel(&mut self) {
        if let Some(job) = self.job.take() {
            job.cancel.cancel();
            self.cancelled = true;
            self.stop_confirmed = false;
            self.stopping = Some(job);
        }
    }

    /// Whether the last cancelled computation's thread has answered that it stopped before
    /// finishing (it answers within one solver iteration of the cancel).
    pub fn stop_confirmed(&self) -> bool {
        self.stop_confirmed
    }

    /// Takes the finished computation's result, if one came; whether anything changed.
    pub fn poll(&mut self) -> bool {
        if let Some(stopping) = &self.stopping
            && let Ok(answer) = stopping.result.try_recv()
        {
            self.stop_confirmed = matches!(
                answer,
                Err(RigError::Weights {
                    error: BbwError::Cancelled,
                    ..
                })
            );
            self.stopping = None;
        }
        let Some(job) = &self.job else { return false };
        let Ok(result) = job.result.try_recv() else {
            return false;
        };
        let job = self.job.take().expect("a job is in flight");
        match result {
            Ok(done) => {
                self.computed = Some(Computed {
                    skin: job.skin,
                    key: done.key,
                    weights: done.weights,
                    elapsed: job.started.elapsed(),
                });
                self.error = None;
            }
            Err(RigError::Weights {
                error: BbwError::Cancelled,
                ..
            }) => self.cancelled = true,
            Err(e) => self.error = Some(explain(&e, &job.scene_then)),
        }
        true
    }

    /// Whether a computation is in flight (or a cancelled one has not answered yet).
    pub fn is_running(&self) -> bool {
        self.job.is_some() || self.stopping.is_some()
    }

    /// The weights computed last, current or not.
    pub fn computed(&self) -> Option<&Computed> {
        self.computed.as_ref()
    }

    /// Where skin `id`'s weights stand in the drawn scene (a finished computation taken first).
    pub fn status(&mut self, scene: &Scene, state: &EditorState, id: DeformerId) -> Status {
        self.poll();
        if let Some(job) = self.job.as_ref().filter(|j| j.skin == id) {
            return Status::Running(f32::from_bits(job.progress.load(Ordering::Relaxed)));
        }
        if let Some(error) = &self.error {
            return Status::Failed(error.clone());
        }
        if self.cancelled {
            return Status::Cancelled;
        }
        let Some(computed) = self.computed.as_ref().filter(|c| c.skin == id) else {
            return Status::None;
        };
        let key = computed.key;
        match self.key_now(scene, state, id) {
            Some(now) if now == key => Status::Current,
            _ => Status::Stale,
        }
    }

    /// The weights view the viewport draws: skin `id`'s current weights, for the one selected
    /// joint, while the view is on.
    pub fn view(&mut self, scene: &Scene, state: &EditorState) -> Option<WeightsView> {
        // The diagnostic images replace the shading; they win over the view.
        let overlays = state.persisted.overlays;
        let diagnostic = overlays.heatmap || overlays.termination;
        let id = state.rig_mode.skin().filter(|_| self.show && !diagnostic)?;
        if self.status(scene, state, id) != Status::Current {
            return None;
        }
        let (_, skin) = skeleton::skin(scene, id)?;
        let mut selected = state.selected_joints.iter();
        let (Some(joint), None) = (selected.next(), selected.next()) else {
            return None;
        };
        let joint = skin.joints.iter().position(|j| j.id == *joint)?;
        let weights = Arc::clone(&self.computed.as_ref()?.weights);
        Some(WeightsView { weights, joint })
    }

    /// The cache key skin `id`'s weights would have in the drawn scene now.
    fn key_now(&mut self, scene: &Scene, state: &EditorState, id: DeformerId) -> Option<u128> {
        let mut drawn = state.drawn_scene(scene)?;
        // Only the shape and the rest skeleton decide the weights: forget the rest, so posing
        // or renaming does not compile the scene again.
        drawn.deformers.retain(|d| d.id() == id);
        for d in &mut drawn.deformers {
            if let Deformer::Skin(skin) = d {
                skin.clips.clear();
                for joint in &mut skin.joints {
                    joint.posed = joint.rest;
                    joint.name.clear();
                }
            }
        }
        if let Some((inputs, key)) = &self.key_memo
            && *inputs == drawn
        {
            return Some(*key);
        }
        let (_, skin) = skeleton::skin(&drawn, id)?;
        let program = drawn.compile().ok()?;
        let key = weights_key(&program, skin, &skin.weights.bbw());
        self.key_memo = Some((drawn, key));
        Some(key)
    }
}

/// What went wrong computing the weights of a skin of `scene`, said once, with what to do
/// about it.
pub fn explain(error: &RigError, scene: &Scene) -> String {
    let RigError::Weights {
        error: source,
        index,
    } = error
    else {
        return error.to_string();
    };
    let resolution = match scene.deformers.get(*index) {
        Some(Deformer::Skin(skin)) => skin.weights.resolution,
        _ => sinew_core::rig::WeightSettings::default().resolution,
    };
    match source {
        BbwError::NoHandle { name, .. } => format!(
            "joint \"{name}\" is outside the shape: no node of the weight grid ({resolution} \
             cells) lies inside the shape near its bone. Move the joint inside the shape, or \
             raise the grid resolution."
        ),
        BbwError::EmptyShape => format!(
            "no node of the weight grid ({resolution} cells) lies inside the shape: raise the \
             grid resolution."
        ),
        BbwError::UnriggedRegion { at, .. } => format!(
            "the part of the shape near ({:.2}, {:.2}, {:.2}) has no bone in it: add a joint \
             there, or join that part to the rest of the shape.",
            at.x, at.y, at.z
        ),
        other => format!("the weights could not be computed: {other}"),
    }
}
