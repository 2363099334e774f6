//! From expressions to straight-line programs: common subexpressions become temporaries
//! (the arena already shares them; this pass only decides what to name), and every
//! parameter-only part of a product or sum is hoisted into the bind step.
//!
//! On the way, the expressions are simplified exactly ([`crate::rewrite`]: `sin² + cos² = 1`
//! where one cofactor multiplies both squares), a bind-time constant and its negation share
//! one entry, and each program is then improved by the passes of [`crate::passes`] (signs
//! folded into sums and products, shared partial sums and powers computed once).

use rustc_hash::FxHashMap;

use kanegen_frontend::symbolic::{Expr, ExprArena, Func, Node, Num, Op, SymbolKind};

/// A value used by an instruction.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Operand {
    /// A temporary of the same program.
    Temp(usize),
    /// A literal.
    Lit(f64),
    /// A parameter, by index.
    Param(usize),
    /// A bind-time constant, by index.
    Const(usize),
    /// Coordinate `q[i]`.
    Coord(usize),
    /// Rate `qd[i]`.
    Speed(usize),
    /// Acceleration `qdd[i]`.
    Accel(usize),
    /// Input `u[i]`.
    Input(usize),
    /// Time.
    Time,
}

/// One instruction; its result is the temporary with its index.
#[derive(Clone, Debug, PartialEq)]
pub enum Inst {
    /// `plus[0] + plus[1] + … − minus[0] − …`.
    Add {
        /// Added terms.
        plus: Vec<Operand>,
        /// Subtracted terms.
        minus: Vec<Operand>,
    },
    /// `coeff * num[0] * … / (den[0] * …)`.
    Mul {
        /// Constant coefficient (often ±1).
        coeff: f64,
        /// Factors.
        num: Vec<Operand>,
        /// Divisors.
        den: Vec<Operand>,
    },
    /// `x.powi(k)`, `k ≥ 2`.
    Powi(Operand, i32),
    /// A function call.
    Call(Func, Operand),
    /// A function of several arguments or a selection, operands in the order of [`Op`].
    Op(Op, Vec<Operand>),
}

/// A straight-line program: instructions in order, outputs as operands.
#[derive(Clone, Debug, Default)]
pub struct Program {
    /// Instructions; instruction `k` defines temporary `k`.
    pub insts: Vec<Inst>,
    /// The arena node each temporary computes (for names and comments).
    pub origin: Vec<Option<Expr>>,
    /// The outputs.
    pub outputs: Vec<Operand>,
}

impl Program {
    /// Appends `inst`, computing `origin`; the temporary it defines.
    pub(crate) fn push(&mut self, inst: Inst, origin: Option<Expr>) -> Operand {
        self.insts.push(inst);
        self.origin.push(origin);
        Operand::Temp(self.insts.len() - 1)
    }
}

/// Operation counts of a program (after CSE), as `kanegen derive --stats` reports them.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct OpCount {
    /// Additions and subtractions.
    pub add: usize,
    /// Multiplications (integer powers count as repeated multiplication).
    pub mul: usize,
    /// Divisions.
    pub div: usize,
    /// Square roots.
    pub sqrt: usize,
    /// Sines, cosines, tangents and other transcendental calls (`atan2` and `ramp`
    /// included).
    pub trig: usize,
    /// Comparisons and selections: `abs`, `sign`, `step`, `min`, `max` and `if` one each,
    /// `clamp` two.
    pub cmp: usize,
}

impl OpCount {
    /// Total floating-point operations.
    pub fn total(&self) -> usize {
        self.add + self.mul + self.div + self.sqrt + self.trig + self.cmp
    }
}

impl Inst {
    /// The operands the instruction reads.
    pub fn operands(&self) -> impl Iterator<Item = &Operand> {
        let (a, b): (&[Operand], &[Operand]) = match self {
            Inst::Add { plus, minus } => (plus, minus),
            Inst::Mul { num, den, .. } => (num, den),
            Inst::Powi(x, _) | Inst::Call(_, x) => (std::slice::from_ref(x), &[]),
            Inst::Op(_, args) => (args, &[]),
        };
        a.iter().chain(b)
    }
}

impl Program {
    /// How many times each temporary is used (by instructions and outputs).
    pub fn uses(&self) -> Vec<usize> {
        let mut uses = vec![0; self.insts.len()];
        let operands = self.insts.iter().flat_map(Inst::operands);
        for o in operands.chain(&self.outputs) {
            if let Operand::Temp(t) = o {
                uses[*t] += 1;
            }
        }
        uses
    }

    /// Operation counts.
    pub fn op_count(&self) -> OpCount {
        let mut c = OpCount::default();
        for inst in &self.insts {
            match inst {
                Inst::Add { plus, minus } => c.add += (plus.len() + minus.len()).saturating_sub(1),
                Inst::Mul { coeff, num, den } => {
                    let scaled = usize::from(coeff.abs() != 1.0);
                    c.mul += (num.len() + scaled).saturating_sub(1) + den.len().saturating_sub(1);
                    c.div += usize::from(!den.is_empty());
                }
                Inst::Powi(_, k) => c.mul += (*k as usize).saturating_sub(1),
                Inst::Call(Func::Sqrt, _) => c.sqrt += 1,
                Inst::Call(Func::Abs | Func::Sign | Func::Step, _) => c.cmp += 1,
                Inst::Call(..) => c.trig += 1,
                Inst::Op(Op::Atan2 | Op::Ramp(_), _) => c.trig += 1,
                Inst::Op(Op::Clamp, _) => c.cmp += 2,
                Inst::Op(Op::Min | Op::Max | Op::If(_), _) => c.cmp += 1,
            }
        }
        c
    }
}

/// Lowers expressions into programs, sharing one table of bind-time constants.
pub struct Lowering<'a> {
    arena: &'a mut ExprArena,
    /// Parameter-only expressions computed at bind time, in first-use order.
    pub consts: Vec<Expr>,
    /// Entry of each constant by its canonical sign, and whether the stored value is the
    /// negation of the canonical one.
    const_ids: FxHashMap<Expr, (usize, bool)>,
    /// Whether parameter-only parts are hoisted (false while lowering the bind step itself).
    hoist: bool,
    /// The slot of each speed (and its rate) in the emitted `qd` (`qdd`): a constrained
    /// model's dependent speeds have none (they are replaced before lowering); `None`
    /// when every speed has its own index.
    pub speed_slots: Option<Vec<usize>>,
    /// Whether the rewrites and passes run (off: the plain lowering, for comparisons).
    optimize: bool,
    /// Whether `sin² + cos² = 1` is applied ([`crate::rewrite::pythagoras`]; on by
    /// default). It is the one rewrite that changes values, by roundings.
    pub squares: bool,
    /// Whether shared subsets of sums are extracted anywhere in them, reassociating the
    /// sums (off by default: it changes roundings; see [`crate::passes`]).
    pub reassociate: bool,
    /// Memo of [`crate::rewrite::pythagoras`].
    rewritten: FxHashMap<Expr, Expr>,
    /// Memo of [`crate::rewrite::canonical_sign`].
    signs: FxHashMap<Expr, (bool, Expr)>,
}

impl<'a> Lowering<'a> {
    /// A lowering over `arena`.
    pub fn new(arena: &'a mut ExprArena) -> Self {
        Lowering {
            arena,
            consts: Vec::new(),
            const_ids: FxHashMap::default(),
            hoist: true,
            speed_slots: None,
            optimize: true,
            squares: true,
            reassociate: false,
            rewritten: FxHashMap::default(),
            signs: FxHashMap::default(),
        }
    }

    /// The plain lowering: common subexpressions and hoisting only, without the rewrites
    /// and passes (a reference for tests and measurements).
    pub fn plain(arena: &'a mut ExprArena) -> Self {
        Lowering {
            optimize: false,
            ..Lowering::new(arena)
        }
    }

    /// The emitted index of speed `i`.
    fn slot(&self, i: usize) -> usize {
        self.speed_slots.as_ref().map_or(i, |s| s[i])
    }

    /// The arena.
    pub fn arena(&self) -> &ExprArena {
        self.arena
    }

    /// A program computing `outputs`.
    pub fn program(&mut self, outputs: &[Expr]) -> Program {
        let outputs = if self.optimize && self.squares {
            crate::rewrite::pythagoras(self.arena, outputs, &mut self.rewritten)
        } else {
            outputs.to_vec()
        };
        let mut p = Program::default();
        let mut memo = FxHashMap::default();
        p.outputs = outputs
            .iter()
            .map(|&e| self.lower(e, &mut p, &mut memo))
            .collect();
        if self.optimize {
            crate::passes::optimize(&mut p, self.reassociate);
        }
        p
    }

    /// The bind program: computes every constant in `consts` from the parameters.
    pub fn bind_program(&mut self) -> Program {
        self.hoist = false;
        let consts = self.consts.clone();
        let p = self.program(&consts);
        self.hoist = true;
        p
    }

    /// The operand of a parameter-only expression, as `(negative, operand)`: `e` is
    /// `±operand`. A constant and its negation share one entry, stored with the sign it is
    /// first used with (so the bind step computes it as before); the other sign goes to the
    /// use. The negation of a parameter is the parameter with a sign.
    fn constant(&mut self, e: Expr) -> (bool, Operand) {
        let (negative, canon) = if self.optimize {
            crate::rewrite::canonical_sign(self.arena, e, &mut self.signs)
        } else {
            (false, e)
        };
        match self.arena.node(canon) {
            Node::Num(n) => {
                let x = n.to_f64();
                return (false, Operand::Lit(if negative { -x } else { x }));
            }
            Node::Sym(s) => match self.arena.symbol_kind(*s) {
                SymbolKind::Param(i) => return (negative, Operand::Param(i)),
                other => unreachable!("parameter-only node holds {other:?}"),
            },
            _ => {}
        }
        if let Some(&(id, stored)) = self.const_ids.get(&canon) {
            return (negative != stored, Operand::Const(id));
        }
        let id = self.consts.len();
        self.consts.push(e);
        self.const_ids.insert(canon, (id, negative));
        (false, Operand::Const(id))
    }

    /// `−o` for a negated constant: a literal, or a negation that the passes fold into the
    /// use.
    fn signed(&mut self, p: &mut Program, (negative, o): (bool, Operand), e: Expr) -> Operand {
        match (negative, o) {
            (false, o) => o,
            (true, Operand::Lit(x)) => Operand::Lit(-x),
            (true, o) => self.emit(
                p,
                Inst::Mul {
                    coeff: -1.0,
                    num: vec![o],
                    den: vec![],
                },
                Some(e),
            ),
        }
    }

    fn emit(&mut self, p: &mut Program, inst: Inst, origin: Option<Expr>) -> Operand {
        p.push(inst, origin)
    }

    fn lower(&mut self, e: Expr, p: &mut Program, memo: &mut FxHashMap<Expr, Operand>) -> Operand {
        if let Some(&o) = memo.get(&e) {
            return o;
        }
        if self.hoist && !self.arena.depends_on_state(e) {
            let c = self.constant(e);
            let o = self.signed(p, c, e);
            memo.insert(e, o);
            return o;
        }
        let o = match self.arena.node(e).clone() {
            Node::Num(n) => Operand::Lit(n.to_f64()),
            Node::Sym(s) => match self.arena.symbol_kind(s) {
                SymbolKind::Param(i) => Operand::Param(i),
                SymbolKind::Coord(i) => Operand::Coord(i),
                SymbolKind::Speed(i) => Operand::Speed(self.slot(i)),
                SymbolKind::Accel(i) => Operand::Accel(self.slot(i)),
                SymbolKind::Input(i) => Operand::Input(i),
                SymbolKind::Time | SymbolKind::Free => Operand::Time,
                SymbolKind::Derived(_) | SymbolKind::Field(_) => {
                    unreachable!("derived and field symbols are substituted before lowering")
                }
            },
            Node::Add(terms) => self.lower_sum(e, &terms, p, memo),
            Node::Mul(factors) => self.lower_product(e, &factors, p, memo),
            Node::Pow(b, k) if k < 0 => {
                let pos = self.arena.pow(b, -k);
                let x = self.lower(pos, p, memo);
                self.emit(
                    p,
                    Inst::Mul {
                        coeff: 1.0,
                        num: vec![Operand::Lit(1.0)],
                        den: vec![x],
                    },
                    Some(e),
                )
            }
            Node::Pow(b, k) => {
                let x = self.lower(b, p, memo);
                self.emit(p, Inst::Powi(x, k), Some(e))
            }
            Node::Fn(f, x) => {
                let x = self.lower(x, p, memo);
                self.emit(p, Inst::Call(f, x), Some(e))
            }
            Node::Op(op, args) => {
                let args = args.iter().map(|&x| self.lower(x, p, memo)).collect();
                self.emit(p, Inst::Op(op, args), Some(e))
            }
        };
        memo.insert(e, o);
        o
    }

    /// A sum: its terms lowered (a coefficient of −1 as a subtraction), the terms that do
    /// not depend on the state hoisted as one bind constant.
    fn lower_sum(
        &mut self,
        e: Expr,
        terms: &[Expr],
        p: &mut Program,
        memo: &mut FxHashMap<Expr, Operand>,
    ) -> Operand {
        let (mut fixed, mut plus, mut minus) = (Vec::new(), Vec::new(), Vec::new());
        for &t in terms.iter() {
            if self.hoist && !self.arena.depends_on_state(t) {
                fixed.push(t);
                continue;
            }
            let (c, rest) = self.arena.split_coeff(t);
            if c == Num::int(-1) {
                minus.push(self.lower(rest, p, memo));
            } else {
                plus.push(self.lower(t, p, memo));
            }
        }
        if !fixed.is_empty() {
            let k = self.arena.add_all(&fixed);
            let c = self.constant(k);
            let o = self.signed(p, c, k);
            plus.insert(0, o);
        }
        self.emit(p, Inst::Add { plus, minus }, Some(e))
    }

    /// A product: its numeric coefficient, its factors lowered (negative powers as
    /// divisors), the factors that do not depend on the state hoisted as one bind
    /// constant (with the coefficient, unless it is ±1).
    fn lower_product(
        &mut self,
        e: Expr,
        factors: &[Expr],
        p: &mut Program,
        memo: &mut FxHashMap<Expr, Operand>,
    ) -> Operand {
        let (mut fixed, mut num, mut den) = (Vec::new(), Vec::new(), Vec::new());
        let mut coeff = 1.0;
        for &f in factors.iter() {
            if let Node::Num(n) = self.arena.node(f) {
                coeff = n.to_f64();
                continue;
            }
            if self.hoist && !self.arena.depends_on_state(f) {
                fixed.push(f);
                continue;
            }
            match self.arena.node(f).clone() {
                Node::Pow(b, k) if k < 0 => {
                    let inv = self.arena.pow(b, -k);
                    den.push(self.lower(inv, p, memo));
                }
                _ => num.push(self.lower(f, p, memo)),
            }
        }
        if !fixed.is_empty() && coeff.abs() != 1.0 {
            let c = self.arena.float(coeff);
            fixed.push(c);
            coeff = 1.0;
        }
        if !fixed.is_empty() {
            let k = self.arena.mul_all(&fixed);
            let (negative, o) = self.constant(k);
            if negative {
                coeff = -coeff;
            }
            // After the factors of the state, so that products of the same state factors
            // with different constants share them (a prefix of the fold: `u_j u̇_i u̇_l`
            // once for every modal constant it is multiplied by).
            num.push(o);
        }
        if num.is_empty() && coeff.abs() == 1.0 {
            num.push(Operand::Lit(1.0));
        }
        self.emit(p, Inst::Mul { coeff, num, den }, Some(e))
    }
}

/// What a program reads, for evaluating it without emitting it ([`Program::eval`]).
#[derive(Clone, Copy, Debug, Default)]
pub struct Env<'a> {
    /// Parameters, by index.
    pub params: &'a [f64],
    /// Bind-time constants (the outputs of the bind program), by index.
    pub consts: &'a [f64],
    /// Coordinates.
    pub q: &'a [f64],
    /// Rates.
    pub qd: &'a [f64],
    /// Accelerations.
    pub qdd: &'a [f64],
    /// Inputs.
    pub u: &'a [f64],
    /// Time.
    pub t: f64,
}

impl Program {
    /// The outputs at `env`, computed with the operations of the emitted code in its order.
    pub fn eval(&self, env: &Env<'_>) -> Vec<f64> {
        let get = |v: &[f64], o: Operand| match o {
            Operand::Temp(t) => v[t],
            Operand::Lit(x) => x,
            Operand::Param(i) => env.params[i],
            Operand::Const(i) => env.consts[i],
            Operand::Coord(i) => env.q[i],
            Operand::Speed(i) => env.qd[i],
            Operand::Accel(i) => env.qdd[i],
            Operand::Input(i) => env.u[i],
            Operand::Time => env.t,
        };
        let mut v: Vec<f64> = Vec::with_capacity(self.insts.len());
        for inst in &self.insts {
            let x = match inst {
                Inst::Add { plus, minus } => {
                    let mut acc: Option<f64> = None;
                    for &o in plus {
                        let y = get(&v, o);
                        acc = Some(acc.map_or(y, |a| a + y));
                    }
                    for &o in minus {
                        let y = get(&v, o);
                        acc = Some(acc.map_or(-y, |a| a - y));
                    }
                    acc.unwrap_or(0.0)
                }
                Inst::Mul { coeff, num, den } => {
                    let mut acc = (coeff.abs() != 1.0).then_some(coeff.abs());
                    for &o in num {
                        let y = get(&v, o);
                        acc = Some(acc.map_or(y, |a| a * y));
                    }
                    let mut x = acc.unwrap_or(1.0);
                    if let Some(d) = den.iter().map(|&o| get(&v, o)).reduce(|a, b| a * b) {
                        x /= d;
                    }
                    if *coeff < 0.0 { -x } else { x }
                }
                Inst::Powi(x, k) => get(&v, *x).powi(*k),
                Inst::Call(f, x) => f.apply(get(&v, *x)),
                Inst::Op(op, args) => {
                    let mut a = [0.0; 4];
                    for (slot, &o) in a.iter_mut().zip(args) {
                        *slot = get(&v, o);
                    }
                    op.apply(&a[..args.len()])
                }
            };
            v.push(x);
        }
        self.outputs.iter().map(|&o| get(&v, o)).collect()
    }
}

#[cfg(test)]
#[path = "cse_tests.rs"]
mod tests;
