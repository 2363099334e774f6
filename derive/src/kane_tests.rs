//! Tests of Kane's pass: small models read from YAML text, their derived equations
//! evaluated at a few states and compared with closed forms derived by hand below (the
//! Lagrangian of each system, written out in the comments), and the kinematic outputs
//! (rotations, angular velocities, point velocities) against the same quantities built
//! directly from the joint conventions of `docs/model-format.md`.
//!
//! The expressions are exact; what separates them from the closed forms is rounding in
//! the evaluation (each comparison is relative to the size of the terms, to [`TOL`]).

use super::{Equations, Inertia, derive};
use kanegen_frontend::model::{self, ModelSpec};
use kanegen_frontend::symbolic::{Expr, ExprArena};

/// Relative tolerance of the comparisons with the hand-derived closed forms. The largest
/// error measured over every comparison of this file is 8.1e-16 (`M12` of the double
/// pendulum: a few units of rounding of a sum of five terms), so 5e-15 is honest: a
/// closed form wrong in any term, or of the wrong sign, misses it by orders of magnitude
/// (checked by breaking each expectation in turn by 1e-9 of one term: the errors were
/// 5e-11 and more, a flipped sign 0.6).
const TOL: f64 = 5e-15;

/// A model read from `src` and its equations.
fn derived(src: &str) -> (ModelSpec, Equations) {
    let mut m = model::load(src, "test.yaml").unwrap_or_else(|e| panic!("{e}"));
    let eq = derive(&mut m);
    (m, eq)
}

/// Symbol values: the parameters at their defaults, the derived constants filled in,
/// the coordinates at `q`, the rates at `qd`, the inputs at `u` (file order), `t = 0`.
fn state(m: &ModelSpec, q: &[f64], qd: &[f64], u: &[f64]) -> Vec<f64> {
    assert_eq!(
        (q.len(), qd.len(), u.len()),
        (m.n_q(), m.n_q(), m.inputs.len())
    );
    let mut v = m.default_symbol_values();
    for (i, c) in m.coords.iter().enumerate() {
        v[c.q.index()] = q[i];
        v[c.u.index()] = qd[i];
    }
    for ((_, s), &x) in m.inputs.iter().zip(u) {
        v[s.index()] = x;
    }
    v
}

/// The default value of parameter `name`.
fn param(m: &ModelSpec, name: &str) -> f64 {
    m.params
        .iter()
        .find(|p| p.name == name)
        .unwrap_or_else(|| panic!("no parameter `{name}`"))
        .default
}

/// Evaluates `e` at the symbol values `v`.
fn ev(m: &ModelSpec, e: Expr, v: &[f64]) -> f64 {
    m.arena.eval(e, v)
}

/// Asserts `|got − want| ≤ TOL · max(|want|, scale)`, naming `what` in the message; the
/// relative error (for the measurements quoted at [`TOL`]).
fn close(got: f64, want: f64, scale: f64, what: &str) -> f64 {
    let err = (got - want).abs() / want.abs().max(scale).max(1e-300);
    assert!(
        err <= TOL,
        "{what}: got {got:.17e}, want {want:.17e} (relative error {err:.2e} > {TOL:.0e})"
    );
    err
}

/// `[x, y, z]` of three expressions at `v`.
fn ev3(m: &ModelSpec, e: &[Expr; 3], v: &[f64]) -> [f64; 3] {
    e.map(|x| ev(m, x, v))
}

/// `a · b`.
fn dot3(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// `a × b`.
fn cross3(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// `A B` of 3×3 matrices.
fn mat3(a: [[f64; 3]; 3], b: [[f64; 3]; 3]) -> [[f64; 3]; 3] {
    let mut c = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            c[i][j] = (0..3).map(|k| a[i][k] * b[k][j]).sum();
        }
    }
    c
}

/// `A v`.
fn mat3_vec(a: [[f64; 3]; 3], v: [f64; 3]) -> [f64; 3] {
    [dot3(a[0], v), dot3(a[1], v), dot3(a[2], v)]
}

/// `Aᵀ`.
fn transpose3(a: [[f64; 3]; 3]) -> [[f64; 3]; 3] {
    let mut t = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            t[i][j] = a[j][i];
        }
    }
    t
}

/// Right-handed rotation by `t` about coordinate axis `k` (0, 1, 2 = x, y, z), child →
/// parent coordinates, as the model format defines it.
fn rot(k: usize, t: f64) -> [[f64; 3]; 3] {
    let (s, c) = t.sin_cos();
    match k {
        0 => [[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]],
        1 => [[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]],
        _ => [[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]],
    }
}

/// A pendulum of one rigid body on a revolute joint, gravity along +x.
const SINGLE_PENDULUM: &str = "
parameters: {m: 1.7, lc: 0.4, Izz: 0.05, g: 9.81}
gravity: [g, 0, 0]
bodies:
  - {name: bob, mass: m, com: [lc, 0, 0], inertia: [0.03, 0.04, Izz]}
joints:
  - {name: pin, kind: revolute, parent: ground, child: bob, axis: z, coordinate: q}
";

/// Single pendulum about z, gravity `g` along +x (so `q` is the angle from the downward
/// vertical). The centre of mass is at `r = lc (cos q, sin q, 0)`, so
/// `T = ½ (m lc² + Izz) q̇²` and `V = −m g⃗·r = −m g lc cos q`. Lagrange:
/// `(m lc² + Izz) q̈ = −∂V/∂q = −m g lc sin q`, with no velocity term (one rotation
/// about a fixed axis).
#[test]
fn single_pendulum_matches_its_lagrangian() {
    let (m, eq) = derived(SINGLE_PENDULUM);
    let (mass, lc, izz, g) = (
        param(&m, "m"),
        param(&m, "lc"),
        param(&m, "Izz"),
        param(&m, "g"),
    );
    assert_eq!(m.n_q(), 1);
    for (q, qd) in [(0.3, 0.0), (-2.1, 1.7), (2.9, -4.0)] {
        let v = state(&m, &[q], &[qd], &[]);
        let w = mass * lc * lc + izz;
        close(ev(&m, eq.mass_matrix[0][0], &v), w, 0.0, "M");
        let f = -mass * g * lc * f64::sin(q);
        close(ev(&m, eq.forcing[0], &v), f, mass * g * lc, "f");
        close(ev(&m, eq.kinetic_energy, &v), 0.5 * w * qd * qd, w, "T");
        let pe = -mass * g * lc * q.cos();
        close(ev(&m, eq.potential_energy, &v), pe, mass * g * lc, "V");
    }
}

/// Two rigid links on revolute joints about z, gravity along −y, torques at both joints
/// and a point on link 2.
const DOUBLE_PENDULUM: &str = "
parameters: {m1: 1.3, l1: 0.9, c1: 0.35, I1: 0.07, m2: 0.8, c2: 0.45, I2: 0.05, g: 9.81}
inputs: [tau1, tau2]
gravity: [0, -g, 0]
bodies:
  - {name: link1, mass: m1, com: [c1, 0, 0], inertia: [0.01, I1, I1]}
  - {name: link2, mass: m2, com: [c2, 0, 0], inertia: [0.01, I2, I2]}
joints:
  - {name: shoulder, kind: revolute, parent: ground, child: link1, axis: z, coordinate: q1}
  - {name: elbow, kind: revolute, parent: link1, child: link2, origin: [l1, 0, 0], axis: z, coordinate: q2}
forces:
  - {coordinate: q1, value: tau1}
  - {coordinate: q2, value: tau2}
points:
  - {name: tip, body: link2, at: [1.1, 0, 0]}
";

/// The states of the double-pendulum tests: `(q, q̇, τ)`.
const DP_STATES: [([f64; 2], [f64; 2], [f64; 2]); 2] = [
    ([0.4, -1.2], [0.7, 2.3], [0.5, -0.25]),
    ([-2.6, 2.2], [-1.9, 0.6], [0.0, 1.5]),
];

/// Double pendulum, gravity along −y, `q1` from the x axis, `q2` relative to link 1;
/// centres of mass `c1`, `c2` along the links, central inertias `I1`, `I2` about z. With
/// `S1 = sin q1`, `C12 = cos(q1 + q2)` etc.:
/// `r1 = c1 (C1, S1)`, `r2 = l1 (C1, S1) + c2 (C12, S12)`, and
/// `T = ½ M11 q̇1² + M12 q̇1 q̇2 + ½ M22 q̇2²` with
/// `M11 = I1 + m1 c1² + I2 + m2 (l1² + c2² + 2 l1 c2 C2)`,
/// `M12 = I2 + m2 (c2² + l1 c2 C2)`, `M22 = I2 + m2 c2²`;
/// `V = g (m1 c1 S1 + m2 (l1 S1 + c2 S12))`. With `h = m2 l1 c2 S2`,
/// `∂M11/∂q2 = −2h`, `∂M12/∂q2 = −h`, so Lagrange's equations `d/dt ∂T/∂q̇ − ∂T/∂q =
/// −∂V/∂q + τ` give `M q̈ = f` with
/// `f1 = h (2 q̇1 q̇2 + q̇2²) − g (m1 c1 C1 + m2 (l1 C1 + c2 C12)) + τ1`,
/// `f2 = −h q̇1² − g m2 c2 C12 + τ2`.
#[test]
fn double_pendulum_matches_its_lagrangian() {
    let (m, eq) = derived(DOUBLE_PENDULUM);
    let p = |n: &str| param(&m, n);
    let (m1, l1, c1, i1) = (p("m1"), p("l1"), p("c1"), p("I1"));
    let (m2, c2, i2, g) = (p("m2"), p("c2"), p("I2"), p("g"));
    let mut worst: f64 = 0.0;
    for (q, qd, tau) in DP_STATES {
        let v = state(&m, &q, &qd, &tau);
        let (s1, c1q) = q[0].sin_cos();
        let (s2, c2q) = q[1].sin_cos();
        let (s12, c12) = (q[0] + q[1]).sin_cos();
        let m11 = i1 + m1 * c1 * c1 + i2 + m2 * (l1 * l1 + c2 * c2 + 2.0 * l1 * c2 * c2q);
        let m12 = i2 + m2 * (c2 * c2 + l1 * c2 * c2q);
        let m22 = i2 + m2 * c2 * c2;
        let mm = &eq.mass_matrix;
        worst = worst.max(close(ev(&m, mm[0][0], &v), m11, 0.0, "M11"));
        worst = worst.max(close(ev(&m, mm[0][1], &v), m12, 0.0, "M12"));
        worst = worst.max(close(ev(&m, mm[1][0], &v), m12, 0.0, "M21"));
        worst = worst.max(close(ev(&m, mm[1][1], &v), m22, 0.0, "M22"));
        let h = m2 * l1 * c2 * s2;
        let f1 = h * (2.0 * qd[0] * qd[1] + qd[1] * qd[1])
            - g * (m1 * c1 * c1q + m2 * (l1 * c1q + c2 * c12))
            + tau[0];
        let f2 = -h * qd[0] * qd[0] - g * m2 * c2 * c12 + tau[1];
        // The scale of the forcing: its gravity and velocity-product terms.
        let scale = g * (m1 + m2) * l1 + m2 * l1 * c2 * (qd[0].abs() + qd[1].abs()).powi(2);
        worst = worst.max(close(ev(&m, eq.forcing[0], &v), f1, scale, "f1"));
        worst = worst.max(close(ev(&m, eq.forcing[1], &v), f2, scale, "f2"));
        let t = 0.5 * m11 * qd[0] * qd[0] + m12 * qd[0] * qd[1] + 0.5 * m22 * qd[1] * qd[1];
        worst = worst.max(close(ev(&m, eq.kinetic_energy, &v), t, 0.0, "T"));
        let pe = g * (m1 * c1 * s1 + m2 * (l1 * s1 + c2 * s12));
        worst = worst.max(close(ev(&m, eq.potential_energy, &v), pe, scale, "V"));
    }
    eprintln!("double pendulum: largest relative error {worst:.2e}");
}

/// The partial velocities of the double pendulum's tip (at `a = 1.1` along link 2):
/// `r = l1 (C1, S1) + a (C12, S12)`, so `∂v/∂q̇2 = a (−S12, C12)`, perpendicular to link
/// 2 whose direction is `(C12, S12)`, of length `a`; and `∂v/∂q̇1 = ẑ × r`. The partial
/// velocities are read off the point velocity the pass derives, by differentiating it
/// with respect to the rates.
#[test]
fn double_pendulum_tip_partial_velocities() {
    let (mut m, eq) = derived(DOUBLE_PENDULUM);
    let (l1, at) = (param(&m, "l1"), 1.1);
    let (u1, u2) = (m.coords[0].u, m.coords[1].u);
    let vel = eq.point_velocities[0];
    let a: &mut ExprArena = &mut m.arena;
    let d1 = vel.map(|e| a.diff(e, u1));
    let d2 = vel.map(|e| a.diff(e, u2));
    for (q, qd, tau) in DP_STATES {
        let v = state(&m, &q, &qd, &tau);
        let (s1, c1) = q[0].sin_cos();
        let (s12, c12) = (q[0] + q[1]).sin_cos();
        let r = [l1 * c1 + at * c12, l1 * s1 + at * s12, 0.0];
        let pos = ev3(&m, &eq.point_positions[0], &v);
        for k in 0..3 {
            close(pos[k], r[k], at, "tip position");
        }
        let p2 = ev3(&m, &d2, &v);
        let link2 = [c12, s12, 0.0];
        close(dot3(p2, link2), 0.0, at, "∂v/∂q̇2 · link 2");
        close(dot3(p2, p2).sqrt(), at, 0.0, "|∂v/∂q̇2|");
        let want2 = [-at * s12, at * c12, 0.0];
        let want1 = cross3([0.0, 0.0, 1.0], r);
        let p1 = ev3(&m, &d1, &v);
        for k in 0..3 {
            close(p2[k], want2[k], at, "∂v/∂q̇2");
            close(p1[k], want1[k], l1 + at, "∂v/∂q̇1");
        }
        // The velocity is linear in the rates: v = Σ ∂v/∂q̇_r q̇_r.
        let vt = ev3(&m, &vel, &v);
        for k in 0..3 {
            let lin = p1[k] * qd[0] + p2[k] * qd[1];
            close(vt[k], lin, (l1 + at) * (qd[0].abs() + qd[1].abs()), "v");
        }
    }
}

/// A cart on a prismatic joint with spring, dashpot and a load in ground axes.
const PRISMATIC: &str = "
parameters: {m: 2.5, k: 40.0, c: 1.5, x0: 0.2, g: 9.81}
inputs: [F]
gravity: [0, -g, 0]
bodies:
  - {name: cart, mass: m, com: [0.1, 0.3, 0], inertia: [0.1, 0.2, 0.3]}
joints:
  - {name: rail, kind: prismatic, parent: ground, child: cart, axis: x, coordinate: x,
     spring: k, damper: c, rest: x0}
forces:
  - {body: cart, frame: ground, force: [F, 7.0, 0]}
";

/// A cart on a rail along x: spring `k` with rest `x0`, dashpot `c`, a load `(F, 7, 0)`
/// in ground axes and gravity along −y. The cart translates only, so `T = ½ m ẋ²`
/// (`M = m`); the partial velocity of every point is `x̂`, so of the load only `F` works
/// and gravity none: `f = −k (x − x0) − c ẋ + F`. `V = ½ k (x − x0)² + m g y_c` with
/// `y_c = 0.3` the height of the centre of mass.
#[test]
fn prismatic_joint_with_spring_damper_and_load() {
    let (m, eq) = derived(PRISMATIC);
    let p = |n: &str| param(&m, n);
    let (mass, k, c, x0, g) = (p("m"), p("k"), p("c"), p("x0"), p("g"));
    for (x, xd, f) in [(0.0, 0.0, 0.0), (0.7, -1.3, 2.5), (-0.4, 3.1, -8.0)] {
        let v = state(&m, &[x], &[xd], &[f]);
        close(ev(&m, eq.mass_matrix[0][0], &v), mass, 0.0, "M");
        let want = -k * (x - x0) - c * xd + f;
        close(ev(&m, eq.forcing[0], &v), want, k, "f");
        close(
            ev(&m, eq.kinetic_energy, &v),
            0.5 * mass * xd * xd,
            mass,
            "T",
        );
        let pe = 0.5 * k * (x - x0).powi(2) + mass * g * 0.3;
        close(ev(&m, eq.potential_energy, &v), pe, k, "V");
    }
}

/// A rigid body with a full inertia tensor on a free joint, a point at its centre of mass.
const FREE_BODY: &str = "
parameters: {m: 3.2, Ixy: -0.3, cx: 0.2}
bodies:
  - name: box
    mass: m
    com: [cx, -0.1, 0.25]
    inertia: [[2.0, Ixy, 0.2], [Ixy, 1.5, 0.1], [0.2, 0.1, 1.8]]
joints:
  - {name: float, kind: free, parent: ground, child: box, coordinates: [x, y, z, a, b, c]}
points:
  - {name: com, body: box, at: [cx, -0.1, 0.25]}
";

/// The full inertia tensor of [`FREE_BODY`] (central, body axes).
const FREE_INERTIA: [[f64; 3]; 3] = [[2.0, -0.3, 0.2], [-0.3, 1.5, 0.1], [0.2, 0.1, 1.8]];

/// A free body with a full 3×3 central inertia and an offset centre of mass. By the model
/// format, `R = Rx(a) Ry(b) Rz(c)` (body-fixed X-Y-Z), so the body-axes angular velocity
/// is `ω_B = Rzᵀ Ryᵀ (ȧ, 0, 0) + Rzᵀ (0, ḃ, 0) + (0, 0, ċ)`, `ω_N = R ω_B`, and the
/// centre of mass moves with `v = (ẋ, ẏ, ż) + ω_N × R c`. Then
/// `T = ½ m |v|² + ½ ω_Bᵀ I ω_B`; Kane's mass matrix must give the same `½ q̇ᵀ M q̇`, be
/// symmetric and positive definite. The rotation, angular velocity and point velocity the
/// pass emits are compared with `R`, `ω_N` and `v` as well.
#[test]
fn free_body_with_full_inertia_energy_and_kinematics() {
    let (m, eq) = derived(FREE_BODY);
    let (mass, com) = (param(&m, "m"), [param(&m, "cx"), -0.1, 0.25]);
    assert_eq!(m.n_q(), 6);
    let states = [
        (
            [0.1, -0.4, 0.3, 0.5, -0.7, 1.1],
            [0.3, 0.8, -0.5, 1.2, -0.6, 0.9],
        ),
        (
            [-1.0, 2.0, 0.5, -2.3, 1.2, -0.4],
            [-1.1, 0.2, 0.7, -0.3, 2.1, -1.7],
        ),
    ];
    let mut worst: f64 = 0.0;
    for (q, qd) in states {
        let v = state(&m, &q, &qd, &[]);
        let mm: Vec<Vec<f64>> = eq
            .mass_matrix
            .iter()
            .map(|row| row.iter().map(|&e| ev(&m, e, &v)).collect())
            .collect();
        for (i, row) in mm.iter().enumerate() {
            for (j, &x) in row.iter().enumerate() {
                assert_eq!(x, mm[j][i], "M symmetric at ({i}, {j})");
            }
        }
        assert!(cholesky_ok(&mm), "M positive definite at q = {q:?}: {mm:?}");
        let (rx, ry, rz) = (rot(0, q[3]), rot(1, q[4]), rot(2, q[5]));
        let r = mat3(mat3(rx, ry), rz);
        let rzt = transpose3(rz);
        let wa = mat3_vec(mat3(rzt, transpose3(ry)), [qd[3], 0.0, 0.0]);
        let wb = mat3_vec(rzt, [0.0, qd[4], 0.0]);
        let w_body = [wa[0] + wb[0], wa[1] + wb[1], wa[2] + wb[2] + qd[5]];
        let w_n = mat3_vec(r, w_body);
        let rc = mat3_vec(r, com);
        let wxr = cross3(w_n, rc);
        let vc = [qd[0] + wxr[0], qd[1] + wxr[1], qd[2] + wxr[2]];
        let t = 0.5 * mass * dot3(vc, vc) + 0.5 * dot3(w_body, mat3_vec(FREE_INERTIA, w_body));
        let qmq: f64 = (0..6)
            .map(|i| (0..6).map(|j| qd[i] * mm[i][j] * qd[j]).sum::<f64>())
            .sum();
        worst = worst.max(close(0.5 * qmq, t, 0.0, "½ q̇ᵀ M q̇"));
        worst = worst.max(close(ev(&m, eq.kinetic_energy, &v), t, 0.0, "T"));
        let got_r = eq.body_rotations[0].map(|row| ev3(&m, &row, &v));
        let got_w = ev3(&m, &eq.body_angular_velocities[0], &v);
        let got_v = ev3(&m, &eq.point_velocities[0], &v);
        let speed: f64 = qd.iter().map(|x| x.abs()).sum();
        for i in 0..3 {
            for j in 0..3 {
                worst = worst.max(close(got_r[i][j], r[i][j], 1.0, "R"));
            }
            worst = worst.max(close(got_w[i], w_n[i], speed, "ω"));
            worst = worst.max(close(got_v[i], vc[i], speed, "v"));
        }
    }
    eprintln!("free body: largest relative error {worst:.2e}");
}

/// Whether the symmetric matrix `a` has a Cholesky factor (all pivots positive).
fn cholesky_ok(a: &[Vec<f64>]) -> bool {
    let n = a.len();
    let mut l = vec![vec![0.0; n]; n];
    for j in 0..n {
        let d = a[j][j] - (0..j).map(|k| l[j][k] * l[j][k]).sum::<f64>();
        if d <= 0.0 {
            return false;
        }
        l[j][j] = d.sqrt();
        for i in j + 1..n {
            let s = a[i][j] - (0..j).map(|k| l[i][k] * l[j][k]).sum::<f64>();
            l[i][j] = s / l[j][j];
        }
    }
    true
}

/// The check of [`cholesky_ok`] can fail: an indefinite matrix has no factor.
#[test]
fn cholesky_check_refuses_an_indefinite_matrix() {
    assert!(cholesky_ok(&[vec![2.0, 1.0], vec![1.0, 2.0]]));
    assert!(!cholesky_ok(&[vec![1.0, 2.0], vec![2.0, 1.0]]));
}

/// `Inertia::to_parent` is the parallel-axis theorem with a rotation: a particle of mass
/// `m` at `p` in the child frame has `h = m p`, `I = m (|p|² 1 − p pᵀ)` about the child
/// origin; carried to the parent by rotation `R` and offset `d`, it must be the particle
/// at `R p + d`, and the sum of two carried particles that of the two.
#[test]
fn inertia_to_parent_is_the_parallel_axis_theorem() {
    let mut a = ExprArena::new();
    let particle = |a: &mut ExprArena, mass: f64, p: [f64; 3]| {
        let pp = dot3(p, p);
        let mut i = [[a.zero(); 3]; 3];
        for r in 0..3 {
            for c in 0..3 {
                let delta = if r == c { pp } else { 0.0 };
                i[r][c] = a.float(mass * (delta - p[r] * p[c]));
            }
        }
        Inertia {
            m: a.float(mass),
            h: p.map(|x| a.float(mass * x)),
            i,
        }
    };
    let rn = mat3(rot(0, 0.7), mat3(rot(1, -1.3), rot(2, 0.4)));
    let dn = [0.3, -1.2, 0.8];
    let rot_e = rn.map(|row| row.map(|x| a.float(x)));
    let d_e = dn.map(|x| a.float(x));
    let (p1, p2) = ([0.5, 0.2, -0.9], [-0.4, 1.1, 0.3]);
    let (m1, m2) = (1.7, 0.6);
    let one = particle(&mut a, m1, p1).to_parent(&mut a, &rot_e, &d_e);
    let two = particle(&mut a, m2, p2).to_parent(&mut a, &rot_e, &d_e);
    let both = one.add(&mut a, &two);
    let at = |p: [f64; 3]| {
        let rp = mat3_vec(rn, p);
        [rp[0] + dn[0], rp[1] + dn[1], rp[2] + dn[2]]
    };
    let (q1, q2) = (at(p1), at(p2));
    let want = |mp: &[(f64, [f64; 3])], r: usize, c: usize| -> f64 {
        mp.iter()
            .map(|&(m, p)| m * (if r == c { dot3(p, p) } else { 0.0 } - p[r] * p[c]))
            .sum()
    };
    let parts = [(m1, q1), (m2, q2)];
    close(a.eval(both.m, &[]), m1 + m2, 0.0, "mass");
    for r in 0..3 {
        close(a.eval(both.h[r], &[]), m1 * q1[r] + m2 * q2[r], 1.0, "h");
        for c in 0..3 {
            close(a.eval(both.i[r][c], &[]), want(&parts, r, c), 1.0, "I");
        }
    }
}

/// A one-mode cantilever under gravity along its deflection, with a generalized force
/// on its modal coordinate; `coord` names the coordinate and `force` the parameter of
/// the force.
fn named_cantilever(coord: &str, force: &str) -> String {
    format!(
        "
parameters: {{l: 1.2, rho: 0.6, EI: 4.0, g: 9.81, {force}: 0.5}}
gravity: [0, -g, 0]
bodies:
  - name: arm
    beam: {{length: l, mass_per_length: rho, EI: EI, coordinates: [{coord}]}}
joints:
  - {{name: clamp, kind: fixed, parent: ground, child: arm}}
forces:
  - {{coordinate: {coord}, value: {force}}}
"
    )
}

/// The generator's modal constants `B2 = ∫ρφ²dx` (in `M`) and `B4 = ∫ρφ dx` (in the
/// weight's generalized force `−g B4`) keep their meaning when a coordinate is named `B2`
/// and a parameter `B4`: the equations equal those of the same model with the names
/// `u1` and `F`, at every state; the constants are renamed `B2[2]` and `B4[2]`.
#[test]
fn modal_constants_do_not_take_the_names_of_coordinates_or_parameters() {
    let (m, eq) = derived(&named_cantilever("B2", "B4"));
    let (r, req) = derived(&named_cantilever("u1", "F"));
    let names: Vec<&str> = m.derived.iter().map(|d| d.name.as_str()).collect();
    assert!(
        names.contains(&"B2[2]") && names.contains(&"B4[2]"),
        "{names:?}"
    );
    for (q, qd) in [(0.0, 0.0), (0.3, -1.2), (-0.05, 4.0)] {
        let (v, rv) = (state(&m, &[q], &[qd], &[]), state(&r, &[q], &[qd], &[]));
        let got = [eq.mass_matrix[0][0], eq.forcing[0], eq.potential_energy];
        let want = [req.mass_matrix[0][0], req.forcing[0], req.potential_energy];
        for (g, w) in got.iter().zip(&want) {
            assert_eq!(ev(&m, *g, &v), ev(&r, *w, &rv), "at q = {q}, q̇ = {qd}");
        }
    }
}
