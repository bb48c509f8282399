//! `sinew import-gltf`: add a glTF file's skeleton and clips to a scene and save it.

use anyhow::{Context, Result};
use sinew_core::gltf::{ImportOptions, import_into_scene};
use sinew_core::scene::Scene;
use std::path::PathBuf;

/// Arguments of `sinew import-gltf`.
#[derive(clap::Args)]
pub struct ImportArgs {
    /// The glTF file (`.gltf` or `.glb`).
    file: PathBuf,
    /// The scene (RON) to add the skeleton and clips to; it is saved in place.
    #[arg(long)]
    into: PathBuf,
    /// Which of the file's skins to import.
    #[arg(long, default_value_t = 0)]
    skin: usize,
}

/// Runs `sinew import-gltf`.
pub fn run(args: &ImportArgs) -> Result<()> {
    let mut scene = Scene::load(&args.into)?;
    let options = ImportOptions {
        skin: args.skin,
        ..ImportOptions::default()
    };
    let report = import_into_scene(&mut scene, &args.file, &options).with_context(|| {
        format!(
            "could not import {} into {}",
            args.file.display(),
            args.into.display()
        )
    })?;
    scene.save(&args.into)?;
    for warning in &report.warnings {
        eprintln!("warning: {}: {warning}", args.file.display());
    }
    let clips: Vec<String> = report
        .clips
        .iter()
        .map(|(name, duration)| format!("{name:?} ({duration:.2} s)"))
        .collect();
    eprintln!(
        "{} {} ({} joints) {} deformers[{}] of {}; clips: {}",
        if report.created { "added" } else { "merged" },
        args.file.display(),
        report.joints,
        if report.created { "as" } else { "into" },
        report.deformer,
        args.into.display(),
        if clips.is_empty() {
            "none".to_owned()
        } else {
            clips.join(", ")
        }
    );
    Ok(())
}
