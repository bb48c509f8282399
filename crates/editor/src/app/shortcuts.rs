//! The keyboard shortcuts, Blender's where Blender has one (see docs/editor.md).

use super::actions::Action;
use super::editor_state::EditorState;
use super::orbit::AxisView;
use eframe::egui::{self, Key, KeyboardShortcut, Modifiers};

/// What a shortcut does, named as the menus and docs name it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Command {
    /// Redo.
    Redo,
    /// Undo.
    Undo,
    /// Save As.
    SaveAs,
    /// Save.
    Save,
    /// Open.
    Open,
    /// New.
    New,
    /// Quit.
    Quit,
    /// Add.
    Add,
    /// Duplicate.
    Duplicate,
    /// Unhide all.
    UnhideAll,
    /// Hide selected.
    HideSelected,
    /// Delete.
    Delete,
    /// Frame selected.
    FrameSelected,
    /// Frame all.
    FrameAll,
    /// Back view.
    BackView,
    /// Front view.
    FrontView,
    /// Left view.
    LeftView,
    /// Right view.
    RightView,
    /// Bottom view.
    BottomView,
    /// Top view.
    TopView,
    /// Deselect.
    Deselect,
    /// Toggle edit mode (the skin's rest skeleton); taken by the rigging modes.
    EditMode,
    /// Toggle pose mode (the skin's posed skeleton); taken by the rigging modes.
    PoseMode,
    /// Play or pause the timeline.
    PlayPause,
    /// Insert a key for the selected joints at the current frame.
    InsertKey,
}

impl Command {
    /// The name menus and docs use.
    pub fn name(self) -> &'static str {
        match self {
            Command::Redo => "Redo",
            Command::Undo => "Undo",
            Command::SaveAs => "Save As",
            Command::Save => "Save",
            Command::Open => "Open",
            Command::New => "New",
            Command::Quit => "Quit",
            Command::Add => "Add",
            Command::Duplicate => "Duplicate",
            Command::UnhideAll => "Unhide all",
            Command::HideSelected => "Hide selected",
            Command::Delete => "Delete",
            Command::FrameSelected => "Frame selected",
            Command::FrameAll => "Frame all",
            Command::BackView => "Back view",
            Command::FrontView => "Front view",
            Command::LeftView => "Left view",
            Command::RightView => "Right view",
            Command::BottomView => "Bottom view",
            Command::TopView => "Top view",
            Command::Deselect => "Deselect",
            Command::EditMode => "Edit mode",
            Command::PoseMode => "Pose mode",
            Command::PlayPause => "Play/pause",
            Command::InsertKey => "Insert key",
        }
    }
}

/// The shortcut of each action with one, in the order they are matched: a shortcut with more
/// modifiers comes before the same key with fewer, so Ctrl+Shift+Z is not taken for Ctrl+Z.
pub const SHORTCUTS: &[(Modifiers, Key, Command)] = &[
    (
        Modifiers::COMMAND.plus(Modifiers::SHIFT),
        Key::Z,
        Command::Redo,
    ),
    (Modifiers::COMMAND, Key::Y, Command::Redo),
    (Modifiers::COMMAND, Key::Z, Command::Undo),
    (
        Modifiers::COMMAND.plus(Modifiers::SHIFT),
        Key::S,
        Command::SaveAs,
    ),
    (Modifiers::COMMAND, Key::S, Command::Save),
    (Modifiers::COMMAND, Key::O, Command::Open),
    (Modifiers::COMMAND, Key::N, Command::New),
    (Modifiers::COMMAND, Key::Q, Command::Quit),
    (Modifiers::SHIFT, Key::A, Command::Add),
    (Modifiers::SHIFT, Key::D, Command::Duplicate),
    (Modifiers::ALT, Key::H, Command::UnhideAll),
    (Modifiers::NONE, Key::H, Command::HideSelected),
    (Modifiers::NONE, Key::X, Command::Delete),
    (Modifiers::NONE, Key::Delete, Command::Delete),
    (Modifiers::NONE, Key::F, Command::FrameSelected),
    (Modifiers::NONE, Key::Period, Command::FrameSelected),
    (Modifiers::NONE, Key::Home, Command::FrameAll),
    (Modifiers::COMMAND, Key::Num1, Command::BackView),
    (Modifiers::NONE, Key::Num1, Command::FrontView),
    (Modifiers::COMMAND, Key::Num3, Command::LeftView),
    (Modifiers::NONE, Key::Num3, Command::RightView),
    (Modifiers::COMMAND, Key::Num7, Command::BottomView),
    (Modifiers::NONE, Key::Num7, Command::TopView),
    (Modifiers::NONE, Key::Escape, Command::Deselect),
    (Modifiers::COMMAND, Key::Tab, Command::PoseMode),
    (Modifiers::NONE, Key::Tab, Command::EditMode),
    (Modifiers::NONE, Key::Space, Command::PlayPause),
    (Modifiers::NONE, Key::I, Command::InsertKey),
];

/// The text a menu shows for `command`'s first shortcut, e.g. "Ctrl+Shift+Z".
pub fn shortcut_text(ctx: &egui::Context, command: Command) -> Option<String> {
    SHORTCUTS
        .iter()
        .find(|(_, _, c)| *c == command)
        .map(|(m, k, _)| ctx.format_shortcut(&KeyboardShortcut::new(*m, *k)))
}

/// The actions of the shortcuts pressed this frame. Nothing is taken while a text field has
/// the keyboard, so typing a name or a number never deletes a brush.
pub fn shortcuts(ctx: &egui::Context, state: &EditorState) -> Vec<Action> {
    if ctx.egui_wants_keyboard_input() {
        return Vec::new();
    }
    let mut actions = Vec::new();
    for (modifiers, key, command) in SHORTCUTS {
        if !ctx.input_mut(|i| i.consume_key(*modifiers, *key)) {
            continue;
        }
        let action = match *command {
            Command::Redo => Action::Redo,
            Command::Undo => Action::Undo,
            Command::SaveAs => Action::SaveAs,
            Command::Save => Action::Save,
            Command::Open => Action::Open,
            Command::New => Action::New,
            Command::Quit => Action::Quit,
            Command::Add => {
                let at = ctx
                    .pointer_latest_pos()
                    .unwrap_or_else(|| ctx.content_rect().center());
                Action::AddPopup(at)
            }
            Command::Duplicate => Action::Duplicate,
            Command::UnhideAll => Action::UnhideAll,
            Command::HideSelected => match &state.selection {
                Some(path) => Action::ToggleHidden(path.clone()),
                None => continue,
            },
            Command::Delete => Action::Delete,
            Command::FrameSelected => Action::FrameSelected,
            Command::FrameAll => Action::FrameAll,
            Command::FrontView => Action::AxisView(AxisView::Front, false),
            Command::BackView => Action::AxisView(AxisView::Front, true),
            Command::RightView => Action::AxisView(AxisView::Right, false),
            Command::LeftView => Action::AxisView(AxisView::Right, true),
            Command::TopView => Action::AxisView(AxisView::Top, false),
            Command::BottomView => Action::AxisView(AxisView::Top, true),
            Command::Deselect => Action::Select(None),
            // Taken by `rig::Rig::keys` before these shortcuts; never reached.
            Command::EditMode | Command::PoseMode => continue,
            // Taken by `timeline::keys` before these shortcuts; never reached.
            Command::PlayPause | Command::InsertKey => continue,
        };
        actions.push(action);
    }
    actions
}

#[cfg(test)]
mod tests {
    use super::*;

    /// docs/editor.md's key table has a row naming each shortcut's keys and its command.
    #[test]
    fn the_docs_list_every_shortcut() {
        let docs = include_str!("../../../../docs/editor.md");
        let ctx = egui::Context::default();
        let rows: Vec<&str> = docs.lines().filter(|l| l.starts_with("| ")).collect();
        for (modifiers, key, command) in SHORTCUTS {
            let keys = ctx.format_shortcut(&KeyboardShortcut::new(*modifiers, *key));
            assert!(
                rows.iter()
                    .any(|r| r.contains(&keys) && r.contains(command.name())),
                "docs/editor.md has no row with {keys} and {}",
                command.name()
            );
        }
    }
}
