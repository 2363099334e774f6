//! The generic solver's elimination of the dependent speeds of nonholonomic constraints
//! (see `kanegen_derive::constraints` for the symbolic one): at each state the
//! constraints `B u + b = 0` give `u_D = −B_D⁻¹ (B_I u_I + b)`, `C = [1; −B_D⁻¹ B_I]` and
//! `a_D = −B_D⁻¹ (Ḃ u + ḃ)`; the equations in the independent speeds are
//! `Cᵀ M C u̇_I = Cᵀ (f − M_{·D} a_D)`.

use super::GenericModel;
use nalgebra::DMatrix;

/// The constraints solved at one state.
pub struct Expanded {
    /// All speeds, the dependent ones filled in.
    pub full: Vec<f64>,
    /// `C` (`n × n_I`), row-major.
    pub c: Vec<f64>,
    /// `a_D`, the dependent speeds' rates at `u̇_I = 0`.
    pub bias: Vec<f64>,
    /// `B_D⁻¹` (`m × m`).
    pub binv: DMatrix<f64>,
    /// The dependent and independent speeds.
    pub dep: Vec<usize>,
    pub ind: Vec<usize>,
}

/// Solves the constraints at `(t, q)` for the independent speeds `qd`.
pub fn expand(g: &mut GenericModel, t: f64, q: &[f64], qd: &[f64]) -> Expanded {
    let n = g.n_q();
    let mut full = vec![0.0; n];
    let zero = vec![0.0; n];
    let terms = g.constraint_terms(t, q, &zero);
    let dep: Vec<usize> = terms.iter().map(|c| c.3).collect();
    let ind: Vec<usize> = (0..n).filter(|k| !dep.contains(k)).collect();
    for (&k, &v) in ind.iter().zip(qd) {
        full[k] = v;
    }
    let m = dep.len();
    let bd = DMatrix::from_fn(m, m, |i, j| terms[i].0[dep[j]]);
    let binv = bd
        .try_inverse()
        .unwrap_or_else(|| DMatrix::from_element(m, m, f64::NAN));
    let known: Vec<f64> = (terms.iter())
        .map(|(row, b, _, _)| ind.iter().map(|&k| row[k] * full[k]).sum::<f64>() + b)
        .collect();
    for i in 0..m {
        full[dep[i]] = -(0..m).map(|j| binv[(i, j)] * known[j]).sum::<f64>();
    }
    let ni = ind.len();
    let mut c = vec![0.0; n * ni];
    for (j, &k) in ind.iter().enumerate() {
        c[k * ni + j] = 1.0;
        for i in 0..m {
            c[dep[i] * ni + j] = -(0..m).map(|l| binv[(i, l)] * terms[l].0[k]).sum::<f64>();
        }
    }
    let rates = g.constraint_terms(t, q, &full);
    let bias = (0..m)
        .map(|i| -(0..m).map(|l| binv[(i, l)] * rates[l].2).sum::<f64>())
        .collect();
    Expanded {
        full,
        c,
        bias,
        binv,
        dep,
        ind,
    }
}

impl Expanded {
    /// `Cᵀ v` (length `n_I`) of a vector over all speeds.
    pub fn project(&self, v: &[f64]) -> Vec<f64> {
        let ni = self.ind.len();
        (0..ni)
            .map(|j| {
                v.iter()
                    .enumerate()
                    .map(|(k, x)| self.c[k * ni + j] * x)
                    .sum()
            })
            .collect()
    }

    /// The reduced mass matrix `Cᵀ M C` and forcing `Cᵀ (f − M_{·D} a_D)` of the full ones
    /// (row-major `n × n`, `n`).
    pub fn reduce(&self, m: &[f64], f: &[f64], m_out: &mut [f64], f_out: &mut [f64]) {
        let (n, ni) = (f.len(), self.ind.len());
        let mut mc = vec![0.0; n * ni];
        for k in 0..n {
            for j in 0..ni {
                mc[k * ni + j] = (0..n).map(|l| m[k * n + l] * self.c[l * ni + j]).sum();
            }
        }
        for i in 0..ni {
            for j in 0..ni {
                m_out[i * ni + j] = (0..n).map(|k| self.c[k * ni + i] * mc[k * ni + j]).sum();
            }
        }
        let fb: Vec<f64> = (0..n)
            .map(|k| {
                f[k] - (self.dep.iter().zip(&self.bias))
                    .map(|(&l, &a)| m[k * n + l] * a)
                    .sum::<f64>()
            })
            .collect();
        f_out.copy_from_slice(&self.project(&fb));
    }

    /// All speeds' rates `C u̇_I + [0; a_D]`.
    pub fn full_rates(&self, qdd: &[f64]) -> Vec<f64> {
        let (n, ni) = (self.full.len(), self.ind.len());
        let mut out: Vec<f64> = (0..n)
            .map(|k| (0..ni).map(|j| self.c[k * ni + j] * qdd[j]).sum())
            .collect();
        for (&k, &a) in self.dep.iter().zip(&self.bias) {
            out[k] += a;
        }
        out
    }
}
