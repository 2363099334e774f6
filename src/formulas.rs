//! Formulas of time and state over an expression arena, evaluated numerically: a
//! scenario's driven coordinates and inputs (parsed from its file) and the generic solver's
//! generalized forces and load components (copied from a model's arena with the parameters
//! bound).
//!
//! The arena's symbols are laid out as `t`, the coordinates `q…`, their rates `q̇…`, the
//! inputs `u…` and the parameters `p…`, so an evaluation takes `(t, q, q̇, u, p)`; a user
//! without inputs or parameters passes empty slices. [`Formulas::eval`] reads `&self` and
//! writes every node's value into a reused [`Values`], so one set of formulas serves any
//! number of evaluations (and threads) without allocating once the buffers have grown.

use std::collections::HashMap;

use kanegen_frontend::model::ModelSpec;
use kanegen_frontend::symbolic::parse::ParseError;
use kanegen_frontend::symbolic::{Expr, ExprArena, Node, Symbol, SymbolKind};

/// Formulas of `(t, q, q̇, u, p)`.
pub struct Formulas {
    /// The expressions.
    pub arena: ExprArena,
    /// The symbols, in layout order.
    symbols: Layout,
}

/// The symbols of the layout `[t, q…, q̇…, u…, p…]` and the names formulas may use.
struct Layout {
    /// Every symbol, in layout order.
    all: Vec<Symbol>,
    /// Coordinate names.
    coords: Vec<String>,
    /// Parameter names.
    params: Vec<String>,
    n_inputs: usize,
}

impl Layout {
    fn n_q(&self) -> usize {
        self.coords.len()
    }

    /// See [`Formulas::named`].
    fn named(&self, name: &str) -> Option<Symbol> {
        let n = self.n_q();
        if name == "t" {
            return Some(self.all[0]);
        }
        if let Some(i) = self.coords.iter().position(|c| c == name) {
            return Some(self.all[1 + i]);
        }
        if let Some(i) = name
            .strip_suffix("_d")
            .and_then(|b| self.coords.iter().position(|c| c == b))
        {
            return Some(self.all[1 + n + i]);
        }
        self.params
            .iter()
            .position(|p| p == name)
            .map(|i| self.all[1 + 2 * n + self.n_inputs + i])
    }
}

/// The values of a set of formulas at one state, after [`Formulas::eval`].
#[derive(Clone, Debug, Default)]
pub struct Values {
    /// `[t, q…, q̇…, u…, p…]`.
    state: Vec<f64>,
    /// Every node's value.
    nodes: Vec<f64>,
}

impl Values {
    /// Empty buffers (they grow on the first evaluation).
    pub fn new() -> Values {
        Values::default()
    }

    /// The value of `e` at the state of the last evaluation.
    #[inline]
    pub fn get(&self, e: Expr) -> f64 {
        self.nodes[e.index()]
    }
}

impl Formulas {
    /// An empty set over `coords` (names, in model order), `n_inputs` inputs and the
    /// parameters `params` (names, in model order; values are given at each evaluation).
    pub fn new(coords: &[&str], n_inputs: usize, params: &[&str]) -> Formulas {
        let mut arena = ExprArena::new();
        // Internal names cannot clash: `#` is not in any name the parser reads.
        let mut all = vec![arena.symbol("t", SymbolKind::Time)];
        for i in 0..coords.len() {
            all.push(arena.symbol(&format!("q#{i}"), SymbolKind::Coord(i)));
        }
        for i in 0..coords.len() {
            all.push(arena.symbol(&format!("qd#{i}"), SymbolKind::Speed(i)));
        }
        for i in 0..n_inputs {
            all.push(arena.symbol(&format!("u#{i}"), SymbolKind::Input(i)));
        }
        for i in 0..params.len() {
            all.push(arena.symbol(&format!("p#{i}"), SymbolKind::Param(i)));
        }
        Formulas {
            arena,
            symbols: Layout {
                all,
                coords: coords.iter().map(|c| (*c).to_owned()).collect(),
                params: params.iter().map(|p| (*p).to_owned()).collect(),
                n_inputs,
            },
        }
    }

    /// The time symbol.
    pub fn time(&self) -> Symbol {
        self.symbols.all[0]
    }

    /// The symbol of coordinate `i`.
    pub fn coordinate(&self, i: usize) -> Symbol {
        self.symbols.all[1 + i]
    }

    /// The symbol of the rate of coordinate `i`.
    pub fn rate(&self, i: usize) -> Symbol {
        self.symbols.all[1 + self.symbols.n_q() + i]
    }

    /// The symbol of input `i`.
    pub fn input(&self, i: usize) -> Symbol {
        self.symbols.all[1 + 2 * self.symbols.n_q() + i]
    }

    /// Whether `s` is a coordinate or a rate (the state, as opposed to `t`, the inputs and
    /// the parameters).
    pub fn is_state(&self, s: Symbol) -> bool {
        (1..=2 * self.symbols.n_q()).contains(&s.index())
    }

    /// The symbol a formula's name stands for: `t`, a coordinate, a rate `NAME_d`, or a
    /// parameter, in this order.
    pub fn named(&self, name: &str) -> Option<Symbol> {
        self.symbols.named(name)
    }

    /// Parses a formula of the names [`Formulas::named`] knows.
    pub fn parse(&mut self, text: &str) -> Result<Expr, ParseError> {
        let Formulas { arena, symbols } = self;
        arena.parse_with(text, |name: &str, a: &mut ExprArena| {
            symbols.named(name).map(|s| a.sym(s))
        })
    }

    /// Evaluates every formula at `(t, q, q̇, u, p)` into `out`. Panics on slices of the
    /// wrong lengths.
    /// `qd` may be shorter than `q` (a model with fewer speeds than coordinates): the rates
    /// beyond it are zero (no formula holds them).
    pub fn eval(&self, t: f64, q: &[f64], qd: &[f64], u: &[f64], p: &[f64], out: &mut Values) {
        if self.arena.is_empty() {
            return;
        }
        let l = &self.symbols;
        let n = l.n_q();
        assert!(
            q.len() == n && qd.len() <= n && u.len() == l.n_inputs && p.len() == l.params.len(),
            "formulas of {n} coordinates, {} inputs and {} parameters evaluated at {}, {}, {} and {} values",
            l.n_inputs,
            l.params.len(),
            q.len(),
            qd.len(),
            u.len(),
            p.len()
        );
        out.state.clear();
        out.state.push(t);
        out.state.extend_from_slice(q);
        out.state.extend_from_slice(qd);
        out.state.resize(1 + 2 * n, 0.0);
        out.state.extend_from_slice(u);
        out.state.extend_from_slice(p);
        self.arena.eval_nodes(&out.state, &mut out.nodes);
    }
}

/// What a symbol of a model's arena becomes in the formulas.
#[derive(Clone, Copy)]
enum Role {
    /// A bound value (parameter or derived quantity).
    Value,
    /// Time, a coordinate, a rate or an input.
    State(Symbol),
    /// Not allowed in a state formula (accelerations, beam fields).
    Other,
}

/// Copies expressions of a model's arena into [`Formulas`] (built with the model's
/// coordinates and inputs and no parameters), every parameter and derived quantity
/// replaced by its bound value. Shared subexpressions are copied once.
pub struct Import<'m> {
    model: &'m ModelSpec,
    values: &'m [f64],
    roles: Vec<Role>,
    copied: HashMap<Expr, Expr>,
}

impl<'m> Import<'m> {
    /// An importer from `model` with the symbol values `values` (indexed by symbol, the
    /// derived quantities filled in) into `formulas`.
    pub fn new(model: &'m ModelSpec, values: &'m [f64], formulas: &Formulas) -> Import<'m> {
        let mut roles = vec![Role::Other; model.arena.n_symbols()];
        for p in &model.params {
            roles[p.sym.index()] = Role::Value;
        }
        for d in &model.derived {
            roles[d.sym.index()] = Role::Value;
        }
        roles[model.time.index()] = Role::State(formulas.time());
        for (i, c) in model.coords.iter().enumerate() {
            roles[c.q.index()] = Role::State(formulas.coordinate(i));
        }
        // Speed `k` stands where coordinate `k`'s rate does (the front end aligns them).
        for (k, s) in model.speeds.iter().enumerate() {
            roles[s.u.index()] = Role::State(formulas.rate(k));
        }
        for (i, (_, s)) in model.inputs.iter().enumerate() {
            roles[s.index()] = Role::State(formulas.input(i));
        }
        Import {
            model,
            values,
            roles,
            copied: HashMap::new(),
        }
    }

    /// An importer of formulas of the parameters and of `vars` only, each model symbol of
    /// `vars` standing for the symbol paired with it in `formulas` (e.g. a spring law's
    /// stretch and rate as a coordinate and its rate).
    pub fn with_vars(
        model: &'m ModelSpec,
        values: &'m [f64],
        vars: &[(Symbol, Symbol)],
    ) -> Import<'m> {
        let mut roles = vec![Role::Other; model.arena.n_symbols()];
        for p in &model.params {
            roles[p.sym.index()] = Role::Value;
        }
        for d in &model.derived {
            roles[d.sym.index()] = Role::Value;
        }
        for &(from, to) in vars {
            roles[from.index()] = Role::State(to);
        }
        Import {
            model,
            values,
            roles,
            copied: HashMap::new(),
        }
    }

    /// Copies `e` (an expression of the model's arena) into `formulas`.
    pub fn copy(&mut self, formulas: &mut Formulas, e: Expr) -> Result<Expr, String> {
        if let Some(&c) = self.copied.get(&e) {
            return Ok(c);
        }
        let model: &'m ModelSpec = self.model;
        let a = &model.arena;
        let c = match a.node(e) {
            Node::Num(n) => formulas.arena.num(*n),
            Node::Sym(s) => match self.roles[s.index()] {
                Role::Value => formulas.arena.float(self.values[s.index()]),
                Role::State(t) => formulas.arena.sym(t),
                Role::Other => {
                    return Err(format!(
                        "`{}` cannot appear in a force formula",
                        a.symbol_name(*s)
                    ));
                }
            },
            Node::Add(children) | Node::Mul(children) => {
                let add = matches!(a.node(e), Node::Add(_));
                let mut v = Vec::with_capacity(children.len());
                for &x in children.iter() {
                    v.push(self.copy(formulas, x)?);
                }
                if add {
                    formulas.arena.add_all(&v)
                } else {
                    formulas.arena.mul_all(&v)
                }
            }
            Node::Pow(b, k) => {
                let b = self.copy(formulas, *b)?;
                formulas.arena.pow(b, *k)
            }
            Node::Fn(f, b) => {
                let b = self.copy(formulas, *b)?;
                formulas.arena.func(*f, b)
            }
            Node::Op(op, args) => {
                let mut v = Vec::with_capacity(args.len());
                for &x in args.iter() {
                    v.push(self.copy(formulas, x)?);
                }
                formulas.arena.op(*op, &v)
            }
        };
        self.copied.insert(e, c);
        Ok(c)
    }
}
