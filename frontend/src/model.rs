//! The validated model: typed ids, every value an expression in one [`ExprArena`], the
//! kinematic tree flattened into elementary frames (one per joint motion), parents
//! before children.

use rustc_hash::{FxHashMap, FxHashSet};

use crate::diagnostics::{ModelError, ModelErrors, Span, closest, list, stem};
use crate::geometry::{
    Mat3, Vec3, ident, is_identity, mat_mul, mat_vec, rotation, scale_axis, vec_add,
};
use crate::schema::{Fields, Formula, Name, Reader, join};
use crate::shapes::{Family, Normalization, Shapes};
use crate::symbolic::{Expr, ExprArena, Node, Num, Symbol, SymbolKind};
use crate::yaml::{self, Yaml};

/// Index of a body; 0 is the ground (inertial frame `N`).
pub type BodyId = usize;
/// Index of an elementary frame; 0 is the ground frame.
pub type FrameId = usize;

/// A named parameter with its default value.
#[derive(Clone, Debug)]
pub struct Param {
    /// Name.
    pub name: String,
    /// Default value.
    pub default: f64,
    /// Symbol.
    pub sym: Symbol,
}

/// A generalized coordinate `q_i` with its rate `q̇_i` (the generalized speed `u_i`).
#[derive(Clone, Debug)]
pub struct Coord {
    /// Name.
    pub name: String,
    /// Symbol of the coordinate.
    pub q: Symbol,
    /// Symbol of its rate.
    pub u: Symbol,
    /// Symbol of its acceleration `q̈_i`.
    pub a: Symbol,
}

/// A rigid body: mass, centre of mass and central inertia in its own frame.
#[derive(Clone, Debug)]
pub struct Body {
    /// Name.
    pub name: String,
    /// Mass.
    pub mass: Expr,
    /// Centre of mass in the body frame.
    pub com: Vec3,
    /// Inertia tensor about the centre of mass, body-frame axes.
    pub inertia: Mat3,
    /// The body's frame.
    pub frame: FrameId,
}

/// Kind of a joint degree of freedom.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DofKind {
    /// Rotation about `axis` (in child coordinates, equal to parent coordinates).
    Rotation,
    /// Translation along `axis` (in parent coordinates).
    Translation,
}

/// The degree of freedom of an elementary frame.
#[derive(Clone, Debug)]
pub struct Dof {
    /// Coordinate index.
    pub coord: usize,
    /// Rotation or translation.
    pub kind: DofKind,
    /// Unit axis (constant).
    pub axis: [f64; 3],
}

/// An elementary frame: `origin = parent origin + trans` (parent coordinates),
/// `R_parent←frame = rot`.
#[derive(Clone, Debug)]
pub struct Frame {
    /// Parent frame.
    pub parent: FrameId,
    /// Rotation from this frame's coordinates to the parent's.
    pub rot: Mat3,
    /// Offset of this frame's origin from the parent's, in parent coordinates.
    pub trans: Vec3,
    /// Its degree of freedom, if any.
    pub dof: Option<Dof>,
    /// The parameter-only part of `rot`: `rot = fixed_rot · R(axis, q)` for a rotation DOF,
    /// `rot = fixed_rot` otherwise.
    pub fixed_rot: Mat3,
    /// The parameter-only part of `trans`: `trans = fixed_trans + axis · q` for a
    /// translation DOF, `trans = fixed_trans` otherwise.
    pub fixed_trans: Vec3,
    /// The body whose frame this is, if any.
    pub body: Option<BodyId>,
    /// The joint that created it (`None` for the ground).
    pub joint: Option<usize>,
}

/// A joint between two bodies.
#[derive(Clone, Debug)]
pub struct Joint {
    /// Name.
    pub name: String,
    /// Parent body.
    pub parent: BodyId,
    /// Child body.
    pub child: BodyId,
}

/// A linear spring on a coordinate: generalized force `-k (q - rest)`.
#[derive(Clone, Debug)]
pub struct Spring {
    /// Coordinate index.
    pub coord: usize,
    /// Stiffness.
    pub k: Expr,
    /// Rest value of the coordinate.
    pub rest: Expr,
}

/// A linear dashpot on a coordinate: generalized force `-c q̇`.
#[derive(Clone, Debug)]
pub struct Damper {
    /// Coordinate index.
    pub coord: usize,
    /// Coefficient.
    pub c: Expr,
}

/// A force and torque on a body, applied at a point of it.
#[derive(Clone, Debug)]
pub struct Load {
    /// The body.
    pub body: BodyId,
    /// Application point in the body frame.
    pub at: Vec3,
    /// The body whose frame the components are given in.
    pub frame: BodyId,
    /// Force components.
    pub force: Vec3,
    /// Torque components.
    pub torque: Vec3,
    /// Where the load is written (for messages).
    pub span: Span,
}

/// A named point of interest fixed in a body.
#[derive(Clone, Debug)]
pub struct Point {
    /// Name.
    pub name: String,
    /// The body.
    pub body: BodyId,
    /// Position in the body frame.
    pub at: Vec3,
    /// Where it is, as written.
    pub location: Location,
}

/// A uniform Euler-Bernoulli beam body, lying along a body axis from the body frame's
/// origin and deflecting along another, described by assumed modes.
#[derive(Clone, Debug)]
pub struct Beam {
    /// The body.
    pub body: BodyId,
    /// The body's name.
    pub name: String,
    /// Length `l`.
    pub length: Expr,
    /// Total mass (`ρ l`).
    pub mass: Expr,
    /// Flexural rigidity `EI`.
    pub ei: Expr,
    /// Index (0..3) of the body axis the beam lies along.
    pub axis: usize,
    /// Index of the body axis it deflects along.
    pub deflection: usize,
    /// The mode shapes.
    pub shapes: Shapes,
    /// Modal coordinate of each mode (coordinate indices).
    pub coords: Vec<usize>,
    /// Whether the second-order axial shortening is included.
    pub foreshortening: bool,
}

/// A mass attached to a body's frame whose position in that frame may depend on
/// coordinates that are not joint motions (modal coordinates, absorber sliders): a point
/// mass, or a whole beam (then `rho` is the material point at abscissa `x`, written with
/// field symbols, and every sum over the mass is an integral along the beam).
#[derive(Clone, Debug)]
pub struct Element {
    /// The body whose frame carries it.
    pub body: BodyId,
    /// Its mass.
    pub mass: Expr,
    /// Position relative to the body frame origin, body coordinates.
    pub rho: Vec3,
    /// The beam it is distributed along, if any.
    pub beam: Option<usize>,
}

/// Where on a body something sits.
#[derive(Clone, Debug)]
pub enum Location {
    /// A point fixed in a rigid body's frame.
    Rigid(Vec3),
    /// The material point at abscissa `x` of a beam (it moves with the deflection).
    Material {
        /// The beam.
        beam: usize,
        /// Its abscissa (parameters only).
        x: Expr,
    },
}

/// A point mass, as written (its [`Element`] carries the derived position).
#[derive(Clone, Debug)]
pub struct PointMass {
    /// The body.
    pub body: BodyId,
    /// Mass.
    pub mass: Expr,
    /// Where.
    pub at: Location,
}

/// A slider absorber, as written (its [`Element`] carries the derived position).
#[derive(Clone, Debug)]
pub struct Absorber {
    /// The body.
    pub body: BodyId,
    /// Mass.
    pub mass: Expr,
    /// Attachment.
    pub at: Location,
    /// Equilibrium offset along the slider.
    pub offset: Expr,
    /// Fixed slider axis in the body frame, or `None` for the local normal of the beam.
    pub axis: Option<[f64; 3]>,
    /// Its coordinate.
    pub coord: usize,
}

/// A named quantity computed from parameters at bind time.
#[derive(Clone, Debug)]
pub struct Derived {
    /// Its symbol.
    pub sym: Symbol,
    /// Printed name (`B2`, `phi(r)`, `k11`).
    pub name: String,
    /// Definition in parameters.
    pub def: Expr,
    /// What it is, for the readable equations.
    pub meaning: String,
}

/// A function of the abscissa along a beam, as it appears in integrands.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum FieldAtom {
    /// The abscissa `x` itself.
    X,
    /// Mode shape `φ_i(x)`.
    Phi(usize),
    /// Foreshortening function `B_ij(x) = ∫₀^x φ_i' φ_j'` (i ≤ j).
    Fore(usize, usize),
}

/// A validated model.
pub struct Model {
    /// Name (file stem).
    pub name: String,
    /// Where it was read from (workspace-relative).
    pub origin: String,
    /// Free text from the file.
    pub description: String,
    /// All expressions.
    pub arena: ExprArena,
    /// Parameters, in file order.
    pub params: Vec<Param>,
    /// Generalized coordinates, in model order.
    pub coords: Vec<Coord>,
    /// Inputs, in file order, with their symbols.
    pub inputs: Vec<(String, Symbol)>,
    /// Time.
    pub time: Symbol,
    /// Bodies; 0 is the ground.
    pub bodies: Vec<Body>,
    /// Elementary frames, parents first; 0 is the ground.
    pub frames: Vec<Frame>,
    /// Joints.
    pub joints: Vec<Joint>,
    /// Springs.
    pub springs: Vec<Spring>,
    /// Dampers.
    pub dampers: Vec<Damper>,
    /// Generalized forces on coordinates (inputs and formulas).
    pub gen_forces: Vec<(usize, Expr)>,
    /// Forces and torques on bodies.
    pub loads: Vec<Load>,
    /// Gravitational acceleration in the ground frame.
    pub gravity: Option<Vec3>,
    /// Named points.
    pub points: Vec<Point>,
    /// Beams.
    pub beams: Vec<Beam>,
    /// Masses that move relative to their body frame.
    pub elements: Vec<Element>,
    /// Quantities computed from parameters at bind time.
    pub derived: Vec<Derived>,
    /// Field symbols of the beams: (beam, atom), by field index.
    pub fields: Vec<(usize, FieldAtom, Symbol)>,
    /// Coupled linear stiffness `Σ_j K_ij q_j` (modal strain energy): `(i, j, K_ij)`.
    pub stiffness: Vec<(usize, usize, Expr)>,
    /// Point masses, as written.
    pub point_masses: Vec<PointMass>,
    /// Absorbers, as written.
    pub absorbers: Vec<Absorber>,
}

impl Model {
    /// Number of coordinates.
    pub fn n_q(&self) -> usize {
        self.coords.len()
    }

    /// Default values of every symbol (parameters at defaults, the rest zero), indexed by symbol.
    pub fn default_symbol_values(&self) -> Vec<f64> {
        let mut v = vec![0.0; self.arena.n_symbols()];
        for p in &self.params {
            v[p.sym.index()] = p.default;
        }
        self.fill_derived(&mut v);
        v
    }

    /// Sets the values of the derived symbols from the parameter values in `v`.
    pub fn fill_derived(&self, v: &mut [f64]) {
        for d in &self.derived {
            v[d.sym.index()] = self.arena.eval(d.def, v);
        }
    }

    /// The field symbol of `atom` on beam `beam`, created if new.
    pub fn field(&mut self, beam: usize, atom: FieldAtom) -> Expr {
        if let Some(&(_, _, s)) = self.fields.iter().find(|f| f.0 == beam && f.1 == atom) {
            return self.arena.sym(s);
        }
        let s = field_symbol(&mut self.arena, &mut self.fields, beam, atom);
        self.arena.sym(s)
    }
}

const TOP_FIELDS: &[&str] = &[
    "description",
    "parameters",
    "inputs",
    "coordinates",
    "locked",
    "gravity",
    "bodies",
    "joints",
    "forces",
    "points",
    "absorbers",
];
const BODY_FIELDS: &[&str] = &["name", "mass", "com", "inertia", "beam", "point_masses"];
const BEAM_FIELDS: &[&str] = &[
    "length",
    "mass",
    "mass_per_length",
    "density",
    "area",
    "EI",
    "axis",
    "deflection",
    "modes",
    "shapes",
    "normalization",
    "coordinates",
    "damping",
    "foreshortening",
];
const ABSORBER_FIELDS: &[&str] = &[
    "name",
    "body",
    "at",
    "mass",
    "offset",
    "direction",
    "coordinate",
    "spring",
    "damper",
];
const JOINT_FIELDS: &[&str] = &[
    "name",
    "kind",
    "parent",
    "child",
    "origin",
    "rotation",
    "axis",
    "coordinate",
    "coordinates",
    "motions",
    "spring",
    "damper",
    "rest",
];
const JOINT_KINDS: &[&str] = &[
    "revolute",
    "prismatic",
    "gimbal",
    "free",
    "compliant",
    "fixed",
    "custom",
];
const COMPLIANT_DOFS: &[&str] = &["sx", "sy", "sz", "ax", "ay", "az"];
const RESERVED: &[&str] = &[
    "t", "pi", "sin", "cos", "tan", "sqrt", "exp", "ln", "log", "atan", "ground", "self", "Self",
    "super", "crate", "_",
];

/// Which names a formula may use.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Scope {
    /// Numbers only (parameter defaults).
    Const,
    /// Parameters.
    Params,
    /// Parameters, inputs, time, coordinates and rates (`NAME_d`).
    State,
}

/// One motion of a joint before lowering into frames.
struct MotionSpec {
    kind: DofKind,
    axis: [f64; 3],
    /// A fixed amount, or a coordinate (by name) with its spring, damper and rest.
    amount: Amount,
}

#[allow(clippy::large_enum_variant, reason = "a handful per model, built once")]
enum Amount {
    Fixed(Expr),
    Coord {
        name: Name,
        spring: Option<Formula>,
        damper: Option<Formula>,
        rest: Option<Formula>,
    },
}

struct Builder {
    r: Reader,
    arena: ExprArena,
    params: Vec<Param>,
    /// The symbol of each parameter by name, kept with `params` (formulas look names up
    /// here: rebuilding maps per formula made reading many parameters quadratic).
    param_syms: FxHashMap<String, Symbol>,
    inputs: Vec<(String, Symbol)>,
    /// The symbol of each input by name, kept with `inputs`.
    input_syms: FxHashMap<String, Symbol>,
    coords: Vec<Coord>,
    /// The index in `coords` of each coordinate by name.
    coord_index: FxHashMap<String, usize>,
    locked: FxHashMap<String, Expr>,
    defaults: Vec<f64>,
    beam_specs: Vec<BeamSpec>,
    mass_specs: Vec<MassSpec>,
    /// Parameter values replacing the file's (see [`load_with`]).
    overrides: FxHashMap<String, f64>,
}

impl Builder {
    fn err(&mut self, e: ModelError) {
        self.r.error(e);
    }

    fn parse(&mut self, f: &Formula, scope: Scope) -> Option<Expr> {
        let params = &self.param_syms;
        let inputs = &self.input_syms;
        let coord_index = &self.coord_index;
        let coords = |name: &str| coord_index.get(name).map(|&i| &self.coords[i]);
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
                        return Some(a.sym(c.u));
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
                    && self.r.errors.len() < crate::diagnostics::MAX_SHOWN
                {
                    let names: Vec<&str> = self.params.iter().map(|p| p.name.as_str()).collect();
                    let word = &f.text
                        [pe.offset.min(f.text.len())..(pe.offset + pe.len).min(f.text.len())];
                    e = match closest(word, names.iter().copied()) {
                        Some(c) => e.help(format!("did you mean `{c}`?")),
                        None => e.help(format!("parameters: {}", list(&names))),
                    };
                }
                self.err(e);
                None
            }
        }
    }

    /// Parses and checks that the value at default parameters is finite.
    fn value(&mut self, f: &Formula, scope: Scope) -> Option<Expr> {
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

    /// The value of `e` at the default parameters (every other symbol zero).
    fn default_of(&self, e: Expr) -> f64 {
        eval_at(&self.arena, e, &self.defaults)
    }

    fn vec3(&mut self, y: &Yaml, path: &str, scope: Scope) -> Option<Vec3> {
        let fs = self.r.formulas(y, path, 3)?;
        let a = self.value(&fs[0], scope);
        let b = self.value(&fs[1], scope);
        let c = self.value(&fs[2], scope);
        Some([a?, b?, c?])
    }

    fn axis(&mut self, y: &Yaml, path: &str) -> Option<[f64; 3]> {
        if let Some(n) = self.r_name_opt(y) {
            let (sign, letter) = match n.strip_prefix('-') {
                Some(rest) => (-1.0, rest.to_owned()),
                None => (1.0, n.clone()),
            };
            let v = match letter.as_str() {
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
            return Some(v.map(|c| c * sign));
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

    fn r_name_opt(&self, y: &Yaml) -> Option<String> {
        match &y.value {
            yaml::Value::Scalar { text, .. } if !y.is_null() => Some(text.clone()),
            _ => None,
        }
    }
}

/// Reads and validates a model file. `origin` names the file in messages.
pub fn load(src: &str, origin: &str) -> Result<Model, ModelErrors> {
    load_with(src, origin, &[])
}

/// [`load`] with parameter values replacing the file's defaults, so that every check made
/// at the defaults (positive masses and lengths, inertias, points inside beams, finite
/// values) is made at these values: what a scenario or `--set` binds is validated like
/// the file. Names that are not parameters are ignored here (callers report them).
pub fn load_with(
    src: &str,
    origin: &str,
    overrides: &[(String, f64)],
) -> Result<Model, ModelErrors> {
    let result = build_model(src, origin, overrides);
    if overrides.is_empty() {
        return result;
    }
    result.map_err(|mut e| {
        for err in &mut e.errors {
            err.message = err
                .message
                .replace("at the default parameters", "at the parameters given");
        }
        e
    })
}

fn build_model(src: &str, origin: &str, overrides: &[(String, f64)]) -> Result<Model, ModelErrors> {
    let fail = |errors: Vec<ModelError>| ModelErrors::new(origin, src, errors);
    let root = yaml::parse(src).map_err(|e| fail(vec![*e]))?;
    let mut b = Builder {
        r: Reader::default(),
        arena: ExprArena::new(),
        params: Vec::new(),
        param_syms: FxHashMap::default(),
        inputs: Vec::new(),
        input_syms: FxHashMap::default(),
        coords: Vec::new(),
        coord_index: FxHashMap::default(),
        locked: FxHashMap::default(),
        defaults: Vec::new(),
        beam_specs: Vec::new(),
        mass_specs: Vec::new(),
        overrides: overrides.iter().cloned().collect(),
    };
    let model = build(&mut b, &root, origin);
    if !b.r.errors.is_empty() {
        let errors = std::mem::take(&mut b.r.errors);
        return Err(fail(errors));
    }
    model.ok_or_else(|| {
        fail(vec![ModelError::new(
            "the model could not be read",
            None,
            "",
        )])
    })
}

fn build(b: &mut Builder, root: &Yaml, origin: &str) -> Option<Model> {
    let top = b.r.map(root, "", TOP_FIELDS, &["bodies", "joints"])?;
    let name = stem(origin);
    let description = top
        .get("description")
        .and_then(|y| b.r.text(y, "description"))
        .unwrap_or_default();
    let mut taken: FxHashMap<String, Span> = FxHashMap::default();
    let mut claim = |b: &mut Builder, n: &Name, what: &str| -> bool {
        if RESERVED.contains(&n.text.as_str()) {
            b.err(
                ModelError::new(
                    format!("`{}` is reserved and cannot name a {what}", n.text),
                    Some(n.span.clone()),
                    n.path.clone(),
                )
                .label("reserved"),
            );
            return false;
        }
        if let Some(first) = taken.get(&n.text) {
            b.err(
                ModelError::new(
                    format!("name `{}` is defined twice", n.text),
                    Some(n.span.clone()),
                    n.path.clone(),
                )
                .label("second definition")
                .also(first.clone(), "first definition")
                .help("parameters, inputs and coordinates share one namespace"),
            );
            return false;
        }
        taken.insert(n.text.clone(), n.span.clone());
        true
    };

    // Parameters: constants only, bound by name.
    if let Some(y) = top.get("parameters") {
        read_parameters(b, y, &mut claim);
    }
    if let Some(y) = top.get("inputs")
        && let Some(items) = b.r.list(y, "inputs")
    {
        for (i, item) in items.iter().enumerate() {
            if let Some(n) = b.r.name(item, &format!("inputs[{i}]"))
                && claim(b, &n, "input")
            {
                let s = b.arena.symbol(&n.text, SymbolKind::Input(b.inputs.len()));
                b.inputs.push((n.text.clone(), s));
                b.input_syms.insert(n.text.clone(), s);
            }
        }
    }
    b.defaults = vec![0.0; b.arena.n_symbols()];
    for p in &b.params {
        b.defaults[p.sym.index()] = p.default;
    }

    // Locked coordinates: replaced by their (parameter) values everywhere.
    let mut locked_names: Vec<Name> = Vec::new();
    if let Some(y) = top.get("locked")
        && let Some(fields) = b.r.map_any(y, "locked")
    {
        for (k, key, v) in fields {
            let path = join("locked", &k);
            let Some(n) = b.r.name(&key, &path) else {
                continue;
            };
            if !claim(b, &n, "coordinate") {
                continue;
            }
            if let Some(f) = b.r.formula(&v, &path)
                && let Some(e) = b.value(&f, Scope::Params)
            {
                b.locked.insert(k.clone(), e);
            }
            locked_names.push(n);
        }
    }

    // Bodies.
    let mut bodies = vec![Body {
        name: "ground".into(),
        mass: b.arena.zero(),
        com: [b.arena.zero(); 3],
        inertia: [[b.arena.zero(); 3]; 3],
        frame: 0,
    }];
    let mut body_spans: Vec<Span> = vec![Span { start: 0, end: 0 }];
    let body_items: Vec<Yaml> = top
        .get("bodies")
        .and_then(|y| b.r.list(y, "bodies"))
        .map(<[Yaml]>::to_vec)
        .unwrap_or_default();
    let mut body_fields = Vec::new();
    for (i, item) in body_items.iter().enumerate() {
        let path = format!("bodies[{i}]");
        let Some(f) = b.r.map(item, &path, BODY_FIELDS, &["name"]) else {
            continue;
        };
        let Some(n) = f.get("name").and_then(|y| b.r.name(y, &f.path("name"))) else {
            continue;
        };
        if n.text == "ground" {
            b.err(ModelError::new(
                "`ground` is the inertial frame and cannot be defined as a body",
                Some(n.span.clone()),
                n.path.clone(),
            ));
            continue;
        }
        if let Some(j) = bodies.iter().position(|x| x.name == n.text) {
            b.err(
                ModelError::new(
                    format!("body `{}` is defined twice", n.text),
                    Some(n.span.clone()),
                    n.path.clone(),
                )
                .label("second definition")
                .also(body_spans[j].clone(), "first definition"),
            );
            continue;
        }
        let zero = b.arena.zero();
        bodies.push(Body {
            name: n.text.clone(),
            mass: zero,
            com: [zero; 3],
            inertia: [[zero; 3]; 3],
            frame: 0,
        });
        body_spans.push(n.span.clone());
        body_fields.push((bodies.len() - 1, f));
    }
    if body_items.is_empty() && top.get("bodies").is_some() {
        b.err(ModelError::new(
            "the model has no bodies",
            top.get("bodies").map(|y| y.span.clone()),
            "bodies",
        ));
    }
    for (id, f) in &body_fields {
        read_body(b, f, *id, &mut bodies[*id]);
    }

    // Joints: pass 1 collects coordinates in order of appearance.
    let joint_items: Vec<Yaml> = top
        .get("joints")
        .and_then(|y| b.r.list(y, "joints"))
        .map(<[Yaml]>::to_vec)
        .unwrap_or_default();
    let mut joint_specs = Vec::new();
    for (i, item) in joint_items.iter().enumerate() {
        let path = format!("joints[{i}]");
        if let Some(spec) = read_joint(b, item, &path) {
            if let Some(first) = joint_specs
                .iter()
                .find(|j: &&JointSpec| j.name.text == spec.name.text)
            {
                b.err(
                    ModelError::new(
                        format!("joint `{}` is defined twice", spec.name.text),
                        Some(spec.name.span.clone()),
                        spec.name.path.clone(),
                    )
                    .label("second definition")
                    .also(first.name.span.clone(), "first definition"),
                );
            }
            joint_specs.push(spec);
        }
    }
    let mut coord_names: Vec<Name> = Vec::new();
    for j in &joint_specs {
        let mut names: Vec<&Name> = j
            .motions
            .iter()
            .filter_map(|m| {
                if let Amount::Coord { name, .. } = &m.amount {
                    Some(name)
                } else {
                    None
                }
            })
            .collect();
        if let Some(order) = &j.coord_order {
            names.sort_by_key(|n| order.iter().position(|o| *o == n.text));
        }
        for name in names {
            if !b.locked.contains_key(&name.text) && claim(b, name, "coordinate") {
                coord_names.push(name.clone());
            }
        }
    }
    for spec in &b
        .beam_specs
        .iter()
        .map(|s| s.coords.clone())
        .collect::<Vec<_>>()
    {
        for name in spec {
            if claim(b, name, "coordinate") {
                coord_names.push(name.clone());
            }
        }
    }
    let mut absorber_specs = Vec::new();
    if let Some(y) = top.get("absorbers")
        && let Some(items) = b.r.list(y, "absorbers")
    {
        for (i, item) in items.iter().enumerate() {
            if let Some(a) = read_absorber(b, item, &format!("absorbers[{i}]"), &bodies)
                && claim(b, &a.coord, "coordinate")
            {
                coord_names.push(a.coord.clone());
                absorber_specs.push(a);
            }
        }
    }
    for n in &locked_names {
        let known = joint_specs.iter().any(|j| {
            j.motions
                .iter()
                .any(|m| matches!(&m.amount, Amount::Coord { name, .. } if name.text == n.text))
        });
        if !known {
            b.err(
                ModelError::new(
                    format!(
                        "locked coordinate `{}` is not a coordinate of any joint",
                        n.text
                    ),
                    Some(n.span.clone()),
                    n.path.clone(),
                )
                .label("unknown coordinate"),
            );
        }
    }
    if let Some(y) = top.get("coordinates")
        && let Some(items) = b.r.list(y, "coordinates")
    {
        let mut order = Vec::new();
        for (i, item) in items.iter().enumerate() {
            let Some(n) = b.r.name(item, &format!("coordinates[{i}]")) else {
                continue;
            };
            match coord_names.iter().position(|c| c.text == n.text) {
                Some(_) if order.iter().any(|o: &Name| o.text == n.text) => {
                    b.err(ModelError::new(
                        format!("coordinate `{}` is listed twice", n.text),
                        Some(n.span.clone()),
                        n.path.clone(),
                    ));
                }
                Some(_) => order.push(n),
                None => {
                    let names: Vec<&str> = coord_names.iter().map(|c| c.text.as_str()).collect();
                    b.err(
                        ModelError::new(
                            format!("unknown coordinate `{}`", n.text),
                            Some(n.span.clone()),
                            n.path.clone(),
                        )
                        .help(format!("coordinates of the joints: {}", list(&names))),
                    );
                }
            }
        }
        for c in &coord_names {
            if !order.iter().any(|o| o.text == c.text) {
                b.err(
                    ModelError::new(
                        format!("coordinate `{}` is missing from `coordinates`", c.text),
                        Some(y.span.clone()),
                        "coordinates",
                    )
                    .help("list every coordinate once, or leave `coordinates` out"),
                );
            }
        }
        if order.len() == coord_names.len() {
            coord_names = order;
        }
    }
    for (i, n) in coord_names.iter().enumerate() {
        let q = b.arena.symbol(&n.text, SymbolKind::Coord(i));
        b.coords.push(Coord {
            name: n.text.clone(),
            q,
            u: q,
            a: q,
        });
        b.coord_index.insert(n.text.clone(), i);
    }
    for i in 0..b.coords.len() {
        let u = b
            .arena
            .symbol(&format!("{}'", b.coords[i].name), SymbolKind::Speed(i));
        b.coords[i].u = u;
    }
    for i in 0..b.coords.len() {
        let name = format!("{}''", b.coords[i].name);
        b.coords[i].a = b.arena.symbol(&name, SymbolKind::Accel(i));
    }
    let time = b.arena.symbol("t", SymbolKind::Time);
    b.defaults.resize(b.arena.n_symbols(), 0.0);
    let mut flex = build_flex(b, &bodies, absorber_specs);

    // Tree: parents before children; each body has exactly one parent joint.
    let ground_rot = ident(&mut b.arena);
    let mut frames = vec![Frame {
        parent: 0,
        rot: ground_rot,
        trans: [b.arena.zero(); 3],
        dof: None,
        fixed_rot: ground_rot,
        fixed_trans: [b.arena.zero(); 3],
        body: Some(0),
        joint: None,
    }];
    let mut parent_of: Vec<Option<usize>> = vec![None; bodies.len()];
    // A joint that could not be read or resolved leaves its child detached: say so once.
    let mut unresolved = joint_specs.len() < joint_items.len();
    let mut joints = Vec::new();
    let mut resolved = Vec::new();
    for (ji, j) in joint_specs.iter().enumerate() {
        let find = |b: &mut Builder, n: &Name, role: &str| -> Option<BodyId> {
            match bodies.iter().position(|x| x.name == n.text) {
                Some(i) => Some(i),
                None => {
                    let names: Vec<&str> = bodies.iter().map(|x| x.name.as_str()).collect();
                    let mut e = ModelError::new(
                        format!(
                            "joint `{}` names an unknown {role} body `{}`",
                            j.name.text, n.text
                        ),
                        Some(n.span.clone()),
                        n.path.clone(),
                    )
                    .label("not defined under `bodies`");
                    e = match closest(&n.text, names.iter().copied()) {
                        Some(c) => e.help(format!(
                            "did you mean `{c}`? bodies in this model: {}",
                            list(&names)
                        )),
                        None => e.help(format!("bodies in this model: {}", list(&names))),
                    };
                    b.err(e);
                    None
                }
            }
        };
        let parent = find(b, &j.parent, "parent");
        let child = find(b, &j.child, "child");
        let (Some(parent), Some(child)) = (parent, child) else {
            unresolved = true;
            continue;
        };
        if child == 0 {
            b.err(ModelError::new(
                "`ground` cannot be the child of a joint",
                Some(j.child.span.clone()),
                j.child.path.clone(),
            ));
            continue;
        }
        if parent == child {
            b.err(ModelError::new(
                format!(
                    "joint `{}` joins body `{}` to itself",
                    j.name.text, bodies[child].name
                ),
                Some(j.child.span.clone()),
                j.child.path.clone(),
            ));
            continue;
        }
        if let Some(first) = parent_of[child] {
            b.err(
                ModelError::new(format!("body `{}` has two parent joints (`{}` and `{}`)", bodies[child].name, joint_specs[first].name.text, j.name.text), Some(j.child.span.clone()), j.child.path.clone())
                    .label("second parent")
                    .also(joint_specs[first].child.span.clone(), "first parent")
                    .help("a model is a tree: every body has one parent; closed kinematic loops are not supported yet"),
            );
            continue;
        }
        if flex.beams.iter().any(|bm| bm.body == parent) {
            b.err(
                ModelError::new(format!("joint `{}` hangs on the flexible body `{}`; joints on beams are not supported yet", j.name.text, bodies[parent].name), Some(j.parent.span.clone()), j.parent.path.clone())
                    .label("a beam"),
            );
            continue;
        }
        parent_of[child] = Some(ji);
        resolved.push((ji, parent, child));
    }
    if joint_items.is_empty() && top.get("joints").is_some() {
        b.err(ModelError::new("the model has no joints: every body needs a joint to its parent (use kind `free` for a floating body)", top.get("joints").map(|y| y.span.clone()), "joints"));
    }
    // Order joints from the ground outwards; bodies never reached are in a loop or detached.
    let mut placed = vec![false; bodies.len()];
    placed[0] = true;
    let mut order = Vec::new();
    loop {
        let before = order.len();
        for &(ji, parent, child) in &resolved {
            if placed[parent] && !placed[child] {
                placed[child] = true;
                order.push((ji, parent, child));
            }
        }
        if order.len() == before {
            break;
        }
    }
    for (id, body) in bodies.iter().enumerate().skip(1) {
        if placed[id] || (unresolved && parent_of[id].is_none()) {
            continue;
        }
        match parent_of[id] {
            None => b.err(
                ModelError::new(format!("body `{}` has no joint to a parent", body.name), Some(body_spans[id].clone()), format!("bodies[{}]", id - 1))
                    .label("not attached")
                    .help("add a joint with this body as `child` (kind `free` for a floating body)"),
            ),
            Some(ji) => b.err(
                ModelError::new(format!("joints form a closed loop through body `{}`; closed kinematic loops are not supported yet", body.name), Some(joint_specs[ji].child.span.clone()), joint_specs[ji].child.path.clone()).label("part of a loop"),
            ),
        }
    }
    let mut springs = Vec::new();
    let mut dampers = Vec::new();
    for &(ji, parent, child) in &order {
        let j = &joint_specs[ji];
        let joint_index = joints.len();
        joints.push(Joint {
            name: j.name.text.clone(),
            parent,
            child,
        });
        let mut current = bodies[parent].frame;
        let mut pend_t = [b.arena.zero(); 3];
        let mut pend_r = ident(&mut b.arena);
        let mut pending = false;
        for m in &j.motions {
            let coord = match &m.amount {
                Amount::Coord {
                    name,
                    spring,
                    damper,
                    rest,
                } => match b.coord_index.get(&name.text) {
                    Some(&ci) => {
                        let rest = match rest {
                            Some(f) => b.value(f, Scope::Params),
                            None => Some(b.arena.zero()),
                        };
                        if let Some(f) = spring
                            && let (Some(k), Some(rest)) = (b.value(f, Scope::Params), rest)
                        {
                            springs.push(Spring { coord: ci, k, rest });
                        }
                        if let Some(f) = damper
                            && let Some(c) = b.value(f, Scope::Params)
                        {
                            dampers.push(Damper { coord: ci, c });
                        }
                        Some(ci)
                    }
                    None => None,
                },
                Amount::Fixed(_) => None,
            };
            let amount = match (&m.amount, coord) {
                (_, Some(ci)) => b.arena.sym(b.coords[ci].q),
                (Amount::Fixed(e), None) => *e,
                (Amount::Coord { name, .. }, None) => match b.locked.get(&name.text) {
                    Some(&e) => e,
                    None => continue,
                },
            };
            match (m.kind, coord) {
                (DofKind::Translation, None) => {
                    let v = scale_axis(&mut b.arena, m.axis, amount);
                    let rv = mat_vec(&mut b.arena, &pend_r, &v);
                    pend_t = vec_add(&mut b.arena, &pend_t, &rv);
                    pending = true;
                }
                (DofKind::Rotation, None) => {
                    let r = rotation(&mut b.arena, m.axis, amount);
                    pend_r = mat_mul(&mut b.arena, &pend_r, &r);
                    pending = true;
                }
                (DofKind::Translation, Some(ci)) => {
                    // The DOF axis must be constant in the DOF frame's parent, so a pending
                    // fixed rotation gets a frame of its own first.
                    if !is_identity(&b.arena, &pend_r) {
                        frames.push(Frame {
                            parent: current,
                            rot: pend_r,
                            trans: pend_t,
                            dof: None,
                            fixed_rot: pend_r,
                            fixed_trans: pend_t,
                            body: None,
                            joint: Some(joint_index),
                        });
                        current = frames.len() - 1;
                        pend_t = [b.arena.zero(); 3];
                    }
                    let v = scale_axis(&mut b.arena, m.axis, amount);
                    let trans = vec_add(&mut b.arena, &pend_t, &v);
                    let rot = ident(&mut b.arena);
                    frames.push(Frame {
                        parent: current,
                        rot,
                        trans,
                        dof: Some(Dof {
                            coord: ci,
                            kind: DofKind::Translation,
                            axis: m.axis,
                        }),
                        fixed_rot: rot,
                        fixed_trans: pend_t,
                        body: None,
                        joint: Some(joint_index),
                    });
                    current = frames.len() - 1;
                    pend_t = [b.arena.zero(); 3];
                    pend_r = ident(&mut b.arena);
                    pending = false;
                }
                (DofKind::Rotation, Some(ci)) => {
                    let r = rotation(&mut b.arena, m.axis, amount);
                    let rot = mat_mul(&mut b.arena, &pend_r, &r);
                    frames.push(Frame {
                        parent: current,
                        rot,
                        trans: pend_t,
                        dof: Some(Dof {
                            coord: ci,
                            kind: DofKind::Rotation,
                            axis: m.axis,
                        }),
                        fixed_rot: pend_r,
                        fixed_trans: pend_t,
                        body: None,
                        joint: Some(joint_index),
                    });
                    current = frames.len() - 1;
                    pend_t = [b.arena.zero(); 3];
                    pend_r = ident(&mut b.arena);
                    pending = false;
                }
            }
        }
        if pending || current == bodies[parent].frame {
            frames.push(Frame {
                parent: current,
                rot: pend_r,
                trans: pend_t,
                dof: None,
                fixed_rot: pend_r,
                fixed_trans: pend_t,
                body: None,
                joint: Some(joint_index),
            });
            current = frames.len() - 1;
        }
        frames[current].body = Some(child);
        bodies[child].frame = current;
    }

    // Gravity, forces, points.
    let gravity = top
        .get("gravity")
        .and_then(|y| b.vec3(y, "gravity", Scope::Params));
    let mut gen_forces = Vec::new();
    let mut loads = Vec::new();
    if let Some(y) = top.get("forces")
        && let Some(items) = b.r.list(y, "forces")
    {
        for (i, item) in items.iter().enumerate() {
            read_force(
                b,
                item,
                &format!("forces[{i}]"),
                &bodies,
                &mut gen_forces,
                &mut loads,
            );
        }
    }
    let mut points: Vec<Point> = Vec::new();
    if let Some(y) = top.get("points")
        && let Some(items) = b.r.list(y, "points")
    {
        for (i, item) in items.iter().enumerate() {
            let path = format!("points[{i}]");
            let Some(f) = b.r.map(
                item,
                &path,
                &["name", "body", "at"],
                &["name", "body", "at"],
            ) else {
                continue;
            };
            let name = f.get("name").and_then(|y| b.r.name(y, &f.path("name")));
            let body = f
                .get("body")
                .and_then(|y| b.r.name(y, &f.path("body")))
                .and_then(|n| body_ref(b, &n, &bodies));
            let at = match (f.get("at"), body) {
                (Some(y), Some(body)) => location(
                    b,
                    &mut flex,
                    y,
                    &f.path("at"),
                    body,
                    &name.as_ref().map_or(String::new(), |n| n.text.clone()),
                )
                .map(|(rho, _, loc)| (rho, loc)),
                _ => None,
            };
            if let (Some(name), Some(body), Some((at, location))) = (name, body, at) {
                if points.iter().any(|p| p.name == name.text) {
                    b.err(ModelError::new(
                        format!("point `{}` is defined twice", name.text),
                        Some(name.span.clone()),
                        name.path.clone(),
                    ));
                    continue;
                }
                points.push(Point {
                    name: name.text,
                    body,
                    at,
                    location,
                });
            }
        }
    }
    if b.coords.is_empty() && b.r.errors.is_empty() {
        b.err(ModelError::new(
            "the model has no degrees of freedom: every joint is fixed or locked",
            top.get("joints").map(|y| y.span.clone()),
            "joints",
        ));
    }
    for l in &loads {
        if flex.beams.iter().any(|bm| bm.body == l.body) {
            b.err(ModelError::new(format!("a load on the flexible body `{}` is not supported yet (it would miss the modal equations); use an impulse in a scenario, or a rigid body", bodies[l.body].name), Some(l.span.clone()), "forces"));
        }
    }
    springs.append(&mut flex.springs);
    dampers.append(&mut flex.dampers);
    Some(Model {
        name,
        origin: origin.to_owned(),
        description,
        arena: std::mem::take(&mut b.arena),
        params: b.params.clone(),
        coords: b.coords.clone(),
        inputs: b.inputs.clone(),
        time,
        bodies,
        frames,
        joints,
        springs,
        dampers,
        gen_forces,
        loads,
        gravity,
        points,
        beams: flex.beams,
        elements: flex.elements,
        derived: flex.derived,
        fields: flex.fields,
        stiffness: flex.stiffness,
        point_masses: flex.point_masses,
        absorbers: flex.absorbers,
    })
}

fn read_parameters(
    b: &mut Builder,
    y: &Yaml,
    claim: &mut impl FnMut(&mut Builder, &Name, &str) -> bool,
) {
    let Some(entries) = b.r.map_any(y, "parameters") else {
        return;
    };
    for (k, key, v) in entries {
        let path = join("parameters", &k);
        let Some(n) = b.r.name(&key, &path) else {
            continue;
        };
        if !claim(b, &n, "parameter") {
            continue;
        }
        let Some(f) = b.r.formula(&v, &path) else {
            continue;
        };
        let Some(e) = b.parse(&f, Scope::Const) else {
            continue;
        };
        let value = match b.overrides.get(&k) {
            Some(&v) => v,
            None => eval_at(&b.arena, e, &[]),
        };
        if !value.is_finite() {
            b.err(
                ModelError::new(
                    format!("parameter `{k}` is not finite ({value})"),
                    Some(f.span.clone()),
                    path,
                )
                .label("not finite"),
            );
            continue;
        }
        let sym = b.arena.symbol(&k, SymbolKind::Param(b.params.len()));
        b.param_syms.insert(k.clone(), sym);
        b.params.push(Param {
            name: k,
            default: value,
            sym,
        });
    }
}

#[allow(
    clippy::needless_range_loop,
    reason = "index loops mirror the matrix formulas"
)]
fn read_body(b: &mut Builder, f: &Fields<'_>, id: BodyId, body: &mut Body) {
    if let Some(y) = f.get("beam") {
        for k in ["mass", "com", "inertia"] {
            if f.get(k).is_some() {
                b.err(ModelError::new(
                    format!("a beam body takes its mass from `beam`; remove `{k}`"),
                    f.get(k).map(|v| v.span.clone()),
                    f.path(k),
                ));
            }
        }
        if let Some(spec) = read_beam(b, y, &f.path("beam"), id, &body.name.clone()) {
            b.beam_specs.push(spec);
        }
    } else if f.get("mass").is_none() {
        b.err(
            ModelError::new(
                format!("body `{}` needs a `mass` (or a `beam`)", body.name),
                Some(f.node.span.start..f.node.span.start + 1),
                f.path("mass"),
            )
            .label("no mass"),
        );
    }
    if let Some(y) = f.get("point_masses")
        && let Some(items) = b.r.list(y, &f.path("point_masses"))
    {
        for (i, it) in items.iter().enumerate() {
            let p = format!("{}[{i}]", f.path("point_masses"));
            let Some(pf) = b.r.map(it, &p, &["at", "mass"], &["at", "mass"]) else {
                continue;
            };
            if let (Some(at), Some(m)) = (
                pf.get("at"),
                pf.get("mass")
                    .and_then(|v| b.r.formula(v, &pf.path("mass"))),
            ) {
                b.mass_specs.push(MassSpec {
                    body: id,
                    at: at.clone(),
                    mass: m,
                    path: p,
                });
            }
        }
    }
    if let Some(y) = f.get("mass")
        && let Some(fm) = b.r.formula(y, &f.path("mass"))
        && let Some(m) = b.value(&fm, Scope::Params)
    {
        let v = b.default_of(m);
        if v <= 0.0 {
            b.err(
                ModelError::new(
                    format!(
                        "mass of body `{}` is {v} at the default parameters; it must be positive",
                        body.name
                    ),
                    Some(fm.span.clone()),
                    fm.path.clone(),
                )
                .label("not positive"),
            );
        }
        body.mass = m;
    }
    if let Some(y) = f.get("com")
        && let Some(c) = b.vec3(y, &f.path("com"), Scope::Params)
    {
        body.com = c;
    }
    if let Some(y) = f.get("inertia") {
        let path = f.path("inertia");
        let n = match &y.value {
            yaml::Value::Seq(v) => v.len(),
            _ => 0,
        };
        let rows_are_lists = matches!(&y.value, yaml::Value::Seq(v) if v.iter().all(|r| matches!(r.value, yaml::Value::Seq(_))));
        let zero = b.arena.zero();
        let mut m = [[zero; 3]; 3];
        if n == 3 && rows_are_lists {
            let yaml::Value::Seq(rows) = &y.value else {
                return;
            };
            for (i, row) in rows.iter().enumerate() {
                let Some(r) = b.vec3(row, &format!("{path}[{i}]"), Scope::Params) else {
                    return;
                };
                m[i] = r;
            }
            for i in 0..3 {
                for j in 0..i {
                    let (a, c) = (b.default_of(m[i][j]), b.default_of(m[j][i]));
                    if (a - c).abs() > 1e-12 * (a.abs() + c.abs()).max(1e-300) {
                        b.err(ModelError::new(format!("inertia of `{}` is not symmetric: entry [{i}][{j}] = {a} but [{j}][{i}] = {c}", body.name), Some(y.span.clone()), path.clone()).label("not symmetric"));
                        return;
                    }
                }
            }
        } else if n == 3 {
            let Some(d) = b.vec3(y, &path, Scope::Params) else {
                return;
            };
            for i in 0..3 {
                m[i][i] = d[i];
            }
        } else {
            b.err(
                ModelError::new(
                    "inertia must be three diagonal entries `[Ixx, Iyy, Izz]` or a 3×3 matrix",
                    Some(y.span.clone()),
                    path,
                )
                .label("not an inertia"),
            );
            return;
        }
        let vals: Vec<[f64; 3]> = (0..3)
            .map(|i| [0, 1, 2].map(|j| b.default_of(m[i][j])))
            .collect();
        if let Err(why) = check_inertia(&[vals[0], vals[1], vals[2]]) {
            b.err(
                ModelError::new(
                    format!("inertia of `{}` is not physical: {why}", body.name),
                    Some(y.span.clone()),
                    path,
                )
                .label("not a physical inertia"),
            );
        }
        body.inertia = m;
    }
}

/// Checks that a central inertia tensor is positive semi-definite and that its principal
/// moments satisfy the triangle inequality.
fn check_inertia(m: &[[f64; 3]; 3]) -> Result<(), String> {
    let ev = sym3_eigenvalues(m);
    let scale = ev.iter().fold(0.0f64, |a, &x| a.max(x.abs())).max(1e-300);
    if ev.iter().any(|&x| x < -1e-12 * scale) {
        return Err(format!(
            "principal moments {:?} include a negative one",
            ev.map(|x| (x * 1e9).round() / 1e9)
        ));
    }
    let [a, b, c] = ev;
    for (x, y, z) in [(a, b, c), (b, c, a), (c, a, b)] {
        if x + y < z - 1e-9 * scale {
            return Err(format!(
                "principal moments {x} + {y} < {z} violate the triangle inequality"
            ));
        }
    }
    Ok(())
}

/// Eigenvalues of a symmetric 3×3 matrix (closed form), ascending.
fn sym3_eigenvalues(m: &[[f64; 3]; 3]) -> [f64; 3] {
    let p1 = m[0][1].powi(2) + m[0][2].powi(2) + m[1][2].powi(2);
    if p1 == 0.0 {
        let mut d = [m[0][0], m[1][1], m[2][2]];
        d.sort_by(f64::total_cmp);
        return d;
    }
    let q = (m[0][0] + m[1][1] + m[2][2]) / 3.0;
    let p2 = (m[0][0] - q).powi(2) + (m[1][1] - q).powi(2) + (m[2][2] - q).powi(2) + 2.0 * p1;
    let p = (p2 / 6.0).sqrt();
    let bm: Vec<Vec<f64>> = (0..3)
        .map(|i| {
            (0..3)
                .map(|j| (m[i][j] - if i == j { q } else { 0.0 }) / p)
                .collect()
        })
        .collect();
    let det = bm[0][0] * (bm[1][1] * bm[2][2] - bm[1][2] * bm[2][1])
        - bm[0][1] * (bm[1][0] * bm[2][2] - bm[1][2] * bm[2][0])
        + bm[0][2] * (bm[1][0] * bm[2][1] - bm[1][1] * bm[2][0]);
    let r = (det / 2.0).clamp(-1.0, 1.0);
    let phi = r.acos() / 3.0;
    let e1 = q + 2.0 * p * phi.cos();
    let e3 = q + 2.0 * p * (phi + 2.0 * std::f64::consts::PI / 3.0).cos();
    let e2 = 3.0 * q - e1 - e3;
    let mut d = [e1, e2, e3];
    d.sort_by(f64::total_cmp);
    d
}

struct JointSpec {
    name: Name,
    parent: Name,
    child: Name,
    motions: Vec<MotionSpec>,
    /// Order of the joint's coordinates in the model, when not the motion order.
    coord_order: Option<Vec<String>>,
}

fn read_joint(b: &mut Builder, item: &Yaml, path: &str) -> Option<JointSpec> {
    let f = b.r.map(
        item,
        path,
        JOINT_FIELDS,
        &["name", "kind", "parent", "child"],
    )?;
    let name = b.r.name(f.get("name")?, &f.path("name"))?;
    let kind = b.r.name(f.get("kind")?, &f.path("kind"))?;
    let parent = b.r.name(f.get("parent")?, &f.path("parent"))?;
    let child = b.r.name(f.get("child")?, &f.path("child"))?;
    if !JOINT_KINDS.contains(&kind.text.as_str()) {
        let mut e = ModelError::new(
            format!("unknown joint kind `{}`", kind.text),
            Some(kind.span.clone()),
            kind.path.clone(),
        )
        .label("unknown kind");
        e = e.help(match closest(&kind.text, JOINT_KINDS.iter().copied()) {
            Some(c) => format!("did you mean `{c}`? kinds: {}", list(JOINT_KINDS)),
            None => format!("kinds: {}", list(JOINT_KINDS)),
        });
        b.err(e);
        return None;
    }
    let allowed: &[&str] = match kind.text.as_str() {
        "revolute" | "prismatic" => &["axis", "coordinate", "spring", "damper", "rest"],
        "gimbal" | "free" => &["coordinates", "spring", "damper"],
        "compliant" => &["coordinates", "spring", "damper"],
        "custom" => &["motions"],
        _ => &[],
    };
    for (k, kn, _) in f.entries() {
        if ["name", "kind", "parent", "child", "origin", "rotation"].contains(k)
            || allowed.contains(k)
        {
            continue;
        }
        b.err(
            ModelError::new(
                format!("field `{k}` does not apply to a `{}` joint", kind.text),
                Some(kn.span.clone()),
                f.path(k),
            )
            .label("not used by this kind")
            .help(format!(
                "fields of a `{}` joint: `name`, `kind`, `parent`, `child`, `origin`, `rotation`{}",
                kind.text,
                if allowed.is_empty() {
                    String::new()
                } else {
                    format!(", {}", list(allowed))
                }
            )),
        );
    }
    let mut motions = Vec::new();
    if let Some(y) = f.get("origin")
        && let Some(v) = b.vec3(y, &f.path("origin"), Scope::Params)
    {
        for (i, e) in v.iter().enumerate() {
            if !b.arena.is_zero(*e) {
                let mut axis = [0.0; 3];
                axis[i] = 1.0;
                motions.push(MotionSpec {
                    kind: DofKind::Translation,
                    axis,
                    amount: Amount::Fixed(*e),
                });
            }
        }
    }
    if let Some(y) = f.get("rotation")
        && let Some(items) = b.r.list(y, &f.path("rotation"))
    {
        for (i, it) in items.iter().enumerate() {
            let p = format!("{}[{i}]", f.path("rotation"));
            let Some(rf) = b.r.map(it, &p, &["axis", "angle"], &["axis", "angle"]) else {
                continue;
            };
            let axis = rf.get("axis").and_then(|y| b.axis(y, &rf.path("axis")));
            let angle = rf
                .get("angle")
                .and_then(|y| b.r.formula(y, &rf.path("angle")))
                .and_then(|fa| b.value(&fa, Scope::Params));
            if let (Some(axis), Some(angle)) = (axis, angle) {
                motions.push(MotionSpec {
                    kind: DofKind::Rotation,
                    axis,
                    amount: Amount::Fixed(angle),
                });
            }
        }
    }
    let spring_of = |b: &mut Builder, key: &str, dof: DofKind| -> Option<Formula> {
        let y = f.get(key)?;
        let p = f.path(key);
        if let yaml::Value::Map(_) = &y.value {
            let m = b.r.map(y, &p, &["rotation", "translation"], &[])?;
            let sub = if dof == DofKind::Rotation {
                "rotation"
            } else {
                "translation"
            };
            m.get(sub).and_then(|z| b.r.formula(z, &m.path(sub)))
        } else {
            b.r.formula(y, &p)
        }
    };
    let rest = f.get("rest").and_then(|y| b.r.formula(y, &f.path("rest")));
    let single =
        |b: &mut Builder, kind: DofKind, default_axis: Option<[f64; 3]>| -> Option<MotionSpec> {
            let axis = match f.get("axis") {
                Some(y) => b.axis(y, &f.path("axis"))?,
                None => match default_axis {
                    Some(a) => a,
                    None => {
                        b.err(ModelError::new(
                            format!("joint `{}` needs an `axis`", name.text),
                            Some(item.span.start..item.span.start + 1),
                            f.path("axis"),
                        ));
                        return None;
                    }
                },
            };
            let Some(cy) = f.get("coordinate") else {
                b.err(
                    ModelError::new(
                        format!("joint `{}` needs a `coordinate` name", name.text),
                        Some(name.span.clone()),
                        f.path("coordinate"),
                    )
                    .label("no coordinate"),
                );
                return None;
            };
            let cname = b.r.name(cy, &f.path("coordinate"))?;
            Some(MotionSpec {
                kind,
                axis,
                amount: Amount::Coord {
                    name: cname,
                    spring: spring_of(b, "spring", kind),
                    damper: spring_of(b, "damper", kind),
                    rest: rest.clone(),
                },
            })
        };
    let names_list = |b: &mut Builder, n: usize| -> Option<Vec<Name>> {
        let Some(y) = f.get("coordinates") else {
            b.err(ModelError::new(
                format!("joint `{}` needs `coordinates` ({n} names)", name.text),
                Some(name.span.clone()),
                f.path("coordinates"),
            ));
            return None;
        };
        let items = b.r.list(y, &f.path("coordinates"))?;
        if items.len() != n {
            b.err(ModelError::new(
                format!(
                    "a `{}` joint has {n} coordinates, found {}",
                    kind.text,
                    items.len()
                ),
                Some(y.span.clone()),
                f.path("coordinates"),
            ));
            return None;
        }
        items
            .iter()
            .enumerate()
            .map(|(i, it)| b.r.name(it, &format!("{}[{i}]", f.path("coordinates"))))
            .collect()
    };
    let dof = |b: &mut Builder, kind: DofKind, axis: usize, n: Name| {
        let mut a = [0.0; 3];
        a[axis] = 1.0;
        MotionSpec {
            kind,
            axis: a,
            amount: Amount::Coord {
                name: n,
                spring: spring_of(b, "spring", kind),
                damper: spring_of(b, "damper", kind),
                rest: None,
            },
        }
    };
    match kind.text.as_str() {
        "revolute" => motions.push(single(b, DofKind::Rotation, Some([0.0, 0.0, 1.0]))?),
        "prismatic" => motions.push(single(b, DofKind::Translation, None)?),
        "gimbal" => {
            for (i, n) in names_list(b, 3)?.into_iter().enumerate() {
                motions.push(dof(b, DofKind::Rotation, i, n));
            }
        }
        "free" => {
            for (i, n) in names_list(b, 6)?.into_iter().enumerate() {
                let kind = if i < 3 {
                    DofKind::Translation
                } else {
                    DofKind::Rotation
                };
                motions.push(dof(b, kind, i % 3, n));
            }
        }
        "compliant" => {
            let Some(y) = f.get("coordinates") else {
                b.err(ModelError::new(format!("compliant joint `{}` needs `coordinates`: a mapping from its free DOFs (`sx` `sy` `sz` `ax` `ay` `az`) to coordinate names", name.text), Some(name.span.clone()), f.path("coordinates")));
                return None;
            };
            let m = b.r.map(y, &f.path("coordinates"), COMPLIANT_DOFS, &[])?;
            if m.entries().is_empty() {
                b.err(
                    ModelError::new(
                        format!("compliant joint `{}` has no free DOF", name.text),
                        Some(y.span.clone()),
                        f.path("coordinates"),
                    )
                    .help(
                        "list at least one of `sx` `sy` `sz` `ax` `ay` `az`, or use kind `fixed`",
                    ),
                );
            }
            // Motion order is fixed by the definition (translations in the parent frame, then
            // X-Y-Z rotations); coordinate order is the order written.
            for (i, d) in COMPLIANT_DOFS.iter().enumerate() {
                if let Some(v) = m.get(d)
                    && let Some(n) = b.r.name(v, &m.path(d))
                {
                    let kind = if i < 3 {
                        DofKind::Translation
                    } else {
                        DofKind::Rotation
                    };
                    motions.push(dof(b, kind, i % 3, n));
                }
            }
            // Motions keep the kinematic order above; coordinates take the order written.
            let written: Vec<String> = m
                .entries()
                .iter()
                .filter_map(|(_, _, v)| b.r_name_opt(v))
                .collect();
            return Some(JointSpec {
                name,
                parent,
                child,
                motions,
                coord_order: Some(written),
            });
        }
        "fixed" => {}
        "custom" => {
            let Some(y) = f.get("motions") else {
                b.err(ModelError::new(
                    format!("custom joint `{}` needs `motions`", name.text),
                    Some(name.span.clone()),
                    f.path("motions"),
                ));
                return None;
            };
            let items = b.r.list(y, &f.path("motions"))?;
            for (i, it) in items.iter().enumerate() {
                if let Some(m) = read_motion(b, it, &format!("{}[{i}]", f.path("motions"))) {
                    motions.extend(m);
                }
            }
        }
        _ => unreachable!("kinds checked above"),
    }
    Some(JointSpec {
        name,
        parent,
        child,
        motions,
        coord_order: None,
    })
}

fn read_motion(b: &mut Builder, it: &Yaml, path: &str) -> Option<Vec<MotionSpec>> {
    let m = b.r.map(it, path, &["translate", "rotate"], &[])?;
    let written = matches!(&it.value, yaml::Value::Map(v) if !v.is_empty());
    if m.entries().is_empty() && written {
        return None; // the unknown key is reported already
    }
    if m.entries().len() != 1 {
        b.err(ModelError::new(
            "a motion is exactly one of `translate` or `rotate`",
            Some(it.span.clone()),
            path,
        ));
        return None;
    }
    let (key, _, v) = m.entries()[0];
    let kind = if key == "translate" {
        DofKind::Translation
    } else {
        DofKind::Rotation
    };
    let p = m.path(key);
    if kind == DofKind::Translation && matches!(v.value, yaml::Value::Seq(_)) {
        // `translate: [x, y, z]`: a fixed offset, one motion per non-zero component.
        let off = b.vec3(v, &p, Scope::Params)?;
        let motions = (0..3)
            .filter(|&i| !b.arena.is_zero(off[i]))
            .map(|i| {
                let mut axis = [0.0; 3];
                axis[i] = 1.0;
                MotionSpec {
                    kind,
                    axis,
                    amount: Amount::Fixed(off[i]),
                }
            })
            .collect();
        return Some(motions);
    }
    let f = b.r.map(
        v,
        &p,
        &[
            "axis",
            "coordinate",
            "angle",
            "distance",
            "spring",
            "damper",
            "rest",
        ],
        &["axis"],
    )?;
    let axis = b.axis(f.get("axis")?, &f.path("axis"))?;
    let amount_key = if kind == DofKind::Translation {
        "distance"
    } else {
        "angle"
    };
    if kind == DofKind::Translation && f.get("angle").is_some()
        || kind == DofKind::Rotation && f.get("distance").is_some()
    {
        b.err(ModelError::new(
            format!("use `{amount_key}` for a `{key}` motion"),
            Some(v.span.clone()),
            p.clone(),
        ));
        return None;
    }
    match (f.get("coordinate"), f.get(amount_key)) {
        (Some(c), None) => {
            let name = b.r.name(c, &f.path("coordinate"))?;
            let spring = f
                .get("spring")
                .and_then(|y| b.r.formula(y, &f.path("spring")));
            let damper = f
                .get("damper")
                .and_then(|y| b.r.formula(y, &f.path("damper")));
            let rest = f.get("rest").and_then(|y| b.r.formula(y, &f.path("rest")));
            Some(vec![MotionSpec {
                kind,
                axis,
                amount: Amount::Coord {
                    name,
                    spring,
                    damper,
                    rest,
                },
            }])
        }
        (None, Some(a)) => {
            for k in ["spring", "damper", "rest"] {
                if f.get(k).is_some() {
                    b.err(ModelError::new(format!("`{k}` needs a degree of freedom: a fixed motion has no coordinate to act on"), Some(v.span.clone()), f.path(k)));
                }
            }
            let fa = b.r.formula(a, &f.path(amount_key))?;
            let e = b.value(&fa, Scope::Params)?;
            Some(vec![MotionSpec {
                kind,
                axis,
                amount: Amount::Fixed(e),
            }])
        }
        _ => {
            b.err(ModelError::new(format!("a `{key}` motion needs exactly one of `coordinate` (a degree of freedom) or `{amount_key}` (a fixed motion)"), Some(v.span.clone()), p));
            None
        }
    }
}

fn read_force(
    b: &mut Builder,
    item: &Yaml,
    path: &str,
    bodies: &[Body],
    gen_forces: &mut Vec<(usize, Expr)>,
    loads: &mut Vec<Load>,
) {
    let Some(f) = b.r.map(
        item,
        path,
        &[
            "coordinate",
            "value",
            "body",
            "at",
            "frame",
            "force",
            "torque",
        ],
        &[],
    ) else {
        return;
    };
    if let Some(cy) = f.get("coordinate") {
        for k in ["body", "at", "frame", "force", "torque"] {
            if f.get(k).is_some() {
                b.err(ModelError::new(
                    format!("a generalized force (`coordinate`) takes only `value`, not `{k}`"),
                    Some(item.span.clone()),
                    f.path(k),
                ));
            }
        }
        let Some(n) = b.r.name(cy, &f.path("coordinate")) else {
            return;
        };
        let Some(&ci) = b.coord_index.get(&n.text) else {
            let names: Vec<String> = b.coords.iter().map(|c| c.name.clone()).collect();
            b.err(
                ModelError::new(
                    format!("unknown coordinate `{}`", n.text),
                    Some(n.span.clone()),
                    n.path.clone(),
                )
                .help(format!("coordinates: {}", list(&names))),
            );
            return;
        };
        let Some(vy) = f.get("value") else {
            b.err(ModelError::new(
                "a generalized force needs a `value`",
                Some(item.span.clone()),
                f.path("value"),
            ));
            return;
        };
        if let Some(fv) = b.r.formula(vy, &f.path("value"))
            && let Some(e) = b.value(&fv, Scope::State)
        {
            gen_forces.push((ci, e));
        }
        return;
    }
    let Some(by) = f.get("body") else {
        b.err(ModelError::new("a force entry needs either `coordinate` (generalized force) or `body` (force/torque on a body)", Some(item.span.clone()), path));
        return;
    };
    if f.get("value").is_some() {
        b.err(ModelError::new(
            "`value` belongs to generalized forces; on a body use `force` and `torque`",
            Some(item.span.clone()),
            f.path("value"),
        ));
    }
    let Some(body) =
        b.r.name(by, &f.path("body"))
            .and_then(|n| body_ref(b, &n, bodies))
    else {
        return;
    };
    if body == 0 {
        b.err(
            ModelError::new(
                "a force on `ground` does nothing: the ground does not move",
                Some(by.span.clone()),
                f.path("body"),
            )
            .label("the inertial frame"),
        );
        return;
    }
    let frame = match f.get("frame") {
        Some(y) => match b
            .r
            .name(y, &f.path("frame"))
            .and_then(|n| body_ref(b, &n, bodies))
        {
            Some(x) => x,
            None => return,
        },
        None => body,
    };
    let zero = b.arena.zero();
    let at = match f.get("at") {
        Some(y) => match b.vec3(y, &f.path("at"), Scope::Params) {
            Some(v) => v,
            None => return,
        },
        None => [zero; 3],
    };
    if f.get("force").is_none() && f.get("torque").is_none() {
        b.err(ModelError::new(
            "a force on a body needs `force`, `torque` or both",
            Some(item.span.clone()),
            path,
        ));
        return;
    }
    let force = match f.get("force") {
        Some(y) => match b.vec3(y, &f.path("force"), Scope::State) {
            Some(v) => v,
            None => return,
        },
        None => [zero; 3],
    };
    let torque = match f.get("torque") {
        Some(y) => match b.vec3(y, &f.path("torque"), Scope::State) {
            Some(v) => v,
            None => return,
        },
        None => [zero; 3],
    };
    loads.push(Load {
        body,
        at,
        frame,
        force,
        torque,
        span: item.span.clone(),
    });
}

fn body_ref(b: &mut Builder, n: &Name, bodies: &[Body]) -> Option<BodyId> {
    match bodies.iter().position(|x| x.name == n.text) {
        Some(i) => Some(i),
        None => {
            let names: Vec<&str> = bodies.iter().map(|x| x.name.as_str()).collect();
            b.err(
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
        match a.node(x) {
            Node::Num(_) | Node::Sym(_) => {}
            Node::Add(c) | Node::Mul(c) => stack.extend_from_slice(c),
            Node::Pow(b, _) | Node::Fn(_, b) => stack.push(*b),
        }
    }
    // Children are created before their parents.
    out.sort_unstable();
    out
}

/// The value of `e` with `symbols[s.index()]` for each symbol (zero past the end),
/// computed as [`ExprArena::eval`] does but visiting only the nodes `e` depends on: the
/// arena's evaluator sets up a memo as long as the whole arena, which made reading `n`
/// parameters (one evaluation each, the arena growing with each) cost `n²`.
fn eval_at(a: &ExprArena, e: Expr, symbols: &[f64]) -> f64 {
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

/// A beam as read, before its coordinates exist.
struct BeamSpec {
    body: BodyId,
    length: Expr,
    mass: Expr,
    ei: Expr,
    axis: usize,
    deflection: usize,
    shapes: Shapes,
    coords: Vec<Name>,
    damping: Vec<Formula>,
    foreshortening: bool,
}

/// A point mass as read.
struct MassSpec {
    body: BodyId,
    at: Yaml,
    mass: Formula,
    path: String,
}

/// An absorber as read.
struct AbsorberSpec {
    body: BodyId,
    at: Yaml,
    mass: Formula,
    offset: Option<Formula>,
    direction: Option<Yaml>,
    coord: Name,
    spring: Option<Formula>,
    damper: Option<Formula>,
    path: String,
}

fn axis_index(b: &mut Builder, y: &Yaml, path: &str) -> Option<usize> {
    let n = b.r.name(y, path)?;
    match n.text.as_str() {
        "x" => Some(0),
        "y" => Some(1),
        "z" => Some(2),
        _ => {
            b.err(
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

fn positive(b: &mut Builder, f: &Formula, what: &str) -> Option<Expr> {
    let e = b.value(f, Scope::Params)?;
    let v = b.default_of(e);
    if v <= 0.0 {
        b.err(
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

/// Most modes a beam may have.
const MAX_MODES: usize = 12;

fn read_beam(
    b: &mut Builder,
    y: &Yaml,
    path: &str,
    body: BodyId,
    body_name: &str,
) -> Option<BeamSpec> {
    let f = b.r.map(y, path, BEAM_FIELDS, &["length", "EI"])?;
    let formula =
        |b: &mut Builder, key: &str| f.get(key).and_then(|v| b.r.formula(v, &f.path(key)));
    let length = formula(b, "length")
        .and_then(|x| positive(b, &x, &format!("length of beam `{body_name}`")));
    let ei = formula(b, "EI")
        .and_then(|x| positive(b, &x, &format!("flexural rigidity of beam `{body_name}`")));
    let given = (
        formula(b, "mass"),
        formula(b, "mass_per_length"),
        formula(b, "density"),
        formula(b, "area"),
    );
    let mass = match given {
        (Some(m), None, None, None) => positive(b, &m, &format!("mass of beam `{body_name}`")),
        (None, Some(rho), None, None) => {
            let rho = positive(b, &rho, &format!("mass per length of beam `{body_name}`"));
            match (rho, length) {
                (Some(rho), Some(l)) => Some(b.arena.mul(rho, l)),
                _ => None,
            }
        }
        (None, None, Some(d), Some(ar)) => {
            let d = positive(b, &d, &format!("density of beam `{body_name}`"));
            let ar = positive(b, &ar, &format!("section area of beam `{body_name}`"));
            match (d, ar, length) {
                (Some(d), Some(ar), Some(l)) => Some(b.arena.mul_all(&[d, ar, l])),
                _ => None,
            }
        }
        _ => {
            b.err(ModelError::new(
                format!("beam `{body_name}` needs its mass as exactly one of `mass`, `mass_per_length`, or `density` with `area`"),
                Some(y.span.start..y.span.start + 1),
                path,
            ));
            None
        }
    };
    let axis = match f.get("axis") {
        Some(v) => axis_index(b, v, &f.path("axis"))?,
        None => 0,
    };
    let deflection = match f.get("deflection") {
        Some(v) => axis_index(b, v, &f.path("deflection"))?,
        None => 1,
    };
    if axis == deflection {
        b.err(ModelError::new(
            format!("beam `{body_name}` deflects along the axis it lies along"),
            f.get("deflection").map(|v| v.span.clone()),
            f.path("deflection"),
        ));
        return None;
    }
    let n = match f.get("modes") {
        Some(v) => {
            let fm = b.r.formula(v, &f.path("modes"))?;
            match fm.text.parse::<usize>() {
                Ok(n) if (1..=MAX_MODES).contains(&n) => n,
                _ => {
                    b.err(
                        ModelError::new(
                            format!(
                                "`modes` must be a whole number from 1 to {MAX_MODES}, found `{}`",
                                fm.text
                            ),
                            Some(fm.span.clone()),
                            fm.path.clone(),
                        )
                        .label("not a mode count"),
                    );
                    return None;
                }
            }
        }
        None => 1,
    };
    let family = match f.get("shapes").and_then(|v| b.r.name(v, &f.path("shapes"))) {
        None => Family::ClampedFree,
        Some(s) if s.text == "clamped_free" => Family::ClampedFree,
        Some(s) if s.text == "polynomial" => Family::Polynomial,
        Some(s) => {
            b.err(ModelError::new(format!("unknown mode shapes `{}`", s.text), Some(s.span.clone()), s.path.clone()).help("shapes: `clamped_free` (cantilever eigenfunctions) or `polynomial` ((x/l)^(k+1))"));
            return None;
        }
    };
    let normalization = match f
        .get("normalization")
        .and_then(|v| b.r.name(v, &f.path("normalization")))
    {
        None => Normalization::Tip,
        Some(s) if s.text == "tip" => Normalization::Tip,
        Some(s) if s.text == "mass" => Normalization::Mass,
        Some(s) => {
            b.err(
                ModelError::new(
                    format!("unknown normalization `{}`", s.text),
                    Some(s.span.clone()),
                    s.path.clone(),
                )
                .help("`tip` (unit tip deflection) or `mass` (unit modal mass)"),
            );
            return None;
        }
    };
    let coords = match f.get("coordinates") {
        Some(v) => {
            let items = b.r.list(v, &f.path("coordinates"))?;
            if items.len() != n {
                b.err(ModelError::new(
                    format!(
                        "beam `{body_name}` has {n} modes but {} coordinate names",
                        items.len()
                    ),
                    Some(v.span.clone()),
                    f.path("coordinates"),
                ));
                return None;
            }
            let mut out = Vec::new();
            for (i, it) in items.iter().enumerate() {
                out.push(b.r.name(it, &format!("{}[{i}]", f.path("coordinates")))?);
            }
            out
        }
        None => (1..=n)
            .map(|k| Name {
                text: format!("u{k}"),
                span: y.span.start..y.span.start + 1,
                path: f.path("coordinates"),
            })
            .collect(),
    };
    let damping = match f.get("damping") {
        None => Vec::new(),
        Some(v) if matches!(v.value, yaml::Value::Seq(_)) => {
            b.r.formulas(v, &f.path("damping"), n)?
        }
        Some(v) => {
            let one = b.r.formula(v, &f.path("damping"))?;
            vec![one; n]
        }
    };
    let foreshortening = match f
        .get("foreshortening")
        .and_then(|v| b.r.text(v, &f.path("foreshortening")))
    {
        None => true,
        Some(t) if t == "true" => true,
        Some(t) if t == "false" => false,
        Some(t) => {
            b.err(ModelError::new(
                format!("`foreshortening` is `true` or `false`, found `{t}`"),
                f.get("foreshortening").map(|v| v.span.clone()),
                f.path("foreshortening"),
            ));
            return None;
        }
    };
    Some(BeamSpec {
        body,
        length: length?,
        mass: mass?,
        ei: ei?,
        axis,
        deflection,
        shapes: Shapes::new(family, normalization, n),
        coords,
        damping,
        foreshortening,
    })
}

fn read_absorber(b: &mut Builder, y: &Yaml, path: &str, bodies: &[Body]) -> Option<AbsorberSpec> {
    let f = b.r.map(
        y,
        path,
        ABSORBER_FIELDS,
        &["name", "body", "at", "mass", "coordinate"],
    )?;
    b.r.name(f.get("name")?, &f.path("name"))?;
    let body_name = b.r.name(f.get("body")?, &f.path("body"))?;
    let body = body_ref(b, &body_name, bodies)?;
    if body == 0 {
        b.err(ModelError::new(
            "an absorber on `ground` does nothing to the system",
            Some(body_name.span.clone()),
            body_name.path.clone(),
        ));
        return None;
    }
    let formula =
        |b: &mut Builder, key: &str| f.get(key).and_then(|v| b.r.formula(v, &f.path(key)));
    Some(AbsorberSpec {
        body,
        at: f.get("at")?.clone(),
        mass: formula(b, "mass")?,
        offset: formula(b, "offset"),
        direction: f.get("direction").cloned(),
        coord: b.r.name(f.get("coordinate")?, &f.path("coordinate"))?,
        spring: formula(b, "spring"),
        damper: formula(b, "damper"),
        path: path.to_owned(),
    })
}

/// Creates the field symbol of `atom` on `beam`.
fn field_symbol(
    a: &mut ExprArena,
    fields: &mut Vec<(usize, FieldAtom, Symbol)>,
    beam: usize,
    atom: FieldAtom,
) -> Symbol {
    let name = match atom {
        FieldAtom::X => format!("x#{beam}"),
        FieldAtom::Phi(i) => format!("phi{}(x)#{beam}", i + 1),
        FieldAtom::Fore(i, j) => format!("B{}{}(x)#{beam}", i + 1, j + 1),
    };
    let s = a.symbol(&name, SymbolKind::Field(fields.len()));
    fields.push((beam, atom, s));
    s
}

/// What the flexible parts add to a model.
#[derive(Default)]
struct Flex {
    beams: Vec<Beam>,
    elements: Vec<Element>,
    derived: Vec<Derived>,
    fields: Vec<(usize, FieldAtom, Symbol)>,
    stiffness: Vec<(usize, usize, Expr)>,
    springs: Vec<Spring>,
    dampers: Vec<Damper>,
    point_masses: Vec<PointMass>,
    absorbers: Vec<Absorber>,
}

impl Flex {
    /// A derived symbol named `name` with definition `def` (reused when it exists).
    fn derived(&mut self, a: &mut ExprArena, name: String, def: Expr, meaning: String) -> Expr {
        if let Some(v) = a.as_num(def) {
            return a.num(v);
        }
        // The same name and definition is the same quantity; the same name for another
        // definition (two beams, two positions written alike) gets a distinct name.
        if let Some(d) = self.derived.iter().find(|d| d.name == name && d.def == def) {
            return a.sym(d.sym);
        }
        let mut name = name;
        let base = name.clone();
        let mut k = 2;
        while self.derived.iter().any(|d| d.name == name) {
            name = format!("{base}[{k}]");
            k += 1;
        }
        let sym = a.symbol(&name, SymbolKind::Derived(self.derived.len()));
        self.derived.push(Derived {
            sym,
            name,
            def,
            meaning,
        });
        a.sym(sym)
    }

    #[allow(
        clippy::needless_range_loop,
        reason = "i indexes modes, shapes and coordinates together"
    )]
    /// Position (body coordinates) of the material point at abscissa `x0` of a beam, and
    /// the slope `Σ φ_i'(x0) u_i` there. `label` names the position in derived symbols.
    fn material_point(
        &mut self,
        a: &mut ExprArena,
        beam: usize,
        x0: Expr,
        label: &str,
        coords: &[Coord],
    ) -> (Vec3, Expr) {
        let bm = self.beams[beam].clone();
        let n = bm.shapes.len();
        let single = n == 1;
        let at_tip = x0 == bm.length;
        let inv_l = a.pow(bm.length, -1);
        let xi = a.mul(x0, inv_l);
        let mut phi = Vec::new();
        let mut slope_terms = Vec::new();
        let u: Vec<Expr> = bm.coords.iter().map(|&c| a.sym(coords[c].q)).collect();
        for i in 0..n {
            let k = if single {
                String::new()
            } else {
                (i + 1).to_string()
            };
            let (v, d) = if at_tip {
                // Tip-normalized shapes are exactly 1 at the tip.
                let v = if bm.shapes.normalization == Normalization::Tip {
                    a.one()
                } else {
                    a.num(Num::Float(bm.shapes.shape(i, 0, 1.0)))
                };
                let d = a.num(Num::Float(bm.shapes.shape(i, 1, 1.0)));
                let d = a.mul(d, inv_l);
                let d = self.derived(
                    a,
                    format!("phi{k}'({label})"),
                    d,
                    format!("slope of mode shape {} at the tip", i + 1),
                );
                (v, d)
            } else {
                let v = bm.shapes.shape_expr(a, i, 0, xi);
                let d0 = bm.shapes.shape_expr(a, i, 1, xi);
                let d = a.mul(d0, inv_l);
                (
                    self.derived(
                        a,
                        format!("phi{k}({label})"),
                        v,
                        format!("mode shape {} at x = {label}", i + 1),
                    ),
                    self.derived(
                        a,
                        format!("phi{k}'({label})"),
                        d,
                        format!("slope of mode shape {} at x = {label}", i + 1),
                    ),
                )
            };
            phi.push(v);
            slope_terms.push(a.mul(d, u[i]));
        }
        let slope = a.add_all(&slope_terms);
        let mut axial = vec![x0];
        if bm.foreshortening {
            for i in 0..n {
                for j in i..n {
                    let name = if single {
                        format!("B1({label})")
                    } else {
                        format!("B{}{}({label})", i + 1, j + 1)
                    };
                    let c = if at_tip {
                        let c = a.num(Num::Float(bm.shapes.foreshortening(i, j, 1.0)));
                        let c = a.mul(c, inv_l);
                        self.derived(
                            a,
                            name,
                            c,
                            format!(
                                "foreshortening integral of modes {} and {} over the beam",
                                i + 1,
                                j + 1
                            ),
                        )
                    } else {
                        let c0 = bm.shapes.foreshortening_expr(a, i, j, xi);
                        let c = a.mul(c0, inv_l);
                        self.derived(
                            a,
                            name,
                            c,
                            format!(
                                "foreshortening integral of modes {} and {} up to x = {label}",
                                i + 1,
                                j + 1
                            ),
                        )
                    };
                    // −½ Σ_ij B_ij u_i u_j, with the symmetric pair counted twice.
                    let factor = a.float(if i == j { -0.5 } else { -1.0 });
                    axial.push(a.mul_all(&[factor, c, u[i], u[j]]));
                }
            }
        }
        let z = a.zero();
        let mut rho = [z; 3];
        rho[bm.axis] = a.add_all(&axial);
        let transverse: Vec<Expr> = (0..n).map(|i| a.mul(phi[i], u[i])).collect();
        rho[bm.deflection] = a.add_all(&transverse);
        (rho, slope)
    }
}

/// A position on a body: a vector in its frame for a rigid body, an abscissa along it for
/// a beam. Returns the position (body coordinates) and the slope there (beams; zero else).
fn location(
    b: &mut Builder,
    flex: &mut Flex,
    y: &Yaml,
    path: &str,
    body: BodyId,
    label: &str,
) -> Option<(Vec3, Expr, Location)> {
    match flex.beams.iter().position(|bm| bm.body == body) {
        None => {
            let v = b.vec3(y, path, Scope::Params)?;
            Some((v, b.arena.zero(), Location::Rigid(v)))
        }
        Some(beam) => {
            if matches!(y.value, yaml::Value::Seq(_)) {
                b.err(ModelError::new("on a beam, a position is its abscissa along the beam (one formula), not a vector", Some(y.span.clone()), path).label("expected a formula"));
                return None;
            }
            let f = b.r.formula(y, path)?;
            let x0 = b.value(&f, Scope::Params)?;
            let (v, l) = (b.default_of(x0), b.default_of(flex.beams[beam].length));
            if !(0.0..=l).contains(&v) {
                b.err(
                    ModelError::new(
                        format!(
                            "position {v} is outside the beam (0 to {l} at the default parameters)"
                        ),
                        Some(f.span.clone()),
                        path,
                    )
                    .label("outside the beam"),
                );
                return None;
            }
            // Derived values at the position are named after it as written (`phi(r)`).
            let label = if f.text.trim().is_empty() {
                label.to_owned()
            } else {
                f.text.trim().replace(' ', "")
            };

            let (rho, slope) = flex.material_point(&mut b.arena, beam, x0, &label, &b.coords);
            Some((rho, slope, Location::Material { beam, x: x0 }))
        }
    }
}

/// Beams, point masses and absorbers, once the coordinates exist.
fn build_flex(b: &mut Builder, bodies: &[Body], absorbers: Vec<AbsorberSpec>) -> Flex {
    let mut flex = Flex::default();
    for spec in std::mem::take(&mut b.beam_specs) {
        let Some(coords) = spec
            .coords
            .iter()
            .map(|n| b.coord_index.get(&n.text).copied())
            .collect::<Option<Vec<usize>>>()
        else {
            continue;
        };
        let beam = flex.beams.len();
        let name = bodies[spec.body].name.clone();
        flex.beams.push(Beam {
            body: spec.body,
            name: name.clone(),
            length: spec.length,
            mass: spec.mass,
            ei: spec.ei,
            axis: spec.axis,
            deflection: spec.deflection,
            shapes: spec.shapes.clone(),
            coords: coords.clone(),
            foreshortening: spec.foreshortening,
        });
        let a = &mut b.arena;
        let n = coords.len();
        // The material point at abscissa x, with field symbols for x, φ_i(x), B_ij(x).
        let x = field_symbol(a, &mut flex.fields, beam, FieldAtom::X);
        let x = a.sym(x);
        let u: Vec<Expr> = coords.iter().map(|&c| a.sym(b.coords[c].q)).collect();
        let mut axial = vec![x];
        let mut transverse = Vec::new();
        for i in 0..n {
            let phi = field_symbol(a, &mut flex.fields, beam, FieldAtom::Phi(i));
            let phi = a.sym(phi);
            transverse.push(a.mul(phi, u[i]));
            if spec.foreshortening {
                for j in i..n {
                    let bij = field_symbol(a, &mut flex.fields, beam, FieldAtom::Fore(i, j));
                    let bij = a.sym(bij);
                    let factor = a.float(if i == j { -0.5 } else { -1.0 });
                    axial.push(a.mul_all(&[factor, bij, u[i], u[j]]));
                }
            }
        }
        let z = a.zero();
        let mut rho = [z; 3];
        rho[spec.axis] = a.add_all(&axial);
        rho[spec.deflection] = a.add_all(&transverse);
        flex.elements.push(Element {
            body: spec.body,
            mass: spec.mass,
            rho,
            beam: Some(beam),
        });
        // Strain energy ½ Σ K_ij u_i u_j, K_ij = EI/l³ ∫₀¹ Φ_i'' Φ_j'' dξ.
        let l3 = a.pow(spec.length, -3);
        let ei_l3 = a.mul(spec.ei, l3);
        for i in 0..n {
            for j in 0..n {
                let kij = spec
                    .shapes
                    .integrate(|t| spec.shapes.shape(i, 2, t) * spec.shapes.shape(j, 2, t));
                let kii = spec
                    .shapes
                    .integrate(|t| spec.shapes.shape(i, 2, t).powi(2));
                if i != j && kij.abs() < 1e-12 * kii {
                    continue;
                }
                let kn = a.num(Num::Float(kij));
                let def = a.mul(kn, ei_l3);
                let (lo, hi) = (i.min(j) + 1, i.max(j) + 1);
                let name = if b_count_single(&flex) {
                    format!("k{lo}{hi}")
                } else {
                    format!("k{lo}{hi}_{name}")
                };
                let e = flex.derived(
                    a,
                    name,
                    def,
                    format!(
                        "modal stiffness EI ∫φ{}''φ{}'' dx of beam `{}`",
                        i + 1,
                        j + 1,
                        bodies[spec.body].name
                    ),
                );
                flex.stiffness.push((coords[i], coords[j], e));
            }
        }
        for (i, f) in spec.damping.iter().enumerate() {
            if let Some(c) = b.value(f, Scope::Params) {
                flex.dampers.push(Damper {
                    coord: coords[i],
                    c,
                });
            }
        }
    }
    for spec in std::mem::take(&mut b.mass_specs) {
        let Some(m) = positive(b, &spec.mass, "point mass") else {
            continue;
        };
        let Some((rho, _, loc)) = location(
            b,
            &mut flex,
            &spec.at,
            &format!("{}.at", spec.path),
            spec.body,
            "p",
        ) else {
            continue;
        };
        flex.elements.push(Element {
            body: spec.body,
            mass: m,
            rho,
            beam: None,
        });
        flex.point_masses.push(PointMass {
            body: spec.body,
            mass: m,
            at: loc,
        });
    }
    for spec in absorbers {
        let Some(m) = positive(b, &spec.mass, "absorber mass") else {
            continue;
        };
        let Some((at, slope, loc)) = location(
            b,
            &mut flex,
            &spec.at,
            &format!("{}.at", spec.path),
            spec.body,
            "r",
        ) else {
            continue;
        };
        let Some(&ci) = b.coord_index.get(&spec.coord.text) else {
            continue;
        };
        let offset = match &spec.offset {
            Some(f) => match b.value(f, Scope::Params) {
                Some(e) => e,
                None => continue,
            },
            None => b.arena.zero(),
        };
        let on_beam = flex.beams.iter().position(|bm| bm.body == spec.body);
        let dir_path = format!("{}.direction", spec.path);
        let normal = match &spec.direction {
            None => on_beam.is_some(),
            Some(y) => matches!(&y.value, yaml::Value::Scalar { text, .. } if text == "normal"),
        };
        let a = &mut b.arena;
        let mut fixed_axis = None;
        let direction: Vec3 = if normal {
            let Some(beam) = on_beam else {
                b.err(ModelError::new(
                    "`direction: normal` needs a beam body; on a rigid body give an axis",
                    spec.direction.as_ref().map(|y| y.span.clone()),
                    dir_path,
                ));
                continue;
            };
            // The local normal of the deformed beam: −sin α along the beam, cos α across.
            let bm = &flex.beams[beam];
            let z = a.zero();
            let mut n = [z; 3];
            let s = a.sin(slope);
            n[bm.axis] = a.neg(s);
            n[bm.deflection] = a.cos(slope);
            n
        } else {
            let Some(y) = &spec.direction else {
                b.err(ModelError::new(
                    "an absorber on a rigid body needs a `direction` (an axis of the body)",
                    Some(spec.at.span.clone()),
                    dir_path,
                ));
                continue;
            };
            let Some(axis) = b.axis(y, &dir_path) else {
                continue;
            };
            fixed_axis = Some(axis);
            let a = &mut b.arena;
            axis.map(|c| a.float(c))
        };
        let a = &mut b.arena;
        let s = a.sym(b.coords[ci].q);
        let travel = a.add(offset, s);
        let mut rho = at;
        for k in 0..3 {
            let t = a.mul(travel, direction[k]);
            rho[k] = a.add(rho[k], t);
        }
        flex.elements.push(Element {
            body: spec.body,
            mass: m,
            rho,
            beam: None,
        });
        flex.absorbers.push(Absorber {
            body: spec.body,
            mass: m,
            at: loc,
            offset,
            axis: fixed_axis,
            coord: ci,
        });
        let zero = b.arena.zero();
        if let Some(f) = &spec.spring
            && let Some(k) = b.value(f, Scope::Params)
        {
            flex.springs.push(Spring {
                coord: ci,
                k,
                rest: zero,
            });
        }
        if let Some(f) = &spec.damper
            && let Some(c) = b.value(f, Scope::Params)
        {
            flex.dampers.push(Damper { coord: ci, c });
        }
    }
    flex
}

/// Whether the model has (so far) a single beam, so modal names need no body suffix.
fn b_count_single(flex: &Flex) -> bool {
    flex.beams.len() == 1
}
