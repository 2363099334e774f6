//! `kanegen derive MODEL --format sympy` round-trips through SymPy: for every built-in
//! model, the document is parsed by `tools/sympy/kanegen_sympy.py` (one Python process
//! for all models), its mass matrix, forcing, kinematic equations, dependent speeds and
//! energies are lambdified and evaluated at seeded random states and parameters away
//! from the defaults, and compared with the generated model through the runtime traits.

use std::io::Write as _;
use std::path::Path;
use std::process::{Command, Stdio};

use kanegen_models::MODELS;
use serde_json::{Value, json};

use crate::support::{Rng, kanegen, rel_diff, tool};

/// Random states and parameter sets per model.
const CASES: usize = 4;
/// The largest relative difference allowed (norm-wise, per quantity).
const TOLERANCE: f64 = 1e-10;

/// Coordinates that must stay small for the state to be physical: modal coordinates of
/// beams and absorber displacements.
fn small_coordinates(model: &kanegen_frontend::model::ModelSpec) -> Vec<bool> {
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

/// The Python interpreter with SymPy and NumPy, or `None` (after a message) when there is
/// none; under `KANEGEN_REQUIRE_TOOLS` a missing one fails the test.
fn python_with_sympy(script: &Path) -> Option<std::path::PathBuf> {
    let python = tool("KANEGEN_PYTHON", "python3")?;
    let ok = Command::new(&python)
        .arg(script)
        .arg("--check-sympy")
        .output()
        .is_ok_and(|o| o.status.success());
    if !ok {
        assert!(
            std::env::var_os("KANEGEN_REQUIRE_TOOLS").is_none(),
            "{} cannot import sympy and numpy (run .ci/setup)",
            python.display()
        );
        eprintln!(
            "skipped: {} cannot import sympy and numpy (see .ci/setup)",
            python.display()
        );
        return None;
    }
    Some(python)
}

/// Runs `tools/sympy/roundtrip.py` on `jobs`: one result a model.
fn round_trip(python: &Path, script: &Path, jobs: Vec<Value>) -> Vec<Value> {
    let mut child = Command::new(python)
        .arg(script)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("python runs");
    child
        .stdin
        .take()
        .unwrap()
        .write_all(Value::Array(jobs).to_string().as_bytes())
        .unwrap();
    let out = child.wait_with_output().unwrap();
    assert!(
        out.status.success(),
        "the round trip failed:\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout)
        .lines()
        .map(|l| serde_json::from_str(l).expect("one JSON line per model"))
        .collect()
}

/// The numbers of a JSON array.
fn nums(v: &Value) -> Vec<f64> {
    (v.as_array().expect("an array").iter())
        .map(|x| x.as_f64().expect("a finite number"))
        .collect()
}

#[test]
fn every_built_in_model_round_trips_through_sympy() {
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tools/sympy/roundtrip.py");
    let Some(python) = python_with_sympy(&script) else {
        return;
    };
    let start = std::time::Instant::now();
    let dir = std::env::temp_dir().join(format!("kanegen-sympy-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    // The documents (through the command line) and the cases, in Rust.
    let mut jobs = Vec::new();
    let mut states = Vec::new();
    for (k, gm) in MODELS.iter().enumerate() {
        let out = kanegen(&["derive", gm.name(), "--format", "sympy"]);
        assert!(
            out.status.success(),
            "{}: {}",
            gm.name(),
            String::from_utf8_lossy(&out.stderr)
        );
        let path = dir.join(format!("{}.json", gm.name()));
        std::fs::write(&path, &out.stdout).unwrap();
        let spec = kanegen_frontend::model::load(gm.source(), gm.origin()).unwrap();
        let small = small_coordinates(&spec);
        let mut rng = Rng::new(0x5379_6d50_7900 + k as u64);
        let defaults = gm.default_parameters();
        let mut cases = Vec::new();
        for _ in 0..CASES {
            let params: Vec<f64> = defaults.iter().map(|d| d * rng.uniform(0.8, 1.2)).collect();
            let bound = gm.bind(&params);
            let mut q: Vec<f64> = (small.iter())
                .map(|&s| {
                    if s {
                        rng.uniform(-0.05, 0.05)
                    } else {
                        rng.uniform(-1.0, 1.0)
                    }
                })
                .collect();
            bound.normalize(&mut q);
            let qd = rng.vec(gm.speeds().len(), -1.0, 1.0);
            let u = rng.vec(gm.inputs().len(), -5.0, 5.0);
            let t = rng.uniform(0.0, 10.0);
            cases.push(json!({"t": t, "q": q, "u": qd, "inputs": u, "params": params}));
            states.push((k, bound, t, q, qd, u));
        }
        jobs.push(json!({"name": gm.name(), "document": path, "cases": cases}));
    }
    let results = round_trip(&python, &script, jobs);
    std::fs::remove_dir_all(&dir).ok();
    assert_eq!(results.len(), MODELS.len(), "one result per model");
    let mut states = states.into_iter();
    let mut inline = 0;
    for (k, (gm, res)) in MODELS.iter().zip(&results).enumerate() {
        assert_eq!(res["name"], gm.name());
        let (n, nq, nd) = (
            gm.speeds().len(),
            gm.coordinates().len(),
            gm.dependent_speeds().len(),
        );
        let mut worst = [0.0f64; 5];
        for (case, r) in res["cases"].as_array().unwrap().iter().enumerate() {
            let (kk, bound, t, q, qd, u) = states.next().unwrap();
            assert_eq!(kk, k);
            let (mut m, mut f) = (vec![0.0; n * n], vec![0.0; n]);
            bound.mass_matrix(&q, &mut m);
            bound.forcing(t, &q, &qd, &u, &mut f);
            let mut kin = vec![0.0; nq];
            bound.kinematics(&q, &qd, &mut kin);
            let mut dep = vec![0.0; nd];
            bound.dependent_speeds(t, &q, &qd, &mut dep);
            let energies = [bound.kinetic_energy(&q, &qd), bound.potential_energy(&q)];
            let sympy_energies = [
                r["kinetic"].as_f64().unwrap(),
                r["potential"].as_f64().unwrap(),
            ];
            let d = [
                rel_diff(&nums(&r["M"]), &m),
                rel_diff(&nums(&r["f"]), &f),
                rel_diff(&nums(&r["kinematics"]), &kin),
                if nd == 0 {
                    0.0
                } else {
                    rel_diff(&nums(&r["dependent"]), &dep)
                },
                rel_diff(&sympy_energies, &energies),
            ];
            for (w, x) in worst.iter_mut().zip(d) {
                *w = w.max(x);
            }
            if !r["M_inline"].is_null() {
                inline += 1;
                let (dm, df) = (
                    rel_diff(&nums(&r["M_inline"]), &m),
                    rel_diff(&nums(&r["f_inline"]), &f),
                );
                assert!(
                    dm <= TOLERANCE && df <= TOLERANCE,
                    "{}: M and f of load() with the temporaries and constants written in: {dm:.1e}, {df:.1e}",
                    gm.name()
                );
            }
            assert!(
                d.iter().all(|&x| x <= TOLERANCE),
                "{} case {case}: relative differences M {:.1e}, f {:.1e}, kinematics {:.1e}, \
                 dependent speeds {:.1e}, energies {:.1e}\nq {q:?}\nqd {qd:?}\nt {t}\n\
                 sympy M {}\nmodel M {m:?}\nsympy f {}\nmodel f {f:?}",
                gm.name(),
                d[0],
                d[1],
                d[2],
                d[3],
                d[4],
                r["M"],
                r["f"],
            );
        }
        println!(
            "{}: worst relative difference over {CASES} cases: M {:.1e}, f {:.1e}, kinematics {:.1e}, dependent speeds {:.1e}, energies {:.1e} (sympy {:.2} s)",
            gm.name(),
            worst[0],
            worst[1],
            worst[2],
            worst[3],
            worst[4],
            res["seconds"].as_f64().unwrap_or(f64::NAN)
        );
    }
    assert!(
        inline >= 8,
        "the expressions as load() writes them in, checked for {inline} models only"
    );
    println!(
        "round trip of {} models in {:.1?} ({inline} also with the temporaries and constants written in)",
        MODELS.len(),
        start.elapsed()
    );
}

/// The piecewise model of `tests/all/piecewise.rs` (`ramp`, `step`, `sign`, `abs`, `min`,
/// `max`, `clamp`, `atan2`, `if`) with parameters renamed to a Python keyword and to
/// SymPy's own names (`lambda`, `I`, `E`, `beta`): every expression parses, the names
/// are renamed where SymPy would read them as its own (`lambda_`, `I_`, `E_`; `beta`
/// stays, a symbol through the document's names) and the functions are the runtime's,
/// against the numeric solver at random states.
#[test]
fn piecewise_functions_and_awkward_names_round_trip() {
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tools/sympy/roundtrip.py");
    let Some(python) = python_with_sympy(&script) else {
        return;
    };
    let text = crate::piecewise::PIECEWISE
        .replace("umax", "lambda")
        .replace("F0", "I")
        .replace("t0", "E")
        .replace("t1", "beta");
    let dir = std::env::temp_dir().join(format!("kanegen-sympy-pw-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let model_path = dir.join("awkward.yaml");
    std::fs::write(&model_path, &text).unwrap();
    let out = kanegen(&["derive", model_path.to_str().unwrap(), "--format", "sympy"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let doc: Value = serde_json::from_slice(&out.stdout).expect("one JSON document");
    let symbols: Vec<&str> = doc["parameters"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| p["symbol"].as_str().unwrap())
        .collect();
    assert!(
        symbols.contains(&"lambda_") && symbols.contains(&"I_") && symbols.contains(&"E_"),
        "{symbols:?}"
    );
    let functions: Vec<&str> = doc["functions"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| f["name"].as_str().unwrap())
        .collect();
    assert!(functions.contains(&"ramp"), "{functions:?}");
    let doc_path = dir.join("awkward.json");
    std::fs::write(&doc_path, &out.stdout).unwrap();
    let spec = kanegen_frontend::model::load(&text, "awkward.yaml").unwrap();
    let defaults: Vec<f64> = spec.params.iter().map(|p| p.default).collect();
    let mut rng = Rng::new(0x5049_4543_4557);
    let mut cases = Vec::new();
    let mut states = Vec::new();
    for _ in 0..40 {
        let params: Vec<f64> = defaults.iter().map(|d| d * rng.uniform(0.8, 1.2)).collect();
        let q = rng.vec(2, -1.5, 1.5);
        let qd = rng.vec(2, -2.0, 2.0);
        let u = rng.vec(1, -5.0, 5.0);
        let t = rng.uniform(0.0, 4.0);
        cases.push(json!({"t": t, "q": q, "u": qd, "inputs": u, "params": params}));
        states.push((params, t, q, qd, u));
    }
    let job = json!({"name": "awkward", "document": doc_path, "cases": cases});
    let results = round_trip(&python, &script, vec![job]);
    std::fs::remove_dir_all(&dir).ok();
    let mut worst = [0.0f64; 3];
    for (r, (params, t, q, qd, u)) in results[0]["cases"].as_array().unwrap().iter().zip(states) {
        let mut g = kanegen::generic::GenericModel::new(&spec, &params).unwrap();
        let (mut m, mut f) = (vec![0.0; 4], vec![0.0; 2]);
        g.mass_matrix_and_forcing(t, &q, &qd, &u, &mut m, &mut f);
        let ke = g.kinetic_energy(&q, &qd);
        let d = [
            rel_diff(&nums(&r["M"]), &m),
            rel_diff(&nums(&r["f"]), &f),
            rel_diff(&[r["kinetic"].as_f64().unwrap()], &[ke]),
        ];
        assert!(
            d.iter().all(|&x| x <= TOLERANCE),
            "q {q:?} qd {qd:?} t {t} params {params:?}: {d:?}\nsympy f {}\nsolver f {f:?}",
            r["f"]
        );
        for (w, x) in worst.iter_mut().zip(d) {
            *w = w.max(x);
        }
    }
    println!(
        "piecewise model with awkward names: worst relative difference M {:.1e}, f {:.1e}, kinetic energy {:.1e}",
        worst[0], worst[1], worst[2]
    );
}

/// The document's definitions of `ramp` and its derivatives, read by SymPy, against the
/// runtime's `ramp_derivative` below, inside and above the transition and at its ends.
#[test]
fn ramp_definitions_are_the_runtimes() {
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tools/sympy/roundtrip.py");
    let Some(python) = python_with_sympy(&script) else {
        return;
    };
    let mut rng = Rng::new(0x7261_6d70);
    let mut points = vec![[0.5, 0.5, 2.5], [2.5, 0.5, 2.5], [-1.0, -0.5, 0.25]];
    for _ in 0..20 {
        let a = rng.uniform(-2.0, 2.0);
        let b = a + rng.uniform(0.1, 3.0);
        points.push([rng.uniform(a - 1.0, b + 1.0), a, b]);
    }
    let jobs: Vec<Value> = (0..=6)
        .map(|k| {
            json!({
                "args": ["x", "a", "b"],
                "definition": kanegen_derive::sympy::ramp_definition(k),
                "points": points,
            })
        })
        .collect();
    let mut child = Command::new(&python)
        .arg(&script)
        .arg("--functions")
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("python runs");
    child
        .stdin
        .take()
        .unwrap()
        .write_all(Value::Array(jobs).to_string().as_bytes())
        .unwrap();
    let out = child.wait_with_output().unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let lines: Vec<Vec<f64>> = String::from_utf8_lossy(&out.stdout)
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(lines.len(), 7);
    for (k, values) in lines.iter().enumerate() {
        let want: Vec<f64> = (points.iter())
            .map(|p| kanegen_runtime::formula::ramp_derivative(k as u32, p[0], p[1], p[2]))
            .collect();
        let d = rel_diff(values, &want);
        assert!(
            d < 1e-12,
            "{}: {values:?} against {want:?}",
            kanegen_derive::sympy::ramp_name(k as u8)
        );
    }
}

/// `--format sympy` writes the exact equations only: with a truncation, the tables or the
/// counts it is an error that says so; `--json` changes nothing.
#[test]
fn sympy_format_refuses_the_other_outputs() {
    for extra in [
        &["--small", "q2"][..],
        &["--order", "2"],
        &["--stats"],
        &["--partials"],
    ] {
        let mut args = vec!["derive", "double_pendulum", "--format", "sympy"];
        args.extend(extra);
        let err = crate::support::stderr(&kanegen(&args));
        assert!(err.contains("does not combine"), "{extra:?}: {err}");
    }
    let plain = kanegen(&["derive", "double_pendulum", "--format", "sympy"]);
    let json = kanegen(&["derive", "double_pendulum", "--format", "sympy", "--json"]);
    assert!(plain.status.success() && plain.stdout == json.stdout);
}
