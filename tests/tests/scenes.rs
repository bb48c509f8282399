//! Whole asset scenes: each loads, round-trips through save and load unchanged, and compiles.

use sinew_core::scene::Scene;
use std::path::Path;

fn assets() -> Vec<std::path::PathBuf> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../assets/scenes");
    let mut v: Vec<_> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "ron"))
        .collect();
    v.sort();
    v
}

#[test]
fn every_asset_round_trips_through_save_and_load() {
    let dir = std::env::temp_dir().join(format!("sinew-assets-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    for path in assets() {
        let scene = Scene::load(&path).unwrap_or_else(|e| panic!("{e}"));
        let copy = dir.join(path.file_name().unwrap());
        scene.save(&copy).unwrap();
        let again = Scene::load(&copy).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(scene, again, "{} changed in a round trip", path.display());
        assert!(scene.compile().is_ok());
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn default_creature_has_twenty_to_forty_brushes() {
    let n = Scene::default_scene().brush_count();
    assert!((20..=40).contains(&n), "{n} brushes");
}

#[test]
fn the_example_in_the_format_document_loads() {
    let doc = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../docs/scene-format.md"),
    )
    .unwrap();
    let start = doc
        .find("```ron\n")
        .expect("docs/scene-format.md has a ron example")
        + 7;
    let end = start + doc[start..].find("```").unwrap();
    let scene =
        Scene::from_ron(&doc[start..end], "docs/scene-format.md").unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(scene.brushes.len(), 3);
    assert_eq!(scene.deformers.len(), 1);
}
