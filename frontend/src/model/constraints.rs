//! `constraints`: nonholonomic constraints, each a formula linear in the speeds that
//! vanishes, `Σ_j B_j(q, t) u_j + b(q, t) = 0`, and the speed it makes dependent. Kane's
//! method eliminates the dependent speeds; the remaining speeds are independent.

use super::Constraint;
use super::builder::{Builder, Scope};
use crate::diagnostics::{ModelError, list};
use crate::yaml::Yaml;
use rustc_hash::FxHashMap;

/// The fields of a constraint entry.
const FIELDS: &[&str] = &["name", "equation", "dependent"];

/// `constraints`: every entry read, each dependent speed named once.
pub(super) fn read_constraints(b: &mut Builder, y: &Yaml) -> Vec<Constraint> {
    let mut out: Vec<Constraint> = Vec::new();
    let Some(items) = b.r.list(y, "constraints") else {
        return out;
    };
    for (i, item) in items.iter().enumerate() {
        let path = format!("constraints[{i}]");
        let Some(f) = b.r.map(item, &path, FIELDS, &["equation", "dependent"]) else {
            continue;
        };
        let name = match f.get("name") {
            Some(n) => match b.r.name(n, &f.path("name")) {
                Some(n) => n.text,
                None => continue,
            },
            None => format!("constraint {}", i + 1),
        };
        let Some(dy) = f.get("dependent") else {
            continue;
        };
        let Some(dep) = b.r.name(dy, &f.path("dependent")) else {
            continue;
        };
        let names: Vec<String> = b.speeds.iter().map(|s| s.name.clone()).collect();
        let Some(dependent) = names.iter().position(|n| *n == dep.text) else {
            b.err(
                ModelError::new(
                    format!("`{}` is not a speed of the model", dep.text),
                    Some(dep.span.clone()),
                    dep.path.clone(),
                )
                .label("unknown speed")
                .help(format!(
                    "speeds (a coordinate's rate is named as its coordinate): {}",
                    list(&names)
                )),
            );
            continue;
        };
        if let Some(c) = out.iter().find(|c| c.dependent == dependent) {
            b.err(
                ModelError::new(
                    format!(
                        "speed `{}` is the dependent speed of two constraints (`{}` and `{name}`)",
                        dep.text, c.name
                    ),
                    Some(dep.span.clone()),
                    dep.path.clone(),
                )
                .label("dependent twice")
                .help("each constraint eliminates a speed of its own"),
            );
            continue;
        }
        let Some(ey) = f.get("equation") else {
            continue;
        };
        let Some(formula) = b.r.formula(ey, &f.path("equation")) else {
            continue;
        };
        let Some(e) = b.value(&formula, Scope::State) else {
            continue;
        };
        // Linear in the speeds: each coefficient ∂e/∂u_j is free of speeds.
        let speeds: Vec<_> = b.speeds.iter().map(|s| s.u).collect();
        let row: Vec<_> = speeds.iter().map(|&u| b.arena.diff(e, u)).collect();
        let nonlinear = row.iter().any(|&c| {
            let free = b.arena.free_symbols(c);
            speeds.iter().any(|u| free.contains(u))
        });
        if nonlinear {
            b.err(
                ModelError::new(
                    format!(
                        "constraint `{name}` is not linear in the speeds: `{}`",
                        formula.shown()
                    ),
                    Some(formula.span.clone()),
                    formula.path.clone(),
                )
                .label("not linear in the speeds")
                .help("a nonholonomic constraint is `sum_j B_j(q, t) * u_j + b(q, t) = 0`"),
            );
            continue;
        }
        if b.arena.is_zero(row[dependent]) {
            b.err(
                ModelError::new(
                    format!(
                        "constraint `{name}` does not contain its dependent speed `{}`",
                        dep.text
                    ),
                    Some(dep.span.clone()),
                    dep.path.clone(),
                )
                .label("not in the equation"),
            );
            continue;
        }
        let zero = b.arena.zero();
        let at_rest: FxHashMap<_, _> = speeds.iter().map(|&u| (u, zero)).collect();
        let rhs = b.arena.substitute(e, &at_rest);
        out.push(Constraint {
            name,
            row,
            rhs,
            dependent,
            rate: zero,
        });
    }
    if !out.is_empty() && out.len() == b.speeds.len() {
        b.err(ModelError::new(
            "the constraints make every speed dependent: the model has no degree of freedom",
            Some(y.span.clone()),
            "constraints",
        ));
    }
    out
}

/// `Σ_j Ḃ_j u_j + ḃ`: the time derivative of the constraint at fixed speeds, `q̇` from the
/// kinematic equations (made after them).
pub(super) fn rate(
    b: &mut Builder,
    c: &Constraint,
    time: crate::symbolic::Symbol,
) -> crate::symbolic::Expr {
    let a = &mut b.arena;
    let mut terms: Vec<_> = (b.speeds.iter().zip(&c.row))
        .map(|(s, &r)| {
            let u = a.sym(s.u);
            a.mul(r, u)
        })
        .collect();
    terms.push(c.rhs);
    let e = a.add_all(&terms);
    let mut rates: Vec<_> = (b.coords.iter().zip(&b.kinematics))
        .map(|(c, &k)| (c.q, k))
        .collect();
    rates.push((time, a.one()));
    a.time_derivative(e, &rates)
}
