//! A lossless view of RON text: the byte span of every value, with comments and layout left in
//! the text between them, so a writer can replace single values and keep everything else.
//!
//! The tree only records where values are; it never rebuilds text, so whatever it does not model
//! (comments, blank lines, the `#![enable(…)]` attributes at the top) stays as it was.

use std::ops::Range;

/// One value and where it is in the text.
#[derive(Debug, Clone)]
pub(crate) struct Node {
    /// The value's bytes, from its first character to its closing bracket.
    pub span: Range<usize>,
    /// What kind of value it is.
    pub kind: Kind,
}

/// The kinds of value the writer tells apart.
#[derive(Debug, Clone)]
pub(crate) enum Kind {
    /// A number, string, character, bool or bare identifier (a unit variant, `None`).
    Scalar,
    /// Something in brackets: a struct, a tuple (struct), a list or a map.
    Compound(Compound),
}

/// The bracket a compound value uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Bracket {
    /// `( … )`: structs, tuples, tuple structs, `Some(…)`.
    Paren,
    /// `[ … ]`: lists.
    Square,
    /// `{ … }`: maps.
    Brace,
}

/// A bracketed value and its items.
#[derive(Debug, Clone)]
pub(crate) struct Compound {
    /// The name before the bracket (`Brush` in `Brush(…)`), when written.
    pub name: Option<Range<usize>>,
    /// Which bracket.
    pub bracket: Bracket,
    /// Whether the items are `key: value` (struct fields or map entries).
    pub keyed: bool,
    /// The items in order.
    pub items: Vec<Item>,
}

/// One item of a compound value.
#[derive(Debug, Clone)]
pub(crate) struct Item {
    /// The whole item: `name: value` or `value`.
    pub span: Range<usize>,
    /// A struct field's name or a map entry's key.
    pub key: Option<Range<usize>>,
    /// The value.
    pub value: Node,
    /// Where the comma after the item is, if there is one.
    pub comma: Option<usize>,
}

impl Compound {
    /// The item whose key reads `key` in `text`.
    pub fn field<'a>(&'a self, text: &str, key: &str) -> Option<&'a Item> {
        self.items
            .iter()
            .find(|i| i.key.as_ref().is_some_and(|k| &text[k.clone()] == key))
    }
}

/// Where and why the text is not RON the tree understands.
#[derive(Debug, Clone, PartialEq, Eq)]
pub(crate) struct ParseError {
    /// Byte offset of the problem.
    pub at: usize,
    /// What was expected.
    pub message: &'static str,
}

/// Parses one RON value (with leading attributes, comments and trailing trivia) into a tree.
pub(crate) fn parse(text: &str) -> Result<Node, ParseError> {
    let mut p = Parser {
        b: text.as_bytes(),
        pos: 0,
    };
    loop {
        p.trivia();
        if p.b[p.pos..].starts_with(b"#!") {
            p.skip_attribute()?;
        } else {
            break;
        }
    }
    let root = p.value()?;
    p.trivia();
    if p.pos != p.b.len() {
        return Err(p.error("only comments after the value"));
    }
    Ok(root)
}

struct Parser<'a> {
    b: &'a [u8],
    pos: usize,
}

/// A byte of a number or identifier.
fn is_word(c: u8) -> bool {
    c.is_ascii_alphanumeric() || matches!(c, b'_' | b'.' | b'+' | b'-')
}

impl Parser<'_> {
    fn error(&self, message: &'static str) -> ParseError {
        ParseError {
            at: self.pos,
            message,
        }
    }

    fn peek(&self) -> Option<u8> {
        self.b.get(self.pos).copied()
    }

    /// Skips whitespace, `//` comments and (nested) `/* */` comments.
    fn trivia(&mut self) {
        loop {
            while self.peek().is_some_and(|c| c.is_ascii_whitespace()) {
                self.pos += 1;
            }
            let rest = &self.b[self.pos..];
            if rest.starts_with(b"//") {
                while self.peek().is_some_and(|c| c != b'\n') {
                    self.pos += 1;
                }
            } else if rest.starts_with(b"/*") {
                let mut depth = 0usize;
                while self.pos < self.b.len() {
                    let rest = &self.b[self.pos..];
                    if rest.starts_with(b"/*") {
                        depth += 1;
                        self.pos += 2;
                    } else if rest.starts_with(b"*/") {
                        depth -= 1;
                        self.pos += 2;
                        if depth == 0 {
                            break;
                        }
                    } else {
                        self.pos += 1;
                    }
                }
            } else {
                return;
            }
        }
    }

    fn skip_attribute(&mut self) -> Result<(), ParseError> {
        while let Some(c) = self.peek() {
            self.pos += 1;
            if c == b']' {
                return Ok(());
            }
        }
        Err(self.error("`]` closing the attribute"))
    }

    fn value(&mut self) -> Result<Node, ParseError> {
        self.trivia();
        let start = self.pos;
        let c = self.peek().ok_or_else(|| self.error("a value"))?;
        match c {
            b'(' => self.compound(start, None, Bracket::Paren),
            b'[' => self.compound(start, None, Bracket::Square),
            b'{' => self.compound(start, None, Bracket::Brace),
            b'"' | b'\'' => {
                self.quoted()?;
                Ok(self.scalar(start))
            }
            b'r' if matches!(self.b.get(self.pos + 1), Some(b'"' | b'#')) => {
                self.raw_string()?;
                Ok(self.scalar(start))
            }
            b'b' if matches!(self.b.get(self.pos + 1), Some(b'"' | b'\'')) => {
                self.pos += 1;
                self.quoted()?;
                Ok(self.scalar(start))
            }
            c if is_word(c) => {
                while self.peek().is_some_and(is_word) {
                    self.pos += 1;
                }
                let word = start..self.pos;
                let identifier = c.is_ascii_alphabetic() || c == b'_';
                let after = self.pos;
                self.trivia();
                if identifier && self.peek() == Some(b'(') {
                    let open = self.pos;
                    let node = self.compound(open, Some(word), Bracket::Paren)?;
                    Ok(Node {
                        span: start..node.span.end,
                        kind: node.kind,
                    })
                } else {
                    self.pos = after;
                    Ok(self.scalar(start))
                }
            }
            _ => Err(self.error("a value")),
        }
    }

    fn scalar(&self, start: usize) -> Node {
        Node {
            span: start..self.pos,
            kind: Kind::Scalar,
        }
    }

    /// A `"…"` string or `'…'` character, escapes included.
    fn quoted(&mut self) -> Result<(), ParseError> {
        let quote = self.b[self.pos];
        self.pos += 1;
        while let Some(c) = self.peek() {
            self.pos += 1;
            if c == b'\\' {
                self.pos += 1;
            } else if c == quote {
                return Ok(());
            }
        }
        Err(self.error("the closing quote"))
    }

    /// `r"…"` or `r#"…"#`.
    fn raw_string(&mut self) -> Result<(), ParseError> {
        self.pos += 1;
        let hashes = self.b[self.pos..]
            .iter()
            .take_while(|&&c| c == b'#')
            .count();
        self.pos += hashes;
        if self.peek() != Some(b'"') {
            return Err(self.error("`\"` opening the raw string"));
        }
        self.pos += 1;
        let mut close = vec![b'"'];
        close.extend(std::iter::repeat_n(b'#', hashes));
        while self.pos < self.b.len() {
            if self.b[self.pos..].starts_with(&close) {
                self.pos += close.len();
                return Ok(());
            }
            self.pos += 1;
        }
        Err(self.error("the raw string's end"))
    }

    /// The item key at the cursor if there is one: a field name followed by `:` (in parentheses)
    /// or any value followed by `:` (in braces).
    fn key(&mut self, bracket: Bracket) -> Result<Option<Range<usize>>, ParseError> {
        let start = self.pos;
        let key = match bracket {
            Bracket::Square => return Ok(None),
            Bracket::Brace => self.value()?.span,
            Bracket::Paren => {
                if !self
                    .peek()
                    .is_some_and(|c| c.is_ascii_alphabetic() || c == b'_')
                {
                    return Ok(None);
                }
                while self
                    .peek()
                    .is_some_and(|c| c.is_ascii_alphanumeric() || c == b'_')
                {
                    self.pos += 1;
                }
                start..self.pos
            }
        };
        self.trivia();
        let is_key = self.peek() == Some(b':') && self.b.get(self.pos + 1) != Some(&b':');
        if is_key {
            self.pos += 1;
            Ok(Some(key))
        } else if bracket == Bracket::Brace {
            Err(self.error("`:` after a map key"))
        } else {
            self.pos = start;
            Ok(None)
        }
    }

    fn compound(
        &mut self,
        start: usize,
        name: Option<Range<usize>>,
        bracket: Bracket,
    ) -> Result<Node, ParseError> {
        let close = match bracket {
            Bracket::Paren => b')',
            Bracket::Square => b']',
            Bracket::Brace => b'}',
        };
        self.pos += 1;
        let mut items = Vec::new();
        loop {
            self.trivia();
            match self.peek() {
                None => return Err(self.error("a closing bracket")),
                Some(c) if c == close => {
                    self.pos += 1;
                    break;
                }
                Some(_) => {}
            }
            let item_start = self.pos;
            let key = self.key(bracket)?;
            let value = self.value()?;
            let mut item = Item {
                span: item_start..value.span.end,
                key,
                value,
                comma: None,
            };
            self.trivia();
            match self.peek() {
                Some(b',') => {
                    item.comma = Some(self.pos);
                    self.pos += 1;
                }
                Some(c) if c == close => {}
                _ => return Err(self.error("`,` or a closing bracket")),
            }
            items.push(item);
        }
        let keyed = !items.is_empty() && items.iter().all(|i| i.key.is_some());
        Ok(Node {
            span: start..self.pos,
            kind: Kind::Compound(Compound {
                name,
                bracket,
                keyed,
                items,
            }),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn compound(node: &Node) -> &Compound {
        match &node.kind {
            Kind::Compound(c) => c,
            Kind::Scalar => panic!("a compound value"),
        }
    }

    #[test]
    fn spans_cover_values_and_leave_comments_outside() {
        let text = "#![enable(implicit_some)]\n// top\nScene( /* a */ a: 1.5, // b\n  b: [Some((1, \"x)\")), None,], c: 'c' )\n// end\n";
        let root = parse(text).unwrap();
        let scene = compound(&root);
        assert_eq!(&text[scene.name.clone().unwrap()], "Scene");
        assert!(scene.keyed);
        let (start, end) = (text.find("Scene(").unwrap(), text.rfind(')').unwrap() + 1);
        assert_eq!(root.span, start..end);
        let a = scene.field(text, "a").unwrap();
        assert_eq!(&text[a.value.span.clone()], "1.5");
        assert_eq!(&text[a.span.clone()], "a: 1.5");
        let b = compound(&scene.field(text, "b").unwrap().value);
        assert_eq!(b.items.len(), 2);
        assert!(b.items[1].comma.is_some(), "the trailing comma is recorded");
        assert_eq!(&text[b.items[0].value.span.clone()], "Some((1, \"x)\"))");
        let c = scene.field(text, "c").unwrap();
        assert_eq!(&text[c.value.span.clone()], "'c'");
        assert!(c.comma.is_none());
    }

    #[test]
    fn broken_text_is_an_error() {
        assert!(parse("Scene(a: 1").is_err());
        assert!(parse("[1 2]").is_err());
        assert!(parse("(a: \"open)").is_err());
        assert!(parse("1 2").is_err());
    }
}
