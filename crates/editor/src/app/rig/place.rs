//! Where a joint added by a click goes: inside the shape, halfway between where the pixel's ray
//! enters the surface and where it leaves it again (an undeformed view: the ray is straight).

use glam::Vec3;
use sinew_core::scene::Scene;

/// Steps inside the shape are at least this long (world units), so a ray grazing the surface
/// ends.
const MIN_STEP: f32 = 1e-4;
/// The march gives up after this many steps (the midpoint is then taken to where it reached).
const MAX_STEPS: usize = 4096;

/// Why no place was found.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PlaceError {
    /// The scene's brushes did not compile.
    #[error("{0}")]
    Compile(String),
}

/// The point halfway between `entry` (a surface point of `scene`'s undeformed shape, hit by
/// the ray along unit `dir`) and where that ray leaves the shape. The ray is marched through the
/// inside by the field's distance over its Lipschitz bound (a step never crosses the far
/// surface), then the exit is refined by bisection.
pub fn inside(scene: &Scene, entry: Vec3, dir: Vec3) -> Result<Vec3, PlaceError> {
    let program = scene
        .compile()
        .map_err(|e| PlaceError::Compile(e.to_string()))?;
    let lipschitz = program.lipschitz.max(1e-6);
    let max_distance = scene.render.max_distance;
    let mut t = MIN_STEP;
    let mut inside_t = 0.0;
    for _ in 0..MAX_STEPS {
        if t > max_distance {
            break;
        }
        let d = program.distance(entry + dir * t);
        if d > 0.0 {
            // Bisect between the last point inside and this one outside.
            let (mut lo, mut hi) = (inside_t, t);
            for _ in 0..24 {
                let mid = 0.5 * (lo + hi);
                if program.distance(entry + dir * mid) > 0.0 {
                    hi = mid;
                } else {
                    lo = mid;
                }
            }
            return Ok(entry + dir * (0.5 * (lo + hi) * 0.5));
        }
        inside_t = t;
        t += (-d / lipschitz).max(MIN_STEP);
    }
    Ok(entry + dir * (inside_t * 0.5))
}

#[cfg(test)]
mod tests {
    use super::*;
    use sinew_core::brush::{Brush, Shape, Transform};

    #[test]
    fn a_ray_through_a_sphere_gets_the_midpoint_of_its_chord() {
        let mut scene = Scene::default_scene();
        scene.deformers.clear();
        scene.brushes = vec![Brush {
            shape: Shape::Sphere { radius: 1.0 },
            transform: Transform {
                translation: Vec3::new(0.0, 0.5, 0.0),
                ..Transform::default()
            },
            displace: None,
            ..scene.brushes[0].clone()
        }];
        // A chord at height 0.5 + 0.6 above the centre: it enters at x = -0.8, leaves at 0.8.
        let entry = Vec3::new(-0.8, 1.1, 0.0);
        let at = inside(&scene, entry, Vec3::X).unwrap();
        assert!((at - Vec3::new(0.0, 1.1, 0.0)).length() < 1e-3, "{at}");
        // Straight through the middle: the centre.
        let at = inside(&scene, Vec3::new(0.0, 0.5, 1.0), -Vec3::Z).unwrap();
        assert!((at - Vec3::new(0.0, 0.5, 0.0)).length() < 1e-3, "{at}");
    }
}
