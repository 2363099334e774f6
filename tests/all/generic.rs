//! The generic run-time solver against the generated code (every built-in model, so a new
//! file in `models/` is covered with no new test), against the generator's symbolic
//! equations evaluated numerically (models written here that exercise what `models/`
//! does not), against closed forms, and through `kanegen eval --solver generic`.

use std::process::Command;

use kanegen::generic::{GenericModel, Options};
use kanegen_frontend::model::ModelSpec;
use kanegen_frontend::symbolic::Evaluator;
use kanegen_models::MODELS;
use serde_json::Value;

use crate::support::{Rng, rel_diff};

/// Random states and parameter sets per built-in model.
const CASES: usize = 1000;

/// Coordinates that must stay small for the state to be physical: modal coordinates of
/// beams and absorber displacements.
fn small_coordinates(model: &ModelSpec) -> Vec<bool> {
    let mut small = vec![false; model.n_q()];
    for b in &model.beams {
        for &c in &b.coords {
            small[c] = true;
        }
    }
    for a in &model.absorbers {
        small[a.coord] = true;
    }
    small
}

/// A random state: `q` in [-1, 1] ([-0.05, 0.05] for small coordinates), `q̇` in [-1, 1],
/// inputs in [-5, 5], time in [0, 10].
#[allow(clippy::type_complexity, reason = "a test helper's tuple of the state")]
fn random_state(
    rng: &mut Rng,
    small: &[bool],
    n_u: usize,
    n_in: usize,
) -> (f64, Vec<f64>, Vec<f64>, Vec<f64>) {
    let q = small
        .iter()
        .map(|&s| {
            if s {
                rng.uniform(-0.05, 0.05)
            } else {
                rng.uniform(-1.0, 1.0)
            }
        })
        .collect();
    let qd = rng.vec(n_u, -1.0, 1.0);
    let u = rng.vec(n_in, -5.0, 5.0);
    (rng.uniform(0.0, 10.0), q, qd, u)
}

/// Defaults perturbed multiplicatively by factors in [0.8, 1.2].
fn random_params(rng: &mut Rng, defaults: &[f64]) -> Vec<f64> {
    defaults.iter().map(|d| d * rng.uniform(0.8, 1.2)).collect()
}

/// Worst relative differences (M, f, q̈) over the cases.
#[derive(Default, Debug)]
pub struct Worst {
    pub m: f64,
    pub f: f64,
    qdd: f64,
}

impl Worst {
    fn update(&mut self, m: f64, f: f64, qdd: f64) {
        self.m = self.m.max(m);
        self.f = self.f.max(f);
        self.qdd = self.qdd.max(qdd);
    }
}

#[test]
fn generic_agrees_with_generated_code_for_every_built_in_model() {
    for (k, gm) in MODELS.iter().enumerate() {
        let model = kanegen_frontend::model::load(gm.source(), gm.origin()).unwrap();
        // `GenericModel` serves the equations of all speeds: a constrained model's reduced
        // ones are compared through the runtime traits (the test below).
        if !model.constraints.is_empty() {
            continue;
        }
        let names: Vec<&str> = model.params.iter().map(|p| p.name.as_str()).collect();
        assert_eq!(names, gm.parameters(), "{}: parameter order", gm.name());
        let coords: Vec<&str> = model.coords.iter().map(|c| c.name.as_str()).collect();
        assert_eq!(coords, gm.coordinates(), "{}: coordinate order", gm.name());
        let n = model.n_u();
        let small = small_coordinates(&model);
        let defaults = gm.default_parameters();
        let mut rng = Rng::new(0x6e6e_7269_6300 + k as u64);
        let mut worst = Worst::default();
        let (mut m1, mut m2) = (vec![0.0; n * n], vec![0.0; n * n]);
        let (mut f1, mut f2) = (vec![0.0; n], vec![0.0; n]);
        let (mut a1, mut a2) = (vec![0.0; n], vec![0.0; n]);
        for case in 0..CASES {
            let params = random_params(&mut rng, &defaults);
            let (t, mut q, qd, u) = random_state(&mut rng, &small, n, gm.inputs().len());
            let generated = gm.bind(&params);
            generated.normalize(&mut q);
            generated.dynamics(t, &q, &qd, &u, &mut m1, &mut f1);
            generated.qdd(t, &q, &qd, &u, &mut a1);
            let mut generic = GenericModel::new(&model, &params).unwrap();
            generic.mass_matrix_and_forcing(t, &q, &qd, &u, &mut m2, &mut f2);
            generic.qdd(t, &q, &qd, &u, &mut a2);
            let (dm, df, da) = (rel_diff(&m2, &m1), rel_diff(&f2, &f1), rel_diff(&a2, &a1));
            assert!(
                dm < 1e-10 && df < 1e-10 && da < 1e-9,
                "{} case {case}: M {dm:e}, f {df:e}, qdd {da:e}\nq {q:?}\nqd {qd:?}\nparams {params:?}\n\
                 generated qdd {a1:?}\ngeneric qdd {a2:?}",
                gm.name()
            );
            worst.update(dm, df, da);
        }
        println!(
            "{}: worst relative difference over {CASES} cases: M {:.1e}, f {:.1e}, qdd {:.1e}",
            gm.name(),
            worst.m,
            worst.f,
            worst.qdd
        );
    }
}

#[test]
fn generic_beam_feature_points_equal_the_quadrature_points() {
    for gm in MODELS {
        let model = kanegen_frontend::model::load(gm.source(), gm.origin()).unwrap();
        if model.beams.is_empty() {
            continue;
        }
        let n = model.n_u();
        let small = small_coordinates(&model);
        let mut rng = Rng::new(7);
        for _ in 0..20 {
            let params = random_params(&mut rng, &gm.default_parameters());
            let (t, q, qd, u) = random_state(&mut rng, &small, n, gm.inputs().len());
            let mut fast = GenericModel::new(&model, &params).unwrap();
            let mut full = GenericModel::with_options(
                &model,
                &params,
                Options {
                    compress_beams: false,
                },
            )
            .unwrap();
            assert!(fast.n_beam_points() < full.n_beam_points());
            let (mut m1, mut m2) = (vec![0.0; n * n], vec![0.0; n * n]);
            let (mut f1, mut f2) = (vec![0.0; n], vec![0.0; n]);
            fast.mass_matrix_and_forcing(t, &q, &qd, &u, &mut m1, &mut f1);
            full.mass_matrix_and_forcing(t, &q, &qd, &u, &mut m2, &mut f2);
            assert!(rel_diff(&m1, &m2) < 1e-13, "{}", gm.name());
            assert!(rel_diff(&f1, &f2) < 1e-12, "{}", gm.name());
        }
    }
}

/// Beams of every kind on a rotating hub under gravity: three clamped-free modes with
/// foreshortening, two mass-normalized polynomial modes without, point masses at the tip
/// and inside, absorbers along a fixed axis and along the normal (inside and at a tip),
/// a custom joint with a fixed rotation and a skew axis, a spring with a rest value,
/// state-dependent formulas and a load in ground axes.
const FLEXIBLE: &str = "\
description: test model, beams of every kind
parameters:
  m0: 3.0
  I0: 0.4
  l: 1.2
  mb: 0.8
  EI: 12.0
  mt: 0.3
  mm: 0.15
  r1: 0.4
  r2: 0.9
  ma: 0.07
  mn: 0.05
  ka: 20.0
  kn: 15.0
  ca: 0.01
  g: 9.81
  l2: 0.7
  mb2: 0.5
  EI2: 6.0
  d0: 0.3
  kq: 2.0
inputs: [tau]
gravity: [0, -g, 0]
bodies:
  - name: hub
    mass: m0
    com: [0.1, 0.05, 0]
    inertia: [I0, 1.5*I0, 2*I0]
  - name: arm
    beam:
      length: l
      mass: mb
      EI: EI
      axis: x
      deflection: y
      modes: 3
      shapes: clamped_free
      normalization: tip
      coordinates: [w1, w2, w3]
      damping: [0.01, 0.02, 0.03]
    point_masses:
      - {at: l, mass: mt}
      - {at: r1, mass: mm}
  - name: fin
    beam:
      length: l2
      mass: mb2
      EI: EI2
      axis: z
      deflection: x
      modes: 2
      shapes: polynomial
      normalization: mass
      coordinates: [v1, v2]
      foreshortening: false
joints:
  - {name: j0, kind: revolute, parent: ground, child: hub, axis: z, coordinate: q0, spring: kq, rest: 0.1}
  - {name: j1, kind: revolute, parent: hub, child: arm, origin: [d0, 0, 0], axis: z, coordinate: q1}
  - name: j2
    kind: custom
    parent: hub
    child: fin
    origin: [0, d0, 0]
    motions:
      - rotate: {axis: x, angle: 0.3}
      - rotate: {axis: [0, 1, 1], coordinate: q2}
absorbers:
  - {name: a1, body: arm, at: r2, mass: ma, offset: 0.02, direction: y, coordinate: s1, spring: ka, damper: ca}
  - {name: a2, body: arm, at: r1, mass: mn, offset: 0.05, coordinate: s2, spring: kn}
  - {name: a3, body: fin, at: l2, mass: ma, direction: normal, coordinate: s3, spring: kn}
forces:
  - {coordinate: q1, value: tau - 0.3*q1_d*cos(q0) + 0.1*t}
  - {body: hub, at: [0.2, 0, 0], frame: ground, force: [0.5*sin(t), tau, 0], torque: [0, 0, 0.2*q0]}
";

/// Rigid bodies in 3D: a prismatic joint after a fixed rotation, a gimbal with a locked
/// angle, a welded body, a hinge about a skew axis, a full inertia tensor, gravity off the axes, a rigid-body
/// absorber along a skew axis, loads in ground and in another body's axes, formulas of
/// coordinates, rates, inputs and time.
const RIGID: &str = "\
description: test model, rigid bodies in 3D
parameters:
  mc: 2.0
  mp: 0.7
  lp: 0.8
  ma: 0.2
  ka: 30
  ca: 0.3
  th0: 0.4
  g: 9.81
  kx: 5
  h: 0.1
inputs: [F, T]
gravity: [0.5, -g, 0.8]
locked: {b1: 0.2}
bodies:
  - {name: cart, mass: mc, inertia: [0.1, 0.2, 0.25]}
  - name: bob
    mass: mp
    com: [0, -lp/2, 0.05]
    inertia: [[0.05, 0.01, -0.005], [0.01, 0.04, 0.002], [-0.005, 0.002, 0.06]]
  - {name: tip, mass: 0.1, com: [0.02, 0, 0], inertia: [0.001, 0.002, 0.002]}
  - {name: flap, mass: 0.3, com: [0.1, 0.02, 0], inertia: [0.002, 0.01, 0.011]}
joints:
  - {name: rail, kind: prismatic, parent: ground, child: cart, rotation: [{axis: z, angle: th0}], axis: x, coordinate: x, spring: kx, rest: 0.05}
  - {name: swing, kind: gimbal, parent: cart, child: bob, origin: [0, h, 0], coordinates: [a1, b1, c1], damper: 0.05}
  - {name: weld, kind: fixed, parent: bob, child: tip, origin: [0, -lp, 0], rotation: [{axis: y, angle: 0.5}]}
  - {name: hinge, kind: revolute, parent: cart, child: flap, origin: [0.2, 0, 0], axis: [1, 0, 1], coordinate: p, spring: 1.5, rest: -0.2}
absorbers:
  - {name: tmd, body: cart, at: [0, h, 0.1], mass: ma, direction: [0, 1, 1], coordinate: z, spring: ka, damper: ca}
forces:
  - {coordinate: x, value: F - 0.2*x_d^3}
  - {coordinate: a1, value: T*cos(a1) + sin(t)*c1_d}
  - {body: bob, at: [0, -lp, 0], frame: ground, force: [F, 0, 0.3*sin(t)], torque: [0, T, 0]}
  - {body: tip, at: [0.1, 0, 0.05], frame: cart, force: [F*z, 0.2, -0.1], torque: [0.1*a1_d, 0, 0]}
";

/// `M` (row-major) and `f` of the generator's symbolic equations, evaluated numerically.
struct Symbolic {
    model: ModelSpec,
    eq: kanegen_derive::kane::Equations,
}

impl Symbolic {
    fn new(src: &str) -> Symbolic {
        let mut model = kanegen_frontend::model::load(src, "tests/generic.yaml").unwrap();
        let eq = kanegen_derive::kane::derive(&mut model);
        Symbolic { model, eq }
    }

    fn eval(
        &self,
        params: &[f64],
        t: f64,
        q: &[f64],
        qd: &[f64],
        u: &[f64],
    ) -> (Vec<f64>, Vec<f64>) {
        let m = &self.model;
        let mut v = m.default_symbol_values();
        for (p, x) in m.params.iter().zip(params) {
            v[p.sym.index()] = *x;
        }
        m.fill_derived(&mut v);
        for (i, c) in m.coords.iter().enumerate() {
            v[c.q.index()] = q[i];
            v[c.u.index()] = qd[i];
        }
        for (i, (_, s)) in m.inputs.iter().enumerate() {
            v[s.index()] = u[i];
        }
        v[m.time.index()] = t;
        let mut ev = Evaluator::new(&m.arena, &v);
        let mm = self
            .eq
            .mass_matrix
            .iter()
            .flatten()
            .map(|&e| ev.eval(e))
            .collect();
        let f = self.eq.forcing.iter().map(|&e| ev.eval(e)).collect();
        (mm, f)
    }
}

/// The numeric solver against the symbolic equations of the model `src` at 100 random
/// states and parameter sets (1e-11).
pub fn agrees_with_symbolic(src: &str, seed: u64) -> Worst {
    let sym = Symbolic::new(src);
    let model = kanegen_frontend::model::load(src, "tests/generic.yaml").unwrap();
    let n = model.n_u();
    let small = small_coordinates(&model);
    let defaults: Vec<f64> = model.params.iter().map(|p| p.default).collect();
    let mut rng = Rng::new(seed);
    let mut worst = Worst::default();
    for case in 0..100 {
        let params = random_params(&mut rng, &defaults);
        let (t, q, qd, u) = random_state(&mut rng, &small, n, model.inputs.len());
        let (m1, f1) = sym.eval(&params, t, &q, &qd, &u);
        let mut g = GenericModel::new(&model, &params).unwrap();
        let (mut m2, mut f2) = (vec![0.0; n * n], vec![0.0; n]);
        g.mass_matrix_and_forcing(t, &q, &qd, &u, &mut m2, &mut f2);
        let (dm, df) = (rel_diff(&m2, &m1), rel_diff(&f2, &f1));
        assert!(
            dm < 1e-11 && df < 1e-11,
            "case {case}: M {dm:e}, f {df:e}\nsymbolic M {m1:?}\ngeneric M {m2:?}\n\
             symbolic f {f1:?}\ngeneric f {f2:?}"
        );
        worst.update(dm, df, 0.0);
    }
    worst
}

#[test]
fn generic_agrees_with_the_symbolic_equations_of_flexible_models() {
    let m = kanegen_frontend::model::load(FLEXIBLE, "tests/generic.yaml").unwrap();
    let counts = (
        m.beams.len(),
        m.point_masses.len(),
        m.absorbers.len(),
        m.n_q(),
    );
    assert_eq!(
        counts,
        (2, 2, 3, 11),
        "what the test model is meant to exercise"
    );
    let w = agrees_with_symbolic(FLEXIBLE, 11);
    println!("flexible test model: M {:.1e}, f {:.1e}", w.m, w.f);
}

#[test]
fn generic_agrees_with_the_symbolic_equations_of_rigid_3d_models() {
    let m = kanegen_frontend::model::load(RIGID, "tests/generic.yaml").unwrap();
    let coords: Vec<&str> = m.coords.iter().map(|c| c.name.as_str()).collect();
    assert_eq!(coords, ["x", "a1", "c1", "p", "z"], "b1 is locked");
    assert_eq!((m.absorbers.len(), m.loads.len()), (1, 2));
    let w = agrees_with_symbolic(RIGID, 12);
    println!("rigid 3D test model: M {:.1e}, f {:.1e}", w.m, w.f);
}

/// A cart (mass `M`, spring `k` to its rest position) on a rail along x, with a uniform
/// rod (mass `m`, length `l`) pinned to it about z under gravity −y, a dashpot `c` on the
/// pin and a force `F` on the cart.
const CART_PENDULUM: &str = "\
description: cart-pendulum, written by the generic solver's test
parameters:
  M: 2.0
  m: 0.5
  l: 0.8
  g: 9.81
  k: 3.0
  c: 0.1
inputs: [F]
gravity: [0, -g, 0]
bodies:
  - {name: cart, mass: M, inertia: [0.1, 0.1, 0.1]}
  - {name: rod, mass: m, com: [l/2, 0, 0], inertia: [0, m*l^2/12, m*l^2/12]}
joints:
  - {name: rail, kind: prismatic, parent: ground, child: cart, axis: x, coordinate: x, spring: k}
  - {name: pivot, kind: revolute, parent: cart, child: rod, axis: z, coordinate: th, damper: c}
forces:
  - {coordinate: x, value: F}
";

#[test]
fn generic_eval_of_a_yaml_file_matches_the_closed_form() {
    let dir = std::env::temp_dir().join(format!("kanegen-generic-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("cart_pendulum.yaml");
    std::fs::write(&path, CART_PENDULUM).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_kanegen"))
        .args([
            "eval",
            path.to_str().unwrap(),
            "--solver",
            "generic",
            "--t",
            "0.2",
            "--q=0.3,0.7",
            "--qd=-0.4,1.1",
            "--input",
            "F=1.5",
            "--set",
            "k=4",
        ])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["model"], "cart_pendulum");
    assert_eq!(v["solver"], "generic");
    assert_eq!(v["coordinates"], serde_json::json!(["x", "th"]));
    let mm: Vec<Vec<f64>> = serde_json::from_value(v["mass_matrix"].clone()).unwrap();
    let f: Vec<f64> = serde_json::from_value(v["forcing"].clone()).unwrap();
    let a: Vec<f64> = serde_json::from_value(v["qdd"].clone()).unwrap();

    // Lagrange: with the rod's centre at (x + l/2 cos th, l/2 sin th),
    // M = [[M + m, −m l/2 sin th], [−m l/2 sin th, m l²/3]],
    // f = [F − k x + m l/2 cos th th'², −m g l/2 cos th − c th'].
    let (cm, m, l, g, k, c, force) = (2.0, 0.5, 0.8, 9.81, 4.0, 0.1, 1.5);
    let (x, th, xd, thd) = (0.3f64, 0.7f64, -0.4, 1.1f64);
    let h = l / 2.0;
    let want_m = [
        [cm + m, -m * h * th.sin()],
        [-m * h * th.sin(), m * l * l / 3.0],
    ];
    let want_f = [
        force - k * x + m * h * th.cos() * thd * thd,
        -m * g * h * th.cos() - c * thd,
    ];
    let _ = xd;
    for i in 0..2 {
        for j in 0..2 {
            assert!((mm[i][j] - want_m[i][j]).abs() < 1e-14, "M {mm:?}");
        }
        assert!((f[i] - want_f[i]).abs() < 1e-13, "f {f:?} want {want_f:?}");
        let r: f64 = (0..2).map(|j| mm[i][j] * a[j]).sum::<f64>() - f[i];
        assert!(r.abs() < 1e-13, "M qdd != f: {r}");
    }
    // q̈ from the 2×2 closed form.
    let det = want_m[0][0] * want_m[1][1] - want_m[0][1] * want_m[1][0];
    let want_a = [
        (want_m[1][1] * want_f[0] - want_m[0][1] * want_f[1]) / det,
        (want_m[0][0] * want_f[1] - want_m[1][0] * want_f[0]) / det,
    ];
    assert!(rel_diff(&a, &want_a) < 1e-13, "qdd {a:?} want {want_a:?}");

    // The file is not built in: the generated solver refuses it, the generic one reports
    // unknown names clearly.
    let e = Command::new(env!("CARGO_BIN_EXE_kanegen"))
        .args([
            "eval",
            path.to_str().unwrap(),
            "--solver",
            "generic",
            "--set",
            "mass=1",
        ])
        .output()
        .unwrap();
    assert!(!e.status.success());
    let msg = String::from_utf8_lossy(&e.stderr);
    assert!(
        msg.contains("unknown parameter `mass` of model `cart_pendulum`")
            && msg.contains("M, m, l, g, k, c"),
        "{msg}"
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn generic_eval_serves_built_in_models_like_the_generated_solver() {
    use kanegen::eval::{EvalRequest, Solver, evaluate};
    for gm in MODELS {
        let (n, nu) = (gm.coordinates().len(), gm.speeds().len());
        let mut q: Vec<f64> = (0..n).map(|i| 0.01 * (i as f64 + 1.0)).collect();
        if gm.name() == "four_bar" {
            // A closed loop assembles from values near an assembly only.
            q = vec![0.5, 0.2, 1.5];
        }
        let req = EvalRequest {
            model: gm.name().into(),
            t: 0.3,
            q,
            qd: (0..nu).map(|i| 0.02 * (i as f64 - 1.0)).collect(),
            solver: Some(Solver::Generic),
            ..Default::default()
        };
        let generic = evaluate(&req).unwrap();
        let generated = evaluate(&EvalRequest {
            solver: Some(Solver::Generated),
            ..req.clone()
        })
        .unwrap();
        assert_eq!(generic["solver"], "generic");
        assert_eq!(generic["model"], generated["model"]);
        assert_eq!(generic["coordinates"], generated["coordinates"]);
        let a: Vec<f64> = serde_json::from_value(generic["qdd"].clone()).unwrap();
        let b: Vec<f64> = serde_json::from_value(generated["qdd"].clone()).unwrap();
        assert!(rel_diff(&a, &b) < 1e-9, "{}: {a:?} vs {b:?}", gm.name());
    }
}

/// The generic solver through the runtime traits (`Generic` as a `Model`, its bound model
/// as a `BoundModel`) against the generated code, for every built-in model: the names, and
/// every method of `BoundModel` at seeded random states, rates, accelerations, inputs and
/// parameters. The numerical Jacobians and input matrix are compared at 1e-6, the rest at
/// 1e-9 relative.
#[test]
fn generic_bound_model_agrees_with_the_generated_one_for_every_built_in_model() {
    use kanegen::generic::Generic;
    use kanegen_models::Model as _;
    for (k, gm) in MODELS.iter().enumerate() {
        let g = Generic::load(gm.source(), gm.origin()).unwrap();
        let name = gm.name();
        assert_eq!(g.name(), name);
        assert_eq!(g.origin(), gm.origin(), "{name}");
        assert_eq!(g.description(), gm.description(), "{name}");
        assert_eq!(g.source(), gm.source(), "{name}");
        assert_eq!(g.coordinates(), gm.coordinates(), "{name}");
        assert_eq!(g.parameters(), gm.parameters(), "{name}");
        assert_eq!(g.default_parameters(), gm.default_parameters(), "{name}");
        assert_eq!(g.inputs(), gm.inputs(), "{name}");
        assert_eq!(g.points(), gm.points(), "{name}");
        assert_eq!(g.bodies(), gm.bodies(), "{name}");
        assert_eq!((g.solver(), gm.solver()), ("generic", "generated"));
        let small = small_coordinates(g.model());
        assert_eq!(g.speeds(), gm.speeds(), "{name}");
        let (nq, n, ni, np, nb) = (
            g.coordinates().len(),
            g.speeds().len(),
            g.inputs().len(),
            g.points().len(),
            g.bodies().len(),
        );
        let mut rng = Rng::new(0x7472_6169_7400 + k as u64);
        let (mut worst, mut worst_fd) = (0.0f64, 0.0f64);
        for case in 0..10 {
            let params = random_params(&mut rng, &gm.default_parameters());
            let (t, mut q, qd, u) = random_state(&mut rng, &small, n, ni);
            let qdd = rng.vec(n, -1.0, 1.0);
            let (a, b) = (gm.bind(&params), g.bind(&params));
            // Unit quaternions: the kinetic energy is ½ uᵀ M u only for a true rotation.
            a.normalize(&mut q);
            assert_eq!(b.model().name(), name);
            assert_eq!(b.model().solver(), "generic");
            assert!(b.linearization_method().starts_with("numerical"));
            let close = |what: &str, x: &[f64], y: &[f64], tol: f64, worst: &mut f64| {
                let d = rel_diff(x, y);
                assert!(
                    d < tol,
                    "{name} case {case}: {what} differs by {d:e}\ngeneric {x:?}\ngenerated {y:?}"
                );
                *worst = worst.max(d);
            };
            let pair = |len: usize| (vec![0.0; len], vec![0.0; len]);
            let (mut m1, mut m2) = pair(n * n);
            b.mass_matrix(&q, &mut m1);
            a.mass_matrix(&q, &mut m2);
            close("mass matrix", &m1, &m2, 1e-9, &mut worst);
            let (mut f1, mut f2) = pair(n);
            b.forcing(t, &q, &qd, &u, &mut f1);
            a.forcing(t, &q, &qd, &u, &mut f2);
            close("forcing", &f1, &f2, 1e-9, &mut worst);
            let (mut f3, mut m3) = (vec![0.0; n], vec![0.0; n * n]);
            b.dynamics(t, &q, &qd, &u, &mut m3, &mut f3);
            close("dynamics M", &m3, &m2, 1e-9, &mut worst);
            close("dynamics f", &f3, &f2, 1e-9, &mut worst);
            let (mut a1, mut a2) = pair(n);
            b.qdd(t, &q, &qd, &u, &mut a1);
            a.qdd(t, &q, &qd, &u, &mut a2);
            close("qdd", &a1, &a2, 1e-9, &mut worst);
            let energies = |m: &dyn kanegen_models::BoundModel| {
                [m.kinetic_energy(&q, &qd), m.potential_energy(&q)]
            };
            let (e1, e2) = (energies(b.as_ref()), energies(a.as_ref()));
            close("kinetic energy", &e1[..1], &e2[..1], 1e-9, &mut worst);
            close("potential energy", &e1[1..], &e2[1..], 1e-9, &mut worst);
            let flat = |v: &[[f64; 3]]| v.concat();
            let points = || (vec![[0.0; 3]; np], vec![[0.0; 3]; np]);
            let (mut p1, mut p2) = points();
            b.point_positions(&q, &mut p1);
            a.point_positions(&q, &mut p2);
            close("point positions", &flat(&p1), &flat(&p2), 1e-9, &mut worst);
            b.point_velocities(&q, &qd, &mut p1);
            a.point_velocities(&q, &qd, &mut p2);
            close("point velocities", &flat(&p1), &flat(&p2), 1e-9, &mut worst);
            b.point_accelerations(&q, &qd, &qdd, &mut p1);
            a.point_accelerations(&q, &qd, &qdd, &mut p2);
            close(
                "point accelerations",
                &flat(&p1),
                &flat(&p2),
                1e-9,
                &mut worst,
            );
            let (mut r1, mut r2) = (vec![[[0.0; 3]; 3]; nb], vec![[[0.0; 3]; 3]; nb]);
            b.body_rotations(&q, &mut r1);
            a.body_rotations(&q, &mut r2);
            let rows = |r: &[[[f64; 3]; 3]]| r.concat().concat();
            close("body rotations", &rows(&r1), &rows(&r2), 1e-9, &mut worst);
            let (mut w1, mut w2) = (vec![[0.0; 3]; nb], vec![[0.0; 3]; nb]);
            b.body_angular_velocities(&q, &qd, &mut w1);
            a.body_angular_velocities(&q, &qd, &mut w2);
            close(
                "angular velocities",
                &flat(&w1),
                &flat(&w2),
                1e-9,
                &mut worst,
            );
            let (mut f1, mut f2) = pair(n);
            b.coordinate_forces(t, &q, &qd, &u, &mut f1);
            a.coordinate_forces(t, &q, &qd, &u, &mut f2);
            close("coordinate forces", &f1, &f2, 1e-9, &mut worst);
            let (mut b1, mut b2) = pair(n * ni);
            b.input_matrix(t, &q, &qd, &u, &mut b1);
            a.input_matrix(t, &q, &qd, &u, &mut b2);
            close("input matrix", &b1, &b2, 1e-6, &mut worst_fd);
            let (mut v1, mut v2) = pair(nq);
            b.kinematics(&q, &qd, &mut v1);
            a.kinematics(&q, &qd, &mut v2);
            close("kinematics", &v1, &v2, 1e-9, &mut worst);
            let ((mut k1, mut k2), (mut c1, mut c2)) = (pair(n * nq), pair(n * n));
            b.linearization(t, &q, &qd, &qdd, &u, &mut k1, &mut c1);
            a.linearization(t, &q, &qd, &qdd, &u, &mut k2, &mut c2);
            close("stiffness K", &k1, &k2, 1e-6, &mut worst_fd);
            close("damping C", &c1, &c2, 1e-6, &mut worst_fd);
        }
        println!(
            "{name}: worst relative difference through the traits {worst:.1e} \
             (central-difference Jacobians and input matrix {worst_fd:.1e})"
        );
    }
}

/// `kanegen eval --solver generic` of `models/cantilever_tip_mass.yaml` with a parameter
/// `name: 3.0` added as the modal damping, at a moving state (with `--set name=value` if
/// given): the mass matrix, forcing and accelerations.
fn eval_tip_mass_with(dir: &std::path::Path, name: &str, set: Option<f64>) -> [Value; 3] {
    let src = include_str!("../../models/cantilever_tip_mass.yaml")
        .replace("parameters:\n", &format!("parameters:\n  {name}: 3.0\n"))
        .replace(
            "      coordinates: [u1, u2, u3]\n",
            &format!("      coordinates: [u1, u2, u3]\n      damping: {name}\n"),
        );
    assert!(src.contains(&format!("damping: {name}")));
    let path = dir.join(format!("tip_mass_{name}.yaml"));
    std::fs::write(&path, src).unwrap();
    let mut args: Vec<String> = [
        "eval",
        path.to_str().unwrap(),
        "--solver",
        "generic",
        "--q=0.01,-0.002,0.0005",
        "--qd=0.3,-0.5,0.8",
    ]
    .map(str::to_owned)
    .to_vec();
    if let Some(v) = set {
        args.extend(["--set".to_owned(), format!("{name}={v}")]);
    }
    let out = Command::new(env!("CARGO_BIN_EXE_kanegen"))
        .args(&args)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: Value = serde_json::from_slice(&out.stdout).unwrap();
    [
        v["mass_matrix"].clone(),
        v["forcing"].clone(),
        v["qdd"].clone(),
    ]
}

/// A parameter named like a derived constant (`k11`, the beam's first modal stiffness)
/// changes nothing: the numeric solver's results equal those of the same model with the
/// parameter named `c`, at its default and set on the command line, and setting it
/// changes the damping (before the fix, the stiffness overwrote the parameter).
#[test]
fn generic_eval_of_a_parameter_named_like_a_modal_constant() {
    let dir = std::env::temp_dir().join(format!("kanegen-clash-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    for set in [None, Some(0.25)] {
        let clash = eval_tip_mass_with(&dir, "k11", set);
        let reference = eval_tip_mass_with(&dir, "c", set);
        assert_eq!(clash, reference, "--set {set:?}");
    }
    let default = eval_tip_mass_with(&dir, "k11", None);
    let set = eval_tip_mass_with(&dir, "k11", Some(0.25));
    assert_ne!(default[1], set[1], "the parameter acts");
    std::fs::remove_dir_all(&dir).ok();
}
