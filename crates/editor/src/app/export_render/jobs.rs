//! What each export runs on its thread: the steps of `sinew render` (a still, or `--frames`) and
//! `sinew export-mesh` (`--skinned`), called through the same functions, so the files are the
//! ones those commands write for the same scene and options.

use super::{ExportKind, ExportSettings};
use crate::backend;
use crate::render_cmd::animation::FrameRange;
use crate::render_cmd::shared;
use sinew_core::gltf::{ExportOptions, MAX_EXPORT_VERTICES, save_glb};
use sinew_core::scene::Scene;
use sinew_core::trace::method::{CurveOptions, Method};
use sinew_core::trace::nlst::NlstSettings;
use sinew_core::trace::{CancelToken, RenderControl};
use std::path::PathBuf;
use std::sync::atomic::{AtomicU32, Ordering};
use std::time::Instant;

/// What an export's errors call the scene.
const FILE: &str = "the project";

/// The timeline's pose an export is drawn at: its clip and time.
#[derive(Debug, Clone, PartialEq)]
pub struct TimelinePose {
    /// The clip, by name.
    pub clip: String,
    /// Seconds into it.
    pub time: f32,
}

/// Runs one export of `scene`; `progress` counts rows or frames done. The message says what was
/// written or why not.
pub fn run(
    scene: &Scene,
    settings: &ExportSettings,
    pose: Option<&TimelinePose>,
    cancel: &CancelToken,
    progress: &AtomicU32,
) -> Result<String, String> {
    let started = Instant::now();
    let clip = pose.map(|p| p.clip.as_str());
    let time = pose.map(|p| p.time);
    let written = match settings.kind {
        ExportKind::Render => still(scene, settings, clip, time, cancel, progress),
        ExportKind::Frames => frames(scene, settings, clip, cancel, progress),
        ExportKind::PosedMesh | ExportKind::SkinnedMesh => {
            mesh(scene, settings, clip, time, cancel)
        }
    };
    let seconds = started.elapsed().as_secs_f32();
    match written {
        Ok(what) => Ok(format!("exported {what} ({seconds:.1} s)")),
        Err(_) if cancel.is_cancelled() => Err(format!(
            "export cancelled; {}",
            match settings.kind {
                ExportKind::Frames => "the frames written before it are kept",
                _ => "nothing was written",
            }
        )),
        Err(e) => Err(format!("{e:#}")),
    }
}

/// The method `settings` asks for, given the posed scene.
fn choose(settings: &ExportSettings) -> impl Fn(&Scene) -> anyhow::Result<Method> + '_ {
    |posed| {
        let automatic = crate::drawn::automatic(posed, NlstSettings::default());
        Ok(settings.method.method(automatic))
    }
}

/// `sinew render --width W --height H --method M --antialias K [--clip C --time T]`.
fn still(
    scene: &Scene,
    settings: &ExportSettings,
    clip: Option<&str>,
    time: Option<f32>,
    cancel: &CancelToken,
    progress: &AtomicU32,
) -> anyhow::Result<String> {
    let path = PathBuf::from(&settings.png);
    crate::outputs::check_png_path(&path)?;
    let (drawn, method) = shared::posed(scene, FILE, clip, time, &choose(settings))?;
    let weights = crate::drawn::weights(&drawn, &mut |_| {})?;
    let on_rows = |done: u32| progress.store(done, Ordering::Relaxed);
    let control = RenderControl::new(&on_rows).cancelled_by(cancel);
    let curve = CurveOptions::for_scene(&drawn);
    let still = backend::render_still(
        None,
        &drawn,
        method,
        &curve,
        &weights,
        settings.antialias,
        &control,
    )?;
    shared::write_still(&path, &still)?;
    let image = &still.render.render;
    let antialiasing = if still.skipped.is_some() {
        ", not antialiased: the samples would pass the tracing work budget"
    } else {
        ""
    };
    Ok(format!(
        "{} ({}×{}, {}{antialiasing})",
        path.display(),
        image.width,
        image.height,
        method.name()
    ))
}

/// `sinew render --frames A..B --out DIR [--clip C]` with the still's size, method and
/// antialiasing.
fn frames(
    scene: &Scene,
    settings: &ExportSettings,
    clip: Option<&str>,
    cancel: &CancelToken,
    progress: &AtomicU32,
) -> anyhow::Result<String> {
    let dir = PathBuf::from(&settings.folder);
    let range = FrameRange {
        first: settings.first_frame,
        last: settings.last_frame.max(settings.first_frame),
    };
    let weights = crate::drawn::weights(scene, &mut |_| {})?;
    let curve = CurveOptions::for_scene(scene);
    let control = RenderControl::silent().cancelled_by(cancel);
    let mut render = |posed: &Scene, method: Method| {
        backend::render_still(
            None,
            posed,
            method,
            &curve,
            &weights,
            settings.antialias,
            &control,
        )
    };
    let count = shared::write_frames(
        scene,
        FILE,
        clip,
        range,
        &dir,
        &choose(settings),
        &mut render,
        &mut |_| {
            progress.fetch_add(1, Ordering::Relaxed);
            !cancel.is_cancelled()
        },
    )?;
    anyhow::ensure!(!cancel.is_cancelled(), "cancelled");
    Ok(format!("{count} frames to {}", dir.display()))
}

/// `sinew export-mesh --out F --resolution R [--skinned] [--clip C --time T]`.
fn mesh(
    scene: &Scene,
    settings: &ExportSettings,
    clip: Option<&str>,
    time: Option<f32>,
    cancel: &CancelToken,
) -> anyhow::Result<String> {
    let path = PathBuf::from(&settings.glb);
    let skinned = settings.kind == ExportKind::SkinnedMesh;
    let options = ExportOptions {
        resolution: settings.mesh_resolution,
        skinned,
        max_vertices: MAX_EXPORT_VERTICES,
    };
    let exported = crate::export_cmd::mesh(scene, FILE, clip, time, &options, &mut |s| {
        Ok(crate::drawn::weights(s, &mut |_| {})?)
    })?;
    // Polygonising cannot stop half-way; a cancel drops what it made.
    anyhow::ensure!(!cancel.is_cancelled(), "cancelled");
    save_glb(&path, &exported.bytes)?;
    let mut what = format!(
        "{} ({} vertices, {} triangles",
        path.display(),
        exported.vertices,
        exported.triangles
    );
    if skinned {
        what += &format!(
            ", {}, {}",
            crate::counted::counted(exported.joints, "joint", "joints"),
            crate::counted::counted(exported.animations, "animation", "animations")
        );
    }
    Ok(what + ")")
}
