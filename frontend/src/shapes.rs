//! Assumed-mode shapes of a uniform Euler-Bernoulli beam on the dimensionless abscissa
//! `ξ = x/l ∈ [0, 1]`, their modal integrals (Gauss-Legendre quadrature, converged to
//! rounding), and the same shapes as expressions for evaluation at a parameter position.
//!
//! Families: the clamped-free eigenfunctions of the uniform cantilever
//! `Φ_k(ξ) = cosh β_k ξ − cos β_k ξ − σ_k (sinh β_k ξ − sin β_k ξ)`,
//! `σ_k = (cosh β_k + cos β_k)/(sinh β_k + sin β_k)`, `cos β_k cosh β_k = −1` (also with a
//! tip mass); the elastic eigenfunctions of the pinned-free and free-free beams (five
//! exponential and trigonometric terms of size 1, [`Shapes::terms`]); the polynomials
//! `Φ_k(ξ) = ξ^(k+1)` and polynomials of the user's. Each is scaled to unit tip deflection (`Φ_k(1) = 1`,
//! so the modal coordinate is the tip deflection) or to unit modal mass (`∫Φ_k² dξ = 1`).
//! The foreshortening functions are `C_ij(ξ) = ∫₀^ξ Φ_i' Φ_j' dξ`, so that
//! `B_ij(x) = ∫₀^x φ_i' φ_j' dx = C_ij(x/l)/l`.
//!
//! The clamped-free shapes are evaluated in a form without cancellation: with
//! `cosh βξ − σ sinh βξ = e^(−βξ) + (1 − σ) sinh βξ` and
//! `(1 − σ) sinh βξ = r (e^(β(ξ−1)) − e^(−β(1+ξ)))`, `r = (1 − σ) e^β / 2` computed from
//! `sin β − cos β − e^(−β)` (no difference of nearly equal numbers), every term is at most
//! about 1 in size, so a shape of mode 12 (β ≈ 36, cosh β ≈ 2e15) is as accurate as one of
//! mode 1. (`cosh − σ sinh` as written loses `ε cosh β`: 1e-6 at mode 8, percents from
//! mode 11 on.) The foreshortening integrals use panels narrow enough for the shapes'
//! oscillation (`β_i + β_j` radians per unit of `ξ`), 20 Gauss nodes each.

use crate::symbolic::{Expr, ExprArena, Func, Num};

/// A family of mode shapes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Family {
    /// Eigenfunctions of the uniform clamped-free beam.
    ClampedFree,
    /// `ξ^(k+1)`.
    Polynomial,
    /// Polynomials `Σ_j c_kj ξ^j` of the user's (`Shapes::coefficients`).
    Custom,
    /// Eigenfunctions of the uniform pinned-free beam (without the rigid rotation):
    /// `sin β ξ + (sin β / sinh β) sinh β ξ`, `tan β = tanh β`.
    PinnedFree,
    /// Elastic eigenfunctions of the uniform free-free beam (without the two rigid
    /// modes): `cosh β ξ + cos β ξ − σ (sinh β ξ + sin β ξ)`,
    /// `σ = (cosh β − cos β)/(sinh β − sin β)`, `cos β cosh β = 1`.
    FreeFree,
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
    /// The coefficients `c_kj` of `ξ^j` of each shape of the custom family.
    pub coefficients: Vec<Vec<f64>>,
    /// The tip mass ratio `μ = m_tip/(ρ l)` the clamped-free eigenfunctions are of (0:
    /// the bare cantilever).
    pub tip_mass_ratio: f64,
    /// For the pinned-free and free-free families, each shape as
    /// `A e^(β(ξ−1)) + B e^(−βξ) + C e^(−β(1+ξ)) + D cos βξ + E sin βξ`, coefficients of
    /// size about 1 (no cancellation).
    pub terms: Vec<[f64; 5]>,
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

/// A frequency equation's residual and its derivative at `β`.
type Residual = fn(f64) -> (f64, f64);

/// The first `n` nonzero roots of the pinned-free (`sin β − cos β tanh β = 0`, near
/// `(4k + 1) π / 4`) or free-free (`cos β − sech β = 0`, near `(2k + 1) π / 2`) frequency
/// equation, by Newton's method (both forms without overflow).
fn eigen_betas(family: Family, n: usize) -> Vec<f64> {
    use std::f64::consts::FRAC_PI_4;
    (1..=n)
        .map(|k| {
            let (mut b, f): (f64, Residual) = match family {
                Family::PinnedFree => ((4 * k + 1) as f64 * FRAC_PI_4, |b: f64| {
                    let t = b.tanh();
                    let sech2 = 1.0 - t * t;
                    (
                        b.sin() - b.cos() * t,
                        b.cos() + b.sin() * t - b.cos() * sech2,
                    )
                }),
                _ => ((4 * k + 2) as f64 * FRAC_PI_4, |b: f64| {
                    let sech = 1.0 / b.cosh();
                    (b.cos() - sech, -b.sin() + sech * b.tanh())
                }),
            };
            for _ in 0..100 {
                let (g, dg) = f(b);
                let step = g / dg;
                b -= step;
                if step.abs() < 1e-15 * b {
                    break;
                }
            }
            b
        })
        .collect()
}

/// The coefficients [`Shapes::terms`] of the pinned-free or free-free shape of root `b`.
fn exp_terms(family: Family, b: f64) -> [f64; 5] {
    let (e1, sb, cb) = ((-b).exp(), b.sin(), b.cos());
    match family {
        // sin βξ + (sin β / sinh β) sinh βξ, sinh βξ / sinh β = (e^(β(ξ−1)) − e^(−β(1+ξ))) / (1 − e^(−2β)).
        Family::PinnedFree => {
            let a = sb / (1.0 - e1 * e1);
            [a, 0.0, -a, 0.0, 1.0]
        }
        // cosh βξ − σ sinh βξ = r e^(β(ξ−1)) + (1 + σ)/2 e^(−βξ), r = (1 − σ) e^β / 2.
        _ => {
            let den = 1.0 - e1 * e1 - 2.0 * e1 * sb;
            let sigma = (1.0 + e1 * e1 - 2.0 * e1 * cb) / den;
            let r = (cb - sb - e1) / den;
            [r, 0.5 * (1.0 + sigma), 0.0, 1.0, -sigma]
        }
    }
}

/// The first `n` roots of `1 + cos β cosh β + μ β (cos β sinh β − sin β cosh β)`, as
/// `sech β + cos β + μ β (cos β tanh β − sin β)` (the same zeros, no overflow): each found
/// by a scan for a sign change (steps of 0.01) and bisection to rounding.
fn tip_mass_betas(mu: f64, n: usize) -> Vec<f64> {
    let g = |b: f64| 1.0 / b.cosh() + b.cos() + mu * b * (b.cos() * b.tanh() - b.sin());
    let mut out = Vec::with_capacity(n);
    let mut lo = 1e-3;
    while out.len() < n {
        let hi = lo + 0.01;
        if g(lo) * g(hi) <= 0.0 {
            let (mut a, mut c) = (lo, hi);
            for _ in 0..200 {
                let mid = 0.5 * (a + c);
                if mid == a || mid == c {
                    break;
                }
                if g(a) * g(mid) <= 0.0 {
                    c = mid;
                } else {
                    a = mid;
                }
            }
            out.push(0.5 * (a + c));
        }
        lo = hi;
    }
    out
}

/// Panels of the composite Gauss-Legendre rule of modal integrals over `ξ ∈ [0, 1]`.
pub const PANELS: usize = 16;
/// Nodes per panel of that rule.
pub const NODES: usize = 20;
/// Nodes per panel of the rule for `C_ij(ξ)` ([`Shapes::foreshortening`],
/// [`Shapes::foreshortening_expr`]).
pub const POINT_NODES: usize = NODES;

/// At most this many radians of the product `Φ_i' Φ_j'`'s oscillation in one panel of
/// the foreshortening rule (20 Gauss nodes integrate that to rounding).
const RADIANS_PER_PANEL: f64 = 4.0;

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
            coefficients: Vec::new(),
            tip_mass_ratio: 0.0,
            terms: Vec::new(),
        };
        if matches!(family, Family::PinnedFree | Family::FreeFree) {
            m.beta = eigen_betas(family, n);
            m.terms = m.beta.iter().map(|&b| exp_terms(family, b)).collect();
        }
        m.normalize();
        m
    }

    /// The `n` eigenfunctions of a uniform cantilever carrying a tip mass `μ ρ l` (no
    /// rotary inertia): the clamped-free form with `β_k` the roots of
    /// `1 + cos β cosh β + μ β (cos β sinh β − sin β cosh β) = 0` (the free end's zero
    /// moment keeps `σ_k` as without the mass). They are orthogonal with the tip mass:
    /// `∫Φ_iΦ_j + μ Φ_i(1)Φ_j(1) = 0` for `i ≠ j`.
    pub fn clamped_free_with_tip_mass(mu: f64, normalization: Normalization, n: usize) -> Shapes {
        let mut m = Shapes {
            family: Family::ClampedFree,
            normalization,
            beta: tip_mass_betas(mu, n),
            scale: vec![1.0; n],
            coefficients: Vec::new(),
            tip_mass_ratio: mu,
            terms: Vec::new(),
        };
        m.normalize();
        m
    }

    /// Shapes `Σ_j c_kj ξ^j`, one coefficient list per mode, scaled by `normalization`
    /// (the caller checks that they vanish with their slope at the root and are
    /// independent).
    pub fn custom(coefficients: Vec<Vec<f64>>, normalization: Normalization) -> Shapes {
        let n = coefficients.len();
        let mut m = Shapes {
            family: Family::Custom,
            normalization,
            beta: vec![0.0; n],
            scale: vec![1.0; n],
            coefficients,
            tip_mass_ratio: 0.0,
            terms: Vec::new(),
        };
        m.normalize();
        m
    }

    /// The shapes of `self` followed by those of `other` (same normalization): the modes
    /// of a beam bending in two planes. Polynomials become custom polynomials (the same
    /// functions) so that each shape keeps its own exponent.
    pub fn concat(&self, other: &Shapes) -> Shapes {
        let custom = |s: &Shapes| -> Shapes {
            if s.family != Family::Polynomial {
                return s.clone();
            }
            let coefficients = (0..s.len())
                .map(|k| {
                    let mut c = vec![0.0; k + 3];
                    c[k + 2] = 1.0;
                    c
                })
                .collect();
            Shapes::custom(coefficients, s.normalization)
        };
        let (a, b) = (custom(self), custom(other));
        let mut out = a.clone();
        out.beta.extend(&b.beta);
        out.scale.extend(&b.scale);
        out.terms.extend(b.terms.iter().copied());
        out.coefficients.extend(b.coefficients.iter().cloned());
        out
    }

    /// Sets the scale factors from the normalization.
    fn normalize(&mut self) {
        // `raw` is unscaled: the factors are computed first, then set.
        let scale: Vec<f64> = (0..self.len())
            .map(|k| match self.normalization {
                Normalization::Tip => 1.0 / self.raw(k, 0, 1.0),
                Normalization::Mass => 1.0 / self.integrate(|x| self.raw(k, 0, x).powi(2)).sqrt(),
            })
            .collect();
        self.scale = scale;
    }

    /// Number of shapes.
    pub fn len(&self) -> usize {
        self.scale.len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.scale.is_empty()
    }

    /// `σ_k` and `r_k = (1 − σ_k) e^(β_k) / 2` of a clamped-free shape, without
    /// cancellation (see the module's documentation).
    fn sigma_r(&self, k: usize) -> (f64, f64) {
        let b = self.beta[k];
        let (e1, sb, cb) = ((-b).exp(), b.sin(), b.cos());
        let den = 1.0 - e1 * e1 + 2.0 * e1 * sb;
        ((1.0 + e1 * e1 + 2.0 * e1 * cb) / den, (sb - cb - e1) / den)
    }

    /// The terms a clamped-free `Φ^(d)/β^d` is the sum of, at `ξ = x`:
    /// `±e^(−βξ)`, `r (e^(β(ξ−1)) ∓ e^(−β(1+ξ)))`, and the trigonometric pair.
    fn clamped_free_terms(&self, k: usize, d: u32, x: f64) -> [f64; 4] {
        let b = self.beta[k];
        let (sigma, r) = self.sigma_r(k);
        let bx = b * x;
        let (dec, grow, tail) = ((-bx).exp(), (bx - b).exp(), (-(b + bx)).exp());
        let (c, s) = (bx.cos(), bx.sin());
        let odd = d % 2 == 1;
        let hyp = if odd {
            r * (grow + tail)
        } else {
            r * (grow - tail)
        };
        let (t1, t2) = match d % 4 {
            0 => (-c, sigma * s),
            1 => (s, sigma * c),
            2 => (c, -sigma * s),
            _ => (-s, -sigma * c),
        };
        [if odd { -dec } else { dec }, hyp, t1, t2]
    }

    /// The unscaled shape `k` (0-based) or its `d`-th derivative in ξ.
    fn raw(&self, k: usize, d: u32, x: f64) -> f64 {
        match self.family {
            Family::ClampedFree => {
                let t = self.clamped_free_terms(k, d, x);
                (t[0] + t[1] + t[2] + t[3]) * self.beta[k].powi(d as i32)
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
            Family::Custom => self.custom_terms(k, d, x).sum(),
            Family::PinnedFree | Family::FreeFree => self.exp_shape_terms(k, d, x).iter().sum(),
        }
    }

    /// The five terms of a pinned-free or free-free shape's `d`-th derivative in ξ
    /// ([`Shapes::terms`]), unscaled.
    fn exp_shape_terms(&self, k: usize, d: u32, x: f64) -> [f64; 5] {
        let b = self.beta[k];
        let [a, bb, c, dc, es] = self.terms[k];
        let bd = b.powi(d as i32);
        let alt = if d.is_multiple_of(2) { bd } else { -bd };
        let (s, co) = (b * x).sin_cos();
        // cos^(d) and sin^(d) of βξ over β^d.
        let (cd, sd) = match d % 4 {
            0 => (co, s),
            1 => (-s, co),
            2 => (-co, -s),
            _ => (s, -co),
        };
        [
            a * (b * (x - 1.0)).exp() * bd,
            bb * (-b * x).exp() * alt,
            c * (-b * (1.0 + x)).exp() * alt,
            dc * cd * bd,
            es * sd * bd,
        ]
    }

    /// The terms `c_kj (j!/(j−d)!) ξ^(j−d)` of the `d`-th derivative of a custom shape.
    fn custom_terms(&self, k: usize, d: u32, x: f64) -> impl Iterator<Item = f64> + '_ {
        let d = d as usize;
        self.coefficients[k]
            .iter()
            .enumerate()
            .skip(d)
            .map(move |(j, &c)| {
                let fall: f64 = (j + 1 - d..=j).map(|i| i as f64).product();
                c * fall * x.powi((j - d) as i32)
            })
    }

    /// `Φ_k^(d)(ξ)`, scaled.
    pub fn shape(&self, k: usize, d: u32, x: f64) -> f64 {
        self.scale[k] * self.raw(k, d, x)
    }

    /// The size of `Φ_k^(d)(ξ)` as [`Shapes::shape`] computes it: the sum of the
    /// magnitudes of the terms it adds (scaled), whose rounding errors are a few ε each;
    /// the value itself for a polynomial (a product, no cancellation).
    pub fn shape_size(&self, k: usize, d: u32, x: f64) -> f64 {
        match self.family {
            Family::ClampedFree => {
                let t = self.clamped_free_terms(k, d, x);
                let sum: f64 = t.iter().map(|v| v.abs()).sum();
                (self.scale[k] * sum * self.beta[k].powi(d as i32)).abs()
            }
            Family::Polynomial => self.shape(k, d, x).abs(),
            Family::Custom => {
                (self.scale[k] * self.custom_terms(k, d, x).map(f64::abs).sum::<f64>()).abs()
            }
            Family::PinnedFree | Family::FreeFree => {
                let t = self.exp_shape_terms(k, d, x);
                (self.scale[k] * t.iter().map(|v| v.abs()).sum::<f64>()).abs()
            }
        }
    }

    /// The panels of the foreshortening rule between shapes `i` and `j` over `[0, x]`:
    /// at most [`RADIANS_PER_PANEL`] of their product's oscillation each.
    fn fore_panels(&self, i: usize, j: usize, x: f64) -> usize {
        let rate = match self.family {
            Family::ClampedFree | Family::PinnedFree | Family::FreeFree => {
                self.beta[i] + self.beta[j]
            }
            Family::Polynomial | Family::Custom => 0.0,
        };
        ((rate * x.abs() / RADIANS_PER_PANEL).ceil() as usize).max(1)
    }

    /// `C_ij(ξ) = ∫₀^ξ Φ_i' Φ_j'`, by a composite Gauss rule fine enough for the shapes'
    /// oscillation (converged to rounding for every mode).
    pub fn foreshortening(&self, i: usize, j: usize, x: f64) -> f64 {
        let panels = self.fore_panels(i, j, x);
        let h = x / panels as f64;
        let mut sum = 0.0;
        for p in 0..panels {
            for &(t, w) in nodes(POINT_NODES) {
                let u = (p as f64 + t) * h;
                sum += w * h * self.shape(i, 1, u) * self.shape(j, 1, u);
            }
        }
        sum
    }

    /// The index of the pair `(i, j)`, `i ≤ j`, in the rows of
    /// [`Shapes::foreshortening_table`].
    pub fn pair_index(&self, i: usize, j: usize) -> usize {
        let (i, j) = (i.min(j), i.max(j));
        // Rows 0..i hold n, n − 1, …, n − i + 1 pairs.
        i * self.len() - i * i.saturating_sub(1) / 2 + (j - i)
    }

    /// `C_ij` at every point of `xs` (increasing, in `[0, 1]`), for every pair `i ≤ j`
    /// (in the order `(0,0), (0,1), …, (1,1), …`): accumulated interval by interval, each
    /// interval by the panels of [`Shapes::foreshortening`], so a table of `m` points costs
    /// `m` short integrals instead of `m` integrals from 0.
    pub fn foreshortening_table(&self, xs: &[f64]) -> Vec<Vec<f64>> {
        self.fore_table_with(xs, |k, u| self.shape(k, 1, u))
    }

    /// [`Shapes::foreshortening_table`] of the sizes: `∫₀^ξ S_i' S_j'` with the sizes
    /// [`Shapes::shape_size`] of the slopes, a bound of the rounding of `C_ij(ξ)` (up to a
    /// few ε).
    pub fn foreshortening_size_table(&self, xs: &[f64]) -> Vec<Vec<f64>> {
        self.fore_table_with(xs, |k, u| self.shape_size(k, 1, u))
    }

    fn fore_table_with(&self, xs: &[f64], slope: impl Fn(usize, f64) -> f64) -> Vec<Vec<f64>> {
        let n = self.len();
        let pairs: Vec<(usize, usize)> = (0..n).flat_map(|i| (i..n).map(move |j| (i, j))).collect();
        let mut acc = vec![0.0; pairs.len()];
        let mut out = Vec::with_capacity(xs.len());
        let mut slopes = vec![0.0; n];
        let mut last = 0.0;
        for &x in xs {
            let (a, b) = (last, x);
            let panels = (0..n)
                .map(|i| self.fore_panels(i, i, b - a))
                .max()
                .unwrap_or(1);
            let h = (b - a) / panels as f64;
            for p in 0..panels {
                for &(t, w) in nodes(POINT_NODES) {
                    let u = a + (p as f64 + t) * h;
                    for (k, s) in slopes.iter_mut().enumerate() {
                        *s = slope(k, u);
                    }
                    for (c, &(i, j)) in acc.iter_mut().zip(&pairs) {
                        *c += w * h * slopes[i] * slopes[j];
                    }
                }
            }
            out.push(acc.clone());
            last = x;
        }
        out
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
                // The terms of [`Shapes::clamped_free_terms`], as expressions.
                let b = self.beta[k];
                let (sigma, r) = self.sigma_r(k);
                let bn = a.num(Num::Float(b));
                let bx = a.mul(bn, xi);
                let nbx = a.neg(bx);
                let dec = a.func(Func::Exp, nbx);
                let bm = a.num(Num::Float(-b));
                let gx = a.add(bx, bm);
                let grow = a.func(Func::Exp, gx);
                let tx = a.sub(bm, bx);
                let tail = a.func(Func::Exp, tx);
                let c = a.cos(bx);
                let sn = a.sin(bx);
                let rn = a.num(Num::Float(r));
                let sg = a.num(Num::Float(sigma));
                let odd = d % 2 == 1;
                let pair = if odd {
                    a.add(grow, tail)
                } else {
                    a.sub(grow, tail)
                };
                let hyp = a.mul(rn, pair);
                let first = if odd { a.neg(dec) } else { dec };
                let (t1, t2) = match d % 4 {
                    0 => (a.neg(c), a.mul(sg, sn)),
                    1 => (sn, a.mul(sg, c)),
                    2 => {
                        let m = a.mul(sg, sn);
                        (c, a.neg(m))
                    }
                    _ => {
                        let m = a.mul(sg, c);
                        (a.neg(sn), a.neg(m))
                    }
                };
                let v = a.add_all(&[first, hyp, t1, t2]);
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
            Family::PinnedFree | Family::FreeFree => {
                // The terms of [`Shapes::exp_shape_terms`], as expressions.
                let b = self.beta[k];
                let [ca, cb, cc, cd, ce] = self.terms[k];
                let bd = b.powi(d as i32);
                let alt = if d.is_multiple_of(2) { bd } else { -bd };
                let bn = a.num(Num::Float(b));
                let bx = a.mul(bn, xi);
                let nbx = a.neg(bx);
                let bm = a.num(Num::Float(-b));
                let gx = a.add(bx, bm);
                let grow = a.func(Func::Exp, gx);
                let dec = a.func(Func::Exp, nbx);
                let tx = a.sub(bm, bx);
                let tail = a.func(Func::Exp, tx);
                let (c, sn) = (a.cos(bx), a.sin(bx));
                let (nc, ns) = (a.neg(c), a.neg(sn));
                let (cosd, sind) = match d % 4 {
                    0 => (c, sn),
                    1 => (ns, c),
                    2 => (nc, ns),
                    _ => (sn, nc),
                };
                let mut parts = Vec::new();
                for (coef, e) in [
                    (ca * bd, grow),
                    (cb * alt, dec),
                    (cc * alt, tail),
                    (cd * bd, cosd),
                    (ce * bd, sind),
                ] {
                    if coef != 0.0 {
                        let cn = a.num(Num::Float(coef));
                        parts.push(a.mul(cn, e));
                    }
                }
                a.add_all(&parts)
            }
            Family::Custom => {
                let d = d as usize;
                let mut terms = Vec::new();
                for (j, &c) in self.coefficients[k].iter().enumerate().skip(d) {
                    if c == 0.0 {
                        continue;
                    }
                    let fall: f64 = (j + 1 - d..=j).map(|i| i as f64).product();
                    let cn = a.num(Num::Float(c * fall));
                    let xp = a.pow(xi, (j - d) as i32);
                    terms.push(a.mul(cn, xp));
                }
                a.add_all(&terms)
            }
        };
        a.mul(scale, raw)
    }

    /// `C_ij(ξ)` as an expression of `xi ∈ [0, 1]`, by the composite Gauss rule of
    /// [`Shapes::foreshortening`] over `[0, xi]` with the panels it needs at `xi = 1`
    /// (converged to rounding for every mode).
    pub fn foreshortening_expr(&self, a: &mut ExprArena, i: usize, j: usize, xi: Expr) -> Expr {
        let panels = self.fore_panels(i, j, 1.0);
        let mut terms = Vec::new();
        for p in 0..panels {
            for &(t, w) in nodes(POINT_NODES) {
                let tn = a.num(Num::Float((p as f64 + t) / panels as f64));
                let at = a.mul(tn, xi);
                let di = self.shape_expr(a, i, 1, at);
                let dj = self.shape_expr(a, j, 1, at);
                let wn = a.num(Num::Float(w / panels as f64));
                terms.push(a.mul_all(&[wn, xi, di, dj]));
            }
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

    /// Twelve clamped-free modes, each against the eigenfunctions' closed forms: with
    /// `Φ(1) = 1`, `∫Φ_k² = 1/4`, `∫Φ_i Φ_j = 0`, `∫Φ_i''Φ_j'' = δ_ij β⁴/4`, the clamped and
    /// free ends' conditions, and the foreshortening integrals against a rule four times
    /// as fine. (`cosh − σ sinh` as written missed these by percents at mode 12.)
    /// The pinned-free and free-free eigenfunctions, twelve modes each: their roots (the
    /// tabulated first two), their boundary conditions, orthogonality with each other and
    /// with the rigid motions the family leaves out (`ξ` for pinned-free, `1` and `ξ` for
    /// free-free), `∫Φ''² = β⁴ ∫Φ²`, and their expressions equal to their numbers.
    #[test]
    fn pinned_free_and_free_free_modes_are_the_eigenfunctions() {
        for (family, roots) in [
            (
                Family::PinnedFree,
                [3.926_602_312_047_919, 7.068_582_745_628_732],
            ),
            (
                Family::FreeFree,
                [4.730_040_744_862_704, 7.853_204_624_095_838],
            ),
        ] {
            let m = Shapes::new(family, Normalization::Mass, 12);
            for (k, r) in roots.iter().enumerate() {
                assert!(
                    (m.beta[k] - r).abs() < 1e-12,
                    "{family:?} β{k} {} vs {r}",
                    m.beta[k]
                );
            }
            for i in 0..12 {
                let b = m.beta[i];
                // Conditions, relative to the size of the derivative (β^d).
                let at = |d: u32, x: f64| m.shape(i, d, x) / b.powi(d as i32);
                let zero: &[(u32, f64)] = match family {
                    Family::PinnedFree => &[(0, 0.0), (2, 0.0), (2, 1.0), (3, 1.0)],
                    _ => &[(2, 0.0), (3, 0.0), (2, 1.0), (3, 1.0)],
                };
                for &(d, x) in zero {
                    assert!(
                        at(d, x).abs() < 1e-12,
                        "{family:?} mode {i}: Φ^({d})({x}) = {:e}",
                        at(d, x)
                    );
                }
                let rigid = m.integrate(|x| x * m.shape(i, 0, x));
                assert!(rigid.abs() < 1e-13, "{family:?} mode {i}: ∫ξΦ = {rigid:e}");
                if family == Family::FreeFree {
                    let mean = m.integrate(|x| m.shape(i, 0, x));
                    assert!(mean.abs() < 1e-13, "mode {i}: ∫Φ = {mean:e}");
                }
                for j in 0..12 {
                    let mass = m.integrate(|x| m.shape(i, 0, x) * m.shape(j, 0, x));
                    let stiff = m.integrate(|x| m.shape(i, 2, x) * m.shape(j, 2, x));
                    let want_m = if i == j { 1.0 } else { 0.0 };
                    let scale = (m.beta[i] * m.beta[j]).powi(2);
                    assert!(
                        (mass - want_m).abs() < 1e-12,
                        "{family:?} ∫Φ{i}Φ{j} = {mass:e}"
                    );
                    assert!(
                        (stiff - want_m * b.powi(4)).abs() < 1e-11 * scale,
                        "{family:?} ∫Φ{i}''Φ{j}'' = {stiff:e}"
                    );
                }
            }
            let mut a = ExprArena::new();
            let xi = a.float(0.37);
            for k in [0, 5, 11] {
                for d in 0..3 {
                    let e = m.shape_expr(&mut a, k, d, xi);
                    let v = a.eval(e, &[]);
                    let want = m.shape(k, d, 0.37);
                    assert!((v - want).abs() < 1e-12 * want.abs().max(m.beta[k].powi(d as i32)));
                }
            }
        }
    }

    #[test]
    fn twelve_clamped_free_modes_are_accurate_to_rounding() {
        let m = Shapes::new(Family::ClampedFree, Normalization::Tip, 12);
        let fine = |f: &dyn Fn(f64) -> f64| -> f64 {
            let g = gauss_legendre(NODES);
            let panels = 200;
            let h = 1.0 / panels as f64;
            (0..panels)
                .flat_map(|p| g.iter().map(move |&(t, w)| ((p as f64 + t) * h, w * h)))
                .map(|(x, w)| w * f(x))
                .sum()
        };
        for i in 0..12 {
            let b = m.beta[i];
            assert!((m.shape(i, 0, 1.0) - 1.0).abs() < 1e-14, "tip {i}");
            assert!(m.shape(i, 0, 0.0).abs() < 1e-13 && m.shape(i, 1, 0.0).abs() < 1e-13 * b);
            for d in [2, 3] {
                let end = m.shape(i, d, 1.0) / b.powi(d as i32);
                assert!(end.abs() < 1e-12, "mode {i} Φ^({d})(1)/β^{d} = {end:e}");
            }
            for j in 0..12 {
                let mass = m.integrate(|x| m.shape(i, 0, x) * m.shape(j, 0, x));
                let stiff = m.integrate(|x| m.shape(i, 2, x) * m.shape(j, 2, x));
                let (want_m, want_k) = if i == j {
                    (0.25, b.powi(4) / 4.0)
                } else {
                    (0.0, 0.0)
                };
                let scale = 0.25 * (m.beta[i] * m.beta[j]).powi(2);
                assert!((mass - want_m).abs() < 1e-13, "∫Φ{i}Φ{j} = {mass:e}");
                assert!(
                    (stiff - want_k).abs() < 1e-12 * scale,
                    "∫Φ{i}''Φ{j}'' = {stiff:e}"
                );
                if j >= i {
                    let c = m.foreshortening(i, j, 1.0);
                    let want = fine(&|x| m.shape(i, 1, x) * m.shape(j, 1, x));
                    assert!(
                        (c - want).abs() < 1e-12 * want.abs().max(1.0),
                        "C{i}{j}(1) {c} vs {want}"
                    );
                }
            }
        }
        // The table accumulated along points equals the integrals from 0.
        let xs = [0.1, 0.35, 0.6, 1.0];
        let table = m.foreshortening_table(&xs);
        for (row, &x) in table.iter().zip(&xs) {
            for (i, j) in [(0, 0), (3, 7), (11, 11), (5, 11)] {
                let c = m.foreshortening(i, j, x);
                let t = row[m.pair_index(i, j)];
                assert!(
                    (t - c).abs() < 1e-11 * c.abs().max(1.0),
                    "C{i}{j}({x}): {t} vs {c}"
                );
            }
        }
        // The expressions evaluate to the numbers, for the highest modes too.
        let mut a = ExprArena::default();
        let xi = a.float(0.83);
        for k in [0, 6, 11] {
            for d in 0..4 {
                let e = m.shape_expr(&mut a, k, d, xi);
                let want = m.shape(k, d, 0.83);
                assert!(
                    (a.eval(e, &[]) - want).abs()
                        < 1e-12 * want.abs().max(m.beta[k].powi(d as i32))
                );
            }
        }
        let c = m.foreshortening_expr(&mut a, 11, 11, xi);
        let want = m.foreshortening(11, 11, 0.83);
        assert!(
            (a.eval(c, &[]) - want).abs() < 1e-10 * want,
            "{} vs {want}",
            a.eval(c, &[])
        );
    }
}
