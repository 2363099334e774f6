//! `forces`: generalized forces on coordinates (`coordinate` and `value`) and loads on
//! bodies (`body`, with `force` and/or `torque` applied `at` a point, components in the
//! axes of `frame`); formulas of the state.

use super::builder::{Builder, Scope};
use super::flex::Flex;
use super::{Body, BodyId, Bushing, Load, Location, PointSpring, SpringLaw};
use crate::diagnostics::{ModelError, list};
use crate::geometry::Vec3;
use crate::schema::Fields;
use crate::symbolic::Expr;
use crate::yaml::Yaml;

const FORCE_FIELDS: &[&str] = &[
    "coordinate",
    "value",
    "body",
    "at",
    "frame",
    "force",
    "torque",
    "between",
    "stiffness",
    "damping",
    "rest",
    "tension",
    "energy",
    "bushing",
];

/// The generalized forces `(coordinate, value)` and the loads of a model.
#[derive(Default)]
pub(super) struct Forces {
    pub(super) generalized: Vec<(usize, Expr)>,
    pub(super) loads: Vec<Load>,
    pub(super) point_springs: Vec<PointSpring>,
    pub(super) bushings: Vec<Bushing>,
}

/// `forces`: every entry, a generalized force or a load.
pub(super) fn read_forces(b: &mut Builder, y: &Yaml, bodies: &[Body], flex: &mut Flex) -> Forces {
    let mut forces = Forces::default();
    let Some(items) = b.r.list(y, "forces") else {
        return forces;
    };
    for (i, item) in items.iter().enumerate() {
        let path = format!("forces[{i}]");
        let Some(f) = b.r.map(item, &path, FORCE_FIELDS, &[]) else {
            continue;
        };
        if f.get("bushing").is_some() {
            if let Some(s) = bushing(b, &f, bodies, flex) {
                forces.bushings.push(s);
            }
        } else if f.get("between").is_some() {
            if let Some(s) = point_spring(b, &f, bodies, flex) {
                forces.point_springs.push(s);
            }
        } else if f.get("coordinate").is_some() {
            if let Some(g) = generalized_force(b, &f, item) {
                forces.generalized.push(g);
            }
        } else if let Some(l) = body_load(b, &f, item, &path, bodies, flex) {
            forces.loads.push(l);
        }
    }
    forces
}

/// A generalized force: `coordinate` and `value` only.
fn generalized_force(b: &mut Builder, f: &Fields<'_>, item: &Yaml) -> Option<(usize, Expr)> {
    for k in ["body", "at", "frame", "force", "torque"] {
        if f.get(k).is_some() {
            b.err(ModelError::new(
                format!("a generalized force (`coordinate`) takes only `value`, not `{k}`"),
                Some(item.span.clone()),
                f.path(k),
            ));
        }
    }
    let n = b.r.name(f.get("coordinate")?, &f.path("coordinate"))?;
    let speed = b
        .speeds
        .iter()
        .position(|s| s.coord.is_none() && s.name == n.text);
    let ci = b.coord_index.get(&n.text).copied();
    let Some(speed) = speed.or_else(|| ci.and_then(|c| b.coords[c].speed)) else {
        if ci.is_some() {
            b.err(
                ModelError::new(
                    format!(
                        "coordinate `{}` belongs to a rotation with body speeds: its rate is not a speed",
                        n.text
                    ),
                    Some(n.span.clone()),
                    n.path.clone(),
                )
                .label("no equation of its own")
                .help("name one of the joint's speeds, or apply a `torque` to the body"),
            );
            return None;
        }
        if b.locked.contains_key(&n.text) {
            b.locked_here(
                &n,
                "it has no equation for a force to enter",
                "remove the force, or remove the coordinate from `locked`",
            );
            return None;
        }
        let names: Vec<String> = b.coords.iter().map(|c| c.name.clone()).collect();
        b.r.unknown(
            ModelError::new(
                format!("unknown coordinate `{}`", n.text),
                Some(n.span.clone()),
                n.path.clone(),
            )
            .help(format!("coordinates: {}", list(&names))),
        );
        return None;
    };
    let Some(vy) = f.get("value") else {
        b.err(ModelError::new(
            "a generalized force needs a `value`",
            Some(item.span.clone()),
            f.path("value"),
        ));
        return None;
    };
    let fv = b.r.formula(vy, &f.path("value"))?;
    let e = b.value(&fv, Scope::State)?;
    Some((speed, e))
}

/// A load on a body: `force` and/or `torque` at `at` (default the frame origin), with
/// components in the axes of `frame` (default the body).
fn body_load(
    b: &mut Builder,
    f: &Fields<'_>,
    item: &Yaml,
    path: &str,
    bodies: &[Body],
    flex: &mut Flex,
) -> Option<Load> {
    let Some(by) = f.get("body") else {
        b.err(ModelError::new("a force entry needs either `coordinate` (generalized force) or `body` (force/torque on a body)", Some(item.span.clone()), path));
        return None;
    };
    if f.get("value").is_some() {
        b.err(ModelError::new(
            "`value` belongs to generalized forces; on a body use `force` and `torque`",
            Some(item.span.clone()),
            f.path("value"),
        ));
    }
    let body = load_body(b, f, by, bodies)?;
    let mut section = false;
    let frame = match f.get("frame") {
        Some(y) => {
            let n = b.r.name(y, &f.path("frame"))?;
            if n.text == "section" && !bodies.iter().any(|x| x.name == "section") {
                // The deformed cross-section's own frame: only a beam has one.
                if !flex.beams.iter().any(|bm| bm.body == body) {
                    b.err(
                        ModelError::new(
                            format!(
                                "`frame: section` is the deformed cross-section of a beam, and `{}` is rigid",
                                bodies[body].name
                            ),
                            Some(n.span.clone()),
                            n.path.clone(),
                        )
                        .help("name the body or another body whose axes the components are in"),
                    );
                    return None;
                }
                section = true;
                body
            } else {
                b.body_ref(&n, bodies)?
            }
        }
        None => body,
    };
    let zero = b.arena.zero();
    // On a beam a load acts at a material point, given by its abscissa (required); on a
    // rigid body at a point of its frame (default its origin).
    let on_beam = flex.beams.iter().any(|bm| bm.body == body);
    let (at, slope, location) = match f.get("at") {
        Some(y) => super::points::location(b, flex, y, &f.path("at"), body, "load")?,
        None if on_beam => {
            b.err(
                ModelError::new(
                    format!(
                        "a load on the beam `{}` needs `at`, the abscissa of the material point it acts on",
                        bodies[body].name
                    ),
                    Some(item.span.clone()),
                    path,
                )
                .help("e.g. `at: l` for the tip"),
            );
            return None;
        }
        None => ([zero; 3], [zero; 2], Location::Rigid([zero; 3])),
    };
    if f.get("force").is_none() && f.get("torque").is_none() {
        b.err(ModelError::new(
            "a force on a body needs `force`, `torque` or both",
            Some(item.span.clone()),
            path,
        ));
        return None;
    }
    let force = vec3_or(b, f, "force", Scope::State, [zero; 3])?;
    let torque = vec3_or(b, f, "torque", Scope::State, [zero; 3])?;
    Some(Load {
        body,
        at,
        location,
        slope,
        section,
        frame,
        force,
        torque,
        span: item.span.clone(),
    })
}

/// A spring-dashpot `{between: [{body, at}, {body, at}], stiffness, damping?, rest}`.
fn point_spring(
    b: &mut Builder,
    f: &Fields<'_>,
    bodies: &[Body],
    flex: &mut Flex,
) -> Option<PointSpring> {
    let what =
        "a spring between points (`between`, `stiffness`, `damping`, `rest`, `tension`, `energy`)";
    let others = [
        "coordinate",
        "value",
        "body",
        "at",
        "frame",
        "force",
        "torque",
    ];
    let (by, path, items) = two_ends(b, f, ("between", "ends"), what, &others)?;
    let mut ends = Vec::with_capacity(2);
    for (i, item) in items.iter().enumerate() {
        let p = format!("{path}[{i}]");
        let e = b.r.map(item, &p, &["body", "at"], &["body"])?;
        let n = b.r.name(e.get("body")?, &e.path("body"))?;
        let body = b.body_ref(&n, bodies)?;
        let zero = b.arena.zero();
        let (at, _, loc) = match e.get("at") {
            Some(y) => super::points::location(b, flex, y, &e.path("at"), body, "spring")?,
            None => ([zero; 3], [zero; 2], Location::Rigid([zero; 3])),
        };
        ends.push((body, at, loc));
    }
    if ends[0].0 == ends[1].0 && ends[0].1 == ends[1].1 {
        b.err(ModelError::new(
            "the two ends of the spring are the same point",
            Some(by.span.clone()),
            path,
        ));
        return None;
    }
    // A required field, or an error at the `between` list naming what it is for.
    let need = |b: &mut Builder, key: &str, what: &str| {
        let y = f.get(key);
        if y.is_none() {
            b.err(ModelError::new(
                format!("a spring between points needs `{key}`{what}"),
                Some(by.span.clone()),
                f.path(key),
            ));
        }
        y
    };
    let value = |b: &mut Builder, y: &Yaml, key: &str, scope: Scope| -> Option<Expr> {
        let fm = b.r.formula(y, &f.path(key))?;
        b.value(&fm, scope)
    };
    // A law of its own (`tension`, with its `energy`), or a linear spring and dashpot.
    let law = match f.get("tension") {
        Some(ty) => {
            for key in ["stiffness", "damping"] {
                if let Some(y) = f.get(key) {
                    b.err(ModelError::new(
                        format!("`{key}` and `tension` both give the spring's force: write the linear terms into `tension`"),
                        Some(y.span.clone()),
                        f.path(key),
                    ));
                    return None;
                }
            }
            let tension = value(b, ty, "tension", Scope::Spring)?;
            let energy = match f.get("energy") {
                Some(ey) => Some(value(b, ey, "energy", Scope::Spring)?),
                None => None,
            };
            let rate = b.spring_vars().1;
            if let Some(e) = energy
                && b.arena.depends_on(e, rate)
            {
                b.err(ModelError::new(
                    "a spring's `energy` is a formula of its `stretch` (and parameters), not of its `rate`",
                    f.get("energy").map(|y| y.span.clone()),
                    f.path("energy"),
                ));
                return None;
            }
            Some(SpringLaw { tension, energy })
        }
        None => {
            if let Some(y) = f.get("energy") {
                b.err(ModelError::new(
                    "`energy` goes with `tension` (a law of the spring's own); a linear spring's energy is ½ k (L − rest)²",
                    Some(y.span.clone()),
                    f.path("energy"),
                ));
                return None;
            }
            None
        }
    };
    let ky = if law.is_some() {
        None
    } else {
        Some(need(b, "stiffness", ", or a `tension` law")?)
    };
    let ry = need(b, "rest", ", its unstretched length")?;
    let zero = b.arena.zero();
    let k = match ky {
        Some(y) => value(b, y, "stiffness", Scope::Params)?,
        None => zero,
    };
    let rest = value(b, ry, "rest", Scope::Params)?;
    let c = match f.get("damping") {
        Some(y) => value(b, y, "damping", Scope::Params)?,
        None => zero,
    };
    let mut ends = ends.into_iter();
    Some(PointSpring {
        ends: [ends.next()?, ends.next()?],
        k,
        c,
        rest,
        law,
    })
}

/// A bushing: `bushing: [{body, at}, {body, at}]` (rigid bodies or the ground), six
/// `stiffness` values and optionally six `damping` values.
fn bushing(b: &mut Builder, f: &Fields<'_>, bodies: &[Body], flex: &Flex) -> Option<Bushing> {
    let what = "a bushing (`bushing`, `stiffness`, `damping`)";
    let others = [
        "between",
        "coordinate",
        "value",
        "body",
        "at",
        "frame",
        "force",
        "torque",
        "rest",
        "tension",
        "energy",
    ];
    let (by, path, items) = two_ends(b, f, ("bushing", "frames"), what, &others)?;
    let mut ends = Vec::with_capacity(2);
    for (i, item) in items.iter().enumerate() {
        let p = format!("{path}[{i}]");
        let e = b.r.map(item, &p, &["body", "at"], &["body"])?;
        let n = b.r.name(e.get("body")?, &e.path("body"))?;
        let body = b.body_ref(&n, bodies)?;
        if flex.beams.iter().any(|bm| bm.body == body) {
            b.err(
                ModelError::new(
                    format!(
                        "a bushing joins the frames of rigid bodies; `{}` is a beam",
                        n.text
                    ),
                    Some(n.span.clone()),
                    n.path.clone(),
                )
                .help(
                    "mount a rigid body on the beam (a joint with `at`) and put the bushing on it",
                ),
            );
            return None;
        }
        let at = match e.get("at") {
            Some(y) => b.vec3(y, &e.path("at"), Scope::Params)?,
            None => [b.arena.zero(); 3],
        };
        ends.push((body, at));
    }
    if ends[0].0 == ends[1].0 {
        b.err(ModelError::new(
            "a bushing joins two different bodies",
            Some(by.span.clone()),
            path,
        ));
        return None;
    }
    let six = |b: &mut Builder, key: &str| -> Option<Option<[Expr; 6]>> {
        let Some(y) = f.get(key) else {
            return Some(None);
        };
        let fs = b.r.formulas(y, &f.path(key), 6)?;
        let mut out = [b.arena.zero(); 6];
        for (k, fm) in fs.iter().enumerate() {
            out[k] = b.value(fm, Scope::Params)?;
        }
        Some(Some(out))
    };
    let Some(k) = six(b, "stiffness")? else {
        b.err(ModelError::new(
            "a bushing needs `stiffness`: six values, along x, y, z and about x, y, z of the first frame",
            Some(by.span.clone()),
            f.path("stiffness"),
        ));
        return None;
    };
    let c = six(b, "damping")?.unwrap_or([b.arena.zero(); 6]);
    let mut ends = ends.into_iter();
    Some(Bushing {
        ends: [ends.next()?, ends.next()?],
        k,
        c,
    })
}

/// The list of two ends under `key.0` of a force element (its ends called `key.1`; `what`
/// names the element in messages), none of the fields `others` present: the list, its
/// path and its items.
fn two_ends<'y>(
    b: &mut Builder,
    f: &Fields<'y>,
    (key, ends): (&str, &str),
    what: &str,
    others: &[&str],
) -> Option<(&'y Yaml, String, &'y [Yaml])> {
    for k in others {
        if let Some(y) = f.get(k) {
            b.err(ModelError::new(
                format!("`{k}` does not belong to {what}"),
                Some(y.span.clone()),
                f.path(k),
            ));
            return None;
        }
    }
    let by = f.get(key)?;
    let path = f.path(key);
    let items = b.r.list(by, &path)?;
    if items.len() != 2 {
        b.err(ModelError::new(
            format!(
                "`{key}` names two {ends}, `{{body, at}}` each; found {}",
                items.len()
            ),
            Some(by.span.clone()),
            path,
        ));
        return None;
    }
    Some((by, path, items))
}

/// The body a load acts on (`by`), which cannot be the ground.
fn load_body(b: &mut Builder, f: &Fields<'_>, by: &Yaml, bodies: &[Body]) -> Option<BodyId> {
    let n = b.r.name(by, &f.path("body"))?;
    let body = b.body_ref(&n, bodies)?;
    if body == 0 {
        b.err(
            ModelError::new(
                "a force on `ground` does nothing: the ground does not move",
                Some(by.span.clone()),
                f.path("body"),
            )
            .label("the inertial frame"),
        );
        return None;
    }
    Some(body)
}

/// The vector of field `key`, `default` when absent; `None` when it is written but wrong.
fn vec3_or(
    b: &mut Builder,
    f: &Fields<'_>,
    key: &str,
    scope: Scope,
    default: Vec3,
) -> Option<Vec3> {
    match f.get(key) {
        Some(y) => b.vec3(y, &f.path(key), scope),
        None => Some(default),
    }
}

/// Refuses the loads on beams (the modal equations would miss them).
#[cfg(test)]
mod tests {
    use super::super::{load_err, load_ok};

    const CART: &str = "inputs: [F]\nbodies:\n  - {name: cart, mass: 1, inertia: [1, 1, 1]}\njoints:\n  - {name: rail, kind: prismatic, parent: ground, child: cart, axis: x, coordinate: x}\nforces:\n";

    #[test]
    fn forces_are_generalized_or_loads_on_bodies() {
        let m = load_ok(&format!(
            "{CART}  - {{coordinate: x, value: F - 0.1*x_d}}\n  - {{body: cart, at: [0, 1, 0], torque: [0, 0, F*t]}}\n"
        ));
        assert_eq!(m.gen_forces.len(), 1);
        assert_eq!(m.gen_forces[0].0, 0);
        assert_eq!(m.loads.len(), 1);
        let load = &m.loads[0];
        assert_eq!((load.body, load.frame), (1, 1));
        assert!(m.arena.is_zero(load.force[0]));
        assert!(m.arena.depends_on_state(load.torque[2]));
    }

    #[test]
    fn bad_force_entries_are_refused() {
        let err = load_err(&format!(
            "{CART}  - {{coordinate: x, value: F, body: cart}}\n"
        ));
        assert!(
            err.contains("a generalized force (`coordinate`) takes only `value`, not `body`"),
            "{err}"
        );
        let err = load_err(&format!("{CART}  - {{coordinate: y, value: F}}\n"));
        assert!(err.contains("unknown coordinate `y`"), "{err}");
        let err = load_err(&format!("{CART}  - {{body: ground, force: [F, 0, 0]}}\n"));
        assert!(err.contains("a force on `ground` does nothing"), "{err}");
        let err = load_err(&format!("{CART}  - {{body: cart}}\n"));
        assert!(
            err.contains("a force on a body needs `force`, `torque` or both"),
            "{err}"
        );
        let err = load_err(&format!("{CART}  - {{value: F}}\n"));
        assert!(
            err.contains("a force entry needs either `coordinate`"),
            "{err}"
        );
    }
}
