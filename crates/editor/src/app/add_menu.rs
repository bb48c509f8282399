//! The Add menu (Shift+A in the viewport, or Add in the menu bar): one entry per primitive.

use super::actions::Action;
use eframe::egui;
use glam::Vec3;
use sinew_core::brush::{Brush, Shape};

/// Every primitive the Add menu offers, by its menu name, with the size a new brush gets.
pub fn primitives() -> [(&'static str, Shape); 10] {
    [
        ("Sphere", Shape::Sphere { radius: 0.5 }),
        (
            "Box",
            Shape::Box {
                half_size: Vec3::splat(0.4),
            },
        ),
        (
            "Rounded box",
            Shape::RoundedBox {
                half_size: Vec3::splat(0.4),
                radius: 0.1,
            },
        ),
        (
            "Capsule",
            Shape::Capsule {
                a: Vec3::new(0.0, -0.4, 0.0),
                b: Vec3::new(0.0, 0.4, 0.0),
                radius: 0.25,
            },
        ),
        (
            "Cylinder",
            Shape::Cylinder {
                radius: 0.35,
                half_height: 0.4,
            },
        ),
        (
            "Cone",
            Shape::Cone {
                radius_bottom: 0.4,
                radius_top: 0.0,
                half_height: 0.5,
            },
        ),
        (
            "Torus",
            Shape::Torus {
                major_radius: 0.5,
                minor_radius: 0.15,
            },
        ),
        (
            "Ellipsoid",
            Shape::Ellipsoid {
                radii: Vec3::new(0.6, 0.4, 0.3),
            },
        ),
        ("Plane", Shape::Plane),
        (
            "Group",
            Shape::Group {
                brushes: vec![Brush::new(Shape::Sphere { radius: 0.5 }).colored(Vec3::splat(0.8))],
            },
        ),
    ]
}

/// The menu entries; a click closes the menu and returns the action.
pub fn add_menu_ui(ui: &mut egui::Ui) -> Option<Action> {
    let mut action = None;
    for (name, shape) in primitives() {
        if ui.button(name).clicked() {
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
        let kinds: std::collections::HashSet<_> = primitives()
            .iter()
            .map(|(_, shape)| std::mem::discriminant(shape))
            .collect();
        // One entry per kind of shape: this count is the number of `Shape` variants, which the
        // exhaustive match in `outliner::display_name` keeps honest when core adds one.
        assert_eq!(kinds.len(), primitives().len());
        assert_eq!(kinds.len(), 10);
        for (name, shape) in primitives() {
            shape
                .validate(&FieldPath::root())
                .unwrap_or_else(|e| panic!("{name}: {e}"));
        }
    }
}
