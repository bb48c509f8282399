//! The Add menu (Shift+A in the viewport, or Add in the menu bar): one entry per primitive.

use super::actions::Action;
use eframe::egui;
use glam::Vec3;
use sinew_core::brush::{Brush, Shape};

/// Every primitive the Add menu offers, with the size a new brush gets.
pub fn primitives() -> [Shape; 10] {
    [
        Shape::Sphere { radius: 0.5 },
        Shape::Box {
            half_size: Vec3::splat(0.4),
        },
        Shape::RoundedBox {
            half_size: Vec3::splat(0.4),
            radius: 0.1,
        },
        Shape::Capsule {
            a: Vec3::new(0.0, -0.4, 0.0),
            b: Vec3::new(0.0, 0.4, 0.0),
            radius: 0.25,
        },
        Shape::Cylinder {
            radius: 0.35,
            half_height: 0.4,
        },
        Shape::Cone {
            radius_bottom: 0.4,
            radius_top: 0.0,
            half_height: 0.5,
        },
        Shape::Torus {
            major_radius: 0.5,
            minor_radius: 0.15,
        },
        Shape::Ellipsoid {
            radii: Vec3::new(0.6, 0.4, 0.3),
        },
        Shape::Plane,
        Shape::Group {
            brushes: vec![Brush::new(Shape::Sphere { radius: 0.5 })],
        },
    ]
}

/// The kind of `shape` as the Add menu names it ("Rounded box") and in lower case for brush
/// names ("rounded box"); the one place that names each primitive.
pub fn kind_name(shape: &Shape) -> (&'static str, &'static str) {
    match shape {
        Shape::Sphere { .. } => ("Sphere", "sphere"),
        Shape::Box { .. } => ("Box", "box"),
        Shape::RoundedBox { .. } => ("Rounded box", "rounded box"),
        Shape::Capsule { .. } => ("Capsule", "capsule"),
        Shape::Cylinder { .. } => ("Cylinder", "cylinder"),
        Shape::Cone { .. } => ("Cone", "cone"),
        Shape::Torus { .. } => ("Torus", "torus"),
        Shape::Ellipsoid { .. } => ("Ellipsoid", "ellipsoid"),
        Shape::Plane => ("Plane", "plane"),
        Shape::Group { .. } => ("Group", "group"),
    }
}

/// The menu entries; a click closes the menu and returns the action.
pub fn add_menu_ui(ui: &mut egui::Ui) -> Option<Action> {
    let mut action = None;
    for shape in primitives() {
        if ui.button(kind_name(&shape).0).clicked() {
            action = Some(Action::Add(shape));
        }
    }
    action
}

/// The Shift+A popup at the pointer, while `at` holds its position; closes on a pick, Escape or a
/// click elsewhere.
pub fn add_popup_ui(ctx: &egui::Context, at: &mut Option<egui::Pos2>) -> Option<Action> {
    let pos = (*at)?;
    let area = egui::Area::new(egui::Id::unique("sinew add popup"))
        .order(egui::Order::Foreground)
        .fixed_pos(pos)
        .show(ctx, |ui| {
            egui::Frame::popup(ui.style())
                .show(ui, |ui| {
                    ui.strong("Add");
                    ui.separator();
                    add_menu_ui(ui)
                })
                .inner
        });
    let clicked_elsewhere = area.response.clicked_elsewhere();
    let escape = ctx.input(|i| i.key_pressed(egui::Key::Escape));
    if area.inner.is_some() || clicked_elsewhere || escape {
        *at = None;
    }
    area.inner
}

#[cfg(test)]
mod tests {
    use super::*;
    use sinew_core::validate::{FieldPath, Validate};

    #[test]
    fn every_primitive_is_offered_once_and_valid() {
        let kinds: std::collections::HashSet<_> =
            primitives().iter().map(std::mem::discriminant).collect();
        // One entry per kind of shape: this count is the number of `Shape` variants, which the
        // exhaustive match in `kind_name` keeps honest when core adds one.
        assert_eq!(kinds.len(), primitives().len());
        assert_eq!(kinds.len(), 10);
        for shape in primitives() {
            shape
                .validate(&FieldPath::root())
                .unwrap_or_else(|e| panic!("{}: {e}", kind_name(&shape).0));
        }
    }
}
