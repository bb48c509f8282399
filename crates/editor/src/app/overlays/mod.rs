//! Viewport overlays, each a toggle (View → Overlays, or the popover in the viewport's top-right
//! corner): the S-evaluation heatmap and the termination reasons (images the render worker
//! colours from its per-pixel counts), the ground grid (composited by the worker, hidden behind
//! the surface by the traced depth), and, drawn with egui's painter over the image, the hull
//! wireframe, brush bounds, the selection, the 3D cursor and the world axes. Pixels where the
//! deformation folds space on the traced path are always tinted ([`fold`]).
//!
//! The toggles are editor state, persisted with the panels through eframe; never in the scene.

mod bounds;
mod cursor;
pub mod fold;
mod grid;
mod heatmap;
mod hull;
mod projection;
mod termination;
pub mod weights;

pub use bounds::BoundsCache;
pub(crate) use bounds::world_bounds;
pub use cursor::place_cursor;
pub use hull::{HullWire, WireCache};
pub use projection::Projection;
pub use weights::WeightsView;

use super::editor_state::EditorState;
use eframe::egui;
use serde::{Deserialize, Serialize};
use sinew_core::deform::DeformerStack;
use sinew_core::image::{Render, Termination};
use sinew_core::scene::Scene;
use std::sync::Arc;

/// Which overlays are on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(default)]
pub struct Overlays {
    /// S evaluations per pixel in colour, with a legend (replaces the shaded image).
    pub heatmap: bool,
    /// Why each pixel's trace stopped, in colour, with a legend (replaces the shaded image).
    pub termination: bool,
    /// The curved-ray hull the rays start from (deformed scenes).
    pub hull: bool,
    /// Every brush's bounding box.
    pub bounds: bool,
    /// The 3D cursor.
    pub cursor: bool,
    /// The ground grid on the y = 0 plane.
    pub grid: bool,
    /// The world axes in the corner.
    pub axes: bool,
}

impl Default for Overlays {
    fn default() -> Self {
        Self {
            heatmap: false,
            termination: false,
            hull: false,
            bounds: false,
            cursor: true,
            grid: true,
            axes: true,
        }
    }
}

impl Overlays {
    /// The part the render worker draws; the rest is painted by the UI, so toggling it asks
    /// the worker for nothing.
    pub fn for_worker(self) -> Self {
        Self {
            heatmap: self.heatmap,
            termination: self.termination && !self.heatmap,
            hull: self.hull,
            grid: self.grid,
            bounds: false,
            cursor: false,
            axes: false,
        }
    }
}

/// What the worker sends with an image for the overlays.
#[derive(Debug, Clone, Default)]
pub struct FrameOverlay {
    /// The most S evaluations of any pixel: the top of the heatmap's legend.
    pub heat_max: u32,
    /// Pixels that stopped for each reason, in [`Termination::ALL`]'s order.
    pub reasons: [u64; 5],
    /// The hull's edges, when the hull overlay is on and the method has a hull.
    pub hull: Option<Arc<HullWire>>,
    /// The deformers that fold space on the traced paths, for the status bar's warning.
    pub folds: Vec<fold::Fold>,
}

/// The viewport image for `overlays` from a finished `render` seen through `camera` (worker
/// side): the shaded colours, the heatmap or the termination colours, or with a weights view
/// (and the drawn deformer stack, `None` when undeformed) the surface coloured by a bone's
/// weight, with the grid composited where it lies in front of the surface, and the folded pixels
/// tinted; and what the legends need.
pub fn worker_image(
    render: &Render,
    camera: &sinew_core::camera::Camera,
    overlays: Overlays,
    weights: Option<(&WeightsView, Option<&DeformerStack>)>,
) -> (egui::ColorImage, FrameOverlay) {
    let heat_max = render.evals.iter().copied().max().unwrap_or(0);
    let mut reasons = [0u64; 5];
    for t in &render.termination {
        if let Some(i) = Termination::ALL.iter().position(|r| r == t) {
            reasons[i] += 1;
        }
    }
    let mut rgb = if overlays.heatmap {
        heatmap::colours(render, heat_max)
    } else if overlays.termination {
        termination::colours(render)
    } else {
        let mut rgb = render.to_srgb8();
        if let Some((view, stack)) = weights {
            weights::colour(&mut rgb, render, camera, view, stack);
        }
        rgb
    };
    // The diagnostic images stay unmixed, so their colours read straight off the legend.
    if overlays.grid && !overlays.heatmap && !overlays.termination {
        grid::composite(&mut rgb, render, camera);
        fold::tint(&mut rgb, render);
    }
    let image = egui::ColorImage::from_rgb([render.width as usize, render.height as usize], &rgb);
    let overlay = FrameOverlay {
        heat_max,
        reasons,
        hull: None,
        folds: Vec::new(),
    };
    (image, overlay)
}

/// The View → Overlays menu and the viewport popover: one checkbox per overlay.
pub fn toggles_ui(ui: &mut egui::Ui, overlays: &mut Overlays) {
    let before = *overlays;
    let toggles = [
        (
            &mut overlays.heatmap,
            "S-evaluation heatmap",
            "S evaluations per pixel of the visibility trace, in colour",
        ),
        (
            &mut overlays.termination,
            "Termination reasons",
            "Why each pixel's trace stopped, in colour",
        ),
        (
            &mut overlays.hull,
            "Hull wireframe",
            "The deformed hull the curved rays start from (in an undeformed scene, the hull they would start from)",
        ),
        (
            &mut overlays.bounds,
            "Brush bounds",
            "Every brush's bounding box",
        ),
        (
            &mut overlays.cursor,
            "3D cursor",
            "Where Add puts new brushes; Shift+right click places it",
        ),
        (
            &mut overlays.grid,
            "Ground grid",
            "The y = 0 plane, 1 unit squares",
        ),
        (&mut overlays.axes, "Axes", "The world axes in the corner"),
    ];
    for (on, label, hover) in toggles {
        ui.checkbox(on, label).on_hover_text(hover);
    }
    // The two image overlays replace the shaded image: turning one on turns the other off.
    if overlays.heatmap && !before.heatmap {
        overlays.termination = false;
    }
    if overlays.termination && !before.termination {
        overlays.heatmap = false;
    }
}

/// The overlay popover button in the viewport's top-right corner.
pub fn popover_ui(ui: &mut egui::Ui, rect: egui::Rect, overlays: &mut Overlays) {
    let button = egui::Rect::from_min_size(
        rect.right_top() + egui::vec2(-96.0, 4.0),
        egui::vec2(92.0, 20.0),
    );
    ui.scope_builder(egui::UiBuilder::new().max_rect(button), |ui| {
        egui::containers::menu::MenuButton::new("Overlays").ui(ui, |ui| toggles_ui(ui, overlays));
    });
}

/// What the painted overlays draw from.
pub struct PaintInput<'a> {
    /// The project's scene.
    pub scene: &'a Scene,
    /// The editor state (selection, cursor, camera, toggles).
    pub state: &'a EditorState,
    /// The viewport camera, fitted to the view.
    pub projection: Projection,
    /// The shown frame's overlay data and method, if an image is shown.
    pub frame: Option<(&'a FrameOverlay, &'static str)>,
}

/// Paints the UI-side overlays and the legends over the viewport image in `rect`.
pub fn paint(ui: &mut egui::Ui, rect: egui::Rect, input: &PaintInput<'_>, cache: &mut BoundsCache) {
    let painter = &ui.painter_at(rect);
    let overlays = input.state.persisted.overlays;
    let p = &input.projection;
    if overlays.hull {
        match input.frame {
            Some((
                FrameOverlay {
                    hull: Some(wire), ..
                },
                method,
            )) => {
                hull::paint(painter, p, wire);
                let summary = hull::summary(wire);
                match method {
                    "undeformed" => note(
                        painter,
                        rect,
                        &format!("{summary} (unused: an undeformed scene is sphere-traced)"),
                    ),
                    _ => note(painter, rect, &summary),
                }
            }
            Some((_, "undeformed")) => note(painter, rect, "hull wireframe: building…"),
            _ => {}
        }
    }
    let boxes = cache.boxes(input.scene);
    if overlays.bounds {
        for (_, aabb) in boxes {
            bounds::paint_box(painter, p, aabb, bounds::BOUNDS_COLOUR, 1.0);
        }
    }
    bounds::paint_selection(painter, p, boxes, input.state);
    if overlays.cursor {
        cursor::paint(painter, p, input.state.cursor);
    }
    if let Some((frame, _)) = input.frame {
        let legend_at = legend_corner(rect);
        if overlays.heatmap {
            heatmap::legend(ui, legend_at, frame.heat_max);
        } else if overlays.termination {
            termination::legend(ui, legend_at, &frame.reasons);
        }
    }
}

/// Where a legend's bottom-right corner goes over the viewport at `rect`: at the right edge,
/// halfway down, clear of the caption, the axes and the toolbars.
pub fn legend_corner(rect: egui::Rect) -> egui::Pos2 {
    egui::pos2(rect.right() - 10.0, rect.center().y + 90.0)
}

/// A one-line note at the top of the viewport, under the caption, on a dark backing so it
/// reads over a light sky.
fn note(painter: &egui::Painter, rect: egui::Rect, text: &str) {
    let galley = painter.layout_no_wrap(
        text.to_owned(),
        egui::FontId::proportional(12.0),
        egui::Color32::from_rgb(255, 210, 120),
    );
    let at = rect.left_top() + egui::vec2(8.0, 26.0);
    let backing = egui::Rect::from_min_size(at, galley.size()).expand(3.0);
    painter.rect_filled(backing, 3.0, egui::Color32::from_black_alpha(160));
    painter.galley(at, galley, egui::Color32::WHITE);
}

/// A legend's text at `at`: a label, so that it is read out (and found by tests).
fn legend_text(ui: &mut egui::Ui, at: egui::Pos2, align: egui::Align2, text: &str) {
    let text = egui::RichText::new(text)
        .size(11.0)
        .color(egui::Color32::from_gray(230));
    let galley_size = egui::vec2(8.0 * 20.0, 14.0);
    let rect =
        align.align_size_within_rect(galley_size, egui::Rect::from_min_size(at, egui::Vec2::ZERO));
    let layout = egui::Layout::left_to_right(align.y()).with_main_align(align.x());
    ui.scope_builder(egui::UiBuilder::new().max_rect(rect).layout(layout), |ui| {
        ui.add(egui::Label::new(text).selectable(false).extend());
    });
}

/// A legend's background panel around `rect`.
fn legend_frame(painter: &egui::Painter, rect: egui::Rect) {
    painter.rect_filled(rect.expand(6.0), 4.0, egui::Color32::from_black_alpha(170));
}
