//! Positions on bodies, and `points`, the named points of interest: on a rigid body a
//! vector in its frame, on a beam an abscissa along it (the material point there moves
//! with the deflection).

use super::beams::material_point;
use super::builder::{Builder, Scope};
use super::flex::Flex;
use super::{Body, BodyId, Location, Point};
use crate::diagnostics::ModelError;
use crate::geometry::Vec3;
use crate::schema::Name;
use crate::symbolic::Expr;
use crate::yaml::{self, Yaml};

/// `points`: each a name, a body and a position on it.
pub(super) fn read_points(
    b: &mut Builder,
    y: &Yaml,
    bodies: &[Body],
    flex: &mut Flex,
) -> Vec<Point> {
    let mut points: Vec<Point> = Vec::new();
    let Some(items) = b.r.list(y, "points") else {
        return points;
    };
    for (i, item) in items.iter().enumerate() {
        let Some((name, point)) = read_point(b, item, &format!("points[{i}]"), bodies, flex) else {
            continue;
        };
        if points.iter().any(|p| p.name == name.text) {
            b.err(ModelError::new(
                format!("point `{}` is defined twice", name.text),
                Some(name.span.clone()),
                name.path.clone(),
            ));
            continue;
        }
        points.push(point);
    }
    points
}

/// One entry of `points`, with its name as written.
fn read_point(
    b: &mut Builder,
    item: &Yaml,
    path: &str,
    bodies: &[Body],
    flex: &mut Flex,
) -> Option<(Name, Point)> {
    let fields = ["name", "body", "at"];
    let f = b.r.map(item, path, &fields, &fields)?;
    let name = f.get("name").and_then(|y| b.r.name(y, &f.path("name")));
    let body = f
        .get("body")
        .and_then(|y| b.r.name(y, &f.path("body")))
        .and_then(|n| b.body_ref(&n, bodies));
    let label = name.as_ref().map_or(String::new(), |n| n.text.clone());
    let (at, location) = match (f.get("at"), body) {
        (Some(y), Some(body)) => {
            location(b, flex, y, &f.path("at"), body, &label).map(|(rho, _, loc)| (rho, loc))
        }
        _ => None,
    }?;
    let (name, body) = (name?, body?);
    let point = Point {
        name: name.text.clone(),
        body,
        at,
        location,
    };
    Some((name, point))
}

/// A position on a body: a vector in its frame for a rigid body, an abscissa along it for
/// a beam. Returns the position (body coordinates), the slope there (beams; zero else)
/// and the location as written. `label` names the position in derived constants unless
/// the abscissa is written out.
pub(super) fn location(
    b: &mut Builder,
    flex: &mut Flex,
    y: &Yaml,
    path: &str,
    body: BodyId,
    label: &str,
) -> Option<(Vec3, [Expr; 2], Location)> {
    let Some(beam) = flex.beams.iter().position(|bm| bm.body == body) else {
        let v = b.vec3(y, path, Scope::Params)?;
        let z = b.arena.zero();
        return Some((v, [z; 2], Location::Rigid(v)));
    };
    if matches!(y.value, yaml::Value::Seq(_)) {
        b.err(
            ModelError::new(
                "on a beam, a position is its abscissa along the beam (one formula), not a vector",
                Some(y.span.clone()),
                path,
            )
            .label("expected a formula"),
        );
        return None;
    }
    let (x0, label) = abscissa(b, flex, beam, y, path, label)?;
    let (rho, slope) = material_point(
        &mut b.arena,
        &mut flex.derived,
        &flex.beams[beam],
        x0,
        &label,
        &b.coords,
    );
    Some((rho, slope, Location::Material { beam, x: x0 }))
}

/// An abscissa on beam `beam`: a formula of parameters within the beam at the defaults,
/// and the label its derived values are named after (the formula as written, as in
/// `phi(r)`, or `label` when it has no text).
pub(super) fn abscissa(
    b: &mut Builder,
    flex: &Flex,
    beam: usize,
    y: &Yaml,
    path: &str,
    label: &str,
) -> Option<(Expr, String)> {
    let f = b.r.formula(y, path)?;
    let x0 = b.value(&f, Scope::Params)?;
    let (v, l) = (b.default_of(x0), b.default_of(flex.beams[beam].length));
    if !(0.0..=l).contains(&v) {
        b.err(
            ModelError::new(
                format!("position {v} is outside the beam (0 to {l} at the default parameters)"),
                Some(f.span.clone()),
                path,
            )
            .label("outside the beam"),
        );
        return None;
    }
    let label = if f.text.trim().is_empty() {
        label.to_owned()
    } else {
        f.text.trim().replace(' ', "")
    };
    Some((x0, label))
}

#[cfg(test)]
mod tests {
    use super::super::{Location, load_err, load_ok};

    const BEAM: &str = "parameters: {l: 2}\nbodies:\n  - {name: hub, mass: 1, inertia: [1, 1, 1]}\n  - {name: arm, beam: {length: l, mass: 1, EI: 3}}\njoints:\n  - {name: j, kind: revolute, parent: ground, child: hub, coordinate: q}\n  - {name: clamp, kind: fixed, parent: hub, child: arm}\npoints:\n";

    #[test]
    fn a_point_is_a_vector_on_a_rigid_body_and_an_abscissa_on_a_beam() {
        let m = load_ok(&format!(
            "{BEAM}  - {{name: p, body: hub, at: [1, 0, 0]}}\n  - {{name: tip, body: arm, at: l}}\n"
        ));
        assert_eq!(m.points.len(), 2);
        assert!(matches!(m.points[0].location, Location::Rigid(_)));
        assert!(matches!(
            m.points[1].location,
            Location::Material { beam: 0, .. }
        ));
        // The tip moves with the deflection u1.
        let u1 = m.coords[1].q;
        assert!(m.arena.free_symbols(m.points[1].at[1]).contains(&u1));
    }

    #[test]
    fn bad_points_are_refused() {
        let err = load_err(&format!(
            "{BEAM}  - {{name: p, body: hub, at: [1, 0, 0]}}\n  - {{name: p, body: hub, at: [0, 0, 0]}}\n"
        ));
        assert!(err.contains("point `p` is defined twice"), "{err}");
        let err = load_err(&format!(
            "{BEAM}  - {{name: p, body: arm, at: [1, 0, 0]}}\n"
        ));
        assert!(
            err.contains("on a beam, a position is its abscissa along the beam"),
            "{err}"
        );
        let err = load_err(&format!(
            "{BEAM}  - {{name: p, body: nowhere, at: [1, 0, 0]}}\n"
        ));
        assert!(err.contains("unknown body `nowhere`"), "{err}");
    }
}
