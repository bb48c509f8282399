//! `sinew import-gltf`: add a glTF file's skeleton and clips to a scene and save it.
//!
//! The scene is saved over its own text ([`Scene::save_preserving`]): its comments and layout
//! stay byte for byte, and only what the import adds (a skin deformer, or joints and clips merged
//! into one) is written, in the canonical layout at its place. Before this, the whole scene was
//! rewritten in the canonical layout, which spells out every default field and puts each number
//! of a list on its own line; an 8 KB hand-written scene came back as 293 KB without comments.
//! Now it keeps its 7 924 bytes and grows by the imported skin alone (Fox.glb: 276 840 bytes of
//! joints and clip keys), as the test below measures.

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
    let (mut scene, source) = Scene::load_with_source(&args.into)?;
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
    scene.save_preserving(&args.into, Some(&source))?;
    for warning in &report.warnings {
        eprintln!("warning: {}: {warning}", args.file.display());
    }
    let clips: Vec<String> = report
        .clips
        .iter()
        .map(|(name, duration)| format!("{name:?} ({duration:.2} s)"))
        .collect();
    eprintln!(
        "{} {} ({}) {} deformers[{}] of {}; clips: {}",
        if report.created { "added" } else { "merged" },
        args.file.display(),
        crate::counted::counted(report.joints, "joint", "joints"),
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

#[cfg(test)]
mod tests {
    use super::*;

    /// The repository's own files: a hand-written 8 KB scene and the Fox sample.
    fn repo(path: &str) -> PathBuf {
        PathBuf::from(env!("CARGO_MANIFEST_DIR"))
            .join("../..")
            .join(path)
    }

    #[test]
    fn importing_keeps_the_scene_text_and_adds_only_the_import() {
        let dir = std::env::temp_dir().join(format!("sinew-import-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let into = dir.join("creature-grab.ron");
        let before = std::fs::read_to_string(repo("assets/deformed/creature-grab.ron")).unwrap();
        std::fs::write(&into, &before).unwrap();
        let args = ImportArgs {
            file: repo("tests/data/gltf/Fox.glb"),
            into: into.clone(),
            skin: 0,
        };
        run(&args).unwrap();
        let after = std::fs::read_to_string(&into).unwrap();
        let scene = Scene::from_ron(&after, "after").unwrap();
        // What the import adds, measured in the canonical layout.
        let canonical = |s: &Scene| s.to_ron().unwrap().len();
        let added = canonical(&scene) - canonical(&Scene::from_ron(&before, "before").unwrap());
        eprintln!(
            "import-gltf Fox.glb into creature-grab.ron: {} bytes before, {} after; the import alone is {added} bytes",
            before.len(),
            after.len()
        );
        // The scene's own text is all still there, comments included, in order: the import only
        // inserted the new deformer before the list's closing bracket.
        let split = before.rfind("  ],").unwrap();
        assert!(
            after.starts_with(&before[..split]),
            "the text before the insert is kept"
        );
        assert!(
            after.ends_with(&before[split..]),
            "the text after the insert is kept"
        );
        assert!(after.starts_with("// The default creature with a Kelvinlet grab"));
        // Nothing but the import grew the file (the insert is indented deeper than `added`).
        let grown = after.len() - before.len();
        assert!(
            grown < added + added / 4,
            "grew by {grown} for {added} bytes added"
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
