//! Joints on beams: a body mounted at a beam's material point follows its deflection,
//! foreshortening and the turn of its cross-section. Checked against a point mass (the
//! same particle written as an element), the exact frequencies of a cantilever carrying
//! a rigid tip body with rotary inertia, the symbolic equations (numeric solver), and
//! energy conservation of the shipped two-flexible-link arm.

use crate::generic::agrees_with_symbolic;
use crate::support::{Rng, rel_diff, rk4_step};
use kanegen::generic::GenericModel;

/// A hub turning about z with a two-mode beam; `tip` is what is at its tip.
fn arm(beam: &str, tip_body: &str, tip_joint: &str, extra: &str) -> String {
    format!(
        "parameters: {{L: 1.2, rho: 0.7, EI: 30, m: 0.4, c: 0.3}}\n\
         gravity: [0, -9.81, 0]\n\
         bodies:\n  - name: arm\n    beam: {{length: L, mass_per_length: rho, EI: EI, modes: 2, shapes: clamped_free{beam}}}\n{tip_body}\
         joints:\n  - {{name: hub, kind: revolute, parent: ground, child: arm, axis: z, coordinate: th, spring: 2}}\n{tip_joint}{extra}"
    )
}

/// M, f (with forcing), T and V of `src` at a state, by the numeric solver.
fn numeric(src: &str, q: &[f64], qd: &[f64]) -> (Vec<f64>, Vec<f64>, f64, f64) {
    let spec = kanegen_frontend::model::load(src, "tests/mounts.yaml").unwrap();
    let p: Vec<f64> = spec.params.iter().map(|p| p.default).collect();
    let mut g = GenericModel::new(&spec, &p).unwrap();
    let n = g.n_q();
    let (mut m, mut f) = (vec![0.0; n * n], vec![0.0; n]);
    let u = vec![0.0; g.n_inputs()];
    g.mass_matrix_and_forcing(0.0, q, qd, &u, &mut m, &mut f);
    (m, f, g.kinetic_energy(q, qd), g.potential_energy(q))
}

#[test]
fn a_body_without_rotary_inertia_at_the_tip_is_a_point_mass_there() {
    for (beam, at) in [("", "L"), (", foreshortening: false", "L"), ("", "0.7*L")] {
        let point = arm(
            beam,
            &format!("    point_masses:\n      - {{at: {at}, mass: m}}\n"),
            "",
            "",
        );
        let body = arm(
            beam,
            "  - {name: tip, mass: m, inertia: [0, 0, 0]}\n",
            &format!("  - {{name: fix, kind: fixed, parent: arm, child: tip, at: {at}}}\n"),
            "",
        );
        let mut rng = Rng::new(7);
        for _ in 0..20 {
            let q = [
                rng.uniform(-2.0, 2.0),
                rng.uniform(-0.1, 0.1),
                rng.uniform(-0.05, 0.05),
            ];
            let qd: Vec<f64> = rng.vec(3, -2.0, 2.0);
            let (m1, f1, t1, v1) = numeric(&point, &q, &qd);
            let (m2, f2, t2, v2) = numeric(&body, &q, &qd);
            assert!(
                rel_diff(&m2, &m1) < 1e-13,
                "{beam} {at}: M {m1:?} vs {m2:?}"
            );
            assert!(
                rel_diff(&f2, &f1) < 1e-12,
                "{beam} {at}: f {f1:?} vs {f2:?}"
            );
            assert!(((t2 - t1) / t1).abs() < 1e-13 && (v2 - v1).abs() < 1e-12 * v1.abs().max(1.0));
        }
    }
}

/// The first frequency parameters `β` (β⁴ = ρ ω² L⁴ / EI) of a cantilever carrying at its
/// tip a body of mass ratio `mu = M / (ρ L)` and rotary inertia ratio `j = J / (ρ L³)`:
/// the roots of the 2×2 determinant of the tip conditions `w'' = j β⁴ w'` and
/// `w''' = −μ β⁴ w` on `w = A (ch − c) + B (sh − s)`.
fn tip_body_betas(mu: f64, j: f64, count: usize) -> Vec<f64> {
    let det = |b: f64| {
        let (ch, sh, c, s) = (b.cosh(), b.sinh(), b.cos(), b.sin());
        let b4 = b.powi(4);
        // Rows: the two conditions; columns: A, B (divided by cosh β for scale).
        let r1 = [
            b * b * (ch + c) - j * b4 * b * (sh + s),
            b * b * (sh + s) - j * b4 * b * (ch - c),
        ];
        let r2 = [
            b.powi(3) * (sh - s) + mu * b4 * (ch - c),
            b.powi(3) * (ch + c) + mu * b4 * (sh - s),
        ];
        (r1[0] * r2[1] - r1[1] * r2[0]) / (ch * ch)
    };
    let mut out = Vec::new();
    let mut b = 0.05;
    while out.len() < count {
        let (x0, x1) = (b, b + 0.01);
        if det(x0).signum() != det(x1).signum() {
            let (mut lo, mut hi) = (x0, x1);
            for _ in 0..100 {
                let mid = 0.5 * (lo + hi);
                if det(lo).signum() == det(mid).signum() {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            out.push(0.5 * (lo + hi));
        }
        b = x1;
    }
    out
}

#[test]
fn the_tip_body_frequency_equation_has_the_tabulated_roots() {
    // Without a tip body, the clamped-free roots; with M = ρL, the tabulated 1.24792.
    let free = tip_body_betas(0.0, 0.0, 2);
    assert!((free[0] - 1.875_104_068_711_961).abs() < 1e-12, "{free:?}");
    assert!((free[1] - 4.694_091_132_974_175).abs() < 1e-12, "{free:?}");
    let loaded = tip_body_betas(1.0, 0.0, 1);
    assert!((loaded[0] - 1.24792).abs() < 1e-5, "{loaded:?}");
}

/// Frequencies of a cantilever clamped to the ground with a rigid body (mass `M`, rotary
/// inertia `J` about the bending axis) mounted at its tip, from `n` clamped-free modes.
fn tip_body_frequencies(n: usize, mu: f64, j: f64) -> Vec<f64> {
    let coords: Vec<String> = (1..=n).map(|k| format!("u{k}")).collect();
    let src = format!(
        "parameters: {{L: 1.5, rho: 0.8, EI: 12.0, M: {m}, J: {jj}}}\n\
         bodies:\n  - name: beam\n    beam: {{length: L, mass_per_length: rho, EI: EI, modes: {n}, shapes: clamped_free, foreshortening: false, coordinates: [{c}]}}\n\
         \x20 - {{name: tip, mass: M, inertia: [J, J, J]}}\n\
         joints:\n  - {{name: clamp, kind: fixed, parent: ground, child: beam}}\n\
         \x20 - {{name: fix, kind: fixed, parent: beam, child: tip, at: L}}\n",
        m = mu * 0.8 * 1.5,
        jj = j * 0.8 * 1.5f64.powi(3),
        c = coords.join(", ")
    );
    crate::flexible::frequencies(&src)
}

#[test]
fn a_tip_body_with_rotary_inertia_gives_the_exact_cantilever_frequencies() {
    let (l, rho, ei) = (1.5f64, 0.8, 12.0);
    for (mu, j) in [(0.5, 0.0), (0.5, 0.05), (0.01, 0.05)] {
        let exact: Vec<f64> = tip_body_betas(mu, j, 2)
            .iter()
            .map(|b| b * b * (ei / (rho * l.powi(4))).sqrt())
            .collect();
        let errs: Vec<[f64; 2]> = [4, 8, 12]
            .iter()
            .map(|&n| {
                let w = tip_body_frequencies(n, mu, j);
                [0, 1].map(|k| (w[k] - exact[k]) / exact[k])
            })
            .collect();
        // Ritz with the clamped-free modes: from above, converging. They all have zero
        // moment at the tip, which a tip body's rotary inertia does not: there it
        // converges slowly.
        for k in 0..2 {
            assert!(
                errs[2][k] > -1e-12 && errs[2][k] < errs[1][k] && errs[1][k] < errs[0][k],
                "μ {mu}, j {j}, frequency {k}: errors {errs:?}"
            );
        }
        let bound = if j == 0.0 { [1e-5, 1e-4] } else { [3e-3, 0.05] };
        assert!(
            errs[2][0] < bound[0] && errs[2][1] < bound[1],
            "μ {mu}, j {j}: {errs:?}"
        );
    }
    // The slope turns the body: its rotary inertia lowers the frequencies.
    let (w, w_no_j) = (
        tip_body_frequencies(8, 0.5, 0.05),
        tip_body_frequencies(8, 0.5, 0.0),
    );
    assert!(w_no_j[1] > 1.5 * w[1], "{w_no_j:?} vs {w:?}");
}

#[test]
fn the_numeric_solver_agrees_with_the_symbolic_equations_of_mounted_joints() {
    let tip = "  - {name: tip, mass: m, inertia: [0.01, 0.02, 0.03], com: [0.05, 0.02, -0.01]}\n";
    let cases = [
        // A revolute joint turning on the tip, with a load and a spring between points.
        arm(
            "",
            tip,
            "  - {name: wrist, kind: revolute, parent: arm, child: tip, axis: z, coordinate: ph, at: L, origin: [0.1, 0, 0], damper: c}\n",
            "forces:\n  - {between: [{body: ground, at: [1, 1, 0]}, {body: tip, at: [0.1, 0, 0]}], stiffness: 5, rest: 0.5}\n  - {body: tip, force: [0, 0.3, 0], at: [0.1, 0, 0]}\n",
        ),
        // A gimbal on a beam that bends along z about -y (the normal's sign negative).
        arm(
            ", axis: x, deflection: z",
            tip,
            "  - {name: wrist, kind: gimbal, parent: arm, child: tip, coordinates: [a, b, g], at: 0.6*L, spring: 1}\n",
            "",
        ),
        // A beam on a beam, and a body on the undeformed frame (follow: false).
        arm(
            "",
            "  - name: arm2\n    beam: {length: 0.5*L, mass_per_length: rho, EI: EI, modes: 2, axis: y, deflection: x, coordinates: [v1, v2]}\n    point_masses:\n      - {at: 0.5*L, mass: m}\n  - {name: lamp, mass: 0.1, inertia: [0.01, 0.01, 0.01]}\n",
            "  - {name: elbow, kind: revolute, parent: arm, child: arm2, axis: z, coordinate: ph, at: L}\n  - {name: lamp_mount, kind: fixed, parent: arm, child: lamp, at: L/2, follow: false, origin: [0, 0.1, 0]}\n",
            "",
        ),
    ];
    for (k, src) in cases.iter().enumerate() {
        let w = agrees_with_symbolic(src, 40 + k as u64);
        println!("case {k}: M {:.1e}, f {:.1e}", w.m, w.f);
    }
}

#[test]
fn the_two_flexible_link_arm_keeps_its_energy() {
    let model = kanegen_models::find("flexible_two_link").unwrap();
    let bound = model.bind(&model.default_parameters());
    let coords = model.coordinates();
    assert_eq!(coords, ["th1", "th2", "u11", "u12", "u21", "u22"]);
    let mut q = vec![0.3, -0.8, 0.02, -0.003, 0.015, 0.002];
    let mut qd = vec![1.5, -2.0, -0.4, 0.2, 0.3, -0.1];
    let energy = |q: &[f64], qd: &[f64]| bound.kinetic_energy(q, qd) + bound.potential_energy(q);
    let e0 = energy(&q, &qd);
    let zero = |_: f64| vec![0.0; 2];
    let h = 2e-5;
    let mut worst = 0.0f64;
    for step in 0..5000 {
        (q, qd) = rk4_step(bound.as_ref(), step as f64 * h, &q, &qd, &zero, h);
        worst = worst.max(((energy(&q, &qd) - e0) / e0).abs());
    }
    assert!(worst < 1e-8, "energy drift {worst:e}");
    // The modes were excited: the deflections moved.
    assert!(q[2].abs() > 1e-4 && q[4].abs() > 1e-4, "{q:?}");
}
