//! `kanegen eval`: mass matrix, forcing and coordinate accelerations of a model at one
//! state, as one JSON object (the contract of DESIGN.md).

use serde_json::{Value, json};

use crate::source::{ModelSource, resolve};

/// Which solver evaluates the model.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Solver {
    /// The generated, specialized code (built-in models only).
    #[default]
    Generated,
    /// The generic run-time solver.
    Generic,
}

impl Solver {
    /// The name used on the command line and in the output.
    pub fn name(self) -> &'static str {
        match self {
            Solver::Generated => "generated",
            Solver::Generic => "generic",
        }
    }
}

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
    /// The solver.
    pub solver: Solver,
}

/// What a request is checked against: the model's names and default parameters.
struct Interface<'a> {
    model: &'a str,
    coordinates: Vec<&'a str>,
    parameters: Vec<&'a str>,
    defaults: Vec<f64>,
    inputs: Vec<&'a str>,
}

/// The evaluation point of a request: `(q, q̇, parameters, inputs)`, every name checked.
type Point = (Vec<f64>, Vec<f64>, Vec<f64>, Vec<f64>);

fn point_of(req: &EvalRequest, i: &Interface<'_>) -> Result<Point, String> {
    let n = i.coordinates.len();
    let q = vector_or_zeros(&req.q, n, "--q", &i.coordinates)?;
    let qd = vector_or_zeros(&req.qd, n, "--qd", &i.coordinates)?;
    let known = |names: &[&str]| {
        if names.is_empty() {
            "(none)".to_owned()
        } else {
            names.join(", ")
        }
    };
    let mut params = i.defaults.clone();
    for (name, v) in &req.set {
        match i.parameters.iter().position(|p| p == name) {
            Some(k) => params[k] = *v,
            None => {
                return Err(format!(
                    "unknown parameter `{name}` of model `{}`; parameters: {}",
                    i.model,
                    known(&i.parameters)
                ));
            }
        }
    }
    let mut u = vec![0.0; i.inputs.len()];
    for (name, v) in &req.inputs {
        match i.inputs.iter().position(|p| p == name) {
            Some(k) => u[k] = *v,
            None => {
                return Err(format!(
                    "unknown input `{name}` of model `{}`; inputs: {}",
                    i.model,
                    known(&i.inputs)
                ));
            }
        }
    }
    if !req.t.is_finite()
        || q.iter()
            .chain(&qd)
            .chain(&params)
            .chain(&u)
            .any(|x| !x.is_finite())
    {
        return Err("every value given must be a finite number".into());
    }
    Ok((q, qd, params, u))
}

/// Evaluates a model; the error is a message for the user.
pub fn evaluate(req: &EvalRequest) -> Result<Value, String> {
    let source = resolve(&req.model)?;
    let (interface_owned, mut m, mut f, mut a);
    match (&source, req.solver) {
        (_, Solver::Generic) => {
            // The model file read at run time, bound and evaluated numerically.
            let model = kanegen_frontend::model::load(source.text(), source.origin())
                .map_err(|e| e.to_string())?;
            let i = Interface {
                model: &model.name,
                coordinates: model.coords.iter().map(|c| c.name.as_str()).collect(),
                parameters: model.params.iter().map(|p| p.name.as_str()).collect(),
                defaults: model.params.iter().map(|p| p.default).collect(),
                inputs: model.inputs.iter().map(|(p, _)| p.as_str()).collect(),
            };
            let (q, qd, params, u) = point_of(req, &i)?;
            crate::source::check_parameters(
                source.text(),
                source.origin(),
                &i.parameters,
                &i.defaults,
                &params,
            )?;
            let n = q.len();
            (m, f, a) = (vec![0.0; n * n], vec![0.0; n], vec![0.0; n]);
            let mut g = crate::generic::GenericModel::new(&model, &params)?;
            g.mass_matrix_and_forcing(req.t, &q, &qd, &u, &mut m, &mut f);
            g.qdd(req.t, &q, &qd, &u, &mut a);
            interface_owned = (
                model.name.clone(),
                i.coordinates
                    .iter()
                    .map(|c| (*c).to_owned())
                    .collect::<Vec<_>>(),
            );
        }
        (ModelSource::BuiltIn(model), Solver::Generated) => {
            let i = Interface {
                model: model.name(),
                coordinates: model.coordinates().to_vec(),
                parameters: model.parameters().to_vec(),
                defaults: model.default_parameters(),
                inputs: model.inputs().to_vec(),
            };
            let (q, qd, params, u) = point_of(req, &i)?;
            crate::source::check_parameters(
                model.source(),
                model.origin(),
                &i.parameters,
                &i.defaults,
                &params,
            )?;
            let n = q.len();
            (m, f, a) = (vec![0.0; n * n], vec![0.0; n], vec![0.0; n]);
            let bound = model.bind(&params);
            bound.dynamics(req.t, &q, &qd, &u, &mut m, &mut f);
            bound.qdd(req.t, &q, &qd, &u, &mut a);
            interface_owned = (
                model.name().to_owned(),
                i.coordinates.iter().map(|c| (*c).to_owned()).collect(),
            );
        }
        (ModelSource::File { origin, text }, Solver::Generated) => {
            // Say what is wrong with the file first, if anything.
            if let Err(e) = kanegen_frontend::model::load(text, origin) {
                return Err(e.to_string());
            }
            return Err(format!(
                "model file `{origin}` is not built in, so no generated code serves it: use `--solver generic`, or copy it \
                 into models/ and rebuild (built-in models: {})",
                crate::source::built_in_names().join(", ")
            ));
        }
    }
    let (name, coordinates) = interface_owned;
    let n = coordinates.len();
    let rows: Vec<Vec<f64>> = m.chunks(n.max(1)).map(<[f64]>::to_vec).collect();
    Ok(json!({
        "model": name,
        "solver": req.solver.name(),
        "coordinates": coordinates,
        "mass_matrix": rows,
        "forcing": f,
        "qdd": a,
    }))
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
