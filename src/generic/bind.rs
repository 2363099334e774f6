//! Binding: every parameter-only quantity of a [`ModelSpec`] evaluated once (frame offsets
//! and fixed rotations, inertias, spring constants, modal quantities of the beams), so that
//! an evaluation never touches the model's expression arena.
//!
//! A beam is a set of weighted points. Its material point at abscissa `x` is
//! `ρ(x) = (x − ½ Σ_ij B_ij(x) u_i u_j) e_axis + Σ_i φ_i(x) u_i e_defl`, which is linear
//! in the *features* `f(x) = [1, x, φ_i(x), B_ij(x) (i ≤ j)]` with coefficients that
//! depend on the state only; so are the partial velocities `∂ρ/∂u_k` and `ρ̈`. Every sum
//! the equations take over the beam's mass (inertia, inertia wrenches, modal mass and
//! bias rows, couplings) is a sum of products of two such linear quantities, i.e. it only
//! needs the Gram matrix `G = ∫ f fᵀ dm`. `G` is computed by the composite Gauss-Legendre
//! rule the generator uses for its modal integrals (16 panels × 20 nodes); a pivoted
//! `L D Lᵀ` factorization `G = Σ_j d_j l_j l_jᵀ` then gives at most `dim f` weighted
//! "feature points" `(d_j, l_j)` whose sums equal the 320-point sums to rounding (the
//! constant feature of such a point, `s`, is not 1; the formulas carry it). Point masses
//! on the beam are weighted points of the same features and join the same Gram matrix.
//! With [`super::Options::compress_beams`] off, the 320 quadrature points and the point
//! masses are used as they are.

use kanegen_frontend::model::{Absorber, Beam, DofKind, Frame, Location, ModelSpec};
use kanegen_frontend::shapes::Shapes;
use kanegen_frontend::symbolic::{Evaluator, Expr};

use super::spatial::{Inertia, M3, Rot, V3};
use crate::formulas::{Formulas, Import};

/// Pivots of the (unit-diagonal) scaled Gram matrix below this are rounding.
const PIVOT_TOL: f64 = 1e-14;

/// A joint degree of freedom of a frame.
#[derive(Clone, Copy, Debug)]
pub struct DofData {
    pub coord: usize,
    pub rotation: bool,
    pub axis: V3,
    /// `Some(k)` when the axis is the unit vector `e_k`.
    pub unit: Option<usize>,
}

/// An elementary frame with its parameter-only parts.
#[derive(Clone, Debug)]
pub struct FrameData {
    pub parent: usize,
    pub dof: Option<DofData>,
    pub fixed_rot: M3,
    pub fixed_rot_identity: bool,
    pub fixed_trans: V3,
    /// `fixed_rot`, sparse when it is the identity.
    pub base_rot: Rot,
    /// Whether the origin never moves from the parent's (no offset, no translation).
    pub at_origin: bool,
    /// For a frame that follows a beam's material point: where on the beam.
    pub mount: Option<Box<MountData>>,
    /// For a rotation with body speeds: its speeds, coordinates, and whether they are a
    /// quaternion.
    pub spin: Option<SpinData>,
}

/// A nonholonomic constraint `B u + b = 0`, bound.
#[derive(Clone, Debug)]
pub struct ConstraintData {
    pub row: Vec<Expr>,
    pub rhs: Expr,
    pub rate: Expr,
    pub dependent: usize,
    /// A configuration constraint's `φ(q)` (its dependent speed is its coordinate's rate,
    /// at the same index: coordinates and speeds align below the number of speeds).
    pub position: Option<Expr>,
}

/// A rotation with body angular velocities as speeds.
#[derive(Clone, Copy, Debug)]
pub struct SpinData {
    pub speeds: [usize; 3],
    /// Three angles (the fourth unused) or the quaternion `(e0, e1, e2, e3)`.
    pub coords: [usize; 4],
    pub quaternion: bool,
    /// Body velocity speeds of a free joint: the offset's coordinates and the speeds.
    pub lin: Option<([usize; 3], [usize; 3])>,
}

impl SpinData {
    /// The rotation of the frame relative to its parent (after its fixed rotation) at `q`.
    pub fn rotation(&self, q: &[f64]) -> M3 {
        let c = self.coords;
        if self.quaternion {
            let (e0, e1, e2, e3) = (q[c[0]], q[c[1]], q[c[2]], q[c[3]]);
            M3([
                [
                    1.0 - 2.0 * (e2 * e2 + e3 * e3),
                    2.0 * (e1 * e2 - e0 * e3),
                    2.0 * (e1 * e3 + e0 * e2),
                ],
                [
                    2.0 * (e1 * e2 + e0 * e3),
                    1.0 - 2.0 * (e1 * e1 + e3 * e3),
                    2.0 * (e2 * e3 - e0 * e1),
                ],
                [
                    2.0 * (e1 * e3 - e0 * e2),
                    2.0 * (e2 * e3 + e0 * e1),
                    1.0 - 2.0 * (e1 * e1 + e2 * e2),
                ],
            ])
        } else {
            let rx = M3::rotation(V3([1.0, 0.0, 0.0]), Some(0), q[c[0]]);
            let ry = M3::rotation(V3([0.0, 1.0, 0.0]), Some(1), q[c[1]]);
            let rz = M3::rotation(V3([0.0, 0.0, 1.0]), Some(2), q[c[2]]);
            rx.mul_mat(&ry).mul_mat(&rz)
        }
    }

    /// The relative angular velocity `(u_a, u_b, u_c)` in the frame.
    pub fn rate(&self, qd: &[f64]) -> V3 {
        V3(self.speeds.map(|k| qd[k]))
    }

    /// The origin's velocity in the frame (zero without body velocity speeds).
    pub fn velocity(&self, qd: &[f64]) -> V3 {
        self.lin.map_or(V3::ZERO, |(_, s)| V3(s.map(|k| qd[k])))
    }

    /// The origin's offset `fixed_trans + fixed_rot (x, y, z)` at `q`.
    pub fn offset(&self, fixed_rot: &M3, fixed_trans: V3, q: &[f64]) -> V3 {
        match self.lin {
            Some((c, _)) => fixed_trans + fixed_rot.mul_vec(V3(c.map(|k| q[k]))),
            None => fixed_trans,
        }
    }
}

/// The material point a frame follows: its features and the slopes `φ_k'(x)` (signed
/// as the turn about `e_normal`).
#[derive(Clone, Debug)]
pub struct MountData {
    pub geom: BeamGeom,
    pub feat: Vec<f64>,
    pub slope: Vec<f64>,
    /// The body axis the cross-section turns about.
    pub normal: usize,
    /// Whether the frame moves to the point (the first frame of a mount; the second turn
    /// of a beam bending in two planes only turns).
    pub translate: bool,
}

/// How the features of a beam point are laid out and used.
#[derive(Clone, Debug)]
pub struct BeamGeom {
    /// Body axis the beam lies along.
    pub axis: usize,
    /// Body axis each mode deflects along.
    pub mode_axis: Vec<usize>,
    /// Modal coordinates (coordinate indices).
    pub coords: Vec<usize>,
    /// Whether the axial shortening is included (features `B_ij` exist).
    pub fore: bool,
    /// Feature index of `B_kj` at `[k * n + j]` (symmetric).
    pub pair: Vec<usize>,
    /// Features per point: `2 + n (+ n (n + 1) / 2)`.
    pub stride: usize,
}

impl BeamGeom {
    /// Number of modes.
    pub fn n(&self) -> usize {
        self.coords.len()
    }
}

/// Where a slider absorber is attached.
#[derive(Clone, Debug)]
pub enum Base {
    /// A point fixed in a rigid body's frame.
    Rigid(V3),
    /// A material point of a beam, by its features.
    Beam { geom: BeamGeom, feat: Vec<f64> },
}

/// The slider's direction in the body frame.
#[derive(Clone, Debug)]
pub enum Direction {
    /// A fixed axis.
    Fixed(V3),
    /// The local normal `−sin α e_axis + cos α e_defl` of the deflected beam,
    /// `α = Σ slope_i u_i`.
    Normal {
        axis: usize,
        defl: usize,
        slope: Vec<f64>,
    },
}

/// A mass that moves relative to its frame.
#[derive(Clone, Debug)]
pub enum Kind {
    /// Weighted beam points: a beam (feature points or quadrature points) or a point mass
    /// on a beam (one point).
    Points {
        geom: BeamGeom,
        weights: Vec<f64>,
        /// `weights.len() × geom.stride` features, row by row.
        feats: Vec<f64>,
    },
    /// A slider absorber.
    Slider {
        mass: f64,
        base: Base,
        offset: f64,
        dir: Direction,
        coord: usize,
    },
}

/// An element with its frame and the coordinates its position depends on.
#[derive(Clone, Debug)]
pub struct Element {
    pub frame: usize,
    /// Coordinate indices, in the order of the element's partial velocities.
    pub local: Vec<usize>,
    pub kind: Kind,
}

/// A force and torque on a body.
#[derive(Clone, Debug)]
pub struct LoadData {
    /// Frame of the body.
    pub frame: usize,
    /// Application point, body coordinates.
    pub at: V3,
    /// Frame the components are given in, when not the body's own.
    pub components_in: Option<usize>,
    /// Formulas of the force and torque components.
    pub force: [Expr; 3],
    pub torque: [Expr; 3],
    /// On a beam: the material point's features, the slopes `φ_i'(x)` and the beam's
    /// normal `axis × deflection` (the point moves, the cross-section turns).
    pub beam: Option<BeamLoad>,
}

/// Where a load on a beam acts.
#[derive(Clone, Debug)]
pub struct BeamLoad {
    pub geom: BeamGeom,
    pub feat: Vec<f64>,
    /// The turns of the cross-section there, in order: the body axis each is about and
    /// `(coordinate, coefficient)` of the modes that turn it (the slopes `±φ_k'(x)` of a
    /// plane's modes, `χ_k(x)` of the torsion modes).
    pub turns: Vec<(usize, Vec<(usize, f64)>)>,
    /// Whether the components are in the deformed section's frame.
    pub section: bool,
}

/// Where a named point is in its body's frame.
#[derive(Clone, Debug)]
pub enum PointAt {
    /// Fixed in the frame.
    Rigid(V3),
    /// A material point of a beam, by its features.
    Beam { geom: BeamGeom, feat: Vec<f64> },
}

/// A named point.
#[derive(Clone, Debug)]
pub struct PointData {
    /// Frame of its body.
    pub frame: usize,
    pub at: PointAt,
}

/// Everything an evaluation reads.
pub struct Data {
    /// The number of speeds (the size of `M`, `f` and `qd`).
    pub n_q: usize,
    /// The number of coordinates (the size of `q`: the speeds' coordinates first, the
    /// quaternions' scalar parts after them).
    pub n_coords: usize,
    /// The kinematic equations, when the speeds are not all rates: formulas of the state
    /// (`q̇_k` for each coordinate).
    pub kinematics: Option<Vec<Expr>>,
    /// The coordinates of each unit quaternion.
    pub quaternions: Vec<[usize; 4]>,
    /// The nonholonomic constraints, as formulas of the state: each row `B` (one per
    /// speed), `b`, the rate `Ḃ u + ḃ`, and the dependent speed.
    pub constraints: Vec<ConstraintData>,
    pub n_inputs: usize,
    pub frames: Vec<FrameData>,
    /// Rigid inertia of each frame (bodies and point masses fixed in them).
    pub rigid: Vec<Inertia>,
    /// Gravitational acceleration in ground coordinates (zero without gravity).
    pub gravity: V3,
    /// `(coordinate, k, rest)`.
    pub springs: Vec<(usize, f64, f64)>,
    /// `(coordinate, c)`.
    pub dampers: Vec<(usize, f64)>,
    /// Modal stiffness `(i, j, K_ij)`.
    pub stiffness: Vec<(usize, usize, f64)>,
    /// `(coordinate, formula)`.
    pub gen_forces: Vec<(usize, Expr)>,
    pub loads: Vec<LoadData>,
    /// Whether some load needs absolute rotations.
    pub need_abs: bool,
    pub elements: Vec<Element>,
    /// Whether a frame carries any mass (else its inertia wrench is zero).
    pub massive: Vec<bool>,
    /// Largest number of local coordinates of an element.
    pub max_local: usize,
    /// Largest number of modes of a beam.
    pub max_modes: usize,
    /// Named points.
    pub points: Vec<PointData>,
    /// Frame of each body (the ground excluded).
    pub bodies: Vec<usize>,
    /// Springs between points.
    pub point_springs: Vec<PointSpringData>,
    /// The laws of springs between points, formulas of `stretch` (the coordinate) and
    /// `rate` (its rate).
    pub spring_laws: Formulas,
    /// Bushings.
    pub bushings: Vec<BushingData>,
    /// Whether some frame follows a beam's material point.
    pub mounted: bool,
    /// The rotary inertia of beams' cross-sections beyond their frames' (see
    /// `kanegen_derive::kane`'s `section_rotations`).
    pub sections: Vec<SectionData>,
}

/// A beam's cross-sections' rotary inertia, bound: per mode its coordinate, `j ∫φ_r' dx`
/// and its plane's normal; the mass matrix entries `j ∫φ_r'φ_s' dx` between the modes.
#[derive(Clone, Debug)]
pub struct SectionData {
    pub frame: usize,
    pub modes: Vec<(usize, f64, V3)>,
    pub mass: Vec<(usize, usize, f64)>,
}

/// A bushing, bound: each end's frame and point in it, stiffness and damping of
/// `(δ, θ)`.
#[derive(Clone, Debug)]
pub struct BushingData {
    pub ends: [(usize, V3); 2],
    pub k: [f64; 6],
    pub c: [f64; 6],
}

/// A spring-dashpot between two points, bound.
#[derive(Clone, Debug)]
pub struct PointSpringData {
    /// The ends: frame and where in it.
    pub ends: [PointData; 2],
    pub k: f64,
    pub c: f64,
    pub rest: f64,
    /// Its own law: the tension and the energy as formulas of [`Data::spring_laws`]
    /// (stretch as its coordinate, rate as its rate).
    pub law: Option<(Expr, Option<Expr>)>,
}

/// Binds `params` (model order) to `model`.
pub fn bind(model: &ModelSpec, params: &[f64], compress: bool) -> Result<(Data, Formulas), String> {
    if params.len() != model.params.len() {
        return Err(format!(
            "model `{}` has {} parameters, {} values were given",
            model.name,
            model.params.len(),
            params.len()
        ));
    }
    let n_elements = model.beams.len() + model.point_masses.len() + model.absorbers.len();
    if model.elements.len() != n_elements {
        return Err(format!(
            "model `{}` has {} moving masses but the generic solver knows {n_elements} \
             (beams, point masses, absorbers)",
            model.name,
            model.elements.len()
        ));
    }
    let mut values = model.default_symbol_values();
    for (p, v) in model.params.iter().zip(params) {
        values[p.sym.index()] = *v;
    }
    model.fill_derived(&mut values);
    let mut ev = Evaluator::new(&model.arena, &values);

    let mut frames: Vec<FrameData> = model
        .frames
        .iter()
        .map(|f| frame_data(&mut ev, f))
        .collect();
    let mut rigid = rigid_inertias(model, &mut ev, frames.len());
    let mut sections = Vec::new();
    for bm in &model.beams {
        let Some(si) = &bm.sections else { continue };
        let sev = &mut ev;
        let frame = model.bodies[bm.body].frame;
        for &(k, jl) in &si.rigid {
            rigid[frame].i.0[k][k] += sev.eval(jl);
        }
        sections.push(SectionData {
            frame,
            modes: (si.turns.iter())
                .map(|t| (t.coord, sev.eval(t.inertia) * sev.eval(t.sum), V3(t.axis)))
                .collect(),
            mass: (si.pairs.iter())
                .flat_map(|&(r, s, x)| {
                    let v = sev.eval(x);
                    if r == s {
                        vec![(r, s, v)]
                    } else {
                        vec![(r, s, v), (s, r, v)]
                    }
                })
                .collect(),
        });
    }
    let gravity = model.gravity.map_or(V3::ZERO, |g| vec3(&mut ev, &g));
    let springs = model
        .springs
        .iter()
        .map(|s| (s.coord, ev.eval(s.k), ev.eval(s.rest)))
        .collect();
    let dampers = model
        .dampers
        .iter()
        .map(|d| (d.speed, ev.eval(d.c)))
        .collect();
    let Beams {
        geoms,
        mut elements,
        stiffness,
    } = beam_elements(model, &mut ev);
    for (fd, f) in frames.iter_mut().zip(&model.frames) {
        if let Some(m) = &f.mount {
            let (mut geom, feat, slope) = material(model, &geoms, &mut ev, m.beam, m.x);
            let bm = &model.beams[m.beam];
            let translate = !f.trans.iter().all(|&e| model.arena.is_zero(e));
            let slope = if m.normal == bm.axis {
                // The twist: a frame of the torsion modes only.
                let t = twist_coefficients(bm, &mut ev, m.x).unwrap_or_default();
                geom.coords = t.iter().map(|c| c.0).collect();
                t.iter().map(|c| c.1).collect()
            } else {
                turn_slopes(bm, &slope, m.normal)
            };
            fd.mount = Some(Box::new(MountData {
                geom,
                feat,
                slope,
                normal: m.normal,
                translate,
            }));
            fd.at_origin = !translate;
        }
    }
    point_masses(model, &geoms, &mut ev, compress, &mut rigid, &mut elements);
    for ab in &model.absorbers {
        elements.push(absorber_element(model, &geoms, &mut ev, ab)?);
    }
    let point_at = |ev: &mut Evaluator<'_>, body: usize, location: &Location| PointData {
        frame: model.bodies[body].frame,
        at: match location {
            Location::Rigid(at) => PointAt::Rigid(vec3(ev, at)),
            Location::Material { beam, x } => {
                let (geom, feat, _) = material(model, &geoms, ev, *beam, *x);
                PointAt::Beam { geom, feat }
            }
        },
    };
    let points = model
        .points
        .iter()
        .map(|pt| point_at(&mut ev, pt.body, &pt.location))
        .collect();
    let mut spring_laws = Formulas::new(&["stretch"], 0, &[]);
    let vars = [
        (model.spring_vars.0, spring_laws.coordinate(0)),
        (model.spring_vars.1, spring_laws.rate(0)),
    ];
    let mut import = Import::with_vars(model, &values, &vars);
    let mut point_springs = Vec::new();
    for s in &model.point_springs {
        let law = match &s.law {
            Some(l) => Some((
                import.copy(&mut spring_laws, l.tension)?,
                l.energy
                    .map(|e| import.copy(&mut spring_laws, e))
                    .transpose()?,
            )),
            None => None,
        };
        point_springs.push(PointSpringData {
            ends: [
                point_at(&mut ev, s.ends[0].0, &s.ends[0].2),
                point_at(&mut ev, s.ends[1].0, &s.ends[1].2),
            ],
            k: ev.eval(s.k),
            c: ev.eval(s.c),
            rest: ev.eval(s.rest),
            law,
        });
    }
    let (mut formulas, gen_forces, loads) = state_formulas(model, &geoms, &values, &mut ev)?;
    let constraints = {
        let mut import = Import::new(model, &values, &formulas);
        let mut out = Vec::new();
        for c in &model.constraints {
            let row: Result<Vec<Expr>, String> = c
                .row
                .iter()
                .map(|&e| import.copy(&mut formulas, e))
                .collect();
            out.push(ConstraintData {
                row: row?,
                rhs: import.copy(&mut formulas, c.rhs)?,
                rate: import.copy(&mut formulas, c.rate)?,
                dependent: c.dependent,
                position: c
                    .position
                    .map(|p| import.copy(&mut formulas, p))
                    .transpose()?,
            });
        }
        out
    };
    let kinematics = if model.rates_only() {
        None
    } else {
        let mut import = Import::new(model, &values, &formulas);
        let k: Result<Vec<Expr>, String> = (model.kinematics.iter())
            .map(|&e| import.copy(&mut formulas, e))
            .collect();
        Some(k?)
    };

    let mut massive: Vec<bool> = rigid.iter().map(|r| *r != Inertia::ZERO).collect();
    for el in &elements {
        massive[el.frame] = true;
    }
    let data = Data {
        n_q: model.n_u(),
        n_coords: model.n_q(),
        kinematics,
        constraints,
        quaternions: model.quaternions.clone(),
        n_inputs: model.inputs.len(),
        frames,
        rigid,
        gravity,
        springs,
        dampers,
        stiffness,
        gen_forces,
        need_abs: loads.iter().any(|l| l.components_in.is_some()),
        loads,
        max_local: elements.iter().map(|e| e.local.len()).max().unwrap_or(0),
        elements,
        massive,
        max_modes: model
            .beams
            .iter()
            .map(|b| {
                b.shapes
                    .len()
                    .max(b.torsion.as_ref().map_or(0, |t| t.coords.len()))
            })
            .max()
            .unwrap_or(0),
        points,
        bodies: model.bodies.iter().skip(1).map(|b| b.frame).collect(),
        point_springs,
        spring_laws,
        sections,
        mounted: model
            .frames
            .iter()
            .any(|f| f.mount.is_some() || f.spin.is_some()),
        bushings: model
            .bushings
            .iter()
            .map(|bu| BushingData {
                ends: bu
                    .ends
                    .map(|(body, at)| (model.bodies[body].frame, vec3(&mut ev, &at))),
                k: bu.k.map(|e| ev.eval(e)),
                c: bu.c.map(|e| ev.eval(e)),
            })
            .collect(),
    };
    Ok((data, formulas))
}

/// An elementary frame's parameter-only parts: its fixed rotation and offset, and its
/// degree of freedom.
fn frame_data(ev: &mut Evaluator<'_>, f: &Frame) -> FrameData {
    let mut r = M3::ZERO;
    for i in 0..3 {
        for j in 0..3 {
            r.0[i][j] = ev.eval(f.fixed_rot[i][j]);
        }
    }
    let dof = f.dof.as_ref().map(|d| {
        let unit = (0..3).find(|&k| d.axis[k] == 1.0 && (0..3).all(|j| j == k || d.axis[j] == 0.0));
        DofData {
            coord: d.coord,
            rotation: d.kind == DofKind::Rotation,
            axis: V3(d.axis),
            unit,
        }
    });
    let fixed_trans = vec3(ev, &f.fixed_trans);
    let translates = dof.is_some_and(|d| !d.rotation);
    FrameData {
        parent: f.parent,
        dof,
        fixed_rot: r,
        fixed_rot_identity: r == M3::IDENTITY,
        fixed_trans,
        base_rot: if r == M3::IDENTITY {
            Rot::Identity
        } else {
            Rot::General(r)
        },
        at_origin: fixed_trans == V3::ZERO
            && !translates
            && f.spin.as_ref().is_none_or(|s| s.lin.is_none()),
        mount: None,
        spin: f.spin.as_ref().map(|s| SpinData {
            speeds: s.speeds,
            coords: std::array::from_fn(|k| s.coords.get(k).copied().unwrap_or(s.coords[0])),
            quaternion: s.quaternion,
            lin: s.lin,
        }),
    }
}

/// The rigid inertia of each of `n_frames` frames about its origin, from the bodies
/// fixed in it: `I_o = I_c + m (|c|² 1 − c cᵀ)`, `h = m c`.
fn rigid_inertias(model: &ModelSpec, ev: &mut Evaluator<'_>, n_frames: usize) -> Vec<Inertia> {
    let mut rigid = vec![Inertia::ZERO; n_frames];
    for body in model.bodies.iter().skip(1) {
        let m = ev.eval(body.mass);
        let c = vec3(ev, &body.com);
        let mut own = Inertia::ZERO;
        own.add_point(m, 1.0, c);
        for i in 0..3 {
            for j in 0..3 {
                own.i.0[i][j] += ev.eval(body.inertia[i][j]);
            }
        }
        rigid[body.frame].add(&own);
    }
    rigid
}

/// The beams of a model, bound: one element each (first in the element list, in beam
/// order) and their modal stiffness entries.
struct Beams {
    geoms: Vec<BeamGeom>,
    elements: Vec<Element>,
    stiffness: Vec<(usize, usize, f64)>,
}

/// Geometry, quadrature points and modal stiffness of every beam.
fn beam_elements(model: &ModelSpec, ev: &mut Evaluator<'_>) -> Beams {
    let mut beams = Beams {
        geoms: Vec::new(),
        elements: Vec::new(),
        stiffness: Vec::new(),
    };
    for bm in &model.beams {
        let geom = beam_geom(bm);
        let (l, m, ei) = (ev.eval(bm.length), ev.eval(bm.mass), ev.eval(bm.ei));
        let (weights, feats) = beam_points(&bm.shapes, &geom, l, m);
        beams.elements.push(Element {
            frame: model.bodies[bm.body].frame,
            local: geom.coords.clone(),
            kind: Kind::Points {
                geom: geom.clone(),
                weights,
                feats,
            },
        });
        let ei2 = ev.eval(bm.ei_second);
        beams.stiffness.extend(modal_stiffness(bm, l, [ei, ei2]));
        if let Some(t) = &bm.torsion {
            // GJ ∫ χ_k'² dx = GJ a_k² / (2 l), the generator's `kt_k`.
            let gj = ev.eval(t.gj);
            for (k, &c) in t.coords.iter().enumerate() {
                let a = kanegen_frontend::model::Torsion::wave(k);
                beams.stiffness.push((c, c, 0.5 * a * a * gj / l));
            }
        }
        beams.geoms.push(geom);
    }
    beams
}

/// The feature layout of a beam's points.
fn beam_geom(bm: &Beam) -> BeamGeom {
    let n = bm.shapes.len();
    let fore = bm.foreshortening;
    let mut pair = vec![0; n * n];
    let mut next = 2 + n;
    if fore {
        for i in 0..n {
            for j in i..n {
                pair[i * n + j] = next;
                pair[j * n + i] = next;
                next += 1;
            }
        }
    }
    BeamGeom {
        axis: bm.axis,
        mode_axis: bm.mode_axis.clone(),
        coords: bm.coords.clone(),
        fore,
        pair,
        stride: next,
    }
}

/// `(coordinate i, coordinate j, K_ij)` of a beam of length `l` and stiffness `ei`:
/// `K_ij = EI/l³ ∫₀¹ Φ_i'' Φ_j'' dξ`, with the generator's rule for dropping
/// off-diagonal entries that are rounding.
fn modal_stiffness(bm: &Beam, l: f64, ei: [f64; 2]) -> Vec<(usize, usize, f64)> {
    let modes = &bm.shapes;
    let n = modes.len();
    let mut out = Vec::new();
    for i in 0..n {
        let kii = modes.integrate(|t| modes.shape(i, 2, t).powi(2));
        let ei = ei[usize::from(bm.mode_axis[i] != bm.deflection)];
        for j in (0..n).filter(|&j| bm.same_plane(i, j)) {
            let kij = modes.integrate(|t| modes.shape(i, 2, t) * modes.shape(j, 2, t));
            if i != j && kij.abs() < 1e-12 * kii {
                continue;
            }
            out.push((bm.coords[i], bm.coords[j], ei / l.powi(3) * kij));
        }
    }
    out
}

/// Binds the point masses: those fixed in a rigid frame join its inertia; those on a
/// beam are more weighted points of the beam's features. With `compress` they join the
/// beam's Gram matrix (its element, pushed first), which is then factored into feature
/// points; without, each is an element of its own.
fn point_masses(
    model: &ModelSpec,
    geoms: &[BeamGeom],
    ev: &mut Evaluator<'_>,
    compress: bool,
    rigid: &mut [Inertia],
    elements: &mut Vec<Element>,
) {
    for pm in &model.point_masses {
        let frame = model.bodies[pm.body].frame;
        let m = ev.eval(pm.mass);
        match &pm.at {
            Location::Rigid(at) => {
                let at = vec3(ev, at);
                rigid[frame].add_point(m, 1.0, at);
            }
            Location::Material { beam, x } => {
                let (geom, feat, _) = material(model, geoms, ev, *beam, *x);
                if compress {
                    if let Kind::Points { weights, feats, .. } = &mut elements[*beam].kind {
                        weights.push(m);
                        feats.extend_from_slice(&feat);
                    }
                } else {
                    elements.push(Element {
                        frame,
                        local: geom.coords.clone(),
                        kind: Kind::Points {
                            geom,
                            weights: vec![m],
                            feats: feat,
                        },
                    });
                }
            }
        }
    }
    if compress {
        for el in &mut elements[..model.beams.len()] {
            if let Kind::Points {
                geom,
                weights,
                feats,
            } = &mut el.kind
            {
                (*weights, *feats) = feature_points(weights, feats, geom.stride);
            }
        }
    }
}

/// A slider absorber, bound: its base point, its direction and its coordinates.
fn absorber_element(
    model: &ModelSpec,
    geoms: &[BeamGeom],
    ev: &mut Evaluator<'_>,
    ab: &Absorber,
) -> Result<Element, String> {
    let (base, slope, mut local) = match &ab.at {
        Location::Rigid(at) => (Base::Rigid(vec3(ev, at)), None, Vec::new()),
        Location::Material { beam, x } => {
            let (geom, feat, slope) = material(model, geoms, ev, *beam, *x);
            let local = geom.coords.clone();
            let bm = &model.beams[*beam];
            (
                Base::Beam { geom, feat },
                Some((bm.axis, bm.deflection, slope)),
                local,
            )
        }
    };
    let dir = match (ab.axis, slope) {
        (Some(axis), _) => Direction::Fixed(V3(axis)),
        (None, Some((axis, defl, slope))) => Direction::Normal { axis, defl, slope },
        (None, None) => {
            return Err(format!(
                "an absorber of model `{}` slides along the normal of a rigid body",
                model.name
            ));
        }
    };
    local.push(ab.coord);
    Ok(Element {
        frame: model.bodies[ab.body].frame,
        local,
        kind: Kind::Slider {
            mass: ev.eval(ab.mass),
            base,
            offset: ev.eval(ab.offset),
            dir,
            coord: ab.coord,
        },
    })
}

/// The runtime formulas, the generalized forces `(coordinate, formula)` and the loads.
type StateFormulas = (Formulas, Vec<(usize, Expr)>, Vec<LoadData>);

/// The state formulas of a model (generalized forces and load components), copied into
/// a runtime [`Formulas`] with the parameters' `values` folded in.
fn state_formulas(
    model: &ModelSpec,
    geoms: &[BeamGeom],
    values: &[f64],
    ev: &mut Evaluator<'_>,
) -> Result<StateFormulas, String> {
    let coords: Vec<&str> = model.coords.iter().map(|c| c.name.as_str()).collect();
    let mut formulas = Formulas::new(&coords, model.inputs.len(), &[]);
    let mut import = Import::new(model, values, &formulas);
    let mut gen_forces = Vec::new();
    for &(c, e) in &model.gen_forces {
        gen_forces.push((c, import.copy(&mut formulas, e)?));
    }
    let mut loads = Vec::new();
    for ld in &model.loads {
        let mut force = [ld.force[0]; 3];
        let mut torque = [ld.torque[0]; 3];
        for k in 0..3 {
            force[k] = import.copy(&mut formulas, ld.force[k])?;
            torque[k] = import.copy(&mut formulas, ld.torque[k])?;
        }
        let beam = match &ld.location {
            Location::Rigid(_) => None,
            Location::Material { beam, x } => {
                let (geom, feat, slope) = material(model, geoms, ev, *beam, *x);
                let bm = &model.beams[*beam];
                let mut turns: Vec<(usize, Vec<(usize, f64)>)> = bm
                    .planes()
                    .into_iter()
                    .map(|d| {
                        let (normal, _) = bm.normal(d);
                        let s = turn_slopes(bm, &slope, normal);
                        (normal, bm.coords.iter().copied().zip(s).collect())
                    })
                    .collect();
                if let Some(t) = twist_coefficients(bm, ev, *x) {
                    turns.push((bm.axis, t));
                }
                Some(BeamLoad {
                    geom,
                    feat,
                    turns,
                    section: ld.section,
                })
            }
        };
        loads.push(LoadData {
            frame: model.bodies[ld.body].frame,
            // On a beam the point is found at each evaluation (it moves).
            at: if beam.is_some() {
                V3::ZERO
            } else {
                vec3(ev, &ld.at)
            },
            components_in: (ld.frame != ld.body).then(|| model.bodies[ld.frame].frame),
            force,
            torque,
            beam,
        });
    }
    Ok((formulas, gen_forces, loads))
}

/// The torsion modes of `bm` at abscissa `x`: `(coordinate, χ_k(x/l))`, if it twists.
fn twist_coefficients(bm: &Beam, ev: &mut Evaluator<'_>, x: Expr) -> Option<Vec<(usize, f64)>> {
    let t = bm.torsion.as_ref()?;
    let xi = ev.eval(x) / ev.eval(bm.length);
    Some(
        (t.coords.iter().enumerate())
            .map(|(k, &c)| (c, kanegen_frontend::model::Torsion::shape(k, xi)))
            .collect(),
    )
}

/// The slopes `±φ_k'(x)` of the modes of `bm` that turn its section about the body axis
/// `normal` (signed as the turn about `+e_normal`), zero for the other plane's modes.
fn turn_slopes(bm: &Beam, slope: &[f64], normal: usize) -> Vec<f64> {
    (0..slope.len())
        .map(|k| match bm.normal(bm.mode_axis[k]) {
            (nk, positive) if nk == normal => {
                if positive {
                    slope[k]
                } else {
                    -slope[k]
                }
            }
            _ => 0.0,
        })
        .collect()
}

/// The material point of beam `beam` at abscissa `x` as the generator writes it: its
/// features and the slopes `φ_i'(x)`.
fn material(
    model: &ModelSpec,
    geoms: &[BeamGeom],
    ev: &mut Evaluator<'_>,
    beam: usize,
    x: Expr,
) -> (BeamGeom, Vec<f64>, Vec<f64>) {
    let bm = &model.beams[beam];
    let geom = &geoms[beam];
    let modes = &bm.shapes;
    let n = modes.len();
    let l = ev.eval(bm.length);
    let x0 = ev.eval(x);
    let mut feat = vec![0.0; geom.stride];
    feat[0] = 1.0;
    feat[1] = x0;
    let mut slope = vec![0.0; n];
    if x == bm.length {
        // At the tip, as the generator writes it: tip-normalized shapes are exactly 1.
        for i in 0..n {
            feat[2 + i] = match modes.normalization {
                kanegen_frontend::shapes::Normalization::Tip => 1.0,
                kanegen_frontend::shapes::Normalization::Mass => modes.shape(i, 0, 1.0),
            };
            slope[i] = modes.shape(i, 1, 1.0) / l;
        }
        if geom.fore {
            for i in 0..n {
                for j in (i..n).filter(|&j| bm.same_plane(i, j)) {
                    feat[geom.pair[i * n + j]] = modes.foreshortening(i, j, 1.0) / l;
                }
            }
        }
    } else {
        let xi = x0 / l;
        for i in 0..n {
            feat[2 + i] = modes.shape(i, 0, xi);
            slope[i] = modes.shape(i, 1, xi) / l;
        }
        if geom.fore {
            for i in 0..n {
                for j in (i..n).filter(|&j| bm.same_plane(i, j)) {
                    feat[geom.pair[i * n + j]] = modes.foreshortening(i, j, xi) / l;
                }
            }
        }
    }
    (geom.clone(), feat, slope)
}

/// The composite-rule points of a beam of length `l` and mass `m`: weights and features
/// in physical units.
fn beam_points(modes: &Shapes, geom: &BeamGeom, l: f64, m: f64) -> (Vec<f64>, Vec<f64>) {
    let n = modes.len();
    let stride = geom.stride;
    let rule = Shapes::composite_rule();
    // Dimensionless features [1, ξ, Φ_i(ξ), C_ij(ξ)] at the nodes, with weights h w; the
    // C_ij accumulated along the nodes exactly as the generator's tables are.
    let xs: Vec<f64> = rule.iter().map(|r| r.0).collect();
    let fore = if geom.fore {
        modes.foreshortening_table(&xs)
    } else {
        Vec::new()
    };
    let mut weights = Vec::with_capacity(rule.len());
    let mut feats = Vec::with_capacity(rule.len() * stride);
    for (k, &(xi, w)) in rule.iter().enumerate() {
        weights.push(w);
        feats.push(1.0);
        feats.push(xi);
        for i in 0..n {
            feats.push(modes.shape(i, 0, xi));
        }
        if geom.fore {
            feats.extend_from_slice(&fore[k]);
        }
    }
    debug_assert_eq!(feats.len(), weights.len() * stride);
    // To physical units: x = l ξ, B_ij = C_ij / l, weights times the mass.
    for w in &mut weights {
        *w *= m;
    }
    for row in feats.chunks_mut(stride) {
        row[1] *= l;
        for c in &mut row[2 + n..] {
            *c /= l;
        }
        // Modes in different planes do not shorten the beam together.
        if geom.fore {
            for i in 0..n {
                for j in (i..n).filter(|&j| geom.mode_axis[i] != geom.mode_axis[j]) {
                    row[geom.pair[i * n + j]] = 0.0;
                }
            }
        }
    }
    (weights, feats)
}

/// Weighted points `(d_j, f_j)` with `Σ_j d_j f_j f_jᵀ = Σ_k w_k f_k f_kᵀ` (to rounding),
/// by the diagonally pivoted `L D Lᵀ` of the unit-diagonal scaled Gram matrix.
fn feature_points(weights: &[f64], feats: &[f64], stride: usize) -> (Vec<f64>, Vec<f64>) {
    let f = stride;
    let mut g = vec![0.0; f * f];
    for (w, row) in weights.iter().zip(feats.chunks(f)) {
        for a in 0..f {
            for b in 0..f {
                g[a * f + b] += w * row[a] * row[b];
            }
        }
    }
    let scale: Vec<f64> = (0..f).map(|a| g[a * f + a].sqrt()).collect();
    for a in 0..f {
        for b in 0..f {
            let s = scale[a] * scale[b];
            g[a * f + b] = if s > 0.0 { g[a * f + b] / s } else { 0.0 };
        }
    }
    let mut out_w = Vec::new();
    let mut out_f = Vec::new();
    let mut col = vec![0.0; f];
    for _ in 0..f {
        let (p, d) = (0..f)
            .map(|a| (a, g[a * f + a]))
            .fold(
                (0, f64::NEG_INFINITY),
                |best, x| if x.1 > best.1 { x } else { best },
            );
        if d <= PIVOT_TOL {
            break;
        }
        for a in 0..f {
            col[a] = g[a * f + p] / d;
        }
        for a in 0..f {
            for b in 0..f {
                g[a * f + b] -= d * col[a] * col[b];
            }
        }
        out_w.push(d);
        out_f.extend((0..f).map(|a| scale[a] * col[a]));
    }
    (out_w, out_f)
}

fn vec3(ev: &mut Evaluator<'_>, e: &[Expr; 3]) -> V3 {
    V3([ev.eval(e[0]), ev.eval(e[1]), ev.eval(e[2])])
}
