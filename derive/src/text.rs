//! Readable equations, as `kanegen derive` prints them: each Kane coefficient `w_ij` of
//! `Σ_j w_ij q̈_j = f_i` and each forcing term, expanded and trig-reduced where that
//! stays small, otherwise in compact form with shared temporaries `x1, x2, …`.

use std::fmt::Write as _;

use rustc_hash::FxHashMap;

use crate::kane::Equations;
use crate::model::Model;
use crate::symbolic::{Expr, ExprArena, Node};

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
pub fn coefficient_lines(model: &mut Model, eq: &Equations) -> Vec<Line> {
    let n = model.n_q();
    let a = &mut model.arena;
    let mut lines = Vec::new();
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

fn readable(a: &mut ExprArena, e: Expr) -> (Expr, bool) {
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
        let children: Vec<Expr> = match a.node(e) {
            Node::Add(c) | Node::Mul(c) => c.to_vec(),
            Node::Pow(b, _) | Node::Fn(_, b) => vec![*b],
            _ => vec![],
        };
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
        Node::Add(_) => false,
    }
}

/// The readable equations of a model.
pub fn equations_text(model: &mut Model, eq: &Equations) -> String {
    let lines = coefficient_lines(model, eq);
    let a = &model.arena;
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
    let _ = writeln!(
        out,
        "parameters: {}",
        if params.is_empty() {
            "(none)".into()
        } else {
            params.join(", ")
        }
    );
    let inputs: Vec<&str> = model.inputs.iter().map(|i| i.0.as_str()).collect();
    let _ = writeln!(
        out,
        "inputs: {}",
        if inputs.is_empty() {
            "(none)".into()
        } else {
            inputs.join(", ")
        }
    );
    let _ = writeln!(out);
    let _ = writeln!(
        out,
        "equations: sum_j w_ij * qj'' = f_i (i, j = 1..{}; w_ij = w_ji)",
        model.n_q()
    );
    let roots: Vec<Expr> = lines
        .iter()
        .filter(|l| !l.expanded)
        .map(|l| l.expr)
        .collect();
    let temps = shared_temporaries(a, &roots);
    let mut names: FxHashMap<Expr, String> = FxHashMap::default();
    for (k, &t) in temps.iter().enumerate() {
        names.insert(t, format!("x{}", k + 1));
    }
    if !temps.is_empty() {
        let _ = writeln!(out, "\nwhere");
        for &t in &temps {
            let _ = writeln!(out, "  {} = {}", names[&t], a.display_with(t, &names));
        }
    }
    let _ = writeln!(out);
    for l in &lines {
        let _ = writeln!(out, "{} = {}", l.label, a.display_with(l.expr, &names));
    }
    out
}
