//! `sinew export-mesh`: pose a scene, polygonise it and write a `.glb` (the posed surface, or the
//! rest surface skinned and animated).

use anyhow::{Context, Result};
use sinew_core::deform::SharedWeights;
use sinew_core::gltf::{ExportOptions, Exported, MAX_EXPORT_VERTICES, export_scene, save_glb};
use sinew_core::rig::pose_scene;
use sinew_core::scene::Scene;
use std::path::PathBuf;
use std::time::Instant;

/// Arguments of `sinew export-mesh`.
#[derive(clap::Args)]
pub struct ExportArgs {
    /// Scene file (RON).
    scene: PathBuf,
    /// Where to write the mesh (binary glTF, `.glb`).
    #[arg(long)]
    out: PathBuf,
    /// Grid cells along the longest axis of the shape's bounds for the isosurface.
    #[arg(long, default_value_t = ExportOptions::default().resolution)]
    resolution: u32,
    /// Pose the scene at frame N of its animation: time N / the scene's render.frame_rate.
    #[arg(long, conflicts_with = "time")]
    frame: Option<u32>,
    /// Pose the scene at T seconds of its animation.
    #[arg(long, allow_negative_numbers = true)]
    time: Option<f32>,
    /// The animation clip to pose from (default: each skin's first clip).
    #[arg(long)]
    clip: Option<String>,
    /// Write the rest surface with skin weights, the skeleton (placed in the pose) and every clip
    /// as an animation, instead of the posed surface.
    #[arg(long)]
    skinned: bool,
}

/// The mesh `sinew export-mesh` writes for `scene` (loaded from `file`): posed by `clip` at
/// `time` seconds when a time is given, the skins' weights from `weights`, polygonised by
/// `options`. The editor's File → Export Mesh runs it too.
pub(crate) fn mesh(
    scene: &Scene,
    file: &str,
    clip: Option<&str>,
    time: Option<f32>,
    options: &ExportOptions,
    weights: &mut dyn FnMut(&Scene) -> Result<Vec<SharedWeights>>,
) -> Result<Exported> {
    let mut scene = scene.clone();
    if let Some(time) = time {
        pose_scene(&mut scene, clip, time)
            .with_context(|| format!("{file}: could not pose the scene"))?;
    }
    let weights = weights(&scene)?;
    export_scene(&scene, &weights, options)
        .with_context(|| format!("{file}: could not export the mesh"))
}

/// Runs `sinew export-mesh`.
pub fn run(args: &ExportArgs) -> Result<()> {
    crate::outputs::check_distinct(&[("the scene", &args.scene)], &[("--out", &args.out)])?;
    let scene = Scene::load(&args.scene)?;
    let file = args.scene.display().to_string();
    let time = match (args.frame, args.time) {
        (Some(frame), _) => Some(scene.render.frame_time(frame)),
        (None, Some(time)) => Some(time),
        (None, None) => args.clip.as_ref().map(|_| 0.0),
    };
    let options = ExportOptions {
        resolution: args.resolution,
        skinned: args.skinned,
        max_vertices: MAX_EXPORT_VERTICES,
    };
    let start = Instant::now();
    let exported = mesh(
        &scene,
        &file,
        args.clip.as_deref(),
        time,
        &options,
        &mut |s| crate::render_cmd::weights(s, &file),
    )?;
    save_glb(&args.out, &exported.bytes)?;
    let mut what = format!(
        "{} vertices, {} triangles",
        exported.vertices, exported.triangles
    );
    if args.skinned {
        what += &format!(
            ", {}, {}",
            crate::counted::counted(exported.joints, "joint", "joints"),
            crate::counted::counted(exported.animations, "animation", "animations")
        );
    }
    eprintln!(
        "wrote {} ({what}, {} bytes, {:.0} ms)",
        args.out.display(),
        exported.bytes.len(),
        start.elapsed().as_secs_f64() * 1e3
    );
    Ok(())
}
