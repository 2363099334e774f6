//! Generalized speeds that are not the coordinates' rates: the quaternion base of
//! `soft_capture_2joint_quat` against the Euler-angle base of `soft_capture_2joint` (the
//! same system in other coordinates), its kinematic equations, its regularity at every
//! orientation, and the simulator in (q, u).

use crate::support::Rng;
use kanegen::sim::{run, scenario};
use kanegen_models::{Model, soft_capture_2joint as euler, soft_capture_2joint_quat as quat};

/// The unit quaternion of `Rx(a) Ry(b) Rz(c)`.
fn quaternion(a: f64, b: f64, c: f64) -> [f64; 4] {
    let mul = |p: [f64; 4], r: [f64; 4]| {
        [
            p[0] * r[0] - p[1] * r[1] - p[2] * r[2] - p[3] * r[3],
            p[0] * r[1] + p[1] * r[0] + p[2] * r[3] - p[3] * r[2],
            p[0] * r[2] - p[1] * r[3] + p[2] * r[0] + p[3] * r[1],
            p[0] * r[3] + p[1] * r[2] - p[2] * r[1] + p[3] * r[0],
        ]
    };
    let h = |x: f64| ((x / 2.0).cos(), (x / 2.0).sin());
    let ((ca, sa), (cb, sb), (cc, sc)) = (h(a), h(b), h(c));
    mul(
        mul([ca, sa, 0.0, 0.0], [cb, 0.0, sb, 0.0]),
        [cc, 0.0, 0.0, sc],
    )
}

/// The body angular velocity of X-Y-Z angles `(a, b, c)` at rates `(ȧ, ḃ, ċ)`.
fn body_rate(q: [f64; 3], qd: [f64; 3]) -> [f64; 3] {
    let (b, c) = (q[1], q[2]);
    [
        qd[0] * b.cos() * c.cos() + qd[1] * c.sin(),
        -qd[0] * b.cos() * c.sin() + qd[1] * c.cos(),
        qd[0] * b.sin() + qd[2],
    ]
}

/// The quaternion model's state for an Euler-angle model's: `x0 y0 z0 e1 e2 e3 … e0` and
/// the speeds `x0' y0' z0' wx0 wy0 wz0 …`.
fn quaternion_state(q: &[f64], qd: &[f64]) -> (Vec<f64>, Vec<f64>) {
    let e = quaternion(q[3], q[4], q[5]);
    let mut qq: Vec<f64> = q[..3].to_vec();
    qq.extend(&e[1..]);
    qq.extend(&q[6..]);
    qq.push(e[0]);
    let w = body_rate([q[3], q[4], q[5]], [qd[3], qd[4], qd[5]]);
    let mut u: Vec<f64> = qd[..3].to_vec();
    u.extend(w);
    u.extend(&qd[6..]);
    (qq, u)
}

#[test]
fn the_quaternion_base_has_the_layout_of_the_docs() {
    let m = &quat::MODEL;
    assert_eq!(
        m.coordinates(),
        [
            "x0", "y0", "z0", "e1", "e2", "e3", "ax1", "ay1", "az1", "sz1", "ax2", "ay2", "az2",
            "sz2", "e0"
        ]
    );
    assert_eq!(
        &m.speeds()[..7],
        ["x0", "y0", "z0", "wx0", "wy0", "wz0", "ax1"]
    );
    assert_eq!(m.speeds().len(), euler::MODEL.coordinates().len());
    assert_eq!(quat::QUATERNIONS, [[14, 3, 4, 5]]);
}

/// The same physical state in both models gives the same motion: every shared rate's
/// acceleration, the base's angular acceleration (the rate of `W(q) q̇`), the end point's
/// acceleration, and the energies, to rounding.
#[test]
fn the_quaternion_base_moves_as_the_euler_angle_base() {
    let mut rng = Rng::new(0x7175_6174);
    let (e, qm) = (&euler::MODEL, &quat::MODEL);
    let params = e.default_parameters();
    let (be, bq) = (e.bind(&params), qm.bind(&params));
    let n = e.coordinates().len();
    for case in 0..50 {
        let mut q = rng.vec(n, -0.4, 0.4);
        q[3..6].copy_from_slice(&rng.vec(3, -1.4, 1.4));
        let qd = rng.vec(n, -1.0, 1.0);
        let u = rng.vec(6, -20.0, 20.0);
        let (qq, uq) = quaternion_state(&q, &qd);
        let (mut ae, mut aq) = (vec![0.0; n], vec![0.0; n]);
        be.qdd(0.0, &q, &qd, &u, &mut ae);
        bq.qdd(0.0, &qq, &uq, &u, &mut aq);
        for i in (0..3).chain(6..n) {
            assert!(
                (ae[i] - aq[i]).abs() < 1e-11 * (1.0 + ae[i].abs()),
                "case {case}, {}: {} vs {}",
                e.coordinates()[i],
                ae[i],
                aq[i]
            );
        }
        // ω̇ = d/dt W(q) q̇ by central differences along the Euler model's motion.
        let h = 1e-5;
        let at = |s: f64| {
            let qs: Vec<f64> = (3..6).map(|i| q[i] + s * qd[i]).collect();
            let qds: Vec<f64> = (3..6).map(|i| qd[i] + s * ae[i]).collect();
            body_rate([qs[0], qs[1], qs[2]], [qds[0], qds[1], qds[2]])
        };
        let (wp, wm) = (at(h), at(-h));
        for k in 0..3 {
            let wd = (wp[k] - wm[k]) / (2.0 * h);
            assert!(
                (wd - aq[3 + k]).abs() < 1e-7 * (1.0 + wd.abs()),
                "case {case}: ω̇{k}"
            );
        }
        let (mut pe, mut pq) = (vec![[0.0; 3]; 1], vec![[0.0; 3]; 1]);
        be.point_accelerations(&q, &qd, &ae, &mut pe);
        bq.point_accelerations(&qq, &uq, &aq, &mut pq);
        for k in 0..3 {
            assert!((pe[0][k] - pq[0][k]).abs() < 1e-10 * (1.0 + pe[0][k].abs()));
        }
        let ke = (be.kinetic_energy(&q, &qd), bq.kinetic_energy(&qq, &uq));
        assert!((ke.0 - ke.1).abs() < 1e-12 * ke.0, "case {case}: {ke:?}");
        let pe = (be.potential_energy(&q), bq.potential_energy(&qq));
        assert!(
            (pe.0 - pe.1).abs() < 1e-12 * (1.0 + pe.0.abs()),
            "case {case}: {pe:?}"
        );
    }
}

/// `q̇ = N(q) u` turns the base as `ω` says: `R(q + h q̇) ≈ R(q) (1 + h [ω×])`.
#[test]
fn the_kinematic_equations_turn_the_base_by_its_angular_velocity() {
    let mut rng = Rng::new(11);
    let m = &quat::MODEL;
    let b = m.bind(&m.default_parameters());
    let (nq, nu) = (m.coordinates().len(), m.speeds().len());
    for _ in 0..20 {
        let mut q = rng.vec(nq, -1.0, 1.0);
        b.normalize(&mut q);
        let u = rng.vec(nu, -1.0, 1.0);
        let mut qdot = vec![0.0; nq];
        b.kinematics(&q, &u, &mut qdot);
        let rot = |q: &[f64]| {
            let mut r = vec![[[0.0; 3]; 3]; 3];
            b.body_rotations(q, &mut r);
            r[0]
        };
        let h = 1e-6;
        let step = |s: f64| -> Vec<f64> { q.iter().zip(&qdot).map(|(x, v)| x + s * v).collect() };
        let (rp, rm, r) = (rot(&step(h)), rot(&step(-h)), rot(&q));
        let w = [u[3], u[4], u[5]];
        let wx = [[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]];
        for i in 0..3 {
            for j in 0..3 {
                let rd = (rp[i][j] - rm[i][j]) / (2.0 * h);
                let want: f64 = (0..3).map(|k| r[i][k] * wx[k][j]).sum();
                assert!((rd - want).abs() < 1e-8, "Ṙ[{i}][{j}] {rd} vs {want}");
            }
        }
        // The quaternion's rate is tangent to the unit sphere.
        let e = [q[14], q[3], q[4], q[5]];
        let ed = [qdot[14], qdot[3], qdot[4], qdot[5]];
        assert!(e.iter().zip(&ed).map(|(a, b)| a * b).sum::<f64>().abs() < 1e-15);
    }
}

/// Where the Euler-angle base locks (b0 = ±π/2), the quaternion base is regular: `eval`
/// is finite at every orientation of a grid over the unit sphere of quaternions.
#[test]
fn the_quaternion_base_is_regular_at_every_orientation() {
    use kanegen::eval::{EvalRequest, evaluate};
    let lock = EvalRequest {
        model: "soft_capture_2joint".into(),
        q: [0.0, 0.0, 0.0, 0.3, std::f64::consts::FRAC_PI_2, -0.2]
            .into_iter()
            .chain([0.0; 8])
            .collect(),
        ..Default::default()
    };
    assert!(evaluate(&lock).unwrap_err().contains("gimbal lock"));
    let steps = 8;
    for i in 0..=steps {
        for j in 0..=2 * steps {
            for k in 0..=2 * steps {
                let (a, b, c) = (
                    std::f64::consts::PI * i as f64 / steps as f64 - std::f64::consts::FRAC_PI_2,
                    std::f64::consts::PI * j as f64 / steps as f64,
                    std::f64::consts::PI * k as f64 / steps as f64,
                );
                let e = quaternion(b, a, c);
                let mut q = vec![0.1, -0.2, 0.3, e[1], e[2], e[3]];
                q.extend([0.05; 8]);
                q.push(e[0]);
                let req = EvalRequest {
                    model: "soft_capture_2joint_quat".into(),
                    q,
                    qd: (0..14).map(|n| 0.1 * n as f64 - 0.5).collect(),
                    inputs: vec![("Fx".into(), 5.0), ("Mz".into(), -3.0)],
                    ..Default::default()
                };
                let out = evaluate(&req).unwrap();
                let qdd: Vec<f64> = serde_json::from_value(out["qdd"].clone()).unwrap();
                assert!(qdd.iter().all(|x| x.is_finite()), "{a} {b} {c}");
            }
        }
    }
}

/// The six-dimensional collision study with the quaternion base gives the Euler-angle
/// base's trajectory (RK4, 60 s): every position, rate, angular velocity and the energy.
#[test]
fn the_collision_study_with_the_quaternion_base_matches_the_euler_angles() {
    let load = |path: &str| {
        let src =
            std::fs::read_to_string(format!("{}/{path}", env!("CARGO_MANIFEST_DIR"))).unwrap();
        run::run(&scenario::load(&src, path).unwrap(), &mut |_| {})
    };
    let a = load("scenarios/soft_capture_6d_c1.yaml");
    let b = load("scenarios/soft_capture_6d_c1_quat.yaml");
    assert!(a.error.is_none() && b.error.is_none());
    assert_eq!(a.rows.len(), b.rows.len());
    let col = |t: &run::Trajectory, name: &str| t.names.iter().position(|n| n == name).unwrap();
    for name in [
        "x0", "y0", "z0", "ax1", "sz2", "x0_d", "base.wx", "base.wy", "base.wz", "energy",
    ] {
        let (ia, ib) = (col(&a, name), col(&b, name));
        let scale = a.rows.iter().map(|r| r[ia].abs()).fold(0.0, f64::max);
        let worst = (a.rows.iter().zip(&b.rows))
            .map(|(r, s)| (r[ia] - s[ib]).abs())
            .fold(0.0, f64::max);
        assert!(
            worst < 1e-9 * scale.max(1e-3),
            "{name}: {worst:e} of {scale:e}"
        );
    }
    // The quaternion stays a unit quaternion.
    let e: Vec<usize> = ["e0", "e1", "e2", "e3"]
        .iter()
        .map(|n| col(&b, n))
        .collect();
    for r in &b.rows {
        let norm: f64 = e.iter().map(|&i| r[i] * r[i]).sum();
        assert!((norm - 1.0).abs() < 1e-12);
    }
}

/// `modes` linearizes a model with body speeds in the speeds (`δq = N(q) δθ`): about the
/// same equilibrium at a general orientation, the quaternion base's frequencies and
/// eigenvalues are the Euler-angle base's; at a state with a body speed it refuses.
#[test]
fn modes_of_the_quaternion_base_are_those_of_the_euler_angles() {
    use kanegen::analysis::commands::{Setup, modes_command};
    let (a, b, c) = (0.7, -0.9, 1.3);
    let e = quaternion(a, b, c);
    let modes = |model: &str, at: String| {
        let setup = Setup {
            at: vec![at],
            lock: Some("none".into()),
            ..Setup::default()
        };
        let out = modes_command(model, &setup, false, true).unwrap();
        let v: serde_json::Value = serde_json::from_str(&out).unwrap();
        let pick = |key: &str, field: &str| -> Vec<f64> {
            let mut x: Vec<f64> = (v[key].as_array().unwrap().iter())
                .map(|m| m[field].as_f64().unwrap())
                .collect();
            x.sort_by(f64::total_cmp);
            x
        };
        (pick("undamped", "omega_squared"), pick("damped", "omega_n"))
    };
    let euler = modes("soft_capture_2joint", format!("a0={a},b0={b},c0={c}"));
    let quat = modes(
        "soft_capture_2joint_quat",
        format!("e0={},e1={},e2={},e3={}", e[0], e[1], e[2], e[3]),
    );
    for (x, y) in euler
        .0
        .iter()
        .zip(&quat.0)
        .chain(euler.1.iter().zip(&quat.1))
    {
        assert!(
            (x - y).abs() < 1e-11 * (1.0 + x.abs()),
            "{euler:?}\n{quat:?}"
        );
    }
    assert_eq!(euler.0.len(), 14);
    let setup = Setup {
        at: vec!["wx0=0.1".into()],
        ..Setup::default()
    };
    let err = modes_command("soft_capture_2joint_quat", &setup, false, true).unwrap_err();
    assert!(err.contains("body speed `wx0` is not zero"), "{err}");
}

/// Without damping or loads the quaternion base conserves the energy (dopri5 at tight
/// tolerances) while it tumbles through orientations where the Euler angles lock.
#[test]
fn an_undamped_tumbling_quaternion_base_conserves_its_energy() {
    let src = "model: soft_capture_2joint_quat\nparameters: {c: 0}\n\
               initial: {wx0: 0.6, wy0: -0.4, wz0: 0.9, ax1: 0.2, sz2: 0.05, e0: 0.8, e2: 0.6}\n\
               duration: 20\noutput_step: 0.05\n\
               integrator: {method: dopri5, rtol: 1e-12, atol: 1e-14}\n\
               outputs: [e0, e1, e2, e3, energy]\n";
    let sc = scenario::load(src, "scenarios/tumble.yaml").unwrap();
    let t = run::run(&sc, &mut |_| {});
    assert!(t.error.is_none(), "{:?}", t.error);
    let e0 = t.rows[0][4];
    let drift = t.rows.iter().map(|r| (r[4] - e0).abs()).fold(0.0, f64::max);
    assert!(drift < 1e-9 * e0, "energy {e0} drifts by {drift:e}");
    // It passes through the Euler angles' gimbal lock: |R₁₃| = |sin b| reaches 1.
    let sin_b = |r: &[f64]| 2.0 * (r[1] * r[3] + r[0] * r[2]);
    let most = t.rows.iter().map(|r| sin_b(r).abs()).fold(0.0, f64::max);
    assert!(most > 0.99, "{most}");
    let norm = |r: &[f64]| r[..4].iter().map(|x| x * x).sum::<f64>();
    assert!(t.rows.iter().all(|r| (norm(r) - 1.0).abs() < 1e-12));
}

/// A free joint with the origin's velocity in the child frame as speeds (`velocity`):
/// `soft_capture_2joint_quat` with `velocity: [vx0, vy0, vz0]` moves as the Euler-angle
/// base does, by the symbolic derivation (evaluated numerically) and by the numeric
/// solver: the joints' accelerations, the end point's acceleration and the kinetic
/// energy at random states, with `v = Rᵀ ṙ`.
#[test]
fn body_velocity_speeds_move_as_the_rates_do() {
    use kanegen::generic::Generic;
    use kanegen_frontend::symbolic::Evaluator;
    let path = format!(
        "{}/models/soft_capture_2joint_quat.yaml",
        env!("CARGO_MANIFEST_DIR")
    );
    let src = std::fs::read_to_string(path).unwrap().replace(
        "speeds: [wx0, wy0, wz0]",
        "speeds: [wx0, wy0, wz0]\n    velocity: [vx0, vy0, vz0]",
    );
    let (model, eq) = kanegen_derive::derive_checked(&src, "models/body_velocity.yaml").unwrap();
    assert_eq!(
        &model
            .speeds
            .iter()
            .map(|s| s.name.as_str())
            .collect::<Vec<_>>()[..4],
        ["vx0", "vy0", "vz0", "wx0"]
    );
    let generic = Generic::load(&src, "models/body_velocity.yaml").unwrap();
    let e = &euler::MODEL;
    let params = e.default_parameters();
    let (be, bg) = (e.bind(&params), generic.bind(&params));
    let mut rng = Rng::new(0x0076_656c);
    let n = e.coordinates().len();
    for case in 0..20 {
        let mut q = rng.vec(n, -0.4, 0.4);
        q[3..6].copy_from_slice(&rng.vec(3, -1.4, 1.4));
        let qd = rng.vec(n, -1.0, 1.0);
        let u = rng.vec(6, -20.0, 20.0);
        let (qq, mut uq) = quaternion_state(&q, &qd);
        let mut rot = vec![[[0.0; 3]; 3]; 3];
        be.body_rotations(&q, &mut rot);
        let r = rot[0];
        for k in 0..3 {
            uq[k] = (0..3).map(|i| r[i][k] * qd[i]).sum();
        }
        let mut ae = vec![0.0; n];
        be.qdd(0.0, &q, &qd, &u, &mut ae);
        // The derivation's equations, evaluated.
        let mut v = model.default_symbol_values();
        for (c, &x) in model.coords.iter().zip(&qq) {
            v[c.q.index()] = x;
        }
        for (s, &x) in model.speeds.iter().zip(&uq) {
            v[s.u.index()] = x;
        }
        for ((_, s), &x) in model.inputs.iter().zip(&u) {
            v[s.index()] = x;
        }
        let mut ev = Evaluator::new(&model.arena, &v);
        let mm = nalgebra::DMatrix::from_fn(n, n, |i, j| ev.eval(eq.mass_matrix[i][j]));
        let ff = nalgebra::DVector::from_fn(n, |i, _| ev.eval(eq.forcing[i]));
        let a_sym = mm.cholesky().unwrap().solve(&ff);
        let mut a_gen = vec![0.0; n];
        bg.qdd(0.0, &qq, &uq, &u, &mut a_gen);
        for i in 6..n {
            for (what, a) in [("derivation", a_sym[i]), ("generic", a_gen[i])] {
                assert!(
                    (ae[i] - a).abs() < 1e-10 * (1.0 + ae[i].abs()),
                    "case {case} {what} {}: {} vs {a}",
                    e.coordinates()[i],
                    ae[i]
                );
            }
        }
        let (mut pe, mut pg) = (vec![[0.0; 3]; 1], vec![[0.0; 3]; 1]);
        be.point_accelerations(&q, &qd, &ae, &mut pe);
        bg.point_accelerations(&qq, &uq, &a_gen, &mut pg);
        for k in 0..3 {
            assert!((pe[0][k] - pg[0][k]).abs() < 1e-10 * (1.0 + pe[0][k].abs()));
        }
        let ke = (be.kinetic_energy(&q, &qd), bg.kinetic_energy(&qq, &uq));
        assert!((ke.0 - ke.1).abs() < 1e-12 * ke.0, "case {case}: {ke:?}");
        // The kinematic equations give back the rates of the position.
        let mut qdot = vec![0.0; n + 1];
        bg.kinematics(&qq, &uq, &mut qdot);
        for k in 0..3 {
            assert!((qdot[k] - qd[k]).abs() < 1e-13, "case {case}: ṙ{k}");
        }
    }
}

/// An impulse at the end point changes the speeds of the quaternion base as it changes
/// the Euler-angle base's rates: right after it both move alike (the end point's and
/// the base's velocities, to 1e-12 of the impulse's effect).
#[test]
fn an_impulse_moves_both_bases_alike() {
    let run_of = |model: &str, outputs: &str| {
        let src = format!(
            "model: {model}\nparameters: {{c: 0}}\nevents:\n  - at: 0.1\n    impulse: {{point: end, direction: [0.3, -0.5, 0.8], magnitude: 20}}\n\
             duration: 0.3\noutput_step: 0.05\nintegrator: {{method: dopri5, rtol: 1e-12, atol: 1e-14}}\n\
             outputs: [{outputs}]\n"
        );
        run::run(
            &scenario::load(&src, "scenarios/impulse.yaml").unwrap(),
            &mut |_| {},
        )
    };
    let outs = "end.vx, end.vy, end.vz, base.wx, base.wy, base.wz, x0_d, ax1_d";
    let (a, b) = (
        run_of("soft_capture_2joint", outs),
        run_of("soft_capture_2joint_quat", outs),
    );
    assert!(
        a.error.is_none() && b.error.is_none(),
        "{:?} {:?}",
        a.error,
        b.error
    );
    let moved = a
        .rows
        .last()
        .unwrap()
        .iter()
        .fold(0.0f64, |s, x| s.max(x.abs()));
    assert!(moved > 0.01, "the impulse moved nothing: {moved}");
    for (r, s) in a.rows.iter().zip(&b.rows) {
        for (x, y) in r.iter().zip(s) {
            assert!((x - y).abs() < 1e-10 * moved, "{r:?}\n{s:?}");
        }
    }
}
