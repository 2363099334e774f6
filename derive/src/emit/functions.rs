//! The table of emitted evaluation functions: for each its name, arguments, return
//! shape, documentation and outputs, and the writing of one function from its program.

use super::body::{Body, Ctx, Names};
use super::writer::{Code, Doc, INDENT, WIDTH};
use crate::cse::Program;
use crate::kane::Equations;
use crate::linearize::Jacobians;
use kanegen_frontend::symbolic::Expr;

/// An emitted evaluation function (the bind step and `solve`/`qdd` aside).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Function {
    /// `mass_matrix(b, q)`.
    MassMatrix,
    /// `forcing(b, t, q, qd, u)`.
    Forcing,
    /// `dynamics(b, t, q, qd, u)`: mass matrix and forcing.
    Dynamics,
    /// `kinetic_energy(b, q, qd)`.
    KineticEnergy,
    /// `potential_energy(b, q)`.
    PotentialEnergy,
    /// `point_positions(b, q)`.
    PointPositions,
    /// `point_velocities(b, q, qd)`.
    PointVelocities,
    /// `point_accelerations(b, q, qd, qdd)`.
    PointAccelerations,
    /// `body_rotations(b, q)`.
    BodyRotations,
    /// `body_angular_velocities(b, q, qd)`.
    BodyAngularVelocities,
    /// `linearization(b, t, q, qd, qdd, u)`: the Jacobians `K` and `C`.
    Linearization,
    /// `input_matrix(b, t, q, qd, u)`.
    InputMatrix,
    /// `coordinate_forces(b, t, q, qd, u)`.
    CoordinateForces,
    /// `kinematics(b, q, qd)`: the coordinates' rates from the speeds.
    Kinematics,
    /// `dependent_speeds(b, t, q, qd)`: the speeds the constraints eliminate.
    DependentSpeeds,
    /// `constraint_forces(b, t, q, qd, qdd, u)`: the constraints' multipliers.
    ConstraintForces,
    /// `position_constraints(b, q)`: the configuration constraints' values.
    PositionConstraints,
    /// `position_jacobian(b, q)`: their derivatives by the coordinates they determine.
    PositionJacobian,
}

/// An argument of an evaluation function (after `b: &Bound`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Arg {
    /// Time `t`.
    T,
    /// Coordinates `q`.
    Q,
    /// Speeds `qd` (the coordinate rates unless the model chooses others).
    Qd,
    /// The speeds' rates `qdd`.
    Qdd,
    /// Inputs `u`.
    U,
}

impl Arg {
    /// The argument's name.
    pub fn name(self) -> &'static str {
        match self {
            Arg::T => "t",
            Arg::Q => "q",
            Arg::Qd => "qd",
            Arg::Qdd => "qdd",
            Arg::U => "u",
        }
    }

    /// The argument's type.
    pub fn ty(self) -> &'static str {
        match self {
            Arg::T => "f64",
            Arg::U => "&[f64; NI]",
            Arg::Q => "&[f64; NQ]",
            Arg::Qd | Arg::Qdd => "&[f64; NU]",
        }
    }
}

/// A dimension of a returned array, by the constant that names its size.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Dim {
    /// `NQ`, coordinates.
    Nq,
    /// `NU`, speeds.
    Nu,
    /// `ND`, dependent speeds.
    Nd,
    /// `NPC`, configuration constraints.
    Npc,
    /// `NI`, inputs.
    Ni,
    /// `NPOINTS`, named points.
    Npoints,
    /// `NBODIES`, bodies.
    Nbodies,
    /// 3, components of a vector.
    Three,
}

impl Dim {
    /// The size as written in a type.
    pub fn name(self) -> &'static str {
        match self {
            Dim::Nq => "NQ",
            Dim::Nu => "NU",
            Dim::Nd => "ND",
            Dim::Npc => "NPC",
            Dim::Ni => "NI",
            Dim::Npoints => "NPOINTS",
            Dim::Nbodies => "NBODIES",
            Dim::Three => "3",
        }
    }
}

/// The sizes of a model's [`Dim`]s.
#[derive(Clone, Copy, Debug)]
pub struct Sizes {
    /// Coordinates.
    pub nq: usize,
    /// Speeds.
    pub nu: usize,
    /// Dependent speeds.
    pub nd: usize,
    /// Configuration constraints.
    pub npc: usize,
    /// Inputs.
    pub ni: usize,
    /// Named points.
    pub npoints: usize,
    /// Bodies (the ground excluded).
    pub nbodies: usize,
}

impl Sizes {
    /// The size of `d`.
    pub fn of(&self, d: Dim) -> usize {
        match d {
            Dim::Nq => self.nq,
            Dim::Nu => self.nu,
            Dim::Nd => self.nd,
            Dim::Npc => self.npc,
            Dim::Ni => self.ni,
            Dim::Npoints => self.npoints,
            Dim::Nbodies => self.nbodies,
            Dim::Three => 3,
        }
    }
}

/// A returned value: an `f64` (no dimensions) or nested arrays, outermost first.
pub type Shape = &'static [Dim];

use Dim::{Nbodies, Nd, Ni, Npc, Npoints, Nq, Nu, Three};

impl Function {
    /// Every function, in emission order (the order of `kanegen derive --stats`).
    pub const ALL: [Function; 18] = [
        Function::MassMatrix,
        Function::Forcing,
        Function::Dynamics,
        Function::KineticEnergy,
        Function::PotentialEnergy,
        Function::PointPositions,
        Function::PointVelocities,
        Function::PointAccelerations,
        Function::BodyRotations,
        Function::BodyAngularVelocities,
        Function::Linearization,
        Function::InputMatrix,
        Function::CoordinateForces,
        Function::Kinematics,
        Function::DependentSpeeds,
        Function::ConstraintForces,
        Function::PositionConstraints,
        Function::PositionJacobian,
    ];

    /// The function's name in the emitted module and in [`super::Stats`].
    pub fn name(self) -> &'static str {
        match self {
            Function::MassMatrix => "mass_matrix",
            Function::Forcing => "forcing",
            Function::Dynamics => "dynamics",
            Function::KineticEnergy => "kinetic_energy",
            Function::PotentialEnergy => "potential_energy",
            Function::PointPositions => "point_positions",
            Function::PointVelocities => "point_velocities",
            Function::PointAccelerations => "point_accelerations",
            Function::BodyRotations => "body_rotations",
            Function::BodyAngularVelocities => "body_angular_velocities",
            Function::Linearization => "linearization",
            Function::InputMatrix => "input_matrix",
            Function::CoordinateForces => "coordinate_forces",
            Function::Kinematics => "kinematics",
            Function::DependentSpeeds => "dependent_speeds",
            Function::ConstraintForces => "constraint_forces",
            Function::PositionConstraints => "position_constraints",
            Function::PositionJacobian => "position_jacobian",
        }
    }

    /// The arguments after `b: &Bound`: the one place a signature is decided.
    pub fn args(self) -> &'static [Arg] {
        use Arg::{Q, Qd, Qdd, T, U};
        match self {
            Function::MassMatrix
            | Function::PositionConstraints
            | Function::PositionJacobian
            | Function::PotentialEnergy
            | Function::PointPositions
            | Function::BodyRotations => &[Q],
            Function::Forcing
            | Function::Dynamics
            | Function::InputMatrix
            | Function::CoordinateForces => &[T, Q, Qd, U],
            Function::KineticEnergy
            | Function::PointVelocities
            | Function::BodyAngularVelocities
            | Function::Kinematics => &[Q, Qd],
            Function::PointAccelerations => &[Q, Qd, Qdd],
            Function::Linearization | Function::ConstraintForces => &[T, Q, Qd, Qdd, U],
            Function::DependentSpeeds => &[T, Q, Qd],
        }
    }

    /// The returned values (a tuple when there are two); the program's outputs fill
    /// them in order, row by row.
    pub fn returns(self) -> &'static [Shape] {
        match self {
            Function::MassMatrix => &[&[Nu, Nu]],
            Function::Forcing | Function::CoordinateForces => &[&[Nu]],
            Function::Dynamics => &[&[Nu, Nu], &[Nu]],
            Function::Kinematics => &[&[Nq]],
            Function::DependentSpeeds | Function::ConstraintForces => &[&[Nd]],
            Function::PositionConstraints => &[&[Npc]],
            Function::PositionJacobian => &[&[Npc, Npc]],
            Function::KineticEnergy | Function::PotentialEnergy => &[&[]],
            Function::PointPositions | Function::PointVelocities | Function::PointAccelerations => {
                &[&[Npoints, Three]]
            }
            Function::BodyRotations => &[&[Nbodies, Three, Three]],
            Function::BodyAngularVelocities => &[&[Nbodies, Three]],
            Function::Linearization => &[&[Nu, Nq], &[Nu, Nu]],
            Function::InputMatrix => &[&[Nu, Ni]],
        }
    }

    /// The doc comment (one line; `n_u` speeds).
    pub fn doc(self, n_u: usize) -> String {
        match self {
            Function::MassMatrix => format!(
                "Mass matrix `M(q)` of `M(q) q̈ = f(q, q̇, t, u)`: the Kane coefficients `w_ij`; symmetric, {n_u} × {n_u} (`q̇`, `q̈` stand for the speeds and their rates)."
            ),
            Function::Kinematics => "Kinematic equations `q̇ = N(q) qd`: the rate of each coordinate from the speeds `qd` (the speed itself for a coordinate whose rate is a speed).".into(),
            Function::PositionConstraints => "The configuration constraints `φ(q)` (zero on the closed loops), in the order of [`LOOP_COORDINATES`].".into(),
            Function::PositionJacobian => "The derivatives `∂φ_i/∂q_j` of the configuration constraints by the coordinates they determine ([`LOOP_COORDINATES`]).".into(),
            Function::DependentSpeeds => "The dependent speeds ([`DEPENDENT_SPEEDS`]) of the nonholonomic constraints at the state.".into(),
            Function::ConstraintForces => "The constraint forces `λ` of the nonholonomic constraints (the multipliers of `Bᵀ λ` in the equations of all speeds, `M u̇ = f + Bᵀ λ`), given the independent speeds' rates `qdd`.".into(),
            Function::Forcing => "Forcing `f(q, q̇, t, u)` of `M(q) q̈ = f`: generalized active forces (springs, dashpots, inputs, gravity, loads) minus the velocity-product inertia terms.".into(),
            Function::Dynamics => "Mass matrix and forcing together, sharing their common terms.".into(),
            Function::KineticEnergy => "Kinetic energy.".into(),
            Function::PotentialEnergy => "Potential energy of springs and gravity.".into(),
            Function::PointPositions => "Position of each named point ([`POINTS`]) in ground coordinates.".into(),
            Function::PointVelocities => "Velocity of each named point ([`POINTS`]) in the ground frame, ground coordinates.".into(),
            Function::PointAccelerations => "Acceleration of each named point ([`POINTS`]) in the ground frame, ground coordinates, given `q̈`.".into(),
            Function::BodyRotations => "Rotation `R_N←body` of each body of [`BODIES`] (maps body components to ground components).".into(),
            Function::BodyAngularVelocities => "Angular velocity of each body of [`BODIES`] in the ground frame, ground coordinates.".into(),
            Function::Linearization => "Jacobians `(K, C)` of the residual `r = M(q) q̈ − f(q, q̇, t, u)`: `K = ∂r/∂q` (with the `∂M/∂q · q̈` part) and `C = ∂r/∂q̇`, at the given state and accelerations; small motions obey `M δq̈ + C δq̇ + K δq = 0`.".into(),
            Function::InputMatrix => "Input matrix `∂f/∂u` of `M(q) q̈ = f(q, q̇, t, u)`: how each input enters each equation, `NU × NI`.".into(),
            Function::CoordinateForces => "The generalized force of the force elements on each coordinate (its springs, dashpots, modal stiffness and `forces` entries: what acts in the joint), without the loads on bodies, gravity and the inertia terms.".into(),
        }
    }

    /// The reason of an `#[allow(unused_variables)]` for functions whose outputs need
    /// not depend on every argument.
    pub fn allow_unused(self) -> Option<&'static str> {
        match self {
            Function::Linearization => {
                Some("a model's Jacobians need not depend on every argument")
            }
            Function::InputMatrix => {
                Some("a model's input matrix need not depend on every argument")
            }
            Function::CoordinateForces => {
                Some("a model's coordinate forces need not depend on every argument")
            }
            Function::Kinematics => {
                Some("a model's kinematic equations need not depend on every argument")
            }
            Function::DependentSpeeds
            | Function::ConstraintForces
            | Function::PositionConstraints
            | Function::PositionJacobian => {
                Some("a model's constraints need not depend on every argument")
            }
            _ => None,
        }
    }

    /// The expressions the function computes, in the order [`Function::returns`] takes
    /// them.
    pub fn outputs(self, eq: &Equations, jac: &Jacobians) -> Vec<Expr> {
        let vecs = |v: &[[Expr; 3]]| v.iter().flatten().copied().collect();
        let mass: Vec<Expr> = eq.mass_matrix.iter().flatten().copied().collect();
        match self {
            Function::MassMatrix => mass,
            Function::Forcing => eq.forcing.clone(),
            Function::Dynamics => [mass, eq.forcing.clone()].concat(),
            Function::KineticEnergy => vec![eq.kinetic_energy],
            Function::PotentialEnergy => vec![eq.potential_energy],
            Function::PointPositions => vecs(&eq.point_positions),
            Function::PointVelocities => vecs(&eq.point_velocities),
            Function::PointAccelerations => vecs(&eq.point_accelerations),
            Function::BodyRotations => eq
                .body_rotations
                .iter()
                .flatten()
                .flatten()
                .copied()
                .collect(),
            Function::BodyAngularVelocities => vecs(&eq.body_angular_velocities),
            Function::Linearization => [jac.stiffness.clone(), jac.damping.clone()].concat(),
            Function::InputMatrix => jac.input.clone(),
            Function::CoordinateForces => eq.coordinate_forces.clone(),
            Function::Kinematics => eq.kinematics.clone(),
            Function::DependentSpeeds => eq.dependent_speeds.clone(),
            Function::ConstraintForces => eq.constraint_forces.clone(),
            Function::PositionConstraints => eq.position_constraints.clone(),
            Function::PositionJacobian => eq.position_jacobian.clone(),
        }
    }

    /// The argument names, as a call forwards them.
    pub fn arg_names(self) -> Vec<&'static str> {
        self.args().iter().map(|a| a.name()).collect()
    }

    /// The parameter declarations of the signature, `b: &Bound` first.
    pub fn params(self) -> Vec<String> {
        let mut params = vec!["b: &Bound".to_owned()];
        params.extend(
            self.args()
                .iter()
                .map(|a| format!("{}: {}", a.name(), a.ty())),
        );
        params
    }

    /// The return type.
    pub fn return_type(self) -> String {
        let tys: Vec<String> = self.returns().iter().map(|s| type_of(s)).collect();
        match tys.as_slice() {
            [one] => one.clone(),
            _ => format!("({})", tys.join(", ")),
        }
    }

    /// The returned value: the outputs arranged as [`Function::returns`] says.
    pub fn arrange(self, outs: Vec<Doc>, sizes: &Sizes) -> Doc {
        let mut outs = outs.into_iter();
        let mut values: Vec<Doc> = self
            .returns()
            .iter()
            .map(|s| nest(&mut outs, s, sizes))
            .collect();
        debug_assert!(outs.next().is_none(), "{}: outputs left over", self.name());
        if values.len() == 1 {
            values.remove(0)
        } else {
            Doc::list("(", values, ")")
        }
    }
}

/// The Rust type of a [`Shape`]: `[[f64; NQ]; NQ]`.
fn type_of(shape: Shape) -> String {
    match shape.split_first() {
        None => "f64".into(),
        Some((d, inner)) => format!("[{}; {}]", type_of(inner), d.name()),
    }
}

/// The next values of `outs` as nested arrays of `shape`.
fn nest(outs: &mut impl Iterator<Item = Doc>, shape: Shape, sizes: &Sizes) -> Doc {
    match shape.split_first() {
        None => outs.next().expect("an output for each entry"),
        Some((d, inner)) => Doc::array(
            (0..sizes.of(*d))
                .map(|_| nest(outs, inner, sizes))
                .collect(),
        ),
    }
}

/// `head(params) -> ret {` on one line, or one parameter a line when that is too long.
pub fn signature(code: &mut Code, head: &str, params: &[String], ret: Option<&str>) {
    let ret = ret.map(|r| format!(" -> {r}")).unwrap_or_default();
    let one_line = format!("{head}({}){ret} {{", params.join(", "));
    if one_line.chars().count() <= WIDTH {
        return code.line(0, &one_line);
    }
    code.line(0, &format!("{head}("));
    for p in params {
        code.line(INDENT, &format!("{p},"));
    }
    code.line(0, &format!("){ret} {{"));
}

/// Writes function `f` computing `prog` (its part functions first when it is split).
pub fn write_function(
    code: &mut Code,
    f: Function,
    prog: &Program,
    names: &Names<'_>,
    sizes: &Sizes,
) {
    let mut body = Body::new(prog, Ctx::Eval, names);
    let mut stmts = Code::new();
    body.write_statements(Some(f), code, &mut stmts, INDENT);
    code.doc(0, &f.doc(sizes.nu));
    if let Some(reason) = f.allow_unused() {
        code.line(
            0,
            &format!("#[allow(unused_variables, reason = \"{reason}\")]"),
        );
    }
    signature(
        code,
        &format!("pub fn {}", f.name()),
        &f.params(),
        Some(&f.return_type()),
    );
    code.append(stmts);
    let outs = prog.outputs.iter().map(|&o| body.output(o)).collect();
    code.expr(INDENT, "", &f.arrange(outs, sizes), "");
    code.line(0, "}");
}
