//! `kanegen derive --partials`: the partial velocities and partial angular velocities
//! against the double pendulum's closed form, their sums against the velocities of every
//! shipped model, and the command's text, LaTeX and JSON.

use crate::support::{Rng, json_of, kanegen, stderr};
use kanegen_derive::partials::{self, Partials};
use kanegen_frontend::geometry::Vec3;
use kanegen_frontend::model::ModelSpec;
use kanegen_frontend::symbolic::Evaluator;

/// Reads and derives a shipped model, with its partials.
fn derived(file: &str) -> (ModelSpec, kanegen_derive::kane::Equations, Partials) {
    let path = format!("models/{file}");
    let src = std::fs::read_to_string(&path).unwrap();
    let (mut m, eq) = kanegen_derive::derive_checked(&src, &path).unwrap();
    let p = partials::partials(&mut m, &eq);
    (m, eq, p)
}

/// The symbol values of a state: the defaults with `params` set by name, the coordinates
/// `q` and the speeds `u`.
fn values(m: &ModelSpec, params: &[(&str, f64)], q: &[f64], u: &[f64]) -> Vec<f64> {
    let mut v = m.default_symbol_values();
    for (name, x) in params {
        let p = m.params.iter().find(|p| p.name == *name).unwrap();
        v[p.sym.index()] = *x;
    }
    m.fill_derived(&mut v);
    for (c, &x) in m.coords.iter().zip(q) {
        v[c.q.index()] = x;
    }
    // The independent speeds (a constrained model's equations hold no other).
    for (k, &x) in m.independent().into_iter().zip(u) {
        v[m.speeds[k].u.index()] = x;
    }
    v
}

/// A vector's value.
fn value(ev: &mut Evaluator<'_>, v: &Vec3) -> [f64; 3] {
    v.map(|e| ev.eval(e))
}

/// `Σ_r v_r u_r`.
fn combination(ev: &mut Evaluator<'_>, partial: &[Vec3], u: &[f64]) -> [f64; 3] {
    let mut out = [0.0; 3];
    for (v, &ur) in partial.iter().zip(u) {
        let x = value(ev, v);
        for k in 0..3 {
            out[k] += x[k] * ur;
        }
    }
    out
}

/// Asserts that two vectors agree to `tol` relative to `1 + |want|`.
fn assert_close(got: [f64; 3], want: [f64; 3], tol: f64, what: &str) {
    for k in 0..3 {
        assert!(
            (got[k] - want[k]).abs() <= tol * (1.0 + want[k].abs()),
            "{what}, component {k}: {} vs {}",
            got[k],
            want[k]
        );
    }
}

/// The double pendulum's partials against the closed form written by hand: rod 1 turns
/// about z at q1' (its mass centre at l1/2 along it), rod 2 at q1' + q2' (its mass centre
/// at l1 along rod 1 plus l2/2 along rod 2, the tip at l2), so with `s1 = sin q1`,
/// `s12 = sin(q1 + q2)`:
/// ω1_1 = ω2_1 = ω2_2 = z, ω1_2 = 0; v1*_1 = l1/2 (−s1, c1, 0), v1*_2 = 0;
/// v2*_1 = (−l1 s1 − l2/2 s12, l1 c1 + l2/2 c12, 0), v2*_2 = l2/2 (−s12, c12, 0);
/// tip: the same with l2 for l2/2.
#[test]
fn double_pendulum_partials_match_the_closed_form() {
    let (m, _, p) = derived("double_pendulum.yaml");
    assert_eq!(p.speeds, ["q1'", "q2'"]);
    assert_eq!(p.bodies.len(), 2);
    let mut rng = Rng::new(0x7061_7274);
    for case in 0..8 {
        let (l1, l2) = (rng.uniform(0.3, 2.0), rng.uniform(0.3, 2.0));
        let q = rng.vec(2, -3.0, 3.0);
        let v = values(&m, &[("l1", l1), ("l2", l2)], &q, &[0.0; 2]);
        let mut ev = Evaluator::new(&m.arena, &v);
        let (s1, c1) = q[0].sin_cos();
        let (s12, c12) = (q[0] + q[1]).sin_cos();
        let z = [0.0, 0.0, 1.0];
        let zero = [0.0; 3];
        let rod = |d: f64| [-l1 * s1 - d * s12, l1 * c1 + d * c12, 0.0];
        let want: [(&[Vec3], [[f64; 3]; 2]); 5] = [
            (&p.bodies[0].angular, [z, zero]),
            (
                &p.bodies[0].velocity,
                [[-l1 / 2.0 * s1, l1 / 2.0 * c1, 0.0], zero],
            ),
            (&p.bodies[1].angular, [z, z]),
            (
                &p.bodies[1].velocity,
                [rod(l2 / 2.0), [-l2 / 2.0 * s12, l2 / 2.0 * c12, 0.0]],
            ),
            (&p.points[0].velocity, [rod(l2), [-l2 * s12, l2 * c12, 0.0]]),
        ];
        for (k, (got, want)) in want.iter().enumerate() {
            for r in 0..2 {
                let what = format!("case {case}, table {k}, speed {}", r + 1);
                assert_close(value(&mut ev, &got[r]), want[r], 1e-12, &what);
            }
        }
    }
}

/// The file names of the shipped models.
fn shipped_models() -> Vec<String> {
    let mut files: Vec<String> = std::fs::read_dir("models")
        .unwrap()
        .filter_map(|e| e.ok()?.file_name().into_string().ok())
        .filter(|f| f.ends_with(".yaml"))
        .collect();
    files.sort();
    assert!(files.len() >= 12, "{files:?}");
    files
}

/// The state of a random case: coordinates (each unit quaternion normalized, as the
/// kinematics of body speeds assume) and speeds.
fn random_state(rng: &mut Rng, m: &ModelSpec) -> (Vec<f64>, Vec<f64>) {
    let mut q = rng.vec(m.n_q(), -1.0, 1.0);
    for e in &m.quaternions {
        let norm = e.iter().map(|&k| q[k] * q[k]).sum::<f64>().sqrt();
        for &k in e {
            q[k] /= norm;
        }
    }
    (q, rng.vec(m.independent().len(), -2.0, 2.0))
}

/// For every shipped model at random states, `Σ_r v_r u_r` is the velocity: each named
/// point's as the derivation forms it, each mass centre's as the central difference of
/// its position along `q̇ = N(q) u`; and `Σ_r ω_r u_r` is each body's angular velocity.
#[test]
fn partials_sum_to_the_velocities_in_every_shipped_model() {
    let mut rng = Rng::new(0x7375_6d73);
    for file in &shipped_models() {
        let (mut m, eq, p) = derived(file);
        let positions = partials::mass_centre_positions(&mut m);
        for case in 0..5 {
            let (q, u) = random_state(&mut rng, &m);
            let v = values(&m, &[], &q, &u);
            let mut ev = Evaluator::new(&m.arena, &v);
            for (k, pt) in p.points.iter().enumerate() {
                let got = combination(&mut ev, &pt.velocity, &u);
                let want = value(&mut ev, &eq.point_velocities[k]);
                assert_close(
                    got,
                    want,
                    1e-12,
                    &format!("{file} case {case}, {}", pt.name),
                );
            }
            for (k, b) in p.bodies.iter().enumerate() {
                let got = combination(&mut ev, &b.angular, &u);
                let want = value(&mut ev, &eq.body_angular_velocities[k]);
                assert_close(
                    got,
                    want,
                    1e-12,
                    &format!("{file} case {case}, ω {}", b.name),
                );
            }
            let qd: Vec<f64> = eq.kinematics.iter().map(|&e| ev.eval(e)).collect();
            let h = 1e-6;
            let at = |s: f64| {
                let qs: Vec<f64> = q.iter().zip(&qd).map(|(x, d)| x + s * d).collect();
                let vs = values(&m, &[], &qs, &u);
                let mut e = Evaluator::new(&m.arena, &vs);
                positions
                    .iter()
                    .map(|p| value(&mut e, p))
                    .collect::<Vec<_>>()
            };
            let (plus, minus) = (at(h), at(-h));
            for (k, b) in p.bodies.iter().enumerate() {
                let got = combination(&mut ev, &b.velocity, &u);
                let want: [f64; 3] =
                    std::array::from_fn(|i| (plus[k][i] - minus[k][i]) / (2.0 * h));
                assert_close(got, want, 1e-7, &format!("{file} case {case}, {}*", b.name));
            }
        }
    }
}

/// The mass centres' positions and velocities against the derivation's own kinematics of
/// points: each shipped model with a named point added at every body's `com` (placed and
/// moved by the derivation's frames, independently of [`partials::mass_centre_positions`])
/// gives the same position and `Σ_r v_r u_r` at random states.
#[test]
fn mass_centres_move_as_points_at_com() {
    use kanegen_frontend::model::{Location, Point};
    let mut rng = Rng::new(0x636f_6d73);
    for file in &shipped_models() {
        let path = format!("models/{file}");
        let src = std::fs::read_to_string(&path).unwrap();
        let mut m = kanegen_frontend::model::load(&src, &path).unwrap();
        let first = m.points.len();
        for (k, b) in m.bodies.iter().enumerate().skip(1) {
            let p = Point {
                name: format!("{}*", b.name),
                body: k,
                at: b.com,
                location: Location::Rigid(b.com),
            };
            m.points.push(p);
        }
        let eq = kanegen_derive::kane::derive(&mut m);
        let p = partials::partials(&mut m, &eq);
        let positions = partials::mass_centre_positions(&mut m);
        for case in 0..5 {
            let (q, u) = random_state(&mut rng, &m);
            let v = values(&m, &[], &q, &u);
            let mut ev = Evaluator::new(&m.arena, &v);
            for (k, b) in p.bodies.iter().enumerate() {
                let what = format!("{file} case {case}, {}*", b.name);
                let want = value(&mut ev, &eq.point_positions[first + k]);
                assert_close(value(&mut ev, &positions[k]), want, 1e-12, &what);
                let want = value(&mut ev, &eq.point_velocities[first + k]);
                let got = combination(&mut ev, &b.velocity, &u);
                assert_close(got, want, 1e-12, &what);
            }
        }
    }
}

/// Every velocity is linear in the speeds, so no entry of any shipped model's tables
/// contains a speed's symbol.
#[test]
fn partials_are_free_of_the_speeds() {
    for file in &shipped_models() {
        let (m, _, p) = derived(file);
        let speeds: Vec<_> = m.speeds.iter().map(|s| s.u).collect();
        let columns = (p.bodies.iter())
            .flat_map(|b| [&b.angular, &b.velocity])
            .chain(p.points.iter().map(|pt| &pt.velocity));
        for column in columns {
            for &e in column.iter().flatten() {
                let free = m.arena.free_symbols(e);
                assert!(
                    !speeds.iter().any(|s| free.contains(s)),
                    "{file}: {}",
                    m.arena.display(e)
                );
            }
        }
    }
}

/// The text output of the double pendulum.
#[test]
fn partials_text_of_double_pendulum() {
    let out = kanegen(&["derive", "double_pendulum", "--partials"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8(out.stdout).unwrap();
    for want in [
        "speeds u_r, r = 1..2: q1', q2'",
        "body link1 (link1*: mass centre at com [l1/2, 0, 0] of its frame)",
        "  r  u_r  omega_r    v_r of link1*",
        "  1  q1'  [0, 0, 1]  [-l1*sin(q1)/2, l1*cos(q1)/2, 0]",
        "  2  q2'  [0, 0, 0]  [0, 0, 0]",
        "point tip (on link2)",
    ] {
        assert!(text.contains(want), "no `{want}` in\n{text}");
    }
    insta::assert_snapshot!(text);
}

/// The LaTeX tables: an array per body and point, column vectors, the speeds as rates.
#[test]
fn partials_latex_of_double_pendulum() {
    let out = kanegen(&[
        "derive",
        "double_pendulum",
        "--partials",
        "--format",
        "latex",
    ]);
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    for want in [
        r"r & u_{r} & \omega^{\mathrm{link1}}_{r} & v^{\mathrm{link1}*}_{r} \\",
        r"1 & \dot{q}_{1} & \left[\begin{array}{c} 0 \\ 0 \\ 1 \end{array}\right] & \left[\begin{array}{c} -\frac{l_{1} \sin\left(q_{1}\right)}{2} \\ \frac{l_{1} \cos\left(q_{1}\right)}{2} \\ 0 \end{array}\right] \\",
        r"r & u_{r} & v^{\mathrm{tip}}_{r} \\",
    ] {
        assert!(text.contains(want), "no `{want}` in\n{text}");
    }
    assert_eq!(text.matches(r"\begin{array}{c}").count(), 2 * 2 * 2 + 2);
    assert_eq!(text.matches("\\[\n").count(), 3);
    assert_eq!(text.matches("\\]\n").count(), 3);
}

/// The JSON object: the speeds, each body's angular and velocity partials per speed, each
/// point's with its body.
#[test]
fn partials_json_of_double_pendulum() {
    let doc = json_of(&kanegen(&[
        "derive",
        "double_pendulum",
        "--partials",
        "--json",
    ]));
    assert_eq!(doc["model"], "double_pendulum");
    assert_eq!(doc["speeds"], serde_json::json!(["q1'", "q2'"]));
    let link1 = &doc["bodies"]["link1"];
    assert_eq!(
        link1["angular"],
        serde_json::json!([["0", "0", "1"], ["0", "0", "0"]])
    );
    assert_eq!(
        link1["velocity"][0],
        serde_json::json!(["-l1*sin(q1)/2", "l1*cos(q1)/2", "0"])
    );
    assert_eq!(doc["bodies"]["link2"]["angular"][1][2], "1");
    assert_eq!(doc["points"]["tip"]["body"], "link2");
    assert_eq!(
        doc["points"]["tip"]["velocity"].as_array().map(Vec::len),
        Some(2)
    );
}

/// `--partials` refuses the options of the other outputs, each by name.
#[test]
fn partials_refuse_other_outputs() {
    for (extra, name) in [
        (&["--stats"][..], "--stats"),
        (&["--small", "q2"][..], "--small"),
        (&["--order", "2"][..], "--order"),
        (&["--json", "--format", "latex"][..], "--format latex"),
    ] {
        let mut args = vec!["derive", "double_pendulum", "--partials"];
        args.extend(extra);
        let e = stderr(&kanegen(&args));
        assert!(
            e.contains("--partials") || e.contains("partial velocities"),
            "{e}"
        );
        assert!(e.contains(name), "{name}: {e}");
    }
}

/// Every shipped model prints its tables in both formats.
#[test]
fn partials_of_every_shipped_model_print() {
    for model in kanegen_models::MODELS {
        for format in ["text", "latex"] {
            let out = kanegen(&["derive", model.name(), "--partials", "--format", format]);
            assert!(
                out.status.success(),
                "{} {format}: {}",
                model.name(),
                String::from_utf8_lossy(&out.stderr)
            );
            let text = String::from_utf8_lossy(&out.stdout);
            assert!(text.contains("speeds u_r"), "{}", model.name());
        }
    }
}
