//! Equations that SymPy reads: `kanegen derive MODEL --format sympy` writes one JSON
//! document with the symbols and their roles, the parameters with their defaults, every
//! named constant with its definition, the mass matrix, the forcing, the kinematic
//! equations, the dependent speeds and the energies, each expression in Python/SymPy
//! syntax (`**`, `sin`, `Abs`, `Heaviside(x, 1)`, `Piecewise`, …) that
//! `sympy.parse_expr` reads with the document's symbols as its `local_dict`
//! (`docs/equations.md`, "For SymPy"; the loader `tools/sympy/kanegen_sympy.py`).
//!
//! Every name is a Python identifier that is no keyword, none of the functions the
//! expressions call and none of SymPy's one-letter objects (`I`, `E`, `S`, `N`, …): the model's own names stay as they are where they are such
//! identifiers, a rate is `NAME_d` and an acceleration `NAME_dd`, a constant's printed
//! name becomes an identifier (`I(x*B1)` → `I_x_B1`, `phi'(r)` → `phi_d_r`, `B11(l2)` →
//! `B11_l2`), and any name already taken gets `_` appended until it is free. Shared
//! subexpressions are written once as temporaries `x1, x2, …` (in order, each of the
//! symbols and the temporaries before it), so the document grows with the size of the
//! expression graph, not with the tree it unfolds to.

use std::cell::RefCell;
use std::collections::BTreeSet;
use std::fmt::Write as _;

use rustc_hash::{FxHashMap, FxHashSet};

use crate::kane::Equations;
use crate::text::{readable, shared_temporaries};
use kanegen_frontend::model::ModelSpec;
use kanegen_frontend::symbolic::{Cmp, Expr, ExprArena, Func, Node, Num, Op, Symbol, SymbolKind};

/// The value of the document's `format` key.
pub const FORMAT: &str = "kanegen-sympy";
/// The value of its `version` key.
pub const VERSION: u32 = 1;

/// Python's keywords, the names the printed expressions call, and SymPy's one-letter
/// objects (`I` the imaginary unit, `E` the number e, …, which a `sympify` without the
/// document's names would silently read as those): no symbol takes them.
#[rustfmt::skip]
const RESERVED: &[&str] = &[
    "False", "None", "True", "and", "as", "assert", "async", "await", "break", "class",
    "continue", "def", "del", "elif", "else", "except", "finally", "for", "from", "global",
    "if", "import", "in", "is", "lambda", "nonlocal", "not", "or", "pass", "raise", "return",
    "try", "while", "with", "yield", "sin", "cos", "tan", "sqrt", "exp", "log", "atan", "sinh",
    "cosh", "Abs", "sign", "Heaviside", "atan2", "Min", "Max", "Piecewise", "Eq", "Ne",
    "Rational", "Integer", "Float", "Symbol", "Lambda", "Matrix", "ramp", "I", "E", "S", "N",
    "O", "Q", "oo", "nan", "zoo",
];

/// Whether `name` is an ASCII Python identifier.
fn is_identifier(name: &str) -> bool {
    let mut chars = name.chars();
    chars
        .next()
        .is_some_and(|c| c.is_ascii_alphabetic() || c == '_')
        && chars.all(|c| c.is_ascii_alphanumeric() || c == '_')
}

/// An identifier for a printed name: kept when it is one, else `'` → `_d`, `^` → `_p`,
/// every other run of characters that an identifier cannot hold → `_` (trailing ones
/// dropped), and `c_` in front of a leading digit.
pub fn identifier(name: &str) -> String {
    if is_identifier(name) {
        return name.to_owned();
    }
    let mut out = String::new();
    for c in name.chars() {
        match c {
            'a'..='z' | 'A'..='Z' | '0'..='9' | '_' => out.push(c),
            '\'' => out.push_str("_d"),
            '^' => out.push_str("_p"),
            _ => {
                if !out.ends_with('_') {
                    out.push('_');
                }
            }
        }
    }
    while out.len() > 1 && out.ends_with('_') {
        out.pop();
    }
    if out.is_empty() || out.starts_with(|c: char| c.is_ascii_digit()) {
        out.insert_str(0, "c_");
    }
    out
}

/// The Python names of a document: distinct, no keyword, no function the expressions
/// call.
#[derive(Default)]
struct Names {
    used: FxHashSet<String>,
    of: FxHashMap<Symbol, String>,
    /// Every name with its role, in the order taken.
    roles: Vec<(String, &'static str)>,
}

impl Names {
    fn free(&self, name: &str) -> bool {
        !(RESERVED.contains(&name) || name.starts_with("ramp_d") || self.used.contains(name))
    }

    /// A name for `wanted` (made an identifier), with `_` appended until it is free.
    fn claim(&mut self, wanted: &str, role: &'static str) -> String {
        let mut name = identifier(wanted);
        while !self.free(&name) {
            name.push('_');
        }
        self.used.insert(name.clone());
        self.roles.push((name.clone(), role));
        name
    }

    /// [`Names::claim`] for symbol `s` (once: a symbol named before keeps its name).
    fn bind(&mut self, s: Symbol, wanted: &str, role: &'static str) -> String {
        if let Some(n) = self.of.get(&s) {
            return n.clone();
        }
        let n = self.claim(wanted, role);
        self.of.insert(s, n.clone());
        n
    }
}

const ADD: u8 = 1;
const MUL: u8 = 2;
const POW: u8 = 3;
const ATOM: u8 = 4;

/// Prints expressions in SymPy syntax, the symbols and temporaries by their names.
struct Printer<'a> {
    a: &'a ExprArena,
    names: &'a FxHashMap<Symbol, String>,
    temps: &'a FxHashMap<Expr, String>,
    /// The orders of `ramp` used (0 for `ramp` itself).
    ramps: RefCell<BTreeSet<u8>>,
}

/// A number in Python syntax: integers and `n/d` (which SymPy reads as exact
/// rationals), floats in the shortest form that reads back as the same `f64`.
fn number(n: Num) -> (String, u8) {
    match n {
        Num::Rat(n, 1) => (n.to_string(), if n < 0 { MUL } else { ATOM }),
        Num::Rat(n, d) => (format!("{n}/{d}"), MUL),
        Num::Float(x) => (float(x), if x < 0.0 { MUL } else { ATOM }),
    }
}

/// A float in the shortest form that reads back as the same `f64` (`1.0`, `2.5e-7`).
fn float(x: f64) -> String {
    format!("{x:?}")
}

impl Printer<'_> {
    /// The expression `e` in full (its top node even if it is a temporary).
    fn top(&self, e: Expr) -> String {
        let mut out = String::new();
        self.write(&mut out, e, 0, true);
        out
    }

    fn write(&self, out: &mut String, e: Expr, min: u8, top: bool) {
        if !top && let Some(n) = self.temps.get(&e) {
            out.push_str(n);
            return;
        }
        let a = self.a;
        let (prec, text) = match a.node(e) {
            Node::Num(n) => {
                let (s, p) = number(*n);
                (p, s)
            }
            Node::Sym(s) => (ATOM, self.name(*s).to_owned()),
            Node::Add(terms) => {
                let mut s = String::new();
                for (i, &t) in terms.iter().enumerate() {
                    let mut term = String::new();
                    self.write(&mut term, t, ADD, false);
                    if i == 0 {
                        s.push_str(&term);
                    } else if let Some(rest) = term.strip_prefix('-') {
                        s.push_str(" - ");
                        s.push_str(rest);
                    } else {
                        s.push_str(" + ");
                        s.push_str(&term);
                    }
                }
                (ADD, s)
            }
            Node::Mul(factors) => (MUL, self.product(factors)),
            Node::Pow(b, k) if *k < 0 => {
                let mut s = String::from("1/");
                self.power(&mut s, *b, -*k);
                (MUL, s)
            }
            Node::Pow(b, k) => {
                let mut s = String::new();
                self.power(&mut s, *b, *k);
                (POW, s)
            }
            Node::Fn(f, x) => {
                let arg = self.top_arg(*x);
                let s = match f {
                    Func::Ln => format!("log({arg})"),
                    Func::Abs => format!("Abs({arg})"),
                    Func::Step => format!("Heaviside({arg}, 1)"),
                    other => format!("{}({arg})", other.name()),
                };
                (ATOM, s)
            }
            Node::Op(op, args) => {
                let v: Vec<String> = args.iter().map(|&x| self.top_arg(x)).collect();
                let s = match op {
                    Op::Atan2 => format!("atan2({}, {})", v[0], v[1]),
                    Op::Min => format!("Min({}, {})", v[0], v[1]),
                    Op::Max => format!("Max({}, {})", v[0], v[1]),
                    Op::Clamp => format!("Min(Max({}, {}), {})", v[0], v[1], v[2]),
                    Op::Ramp(k) => {
                        self.ramps.borrow_mut().insert(*k);
                        format!("{}({}, {}, {})", ramp_name(*k), v[0], v[1], v[2])
                    }
                    Op::If(c) => {
                        let cond = match c {
                            Cmp::Eq => format!("Eq({}, {})", v[0], v[1]),
                            Cmp::Ne => format!("Ne({}, {})", v[0], v[1]),
                            other => format!("{} {} {}", v[0], other.symbol(), v[1]),
                        };
                        format!("Piecewise(({}, {cond}), ({}, True))", v[2], v[3])
                    }
                };
                (ATOM, s)
            }
        };
        if prec < min {
            out.push('(');
            out.push_str(&text);
            out.push(')');
        } else {
            out.push_str(&text);
        }
    }

    fn top_arg(&self, e: Expr) -> String {
        let mut s = String::new();
        self.write(&mut s, e, 0, false);
        s
    }

    fn name(&self, s: Symbol) -> &str {
        match self.names.get(&s) {
            Some(n) => n,
            None => panic!(
                "symbol `{}` ({:?}) has no name in the SymPy document",
                self.a.symbol_name(s),
                self.a.symbol_kind(s)
            ),
        }
    }

    /// `base**k` (`base` alone for `k = 1`), the base parenthesized unless it is atomic.
    fn power(&self, out: &mut String, b: Expr, k: i32) {
        self.write(out, b, ATOM, false);
        if k != 1 {
            let _ = write!(out, "**{k}");
        }
    }

    /// A product as `[-]c*a*b**2/(d*e)`.
    fn product(&self, factors: &[Expr]) -> String {
        let a = self.a;
        let mut coeff = Num::ONE;
        let (mut num, mut den) = (Vec::new(), Vec::new());
        for &x in factors {
            match a.node(x) {
                Node::Num(n) if !self.temps.contains_key(&x) => coeff = *n,
                Node::Pow(b, k) if *k < 0 && !self.temps.contains_key(&x) => den.push((*b, -*k)),
                _ => num.push(x),
            }
        }
        let mut s = String::new();
        let mut top: Vec<String> = Vec::new();
        let mut bottom: Vec<String> = Vec::new();
        match coeff {
            Num::Rat(n, d) => {
                if n < 0 {
                    s.push('-');
                }
                if n.unsigned_abs() != 1 || num.is_empty() {
                    top.push(n.unsigned_abs().to_string());
                }
                if d != 1 {
                    bottom.push(d.to_string());
                }
            }
            Num::Float(x) => {
                if x < 0.0 {
                    s.push('-');
                }
                top.push(float(x.abs()));
            }
        }
        for x in num {
            let mut f = String::new();
            self.write(&mut f, x, POW, false);
            top.push(f);
        }
        for (b, k) in den {
            let mut f = String::new();
            self.power(&mut f, b, k);
            bottom.push(f);
        }
        if top.is_empty() {
            top.push("1".into());
        }
        s.push_str(&top.join("*"));
        match bottom.len() {
            0 => {}
            1 => {
                s.push('/');
                s.push_str(&bottom[0]);
            }
            _ => {
                let _ = write!(s, "/({})", bottom.join("*"));
            }
        }
        s
    }
}

/// The name of `ramp` (order 0) or of its derivative of order `k` (`ramp_d2`).
pub fn ramp_name(k: u8) -> String {
    if k == 0 {
        "ramp".into()
    } else {
        format!("ramp_d{k}")
    }
}

/// The SymPy definition of `ramp(x, a, b)` or of its derivative of order `k` in `x`, as
/// `kanegen_runtime::formula::ramp_derivative` computes them: 0 for `x < a`; for `x ≥ b`
/// 1 (the ramp) or 0 (its derivatives); between them the quintic `10s³ − 15s⁴ + 6s⁵` of
/// `s = (x − a)/(b − a)` or its derivative (each derivative of `s` bringing `1/(b − a)`).
/// (The runtime's NaN for `a ≥ b` or a NaN argument is not represented.)
pub fn ramp_definition(k: u8) -> String {
    let s = "(x - a)/(b - a)";
    let inside = match k {
        0 => format!("10*({s})**3 - 15*({s})**4 + 6*({s})**5"),
        1 => format!("30*({s})**2*(1 - {s})**2/(b - a)"),
        2 => format!("60*({s})*(1 - {s})*(1 - 2*{s})/(b - a)**2"),
        3 => format!("60*(1 - 6*{s} + 6*({s})**2)/(b - a)**3"),
        4 => format!("360*(2*{s} - 1)/(b - a)**4"),
        5 => "720/(b - a)**5".into(),
        _ => "0".into(),
    };
    let above = if k == 0 { "1" } else { "0" };
    format!("Piecewise((0, x < a), ({above}, x >= b), ({inside}, True))")
}

/// A JSON string literal.
fn json(s: &str) -> String {
    let mut out = String::with_capacity(s.len() + 2);
    out.push('"');
    for c in s.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            '\n' => out.push_str("\\n"),
            '\r' => out.push_str("\\r"),
            '\t' => out.push_str("\\t"),
            c if (c as u32) < 0x20 => {
                let _ = write!(out, "\\u{:04x}", c as u32);
            }
            c => out.push(c),
        }
    }
    out.push('"');
    out
}

/// A JSON number (`null` for one that is not finite).
fn json_number(x: f64) -> String {
    if x.is_finite() {
        float(x)
    } else {
        "null".into()
    }
}

/// A JSON array of strings on one line.
fn json_list<S: AsRef<str>>(items: &[S]) -> String {
    let v: Vec<String> = items.iter().map(|s| json(s.as_ref())).collect();
    format!("[{}]", v.join(", "))
}

/// A JSON array with one item a line, indented.
fn json_lines(items: &[String], indent: &str) -> String {
    if items.is_empty() {
        return "[]".into();
    }
    format!(
        "[\n{indent}  {}\n{indent}]",
        items.join(&format!(",\n{indent}  "))
    )
}

/// The SymPy document of a model's equations (see the module's documentation and
/// `docs/equations.md`).
pub fn document(model: &mut ModelSpec, eq: &Equations) -> String {
    // The expressions, each expanded where that stays small (as `derive` prints them).
    let n = eq.mass_matrix.len();
    let mut roots: Vec<(Expr, bool)> = Vec::new();
    let mut push = |a: &mut ExprArena, e: Expr| {
        let r = readable(a, e);
        roots.push(r);
        roots.len() - 1
    };
    let a = &mut model.arena;
    let mass: Vec<Vec<usize>> = (0..n)
        .map(|i| {
            (0..n)
                .map(|j| push(a, eq.mass_matrix[i.min(j)][i.max(j)]))
                .collect()
        })
        .collect();
    let forcing: Vec<usize> = eq.forcing.iter().map(|&e| push(a, e)).collect();
    let kinematics: Vec<usize> = eq.kinematics.iter().map(|&e| push(a, e)).collect();
    let dependent: Vec<usize> = eq.dependent_speeds.iter().map(|&e| push(a, e)).collect();
    let loops: Vec<usize> = (eq.position_constraints.iter())
        .map(|&e| push(a, e))
        .collect();
    let kinetic = push(a, eq.kinetic_energy);
    let potential = push(a, eq.potential_energy);
    let model = &*model;
    let a = &model.arena;

    // Names: the model's own first, then the generated ones.
    let mut names = Names::default();
    names.bind(model.time, "t", "time");
    for p in &model.params {
        names.bind(p.sym, &p.name, "parameter");
    }
    for (name, s) in &model.inputs {
        names.bind(*s, name, "input");
    }
    for c in &model.coords {
        names.bind(c.q, &c.name, "coordinate");
    }
    for s in model.speeds.iter().filter(|s| s.coord.is_none()) {
        names.bind(s.u, &s.name, "speed");
    }
    for s in model.speeds.iter().filter(|s| s.coord.is_some()) {
        names.bind(s.u, &format!("{}_d", s.name), "speed");
    }
    for c in model.coords.iter().filter(|c| c.speed.is_none()) {
        names.bind(c.u, &format!("{}_d", c.name), "coordinate_rate");
    }
    for s in &model.speeds {
        let wanted = match s.coord {
            Some(_) => format!("{}_dd", s.name),
            None => format!("{}_d", s.name),
        };
        names.bind(s.a, &wanted, "speed_rate");
    }
    for d in &model.derived {
        names.bind(d.sym, &d.name, "constant");
    }
    // Any other symbol (none in a valid model's equations) under its own name.
    let mut others: Vec<Symbol> = (roots.iter().map(|r| r.0))
        .chain(model.derived.iter().map(|d| d.def))
        .flat_map(|e| a.free_symbols(e))
        .collect();
    others.sort();
    others.dedup();
    for s in others {
        let role = match a.symbol_kind(s) {
            SymbolKind::Accel(_) => "speed_rate",
            SymbolKind::Speed(_) => "speed",
            _ => "other",
        };
        names.bind(s, a.symbol_name(s), role);
    }

    // The shared subexpressions of the compact expressions.
    let compact: Vec<Expr> = roots.iter().filter(|r| !r.1).map(|r| r.0).collect();
    let shared = shared_temporaries(a, &compact);
    let mut temps: FxHashMap<Expr, String> = FxHashMap::default();
    let mut temp_names = Vec::new();
    for (k, &e) in shared.iter().enumerate() {
        let name = names.claim(&format!("x{}", k + 1), "temporary");
        temps.insert(e, name.clone());
        temp_names.push(name);
    }
    let printer = Printer {
        a,
        names: &names.of,
        temps: &temps,
        ramps: RefCell::new(BTreeSet::new()),
    };
    let no_temps = FxHashMap::default();
    let plain = Printer {
        a,
        names: &names.of,
        temps: &no_temps,
        ramps: RefCell::new(BTreeSet::new()),
    };
    let text: Vec<String> = roots.iter().map(|r| printer.top(r.0)).collect();
    let temporaries: Vec<String> = (shared.iter().zip(&temp_names))
        .map(|(&e, name)| format!("[{}, {}]", json(name), json(&printer.top(e))))
        .collect();

    // The constants, each with its definition, what it depends on and its value.
    let values = model.default_symbol_values();
    let mut depends: FxHashMap<Symbol, BTreeSet<usize>> = FxHashMap::default();
    let mut constants = Vec::new();
    for d in &model.derived {
        let mut params = BTreeSet::new();
        for s in a.free_symbols(d.def) {
            match a.symbol_kind(s) {
                SymbolKind::Param(i) => {
                    params.insert(i);
                }
                SymbolKind::Derived(_) => {
                    params.extend(depends.get(&s).into_iter().flatten().copied());
                }
                _ => {}
            }
        }
        let on: Vec<&str> = params
            .iter()
            .map(|&i| names.of[&model.params[i].sym].as_str())
            .collect();
        constants.push(format!(
            "{{\"name\": {}, \"symbol\": {}, \"definition\": {}, \"depends_on\": {}, \"value\": {}, \"meaning\": {}}}",
            json(&d.name),
            json(&names.of[&d.sym]),
            json(&plain.top(d.def)),
            json_list(&on),
            json_number(a.eval(d.def, &values)),
            json(&d.meaning),
        ));
        depends.insert(d.sym, params);
    }
    let mut ramps = printer.ramps.into_inner();
    ramps.extend(plain.ramps.into_inner());
    let functions: Vec<String> = ramps
        .iter()
        .map(|&k| {
            format!(
                "{{\"name\": {}, \"args\": [\"x\", \"a\", \"b\"], \"definition\": {}}}",
                json(&ramp_name(k)),
                json(&ramp_definition(k))
            )
        })
        .collect();

    let sym = |s: Symbol| json(&names.of[&s]);
    let coords: Vec<String> = (model.coords.iter())
        .map(|c| {
            let rate = match c.speed {
                Some(k) => model.speeds[k].u,
                None => c.u,
            };
            format!(
                "{{\"name\": {}, \"symbol\": {}, \"rate\": {}}}",
                json(&c.name),
                sym(c.q),
                sym(rate)
            )
        })
        .collect();
    let dependent_set: Vec<usize> = model.constraints.iter().map(|c| c.dependent).collect();
    let speeds: Vec<String> = (model.speeds.iter().enumerate())
        .map(|(k, s)| {
            let coord = s
                .coord
                .map_or_else(|| "null".into(), |c| sym(model.coords[c].q));
            format!(
                "{{\"name\": {}, \"symbol\": {}, \"rate\": {}, \"coordinate\": {coord}, \"dependent\": {}}}",
                json(&s.name),
                sym(s.u),
                sym(s.a),
                dependent_set.contains(&k)
            )
        })
        .collect();
    let independent: Vec<String> = (model.independent().iter())
        .map(|&k| names.of[&model.speeds[k].u].clone())
        .collect();
    let independent_rates: Vec<String> = (model.independent().iter())
        .map(|&k| names.of[&model.speeds[k].a].clone())
        .collect();
    let params: Vec<String> = (model.params.iter())
        .map(|p| {
            format!(
                "{{\"name\": {}, \"symbol\": {}, \"default\": {}}}",
                json(&p.name),
                sym(p.sym),
                json_number(p.default)
            )
        })
        .collect();
    let inputs: Vec<String> = (model.inputs.iter())
        .map(|(n, s)| format!("{{\"name\": {}, \"symbol\": {}}}", json(n), sym(*s)))
        .collect();
    let symbols: Vec<String> = (names.roles.iter())
        .filter(|(_, role)| *role != "temporary")
        .map(|(n, role)| format!("{}: {}", json(n), json(role)))
        .collect();
    let of = |i: usize| json(&text[i]);
    let mass_rows: Vec<String> = mass
        .iter()
        .map(|row| {
            let v: Vec<String> = row.iter().map(|&i| of(i)).collect();
            format!("[{}]", v.join(", "))
        })
        .collect();
    let dependent_speeds: Vec<String> = (model.constraints.iter().zip(&dependent))
        .map(|(c, &i)| {
            format!(
                "{{\"speed\": {}, \"expression\": {}}}",
                sym(model.speeds[c.dependent].u),
                of(i)
            )
        })
        .collect();

    let ind = "  ";
    let fields: Vec<(&str, String)> = vec![
        ("format", json(FORMAT)),
        ("version", VERSION.to_string()),
        ("model", json(&model.name)),
        ("origin", json(&model.origin)),
        ("description", json(model.description.trim())),
        (
            "equations",
            json("mass_matrix * Matrix(independent_speed_rates) = forcing"),
        ),
        ("time", sym(model.time)),
        ("symbols", format!("{{{}}}", symbols.join(", "))),
        ("coordinates", json_lines(&coords, ind)),
        ("speeds", json_lines(&speeds, ind)),
        ("independent_speeds", json_list(&independent)),
        ("independent_speed_rates", json_list(&independent_rates)),
        ("parameters", json_lines(&params, ind)),
        ("inputs", json_lines(&inputs, ind)),
        ("functions", json_lines(&functions, ind)),
        ("constants", json_lines(&constants, ind)),
        ("temporaries", json_lines(&temporaries, ind)),
        ("mass_matrix", json_lines(&mass_rows, ind)),
        (
            "forcing",
            json_lines(&forcing.iter().map(|&i| of(i)).collect::<Vec<_>>(), ind),
        ),
        (
            "kinematics",
            json_lines(&kinematics.iter().map(|&i| of(i)).collect::<Vec<_>>(), ind),
        ),
        ("dependent_speeds", json_lines(&dependent_speeds, ind)),
        (
            "configuration_constraints",
            json_lines(&loops.iter().map(|&i| of(i)).collect::<Vec<_>>(), ind),
        ),
        ("kinetic_energy", of(kinetic)),
        ("potential_energy", of(potential)),
    ];
    let body: Vec<String> = fields
        .iter()
        .map(|(k, v)| format!("{ind}{}: {v}", json(k)))
        .collect();
    format!("{{\n{}\n}}\n", body.join(",\n"))
}

#[cfg(test)]
mod tests {
    use std::cell::RefCell;
    use std::collections::BTreeSet;

    use rustc_hash::FxHashMap;

    use super::{Printer, identifier, ramp_definition};
    use kanegen_frontend::symbolic::ExprArena;

    /// A formula in SymPy syntax, its symbols by their names.
    fn sympy(text: &str) -> String {
        let mut a = ExprArena::default();
        let e = a.parse_free(text).unwrap();
        let names = (a.free_symbols(e).into_iter())
            .map(|s| (s, a.symbol_name(s).to_owned()))
            .collect();
        let temps = FxHashMap::default();
        let p = Printer {
            a: &a,
            names: &names,
            temps: &temps,
            ramps: RefCell::new(BTreeSet::new()),
        };
        p.top(e)
    }

    /// Python's precedence: powers as `**` binding tighter than a unary minus, products
    /// and quotients with their denominators grouped, sums with their signs; the
    /// functions under SymPy's names.
    #[test]
    fn expressions_print_in_python_syntax() {
        for (text, want) in [
            ("m1*l1^2/3", "m1*l1**2/3"),
            ("a - 2*b*c", "a - 2*b*c"),
            ("a/(b*c)", "a/(b*c)"),
            ("-(a + b)*c", "-(a + b)*c"),
            ("(a+b)^2", "(a + b)**2"),
            ("1/x^2", "1/x**2"),
            ("-x^2", "-x**2"),
            ("a/(b + c)^3", "a/(b + c)**3"),
            ("x^-1 + 2.5e-7*y", "1/x + y/4000000"),
            ("x - sqrt(2)*y", "x - 1.4142135623730951*y"),
            ("(sin(x) + 1)^2", "(1 + sin(x))**2"),
            (
                "abs(q - 1)*sign(q) + step(t)",
                "Abs(-1 + q)*sign(q) + Heaviside(t, 1)",
            ),
            ("ln(x) + atan2(y, x)", "log(x) + atan2(y, x)"),
            ("clamp(x, -1, 1)^2", "Min(Max(x, -1), 1)**2"),
            ("min(a, b) - max(a, b)", "Min(a, b) - Max(a, b)"),
            ("ramp(t, 0, 2)", "ramp(t, 0, 2)"),
            (
                "if(q >= 0, q, -q/2)",
                "Piecewise((q, q >= 0), (-q/2, True))",
            ),
            ("if(q == 1, q, 0)", "Piecewise((q, Eq(q, 1)), (0, True))"),
        ] {
            assert_eq!(sympy(text), want, "{text}");
        }
    }

    #[test]
    fn printed_names_become_identifiers() {
        for (name, want) in [
            ("q1", "q1"),
            ("m_tip", "m_tip"),
            ("I(x*B1)", "I_x_B1"),
            ("I(x*B1^2)", "I_x_B1_p2"),
            ("phi'(r)", "phi_d_r"),
            ("phi1'(l2/2)", "phi1_d_l2_2"),
            ("B11(l2)", "B11_l2"),
            ("B2_12[arm]", "B2_12_arm"),
            ("B12(0.5*l)", "B12_0_5_l"),
            ("q1'", "q1_d"),
        ] {
            assert_eq!(identifier(name), want, "{name}");
        }
    }

    #[test]
    fn ramps_are_piecewise() {
        assert!(ramp_definition(0).starts_with("Piecewise((0, x < a), (1, x >= b), "));
        assert!(ramp_definition(3).starts_with("Piecewise((0, x < a), (0, x >= b), "));
        assert_eq!(
            ramp_definition(6),
            "Piecewise((0, x < a), (0, x >= b), (0, True))"
        );
    }
}
