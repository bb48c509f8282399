//! What `sinew eval` sweeps (methods × settings), how it loads the benchmark scenes, and how a
//! render is scored against the ground truth.

use serde::Serialize;
use sinew_core::hull::HullSettings;
use sinew_core::scene::Scene;
use sinew_core::trace::method::{CurveOptions, Method, MethodRender};
use sinew_core::trace::nlst::NlstSettings;

/// The accuracy bar of the NLST issue: hit/miss disagreement on at most this fraction of pixels…
pub const BAR_MISMATCH: f64 = 0.005;
/// …and a 99th-percentile depth error on common hits of at most this fraction of the diagonal.
pub const BAR_P99: f64 = 0.001;

/// One method with one setting of its parameters.
#[derive(Debug, Clone)]
pub struct Variant {
    /// What to render with.
    pub method: Method,
    /// Hull and subdivision settings (curved methods only).
    pub curve: CurveOptions,
    /// The setting, as `parameter=value` pairs (empty for methods without parameters).
    pub setting: String,
    /// Whether this point is on the method's main parameter sweep (drawn as its curve); the
    /// other points vary a secondary parameter and are drawn as markers only.
    pub primary: bool,
}

impl Variant {
    fn new(method: Method, setting: impl Into<String>) -> Self {
        Self {
            method,
            curve: CurveOptions::default(),
            setting: setting.into(),
            primary: true,
        }
    }

    fn nlst(rk: f32, curve: CurveOptions, newton: bool, setting: String, primary: bool) -> Self {
        Self {
            method: Method::Nlst(NlstSettings {
                rk_tolerance: rk,
                newton_start: newton,
                ..NlstSettings::default()
            }),
            curve,
            setting,
            primary,
        }
    }

    /// The method's name as `sinew render --method` spells it.
    pub fn name(&self) -> &'static str {
        self.method.name()
    }
}

fn curve(hull_res: u32, subdiv_px: f32) -> CurveOptions {
    CurveOptions {
        hull: HullSettings {
            resolution: hull_res,
            ..HullSettings::default()
        },
        subdivision_px: subdiv_px,
        ..CurveOptions::default()
    }
}

/// The sweep: every method of `sinew render` (except `volume`, which draws a density, not a
/// surface) over its parameter. `quick` keeps a few settings per method.
pub fn variants(quick: bool) -> Vec<Variant> {
    let default_hull = HullSettings::default().resolution;
    let mut out = vec![
        Variant::new(Method::Undeformed, ""),
        Variant::new(Method::Naive, "step_scale=1"),
    ];
    let scales: &[f32] = if quick {
        &[0.25, 0.125, 0.0625, 0.03125]
    } else {
        &[0.5, 0.25, 0.125, 0.0625, 0.03125]
    };
    for &s in scales {
        out.push(Variant::new(
            Method::SmallStep { step_scale: s },
            format!("step_scale={s}"),
        ));
    }
    let meshes: &[u32] = if quick { &[64] } else { &[32, 64, 128, 192] };
    for &r in meshes {
        out.push(Variant::new(
            Method::Mesh { resolution: r },
            format!("mesh_res={r}"),
        ));
    }
    let tolerances: &[f32] = if quick {
        &[0.4, 0.1]
    } else {
        &[0.8, 0.4, 0.2, 0.1, 0.05, 0.025]
    };
    for &rk in tolerances {
        out.push(Variant::nlst(
            rk,
            CurveOptions::default(),
            true,
            format!("rk_tol={rk}"),
            true,
        ));
    }
    // Secondary parameters of nlst, each varied alone around the default (rk_tol 0.1).
    out.push(Variant::nlst(
        0.1,
        CurveOptions::default(),
        false,
        "rk_tol=0.1 newton=off".into(),
        false,
    ));
    out.push(Variant::nlst(
        0.1,
        curve(default_hull, 0.0),
        true,
        "rk_tol=0.1 subdiv_px=0".into(),
        false,
    ));
    if !quick {
        for px in [2.0f32, 0.5, 0.1] {
            out.push(Variant::nlst(
                0.1,
                curve(default_hull, px),
                true,
                format!("rk_tol=0.1 subdiv_px={px}"),
                false,
            ));
        }
        for res in [16u32, 48] {
            out.push(Variant::nlst(
                0.1,
                curve(res, 1.0),
                true,
                format!("rk_tol=0.1 hull_res={res}"),
                false,
            ));
        }
    }
    let plus: &[f32] = if quick { &[0.1] } else { &[0.4, 0.1, 0.025] };
    for &rk in plus {
        out.push(Variant::new(
            Method::Nlst(NlstSettings {
                rk_tolerance: rk,
                ..NlstSettings::plus()
            }),
            format!("rk_tol={rk}"),
        ));
    }
    out
}

/// Prepares a scene for the evaluation: `size`² pixels, the accuracy tests' hit threshold (0.005
/// pixel footprints, so the tracers' stopping bias is far below the bar) and iteration budget.
pub fn prepare(scene: &mut Scene, size: u32) {
    scene.render.width = size;
    scene.render.height = size;
    scene.render.hit_threshold = 0.005;
    scene.render.max_iterations = 1024;
}

/// Error of a render against the ground truth.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct Error {
    /// Pixels where one hits and the other misses, in percent.
    pub mismatch_pct: f64,
    /// Root mean square depth error on common hits, as a fraction of the bounds diagonal.
    pub depth_rmse_rel: f64,
    /// 99th-percentile depth error on common hits, as a fraction of the bounds diagonal.
    pub depth_p99_rel: f64,
    /// Peak signal-to-noise ratio of the 8-bit sRGB image, in dB (capped at 99 for identical
    /// images).
    pub psnr_db: f64,
    /// Whether the render meets the accuracy bar.
    pub meets_bar: bool,
}

/// Scores `a` against `truth`: hit/miss mismatch, depth RMSE and 99th percentile relative to
/// `diagonal`, and image PSNR. The evaluation and the accuracy tests both judge by it.
pub fn compare(diagonal: f64, a: &MethodRender, truth: &MethodRender) -> Error {
    let mut mismatch = 0usize;
    let mut errors = Vec::new();
    for (x, y) in a.render.depth.iter().zip(&truth.render.depth) {
        match (x.is_finite(), y.is_finite()) {
            (true, true) => errors.push(((x - y).abs() as f64) / diagonal),
            (false, false) => {}
            _ => mismatch += 1,
        }
    }
    errors.sort_by(f64::total_cmp);
    let p99 = errors
        .get(((errors.len().max(1) - 1) as f64 * 0.99) as usize)
        .copied()
        .unwrap_or(0.0);
    let rmse = (errors.iter().map(|e| e * e).sum::<f64>() / errors.len().max(1) as f64).sqrt();
    let (ia, ib) = (a.render.to_srgb8(), truth.render.to_srgb8());
    let mse = ia
        .iter()
        .zip(&ib)
        .map(|(&p, &q)| (p as f64 - q as f64).powi(2))
        .sum::<f64>()
        / ia.len().max(1) as f64;
    let psnr = if mse > 0.0 {
        (10.0 * (255.0f64 * 255.0 / mse).log10()).min(99.0)
    } else {
        99.0
    };
    let fraction = mismatch as f64 / a.render.depth.len().max(1) as f64;
    Error {
        mismatch_pct: fraction * 100.0,
        depth_rmse_rel: rmse,
        depth_p99_rel: p99,
        psnr_db: psnr,
        meets_bar: fraction <= BAR_MISMATCH && p99 <= BAR_P99,
    }
}
