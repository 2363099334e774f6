//! The partial velocities and partial angular velocities of a model, as Kane & Levinson
//! tabulate them (`kanegen derive --partials`): for every body but the ground and every
//! generalized speed `u_r`, the partial angular velocity `ω_r = ∂ω/∂u_r` of the body and
//! the partial velocity `v_r = ∂v*/∂u_r` of its mass centre, and the partial velocity of
//! every named point; all in components along the ground frame `N`'s axes.
//!
//! The angular velocities and the named points' velocities are those of the derivation
//! ([`Equations::body_angular_velocities`], [`Equations::point_velocities`]). The mass
//! centres' velocities are formed here: each body's frame is placed from the ground by
//! composing the elementary frames, the mass centre is at `origin + R com` (`com` as the
//! model writes it, in the body's frame), and its velocity is the time derivative of that
//! position along the kinematic equations `q̇ = N(q) u`. A beam body has no rigid mass:
//! its row is that of the point `com` of its frame as written (the beam's root); the
//! material points of a beam are listed through the model's named points. Every velocity
//! is linear in the speeds, so each partial is its derivative with respect to one speed.

use std::fmt::Write as _;

use rustc_hash::FxHashMap;

use crate::kane::Equations;
use crate::text::{self, Format};
use kanegen_frontend::geometry::{Mat3, Vec3, ident, mat_mul, mat_vec, vec_add};
use kanegen_frontend::model::{Frame, ModelSpec};
use kanegen_frontend::symbolic::{Expr, ExprArena, Symbol};

/// The partials of one body but the ground.
pub struct BodyPartials {
    /// The body's name.
    pub name: String,
    /// Whether it is a beam (its velocities are then those of its frame's `com` as
    /// written, its material points being the named points).
    pub beam: bool,
    /// The mass centre in the body's frame, as the model writes it.
    pub com: Vec3,
    /// The partial angular velocity `∂ω/∂u_r` of each speed `r`, `N` components.
    pub angular: Vec<Vec3>,
    /// The partial velocity `∂v*/∂u_r` of the mass centre for each speed, `N` components.
    pub velocity: Vec<Vec3>,
}

/// The partial velocities of one named point.
pub struct PointPartials {
    /// The point's name.
    pub name: String,
    /// The name of the body it is on.
    pub body: String,
    /// The partial velocity `∂v/∂u_r` of each speed `r`, `N` components.
    pub velocity: Vec<Vec3>,
}

/// The partial velocities and partial angular velocities of a model.
pub struct Partials {
    /// Each speed's name as the equations write it (a coordinate's rate as `q'`).
    pub speeds: Vec<String>,
    /// Every body but the ground, in model order.
    pub bodies: Vec<BodyPartials>,
    /// Every named point, in model order.
    pub points: Vec<PointPartials>,
}

/// Forms the partial angular velocities and partial velocities of every body's mass
/// centre and of every named point of a derived model. The model's arena interns the new
/// expressions.
pub fn partials(model: &mut ModelSpec, eq: &Equations) -> Partials {
    // The independent speeds: a constrained model's partials are those of its reduced
    // equations (the dependent speeds replaced).
    let speeds: Vec<Symbol> = (model.independent().into_iter())
        .map(|k| model.speeds[k].u)
        .collect();
    let names = speeds
        .iter()
        .map(|&s| model.arena.symbol_name(s).to_owned())
        .collect();
    let mut centres = mass_centre_velocities(model);
    let dependent: rustc_hash::FxHashMap<Symbol, Expr> = (model.constraints.iter())
        .zip(&eq.dependent_speeds)
        .map(|(c, &e)| (model.speeds[c.dependent].u, e))
        .collect();
    let a = &mut model.arena;
    if !dependent.is_empty() {
        for v in &mut centres {
            *v = v.map(|e| a.substitute(e, &dependent));
        }
    }
    let mut bodies = Vec::new();
    for (k, body) in model.bodies.iter().enumerate().skip(1) {
        let omega = eq.body_angular_velocities.get(k - 1);
        let v = centres.get(k - 1);
        bodies.push(BodyPartials {
            name: body.name.clone(),
            beam: model.beams.iter().any(|b| b.body == k),
            com: body.com,
            angular: omega.map_or_else(Vec::new, |w| by_speed(a, w, &speeds)),
            velocity: v.map_or_else(Vec::new, |v| by_speed(a, v, &speeds)),
        });
    }
    let points = (model.points.iter().zip(&eq.point_velocities))
        .map(|(pt, v)| PointPartials {
            name: pt.name.clone(),
            body: (model.bodies.get(pt.body)).map_or_else(String::new, |b| b.name.clone()),
            velocity: by_speed(a, v, &speeds),
        })
        .collect();
    Partials {
        speeds: names,
        bodies,
        points,
    }
}

/// The derivative of a vector with respect to each speed's symbol.
fn by_speed(a: &mut ExprArena, v: &Vec3, speeds: &[Symbol]) -> Vec<Vec3> {
    speeds.iter().map(|&s| v.map(|e| a.diff(e, s))).collect()
}

/// `(R_N←frame, origin in N)` of every elementary frame, composed from the ground (a
/// parent precedes its children; one that does not is taken as the ground).
fn frame_placements(a: &mut ExprArena, frames: &[Frame]) -> Vec<(Mat3, Vec3)> {
    let ground = (ident(a), [a.zero(); 3]);
    let mut out: Vec<(Mat3, Vec3)> = Vec::with_capacity(frames.len());
    for (i, f) in frames.iter().enumerate() {
        if i == 0 {
            out.push(ground);
            continue;
        }
        let (rp, op) = out.get(f.parent).copied().unwrap_or(ground);
        let r = mat_mul(a, &rp, &f.rot);
        let off = mat_vec(a, &rp, &f.trans);
        out.push((r, vec_add(a, &op, &off)));
    }
    out
}

/// The position in `N` (`N` components) of every body's mass centre but the ground's:
/// its frame's origin plus `R_N←body com`.
pub fn mass_centre_positions(model: &mut ModelSpec) -> Vec<Vec3> {
    let a = &mut model.arena;
    let placements = frame_placements(a, &model.frames);
    let mut out = Vec::new();
    for body in model.bodies.iter().skip(1) {
        let (r, o) = placements
            .get(body.frame)
            .copied()
            .unwrap_or((ident(a), [a.zero(); 3]));
        let rc = mat_vec(a, &r, &body.com);
        out.push(vec_add(a, &o, &rc));
    }
    out
}

/// The velocity in `N` (`N` components) of every body's mass centre but the ground's:
/// the time derivative of [`mass_centre_positions`] along `q̇ = N(q) u`, linear in the
/// speeds.
pub fn mass_centre_velocities(model: &mut ModelSpec) -> Vec<Vec3> {
    let positions = mass_centre_positions(model);
    let rates: Vec<(Symbol, Expr)> = (model.coords.iter().zip(&model.kinematics))
        .map(|(c, &k)| (c.q, k))
        .collect();
    let a = &mut model.arena;
    positions
        .iter()
        .map(|p| p.map(|e| a.time_derivative(e, &rates)))
        .collect()
}

/// Each vector's components as text, in their most readable form (expanded where that
/// stays small), without shared temporaries: what `--json` prints.
pub fn strings(a: &mut ExprArena, vectors: &[Vec3]) -> Vec<[String; 3]> {
    vectors
        .iter()
        .map(|v| {
            v.map(|e| {
                let (r, _) = text::readable(a, e);
                a.display(r).to_string()
            })
        })
        .collect()
}

/// What one table is of.
enum Subject<'p> {
    /// A body: its angular and mass-centre columns.
    Body(&'p BodyPartials),
    /// A named point: its velocity column.
    Point(&'p PointPartials),
}

/// One table as printed: its subject and its columns (a vector per speed each), the
/// expressions in their readable forms.
struct Table<'p> {
    subject: Subject<'p>,
    columns: Vec<Vec<Vec3>>,
}

/// The tables of partial angular velocities and partial velocities of a model, as text or
/// LaTeX: a header naming the model and its speeds, the constants bound with the
/// parameters and the shared temporaries the entries use, then one table per body (the
/// speeds `u_r` as rows, `ω_r` and `v_r` of its mass centre as columns) and one per named
/// point (`v_r`). Components are along `N`'s axes, `[x, y, z]`; zero entries print as 0.
pub fn tables(model: &mut ModelSpec, p: &Partials, format: Format) -> String {
    let (tables, compact) = readable_tables(&mut model.arena, p);
    let entries: Vec<Expr> = tables
        .iter()
        .flat_map(|t| t.columns.iter().flatten().flatten().copied())
        .collect();
    let mut out = text::model_lines(model);
    out += &speeds_line(p);
    let _ = writeln!(
        out,
        "\npartial angular velocities omega_r = d omega/d u_r and partial velocities v_r = d v/d u_r, components [x, y, z] in the ground frame N"
    );
    out += &text::constants_section(model, &entries, format);
    let a = &model.arena;
    let temps = text::shared_temporaries(a, &compact);
    let names = text::temporary_names(&temps, format);
    if !temps.is_empty() {
        let _ = writeln!(out, "\nwhere");
        for &t in &temps {
            let shown = text::render_with(a, t, &names, format);
            let _ = writeln!(out, "  {} = {shown}", names[&t]);
        }
    }
    for t in &tables {
        let _ = writeln!(out);
        out += &match format {
            Format::Text => text_table(a, t, p, &names),
            Format::Latex => latex_table(a, t, p, &names),
        };
    }
    out
}

/// The tables of every body and named point, their entries in readable form, and the
/// entries that are not expanded (printed with shared temporaries).
fn readable_tables<'p>(a: &mut ExprArena, p: &'p Partials) -> (Vec<Table<'p>>, Vec<Expr>) {
    let mut compact = Vec::new();
    let mut show = |list: &[Vec3]| -> Vec<Vec3> {
        list.iter()
            .map(|v| {
                v.map(|e| {
                    let (r, expanded) = text::readable(a, e);
                    if !expanded {
                        compact.push(r);
                    }
                    r
                })
            })
            .collect()
    };
    let mut out = Vec::new();
    for b in &p.bodies {
        let columns = vec![show(&b.angular), show(&b.velocity)];
        out.push(Table {
            subject: Subject::Body(b),
            columns,
        });
    }
    for pt in &p.points {
        let columns = vec![show(&pt.velocity)];
        out.push(Table {
            subject: Subject::Point(pt),
            columns,
        });
    }
    (out, compact)
}

/// The line listing the speeds `u_r` in order.
fn speeds_line(p: &Partials) -> String {
    if p.speeds.is_empty() {
        return "speeds u_r: (none)\n".to_owned();
    }
    format!(
        "speeds u_r, r = 1..{}: {}\n",
        p.speeds.len(),
        p.speeds.join(", ")
    )
}

/// A table in text: its heading, then a row per speed with `r`, `u_r` and each column's
/// vector, the columns aligned.
fn text_table(
    a: &ExprArena,
    t: &Table<'_>,
    p: &Partials,
    names: &FxHashMap<Expr, String>,
) -> String {
    let (heading, heads) = match &t.subject {
        Subject::Body(b) => {
            let com: Vec<String> = b.com.iter().map(|&e| a.display(e).to_string()).collect();
            let com = com.join(", ");
            let heading = if b.beam {
                format!(
                    "body {0} (a beam: {0}* is the point com [{com}] of its frame; its material points are listed as named points)",
                    b.name
                )
            } else {
                format!(
                    "body {0} ({0}*: mass centre at com [{com}] of its frame)",
                    b.name
                )
            };
            (
                heading,
                vec!["omega_r".to_owned(), format!("v_r of {}*", b.name)],
            )
        }
        Subject::Point(pt) => (
            format!("point {} (on {})", pt.name, pt.body),
            vec![format!("v_r of {}", pt.name)],
        ),
    };
    let mut cells: Vec<Vec<String>> = vec![
        std::iter::once("r".to_owned())
            .chain((1..=p.speeds.len()).map(|r| r.to_string()))
            .collect(),
        std::iter::once("u_r".to_owned())
            .chain(p.speeds.iter().cloned())
            .collect(),
    ];
    for (head, column) in heads.into_iter().zip(&t.columns) {
        let rows = column.iter().map(|v| {
            let c: Vec<String> = v
                .iter()
                .map(|&e| text::render_with(a, e, names, Format::Text))
                .collect();
            format!("[{}]", c.join(", "))
        });
        cells.push(std::iter::once(head).chain(rows).collect());
    }
    let mut out = format!("{heading}\n");
    let widths: Vec<usize> = (cells.iter())
        .map(|c| c.iter().map(|s| s.chars().count()).max().unwrap_or(0))
        .collect();
    for row in 0..=p.speeds.len() {
        let line: Vec<String> = (cells.iter().zip(&widths))
            .map(|(c, &w)| format!("{:<w$}", c.get(row).map_or("", String::as_str)))
            .collect();
        let _ = writeln!(out, "  {}", line.join("  ").trim_end());
    }
    out
}

/// A table in LaTeX: a comment naming it, then an `array` in display math with a row
/// per speed, `r`, `u_r` and each column's vector as a column vector.
fn latex_table(
    a: &ExprArena,
    t: &Table<'_>,
    p: &Partials,
    names: &FxHashMap<Expr, String>,
) -> String {
    let (comment, heads) = match &t.subject {
        Subject::Body(b) => {
            let name = text::mathrm(&b.name);
            let what = if b.beam {
                "of the point com of its frame (a beam: its material points are the named points)"
            } else {
                "of its mass centre"
            };
            (
                format!(
                    "body {}: partial angular velocities and partial velocities {what}, components in N",
                    b.name
                ),
                vec![
                    format!("\\omega^{{{name}}}_{{r}}"),
                    format!("v^{{{name}*}}_{{r}}"),
                ],
            )
        }
        Subject::Point(pt) => (
            format!(
                "point {} (on {}): partial velocities, components in N",
                pt.name, pt.body
            ),
            vec![format!("v^{{{}}}_{{r}}", text::mathrm(&pt.name))],
        ),
    };
    let mut out = format!("% {comment}\n\\[\n");
    let _ = writeln!(out, "\\begin{{array}}{{{}}}", "c".repeat(2 + heads.len()));
    let _ = writeln!(out, "r & u_{{r}} & {} \\\\", heads.join(" & "));
    let _ = writeln!(out, "\\hline");
    for (r, speed) in p.speeds.iter().enumerate() {
        let mut row = vec![(r + 1).to_string(), text::latex_name(speed)];
        for column in &t.columns {
            let c: Vec<String> = (column.get(r).into_iter().flatten())
                .map(|&e| text::render_with(a, e, names, Format::Latex))
                .collect();
            row.push(format!(
                "\\left[\\begin{{array}}{{c}} {} \\end{{array}}\\right]",
                c.join(" \\\\ ")
            ));
        }
        let _ = writeln!(out, "{} \\\\", row.join(" & "));
    }
    out += "\\end{array}\n\\]\n";
    out
}
