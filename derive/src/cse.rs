//! From expressions to straight-line programs: common subexpressions become temporaries
//! (the arena already shares them; this pass only decides what to name), and every
//! parameter-only part of a product or sum is hoisted into the bind step.

use rustc_hash::FxHashMap;

use crate::symbolic::{Expr, ExprArena, Func, Node, Num, SymbolKind};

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
    /// Sines, cosines, tangents and other transcendental calls.
    pub trig: usize,
}

impl OpCount {
    /// Total floating-point operations.
    pub fn total(&self) -> usize {
        self.add + self.mul + self.div + self.sqrt + self.trig
    }
}

impl Inst {
    /// The operands the instruction reads.
    pub fn operands(&self) -> impl Iterator<Item = &Operand> {
        let (a, b): (&[Operand], &[Operand]) = match self {
            Inst::Add { plus, minus } => (plus, minus),
            Inst::Mul { num, den, .. } => (num, den),
            Inst::Powi(x, _) | Inst::Call(_, x) => (std::slice::from_ref(x), &[]),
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
                Inst::Call(..) => c.trig += 1,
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
    const_ids: FxHashMap<Expr, usize>,
    /// Whether parameter-only parts are hoisted (false while lowering the bind step itself).
    hoist: bool,
}

impl<'a> Lowering<'a> {
    /// A lowering over `arena`.
    pub fn new(arena: &'a mut ExprArena) -> Self {
        Lowering {
            arena,
            consts: Vec::new(),
            const_ids: FxHashMap::default(),
            hoist: true,
        }
    }

    /// The arena.
    pub fn arena(&self) -> &ExprArena {
        self.arena
    }

    /// A program computing `outputs`.
    pub fn program(&mut self, outputs: &[Expr]) -> Program {
        let mut p = Program::default();
        let mut memo = FxHashMap::default();
        p.outputs = outputs
            .iter()
            .map(|&e| self.lower(e, &mut p, &mut memo))
            .collect();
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

    fn constant(&mut self, e: Expr) -> Operand {
        match self.arena.node(e) {
            Node::Num(n) => Operand::Lit(n.to_f64()),
            Node::Sym(s) => match self.arena.symbol_kind(*s) {
                SymbolKind::Param(i) => Operand::Param(i),
                other => unreachable!("parameter-only node holds {other:?}"),
            },
            _ => {
                let next = self.consts.len();
                let id = *self.const_ids.entry(e).or_insert(next);
                if id == next {
                    self.consts.push(e);
                }
                Operand::Const(id)
            }
        }
    }

    fn emit(&mut self, p: &mut Program, inst: Inst, origin: Option<Expr>) -> Operand {
        p.insts.push(inst);
        p.origin.push(origin);
        Operand::Temp(p.insts.len() - 1)
    }

    fn lower(&mut self, e: Expr, p: &mut Program, memo: &mut FxHashMap<Expr, Operand>) -> Operand {
        if let Some(&o) = memo.get(&e) {
            return o;
        }
        if self.hoist && !self.arena.depends_on_state(e) {
            let o = self.constant(e);
            memo.insert(e, o);
            return o;
        }
        let o = match self.arena.node(e).clone() {
            Node::Num(n) => Operand::Lit(n.to_f64()),
            Node::Sym(s) => match self.arena.symbol_kind(s) {
                SymbolKind::Param(i) => Operand::Param(i),
                SymbolKind::Coord(i) => Operand::Coord(i),
                SymbolKind::Speed(i) => Operand::Speed(i),
                SymbolKind::Accel(i) => Operand::Accel(i),
                SymbolKind::Input(i) => Operand::Input(i),
                SymbolKind::Time | SymbolKind::Free => Operand::Time,
                SymbolKind::Derived(_) | SymbolKind::Field(_) => {
                    unreachable!("derived and field symbols are substituted before lowering")
                }
            },
            Node::Add(terms) => {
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
                    plus.insert(0, self.constant(k));
                }
                self.emit(p, Inst::Add { plus, minus }, Some(e))
            }
            Node::Mul(factors) => {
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
                    num.insert(0, self.constant(k));
                }
                if num.is_empty() && coeff.abs() == 1.0 {
                    num.push(Operand::Lit(1.0));
                }
                self.emit(p, Inst::Mul { coeff, num, den }, Some(e))
            }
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
        };
        memo.insert(e, o);
        o
    }
}
