//! `absorbers`: slider masses on a body, each with its own coordinate (the travel along
//! the slider), spring and damper. Read as specs with the other coordinates; made into
//! elements once the coordinates exist (on a beam the slider may follow the local normal
//! of the deformed beam).

use super::builder::{Builder, Scope};
use super::flex::Flex;
use super::points::location;
use super::{Absorber, Body, BodyId, Damper, Element, Spring};
use crate::diagnostics::ModelError;
use crate::geometry::Vec3;
use crate::schema::{Formula, Name};
use crate::symbolic::Expr;
use crate::yaml::{self, Yaml};

const ABSORBER_FIELDS: &[&str] = &[
    "name",
    "body",
    "at",
    "mass",
    "offset",
    "direction",
    "coordinate",
    "spring",
    "damper",
];

/// An absorber as read.
pub(super) struct AbsorberSpec {
    body: BodyId,
    at: Yaml,
    mass: Formula,
    offset: Option<Formula>,
    direction: Option<Yaml>,
    coord: Name,
    spring: Option<Formula>,
    damper: Option<Formula>,
    path: String,
}

/// `absorbers`: every entry whose coordinate name can be claimed; the coordinates are
/// appended to `coord_names`.
pub(super) fn read_absorbers(
    b: &mut Builder,
    y: &Yaml,
    bodies: &[Body],
    coord_names: &mut Vec<Name>,
) -> Vec<AbsorberSpec> {
    let mut specs = Vec::new();
    let Some(items) = b.r.list(y, "absorbers") else {
        return specs;
    };
    for (i, item) in items.iter().enumerate() {
        if let Some(a) = read_absorber(b, item, &format!("absorbers[{i}]"), bodies)
            && b.claim(&a.coord, "coordinate")
        {
            coord_names.push(a.coord.clone());
            specs.push(a);
        }
    }
    specs
}

fn read_absorber(b: &mut Builder, y: &Yaml, path: &str, bodies: &[Body]) -> Option<AbsorberSpec> {
    let f = b.r.map(
        y,
        path,
        ABSORBER_FIELDS,
        &["name", "body", "at", "mass", "coordinate"],
    )?;
    b.r.name(f.get("name")?, &f.path("name"))?;
    let body_name = b.r.name(f.get("body")?, &f.path("body"))?;
    let body = b.body_ref(&body_name, bodies)?;
    if body == 0 {
        b.err(ModelError::new(
            "an absorber on `ground` does nothing to the system",
            Some(body_name.span.clone()),
            body_name.path.clone(),
        ));
        return None;
    }
    let formula =
        |b: &mut Builder, key: &str| f.get(key).and_then(|v| b.r.formula(v, &f.path(key)));
    Some(AbsorberSpec {
        body,
        at: f.get("at")?.clone(),
        mass: formula(b, "mass")?,
        offset: formula(b, "offset"),
        direction: f.get("direction").cloned(),
        coord: b.r.name(f.get("coordinate")?, &f.path("coordinate"))?,
        spring: formula(b, "spring"),
        damper: formula(b, "damper"),
        path: path.to_owned(),
    })
}

/// The absorber's element (its mass at the attachment plus its travel along the
/// slider), spring and damper.
pub(super) fn add_absorber(b: &mut Builder, flex: &mut Flex, spec: AbsorberSpec) {
    let Some(m) = b.positive(&spec.mass, "absorber mass") else {
        return;
    };
    let at_path = format!("{}.at", spec.path);
    let Some((at, slope, loc)) = location(b, flex, &spec.at, &at_path, spec.body, "r") else {
        return;
    };
    let Some(&ci) = b.coord_index.get(&spec.coord.text) else {
        return;
    };
    let offset = match &spec.offset {
        Some(f) => match b.value(f, Scope::Params) {
            Some(e) => e,
            None => return,
        },
        None => b.arena.zero(),
    };
    let Some((direction, fixed_axis)) = slider_direction(b, flex, &spec, slope) else {
        return;
    };
    let a = &mut b.arena;
    let s = a.sym(b.coords[ci].q);
    let travel = a.add(offset, s);
    let mut rho = at;
    for k in 0..3 {
        let t = a.mul(travel, direction[k]);
        rho[k] = a.add(rho[k], t);
    }
    flex.elements.push(Element {
        body: spec.body,
        mass: m,
        rho,
        beam: None,
    });
    flex.absorbers.push(Absorber {
        body: spec.body,
        mass: m,
        at: loc,
        offset,
        axis: fixed_axis,
        coord: ci,
    });
    let zero = b.arena.zero();
    if let Some(f) = &spec.spring
        && let Some(k) = b.value(f, Scope::Params)
    {
        flex.springs.push(Spring {
            coord: ci,
            k,
            rest: zero,
        });
    }
    if let Some(f) = &spec.damper
        && let Some(c) = b.value(f, Scope::Params)
    {
        flex.dampers.push(Damper {
            speed: b.coords[ci].speed.unwrap_or(0),
            c,
        });
    }
}

/// The slider's unit direction in body coordinates: the local normal of the deformed
/// beam (`slope` is the beam's slope at the attachment), the default on a beam, or a
/// fixed axis of the body (also returned).
fn slider_direction(
    b: &mut Builder,
    flex: &Flex,
    spec: &AbsorberSpec,
    slopes: [Expr; 2],
) -> Option<(Vec3, Option<[f64; 3]>)> {
    let slope = slopes[0];
    let on_beam = flex.beams.iter().position(|bm| bm.body == spec.body);
    let dir_path = format!("{}.direction", spec.path);
    let normal = match &spec.direction {
        None => on_beam.is_some(),
        Some(y) => matches!(&y.value, yaml::Value::Scalar { text, .. } if text == "normal"),
    };
    if normal {
        let Some(beam) = on_beam else {
            b.err(ModelError::new(
                "`direction: normal` needs a beam body; on a rigid body give an axis",
                spec.direction.as_ref().map(|y| y.span.clone()),
                dir_path,
            ));
            return None;
        };
        // The local normal of the deformed beam: −sin α along the beam, cos α across.
        let bm = &flex.beams[beam];
        if bm.second.is_some() || bm.torsion.is_some() {
            b.err(ModelError::new(
                "the local normal of a beam that bends in two planes or twists is not one direction of its plane: give the absorber a `direction` (an axis of the beam's body)",
                spec.direction.as_ref().map_or(Some(spec.at.span.clone()), |y| Some(y.span.clone())),
                dir_path,
            ));
            return None;
        }
        let a = &mut b.arena;
        let z = a.zero();
        let mut n = [z; 3];
        let s = a.sin(slope);
        n[bm.axis] = a.neg(s);
        n[bm.deflection] = a.cos(slope);
        return Some((n, None));
    }
    let Some(y) = &spec.direction else {
        b.err(ModelError::new(
            "an absorber on a rigid body needs a `direction` (an axis of the body)",
            Some(spec.at.span.clone()),
            dir_path,
        ));
        return None;
    };
    let axis = b.axis(y, &dir_path)?;
    let a = &mut b.arena;
    Some((axis.map(|c| a.float(c)), Some(axis)))
}

#[cfg(test)]
mod tests {
    use super::super::{Location, load_err, load_ok};

    const CART: &str = "bodies:\n  - {name: cart, mass: 1, inertia: [1, 1, 1]}\njoints:\n  - {name: rail, kind: prismatic, parent: ground, child: cart, axis: x, coordinate: x}\nabsorbers:\n";

    #[test]
    fn an_absorber_slides_along_a_body_axis_with_its_own_coordinate() {
        let m = load_ok(&format!(
            "{CART}  - {{name: a, body: cart, at: [0, 1, 0], mass: 0.1, direction: y, coordinate: s, spring: 5, damper: 0.1}}\n"
        ));
        let names: Vec<&str> = m.coords.iter().map(|c| c.name.as_str()).collect();
        assert_eq!(names, ["x", "s"]);
        let ab = &m.absorbers[0];
        assert_eq!((ab.body, ab.coord, ab.axis), (1, 1, Some([0.0, 1.0, 0.0])));
        assert!(matches!(ab.at, Location::Rigid(_)));
        assert_eq!(
            (m.springs.len(), m.dampers.len(), m.elements.len()),
            (1, 1, 1)
        );
    }

    #[test]
    fn an_absorber_on_a_rigid_body_needs_a_direction() {
        let err = load_err(&format!(
            "{CART}  - {{name: a, body: cart, at: [0, 0, 0], mass: 0.1, coordinate: s}}\n"
        ));
        assert!(
            err.contains("an absorber on a rigid body needs a `direction`"),
            "{err}"
        );
        let err = load_err(&format!(
            "{CART}  - {{name: a, body: cart, at: [0, 0, 0], mass: 0.1, direction: normal, coordinate: s}}\n"
        ));
        assert!(
            err.contains("`direction: normal` needs a beam body"),
            "{err}"
        );
        let err = load_err(&format!(
            "{CART}  - {{name: a, body: ground, at: [0, 0, 0], mass: 0.1, direction: x, coordinate: s}}\n"
        ));
        assert!(
            err.contains("an absorber on `ground` does nothing"),
            "{err}"
        );
    }
}
