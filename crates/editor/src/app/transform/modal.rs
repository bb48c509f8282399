//! Blender's keyboard transforms: G, R or S starts a move, turn or scale of the selected brushes
//! that follows the pointer; X, Y or Z holds it to a world axis (again: the brush's own axis,
//! a third time: free); typed digits, minus and a decimal point (Backspace to take back) give
//! the exact amount; Enter or a left click confirms, Escape or a right click puts the project
//! back exactly as it was. Ctrl snaps. While it runs it takes every key.

use super::math::View;
use super::session::{Change, Constraint, Kind, Session};
use eframe::egui::{self, Event, Key, PointerButton};
use glam::Vec2;
use sinew_core::scene::Scene;

/// How a modal transform ended, or that it goes on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Outcome {
    /// Still running.
    Going,
    /// Kept.
    Confirmed,
    /// Taken back.
    Cancelled,
}

/// A keyboard transform in progress.
#[derive(Debug, Clone)]
pub struct Modal {
    kind: Kind,
    session: Session,
    typing: Typing,
    /// The project when it began, put back on cancel.
    start_scene: Scene,
    /// The amount shown, from the pointer when nothing is typed.
    shown: String,
}

/// The key that starts a transform of each kind, with no modifier held.
pub const KEYS: [(Key, Kind); 3] = [
    (Key::G, Kind::Move),
    (Key::R, Kind::Rotate),
    (Key::S, Kind::Scale),
];

/// The amount `typed` stands for; `None` while it holds no digit.
fn parse_typed(typed: &str) -> Option<f32> {
    let (sign, digits) = match typed.strip_prefix('-') {
        Some(rest) => (-1.0, rest),
        None => (1.0, typed),
    };
    if !digits.chars().any(|c| c.is_ascii_digit()) {
        return None;
    }
    digits.parse::<f32>().ok().map(|v| sign * v)
}

/// The digit a key types.
fn digit(key: Key) -> Option<char> {
    const DIGITS: [Key; 10] = [
        Key::Num0,
        Key::Num1,
        Key::Num2,
        Key::Num3,
        Key::Num4,
        Key::Num5,
        Key::Num6,
        Key::Num7,
        Key::Num8,
        Key::Num9,
    ];
    let i = DIGITS.iter().position(|k| *k == key)?;
    char::from_digit(i as u32, 10)
}

impl Modal {
    /// A transform of `kind` of `session`'s brushes in `scene`.
    pub fn new(kind: Kind, session: Session, scene: &Scene) -> Self {
        Self {
            kind,
            session,
            typing: Typing::default(),
            start_scene: scene.clone(),
            shown: String::new(),
        }
    }

    /// What the status bar shows, e.g. "Move X 0.5".
    pub fn status(&self) -> String {
        let mut text = self.kind.name().to_owned();
        let typed = &self.typing.typed;
        let constraint = match (self.kind, self.typing.constraint) {
            (Kind::Scale, _) => None,
            (Kind::Move, None) if !typed.is_empty() => Some(super::session::GLOBAL_X),
            (_, c) => c,
        };
        if let Some(c) = constraint {
            text.push(' ');
            text.push_str(&c.label());
        }
        text.push(' ');
        text.push_str(if typed.is_empty() { &self.shown } else { typed });
        text
    }

    /// Steps the transform by this frame's keys and pointer, taking every key event, and
    /// applies it to `scene`.
    pub fn update(&mut self, ctx: &egui::Context, view: &View, scene: &mut Scene) -> Outcome {
        let (outcome, pointer, snapping) = self.typing.step(ctx);
        if outcome == Outcome::Cancelled {
            *scene = self.start_scene.clone();
            return outcome;
        }
        let constraint = self.typing.constraint;
        let change = match self.typing.amount() {
            Some(amount) => Some(self.session.typed(self.kind, constraint, view, amount)),
            None => pointer.and_then(|p| {
                let (t, shown) = self
                    .session
                    .follow(self.kind, constraint, view, p, snapping)?;
                self.shown = shown;
                Some(t)
            }),
        };
        // Without an amount yet (an axis pointing at the eye), the brushes stay where they began.
        self.session.apply(scene, change.unwrap_or(Change::None));
        outcome
    }
}

/// What a keyboard transform has been given so far: the axis it is held to and the amount typed.
/// Shared by the brushes' transforms and the joints' (`rig`).
#[derive(Debug, Clone, Default)]
pub(crate) struct Typing {
    /// The axis it is held to (X, Y or Z: the world's axis, again the own axis, then free).
    pub constraint: Option<Constraint>,
    /// The amount typed so far, as typed.
    pub typed: String,
}

impl Typing {
    /// Takes every key event of this frame from egui (no shortcut or text field sees them) and
    /// steps the axis and the typed amount by them: how the transform stands after them (Enter
    /// or a left click confirms, Escape or a right click cancels), the pointer and whether Ctrl
    /// (snapping) is held.
    pub(crate) fn step(&mut self, ctx: &egui::Context) -> (Outcome, Option<Vec2>, bool) {
        let (keys, confirm_click, cancel_click, snapping, pointer) = ctx.input_mut(|i| {
            let mut keys = Vec::new();
            i.events.retain(|e| match e {
                Event::Key { key, pressed, .. } => {
                    if *pressed {
                        keys.push(*key);
                    }
                    false
                }
                Event::Text(_) => false,
                _ => true,
            });
            (
                keys,
                i.pointer.button_pressed(PointerButton::Primary),
                i.pointer.button_pressed(PointerButton::Secondary),
                i.modifiers.command,
                i.pointer.latest_pos(),
            )
        });
        let mut outcome = if cancel_click {
            Outcome::Cancelled
        } else if confirm_click {
            Outcome::Confirmed
        } else {
            Outcome::Going
        };
        for key in keys {
            match key {
                Key::Escape => outcome = Outcome::Cancelled,
                Key::Enter => outcome = Outcome::Confirmed,
                Key::X | Key::Y | Key::Z => self.constrain(key),
                Key::Backspace => {
                    self.typed.pop();
                }
                Key::Minus => {
                    self.typed = match self.typed.strip_prefix('-') {
                        Some(rest) => rest.to_owned(),
                        None => format!("-{}", self.typed),
                    }
                }
                Key::Period if !self.typed.contains('.') => self.typed.push('.'),
                key => self.typed.extend(digit(key)),
            }
            if outcome != Outcome::Going {
                break;
            }
        }
        (outcome, pointer.map(|p| Vec2::new(p.x, p.y)), snapping)
    }

    /// The amount typed; `None` while it holds no digit.
    pub(crate) fn amount(&self) -> Option<f32> {
        parse_typed(&self.typed)
    }

    /// X, Y or Z pressed: the world axis, then the own axis, then free again.
    fn constrain(&mut self, key: Key) {
        let axis = match key {
            Key::X => 0,
            Key::Y => 1,
            _ => 2,
        };
        self.constraint = match self.constraint {
            Some(c) if c.axis == axis && !c.local => Some(Constraint { axis, local: true }),
            Some(c) if c.axis == axis => None,
            _ => Some(Constraint { axis, local: false }),
        };
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn typed_amounts_take_digits_a_sign_and_a_point() {
        assert_eq!(parse_typed("0.5"), Some(0.5));
        assert_eq!(parse_typed("-12"), Some(-12.0));
        assert_eq!(parse_typed("-.25"), Some(-0.25));
        assert_eq!(parse_typed("-"), None);
        assert_eq!(parse_typed("."), None);
        assert_eq!(parse_typed(""), None);
        assert_eq!(digit(Key::Num7), Some('7'));
        assert_eq!(digit(Key::A), None);
    }
}
