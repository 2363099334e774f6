//! Running a scenario: the free coordinates' equations with the driven ones prescribed,
//! segments between events, impulses through the impulse-momentum equations, outputs
//! sampled by dense output.

use std::cell::Cell;
use std::rc::Rc;

use kanegen_models::BoundModel;

use super::integrate::{Counts, Failure, Step, integrate};
use super::scenario::{Event, Measure, Output, Scenario};
use crate::formulas::Values;

/// The sampled outputs of a run.
#[derive(Clone, Debug, Default)]
pub struct Trajectory {
    /// Output names (CSV header after `t`).
    pub names: Vec<String>,
    /// Output units, in `names` order (empty when unknown).
    pub units: Vec<String>,
    /// Sample times.
    pub t: Vec<f64>,
    /// One row of outputs per sample.
    pub rows: Vec<Vec<f64>>,
    /// The coordinates `q` at each sample, when the run was asked to record them
    /// ([`run_recording`]; empty otherwise).
    pub states: Vec<Vec<f64>>,
    /// The speeds `u` at each sample, recorded with `states`.
    pub rates: Vec<Vec<f64>>,
    /// The inputs at each sample, recorded with `states`.
    pub inputs: Vec<Vec<f64>>,
    /// Why the run stopped early, if it did (time and cause).
    pub error: Option<String>,
    /// Integrator counters.
    pub counts: Counts,
}

/// One measured summary value.
#[derive(Clone, Debug, PartialEq)]
pub struct SummaryValue {
    /// Its name.
    pub name: String,
    /// The value (a time for settling/decay, the peak otherwise); `None` if never reached.
    pub value: Option<f64>,
    /// When the peak occurs (peaks only).
    pub at: Option<f64>,
}

/// Dense LDLᵀ solve of `a x = b` (row-major `n × n`, SPD); `false` if not positive definite.
fn solve_in_place(a: &mut [f64], b: &mut [f64], n: usize) -> bool {
    for j in 0..n {
        let mut d = a[j * n + j];
        for k in 0..j {
            d -= a[j * n + k] * a[j * n + k] * a[k * n + k];
        }
        if d.is_nan() || d <= 0.0 || d.is_infinite() {
            return false;
        }
        a[j * n + j] = d;
        for i in j + 1..n {
            let mut s = a[i * n + j];
            for k in 0..j {
                s -= a[i * n + k] * a[j * n + k] * a[k * n + k];
            }
            a[i * n + j] = s / d;
        }
    }
    for i in 0..n {
        for k in 0..i {
            b[i] -= a[i * n + k] * b[k];
        }
    }
    for i in 0..n {
        b[i] /= a[i * n + i];
    }
    for i in (0..n).rev() {
        for k in i + 1..n {
            b[i] -= a[k * n + i] * b[k];
        }
    }
    true
}

/// The equations of a scenario's free coordinates.
struct System<'s> {
    sc: &'s Scenario,
    model: Box<dyn BoundModel>,
    /// The free speeds (and their coordinates: coordinate `i` and speed `i` belong
    /// together below the number of speeds).
    free: Vec<usize>,
    /// The number of speeds.
    n: usize,
    /// The coordinates beyond the speeds' (the quaternions' scalar parts): the state is
    /// `[q_free, q_extra, u_free]`.
    extra: Vec<usize>,
    /// Whether the speeds are the coordinates' rates (else `q̇` comes from the kinematic
    /// equations).
    rates: bool,
    /// The coordinates' rates, when the speeds are not.
    qdot: Vec<f64>,
    m: Vec<f64>,
    f: Vec<f64>,
    q: Vec<f64>,
    qd: Vec<f64>,
    qdd: Vec<f64>,
    u: Vec<f64>,
    red: Vec<f64>,
    rhs: Vec<f64>,
    /// Values of the scenario's formulas at the current state.
    values: Values,
    /// Inputs held by the load pulses of the current segment.
    held: Vec<(usize, f64)>,
    /// The earliest evaluation since the last accepted step that was not finite, and why
    /// (shared with the step callback, which clears what an accepted step resolved).
    found: Found,
    /// The coordinates where the free mass matrix was last found singular, to name why.
    singular_at: Vec<f64>,
    /// The values the scenario's formulas take for their parameters: the model's, then
    /// the scenario's own.
    p: Vec<f64>,
}

/// Why an evaluation of the equations was not finite. The checks run in this order, so
/// what is named is the first cause, not one of its consequences.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Cause {
    /// A driven coordinate's formula (index in `sc.driven`; 0 value, 1 rate, 2
    /// acceleration) is not finite, or beyond [`MAX_DRIVEN`]: the formula of `t` alone.
    Driven(usize, usize),
    /// The state handed to the equations is not finite.
    State,
    /// An input's formula (index in `sc.inputs`) is not finite at a finite state.
    Input(usize),
    /// The forcing (coordinate index) is not finite at a finite state and inputs.
    Forcing(usize),
    /// The mass matrix has an entry that is not finite at a finite state.
    MassNotFinite,
    /// The free coordinates' mass matrix is not positive definite.
    Singular,
    /// The accelerations overflowed although the mass matrix and forcing are finite.
    Accelerations,
}

/// The earliest non-finite evaluation (time, cause), shared between the right-hand side
/// and the step callback.
type Found = Rc<Cell<Option<(f64, Cause)>>>;

/// Notes a cause at `t`, keeping the earliest (the first on a tie).
fn note(found: &Found, t: f64, cause: Cause) {
    if found.get().is_none_or(|(t0, _)| t < t0) {
        found.set(Some((t, cause)));
    }
}

/// An accepted step resolved the causes met inside it by its rejected trials (a step
/// that met one is not accepted): forget those before its end.
fn accepted(found: &Found, s: &Step<'_>) {
    if let Some((t, _)) = found.get()
        && t < s.t0 + s.h * (1.0 - 1e-9)
    {
        found.set(None);
    }
}

/// The largest value, rate or acceleration of a driven coordinate (in the model's units):
/// beyond it the run stops, naming the formula, which has a pole there. (Near a pole such
/// as tan(t)'s at π/2 the values stay finite in floating point while the steps shrink
/// towards it without end.)
pub const MAX_DRIVEN: f64 = 1e12;

impl System<'_> {
    /// Full q, q̇ at `t` from the free state `y` and the driven formulas; also q̈ of the
    /// driven coordinates, and the inputs. The first thing found not finite (a driven
    /// coordinate, the state, an input), if any.
    fn state(&mut self, t: f64, y: &[f64]) -> Option<Cause> {
        let (nf, nx) = (self.free.len(), self.extra.len());
        for (k, &i) in self.free.iter().enumerate() {
            self.q[i] = y[k];
            self.qd[i] = y[nf + nx + k];
        }
        for (k, &i) in self.extra.iter().enumerate() {
            self.q[i] = y[nf + k];
        }
        // The equations see unit quaternions (the integrated ones drift by the
        // integrator's error only: their rates are tangent to the unit sphere) and
        // closed loops assembled (a model with either has speeds that are not its rates).
        if !self.rates {
            self.model.normalize(&mut self.q);
        }
        // Driven coordinates are functions of t only; inputs may use the whole state, so
        // evaluate once for the driven values, then once more on the completed state.
        let (formulas, p) = (&self.sc.formulas, &self.p);
        formulas.eval(t, &self.q, &self.qd, &[], p, &mut self.values);
        let mut cause = None;
        for (k, d) in self.sc.driven.iter().enumerate() {
            self.q[d.coord] = self.values.get(d.exprs[0]);
            self.qd[d.coord] = self.values.get(d.exprs[1]);
            self.qdd[d.coord] = self.values.get(d.exprs[2]);
            if cause.is_none()
                && let Some(order) = [self.q[d.coord], self.qd[d.coord], self.qdd[d.coord]]
                    .iter()
                    .position(|x| x.is_nan() || x.abs() > MAX_DRIVEN)
            {
                cause = Some(Cause::Driven(k, order));
            }
        }
        if cause.is_none() && !y.iter().all(|x| x.is_finite()) {
            cause = Some(Cause::State);
        }
        // The coordinates' rates (the scenario's formulas see them, `eval` integrates them).
        if !self.rates {
            self.model.kinematics(&self.q, &self.qd, &mut self.qdot);
        }
        self.u.iter_mut().for_each(|x| *x = 0.0);
        if !self.sc.inputs.is_empty() {
            let rates = if self.rates { &self.qd } else { &self.qdot };
            formulas.eval(t, &self.q, rates, &[], p, &mut self.values);
            for (k, &(i, e)) in self.sc.inputs.iter().enumerate() {
                self.u[i] = self.values.get(e);
                if cause.is_none() && !self.u[i].is_finite() {
                    cause = Some(Cause::Input(k));
                }
            }
        }
        for &(i, v) in &self.held {
            self.u[i] = v;
        }
        cause
    }

    /// Accelerations of the free coordinates at the current state (after `state`); what
    /// is not finite (forcing, mass matrix, the solve), if anything.
    fn accelerations(&mut self, t: f64) -> Option<Cause> {
        let n = self.n;
        self.model
            .dynamics(t, &self.q, &self.qd, &self.u, &mut self.m, &mut self.f);
        // The free coordinates' rows are the equations solved (the driven ones' rows give
        // only their efforts).
        let mut cause = self
            .free
            .iter()
            .find(|&&i| !self.f[i].is_finite())
            .map(|&i| Cause::Forcing(i));
        if cause.is_none()
            && !self
                .free
                .iter()
                .all(|&i| self.m[i * n..(i + 1) * n].iter().all(|x| x.is_finite()))
        {
            cause = Some(Cause::MassNotFinite);
        }
        let nf = self.free.len();
        self.red.resize(nf * nf, 0.0);
        self.rhs.resize(nf, 0.0);
        for (a, &i) in self.free.iter().enumerate() {
            let mut r = self.f[i];
            for d in &self.sc.driven {
                r -= self.m[i * n + d.coord] * self.qdd[d.coord];
            }
            self.rhs[a] = r;
            for (b, &j) in self.free.iter().enumerate() {
                self.red[a * nf + b] = self.m[i * n + j];
            }
        }
        if !solve_in_place(&mut self.red, &mut self.rhs, nf) {
            cause = cause.or(Some(Cause::Singular));
            self.rhs.iter_mut().for_each(|x| *x = f64::NAN);
        }
        if cause.is_none() && !self.rhs.iter().all(|x| x.is_finite()) {
            cause = Some(Cause::Accelerations);
        }
        for (a, &i) in self.free.iter().enumerate() {
            self.qdd[i] = self.rhs[a];
        }
        cause
    }

    /// The free state's derivative at `(t, y)`; NaN where something is not finite, whose
    /// first cause is noted (see [`Cause`]).
    fn eval(&mut self, t: f64, y: &[f64], dy: &mut [f64]) {
        let (nf, nx) = (self.free.len(), self.extra.len());
        let cause = self.state(t, y);
        let cause = cause.or(self.accelerations(t));
        if self.rates {
            for (k, &i) in self.free.iter().enumerate() {
                dy[k] = self.qd[i];
            }
        } else {
            // `state` formed the coordinates' rates.
            for (k, &i) in self.free.iter().enumerate() {
                dy[k] = self.qdot[i];
            }
            for (k, &i) in self.extra.iter().enumerate() {
                dy[nf + k] = self.qdot[i];
            }
        }
        for (k, &i) in self.free.iter().enumerate() {
            dy[nf + nx + k] = self.qdd[i];
        }
        if let Some(c) = cause {
            dy.iter_mut().for_each(|x| *x = f64::NAN);
            if c == Cause::Singular && self.found.get().is_none_or(|(t0, _)| t < t0) {
                self.singular_at.clone_from(&self.q);
            }
            note(&self.found, t, c);
        }
    }

    /// Why the run stopped, from the integrator's failure and the causes noted: the first
    /// cause met, or else a driven coordinate that grows without bound there.
    fn failure_message(&mut self, failure: &Failure) -> String {
        let found = self.found.get();
        let named = |sys: &Self, (t, c): (f64, Cause)| sys.describe(t, c);
        match *failure {
            Failure::NonFinite { t } => match found {
                Some(f) => named(self, f),
                None => format!("t = {t}: the state is no longer finite"),
            },
            Failure::StepTooSmall { t, h } => {
                let base = format!("t = {t}: the step size collapsed to {h:e}");
                match found {
                    Some(f) if f.1 != Cause::State => format!("{base}; {}", named(self, f)),
                    _ => base,
                }
            }
            Failure::TooManySteps { t, steps } => format!(
                "t = {t}: more than {steps:e} steps (accepted and rejected) of dopri5: the problem may be stiff or the tolerances too tight"
            ),
        }
    }

    /// The message of a cause met at `t`.
    fn describe(&self, t: f64, cause: Cause) -> String {
        let coords = self.sc.model.coordinates();
        match cause {
            Cause::Driven(k, order) => {
                let d = &self.sc.driven[k];
                let what = ["value", "rate", "acceleration"][order];
                let (q, qd, qdd) = self.values_at(t, k);
                let v = [q, qd, qdd][order];
                if v.is_finite() {
                    format!(
                        "t = {t}: driven coordinate `{}` = `{}` grows without bound there (its {what} is {v:e}, beyond {MAX_DRIVEN:e}): its formula may have a pole",
                        coords[d.coord], d.text
                    )
                } else {
                    format!(
                        "t = {t}: driven coordinate `{}` = `{}` is not finite there (its {what} is {v})",
                        coords[d.coord], d.text
                    )
                }
            }
            Cause::State => format!("t = {t}: the state is no longer finite"),
            Cause::Input(k) => format!(
                "t = {t}: input `{}` = `{}` is not finite there (at a finite state)",
                self.sc.model.inputs()[self.sc.inputs[k].0],
                self.sc.input_texts[k]
            ),
            Cause::Forcing(i) => format!(
                "t = {t}: the forcing is not finite (the row of `{}`), at a finite state and inputs",
                coords[i]
            ),
            Cause::MassNotFinite => {
                format!("t = {t}: the mass matrix is not finite, at a finite state")
            }
            Cause::Singular => self.why_singular(t),
            Cause::Accelerations => format!(
                "t = {t}: the accelerations are not finite (they overflow), with a finite mass matrix and forcing"
            ),
        }
    }

    /// The message of a free mass matrix found singular at `t`, with its cause where
    /// [`crate::diagnose`] names one (a gimbal lock, the coordinates that move no mass).
    fn why_singular(&self, t: f64) -> String {
        let base =
            format!("t = {t}: the mass matrix is not positive definite (singular or indefinite)");
        let q = &self.singular_at;
        if q.len() != self.n {
            return base;
        }
        let mut m = vec![0.0; self.n * self.n];
        self.model.mass_matrix(q, &mut m);
        let f = vec![0.0; self.n];
        match crate::diagnose::check_free(self.sc.model.as_ref(), q, &m, &f, &self.free) {
            Err(why) => format!("{base}: {why}"),
            Ok(()) => base,
        }
    }

    /// The value, rate and acceleration of the `k`-th driven coordinate at `t`.
    fn values_at(&self, t: f64, k: usize) -> (f64, f64, f64) {
        let mut values = Values::new();
        let (formulas, p) = (&self.sc.formulas, &self.p);
        let rates = if self.rates { &self.qd } else { &self.qdot };
        formulas.eval(t, &self.q, rates, &[], p, &mut values);
        let e = self.sc.driven[k].exprs;
        (values.get(e[0]), values.get(e[1]), values.get(e[2]))
    }

    /// The outputs at the current state (after `eval` at `t`).
    fn outputs(&self, t: f64, out: &mut Vec<f64>) {
        out.clear();
        let np = self.sc.model.points().len();
        let mut pos = vec![[0.0; 3]; np];
        let mut vel = vec![[0.0; 3]; np];
        let mut acc = vec![[0.0; 3]; np];
        if np > 0 {
            self.model.point_positions(&self.q, &mut pos);
            self.model.point_velocities(&self.q, &self.qd, &mut vel);
        }
        let any = |f: fn(&Output) -> bool| self.sc.outputs.iter().any(|o| f(&o.1));
        if any(|o| matches!(o, Output::PointAcceleration(..))) {
            self.model
                .point_accelerations(&self.q, &self.qd, &self.qdd, &mut acc);
        }
        let mut forces = vec![0.0; self.n];
        if any(|o| matches!(o, Output::CoordinateForce(_))) {
            self.model
                .coordinate_forces(t, &self.q, &self.qd, &self.u, &mut forces);
        }
        let mut values = Values::new();
        if any(|o| matches!(o, Output::Formula(_))) {
            let rates = if self.rates { &self.qd } else { &self.qdot };
            (self.sc.formulas).eval(t, &self.q, rates, &[], &self.p, &mut values);
        }
        let nb = self.sc.model.bodies().len();
        let mut omega = vec![[0.0; 3]; nb];
        if self
            .sc
            .outputs
            .iter()
            .any(|o| matches!(o.1, Output::AngularVelocity(..)))
        {
            self.model
                .body_angular_velocities(&self.q, &self.qd, &mut omega);
        }
        let n = self.n;
        for (_, o) in &self.sc.outputs {
            out.push(match *o {
                Output::Coord(i) => self.q[i],
                Output::Rate(i) => self.qd[i],
                Output::Dependent(j) => {
                    let mut d = vec![0.0; self.sc.model.dependent_speeds().len()];
                    self.model.dependent_speeds(t, &self.q, &self.qd, &mut d);
                    d[j]
                }
                Output::Position(p, a) => pos[p][a],
                Output::Velocity(p, a) => vel[p][a],
                Output::AngularVelocity(b, a) => omega[b][a],
                Output::Kinetic => self.model.kinetic_energy(&self.q, &self.qd),
                Output::Potential => self.model.potential_energy(&self.q),
                Output::Energy => {
                    self.model.kinetic_energy(&self.q, &self.qd)
                        + self.model.potential_energy(&self.q)
                }
                Output::Effort(i) => {
                    (0..n).map(|j| self.m[i * n + j] * self.qdd[j]).sum::<f64>() - self.f[i]
                }
                Output::Acceleration(i) => self.qdd[i],
                Output::PointAcceleration(p, a) => acc[p][a],
                Output::Input(i) => self.u[i],
                Output::Formula(e) => values.get(e),
                Output::CoordinateForce(i) => forces[i],
            });
        }
    }

    /// Applies an impulse: only the free rates jump, `M_FF Δq̇_F = J_Fᵀ P`. Refused (with
    /// the cause) where the state, a driven coordinate or an input is not finite, or the
    /// mass matrix is not positive definite.
    fn impulse(
        &mut self,
        t: f64,
        y: &mut [f64],
        point: usize,
        frame: Option<usize>,
        direction: [f64; 3],
        magnitude: f64,
    ) -> Result<(), Cause> {
        if let Some(c) = self.state(t, y) {
            return Err(c);
        }
        let n = self.n;
        let mut rot = vec![[[0.0; 3]; 3]; self.sc.model.bodies().len()];
        self.model.body_rotations(&self.q, &mut rot);
        let d = match frame {
            None => direction,
            Some(b) => std::array::from_fn(|i| (0..3).map(|k| rot[b][i][k] * direction[k]).sum()),
        };
        let p: Vec<f64> = d.iter().map(|x| x * magnitude).collect();
        let np = self.sc.model.points().len();
        let mut v = vec![[0.0; 3]; np];
        let nf = self.free.len();
        let mut jump = vec![0.0; nf];
        let mut unit = vec![0.0; n];
        for (a, &k) in self.free.iter().enumerate() {
            unit.iter_mut().for_each(|x| *x = 0.0);
            unit[k] = 1.0;
            self.model.point_velocities(&self.q, &unit, &mut v);
            jump[a] = (0..3).map(|i| v[point][i] * p[i]).sum();
        }
        self.model.mass_matrix(&self.q, &mut self.m);
        let mut red = vec![0.0; nf * nf];
        for (a, &i) in self.free.iter().enumerate() {
            for (b, &j) in self.free.iter().enumerate() {
                red[a * nf + b] = self.m[i * n + j];
            }
        }
        if !solve_in_place(&mut red, &mut jump, nf) {
            return Err(Cause::Singular);
        }
        let nx = self.extra.len();
        for a in 0..nf {
            y[nf + nx + a] += jump[a];
        }
        Ok(())
    }
}

/// Runs a scenario. `progress` is told the simulated time as it advances. A scenario
/// whose `tune` section has not run (`kanegen::analysis::study::apply_tune`) is not run:
/// its tuned parameter would silently keep its default.
pub fn run(sc: &Scenario, progress: &mut dyn FnMut(f64)) -> Trajectory {
    run_with(sc, progress, false)
}

/// [`run`], also recording the coordinates, speeds and inputs at every sample
/// ([`Trajectory::states`], [`Trajectory::rates`], [`Trajectory::inputs`]), as the 3-D view needs them.
pub fn run_recording(sc: &Scenario, progress: &mut dyn FnMut(f64)) -> Trajectory {
    run_with(sc, progress, true)
}

fn run_with(sc: &Scenario, progress: &mut dyn FnMut(f64), record: bool) -> Trajectory {
    let mut traj = Trajectory {
        names: sc.outputs.iter().map(|o| o.0.clone()).collect(),
        units: sc.units.clone(),
        ..Trajectory::default()
    };
    if sc.tune.is_some() && sc.tuned.is_none() {
        traj.error = Some(
            "t = 0: the scenario's `tune` section has not run (read it with \
             kanegen::analysis::study::load, or call apply_tune)"
                .into(),
        );
        return traj;
    }
    let mut sys = System::new(sc);
    let mut q0 = sc.q0.clone();
    sys.model.normalize(&mut q0);
    let mut y: Vec<f64> = (sys.free.iter())
        .map(|&i| q0[i])
        .chain(sys.extra.iter().map(|&i| q0[i]))
        .chain(sys.free.iter().map(|&i| sc.qd0[i]))
        .collect();
    let ny = y.len();
    let mut sampler = Sampler {
        step: sc.output_step,
        last: (sc.duration / sc.output_step + 1e-9).floor() as usize,
        next: 0,
        pending: Vec::new(),
        buf: vec![0.0; ny],
        dy: vec![0.0; ny],
        row: Vec::new(),
        record,
    };
    let mut h0 = 0.0;
    for w in breakpoints(sc).windows(2) {
        let (a, b) = (w[0], w[1]);
        sys.found.set(None);
        // Impulses at the start of this segment (the sample at `a` is the state before).
        // A failed impulse ends the run: the state after it is unknown.
        if let Err(e) = sys.impulses_at(a, &mut y) {
            traj.error = Some(e);
            break;
        }
        sys.held = held_inputs(sc, a);
        if sampler.next == 0 && a == 0.0 {
            sampler.pending.push((0.0, y.clone()));
            sampler.next = 1;
        }
        let found = sys.found.clone();
        let result = {
            let mut on_step = |s: &Step<'_>| {
                accepted(&found, s);
                sampler.take(s, b);
            };
            let mut rhs = |t: f64, ys: &[f64], d: &mut [f64]| sys.eval(t, ys, d);
            integrate(
                &mut rhs,
                sc.method,
                a,
                b,
                &mut y,
                &mut h0,
                &mut on_step,
                &mut traj.counts,
            )
        };
        // The message first: recording the samples evaluates the equations again.
        let message = result.err().map(|f| sys.failure_message(&f));
        let bad_output = sampler.record(&mut sys, &mut traj);
        progress(b);
        if let Some(m) = message.or(bad_output) {
            traj.error = Some(m);
            break;
        }
    }
    traj
}

impl<'s> System<'s> {
    /// The free coordinates' equations of `sc`, at its initial state.
    fn new(sc: &'s Scenario) -> System<'s> {
        let n = sc.model.speeds().len();
        let nq = sc.model.coordinates().len();
        System {
            sc,
            model: sc.model.bind(&sc.params),
            free: (0..n)
                .filter(|i| !sc.driven.iter().any(|d| d.coord == *i))
                .collect(),
            n,
            extra: (n..nq).collect(),
            rates: sc.model.speeds() == sc.model.coordinates(),
            qdot: vec![0.0; nq],
            m: vec![0.0; n * n],
            f: vec![0.0; n],
            q: sc.q0.clone(),
            qd: sc.qd0.clone(),
            qdd: vec![0.0; n],
            u: vec![0.0; sc.model.inputs().len()],
            red: Vec::new(),
            rhs: Vec::new(),
            values: Values::new(),
            held: Vec::new(),
            found: Found::default(),
            singular_at: Vec::new(),
            p: sc.formula_parameters(),
        }
    }

    /// Applies the impulses of time `a` to the free state `y`. An impulse after the
    /// start that meets a mass matrix not positive definite, or a state, driven coordinate
    /// or input that is not finite, is an error naming that (the first such), which ends
    /// the run; at
    /// `t = 0` such an impulse is skipped (the start's own check names the cause).
    fn impulses_at(&mut self, a: f64, y: &mut [f64]) -> Result<(), String> {
        for e in &self.sc.events {
            if let Event::Impulse {
                t,
                point,
                frame,
                direction,
                magnitude,
            } = e
                && *t == a
                && let Err(c) = self.impulse(a, y, *point, *frame, *direction, *magnitude)
                && a > 0.0
            {
                // The first that fails is named: the ones after it never applied.
                return Err(match c {
                    Cause::Singular => {
                        format!("t = {a}: the mass matrix is not positive definite at the impulse")
                    }
                    c => format!("{} (at the impulse)", self.describe(a, c)),
                });
            }
        }
        Ok(())
    }
}

/// The breakpoints of a run: its start and end, the events and the ends of pulses.
fn breakpoints(sc: &Scenario) -> Vec<f64> {
    let mut cuts = vec![0.0, sc.duration];
    for e in &sc.events {
        match e {
            Event::Impulse { t, .. } => cuts.push(*t),
            Event::Pulse { t, duration, .. } => cuts.extend([*t, (t + duration).min(sc.duration)]),
        }
    }
    cuts.sort_by(f64::total_cmp);
    cuts.dedup();
    cuts
}

/// The inputs held by the load pulses acting at the start `a` of a segment.
fn held_inputs(sc: &Scenario, a: f64) -> Vec<(usize, f64)> {
    sc.events
        .iter()
        .filter_map(|e| match e {
            Event::Pulse {
                t,
                duration,
                inputs,
            } if *t <= a && a < t + duration => Some(inputs.clone()),
            _ => None,
        })
        .flatten()
        .collect()
}

/// The output samples of a run, taken by dense output at multiples of the output step.
struct Sampler {
    /// The output step.
    step: f64,
    /// Index of the last sample (the one at or before the end).
    last: usize,
    /// Index of the next sample to take.
    next: usize,
    /// Samples taken and not yet recorded: time and free state.
    pending: Vec<(f64, Vec<f64>)>,
    buf: Vec<f64>,
    dy: Vec<f64>,
    row: Vec<f64>,
    /// Whether to record the coordinates and inputs of each sample.
    record: bool,
}

impl Sampler {
    /// Takes the samples that fall in the step `s`, up to the end `b` of the segment.
    fn take(&mut self, s: &Step<'_>, b: f64) {
        while self.next <= self.last {
            let ts = self.next as f64 * self.step;
            if ts > s.t0 + s.h + 1e-12 * s.h.abs().max(1e-300) || ts > b + 1e-12 {
                break;
            }
            s.sample(ts.min(s.t0 + s.h), &mut self.buf);
            self.pending.push((ts, self.buf.clone()));
            self.next += 1;
        }
    }

    /// Evaluates the outputs of the pending samples into `traj`; the first output that is
    /// not finite (at a finite state, e.g. the effort of a driven coordinate whose forcing
    /// overflows) is an error, with its name and time.
    fn record(&mut self, sys: &mut System<'_>, traj: &mut Trajectory) -> Option<String> {
        let mut bad = None;
        for (t, ys) in self.pending.drain(..) {
            sys.eval(t, &ys, &mut self.dy);
            sys.outputs(t, &mut self.row);
            if bad.is_none()
                && let Some(k) = self.row.iter().position(|x| !x.is_finite())
            {
                bad = Some(format!(
                    "t = {t}: the output `{}` is not finite ({})",
                    traj.names[k], self.row[k]
                ));
            }
            traj.t.push(t);
            traj.rows.push(self.row.clone());
            if self.record {
                traj.states.push(sys.q.clone());
                traj.rates.push(sys.qd.clone());
                traj.inputs.push(sys.u.clone());
            }
        }
        bad
    }
}

/// The summary measures of a run.
pub fn summarize(sc: &Scenario, traj: &Trajectory) -> Vec<SummaryValue> {
    sc.summary
        .iter()
        .map(|s| {
            let pts: Vec<(f64, f64)> = traj
                .t
                .iter()
                .zip(&traj.rows)
                .filter(|(t, _)| **t >= s.from - 1e-12)
                .map(|(t, r)| (*t, r[s.output].abs()))
                .collect();
            let (peak_t, peak) =
                pts.iter().fold(
                    (None, 0.0f64),
                    |(at, p), &(t, v)| if v > p { (Some(t), v) } else { (at, p) },
                );
            // Settled from the sample after the last one at or above the threshold; a
            // signal still above it in the last 5 % of the window (at least one second) has
            // not shown that it settled, and gets no value.
            let settle = |threshold: f64| -> Option<f64> {
                let (first, end) = (pts.first()?.0, pts.last()?.0);
                let margin = (0.05 * (end - first)).max(1.0);
                match pts.iter().rposition(|&(_, v)| v >= threshold) {
                    None => Some(0.0),
                    Some(i) if i + 1 < pts.len() && pts[i + 1].0 <= end - margin => {
                        Some(pts[i + 1].0 - s.from)
                    }
                    Some(_) => None,
                }
            };
            match s.measure {
                Measure::Peak => SummaryValue {
                    name: s.name.clone(),
                    value: Some(peak),
                    at: peak_t,
                },
                Measure::Settling(threshold) => SummaryValue {
                    name: s.name.clone(),
                    value: settle(threshold),
                    at: None,
                },
                Measure::Decay(fraction) => SummaryValue {
                    name: s.name.clone(),
                    value: settle(fraction * peak),
                    at: None,
                },
                Measure::Steady(tol) => {
                    // Settling of the distance to the final value (signed values here).
                    let last = traj.rows.last().map_or(0.0, |r| r[s.output]);
                    let dev: Vec<(f64, f64)> = traj
                        .t
                        .iter()
                        .zip(&traj.rows)
                        .filter(|(t, _)| **t >= s.from - 1e-12)
                        .map(|(t, r)| (*t, (r[s.output] - last).abs()))
                        .collect();
                    let (first, end) = (
                        dev.first().map_or(0.0, |p| p.0),
                        dev.last().map_or(0.0, |p| p.0),
                    );
                    let margin = (0.05 * (end - first)).max(1.0);
                    let value = match dev.iter().rposition(|&(_, v)| v >= tol) {
                        None => Some(0.0),
                        Some(i) if i + 1 < dev.len() && dev[i + 1].0 <= end - margin => {
                            Some(dev[i + 1].0 - s.from)
                        }
                        Some(_) => None,
                    };
                    SummaryValue {
                        name: s.name.clone(),
                        value,
                        at: None,
                    }
                }
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The step budget's failure names the budget and the likely reasons.
    #[test]
    fn a_spent_step_budget_is_reported_with_its_reasons() {
        let sc = crate::sim::scenario::load(
            "model: double_pendulum\nduration: 1\n",
            "scenarios/test.yaml",
        )
        .unwrap_or_else(|e| panic!("{e}"));
        let mut sys = System::new(&sc);
        let m = sys.failure_message(&Failure::TooManySteps {
            t: 0.25,
            steps: super::super::integrate::MAX_DOPRI5_STEPS,
        });
        assert_eq!(
            m,
            "t = 0.25: more than 1e7 steps (accepted and rejected) of dopri5: the problem may be stiff or the tolerances too tight"
        );
    }
}
