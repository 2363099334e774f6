//! The statements of a [`Program`] as C: the same naming decisions as the Rust printer
//! (sin/cos of a coordinate `s_q1`, `c_q1`; every other temporary used more than once, or
//! output, `t0`, `t1`, …; the rest written into their one use), the same order of every
//! addition and multiplication (so the C and Rust functions round alike), C spelling.

use super::super::layout::{Layout, Rules};
use super::super::writer::{Code, Doc, Kind};
use super::Prefix;
use crate::cse::{Inst, Operand, Program};
use kanegen_frontend::symbolic::{Func, Op};

/// Where a program's parameters live.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Ctx {
    /// Inside `NAME_bind(b, p)`: parameters are `p->name`.
    Bind,
    /// Inside a function taking `const NAME_bound *b`.
    Eval,
}

/// Precedence of an emitted expression: 0 conditional (parenthesized as any operand),
/// 1 sum, 2 product, 3 atom or call.
type Prec = u8;

/// What a program reads, for the `(void)x;` of the arguments it does not.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Reads {
    /// The bound parameters or constants (`b`).
    pub bound: bool,
    /// Time `t`.
    pub t: bool,
    /// Coordinates `q`.
    pub q: bool,
    /// Speeds `qd`.
    pub qd: bool,
    /// The speeds' rates `qdd`.
    pub qdd: bool,
    /// Inputs `u`.
    pub u: bool,
}

/// Which helper functions of the prelude a program calls.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Helpers {
    /// `NAME_powi`.
    pub powi: bool,
    /// `NAME_sign`.
    pub sign: bool,
    /// `NAME_step`.
    pub step: bool,
    /// `NAME_ramp_derivative`.
    pub ramp: bool,
}

impl Helpers {
    /// Both sets.
    pub fn or(self, o: Helpers) -> Helpers {
        Helpers {
            powi: self.powi || o.powi,
            sign: self.sign || o.sign,
            step: self.step || o.step,
            ramp: self.ramp || o.ramp,
        }
    }
}

/// A program being written as C.
pub struct Body<'p> {
    prog: &'p Program,
    prefix: &'p Prefix,
    ctx: Ctx,
    /// Temporaries written into their one use instead of being named.
    inline: Vec<bool>,
    /// The names of the other temporaries.
    names: Vec<Option<String>>,
    /// The named temporaries, in order.
    named: Vec<usize>,
    /// Named temporaries per part of a split function.
    part_size: usize,
    /// Split programs only: the part that computes each temporary.
    part: Vec<usize>,
    /// Split programs only: the slot of `w` a temporary is passed through.
    slot: Vec<Option<usize>>,
    /// Number of slots of `w`.
    n_slot: usize,
    /// The part being written (`usize::MAX`: the calling function, which reads `w`).
    current: std::cell::Cell<usize>,
}

/// `name(a, b, …)`.
fn call(name: &str, args: Vec<Doc>) -> Doc {
    Doc::wrap(name, Doc::args("(", args, ")"), "")
}

/// A C `double` literal: the shortest decimal that reads back to the same bits (never an
/// exponent), with `.0` when it has no `.`; negatives as `(-x)`. Non-finite values are
/// refused before emission; here they become `NAN` and `INFINITY` of `<math.h>`.
pub fn lit(x: f64) -> String {
    if x.is_nan() {
        return "NAN".into();
    }
    if x.is_infinite() {
        return if x > 0.0 { "INFINITY" } else { "(-INFINITY)" }.into();
    }
    let mut s = x.abs().to_string();
    if !s.contains('.') {
        s.push_str(".0");
    }
    if x < 0.0 { format!("(-{s})") } else { s }
}

impl<'p> Body<'p> {
    /// Names the temporaries of `prog` as the Rust printer does. An instruction that
    /// nothing reads is not written. A function of more than `part_size` named
    /// temporaries is written as parts (the bind step never is: its values are nearly
    /// all outputs, and passing them through `w` made gcc slower).
    pub fn new(prog: &'p Program, ctx: Ctx, prefix: &'p Prefix, part_size: usize) -> Self {
        let part_size = part_size.max(1);
        let rules = Rules {
            coords: &prefix.coords,
            name_selected: false,
            drop_unused: true,
            part_size: (ctx == Ctx::Eval).then_some(part_size),
        };
        let Layout {
            inline,
            names,
            named,
            part,
            slot,
            n_slot,
        } = Layout::new(prog, &rules);
        Body {
            prog,
            prefix,
            ctx,
            inline,
            names,
            named,
            part_size,
            part,
            slot,
            n_slot,
            current: std::cell::Cell::new(0),
        }
    }

    /// Whether the program is written as part functions.
    pub fn split(&self) -> bool {
        self.ctx == Ctx::Eval && self.named.len() > self.part_size
    }

    /// Number of parts of a split program.
    pub fn n_parts(&self) -> usize {
        self.named.len().div_ceil(self.part_size)
    }

    /// Number of slots of `w` (at least one).
    pub fn n_slots(&self) -> usize {
        self.n_slot.max(1)
    }

    /// The statements of part `p` of a split program at `indent`: its named temporaries,
    /// each that a later part or the caller reads also stored into `w`.
    pub fn write_part(&self, code: &mut Code, indent: usize, p: usize) {
        self.current.set(p);
        let end = ((p + 1) * self.part_size).min(self.named.len());
        for &k in &self.named[p * self.part_size..end] {
            let (value, _) = self.inst(k);
            let name = self.names[k].as_deref().expect("named temporary");
            code.expr(indent, &format!("const double {name} = "), &value, ";");
            if let Some(slot) = self.slot[k] {
                code.line(indent, &format!("w[{slot}] = {name};"));
            }
        }
        self.current.set(usize::MAX);
    }

    /// What the program reads.
    pub fn reads(&self) -> Reads {
        let mut r = Reads::default();
        let operands = self.prog.insts.iter().flat_map(Inst::operands);
        for o in operands.chain(&self.prog.outputs) {
            match o {
                Operand::Param(_) | Operand::Const(_) => r.bound = true,
                Operand::Time => r.t = true,
                Operand::Coord(_) => r.q = true,
                Operand::Speed(_) => r.qd = true,
                Operand::Accel(_) => r.qdd = true,
                Operand::Input(_) => r.u = true,
                Operand::Temp(_) | Operand::Lit(_) => {}
            }
        }
        r
    }

    /// The helper functions the program calls.
    pub fn helpers(&self) -> Helpers {
        let mut h = Helpers::default();
        for inst in &self.prog.insts {
            match inst {
                Inst::Powi(..) => h.powi = true,
                Inst::Call(Func::Sign, _) => h.sign = true,
                Inst::Call(Func::Step, _) => h.step = true,
                Inst::Op(Op::Ramp(_), _) => {
                    h.ramp = true;
                    h.powi = true;
                }
                _ => {}
            }
        }
        h
    }

    /// The declarations `const double name = value;` of the named temporaries, at
    /// `indent`.
    pub fn write_statements(&self, code: &mut Code, indent: usize) {
        for &k in &self.named {
            let (value, _) = self.inst(k);
            let name = self.names[k].as_deref().expect("named temporary");
            code.expr(indent, &format!("const double {name} = "), &value, ";");
        }
    }

    /// An output of the program, after its statements.
    pub fn output(&self, o: Operand) -> Doc {
        self.operand(o).0
    }

    /// An operand as text, and its precedence.
    fn operand(&self, o: Operand) -> (Doc, Prec) {
        let text = match o {
            Operand::Temp(t) if self.inline[t] => return self.inst(t),
            Operand::Temp(t) => match self.slot[t] {
                Some(k) if self.part[t] < self.current.get() => format!("w[{k}]"),
                _ => self.names[t].clone().expect("named temporary"),
            },
            Operand::Lit(x) => lit(x),
            Operand::Param(i) => match self.ctx {
                Ctx::Bind => format!("p->{}", self.prefix.params[i]),
                Ctx::Eval => format!("b->p.{}", self.prefix.params[i]),
            },
            Operand::Const(i) => format!("b->consts[{i}]"),
            Operand::Coord(i) => format!("q[{i}]"),
            Operand::Speed(i) => format!("qd[{i}]"),
            Operand::Accel(i) => format!("qdd[{i}]"),
            Operand::Input(i) => format!("u[{i}]"),
            Operand::Time => "t".to_owned(),
        };
        (Doc::Text(text), 3)
    }

    /// An operand, parenthesized when its precedence is below `min`.
    fn at_least(&self, o: Operand, min: Prec) -> Doc {
        let (d, p) = self.operand(o);
        if p < min { Doc::paren(d) } else { d }
    }

    /// A helper of the prelude by its short name (`sign` → `NAME_sign`).
    fn helper(&self, short: &str) -> String {
        format!("{}_{short}", self.prefix.name)
    }

    /// Instruction `k` as an expression, and its precedence.
    fn inst(&self, k: usize) -> (Doc, Prec) {
        match &self.prog.insts[k] {
            Inst::Add { plus, minus } => self.sum(plus, minus),
            Inst::Mul { coeff, num, den } => (self.product(*coeff, num, den), 2),
            Inst::Powi(x, k) => (
                call(
                    &self.helper("powi"),
                    vec![self.operand(*x).0, Doc::text(k.to_string())],
                ),
                3,
            ),
            Inst::Call(f, x) => {
                let name = match f {
                    Func::Sin => "sin".to_owned(),
                    Func::Cos => "cos".to_owned(),
                    Func::Tan => "tan".to_owned(),
                    Func::Sqrt => "sqrt".to_owned(),
                    Func::Exp => "exp".to_owned(),
                    Func::Ln => "log".to_owned(),
                    Func::Atan => "atan".to_owned(),
                    Func::Sinh => "sinh".to_owned(),
                    Func::Cosh => "cosh".to_owned(),
                    Func::Abs => "fabs".to_owned(),
                    Func::Sign => self.helper("sign"),
                    Func::Step => self.helper("step"),
                };
                (call(&name, vec![self.operand(*x).0]), 3)
            }
            Inst::Op(op, args) => self.op(*op, args),
        }
    }

    /// A function of several arguments (`fmin`, `fmax`, `atan2`, the ramp), or a
    /// selection `(l < r ? a : b)`.
    fn op(&self, op: Op, args: &[Operand]) -> (Doc, Prec) {
        let docs = || {
            args.iter()
                .map(|&o| self.operand(o).0)
                .collect::<Vec<Doc>>()
        };
        let doc = match op {
            Op::Atan2 => call("atan2", docs()),
            Op::Min => call("fmin", docs()),
            Op::Max => call("fmax", docs()),
            Op::Clamp => {
                let mut d = docs();
                let hi = d.pop().expect("three arguments");
                let inner = call("fmax", d);
                call("fmin", vec![inner, hi])
            }
            Op::Ramp(k) => {
                let mut d = vec![Doc::text(k.to_string())];
                d.extend(docs());
                call(&self.helper("ramp_derivative"), d)
            }
            Op::If(c) => {
                let cond = Doc::chain(
                    Kind::Sum,
                    vec![
                        ("", self.at_least(args[0], 1)),
                        (c.symbol(), self.at_least(args[1], 1)),
                    ],
                );
                let sel = Doc::chain(
                    Kind::Product,
                    vec![
                        ("", cond),
                        ("?", self.at_least(args[2], 1)),
                        (":", self.at_least(args[3], 1)),
                    ],
                );
                return (Doc::paren(sel), 3);
            }
        };
        (doc, 3)
    }

    /// `p0 + p1 + … - m0 - …` (left to right, as C reads it); `-m0 - m1` without added
    /// terms (a leading negated operand in parentheses unless it is an atom, so that no
    /// `--` appears), and a lone `-m0` binds like a product.
    fn sum(&self, plus: &[Operand], minus: &[Operand]) -> (Doc, Prec) {
        let mut parts = Vec::with_capacity(plus.len() + minus.len());
        // A sum read after the first term is parenthesized: `a + (b + c)` is not
        // `a + b + c` in floating point.
        for (i, &o) in plus.iter().enumerate() {
            let (op, min) = if i > 0 { ("+", 2) } else { ("", 1) };
            parts.push((op, self.at_least(o, min)));
        }
        for (i, &o) in minus.iter().enumerate() {
            let min = if plus.is_empty() && i == 0 { 3 } else { 2 };
            parts.push(("-", self.at_least(o, min)));
        }
        if parts.is_empty() {
            return (Doc::text("0.0"), 3);
        }
        let prec = if plus.is_empty() && minus.len() == 1 {
            2
        } else {
            1
        };
        (Doc::chain(Kind::Sum, parts), prec)
    }

    /// `c * n0 * n1 / d0` or `… / (d0 * d1)`, as `-(…)` when `c` is negative; `1.0 / d`
    /// when the only factor is one.
    fn product(&self, coeff: f64, num: &[Operand], den: &[Operand]) -> Doc {
        let mut parts: Vec<(&'static str, Doc)> = Vec::with_capacity(num.len() + 2);
        if coeff.abs() != 1.0 {
            parts.push(("", Doc::Text(lit(coeff.abs()))));
        }
        for &o in num {
            if parts.is_empty() && matches!(o, Operand::Lit(x) if x == 1.0) && !den.is_empty() {
                parts.push(("", Doc::text("1.0")));
                continue;
            }
            // A product read after the first factor is parenthesized: `a * (b * c)` is
            // not `a * b * c` in floating point.
            let (op, min) = if parts.is_empty() { ("", 2) } else { ("*", 3) };
            parts.push((op, self.at_least(o, min)));
        }
        if parts.is_empty() {
            parts.push(("", Doc::text("1.0")));
        }
        match den {
            [] => {}
            [d] => parts.push(("/", self.at_least(*d, 3))),
            _ => {
                let d = den
                    .iter()
                    .enumerate()
                    .map(|(i, &o)| {
                        let (op, min) = if i > 0 { ("*", 3) } else { ("", 2) };
                        (op, self.at_least(o, min))
                    })
                    .collect();
                parts.push(("/", Doc::paren(Doc::chain(Kind::Product, d))));
            }
        }
        let out = Doc::chain(Kind::Product, parts);
        if coeff < 0.0 {
            Doc::wrap("-(", out, ")")
        } else {
            out
        }
    }
}
