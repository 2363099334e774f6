//! Text helpers of the emitter: literals and identifiers as Rust spells them, [`Doc`] (an
//! expression with the places where it may break) and [`Code`], which lays lines out
//! within [`WIDTH`] columns.

/// Columns a line of emitted code stays within where it can be broken.
pub const WIDTH: usize = 100;

/// One level of indentation.
pub const INDENT: usize = 4;

/// An `f64` literal exactly as `proc_macro2::Literal::f64_unsuffixed` printed it: the
/// shortest decimal that reads back to the same bits (`Display`, never an exponent), with
/// `.0` added when it has no `.`. Negatives are `(-x)`, ±π is `core::f64::consts::PI`.
/// Non-finite values are refused before emission (`generate` checks every constant);
/// here they become the `f64` constants rather than a panic.
pub fn lit(x: f64) -> String {
    if x.is_nan() {
        return "f64::NAN".into();
    }
    if x.is_infinite() {
        return if x > 0.0 {
            "f64::INFINITY"
        } else {
            "f64::NEG_INFINITY"
        }
        .into();
    }
    if x == std::f64::consts::PI {
        return "core::f64::consts::PI".into();
    }
    if x == -std::f64::consts::PI {
        return "(-core::f64::consts::PI)".into();
    }
    let mut s = x.abs().to_string();
    if !s.contains('.') {
        s.push_str(".0");
    }
    if x < 0.0 { format!("(-{s})") } else { s }
}

/// Rust's keywords (strict, reserved and edition 2024's `gen`): names that must be raw.
const KEYWORDS: &[&str] = &[
    "as", "async", "await", "break", "const", "continue", "dyn", "else", "enum", "extern", "false",
    "fn", "for", "gen", "if", "impl", "in", "let", "loop", "match", "mod", "move", "mut", "pub",
    "ref", "return", "static", "struct", "trait", "true", "type", "unsafe", "use", "where",
    "while", "abstract", "become", "box", "do", "final", "macro", "override", "priv", "typeof",
    "unsized", "virtual", "yield", "try",
];

/// A Rust identifier for a model name (raw when it is a keyword: `r#type`).
pub fn ident(name: &str) -> String {
    if KEYWORDS.contains(&name) {
        format!("r#{name}")
    } else {
        name.to_owned()
    }
}

/// A string literal: `"…"` with the escapes of `char::escape_debug`, `'` left alone.
pub fn str_lit(s: &str) -> String {
    let mut out = String::with_capacity(s.len() + 2);
    out.push('"');
    for c in s.chars() {
        if c == '\'' {
            out.push(c);
        } else {
            out.extend(c.escape_debug());
        }
    }
    out.push('"');
    out
}

/// Columns a piece of text takes.
fn width_of(s: &str) -> usize {
    s.chars().count()
}

/// What a [`Doc::Chain`] joins: sums break before `+`/`-`, products before `*`/`/`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    /// `a + b - c`.
    Sum,
    /// `a * b / c`.
    Product,
}

/// Emitted text with the places where a line may break. Its flat text is the code; the
/// structure only guides the layout (a chain is not a parenthesized group: `a * b` as a
/// term of a sum is written without parentheses, as Rust's precedence reads it).
#[derive(Clone, Debug)]
pub enum Doc {
    /// Text that is never broken.
    Text(String),
    /// Operands joined by binary operators, broken before an operator.
    Chain {
        /// Sum or product.
        kind: Kind,
        /// The first operand.
        first: Box<Doc>,
        /// The operators and the operands after them.
        rest: Vec<(&'static str, Doc)>,
        /// Columns of the flat text.
        width: usize,
    },
    /// `open inner close`: parentheses, `-(…)`, `(…).powi(2)`.
    Wrap {
        /// Text before.
        open: String,
        /// What is wrapped (broken one level deeper).
        inner: Box<Doc>,
        /// Text after.
        close: String,
        /// Columns of the flat text.
        width: usize,
    },
    /// `[a, b]` or `(a, b)`: when too long, one item a line (items that are all text are
    /// packed several a line), with a trailing comma.
    List {
        /// `[` or `(`.
        open: &'static str,
        /// The items.
        items: Vec<Doc>,
        /// `]` or `)`.
        close: &'static str,
        /// Whether the last item of a broken list gets a comma too (not in C's calls).
        trailing: bool,
        /// Columns of the flat text.
        width: usize,
    },
}

impl Doc {
    /// Text that is never broken.
    pub fn text(s: impl Into<String>) -> Doc {
        Doc::Text(s.into())
    }

    /// Columns of the flat text.
    pub fn width(&self) -> usize {
        match self {
            Doc::Text(s) => width_of(s),
            Doc::Chain { width, .. } | Doc::Wrap { width, .. } | Doc::List { width, .. } => *width,
        }
    }

    /// `open inner close`.
    pub fn wrap(open: &str, inner: Doc, close: &str) -> Doc {
        let width = width_of(open) + inner.width() + width_of(close);
        Doc::Wrap {
            open: open.to_owned(),
            inner: Box::new(inner),
            close: close.to_owned(),
            width,
        }
    }

    /// `(inner)`.
    pub fn paren(inner: Doc) -> Doc {
        Doc::wrap("(", inner, ")")
    }

    /// The doc followed by `suffix` (a method call on it): kept in one piece with the
    /// closing parenthesis of a receiver.
    pub fn suffixed(self, suffix: &str) -> Doc {
        match self {
            Doc::Text(s) => Doc::Text(s + suffix),
            Doc::Wrap {
                open,
                inner,
                close,
                width,
            } => Doc::Wrap {
                open,
                inner,
                close: close + suffix,
                width: width + width_of(suffix),
            },
            other => Doc::wrap("", other, suffix),
        }
    }

    /// A list `open items close`.
    pub fn list(open: &'static str, items: Vec<Doc>, close: &'static str) -> Doc {
        let inner: usize = items.iter().map(Doc::width).sum();
        let width = open.len() + close.len() + inner + 2 * items.len().saturating_sub(1);
        Doc::List {
            open,
            items,
            close,
            trailing: true,
            width,
        }
    }

    /// A list whose last item gets no comma when it is broken (a C call's arguments).
    pub fn args(open: &'static str, items: Vec<Doc>, close: &'static str) -> Doc {
        match Doc::list(open, items, close) {
            Doc::List {
                open,
                items,
                close,
                width,
                ..
            } => Doc::List {
                open,
                items,
                close,
                trailing: false,
                width,
            },
            _ => unreachable!("a list"),
        }
    }

    /// `[a, b, …]`.
    pub fn array(items: Vec<Doc>) -> Doc {
        Doc::list("[", items, "]")
    }

    /// Operands joined by operators, `parts[0].0` ignored (`"-"` there is a unary minus:
    /// `-x`). A part that is itself a chain of the same kind is spliced in: the text is
    /// the same, and it breaks at the same level.
    pub fn chain(kind: Kind, parts: Vec<(&'static str, Doc)>) -> Doc {
        let mut first: Option<Doc> = None;
        let mut rest = Vec::new();
        for (op, d) in parts {
            let (head, tail) = match d {
                Doc::Chain {
                    kind: k,
                    first,
                    rest,
                    ..
                } if k == kind => (*first, rest),
                d => (d, Vec::new()),
            };
            if first.is_none() {
                first = Some(if op == "-" {
                    Doc::wrap("-", head, "")
                } else {
                    head
                });
            } else {
                rest.push((op, head));
            }
            rest.extend(tail);
        }
        let first = first.unwrap_or_else(|| Doc::text(""));
        if rest.is_empty() {
            return first;
        }
        let width = first.width()
            + rest
                .iter()
                .map(|(op, d)| op.len() + 2 + d.width())
                .sum::<usize>();
        Doc::Chain {
            kind,
            first: Box::new(first),
            rest,
            width,
        }
    }

    /// The flat text.
    fn flat(&self, out: &mut Code) {
        match self {
            Doc::Text(s) => out.push(s),
            Doc::Chain { first, rest, .. } => {
                first.flat(out);
                for (op, d) in rest {
                    out.push(" ");
                    out.push(op);
                    out.push(" ");
                    d.flat(out);
                }
            }
            Doc::Wrap {
                open, inner, close, ..
            } => {
                out.push(open);
                inner.flat(out);
                out.push(close);
            }
            Doc::List {
                open, items, close, ..
            } => {
                out.push(open);
                for (i, d) in items.iter().enumerate() {
                    if i > 0 {
                        out.push(", ");
                    }
                    d.flat(out);
                }
                out.push(close);
            }
        }
    }

    /// Writes the doc from the current column, flat if it fits with the `reserve` columns
    /// of text that must follow it on its last line, else broken: continuation lines of a
    /// chain and the items of a list are indented to `cont`.
    fn write(&self, out: &mut Code, cont: usize, reserve: usize) {
        if out.col + self.width() + reserve <= WIDTH {
            return self.flat(out);
        }
        match self {
            Doc::Text(s) => out.push(s),
            Doc::Chain { first, rest, .. } => write_chain(first, rest, out, cont, reserve),
            Doc::Wrap {
                open, inner, close, ..
            } => {
                out.push(open);
                inner.write(out, cont, reserve + width_of(close));
                out.push(close);
            }
            Doc::List {
                open,
                items,
                close,
                trailing,
                ..
            } => {
                out.push(open);
                write_items(items, out, cont, *trailing);
                out.newline(cont.saturating_sub(INDENT));
                out.push(close);
            }
        }
    }
}

/// A chain that does not fit: operands packed on lines starting with their operator; an
/// operand too long for a line is broken one level deeper, and what follows it starts a
/// new line. `reserve` columns follow the last operand.
fn write_chain(
    first: &Doc,
    rest: &[(&'static str, Doc)],
    out: &mut Code,
    cont: usize,
    reserve: usize,
) {
    let mut lines = out.lines;
    first.write(out, cont + INDENT, 0);
    for (i, (op, d)) in rest.iter().enumerate() {
        let after = if i + 1 == rest.len() { reserve } else { 0 };
        let fits = out.col + op.len() + 2 + d.width() + after <= WIDTH;
        if fits && out.lines == lines {
            out.push(" ");
            out.push(op);
            out.push(" ");
            d.flat(out);
        } else {
            out.newline(cont);
            out.push(op);
            out.push(" ");
            lines = out.lines;
            d.write(out, cont + INDENT, after);
        }
    }
}

/// The items of a list that does not fit, each followed by a comma (the last one too if
/// `trailing`): packed when they are all text, else one a line.
fn write_items(items: &[Doc], out: &mut Code, cont: usize, trailing: bool) {
    let packed = items.iter().all(|d| matches!(d, Doc::Text(_)));
    for (i, d) in items.iter().enumerate() {
        if !packed || i == 0 || out.col + 1 + d.width() + 1 > WIDTH {
            out.newline(cont);
        } else {
            out.push(" ");
        }
        let last = i + 1 == items.len();
        d.write(out, cont + INDENT, usize::from(trailing || !last));
        if trailing || !last {
            out.push(",");
        }
    }
}

/// Emitted code being written: lines, and the column and line count for layout.
#[derive(Debug, Default)]
pub struct Code {
    text: String,
    col: usize,
    lines: usize,
}

impl Code {
    /// No code yet.
    pub fn new() -> Self {
        Self::default()
    }

    /// Appends text to the current line.
    fn push(&mut self, s: &str) {
        self.text.push_str(s);
        self.col += width_of(s);
    }

    /// Ends the current line and indents the next.
    fn newline(&mut self, indent: usize) {
        self.text.push('\n');
        self.text.extend(std::iter::repeat_n(' ', indent));
        self.col = indent;
        self.lines += 1;
    }

    /// One line of text at `indent`.
    pub fn line(&mut self, indent: usize, s: &str) {
        if !s.is_empty() {
            self.text.extend(std::iter::repeat_n(' ', indent));
            self.text.push_str(s);
        }
        self.text.push('\n');
        self.col = 0;
        self.lines += 1;
    }

    /// Lines of text, each indented by `indent` (empty lines stay empty).
    pub fn block(&mut self, indent: usize, text: &str) {
        for l in text.lines() {
            self.line(indent, l);
        }
    }

    /// An empty line (between items).
    pub fn blank(&mut self) {
        self.line(0, "");
    }

    /// A `///` doc comment line.
    pub fn doc(&mut self, indent: usize, text: &str) {
        self.line(indent, &format!("/// {text}"));
    }

    /// `prefix doc suffix` at `indent`, the doc broken where it is too long, its
    /// continuation lines one level deeper: `let t0 = a + b;`, a return value.
    pub fn expr(&mut self, indent: usize, prefix: &str, doc: &Doc, suffix: &str) {
        self.text.extend(std::iter::repeat_n(' ', indent));
        self.col = indent;
        self.push(prefix);
        doc.write(self, indent + INDENT, width_of(suffix));
        self.push(suffix);
        self.text.push('\n');
        self.col = 0;
        self.lines += 1;
    }

    /// Appends code written separately.
    pub fn append(&mut self, other: Code) {
        self.text.push_str(&other.text);
        self.lines += other.lines;
    }

    /// The text written.
    pub fn finish(self) -> String {
        self.text
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn literals_print_as_f64_unsuffixed_did() {
        assert_eq!(lit(2.0), "2.0");
        assert_eq!(lit(0.0), "0.0");
        assert_eq!(lit(-0.0), "0.0");
        assert_eq!(lit(0.5), "0.5");
        assert_eq!(lit(1.0 / 3.0), "0.3333333333333333");
        assert_eq!(lit(9.81), "9.81");
        assert_eq!(lit(-2.5), "(-2.5)");
        assert_eq!(lit(1e20), "100000000000000000000.0");
        assert_eq!(lit(std::f64::consts::PI), "core::f64::consts::PI");
        assert_eq!(lit(-std::f64::consts::PI), "(-core::f64::consts::PI)");
        assert_eq!(lit(f64::NAN), "f64::NAN");
        assert_eq!(lit(f64::NEG_INFINITY), "f64::NEG_INFINITY");
        // Tiny values: every digit written, and the text reads back to the same bits.
        for x in [1e-300, -1e-300, 5e-324, 1.7976931348623157e308, 0.1 + 0.2] {
            let s = lit(x);
            let body = s.trim_start_matches("(-").trim_end_matches(')');
            assert!(body.contains('.'), "{s}");
            assert_eq!(body.parse::<f64>().unwrap(), x.abs(), "{s}");
            assert_eq!(s.starts_with("(-"), x < 0.0, "{s}");
        }
        assert!(lit(1e-300).starts_with("0.000"));
    }

    #[test]
    fn keywords_become_raw_identifiers() {
        assert_eq!(ident("type"), "r#type");
        assert_eq!(ident("gen"), "r#gen");
        assert_eq!(ident("fn"), "r#fn");
        assert_eq!(ident("m1"), "m1");
        assert_eq!(ident("types"), "types");
    }

    #[test]
    fn strings_are_escaped() {
        assert_eq!(str_lit("a \"b\"\n'c' ü"), r#""a \"b\"\n'c' ü""#);
    }

    fn sum(terms: &[&str]) -> Doc {
        let parts = terms
            .iter()
            .enumerate()
            .map(|(i, t)| (if i == 0 { "" } else { "+" }, Doc::text(*t)))
            .collect();
        Doc::chain(Kind::Sum, parts)
    }

    fn laid_out(prefix: &str, d: &Doc) -> String {
        let mut c = Code::new();
        c.expr(4, prefix, d, ";");
        c.finish()
    }

    #[test]
    fn short_expressions_stay_on_one_line() {
        let d = Doc::chain(
            Kind::Product,
            vec![("", Doc::text("a")), ("*", Doc::paren(sum(&["b", "c"])))],
        );
        assert_eq!(laid_out("let t0 = ", &d), "    let t0 = a * (b + c);\n");
        let neg = Doc::chain(
            Kind::Sum,
            vec![("-", Doc::text("x")), ("-", Doc::text("y"))],
        );
        assert_eq!(laid_out("let t1 = ", &neg), "    let t1 = -x - y;\n");
    }

    #[test]
    fn long_sums_break_before_operators_with_a_continuation_indent() {
        let terms: Vec<String> = (0..30).map(|i| format!("b.consts[{i}] * q[{i}]")).collect();
        let refs: Vec<&str> = terms.iter().map(String::as_str).collect();
        let text = laid_out("let t0 = ", &sum(&refs));
        let lines: Vec<&str> = text.lines().collect();
        assert!(lines.len() > 3, "{text}");
        assert!(
            lines[0].starts_with("    let t0 = b.consts[0] * q[0] + "),
            "{text}"
        );
        for l in &lines[1..] {
            assert!(l.starts_with("        + b.consts["), "{text}");
        }
        assert!(lines.iter().all(|l| l.len() <= WIDTH), "{text}");
        // Same text as the flat form, up to line breaks.
        let joined = lines.iter().map(|l| l.trim()).collect::<Vec<_>>().join(" ");
        assert_eq!(joined, format!("let t0 = {};", refs.join(" + ")));
    }

    #[test]
    fn a_long_operand_breaks_one_level_deeper() {
        let terms: Vec<String> = (0..20).map(|i| format!("t{i}")).collect();
        let refs: Vec<&str> = terms.iter().map(String::as_str).collect();
        let inner = Doc::paren(sum(&refs));
        let d = Doc::chain(
            Kind::Sum,
            vec![
                ("", Doc::text("u[0]")),
                (
                    "-",
                    Doc::chain(Kind::Product, vec![("", Doc::text("x")), ("*", inner)]),
                ),
                ("+", Doc::text("y")),
            ],
        );
        let text = laid_out("let t2 = ", &d);
        let expect = "    let t2 = u[0]
        - x
            * (t0 + t1 + t2 + t3 + t4 + t5 + t6 + t7 + t8 + t9 + t10 + t11 + t12 + t13 + t14 + t15
                + t16 + t17 + t18 + t19)
        + y;
";
        assert_eq!(text, expect);
    }

    #[test]
    fn long_arrays_pack_text_items_and_put_nested_arrays_on_lines_of_their_own() {
        let row = |r: usize| Doc::array((0..8).map(|i| Doc::text(format!("t{r}_{i}"))).collect());
        let m = Doc::array((0..3).map(row).collect());
        let text = laid_out("", &m);
        let expect = "    [
        [t0_0, t0_1, t0_2, t0_3, t0_4, t0_5, t0_6, t0_7],
        [t1_0, t1_1, t1_2, t1_3, t1_4, t1_5, t1_6, t1_7],
        [t2_0, t2_1, t2_2, t2_3, t2_4, t2_5, t2_6, t2_7],
    ];
";
        assert_eq!(text, expect);
        let long = Doc::array((0..40).map(|i| Doc::text(format!("t{i}"))).collect());
        let text = laid_out("c: ", &long);
        assert!(text.starts_with("    c: [\n        t0, t1, t2,"), "{text}");
        assert!(text.ends_with(",\n    ];\n"), "{text}");
        assert!(text.lines().all(|l| l.len() <= WIDTH), "{text}");
    }
}
