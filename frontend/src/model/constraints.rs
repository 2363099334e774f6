//! `constraints`: nonholonomic constraints, each a formula linear in the speeds that
//! vanishes, `Σ_j B_j(q, t) u_j + b(q, t) = 0`, and the speed it makes dependent. Kane's
//! method eliminates the dependent speeds; the remaining speeds are independent.

use super::builder::{Builder, Scope};
use super::{Body, Constraint, DofKind, Frame};
use crate::diagnostics::{ModelError, list};
use crate::geometry::{Mat3, Vec3, cross, dot, ident, mat_mul, mat_vec, scale, sub, vec_add};
use crate::schema::Name;
use crate::symbolic::{Expr, Func, Symbol};
use crate::yaml::Yaml;
use rustc_hash::FxHashMap;

/// The fields of a constraint entry.
const FIELDS: &[&str] = &["name", "equation", "dependent", "rolling", "position"];
/// The fields of a `rolling` constraint.
const ROLLING_FIELDS: &[&str] = &["body", "radius", "axis", "center", "touch", "shape"];

/// A wheel rolling without slipping on the ground plane `z = 0`, as read: made into its
/// two constraints once the kinematic equations exist ([`rolling_constraints`]).
pub(super) struct Rolling {
    name: String,
    body: usize,
    radius: Expr,
    axis: [f64; 3],
    center: Vec3,
    dependent: [usize; 2],
    /// The coordinate a configuration constraint holding the wheel's lowest point on the
    /// plane determines, if one is asked for (`touch`).
    touch: Option<usize>,
    /// A sphere of the radius about the centre (its lowest point straight below it).
    sphere: bool,
}

/// The speed named `n` (a coordinate's name for its rate), or an error listing them.
fn speed_named(b: &mut Builder, n: &Name) -> Option<usize> {
    let names: Vec<String> = b.speeds.iter().map(|s| s.name.clone()).collect();
    let k = names.iter().position(|x| *x == n.text);
    if k.is_none() {
        b.err(
            ModelError::new(
                format!("`{}` is not a speed of the model", n.text),
                Some(n.span.clone()),
                n.path.clone(),
            )
            .label("unknown speed")
            .help(format!(
                "speeds (a coordinate's rate is named as its coordinate): {}",
                list(&names)
            )),
        );
    }
    k
}

/// A `rolling` entry: `{body, radius, axis, center}` and two dependent speeds.
fn read_rolling(
    b: &mut Builder,
    f: &crate::schema::Fields<'_>,
    name: String,
    bodies: &[Body],
) -> Option<Rolling> {
    let ry = f.get("rolling")?;
    let path = f.path("rolling");
    let rf = b.r.map(ry, &path, ROLLING_FIELDS, &["body", "radius"])?;
    let body_name = b.r.name(rf.get("body")?, &rf.path("body"))?;
    let body = b.body_ref(&body_name, bodies);
    let radius = rf
        .get("radius")
        .and_then(|y| b.r.formula(y, &rf.path("radius")))
        .and_then(|fm| b.value(&fm, Scope::Params));
    // A wheel (a circle about `axis`) or a sphere (`shape: sphere`, no axis).
    let sphere = match rf.get("shape") {
        None => false,
        Some(y) => match b.r.text(y, &rf.path("shape"))?.as_str() {
            "wheel" => false,
            "sphere" => true,
            t => {
                b.err(ModelError::new(
                    format!("`shape` is `wheel` or `sphere`, found `{t}`"),
                    Some(y.span.clone()),
                    rf.path("shape"),
                ));
                return None;
            }
        },
    };
    let axis = match (rf.get("axis"), sphere) {
        (Some(y), false) => b.axis(y, &rf.path("axis")),
        (None, true) => Some([0.0, 0.0, 1.0]),
        (Some(y), true) => {
            b.err(ModelError::new(
                "a rolling sphere has no `axis`",
                Some(y.span.clone()),
                rf.path("axis"),
            ));
            None
        }
        (None, false) => {
            b.err(ModelError::new(
                "a rolling wheel needs its `axis` (or `shape: sphere`)",
                Some(ry.span.clone()),
                rf.path("axis"),
            ));
            None
        }
    };
    let center = match rf.get("center") {
        Some(y) => b.vec3(y, &rf.path("center"), Scope::Params),
        None => Some([b.arena.zero(); 3]),
    };
    let dy = f.get("dependent")?;
    let items = b.r.list(dy, &f.path("dependent"))?;
    if items.len() != 2 {
        b.err(ModelError::new(
            format!(
                "a rolling constraint makes two speeds dependent (the contact point's two velocity components in the ground plane), found {}",
                items.len()
            ),
            Some(dy.span.clone()),
            f.path("dependent"),
        ));
        return None;
    }
    let mut dependent = [0; 2];
    for (k, it) in items.iter().enumerate() {
        let n = b.r.name(it, &format!("{}[{k}]", f.path("dependent")))?;
        dependent[k] = speed_named(b, &n)?;
    }
    let touch = match rf.get("touch") {
        None => None,
        Some(ty) => {
            let n = b.r.name(ty, &rf.path("touch"))?;
            let k = speed_named(b, &n)?;
            if b.speeds[k].coord.is_none() {
                b.err(ModelError::new(
                    format!(
                        "`touch` names a coordinate, and `{}` is a body speed",
                        n.text
                    ),
                    Some(n.span.clone()),
                    n.path.clone(),
                ));
                return None;
            }
            Some(k)
        }
    };
    Some(Rolling {
        touch,
        name,
        body: body?,
        radius: radius?,
        axis: axis?,
        sphere,
        center: center?,
        dependent,
    })
}

/// `constraints`: every entry read, each dependent speed named once; the rolling ones
/// as read (they are formed after the kinematic equations).
pub(super) fn read_constraints(
    b: &mut Builder,
    y: &Yaml,
    bodies: &[Body],
) -> (Vec<Constraint>, Vec<Rolling>) {
    let mut out: Vec<Constraint> = Vec::new();
    let mut rolling: Vec<Rolling> = Vec::new();
    let Some(items) = b.r.list(y, "constraints") else {
        return (out, rolling);
    };
    for (i, item) in items.iter().enumerate() {
        let path = format!("constraints[{i}]");
        let Some(f) = b.r.map(item, &path, FIELDS, &["dependent"]) else {
            continue;
        };
        if f.get("rolling").is_some() {
            if let Some(e) = f.get("equation") {
                b.err(ModelError::new(
                    "a constraint is either an `equation` or `rolling`, not both",
                    Some(e.span.clone()),
                    f.path("equation"),
                ));
                continue;
            }
            let name = match f.get("name").and_then(|n| b.r.name(n, &f.path("name"))) {
                Some(n) => n.text,
                None => format!("constraint {}", i + 1),
            };
            rolling.extend(read_rolling(b, &f, name, bodies));
            continue;
        }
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
        if let Some(py) = f.get("position") {
            if f.get("equation").is_some() {
                b.err(ModelError::new(
                    "a constraint is either an `equation` of the speeds or a `position` of the coordinates, not both",
                    Some(py.span.clone()),
                    f.path("position"),
                ));
                continue;
            }
            if let Some(c) = read_position(b, &f, py, name, dependent, &dep) {
                out.push(c);
            }
            continue;
        }
        let Some(ey) = f.get("equation") else {
            b.err(ModelError::new(
                "a constraint needs an `equation` (linear in the speeds), a `position` or `rolling`",
                Some(item.span.clone()),
                f.path("equation"),
            ));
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
            position: None,
        });
    }
    let n_dep = out.len() + 2 * rolling.len();
    if n_dep > 0 && n_dep >= b.speeds.len() {
        b.err(ModelError::new(
            "the constraints make every speed dependent: the model has no degree of freedom",
            Some(y.span.clone()),
            "constraints",
        ));
    }
    (out, rolling)
}

/// The two constraints of a wheel rolling on the ground plane `z = 0`: the velocity of
/// the wheel's material point at the contact, `v_c + ω × ρ`, has no x and no y
/// component, where `ρ = −r (e_z − (e_z·a) a) / |e_z − (e_z·a) a|` points from the centre
/// `c` to the lowest point of the wheel's circle (axis `a` in the ground frame). That
/// the contact stays on the plane is the coordinates' to keep (the wheel's height is a
/// function of them, as for a disk whose contact point is a coordinate).
pub(super) fn rolling_constraints(
    b: &mut Builder,
    frames: &[Frame],
    bodies: &[Body],
    rolling: &[Rolling],
) -> Vec<Constraint> {
    let mut out = Vec::new();
    for r in rolling {
        let (rot, origin, omega) = absolute(b, frames, bodies[r.body].frame);
        let a = &mut b.arena;
        let cb = mat_vec(a, &rot, &r.center);
        let c = vec_add(a, &origin, &cb);
        let rates: Vec<(Symbol, Expr)> = (b.coords.iter().zip(&b.kinematics))
            .map(|(c, &k)| (c.q, k))
            .collect();
        let v = c.map(|e| a.time_derivative(e, &rates));
        let rho = if r.sphere {
            let z = a.zero();
            [z, z, a.neg(r.radius)]
        } else {
            wheel_offset(a, &rot, r)
        };
        let wr = cross(a, &omega, &rho);
        let vp = vec_add(a, &v, &wr);
        // The lowest point on the plane: a configuration constraint, its height.
        if let Some(k) = r.touch {
            let low = vec_add(&mut b.arena, &c, &rho);
            let zero = b.arena.zero();
            out.push(Constraint {
                name: format!("{} (on the ground)", r.name),
                row: vec![zero; b.speeds.len()],
                rhs: zero,
                dependent: k,
                rate: zero,
                position: Some(low[2]),
            });
        }
        for (j, comp) in vp.iter().take(2).enumerate() {
            let speeds: Vec<Symbol> = b.speeds.iter().map(|s| s.u).collect();
            let row: Vec<Expr> = speeds.iter().map(|&u| b.arena.diff(*comp, u)).collect();
            let zero = b.arena.zero();
            out.push(Constraint {
                name: format!("{} ({})", r.name, ["x", "y"][j]),
                row,
                rhs: zero,
                dependent: r.dependent[j],
                rate: zero,
                position: None,
            });
        }
    }
    out
}

/// A configuration constraint `position: φ(q)` (`φ = 0`) whose `dependent` is a
/// coordinate (its rate the dependent speed): φ of the coordinates and parameters only.
fn read_position(
    b: &mut Builder,
    f: &crate::schema::Fields<'_>,
    py: &Yaml,
    name: String,
    dependent: usize,
    dep: &Name,
) -> Option<Constraint> {
    let formula = b.r.formula(py, &f.path("position"))?;
    let e = b.value(&formula, Scope::State)?;
    let free = b.arena.free_symbols(e);
    let state: Vec<Symbol> = (b.speeds.iter().map(|s| s.u))
        .chain(b.inputs.iter().map(|i| i.1))
        .collect();
    let time = b.arena.symbol_named("t");
    if free.iter().any(|s| state.contains(s) || Some(*s) == time) {
        b.err(
            ModelError::new(
                format!(
                    "configuration constraint `{name}` depends on speeds, inputs or time: `{}`",
                    formula.shown()
                ),
                Some(formula.span.clone()),
                formula.path.clone(),
            )
            .label("a function of the coordinates and parameters only"),
        );
        return None;
    }
    let Some(coord) = b.speeds[dependent].coord else {
        b.err(
            ModelError::new(
                format!(
                    "the dependent of configuration constraint `{name}` is `{}`, which is not a coordinate's rate",
                    dep.text
                ),
                Some(dep.span.clone()),
                dep.path.clone(),
            )
            .label("not a coordinate"),
        );
        return None;
    };
    let d = b.arena.diff(e, b.coords[coord].q);
    if b.arena.is_zero(d) {
        b.err(
            ModelError::new(
                format!(
                    "configuration constraint `{name}` does not depend on its dependent coordinate `{}`",
                    dep.text
                ),
                Some(dep.span.clone()),
                dep.path.clone(),
            )
            .label("not in the constraint"),
        );
        return None;
    }
    let zero = b.arena.zero();
    Some(Constraint {
        name,
        row: vec![zero; b.speeds.len()],
        rhs: zero,
        dependent,
        rate: zero,
        position: Some(e),
    })
}

/// The velocity form of a configuration constraint: `φ̇ = Σ_k ∂φ/∂q_k q̇_k` with the
/// kinematic equations, linear in the speeds (its rows; `b = 0`).
pub(super) fn velocity_form(b: &mut Builder, c: &mut Constraint, phi: Expr) {
    let rates: Vec<(Symbol, Expr)> = (b.coords.iter().zip(&b.kinematics))
        .map(|(c, &k)| (c.q, k))
        .collect();
    let a = &mut b.arena;
    let e = a.time_derivative(phi, &rates);
    c.row = b.speeds.iter().map(|s| a.diff(e, s.u)).collect();
    c.rhs = a.zero();
}

/// From a wheel's centre to its lowest point: `−r (e_z − (e_z·a) a) / |e_z − (e_z·a) a|`
/// with `a` its axis in the ground frame.
fn wheel_offset(a: &mut crate::symbolic::ExprArena, rot: &Mat3, r: &Rolling) -> Vec3 {
    let axis = r.axis.map(|x| a.float(x));
    let ax = mat_vec(a, rot, &axis);
    let z = a.zero();
    let up = [z, z, a.one()];
    let na = dot(a, &up, &ax);
    let nna = scale(a, na, &ax);
    let w = sub(a, &up, &nna);
    let ww = dot(a, &w, &w);
    let len = a.func(Func::Sqrt, ww);
    let inv = a.pow(len, -1);
    let k = a.mul(r.radius, inv);
    let nk = a.neg(k);
    scale(a, nk, &w)
}

/// `(R_N←f, origin, ω)` of frame `f` in the ground frame: the frames composed from the
/// ground, and the angular velocity summed from each frame's relative one (a rotation
/// DOF's axis times its speed, a rotation with body speeds, a mount's turn).
fn absolute(b: &mut Builder, frames: &[Frame], f: usize) -> (Mat3, Vec3, Vec3) {
    let mut chain = vec![f];
    while *chain.last().unwrap_or(&0) != 0 {
        let last = *chain.last().unwrap_or(&0);
        chain.push(frames[last].parent);
    }
    let a = &mut b.arena;
    let mut rot = ident(a);
    let z = a.zero();
    let (mut origin, mut omega) = ([z; 3], [z; 3]);
    let rates: Vec<(Symbol, Expr)> = (b.coords.iter().zip(&b.kinematics))
        .map(|(c, &k)| (c.q, k))
        .collect();
    for &k in chain.iter().rev().skip(1) {
        let fr = &frames[k];
        let d = mat_vec(a, &rot, &fr.trans);
        origin = vec_add(a, &origin, &d);
        rot = mat_mul(a, &rot, &fr.rot);
        let mut rel = [z; 3];
        if let Some(dof) = &fr.dof
            && dof.kind == DofKind::Rotation
        {
            let u = a.sym(b.speeds[dof.speed].u);
            let ax = dof.axis.map(|x| a.float(x));
            rel = scale(a, u, &ax);
        }
        if let Some(sp) = &fr.spin {
            rel = sp.speeds.map(|s| a.sym(b.speeds[s].u));
        }
        if let Some(m) = &fr.mount {
            rel[m.normal] = a.time_derivative(m.angle, &rates);
        }
        let wn = mat_vec(a, &rot, &rel);
        omega = vec_add(a, &omega, &wn);
    }
    (rot, origin, omega)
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
