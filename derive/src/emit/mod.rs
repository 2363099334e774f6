//! Code emission: one Rust module per model, written as text by the emitter itself
//! (`writer` lays it out: four-space indentation, long expressions broken before their
//! operators near 100 columns), without a formatter or any Rust-syntax crate.
//!
//! The module has a parameter struct with the model file's defaults, a bind step that
//! computes every parameter-only subexpression once, and straight-line, allocation-free
//! functions on fixed-size arrays (`mass_matrix`, `forcing`, `dynamics`, `qdd`,
//! energies, named points), plus an implementation of the runtime's dynamic `Model` trait.

mod body;
pub mod c;
mod functions;
mod impls;
mod layout;
mod solve;
mod writer;

use body::{Body, Ctx, Names};
use functions::{Function, Sizes, write_function};
use writer::{Code, Doc, INDENT, ident, lit, str_lit};

use crate::cse::{Lowering, OpCount, Program};
use crate::kane::Equations;
use crate::linearize::Jacobians;
use kanegen_frontend::model::JacobianMethod;
use kanegen_frontend::model::ModelSpec;
use kanegen_frontend::symbolic::Expr;

/// Operation counts of each emitted function.
#[derive(Clone, Debug, Default)]
pub struct Stats {
    /// (function name, counts), in emission order.
    pub functions: Vec<(String, OpCount)>,
}

/// The lowered programs of a model: one per emitted function, the bind program and the
/// number of bind-time constants they share.
struct Lowered {
    /// The functions' programs, in [`Function::ALL`] order.
    progs: Vec<(Function, Program)>,
    /// The bind program (computes the constants from the parameters).
    bind: Program,
    /// Number of bind-time constants.
    n_const: usize,
}

/// Lowers the functions `keep` selects, of equations whose derived symbols are
/// substituted ([`with_derived_substituted`]), with one table of bind-time constants:
/// what the Rust module and the C export print.
fn lower(
    model: &mut ModelSpec,
    eq: &Equations,
    jac: &Jacobians,
    keep: impl Fn(Function) -> bool,
) -> Lowered {
    let ind = model.independent();
    let slots = (ind.len() != model.speeds.len()).then(|| {
        let mut s = vec![usize::MAX; model.speeds.len()];
        for (j, &k) in ind.iter().enumerate() {
            s[k] = j;
        }
        s
    });
    let mut low = Lowering::new(&mut model.arena);
    low.speed_slots = slots;
    let progs: Vec<(Function, Program)> = Function::ALL
        .iter()
        .filter(|&&f| keep(f))
        .map(|&f| (f, low.program(&f.outputs(eq, jac))))
        .collect();
    let bind = low.bind_program();
    Lowered {
        progs,
        bind,
        n_const: low.consts.len(),
    }
}

/// Emits the module of a model (without the header; see [`render`]).
/// `jac` are the Jacobians of `eq` (formed once by [`crate::generate_with_stats`], which
/// also checks their constants).
pub fn module(model: &mut ModelSpec, eq: &Equations, jac: &Jacobians) -> (String, Stats) {
    let (eq, jac) = with_derived_substituted(model, eq, jac);
    let mass: Vec<Expr> = Function::MassMatrix.outputs(&eq, &jac);
    // Numerical Jacobians are written as text (central differences of `dynamics`).
    let numerical = model.jacobians == JacobianMethod::Numerical;
    let Lowered {
        progs,
        bind,
        n_const,
    } = lower(model, &eq, &jac, |f| {
        !(numerical && f == Function::Linearization)
    });
    let mut stats = Stats::default();
    stats.functions.push(("bind".into(), bind.op_count()));
    for (f, p) in &progs {
        stats.functions.push((f.name().into(), p.op_count()));
    }
    let names = Names {
        coords: model.coords.iter().map(|c| c.name.as_str()).collect(),
        params: model.params.iter().map(|p| ident(&p.name)).collect(),
    };
    let sizes = sizes_of(model);
    let mut code = Code::new();
    code.line(0, "use ::kanegen_runtime::BoundModel;");
    code.blank();
    write_constants(&mut code, model, n_const);
    write_params(&mut code, model, &names);
    write_bound(&mut code, &bind, &names);
    for (f, prog) in &progs {
        write_function(&mut code, *f, prog, &names, &sizes);
        code.blank();
    }
    if numerical {
        code.block(0, NUMERICAL_LINEARIZATION);
        code.blank();
    }
    let zero: Vec<bool> = mass.iter().map(|&e| model.arena.is_zero(e)).collect();
    solve::write_solve(&mut code, sizes.nu, &zero);
    code.blank();
    code.block(0, QDD);
    code.blank();
    code.doc(
        0,
        "How [`linearization`] forms the Jacobians (for reports).",
    );
    code.line(
        0,
        &format!(
            "pub const LINEARIZATION_METHOD: &str = {};",
            str_lit(if numerical {
                "generated (central differences of the generated equations)"
            } else {
                "generated (symbolic Jacobians)"
            })
        ),
    );
    code.blank();
    code.block(0, impls::trait_impls());
    (code.finish(), stats)
}

/// The sizes of a model's arrays.
fn sizes_of(model: &ModelSpec) -> Sizes {
    Sizes {
        nq: model.n_q(),
        nu: model.independent().len(),
        nd: model.constraints.len(),
        npc: model.position_constraints().len(),
        ni: model.inputs.len(),
        npoints: model.points.len(),
        nbodies: model.bodies.len().saturating_sub(1),
    }
}

/// `linearization` of a model whose file asks for `jacobians: numerical`.
const NUMERICAL_LINEARIZATION: &str = r#"/// Jacobians `(K, C)` of the residual `r = M(q) q̈ − f(q, q̇, t, u)`: `K = ∂r/∂q` (with the `∂M/∂q · q̈` part) and `C = ∂r/∂q̇`, at the given state and accelerations; small motions obey `M δq̈ + C δq̇ + K δq = 0`. Central differences of [`dynamics`] (the model file asks for `jacobians: numerical`): about 1e-8 relative.
pub fn linearization(
    b: &Bound,
    t: f64,
    q: &[f64; NQ],
    qd: &[f64; NU],
    qdd: &[f64; NU],
    u: &[f64; NI],
) -> ([[f64; NQ]; NU], [[f64; NU]; NU]) {
    ::kanegen_runtime::linalg::central_jacobians(q, qd, |q, qd| {
        let (m, f) = dynamics(b, t, q, qd, u);
        core::array::from_fn(|i| (0..NU).map(|j| m[i][j] * qdd[j]).sum::<f64>() - f[i])
    })
}"#;

/// An array of string literals.
fn strings<'a>(names: impl IntoIterator<Item = &'a str>) -> Doc {
    Doc::array(names.into_iter().map(|s| Doc::Text(str_lit(s))).collect())
}

/// `pub const NAME: ty = value;` after its doc comment, for each `(doc, NAME, ty, value)`.
fn write_consts(code: &mut Code, constants: &[(&str, &str, &str, Doc)]) {
    for (doc, name, ty, value) in constants {
        code.doc(0, doc);
        code.expr(0, &format!("pub const {name}: {ty} = "), value, ";");
        code.blank();
    }
}

/// The constants: the model's name, origin and description and its sizes, then the name
/// lists (see [`write_name_lists`]).
fn write_constants(code: &mut Code, model: &ModelSpec, n_const: usize) {
    let text = |s: &str| Doc::Text(str_lit(s));
    let size = |n: usize| Doc::Text(n.to_string());
    let nq_doc = "Number of generalized coordinates.";
    let nu_doc =
        "Number of generalized speeds (the coordinates' rates unless the model chooses others).";
    let description = model.description.trim();
    write_consts(
        code,
        &[
            ("Model name (file stem).", "NAME", "&str", text(&model.name)),
            (
                "Model file, workspace-relative.",
                "ORIGIN",
                "&str",
                text(&model.origin),
            ),
            (
                "Description from the model file.",
                "DESCRIPTION",
                "&str",
                text(description),
            ),
            (nq_doc, "NQ", "usize", size(model.n_q())),
            (nu_doc, "NU", "usize", size(model.independent().len())),
            (
                "Number of dependent speeds (one per nonholonomic constraint).",
                "ND",
                "usize",
                size(model.constraints.len()),
            ),
            (
                "Number of configuration constraints (closed loops), each determining a coordinate.",
                "NPC",
                "usize",
                size(model.position_constraints().len()),
            ),
            (
                "Number of parameters.",
                "NP",
                "usize",
                size(model.params.len()),
            ),
            ("Number of inputs.", "NI", "usize", size(model.inputs.len())),
            (
                "Number of named points.",
                "NPOINTS",
                "usize",
                size(model.points.len()),
            ),
            (
                "Number of bind-time constants.",
                "NC",
                "usize",
                size(n_const),
            ),
        ],
    );
    write_name_lists(code, model);
}

/// The names of the coordinates, parameters, inputs, points and bodies, and the number of
/// bodies.
fn write_name_lists(code: &mut Code, model: &ModelSpec) {
    let bodies: Vec<&str> = model
        .bodies
        .iter()
        .skip(1)
        .map(|b| b.name.as_str())
        .collect();
    let coords = strings(model.coords.iter().map(|c| c.name.as_str()));
    let speeds = strings((model.independent().into_iter()).map(|k| model.speeds[k].name.as_str()));
    let dependent =
        strings((model.constraints.iter()).map(|c| model.speeds[c.dependent].name.as_str()));
    let quats = Doc::array(
        (model.quaternions.iter())
            .map(|q| Doc::array(q.iter().map(|i| Doc::Text(i.to_string())).collect()))
            .collect(),
    );
    let n_quats = model.quaternions.len();
    let loops = Doc::array(
        (model.position_constraints().iter())
            .map(|p| Doc::Text(p.1.to_string()))
            .collect(),
    );
    let params = strings(model.params.iter().map(|p| p.name.as_str()));
    let inputs = strings(model.inputs.iter().map(|i| i.0.as_str()));
    let points = strings(model.points.iter().map(|p| p.name.as_str()));
    let n_bodies = Doc::Text(bodies.len().to_string());
    let bodies = strings(bodies.iter().copied());
    write_consts(
        code,
        &[
            (
                "Coordinate names, in model order.",
                "COORDINATES",
                "[&str; NQ]",
                coords,
            ),
            (
                "Speed names, in model order (a coordinate's rate is named as its coordinate); the independent ones of a constrained model.",
                "SPEEDS",
                "[&str; NU]",
                speeds,
            ),
            (
                "The dependent speeds of the nonholonomic constraints, in the order of [`dependent_speeds`].",
                "DEPENDENT_SPEEDS",
                "[&str; ND]",
                dependent,
            ),
            (
                "The coordinates the configuration constraints determine, found by [`normalize`].",
                "LOOP_COORDINATES",
                "[usize; NPC]",
                loops,
            ),
            (
                "The coordinates of each unit quaternion (`e0` first), kept normalized by [`normalize`].",
                "QUATERNIONS",
                &format!("[[usize; 4]; {n_quats}]"),
                quats,
            ),
            (
                "Parameter names, in the order of [`Params::to_array`].",
                "PARAMETERS",
                "[&str; NP]",
                params,
            ),
            (
                "Input names, in the order of the `u` argument.",
                "INPUTS",
                "[&str; NI]",
                inputs,
            ),
            (
                "Named points, in the order of [`point_positions`].",
                "POINTS",
                "[&str; NPOINTS]",
                points,
            ),
            (
                "Bodies (the ground excluded), in the order of [`body_rotations`].",
                "BODIES",
                "[&str; NBODIES]",
                bodies,
            ),
            (
                "Number of bodies (the ground excluded).",
                "NBODIES",
                "usize",
                n_bodies,
            ),
            (
                "The unit of each coordinate (`rad`, `m`, or the model file's `units`; empty when unknown).",
                "COORDINATE_UNITS",
                "[&str; NQ]",
                strings(model.coordinate_units.iter().map(String::as_str)),
            ),
            (
                "The unit of each input (the model file's `units`; empty when unknown).",
                "INPUT_UNITS",
                "[&str; NI]",
                strings(model.input_units.iter().map(String::as_str)),
            ),
        ],
    );
}

/// `Name { field: value, … }` as the value of a function at `indent`, a field a line.
fn write_struct_literal(code: &mut Code, indent: usize, name: &str, fields: &[(String, String)]) {
    if fields.is_empty() {
        return code.line(indent, &format!("{name} {{}}"));
    }
    code.line(indent, &format!("{name} {{"));
    for (field, value) in fields {
        code.line(indent + INDENT, &format!("{field}: {value},"));
    }
    code.line(indent, "}");
}

/// `Params`, a field per parameter, and its `Default`: the model file's values.
fn write_params(code: &mut Code, model: &ModelSpec, names: &Names<'_>) {
    let fields = &names.params;
    code.doc(
        0,
        "Parameters of the model, defaulting to the model file's values.",
    );
    code.line(0, "#[derive(Clone, Copy, Debug, PartialEq)]");
    code.line(0, "pub struct Params {");
    for (p, field) in model.params.iter().zip(fields) {
        code.doc(INDENT, &format!("`{}` (default {}).", p.name, p.default));
        code.line(INDENT, &format!("pub {field}: f64,"));
    }
    code.block(
        0,
        "}\n\nimpl Default for Params {\n    fn default() -> Self {",
    );
    let defaults: Vec<_> = (model.params.iter().zip(fields))
        .map(|(p, f)| (f.clone(), lit(p.default)))
        .collect();
    write_struct_literal(code, 2 * INDENT, "Params", &defaults);
    code.block(0, "    }\n}");
    code.blank();
    write_params_arrays(code, fields);
}

/// `Params::to_array` and `Params::from_array`, in `PARAMETERS` order.
fn write_params_arrays(code: &mut Code, fields: &[String]) {
    code.line(0, "impl Params {");
    code.doc(INDENT, "The parameters in [`PARAMETERS`] order.");
    code.line(INDENT, "pub fn to_array(&self) -> [f64; NP] {");
    let values = fields.iter().map(|f| Doc::Text(format!("self.{f}")));
    code.expr(2 * INDENT, "", &Doc::array(values.collect()), "");
    code.line(INDENT, "}");
    code.blank();
    code.doc(INDENT, "Parameters from values in [`PARAMETERS`] order.");
    code.line(INDENT, "pub fn from_array(v: &[f64; NP]) -> Self {");
    let from: Vec<_> = (fields.iter().enumerate())
        .map(|(i, f)| (f.clone(), format!("v[{i}]")))
        .collect();
    write_struct_literal(code, 2 * INDENT, "Params", &from);
    code.block(0, "    }\n}");
    code.blank();
}

/// `Bound` up to the statements of `Bound::new`.
const BOUND_HEAD: &str = "\
/// Parameters bound for evaluation: every parameter-only subexpression is computed once here.
#[derive(Clone, Debug, PartialEq)]
pub struct Bound {
    /// The parameters.
    pub p: Params,
    /// The bind-time constants: the parameter-only subexpressions of the equations.
    consts: [f64; NC],
}

impl Bound {
    /// Binds parameters.
    pub fn new(p: Params) -> Self {";

/// The end of `Bound::new`, and `Default` binding the default parameters.
const BOUND_TAIL: &str = "    }
}

impl Default for Bound {
    fn default() -> Self {
        Bound::new(Params::default())
    }
}
";

/// `Bound`: the parameters and the bind-time constants, computed by the `bind` program
/// in `Bound::new`.
fn write_bound(code: &mut Code, bind: &Program, names: &Names<'_>) {
    code.block(0, BOUND_HEAD);
    let mut body = Body::new(bind, Ctx::Bind, names);
    let mut stmts = Code::new();
    body.write_statements(None, &mut Code::new(), &mut stmts, 2 * INDENT);
    code.append(stmts);
    let outs = Doc::array(bind.outputs.iter().map(|&o| body.output(o)).collect());
    code.line(2 * INDENT, "Bound {");
    code.line(3 * INDENT, "p,");
    code.expr(3 * INDENT, "consts: ", &outs, ",");
    code.line(2 * INDENT, "}");
    code.block(0, BOUND_TAIL);
    code.blank();
}

/// `qdd`: `dynamics`, then `solve`; `normalize`.
const QDD: &str = "\
/// The speeds' rates (the coordinate accelerations `q̈` when the speeds are the rates) from `M q̈ = f` (square-root-free Cholesky, LDLᵀ); NaN where `M` is not positive definite.
pub fn qdd(b: &Bound, t: f64, q: &[f64; NQ], qd: &[f64; NU], u: &[f64; NI]) -> [f64; NU] {
    let (m, f) = dynamics(b, t, q, qd, u);
    solve(&m, &f)
}

/// Scales each unit quaternion of [`QUATERNIONS`] in `q` back to unit length (a zero one becomes the identity, `e0 = 1`), then solves the configuration constraints for [`LOOP_COORDINATES`] (Newton).
pub fn normalize(b: &Bound, q: &mut [f64; NQ]) {
    for e in QUATERNIONS {
        let n = e.iter().map(|&i| q[i] * q[i]).sum::<f64>().sqrt();
        if n > 0.0 {
            for i in e {
                q[i] /= n;
            }
        } else {
            q[e[0]] = 1.0;
        }
    }
    ::kanegen_runtime::linalg::assemble(q, &LOOP_COORDINATES, |q| {
        (position_constraints(b, q), position_jacobian(b, q))
    });
}
";

/// The equations and their Jacobians with every derived symbol (modal constant, mode
/// shape value at a parameter position) replaced by its definition in parameters, which
/// the bind step then computes once. Derived symbols depend on parameters only, so the
/// substitution commutes with `∂/∂q`: the Jacobians need not be formed again. One memo
/// serves all expressions, which share most of their nodes.
fn with_derived_substituted(
    model: &mut ModelSpec,
    eq: &Equations,
    jac: &Jacobians,
) -> (Equations, Jacobians) {
    if model.derived.is_empty() {
        return (eq.clone(), jac.clone());
    }
    let map: rustc_hash::FxHashMap<_, _> = model.derived.iter().map(|d| (d.sym, d.def)).collect();
    let a = &mut model.arena;
    let mut memo = rustc_hash::FxHashMap::default();
    let mut sub = |e: Expr| a.substitute_memo(e, &map, &mut memo);
    let jac = Jacobians {
        stiffness: jac.stiffness.iter().map(|&e| sub(e)).collect(),
        damping: jac.damping.iter().map(|&e| sub(e)).collect(),
        input: jac.input.iter().map(|&e| sub(e)).collect(),
    };
    let sub3 = |v: &[Expr; 3], sub: &mut dyn FnMut(Expr) -> Expr| [sub(v[0]), sub(v[1]), sub(v[2])];
    let vecs = |vs: &[[Expr; 3]], sub: &mut dyn FnMut(Expr) -> Expr| -> Vec<[Expr; 3]> {
        vs.iter().map(|v| sub3(v, sub)).collect()
    };
    let eq = Equations {
        kinematics: eq.kinematics.iter().map(|&e| sub(e)).collect(),
        mass_matrix: eq
            .mass_matrix
            .iter()
            .map(|r| r.iter().map(|&e| sub(e)).collect())
            .collect(),
        forcing: eq.forcing.iter().map(|&e| sub(e)).collect(),
        coordinate_forces: eq.coordinate_forces.iter().map(|&e| sub(e)).collect(),
        kinetic_energy: sub(eq.kinetic_energy),
        potential_energy: sub(eq.potential_energy),
        point_positions: vecs(&eq.point_positions, &mut sub),
        point_velocities: vecs(&eq.point_velocities, &mut sub),
        point_accelerations: vecs(&eq.point_accelerations, &mut sub),
        body_rotations: eq
            .body_rotations
            .iter()
            .map(|r| {
                [
                    sub3(&r[0], &mut sub),
                    sub3(&r[1], &mut sub),
                    sub3(&r[2], &mut sub),
                ]
            })
            .collect(),
        body_angular_velocities: vecs(&eq.body_angular_velocities, &mut sub),
        dependent_speeds: eq.dependent_speeds.iter().map(|&e| sub(e)).collect(),
        constraint_forces: eq.constraint_forces.iter().map(|&e| sub(e)).collect(),
        position_constraints: eq.position_constraints.iter().map(|&e| sub(e)).collect(),
        position_jacobian: eq.position_jacobian.iter().map(|&e| sub(e)).collect(),
    };
    (eq, jac)
}

/// The file of a model's module: the header naming its source, then the module's text.
pub fn render(origin: &str, module: &str) -> String {
    format!(
        "// @generated by kanegen-derive from {origin}.\n// Do not edit: change the model and rebuild.\n\n{module}"
    )
}
