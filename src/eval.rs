//! `kanegen eval`: mass matrix, forcing and coordinate accelerations of a model at one
//! state, as one JSON object (the contract of DESIGN.md).

use kanegen_models::Model;
use serde_json::{Value, json};

pub use crate::source::Solver;
use crate::source::resolve_model;

/// One evaluation request.
#[derive(Clone, Debug, Default)]
pub struct EvalRequest {
    /// Model name or YAML path.
    pub model: String,
    /// Time.
    pub t: f64,
    /// Coordinates (empty: all zero).
    pub q: Vec<f64>,
    /// Coordinate rates (empty: all zero).
    pub qd: Vec<f64>,
    /// Parameter overrides by name.
    pub set: Vec<(String, f64)>,
    /// Input values by name (others are zero).
    pub inputs: Vec<(String, f64)>,
    /// The solver (`None`: the generated code of a built-in model, the generic solver for
    /// any other model file).
    pub solver: Option<Solver>,
}

/// The evaluation point of a request: `(q, q̇, parameters, inputs)`, every name checked.
type Point = (Vec<f64>, Vec<f64>, Vec<f64>, Vec<f64>);

fn point_of(req: &EvalRequest, m: &dyn Model) -> Result<Point, String> {
    let q = vector_or_zeros(&req.q, m.coordinates().len(), "--q", m.coordinates())?;
    let qd = vector_or_zeros(&req.qd, m.speeds().len(), "--qd", m.speeds())?;
    let known = |names: &[&str]| {
        if names.is_empty() {
            "(none)".to_owned()
        } else {
            names.join(", ")
        }
    };
    once_each(req.set.iter().map(|(n, _)| n.as_str()), "--set")?;
    once_each(req.inputs.iter().map(|(n, _)| n.as_str()), "--input")?;
    let mut params = m.default_parameters();
    for (name, v) in &req.set {
        match m.parameters().iter().position(|p| p == name) {
            Some(k) => params[k] = *v,
            None => {
                return Err(format!(
                    "unknown parameter `{name}` of model `{}`; parameters: {}",
                    m.name(),
                    known(m.parameters())
                ));
            }
        }
    }
    let mut u = vec![0.0; m.inputs().len()];
    for (name, v) in &req.inputs {
        match m.inputs().iter().position(|p| p == name) {
            Some(k) => u[k] = *v,
            None => {
                return Err(format!(
                    "unknown input `{name}` of model `{}`; inputs: {}",
                    m.name(),
                    known(m.inputs())
                ));
            }
        }
    }
    check_finite(&[
        ("--t", &["t"], &[req.t]),
        ("--q", m.coordinates(), &q),
        ("--qd", m.speeds(), &qd),
        ("--set", m.parameters(), &params),
        ("--input", m.inputs(), &u),
    ])?;
    Ok((q, qd, params, u))
}

/// An error naming the first value that is not finite, as `(flag, names, values)`
/// groups: `--q: `q1` = NaN is not a finite number`.
pub(crate) fn check_finite(groups: &[(&str, &[&str], &[f64])]) -> Result<(), String> {
    for (flag, names, values) in groups {
        if let Some(i) = values.iter().position(|x| !x.is_finite()) {
            let name = names.get(i).copied().unwrap_or("?");
            return Err(format!(
                "{flag}: `{name}` = {} is not a finite number; every value given must be finite",
                values[i]
            ));
        }
    }
    Ok(())
}

/// Evaluates a model with the solver asked for (by default the generated code of a
/// built-in model, the generic solver for any other file); the error is a message for the
/// user.
pub fn evaluate(req: &EvalRequest) -> Result<Value, String> {
    let model = resolve_model(&req.model, req.solver)?;
    let (mut q, qd, params, u) = point_of(req, model.as_ref())?;
    crate::source::check_parameters(
        model.source(),
        model.origin(),
        model.parameters(),
        &model.default_parameters(),
        &params,
    )?;
    let n = qd.len();
    let (mut m, mut f, mut a) = (vec![0.0; n * n], vec![0.0; n], vec![0.0; n]);
    let bound = model.bind(&params);
    // Unit quaternions are scaled to unit length (a zero one is the identity), closed
    // loops assembled (Newton from the values given).
    let given = q.clone();
    bound.normalize(&mut q);
    let lost: Vec<&str> = (0..q.len())
        .filter(|&i| q[i].is_nan() && !given[i].is_nan())
        .map(|i| model.coordinates()[i])
        .collect();
    if !lost.is_empty() {
        return Err(format!(
            "the closed loops of model `{}` could not be assembled: Newton from the coordinates given did not solve the configuration constraints for {}; give values near an assembly",
            model.name(),
            lost.join(", ")
        ));
    }
    bound.dynamics(req.t, &q, &qd, &u, &mut m, &mut f);
    crate::diagnose::check_dynamics(model.as_ref(), &q, &m, &f)?;
    bound.qdd(req.t, &q, &qd, &u, &mut a);
    if let Some(i) = a.iter().position(|x| !x.is_finite()) {
        return Err(format!(
            "the accelerations are not finite at this state (`{}`: {}), though the mass \
             matrix and forcing are: they overflow",
            model.speeds()[i],
            a[i]
        ));
    }
    let rows: Vec<Vec<f64>> = m.chunks(n.max(1)).map(<[f64]>::to_vec).collect();
    let mut out = json!({
        "model": model.name(),
        "solver": model.solver(),
        "coordinates": model.coordinates(),
        "mass_matrix": rows,
        "forcing": f,
        "qdd": a,
    });
    // A model whose speeds are not its coordinates' rates: the speeds, the coordinates
    // used (normalized) and their rates from the kinematic equations.
    if model.speeds() != model.coordinates() {
        let mut qdot = vec![0.0; q.len()];
        bound.kinematics(&q, &qd, &mut qdot);
        out["speeds"] = json!(model.speeds());
        out["q"] = json!(q);
        out["qdot"] = json!(qdot);
    }
    Ok(out)
}

/// An error when a name is given twice (the later value would silently win).
pub fn once_each<'a>(names: impl Iterator<Item = &'a str>, flag: &str) -> Result<(), String> {
    let mut seen: Vec<&str> = Vec::new();
    for n in names {
        if seen.contains(&n) {
            return Err(format!("{flag}: `{n}` is given twice; give each name once"));
        }
        seen.push(n);
    }
    Ok(())
}

fn vector_or_zeros(v: &[f64], n: usize, flag: &str, names: &[&str]) -> Result<Vec<f64>, String> {
    if v.is_empty() {
        return Ok(vec![0.0; n]);
    }
    if v.len() != n {
        return Err(format!(
            "{flag} has {} values but the model has {n} coordinates ({})",
            v.len(),
            names.join(", ")
        ));
    }
    Ok(v.to_vec())
}

/// Parses `1.0,-2,3e-1` (empty text: no values).
pub fn parse_vector(text: &str) -> Result<Vec<f64>, String> {
    if text.trim().is_empty() {
        return Ok(Vec::new());
    }
    text.split(',')
        .map(|s| {
            s.trim()
                .parse::<f64>()
                .map_err(|_| format!("`{}` is not a number (in `{text}`)", s.trim()))
        })
        .collect()
}

/// Parses `NAME=VALUE`.
pub fn parse_assignment(text: &str) -> Result<(String, f64), String> {
    let Some((name, value)) = text.split_once('=') else {
        return Err(format!("expected NAME=VALUE, got `{text}`"));
    };
    let v = value
        .trim()
        .parse::<f64>()
        .map_err(|_| format!("`{}` is not a number (in `{text}`)", value.trim()))?;
    Ok((name.trim().to_owned(), v))
}
