//! Linearization about a state and the modes of the linearized system.
//!
//! The residual of the equations of motion is `r(q, q̇, q̈) = M(q) q̈ − f(q, q̇, t, u)`.
//! About a state `(q₀, q̇₀)` with accelerations `q̈₀`, small motions obey
//! `M δq̈ + C δq̇ + K δq = 0` with `M = M(q₀)`, `C = ∂r/∂q̇` and `K = ∂r/∂q` there. Any
//! [`BoundModel`] gives them through its `linearization`: the generated code's symbolic
//! Jacobians emitted as code, or the generic solver's central differences (the report
//! says which).
//!
//! Locked coordinates are held at their values (their accelerations are zero) and leave
//! the system; the others are free. By default the coordinates without any stiffness (a
//! zero row and column of `K`, e.g. joints with neither spring nor gravity) are locked:
//! they would only add zero frequencies, and a structure's modes are those with its
//! drives held.

use kanegen_models::BoundModel;
use nalgebra::DMatrix;

/// A state to linearize about.
#[derive(Clone, Debug, Default)]
pub struct OperatingPoint {
    /// Time.
    pub t: f64,
    /// Coordinates.
    pub q: Vec<f64>,
    /// Rates.
    pub qd: Vec<f64>,
    /// Inputs.
    pub u: Vec<f64>,
}

/// The linearized equations of the free coordinates: `M δq̈ + C δq̇ + K δq = 0`.
#[derive(Clone, Debug)]
pub struct Linearized {
    /// Indices of the free coordinates (model order).
    pub free: Vec<usize>,
    /// Indices of the locked coordinates.
    pub locked: Vec<usize>,
    /// Mass matrix of the free coordinates.
    pub mass: DMatrix<f64>,
    /// Damping matrix `∂r/∂q̇` of the free coordinates.
    pub damping: DMatrix<f64>,
    /// Stiffness matrix `∂r/∂q` of the free coordinates.
    pub stiffness: DMatrix<f64>,
    /// Input matrix `∂f/∂u` of the free coordinates (`n_free × n_inputs`).
    pub input: DMatrix<f64>,
    /// Accelerations of the free coordinates at the state (zero at an equilibrium).
    pub accelerations: Vec<f64>,
    /// How the Jacobians were formed.
    pub method: String,
}

/// `M`, `K`, `C` (full, row-major) and the accelerations.
type Full = (Vec<f64>, Vec<f64>, Vec<f64>, Vec<f64>);

/// `M`, `K`, `C` (full, row-major) and the accelerations with the locked coordinates held.
fn full(sys: &dyn BoundModel, at: &OperatingPoint, free: &[usize]) -> Result<Full, String> {
    let (nq, n) = (sys.model().coordinates().len(), sys.model().speeds().len());
    let mut m = vec![0.0; n * n];
    let mut f = vec![0.0; n];
    sys.dynamics(at.t, &at.q, &at.qd, &at.u, &mut m, &mut f);
    crate::diagnose::check_free(sys.model(), &at.q, &m, &f, free)?;
    let nf = free.len();
    let mut qdd = vec![0.0; n];
    if nf > 0 {
        let mff = DMatrix::from_fn(nf, nf, |i, j| m[free[i] * n + free[j]]);
        let ff = nalgebra::DVector::from_fn(nf, |i, _| f[free[i]]);
        let chol = mff.cholesky().ok_or(
            "the mass matrix of the free coordinates is not positive definite at this state",
        )?;
        let a = chol.solve(&ff);
        for (i, &c) in free.iter().enumerate() {
            qdd[c] = a[i];
        }
    }
    let mut k = vec![0.0; n * nq];
    let mut c = vec![0.0; n * n];
    sys.linearization(at.t, &at.q, &at.qd, &qdd, &at.u, &mut k, &mut c);
    let k = if sys.model().speeds() == sys.model().coordinates() {
        k
    } else {
        tangent_stiffness(sys, at, &k)?
    };
    if m.iter().chain(&k).chain(&c).any(|x| !x.is_finite()) {
        return Err("the equations are not finite at this state".into());
    }
    Ok((m, k, c, qdd))
}

/// For a model whose speeds are not all rates (body angular velocities, quaternions):
/// the stiffness with respect to the perturbations `δθ` along the speeds, `δq = N(q) δθ`
/// (the kinematic equations' matrix: for a quaternion the three directions tangent to
/// the unit sphere), `K_θ = K N`. Then `δθ̇ = δu` holds when the body speeds are zero at
/// the state, and the linearized system is `M δθ̈ + C δθ̇ + K_θ δθ = 0` in the speeds; at
/// a state with body speeds that are not zero it would need the rate of `N`, and is
/// refused.
fn tangent_stiffness(
    sys: &dyn BoundModel,
    at: &OperatingPoint,
    k: &[f64],
) -> Result<Vec<f64>, String> {
    let m = sys.model();
    let (nq, n) = (m.coordinates().len(), m.speeds().len());
    for (i, s) in m.speeds().iter().enumerate() {
        if !m.coordinates().contains(s) && at.qd[i] != 0.0 {
            return Err(format!(
                "the linearization of model `{}` about a state whose body speed `{s}` is not \
                 zero (it is {}) is not supported: linearize at rest in the body speeds",
                m.name(),
                at.qd[i]
            ));
        }
    }
    let mut t = vec![0.0; nq * n];
    let (mut e, mut col) = (vec![0.0; n], vec![0.0; nq]);
    for j in 0..n {
        e.fill(0.0);
        e[j] = 1.0;
        sys.kinematics(&at.q, &e, &mut col);
        for r in 0..nq {
            t[r * n + j] = col[r];
        }
    }
    Ok((0..n * n)
        .map(|x| {
            let (i, j) = (x / n, x % n);
            (0..nq).map(|r| k[i * nq + r] * t[r * n + j]).sum()
        })
        .collect())
}

/// The coordinates with no stiffness: zero row and column of `K` at the state, all
/// coordinates free.
pub fn without_stiffness(sys: &dyn BoundModel, at: &OperatingPoint) -> Result<Vec<usize>, String> {
    let n = sys.model().speeds().len();
    let all: Vec<usize> = (0..n).collect();
    let (_, k, _, _) = full(sys, at, &all)?;
    let scale = k.iter().fold(0.0f64, |s, x| s.max(x.abs()));
    let tol = 1e-12 * scale.max(f64::MIN_POSITIVE);
    Ok((0..n)
        .filter(|&i| (0..n).all(|j| k[i * n + j].abs() <= tol && k[j * n + i].abs() <= tol))
        .collect())
}

/// Linearizes about a state with the coordinates `locked` held.
pub fn linearize(
    sys: &dyn BoundModel,
    at: &OperatingPoint,
    locked: &[usize],
) -> Result<Linearized, String> {
    let n = sys.model().speeds().len();
    let free: Vec<usize> = (0..n).filter(|i| !locked.contains(i)).collect();
    let (m, k, c, qdd) = full(sys, at, &free)?;
    let nf = free.len();
    let block = |x: &[f64]| DMatrix::from_fn(nf, nf, |i, j| x[free[i] * n + free[j]]);
    let ni = at.u.len();
    let mut b = vec![0.0; n * ni];
    sys.input_matrix(at.t, &at.q, &at.qd, &at.u, &mut b);
    Ok(Linearized {
        input: DMatrix::from_fn(nf, ni, |i, k| b[free[i] * ni + k]),
        mass: block(&m),
        damping: block(&c),
        stiffness: block(&k),
        accelerations: free.iter().map(|&i| qdd[i]).collect(),
        locked: locked.to_vec(),
        free,
        method: sys.linearization_method().to_owned(),
    })
}

/// An undamped mode: `K φ = ω² M φ`.
#[derive(Clone, Debug)]
pub struct Mode {
    /// `ω²` (negative: the state is statically unstable in this mode).
    pub omega_squared: f64,
    /// `ω` in rad/s (`None` when `ω² < 0`).
    pub omega: Option<f64>,
    /// Shape over the free coordinates, scaled so that its largest component is +1.
    pub shape: Vec<f64>,
}

/// An eigenvalue `λ` of the damped system (`Im λ ≥ 0`), with its natural frequency
/// `|λ|` and damping ratio `−Re λ / |λ|`.
#[derive(Clone, Debug)]
pub struct Eigenvalue {
    /// `Re λ` (1/s).
    pub re: f64,
    /// `Im λ`, the damped frequency (rad/s).
    pub im: f64,
}

impl Eigenvalue {
    /// `|λ|`, rad/s.
    pub fn omega_n(&self) -> f64 {
        self.re.hypot(self.im)
    }
    /// `−Re λ / |λ|` (NaN for λ = 0).
    pub fn zeta(&self) -> f64 {
        // `+ 0.0`: an undamped mode's ratio is 0, not −0.
        -self.re / self.omega_n() + 0.0
    }
}

/// Modes of a linearized system.
#[derive(Clone, Debug)]
pub struct Modes {
    /// Undamped modes, by ascending `ω²`.
    pub undamped: Vec<Mode>,
    /// Eigenvalues of the damped system with `Im λ ≥ 0`, by ascending `|λ|`.
    pub damped: Vec<Eigenvalue>,
    /// Largest `|K − Kᵀ|` relative to `|K|`: non-zero for circulatory or gyroscopic
    /// terms, which the undamped modes (of the symmetric part) leave out.
    pub asymmetry: f64,
    /// Largest `|C − Cᵀ| / 2` relative to `|C|` (1 for a purely skew-symmetric `C`):
    /// non-zero for gyroscopic terms (a spinning body), which the undamped modes leave out
    /// too.
    pub gyroscopic: f64,
}

/// QR iterations allowed per row of the state matrix (LAPACK allows 30 per eigenvalue).
const SCHUR_ITERATIONS_PER_ROW: usize = 1000;

/// Largest `|A − Aᵀ|` relative to the largest `|A|` (0 for a zero matrix).
fn skew_part(a: &DMatrix<f64>) -> f64 {
    let norm = a.amax();
    if norm > 0.0 {
        (a - a.transpose()).amax() / norm
    } else {
        0.0
    }
}

/// Undamped modes of `K φ = ω² M φ` with `M = L Lᵀ`: eigenvalues and vectors of the
/// symmetric `L⁻¹ K_s L⁻ᵀ`, `K_s` the symmetric part of `K`.
pub fn undamped(mass: &DMatrix<f64>, stiffness: &DMatrix<f64>) -> Result<Vec<Mode>, String> {
    let n = mass.nrows();
    if n == 0 {
        return Ok(Vec::new());
    }
    let chol = mass
        .clone()
        .cholesky()
        .ok_or("the mass matrix is not positive definite")?;
    let l = chol.l();
    let li = l
        .clone()
        .try_inverse()
        .ok_or("the mass matrix is singular")?;
    let ks = (stiffness + stiffness.transpose()) * 0.5;
    let s = &li * ks * li.transpose();
    let s = (&s + s.transpose()) * 0.5;
    let eig = s.symmetric_eigen();
    let lit = li.transpose();
    let mut modes: Vec<Mode> = (0..n)
        .map(|i| {
            let w2 = eig.eigenvalues[i];
            let phi = &lit * eig.eigenvectors.column(i);
            let (mut big, mut at) = (0.0f64, 0);
            for (j, x) in phi.iter().enumerate() {
                if x.abs() > big {
                    (big, at) = (x.abs(), j);
                }
            }
            let scale = if big > 0.0 { phi[at] } else { 1.0 };
            Mode {
                omega_squared: w2,
                omega: (w2 >= 0.0).then(|| w2.sqrt()),
                shape: phi.iter().map(|x| x / scale).collect(),
            }
        })
        .collect();
    modes.sort_by(|a, b| a.omega_squared.total_cmp(&b.omega_squared));
    Ok(modes)
}

/// Modes of a linearized system: undamped modes and the damped system's eigenvalues (of
/// the first-order form `[0 I; −M⁻¹K −M⁻¹C]`).
pub fn modes(lin: &Linearized) -> Result<Modes, String> {
    let n = lin.mass.nrows();
    let undamped = undamped(&lin.mass, &lin.stiffness)?;
    let mut damped = Vec::new();
    if n > 0 && lin.damping.iter().all(|&c| c == 0.0) {
        // Without damping or gyroscopic terms the eigenvalues are ±i ω (±√(−ω²) for an
        // unstable mode) of the undamped problem, exactly; the QR iteration can cycle on
        // that structure (a diagonal `K` with `C = 0`).
        for m in &undamped {
            let w2 = m.omega_squared;
            damped.push(if w2 >= 0.0 {
                Eigenvalue {
                    re: 0.0,
                    im: w2.sqrt(),
                }
            } else {
                Eigenvalue {
                    re: (-w2).sqrt(),
                    im: 0.0,
                }
            });
        }
    } else if n > 0 {
        let (a, _) = state_space(lin)?;
        for l in state_eigenvalues(a)? {
            if l.im >= 0.0 {
                damped.push(Eigenvalue { re: l.re, im: l.im });
            }
        }
    }
    damped.sort_by(|x, y| x.omega_n().total_cmp(&y.omega_n()));
    Ok(Modes {
        undamped,
        damped,
        asymmetry: skew_part(&lin.stiffness),
        gyroscopic: skew_part(&lin.damping) / 2.0,
    })
}

/// The eigenvalues of a state matrix by the Schur form, with a bounded QR iteration; if
/// it does not converge, once more on an orthogonally similar matrix (the same
/// eigenvalues; the QR iteration cycles on some exactly structured matrices).
fn state_eigenvalues(a: DMatrix<f64>) -> Result<Vec<nalgebra::Complex<f64>>, String> {
    let dim = a.nrows();
    let max_niter = SCHUR_ITERATIONS_PER_ROW * dim;
    let schur = |m: DMatrix<f64>| {
        nalgebra::linalg::Schur::try_new(m, f64::EPSILON, max_niter)
            .map(|s| s.complex_eigenvalues().iter().copied().collect::<Vec<_>>())
    };
    if let Some(l) = schur(a.clone()) {
        return Ok(l);
    }
    // A fixed orthogonal matrix: the QR factor of a deterministic pseudo-random one.
    let mut state = 0x9e37_79b9_7f4a_7c15u64;
    let r = DMatrix::from_fn(dim, dim, |_, _| {
        state = state
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1);
        (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    });
    let q = r.qr().q();
    schur(q.transpose() * a * &q).ok_or_else(|| {
        format!(
            "the eigenvalues of the {dim} x {dim} state matrix did not converge within \
             {max_niter} QR iterations"
        )
    })
}

/// Undamped natural frequencies (rad/s, ascending; NaN for `ω² < 0`) of the linearized
/// system.
pub fn frequencies(lin: &Linearized) -> Result<Vec<f64>, String> {
    Ok(undamped(&lin.mass, &lin.stiffness)?
        .iter()
        .map(|m| m.omega.unwrap_or(f64::NAN))
        .collect())
}

/// The first-order form `ẋ = A x + B δu` of a linearized system, `x = (δq, δq̇)` of the
/// free coordinates: `A = [0 I; −M⁻¹K −M⁻¹C]`, `B = [0; M⁻¹ ∂f/∂u]`.
pub fn state_space(lin: &Linearized) -> Result<(DMatrix<f64>, DMatrix<f64>), String> {
    let n = lin.mass.nrows();
    let ni = lin.input.ncols();
    let mut a = DMatrix::zeros(2 * n, 2 * n);
    let mut b = DMatrix::zeros(2 * n, ni);
    if n == 0 {
        return Ok((a, b));
    }
    let chol = lin
        .mass
        .clone()
        .cholesky()
        .ok_or("the mass matrix is not positive definite")?;
    let mk = chol.solve(&lin.stiffness);
    let mc = chol.solve(&lin.damping);
    let mb = chol.solve(&lin.input);
    for i in 0..n {
        a[(i, n + i)] = 1.0;
        for j in 0..n {
            a[(n + i, j)] = -mk[(i, j)];
            a[(n + i, n + j)] = -mc[(i, j)];
        }
        for k in 0..ni {
            b[(n + i, k)] = mb[(i, k)];
        }
    }
    Ok((a, b))
}
