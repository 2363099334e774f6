//! `bodies`: names first (joints and forces refer to them), then each body's mass, centre
//! of mass and inertia (checked to be physical at the default parameters), its beam and
//! its point masses (kept as specs until the coordinates exist).

use super::beams::read_beam;
use super::builder::{Builder, Scope};
use super::{Body, BodyId};
use crate::diagnostics::{ModelError, Span};
use crate::geometry::Mat3;
use crate::schema::{Fields, Formula};
use crate::yaml::{self, Yaml};

const BODY_FIELDS: &[&str] = &[
    "name",
    "mass",
    "com",
    "inertia",
    "beam",
    "point_masses",
    "visual",
];

/// A point mass as read.
pub(super) struct MassSpec {
    pub(super) body: BodyId,
    pub(super) at: Yaml,
    pub(super) mass: Formula,
    pub(super) path: String,
}

/// The bodies of a model with where their names are written.
pub(super) struct Bodies {
    /// The bodies; 0 is the ground.
    pub(super) list: Vec<Body>,
    /// The span of each body's name (empty for the ground).
    pub(super) spans: Vec<Span>,
}

/// `bodies`: the ground, then every body in file order.
pub(super) fn read_bodies(b: &mut Builder, top: &Fields<'_>) -> Bodies {
    let ground = Body {
        name: "ground".into(),
        mass: b.arena.zero(),
        com: [b.arena.zero(); 3],
        inertia: [[b.arena.zero(); 3]; 3],
        frame: 0,
        visual: None,
    };
    let mut bodies = Bodies {
        list: vec![ground],
        spans: vec![Span { start: 0, end: 0 }],
    };
    let items: Vec<Yaml> = top
        .get("bodies")
        .and_then(|y| b.r.list(y, "bodies"))
        .map(<[Yaml]>::to_vec)
        .unwrap_or_default();
    let mut fields = Vec::new();
    for (i, item) in items.iter().enumerate() {
        if let Some(f) = declare_body(b, item, i, &mut bodies) {
            fields.push((bodies.list.len() - 1, f));
        }
    }
    if items.is_empty() && top.get("bodies").is_some() {
        b.err(ModelError::new(
            "the model has no bodies",
            top.get("bodies").map(|y| y.span.clone()),
            "bodies",
        ));
    }
    for (id, f) in &fields {
        read_body(b, f, *id, &mut bodies.list[*id]);
    }
    bodies
}

/// Adds the body of entry `i` under its name (its values read later); its fields.
fn declare_body<'y>(
    b: &mut Builder,
    item: &'y Yaml,
    i: usize,
    bodies: &mut Bodies,
) -> Option<Fields<'y>> {
    let path = format!("bodies[{i}]");
    let f = b.r.map(item, &path, BODY_FIELDS, &["name"])?;
    let n = f.get("name").and_then(|y| b.r.name(y, &f.path("name")))?;
    if n.text == "ground" {
        b.err(ModelError::new(
            "`ground` is the inertial frame and cannot be defined as a body",
            Some(n.span.clone()),
            n.path.clone(),
        ));
        return None;
    }
    if let Some(j) = bodies.list.iter().position(|x| x.name == n.text) {
        b.err(
            ModelError::new(
                format!("body `{}` is defined twice", n.text),
                Some(n.span.clone()),
                n.path.clone(),
            )
            .label("second definition")
            .also(bodies.spans[j].clone(), "first definition"),
        );
        return None;
    }
    let zero = b.arena.zero();
    bodies.list.push(Body {
        name: n.text.clone(),
        mass: zero,
        com: [zero; 3],
        inertia: [[zero; 3]; 3],
        frame: 0,
        visual: None,
    });
    bodies.spans.push(n.span.clone());
    Some(f)
}

/// A body's values: its beam (or mass), point masses, mass, centre of mass, inertia.
fn read_body(b: &mut Builder, f: &Fields<'_>, id: BodyId, body: &mut Body) {
    if let Some(y) = f.get("beam") {
        for k in ["mass", "com", "inertia"] {
            if f.get(k).is_some() {
                b.err(ModelError::new(
                    format!("a beam body takes its mass from `beam`; remove `{k}`"),
                    f.get(k).map(|v| v.span.clone()),
                    f.path(k),
                ));
            }
        }
        if let Some(spec) = read_beam(b, y, &f.path("beam"), id, &body.name.clone()) {
            b.beam_specs.push(spec);
        }
    } else if f.get("mass").is_none() {
        b.err(
            ModelError::new(
                format!("body `{}` needs a `mass` (or a `beam`)", body.name),
                Some(f.node.span.start..f.node.span.start + 1),
                f.path("mass"),
            )
            .label("no mass"),
        );
    }
    if let Some(y) = f.get("point_masses") {
        read_point_masses(b, y, &f.path("point_masses"), id);
    }
    if let Some(y) = f.get("visual") {
        let beam = f.get("beam").is_some();
        body.visual = super::visuals::read_visual(b, y, &f.path("visual"), &body.name, beam);
    }
    if let Some(y) = f.get("mass")
        && let Some(fm) = b.r.formula(y, &f.path("mass"))
        && let Some(m) = b.value(&fm, Scope::Params)
    {
        check_mass(b, &fm, m, &body.name);
        body.mass = m;
    }
    if let Some(y) = f.get("com")
        && let Some(c) = b.vec3(y, &f.path("com"), Scope::Params)
    {
        body.com = c;
    }
    if let Some(y) = f.get("inertia")
        && let Some(m) = read_inertia(b, y, &f.path("inertia"), &body.name)
    {
        body.inertia = m;
    }
}

/// `point_masses`: `{at, mass}` entries, kept as specs (a position on a beam needs the
/// beam's coordinates).
fn read_point_masses(b: &mut Builder, y: &Yaml, path: &str, body: BodyId) {
    let Some(items) = b.r.list(y, path) else {
        return;
    };
    for (i, it) in items.iter().enumerate() {
        let p = format!("{path}[{i}]");
        let Some(pf) = b.r.map(it, &p, &["at", "mass"], &["at", "mass"]) else {
            continue;
        };
        if let (Some(at), Some(m)) = (
            pf.get("at"),
            pf.get("mass")
                .and_then(|v| b.r.formula(v, &pf.path("mass"))),
        ) {
            b.mass_specs.push(MassSpec {
                body,
                at: at.clone(),
                mass: m,
                path: p,
            });
        }
    }
}

/// Reports a mass `m` (written `fm`) that is not positive at the default parameters.
fn check_mass(b: &mut Builder, fm: &Formula, m: crate::symbolic::Expr, body: &str) {
    let v = b.default_of(m);
    if v <= 0.0 {
        b.err(
            ModelError::new(
                format!(
                    "mass of body `{body}` is {v} at the default parameters; it must be positive"
                ),
                Some(fm.span.clone()),
                fm.path.clone(),
            )
            .label("not positive"),
        );
    }
}

/// `inertia`: the tensor, refused when it is not physical at the default parameters (the
/// error is reported, the tensor still returned).
fn read_inertia(b: &mut Builder, y: &Yaml, path: &str, body: &str) -> Option<Mat3> {
    let m = inertia_matrix(b, y, path, body)?;
    let vals: Vec<[f64; 3]> = (0..3)
        .map(|i| [0, 1, 2].map(|j| b.default_of(m[i][j])))
        .collect();
    if let Err(why) = check_inertia(&[vals[0], vals[1], vals[2]]) {
        b.err(
            ModelError::new(
                format!("inertia of `{body}` is not physical: {why}"),
                Some(y.span.clone()),
                path,
            )
            .label("not a physical inertia"),
        );
    }
    Some(m)
}

/// The inertia tensor as written: three diagonal entries or a symmetric 3×3 matrix.
#[allow(
    clippy::needless_range_loop,
    reason = "index loops mirror the matrix formulas"
)]
fn inertia_matrix(b: &mut Builder, y: &Yaml, path: &str, body: &str) -> Option<Mat3> {
    let n = match &y.value {
        yaml::Value::Seq(v) => v.len(),
        _ => 0,
    };
    let rows_are_lists = matches!(&y.value, yaml::Value::Seq(v) if v.iter().all(|r| matches!(r.value, yaml::Value::Seq(_))));
    let zero = b.arena.zero();
    let mut m = [[zero; 3]; 3];
    if n == 3 && rows_are_lists {
        let yaml::Value::Seq(rows) = &y.value else {
            return None;
        };
        for (i, row) in rows.iter().enumerate() {
            m[i] = b.vec3(row, &format!("{path}[{i}]"), Scope::Params)?;
        }
        for i in 0..3 {
            for j in 0..i {
                let (a, c) = (b.default_of(m[i][j]), b.default_of(m[j][i]));
                if (a - c).abs() > 1e-12 * (a.abs() + c.abs()).max(1e-300) {
                    b.err(ModelError::new(format!("inertia of `{body}` is not symmetric: entry [{i}][{j}] = {a} but [{j}][{i}] = {c}"), Some(y.span.clone()), path).label("not symmetric"));
                    return None;
                }
            }
        }
    } else if n == 3 {
        let d = b.vec3(y, path, Scope::Params)?;
        for i in 0..3 {
            m[i][i] = d[i];
        }
    } else {
        b.err(
            ModelError::new(
                "inertia must be three diagonal entries `[Ixx, Iyy, Izz]` or a 3×3 matrix",
                Some(y.span.clone()),
                path,
            )
            .label("not an inertia"),
        );
        return None;
    }
    Some(m)
}

/// Checks that a central inertia tensor is positive semi-definite and that its principal
/// moments satisfy the triangle inequality.
pub(super) fn check_inertia(m: &[[f64; 3]; 3]) -> Result<(), String> {
    let ev = sym3_eigenvalues(m);
    let scale = ev.iter().fold(0.0f64, |a, &x| a.max(x.abs())).max(1e-300);
    if ev.iter().any(|&x| x < -1e-12 * scale) {
        return Err(format!(
            "principal moments {:?} include a negative one",
            ev.map(|x| (x * 1e9).round() / 1e9)
        ));
    }
    let [a, b, c] = ev;
    for (x, y, z) in [(a, b, c), (b, c, a), (c, a, b)] {
        if x + y < z - 1e-9 * scale {
            return Err(format!(
                "principal moments {x} + {y} < {z} violate the triangle inequality"
            ));
        }
    }
    Ok(())
}

/// Eigenvalues of a symmetric 3×3 matrix (closed form), ascending.
fn sym3_eigenvalues(m: &[[f64; 3]; 3]) -> [f64; 3] {
    let p1 = m[0][1].powi(2) + m[0][2].powi(2) + m[1][2].powi(2);
    if p1 == 0.0 {
        let mut d = [m[0][0], m[1][1], m[2][2]];
        d.sort_by(f64::total_cmp);
        return d;
    }
    let q = (m[0][0] + m[1][1] + m[2][2]) / 3.0;
    let p2 = (m[0][0] - q).powi(2) + (m[1][1] - q).powi(2) + (m[2][2] - q).powi(2) + 2.0 * p1;
    let p = (p2 / 6.0).sqrt();
    let bm: Vec<Vec<f64>> = (0..3)
        .map(|i| {
            (0..3)
                .map(|j| (m[i][j] - if i == j { q } else { 0.0 }) / p)
                .collect()
        })
        .collect();
    let det = bm[0][0] * (bm[1][1] * bm[2][2] - bm[1][2] * bm[2][1])
        - bm[0][1] * (bm[1][0] * bm[2][2] - bm[1][2] * bm[2][0])
        + bm[0][2] * (bm[1][0] * bm[2][1] - bm[1][1] * bm[2][0]);
    let r = (det / 2.0).clamp(-1.0, 1.0);
    let phi = r.acos() / 3.0;
    let e1 = q + 2.0 * p * phi.cos();
    let e3 = q + 2.0 * p * (phi + 2.0 * std::f64::consts::PI / 3.0).cos();
    let e2 = 3.0 * q - e1 - e3;
    let mut d = [e1, e2, e3];
    d.sort_by(f64::total_cmp);
    d
}

#[cfg(test)]
mod tests {
    use super::super::{load_err, load_ok};
    use super::check_inertia;

    #[test]
    fn a_physical_inertia_passes() {
        assert_eq!(
            check_inertia(&[[1.0, 0.0, 0.0], [0.0, 2.0, 0.0], [0.0, 0.0, 3.0]]),
            Ok(())
        );
        // A thin rod: one moment zero, the others equal.
        assert_eq!(
            check_inertia(&[[0.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]),
            Ok(())
        );
        // Products of inertia, positive definite.
        assert_eq!(
            check_inertia(&[[2.0, 0.5, 0.0], [0.5, 2.0, 0.0], [0.0, 0.0, 3.0]]),
            Ok(())
        );
    }

    #[test]
    fn a_non_physical_inertia_is_refused() {
        let why = check_inertia(&[[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 3.0]]).unwrap_err();
        assert!(why.contains("violate the triangle inequality"), "{why}");
        let why = check_inertia(&[[1.0, 2.0, 0.0], [2.0, 1.0, 0.0], [0.0, 0.0, 1.0]]).unwrap_err();
        assert!(why.contains("include a negative one"), "{why}");
        let body = |inertia: &str| {
            format!(
                "bodies:\n  - {{name: b, mass: 1, inertia: {inertia}}}\njoints:\n  - {{name: j, kind: revolute, parent: ground, child: b, coordinate: q}}\n"
            )
        };
        let err = load_err(&body("[1, 1, 3]"));
        assert!(err.contains("inertia of `b` is not physical: principal moments 1 + 1 < 3 violate the triangle inequality"), "{err}");
        let err = load_err(&body("[[1, 0, 0], [0.5, 1, 0], [0, 0, 1]]"));
        assert!(
            err.contains("inertia of `b` is not symmetric: entry [1][0] = 0.5 but [0][1] = 0"),
            "{err}"
        );
        let err = load_err(&body("[1, 1]"));
        assert!(
            err.contains("inertia must be three diagonal entries"),
            "{err}"
        );
    }

    #[test]
    fn a_body_reads_its_mass_centre_and_inertia() {
        let m = load_ok(
            "parameters: {m: 2, l: 0.5}\nbodies:\n  - {name: rod, mass: m, com: [l, 0, 0], inertia: [[1, 0.1, 0], [0.1, 1, 0], [0, 0, 1]]}\njoints:\n  - {name: j, kind: revolute, parent: ground, child: rod, coordinate: q}\n",
        );
        assert_eq!(m.bodies.len(), 2);
        assert_eq!(m.bodies[0].name, "ground");
        let rod = &m.bodies[1];
        let v = m.default_symbol_values();
        assert_eq!(m.arena.eval(rod.mass, &v), 2.0);
        assert_eq!(m.arena.eval(rod.com[0], &v), 0.5);
        assert_eq!(m.arena.eval(rod.inertia[0][1], &v), 0.1);
        let err = load_err(
            "parameters: {m: 2}\nbodies:\n  - {name: rod, mass: -m}\njoints:\n  - {name: j, kind: revolute, parent: ground, child: rod, coordinate: q}\n",
        );
        assert!(
            err.contains("mass of body `rod` is -2 at the default parameters; it must be positive"),
            "{err}"
        );
    }
}
