//! The state of one model build: the reader with its errors, the arena, the names defined
//! so far (parameters, inputs, coordinates) and the specs read before their coordinates
//! exist; with the helpers every pass uses to read formulas, vectors and axes.

use rustc_hash::{FxHashMap, FxHashSet};

use super::beams::BeamSpec;
use super::bodies::MassSpec;
use super::{Body, BodyId, Coord, Param, Speed, Spin};
use crate::diagnostics::{MAX_SHOWN, ModelError, Span, closest, list};
use crate::geometry::{Mat3, Vec3};
use crate::schema::{Formula, Name, Reader};
use crate::symbolic::parse::ParseError;
use crate::symbolic::{Expr, ExprArena, Func, Node, Symbol, SymbolKind};
use crate::yaml::{self, Yaml};

/// Names that no parameter, input or coordinate may take.
const RESERVED: &[&str] = &[
    "t", "pi", "sin", "cos", "tan", "sqrt", "exp", "ln", "log", "atan", "ground", "self", "Self",
    "super", "crate", "_",
];

/// Which names a formula may use.
#[derive(Clone, Copy, PartialEq, Eq)]
pub(super) enum Scope {
    /// Numbers only (parameter defaults).
    Const,
    /// Parameters.
    Params,
    /// Parameters, inputs, time, coordinates and rates (`NAME_d`).
    State,
    /// Parameters and a spring's `stretch` and `rate` (the law of a spring between
    /// points).
    Spring,
}

pub(super) struct Builder {
    pub(super) r: Reader,
    pub(super) arena: ExprArena,
    pub(super) params: Vec<Param>,
    /// The symbol of each parameter by name, kept with `params` (formulas look names up
    /// here: rebuilding maps per formula made reading many parameters quadratic).
    pub(super) param_syms: FxHashMap<String, Symbol>,
    pub(super) inputs: Vec<(String, Symbol)>,
    /// The symbol of each input by name, kept with `inputs`.
    pub(super) input_syms: FxHashMap<String, Symbol>,
    pub(super) coords: Vec<Coord>,
    pub(super) speeds: Vec<Speed>,
    /// The kinematic equations, one per coordinate.
    pub(super) kinematics: Vec<Expr>,
    pub(super) quaternions: Vec<[usize; 4]>,
    /// The rotation with body speeds of each joint that has one, by joint name.
    pub(super) spins: Vec<(String, Spin)>,
    /// The index in `coords` of each coordinate by name.
    pub(super) coord_index: FxHashMap<String, usize>,
    pub(super) locked: FxHashMap<String, Expr>,
    /// The value of every symbol at the default parameters (zero for the others).
    pub(super) defaults: Vec<f64>,
    pub(super) beam_specs: Vec<BeamSpec>,
    pub(super) mass_specs: Vec<MassSpec>,
    /// Parameter values replacing the file's (see [`super::load_with`]).
    pub(super) overrides: FxHashMap<String, f64>,
    /// Where each name of the shared namespace (parameters, inputs, coordinates) was
    /// first defined.
    taken: FxHashMap<String, Span>,
}

impl Builder {
    pub(super) fn new(overrides: &[(String, f64)]) -> Builder {
        Builder {
            r: Reader::default(),
            arena: ExprArena::new(),
            params: Vec::new(),
            param_syms: FxHashMap::default(),
            inputs: Vec::new(),
            input_syms: FxHashMap::default(),
            coords: Vec::new(),
            speeds: Vec::new(),
            kinematics: Vec::new(),
            quaternions: Vec::new(),
            spins: Vec::new(),
            coord_index: FxHashMap::default(),
            locked: FxHashMap::default(),
            defaults: Vec::new(),
            beam_specs: Vec::new(),
            mass_specs: Vec::new(),
            overrides: overrides.iter().cloned().collect(),
            taken: FxHashMap::default(),
        }
    }

    /// The error of a locked coordinate named where a coordinate is expected: `so` says
    /// what that means here.
    pub(super) fn locked_here(&mut self, n: &Name, so: &str, help: &str) {
        self.err(
            ModelError::new(
                format!(
                    "coordinate `{}` is locked (held at its value by `locked`), so {so}",
                    n.text
                ),
                Some(n.span.clone()),
                n.path.clone(),
            )
            .help(help),
        );
    }

    pub(super) fn err(&mut self, e: ModelError) {
        self.r.error(e);
    }

    /// Takes `n` for a `what` (parameter, input, coordinate) in the shared namespace;
    /// false (with an error) if it is reserved or already defined.
    pub(super) fn claim(&mut self, n: &Name, what: &str) -> bool {
        if RESERVED.contains(&n.text.as_str()) {
            self.err(
                ModelError::new(
                    format!(
                        "`{}` is reserved and cannot name {} {what}",
                        n.text,
                        if what.starts_with(['a', 'e', 'i', 'o', 'u']) {
                            "an"
                        } else {
                            "a"
                        }
                    ),
                    Some(n.span.clone()),
                    n.path.clone(),
                )
                .label("reserved"),
            );
            return false;
        }
        if let Some(first) = self.taken.get(&n.text) {
            let first = first.clone();
            self.err(
                ModelError::new(
                    format!("name `{}` is defined twice", n.text),
                    Some(n.span.clone()),
                    n.path.clone(),
                )
                .label("second definition")
                .also(first, "first definition")
                .help("parameters, inputs and coordinates share one namespace"),
            );
            return false;
        }
        self.taken.insert(n.text.clone(), n.span.clone());
        true
    }

    /// Parses a formula whose names must be in `scope`; reports what is wrong with it.
    pub(super) fn parse(&mut self, f: &Formula, scope: Scope) -> Option<Expr> {
        let vars = self.spring_vars();
        let params = &self.param_syms;
        let inputs = &self.input_syms;
        let coord_index = &self.coord_index;
        let coords = |name: &str| coord_index.get(name).map(|&i| &self.coords[i]);
        let speeds = &self.speeds;
        let locked = &self.locked;
        let mut unknown_kind = None;
        let result = self
            .arena
            .parse_with(&f.text, |name: &str, a: &mut ExprArena| {
                if scope == Scope::Const {
                    unknown_kind =
                        Some("parameter defaults must be numbers or formulas of numbers");
                    return None;
                }
                if scope == Scope::Spring {
                    match name {
                        "stretch" => return Some(a.sym(vars.0)),
                        "rate" => return Some(a.sym(vars.1)),
                        _ => {}
                    }
                }
                if let Some(&s) = params.get(name) {
                    return Some(a.sym(s));
                }
                if scope == Scope::State {
                    if let Some(&s) = inputs.get(name) {
                        return Some(a.sym(s));
                    }
                    if name == "t" {
                        let s = a.symbol("t", SymbolKind::Time);
                        return Some(a.sym(s));
                    }
                    if let Some(c) = coords(name) {
                        return Some(a.sym(c.q));
                    }
                    if let Some(&e) = locked.get(name) {
                        return Some(e);
                    }
                    if let Some(base) = name.strip_suffix("_d")
                        && let Some(c) = coords(base)
                    {
                        if c.speed.is_none() {
                            unknown_kind = Some(
                                "the rate of a coordinate of a rotation with body speeds is not a state variable: use its speeds",
                            );
                            return None;
                        }
                        return Some(a.sym(c.u));
                    }
                    if let Some(sp) = speeds.iter().find(|s| s.coord.is_none() && s.name == name) {
                        return Some(a.sym(sp.u));
                    }
                } else if inputs.contains_key(name) || coords(name).is_some() || name == "t" {
                    unknown_kind = Some("only parameters may appear here");
                }
                None
            });
        match result {
            Ok(e) if has_non_finite(&self.arena, e) => {
                self.err(
                    ModelError::new(
                        format!("formula `{}` has a constant that is not finite", f.shown()),
                        Some(f.span.clone()),
                        f.path.clone(),
                    )
                    .label("not finite"),
                );
                None
            }
            Ok(e) => Some(e),
            Err(pe) => {
                self.parse_error(f, &pe, unknown_kind, scope);
                None
            }
        }
    }

    /// Reports a formula that does not parse, with what the scope allows and, for an
    /// unknown name, the closest parameter.
    fn parse_error(
        &mut self,
        f: &Formula,
        pe: &ParseError,
        unknown_kind: Option<&str>,
        scope: Scope,
    ) {
        let at = f.span_at(pe.offset, pe.len);
        let mut message = format!("in formula `{}`: {}", f.shown(), pe.message);
        if let Some(k) = unknown_kind
            && pe.message.starts_with("unknown name")
        {
            message = format!("{message} ({k})");
        }
        let mut e = ModelError::new(message, Some(at), f.path.clone()).label("here");
        // Suggestions cost a scan of every parameter: only for errors that will be shown.
        if pe.message.starts_with("unknown name")
            && scope != Scope::Const
            && self.r.errors.len() < MAX_SHOWN
        {
            let names: Vec<&str> = self.params.iter().map(|p| p.name.as_str()).collect();
            let word = &f.text[pe.offset.min(f.text.len())..(pe.offset + pe.len).min(f.text.len())];
            e = match closest(word, names.iter().copied()) {
                Some(c) => e.help(format!("did you mean `{c}`?")),
                None => e.help(format!("parameters: {}", list(&names))),
            };
        }
        if pe.message.starts_with("unknown name") {
            self.r.unknown(e);
        } else {
            self.err(e);
        }
    }

    /// The symbols `stretch` and `rate` of spring laws (created on first use).
    pub(super) fn spring_vars(&mut self) -> (Symbol, Symbol) {
        (
            // `#`: no name a formula can write, so no clash with a parameter's.
            self.arena.symbol("stretch#spring", SymbolKind::Free),
            self.arena.symbol("rate#spring", SymbolKind::Free),
        )
    }

    /// Parses and checks that the value at default parameters is finite.
    pub(super) fn value(&mut self, f: &Formula, scope: Scope) -> Option<Expr> {
        let e = self.parse(f, scope)?;
        if scope != Scope::State {
            let v = self.default_of(e);
            if !v.is_finite() {
                self.err(
                    ModelError::new(
                        format!(
                            "formula `{}` is not finite at the default parameters ({v})",
                            f.shown()
                        ),
                        Some(f.span.clone()),
                        f.path.clone(),
                    )
                    .label("not finite"),
                );
                return None;
            }
        }
        Some(e)
    }

    /// [`Builder::value`] of a formula that must be positive at the default parameters;
    /// `what` names it in the message.
    pub(super) fn positive(&mut self, f: &Formula, what: &str) -> Option<Expr> {
        let e = self.value(f, Scope::Params)?;
        let v = self.default_of(e);
        if v <= 0.0 {
            self.err(
                ModelError::new(
                    format!("{what} is {v} at the default parameters; it must be positive"),
                    Some(f.span.clone()),
                    f.path.clone(),
                )
                .label("not positive"),
            );
            return None;
        }
        Some(e)
    }

    /// The value of `e` at the default parameters (every other symbol zero).
    pub(super) fn default_of(&self, e: Expr) -> f64 {
        eval_at(&self.arena, e, &self.defaults)
    }

    /// Sets the default values of the symbols so far: the parameters', zero for the rest.
    pub(super) fn defaults_from_parameters(&mut self) {
        self.defaults = vec![0.0; self.arena.n_symbols()];
        for p in &self.params {
            self.defaults[p.sym.index()] = p.default;
        }
    }

    /// Three formulas `[a, b, c]`.
    pub(super) fn vec3(&mut self, y: &Yaml, path: &str, scope: Scope) -> Option<Vec3> {
        let fs = self.r.formulas(y, path, 3)?;
        let a = self.value(&fs[0], scope);
        let b = self.value(&fs[1], scope);
        let c = self.value(&fs[2], scope);
        Some([a?, b?, c?])
    }

    /// The axis of a revolute or prismatic joint: a number axis as [`Builder::axis`]
    /// takes, or a vector of parameter formulas; for the latter the rotation `R` (of
    /// parameters only) that takes the reference axis `u0` (`z`, or `−z` when the axis
    /// points mostly down `z` at the defaults) to the unit axis, with `u0`. The joint then
    /// turns or slides along `u0` between `R` and `Rᵀ`, which is the motion along the axis.
    pub(super) fn joint_axis(&mut self, y: &Yaml, path: &str) -> Option<([f64; 3], Option<Mat3>)> {
        if scalar_text(y).is_some() {
            return self.axis(y, path).map(|a| (a, None));
        }
        let v = self.vec3(y, path, Scope::Params)?;
        if v.iter().all(|&e| self.arena.as_num(e).is_some()) {
            return self.axis(y, path).map(|a| (a, None));
        }
        let vals = v.map(|e| self.default_of(e));
        let norm = vals.iter().map(|c| c * c).sum::<f64>().sqrt();
        if !(norm.is_finite() && norm > 0.0) {
            self.err(
                ModelError::new(
                    format!("axis is the zero vector (or not finite) at the default parameters: [{}, {}, {}]", vals[0], vals[1], vals[2]),
                    Some(y.span.clone()),
                    path,
                )
                .label("zero length"),
            );
            return None;
        }
        let a = &mut self.arena;
        let n2 = {
            let sq: Vec<Expr> = v.iter().map(|&e| a.mul(e, e)).collect();
            a.add_all(&sq)
        };
        let n = a.func(Func::Sqrt, n2);
        let inv = a.pow(n, -1);
        let u = v.map(|e| a.mul(e, inv));
        // Rodrigues from u0 = ±z to u: v = u0 × u, c = u0 · u, R = I + [v]× + [v]×²/(1 + c).
        let sign = if vals[2] / norm < -0.5 { -1.0 } else { 1.0 };
        let s = a.float(sign);
        let zero = a.zero();
        let vx = a.mul(s, u[1]);
        let vx = a.neg(vx);
        let vy = a.mul(s, u[0]);
        let w = [vx, vy, zero];
        let c = a.mul(s, u[2]);
        let one = a.one();
        let den = a.add(one, c);
        let k = a.pow(den, -1);
        // [v]× and its square.
        let cross = [
            [zero, a.neg(w[2]), w[1]],
            [w[2], zero, a.neg(w[0])],
            [a.neg(w[1]), w[0], zero],
        ];
        let sq = crate::geometry::mat_mul(a, &cross, &cross);
        let mut r = crate::geometry::ident(a);
        for i in 0..3 {
            for j in 0..3 {
                let t = a.mul(k, sq[i][j]);
                let e = a.add(r[i][j], cross[i][j]);
                r[i][j] = a.add(e, t);
            }
        }
        Some(([0.0, 0.0, sign], Some(r)))
    }

    /// A unit axis: `x`, `-y`… or a constant vector, normalized.
    pub(super) fn axis(&mut self, y: &Yaml, path: &str) -> Option<[f64; 3]> {
        if let Some(n) = scalar_text(y) {
            return self.named_axis(y, path, &n);
        }
        let v = self.vec3(y, path, Scope::Params)?;
        let vals = v.map(|e| self.default_of(e));
        if v.iter()
            .any(|&e| self.arena.depends_on_state(e) || self.arena.as_num(e).is_none())
        {
            // Axes must be constants so that partial velocities stay constant vectors.
            self.err(ModelError::new(
                "axis components must be numbers",
                Some(y.span.clone()),
                path,
            ));
            return None;
        }
        // Scaled by the largest component first, so that the norm neither overflows
        // (1e200) nor underflows (1e-200).
        let scale = vals.iter().fold(0.0f64, |s, c| s.max(c.abs()));
        let vals = vals.map(|c| if scale > 0.0 { c / scale } else { c });
        let norm = (vals[0] * vals[0] + vals[1] * vals[1] + vals[2] * vals[2]).sqrt();
        if norm == 0.0 {
            self.err(
                ModelError::new("axis is the zero vector", Some(y.span.clone()), path)
                    .label("zero length"),
            );
            return None;
        }
        Some(vals.map(|c| c / norm))
    }

    /// The axis written `n` (`x`, `y`, `z`, with an optional `-`).
    fn named_axis(&mut self, y: &Yaml, path: &str, n: &str) -> Option<[f64; 3]> {
        let (sign, letter) = match n.strip_prefix('-') {
            Some(rest) => (-1.0, rest),
            None => (1.0, n),
        };
        let v = match letter {
            "x" => [1.0, 0.0, 0.0],
            "y" => [0.0, 1.0, 0.0],
            "z" => [0.0, 0.0, 1.0],
            _ => {
                self.err(
                    ModelError::new(format!("`{n}` is not an axis"), Some(y.span.clone()), path)
                        .label("unknown axis")
                        .help("an axis is `x`, `y`, `z`, `-x`, `-y`, `-z` or a vector `[a, b, c]` of constants"),
                );
                return None;
            }
        };
        Some(v.map(|c| c * sign))
    }

    /// The index (0, 1, 2) of a body axis written `x`, `y` or `z`.
    pub(super) fn axis_index(&mut self, y: &Yaml, path: &str) -> Option<usize> {
        let n = self.r.name(y, path)?;
        match n.text.as_str() {
            "x" => Some(0),
            "y" => Some(1),
            "z" => Some(2),
            _ => {
                self.err(
                    ModelError::new(
                        format!("`{}` is not a body axis", n.text),
                        Some(n.span.clone()),
                        path,
                    )
                    .help("use `x`, `y` or `z`"),
                );
                None
            }
        }
    }

    /// The body named `n`.
    pub(super) fn body_ref(&mut self, n: &Name, bodies: &[Body]) -> Option<BodyId> {
        match bodies.iter().position(|x| x.name == n.text) {
            Some(i) => Some(i),
            None => {
                let names: Vec<&str> = bodies.iter().map(|x| x.name.as_str()).collect();
                self.r.unknown(
                    ModelError::new(
                        format!("unknown body `{}`", n.text),
                        Some(n.span.clone()),
                        n.path.clone(),
                    )
                    .label("not defined under `bodies`")
                    .help(format!(
                        "bodies (and frames) in this model: {}",
                        list(&names)
                    )),
                );
                None
            }
        }
    }
}

/// The text of a scalar that is not null.
pub(super) fn scalar_text(y: &Yaml) -> Option<String> {
    match &y.value {
        yaml::Value::Scalar { text, .. } if !y.is_null() => Some(text.clone()),
        _ => None,
    }
}

/// The nodes `e` depends on, itself included, children before parents.
fn subtree(a: &ExprArena, e: Expr) -> Vec<Expr> {
    let mut seen: FxHashSet<Expr> = FxHashSet::default();
    let mut stack = vec![e];
    let mut out = Vec::new();
    while let Some(x) = stack.pop() {
        if !seen.insert(x) {
            continue;
        }
        out.push(x);
        stack.extend_from_slice(a.node(x).children());
    }
    // Children are created before their parents.
    out.sort_unstable();
    out
}

/// The value of `e` with `symbols[s.index()]` for each symbol (zero past the end),
/// computed as [`ExprArena::eval`] does but visiting only the nodes `e` depends on: the
/// arena's evaluator sets up a memo as long as the whole arena, which made reading `n`
/// parameters (one evaluation each, the arena growing with each) cost `n²`.
pub(super) fn eval_at(a: &ExprArena, e: Expr, symbols: &[f64]) -> f64 {
    if let Some(n) = a.as_num(e) {
        return n.to_f64();
    }
    let mut memo: FxHashMap<Expr, f64> = FxHashMap::default();
    for x in subtree(a, e) {
        let value = |y: &Expr| memo[y];
        let v = match a.node(x) {
            Node::Num(n) => n.to_f64(),
            Node::Sym(s) => symbols.get(s.index()).copied().unwrap_or(0.0),
            Node::Add(c) => c.iter().map(value).sum(),
            Node::Mul(c) => c.iter().map(value).product(),
            Node::Pow(b, k) => value(b).powi(*k),
            Node::Fn(f, b) => f.apply(value(b)),
            Node::Op(op, c) => op.apply_with(c, |y| memo[&y]),
        };
        memo.insert(x, v);
    }
    memo[&e]
}

/// Whether a constant of `e` is NaN or infinite: [`ExprArena::has_non_finite`], visiting
/// only the nodes `e` depends on (that one marks nodes in a table as long as the arena up
/// to `e`, which made checking each of many formulas quadratic).
fn has_non_finite(a: &ExprArena, e: Expr) -> bool {
    if let Some(n) = a.as_num(e) {
        return !n.to_f64().is_finite();
    }
    subtree(a, e)
        .into_iter()
        .any(|x| matches!(a.node(x), Node::Num(n) if !n.to_f64().is_finite()))
}

#[cfg(test)]
mod tests {
    use super::super::{load_err, load_ok};

    const PENDULUM: &str = "parameters: {m: 1}\ninputs: [tau]\nbodies:\n  - {name: b, mass: m, inertia: [1, 1, 1]}\njoints:\n  - {name: j, kind: revolute, parent: ground, child: b, coordinate: q}\n";

    #[test]
    fn names_are_claimed_once_in_one_namespace() {
        let err = load_err(&PENDULUM.replace("inputs: [tau]", "inputs: [m]"));
        assert!(err.contains("name `m` is defined twice"), "{err}");
        let err = load_err(&PENDULUM.replace("coordinate: q", "coordinate: tau"));
        assert!(err.contains("name `tau` is defined twice"), "{err}");
        let err = load_err(&PENDULUM.replace("inputs: [tau]", "inputs: [sin]"));
        assert!(
            err.contains("`sin` is reserved and cannot name an input"),
            "{err}"
        );
    }

    #[test]
    fn formulas_may_use_the_names_of_their_scope() {
        let err = load_err(&PENDULUM.replace("mass: m", "mass: tau"));
        assert!(
            err.contains("in formula `tau`: unknown name `tau` (only parameters may appear here)"),
            "{err}"
        );
        let err = load_err(&PENDULUM.replace("{m: 1}", "{m: 1, n: m}"));
        assert!(
            err.contains("(parameter defaults must be numbers or formulas of numbers)"),
            "{err}"
        );
        let err = load_err(&PENDULUM.replace("mass: m", "mass: 1/(m-1)"));
        assert!(
            err.contains("formula `1/(m-1)` is not finite at the default parameters (inf)"),
            "{err}"
        );
        let err = load_err(&format!(
            "{PENDULUM}forces:\n  - {{coordinate: q, value: tau*q_d + x}}\n"
        ));
        assert!(err.contains("unknown name `x`"), "{err}");
    }

    #[test]
    fn an_axis_is_a_letter_or_a_constant_vector() {
        let err = load_err(&PENDULUM.replace("coordinate: q", "coordinate: q, axis: w"));
        assert!(err.contains("`w` is not an axis"), "{err}");
        let err = load_err(&PENDULUM.replace("coordinate: q", "coordinate: q, axis: [0, 0, 0]"));
        assert!(err.contains("axis is the zero vector"), "{err}");
        // A revolute axis may be a vector of parameters (the motion along z between a
        // fixed rotation and its inverse), not of the state, and not zero at the defaults.
        let m = load_ok(&PENDULUM.replace("coordinate: q", "coordinate: q, axis: [m, 0, 0]"));
        assert!(
            m.frames
                .iter()
                .any(|f| f.dof.as_ref().is_some_and(|d| d.axis == [0.0, 0.0, 1.0]))
        );
        let err = load_err(&PENDULUM.replace("coordinate: q", "coordinate: q, axis: [q, 0, 0]"));
        assert!(err.contains("unknown name `q`"), "{err}");
        let err =
            load_err(&PENDULUM.replace("coordinate: q", "coordinate: q, axis: [m - 1, 0, 0]"));
        assert!(
            err.contains("axis is the zero vector (or not finite) at the default parameters"),
            "{err}"
        );
        // Custom motions keep number axes.
        let err = load_err(&PENDULUM.replace(
            "kind: revolute, parent: ground, child: b, coordinate: q",
            "kind: custom, parent: ground, child: b, motions: [{rotate: {axis: [m, 0, 0], coordinate: q}}]",
        ));
        assert!(err.contains("axis components must be numbers"), "{err}");
    }

    /// The norm of [1e200, 1e200, 0] overflowed to infinity and the axis became zero
    /// (a model with `w11 = 0`), that of [1e-200, 1e-200, 0] underflowed to "the zero
    /// vector": both are the axis (1, 1, 0)/√2.
    #[test]
    fn axes_of_extreme_size_are_normalized_safely() {
        for big in ["1e200", "1e-200", "1"] {
            let axis = format!("axis: [{big}, {big}, 0]");
            let m = load_ok(&PENDULUM.replace("coordinate: q", &format!("coordinate: q, {axis}")));
            let dof = m
                .frames
                .iter()
                .find_map(|f| f.dof.clone())
                .expect("a joint DOF");
            let h = 1.0 / 2f64.sqrt();
            assert_eq!(dof.axis, [h, h, 0.0], "{axis}");
        }
        // A component that overflows is already refused as a formula, with its place.
        let err =
            load_err(&PENDULUM.replace("coordinate: q", "coordinate: q, axis: [1e400, 0, 0]"));
        assert!(
            err.contains("`1e400` is too large for double precision"),
            "{err}"
        );
    }
}
