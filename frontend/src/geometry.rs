//! Symbolic 3-vectors and 3×3 matrices over an [`ExprArena`]: the algebra of frames and
//! rotations shared by model building (joints to frames) and Kane's method.
//!
//! Products are formed term by term through the arena's canonicalising constructors, so
//! zeros and ones fold away and equal entries are one node; rotation matrices are never
//! multiplied out beyond what the model's chain of frames needs.

use crate::symbolic::{Expr, ExprArena};

/// A 3-vector of expressions.
pub type Vec3 = [Expr; 3];
/// A 3×3 matrix of expressions, row-major.
pub type Mat3 = [[Expr; 3]; 3];

/// Whether `m` is the identity, structurally.
pub fn is_identity(a: &ExprArena, m: &Mat3) -> bool {
    (0..3).all(|i| {
        (0..3).all(|j| {
            if i == j {
                a.is_one(m[i][j])
            } else {
                a.is_zero(m[i][j])
            }
        })
    })
}

/// The 3×3 identity.
pub fn ident(a: &mut ExprArena) -> Mat3 {
    let (z, o) = (a.zero(), a.one());
    [[o, z, z], [z, o, z], [z, z, o]]
}

/// `s` times the numeric `axis`.
pub fn scale_axis(a: &mut ExprArena, axis: [f64; 3], s: Expr) -> Vec3 {
    let v = axis.map(|c| a.float(c));
    scale(a, s, &v)
}

/// `u + v`.
pub fn vec_add(a: &mut ExprArena, u: &Vec3, v: &Vec3) -> Vec3 {
    [a.add(u[0], v[0]), a.add(u[1], v[1]), a.add(u[2], v[2])]
}

/// `M v`.
pub fn mat_vec(a: &mut ExprArena, m: &Mat3, v: &Vec3) -> Vec3 {
    let mut out = [v[0]; 3];
    for (i, row) in m.iter().enumerate() {
        let terms: Vec<Expr> = (0..3).map(|j| a.mul(row[j], v[j])).collect();
        out[i] = a.add_all(&terms);
    }
    out
}

/// `Mᵀ v`.
pub fn mat_t_vec(a: &mut ExprArena, m: &Mat3, v: &Vec3) -> Vec3 {
    let mut out = [v[0]; 3];
    for (i, o) in out.iter_mut().enumerate() {
        let terms: Vec<Expr> = (0..3).map(|j| a.mul(m[j][i], v[j])).collect();
        *o = a.add_all(&terms);
    }
    out
}

/// `A B`.
pub fn mat_mul(a: &mut ExprArena, x: &Mat3, y: &Mat3) -> Mat3 {
    let mut out = [[x[0][0]; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            let terms: Vec<Expr> = (0..3).map(|k| a.mul(x[i][k], y[k][j])).collect();
            out[i][j] = a.add_all(&terms);
        }
    }
    out
}

/// Rotation by `angle` about the unit `axis` (child → parent coordinates).
pub fn rotation(a: &mut ExprArena, axis: [f64; 3], angle: Expr) -> Mat3 {
    let c = a.cos(angle);
    let s = a.sin(angle);
    let unit = |i: usize| axis[i] == 1.0 && axis.iter().filter(|&&x| x == 0.0).count() == 2;
    let (z, o) = (a.zero(), a.one());
    let ns = a.neg(s);
    if unit(0) {
        return [[o, z, z], [z, c, ns], [z, s, c]];
    }
    if unit(1) {
        return [[c, z, s], [z, o, z], [ns, z, c]];
    }
    if unit(2) {
        return [[c, ns, z], [s, c, z], [z, z, o]];
    }
    // Rodrigues: R = c I + (1 - c) a aᵀ + s [a]×.
    let one_c = a.sub(o, c);
    let ax = axis.map(|x| a.float(x));
    let mut r = [[z; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            let aa = a.mul_all(&[one_c, ax[i], ax[j]]);
            r[i][j] = if i == j { a.add(c, aa) } else { aa };
        }
    }
    let cross = [
        [None, Some((2, -1)), Some((1, 1))],
        [Some((2, 1)), None, Some((0, -1))],
        [Some((1, -1)), Some((0, 1)), None],
    ];
    for i in 0..3 {
        for j in 0..3 {
            if let Some((k, sign)) = cross[i][j] {
                let sg = a.int(sign);
                let t = a.mul_all(&[sg, s, ax[k]]);
                r[i][j] = a.add(r[i][j], t);
            }
        }
    }
    r
}

/// `u × v`.
pub fn cross(a: &mut ExprArena, u: &Vec3, v: &Vec3) -> Vec3 {
    let t = |a: &mut ExprArena, i: usize, j: usize| {
        let p = a.mul(u[i], v[j]);
        let m = a.mul(u[j], v[i]);
        a.sub(p, m)
    };
    [t(a, 1, 2), t(a, 2, 0), t(a, 0, 1)]
}

/// `u · v`.
pub fn dot(a: &mut ExprArena, u: &Vec3, v: &Vec3) -> Expr {
    let terms: Vec<Expr> = (0..3).map(|i| a.mul(u[i], v[i])).collect();
    a.add_all(&terms)
}

/// `s v`, entry by entry.
pub fn scale(a: &mut ExprArena, s: Expr, v: &Vec3) -> Vec3 {
    [a.mul(s, v[0]), a.mul(s, v[1]), a.mul(s, v[2])]
}

/// `u − v`.
pub fn sub(a: &mut ExprArena, u: &Vec3, v: &Vec3) -> Vec3 {
    [a.sub(u[0], v[0]), a.sub(u[1], v[1]), a.sub(u[2], v[2])]
}

/// `M v` for a symmetric `M` (the same product as [`mat_vec`]).
pub fn sym_mat_vec(a: &mut ExprArena, m: &Mat3, v: &Vec3) -> Vec3 {
    mat_vec(a, m, v)
}
