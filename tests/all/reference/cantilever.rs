//! Clamped-free mode shapes for the oracles (written here, not taken from the shapes
//! code the generator uses).

/// The k-th root (k = 1, 2, ...) of `1 + cos b cosh b = 0`: bisection of
/// `g(b) = cos b + 1/cosh b` (same roots, no overflow) on `[(k-1) pi, k pi]`, where `g`
/// changes sign once, then two Newton steps.
pub fn cantilever_root(k: usize) -> f64 {
    let g = |b: f64| b.cos() + 1.0 / b.cosh();
    let dg = |b: f64| -b.sin() - b.sinh() / (b.cosh() * b.cosh());
    let pi = std::f64::consts::PI;
    let (mut lo, mut hi) = ((k - 1) as f64 * pi, k as f64 * pi);
    let glo = g(lo);
    assert!(
        glo * g(hi) < 0.0,
        "no sign change of the frequency equation"
    );
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if mid <= lo || mid >= hi {
            break;
        }
        if g(mid) * glo > 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let mut b = 0.5 * (lo + hi);
    for _ in 0..2 {
        b -= g(b) / dg(b);
    }
    b
}

/// One clamped-free shape `phi(x) = c Phi(x/l)`,
/// `Phi(xi) = cosh z - cos z - sigma (sinh z - sin z)`, `z = b xi`, with `c = 1/Phi(1)`
/// (tip normalization). Evaluated as
/// `Phi = a e^(z-b) + h e^(-z) - cos z + sigma sin z` with `a = (1 - sigma) e^b / 2`,
/// `h = (1 + sigma) / 2`, and `1 - sigma = (sin b - cos b - e^-b)/(sinh b + sin b)`, so no
/// large terms cancel.
#[derive(Clone, Copy, Debug)]
pub struct Shape {
    /// Eigenvalue `b_k`.
    pub b: f64,
    /// `sigma_k = (cosh b + cos b)/(sinh b + sin b)`.
    pub sigma: f64,
    a: f64,
    h: f64,
    /// Normalization factor `c = 1/Phi(1)`.
    pub c: f64,
    /// Beam length.
    l: f64,
}

#[allow(
    dead_code,
    reason = "reference oracle: not every helper is used by every test"
)]
impl Shape {
    /// Mode `k` (1-based) of a beam of length `l`.
    pub fn new(k: usize, l: f64) -> Shape {
        let b = cantilever_root(k);
        let sigma = (b.cosh() + b.cos()) / (b.sinh() + b.sin());
        let eb = (-b).exp();
        let a = (b.sin() - b.cos() - eb) / (1.0 - eb * eb + 2.0 * eb * b.sin());
        let h = 0.5 * (1.0 + sigma);
        let mut s = Shape {
            b,
            sigma,
            a,
            h,
            c: 1.0,
            l,
        };
        s.c = 1.0 / s.raw(1.0)[0];
        s
    }

    /// `[Phi, dPhi/dxi, d2Phi/dxi2]` (not normalized), stable form.
    pub fn raw(&self, xi: f64) -> [f64; 3] {
        let z = self.b * xi;
        let ep = self.a * (z - self.b).exp();
        let em = self.h * (-z).exp();
        let (s, c) = z.sin_cos();
        [
            ep + em - c + self.sigma * s,
            self.b * (ep - em + s + self.sigma * c),
            self.b * self.b * (ep + em + c - self.sigma * s),
        ]
    }

    /// `[Phi, dPhi/dxi, d2Phi/dxi2]` (not normalized), direct hyperbolic form.
    pub fn raw_direct(&self, xi: f64) -> [f64; 3] {
        let z = self.b * xi;
        let (s, c) = z.sin_cos();
        let (sh, ch) = (z.sinh(), z.cosh());
        [
            ch - c - self.sigma * (sh - s),
            self.b * (sh + s - self.sigma * (ch - c)),
            self.b * self.b * (ch + c - self.sigma * (sh + s)),
        ]
    }

    /// `phi(x)`.
    pub fn phi(&self, x: f64) -> f64 {
        self.c * self.raw(x / self.l)[0]
    }
    /// `phi'(x) = c Phi'(x/l) / l`.
    pub fn dphi(&self, x: f64) -> f64 {
        self.c * self.raw(x / self.l)[1] / self.l
    }
    /// `phi''(x) = c Phi''(x/l) / l^2`.
    pub fn ddphi(&self, x: f64) -> f64 {
        self.c * self.raw(x / self.l)[2] / (self.l * self.l)
    }
}

/// Modes per beam plane in the oracles that use [`Station`].
pub const MODES: usize = 2;

/// What the kinematics need at one abscissa: `x`, `phi_i(x)`, `phi_i'(x)`, `B_ij(x)` of
/// the two shapes of a plane.
#[derive(Clone, Copy, Debug)]
pub struct Station {
    pub x: f64,
    pub phi: [f64; MODES],
    pub dphi: [f64; MODES],
    pub b: [[f64; MODES]; MODES],
}

/// A quadrature node of a beam: its station and its mass element `rho * w`.
#[derive(Clone, Copy)]
pub struct Node {
    pub st: Station,
    pub dm: f64,
}

/// The station of `shapes` at `x`, with `B_ij(x)` by `panels_b` panels of the
/// Gauss-Legendre rule `base` over `[0, x]`.
pub fn station(shapes: &[Shape; MODES], x: f64, panels_b: usize, base: &[(f64, f64)]) -> Station {
    let mut b = [[0.0; MODES]; MODES];
    for &(xi, w) in &super::quadrature::composite_rule(0.0, x, panels_b, base) {
        let d = [shapes[0].dphi(xi), shapes[1].dphi(xi)];
        for i in 0..MODES {
            for j in 0..MODES {
                b[i][j] += w * d[i] * d[j];
            }
        }
    }
    Station {
        x,
        phi: [shapes[0].phi(x), shapes[1].phi(x)],
        dphi: [shapes[0].dphi(x), shapes[1].dphi(x)],
        b,
    }
}

/// The nodes of a beam of length `l` and mass per length `rho`: `panels` panels of `base`.
pub fn nodes(
    shapes: &[Shape; MODES],
    l: f64,
    rho: f64,
    panels: usize,
    panels_b: usize,
    base: &[(f64, f64)],
) -> Vec<Node> {
    super::quadrature::composite_rule(0.0, l, panels, base)
        .iter()
        .map(|&(x, w)| Node {
            st: station(shapes, x, panels_b, base),
            dm: rho * w,
        })
        .collect()
}
