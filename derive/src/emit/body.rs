//! The statements of a [`Program`]: which temporaries get names (`s_q1`, `c_q1`, `t0`, …)
//! and which are written inline into their one use, each instruction as Rust text, and
//! the split of big programs into part functions that pass values through `w`.

use super::functions::{Function, signature};
use super::layout::{Layout, Rules};
use super::writer::{Code, Doc, INDENT, Kind, lit};
use crate::cse::{Inst, Operand, Program};
use kanegen_frontend::symbolic::{Func, Op};

/// Where a program's parameters live.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Ctx {
    /// Inside `Bound::new(p)`.
    Bind,
    /// Inside a function taking `b: &Bound`.
    Eval,
}

/// Named temporaries per part of a split function. Functions of many thousands of
/// statements overflow rustc's stack in debug builds and take minutes to optimize
/// (superlinear in LLVM), so big programs become a sequence of part functions.
pub const PART_SIZE: usize = 1000;

/// The attribute of every part function.
const PART_ALLOW: &str =
    "#[allow(unused_variables, reason = \"a part need not read every argument\")]";

/// Precedence of an emitted expression: 0 `if` (parenthesized as any operand), 1 sum,
/// 2 product, 3 atom or call.
type Prec = u8;

/// Where the formula functions `f64` has no method for live (`sign`, `step`, `ramp`).
const RUNTIME: &str = "::kanegen_runtime::formula";

/// `name(a, b, …)`.
fn call(name: &str, args: Vec<Doc>) -> Doc {
    Doc::wrap(name, Doc::list("(", args, ")"), "")
}

/// The names a program's text refers to: the model's coordinates (for `s_q1`) and its
/// parameters (as field identifiers, raw where they are keywords).
pub struct Names<'m> {
    /// Coordinate names, in model order.
    pub coords: Vec<&'m str>,
    /// Parameter field identifiers, in model order.
    pub params: Vec<String>,
}

/// A program being written: its naming decisions and, when split, where each temporary
/// is computed and through which slot of `w` later parts read it.
pub struct Body<'p> {
    prog: &'p Program,
    names_of: &'p Names<'p>,
    ctx: Ctx,
    /// Temporaries written into their one use instead of being named.
    inline: Vec<bool>,
    /// The names of the other temporaries.
    names: Vec<Option<String>>,
    /// The named temporaries, in order.
    named: Vec<usize>,
    /// Split programs only: the part that computes each temporary.
    part: Vec<usize>,
    /// Split programs only: the slot of `w` a temporary is passed through.
    slot: Vec<Option<usize>>,
    /// Number of slots of `w`.
    n_slot: usize,
    /// The part being written (`usize::MAX`: the calling function, which reads `w`).
    current: usize,
}

impl<'p> Body<'p> {
    /// Names the temporaries of `prog`: sin/cos of a coordinate after it (`s_q1`), every
    /// other temporary used more than once or output `t0`, `t1`, … in order; the rest are
    /// inlined. Outputs get names: one huge return expression overflows rustc's stack.
    pub fn new(prog: &'p Program, ctx: Ctx, names_of: &'p Names<'p>) -> Self {
        // The operands of a selection are named: `if` is written as Rust's `if` with them
        // as plain text.
        let rules = Rules {
            coords: &names_of.coords,
            name_selected: true,
            drop_unused: false,
            part_size: (ctx == Ctx::Eval).then_some(PART_SIZE),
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
            names_of,
            ctx,
            inline,
            names,
            named,
            part,
            slot,
            n_slot,
            current: 0,
        }
    }

    /// Whether the program is written as part functions.
    fn split(&self) -> bool {
        self.ctx == Ctx::Eval && self.named.len() > PART_SIZE
    }

    /// Writes the `let`s of the program at `indent` into `stmts`. A split program of
    /// function `f` instead gets its part functions written into `items` (each followed
    /// by a blank line) and, in `stmts`, the scratch array `w` and the calls of the parts.
    pub fn write_statements(
        &mut self,
        f: Option<Function>,
        items: &mut Code,
        stmts: &mut Code,
        indent: usize,
    ) {
        match f {
            Some(f) if self.split() => self.write_parts(f, items, stmts, indent),
            _ => {
                for &k in &self.named {
                    self.write_let(stmts, indent, k);
                }
            }
        }
    }

    /// The part functions of `f` into `items`; `w` and the calls into `stmts`.
    fn write_parts(&mut self, f: Function, items: &mut Code, stmts: &mut Code, indent: usize) {
        let nw = self.n_slot.max(1);
        stmts.line(indent, &format!("let mut w = [0.0f64; {nw}];"));
        let mut call = vec!["b"];
        call.extend(f.arg_names());
        call.push("&mut w");
        let call = call.join(", ");
        for p in 0..self.named.len().div_ceil(PART_SIZE) {
            self.current = p;
            let part_fn = format!("{}_part{p}", f.name());
            self.write_part(f, &part_fn, nw, items);
            stmts.line(indent, &format!("{part_fn}({call});"));
        }
        self.current = usize::MAX;
    }

    /// Part function `part_fn` of `f` (the part `current` names): its
    /// `let`s, each value a later part or the caller reads also stored into `w`.
    fn write_part(&self, f: Function, part_fn: &str, nw: usize, items: &mut Code) {
        let p = self.current;
        let doc = format!(
            "Part {p} of [`{}`] (split to keep functions small).",
            f.name()
        );
        items.doc(0, &doc);
        items.line(0, "#[inline(never)]");
        items.line(0, PART_ALLOW);
        let mut params = f.params();
        params.push(format!("w: &mut [f64; {nw}]"));
        signature(items, &format!("fn {part_fn}"), &params, None);
        let end = ((p + 1) * PART_SIZE).min(self.named.len());
        for &k in &self.named[p * PART_SIZE..end] {
            self.write_let(items, INDENT, k);
            if let (Some(slot), Some(name)) = (self.slot[k], &self.names[k]) {
                items.line(INDENT, &format!("w[{slot}] = {name};"));
            }
        }
        items.line(0, "}");
        items.blank();
    }

    /// `let name = value;` of named temporary `k`.
    fn write_let(&self, code: &mut Code, indent: usize, k: usize) {
        let (value, _) = self.inst(k);
        let name = self.names[k].as_deref().expect("named temporary");
        code.expr(indent, &format!("let {name} = "), &value, ";");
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
                Some(k) if self.part[t] < self.current => format!("w[{k}]"),
                _ => self.names[t].clone().expect("named temporary"),
            },
            Operand::Lit(x) => lit(x),
            Operand::Param(i) => match self.ctx {
                Ctx::Bind => format!("p.{}", self.names_of.params[i]),
                Ctx::Eval => format!("b.p.{}", self.names_of.params[i]),
            },
            Operand::Const(i) => format!("b.consts[{i}]"),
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

    /// Instruction `k` as an expression, and its precedence.
    fn inst(&self, k: usize) -> (Doc, Prec) {
        match &self.prog.insts[k] {
            Inst::Add { plus, minus } => self.sum(plus, minus),
            Inst::Mul { coeff, num, den } => (self.product(*coeff, num, den), 2),
            Inst::Powi(x, k) => (self.at_least(*x, 3).suffixed(&format!(".powi({k})")), 3),
            Inst::Call(f @ (Func::Sign | Func::Step), x) => (
                call(
                    &format!("{RUNTIME}::{}", f.name()),
                    vec![self.operand(*x).0],
                ),
                3,
            ),
            Inst::Call(f, x) => (
                self.at_least(*x, 3).suffixed(&format!(".{}()", f.name())),
                3,
            ),
            Inst::Op(op, args) => self.op(*op, args),
        }
    }

    /// A function of several arguments (`f64::min(a, b)`, the runtime's `ramp`), or a
    /// selection `if l < r { a } else { b }` (its operands are named: plain text), which
    /// is parenthesized wherever it is an operand.
    fn op(&self, op: Op, args: &[Operand]) -> (Doc, Prec) {
        let docs = || {
            args.iter()
                .map(|&o| self.operand(o).0)
                .collect::<Vec<Doc>>()
        };
        let doc = match op {
            Op::Atan2 | Op::Min | Op::Max => call(&format!("f64::{}", op.name()), docs()),
            Op::Clamp => {
                let mut d = docs();
                let hi = d.pop().expect("three arguments");
                let inner = call("f64::max", d);
                call("f64::min", vec![inner, hi])
            }
            Op::Ramp(0) => call(&format!("{RUNTIME}::ramp"), docs()),
            Op::Ramp(k) => {
                let mut d = vec![Doc::text(k.to_string())];
                d.extend(docs());
                call(&format!("{RUNTIME}::ramp_derivative"), d)
            }
            Op::If(c) => {
                let text: Vec<String> = args.iter().map(|&o| self.plain(o)).collect();
                let t = format!(
                    "if {} {} {} {{ {} }} else {{ {} }}",
                    text[0],
                    c.symbol(),
                    text[1],
                    text[2],
                    text[3]
                );
                return (Doc::Text(t), 0);
            }
        };
        (doc, 3)
    }

    /// The text of an operand that is not written inline.
    fn plain(&self, o: Operand) -> String {
        match self.operand(o).0 {
            Doc::Text(s) => s,
            other => unreachable!("an operand of `if` is named: {other:?}"),
        }
    }

    /// `p0 + p1 + … - m0 - …` (left to right, as Rust reads it); `-m0 - m1` without
    /// added terms, and a lone `-m0` binds like a product.
    fn sum(&self, plus: &[Operand], minus: &[Operand]) -> (Doc, Prec) {
        let mut parts = Vec::with_capacity(plus.len() + minus.len());
        // A sum read after the first term is parenthesized: `a + (b + c)` is not
        // `a + b + c` in floating point.
        for (i, &o) in plus.iter().enumerate() {
            let (op, min) = if i > 0 { ("+", 2) } else { ("", 1) };
            parts.push((op, self.at_least(o, min)));
        }
        for &o in minus {
            parts.push(("-", self.at_least(o, 2)));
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

#[cfg(test)]
mod tests {
    use super::{Body, Ctx, Names};
    use crate::cse::{Inst, Operand, Program};
    use crate::emit::writer::Code;

    /// The text of the last instruction of `prog` (its output).
    fn printed(prog: &Program) -> String {
        let names = Names {
            coords: vec!["q1", "q2", "q3"],
            params: Vec::new(),
        };
        let body = Body::new(prog, Ctx::Eval, &names);
        let mut code = Code::new();
        code.expr(0, "", &body.inst(prog.insts.len() - 1).0, "");
        code.finish()
    }

    /// A sum or product read once after the first term or factor is written in
    /// parentheses, so that the emitted code adds and multiplies in the program's order
    /// (floating point is not associative); as the first one it needs none.
    #[test]
    fn an_inlined_sum_or_product_after_the_first_operand_is_parenthesized() {
        let (q0, q1, q2) = (Operand::Coord(0), Operand::Coord(1), Operand::Coord(2));
        type Outer = fn(Operand, Operand) -> Inst;
        let cases: [(Inst, Outer, &str); 4] = [
            (
                Inst::Add {
                    plus: vec![q1, q2],
                    minus: vec![],
                },
                |q0, t| Inst::Add {
                    plus: vec![q0, t],
                    minus: vec![],
                },
                "q[0] + (q[1] + q[2])",
            ),
            (
                Inst::Add {
                    plus: vec![q1, q2],
                    minus: vec![],
                },
                |q0, t| Inst::Add {
                    plus: vec![t, q0],
                    minus: vec![],
                },
                "q[1] + q[2] + q[0]",
            ),
            (
                Inst::Mul {
                    coeff: 1.0,
                    num: vec![q1, q2],
                    den: vec![],
                },
                |q0, t| Inst::Mul {
                    coeff: 1.0,
                    num: vec![q0, t],
                    den: vec![],
                },
                "q[0] * (q[1] * q[2])",
            ),
            (
                Inst::Mul {
                    coeff: 1.0,
                    num: vec![q1, q2],
                    den: vec![],
                },
                |_, t| Inst::Mul {
                    coeff: 2.0,
                    num: vec![t],
                    den: vec![],
                },
                "2.0 * (q[1] * q[2])",
            ),
        ];
        for (inner, outer, want) in cases {
            let mut prog = Program::default();
            let t = prog.push(inner, None);
            let out = prog.push(outer(q0, t), None);
            prog.outputs.push(out);
            let text = printed(&prog);
            assert!(text.contains(want), "{text}");
        }
    }
}
