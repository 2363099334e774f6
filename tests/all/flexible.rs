//! Flexible links: natural frequencies against the exact beam theory, the paper's
//! truncated absorber equation, and snapshots of System A's truncated coefficients.

use kanegen_frontend::symbolic::{Evaluator, ExprArena};
use nalgebra::DMatrix;

/// A cantilever clamped to the ground with a tip mass, `n` modes of a family.
fn cantilever(n: usize, shapes: &str) -> String {
    let coords: Vec<String> = (1..=n).map(|k| format!("u{k}")).collect();
    format!(
        "parameters:\n  l: 1.0\n  rho: 0.4065\n  EI: 7.9875\n  mt: 0.2\n\
         bodies:\n  - name: beam\n    beam: {{length: l, mass_per_length: rho, EI: EI, modes: {n}, shapes: {shapes}, coordinates: [{}]}}\n\
         \x20   point_masses:\n      - {{at: l, mass: mt}}\n\
         joints:\n  - {{name: clamp, kind: fixed, parent: ground, child: beam}}\n",
        coords.join(", ")
    )
}

/// Natural frequencies (rad/s, ascending) of a model linearized about q = 0: M(0) and
/// K = −∂f/∂q at rest, differentiated symbolically.
pub fn frequencies(src: &str) -> Vec<f64> {
    let mut m = kanegen_frontend::model::load(src, "models/cantilever.yaml").unwrap();
    let eq = kanegen_derive::kane::derive(&mut m);
    let n = m.n_q();
    let vals = m.default_symbol_values();
    let qs: Vec<_> = m.coords.iter().map(|c| c.q).collect();
    let a: &mut ExprArena = &mut m.arena;
    let mut k = DMatrix::zeros(n, n);
    for i in 0..n {
        for j in 0..n {
            let d = a.diff(eq.forcing[i], qs[j]);
            k[(i, j)] = -a.eval(d, &vals);
        }
    }
    let mut ev = Evaluator::new(a, &vals);
    let mm = DMatrix::from_fn(n, n, |i, j| ev.eval(eq.mass_matrix[i][j]));
    natural_frequencies(mm, k)
}

/// Natural frequencies (ascending) of K x = ω² M x, with M = L Lᵀ: the square roots of
/// the eigenvalues of L⁻¹ K L⁻ᵀ.
fn natural_frequencies(mm: DMatrix<f64>, k: DMatrix<f64>) -> Vec<f64> {
    let li = mm.cholesky().unwrap().l().try_inverse().unwrap();
    let s = &li * k * li.transpose();
    let s = (&s + s.transpose()) * 0.5;
    let mut w: Vec<f64> = s
        .symmetric_eigen()
        .eigenvalues
        .iter()
        .map(|x| x.sqrt())
        .collect();
    w.sort_by(f64::total_cmp);
    w
}

#[test]
fn cantilever_with_tip_mass_frequency_converges_to_the_exact_one() {
    let exact = crate::support::exact_frequencies(1.0, 0.4065, 7.9875, 0.2, 4.0)[0];
    for shapes in ["clamped_free", "polynomial"] {
        let e1 = (frequencies(&cantilever(1, shapes))[0] - exact) / exact;
        let e3 = (frequencies(&cantilever(3, shapes))[0] - exact) / exact;
        // Assumed modes are a Rayleigh-Ritz method: from above, and closer with more modes.
        assert!(e1 > 0.0 && e3 > 0.0, "{shapes}: errors {e1:e}, {e3:e}");
        assert!(e3 < e1 / 10.0, "{shapes}: 1 mode {e1:e}, 3 modes {e3:e}");
        println!("{shapes}: 1 mode {e1:e}, 3 modes {e3:e}");
        assert!(e3 < 1e-3, "{shapes}: 3 modes off by {e3:e}");
    }
}

/// The one-mode, clamped-free model without tip mass reproduces the cantilever's first
/// eigenvalue exactly (its shape is the exact mode): ω = β₁² √(EI/(ρ l⁴)).
#[test]
fn clamped_free_mode_is_exact_without_tip_mass() {
    let src = cantilever(1, "clamped_free").replace("mt: 0.2", "mt: 1e-300");
    let w = frequencies(&src)[0];
    let exact = 1.875_104_068_711_961f64.powi(2) * (7.9875f64 / 0.4065).sqrt();
    assert!((w - exact).abs() < 1e-10 * exact, "{w} vs {exact}");
}

/// Twelve clamped-free modes without tip mass are the cantilever's exact modes: all
/// twelve frequencies are `β_k² √(EI/(ρ l⁴))`, through the derived equations and through
/// `kanegen modes` on the file (the generic solver). The 12th was off by 4.9e-4 when the
/// shapes were evaluated as `cosh − σ sinh`.
#[test]
fn twelve_exact_modes_give_twelve_exact_frequencies() {
    let src = cantilever(12, "clamped_free").replace("mt: 0.2", "mt: 1e-300");
    let betas = kanegen_frontend::shapes::Shapes::new(
        kanegen_frontend::shapes::Family::ClampedFree,
        kanegen_frontend::shapes::Normalization::Tip,
        12,
    )
    .beta;
    let exact: Vec<f64> = betas
        .iter()
        .map(|b| b * b * (7.9875f64 / 0.4065).sqrt())
        .collect();
    // The asymptote (2k − 1)π/2 of the roots: an independent check of the βs themselves.
    for (k, b) in betas.iter().enumerate().skip(3) {
        let asymptote = (2 * k + 1) as f64 * std::f64::consts::FRAC_PI_2;
        assert!((b - asymptote).abs() < 1e-3, "β{k} {b} vs {asymptote}");
    }
    let w = frequencies(&src);
    for k in 0..12 {
        assert!(
            (w[k] - exact[k]).abs() < 1e-9 * exact[k],
            "mode {}: {} vs {}",
            k + 1,
            w[k],
            exact[k]
        );
    }
    let dir = std::env::temp_dir().join(format!("kanegen-twelve-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("cantilever12.yaml");
    std::fs::write(&path, &src).unwrap();
    let doc = crate::support::json_of(&crate::support::kanegen(&[
        "modes",
        path.to_str().unwrap(),
        "--json",
    ]));
    let modes = doc["undamped"].as_array().unwrap();
    assert_eq!(modes.len(), 12);
    for (k, m) in modes.iter().enumerate() {
        let wk = m["omega"].as_f64().unwrap();
        // Central-difference Jacobians of the generic solver: about 1e-8.
        assert!(
            (wk - exact[k]).abs() < 1e-7 * exact[k],
            "generic mode {}: {wk} vs {}",
            k + 1,
            exact[k]
        );
    }
}

fn bian() -> (
    kanegen_frontend::model::ModelSpec,
    kanegen_derive::kane::Equations,
) {
    let src = kanegen_models::find("bian2017").unwrap().source();
    let mut m = kanegen_frontend::model::load(src, "models/bian2017.yaml").unwrap();
    let eq = kanegen_derive::kane::derive(&mut m);
    (m, eq)
}

/// The paper's absorber equation (6) term by term: our exact coefficients, truncated to
/// first order in u1 and s (rates counting like their coordinates), are its printed
/// w41..w44, and the right-hand side at second order contains its w45 u1'^2,
/// w46 (q1'+q2')^2 and −w47 q1'^2 with the paper's coefficients.
#[test]
fn truncated_absorber_equation_is_the_papers() {
    use kanegen_frontend::symbolic::expand::Truncation;
    let (mut m, eq) = bian();
    let c = |m: &kanegen_frontend::model::ModelSpec, name: &str| {
        m.coords.iter().position(|c| c.name == name).unwrap()
    };
    let (u1, s) = (c(&m, "u1"), c(&m, "s"));
    let small = [m.coords[u1].q, m.coords[u1].u, m.coords[s].q, m.coords[s].u];
    let derived: Vec<(String, kanegen_frontend::symbolic::Symbol)> =
        m.derived.iter().map(|d| (d.name.clone(), d.sym)).collect();
    let names: Vec<(String, kanegen_frontend::symbolic::Symbol)> = m
        .params
        .iter()
        .map(|p| (p.name.clone(), p.sym))
        .chain(
            m.coords
                .iter()
                .flat_map(|c| [(c.name.clone(), c.q), (format!("{}_d", c.name), c.u)]),
        )
        .chain(derived.iter().map(|(n, s)| {
            (
                n.replace("phi'(r)", "beta_r").replace("phi(r)", "phi_r"),
                *s,
            )
        }))
        .collect();
    let a = &mut m.arena;
    let mut paper = |text: &str| {
        a.parse_with(text, |n: &str, a: &mut ExprArena| {
            names.iter().find(|(k, _)| k == n).map(|(_, s)| a.sym(*s))
        })
        .unwrap_or_else(|e| panic!("{text}: {e:?}"))
    };
    let expected_lhs = [
        paper("m*(r + l1*cos(q2)) - m*l1*beta_r*sin(q2)*u1"),
        paper("m*r"),
        paper("m*phi_r"),
        paper("m"),
    ];
    // The right-hand side as the paper prints it, with its spring and damper moved over.
    let expected_rhs =
        paper("m*sa*beta_r^2*u1_d^2 + m*sa*(q1_d + q2_d)^2 - m*l1*sin(q2)*q1_d^2 - c*s_d - k*s");
    let first = Truncation {
        small: &small,
        order: 1,
    };
    for (j, want) in expected_lhs.iter().enumerate() {
        let got = a
            .expand_truncated(eq.mass_matrix[s][j], &first, 1000)
            .unwrap();
        let want = a.expand_truncated(*want, &first, 1000).unwrap();
        assert_eq!(got, want, "w4{}", j + 1);
    }
    // Order 2 keeps the paper's terms unchanged; what else it has, the paper dropped
    // (terms of the same order as u1'^2, see docs/studies of System A).
    let second = Truncation {
        small: &small,
        order: 2,
    };
    let got = a.expand_truncated(eq.forcing[s], &second, 1000).unwrap();
    let want = a.expand_truncated(expected_rhs, &second, 1000).unwrap();
    for (mono, coeff) in &want.terms {
        assert_eq!(
            got.terms.get(mono),
            Some(coeff),
            "paper term {mono:?} differs or is missing"
        );
    }
    let dropped = got
        .terms
        .keys()
        .filter(|mono| !want.terms.contains_key(*mono))
        .count();
    assert_eq!(
        dropped, 19,
        "terms of ours the paper's equation (6) does not print"
    );
}

/// System A's coefficients truncated to first order in u1 and s, as `kanegen derive
/// bian2017 --small u1,s --order 1` prints them.
#[test]
fn bian2017_first_order_snapshot() {
    let (mut m, eq) = bian();
    let small: Vec<usize> = ["u1", "s"]
        .iter()
        .map(|n| m.coords.iter().position(|c| c.name == *n).unwrap())
        .collect();
    insta::assert_snapshot!(kanegen_derive::text::truncated_text(
        &mut m,
        &eq,
        &small,
        1,
        kanegen_derive::text::Format::Text
    ));
}

/// `bian2017`'s default `k` is the 1:2 internal-resonance value: with the joints locked at
/// rest, the (u1, s) subsystem's frequencies satisfy w2 = 2 w1 (the larger of the two
/// roots, absorber mode above the beam mode). The value in the model file was computed by
/// the independent reference; this checks it with the generated equations.
#[test]
fn bian2017_default_k_is_tuned_for_one_to_two_resonance() {
    let (mut m, eq) = bian();
    let vals = m.default_symbol_values();
    let sub: Vec<usize> = ["u1", "s"]
        .iter()
        .map(|n| m.coords.iter().position(|c| c.name == *n).unwrap())
        .collect();
    let qs: Vec<_> = m.coords.iter().map(|c| c.q).collect();
    let a = &mut m.arena;
    let kk = DMatrix::from_fn(2, 2, |i, j| {
        let d = a.diff(eq.forcing[sub[i]], qs[sub[j]]);
        -a.eval(d, &vals)
    });
    let mm = DMatrix::from_fn(2, 2, |i, j| a.eval(eq.mass_matrix[sub[i]][sub[j]], &vals));
    let w = natural_frequencies(mm, kk);
    assert!((w[1] / w[0] - 2.0).abs() < 1e-9, "w = {w:?}");
}

#[test]
fn beam_mass_by_density_and_section() {
    let by_rho = cantilever(2, "clamped_free");
    let by_density = by_rho.replace("mass_per_length: rho", "density: 2710, area: 0.003*0.05");
    let w1 = frequencies(&by_rho);
    let w2 = frequencies(&by_density);
    assert!(
        (w1[0] - w2[0]).abs() < 1e-12 * w1[0] && (w1[1] - w2[1]).abs() < 1e-12 * w1[1],
        "{w1:?} {w2:?}"
    );
}

#[test]
fn bad_flexible_models_give_located_errors() {
    let good = cantilever(1, "clamped_free");
    let cases: &[(&str, &str, &str)] = &[
        (
            "modes: 1",
            "modes: 0",
            "`modes` must be a whole number from 1 to 12",
        ),
        (
            "modes: 1",
            "modes: 40",
            "`modes` must be a whole number from 1 to 12",
        ),
        (
            "{at: l, mass: mt}",
            "{at: 1.5*l, mass: mt}",
            "outside the beam",
        ),
        (
            "{at: l, mass: mt}",
            "{at: [1, 0, 0], mass: mt}",
            "its abscissa along the beam",
        ),
        (
            "shapes: clamped_free",
            "shapes: sine",
            "unknown mode shapes `sine`",
        ),
        (
            "EI: EI",
            "EI: -EI",
            "flexural rigidity of beam `beam` is -7.9875",
        ),
        (
            "mass_per_length: rho",
            "mass_per_length: rho, mass: 1",
            "exactly one of `mass`, `mass_per_length`",
        ),
        (
            "coordinates: [u1]",
            "coordinates: [u1, u2]",
            "has 1 modes but 2 coordinate names",
        ),
        (
            "modes: 1",
            "modes: 1, deflect: y",
            "unknown field `deflect`",
        ),
    ];
    for (from, to, want) in cases {
        assert!(good.contains(from), "case does not apply: {from}");
        let src = good.replacen(from, to, 1);
        let err = match kanegen_derive::generate(&src, "models/bad.yaml") {
            Ok(_) => panic!("accepted: {to}"),
            Err(e) => e.to_string(),
        };
        assert!(err.contains(want), "expected `{want}` in:\n{err}");
        assert!(err.contains("models/bad.yaml:"), "no location in:\n{err}");
    }
    let absorber = format!(
        "{good}absorbers:\n  - {{name: a, body: beam, at: 2*l, mass: 0.1, coordinate: s}}\n"
    );
    let err = kanegen_derive::generate(&absorber, "models/bad.yaml")
        .unwrap_err()
        .to_string();
    assert!(err.contains("outside the beam"), "{err}");
}

/// Values at two positions written as formulas keep apart (a regression: they once shared
/// one derived name and the second position's foreshortening was wrong).
#[test]
fn derived_values_at_distinct_positions_stay_distinct() {
    let src = cantilever(1, "clamped_free").replace(
        "      - {at: l, mass: mt}\n",
        "      - {at: 0.25*l, mass: mt}\n      - {at: 0.75*l, mass: mt}\n",
    );
    let mut m = kanegen_frontend::model::load(&src, "models/two_masses.yaml").unwrap();
    let names: Vec<&str> = m.derived.iter().map(|d| d.name.as_str()).collect();
    assert!(
        names.contains(&"B1(0.25*l)") && names.contains(&"B1(0.75*l)"),
        "{names:?}"
    );
    // The modal mass is B2 + mt φ(l/4)² + mt φ(3l/4)², against the mode shape's numbers.
    let eq = kanegen_derive::kane::derive(&mut m);
    let vals = m.default_symbol_values();
    let w = m.arena.eval(eq.mass_matrix[0][0], &vals);
    let modes = kanegen_frontend::shapes::Shapes::new(
        kanegen_frontend::shapes::Family::ClampedFree,
        kanegen_frontend::shapes::Normalization::Tip,
        1,
    );
    let want = 0.4065 * modes.integrate(|x| modes.shape(0, 0, x).powi(2))
        + 0.2 * (modes.shape(0, 0, 0.25).powi(2) + modes.shape(0, 0, 0.75).powi(2));
    assert!((w - want).abs() < 1e-13 * want, "{w} vs {want}");
}

#[test]
fn unsupported_flexible_combinations_are_refused() {
    let good = cantilever(1, "clamped_free");
    // A load on a beam acts at an abscissa: a vector, or none, is refused.
    let load = format!("{good}forces:\n  - {{body: beam, at: [1, 0, 0], force: [0, 1, 0]}}\n");
    let err = kanegen_derive::generate(&load, "models/bad.yaml")
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("on a beam, a position is its abscissa along the beam"),
        "{err}"
    );
    let load = format!("{good}forces:\n  - {{body: beam, force: [0, 1, 0]}}\n");
    let err = kanegen_derive::generate(&load, "models/bad.yaml")
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("a load on the beam `beam` needs `at`"),
        "{err}"
    );
    let rigid = "bodies:\n  - {name: cart, mass: 1}\njoints:\n  - {name: rail, kind: prismatic, parent: ground, child: cart, axis: x, coordinate: x}\nabsorbers:\n  - {name: a, body: cart, at: [0, 0, 0], mass: 0.1, coordinate: s}\n";
    let err = kanegen_derive::generate(rigid, "models/bad.yaml")
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("an absorber on a rigid body needs a `direction`"),
        "{err}"
    );
}

/// A load on a beam reaches the modal equations: a tip force `P` and a tip moment `M` on
/// the six-mode cantilever give static tip deflections (`K u = f` with the forcing and
/// stiffness of `eval` and `modes`, through the generated code and through the generic
/// solver) equal to the six-mode series of the exact eigenfunctions, `Σ 4/β_k⁴ · P l³/EI`
/// and `Σ 4 Φ_k'(1)/β_k⁴ · M l²/EI` (`u_k = f_k/k_k`, `k_k = β_k⁴ EI/(4 l³)`, `f_k = P`
/// or `Φ_k'(1) M/l`), which converge to Euler-Bernoulli's `P l³/(3 EI)` and
/// `M l²/(2 EI)`.
#[test]
fn tip_loads_on_a_beam_give_the_static_deflections_of_beam_theory() {
    let (l, ei) = (1.0f64, 7.9875f64);
    let shapes = kanegen_frontend::shapes::Shapes::new(
        kanegen_frontend::shapes::Family::ClampedFree,
        kanegen_frontend::shapes::Normalization::Tip,
        6,
    );
    let series_p: f64 = shapes.beta.iter().map(|b| 4.0 / b.powi(4)).sum::<f64>() * l.powi(3) / ei;
    let series_m: f64 = (0..6)
        .map(|k| 4.0 * shapes.shape(k, 1, 1.0) / shapes.beta[k].powi(4))
        .sum::<f64>()
        * l.powi(2)
        / ei;
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/models/cantilever_tip_load.yaml"
    );
    for solver in ["generated", "generic"] {
        let k = crate::support::json_of(&crate::support::kanegen(&[
            "modes", path, "--json", "--solver", solver,
        ]))["stiffness"]
            .clone();
        let k: Vec<Vec<f64>> = serde_json::from_value(k).unwrap();
        let n = k.len();
        let kk = DMatrix::from_fn(n, n, |i, j| k[i][j]);
        for (input, series, exact, tol) in [
            ("P=1", series_p, l.powi(3) / (3.0 * ei), 2e-4),
            ("M=1", series_m, l.powi(2) / (2.0 * ei), 2e-2),
        ] {
            let doc = crate::support::json_of(&crate::support::kanegen(&[
                "eval", path, "--input", input, "--solver", solver,
            ]));
            let f: Vec<f64> = serde_json::from_value(doc["forcing"].clone()).unwrap();
            let u = kk
                .clone()
                .lu()
                .solve(&nalgebra::DVector::from_vec(f))
                .unwrap();
            // Tip-normalized shapes: the tip deflection is the sum of the coordinates.
            let tip: f64 = u.iter().sum();
            let err = (tip - exact) / exact;
            println!("{solver} {input}: tip {tip}, series {series}, closed form {exact} ({err:e})");
            assert!(
                (tip - series).abs() < 1e-9 * series,
                "{solver} {input}: {tip} vs {series}"
            );
            assert!(
                err.abs() < tol,
                "{solver} {input}: {tip} vs {exact} ({err:e})"
            );
        }
    }
}

/// A load on a moving beam, its components in the ground frame, the beam's frame or the
/// deformed section's (`frame: section`): the forcing of the
/// derived equations (partial velocities by symbolic differentiation of the point's
/// position and the section's slope) equals the generic solver's (the point's partials
/// from its features), at random states of the arm.
#[test]
fn a_load_on_a_moving_beam_agrees_between_the_derivation_and_the_generic_solver() {
    let bian = std::fs::read_to_string("models/bian2017.yaml").unwrap();
    for frame in ["ground", "link2", "section"] {
        let src = bian
            .replace("inputs: [tau1, tau2]", "inputs: [tau1, tau2, Fx, Fy, Mz]")
            .replace(
                "forces:\n",
                &format!("forces:\n  - {{body: link2, at: 0.8*l2, frame: {frame}, force: [Fx, Fy, 0], torque: [0, 0, Mz]}}\n"),
            );
        assert!(src.contains("Fx, Fy, 0"), "the edit must apply");
        loaded_arm_agrees(&src);
    }
    // The section's frame is the beam's turned by the slope: the same load in the two
    // differs at a deflected state by the slope's rotation, and not at rest.
    let forcing = |frame: &str, u1: f64| -> Vec<f64> {
        use kanegen_models::Model as _;
        let src = bian
            .replace("inputs: [tau1, tau2]", "inputs: [tau1, tau2, Fx, Fy, Mz]")
            .replace(
                "forces:\n",
                &format!("forces:\n  - {{body: link2, at: 0.8*l2, frame: {frame}, force: [Fx, Fy, 0], torque: [0, 0, Mz]}}\n"),
            );
        let g = kanegen::generic::Generic::load(&src, "models/loaded.yaml").unwrap();
        let b = g.bind(&g.default_parameters());
        let mut f = vec![0.0; 4];
        b.forcing(
            0.0,
            &[0.0, 0.0, u1, 0.0],
            &[0.0; 4],
            &[0.0, 0.0, 1.0, 0.0, 0.0],
            &mut f,
        );
        f
    };
    assert_eq!(forcing("section", 0.0), forcing("link2", 0.0));
    let (a, b) = (forcing("section", 0.2), forcing("link2", 0.2));
    assert!((a[2] - b[2]).abs() > 1e-3, "{a:?} vs {b:?}");
}

/// The derived forcing of `src` against the generic solver's at random states.
fn loaded_arm_agrees(src: &str) {
    use kanegen::generic::Generic;
    use kanegen_models::Model as _;
    let mut m = kanegen_frontend::model::load(src, "models/loaded.yaml").unwrap();
    let eq = kanegen_derive::kane::derive(&mut m);
    let generic = Generic::load(src, "models/loaded.yaml").unwrap();
    let bound = generic.bind(&generic.default_parameters());
    let n = m.n_q();
    let mut seed = 7u64;
    let mut rand = || {
        seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (seed >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    };
    for _ in 0..5 {
        let q: Vec<f64> = (0..n).map(|_| 0.3 * rand()).collect();
        let qd: Vec<f64> = (0..n).map(|_| rand()).collect();
        let u: Vec<f64> = (0..5).map(|_| rand()).collect();
        let mut vals = m.default_symbol_values();
        for (k, c) in m.coords.iter().enumerate() {
            vals[c.q.index()] = q[k];
            vals[c.u.index()] = qd[k];
        }
        for (k, (_, s)) in m.inputs.iter().enumerate() {
            vals[s.index()] = u[k];
        }
        let mut ev = Evaluator::new(&m.arena, &vals);
        let derived: Vec<f64> = eq.forcing.iter().map(|&e| ev.eval(e)).collect();
        let mut f = vec![0.0; n];
        bound.forcing(0.0, &q, &qd, &u, &mut f);
        let scale = derived.iter().fold(1e-3f64, |s, x| s.max(x.abs()));
        for i in 0..n {
            assert!(
                (derived[i] - f[i]).abs() < 1e-10 * scale,
                "row {i}: {} vs {}",
                derived[i],
                f[i]
            );
        }
        // And the load matters: without it the modal row changes.
        let mut f0 = vec![0.0; n];
        bound.forcing(0.0, &q, &qd, &[u[0], u[1], 0.0, 0.0, 0.0], &mut f0);
        assert!((f0[2] - f[2]).abs() > 1e-3 * scale, "{} {}", f0[2], f[2]);
    }
}

/// User polynomial shapes (`shapes: {coefficients: …}`): ξ² and ξ³ are the built-in
/// `polynomial` family's first two shapes, so the model has the same frequencies, through
/// the derivation and through the generic solver; shapes that do not vanish with their
/// slope at the root, that are dependent, or that are not one per mode are refused.
#[test]
fn user_polynomial_shapes_are_the_polynomial_family_when_they_are_its_shapes() {
    let builtin = cantilever(2, "polynomial");
    let custom = cantilever(2, "{coefficients: [[0, 0, 1], [0, 0, 0, 1]]}");
    let (a, b) = (frequencies(&builtin), frequencies(&custom));
    for k in 0..2 {
        assert!((a[k] - b[k]).abs() < 1e-12 * a[k], "{a:?} vs {b:?}");
    }
    // A mixed basis spans the same space: the same frequencies (Rayleigh-Ritz).
    let mixed = frequencies(&cantilever(
        2,
        "{coefficients: [[0, 0, 1, 1], [0, 0, 2, -1]]}",
    ));
    for k in 0..2 {
        assert!((a[k] - mixed[k]).abs() < 1e-9 * a[k], "{a:?} vs {mixed:?}");
    }
    let dir = std::env::temp_dir().join(format!("kanegen-poly-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("custom.yaml");
    std::fs::write(&path, &custom).unwrap();
    let doc = crate::support::json_of(&crate::support::kanegen(&[
        "modes",
        path.to_str().unwrap(),
        "--json",
    ]));
    let w: Vec<f64> = doc["undamped"]
        .as_array()
        .unwrap()
        .iter()
        .map(|m| m["omega"].as_f64().unwrap())
        .collect();
    for k in 0..2 {
        assert!((w[k] - a[k]).abs() < 1e-7 * a[k], "generic {w:?} vs {a:?}");
    }
    for (shapes, want) in [
        (
            "{coefficients: [[0, 1, 1], [0, 0, 0, 1]]}",
            "first two coefficients",
        ),
        (
            "{coefficients: [[0, 0, 1], [0, 0, 2]]}",
            "linearly dependent",
        ),
        (
            "{coefficients: [[0, 0, 1]]}",
            "gives 1 shapes; the beam has 2 modes",
        ),
        (
            "{coefficients: [[0, 0, 1, -1], [0, 0, 0, 1]]}",
            "0 at the tip",
        ),
    ] {
        let e = kanegen_derive::generate(&cantilever(2, shapes), "models/bad.yaml")
            .err()
            .unwrap()
            .to_string();
        assert!(e.contains(want), "{shapes}: {e}");
    }
}

/// Cantilever eigenfunctions with a tip mass (`shapes: {tip_mass_ratio: μ}`) on the
/// cantilever with that tip mass are its exact modes: every frequency of the model equals
/// the root of the exact frequency equation, and the mass matrix (the tip mass included)
/// is diagonal. With the bare cantilever's shapes the same model is only close.
#[test]
fn tip_mass_eigenfunctions_are_the_exact_modes_of_the_cantilever_with_its_tip_mass() {
    let mu = 0.2 / 0.4065;
    let exact = crate::support::exact_frequencies(1.0, 0.4065, 7.9875, 0.2, 20.0);
    let src = cantilever(5, &format!("{{tip_mass_ratio: {mu:?}}}"));
    let w = frequencies(&src);
    for k in 0..5 {
        assert!(
            (w[k] - exact[k]).abs() < 1e-9 * exact[k],
            "mode {}: {} vs {}",
            k + 1,
            w[k],
            exact[k]
        );
    }
    let bare = frequencies(&cantilever(5, "clamped_free"));
    assert!(
        (bare[0] - exact[0]).abs() > 1e-6 * exact[0],
        "{} {}",
        bare[0],
        exact[0]
    );
    let mut m = kanegen_frontend::model::load(&src, "models/tipmass.yaml").unwrap();
    let eq = kanegen_derive::kane::derive(&mut m);
    let vals = m.default_symbol_values();
    let mut ev = Evaluator::new(&m.arena, &vals);
    let mm: Vec<Vec<f64>> = eq
        .mass_matrix
        .iter()
        .map(|r| r.iter().map(|&e| ev.eval(e)).collect())
        .collect();
    for (i, row) in mm.iter().enumerate() {
        for (j, x) in row.iter().enumerate() {
            if i != j {
                assert!(x.abs() < 1e-12 * row[i], "M[{i}][{j}] = {x}");
            }
        }
    }
}

/// Pinned-free and free-free eigenfunctions are the exact modes of their beams: a beam on
/// a frictionless pin (a revolute joint, nothing else) with `pinned_free` shapes, and a
/// free-floating beam (in-plane translations and rotation free) with `free_free` shapes,
/// have the exact frequencies `β_k² √(EI/(ρL⁴))` for every mode count (the rigid motions
/// decouple: the shapes are orthogonal to them), where clamped-free shapes only converge
/// to them from above.
#[test]
fn pinned_free_and_free_free_shapes_give_the_exact_frequencies_of_those_beams() {
    let (l, rho, ei) = (1.5f64, 0.8, 12.0);
    let unit = (ei / (rho * l.powi(4))).sqrt();
    for (joint, shapes, rigid, roots) in [
        (
            "{name: pin, kind: revolute, parent: ground, child: beam, axis: z, coordinate: th}",
            "pinned_free",
            1,
            [
                3.926_602_312_047_919,
                7.068_582_745_628_732,
                10.210_176_122_813_03,
            ],
        ),
        (
            "{name: float, kind: compliant, parent: ground, child: beam, coordinates: {sx: x, sy: y, az: th}}",
            "free_free",
            3,
            [
                4.730_040_744_862_704,
                7.853_204_624_095_838,
                10.995_607_838_001_67,
            ],
        ),
    ] {
        let with = |shapes: &str, n: usize| {
            let src = format!(
                "parameters: {{L: {l}, rho: {rho}, EI: {ei}}}\nbodies:\n  - name: beam\n    beam: {{length: L, mass_per_length: rho, EI: EI, modes: {n}, shapes: {shapes}, foreshortening: false}}\njoints:\n  - {joint}\n"
            );
            let w = frequencies(&src);
            let elastic: Vec<f64> = w.iter().copied().filter(|x| *x > 1e-3).collect();
            assert_eq!(w.len() - elastic.len(), rigid, "{shapes}: {w:?}");
            elastic
        };
        for n in [1, 3] {
            let w = with(shapes, n);
            for (k, wk) in w.iter().enumerate() {
                let exact = roots[k] * roots[k] * unit;
                assert!(
                    ((wk - exact) / exact).abs() < 1e-10,
                    "{shapes} {n} modes, mode {k}: {wk} vs {exact}"
                );
            }
        }
        // Clamped-free shapes on the same beam: above, not equal.
        let w = with("clamped_free", 3);
        let exact = roots[0] * roots[0] * unit;
        assert!(
            w[0] > exact * (1.0 + 1e-6),
            "{shapes}: clamped-free {} vs {exact}",
            w[0]
        );
    }
}

/// The rotary inertia of the cross-sections (`rotary_inertia: j`, a Rayleigh beam): the
/// kinetic energy grows by exactly `½ Σ_p ∫ j_p (ω·n_p + θ̇_p(x))² dx` (each plane's
/// sections turn with the frame and by their slope), computed here by quadrature of the
/// shapes, through the derivation's energy, its mass matrix and the generic solver's;
/// the derivation and the generic solver agree on a hub-and-beam model with a mount and
/// a two-plane beam; undamped, the energy stays; and the sections' inertia lowers the
/// bending frequencies.
#[test]
fn rotary_inertia_of_the_sections_adds_its_kinetic_energy() {
    use kanegen::generic::GenericModel;
    use kanegen_frontend::symbolic::Evaluator;
    let src = |rotary: &str| {
        format!(
            "parameters: {{L: 1.2, rho: 0.7, EIy: 30, EIz: 12, j1: 0.004, j2: 0.007}}\nbodies:\n  - {{name: hub, mass: 1, inertia: [0.1, 0.2, 0.3]}}\n  - name: arm\n    beam: {{length: L, mass_per_length: rho, EI: [EIy, EIz], deflection: [y, z], modes: [2, 2]{rotary}}}\n  - {{name: tip, mass: 0.2, inertia: [0.01, 0.02, 0.03]}}\njoints:\n  - {{name: base, kind: gimbal, parent: ground, child: hub, coordinates: [a, b, c]}}\n  - {{name: root, kind: fixed, parent: hub, child: arm, origin: [0.1, 0, 0]}}\n  - {{name: wrist, kind: revolute, parent: arm, child: tip, axis: x, coordinate: ph, at: L}}\n"
        )
    };
    let (with, without) = (src(", rotary_inertia: [j1, j2]"), src(""));
    let w = crate::generic::agrees_with_symbolic(&with, 97);
    println!("rotary inertia: M {:.1e}, f {:.1e}", w.m, w.f);
    let load = |s: &str| kanegen_frontend::model::load(s, "models/rotary.yaml").unwrap();
    let (mw, mo) = (load(&with), load(&without));
    let p: Vec<f64> = mw.params.iter().map(|p| p.default).collect();
    let mut gw = GenericModel::new(&mw, &p).unwrap();
    let mut go = GenericModel::new(&mo, &p).unwrap();
    let mut mw_sym = load(&with);
    let eq = kanegen_derive::kane::derive(&mut mw_sym);
    let shapes = &mw.beams[0].shapes;
    let (l, j) = (1.2, [0.004, 0.007]);
    let mut rng = crate::support::Rng::new(98);
    for _ in 0..10 {
        let q = rng.vec(8, -0.6, 0.6);
        let qd = rng.vec(8, -1.5, 1.5);
        // ω of the beam's frame in its own axes: the gimbal's, through the hub (the root
        // is not turned).
        let mut rb = vec![[[0.0; 3]; 3]; 3];
        gw.body_rotations(&q, &mut rb);
        let mut wb = vec![[0.0; 3]; 3];
        gw.body_angular_velocities(&q, &qd, &mut wb);
        let r = rb[1];
        let om: Vec<f64> = (0..3)
            .map(|i| (0..3).map(|k| r[k][i] * wb[1][k]).sum())
            .collect();
        // Sections: plane 1 (modes u1 u2, coordinates 4, 5) turn about z, plane 2 (u3 u4,
        // 6, 7) about −y.
        let mut extra = 0.0;
        for (k, &(x, wgt)) in kanegen_frontend::shapes::Shapes::composite_rule()
            .iter()
            .enumerate()
        {
            let _ = k;
            let rate = |i: usize| shapes.shape(i, 1, x) / l;
            let t1 = om[2] + rate(0) * qd[4] + rate(1) * qd[5];
            let t2 = -om[1] + rate(2) * qd[6] + rate(3) * qd[7];
            extra += 0.5 * wgt * l * (j[0] * t1 * t1 + j[1] * t2 * t2);
        }
        let dt = gw.kinetic_energy(&q, &qd) - go.kinetic_energy(&q, &qd);
        assert!(
            (dt - extra).abs() < 1e-12 * extra.abs().max(1e-3),
            "generic: {dt} vs {extra}"
        );
        let mut vals = mw_sym.default_symbol_values();
        for k in 0..8 {
            vals[mw_sym.coords[k].q.index()] = q[k];
            vals[mw_sym.coords[k].u.index()] = qd[k];
        }
        let mut ev = Evaluator::new(&mw_sym.arena, &vals);
        let t_sym = ev.eval(eq.kinetic_energy);
        let t_m: f64 = (0..8)
            .map(|a| {
                (0..8)
                    .map(|b| qd[a] * ev.eval(eq.mass_matrix[a][b]) * qd[b])
                    .sum::<f64>()
            })
            .sum::<f64>()
            * 0.5;
        let tw = gw.kinetic_energy(&q, &qd);
        assert!((t_sym - tw).abs() < 1e-12 * tw, "derived T {t_sym} vs {tw}");
        assert!((t_m - tw).abs() < 1e-12 * tw, "½ q̇ᵀ M q̇ {t_m} vs {tw}");
    }
    // Undamped and unloaded, the energy stays (the gyroscopic terms do no work).
    let drift = crate::support::energy_drift_of_run(
        "rotary",
        &with,
        "{a: 0.2, b: -0.3, c_d: 2, a_d: 1, u1: 0.05, u3: -0.04, ph_d: 3}",
        1.0,
    );
    assert!(drift < 1e-8, "energy drift {drift:e}");
    // A cantilever's bending frequencies drop with the sections' inertia, the higher
    // modes more (their slopes are larger).
    let cantilever = |rotary: &str| {
        format!(
            "parameters: {{L: 1.0, rho: 0.4, EI: 8}}\nbodies:\n  - name: beam\n    beam: {{length: L, mass_per_length: rho, EI: EI, modes: 3, foreshortening: false{rotary}}}\njoints:\n  - {{name: clamp, kind: fixed, parent: ground, child: beam}}\n"
        )
    };
    let (w0, w1) = (
        frequencies(&cantilever("")),
        frequencies(&cantilever(", rotary_inertia: 0.0004")),
    );
    let drop: Vec<f64> = w0.iter().zip(&w1).map(|(a, b)| (a - b) / a).collect();
    assert!(
        drop[0] > 0.0 && drop[0] < drop[1] && drop[1] < drop[2],
        "{drop:?}"
    );
}

/// An axial tip load stiffens or softens a beam through its foreshortening: a dead
/// compressive force `P` on the tip's material point of a cantilever gives the generalized
/// forces `P Σ_j B_kj(l) u_j`, so the column buckles where `K − P B(l)` turns singular.
/// With six clamped-free modes the smallest such `P` is Euler's `π² EI / (4 l²)` to 3e-4
/// (from above, as Ritz must), and the first frequency falls to zero there.
#[test]
fn an_axial_tip_load_buckles_the_cantilever_at_eulers_load() {
    let (l, ei) = (1.3f64, 9.0f64);
    let src = format!(
        "parameters: {{L: {l}, EI: {ei}}}\ninputs: [P]\nbodies:\n  - name: beam\n    beam: {{length: L, mass_per_length: 0.6, EI: EI, modes: 6}}\njoints:\n  - {{name: clamp, kind: fixed, parent: ground, child: beam}}\nforces:\n  - {{body: beam, at: L, force: [-P, 0, 0]}}\n"
    );
    let spec = kanegen_frontend::model::load(&src, "tests/column.yaml").unwrap();
    let mut g = kanegen::generic::GenericModel::new(&spec, &[l, ei]).unwrap();
    let n = g.n_q();
    let stiffness = |g: &mut kanegen::generic::GenericModel, p: f64| {
        let h = 1e-6;
        let zero = vec![0.0; n];
        DMatrix::from_fn(n, n, |i, j| {
            let (mut qp, mut qm) = (zero.clone(), zero.clone());
            qp[j] = h;
            qm[j] = -h;
            let (mut fp, mut fm) = (vec![0.0; n], vec![0.0; n]);
            g.forcing(0.0, &qp, &zero, &[p], &mut fp);
            g.forcing(0.0, &qm, &zero, &[p], &mut fm);
            -(fp[i] - fm[i]) / (2.0 * h)
        })
    };
    let k0 = stiffness(&mut g, 0.0);
    let b = &k0 - stiffness(&mut g, 1.0);
    // Smallest P with (K0 − P B) v = 0: the largest eigenvalue 1/P of K0⁻¹ B.
    let li = k0.clone().cholesky().unwrap().l().try_inverse().unwrap();
    let s = &li * &b * li.transpose();
    let s = (&s + s.transpose()) * 0.5;
    let mu = s
        .symmetric_eigen()
        .eigenvalues
        .iter()
        .copied()
        .fold(f64::MIN, f64::max);
    let p_cr = 1.0 / mu;
    let euler = std::f64::consts::PI.powi(2) * ei / (4.0 * l * l);
    let err = (p_cr - euler) / euler;
    // Ritz from above; the vibration modes' zero tip shear converges slowly towards the
    // buckled shape's (measured: 3.0e-4 with six modes).
    assert!(
        err > -1e-12 && err < 5e-4,
        "P_cr {p_cr} vs Euler {euler} ({err:e})"
    );
    // The squared first frequency: at half the load it drops, at the load it is zero.
    let mut mm = vec![0.0; n * n];
    g.mass_matrix(&vec![0.0; n], &mut mm);
    let m = DMatrix::from_row_slice(n, n, &mm);
    let li = m.cholesky().unwrap().l().try_inverse().unwrap();
    let mut w = |p: f64| {
        let k = stiffness(&mut g, p);
        let s = &li * k * li.transpose();
        let s = (&s + s.transpose()) * 0.5;
        s.symmetric_eigen()
            .eigenvalues
            .iter()
            .copied()
            .fold(f64::MAX, f64::min)
    };
    let (w0, w_half, w_cr) = (w(0.0), w(0.5 * p_cr), w(p_cr));
    assert!(w_half < 0.6 * w0 && w_half > 0.4 * w0, "{w0} {w_half}");
    assert!(w_cr.abs() < 1e-6 * w0, "{w_cr} of {w0}");
}

/// `jacobians: auto` (the default) forms the Jacobians symbolically for equations of
/// ordinary size and by central differences at run time for very big ones: a cantilever
/// of 12 modes on a hub (49,000 nodes) gets numerical Jacobians, the same clamped
/// (26,000) and every shipped model symbolic ones, and an explicit `symbolic` is kept.
#[test]
fn auto_jacobians_are_numerical_only_for_very_big_equations() {
    let beam = |joint: &str, extra: &str| {
        format!(
            "{extra}parameters: {{L: 1.0, rho: 0.5, EI: 10.0}}\nbodies:\n  - name: beam\n    beam: {{length: L, mass_per_length: rho, EI: EI, modes: 12}}\njoints:\n  - {joint}\n"
        )
    };
    let hub = "{name: hub, kind: revolute, parent: ground, child: beam, axis: z, coordinate: th}";
    let clamp = "{name: clamp, kind: fixed, parent: ground, child: beam}";
    let method = |src: &str| {
        let text = kanegen_derive::generate(src, "models/b12.yaml").unwrap();
        let line = text
            .lines()
            .find(|l| l.contains("pub const LINEARIZATION_METHOD"))
            .unwrap()
            .to_owned();
        line.contains("central differences")
    };
    assert!(method(&beam(hub, "")), "a 12-mode beam on a hub: numerical");
    assert!(!method(&beam(clamp, "")), "clamped: symbolic");
    assert!(
        !method(&beam(hub, "jacobians: symbolic\n")),
        "asked for: symbolic"
    );
    for m in kanegen_models::MODELS {
        if m.source().contains("jacobians:") {
            continue;
        }
        let b = m.bind(&m.default_parameters());
        assert!(
            b.linearization_method().contains("symbolic"),
            "{}",
            m.name()
        );
    }
}
