//! Nonholonomic constraints: Kane's elimination of the dependent speeds.
//!
//! The constraints `B(q, t) u + b(q, t) = 0` (one row per constraint, each with the speed
//! it makes dependent) give the dependent speeds `u_D = −B_D⁻¹ (B_I u_I + b)` and, at the
//! acceleration level, `u̇_D = C_D u̇_I + a_D` with `C_D = −B_D⁻¹ B_I` and
//! `a_D = −B_D⁻¹ (Ḃ u + ḃ)`. With `C = [1; C_D]` the equations in the independent speeds
//! are Kane's `Cᵀ (M u̇ − f) = 0`: `M̃ = Cᵀ M C`, `f̃ = Cᵀ (f − M_{·D} a_D)`, every
//! expression with the dependent speeds (and their rates) replaced.

use crate::kane::Equations;
use kanegen_frontend::geometry::Vec3;
use kanegen_frontend::model::ModelSpec;
use kanegen_frontend::symbolic::{Expr, ExprArena, Symbol};
use rustc_hash::FxHashMap;

/// What the elimination adds to the equations: the dependent speeds and the constraints'
/// generalized forces.
#[derive(Clone, Default)]
pub struct Dependent {
    /// `u_D` of the coordinates, independent speeds and time, in constraint order.
    pub speeds: Vec<Expr>,
    /// The constraint forces `λ = B_D⁻ᵀ (M u̇ − f)_D` (the multipliers of `Bᵀ λ` in the full
    /// equations `M u̇ = f + Bᵀ λ`), of the state and the independent speeds' rates.
    pub forces: Vec<Expr>,
}

/// The inverse of a small symbolic matrix: the adjugate over the determinant up to 3 × 3
/// (singular only where the matrix is), else Gauss-Jordan elimination on its diagonal
/// (each constraint's own dependent speed has a coefficient that is not zero).
fn inverse(a: &mut ExprArena, m: &[Vec<Expr>]) -> Vec<Vec<Expr>> {
    let n = m.len();
    if n <= 3 {
        return adjugate_inverse(a, m);
    }
    let mut w: Vec<Vec<Expr>> = m.to_vec();
    let mut inv: Vec<Vec<Expr>> = (0..n)
        .map(|i| {
            (0..n)
                .map(|j| if i == j { a.one() } else { a.zero() })
                .collect()
        })
        .collect();
    for p in 0..n {
        let piv = a.pow(w[p][p], -1);
        for j in 0..n {
            w[p][j] = a.mul(w[p][j], piv);
            inv[p][j] = a.mul(inv[p][j], piv);
        }
        for r in 0..n {
            if r == p || a.is_zero(w[r][p]) {
                continue;
            }
            let f = w[r][p];
            for j in 0..n {
                let x = a.mul(f, w[p][j]);
                w[r][j] = a.sub(w[r][j], x);
                let y = a.mul(f, inv[p][j]);
                inv[r][j] = a.sub(inv[r][j], y);
            }
        }
    }
    inv
}

/// `adj(m) / det(m)` of a 1 × 1, 2 × 2 or 3 × 3 matrix.
fn adjugate_inverse(a: &mut ExprArena, m: &[Vec<Expr>]) -> Vec<Vec<Expr>> {
    let n = m.len();
    let det2 = |a: &mut ExprArena, p: Expr, q: Expr, r: Expr, s: Expr| {
        let x = a.mul(p, s);
        let y = a.mul(q, r);
        a.sub(x, y)
    };
    let adj: Vec<Vec<Expr>> = match n {
        1 => vec![vec![a.one()]],
        2 => {
            let (n01, n10) = (a.neg(m[0][1]), a.neg(m[1][0]));
            vec![vec![m[1][1], n01], vec![n10, m[0][0]]]
        }
        _ => {
            // adj_ij = cofactor_ji.
            let mut adj = vec![vec![a.zero(); 3]; 3];
            for (i, row) in adj.iter_mut().enumerate() {
                for (j, x) in row.iter_mut().enumerate() {
                    let (r0, r1) = ((j + 1) % 3, (j + 2) % 3);
                    let (c0, c1) = ((i + 1) % 3, (i + 2) % 3);
                    *x = det2(a, m[r0][c0], m[r0][c1], m[r1][c0], m[r1][c1]);
                }
            }
            adj
        }
    };
    let det = match n {
        1 => m[0][0],
        _ => {
            let t: Vec<Expr> = (0..n).map(|k| a.mul(m[0][k], adj[k][0])).collect();
            a.add_all(&t)
        }
    };
    let inv = a.pow(det, -1);
    adj.iter()
        .map(|row| row.iter().map(|&x| a.mul(x, inv)).collect())
        .collect()
}

/// `−m v`.
fn neg_apply(a: &mut ExprArena, m: &[Vec<Expr>], v: &[Expr]) -> Vec<Expr> {
    m.iter()
        .map(|row| {
            let t: Vec<Expr> = row.iter().zip(v).map(|(&x, &y)| a.mul(x, y)).collect();
            let s = a.add_all(&t);
            a.neg(s)
        })
        .collect()
}

/// The equations of a constrained model in its independent speeds (indexed in
/// [`ModelSpec::independent`] order), and the dependent speeds and constraint forces.
/// A model without constraints is returned as it is.
pub fn reduce(model: &mut ModelSpec, eq: Equations) -> (Equations, Dependent) {
    if model.constraints.is_empty() {
        return (eq, Dependent::default());
    }
    let ind = model.independent();
    let dep: Vec<usize> = model.constraints.iter().map(|c| c.dependent).collect();
    let a = &mut model.arena;
    let bd: Vec<Vec<Expr>> = (model.constraints.iter())
        .map(|c| dep.iter().map(|&k| c.row[k]).collect())
        .collect();
    let binv = inverse(a, &bd);
    // u_D = −B_D⁻¹ (B_I u_I + b).
    let known: Vec<Expr> = (model.constraints.iter())
        .map(|c| {
            let mut t: Vec<Expr> = ind
                .iter()
                .map(|&k| {
                    let u = a.sym(model.speeds[k].u);
                    a.mul(c.row[k], u)
                })
                .collect();
            t.push(c.rhs);
            a.add_all(&t)
        })
        .collect();
    let ud = neg_apply(a, &binv, &known);
    let speed_map: FxHashMap<Symbol, Expr> = dep
        .iter()
        .zip(&ud)
        .map(|(&k, &e)| (model.speeds[k].u, e))
        .collect();
    let mut memo = FxHashMap::default();
    let mut sub = |a: &mut ExprArena, e: Expr| a.substitute_memo(e, &speed_map, &mut memo);
    // a_D = −B_D⁻¹ (Ḃ u + ḃ) at u_D; u̇_D = C_D u̇_I + a_D.
    let rates: Vec<Expr> = model.constraints.iter().map(|c| c.rate).collect();
    let rates: Vec<Expr> = rates.into_iter().map(|e| sub(a, e)).collect();
    let ad = neg_apply(a, &binv, &rates);
    let cd: Vec<Vec<Expr>> = (ud.iter())
        .map(|&e| ind.iter().map(|&k| a.diff(e, model.speeds[k].u)).collect())
        .collect();
    let udd: Vec<Expr> = (cd.iter().zip(&ad))
        .map(|(row, &x)| {
            let mut t: Vec<Expr> = (row.iter().zip(&ind))
                .map(|(&c, &k)| {
                    let s = a.sym(model.speeds[k].a);
                    a.mul(c, s)
                })
                .collect();
            t.push(x);
            a.add_all(&t)
        })
        .collect();
    // The dependent speeds and their rates at once (`udd` holds neither).
    let mut accel_map: FxHashMap<Symbol, Expr> = dep
        .iter()
        .zip(&udd)
        .map(|(&k, &e)| (model.speeds[k].a, e))
        .collect();
    accel_map.extend(speed_map.iter().map(|(&k, &v)| (k, v)));
    let mut memo2 = FxHashMap::default();
    let mut sub_acc = |a: &mut ExprArena, e: Expr| a.substitute_memo(e, &accel_map, &mut memo2);
    // C = [1; C_D], by full speed index: column i of the independent speed ind[i].
    let n = model.speeds.len();
    let c_of = |k: usize, i: usize, a: &mut ExprArena| -> Expr {
        match dep.iter().position(|&d| d == k) {
            Some(j) => cd[j][i],
            None if ind[i] == k => a.one(),
            None => a.zero(),
        }
    };
    let ni = ind.len();
    let mut cm = vec![vec![a.zero(); ni]; n];
    for (k, row) in cm.iter_mut().enumerate() {
        for (i, x) in row.iter_mut().enumerate() {
            *x = c_of(k, i, a);
        }
    }
    let ct = |a: &mut ExprArena, v: &[Expr], i: usize| -> Expr {
        let t: Vec<Expr> = (0..n).map(|k| a.mul(cm[k][i], v[k])).collect();
        a.add_all(&t)
    };
    // M C, then Cᵀ (M C).
    let mc: Vec<Vec<Expr>> = (0..n)
        .map(|k| {
            (0..ni)
                .map(|j| {
                    let t: Vec<Expr> = (0..n)
                        .map(|l| a.mul(eq.mass_matrix[k][l], cm[l][j]))
                        .collect();
                    a.add_all(&t)
                })
                .collect()
        })
        .collect();
    // The upper triangle, column by column, mirrored.
    let cols: Vec<Vec<Expr>> = (0..ni)
        .map(|j| (0..n).map(|k| mc[k][j]).collect())
        .collect();
    let upper: Vec<Vec<Expr>> = (0..ni)
        .map(|j| (0..=j).map(|i| ct(a, &cols[j], i)).collect())
        .collect();
    let mass: Vec<Vec<Expr>> = (0..ni)
        .map(|i| {
            (0..ni)
                .map(|j| if i <= j { upper[j][i] } else { upper[i][j] })
                .collect()
        })
        .collect();
    // f − M_{·D} a_D, substituted.
    let fb: Vec<Expr> = (0..n)
        .map(|k| {
            let f = sub(a, eq.forcing[k]);
            let t: Vec<Expr> = (dep.iter().zip(&ad))
                .map(|(&l, &x)| a.mul(eq.mass_matrix[k][l], x))
                .collect();
            let m = a.add_all(&t);
            a.sub(f, m)
        })
        .collect();
    let forcing: Vec<Expr> = (0..ni).map(|i| ct(a, &fb, i)).collect();
    let cf: Vec<Expr> = eq.coordinate_forces.iter().map(|&e| sub(a, e)).collect();
    let coordinate_forces: Vec<Expr> = (0..ni).map(|i| ct(a, &cf, i)).collect();
    // λ = B_D⁻ᵀ (M u̇ − f)_D with u̇ = C u̇_I + [0; a_D].
    let full_acc: Vec<Expr> = (0..n)
        .map(|k| match dep.iter().position(|&d| d == k) {
            Some(j) => udd[j],
            None => a.sym(model.speeds[k].a),
        })
        .collect();
    let resid: Vec<Expr> = dep
        .iter()
        .map(|&k| {
            let t: Vec<Expr> = (0..n)
                .map(|l| a.mul(eq.mass_matrix[k][l], full_acc[l]))
                .collect();
            let ma = a.add_all(&t);
            let f = sub(a, eq.forcing[k]);
            a.sub(ma, f)
        })
        .collect();
    let m = dep.len();
    let forces: Vec<Expr> = (0..m)
        .map(|i| {
            let t: Vec<Expr> = (0..m).map(|j| a.mul(binv[j][i], resid[j])).collect();
            a.add_all(&t)
        })
        .collect();
    let v3 = |a: &mut ExprArena, v: &Vec3, f: &mut dyn FnMut(&mut ExprArena, Expr) -> Expr| {
        [f(a, v[0]), f(a, v[1]), f(a, v[2])]
    };
    let mut s1 = |a: &mut ExprArena, e: Expr| sub(a, e);
    let point_velocities = (eq.point_velocities.iter())
        .map(|v| v3(a, v, &mut s1))
        .collect();
    let body_angular_velocities = (eq.body_angular_velocities.iter())
        .map(|v| v3(a, v, &mut s1))
        .collect();
    let kinematics = eq.kinematics.iter().map(|&e| s1(a, e)).collect();
    let kinetic_energy = s1(a, eq.kinetic_energy);
    let mut s2 = |a: &mut ExprArena, e: Expr| sub_acc(a, e);
    let point_accelerations = (eq.point_accelerations.iter())
        .map(|v| v3(a, v, &mut s2))
        .collect();
    let reduced = Equations {
        kinematics,
        mass_matrix: mass,
        forcing,
        coordinate_forces,
        kinetic_energy,
        potential_energy: eq.potential_energy,
        point_positions: eq.point_positions,
        point_velocities,
        point_accelerations,
        body_rotations: eq.body_rotations,
        body_angular_velocities,
        dependent_speeds: Vec::new(),
        constraint_forces: Vec::new(),
        position_constraints: Vec::new(),
        position_jacobian: Vec::new(),
    };
    (reduced, Dependent { speeds: ud, forces })
}
