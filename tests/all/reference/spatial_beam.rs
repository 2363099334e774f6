//! Independent numeric reference (test oracle) of `models/spatial_beam.yaml`: a beam
//! bending in two planes on a gimballed hub, with a rigid head at its tip, gravity and
//! a follower load on the deformed cross-section.
//!
//! Written from `docs/model-format.md` alone ("Beams", "Beams bending in two planes",
//! "Joints on beams", "Joints", "Bodies", "Point masses", "Forces", "Gravity"), without
//! any kanegen crate for the physics. What the docs say, as used here:
//!
//! - hub: `gimbal` from the ground at the origin, `R_h = Rx(a) Ry(b) Rz(c)` (body-fixed
//!   X-Y-Z), mass `mh` at `com = (0, 0, zh)` of its frame, central inertia
//!   `diag(Jhx, Jhy, Jhz)` in its axes;
//! - beam: `fixed` to the hub with `origin = (r0, 0, 0)`, so clamped at `R_h (r0, 0, 0)`
//!   with axes `R_h`; along x, `deflection: [y, z]`, `modes: [2, 2]`: `u1, u2` deflect
//!   along y, `u3, u4` along z, each plane with the clamped-free shapes 1 and 2 (tip
//!   normalization). Material point in beam coordinates
//!   `(x - 1/2 sum_(ij in y) B_ij u_i u_j - 1/2 sum_(ij in z) B_ij u_i u_j,
//!     sum_(i in y) phi_i u_i, sum_(i in z) phi_i u_i)`,
//!   `B_ij(x) = int_0^x phi_i' phi_j'` (no cross-plane terms). `EI: [EIy, EIz]` is one
//!   value per deflection axis: `K_ij = EIy int phi_i'' phi_j''` for the y modes, `EIz`
//!   for the z modes. Kinetic energy of the beam: translation of its material points
//!   only (no rotary inertia of the sections);
//! - section frame at `x`: turned by `theta_1 = sum_(i in y) phi_i'(x) u_i` about
//!   `n_1 = x × y = z`, then by `theta_2 = sum_(i in z) phi_i'(x) u_i` about
//!   `n_2 = x × z = -y` as turned by the first: `R_sec = R(n_1, theta_1) R(n_2, theta_2)`
//!   (section to beam coordinates), built here from Rodrigues' formula and checked
//!   against the docs' `Rz(theta_1) Ry(-theta_2)`;
//! - head: `revolute` about x on the beam at `at: L`, following the deformed beam: frame
//!   origin at the tip's material point, axes `R_h R_sec(L) Rx(ph)`; mass `mt` at
//!   `(cx, cy, cz)`, central inertia `diag(Jtx, Jty, Jtz)` in its axes;
//! - gravity `(0, 0, -g)` on the hub's and head's centres of mass and the beam's material
//!   points: `V_g = g (mh z_hub + int rho z dx + mt z_head)`;
//! - load at the material point of abscissa `0.8 L`, `frame: section`: force
//!   `F = (Fx, Fy, Fz)` and torque `T = (Tx, Ty, Tz)` with constant components in the
//!   section frame. Generalized forces
//!   `Q_r = F . (S^T dr_P/dq_r) + T . vee(S^T dS/dq_r)`, `S = R_h R_sec(0.8 L)` the
//!   section's axes in the ground (the partial velocity of the material point and the
//!   partial angular velocity of the section, both in section components).
//!
//! Method: Lagrange's equations, not Kane's, as in [`super::flexible_two_link`]: `T(q,
//! q')` from positions and rotations written once, generic over [`Scalar`], evaluated at
//! `q + eps q'` with dual numbers; beam integrals by composite Gauss-Legendre quadrature
//! (the foreshortening integrals by a nested quadrature at every node);
//! `M = d2T/dq'dq'`, `d2T/dq'dq` and `dT/dq` from nested duals, exact to rounding. Then
//! `M q'' = Q_load - dV/dq - (d2T/dq'dq) q' + dT/dq` with `V = V_g + u^T K u / 2`.
//!
//! Coordinates in the model's order (`kanegen derive models/spatial_beam.yaml`):
//! `q = [a, b, c, ph, u1, u2, u3, u4]`.
//!
//! This oracle found a solver defect when it was written: a coordinate that moves two
//! frames of one chain (the two turns of a mount on a beam bending in two planes) got only
//! one of its two cross terms on the diagonal of `M`. Both solvers now add both; the tests
//! below compare everything, with and without the head's centre of mass off its frame
//! origin (the offset is what made the term nonzero).

use super::cantilever::{MODES, Node, Shape, Station, cantilever_root, nodes, station};
use super::dual::{Dual, Scalar};
use super::quadrature::{composite_rule, gauss_legendre};
use nalgebra::{DMatrix, DVector};

/// Number of coordinates.
pub const NQ: usize = 8;
/// Modes per plane.
/// Index of `u1` (first y mode) and `u3` (first z mode) in `q`.
const UY: usize = 4;
const UZ: usize = 6;
/// Index of `ph`.
const PH: usize = 3;
/// Gauss-Legendre points per panel.
const GL_POINTS: usize = 20;
/// Panels over the beam for the kinetic and potential energies and the stiffness.
const GL_PANELS: usize = 4;
/// Panels over `[0, x]` for the nested foreshortening integrals `B_ij(x)`.
const GL_PANELS_B: usize = 2;
/// Abscissa of the load, as a fraction of `L`.
const LOAD_AT: f64 = 0.8;

/// Parameters of the model (names as in the file, lowercased: `eiy` is `EIy`).
#[allow(
    dead_code,
    reason = "reference oracle: not every helper is used by every test"
)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Params {
    pub mh: f64,
    pub zh: f64,
    pub jhx: f64,
    pub jhy: f64,
    pub jhz: f64,
    pub r0: f64,
    pub l: f64,
    pub rho: f64,
    pub eiy: f64,
    pub eiz: f64,
    pub mt: f64,
    pub cx: f64,
    pub cy: f64,
    pub cz: f64,
    pub jtx: f64,
    pub jty: f64,
    pub jtz: f64,
    pub fx: f64,
    pub fy: f64,
    pub fz: f64,
    pub tx: f64,
    pub ty: f64,
    pub tz: f64,
    pub g: f64,
}

#[allow(
    dead_code,
    reason = "reference oracle: not every helper is used by every test"
)]
impl Params {
    /// The file's defaults.
    pub fn defaults() -> Params {
        Params {
            mh: 4.0,
            zh: -0.05,
            jhx: 0.030,
            jhy: 0.025,
            jhz: 0.020,
            r0: 0.1,
            l: 1.2,
            rho: 0.9,
            eiy: 60.0,
            eiz: 25.0,
            mt: 0.3,
            cx: 0.04,
            cy: 0.015,
            cz: -0.01,
            jtx: 4.0e-4,
            jty: 6.0e-4,
            jtz: 7.0e-4,
            fx: -0.2,
            fy: 0.5,
            fz: 1.0,
            tx: 0.02,
            ty: -0.03,
            tz: 0.05,
            g: 9.81,
        }
    }

    /// `(name, value)` pairs with the model's parameter names.
    pub fn named(&self) -> [(&'static str, f64); 24] {
        [
            ("mh", self.mh),
            ("zh", self.zh),
            ("Jhx", self.jhx),
            ("Jhy", self.jhy),
            ("Jhz", self.jhz),
            ("r0", self.r0),
            ("L", self.l),
            ("rho", self.rho),
            ("EIy", self.eiy),
            ("EIz", self.eiz),
            ("mt", self.mt),
            ("cx", self.cx),
            ("cy", self.cy),
            ("cz", self.cz),
            ("Jtx", self.jtx),
            ("Jty", self.jty),
            ("Jtz", self.jtz),
            ("Fx", self.fx),
            ("Fy", self.fy),
            ("Fz", self.fz),
            ("Tx", self.tx),
            ("Ty", self.ty),
            ("Tz", self.tz),
            ("g", self.g),
        ]
    }
}

// ---------------------------------------------------------------------------
// The beam's constants
// ---------------------------------------------------------------------------

/// The parameter-only precomputation of the model.
pub struct Model {
    p: Params,
    shapes: [Shape; MODES],
    nodes: Vec<Node>,
    tip: Station,
    load: Station,
    /// Modal stiffness of the y modes (`EIy`) and of the z modes (`EIz`).
    ky: [[f64; MODES]; MODES],
    kz: [[f64; MODES]; MODES],
    /// `int_0^l rho phi_i phi_j dx` (self-checks).
    modal_mass: [[f64; MODES]; MODES],
}

#[allow(
    dead_code,
    reason = "reference oracle: not every helper is used by every test"
)]
impl Model {
    pub fn new(p: &Params) -> Model {
        Self::with_rule(p, GL_PANELS, GL_PANELS_B)
    }

    /// With `panels` panels over the beam and `panels_b` over `[0, x]` for `B_ij(x)`.
    pub fn with_rule(p: &Params, panels: usize, panels_b: usize) -> Model {
        let l = p.l;
        let shapes = [Shape::new(1, l), Shape::new(2, l)];
        let base = gauss_legendre(GL_POINTS);
        let station = |x: f64| station(&shapes, x, panels_b, &base);
        let rule = composite_rule(0.0, l, panels, &base);
        let nodes = nodes(&shapes, l, p.rho, panels, panels_b, &base);
        let mut kk = [[0.0; MODES]; MODES];
        let mut modal_mass = [[0.0; MODES]; MODES];
        for &(x, w) in &rule {
            let dd = [shapes[0].ddphi(x), shapes[1].ddphi(x)];
            let ph = [shapes[0].phi(x), shapes[1].phi(x)];
            for i in 0..MODES {
                for j in 0..MODES {
                    kk[i][j] += w * dd[i] * dd[j];
                    modal_mass[i][j] += p.rho * w * ph[i] * ph[j];
                }
            }
        }
        Model {
            p: *p,
            shapes,
            nodes,
            tip: station(l),
            load: station(LOAD_AT * l),
            ky: kk.map(|r| r.map(|v| p.eiy * v)),
            kz: kk.map(|r| r.map(|v| p.eiz * v)),
            modal_mass,
        }
    }
}

// ---------------------------------------------------------------------------
// Kinematics (generic over Scalar, written once)
// ---------------------------------------------------------------------------

type V3<S> = [S; 3];
type M3<S> = [[S; 3]; 3];

fn cst3<S: Scalar>(v: [f64; 3]) -> V3<S> {
    v.map(S::cst)
}
fn add3<S: Scalar>(a: V3<S>, b: V3<S>) -> V3<S> {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}
fn dot3<S: Scalar>(a: V3<S>, b: V3<S>) -> S {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
fn mv<S: Scalar>(m: &M3<S>, v: V3<S>) -> V3<S> {
    std::array::from_fn(|i| m[i][0] * v[0] + m[i][1] * v[1] + m[i][2] * v[2])
}
/// `m^T v`.
fn mtv<S: Scalar>(m: &M3<S>, v: V3<S>) -> V3<S> {
    std::array::from_fn(|i| m[0][i] * v[0] + m[1][i] * v[1] + m[2][i] * v[2])
}
fn mm<S: Scalar>(a: &M3<S>, b: &M3<S>) -> M3<S> {
    std::array::from_fn(|i| {
        std::array::from_fn(|j| a[i][0] * b[0][j] + a[i][1] * b[1][j] + a[i][2] * b[2][j])
    })
}
/// `a^T b`.
fn mtm<S: Scalar>(a: &M3<S>, b: &M3<S>) -> M3<S> {
    std::array::from_fn(|i| {
        std::array::from_fn(|j| a[0][i] * b[0][j] + a[1][i] * b[1][j] + a[2][i] * b[2][j])
    })
}
/// The axial vector of (the antisymmetric part of) `w`.
fn vee<S: Scalar>(w: &M3<S>) -> V3<S> {
    let h = S::cst(0.5);
    [
        h * (w[2][1] - w[1][2]),
        h * (w[0][2] - w[2][0]),
        h * (w[1][0] - w[0][1]),
    ]
}

/// Rotation by `th` about the unit vector `n` (right-handed), by Rodrigues' formula
/// `R = cos I + sin [n]x + (1 - cos) n n^T`: child coordinates to parent coordinates.
fn rot<S: Scalar>(n: [f64; 3], th: S) -> M3<S> {
    let (c, s) = (th.cos(), th.sin());
    let one_c = S::cst(1.0) - c;
    let cross = [[0.0, -n[2], n[1]], [n[2], 0.0, -n[0]], [-n[1], n[0], 0.0]];
    std::array::from_fn(|i| {
        std::array::from_fn(|j| {
            let id = if i == j { c } else { S::cst(0.0) };
            id + s * S::cst(cross[i][j]) + one_c * S::cst(n[i] * n[j])
        })
    })
}

const EX: [f64; 3] = [1.0, 0.0, 0.0];
const EY: [f64; 3] = [0.0, 1.0, 0.0];
const EZ: [f64; 3] = [0.0, 0.0, 1.0];

fn cross_f(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// Material point at a station, in beam coordinates: along x the abscissa shortened by
/// each plane's foreshortening, along y the y modes, along z the z modes.
fn material_point<S: Scalar>(st: &Station, q: &[S]) -> V3<S> {
    let mut along = S::cst(st.x);
    let (mut dy, mut dz) = (S::cst(0.0), S::cst(0.0));
    for i in 0..MODES {
        dy = dy + S::cst(st.phi[i]) * q[UY + i];
        dz = dz + S::cst(st.phi[i]) * q[UZ + i];
        for j in 0..MODES {
            let h = S::cst(0.5 * st.b[i][j]);
            along = along - h * q[UY + i] * q[UY + j] - h * q[UZ + i] * q[UZ + j];
        }
    }
    [along, dy, dz]
}

/// The cross-section's axes at a station (section to beam coordinates): turned by the
/// y plane's slope about `n_1 = x × y`, then by the z plane's slope about `n_2 = x × z`.
fn section<S: Scalar>(st: &Station, q: &[S]) -> M3<S> {
    let (mut t1, mut t2) = (S::cst(0.0), S::cst(0.0));
    for i in 0..MODES {
        t1 = t1 + S::cst(st.dphi[i]) * q[UY + i];
        t2 = t2 + S::cst(st.dphi[i]) * q[UZ + i];
    }
    mm(&rot(cross_f(EX, EY), t1), &rot(cross_f(EX, EZ), t2))
}

/// The frames of the model at `q`, in ground coordinates.
struct Frames<S> {
    /// Hub (and undeformed beam) axes.
    hub: M3<S>,
    /// Beam root (the beam's body frame origin).
    root: V3<S>,
    /// Head frame origin (the tip's material point) and axes.
    head_o: V3<S>,
    head: M3<S>,
}

fn frames<S: Scalar>(md: &Model, q: &[S]) -> Frames<S> {
    let hub = mm(&mm(&rot(EX, q[0]), &rot(EY, q[1])), &rot(EZ, q[2]));
    let root = mv(&hub, cst3([md.p.r0, 0.0, 0.0]));
    let head_o = add3(root, mv(&hub, material_point(&md.tip, q)));
    let head = mm(&mm(&hub, &section(&md.tip, q)), &rot(EX, q[PH]));
    Frames {
        hub,
        root,
        head_o,
        head,
    }
}

/// A material point of the beam in ground coordinates.
fn beam_point<S: Scalar>(f: &Frames<S>, st: &Station, q: &[S]) -> V3<S> {
    add3(f.root, mv(&f.hub, material_point(st, q)))
}

/// Hub and head centres of mass in ground coordinates.
fn centres<S: Scalar>(md: &Model, f: &Frames<S>) -> [V3<S>; 2] {
    let p = &md.p;
    [
        mv(&f.hub, cst3([0.0, 0.0, p.zh])),
        add3(f.head_o, mv(&f.head, cst3([p.cx, p.cy, p.cz]))),
    ]
}

/// Points `[tip, thruster, head]` (the model's `points`).
fn points<S: Scalar>(md: &Model, q: &[S]) -> [V3<S>; 3] {
    let f = frames(md, q);
    let p = &md.p;
    [
        beam_point(&f, &md.tip, q),
        beam_point(&f, &md.load, q),
        add3(f.head_o, mv(&f.head, cst3([p.cx, p.cy, p.cz]))),
    ]
}

fn vel<S: Scalar>(r: V3<Dual<S>>) -> V3<S> {
    r.map(|x| x.d)
}
fn speed2<S: Scalar>(r: V3<Dual<S>>) -> S {
    let v = vel(r);
    dot3(v, v)
}
/// Angular velocity in body axes, `vee(R^T R')`, of a rotation at `q + eps q'`.
fn body_rate<S: Scalar>(r: &M3<Dual<S>>) -> V3<S> {
    let rv = r.map(|row| row.map(|x| x.v));
    let rd = r.map(|row| row.map(|x| x.d));
    vee(&mtm(&rv, &rd))
}
/// `(1/2) w . diag(j) w`.
fn rot_energy<S: Scalar>(w: V3<S>, j: [f64; 3]) -> S {
    S::cst(0.5)
        * (S::cst(j[0]) * w[0] * w[0] + S::cst(j[1]) * w[1] * w[1] + S::cst(j[2]) * w[2] * w[2])
}

/// Kinetic energy `T(q, q')`.
fn kinetic<S: Scalar>(md: &Model, q: &[S], qd: &[S]) -> S {
    let p = &md.p;
    let ql: Vec<Dual<S>> = q.iter().zip(qd).map(|(&a, &b)| Dual::new(a, b)).collect();
    let f = frames(md, &ql);
    let [ch, ct] = centres(md, &f);
    let half = S::cst(0.5);
    // Hub.
    let mut t =
        half * S::cst(p.mh) * speed2(ch) + rot_energy(body_rate(&f.hub), [p.jhx, p.jhy, p.jhz]);
    // Beam: translation of the material points.
    let mut tb = S::cst(0.0);
    for nd in &md.nodes {
        tb = tb + S::cst(nd.dm) * speed2(beam_point(&f, &nd.st, &ql));
    }
    t = t + half * tb;
    // Head.
    t + half * S::cst(p.mt) * speed2(ct) + rot_energy(body_rate(&f.head), [p.jtx, p.jty, p.jtz])
}

/// Gravitational potential energy `g (mh z_hub + int rho z dx + mt z_head)`.
fn gravity_energy<S: Scalar>(md: &Model, q: &[S]) -> S {
    let p = &md.p;
    let f = frames(md, q);
    let [ch, ct] = centres(md, &f);
    let mut zb = S::cst(0.0);
    for nd in &md.nodes {
        zb = zb + S::cst(nd.dm) * beam_point(&f, &nd.st, q)[2];
    }
    S::cst(p.g) * (S::cst(p.mh) * ch[2] + zb + S::cst(p.mt) * ct[2])
}

/// Strain energy `(1/2) u^T K u` of both planes.
fn strain_energy<S: Scalar>(md: &Model, q: &[S]) -> S {
    let mut v = S::cst(0.0);
    for i in 0..MODES {
        for j in 0..MODES {
            v = v
                + S::cst(0.5 * md.ky[i][j]) * q[UY + i] * q[UY + j]
                + S::cst(0.5 * md.kz[i][j]) * q[UZ + i] * q[UZ + j];
        }
    }
    v
}

fn potential<S: Scalar>(md: &Model, q: &[S]) -> S {
    gravity_energy(md, q) + strain_energy(md, q)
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
fn seeded(q: &[f64; NQ], dir: &[f64; NQ]) -> Vec<D1> {
    (0..NQ).map(|k| d1(q[k], dir[k])).collect()
}
fn unit(i: usize) -> [f64; NQ] {
    std::array::from_fn(|k| delta(i, k))
}

#[allow(
    dead_code,
    reason = "reference oracle: not every helper is used by every test"
)]
impl Model {
    /// Mass matrix `d2T/dq'dq'`.
    pub fn mass_matrix(&self, q: &[f64; NQ]) -> [[f64; NQ]; NQ] {
        let qc: Vec<D2> = q.iter().map(|&x| d2(x, 0.0, 0.0)).collect();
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

    /// The velocity terms `-(d2T/dq'dq) q' + dT/dq` of the forcing.
    pub fn inertial_forcing(&self, q: &[f64; NQ], qd: &[f64; NQ]) -> [f64; NQ] {
        std::array::from_fn(|i| {
            let qv: Vec<D2> = (0..NQ).map(|k| d2(q[k], 0.0, qd[k])).collect();
            let qdv: Vec<D2> = (0..NQ).map(|k| d2(qd[k], delta(i, k), 0.0)).collect();
            let mixed = kinetic(self, &qv, &qdv).d.d;
            let qdc: Vec<D1> = qd.iter().map(|&x| d1(x, 0.0)).collect();
            let dtdq = kinetic(self, &seeded(q, &unit(i)), &qdc).d;
            dtdq - mixed
        })
    }

    /// `-dV_g/dq`: the generalized forces of gravity.
    pub fn gravity_forces(&self, q: &[f64; NQ]) -> [f64; NQ] {
        std::array::from_fn(|i| -gravity_energy(self, &seeded(q, &unit(i))).d)
    }

    /// `-dV_s/dq = -K u`: the modal stiffness forces.
    pub fn spring_forces(&self, q: &[f64; NQ]) -> [f64; NQ] {
        std::array::from_fn(|i| -strain_energy(self, &seeded(q, &unit(i))).d)
    }

    /// Generalized forces of the section load:
    /// `Q_r = F . (S^T dr_P/dq_r) + T . vee(S^T dS/dq_r)`.
    pub fn load_forces(&self, q: &[f64; NQ]) -> [f64; NQ] {
        let p = &self.p;
        let (force, torque) = ([p.fx, p.fy, p.fz], [p.tx, p.ty, p.tz]);
        std::array::from_fn(|r| {
            let qq = seeded(q, &unit(r));
            let f = frames(self, &qq);
            let rp = beam_point(&f, &self.load, &qq);
            let s = mm(&f.hub, &section(&self.load, &qq));
            let sv = s.map(|row| row.map(|x| x.v));
            let dp = mtv(&sv, vel(rp));
            let dw = body_rate(&s);
            dot3(force, dp) + dot3(torque, dw)
        })
    }

    /// Right-hand side of `M q'' = forcing`.
    pub fn forcing(&self, q: &[f64; NQ], qd: &[f64; NQ]) -> [f64; NQ] {
        let (a, b, c, d) = (
            self.load_forces(q),
            self.gravity_forces(q),
            self.spring_forces(q),
            self.inertial_forcing(q, qd),
        );
        std::array::from_fn(|i| a[i] + b[i] + c[i] + d[i])
    }

    /// Accelerations `q''`.
    pub fn qdd(&self, q: &[f64; NQ], qd: &[f64; NQ]) -> [f64; NQ] {
        let m = self.mass_matrix(q);
        let f = self.forcing(q, qd);
        let m = DMatrix::from_fn(NQ, NQ, |i, j| m[i][j]);
        let f = DVector::from_column_slice(&f);
        let x = m
            .cholesky()
            .expect("mass matrix not positive definite")
            .solve(&f);
        std::array::from_fn(|i| x[i])
    }

    pub fn kinetic_energy(&self, q: &[f64; NQ], qd: &[f64; NQ]) -> f64 {
        kinetic(self, q, qd)
    }

    /// Gravity plus strain.
    pub fn potential_energy(&self, q: &[f64; NQ]) -> f64 {
        potential(self, q)
    }

    /// A scale of the potential energy for relative comparisons: the sum of the
    /// magnitudes of its parts (hub, each beam node, head, strain), so a total that
    /// happens to cancel near zero is not compared relative to nothing.
    pub fn potential_scale(&self, q: &[f64; NQ]) -> f64 {
        let p = &self.p;
        let f = frames(self, q);
        let [ch, ct] = centres(self, &f);
        let mut s = p.g * (p.mh * ch[2].abs() + p.mt * ct[2].abs());
        for nd in &self.nodes {
            s += p.g * nd.dm * beam_point(&f, &nd.st, q)[2].abs();
        }
        s + strain_energy(self, q)
    }

    /// Positions `[tip, thruster, head]` in ground coordinates.
    pub fn point_positions(&self, q: &[f64; NQ]) -> [[f64; 3]; 3] {
        points(self, q)
    }

    /// Velocities of the points.
    pub fn point_velocities(&self, q: &[f64; NQ], qd: &[f64; NQ]) -> [[f64; 3]; 3] {
        points(self, &seeded(q, qd)).map(vel)
    }

    /// Axes of `[hub, beam, head]` (body to ground).
    pub fn body_rotations(&self, q: &[f64; NQ]) -> [[[f64; 3]; 3]; 3] {
        let f = frames(self, q);
        [f.hub, f.hub, f.head]
    }

    /// Angular velocities of `[hub, beam, head]` in ground coordinates, `R vee(R^T R')`.
    pub fn body_angular_velocities(&self, q: &[f64; NQ], qd: &[f64; NQ]) -> [[f64; 3]; 3] {
        let f = frames(self, &seeded(q, qd));
        let w = |r: &M3<D1>| mv(&r.map(|row| row.map(|x| x.v)), body_rate(r));
        [w(&f.hub), w(&f.hub), w(&f.head)]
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
        qdd: f64,
        t: f64,
        v: f64,
        points: f64,
        velocities: f64,
        rotations: f64,
        angular_velocities: f64,
    }

    impl Worst {
        fn all(&self) -> [f64; 9] {
            [
                self.m,
                self.f,
                self.qdd,
                self.t,
                self.v,
                self.points,
                self.velocities,
                self.rotations,
                self.angular_velocities,
            ]
        }
        fn all_below(&self, tol: f64) -> bool {
            self.all().iter().all(|&e| e < tol)
        }
    }

    /// Case 0: the defaults; 1: no gravity, strong loads (the load's generalized forces
    /// dominate `f`); 2: no load, heavy head; 3: soft beam, stiff plane the other way
    /// round (`EIz > EIy`); then every value scaled by a factor in [0.6, 1.5] (the load
    /// components and offsets also change sign at random).
    fn params_case(rng: &mut Rng, case: usize) -> Params {
        let d = Params::defaults();
        match case {
            0 => d,
            1 => Params {
                g: 0.0,
                fx: 3.0,
                fy: -4.0,
                fz: 5.0,
                tx: 1.5,
                ty: 2.0,
                tz: -2.5,
                ..d
            },
            2 => Params {
                fx: 0.0,
                fy: 0.0,
                fz: 0.0,
                tx: 0.0,
                ty: 0.0,
                tz: 0.0,
                mt: 2.0,
                jtx: 0.01,
                jty: 0.02,
                jtz: 0.015,
                cx: 0.1,
                ..d
            },
            3 => Params {
                eiy: 8.0,
                eiz: 40.0,
                l: 1.6,
                r0: 0.25,
                ..d
            },
            _ => {
                let mut f = || rng.uniform(0.6, 1.5);
                let mut p = Params {
                    mh: d.mh * f(),
                    zh: d.zh * f(),
                    jhx: d.jhx * f(),
                    jhy: d.jhy * f(),
                    jhz: d.jhz * f(),
                    r0: d.r0 * f(),
                    l: d.l * f(),
                    rho: d.rho * f(),
                    eiy: d.eiy * f(),
                    eiz: d.eiz * f(),
                    mt: d.mt * f(),
                    cx: d.cx * f(),
                    cy: d.cy * f(),
                    cz: d.cz * f(),
                    jtx: d.jtx * f(),
                    jty: d.jty * f(),
                    jtz: d.jtz * f(),
                    fx: d.fx * f(),
                    fy: d.fy * f(),
                    fz: d.fz * f(),
                    tx: d.tx * f(),
                    ty: d.ty * f(),
                    tz: d.tz * f(),
                    g: d.g * f(),
                };
                let mut sign = || {
                    if rng.uniform(0.0, 1.0) < 0.5 {
                        -1.0
                    } else {
                        1.0
                    }
                };
                for v in [
                    &mut p.zh, &mut p.cx, &mut p.cy, &mut p.cz, &mut p.fx, &mut p.fy, &mut p.fz,
                    &mut p.tx, &mut p.ty, &mut p.tz,
                ] {
                    *v *= sign();
                }
                p
            }
        }
    }

    /// Angles in [-pi, pi] with `|cos b| >= 0.2` (away from the gimbal's singularity at
    /// `b = ±pi/2`), modal coordinates up to 0.05 L, rates in [-1, 1] (angles) and
    /// [-L, L] per second (modes).
    fn state(rng: &mut Rng, p: &Params) -> ([f64; NQ], [f64; NQ]) {
        let pi = std::f64::consts::PI;
        let a = 0.05 * p.l;
        let b = loop {
            let b = rng.uniform(-pi, pi);
            if b.cos().abs() >= 0.2 {
                break b;
            }
        };
        let q = [
            rng.uniform(-pi, pi),
            b,
            rng.uniform(-pi, pi),
            rng.uniform(-pi, pi),
            rng.uniform(-a, a),
            rng.uniform(-a, a),
            rng.uniform(-a, a),
            rng.uniform(-a, a),
        ];
        let qd = std::array::from_fn(|k| {
            let s = if k < UY { 1.0 } else { p.l };
            rng.uniform(-s, s)
        });
        (q, qd)
    }

    /// The values a solver gives at one state.
    struct Eval {
        m: Vec<f64>,
        f: Vec<f64>,
        qdd: Vec<f64>,
        t: f64,
        v: f64,
        points: Vec<f64>,
        velocities: Vec<f64>,
        rotations: Vec<f64>,
        angular_velocities: Vec<f64>,
    }

    impl Eval {
        fn new() -> Eval {
            Eval {
                m: vec![0.0; NQ * NQ],
                f: vec![0.0; NQ],
                qdd: vec![0.0; NQ],
                t: 0.0,
                v: 0.0,
                points: Vec::new(),
                velocities: Vec::new(),
                rotations: Vec::new(),
                angular_velocities: Vec::new(),
            }
        }
    }

    fn compare(w: &mut Worst, md: &Model, q: &[f64; NQ], qd: &[f64; NQ], e: &Eval) {
        let m = md.mass_matrix(q);
        let f = md.forcing(q, qd);
        let t = md.kinetic_energy(q, qd);
        let v = md.potential_energy(q);
        w.m = w.m.max(rel_diff(&e.m, m.as_flattened()));
        w.f = w.f.max(rel_diff(&e.f, &f));
        w.qdd = w.qdd.max(rel_diff(&e.qdd, &md.qdd(q, qd)));
        w.t = w.t.max((e.t - t).abs() / t);
        w.v = w.v.max((e.v - v).abs() / md.potential_scale(q));
        w.points = w
            .points
            .max(rel_diff(&e.points, md.point_positions(q).as_flattened()));
        w.velocities = w.velocities.max(rel_diff(
            &e.velocities,
            md.point_velocities(q, qd).as_flattened(),
        ));
        w.rotations = w.rotations.max(rel_diff(
            &e.rotations,
            md.body_rotations(q).as_flattened().as_flattened(),
        ));
        w.angular_velocities = w.angular_velocities.max(rel_diff(
            &e.angular_velocities,
            md.body_angular_velocities(q, qd).as_flattened(),
        ));
    }

    const CASES: usize = 24;
    const STATES: usize = 3;

    #[test]
    fn shapes_and_modal_constants() {
        assert!((cantilever_root(1) - 1.875_104_068_711_961_1).abs() < 1e-15);
        assert!((cantilever_root(2) - 4.694_091_132_974_174).abs() < 4e-15);
        let p = Params::defaults();
        let md = Model::new(&p);
        for (k, s) in md.shapes.iter().enumerate() {
            let r0 = s.raw(0.0);
            assert!(
                r0[0].abs() < 1e-15 && r0[1].abs() < 1e-14,
                "{k}: root {r0:?}"
            );
            assert!(s.raw(1.0)[2].abs() < 1e-12, "{k}: tip moment");
            assert!((s.phi(p.l) - 1.0).abs() < 1e-15);
            for i in 0..=50 {
                let xi = i as f64 / 50.0;
                let (a, b) = (s.raw(xi), s.raw_direct(xi));
                for d in 0..3 {
                    assert!((a[d] - b[d]).abs() < 2e-14 * s.b.powi(d as i32));
                }
            }
            // Modal mass rho l / 4, K_kk = b^4 EI / (4 l^3) in each plane.
            let m = p.rho * p.l / 4.0;
            assert!((md.modal_mass[k][k] - m).abs() < 1e-14 * m);
            for (kk, ei) in [(&md.ky, p.eiy), (&md.kz, p.eiz)] {
                let want = s.b.powi(4) * ei / p.l.powi(3) / 4.0;
                assert!(
                    (kk[k][k] - want).abs() < 1e-12 * want,
                    "{} vs {want}",
                    kk[k][k]
                );
            }
        }
        assert!(md.modal_mass[0][1].abs() < 1e-14 * md.modal_mass[0][0]);
        assert!(md.ky[0][1].abs() < 1e-12 * md.ky[1][1]);
        // B_ij(L) of the nested Gauss-Legendre rule against composite Simpson on 2000
        // panels of the closed-form slopes.
        let n = 2000;
        let h = p.l / n as f64;
        let mut simpson = [[0.0; MODES]; MODES];
        for k in 0..=n {
            let x = k as f64 * h;
            let w = if k == 0 || k == n {
                1.0
            } else if k % 2 == 1 {
                4.0
            } else {
                2.0
            };
            let d = [md.shapes[0].dphi(x), md.shapes[1].dphi(x)];
            for i in 0..MODES {
                for j in 0..MODES {
                    simpson[i][j] += w * h / 3.0 * d[i] * d[j];
                }
            }
        }
        for (i, row) in simpson.iter().enumerate() {
            for (j, &want) in row.iter().enumerate() {
                let got = md.tip.b[i][j];
                assert!(
                    (got - want).abs() < 1e-11 * want.abs(),
                    "B{i}{j}: {got} vs {want}"
                );
            }
        }
    }

    /// The section's axes are `Rz(theta_1) Ry(-theta_2)` (the docs' form for a beam along
    /// x bending along [y, z]), and the head's frame turns with them.
    #[test]
    fn section_turns_as_documented() {
        let mut rng = Rng::new(0x5b01);
        let p = Params::defaults();
        let md = Model::new(&p);
        for _ in 0..20 {
            let a = 0.05 * p.l;
            let q: [f64; NQ] =
                std::array::from_fn(|k| if k < UY { 0.0 } else { rng.uniform(-a, a) });
            let st = &md.tip;
            let t1 = st.dphi[0] * q[UY] + st.dphi[1] * q[UY + 1];
            let t2 = st.dphi[0] * q[UZ] + st.dphi[1] * q[UZ + 1];
            let got = section(st, &q);
            let (c1, s1, c2, s2) = (t1.cos(), t1.sin(), t2.cos(), t2.sin());
            let rz = [[c1, -s1, 0.0], [s1, c1, 0.0], [0.0, 0.0, 1.0]];
            // Ry(-t2) = [[cos, 0, -sin], [0, 1, 0], [sin, 0, cos]] with sin = sin t2.
            let ry = [[c2, 0.0, -s2], [0.0, 1.0, 0.0], [s2, 0.0, c2]];
            let want = mm(&rz, &ry);
            assert!(rel_diff(got.as_flattened(), want.as_flattened()) < 1e-15);
            // The section's x axis leans towards +y by t1 and towards +z by t2.
            assert!((got[1][0] - s1 * c2).abs() < 1e-15 && (got[2][0] - s2).abs() < 1e-15);
            // The head's axes at ph = 0 and zero gimbal angles are the tip section's.
            let f = frames(&md, &q);
            assert!(rel_diff(f.head.as_flattened(), want.as_flattened()) < 1e-15);
        }
    }

    /// The quadrature is converged: twice the panels give the same M and f to rounding.
    #[test]
    fn quadrature_converged() {
        let mut rng = Rng::new(0x5b02);
        let p = params_case(&mut rng, 5);
        let (a, b) = (Model::new(&p), Model::with_rule(&p, 8, 4));
        for _ in 0..5 {
            let (q, qd) = state(&mut rng, &p);
            let (ma, mb) = (a.mass_matrix(&q), b.mass_matrix(&q));
            assert!(rel_diff(ma.as_flattened(), mb.as_flattened()) < 1e-14);
            let (fa, fb) = (a.forcing(&q, &qd), b.forcing(&q, &qd));
            assert!(rel_diff(&fa, &fb) < 1e-13, "{fa:?} vs {fb:?}");
            let (va, vb) = (a.potential_energy(&q), b.potential_energy(&q));
            assert!((va - vb).abs() < 1e-13 * a.potential_scale(&q));
        }
    }

    /// `dT/dt + dV/dt` equals the load's power `Q_load . q'` (`M q'' = f` and `E = T + V`
    /// are computed independently, so this checks the Lagrange assembly, gravity and
    /// strain), and the load's power is also `F . v_P + T . w_section` from the section
    /// frame's motion along `q'`.
    #[test]
    fn power_balance() {
        let mut rng = Rng::new(0x5b03);
        for case in [0, 1, 2, 6, 7] {
            let p = params_case(&mut rng, case);
            let md = Model::new(&p);
            for _ in 0..4 {
                let (q, qd) = state(&mut rng, &p);
                let a = md.qdd(&q, &qd);
                let qv = seeded(&q, &qd);
                let qdv: Vec<D1> = (0..NQ).map(|k| d1(qd[k], a[k])).collect();
                let dt = kinetic(&md, &qv, &qdv).d;
                let dv = potential(&md, &qv).d;
                let ql = md.load_forces(&q);
                let power: f64 = (0..NQ).map(|k| ql[k] * qd[k]).sum();
                // The same power from the motion of the section along q'.
                let f = frames(&md, &qv);
                let s = mm(&f.hub, &section(&md.load, &qv));
                let sv = s.map(|row| row.map(|x| x.v));
                let vp = mtv(&sv, vel(beam_point(&f, &md.load, &qv)));
                let ws = body_rate(&s);
                let power2 = dot3([p.fx, p.fy, p.fz], vp) + dot3([p.tx, p.ty, p.tz], ws);
                let scale = power.abs() + dt.abs() + dv.abs();
                assert!(
                    (dt + dv - power).abs() < 1e-11 * scale,
                    "case {case}: {dt} + {dv} vs {power}"
                );
                assert!(
                    (power - power2).abs() < 1e-13 * scale,
                    "{power} vs {power2}"
                );
            }
        }
    }

    /// Which solver a comparison runs.
    #[derive(Clone, Copy)]
    enum Solver {
        Generated,
        Generic,
    }

    /// Compares a solver with the oracle over `CASES` parameter sets and `STATES` states
    /// each; `centred` puts the head's centre of mass at its frame origin (`cx = cy = cz
    /// = 0`). Returns the worst differences and the entries `(row, column)` of `M` that
    /// differed by more than `TOL` (relative to the largest entry) at least once.
    fn run(solver: Solver, centred: bool, seed: u64) -> (Worst, Vec<(usize, usize)>) {
        let gm = kanegen_models::find("spatial_beam").unwrap();
        let spec = kanegen_frontend::model::load(gm.source(), gm.origin()).unwrap();
        let mut rng = Rng::new(seed);
        let mut w = Worst::default();
        let mut bad = Vec::new();
        for case in 0..CASES {
            let mut p = params_case(&mut rng, case);
            if centred {
                (p.cx, p.cy, p.cz) = (0.0, 0.0, 0.0);
            }
            let md = Model::new(&p);
            let pv = params_with(gm, &p.named());
            let bound = gm.bind(&pv);
            let mut generic = GenericModel::new(&spec, &pv).unwrap();
            for _ in 0..STATES {
                let (q, qd) = state(&mut rng, &p);
                let mut e = Eval::new();
                let mut pts = [[0.0; 3]; 3];
                let mut rots = [[[0.0; 3]; 3]; 3];
                match solver {
                    Solver::Generated => {
                        let b = &bound;
                        e.t = b.kinetic_energy(&q, &qd);
                        e.v = b.potential_energy(&q);
                        b.mass_matrix(&q, &mut e.m);
                        b.forcing(0.0, &q, &qd, &[], &mut e.f);
                        b.qdd(0.0, &q, &qd, &[], &mut e.qdd);
                        b.point_positions(&q, &mut pts);
                        e.points = pts.as_flattened().to_vec();
                        b.point_velocities(&q, &qd, &mut pts);
                        e.velocities = pts.as_flattened().to_vec();
                        b.body_angular_velocities(&q, &qd, &mut pts);
                        e.angular_velocities = pts.as_flattened().to_vec();
                        b.body_rotations(&q, &mut rots);
                    }
                    Solver::Generic => {
                        let g = &mut generic;
                        e.t = g.kinetic_energy(&q, &qd);
                        e.v = g.potential_energy(&q);
                        g.mass_matrix_and_forcing(0.0, &q, &qd, &[], &mut e.m, &mut e.f);
                        g.qdd(0.0, &q, &qd, &[], &mut e.qdd);
                        g.point_positions(&q, &mut pts);
                        e.points = pts.as_flattened().to_vec();
                        g.point_velocities(&q, &qd, &mut pts);
                        e.velocities = pts.as_flattened().to_vec();
                        g.body_angular_velocities(&q, &qd, &mut pts);
                        e.angular_velocities = pts.as_flattened().to_vec();
                        g.body_rotations(&q, &mut rots);
                    }
                }
                e.rotations = rots.as_flattened().as_flattened().to_vec();
                compare(&mut w, &md, &q, &qd, &e);
                let m = md.mass_matrix(&q);
                let scale = m.as_flattened().iter().fold(0.0f64, |a, b| a.max(b.abs()));
                for (r, row) in m.iter().enumerate() {
                    for (c, &x) in row.iter().enumerate() {
                        if (e.m[r * NQ + c] - x).abs() > TOL * scale && !bad.contains(&(r, c)) {
                            bad.push((r, c));
                        }
                    }
                }
            }
        }
        bad.sort();
        (w, bad)
    }

    fn check_names() {
        let gm = kanegen_models::find("spatial_beam").unwrap();
        assert_eq!(
            gm.coordinates(),
            ["a", "b", "c", "ph", "u1", "u2", "u3", "u4"],
            "coordinate order"
        );
        assert_eq!(gm.points(), ["tip", "thruster", "head"]);
        assert_eq!(gm.bodies(), ["hub", "beam", "head"]);
        assert!(gm.inputs().is_empty());
    }

    /// The generated model against the oracle, everything, the head's centre of mass off
    /// its frame origin.
    #[test]
    fn generated_code_matches_lagrange_reference() {
        check_names();
        let (w, bad) = run(Solver::Generated, false, 0x5b07);
        println!(
            "spatial_beam, generated code vs Lagrange reference: worst {w:?}, M entries off: {bad:?}"
        );
        assert!(
            w.all_below(TOL),
            "worst relative differences: {w:?}; entries of M that differ: {bad:?}"
        );
    }

    /// The generic solver against the oracle, everything, the head's centre of mass off its
    /// frame origin.
    #[test]
    fn generic_solver_matches_lagrange_reference() {
        let (w, bad) = run(Solver::Generic, false, 0x5b08);
        println!(
            "spatial_beam, generic solver vs Lagrange reference: worst {w:?}, M entries off: {bad:?}"
        );
        assert!(
            w.all_below(TOL),
            "worst relative differences: {w:?}; entries of M that differ: {bad:?}"
        );
    }

    /// The generated model against the oracle with the head's centre of mass at its
    /// frame origin (`cx = cy = cz = 0`).
    #[test]
    fn generated_code_matches_lagrange_reference_head_centred() {
        check_names();
        let (w, bad) = run(Solver::Generated, true, 0x5b09);
        println!("spatial_beam (head centred), generated code vs Lagrange reference: worst {w:?}");
        assert!(
            w.all_below(TOL) && bad.is_empty(),
            "worst relative differences: {w:?}, {bad:?}"
        );
    }

    /// The generic solver against the oracle with the head's centre of mass at its frame
    /// origin.
    #[test]
    fn generic_solver_matches_lagrange_reference_head_centred() {
        let (w, bad) = run(Solver::Generic, true, 0x5b0a);
        println!("spatial_beam (head centred), generic solver vs Lagrange reference: worst {w:?}");
        assert!(
            w.all_below(TOL) && bad.is_empty(),
            "worst relative differences: {w:?}, {bad:?}"
        );
    }
}
