//! The deformer stack panel: the scene's deformers in the order they act, with add, reorder,
//! duplicate and delete, and every parameter of the selected one. Each change is made on a copy
//! that enters the project only when the loader's validation accepts it ([`commit`]); a refused
//! value is shown with the loader's message under its field.
//!
//! The scene format has no enabled flag, so a deformer is disabled the way a brush is hidden:
//! [`EditorState::hidden_deformers`] leaves it out of the viewport's scene only.

use super::actions::selection_bounds;
use super::check::commit;
use super::editor_state::EditorState;
use super::properties::{Fields, error_ui, fields_grid, section};
use crate::counted::counted;
use eframe::egui;
use glam::{Mat3, Vec3};
use sinew_core::bounds::Aabb;
use sinew_core::deform::{
    Bend, Deformer, Falloff, Ffd, Kelvinlet, KelvinletBrush, Normalization, SkinMode, Twist,
};
use sinew_core::scene::Scene;
use std::f32::consts::FRAC_PI_2;

/// The kinds of deformer the Add menu offers (a skin comes with rigging, not built yet).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DeformerKind {
    /// Barr's twist along the scene's long axis.
    Twist,
    /// Barr's bend along the scene's long axis.
    Bend,
    /// A Kelvinlet grab at the selected brush (or the scene's centre).
    Kelvinlet,
    /// An FFD lattice fitted around the selected brushes (or the scene).
    Ffd,
}

impl DeformerKind {
    /// Every kind, in menu order.
    pub const ALL: [Self; 4] = [Self::Twist, Self::Bend, Self::Kelvinlet, Self::Ffd];

    /// The menu entry's name.
    pub fn name(self) -> &'static str {
        match self {
            Self::Twist => "Twist",
            Self::Bend => "Bend",
            Self::Kelvinlet => "Kelvinlet grab",
            Self::Ffd => "FFD lattice",
        }
    }
}

/// The Add > Deformer entries; a click returns the kind.
pub fn add_deformer_menu_ui(ui: &mut egui::Ui) -> Option<DeformerKind> {
    let mut picked = None;
    for kind in DeformerKind::ALL {
        if ui.button(kind.name()).clicked() {
            picked = Some(kind);
        }
    }
    picked
}

/// The box new deformers are fitted to: the selected brushes' ([`selection_bounds`], for a
/// Kelvinlet or a lattice) or the scene's brushes, or the unit box when there is nothing finite
/// to fit.
fn fit_bounds(scene: &Scene, state: &EditorState, at_selection: bool) -> Aabb {
    let selected = at_selection
        .then(|| selection_bounds(scene, state))
        .flatten();
    selected
        .or_else(|| scene.compile().ok().map(|p| p.bounds))
        .filter(|b| b.is_finite() && !b.is_empty())
        .unwrap_or(Aabb::new(Vec3::splat(-1.0), Vec3::splat(1.0)))
}

/// A new deformer of `kind` with defaults placed around the selection or the scene.
pub fn new_deformer(scene: &Scene, state: &EditorState, kind: DeformerKind) -> Deformer {
    let at_selection = matches!(kind, DeformerKind::Kelvinlet | DeformerKind::Ffd);
    let bounds = fit_bounds(scene, state, at_selection);
    let size = bounds.size();
    let long = size.max_position();
    let axis = Vec3::AXES[long];
    let length = size[long].max(1e-3);
    match kind {
        DeformerKind::Twist => Deformer::Twist(Twist {
            origin: bounds.center(),
            axis,
            // A quarter turn over the shape's length.
            rate: FRAC_PI_2 / length,
            ..Twist::default()
        }),
        DeformerKind::Bend => Deformer::Bend(Bend {
            origin: bounds.center(),
            axis,
            towards: Vec3::AXES[(long + 1) % 3],
            rate: FRAC_PI_2 / length,
            range: [-0.5 * length, 0.5 * length],
            ..Bend::default()
        }),
        DeformerKind::Kelvinlet => {
            let radius = 0.5 * size.max_element().max(1e-3);
            Deformer::Kelvinlet(Kelvinlet {
                centre: bounds.center(),
                brush: KelvinletBrush::Grab {
                    displacement: Vec3::new(0.0, 0.25 * radius, 0.0),
                },
                radius,
                ..Kelvinlet::default()
            })
        }
        DeformerKind::Ffd => {
            let fitted = bounds.expand(0.05 * size.max_element());
            Deformer::Ffd(Ffd::at_rest(fitted.min, fitted.max, [4, 4, 4]))
        }
    }
}

/// Appends a new deformer of `kind`, selects it and shows the panel; a full stack is refused
/// with the loader's message in the status bar.
pub fn add_deformer(scene: &mut Scene, state: &mut EditorState, kind: DeformerKind) {
    let deformer = new_deformer(scene, state, kind);
    let id = deformer.id();
    match commit(scene, |s| s.deformers.push(deformer)) {
        Ok(()) => {
            state.deformer = Some(id);
            state.deformer_error = None;
            state.persisted.panels.deformers = true;
        }
        Err(e) => state.notice = Some(e.to_string()),
    }
}

/// One row's kind and short summary.
pub(super) fn summary(deformer: &Deformer) -> String {
    let v = |v: Vec3| format!("({:.2}, {:.2}, {:.2})", v.x, v.y, v.z);
    match deformer {
        Deformer::Twist(t) => format!("Twist {:.1}°/unit about {}", t.rate.to_degrees(), v(t.axis)),
        Deformer::Bend(b) => format!("Bend {:.1}°/unit along {}", b.rate.to_degrees(), v(b.axis)),
        Deformer::Kelvinlet(k) => {
            let what = BRUSHES[brush_index(&k.brush)].to_lowercase();
            format!("Kelvinlet {what} r {:.2} at {}", k.radius, v(k.centre))
        }
        Deformer::Ffd(f) => {
            let [x, y, z] = f.resolution;
            let moved = f.offsets.iter().filter(|o| **o != Vec3::ZERO).count();
            format!("FFD {x}×{y}×{z}, {moved} points moved")
        }
        Deformer::Skin(s) => format!(
            "Skin {}, {}, {}",
            counted(s.joints.len(), "joint", "joints"),
            mode_name(s.mode),
            counted(s.clips.len(), "clip", "clips")
        ),
    }
}

fn mode_name(mode: SkinMode) -> &'static str {
    match mode {
        SkinMode::Lbs => "LBS",
        SkinMode::Dqs => "DQS",
    }
}

/// A change to the stack's order or membership, asked by the panel's buttons.
enum StackEdit {
    Up(usize),
    Down(usize),
    Duplicate(usize),
    Delete(usize),
}

/// Draws the panel; valid edits go into `scene`, a refused one into `state.deformer_error`.
pub fn deformer_panel_ui(ui: &mut egui::Ui, scene: &mut Scene, state: &mut EditorState) {
    ui.heading("Deformers");
    ui.label("Applied top to bottom. Add more from Add > Deformer.");
    ui.separator();
    let selected = state
        .deformer
        .and_then(|id| scene.deformers.iter().position(|d| d.id() == id));
    if scene.deformers.is_empty() {
        ui.label("No deformers.");
    }
    for (i, deformer) in scene.deformers.iter().enumerate() {
        let id = deformer.id();
        ui.horizontal(|ui| {
            let mut shown = !state.hidden_deformers.contains(&id);
            let toggle = ui
                .checkbox(&mut shown, "")
                .accessible_name(format!("show deformer {} in the viewport", i + 1))
                .on_hover_text("Show in the viewport (the file keeps it either way)");
            if toggle.changed() {
                if shown {
                    state.hidden_deformers.remove(&id);
                } else {
                    state.hidden_deformers.insert(id);
                }
            }
            let text = format!("{}. {}", i + 1, summary(deformer));
            if ui.selectable_label(selected == Some(i), text).clicked() {
                state.deformer = Some(id);
                state.deformer_error = None;
            }
        });
    }
    let Some(i) = selected else {
        error_ui(ui, state.deformer_error.as_ref());
        return;
    };
    let last = scene.deformers.len() - 1;
    let mut edit = None;
    ui.horizontal(|ui| {
        if ui.add_enabled(i > 0, egui::Button::new("Up")).clicked() {
            edit = Some(StackEdit::Up(i));
        }
        if ui
            .add_enabled(i < last, egui::Button::new("Down"))
            .clicked()
        {
            edit = Some(StackEdit::Down(i));
        }
        if ui.button("Duplicate deformer").clicked() {
            edit = Some(StackEdit::Duplicate(i));
        }
        if ui.button("Delete deformer").clicked() {
            edit = Some(StackEdit::Delete(i));
        }
    });
    ui.weak(
        "Unticked deformers are left out of the viewport only: the scene format has no \
         enabled flag, so the file keeps them and renders apply them.",
    );
    ui.separator();
    if let Some(edit) = edit {
        apply_stack_edit(scene, state, edit);
        return;
    }
    let original = scene.deformers[i].clone();
    let mut candidate = original.clone();
    let mut fields = Fields {
        base: format!("deformers[{i}]"),
        error: state.deformer_error.clone(),
    };
    fields_grid(ui, "deformer fields", &mut fields, |ui, fields| {
        deformer_fields_ui(ui, fields, &mut candidate);
    });
    if candidate != original {
        state.deformer_error = commit(scene, |s| s.deformers[i] = candidate).err();
    }
}

fn apply_stack_edit(scene: &mut Scene, state: &mut EditorState, edit: StackEdit) {
    state.deformer_error = None;
    let result = commit(scene, |s| match edit {
        StackEdit::Up(i) => s.deformers.swap(i - 1, i),
        StackEdit::Down(i) => s.deformers.swap(i, i + 1),
        StackEdit::Duplicate(i) => {
            let copy = s.deformers[i].clone().with_fresh_ids();
            state.deformer = Some(copy.id());
            s.deformers.insert(i + 1, copy);
        }
        StackEdit::Delete(i) => {
            s.deformers.remove(i);
            state.deformer = None;
        }
    });
    if let Err(e) = result {
        state.deformer_error = Some(e);
    }
}

/// A number shown in degrees and stored in radians; written back only when the person changed
/// it, so showing it never nudges the stored value.
fn degrees(ui: &mut egui::Ui, fields: &mut Fields, field: &str, radians: &mut f32, hint: &str) {
    let mut shown = radians.to_degrees();
    let before = shown;
    fields.number(ui, field, &mut shown, 0.5, hint);
    if shown != before {
        *radians = shown.to_radians();
    }
}

/// A vector shown in degrees and stored in radians, like [`degrees`].
fn degrees_vec(
    ui: &mut egui::Ui,
    fields: &mut Fields,
    field: &str,
    radians: &mut Vec3,
    hint: &str,
) {
    let mut shown = Vec3::new(
        radians.x.to_degrees(),
        radians.y.to_degrees(),
        radians.z.to_degrees(),
    );
    let before = shown;
    fields.vector(ui, field, &mut shown, 0.5, hint);
    if shown != before {
        *radians = Vec3::new(
            shown.x.to_radians(),
            shown.y.to_radians(),
            shown.z.to_radians(),
        );
    }
}

/// A read-only row.
fn info(ui: &mut egui::Ui, label: &str, text: String) {
    ui.label(label);
    ui.label(text);
    ui.end_row();
}

/// A combo box over `options`, labelled `label`; returns the picked index when it changed.
fn combo(
    ui: &mut egui::Ui,
    label: &str,
    current: usize,
    options: &[&str],
    hint: &str,
) -> Option<usize> {
    let name = ui.label(label);
    let mut picked = current;
    egui::ComboBox::from_id_salt(("deformer combo", label))
        .selected_text(options[current])
        .show_ui(ui, |ui| {
            for (i, option) in options.iter().enumerate() {
                ui.selectable_value(&mut picked, i, *option);
            }
        })
        .response
        .labelled_by(name.id)
        .on_hover_text(hint);
    ui.end_row();
    (picked != current).then_some(picked)
}

const LEN: f64 = 0.005;

fn deformer_fields_ui(ui: &mut egui::Ui, fields: &mut Fields, deformer: &mut Deformer) {
    match deformer {
        Deformer::Twist(t) => {
            fields.vector(
                ui,
                "origin",
                &mut t.origin,
                LEN,
                "A point on the axis (world units); no turn in the plane through it",
            );
            fields.vector(
                ui,
                "axis",
                &mut t.axis,
                LEN,
                "Direction of the axis; any nonzero length",
            );
            degrees(
                ui,
                fields,
                "rate",
                &mut t.rate,
                "Turn per unit length along the axis, in degrees (stored in radians); any finite value",
            );
        }
        Deformer::Bend(b) => {
            fields.vector(
                ui,
                "origin",
                &mut b.origin,
                LEN,
                "The point of the spine where the bend angle is zero (world units)",
            );
            fields.vector(
                ui,
                "axis",
                &mut b.axis,
                LEN,
                "Direction of the spine; any nonzero length",
            );
            fields.vector(
                ui,
                "towards",
                &mut b.towards,
                LEN,
                "Direction the spine curls towards; must not be parallel to the axis",
            );
            degrees(
                ui,
                fields,
                "rate",
                &mut b.rate,
                "Curvature in degrees per unit length (stored in radians; 1 / radius of the arc)",
            );
            let label = ui.label("range");
            ui.horizontal(|ui| {
                for (end, v) in ["start", "end"].into_iter().zip(b.range.iter_mut()) {
                    ui.add(egui::DragValue::new(v).speed(LEN).max_decimals(4).prefix(format!("{end} ")))
                        .accessible_name(format!("range {end}"))
                        .on_hover_text("Stretch of the spine that bends, as distances from origin along axis; start < end");
                }
            })
            .response
            .labelled_by(label.id);
            ui.end_row();
            fields.error_row(ui, "range");
        }
        Deformer::Kelvinlet(k) => kelvinlet_fields_ui(ui, fields, k),
        Deformer::Ffd(f) => ffd_fields_ui(ui, fields, f),
        Deformer::Skin(s) => {
            info(ui, "joints", s.joints.len().to_string());
            info(ui, "mode", mode_name(s.mode).to_owned());
            let clips: Vec<_> = s.clips.iter().map(|c| c.name.clone()).collect();
            info(
                ui,
                "clips",
                if clips.is_empty() {
                    "none".to_owned()
                } else {
                    clips.join(", ")
                },
            );
            info(
                ui,
                "",
                "Skins are read-only here (rigging is not built yet)".to_owned(),
            );
        }
    }
}

const BRUSHES: [&str; 4] = ["Grab", "Twist", "Scale", "Pinch"];

/// The position of `brush`'s kind in [`BRUSHES`].
fn brush_index(brush: &KelvinletBrush) -> usize {
    match brush {
        KelvinletBrush::Grab { .. } => 0,
        KelvinletBrush::Twist { .. } => 1,
        KelvinletBrush::Scale { .. } => 2,
        KelvinletBrush::Pinch { .. } => 3,
    }
}
const FALLOFFS: [&str; 3] = ["Single", "Bi-scale", "Tri-scale"];
const NORMALIZATIONS: [&str; 2] = ["At the centre", "Physical"];

fn kelvinlet_fields_ui(ui: &mut egui::Ui, fields: &mut Fields, k: &mut Kelvinlet) {
    fields.vector(
        ui,
        "centre",
        &mut k.centre,
        LEN,
        "Centre of the brush (world units)",
    );
    let current = brush_index(&k.brush);
    if let Some(picked) = combo(
        ui,
        "brush",
        current,
        &BRUSHES,
        "What the brush does at its centre",
    ) {
        k.brush = match picked {
            0 => KelvinletBrush::Grab {
                displacement: Vec3::new(0.0, 0.25 * k.radius, 0.0),
            },
            1 => KelvinletBrush::Twist {
                rotation: Vec3::new(0.0, FRAC_PI_2 * 0.5, 0.0),
            },
            2 => KelvinletBrush::Scale { rate: 0.2 },
            _ => KelvinletBrush::Pinch {
                matrix: Mat3::from_diagonal(Vec3::new(0.2, -0.2, 0.0)),
            },
        };
    }
    match &mut k.brush {
        KelvinletBrush::Grab { displacement } => fields.vector(
            ui,
            "brush.displacement",
            displacement,
            LEN,
            "Displacement of the centre in world units (the force, with physical normalization)",
        ),
        KelvinletBrush::Twist { rotation } => degrees_vec(
            ui,
            fields,
            "brush.rotation",
            rotation,
            "Axis times angle of the turn at the centre, in degrees (stored in radians)",
        ),
        KelvinletBrush::Scale { rate } => fields.number(
            ui,
            "brush.rate",
            rate,
            0.005,
            "Relative growth at the centre (negative shrinks); any finite value",
        ),
        KelvinletBrush::Pinch { matrix } => pinch_ui(ui, fields, matrix),
    }
    fields.number(
        ui,
        "radius",
        &mut k.radius,
        LEN,
        "Size of the brush tip in world units; must be greater than 0",
    );
    let current = match k.falloff {
        Falloff::Single => 0,
        Falloff::BiScale { .. } => 1,
        Falloff::TriScale { .. } => 2,
    };
    if let Some(picked) = combo(
        ui,
        "falloff",
        current,
        &FALLOFFS,
        "How fast the effect dies away with distance",
    ) {
        k.falloff = match picked {
            0 => Falloff::Single,
            1 => Falloff::BiScale {
                outer_radius: 2.0 * k.radius,
            },
            _ => Falloff::TriScale {
                middle_radius: 1.5 * k.radius,
                outer_radius: 2.0 * k.radius,
            },
        };
    }
    match &mut k.falloff {
        Falloff::Single => {}
        Falloff::BiScale { outer_radius } => fields.number(
            ui,
            "falloff.outer_radius",
            outer_radius,
            LEN,
            "Second radius (world units); greater than radius",
        ),
        Falloff::TriScale {
            middle_radius,
            outer_radius,
        } => {
            fields.number(
                ui,
                "falloff.middle_radius",
                middle_radius,
                LEN,
                "Second radius (world units); greater than radius",
            );
            fields.number(
                ui,
                "falloff.outer_radius",
                outer_radius,
                LEN,
                "Third radius (world units); greater than middle_radius",
            );
        }
    }
    let current = usize::from(k.normalization == Normalization::Physical);
    if let Some(picked) = combo(
        ui,
        "normalization",
        current,
        &NORMALIZATIONS,
        "At the centre: the amount is what happens at the centre. Physical: it is the force on a material of the shear modulus",
    ) {
        k.normalization = if picked == 0 {
            Normalization::Centre
        } else {
            Normalization::Physical
        };
    }
    fields.number(
        ui,
        "shear_modulus",
        &mut k.shear_modulus,
        0.01,
        "Stiffness μ of the material (matters only with physical normalization); greater than 0",
    );
    fields.number(
        ui,
        "poisson_ratio",
        &mut k.poisson_ratio,
        0.005,
        "Poisson ratio ν in (-1, 0.5]; 0.5 is incompressible",
    );
}

/// The pinch matrix as its five free entries: symmetric and traceless by construction.
fn pinch_ui(ui: &mut egui::Ui, fields: &mut Fields, matrix: &mut Mat3) {
    let mut m = *matrix;
    let mut entries = [m.x_axis.x, m.y_axis.y, m.y_axis.x, m.z_axis.x, m.z_axis.y];
    let before = entries;
    for (name, v) in ["xx", "yy", "xy", "xz", "yz"]
        .into_iter()
        .zip(entries.iter_mut())
    {
        let label = ui.label(format!("pinch {name}"));
        ui.add(egui::DragValue::new(v).speed(0.005).max_decimals(4))
            .labelled_by(label.id)
            .on_hover_text(
                "Stretch at the centre; the matrix is kept symmetric with zz = -(xx + yy)",
            );
        ui.end_row();
    }
    info(ui, "pinch zz", format!("{:.4}", -(entries[0] + entries[1])));
    fields.error_row(ui, "brush.matrix");
    if entries != before {
        let [xx, yy, xy, xz, yz] = entries;
        m = Mat3::from_cols(
            Vec3::new(xx, xy, xz),
            Vec3::new(xy, yy, yz),
            Vec3::new(xz, yz, -(xx + yy)),
        );
        *matrix = m;
    }
}

/// Most interior control points listed for editing; more are left to the FFD tool.
const MAX_LISTED_POINTS: usize = 27;

fn ffd_fields_ui(ui: &mut egui::Ui, fields: &mut Fields, f: &mut Ffd) {
    fields.vector(
        ui,
        "min",
        &mut f.min,
        LEN,
        "Smallest corner of the lattice box (world units)",
    );
    fields.vector(
        ui,
        "max",
        &mut f.max,
        LEN,
        "Largest corner of the lattice box (world units); greater than min on each axis",
    );
    let label = ui.label("resolution");
    let mut resolution = f.resolution;
    ui.horizontal(|ui| {
        for (axis, n) in ["x", "y", "z"].into_iter().zip(resolution.iter_mut()) {
            ui.add(
                egui::DragValue::new(n)
                    .speed(0.05)
                    .range(4..=32)
                    .prefix(format!("{axis} ")),
            )
            .accessible_name(format!("resolution {axis}"))
            .on_hover_text(
                "Control points along the axis, at least 4; a change resamples the offsets so the shape stays put",
            );
        }
    })
    .response
    .labelled_by(label.id);
    ui.end_row();
    fields.error_row(ui, "resolution");
    if resolution != f.resolution {
        // The offsets carried onto the new lattice, so the shape does not jump.
        *f = f.resampled(resolution);
    }
    section(ui, "Interior control points (offsets, world units)");
    let [nx, ny, nz] = f.resolution.map(|n| n as usize);
    let mut listed = 0;
    let mut boundary = 0;
    for k in 0..nz {
        for j in 0..ny {
            for i in 0..nx {
                if f.is_boundary(i, j, k) {
                    boundary += 1;
                    continue;
                }
                listed += 1;
                if listed > MAX_LISTED_POINTS {
                    continue;
                }
                let index = f.index(i, j, k);
                if let Some(offset) = f.offsets.get_mut(index) {
                    fields.vector(
                        ui,
                        &format!("offsets[{index}]"),
                        offset,
                        LEN,
                        &format!("Offset of control point ({i}, {j}, {k}) from its rest position"),
                    );
                }
            }
        }
    }
    if listed > MAX_LISTED_POINTS {
        info(
            ui,
            "",
            format!(
                "{} more interior points: move them with the viewport's FFD tool",
                listed - MAX_LISTED_POINTS
            ),
        );
    }
    info(
        ui,
        "locked",
        format!("{boundary} boundary points stay at rest (the format's rule)"),
    );
    fields.error_row(ui, "offsets");
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::app::editor_state::Persisted;
    use sinew_core::validate::{FieldPath, Validate};

    #[test]
    fn every_new_deformer_is_valid_and_fits_the_scene() {
        let scene = Scene::default_scene();
        let state = EditorState::for_scene(&scene, Persisted::default());
        let bounds = scene.compile().unwrap().bounds;
        for kind in DeformerKind::ALL {
            let d = new_deformer(&scene, &state, kind);
            d.validate(&FieldPath::root())
                .unwrap_or_else(|e| panic!("{}: {e}", kind.name()));
            if let Deformer::Ffd(f) = &d {
                assert!(f.min.cmplt(bounds.min).all() && f.max.cmpgt(bounds.max).all());
            }
        }
    }

    #[test]
    fn a_kelvinlet_grab_is_placed_at_the_selected_brush() {
        use crate::app::brush_path::BrushPath;
        use sinew_core::brush::{Brush, Shape};
        let mut scene = Scene::default_scene();
        scene.deformers.clear();
        let at = Vec3::new(3.0, -2.0, 1.0);
        scene.brushes = vec![
            Brush::new(Shape::Sphere { radius: 0.5 }),
            Brush::new(Shape::Sphere { radius: 0.2 }).at(at),
        ];
        let mut state = EditorState::for_scene(&scene, Persisted::default());
        state.select(Some(BrushPath::top(1)));
        let Deformer::Kelvinlet(k) = new_deformer(&scene, &state, DeformerKind::Kelvinlet) else {
            panic!("a Kelvinlet");
        };
        assert!(k.centre.abs_diff_eq(at, 1e-4), "{}", k.centre);
        assert!(
            (k.radius - 0.2).abs() < 1e-4,
            "half the brush's box: {}",
            k.radius
        );
        // The lattice fits the selected brush, 5 % of its box's size out from it; with nothing
        // selected, the whole scene.
        let Deformer::Ffd(f) = new_deformer(&scene, &state, DeformerKind::Ffd) else {
            panic!("an FFD");
        };
        let margin = Vec3::splat(0.05 * 0.4);
        assert!(f.min.abs_diff_eq(at - 0.2 - margin, 1e-4), "{}", f.min);
        assert!(f.max.abs_diff_eq(at + 0.2 + margin, 1e-4), "{}", f.max);
        state.select(None);
        let Deformer::Ffd(f) = new_deformer(&scene, &state, DeformerKind::Ffd) else {
            panic!("an FFD");
        };
        assert!(f.min.x < -0.5 && f.max.x > at.x + 0.2);
    }

    #[test]
    fn a_shown_angle_is_stored_unchanged_until_edited() {
        // Degrees round-trip through f32 inexactly; the panel must not write back what it shows.
        let rate = (1..1000)
            .map(|i| i as f32 * 0.001)
            .find(|r| r.to_degrees().to_radians() != *r)
            .expect("some rate does not round-trip");
        let twist = Deformer::Twist(Twist {
            rate,
            ..Twist::default()
        });
        let ctx = egui::Context::default();
        let mut shown = twist.clone();
        let mut output = ctx.run_ui(Default::default(), |ui| {
            let mut fields = Fields {
                base: "deformers[0]".into(),
                error: None,
            };
            egui::Grid::new("t").show(ui, |ui| deformer_fields_ui(ui, &mut fields, &mut shown));
        });
        // Nothing paints here; drop the font texture's upload.
        output.textures_delta.clear();
        assert_eq!(shown, twist);
    }
}
