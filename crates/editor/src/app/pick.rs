//! Click to select: the brush under a pixel of the viewport.
//!
//! The pixel's ray is sphere-traced through the drawn field (hidden brushes left out); at the
//! hit, the top-level brush whose own field is nearest zero is the one whose surface is there.
//! Only undeformed views are picked this way (curved rays are not traced here yet).

use super::brush_path::{BrushPath, visible_scene};
use super::render_worker::moves_nothing;
use glam::Vec3;
use sinew_core::camera::Camera;
use sinew_core::ir::compile_brushes;
use sinew_core::scene::Scene;
use sinew_core::validate::FieldPath;
use std::collections::BTreeSet;

/// Most sphere-tracing steps of a pick ray.
const MAX_STEPS: u32 = 512;

/// The top-level brush seen at pixel (`i`, `j`) of a `width` × `height` view through `camera`;
/// `None` where the ray misses, or when the scene is deformed.
pub fn pick(
    scene: &Scene,
    hidden: &BTreeSet<BrushPath>,
    camera: &Camera,
    (width, height): (u32, u32),
    (i, j): (u32, u32),
) -> Option<BrushPath> {
    let hit = surface_point(scene, hidden, camera, (width, height), (i, j))?;
    (0..scene.brushes.len())
        .map(BrushPath::top)
        .filter(|path| !hidden.contains(path))
        .filter_map(|path| {
            let brush = &scene.brushes[path.last()];
            let own = compile_brushes(std::slice::from_ref(brush), &FieldPath::root()).ok()?;
            Some((own.distance(hit).abs(), path))
        })
        .min_by(|a, b| a.0.total_cmp(&b.0))
        .map(|(_, path)| path)
}

/// The surface point seen at pixel (`i`, `j`) of a `width` × `height` view through `camera`
/// (hidden brushes left out); `None` where the ray misses, or when the scene is deformed.
pub fn surface_point(
    scene: &Scene,
    hidden: &BTreeSet<BrushPath>,
    camera: &Camera,
    (width, height): (u32, u32),
    (i, j): (u32, u32),
) -> Option<Vec3> {
    if !moves_nothing(scene) {
        return None;
    }
    let drawn = visible_scene(scene, hidden)?;
    let program = drawn.compile().ok()?;
    let rays = camera.rays(width, height);
    trace(
        |p| program.distance(p),
        program.lipschitz,
        rays.origin(),
        rays.direction(i, j),
        scene.render.max_distance,
        rays.pixel_angle(),
    )
}

/// The first point along `origin + t·dir` where `field` is within a pixel's footprint of zero.
fn trace(
    field: impl Fn(Vec3) -> f32,
    lipschitz: f32,
    origin: Vec3,
    dir: Vec3,
    max_distance: f32,
    pixel_angle: f32,
) -> Option<Vec3> {
    let mut t = 0.0f32;
    for _ in 0..MAX_STEPS {
        let p = origin + dir * t;
        let d = field(p);
        if d.abs() < (t * pixel_angle).max(1e-4) {
            return Some(p);
        }
        t += d.abs().max(1e-5) / lipschitz.max(1.0);
        if t > max_distance {
            return None;
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;
    use sinew_core::brush::{Brush, Shape};

    /// Two balls side by side, seen from the front.
    fn two_balls() -> (Scene, Camera) {
        let mut scene = Scene::default_scene();
        scene.deformers.clear();
        scene.brushes = vec![
            Brush::new(Shape::Sphere { radius: 0.5 }).at(Vec3::new(-1.0, 0.0, 0.0)),
            Brush::new(Shape::Sphere { radius: 0.5 }).at(Vec3::new(1.0, 0.0, 0.0)),
        ];
        let camera = Camera {
            eye: Vec3::new(0.0, 0.0, 5.0),
            target: Vec3::ZERO,
            up: Vec3::Y,
            fov_y: 40.0,
        };
        (scene, camera)
    }

    #[test]
    fn a_click_picks_the_ball_under_it_and_nothing_on_the_background() {
        let (scene, camera) = two_balls();
        let none = BTreeSet::new();
        let size = (200, 100);
        // The balls' centres project to columns 72.5 and 127.5 of the middle row: x = ±1 at
        // distance 5 with a half-width of 5·tan 20°·2 = 3.64.
        let left = pick(&scene, &none, &camera, size, (73, 50));
        let right = pick(&scene, &none, &camera, size, (127, 50));
        assert_eq!(left, Some(BrushPath::top(0)));
        assert_eq!(right, Some(BrushPath::top(1)));
        assert_eq!(pick(&scene, &none, &camera, size, (100, 5)), None, "sky");
    }

    #[test]
    fn a_hidden_brush_is_seen_through() {
        let (mut scene, camera) = two_balls();
        // A third ball in front of the left one; column 65 sees it (x = -0.89 at distance 3.5)
        // and, behind it, the left ball (x = -1.27 at distance 5).
        scene
            .brushes
            .push(Brush::new(Shape::Sphere { radius: 0.3 }).at(Vec3::new(-1.0, 0.0, 1.5)));
        let size = (200, 100);
        let shown = BTreeSet::new();
        assert_eq!(
            pick(&scene, &shown, &camera, size, (65, 50)),
            Some(BrushPath::top(2))
        );
        let hidden: BTreeSet<_> = [BrushPath::top(2)].into();
        assert_eq!(
            pick(&scene, &hidden, &camera, size, (65, 50)),
            Some(BrushPath::top(0))
        );
    }
}
