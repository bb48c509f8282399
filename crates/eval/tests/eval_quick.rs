//! `sinew eval --quick` end to end: the sweep runs, writes its tables and charts, and supports
//! the evaluation's two claims at the accuracy bar of the NLST issue (hit/miss mismatch ≤ 0.5 %,
//! p99 depth error ≤ 0.1 % of the diagonal):
//! - `nlst` reaches the bar at fewer S evaluations per pixel than any `small-step` setting that
//!   reaches it, on every quick scene;
//! - `naive` does not reach it on the twisted bar.
//!
//! It runs from an empty folder with no `--assets`, as an installed `sinew` would: the benchmark
//! scenes must come from the library, not from a path of the build machine or the working folder.

use serde_json::Value;
use sinew_eval::EvalArgs;
use std::path::Path;

fn field<'a>(row: &'a Value, key: &str) -> &'a Value {
    row.get(key)
        .unwrap_or_else(|| panic!("results.json row lacks {key}: {row}"))
}

fn text<'a>(row: &'a Value, key: &str) -> &'a str {
    field(row, key).as_str().unwrap_or("")
}

fn check_file(dir: &Path, name: &str) {
    let bytes =
        std::fs::read(dir.join(name)).unwrap_or_else(|e| panic!("{name} was not written: {e}"));
    assert!(!bytes.is_empty(), "{name} is empty");
    if name.ends_with(".png") {
        assert_eq!(&bytes[1..4], b"PNG", "{name} is not a PNG");
    } else if name.ends_with(".svg") {
        let head = String::from_utf8_lossy(&bytes[..bytes.len().min(200)]).into_owned();
        assert!(head.contains("<svg"), "{name} is not an SVG: {head}");
    }
}

#[test]
fn quick_eval_supports_the_claims() {
    let root = std::env::temp_dir().join(format!("sinew-eval-quick-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&root);
    let (empty, dir) = (root.join("empty"), root.join("out"));
    std::fs::create_dir_all(&empty).unwrap();
    // The only test in this binary, so changing the process's folder affects no other.
    std::env::set_current_dir(&empty).unwrap();
    sinew_eval::run(&EvalArgs {
        quick: true,
        scenes: Vec::new(),
        size: None,
        assets: None,
        out: dir.clone(),
    })
    .unwrap_or_else(|e| panic!("sinew eval --quick failed: {e:#}"));

    for chart in [
        "error_vs_evals",
        "error_vs_wall",
        "error_vs_triangles",
        "mismatch_vs_evals",
    ] {
        check_file(&dir, &format!("{chart}.png"));
        check_file(&dir, &format!("{chart}.svg"));
    }
    for name in [
        "grid_methods.png",
        "grid_start_points.png",
        "results.csv",
        "summary.md",
    ] {
        check_file(&dir, name);
    }

    let json = std::fs::read_to_string(dir.join("results.json")).unwrap();
    let rows: Vec<Value> = serde_json::from_str(&json).unwrap();
    let mut scenes: Vec<&str> = rows.iter().map(|r| text(r, "scene")).collect();
    scenes.dedup();
    assert!(
        scenes.contains(&"twisted-bar") && scenes.len() >= 2,
        "the quick sweep covers the twisted bar and a creature: {scenes:?}"
    );
    for scene in &scenes {
        let at_bar = |method: &str| -> Vec<(String, f64)> {
            rows.iter()
                .filter(|r| text(r, "scene") == *scene && text(r, "method") == method)
                .filter(|r| field(r, "meets_bar").as_bool() == Some(true))
                .map(|r| {
                    (
                        text(r, "setting").to_owned(),
                        field(r, "sdf_evals_mean").as_f64().unwrap(),
                    )
                })
                .collect()
        };
        let nlst = at_bar("nlst")
            .into_iter()
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .unwrap_or_else(|| panic!("{scene}: no nlst setting reaches the accuracy bar"));
        for (setting, evals) in at_bar("small-step") {
            assert!(
                nlst.1 < evals,
                "{scene}: small-step {setting} reaches the bar at {evals:.2} S evals/pixel, \
                 not more than nlst ({}) at {:.2}",
                nlst.0,
                nlst.1
            );
        }
    }
    let naive = rows
        .iter()
        .find(|r| text(r, "scene") == "twisted-bar" && text(r, "method") == "naive")
        .expect("the sweep renders naive on the twisted bar");
    assert_eq!(
        field(naive, "meets_bar").as_bool(),
        Some(false),
        "naive should not reach the accuracy bar on the twisted bar: mismatch {} %, p99 {}",
        field(naive, "mismatch_pct"),
        field(naive, "depth_p99_rel")
    );
    std::fs::remove_dir_all(&root).unwrap();
}
