//! The generalized coordinates: collected from the joints (in order of appearance, a
//! compliant joint's in the order written), the beams' modes and the absorbers, ordered by
//! `coordinates` when given, and created as symbols `q`, `q'`, `q''`.

use super::Coord;
use super::joints::JointSpec;
use crate::diagnostics::{ModelError, list};
use crate::schema::Name;
use crate::symbolic::{Symbol, SymbolKind};
use crate::yaml::Yaml;

use super::builder::Builder;

/// The coordinates of the joints, each claimed in the shared namespace (locked ones are
/// not coordinates).
pub(super) fn joint_coordinates(b: &mut Builder, joints: &[JointSpec]) -> Vec<Name> {
    let mut coord_names = Vec::new();
    for j in joints {
        let mut names: Vec<&Name> = j.motions.iter().filter_map(|m| m.coordinate()).collect();
        if let Some(order) = &j.coord_order {
            names.sort_by_key(|n| order.iter().position(|o| *o == n.text));
        }
        for name in names {
            if !b.locked.contains_key(&name.text) && b.claim(name, "coordinate") {
                coord_names.push(name.clone());
            }
        }
    }
    coord_names
}

/// Appends the modal coordinates of the beams read so far, each claimed.
pub(super) fn beam_coordinates(b: &mut Builder, coord_names: &mut Vec<Name>) {
    let names: Vec<Vec<Name>> = (b.beam_specs.iter())
        .map(|s| {
            let mut v = s.coords.clone();
            v.extend(s.torsion.iter().flat_map(|t| t.coords.clone()));
            v
        })
        .collect();
    for name in names.iter().flatten() {
        if b.claim(name, "coordinate") {
            coord_names.push(name.clone());
        }
    }
}

/// Reports each locked name that no joint has as a coordinate.
pub(super) fn check_locked(b: &mut Builder, locked: &[Name], joints: &[JointSpec]) {
    for n in locked {
        let known = joints.iter().any(|j| {
            j.motions
                .iter()
                .any(|m| m.coordinate().is_some_and(|name| name.text == n.text))
        });
        if !known {
            b.r.unknown(
                ModelError::new(
                    format!(
                        "locked coordinate `{}` is not a coordinate of any joint",
                        n.text
                    ),
                    Some(n.span.clone()),
                    n.path.clone(),
                )
                .label("unknown coordinate"),
            );
        }
    }
}

/// The coordinates in the order of the `coordinates` list `y`, which must name each
/// once (the order found is kept when it does not).
pub(super) fn order_coordinates(b: &mut Builder, y: &Yaml, coord_names: Vec<Name>) -> Vec<Name> {
    let Some(items) = b.r.list(y, "coordinates") else {
        return coord_names;
    };
    let mut order: Vec<Name> = Vec::new();
    for (i, item) in items.iter().enumerate() {
        let Some(n) = b.r.name(item, &format!("coordinates[{i}]")) else {
            continue;
        };
        match coord_names.iter().position(|c| c.text == n.text) {
            Some(_) if order.iter().any(|o| o.text == n.text) => {
                b.err(ModelError::new(
                    format!("coordinate `{}` is listed twice", n.text),
                    Some(n.span.clone()),
                    n.path.clone(),
                ));
            }
            Some(_) => order.push(n),
            None if b.locked.contains_key(&n.text) => b.locked_here(
                &n,
                "it is not one of the model's coordinates",
                "remove it from `coordinates`, or from `locked`",
            ),
            None => {
                let names: Vec<&str> = coord_names.iter().map(|c| c.text.as_str()).collect();
                b.r.unknown(
                    ModelError::new(
                        format!("unknown coordinate `{}`", n.text),
                        Some(n.span.clone()),
                        n.path.clone(),
                    )
                    .help(format!("coordinates of the joints: {}", list(&names))),
                );
            }
        }
    }
    for c in &coord_names {
        if !order.iter().any(|o| o.text == c.text) {
            b.err(
                ModelError::new(
                    format!("coordinate `{}` is missing from `coordinates`", c.text),
                    Some(y.span.clone()),
                    "coordinates",
                )
                .help("list every coordinate once, or leave `coordinates` out"),
            );
        }
    }
    if order.len() == coord_names.len() {
        order
    } else {
        coord_names
    }
}

/// Creates the coordinates' symbols (every `q`, then every `q'`, then every `q''`) and
/// time; the defaults then cover every symbol. Returns the time symbol.
pub(super) fn create_state_symbols(b: &mut Builder, coord_names: &[Name]) -> Symbol {
    for (i, n) in coord_names.iter().enumerate() {
        let q = b.arena.symbol(&n.text, SymbolKind::Coord(i));
        b.coords.push(Coord {
            name: n.text.clone(),
            q,
            u: q,
            a: q,
        });
        b.coord_index.insert(n.text.clone(), i);
    }
    for i in 0..b.coords.len() {
        let u = b
            .arena
            .symbol(&format!("{}'", b.coords[i].name), SymbolKind::Speed(i));
        b.coords[i].u = u;
    }
    for i in 0..b.coords.len() {
        let name = format!("{}''", b.coords[i].name);
        b.coords[i].a = b.arena.symbol(&name, SymbolKind::Accel(i));
    }
    let time = b.arena.symbol("t", SymbolKind::Time);
    b.defaults.resize(b.arena.n_symbols(), 0.0);
    time
}

#[cfg(test)]
mod tests {
    use super::super::{load_err, load_ok};
    use crate::symbolic::SymbolKind;

    const ARM: &str = "bodies:\n  - {name: a, mass: 1, inertia: [1, 1, 1]}\n  - {name: c, mass: 1, inertia: [1, 1, 1]}\njoints:\n  - {name: j1, kind: revolute, parent: ground, child: a, coordinate: q1}\n  - {name: j2, kind: prismatic, parent: a, child: c, axis: x, coordinate: q2}\n";

    #[test]
    fn coordinates_come_in_joint_order_or_as_listed() {
        let m = load_ok(ARM);
        let names: Vec<&str> = m.coords.iter().map(|c| c.name.as_str()).collect();
        assert_eq!(names, ["q1", "q2"]);
        let m = load_ok(&format!("coordinates: [q2, q1]\n{ARM}"));
        let names: Vec<&str> = m.coords.iter().map(|c| c.name.as_str()).collect();
        assert_eq!(names, ["q2", "q1"]);
        assert_eq!(m.frames[1].dof.as_ref().map(|d| d.coord), Some(1));
        // Symbols: every q, then every rate, then every acceleration, then time.
        let kinds: Vec<SymbolKind> = m
            .coords
            .iter()
            .flat_map(|c| [c.q, c.u, c.a])
            .map(|s| m.arena.symbol_kind(s))
            .collect();
        assert_eq!(
            kinds,
            [
                SymbolKind::Coord(0),
                SymbolKind::Speed(0),
                SymbolKind::Accel(0),
                SymbolKind::Coord(1),
                SymbolKind::Speed(1),
                SymbolKind::Accel(1)
            ]
        );
        let q0 = m.coords[0].q.index();
        let created = [m.coords[1].q, m.coords[0].u, m.coords[1].a, m.time].map(|s| s.index());
        assert_eq!(created, [q0 + 1, q0 + 2, q0 + 5, q0 + 6]);
        assert_eq!(m.arena.symbol_name(m.coords[0].a), "q2''");
    }

    #[test]
    fn the_coordinates_list_names_each_coordinate_once() {
        let err = load_err(&format!("coordinates: [q2, q2, q3]\n{ARM}"));
        assert!(err.contains("coordinate `q2` is listed twice"), "{err}");
        assert!(err.contains("unknown coordinate `q3`"), "{err}");
        assert!(
            err.contains("coordinate `q1` is missing from `coordinates`"),
            "{err}"
        );
        let err = load_err(&format!("locked: {{q3: 0}}\n{ARM}"));
        assert!(
            err.contains("locked coordinate `q3` is not a coordinate of any joint"),
            "{err}"
        );
    }

    /// A locked value in error made the name "defined twice" (the joint's coordinate was
    /// claimed again); a force on a locked coordinate, or a locked coordinate in
    /// `coordinates`, was an "unknown coordinate".
    #[test]
    fn a_locked_coordinate_is_said_to_be_locked() {
        let gimbal = "bodies:\n  - {name: a, mass: 1, inertia: [1, 1, 1]}\njoints:\n  - {name: g, kind: gimbal, parent: ground, child: a, coordinates: [a1, c, a3]}\n";
        let err = load_err(&format!("locked: {{c: 1e400}}\n{gimbal}"));
        assert!(
            err.contains("`1e400` is too large for double precision"),
            "{err}"
        );
        assert!(!err.contains("defined twice"), "a cascade: {err}");
        let err = load_err(&format!(
            "locked: {{c: 0.5}}\n{gimbal}forces:\n  - {{coordinate: c, value: 1}}\n"
        ));
        assert!(err.contains("coordinate `c` is locked"), "{err}");
        let err = load_err(&format!(
            "locked: {{c: 0.5}}\ncoordinates: [a3, c, a1]\n{gimbal}"
        ));
        assert!(err.contains("coordinate `c` is locked"), "{err}");
        assert!(!err.contains("unknown coordinate"), "{err}");
    }
}
