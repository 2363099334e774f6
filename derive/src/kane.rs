//! Kane's equations `M(q) q̈ = f(q, q̇, t)` for a tree of rigid bodies, with the
//! coordinate rates as generalized speeds (Kane & Levinson, 1985).
//!
//! Kane's generalized inertia force for speed `u_r` is `F*_r = -Σ_b (v_b,r · m_b a_b +
//! ω_b,r · (I_b α_b + ω_b × I_b ω_b))` over all bodies `b`. For a tree, every body that
//! moves with `u_r` lies in the subtree of the elementary frame that carries the degree of
//! freedom, and its partial twist is that frame's constant axis `S_r` carried to the body.
//! The sum over bodies can therefore be taken first, recursively from the leaves: the
//! coefficients of `u̇` give the mass matrix entries `w_rs = S_rᵀ Iᶜ S_s` through composite
//! inertias `Iᶜ`, and the rest gives the velocity-product (and gravity) terms through the
//! bodies' inertia wrenches carried to each frame. This is the composite-rigid-body and
//! Newton-Euler arrangement of the same sums (Featherstone, 2008), built symbolically in
//! each frame's own coordinates so that no product of rotation matrices is ever expanded.
//! Generalized active forces of springs, dashpots and coordinate inputs add directly;
//! those of body loads enter as external wrenches, i.e. through the same partial twists.
//!
//! Beams, point masses and absorbers are elements that move relative to their frames
//! (their own rows of `M` and bias, and their couplings with the joints below). A frame
//! that follows a beam's material point (the first frame of a joint mounted on a beam)
//! moves relative to its parent by the beam's modal coordinates: its partial twists are
//! `(φ_k' e_normal, Rᵀ ∂ρ/∂u_k)`, coordinate-dependent, and its forward step adds `ρ̇`,
//! `ρ̈` and the section's turn rate; every pass sees a frame only through its list of
//! partial twists (`Partial`).

use crate::mass_integrals::MassIntegrals;
use kanegen_frontend::geometry::{
    Mat3, Vec3, cross, dot, ident, mat_mul, mat_t_vec, mat_vec, scale, sub, sym_mat_vec, vec_add,
};
use kanegen_frontend::model::{BodyId, Constants, DofKind, Element, Frame, Location, ModelSpec};
use kanegen_frontend::symbolic::{Expr, ExprArena, Func, Op, Symbol};

/// The derived equations of one model; every expression lives in the model's arena.
#[derive(Clone)]
pub struct Equations {
    /// The kinematic equations `q̇ = N(q) u`, length `n_q` (the speed itself for a rate).
    pub kinematics: Vec<Expr>,
    /// `M(q)`, symmetric, `n_u × n_u`: the coefficients `w_ij` of `u̇_j` in equation `i`.
    pub mass_matrix: Vec<Vec<Expr>>,
    /// `f(q, q̇, t, inputs)`, length `n_q`: generalized active forces minus the
    /// velocity-product part of the generalized inertia forces.
    pub forcing: Vec<Expr>,
    /// The generalized forces of the force elements written on each coordinate (its
    /// springs, dampers, modal stiffness and `forces` entries), without the loads on
    /// bodies, gravity and the inertia terms: what acts "in" each joint.
    pub coordinate_forces: Vec<Expr>,
    /// Kinetic energy.
    pub kinetic_energy: Expr,
    /// Potential energy (springs and gravity).
    pub potential_energy: Expr,
    /// Position of each named point, in ground (`N`) coordinates.
    pub point_positions: Vec<Vec3>,
    /// Velocity of each named point in `N`, in `N` coordinates.
    pub point_velocities: Vec<Vec3>,
    /// Acceleration of each named point in `N`, in `N` coordinates, in terms of `q, q̇, q̈`.
    pub point_accelerations: Vec<Vec3>,
    /// Rotation `R_N←body` of each body but the ground (body order), row-major.
    pub body_rotations: Vec<[Vec3; 3]>,
    /// Angular velocity of each body but the ground in `N`, `N` coordinates.
    pub body_angular_velocities: Vec<Vec3>,
    /// The dependent speeds of a constrained model (in constraint order), of the
    /// coordinates, the independent speeds and time; empty without constraints.
    pub dependent_speeds: Vec<Expr>,
    /// The constraint forces `λ` (the multipliers of `Bᵀ λ` in `M u̇ = f + Bᵀ λ`), of the
    /// state and the independent speeds' rates; empty without constraints.
    pub constraint_forces: Vec<Expr>,
    /// The configuration constraints `φ(q)` (closed loops), in the order of
    /// [`ModelSpec::position_constraints`].
    pub position_constraints: Vec<Expr>,
    /// `∂φ_i/∂q_Dj` (row-major), `q_D` the coordinates they determine.
    pub position_jacobian: Vec<Expr>,
}

/// Spatial inertia about a frame origin, in that frame's coordinates: mass, first moment
/// `h = m c`, and the inertia tensor about the origin.
#[derive(Clone, Copy)]
struct Inertia {
    m: Expr,
    h: Vec3,
    i: Mat3,
}

impl Inertia {
    fn zero(a: &mut ExprArena) -> Inertia {
        let z = a.zero();
        Inertia {
            m: z,
            h: [z; 3],
            i: [[z; 3]; 3],
        }
    }

    fn add(&self, a: &mut ExprArena, o: &Inertia) -> Inertia {
        let mut i = self.i;
        for (r, row) in i.iter_mut().enumerate() {
            for (c, x) in row.iter_mut().enumerate() {
                *x = a.add(*x, o.i[r][c]);
            }
        }
        Inertia {
            m: a.add(self.m, o.m),
            h: vec_add(a, &self.h, &o.h),
            i,
        }
    }

    /// The same inertia about the parent frame's origin, in parent coordinates, for a
    /// frame at offset `d` with rotation `rot` (frame → parent).
    fn to_parent(self, a: &mut ExprArena, rot: &Mat3, d: &Vec3) -> Inertia {
        let hr = mat_vec(a, rot, &self.h);
        // R I Rᵀ, computed as R (R Iᵀ)ᵀ to reuse mat_mul.
        let ri = mat_mul(a, rot, &self.i);
        let mut rirt = [[a.zero(); 3]; 3];
        for r in 0..3 {
            for c in 0..3 {
                let terms: Vec<Expr> = (0..3).map(|k| a.mul(ri[r][k], rot[c][k])).collect();
                rirt[r][c] = a.add_all(&terms);
            }
        }
        let dd = dot(a, d, d);
        let hd = dot(a, &hr, d);
        let two = a.int(2);
        let mut i = rirt;
        for r in 0..3 {
            for c in 0..3 {
                // + m (|d|² δ − d dᵀ) + 2 (h·d) δ − h dᵀ − d hᵀ
                let mut terms = vec![i[r][c]];
                let mdd = a.mul_all(&[self.m, d[r], d[c]]);
                terms.push(a.neg(mdd));
                let hdt = a.mul(hr[r], d[c]);
                terms.push(a.neg(hdt));
                let dht = a.mul(d[r], hr[c]);
                terms.push(a.neg(dht));
                if r == c {
                    terms.push(a.mul(self.m, dd));
                    terms.push(a.mul(two, hd));
                }
                i[r][c] = a.add_all(&terms);
            }
        }
        let md = scale(a, self.m, d);
        Inertia {
            m: self.m,
            h: vec_add(a, &hr, &md),
            i,
        }
    }
}

/// Moves a wrench (moment about the frame origin, force), frame → parent coordinates.
fn wrench_to_parent(a: &mut ExprArena, rot: &Mat3, d: &Vec3, n: &Vec3, f: &Vec3) -> (Vec3, Vec3) {
    let fp = mat_vec(a, rot, f);
    let np = mat_vec(a, rot, n);
    let dxf = cross(a, d, &fp);
    (vec_add(a, &np, &dxf), fp)
}

/// Velocities and accelerations of every frame, each in its own coordinates.
struct Kinematics {
    /// Angular velocity in `N`.
    omega: Vec<Vec3>,
    /// Velocity of the origin in `N`.
    vel: Vec<Vec3>,
    /// Angular acceleration in `N`.
    alpha: Vec<Vec3>,
    /// Acceleration of the origin in `N`.
    acc: Vec<Vec3>,
}

/// The forward recursion from the ground outwards. Accelerations include the `q̈` terms
/// when `qdd` is given (else they are the bias accelerations); `gravity` makes the ground
/// accelerate upwards, which adds the weight to every inertia force.
fn forward(
    frames: &[Frame],
    a: &mut ExprArena,
    state: &State,
    qdd: Option<&[Expr]>,
    gravity: Option<Vec3>,
) -> Kinematics {
    // q → q̇ (and u → u̇ for true accelerations), for the frames that follow beams.
    let (first, qd) = (&state.first, &state.qd);
    let mut rates = first.clone();
    if let Some(qdd) = qdd {
        rates.extend(state.speeds.iter().zip(qdd).map(|(&s, &x)| (s, x)));
    }
    let nf = frames.len();
    let z = a.zero();
    let zero3 = [z; 3];
    let mut omega = vec![zero3; nf];
    let mut vel = vec![zero3; nf];
    let mut alpha = vec![zero3; nf];
    let mut acc = vec![zero3; nf];
    if let Some(g) = gravity {
        acc[0] = [a.neg(g[0]), a.neg(g[1]), a.neg(g[2])];
    }
    for i in 1..nf {
        let f = &frames[i];
        let p = f.parent;
        let (rot, d) = (f.rot, f.trans);
        let (wp, vp, ap, lp) = (omega[p], vel[p], alpha[p], acc[p]);
        let wxd = cross(a, &wp, &d);
        let mut vt = vec_add(a, &vp, &wxd);
        let alpha_d = cross(a, &ap, &d);
        let w_wxd = cross(a, &wp, &wxd);
        let mut at = vec_add(a, &lp, &alpha_d);
        at = vec_add(a, &at, &w_wxd);
        let mut w = mat_t_vec(a, &rot, &wp);
        let mut al = mat_t_vec(a, &rot, &ap);
        if let Some(m) = &f.mount {
            // The material point moves in the beam's frame (ρ̇, ρ̈), and the section turns
            // about e_normal at the rate of the slope.
            let rd = d.map(|e| a.time_derivative(e, first));
            let rdd = rd.map(|e| a.time_derivative(e, &rates));
            vt = vec_add(a, &vt, &rd);
            let two = a.int(2);
            let wxr = cross(a, &wp, &rd);
            let cor = scale(a, two, &wxr);
            at = vec_add(a, &at, &cor);
            at = vec_add(a, &at, &rdd);
            let z = a.zero();
            let mut rate = [z; 3];
            rate[m.normal] = a.time_derivative(m.angle, first);
            let wxr = cross(a, &w, &rate);
            al = vec_add(a, &al, &wxr);
            if qdd.is_some() {
                let mut acc = [z; 3];
                acc[m.normal] = a.time_derivative(rate[m.normal], &rates);
                al = vec_add(a, &al, &acc);
            }
            w = vec_add(a, &w, &rate);
        }
        // Terms of a body velocity's motion, in the frame's own coordinates.
        let mut own_acc = None;
        if let Some(sp) = &f.spin {
            // The relative angular velocity (u_a, u_b, u_c) in the frame's coordinates.
            let rate = sp.speeds.map(|k| qd[k]);
            let w0 = w;
            let wxr = cross(a, &w, &rate);
            al = vec_add(a, &al, &wxr);
            if let Some(v) = qdd {
                let x = sp.speeds.map(|k| v[k]);
                al = vec_add(a, &al, &x);
            }
            w = vec_add(a, &w, &rate);
            // The origin's velocity v in the frame: R v relative to the parent, and the
            // acceleration 2 (Rᵀ ω_p) × v + ω_rel × v + v̇ in the frame.
            if let Some((_, ls)) = sp.lin {
                let v = ls.map(|k| qd[k]);
                let rv = mat_vec(a, &rot, &v);
                vt = vec_add(a, &vt, &rv);
                let two = a.int(2);
                let c = cross(a, &w0, &v);
                let cor = scale(a, two, &c);
                let rel = cross(a, &rate, &v);
                let mut x = vec_add(a, &cor, &rel);
                if let Some(vd) = qdd {
                    let acc = ls.map(|k| vd[k]);
                    x = vec_add(a, &x, &acc);
                }
                own_acc = Some(x);
            }
        }
        if let Some(dof) = &f.dof {
            let axis = dof.axis.map(|c| a.float(c));
            let rate = scale(a, qd[dof.speed], &axis);
            let accel = qdd.map(|v| scale(a, v[dof.speed], &axis));
            match dof.kind {
                DofKind::Rotation => {
                    let wxr = cross(a, &w, &rate);
                    al = vec_add(a, &al, &wxr);
                    if let Some(x) = accel {
                        al = vec_add(a, &al, &x);
                    }
                    w = vec_add(a, &w, &rate);
                }
                DofKind::Translation => {
                    vt = vec_add(a, &vt, &rate);
                    let two = a.int(2);
                    let wxr = cross(a, &wp, &rate);
                    let cor = scale(a, two, &wxr);
                    at = vec_add(a, &at, &cor);
                    if let Some(x) = accel {
                        at = vec_add(a, &at, &x);
                    }
                }
            }
        }
        omega[i] = w;
        alpha[i] = al;
        vel[i] = mat_t_vec(a, &rot, &vt);
        acc[i] = mat_t_vec(a, &rot, &at);
        if let Some(x) = own_acc {
            acc[i] = vec_add(a, &acc[i], &x);
        }
    }
    Kinematics {
        omega,
        vel,
        alpha,
        acc,
    }
}

/// The state symbols as the passes use them: each coordinate's rate from the kinematic
/// equations (`q_k → q̇_k(q, u)`, for time derivatives), the speeds' symbols and the
/// speeds as expressions.
struct State {
    first: Vec<(Symbol, Expr)>,
    speeds: Vec<Symbol>,
    qd: Vec<Expr>,
}

impl State {
    fn new(model: &ModelSpec, a: &mut ExprArena) -> State {
        State {
            first: (model.coords.iter().zip(&model.kinematics))
                .map(|(c, &k)| (c.q, k))
                .collect(),
            speeds: model.speeds.iter().map(|s| s.u).collect(),
            qd: model.speeds.iter().map(|s| a.sym(s.u)).collect(),
        }
    }
}

/// Derives Kane's equations of a model. The model is changed in two ways only: its arena
/// interns the new expressions, and the modal constants that the mass integrals create
/// join its registry of derived constants.
pub fn derive(model: &mut ModelSpec) -> Equations {
    let mut arena = std::mem::take(&mut model.arena);
    // The registry moves into the mass integrals for the derivation and back.
    let constants = std::mem::take(&mut model.derived);
    let (eq, constants) = Derivation::new(model, &mut arena, constants).run();
    model.arena = arena;
    model.derived = constants;
    let (mut eq, dep) = crate::constraints::reduce(model, eq);
    eq.dependent_speeds = dep.speeds;
    eq.constraint_forces = dep.forces;
    let pc = model.position_constraints();
    eq.position_constraints = pc.iter().map(|p| p.0).collect();
    for &(phi, _) in &pc {
        for &(_, c) in &pc {
            let q = model.coords[c].q;
            let d = model.arena.diff(phi, q);
            eq.position_jacobian.push(d);
        }
    }
    eq
}

/// An element (beam, point mass, absorber) moving relative to its frame, as the passes
/// need it.
struct ElementMotion<'m> {
    el: &'m Element,
    /// The frame it moves in.
    frame: usize,
    /// The speeds (rates) of the coordinates its position `ρ` depends on.
    speeds: Vec<usize>,
    /// `∂ρ/∂q_k` for each of `local`.
    d: Vec<Vec3>,
    /// `ρ̇`, the relative velocity.
    w: Vec3,
    /// `ρ̈` at `q̈ = 0`.
    rvv: Vec3,
}

/// Absolute rotations and positions of frames, formed on demand (gravity, points, loads)
/// and kept.
struct Placements {
    rot: Vec<Option<Mat3>>,
    pos: Vec<Option<Vec3>>,
}

impl Placements {
    fn new(a: &mut ExprArena, nf: usize) -> Self {
        let mut rot = vec![None; nf];
        let mut pos = vec![None; nf];
        rot[0] = Some(ident(a));
        pos[0] = Some([a.zero(); 3]);
        Placements { rot, pos }
    }

    /// `(R_N←i, origin of i in N)`.
    fn of(&mut self, a: &mut ExprArena, frames: &[Frame], i: usize) -> (Mat3, Vec3) {
        let zero3 = [a.zero(); 3];
        let mut chain = vec![i];
        while self.rot[*chain.last().unwrap_or(&0)].is_none() {
            let last = *chain.last().unwrap_or(&0);
            chain.push(frames[last].parent);
        }
        for &k in chain.iter().rev() {
            if self.rot[k].is_some() {
                continue;
            }
            let p = frames[k].parent;
            let (rp, op) = (
                self.rot[p].unwrap_or(ident(a)),
                self.pos[p].unwrap_or(zero3),
            );
            let r = mat_mul(a, &rp, &frames[k].rot);
            let off = mat_vec(a, &rp, &frames[k].trans);
            self.rot[k] = Some(r);
            self.pos[k] = Some(vec_add(a, &op, &off));
        }
        (
            self.rot[i].unwrap_or(ident(a)),
            self.pos[i].unwrap_or(zero3),
        )
    }
}

/// The state of one derivation: the model, its arena, and what the passes have formed.
/// The passes run in a fixed order ([`Derivation::run`]); each reads what earlier ones
/// left and adds its part.
struct Derivation<'m> {
    model: &'m ModelSpec,
    a: &'m mut ExprArena,
    n_q: usize,
    n_u: usize,
    /// Coordinates `q`, speeds `u`, as expressions.
    q: Vec<Expr>,
    qd: Vec<Expr>,
    /// The coordinates' rates and the speeds' symbols.
    state: State,
    /// Forward kinematics at `q̈ = 0` (gravity as an upward acceleration of the ground).
    kin: Kinematics,
    /// The partial twists of each frame relative to its parent.
    partials: Vec<Vec<Partial>>,
    /// Rigid and instantaneous element inertia of each frame, about its origin.
    inertia: Vec<Inertia>,
    integ: MassIntegrals,
    elems: Vec<ElementMotion<'m>>,
    placements: Placements,
    /// Inertia wrench (moment about the origin, force) of each frame less its loads.
    wn: Vec<Vec3>,
    wf: Vec<Vec3>,
    /// Velocity-product and gravity part of the generalized inertia forces.
    bias: Vec<Expr>,
    /// The generalized forces of loads on beams through the deflection of their points
    /// (the frames' partial velocities are in the wrenches).
    beam_loads: Vec<Expr>,
    /// The potential energy of the springs between points.
    spring_energy: Vec<Expr>,
    mass_matrix: Vec<Vec<Expr>>,
}

impl<'m> Derivation<'m> {
    fn new(model: &'m ModelSpec, a: &'m mut ExprArena, constants: Constants) -> Self {
        let (n_q, n_u) = (model.n_q(), model.n_u());
        let nf = model.frames.len();
        let z = a.zero();
        let state = State::new(model, a);
        let qd = state.qd.clone();
        let q: Vec<Expr> = model.coords.iter().map(|c| a.sym(c.q)).collect();
        let kin = forward(&model.frames, a, &state, None, model.gravity);
        let partials = model
            .frames
            .iter()
            .map(|f| frame_partials(a, f, model))
            .collect();
        let inertia = (0..nf).map(|_| Inertia::zero(a)).collect();
        let integ = MassIntegrals::new(&model.beams, &model.fields, constants);
        let placements = Placements::new(a, nf);
        Derivation {
            model,
            a,
            n_q,
            n_u,
            q,
            qd,
            state,
            kin,
            partials,
            inertia,
            integ,
            elems: Vec::new(),
            placements,
            wn: vec![[z; 3]; nf],
            wf: vec![[z; 3]; nf],
            bias: vec![z; n_u],
            beam_loads: vec![z; n_u],
            spring_energy: Vec::new(),
            mass_matrix: vec![vec![z; n_u]; n_u],
        }
    }

    /// All passes, in order; the equations and the registry with the new modal constants.
    fn run(mut self) -> (Equations, Constants) {
        self.body_inertias();
        self.element_motions();
        self.inertia_wrenches();
        self.applied_loads();
        self.element_inertia_forces();
        // Before the backward pass: it adds the sections' gyroscopic moment to the frames'.
        self.section_rotations();
        let composite = self.backward_pass();
        self.joint_mass_matrix(&composite);
        self.element_rows();
        self.point_springs();
        self.bushings();
        let (forcing, coordinate_forces) = self.forcing();
        let (kinetic_energy, potential_energy) = self.energies();
        let (point_positions, point_velocities, point_accelerations) = self.points();
        let (body_rotations, body_angular_velocities) = self.body_orientations();
        let eq = Equations {
            kinematics: self.model.kinematics.clone(),
            mass_matrix: self.mass_matrix,
            forcing,
            coordinate_forces,
            kinetic_energy,
            potential_energy,
            point_positions,
            point_velocities,
            point_accelerations,
            body_rotations,
            body_angular_velocities,
            dependent_speeds: Vec::new(),
            constraint_forces: Vec::new(),
            position_constraints: Vec::new(),
            position_jacobian: Vec::new(),
        };
        (eq, self.integ.into_constants())
    }

    /// Body inertias about their frame origins (parallel-axis theorem).
    fn body_inertias(&mut self) {
        let a = &mut *self.a;
        for body in self.model.bodies.iter().skip(1) {
            let c = body.com;
            let h = scale(a, body.mass, &c);
            let cc = dot(a, &c, &c);
            let mut io = body.inertia;
            for r in 0..3 {
                for k in 0..3 {
                    let mut terms = vec![io[r][k], a.mul_all(&[body.mass, c[r], c[k]])];
                    terms[1] = a.neg(terms[1]);
                    if r == k {
                        terms.push(a.mul(body.mass, cc));
                    }
                    io[r][k] = a.add_all(&terms);
                }
            }
            let own = Inertia {
                m: body.mass,
                h,
                i: io,
            };
            self.inertia[body.frame] = self.inertia[body.frame].add(a, &own);
        }
        // The inertia of a beam's cross-sections (rotary, polar), as far as they turn with
        // the frame: j l about each turning axis.
        for bm in &self.model.beams {
            let Some(si) = &bm.sections else { continue };
            let fi = self.model.bodies[bm.body].frame;
            let mut own = Inertia::zero(a);
            for &(k, jl) in &si.rigid {
                own.i[k][k] = a.add(own.i[k][k], jl);
            }
            self.inertia[fi] = self.inertia[fi].add(a, &own);
        }
    }

    /// Elements (beams, point masses, absorbers) move relative to their frames. Their
    /// instantaneous mass distribution joins the frame's inertia; what their relative
    /// motion adds is kept for the later passes.
    fn element_motions(&mut self) {
        let model = self.model;
        let coord_syms: Vec<Symbol> = model.coords.iter().map(|c| c.q).collect();
        for el in &model.elements {
            let a = &mut *self.a;
            let frame = model.bodies[el.body].frame;
            let rho = el.rho;
            let free: Vec<Symbol> = rho.iter().flat_map(|&e| a.free_symbols(e)).collect();
            let local: Vec<usize> = (0..self.n_q)
                .filter(|&k| free.contains(&coord_syms[k]))
                .collect();
            let d: Vec<Vec3> = local
                .iter()
                .map(|&k| rho.map(|e| a.diff(e, coord_syms[k])))
                .collect();
            let speeds: Vec<usize> = local.iter().map(|&k| model.speed_of(k)).collect();
            let mut w = [a.zero(); 3];
            for (j, &k) in speeds.iter().enumerate() {
                let t = scale(a, self.qd[k], &d[j]);
                w = vec_add(a, &w, &t);
            }
            let mut rvv = [a.zero(); 3];
            for (&k, &s) in local.iter().zip(&speeds) {
                let dw = w.map(|e| a.diff(e, coord_syms[k]));
                let t = scale(a, self.qd[s], &dw);
                rvv = vec_add(a, &rvv, &t);
            }
            let own = self.element_inertia(el);
            let a = &mut *self.a;
            self.inertia[frame] = self.inertia[frame].add(a, &own);
            self.elems.push(ElementMotion {
                el,
                frame,
                speeds,
                d,
                w,
                rvv,
            });
        }
    }

    /// The instantaneous inertia of an element about its frame origin: `∫ dm`, `∫ ρ dm`,
    /// `∫ (ρ·ρ I − ρ ρᵀ) dm`.
    fn element_inertia(&mut self, el: &Element) -> Inertia {
        let a = &mut *self.a;
        let rho = el.rho;
        let h = self.integ.integrate3(a, el, &rho);
        let rr = dot(a, &rho, &rho);
        let mut io = [[a.zero(); 3]; 3];
        for r in 0..3 {
            for c in 0..3 {
                let rc = a.mul(rho[r], rho[c]);
                let mut e = a.neg(rc);
                if r == c {
                    e = a.add(e, rr);
                }
                io[r][c] = self.integ.integrate(a, el, e);
            }
        }
        Inertia {
            m: el.mass,
            h,
            i: io,
        }
    }

    /// Inertia wrenches of the frames' rigid inertias at the bias accelerations, about
    /// the frame origins.
    fn inertia_wrenches(&mut self) {
        let a = &mut *self.a;
        let Kinematics {
            omega, alpha, acc, ..
        } = &self.kin;
        for i in 1..self.model.frames.len() {
            let ine = self.inertia[i];
            let (w, al, l) = (omega[i], alpha[i], acc[i]);
            let ml = scale(a, ine.m, &l);
            let axh = cross(a, &al, &ine.h);
            let wxh = cross(a, &w, &ine.h);
            let wwxh = cross(a, &w, &wxh);
            let f = vec_add(a, &ml, &axh);
            self.wf[i] = vec_add(a, &f, &wwxh);
            let ia = sym_mat_vec(a, &ine.i, &al);
            let iw = sym_mat_vec(a, &ine.i, &w);
            let wxiw = cross(a, &w, &iw);
            let hxa = cross(a, &ine.h, &l);
            let n = vec_add(a, &ia, &wxiw);
            self.wn[i] = vec_add(a, &n, &hxa);
        }
    }

    /// Body loads, subtracted from the inertia wrenches of their frames.
    fn applied_loads(&mut self) {
        let a = &mut *self.a;
        let model = self.model;
        for load in &model.loads {
            let fi = model.bodies[load.body].frame;
            let (force, torque) = if load.frame == load.body {
                (load.force, load.torque)
            } else {
                let (rb, _) = self.placements.of(a, &model.frames, fi);
                let (rl, _) = self
                    .placements
                    .of(a, &model.frames, model.bodies[load.frame].frame);
                let fnn = mat_vec(a, &rl, &load.force);
                let tn = mat_vec(a, &rl, &load.torque);
                (mat_t_vec(a, &rb, &fnn), mat_t_vec(a, &rb, &tn))
            };
            // Components in the deformed section's frame: turned as the section turns
            // (`Beam::section_turns`: by each plane's slope about its normal, then the twist).
            let turns: Vec<([f64; 3], Expr)> = match load.location {
                Location::Material { beam, x } => {
                    let q: Vec<Symbol> = model.coords.iter().map(|c| c.q).collect();
                    let turns = model.beams[beam].section_turns(a, &load.slope, x, &q);
                    (turns.into_iter())
                        .map(|(k, angle)| {
                            let mut e = [0.0; 3];
                            e[k] = 1.0;
                            (e, angle)
                        })
                        .collect()
                }
                Location::Rigid(_) => Vec::new(),
            };
            let (force, torque) = if load.section {
                let mut r = ident(a);
                for (e, angle) in &turns {
                    let t = kanegen_frontend::geometry::rotation(a, *e, *angle);
                    r = mat_mul(a, &r, &t);
                }
                (mat_vec(a, &r, &force), mat_vec(a, &r, &torque))
            } else {
                (force, torque)
            };
            let pxf = cross(a, &load.at, &force);
            let moment = vec_add(a, &torque, &pxf);
            self.wf[fi] = sub(a, &self.wf[fi], &force);
            self.wn[fi] = sub(a, &self.wn[fi], &moment);
            // On a beam the point also moves relative to the frame, and the cross-section
            // turns about the beam's normal n = axis × deflection by the slope: the
            // partial velocities ∂ρ/∂q_k and the partial angular velocities of the section,
            // `Σ_p R_1…R_(p−1) e_p ∂θ_p/∂q_k` over its turns, take the force and the torque.
            if let Location::Material { .. } = load.location {
                // The turns' axes in the beam's frame, and the torque on each.
                let mut r = ident(a);
                let mut on_axes = Vec::new();
                for (e, angle) in &turns {
                    let en = e.map(|c| a.float(c));
                    let axis = mat_vec(a, &r, &en);
                    on_axes.push((dot(a, &axis, &torque), *angle));
                    let t = kanegen_frontend::geometry::rotation(a, *e, *angle);
                    r = mat_mul(a, &r, &t);
                }
                for (k, c) in model.coords.iter().enumerate() {
                    let Some(sk) = c.speed else { continue };
                    let qk = model.coords[k].q;
                    let dr = load.at.map(|e| a.diff(e, qk));
                    let mut tk = Vec::new();
                    for &(tn, angle) in &on_axes {
                        let ds = a.diff(angle, qk);
                        tk.push(a.mul(ds, tn));
                    }
                    let tk = a.add_all(&tk);
                    let fk = dot(a, &dr, &force);
                    let term = a.add(fk, tk);
                    self.beam_loads[sk] = a.add(self.beam_loads[sk], term);
                }
            }
        }
    }

    /// Relative motion of the elements: Coriolis and relative-acceleration inertia forces.
    fn element_inertia_forces(&mut self) {
        let a = &mut *self.a;
        for em in &self.elems {
            let fi = em.frame;
            let wxw = cross(a, &self.kin.omega[fi], &em.w);
            let two = a.int(2);
            let cor = scale(a, two, &wxw);
            let extra = vec_add(a, &cor, &em.rvv);
            let f = self.integ.integrate3(a, em.el, &extra);
            let rxe = cross(a, &em.el.rho, &extra);
            let n = self.integ.integrate3(a, em.el, &rxe);
            self.wf[fi] = vec_add(a, &self.wf[fi], &f);
            self.wn[fi] = vec_add(a, &self.wn[fi], &n);
        }
    }

    /// Backward pass: the bias generalized forces of the joint coordinates, and the
    /// composite inertias of the subtrees.
    fn backward_pass(&mut self) -> Vec<Inertia> {
        let a = &mut *self.a;
        let frames = &self.model.frames;
        let mut composite = self.inertia.clone();
        for i in (1..frames.len()).rev() {
            let f = &frames[i];
            for p in &self.partials[i] {
                let x = project(a, p, &self.wn[i], &self.wf[i]);
                self.bias[p.coord] = a.add(self.bias[p.coord], x);
            }
            let p = f.parent;
            if p != 0 {
                let (n, fo) = wrench_to_parent(a, &f.rot, &f.trans, &self.wn[i], &self.wf[i]);
                self.wn[p] = vec_add(a, &self.wn[p], &n);
                self.wf[p] = vec_add(a, &self.wf[p], &fo);
                let moved = composite[i].to_parent(a, &f.rot, &f.trans);
                composite[p] = composite[p].add(a, &moved);
            }
        }
        composite
    }

    /// Mass matrix of the joint coordinates (and of the modal coordinates a frame mounted
    /// on a beam moves with): for each partial twist of a frame, the composite-inertia
    /// wrench of its unit motion, projected on the frame's own partial twists and carried
    /// up the tree onto every ancestor's.
    fn joint_mass_matrix(&mut self, composite: &[Inertia]) {
        let a = &mut *self.a;
        let frames = &self.model.frames;
        let mm = &mut self.mass_matrix;
        for (i, &ine) in composite.iter().enumerate().skip(1) {
            for (j, pj) in self.partials[i].iter().enumerate() {
                let ci = pj.coord;
                // The wrench of the unit twist (ω, v): (I ω + h × v, m v + ω × h).
                let iw = sym_mat_vec(a, &ine.i, &pj.ang);
                let hv = cross(a, &ine.h, &pj.lin);
                let mut n = vec_add(a, &iw, &hv);
                let mv = scale(a, ine.m, &pj.lin);
                let wh = cross(a, &pj.ang, &ine.h);
                let mut fo = vec_add(a, &mv, &wh);
                for pl in &self.partials[i][..=j] {
                    let x = project(a, pl, &n, &fo);
                    add_sym(a, mm, pl.coord, ci, x);
                }
                let mut k = i;
                while frames[k].parent != 0 {
                    let fk = &frames[k];
                    (n, fo) = wrench_to_parent(a, &fk.rot, &fk.trans, &n, &fo);
                    k = fk.parent;
                    for pk in &self.partials[k] {
                        let x = project(a, pk, &n, &fo);
                        // A coordinate that moves two frames of one chain (the two turns
                        // of a mount on a beam bending in two planes) has both cross
                        // terms S_jᵀ I S_k and S_kᵀ I S_j on its diagonal.
                        let x = if pk.coord == ci {
                            let two = a.int(2);
                            a.mul(two, x)
                        } else {
                            x
                        };
                        add_sym(a, mm, pk.coord, ci, x);
                    }
                }
            }
        }
    }

    /// Rows of the elements' own coordinates: their mass matrix entries with each other
    /// and, through the wrench of a unit relative acceleration carried up the tree, with
    /// every joint DOF below them; and their velocity-product (and gravity) terms.
    fn element_rows(&mut self) {
        let a = &mut *self.a;
        let frames = &self.model.frames;
        let mm = &mut self.mass_matrix;
        for em in &self.elems {
            let (el, fi) = (em.el, em.frame);
            let (om, al, ac) = (self.kin.omega[fi], self.kin.alpha[fi], self.kin.acc[fi]);
            // Bias acceleration of the element's mass: a_F + α×ρ + ω×(ω×ρ) + 2ω×ρ̇ + ρ̈.
            let axr = cross(a, &al, &el.rho);
            let wxr = cross(a, &om, &el.rho);
            let wwxr = cross(a, &om, &wxr);
            let wxw = cross(a, &om, &em.w);
            let two = a.int(2);
            let cor = scale(a, two, &wxw);
            let mut ab = vec_add(a, &ac, &axr);
            ab = vec_add(a, &ab, &wwxr);
            ab = vec_add(a, &ab, &cor);
            ab = vec_add(a, &ab, &em.rvv);
            for (j, &k) in em.speeds.iter().enumerate() {
                for (l, &kl) in em.speeds.iter().enumerate() {
                    let e = dot(a, &em.d[j], &em.d[l]);
                    let v = self.integ.integrate(a, el, e);
                    mm[k][kl] = a.add(mm[k][kl], v);
                }
                let v = self.integ.integrate_dot(a, el, &em.d[j], &ab);
                self.bias[k] = a.add(self.bias[k], v);
                let mut fo = self.integ.integrate3(a, el, &em.d[j]);
                let rxd = cross(a, &el.rho, &em.d[j]);
                let mut n = self.integ.integrate3(a, el, &rxd);
                let mut f = fi;
                loop {
                    for pk in &self.partials[f] {
                        let x = project(a, pk, &n, &fo);
                        add_sym(a, mm, pk.coord, k, x);
                    }
                    if f == 0 || frames[f].parent == 0 {
                        break;
                    }
                    (n, fo) = wrench_to_parent(a, &frames[f].rot, &frames[f].trans, &n, &fo);
                    f = frames[f].parent;
                }
            }
        }
    }

    /// The rotary inertia `j` of beams' cross-sections beyond the frames' (Rayleigh):
    /// a section at `x` turns relative to the frame by `θ = Σ φ_i'(x) u_i` about its
    /// plane's normal `n`, so its angular momentum is `j (ω·n + θ̇) n`. Its rate gives the
    /// mass matrix `j ∫ φ_r' φ_s'` between modes of a plane, the wrench `j (∫ φ_r') n` of a
    /// unit modal acceleration carried to every joint below, the modes' bias
    /// `j (∫ φ_r') α·n`, and the frame's gyroscopic moment `j (Σ ∫φ_i' u̇_i) ω × n`.
    fn section_rotations(&mut self) {
        let a = &mut *self.a;
        let model = self.model;
        let frames = &model.frames;
        for bm in &model.beams {
            let Some(si) = &bm.sections else { continue };
            let fi = model.bodies[bm.body].frame;
            let (om, al) = (self.kin.omega[fi], self.kin.alpha[fi]);
            for &(r, s, x) in &si.pairs {
                let (r, s) = (model.speed_of(r), model.speed_of(s));
                add_sym(a, &mut self.mass_matrix, r, s, x);
            }
            let mut gyro = [a.zero(); 3];
            for t in &si.turns {
                let nv = t.axis.map(|c| a.float(c));
                let jt = a.mul(t.inertia, t.sum);
                let an = dot(a, &al, &nv);
                let b = a.mul(jt, an);
                let ts = model.speed_of(t.coord);
                self.bias[ts] = a.add(self.bias[ts], b);
                let rate = a.mul(jt, self.qd[ts]);
                let wxn = cross(a, &om, &nv);
                let g = scale(a, rate, &wxn);
                gyro = vec_add(a, &gyro, &g);
                // The unit modal acceleration's moment, carried to every joint below.
                let mut wn = scale(a, jt, &nv);
                let mut wf = [a.zero(); 3];
                let mut f = fi;
                loop {
                    for pk in &self.partials[f] {
                        let x = project(a, pk, &wn, &wf);
                        add_sym(a, &mut self.mass_matrix, pk.coord, ts, x);
                    }
                    if f == 0 || frames[f].parent == 0 {
                        break;
                    }
                    (wn, wf) = wrench_to_parent(a, &frames[f].rot, &frames[f].trans, &wn, &wf);
                    f = frames[f].parent;
                }
            }
            self.wn[fi] = vec_add(a, &self.wn[fi], &gyro);
        }
    }

    /// Generalized active forces on coordinates (springs, dashpots, coordinate inputs,
    /// coupling stiffness), less the bias: the forcing vector.
    fn forcing(&mut self) -> (Vec<Expr>, Vec<Expr>) {
        let a = &mut *self.a;
        let model = self.model;
        let (q, qd) = (&self.q, &self.qd);
        let mut active = vec![a.zero(); self.n_u];
        for s in &model.springs {
            let dq = a.sub(q[s.coord], s.rest);
            let f = a.mul(s.k, dq);
            let r = model.speed_of(s.coord);
            active[r] = a.sub(active[r], f);
        }
        for d in &model.dampers {
            let f = a.mul(d.c, qd[d.speed]);
            active[d.speed] = a.sub(active[d.speed], f);
        }
        for &(c, e) in &model.gen_forces {
            active[c] = a.add(active[c], e);
        }
        for &(i, j, k) in &model.stiffness {
            let f = a.mul(k, q[j]);
            let r = model.speed_of(i);
            active[r] = a.sub(active[r], f);
        }
        let forcing = (0..self.n_u)
            .map(|r| {
                let f = a.sub(active[r], self.bias[r]);
                a.add(f, self.beam_loads[r])
            })
            .collect();
        (forcing, active)
    }

    /// The position (ground coordinates) and velocity of a point `at` of a body's frame
    /// (on a beam the material point, which moves in the frame), with the frame's rotation
    /// `R_N←frame` and the point's velocity relative to the frame, `ṗ` (frame coordinates).
    fn point_state(&mut self, body: BodyId, at: &Vec3) -> (Vec3, Vec3, Mat3, Vec3) {
        let a = &mut *self.a;
        let model = self.model;
        let fi = model.bodies[body].frame;
        let (r, o) = self.placements.of(a, &model.frames, fi);
        let rp = mat_vec(a, &r, at);
        let pos = vec_add(a, &o, &rp);
        let pd = at.map(|e| a.time_derivative(e, &self.state.first));
        let wxp = cross(a, &self.kin.omega[fi], at);
        let vb = vec_add(a, &self.kin.vel[fi], &wxp);
        let vb = vec_add(a, &vb, &pd);
        let vel = mat_vec(a, &r, &vb);
        (pos, vel, r, pd)
    }

    /// Springs between points: the tension `T = k (L − rest) + c L̇` (or the spring's own
    /// law of the stretch and its rate) along the unit vector `e` from end 1 to end 2 gives
    /// `F_r = −T e · (∂v₂/∂q̇_r − ∂v₁/∂q̇_r)`, and the energy `½ k (L − rest)²` (or the
    /// law's).
    fn point_springs(&mut self) {
        let model = self.model;
        for s in &model.point_springs {
            let (p1, v1, _, _) = self.point_state(s.ends[0].0, &s.ends[0].1);
            let (p2, v2, _, _) = self.point_state(s.ends[1].0, &s.ends[1].1);
            let a = &mut *self.a;
            let d = sub(a, &p2, &p1);
            let dv = sub(a, &v2, &v1);
            let dd = dot(a, &d, &d);
            let len = a.func(Func::Sqrt, dd);
            let inv = a.pow(len, -1);
            let e = scale(a, inv, &d);
            let rate = dot(a, &e, &dv);
            let stretch = a.sub(len, s.rest);
            let (tension, energy) = match &s.law {
                Some(law) => {
                    let (vs, vr) = model.spring_vars;
                    let map: rustc_hash::FxHashMap<Symbol, Expr> =
                        [(vs, stretch), (vr, rate)].into_iter().collect();
                    let t = a.substitute(law.tension, &map);
                    let e = law.energy.map(|e| a.substitute(e, &map));
                    (t, e)
                }
                None => {
                    let ks = a.mul(s.k, stretch);
                    let cr = a.mul(s.c, rate);
                    let half = a.float(0.5);
                    let s2 = a.mul(stretch, stretch);
                    (a.add(ks, cr), Some(a.mul_all(&[half, s.k, s2])))
                }
            };
            for k in 0..self.n_u {
                let u = model.speeds[k].u;
                let partial = dv.map(|x| a.diff(x, u));
                let ep = dot(a, &e, &partial);
                let fk = a.mul(tension, ep);
                self.beam_loads[k] = a.sub(self.beam_loads[k], fk);
            }
            self.spring_energy.extend(energy);
        }
    }

    /// Bushings: their deflections `y = (δ, θ)` as functions of `q`, the energy
    /// `V = ½ Σ k_i y_i²` and the dissipation `½ Σ c_i ẏ_i²`; the generalized forces
    /// `−∂V/∂q_r − Σ_i c_i ẏ_i ∂y_i/∂q_r` (exactly the gradient of the energy).
    fn bushings(&mut self) {
        let model = self.model;
        for bu in &model.bushings {
            let a = &mut *self.a;
            let frames = &model.frames;
            let (f1, f2) = (
                model.bodies[bu.ends[0].0].frame,
                model.bodies[bu.ends[1].0].frame,
            );
            let (r1, o1) = self.placements.of(a, frames, f1);
            let (r2, o2) = self.placements.of(a, frames, f2);
            let p1 = mat_vec(a, &r1, &bu.ends[0].1);
            let p1 = vec_add(a, &o1, &p1);
            let p2 = mat_vec(a, &r2, &bu.ends[1].1);
            let p2 = vec_add(a, &o2, &p2);
            let d = sub(a, &p2, &p1);
            let delta = mat_t_vec(a, &r1, &d);
            // R = R_1ᵀ R_2 = Rx(α) Ry(β) Rz(γ): α = atan2(−R₂₃, R₃₃),
            // β = atan2(R₁₃, √(R₂₃² + R₃₃²)), γ = atan2(−R₁₂, R₁₁).
            let entry = |a: &mut ExprArena, i: usize, j: usize| {
                let t: Vec<Expr> = (0..3).map(|k| a.mul(r1[k][i], r2[k][j])).collect();
                a.add_all(&t)
            };
            let (r12, r11, r13) = (entry(a, 0, 1), entry(a, 0, 0), entry(a, 0, 2));
            let (r23, r33) = (entry(a, 1, 2), entry(a, 2, 2));
            let n23 = a.neg(r23);
            let alpha = a.op(Op::Atan2, &[n23, r33]);
            let s2 = a.mul(r23, r23);
            let s3 = a.mul(r33, r33);
            let ss = a.add(s2, s3);
            let cb = a.func(Func::Sqrt, ss);
            let beta = a.op(Op::Atan2, &[r13, cb]);
            let n12 = a.neg(r12);
            let gamma = a.op(Op::Atan2, &[n12, r11]);
            let y = [delta[0], delta[1], delta[2], alpha, beta, gamma];
            let rates = &self.state.first;
            let half = a.float(0.5);
            let mut pe = Vec::new();
            for ((&yi, &ki), &ci) in y.iter().zip(&bu.k).zip(&bu.c) {
                let y2 = a.mul(yi, yi);
                pe.push(a.mul_all(&[half, ki, y2]));
                let yd = a.time_derivative(yi, rates);
                // k_i y_i + c_i ẏ_i, times ∂y_i/∂q_r.
                let ky = a.mul(ki, yi);
                let cy = a.mul(ci, yd);
                let g = a.add(ky, cy);
                for r in 0..self.n_u {
                    // ∂ẏ/∂u_r: ∂y/∂q_c for the rate of q_c.
                    let dy = match model.speeds[r].coord {
                        Some(c) => a.diff(yi, model.coords[c].q),
                        None => a.diff(yd, model.speeds[r].u),
                    };
                    let t = a.mul(g, dy);
                    self.beam_loads[r] = a.sub(self.beam_loads[r], t);
                }
            }
            let pe = a.add_all(&pe);
            self.spring_energy.push(pe);
        }
    }

    /// Kinetic and potential energy.
    fn energies(&mut self) -> (Expr, Expr) {
        let half = self.a.float(0.5);
        let mut ke_terms = self.rigid_kinetic_energy(half);
        let mut ke_extra: Vec<Expr> = Vec::new();
        let mut pe_terms = self.elastic_potential_energy(half);
        pe_terms.extend(self.spring_energy.iter().copied());
        let model = self.model;
        for em in &self.elems {
            let a = &mut *self.a;
            let (el, fi) = (em.el, em.frame);
            // ½∫|v + ω×ρ + ρ̇|² dm beyond the rigid part: v·∫ρ̇ + ω·∫ρ×ρ̇ + ½∫|ρ̇|².
            let iw = self.integ.integrate3(a, el, &em.w);
            let rxw = cross(a, &el.rho, &em.w);
            let irxw = self.integ.integrate3(a, el, &rxw);
            let ww = dot(a, &em.w, &em.w);
            let iww = self.integ.integrate(a, el, ww);
            let t1 = dot(a, &self.kin.vel[fi], &iw);
            let t2 = dot(a, &self.kin.omega[fi], &irxw);
            let t3 = a.mul(half, iww);
            ke_extra.extend([t1, t2, t3]);
            if let Some(g) = model.gravity {
                let (r, o) = self.placements.of(a, &model.frames, fi);
                let h = self.integ.integrate3(a, el, &el.rho);
                let rh = mat_vec(a, &r, &h);
                let mo = scale(a, el.mass, &o);
                let pos = vec_add(a, &mo, &rh);
                let gp = dot(a, &g, &pos);
                pe_terms.push(a.neg(gp));
            }
        }
        // The sections' turn relative to their frames: ½ j ∫ (ω·n + θ̇)² dx beyond the
        // frame's rigid part, (ω·n) j Σ ∫turn_r u̇_r + ½ j Σ ∫turn_r turn_s u̇_r u̇_s.
        for bm in &model.beams {
            let a = &mut *self.a;
            let Some(si) = &bm.sections else { continue };
            let om = self.kin.omega[model.bodies[bm.body].frame];
            for t in &si.turns {
                let nv = t.axis.map(|c| a.float(c));
                let wn = dot(a, &om, &nv);
                let rate = self.qd[model.speed_of(t.coord)];
                ke_extra.push(a.mul_all(&[wn, t.inertia, t.sum, rate]));
            }
            for &(r, s, x) in &si.pairs {
                let f = a.float(if r == s { 0.5 } else { 1.0 });
                let (ur, us) = (self.qd[model.speed_of(r)], self.qd[model.speed_of(s)]);
                ke_extra.push(a.mul_all(&[f, x, ur, us]));
            }
        }
        if let Some(g) = model.gravity {
            let a = &mut *self.a;
            for body in model.bodies.iter().skip(1) {
                let (r, o) = self.placements.of(a, &model.frames, body.frame);
                let rc = mat_vec(a, &r, &body.com);
                let pos = vec_add(a, &o, &rc);
                let gp = dot(a, &g, &pos);
                let t = a.mul(body.mass, gp);
                pe_terms.push(a.neg(t));
            }
        }
        let a = &mut *self.a;
        let potential_energy = a.add_all(&pe_terms);
        ke_terms.extend(ke_extra);
        (a.add_all(&ke_terms), potential_energy)
    }

    /// Terms of the kinetic energy of the frames' rigid inertias:
    /// `½ m v·v + v·(ω × h) + ½ ω·I ω` each.
    fn rigid_kinetic_energy(&mut self, half: Expr) -> Vec<Expr> {
        let a = &mut *self.a;
        let mut terms = Vec::new();
        for i in 1..self.model.frames.len() {
            let ine = self.inertia[i];
            if a.is_zero(ine.m) {
                continue;
            }
            let (w, v) = (self.kin.omega[i], self.kin.vel[i]);
            let vv = dot(a, &v, &v);
            let mvv = a.mul_all(&[half, ine.m, vv]);
            let wxh = cross(a, &w, &ine.h);
            let cross_term = dot(a, &v, &wxh);
            let iw = sym_mat_vec(a, &ine.i, &w);
            let wiw = dot(a, &w, &iw);
            let rot_term = a.mul(half, wiw);
            terms.extend([mvv, cross_term, rot_term]);
        }
        terms
    }

    /// Terms of the potential energy of springs and coupling stiffness.
    fn elastic_potential_energy(&mut self, half: Expr) -> Vec<Expr> {
        let a = &mut *self.a;
        let q = &self.q;
        let mut terms = Vec::new();
        for s in &self.model.springs {
            let dq = a.sub(q[s.coord], s.rest);
            let dq2 = a.pow(dq, 2);
            terms.push(a.mul_all(&[half, s.k, dq2]));
        }
        for &(i, j, k) in &self.model.stiffness {
            terms.push(a.mul_all(&[half, k, q[i], q[j]]));
        }
        terms
    }

    /// Named points: position, velocity and acceleration (true accelerations, with q̈),
    /// in `N` coordinates.
    fn points(&mut self) -> (Vec<Vec3>, Vec<Vec3>, Vec<Vec3>) {
        let model = self.model;
        let mut positions = Vec::new();
        let mut velocities = Vec::new();
        let mut accelerations = Vec::new();
        let full = if model.points.is_empty() {
            None
        } else {
            let a = &mut *self.a;
            let qdd: Vec<Expr> = model.speeds.iter().map(|s| a.sym(s.a)).collect();
            Some(forward(&model.frames, a, &self.state, Some(&qdd), None))
        };
        for pt in &model.points {
            // A point on a beam moves in its frame: ṗ and p̈ from the coordinates it
            // depends on.
            let (pos, vel, r, pd) = self.point_state(pt.body, &pt.at);
            positions.push(pos);
            velocities.push(vel);
            let a = &mut *self.a;
            let fi = model.bodies[pt.body].frame;
            if let Some(k) = &full {
                let mut acc_rates = self.state.first.clone();
                acc_rates.extend(model.speeds.iter().map(|s| (s.u, a.sym(s.a))));
                let pdd = pd.map(|e| a.time_derivative(e, &acc_rates));
                let axp = cross(a, &k.alpha[fi], &pt.at);
                let wxp = cross(a, &k.omega[fi], &pt.at);
                let wwxp = cross(a, &k.omega[fi], &wxp);
                let wxpd = cross(a, &k.omega[fi], &pd);
                let two = a.int(2);
                let cor = scale(a, two, &wxpd);
                let mut ab = vec_add(a, &k.acc[fi], &axp);
                ab = vec_add(a, &ab, &wwxp);
                ab = vec_add(a, &ab, &cor);
                ab = vec_add(a, &ab, &pdd);
                accelerations.push(mat_vec(a, &r, &ab));
            }
        }
        (positions, velocities, accelerations)
    }

    /// Rotation `R_N←body` and angular velocity in `N` of every body but the ground.
    fn body_orientations(&mut self) -> (Vec<[Vec3; 3]>, Vec<Vec3>) {
        let model = self.model;
        let mut rotations = Vec::new();
        let mut angular_velocities = Vec::new();
        for body in model.bodies.iter().skip(1) {
            let a = &mut *self.a;
            let (r, _) = self.placements.of(a, &model.frames, body.frame);
            rotations.push(r);
            angular_velocities.push(mat_vec(a, &r, &self.kin.omega[body.frame]));
        }
        (rotations, angular_velocities)
    }
}

/// The partial twist of a frame relative to its parent for one speed, in the frame's
/// coordinates: angular velocity `ang` and velocity `lin` of its origin per unit speed.
#[derive(Clone, Copy)]
struct Partial {
    /// The speed's index.
    coord: usize,
    ang: Vec3,
    lin: Vec3,
}

/// The partial twists of frame `f`: its DOF's axis (angular for a rotation, linear for a
/// translation), or for a frame that follows a beam's material point one per modal
/// coordinate, `(e_normal ∂θ/∂u_k, Rᵀ ∂ρ/∂u_k)`.
fn frame_partials(a: &mut ExprArena, f: &Frame, model: &ModelSpec) -> Vec<Partial> {
    let z = a.zero();
    let mut out = Vec::new();
    if let Some(sp) = &f.spin {
        if let Some((_, ls)) = sp.lin {
            for (k, &coord) in ls.iter().enumerate() {
                let mut lin = [z; 3];
                lin[k] = a.one();
                out.push(Partial {
                    coord,
                    ang: [z; 3],
                    lin,
                });
            }
        }
        for (k, &coord) in sp.speeds.iter().enumerate() {
            let mut ang = [z; 3];
            ang[k] = a.one();
            out.push(Partial {
                coord,
                ang,
                lin: [z; 3],
            });
        }
    }
    if let Some(dof) = &f.dof {
        let axis = dof.axis.map(|c| a.float(c));
        let (ang, lin) = match dof.kind {
            DofKind::Rotation => (axis, [z; 3]),
            DofKind::Translation => ([z; 3], axis),
        };
        out.push(Partial {
            coord: dof.speed,
            ang,
            lin,
        });
    }
    if let Some(m) = &f.mount {
        let mut free: Vec<Symbol> = f.trans.iter().flat_map(|&e| a.free_symbols(e)).collect();
        free.extend(a.free_symbols(m.angle));
        for c in &model.coords {
            let qk = c.q;
            let Some(coord) = c.speed.filter(|_| free.contains(&qk)) else {
                continue;
            };
            let mut ang = [z; 3];
            ang[m.normal] = a.diff(m.angle, qk);
            let dr = f.trans.map(|e| a.diff(e, qk));
            let lin = mat_t_vec(a, &f.rot, &dr);
            out.push(Partial { coord, ang, lin });
        }
    }
    out
}

/// The component of a wrench (moment `n` about the frame origin, force `fo`) along a
/// partial twist: `ang · n + lin · fo`.
fn project(a: &mut ExprArena, p: &Partial, n: &Vec3, fo: &Vec3) -> Expr {
    let an = dot(a, &p.ang, n);
    let lf = dot(a, &p.lin, fo);
    a.add(an, lf)
}

/// Adds `x` to the mass matrix entry `(r, c)` and keeps `(c, r)` the same expression.
fn add_sym(a: &mut ExprArena, mm: &mut [Vec<Expr>], r: usize, c: usize, x: Expr) {
    mm[r][c] = a.add(mm[r][c], x);
    if r != c {
        mm[c][r] = mm[r][c];
    }
}

#[cfg(test)]
#[path = "kane_tests.rs"]
mod tests;
