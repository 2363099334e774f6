//! The benchmark bicycle's eigenvalues against its forward speed (`models/bicycle.yaml`):
//! `cargo run --release --example bicycle_eigenvalues [OUT.svg]` prints a table, the
//! self-stable speed range (by bisection on the largest real part), and writes the plot
//! of the real parts and the weave's frequency (default `docs/figures/bicycle_eigenvalues.svg`).

use kanegen::analysis::linear::{OperatingPoint, linearize, modes};
use kanegen::sim::report::svg_versus;
use kanegen::sim::run::Trajectory;
use kanegen_models::{Model, bicycle};

/// The eigenvalues `(Re, Im)` (Im ≥ 0) upright and straight at forward speed `v`, without
/// the zero ones of the wheel's rotation.
fn eigenvalues(b: &dyn kanegen_models::BoundModel, v: f64) -> Vec<(f64, f64)> {
    let m = &bicycle::MODEL;
    let mut q = vec![0.0; m.coordinates().len()];
    b.normalize(&mut q);
    let mut qd = vec![0.0; m.speeds().len()];
    let k = m
        .speeds()
        .iter()
        .position(|s| *s == "thR")
        .expect("the rear wheel's speed");
    qd[k] = v / 0.3;
    let at = OperatingPoint {
        t: 0.0,
        q,
        qd,
        u: Vec::new(),
    };
    let lin = linearize(b, &at, &[]).expect("the bicycle linearizes upright");
    let mut e: Vec<(f64, f64)> = (modes(&lin).expect("its modes").damped.iter())
        .map(|e| (e.re, e.im))
        .filter(|e| e.0.abs() + e.1.abs() > 1e-6)
        .collect();
    e.sort_by(|a, b| b.0.total_cmp(&a.0));
    e
}

/// The speed between `lo` and `hi` where stability changes (bisection).
fn edge(b: &dyn kanegen_models::BoundModel, mut lo: f64, mut hi: f64) -> f64 {
    let stable = |v: f64| eigenvalues(b, v).iter().all(|e| e.0 < 0.0);
    let s = stable(lo);
    for _ in 0..40 {
        let mid = 0.5 * (lo + hi);
        if stable(mid) == s {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

fn main() {
    let out = std::env::args()
        .nth(1)
        .unwrap_or_else(|| "docs/figures/bicycle_eigenvalues.svg".into());
    let m = &bicycle::MODEL;
    let b = m.bind(&m.default_parameters());
    let mut traj = Trajectory {
        names: vec![
            "Re λ, largest".into(),
            "Re λ, 2nd".into(),
            "Re λ, 3rd".into(),
            "Re λ, 4th".into(),
            "Im λ (weave)".into(),
        ],
        units: vec![String::new(); 5],
        ..Trajectory::default()
    };
    println!("v (m/s)  eigenvalues (re, im)");
    for i in 0..=200 {
        let v = 0.05 * i as f64;
        let e = eigenvalues(b.as_ref(), v);
        // Each complex pair once (Im ≥ 0), its real part twice.
        let mut re: Vec<f64> = e
            .iter()
            .flat_map(|x| if x.1 > 0.0 { vec![x.0, x.0] } else { vec![x.0] })
            .collect();
        re.resize(4, f64::NAN);
        let im = e.iter().map(|x| x.1).fold(0.0, f64::max);
        if i % 20 == 0 {
            println!("{v:5.2}    {e:.4?}");
        }
        traj.t.push(v);
        traj.rows.push(vec![re[0], re[1], re[2], re[3], im]);
    }
    let weave = edge(b.as_ref(), 4.0, 5.0);
    let capsize = edge(b.as_ref(), 5.5, 6.5);
    println!("self-stable from {weave:.6} to {capsize:.6} m/s");
    let svg = svg_versus(
        &traj,
        &[0, 1, 2, 3, 4],
        "benchmark bicycle: eigenvalues upright at speed v",
        "v (m/s)",
    );
    std::fs::write(&out, svg).expect("the figure is written");
    println!("wrote {out}");
}
