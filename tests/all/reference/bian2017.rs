//! Independent numeric reference (test oracle) of system A, `bian2017`: a planar
//! arm with a rigid link 1, a flexible link 2 (one assumed clamped-free mode,
//! foreshortening included), a tip mass and a slider mass-spring-dashpot absorber
//! (`shared/spec/seed-models.md`, section "System A").
//!
//! Method: Lagrange's equations, not Kane's. The kinetic energy `T(q, q')` is the
//! sum of the rigid link 1, the beam's material points (Gauss-Legendre quadrature
//! of `rho2*|v(x)|^2/2`, with the foreshortening integral `B1(x)` itself computed
//! at every node by a nested Gauss-Legendre quadrature of `phi'^2`), the tip mass
//! and the absorber mass. Point velocities come from forward-mode dual numbers
//! along `q'` (positions are written once, generic over [`Scalar`]), and
//! `M = d2T/dq'dq'`, `d2T/dq'dq`, `dT/dq` come from nested duals: exact to
//! rounding, no finite differences. Then
//! `M q'' = Q - (d2T/dq'dq) q' + dT/dq` with
//! `Q = [tau1, tau2, -k11*u1 - c11*u1', -k*s - c*s']`.
//!
//! Coordinates `q = [q1, q2, u1, s]` (with absorber) or `[q1, q2, u1]` (without).

use super::dual::{Dual, Scalar};
use super::quadrature::{composite_rule, gauss_legendre};
use nalgebra::{DMatrix, DVector};

/// First clamped-free eigenvalue `beta1` of a uniform cantilever.
const BETA1: f64 = 1.875_104_068_711_961_1;
/// Gauss-Legendre points per panel.
const GL_POINTS: usize = 20;
/// Panels over the beam length for the kinetic-energy and modal integrals.
const GL_PANELS: usize = 2;
/// Panels over `[0, x]` for the nested foreshortening integral `B1(x)`.
const GL_PANELS_B1: usize = 1;

/// Parameters of system A (names as in the spec; `ei2` is `EI2`, `mb` is `mB`).
#[allow(
    dead_code,
    reason = "reference oracle: not every helper is used by every test"
)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Params {
    pub l1: f64,
    pub m1: f64,
    pub l2: f64,
    pub m2: f64,
    pub ei2: f64,
    pub mb: f64,
    pub r: f64,
    pub m: f64,
    pub sa: f64,
    pub k: f64,
    pub c: f64,
    pub c11: f64,
}

#[allow(
    dead_code,
    reason = "reference oracle: not every helper is used by every test"
)]
impl Params {
    /// The spec's reference values (paper section 6.1), with `k = 10.0` as a
    /// placeholder (not the tuned 1:2 internal-resonance value, see [`tuned_k`]).
    pub fn reference() -> Params {
        Params {
            l1: 1.0,
            m1: 19.625,
            l2: 1.0,
            m2: 0.4065,
            ei2: 7.9875,
            mb: 0.2,
            r: 0.5,
            m: 0.05,
            sa: 0.05,
            k: 10.0,
            c: 0.008,
            c11: 0.002,
        }
    }
}

/// Modal constants of the assumed mode at a parameter set (for reporting).
#[allow(
    dead_code,
    reason = "reference oracle: not every helper is used by every test"
)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ModalConstants {
    /// `EI2 * int_0^l2 phi''^2 dx`.
    pub k11: f64,
    /// `int_0^l2 rho2 phi^2 dx`.
    pub b2: f64,
    /// `int_0^l2 rho2 phi x dx`.
    pub b3: f64,
    /// `int_0^l2 rho2 phi dx`.
    pub b4: f64,
    /// `phi(r)`.
    pub phi_r: f64,
    /// `phi'(r)`.
    pub beta_r: f64,
    /// `B1(r) = int_0^r phi'^2 dx`.
    pub b1_r: f64,
    /// `B1(l2)`.
    pub b1_l: f64,
}

// ---------------------------------------------------------------------------
// Mode shape and quadrature
// ---------------------------------------------------------------------------

/// `phi(x) = (cosh bx - cos bx - sigma (sinh bx - sin bx)) / N`, `N` such that
/// `phi(l2) = 1`; derivatives analytic.
struct Mode {
    b: f64,
    sigma: f64,
    inv_n: f64,
}

impl Mode {
    fn new(l2: f64) -> Mode {
        let b = BETA1 / l2;
        let sigma = (BETA1.cosh() + BETA1.cos()) / (BETA1.sinh() + BETA1.sin());
        let raw = BETA1.cosh() - BETA1.cos() - sigma * (BETA1.sinh() - BETA1.sin());
        Mode {
            b,
            sigma,
            inv_n: 1.0 / raw,
        }
    }
    fn phi(&self, x: f64) -> f64 {
        let z = self.b * x;
        (z.cosh() - z.cos() - self.sigma * (z.sinh() - z.sin())) * self.inv_n
    }
    fn dphi(&self, x: f64) -> f64 {
        let z = self.b * x;
        self.b * (z.sinh() + z.sin() - self.sigma * (z.cosh() - z.cos())) * self.inv_n
    }
    fn ddphi(&self, x: f64) -> f64 {
        let z = self.b * x;
        self.b * self.b * (z.cosh() + z.cos() - self.sigma * (z.sinh() + z.sin())) * self.inv_n
    }
}

/// One beam quadrature node: abscissa, weight * rho2 (mass element), phi, B1.
#[derive(Clone, Copy)]
struct Node {
    dm: f64,
    phi: f64,
    b1: f64,
    x: f64,
}

/// Everything about the beam that depends on the parameters only.
struct Beam {
    mode: Mode,
    base: Vec<(f64, f64)>,
    nodes: Vec<Node>,
    /// Weights for the modal integrals (without rho2).
    rule: Vec<(f64, f64)>,
    /// `phi(l2)` (1 up to rounding) and `B1(l2)` for the tip.
    tip_phi: f64,
    tip_b1: f64,
}

impl Beam {
    fn new(p: &Params) -> Beam {
        Self::with_rule(p, GL_POINTS, GL_PANELS, GL_PANELS_B1)
    }
    fn with_rule(p: &Params, points: usize, panels: usize, panels_b1: usize) -> Beam {
        let mode = Mode::new(p.l2);
        let base = gauss_legendre(points);
        let rho2 = p.m2 / p.l2;
        let rule = composite_rule(0.0, p.l2, panels, &base);
        let mut beam = Beam {
            mode,
            base,
            nodes: Vec::new(),
            rule: rule.clone(),
            tip_phi: 0.0,
            tip_b1: 0.0,
        };
        let nodes = rule
            .iter()
            .map(|&(x, w)| Node {
                dm: rho2 * w,
                phi: beam.mode.phi(x),
                b1: beam.b1_with(x, panels_b1),
                x,
            })
            .collect();
        beam.nodes = nodes;
        beam.tip_phi = beam.mode.phi(p.l2);
        beam.tip_b1 = beam.b1_with(p.l2, panels_b1);
        beam
    }
    /// `B1(x) = int_0^x phi'(xi)^2 dxi` by Gauss-Legendre on `[0, x]`.
    fn b1_with(&self, x: f64, panels: usize) -> f64 {
        composite_rule(0.0, x, panels, &self.base)
            .iter()
            .map(|&(xi, w)| {
                let d = self.mode.dphi(xi);
                w * d * d
            })
            .sum()
    }
    fn b1(&self, x: f64) -> f64 {
        self.b1_with(x, GL_PANELS_B1)
    }
    fn integrate(&self, f: impl Fn(f64) -> f64) -> f64 {
        self.rule.iter().map(|&(x, w)| w * f(x)).sum()
    }
}

// ---------------------------------------------------------------------------
// Kinematics (generic over Scalar, written once)
// ---------------------------------------------------------------------------

type V2<S> = [S; 2];

/// Hinge O2 and the unit vectors B.x, B.y in N at configuration `q`.
struct Frames<S> {
    o2: V2<S>,
    bx: V2<S>,
    by: V2<S>,
}

fn frames<S: Scalar>(p: &Params, q: &[S]) -> Frames<S> {
    let th = q[0] + q[1];
    let (c, s) = (th.cos(), th.sin());
    Frames {
        o2: [S::cst(p.l1) * q[0].cos(), S::cst(p.l1) * q[0].sin()],
        bx: [c, s],
        by: [-s, c],
    }
}

/// `f.o2 + a*B.x + b*B.y`.
fn in_b<S: Scalar>(f: &Frames<S>, a: S, b: S) -> V2<S> {
    [
        f.o2[0] + a * f.bx[0] + b * f.by[0],
        f.o2[1] + a * f.bx[1] + b * f.by[1],
    ]
}

/// Material point of the beam at abscissa `x` (with `phi(x)`, `B1(x)` given):
/// `O2 + (x - B1 u1^2/2) B.x + phi u1 B.y`.
fn beam_point<S: Scalar>(f: &Frames<S>, u1: S, x: f64, phi: f64, b1: f64) -> V2<S> {
    in_b(f, S::cst(x) - S::cst(0.5 * b1) * u1 * u1, S::cst(phi) * u1)
}

/// Constants of the absorber attachment point x = r.
#[derive(Clone, Copy)]
struct Attach {
    r: f64,
    phi_r: f64,
    beta_r: f64,
    b1_r: f64,
}

impl Attach {
    fn new(p: &Params, beam: &Beam) -> Attach {
        Attach {
            r: p.r,
            phi_r: beam.mode.phi(p.r),
            beta_r: beam.mode.dphi(p.r),
            b1_r: beam.b1(p.r),
        }
    }
}

/// Slider direction `n = -sin(alpha) B.x + cos(alpha) B.y`, `alpha = phi'(r) u1`.
fn slider_dir<S: Scalar>(f: &Frames<S>, at: &Attach, u1: S) -> V2<S> {
    let alpha = S::cst(at.beta_r) * u1;
    let (sa, ca) = (alpha.sin(), alpha.cos());
    [
        -(sa * f.bx[0]) + ca * f.by[0],
        -(sa * f.bx[1]) + ca * f.by[1],
    ]
}

/// Attachment point R (beam material point x = r).
fn attach_point<S: Scalar>(f: &Frames<S>, at: &Attach, u1: S) -> V2<S> {
    beam_point(f, u1, at.r, at.phi_r, at.b1_r)
}

/// Absorber mass position `R + (sa + s) n`.
fn absorber_point<S: Scalar>(p: &Params, f: &Frames<S>, at: &Attach, u1: S, s: S) -> V2<S> {
    let rp = attach_point(f, at, u1);
    let n = slider_dir(f, at, u1);
    let d = S::cst(p.sa) + s;
    [rp[0] + d * n[0], rp[1] + d * n[1]]
}

/// `|d/dt pos|^2` from a position evaluated at `q + eps*q'`.
fn speed2<S: Scalar>(pos: V2<Dual<S>>) -> S {
    pos[0].d * pos[0].d + pos[1].d * pos[1].d
}

/// Kinetic energy `T(q, q')`; `q.len()` is 4 (with absorber) or 3 (without).
fn kinetic<S: Scalar>(p: &Params, beam: &Beam, at: &Attach, q: &[S], qd: &[S]) -> S {
    // Lift to q + eps*q': the eps parts of positions are velocities.
    let ql: Vec<Dual<S>> = q.iter().zip(qd).map(|(&a, &b)| Dual::new(a, b)).collect();
    let f = frames(p, &ql);
    let u1 = ql[2];
    // Link 1: rigid rod about O1.
    let mut t = S::cst(0.5 * p.m1 * p.l1 * p.l1 / 3.0) * qd[0] * qd[0];
    // Beam material points.
    let mut tb = S::cst(0.0);
    for nd in &beam.nodes {
        tb = tb + S::cst(nd.dm) * speed2(beam_point(&f, u1, nd.x, nd.phi, nd.b1));
    }
    t = t + S::cst(0.5) * tb;
    // Tip mass at x = l2 (phi(l2) = 1 by scaling; the evaluated value is used).
    let tip = beam_point(&f, u1, p.l2, beam.tip_phi, beam.tip_b1);
    t = t + S::cst(0.5 * p.mb) * speed2(tip);
    // Absorber mass.
    if q.len() == 4 {
        let pa = absorber_point(p, &f, at, u1, ql[3]);
        t = t + S::cst(0.5 * p.m) * speed2(pa);
    }
    t
}

// ---------------------------------------------------------------------------
// Lagrange's equations by nested duals
// ---------------------------------------------------------------------------

type D1 = Dual<f64>;
type D2 = Dual<Dual<f64>>;

fn d1(v: f64, d: f64) -> D1 {
    Dual::new(v, d)
}
fn d2(v: f64, inner: f64, outer: f64) -> D2 {
    Dual::new(Dual::new(v, inner), Dual::new(outer, 0.0))
}
fn delta(i: usize, j: usize) -> f64 {
    if i == j { 1.0 } else { 0.0 }
}

/// The parameter-only precomputation shared by one public call.
struct Model {
    beam: Beam,
    at: Attach,
    k11: f64,
}

impl Model {
    fn new(p: &Params) -> Model {
        let beam = Beam::new(p);
        let at = Attach::new(p, &beam);
        let k11 = p.ei2 * beam.integrate(|x| beam.mode.ddphi(x).powi(2));
        Model { beam, at, k11 }
    }
}

fn mass_matrix_n(p: &Params, md: &Model, q: &[f64]) -> DMatrix<f64> {
    let (beam, at) = (&md.beam, &md.at);
    let n = q.len();
    let qc: Vec<D2> = q.iter().map(|&x| d2(x, 0.0, 0.0)).collect();
    let mut m = DMatrix::zeros(n, n);
    for i in 0..n {
        for j in i..n {
            // q' = 0 + eps1 e_i + eps2 e_j: T is quadratic in q', T.d.d = M_ij.
            let qd: Vec<D2> = (0..n).map(|k| d2(0.0, delta(i, k), delta(j, k))).collect();
            let mij = kinetic(p, beam, at, &qc, &qd).d.d;
            m[(i, j)] = mij;
            m[(j, i)] = mij;
        }
    }
    m
}

/// Generalized active forces `Q` (joint torques, strain, damping, absorber).
fn applied_n(p: &Params, md: &Model, q: &[f64], qd: &[f64], tau: [f64; 2]) -> Vec<f64> {
    let mut f = vec![tau[0], tau[1], -md.k11 * q[2] - p.c11 * qd[2]];
    if q.len() == 4 {
        f.push(-p.k * q[3] - p.c * qd[3]);
    }
    f
}

fn forcing_n(p: &Params, md: &Model, q: &[f64], qd: &[f64], tau: [f64; 2]) -> DVector<f64> {
    let (beam, at) = (&md.beam, &md.at);
    let n = q.len();
    let q_app = applied_n(p, md, q, qd, tau);
    let mut out = DVector::zeros(n);
    for i in 0..n {
        // (d2T/dq'_i dq) q': inner eps on q'_i, outer eps along q' in q.
        let qv: Vec<D2> = (0..n).map(|k| d2(q[k], 0.0, qd[k])).collect();
        let qdv: Vec<D2> = (0..n).map(|k| d2(qd[k], delta(i, k), 0.0)).collect();
        let mixed = kinetic(p, beam, at, &qv, &qdv).d.d;
        // dT/dq_i.
        let qv1: Vec<D1> = (0..n).map(|k| d1(q[k], delta(i, k))).collect();
        let qdv1: Vec<D1> = (0..n).map(|k| d1(qd[k], 0.0)).collect();
        let dtdq = kinetic(p, beam, at, &qv1, &qdv1).d;
        out[i] = q_app[i] - mixed + dtdq;
    }
    out
}

fn solve(m: DMatrix<f64>, f: DVector<f64>) -> DVector<f64> {
    match m.clone().cholesky() {
        Some(ch) => ch.solve(&f),
        None => m.lu().solve(&f).expect("singular mass matrix"),
    }
}

fn to_arr<const N: usize>(v: &DVector<f64>) -> [f64; N] {
    std::array::from_fn(|i| v[i])
}
fn to_mat<const N: usize>(m: &DMatrix<f64>) -> [[f64; N]; N] {
    std::array::from_fn(|i| std::array::from_fn(|j| m[(i, j)]))
}

// ---------------------------------------------------------------------------
// Public API
// ---------------------------------------------------------------------------

/// Mass matrix `d2T/dq'dq'` at `q = [q1, q2, u1, s]`.
#[allow(
    dead_code,
    reason = "reference oracle: not every helper is used by every test"
)]
pub fn mass_matrix(p: &Params, q: [f64; 4]) -> [[f64; 4]; 4] {
    to_mat(&mass_matrix_n(p, &Model::new(p), &q))
}

/// Right-hand side `Q - (d2T/dq'dq) q' + dT/dq` of `M q'' = forcing`.
#[allow(
    dead_code,
    reason = "reference oracle: not every helper is used by every test"
)]
pub fn forcing(p: &Params, q: [f64; 4], qd: [f64; 4], tau: [f64; 2]) -> [f64; 4] {
    to_arr(&forcing_n(p, &Model::new(p), &q, &qd, tau))
}

/// Accelerations `q''`.
#[allow(
    dead_code,
    reason = "reference oracle: not every helper is used by every test"
)]
pub fn qdd(p: &Params, q: [f64; 4], qd: [f64; 4], tau: [f64; 2]) -> [f64; 4] {
    {
        let md = Model::new(p);
        to_arr(&solve(
            mass_matrix_n(p, &md, &q),
            forcing_n(p, &md, &q, &qd, tau),
        ))
    }
}

/// `(kinetic, potential)` with potential `k11 u1^2/2 + k s^2/2`.
#[allow(
    dead_code,
    reason = "reference oracle: not every helper is used by every test"
)]
pub fn energy(p: &Params, q: [f64; 4], qd: [f64; 4]) -> (f64, f64) {
    let md = Model::new(p);
    let t = kinetic(p, &md.beam, &md.at, &q, &qd);
    let k11 = md.k11;
    (t, 0.5 * k11 * q[2] * q[2] + 0.5 * p.k * q[3] * q[3])
}

/// `(kinetic, potential)` without the absorber, potential `k11 u1^2/2`.
#[allow(
    dead_code,
    reason = "reference oracle: not every helper is used by every test"
)]
pub fn energy_no_absorber(p: &Params, q: [f64; 3], qd: [f64; 3]) -> (f64, f64) {
    let md = Model::new(p);
    let t = kinetic(p, &md.beam, &md.at, &q, &qd);
    let k11 = md.k11;
    (t, 0.5 * k11 * q[2] * q[2])
}

/// Beam end point (material point x = l2) in N.
#[allow(
    dead_code,
    reason = "reference oracle: not every helper is used by every test"
)]
pub fn tip_position(p: &Params, q: [f64; 4]) -> [f64; 2] {
    let beam = Beam::new(p);
    let f = frames(p, &q);
    beam_point(&f, q[2], p.l2, beam.tip_phi, beam.tip_b1)
}

/// Absorber mass position `R + (sa + s) n` in N.
#[allow(
    dead_code,
    reason = "reference oracle: not every helper is used by every test"
)]
pub fn absorber_position(p: &Params, q: [f64; 4]) -> [f64; 2] {
    let beam = Beam::new(p);
    let at = Attach::new(p, &beam);
    let f = frames(p, &q);
    absorber_point(p, &f, &at, q[2], q[3])
}

/// Mass matrix without the absorber, `q = [q1, q2, u1]`.
#[allow(
    dead_code,
    reason = "reference oracle: not every helper is used by every test"
)]
pub fn mass_matrix_no_absorber(p: &Params, q: [f64; 3]) -> [[f64; 3]; 3] {
    to_mat(&mass_matrix_n(p, &Model::new(p), &q))
}

/// Forcing without the absorber.
#[allow(
    dead_code,
    reason = "reference oracle: not every helper is used by every test"
)]
pub fn forcing_no_absorber(p: &Params, q: [f64; 3], qd: [f64; 3], tau: [f64; 2]) -> [f64; 3] {
    to_arr(&forcing_n(p, &Model::new(p), &q, &qd, tau))
}

/// Accelerations without the absorber.
#[allow(
    dead_code,
    reason = "reference oracle: not every helper is used by every test"
)]
pub fn qdd_no_absorber(p: &Params, q: [f64; 3], qd: [f64; 3], tau: [f64; 2]) -> [f64; 3] {
    {
        let md = Model::new(p);
        to_arr(&solve(
            mass_matrix_n(p, &md, &q),
            forcing_n(p, &md, &q, &qd, tau),
        ))
    }
}

/// Modal constants of the assumed mode.
#[allow(
    dead_code,
    reason = "reference oracle: not every helper is used by every test"
)]
pub fn modal_constants(p: &Params) -> ModalConstants {
    let beam = Beam::new(p);
    let rho2 = p.m2 / p.l2;
    let md = &beam.mode;
    ModalConstants {
        k11: p.ei2 * beam.integrate(|x| md.ddphi(x).powi(2)),
        b2: rho2 * beam.integrate(|x| md.phi(x).powi(2)),
        b3: rho2 * beam.integrate(|x| md.phi(x) * x),
        b4: rho2 * beam.integrate(|x| md.phi(x)),
        phi_r: md.phi(p.r),
        beta_r: md.dphi(p.r),
        b1_r: beam.b1(p.r),
        b1_l: beam.b1(p.l2),
    }
}

/// Natural frequencies `[w1, w2]` (rad/s, ascending) of the (u1, s) subsystem
/// linearized about u1 = s = 0 with q1, q2 locked and at rest:
/// `det(diag(k11, k) - w^2 M_sub) = 0`, `M_sub` the (u1, s) block of `M(0)`.
#[allow(
    dead_code,
    reason = "reference oracle: not every helper is used by every test"
)]
pub fn natural_frequencies(p: &Params) -> [f64; 2] {
    let m = mass_matrix(p, [0.0; 4]);
    let (a, b, d) = (m[2][2], m[2][3], m[3][3]);
    let k11 = modal_constants(p).k11;
    // D l^2 - (k11 d + k a) l + k11 k = 0, l = w^2.
    let det = a * d - b * b;
    let sum = (k11 * d + p.k * a) / det;
    let prod = k11 * p.k / det;
    let disc = (sum * sum - 4.0 * prod).max(0.0).sqrt();
    let l2 = 0.5 * (sum + disc);
    let l1 = prod / l2;
    [l1.sqrt(), l2.sqrt()]
}

/// The tuned spring constant: the larger `k` with `w2 = 2 w1` (1:2 internal
/// resonance) of [`natural_frequencies`]. `p.k` is ignored.
#[allow(
    dead_code,
    reason = "reference oracle: not every helper is used by every test"
)]
pub fn tuned_k(p: &Params) -> f64 {
    let m = mass_matrix(p, [0.0; 4]);
    let (a, b, d) = (m[2][2], m[2][3], m[3][3]);
    let k11 = modal_constants(p).k11;
    let det = a * d - b * b;
    // l2 = 4 l1  <=>  sum^2 = (25/4) prod:
    // a^2 k^2 + (2 k11 a d - (25/4) det k11) k + k11^2 d^2 = 0.
    let qa = a * a;
    let qb = 2.0 * k11 * a * d - 6.25 * det * k11;
    let qc = k11 * k11 * d * d;
    let disc = (qb * qb - 4.0 * qa * qc).sqrt();
    (-qb + disc) / (2.0 * qa)
}

/// Self-check helper: the generalized forces of the absorber's spring-dashpot
/// force pair, computed from the physical forces and the partial velocities
/// (`F = -(k s + c s') n` on the mass at `R + (sa + s) n`, `-F` on the beam at R).
/// Analytically `[0, 0, 0, -(k s + c s')]`.
#[allow(
    dead_code,
    reason = "reference oracle: not every helper is used by every test"
)]
pub fn absorber_pair_generalized_force(p: &Params, q: [f64; 4], qd: [f64; 4]) -> [f64; 4] {
    let beam = Beam::new(p);
    let at = Attach::new(p, &beam);
    let fr = frames(p, &q);
    let n = slider_dir(&fr, &at, q[2]);
    let mag = -(p.k * q[3] + p.c * qd[3]);
    let force = [mag * n[0], mag * n[1]];
    std::array::from_fn(|i| {
        // Partial velocities dP/dq'_i = dP/dq_i (holonomic, scleronomic).
        let qv: [D1; 4] = std::array::from_fn(|k| d1(q[k], delta(i, k)));
        let f = frames(p, &qv);
        let pm = absorber_point(p, &f, &at, qv[2], qv[3]);
        let pr = attach_point(&f, &at, qv[2]);
        force[0] * (pm[0].d - pr[0].d) + force[1] * (pm[1].d - pr[1].d)
    })
}
