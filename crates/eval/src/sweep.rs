//! What `sinew eval` sweeps (methods × settings) and how it prepares the benchmark scenes; renders
//! are scored against the ground truth by `sinew_core::image::metrics`.

use sinew_core::hull::HullSettings;
use sinew_core::scene::Scene;
use sinew_core::trace::method::{CurveOptions, Method};
use sinew_core::trace::nlst::NlstSettings;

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
        subdivision_px: subdiv_px,
        ..CurveOptions::default()
    }
    .with_hull_resolution(hull_res)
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
