//! Code emission: one Rust module per model, formatted with prettyplease.
//!
//! The module has a parameter struct with the model file's defaults, a bind step that
//! computes every parameter-only subexpression once, and straight-line, allocation-free
//! functions on fixed-size arrays (`mass_matrix`, `forcing`, `dynamics`, `qdd`,
//! energies, named points), plus an implementation of the runtime's dynamic `Model` trait.

use proc_macro2::{Ident, Literal, TokenStream};
use quote::{format_ident, quote};

use crate::cse::{Inst, Lowering, OpCount, Operand, Program};
use crate::kane::Equations;
use crate::linearize::Jacobians;
use crate::model::Model;
use crate::symbolic::{Expr, Func};

/// Where a program's parameters live.
#[derive(Clone, Copy, PartialEq)]
enum Ctx {
    /// Inside `Bound::new(p)`.
    Bind,
    /// Inside a function taking `b: &Bound`.
    Eval,
}

/// Operation counts of each emitted function.
#[derive(Clone, Debug, Default)]
pub struct Stats {
    /// (function name, counts), in emission order.
    pub functions: Vec<(String, OpCount)>,
}

struct Emitter<'m> {
    model: &'m Model,
    params: Vec<Ident>,
}

fn lit(x: f64) -> TokenStream {
    // Refused before emission (`generate` checks every constant); never a panic here.
    if !x.is_finite() {
        return if x.is_nan() {
            quote!(f64::NAN)
        } else if x > 0.0 {
            quote!(f64::INFINITY)
        } else {
            quote!(f64::NEG_INFINITY)
        };
    }
    if x == std::f64::consts::PI {
        return quote!(core::f64::consts::PI);
    }
    if x == -std::f64::consts::PI {
        return quote!((-core::f64::consts::PI));
    }
    let l = Literal::f64_unsuffixed(x.abs());
    if x < 0.0 { quote!((-#l)) } else { quote!(#l) }
}

/// A Rust identifier for a model name (raw when it is a keyword: `r#type`).
fn field_ident(name: &str) -> Ident {
    const KEYWORDS: &[&str] = &[
        "as", "async", "await", "break", "const", "continue", "dyn", "else", "enum", "extern",
        "false", "fn", "for", "gen", "if", "impl", "in", "let", "loop", "match", "mod", "move",
        "mut", "pub", "ref", "return", "static", "struct", "trait", "true", "type", "unsafe",
        "use", "where", "while", "abstract", "become", "box", "do", "final", "macro", "override",
        "priv", "typeof", "unsized", "virtual", "yield", "try",
    ];
    if KEYWORDS.contains(&name) {
        Ident::new_raw(name, proc_macro2::Span::call_site())
    } else {
        format_ident!("{}", name)
    }
}

/// Precedence of an emitted expression: 1 sum, 2 product, 3 atom or method call.
type Prec = u8;

struct Body<'p> {
    prog: &'p Program,
    inline: Vec<bool>,
    names: Vec<Option<Ident>>,
    ctx: Ctx,
    /// Split programs only: the part that computes each temporary, and the slot of the
    /// scratch array `w` through which later parts read it.
    part: Vec<usize>,
    slot: Vec<Option<usize>>,
    /// The part being emitted (`usize::MAX`: the calling function, which reads `w`).
    current: std::cell::Cell<usize>,
}

/// Named temporaries per part of a split function. Functions of many thousands of
/// statements overflow rustc's stack in debug builds and take minutes to optimize
/// (superlinear in LLVM), so big programs become a sequence of part functions.
const PART_SIZE: usize = 1000;

/// The arguments of an emitted evaluation function: the declarations of its signature
/// (the one place they are written) and the call forwarding them to its part functions.
struct Args {
    decl: TokenStream,
    call: TokenStream,
}

fn args_of(fname: &str) -> Args {
    let names: &[&str] = match fname {
        "mass_matrix" | "potential_energy" | "point_positions" | "body_rotations" => &["q"],
        "forcing" | "dynamics" => &["t", "q", "qd", "u"],
        "kinetic_energy" | "point_velocities" | "body_angular_velocities" => &["q", "qd"],
        "point_accelerations" => &["q", "qd", "qdd"],
        "linearization" => &["t", "q", "qd", "qdd", "u"],
        "input_matrix" => &["t", "q", "qd", "u"],
        other => unreachable!("no argument list for {other}"),
    };
    let mut decl = quote!(b: &Bound);
    let mut call = quote!(b);
    for n in names {
        let id = format_ident!("{}", n);
        let ty = match *n {
            "t" => quote!(f64),
            "u" => quote!(&[f64; NI]),
            _ => quote!(&[f64; NQ]),
        };
        decl.extend(quote!(, #id: #ty));
        call.extend(quote!(, #id));
    }
    Args { decl, call }
}

impl Emitter<'_> {
    fn operand(&self, body: &Body<'_>, o: Operand) -> (TokenStream, Prec) {
        match o {
            Operand::Temp(t) if body.inline[t] => self.inst(body, t),
            Operand::Temp(t) => match body.slot[t] {
                Some(k) if body.part[t] < body.current.get() => {
                    let k = Literal::usize_unsuffixed(k);
                    (quote!(w[#k]), 3)
                }
                _ => {
                    let n = body.names[t].as_ref().expect("named temporary");
                    (quote!(#n), 3)
                }
            },
            Operand::Lit(x) => (lit(x), 3),
            Operand::Param(i) => {
                let n = &self.params[i];
                match body.ctx {
                    Ctx::Bind => (quote!(p.#n), 3),
                    Ctx::Eval => (quote!(b.p.#n), 3),
                }
            }
            Operand::Const(i) => {
                let i = Literal::usize_unsuffixed(i);
                (quote!(b.c[#i]), 3)
            }
            Operand::Coord(i) => {
                let i = Literal::usize_unsuffixed(i);
                (quote!(q[#i]), 3)
            }
            Operand::Speed(i) => {
                let i = Literal::usize_unsuffixed(i);
                (quote!(qd[#i]), 3)
            }
            Operand::Accel(i) => {
                let i = Literal::usize_unsuffixed(i);
                (quote!(qdd[#i]), 3)
            }
            Operand::Input(i) => {
                let i = Literal::usize_unsuffixed(i);
                (quote!(u[#i]), 3)
            }
            Operand::Time => (quote!(t), 3),
        }
    }

    fn at_least(&self, body: &Body<'_>, o: Operand, min: Prec) -> TokenStream {
        let (t, p) = self.operand(body, o);
        if p < min { quote!((#t)) } else { t }
    }

    fn inst(&self, body: &Body<'_>, k: usize) -> (TokenStream, Prec) {
        match &body.prog.insts[k] {
            Inst::Add { plus, minus } => {
                // Extended in place: rebuilding `#out + #t` per term is quadratic in the
                // width of a sum.
                let mut out = TokenStream::new();
                for (i, &o) in plus.iter().enumerate() {
                    if i > 0 {
                        out.extend(quote!(+));
                    }
                    out.extend(self.at_least(body, o, 1));
                }
                for &o in minus {
                    out.extend(quote!(-));
                    out.extend(self.at_least(body, o, 2));
                }
                (
                    out,
                    if plus.is_empty() && minus.len() == 1 {
                        2
                    } else {
                        1
                    },
                )
            }
            Inst::Mul { coeff, num, den } => {
                let mut out = TokenStream::new();
                let mut first = true;
                if coeff.abs() != 1.0 {
                    out = lit(coeff.abs());
                    first = false;
                }
                for &o in num {
                    if first && matches!(o, Operand::Lit(x) if x == 1.0) && !den.is_empty() {
                        out = quote!(1.0);
                        first = false;
                        continue;
                    }
                    if !first {
                        out.extend(quote!(*));
                    }
                    out.extend(self.at_least(body, o, 2));
                    first = false;
                }
                if !den.is_empty() {
                    let mut d = TokenStream::new();
                    for (i, &o) in den.iter().enumerate() {
                        if i > 0 {
                            d.extend(quote!(*));
                        }
                        d.extend(self.at_least(body, o, if den.len() == 1 { 3 } else { 2 }));
                    }
                    out = if den.len() == 1 {
                        quote!(#out / #d)
                    } else {
                        quote!(#out / (#d))
                    };
                }
                if *coeff < 0.0 {
                    (quote!(-(#out)), 2)
                } else {
                    (out, 2)
                }
            }
            Inst::Powi(x, k) => {
                let t = self.at_least(body, *x, 3);
                let k = Literal::i32_unsuffixed(*k);
                (quote!(#t.powi(#k)), 3)
            }
            Inst::Call(f, x) => {
                let t = self.at_least(body, *x, 3);
                let m = format_ident!(
                    "{}",
                    match f {
                        Func::Ln => "ln",
                        other => other.name(),
                    }
                );
                (quote!(#t.#m()), 3)
            }
        }
    }

    /// The statements of a program (its `let`s) and the part functions it calls when it is
    /// split; its outputs are then emitted with [`Emitter::operand`].
    #[allow(
        clippy::needless_range_loop,
        reason = "k indexes the instructions and their use counts together"
    )]
    fn body<'p>(
        &self,
        prog: &'p Program,
        ctx: Ctx,
        fname: &str,
    ) -> (Body<'p>, TokenStream, TokenStream) {
        let n = prog.insts.len();
        let uses = prog.uses();
        // Outputs get names: one huge return expression overflows rustc's stack.
        let mut is_output = vec![false; n];
        for o in &prog.outputs {
            if let Operand::Temp(t) = o {
                is_output[*t] = true;
            }
        }
        let mut body = Body {
            prog,
            inline: vec![false; n],
            names: vec![None; n],
            ctx,
            part: vec![0; n],
            slot: vec![None; n],
            current: std::cell::Cell::new(0),
        };
        let mut n_temp = 0usize;
        let mut named = Vec::new();
        for k in 0..n {
            // sin/cos of a coordinate get names from the model (`s_q1`, `c_q1`).
            let trig_name = match &prog.insts[k] {
                Inst::Call(f @ (Func::Sin | Func::Cos), Operand::Coord(i)) => Some(format_ident!(
                    "{}_{}",
                    if *f == Func::Sin { "s" } else { "c" },
                    self.model.coords[*i].name
                )),
                _ => None,
            };
            if trig_name.is_none() && uses[k] <= 1 && !is_output[k] {
                body.inline[k] = true;
                continue;
            }
            body.names[k] = Some(trig_name.unwrap_or_else(|| {
                n_temp += 1;
                format_ident!("t{}", n_temp - 1)
            }));
            named.push(k);
        }
        let split = ctx == Ctx::Eval && named.len() > PART_SIZE;
        if !split {
            let mut stmts = TokenStream::new();
            for &k in &named {
                let (value, _) = self.inst(&body, k);
                let name = body.names[k].as_ref().expect("named");
                stmts.extend(quote!(let #name = #value;));
            }
            return (body, stmts, TokenStream::new());
        }
        // Parts: named temporaries in order, PART_SIZE a part; an inlined instruction
        // belongs to the part of its one consumer.
        let mut consumer = vec![usize::MAX; n];
        for j in 0..n {
            for o in prog.insts[j].operands() {
                if let Operand::Temp(t) = *o {
                    if body.inline[t] {
                        consumer[t] = j;
                    }
                }
            }
        }
        let mut rank = vec![0; n];
        for (r, &k) in named.iter().enumerate() {
            rank[k] = r;
        }
        for k in (0..n).rev() {
            body.part[k] = if !body.inline[k] {
                rank[k] / PART_SIZE
            } else if consumer[k] == usize::MAX {
                0
            } else {
                body.part[consumer[k]]
            };
        }
        let mut n_slot = 0;
        let mut export = |body: &mut Body<'_>, t: usize| {
            if body.slot[t].is_none() {
                body.slot[t] = Some(n_slot);
                n_slot += 1;
            }
        };
        for j in 0..n {
            for o in prog.insts[j].operands() {
                if let Operand::Temp(t) = *o {
                    if !body.inline[t] && body.part[j] > body.part[t] {
                        export(&mut body, t);
                    }
                }
            }
        }
        for &k in &named {
            if is_output[k] {
                export(&mut body, k);
            }
        }
        let nw = Literal::usize_unsuffixed(n_slot.max(1));
        let args = args_of(fname);
        let decl = &args.decl;
        let call = &args.call;
        let mut parts = TokenStream::new();
        let mut stmts = quote!(let mut w = [0.0f64; #nw];);
        for (p, chunk) in named.chunks(PART_SIZE).enumerate() {
            body.current.set(p);
            let mut part_stmts = TokenStream::new();
            for &k in chunk {
                let (value, _) = self.inst(&body, k);
                let name = body.names[k].as_ref().expect("named");
                part_stmts.extend(quote!(let #name = #value;));
                if let Some(slot) = body.slot[k] {
                    let slot = Literal::usize_unsuffixed(slot);
                    part_stmts.extend(quote!(w[#slot] = #name;));
                }
            }
            let part_fn = format_ident!("{}_part{}", fname, p);
            let doc = format!(" Part {p} of [`{fname}`] (split to keep functions small).");
            parts.extend(quote! {
                #[doc = #doc]
                #[inline(never)]
                #[allow(unused_variables, reason = "a part need not read every argument")]
                fn #part_fn(#decl, w: &mut [f64; #nw]) {
                    #part_stmts
                }
            });
            stmts.extend(quote!(#part_fn(#call, &mut w);));
        }
        body.current.set(usize::MAX);
        (body, stmts, parts)
    }
}

/// Emits the module of a model (without the header; see [`render`]).
/// `jac` are the Jacobians of `eq` (formed once by [`crate::generate_with_stats`], which
/// also checks their constants).
pub fn module(model: &mut Model, eq: &Equations, jac: &Jacobians) -> (TokenStream, Stats) {
    let n_q = model.n_q();
    let (eq, jac) = with_derived_substituted(model, eq, jac);
    let eq = &eq;
    let mut mm_flat = Vec::with_capacity(n_q * n_q);
    for row in &eq.mass_matrix {
        mm_flat.extend_from_slice(row);
    }
    let mut stats = Stats::default();
    let points: Vec<Expr> = eq.point_positions.iter().flatten().copied().collect();
    let point_vels: Vec<Expr> = eq.point_velocities.iter().flatten().copied().collect();
    let point_accs: Vec<Expr> = eq.point_accelerations.iter().flatten().copied().collect();
    let rotations: Vec<Expr> = eq
        .body_rotations
        .iter()
        .flatten()
        .flatten()
        .copied()
        .collect();
    let omegas: Vec<Expr> = eq
        .body_angular_velocities
        .iter()
        .flatten()
        .copied()
        .collect();
    let mut lin_outputs = jac.stiffness.clone();
    lin_outputs.extend_from_slice(&jac.damping);
    let mut dyn_outputs = mm_flat.clone();
    dyn_outputs.extend_from_slice(&eq.forcing);
    let progs;
    let bind;
    let consts;
    {
        let mut low = Lowering::new(&mut model.arena);
        progs = vec![
            ("mass_matrix", low.program(&mm_flat)),
            ("forcing", low.program(&eq.forcing)),
            ("dynamics", low.program(&dyn_outputs)),
            ("kinetic_energy", low.program(&[eq.kinetic_energy])),
            ("potential_energy", low.program(&[eq.potential_energy])),
            ("point_positions", low.program(&points)),
            ("point_velocities", low.program(&point_vels)),
            ("point_accelerations", low.program(&point_accs)),
            ("body_rotations", low.program(&rotations)),
            ("body_angular_velocities", low.program(&omegas)),
            ("linearization", low.program(&lin_outputs)),
            ("input_matrix", low.program(&jac.input)),
        ];
        bind = low.bind_program();
        consts = low.consts.len();
    }
    stats.functions.push(("bind".into(), bind.op_count()));
    for (name, p) in &progs {
        stats.functions.push(((*name).into(), p.op_count()));
    }
    let em = Emitter {
        model,
        params: model.params.iter().map(|p| field_ident(&p.name)).collect(),
    };

    let nq = Literal::usize_unsuffixed(n_q);
    let np = Literal::usize_unsuffixed(model.params.len());
    let ni = Literal::usize_unsuffixed(model.inputs.len());
    let npt = Literal::usize_unsuffixed(model.points.len());
    let nc = Literal::usize_unsuffixed(consts);
    let name = &model.name;
    let origin = &model.origin;
    let description = model.description.trim();
    let coord_names: Vec<&str> = model.coords.iter().map(|c| c.name.as_str()).collect();
    let param_names: Vec<&str> = model.params.iter().map(|p| p.name.as_str()).collect();
    let input_names: Vec<&str> = model.inputs.iter().map(|i| i.0.as_str()).collect();
    let point_names: Vec<&str> = model.points.iter().map(|p| p.name.as_str()).collect();
    let body_names: Vec<&str> = model
        .bodies
        .iter()
        .skip(1)
        .map(|b| b.name.as_str())
        .collect();
    let nbodies = Literal::usize_unsuffixed(body_names.len());
    let fields = &em.params;
    let defaults: Vec<TokenStream> = model.params.iter().map(|p| lit(p.default)).collect();
    let field_idx: Vec<Literal> = (0..model.params.len())
        .map(Literal::usize_unsuffixed)
        .collect();
    let field_docs: Vec<String> = model
        .params
        .iter()
        .map(|p| format!(" `{}` (default {}).", p.name, p.default))
        .collect();

    let (bind_body, bind_stmts, _) = em.body(&bind, Ctx::Bind, "bind");
    let bind_outs: Vec<TokenStream> = bind
        .outputs
        .iter()
        .map(|&o| em.operand(&bind_body, o).0)
        .collect();

    let mut fns = TokenStream::new();
    let sig_doc = |s: &str| format!(" {s}");
    for (fname, prog) in &progs {
        let (body, stmts, parts) = em.body(prog, Ctx::Eval, fname);
        fns.extend(parts);
        let outs: Vec<TokenStream> = prog
            .outputs
            .iter()
            .map(|&o| em.operand(&body, o).0)
            .collect();
        let f = format_ident!("{}", fname);
        // One argument list per function: the signature and its part functions' calls.
        let decl = args_of(fname).decl;
        let item = match *fname {
            "mass_matrix" => {
                let rows: Vec<TokenStream> =
                    outs.chunks(n_q.max(1)).map(|r| quote!([#(#r),*])).collect();
                let doc = sig_doc(&format!(
                    "Mass matrix `M(q)` of `M(q) q̈ = f(q, q̇, t, u)`: the Kane coefficients `w_ij`; symmetric, {n_q} × {n_q}."
                ));
                quote! {
                    #[doc = #doc]
                    pub fn #f(#decl) -> [[f64; NQ]; NQ] {
                        #stmts
                        [#(#rows),*]
                    }
                }
            }
            "forcing" => {
                let doc = sig_doc(
                    "Forcing `f(q, q̇, t, u)` of `M(q) q̈ = f`: generalized active forces (springs, dashpots, inputs, gravity, loads) minus the velocity-product inertia terms.",
                );
                quote! {
                    #[doc = #doc]
                    pub fn #f(#decl) -> [f64; NQ] {
                        #stmts
                        [#(#outs),*]
                    }
                }
            }
            "dynamics" => {
                let rows: Vec<TokenStream> = outs[..n_q * n_q]
                    .chunks(n_q.max(1))
                    .map(|r| quote!([#(#r),*]))
                    .collect();
                let fo = &outs[n_q * n_q..];
                let doc = sig_doc("Mass matrix and forcing together, sharing their common terms.");
                quote! {
                    #[doc = #doc]
                    pub fn #f(#decl) -> ([[f64; NQ]; NQ], [f64; NQ]) {
                        #stmts
                        ([#(#rows),*], [#(#fo),*])
                    }
                }
            }
            "kinetic_energy" => {
                let o = &outs[0];
                quote! {
                    #[doc = " Kinetic energy."]
                    pub fn #f(#decl) -> f64 {
                        #stmts
                        #o
                    }
                }
            }
            "potential_energy" => {
                let o = &outs[0];
                quote! {
                    #[doc = " Potential energy of springs and gravity."]
                    pub fn #f(#decl) -> f64 {
                        #stmts
                        #o
                    }
                }
            }
            "point_positions" | "point_velocities" | "point_accelerations" => {
                let rows: Vec<TokenStream> = outs.chunks(3).map(|r| quote!([#(#r),*])).collect();
                let doc = match *fname {
                    "point_positions" => {
                        " Position of each named point ([`POINTS`]) in ground coordinates."
                    }
                    "point_velocities" => {
                        " Velocity of each named point ([`POINTS`]) in the ground frame, ground coordinates."
                    }
                    _ => {
                        " Acceleration of each named point ([`POINTS`]) in the ground frame, ground coordinates, given `q̈`."
                    }
                };
                quote! {
                    #[doc = #doc]
                    pub fn #f(#decl) -> [[f64; 3]; NPOINTS] {
                        #stmts
                        [#(#rows),*]
                    }
                }
            }
            "body_rotations" => {
                let mats: Vec<TokenStream> = outs
                    .chunks(9)
                    .map(|m| {
                        let rows: Vec<TokenStream> =
                            m.chunks(3).map(|r| quote!([#(#r),*])).collect();
                        quote!([#(#rows),*])
                    })
                    .collect();
                quote! {
                    #[doc = " Rotation `R_N←body` of each body of [`BODIES`] (maps body components to ground components)."]
                    pub fn #f(#decl) -> [[[f64; 3]; 3]; NBODIES] {
                        #stmts
                        [#(#mats),*]
                    }
                }
            }
            "body_angular_velocities" => {
                let rows: Vec<TokenStream> = outs.chunks(3).map(|r| quote!([#(#r),*])).collect();
                quote! {
                    #[doc = " Angular velocity of each body of [`BODIES`] in the ground frame, ground coordinates."]
                    pub fn #f(#decl) -> [[f64; 3]; NBODIES] {
                        #stmts
                        [#(#rows),*]
                    }
                }
            }
            "linearization" => {
                let k_rows: Vec<TokenStream> = outs[..n_q * n_q]
                    .chunks(n_q.max(1))
                    .map(|r| quote!([#(#r),*]))
                    .collect();
                let c_rows: Vec<TokenStream> = outs[n_q * n_q..]
                    .chunks(n_q.max(1))
                    .map(|r| quote!([#(#r),*]))
                    .collect();
                let doc = sig_doc(
                    "Jacobians `(K, C)` of the residual `r = M(q) q̈ − f(q, q̇, t, u)`: `K = ∂r/∂q` (with the `∂M/∂q · q̈` part) and `C = ∂r/∂q̇`, at the given state and accelerations; small motions obey `M δq̈ + C δq̇ + K δq = 0`.",
                );
                quote! {
                    #[doc = #doc]
                    #[allow(unused_variables, reason = "a model's Jacobians need not depend on every argument")]
                    pub fn #f(#decl) -> ([[f64; NQ]; NQ], [[f64; NQ]; NQ]) {
                        #stmts
                        ([#(#k_rows),*], [#(#c_rows),*])
                    }
                }
            }
            "input_matrix" => {
                let ni = model.inputs.len();
                let rows: Vec<TokenStream> = if ni == 0 {
                    (0..n_q).map(|_| quote!([])).collect()
                } else {
                    outs.chunks(ni).map(|r| quote!([#(#r),*])).collect()
                };
                let doc = sig_doc(
                    "Input matrix `∂f/∂u` of `M(q) q̈ = f(q, q̇, t, u)`: how each input enters each equation, `NQ × NI`.",
                );
                quote! {
                    #[doc = #doc]
                    #[allow(unused_variables, reason = "a model's input matrix need not depend on every argument")]
                    pub fn #f(#decl) -> [[f64; NI]; NQ] {
                        #stmts
                        [#(#rows),*]
                    }
                }
            }
            _ => unreachable!("every program has an emitter"),
        };
        fns.extend(item);
    }

    let zero: Vec<bool> = mm_flat.iter().map(|&e| model.arena.is_zero(e)).collect();
    let solve_fn = solve_function(n_q, &zero);
    let tokens = quote! {
        use crate::BoundModel;

        #[doc = " Model name (file stem)."]
        pub const NAME: &str = #name;
        #[doc = " Model file, workspace-relative."]
        pub const ORIGIN: &str = #origin;
        #[doc = " Description from the model file."]
        pub const DESCRIPTION: &str = #description;
        #[doc = " Number of generalized coordinates (and speeds, the coordinate rates)."]
        pub const NQ: usize = #nq;
        #[doc = " Number of parameters."]
        pub const NP: usize = #np;
        #[doc = " Number of inputs."]
        pub const NI: usize = #ni;
        #[doc = " Number of named points."]
        pub const NPOINTS: usize = #npt;
        #[doc = " Number of bind-time constants."]
        pub const NC: usize = #nc;
        #[doc = " Coordinate names, in model order."]
        pub const COORDINATES: [&str; NQ] = [#(#coord_names),*];
        #[doc = " Parameter names, in the order of [`Params::to_array`]."]
        pub const PARAMETERS: [&str; NP] = [#(#param_names),*];
        #[doc = " Input names, in the order of the `u` argument."]
        pub const INPUTS: [&str; NI] = [#(#input_names),*];
        #[doc = " Named points, in the order of [`point_positions`]."]
        pub const POINTS: [&str; NPOINTS] = [#(#point_names),*];
        #[doc = " Bodies (the ground excluded), in the order of [`body_rotations`]."]
        pub const BODIES: [&str; NBODIES] = [#(#body_names),*];
        #[doc = " Number of bodies (the ground excluded)."]
        pub const NBODIES: usize = #nbodies;

        #[doc = " Parameters of the model, defaulting to the model file's values."]
        #[derive(Clone, Copy, Debug, PartialEq)]
        pub struct Params {
            #(#[doc = #field_docs] pub #fields: f64,)*
        }

        impl Default for Params {
            fn default() -> Self {
                Params { #(#fields: #defaults,)* }
            }
        }

        impl Params {
            #[doc = " The parameters in [`PARAMETERS`] order."]
            pub fn to_array(&self) -> [f64; NP] {
                [#(self.#fields),*]
            }
            #[doc = " Parameters from values in [`PARAMETERS`] order."]
            pub fn from_array(v: &[f64; NP]) -> Self {
                Params { #(#fields: v[#field_idx],)* }
            }
        }

        #[doc = " Parameters bound for evaluation: every parameter-only subexpression is computed once here."]
        #[derive(Clone, Debug, PartialEq)]
        pub struct Bound {
            #[doc = " The parameters."]
            pub p: Params,
            c: [f64; NC],
        }

        impl Bound {
            #[doc = " Binds parameters."]
            pub fn new(p: Params) -> Self {
                #bind_stmts
                Bound { p, c: [#(#bind_outs),*] }
            }
        }

        impl Default for Bound {
            fn default() -> Self {
                Bound::new(Params::default())
            }
        }

        #fns

        #solve_fn

        #[doc = " Coordinate accelerations `q̈` from `M q̈ = f` (square-root-free Cholesky, LDLᵀ); NaN where `M` is not positive definite."]
        pub fn qdd(b: &Bound, t: f64, q: &[f64; NQ], qd: &[f64; NQ], u: &[f64; NI]) -> [f64; NQ] {
            let (m, f) = dynamics(b, t, q, qd, u);
            solve(&m, &f)
        }

        #[doc = " The model, for use by name through [`crate::Model`]."]
        pub struct ModelImpl;

        #[doc = " The model's entry in the registry."]
        pub static MODEL: ModelImpl = ModelImpl;

        impl crate::Model for ModelImpl {
            fn name(&self) -> &'static str { NAME }
            fn origin(&self) -> &'static str { ORIGIN }
            fn description(&self) -> &'static str { DESCRIPTION }
            fn source(&self) -> &'static str { SOURCE }
            fn coordinates(&self) -> &'static [&'static str] { &COORDINATES }
            fn parameters(&self) -> &'static [&'static str] { &PARAMETERS }
            fn default_parameters(&self) -> Vec<f64> { Params::default().to_array().to_vec() }
            fn inputs(&self) -> &'static [&'static str] { &INPUTS }
            fn points(&self) -> &'static [&'static str] { &POINTS }
            fn bodies(&self) -> &'static [&'static str] { &BODIES }
            fn bind(&self, params: &[f64]) -> Box<dyn BoundModel> {
                Box::new(Bound::new(Params::from_array(crate::dynamic::fixed(params))))
            }
        }

        impl BoundModel for Bound {
            fn model(&self) -> &'static dyn crate::Model { &MODEL }
            fn mass_matrix(&self, q: &[f64], out: &mut [f64]) {
                crate::dynamic::matrix_out(&mass_matrix(self, crate::dynamic::fixed(q)), out);
            }
            fn dynamics(&self, t: f64, q: &[f64], qd: &[f64], u: &[f64], m_out: &mut [f64], f_out: &mut [f64]) {
                let (m, f) = dynamics(self, t, crate::dynamic::fixed(q), crate::dynamic::fixed(qd), crate::dynamic::fixed(u));
                crate::dynamic::matrix_out(&m, m_out);
                f_out.copy_from_slice(&f);
            }
            fn forcing(&self, t: f64, q: &[f64], qd: &[f64], u: &[f64], out: &mut [f64]) {
                let f = forcing(self, t, crate::dynamic::fixed(q), crate::dynamic::fixed(qd), crate::dynamic::fixed(u));
                out.copy_from_slice(&f);
            }
            fn qdd(&self, t: f64, q: &[f64], qd: &[f64], u: &[f64], out: &mut [f64]) {
                let a = qdd(self, t, crate::dynamic::fixed(q), crate::dynamic::fixed(qd), crate::dynamic::fixed(u));
                out.copy_from_slice(&a);
            }
            fn kinetic_energy(&self, q: &[f64], qd: &[f64]) -> f64 {
                kinetic_energy(self, crate::dynamic::fixed(q), crate::dynamic::fixed(qd))
            }
            fn potential_energy(&self, q: &[f64]) -> f64 {
                potential_energy(self, crate::dynamic::fixed(q))
            }
            fn point_positions(&self, q: &[f64], out: &mut [[f64; 3]]) {
                out.copy_from_slice(&point_positions(self, crate::dynamic::fixed(q)));
            }
            fn point_velocities(&self, q: &[f64], qd: &[f64], out: &mut [[f64; 3]]) {
                out.copy_from_slice(&point_velocities(self, crate::dynamic::fixed(q), crate::dynamic::fixed(qd)));
            }
            fn body_angular_velocities(&self, q: &[f64], qd: &[f64], out: &mut [[f64; 3]]) {
                out.copy_from_slice(&body_angular_velocities(self, crate::dynamic::fixed(q), crate::dynamic::fixed(qd)));
            }
            fn body_rotations(&self, q: &[f64], out: &mut [[[f64; 3]; 3]]) {
                out.copy_from_slice(&body_rotations(self, crate::dynamic::fixed(q)));
            }
            fn linearization(&self, t: f64, q: &[f64], qd: &[f64], qdd: &[f64], u: &[f64], k_out: &mut [f64], c_out: &mut [f64]) {
                let (k, c) = linearization(self, t, crate::dynamic::fixed(q), crate::dynamic::fixed(qd), crate::dynamic::fixed(qdd), crate::dynamic::fixed(u));
                crate::dynamic::matrix_out(&k, k_out);
                crate::dynamic::matrix_out(&c, c_out);
            }
            fn input_matrix(&self, t: f64, q: &[f64], qd: &[f64], u: &[f64], out: &mut [f64]) {
                let m = input_matrix(self, t, crate::dynamic::fixed(q), crate::dynamic::fixed(qd), crate::dynamic::fixed(u));
                assert_eq!(out.len(), NQ * NI, "input matrix output needs {} values", NQ * NI);
                for (i, row) in m.iter().enumerate() {
                    out[i * NI..(i + 1) * NI].copy_from_slice(row);
                }
            }
            fn point_accelerations(&self, q: &[f64], qd: &[f64], qdd: &[f64], out: &mut [[f64; 3]]) {
                let a = point_accelerations(self, crate::dynamic::fixed(q), crate::dynamic::fixed(qd), crate::dynamic::fixed(qdd));
                out.copy_from_slice(&a);
            }
        }
    };
    (tokens, stats)
}

/// Largest size for which the solve is emitted as straight-line code; bigger systems use
/// the loops of `linalg::solve_spd`. Alone, the unrolled solve of 24 coordinates is twice
/// as fast as the loops (0.63 against 1.34 µs), but after the emitted `dynamics` the two
/// straight-line bodies together no longer fit the instruction cache and `qdd` got slower
/// (2.1 against 1.8 µs); for 14 coordinates `qdd` goes from 0.61 to 0.43 µs.
const UNROLLED_SOLVE_MAX: usize = 16;

/// `solve(m, f)`: `M x = f` by the square-root-free Cholesky factorization `M = L D Lᵀ`,
/// the arithmetic of `linalg::solve_spd` in the same order (the same results to the bit),
/// written out for this model's size with the structural zeros of its mass matrix (and
/// their fill-in) left out. Straight-line code lets the processor overlap the independent
/// chains of a column: about twice as fast as the loops for 14 coordinates.
#[allow(
    clippy::needless_range_loop,
    reason = "the factorization's indices name the emitted variables"
)]
fn solve_function(n: usize, zero: &[bool]) -> TokenStream {
    let doc = " `M x = f` for the symmetric positive definite mass matrix, by `M = L D Lᵀ` (one division per column, no square roots); NaN if `M` is not positive definite.";
    if n > UNROLLED_SOLVE_MAX || n == 0 {
        return quote! {
            #[doc = #doc]
            pub fn solve(m: &[[f64; NQ]; NQ], f: &[f64; NQ]) -> [f64; NQ] {
                crate::linalg::solve_spd(m, f)
            }
        };
    }
    let id = |p: &str, i: usize, j: usize| format_ident!("{}_{}_{}", p, i, j);
    let lit_i = |i: usize| Literal::usize_unsuffixed(i);
    // nz[i][j] (j < i): L[i][j] is not structurally zero.
    let mut nz = vec![vec![false; n]; n];
    let mut body = TokenStream::new();
    for j in 0..n {
        let (jj, dj, invj) = (
            lit_i(j),
            format_ident!("d_{}", j),
            format_ident!("inv_{}", j),
        );
        let mut terms = TokenStream::new();
        for k in 0..j {
            if nz[j][k] {
                let (l, ld) = (id("l", j, k), id("ld", j, k));
                terms.extend(quote!(- #l * #ld));
            }
        }
        body.extend(quote! {
            let #dj = m[#jj][#jj] #terms;
            if !(#dj > 0.0 && #dj.is_finite()) {
                return [f64::NAN; NQ];
            }
            let #invj = 1.0 / #dj;
        });
        for i in j + 1..n {
            let mut terms = TokenStream::new();
            let mut any = !zero[i * n + j];
            for k in 0..j {
                if nz[i][k] && nz[j][k] {
                    let (ld, l) = (id("ld", i, k), id("l", j, k));
                    terms.extend(quote!(- #ld * #l));
                    any = true;
                }
            }
            if !any {
                continue;
            }
            nz[i][j] = true;
            let (ii, ld, l) = (lit_i(i), id("ld", i, j), id("l", i, j));
            body.extend(quote! {
                let #ld = m[#ii][#jj] #terms;
                let #l = #ld * #invj;
            });
        }
    }
    for i in 0..n {
        let (ii, y) = (lit_i(i), format_ident!("y_{}", i));
        let mut terms = TokenStream::new();
        for k in 0..i {
            if nz[i][k] {
                let (l, yk) = (id("l", i, k), format_ident!("y_{}", k));
                terms.extend(quote!(- #l * #yk));
            }
        }
        body.extend(quote!(let #y = f[#ii] #terms;));
    }
    for i in (0..n).rev() {
        let (x, y, inv) = (
            format_ident!("x_{}", i),
            format_ident!("y_{}", i),
            format_ident!("inv_{}", i),
        );
        let mut terms = TokenStream::new();
        for k in i + 1..n {
            if nz[k][i] {
                let (l, xk) = (id("l", k, i), format_ident!("x_{}", k));
                terms.extend(quote!(- #l * #xk));
            }
        }
        body.extend(quote!(let #x = #y * #inv #terms;));
    }
    let xs: Vec<Ident> = (0..n).map(|i| format_ident!("x_{}", i)).collect();
    quote! {
        #[doc = #doc]
        pub fn solve(m: &[[f64; NQ]; NQ], f: &[f64; NQ]) -> [f64; NQ] {
            #body
            [#(#xs),*]
        }
    }
}

/// The equations and their Jacobians with every derived symbol (modal constant, mode
/// shape value at a parameter position) replaced by its definition in parameters, which
/// the bind step then computes once. Derived symbols depend on parameters only, so the
/// substitution commutes with `∂/∂q`: the Jacobians need not be formed again. One memo
/// serves all expressions, which share most of their nodes.
fn with_derived_substituted(
    model: &mut Model,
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
        mass_matrix: eq
            .mass_matrix
            .iter()
            .map(|r| r.iter().map(|&e| sub(e)).collect())
            .collect(),
        forcing: eq.forcing.iter().map(|&e| sub(e)).collect(),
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
    };
    (eq, jac)
}

/// Formats emitted tokens and adds the header naming the source.
pub fn render(origin: &str, items: TokenStream) -> String {
    let file: syn::File = match syn::parse2(items) {
        Ok(f) => f,
        Err(e) => panic!("emitter produced invalid Rust (bug): {e}"),
    };
    format!(
        "// @generated by kanegen-derive from {origin}.\n// Do not edit: change the model and rebuild.\n\n{}",
        prettyplease::unparse(&file),
    )
}
