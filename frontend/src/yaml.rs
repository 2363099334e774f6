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
/// Most bytes of scalar text a file may expand to, aliases included (64 MiB: 64 times
/// [`MAX_FILE_BYTES`]). The copies of anchored values kept for later aliases are held to
/// the same two limits, so a file costs at most a small multiple of them in memory.
pub const MAX_EXPANDED_BYTES: usize = 64 << 20;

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

/// What a value adds to the tree: its nodes and the bytes of its scalar text.
#[derive(Clone, Copy, Default)]
struct Cost {
    nodes: usize,
    bytes: usize,
}

/// An open sequence or mapping: its items so far, where it starts, its anchor, and the
/// tree's cost when it opened (what it adds is the cost since).
enum Frame {
    Seq(Vec<Yaml>, usize, usize, Cost),
    Map(Vec<(Yaml, Yaml)>, Option<Yaml>, usize, usize, Cost),
}

struct Builder<'s> {
    src: &'s str,
    stack: Vec<Frame>,
    /// Each anchored value by anchor id, with its cost (a lookup per alias: a linear
    /// search made many aliases of many anchors quadratic).
    anchors: FxHashMap<usize, (Yaml, Cost)>,
    root: Option<Yaml>,
    /// The tree's nodes and text so far, aliases expanded.
    cost: Cost,
    /// What the copies in `anchors` hold.
    held: Cost,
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

/// Which limit a file passes.
enum Limit {
    Nodes,
    Bytes,
}

/// `a + b` when it is within the limits on nodes and text, else which limit it passes.
fn within(a: Cost, b: Cost) -> Result<Cost, Limit> {
    let nodes = a.nodes.saturating_add(b.nodes);
    let bytes = a.bytes.saturating_add(b.bytes);
    if nodes > MAX_NODES {
        Err(Limit::Nodes)
    } else if bytes > MAX_EXPANDED_BYTES {
        Err(Limit::Bytes)
    } else {
        Ok(Cost { nodes, bytes })
    }
}

impl Builder<'_> {
    fn fail(&mut self, msg: &str, at: usize) {
        if self.error.is_none() {
            self.error = Some(ModelError::new(msg, Some(at..at + 1), ""));
        }
    }

    /// Adds a finished value to its parent; `cost` is what it added to the tree. An
    /// anchored value is copied for its aliases once the copy is known to fit.
    fn push_value(&mut self, y: Yaml, anchor: usize, cost: Cost, at: usize) {
        if anchor > 0 {
            match within(self.held, cost) {
                Ok(held) => {
                    self.held = held;
                    self.anchors.insert(anchor, (y.clone(), cost));
                }
                Err(what) => {
                    let limit = match what {
                        Limit::Nodes => format!("{MAX_NODES} values"),
                        Limit::Bytes => format!("{} MiB of text", MAX_EXPANDED_BYTES >> 20),
                    };
                    return self.fail(
                        &format!("the anchored values of this file hold more than {limit}"),
                        at,
                    );
                }
            }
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

    /// Refuses a tag: a model is plain YAML, and a tag (`!!binary`, `!include`, even
    /// `!!str`) would otherwise be dropped silently.
    fn fail_tag(&mut self, tag: &yaml_rust2::parser::Tag, at: usize) {
        // The reader resolves `!!` to the YAML core schema's prefix: show it as written.
        let handle = match tag.handle.as_str() {
            "tag:yaml.org,2002:" => "!!",
            h => h,
        };
        self.fail(
            &format!(
                "YAML tags are not supported (`{handle}{}`): write the value without it",
                tag.suffix
            ),
            at,
        );
    }

    /// What the tree gained since it cost `open`.
    fn since(&self, open: Cost) -> Cost {
        Cost {
            nodes: self.cost.nodes - open.nodes,
            bytes: self.cost.bytes - open.bytes,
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
            Event::Scalar(text, style, anchor, tag) => {
                if let Some(tag) = tag {
                    return self.fail_tag(&tag, at);
                }
                let cost = Cost {
                    nodes: 1,
                    bytes: text.len(),
                };
                // Unreachable without aliases: the file's own text is within both limits.
                self.cost = match within(self.cost, cost) {
                    Ok(c) => c,
                    Err(_) => return self.fail(&too_many(), at),
                };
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
                    cost,
                    at,
                );
            }
            Event::SequenceStart(anchor, tag) => {
                if let Some(tag) = tag {
                    return self.fail_tag(&tag, at);
                }
                if self.stack.len() >= MAX_DEPTH {
                    return self.fail(&format!("nesting deeper than {MAX_DEPTH} levels"), at);
                }
                let open = self.cost;
                self.cost.nodes += 1;
                self.stack.push(Frame::Seq(Vec::new(), at, anchor, open));
            }
            Event::MappingStart(anchor, tag) => {
                if let Some(tag) = tag {
                    return self.fail_tag(&tag, at);
                }
                if self.stack.len() >= MAX_DEPTH {
                    return self.fail(&format!("nesting deeper than {MAX_DEPTH} levels"), at);
                }
                let open = self.cost;
                self.cost.nodes += 1;
                self.stack
                    .push(Frame::Map(Vec::new(), None, at, anchor, open));
            }
            Event::SequenceEnd => {
                if let Some(Frame::Seq(v, start, anchor, open)) = self.stack.pop() {
                    let end = v.last().map_or(start + 1, |y| y.span.end);
                    self.push_value(
                        Yaml {
                            value: Value::Seq(v),
                            span: start..end.max(start + 1),
                        },
                        anchor,
                        self.since(open),
                        at,
                    );
                }
            }
            Event::MappingEnd => {
                if let Some(Frame::Map(v, _, start, anchor, open)) = self.stack.pop() {
                    let end = v.last().map_or(start + 1, |(_, y)| y.span.end);
                    self.push_value(
                        Yaml {
                            value: Value::Map(v),
                            span: start..end.max(start + 1),
                        },
                        anchor,
                        self.since(open),
                        at,
                    );
                }
            }
            Event::Alias(id) => {
                // The limits are checked on the anchored value's recorded cost before it
                // is copied: a copy too large is never made.
                let Some(&(_, cost)) = self.anchors.get(&id) else {
                    let open = self.stack.iter().any(|f| match f {
                        Frame::Seq(_, _, anchor, _) | Frame::Map(_, _, _, anchor, _) => {
                            *anchor == id
                        }
                    });
                    if open {
                        return self.fail(
                            "this alias is inside the value of its own anchor (a recursive alias): it has no finite expansion",
                            at,
                        );
                    }
                    return self.fail("alias to an unknown anchor", at);
                };
                match within(self.cost, cost) {
                    Ok(c) => self.cost = c,
                    Err(Limit::Nodes) => {
                        return self.fail(
                            &format!(
                                "file expands to more than {MAX_NODES} values (aliases included)"
                            ),
                            at,
                        );
                    }
                    Err(Limit::Bytes) => {
                        return self.fail(
                            &format!(
                                "aliases expand to more than {} MiB of text (this alias passes the limit)",
                                MAX_EXPANDED_BYTES >> 20
                            ),
                            at,
                        );
                    }
                }
                let y = self.anchors[&id].0.clone();
                self.push_value(y, 0, cost, at);
            }
            _ => {}
        }
        if self.cost.nodes > MAX_NODES {
            self.fail(&too_many(), at);
        }
    }
}

/// The message of a file that expands past the limit on nodes or text.
fn too_many() -> String {
    format!(
        "file expands to more than {MAX_NODES} values or {} MiB of text",
        MAX_EXPANDED_BYTES >> 20
    )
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
    // Likewise DEL and the C1 controls but NEL (YAML's printable set leaves them out).
    let c1 = |c: char| c == '\u{7f}' || (('\u{80}'..='\u{9f}').contains(&c) && c != '\u{85}');
    if let Some((at, c)) = src.char_indices().find(|&(_, c)| c1(c)) {
        let e = ModelError::new(
            format!(
                "the file contains a control character (U+{:04X}), which YAML does not allow",
                c as u32
            ),
            Some(at..at + c.len_utf8()),
            "",
        )
        .label("here")
        .help(format!(
            "remove it, or write it as the escape `\\u{:04X}` in a double-quoted string",
            c as u32
        ));
        return Err(Box::new(e));
    }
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
        cost: Cost::default(),
        held: Cost::default(),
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
        if e.info()
            .contains("must be followed by a valid YAML whitespace")
            && (src[..at].ends_with('\t') || src[at..].starts_with('\t'))
        {
            let tab = if src[at..].starts_with('\t') {
                at
            } else {
                at - 1
            };
            return fail(
                "a tab after `:`: YAML separates a key from its value with a space, not a tab"
                    .into(),
                Some(tab),
            );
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

    /// `s: &a '<len x>'` then a flow list of `n` aliases `*a`, and where alias `i` is.
    fn aliases_of_one_string(len: usize, n: usize) -> (String, impl Fn(usize) -> usize) {
        let head = format!("s: &a '{}'\nl: [", "x".repeat(len));
        let start = head.len();
        let mut src = head;
        src.push_str(&vec!["*a"; n].join(","));
        src.push_str("]\n");
        (src, move |i| start + 3 * i)
    }

    #[test]
    fn aliases_are_limited_by_the_text_they_expand_to() {
        // 300 aliases of a 300 kB string would be 90 MB of text in 300 values: few nodes,
        // much memory. The alias that passes 64 MiB is refused, where it is written.
        let len = 300_000;
        let (src, alias_at) = aliases_of_one_string(len, 300);
        assert!(src.len() < MAX_FILE_BYTES);
        let (msg, at) = error_at(&src);
        assert_eq!(
            msg,
            "aliases expand to more than 64 MiB of text (this alias passes the limit)"
        );
        // The string itself is the first copy; alias k (0-based) makes k + 2.
        let first_over = MAX_EXPANDED_BYTES / len - 1;
        assert_eq!(at, alias_at(first_over), "{}", &src[at..at + 2]);
        // Within the limit the same file shape reads.
        let (ok, _) = aliases_of_one_string(len, first_over);
        assert!(parse(&ok).is_ok());
    }

    #[test]
    fn copies_kept_for_aliases_count_against_the_limits() {
        // Each anchor keeps a copy of its value for later aliases: nested anchors around
        // 50 MiB of expanded text would keep 50 MiB per level.
        let len = 250_000;
        let n = (50 << 20) / len;
        let mut src = format!("s: &a '{}'\nl: &b0 [&b1 [&b2 [", "x".repeat(len));
        src.push_str(&vec!["*a"; n].join(","));
        src.push_str("]]]\n");
        let (msg, _) = error_at(&src);
        assert_eq!(
            msg,
            "the anchored values of this file hold more than 64 MiB of text"
        );
        // Without the anchors the same text is within the limit.
        assert!(
            parse(
                &src.replace("&b0 ", "")
                    .replace("&b1 ", "")
                    .replace("&b2 ", "")
            )
            .is_ok()
        );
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
