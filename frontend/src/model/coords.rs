//! The generalized coordinates: collected from the joints (in order of appearance, a
//! compliant joint's in the order written), the beams' modes and the absorbers, ordered by
//! `coordinates` when given, and created as symbols `q`, `q'`, `q''`.

use super::joints::JointSpec;
use super::{Coord, Speed, Spin};
use crate::diagnostics::{ModelError, list};
use crate::schema::Name;
use crate::symbolic::{Expr, ExprArena, Func, Symbol, SymbolKind};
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
        for name in j.spin.iter().flat_map(|s| s.lin.iter().chain(&s.coords)) {
            if b.locked.contains_key(&name.text) {
                b.err(
                    ModelError::new(
                        format!(
                            "coordinate `{}` of a rotation with body speeds cannot be locked",
                            name.text
                        ),
                        Some(name.span.clone()),
                        name.path.clone(),
                    )
                    .label("locked")
                    .help("lock the rotation with Euler-angle rates as speeds (the default), or make the joint `fixed`"),
                );
            } else if b.claim(name, "coordinate") {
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

/// Creates the coordinates' and speeds' symbols (every `q`, then every speed, then every
/// speed's rate) and time; the defaults then cover every symbol. Each coordinate's rate
/// is a speed, except for the rotations of joints with body speeds (`spins`): their three
/// speeds stand where their first coordinate is. Makes the kinematic equations
/// `q̇ = N(q) u` and returns the time symbol.
pub(super) fn create_state_symbols(
    b: &mut Builder,
    coord_names: &[Name],
    joints: &[JointSpec],
) -> Symbol {
    let coord_names = &spin_order(coord_names, joints);
    for (i, n) in coord_names.iter().enumerate() {
        let q = b.arena.symbol(&n.text, SymbolKind::Coord(i));
        b.coords.push(Coord {
            name: n.text.clone(),
            q,
            u: q,
            a: q,
            speed: None,
        });
        b.coord_index.insert(n.text.clone(), i);
    }
    // The speeds in coordinate order; `(joint, speed names)` of each spin.
    let spin_of = |name: &str| {
        joints.iter().find_map(|j| {
            let s = j.spin.as_ref()?;
            (s.lin.iter().chain(&s.coords))
                .any(|c| c.text == name)
                .then_some((j, s))
        })
    };
    let mut spins: Vec<(String, Spin)> = Vec::new();
    for (i, n) in coord_names.iter().enumerate() {
        match spin_of(&n.text) {
            None => {
                b.coords[i].speed = Some(b.speeds.len());
                b.speeds.push(Speed {
                    name: n.text.clone(),
                    u: b.coords[i].q,
                    a: b.coords[i].q,
                    coord: Some(i),
                });
            }
            Some((j, s)) if !spins.iter().any(|(name, _)| *name == j.name.text) => {
                let first = b.speeds.len();
                for sn in s.lin_speeds.iter().chain(&s.speeds) {
                    if b.claim(sn, "speed") {
                        b.speeds.push(Speed {
                            name: sn.text.clone(),
                            u: b.coords[i].q,
                            a: b.coords[i].q,
                            coord: None,
                        });
                    }
                }
                let nl = s.lin_speeds.len();
                if b.speeds.len() != first + 3 + nl {
                    b.speeds.truncate(first);
                    continue;
                }
                let index = |c: &Name| coord_names.iter().position(|o| o.text == c.text);
                let coords = s.coords.iter().filter_map(index).collect();
                let lin: Vec<usize> = s.lin.iter().filter_map(index).collect();
                let r = first + nl;
                let spin = Spin {
                    speeds: [r, r + 1, r + 2],
                    coords,
                    quaternion: s.quaternion,
                    lin: (lin.len() == 3 && nl == 3)
                        .then(|| ([lin[0], lin[1], lin[2]], [first, first + 1, first + 2])),
                };
                spins.push((j.name.text.clone(), spin));
            }
            Some(_) => {}
        }
    }
    for k in 0..b.speeds.len() {
        let name = match b.speeds[k].coord {
            Some(_) => format!("{}'", b.speeds[k].name),
            None => b.speeds[k].name.clone(),
        };
        let u = b.arena.symbol(&name, SymbolKind::Speed(k));
        b.speeds[k].u = u;
        if let Some(c) = b.speeds[k].coord {
            b.coords[c].u = u;
        }
    }
    for k in 0..b.speeds.len() {
        let name = match b.speeds[k].coord {
            Some(_) => format!("{}''", b.speeds[k].name),
            None => format!("{}'", b.speeds[k].name),
        };
        let a = b.arena.symbol(&name, SymbolKind::Accel(k));
        b.speeds[k].a = a;
        if let Some(c) = b.speeds[k].coord {
            b.coords[c].a = a;
        }
    }
    let time = b.arena.symbol("t", SymbolKind::Time);
    // Placeholders for the rates of the spins' coordinates (no equation holds them).
    for i in 0..b.coords.len() {
        if b.coords[i].speed.is_none() {
            let name = b.coords[i].name.clone();
            b.coords[i].u = b.arena.symbol(&format!("{name}'"), SymbolKind::Free);
            b.coords[i].a = b.arena.symbol(&format!("{name}''"), SymbolKind::Free);
        }
    }
    b.spins = spins;
    b.defaults.resize(b.arena.n_symbols(), 0.0);
    time
}

/// The kinematic equations `q̇ = N(q) u` (made once the model is read, so that the
/// nodes they create come after the model's own).
pub(super) fn kinematic_equations(b: &mut Builder) {
    b.kinematics = (0..b.coords.len())
        .map(|i| match b.coords[i].speed {
            Some(k) => b.arena.sym(b.speeds[k].u),
            None => b.arena.zero(),
        })
        .collect();
    let spins = std::mem::take(&mut b.spins);
    for (_, spin) in &spins {
        let q: Vec<Expr> = spin
            .coords
            .iter()
            .map(|&c| b.arena.sym(b.coords[c].q))
            .collect();
        let w: Vec<Expr> = (spin.speeds.iter())
            .map(|&k| b.arena.sym(b.speeds[k].u))
            .collect();
        let rates = rotation_rates(&mut b.arena, &q, &w, spin.quaternion);
        for (&c, r) in spin.coords.iter().zip(rates) {
            b.kinematics[c] = r;
        }
        // Body velocity speeds: (ẋ, ẏ, ż) = R v.
        if let Some((lc, ls)) = spin.lin {
            let r = super::tree::spin_rotation(&mut b.arena, &q, spin.quaternion);
            let v = ls.map(|k| b.arena.sym(b.speeds[k].u));
            let rv = crate::geometry::mat_vec(&mut b.arena, &r, &v);
            for (&c, e) in lc.iter().zip(rv) {
                b.kinematics[c] = e;
            }
        }
        if spin.quaternion && spin.coords.len() == 4 {
            b.quaternions.push([
                spin.coords[0],
                spin.coords[1],
                spin.coords[2],
                spin.coords[3],
            ]);
        }
    }
    b.spins = spins;
}

/// The coordinates in the order of the model: as found or listed, except that the
/// coordinates of a rotation with body speeds stand together where its first one is, and
/// each quaternion's scalar part `e0` comes after all other coordinates. Coordinate `i`
/// and speed `i` then belong together for every `i` below the number of speeds.
fn spin_order(coord_names: &[Name], joints: &[JointSpec]) -> Vec<Name> {
    let mut names: Vec<Name> = Vec::new();
    let mut tail = Vec::new();
    let mut placed: Vec<&str> = Vec::new();
    for n in coord_names {
        let spin = joints.iter().find_map(|j| {
            let s = j.spin.as_ref()?;
            (s.lin.iter().chain(&s.coords))
                .any(|c| c.text == n.text)
                .then_some((j, s))
        });
        let Some((j, s)) = spin else {
            names.push(n.clone());
            continue;
        };
        if placed.contains(&j.name.text.as_str()) {
            continue;
        }
        placed.push(&j.name.text);
        for c in &s.lin {
            if let Some(c) = coord_names.iter().find(|o| o.text == c.text) {
                names.push(c.clone());
            }
        }
        for (k, c) in s.coords.iter().enumerate() {
            let Some(c) = coord_names.iter().find(|o| o.text == c.text) else {
                continue;
            };
            if s.quaternion && k == 0 {
                tail.push(c.clone());
            } else {
                names.push(c.clone());
            }
        }
    }
    names.extend(tail);
    names
}

/// The rates of a rotation's coordinates `q` given its body angular velocity `w`: for
/// X-Y-Z angles `(a, b, c)` (`R = Rx(a) Ry(b) Rz(c)`),
/// `ȧ = (w₁ cos c − w₂ sin c) / cos b`, `ḃ = w₁ sin c + w₂ cos c`, `ċ = w₃ − ȧ sin b`;
/// for a unit quaternion `e = (e0, e1, e2, e3)`, `ė = ½ e ⊗ (0, w)`.
pub(crate) fn rotation_rates(
    a: &mut ExprArena,
    q: &[Expr],
    w: &[Expr],
    quaternion: bool,
) -> Vec<Expr> {
    let half = a.float(0.5);
    if quaternion {
        let (e0, e1, e2, e3) = (q[0], q[1], q[2], q[3]);
        let (w1, w2, w3) = (w[0], w[1], w[2]);
        let comb = |a: &mut ExprArena, terms: &[(f64, Expr, Expr)]| {
            let t: Vec<Expr> = terms
                .iter()
                .map(|&(s, x, y)| {
                    let p = a.mul(x, y);
                    if s < 0.0 { a.neg(p) } else { p }
                })
                .collect();
            let sum = a.add_all(&t);
            a.mul(half, sum)
        };
        return vec![
            comb(a, &[(-1.0, e1, w1), (-1.0, e2, w2), (-1.0, e3, w3)]),
            comb(a, &[(1.0, e0, w1), (1.0, e2, w3), (-1.0, e3, w2)]),
            comb(a, &[(1.0, e0, w2), (1.0, e3, w1), (-1.0, e1, w3)]),
            comb(a, &[(1.0, e0, w3), (1.0, e1, w2), (-1.0, e2, w1)]),
        ];
    }
    let (b, c) = (q[1], q[2]);
    let (sb, cb) = (a.func(Func::Sin, b), a.func(Func::Cos, b));
    let (sc, cc) = (a.func(Func::Sin, c), a.func(Func::Cos, c));
    let w1c = a.mul(w[0], cc);
    let w2s = a.mul(w[1], sc);
    let num = a.sub(w1c, w2s);
    let inv = a.pow(cb, -1);
    let ad = a.mul(num, inv);
    let w1s = a.mul(w[0], sc);
    let w2c = a.mul(w[1], cc);
    let bd = a.add(w1s, w2c);
    let ads = a.mul(ad, sb);
    let cd = a.sub(w[2], ads);
    vec![ad, bd, cd]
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
