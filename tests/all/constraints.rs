//! Nonholonomic constraints: the rolling disk of `models/rolling_disk.yaml` against its
//! closed forms (the reduced mass matrix of a thin disk, the rolling constraints, the
//! energy, the upright stability threshold ω² = g / (3 r)), and bad constraints.

use crate::support::Rng;
use kanegen::sim::{run, scenario};
use kanegen_models::{Model, rolling_disk as disk};

/// The reduced mass matrix in (ψ', θ', φ') of a thin uniform disk rolling on a plane,
/// by hand: the disk turns about its contact point, which the constraints hold at rest;
/// `I_axle = m r²/2`, `I_diam = m r²/4`, and the mass centre at `r` from the contact.
#[test]
fn the_rolling_disk_has_the_mass_matrix_of_a_disk_turning_about_its_contact() {
    let m = &disk::MODEL;
    let b = m.bind(&m.default_parameters());
    let (mass, r) = (1.0, 0.3);
    let mut rng = Rng::new(5);
    for _ in 0..20 {
        let q = rng.vec(5, -1.5, 1.5);
        let mut w = vec![0.0; 9];
        b.mass_matrix(&q, &mut w);
        let (s, c) = q[3].sin_cos();
        let mr2 = mass * r * r;
        // About the vertical: I_diam cos²θ + I_axle sin²θ + m r² sin²θ.
        let want = [
            [mr2 * (c * c / 4.0 + 1.5 * s * s), 0.0, 1.5 * mr2 * s],
            [0.0, 1.25 * mr2, 0.0],
            [1.5 * mr2 * s, 0.0, 1.5 * mr2],
        ];
        for i in 0..3 {
            for j in 0..3 {
                assert!((w[i * 3 + j] - want[i][j]).abs() < 1e-15, "{i}{j}: {w:?}");
            }
        }
    }
}

/// The dependent speeds are the rolling constraints' `x' = r cos ψ φ'`, `y' = r sin ψ φ'`,
/// the kinematic equations carry them, and the constraint forces of a disk at rest
/// upright are zero horizontally.
#[test]
fn the_dependent_speeds_are_the_rolling_constraints() {
    let m = &disk::MODEL;
    assert_eq!(m.speeds(), ["psi", "theta", "phi"]);
    assert_eq!(m.dependent_speeds(), ["x", "y"]);
    let b = m.bind(&m.default_parameters());
    let q = [0.3, -0.2, 0.7, 0.25, 1.1];
    let qd = [0.4, -0.6, 5.0];
    let mut d = [0.0; 2];
    b.dependent_speeds(0.0, &q, &qd, &mut d);
    let r = 0.3;
    assert!((d[0] - r * q[2].cos() * qd[2]).abs() < 1e-15);
    assert!((d[1] - r * q[2].sin() * qd[2]).abs() < 1e-15);
    let mut qdot = [0.0; 5];
    b.kinematics(&q, &qd, &mut qdot);
    assert_eq!(&qdot[..2], &d[..]);
    assert_eq!(&qdot[2..], &qd[..]);
    let mut lambda = [1.0; 2];
    let rest = [0.0; 5];
    b.constraint_forces(0.0, &rest, &[0.0; 3], &[0.0; 3], &[], &mut lambda);
    assert!(lambda.iter().all(|x| x.abs() < 1e-15), "{lambda:?}");
}

/// Rolling is workless: the energy of a disk rolling and turning is constant to 1e-9, its
/// contact point stays on the ground's path `x' = r cos ψ φ'`, and the mass centre's
/// height is `r cos θ`.
#[test]
fn a_rolling_disk_conserves_its_energy() {
    let src = "model: rolling_disk\ninitial: {theta: 0.2, phi_d: 8, psi_d: 0.5}\n\
               duration: 10\noutput_step: 0.01\n\
               integrator: {method: dopri5, rtol: 1e-12, atol: 1e-14}\n\
               outputs: [theta, phi_d, x_d, psi, energy, center.z]\n";
    let sc = scenario::load(src, "scenarios/disk.yaml").unwrap();
    let t = run::run(&sc, &mut |_| {});
    assert!(t.error.is_none(), "{:?}", t.error);
    let e0 = t.rows[0][4];
    let drift = t.rows.iter().map(|r| (r[4] - e0).abs()).fold(0.0, f64::max);
    assert!(drift < 1e-9 * e0, "energy {e0} drifts by {drift:e}");
    for row in &t.rows {
        let (theta, phid, xd, psi, z) = (row[0], row[1], row[2], row[3], row[5]);
        assert!((xd - 0.3 * psi.cos() * phid).abs() < 1e-12);
        assert!((z - 0.3 * theta.cos()).abs() < 1e-12);
    }
}

/// Upright rolling at spin rate ω is stable when ω² > g / (3 r) (the classical result for
/// a thin uniform disk); below it the lean grows at `λ² = (4/5)(g/r − 3 ω²)`, which at
/// ω = 0 is the disk falling over about its contact point. By hand, to first order about
/// upright rolling: the heading's angular momentum about the contact point gives
/// `(m r²/4) ψ'' = −(m r²/2) ω θ'` (the axle's gyroscopic couple less the mass centre's
/// turn), so `ψ' = −2 ω θ`; the lean about the contact line, `(5/4) m r² θ'' =
/// m g r θ + (3/2) m r² ω ψ'` (gravity, and the gyroscopic and centripetal moments of the
/// turn), then gives `θ'' = (4/5)(g/r − 3 ω²) θ`.
#[test]
fn upright_rolling_is_stable_above_the_classical_speed() {
    use kanegen::analysis::commands::{Setup, modes_command};
    let (g, r): (f64, f64) = (9.81, 0.3);
    let critical = (g / (3.0 * r)).sqrt();
    let largest_re = |w: f64| {
        let setup = Setup {
            at: vec![format!("phi_d={w}")],
            lock: Some("none".into()),
            ..Setup::default()
        };
        let out = modes_command("rolling_disk", &setup, false, true).unwrap();
        let v: serde_json::Value = serde_json::from_str(&out).unwrap();
        (v["damped"].as_array().unwrap().iter())
            .map(|e| e["re"].as_f64().unwrap())
            .fold(f64::NEG_INFINITY, f64::max)
    };
    for w in [0.0, 0.5 * critical, 0.99 * critical] {
        let want = (0.8 * (g / r - 3.0 * w * w)).sqrt();
        let got = largest_re(w);
        assert!((got - want).abs() < 1e-6 * want, "ω {w}: {got} vs {want}");
    }
    for w in [1.01 * critical, 2.0 * critical] {
        assert!(largest_re(w).abs() < 1e-6, "ω {w} should be stable");
    }
}

/// `models/rolling_disk.yaml` with `entries` for its `constraints`.
fn disk_with(entries: &str) -> String {
    let base = std::fs::read_to_string(format!(
        "{}/models/rolling_disk.yaml",
        env!("CARGO_MANIFEST_DIR")
    ))
    .unwrap();
    let head = &base[..base.find("constraints:").unwrap()];
    let tail = &base[base.find("points:").unwrap()..];
    format!("{head}constraints:\n{entries}{tail}")
}

/// A constraint that is not linear in the speeds, one without its dependent speed, an
/// unknown speed and a speed made dependent twice are refused, each named.
#[test]
fn bad_constraints_are_refused() {
    let err = |c: &str| match kanegen_frontend::model::load(&disk_with(c), "models/bad.yaml") {
        Ok(_) => panic!("accepted: {c}"),
        Err(e) => e.to_string(),
    };
    let e = err("  - {equation: \"x_d^2 - phi_d\", dependent: x}\n");
    assert!(e.contains("is not linear in the speeds"), "{e}");
    let e = err("  - {equation: \"y_d - phi_d\", dependent: x}\n");
    assert!(
        e.contains("does not contain its dependent speed `x`"),
        "{e}"
    );
    let e = err("  - {equation: \"x_d - phi_d\", dependent: z}\n");
    assert!(e.contains("`z` is not a speed of the model"), "{e}");
    let e = err(
        "  - {equation: \"x_d - phi_d\", dependent: x}\n  - {equation: \"x_d - y_d\", dependent: x}\n",
    );
    assert!(
        e.contains("is the dependent speed of two constraints"),
        "{e}"
    );
}

/// The Chaplygin sleigh (`models/chaplygin_sleigh.yaml`): its equations in the speeds
/// along the blade `v` and the turn rate `ω` are the classical ones, by Newton's laws on
/// the knife edge's lateral force, `m v̇ = m a ω²` and `(I_G + m a²) ω̇ = −m a v ω`, at
/// random states; the energy is constant and the sleigh straightens (ω → 0, v → √(2E/m)).
#[test]
fn the_chaplygin_sleigh_obeys_its_classical_equations() {
    use kanegen_models::chaplygin_sleigh as sleigh;
    let m = &sleigh::MODEL;
    assert_eq!(m.speeds(), ["vx", "wz"]);
    assert_eq!(m.dependent_speeds(), ["vy", "vz", "wx", "wy"]);
    let (mass, a, ig) = (2.0, 0.4, 0.1);
    let b = m.bind(&m.default_parameters());
    let mut rng = Rng::new(17);
    for _ in 0..20 {
        let mut q = rng.vec(6, -2.0, 2.0);
        q[2..5].fill(0.0); // on the plane: z = 0, no roll or pitch
        let u = rng.vec(2, -3.0, 3.0);
        let mut acc = [0.0; 2];
        b.qdd(0.0, &q, &u, &[], &mut acc);
        let (v, w) = (u[0], u[1]);
        assert!((acc[0] - a * w * w).abs() < 1e-13, "{acc:?}");
        assert!((acc[1] + mass * a * v * w / (ig + mass * a * a)).abs() < 1e-13);
    }
    let src = "model: chaplygin_sleigh\ninitial: {vx: 0.5, wz: 2.0}\nduration: 30\n\
               output_step: 0.1\nintegrator: {method: dopri5, rtol: 1e-12, atol: 1e-14}\n\
               outputs: [vx, wz, energy, centre.z]\n";
    let t = run::run(
        &scenario::load(src, "scenarios/sleigh.yaml").unwrap(),
        &mut |_| {},
    );
    assert!(t.error.is_none(), "{:?}", t.error);
    let e0 = t.rows[0][2];
    for r in &t.rows {
        assert!((r[2] - e0).abs() < 1e-10 * e0 && r[3].abs() < 1e-12);
    }
    let last = t.rows.last().unwrap();
    assert!(last[1].abs() < 1e-3, "ω at the end: {}", last[1]);
    assert!(
        (last[0] - (2.0 * e0 / mass).sqrt()).abs() < 1e-3,
        "v at the end: {}",
        last[0]
    );
}

/// The built-in `rolling` constraint gives the rolling disk the equations of its written
/// constraints (numeric solver against the generated model, and the derivation).
#[test]
fn the_built_in_rolling_constraint_equals_the_written_one() {
    use kanegen::generic::Generic;
    let src = disk_with("  - rolling: {body: disk, radius: r, axis: y}\n    dependent: [x, y]\n");
    let g = Generic::load(&src, "models/rolling.yaml").unwrap();
    assert_eq!(g.speeds(), ["psi", "theta", "phi"]);
    let written = &disk::MODEL;
    let params = written.default_parameters();
    let (bw, bg) = (written.bind(&params), g.bind(&params));
    let mut rng = Rng::new(23);
    for _ in 0..20 {
        let q = rng.vec(5, -1.2, 1.2);
        let qd = rng.vec(3, -4.0, 4.0);
        let (mut a1, mut a2) = ([0.0; 3], [0.0; 3]);
        bw.qdd(0.0, &q, &qd, &[], &mut a1);
        bg.qdd(0.0, &q, &qd, &[], &mut a2);
        for k in 0..3 {
            assert!(
                (a1[k] - a2[k]).abs() < 1e-11 * (1.0 + a1[k].abs()),
                "{a1:?} {a2:?}"
            );
        }
        let (mut d1, mut d2) = ([0.0; 2], [0.0; 2]);
        bw.dependent_speeds(0.0, &q, &qd, &mut d1);
        bg.dependent_speeds(0.0, &q, &qd, &mut d2);
        assert!((d1[0] - d2[0]).abs() < 1e-13 && (d1[1] - d2[1]).abs() < 1e-13);
    }
    assert!(kanegen_derive::derive_checked(&src, "models/rolling.yaml").is_ok());
}

/// The four-bar linkage (`models/four_bar.yaml`): its closed loop is assembled by Newton
/// on the configuration constraints (the coupler's and the rocker's tips meet), the
/// crank and rocker angles obey Freudenstein's equation
/// `K1 cos q3 − K2 cos q1 + K3 = cos(q1 − q3)` (`K1 = d/l1`, `K2 = d/l3`,
/// `K3 = (l1² − l2² + l3² + d²)/(2 l1 l3)`), and a swing under gravity keeps its energy
/// (1e-9) and its loop closed (1e-11).
#[test]
fn the_four_bar_obeys_freudenstein_and_keeps_its_loop_closed() {
    use kanegen_models::four_bar as fb;
    let m = &fb::MODEL;
    assert_eq!(m.speeds(), ["q1"]);
    assert_eq!(m.dependent_speeds(), ["q2", "q3"]);
    let b = m.bind(&m.default_parameters());
    let (l1, l2, l3, d): (f64, f64, f64, f64) = (0.4, 1.0, 0.8, 1.1);
    let (k1, k2, k3) = (
        d / l1,
        d / l3,
        (l1 * l1 - l2 * l2 + l3 * l3 + d * d) / (2.0 * l1 * l3),
    );
    // Around a full turn of the crank, each assembly started from the last.
    let mut q = [0.0, 0.3, 1.5];
    for i in 0..48 {
        q[0] = std::f64::consts::TAU * i as f64 / 48.0;
        b.normalize(&mut q);
        let f = k1 * q[2].cos() - k2 * q[0].cos() + k3 - (q[0] - q[2]).cos();
        assert!(f.abs() < 1e-12, "Freudenstein {f:e} at {q:?}");
    }
    let src = "model: four_bar\ninitial: {q1: 0.5, q2: 0.2, q3: 1.5, q1_d: 2.0}\n\
               duration: 10\noutput_step: 0.01\n\
               integrator: {method: dopri5, rtol: 1e-12, atol: 1e-14}\n\
               outputs: [energy, C.x, C_rocker.x, C.y, C_rocker.y]\n";
    let t = run::run(
        &scenario::load(src, "scenarios/four_bar.yaml").unwrap(),
        &mut |_| {},
    );
    assert!(t.error.is_none(), "{:?}", t.error);
    let e0 = t.rows[0][0];
    for r in &t.rows {
        assert!(
            (r[0] - e0).abs() < 1e-9 * e0,
            "energy {} against {e0}",
            r[0]
        );
        assert!(
            (r[1] - r[2]).abs() + (r[3] - r[4]).abs() < 1e-11,
            "the loop opens: {r:?}"
        );
    }
}

/// The eigenvalues of `kanegen_models::bicycle` (the Whipple bicycle with the benchmark
/// parameters) upright and straight at forward speed `v` (rear wheel rate `v / rR`):
/// linearized, reduced to the independent speeds, all modes free.
fn bicycle_eigenvalues(v: f64) -> Vec<(f64, f64)> {
    use kanegen::analysis::linear::{OperatingPoint, linearize, modes};
    let m = &kanegen_models::bicycle::MODEL;
    let b = m.bind(&m.default_parameters());
    let mut q = vec![0.0; m.coordinates().len()];
    b.normalize(&mut q);
    let mut qd = vec![0.0; m.speeds().len()];
    qd[m.speeds().iter().position(|s| *s == "thR").unwrap()] = v / 0.3;
    let at = OperatingPoint {
        t: 0.0,
        q,
        qd,
        u: Vec::new(),
    };
    let lin = linearize(b.as_ref(), &at, &[]).unwrap();
    (modes(&lin).unwrap().damped.iter())
        .map(|e| (e.re, e.im))
        .filter(|e| e.0.abs() + e.1.abs() > 1e-6)
        .collect()
}

/// The benchmark bicycle's published eigenvalues (Meijaard et al. 2007, their table of
/// the linearized equations' roots): at v = 0 the two real pairs ±3.13164324437,
/// ±5.53094371765; at v = 5 m/s the castering −14.0783896927, the capsize −0.322866429
/// and the weave −0.775341882 ± 4.46486771 i. And the self-stable range: the weave
/// becomes stable at 4.2924 m/s, the capsize mode unstable at 6.0243 m/s.
#[test]
fn the_benchmark_bicycle_has_the_published_eigenvalues() {
    let close = |got: &[(f64, f64)], re: f64, im: f64| {
        got.iter().any(|&(a, b)| {
            (a - re).abs() < 1e-6 * (1.0 + re.abs()) && (b - im).abs() < 1e-6 * (1.0 + im.abs())
        })
    };
    let v0 = bicycle_eigenvalues(0.0);
    assert!(
        close(&v0, 3.13164324437, 0.0) && close(&v0, 5.53094371765, 0.0),
        "{v0:?}"
    );
    let v5 = bicycle_eigenvalues(5.0);
    for (re, im) in [
        (-14.0783896927, 0.0),
        (-0.322866429, 0.0),
        (-0.775341882, 4.46486771),
    ] {
        assert!(close(&v5, re, im), "v = 5: {re} {im} not in {v5:?}");
    }
    let stable = |v: f64| bicycle_eigenvalues(v).iter().all(|e| e.0 < 1e-9);
    let edge = |mut lo: f64, mut hi: f64| {
        // lo and hi on opposite sides.
        let s = stable(lo);
        for _ in 0..30 {
            let mid = 0.5 * (lo + hi);
            if stable(mid) == s { lo = mid } else { hi = mid }
        }
        0.5 * (lo + hi)
    };
    let weave = edge(4.0, 5.0);
    let capsize = edge(5.5, 6.5);
    assert!(
        (weave - 4.2924).abs() < 1e-4 && (capsize - 6.0243).abs() < 1e-4,
        "{weave} {capsize}"
    );
}

/// Steady turning of the rolling disk: with the lean `θ0` and the turn rate `Ω` held, the
/// lean equation gives the spin rate `φ' = −(g sin θ0 + (5/4) r cos θ0 sin θ0 Ω²) /
/// ((3/2) r cos θ0 Ω)`; started there the disk keeps its lean (to 1e-9 over 10 s), its
/// turn and spin rates, and its contact point runs on a circle of radius `r φ' / Ω`.
#[test]
fn the_rolling_disk_turns_steadily() {
    let (g, r): (f64, f64) = (9.81, 0.3);
    let (theta, omega) = (0.3f64, 2.0f64);
    let (s, c) = theta.sin_cos();
    let spin = -(g * s + 1.25 * r * c * s * omega * omega) / (1.5 * r * c * omega);
    let src = format!(
        "model: rolling_disk\ninitial: {{theta: {theta}, psi_d: {omega}, phi_d: {spin}}}\n\
         duration: 10\noutput_step: 0.05\n\
         integrator: {{method: dopri5, rtol: 1e-12, atol: 1e-14}}\n\
         outputs: [theta, psi_d, phi_d, x, y]\n"
    );
    let t = run::run(
        &scenario::load(&src, "scenarios/turn.yaml").unwrap(),
        &mut |_| {},
    );
    assert!(t.error.is_none(), "{:?}", t.error);
    let radius = (r * spin / omega).abs();
    // The contact moves at r φ' (cos ψ, sin ψ) with ψ = Ω t from the origin: the circle's
    // centre is (0, r φ' / Ω).
    let (cx, cy) = (0.0, r * spin / omega);
    for row in &t.rows {
        assert!((row[0] - theta).abs() < 1e-9, "lean {}", row[0]);
        assert!((row[1] - omega).abs() < 1e-9 && (row[2] - spin).abs() < 1e-9);
        let d = ((row[3] - cx).powi(2) + (row[4] - cy).powi(2)).sqrt();
        assert!((d - radius).abs() < 1e-6 * radius, "{d} vs {radius}");
    }
}

/// A scenario's formulas see every coordinate's rate, a dependent one too (from the
/// kinematic equations): the rolling disk's `x_d` in a formula is its contact's
/// velocity `r cos(psi) phi_d`; driving a constrained model's coordinate is refused.
#[test]
fn scenario_formulas_see_the_rates_of_a_constrained_model() {
    let src = "model: rolling_disk\ninitial: {theta: 0.2, phi_d: 8, psi_d: 0.5}\n\
               duration: 1\noutput_step: 0.1\n\
               outputs: [x_d, {name: vx, formula: x_d}, {name: spin, formula: 0.3*cos(psi)*phi_d}]\n";
    let t = run::run(
        &scenario::load(src, "scenarios/disk.yaml").unwrap(),
        &mut |_| {},
    );
    assert!(t.error.is_none(), "{:?}", t.error);
    for r in &t.rows {
        assert!(
            (r[0] - r[1]).abs() < 1e-14 && (r[1] - r[2]).abs() < 1e-14,
            "{r:?}"
        );
    }
    let driven = "model: rolling_disk\ndriven: {theta: 0.1*t}\nduration: 1\noutput_step: 0.1\noutputs: [x]\n";
    let err = match scenario::load(driven, "scenarios/driven.yaml") {
        Ok(_) => panic!("a constrained model's coordinate was driven"),
        Err(e) => e.to_string(),
    };
    assert!(
        err.contains("driving its coordinates is not supported"),
        "{err}"
    );
}

/// A solid ball rolling on an incline (the built-in rolling of `shape: sphere`, the
/// ground tilted by turning gravity): its centre accelerates down the slope at
/// `(5/7) g sin α`, whatever its orientation and spin about the normal; the derivation
/// and the numeric solver agree.
#[test]
fn a_ball_rolls_down_an_incline_at_five_sevenths_of_g_sin_alpha() {
    use kanegen::generic::Generic;
    let src = "parameters: {m: 2, r: 0.1, g: 9.81, alpha: 0.3}\n\
               gravity: [g*sin(alpha), 0, -g*cos(alpha)]\n\
               bodies:\n  - {name: ball, mass: m, inertia: [0.4*m*r^2, 0.4*m*r^2, 0.4*m*r^2]}\n\
               joints:\n  - {name: j, kind: free, parent: ground, child: ball, parametrization: quaternion,\n\
               \x20    speeds: [wx, wy, wz], coordinates: [x, y, z, e0, e1, e2, e3]}\n\
               constraints:\n  - rolling: {body: ball, radius: r, shape: sphere}\n    dependent: [x, y]\n\
               \x20 - {name: on_plane, position: \"z - r\", dependent: z}\n\
               points:\n  - {name: centre, body: ball, at: [0, 0, 0]}\n";
    let g = Generic::load(src, "models/ball.yaml").unwrap();
    assert_eq!(g.speeds(), ["wx", "wy", "wz"]);
    let (model, eq) = kanegen_derive::derive_checked(src, "models/ball.yaml").unwrap();
    assert_eq!(eq.mass_matrix.len(), 3);
    let b = g.bind(&g.default_parameters());
    let want = 5.0 / 7.0 * 9.81 * 0.3f64.sin();
    let mut rng = Rng::new(31);
    for _ in 0..10 {
        let mut q = rng.vec(7, -1.0, 1.0);
        b.normalize(&mut q);
        assert!((q[2] - 0.1).abs() < 1e-14, "on the plane: z = {}", q[2]);
        // At rest, then spinning about the normal only (which changes nothing).
        for spin in [0.0, 3.0] {
            let mut qd = [0.0; 3];
            // The normal in the ball's frame: the third row of R_N←ball.
            let mut rot = vec![[[0.0; 3]; 3]; 1];
            b.body_rotations(&q, &mut rot);
            for k in 0..3 {
                qd[k] = spin * rot[0][2][k];
            }
            let mut a = [0.0; 3];
            b.qdd(0.0, &q, &qd, &[], &mut a);
            let mut p = vec![[0.0; 3]; 1];
            b.point_accelerations(&q, &qd, &a, &mut p);
            assert!((p[0][0] - want).abs() < 1e-12, "a_x {} vs {want}", p[0][0]);
            assert!(p[0][1].abs() < 1e-12 && p[0][2].abs() < 1e-12, "{:?}", p[0]);
        }
    }
    // The derivation's equations, evaluated at rest.
    use kanegen_frontend::symbolic::Evaluator;
    let mut q = vec![0.3, -0.2, 0.0, 0.1, 0.5, -0.3, 0.0];
    b.normalize(&mut q);
    let ind = model.independent();
    let mut v = model.default_symbol_values();
    for (c, &x) in model.coords.iter().zip(&q) {
        v[c.q.index()] = x;
    }
    let mut ev = Evaluator::new(&model.arena, &v);
    let mm = nalgebra::DMatrix::from_fn(3, 3, |i, j| ev.eval(eq.mass_matrix[i][j]));
    let ff = nalgebra::DVector::from_fn(3, |i, _| ev.eval(eq.forcing[i]));
    let ud = mm.cholesky().unwrap().solve(&ff);
    for (j, &k) in ind.iter().enumerate() {
        v[model.speeds[k].a.index()] = ud[j];
    }
    let mut ev = Evaluator::new(&model.arena, &v);
    let ax = ev.eval(eq.point_accelerations[0][0]);
    assert!((ax - want).abs() < 1e-12, "derivation: a_x {ax} vs {want}");
}
