//! `solve(m, f)`: `M x = f` by the square-root-free Cholesky factorization `M = L D Lᵀ`,
//! unrolled for the model's size.

use super::writer::{Code, Doc, INDENT, Kind};

/// Largest size for which the solve is emitted as straight-line code; bigger systems use
/// the loops of `linalg::solve_spd`. Alone, the unrolled solve of 24 coordinates is twice
/// as fast as the loops (0.63 against 1.34 µs), but after the emitted `dynamics` the two
/// straight-line bodies together no longer fit the instruction cache and `qdd` got slower
/// (2.1 against 1.8 µs); for 14 coordinates `qdd` goes from 0.61 to 0.43 µs.
pub(super) const UNROLLED_SOLVE_MAX: usize = 16;

/// The doc comment of `solve`.
const DOC: &str = "`M x = f` for the symmetric positive definite mass matrix, by `M = L D Lᵀ` (one division per column, no square roots); NaN if `M` is not positive definite.";

/// The signature of `solve`.
const SIGNATURE: &str = "pub fn solve(m: &[[f64; NU]; NU], f: &[f64; NU]) -> [f64; NU] {";

/// Writes `solve`: the arithmetic of `linalg::solve_spd` in the same order (the same
/// results to the bit), written out for `n` coordinates with the structural zeros of the
/// mass matrix (`zero`, row-major) and their fill-in left out. Straight-line code lets
/// the processor overlap the independent chains of a column: about twice as fast as the
/// loops for 14 coordinates.
pub fn write_solve(code: &mut Code, n: usize, zero: &[bool]) {
    code.doc(0, DOC);
    code.line(0, SIGNATURE);
    if n > UNROLLED_SOLVE_MAX || n == 0 {
        code.line(INDENT, "::kanegen_runtime::linalg::solve_spd(m, f)");
    } else {
        let nz = write_factorization(code, n, zero);
        write_substitutions(code, n, &nz);
    }
    code.line(0, "}");
}

/// Which `L[i][j]` (`j < i`) of `M = L D Lᵀ` are not structurally zero, given the
/// structural zeros of `M` (`zero`, row-major `n × n`): an entry of `M` that is not zero,
/// or the fill-in of a column `k < j` that both rows share. Every printer of the solve
/// leaves out the same terms.
pub(super) fn factor_pattern(n: usize, zero: &[bool]) -> Vec<Vec<bool>> {
    let mut nz = vec![vec![false; n]; n];
    for j in 0..n {
        for i in j + 1..n {
            nz[i][j] = !zero[i * n + j] || (0..j).any(|k| nz[i][k] && nz[j][k]);
        }
    }
    nz
}

/// The columns `k < j` whose products make up `L[i][j] d_j` (both rows not zero there).
pub(super) fn shared_columns(nz: &[Vec<bool>], i: usize, j: usize) -> Vec<usize> {
    (0..j).filter(|&k| nz[i][k] && nz[j][k]).collect()
}

/// `first - a0 * b0 - a1 * b1 - …`, left to right.
pub(super) fn minus_products(first: String, products: Vec<String>) -> Doc {
    let mut parts = vec![("", Doc::Text(first))];
    parts.extend(products.into_iter().map(|p| ("-", Doc::Text(p))));
    Doc::chain(Kind::Sum, parts)
}

/// The columns of `L D Lᵀ`: `d_j` (checked positive and finite), `inv_j = 1 / d_j`, and
/// below the diagonal `ld_i_j` (`L[i][j] d_j`) and `l_i_j`. Returns which `L[i][j]`
/// (`j < i`) are not structurally zero.
#[allow(
    clippy::needless_range_loop,
    reason = "the factorization's indices name the emitted variables"
)]
fn write_factorization(code: &mut Code, n: usize, zero: &[bool]) -> Vec<Vec<bool>> {
    let nz = factor_pattern(n, zero);
    for j in 0..n {
        let terms = (0..j)
            .filter(|&k| nz[j][k])
            .map(|k| format!("l_{j}_{k} * ld_{j}_{k}"))
            .collect();
        code.expr(
            INDENT,
            &format!("let d_{j} = "),
            &minus_products(format!("m[{j}][{j}]"), terms),
            ";",
        );
        code.line(
            INDENT,
            &format!("if !(d_{j} > 0.0 && d_{j}.is_finite()) {{"),
        );
        code.line(2 * INDENT, "return [f64::NAN; NU];");
        code.line(INDENT, "}");
        code.line(INDENT, &format!("let inv_{j} = 1.0 / d_{j};"));
        for i in (j + 1..n).filter(|&i| nz[i][j]) {
            let terms = shared_columns(&nz, i, j)
                .iter()
                .map(|k| format!("ld_{i}_{k} * l_{j}_{k}"))
                .collect();
            let value = minus_products(format!("m[{i}][{j}]"), terms);
            code.expr(INDENT, &format!("let ld_{i}_{j} = "), &value, ";");
            code.line(INDENT, &format!("let l_{i}_{j} = ld_{i}_{j} * inv_{j};"));
        }
    }
    nz
}

/// Forward substitution `L y = f`, then `x = D⁻¹ y - Lᵀ x` backwards; returns `[x_0, …]`.
#[allow(
    clippy::needless_range_loop,
    reason = "the substitutions' indices name the emitted variables"
)]
fn write_substitutions(code: &mut Code, n: usize, nz: &[Vec<bool>]) {
    for i in 0..n {
        let terms = (0..i)
            .filter(|&k| nz[i][k])
            .map(|k| format!("l_{i}_{k} * y_{k}"))
            .collect();
        code.expr(
            INDENT,
            &format!("let y_{i} = "),
            &minus_products(format!("f[{i}]"), terms),
            ";",
        );
    }
    for i in (0..n).rev() {
        let terms = (i + 1..n)
            .filter(|&k| nz[k][i])
            .map(|k| format!("l_{k}_{i} * x_{k}"))
            .collect();
        let value = minus_products(format!("y_{i} * inv_{i}"), terms);
        code.expr(INDENT, &format!("let x_{i} = "), &value, ";");
    }
    let xs = (0..n).map(|i| Doc::Text(format!("x_{i}"))).collect();
    code.expr(INDENT, "", &Doc::array(xs), "");
}
