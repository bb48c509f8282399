//! The file loader's validation, applied to an edited scene before it enters the project.

use super::brush_path::{BrushPath, brush_mut};
use sinew_core::brush::Brush;
use sinew_core::scene::Scene;
use sinew_core::validate::ValidationError;

/// Checks `scene` with the rules [`Scene::from_ron`] applies after parsing ([`Scene::check`]).
pub fn check(scene: &Scene) -> Result<(), ValidationError> {
    scene.check()
}

/// Puts `candidate` at `path` when the scene with it passes [`check`]; otherwise leaves `scene`
/// as it was and returns the loader's error.
pub fn commit_brush(
    scene: &mut Scene,
    path: &BrushPath,
    candidate: Brush,
) -> Result<(), ValidationError> {
    let mut trial = scene.clone();
    let Some(slot) = brush_mut(&mut trial, path) else {
        return Err(sinew_core::validate::FieldPath::root()
            .error(format!("there is no brush at {}", path.field_path())));
    };
    *slot = candidate;
    check(&trial)?;
    *scene = trial;
    Ok(())
}

/// Applies `edit` to a copy of `scene` and puts the copy in its place when it passes
/// [`check`]; otherwise leaves `scene` as it was and returns the loader's error.
pub fn commit(scene: &mut Scene, edit: impl FnOnce(&mut Scene)) -> Result<(), ValidationError> {
    let mut trial = scene.clone();
    edit(&mut trial);
    check(&trial)?;
    *scene = trial;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use sinew_core::brush::Shape;

    #[test]
    fn check_refuses_what_the_loader_refuses_with_its_message() {
        let mut scene = Scene::default_scene();
        check(&scene).unwrap();
        let i = scene
            .brushes
            .iter()
            .position(|b| matches!(b.shape, Shape::Sphere { .. }))
            .unwrap();
        scene.brushes[i].shape = Shape::Sphere { radius: -1.0 };
        let err = check(&scene).unwrap_err();
        assert_eq!(
            err.to_string(),
            format!("brushes[{i}].shape.radius: must be greater than 0, found -1")
        );
        // The loader says the same of the same scene saved as text.
        let loaded = Scene::from_ron(&scene.to_ron().unwrap(), "x.ron").unwrap_err();
        assert_eq!(loaded.to_string(), format!("x.ron: {err}"));
    }

    #[test]
    fn a_refused_brush_leaves_the_scene_as_it_was() {
        let mut scene = Scene::default_scene();
        let before = scene.clone();
        let path = BrushPath::top(0);
        let mut bad = scene.brushes[0].clone();
        bad.blend = -0.5;
        let err = commit_brush(&mut scene, &path, bad).unwrap_err();
        assert_eq!(err.path, "brushes[0].blend");
        assert_eq!(scene, before);
        let mut good = scene.brushes[0].clone();
        good.blend = 0.5;
        commit_brush(&mut scene, &path, good).unwrap();
        assert_eq!(scene.brushes[0].blend, 0.5);
    }
}
