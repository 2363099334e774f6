//! Why an evaluation at a state is not usable: a mass matrix or forcing that is not
//! finite, or a mass matrix that is singular or indefinite, each named with its cause
//! (the coordinates involved and, for the gimbal lock of three rotation coordinates of one
//! joint, the middle angle and the way out).

use kanegen_frontend::model::{DofKind, ModelSpec};
use kanegen_models::Model;
use nalgebra::{DMatrix, SymmetricEigen};

/// Relative size below which an eigenvalue of the mass matrix counts as zero.
const SINGULAR: f64 = 1e-12;

/// Checks `M` (row-major `n × n`) and `f` of `model` at `q`: `Ok` when both are finite
/// and `M` is positive definite, else the cause as a message.
pub fn check_dynamics(model: &dyn Model, q: &[f64], m: &[f64], f: &[f64]) -> Result<(), String> {
    let all: Vec<usize> = (0..model.speeds().len()).collect();
    check_free(model, q, m, f, &all)
}

/// [`check_dynamics`] for the coordinates `free` only (the others held): their block of
/// `M` and their entries of `f`.
pub fn check_free(
    model: &dyn Model,
    q: &[f64],
    m: &[f64],
    f: &[f64],
    free: &[usize],
) -> Result<(), String> {
    let all = model.speeds();
    let coords: Vec<&str> = free.iter().map(|&i| all[i]).collect();
    let nq = all.len();
    let n = free.len();
    let m: Vec<f64> = free
        .iter()
        .flat_map(|&i| free.iter().map(move |&j| m[i * nq + j]))
        .collect();
    let f: Vec<f64> = free.iter().map(|&i| f[i]).collect();
    if let Some(k) = m.iter().position(|x| !x.is_finite()) {
        return Err(format!(
            "the mass matrix is not finite at this state: its entry ({}, {}) is {} \
             (a parameter so large or small that the inertia overflows)",
            coords[k / n],
            coords[k % n],
            m[k]
        ));
    }
    if let Some(k) = m.iter().position(|x| x.is_subnormal()) {
        return Err(format!(
            "the mass matrix has a subnormal entry at this state ({}, {}: {:e}), below \
             what double precision holds accurately: use units in which masses and \
             inertias are of moderate size",
            coords[k / n],
            coords[k % n],
            m[k]
        ));
    }
    if let Some(i) = f.iter().position(|x| !x.is_finite()) {
        return Err(format!(
            "the forcing is not finite at this state: its entry for `{}` is {} (a formula \
             of a force, load or input that divides by zero, takes `sqrt` or `ln` of a \
             negative value, or overflows, at the values given)",
            coords[i], f[i]
        ));
    }
    let mat = DMatrix::from_row_slice(n, n, &m);
    let eig = SymmetricEigen::new(mat);
    let largest = eig.eigenvalues.iter().fold(0.0f64, |s, x| s.max(x.abs()));
    let (k, smallest) =
        eig.eigenvalues
            .iter()
            .copied()
            .enumerate()
            .fold(
                (0, f64::INFINITY),
                |a, (i, x)| if x < a.1 { (i, x) } else { a },
            );
    if n == 0 || smallest > SINGULAR * largest {
        return Ok(());
    }
    let v = eig.eigenvectors.column(k);
    let vmax = v.iter().fold(0.0f64, |s, x| s.max(x.abs()));
    let involved: Vec<usize> = (0..n)
        .filter(|&i| v[i].abs() > 0.1 * vmax)
        .map(|i| free[i])
        .collect();
    if smallest < -SINGULAR * largest {
        return Err(format!(
            "the mass matrix is not positive definite at this state (an eigenvalue {smallest:e} \
             against {largest:e}; a negative or subnormal mass or inertia), mostly in {}",
            names(all, &involved)
        ));
    }
    if let Some(spec) = spec_of(model)
        && let Some(msg) = gimbal_lock(&spec, all, q, &involved)
    {
        return Err(msg);
    }
    Err(format!(
        "the mass matrix is singular at this state: the rates of {} together move no mass \
         (a massless body, or joint axes that line up here)",
        names(all, &involved)
    ))
}

/// The model's validated description, read again from its source (only on the error path).
fn spec_of(model: &dyn Model) -> Option<ModelSpec> {
    kanegen_frontend::model::load(model.source(), model.origin()).ok()
}

/// The coordinates `idx`, as `` `a`, `b` ``.
fn names(coords: &[&str], idx: &[usize]) -> String {
    let v: Vec<String> = idx.iter().map(|&i| format!("`{}`", coords[i])).collect();
    v.join(", ")
}

/// A gimbal lock: the coordinates `involved` in the null motion include the first and
/// the last of three successive rotation coordinates of one joint, whose axes line up
/// at the middle angle's value.
fn gimbal_lock(spec: &ModelSpec, coords: &[&str], q: &[f64], involved: &[usize]) -> Option<String> {
    for (j, joint) in spec.joints.iter().enumerate() {
        let rot: Vec<usize> = spec
            .frames
            .iter()
            .filter(|f| f.joint == Some(j))
            .filter_map(|f| f.dof.as_ref())
            .filter(|d| d.kind == DofKind::Rotation)
            .map(|d| d.coord)
            .collect();
        for w in rot.windows(3) {
            let (a, b, c) = (w[0], w[1], w[2]);
            if !(involved.contains(&a) && involved.contains(&c)) {
                continue;
            }
            return Some(format!(
                "the mass matrix is singular at this state: `{}`, `{}`, `{}` are the rotation \
                 angles of joint `{}`, and at `{}` = {} their first and last axes line up \
                 (gimbal lock), so the rates of `{}` and `{}` move the same way. Evaluate at \
                 another value of `{}`, or turn the joint's reference frame (its `rotation`) \
                 so that the motion stays away from this attitude",
                coords[a],
                coords[b],
                coords[c],
                joint.name,
                coords[b],
                q[b],
                coords[a],
                coords[c],
                coords[b]
            ));
        }
    }
    None
}
