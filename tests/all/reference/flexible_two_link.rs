//! Independent numeric reference (test oracle) of `models/flexible_two_link.yaml`: a
//! planar two-link arm whose links are both clamped-free beams (two modes each, tip
//! normalization, foreshortening on), with a hub (rigid, turning about z at the origin),
//! an elbow motor (rigid body: mass `me` at its frame origin, inertia `Je` about z)
//! mounted with a `fixed` joint at the tip of link 1 that follows the deformed beam
//! (it moves with the tip's material point and turns by the tip slope), link 2 turning
//! in it, and a payload point mass `mp` at link 2's tip. No gravity, no damping.
//!
//! Written from `docs/model-format.md` alone ("Beams", "Joints on beams", "Joints",
//! "Bodies", "Point masses", "Forces"), without any kanegen crate for the physics.
//!
//! Method: Lagrange's equations, not Kane's. The mode shapes are evaluated here: the
//! eigenvalues `b_k` are the roots of `1 + cos b cosh b = 0` (bisection on
//! `cos b + 1/cosh b`, one root per `[(k-1) pi, k pi]`, then Newton), the shapes
//! `Phi_k = cosh - cos - sigma (sinh - sin)` in a cancellation-free exponential form
//! (checked against the direct form), scaled to `Phi_k(1) = 1` (the default
//! `normalization: tip`). The kinetic energy `T(q, q')` is the sum of the hub
//! (`Jh th1'^2 / 2`), link 1's material points (composite Gauss-Legendre quadrature of
//! `rho1 |v(x)|^2 / 2`, the foreshortening integrals `B_ij(x) = int_0^x phi_i' phi_j'`
//! at every node by a nested Gauss-Legendre quadrature), the elbow (`me |v_e|^2 / 2 +
//! Je (th1' + theta1')^2 / 2`, `theta1 = sum phi_1i'(L1) u_1i` the tip slope), link 2's
//! material points and the payload. Point velocities come from forward-mode dual
//! numbers along `q'` (positions are written once, generic over [`Scalar`]);
//! `M = d2T/dq'dq'`, `d2T/dq'dq` and `dT/dq` come from nested duals, exact to rounding.
//! The potential energy is the modal strain energy `u^T K u / 2` with
//! `K_ij = EI int_0^l phi_i'' phi_j'' dx` by quadrature of the shapes' curvatures. Then
//! `M q'' = Q - (d2T/dq'dq) q' + dT/dq`, `Q = [tau1, tau2, -K1 u1, -K2 u2]`.
//!
//! Coordinates in the model's order (joints first, then the beams' modes):
//! `q = [th1, th2, u11, u12, u21, u22]`.

use super::cantilever::{MODES, Node, Shape, Station, cantilever_root, nodes, station};
use super::dual::{Dual, Scalar};
use super::quadrature::{composite_rule, gauss_legendre};
use nalgebra::{DMatrix, DVector};

/// Number of coordinates.
pub const NQ: usize = 6;
/// Modes per beam.
/// Gauss-Legendre points per panel.
const GL_POINTS: usize = 20;
/// Panels over a beam's length for the kinetic energy and the modal stiffness.
const GL_PANELS: usize = 4;
/// Panels over `[0, x]` for the nested foreshortening integrals `B_ij(x)`.
const GL_PANELS_B: usize = 2;

/// Parameters of the model (names as in the file, lowercased: `ei1` is `EI1`).
#[allow(
    dead_code,
    reason = "reference oracle: not every helper is used by every test"
)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Params {
    pub l1: f64,
    pub l2: f64,
    pub rho1: f64,
    pub rho2: f64,
    pub ei1: f64,
    pub ei2: f64,
    pub jh: f64,
    pub me: f64,
    pub je: f64,
    pub mp: f64,
}

#[allow(
    dead_code,
    reason = "reference oracle: not every helper is used by every test"
)]
impl Params {
    /// The file's defaults.
    pub fn defaults() -> Params {
        Params {
            l1: 1.0,
            l2: 0.8,
            rho1: 2.0,
            rho2: 1.5,
            ei1: 400.0,
            ei2: 150.0,
            jh: 0.1,
            me: 0.5,
            je: 0.002,
            mp: 0.3,
        }
    }

    /// `(name, value)` pairs with the model's parameter names.
    pub fn named(&self) -> [(&'static str, f64); 10] {
        [
            ("L1", self.l1),
            ("L2", self.l2),
            ("rho1", self.rho1),
            ("rho2", self.rho2),
            ("EI1", self.ei1),
            ("EI2", self.ei2),
            ("Jh", self.jh),
            ("me", self.me),
            ("Je", self.je),
            ("mp", self.mp),
        ]
    }
}

// ---------------------------------------------------------------------------
// Quadrature
// ---------------------------------------------------------------------------

// ---------------------------------------------------------------------------
// Beams
// ---------------------------------------------------------------------------

/// Everything about one beam that depends on the parameters only.
pub struct Beam {
    pub shapes: [Shape; MODES],
    nodes: Vec<Node>,
    /// The tip station (`x = l`).
    pub tip: Station,
    /// Modal stiffness `K_ij = EI int_0^l phi_i'' phi_j'' dx`.
    pub k: [[f64; MODES]; MODES],
    /// Modal mass `int_0^l rho phi_i phi_j dx` (for self-checks).
    pub mass: [[f64; MODES]; MODES],
}

impl Beam {
    fn new(l: f64, rho: f64, ei: f64, panels: usize, panels_b: usize) -> Beam {
        let shapes = [Shape::new(1, l), Shape::new(2, l)];
        let base = gauss_legendre(GL_POINTS);
        let station = |x: f64| station(&shapes, x, panels_b, &base);
        let rule = composite_rule(0.0, l, panels, &base);
        let nodes = nodes(&shapes, l, rho, panels, panels_b, &base);
        let mut k = [[0.0; MODES]; MODES];
        let mut mass = [[0.0; MODES]; MODES];
        for &(x, w) in &rule {
            let dd = [shapes[0].ddphi(x), shapes[1].ddphi(x)];
            let ph = [shapes[0].phi(x), shapes[1].phi(x)];
            for i in 0..MODES {
                for j in 0..MODES {
                    k[i][j] += ei * w * dd[i] * dd[j];
                    mass[i][j] += rho * w * ph[i] * ph[j];
                }
            }
        }
        Beam {
            shapes,
            nodes,
            tip: station(l),
            k,
            mass,
        }
    }

    fn strain_energy(&self, u: [f64; MODES]) -> f64 {
        let mut v = 0.0;
        for i in 0..MODES {
            for j in 0..MODES {
                v += 0.5 * self.k[i][j] * u[i] * u[j];
            }
        }
        v
    }
}

/// The parameter-only precomputation of the model.
pub struct Model {
    pub p: Params,
    pub link1: Beam,
    pub link2: Beam,
}

impl Model {
    pub fn new(p: &Params) -> Model {
        Self::with_rule(p, GL_PANELS, GL_PANELS_B)
    }

    /// With `panels` panels over each beam and `panels_b` over `[0, x]` for `B_ij(x)`
    /// (for the quadrature's convergence check).
    pub fn with_rule(p: &Params, panels: usize, panels_b: usize) -> Model {
        Model {
            p: *p,
            link1: Beam::new(p.l1, p.rho1, p.ei1, panels, panels_b),
            link2: Beam::new(p.l2, p.rho2, p.ei2, panels, panels_b),
        }
    }
}

// ---------------------------------------------------------------------------
// Kinematics (generic over Scalar, written once)
// ---------------------------------------------------------------------------

type V2<S> = [S; 2];

/// A planar frame: origin and angle's cosine and sine.
struct Frame<S> {
    o: V2<S>,
    c: S,
    s: S,
}

impl<S: Scalar> Frame<S> {
    fn new(o: V2<S>, angle: S) -> Frame<S> {
        Frame {
            o,
            c: angle.cos(),
            s: angle.sin(),
        }
    }
    /// The point with frame coordinates `(a, b)`, in ground coordinates.
    fn point(&self, a: S, b: S) -> V2<S> {
        [
            self.o[0] + self.c * a - self.s * b,
            self.o[1] + self.s * a + self.c * b,
        ]
    }
}

/// Material point of a beam (clamped in `f`, along x, deflecting along y) at a station:
/// `(x - 1/2 sum_ij B_ij u_i u_j, sum_i phi_i u_i)` in the beam frame.
fn material_point<S: Scalar>(f: &Frame<S>, st: &Station, u: [S; MODES]) -> V2<S> {
    let mut along = S::cst(st.x);
    let mut defl = S::cst(0.0);
    for i in 0..MODES {
        defl = defl + S::cst(st.phi[i]) * u[i];
        for j in 0..MODES {
            along = along - S::cst(0.5 * st.b[i][j]) * u[i] * u[j];
        }
    }
    f.point(along, defl)
}

/// The frames of the model at `q`: link 1 (= hub), the elbow (at link 1's tip material
/// point, turned by the tip slope), link 2 (the elbow turned by `th2`).
struct Frames<S> {
    link1: Frame<S>,
    elbow_angle: S,
    link2: Frame<S>,
}

fn frames<S: Scalar>(md: &Model, q: &[S]) -> Frames<S> {
    let (th1, th2) = (q[0], q[1]);
    let u1 = [q[2], q[3]];
    let zero = [S::cst(0.0), S::cst(0.0)];
    let link1 = Frame::new(zero, th1);
    let tip1 = &md.link1.tip;
    let pe = material_point(&link1, tip1, u1);
    let mut slope = S::cst(0.0);
    for (i, &ui) in u1.iter().enumerate() {
        slope = slope + S::cst(tip1.dphi[i]) * ui;
    }
    let elbow_angle = th1 + slope;
    // The elbow's frame origin is the material point; `elbow_joint` (no origin) turns
    // link 2 by th2 about z there.
    let link2 = Frame::new(pe, elbow_angle + th2);
    Frames {
        link1,
        elbow_angle,
        link2,
    }
}

/// Points `[elbow, tip]` (the model's `points`) at `q`.
fn points<S: Scalar>(md: &Model, q: &[S]) -> [V2<S>; 2] {
    let f = frames(md, q);
    let u2 = [q[4], q[5]];
    [f.link2.o, material_point(&f.link2, &md.link2.tip, u2)]
}

/// `|d/dt pos|^2` from a position evaluated at `q + eps*q'`.
fn speed2<S: Scalar>(pos: V2<Dual<S>>) -> S {
    pos[0].d * pos[0].d + pos[1].d * pos[1].d
}

/// Kinetic energy `T(q, q')`.
fn kinetic<S: Scalar>(md: &Model, q: &[S], qd: &[S]) -> S {
    let p = &md.p;
    let ql: Vec<Dual<S>> = q.iter().zip(qd).map(|(&a, &b)| Dual::new(a, b)).collect();
    let f = frames(md, &ql);
    let (u1, u2) = ([ql[2], ql[3]], [ql[4], ql[5]]);
    let half = S::cst(0.5);
    // Hub: turns about its own origin, fixed at the ground's.
    let mut t = S::cst(0.5 * p.jh) * qd[0] * qd[0];
    // Link 1.
    let mut tb = S::cst(0.0);
    for nd in &md.link1.nodes {
        tb = tb + S::cst(nd.dm) * speed2(material_point(&f.link1, &nd.st, u1));
    }
    t = t + half * tb;
    // Elbow motor: mass at its frame origin, rotary inertia about z.
    let we = f.elbow_angle.d;
    t = t + S::cst(0.5 * p.me) * speed2(f.link2.o) + S::cst(0.5 * p.je) * we * we;
    // Link 2.
    let mut tb = S::cst(0.0);
    for nd in &md.link2.nodes {
        tb = tb + S::cst(nd.dm) * speed2(material_point(&f.link2, &nd.st, u2));
    }
    t = t + half * tb;
    // Payload.
    t = t + S::cst(0.5 * p.mp) * speed2(material_point(&f.link2, &md.link2.tip, u2));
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

#[allow(
    dead_code,
    reason = "reference oracle: not every helper is used by every test"
)]
impl Model {
    /// Mass matrix `d2T/dq'dq'`.
    pub fn mass_matrix(&self, q: &[f64; NQ]) -> [[f64; NQ]; NQ] {
        let qc: Vec<D2> = q.iter().map(|&x| d2(x, 0.0, 0.0)).collect();
        // q' = 0 + eps1 e_i + eps2 e_j: T is quadratic in q', T.d.d = M_ij (upper
        // triangle, then mirrored).
        let upper: [[f64; NQ]; NQ] = std::array::from_fn(|i| {
            std::array::from_fn(|j| {
                if j < i {
                    return 0.0;
                }
                let qd: Vec<D2> = (0..NQ).map(|k| d2(0.0, delta(i, k), delta(j, k))).collect();
                kinetic(self, &qc, &qd).d.d
            })
        });
        std::array::from_fn(|i| std::array::from_fn(|j| upper[i.min(j)][i.max(j)]))
    }

    /// Generalized active forces `Q = [tau1, tau2, -K1 u1, -K2 u2]`.
    pub fn applied(&self, q: &[f64; NQ], tau: [f64; 2]) -> [f64; NQ] {
        let (k1, k2) = (&self.link1.k, &self.link2.k);
        [
            tau[0],
            tau[1],
            -(k1[0][0] * q[2] + k1[0][1] * q[3]),
            -(k1[1][0] * q[2] + k1[1][1] * q[3]),
            -(k2[0][0] * q[4] + k2[0][1] * q[5]),
            -(k2[1][0] * q[4] + k2[1][1] * q[5]),
        ]
    }

    /// The velocity terms `-(d2T/dq'dq) q' + dT/dq` of the forcing.
    pub fn inertial_forcing(&self, q: &[f64; NQ], qd: &[f64; NQ]) -> [f64; NQ] {
        std::array::from_fn(|i| {
            let qv: Vec<D2> = (0..NQ).map(|k| d2(q[k], 0.0, qd[k])).collect();
            let qdv: Vec<D2> = (0..NQ).map(|k| d2(qd[k], delta(i, k), 0.0)).collect();
            let mixed = kinetic(self, &qv, &qdv).d.d;
            let qv1: Vec<D1> = (0..NQ).map(|k| d1(q[k], delta(i, k))).collect();
            let qdv1: Vec<D1> = (0..NQ).map(|k| d1(qd[k], 0.0)).collect();
            let dtdq = kinetic(self, &qv1, &qdv1).d;
            dtdq - mixed
        })
    }

    /// Right-hand side `Q - (d2T/dq'dq) q' + dT/dq` of `M q'' = forcing`.
    pub fn forcing(&self, q: &[f64; NQ], qd: &[f64; NQ], tau: [f64; 2]) -> [f64; NQ] {
        let a = self.applied(q, tau);
        let v = self.inertial_forcing(q, qd);
        std::array::from_fn(|i| a[i] + v[i])
    }

    /// Accelerations `q''`.
    pub fn qdd(&self, q: &[f64; NQ], qd: &[f64; NQ], tau: [f64; 2]) -> [f64; NQ] {
        let m = self.mass_matrix(q);
        let f = self.forcing(q, qd, tau);
        let m = DMatrix::from_fn(NQ, NQ, |i, j| m[i][j]);
        let f = DVector::from_column_slice(&f);
        let x = m
            .cholesky()
            .expect("mass matrix not positive definite")
            .solve(&f);
        std::array::from_fn(|i| x[i])
    }

    /// Kinetic energy.
    pub fn kinetic_energy(&self, q: &[f64; NQ], qd: &[f64; NQ]) -> f64 {
        kinetic(self, q, qd)
    }

    /// Strain energy of both beams.
    pub fn potential_energy(&self, q: &[f64; NQ]) -> f64 {
        self.link1.strain_energy([q[2], q[3]]) + self.link2.strain_energy([q[4], q[5]])
    }

    /// Positions `[elbow, tip]` in the ground's x-y plane.
    pub fn point_positions(&self, q: &[f64; NQ]) -> [[f64; 2]; 2] {
        points(self, q)
    }
}

// ---------------------------------------------------------------------------
// Tests
// ---------------------------------------------------------------------------

#[cfg(test)]
mod tests {
    use super::*;
    use crate::support::{Rng, params_with, rel_diff};
    use kanegen::generic::GenericModel;

    /// Required agreement (norm-wise relative).
    const TOL: f64 = 1e-9;

    /// Worst relative differences of one comparison.
    #[derive(Default, Debug)]
    struct Worst {
        m: f64,
        f: f64,
        f_inertial: f64,
        qdd: f64,
        t: f64,
        v: f64,
        points: f64,
    }

    impl Worst {
        fn all_below(&self, tol: f64) -> bool {
            [
                self.m,
                self.f,
                self.f_inertial,
                self.qdd,
                self.t,
                self.v,
                self.points,
            ]
            .iter()
            .all(|&e| e < tol)
        }
    }

    /// The defaults (case 0) and parameter sets with every value scaled by a factor in
    /// [0.6, 1.5], one with a heavy elbow and payload.
    fn params_case(rng: &mut Rng, case: usize) -> Params {
        let d = Params::defaults();
        match case {
            0 => d,
            1 => Params {
                l1: 1.4,
                l2: 0.5,
                me: 2.0,
                je: 0.05,
                mp: 1.5,
                ..d
            },
            _ => {
                let mut f = || rng.uniform(0.6, 1.5);
                Params {
                    l1: d.l1 * f(),
                    l2: d.l2 * f(),
                    rho1: d.rho1 * f(),
                    rho2: d.rho2 * f(),
                    ei1: d.ei1 * f(),
                    ei2: d.ei2 * f(),
                    jh: d.jh * f(),
                    me: d.me * f(),
                    je: d.je * f(),
                    mp: d.mp * f(),
                }
            }
        }
    }

    /// Angles in [-pi, pi], modal coordinates up to 0.05 of the beam's length, rates in
    /// [-1, 1] (angles) and [-1, 1] of the length per second (modes), torques in [-5, 5].
    fn state(rng: &mut Rng, p: &Params) -> ([f64; NQ], [f64; NQ], [f64; 2]) {
        let pi = std::f64::consts::PI;
        let (a1, a2) = (0.05 * p.l1, 0.05 * p.l2);
        let q = [
            rng.uniform(-pi, pi),
            rng.uniform(-pi, pi),
            rng.uniform(-a1, a1),
            rng.uniform(-a1, a1),
            rng.uniform(-a2, a2),
            rng.uniform(-a2, a2),
        ];
        let qd = [
            rng.uniform(-1.0, 1.0),
            rng.uniform(-1.0, 1.0),
            rng.uniform(-p.l1, p.l1),
            rng.uniform(-p.l1, p.l1),
            rng.uniform(-p.l2, p.l2),
            rng.uniform(-p.l2, p.l2),
        ];
        (q, qd, [rng.uniform(-5.0, 5.0), rng.uniform(-5.0, 5.0)])
    }

    /// The values a solver gives at one state.
    struct Eval {
        m: Vec<f64>,
        f: Vec<f64>,
        qdd: Vec<f64>,
        t: f64,
        v: f64,
        points: Vec<f64>,
    }

    fn compare(w: &mut Worst, md: &Model, q: &[f64; NQ], qd: &[f64; NQ], tau: [f64; 2], e: &Eval) {
        let m = md.mass_matrix(q);
        let f = md.forcing(q, qd, tau);
        let a = md.applied(q, tau);
        let fi = md.inertial_forcing(q, qd);
        let fi_other: Vec<f64> = (0..NQ).map(|i| e.f[i] - a[i]).collect();
        let pts = md.point_positions(q);
        let pts = [pts[0][0], pts[0][1], 0.0, pts[1][0], pts[1][1], 0.0];
        let t = md.kinetic_energy(q, qd);
        let v = md.potential_energy(q);
        w.m = w.m.max(rel_diff(&e.m, m.as_flattened()));
        w.f = w.f.max(rel_diff(&e.f, &f));
        w.f_inertial = w.f_inertial.max(rel_diff(&fi_other, &fi));
        w.qdd = w.qdd.max(rel_diff(&e.qdd, &md.qdd(q, qd, tau)));
        w.t = w.t.max((e.t - t).abs() / t);
        w.v = w.v.max((e.v - v).abs() / v);
        w.points = w.points.max(rel_diff(&e.points, &pts));
    }

    const CASES: usize = 40;

    #[test]
    fn cantilever_roots_and_shapes() {
        // The roots the docs quote.
        let b1 = cantilever_root(1);
        let b2 = cantilever_root(2);
        assert!((b1 - 1.875_104_068_711_961_1).abs() < 1e-15, "{b1}");
        assert!((b2 - 4.694_091_132_974_174).abs() < 4e-15, "{b2}");
        for k in 1..=MODES {
            let s = Shape::new(k, 1.0);
            // Clamped root, free tip (no moment, no shear), tip normalization.
            let r0 = s.raw(0.0);
            let r1 = s.raw(1.0);
            assert!(
                r0[0].abs() < 1e-15 && r0[1].abs() < 1e-14,
                "{k}: root {r0:?}"
            );
            assert!(r1[2].abs() < 1e-12, "{k}: tip moment {r1:?}");
            let shear = {
                let z = s.b;
                s.b.powi(3) * (z.sinh() - z.sin() - s.sigma * (z.cosh() + z.cos()))
            };
            assert!(shear.abs() < 1e-11, "{k}: tip shear {shear}");
            assert!((s.phi(1.0) - 1.0).abs() < 1e-15);
            // Unnormalized tip value is 2 (-1)^(k+1).
            assert!((r1[0] - 2.0 * (-1.0f64).powi(k as i32 + 1)).abs() < 1e-13);
            // The stable form against the direct one.
            for i in 0..=100 {
                let xi = i as f64 / 100.0;
                let (a, b) = (s.raw(xi), s.raw_direct(xi));
                for d in 0..3 {
                    let scale = s.b.powi(d as i32);
                    assert!(
                        (a[d] - b[d]).abs() < 1e-14 * scale * 2.0,
                        "{k} xi {xi} derivative {d}: {} vs {}",
                        a[d],
                        b[d]
                    );
                }
            }
        }
        // Modal mass rho l / 4 per mode (tip normalization), orthogonality of shapes and
        // curvatures, and K_kk = b_k^4 EI / l^3 / 4: the cantilever's frequencies.
        let p = Params::defaults();
        let md = Model::new(&p);
        for (beam, l, rho, ei) in [
            (&md.link1, p.l1, p.rho1, p.ei1),
            (&md.link2, p.l2, p.rho2, p.ei2),
        ] {
            for k in 0..MODES {
                let m = rho * l / 4.0;
                assert!((beam.mass[k][k] - m).abs() < 1e-14 * m);
                let kk = beam.shapes[k].b.powi(4) * ei / l.powi(3) / 4.0;
                assert!(
                    (beam.k[k][k] - kk).abs() < 1e-12 * kk,
                    "{} vs {kk}",
                    beam.k[k][k]
                );
            }
            assert!(beam.mass[0][1].abs() < 1e-14 * beam.mass[0][0]);
            assert!(beam.k[0][1].abs() < 1e-12 * beam.k[1][1]);
        }
    }

    /// The quadrature is converged: twice the panels give the same M and f to rounding.
    #[test]
    fn quadrature_converged() {
        let mut rng = Rng::new(0xf1e2);
        let p = params_case(&mut rng, 2);
        let (a, b) = (Model::new(&p), Model::with_rule(&p, 8, 4));
        for _ in 0..5 {
            let (q, qd, tau) = state(&mut rng, &p);
            let (ma, mb) = (a.mass_matrix(&q), b.mass_matrix(&q));
            assert!(rel_diff(ma.as_flattened(), mb.as_flattened()) < 1e-14);
            let (fa, fb) = (a.inertial_forcing(&q, &qd), b.inertial_forcing(&q, &qd));
            assert!(rel_diff(&fa, &fb) < 1e-13, "{fa:?} vs {fb:?}");
            assert!(rel_diff(&a.forcing(&q, &qd, tau), &b.forcing(&q, &qd, tau)) < 1e-13);
        }
    }

    /// The oracle's equations conserve energy: `dT/dt + dV/dt` equals the joint torques'
    /// power (`M q'' = f` and `E = T + V` are computed independently, so this checks the
    /// Lagrange assembly).
    #[test]
    fn power_balance() {
        let mut rng = Rng::new(0xf1e3);
        let p = params_case(&mut rng, 3);
        let md = Model::new(&p);
        for _ in 0..5 {
            let (q, qd, tau) = state(&mut rng, &p);
            let a = md.qdd(&q, &qd, tau);
            // dE/dt = dE/dq . q' + dE/dq' . q'' by duals along (q', q'').
            let qv: Vec<D1> = (0..NQ).map(|k| d1(q[k], qd[k])).collect();
            let qdv: Vec<D1> = (0..NQ).map(|k| d1(qd[k], a[k])).collect();
            let dt = kinetic(&md, &qv, &qdv).d;
            let k1 = &md.link1.k;
            let k2 = &md.link2.k;
            let mut dv = 0.0;
            for i in 0..MODES {
                for j in 0..MODES {
                    dv += k1[i][j] * q[2 + i] * qd[2 + j] + k2[i][j] * q[4 + i] * qd[4 + j];
                }
            }
            let power = tau[0] * qd[0] + tau[1] * qd[1];
            let scale = power.abs() + dt.abs() + dv.abs();
            assert!(
                (dt + dv - power).abs() < 1e-11 * scale,
                "{dt} + {dv} vs {power}"
            );
        }
    }

    #[test]
    fn generated_code_matches_lagrange_reference() {
        let gm = kanegen_models::find("flexible_two_link").unwrap();
        assert_eq!(
            gm.coordinates(),
            ["th1", "th2", "u11", "u12", "u21", "u22"],
            "coordinate order"
        );
        assert_eq!(gm.points(), ["elbow", "tip"]);
        let mut rng = Rng::new(0xf1e7);
        let mut w = Worst::default();
        for case in 0..CASES {
            let p = params_case(&mut rng, case);
            let md = Model::new(&p);
            let b = gm.bind(&params_with(gm, &p.named()));
            for _ in 0..3 {
                let (q, qd, tau) = state(&mut rng, &p);
                let mut e = Eval {
                    m: vec![0.0; NQ * NQ],
                    f: vec![0.0; NQ],
                    qdd: vec![0.0; NQ],
                    t: b.kinetic_energy(&q, &qd),
                    v: b.potential_energy(&q),
                    points: Vec::new(),
                };
                b.mass_matrix(&q, &mut e.m);
                b.forcing(0.0, &q, &qd, &tau, &mut e.f);
                b.qdd(0.0, &q, &qd, &tau, &mut e.qdd);
                let mut pts = [[0.0; 3]; 2];
                b.point_positions(&q, &mut pts);
                e.points = pts.as_flattened().to_vec();
                compare(&mut w, &md, &q, &qd, tau, &e);
            }
        }
        println!("flexible_two_link, generated code vs Lagrange reference: worst {w:?}");
        assert!(w.all_below(TOL), "worst relative differences: {w:?}");
    }

    #[test]
    fn generic_solver_matches_lagrange_reference() {
        let gm = kanegen_models::find("flexible_two_link").unwrap();
        let spec = kanegen_frontend::model::load(gm.source(), gm.origin()).unwrap();
        let mut rng = Rng::new(0xf1e8);
        let mut w = Worst::default();
        for case in 0..CASES {
            let p = params_case(&mut rng, case);
            let md = Model::new(&p);
            let mut g = GenericModel::new(&spec, &params_with(gm, &p.named())).unwrap();
            for _ in 0..3 {
                let (q, qd, tau) = state(&mut rng, &p);
                let mut e = Eval {
                    m: vec![0.0; NQ * NQ],
                    f: vec![0.0; NQ],
                    qdd: vec![0.0; NQ],
                    t: g.kinetic_energy(&q, &qd),
                    v: g.potential_energy(&q),
                    points: Vec::new(),
                };
                g.mass_matrix_and_forcing(0.0, &q, &qd, &tau, &mut e.m, &mut e.f);
                g.qdd(0.0, &q, &qd, &tau, &mut e.qdd);
                let mut pts = [[0.0; 3]; 2];
                g.point_positions(&q, &mut pts);
                e.points = pts.as_flattened().to_vec();
                compare(&mut w, &md, &q, &qd, tau, &e);
            }
        }
        println!("flexible_two_link, generic solver vs Lagrange reference: worst {w:?}");
        assert!(w.all_below(TOL), "worst relative differences: {w:?}");
    }
}
