//! The formula language of model files: `m1*l1^2/3`, `0.15*sin(sqrt(2)*t/5)`, `-g`.
//!
//! Grammar: sums and differences of products and quotients of signed powers of atoms;
//! an atom is a decimal number, `pi`, a name, a call `f(x)` of `sin cos tan sqrt exp ln
//! atan`, or a parenthesised formula. `^` (or `**`) takes an exponent that must fold to an
//! integer constant (or exactly `1/2`, meaning `sqrt`).

use super::{Expr, ExprArena, Func, Num, SymbolKind};

/// A formula that does not parse: where (byte offset and length in the text) and why.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ParseError {
    /// Byte offset of the offending token.
    pub offset: usize,
    /// Byte length of the offending token (at least 1).
    pub len: usize,
    /// What is wrong, lowercase, no trailing period.
    pub message: String,
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum Tok<'s> {
    Num(&'s str),
    Ident(&'s str),
    Op(char),
    Pow,
    End,
}

struct Parser<'s, F> {
    text: &'s str,
    pos: usize,
    tok: Tok<'s>,
    tok_start: usize,
    resolve: F,
    depth: usize,
}

/// Formulas nested deeper than this are refused (bounded stack on hostile input).
const MAX_DEPTH: usize = 200;

impl<'s, F: FnMut(&str, &mut ExprArena) -> Option<Expr>> Parser<'s, F> {
    fn err<T>(&self, message: impl Into<String>) -> Result<T, ParseError> {
        let len = match self.tok {
            Tok::Num(s) | Tok::Ident(s) => s.len(),
            Tok::Pow => 2,
            Tok::Op(_) => 1,
            Tok::End => 1,
        };
        Err(ParseError {
            offset: self.tok_start,
            len,
            message: message.into(),
        })
    }

    fn advance(&mut self) -> Result<(), ParseError> {
        let bytes = self.text.as_bytes();
        while self.pos < bytes.len() && bytes[self.pos].is_ascii_whitespace() {
            self.pos += 1;
        }
        self.tok_start = self.pos;
        if self.pos >= bytes.len() {
            self.tok = Tok::End;
            return Ok(());
        }
        let c = bytes[self.pos];
        let start = self.pos;
        if c.is_ascii_digit() || c == b'.' {
            while self.pos < bytes.len()
                && (bytes[self.pos].is_ascii_digit() || bytes[self.pos] == b'.')
            {
                self.pos += 1;
            }
            if self.pos < bytes.len() && (bytes[self.pos] == b'e' || bytes[self.pos] == b'E') {
                let mut p = self.pos + 1;
                if p < bytes.len() && (bytes[p] == b'+' || bytes[p] == b'-') {
                    p += 1;
                }
                if p < bytes.len() && bytes[p].is_ascii_digit() {
                    while p < bytes.len() && bytes[p].is_ascii_digit() {
                        p += 1;
                    }
                    self.pos = p;
                }
            }
            self.tok = Tok::Num(&self.text[start..self.pos]);
        } else if c.is_ascii_alphabetic() || c == b'_' {
            while self.pos < bytes.len()
                && (bytes[self.pos].is_ascii_alphanumeric() || bytes[self.pos] == b'_')
            {
                self.pos += 1;
            }
            self.tok = Tok::Ident(&self.text[start..self.pos]);
        } else if c == b'*' && bytes.get(self.pos + 1) == Some(&b'*') {
            self.pos += 2;
            self.tok = Tok::Pow;
        } else if c == b'^' {
            self.pos += 1;
            self.tok = Tok::Pow;
        } else if b"+-*/(),".contains(&c) {
            self.pos += 1;
            self.tok = Tok::Op(c as char);
        } else {
            let ch = self.text[start..].chars().next().unwrap_or('?');
            return Err(ParseError {
                offset: start,
                len: ch.len_utf8(),
                message: format!("unexpected character `{ch}` in formula"),
            });
        }
        Ok(())
    }

    fn expr(&mut self, a: &mut ExprArena) -> Result<Expr, ParseError> {
        self.depth += 1;
        if self.depth > MAX_DEPTH {
            return self.err("formula is nested too deeply");
        }
        let mut terms = vec![self.term(a)?];
        while let Tok::Op(op @ ('+' | '-')) = self.tok {
            self.advance()?;
            let t = self.term(a)?;
            terms.push(if op == '-' { a.neg(t) } else { t });
        }
        self.depth -= 1;
        Ok(a.add_all(&terms))
    }

    fn term(&mut self, a: &mut ExprArena) -> Result<Expr, ParseError> {
        let mut e = self.unary(a)?;
        while let Tok::Op(op @ ('*' | '/')) = self.tok {
            let at = self.tok_start;
            self.advance()?;
            let f = self.unary(a)?;
            e = if op == '/' {
                if a.is_zero(f) {
                    return Err(ParseError {
                        offset: at,
                        len: 1,
                        message: "division by zero".into(),
                    });
                }
                a.div(e, f)
            } else {
                a.mul(e, f)
            };
        }
        Ok(e)
    }

    fn unary(&mut self, a: &mut ExprArena) -> Result<Expr, ParseError> {
        match self.tok {
            Tok::Op('-') => {
                self.advance()?;
                self.depth += 1;
                if self.depth > MAX_DEPTH {
                    return self.err("formula is nested too deeply");
                }
                let e = self.unary(a)?;
                self.depth -= 1;
                Ok(a.neg(e))
            }
            Tok::Op('+') => {
                self.advance()?;
                self.depth += 1;
                if self.depth > MAX_DEPTH {
                    return self.err("formula is nested too deeply");
                }
                let e = self.unary(a)?;
                self.depth -= 1;
                Ok(e)
            }
            _ => {
                self.depth += 1;
                if self.depth > MAX_DEPTH {
                    return self.err("formula is nested too deeply");
                }
                let e = self.power(a)?;
                self.depth -= 1;
                Ok(e)
            }
        }
    }

    fn power(&mut self, a: &mut ExprArena) -> Result<Expr, ParseError> {
        let base = self.atom(a)?;
        if self.tok != Tok::Pow {
            return Ok(base);
        }
        self.advance()?;
        let at = self.tok_start;
        let exp = self.unary(a)?;
        let bad = |msg: &str| ParseError {
            offset: at,
            len: (self.tok_start - at).max(1),
            message: msg.into(),
        };
        match a.as_num(exp) {
            Some(Num::Rat(n, 1)) => {
                let k = i32::try_from(n)
                    .ok()
                    .filter(|k| k.unsigned_abs() <= 10_000)
                    .ok_or_else(|| bad("exponent is too large (at most 10000)"))?;
                if a.is_zero(base) && k < 0 {
                    return Err(bad("division by zero (zero to a negative power)"));
                }
                Ok(a.pow(base, k))
            }
            Some(Num::Rat(1, 2)) => Ok(a.func(Func::Sqrt, base)),
            _ => Err(bad(
                "exponent must be an integer constant (use sqrt for 1/2)",
            )),
        }
    }

    fn atom(&mut self, a: &mut ExprArena) -> Result<Expr, ParseError> {
        match self.tok {
            Tok::Num(text) => {
                let Some(n) = Num::parse_decimal(text) else {
                    // YAML's special floats arrive as text: `.nan`, `.inf`, `-.inf`.
                    let rest = &self.text[self.tok_start..];
                    let word: String = rest
                        .chars()
                        .take(4)
                        .collect::<String>()
                        .to_ascii_lowercase();
                    if word == ".nan" || word == ".inf" {
                        return Err(ParseError {
                            offset: self.tok_start,
                            len: 4,
                            message: format!(
                                "`{}` is not a finite number: values must be finite",
                                &rest[..4]
                            ),
                        });
                    }
                    return self.err(format!("`{text}` is not a number"));
                };
                if !n.to_f64().is_finite() {
                    return self.err(format!(
                        "`{text}` is too large for double precision (the largest number is about 1.8e308)"
                    ));
                }
                self.advance()?;
                Ok(a.num(n))
            }
            Tok::Ident(name) => {
                let start = self.tok_start;
                self.advance()?;
                if self.tok == Tok::Op('(') {
                    let func = match name {
                        "sin" => Func::Sin,
                        "cos" => Func::Cos,
                        "tan" => Func::Tan,
                        "sqrt" => Func::Sqrt,
                        "exp" => Func::Exp,
                        "ln" | "log" => Func::Ln,
                        "atan" => Func::Atan,
                        "sinh" => Func::Sinh,
                        "cosh" => Func::Cosh,
                        _ => {
                            return Err(ParseError {
                                offset: start,
                                len: name.len(),
                                message: format!(
                                    "unknown function `{name}`; functions are: sin, cos, tan, sqrt, exp, ln, atan, sinh, cosh"
                                ),
                            });
                        }
                    };
                    self.advance()?;
                    let x = self.expr(a)?;
                    if self.tok != Tok::Op(')') {
                        return self.err("expected `)`");
                    }
                    self.advance()?;
                    return Ok(a.func(func, x));
                }
                if name == "pi" {
                    return Ok(a.float(std::f64::consts::PI));
                }
                match (self.resolve)(name, a) {
                    Some(e) => Ok(e),
                    None => Err(ParseError {
                        offset: start,
                        len: name.len(),
                        message: format!("unknown name `{name}`"),
                    }),
                }
            }
            Tok::Op('(') => {
                self.advance()?;
                let e = self.expr(a)?;
                if self.tok != Tok::Op(')') {
                    return self.err("expected `)`");
                }
                self.advance()?;
                Ok(e)
            }
            Tok::End => self.err("formula ends early: expected a number, a name or `(`"),
            _ => self.err("expected a number, a name or `(`"),
        }
    }
}

impl ExprArena {
    /// Parses a formula, resolving each name with `resolve` (`None`: the name is unknown).
    pub fn parse_with<F>(&mut self, text: &str, resolve: F) -> Result<Expr, ParseError>
    where
        F: FnMut(&str, &mut ExprArena) -> Option<Expr>,
    {
        let mut p = Parser {
            text,
            pos: 0,
            tok: Tok::End,
            tok_start: 0,
            resolve,
            depth: 0,
        };
        p.advance()?;
        let e = p.expr(self)?;
        if p.tok != Tok::End {
            return p.err("unexpected text after the formula");
        }
        Ok(e)
    }

    /// Parses a formula in which every unknown name becomes a free symbol (tests, scratch).
    pub fn parse_free(&mut self, text: &str) -> Result<Expr, ParseError> {
        self.parse_with(text, |name: &str, a: &mut ExprArena| {
            let s = a.symbol(name, SymbolKind::Free);
            Some(a.sym(s))
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str) -> Result<f64, ParseError> {
        let mut a = ExprArena::default();
        let e = a.parse_with(text, |name: &str, a: &mut ExprArena| match name {
            "x" => Some(a.float(2.0)),
            _ => None,
        })?;
        Ok(a.eval(e, &[]))
    }

    #[test]
    fn precedence_and_associativity() {
        assert_eq!(parse("1 + 2*3^2").unwrap(), 19.0);
        assert_eq!(parse("-x^2").unwrap(), -4.0);
        assert_eq!(parse("2^-1").unwrap(), 0.5);
        assert_eq!(parse("8/2/2").unwrap(), 2.0);
        assert_eq!(parse("x**3").unwrap(), 8.0);
        assert_eq!(parse("4^(1/2)").unwrap(), 2.0);
        assert!((parse("sin(pi/2)").unwrap() - 1.0).abs() < 1e-15);
        assert_eq!(parse("1.5e1").unwrap(), 15.0);
    }

    #[test]
    fn errors_point_at_the_token() {
        let e = parse("1 + y").unwrap_err();
        assert_eq!((e.offset, e.len), (4, 1));
        assert!(e.message.contains("unknown name `y`"));
        assert!(
            parse("1/0")
                .unwrap_err()
                .message
                .contains("division by zero")
        );
        assert!(
            parse("(1 + 2")
                .unwrap_err()
                .message
                .contains("expected `)`")
        );
        assert!(parse("2^1.5").unwrap_err().message.contains("exponent"));
        assert!(
            parse("foo(2)")
                .unwrap_err()
                .message
                .contains("unknown function")
        );
        assert!(parse("1 +").unwrap_err().message.contains("ends early"));
        assert!(
            parse("3 $")
                .unwrap_err()
                .message
                .contains("unexpected character")
        );
        let deep = format!("{}1{}", "(".repeat(5000), ")".repeat(5000));
        assert!(
            parse(&deep)
                .unwrap_err()
                .message
                .contains("nested too deeply")
        );
    }
}
