//! The properties panel: every authored field of the selected brush, edited on a copy that
//! enters the project only when the loader's validation accepts it. A refused value is shown
//! with the loader's message under its field.

use super::add_menu::kind_name;
use super::brush_path::brush;
use super::check::commit_brush;
use super::editor_state::EditorState;
use super::outliner::{OPS, display_name};
use super::rig::weights::Weights;
use eframe::egui;
use glam::Vec3;
use sinew_core::brush::{Brush, Shape};
use sinew_core::scene::Scene;
use sinew_core::validate::ValidationError;

/// Draws the panel; a valid edit goes into `scene`, a refused one into `state.field_error`. In
/// the rigging modes it shows the skeleton and its `weights`.
pub fn properties_ui(
    ui: &mut egui::Ui,
    scene: &mut Scene,
    state: &mut EditorState,
    weights: &mut Weights,
) {
    ui.heading("Properties");
    ui.separator();
    let Some(path) = state.selection.clone() else {
        if super::rig::panel::skeleton_panel_ui(ui, scene, state, weights) {
            return;
        }
        ui.label("Nothing selected: click a brush in the outliner, or add one with Shift+A.");
        error_ui(ui, state.field_error.as_ref());
        return;
    };
    let Some(original) = brush(scene, &path).cloned() else {
        ui.label("The selected brush is gone.");
        return;
    };
    let mut candidate = original.clone();
    let mut fields = Fields {
        base: path.field_path(),
        error: state.field_error.clone(),
    };
    fields_grid(ui, "brush fields", &mut fields, |ui, fields| {
        brush_fields_ui(ui, fields, &mut candidate);
    });
    if candidate != original {
        state.field_error = commit_brush(scene, &path, candidate).err();
    }
}

/// A scrolled two-column grid of `rows`, with the refused value's message below it when no row
/// showed it.
pub(super) fn fields_grid(
    ui: &mut egui::Ui,
    id: &str,
    fields: &mut Fields,
    rows: impl FnOnce(&mut egui::Ui, &mut Fields),
) {
    let error = fields.error.clone();
    egui::ScrollArea::vertical()
        .auto_shrink([false, false])
        .show(ui, |ui| {
            egui::Grid::new(id)
                .num_columns(2)
                .spacing([8.0, 4.0])
                .show(ui, |ui| rows(ui, fields));
            if fields.error_unplaced() {
                error_ui(ui, error.as_ref());
            }
        });
}

pub(super) fn error_ui(ui: &mut egui::Ui, error: Option<&ValidationError>) {
    if let Some(e) = error {
        ui.colored_label(ui.visuals().error_fg_color, e.to_string());
    }
}

/// Rows of the properties grid, each knowing the loader's field path of its value so a refused
/// value's message lands under its own row.
pub(super) struct Fields {
    /// The loader's path of the brush (or deformer), e.g. `brushes[3]`.
    pub(super) base: String,
    /// The refused value's error, until a row shows it.
    pub(super) error: Option<ValidationError>,
}

impl Fields {
    /// The message under the row of `field` when the refused value is there.
    pub(super) fn error_row(&mut self, ui: &mut egui::Ui, field: &str) {
        let here = format!("{}.{field}", self.base);
        if self.error.as_ref().is_some_and(|e| e.path == here) {
            let e = self.error.take().expect("checked above");
            ui.label("");
            ui.colored_label(ui.visuals().error_fg_color, e.message)
                .on_hover_text(e.path);
            ui.end_row();
        }
    }

    /// Whether a refused value has no row in this brush (it is elsewhere in the scene).
    pub(super) fn error_unplaced(&self) -> bool {
        self.error.is_some()
    }

    /// A labelled number; `field` is its path below the brush, e.g. `shape.radius`.
    pub(super) fn number(
        &mut self,
        ui: &mut egui::Ui,
        field: &str,
        value: &mut f32,
        speed: f64,
        hint: &str,
    ) {
        let label = ui.label(last_segment(field)).on_hover_text(hint);
        ui.add(egui::DragValue::new(value).speed(speed).max_decimals(4))
            .labelled_by(label.id)
            .on_hover_text(hint);
        ui.end_row();
        self.error_row(ui, field);
    }

    /// A labelled vector, one number per axis.
    pub(super) fn vector(
        &mut self,
        ui: &mut egui::Ui,
        field: &str,
        value: &mut Vec3,
        speed: f64,
        hint: &str,
    ) {
        let name = last_segment(field);
        ui.label(name).on_hover_text(hint);
        ui.horizontal(|ui| {
            for (axis, v) in
                ["x", "y", "z"]
                    .into_iter()
                    .zip([&mut value.x, &mut value.y, &mut value.z])
            {
                ui.add(
                    egui::DragValue::new(v)
                        .speed(speed)
                        .max_decimals(4)
                        .prefix(format!("{axis} ")),
                )
                .accessible_name(format!("{name} {axis}"))
                .on_hover_text(hint);
            }
        });
        ui.end_row();
        self.error_row(ui, field);
    }
}

fn last_segment(field: &str) -> &str {
    field.rsplit('.').next().unwrap_or(field)
}

fn brush_fields_ui(ui: &mut egui::Ui, fields: &mut Fields, brush: &mut Brush) {
    let label = ui.label("name");
    let hint = display_name(brush);
    ui.add(egui::TextEdit::singleline(&mut brush.name).hint_text(hint))
        .labelled_by(label.id);
    ui.end_row();

    ui.label("shape");
    ui.label(kind_name(&brush.shape).0);
    ui.end_row();
    shape_fields_ui(ui, fields, &mut brush.shape);

    section(ui, "Transform");
    let t = &mut brush.transform;
    fields.vector(
        ui,
        "transform.translation",
        &mut t.translation,
        0.01,
        "Position of the brush's origin",
    );
    fields.vector(
        ui,
        "transform.rotation",
        &mut t.rotation,
        0.5,
        "Euler angles in degrees, about x, then y, then z",
    );
    fields.number(
        ui,
        "transform.scale",
        &mut t.scale,
        0.005,
        "Uniform scale; must be greater than 0",
    );

    section(ui, "Material and join");
    let label = ui.label("color");
    let mut rgb = brush.color.to_array();
    let picked = ui
        .color_edit_button_rgb(&mut rgb)
        .labelled_by(label.id)
        .on_hover_text("Linear RGB, each channel in [0, 1]");
    // The picker converts through sRGB bytes; write back only what the person changed, so
    // showing a colour never nudges it.
    if picked.changed() {
        brush.color = Vec3::from_array(rgb);
    }
    ui.end_row();
    fields.error_row(ui, "color");

    let label = ui.label("op");
    let current = OPS.iter().find(|(o, _, _)| *o == brush.op);
    egui::ComboBox::from_id_salt("properties op")
        .selected_text(current.map_or("?", |(_, _, name)| *name))
        .show_ui(ui, |ui| {
            for (op, symbol, name) in OPS {
                ui.selectable_value(&mut brush.op, op, format!("{symbol} {name}"));
            }
        })
        .response
        .labelled_by(label.id)
        .on_hover_text("How this brush joins the brushes before it (ignored for the first)");
    ui.end_row();
    fields.number(
        ui,
        "blend",
        &mut brush.blend,
        0.005,
        "Smooth blend radius of the join in world units; 0 joins sharply",
    );

    let label = ui.label("shell");
    let mut has_shell = brush.shell.is_some();
    ui.horizontal(|ui| {
        ui.checkbox(&mut has_shell, "")
            .labelled_by(label.id)
            .on_hover_text("Hollow the shape into a shell");
        match (has_shell, brush.shell) {
            (true, None) => brush.shell = Some(0.05),
            (false, Some(_)) => brush.shell = None,
            _ => {}
        }
        if let Some(thickness) = &mut brush.shell {
            ui.add(egui::DragValue::new(thickness).speed(0.002).max_decimals(4))
                .accessible_name("shell thickness")
                .on_hover_text("Thickness in world units; must be greater than 0");
        }
    });
    ui.end_row();
    fields.error_row(ui, "shell");

    if brush.repeat.is_some() || brush.displace.is_some() {
        section(ui, "Modifiers (edit in the file)");
        if let Some(r) = &brush.repeat {
            ui.label("repeat");
            ui.label(format!("period {}, count {}", r.period, r.count));
            ui.end_row();
        }
        if let Some(d) = &brush.displace {
            ui.label("displace");
            ui.label(format!(
                "amplitude {}, frequency {}, {} octaves",
                d.amplitude, d.frequency, d.octaves
            ));
            ui.end_row();
        }
    }
}

pub(super) fn section(ui: &mut egui::Ui, title: &str) {
    ui.end_row();
    ui.strong(title);
    ui.end_row();
}

/// The parameters of each primitive, with the loader's rule of each in its hint.
fn shape_fields_ui(ui: &mut egui::Ui, fields: &mut Fields, shape: &mut Shape) {
    const LEN: f64 = 0.005;
    match shape {
        Shape::Sphere { radius } => {
            fields.number(
                ui,
                "shape.radius",
                radius,
                LEN,
                "Radius; must be greater than 0",
            );
        }
        Shape::Box { half_size } => {
            fields.vector(
                ui,
                "shape.half_size",
                half_size,
                LEN,
                "Half the edge lengths; each greater than 0",
            );
        }
        Shape::RoundedBox { half_size, radius } => {
            fields.vector(
                ui,
                "shape.half_size",
                half_size,
                LEN,
                "Half the edge lengths, rounding included; each greater than 0",
            );
            fields.number(
                ui,
                "shape.radius",
                radius,
                LEN,
                "Edge rounding; from 0 to the smallest half size",
            );
        }
        Shape::Capsule { a, b, radius } => {
            fields.vector(ui, "shape.a", a, LEN, "First end of the segment");
            fields.vector(ui, "shape.b", b, LEN, "Second end of the segment");
            fields.number(
                ui,
                "shape.radius",
                radius,
                LEN,
                "Radius around the segment; must be greater than 0",
            );
        }
        Shape::Cylinder {
            radius,
            half_height,
        } => {
            fields.number(
                ui,
                "shape.radius",
                radius,
                LEN,
                "Radius; must be greater than 0",
            );
            fields.number(
                ui,
                "shape.half_height",
                half_height,
                LEN,
                "Half the height; must be greater than 0",
            );
        }
        Shape::Cone {
            radius_bottom,
            radius_top,
            half_height,
        } => {
            fields.number(
                ui,
                "shape.radius_bottom",
                radius_bottom,
                LEN,
                "Radius at the bottom; not negative",
            );
            fields.number(
                ui,
                "shape.radius_top",
                radius_top,
                LEN,
                "Radius at the top; not negative (0: pointed)",
            );
            fields.number(
                ui,
                "shape.half_height",
                half_height,
                LEN,
                "Half the height; must be greater than 0",
            );
            // The rule over both radii is reported on the shape itself.
            fields.error_row(ui, "shape");
        }
        Shape::Torus {
            major_radius,
            minor_radius,
        } => {
            fields.number(
                ui,
                "shape.major_radius",
                major_radius,
                LEN,
                "Centre to the middle of the tube; must be greater than 0",
            );
            fields.number(
                ui,
                "shape.minor_radius",
                minor_radius,
                LEN,
                "Radius of the tube; must be greater than 0",
            );
        }
        Shape::Ellipsoid { radii } => {
            fields.vector(
                ui,
                "shape.radii",
                radii,
                LEN,
                "Semi-axes; each greater than 0",
            );
        }
        Shape::Plane => {
            ui.label("");
            ui.label("the half-space y <= 0 of the brush frame");
            ui.end_row();
        }
        Shape::Group { brushes } => {
            ui.label("");
            ui.label(format!(
                "{} brushes (select them in the outliner)",
                brushes.len()
            ));
            ui.end_row();
        }
    }
}
