//! The user's formulas that depend on the state (generalized forces, load components),
//! copied at bind time into a small private [`ExprArena`] with every parameter replaced by
//! its bound value, and evaluated per call into a reused buffer (no allocation).

use std::collections::HashMap;

use kanegen_frontend::model::Model;
use kanegen_frontend::symbolic::{Expr, ExprArena, Node, Symbol};

/// What a symbol of the model's arena becomes in the small one.
#[derive(Clone, Copy)]
enum Role {
    /// A bound value (parameter or derived quantity).
    Value,
    /// Time, a coordinate, a rate or an input: a symbol of the small arena.
    State(Symbol),
    /// Not allowed in a state formula (accelerations, beam fields).
    Other,
}

/// State formulas of one bound model.
pub struct Formulas {
    arena: ExprArena,
    roles: Vec<Role>,
    copied: HashMap<Expr, Expr>,
    /// `[t, q…, q̇…, inputs…]`, the small arena's symbols in creation order.
    symbols: Vec<f64>,
    /// Value of every node of the small arena after [`Formulas::eval`].
    values: Vec<f64>,
    n_q: usize,
}

impl Formulas {
    /// An empty set for `model`; its symbols are `t`, then `q`, `q̇` and the inputs.
    pub fn new(model: &Model) -> Formulas {
        let n_q = model.n_q();
        let mut arena = ExprArena::new();
        let mut roles = vec![Role::Other; model.arena.n_symbols()];
        for p in &model.params {
            roles[p.sym.index()] = Role::Value;
        }
        for d in &model.derived {
            roles[d.sym.index()] = Role::Value;
        }
        let free = kanegen_frontend::symbolic::SymbolKind::Free;
        roles[model.time.index()] = Role::State(arena.symbol("t", free));
        for (i, c) in model.coords.iter().enumerate() {
            roles[c.q.index()] = Role::State(arena.symbol(&format!("q#{i}"), free));
        }
        for (i, c) in model.coords.iter().enumerate() {
            roles[c.u.index()] = Role::State(arena.symbol(&format!("qd#{i}"), free));
        }
        for (i, (_, s)) in model.inputs.iter().enumerate() {
            roles[s.index()] = Role::State(arena.symbol(&format!("u#{i}"), free));
        }
        let n_symbols = arena.n_symbols();
        Formulas {
            arena,
            roles,
            copied: HashMap::new(),
            symbols: vec![0.0; n_symbols],
            values: Vec::new(),
            n_q,
        }
    }

    /// Copies `e` (an expression of `model`'s arena) with the parameter and derived values
    /// `values` (indexed by symbol); returns the handle whose value [`Formulas::get`] reads.
    pub fn add(&mut self, model: &Model, values: &[f64], e: Expr) -> Result<usize, String> {
        let c = self.copy(model, values, e)?;
        self.values.resize(self.arena.len(), 0.0);
        Ok(c.index())
    }

    fn copy(&mut self, model: &Model, values: &[f64], e: Expr) -> Result<Expr, String> {
        if let Some(&c) = self.copied.get(&e) {
            return Ok(c);
        }
        let a = &model.arena;
        let c = match a.node(e) {
            Node::Num(n) => self.arena.num(*n),
            Node::Sym(s) => match self.roles[s.index()] {
                Role::Value => self.arena.float(values[s.index()]),
                Role::State(t) => self.arena.sym(t),
                Role::Other => {
                    return Err(format!(
                        "`{}` cannot appear in a force formula",
                        a.symbol_name(*s)
                    ));
                }
            },
            Node::Add(children) | Node::Mul(children) => {
                let mut out = Vec::with_capacity(children.len());
                for &x in children.iter() {
                    out.push(self.copy(model, values, x)?);
                }
                if matches!(a.node(e), Node::Add(_)) {
                    self.arena.add_all(&out)
                } else {
                    self.arena.mul_all(&out)
                }
            }
            Node::Pow(b, k) => {
                let b = self.copy(model, values, *b)?;
                self.arena.pow(b, *k)
            }
            Node::Fn(f, b) => {
                let b = self.copy(model, values, *b)?;
                self.arena.func(*f, b)
            }
        };
        self.copied.insert(e, c);
        Ok(c)
    }

    /// Evaluates every formula at one state (no allocation).
    pub fn eval(&mut self, t: f64, q: &[f64], qd: &[f64], u: &[f64]) {
        if self.arena.is_empty() {
            return;
        }
        let n = self.n_q;
        self.symbols[0] = t;
        self.symbols[1..=n].copy_from_slice(q);
        self.symbols[n + 1..=2 * n].copy_from_slice(qd);
        self.symbols[2 * n + 1..].copy_from_slice(u);
        self.arena.eval_nodes(&self.symbols, &mut self.values);
    }

    /// The value of a formula after [`Formulas::eval`].
    #[inline]
    pub fn get(&self, handle: usize) -> f64 {
        self.values[handle]
    }
}
