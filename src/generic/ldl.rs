//! `M x = b` for a symmetric positive definite `M` (row-major slice) by the
//! square-root-free Cholesky factorization `M = L D Lᵀ`, in buffers allocated once. It is
//! the algorithm of the generated code's `linalg::solve_spd`, on run-time sizes.

/// Work space of the factorization for one size.
pub struct Ldl {
    n: usize,
    /// `L[i][k]` for `k < i` (row-major, `n × n`).
    l: Vec<f64>,
    /// `L[i][k] D[k]`, kept to save products.
    ld: Vec<f64>,
    inv_d: Vec<f64>,
    y: Vec<f64>,
}

impl Ldl {
    /// Buffers for `n × n` systems.
    pub fn new(n: usize) -> Ldl {
        Ldl {
            n,
            l: vec![0.0; n * n],
            ld: vec![0.0; n * n],
            inv_d: vec![0.0; n],
            y: vec![0.0; n],
        }
    }

    /// Solves `m x = b`; `x` is all NaN if `m` is not positive definite.
    pub fn solve(&mut self, m: &[f64], b: &[f64], x: &mut [f64]) {
        let n = self.n;
        assert!(m.len() == n * n && b.len() == n && x.len() == n);
        for j in 0..n {
            let row = j * n;
            let d = m[row + j] - dot(&self.l[row..row + j], &self.ld[row..row + j]);
            if d.is_nan() || d <= 0.0 || d.is_infinite() {
                x.fill(f64::NAN);
                return;
            }
            let inv = 1.0 / d;
            self.inv_d[j] = inv;
            for i in j + 1..n {
                let s = m[i * n + j] - dot(&self.ld[i * n..i * n + j], &self.l[row..row + j]);
                self.ld[i * n + j] = s;
                self.l[i * n + j] = s * inv;
            }
        }
        // L y = b, then D Lᵀ x = y (rows of L, so the inner loops run over contiguous memory).
        for (i, bi) in b.iter().enumerate() {
            self.y[i] = bi - dot(&self.l[i * n..i * n + i], &self.y[..i]);
        }
        for ((xi, yi), di) in x.iter_mut().zip(&self.y).zip(&self.inv_d) {
            *xi = yi * di;
        }
        for k in (1..n).rev() {
            let xk = x[k];
            for (xi, lki) in x[..k].iter_mut().zip(&self.l[k * n..k * n + k]) {
                *xi -= lki * xk;
            }
        }
    }
}

/// `a · b` with four partial sums (independent chains pipeline better than one).
#[inline]
fn dot(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len().min(b.len());
    let (a, b) = (&a[..n], &b[..n]);
    let mut acc = [0.0; 4];
    let (ac, bc) = (a.chunks_exact(4), b.chunks_exact(4));
    let (ar, br) = (ac.remainder(), bc.remainder());
    for (x, y) in ac.zip(bc) {
        for k in 0..4 {
            acc[k] += x[k] * y[k];
        }
    }
    let mut s = (acc[0] + acc[1]) + (acc[2] + acc[3]);
    for (x, y) in ar.iter().zip(br) {
        s += x * y;
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn solves_and_refuses_indefinite() {
        let m = [4.0, 2.0, 0.6, 2.0, 5.0, 1.0, 0.6, 1.0, 3.0];
        let want = [1.0, -2.0, 0.5];
        let b: Vec<f64> = (0..3)
            .map(|i| (0..3).map(|j| m[i * 3 + j] * want[j]).sum())
            .collect();
        let mut x = [0.0; 3];
        Ldl::new(3).solve(&m, &b, &mut x);
        for i in 0..3 {
            assert!((x[i] - want[i]).abs() < 1e-14, "{x:?}");
        }
        let mut y = [0.0; 2];
        Ldl::new(2).solve(&[1.0, 2.0, 2.0, 1.0], &[1.0, 1.0], &mut y);
        assert!(y.iter().all(|v| v.is_nan()));
    }
}
