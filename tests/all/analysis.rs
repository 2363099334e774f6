//! Analysis: the emitted Jacobians against finite differences, modes against the exact
//! beam theory, 1:2 tuning against the independent reference, sweeps (sharded and merged)
//! and the optimizer as a user runs them.

use std::path::Path;

use crate::reference::bian2017 as reference;
use crate::support::{Rng, exact_frequencies, json_of, kanegen, stderr};

/// A fresh folder under the target directory.
fn scratch(name: &str) -> std::path::PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("scratch folder");
    dir
}

/// The generated `linearization` of every built-in model against central differences of
/// its generated `dynamics`: `K = ∂(M q̈ − f)/∂q`, `C = ∂(M q̈ − f)/∂q̇` at random states,
/// rates, accelerations and inputs.
#[test]
fn emitted_jacobians_match_finite_differences_of_the_dynamics() {
    let mut rng = Rng::new(0x0011_ea12);
    for model in kanegen_models::MODELS {
        // Speeds that are not the rates (a quaternion base): tests/all/speeds.rs.
        if model.speeds() != model.coordinates() {
            continue;
        }
        let n = model.coordinates().len();
        let ni = model.inputs().len();
        let b = model.bind(&model.default_parameters());
        for _ in 0..5 {
            let q = rng.vec(n, -0.6, 0.6);
            let qd = rng.vec(n, -1.0, 1.0);
            let qdd = rng.vec(n, -1.0, 1.0);
            let u = rng.vec(ni, -1.0, 1.0);
            let t = 0.3;
            let residual = |q: &[f64], qd: &[f64]| -> Vec<f64> {
                let (mut m, mut f) = (vec![0.0; n * n], vec![0.0; n]);
                b.dynamics(t, q, qd, &u, &mut m, &mut f);
                (0..n)
                    .map(|i| (0..n).map(|j| m[i * n + j] * qdd[j]).sum::<f64>() - f[i])
                    .collect()
            };
            let (mut k, mut c) = (vec![0.0; n * n], vec![0.0; n * n]);
            b.linearization(t, &q, &qd, &qdd, &u, &mut k, &mut c);
            let h = 1e-6;
            let mut worst: f64 = 0.0;
            let scale = k.iter().chain(&c).fold(1e-3f64, |s, x| s.max(x.abs()));
            for col in 0..n {
                for (rate, jac) in [(false, &k), (true, &c)] {
                    let (mut qp, mut qm) = (q.clone(), q.clone());
                    let (mut dp, mut dm) = (qd.clone(), qd.clone());
                    if rate {
                        dp[col] += h;
                        dm[col] -= h;
                    } else {
                        qp[col] += h;
                        qm[col] -= h;
                    }
                    let (rp, rm) = (residual(&qp, &dp), residual(&qm, &dm));
                    for row in 0..n {
                        let fd = (rp[row] - rm[row]) / (2.0 * h);
                        worst = worst.max((jac[row * n + col] - fd).abs() / scale);
                    }
                }
            }
            assert!(
                worst < 1e-7,
                "{}: worst relative difference {worst:e}",
                model.name()
            );
            // The input matrix ∂f/∂u against central differences of the forcing.
            let mut bm = vec![0.0; n * ni];
            b.input_matrix(t, &q, &qd, &u, &mut bm);
            let bscale = bm.iter().fold(1e-3f64, |s, x| s.max(x.abs()));
            for k in 0..ni {
                let (mut up, mut um) = (u.clone(), u.clone());
                up[k] += h;
                um[k] -= h;
                let (mut fp, mut fm) = (vec![0.0; n], vec![0.0; n]);
                b.forcing(t, &q, &qd, &up, &mut fp);
                b.forcing(t, &q, &qd, &um, &mut fm);
                // A central difference of f errs by its rounding, ε |f| / h: large where a
                // stiff beam's modal forces are (k u ~ 1e5 for a sixth mode).
                let fscale = fp.iter().fold(0.0f64, |s, x| s.max(x.abs()));
                let rounding = 10.0 * f64::EPSILON * fscale / h / bscale;
                for i in 0..n {
                    let fd = (fp[i] - fm[i]) / (2.0 * h);
                    let d = (bm[i * ni + k] - fd).abs() / bscale;
                    assert!(
                        d < 1e-7 + rounding,
                        "{}: input matrix [{i}][{k}] off by {d:e}",
                        model.name()
                    );
                }
            }
        }
    }
}

#[test]
fn cantilever_modes_converge_to_the_exact_frequency_equation() {
    let exact = exact_frequencies(1.0, 0.4065, 7.9875, 0.2, 12.0);
    assert!(exact.len() >= 3, "{exact:?}");
    let v = json_of(&kanegen(&["modes", "cantilever_tip_mass", "--json"]));
    assert_eq!(v["jacobians"], "generated (symbolic Jacobians)");
    let w: Vec<f64> = v["undamped"]
        .as_array()
        .unwrap()
        .iter()
        .map(|m| m["omega"].as_f64().unwrap())
        .collect();
    // Three assumed modes: Rayleigh-Ritz converges from above, fast for the first mode.
    let err: Vec<f64> = (0..3).map(|i| (w[i] - exact[i]) / exact[i]).collect();
    assert!(err.iter().all(|&e| e >= -1e-12), "from above: {err:?}");
    assert!(err[0] < 5e-4 && err[1] < 2e-2 && err[2] < 0.2, "{err:?}");
    // The generic solver (a path that is not built in) gives the same modes numerically.
    let dir = scratch("cantilever_path");
    let path = dir.join("cantilever.yaml");
    let text = std::fs::read_to_string("models/cantilever_tip_mass.yaml").unwrap();
    std::fs::write(&path, text.replace("tip mass 0.2 kg", "tip mass of 0.2 kg")).unwrap();
    let g = json_of(&kanegen(&["modes", path.to_str().unwrap(), "--json"]));
    assert!(g["jacobians"].as_str().unwrap().starts_with("numerical"));
    for (i, m) in g["undamped"].as_array().unwrap().iter().enumerate() {
        let wg = m["omega"].as_f64().unwrap();
        assert!(
            (wg - w[i]).abs() < 1e-6 * w[i],
            "mode {i}: {wg} vs {}",
            w[i]
        );
    }
}

#[test]
fn modes_of_the_double_pendulum_hanging_match_the_closed_form() {
    // Hanging (q1 = -pi/2): M = [[8/3, 5/6], [5/6, 1/3]], K = g [[2, 1/2], [1/2, 1/2]] for
    // uniform rods of unit mass and length; ω² are the roots of det(K − ω² M) = 0.
    let v = json_of(&kanegen(&[
        "modes",
        "double_pendulum",
        "--at",
        &format!("q1={}", -std::f64::consts::FRAC_PI_2),
        "--json",
    ]));
    assert_eq!(v["locked"], serde_json::json!([]));
    let g: f64 = 9.81;
    let (a, b, d): (f64, f64, f64) = (8.0 / 3.0, 5.0 / 6.0, 1.0 / 3.0);
    let (k11, k12, k22) = (2.0 * g, 0.5 * g, 0.5 * g);
    // (a d − b²) λ² − (a k22 + d k11 − 2 b k12) λ + (k11 k22 − k12²) = 0.
    let qa = a * d - b * b;
    let qb = -(a * k22 + d * k11 - 2.0 * b * k12);
    let qc = k11 * k22 - k12 * k12;
    let disc = (qb * qb - 4.0 * qa * qc).sqrt();
    let exact = [
        ((-qb - disc) / (2.0 * qa)).sqrt(),
        ((-qb + disc) / (2.0 * qa)).sqrt(),
    ];
    for (i, m) in v["undamped"].as_array().unwrap().iter().enumerate() {
        let w = m["omega"].as_f64().unwrap();
        assert!(
            (w - exact[i]).abs() < 1e-12 * exact[i],
            "{w} vs {}",
            exact[i]
        );
    }
    // Upright it is unstable: ω² < 0 for a mode.
    let up = json_of(&kanegen(&[
        "modes",
        "double_pendulum",
        "--at",
        &format!("q1={}", std::f64::consts::FRAC_PI_2),
        "--json",
    ]));
    assert!(up["undamped"][0]["omega"].is_null());
    assert!(up["undamped"][0]["omega_squared"].as_f64().unwrap() < 0.0);
}

#[test]
#[allow(
    clippy::needless_range_loop,
    reason = "matrix products read clearest with indices"
)]
fn input_matrix_and_state_space_form() {
    // bian2017: the joint torques act on their own coordinates only.
    let v = json_of(&kanegen(&["modes", "bian2017", "--lock", "none", "--json"]));
    assert_eq!(v["inputs"], serde_json::json!(["tau1", "tau2"]));
    assert_eq!(
        v["input"],
        serde_json::json!([[1.0, 0.0], [0.0, 1.0], [0.0, 0.0], [0.0, 0.0]])
    );
    // A = [0 I; -M⁻¹K -M⁻¹C], B = [0; M⁻¹ ∂f/∂u]: B's lower half times M is ∂f/∂u.
    let m: Vec<Vec<f64>> = serde_json::from_value(v["mass"].clone()).unwrap();
    let b: Vec<Vec<f64>> = serde_json::from_value(v["state_space"]["b"].clone()).unwrap();
    let a: Vec<Vec<f64>> = serde_json::from_value(v["state_space"]["a"].clone()).unwrap();
    let n = m.len();
    assert_eq!((a.len(), b.len()), (2 * n, 2 * n));
    for (i, (ai, mi)) in a.iter().zip(&m).enumerate() {
        assert_eq!(ai[n + i], 1.0);
        assert!(b[i].iter().all(|&x| x == 0.0));
        for k in 0..2 {
            let mb: f64 = (0..n).map(|j| mi[j] * b[n + j][k]).sum();
            let want = if i == k { 1.0 } else { 0.0 };
            assert!((mb - want).abs() < 1e-12, "{i} {k}: {mb}");
        }
    }
}

#[test]
fn damping_ratios_of_a_damped_single_mode() {
    // bian2017 without absorber, joints locked: one mode u1 with k11 and c11.
    let v = json_of(&kanegen(&["modes", "bian2017_no_absorber", "--json"]));
    let m = v["mass"][0][0].as_f64().unwrap();
    let c = v["damping"][0][0].as_f64().unwrap();
    let k = v["stiffness"][0][0].as_f64().unwrap();
    let zeta = c / (2.0 * (k * m).sqrt());
    let d = &v["damped"][0];
    assert!((d["zeta"].as_f64().unwrap() - zeta).abs() < 1e-12, "{d}");
    assert!((d["omega_n"].as_f64().unwrap() - (k / m).sqrt()).abs() < 1e-9);
    assert_eq!(v["locked"], serde_json::json!(["q1", "q2"]));
}

fn tuned(args: &[&str]) -> f64 {
    let mut all = vec![
        "tune", "bian2017", "--ratio", "1:2", "--param", "k", "--json",
    ];
    all.extend_from_slice(args);
    json_of(&kanegen(&all))["value"].as_f64().unwrap()
}

#[test]
fn tuned_k_gives_one_to_two_and_agrees_with_the_reference() {
    let k = tuned(&[]);
    let mut p = reference::Params::reference();
    let want = reference::tuned_k(&p);
    assert!((k - want).abs() < 1e-9 * want, "{k} vs {want}");
    p.k = k;
    let w = reference::natural_frequencies(&p);
    assert!((w[1] / w[0] - 2.0).abs() < 1e-9, "{w:?}");
    // Our own modes at the tuned value.
    let v = json_of(&kanegen(&[
        "modes",
        "bian2017",
        "--set",
        &format!("k={k}"),
        "--json",
    ]));
    let om: Vec<f64> = v["undamped"]
        .as_array()
        .unwrap()
        .iter()
        .map(|m| m["omega"].as_f64().unwrap())
        .collect();
    assert!((om[1] / om[0] - 2.0).abs() < 1e-9, "{om:?}");
    // The paper's optimum absorber has its own k.
    let set = ["--set", "m=0.074", "--set", "sa=0.060", "--set", "r=0.797"];
    let k2 = tuned(&set);
    (p.m, p.sa, p.r) = (0.074, 0.060, 0.797);
    let want2 = reference::tuned_k(&p);
    assert!((k2 - want2).abs() < 1e-9 * want2, "{k2} vs {want2}");
    // Other ratios and the smaller root.
    let small = tuned(&["--root", "smallest"]);
    assert!(small < k);
    p = reference::Params::reference();
    p.k = small;
    let w = reference::natural_frequencies(&p);
    assert!((w[1] / w[0] - 2.0).abs() < 1e-9, "{w:?}");
    let v = json_of(&kanegen(&[
        "tune", "bian2017", "--ratio", "2:3", "--param", "m", "--json",
    ]));
    let a = v["achieved"].as_f64().unwrap();
    assert!((a - 1.5).abs() < 1e-9, "{v}");
}

/// `tune --frequency F` (Hz) puts one natural frequency at F: the spring `k` of the
/// reference's closed form. With `λ = (2πF)²` an eigenvalue of the (u1, s) subsystem,
/// `det λ² − (k11 d + k a) λ + k11 k = 0` (the characteristic equation of
/// `reference::natural_frequencies`) is linear in `k`:
/// `k = (k11 d λ − det λ²) / (k11 − a λ)`.
#[test]
fn tune_to_an_absolute_frequency_agrees_with_the_closed_form() {
    let p = reference::Params::reference();
    let m = reference::mass_matrix(&p, [0.0; 4]);
    let (a, b, d) = (m[2][2], m[2][3], m[3][3]);
    let k11 = reference::modal_constants(&p).k11;
    let det = a * d - b * b;
    for (mode, hz) in [(1usize, 1.2f64), (2, 3.0)] {
        let lambda = (std::f64::consts::TAU * hz).powi(2);
        let want = (k11 * d * lambda - det * lambda * lambda) / (k11 - a * lambda);
        let v = json_of(&kanegen(&[
            "tune",
            "bian2017",
            "--frequency",
            &hz.to_string(),
            "--mode",
            &mode.to_string(),
            "--param",
            "k",
            "--json",
        ]));
        let k = v["value"].as_f64().unwrap();
        assert!((k - want).abs() < 1e-9 * want, "mode {mode}: {k} vs {want}");
        assert_eq!(v["mode"], mode);
        assert!(
            (v["achieved_hz"].as_f64().unwrap() - hz).abs() < 1e-8 * hz,
            "{v}"
        );
        // The reference's frequencies at that k: mode `mode` is at F.
        let mut q = p;
        q.k = k;
        let w = reference::natural_frequencies(&q)[mode - 1];
        assert!((w / std::f64::consts::TAU - hz).abs() < 1e-9 * hz, "{w}");
    }
    // Text: the frequency and the parameter; without a mode, the lowest.
    let o = kanegen(&["tune", "bian2017", "--frequency", "1.2", "--param", "k"]);
    assert!(o.status.success());
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(
        text.contains("tunes bian2017 (generated solver) to f1 = 1.2 Hz"),
        "{text}"
    );
    // Out of reach, and a frequency that is no frequency.
    let e = stderr(&kanegen(&[
        "tune",
        "bian2017",
        "--frequency",
        "50",
        "--param",
        "k",
    ]));
    assert!(e.contains("gives f1 = 50 Hz; there f1 ranges over"), "{e}");
    let e = stderr(&kanegen(&[
        "tune",
        "bian2017",
        "--frequency=-1",
        "--param",
        "k",
    ]));
    assert!(e.contains("positive and finite"), "{e}");
    let e = stderr(&kanegen(&[
        "tune",
        "bian2017",
        "--frequency",
        "1",
        "--mode",
        "3",
        "--param",
        "k",
    ]));
    assert!(e.contains("no frequency w3"), "{e}");
}

#[test]
fn tuning_errors_are_clear() {
    let e = stderr(&kanegen(&[
        "tune", "bian2017", "--ratio", "1:2", "--param", "k", "--range", "100..200",
    ]));
    assert!(
        e.contains("no value of `k` in [100, 200] gives w2/w1 = 2"),
        "{e}"
    );
    assert!(e.contains("ranges over"), "{e}");
    let e = stderr(&kanegen(&[
        "tune", "bian2017", "--ratio", "1-2", "--param", "k",
    ]));
    assert!(e.contains("not of the form p:q"), "{e}");
    let e = stderr(&kanegen(&[
        "tune", "bian2017", "--ratio", "1:2", "--param", "kk",
    ]));
    assert!(
        e.contains("unknown parameter `kk`") && e.contains("parameters: l1"),
        "{e}"
    );
    let e = stderr(&kanegen(&[
        "tune",
        "bian2017_no_absorber",
        "--ratio",
        "1:2",
        "--param",
        "EI2",
    ]));
    assert!(
        e.contains("has 1 free coordinates, so it has no frequency w2"),
        "{e}"
    );
    // Values set at run time are checked like the file's defaults.
    let e = stderr(&kanegen(&["modes", "bian2017", "--set", "r=2"]));
    assert!(e.contains("position 2 is outside the beam"), "{e}");
    let e = stderr(&kanegen(&["eval", "double_pendulum", "--set", "m1=-1"]));
    assert!(
        e.contains("mass of body `link1` is -1 at the parameters given"),
        "{e}"
    );
    let e = stderr(&kanegen(&[
        "eval", "bian2017", "--set", "m=0", "--solver", "generic",
    ]));
    assert!(
        e.contains("with m=0 the model `bian2017` is not valid"),
        "{e}"
    );
    let e = stderr(&kanegen(&["modes", "bian2017", "--lock", "q3"]));
    assert!(e.contains("unknown coordinate `q3`"), "{e}");
    let e = stderr(&kanegen(&["modes", "bian2017", "--at", "x=1"]));
    assert!(e.contains("neither a coordinate"), "{e}");
}

/// A quick scenario on the double pendulum for sweeps and searches.
const PENDULUM: &str = "model: double_pendulum
initial: {q1: 0.3, q2: -0.2}
duration: 2
output_step: 0.01
integrator: {method: rk4, step: 0.002}
outputs: [q1, q2, energy]
summary:
  - {name: peak_q2, output: q2, peak: true}
  - {name: settle_q2, output: q2, settling: 0.5}
optimize:
  parameters: {m2: [0.2, 2.0], l2: [0.3, 1.5]}
  objective: peak_q2
  swarm: 6
  iterations: 4
  seed: 7
";

#[test]
fn a_sweep_in_three_shards_merged_equals_the_unsharded_sweep() {
    let dir = scratch("sweep");
    let sc = dir.join("pendulum.yaml");
    std::fs::write(&sc, PENDULUM).unwrap();
    let sc = sc.to_str().unwrap();
    let out = dir.to_str().unwrap();
    let grid = ["--param", "m2=0.5..1.5:4", "--param", "l2=0.5..1:2"];
    let run = |extra: &[&str]| {
        let mut a = vec!["sweep", sc, "--out", out];
        a.extend_from_slice(&grid);
        a.extend_from_slice(extra);
        let o = kanegen(&a);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    };
    run(&[]);
    for k in 1..=3 {
        run(&["--shard", &format!("{k}/3")]);
    }
    let whole = std::fs::read_to_string(dir.join("pendulum_sweep.csv")).unwrap();
    // The header first (no comment line), then the 8 runs.
    assert_eq!(whole.lines().count(), 1 + 8, "{whole}");
    assert_eq!(
        whole.lines().next().unwrap(),
        "run,m2,l2,peak_q2,settle_q2,error"
    );
    let sidecar = std::fs::read_to_string(dir.join("pendulum_sweep.json")).unwrap();
    let shards: Vec<String> = (1..=3)
        .map(|k| {
            dir.join(format!("pendulum_sweep_{k}_of_3.csv"))
                .to_str()
                .unwrap()
                .to_owned()
        })
        .collect();
    // Shards are given out of order: the merge sorts by run.
    let merged = dir.join("merged.csv");
    let o = kanegen(&[
        "merge",
        &shards[2],
        &shards[0],
        &shards[1],
        "--out",
        merged.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(std::fs::read_to_string(&merged).unwrap(), whole);
    assert_eq!(
        std::fs::read_to_string(dir.join("merged.json")).unwrap(),
        sidecar
    );
    // Runs differ with their parameters (a heavier, longer link 2 swings differently).
    let peaks: Vec<&str> = whole
        .lines()
        .skip(1)
        .map(|l| l.split(',').nth(3).unwrap())
        .collect();
    assert!(peaks.windows(2).any(|w| w[0] != w[1]), "{peaks:?}");
    // A missing shard is an error that says which runs are missing.
    let e = stderr(&kanegen(&[
        "merge",
        &shards[0],
        &shards[2],
        "--out",
        merged.to_str().unwrap(),
    ]));
    assert!(e.contains("3 of 8 runs are missing"), "{e}");
    let e = stderr(&kanegen(&[
        "merge",
        &shards[0],
        &shards[0],
        "--out",
        merged.to_str().unwrap(),
    ]));
    assert!(e.contains("is given twice"), "{e}");
    let e = stderr(&kanegen(&["sweep", sc, "--param", "m2=1..2:1"]));
    assert!(e.contains("N ≥ 2"), "{e}");
    let e = stderr(&kanegen(&["sweep", sc, "--param", "mm=1..2:3"]));
    assert!(e.contains("`mm` is not a parameter"), "{e}");
    let e = stderr(&kanegen(&[
        "sweep",
        sc,
        "--param",
        "m2=1..2:3",
        "--shard",
        "4/3",
    ]));
    assert!(e.contains("K/N"), "{e}");
}

#[test]
fn optimize_is_reproducible_and_writes_its_history() {
    let dir = scratch("optimize");
    let sc = dir.join("pendulum.yaml");
    std::fs::write(&sc, PENDULUM).unwrap();
    let args = [
        "optimize",
        sc.to_str().unwrap(),
        "--out",
        dir.to_str().unwrap(),
        "--json",
    ];
    let a = json_of(&kanegen(&args));
    let b = json_of(&kanegen(&args));
    assert_eq!(a["best"], b["best"]);
    assert_eq!(a["best_value"], b["best_value"]);
    assert_eq!(a["evaluations"], 6 * 5);
    // The best value is the objective re-measured at the optimum, and inside the bounds.
    assert_eq!(a["summary"]["peak_q2"], a["best_value"]);
    let m2 = a["best"]["m2"].as_f64().unwrap();
    assert!((0.2..=2.0).contains(&m2));
    let history = std::fs::read_to_string(dir.join("pendulum_optimize.csv")).unwrap();
    assert!(
        history.starts_with("iteration,best,mean,m2,l2"),
        "{history}"
    );
    assert_eq!(history.lines().count(), 1 + 5);
    let best: Vec<f64> = history
        .lines()
        .skip(1)
        .map(|l| l.split(',').nth(1).unwrap().parse().unwrap())
        .collect();
    assert!(best.windows(2).all(|w| w[1] <= w[0]), "{best:?}");
    assert!(dir.join("pendulum_optimize.svg").exists());
    // Command-line settings override the file's; the objective must be a summary entry.
    // A small search with extra arguments.
    let small = |extra: &[&str]| {
        let mut a = args.to_vec();
        a.extend_from_slice(&["--swarm", "3", "--iterations", "1"]);
        a.extend_from_slice(extra);
        json_of(&kanegen(&a))
    };
    let c = small(&["--param", "m2=0.5..0.6"]);
    assert_eq!(c["evaluations"], 6);
    assert!(c["best"]["l2"].is_null());
    // An objective written on the command line: a measure of an output.
    let d = small(&["--objective", "peak:q2@0.5"]);
    assert_eq!(d["summary"]["peak:q2@0.5"], d["best_value"]);
    let e = stderr(&kanegen(&[
        "optimize",
        sc.to_str().unwrap(),
        "--objective",
        "settling:qq:1",
    ]));
    assert!(e.contains("`qq` is not an output of the scenario"), "{e}");
    let e = stderr(&kanegen(&[
        "optimize",
        sc.to_str().unwrap(),
        "--out",
        dir.to_str().unwrap(),
        "--objective",
        "nope",
    ]));
    assert!(
        e.contains("not a summary entry") && e.contains("peak_q2, settle_q2"),
        "{e}"
    );
}

#[test]
fn a_scenario_tunes_its_spring_for_its_own_parameters() {
    // bian2017_impact_optimized tunes k for the paper's optimum absorber.
    let text = std::fs::read_to_string("scenarios/bian2017_impact_optimized.yaml").unwrap();
    let path = "scenarios/bian2017_impact_optimized.yaml";
    let options = |overrides: &[(String, f64)]| kanegen::sim::scenario::Options {
        overrides: overrides.to_vec(),
        ..Default::default()
    };
    // Reading leaves the section to run; the study's loader runs it.
    let read = kanegen::sim::scenario::load(&text, path).unwrap();
    assert!(read.tune.is_some() && read.tuned.is_none());
    let sc = kanegen::analysis::study::load(&text, path, &options(&[])).unwrap();
    let (i, k) = sc.tuned.expect("tuned");
    assert_eq!(sc.model.parameters()[i], "k");
    assert_eq!(sc.params[i], k);
    let mut p = reference::Params::reference();
    (p.m, p.sa, p.r) = (0.074, 0.060, 0.797);
    let want = reference::tuned_k(&p);
    assert!((k - want).abs() < 1e-9 * want, "{k} vs {want}");
    // Overrides (what optimize and sweep pass) are tuned for too.
    let sc = kanegen::analysis::study::load(&text, path, &options(&[("m".into(), 0.1)])).unwrap();
    p.m = 0.1;
    let want = reference::tuned_k(&p);
    let k = sc.tuned.unwrap().1;
    assert!((k - want).abs() < 1e-9 * want, "{k} vs {want}");
    let e = kanegen::sim::scenario::load_with(
        &text,
        "scenarios/bian2017_impact_optimized.yaml",
        &[("k".into(), 10.0)],
    )
    .err()
    .expect("k is tuned");
    assert!(e.to_string().contains("`k` is tuned here"), "{e}");
}

#[test]
fn a_spinning_cantilever_has_the_published_centrifugally_stiffened_frequencies() {
    // Wright, Smith, Thresher and Wang (1982), "Vibration modes of centrifugally stiffened
    // beams", J. Appl. Mech. 49: the first flapwise frequency of a uniform cantilever on a
    // hub of zero radius, ω / √(EI/(ρL⁴)), at spin rates Ω / √(EI/(ρL⁴)).
    let published = [(1.0, 3.6816), (2.0, 4.1373), (3.0, 4.7973), (5.0, 6.4495)];
    let dir = scratch("spinning_cantilever");
    let path = dir.join("flap.yaml");
    std::fs::write(
        &path,
        "parameters: {L: 10.0, rho: 1.2, EI: 14000}\nbodies:\n  - name: beam\n    beam: {length: L, mass_per_length: rho, EI: EI, modes: 6, shapes: clamped_free, deflection: z}\njoints:\n  - {name: hub, kind: revolute, parent: ground, child: beam, axis: z, coordinate: th}\n",
    )
    .unwrap();
    let unit = (14000.0f64 / (1.2 * 1e4)).sqrt();
    for (spin, w) in published {
        let at = format!("th_d={}", spin * unit);
        let v = json_of(&kanegen(&[
            "modes",
            path.to_str().unwrap(),
            "--lock",
            "th",
            "--at",
            &at,
            "--json",
        ]));
        let got = v["undamped"][0]["omega"].as_f64().unwrap() / unit;
        assert!(((got - w) / w).abs() < 2e-5, "spin {spin}: {got} vs {w}");
        // Without damping the damped eigenvalues are the undamped frequencies.
        let wn = v["damped"][0]["omega_n"].as_f64().unwrap() / unit;
        assert!(((wn - got) / got).abs() < 1e-12, "{wn} vs {got}");
    }
    // At rest, without spin: the clamped-free root β₁² (the eigenvalue solve of the
    // undamped state matrix used to cycle there).
    let v = json_of(&kanegen(&[
        "modes",
        "spinup_beam",
        "--lock",
        "th",
        "--json",
    ]));
    let w0 = v["damped"][0]["omega_n"].as_f64().unwrap() / unit;
    assert!((w0 - 1.875_104_068_711_961f64.powi(2)).abs() < 1e-9, "{w0}");
}
