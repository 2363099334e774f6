//! The `modes` and `tune` commands: a model (built in, or a YAML file; served by the
//! generated code or the generic solver), a state, locked coordinates, and their reports.

use kanegen_models::{BoundModel, Model};
use serde_json::json;

use super::linear::{self, OperatingPoint};
use super::tune::{self, Request, Root};
use crate::eval::parse_assignment;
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
    for a in &s.set {
        let (name, v) = parse_assignment(a).map_err(|e| format!("--set: {e}"))?;
        params[position(m.parameters(), &name, "parameter", model)?] = v;
    }
    crate::source::check_parameters(
        m.source(),
        m.origin(),
        m.parameters(),
        &m.default_parameters(),
        &params,
    )?;
    let mut u = vec![0.0; m.inputs().len()];
    for a in &s.inputs {
        let (name, v) = parse_assignment(a).map_err(|e| format!("--input: {e}"))?;
        u[position(m.inputs(), &name, "input", model)?] = v;
    }
    let (mut q, mut qd) = (vec![0.0; n], vec![0.0; n]);
    for item in s.at.iter().flat_map(|a| a.split(',')) {
        if item.trim().is_empty() {
            continue;
        }
        let (name, v) = parse_assignment(item).map_err(|e| format!("--at: {e}"))?;
        if let Some(i) = coords.iter().position(|c| *c == name) {
            q[i] = v;
        } else if let Some(i) = name
            .strip_suffix("_d")
            .and_then(|b| coords.iter().position(|c| *c == b))
        {
            qd[i] = v;
        } else {
            return Err(format!(
                "--at: `{name}` is neither a coordinate of model `{model}` nor the rate of one (NAME_d); coordinates: {}",
                coords.join(", ")
            ));
        }
    }
    if !s.t.is_finite()
        || params
            .iter()
            .chain(&u)
            .chain(&q)
            .chain(&qd)
            .any(|x| !x.is_finite())
    {
        return Err("every value given must be a finite number".into());
    }
    let locked = match s.lock.as_deref().map(str::trim) {
        None => None,
        Some("none") | Some("") => Some(Vec::new()),
        Some(list) => Some(
            list.split(',')
                .map(|c| position(coords, c.trim(), "coordinate", model))
                .collect::<Result<Vec<_>, _>>()
                .map_err(|e| format!("--lock: {e}"))?,
        ),
    };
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
    let coords = model.coordinates();
    let sys = model.bind(&params);
    let (locked, auto) = locks(sys.as_ref(), &at, explicit)?;
    let lin = linear::linearize(sys.as_ref(), &at, &locked)?;
    let modes = linear::modes(&lin)?;
    let ss = linear::state_space(&lin)?;
    let free: Vec<&str> = lin.free.iter().map(|&i| coords[i]).collect();
    let residual = lin.accelerations.iter().fold(0.0f64, |s, a| s.max(a.abs()));
    let rows = |m: &nalgebra::DMatrix<f64>| -> Vec<Vec<f64>> {
        (0..m.nrows())
            .map(|i| (0..m.ncols()).map(|j| m[(i, j)]).collect())
            .collect()
    };
    if json {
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
        return Ok(format!(
            "{}\n",
            json!({
                "model": model.name(),
                "solver": model.solver(),
                "jacobians": lin.method,
                "free": free,
                "locked": lin.locked.iter().map(|&i| coords[i]).collect::<Vec<_>>(),
                "q": at.q, "qd": at.qd,
                "accelerations": lin.accelerations,
                "mass": rows(&lin.mass), "damping": rows(&lin.damping), "stiffness": rows(&lin.stiffness),
                "inputs": model.inputs(), "input": rows(&lin.input),
                "state_space": {"a": rows(&ss.0), "b": rows(&ss.1)},
                "undamped": undamped, "damped": damped,
                "stiffness_asymmetry": modes.asymmetry,
            })
        ));
    }
    let mut out = format!(
        "modes of {} ({} solver) about ",
        model.name(),
        model.solver()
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
    out += &if state.is_empty() {
        "q = 0 at rest\n".to_owned()
    } else {
        format!("{} (others 0, at rest)\n", state.join(", "))
    };
    out += &format!("free:   {}\n", free.join(", "));
    out += &format!(
        "locked: {}{}\n",
        names_of(coords, &lin.locked),
        if auto && !lin.locked.is_empty() {
            " (no stiffness; --lock none keeps them free)"
        } else {
            ""
        }
    );
    out += &format!("jacobians: {}\n", lin.method);
    if residual > 1e-9 {
        out += &format!(
            "note: not an equilibrium (largest free acceleration {residual:.3e}); the linearization is about the motion through this state\n"
        );
    }
    if modes.asymmetry > 1e-9 {
        out += &format!(
            "note: K is not symmetric (relative asymmetry {:.3e}); the undamped modes use its symmetric part, the damped eigenvalues all of it\n",
            modes.asymmetry
        );
    }
    // Small systems show their matrices; big ones on request.
    if matrices || lin.free.len() <= 4 {
        let inputs = model.inputs();
        let b_name = format!(
            "B = df/du (inputs {})",
            if inputs.is_empty() {
                "(none)".to_owned()
            } else {
                inputs.join(", ")
            }
        );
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
    }
    out += "undamped modes (K phi = w^2 M phi):\n";
    out += &format!(
        "  {:>4} {:>16} {:>14}  shape ({})\n",
        "mode",
        "w rad/s",
        "f Hz",
        free.join(", ")
    );
    // A zero shown as -0.000000 reads as a sign: round-off below the printed digits is 0.
    let clean = |x: f64, digits: i32| {
        if x.abs() < 0.5 * 10f64.powi(-digits) {
            0.0
        } else {
            x
        }
    };
    for (k, m) in modes.undamped.iter().enumerate() {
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
    out += "damped eigenvalues (M, C, K): lambda = -zeta wn +/- i wd\n";
    out += &format!(
        "  {:>4} {:>16} {:>12} {:>16}\n",
        "", "wn rad/s", "zeta", "wd rad/s"
    );
    for (k, e) in modes.damped.iter().enumerate() {
        out += &format!(
            "  {:>4} {:>16.9} {:>12.6} {:>16.9}\n",
            k + 1,
            e.omega_n(),
            clean(e.zeta(), 6),
            clean(e.im, 9)
        );
    }
    Ok(out)
}

/// Options of `kanegen tune` beyond the shared setup.
#[derive(Clone, Debug)]
pub struct TuneArgs {
    /// Parameter name.
    pub param: String,
    /// Ratio `p:q`.
    pub ratio: String,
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

/// `kanegen tune`: the parameter value with the given frequency ratio.
pub fn tune_command(
    model: &str,
    setup: &Setup,
    args: &TuneArgs,
    json: bool,
) -> Result<String, String> {
    let model = resolve_model(model, setup.solver)?;
    let (params, at, explicit) = resolve_setup(model.as_ref(), setup)?;
    let coords = model.coordinates();
    let param = position(model.parameters(), &args.param, "parameter", model.name())?;
    let ratio = tune::parse_ratio(&args.ratio)?;
    let pair = match &args.pair {
        None => (0, 1),
        Some(p) => {
            let bad = || format!("--pair `{p}` is not two mode numbers such as 1,2");
            let (i, j) = p.split_once(',').ok_or_else(bad)?;
            let i: usize = i.trim().parse().map_err(|_| bad())?;
            let j: usize = j.trim().parse().map_err(|_| bad())?;
            if i == 0 || j == 0 || i == j {
                return Err(bad());
            }
            (i - 1, j - 1)
        }
    };
    let range = args.range.as_deref().map(parse_range).transpose()?;
    let req = Request {
        param,
        ratio,
        pair,
        range,
        root: args.root,
    };
    let auto = explicit.is_none();
    let (tuned, locked) =
        tune::tune_model(model.as_ref(), &params, &req, &at, explicit.as_deref())?;
    let free: Vec<&str> = (0..coords.len())
        .filter(|i| !locked.contains(i))
        .map(|i| coords[i])
        .collect();
    let (i, j) = pair;
    let achieved = tuned.frequencies[j] / tuned.frequencies[i];
    if json {
        return Ok(format!(
            "{}\n",
            json!({
                "model": model.name(), "solver": model.solver(), "parameter": args.param, "value": tuned.value,
                "ratio": args.ratio, "pair": [i + 1, j + 1], "achieved": achieved,
                "frequencies": tuned.frequencies, "roots": tuned.roots, "range": [tuned.range.0, tuned.range.1],
                "free": free, "locked": locked.iter().map(|&k| coords[k]).collect::<Vec<_>>(),
            })
        ));
    }
    let mut out = format!(
        "{} = {} tunes {} ({} solver) to w{}:w{} = {} (w{}/w{} = {:.12})\n",
        args.param,
        tuned.value,
        model.name(),
        model.solver(),
        i + 1,
        j + 1,
        args.ratio,
        j + 1,
        i + 1,
        achieved
    );
    let ws: Vec<String> = tuned
        .frequencies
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
        free.join(", "),
        names_of(coords, &locked),
        if auto && !locked.is_empty() {
            " (no stiffness)"
        } else {
            ""
        }
    );
    if tuned.roots.len() > 1 {
        let others: Vec<String> = tuned.roots.iter().map(|r| format!("{r}")).collect();
        out += &format!(
            "  values with this ratio in [{}, {}]: {} ({} taken; --root smallest|largest)\n",
            tuned.range.0,
            tuned.range.1,
            others.join(", "),
            match args.root {
                Root::Largest => "the largest",
                Root::Smallest => "the smallest",
            }
        );
    }
    Ok(out)
}
