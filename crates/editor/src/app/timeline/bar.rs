//! The scrub bar: a frame ruler with the clip's keys as diamonds and the current time as a line.
//! Press or drag on the bar to scrub (to the nearest whole frame); press on a key to select it, drag it to
//! move it (the move enters the project when the button is released: one undo step).

use super::keyframes::SAME_TIME;
use super::playback::{frame_of, nearest_frame};
use eframe::egui::{self, Color32, Pos2, Rect, Stroke};

/// Height of the bar in points.
const HEIGHT: f32 = 38.0;
/// Room left of the first frame and right of the last, so their keys can be grabbed.
const PAD: f32 = 10.0;
/// How near (in points) a press must be to a key's tick to take the key.
const GRAB: f32 = 6.0;
/// How far (in points) a pressed key must be dragged before it moves, so a click never nudges
/// a key off a time between frames.
const DRAG_START: f32 = 3.0;

/// Where times lie on the bar: `left` is time 0, `right` is time `end`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TimeAxis {
    /// The x of time 0, in points.
    pub left: f32,
    /// The x of time `end`, in points.
    pub right: f32,
    /// The time at `right`, in seconds.
    pub end: f32,
    /// The y of the bar's middle, in points (where the keys are drawn).
    pub middle: f32,
}

impl TimeAxis {
    /// The x of `time` (clamped to the bar).
    pub fn x_of(&self, time: f32) -> f32 {
        let s = if self.end > 0.0 {
            (time / self.end).clamp(0.0, 1.0)
        } else {
            0.0
        };
        self.left + s * (self.right - self.left)
    }

    /// The time at `x` (clamped to the bar).
    pub fn time_at(&self, x: f32) -> f32 {
        let width = (self.right - self.left).max(1.0);
        ((x - self.left) / width).clamp(0.0, 1.0) * self.end
    }

    /// The point of the key at `time` (for tests that drag it).
    pub fn key_pos(&self, time: f32) -> Pos2 {
        Pos2::new(self.x_of(time), self.middle)
    }
}

/// A press on the bar in progress.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum BarDrag {
    /// Scrubbing: the time follows the pointer.
    Scrub,
    /// A key is held: `from` is its time, `to` where it would go, `origin` the press's x.
    Key {
        /// The key's time when pressed.
        from: f32,
        /// Where it lands when released.
        to: f32,
        /// Where the press began, in points.
        origin: f32,
        /// Whether the pointer went far enough to move it.
        moving: bool,
    },
}

/// What the bar asks of the timeline this frame.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct BarOutput {
    /// Scrub to this time.
    pub seek: Option<f32>,
    /// Select this key (`Some(None)`: select none).
    pub select: Option<Option<f32>>,
    /// Move the keys at `.0` to `.1` (the drag was released).
    pub move_keys: Option<(f32, f32)>,
}

/// What the bar draws.
pub struct BarInput<'a> {
    /// The key times of the clip, increasing.
    pub keys: &'a [f32],
    /// The selected key.
    pub selected: Option<f32>,
    /// The current time.
    pub time: f32,
    /// The time at the bar's right end.
    pub end: f32,
    /// Frames per second.
    pub rate: f32,
}

/// The key at or nearest `x`, within [`GRAB`] points.
fn key_near(keys: &[f32], axis: &TimeAxis, x: f32) -> Option<f32> {
    keys.iter()
        .copied()
        .map(|t| (t, (axis.x_of(t) - x).abs()))
        .filter(|&(_, d)| d <= GRAB)
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .map(|(t, _)| t)
}

/// Draws the bar and handles the pointer on it; `drag` carries a press across frames. Returns
/// the bar's axis and what the pointer asked for.
pub fn bar_ui(
    ui: &mut egui::Ui,
    input: &BarInput<'_>,
    drag: &mut Option<BarDrag>,
) -> (TimeAxis, BarOutput) {
    let width = ui.available_width().max(4.0 * PAD);
    let (rect, response) =
        ui.allocate_exact_size(egui::vec2(width, HEIGHT), egui::Sense::click_and_drag());
    response.widget_info(|| {
        egui::WidgetInfo::labeled(egui::accesskit::Role::Slider, true, "Scrub bar")
    });
    let axis = TimeAxis {
        left: rect.left() + PAD,
        right: rect.right() - PAD,
        end: input.end,
        middle: rect.center().y + 6.0,
    };
    let out = pointer(ui, &response, &axis, input, drag);
    paint(ui, rect, &axis, input, drag.as_ref());
    (axis, out)
}

/// The pointer on the bar: press, drag and release.
fn pointer(
    ui: &egui::Ui,
    response: &egui::Response,
    axis: &TimeAxis,
    input: &BarInput<'_>,
    drag: &mut Option<BarDrag>,
) -> BarOutput {
    let mut out = BarOutput::default();
    let at = |x: f32| nearest_frame(axis.time_at(x), input.rate);
    if response.is_pointer_button_down_on() {
        let origin = ui
            .input(|i| i.pointer.press_origin())
            .or_else(|| response.interact_pointer_pos());
        if drag.is_none()
            && let Some(origin) = origin
        {
            *drag = Some(match key_near(input.keys, axis, origin.x) {
                Some(key) => {
                    out.select = Some(Some(key));
                    BarDrag::Key {
                        from: key,
                        to: key,
                        origin: origin.x,
                        moving: false,
                    }
                }
                None => {
                    out.select = Some(None);
                    BarDrag::Scrub
                }
            });
        }
        if let Some(pos) = response.interact_pointer_pos() {
            match drag {
                Some(BarDrag::Scrub) => out.seek = Some(at(pos.x)),
                Some(BarDrag::Key {
                    to, origin, moving, ..
                }) => {
                    *moving |= (pos.x - *origin).abs() >= DRAG_START;
                    if *moving {
                        *to = at(pos.x);
                    }
                }
                None => {}
            }
        }
    } else if let Some(BarDrag::Key { from, to, .. }) = drag.take()
        && (to - from).abs() >= SAME_TIME
    {
        out.move_keys = Some((from, to));
    }
    out
}

/// Frames between labels on the ruler: the first of 1, 2, 5, 10, … that leaves `min_gap`
/// points between labels.
fn label_step(points_per_frame: f32, min_gap: f32) -> i64 {
    let mut scale = 1i64;
    loop {
        for k in [1, 2, 5] {
            let step = k * scale;
            if step as f32 * points_per_frame >= min_gap || step >= 1_000_000 {
                return step;
            }
        }
        scale *= 10;
    }
}

/// A key's diamond at `centre`.
fn diamond(painter: &egui::Painter, centre: Pos2, r: f32, fill: Color32) {
    let points = vec![
        centre + egui::vec2(0.0, -r),
        centre + egui::vec2(r, 0.0),
        centre + egui::vec2(0.0, r),
        centre + egui::vec2(-r, 0.0),
    ];
    painter.add(egui::Shape::convex_polygon(
        points,
        fill,
        Stroke::new(1.0, Color32::from_gray(20)),
    ));
}

fn paint(ui: &egui::Ui, rect: Rect, axis: &TimeAxis, input: &BarInput<'_>, drag: Option<&BarDrag>) {
    let painter = ui.painter_at(rect);
    painter.rect_filled(rect, 3.0, Color32::from_gray(35));
    let frames = frame_of(input.end, input.rate).max(1);
    let per_frame = (axis.right - axis.left) / frames as f32;
    let step = label_step(per_frame, 36.0);
    let text = ui.visuals().weak_text_color();
    let font = egui::FontId::proportional(10.0);
    let (top, bottom) = (rect.top() + 2.0, rect.bottom() - 2.0);
    for frame in 0..=frames {
        let x = axis.left + frame as f32 * per_frame;
        if frame % step == 0 {
            painter.vline(
                x,
                top + 12.0..=bottom,
                Stroke::new(1.0, Color32::from_gray(70)),
            );
            painter.text(
                egui::pos2(x, top),
                egui::Align2::CENTER_TOP,
                frame.to_string(),
                font.clone(),
                text,
            );
        } else if per_frame >= 4.0 {
            painter.vline(
                x,
                bottom - 5.0..=bottom,
                Stroke::new(1.0, Color32::from_gray(55)),
            );
        }
    }
    let moving = match drag {
        Some(BarDrag::Key {
            from,
            to,
            moving: true,
            ..
        }) => Some((*from, *to)),
        _ => None,
    };
    for &key in input.keys {
        let selected = input.selected.is_some_and(|s| (s - key).abs() < SAME_TIME);
        let fill = match (selected, moving) {
            (true, Some(_)) => Color32::from_gray(90),
            (true, None) => Color32::from_rgb(255, 180, 60),
            (false, _) => Color32::from_gray(210),
        };
        diamond(&painter, axis.key_pos(key), 5.0, fill);
    }
    if let Some((_, to)) = moving {
        diamond(
            &painter,
            axis.key_pos(to),
            5.0,
            Color32::from_rgb(255, 180, 60),
        );
    }
    let x = axis.x_of(input.time);
    let blue = Color32::from_rgb(80, 140, 240);
    painter.vline(x, top..=bottom, Stroke::new(2.0, blue));
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_axis_maps_times_to_points_and_back() {
        let axis = TimeAxis {
            left: 10.0,
            right: 110.0,
            end: 2.0,
            middle: 0.0,
        };
        assert_eq!(axis.x_of(0.5), 35.0);
        assert_eq!(axis.time_at(35.0), 0.5);
        assert_eq!(axis.x_of(5.0), 110.0, "clamped");
        assert_eq!(axis.time_at(0.0), 0.0);
        assert_eq!(key_near(&[0.5, 0.55], &axis, 37.0), Some(0.55));
        assert_eq!(key_near(&[0.5], &axis, 45.0), None);
    }

    #[test]
    fn ruler_labels_keep_their_distance() {
        assert_eq!(label_step(40.0, 36.0), 1);
        assert_eq!(label_step(10.0, 36.0), 5);
        assert_eq!(label_step(1.0, 36.0), 50);
    }
}
