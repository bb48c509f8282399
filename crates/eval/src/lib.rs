//! The evaluation tooling behind `sinew eval`: sweeps every method of `sinew render` over its
//! parameter on the benchmark scenes, scores each render against `ground-truth` (with
//! `sinew_core::image::metrics`), and writes tables, charts and image grids. Its own crate
//! because it brings its own heavy dependency, plotters.
//!
//! Outputs in `--out`: `results.csv` and `results.json` (one row per scene × method × setting),
//! `summary.json` and `summary.md` (the headline at the accuracy bar), the charts
//! `error_vs_evals`, `error_vs_wall`, `error_vs_triangles` and `mismatch_vs_evals` (PNG and
//! SVG), and the image grids `grid_methods.png` and `grid_start_points.png`.
//!
//! The benchmark scenes are built in ([`assets`]), so an installed `sinew eval` runs from any
//! folder; `--assets DIR` reads them from `DIR` instead.
#![warn(missing_docs)]

pub mod assets;
mod charts;
mod grids;
mod sweep;
mod weights;

pub use weights::weights_for;

use anyhow::{Context, Result};
use indicatif::{ProgressBar, ProgressStyle};
use serde::Serialize;
use sinew_core::image::metrics::{Accuracy, accuracy_against};
use sinew_core::scene::Scene;
use sinew_core::trace::method::{Method, MethodRender, render_scene};
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// The folder of `assets/` the benchmark scenes are in.
const SCENE_FOLDER: &str = "deformed";
/// The benchmark scenes, in `assets/deformed`.
const ALL_SCENES: [&str; 5] = [
    "twisted-bar",
    "bent-bar",
    "creature-grab",
    "creature-ffd",
    "arm-skin",
];
/// The scenes of `--quick`.
const QUICK_SCENES: [&str; 2] = ["twisted-bar", "creature-grab"];
/// The scene of the image grids: the 360° twist, the most strongly deformed.
const GRID_SCENE: &str = "twisted-bar";

/// Arguments of `sinew eval`.
#[derive(Debug, Clone, clap::Args)]
pub struct EvalArgs {
    /// A short sweep (two scenes, few settings, 64×64) that finishes in well under two minutes.
    #[arg(long)]
    pub quick: bool,
    /// Scenes to evaluate: benchmark scene names (twisted-bar, bent-bar, creature-grab,
    /// creature-ffd, arm-skin) or paths to RON files; default all (two with --quick).
    #[arg(long, value_delimiter = ',', num_args = 1..)]
    pub scenes: Vec<String>,
    /// Image width and height in pixels (default 128, 64 with --quick).
    #[arg(long)]
    pub size: Option<u32>,
    /// Folder to read the named scenes from, as DIR/NAME.ron (default: the benchmark scenes built
    /// into sinew, those of assets/deformed).
    #[arg(long, value_name = "DIR")]
    pub assets: Option<PathBuf>,
    /// Folder to write the results, charts and grids to (created if missing).
    #[arg(long)]
    pub out: PathBuf,
}

/// Loads the scene `name` of `--scenes`: the file when `name` ends in `.ron`, else
/// `DIR/NAME.ron` with `--assets DIR`, else the built-in benchmark scene of that name. Returns the
/// name its rows carry (the file stem) and the scene.
pub fn load_scene(name: &str, assets: Option<&Path>) -> Result<(String, Scene)> {
    let path =
        if name.ends_with(".ron") {
            PathBuf::from(name)
        } else if let Some(dir) = assets {
            dir.join(format!("{name}.ron"))
        } else {
            let asset = assets::find_in(SCENE_FOLDER, name).with_context(|| {
            format!(
                "no benchmark scene is called {name:?}: the built-in ones are {}; pass a path to a \
                 .ron file, or --assets DIR to read DIR/{name}.ron",
                assets::names_in(SCENE_FOLDER).collect::<Vec<_>>().join(", ")
            )
        })?;
            return Ok((name.to_owned(), asset.scene()?));
        };
    let scene = Scene::load(&path)?;
    let stem = path
        .file_stem()
        .map_or_else(|| name.to_owned(), |s| s.to_string_lossy().into_owned());
    Ok((stem, scene))
}

/// One row of `results.csv` / `results.json`: a scene rendered by one method with one setting.
#[derive(Debug, Clone, Serialize)]
pub struct Row {
    /// Scene name.
    pub scene: String,
    /// Method name (as `sinew render --method`).
    pub method: String,
    /// The setting, as `parameter=value` pairs.
    pub setting: String,
    /// On the method's main parameter sweep (false: a secondary parameter varied).
    pub primary: bool,
    /// Image side in pixels.
    pub size: u32,
    /// Mean primary S evaluations per pixel.
    pub sdf_evals_mean: f64,
    /// Most primary S evaluations of any pixel.
    pub sdf_evals_max: u32,
    /// Evaluations of D and J per pixel, mean.
    pub deformer_evals_mean: f64,
    /// Hull triangles the rays start from (curved methods) or mesh triangles (`mesh`).
    pub triangles: u64,
    /// Hull triangles before adaptive subdivision.
    pub triangles_before_subdivision: u64,
    /// Wall time of the render on this machine's CPUs, in milliseconds.
    pub wall_ms: f64,
    /// Pixels whose trace stopped at a fold-over.
    pub fold_over_pixels: u64,
    /// Hit/miss mismatch against ground truth, percent (none for `undeformed`/`ground-truth`).
    pub mismatch_pct: Option<f64>,
    /// Depth RMSE on common hits / bounds diagonal.
    pub depth_rmse_rel: Option<f64>,
    /// 99th-percentile depth error on common hits / bounds diagonal.
    pub depth_p99_rel: Option<f64>,
    /// Image PSNR against ground truth, dB.
    pub psnr_db: Option<f64>,
    /// Mismatch ≤ 0.5 % and p99 ≤ 0.1 % of the diagonal.
    pub meets_bar: Option<bool>,
}

/// The headline of one scene at the accuracy bar.
#[derive(Debug, Clone, Serialize)]
pub struct Headline {
    /// Scene name.
    pub scene: String,
    /// S evaluations per pixel of `undeformed` (the cost floor).
    pub undeformed_evals: f64,
    /// The cheapest `nlst` setting that meets the bar, and its S evaluations per pixel.
    pub nlst: Option<(String, f64)>,
    /// S evaluations per pixel of `nlst` at its default setting (rk_tol 0.1, hull 32, 1 px
    /// subdivision, Newton start), and whether it meets the bar.
    pub nlst_default: Option<(f64, bool)>,
    /// The cheapest `small-step` setting that meets the bar, and its S evaluations per pixel.
    pub small_step: Option<(String, f64)>,
    /// Whether `naive` meets the bar.
    pub naive_meets_bar: Option<bool>,
    /// nlst's S evaluations as a multiple of undeformed's.
    pub nlst_over_undeformed: Option<f64>,
    /// small-step's S evaluations over nlst's.
    pub small_step_over_nlst: Option<f64>,
}

/// Runs `sinew eval`: renders, scores and writes everything `args` asks for, reporting progress
/// and the headline per scene on stderr.
pub fn run(args: &EvalArgs) -> Result<()> {
    let size = args.size.unwrap_or(if args.quick { 64 } else { 128 });
    anyhow::ensure!((16..=1024).contains(&size), "--size must be in 16..=1024");
    let names: Vec<String> = if !args.scenes.is_empty() {
        args.scenes.clone()
    } else if args.quick {
        QUICK_SCENES.iter().map(|s| s.to_string()).collect()
    } else {
        ALL_SCENES.iter().map(|s| s.to_string()).collect()
    };
    let mut scenes = Vec::new();
    for name in &names {
        let (stem, mut scene) = load_scene(name, args.assets.as_deref())?;
        sweep::prepare(&mut scene, size);
        scenes.push((stem, scene));
    }
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("could not create {}", args.out.display()))?;

    let variants = sweep::variants(args.quick);
    let bar = ProgressBar::new((scenes.len() * (variants.len() + 1)) as u64);
    bar.set_style(
        ProgressStyle::with_template("{spinner} eval [{bar:40}] {pos}/{len} renders, {msg}")
            .expect("the progress template is valid")
            .progress_chars("=> "),
    );
    let mut rows = Vec::new();
    let mut grid_renders: Vec<(String, MethodRender)> = Vec::new();
    let mut grid_input = None;
    for (name, scene) in &scenes {
        let weights = weights::weights_for_scene(scene)
            .with_context(|| format!("{name}: no skinning weights"))?;
        let diagonal = scene.compile()?.bounds.size().length() as f64;
        let timed = |v: &sweep::Variant| -> Result<(MethodRender, f64)> {
            let start = Instant::now();
            let r = render_scene(scene, v.method, &v.curve, &weights, &|_| {})
                .with_context(|| format!("{name}: could not render with {}", v.name()))?;
            Ok((r, start.elapsed().as_secs_f64() * 1e3))
        };
        bar.set_message(format!("{name} ground-truth"));
        let truth_variant = sweep::Variant {
            method: Method::GroundTruth,
            curve: Default::default(),
            setting: String::new(),
            primary: true,
        };
        let (truth, truth_ms) = timed(&truth_variant)?;
        rows.push(row(name, size, &truth_variant, &truth, truth_ms, None));
        bar.inc(1);
        for v in &variants {
            bar.set_message(format!("{name} {} {}", v.name(), v.setting));
            let (r, ms) = timed(v)?;
            let error = match v.method {
                Method::Undeformed => None,
                _ => Some(accuracy_against(diagonal, &r.render, &truth.render)),
            };
            rows.push(row(name, size, v, &r, ms, error));
            if name == GRID_SCENE && grids::shows(v) {
                grid_renders.push((format!("{} {}", v.name(), v.setting), r));
            }
            bar.inc(1);
        }
        if name == GRID_SCENE {
            grid_renders.push(("ground-truth".into(), truth));
            grid_input = Some((scene.clone(), weights.clone()));
        }
    }
    bar.finish_and_clear();

    let headlines = headlines(&rows);
    write_tables(&args.out, &rows, &headlines)?;
    charts::draw_all(&args.out, &rows)?;
    if let Some((scene, weights)) = grid_input {
        grids::methods(&args.out.join("grid_methods.png"), &grid_renders)?;
        grids::start_points(&args.out.join("grid_start_points.png"), &scene, &weights)?;
    }
    for h in &headlines {
        eprintln!("{}", headline_sentence(h));
    }
    eprintln!("wrote {}", args.out.display());
    Ok(())
}

fn row(
    scene: &str,
    size: u32,
    v: &sweep::Variant,
    r: &MethodRender,
    wall_ms: f64,
    error: Option<Accuracy>,
) -> Row {
    let stats = r.render.stats(v.name(), wall_ms);
    let pixels = (stats.width as f64 * stats.height as f64).max(1.0);
    Row {
        scene: scene.to_owned(),
        method: v.name().to_owned(),
        setting: v.setting.clone(),
        primary: v.primary,
        size,
        sdf_evals_mean: stats.sdf_evals_per_pixel_mean,
        sdf_evals_max: stats.sdf_evals_per_pixel_max,
        deformer_evals_mean: r.deformer_evals_total as f64 / pixels,
        triangles: r.triangles,
        triangles_before_subdivision: r.triangles_before_subdivision,
        wall_ms,
        fold_over_pixels: r.fold_over_pixels,
        mismatch_pct: error.map(|e| e.mismatch_pct),
        depth_rmse_rel: error.map(|e| e.depth_rmse_rel),
        depth_p99_rel: error.map(|e| e.depth_p99_rel),
        psnr_db: error.map(|e| e.psnr_db),
        meets_bar: error.map(|e| e.meets_bar),
    }
}

/// Per scene: the cheapest bar-meeting `nlst` and `small-step` settings against the floor.
fn headlines(rows: &[Row]) -> Vec<Headline> {
    let mut by_scene: BTreeMap<&str, Vec<&Row>> = BTreeMap::new();
    let mut order = Vec::new();
    for r in rows {
        if !by_scene.contains_key(r.scene.as_str()) {
            order.push(r.scene.as_str());
        }
        by_scene.entry(&r.scene).or_default().push(r);
    }
    order
        .into_iter()
        .map(|scene| {
            let rows = &by_scene[scene];
            let cheapest = |method: &str| {
                rows.iter()
                    .filter(|r| r.method == method && r.meets_bar == Some(true))
                    .min_by(|a, b| a.sdf_evals_mean.total_cmp(&b.sdf_evals_mean))
                    .map(|r| (r.setting.clone(), r.sdf_evals_mean))
            };
            let undeformed = rows
                .iter()
                .find(|r| r.method == "undeformed")
                .map_or(f64::NAN, |r| r.sdf_evals_mean);
            let nlst = cheapest("nlst");
            let nlst_default = rows
                .iter()
                .find(|r| r.method == "nlst" && r.setting == "rk_tol=0.1")
                .and_then(|r| Some((r.sdf_evals_mean, r.meets_bar?)));
            let small_step = cheapest("small-step");
            Headline {
                scene: scene.to_owned(),
                undeformed_evals: undeformed,
                nlst_over_undeformed: nlst.as_ref().map(|n| n.1 / undeformed),
                small_step_over_nlst: match (&nlst, &small_step) {
                    (Some(n), Some(s)) => Some(s.1 / n.1),
                    _ => None,
                },
                naive_meets_bar: rows
                    .iter()
                    .find(|r| r.method == "naive")
                    .and_then(|r| r.meets_bar),
                nlst,
                nlst_default,
                small_step,
            }
        })
        .collect()
}

fn headline_sentence(h: &Headline) -> String {
    let mut s = format!("{}: ", h.scene);
    match (&h.nlst, h.nlst_over_undeformed) {
        (Some((setting, evals)), Some(x)) => {
            let _ = write!(
                s,
                "nlst ({setting}) meets the bar at {evals:.2} S evals/pixel = {x:.2}× undeformed ({:.2})",
                h.undeformed_evals
            );
        }
        _ => s.push_str("no nlst setting meets the bar"),
    }
    match (&h.small_step, h.small_step_over_nlst) {
        (Some((setting, evals)), Some(x)) => {
            let _ = write!(s, "; small-step needs {evals:.2} ({setting}), {x:.2}× more");
        }
        (Some((setting, evals)), None) => {
            let _ = write!(s, "; small-step meets it at {evals:.2} ({setting})");
        }
        (None, _) => s.push_str("; no small-step setting meets the bar"),
    }
    if h.naive_meets_bar == Some(false) {
        s.push_str("; naive misses it");
    }
    s
}

fn fmt_opt(v: Option<f64>, digits: usize) -> String {
    v.map_or_else(String::new, |v| format!("{v:.digits$}"))
}

fn write_tables(out: &Path, rows: &[Row], headlines: &[Headline]) -> Result<()> {
    let write = |file: &str, text: String| {
        let path = out.join(file);
        std::fs::write(&path, text).with_context(|| format!("could not write {}", path.display()))
    };
    write("results.json", serde_json::to_string_pretty(rows)?)?;
    write("summary.json", serde_json::to_string_pretty(headlines)?)?;

    let mut csv = String::from(
        "scene,method,setting,primary,size,sdf_evals_mean,sdf_evals_max,deformer_evals_mean,\
         triangles,triangles_before_subdivision,wall_ms,fold_over_pixels,mismatch_pct,\
         depth_rmse_rel,depth_p99_rel,psnr_db,meets_bar\n",
    );
    for r in rows {
        let _ = writeln!(
            csv,
            "{},{},{},{},{},{:.4},{},{:.4},{},{},{:.2},{},{},{},{},{},{}",
            r.scene,
            r.method,
            r.setting,
            r.primary,
            r.size,
            r.sdf_evals_mean,
            r.sdf_evals_max,
            r.deformer_evals_mean,
            r.triangles,
            r.triangles_before_subdivision,
            r.wall_ms,
            r.fold_over_pixels,
            fmt_opt(r.mismatch_pct, 4),
            r.depth_rmse_rel
                .map_or_else(String::new, |v| format!("{v:.3e}")),
            r.depth_p99_rel
                .map_or_else(String::new, |v| format!("{v:.3e}")),
            fmt_opt(r.psnr_db, 2),
            r.meets_bar.map_or_else(String::new, |b| b.to_string()),
        );
    }
    write("results.csv", csv)?;

    let mut md = String::from("## Headline at the accuracy bar\n\n");
    md.push_str(
        "| scene | undeformed S/px | nlst default S/px (bar) | nlst (cheapest at bar) S/px | \
         × undeformed | small-step (cheapest at bar) S/px | small-step / nlst | \
         naive meets bar |\n\
         |---|---:|---:|---:|---:|---:|---:|---|\n",
    );
    for h in headlines {
        let _ = writeln!(
            md,
            "| {} | {:.2} | {} | {} | {} | {} | {} | {} |",
            h.scene,
            h.undeformed_evals,
            h.nlst_default.map_or("—".into(), |(e, ok)| format!(
                "{e:.2} ({})",
                if ok { "meets" } else { "misses" }
            )),
            h.nlst
                .as_ref()
                .map_or("—".into(), |(s, e)| format!("{e:.2} ({s})")),
            fmt_opt(h.nlst_over_undeformed, 2),
            h.small_step
                .as_ref()
                .map_or("—".into(), |(s, e)| format!("{e:.2} ({s})")),
            fmt_opt(h.small_step_over_nlst, 2),
            h.naive_meets_bar
                .map_or("—".into(), |b| if b { "yes" } else { "no" }.to_string()),
        );
    }
    let geomean = |v: Vec<f64>| {
        (!v.is_empty()).then(|| (v.iter().map(|x| x.ln()).sum::<f64>() / v.len() as f64).exp())
    };
    let over_floor = geomean(
        headlines
            .iter()
            .filter_map(|h| h.nlst_over_undeformed)
            .collect(),
    );
    let over_nlst = geomean(
        headlines
            .iter()
            .filter_map(|h| h.small_step_over_nlst)
            .collect(),
    );
    let _ = writeln!(
        md,
        "\nGeometric mean over the scenes: nlst at the bar costs {}× undeformed's S evaluations \
         per pixel; small-step needs {}× nlst's to reach the same bar.",
        fmt_opt(over_floor, 2),
        fmt_opt(over_nlst, 1)
    );
    md.push_str("\n## All renders\n\n");
    md.push_str(
        "| scene | method | setting | S/px mean | S/px max | D,J/px | triangles | wall ms | \
         mismatch % | RMSE/diag | p99/diag | PSNR dB | bar |\n\
         |---|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---|\n",
    );
    for r in rows {
        let _ = writeln!(
            md,
            "| {} | {} | {} | {:.2} | {} | {:.2} | {} | {:.0} | {} | {} | {} | {} | {} |",
            r.scene,
            r.method,
            r.setting,
            r.sdf_evals_mean,
            r.sdf_evals_max,
            r.deformer_evals_mean,
            r.triangles,
            r.wall_ms,
            fmt_opt(r.mismatch_pct, 3),
            r.depth_rmse_rel
                .map_or_else(String::new, |v| format!("{v:.1e}")),
            r.depth_p99_rel
                .map_or_else(String::new, |v| format!("{v:.1e}")),
            fmt_opt(r.psnr_db, 1),
            r.meets_bar
                .map_or(String::new(), |b| if b { "yes" } else { "no" }.to_string()),
        );
    }
    write("summary.md", md)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn named_scenes_are_built_in_and_assets_overrides_them() {
        let (name, scene) = load_scene("twisted-bar", None).unwrap();
        assert_eq!(name, "twisted-bar");
        let err = format!("{:#}", load_scene("no-such-scene", None).unwrap_err());
        assert!(
            err.contains("no-such-scene") && err.contains("bent-bar, creature-ffd"),
            "the error names the built-in scenes: {err}"
        );

        // With --assets DIR the scene is DIR/NAME.ron, and nothing else.
        let dir = std::env::temp_dir().join(format!("sinew-eval-assets-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let mut changed = scene.clone();
        changed.render.width = 37;
        changed.save(&dir.join("twisted-bar.ron")).unwrap();
        let (name, from_dir) = load_scene("twisted-bar", Some(&dir)).unwrap();
        assert_eq!((name.as_str(), from_dir.render.width), ("twisted-bar", 37));
        let err = format!("{:#}", load_scene("bent-bar", Some(&dir)).unwrap_err());
        assert!(
            err.contains("bent-bar.ron"),
            "the error names the file: {err}"
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
