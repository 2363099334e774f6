//! Fixed-size dense linear algebra for the emitted code: allocation-free, with loops over
//! const-generic sizes that the compiler unrolls for small models.

/// Solves `M x = b` for a symmetric positive definite `M` by the square-root-free
/// Cholesky factorization `M = L D Lᵀ` (unit lower `L`, diagonal `D > 0`: one division
/// per column and no square roots). Returns NaNs if `M` is not positive definite.
#[allow(
    clippy::needless_range_loop,
    reason = "index loops mirror the factorization formulas"
)]
pub fn solve_spd<const N: usize>(m: &[[f64; N]; N], b: &[f64; N]) -> [f64; N] {
    // l[i][k] for k < i holds L; ld[i][k] = L[i][k] * D[k] is kept to save products.
    let mut l = [[0.0; N]; N];
    let mut ld = [[0.0; N]; N];
    let mut inv_d = [0.0; N];
    for j in 0..N {
        let mut d = m[j][j];
        for k in 0..j {
            d -= l[j][k] * ld[j][k];
        }
        if d.is_nan() || d <= 0.0 || d.is_infinite() {
            return [f64::NAN; N];
        }
        inv_d[j] = 1.0 / d;
        for i in j + 1..N {
            let mut s = m[i][j];
            for k in 0..j {
                s -= ld[i][k] * l[j][k];
            }
            ld[i][j] = s;
            l[i][j] = s * inv_d[j];
        }
    }
    let mut y = [0.0; N];
    for i in 0..N {
        let mut s = b[i];
        for k in 0..i {
            s -= l[i][k] * y[k];
        }
        y[i] = s;
    }
    let mut x = [0.0; N];
    for i in (0..N).rev() {
        let mut s = y[i] * inv_d[i];
        for k in i + 1..N {
            s -= l[k][i] * x[k];
        }
        x[i] = s;
    }
    x
}

/// Solves `a x = b` by Gaussian elimination with partial pivoting (a small, general
/// matrix: the Jacobian of a model's configuration constraints); NaN where `a` is
/// singular.
pub fn solve_lu<const N: usize>(mut a: [[f64; N]; N], mut b: [f64; N]) -> [f64; N] {
    for p in 0..N {
        let piv = (p..N)
            .max_by(|&i, &j| a[i][p].abs().total_cmp(&a[j][p].abs()))
            .unwrap_or(p);
        if a[piv][p] == 0.0 {
            return [f64::NAN; N];
        }
        a.swap(p, piv);
        b.swap(p, piv);
        let pivot_row = a[p];
        for r in p + 1..N {
            let f = a[r][p] / pivot_row[p];
            for (x, y) in a[r][p..].iter_mut().zip(&pivot_row[p..]) {
                *x -= f * y;
            }
            b[r] -= f * b[p];
        }
    }
    let mut x = [0.0; N];
    for i in (0..N).rev() {
        let s: f64 = (i + 1..N).map(|k| a[i][k] * x[k]).sum();
        x[i] = (b[i] - s) / a[i][i];
    }
    x
}

/// Newton's iterations on configuration constraints `φ(q) = 0` for the coordinates
/// `dependent` (at most 100, until `max |φ| ≤ 1e-13 max(1, max |q|)`), each step halved
/// while it does not reduce `|φ|` (so that a start away from the loop's assembly still
/// finds one): the run time's assembly of a closed loop. Where they do not converge the
/// dependent coordinates are NaN, so that what uses them says the state is not finite.
pub fn assemble<const NQ: usize, const N: usize>(
    q: &mut [f64; NQ],
    dependent: &[usize; N],
    mut phi: impl FnMut(&[f64; NQ]) -> ([f64; N], [[f64; N]; N]),
) {
    if N == 0 {
        return;
    }
    let scale = q.iter().fold(1.0f64, |s, x| s.max(x.abs()));
    let norm = |f: &[f64; N]| f.iter().map(|x| x * x).sum::<f64>();
    let (mut f, mut j) = phi(q);
    for _ in 0..100 {
        if f.iter().all(|x| x.abs() <= 1e-13 * scale) {
            return;
        }
        let dx = solve_lu(j, f);
        let start = *q;
        let mut step = 1.0;
        loop {
            for (k, &c) in dependent.iter().enumerate() {
                q[c] = start[c] - step * dx[k];
            }
            let (f2, j2) = phi(q);
            if norm(&f2) < norm(&f) || step < 1e-6 {
                (f, j) = (f2, j2);
                break;
            }
            step /= 2.0;
        }
    }
    let (f, _) = phi(q);
    if !f.iter().all(|x| x.abs() <= 1e-9 * scale) {
        for &c in dependent {
            q[c] = f64::NAN;
        }
    }
}

/// The Jacobians `(∂r/∂q, ∂r/∂q̇)` of a residual `r(q, q̇)` by central differences, with
/// the step `1e-6 max(|x|, 1)` in each coordinate and rate (truncation and rounding then
/// err by about 1e-8 relative for smooth equations): what the generated `linearization`
/// of a model with `jacobians: numerical` computes from its `dynamics`.
pub fn central_jacobians<const NQ: usize, const NU: usize>(
    q: &[f64; NQ],
    qd: &[f64; NU],
    mut residual: impl FnMut(&[f64; NQ], &[f64; NU]) -> [f64; NU],
) -> ([[f64; NQ]; NU], [[f64; NU]; NU]) {
    let mut k = [[0.0; NQ]; NU];
    let mut c = [[0.0; NU]; NU];
    for col in 0..NQ {
        let h = 1e-6 * q[col].abs().max(1.0);
        let mut qp = *q;
        qp[col] = q[col] + h;
        let rp = residual(&qp, qd);
        qp[col] = q[col] - h;
        let rm = residual(&qp, qd);
        for row in 0..NU {
            k[row][col] = (rp[row] - rm[row]) / (2.0 * h);
        }
    }
    for col in 0..NU {
        let h = 1e-6 * qd[col].abs().max(1.0);
        let mut qdp = *qd;
        qdp[col] = qd[col] + h;
        let rp = residual(q, &qdp);
        qdp[col] = qd[col] - h;
        let rm = residual(q, &qdp);
        for row in 0..NU {
            c[row][col] = (rp[row] - rm[row]) / (2.0 * h);
        }
    }
    (k, c)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// r = (q0² qd1, sin(q1) + 3 qd0): the Jacobians by hand.
    #[test]
    fn central_jacobians_of_a_known_residual() {
        let (q, qd) = ([0.7, -1.3], [2.0, 0.4]);
        let (k, c) = central_jacobians(&q, &qd, |q, qd| {
            [q[0] * q[0] * qd[1], q[1].sin() + 3.0 * qd[0]]
        });
        let want_k = [[2.0 * q[0] * qd[1], 0.0], [0.0, q[1].cos()]];
        let want_c = [[0.0, q[0] * q[0]], [3.0, 0.0]];
        for i in 0..2 {
            for j in 0..2 {
                assert!((k[i][j] - want_k[i][j]).abs() < 1e-9, "K {i}{j}: {k:?}");
                assert!((c[i][j] - want_c[i][j]).abs() < 1e-9, "C {i}{j}: {c:?}");
            }
        }
    }

    #[test]
    fn solve_lu_pivots_and_solves() {
        // A zero first pivot needs the row exchange.
        let a = [[0.0, 2.0, 1.0], [1.0, 1.0, 0.0], [3.0, 0.0, 1.0]];
        let x = [1.0, -2.0, 0.5];
        let b: [f64; 3] = std::array::from_fn(|i| (0..3).map(|j| a[i][j] * x[j]).sum());
        let got = solve_lu(a, b);
        for i in 0..3 {
            assert!((got[i] - x[i]).abs() < 1e-14, "{got:?}");
        }
        assert!(solve_lu([[1.0, 2.0], [2.0, 4.0]], [1.0, 1.0])[0].is_nan());
    }

    #[test]
    fn solves_a_known_system() {
        let m = [[4.0, 2.0, 0.6], [2.0, 5.0, 1.0], [0.6, 1.0, 3.0]];
        let x = [1.0, -2.0, 0.5];
        let b: [f64; 3] = std::array::from_fn(|i| (0..3).map(|j| m[i][j] * x[j]).sum());
        let got = solve_spd(&m, &b);
        for i in 0..3 {
            assert!((got[i] - x[i]).abs() < 1e-14, "{got:?}");
        }
    }

    #[test]
    fn solves_random_spd_systems_of_many_sizes() {
        // M = A Aᵀ + I from a fixed pseudo-random A; compare M x with b.
        fn check<const N: usize>(seed: u64) {
            let mut state = seed;
            let mut next = || {
                state = state
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                ((state >> 11) as f64 / (1u64 << 53) as f64) - 0.5
            };
            let a: [[f64; N]; N] = std::array::from_fn(|_| std::array::from_fn(|_| next()));
            let m: [[f64; N]; N] = std::array::from_fn(|i| {
                std::array::from_fn(|j| {
                    (0..N).map(|k| a[i][k] * a[j][k]).sum::<f64>() + f64::from(u8::from(i == j))
                })
            });
            let b: [f64; N] = std::array::from_fn(|_| next());
            let x = solve_spd(&m, &b);
            for i in 0..N {
                let r: f64 = (0..N).map(|j| m[i][j] * x[j]).sum::<f64>() - b[i];
                assert!(r.abs() < 1e-12, "N = {N}: residual {r}");
            }
        }
        check::<1>(1);
        check::<4>(2);
        check::<14>(3);
        check::<24>(4);
    }

    #[test]
    fn indefinite_gives_nan() {
        let m = [[1.0, 2.0], [2.0, 1.0]];
        assert!(solve_spd(&m, &[1.0, 1.0])[0].is_nan());
    }
}
