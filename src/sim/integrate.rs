//! Time integration of first-order systems `y' = f(t, y)`: the Dormand-Prince 5(4)
//! embedded Runge-Kutta method with step-size control and its 4th-order dense output
//! (Hairer, Nørsett & Wanner, *Solving ODEs I*, II.4–II.6), and the classical fixed-step
//! Runge-Kutta method (for comparison with papers that used a fixed step).
//!
//! Both integrate over `[t0, t1]` exactly (the last step is shortened), so a caller that
//! stops at an event time never steps over it, and both report every accepted step with a
//! dense-output interpolant for sampling outputs between steps.

/// The right-hand side `dy = f(t, y)`.
pub trait Rhs {
    /// Writes `f(t, y)` into `dy`.
    fn eval(&mut self, t: f64, y: &[f64], dy: &mut [f64]);
}

impl<F: FnMut(f64, &[f64], &mut [f64])> Rhs for F {
    fn eval(&mut self, t: f64, y: &[f64], dy: &mut [f64]) {
        self(t, y, dy)
    }
}

/// Which method, with its accuracy settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Method {
    /// Dormand-Prince 5(4), adaptive, with relative and absolute tolerances.
    Dopri5 {
        /// Relative tolerance.
        rtol: f64,
        /// Absolute tolerance.
        atol: f64,
    },
    /// Classical 4th-order Runge-Kutta with a fixed step.
    Rk4 {
        /// The step.
        step: f64,
    },
}

/// One accepted step, for sampling: `y(t0 + θ h)` for θ in [0, 1].
pub struct Step<'a> {
    /// Start of the step.
    pub t0: f64,
    /// Its length.
    pub h: f64,
    kind: StepKind<'a>,
}

enum StepKind<'a> {
    /// Dormand-Prince continuous extension coefficients.
    Dopri(&'a [Vec<f64>; 5]),
    /// Cubic Hermite between (y0, f0) and (y1, f1).
    Hermite {
        y0: &'a [f64],
        f0: &'a [f64],
        y1: &'a [f64],
        f1: &'a [f64],
    },
}

impl Step<'_> {
    /// The solution at `t` (inside the step), written into `out`.
    pub fn sample(&self, t: f64, out: &mut [f64]) {
        let th = if self.h == 0.0 {
            1.0
        } else {
            (t - self.t0) / self.h
        };
        match &self.kind {
            StepKind::Dopri(r) => {
                let th1 = 1.0 - th;
                for i in 0..out.len() {
                    out[i] =
                        r[0][i] + th * (r[1][i] + th1 * (r[2][i] + th * (r[3][i] + th1 * r[4][i])));
                }
            }
            StepKind::Hermite { y0, f0, y1, f1 } => {
                let (h00, h10, h01, h11) = (
                    (1.0 + 2.0 * th) * (1.0 - th).powi(2),
                    th * (1.0 - th).powi(2),
                    th * th * (3.0 - 2.0 * th),
                    th * th * (th - 1.0),
                );
                for i in 0..out.len() {
                    out[i] =
                        h00 * y0[i] + h10 * self.h * f0[i] + h01 * y1[i] + h11 * self.h * f1[i];
                }
            }
        }
    }
}

/// Why integration stopped early.
#[derive(Clone, Debug, PartialEq)]
pub enum Failure {
    /// The state became NaN or infinite.
    NonFinite {
        /// Time reached.
        t: f64,
    },
    /// The adaptive step fell below the floor.
    StepTooSmall {
        /// Time reached.
        t: f64,
        /// The step.
        h: f64,
    },
    /// The adaptive integrator used up its budget of steps ([`MAX_DOPRI5_STEPS`]).
    TooManySteps {
        /// Time reached.
        t: f64,
        /// The budget: accepted and rejected steps.
        steps: usize,
    },
}

/// Most steps, accepted and rejected, that `dopri5` takes over the integrations sharing one
/// [`Counts`] (a run's segments): the adaptive counterpart of the fixed-step budget, so that
/// a stiff problem or a tolerance too tight for it stops instead of running for days.
pub const MAX_DOPRI5_STEPS: usize = 10_000_000;

/// Counters of one integration.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Counts {
    /// Accepted steps.
    pub accepted: usize,
    /// Rejected steps.
    pub rejected: usize,
    /// Right-hand side evaluations.
    pub evaluations: usize,
}

#[allow(
    clippy::too_many_arguments,
    reason = "the integration's inputs and its outputs, each once"
)]
/// Integrates `y` from `t0` to `t1` in place. `h0` is the first step to try (adaptive) and
/// is updated with the last accepted step's successor; `on_step` sees every accepted step.
pub fn integrate(
    rhs: &mut dyn Rhs,
    method: Method,
    t0: f64,
    t1: f64,
    y: &mut [f64],
    h0: &mut f64,
    on_step: &mut dyn FnMut(&Step<'_>),
    counts: &mut Counts,
) -> Result<(), Failure> {
    match method {
        Method::Dopri5 { rtol, atol } => dopri5(
            rhs,
            (rtol, atol),
            MAX_DOPRI5_STEPS,
            (t0, t1),
            y,
            h0,
            on_step,
            counts,
        ),
        Method::Rk4 { step } => rk4(rhs, step, t0, t1, y, on_step, counts),
    }
}

fn finite(y: &[f64]) -> bool {
    y.iter().all(|x| x.is_finite())
}

#[allow(
    clippy::too_many_arguments,
    reason = "the integrator's state, passed once"
)]
fn rk4(
    rhs: &mut dyn Rhs,
    step: f64,
    t0: f64,
    t1: f64,
    y: &mut [f64],
    on_step: &mut dyn FnMut(&Step<'_>),
    counts: &mut Counts,
) -> Result<(), Failure> {
    let n = y.len();
    let (mut k1, mut k2, mut k3, mut k4, mut tmp) = (
        vec![0.0; n],
        vec![0.0; n],
        vec![0.0; n],
        vec![0.0; n],
        vec![0.0; n],
    );
    let mut y0 = y.to_vec();
    let mut f1 = vec![0.0; n];
    let mut t = t0;
    // Whole steps from t0; the last one is shortened to land on t1.
    let steps = ((t1 - t0) / step - 1e-9).ceil().max(0.0) as usize;
    if steps > 0 {
        rhs.eval(t, y, &mut k1);
        counts.evaluations += 1;
    }
    for k in 0..steps {
        let h = if k + 1 == steps { t1 - t } else { step };
        let t_next = if k + 1 == steps {
            t1
        } else {
            t0 + (k + 1) as f64 * step
        };
        y0.copy_from_slice(y);
        for i in 0..n {
            tmp[i] = y[i] + 0.5 * h * k1[i];
        }
        rhs.eval(t + 0.5 * h, &tmp, &mut k2);
        for i in 0..n {
            tmp[i] = y[i] + 0.5 * h * k2[i];
        }
        rhs.eval(t + 0.5 * h, &tmp, &mut k3);
        for i in 0..n {
            tmp[i] = y[i] + h * k3[i];
        }
        rhs.eval(t + h, &tmp, &mut k4);
        for i in 0..n {
            y[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
        counts.evaluations += 3;
        counts.accepted += 1;
        if !finite(y) {
            return Err(Failure::NonFinite { t: t + h });
        }
        // f at the step's end: the interpolant's end slope and the next step's k1. It is
        // taken at the next step's start time, which is where that step used to evaluate it.
        rhs.eval(t_next, y, &mut f1);
        counts.evaluations += 1;
        on_step(&Step {
            t0: t,
            h,
            kind: StepKind::Hermite {
                y0: &y0,
                f0: &k1,
                y1: y,
                f1: &f1,
            },
        });
        std::mem::swap(&mut k1, &mut f1);
        t = t_next;
    }
    Ok(())
}

// Dormand-Prince 5(4) coefficients.
const C: [f64; 7] = [0.0, 0.2, 0.3, 0.8, 8.0 / 9.0, 1.0, 1.0];
const A: [[f64; 6]; 7] = [
    [0.0; 6],
    [0.2, 0.0, 0.0, 0.0, 0.0, 0.0],
    [3.0 / 40.0, 9.0 / 40.0, 0.0, 0.0, 0.0, 0.0],
    [44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0, 0.0, 0.0, 0.0],
    [
        19372.0 / 6561.0,
        -25360.0 / 2187.0,
        64448.0 / 6561.0,
        -212.0 / 729.0,
        0.0,
        0.0,
    ],
    [
        9017.0 / 3168.0,
        -355.0 / 33.0,
        46732.0 / 5247.0,
        49.0 / 176.0,
        -5103.0 / 18656.0,
        0.0,
    ],
    [
        35.0 / 384.0,
        0.0,
        500.0 / 1113.0,
        125.0 / 192.0,
        -2187.0 / 6784.0,
        11.0 / 84.0,
    ],
];
const E: [f64; 7] = [
    71.0 / 57600.0,
    0.0,
    -71.0 / 16695.0,
    71.0 / 1920.0,
    -17253.0 / 339200.0,
    22.0 / 525.0,
    -1.0 / 40.0,
];
const D: [f64; 7] = [
    -12715105075.0 / 11282082432.0,
    0.0,
    87487479700.0 / 32700410799.0,
    -10690763975.0 / 1880347072.0,
    701980252875.0 / 199316789632.0,
    -1453857185.0 / 822651844.0,
    69997945.0 / 29380423.0,
];

/// The buffers of the Dormand-Prince integrator.
struct Dopri {
    /// The seven stage derivatives (the last is `f` at the new point).
    k: Vec<Vec<f64>>,
    /// A stage's state.
    tmp: Vec<f64>,
    /// The fifth-order solution of the step.
    y1: Vec<f64>,
    /// The dense-output coefficients of the accepted step.
    r: [Vec<f64>; 5],
}

#[allow(
    clippy::needless_range_loop,
    reason = "stage loops mirror the Butcher tableau"
)]
impl Dopri {
    /// Buffers for `n` states.
    fn new(n: usize) -> Dopri {
        Dopri {
            k: vec![vec![0.0; n]; 7],
            tmp: vec![0.0; n],
            y1: vec![0.0; n],
            r: std::array::from_fn(|_| vec![0.0; n]),
        }
    }

    /// Stages 2 to 7 of a step `h` from `(t, y)` (stage 1, `k[0]`, is `f(t, y)`); the
    /// solution goes to `y1`.
    fn stages(&mut self, rhs: &mut dyn Rhs, t: f64, h: f64, y: &[f64]) {
        for s in 1..7 {
            for i in 0..y.len() {
                let mut acc = y[i];
                for j in 0..s {
                    acc += h * A[s][j] * self.k[j][i];
                }
                self.tmp[i] = acc;
            }
            rhs.eval(t + C[s] * h, &self.tmp, &mut self.k[s]);
        }
        self.y1.copy_from_slice(&self.tmp);
    }

    /// The RMS norm of the error estimate of the step, scaled by the tolerances.
    fn error(&self, y: &[f64], h: f64, rtol: f64, atol: f64) -> f64 {
        let n = y.len();
        let mut err = 0.0;
        for i in 0..n {
            let mut e = 0.0;
            for s in 0..7 {
                e += E[s] * self.k[s][i];
            }
            let sc = atol + rtol * y[i].abs().max(self.y1[i].abs());
            err += (h * e / sc).powi(2);
        }
        (err / n.max(1) as f64).sqrt()
    }

    /// The dense-output coefficients of the accepted step `h` from `y`.
    fn dense(&mut self, y: &[f64], h: f64) {
        let (k, r) = (&self.k, &mut self.r);
        for i in 0..y.len() {
            r[0][i] = y[i];
            let dy = self.y1[i] - y[i];
            r[1][i] = dy;
            let bspl = h * k[0][i] - dy;
            r[2][i] = bspl;
            r[3][i] = dy - h * k[6][i] - bspl;
            let mut d = 0.0;
            for s in 0..7 {
                d += D[s] * k[s][i];
            }
            r[4][i] = h * d;
        }
    }
}

#[allow(
    clippy::too_many_arguments,
    reason = "the integrator's state, passed once"
)]
/// Dormand-Prince from `t0` to `t1`, within `budget` steps (accepted and rejected, counted
/// in `counts`, so over every call sharing it).
fn dopri5(
    rhs: &mut dyn Rhs,
    (rtol, atol): (f64, f64),
    budget: usize,
    (t0, t1): (f64, f64),
    y: &mut [f64],
    h0: &mut f64,
    on_step: &mut dyn FnMut(&Step<'_>),
    counts: &mut Counts,
) -> Result<(), Failure> {
    if t1 <= t0 {
        return Ok(());
    }
    let mut dp = Dopri::new(y.len());
    let mut t = t0;
    rhs.eval(t, y, &mut dp.k[0]);
    counts.evaluations += 1;
    let span = t1 - t0;
    let mut h = if *h0 > 0.0 {
        h0.min(span)
    } else {
        (span * 1e-3).min(1e-3)
    };
    let h_min = 1e-14 * t1.abs().max(1.0);
    loop {
        if counts.accepted + counts.rejected >= budget {
            return Err(Failure::TooManySteps { t, steps: budget });
        }
        let last = t + h >= t1 - 1e-12 * h;
        if last {
            h = t1 - t;
        }
        dp.stages(rhs, t, h, y);
        counts.evaluations += 6;
        let err = dp.error(y, h, rtol, atol);
        if !err.is_finite() {
            if h <= h_min {
                return Err(Failure::NonFinite { t });
            }
            counts.rejected += 1;
            h *= 0.25;
            continue;
        }
        if err > 1.0 {
            counts.rejected += 1;
            h *= (0.9 * err.powf(-0.2)).clamp(0.2, 1.0);
            if h < h_min {
                return Err(Failure::StepTooSmall { t, h });
            }
            continue;
        }
        dp.dense(y, h);
        counts.accepted += 1;
        y.copy_from_slice(&dp.y1);
        if !finite(y) {
            return Err(Failure::NonFinite { t: t + h });
        }
        on_step(&Step {
            t0: t,
            h,
            kind: StepKind::Dopri(&dp.r),
        });
        t += h;
        // First same as last: k7 is f at the new point. Swap rather than allocate: k[6]
        // is overwritten by the next step's last stage.
        dp.k.swap(0, 6);
        let next = h * (0.9 * err.max(1e-10).powf(-0.2)).clamp(0.2, 10.0);
        if last {
            *h0 = next;
            return Ok(());
        }
        h = next;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Harmonic oscillator y'' = -y from (1, 0): exact cos t, -sin t.
    fn oscillator(method: Method, t1: f64) -> (f64, Counts) {
        let mut f = |_t: f64, y: &[f64], dy: &mut [f64]| {
            dy[0] = y[1];
            dy[1] = -y[0];
        };
        let mut y = [1.0, 0.0];
        let mut h0 = 0.0;
        let mut counts = Counts::default();
        integrate(
            &mut f,
            method,
            0.0,
            t1,
            &mut y,
            &mut h0,
            &mut |_| {},
            &mut counts,
        )
        .unwrap();
        (
            ((y[0] - t1.cos()).powi(2) + (y[1] + t1.sin()).powi(2)).sqrt(),
            counts,
        )
    }

    #[test]
    fn rk4_converges_with_order_four() {
        let (e1, _) = oscillator(Method::Rk4 { step: 0.1 }, 10.0);
        let (e2, _) = oscillator(Method::Rk4 { step: 0.05 }, 10.0);
        let order = (e1 / e2).log2();
        assert!((order - 4.0).abs() < 0.1, "order {order}");
    }

    #[test]
    fn dopri5_meets_its_tolerance_and_converges_with_order_five() {
        let (e, _) = oscillator(
            Method::Dopri5 {
                rtol: 1e-10,
                atol: 1e-12,
            },
            10.0,
        );
        assert!(e < 1e-8, "error {e}");
        // Order: error against the number of steps over tolerances.
        let (e1, c1) = oscillator(
            Method::Dopri5 {
                rtol: 1e-6,
                atol: 1e-8,
            },
            10.0,
        );
        let (e2, c2) = oscillator(
            Method::Dopri5 {
                rtol: 1e-9,
                atol: 1e-11,
            },
            10.0,
        );
        let order = (e1 / e2).ln() / (c2.accepted as f64 / c1.accepted as f64).ln();
        assert!(
            order > 4.5 && order < 6.0,
            "order {order} ({e1:e} in {} steps, {e2:e} in {})",
            c1.accepted,
            c2.accepted
        );
    }

    #[test]
    fn dense_output_is_accurate_between_steps() {
        let mut f = |_t: f64, y: &[f64], dy: &mut [f64]| {
            dy[0] = y[1];
            dy[1] = -y[0];
        };
        let mut y = [1.0, 0.0];
        let mut h0 = 0.0;
        let mut worst = 0.0f64;
        let mut sample = [0.0; 2];
        let mut counts = Counts::default();
        let method = Method::Dopri5 {
            rtol: 1e-10,
            atol: 1e-12,
        };
        integrate(
            &mut f,
            method,
            0.0,
            5.0,
            &mut y,
            &mut h0,
            &mut |s: &Step<'_>| {
                for j in 1..4 {
                    let t = s.t0 + s.h * j as f64 / 4.0;
                    s.sample(t, &mut sample);
                    worst = worst.max((sample[0] - t.cos()).abs());
                }
            },
            &mut counts,
        )
        .unwrap();
        assert!(worst < 1e-8, "dense output error {worst}");
    }

    #[test]
    fn lands_exactly_on_the_end_time() {
        let mut ends = Vec::new();
        let mut f = |_t: f64, _y: &[f64], dy: &mut [f64]| dy[0] = 1.0;
        let mut y = [0.0];
        let mut h0 = 0.3;
        let mut counts = Counts::default();
        integrate(
            &mut f,
            Method::Dopri5 {
                rtol: 1e-8,
                atol: 1e-10,
            },
            0.0,
            1.0,
            &mut y,
            &mut h0,
            &mut |s: &Step<'_>| ends.push(s.t0 + s.h),
            &mut counts,
        )
        .unwrap();
        assert_eq!(*ends.last().unwrap(), 1.0);
        assert!((y[0] - 1.0).abs() < 1e-14);
        let mut y = [0.0];
        integrate(
            &mut f,
            Method::Rk4 { step: 0.3 },
            0.0,
            1.0,
            &mut y,
            &mut h0,
            &mut |_| {},
            &mut counts,
        )
        .unwrap();
        assert!((y[0] - 1.0).abs() < 1e-14);
    }

    /// A stiff problem (a time constant of 1e-7 over a run of 10) needs far more steps than
    /// the budget: dopri5 stops at the budget with the time reached, instead of running on.
    #[test]
    fn dopri5_stops_at_its_step_budget() {
        let mut f = |t: f64, y: &[f64], dy: &mut [f64]| dy[0] = -1e7 * (y[0] - t.cos());
        let mut y = [0.0];
        let mut h0 = 0.0;
        let mut counts = Counts::default();
        let r = dopri5(
            &mut f,
            (1e-10, 1e-12),
            1000,
            (0.0, 10.0),
            &mut y,
            &mut h0,
            &mut |_| {},
            &mut counts,
        );
        assert!(
            matches!(r, Err(Failure::TooManySteps { t, steps: 1000 }) if t > 0.0 && t < 10.0),
            "{r:?}"
        );
        assert_eq!(counts.accepted + counts.rejected, 1000);
        // The budget is over the calls sharing the counters (a run's segments).
        let r = dopri5(
            &mut f,
            (1e-10, 1e-12),
            1000,
            (10.0, 11.0),
            &mut y,
            &mut h0,
            &mut |_| {},
            &mut counts,
        );
        assert!(matches!(r, Err(Failure::TooManySteps { .. })), "{r:?}");
    }

    #[test]
    fn non_finite_state_stops_with_the_time() {
        let mut f = |_t: f64, y: &[f64], dy: &mut [f64]| dy[0] = y[0] * y[0];
        let mut y = [1.0];
        let mut h0 = 0.0;
        let mut counts = Counts::default();
        let r = integrate(
            &mut f,
            Method::Rk4 { step: 0.01 },
            0.0,
            2.0,
            &mut y,
            &mut h0,
            &mut |_| {},
            &mut counts,
        );
        assert!(
            matches!(r, Err(Failure::NonFinite { t }) if t > 0.9 && t < 1.1),
            "{r:?}"
        );
    }
}
