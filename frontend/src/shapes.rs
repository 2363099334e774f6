//! Assumed-mode shapes of a uniform Euler-Bernoulli beam on the dimensionless abscissa
//! `ξ = x/l ∈ [0, 1]`, their modal integrals (Gauss-Legendre quadrature, converged to
//! rounding), and the same shapes as expressions for evaluation at a parameter position.
//!
//! Families: the clamped-free eigenfunctions of the uniform cantilever
//! `Φ_k(ξ) = cosh β_k ξ − cos β_k ξ − σ_k (sinh β_k ξ − sin β_k ξ)`,
//! `σ_k = (cosh β_k + cos β_k)/(sinh β_k + sin β_k)`, `cos β_k cosh β_k = −1`; and the
//! polynomials `Φ_k(ξ) = ξ^(k+1)`. Each is scaled to unit tip deflection (`Φ_k(1) = 1`,
//! so the modal coordinate is the tip deflection) or to unit modal mass (`∫Φ_k² dξ = 1`).
//! The foreshortening functions are `C_ij(ξ) = ∫₀^ξ Φ_i' Φ_j' dξ`, so that
//! `B_ij(x) = ∫₀^x φ_i' φ_j' dx = C_ij(x/l)/l`.

use crate::symbolic::{Expr, ExprArena, Func, Num};

/// A family of mode shapes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Family {
    /// Eigenfunctions of the uniform clamped-free beam.
    ClampedFree,
    /// `ξ^(k+1)`.
    Polynomial,
}

/// How shapes are scaled.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Normalization {
    /// `Φ_k(1) = 1`.
    Tip,
    /// `∫₀¹ Φ_k² dξ = 1`.
    Mass,
}

/// `n` mode shapes of one family and scaling.
#[derive(Clone, Debug)]
pub struct Shapes {
    /// Family.
    pub family: Family,
    /// Scaling.
    pub normalization: Normalization,
    /// β_k of the clamped-free family (unused for polynomials).
    pub beta: Vec<f64>,
    /// Scale factor applied to the raw shape.
    pub scale: Vec<f64>,
}

/// Gauss-Legendre nodes and weights on [0, 1] (Newton on Legendre polynomials).
pub fn gauss_legendre(n: usize) -> Vec<(f64, f64)> {
    let mut out = Vec::with_capacity(n);
    for i in 0..n {
        let mut x = (std::f64::consts::PI * (i as f64 + 0.75) / (n as f64 + 0.5)).cos();
        let mut dp = 1.0;
        for _ in 0..100 {
            let (mut p0, mut p1) = (1.0, x);
            for k in 2..=n {
                let p2 = ((2 * k - 1) as f64 * x * p1 - (k - 1) as f64 * p0) / k as f64;
                p0 = p1;
                p1 = p2;
            }
            dp = n as f64 * (x * p1 - p0) / (x * x - 1.0);
            let dx = p1 / dp;
            x -= dx;
            if dx.abs() < 1e-16 {
                break;
            }
        }
        let w = 2.0 / ((1.0 - x * x) * dp * dp);
        out.push(((1.0 - x) / 2.0, w / 2.0));
    }
    out
}

/// [`gauss_legendre`], computed once per `n` for the life of the process (the beam
/// integrals ask for the same rule at every quadrature point of every integral).
fn nodes(n: usize) -> &'static [(f64, f64)] {
    type Rules = Vec<(usize, &'static [(f64, f64)])>;
    static CACHE: std::sync::Mutex<Rules> = std::sync::Mutex::new(Vec::new());
    let mut cache = CACHE
        .lock()
        .unwrap_or_else(std::sync::PoisonError::into_inner);
    if let Some(&(_, rule)) = cache.iter().find(|(k, _)| *k == n) {
        return rule;
    }
    // A handful of sizes are ever used: leaking them is bounded.
    let rule: &'static [(f64, f64)] = Box::leak(gauss_legendre(n).into_boxed_slice());
    cache.push((n, rule));
    rule
}

/// Roots `β_k` of `cos β cosh β = −1`, k = 1..n.
fn cantilever_betas(n: usize) -> Vec<f64> {
    (0..n)
        .map(|k| {
            // Start from the asymptote (2k + 1) π / 2 and polish by Newton.
            let mut b = if k == 0 {
                1.875
            } else {
                (2 * k + 1) as f64 * std::f64::consts::FRAC_PI_2
            };
            for _ in 0..100 {
                let f = b.cos() * b.cosh() + 1.0;
                let df = -b.sin() * b.cosh() + b.cos() * b.sinh();
                let step = f / df;
                b -= step;
                if step.abs() < 1e-15 * b {
                    break;
                }
            }
            b
        })
        .collect()
}

/// Panels of the composite Gauss-Legendre rule of modal integrals over `ξ ∈ [0, 1]`.
pub const PANELS: usize = 16;
/// Nodes per panel of that rule.
pub const NODES: usize = 20;
/// Nodes of the one-panel rule for `C_ij(ξ)` at a parameter position
/// ([`Shapes::foreshortening_expr`]).
pub const POINT_NODES: usize = NODES + 10;

impl Shapes {
    /// `n` shapes of `family`, scaled by `normalization`.
    pub fn new(family: Family, normalization: Normalization, n: usize) -> Shapes {
        let beta = if family == Family::ClampedFree {
            cantilever_betas(n)
        } else {
            vec![0.0; n]
        };
        let mut m = Shapes {
            family,
            normalization,
            beta,
            scale: vec![1.0; n],
        };
        for k in 0..n {
            m.scale[k] = match normalization {
                Normalization::Tip => 1.0 / m.raw(k, 0, 1.0),
                Normalization::Mass => 1.0 / m.integrate(|x| m.raw(k, 0, x).powi(2)).sqrt(),
            };
        }
        m
    }

    /// Number of shapes.
    pub fn len(&self) -> usize {
        self.scale.len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.scale.is_empty()
    }

    /// The unscaled shape `k` (0-based) or its `d`-th derivative in ξ.
    fn raw(&self, k: usize, d: u32, x: f64) -> f64 {
        match self.family {
            Family::ClampedFree => {
                let b = self.beta[k];
                let s = (b.cosh() + b.cos()) / (b.sinh() + b.sin());
                let bx = b * x;
                let (ch, sh, c, sn) = (bx.cosh(), bx.sinh(), bx.cos(), bx.sin());
                let v = match d % 4 {
                    0 => ch - c - s * (sh - sn),
                    1 => sh + sn - s * (ch - c),
                    2 => ch + c - s * (sh + sn),
                    _ => sh - sn - s * (ch + c),
                };
                v * b.powi(d as i32)
            }
            Family::Polynomial => {
                let p = (k + 2) as i32;
                if d as i32 > p {
                    return 0.0;
                }
                let mut c = 1.0;
                for j in 0..d as i32 {
                    c *= (p - j) as f64;
                }
                c * x.powi(p - d as i32)
            }
        }
    }

    /// `Φ_k^(d)(ξ)`, scaled.
    pub fn shape(&self, k: usize, d: u32, x: f64) -> f64 {
        self.scale[k] * self.raw(k, d, x)
    }

    /// `C_ij(ξ) = ∫₀^ξ Φ_i' Φ_j'`.
    pub fn foreshortening(&self, i: usize, j: usize, x: f64) -> f64 {
        nodes(NODES)
            .iter()
            .map(|&(t, w)| w * x * self.shape(i, 1, x * t) * self.shape(j, 1, x * t))
            .sum()
    }

    /// The composite rule of [`Shapes::integrate`]: nodes `ξ` in `[0, 1]` and weights.
    pub fn composite_rule() -> &'static [(f64, f64)] {
        static RULE: std::sync::OnceLock<Vec<(f64, f64)>> = std::sync::OnceLock::new();
        RULE.get_or_init(|| {
            let h = 1.0 / PANELS as f64;
            (0..PANELS)
                .flat_map(|p| {
                    nodes(NODES)
                        .iter()
                        .map(move |&(t, w)| ((p as f64 + t) * h, h * w))
                })
                .collect()
        })
    }

    /// `∫₀¹ f(ξ) dξ` by the composite rule.
    pub fn integrate(&self, f: impl Fn(f64) -> f64) -> f64 {
        let g = nodes(NODES);
        let h = 1.0 / PANELS as f64;
        let mut sum = 0.0;
        for p in 0..PANELS {
            for &(t, w) in g {
                sum += h * w * f((p as f64 + t) * h);
            }
        }
        sum
    }

    /// `Φ_k^(d)(ξ)` as an expression of `xi` (d ≤ 2).
    pub fn shape_expr(&self, a: &mut ExprArena, k: usize, d: u32, xi: Expr) -> Expr {
        let scale = a.num(Num::Float(self.scale[k]));
        let raw = match self.family {
            Family::ClampedFree => {
                let b = self.beta[k];
                let s = (b.cosh() + b.cos()) / (b.sinh() + b.sin());
                let bn = a.num(Num::Float(b));
                let bx = a.mul(bn, xi);
                let ch = a.func(Func::Cosh, bx);
                let sh = a.func(Func::Sinh, bx);
                let c = a.cos(bx);
                let sn = a.sin(bx);
                let m1 = a.int(-1);
                let sig = a.num(Num::Float(-s));
                let (p, q) = match d % 4 {
                    0 => ([ch, a.mul(m1, c)], [sh, a.mul(m1, sn)]),
                    1 => ([sh, sn], [ch, a.mul(m1, c)]),
                    2 => ([ch, c], [sh, sn]),
                    _ => ([sh, a.mul(m1, sn)], [ch, c]),
                };
                let first = a.add(p[0], p[1]);
                let second = a.add(q[0], q[1]);
                let second = a.mul(sig, second);
                let v = a.add(first, second);
                let bd = a.num(Num::Float(b.powi(d as i32)));
                a.mul(bd, v)
            }
            Family::Polynomial => {
                let p = (k + 2) as i32;
                let mut c = 1i64;
                for j in 0..d as i32 {
                    c *= i64::from(p - j);
                }
                let c = a.int(c);
                let xp = a.pow(xi, p - d as i32);
                a.mul(c, xp)
            }
        };
        a.mul(scale, raw)
    }

    /// `C_ij(ξ)` as an expression of `xi`, by Gauss-Legendre quadrature of the
    /// symbolic integrand (exact to rounding for the smooth shapes used here).
    pub fn foreshortening_expr(&self, a: &mut ExprArena, i: usize, j: usize, xi: Expr) -> Expr {
        let mut terms = Vec::new();
        for &(t, w) in nodes(POINT_NODES) {
            let tn = a.num(Num::Float(t));
            let at = a.mul(tn, xi);
            let di = self.shape_expr(a, i, 1, at);
            let dj = self.shape_expr(a, j, 1, at);
            let wn = a.num(Num::Float(w));
            terms.push(a.mul_all(&[wn, xi, di, dj]));
        }
        a.add_all(&terms)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cantilever_roots_and_tip_normalization() {
        let m = Shapes::new(Family::ClampedFree, Normalization::Tip, 3);
        assert!((m.beta[0] - 1.875_104_068_711_961_1).abs() < 1e-14);
        assert!((m.beta[1] - 4.694_091_132_974_174).abs() < 1e-12);
        for k in 0..3 {
            assert!((m.shape(k, 0, 1.0) - 1.0).abs() < 1e-14);
            assert!(m.shape(k, 0, 0.0).abs() < 1e-14 && m.shape(k, 1, 0.0).abs() < 1e-13);
            // Free end: no moment, no shear.
            assert!(m.shape(k, 2, 1.0).abs() < 1e-9 * m.beta[k].powi(2));
        }
        // Eigenfunctions: ∫Φ''² = β⁴ ∫Φ², and orthogonality.
        let i2 = m.integrate(|x| m.shape(0, 2, x).powi(2));
        let i0 = m.integrate(|x| m.shape(0, 0, x).powi(2));
        assert!((i2 - m.beta[0].powi(4) * i0).abs() < 1e-12 * i2);
        assert!(m.integrate(|x| m.shape(0, 0, x) * m.shape(1, 0, x)).abs() < 1e-13);
    }

    #[test]
    fn mass_normalization_and_polynomials() {
        let m = Shapes::new(Family::ClampedFree, Normalization::Mass, 2);
        assert!((m.integrate(|x| m.shape(1, 0, x).powi(2)) - 1.0).abs() < 1e-13);
        let p = Shapes::new(Family::Polynomial, Normalization::Tip, 2);
        assert_eq!(p.shape(1, 0, 0.5), 0.125);
        assert!((p.foreshortening(0, 0, 1.0) - 4.0 / 3.0).abs() < 1e-14);
    }

    #[test]
    fn expressions_match_numbers() {
        let m = Shapes::new(Family::ClampedFree, Normalization::Tip, 2);
        let mut a = ExprArena::default();
        let xi = a.float(0.37);
        for k in 0..2 {
            for d in 0..3 {
                let e = m.shape_expr(&mut a, k, d, xi);
                assert!((a.eval(e, &[]) - m.shape(k, d, 0.37)).abs() < 1e-12);
            }
            let c = m.foreshortening_expr(&mut a, k, 1, xi);
            assert!((a.eval(c, &[]) - m.foreshortening(k, 1, 0.37)).abs() < 1e-12);
        }
    }
}
