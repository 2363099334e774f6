//! Benchmarks of the generated models: mass matrix + forcing (`dynamics`) and `qdd` per
//! shipped model through the static API, `qdd` through the dynamic API, and the
//! generator's own time per model. Run: `cargo bench --bench eval`.

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use kanegen_models::{
    MODELS, bian2017 as ba, bian2017_no_absorber as bn, double_pendulum as dp,
    soft_capture_2joint as sc2, soft_capture_3joint as sc3,
};

fn state(n: usize) -> (Vec<f64>, Vec<f64>) {
    let q = (0..n).map(|i| 0.1 + 0.05 * i as f64).collect();
    let qd = (0..n).map(|i| 0.2 - 0.03 * i as f64).collect();
    (q, qd)
}

macro_rules! static_benches {
    ($c:expr, $name:literal, $m:ident) => {{
        let b = $m::Bound::default();
        let (q, qd) = state($m::NQ);
        let q: [f64; $m::NQ] = q.try_into().unwrap();
        let qd: [f64; $m::NQ] = qd.try_into().unwrap();
        let u = [0.0; $m::NI];
        $c.bench_function(concat!($name, "/dynamics"), |bch| {
            bch.iter(|| $m::dynamics(black_box(&b), 0.0, black_box(&q), black_box(&qd), &u))
        });
        $c.bench_function(concat!($name, "/qdd"), |bch| {
            bch.iter(|| $m::qdd(black_box(&b), 0.0, black_box(&q), black_box(&qd), &u))
        });
        let (mm, ff) = $m::dynamics(&b, 0.0, &q, &qd, &u);
        $c.bench_function(concat!($name, "/solve"), |bch| {
            bch.iter(|| $m::solve(black_box(&mm), black_box(&ff)))
        });
        $c.bench_function(concat!($name, "/solve_loops"), |bch| {
            bch.iter(|| kanegen_models::linalg::solve_spd(black_box(&mm), black_box(&ff)))
        });
    }};
}

fn generated(c: &mut Criterion) {
    static_benches!(c, "bian2017", ba);
    static_benches!(c, "bian2017_no_absorber", bn);
    static_benches!(c, "double_pendulum", dp);
    static_benches!(c, "soft_capture_2joint", sc2);
    static_benches!(c, "soft_capture_3joint", sc3);
    for m in MODELS {
        let b = m.bind(&m.default_parameters());
        // The coordinates and the (independent) speeds: their numbers differ for
        // quaternions and constraints.
        let (q, _) = state(m.coordinates().len());
        let (_, qd) = state(m.speeds().len());
        let u = vec![0.0; m.inputs().len()];
        let mut out = vec![0.0; qd.len()];
        c.bench_function(&format!("{}/qdd_dynamic", m.name()), |bch| {
            bch.iter(|| b.qdd(0.0, black_box(&q), black_box(&qd), &u, &mut out))
        });
    }
}

fn generator(c: &mut Criterion) {
    for m in MODELS {
        c.bench_function(&format!("{}/generate", m.name()), |bch| {
            bch.iter(|| kanegen_derive::generate(black_box(m.source()), m.origin()).unwrap())
        });
    }
}

/// The generic run-time solver on every model, at the same state as `generated`:
/// `generic/NAME/qdd` (bound once, outside the timed loop).
fn generic(c: &mut Criterion) {
    let mut group = c.benchmark_group("generic");
    // Models with constraints are reduced by `GenericBound`, not by `GenericModel`.
    for m in MODELS.iter().filter(|m| m.dependent_speeds().is_empty()) {
        let model = kanegen_frontend::model::load(m.source(), m.origin()).unwrap();
        let mut g = kanegen::generic::GenericModel::new(&model, &m.default_parameters()).unwrap();
        let (q, _) = state(m.coordinates().len());
        let (_, qd) = state(g.n_q());
        let u = vec![0.0; g.n_inputs()];
        let mut out = vec![0.0; qd.len()];
        group.bench_function(format!("{}/qdd", m.name()), |bch| {
            bch.iter(|| g.qdd(0.0, black_box(&q), black_box(&qd), &u, &mut out))
        });
    }
    group.finish();
}

/// One fixed-step RK4 step of the free motion (four `qdd` evaluations plus the state
/// update), as the simulator takes it, per model.
fn integration_step(c: &mut Criterion) {
    use kanegen::sim::integrate::{Counts, Method, integrate};
    // The state `[q, q̇]` of models whose speeds are their coordinates' rates.
    for m in MODELS.iter().filter(|m| m.speeds() == m.coordinates()) {
        let b = m.bind(&m.default_parameters());
        let n = m.coordinates().len();
        let (q, qd) = state(n);
        let u = vec![0.0; m.inputs().len()];
        let mut a = vec![0.0; n];
        let mut rhs = |t: f64, y: &[f64], dy: &mut [f64]| {
            b.qdd(t, &y[..n], &y[n..], &u, &mut a);
            dy[..n].copy_from_slice(&y[n..]);
            dy[n..].copy_from_slice(&a);
        };
        let y0: Vec<f64> = q.iter().chain(&qd).copied().collect();
        let mut y = y0.clone();
        let mut counts = Counts::default();
        c.bench_function(&format!("{}/rk4_step", m.name()), |bch| {
            bch.iter(|| {
                y.copy_from_slice(&y0);
                let mut h0 = 0.0;
                integrate(
                    &mut rhs,
                    Method::Rk4 { step: 0.01 },
                    0.0,
                    0.01,
                    black_box(&mut y),
                    &mut h0,
                    &mut |_| {},
                    &mut counts,
                )
            })
        });
    }
}

criterion_group!(benches, generated, generator, generic, integration_step);
criterion_main!(benches);
