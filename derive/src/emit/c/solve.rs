//! The C text of the solve `M x = f` (the unrolled LDLᵀ of the Rust module, or the loops
//! of `linalg::solve_spd` for big systems, in the same order of operations), `qdd`, the
//! formula helpers and `normalize` (quaternions, and Newton on the closed loops as
//! `linalg::assemble` does it).

use super::super::solve::{UNROLLED_SOLVE_MAX, factor_pattern, minus_products, shared_columns};
use super::super::writer::Code;
use super::Prefix;
use super::body::Helpers;

/// One level of indentation.
const IN: usize = 4;

/// The helpers of the prelude a model's programs call: `sign` and `step` of the runtime,
/// the ramp and its derivatives, and the integer powers (`powi`, by repeated squaring in
/// the order of Rust's `f64::powi`).
pub fn write_helpers(code: &mut Code, p: &Prefix, h: Helpers) {
    let n = &p.name;
    if h.sign {
        code.block(
            0,
            &format!(
                "/* sign(x): -1, 0 or 1; NaN for NaN (kanegen_runtime::formula::sign). */
static inline double {n}_sign(double x) {{
    if (x > 0.0) {{
        return 1.0;
    }} else if (x < 0.0) {{
        return -1.0;
    }} else if (x == 0.0) {{
        return 0.0;
    }}
    return NAN;
}}
"
            ),
        );
    }
    if h.step {
        code.block(
            0,
            &format!(
                "/* step(x): 0 below 0, 1 from 0 on; NaN for NaN (kanegen_runtime::formula::step). */
static inline double {n}_step(double x) {{
    if (x >= 0.0) {{
        return 1.0;
    }} else if (x < 0.0) {{
        return 0.0;
    }}
    return NAN;
}}
"
            ),
        );
    }
    if h.powi {
        code.block(
            0,
            &format!(
                "/* x^k for k >= 0 by repeated squaring (the multiplications of Rust's f64::powi). */
static inline double {n}_powi(double x, int k) {{
    double r = 1.0;
    for (;;) {{
        if (k & 1) {{
            r *= x;
        }}
        k /= 2;
        if (k == 0) {{
            break;
        }}
        x *= x;
    }}
    return r;
}}
"
            ),
        );
    }
    if h.ramp {
        code.block(
            0,
            &format!(
                "/* The k-th derivative in x of ramp(x, a, b): 0 below a, 1 from b on, the quintic
   10s^3 - 15s^4 + 6s^5 of s = (x - a)/(b - a) between; NaN unless a < b and for a NaN x
   (kanegen_runtime::formula::ramp_derivative). */
static inline double {n}_ramp_derivative(int k, double x, double a, double b) {{
    double w, s, p;
    if (!(a < b) || isnan(x)) {{
        return NAN;
    }}
    if (x < a) {{
        return 0.0;
    }}
    if (x >= b) {{
        return k == 0 ? 1.0 : 0.0;
    }}
    w = b - a;
    s = (x - a) / w;
    switch (k) {{
    case 0:
        p = s * s * s * (10.0 + s * (-15.0 + 6.0 * s));
        break;
    case 1:
        p = 30.0 * s * s * (1.0 - s) * (1.0 - s);
        break;
    case 2:
        p = 60.0 * s * (1.0 - s) * (1.0 - 2.0 * s);
        break;
    case 3:
        p = 60.0 * (1.0 + s * (-6.0 + 6.0 * s));
        break;
    case 4:
        p = 360.0 * (2.0 * s - 1.0);
        break;
    case 5:
        p = 720.0;
        break;
    default:
        return 0.0;
    }}
    return p / {n}_powi(w, k);
}}
"
            ),
        );
    }
}

/// `NAME_solve(m, f, x)`: `M x = f` by `M = L D Lᵀ`, with the Rust module's operations in
/// their order (unrolled with the structural zeros `zero` of `M` left out up to 16
/// speeds, the loops of `linalg::solve_spd` beyond); 1 and NaNs in `x` when `M` is not
/// positive definite.
pub fn write_solve(code: &mut Code, p: &Prefix, n: usize, zero: &[bool]) {
    let name = &p.name;
    code.block(
        0,
        &format!(
            "/* Fills x with NaN: M is not positive definite. */
static int {name}_not_definite(double *x) {{
    int i;
    for (i = 0; i < {nu}; ++i) {{
        x[i] = NAN;
    }}
    return 1;
}}
",
            nu = n
        ),
    );
    code.line(
        0,
        &format!("int {name}_solve(const double *m, const double *f, double *x) {{"),
    );
    if n > UNROLLED_SOLVE_MAX {
        write_loop_solve(code, p, n);
    } else {
        let nz = write_factorization(code, p, n, zero);
        write_substitutions(code, n, &nz);
    }
    code.line(0, "}");
    code.blank();
}

/// The loops of `linalg::solve_spd`.
fn write_loop_solve(code: &mut Code, p: &Prefix, n: usize) {
    code.block(
        IN,
        &format!(
            "double l[{n}][{n}] = {{{{0.0}}}};
double ld[{n}][{n}] = {{{{0.0}}}};
double inv_d[{n}];
double y[{n}];
double xs[{n}];
int i, j, k;
for (j = 0; j < {n}; ++j) {{
    double d = m[j * {n} + j];
    for (k = 0; k < j; ++k) {{
        d -= l[j][k] * ld[j][k];
    }}
    if (!(d > 0.0 && isfinite(d))) {{
        return {name}_not_definite(x);
    }}
    inv_d[j] = 1.0 / d;
    for (i = j + 1; i < {n}; ++i) {{
        double s = m[i * {n} + j];
        for (k = 0; k < j; ++k) {{
            s -= ld[i][k] * l[j][k];
        }}
        ld[i][j] = s;
        l[i][j] = s * inv_d[j];
    }}
}}
for (i = 0; i < {n}; ++i) {{
    double s = f[i];
    for (k = 0; k < i; ++k) {{
        s -= l[i][k] * y[k];
    }}
    y[i] = s;
}}
for (i = {n} - 1; i >= 0; --i) {{
    double s = y[i] * inv_d[i];
    for (k = i + 1; k < {n}; ++k) {{
        s -= l[k][i] * xs[k];
    }}
    xs[i] = s;
}}
for (i = 0; i < {n}; ++i) {{
    x[i] = xs[i];
}}
return 0;",
            name = p.name
        ),
    );
}

/// The columns of `L D Lᵀ`, as the Rust module writes them; which `L[i][j]` (`j < i`)
/// are not structurally zero.
#[allow(
    clippy::needless_range_loop,
    reason = "the factorization's indices name the emitted variables"
)]
fn write_factorization(code: &mut Code, p: &Prefix, n: usize, zero: &[bool]) -> Vec<Vec<bool>> {
    let nz = factor_pattern(n, zero);
    for j in 0..n {
        let terms = (0..j)
            .filter(|&k| nz[j][k])
            .map(|k| format!("l_{j}_{k} * ld_{j}_{k}"))
            .collect();
        code.expr(
            IN,
            &format!("const double d_{j} = "),
            &minus_products(format!("m[{}]", j * n + j), terms),
            ";",
        );
        code.line(IN, &format!("if (!(d_{j} > 0.0 && isfinite(d_{j}))) {{"));
        code.line(2 * IN, &format!("return {}_not_definite(x);", p.name));
        code.line(IN, "}");
        code.line(IN, &format!("const double inv_{j} = 1.0 / d_{j};"));
        for i in (j + 1..n).filter(|&i| nz[i][j]) {
            let terms = shared_columns(&nz, i, j)
                .iter()
                .map(|k| format!("ld_{i}_{k} * l_{j}_{k}"))
                .collect();
            let value = minus_products(format!("m[{}]", i * n + j), terms);
            code.expr(IN, &format!("const double ld_{i}_{j} = "), &value, ";");
            code.line(
                IN,
                &format!("const double l_{i}_{j} = ld_{i}_{j} * inv_{j};"),
            );
        }
    }
    nz
}

/// Forward substitution `L y = f`, then `x = D⁻¹ y - Lᵀ x` backwards, into `x`.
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
            IN,
            &format!("const double y_{i} = "),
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
        code.expr(IN, &format!("const double x_{i} = "), &value, ";");
    }
    for i in 0..n {
        code.line(IN, &format!("x[{i}] = x_{i};"));
    }
    code.line(IN, "return 0;");
}

/// `NAME_qdd`: `NAME_dynamics`, then `NAME_solve`.
pub fn write_qdd(code: &mut Code, p: &Prefix, nu: usize) {
    let name = &p.name;
    let n = nu.max(1);
    code.block(
        0,
        &format!(
            "int {name}_qdd(const {name}_bound *b, double t, const double *q, const double *qd,
    const double *u, double *qdd) {{
    double m[{nn}];
    double f[{n}];
    {name}_dynamics(b, t, q, qd, u, m, f);
    return {name}_solve(m, f, qdd);
}}
",
            nn = n * n
        ),
    );
}

/// `NAME_normalize`: each unit quaternion (coordinates `quats`, `e0` first) scaled to
/// unit length (a zero one becomes the identity), then Newton on the configuration
/// constraints for the coordinates `loops` (`linalg::assemble`: at most 100 steps, each
/// halved while it does not reduce `|φ|`, to `max |φ| ≤ 1e-13 max(1, max |q|)`; NaN in
/// the loop coordinates where it does not converge to 1e-9).
pub fn write_normalize(
    code: &mut Code,
    p: &Prefix,
    nq: usize,
    quats: &[[usize; 4]],
    loops: &[usize],
) {
    let name = &p.name;
    let npc = loops.len();
    if npc > 0 {
        write_solve_lu(code, p, npc);
        code.block(
            0,
            &format!(
                "/* Whether every |phi_i| <= tol. */
static int {name}_within(const double *phi, double tol) {{
    int i;
    for (i = 0; i < {npc}; ++i) {{
        if (!(fabs(phi[i]) <= tol)) {{
            return 0;
        }}
    }}
    return 1;
}}

/* The sum of the squares of phi. */
static double {name}_norm2(const double *phi) {{
    double s = -0.0;
    int i;
    for (i = 0; i < {npc}; ++i) {{
        s += phi[i] * phi[i];
    }}
    return s;
}}
"
            ),
        );
    }
    code.line(
        0,
        &format!("void {name}_normalize(const {name}_bound *b, double *q) {{"),
    );
    if npc == 0 {
        code.line(IN, "(void)b;");
    }
    if quats.is_empty() && npc == 0 {
        code.line(IN, "(void)q;");
    }
    for e in quats {
        code.line(IN, "{");
        let sum = e
            .iter()
            .map(|i| format!("q[{i}] * q[{i}]"))
            .collect::<Vec<_>>()
            .join(" + ");
        code.line(2 * IN, &format!("const double n = sqrt({sum});"));
        code.line(2 * IN, "if (n > 0.0) {");
        for i in e {
            code.line(3 * IN, &format!("q[{i}] /= n;"));
        }
        code.line(2 * IN, "} else {");
        code.line(3 * IN, &format!("q[{}] = 1.0;", e[0]));
        code.line(2 * IN, "}");
        code.line(IN, "}");
    }
    if npc > 0 {
        let deps = loops
            .iter()
            .map(usize::to_string)
            .collect::<Vec<_>>()
            .join(", ");
        code.block(
            IN,
            &format!(
                "{{
    static const int dep[{npc}] = {{{deps}}};
    double phi[{npc}];
    double jac[{npc2}];
    double dx[{npc}];
    double start[{nq}];
    double scale = 1.0;
    int it, k;
    for (k = 0; k < {nq}; ++k) {{
        scale = fmax(scale, fabs(q[k]));
    }}
    {name}_position_constraints(b, q, phi);
    {name}_position_jacobian(b, q, jac);
    for (it = 0; it < 100; ++it) {{
        double step = 1.0;
        if ({name}_within(phi, 1e-13 * scale)) {{
            return;
        }}
        {name}_solve_lu(jac, phi, dx);
        for (k = 0; k < {nq}; ++k) {{
            start[k] = q[k];
        }}
        for (;;) {{
            double phi2[{npc}];
            double jac2[{npc2}];
            for (k = 0; k < {npc}; ++k) {{
                q[dep[k]] = start[dep[k]] - step * dx[k];
            }}
            {name}_position_constraints(b, q, phi2);
            {name}_position_jacobian(b, q, jac2);
            if ({name}_norm2(phi2) < {name}_norm2(phi) || step < 1e-6) {{
                for (k = 0; k < {npc}; ++k) {{
                    phi[k] = phi2[k];
                }}
                for (k = 0; k < {npc2}; ++k) {{
                    jac[k] = jac2[k];
                }}
                break;
            }}
            step /= 2.0;
        }}
    }}
    {name}_position_constraints(b, q, phi);
    if (!{name}_within(phi, 1e-9 * scale)) {{
        for (k = 0; k < {npc}; ++k) {{
            q[dep[k]] = NAN;
        }}
    }}
}}",
                npc2 = npc * npc
            ),
        );
    }
    code.line(0, "}");
    code.blank();
}

/// `NAME_solve_lu(a, b, x)`: Gaussian elimination with partial pivoting
/// (`linalg::solve_lu`: the last of equal pivots, NaN where `a` is singular).
fn write_solve_lu(code: &mut Code, p: &Prefix, n: usize) {
    code.block(
        0,
        &format!(
            "/* a x = b (a row-major, {n} x {n}) by Gaussian elimination with partial pivoting; NaN where
   a is singular (kanegen_runtime::linalg::solve_lu). */
static void {name}_solve_lu(const double *a_in, const double *b_in, double *x) {{
    double a[{n}][{n}];
    double b[{n}];
    int i, k, p, r;
    for (i = 0; i < {n}; ++i) {{
        b[i] = b_in[i];
        for (k = 0; k < {n}; ++k) {{
            a[i][k] = a_in[i * {n} + k];
        }}
    }}
    for (p = 0; p < {n}; ++p) {{
        int piv = p;
        for (i = p + 1; i < {n}; ++i) {{
            const double v = fabs(a[i][p]);
            const double best = fabs(a[piv][p]);
            if (isnan(v) || (!isnan(best) && v >= best)) {{
                piv = i;
            }}
        }}
        if (a[piv][p] == 0.0) {{
            for (i = 0; i < {n}; ++i) {{
                x[i] = NAN;
            }}
            return;
        }}
        for (k = 0; k < {n}; ++k) {{
            const double s = a[p][k];
            a[p][k] = a[piv][k];
            a[piv][k] = s;
        }}
        {{
            const double s = b[p];
            b[p] = b[piv];
            b[piv] = s;
        }}
        for (r = p + 1; r < {n}; ++r) {{
            const double f = a[r][p] / a[p][p];
            for (k = p; k < {n}; ++k) {{
                a[r][k] -= f * a[p][k];
            }}
            b[r] -= f * b[p];
        }}
    }}
    for (i = {n} - 1; i >= 0; --i) {{
        double s = -0.0;
        for (k = i + 1; k < {n}; ++k) {{
            s += a[i][k] * x[k];
        }}
        x[i] = (b[i] - s) / a[i][i];
    }}
}}
",
            name = p.name
        ),
    );
}
