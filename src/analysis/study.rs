//! Runs of one scenario at other parameter values: what `simulate`, `optimize` and
//! `sweep` evaluate, and the step between reading a scenario and running it, its `tune`
//! section ([`apply_tune`]).
//!
//! Each run reloads the scenario with the values as overrides, so formulas that use a
//! parameter and the scenario's `tune` section see them (a tuned spring is tuned anew for
//! every candidate absorber), then simulates and summarizes. The model is resolved once,
//! when the study is opened, for the solver asked for.

use std::sync::Arc;

use kanegen_frontend::diagnostics::{ModelError, ModelErrors};
use kanegen_models::Model;

use super::linear::OperatingPoint;
use super::tune::tune_model;
use crate::sim::run::{self, SummaryValue, Trajectory};
use crate::sim::scenario::{self, Measure, Scenario, Summary};
use crate::source::Solver;

/// A scenario file read once.
#[derive(Clone)]
pub struct Study {
    /// The file's text.
    pub src: String,
    /// Its path as given.
    pub origin: String,
    /// Its model, served by the solver the study was opened for.
    pub model: Arc<dyn Model>,
    /// A summary measure given on the command line, added to every run.
    pub extra: Option<Summary>,
}

/// Reads a scenario and runs its `tune` section ([`apply_tune`]): what every command
/// that runs a scenario does.
pub fn load(src: &str, origin: &str, options: &scenario::Options) -> Result<Scenario, ModelErrors> {
    let mut sc = scenario::load_with_options(src, origin, options)?;
    apply_tune(&mut sc).map_err(|e| ModelErrors::new(origin, src, vec![*e]))?;
    Ok(sc)
}

/// Runs a scenario's `tune` section, if it has one and it has not run: the parameter is
/// set for the internal resonance at the scenario's other parameter values, about the
/// rest state, and the model's own checks are made at the tuned value. The error is
/// located at the section.
pub fn apply_tune(sc: &mut Scenario) -> Result<(), Box<ModelError>> {
    let Some(spec) = &sc.tune else {
        return Ok(());
    };
    if sc.tuned.is_some() {
        return Ok(());
    }
    let m = sc.model.as_ref();
    let param = spec.request.param;
    let n = m.coordinates().len();
    let at = OperatingPoint {
        t: 0.0,
        q: vec![0.0; n],
        qd: vec![0.0; n],
        u: vec![0.0; m.inputs().len()],
    };
    let located =
        |message: String| Box::new(ModelError::new(message, Some(spec.span.clone()), "tune"));
    let (tuned, _) = tune_model(m, &sc.params, &spec.request, &at, spec.lock.as_deref())
        .map_err(|e| located(format!("cannot tune `{}`: {e}", m.parameters()[param])))?;
    let mut params = sc.params.clone();
    params[param] = tuned.value;
    crate::source::check_parameters(
        m.source(),
        m.origin(),
        m.parameters(),
        &m.default_parameters(),
        &params,
    )
    .map_err(located)?;
    sc.params = params;
    sc.tuned = Some((param, tuned.value));
    Ok(())
}

/// One run's result.
#[derive(Clone, Debug)]
pub struct RunResult {
    /// The tuned parameter's value, if the scenario tunes one.
    pub tuned: Option<f64>,
    /// The summary values.
    pub summary: Vec<SummaryValue>,
    /// Why the run failed, if it did (tuning, integration).
    pub error: Option<String>,
    /// The objective, if one was asked for (`+∞` for a failed run).
    pub objective: f64,
}

impl Study {
    /// Reads a scenario argument (a path, or the stem of a file in `scenarios/`) for a
    /// solver (`None`: the generated code when the model is built in, else the generic
    /// solver) and checks that it loads; the scenario returned is tuned.
    pub fn open(arg: &str, solver: Option<Solver>) -> Result<(Study, Scenario), String> {
        let path = if std::path::Path::new(arg).exists() || arg.ends_with(".yaml") {
            arg.to_owned()
        } else {
            format!("scenarios/{arg}.yaml")
        };
        let src = crate::source::read_bounded(std::path::Path::new(&path))
            .map_err(|e| format!("cannot read scenario `{path}`: {e}"))?;
        let options = scenario::Options {
            solver,
            ..scenario::Options::default()
        };
        let sc = load(&src, &path, &options).map_err(|e| e.to_string())?;
        Ok((
            Study {
                src,
                origin: path,
                model: sc.model.clone(),
                extra: None,
            },
            sc,
        ))
    }

    /// Loads the scenario with overrides and tunes it (errors as text).
    pub fn load(&self, overrides: &[(String, f64)]) -> Result<Scenario, String> {
        let options = scenario::Options {
            overrides: overrides.to_vec(),
            model: Some(self.model.clone()),
            ..scenario::Options::default()
        };
        let mut sc = load(&self.src, &self.origin, &options).map_err(|e| {
            let values: Vec<String> = overrides.iter().map(|(n, v)| format!("{n}={v}")).collect();
            format!("at {}: {e}", values.join(", "))
        })?;
        sc.summary.extend(self.extra.clone());
        Ok(sc)
    }

    /// The objective named by `text`: a summary entry of the scenario, or a measure written
    /// `MEASURE:OUTPUT[:VALUE][@FROM]` (`peak:u1@10`, `settling:u1:0.01@10`,
    /// `decay:u1:0.5@10`, `steady:base.wx:0.001`), which is then added to every run.
    pub fn objective(&mut self, sc: &Scenario, text: &str) -> Result<String, String> {
        if sc.summary.iter().any(|s| s.name == text) || !text.contains(':') {
            check_objective(sc, text)?;
            return Ok(text.to_owned());
        }
        let bad = |why: &str| {
            format!(
                "objective `{text}`: {why}; write a summary entry's name or MEASURE:OUTPUT[:VALUE][@FROM] (e.g. settling:u1:0.01@10)"
            )
        };
        let (body, from) = match text.split_once('@') {
            Some((b, f)) => (
                b,
                f.trim()
                    .parse::<f64>()
                    .ok()
                    .filter(|x| x.is_finite())
                    .ok_or_else(|| bad("the time after `@` is not a number"))?,
            ),
            None => (text, 0.0),
        };
        let parts: Vec<&str> = body.split(':').map(str::trim).collect();
        if parts.len() < 2 {
            return Err(bad("no output named"));
        }
        let output = sc
            .outputs
            .iter()
            .position(|o| o.0 == parts[1])
            .ok_or_else(|| {
                let names: Vec<&str> = sc.outputs.iter().map(|o| o.0.as_str()).collect();
                bad(&format!(
                    "`{}` is not an output of the scenario (outputs: {})",
                    parts[1],
                    names.join(", ")
                ))
            })?;
        let value = || -> Result<f64, String> {
            parts
                .get(2)
                .and_then(|v| v.parse::<f64>().ok())
                .filter(|v| v.is_finite() && *v > 0.0)
                .ok_or_else(|| bad("this measure needs a positive VALUE"))
        };
        let measure = match parts[0] {
            "peak" if parts.len() == 2 => Measure::Peak,
            "settling" if parts.len() == 3 => Measure::Settling(value()?),
            "decay" if parts.len() == 3 => Measure::Decay(value()?),
            "steady" if parts.len() == 3 => Measure::Steady(value()?),
            "peak" | "settling" | "decay" | "steady" => {
                return Err(bad(
                    "wrong number of parts (peak takes none after the output, the others one value)",
                ));
            }
            other => {
                return Err(bad(&format!(
                    "unknown measure `{other}` (peak, settling, decay, steady)"
                )));
            }
        };
        self.extra = Some(Summary {
            name: text.to_owned(),
            output,
            measure,
            from,
        });
        Ok(text.to_owned())
    }

    /// Runs at the given values; `objective` names a summary entry.
    pub fn run(&self, overrides: &[(String, f64)], objective: Option<&str>) -> RunResult {
        let sc = match self.load(overrides) {
            Ok(sc) => sc,
            Err(e) => {
                return RunResult {
                    tuned: None,
                    summary: Vec::new(),
                    error: Some(e.lines().next().unwrap_or("").to_owned()),
                    objective: f64::INFINITY,
                };
            }
        };
        let traj = run::run(&sc, &mut |_| {});
        let summary = run::summarize(&sc, &traj);
        let objective = match (&traj.error, objective) {
            (Some(_), _) => f64::INFINITY,
            (None, Some(name)) => {
                objective_value(&sc, &traj, &summary, name).unwrap_or(f64::INFINITY)
            }
            (None, None) => f64::NAN,
        };
        RunResult {
            tuned: sc.tuned.map(|t| t.1),
            summary,
            error: traj.error.clone(),
            objective,
        }
    }
}

/// Checks that `name` is a summary entry of the scenario.
pub fn check_objective(sc: &Scenario, name: &str) -> Result<usize, String> {
    sc.summary.iter().position(|s| s.name == name).ok_or_else(|| {
        let names: Vec<&str> = sc.summary.iter().map(|s| s.name.as_str()).collect();
        format!(
            "the objective `{name}` is not a summary entry of scenario `{}`; summary entries: {}",
            sc.name,
            if names.is_empty() {
                "(none: add a `summary` to the scenario)".to_owned()
            } else {
                names.join(", ")
            }
        )
    })
}

/// The value of a summary entry as an objective to minimize. A time measure that has no
/// value (the output has not settled within the record) counts as the window's length
/// times the ratio of the output's largest value in the window's last 5 % (at least 1 s)
/// to the threshold: at least the window, growing with what is left, and equal to the
/// window where it just settles, so the search sees a slope instead of a plateau.
pub fn objective_value(
    sc: &Scenario,
    traj: &Trajectory,
    summary: &[SummaryValue],
    name: &str,
) -> Result<f64, String> {
    let k = check_objective(sc, name)?;
    if let Some(v) = summary[k].value {
        return Ok(v);
    }
    let s = &sc.summary[k];
    let end = traj.t.last().copied().unwrap_or(s.from);
    let window = (end - s.from).max(0.0);
    let margin = (0.05 * window).max(1.0);
    let after = |t: f64| t >= s.from - 1e-12;
    let peak = traj
        .t
        .iter()
        .zip(&traj.rows)
        .filter(|(t, _)| after(**t))
        .fold(0.0f64, |p, (_, r)| p.max(r[s.output].abs()));
    let last = traj.rows.last().map_or(0.0, |r| r[s.output]);
    let tail = |f: &dyn Fn(f64) -> f64| {
        traj.t
            .iter()
            .zip(&traj.rows)
            .filter(|(t, _)| after(**t) && **t >= end - margin)
            .fold(0.0f64, |p, (_, r)| p.max(f(r[s.output])))
    };
    let ratio = match s.measure {
        Measure::Peak => return Ok(peak),
        Measure::Settling(threshold) => tail(&|v| v.abs()) / threshold,
        Measure::Decay(fraction) => tail(&|v| v.abs()) / (fraction * peak),
        Measure::Steady(tol) => tail(&|v| (v - last).abs()) / tol,
    };
    Ok(window * ratio.max(1.0))
}
