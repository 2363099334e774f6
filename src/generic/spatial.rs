//! Small fixed-size algebra of the generic solver: 3-vectors, 3×3 matrices (row-major),
//! sparse rotations and rigid-body inertias about a frame origin. Everything is `Copy`
//! and lives on the stack, so the per-evaluation recursion never allocates. (These play
//! the part of nalgebra's `Vector3`/`Matrix3`, which the root package only has as a
//! dev-dependency; the sparse [`Rot`] is what a general matrix type would not give.)

use std::ops::{Add, AddAssign, Index, IndexMut, Mul, Neg, Sub, SubAssign};

/// A 3-vector (components in some frame, named at the use).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct V3(pub [f64; 3]);

impl V3 {
    /// The zero vector.
    pub const ZERO: V3 = V3([0.0; 3]);

    /// `u · v`.
    #[inline]
    pub fn dot(self, v: V3) -> f64 {
        self.0[0] * v.0[0] + self.0[1] * v.0[1] + self.0[2] * v.0[2]
    }

    /// `u × v`.
    #[inline]
    pub fn cross(self, v: V3) -> V3 {
        let (a, b) = (self.0, v.0);
        V3([
            a[1] * b[2] - a[2] * b[1],
            a[2] * b[0] - a[0] * b[2],
            a[0] * b[1] - a[1] * b[0],
        ])
    }

    /// `|u|²`.
    #[inline]
    pub fn norm_squared(self) -> f64 {
        self.dot(self)
    }
}

impl Index<usize> for V3 {
    type Output = f64;
    #[inline]
    fn index(&self, i: usize) -> &f64 {
        &self.0[i]
    }
}

impl IndexMut<usize> for V3 {
    #[inline]
    fn index_mut(&mut self, i: usize) -> &mut f64 {
        &mut self.0[i]
    }
}

impl Add for V3 {
    type Output = V3;
    #[inline]
    fn add(self, v: V3) -> V3 {
        V3([self.0[0] + v.0[0], self.0[1] + v.0[1], self.0[2] + v.0[2]])
    }
}

impl Sub for V3 {
    type Output = V3;
    #[inline]
    fn sub(self, v: V3) -> V3 {
        V3([self.0[0] - v.0[0], self.0[1] - v.0[1], self.0[2] - v.0[2]])
    }
}

impl Neg for V3 {
    type Output = V3;
    #[inline]
    fn neg(self) -> V3 {
        V3([-self.0[0], -self.0[1], -self.0[2]])
    }
}

impl Mul<V3> for f64 {
    type Output = V3;
    #[inline]
    fn mul(self, v: V3) -> V3 {
        V3([self * v.0[0], self * v.0[1], self * v.0[2]])
    }
}

impl AddAssign for V3 {
    #[inline]
    fn add_assign(&mut self, v: V3) {
        *self = *self + v;
    }
}

impl SubAssign for V3 {
    #[inline]
    fn sub_assign(&mut self, v: V3) {
        *self = *self - v;
    }
}

/// A 3×3 matrix, row-major.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct M3(pub [[f64; 3]; 3]);

impl M3 {
    /// The identity.
    pub const IDENTITY: M3 = M3([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]);
    /// The zero matrix.
    pub const ZERO: M3 = M3([[0.0; 3]; 3]);

    /// `M v`.
    #[inline]
    pub fn mul_vec(&self, v: V3) -> V3 {
        let m = &self.0;
        V3([
            m[0][0] * v.0[0] + m[0][1] * v.0[1] + m[0][2] * v.0[2],
            m[1][0] * v.0[0] + m[1][1] * v.0[1] + m[1][2] * v.0[2],
            m[2][0] * v.0[0] + m[2][1] * v.0[1] + m[2][2] * v.0[2],
        ])
    }

    /// `Mᵀ v`.
    #[inline]
    pub fn tr_mul_vec(&self, v: V3) -> V3 {
        let m = &self.0;
        V3([
            m[0][0] * v.0[0] + m[1][0] * v.0[1] + m[2][0] * v.0[2],
            m[0][1] * v.0[0] + m[1][1] * v.0[1] + m[2][1] * v.0[2],
            m[0][2] * v.0[0] + m[1][2] * v.0[1] + m[2][2] * v.0[2],
        ])
    }

    /// `A B`.
    #[inline]
    pub fn mul_mat(&self, b: &M3) -> M3 {
        let (a, b) = (&self.0, &b.0);
        let mut out = [[0.0; 3]; 3];
        for (i, row) in out.iter_mut().enumerate() {
            for (j, x) in row.iter_mut().enumerate() {
                *x = a[i][0] * b[0][j] + a[i][1] * b[1][j] + a[i][2] * b[2][j];
            }
        }
        M3(out)
    }

    /// Rotation by `angle` about the unit `axis` (child → parent components), with the
    /// coordinate axes special-cased as the generator does.
    #[inline]
    pub fn rotation(axis: V3, unit: Option<usize>, angle: f64) -> M3 {
        let (s, c) = angle.sin_cos();
        match unit {
            Some(0) => M3([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]]),
            Some(1) => M3([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]]),
            Some(2) => M3([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]),
            _ => {
                // Rodrigues: R = c I + (1 - c) a aᵀ + s [a]×.
                let a = axis.0;
                let k = 1.0 - c;
                M3([
                    [
                        c + k * a[0] * a[0],
                        k * a[0] * a[1] - s * a[2],
                        k * a[0] * a[2] + s * a[1],
                    ],
                    [
                        k * a[1] * a[0] + s * a[2],
                        c + k * a[1] * a[1],
                        k * a[1] * a[2] - s * a[0],
                    ],
                    [
                        k * a[2] * a[0] - s * a[1],
                        k * a[2] * a[1] + s * a[0],
                        c + k * a[2] * a[2],
                    ],
                ])
            }
        }
    }
}

/// A rotation frame → parent, kept sparse when it is the identity or a turn about a
/// coordinate axis (the elementary frames of joints), so that carrying vectors, wrenches
/// and inertias across it costs only what is not trivially zero.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Rot {
    /// No rotation.
    Identity,
    /// A turn about `e_k` by an angle of cosine `c` and sine `s`.
    Axis { k: u8, c: f64, s: f64 },
    /// Any rotation.
    General(M3),
}

/// Components `I`, `J` of `v` turned by (`c`, `s`) in their plane.
#[inline(always)]
fn turn<const I: usize, const J: usize>(v: V3, c: f64, s: f64) -> V3 {
    let mut o = v;
    o.0[I] = c * v.0[I] - s * v.0[J];
    o.0[J] = s * v.0[I] + c * v.0[J];
    o
}

/// `R S Rᵀ` for the turn of [`turn`] and a symmetric `S`.
#[inline(always)]
fn turn_congruence<const I: usize, const J: usize>(sm: &M3, c: f64, s: f64) -> M3 {
    // Rows of R S, then columns of (R S) Rᵀ.
    let mut n = *sm;
    for col in 0..3 {
        n.0[I][col] = c * sm.0[I][col] - s * sm.0[J][col];
        n.0[J][col] = s * sm.0[I][col] + c * sm.0[J][col];
    }
    let mut o = n;
    for r in 0..3 {
        o.0[r][I] = c * n.0[r][I] - s * n.0[r][J];
        o.0[r][J] = s * n.0[r][I] + c * n.0[r][J];
    }
    o
}

impl Rot {
    /// The turn by an angle with cosine `c` and sine `s` about `e_k`.
    #[inline]
    pub fn axis(k: usize, c: f64, s: f64) -> Rot {
        Rot::Axis { k: k as u8, c, s }
    }

    /// `R v`.
    #[inline(always)]
    pub fn mul_vec(&self, v: V3) -> V3 {
        match *self {
            Rot::Identity => v,
            Rot::Axis { k: 0, c, s } => turn::<1, 2>(v, c, s),
            Rot::Axis { k: 1, c, s } => turn::<2, 0>(v, c, s),
            Rot::Axis { c, s, .. } => turn::<0, 1>(v, c, s),
            Rot::General(m) => m.mul_vec(v),
        }
    }

    /// `Rᵀ v`.
    #[inline(always)]
    pub fn tr_mul_vec(&self, v: V3) -> V3 {
        match *self {
            Rot::Identity => v,
            Rot::Axis { k: 0, c, s } => turn::<1, 2>(v, c, -s),
            Rot::Axis { k: 1, c, s } => turn::<2, 0>(v, c, -s),
            Rot::Axis { c, s, .. } => turn::<0, 1>(v, c, -s),
            Rot::General(m) => m.tr_mul_vec(v),
        }
    }

    /// `A R`.
    #[inline]
    pub fn left_mul(&self, a: &M3) -> M3 {
        match *self {
            Rot::Identity => *a,
            Rot::General(m) => a.mul_mat(&m),
            // Row r of A R is (Rᵀ row_r(A)ᵀ)ᵀ.
            Rot::Axis { .. } => {
                let mut o = *a;
                for (orow, arow) in o.0.iter_mut().zip(&a.0) {
                    *orow = self.tr_mul_vec(V3(*arow)).0;
                }
                o
            }
        }
    }

    /// `R S Rᵀ` of a symmetric `S`.
    #[inline]
    pub fn congruence(&self, sm: &M3) -> M3 {
        match *self {
            Rot::Identity => *sm,
            Rot::Axis { k: 0, c, s } => turn_congruence::<1, 2>(sm, c, s),
            Rot::Axis { k: 1, c, s } => turn_congruence::<2, 0>(sm, c, s),
            Rot::Axis { c, s, .. } => turn_congruence::<0, 1>(sm, c, s),
            Rot::General(r) => {
                let ri = r.mul_mat(sm);
                let mut o = [[0.0; 3]; 3];
                for (a, row) in o.iter_mut().enumerate() {
                    for (b, x) in row.iter_mut().enumerate() {
                        *x = ri.0[a][0] * r.0[b][0]
                            + ri.0[a][1] * r.0[b][1]
                            + ri.0[a][2] * r.0[b][2];
                    }
                }
                M3(o)
            }
        }
    }
}

/// Spatial inertia about a frame origin, in that frame's coordinates: mass `m`, first
/// moment `h = m c` and the (symmetric) inertia tensor `i` about the origin.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Inertia {
    /// Mass.
    pub m: f64,
    /// First moment of mass about the origin.
    pub h: V3,
    /// Inertia tensor about the origin.
    pub i: M3,
}

impl Inertia {
    /// No mass.
    pub const ZERO: Inertia = Inertia {
        m: 0.0,
        h: V3::ZERO,
        i: M3::ZERO,
    };

    /// Adds `o` (same origin and axes).
    #[inline]
    pub fn add(&mut self, o: &Inertia) {
        self.m += o.m;
        self.h += o.h;
        for r in 0..3 {
            for c in 0..3 {
                self.i.0[r][c] += o.i.0[r][c];
            }
        }
    }

    /// Adds a point mass `w` at `rho` whose "unit" feature is `s` (see the beams in
    /// `bind`): mass `w s²`, first moment `w s ρ`, inertia `w (|ρ|² 1 − ρ ρᵀ)`.
    #[inline]
    pub fn add_point(&mut self, w: f64, s: f64, rho: V3) {
        self.m += w * s * s;
        self.h += (w * s) * rho;
        let rr = rho.norm_squared();
        for r in 0..3 {
            for c in 0..3 {
                let d = if r == c { rr } else { 0.0 };
                self.i.0[r][c] += w * (d - rho.0[r] * rho.0[c]);
            }
        }
    }

    /// The same inertia about the parent frame's origin, in parent coordinates, for a
    /// frame at offset `d` (parent coordinates; `at_origin` when it is zero) with rotation
    /// `rot` (frame → parent).
    #[inline]
    pub fn to_parent(&self, rot: &Rot, d: V3, at_origin: bool) -> Inertia {
        let hr = rot.mul_vec(self.h);
        let mut i = rot.congruence(&self.i);
        if at_origin {
            return Inertia {
                m: self.m,
                h: hr,
                i,
            };
        }
        // + m (|d|² δ − d dᵀ) + 2 (h·d) δ − h dᵀ − d hᵀ.
        let dd = d.norm_squared();
        let hd = hr.dot(d);
        for (a, row) in i.0.iter_mut().enumerate() {
            for (b, x) in row.iter_mut().enumerate() {
                *x -= self.m * d.0[a] * d.0[b] + hr.0[a] * d.0[b] + d.0[a] * hr.0[b];
                if a == b {
                    *x += self.m * dd + 2.0 * hd;
                }
            }
        }
        Inertia {
            m: self.m,
            h: hr + self.m * d,
            i,
        }
    }
}

/// Moves a wrench (moment about the frame origin, force) from frame to parent
/// coordinates and origin.
#[inline(always)]
pub fn wrench_to_parent(rot: &Rot, d: V3, at_origin: bool, n: V3, f: V3) -> (V3, V3) {
    let fp = rot.mul_vec(f);
    let np = rot.mul_vec(n);
    if at_origin {
        (np, fp)
    } else {
        (np + d.cross(fp), fp)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rodrigues_matches_the_axis_cases() {
        for k in 0..3 {
            let mut a = V3::ZERO;
            a[k] = 1.0;
            let r1 = M3::rotation(a, Some(k), 0.7);
            let r2 = M3::rotation(a, None, 0.7);
            for i in 0..3 {
                for j in 0..3 {
                    assert!((r1.0[i][j] - r2.0[i][j]).abs() < 1e-15);
                }
            }
        }
    }

    #[test]
    fn axis_turns_match_their_matrices() {
        let sm = M3([[2.0, 0.3, -0.1], [0.3, 1.5, 0.2], [-0.1, 0.2, 1.0]]);
        let a = M3([[0.3, -1.0, 2.0], [0.5, 0.7, -0.2], [1.1, 0.0, 0.4]]);
        let v = V3([0.3, -0.7, 1.9]);
        for k in 0..3 {
            let (s, c) = 0.8f64.sin_cos();
            let mut e = V3::ZERO;
            e[k] = 1.0;
            let m = M3::rotation(e, Some(k), 0.8);
            let (sparse, dense) = (Rot::axis(k, c, s), Rot::General(m));
            let close = |x: V3, y: V3| (0..3).all(|i| (x[i] - y[i]).abs() < 1e-15);
            assert!(close(sparse.mul_vec(v), dense.mul_vec(v)));
            assert!(close(sparse.tr_mul_vec(v), dense.tr_mul_vec(v)));
            let (p, q) = (sparse.congruence(&sm), dense.congruence(&sm));
            let (x, y) = (sparse.left_mul(&a), dense.left_mul(&a));
            for r in 0..3 {
                assert!(close(V3(p.0[r]), V3(q.0[r])) && close(V3(x.0[r]), V3(y.0[r])));
            }
        }
    }

    #[test]
    fn inertia_moves_like_its_points() {
        // Two points, moved as points and as an inertia, agree.
        let pts = [(2.0, V3([0.3, -0.2, 0.5])), (0.5, V3([-1.0, 0.4, 0.1]))];
        let rot = M3::rotation(V3([0.0, 0.6, 0.8]), None, 0.9);
        let d = V3([0.2, 1.1, -0.4]);
        let mut here = Inertia::ZERO;
        let mut there = Inertia::ZERO;
        for (w, p) in pts {
            here.add_point(w, 1.0, p);
            there.add_point(w, 1.0, rot.mul_vec(p) + d);
        }
        let moved = here.to_parent(&Rot::General(rot), d, false);
        assert!((moved.m - there.m).abs() < 1e-14);
        for i in 0..3 {
            assert!((moved.h[i] - there.h[i]).abs() < 1e-14);
            for j in 0..3 {
                assert!((moved.i.0[i][j] - there.i.0[i][j]).abs() < 1e-13);
            }
        }
    }
}
