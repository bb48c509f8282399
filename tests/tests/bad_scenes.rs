//! Every file in `tests/bad_scenes/` must fail to load, without panicking, with an error that
//! contains each `// expect:` line written at the top of the file.

use sinew_core::scene::{MAX_BRUSHES, MAX_FILE_BYTES, Scene};
use std::path::{Path, PathBuf};

fn bad_scene_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("bad_scenes")
}

#[test]
fn each_bad_file_gives_its_expected_error() {
    let mut files: Vec<_> = std::fs::read_dir(bad_scene_dir())
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "ron"))
        .collect();
    files.sort();
    assert!(files.len() >= 20, "only {} bad files", files.len());
    let mut failures = Vec::new();
    for path in &files {
        let text = std::fs::read_to_string(path).unwrap();
        let expects: Vec<&str> = text
            .lines()
            .filter_map(|l| l.strip_prefix("// expect: "))
            .collect();
        assert!(
            !expects.is_empty(),
            "{} has no // expect: line",
            path.display()
        );
        let loaded = std::panic::catch_unwind(|| Scene::load(path));
        match loaded {
            Err(_) => failures.push(format!("{}: loading panicked", path.display())),
            Ok(Ok(_)) => failures.push(format!("{}: loaded without error", path.display())),
            Ok(Err(e)) => {
                let msg = e.to_string();
                if !msg.starts_with(&path.display().to_string()) {
                    failures.push(format!(
                        "{}: error does not name the file: {msg}",
                        path.display()
                    ));
                }
                for want in &expects {
                    if !msg.contains(want) {
                        failures.push(format!("{}: error {msg:?} lacks {want:?}", path.display()));
                    }
                }
            }
        }
    }
    assert!(failures.is_empty(), "\n{}", failures.join("\n"));
}

#[test]
fn too_many_brushes_is_refused() {
    let brushes = vec!["Brush(shape: Sphere(radius: 1.0))"; MAX_BRUSHES + 1].join(",");
    let text = format!("Scene(version: 1, brushes: [{brushes}])");
    let msg = Scene::from_ron(&text, "many.ron").unwrap_err().to_string();
    assert!(msg.contains("brushes: at most 1024 brushes"), "{msg}");
}

#[test]
fn too_deep_nesting_is_refused() {
    let mut shape = "Sphere(radius: 1.0)".to_owned();
    for _ in 0..34 {
        shape = format!("Group(brushes: [Brush(shape: {shape})])");
    }
    let text = format!("Scene(version: 1, brushes: [Brush(shape: {shape})])");
    let msg = Scene::from_ron(&text, "deep.ron").unwrap_err().to_string();
    assert!(
        msg.contains("nest too deeply (the limit is 32 levels)"),
        "{msg}"
    );
}

#[test]
fn nesting_past_the_parser_limit_is_an_error_not_a_crash() {
    let mut shape = "Sphere(radius: 1.0)".to_owned();
    for _ in 0..500 {
        shape = format!("Group(brushes: [Brush(shape: {shape})])");
    }
    let text = format!("Scene(version: 1, brushes: [Brush(shape: {shape})])");
    let msg = Scene::from_ron(&text, "deeper.ron")
        .unwrap_err()
        .to_string();
    assert!(
        msg.starts_with("deeper.ron:1:")
            && msg.contains("nests deeper than a file may (320 parser levels")
            && !msg.contains("serde_stacker"),
        "{msg}"
    );
}

#[test]
fn too_large_file_is_refused_before_reading() {
    let path = std::env::temp_dir().join(format!("sinew-huge-{}.ron", std::process::id()));
    let f = std::fs::File::create(&path).unwrap();
    f.set_len(MAX_FILE_BYTES + 1).unwrap();
    let msg = Scene::load(&path).unwrap_err().to_string();
    std::fs::remove_file(&path).unwrap();
    assert!(msg.contains("at most 16777216 bytes"), "{msg}");
}
