//! Bad model files get clear, located errors (file, line, field, why), never a panic.

const GOOD: &str = "\
parameters:
  m: 1.0
  l: 2.0
bodies:
  - name: arm
    mass: m
    com: [l/2, 0, 0]
    inertia: [0, m*l^2/12, m*l^2/12]
joints:
  - name: pin
    kind: revolute
    parent: ground
    child: arm
    coordinate: q
";

fn errors_of(src: &str) -> kanegen_frontend::ModelErrors {
    match kanegen_derive::generate(src, "models/bad.yaml") {
        Ok(_) => panic!("model was accepted:\n{src}"),
        Err(e) => e,
    }
}

/// Each case: a replacement applied to the good model, and fragments the error must show.
const CASES: &[(&str, &str, &[&str])] = &[
    (
        "    mass: m\n",
        "    mas: m\n",
        &[
            "unknown field `mas`",
            "did you mean `mass`",
            "bodies[0].mas",
            "bad.yaml:6:5",
        ],
    ),
    (
        "    child: arm\n",
        "    child: amr\n",
        &[
            "unknown child body `amr`",
            "did you mean `arm`",
            "joints[0].child",
            "bad.yaml:13:12",
        ],
    ),
    (
        "    mass: m\n",
        "    mass: -m\n",
        &["mass of body `arm` is -1", "must be positive"],
    ),
    (
        "    mass: m\n",
        "    mass: m*(2\n",
        &["in formula `m*(2`", "expected `)`"],
    ),
    (
        "    mass: m\n",
        "    mass: mm\n",
        &["unknown name `mm`", "did you mean `m`"],
    ),
    (
        "    mass: m\n",
        "    mass: m/(l-2)\n",
        &["not finite at the default parameters"],
    ),
    ("  m: 1.0\n", "  m: 1.0/0\n", &["division by zero"]),
    (
        "  m: 1.0\n",
        "  m: l\n",
        &["parameter defaults must be numbers"],
    ),
    (
        "inertia: [0, m*l^2/12, m*l^2/12]",
        "inertia: [1, 1, 5]",
        &["triangle inequality"],
    ),
    (
        "inertia: [0, m*l^2/12, m*l^2/12]",
        "inertia: [[1, 2, 0], [2, 1, 0], [0, 0, 1]]",
        &["not physical", "negative"],
    ),
    (
        "inertia: [0, m*l^2/12, m*l^2/12]",
        "inertia: [[1, 0.5, 0], [0, 1, 0], [0, 0, 1]]",
        &["not symmetric"],
    ),
    (
        "    kind: revolute\n",
        "    kind: revolut\n",
        &["unknown joint kind `revolut`", "did you mean `revolute`"],
    ),
    ("    coordinate: q\n", "", &["needs a `coordinate`"]),
    (
        "    coordinate: q\n",
        "    coordinate: m\n",
        &["name `m` is defined twice"],
    ),
    (
        "    parent: ground\n",
        "    parent: arm\n",
        &["joins body `arm` to itself"],
    ),
    ("  l: 2.0\n", "  l: [2.0\n", &["YAML syntax error"]),
    (
        "    com: [l/2, 0, 0]\n",
        "    com: [l/2, 0]\n",
        &["must have 3 entries", "bodies[0].com"],
    ),
    (
        "    com: [l/2, 0, 0]\n",
        "    com: 3\n",
        &["must be a list"],
    ),
    (
        "    kind: revolute\n",
        "    kind: revolute\n    axis: w\n",
        &["`w` is not an axis"],
    ),
    (
        "    kind: revolute\n",
        "    kind: revolute\n    coordinates: [a, b]\n",
        &["does not apply to a `revolute` joint"],
    ),
    (
        "joints:\n",
        "forces:\n  - {body: ground, force: [1, 0, 0]}\njoints:\n",
        &["a force on `ground` does nothing", "forces[0].body"],
    ),
    (
        "joints:\n",
        "locked: {t: 0.2}\njoints:\n",
        &["`t` is reserved"],
    ),
    (
        "    kind: revolute\n    parent: ground\n    child: arm\n    coordinate: q\n",
        "    kind: custom\n    parent: ground\n    child: arm\n    motions:\n      - rotate: {axis: z, angle: 0.1, spring: 3}\n      - rotate: {axis: z, coordinate: q}\n",
        &["`spring` needs a degree of freedom"],
    ),
];

#[test]
fn bad_models_give_located_errors() {
    for (from, to, fragments) in CASES {
        assert!(GOOD.contains(from), "case does not apply: {from:?}");
        let src = GOOD.replacen(from, to, 1);
        let e = errors_of(&src);
        let text = format!("{e}\n{}", e.short());
        for f in *fragments {
            assert!(text.contains(f), "expected `{f}` in:\n{text}");
        }
    }
}

#[test]
fn the_good_model_is_accepted() {
    kanegen_derive::generate(GOOD, "models/good.yaml").unwrap();
}

#[test]
fn structural_errors() {
    let two_parents = format!(
        "{GOOD}  - name: again\n    kind: revolute\n    parent: ground\n    child: arm\n    coordinate: q2\n"
    );
    assert!(
        errors_of(&two_parents)
            .to_string()
            .contains("body `arm` has two parent joints")
    );
    let loop_model = "\
bodies:
  - {name: a, mass: 1}
  - {name: b, mass: 1}
joints:
  - {name: ab, kind: revolute, parent: a, child: b, coordinate: q1}
  - {name: ba, kind: revolute, parent: b, child: a, coordinate: q2}
";
    assert!(errors_of(loop_model).to_string().contains("closed loop"));
    let detached = GOOD.replace("bodies:\n", "bodies:\n  - {name: lost, mass: 1}\n");
    assert!(
        errors_of(&detached)
            .to_string()
            .contains("body `lost` has no joint to a parent")
    );
    assert!(errors_of("").to_string().contains("the file is empty"));
    assert!(
        errors_of("bodies: []\n")
            .to_string()
            .contains("missing the field `joints`")
    );
    let fixed_only = GOOD
        .replace("    kind: revolute\n", "    kind: fixed\n")
        .replace("    coordinate: q\n", "");
    assert!(
        errors_of(&fixed_only)
            .to_string()
            .contains("no degrees of freedom")
    );
}

#[test]
fn every_error_is_reported_not_just_the_first() {
    let src = GOOD
        .replace("    mass: m\n", "    mass: -m\n    colour: red\n")
        .replace("    child: arm\n", "    child: arn\n");
    let e = errors_of(&src);
    assert_eq!(e.errors.len(), 3, "{e}");
}

#[test]
fn hostile_yaml_is_bounded() {
    let mut bomb = String::from("a0: &a0 [x, x, x, x, x, x, x, x, x, x]\n");
    for i in 1..12 {
        let p = i - 1;
        bomb += &format!(
            "a{i}: &a{i} [*a{p}, *a{p}, *a{p}, *a{p}, *a{p}, *a{p}, *a{p}, *a{p}, *a{p}, *a{p}]\n"
        );
    }
    // The refusal itself shows that expansion stopped at the limit (unbounded, this file
    // expands to 10^12 nodes); no clock is needed.
    assert!(
        errors_of(&bomb)
            .to_string()
            .contains("expands to more than")
    );
    let deep = format!("bodies: {}{}\n", "[".repeat(500), "]".repeat(500));
    assert!(errors_of(&deep).to_string().contains("nesting deeper"));
}

#[test]
fn rendered_error_snapshot() {
    let src = GOOD.replace("    child: arm\n", "    child: forearm\n");
    insta::assert_snapshot!(errors_of(&src).to_string());
}
