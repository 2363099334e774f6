//! The standalone C export of a model (`kanegen emit MODEL --lang c`): a C99 header and
//! source without dependencies beyond `<math.h>` and `<stddef.h>`, printed from the same
//! lowered programs as the Rust module (the same operations in the same order, so the two
//! agree to rounding).
//!
//! Every identifier starts with the model's name: `NAME_params`, `NAME_bound`,
//! `NAME_bind`, `NAME_mass_matrix`, …; arrays are `double *` of the sizes the macros
//! `NAME_NQ`, `NAME_NU`, … give, matrices flat and row-major. Not exported: the
//! linearization (`K`, `C`), the model file's text.

mod body;
mod solve;

use super::functions::{Arg, Function, Sizes};
use super::writer::{Code, Doc};
use super::{Lowered, lower, sizes_of, with_derived_substituted};
use crate::kane::Equations;
use crate::linearize::Jacobians;
use body::{Body, Ctx, Helpers};
use kanegen_frontend::model::ModelSpec;
use kanegen_frontend::symbolic::Expr;

/// A model's C export.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct CExport {
    /// The prefix of every identifier and the stem of the files (`NAME.h`, `NAME.c`).
    pub name: String,
    /// The header `NAME.h`.
    pub header: String,
    /// The source `NAME.c`.
    pub source: String,
}

/// The identifiers a program's text refers to.
pub struct Prefix {
    /// The model's name: the prefix of every identifier.
    pub name: String,
    /// Coordinate names (for `s_q1`).
    pub coords: Vec<String>,
    /// The fields of `NAME_params`, in model order (a C or C++ keyword gets a `_`).
    pub params: Vec<String>,
}

/// C and C++ keywords (and `_Bool`'s friends), which a parameter's field cannot be.
const KEYWORDS: &[&str] = &[
    "auto",
    "break",
    "case",
    "char",
    "const",
    "continue",
    "default",
    "do",
    "double",
    "else",
    "enum",
    "extern",
    "float",
    "for",
    "goto",
    "if",
    "inline",
    "int",
    "long",
    "register",
    "restrict",
    "return",
    "short",
    "signed",
    "sizeof",
    "static",
    "struct",
    "switch",
    "typedef",
    "union",
    "unsigned",
    "void",
    "volatile",
    "while",
    "_Bool",
    "_Complex",
    "_Imaginary",
    "alignas",
    "alignof",
    "and",
    "and_eq",
    "asm",
    "bitand",
    "bitor",
    "bool",
    "catch",
    "class",
    "compl",
    "concept",
    "consteval",
    "constexpr",
    "constinit",
    "const_cast",
    "co_await",
    "co_return",
    "co_yield",
    "decltype",
    "delete",
    "dynamic_cast",
    "explicit",
    "export",
    "false",
    "friend",
    "mutable",
    "namespace",
    "new",
    "noexcept",
    "not",
    "not_eq",
    "nullptr",
    "operator",
    "or",
    "or_eq",
    "private",
    "protected",
    "public",
    "reinterpret_cast",
    "requires",
    "static_assert",
    "static_cast",
    "template",
    "this",
    "thread_local",
    "throw",
    "true",
    "try",
    "typeid",
    "typename",
    "using",
    "virtual",
    "wchar_t",
    "xor",
    "xor_eq",
    "char8_t",
    "char16_t",
    "char32_t",
];

/// The field name of a parameter: its name, with `_` after a keyword.
fn field(name: &str) -> String {
    if KEYWORDS.contains(&name) {
        format!("{name}_")
    } else {
        name.to_owned()
    }
}

/// Why a model name cannot prefix C identifiers, if it cannot.
pub fn name_problem(name: &str) -> Option<String> {
    let ok = name
        .chars()
        .next()
        .is_some_and(|c| c.is_ascii_alphabetic() || c == '_')
        && name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_');
    (!ok).then(|| {
        format!(
            "the model's name `{}` (its file's stem) cannot prefix C identifiers: it must be letters, digits and `_`, not starting with a digit; rename the file",
            name.escape_debug()
        )
    })
}

/// A C string literal: printable ASCII as is (`"` and `\` escaped), every other byte as
/// a three-digit octal escape.
fn c_str(s: &str) -> String {
    let mut out = String::from("\"");
    for b in s.bytes() {
        match b {
            b'"' => out.push_str("\\\""),
            b'\\' => out.push_str("\\\\"),
            b'?' => out.push_str("\\?"),
            0x20..=0x7e => out.push(b as char),
            _ => out.push_str(&format!("\\{b:03o}")),
        }
    }
    out.push('"');
    out
}

/// Text for inside a `/* */` comment: no `*/` ending it, no `/*` (`-Wcomment`), no `??`
/// (a trigraph such as `??/` warns under `-Wall`).
fn comment(s: &str) -> String {
    let mut out = s.replace("*/", "* /").replace("/*", "/ *");
    while out.contains("??") {
        out = out.replace("??", "? ?");
    }
    out
}

/// `/* text */`, its words wrapped within 100 columns, continuation lines indented by 3.
fn comment_lines(code: &mut Code, text: &str) {
    wrap_words(code, "/*", text, " */");
}

/// `lead`, then the words of `text` (made safe for a comment) each after a space, in
/// lines of at most 97 columns, the ones after the first indented by 3, and `tail` after
/// the last word.
fn wrap_words(code: &mut Code, lead: &str, text: &str, tail: &str) {
    let mut line = lead.to_owned();
    let mut on_line = 0;
    let words: Vec<String> = comment(text)
        .split_whitespace()
        .map(str::to_owned)
        .collect();
    for (i, w) in words.iter().enumerate() {
        let extra = if i + 1 == words.len() { tail.len() } else { 0 };
        if on_line > 0 && line.chars().count() + 1 + w.chars().count() + extra > 97 {
            code.line(0, &line);
            line = String::from("  ");
            on_line = 0;
        }
        line.push(' ');
        line.push_str(w);
        on_line += 1;
    }
    line.push_str(tail);
    code.line(0, &line);
}

/// The output parameters of a function: `(name, shape size)` each, or none for a
/// function returning one `double` (the energies).
fn outs(f: Function, sizes: &Sizes) -> Vec<(&'static str, usize)> {
    let size = |shape: &[super::functions::Dim]| shape.iter().map(|&d| sizes.of(d)).product();
    let shapes = f.returns();
    match f {
        Function::KineticEnergy | Function::PotentialEnergy => Vec::new(),
        Function::Dynamics => vec![("m", size(shapes[0])), ("f", size(shapes[1]))],
        Function::MassMatrix => vec![("m", size(shapes[0]))],
        Function::Forcing => vec![("f", size(shapes[0]))],
        _ => vec![("out", size(shapes[0]))],
    }
}

/// The C parameter of an argument.
fn arg_decl(a: Arg) -> String {
    match a {
        Arg::T => "double t".into(),
        _ => format!("const double *{}", a.name()),
    }
}

/// The one-paragraph comment of a function in the header (`NU` etc. the sizes).
fn doc(f: Function, n: &str) -> String {
    let u = n.to_owned() + "_";
    match f {
        Function::MassMatrix => format!(
            "Mass matrix M(q) of M(q) qdd = f(t, q, qd, u) (symmetric, positive definite), into m[{u}NU * {u}NU], row-major."
        ),
        Function::Forcing => format!(
            "Forcing f(t, q, qd, u) of M qdd = f: generalized active forces minus the velocity-product inertia terms, into f[{u}NU]."
        ),
        Function::Dynamics => format!(
            "Mass matrix and forcing together (sharing their common terms): m[{u}NU * {u}NU] row-major, f[{u}NU]."
        ),
        Function::KineticEnergy => "Kinetic energy.".into(),
        Function::PotentialEnergy => "Potential energy of springs and gravity.".into(),
        Function::PointPositions => format!(
            "Position of each named point ({n}_point_names) in ground coordinates, into out[{u}NPOINTS * 3] (x, y, z of each point)."
        ),
        Function::PointVelocities => format!(
            "Velocity of each named point in the ground frame, ground coordinates, into out[{u}NPOINTS * 3]."
        ),
        Function::PointAccelerations => format!(
            "Acceleration of each named point in the ground frame, ground coordinates, given the speeds' rates qdd, into out[{u}NPOINTS * 3]."
        ),
        Function::BodyRotations => format!(
            "Rotation matrix R_N<-body of each body ({n}_body_names; maps body components to ground components), into out[{u}NBODIES * 9], each row-major."
        ),
        Function::BodyAngularVelocities => format!(
            "Angular velocity of each body in the ground frame, ground coordinates, into out[{u}NBODIES * 3]."
        ),
        Function::Linearization => String::new(),
        Function::InputMatrix => format!(
            "Input matrix df/du: how each input enters each equation, into out[{u}NU * {u}NI], row-major."
        ),
        Function::CoordinateForces => format!(
            "The generalized force of the force elements on each speed (springs, dashpots, modal stiffness, `forces` entries), without loads on bodies, gravity and inertia terms, into out[{u}NU]."
        ),
        Function::Kinematics => format!(
            "Kinematic equations: the rate of each coordinate from the speeds qd, into out[{u}NQ]."
        ),
        Function::DependentSpeeds => format!(
            "The dependent speeds ({n}_dependent_speed_names) of the nonholonomic constraints at the state, into out[{u}ND]."
        ),
        Function::ConstraintForces => format!(
            "The constraint forces (the multipliers lambda of B^T lambda in M udot = f + B^T lambda of all speeds), given the independent speeds' rates qdd, into out[{u}ND]."
        ),
        Function::PositionConstraints => format!(
            "The configuration constraints phi(q) (zero on the closed loops), into out[{u}NPC]."
        ),
        Function::PositionJacobian => format!(
            "The derivatives d phi_i / d q_j of the configuration constraints by the coordinates they determine, into out[{u}NPC * {u}NPC], row-major."
        ),
    }
}

/// The signature of an exported function (without `;` or `{`).
fn signature(f: Function, n: &str) -> String {
    let mut params = vec![format!("const {n}_bound *b")];
    params.extend(f.args().iter().map(|&a| arg_decl(a)));
    let sizes_free = Sizes {
        nq: 0,
        nu: 0,
        nd: 0,
        npc: 0,
        ni: 0,
        npoints: 0,
        nbodies: 0,
    };
    let outs = outs(f, &sizes_free);
    params.extend(outs.iter().map(|(o, _)| format!("double *{o}")));
    let ret = if outs.is_empty() { "double" } else { "void" };
    format!("{ret} {n}_{}({})", f.name(), params.join(", "))
}

/// `head(params)` broken after commas to stay within 100 columns.
fn wrapped(code: &mut Code, text: &str, end: &str) {
    let full = format!("{text}{end}");
    if full.len() <= 100 {
        return code.line(0, &full);
    }
    let open = text.find('(').expect("a parameter list");
    let (head, rest) = text.split_at(open + 1);
    let params: Vec<&str> = rest.trim_end_matches(')').split(", ").collect();
    let mut line = head.to_owned();
    for (i, p) in params.iter().enumerate() {
        let piece = if i + 1 == params.len() {
            format!("{p}){end}")
        } else {
            format!("{p},")
        };
        if line.len() + 1 + piece.len() > 100 && line.trim().len() > head.len() {
            code.line(0, line.trim_end());
            line = format!("    {piece}");
        } else {
            if !line.ends_with('(') {
                line.push(' ');
            }
            line.push_str(&piece);
        }
    }
    code.line(0, &line);
}

/// Named temporaries per part function: an evaluation function with more is split into
/// `static` parts (kept out of line) that pass values through a scratch array, as the
/// Rust module's are at 1000. gcc's register allocation is superlinear in a function's
/// size: a 12-mode spinning beam's export took 91 s (user) at -O1 in one piece, 25 s in
/// parts of 250 (most of it the bind step, which stays one function: its values are
/// nearly all outputs, and passing them through the array made it slower).
pub const PART_SIZE: usize = 250;

/// Exports a model as C. `eq` and `jac` as for [`super::module`]; `version` names the
/// generator in the header comment; functions of more than `part_size` named temporaries
/// are split into parts ([`PART_SIZE`] for `kanegen emit`).
pub fn export(
    model: &mut ModelSpec,
    eq: &Equations,
    jac: &Jacobians,
    version: &str,
    part_size: usize,
) -> Result<CExport, String> {
    if let Some(why) = name_problem(&model.name) {
        return Err(why);
    }
    let (eq, jac) = with_derived_substituted(model, eq, jac);
    let mass: Vec<Expr> = Function::MassMatrix.outputs(&eq, &jac);
    let Lowered {
        progs,
        bind,
        n_const,
    } = lower(model, &eq, &jac, |f| f != Function::Linearization);
    let zero: Vec<bool> = mass.iter().map(|&e| model.arena.is_zero(e)).collect();
    let sizes = sizes_of(model);
    let name = model.name.clone();
    let prefix = Prefix {
        name: name.clone(),
        coords: model.coords.iter().map(|c| c.name.clone()).collect(),
        params: model.params.iter().map(|p| field(&p.name)).collect(),
    };
    let header = write_header(model, &prefix, &sizes, n_const, version);
    let mut src = Code::new();
    src.line(0, &format!("/* @generated by kanegen-derive {version} from {}: the C export of model `{name}` (see {name}.h).", comment(&model.origin)));
    src.line(0, "   Do not edit: change the model and export again. */");
    src.blank();
    src.line(0, "#include <math.h>");
    src.line(0, "#include <stddef.h>");
    src.blank();
    src.line(0, &format!("#include \"{name}.h\""));
    src.blank();
    let bodies: Vec<(Function, Body<'_>)> = progs
        .iter()
        .map(|(f, p)| (*f, Body::new(p, Ctx::Eval, &prefix, part_size)))
        .collect();
    let bind_body = Body::new(&bind, Ctx::Bind, &prefix, part_size);
    if bodies.iter().any(|(_, b)| b.split()) {
        // Part functions stay functions: inlined back (each is called once) they would
        // make the one big function they were split from.
        src.block(
            0,
            &format!(
                "#if defined(__GNUC__)\n#define {name}_NOINLINE __attribute__((noinline))\n#else\n#define {name}_NOINLINE\n#endif\n"
            ),
        );
    }
    let helpers = bodies
        .iter()
        .fold(bind_body.helpers(), |h, (_, b)| h.or(b.helpers()));
    solve::write_helpers(&mut src, &prefix, helpers);
    if helpers != Helpers::default() {
        src.blank();
    }
    write_name_lists(&mut src, model, &prefix);
    write_params_functions(&mut src, model, &prefix);
    write_bind(&mut src, &prefix, &bind, &bind_body);
    for ((f, prog), (_, body)) in progs.iter().zip(&bodies) {
        write_function(&mut src, *f, prog, body, &prefix, &sizes);
    }
    solve::write_solve(&mut src, &prefix, sizes.nu.max(1), &padded(&zero, sizes.nu));
    solve::write_qdd(&mut src, &prefix, sizes.nu);
    let loops: Vec<usize> = model.position_constraints().iter().map(|p| p.1).collect();
    solve::write_normalize(&mut src, &prefix, sizes.nq, &model.quaternions, &loops);
    Ok(CExport {
        name,
        header,
        source: src.finish(),
    })
}

/// The structural zeros of the mass matrix (all of a 1 × 1 placeholder when there are
/// no speeds).
fn padded(zero: &[bool], nu: usize) -> Vec<bool> {
    if nu == 0 { vec![false] } else { zero.to_vec() }
}

/// The name lists, each ending with a null pointer.
fn write_name_lists(code: &mut Code, model: &ModelSpec, p: &Prefix) {
    for (list, size, names) in name_lists(model) {
        let mut items: Vec<Doc> = names.iter().map(|s| Doc::Text(c_str(s))).collect();
        items.push(Doc::text("NULL"));
        code.expr(
            0,
            &format!(
                "const char *const {}_{list}[{}_{size} + 1] = ",
                p.name, p.name
            ),
            &Doc::list("{", items, "}"),
            ";",
        );
    }
    code.blank();
}

/// `(list, size macro, names)` of each exported name list.
fn name_lists(model: &ModelSpec) -> Vec<(&'static str, &'static str, Vec<String>)> {
    let bodies = model
        .bodies
        .iter()
        .skip(1)
        .map(|b| b.name.clone())
        .collect();
    vec![
        (
            "coordinate_names",
            "NQ",
            model.coords.iter().map(|c| c.name.clone()).collect(),
        ),
        (
            "speed_names",
            "NU",
            (model.independent().into_iter())
                .map(|k| model.speeds[k].name.clone())
                .collect(),
        ),
        (
            "dependent_speed_names",
            "ND",
            (model.constraints.iter())
                .map(|c| model.speeds[c.dependent].name.clone())
                .collect(),
        ),
        (
            "parameter_names",
            "NP",
            model.params.iter().map(|p| p.name.clone()).collect(),
        ),
        (
            "input_names",
            "NI",
            model.inputs.iter().map(|i| i.0.clone()).collect(),
        ),
        (
            "point_names",
            "NPOINTS",
            model.points.iter().map(|p| p.name.clone()).collect(),
        ),
        ("body_names", "NBODIES", bodies),
        ("coordinate_units", "NQ", model.coordinate_units.clone()),
        ("input_units", "NI", model.input_units.clone()),
    ]
}

/// `NAME_params_default`, `NAME_params_to_array`, `NAME_params_from_array`.
fn write_params_functions(code: &mut Code, model: &ModelSpec, p: &Prefix) {
    let n = &p.name;
    code.line(0, &format!("{n}_params {n}_params_default(void) {{"));
    code.line(4, &format!("{n}_params p;"));
    if model.params.is_empty() {
        code.line(4, "p.no_parameters_ = 0;");
    }
    for (param, f) in model.params.iter().zip(&p.params) {
        code.line(4, &format!("p.{f} = {};", body::lit(param.default)));
    }
    code.line(4, "return p;");
    code.line(0, "}");
    code.blank();
    code.line(
        0,
        &format!("void {n}_params_to_array(const {n}_params *p, double *v) {{"),
    );
    if p.params.is_empty() {
        code.line(4, "(void)p;");
        code.line(4, "(void)v;");
    }
    for (i, f) in p.params.iter().enumerate() {
        code.line(4, &format!("v[{i}] = p->{f};"));
    }
    code.line(0, "}");
    code.blank();
    code.line(
        0,
        &format!("void {n}_params_from_array({n}_params *p, const double *v) {{"),
    );
    if p.params.is_empty() {
        code.line(4, "p->no_parameters_ = 0;");
        code.line(4, "(void)v;");
    }
    for (i, f) in p.params.iter().enumerate() {
        code.line(4, &format!("p->{f} = v[{i}];"));
    }
    code.line(0, "}");
    code.blank();
}

/// `NAME_bind`: the parameters, and the bind program's constants.
fn write_bind(code: &mut Code, p: &Prefix, bind: &crate::cse::Program, body: &Body<'_>) {
    let n = &p.name;
    code.line(
        0,
        &format!("void {n}_bind({n}_bound *b, const {n}_params *p) {{"),
    );
    body.write_statements(code, 4);
    for (i, &o) in bind.outputs.iter().enumerate() {
        code.expr(4, &format!("b->consts[{i}] = "), &body.output(o), ";");
    }
    // After the constants: `p` may point at `b->p`.
    code.line(4, "b->p = *p;");
    code.line(0, "}");
    code.blank();
}

/// One exported function: its statements, then its outputs stored or returned; a split
/// one's part functions first, then the function calling them with the scratch `w`.
fn write_function(
    code: &mut Code,
    f: Function,
    prog: &crate::cse::Program,
    body: &Body<'_>,
    p: &Prefix,
    sizes: &Sizes,
) {
    let outs = outs(f, sizes);
    let mut unused: Vec<&str> = Vec::new();
    if body.split() {
        let mut args = vec!["b"];
        args.extend(f.arg_names());
        let sig = signature(f, &p.name);
        let params = &sig[sig.find('(').expect("a parameter list")..];
        let params: Vec<&str> = params
            .trim_start_matches('(')
            .trim_end_matches(')')
            .split(", ")
            .take(args.len())
            .collect();
        for part in 0..body.n_parts() {
            let head = format!(
                "static {}_NOINLINE void {}_{}_part{part}({}, double *w)",
                p.name,
                p.name,
                f.name(),
                params.join(", ")
            );
            wrapped(code, &head, " {");
            for a in args.iter().chain(&["w"]) {
                code.line(4, &format!("(void){a};"));
            }
            body.write_part(code, 4, part);
            code.line(0, "}");
            code.blank();
        }
        wrapped(code, &sig, " {");
        code.line(4, &format!("double w[{}];", body.n_slots()));
        let call = [args.clone(), vec!["w"]].concat().join(", ");
        for part in 0..body.n_parts() {
            code.line(4, &format!("{}_{}_part{part}({call});", p.name, f.name()));
        }
    } else {
        wrapped(code, &signature(f, &p.name), " {");
        let reads = body.reads();
        if !reads.bound {
            unused.push("b");
        }
        for a in f.args() {
            let read = match a {
                Arg::T => reads.t,
                Arg::Q => reads.q,
                Arg::Qd => reads.qd,
                Arg::Qdd => reads.qdd,
                Arg::U => reads.u,
            };
            if !read {
                unused.push(a.name());
            }
        }
    }
    for (o, size) in &outs {
        if *size == 0 {
            unused.push(o);
        }
    }
    for u in unused {
        code.line(4, &format!("(void){u};"));
    }
    if !body.split() {
        body.write_statements(code, 4);
    }
    if outs.is_empty() {
        code.expr(4, "return ", &body.output(prog.outputs[0]), ";");
    } else {
        let mut k = 0;
        for (o, size) in outs {
            for i in 0..size {
                code.expr(
                    4,
                    &format!("{o}[{i}] = "),
                    &body.output(prog.outputs[k]),
                    ";",
                );
                k += 1;
            }
        }
        debug_assert_eq!(k, prog.outputs.len(), "{}: outputs left over", f.name());
    }
    code.line(0, "}");
    code.blank();
}

/// The header: the comment naming the model and what is exported, the size macros, the
/// parameter and bound structs, the name lists and every function's declaration.
fn write_header(
    model: &ModelSpec,
    p: &Prefix,
    sizes: &Sizes,
    n_const: usize,
    version: &str,
) -> String {
    let n = &p.name;
    let guard = format!("{}_H", n.to_ascii_uppercase());
    let mut h = Code::new();
    h.line(
        0,
        &format!(
            "/* @generated by kanegen-derive {version} from {}: the C export of model `{n}`.",
            comment(&model.origin)
        ),
    );
    h.line(
        0,
        "   Do not edit: change the model and export again (kanegen emit MODEL --lang c).",
    );
    let mut paras: Vec<String> = model
        .description
        .trim()
        .split("\n\n")
        .map(str::to_owned)
        .collect();
    paras.push(format!(
        "C99, no dependencies beyond <math.h> (link with -lm) and <stddef.h>. Every function computes the same operations in the same order as the Rust module kanegen generates for the model (`kanegen emit {n} --lang rust`), so results agree to rounding (compile without floating-point contraction, -ffp-contract=off, for the same bits)."
    ));
    paras.push(format!(
        "Arrays are `double *` of the sizes below; matrices are flat and row-major (entry (i, j) of an NU x NU matrix is m[i * {n}_NU + j]). q holds the {nq} coordinates in the order of {n}_coordinate_names, qd the {nu} speeds in the order of {n}_speed_names (the coordinates' rates unless the model chooses other speeds), qdd their rates, u the {ni} inputs in the order of {n}_input_names (NULL may be passed when there are none). Bind the parameters once ({n}_bind), then evaluate.",
        nq = sizes.nq,
        nu = sizes.nu,
        ni = sizes.ni
    ));
    if !model.constraints.is_empty() {
        paras.push(format!(
            "Constraints: the mass matrix, forcing and qdd are those of the independent speeds (Kane's reduced equations); the dependent speeds follow from {n}_dependent_speeds, every coordinate's rate from {n}_kinematics. {n}_normalize assembles closed loops (Newton) and keeps quaternions unit; call it on q before an evaluation."
        ));
    }
    paras.push(format!(
        "Not exported: the linearization (the Jacobians K and C; take central differences of {n}_dynamics) and the model file's text."
    ));
    for para in paras {
        h.blank();
        wrap_words(&mut h, "  ", &para, "");
    }
    h.line(0, "*/");
    h.blank();
    h.line(0, &format!("#ifndef {guard}"));
    h.line(0, &format!("#define {guard}"));
    h.blank();
    h.line(0, "#ifdef __cplusplus");
    h.line(0, "extern \"C\" {");
    h.line(0, "#endif");
    h.blank();
    let macros: [(&str, usize, &str); 9] = [
        ("NQ", sizes.nq, "generalized coordinates"),
        ("NU", sizes.nu, "(independent) generalized speeds"),
        (
            "ND",
            sizes.nd,
            "dependent speeds (one per nonholonomic constraint)",
        ),
        ("NPC", sizes.npc, "configuration constraints (closed loops)"),
        ("NP", model.params.len(), "parameters"),
        ("NI", sizes.ni, "inputs"),
        ("NPOINTS", sizes.npoints, "named points"),
        ("NBODIES", sizes.nbodies, "bodies (the ground excluded)"),
        ("NC", n_const, "bind-time constants"),
    ];
    for (m, v, what) in macros {
        h.line(0, &format!("#define {n}_{m} {v} /* {what} */"));
    }
    h.blank();
    h.line(
        0,
        "/* The model's parameters (NAME_params_default: the model file's values). */"
            .replace("NAME", n)
            .as_str(),
    );
    h.line(0, &format!("typedef struct {n}_params {{"));
    if model.params.is_empty() {
        h.line(4, "char no_parameters_; /* the model has none */");
    }
    for (param, f) in model.params.iter().zip(&p.params) {
        h.line(
            4,
            &format!(
                "double {f}; /* {} (default {}) */",
                param.name, param.default
            ),
        );
    }
    h.line(0, &format!("}} {n}_params;"));
    h.blank();
    h.line(
        0,
        "/* Parameters bound for evaluation: every parameter-only subexpression computed once. */",
    );
    h.line(0, &format!("typedef struct {n}_bound {{"));
    h.line(4, &format!("{n}_params p;"));
    h.line(4, &format!("double consts[{}];", n_const.max(1)));
    h.line(0, &format!("}} {n}_bound;"));
    h.blank();
    h.line(
        0,
        "/* Name lists, in model order, each ending with NULL. */",
    );
    for (list, size, _) in name_lists(model) {
        h.line(
            0,
            &format!("extern const char *const {n}_{list}[{n}_{size} + 1];"),
        );
    }
    h.blank();
    h.line(0, "/* The model file's parameter values. */");
    h.line(0, &format!("{n}_params {n}_params_default(void);"));
    h.line(
        0,
        "/* The parameters in the order of NAME_parameter_names, into v[NAME_NP]; and back. */"
            .replace("NAME", n)
            .as_str(),
    );
    h.line(
        0,
        &format!("void {n}_params_to_array(const {n}_params *p, double *v);"),
    );
    h.line(
        0,
        &format!("void {n}_params_from_array({n}_params *p, const double *v);"),
    );
    h.line(
        0,
        "/* Binds parameters: b->p = *p and the bind-time constants (p may point at b->p). */",
    );
    h.line(
        0,
        &format!("void {n}_bind({n}_bound *b, const {n}_params *p);"),
    );
    h.blank();
    for f in Function::ALL {
        if f == Function::Linearization {
            continue;
        }
        comment_lines(&mut h, &doc(f, n));
        wrapped(&mut h, &signature(f, n), ";");
    }
    h.blank();
    h.block(
        0,
        &"/* M x = f for the symmetric positive definite mass matrix m[NAME_NU * NAME_NU] (row-major)
   by M = L D L^T (one division per column, no square roots): 0, or 1 and NaN in
   x[NAME_NU] if M is not positive definite. */
int NAME_solve(const double *m, const double *f, double *x);
/* The speeds' rates qdd[NAME_NU] from M qdd = f (NAME_dynamics, then NAME_solve): 0, or
   1 and NaN if M is not positive definite. */
int NAME_qdd(const NAME_bound *b, double t, const double *q, const double *qd,
    const double *u, double *qdd);
/* Scales each unit quaternion of q back to unit length (a zero one becomes the
   identity), then solves the configuration constraints of closed loops for the
   coordinates they determine (Newton; NaN there where it does not converge). Does
   nothing for a model without either. */
void NAME_normalize(const NAME_bound *b, double *q);"
            .replace("NAME", n),
    );
    h.blank();
    h.line(0, "#ifdef __cplusplus");
    h.line(0, "}");
    h.line(0, "#endif");
    h.blank();
    h.line(0, &format!("#endif /* {guard} */"));
    h.finish()
}

#[cfg(test)]
mod tests {
    use super::{body::lit, c_str, comment, field, name_problem};

    #[test]
    fn names_literals_and_strings_are_c() {
        assert!(name_problem("double_pendulum").is_none());
        assert!(name_problem("_x1").is_none());
        assert!(name_problem("2link").is_some());
        assert!(name_problem("my-model").is_some());
        assert!(name_problem("").is_some());
        assert_eq!(field("int"), "int_");
        assert_eq!(field("class"), "class_");
        assert_eq!(field("m1"), "m1");
        assert_eq!(lit(2.0), "2.0");
        assert_eq!(lit(-2.5), "(-2.5)");
        assert_eq!(lit(std::f64::consts::PI), "3.141592653589793");
        assert_eq!(lit(f64::NAN), "NAN");
        assert_eq!(lit(f64::NEG_INFINITY), "(-INFINITY)");
        for x in [1e-300, 5e-324, 1.7976931348623157e308, 0.1 + 0.2] {
            assert_eq!(lit(x).parse::<f64>().unwrap(), x);
        }
        assert_eq!(c_str("N m"), "\"N m\"");
        assert_eq!(c_str("a\"b\\c??="), "\"a\\\"b\\\\c\\?\\?=\"");
        assert_eq!(c_str("°"), "\"\\302\\260\"");
        assert_eq!(comment("a */ b /* c ??/"), "a * / b / * c ? ?/");
        assert_eq!(comment("???"), "? ? ?");
    }
}
