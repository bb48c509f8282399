//! The hull stages of the curved-ray and volume methods, each cached under the key of what it
//! depends on.
//!
//! | stage | depends on | rebuilt by |
//! | --- | --- | --- |
//! | undeformed hull | the field and the hull settings ([`super::StageKeys::undeformed`]) | a brush edit |
//! | deformed hull | the undeformed hull and the deformers ([`super::StageKeys::deformers`]) | a deformer edit, a pose |
//! | hull for the view | the deformed hull, the camera and the traced size | a camera move (only while subdivision is on) |
//!
//! Each stage holds the key it was built for; asking for a stage whose key is unchanged returns
//! the cached hull. [`HullBuilds`] counts the builds that really ran.
//!
//! With [`CurveOptions::auto_hull_resolution`], the undeformed hull's resolution is chosen from
//! the deformed base hull ([`crate::hull::enclosure_ratio`]), again whenever the field or the
//! deformers change; the base hull is kept beside a finer chosen one (`docs/hull.md`).

use super::background::HullJob;
use super::compiled::{CompiledScene, key_of};
use super::reuse::field_change_bound;
use super::viewport::Viewport;
use crate::bounds::Aabb;
use crate::camera::Camera;
use crate::hull::{
    Cancelled, HullError, HullMesh, HullSettings, enclosure_ratio, resolution_for_ratio,
};
use crate::ir::Program;
use crate::scene::Scene;
use crate::trace::method::{
    CurveOptions, subdivide_for_view, undeformed_curved_hull, undeformed_volume_hull,
};
use crate::trace::volume::VolumeSettings;
use std::hash::{Hash, Hasher};
use std::sync::Arc;

/// How many times each hull stage was really built (not served from the cache).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct HullBuilds {
    /// Undeformed hulls extracted from the field (curved and volume).
    pub undeformed: u32,
    /// Hulls deformed by the deformer stack.
    pub deformed: u32,
    /// Of the undeformed hulls, those built on a background thread
    /// ([`HullStages::curved_in_background`]).
    pub in_background: u32,
    /// Deformed hulls subdivided for a view.
    pub subdivided: u32,
    /// Base hulls deformed on the CPU to measure them for the automatic resolution choice
    /// ([`CurveOptions::auto_hull_resolution`]); not drawn.
    pub measured: u32,
}

/// One cached stage: the key it was built for and the hull.
#[derive(Debug, Clone)]
struct Stage {
    key: u64,
    hull: Arc<HullMesh>,
}

/// What the cached undeformed curved hull was built from: what [`field_change_bound`] compares
/// a later field with, while reuse is on.
#[derive(Debug, Clone)]
struct BuiltFrom {
    brushes: Vec<crate::brush::Brush>,
    bounds: Aabb,
    lipschitz: f32,
    /// The offset's slack over the Lipschitz step, δ · margin / (1 + margin).
    slack: f32,
}

/// An automatic hull resolution and what it was chosen for.
#[derive(Debug, Clone, Copy)]
struct Choice {
    /// The stage key of the base hull it measured (the field and the base settings).
    base_key: u64,
    /// That key with the deformers'.
    key: u64,
    resolution: u32,
}

/// The cached hull stages of one scene being edited and viewed.
#[derive(Debug)]
pub struct HullStages {
    curve: CurveOptions,
    undeformed: Option<Stage>,
    deformed: Option<Stage>,
    for_view: Option<Stage>,
    volume_undeformed: Option<Stage>,
    volume_deformed: Option<Stage>,
    builds: HullBuilds,
    built_from: Option<BuiltFrom>,
    reuse_enclosing: bool,
    reuses: u32,
    /// The undeformed curved hull being built in the background, if any.
    job: Option<HullJob>,
    /// The undeformed curved hull at the starting resolution, kept for the automatic choice
    /// ([`CurveOptions::auto_hull_resolution`]) while a finer one is drawn.
    base: Option<Stage>,
    /// The automatic choice and what it was made for.
    chosen: Option<Choice>,
}

impl HullStages {
    /// Empty stages that build hulls with `curve`.
    pub fn new(curve: CurveOptions) -> Self {
        Self {
            curve,
            undeformed: None,
            deformed: None,
            for_view: None,
            volume_undeformed: None,
            volume_deformed: None,
            builds: HullBuilds::default(),
            built_from: None,
            reuse_enclosing: false,
            reuses: 0,
            job: None,
            base: None,
            chosen: None,
        }
    }

    /// Whether a brush edit may keep the undeformed curved hull while it provably still
    /// encloses the new shape (see [`field_change_bound`]): on during a drag, where a frame
    /// must come fast; off (the default) for frames that must equal a fresh render bit for bit.
    /// Turning it off makes the next frame rebuild a hull that was kept.
    pub fn set_reuse_enclosing(&mut self, on: bool) {
        self.reuse_enclosing = on;
    }

    /// How many frames kept an undeformed hull for a changed field because it still encloses
    /// the new shape.
    pub fn reuses(&self) -> u32 {
        self.reuses
    }

    /// How many builds of each stage ran so far.
    pub fn builds(&self) -> HullBuilds {
        self.builds
    }

    /// The deformed hull the curved-ray methods start from for `view`, subdivided for it where
    /// its linearization error shows, and its triangle count before subdivision. Only the stages
    /// whose keys changed since the last call are rebuilt.
    pub fn curved(
        &mut self,
        scene: &CompiledScene,
        view: &Viewport,
    ) -> Result<(Arc<HullMesh>, u64), HullError> {
        self.curved_cancellable(scene, view, &|| false)
    }

    /// [`HullStages::curved`], giving up with [`HullError::Cancelled`] soon after `cancelled`
    /// says so while the undeformed hull is built (a cancelled build caches nothing).
    pub fn curved_cancellable(
        &mut self,
        scene: &CompiledScene,
        view: &Viewport,
        cancelled: Cancelled<'_>,
    ) -> Result<(Arc<HullMesh>, u64), HullError> {
        let undeformed = self.undeformed_curved_stage(scene, cancelled)?;
        self.curved_from(undeformed, scene, view)
    }

    /// [`HullStages::curved`] without waiting for an undeformed hull: when none is cached (or
    /// kept while it still encloses the shape), one is built on a background thread and this
    /// returns `Ok(None)` at once; a later call returns the hull once the build has finished.
    /// Deforming and subdividing run here (milliseconds). For a caller that must not wait: a
    /// paint callback on the UI thread, or a drag whose kept hull stopped enclosing the shape.
    ///
    /// A build for an older field is cancelled when a newer field asks, except while
    /// [`HullStages::set_reuse_enclosing`] is on: then it finishes, and serves the newer field
    /// if it provably encloses it (during a drag the field changes every frame, and a build
    /// restarted each frame would never finish).
    pub fn curved_in_background(
        &mut self,
        scene: &CompiledScene,
        view: &Viewport,
    ) -> Result<Option<(Arc<HullMesh>, u64)>, HullError> {
        match self.undeformed_curved_stage_in_background(scene)? {
            Some(undeformed) => self.curved_from(undeformed, scene, view).map(Some),
            None => Ok(None),
        }
    }

    /// The undeformed hull of [`HullStages::curved_in_background`], not deformed (as
    /// [`HullStages::undeformed_curved_cancellable`] gives it): cached, kept, or built on a
    /// background thread (`Ok(None)` until it is).
    pub fn undeformed_curved_in_background(
        &mut self,
        scene: &CompiledScene,
    ) -> Result<Option<Arc<HullMesh>>, HullError> {
        Ok(self
            .undeformed_curved_stage_in_background(scene)?
            .map(|stage| stage.hull))
    }

    fn undeformed_curved_stage_in_background(
        &mut self,
        scene: &CompiledScene,
    ) -> Result<Option<Stage>, HullError> {
        // Never waits: without a base hull yet, the automatic choice starts at the base
        // resolution, and is made once the base hull, built in the background, is in.
        let mut settings = self.settings_for(scene, None)?;
        // A finished build installs first, so the cache check below can use it.
        if let Some(job) = &self.job
            && (job.key() == self.undeformed_key(scene, &settings) || self.reuse_enclosing)
            && let Some(result) = job.take()
        {
            let job = self.job.take().expect("checked above");
            let (built_scene, program) = &*job.source;
            self.builds.in_background += 1;
            self.install_undeformed(job.key(), result?, built_scene, program);
            settings = self.settings_for(scene, None)?;
        }
        let (key, ready) = self.undeformed_curved_ready(scene, &settings);
        if ready.is_some() {
            return Ok(ready);
        }
        let keep_running = self
            .job
            .as_ref()
            .is_some_and(|job| job.key() == key || self.reuse_enclosing);
        if !keep_running {
            self.job = Some(HullJob::start(key, &scene.scene, &scene.program, settings));
        }
        Ok(None)
    }

    /// Whether an undeformed hull is being built in the background.
    pub fn building_in_background(&self) -> bool {
        self.job.is_some()
    }

    /// The curved hull stages after the undeformed one: deformed, then subdivided for `view`.
    fn curved_from(
        &mut self,
        undeformed: Stage,
        scene: &CompiledScene,
        view: &Viewport,
    ) -> Result<(Arc<HullMesh>, u64), HullError> {
        let curve = &self.curve;
        let (deformed_key, deformed) =
            deformed_stage(&mut self.deformed, &mut self.builds, scene, &undeformed);
        let before = deformed.hull.triangle_count() as u64;
        if !curve.subdivides() {
            return Ok((deformed.hull, before));
        }
        let (w, h) = view.traced_size();
        let view_key = key_of(|hasher| {
            deformed_key.hash(hasher);
            hash_camera(&view.camera, hasher);
            (
                w,
                h,
                curve.subdivision_px.to_bits(),
                curve.subdivision_levels,
            )
                .hash(hasher);
        });
        let for_view = cached(&mut self.for_view, view_key, || {
            self.builds.subdivided += 1;
            subdivide_for_view(&deformed.hull, &scene.stack, &view.camera, (w, h), curve)
        })?;
        Ok((for_view.hull, before))
    }

    /// Whether the hull for a view is subdivided (camera-dependent subdivision is on): then
    /// only [`HullStages::curved`] gives the hull to draw; otherwise the undeformed hull
    /// deformed vertex by vertex is that hull, and a renderer may deform it itself.
    pub fn subdivides(&self) -> bool {
        self.curve.subdivides()
    }

    /// The undeformed curved hull — built, cached or kept while it still encloses the shape,
    /// as [`HullStages::curved`] would — without deforming it: for a renderer that deforms the
    /// vertices itself (the GPU). Its `deformed` vertices equal its undeformed ones.
    pub fn undeformed_curved_cancellable(
        &mut self,
        scene: &CompiledScene,
        cancelled: Cancelled<'_>,
    ) -> Result<Arc<HullMesh>, HullError> {
        Ok(self.undeformed_curved_stage(scene, cancelled)?.hull)
    }

    fn undeformed_curved_stage(
        &mut self,
        scene: &CompiledScene,
        cancelled: Cancelled<'_>,
    ) -> Result<Stage, HullError> {
        let settings = self.settings_for(scene, Some(cancelled))?;
        let (key, ready) = self.undeformed_curved_ready(scene, &settings);
        if let Some(stage) = ready {
            return Ok(stage);
        }
        let hull = undeformed_curved_hull(&scene.scene, &scene.program, &settings, cancelled)?;
        // A background build for an older field is of no use any more.
        self.job = None;
        Ok(self.install_undeformed(key, hull, &scene.scene, &scene.program))
    }

    /// The stage key of `scene`'s undeformed curved hull built with `settings`.
    fn undeformed_key(&self, scene: &CompiledScene, settings: &HullSettings) -> u64 {
        key_of(|h| {
            scene.keys.undeformed.hash(h);
            hash_hull_settings(settings, h);
        })
    }

    /// `scene`'s undeformed curved hull key for `settings`, and the cached stage that serves it:
    /// built for that key, or kept because it provably still encloses the shape (counted in
    /// `reuses`).
    fn undeformed_curved_ready(
        &mut self,
        scene: &CompiledScene,
        settings: &HullSettings,
    ) -> (u64, Option<Stage>) {
        let key = self.undeformed_key(scene, settings);
        if self.undeformed.as_ref().is_none_or(|s| s.key != key)
            && let Some(base) = self.base.as_ref().filter(|s| s.key == key)
        {
            // The choice came back to the base resolution: its hull is at hand.
            self.undeformed = Some(base.clone());
        }
        let kept = self.reuse_enclosing
            && self.undeformed.as_ref().is_some_and(|s| s.key != key)
            && self.still_encloses(scene);
        self.reuses += u32::from(kept);
        let ready = self
            .undeformed
            .as_ref()
            .filter(|stage| stage.key == key || kept)
            .cloned();
        (key, ready)
    }

    /// The hull settings `scene`'s undeformed curved hull is built with: the options' own, or,
    /// with [`CurveOptions::auto_hull_resolution`] and deformers, the resolution the deformed
    /// base hull needs to keep its gap to the shape ([`resolution_for_ratio`]). The base hull is
    /// built here when `wait` allows (and cached); otherwise, until it is at hand, the base
    /// settings. A hull kept during a drag keeps its resolution (no check per frame), and so
    /// does a caller that must not wait while only the deformers change (a paint callback
    /// during a deformer drag measures nothing; a waiting caller chooses again).
    fn settings_for(
        &mut self,
        scene: &CompiledScene,
        wait: Option<Cancelled<'_>>,
    ) -> Result<HullSettings, HullError> {
        let base = self.curve.hull;
        if !self.curve.auto_hull_resolution || scene.stack.is_empty() {
            return Ok(base);
        }
        let with = |resolution| HullSettings { resolution, ..base };
        let base_key = self.undeformed_key(scene, &base);
        let choice_key = key_of(|h| (base_key, scene.keys.deformers).hash(h));
        if let Some(choice) = self.chosen
            && (choice.key == choice_key
                || wait.is_none() && choice.base_key == base_key
                || self.reuse_enclosing && self.still_encloses(scene))
        {
            return Ok(with(choice.resolution));
        }
        let at_hand = [&self.undeformed, &self.base]
            .into_iter()
            .flatten()
            .find(|s| s.key == base_key)
            .cloned();
        let base_stage = match (at_hand, wait) {
            (Some(stage), _) => stage,
            (None, Some(cancelled)) => {
                let hull = undeformed_curved_hull(&scene.scene, &scene.program, &base, cancelled)?;
                self.builds.undeformed += 1;
                Stage {
                    key: base_key,
                    hull: Arc::new(hull),
                }
            }
            (None, None) => return Ok(base),
        };
        let mut deformed = (*base_stage.hull).clone();
        deformed.deform(&scene.stack);
        self.builds.measured += 1;
        let resolution =
            resolution_for_ratio(base.resolution, enclosure_ratio(&deformed, &scene.stack));
        self.base = Some(base_stage);
        self.chosen = Some(Choice {
            base_key,
            key: choice_key,
            resolution,
        });
        Ok(with(resolution))
    }

    /// Caches `hull`, built for `key` from `scene` compiled to `program`, as the undeformed
    /// curved stage, with what reuse compares later fields against.
    fn install_undeformed(
        &mut self,
        key: u64,
        hull: HullMesh,
        scene: &Scene,
        program: &Program,
    ) -> Stage {
        self.builds.undeformed += 1;
        let margin = self.curve.hull.margin;
        self.built_from = scene.deformed_brushes.is_empty().then(|| BuiltFrom {
            brushes: scene.brushes.clone(),
            bounds: program.bounds,
            lipschitz: program.lipschitz,
            slack: hull.offset * margin / (1.0 + margin),
        });
        let stage = Stage {
            key,
            hull: Arc::new(hull),
        };
        self.undeformed = Some(stage.clone());
        stage
    }

    /// Whether the cached undeformed curved hull provably encloses `scene`'s shape: the new
    /// bounds lie within half the offset of the old ones and the field moved by at most half
    /// the offset's slack there (the other half absorbs rounding).
    fn still_encloses(&self, scene: &CompiledScene) -> bool {
        let (Some(from), Some(stage)) = (&self.built_from, &self.undeformed) else {
            return false;
        };
        if !scene.scene.deformed_brushes.is_empty() {
            return false;
        }
        let region = from.bounds.expand(0.5 * stage.hull.offset);
        let new = scene.program.bounds;
        if !(region.contains(new.min) && region.contains(new.max)) {
            return false;
        }
        let lipschitz = from.lipschitz.max(scene.program.lipschitz);
        field_change_bound(&from.brushes, &scene.scene.brushes, &region, lipschitz)
            .is_some_and(|delta| delta <= 0.5 * from.slack)
    }

    /// The deformed hull volume mode marches inside (not subdivided; view-independent).
    pub fn volume(
        &mut self,
        scene: &CompiledScene,
        settings: &VolumeSettings,
    ) -> Result<Arc<HullMesh>, HullError> {
        self.volume_cancellable(scene, settings, &|| false)
    }

    /// [`HullStages::volume`], giving up with [`HullError::Cancelled`] soon after `cancelled`
    /// says so while the undeformed hull is built.
    pub fn volume_cancellable(
        &mut self,
        scene: &CompiledScene,
        settings: &VolumeSettings,
        cancelled: Cancelled<'_>,
    ) -> Result<Arc<HullMesh>, HullError> {
        let undeformed = self.undeformed_volume_stage(scene, settings, cancelled)?;
        let (_, deformed) = deformed_stage(
            &mut self.volume_deformed,
            &mut self.builds,
            scene,
            &undeformed,
        );
        Ok(deformed.hull)
    }

    /// The undeformed hull volume mode marches inside, built or cached as
    /// [`HullStages::volume`] would, without deforming it: for a renderer that deforms the
    /// vertices itself (the GPU).
    pub fn undeformed_volume_cancellable(
        &mut self,
        scene: &CompiledScene,
        settings: &VolumeSettings,
        cancelled: Cancelled<'_>,
    ) -> Result<Arc<HullMesh>, HullError> {
        Ok(self
            .undeformed_volume_stage(scene, settings, cancelled)?
            .hull)
    }

    fn undeformed_volume_stage(
        &mut self,
        scene: &CompiledScene,
        settings: &VolumeSettings,
        cancelled: Cancelled<'_>,
    ) -> Result<Stage, HullError> {
        let curve = &self.curve;
        let undeformed_key = key_of(|h| {
            scene.keys.undeformed.hash(h);
            hash_hull_settings(&curve.hull, h);
            // Debug text of f32 round-trips exactly: equal text, equal settings.
            format!("{settings:?}").hash(h);
        });
        let builds = &mut self.builds;
        cached(&mut self.volume_undeformed, undeformed_key, || {
            let hull = undeformed_volume_hull(&scene.program, curve, settings, cancelled)?;
            builds.undeformed += 1;
            Ok(hull)
        })
    }
}

/// The deformed stage of `undeformed` in `slot` (rebuilt when the deformers or the undeformed
/// hull changed) and its key.
fn deformed_stage(
    slot: &mut Option<Stage>,
    builds: &mut HullBuilds,
    scene: &CompiledScene,
    undeformed: &Stage,
) -> (u64, Stage) {
    let key = key_of(|h| (undeformed.key, scene.keys.deformers).hash(h));
    let stage = cached(slot, key, || {
        builds.deformed += 1;
        let mut hull = (*undeformed.hull).clone();
        hull.deform(&scene.stack);
        Ok(hull)
    })
    .unwrap_or_else(|_: HullError| unreachable!("deforming a hull cannot fail"));
    (key, stage)
}

/// The stage in `slot` when its key is `key`, else the one `build` makes (stored in `slot`).
fn cached(
    slot: &mut Option<Stage>,
    key: u64,
    build: impl FnOnce() -> Result<HullMesh, HullError>,
) -> Result<Stage, HullError> {
    if let Some(stage) = slot.as_ref().filter(|s| s.key == key) {
        return Ok(stage.clone());
    }
    let hull = build()?;
    let stage = Stage {
        key,
        hull: Arc::new(hull),
    };
    *slot = Some(stage.clone());
    Ok(stage)
}

fn hash_hull_settings(settings: &HullSettings, h: &mut impl Hasher) {
    settings.resolution.hash(h);
    settings.margin.to_bits().hash(h);
}

fn hash_camera(camera: &Camera, h: &mut impl Hasher) {
    for v in [camera.eye, camera.target, camera.up] {
        v.to_array().map(f32::to_bits).hash(h);
    }
    camera.fov_y.to_bits().hash(h);
}
