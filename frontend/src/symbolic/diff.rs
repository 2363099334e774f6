//! Symbolic differentiation, cached by `(expression, symbol)` because Kane's method and
//! linearization ask for the same partials many times.

use super::{Expr, ExprArena, Func, Node, Symbol};

impl ExprArena {
    /// `∂e/∂s`, canonicalised.
    pub fn diff(&mut self, e: Expr, s: Symbol) -> Expr {
        if let Some(&d) = self.diff_cache.get(&(e, s)) {
            return d;
        }
        let d = match self.node(e).clone() {
            Node::Num(_) => self.zero(),
            Node::Sym(x) => {
                if x == s {
                    self.one()
                } else {
                    self.zero()
                }
            }
            Node::Add(terms) => {
                let parts: Vec<Expr> = terms.iter().map(|&t| self.diff(t, s)).collect();
                self.add_all(&parts)
            }
            Node::Mul(factors) => {
                let mut parts = Vec::with_capacity(factors.len());
                for i in 0..factors.len() {
                    let di = self.diff(factors[i], s);
                    if self.is_zero(di) {
                        continue;
                    }
                    let mut prod: Vec<Expr> = factors.to_vec();
                    prod[i] = di;
                    parts.push(self.mul_all(&prod));
                }
                self.add_all(&parts)
            }
            Node::Pow(b, k) => {
                let db = self.diff(b, s);
                if self.is_zero(db) {
                    self.zero()
                } else {
                    let kn = self.int(i64::from(k));
                    let p = self.pow(b, k.saturating_sub(1));
                    self.mul_all(&[kn, p, db])
                }
            }
            Node::Fn(f, x) => {
                let dx = self.diff(x, s);
                if self.is_zero(dx) {
                    self.zero()
                } else {
                    let outer = match f {
                        Func::Sin => self.cos(x),
                        Func::Cos => {
                            let sx = self.sin(x);
                            self.neg(sx)
                        }
                        Func::Tan => {
                            let one = self.one();
                            let t2 = self.pow(e, 2);
                            self.add(one, t2)
                        }
                        Func::Sqrt => {
                            let two = self.int(2);
                            let den = self.mul(two, e);
                            self.pow(den, -1)
                        }
                        Func::Exp => e,
                        Func::Sinh => self.func(Func::Cosh, x),
                        Func::Cosh => self.func(Func::Sinh, x),
                        Func::Ln => self.pow(x, -1),
                        Func::Atan => {
                            let one = self.one();
                            let x2 = self.pow(x, 2);
                            let den = self.add(one, x2);
                            self.pow(den, -1)
                        }
                    };
                    self.mul(outer, dx)
                }
            }
        };
        self.diff_cache.insert((e, s), d);
        d
    }

    /// Total time derivative of `e`, given `ds/dt` for each symbol that changes in time
    /// (`q_i → q̇_i`, `t → 1`, …); symbols not listed are constant.
    pub fn time_derivative(&mut self, e: Expr, rates: &[(Symbol, Expr)]) -> Expr {
        let mut parts = Vec::with_capacity(rates.len());
        for &(s, rate) in rates {
            let d = self.diff(e, s);
            if !self.is_zero(d) {
                parts.push(self.mul(d, rate));
            }
        }
        self.add_all(&parts)
    }
}

#[cfg(test)]
mod tests {
    use crate::symbolic::ExprArena;

    fn d(text: &str, var: &str) -> String {
        let mut a = ExprArena::default();
        let e = a.parse_free(text).unwrap();
        let s = a.symbol_named(var).unwrap();
        let de = a.diff(e, s);
        a.display(de).to_string()
    }

    #[test]
    fn derivatives() {
        assert_eq!(d("x^3", "x"), "3*x^2");
        assert_eq!(d("sin(2*x)", "x"), "2*cos(2*x)");
        assert_eq!(d("a*cos(x)", "x"), "-a*sin(x)");
        assert_eq!(d("1/x", "x"), "-1/x^2");
        assert_eq!(d("y*x + y", "x"), "y");
        assert_eq!(d("exp(a)*x", "x"), "exp(a)");
    }
}
