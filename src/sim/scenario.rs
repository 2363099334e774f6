//! Scenario files (`scenarios/*.yaml`): which model, parameter overrides, initial state,
//! driven coordinates (formulas of `t`), inputs (formulas of `t` and the state), events
//! (impulses at named points, finite load pulses), duration, output step, integrator,
//! outputs, summary measures and the plot. Errors are located like model errors.

use std::path::Path;
use std::sync::Arc;

use kanegen_frontend::diagnostics::{ModelError, ModelErrors, Span, list, stem};
use kanegen_frontend::schema::{Fields, Formula, Reader};
use kanegen_frontend::symbolic::{Expr, ExprArena};
use kanegen_frontend::yaml::{self, Value, Yaml};
use kanegen_models::Model;

use super::integrate::Method;
use crate::formulas::Formulas;
use crate::resonance::{Request, Root, parse_ratio};
use crate::source::Solver;

/// A driven coordinate: its formula and the formula's first two time derivatives.
#[derive(Clone, Debug)]
pub struct Driven {
    /// Coordinate index.
    pub coord: usize,
    /// q(t), q̇(t), q̈(t).
    pub exprs: [Expr; 3],
    /// The formula as written (for messages).
    pub text: String,
}

/// An event.
#[derive(Clone, Debug, PartialEq)]
pub enum Event {
    /// An instantaneous impulse at a named point.
    Impulse {
        /// Time.
        t: f64,
        /// Point index.
        point: usize,
        /// Body whose frame gives the direction (`None`: ground).
        frame: Option<usize>,
        /// Unit direction, in that frame.
        direction: [f64; 3],
        /// Momentum magnitude, N s.
        magnitude: f64,
    },
    /// Inputs held at constant values during `[t, t + duration)`.
    Pulse {
        /// Start.
        t: f64,
        /// Duration.
        duration: f64,
        /// (input index, value).
        inputs: Vec<(usize, f64)>,
    },
}

/// A quantity written to the CSV.
#[derive(Clone, Debug, PartialEq)]
pub enum Output {
    /// A coordinate.
    Coord(usize),
    /// A speed (a coordinate rate, or a body speed), by speed index.
    Rate(usize),
    /// A dependent speed of a nonholonomic constraint, by constraint index.
    Dependent(usize),
    /// A component of a named point's position (point, axis).
    Position(usize, usize),
    /// A component of a named point's velocity.
    Velocity(usize, usize),
    /// A component of a body's angular velocity in the ground frame (body, axis).
    AngularVelocity(usize, usize),
    /// Kinetic energy.
    Kinetic,
    /// Potential energy.
    Potential,
    /// Kinetic plus potential energy.
    Energy,
    /// The generalized force a driven coordinate's drive supplies.
    Effort(usize),
    /// A coordinate's acceleration.
    Acceleration(usize),
    /// A component of a named point's acceleration in the ground frame.
    PointAcceleration(usize, usize),
    /// An input's value (from its formula, a load pulse, or 0).
    Input(usize),
    /// A formula of the scenario (of `t`, the state and the parameters).
    Formula(Expr),
    /// The generalized force of the force elements on a coordinate (its springs,
    /// dampers, modal stiffness and `forces` entries).
    CoordinateForce(usize),
}

/// A summary measure over one output after a time.
#[derive(Clone, Debug, PartialEq)]
pub enum Measure {
    /// Largest |value| and when.
    Peak,
    /// Time (from `from`) after which |value| stays below the threshold until the end
    /// (no value when it is still above in the last 5 % of the window, at least 1 s).
    Settling(f64),
    /// Time (from `from`) after which |value| stays below the fraction of its peak (the
    /// envelope has decayed by `1 − fraction`).
    Decay(f64),
    /// Time (from `from`) after which the value stays within the tolerance of its final
    /// value (a velocity that settles to a drift, such as a free base's).
    Steady(f64),
}

/// One summary entry.
#[derive(Clone, Debug, PartialEq)]
pub struct Summary {
    /// Name in the report.
    pub name: String,
    /// Output index.
    pub output: usize,
    /// What to measure.
    pub measure: Measure,
    /// Measured from this time on.
    pub from: f64,
}

/// A validated scenario.
pub struct Scenario {
    /// File stem.
    pub name: String,
    /// The model, served by the solver the scenario was read for.
    pub model: Arc<dyn Model>,
    /// Parameter values (defaults with overrides; the tuned parameter's value once the
    /// `tune` section has run).
    pub params: Vec<f64>,
    /// Initial coordinates (driven ones are overwritten by their formulas).
    pub q0: Vec<f64>,
    /// Initial rates.
    pub qd0: Vec<f64>,
    /// Formulas of driven coordinates and inputs, of `(t, q, q̇)` and the parameters.
    pub formulas: Formulas,
    /// Driven coordinates.
    pub driven: Vec<Driven>,
    /// Inputs given by formulas: (input index, formula).
    pub inputs: Vec<(usize, Expr)>,
    /// The text of each of `inputs`' formulas, in the same order (for messages).
    pub input_texts: Vec<String>,
    /// Events, by time.
    pub events: Vec<Event>,
    /// End time (start is 0).
    pub duration: f64,
    /// Output sampling step.
    pub output_step: f64,
    /// Integrator.
    pub method: Method,
    /// Outputs, with their CSV names.
    pub outputs: Vec<(String, Output)>,
    /// The unit of each output, in `outputs` order (empty when unknown): from the model's
    /// coordinate and input units, SI for points and energies, a formula's `unit`.
    pub units: Vec<String>,
    /// Summary measures.
    pub summary: Vec<Summary>,
    /// Outputs drawn in the plot (indices).
    pub plot: Vec<usize>,
    /// The plot's panels when the file groups its outputs (`plot: [[u1, s], [q1]]`);
    /// empty: a panel per unit.
    pub plot_groups: Vec<Vec<usize>>,
    /// The `tune` section, as read. Reading does not tune: the analysis does, before a
    /// run (`kanegen::analysis::study::apply_tune`).
    pub tune: Option<TuneSpec>,
    /// The parameter tuned by the `tune` section and its value, once it has run.
    pub tuned: Option<(usize, f64)>,
    /// The scenario's own parameters (`define`), with their values (overrides applied):
    /// formulas of the scenario use them beside the model's.
    pub defined: Vec<(String, f64)>,
    /// The `optimize` section.
    pub optimize: Option<OptimizeSpec>,
}

/// The `tune` section: a parameter to set for an internal resonance before the run, at
/// the scenario's parameter values, about the rest state `q = q̇ = 0`.
#[derive(Clone, Debug)]
pub struct TuneSpec {
    /// The tuning problem.
    pub request: Request,
    /// Locked coordinates (`None`: those without stiffness).
    pub lock: Option<Vec<usize>>,
    /// Where the section is (for the errors of the tuning).
    pub span: Span,
}

/// How a scenario is read.
#[derive(Clone, Default)]
pub struct Options {
    /// Parameter values overriding the file's (for optimization and sweeps: formulas and
    /// tuning see the overridden values).
    pub overrides: Vec<(String, f64)>,
    /// The solver of the scenario's model (`None`: the generated code when the model is
    /// built in, else the generic solver).
    pub solver: Option<Solver>,
    /// The model, already resolved (a study reads its file many times): the file's
    /// `model` field is then not resolved again.
    pub model: Option<Arc<dyn Model>>,
}

/// The `optimize` section: the search that `kanegen optimize` runs by default.
#[derive(Clone, Debug, Default)]
pub struct OptimizeSpec {
    /// Parameters searched, with their bounds.
    pub parameters: Vec<(String, f64, f64)>,
    /// The summary entry minimized.
    pub objective: Option<String>,
    /// Swarm size.
    pub swarm: Option<usize>,
    /// Iterations.
    pub iterations: Option<usize>,
    /// Random seed.
    pub seed: Option<u64>,
}

const FIELDS: &[&str] = &[
    "description",
    "model",
    "parameters",
    "define",
    "initial",
    "driven",
    "inputs",
    "events",
    "duration",
    "output_step",
    "integrator",
    "outputs",
    "summary",
    "plot",
    "tune",
    "optimize",
];

/// Most output samples a run may write.
const MAX_SAMPLES: f64 = 1e7;
/// Most fixed steps a run may take.
const MAX_RK4_STEPS: f64 = 1e8;
/// The smallest relative tolerance of `dopri5`: about 50 units of rounding; below it the
/// error estimate is rounding noise and the step collapses.
const MIN_RTOL: f64 = 1e-14;
/// The largest relative tolerance of `dopri5`: above it there is no accuracy left.
const MAX_RTOL: f64 = 0.1;

struct Ctx {
    r: Reader,
    model: Arc<dyn Model>,
    overrides: Vec<(String, f64)>,
}

impl Ctx {
    fn number(&mut self, y: &Yaml, path: &str) -> Option<f64> {
        let f = self.r.formula(y, path)?;
        // YAML's special floats: say what they are instead of failing to parse `.`.
        let special = f.text.trim_start_matches(['+', '-']).to_ascii_lowercase();
        if matches!(special.as_str(), ".nan" | ".inf") {
            self.r.error(
                ModelError::new(
                    format!("`{}` is not a finite number", f.text),
                    Some(f.span.clone()),
                    path,
                )
                .help("give a finite number"),
            );
            return None;
        }
        let mut a = ExprArena::new();
        match a.parse_with(&f.text, |_: &str, _: &mut ExprArena| None) {
            Ok(e) => {
                let v = a.eval(e, &[]);
                if v.is_finite() {
                    Some(v)
                } else {
                    self.r.error(ModelError::new(
                        format!("`{}` is not finite", f.text),
                        Some(f.span.clone()),
                        path,
                    ));
                    None
                }
            }
            Err(pe) => {
                let at = f.span_at(pe.offset, pe.len);
                self.r.error(
                    ModelError::new(format!("`{}`: {}", f.shown(), pe.message), Some(at), path)
                        .label("here"),
                );
                None
            }
        }
    }

    fn coord(&mut self, name: &str, y: &Yaml, path: &str) -> Option<usize> {
        let i = self.model.coordinates().iter().position(|c| *c == name);
        if i.is_none() {
            self.r.error(
                ModelError::new(
                    format!(
                        "`{name}` is not a coordinate of model `{}`",
                        self.model.name()
                    ),
                    Some(y.span.clone()),
                    path,
                )
                .help(format!("coordinates: {}", list(self.model.coordinates()))),
            );
        }
        i
    }
}

impl Scenario {
    /// The names a sweep or a search may set: the model's parameters, then the scenario's
    /// own (`define`).
    pub fn parameter_names(&self) -> Vec<&str> {
        (self.model.parameters().iter().copied())
            .chain(self.defined.iter().map(|(n, _)| n.as_str()))
            .collect()
    }

    /// The values of [`Scenario::parameter_names`], as the scenario's formulas take them.
    pub fn formula_parameters(&self) -> Vec<f64> {
        (self.params.iter().copied())
            .chain(self.defined.iter().map(|d| d.1))
            .collect()
    }
}

/// Reads a scenario file; `origin` names it in messages. Its `tune` section is read, not
/// run (see [`Scenario::tune`]).
pub fn load(src: &str, origin: &str) -> Result<Scenario, ModelErrors> {
    load_with_options(src, origin, &Options::default())
}

/// Reads a scenario file with parameter values overriding the file's (for optimization
/// and sweeps: formulas and tuning see the overridden values).
pub fn load_with(
    src: &str,
    origin: &str,
    overrides: &[(String, f64)],
) -> Result<Scenario, ModelErrors> {
    load_with_options(
        src,
        origin,
        &Options {
            overrides: overrides.to_vec(),
            ..Options::default()
        },
    )
}

/// Whether a scenario's `model` is a file path rather than a built-in model's name.
fn is_path(text: &str) -> bool {
    text.ends_with(".yaml") || text.ends_with(".yml") || text.contains('/') || text.contains('\\')
}

/// Reads a scenario file as `options` say. A `model` that is a path (it ends in `.yaml` or
/// `.yml`, or has a `/`) is relative to the scenario file's folder.
pub fn load_with_options(
    src: &str,
    origin: &str,
    options: &Options,
) -> Result<Scenario, ModelErrors> {
    let fail = |errors: Vec<ModelError>| ModelErrors::new(origin, src, errors);
    let root = yaml::parse(src).map_err(|e| {
        if e.message.starts_with("the file is empty") {
            fail(vec![ModelError::new(
                "the file is empty: a scenario needs at least `model` and `duration`",
                None,
                "",
            )])
        } else {
            fail(vec![*e])
        }
    })?;
    let mut r = Reader {
        top: "the scenario",
        ..Reader::default()
    };
    let Some(top) = r.map(&root, "", FIELDS, &["model", "duration"]) else {
        return Err(fail(r.errors));
    };
    let model = match &options.model {
        Some(m) => m.clone(),
        None => match model_field(&mut r, top.get("model"), origin, options.solver) {
            Some(m) => m,
            None => return Err(fail(r.errors)),
        },
    };
    let mut cx = Ctx {
        r,
        model,
        overrides: options.overrides.clone(),
    };
    let scenario = read(&mut cx, &top, origin);
    if !cx.r.errors.is_empty() {
        return Err(fail(cx.r.errors));
    }
    scenario.ok_or_else(|| {
        fail(vec![ModelError::new(
            "the scenario could not be read",
            None,
            "",
        )])
    })
}

/// The scenario's model: a built-in model's name, or the path of a model file relative to
/// the scenario's folder, served by `solver`.
fn model_field(
    r: &mut Reader,
    y: Option<&Yaml>,
    origin: &str,
    solver: Option<Solver>,
) -> Option<Arc<dyn Model>> {
    let y = y?;
    let text = match &y.value {
        Value::Scalar { text, .. } if is_path(text) => text.clone(),
        _ => {
            let n = r.name(y, "model")?;
            if kanegen_models::find(&n.text).is_none() {
                let names: Vec<&str> = kanegen_models::MODELS.iter().map(|m| m.name()).collect();
                r.error(
                    ModelError::new(
                        format!("unknown model `{}`", n.text),
                        Some(n.span.clone()),
                        "model",
                    )
                    .help(format!(
                        "built-in models: {}; or the path of a model file (relative to the scenario's folder)",
                        list(&names)
                    )),
                );
                return None;
            }
            n.text
        }
    };
    let arg = match Path::new(origin).parent() {
        Some(dir) if is_path(&text) && Path::new(&text).is_relative() => {
            dir.join(&text).to_string_lossy().into_owned()
        }
        _ => text,
    };
    match crate::source::resolve_model(&arg, solver) {
        Ok(m) => Some(m),
        Err(e) => {
            // A model file's own errors come rendered, located in that file: shown as they
            // are, then where the scenario names the model.
            let e = e.strip_prefix("error: ").unwrap_or(&e).trim_end();
            r.error(ModelError::new(e, Some(y.span.clone()), "model").label("the model"));
            None
        }
    }
}

/// Reads a scenario's fields, section by section, in the order of their errors.
fn read(cx: &mut Ctx, top: &Fields<'_>, origin: &str) -> Option<Scenario> {
    let m = cx.model.clone();
    let defined = read_defined(cx, top);
    let (params, set_in_file) = read_parameters(cx, top, &defined);
    let tune = match top.get("tune") {
        Some(y) => read_tune(cx, y, &set_in_file),
        None => None,
    };
    check_parameters(cx, top, &params);
    let optimize = top
        .get("optimize")
        .and_then(|y| read_optimize(cx, y, &defined));
    let (duration, output_step, event_window) = read_timing(cx, top);
    let (q0, qd0, given) = read_initial(cx, top);
    // Formulas see t, the coordinates and rates, and the parameters (whose values are
    // given at each evaluation: a tuned parameter gets its value after reading).
    let names: Vec<&str> = (m.parameters().iter().copied())
        .chain(defined.iter().map(|(n, _)| n.as_str()))
        .collect();
    let mut formulas = Formulas::new(m.coordinates(), 0, &names);
    let driven = read_driven(cx, top, &mut formulas);
    if !driven.is_empty() && !m.dependent_speeds().is_empty() {
        cx.r.error(ModelError::new(
            format!(
                "model `{}` has constraints: driving its coordinates is not supported",
                m.name()
            ),
            top.get("driven").map(|y| y.span.clone()),
            "driven",
        ));
    }
    check_initial_not_driven(cx, &given, &driven);
    let (inputs, input_texts) = read_inputs(cx, top, &mut formulas);
    let events = read_events(cx, top, event_window);
    let method = match top.get("integrator") {
        None => Method::Dopri5 {
            rtol: 1e-9,
            atol: 1e-12,
        },
        Some(y) => read_method(cx, y)?,
    };
    check_work_bounds(cx, top, duration, output_step, method);
    let (outputs, units) = read_outputs(cx, top, &driven, &mut formulas);
    let summary = read_summary(cx, top, &outputs, duration)?;
    let (plot, plot_groups) = read_plot(cx, top, &outputs);
    Some(Scenario {
        name: stem(origin),
        model: m,
        params,
        q0,
        qd0,
        formulas,
        driven,
        inputs,
        input_texts,
        events,
        duration,
        output_step,
        method,
        outputs,
        units,
        summary,
        plot,
        plot_groups,
        tune,
        tuned: None,
        optimize,
        defined,
    })
}

/// The parameter values (the model's defaults, the file's `parameters`, then the
/// command line's overrides) and the names the file sets.
/// Whether a scenario parameter cannot take `name`: the time, the constant `pi`, the
/// words of conditions and the functions of the formula language.
fn not_definable(name: &str) -> bool {
    ["t", "pi", "and", "or"].contains(&name) || kanegen_frontend::symbolic::parse::is_function(name)
}

/// The `define` section: the scenario's own parameters, numbers (or formulas of numbers)
/// under names that the model does not use; overrides (sweeps, optimization) apply.
fn read_defined(cx: &mut Ctx, top: &Fields<'_>) -> Vec<(String, f64)> {
    let m = cx.model.clone();
    let mut defined: Vec<(String, f64)> = Vec::new();
    let Some(y) = top.get("define") else {
        return defined;
    };
    let Some(entries) = cx.r.map_any(y, "define") else {
        return defined;
    };
    for (k, key, v) in entries {
        let path = format!("define.{k}");
        let Some(name) = cx.r.name(&key, &path) else {
            continue;
        };
        let clash = if not_definable(&k) {
            Some("a name of the formula language".to_owned())
        } else if m.parameters().contains(&k.as_str()) {
            Some(format!(
                "a parameter of model `{}` (set it under `parameters`)",
                m.name()
            ))
        } else if m.inputs().contains(&k.as_str()) {
            Some(format!("an input of model `{}`", m.name()))
        } else if m
            .coordinates()
            .iter()
            .any(|c| *c == k || format!("{c}_d") == k)
        {
            Some(format!(
                "a coordinate of model `{}` or the rate of one",
                m.name()
            ))
        } else {
            None
        };
        if let Some(what) = clash {
            cx.r.error(
                ModelError::new(
                    format!("`{k}` cannot be defined: it is {what}"),
                    Some(name.span.clone()),
                    path,
                )
                .label("taken")
                .help("give the scenario's parameter another name"),
            );
            continue;
        }
        if let Some(x) = cx.number(&v, &path) {
            defined.push((k, x));
        }
    }
    for (name, v) in &cx.overrides {
        if let Some(d) = defined.iter_mut().find(|d| d.0 == *name)
            && v.is_finite()
        {
            d.1 = *v;
        }
    }
    defined
}

fn read_parameters(
    cx: &mut Ctx,
    top: &Fields<'_>,
    defined: &[(String, f64)],
) -> (Vec<f64>, Vec<String>) {
    let m = cx.model.clone();
    let mut params = m.default_parameters();
    if let Some(y) = top.get("parameters")
        && let Some(entries) = cx.r.map_any(y, "parameters")
    {
        for (k, key, v) in entries {
            let path = format!("parameters.{k}");
            match m.parameters().iter().position(|p| *p == k) {
                Some(i) => {
                    if let Some(x) = cx.number(&v, &path) {
                        params[i] = x;
                    }
                }
                None => cx.r.error(
                    ModelError::new(
                        format!("`{k}` is not a parameter of model `{}`", m.name()),
                        Some(key.span.clone()),
                        path,
                    )
                    .help(format!("parameters: {}", list(m.parameters()))),
                ),
            }
        }
    }
    let mut set_in_file = Vec::new();
    if let Some(y) = top.get("parameters")
        && let Value::Map(entries) = &y.value
    {
        for (k, _) in entries {
            if let Value::Scalar { text, .. } = &k.value {
                set_in_file.push(text.clone());
            }
        }
    }
    for (name, v) in cx.overrides.clone() {
        match m.parameters().iter().position(|p| *p == name) {
            None if defined.iter().any(|d| d.0 == name) && v.is_finite() => {}
            Some(i) if v.is_finite() => params[i] = v,
            Some(_) => cx.r.error(ModelError::new(
                format!("the value of parameter `{name}` is not finite"),
                None,
                "parameters",
            )),
            None => cx.r.error(
                ModelError::new(
                    format!("`{name}` is not a parameter of model `{}`", m.name()),
                    None,
                    "parameters",
                )
                .help(format!("parameters: {}", list(m.parameters()))),
            ),
        }
    }
    (params, set_in_file)
}

/// The model's own checks (positive masses, points inside beams, …) at these values.
fn check_parameters(cx: &mut Ctx, top: &Fields<'_>, params: &[f64]) {
    let m = cx.model.clone();
    if let Err(e) = crate::source::check_parameters(
        m.source(),
        m.origin(),
        m.parameters(),
        &m.default_parameters(),
        params,
    ) {
        cx.r.error(ModelError::new(
            e,
            top.get("parameters").map(|y| y.span.clone()),
            "parameters",
        ));
    }
}

/// `(duration, output_step, the window in which events may fall)`.
fn read_timing(cx: &mut Ctx, top: &Fields<'_>) -> (f64, f64, f64) {
    // A missing or unreadable duration has its own error; checks that depend on it are
    // skipped rather than repeated as consequences.
    let duration_read = top.get("duration").and_then(|y| cx.number(y, "duration"));
    if let Some(d) = duration_read
        && d <= 0.0
    {
        cx.r.error(ModelError::new(
            "`duration` must be positive",
            top.get("duration").map(|y| y.span.clone()),
            "duration",
        ));
    }
    let duration = duration_read.unwrap_or(0.0);
    let event_window = duration_read.filter(|d| *d > 0.0).unwrap_or(f64::INFINITY);
    let output_step = match top.get("output_step") {
        Some(y) => cx.number(y, "output_step").unwrap_or(0.01),
        None => 0.01,
    };
    if output_step <= 0.0 {
        cx.r.error(ModelError::new(
            "`output_step` must be positive",
            top.get("output_step").map(|y| y.span.clone()),
            "output_step",
        ));
    }
    (duration, output_step, event_window)
}

/// An initial value given in the file: the coordinate, whether it is a rate, the key's
/// text, span and field path.
struct Given {
    coord: usize,
    rate: bool,
    key: String,
    span: Span,
    path: String,
}

/// Initial coordinates and rates (`NAME` and `NAME_d`); zero where not given. Also the
/// entries given, for the check against the driven coordinates.
fn read_initial(cx: &mut Ctx, top: &Fields<'_>) -> (Vec<f64>, Vec<f64>, Vec<Given>) {
    let m = cx.model.clone();
    let n = m.coordinates().len();
    let (mut q0, mut qd0) = (vec![0.0; n], vec![0.0; m.speeds().len()]);
    let mut given = Vec::new();
    if let Some(y) = top.get("initial")
        && let Some(entries) = cx.r.map_any(y, "initial")
    {
        for (k, key, v) in entries {
            let path = format!("initial.{k}");
            // A speed of its own (a body angular velocity), by name.
            if let Some(s) =
                (m.speeds().iter()).position(|s| *s == k && !m.coordinates().contains(s))
            {
                if let Some(x) = cx.number(&v, &path) {
                    qd0[s] = x;
                }
                continue;
            }
            let (name, rate) = match k.strip_suffix("_d") {
                Some(base) if m.coordinates().contains(&base) => (base.to_owned(), true),
                _ => (k.clone(), false),
            };
            if let Some(i) = cx.coord(&name, &key, &path)
                && let Some(x) = cx.number(&v, &path)
            {
                let speed = m.speeds().iter().position(|s| *s == name);
                if rate && speed.is_none() {
                    cx.r.error(
                        ModelError::new(
                            format!(
                                "the rate of `{name}` is not a speed of model `{}`: give its joint's speeds",
                                m.name()
                            ),
                            Some(key.span.clone()),
                            path.clone(),
                        )
                        .help(format!("speeds: {}", list(m.speeds()))),
                    );
                } else if let (true, Some(k)) = (rate, speed) {
                    qd0[k] = x
                } else {
                    q0[i] = x
                }
                given.push(Given {
                    coord: i,
                    rate,
                    key: k.clone(),
                    span: key.span.clone(),
                    path,
                });
            }
        }
    }
    (q0, qd0, given)
}

/// A driven coordinate takes its initial value and rate from its formula: one given in
/// `initial` as well would be dropped, so it is refused.
fn check_initial_not_driven(cx: &mut Ctx, given: &[Given], driven: &[Driven]) {
    let m = cx.model.clone();
    for g in given {
        if driven.iter().any(|d| d.coord == g.coord) {
            let c = m.coordinates()[g.coord];
            let what = if g.rate { "rate" } else { "value" };
            cx.r.error(
                ModelError::new(
                    format!(
                        "`{c}` is driven, its initial {what} comes from its formula (`{}` is given here too)",
                        g.key
                    ),
                    Some(g.span.clone()),
                    g.path.clone(),
                )
                .help(format!("remove `{}` from `initial`, or `{c}` from `driven`", g.key)),
            );
        }
    }
}

/// A formula of the scenario, or its located error.
fn parse_formula(cx: &mut Ctx, formulas: &mut Formulas, f: &Formula) -> Option<Expr> {
    match formulas.parse(&f.text) {
        Ok(e) => Some(e),
        Err(pe) => {
            let at = f.span_at(pe.offset, pe.len);
            cx.r.error(
                ModelError::new(format!("in formula `{}`: {}", f.shown(), pe.message), Some(at), f.path.clone())
                    .label("here")
                    .help("formulas may use `t`, the coordinates, their rates `NAME_d` and the parameters"),
            );
            None
        }
    }
}

/// Driven coordinates: formulas of `t` with their first two derivatives.
fn read_driven(cx: &mut Ctx, top: &Fields<'_>, formulas: &mut Formulas) -> Vec<Driven> {
    let mut driven = Vec::new();
    if let Some(y) = top.get("driven")
        && let Some(entries) = cx.r.map_any(y, "driven")
    {
        let t = formulas.time();
        for (k, key, v) in entries {
            let path = format!("driven.{k}");
            let Some(i) = cx.coord(&k, &key, &path) else {
                continue;
            };
            let Some(f) = cx.r.formula(&v, &path) else {
                continue;
            };
            let Some(e) = parse_formula(cx, formulas, &f) else {
                continue;
            };
            let state: Vec<_> = formulas
                .arena
                .free_symbols(e)
                .into_iter()
                .filter(|&s| formulas.is_state(s))
                .collect();
            if !state.is_empty() {
                cx.r.error(ModelError::new(
                    format!(
                        "a driven coordinate is a formula of `t` only; `{}` uses the state",
                        f.text
                    ),
                    Some(f.span.clone()),
                    path,
                ));
                continue;
            }
            // Its rate and acceleration must exist: no jump of the value or of the rate.
            if let Err(rough) = formulas.arena.check_drivable(e, t) {
                let at = match call_offset(&f.text, rough.function) {
                    Some(i) => f.span_at(i, rough.function.len()),
                    None => f.span.clone(),
                };
                cx.r.error(
                    ModelError::new(
                        format!("in formula `{}`: {}", f.shown(), rough.message),
                        Some(at),
                        path,
                    )
                    .label("here")
                    .help("a driven coordinate's value and rate must be continuous in t (its rate and acceleration are their derivatives); jumps and kinks are fine in `inputs`"),
                );
                continue;
            }
            let d1 = formulas.arena.diff(e, t);
            let d2 = formulas.arena.diff(d1, t);
            driven.push(Driven {
                coord: i,
                exprs: [e, d1, d2],
                text: f.text.clone(),
            });
        }
    }
    driven
}

/// Byte offset of the first call of function `name` in a formula's text (the name as a
/// whole word, followed by `(`).
fn call_offset(text: &str, name: &str) -> Option<usize> {
    let word = |c: char| c.is_ascii_alphanumeric() || c == '_';
    text.match_indices(name).map(|(i, _)| i).find(|&i| {
        let before = text[..i].chars().next_back();
        let after = text[i + name.len()..].trim_start();
        !before.is_some_and(word) && after.starts_with('(')
    })
}

/// Inputs as formulas of `t` and the state.
fn read_inputs(
    cx: &mut Ctx,
    top: &Fields<'_>,
    formulas: &mut Formulas,
) -> (Vec<(usize, Expr)>, Vec<String>) {
    let mut inputs = Vec::new();
    let mut texts = Vec::new();
    if let Some(y) = top.get("inputs")
        && let Some(entries) = cx.r.map_any(y, "inputs")
    {
        for (k, key, v) in entries {
            let path = format!("inputs.{k}");
            let Some(i) = input_index(cx, &k, &key, &path) else {
                continue;
            };
            if let Some(f) = cx.r.formula(&v, &path)
                && let Some(e) = parse_formula(cx, formulas, &f)
            {
                inputs.push((i, e));
                texts.push(f.text.clone());
            }
        }
    }
    (inputs, texts)
}

/// Events, in time order.
fn read_events(cx: &mut Ctx, top: &Fields<'_>, event_window: f64) -> Vec<Event> {
    let mut events = Vec::new();
    if let Some(y) = top.get("events")
        && let Some(items) = cx.r.list(y, "events")
    {
        let mut pulses = Vec::new();
        for (i, item) in items.iter().enumerate() {
            if let Some(e) = read_event(cx, item, &format!("events[{i}]"), event_window) {
                if let Event::Pulse { .. } = e {
                    pulses.push((i, events.len(), item));
                }
                events.push(e);
            }
        }
        check_pulses_overlap(cx, &events, &pulses);
    }
    events.sort_by(|a, b| event_time(a).total_cmp(&event_time(b)));
    events
}

/// Two load pulses holding the same input at the same time are refused (one would be
/// dropped), naming both. `pulses` are (index in the file, index in `events`, node).
fn check_pulses_overlap(cx: &mut Ctx, events: &[Event], pulses: &[(usize, usize, &Yaml)]) {
    // By start time; for each input, the pulse seen last that holds it (its end, its
    // index in `pulses`): a pulse that starts before that end overlaps it.
    let mut order: Vec<usize> = (0..pulses.len()).collect();
    let start = |k: usize| event_time(&events[pulses[k].1]);
    order.sort_by(|&a, &b| start(a).total_cmp(&start(b)).then(a.cmp(&b)));
    let mut holding: Vec<Option<(f64, usize)>> = vec![None; cx.model.inputs().len()];
    for k in order {
        let (i, e, item) = pulses[k];
        let Event::Pulse {
            t,
            duration,
            inputs,
        } = &events[e]
        else {
            continue;
        };
        for &(input, _) in inputs {
            if let Some((end, other)) = holding[input]
                && *t < end
            {
                let (a, b) = (pulses[other].0.min(i), pulses[other].0.max(i));
                let later = if pulses[other].0 > i {
                    pulses[other].2
                } else {
                    item
                };
                cx.r.error(
                    ModelError::new(
                        format!(
                            "load pulses `events[{a}]` and `events[{b}]` both hold input `{}` from t = {t} to {}: one would be dropped",
                            cx.model.inputs()[input],
                            end.min(t + duration)
                        ),
                        Some(
                            map_value(later, "load")
                                .and_then(|l| map_key(l, cx.model.inputs()[input]))
                                .unwrap_or(later)
                                .span
                                .clone(),
                        ),
                        format!("events[{b}].load.{}", cx.model.inputs()[input]),
                    )
                    .help("load pulses on one input must not overlap: merge them, or give them disjoint times"),
                );
            }
            let end = t + duration;
            if holding[input].is_none_or(|(e0, _)| end > e0) {
                holding[input] = Some((end, k));
            }
        }
    }
}

/// Bounded work: at most [`MAX_SAMPLES`] output samples and [`MAX_RK4_STEPS`] rk4 steps.
fn check_work_bounds(
    cx: &mut Ctx,
    top: &Fields<'_>,
    duration: f64,
    output_step: f64,
    method: Method,
) {
    // A step of 1e-300 would never finish.
    if duration > 0.0 && output_step > 0.0 && duration / output_step > MAX_SAMPLES {
        cx.r.error(
            ModelError::new(
                format!(
                    "`output_step` {output_step:e} gives {:.3e} samples over the duration {}; at most {MAX_SAMPLES:e}",
                    duration / output_step,
                    kanegen_frontend::diagnostics::num(duration)
                ),
                top.get("output_step").map(|y| y.span.clone()),
                "output_step",
            )
            .help("a larger output step (the integrator's own steps do not depend on it)"),
        );
    }
    if duration > 0.0 && output_step > duration {
        cx.r.error(
            ModelError::new(
                format!(
                    "`output_step` {output_step} is longer than the duration {duration}: the run would have one sample"
                ),
                top.get("output_step").map(|y| y.span.clone()),
                "output_step",
            )
            .help("an output step at most the duration"),
        );
    }
    if let Method::Rk4 { step } = method
        && duration > 0.0
        && step > duration
    {
        cx.r.error(
            ModelError::new(
                format!("the rk4 `step` {step} is longer than the duration {duration}"),
                top.get("integrator")
                    .map(|y| map_value(y, "step").unwrap_or(y).span.clone()),
                "integrator.step",
            )
            .help(
                "a step at most the duration (a fixed step is a fraction of the shortest period)",
            ),
        );
    }
    if let Method::Rk4 { step } = method
        && duration > 0.0
        && duration / step > MAX_RK4_STEPS
    {
        cx.r.error(
            ModelError::new(
                format!(
                    "the rk4 `step` {step:e} gives {:.3e} steps over the duration {}; at most {MAX_RK4_STEPS:e}",
                    duration / step,
                    kanegen_frontend::diagnostics::num(duration)
                ),
                top.get("integrator").map(|y| y.span.clone()),
                "integrator.step",
            )
            .help("a larger step, or `dopri5`, which chooses its steps"),
        );
    }
}

/// The named outputs (the coordinates when none are given).
fn read_outputs(
    cx: &mut Ctx,
    top: &Fields<'_>,
    driven: &[Driven],
    formulas: &mut Formulas,
) -> (Vec<(String, Output)>, Vec<String>) {
    let m = cx.model.clone();
    let mut outputs: Vec<(String, Output)> = Vec::new();
    let mut formula_units: Vec<(String, String)> = Vec::new();
    match top.get("outputs").and_then(|y| cx.r.list(y, "outputs")) {
        Some([]) => cx.r.error(
            ModelError::new(
                "`outputs` is empty: the run would record nothing but the time",
                top.get("outputs").map(|y| y.span.clone()),
                "outputs",
            )
            .help("list the outputs to record, or leave `outputs` out to record every coordinate"),
        ),
        Some(items) => {
            for (i, item) in items.iter().enumerate() {
                let path = format!("outputs[{i}]");
                let Some((name, o, unit)) = read_output(cx, item, &path, driven, formulas) else {
                    continue;
                };
                formula_units.extend(unit.map(|u| (name.clone(), u)));
                if outputs.iter().any(|(n, _)| *n == name) {
                    cx.r.error(ModelError::new(
                        format!("the output `{name}` is listed twice"),
                        Some(item.span.clone()),
                        path,
                    ));
                } else {
                    outputs.push((name, o));
                }
            }
        }
        None => {
            for (i, c) in m.coordinates().iter().enumerate() {
                outputs.push(((*c).to_owned(), Output::Coord(i)));
            }
        }
    }
    let units = output_units(m.as_ref(), &outputs, &formula_units);
    (outputs, units)
}

/// The index of the output `name`, or a located error listing the outputs.
fn find_output(
    cx: &mut Ctx,
    name: &str,
    y: &Yaml,
    path: &str,
    outputs: &[(String, Output)],
) -> Option<usize> {
    let i = outputs.iter().position(|(n, _)| n == name);
    if i.is_none() {
        let names: Vec<&str> = outputs.iter().map(|(n, _)| n.as_str()).collect();
        cx.r.error(
            ModelError::new(
                format!("`{name}` is not among the scenario's outputs"),
                Some(y.span.clone()),
                path,
            )
            .help(format!("outputs: {}", list(&names))),
        );
    }
    i
}

/// Summary measures of outputs; `None` when a measure's number cannot be read.
fn read_summary(
    cx: &mut Ctx,
    top: &Fields<'_>,
    outputs: &[(String, Output)],
    duration: f64,
) -> Option<Vec<Summary>> {
    let mut summary = Vec::new();
    if let Some(y) = top.get("summary")
        && let Some(items) = cx.r.list(y, "summary")
    {
        for (i, item) in items.iter().enumerate() {
            let path = format!("summary[{i}]");
            let Some(f) = cx.r.map(
                item,
                &path,
                &[
                    "name", "output", "peak", "settling", "decay", "steady", "from",
                ],
                &["output"],
            ) else {
                continue;
            };
            let Some(oy) = f.get("output") else { continue };
            let Some(oname) = cx.r.text(oy, &f.path("output")) else {
                continue;
            };
            let Some(output) = find_output(cx, &oname, oy, &f.path("output"), outputs) else {
                continue;
            };
            let from = f
                .get("from")
                .and_then(|y| cx.number(y, &f.path("from")))
                .unwrap_or(0.0);
            if duration > 0.0 && from >= duration {
                cx.r.error(
                    ModelError::new(
                        format!(
                            "the summary window starts at `from` {from}, not before the end of the run ({duration})"
                        ),
                        f.get("from").map(|y| y.span.clone()),
                        f.path("from"),
                    )
                    .label("outside the run")
                    .help(format!("a `from` below the duration {duration}")),
                );
                continue;
            }
            let measure = match (
                f.get("peak"),
                f.get("settling"),
                f.get("decay"),
                f.get("steady"),
            ) {
                (Some(y), None, None, None) => {
                    if cx.r.text(y, &f.path("peak")).as_deref() != Some("true") {
                        cx.r.error(
                            ModelError::new(
                                "`peak` is `true` or left out",
                                Some(y.span.clone()),
                                f.path("peak"),
                            )
                            .help("`peak: true` measures the largest magnitude of the output"),
                        );
                        continue;
                    }
                    Measure::Peak
                }
                (None, Some(y), None, None) => {
                    let threshold = cx.number(y, &f.path("settling"))?;
                    if !positive(cx, threshold, y, &f.path("settling"), "threshold") {
                        continue;
                    }
                    Measure::Settling(threshold)
                }
                (None, None, Some(y), None) => {
                    let fraction = cx.number(y, &f.path("decay"))?;
                    if !(fraction > 0.0 && fraction <= 1.0) {
                        cx.r.error(
                            ModelError::new(
                                format!(
                                    "`decay` {fraction} is not a fraction of the peak: it must be above 0 and at most 1"
                                ),
                                Some(y.span.clone()),
                                f.path("decay"),
                            )
                            .help("`decay: 0.5` is the time the envelope takes to fall by 50 %"),
                        );
                        continue;
                    }
                    Measure::Decay(fraction)
                }
                (None, None, None, Some(y)) => {
                    let tolerance = cx.number(y, &f.path("steady"))?;
                    if !positive(cx, tolerance, y, &f.path("steady"), "tolerance") {
                        continue;
                    }
                    Measure::Steady(tolerance)
                }
                _ => {
                    cx.r.error(ModelError::new(
                        "a summary entry is exactly one of `peak: true`, `settling: THRESHOLD`, `decay: FRACTION` or `steady: TOLERANCE`",
                        Some(item.span.clone()),
                        path,
                    ));
                    continue;
                }
            };
            let name = f
                .get("name")
                .and_then(|y| cx.r.text(y, &f.path("name")))
                .unwrap_or_else(|| {
                    format!(
                        "{oname}_{}",
                        match measure {
                            Measure::Peak => "peak",
                            Measure::Settling(_) => "settling",
                            Measure::Decay(_) => "decay",
                            Measure::Steady(_) => "steady",
                        }
                    )
                });
            if summary.iter().any(|s: &Summary| s.name == name) {
                cx.r.error(
                    ModelError::new(
                        format!("the summary name `{name}` is used twice"),
                        Some(item.span.clone()),
                        path,
                    )
                    .help("give the entries different `name`s"),
                );
                continue;
            }
            summary.push(Summary {
                name,
                output,
                measure,
                from,
            });
        }
    }
    Some(summary)
}

/// The plotted outputs (the first four when none are given).
fn read_plot(
    cx: &mut Ctx,
    top: &Fields<'_>,
    outputs: &[(String, Output)],
) -> (Vec<usize>, Vec<Vec<usize>>) {
    let mut plot = Vec::new();
    let mut groups: Vec<Vec<usize>> = Vec::new();
    let Some(items) = top.get("plot").and_then(|y| cx.r.list(y, "plot")) else {
        return ((0..outputs.len().min(4)).collect(), groups);
    };
    let grouped = items.iter().any(|y| matches!(y.value, Value::Seq(_)));
    for (i, item) in items.iter().enumerate() {
        let path = format!("plot[{i}]");
        // A name, or (in a grouped plot) a list of names: one panel.
        let names: Vec<(&Yaml, String)> = match &item.value {
            Value::Seq(inner) if !inner.is_empty() => inner
                .iter()
                .enumerate()
                .filter_map(|(k, y)| cx.r.text(y, &format!("{path}[{k}]")).map(|n| (y, n)))
                .collect(),
            Value::Seq(_) => {
                cx.r.error(ModelError::new(
                    "an empty panel: a group of `plot` lists one output at least",
                    Some(item.span.clone()),
                    path,
                ));
                continue;
            }
            _ if grouped => {
                cx.r.error(
                    ModelError::new(
                        "a grouped `plot` is a list of panels, each a list of outputs",
                        Some(item.span.clone()),
                        path,
                    )
                    .help("write `[NAME]` for a panel of one output"),
                );
                continue;
            }
            _ => {
                cx.r.text(item, &path)
                    .map(|n| (item, n))
                    .into_iter()
                    .collect()
            }
        };
        let mut panel = Vec::new();
        for (y, name) in names {
            let Some(k) = find_output(cx, &name, y, &path, outputs) else {
                continue;
            };
            if plot.contains(&k) {
                cx.r.error(ModelError::new(
                    format!("`{name}` is plotted twice"),
                    Some(y.span.clone()),
                    path.clone(),
                ));
            }
            plot.push(k);
            panel.push(k);
        }
        if grouped {
            groups.push(panel);
        }
    }
    (plot, groups)
}

/// Reads the `tune` section (without tuning).
fn read_tune(cx: &mut Ctx, y: &Yaml, set_in_file: &[String]) -> Option<TuneSpec> {
    let f = cx.r.map(
        y,
        "tune",
        &["parameter", "ratio", "lock", "pair", "range", "root"],
        &["parameter", "ratio"],
    )?;
    let param = read_tuned_parameter(cx, f.get("parameter")?, set_in_file)?;
    let ry = f.get("ratio")?;
    let rtext = cx.r.text(ry, "tune.ratio")?;
    let ratio = match parse_ratio(&rtext) {
        Ok(r) => r,
        Err(e) => {
            cx.r.error(ModelError::new(e, Some(ry.span.clone()), "tune.ratio"));
            return None;
        }
    };
    let lock = match f.get("lock") {
        None => None,
        Some(ly) => {
            let items = cx.r.list(ly, "tune.lock")?;
            let mut idx = Vec::new();
            for (i, item) in items.iter().enumerate() {
                let path = format!("tune.lock[{i}]");
                let n = cx.r.name(item, &path)?;
                idx.push(cx.coord(&n.text, item, &path)?);
            }
            Some(idx)
        }
    };
    let pair = match f.get("pair") {
        None => (0, 1),
        Some(py) => read_pair(cx, py)?,
    };
    let range = match f.get("range") {
        None => None,
        Some(ry) => Some(read_bounds(cx, ry, "tune.range", "`tune.range`")?),
    };
    let root = match f.get("root") {
        None => Root::Largest,
        Some(ry) => read_root(cx, ry)?,
    };
    Some(TuneSpec {
        request: Request {
            param,
            ratio,
            pair,
            range,
            root,
        },
        lock,
        span: y.span.clone(),
    })
}

/// `tune.parameter`: a parameter of the model that is not also given a value.
fn read_tuned_parameter(cx: &mut Ctx, py: &Yaml, set_in_file: &[String]) -> Option<usize> {
    let m = cx.model.clone();
    let pname = cx.r.name(py, "tune.parameter")?;
    let Some(param) = m.parameters().iter().position(|p| *p == pname.text) else {
        cx.r.error(
            ModelError::new(
                format!(
                    "`{}` is not a parameter of model `{}`",
                    pname.text,
                    m.name()
                ),
                Some(pname.span.clone()),
                "tune.parameter",
            )
            .help(format!("parameters: {}", list(m.parameters()))),
        );
        return None;
    };
    if set_in_file.contains(&pname.text) || cx.overrides.iter().any(|o| o.0 == pname.text) {
        cx.r.error(
            ModelError::new(
                format!(
                    "`{}` is tuned here, so it cannot also be given a value",
                    pname.text
                ),
                Some(pname.span.clone()),
                "tune.parameter",
            )
            .help(
                "remove it from `parameters` (or from the searched parameters), or remove `tune`",
            ),
        );
        return None;
    }
    Some(param)
}

/// `tune.pair`: two mode numbers (1-based), as 0-based indices.
fn read_pair(cx: &mut Ctx, py: &Yaml) -> Option<(usize, usize)> {
    let v = cx.r.formulas(py, "tune.pair", 2)?;
    let mut k = [0usize; 2];
    for (i, fm) in v.iter().enumerate() {
        match fm.text.trim().parse::<usize>() {
            Ok(x) if x >= 1 => k[i] = x - 1,
            _ => {
                cx.r.error(ModelError::new(
                    format!("`{}` is not a mode number (1, 2, …)", fm.text),
                    Some(fm.span.clone()),
                    "tune.pair",
                ));
                return None;
            }
        }
    }
    Some((k[0], k[1]))
}

/// `tune.root`: `largest` or `smallest`.
fn read_root(cx: &mut Ctx, ry: &Yaml) -> Option<Root> {
    match cx.r.text(ry, "tune.root")?.as_str() {
        "largest" => Some(Root::Largest),
        "smallest" => Some(Root::Smallest),
        other => {
            cx.r.error(
                ModelError::new(
                    format!("unknown root choice `{other}`"),
                    Some(ry.span.clone()),
                    "tune.root",
                )
                .help("use `largest` or `smallest`"),
            );
            None
        }
    }
}

/// Reads the `optimize` section.
fn read_optimize(cx: &mut Ctx, y: &Yaml, defined: &[(String, f64)]) -> Option<OptimizeSpec> {
    let m = cx.model.clone();
    let f = cx.r.map(
        y,
        "optimize",
        &["parameters", "objective", "swarm", "iterations", "seed"],
        &[],
    )?;
    let mut spec = OptimizeSpec::default();
    if let Some(py) = f.get("parameters") {
        for (k, key, v) in cx.r.map_any(py, "optimize.parameters")? {
            let path = format!("optimize.parameters.{k}");
            if !m.parameters().contains(&k.as_str()) && !defined.iter().any(|d| d.0 == k) {
                let mut names: Vec<&str> = m.parameters().to_vec();
                names.extend(defined.iter().map(|d| d.0.as_str()));
                cx.r.error(
                    ModelError::new(
                        format!(
                            "`{k}` is not a parameter of model `{}` nor of the scenario (`define`)",
                            m.name()
                        ),
                        Some(key.span.clone()),
                        path,
                    )
                    .help(format!("parameters: {}", list(&names))),
                );
                continue;
            }
            let Some((lo, hi)) = read_bounds(cx, &v, &path, &format!("bounds of `{k}`")) else {
                continue;
            };
            spec.parameters.push((k, lo, hi));
        }
    }
    if let Some(oy) = f.get("objective") {
        spec.objective = Some(cx.r.text(oy, "optimize.objective")?);
    }
    let count = |cx: &mut Ctx, key: &str| -> Option<u64> {
        let y = f.get(key)?;
        let path = format!("optimize.{key}");
        let x = cx.number(y, &path)?;
        if x < 1.0 || x.fract() != 0.0 || x > 1e9 {
            cx.r.error(ModelError::new(
                format!("`{path}` must be a whole number from 1 to 1e9"),
                Some(y.span.clone()),
                path,
            ));
            return None;
        }
        Some(x as u64)
    };
    spec.swarm = count(cx, "swarm").map(|x| x as usize);
    spec.iterations = count(cx, "iterations").map(|x| x as usize);
    spec.seed = count(cx, "seed");
    Some(spec)
}

/// Whether a summary's `threshold` or `tolerance` `x` is positive; an error at `y` if not
/// (|x(t)| < 0 never holds: the measure would silently be "never").
fn positive(cx: &mut Ctx, x: f64, y: &Yaml, path: &str, what: &str) -> bool {
    if x > 0.0 {
        return true;
    }
    cx.r.error(
        ModelError::new(
            format!("the {what} {x} is not positive: no output ever stays below it"),
            Some(y.span.clone()),
            path,
        )
        .label("not positive"),
    );
    false
}

fn input_index(cx: &mut Ctx, name: &str, y: &Yaml, path: &str) -> Option<usize> {
    let i = cx.model.inputs().iter().position(|n| *n == name);
    if i.is_none() {
        cx.r.error(
            ModelError::new(
                format!("`{name}` is not an input of model `{}`", cx.model.name()),
                Some(y.span.clone()),
                path,
            )
            .help(format!("inputs: {}", list(cx.model.inputs()))),
        );
    }
    i
}

fn event_time(e: &Event) -> f64 {
    match e {
        Event::Impulse { t, .. } | Event::Pulse { t, .. } => *t,
    }
}

fn read_event(cx: &mut Ctx, item: &Yaml, path: &str, duration: f64) -> Option<Event> {
    let f =
        cx.r.map(item, path, &["at", "duration", "impulse", "load"], &["at"])?;
    let t = cx.number(f.get("at")?, &f.path("at"))?;
    if !(0.0..=duration).contains(&t) {
        cx.r.error(
            ModelError::new(
                format!("event at t = {t} is outside the simulated time 0..{duration}"),
                f.get("at").map(|y| y.span.clone()),
                f.path("at"),
            )
            .label("outside the run"),
        );
        return None;
    }
    if t == duration {
        cx.r.error(
            ModelError::new(
                format!("an event at the end time t = {t} would never act: the run ends there"),
                f.get("at").map(|y| y.span.clone()),
                f.path("at"),
            )
            .label("the end of the run")
            .help("an event before the end, or a longer `duration`"),
        );
        return None;
    }
    match (f.get("impulse"), f.get("load")) {
        (Some(y), None) => read_impulse(cx, y, &f.path("impulse"), t),
        (None, Some(y)) => read_pulse(cx, &f, item, y, t),
        _ => {
            cx.r.error(ModelError::new(
                "an event is exactly one of `impulse` or `load`",
                Some(item.span.clone()),
                path,
            ));
            None
        }
    }
}

/// An event's `impulse` at time `t`: point, frame, unit direction and magnitude.
fn read_impulse(cx: &mut Ctx, y: &Yaml, p: &str, t: f64) -> Option<Event> {
    let g = cx.r.map(
        y,
        p,
        &["point", "frame", "direction", "magnitude"],
        &["point", "direction", "magnitude"],
    )?;
    let pname = cx.r.name(g.get("point")?, &g.path("point"))?;
    let Some(point) = cx.model.points().iter().position(|n| *n == pname.text) else {
        cx.r.error(
            ModelError::new(
                format!(
                    "`{}` is not a point of model `{}`",
                    pname.text,
                    cx.model.name()
                ),
                Some(pname.span.clone()),
                pname.path.clone(),
            )
            .help(format!("points: {}", list(cx.model.points()))),
        );
        return None;
    };
    let frame = match g.get("frame") {
        None => None,
        Some(fy) => read_impulse_frame(cx, fy, &g.path("frame"))?,
    };
    let direction = read_direction(cx, g.get("direction")?, &g.path("direction"))?;
    let magnitude = cx.number(g.get("magnitude")?, &g.path("magnitude"))?;
    Some(Event::Impulse {
        t,
        point,
        frame,
        direction,
        magnitude,
    })
}

/// The frame of an impulse's direction: `None` for the ground, else the body's index.
/// `None` (the outer one) after an error.
fn read_impulse_frame(cx: &mut Ctx, fy: &Yaml, path: &str) -> Option<Option<usize>> {
    let fname = cx.r.name(fy, path)?;
    if fname.text == "ground" {
        return Some(None);
    }
    if let Some(b) = cx.model.bodies().iter().position(|n| *n == fname.text) {
        return Some(Some(b));
    }
    cx.r.error(
        ModelError::new(
            format!(
                "`{}` is not a body of model `{}`",
                fname.text,
                cx.model.name()
            ),
            Some(fname.span.clone()),
            fname.path.clone(),
        )
        .help(format!("frames: `ground`, {}", list(cx.model.bodies()))),
    );
    None
}

/// An impulse's direction: three numbers, not all zero, normalized.
fn read_direction(cx: &mut Ctx, dy: &Yaml, path: &str) -> Option<[f64; 3]> {
    let fs = cx.r.formulas(dy, path, 3)?;
    let mut d = [0.0; 3];
    for (k, fo) in fs.iter().enumerate() {
        d[k] = cx.number(
            &Yaml {
                value: yaml::Value::Scalar {
                    text: fo.text.clone(),
                    quoted: false,
                },
                span: fo.span.clone(),
            },
            &fo.path,
        )?;
    }
    let norm = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
    if norm == 0.0 {
        cx.r.error(ModelError::new(
            "the impulse direction is the zero vector",
            Some(dy.span.clone()),
            path,
        ));
        return None;
    }
    Some(d.map(|x| x / norm))
}

/// An event's `load` pulse at time `t`: its positive `duration` and the inputs it holds.
fn read_pulse(cx: &mut Ctx, f: &Fields<'_>, item: &Yaml, y: &Yaml, t: f64) -> Option<Event> {
    let dur = match f.get("duration") {
        Some(dy) => cx.number(dy, &f.path("duration"))?,
        None => {
            cx.r.error(ModelError::new(
                "a load pulse needs a `duration`",
                Some(item.span.clone()),
                f.path("duration"),
            ));
            return None;
        }
    };
    if dur <= 0.0 {
        cx.r.error(ModelError::new(
            "a load pulse's `duration` must be positive",
            f.get("duration").map(|y| y.span.clone()),
            f.path("duration"),
        ));
        return None;
    }
    let entries = cx.r.map_any(y, &f.path("load"))?;
    let mut inputs = Vec::new();
    for (k, key, v) in entries {
        let p = format!("{}.{k}", f.path("load"));
        if let Some(i) = input_index(cx, &k, &key, &p)
            && let Some(x) = cx.number(&v, &p)
        {
            inputs.push((i, x));
        }
    }
    Some(Event::Pulse {
        t,
        duration: dur,
        inputs,
    })
}

fn read_method(cx: &mut Ctx, y: &Yaml) -> Option<Method> {
    let f = cx.r.map(
        y,
        "integrator",
        &["method", "rtol", "atol", "step"],
        &["method"],
    )?;
    let name = cx.r.name(f.get("method")?, "integrator.method")?;
    match name.text.as_str() {
        "dopri5" => {
            let rtol = f
                .get("rtol")
                .and_then(|v| cx.number(v, "integrator.rtol"))
                .unwrap_or(1e-9);
            let atol = f
                .get("atol")
                .and_then(|v| cx.number(v, "integrator.atol"))
                .unwrap_or(1e-12);
            let at = |key: &str| f.get(key).map(|v| v.span.clone()).or(Some(y.span.clone()));
            if !(MIN_RTOL..=MAX_RTOL).contains(&rtol) {
                cx.r.error(
                    ModelError::new(
                        format!(
                            "`rtol` {rtol:e} is outside what double precision can do: it must be from {MIN_RTOL:e} to {MAX_RTOL}"
                        ),
                        at("rtol"),
                        "integrator.rtol",
                    )
                    .help("below 1e-14 the error estimate is rounding (the step collapses); above 0.1 there is no accuracy left"),
                );
            }
            if !(atol > 0.0 && atol.is_finite()) {
                cx.r.error(
                    ModelError::new(
                        format!("`atol` {atol:e} must be positive and finite"),
                        at("atol"),
                        "integrator.atol",
                    )
                    .help("the error allowed where the state is near zero, e.g. 1e-12"),
                );
            }
            Some(Method::Dopri5 { rtol, atol })
        }
        "rk4" => {
            let Some(step) = f.get("step").and_then(|v| cx.number(v, "integrator.step")) else {
                cx.r.error(ModelError::new(
                    "`rk4` needs a `step`",
                    Some(y.span.clone()),
                    "integrator.step",
                ));
                return None;
            };
            if step <= 0.0 {
                cx.r.error(ModelError::new(
                    "`step` must be positive",
                    f.get("step").map(|v| v.span.clone()),
                    "integrator.step",
                ));
                return None;
            }
            Some(Method::Rk4 { step })
        }
        other => {
            cx.r.error(
                ModelError::new(
                    format!("unknown integrator `{other}`"),
                    Some(name.span.clone()),
                    "integrator.method",
                )
                .help("`dopri5` (adaptive) or `rk4` (fixed step)"),
            );
            None
        }
    }
}

/// One entry of `outputs`: a name (`q1`, `tip.ax`, `tau1`, …) or
/// `{name, formula, unit?}`; the formula's unit if it gives one.
fn read_output(
    cx: &mut Ctx,
    item: &Yaml,
    path: &str,
    driven: &[Driven],
    formulas: &mut Formulas,
) -> Option<(String, Output, Option<String>)> {
    if let Value::Map(_) = &item.value {
        let f = cx.r.map(
            item,
            path,
            &["name", "formula", "unit"],
            &["name", "formula"],
        )?;
        let name = cx.r.name(f.get("name")?, &f.path("name"))?.text;
        let formula = cx.r.formula(f.get("formula")?, &f.path("formula"))?;
        let unit = f.get("unit").and_then(|y| cx.r.text(y, &f.path("unit")));
        let e = parse_formula(cx, formulas, &formula)?;
        return Some((name, Output::Formula(e), unit));
    }
    let name = cx.r.text(item, path)?;
    let o = parse_output(cx, &name, item, path, driven)?;
    Some((name, o, None))
}

/// The unit of each output: a coordinate's from the model (its rate per second, its
/// acceleration per second squared, a drive's effort `N m` on a rotation and `N` on a
/// length in metres), SI for points, angular velocities and energies, an input's from the
/// model, a formula's own `unit`; empty when unknown.
fn output_units(
    m: &dyn Model,
    outputs: &[(String, Output)],
    formula_units: &[(String, String)],
) -> Vec<String> {
    let coord = m.coordinate_units();
    let input = m.input_units();
    let of = |v: &[String], i: usize| v.get(i).cloned().unwrap_or_default();
    // A speed's unit: its coordinate's (a rate), unknown for a body speed.
    let speed_unit = |k: usize| {
        (m.speeds().get(k))
            .and_then(|s| m.coordinates().iter().position(|c| c == s))
            .map(|c| of(&coord, c))
            .unwrap_or_default()
    };
    let per = |u: String, suffix: &str| {
        if u.is_empty() {
            u
        } else {
            format!("{u}{suffix}")
        }
    };
    outputs
        .iter()
        .map(|(name, o)| match *o {
            Output::Coord(i) => of(&coord, i),
            Output::Rate(i) => per(speed_unit(i), "/s"),
            Output::Dependent(_) => String::new(),
            Output::Acceleration(i) => per(speed_unit(i), "/s²"),
            Output::Position(..) => "m".into(),
            Output::Velocity(..) => "m/s".into(),
            Output::PointAcceleration(..) => "m/s²".into(),
            Output::AngularVelocity(..) => "rad/s".into(),
            Output::Kinetic | Output::Potential | Output::Energy => "J".into(),
            Output::Effort(i) | Output::CoordinateForce(i) => match of(&coord, i).as_str() {
                "rad" => "N m".into(),
                "m" => "N".into(),
                _ => String::new(),
            },
            Output::Input(i) => of(&input, i),
            Output::Formula(_) => formula_units
                .iter()
                .find(|f| f.0 == *name)
                .map(|f| f.1.clone())
                .unwrap_or_default(),
        })
        .collect()
}

fn parse_output(
    cx: &mut Ctx,
    name: &str,
    y: &Yaml,
    path: &str,
    driven: &[Driven],
) -> Option<Output> {
    let m = cx.model.clone();
    if let Some(i) = m.coordinates().iter().position(|c| *c == name) {
        return Some(Output::Coord(i));
    }
    // A speed of its own (a body angular velocity) by name, its rate with `_d`.
    let speed = |n: &str| (m.speeds().iter()).position(|s| *s == n && !m.coordinates().contains(s));
    if let Some(k) = speed(name) {
        return Some(Output::Rate(k));
    }
    if let Some(base) = name.strip_suffix("_d")
        && let Some(k) = speed(base)
    {
        return Some(Output::Acceleration(k));
    }
    // A rate by its speed (a constrained model's independent speeds are not its first
    // coordinates' rates), or a dependent speed.
    let rate_of = |base: &str| {
        m.coordinates()
            .contains(&base)
            .then(|| m.speeds().iter().position(|s| *s == base))
            .flatten()
    };
    if let Some(base) = name.strip_suffix("_dd")
        && let Some(i) = rate_of(base)
    {
        return Some(Output::Acceleration(i));
    }
    if let Some(base) = name.strip_suffix("_d") {
        if let Some(i) = rate_of(base) {
            return Some(Output::Rate(i));
        }
        if let Some(j) = m.dependent_speeds().iter().position(|s| *s == base) {
            return Some(Output::Dependent(j));
        }
    }
    if let Some(i) = m.inputs().iter().position(|u| *u == name) {
        return Some(Output::Input(i));
    }
    match name {
        "kinetic_energy" => return Some(Output::Kinetic),
        "potential_energy" => return Some(Output::Potential),
        "energy" => return Some(Output::Energy),
        _ => {}
    }
    if let Some(c) = name.strip_prefix("force.") {
        if let Some(i) = m.coordinates().iter().position(|x| *x == c) {
            return Some(Output::CoordinateForce(i));
        }
        cx.r.error(
            ModelError::new(
                format!(
                    "`{name}`: `{c}` is not a coordinate of model `{}`",
                    m.name()
                ),
                Some(y.span.clone()),
                path,
            )
            .help(format!("coordinates: {}", m.coordinates().join(", "))),
        );
        return None;
    }
    if let Some(c) = name.strip_prefix("effort.") {
        match m.coordinates().iter().position(|x| *x == c) {
            Some(i) if driven.iter().any(|d| d.coord == i) => return Some(Output::Effort(i)),
            _ => {
                cx.r.error(ModelError::new(
                    format!("`{name}`: efforts are reported for driven coordinates only"),
                    Some(y.span.clone()),
                    path,
                ));
                return None;
            }
        }
    }
    if let Some((body, comp)) = name.split_once('.')
        && let Some(bi) = m.bodies().iter().position(|x| *x == body)
        && let Some(a) = ["wx", "wy", "wz"].iter().position(|c| *c == comp)
    {
        return Some(Output::AngularVelocity(bi, a));
    }
    if let Some((p, comp)) = name.split_once('.')
        && let Some(pi) = m.points().iter().position(|x| *x == p)
    {
        let axis = |c: &str| match c {
            "x" => Some(0),
            "y" => Some(1),
            "z" => Some(2),
            _ => None,
        };
        if let Some(a) = axis(comp) {
            return Some(Output::Position(pi, a));
        }
        if let Some(a) = comp.strip_prefix('v').and_then(axis) {
            return Some(Output::Velocity(pi, a));
        }
        if let Some(a) = comp.strip_prefix('a').and_then(axis) {
            return Some(Output::PointAcceleration(pi, a));
        }
    }
    cx.r.error(
        ModelError::new(format!("unknown output `{name}`"), Some(y.span.clone()), path).help(format!(
            "outputs are coordinates ({}), rates `NAME_d`, accelerations `NAME_dd`, inputs by name, `POINT.x|y|z|vx|vy|vz|ax|ay|az` (points: {}), `BODY.wx|wy|wz` (angular velocity), `kinetic_energy`, `potential_energy`, `energy`, `effort.COORD` of driven coordinates, `force.COORD` (the force elements on a coordinate), or `{{name: NAME, formula: FORMULA}}`",
            m.coordinates().join(", "),
            if m.points().is_empty() { "none".to_owned() } else { m.points().join(", ") }
        )),
    );
    None
}

/// Reads `[LO, HI]` with `LO < HI`; `what` names the pair in the message.
fn read_bounds(cx: &mut Ctx, y: &Yaml, path: &str, what: &str) -> Option<(f64, f64)> {
    cx.r.formulas(y, path, 2)?;
    let lo = cx.number(seq_item(y, 0)?, &format!("{path}[0]"));
    let hi = cx.number(seq_item(y, 1)?, &format!("{path}[1]"));
    let (lo, hi) = (lo?, hi?);
    if lo >= hi {
        cx.r.error(ModelError::new(
            format!("{what} must be [LO, HI] with LO < HI"),
            Some(y.span.clone()),
            path,
        ));
        return None;
    }
    Some((lo, hi))
}

/// The value of `key` in the mapping `y`, if `y` is one and has it.
fn map_value<'y>(y: &'y Yaml, key: &str) -> Option<&'y Yaml> {
    match &y.value {
        Value::Map(entries) => entries
            .iter()
            .find(|(k, _)| matches!(&k.value, Value::Scalar { text, .. } if text == key))
            .map(|(_, v)| v),
        _ => None,
    }
}

/// The key node `key` in the mapping `y`, if `y` is one and has it.
fn map_key<'y>(y: &'y Yaml, key: &str) -> Option<&'y Yaml> {
    match &y.value {
        Value::Map(entries) => entries
            .iter()
            .find(|(k, _)| matches!(&k.value, Value::Scalar { text, .. } if text == key))
            .map(|(k, _)| k),
        _ => None,
    }
}

fn seq_item(y: &Yaml, i: usize) -> Option<&Yaml> {
    match &y.value {
        Value::Seq(v) => v.get(i),
        _ => None,
    }
}
