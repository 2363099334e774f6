//! The native number the Python package's batched `qdd` is compared with: `qdd` of a
//! batch of states of a model, looped in Rust through `&dyn BoundModel` (what
//! `Bound.qdd` of a 2-D array runs without the GIL), timed as the median of repeated runs.
//!
//! `cargo run --release -p kanegen-python --example native_batch [MODEL] [STATES] [RUNS]`
//! (defaults: soft_capture_2joint, 1000, 200); `python/benches/bench_qdd.py` times the
//! same from Python. The states are small values in [-0.1, 0.1), as the Python script's.

use std::time::Instant;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let name = args.get(1).map_or("soft_capture_2joint", String::as_str);
    let states: usize = args.get(2).map_or(1000, |s| s.parse().expect("STATES"));
    let runs: usize = args.get(3).map_or(200, |s| s.parse().expect("RUNS"));
    let model = kanegen::source::resolve_model(name, None).expect("a model");
    let bound = model.bind(&model.default_parameters());
    let (nq, n, ni) = (
        model.coordinates().len(),
        model.speeds().len(),
        model.inputs().len(),
    );
    // A fixed sequence of values in [-0.1, 0.1) (a 64-bit LCG).
    let mut seed: u64 = 1;
    let mut next = || {
        seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * 0.2
    };
    let q: Vec<f64> = (0..states * nq).map(|_| next()).collect();
    let qd: Vec<f64> = (0..states * n).map(|_| next()).collect();
    let inputs = vec![0.0; ni];
    let mut out = vec![0.0; states * n];
    let mut times = Vec::with_capacity(runs);
    for _ in 0..runs {
        let start = Instant::now();
        for i in 0..states {
            bound.qdd(
                0.0,
                &q[i * nq..(i + 1) * nq],
                &qd[i * n..(i + 1) * n],
                &inputs,
                &mut out[i * n..(i + 1) * n],
            );
        }
        times.push(start.elapsed().as_secs_f64());
        std::hint::black_box(&out);
    }
    times.sort_by(f64::total_cmp);
    let median = times[runs / 2];
    println!(
        "{name} ({} solver): qdd of {states} states, median of {runs} runs: {:.1} us per batch, {:.1} ns per state",
        model.solver(),
        median * 1e6,
        median / states as f64 * 1e9
    );
}
