//! The YAML reader, the only module that knows the YAML crate (yaml-rust2): it turns a
//! file into a tree of [`Yaml`] nodes with byte spans, within fixed limits on size,
//! nesting depth and alias expansion (so hostile files cost bounded time and memory).

use rustc_hash::FxHashMap;
use yaml_rust2::parser::{Event, MarkedEventReceiver, Parser};
use yaml_rust2::scanner::{Marker, TScalarStyle};

use crate::diagnostics::{ModelError, Span};

/// Largest model file accepted, in bytes.
pub const MAX_FILE_BYTES: usize = 1 << 20;
/// Deepest nesting of sequences and mappings accepted.
pub const MAX_DEPTH: usize = 64;
/// Most nodes a file may expand to, aliases included.
pub const MAX_NODES: usize = 200_000;

/// A YAML value with the span of its text.
#[derive(Clone, Debug)]
pub struct Yaml {
    /// The value.
    pub value: Value,
    /// Where it is written.
    pub span: Span,
}

/// The shape of a YAML value.
#[derive(Clone, Debug)]
pub enum Value {
    /// A scalar; `quoted` when written in quotes (then never a number or null).
    Scalar {
        /// The text, unescaped.
        text: String,
        /// Whether it was written in quotes.
        quoted: bool,
    },
    /// A sequence.
    Seq(Vec<Yaml>),
    /// A mapping, in source order.
    Map(Vec<(Yaml, Yaml)>),
}

impl Yaml {
    /// Whether this is a null (`~`, `null`, or nothing).
    pub fn is_null(&self) -> bool {
        matches!(&self.value, Value::Scalar { text, quoted: false } if text.is_empty() || text == "~" || text == "null")
    }

    /// What kind of value this is, for error messages.
    pub fn kind(&self) -> &'static str {
        match &self.value {
            Value::Scalar { .. } if self.is_null() => "nothing",
            Value::Scalar { .. } => "a scalar",
            Value::Seq(_) => "a list",
            Value::Map(_) => "a mapping",
        }
    }
}

enum Frame {
    Seq(Vec<Yaml>, usize, usize),
    Map(Vec<(Yaml, Yaml)>, Option<Yaml>, usize, usize),
}

struct Builder<'s> {
    src: &'s str,
    stack: Vec<Frame>,
    /// Each anchored value by anchor id, with its node count (a lookup per alias: a
    /// linear search made many aliases of many anchors quadratic).
    anchors: FxHashMap<usize, (Yaml, usize)>,
    root: Option<Yaml>,
    nodes: usize,
    error: Option<ModelError>,
    documents: usize,
    /// Where characters are, when the source is not plain ASCII.
    chars: Option<CharMap>,
}

/// The byte offset of each character of a source and the character index of the start of
/// each line, for placing yaml-rust2's markers. Its character `index` is not reliable
/// (inside block scalars it advances by the bytes of a multi-byte character, so spans
/// after a `é`, NEL or BOM there were one or two places off); its line and column (in
/// characters) are.
struct CharMap {
    bytes: Vec<usize>,
    lines: Vec<usize>,
}

impl CharMap {
    fn new(src: &str) -> CharMap {
        let mut bytes = Vec::with_capacity(src.len());
        let mut lines = vec![0];
        let mut chars = src.char_indices().peekable();
        while let Some((i, c)) = chars.next() {
            bytes.push(i);
            // yaml-rust2's line breaks: `\n`, `\r\n` and a lone `\r`.
            if c == '\n' || (c == '\r' && chars.peek().is_none_or(|&(_, d)| d != '\n')) {
                lines.push(bytes.len());
            }
        }
        CharMap { bytes, lines }
    }

    /// The byte offset of line `line` (1-based), column `col` (characters, 0-based).
    fn byte(&self, line: usize, col: usize, len: usize) -> usize {
        let start = self.lines.get(line.wrapping_sub(1)).copied();
        start
            .and_then(|s| self.bytes.get(s + col).copied())
            .unwrap_or(len)
    }
}

fn count(y: &Yaml) -> usize {
    match &y.value {
        Value::Scalar { .. } => 1,
        Value::Seq(v) => 1 + v.iter().map(count).sum::<usize>(),
        Value::Map(v) => 1 + v.iter().map(|(k, x)| count(k) + count(x)).sum::<usize>(),
    }
}

impl Builder<'_> {
    fn fail(&mut self, msg: &str, at: usize) {
        if self.error.is_none() {
            self.error = Some(ModelError::new(msg, Some(at..at + 1), ""));
        }
    }

    fn push_value(&mut self, y: Yaml, anchor: usize) {
        if anchor > 0 {
            let n = count(&y);
            self.anchors.insert(anchor, (y.clone(), n));
        }
        match self.stack.last_mut() {
            None => self.root = Some(y),
            Some(Frame::Seq(v, ..)) => v.push(y),
            Some(Frame::Map(v, key, ..)) => match key.take() {
                None => *key = Some(y),
                Some(k) => v.push((k, y)),
            },
        }
    }

    /// The byte offset of a marker (spans are bytes).
    fn byte_index(&self, m: Marker) -> usize {
        match &self.chars {
            None => m.index().min(self.src.len()),
            Some(map) => map.byte(m.line(), m.col(), self.src.len()),
        }
    }
}

impl MarkedEventReceiver for Builder<'_> {
    fn on_event(&mut self, ev: Event, mark: Marker) {
        if self.error.is_some() {
            return;
        }
        let at = self.byte_index(mark);
        match ev {
            Event::DocumentStart => {
                self.documents += 1;
                if self.documents > 1 {
                    self.fail(
                        "a model file holds one YAML document, this one has more",
                        at,
                    );
                }
            }
            Event::Scalar(text, style, anchor, _) => {
                self.nodes += 1;
                let quoted = !matches!(style, TScalarStyle::Plain);
                // The span covers the scalar as written when its text is verbatim in the
                // source; escapes, folded lines and block scalars change the text, and then
                // the span is the scalar's first character only, so that no offset into the
                // text is taken for a column.
                let open = match style {
                    TScalarStyle::Plain => Some(0),
                    TScalarStyle::SingleQuoted | TScalarStyle::DoubleQuoted => Some(1),
                    _ => None,
                };
                let verbatim = open.is_some_and(|o| {
                    self.src.get(at + o..at + o + text.len()) == Some(text.as_str())
                });
                let len = if verbatim {
                    text.len() + if quoted { 2 } else { 0 }
                } else {
                    1
                };
                let end = (at + len.max(1)).min(self.src.len().max(at + 1));
                self.push_value(
                    Yaml {
                        value: Value::Scalar { text, quoted },
                        span: at..end,
                    },
                    anchor,
                );
            }
            Event::SequenceStart(anchor, _) => {
                if self.stack.len() >= MAX_DEPTH {
                    return self.fail(&format!("nesting deeper than {MAX_DEPTH} levels"), at);
                }
                self.nodes += 1;
                self.stack.push(Frame::Seq(Vec::new(), at, anchor));
            }
            Event::MappingStart(anchor, _) => {
                if self.stack.len() >= MAX_DEPTH {
                    return self.fail(&format!("nesting deeper than {MAX_DEPTH} levels"), at);
                }
                self.nodes += 1;
                self.stack.push(Frame::Map(Vec::new(), None, at, anchor));
            }
            Event::SequenceEnd => {
                if let Some(Frame::Seq(v, start, anchor)) = self.stack.pop() {
                    let end = v.last().map_or(start + 1, |y| y.span.end);
                    self.push_value(
                        Yaml {
                            value: Value::Seq(v),
                            span: start..end.max(start + 1),
                        },
                        anchor,
                    );
                }
            }
            Event::MappingEnd => {
                if let Some(Frame::Map(v, _, start, anchor)) = self.stack.pop() {
                    let end = v.last().map_or(start + 1, |(_, y)| y.span.end);
                    self.push_value(
                        Yaml {
                            value: Value::Map(v),
                            span: start..end.max(start + 1),
                        },
                        anchor,
                    );
                }
            }
            Event::Alias(id) => {
                let Some((y, n)) = self.anchors.get(&id).cloned() else {
                    return self.fail("alias to an unknown anchor", at);
                };
                self.nodes += n;
                if self.nodes > MAX_NODES {
                    return self.fail(
                        &format!("file expands to more than {MAX_NODES} values (aliases included)"),
                        at,
                    );
                }
                self.push_value(y, 0);
            }
            _ => {}
        }
        if self.nodes > MAX_NODES {
            self.fail(&format!("file expands to more than {MAX_NODES} values"), at);
        }
    }
}

/// Parses one YAML document into a [`Yaml`] tree.
pub fn parse(src: &str) -> Result<Yaml, Box<ModelError>> {
    let fail = |msg: String, at: Option<usize>| {
        let e = ModelError::new(msg, at.map(|a| a..a + 1), "");
        Err(Box::new(if at.is_some() { e.label("here") } else { e }))
    };
    if src.len() > MAX_FILE_BYTES {
        return fail(
            format!(
                "file is {} bytes, more than the limit of {MAX_FILE_BYTES}",
                src.len()
            ),
            Some(0),
        );
    }
    // A byte-order mark is not part of the document: parse what follows and keep the
    // spans in the file's bytes.
    if let Some(rest) = src.strip_prefix('\u{feff}') {
        let by = src.len() - rest.len();
        let mut y = parse(rest).map_err(|mut e| {
            e.span = e.span.map(|s| s.start + by..s.end + by);
            e
        })?;
        shift(&mut y, by);
        return Ok(y);
    }
    // The YAML reader takes a NUL for the end of the text and would silently drop the
    // rest of the file; refuse it, and the other C0 controls YAML forbids, up front.
    if let Some(at) = src.bytes().position(is_forbidden_control) {
        let b = src.as_bytes()[at];
        let message = if b == 0 {
            "the file contains a NUL byte (U+0000), which YAML does not allow".to_owned()
        } else {
            format!("the file contains a control character (U+{b:04X}), which YAML does not allow")
        };
        let e = ModelError::new(message, Some(at..at + 1), "").label("here");
        return Err(Box::new(if b == 0 {
            e.help("remove it; NUL bytes often mean the file is not UTF-8 text (UTF-16, or binary)")
        } else {
            e.help(format!(
                "remove it, or write it as the escape `\\u{b:04X}` in a double-quoted string"
            ))
        }));
    }
    let chars = (!src.is_ascii()).then(|| CharMap::new(src));
    let mut b = Builder {
        src,
        stack: Vec::new(),
        anchors: FxHashMap::default(),
        root: None,
        nodes: 0,
        error: None,
        documents: 0,
        chars,
    };
    let mut parser = Parser::new_from_str(src);
    if let Err(e) = parser.load(&mut b, true) {
        let at = b.byte_index(*e.marker());
        if e.info().contains("recursion limit") {
            return fail(format!("nesting deeper than {MAX_DEPTH} levels"), Some(at));
        }
        return fail(format!("YAML syntax error: {}", e.info()), Some(at));
    }
    if let Some(e) = b.error {
        return Err(Box::new(e));
    }
    match b.root {
        Some(y) if !y.is_null() => Ok(y),
        _ => fail(
            "the file is empty: a model needs at least `bodies` and `joints`".into(),
            None,
        ),
    }
}

/// Whether `b` is a C0 control character that YAML does not allow (all but tab, line
/// feed and carriage return). In UTF-8 these bytes never occur inside a longer character.
fn is_forbidden_control(b: u8) -> bool {
    b < 0x20 && !matches!(b, b'\t' | b'\n' | b'\r')
}

/// Moves every span of a tree by `by` bytes.
fn shift(y: &mut Yaml, by: usize) {
    y.span = y.span.start + by..y.span.end + by;
    match &mut y.value {
        Value::Scalar { .. } => {}
        Value::Seq(v) => v.iter_mut().for_each(|x| shift(x, by)),
        Value::Map(v) => v.iter_mut().for_each(|(k, x)| {
            shift(k, by);
            shift(x, by);
        }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn error_at(src: &str) -> (String, usize) {
        let e = parse(src).expect_err("must be refused");
        (e.message, e.span.expect("located").start)
    }

    #[test]
    fn a_nul_byte_is_refused_where_it_is() {
        // Without the check the reader stops at the NUL and `b` is silently lost.
        let (msg, at) = error_at("a: 1\0\nb: [2\n");
        assert_eq!(
            msg,
            "the file contains a NUL byte (U+0000), which YAML does not allow"
        );
        assert_eq!(at, 4);
        for src in ["a: 1 # \0\n", "a: \"x\0\"\n", "a: |\n  x\0\n", "\0"] {
            assert!(error_at(src).0.contains("NUL byte"), "{src:?}");
        }
    }

    #[test]
    fn other_c0_controls_are_refused_but_tab_lf_cr_are_not() {
        for b in (0x01..0x20u8).filter(|b| !matches!(b, b'\t' | b'\n' | b'\r')) {
            let src = format!("a: x{}y\n", char::from(b));
            let (msg, at) = error_at(&src);
            assert_eq!(
                msg,
                format!(
                    "the file contains a control character (U+{b:04X}), which YAML does not allow"
                )
            );
            assert_eq!(at, 4);
        }
        assert!(parse("a: \"x\ty\"\r\nb: 2\n").is_ok());
    }

    #[test]
    fn a_control_after_a_byte_order_mark_is_located_in_the_file() {
        let (msg, at) = error_at("\u{feff}a: é\u{7}\n");
        assert!(msg.contains("U+0007"), "{msg}");
        assert_eq!(at, 3 + 3 + 2);
    }
}
