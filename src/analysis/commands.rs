//! The `modes` and `tune` commands: a model (built in, or a YAML file; served by the
//! generated code or the generic solver), a state, locked coordinates, and their reports.

use kanegen_models::{BoundModel, Model};
use nalgebra::DMatrix;
use serde_json::json;

use super::linear::{self, OperatingPoint};
use super::tune::{self, Root};
use crate::eval::{check_finite, once_each, parse_assignment};
use crate::source::{Solver, resolve_model};

/// What the `modes` and `tune` commands share: the state, parameters and locks.
#[derive(Clone, Debug, Default)]
pub struct Setup {
    /// `NAME=VALUE` of coordinates and rates (`NAME_d`), comma-separated, repeatable.
    pub at: Vec<String>,
    /// `--lock`: coordinate names, `none`, or absent (coordinates without stiffness).
    pub lock: Option<String>,
    /// Parameter overrides `NAME=VALUE`.
    pub set: Vec<String>,
    /// Inputs `NAME=VALUE`.
    pub inputs: Vec<String>,
    /// Time.
    pub t: f64,
    /// The solver (`None`: the generated code when the model is built in, else the
    /// generic solver).
    pub solver: Option<Solver>,
}

fn position(names: &[&str], name: &str, what: &str, model: &str) -> Result<usize, String> {
    names.iter().position(|n| *n == name).ok_or_else(|| {
        format!(
            "unknown {what} `{name}` of model `{model}`; {what}s: {}",
            if names.is_empty() {
                "(none)".to_owned()
            } else {
                names.join(", ")
            }
        )
    })
}

/// The parameters, the operating point, and the explicit locks (`None`: automatic).
type Resolved = (Vec<f64>, OperatingPoint, Option<Vec<usize>>);

fn resolve_setup(m: &dyn Model, s: &Setup) -> Result<Resolved, String> {
    let model = m.name();
    let coords = m.coordinates();
    let n = coords.len();
    let mut params = m.default_parameters();
    let mut given = Vec::new();
    for a in &s.set {
        let (name, v) = parse_assignment(a).map_err(|e| format!("--set: {e}"))?;
        params[position(m.parameters(), &name, "parameter", model)?] = v;
        given.push(name);
    }
    once_each(given.iter().map(String::as_str), "--set")?;
    check_finite(&[("--set", m.parameters(), &params)])?;
    crate::source::check_parameters(
        m.source(),
        m.origin(),
        m.parameters(),
        &m.default_parameters(),
        &params,
    )?;
    let mut u = vec![0.0; m.inputs().len()];
    let mut given = Vec::new();
    for a in &s.inputs {
        let (name, v) = parse_assignment(a).map_err(|e| format!("--input: {e}"))?;
        u[position(m.inputs(), &name, "input", model)?] = v;
        given.push(name);
    }
    once_each(given.iter().map(String::as_str), "--input")?;
    let speeds = m.speeds();
    let (mut q, mut qd) = (vec![0.0; n], vec![0.0; speeds.len()]);
    let mut at_names: Vec<String> = Vec::new();
    for item in s.at.iter().flat_map(|a| a.split(',')) {
        if item.trim().is_empty() {
            continue;
        }
        let (name, v) = parse_assignment(item).map_err(|e| format!("--at: {e}"))?;
        if at_names.contains(&name) {
            return Err(format!(
                "--at: `{name}` is given twice; give each name once"
            ));
        }
        at_names.push(name.clone());
        // A body speed by its name; a rate (NAME_d) only where it is a speed.
        let body_speed = speeds
            .iter()
            .position(|s| *s == name && !coords.contains(s));
        let rate = name
            .strip_suffix("_d")
            .and_then(|b| speeds.iter().position(|s| *s == b && coords.contains(s)));
        if let Some(i) = coords.iter().position(|c| *c == name) {
            q[i] = v;
        } else if let Some(i) = rate.or(body_speed) {
            qd[i] = v;
        } else {
            return Err(format!(
                "--at: `{name}` is neither a coordinate of model `{model}` nor a speed (the rate NAME_d of a coordinate, or a body speed); coordinates: {}; speeds: {}",
                coords.join(", "),
                speeds.join(", ")
            ));
        }
    }
    let rates: Vec<String> = (speeds.iter())
        .map(|s| {
            if coords.contains(s) {
                format!("{s}_d")
            } else {
                (*s).to_owned()
            }
        })
        .collect();
    let rates: Vec<&str> = rates.iter().map(String::as_str).collect();
    check_finite(&[
        ("--t", &["t"], &[s.t]),
        ("--at", coords, &q),
        ("--at", &rates, &qd),
        ("--input", m.inputs(), &u),
    ])?;
    let locked = match s.lock.as_deref().map(str::trim) {
        None => None,
        Some("none") | Some("") => Some(Vec::new()),
        Some(list) => Some(
            list.split(',')
                .map(|c| {
                    let what = if speeds == coords {
                        "coordinate"
                    } else {
                        "speed"
                    };
                    position(speeds, c.trim(), what, model)
                })
                .collect::<Result<Vec<_>, _>>()
                .map_err(|e| format!("--lock: {e}"))?,
        ),
    };
    // Unit quaternions (a zero one, as the default state gives, is the identity).
    if m.speeds() != m.coordinates() {
        m.bind(&params).normalize(&mut q);
    }
    Ok((params, OperatingPoint { t: s.t, q, qd, u }, locked))
}

fn names_of(coords: &[&str], idx: &[usize]) -> String {
    if idx.is_empty() {
        return "(none)".into();
    }
    idx.iter()
        .map(|&i| coords[i])
        .collect::<Vec<_>>()
        .join(", ")
}

fn locks(
    sys: &dyn BoundModel,
    at: &OperatingPoint,
    explicit: Option<Vec<usize>>,
) -> Result<(Vec<usize>, bool), String> {
    match explicit {
        Some(l) => Ok((l, false)),
        None => Ok((linear::without_stiffness(sys, at)?, true)),
    }
}

/// `kanegen modes`: the linearized matrices, natural frequencies, damping ratios and mode
/// shapes.
pub fn modes_command(
    model: &str,
    setup: &Setup,
    matrices: bool,
    json: bool,
) -> Result<String, String> {
    let model = resolve_model(model, setup.solver)?;
    let (params, at, explicit) = resolve_setup(model.as_ref(), setup)?;
    let sys = model.bind(&params);
    let (locked, auto) = locks(sys.as_ref(), &at, explicit)?;
    if locked.len() == model.speeds().len() {
        let names = names_of(model.speeds(), &locked);
        return Err(if auto {
            format!(
                "no coordinate of model `{}` has stiffness at this state (its K is zero: {names} \
                 are all locked, as coordinates without stiffness are), so there is nothing to \
                 analyze: give an operating point with `--at` (an equilibrium, e.g. a pendulum \
                 hanging down), or `--lock none` to keep them all free",
                model.name()
            )
        } else {
            format!(
                "every coordinate of model `{}` is locked ({names}), so there is nothing to \
                 analyze: lock fewer (`--lock none` keeps them all free)",
                model.name()
            )
        });
    }
    let lin = linear::linearize(sys.as_ref(), &at, &locked)?;
    let report = ModesReport {
        model: model.as_ref(),
        modes: linear::modes(&lin)?,
        state_space: linear::state_space(&lin)?,
        lin,
        at,
        auto,
    };
    if json {
        return Ok(format!("{}\n", report.json()));
    }
    let mut out = report.header();
    // Small systems show their matrices; big ones on request.
    if matrices || report.lin.free.len() <= 4 {
        out += &report.matrices();
    }
    out += &report.undamped();
    out += &report.damped();
    Ok(out)
}

/// What `kanegen modes` found, to be reported.
struct ModesReport<'a> {
    model: &'a dyn Model,
    at: OperatingPoint,
    lin: linear::Linearized,
    modes: linear::Modes,
    state_space: (DMatrix<f64>, DMatrix<f64>),
    /// Whether the locked coordinates were chosen automatically.
    auto: bool,
}

/// The rows of a matrix.
fn rows(m: &DMatrix<f64>) -> Vec<Vec<f64>> {
    (0..m.nrows())
        .map(|i| (0..m.ncols()).map(|j| m[(i, j)]).collect())
        .collect()
}

/// `x`, or 0 when it is round-off below the `digits` printed: a zero shown as
/// -0.000000 reads as a sign.
fn clean(x: f64, digits: i32) -> f64 {
    if x.abs() < 0.5 * 10f64.powi(-digits) {
        0.0
    } else {
        x
    }
}

impl ModesReport<'_> {
    /// Names of the free coordinates.
    fn free(&self) -> Vec<&str> {
        let coords = self.model.speeds();
        self.lin.free.iter().map(|&i| coords[i]).collect()
    }

    /// The whole report as JSON.
    fn json(&self) -> serde_json::Value {
        let (lin, modes, coords) = (&self.lin, &self.modes, self.model.speeds());
        let undamped: Vec<_> = modes
            .undamped
            .iter()
            .map(|m| {
                json!({
                    "omega_squared": m.omega_squared,
                    "omega": m.omega,
                    "hz": m.omega.map(|w| w / std::f64::consts::TAU),
                    "shape": m.shape,
                })
            })
            .collect();
        let damped: Vec<_> = modes
            .damped
            .iter()
            .map(|e| json!({"re": e.re, "im": e.im, "omega_n": e.omega_n(), "zeta": e.zeta()}))
            .collect();
        json!({
            "model": self.model.name(),
            "solver": self.model.solver(),
            "jacobians": lin.method,
            "free": self.free(),
            "locked": lin.locked.iter().map(|&i| coords[i]).collect::<Vec<_>>(),
            "q": self.at.q, "qd": self.at.qd,
            "accelerations": lin.accelerations,
            "mass": rows(&lin.mass), "damping": rows(&lin.damping), "stiffness": rows(&lin.stiffness),
            "inputs": self.model.inputs(), "input": rows(&lin.input),
            "state_space": {"a": rows(&self.state_space.0), "b": rows(&self.state_space.1)},
            "undamped": undamped, "damped": damped,
            "stiffness_asymmetry": modes.asymmetry,
            "damping_skew": modes.gyroscopic,
        })
    }

    /// The state, the free and locked coordinates, the Jacobians' method and the notes.
    fn header(&self) -> String {
        let (at, lin, coords) = (&self.at, &self.lin, self.model.speeds());
        let mut out = format!(
            "modes of {} ({} solver) about ",
            self.model.name(),
            self.model.solver()
        );
        let state: Vec<String> = coords
            .iter()
            .enumerate()
            .filter(|&(i, _)| at.q[i] != 0.0 || at.qd[i] != 0.0)
            .map(|(i, c)| {
                if at.qd[i] != 0.0 {
                    format!("{c} = {}, {c}_d = {}", at.q[i], at.qd[i])
                } else {
                    format!("{c} = {}", at.q[i])
                }
            })
            .collect();
        let moving = at.qd.iter().any(|&v| v != 0.0);
        out += &match (state.is_empty(), moving) {
            (true, _) => "q = 0 at rest\n".to_owned(),
            (false, false) => format!("{} (others 0, at rest)\n", state.join(", ")),
            (false, true) => format!("{} (others 0)\n", state.join(", ")),
        };
        out += &format!("free:   {}\n", self.free().join(", "));
        out += &format!(
            "locked: {}{}\n",
            names_of(coords, &lin.locked),
            if self.auto && !lin.locked.is_empty() {
                " (no stiffness; --lock none keeps them free)"
            } else {
                ""
            }
        );
        out += &format!("jacobians: {}\n", lin.method);
        let residual = lin.accelerations.iter().fold(0.0f64, |s, a| s.max(a.abs()));
        if residual > 1e-9 {
            out += &format!(
                "note: not an equilibrium (largest free acceleration {residual:.3e}); the linearization is about the motion through this state\n"
            );
        }
        if self.modes.asymmetry > 1e-9 {
            out += &format!(
                "note: K is not symmetric (relative asymmetry {:.3e}); the undamped modes use its symmetric part, the damped eigenvalues all of it\n",
                self.modes.asymmetry
            );
        }
        if self.modes.gyroscopic > 1e-9 {
            out += &format!(
                "note: C has a skew-symmetric (gyroscopic) part (relative size {:.3e}); the undamped modes leave C out, so they can call a gyroscopically stable motion unstable: the damped eigenvalues include it\n",
                self.modes.gyroscopic
            );
        }
        out
    }

    /// `M`, `C`, `K` and `B`.
    fn matrices(&self) -> String {
        let lin = &self.lin;
        let inputs = self.model.inputs();
        let b_name = format!(
            "B = df/du (inputs {})",
            if inputs.is_empty() {
                "(none)".to_owned()
            } else {
                inputs.join(", ")
            }
        );
        let mut out = String::new();
        for (name, m) in [
            ("M", &lin.mass),
            ("C", &lin.damping),
            ("K", &lin.stiffness),
            (b_name.as_str(), &lin.input),
        ] {
            out += &format!("{name} =\n");
            for r in rows(m) {
                // -0 prints as 0.
                let cells: Vec<String> = r
                    .iter()
                    .map(|&x| format!("{:>14.6e}", if x == 0.0 { 0.0 } else { x }))
                    .collect();
                out += &format!("  [{}]\n", cells.join(" "));
            }
        }
        out
    }

    /// The table of undamped modes.
    fn undamped(&self) -> String {
        let mut out = "undamped modes (K phi = w^2 M phi):\n".to_owned();
        out += &format!(
            "  {:>4} {:>16} {:>14}  shape ({})\n",
            "mode",
            "w rad/s",
            "f Hz",
            self.free().join(", ")
        );
        for (k, m) in self.modes.undamped.iter().enumerate() {
            let shape: Vec<String> = m
                .shape
                .iter()
                .map(|&x| format!("{:>9.5}", clean(x, 5)))
                .collect();
            let (w, f) = match m.omega {
                Some(w) => (
                    format!("{w:>16.9}"),
                    format!("{:>14.9}", w / std::f64::consts::TAU),
                ),
                None => (
                    format!("{:>16}", "unstable"),
                    format!("{:>14}", format!("w^2={:.3e}", m.omega_squared)),
                ),
            };
            out += &format!("  {:>4} {w} {f}  {}\n", k + 1, shape.join(" "));
        }
        out
    }

    /// The table of damped eigenvalues.
    fn damped(&self) -> String {
        let mut out = "damped eigenvalues (M, C, K): lambda = -zeta wn +/- i wd\n".to_owned();
        out += &format!(
            "  {:>4} {:>16} {:>12} {:>16}\n",
            "", "wn rad/s", "zeta", "wd rad/s"
        );
        for (k, e) in self.modes.damped.iter().enumerate() {
            out += &format!(
                "  {:>4} {:>16.9} {:>12.6} {:>16.9}\n",
                k + 1,
                e.omega_n(),
                clean(e.zeta(), 6),
                clean(e.im, 9)
            );
        }
        out
    }
}

/// Options of `kanegen tune` beyond the shared setup.
#[derive(Clone, Debug)]
pub struct TuneArgs {
    /// Parameter name.
    pub param: String,
    /// Ratio `p:q` (exactly one of `ratio` and `frequency` is given).
    pub ratio: Option<String>,
    /// An absolute frequency in Hz for the natural frequency `mode`.
    pub frequency: Option<f64>,
    /// Which frequency `--frequency` sets, 1-based (default 1).
    pub mode: Option<usize>,
    /// Pair of frequencies, 1-based (`1,2`).
    pub pair: Option<String>,
    /// Allowed range `LO..HI`.
    pub range: Option<String>,
    /// Which root.
    pub root: Root,
}

/// Parses `LO..HI`.
pub fn parse_range(text: &str) -> Result<(f64, f64), String> {
    let bad = || format!("`{text}` is not a range LO..HI");
    let (a, b) = text.split_once("..").ok_or_else(bad)?;
    let a: f64 = a.trim().parse().map_err(|_| bad())?;
    let b: f64 = b.trim().parse().map_err(|_| bad())?;
    if !(a < b && a.is_finite() && b.is_finite()) {
        return Err(format!("range `{text}`: LO must be below HI, both finite"));
    }
    Ok((a, b))
}

/// `kanegen tune`: the parameter value with the given frequency ratio, or that puts one
/// natural frequency at a given frequency (Hz).
pub fn tune_command(
    model: &str,
    setup: &Setup,
    args: &TuneArgs,
    json: bool,
) -> Result<String, String> {
    let model = resolve_model(model, setup.solver)?;
    let (params, at, explicit) = resolve_setup(model.as_ref(), setup)?;
    let param = position(model.parameters(), &args.param, "parameter", model.name())?;
    let goal = match (&args.ratio, args.frequency) {
        (Some(r), None) => {
            if args.mode.is_some() {
                return Err(
                    "--mode goes with --frequency; with --ratio, --pair chooses the frequencies"
                        .into(),
                );
            }
            tune::Goal::Ratio {
                ratio: tune::parse_ratio(r)?,
                pair: parse_pair(args.pair.as_deref())?,
            }
        }
        (None, Some(hz)) => {
            if args.pair.is_some() {
                return Err(
                    "--pair goes with --ratio; with --frequency, --mode chooses the frequency"
                        .into(),
                );
            }
            if !(hz > 0.0 && hz.is_finite()) {
                return Err(format!(
                    "--frequency {hz}: a natural frequency in Hz is positive and finite"
                ));
            }
            let mode = match args.mode {
                None => 0,
                Some(0) => return Err("--mode counts from 1 (the lowest frequency)".into()),
                Some(m) => m - 1,
            };
            tune::Goal::Frequency { mode, hz }
        }
        _ => return Err("give one of --ratio p:q and --frequency F (Hz)".into()),
    };
    let range = args.range.as_deref().map(parse_range).transpose()?;
    let auto = explicit.is_none();
    let (tuned, locked) = tune::tune_model_goal(
        model.as_ref(),
        &params,
        param,
        &goal,
        range,
        args.root,
        &at,
        explicit.as_deref(),
    )?;
    let report = TuneReport {
        model: model.as_ref(),
        args,
        goal,
        tuned,
        locked,
        auto,
    };
    Ok(if json {
        format!("{}\n", report.json())
    } else {
        report.text()
    })
}

/// `--pair I,J` (1-based) as 0-based indices; `(0, 1)` when absent.
fn parse_pair(pair: Option<&str>) -> Result<(usize, usize), String> {
    let Some(p) = pair else {
        return Ok((0, 1));
    };
    let bad = || format!("--pair `{p}` is not two mode numbers such as 1,2");
    let (i, j) = p.split_once(',').ok_or_else(bad)?;
    let i: usize = i.trim().parse().map_err(|_| bad())?;
    let j: usize = j.trim().parse().map_err(|_| bad())?;
    if i == 0 || j == 0 || i == j {
        return Err(bad());
    }
    Ok((i - 1, j - 1))
}

/// What `kanegen tune` found, to be reported.
struct TuneReport<'a> {
    model: &'a dyn Model,
    args: &'a TuneArgs,
    goal: tune::Goal,
    tuned: tune::Tuned,
    locked: Vec<usize>,
    auto: bool,
}

impl TuneReport<'_> {
    /// Names of the free coordinates.
    fn free(&self) -> Vec<&str> {
        let coords = self.model.speeds();
        (0..coords.len())
            .filter(|i| !self.locked.contains(i))
            .map(|i| coords[i])
            .collect()
    }

    /// The report as JSON.
    fn json(&self) -> serde_json::Value {
        let (tuned, coords) = (&self.tuned, self.model.speeds());
        let w = &tuned.frequencies;
        let mut doc = json!({
            "model": self.model.name(), "solver": self.model.solver(), "parameter": self.args.param,
            "value": tuned.value,
        });
        match self.goal {
            tune::Goal::Ratio { pair: (i, j), .. } => {
                doc["ratio"] = json!(self.args.ratio);
                doc["pair"] = json!([i + 1, j + 1]);
                doc["achieved"] = json!(w[j] / w[i]);
            }
            tune::Goal::Frequency { mode, hz } => {
                doc["frequency_hz"] = json!(hz);
                doc["mode"] = json!(mode + 1);
                doc["achieved_hz"] = json!(w[mode] / std::f64::consts::TAU);
            }
        }
        doc["frequencies"] = json!(w);
        doc["roots"] = json!(tuned.roots);
        doc["range"] = json!([tuned.range.0, tuned.range.1]);
        doc["free"] = json!(self.free());
        doc["locked"] = json!(self.locked.iter().map(|&k| coords[k]).collect::<Vec<_>>());
        doc
    }

    /// The report as text.
    fn text(&self) -> String {
        let (tuned, args) = (&self.tuned, self.args);
        let w = &tuned.frequencies;
        let what = match self.goal {
            tune::Goal::Ratio { pair: (i, j), .. } => format!(
                "w{}:w{} = {} (w{}/w{} = {:.12})",
                i + 1,
                j + 1,
                args.ratio.as_deref().unwrap_or_default(),
                j + 1,
                i + 1,
                w[j] / w[i]
            ),
            tune::Goal::Frequency { mode, hz } => format!(
                "f{} = {hz} Hz (f{} = {:.12} Hz, w{} = {:.9} rad/s)",
                mode + 1,
                mode + 1,
                w[mode] / std::f64::consts::TAU,
                mode + 1,
                w[mode]
            ),
        };
        let mut out = format!(
            "{} = {} tunes {} ({} solver) to {what}\n",
            args.param,
            tuned.value,
            self.model.name(),
            self.model.solver(),
        );
        let ws: Vec<String> = w
            .iter()
            .enumerate()
            .map(|(k, w)| {
                format!(
                    "w{} = {w:.9} rad/s ({:.6} Hz)",
                    k + 1,
                    w / std::f64::consts::TAU
                )
            })
            .collect();
        out += &format!("  {}\n", ws.join(", "));
        out += &format!(
            "  free: {}; locked: {}{}\n",
            self.free().join(", "),
            names_of(self.model.speeds(), &self.locked),
            if self.auto && !self.locked.is_empty() {
                " (no stiffness)"
            } else {
                ""
            }
        );
        if tuned.roots.len() > 1 {
            let others: Vec<String> = tuned.roots.iter().map(|r| format!("{r}")).collect();
            out += &format!(
                "  values with this {} in [{}, {}]: {} ({} taken; --root smallest|largest)\n",
                match self.goal {
                    tune::Goal::Ratio { .. } => "ratio",
                    tune::Goal::Frequency { .. } => "frequency",
                },
                tuned.range.0,
                tuned.range.1,
                others.join(", "),
                match args.root {
                    Root::Largest => "the largest",
                    Root::Smallest => "the smallest",
                }
            );
        }
        out
    }
}
