//! Undo and redo of project changes, as whole-scene snapshots.
//!
//! The editor never records edits one by one: at the end of every frame in which no pointer
//! button is held, [`History::settle`] compares the scene with the last settled one and, when it
//! changed, pushes the old scene as one undo step. A slider or colour-picker drag therefore
//! becomes one step however many frames it lasts, and every way the project can change (panels,
//! menus, shortcuts) is undoable without each having to remember to record itself.
//!
//! Each step carries a short label of its change ("move head", "add sphere", from a diff of the
//! two scenes: [`describe`]) for the history panel, which lists [`History::entries`].
//!
//! Memory is bounded: at most [`MAX_STEPS`] undo steps, and at most [`MAX_BYTES`] of scenes
//! measured by the length of their RON text; the oldest steps are dropped first. The redo list
//! only holds steps undone since the last change, so it never exceeds what undo held.

use super::change_label::describe;
use sinew_core::scene::Scene;
use std::collections::VecDeque;

/// Most undo steps kept.
pub const MAX_STEPS: usize = 200;
/// Most bytes of undo steps kept, counted as the RON text size of each scene (64 MiB).
pub const MAX_BYTES: usize = 64 * 1024 * 1024;

/// A scene kept for undo, with its counted size and the label of the change between it and the
/// state next to it (for an undo step, the change made after it; for a redo step, the change
/// that led to it).
#[derive(Debug, Clone)]
struct Step {
    scene: Scene,
    bytes: usize,
    label: String,
}

/// One row of the history panel.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Entry {
    /// What the change into this state did; the oldest kept state reads "start".
    pub label: String,
    /// Whether this is the current state.
    pub current: bool,
    /// Undo (negative) or redo (positive) steps from the current state to this one.
    pub offset: isize,
}

impl Step {
    fn new(scene: Scene, label: String) -> Self {
        // The RON text is the scene's own measure of its size; an unserialisable scene (never
        // produced by the editor) counts as the in-memory header only.
        let bytes = scene
            .to_ron()
            .map_or(std::mem::size_of::<Scene>(), |s| s.len());
        Self {
            scene,
            bytes,
            label,
        }
    }
}

/// The undo and redo lists of one project.
#[derive(Debug, Clone)]
pub struct History {
    settled: Scene,
    undo: VecDeque<Step>,
    redo: Vec<Step>,
    undo_bytes: usize,
}

impl History {
    /// An empty history whose settled state is `scene`.
    pub fn new(scene: &Scene) -> Self {
        Self {
            settled: scene.clone(),
            undo: VecDeque::new(),
            redo: Vec::new(),
            undo_bytes: 0,
        }
    }

    /// Records `current` as one step when it differs from the last settled scene; returns
    /// whether it did. A new step clears the redo list.
    pub fn settle(&mut self, current: &Scene) -> bool {
        if *current == self.settled {
            return false;
        }
        let label = describe(&self.settled, current);
        let old = std::mem::replace(&mut self.settled, current.clone());
        self.push_undo(Step::new(old, label));
        self.redo.clear();
        true
    }

    /// Steps `current` back to the state before the last change; `false` when there is none.
    pub fn undo(&mut self, current: &mut Scene) -> bool {
        self.settle(current);
        let Some(step) = self.undo.pop_back() else {
            return false;
        };
        self.undo_bytes -= step.bytes;
        *current = step.scene.clone();
        let undone = std::mem::replace(&mut self.settled, step.scene);
        self.redo.push(Step::new(undone, step.label));
        true
    }

    /// Re-applies the last undone change; `false` when there is none.
    pub fn redo(&mut self, current: &mut Scene) -> bool {
        if self.settle(current) {
            // A change since the undo: it replaced the redo list.
            return false;
        }
        let Some(step) = self.redo.pop() else {
            return false;
        };
        *current = step.scene.clone();
        let before = std::mem::replace(&mut self.settled, step.scene);
        self.push_undo(Step::new(before, step.label));
        true
    }

    /// Number of steps undo can take.
    pub fn undo_len(&self) -> usize {
        self.undo.len()
    }

    /// Number of steps redo can take.
    pub fn redo_len(&self) -> usize {
        self.redo.len()
    }

    /// Every state the history can reach, oldest first: the oldest kept ("start"), each undo
    /// step's change, the current state, then the redo steps' changes in the order redo takes
    /// them.
    pub fn entries(&self) -> Vec<Entry> {
        let undo = self.undo.len() as isize;
        let start = std::iter::once("start".to_owned());
        let labels = start
            .chain(self.undo.iter().map(|s| s.label.clone()))
            .chain(self.redo.iter().rev().map(|s| s.label.clone()));
        labels
            .enumerate()
            .map(|(i, label)| Entry {
                label,
                current: i as isize == undo,
                offset: i as isize - undo,
            })
            .collect()
    }

    /// Bytes held by the undo list, as counted against [`MAX_BYTES`].
    pub fn undo_bytes(&self) -> usize {
        self.undo_bytes
    }

    fn push_undo(&mut self, step: Step) {
        self.undo_bytes += step.bytes;
        self.undo.push_back(step);
        while self.undo.len() > MAX_STEPS || (self.undo_bytes > MAX_BYTES && self.undo.len() > 1) {
            let dropped = self.undo.pop_front().expect("the list is not empty");
            self.undo_bytes -= dropped.bytes;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use sinew_core::brush::{Brush, Shape};

    fn with_radius(r: f32) -> Scene {
        let mut s = Scene::default_scene();
        s.brushes.push(Brush::new(Shape::Sphere { radius: r }));
        s
    }

    #[test]
    fn undo_and_redo_restore_each_settled_state_exactly() {
        let start = Scene::default_scene();
        let mut history = History::new(&start);
        let mut scene = start.clone();
        assert!(!history.settle(&scene), "no change, no step");
        // A drag over three frames, settled once at the end: one step.
        for r in [0.1, 0.2, 0.3] {
            scene = with_radius(r);
        }
        assert!(history.settle(&scene));
        let dragged = scene.clone();
        scene.brushes[0].name = "renamed".into();
        assert!(history.settle(&scene));
        let renamed = scene.clone();
        assert_eq!((history.undo_len(), history.redo_len()), (2, 0));

        assert!(history.undo(&mut scene));
        assert_eq!(scene, dragged);
        assert!(history.undo(&mut scene));
        assert_eq!(scene, start);
        assert!(!history.undo(&mut scene), "nothing left to undo");
        assert!(history.redo(&mut scene));
        assert_eq!(scene, dragged);
        assert!(history.redo(&mut scene));
        assert_eq!(scene, renamed);
        assert!(!history.redo(&mut scene));
    }

    #[test]
    fn entries_label_each_step_and_mark_the_current_one() {
        let start = Scene::default_scene();
        let mut history = History::new(&start);
        let mut scene = with_radius(0.5);
        scene.brushes.last_mut().unwrap().name = "ball".into();
        history.settle(&scene);
        scene.brushes[0].transform.translation.x += 1.0;
        history.settle(&scene);
        history.undo(&mut scene);
        let rows: Vec<(String, bool, isize)> = history
            .entries()
            .into_iter()
            .map(|e| (e.label, e.current, e.offset))
            .collect();
        let body = start.brushes[0].name.clone();
        assert_eq!(
            rows,
            [
                ("start".into(), false, -1),
                ("add ball".into(), true, 0),
                (format!("move {body}"), false, 1),
            ]
        );
    }

    #[test]
    fn a_change_after_undo_clears_redo() {
        let mut scene = Scene::default_scene();
        let mut history = History::new(&scene);
        scene = with_radius(0.5);
        history.settle(&scene);
        history.undo(&mut scene);
        scene = with_radius(0.7);
        assert!(
            !history.redo(&mut scene),
            "the new change replaced the redo list"
        );
        assert_eq!(scene, with_radius(0.7));
        assert_eq!(history.redo_len(), 0);
    }

    #[test]
    fn the_undo_list_is_bounded_in_steps() {
        let mut scene = Scene::default_scene();
        let mut history = History::new(&scene);
        for i in 0..MAX_STEPS + 10 {
            scene.brushes[0].name = format!("step {i}");
            history.settle(&scene);
        }
        assert_eq!(history.undo_len(), MAX_STEPS);
        let one = Step::new(scene.clone(), String::new()).bytes;
        assert!(history.undo_bytes() <= MAX_STEPS * (one + 16));
        // The oldest steps went first: undoing everything lands on step 9, not the start.
        while history.undo(&mut scene) {}
        assert_eq!(scene.brushes[0].name, "step 9");
    }
}
