//! The generic run-time solver: any model the generator accepts, read at run time and
//! evaluated numerically, with no symbolic step and no generated code. It is the second,
//! independent path of DESIGN.md (for checking and for benchmarks): the generated and
//! generic `q̈` of every model agree to rounding.
//!
//! [`GenericModel::new`] binds parameter values to a validated [`Model`]: every
//! parameter-only quantity is evaluated once (frame offsets and fixed rotations, inertias,
//! springs, the modal quantities of the beams by quadrature) and every buffer of the
//! evaluation is allocated. [`GenericModel::mass_matrix_and_forcing`] then runs the
//! recursions of `kanegen_derive::kane` on numbers (composite-rigid-body inertias for
//! `M`, Newton-Euler inertia wrenches for the bias forces, the elements that move
//! relative to their frames with exact partial velocities), without allocating; the
//! user's state-dependent formulas (generalized forces, load components) run on a small
//! private copy of their expressions.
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
mod formulas;
mod ldl;
pub mod spatial;

use kanegen_frontend::model::Model;

use bind::Data;
use dynamics::Work;
use formulas::Formulas;
use ldl::Ldl;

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
    formulas: Formulas,
    ldl: Ldl,
    m: Vec<f64>,
    f: Vec<f64>,
}

impl GenericModel {
    /// Binds `params` (in the order of `model.params`) with the default [`Options`].
    pub fn new(model: &Model, params: &[f64]) -> Result<GenericModel, String> {
        GenericModel::with_options(model, params, Options::default())
    }

    /// Binds `params` (in the order of `model.params`).
    pub fn with_options(
        model: &Model,
        params: &[f64],
        options: Options,
    ) -> Result<GenericModel, String> {
        let (data, formulas) = bind::bind(model, params, options.compress_beams)?;
        let n = data.n_q;
        Ok(GenericModel {
            work: Work::new(&data),
            data,
            formulas,
            ldl: Ldl::new(n),
            m: vec![0.0; n * n],
            f: vec![0.0; n],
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
            &mut self.formulas,
            t,
            q,
            qd,
            u,
            m_out,
            f_out,
        );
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
            &mut self.formulas,
            t,
            q,
            qd,
            u,
            &mut self.m,
            &mut self.f,
        );
        self.ldl.solve(&self.m, &self.f, out);
    }

    fn check(&self, q: &[f64], qd: &[f64], u: &[f64]) {
        let n = self.data.n_q;
        assert_eq!(q.len(), n, "expected {n} coordinates, got {}", q.len());
        assert_eq!(qd.len(), n, "expected {n} rates, got {}", qd.len());
        assert_eq!(
            u.len(),
            self.data.n_inputs,
            "expected {} inputs, got {}",
            self.data.n_inputs,
            u.len()
        );
    }
}
