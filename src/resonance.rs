//! The statement of an internal-resonance tuning problem: what `kanegen tune` and a
//! scenario's `tune` section ask for, solved by [`crate::analysis::tune`]. It is data only,
//! so that reading a scenario does not depend on the analysis.

/// Which root to take when several values achieve the ratio.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Root {
    /// The largest value.
    #[default]
    Largest,
    /// The smallest value.
    Smallest,
}

/// A tuning problem.
#[derive(Clone, Debug)]
pub struct Request {
    /// The parameter tuned (index in the model's parameters).
    pub param: usize,
    /// `(p, q)` of the ratio `p:q`: `ω_j / ω_i = q / p`.
    pub ratio: (f64, f64),
    /// The pair of frequencies `(i, j)`, 0-based in ascending order; `(0, 1)` by default.
    pub pair: (usize, usize),
    /// The allowed range of the parameter; default `[x₀/1000, 1000 x₀]` about a positive
    /// current value `x₀`.
    pub range: Option<(f64, f64)>,
    /// Which root to take.
    pub root: Root,
}

/// Parses a ratio `p:q` (positive numbers, e.g. `1:2`).
pub fn parse_ratio(text: &str) -> Result<(f64, f64), String> {
    let bad = || format!("ratio `{text}` is not of the form p:q with positive numbers (e.g. 1:2)");
    let (p, q) = text.split_once(':').ok_or_else(bad)?;
    let p: f64 = p.trim().parse().map_err(|_| bad())?;
    let q: f64 = q.trim().parse().map_err(|_| bad())?;
    if !(p > 0.0 && q > 0.0 && p.is_finite() && q.is_finite()) {
        return Err(bad());
    }
    Ok((p, q))
}
