//! Linearization: the Jacobians of the residual `r(q, q̇, q̈) = M(q) q̈ − f(q, q̇, t, u)`
//! with respect to the coordinates and their rates, formed symbolically.
//!
//! About a state `(q₀, q̇₀)` with accelerations `q̈₀` (zero at an equilibrium), small
//! motions `δq` obey `M(q₀) δq̈ + C δq̇ + K δq = 0` with `C = ∂r/∂q̇` and `K = ∂r/∂q`
//! evaluated there. The `∂M/∂q · q̈₀` part of `K` is kept, so the same code serves states
//! that are not equilibria (a steadily spinning hub, a driven trajectory).

use crate::kane::Equations;
use kanegen_frontend::model::{JacobianMethod, ModelSpec};
use kanegen_frontend::symbolic::{Expr, ExprArena};

/// `K = ∂r/∂q` (row-major `n_u × n_q`), `C = ∂r/∂u` (`n_u × n_u`; `u` the speeds, the
/// rates `q̇` unless the model chooses others) and `∂f/∂inputs`.
#[derive(Clone)]
pub struct Jacobians {
    /// `∂r_i/∂q_k` at `[i * n_q + k]`.
    pub stiffness: Vec<Expr>,
    /// `∂r_i/∂u_k` at `[i * n_u + k]`.
    pub damping: Vec<Expr>,
    /// `∂f_i/∂u_k` (how the inputs enter `M q̈ = f`) at `[i * n_inputs + k]`.
    pub input: Vec<Expr>,
}

/// With `jacobians: auto`, the largest equations (nodes of the expression graph of `M`
/// and `f`) whose Jacobians are formed symbolically; bigger ones get central differences
/// at run time. Every shipped model is far below it (the largest, soft_capture_3joint,
/// 2,439 nodes; it asks for numerical Jacobians itself); a cantilever of 12 modes has
/// 25,877 clamped (symbolic: 0.43 s of generation) and 49,054 on a hub, whose symbolic
/// Jacobians took 0.8 of its 1.2 s of generation (numerical: 0.37 s in all).
pub const AUTO_SYMBOLIC_MAX: usize = 30_000;

/// The number of distinct nodes the mass matrix and the forcing of `eq` are made of.
pub fn equations_size(a: &ExprArena, eq: &Equations) -> usize {
    let mut seen = vec![false; a.len()];
    let mut stack: Vec<Expr> = eq.mass_matrix.iter().flatten().copied().collect();
    stack.extend(eq.forcing.iter().copied());
    let mut count = 0;
    while let Some(x) = stack.pop() {
        if std::mem::replace(&mut seen[x.index()], true) {
            continue;
        }
        count += 1;
        stack.extend_from_slice(a.node(x).children());
    }
    count
}

/// The residual's Jacobians of derived equations (in the model's arena); with
/// `jacobians: auto`, the model's method is decided here first ([`AUTO_SYMBOLIC_MAX`]).
pub fn jacobians(model: &mut ModelSpec, eq: &Equations) -> Jacobians {
    // The independent speeds (all of them without constraints).
    let ind = model.independent();
    let n = ind.len();
    if model.jacobians == JacobianMethod::Auto {
        model.jacobians = if equations_size(&model.arena, eq) > AUTO_SYMBOLIC_MAX {
            JacobianMethod::Numerical
        } else {
            JacobianMethod::Symbolic
        };
    }
    let a = &mut model.arena;
    let acc: Vec<Expr> = ind.iter().map(|&k| a.sym(model.speeds[k].a)).collect();
    let mut stiffness = Vec::with_capacity(n * n);
    let mut damping = Vec::with_capacity(n * n);
    // A model that asks for numerical Jacobians gets them from its equations at run
    // time: none are formed here (they are most of a big model's work and code).
    let symbolic = model.jacobians == JacobianMethod::Symbolic;
    for i in (0..n).filter(|_| symbolic) {
        let mut terms: Vec<Expr> = (0..n)
            .map(|j| a.mul(eq.mass_matrix[i][j], acc[j]))
            .collect();
        terms.push(a.neg(eq.forcing[i]));
        let r = a.add_all(&terms);
        for c in &model.coords {
            stiffness.push(a.diff(r, c.q));
        }
        for &k in &ind {
            let d = a.diff(eq.forcing[i], model.speeds[k].u);
            damping.push(a.neg(d));
        }
    }
    let inputs: Vec<_> = (0..model.inputs.len()).map(|k| model.inputs[k].1).collect();
    let mut input = Vec::with_capacity(n * inputs.len());
    for i in 0..n {
        for &u in &inputs {
            input.push(a.diff(eq.forcing[i], u));
        }
    }
    Jacobians {
        stiffness,
        damping,
        input,
    }
}
