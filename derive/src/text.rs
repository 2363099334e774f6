//! Readable equations, as `kanegen derive` prints them: each Kane coefficient `w_ij` of
//! `Σ_j w_ij q̈_j = f_i` and each forcing term, expanded and trig-reduced where that
//! stays small, otherwise in compact form with shared temporaries `x1, x2, …`.

use std::fmt::Write as _;

use rustc_hash::FxHashMap;

use crate::kane::Equations;
use kanegen_frontend::model::ModelSpec;
use kanegen_frontend::symbolic::expand::{Poly, Truncation};
use kanegen_frontend::symbolic::{Cmp, Expr, ExprArena, Func, Node, Num, Op};

/// Largest expansion (in terms) printed in expanded form.
pub const EXPAND_LIMIT: usize = 60;

/// One printed equation term: a label and its expression.
pub struct Line {
    /// `w11`, `f2`, …
    pub label: String,
    /// The expression as printed.
    pub expr: Expr,
    /// Whether it is in expanded form (else compact, printed with shared temporaries).
    pub expanded: bool,
}

/// The labelled coefficients of a model's equations, each in its most readable form.
pub fn coefficient_lines(model: &mut ModelSpec, eq: &Equations) -> Vec<Line> {
    let n = eq.mass_matrix.len();
    let a = &mut model.arena;
    let mut lines = Vec::new();
    // The kinematic equations of the coordinates whose rates are not speeds.
    for (c, &k) in model.coords.iter().zip(&eq.kinematics) {
        if c.speed.is_none() {
            let (expr, expanded) = readable(a, k);
            lines.push(Line {
                label: format!("{}'", c.name),
                expr,
                expanded,
            });
        }
    }
    // The dependent speeds of the nonholonomic constraints.
    for (c, &e) in model.constraints.iter().zip(&eq.dependent_speeds) {
        let s = &model.speeds[c.dependent];
        let (expr, expanded) = readable(a, e);
        lines.push(Line {
            label: match s.coord {
                Some(_) => format!("{}'", s.name),
                None => s.name.clone(),
            },
            expr,
            expanded,
        });
    }
    for i in 0..n {
        for j in i..n {
            let (expr, expanded) = readable(a, eq.mass_matrix[i][j]);
            lines.push(Line {
                label: format!("w{}", index_pair(i, j, n)),
                expr,
                expanded,
            });
        }
    }
    for i in 0..n {
        let (expr, expanded) = readable(a, eq.forcing[i]);
        lines.push(Line {
            label: format!("f{}", i + 1),
            expr,
            expanded,
        });
    }
    lines
}

/// An expression in its most readable form: expanded (and trig-reduced) when that stays
/// within [`EXPAND_LIMIT`] terms, else as it is; and whether it was expanded.
pub(crate) fn readable(a: &mut ExprArena, e: Expr) -> (Expr, bool) {
    match a.expand(e, EXPAND_LIMIT) {
        Some(p) => (a.from_poly(&p), true),
        None => (e, false),
    }
}

fn index_pair(i: usize, j: usize, n: usize) -> String {
    if n < 10 {
        format!("{}{}", i + 1, j + 1)
    } else {
        format!("{}_{}", i + 1, j + 1)
    }
}

/// Names the subexpressions used more than once among `roots` (and not trivially small).
pub fn shared_temporaries(a: &ExprArena, roots: &[Expr]) -> Vec<Expr> {
    let mut uses: FxHashMap<Expr, usize> = FxHashMap::default();
    let mut stack: Vec<Expr> = roots.to_vec();
    let mut seen: FxHashMap<Expr, ()> = FxHashMap::default();
    for &r in roots {
        *uses.entry(r).or_default() += 0;
    }
    while let Some(e) = stack.pop() {
        if seen.insert(e, ()).is_some() {
            continue;
        }
        let children: Vec<Expr> = a.node(e).children().to_vec();
        for c in children {
            *uses.entry(c).or_default() += 1;
            stack.push(c);
        }
    }
    let mut out: Vec<Expr> = uses
        .into_iter()
        .filter(|&(e, n)| n >= 2 && !roots.contains(&e) && !small(a, e))
        .map(|(e, _)| e)
        .collect();
    out.sort();
    out
}

fn small(a: &ExprArena, e: Expr) -> bool {
    match a.node(e) {
        Node::Num(_) | Node::Sym(_) => true,
        Node::Fn(_, x) | Node::Pow(x, _) => matches!(a.node(*x), Node::Sym(_)),
        Node::Mul(c) => {
            c.len() == 2
                && c.iter()
                    .all(|&x| matches!(a.node(x), Node::Num(_) | Node::Sym(_)))
        }
        Node::Add(_) | Node::Op(..) => false,
    }
}

/// The readable equations of a model.
pub fn equations_text(model: &mut ModelSpec, eq: &Equations) -> String {
    equations(model, eq, Format::Text)
}

/// The readable equations of a model in a format: a header (coordinates, parameters,
/// inputs), the constants bound with the parameters, the shared temporaries, and every
/// `w_ij` and `f_i`.
pub fn equations(model: &mut ModelSpec, eq: &Equations, format: Format) -> String {
    let lines = coefficient_lines(model, eq);
    let mut out = header(model);
    let all: Vec<Expr> = lines.iter().map(|l| l.expr).collect();
    out += &constants_section(model, &all, format);
    let a = &model.arena;
    let roots: Vec<Expr> = lines
        .iter()
        .filter(|l| !l.expanded)
        .map(|l| l.expr)
        .collect();
    let temps = shared_temporaries(a, &roots);
    let names = temporary_names(&temps, format);
    if !temps.is_empty() {
        let _ = writeln!(out, "\nwhere");
        for &t in &temps {
            let _ = writeln!(
                out,
                "  {} = {}",
                names[&t],
                render_with(a, t, &names, format)
            );
        }
    }
    let _ = writeln!(out);
    for l in &lines {
        let label = if format == Format::Latex {
            latex_label(&l.label)
        } else {
            l.label.clone()
        };
        let _ = writeln!(out, "{label} = {}", render_with(a, l.expr, &names, format));
    }
    out
}

/// The lines naming the model, its coordinates, parameters and inputs, and the form of
/// the equations.
fn header(model: &ModelSpec) -> String {
    let mut out = model_lines(model);
    if !model.rates_only() || !model.constraints.is_empty() {
        let speeds: Vec<&str> = (model.independent().into_iter())
            .map(|k| model.speeds[k].name.as_str())
            .collect();
        let _ = writeln!(
            out,
            "speeds: {} (a coordinate's rate is named as it, written q'; the others' rates written u')",
            speeds.join(", ")
        );
    }
    let _ = writeln!(out);
    let _ = writeln!(
        out,
        "equations: sum_j w_ij * qj'' = f_i (i, j = 1..{}; w_ij = w_ji)",
        model.independent().len()
    );
    if !model.constraints.is_empty() {
        let dep: Vec<&str> = (model.constraints.iter())
            .map(|c| model.speeds[c.dependent].name.as_str())
            .collect();
        let _ = writeln!(
            out,
            "  in the independent speeds: the constraints make {} dependent (given below)",
            dep.join(", ")
        );
    }
    if !model.rates_only() {
        let _ = writeln!(
            out,
            "  in the speeds: qj'' is the rate of speed j; the coordinates of rotations with body speeds follow the kinematic equations q' = ... below"
        );
    }
    out
}

/// The lines naming the model (with its description), its coordinates, parameters and
/// inputs.
pub(crate) fn model_lines(model: &ModelSpec) -> String {
    let mut out = String::new();
    let _ = writeln!(out, "model {} ({})", model.name, model.origin);
    if !model.description.trim().is_empty() {
        let _ = writeln!(out, "  {}", model.description.trim());
    }
    let coords: Vec<&str> = model.coords.iter().map(|c| c.name.as_str()).collect();
    let _ = writeln!(
        out,
        "coordinates: {} (rates written q', accelerations q'')",
        coords.join(", ")
    );
    let params: Vec<String> = model
        .params
        .iter()
        .map(|p| format!("{} = {}", p.name, p.default))
        .collect();
    let inputs: Vec<&str> = model.inputs.iter().map(|i| i.0.as_str()).collect();
    let or_none = |v: String| if v.is_empty() { "(none)".into() } else { v };
    let _ = writeln!(out, "parameters: {}", or_none(params.join(", ")));
    let _ = writeln!(out, "inputs: {}", or_none(inputs.join(", ")));
    out
}

/// The constants bound with the parameters (modal integrals, mode shapes at positions)
/// that the expressions use: definition when short, meaning, value at the defaults (the
/// name and definition in LaTeX with [`Format::Latex`]).
pub(crate) fn constants_section(model: &ModelSpec, exprs: &[Expr], format: Format) -> String {
    let a = &model.arena;
    let mut used: Vec<kanegen_frontend::symbolic::Symbol> =
        exprs.iter().flat_map(|&e| a.free_symbols(e)).collect();
    used.sort();
    used.dedup();
    let values = model.default_symbol_values();
    let derived: Vec<&kanegen_frontend::model::Derived> = model
        .derived
        .iter()
        .filter(|d| used.contains(&d.sym))
        .collect();
    let mut out = String::new();
    if derived.is_empty() {
        return out;
    }
    let _ = writeln!(
        out,
        "\nconstants (computed from the parameters when they are bound)"
    );
    for d in derived {
        let def = a.display(d.def).to_string();
        let value = short(a.eval(d.def, &values));
        let (name, shown) = match format {
            Format::Text => (d.name.clone(), def.clone()),
            Format::Latex => (latex_name(&d.name), latex(a, d.def)),
        };
        if def.len() <= 48 {
            let _ = writeln!(
                out,
                "  {name} = {shown}   ({}; {value} at the defaults)",
                d.meaning
            );
        } else {
            let _ = writeln!(out, "  {name}: {}; {value} at the defaults", d.meaning);
        }
    }
    out
}

/// Names of the shared temporaries: `x1, x2, …` (`x_{1}` in LaTeX).
pub(crate) fn temporary_names(temps: &[Expr], format: Format) -> FxHashMap<Expr, String> {
    temps
        .iter()
        .enumerate()
        .map(|(k, &t)| {
            let name = if format == Format::Latex {
                format!("x_{{{}}}", k + 1)
            } else {
                format!("x{}", k + 1)
            };
            (t, name)
        })
        .collect()
}

/// An expression in a format, with the named temporaries written by their names.
pub(crate) fn render_with(
    a: &ExprArena,
    e: Expr,
    names: &FxHashMap<Expr, String>,
    format: Format,
) -> String {
    if format == Format::Latex {
        latex_with(a, e, names)
    } else {
        a.display_with(e, names).to_string()
    }
}

/// A number with 12 significant digits, without noise.
fn short(x: f64) -> String {
    format!("{:.12e}", x)
        .parse::<f64>()
        .map_or_else(|_| x.to_string(), |v| v.to_string())
}

/// Output format of readable equations.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    /// Plain text (`m2*l1*cos(q2)`).
    Text,
    /// LaTeX (`m_{2} l_{1} \cos q_{2}`).
    Latex,
}

/// The equations truncated to `order` in the `small` coordinates and their rates (a rate
/// counts like its coordinate), each `w_ij` and `f_i` expanded, the right-hand sides grouped
/// by products of rates, as a paper prints them.
pub fn truncated_text(
    model: &mut ModelSpec,
    eq: &Equations,
    small: &[usize],
    order: u32,
    format: Format,
) -> String {
    let mut syms = Vec::new();
    for &k in small {
        syms.extend([model.coords[k].q, model.coords[k].u, model.coords[k].a]);
    }
    let speeds: Vec<kanegen_frontend::symbolic::Symbol> =
        model.coords.iter().map(|c| c.u).collect();
    let t = Truncation {
        small: &syms,
        order,
    };
    let n = model.n_q();
    let names: Vec<&str> = small
        .iter()
        .map(|&k| model.coords[k].name.as_str())
        .collect();
    let mut out = String::new();
    let _ = writeln!(
        out,
        "model {} ({}), truncated to order {order} in {} and their rates",
        model.name,
        model.origin,
        names.join(", ")
    );
    let _ = writeln!(out, "equations: sum_j w_ij * qj'' = f_i");
    let _ = writeln!(out);
    let a = &mut model.arena;
    for i in 0..n {
        for j in i..n {
            let mut label = format!("w{}", index_pair(i, j, n));
            if format == Format::Latex {
                label = latex_label(&label);
            }
            let text = match a.expand_truncated(eq.mass_matrix[i][j], &t, 4000) {
                Some(p) => {
                    let e = a.from_poly(&p);
                    render(a, e, format)
                }
                None => "(too large to expand)".into(),
            };
            let _ = writeln!(out, "{label} = {text}");
        }
    }
    for i in 0..n {
        let text = match a.expand_truncated(eq.forcing[i], &t, 4000) {
            Some(p) => grouped(a, &p, &speeds, format),
            None => "(too large to expand)".into(),
        };
        let label = format!("f{}", i + 1);
        let label = match format {
            Format::Latex => latex_label(&label),
            Format::Text => label,
        };
        let _ = writeln!(out, "{label} = {text}");
    }
    out
}

/// Terms of a polynomial by their product of rates: (speed index, power) list → the
/// polynomial of the remaining factors.
type RateGroups = std::collections::BTreeMap<Vec<(usize, i32)>, Poly>;

/// A polynomial printed with its terms grouped by products of rates, recognising
/// `(qi' + qj')^2` where the coefficients allow it.
pub fn grouped(
    a: &mut ExprArena,
    p: &Poly,
    speeds: &[kanegen_frontend::symbolic::Symbol],
    format: Format,
) -> String {
    let speed_exprs: Vec<Expr> = speeds.iter().map(|&s| a.sym(s)).collect();
    let mut groups = group_by_rates(p, &speed_exprs);
    let combined = combine_squares(&mut groups, speeds.len());
    let speed_name = |i: usize, a: &ExprArena| render(a, speed_exprs[i], format);
    let mut parts: Vec<String> = Vec::new();
    for (rates, coeff) in &groups {
        let rate: Vec<String> = rates
            .iter()
            .map(|&(i, k)| {
                let n = speed_name(i, a);
                if k == 1 {
                    n
                } else if format == Format::Text {
                    format!("{n}^{k}")
                } else {
                    format!("{n}^{{{k}}}")
                }
            })
            .collect();
        let sep = if format == Format::Text { "*" } else { "\\," };
        parts.push(rate_term(a, coeff, &rate.join(sep), format));
    }
    for ((i, j), coeff) in &combined {
        let (ni, nj) = (speed_name(*i, a), speed_name(*j, a));
        let rate = if format == Format::Text {
            format!("({ni} + {nj})^2")
        } else {
            format!("\\left({ni} + {nj}\\right)^{{2}}")
        };
        parts.push(rate_term(a, coeff, &rate, format));
    }
    join_terms(&parts)
}

/// Splits each term of `p` into its product of rates and the rest.
fn group_by_rates(p: &Poly, speed_exprs: &[Expr]) -> RateGroups {
    let mut groups = RateGroups::new();
    for (m, c) in &p.terms {
        let mut rates = Vec::new();
        let mut rest = Vec::new();
        for &(atom, k) in m {
            match speed_exprs.iter().position(|&s| s == atom) {
                Some(i) => rates.push((i, k)),
                None => rest.push((atom, k)),
            }
        }
        groups.entry(rates).or_default().terms.insert(rest, *c);
    }
    groups
}

/// Takes `B (qi' + qj')^2` out of the groups wherever the coefficient `B` of `qj'^2`
/// appears as `2B` on `qi' qj'` and the group of `qi'^2` exists (what is left of it
/// stays); returns the pairs `(i, j)` with their `B`.
fn combine_squares(groups: &mut RateGroups, n_speeds: usize) -> Vec<((usize, usize), Poly)> {
    let mut combined = Vec::new();
    for i in 0..n_speeds {
        for j in i + 1..n_speeds {
            let (Some(bjj), Some(bij)) = (
                groups.get(&vec![(j, 2)]).cloned(),
                groups.get(&vec![(i, 1), (j, 1)]).cloned(),
            ) else {
                continue;
            };
            let twice: Poly = Poly {
                terms: bjj
                    .terms
                    .iter()
                    .map(|(m, c)| (m.clone(), c.times(Num::int(2))))
                    .collect(),
            };
            if twice != bij || !groups.contains_key(&vec![(i, 2)]) {
                continue;
            }
            let bii = groups.remove(&vec![(i, 2)]).unwrap_or_default();
            let mut left = bii.clone();
            for (m, c) in &bjj.terms {
                let e = left.terms.entry(m.clone()).or_insert(Num::ZERO);
                *e = e.plus(c.negated());
            }
            left.terms.retain(|_, c| !c.is_zero());
            groups.remove(&vec![(j, 2)]);
            groups.remove(&vec![(i, 1), (j, 1)]);
            if !left.terms.is_empty() {
                groups.insert(vec![(i, 2)], left);
            }
            combined.push(((i, j), bjj));
        }
    }
    combined
}

/// One group: its coefficient times its product of rates, parenthesized when needed.
fn rate_term(a: &mut ExprArena, coeff: &Poly, rate: &str, format: Format) -> String {
    let e = a.from_poly(coeff);
    let c = render(a, e, format);
    let simple = matches!(a.node(e), Node::Sym(_) | Node::Num(_))
        || (!c.contains(" + ") && !c[1..].contains(" - "));
    match (rate.is_empty(), simple, format) {
        (true, _, _) => c,
        (false, true, Format::Text) if c == "1" => rate.to_owned(),
        (false, true, Format::Text) => format!("{c}*{rate}"),
        (false, false, Format::Text) => format!("({c})*{rate}"),
        (false, true, Format::Latex) => format!("{c}\\,{rate}"),
        (false, false, Format::Latex) => format!("\\left({c}\\right){rate}"),
    }
}

/// Terms joined with ` + `, a leading minus becoming ` - `; `0` when there are none.
fn join_terms(parts: &[String]) -> String {
    let Some(first) = parts.first() else {
        return "0".into();
    };
    let mut s = first.clone();
    for p in &parts[1..] {
        match p.strip_prefix('-') {
            Some(rest) => s += &format!(" - {rest}"),
            None => s += &format!(" + {p}"),
        }
    }
    s
}

fn render(a: &ExprArena, e: Expr, format: Format) -> String {
    match format {
        Format::Text => a.display(e).to_string(),
        Format::Latex => latex(a, e),
    }
}

/// Greek letters written by name, printed as the letter (`phi` → `\phi`).
const GREEK: &[&str] = &[
    "alpha", "beta", "gamma", "delta", "epsilon", "zeta", "eta", "theta", "iota", "kappa",
    "lambda", "mu", "nu", "xi", "pi", "rho", "sigma", "tau", "upsilon", "phi", "chi", "psi",
    "omega", "Gamma", "Delta", "Theta", "Lambda", "Xi", "Pi", "Sigma", "Upsilon", "Phi", "Psi",
    "Omega",
];

/// A word in upright type, with the characters LaTeX reserves escaped.
pub(crate) fn mathrm(word: &str) -> String {
    let mut out = String::new();
    for c in word.chars() {
        match c {
            '_' | '#' | '%' | '&' | '$' | '{' | '}' => {
                out.push('\\');
                out.push(c);
            }
            _ => out.push(c),
        }
    }
    format!("\\mathrm{{{out}}}")
}

/// A name in LaTeX. The letters before the first digit or `_` are the base (a Greek
/// letter's name gives the letter, a single letter stays italic, a longer word is upright);
/// the rest, split at its `_`, are the subscripts, separated by commas: `q1` → `q_{1}`,
/// `B2_12` → `B_{2,12}`, `k12_arm2` → `k_{12,\mathrm{arm2}}`, `m_tip` →
/// `m_{\mathrm{tip}}`, `EI2` → `\mathrm{EI}_{2}`, `phi1` → `\phi_{1}`. Rates and
/// accelerations of coordinates get accents (`q1'` → `\dot{q}_{1}`, `q1''` →
/// `\ddot{q}_{1}`); the modal constants' forms are rendered part by part: a beam's
/// suffix (`B2[arm]` → `B_{2}[\mathrm{arm}]`), a modal integral (`I(x*B1^2)` →
/// `I\left(x\,B_{1}^{2}\right)`) and a value at a position (`phi1'(r)` → `\phi_{1}'(r)`,
/// `B1(l2)` → `B_{1}(l_{2})`).
pub(crate) fn latex_name(name: &str) -> String {
    // Rates and accelerations of coordinates: the accent goes on the letter, the index
    // stays a subscript (`q1'` → `\dot{q}_{1}`).
    let accent = |base: &str, cmd: &str| {
        let plain = latex_name(base);
        match plain.split_once('_') {
            Some((letter, sub)) => format!("\\{cmd}{{{letter}}}_{sub}"),
            None => format!("\\{cmd}{{{plain}}}"),
        }
    };
    if let Some(base) = name.strip_suffix("''")
        && !base.contains(['(', '['])
    {
        return accent(base, "ddot");
    }
    if let Some(base) = name.strip_suffix('\'')
        && !base.contains(['(', '['])
    {
        return accent(base, "dot");
    }
    // A constant of a second beam: `NAME[beam]`.
    if let Some(head) = name.strip_suffix(']')
        && let Some((head, beam)) = head.rsplit_once('[')
        && !head.is_empty()
    {
        let beam = if beam.chars().all(|c| c.is_ascii_digit()) {
            beam.to_owned()
        } else {
            mathrm(beam)
        };
        return format!("{}[{beam}]", latex_name(head));
    }
    // A modal integral `I(x*phi1^2*B12)`, or a value at a position `phi1'(r)`.
    if let Some(open) = name.find('(')
        && name.ends_with(')')
        && open > 0
    {
        let (head, args) = (&name[..open], &name[open + 1..name.len() - 1]);
        if head == "I" {
            let factors: Vec<String> = args
                .split('*')
                .map(|f| match f.split_once('^') {
                    Some((b, p)) => format!("{}^{{{p}}}", latex_name(b)),
                    None => latex_name(f),
                })
                .collect();
            return format!("I\\left({}\\right)", factors.join("\\,"));
        }
        let (head, prime) = match head.strip_suffix('\'') {
            Some(h) => (h, "'"),
            None => (head, ""),
        };
        return format!("{}{prime}({})", latex_name(head), latex_text(args));
    }
    let split = name
        .find(|c: char| c.is_ascii_digit() || c == '_')
        .unwrap_or(name.len());
    let (base, rest) = name.split_at(split);
    let base = if GREEK.contains(&base) {
        format!("\\{base}")
    } else if base.chars().count() == 1 {
        base.to_owned()
    } else if base.is_empty() {
        String::new()
    } else {
        mathrm(base)
    };
    let subs: Vec<String> = rest
        .split('_')
        .filter(|p| !p.is_empty())
        .map(|p| {
            if p.chars().all(|c| c.is_ascii_digit()) || p.chars().count() == 1 {
                p.to_owned()
            } else if GREEK.contains(&p) {
                format!("\\{p}")
            } else {
                mathrm(p)
            }
        })
        .collect();
    match (base.is_empty(), subs.is_empty()) {
        (true, _) => mathrm(name),
        (false, true) => base,
        (false, false) => format!("{base}_{{{}}}", subs.join(",")),
    }
}

/// A position as written (`r`, `l2/2`, `0.5*l`) in LaTeX: each name by [`latex_name`],
/// products as thin spaces, the rest as it is.
fn latex_text(text: &str) -> String {
    let mut out = String::new();
    let mut word = String::new();
    let flush = |word: &mut String, out: &mut String| {
        if !word.is_empty() {
            if word.starts_with(|c: char| c.is_ascii_digit() || c == '.') {
                out.push_str(word);
            } else {
                out.push_str(&latex_name(word));
            }
            word.clear();
        }
    };
    for c in text.chars() {
        if c.is_alphanumeric() || c == '_' || (c == '.' && !word.is_empty()) {
            word.push(c);
        } else {
            flush(&mut word, &mut out);
            match c {
                '*' => out.push_str("\\,"),
                ' ' => {}
                _ => out.push(c),
            }
        }
    }
    flush(&mut word, &mut out);
    out
}

/// A label `w12`, `w1_10` or `f3` in LaTeX: `w_{12}`, `w_{1,10}`, `f_{3}`.
fn latex_label(label: &str) -> String {
    let (letter, index) = label.split_at(1);
    format!("{letter}_{{{}}}", index.replace('_', ","))
}

/// LaTeX of an expression.
pub fn latex(a: &ExprArena, e: Expr) -> String {
    latex_with(a, e, &FxHashMap::default())
}

/// LaTeX of an expression, printing the subexpressions in `names` by those names.
pub fn latex_with(a: &ExprArena, e: Expr, names: &FxHashMap<Expr, String>) -> String {
    match a.node(e) {
        Node::Add(terms) => {
            let mut out = String::new();
            for (i, &t) in terms.iter().enumerate() {
                let mut s = String::new();
                latex_term(a, t, &mut s, names);
                if i == 0 {
                    out.push_str(&s);
                } else if let Some(rest) = s.strip_prefix('-') {
                    out.push_str(&format!(" - {rest}"));
                } else {
                    out.push_str(&format!(" + {s}"));
                }
            }
            out
        }
        _ => {
            let mut s = String::new();
            // The top-level expression is printed in full even when it has a name.
            let none = FxHashMap::default();
            latex_term(
                a,
                e,
                &mut s,
                if names.contains_key(&e) { &none } else { names },
            );
            s
        }
    }
}

/// One term of a sum: sign, numeric coefficient, factors, `\frac` for divisors.
fn latex_term(a: &ExprArena, e: Expr, out: &mut String, nm: &FxHashMap<Expr, String>) {
    if let Some(n) = nm.get(&e) {
        out.push_str(n);
        return;
    }
    let factors: Vec<Expr> = match a.node(e) {
        Node::Mul(c) => c.to_vec(),
        _ => vec![e],
    };
    let mut coeff = Num::ONE;
    let (mut num, mut den) = (Vec::new(), Vec::new());
    for f in factors {
        match a.node(f) {
            Node::Num(n) => coeff = *n,
            Node::Pow(b, k) if *k < 0 => den.push(latex_power(a, *b, -*k, nm)),
            _ => num.push(latex_factor(a, f, nm)),
        }
    }
    let (sign, cn, cd) = match coeff {
        Num::Rat(n, d) => (if n < 0 { "-" } else { "" }, Num::int(n.abs()), d),
        Num::Float(x) => (if x < 0.0 { "-" } else { "" }, Num::float(x.abs()), 1),
    };
    out.push_str(sign);
    let mut top: Vec<String> = Vec::new();
    if !cn.is_one() || num.is_empty() {
        top.push(cn.to_string());
    }
    top.extend(num);
    let top = top.join(" ");
    if cd == 1 && den.is_empty() {
        out.push_str(&top);
    } else {
        let mut bottom: Vec<String> = Vec::new();
        if cd != 1 {
            bottom.push(cd.to_string());
        }
        bottom.extend(den);
        out.push_str(&format!("\\frac{{{top}}}{{{}}}", bottom.join(" ")));
    }
}
/// `base^{k}`.
fn latex_power(a: &ExprArena, b: Expr, k: i32, nm: &FxHashMap<Expr, String>) -> String {
    let base = latex_factor(a, b, nm);
    if k == 1 {
        base
    } else {
        format!("{base}^{{{k}}}")
    }
}
/// A factor of a product, parenthesized where needed.
fn latex_factor(a: &ExprArena, e: Expr, nm: &FxHashMap<Expr, String>) -> String {
    if let Some(n) = nm.get(&e) {
        return n.clone();
    }
    match a.node(e) {
        Node::Num(n) => n.to_string(),
        Node::Sym(s) => latex_name(a.symbol_name(*s)),
        Node::Add(_) => format!("\\left({}\\right)", latex_with(a, e, nm)),
        Node::Mul(_) => format!("\\left({}\\right)", latex_with(a, e, nm)),
        Node::Pow(b, k) => {
            let base = match a.node(*b) {
                Node::Sym(_) | Node::Num(_) => latex_factor(a, *b, nm),
                Node::Fn(..) | Node::Op(..) => {
                    format!("\\left({}\\right)", latex_factor(a, *b, nm))
                }
                _ => format!("\\left({}\\right)", latex_with(a, *b, nm)),
            };
            format!("{base}^{{{k}}}")
        }
        Node::Fn(f, x) => {
            let arg = latex_with(a, *x, nm);
            match f {
                Func::Sqrt => format!("\\sqrt{{{arg}}}"),
                Func::Abs => format!("\\left|{arg}\\right|"),
                Func::Sign | Func::Step => {
                    format!("\\operatorname{{{}}}\\left({arg}\\right)", f.name())
                }
                other => format!("\\{}\\left({arg}\\right)", other.name()),
            }
        }
        Node::Op(Op::If(c), args) => {
            let cmp = match c {
                Cmp::Lt => "<",
                Cmp::Le => "\\le",
                Cmp::Gt => ">",
                Cmp::Ge => "\\ge",
                Cmp::Eq => "=",
                Cmp::Ne => "\\ne",
            };
            let [l, r, x, y] = [0, 1, 2, 3].map(|i| latex_with(a, args[i], nm));
            format!(
                "\\begin{{cases}} {x} & \\text{{if }} {l} {cmp} {r} \\\\ {y} & \\text{{otherwise}} \\end{{cases}}"
            )
        }
        Node::Op(op, args) => {
            let name = match op {
                Op::Min => "\\min".to_owned(),
                Op::Max => "\\max".to_owned(),
                Op::Ramp(k) => format!("\\operatorname{{ramp}}{}", "'".repeat(usize::from(*k))),
                other => format!("\\operatorname{{{}}}", other.name()),
            };
            let args: Vec<String> = args.iter().map(|&x| latex_with(a, x, nm)).collect();
            format!("{name}\\left({}\\right)", args.join(", "))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::{latex_label, latex_name};

    /// Every form a name takes in the equations (docs/model-format.md, the constants'
    /// table): coordinates and their rates, parameters, the modal constants of one and of
    /// several modes and beams, modal integrals, values at a position, and the suffix of a
    /// name taken twice. Each expected string is written by hand from LaTeX's rules
    /// (subscripts in one group separated by commas, words upright).
    #[test]
    fn every_name_form_renders_as_latex() {
        for (name, want) in [
            ("q1", "q_{1}"),
            ("q1'", r"\dot{q}_{1}"),
            ("q1''", r"\ddot{q}_{1}"),
            ("theta", r"\theta"),
            ("tau2", r"\tau_{2}"),
            ("l2", "l_{2}"),
            ("EI2", r"\mathrm{EI}_{2}"),
            ("mB", r"\mathrm{mB}"),
            ("m_tip", r"m_{\mathrm{tip}}"),
            ("m_t", "m_{t}"),
            ("k2_arm", r"k_{2,\mathrm{arm}}"),
            ("B2", "B_{2}"),
            ("B2_11", "B_{2,11}"),
            ("B2_12", "B_{2,12}"),
            ("B3_1", "B_{3,1}"),
            ("B4_3", "B_{4,3}"),
            ("k11", "k_{11}"),
            ("k12_arm2", r"k_{12,\mathrm{arm2}}"),
            ("B2_12[arm]", r"B_{2,12}[\mathrm{arm}]"),
            ("B2[2]", "B_{2}[2]"),
            ("I(B1)", r"I\left(B_{1}\right)"),
            ("I(x*B1)", r"I\left(x\,B_{1}\right)"),
            ("I(phi*B1)", r"I\left(\phi\,B_{1}\right)"),
            ("I(B1^2)", r"I\left(B_{1}^{2}\right)"),
            ("I(B11*B12)", r"I\left(B_{11}\,B_{12}\right)"),
            (
                "I(x^2*phi1*phi2)",
                r"I\left(x^{2}\,\phi_{1}\,\phi_{2}\right)",
            ),
            ("I(x*B1)[arm]", r"I\left(x\,B_{1}\right)[\mathrm{arm}]"),
            ("phi(r)", r"\phi(r)"),
            ("phi'(r)", r"\phi'(r)"),
            ("phi1'(r)", r"\phi_{1}'(r)"),
            ("B1(r)", "B_{1}(r)"),
            ("B1(l2)", "B_{1}(l_{2})"),
            ("B12(0.5*l)", r"B_{12}(0.5\,l)"),
            ("phi2(l2/2)", r"\phi_{2}(l_{2}/2)"),
        ] {
            assert_eq!(latex_name(name), want, "{name}");
        }
        assert_eq!(latex_label("w12"), "w_{12}");
        assert_eq!(latex_label("w1_10"), "w_{1,10}");
        assert_eq!(latex_label("f3"), "f_{3}");
    }
}
