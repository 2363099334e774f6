//! Internal-resonance tuning: the value of one parameter for which two natural
//! frequencies of the linearized system are in a given ratio (`w2 = 2 w1` for 1:2).
//!
//! The ratio `g(x) = ω_j(x) / ω_i(x)` of the chosen pair of undamped frequencies (the two
//! lowest by default) is scanned over the allowed range of the parameter (log-spaced, 400
//! intervals), every sign change of `g − q/p` is refined by Brent's method, and the roots
//! are checked (a sign change across a jump of `g`, where the frequencies are not
//! continuous, is not a root). One of the roots is chosen: the largest by default, as the
//! seed paper's tuning is (the absorber mode above the beam mode).

use kanegen_models::Model;

use super::linear::{self, OperatingPoint};
use super::roots;

pub use crate::resonance::{Request, Root, parse_ratio};

/// A tuned value.
#[derive(Clone, Debug)]
pub struct Tuned {
    /// The chosen value.
    pub value: f64,
    /// Every value found in the range, ascending.
    pub roots: Vec<f64>,
    /// Undamped frequencies (rad/s) at the chosen value.
    pub frequencies: Vec<f64>,
    /// The range searched.
    pub range: (f64, f64),
}

/// Tunes `req.param` given the undamped frequencies (ascending, rad/s) as a function of
/// its value; `name` names the parameter in messages.
pub fn tune(
    freqs: &mut dyn FnMut(f64) -> Result<Vec<f64>, String>,
    x0: f64,
    name: &str,
    req: &Request,
) -> Result<Tuned, String> {
    let (p, q) = req.ratio;
    let target = q / p;
    let (i, j) = req.pair;
    let label = format!("w{}/w{}", j + 1, i + 1);
    let (lo, hi) = match req.range {
        Some(r) => r,
        None if x0 > 0.0 && x0.is_finite() => (x0 / 1000.0, x0 * 1000.0),
        None => {
            return Err(format!(
                "`{name}` is {x0} now, so no range about it can be guessed: give one with --range LO..HI"
            ));
        }
    };
    if !(lo < hi && lo.is_finite() && hi.is_finite()) {
        return Err(format!(
            "the range {lo}..{hi} of `{name}` is empty or not finite"
        ));
    }
    let at0 = freqs(x0)?;
    if at0.len() <= i.max(j) {
        return Err(format!(
            "the system has {} free coordinates, so it has no frequency w{}; lock fewer coordinates or choose another pair",
            at0.len(),
            i.max(j) + 1
        ));
    }
    let mut first_error = None;
    let mut g = |x: f64| -> f64 {
        match freqs(x) {
            Ok(w) if w[i] > 0.0 => w[j] / w[i] - target,
            Ok(_) => f64::NAN,
            Err(e) => {
                first_error.get_or_insert(e);
                f64::NAN
            }
        }
    };
    let log = lo > 0.0;
    let mut seen = (f64::INFINITY, f64::NEG_INFINITY);
    let mut scan = |x: f64| {
        let v = g(x);
        if v.is_finite() {
            seen = (seen.0.min(v + target), seen.1.max(v + target));
        }
        v
    };
    let brackets = roots::sign_changes(&mut scan, lo, hi, 400, log);
    let mut found = Vec::new();
    for (a, b) in brackets {
        let x = if a == b {
            a
        } else {
            match roots::brent(&mut g, a, b, 1e-14 * a.abs().max(b.abs()), 200) {
                Ok(x) => x,
                Err(_) => continue,
            }
        };
        // A sign change across a jump (frequencies not continuous there) is no root.
        if g(x).abs() <= 1e-8 * target {
            found.push(x);
        }
    }
    found.sort_by(f64::total_cmp);
    found.dedup_by(|a, b| (*a - *b).abs() <= 1e-12 * a.abs().max(b.abs()));
    let value = match req.root {
        Root::Largest => found.last(),
        Root::Smallest => found.first(),
    };
    let Some(&value) = value else {
        let span = if seen.0 <= seen.1 {
            format!("; there {label} ranges over [{:.6}, {:.6}]", seen.0, seen.1)
        } else {
            match first_error {
                Some(e) => format!("; the frequencies could not be computed there: {e}"),
                None => "; the frequencies are not positive there".into(),
            }
        };
        return Err(format!(
            "no value of `{name}` in [{lo}, {hi}] gives {label} = {target}{span}"
        ));
    };
    Ok(Tuned {
        value,
        frequencies: freqs(value)?,
        roots: found,
        range: (lo, hi),
    })
}

/// The undamped frequencies of a model at parameters `params` with `param` set to `x`,
/// linearized about `at` with `locked` held.
pub fn model_frequencies(
    model: &dyn Model,
    params: &[f64],
    param: usize,
    x: f64,
    at: &OperatingPoint,
    locked: &[usize],
) -> Result<Vec<f64>, String> {
    let mut p = params.to_vec();
    p[param] = x;
    let lin = linear::linearize(model.bind(&p).as_ref(), at, locked)?;
    linear::frequencies(&lin)
}

/// A tuning of a model at given parameters: the tuned value and the coordinates locked
/// (the given ones, or those without stiffness).
pub fn tune_model(
    model: &dyn Model,
    params: &[f64],
    req: &Request,
    at: &OperatingPoint,
    locked: Option<&[usize]>,
) -> Result<(Tuned, Vec<usize>), String> {
    let locked = match locked {
        Some(l) => l.to_vec(),
        None => linear::without_stiffness(model.bind(params).as_ref(), at)?,
    };
    let name = model.parameters()[req.param];
    let tuned = tune(
        &mut |x| model_frequencies(model, params, req.param, x, at, &locked),
        params[req.param],
        name,
        req,
    )?;
    Ok((tuned, locked))
}
