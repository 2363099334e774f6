//! The registry of derived (bind-time) constants: quantities of the parameters only (mode
//! shape values at a parameter position, modal stiffnesses, modal mass integrals) that the
//! equations use as symbols and that are computed once when the parameters are bound.
//! Entry `i` has the symbol of kind [`SymbolKind::Derived`]`(i)`: the model registers its
//! own while it is built, the generator's mass integrals append theirs while deriving.

use std::ops::Deref;

use crate::symbolic::{Expr, ExprArena, Symbol, SymbolKind};

/// A named quantity computed from parameters at bind time.
#[derive(Clone, Debug)]
pub struct Derived {
    /// Its symbol.
    pub sym: Symbol,
    /// Printed name (`B2`, `phi(r)`, `k11`).
    pub name: String,
    /// Definition in parameters.
    pub def: Expr,
    /// What it is, for the readable equations.
    pub meaning: String,
}

/// The derived constants of a model, numbered densely in the order registered; reads as
/// a slice of [`Derived`].
#[derive(Clone, Debug, Default)]
pub struct Constants {
    entries: Vec<Derived>,
    /// The name each entry was registered under, before [`Constants::register`] made it
    /// distinct (what [`Constants::intern`] matches).
    requested: Vec<String>,
}

impl Constants {
    /// An empty registry.
    pub fn new() -> Constants {
        Constants::default()
    }

    /// A new constant `name` defined by `def` (parameters only): its symbol, of kind
    /// [`SymbolKind::Derived`] with the next index, as an expression. The arena looks
    /// symbols up by name, so a name that any symbol already has (a parameter, input or
    /// coordinate named `k11` or `B2`, or another constant) is never reused: the constant
    /// is named `name[2]`, `name[3]`… instead, the first of these that is free. No
    /// parameter, input or coordinate can take such a name, as those are identifiers.
    pub fn register(
        &mut self,
        a: &mut ExprArena,
        name: String,
        def: Expr,
        meaning: String,
    ) -> Expr {
        let mut free = name.clone();
        let mut k = 2;
        while a.symbol_named(&free).is_some() {
            free = format!("{name}[{k}]");
            k += 1;
        }
        let sym = a.symbol(&free, SymbolKind::Derived(self.entries.len()));
        self.entries.push(Derived {
            sym,
            name: free,
            def,
            meaning,
        });
        self.requested.push(name);
        a.sym(sym)
    }

    /// [`Constants::register`], but a definition that is a number stays that number, and
    /// the same name with the same definition is the same constant (reused). The same
    /// name for another definition (two beams, two positions written alike) gets a
    /// distinct name, `name[2]`, `name[3]`…, as does a name taken by any other symbol.
    pub fn intern(&mut self, a: &mut ExprArena, name: String, def: Expr, meaning: String) -> Expr {
        if let Some(v) = a.as_num(def) {
            return a.num(v);
        }
        let mut same = self.entries.iter().zip(&self.requested);
        if let Some((d, _)) = same.find(|(d, r)| **r == name && d.def == def) {
            return a.sym(d.sym);
        }
        self.register(a, name, def, meaning)
    }

    /// The constants, in registration order (entry `i` has symbol kind `Derived(i)`).
    pub fn as_slice(&self) -> &[Derived] {
        &self.entries
    }
}

impl Deref for Constants {
    type Target = [Derived];

    fn deref(&self) -> &[Derived] {
        &self.entries
    }
}

impl<'c> IntoIterator for &'c Constants {
    type Item = &'c Derived;
    type IntoIter = std::slice::Iter<'c, Derived>;

    fn into_iter(self) -> Self::IntoIter {
        self.entries.iter()
    }
}

#[cfg(test)]
mod tests {
    use super::Constants;
    use crate::symbolic::{ExprArena, SymbolKind};

    #[test]
    fn constants_are_numbered_densely_in_registration_order() {
        let mut a = ExprArena::new();
        let p = a.symbol("p", SymbolKind::Param(0));
        let p = a.sym(p);
        let mut c = Constants::new();
        for k in 0..4 {
            let kk = a.int(k + 2);
            let def = a.mul(kk, p);
            let e = c.register(&mut a, format!("c{k}"), def, String::new());
            assert_eq!(e, a.sym(c[k as usize].sym));
        }
        assert_eq!(c.len(), 4);
        for (i, d) in c.iter().enumerate() {
            assert_eq!(a.symbol_kind(d.sym), SymbolKind::Derived(i));
        }
        let defs: Vec<f64> = (&c).into_iter().map(|d| a.eval(d.def, &[1.0])).collect();
        assert_eq!(defs, [2.0, 3.0, 4.0, 5.0]);
    }

    #[test]
    fn interning_folds_numbers_reuses_equal_constants_and_renames_clashes() {
        let mut a = ExprArena::new();
        let p = a.symbol("p", SymbolKind::Param(0));
        let p = a.sym(p);
        let two = a.int(2);
        let p2 = a.mul(two, p);
        let mut c = Constants::new();
        let half = a.float(0.5);
        let number = c.intern(&mut a, "h".into(), half, String::new());
        assert_eq!((number, c.len()), (half, 0), "a number stays a number");
        let first = c.intern(&mut a, "k".into(), p, String::new());
        assert_eq!(c.intern(&mut a, "k".into(), p, String::new()), first);
        let other = c.intern(&mut a, "k".into(), p2, String::new());
        assert_ne!(other, first);
        let third = c.intern(&mut a, "k".into(), two, String::new());
        assert_eq!(third, two);
        let p3 = a.mul(p2, p);
        c.intern(&mut a, "k".into(), p3, String::new());
        let names: Vec<&str> = c.iter().map(|d| d.name.as_str()).collect();
        assert_eq!(names, ["k", "k[2]", "k[3]"]);
        for (i, d) in c.as_slice().iter().enumerate() {
            assert_eq!(a.symbol_kind(d.sym), SymbolKind::Derived(i));
        }
    }
    #[test]
    fn a_name_taken_by_another_symbol_is_not_reused() {
        let mut a = ExprArena::new();
        let p = a.symbol("k", SymbolKind::Param(0));
        let q = a.symbol("q", SymbolKind::Coord(0));
        let (pe, qe) = (a.sym(p), a.sym(q));
        let mut c = Constants::new();
        let first = c.intern(&mut a, "k".into(), qe, String::new());
        assert_ne!(first, pe, "the constant is not the parameter");
        assert_eq!(c.intern(&mut a, "k".into(), qe, String::new()), first);
        c.intern(&mut a, "k".into(), pe, String::new());
        c.register(&mut a, "k".into(), qe, String::new());
        let names: Vec<&str> = c.iter().map(|d| d.name.as_str()).collect();
        assert_eq!(names, ["k[2]", "k[3]", "k[4]"]);
        for (i, d) in c.iter().enumerate() {
            assert_eq!(a.symbol_kind(d.sym), SymbolKind::Derived(i));
        }
        assert_eq!(a.symbol_kind(p), SymbolKind::Param(0));
        let values = [5.0, 7.0, 0.0, 0.0, 0.0];
        let defs: Vec<f64> = c.iter().map(|d| a.eval(d.def, &values)).collect();
        assert_eq!(defs, [7.0, 5.0, 7.0]);
    }
}
