//! The generic run-time solver: any model the generator accepts, read at run time and
//! evaluated numerically, with no symbolic step and no generated code. It is the second,
//! independent path of DESIGN.md (for checking and for benchmarks): the generated and
//! generic `q̈` of every model agree to rounding.
//!
//! [`GenericModel::new`] binds parameter values to a validated [`ModelSpec`]: every
//! parameter-only quantity is evaluated once (frame offsets and fixed rotations, inertias,
//! springs, the modal quantities of the beams by quadrature) and every buffer of the
//! evaluation is allocated. [`GenericModel::mass_matrix_and_forcing`] then runs the
//! recursions of `kanegen_derive::kane` on numbers (composite-rigid-body inertias for
//! `M`, Newton-Euler inertia wrenches for the bias forces, the elements that move
//! relative to their frames with exact partial velocities), without allocating; the
//! user's state-dependent formulas (generalized forces, load components) run on a small
//! private copy of their expressions ([`crate::formulas`]). The energies, the named
//! points and the bodies' rotations and angular velocities come from a forward pass of
//! the frames' kinematics in the ground frame.
//!
//! [`Generic`] is the model read at run time as a [`kanegen_models::Model`], and
//! [`GenericBound`] its bound form, a [`kanegen_models::BoundModel`]: the generic solver
//! serves everything the generated code serves through the same traits, so the
//! simulator and the analysis take either (see [`crate::source::resolve_model`]).
//!
//! ```
//! use kanegen::generic::GenericModel;
//! let text = kanegen_models::find("double_pendulum").unwrap().source();
//! let model = kanegen_frontend::model::load(text, "models/double_pendulum.yaml").unwrap();
//! let defaults: Vec<f64> = model.params.iter().map(|p| p.default).collect();
//! let mut g = GenericModel::new(&model, &defaults).unwrap();
//! let mut qdd = [0.0; 2];
//! g.qdd(0.0, &[0.3, -0.2], &[0.0, 0.0], &[0.0, 0.0], &mut qdd);
//! assert!(qdd.iter().all(|a| a.is_finite()));
//! ```

mod bind;
mod dynamics;
mod kinematics;
mod ldl;
mod reduce;
mod runtime;
pub mod spatial;

use kanegen_frontend::model::ModelSpec;
use kanegen_frontend::symbolic::Expr;

use crate::formulas::{Formulas, Values};
use bind::Data;
use dynamics::Work;
use kinematics::Kin;
use ldl::Ldl;

pub use runtime::{Generic, GenericBound, SOLVER};

/// How a model is bound.
#[derive(Clone, Copy, Debug)]
pub struct Options {
    /// Replace each beam's 320 quadrature points by the at most `2 + n + n (n + 1) / 2`
    /// equivalent feature points of their Gram matrix (same sums to rounding, much
    /// faster); on by default.
    pub compress_beams: bool,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            compress_beams: true,
        }
    }
}

/// A model with bound parameters, ready for allocation-free evaluations.
pub struct GenericModel {
    data: Data,
    work: Work,
    kin: Kin,
    formulas: Formulas,
    values: Values,
    ldl: Ldl,
    m: Vec<f64>,
    f: Vec<f64>,
    /// Zero rates and inputs, for what depends on `q` only.
    zero_qd: Vec<f64>,
    zero_u: Vec<f64>,
}

/// The Jacobians `K = ∂r/∂q` (`n × n_q`) and `C = ∂r/∂q̇` (`n × n`, row-major) of the
/// residual `r = M q̈ − f` by central differences (step `1e-6 max(|x|, 1)` in each
/// coordinate and speed), `dynamics` giving `(M, f)` at a state.
pub(super) fn central_jacobians(
    q: &[f64],
    qd: &[f64],
    qdd: &[f64],
    k_out: &mut [f64],
    c_out: &mut [f64],
    mut dynamics: impl FnMut(&[f64], &[f64]) -> (Vec<f64>, Vec<f64>),
) {
    let (nq, n) = (q.len(), qd.len());
    let mut residual = |q: &[f64], qd: &[f64]| -> Vec<f64> {
        let (m, f) = dynamics(q, qd);
        (0..n)
            .map(|i| (0..n).map(|j| m[i * n + j] * qdd[j]).sum::<f64>() - f[i])
            .collect()
    };
    for (which, out, cols) in [(0, &mut *k_out, nq), (1, &mut *c_out, n)] {
        for col in 0..cols {
            let base = if which == 0 { q[col] } else { qd[col] };
            let h = 1e-6 * base.abs().max(1.0);
            let (mut qp, mut qdp) = (q.to_vec(), qd.to_vec());
            let x = if which == 0 { &mut qp } else { &mut qdp };
            x[col] = base + h;
            let rp = residual(&qp, &qdp);
            let x = if which == 0 { &mut qp } else { &mut qdp };
            x[col] = base - h;
            let rm = residual(&qp, &qdp);
            for row in 0..n {
                out[row * cols + col] = (rp[row] - rm[row]) / (2.0 * h);
            }
        }
    }
}

impl GenericModel {
    /// Binds `params` (in the order of `model.params`) with the default [`Options`].
    pub fn new(model: &ModelSpec, params: &[f64]) -> Result<GenericModel, String> {
        GenericModel::with_options(model, params, Options::default())
    }

    /// Binds `params` (in the order of `model.params`).
    pub fn with_options(
        model: &ModelSpec,
        params: &[f64],
        options: Options,
    ) -> Result<GenericModel, String> {
        let (data, formulas) = bind::bind(model, params, options.compress_beams)?;
        let (n, n_inputs) = (data.n_q, data.n_inputs);
        Ok(GenericModel {
            work: Work::new(&data),
            kin: Kin::new(&data),
            data,
            formulas,
            values: Values::new(),
            ldl: Ldl::new(n),
            m: vec![0.0; n * n],
            f: vec![0.0; n],
            zero_qd: vec![0.0; n],
            zero_u: vec![0.0; n_inputs],
        })
    }

    /// Number of coordinates.
    pub fn n_q(&self) -> usize {
        self.data.n_q
    }

    /// Number of inputs.
    pub fn n_inputs(&self) -> usize {
        self.data.n_inputs
    }

    /// Number of weighted points that stand for the beams (quadrature or feature points).
    pub fn n_beam_points(&self) -> usize {
        self.data
            .elements
            .iter()
            .map(|e| match &e.kind {
                bind::Kind::Points { weights, .. } => weights.len(),
                bind::Kind::Slider { .. } => 0,
            })
            .sum()
    }

    /// Mass matrix `M(q)` (row-major, `n_q × n_q`) into `m_out` and forcing
    /// `f(t, q, q̇, inputs)` into `f_out`, with `M q̈ = f`. Panics on wrong lengths.
    pub fn mass_matrix_and_forcing(
        &mut self,
        t: f64,
        q: &[f64],
        qd: &[f64],
        u: &[f64],
        m_out: &mut [f64],
        f_out: &mut [f64],
    ) {
        let n = self.data.n_q;
        self.check(q, qd, u);
        assert_eq!(
            m_out.len(),
            n * n,
            "mass matrix output needs {} values",
            n * n
        );
        assert_eq!(f_out.len(), n, "forcing output needs {n} values");
        dynamics::evaluate(
            &self.data,
            &mut self.work,
            &self.formulas,
            &mut self.values,
            t,
            q,
            qd,
            u,
            m_out,
            f_out,
        );
    }

    /// Mass matrix `M(q)` (row-major, `n_q × n_q`). Panics on wrong lengths.
    pub fn mass_matrix(&mut self, q: &[f64], out: &mut [f64]) {
        let n = self.data.n_q;
        self.check_coords(q);
        assert_eq!(
            out.len(),
            n * n,
            "mass matrix output needs {} values",
            n * n
        );
        dynamics::evaluate(
            &self.data,
            &mut self.work,
            &self.formulas,
            &mut self.values,
            0.0,
            q,
            &self.zero_qd,
            &self.zero_u,
            out,
            &mut self.f,
        );
    }

    /// Forcing `f(t, q, q̇, inputs)`. Panics on wrong lengths.
    pub fn forcing(&mut self, t: f64, q: &[f64], qd: &[f64], u: &[f64], out: &mut [f64]) {
        let n = self.data.n_q;
        self.check(q, qd, u);
        assert_eq!(out.len(), n, "forcing output needs {n} values");
        dynamics::evaluate(
            &self.data,
            &mut self.work,
            &self.formulas,
            &mut self.values,
            t,
            q,
            qd,
            u,
            &mut self.m,
            out,
        );
    }

    /// The generalized forces of the force elements written on each coordinate (springs,
    /// dampers, modal stiffness, `forces` entries): the forcing with its bias (inertia
    /// terms, gravity, loads on bodies) added back. Panics on wrong lengths.
    pub fn coordinate_forces(&mut self, t: f64, q: &[f64], qd: &[f64], u: &[f64], out: &mut [f64]) {
        self.forcing(t, q, qd, u, out);
        for (f, b) in out.iter_mut().zip(&self.work.bias) {
            *f += b;
        }
    }

    /// Coordinate accelerations `q̈` (LDLᵀ solve of `M q̈ = f`; NaN if `M` is not
    /// positive definite). Panics on wrong lengths.
    pub fn qdd(&mut self, t: f64, q: &[f64], qd: &[f64], u: &[f64], out: &mut [f64]) {
        let n = self.data.n_q;
        self.check(q, qd, u);
        assert_eq!(out.len(), n, "qdd output needs {n} values");
        dynamics::evaluate(
            &self.data,
            &mut self.work,
            &self.formulas,
            &mut self.values,
            t,
            q,
            qd,
            u,
            &mut self.m,
            &mut self.f,
        );
        self.ldl.solve(&self.m, &self.f, out);
    }

    /// Number of named points.
    pub fn n_points(&self) -> usize {
        self.data.points.len()
    }

    /// Number of bodies (the ground excluded).
    pub fn n_bodies(&self) -> usize {
        self.data.bodies.len()
    }

    /// Kinetic energy `½ q̇ᵀ M(q) q̇` (the kinematics are scleronomic: every frame and
    /// mass moves with `q` only).
    pub fn kinetic_energy(&mut self, q: &[f64], qd: &[f64]) -> f64 {
        let n = self.data.n_q;
        self.check_coords(q);
        self.check_len(qd, "rates");
        dynamics::evaluate(
            &self.data,
            &mut self.work,
            &self.formulas,
            &mut self.values,
            0.0,
            q,
            qd,
            &self.zero_u,
            &mut self.m,
            &mut self.f,
        );
        let mut t = 0.0;
        for i in 0..n {
            let row: f64 = (0..n).map(|j| self.m[i * n + j] * qd[j]).sum();
            t += qd[i] * row;
        }
        0.5 * t
    }

    /// Potential energy: springs, modal stiffness and gravity.
    pub fn potential_energy(&mut self, q: &[f64]) -> f64 {
        self.check_coords(q);
        kinematics::potential_energy(&self.data, &mut self.kin, q)
    }

    /// Positions of the named points in ground coordinates.
    pub fn point_positions(&mut self, q: &[f64], out: &mut [[f64; 3]]) {
        self.check_coords(q);
        self.check_out(out.len(), self.n_points(), "point");
        kinematics::frames(&self.data, &mut self.kin, q, None, None);
        kinematics::point_positions(&self.data, &mut self.kin, q, out);
    }

    /// Velocities of the named points in the ground frame.
    pub fn point_velocities(&mut self, q: &[f64], qd: &[f64], out: &mut [[f64; 3]]) {
        self.check_coords(q);
        self.check_len(qd, "rates");
        self.check_out(out.len(), self.n_points(), "point");
        kinematics::frames(&self.data, &mut self.kin, q, Some(qd), None);
        kinematics::point_velocities(&self.data, &mut self.kin, q, qd, out);
    }

    /// Accelerations of the named points in the ground frame, given `q̈`.
    pub fn point_accelerations(
        &mut self,
        q: &[f64],
        qd: &[f64],
        qdd: &[f64],
        out: &mut [[f64; 3]],
    ) {
        self.check_coords(q);
        self.check_len(qd, "rates");
        self.check_len(qdd, "accelerations");
        self.check_out(out.len(), self.n_points(), "point");
        kinematics::frames(&self.data, &mut self.kin, q, Some(qd), Some(qdd));
        kinematics::point_accelerations(&self.data, &mut self.kin, q, qd, qdd, out);
    }

    /// Rotation matrices `R_N←body` of the bodies (ground excluded).
    pub fn body_rotations(&mut self, q: &[f64], out: &mut [[[f64; 3]; 3]]) {
        self.check_coords(q);
        self.check_out(out.len(), self.n_bodies(), "body");
        kinematics::frames(&self.data, &mut self.kin, q, None, None);
        kinematics::body_rotations(&self.data, &self.kin, out);
    }

    /// Origins of the bodies' frames (ground excluded) in ground coordinates.
    pub fn body_origins(&mut self, q: &[f64], out: &mut [[f64; 3]]) {
        self.check_coords(q);
        self.check_out(out.len(), self.n_bodies(), "body");
        kinematics::frames(&self.data, &mut self.kin, q, None, None);
        kinematics::body_origins(&self.data, &self.kin, out);
    }

    /// The attachment point `R` and the particle `P` of each slider absorber, in ground
    /// coordinates, in the order of the model's absorbers.
    pub fn slider_positions(&mut self, q: &[f64]) -> Vec<([f64; 3], [f64; 3])> {
        self.check_coords(q);
        kinematics::frames(&self.data, &mut self.kin, q, None, None);
        kinematics::slider_positions(&self.data, &mut self.kin, q)
    }

    /// Where each of the model's loads acts and its force at the state, both in ground
    /// coordinates.
    pub fn load_arrows(
        &mut self,
        t: f64,
        q: &[f64],
        qd: &[f64],
        u: &[f64],
    ) -> Vec<([f64; 3], [f64; 3])> {
        self.check(q, qd, u);
        self.formulas.eval(t, q, qd, u, &[], &mut self.values);
        kinematics::frames(&self.data, &mut self.kin, q, None, None);
        kinematics::load_arrows(&self.data, &mut self.kin, &self.values, q)
    }

    /// Angular velocities of the bodies (ground excluded) in the ground frame.
    pub fn body_angular_velocities(&mut self, q: &[f64], qd: &[f64], out: &mut [[f64; 3]]) {
        self.check_coords(q);
        self.check_len(qd, "rates");
        self.check_out(out.len(), self.n_bodies(), "body");
        kinematics::frames(&self.data, &mut self.kin, q, Some(qd), None);
        kinematics::body_angular_velocities(&self.data, &self.kin, out);
    }

    /// Input matrix `∂f/∂u` (row-major `n_q × n_inputs`) by central differences of the
    /// forcing (step `1e-6 max(|u_k|, 1)`; exact to rounding where `f` is affine in the
    /// inputs, as for generalized forces and loads given by inputs).
    pub fn input_matrix(&mut self, t: f64, q: &[f64], qd: &[f64], u: &[f64], out: &mut [f64]) {
        let (n, ni) = (self.data.n_q, self.data.n_inputs);
        self.check(q, qd, u);
        assert_eq!(
            out.len(),
            n * ni,
            "input matrix output needs {} values",
            n * ni
        );
        let mut m = vec![0.0; n * n];
        let (mut fp, mut fm) = (vec![0.0; n], vec![0.0; n]);
        let mut up = u.to_vec();
        for k in 0..ni {
            let h = 1e-6 * u[k].abs().max(1.0);
            up[k] = u[k] + h;
            self.mass_matrix_and_forcing(t, q, qd, &up, &mut m, &mut fp);
            up[k] = u[k] - h;
            self.mass_matrix_and_forcing(t, q, qd, &up, &mut m, &mut fm);
            up[k] = u[k];
            for i in 0..n {
                out[i * ni + k] = (fp[i] - fm[i]) / (2.0 * h);
            }
        }
    }

    /// Jacobians `K = ∂r/∂q` and `C = ∂r/∂q̇` (row-major) of the residual
    /// `r = M(q) q̈ − f(q, q̇, t, u)` at a state and accelerations, by central differences
    /// of the residual (step `1e-6 max(|x|, 1)` in each coordinate and rate). They agree
    /// with the generated code's symbolic Jacobians to about 1e-8 relative (at most 6e-8
    /// over the built-in models' seeded test states).
    #[allow(
        clippy::too_many_arguments,
        reason = "the state, its accelerations and two outputs"
    )]
    pub fn linearization(
        &mut self,
        t: f64,
        q: &[f64],
        qd: &[f64],
        qdd: &[f64],
        u: &[f64],
        k_out: &mut [f64],
        c_out: &mut [f64],
    ) {
        let (n, nq) = (self.data.n_q, self.data.n_coords);
        self.check(q, qd, u);
        self.check_len(qdd, "accelerations");
        assert!(
            k_out.len() == n * nq && c_out.len() == n * n,
            "Jacobian outputs need {} and {} values",
            n * nq,
            n * n
        );
        central_jacobians(q, qd, qdd, k_out, c_out, |q, qd| {
            let (mut m, mut f) = (vec![0.0; n * n], vec![0.0; n]);
            self.mass_matrix_and_forcing(t, q, qd, u, &mut m, &mut f);
            (m, f)
        });
    }

    /// The kinematic equations `q̇ = N(q) qd`: each coordinate's rate from the speeds
    /// (a copy of `qd` when the speeds are the rates).
    pub fn kinematics(&mut self, q: &[f64], qd: &[f64], out: &mut [f64]) {
        self.check_coords(q);
        self.check_len(qd, "speeds");
        self.check_out(out.len(), self.data.n_coords, "rate");
        match &self.data.kinematics {
            None => out.copy_from_slice(qd),
            Some(k) => {
                self.formulas
                    .eval(0.0, q, qd, &self.zero_u, &[], &mut self.values);
                for (o, &e) in out.iter_mut().zip(k) {
                    *o = self.values.get(e);
                }
            }
        }
    }

    /// The nonholonomic constraints at a state (all speeds `qd`): for each, its row `B`
    /// (one entry per speed), `b` and the rate `Ḃ u + ḃ`, and its dependent speed.
    pub fn constraint_terms(
        &mut self,
        t: f64,
        q: &[f64],
        qd: &[f64],
    ) -> Vec<(Vec<f64>, f64, f64, usize)> {
        if self.data.constraints.is_empty() {
            return Vec::new();
        }
        self.formulas
            .eval(t, q, qd, &self.zero_u, &[], &mut self.values);
        let v = &self.values;
        (self.data.constraints.iter())
            .map(|c| {
                let row = c.row.iter().map(|&e| v.get(e)).collect();
                (row, v.get(c.rhs), v.get(c.rate), c.dependent)
            })
            .collect()
    }

    /// Scales each unit quaternion in `q` back to unit length (a zero one becomes the
    /// identity, `e0 = 1`), then solves the configuration constraints for the coordinates
    /// they determine (Newton, as the generated code does).
    pub fn normalize(&mut self, q: &mut [f64]) {
        self.normalize_quaternions(q);
        let loops: Vec<(Expr, usize, usize)> = (self.data.constraints.iter().enumerate())
            .filter_map(|(i, c)| c.position.map(|p| (p, c.dependent, i)))
            .collect();
        if loops.is_empty() {
            return;
        }
        let m = loops.len();
        let scale = q.iter().fold(1.0f64, |s, x| s.max(x.abs()));
        let zero = vec![0.0; self.data.n_q];
        // φ and its Jacobian at q.
        let at = |s: &mut GenericModel, q: &[f64]| {
            s.formulas
                .eval(0.0, q, &zero, &s.zero_u, &[], &mut s.values);
            let v = &s.values;
            let f: Vec<f64> = loops.iter().map(|l| v.get(l.0)).collect();
            let rows = &s.data.constraints;
            let j =
                nalgebra::DMatrix::from_fn(m, m, |i, k| v.get(rows[loops[i].2].row[loops[k].1]));
            (f, j)
        };
        let norm = |f: &[f64]| f.iter().map(|x| x * x).sum::<f64>();
        let (mut f, mut j) = at(self, q);
        for _ in 0..100 {
            if f.iter().all(|x| x.abs() <= 1e-13 * scale) {
                return;
            }
            let Some(dx) = j
                .clone()
                .lu()
                .solve(&nalgebra::DVector::from_vec(f.clone()))
            else {
                break;
            };
            let start = q.to_vec();
            let mut step = 1.0;
            loop {
                for (k, l) in loops.iter().enumerate() {
                    q[l.1] = start[l.1] - step * dx[k];
                }
                let (f2, j2) = at(self, q);
                if norm(&f2) < norm(&f) || step < 1e-6 {
                    (f, j) = (f2, j2);
                    break;
                }
                step /= 2.0;
            }
        }
        self.formulas
            .eval(0.0, q, &zero, &self.zero_u, &[], &mut self.values);
        if loops
            .iter()
            .any(|l| self.values.get(l.0).abs() > 1e-9 * scale)
        {
            for l in &loops {
                q[l.1] = f64::NAN;
            }
        }
    }

    /// Scales each unit quaternion back to unit length.
    fn normalize_quaternions(&self, q: &mut [f64]) {
        for e in &self.data.quaternions {
            let n = e.iter().map(|&i| q[i] * q[i]).sum::<f64>().sqrt();
            if n > 0.0 {
                for &i in e {
                    q[i] /= n;
                }
            } else {
                q[e[0]] = 1.0;
            }
        }
    }

    fn check_coords(&self, q: &[f64]) {
        let n = self.data.n_coords;
        assert_eq!(q.len(), n, "expected {n} coordinates, got {}", q.len());
    }

    fn check_len(&self, v: &[f64], what: &str) {
        let n = self.data.n_q;
        assert_eq!(v.len(), n, "expected {n} {what}, got {}", v.len());
    }

    fn check_out(&self, got: usize, want: usize, what: &str) {
        assert_eq!(
            got, want,
            "expected room for {want} {what} values, got {got}"
        );
    }

    fn check(&self, q: &[f64], qd: &[f64], u: &[f64]) {
        let n = self.data.n_q;
        self.check_coords(q);
        assert_eq!(qd.len(), n, "expected {n} speeds, got {}", qd.len());
        assert_eq!(
            u.len(),
            self.data.n_inputs,
            "expected {} inputs, got {}",
            self.data.n_inputs,
            u.len()
        );
    }
}
