//! Particle swarm optimization.
//!
//! This is the constriction-coefficient PSO of Clerc & Kennedy (2002), "The
//! particle swarm — explosion, stability, and convergence in a
//! multidimensional complex space": with inertia `w = 0.7298` and
//! acceleration coefficients `c1 = c2 = 1.49618` each velocity component is
//! updated as
//!
//! ```text
//! v <- w v + c1 r1 (p - x) + c2 r2 (g - x),    x <- x + v
//! ```
//!
//! where `p` is the particle's own best position, `g` the best position of the
//! whole swarm (global-best topology) and `r1`, `r2` fresh uniform numbers in
//! `[0, 1)`. Velocities are limited to a fraction of each coordinate's range
//! and positions are kept in the search box.
//!
//! The search is reproducible: all random numbers are drawn serially, in a
//! fixed order, from `rand_chacha::ChaCha8Rng::seed_from_u64(seed)`; the
//! evaluations of one iteration run in parallel with rayon and are collected
//! in particle order, and the swarm is updated synchronously (the global best
//! changes only between iterations). The result therefore does not depend on
//! the number of threads.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;

/// Parameters of the swarm.
#[derive(Clone, Debug)]
pub struct Settings {
    /// Number of particles.
    pub swarm: usize,
    /// Number of iterations after the initial swarm.
    pub iterations: usize,
    /// Seed of the random number generator.
    pub seed: u64,
    /// Inertia weight `w` (constriction coefficient).
    pub inertia: f64,
    /// Cognitive coefficient `c1` (pull towards the particle's own best).
    pub cognitive: f64,
    /// Social coefficient `c2` (pull towards the swarm's best).
    pub social: f64,
    /// Largest velocity component, as a fraction of the coordinate's range.
    pub max_velocity: f64,
}

impl Default for Settings {
    fn default() -> Self {
        Self {
            swarm: 20,
            iterations: 30,
            seed: 1,
            inertia: 0.7298,
            cognitive: 1.49618,
            social: 1.49618,
            max_velocity: 0.2,
        }
    }
}

/// State of the search after one iteration.
#[derive(Clone, Debug)]
pub struct Iteration {
    /// Iteration number; 0 is the initial swarm.
    pub iteration: usize,
    /// Best value found so far (never increases from one iteration to the
    /// next).
    pub best_value: f64,
    /// Mean of the finite values evaluated in this iteration (NaN if none was
    /// finite).
    pub mean_value: f64,
    /// Position of the best value found so far.
    pub best: Vec<f64>,
}

/// Result of [`minimize`].
#[derive(Clone, Debug)]
pub struct Outcome {
    /// Best position found.
    pub best: Vec<f64>,
    /// Value at [`Outcome::best`] (`+inf` if no evaluation was finite).
    pub best_value: f64,
    /// Number of evaluations of the objective, `swarm * (iterations + 1)`.
    pub evaluations: usize,
    /// One entry per iteration, starting with the initial swarm.
    pub history: Vec<Iteration>,
}

/// Evaluates every position in parallel, in particle order, with NaN mapped
/// to `+inf`.
fn evaluate<F>(f: &F, positions: &[Vec<f64>]) -> Vec<f64>
where
    F: Fn(&[f64]) -> f64 + Sync,
{
    positions
        .par_iter()
        .map(|x| {
            let y = f(x);
            if y.is_nan() { f64::INFINITY } else { y }
        })
        .collect()
}

/// Mean of the finite values, summed in order; NaN if there are none.
fn finite_mean(values: &[f64]) -> f64 {
    let (sum, count) = values
        .iter()
        .filter(|y| y.is_finite())
        .fold((0.0, 0usize), |(s, n), &y| (s + y, n + 1));
    if count == 0 {
        f64::NAN
    } else {
        sum / count as f64
    }
}

/// Minimizes `f` over the box `bounds` (one `(lo, hi)` pair per coordinate,
/// `lo < hi`) by particle swarm optimization.
///
/// NaN values count as `+inf`. Positions stay in the box: a coordinate that
/// would leave it is clamped to the bound and that velocity component is set
/// to zero. Initial positions are uniform in the box and initial velocities
/// uniform in `±max_velocity * (hi - lo)`; for each particle in turn, its
/// coordinates are drawn, then its velocity components. In each later
/// iteration `r1` and `r2` are drawn per particle and coordinate, in that
/// order. The objective is evaluated `swarm * (iterations + 1)` times, in
/// parallel within each iteration.
///
/// `progress(done_evaluations, total_evaluations)` is called from the calling
/// thread after each iteration, including the initial swarm.
///
/// # Panics
///
/// If `bounds` is empty, `settings.swarm` is zero, or some bound is not a
/// finite pair with `lo < hi`.
pub fn minimize<F>(
    f: F,
    bounds: &[(f64, f64)],
    settings: &Settings,
    progress: &mut dyn FnMut(usize, usize),
) -> Outcome
where
    F: Fn(&[f64]) -> f64 + Sync,
{
    assert!(
        !bounds.is_empty(),
        "pso::minimize: no coordinates to optimize"
    );
    assert!(settings.swarm > 0, "pso::minimize: the swarm is empty");
    for (k, &(lo, hi)) in bounds.iter().enumerate() {
        assert!(
            lo.is_finite() && hi.is_finite() && lo < hi,
            "pso::minimize: bounds of coordinate {k} must be finite with lo < hi, got ({lo}, {hi})"
        );
    }
    let total = settings.swarm * (settings.iterations + 1);
    let mut rng = ChaCha8Rng::seed_from_u64(settings.seed);
    let mut swarm = Swarm::new(bounds, settings, &mut rng);
    let mut history = Vec::with_capacity(settings.iterations + 1);
    for iteration in 0..=settings.iterations {
        if iteration > 0 {
            swarm.fly(bounds, settings, &mut rng);
        }
        let values = evaluate(&f, &swarm.positions);
        swarm.remember(&values, iteration == 0);
        history.push(Iteration {
            iteration,
            best_value: swarm.best_value,
            mean_value: finite_mean(&values),
            best: swarm.best.clone(),
        });
        progress(settings.swarm * (iteration + 1), total);
    }
    Outcome {
        best: swarm.best,
        best_value: swarm.best_value,
        evaluations: total,
        history,
    }
}

/// The particles: positions, velocities, their own bests and the swarm's best.
struct Swarm {
    positions: Vec<Vec<f64>>,
    velocities: Vec<Vec<f64>>,
    /// Largest velocity component of each coordinate.
    vmax: Vec<f64>,
    personal: Vec<Vec<f64>>,
    personal_values: Vec<f64>,
    best: Vec<f64>,
    best_value: f64,
}

impl Swarm {
    /// The initial swarm: for each particle in turn, its coordinates uniform in the box,
    /// then its velocity components uniform in `±max_velocity * (hi - lo)`.
    fn new(bounds: &[(f64, f64)], settings: &Settings, rng: &mut ChaCha8Rng) -> Swarm {
        let vmax: Vec<f64> = bounds
            .iter()
            .map(|&(lo, hi)| settings.max_velocity * (hi - lo))
            .collect();
        let mut positions = Vec::with_capacity(settings.swarm);
        let mut velocities = Vec::with_capacity(settings.swarm);
        for _ in 0..settings.swarm {
            let x: Vec<f64> = bounds
                .iter()
                .map(|&(lo, hi)| (lo + rng.random::<f64>() * (hi - lo)).clamp(lo, hi))
                .collect();
            let v: Vec<f64> = vmax
                .iter()
                .map(|&m| (2.0 * rng.random::<f64>() - 1.0) * m)
                .collect();
            positions.push(x);
            velocities.push(v);
        }
        Swarm {
            personal: positions.clone(),
            personal_values: vec![f64::INFINITY; settings.swarm],
            best: positions[0].clone(),
            best_value: f64::INFINITY,
            positions,
            velocities,
            vmax,
        }
    }

    /// One synchronous update of every particle (`r1`, `r2` drawn per particle and
    /// coordinate, in that order); a coordinate that would leave the box is clamped to
    /// the bound and its velocity set to zero.
    fn fly(&mut self, bounds: &[(f64, f64)], settings: &Settings, rng: &mut ChaCha8Rng) {
        let particles = self.positions.iter_mut().zip(&mut self.velocities);
        for ((x, v), p) in particles.zip(&self.personal) {
            for d in 0..bounds.len() {
                let (lo, hi) = bounds[d];
                let r1 = rng.random::<f64>();
                let r2 = rng.random::<f64>();
                let mut vd = settings.inertia * v[d]
                    + settings.cognitive * r1 * (p[d] - x[d])
                    + settings.social * r2 * (self.best[d] - x[d]);
                vd = vd.clamp(-self.vmax[d], self.vmax[d]);
                let mut xd = x[d] + vd;
                if xd < lo {
                    xd = lo;
                    vd = 0.0;
                } else if xd > hi {
                    xd = hi;
                    vd = 0.0;
                }
                x[d] = xd;
                v[d] = vd;
            }
        }
    }

    /// Takes the values of the current positions into the particles' and the swarm's
    /// bests. The initial swarm's best is its first smallest value (particle 0 when no
    /// value is below `+inf`).
    fn remember(&mut self, values: &[f64], initial: bool) {
        if initial {
            self.personal_values = values.to_vec();
            let mut global = 0;
            for (i, &y) in values.iter().enumerate() {
                if y < values[global] {
                    global = i;
                }
            }
            self.best = self.personal[global].clone();
            self.best_value = values[global];
            return;
        }
        for (i, &y) in values.iter().enumerate() {
            if y < self.personal_values[i] {
                self.personal_values[i] = y;
                self.personal[i].clone_from(&self.positions[i]);
            }
            if y < self.best_value {
                self.best_value = y;
                self.best.clone_from(&self.positions[i]);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    fn settings(swarm: usize, iterations: usize, seed: u64) -> Settings {
        Settings {
            swarm,
            iterations,
            seed,
            ..Settings::default()
        }
    }

    fn run<F>(f: F, bounds: &[(f64, f64)], settings: &Settings) -> Outcome
    where
        F: Fn(&[f64]) -> f64 + Sync,
    {
        minimize(f, bounds, settings, &mut |_, _| {})
    }

    /// Every number of an outcome, bit for bit.
    fn fingerprint(o: &Outcome) -> Vec<u64> {
        let mut bits: Vec<u64> = o.best.iter().map(|x| x.to_bits()).collect();
        bits.push(o.best_value.to_bits());
        bits.push(o.evaluations as u64);
        for it in &o.history {
            bits.push(it.iteration as u64);
            bits.push(it.best_value.to_bits());
            bits.push(it.mean_value.to_bits());
            bits.extend(it.best.iter().map(|x| x.to_bits()));
        }
        bits
    }

    fn sphere(x: &[f64]) -> f64 {
        x.iter().map(|v| v * v).sum()
    }

    fn rastrigin(x: &[f64]) -> f64 {
        10.0 * x.len() as f64
            + x.iter()
                .map(|v| v * v - 10.0 * (2.0 * PI * v).cos())
                .sum::<f64>()
    }

    #[test]
    fn sphere_4d() {
        let o = run(sphere, &[(-5.0, 5.0); 4], &settings(30, 200, 1));
        assert!(o.best_value < 1e-8, "best value {}", o.best_value);
        assert_eq!(o.evaluations, 30 * 201);
        assert_eq!(o.history.len(), 201);
    }

    #[test]
    fn rosenbrock_2d() {
        let f = |x: &[f64]| (1.0 - x[0]).powi(2) + 100.0 * (x[1] - x[0] * x[0]).powi(2);
        let o = run(f, &[(-2.0, 2.0), (-1.0, 3.0)], &settings(30, 300, 1));
        assert!(
            (o.best[0] - 1.0).abs() < 1e-3 && (o.best[1] - 1.0).abs() < 1e-3,
            "best {:?} value {}",
            o.best,
            o.best_value
        );
    }

    #[test]
    fn rastrigin_2d() {
        // Rastrigin is multimodal, so success depends on the seed; seed 1
        // finds the global minimum 0 at the origin with this swarm.
        let o = run(rastrigin, &[(-5.12, 5.12); 2], &settings(40, 200, 1));
        assert!(
            o.best_value < 1e-6,
            "best {:?} value {}",
            o.best,
            o.best_value
        );
        assert!(o.best.iter().all(|v| v.abs() < 1e-3), "best {:?}", o.best);
    }

    #[test]
    fn booth() {
        let f = |x: &[f64]| (x[0] + 2.0 * x[1] - 7.0).powi(2) + (2.0 * x[0] + x[1] - 5.0).powi(2);
        let o = run(f, &[(-10.0, 10.0); 2], &settings(20, 150, 1));
        assert!(
            (o.best[0] - 1.0).abs() < 1e-4 && (o.best[1] - 3.0).abs() < 1e-4,
            "best {:?}",
            o.best
        );
    }

    #[test]
    fn optimum_on_bound() {
        let o = run(|x| x[0], &[(2.0, 5.0)], &settings(10, 30, 1));
        assert_eq!(o.best, vec![2.0]);
        assert_eq!(o.best_value, 2.0);
    }

    #[test]
    fn nan_counts_as_infinity() {
        // NaN on the left half; the minimum of x^2 on the right is at 0.5.
        let f = |x: &[f64]| if x[0] < 0.5 { f64::NAN } else { x[0] * x[0] };
        let o = run(f, &[(-1.0, 1.0)], &settings(10, 50, 1));
        assert!((o.best[0] - 0.5).abs() < 1e-3, "best {:?}", o.best);
        assert!(o.history.iter().all(|it| it.mean_value.is_finite()));
    }

    #[test]
    fn reproducible() {
        let s = settings(15, 40, 7);
        let a = run(rastrigin, &[(-5.12, 5.12); 3], &s);
        let b = run(rastrigin, &[(-5.12, 5.12); 3], &s);
        assert_eq!(fingerprint(&a), fingerprint(&b));
        // A different seed gives a different search.
        let c = run(rastrigin, &[(-5.12, 5.12); 3], &settings(15, 40, 8));
        assert_ne!(fingerprint(&a), fingerprint(&c));
    }

    #[test]
    fn independent_of_thread_count() {
        let s = settings(25, 40, 3);
        let in_pool = |threads: usize| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap()
                .install(|| run(rastrigin, &[(-5.12, 5.12); 3], &s))
        };
        assert_eq!(fingerprint(&in_pool(1)), fingerprint(&in_pool(4)));
    }

    #[test]
    fn history_and_progress() {
        let s = settings(12, 25, 5);
        let mut calls = Vec::new();
        let o = minimize(sphere, &[(-3.0, 3.0); 3], &s, &mut |done, total| {
            calls.push((done, total));
        });
        assert_eq!(o.evaluations, 12 * 26);
        assert_eq!(o.history.len(), 26);
        let expected: Vec<(usize, usize)> = (1..=26).map(|k| (12 * k, 12 * 26)).collect();
        assert_eq!(calls, expected);
        for (k, it) in o.history.iter().enumerate() {
            assert_eq!(it.iteration, k);
            assert_eq!(sphere(&it.best).to_bits(), it.best_value.to_bits());
        }
        for pair in o.history.windows(2) {
            assert!(pair[1].best_value <= pair[0].best_value);
        }
        let last = o.history.last().unwrap();
        assert_eq!(last.best, o.best);
        assert_eq!(last.best_value, o.best_value);

        // The objective is called exactly `evaluations` times.
        let count = std::sync::atomic::AtomicUsize::new(0);
        let o = run(
            |x| {
                count.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                sphere(x)
            },
            &[(-1.0, 1.0); 2],
            &s,
        );
        assert_eq!(count.into_inner(), o.evaluations);
    }

    #[test]
    fn positions_stay_in_box() {
        let bounds = [(-1.0, 2.0), (3.0, 4.0)];
        let f = |x: &[f64]| {
            assert!(
                x.iter()
                    .zip(&bounds)
                    .all(|(&v, &(lo, hi))| lo <= v && v <= hi),
                "{x:?} outside the box"
            );
            -x[0] - x[1]
        };
        let o = run(f, &bounds, &settings(10, 30, 2));
        assert_eq!(o.best, vec![2.0, 4.0]);
    }
}
