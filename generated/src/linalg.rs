//! Fixed-size dense linear algebra for the emitted code: allocation-free, with loops over
//! const-generic sizes that the compiler unrolls for small models.

/// Solves `M x = b` for a symmetric positive definite `M` by Cholesky factorization
/// (`M = L Lᵀ`). Returns NaNs if `M` is not positive definite.
#[allow(
    clippy::needless_range_loop,
    reason = "index loops mirror the factorization formulas"
)]
pub fn solve_spd<const N: usize>(m: &[[f64; N]; N], b: &[f64; N]) -> [f64; N] {
    let mut l = [[0.0; N]; N];
    for j in 0..N {
        let mut d = m[j][j];
        for k in 0..j {
            d -= l[j][k] * l[j][k];
        }
        if d <= 0.0 || !d.is_finite() {
            return [f64::NAN; N];
        }
        let d = d.sqrt();
        l[j][j] = d;
        let inv = 1.0 / d;
        for i in j + 1..N {
            let mut s = m[i][j];
            for k in 0..j {
                s -= l[i][k] * l[j][k];
            }
            l[i][j] = s * inv;
        }
    }
    let mut y = [0.0; N];
    for i in 0..N {
        let mut s = b[i];
        for k in 0..i {
            s -= l[i][k] * y[k];
        }
        y[i] = s / l[i][i];
    }
    let mut x = [0.0; N];
    for i in (0..N).rev() {
        let mut s = y[i];
        for k in i + 1..N {
            s -= l[k][i] * x[k];
        }
        x[i] = s / l[i][i];
    }
    x
}

#[cfg(test)]
mod tests {
    use super::*;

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
    fn indefinite_gives_nan() {
        let m = [[1.0, 2.0], [2.0, 1.0]];
        assert!(solve_spd(&m, &[1.0, 1.0])[0].is_nan());
    }
}
