//! The validated model: typed ids, every value an expression in one [`ExprArena`], the
//! kinematic tree flattened into elementary frames (one per joint motion), parents
//! before children.
//!
//! A model is built in passes over the file, each in the module named after what it
//! reads or computes: `params` (parameters, inputs, locked coordinates), `bodies`,
//! `joints` (the joint specs and their motions), `coords` (the generalized coordinates),
//! `flex` with `beams`, `absorbers` and `points` (what moves relative to its body
//! frame), `tree` (the joints lowered into frames), `forces`; `builder` holds the state
//! they share and `constants` the registry of derived (bind-time) constants.

mod absorbers;
mod beams;
mod bodies;
mod builder;
mod constants;
mod constraints;
mod coords;
mod flex;
mod forces;
mod joints;
mod params;
mod points;
mod tree;
mod visuals;

pub use constants::{Constants, Derived};

use crate::diagnostics::{ModelError, ModelErrors, Span, stem};
use crate::geometry::{Mat3, Vec3};
use crate::shapes::Shapes;
use crate::symbolic::{Expr, ExprArena, Symbol};
use crate::yaml::{self, Yaml};

use builder::Builder;

/// Index of a body; 0 is the ground (inertial frame `N`).
pub type BodyId = usize;
/// Index of an elementary frame; 0 is the ground frame.
pub type FrameId = usize;

/// A named parameter with its default value.
#[derive(Clone, Debug)]
pub struct Param {
    /// Name.
    pub name: String,
    /// Default value.
    pub default: f64,
    /// Symbol.
    pub sym: Symbol,
}

/// A generalized coordinate `q_i`. When its rate `q̇_i` is a generalized speed (the
/// default), `u` and `a` are that speed's symbols and `speed` its index; a coordinate of
/// a joint with speeds of its own (body angular velocities, a quaternion) has no speed
/// of its own: its rate comes from the kinematic equations ([`ModelSpec::kinematics`]),
/// and `u`, `a` are placeholder symbols no equation contains.
#[derive(Clone, Debug)]
pub struct Coord {
    /// Name.
    pub name: String,
    /// Symbol of the coordinate.
    pub q: Symbol,
    /// Symbol of its rate.
    pub u: Symbol,
    /// Symbol of its acceleration `q̈_i`.
    pub a: Symbol,
    /// The index of the speed that is this coordinate's rate, if one is.
    pub speed: Option<usize>,
}

/// A generalized speed `u_r`: the rate of a coordinate, or a component of a joint's
/// relative angular velocity in its child frame.
#[derive(Clone, Debug)]
pub struct Speed {
    /// Name (a rate is named as its coordinate).
    pub name: String,
    /// Symbol of the speed.
    pub u: Symbol,
    /// Symbol of its rate `u̇_r`.
    pub a: Symbol,
    /// The coordinate it is the rate of, if it is one.
    pub coord: Option<usize>,
}

/// How a frame turns relative to its parent when a joint's rotation has speeds of its
/// own: `rot = fixed_rot · R(q)` with `R` of three body-fixed X-Y-Z angles or of a unit
/// quaternion `(e0, e1, e2, e3)`, and the relative angular velocity `(u_a, u_b, u_c)` in
/// the frame's own coordinates.
#[derive(Clone, Debug)]
pub struct Spin {
    /// The indices of the three speeds (angular velocity along x, y, z of the frame).
    pub speeds: [usize; 3],
    /// The coordinates of the rotation: three angles, or the quaternion's four.
    pub coords: Vec<usize>,
    /// Whether the coordinates are a unit quaternion.
    pub quaternion: bool,
    /// For a free joint with body velocities as speeds: the coordinates `(x, y, z)` of
    /// its origin's offset (in the parent frame after the fixed rotation) and the speeds
    /// `(v_x, v_y, v_z)` of that origin's velocity in the frame's own coordinates.
    pub lin: Option<([usize; 3], [usize; 3])>,
}

/// A rigid body: mass, centre of mass and central inertia in its own frame.
#[derive(Clone, Debug)]
pub struct Body {
    /// Name.
    pub name: String,
    /// Mass.
    pub mass: Expr,
    /// Centre of mass in the body frame.
    pub com: Vec3,
    /// Inertia tensor about the centre of mass, body-frame axes.
    pub inertia: Mat3,
    /// The body's frame.
    pub frame: FrameId,
    /// How the 3-D view draws it, as written (`visual:`); `None`: the view's default.
    pub visual: Option<Visual>,
}

/// A body's `visual:`: what the 3-D view draws for it. Every field is optional; the
/// view's defaults fill in the rest (a box of the body's inertia, a beam's centre line).
#[derive(Clone, Debug, Default)]
pub struct Visual {
    /// The shape (`None`: the default for the body).
    pub shape: Option<VisualShape>,
    /// Sizes (parameters): a box's three edge lengths along the body axes; a cylinder's
    /// radius and length; a sphere's radius; a beam's radius.
    pub size: Vec<Expr>,
    /// Centre of the shape in the body frame (default: the centre of mass).
    pub at: Option<Vec3>,
    /// A cylinder's axis (a body axis; default `x`).
    pub axis: Option<usize>,
    /// Colour (red, green, blue).
    pub colour: Option<[u8; 3]>,
}

/// A shape the 3-D view draws.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum VisualShape {
    /// A box.
    Box,
    /// A circular cylinder.
    Cylinder,
    /// A sphere.
    Sphere,
    /// Nothing (the body is not drawn; its joints and points still are).
    None,
}

impl VisualShape {
    /// The name as written in a model file.
    pub fn name(self) -> &'static str {
        match self {
            VisualShape::Box => "box",
            VisualShape::Cylinder => "cylinder",
            VisualShape::Sphere => "sphere",
            VisualShape::None => "none",
        }
    }
}

/// Kind of a joint degree of freedom.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DofKind {
    /// Rotation about `axis` (in child coordinates, equal to parent coordinates).
    Rotation,
    /// Translation along `axis` (in parent coordinates).
    Translation,
}

/// The degree of freedom of an elementary frame.
#[derive(Clone, Debug)]
pub struct Dof {
    /// Coordinate index.
    pub coord: usize,
    /// The index of its speed (the coordinate's rate).
    pub speed: usize,
    /// Rotation or translation.
    pub kind: DofKind,
    /// Unit axis (constant).
    pub axis: [f64; 3],
}

/// An elementary frame: `origin = parent origin + trans` (parent coordinates),
/// `R_parent←frame = rot`.
#[derive(Clone, Debug)]
pub struct Frame {
    /// Parent frame.
    pub parent: FrameId,
    /// Rotation from this frame's coordinates to the parent's.
    pub rot: Mat3,
    /// Offset of this frame's origin from the parent's, in parent coordinates.
    pub trans: Vec3,
    /// Its degree of freedom, if any.
    pub dof: Option<Dof>,
    /// The parameter-only part of `rot`: `rot = fixed_rot · R(axis, q)` for a rotation DOF,
    /// `rot = fixed_rot` otherwise.
    pub fixed_rot: Mat3,
    /// The parameter-only part of `trans`: `trans = fixed_trans + axis · q` for a
    /// translation DOF, `trans = fixed_trans` otherwise.
    pub fixed_trans: Vec3,
    /// The body whose frame this is, if any.
    pub body: Option<BodyId>,
    /// The joint that created it (`None` for the ground).
    pub joint: Option<usize>,
    /// For the first frame of a joint mounted on a beam: the material point it follows
    /// (then `trans` is that point's position `ρ(x, u)` and `rot` the turn of its
    /// cross-section, both functions of the beam's modal coordinates).
    pub mount: Option<Mount>,
    /// A rotation with speeds of its own (body angular velocities), for the rotation of
    /// a gimbal or free joint with `speeds: body` or a quaternion.
    pub spin: Option<Spin>,
}

/// How the first frame of a joint on a beam follows the beam's material point at `x`:
/// its origin is at the point, `ρ(x, u)` (deflection and foreshortening), and it turns
/// about the beam's normal by the slope there, `rot = R(e_normal, angle)`.
#[derive(Clone, Debug)]
pub struct Mount {
    /// Index of the beam in `ModelSpec::beams`.
    pub beam: usize,
    /// The abscissa (a formula of parameters).
    pub x: Expr,
    /// The body axis `e_normal` the section turns about: the beam's normal
    /// `axis × deflection` up to its sign.
    pub normal: usize,
    /// The angle of the turn about `e_normal`: `± Σ φ_i'(x) u_i`, signed so that the
    /// beam's axis turns towards its deflection.
    pub angle: Expr,
}

/// A nonholonomic constraint `Σ_j row_j u_j + rhs = 0` (coefficients and `rhs` of the
/// coordinates, parameters and time) and the speed it makes dependent.
#[derive(Clone, Debug)]
pub struct Constraint {
    /// Name (as written, or `constraint N`).
    pub name: String,
    /// `B_j`, one per speed.
    pub row: Vec<Expr>,
    /// `b`.
    pub rhs: Expr,
    /// The speed it eliminates.
    pub dependent: usize,
    /// The constraint's rate at fixed speeds, `Σ_j Ḃ_j u_j + ḃ` (with `q̇` from the
    /// kinematic equations): the acceleration-level constraint is `Σ_j B_j u̇_j + rate = 0`.
    pub rate: Expr,
    /// For a configuration (loop) constraint `φ(q) = 0`: `φ`, whose rate is the velocity
    /// constraint above; the dependent speed is then the rate of a coordinate that the
    /// run time finds from the others (Newton on `φ`).
    pub position: Option<Expr>,
}

/// A joint between two bodies.
#[derive(Clone, Debug)]
pub struct Joint {
    /// Name.
    pub name: String,
    /// Parent body.
    pub parent: BodyId,
    /// Child body.
    pub child: BodyId,
}

/// A linear spring on a coordinate: generalized force `-k (q - rest)`.
#[derive(Clone, Debug)]
pub struct Spring {
    /// Coordinate index.
    pub coord: usize,
    /// Stiffness.
    pub k: Expr,
    /// Rest value of the coordinate.
    pub rest: Expr,
}

/// A linear dashpot on a coordinate: generalized force `-c q̇`.
#[derive(Clone, Debug)]
pub struct Damper {
    /// Speed index (generalized force `-c u`).
    pub speed: usize,
    /// Coefficient.
    pub c: Expr,
}

/// A force and torque on a body, applied at a point of it.
#[derive(Clone, Debug)]
pub struct Load {
    /// The body.
    pub body: BodyId,
    /// Application point in the body frame (on a beam: the material point, which moves
    /// with the deflection).
    pub at: Vec3,
    /// Where it is, as written: a point of a rigid body, or an abscissa of a beam.
    pub location: Location,
    /// On a beam, the rotation of the cross-section there about the beam's normal
    /// `axis × deflection` (the slope `Σ φ_i'(x) u_i`), for each bending plane (the second
    /// zero for a beam bending in one plane); zero on a rigid body.
    pub slope: [Expr; 2],
    /// Whether the components are in the deformed cross-section's frame (`frame:
    /// section`, beams only): the beam's frame turned by the slope about its normal.
    pub section: bool,
    /// The body whose frame the components are given in.
    pub frame: BodyId,
    /// Force components.
    pub force: Vec3,
    /// Torque components.
    pub torque: Vec3,
    /// Where the load is written (for messages).
    pub span: Span,
}

/// A spring and dashpot between points of two bodies, along the line joining them: the
/// tension `k (L − rest) + c L̇` pulls the points together.
#[derive(Clone, Debug)]
pub struct PointSpring {
    /// The two ends: body, position in its frame (on a beam, the moving material point)
    /// and where, as written.
    pub ends: [(BodyId, Vec3, Location); 2],
    /// Stiffness.
    pub k: Expr,
    /// Damping coefficient.
    pub c: Expr,
    /// Rest length.
    pub rest: Expr,
    /// A law of its own instead of `k` and `c`.
    pub law: Option<SpringLaw>,
}

/// A six-DOF spring-damper between two frames: each end's body frame moved to `at`, the
/// two coinciding when it is unloaded. Its deflection is the second frame's origin in the
/// first's axes, `δ = R_1ᵀ (p_2 − p_1)`, and the X-Y-Z (body-fixed) angles `θ` of the
/// rotation `R_1ᵀ R_2` between them; its energy `½ Σ k_i y_i²` and dissipation
/// `½ Σ c_i ẏ_i²` over `y = (δ, θ)`.
#[derive(Clone, Debug)]
pub struct Bushing {
    /// The two ends: body and point of its frame.
    pub ends: [(BodyId, Vec3); 2],
    /// Stiffness along x, y, z and about x, y, z of the first frame.
    pub k: [Expr; 6],
    /// Damping, the same way.
    pub c: [Expr; 6],
}

/// The tension of a spring between points as a formula of its stretch `L − rest` and its
/// rate `L̇` (the symbols [`ModelSpec::spring_vars`]), and optionally its potential energy
/// as a formula of the stretch.
#[derive(Clone, Copy, Debug)]
pub struct SpringLaw {
    /// The tension (pulling the ends together when positive).
    pub tension: Expr,
    /// The potential energy, if given (else the spring stores none in the energies).
    pub energy: Option<Expr>,
}

/// A named point of interest fixed in a body.
#[derive(Clone, Debug)]
pub struct Point {
    /// Name.
    pub name: String,
    /// The body.
    pub body: BodyId,
    /// Position in the body frame.
    pub at: Vec3,
    /// Where it is, as written.
    pub location: Location,
}

/// A uniform Euler-Bernoulli beam body, lying along a body axis from the body frame's
/// origin and deflecting along another, described by assumed modes.
#[derive(Clone, Debug)]
pub struct Beam {
    /// The body.
    pub body: BodyId,
    /// The body's name.
    pub name: String,
    /// Length `l`.
    pub length: Expr,
    /// Total mass (`ρ l`).
    pub mass: Expr,
    /// Flexural rigidity `EI`.
    pub ei: Expr,
    /// Index (0..3) of the body axis the beam lies along.
    pub axis: usize,
    /// Index of the body axis it deflects along (the first one, for a beam bending in
    /// two planes).
    pub deflection: usize,
    /// The second deflection axis, for a beam bending in two planes.
    pub second: Option<usize>,
    /// The deflection axis of each mode: `deflection` for the first plane's modes, then
    /// `second` for the second plane's.
    pub mode_axis: Vec<usize>,
    /// Flexural rigidity for the bending along `second` (`ei` when it is not given).
    pub ei_second: Expr,
    /// The mode shapes (the first plane's, then the second's).
    pub shapes: Shapes,
    /// Modal coordinate of each mode (coordinate indices).
    pub coords: Vec<usize>,
    /// Whether the second-order axial shortening is included.
    pub foreshortening: bool,
    /// The cross-sections' moment of inertia per unit length about their bending axis,
    /// per plane (`rotary_inertia`; none by default).
    pub rotary: Option<[Expr; 2]>,
    /// Its twist about its axis, if modelled.
    pub torsion: Option<Torsion>,
    /// The inertia of its cross-sections as they turn (formed
    /// when the model is built).
    pub sections: Option<SectionInertia>,
}

/// The twist of a beam about its axis: `γ(x) = Σ_k χ_k(x) w_k` with the clamped-free
/// torsion modes `χ_k(x) = sin(a_k x / l)`, `a_k = (2k − 1) π / 2` (unit twist at the
/// tip).
#[derive(Clone, Debug)]
pub struct Torsion {
    /// Torsional rigidity `GJ`.
    pub gj: Expr,
    /// The cross-sections' polar moment of inertia per unit length (`ρ J`).
    pub polar: Expr,
    /// Modal coordinate of each torsion mode.
    pub coords: Vec<usize>,
}

impl Torsion {
    /// `a_k` of mode `k` (0-based).
    pub fn wave(k: usize) -> f64 {
        (2 * k + 1) as f64 * std::f64::consts::FRAC_PI_2
    }

    /// `χ_k(ξ)`, `ξ = x/l`.
    pub fn shape(k: usize, xi: f64) -> f64 {
        (Torsion::wave(k) * xi).sin()
    }
}

impl Beam {
    /// Whether modes `i` and `j` bend in the same plane (only such pairs shorten the beam
    /// together: `B_ij` is zero across the planes).
    pub fn same_plane(&self, i: usize, j: usize) -> bool {
        self.mode_axis[i] == self.mode_axis[j]
    }

    /// The body axis the cross-section turns about when the beam bends along `defl`, and
    /// whether that axis is `+axis × defl` (else its opposite).
    pub fn normal(&self, defl: usize) -> (usize, bool) {
        (3 - self.axis - defl, (defl + 3 - self.axis) % 3 == 1)
    }

    /// The deflection axes: one, or two for a beam bending in two planes.
    pub fn planes(&self) -> Vec<usize> {
        std::iter::once(self.deflection)
            .chain(self.second)
            .collect()
    }

    /// The unit vector `axis × deflection` the cross-section turns about when mode `i`
    /// bends the beam (in body coordinates).
    pub fn mode_normal(&self, i: usize) -> [f64; 3] {
        let (k, positive) = self.normal(self.mode_axis[i]);
        let mut n = [0.0; 3];
        n[k] = if positive { 1.0 } else { -1.0 };
        n
    }

    /// `∫₀¹ Φ_i' dξ = Φ_i(1) − Φ_i(0)`: the turn of the cross-sections of mode `i`, summed
    /// along the beam (`∫ φ_i' dx`).
    pub fn turn_sum(&self, i: usize) -> f64 {
        self.shapes.shape(i, 0, 1.0) - self.shapes.shape(i, 0, 0.0)
    }

    /// The inertia of the cross-sections as they turn relative to the beam's frame (the
    /// bending slopes with `rotary_inertia`, the twist with `torsion`), if any.
    pub(crate) fn section_inertia(&self, a: &mut ExprArena) -> Option<SectionInertia> {
        if self.rotary.is_none() && self.torsion.is_none() {
            return None;
        }
        let mut out = SectionInertia {
            rigid: Vec::new(),
            turns: Vec::new(),
            pairs: Vec::new(),
        };
        let inv_l = a.pow(self.length, -1);
        if let Some(j) = self.rotary {
            let plane = |i: usize| usize::from(self.mode_axis[i] != self.deflection);
            for (p, d) in self.planes().into_iter().enumerate() {
                out.rigid.push((self.normal(d).0, a.mul(j[p], self.length)));
            }
            let n = self.shapes.len();
            for r in 0..n {
                let sum = a.float(self.turn_sum(r));
                out.turns.push(SectionTurn {
                    coord: self.coords[r],
                    axis: self.mode_normal(r),
                    inertia: j[plane(r)],
                    sum,
                });
                for s in (r..n).filter(|&s| self.same_plane(r, s)) {
                    let c = a.float(self.shapes.foreshortening(r, s, 1.0));
                    let x = a.mul_all(&[j[plane(r)], c, inv_l]);
                    out.pairs.push((self.coords[r], self.coords[s], x));
                }
            }
        }
        if let Some(t) = &self.torsion {
            let mut e = [0.0; 3];
            e[self.axis] = 1.0;
            out.rigid.push((self.axis, a.mul(t.polar, self.length)));
            for (k, &c) in t.coords.iter().enumerate() {
                // ∫ χ_k dx = l / a_k, ∫ χ_k χ_l dx = l δ_kl / 2.
                let w = a.float(1.0 / Torsion::wave(k));
                let sum = a.mul(w, self.length);
                out.turns.push(SectionTurn {
                    coord: c,
                    axis: e,
                    inertia: t.polar,
                    sum,
                });
                let half = a.float(0.5);
                out.pairs
                    .push((c, c, a.mul_all(&[half, t.polar, self.length])));
            }
        }
        Some(out)
    }

    /// The turns of the cross-section at abscissa `x0` with slopes `slopes` (one per plane,
    /// [`Beam::planes`]), in the order they apply: for each bending plane the body axis
    /// `±(axis × deflection)` it turns about and the angle about that axis (`±` the slope,
    /// so that the axis turns towards the deflection), then with torsion the twist about
    /// the beam's axis. Mounts on the beam and section loads turn by them; `q` are the
    /// coordinates' symbols.
    pub fn section_turns(
        &self,
        a: &mut ExprArena,
        slopes: &[Expr; 2],
        x0: Expr,
        q: &[Symbol],
    ) -> Vec<(usize, Expr)> {
        let mut turns: Vec<(usize, Expr)> = (self.planes().into_iter().zip(slopes))
            .map(|(d, &slope)| {
                let (k, positive) = self.normal(d);
                (k, if positive { slope } else { a.neg(slope) })
            })
            .collect();
        if self.torsion.is_some() {
            turns.push((self.axis, self.twist_at(a, x0, q)));
        }
        turns
    }

    /// The twist `γ(x0) = Σ_k sin(a_k x0 / l) w_k` at abscissa `x0` (zero without torsion).
    pub fn twist_at(&self, a: &mut ExprArena, x0: Expr, q: &[Symbol]) -> Expr {
        let Some(t) = &self.torsion else {
            return a.zero();
        };
        let inv_l = a.pow(self.length, -1);
        let xi = a.mul(x0, inv_l);
        let terms: Vec<Expr> = (t.coords.iter().enumerate())
            .map(|(k, &c)| {
                let w = a.float(Torsion::wave(k));
                let arg = a.mul(w, xi);
                let s = a.sin(arg);
                let u = a.sym(q[c]);
                a.mul(s, u)
            })
            .collect();
        a.add_all(&terms)
    }
}

/// The inertia of a beam's cross-sections beyond its frame's rigid motion
/// (`Beam::sections`): each section turns relative to the frame by
/// `Σ_r turn_r(x) q_r` about the axis of its mode, so its angular momentum about that axis
/// is `j (ω·axis + Σ turn_r q̇_r)`.
#[derive(Clone, Debug)]
pub struct SectionInertia {
    /// `(body axis, j l)`: the sections' inertia as they turn with the frame.
    pub rigid: Vec<(usize, Expr)>,
    /// Per mode that turns the sections.
    pub turns: Vec<SectionTurn>,
    /// `(coordinate r, coordinate s, j ∫ turn_r turn_s dx)` for `r ≤ s` (modes turning
    /// the sections about the same axis).
    pub pairs: Vec<(usize, usize, Expr)>,
}

/// A mode that turns a beam's cross-sections ([`SectionInertia`]).
#[derive(Clone, Debug)]
pub struct SectionTurn {
    /// Its coordinate.
    pub coord: usize,
    /// The unit body axis the sections turn about.
    pub axis: [f64; 3],
    /// The sections' inertia per unit length about it.
    pub inertia: Expr,
    /// `∫ turn dx` along the beam.
    pub sum: Expr,
}

/// A mass attached to a body's frame whose position in that frame may depend on
/// coordinates that are not joint motions (modal coordinates, absorber sliders): a point
/// mass, or a whole beam (then `rho` is the material point at abscissa `x`, written with
/// field symbols, and every sum over the mass is an integral along the beam).
#[derive(Clone, Debug)]
pub struct Element {
    /// The body whose frame carries it.
    pub body: BodyId,
    /// Its mass.
    pub mass: Expr,
    /// Position relative to the body frame origin, body coordinates.
    pub rho: Vec3,
    /// The beam it is distributed along, if any.
    pub beam: Option<usize>,
}

/// Where on a body something sits.
#[derive(Clone, Debug)]
pub enum Location {
    /// A point fixed in a rigid body's frame.
    Rigid(Vec3),
    /// The material point at abscissa `x` of a beam (it moves with the deflection).
    Material {
        /// The beam.
        beam: usize,
        /// Its abscissa (parameters only).
        x: Expr,
    },
}

/// A point mass, as written (its [`Element`] carries the derived position).
#[derive(Clone, Debug)]
pub struct PointMass {
    /// The body.
    pub body: BodyId,
    /// Mass.
    pub mass: Expr,
    /// Where.
    pub at: Location,
}

/// A slider absorber, as written (its [`Element`] carries the derived position).
#[derive(Clone, Debug)]
pub struct Absorber {
    /// The body.
    pub body: BodyId,
    /// Mass.
    pub mass: Expr,
    /// Attachment.
    pub at: Location,
    /// Equilibrium offset along the slider.
    pub offset: Expr,
    /// Fixed slider axis in the body frame, or `None` for the local normal of the beam.
    pub axis: Option<[f64; 3]>,
    /// Its coordinate.
    pub coord: usize,
}

/// A function of the abscissa along a beam, as it appears in integrands.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum FieldAtom {
    /// The abscissa `x` itself.
    X,
    /// Mode shape `φ_i(x)`.
    Phi(usize),
    /// Foreshortening function `B_ij(x) = ∫₀^x φ_i' φ_j'` (i ≤ j).
    Fore(usize, usize),
}

/// A validated model as the front end builds it from its file: every quantity an
/// expression of its arena. The generator derives its equations from it and the numeric
/// solver evaluates it; the runtime's `Model` trait (of `kanegen-models`) is what either
/// of them serves to the simulator.
pub struct ModelSpec {
    /// Name (file stem).
    pub name: String,
    /// Where it was read from (workspace-relative).
    pub origin: String,
    /// Free text from the file.
    pub description: String,
    /// All expressions.
    pub arena: ExprArena,
    /// Parameters, in file order.
    pub params: Vec<Param>,
    /// Generalized coordinates, in model order.
    pub coords: Vec<Coord>,
    /// Generalized speeds, in model order (each joint's where its first coordinate is).
    pub speeds: Vec<Speed>,
    /// The kinematic equations `q̇ = N(q) u`: each coordinate's rate as an expression of
    /// the coordinates and speeds (the speed itself for a rate).
    pub kinematics: Vec<Expr>,
    /// The coordinates of each unit quaternion (`e0` first), which the simulator keeps
    /// normalized.
    pub quaternions: Vec<[usize; 4]>,
    /// Nonholonomic constraints (each makes one speed dependent).
    pub constraints: Vec<Constraint>,
    /// Inputs, in file order, with their symbols.
    pub inputs: Vec<(String, Symbol)>,
    /// Time.
    pub time: Symbol,
    /// The symbols `stretch` and `rate` of the laws of springs between points (free
    /// symbols: the derivation replaces them by each spring's).
    pub spring_vars: (Symbol, Symbol),
    /// Bodies; 0 is the ground.
    pub bodies: Vec<Body>,
    /// Elementary frames, parents first; 0 is the ground.
    pub frames: Vec<Frame>,
    /// Joints.
    pub joints: Vec<Joint>,
    /// Springs.
    pub springs: Vec<Spring>,
    /// Dampers.
    pub dampers: Vec<Damper>,
    /// Generalized forces on speeds (inputs and formulas): `(speed index, value)`.
    pub gen_forces: Vec<(usize, Expr)>,
    /// Forces and torques on bodies.
    pub loads: Vec<Load>,
    /// Springs and dashpots between points of two bodies.
    pub point_springs: Vec<PointSpring>,
    /// Bushings between frames.
    pub bushings: Vec<Bushing>,
    /// Gravitational acceleration in the ground frame.
    pub gravity: Option<Vec3>,
    /// Named points.
    pub points: Vec<Point>,
    /// Beams.
    pub beams: Vec<Beam>,
    /// Masses that move relative to their body frame.
    pub elements: Vec<Element>,
    /// The registry of quantities computed from parameters at bind time (the model's
    /// mode shape values and modal stiffnesses; the generator's modal integrals join it).
    pub derived: Constants,
    /// Field symbols of the beams: (beam, atom), by field index.
    pub fields: Vec<(usize, FieldAtom, Symbol)>,
    /// Coupled linear stiffness `Σ_j K_ij q_j` (modal strain energy): `(i, j, K_ij)`.
    pub stiffness: Vec<(usize, usize, Expr)>,
    /// Point masses, as written.
    pub point_masses: Vec<PointMass>,
    /// Absorbers, as written.
    pub absorbers: Vec<Absorber>,
    /// How the generated code forms the Jacobians `K`, `C` of its linearization.
    pub jacobians: JacobianMethod,
    /// The unit of each coordinate (in `coords` order; empty when unknown): `rad` for a
    /// rotation, `m` for a translation, a tip-normalized beam mode or an absorber stroke
    /// (SI, the convention of the shipped models), or what the file's `units` says.
    pub coordinate_units: Vec<String>,
    /// The unit of each input (in `inputs` order), from the file's `units` (else empty).
    pub input_units: Vec<String>,
}

/// How the generated code forms the Jacobians of the linearization (the model file's
/// `jacobians`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum JacobianMethod {
    /// Symbolic, unless the equations are so big that their Jacobians would dominate the
    /// build (the default; the generator decides, see `kanegen_derive::linearize`).
    #[default]
    Auto,
    /// Differentiated symbolically at build time, exact.
    Symbolic,
    /// Central differences of the generated equations at run time: a much smaller module
    /// for big models, about 1e-8 relative.
    Numerical,
}

impl ModelSpec {
    /// Number of coordinates.
    pub fn n_q(&self) -> usize {
        self.coords.len()
    }

    /// Number of generalized speeds.
    pub fn n_u(&self) -> usize {
        self.speeds.len()
    }

    /// The configuration constraints `φ(q) = 0` and the coordinate each determines.
    pub fn position_constraints(&self) -> Vec<(Expr, usize)> {
        (self.constraints.iter())
            .filter_map(|c| {
                let coord = self.speeds[c.dependent].coord?;
                c.position.map(|p| (p, coord))
            })
            .collect()
    }

    /// The independent speeds (those no constraint makes dependent), in model order.
    pub fn independent(&self) -> Vec<usize> {
        (0..self.speeds.len())
            .filter(|&k| !self.constraints.iter().any(|c| c.dependent == k))
            .collect()
    }

    /// Whether every speed is a coordinate's rate, in coordinate order (`q̇ = u`).
    pub fn rates_only(&self) -> bool {
        self.speeds.len() == self.coords.len()
            && self
                .speeds
                .iter()
                .enumerate()
                .all(|(i, s)| s.coord == Some(i))
    }

    /// The speed index of coordinate `c`'s rate. Panics for a coordinate whose rate is
    /// not a speed; the front end allows coordinate forces, springs and elements only
    /// on rates.
    pub fn speed_of(&self, c: usize) -> usize {
        self.coords[c]
            .speed
            .expect("a coordinate whose rate is a speed")
    }

    /// Default values of every symbol (parameters at defaults, the rest zero), indexed by symbol.
    pub fn default_symbol_values(&self) -> Vec<f64> {
        let mut v = vec![0.0; self.arena.n_symbols()];
        for p in &self.params {
            v[p.sym.index()] = p.default;
        }
        self.fill_derived(&mut v);
        v
    }

    /// Sets the values of the derived symbols from the parameter values in `v`.
    pub fn fill_derived(&self, v: &mut [f64]) {
        for d in &self.derived {
            v[d.sym.index()] = self.arena.eval(d.def, v);
        }
    }

    /// The field symbol of `atom` on beam `beam`, created if new.
    pub fn field(&mut self, beam: usize, atom: FieldAtom) -> Expr {
        if let Some(&(_, _, s)) = self.fields.iter().find(|f| f.0 == beam && f.1 == atom) {
            return self.arena.sym(s);
        }
        let s = beams::field_symbol(&mut self.arena, &mut self.fields, beam, atom);
        self.arena.sym(s)
    }
}

const TOP_FIELDS: &[&str] = &[
    "description",
    "parameters",
    "inputs",
    "coordinates",
    "locked",
    "gravity",
    "bodies",
    "joints",
    "forces",
    "points",
    "absorbers",
    "jacobians",
    "units",
    "constraints",
];

/// Reads and validates a model file. `origin` names the file in messages.
pub fn load(src: &str, origin: &str) -> Result<ModelSpec, ModelErrors> {
    load_with(src, origin, &[])
}

/// [`load`] with parameter values replacing the file's defaults, so that every check made
/// at the defaults (positive masses and lengths, inertias, points inside beams, finite
/// values) is made at these values: what a scenario or `--set` binds is validated like
/// the file. Names that are not parameters are ignored here (callers report them).
pub fn load_with(
    src: &str,
    origin: &str,
    overrides: &[(String, f64)],
) -> Result<ModelSpec, ModelErrors> {
    let result = build_model(src, origin, overrides);
    if overrides.is_empty() {
        return result;
    }
    result.map_err(|mut e| {
        for err in &mut e.errors {
            err.message = err
                .message
                .replace("at the default parameters", "at the parameters given");
        }
        e
    })
}

fn build_model(
    src: &str,
    origin: &str,
    overrides: &[(String, f64)],
) -> Result<ModelSpec, ModelErrors> {
    let fail = |errors: Vec<ModelError>| ModelErrors::new(origin, src, errors);
    let root = yaml::parse(src).map_err(|e| fail(vec![*e]))?;
    let mut b = Builder::new(overrides);
    let model = build(&mut b, &root, origin);
    if !b.r.errors.is_empty() {
        let errors = std::mem::take(&mut b.r.errors);
        return Err(fail(errors));
    }
    model.ok_or_else(|| {
        fail(vec![ModelError::new(
            "the model could not be read",
            None,
            "",
        )])
    })
}

/// The passes, in order: each reads its part of the file with what the earlier ones
/// defined (formulas name parameters, joints name bodies, positions on beams need the
/// modal coordinates). The order is also that of the expressions in the arena.
fn build(b: &mut Builder, root: &Yaml, origin: &str) -> Option<ModelSpec> {
    let top = b.r.map(root, "", TOP_FIELDS, &["bodies", "joints"])?;
    let description = top
        .get("description")
        .and_then(|y| b.r.text(y, "description"))
        .unwrap_or_default();
    let jacobians = top
        .get("jacobians")
        .map_or(JacobianMethod::Auto, |y| read_jacobians(b, y));
    if let Some(y) = top.get("parameters") {
        params::read_parameters(b, y);
    }
    if let Some(y) = top.get("inputs") {
        params::read_inputs(b, y);
    }
    b.defaults_from_parameters();
    let locked = match top.get("locked") {
        Some(y) => params::read_locked(b, y),
        None => Vec::new(),
    };
    let mut bodies = bodies::read_bodies(b, &top);
    let joints = joints::read_joints(b, &top);

    // Coordinates: of the joints, the beams and the absorbers, in that order.
    let mut coord_names = coords::joint_coordinates(b, &joints.specs);
    coords::beam_coordinates(b, &mut coord_names);
    let absorbers = match top.get("absorbers") {
        Some(y) => absorbers::read_absorbers(b, y, &bodies.list, &mut coord_names),
        None => Vec::new(),
    };
    coords::check_locked(b, &locked, &joints.specs);
    if let Some(y) = top.get("coordinates") {
        coord_names = coords::order_coordinates(b, y, coord_names);
    }
    let time = coords::create_state_symbols(b, &coord_names, &joints.specs);

    let mut flex = flex::build_flex(b, &bodies.list, absorbers);
    let tree = tree::build_tree(b, &top, &joints, &mut bodies, &mut flex);
    let gravity = top
        .get("gravity")
        .and_then(|y| b.vec3(y, "gravity", builder::Scope::Params));
    let forces = match top.get("forces") {
        Some(y) => forces::read_forces(b, y, &bodies.list, &mut flex),
        None => forces::Forces::default(),
    };
    let points = match top.get("points") {
        Some(y) => points::read_points(b, y, &bodies.list, &mut flex),
        None => Vec::new(),
    };
    let (constraints, rolling) = match top.get("constraints") {
        Some(y) => constraints::read_constraints(b, y, &bodies.list),
        None => (Vec::new(), Vec::new()),
    };
    if b.coords.is_empty() && b.r.errors.is_empty() {
        b.err(ModelError::new(
            "the model has no degrees of freedom: every joint is fixed or locked",
            top.get("joints").map(|y| y.span.clone()),
            "joints",
        ));
    }
    let (coordinate_units, input_units) = units(
        b,
        top.get("units"),
        &joints.specs,
        &flex.beams,
        &flex.absorbers,
    );
    let parts = Parts {
        coordinate_units,
        input_units,
        description,
        jacobians,
        time,
        bodies: bodies.list,
        tree,
        gravity,
        forces,
        points,
        flex,
        constraints,
        rolling,
    };
    Some(assemble(b, stem(origin), origin, parts))
}

/// What the passes made, to be assembled into a [`ModelSpec`].
struct Parts {
    coordinate_units: Vec<String>,
    input_units: Vec<String>,
    description: String,
    jacobians: JacobianMethod,
    time: Symbol,
    bodies: Vec<Body>,
    tree: tree::Tree,
    gravity: Option<Vec3>,
    forces: forces::Forces,
    points: Vec<Point>,
    flex: flex::Flex,
    constraints: Vec<Constraint>,
    rolling: Vec<constraints::Rolling>,
}

/// The model of the passes' parts: the joint springs and dampers come before the
/// flexible parts'.
fn assemble(b: &mut Builder, name: String, origin: &str, parts: Parts) -> ModelSpec {
    let Parts {
        coordinate_units,
        input_units,
        description,
        jacobians,
        time,
        bodies,
        mut tree,
        gravity,
        forces,
        points,
        mut flex,
        constraints,
        rolling,
    } = parts;
    tree.springs.append(&mut flex.springs);
    tree.dampers.append(&mut flex.dampers);
    coords::kinematic_equations(b);
    let mut constraints = constraints;
    constraints.extend(constraints::rolling_constraints(
        b,
        &tree.frames,
        &bodies,
        &rolling,
    ));
    let dependent: Vec<usize> = constraints.iter().map(|c| c.dependent).collect();
    for (i, &d) in dependent.iter().enumerate() {
        if dependent[..i].contains(&d) {
            b.err(ModelError::new(
                format!(
                    "speed `{}` is the dependent speed of two constraints",
                    b.speeds[d].name
                ),
                None,
                "constraints",
            ));
        }
    }
    for c in &mut constraints {
        if let Some(p) = c.position {
            constraints::velocity_form(b, c, p);
        }
        c.rate = constraints::rate(b, c, time);
    }
    ModelSpec {
        name,
        origin: origin.to_owned(),
        description,
        arena: std::mem::take(&mut b.arena),
        params: b.params.clone(),
        coords: b.coords.clone(),
        speeds: b.speeds.clone(),
        kinematics: b.kinematics.clone(),
        quaternions: b.quaternions.clone(),
        constraints,
        inputs: b.inputs.clone(),
        time,
        spring_vars: b.spring_vars(),
        bodies,
        frames: tree.frames,
        joints: tree.joints,
        springs: tree.springs,
        dampers: tree.dampers,
        gen_forces: forces.generalized,
        loads: forces.loads,
        point_springs: forces.point_springs,
        bushings: forces.bushings,
        gravity,
        points,
        beams: flex.beams,
        elements: flex.elements,
        derived: flex.derived,
        fields: flex.fields,
        stiffness: flex.stiffness,
        point_masses: flex.point_masses,
        absorbers: flex.absorbers,
        jacobians,
        coordinate_units,
        input_units,
    }
}

/// The units of the coordinates and inputs: known from the joints' motions (`rad` for a
/// rotation, `m` for a translation), the beams' tip-normalized modes and the absorbers'
/// strokes (`m`), then what the `units` field (`{NAME: TEXT}`, coordinates and inputs)
/// says, which overrides them.
fn units(
    b: &mut Builder,
    field: Option<&Yaml>,
    joints: &[joints::JointSpec],
    beams: &[Beam],
    absorbers: &[Absorber],
) -> (Vec<String>, Vec<String>) {
    let mut coord = vec![String::new(); b.coords.len()];
    let index = |b: &Builder, name: &str| b.coords.iter().position(|c| c.name == name);
    for j in joints {
        for m in &j.motions {
            if let Some(n) = m.coordinate()
                && let Some(i) = index(b, &n.text)
            {
                coord[i] = if m.kind == DofKind::Rotation {
                    "rad"
                } else {
                    "m"
                }
                .to_owned();
            }
        }
    }
    for beam in beams {
        if beam.shapes.normalization == crate::shapes::Normalization::Tip {
            for &i in &beam.coords {
                if let Some(u) = coord.get_mut(i) {
                    *u = "m".to_owned();
                }
            }
        }
    }
    for a in absorbers {
        if let Some(u) = coord.get_mut(a.coord) {
            *u = "m".to_owned();
        }
    }
    let mut input = vec![String::new(); b.inputs.len()];
    let Some(y) = field else {
        return (coord, input);
    };
    let Some(entries) = b.r.map_any(y, "units") else {
        return (coord, input);
    };
    for (k, key, v) in entries {
        let path = format!("units.{k}");
        let Some(text) = b.r.text(&v, &path) else {
            continue;
        };
        if let Some(i) = index(b, &k) {
            coord[i] = text;
        } else if let Some(i) = b.inputs.iter().position(|u| u.0 == k) {
            input[i] = text;
        } else {
            let names: Vec<&str> = (b.coords.iter().map(|c| c.name.as_str()))
                .chain(b.inputs.iter().map(|u| u.0.as_str()))
                .collect();
            b.err(
                ModelError::new(
                    format!("`{k}` in `units` is neither a coordinate nor an input"),
                    Some(key.span.clone()),
                    path,
                )
                .help(format!("coordinates and inputs: {}", names.join(", "))),
            );
        }
    }
    (coord, input)
}

/// The `jacobians` field: `symbolic` or `numerical`.
fn read_jacobians(b: &mut Builder, y: &Yaml) -> JacobianMethod {
    match b.r.text(y, "jacobians").as_deref() {
        Some("auto") => JacobianMethod::Auto,
        Some("symbolic") => JacobianMethod::Symbolic,
        Some("numerical") => JacobianMethod::Numerical,
        Some(other) => {
            b.err(
                ModelError::new(
                    format!("unknown `jacobians` method `{other}`"),
                    Some(y.span.clone()),
                    "jacobians",
                )
                .help("`auto` (the default: symbolic unless the equations are very big), `symbolic` (exact) or `numerical` (central differences at run time: a smaller, faster-building module)"),
            );
            JacobianMethod::Symbolic
        }
        None => JacobianMethod::Symbolic,
    }
}

/// A model that must load (for the unit tests of the passes).
#[cfg(test)]
fn load_ok(src: &str) -> ModelSpec {
    load(src, "test.yaml").unwrap_or_else(|e| panic!("{e}"))
}

/// The errors of a model that must not load, one line each (`ModelErrors::short`).
#[cfg(test)]
fn load_err(src: &str) -> String {
    match load(src, "test.yaml") {
        Ok(_) => panic!("accepted:\n{src}"),
        Err(e) => e.short(),
    }
}
