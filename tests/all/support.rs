//! Shared test helpers: a seeded random generator, error measures, an RK4 stepper.

use std::process::{Command, Output};

use kanegen_models::BoundModel;
use serde_json::Value;

/// SplitMix64: small, seeded, reproducible.
pub struct Rng(u64);

impl Rng {
    pub fn new(seed: u64) -> Rng {
        Rng(seed)
    }

    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }

    /// Uniform in `[lo, hi)`.
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * ((self.next_u64() >> 11) as f64 / (1u64 << 53) as f64)
    }

    pub fn vec(&mut self, n: usize, lo: f64, hi: f64) -> Vec<f64> {
        (0..n).map(|_| self.uniform(lo, hi)).collect()
    }
}

/// `max |a - b| / max |b|` (norm-wise relative difference; `max |b|` floored at 1e-300).
pub fn rel_diff(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len(), "compared vectors differ in length");
    let scale = b.iter().fold(0.0f64, |m, x| m.max(x.abs())).max(1e-300);
    a.iter()
        .zip(b)
        .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()))
        / scale
}

/// One classical Runge-Kutta step of `q̈ = qdd(t, q, q̇)` with inputs `u(t)`.
pub fn rk4_step(
    m: &dyn BoundModel,
    t: f64,
    q: &[f64],
    qd: &[f64],
    u: &dyn Fn(f64) -> Vec<f64>,
    h: f64,
) -> (Vec<f64>, Vec<f64>) {
    let n = q.len();
    let acc = |t: f64, q: &[f64], qd: &[f64]| {
        let mut a = vec![0.0; n];
        m.qdd(t, q, qd, &u(t), &mut a);
        a
    };
    let add = |x: &[f64], k: &[f64], s: f64| -> Vec<f64> {
        x.iter().zip(k).map(|(a, b)| a + s * b).collect()
    };
    let k1q = qd.to_vec();
    let k1v = acc(t, q, qd);
    let (q2, v2) = (add(q, &k1q, h / 2.0), add(qd, &k1v, h / 2.0));
    let k2q = v2.clone();
    let k2v = acc(t + h / 2.0, &q2, &v2);
    let (q3, v3) = (add(q, &k2q, h / 2.0), add(qd, &k2v, h / 2.0));
    let k3q = v3.clone();
    let k3v = acc(t + h / 2.0, &q3, &v3);
    let (q4, v4) = (add(q, &k3q, h), add(qd, &k3v, h));
    let k4q = v4.clone();
    let k4v = acc(t + h, &q4, &v4);
    let step = |x: &[f64], a: &[f64], b: &[f64], c: &[f64], d: &[f64]| -> Vec<f64> {
        (0..n)
            .map(|i| x[i] + h / 6.0 * (a[i] + 2.0 * b[i] + 2.0 * c[i] + d[i]))
            .collect()
    };
    (
        step(q, &k1q, &k2q, &k3q, &k4q),
        step(qd, &k1v, &k2v, &k3v, &k4v),
    )
}

/// Default parameters of a built-in model with some overridden by name.
pub fn params_with(m: &dyn kanegen_models::Model, set: &[(&str, f64)]) -> Vec<f64> {
    let mut p = m.default_parameters();
    for (name, v) in set {
        let i = m
            .parameters()
            .iter()
            .position(|n| n == name)
            .unwrap_or_else(|| panic!("no parameter {name}"));
        p[i] = *v;
    }
    p
}

/// Runs the `kanegen` binary.
pub fn kanegen(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_kanegen"))
        .args(args)
        .output()
        .expect("kanegen runs")
}

/// The one JSON object a successful run prints.
pub fn json_of(out: &Output) -> Value {
    assert!(
        out.status.success(),
        "failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("one JSON object")
}

/// The error text of a failed run.
pub fn stderr(out: &Output) -> String {
    assert!(
        !out.status.success(),
        "expected a failure, got: {}",
        String::from_utf8_lossy(&out.stdout)
    );
    String::from_utf8_lossy(&out.stderr).into_owned()
}

/// The roots β of the frequency equation of a uniform clamped-free Euler-Bernoulli beam
/// with a tip mass, `1 + cos β cosh β + μ β (cos β sinh β − sin β cosh β) = 0`,
/// `μ = m_t / (ρ l)`, below `beta_max`; `ω = β² / l² · sqrt(EI / ρ)`.
pub fn exact_frequencies(l: f64, rho: f64, ei: f64, mt: f64, beta_max: f64) -> Vec<f64> {
    let mu = mt / (rho * l);
    let f = |b: f64| 1.0 + b.cos() * b.cosh() + mu * b * (b.cos() * b.sinh() - b.sin() * b.cosh());
    let mut out = Vec::new();
    let steps = 20000;
    let dx = beta_max / steps as f64;
    for i in 1..steps {
        let (mut lo, mut hi) = (i as f64 * dx, (i + 1) as f64 * dx);
        if f(lo) * f(hi) > 0.0 {
            continue;
        }
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if f(lo) * f(mid) <= 0.0 {
                hi = mid
            } else {
                lo = mid
            }
        }
        let beta = 0.5 * (lo + hi);
        out.push(beta * beta / (l * l) * (ei / rho).sqrt());
    }
    out
}

/// The largest change of the total energy along a run of the model file text `model`
/// (written as `NAME.yaml` in a scratch folder, run by the generic solver) from the
/// initial state `initial` (a scenario's `initial:` mapping) for `duration` seconds at
/// tight tolerances, relative to the initial energy (at least 1). Panics if the run fails.
pub fn energy_drift_of_run(name: &str, model: &str, initial: &str, duration: f64) -> f64 {
    let dir = std::env::temp_dir().join(format!("kanegen-drift-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join(format!("{name}.yaml")), model).unwrap();
    let sc = format!(
        "model: {name}.yaml\ninitial: {initial}\nduration: {duration}\nintegrator: {{method: dopri5, rtol: 1e-12, atol: 1e-14}}\noutputs: [energy]\n"
    );
    let path = dir.join("run.yaml");
    std::fs::write(&path, &sc).unwrap();
    let sc = kanegen::sim::scenario::load(&sc, path.to_str().unwrap()).unwrap();
    let traj = kanegen::sim::run::run(&sc, &mut |_| {});
    std::fs::remove_dir_all(&dir).ok();
    assert!(traj.error.is_none(), "{name}: {:?}", traj.error);
    let e: Vec<f64> = traj.rows.iter().map(|r| r[0]).collect();
    let drift = e.iter().map(|x| (x - e[0]).abs()).fold(0.0, f64::max);
    drift / e[0].abs().max(1.0)
}

/// The path of an outside tool the tests use, from the environment variable `var` that
/// `.ci/setup` prints (`KANEGEN_PYTHON`, `KANEGEN_CHROMIUM`), or the command `fallback` if
/// it runs. `None` (after a message) when neither is there, so a plain `cargo test` skips
/// the test; under `KANEGEN_REQUIRE_TOOLS` (set by `.ci/test`) a missing tool fails it.
pub fn tool(var: &str, fallback: &str) -> Option<std::path::PathBuf> {
    if let Some(p) = std::env::var_os(var).filter(|p| !p.is_empty()) {
        return Some(p.into());
    }
    let runs = Command::new(fallback)
        .arg("--version")
        .output()
        .is_ok_and(|o| o.status.success());
    if runs {
        return Some(fallback.into());
    }
    assert!(
        std::env::var_os("KANEGEN_REQUIRE_TOOLS").is_none(),
        "{var} is not set and `{fallback}` does not run (run the tests with .ci/test)"
    );
    eprintln!("skipped: {var} is not set and `{fallback}` does not run (see .ci/setup)");
    None
}
