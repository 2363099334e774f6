//! System B (`soft_capture`): a free-floating base carrying a serial chain of N
//! compliant joints, no gravity (see `seed-models.md`, section "System B").
//!
//! Independent numeric oracle built on **Lagrange's equations**, not on recursive
//! Newton-Euler or composite-rigid-body algorithms:
//! - the kinetic energy `T(q, q')` is evaluated from the position/rotation chain
//!   exactly as the spec defines it (velocities and `R'` come from one dual
//!   number along `q'`, i.e. `d/dt` of the chain);
//! - `M = d2T/dq'dq'` and `forcing_i = Q_i - sum_j (d2T/dq'_i dq_j) q'_j + dT/dq_i`
//!   are obtained with nested dual numbers ([`super::dual`]), exact to rounding;
//! - the load's generalized forces use `d(p_end)/dq_i` and the partial angular
//!   velocities `vee(R_N^T dR_N/dq_i)`, also by dual numbers.
//!
//! Frames: N inertial; body 0 the base, `R0 = Rx(a0) Ry(b0) Rz(c0)`, origin at its COM
//! at `(x0, y0, z0)` in N; segment k frame `O_k = O_{k-1} + R_{k-1}(d_k + s_k)`,
//! `R_k = R_{k-1} Rx(ax_k) Ry(ay_k) Rz(az_k)`. A rotation matrix maps its frame's
//! components to its parent's. Segment COM at `(0, 0, L/2)`, end point `(0, 0, L)`.
//!
//! Coordinate layout: `q = [x0, y0, z0, a0, b0, c0, joint 1 free DOFs, joint 2 ..]`,
//! each joint's free DOFs in the order of [`Spec::dofs`]; generalized speeds are
//! `q'`. Units SI.

use super::dual::{Dual, Scalar};
use nalgebra::{DMatrix, DVector};

/// One possible joint DOF: translation along the parent's x/y/z, or the X/Y/Z angle
/// of the `Rx(ax) Ry(ay) Rz(az)` sequence.
#[allow(
    dead_code,
    reason = "reference oracle: not every helper is used by every test"
)]
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub enum Dof {
    /// Translation `sx` along the parent frame's x (m).
    Sx,
    /// Translation `sy` along the parent frame's y (m).
    Sy,
    /// Translation `sz` along the parent frame's z (m).
    Sz,
    /// X angle `ax` (rad), first factor `Rx(ax)`.
    Ax,
    /// Y angle `ay` (rad), second factor `Ry(ay)`.
    Ay,
    /// Z angle `az` (rad), third factor `Rz(az)`.
    Az,
}

/// Model definition. Every joint has the same free DOFs.
#[allow(
    dead_code,
    reason = "reference oracle: not every helper is used by every test"
)]
#[derive(Clone, Debug, PartialEq)]
pub struct Spec {
    /// Number of joints/segments N (>= 1).
    pub n_joints: usize,
    /// Free DOFs of every joint, in coordinate order (no duplicates).
    pub dofs: Vec<Dof>,
    /// Base mass (kg).
    pub base_mass: f64,
    /// Base central inertia, diagonal, in the base frame (kg m^2).
    pub base_inertia: [f64; 3],
    /// Segment mass (kg).
    pub seg_mass: f64,
    /// Segment central inertia, diagonal, in the segment frame (kg m^2).
    pub seg_inertia: [f64; 3],
    /// Segment length L (m); also the joint offset `d_k = (0,0,L)` for k >= 2.
    pub seg_length: f64,
    /// Joint 1 offset on the base, base frame (m).
    pub d1: [f64; 3],
    /// Rotational spring stiffness (N m/rad) on every free angle.
    pub k_rot: f64,
    /// Linear spring stiffness (N/m) on every free translation.
    pub k_lin: f64,
    /// Dashpot coefficient (N s/m or N m s/rad) on every free joint coordinate rate.
    pub c: f64,
}

#[allow(
    dead_code,
    reason = "reference oracle: not every helper is used by every test"
)]
impl Spec {
    /// Reference instance `soft_capture_2joint`: N = 2, free DOFs `[Ax, Ay, Az, Sz]`,
    /// spec masses/inertias/lengths, `k_rot = k_lin = 40`, `c = 1.0` ("damping 1#").
    pub fn two_joint() -> Spec {
        Spec {
            n_joints: 2,
            dofs: vec![Dof::Ax, Dof::Ay, Dof::Az, Dof::Sz],
            ..Spec::general(2)
        }
    }

    /// General instance: `n` joints with all six DOFs free in the order
    /// `[Sx, Sy, Sz, Ax, Ay, Az]`; spec values, `c = 1.0`.
    pub fn general(n: usize) -> Spec {
        Spec {
            n_joints: n,
            dofs: vec![Dof::Sx, Dof::Sy, Dof::Sz, Dof::Ax, Dof::Ay, Dof::Az],
            base_mass: 200.0,
            base_inertia: [53.3, 53.3, 66.7],
            seg_mass: 8.0,
            seg_inertia: [5.0, 5.0, 2.5],
            seg_length: 1.0,
            d1: [0.0, 0.0, 0.5],
            k_rot: 40.0,
            k_lin: 40.0,
            c: 1.0,
        }
    }

    /// Number of generalized coordinates: `6 + n_joints * dofs.len()`.
    pub fn n_coords(&self) -> usize {
        6 + self.n_joints * self.dofs.len()
    }

    /// Panics unless the spec is usable and `len` matches [`Spec::n_coords`].
    fn check(&self, len: usize) {
        assert!(
            self.n_joints >= 1,
            "soft_capture reference: need at least one joint"
        );
        for (i, a) in self.dofs.iter().enumerate() {
            assert!(
                !self.dofs[..i].contains(a),
                "soft_capture reference: duplicate DOF {a:?}"
            );
        }
        assert_eq!(
            len,
            self.n_coords(),
            "soft_capture reference: wrong coordinate count"
        );
    }

    /// Mass, central inertia (diagonal, body frame) and COM (body frame) of body `b`
    /// (0 = base, k = segment k).
    fn body(&self, b: usize) -> (f64, [f64; 3], [f64; 3]) {
        if b == 0 {
            (self.base_mass, self.base_inertia, [0.0; 3])
        } else {
            (
                self.seg_mass,
                self.seg_inertia,
                [0.0, 0.0, 0.5 * self.seg_length],
            )
        }
    }

    /// Stiffness of coordinate `i` (0 for the base's six coordinates).
    fn stiffness(&self, i: usize) -> f64 {
        if i < 6 {
            0.0
        } else {
            match self.dofs[(i - 6) % self.dofs.len()] {
                Dof::Sx | Dof::Sy | Dof::Sz => self.k_lin,
                Dof::Ax | Dof::Ay | Dof::Az => self.k_rot,
            }
        }
    }

    /// Damping of coordinate `i` (0 for the base's six coordinates).
    fn damping(&self, i: usize) -> f64 {
        if i < 6 { 0.0 } else { self.c }
    }
}

// ---------------------------------------------------------------------------
// Small generic 3-vector / 3x3-matrix algebra (row-major `[[S; 3]; 3]`).

type V3<S> = [S; 3];
type M3<S> = [[S; 3]; 3];

fn v_add<S: Scalar>(a: V3<S>, b: V3<S>) -> V3<S> {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

fn v_cst<S: Scalar>(a: [f64; 3]) -> V3<S> {
    [S::cst(a[0]), S::cst(a[1]), S::cst(a[2])]
}

fn m_mul<S: Scalar>(a: &M3<S>, b: &M3<S>) -> M3<S> {
    let mut r = [[S::cst(0.0); 3]; 3];
    for (i, row) in r.iter_mut().enumerate() {
        for (j, e) in row.iter_mut().enumerate() {
            *e = a[i][0] * b[0][j] + a[i][1] * b[1][j] + a[i][2] * b[2][j];
        }
    }
    r
}

/// `a * v`.
fn m_vec<S: Scalar>(a: &M3<S>, v: V3<S>) -> V3<S> {
    let row = |i: usize| a[i][0] * v[0] + a[i][1] * v[1] + a[i][2] * v[2];
    [row(0), row(1), row(2)]
}

/// `a^T * v`.
fn mt_vec<S: Scalar>(a: &M3<S>, v: V3<S>) -> V3<S> {
    let col = |j: usize| a[0][j] * v[0] + a[1][j] * v[1] + a[2][j] * v[2];
    [col(0), col(1), col(2)]
}

fn rot_x<S: Scalar>(t: S) -> M3<S> {
    let (c, s, o, l) = (t.cos(), t.sin(), S::cst(0.0), S::cst(1.0));
    [[l, o, o], [o, c, -s], [o, s, c]]
}

fn rot_y<S: Scalar>(t: S) -> M3<S> {
    let (c, s, o, l) = (t.cos(), t.sin(), S::cst(0.0), S::cst(1.0));
    [[c, o, s], [o, l, o], [-s, o, c]]
}

fn rot_z<S: Scalar>(t: S) -> M3<S> {
    let (c, s, o, l) = (t.cos(), t.sin(), S::cst(0.0), S::cst(1.0));
    [[c, -s, o], [s, c, o], [o, o, l]]
}

/// `Rx(a) Ry(b) Rz(c)`.
fn rot_xyz<S: Scalar>(a: S, b: S, c: S) -> M3<S> {
    m_mul(&m_mul(&rot_x(a), &rot_y(b)), &rot_z(c))
}

/// Value parts of a dual vector / matrix.
fn v_re<S: Scalar>(a: V3<Dual<S>>) -> V3<S> {
    a.map(|x| x.v)
}
/// Derivative parts of a dual vector.
fn v_eps<S: Scalar>(a: V3<Dual<S>>) -> V3<S> {
    a.map(|x| x.d)
}
fn m_re<S: Scalar>(a: &M3<Dual<S>>) -> M3<S> {
    a.map(|r| r.map(|x| x.v))
}
fn m_eps<S: Scalar>(a: &M3<Dual<S>>) -> M3<S> {
    a.map(|r| r.map(|x| x.d))
}

/// Angular velocity in the body frame from a rotation `r` (body -> N) and its
/// derivative `rd`: `vee(r^T rd)`, using the skew part (exactly skew in exact
/// arithmetic).
fn body_rate<S: Scalar>(r: &M3<S>, rd: &M3<S>) -> V3<S> {
    let w = m_mul(&transpose(r), rd);
    let half = S::cst(0.5);
    [
        half * (w[2][1] - w[1][2]),
        half * (w[0][2] - w[2][0]),
        half * (w[1][0] - w[0][1]),
    ]
}

fn transpose<S: Scalar>(a: &M3<S>) -> M3<S> {
    let mut r = *a;
    for (i, row) in r.iter_mut().enumerate() {
        for (j, e) in row.iter_mut().enumerate() {
            *e = a[j][i];
        }
    }
    r
}

// ---------------------------------------------------------------------------
// Kinematics, written once for every scalar type.

/// A body frame: rotation (body -> N) and origin in N.
#[derive(Clone, Copy)]
struct Frame<S> {
    rot: M3<S>,
    origin: V3<S>,
}

/// Frames of the base (index 0) and segments 1..=N, all expressed in N.
fn frames<S: Scalar>(s: &Spec, q: &[S]) -> Vec<Frame<S>> {
    let zero = S::cst(0.0);
    let mut out = Vec::with_capacity(s.n_joints + 1);
    let mut f = Frame {
        rot: rot_xyz(q[3], q[4], q[5]),
        origin: [q[0], q[1], q[2]],
    };
    out.push(f);
    let nd = s.dofs.len();
    for k in 1..=s.n_joints {
        let (mut sv, mut ang) = ([zero; 3], [zero; 3]);
        for (idx, dof) in s.dofs.iter().enumerate() {
            let x = q[6 + (k - 1) * nd + idx];
            match dof {
                Dof::Sx => sv[0] = x,
                Dof::Sy => sv[1] = x,
                Dof::Sz => sv[2] = x,
                Dof::Ax => ang[0] = x,
                Dof::Ay => ang[1] = x,
                Dof::Az => ang[2] = x,
            }
        }
        let d = if k == 1 {
            s.d1
        } else {
            [0.0, 0.0, s.seg_length]
        };
        let origin = v_add(f.origin, m_vec(&f.rot, v_add(v_cst(d), sv)));
        let rot = m_mul(&f.rot, &rot_xyz(ang[0], ang[1], ang[2]));
        f = Frame { rot, origin };
        out.push(f);
    }
    out
}

/// Kinetic energy `T(q, q')`, generic so that it can be differentiated.
///
/// Velocities come from evaluating the chain at `q + eps q'` with one more dual
/// level: the `eps` parts of the COM positions are the COM velocities (N) and of the
/// rotations are `R'`; `w_body = vee(R^T R')`.
/// `T = sum_b 1/2 m_b v_b.v_b + 1/2 w_b . I_b w_b`.
fn kinetic_generic<S: Scalar>(s: &Spec, q: &[S], qd: &[S]) -> S {
    let qt: Vec<Dual<S>> = q.iter().zip(qd).map(|(&a, &b)| Dual::new(a, b)).collect();
    let half = S::cst(0.5);
    let mut t = S::cst(0.0);
    for (b, f) in frames(s, &qt).iter().enumerate() {
        let (m, inertia, com) = s.body(b);
        let v = v_eps(v_add(f.origin, m_vec(&f.rot, v_cst(com))));
        let w = body_rate(&m_re(&f.rot), &m_eps(&f.rot));
        let vv = v[0] * v[0] + v[1] * v[1] + v[2] * v[2];
        let iww = S::cst(inertia[0]) * w[0] * w[0]
            + S::cst(inertia[1]) * w[1] * w[1]
            + S::cst(inertia[2]) * w[2] * w[2];
        t = t + half * (S::cst(m) * vv + iww);
    }
    t
}

/// End point of the last segment, `O_N + R_N (0, 0, L)`, in N.
fn end_point_generic<S: Scalar>(s: &Spec, fr: &[Frame<S>]) -> V3<S> {
    let last = fr[s.n_joints];
    v_add(
        last.origin,
        m_vec(&last.rot, v_cst([0.0, 0.0, s.seg_length])),
    )
}

/// Unit-vector seed: `1` at `k == i`, else `0`.
fn delta(k: usize, i: usize) -> f64 {
    if k == i { 1.0 } else { 0.0 }
}

type D1 = Dual<f64>;
type D2 = Dual<Dual<f64>>;

/// Generalized forces of the load alone,
/// `Q_i = F . (R_N^T dp_end/dq_i) + M . vee(R_N^T dR_N/dq_i)`, with `F = load[0..3]`
/// and `M = load[3..6]` given in the last segment's frame; the second factor of each
/// product is the partial velocity of the end point / partial angular velocity of the
/// last segment, expressed in that frame.
fn load_forces(s: &Spec, q: &[f64], load: [f64; 6]) -> Vec<f64> {
    let n = q.len();
    (0..n)
        .map(|i| {
            let qq: Vec<D1> = (0..n).map(|k| Dual::new(q[k], delta(k, i))).collect();
            let fr = frames(s, &qq);
            let p = end_point_generic(s, &fr);
            let last = fr[s.n_joints];
            let r = m_re(&last.rot);
            let dp = mt_vec(&r, v_eps(p));
            let dw = body_rate(&r, &m_eps(&last.rot));
            (0..3).map(|a| load[a] * dp[a] + load[3 + a] * dw[a]).sum()
        })
        .collect()
}

// ---------------------------------------------------------------------------
// Public oracle API.

/// Mass matrix `M(q) = d2T/dq'dq'` (n x n, symmetric positive definite), in the
/// coordinate layout of the module docs. Entry `(i, j)` is the `eps1 eps2`
/// coefficient of `T(q, eps1 e_i + eps2 e_j)`.
#[allow(
    dead_code,
    reason = "reference oracle: not every helper is used by every test"
)]
pub fn mass_matrix(s: &Spec, q: &[f64]) -> DMatrix<f64> {
    s.check(q.len());
    let n = q.len();
    let qq: Vec<D2> = q.iter().map(|&x| D2::cst(x)).collect();
    let mut m = DMatrix::zeros(n, n);
    for i in 0..n {
        for j in i..n {
            let qd: Vec<D2> = (0..n)
                .map(|k| Dual::new(Dual::new(0.0, delta(k, i)), Dual::new(delta(k, j), 0.0)))
                .collect();
            let v = kinetic_generic(s, &qq, &qd).d.d;
            m[(i, j)] = v;
            m[(j, i)] = v;
        }
    }
    m
}

/// Right-hand side of `M(q) q'' = forcing`:
/// `forcing_i = Q_i - sum_j (d2T/dq'_i dq_j) q'_j + dT/dq_i`, with
/// `Q_i = -k q_i - c q'_i` on every joint coordinate (nothing on the base's six)
/// plus the generalized forces of the load `[Fx, Fy, Fz, Mx, My, Mz]`: force F at the
/// last segment's end point and torque M on the last segment, both with components
/// in the last segment's frame.
#[allow(
    dead_code,
    reason = "reference oracle: not every helper is used by every test"
)]
pub fn forcing(s: &Spec, q: &[f64], qd: &[f64], load: [f64; 6]) -> DVector<f64> {
    s.check(q.len());
    assert_eq!(qd.len(), q.len(), "soft_capture reference: q' length");
    let n = q.len();
    let ql = load_forces(s, q, load);
    DVector::from_fn(n, |i, _| {
        // sum_j d2T/(dq'_i dq_j) q'_j: inner eps1 seeds q'_i, outer eps2 moves q along q'.
        let qq: Vec<D2> = (0..n)
            .map(|k| Dual::new(Dual::new(q[k], 0.0), Dual::new(qd[k], 0.0)))
            .collect();
        let qd2: Vec<D2> = (0..n)
            .map(|k| Dual::new(Dual::new(qd[k], delta(k, i)), D1::cst(0.0)))
            .collect();
        let mixed = kinetic_generic(s, &qq, &qd2).d.d;
        // dT/dq_i.
        let q1: Vec<D1> = (0..n).map(|k| Dual::new(q[k], delta(k, i))).collect();
        let qd1: Vec<D1> = qd.iter().map(|&x| D1::cst(x)).collect();
        let dtdq = kinetic_generic(s, &q1, &qd1).d;
        let spring = -s.stiffness(i) * q[i] - s.damping(i) * qd[i];
        ql[i] + spring - mixed + dtdq
    })
}

/// Generalized accelerations `q'' = M^-1 forcing` (Cholesky solve).
#[allow(
    dead_code,
    reason = "reference oracle: not every helper is used by every test"
)]
pub fn qdd(s: &Spec, q: &[f64], qd: &[f64], load: [f64; 6]) -> DVector<f64> {
    let m = mass_matrix(s, q);
    let f = forcing(s, q, qd, load);
    m.cholesky()
        .expect("soft_capture reference: mass matrix not positive definite")
        .solve(&f)
}

/// Kinetic energy `T` (J).
#[allow(
    dead_code,
    reason = "reference oracle: not every helper is used by every test"
)]
pub fn kinetic_energy(s: &Spec, q: &[f64], qd: &[f64]) -> f64 {
    s.check(q.len());
    assert_eq!(qd.len(), q.len(), "soft_capture reference: q' length");
    kinetic_generic(s, q, qd)
}

/// Elastic energy of the joint springs, `sum 1/2 k q_i^2` (J); no gravity.
#[allow(
    dead_code,
    reason = "reference oracle: not every helper is used by every test"
)]
pub fn potential_energy(s: &Spec, q: &[f64]) -> f64 {
    s.check(q.len());
    q.iter()
        .enumerate()
        .map(|(i, &x)| 0.5 * s.stiffness(i) * x * x)
        .sum()
}

/// Per-body state, vectors in N.
struct BodyState {
    /// Mass (kg).
    mass: f64,
    /// COM position in N (m).
    com: [f64; 3],
    /// COM velocity in N (m/s).
    vel: [f64; 3],
    /// Angular momentum about the body's own COM, `R I w_body`, in N (kg m^2/s).
    spin: [f64; 3],
}

/// States of the base (index 0) and segments 1..=N.
fn body_states(s: &Spec, q: &[f64], qd: &[f64]) -> Vec<BodyState> {
    s.check(q.len());
    assert_eq!(qd.len(), q.len(), "soft_capture reference: q' length");
    let qt: Vec<D1> = q.iter().zip(qd).map(|(&a, &b)| Dual::new(a, b)).collect();
    frames(s, &qt)
        .iter()
        .enumerate()
        .map(|(b, f)| {
            let (m, inertia, com) = s.body(b);
            let c = v_add(f.origin, m_vec(&f.rot, v_cst(com)));
            let r = m_re(&f.rot);
            let w = body_rate(&r, &m_eps(&f.rot));
            let h_body = [inertia[0] * w[0], inertia[1] * w[1], inertia[2] * w[2]];
            BodyState {
                mass: m,
                com: v_re(c),
                vel: v_eps(c),
                spin: m_vec(&r, h_body),
            }
        })
        .collect()
}

/// Linear momentum of the whole system, `sum m_b v_b`, components in N (kg m/s).
#[allow(
    dead_code,
    reason = "reference oracle: not every helper is used by every test"
)]
pub fn linear_momentum(s: &Spec, q: &[f64], qd: &[f64]) -> [f64; 3] {
    let mut p = [0.0; 3];
    for b in body_states(s, q, qd) {
        for (pa, va) in p.iter_mut().zip(b.vel) {
            *pa += b.mass * va;
        }
    }
    p
}

/// Angular momentum about the whole system's centre of mass G,
/// `sum (c_b - G) x m_b v_b + R_b I_b w_b`, components in N (kg m^2/s).
#[allow(
    dead_code,
    reason = "reference oracle: not every helper is used by every test"
)]
pub fn angular_momentum_about_com(s: &Spec, q: &[f64], qd: &[f64]) -> [f64; 3] {
    let bodies = body_states(s, q, qd);
    let mtot: f64 = bodies.iter().map(|b| b.mass).sum();
    let mut g = [0.0; 3];
    for b in &bodies {
        for (ga, ca) in g.iter_mut().zip(b.com) {
            *ga += b.mass * ca / mtot;
        }
    }
    let mut h = [0.0; 3];
    for b in &bodies {
        let (m, v, hb) = (b.mass, b.vel, b.spin);
        let r = [b.com[0] - g[0], b.com[1] - g[1], b.com[2] - g[2]];
        h[0] += m * (r[1] * v[2] - r[2] * v[1]) + hb[0];
        h[1] += m * (r[2] * v[0] - r[0] * v[2]) + hb[1];
        h[2] += m * (r[0] * v[1] - r[1] * v[0]) + hb[2];
    }
    h
}

/// End point `(0, 0, L)` of the last segment, position in N (m).
#[allow(
    dead_code,
    reason = "reference oracle: not every helper is used by every test"
)]
pub fn end_point(s: &Spec, q: &[f64]) -> [f64; 3] {
    s.check(q.len());
    end_point_generic(s, &frames(s, q))
}
