//! Saving a scene over the text it was loaded from, keeping that text's comments and layout.
//!
//! [`Scene::to_ron_preserving`] compares three texts: the source as written (by a person, or by
//! an earlier save), the canonical RON of the scene that source loads to, and the canonical RON
//! of the scene to save. Where the two canonical texts agree, the source is kept byte for byte;
//! where they differ, only the smallest differing values are rewritten in the source:
//!
//! - a changed number, string or variant is replaced in place;
//! - a struct field is patched, added (when the source left it out as a default and the value is
//!   no longer the default) or removed (when the new canonical text leaves it out);
//! - a list keeps its common first and last items and patches, inserts or removes those between
//!   (adding one brush adds its lines; deleting one removes its lines).
//!
//! New text is written in the project's RON pretty layout indented to its place, or on one line
//! where the surrounding source keeps that value on one line. A value whose shape changed (a
//! sphere became a box, `None` became `Some(…)`) is rewritten whole. When the source cannot be
//! patched at all (it does not load, or the patched text would not load to the scene being saved,
//! which is checked every time), the whole file falls back to the canonical layout.

use super::Scene;
use super::ron_tree::{self, Bracket, Compound, Item, Kind, Node};
use std::ops::Range;

impl Scene {
    /// The scene as RON text that keeps `source`'s comments and layout where values did not
    /// change: `source` itself when the scene equals what it loads to (see the module docs).
    /// The text ends with a newline.
    pub fn to_ron_preserving(&self, source: &str) -> Result<String, ron::Error> {
        let canonical = || self.to_ron().map(|t| t + "\n");
        let Ok(old) = Scene::from_ron(source, "<source>") else {
            return canonical();
        };
        if old == *self {
            return Ok(source.to_owned());
        }
        let new_text = self.to_ron()?;
        let old_text = old.to_ron()?;
        match patch(source, &old_text, &new_text) {
            Some(text) if Scene::from_ron(&text, "<patched>").is_ok_and(|s| s == *self) => Ok(text),
            _ => canonical(),
        }
    }
}

/// `source` edited so that it reads as `new` where `old` (what `source` loads to, in canonical
/// text) differs from `new`; `None` when the texts do not parse or the edits collide.
fn patch(source: &str, old: &str, new: &str) -> Option<String> {
    let (s, o, n) = (
        ron_tree::parse(source).ok()?,
        ron_tree::parse(old).ok()?,
        ron_tree::parse(new).ok()?,
    );
    let mut patcher = Patcher {
        s: source,
        o: old,
        n: new,
        edits: Vec::new(),
    };
    patcher.node(&s, &o, &n);
    let mut edits = patcher.edits;
    edits.sort_by_key(|(range, _)| range.start);
    let mut out = String::with_capacity(source.len());
    let mut at = 0;
    for (range, text) in edits {
        if range.start < at {
            return None;
        }
        out.push_str(&source[at..range.start]);
        out.push_str(&text);
        at = range.end;
    }
    out.push_str(&source[at..]);
    Some(out)
}

struct Patcher<'a> {
    /// The source text.
    s: &'a str,
    /// Canonical text of the scene the source loads to.
    o: &'a str,
    /// Canonical text of the scene to save.
    n: &'a str,
    /// Replacements of source byte ranges, in the order made (inserts at one place keep it).
    edits: Vec<(Range<usize>, String)>,
}

fn compound(node: &Node) -> Option<&Compound> {
    match &node.kind {
        Kind::Compound(c) => Some(c),
        Kind::Scalar => None,
    }
}

impl Patcher<'_> {
    /// Whether two canonical values at the same place read the same (and so are equal).
    fn same(&self, o: &Node, n: &Node) -> bool {
        self.o[o.span.clone()] == self.n[n.span.clone()]
    }

    fn node(&mut self, s: &Node, o: &Node, n: &Node) {
        if self.same(o, n) {
            return;
        }
        let (Some(cs), Some(co), Some(cn)) = (compound(s), compound(o), compound(n)) else {
            return self.replace(s, n);
        };
        let name = |c: &Compound, text: &str| c.name.clone().map(|r| text[r].to_owned());
        let patchable = cs.bracket == co.bracket
            && co.bracket == cn.bracket
            && cn.bracket != Bracket::Brace
            && cs.keyed == co.keyed
            && co.keyed == cn.keyed
            && name(co, self.o) == name(cn, self.n);
        if !patchable || cs.items.is_empty() {
            self.replace(s, n);
        } else if cn.keyed {
            self.fields(s, cs, co, cn);
        } else {
            self.sequence(s, n, cs, co, cn);
        }
    }

    fn fields(&mut self, s: &Node, cs: &Compound, co: &Compound, cn: &Compound) {
        for (index, nf) in cn.items.iter().enumerate() {
            let key = &self.n[nf.key.clone().expect("keyed")];
            match (cs.field(self.s, key), co.field(self.o, key)) {
                (Some(sf), Some(of)) => self.node(&sf.value, &of.value, &nf.value),
                (Some(sf), None) => self.replace(&sf.value, &nf.value),
                (None, Some(of)) if self.same(&of.value, &nf.value) => {}
                (None, _) => {
                    // After the nearest earlier field (in the new order) the source has.
                    let anchor = cn.items[..index].iter().rev().find_map(|earlier| {
                        let key = &self.n[earlier.key.clone().expect("keyed")];
                        cs.items
                            .iter()
                            .position(|i| i.key.as_ref().is_some_and(|k| &self.s[k.clone()] == key))
                    });
                    self.insert(s, cs, anchor, nf);
                }
            }
        }
        // A field the new text leaves out is at its default (or implied): leave it out too.
        let gone: Vec<bool> = cs
            .items
            .iter()
            .map(|i| {
                cn.field(self.n, &self.s[i.key.clone().expect("keyed")])
                    .is_none()
            })
            .collect();
        self.remove(cs, &gone);
    }

    fn sequence(&mut self, s: &Node, n: &Node, cs: &Compound, co: &Compound, cn: &Compound) {
        let (si, oi, ni) = (&cs.items, &co.items, &cn.items);
        if si.len() != oi.len() {
            return self.replace(s, n);
        }
        let shorter = oi.len().min(ni.len());
        let prefix = (0..shorter)
            .take_while(|&i| self.same(&oi[i].value, &ni[i].value))
            .count();
        let suffix = (0..shorter - prefix)
            .take_while(|&i| self.same(&oi[oi.len() - 1 - i].value, &ni[ni.len() - 1 - i].value))
            .count();
        let (old_mid, new_mid) = (oi.len() - prefix - suffix, ni.len() - prefix - suffix);
        let paired = old_mid.min(new_mid);
        for i in prefix..prefix + paired {
            self.node(&si[i].value, &oi[i].value, &ni[i].value);
        }
        if old_mid > paired {
            let gone: Vec<bool> = (0..si.len())
                .map(|i| (prefix + paired..prefix + old_mid).contains(&i))
                .collect();
            self.remove(cs, &gone);
        }
        // New items go, in order, after the last source item kept before them.
        let at = prefix + paired;
        for item in &ni[at..prefix + new_mid] {
            self.insert(s, cs, at.checked_sub(1), item);
        }
    }

    /// Rewrites the source value `s` as the new value `n`.
    fn replace(&mut self, s: &Node, n: &Node) {
        let text = if self.s[s.span.clone()].contains('\n') {
            self.reindented(n.span.clone(), &indent_at(self.s, s.span.start))
        } else {
            self.compact(n)
        };
        self.edits.push((s.span.clone(), text));
    }

    /// Inserts the new item `n` into the source compound `s` (which has items): after its item
    /// `anchor`, or before its first item.
    fn insert(&mut self, s: &Node, cs: &Compound, anchor: Option<usize>, n: &Item) {
        let first = &cs.items[0];
        let multiline = self.s[s.span.start..first.span.start].contains('\n');
        let indent = indent_at(self.s, first.span.start);
        let text = if multiline {
            self.reindented(n.span.clone(), &indent)
        } else {
            self.compact_item(n)
        };
        let Some(anchor) = anchor else {
            let sep = if multiline {
                format!(",\n{indent}")
            } else {
                ", ".to_owned()
            };
            return self
                .edits
                .push((first.span.start..first.span.start, format!("{text}{sep}")));
        };
        let a = &cs.items[anchor];
        let edit = match (multiline, a.comma) {
            (true, Some(comma)) => {
                // After the anchor's line, so a comment ending that line stays with it.
                let line_end = line_end_after(self.s, comma + 1);
                (line_end..line_end, format!("\n{indent}{text},"))
            }
            (true, None) => (a.span.end..a.span.end, format!(",\n{indent}{text}")),
            (false, _) => (a.span.end..a.span.end, format!(", {text}")),
        };
        self.edits.push(edit);
    }

    /// Removes the source items marked in `gone`, with their commas and, where an item had its
    /// own lines, those lines.
    fn remove(&mut self, cs: &Compound, gone: &[bool]) {
        let items = &cs.items;
        let mut i = 0;
        while i < items.len() {
            if !gone[i] {
                i += 1;
                continue;
            }
            let mut j = i;
            while j + 1 < items.len() && gone[j + 1] {
                j += 1;
            }
            let end_of = |item: &Item| item.comma.map_or(item.span.end, |c| c + 1);
            let range = if j + 1 < items.len() {
                whole_lines(self.s, items[i].span.start..end_of(&items[j]))
            } else if i > 0 {
                match items[j].comma {
                    Some(c) => end_of(&items[i - 1])..c + 1,
                    None => items[i - 1].span.end..items[j].span.end,
                }
            } else {
                items[i].span.start..end_of(&items[j])
            };
            self.edits.push((range, String::new()));
            i = j + 1;
        }
    }

    /// The new value at `span` in its pretty layout, its lines moved from the new text's
    /// indentation to `indent`.
    fn reindented(&self, span: Range<usize>, indent: &str) -> String {
        let from = indent_at(self.n, span.start).len();
        let mut lines = self.n[span].split('\n');
        let mut out = lines.next().unwrap_or_default().to_owned();
        for line in lines {
            let strip = line.len() - line.trim_start_matches(' ').len();
            out.push('\n');
            out.push_str(indent);
            out.push_str(&line[strip.min(from)..]);
        }
        out
    }

    /// The new value on one line: `Name(a: 1.0, b: (2.0, 3.0))`.
    fn compact(&self, n: &Node) -> String {
        let Some(c) = compound(n) else {
            return self.n[n.span.clone()].to_owned();
        };
        let (open, close) = match c.bracket {
            Bracket::Paren => ("(", ")"),
            Bracket::Square => ("[", "]"),
            Bracket::Brace => ("{", "}"),
        };
        let name = c.name.clone().map_or("", |r| &self.n[r]);
        let items: Vec<String> = c.items.iter().map(|i| self.compact_item(i)).collect();
        format!("{name}{open}{}{close}", items.join(", "))
    }

    fn compact_item(&self, item: &Item) -> String {
        match &item.key {
            Some(key) => format!("{}: {}", &self.n[key.clone()], self.compact(&item.value)),
            None => self.compact(&item.value),
        }
    }
}

/// The spaces at the start of the line holding byte `at`.
fn indent_at(text: &str, at: usize) -> String {
    let start = text[..at].rfind('\n').map_or(0, |i| i + 1);
    text[start..]
        .chars()
        .take_while(|c| *c == ' ' || *c == '\t')
        .collect()
}

/// Where the line goes on after `at`: past spaces and a `//` comment, before the newline; `at`
/// itself when something else follows on the line.
fn line_end_after(text: &str, at: usize) -> usize {
    let rest = &text[at..];
    let blank = rest.len() - rest.trim_start_matches([' ', '\t']).len();
    let after = &rest[blank..];
    if after.starts_with("//") {
        at + blank + after.find('\n').unwrap_or(after.len())
    } else if after.starts_with('\n') || after.starts_with("\r\n") || after.is_empty() {
        at + blank
    } else {
        at
    }
}

/// `range` widened to whole lines when it holds everything on them but spaces and a trailing
/// `//` comment.
fn whole_lines(text: &str, range: Range<usize>) -> Range<usize> {
    let line_start = text[..range.start].rfind('\n').map_or(0, |i| i + 1);
    let end = line_end_after(text, range.end);
    if text[line_start..range.start].trim().is_empty() && text[end..].starts_with('\n') {
        line_start..end + 1
    } else {
        range
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::brush::{Brush, CsgOp, Shape};
    use crate::scene::DEFAULT_SCENE_RON;

    /// The lines of `before` and `after` that differ: (removed, added), by a longest common
    /// subsequence of lines.
    fn line_diff(before: &str, after: &str) -> (Vec<String>, Vec<String>) {
        let (a, b): (Vec<&str>, Vec<&str>) = (before.lines().collect(), after.lines().collect());
        let mut lcs = vec![vec![0usize; b.len() + 1]; a.len() + 1];
        for i in (0..a.len()).rev() {
            for j in (0..b.len()).rev() {
                lcs[i][j] = if a[i] == b[j] {
                    lcs[i + 1][j + 1] + 1
                } else {
                    lcs[i + 1][j].max(lcs[i][j + 1])
                };
            }
        }
        let (mut i, mut j, mut removed, mut added) = (0, 0, Vec::new(), Vec::new());
        while i < a.len() || j < b.len() {
            if i < a.len() && j < b.len() && a[i] == b[j] {
                (i, j) = (i + 1, j + 1);
            } else if j < b.len() && (i == a.len() || lcs[i][j + 1] >= lcs[i + 1][j]) {
                added.push(b[j].to_owned());
                j += 1;
            } else {
                removed.push(a[i].to_owned());
                i += 1;
            }
        }
        (removed, added)
    }

    fn saved(scene: &Scene, source: &str) -> String {
        let text = scene.to_ron_preserving(source).unwrap();
        assert_eq!(
            &Scene::from_ron(&text, "patched").unwrap(),
            scene,
            "the patched text loads to the edited scene:\n{text}"
        );
        text
    }

    fn comments(text: &str) -> Vec<&str> {
        text.lines()
            .filter(|l| l.trim_start().starts_with("//"))
            .collect()
    }

    #[test]
    fn an_unchanged_scene_saves_its_source_byte_for_byte() {
        let scene = Scene::from_ron(DEFAULT_SCENE_RON, "creature").unwrap();
        assert_eq!(saved(&scene, DEFAULT_SCENE_RON), DEFAULT_SCENE_RON);
    }

    #[test]
    fn one_changed_radius_is_a_one_line_diff_with_comments_kept() {
        let mut scene = Scene::default_scene();
        let nostril = scene.brushes.iter_mut().find(|b| b.name == "nostril left");
        nostril.unwrap().shape = Shape::Sphere { radius: 0.05 };
        let text = saved(&scene, DEFAULT_SCENE_RON);
        let (removed, added) = line_diff(DEFAULT_SCENE_RON, &text);
        assert_eq!(removed.len(), 1, "{removed:?}");
        assert_eq!(
            added,
            [removed[0].replace("radius: 0.035", "radius: 0.05")],
            "only the number changed"
        );
        assert_eq!(comments(&text), comments(DEFAULT_SCENE_RON));
        assert!(!comments(&text).is_empty());
    }

    #[test]
    fn an_added_brush_adds_lines_and_a_deleted_one_removes_its_own() {
        let mut scene = Scene::default_scene();
        let mut ball = Brush::new(Shape::Sphere { radius: 0.5 });
        ball.name = "ball".into();
        scene.brushes.push(ball);
        let text = saved(&scene, DEFAULT_SCENE_RON);
        let (removed, added) = line_diff(DEFAULT_SCENE_RON, &text);
        assert!(removed.is_empty(), "{removed:?}");
        assert!(added.iter().any(|l| l.contains("\"ball\"")), "{added:?}");
        assert!(added.len() < 30, "{} lines added", added.len());
        // Each added line is indented as deep as its place: the brush at the list's four spaces.
        assert!(added[0].starts_with("    Brush(") || added[0].starts_with("    Brush"));

        let mut fewer = Scene::default_scene();
        let at = fewer.brushes.iter().position(|b| b.name == "brow").unwrap();
        fewer.brushes.remove(at);
        let text = saved(&fewer, DEFAULT_SCENE_RON);
        let (removed, added) = line_diff(DEFAULT_SCENE_RON, &text);
        assert!(added.is_empty(), "{added:?}");
        assert_eq!(removed.len(), 2, "the brow's two lines: {removed:?}");
        assert!(removed[0].contains("\"brow\""));
    }

    #[test]
    fn a_field_left_out_as_default_is_written_when_it_changes() {
        let source = "// a comment\nScene(\n  version: 1,\n  brushes: [\n    // the only brush\n    Brush(shape: Sphere(radius: 1.0)), // trailing\n  ],\n)\n";
        let mut scene = Scene::from_ron(source, "s").unwrap();
        scene.brushes[0].op = CsgOp::Subtract;
        scene.brushes[0].blend = 0.25;
        scene.camera.fov_y = 50.0;
        let text = saved(&scene, source);
        assert!(
            text.contains(
                "Brush(shape: Sphere(radius: 1.0), op: Subtract, blend: 0.25), // trailing"
            ),
            "{text}"
        );
        assert!(
            text.starts_with("// a comment\nScene(\n  version: 1,\n  camera: Camera("),
            "{text}"
        );
        assert!(text.contains("    // the only brush\n"), "{text}");
    }

    #[test]
    fn unpatchable_source_falls_back_to_the_canonical_layout() {
        let scene = Scene::default_scene();
        let text = scene.to_ron_preserving("not a scene").unwrap();
        assert_eq!(text, scene.to_ron().unwrap() + "\n");
    }
}
