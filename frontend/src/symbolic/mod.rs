//! The symbolic engine: a hash-consed expression DAG ([`ExprArena`]) with canonicalising
//! constructors, differentiation, evaluation, expansion and printing.
//!
//! Every expression is built through the arena's constructors (`add`, `mul`, `pow`,
//! `sin`, …), which fold constants, flatten, collect like terms and sort children, so
//! structurally equal expressions get the same [`Expr`] handle and common
//! subexpressions are shared before any CSE pass runs.

mod arena;
mod diff;
mod eval;
pub mod expand;
mod num;
pub mod parse;
mod print;

pub use arena::ExprArena;
pub use eval::Evaluator;
pub use num::Num;

/// Handle to a node in an [`ExprArena`]: `Copy`, 4 bytes, equality in O(1).
#[derive(Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Debug)]
pub struct Expr(pub(crate) u32);

impl Expr {
    /// Position of the node in its arena (also its topological rank).
    pub fn index(self) -> usize {
        self.0 as usize
    }
}

/// Handle to a symbol (parameter, coordinate, rate, input, time) of an [`ExprArena`].
#[derive(Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Debug)]
pub struct Symbol(pub(crate) u32);

impl Symbol {
    /// Position of the symbol in its arena's symbol table.
    pub fn index(self) -> usize {
        self.0 as usize
    }
}

/// What a symbol stands for; the index is its position in the model's list.
#[derive(Clone, Copy, PartialEq, Eq, Hash, Debug)]
pub enum SymbolKind {
    /// A model parameter (bound once, before evaluation).
    Param(usize),
    /// A generalized coordinate `q_i`.
    Coord(usize),
    /// The rate `q̇_i` of coordinate `i` (the default generalized speed `u_i`).
    Speed(usize),
    /// The acceleration `q̈_i` of coordinate `i`.
    Accel(usize),
    /// A named input (generalized force or load component).
    Input(usize),
    /// Time `t`.
    Time,
    /// A quantity computed from parameters when they are bound (a modal integral, a mode
    /// shape value at a parameter position); its definition is kept by the model.
    Derived(usize),
    /// A function of the abscissa along a beam (`x`, `φ_i(x)`, `B_ij(x)`); it only
    /// appears inside integrands and never in derived equations.
    Field(usize),
    /// A free variable with no role in a model (tests, formula scratch work).
    Free,
}

/// Unary functions the engine knows.
#[derive(Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Debug)]
pub enum Func {
    /// Sine.
    Sin,
    /// Cosine.
    Cos,
    /// Tangent.
    Tan,
    /// Square root.
    Sqrt,
    /// Exponential.
    Exp,
    /// Natural logarithm.
    Ln,
    /// Arc tangent.
    Atan,
    /// Hyperbolic sine.
    Sinh,
    /// Hyperbolic cosine.
    Cosh,
}

impl Func {
    /// The name used in formulas and printed output.
    pub fn name(self) -> &'static str {
        match self {
            Func::Sin => "sin",
            Func::Cos => "cos",
            Func::Tan => "tan",
            Func::Sqrt => "sqrt",
            Func::Exp => "exp",
            Func::Ln => "ln",
            Func::Atan => "atan",
            Func::Sinh => "sinh",
            Func::Cosh => "cosh",
        }
    }

    /// Applies the function to a number.
    pub fn apply(self, x: f64) -> f64 {
        match self {
            Func::Sin => x.sin(),
            Func::Cos => x.cos(),
            Func::Tan => x.tan(),
            Func::Sqrt => x.sqrt(),
            Func::Exp => x.exp(),
            Func::Ln => x.ln(),
            Func::Atan => x.atan(),
            Func::Sinh => x.sinh(),
            Func::Cosh => x.cosh(),
        }
    }
}

/// One operation. Children are handles, always created before their parent.
#[derive(Clone, PartialEq, Eq, Hash, Debug)]
pub enum Node {
    /// A constant.
    Num(Num),
    /// A symbol.
    Sym(Symbol),
    /// Sum of at least two terms; a constant term, if any, comes first; no term is a sum.
    Add(Box<[Expr]>),
    /// Product of at least two factors; a constant coefficient, if any, comes first; no
    /// factor is a product.
    Mul(Box<[Expr]>),
    /// Integer power, exponent not 0 or 1, base not a constant.
    Pow(Expr, i32),
    /// A unary function of a non-constant argument.
    Fn(Func, Expr),
}
