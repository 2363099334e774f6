//! Expansion into a sum of monomials with `sin² = 1 − cos²` reduction, for readable
//! equations (`kanegen derive`) and for small-quantity truncation. Expansion can swell,
//! so it gives up past a term limit and callers fall back to the compact DAG form.

use std::collections::BTreeMap;

use super::{Expr, ExprArena, Func, Node, Num};

/// A monomial: atoms (symbols, function calls, opaque powers) with integer exponents,
/// sorted by atom.
pub type Monomial = Vec<(Expr, i32)>;

/// A polynomial over atoms with exact coefficients.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Poly {
    /// Monomial → coefficient; no zero coefficients.
    pub terms: BTreeMap<Monomial, Num>,
}

impl Poly {
    fn constant(n: Num) -> Poly {
        let mut p = Poly::default();
        if !n.is_zero() {
            p.terms.insert(Vec::new(), n);
        }
        p
    }

    fn atom(e: Expr, k: i32) -> Poly {
        let mut p = Poly::default();
        p.terms.insert(vec![(e, k)], Num::ONE);
        p
    }

    fn add_term(&mut self, m: Monomial, c: Num) {
        let entry = self.terms.entry(m).or_insert(Num::ZERO);
        *entry = entry.plus(c);
        if entry.is_zero() {
            self.terms.retain(|_, v| !v.is_zero());
        }
    }

    fn add(mut self, o: &Poly) -> Poly {
        for (m, c) in &o.terms {
            self.add_term(m.clone(), *c);
        }
        self
    }

    fn mul(&self, o: &Poly, limit: usize) -> Option<Poly> {
        if self.terms.len().saturating_mul(o.terms.len()) > limit.saturating_mul(8) {
            return None;
        }
        let mut out = Poly::default();
        for (m1, c1) in &self.terms {
            for (m2, c2) in &o.terms {
                out.add_term(mul_monomials(m1, m2), c1.times(*c2));
            }
        }
        (out.terms.len() <= limit).then_some(out)
    }
}

fn mul_monomials(a: &Monomial, b: &Monomial) -> Monomial {
    let mut out: Monomial = Vec::with_capacity(a.len() + b.len());
    let (mut i, mut j) = (0, 0);
    while i < a.len() || j < b.len() {
        let pick = if j >= b.len() || (i < a.len() && a[i].0 < b[j].0) {
            let x = a[i];
            i += 1;
            x
        } else if i >= a.len() || b[j].0 < a[i].0 {
            let x = b[j];
            j += 1;
            x
        } else {
            let x = (a[i].0, a[i].1 + b[j].1);
            i += 1;
            j += 1;
            x
        };
        if pick.1 != 0 {
            out.push(pick);
        }
    }
    out
}

impl ExprArena {
    /// Expands `e` into monomials, reducing `sin(x)^k` (k ≥ 2) with `sin² = 1 − cos²`;
    /// `None` if more than `limit` terms appear on the way.
    pub fn expand(&mut self, e: Expr, limit: usize) -> Option<Poly> {
        let p = self.expand_rec(e, limit, &mut BTreeMap::new())?;
        self.reduce_trig(p, limit)
    }

    fn expand_rec(
        &mut self,
        e: Expr,
        limit: usize,
        memo: &mut BTreeMap<Expr, Poly>,
    ) -> Option<Poly> {
        if let Some(p) = memo.get(&e) {
            return Some(p.clone());
        }
        let p = match self.node(e).clone() {
            Node::Num(n) => Poly::constant(n),
            Node::Sym(_) | Node::Fn(..) => Poly::atom(e, 1),
            Node::Add(terms) => {
                let mut acc = Poly::default();
                for t in terms.iter() {
                    acc = acc.add(&self.expand_rec(*t, limit, memo)?);
                    if acc.terms.len() > limit {
                        return None;
                    }
                }
                acc
            }
            Node::Mul(factors) => {
                let mut acc = Poly::constant(Num::ONE);
                for f in factors.iter() {
                    acc = acc.mul(&self.expand_rec(*f, limit, memo)?, limit)?;
                }
                acc
            }
            Node::Pow(b, k) if k > 0 => {
                let base = self.expand_rec(b, limit, memo)?;
                let mut acc = Poly::constant(Num::ONE);
                for _ in 0..k {
                    acc = acc.mul(&base, limit)?;
                }
                acc
            }
            Node::Pow(b, k) => match self.node(b) {
                Node::Sym(_) | Node::Fn(..) => Poly::atom(b, k),
                _ => Poly::atom(e, 1),
            },
        };
        memo.insert(e, p.clone());
        Some(p)
    }

    fn reduce_trig(&mut self, mut p: Poly, limit: usize) -> Option<Poly> {
        loop {
            let mut changed = false;
            let mut out = Poly::default();
            for (m, c) in std::mem::take(&mut p.terms) {
                let hit = m
                    .iter()
                    .position(|&(a, k)| k >= 2 && matches!(self.node(a), Node::Fn(Func::Sin, _)));
                match hit {
                    None => out.add_term(m, c),
                    Some(i) => {
                        changed = true;
                        let (s, k) = m[i];
                        let Node::Fn(_, x) = *self.node(s) else {
                            unreachable!("checked above")
                        };
                        let cos = self.cos(x);
                        // sin^k = sin^(k-2) * (1 - cos^2)
                        let mut base = m.clone();
                        if k == 2 {
                            base.remove(i);
                        } else {
                            base[i].1 = k - 2;
                        }
                        out.add_term(base.clone(), c);
                        out.add_term(mul_monomials(&base, &vec![(cos, 2)]), c.negated());
                    }
                }
                if out.terms.len() > limit {
                    return None;
                }
            }
            p = out;
            if !changed {
                return Some(p);
            }
        }
    }

    /// The expression of a polynomial (canonical sum of products).
    pub fn from_poly(&mut self, p: &Poly) -> Expr {
        let mut terms = Vec::with_capacity(p.terms.len());
        for (m, c) in &p.terms {
            let mut factors = vec![self.num(*c)];
            for &(a, k) in m {
                factors.push(self.pow(a, k));
            }
            terms.push(self.mul_all(&factors));
        }
        self.add_all(&terms)
    }

    /// `e` in expanded, trig-reduced form when that stays within `limit` terms, else `e`.
    pub fn simplified(&mut self, e: Expr, limit: usize) -> Expr {
        match self.expand(e, limit) {
            Some(p) => self.from_poly(&p),
            None => e,
        }
    }
}

#[cfg(test)]
mod tests {
    use crate::symbolic::ExprArena;

    fn simp(text: &str) -> String {
        let mut a = ExprArena::default();
        let e = a.parse_free(text).unwrap();
        let s = a.simplified(e, 1000);
        a.display(s).to_string()
    }

    #[test]
    fn pythagoras_folds() {
        assert_eq!(simp("m*(l*sin(q))^2 + m*(l*cos(q))^2"), "m*l^2");
        assert_eq!(simp("(a + b)*(a - b)"), "a^2 - b^2");
        assert_eq!(simp("sin(x)^4 + 2*sin(x)^2*cos(x)^2 + cos(x)^4"), "1");
    }

    #[test]
    fn expansion_gives_up_past_the_limit() {
        let mut a = ExprArena::default();
        let e = a.parse_free("(a+b+c+d)^6").unwrap();
        assert!(a.expand(e, 50).is_none());
    }
}
