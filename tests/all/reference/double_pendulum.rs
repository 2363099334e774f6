//! Closed-form planar double pendulum with gravity, derived by hand (Lagrange).
//!
//! Plane motion in the inertial x-y plane, rotations about z.
//! - Link 1: uniform rod pinned at the origin, absolute angle `q1` from the x axis,
//!   mass `m1`, length `l1`, COM at `lc1 = l1/2` along the link, central inertia
//!   `I1 = m1*l1^2/12`.
//! - Link 2: uniform rod pinned at the tip of link 1, relative angle `q2` (absolute
//!   angle `q1 + q2`), mass `m2`, length `l2`, COM at `lc2 = l2/2`, `I2 = m2*l2^2/12`.
//! - Gravity `g` along -y: `V = m1 g lc1 sin q1 + m2 g (l1 sin q1 + lc2 sin(q1+q2))`.
//!
//! With `h = m2 l1 lc2`:
//! ```text
//! M11 = m1 lc1^2 + I1 + m2 (l1^2 + lc2^2 + 2 l1 lc2 cos q2) + I2
//! M12 = M21 = m2 (lc2^2 + l1 lc2 cos q2) + I2
//! M22 = m2 lc2^2 + I2
//! f1  =  h sin q2 (2 q1' q2' + q2'^2) - [(m1 lc1 + m2 l1) g cos q1 + m2 lc2 g cos(q1+q2)]
//! f2  = -h sin q2 q1'^2               -  m2 lc2 g cos(q1+q2)
//! ```
//! and `M q'' = f`. Angles in rad, rates in rad/s; all quantities SI.

/// Double pendulum parameters (SI units). `g` is the magnitude of gravity along -y.
#[allow(
    dead_code,
    reason = "reference oracle: not every helper is used by every test"
)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Params {
    /// Mass of link 1 (kg).
    pub m1: f64,
    /// Length of link 1 (m), pivot to pivot.
    pub l1: f64,
    /// Mass of link 2 (kg).
    pub m2: f64,
    /// Length of link 2 (m).
    pub l2: f64,
    /// Gravitational acceleration (m/s^2), acting along -y.
    pub g: f64,
}

/// Central moments of inertia about z and COM distances: `(lc1, i1, lc2, i2)`.
fn derived(p: &Params) -> (f64, f64, f64, f64) {
    let lc1 = 0.5 * p.l1;
    let lc2 = 0.5 * p.l2;
    let i1 = p.m1 * p.l1 * p.l1 / 12.0;
    let i2 = p.m2 * p.l2 * p.l2 / 12.0;
    (lc1, i1, lc2, i2)
}

/// Mass matrix `M(q)` (2x2, symmetric) for the coordinates `q = [q1, q2]`.
#[allow(
    dead_code,
    reason = "reference oracle: not every helper is used by every test"
)]
pub fn mass_matrix(p: &Params, q: [f64; 2]) -> [[f64; 2]; 2] {
    let (lc1, i1, lc2, i2) = derived(p);
    let c2 = q[1].cos();
    let m11 = p.m1 * lc1 * lc1 + i1 + p.m2 * (p.l1 * p.l1 + lc2 * lc2 + 2.0 * p.l1 * lc2 * c2) + i2;
    let m12 = p.m2 * (lc2 * lc2 + p.l1 * lc2 * c2) + i2;
    let m22 = p.m2 * lc2 * lc2 + i2;
    [[m11, m12], [m12, m22]]
}

/// Right-hand side `f(q, q')` of `M q'' = f`: minus the Coriolis/centrifugal terms
/// minus the gravity terms `dV/dq`.
#[allow(
    dead_code,
    reason = "reference oracle: not every helper is used by every test"
)]
pub fn forcing(p: &Params, q: [f64; 2], qd: [f64; 2]) -> [f64; 2] {
    let (lc1, _, lc2, _) = derived(p);
    let h = p.m2 * p.l1 * lc2 * q[1].sin();
    let g12 = p.m2 * lc2 * p.g * (q[0] + q[1]).cos();
    let g1 = (p.m1 * lc1 + p.m2 * p.l1) * p.g * q[0].cos() + g12;
    let f1 = h * (2.0 * qd[0] * qd[1] + qd[1] * qd[1]) - g1;
    let f2 = -h * qd[0] * qd[0] - g12;
    [f1, f2]
}

/// Accelerations `q'' = M^-1 f` (rad/s^2), by Cramer's rule.
#[allow(
    dead_code,
    reason = "reference oracle: not every helper is used by every test"
)]
pub fn qdd(p: &Params, q: [f64; 2], qd: [f64; 2]) -> [f64; 2] {
    let m = mass_matrix(p, q);
    let f = forcing(p, q, qd);
    let det = m[0][0] * m[1][1] - m[0][1] * m[1][0];
    [
        (m[1][1] * f[0] - m[0][1] * f[1]) / det,
        (m[0][0] * f[1] - m[1][0] * f[0]) / det,
    ]
}

/// Energies `(kinetic, potential)` in J; potential is gravity only, zero at y = 0.
#[allow(
    dead_code,
    reason = "reference oracle: not every helper is used by every test"
)]
pub fn energy(p: &Params, q: [f64; 2], qd: [f64; 2]) -> (f64, f64) {
    let (lc1, _, lc2, _) = derived(p);
    let m = mass_matrix(p, q);
    let t =
        0.5 * (m[0][0] * qd[0] * qd[0] + 2.0 * m[0][1] * qd[0] * qd[1] + m[1][1] * qd[1] * qd[1]);
    let v = p.m1 * p.g * lc1 * q[0].sin()
        + p.m2 * p.g * (p.l1 * q[0].sin() + lc2 * (q[0] + q[1]).sin());
    (t, v)
}
