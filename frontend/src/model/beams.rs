//! Beams: a body's `beam` entry read into a [`BeamSpec`] (length, mass, rigidity, axes,
//! mode shapes, modal coordinates and damping, foreshortening), the field symbols of its
//! integrands, and the material point at an abscissa (mode shape values and
//! foreshortening there as derived constants).

use super::builder::{Builder, Scope};
use super::constants::Constants;
use super::{Beam, BodyId, Coord, FieldAtom};
use crate::diagnostics::ModelError;
use crate::geometry::Vec3;
use crate::schema::{Fields, Formula, Name};
use crate::shapes::{Family, Normalization, Shapes};
use crate::symbolic::{Expr, ExprArena, Num, Symbol, SymbolKind};
use crate::yaml::{self, Yaml};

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
    "rotary_inertia",
    "torsion",
];

/// Most modes a beam may have.
const MAX_MODES: usize = 12;

/// A beam as read, before its coordinates exist.
pub(super) struct BeamSpec {
    pub(super) body: BodyId,
    pub(super) length: Expr,
    pub(super) mass: Expr,
    pub(super) ei: Expr,
    pub(super) axis: usize,
    pub(super) deflection: usize,
    pub(super) second: Option<usize>,
    pub(super) mode_axis: Vec<usize>,
    pub(super) ei_second: Option<Expr>,
    pub(super) shapes: Shapes,
    pub(super) coords: Vec<Name>,
    pub(super) damping: Vec<Formula>,
    pub(super) foreshortening: bool,
    pub(super) rotary: Option<[Expr; 2]>,
    pub(super) torsion: Option<TorsionSpec>,
}

/// A beam's `torsion` entry as read.
pub(super) struct TorsionSpec {
    pub(super) gj: Expr,
    pub(super) polar: Expr,
    pub(super) coords: Vec<Name>,
    pub(super) damping: Vec<Formula>,
}

/// The `beam` entry `y` of body `body_name`.
pub(super) fn read_beam(
    b: &mut Builder,
    y: &Yaml,
    path: &str,
    body: BodyId,
    body_name: &str,
) -> Option<BeamSpec> {
    let f = b.r.map(y, path, BEAM_FIELDS, &["length", "EI"])?;
    let length = formula(b, &f, "length")
        .and_then(|x| b.positive(&x, &format!("length of beam `{body_name}`")));
    let axis = body_axis(b, &f, "axis", 0)?;
    let planes = deflection_axes(b, &f, axis, body_name)?;
    let (ei, ei_second) = rigidities(b, &f, planes.len(), body_name);
    let mass = beam_mass(b, &f, y, path, body_name, length);
    let counts = mode_counts(b, &f, planes.len())?;
    let n: usize = counts.iter().sum();
    let mode_axis: Vec<usize> = (counts.iter().zip(&planes))
        .flat_map(|(&c, &d)| std::iter::repeat_n(d, c))
        .collect();
    let normalization = normalization(b, &f)?;
    let shapes = mode_shapes(b, &f, &counts, normalization)?;
    let coords = modal_coordinates(b, &f, y, n, ("u", &format!("beam `{body_name}`")))?;
    let damping = modal_damping(b, &f, n)?;
    let foreshortening = foreshortening(b, &f)?;
    let rotary = rotary_inertia(b, &f, planes.len())?;
    let torsion = match f.get("torsion") {
        Some(t) => Some(torsion(b, t, &f.path("torsion"), body_name)?),
        None => None,
    };
    Some(BeamSpec {
        body,
        length: length?,
        mass: mass?,
        ei: ei?,
        axis,
        deflection: planes[0],
        second: planes.get(1).copied(),
        mode_axis,
        ei_second: ei_second?,
        shapes,
        coords,
        damping,
        foreshortening,
        rotary,
        torsion,
    })
}

/// `torsion: {modes, GJ, polar_inertia, coordinates, damping}`: the beam twists about its
/// axis by `n` clamped-free torsion modes (default 1; coordinates `tw1`, `tw2`, … when
/// absent).
fn torsion(b: &mut Builder, y: &Yaml, path: &str, body_name: &str) -> Option<TorsionSpec> {
    let f = b.r.map(
        y,
        path,
        &["modes", "GJ", "polar_inertia", "coordinates", "damping"],
        &["GJ", "polar_inertia"],
    )?;
    let gj = formula(b, &f, "GJ")
        .and_then(|x| b.positive(&x, &format!("torsional rigidity of beam `{body_name}`")));
    let polar = formula(b, &f, "polar_inertia")
        .and_then(|x| b.positive(&x, &format!("polar inertia of beam `{body_name}`")));
    let n = match f.get("modes") {
        Some(v) => mode_count(b, v, &f.path("modes"))?,
        None => 1,
    };
    let what = format!("the torsion of beam `{body_name}`");
    let coords = modal_coordinates(b, &f, y, n, ("tw", &what))?;
    let damping = modal_damping(b, &f, n)?;
    Some(TorsionSpec {
        gj: gj?,
        polar: polar?,
        coords,
        damping,
    })
}

/// `rotary_inertia`: the cross-sections' moment of inertia per unit length about their
/// bending axis (`ρ I`), one value, or (two planes) one per plane; `Some(None)` when
/// absent.
fn rotary_inertia(b: &mut Builder, f: &Fields<'_>, planes: usize) -> Option<Option<[Expr; 2]>> {
    let Some(v) = f.get("rotary_inertia") else {
        return Some(None);
    };
    let path = f.path("rotary_inertia");
    let fs = match &v.value {
        yaml::Value::Seq(items) if planes == 2 && items.len() == 2 => b.r.formulas(v, &path, 2)?,
        yaml::Value::Seq(items) => {
            b.err(ModelError::new(
                format!("`rotary_inertia` is one formula, or a list of two for a beam bending in two planes (one per `deflection` axis); this beam has {planes} deflection axis and {} values", items.len()),
                Some(v.span.clone()),
                path,
            ));
            return None;
        }
        _ => vec![b.r.formula(v, &path)?],
    };
    let mut out = Vec::new();
    for fm in &fs {
        let e = b.value(fm, Scope::Params)?;
        if b.default_of(e) < 0.0 {
            b.err(ModelError::new(
                format!(
                    "rotary inertia {} is negative at the default parameters",
                    b.default_of(e)
                ),
                Some(fm.span.clone()),
                fm.path.clone(),
            ));
            return None;
        }
        out.push(e);
    }
    Some(Some([out[0], *out.last()?]))
}

/// The formula of field `key`, if present.
fn formula(b: &mut Builder, f: &Fields<'_>, key: &str) -> Option<Formula> {
    f.get(key).and_then(|v| b.r.formula(v, &f.path(key)))
}

/// The beam's mass: exactly one of `mass`, `mass_per_length` (times the length), or
/// `density` with `area` (times the length).
fn beam_mass(
    b: &mut Builder,
    f: &Fields<'_>,
    y: &Yaml,
    path: &str,
    body_name: &str,
    length: Option<Expr>,
) -> Option<Expr> {
    let given = (
        formula(b, f, "mass"),
        formula(b, f, "mass_per_length"),
        formula(b, f, "density"),
        formula(b, f, "area"),
    );
    match given {
        (Some(m), None, None, None) => b.positive(&m, &format!("mass of beam `{body_name}`")),
        (None, Some(rho), None, None) => {
            let rho = b.positive(&rho, &format!("mass per length of beam `{body_name}`"));
            Some(b.arena.mul(rho?, length?))
        }
        (None, None, Some(d), Some(ar)) => {
            let d = b.positive(&d, &format!("density of beam `{body_name}`"));
            let ar = b.positive(&ar, &format!("section area of beam `{body_name}`"));
            Some(b.arena.mul_all(&[d?, ar?, length?]))
        }
        _ => {
            b.err(ModelError::new(
                format!("beam `{body_name}` needs its mass as exactly one of `mass`, `mass_per_length`, or `density` with `area`"),
                Some(y.span.start..y.span.start + 1),
                path,
            ));
            None
        }
    }
}

/// The body axis (0, 1, 2) of field `key`, `default` when absent.
fn body_axis(b: &mut Builder, f: &Fields<'_>, key: &str, default: usize) -> Option<usize> {
    match f.get(key) {
        Some(v) => b.axis_index(v, &f.path(key)),
        None => Some(default),
    }
}

/// `deflection`: one body axis (default `y`), or a list of two for a beam bending in two
/// planes; none along the beam's axis.
fn deflection_axes(
    b: &mut Builder,
    f: &Fields<'_>,
    axis: usize,
    body_name: &str,
) -> Option<Vec<usize>> {
    let planes = match f.get("deflection") {
        None => vec![1],
        Some(v) => match &v.value {
            yaml::Value::Seq(items) => {
                if items.len() != 2 {
                    b.err(ModelError::new(
                        format!("`deflection` is one axis, or two for a beam bending in two planes; found {}", items.len()),
                        Some(v.span.clone()),
                        f.path("deflection"),
                    ));
                    return None;
                }
                let mut out = Vec::new();
                for (i, it) in items.iter().enumerate() {
                    out.push(b.axis_index(it, &format!("{}[{i}]", f.path("deflection")))?);
                }
                if out[0] == out[1] {
                    b.err(ModelError::new(
                        format!(
                            "beam `{body_name}` names the deflection axis `{}` twice",
                            ["x", "y", "z"][out[0]]
                        ),
                        Some(v.span.clone()),
                        f.path("deflection"),
                    ));
                    return None;
                }
                out
            }
            _ => vec![b.axis_index(v, &f.path("deflection"))?],
        },
    };
    if planes.contains(&axis) {
        b.err(ModelError::new(
            format!("beam `{body_name}` deflects along the axis it lies along"),
            f.get("deflection").map(|v| v.span.clone()),
            f.path("deflection"),
        ));
        return None;
    }
    Some(planes)
}

/// `EI`: one flexural rigidity, or (two planes) a list of one per deflection axis; the
/// second is `None` when one value serves both planes.
fn rigidities(
    b: &mut Builder,
    f: &Fields<'_>,
    planes: usize,
    body_name: &str,
) -> (Option<Expr>, Option<Option<Expr>>) {
    let what = format!("flexural rigidity of beam `{body_name}`");
    let Some(v) = f.get("EI") else {
        return (None, None);
    };
    let yaml::Value::Seq(items) = &v.value else {
        let ei = formula(b, f, "EI").and_then(|x| b.positive(&x, &what));
        return (ei, Some(None));
    };
    if planes != 2 || items.len() != 2 {
        b.err(ModelError::new(
            format!("`EI` is one formula, or a list of two for a beam bending in two planes (one per `deflection` axis); this beam has {planes} deflection axis and {} values", items.len()),
            Some(v.span.clone()),
            f.path("EI"),
        ));
        return (None, None);
    }
    let mut out = Vec::new();
    for (i, it) in items.iter().enumerate() {
        let p = format!("{}[{i}]", f.path("EI"));
        out.push(b.r.formula(it, &p).and_then(|x| b.positive(&x, &what)));
    }
    (out[0], out[1].map(Some))
}

/// `modes`: per plane, a whole number from 1 to [`MAX_MODES`] (1 when absent); for a beam
/// bending in two planes one number for both or a list of two.
fn mode_counts(b: &mut Builder, f: &Fields<'_>, planes: usize) -> Option<Vec<usize>> {
    let Some(v) = f.get("modes") else {
        return Some(vec![1; planes]);
    };
    if let yaml::Value::Seq(items) = &v.value {
        if planes != 2 || items.len() != 2 {
            b.err(ModelError::new(
                format!("`modes` is one count, or a list of two for a beam bending in two planes; this beam has {planes} deflection axis and {} counts", items.len()),
                Some(v.span.clone()),
                f.path("modes"),
            ));
            return None;
        }
        let mut out = Vec::new();
        for (i, it) in items.iter().enumerate() {
            out.push(mode_count(b, it, &format!("{}[{i}]", f.path("modes")))?);
        }
        return Some(out);
    }
    let n = mode_count(b, v, &f.path("modes"))?;
    Some(vec![n; planes])
}

/// One mode count: a whole number from 1 to [`MAX_MODES`].
fn mode_count(b: &mut Builder, v: &Yaml, path: &str) -> Option<usize> {
    let fm = b.r.formula(v, path)?;
    match fm.text.parse::<usize>() {
        Ok(n) if (1..=MAX_MODES).contains(&n) => Some(n),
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
            None
        }
    }
}

/// Most terms of a user polynomial shape (degree 16: the quadrature integrates products
/// of two such shapes' derivatives exactly).
const MAX_COEFFICIENTS: usize = 17;

/// `shapes`: a family's name, or `{coefficients: [[c0, c1, c2, …], …]}` (one polynomial in
/// `ξ = x/l` per mode, which must vanish with its slope at the root).
fn mode_shapes(
    b: &mut Builder,
    f: &Fields<'_>,
    counts: &[usize],
    normalization: Normalization,
) -> Option<Shapes> {
    let n: usize = counts.iter().sum();
    // One family's shapes for each plane.
    let per_plane = |make: &dyn Fn(usize) -> Shapes| {
        let mut s = make(counts[0]);
        for &c in &counts[1..] {
            s = s.concat(&make(c));
        }
        s
    };
    let Some(y) = f.get("shapes") else {
        return Some(per_plane(&|c| {
            Shapes::new(Family::ClampedFree, normalization, c)
        }));
    };
    if !matches!(y.value, yaml::Value::Map(_)) {
        let family = mode_family(b, f)?;
        return Some(per_plane(&|c| Shapes::new(family, normalization, c)));
    }
    let path = f.path("shapes");
    let m =
        b.r.map(y, &path, &["coefficients", "tip_mass_ratio"], &[])?;
    if let Some(ty) = m.get("tip_mass_ratio") {
        if let Some(cy) = m.get("coefficients") {
            b.err(ModelError::new(
                "`shapes` is either `coefficients` or `tip_mass_ratio`, not both",
                Some(cy.span.clone()),
                m.path("coefficients"),
            ));
            return None;
        }
        let fm = b.r.formula(ty, &m.path("tip_mass_ratio"))?;
        let e = b.value(&fm, Scope::Const)?;
        let mu = b.default_of(e);
        if !(mu.is_finite() && (0.0..=1e6).contains(&mu)) {
            b.err(
                ModelError::new(
                    format!("`tip_mass_ratio` {mu} is not a ratio of masses from 0 to 1e6"),
                    Some(ty.span.clone()),
                    m.path("tip_mass_ratio"),
                )
                .help("the tip mass over the beam's mass, m_tip/(rho l): a number"),
            );
            return None;
        }
        return Some(per_plane(&|c| {
            Shapes::clamped_free_with_tip_mass(mu, normalization, c)
        }));
    }
    let Some(cy) = m.get("coefficients") else {
        b.err(ModelError::new(
            "`shapes` as a mapping gives `coefficients` (polynomials) or `tip_mass_ratio` (cantilever eigenfunctions with a tip mass)",
            Some(y.span.clone()),
            path,
        ));
        return None;
    };
    let lists = b.r.list(cy, &m.path("coefficients"))?;
    if lists.len() != n {
        b.err(ModelError::new(
            format!(
                "`coefficients` gives {} shapes; the beam has {n} modes",
                lists.len()
            ),
            Some(cy.span.clone()),
            m.path("coefficients"),
        ));
        return None;
    }
    let mut coefficients = Vec::with_capacity(n);
    for (k, item) in lists.iter().enumerate() {
        let p = format!("{}[{k}]", m.path("coefficients"));
        let terms = b.r.list(item, &p)?;
        let mut c = Vec::with_capacity(terms.len());
        for (j, t) in terms.iter().enumerate() {
            let tp = format!("{p}[{j}]");
            let fm = b.r.formula(t, &tp)?;
            let e = b.value(&fm, Scope::Const)?;
            c.push(b.default_of(e));
        }
        let problem = if c.len() < 3 || c.len() > MAX_COEFFICIENTS {
            Some(format!(
                "a shape has 3 to {MAX_COEFFICIENTS} coefficients (degree 2 to 16), this one {}",
                c.len()
            ))
        } else if c[0] != 0.0 || c[1] != 0.0 {
            Some("the beam is clamped at its root: a shape's first two coefficients (its value and slope at ξ = 0) are 0".into())
        } else if c.iter().all(|&x| x == 0.0) {
            Some("a shape that is zero everywhere".into())
        } else if normalization == Normalization::Tip && c.iter().sum::<f64>() == 0.0 {
            Some("this shape is 0 at the tip, so it cannot be scaled to a unit tip deflection: use `normalization: mass`".into())
        } else {
            None
        };
        if let Some(why) = problem {
            b.err(ModelError::new(
                format!("shape {}: {why}", k + 1),
                Some(item.span.clone()),
                p,
            ));
            return None;
        }
        coefficients.push(c);
    }
    let shapes = Shapes::custom(coefficients, normalization);
    // Independent shapes: the Gram matrix ∫Φ_iΦ_j has a Cholesky factor.
    let gram: Vec<Vec<f64>> = (0..n)
        .map(|i| {
            (0..n)
                .map(|j| shapes.integrate(|x| shapes.shape(i, 0, x) * shapes.shape(j, 0, x)))
                .collect()
        })
        .collect();
    if !positive_definite(&gram) {
        b.err(
            ModelError::new(
                "the shapes are linearly dependent (one is a combination of the others): the mass matrix would be singular",
                Some(cy.span.clone()),
                m.path("coefficients"),
            )
            .help("give independent polynomials, e.g. ξ², ξ³, ξ⁴"),
        );
        return None;
    }
    Some(shapes)
}

/// Whether a symmetric matrix is positive definite, relative to its diagonal (Cholesky
/// with a pivot of at least 1e-12 of the diagonal entry).
fn positive_definite(a: &[Vec<f64>]) -> bool {
    let n = a.len();
    let mut l = vec![vec![0.0; n]; n];
    for j in 0..n {
        let d = a[j][j] - l[j][..j].iter().map(|x| x * x).sum::<f64>();
        // Not above the threshold (NaN included): not positive definite.
        if d.partial_cmp(&(1e-12 * a[j][j])) != Some(std::cmp::Ordering::Greater) {
            return false;
        }
        l[j][j] = d.sqrt();
        for i in j + 1..n {
            let s = a[i][j] - (0..j).map(|k| l[i][k] * l[j][k]).sum::<f64>();
            l[i][j] = s / l[j][j];
        }
    }
    true
}

/// `shapes`: the family of mode shapes, by name.
fn mode_family(b: &mut Builder, f: &Fields<'_>) -> Option<Family> {
    match f.get("shapes").and_then(|v| b.r.name(v, &f.path("shapes"))) {
        None => Some(Family::ClampedFree),
        Some(s) if s.text == "clamped_free" => Some(Family::ClampedFree),
        Some(s) if s.text == "polynomial" => Some(Family::Polynomial),
        Some(s) if s.text == "pinned_free" => Some(Family::PinnedFree),
        Some(s) if s.text == "free_free" => Some(Family::FreeFree),
        Some(s) => {
            b.err(ModelError::new(format!("unknown mode shapes `{}`", s.text), Some(s.span.clone()), s.path.clone()).help("shapes: `clamped_free` (cantilever eigenfunctions), `pinned_free`, `free_free` (the elastic eigenfunctions of those beams), `polynomial` ((x/l)^(k+1)), `{tip_mass_ratio: μ}`, or `{coefficients: [[0, 0, c2, c3, …], …]}` (polynomials of your own)"));
            None
        }
    }
}

/// `normalization` of the mode shapes.
fn normalization(b: &mut Builder, f: &Fields<'_>) -> Option<Normalization> {
    match f
        .get("normalization")
        .and_then(|v| b.r.name(v, &f.path("normalization")))
    {
        None => Some(Normalization::Tip),
        Some(s) if s.text == "tip" => Some(Normalization::Tip),
        Some(s) if s.text == "mass" => Some(Normalization::Mass),
        Some(s) => {
            b.err(
                ModelError::new(
                    format!("unknown normalization `{}`", s.text),
                    Some(s.span.clone()),
                    s.path.clone(),
                )
                .help("`tip` (unit tip deflection) or `mass` (unit modal mass)"),
            );
            None
        }
    }
}

/// `coordinates`: one name per mode, `PREFIX1`, `PREFIX2`… when absent (`u` for the
/// bending modes, `tw` for the torsion modes; `what` names them in messages).
fn modal_coordinates(
    b: &mut Builder,
    f: &Fields<'_>,
    y: &Yaml,
    n: usize,
    (prefix, what): (&str, &str),
) -> Option<Vec<Name>> {
    let Some(v) = f.get("coordinates") else {
        return Some(
            (1..=n)
                .map(|k| Name {
                    text: format!("{prefix}{k}"),
                    span: y.span.start..y.span.start + 1,
                    path: f.path("coordinates"),
                })
                .collect(),
        );
    };
    let items = b.r.list(v, &f.path("coordinates"))?;
    if items.len() != n {
        b.err(ModelError::new(
            format!("{what} has {n} modes but {} coordinate names", items.len()),
            Some(v.span.clone()),
            f.path("coordinates"),
        ));
        return None;
    }
    let mut out = Vec::new();
    for (i, it) in items.iter().enumerate() {
        out.push(b.r.name(it, &format!("{}[{i}]", f.path("coordinates")))?);
    }
    Some(out)
}

/// `damping`: one coefficient per mode, or one for all.
fn modal_damping(b: &mut Builder, f: &Fields<'_>, n: usize) -> Option<Vec<Formula>> {
    match f.get("damping") {
        None => Some(Vec::new()),
        Some(v) if matches!(v.value, yaml::Value::Seq(_)) => b.r.formulas(v, &f.path("damping"), n),
        Some(v) => {
            let one = b.r.formula(v, &f.path("damping"))?;
            Some(vec![one; n])
        }
    }
}

/// `foreshortening`: `true` (the default) or `false`.
fn foreshortening(b: &mut Builder, f: &Fields<'_>) -> Option<bool> {
    match f
        .get("foreshortening")
        .and_then(|v| b.r.text(v, &f.path("foreshortening")))
    {
        None => Some(true),
        Some(t) if t == "true" => Some(true),
        Some(t) if t == "false" => Some(false),
        Some(t) => {
            b.err(ModelError::new(
                format!("`foreshortening` is `true` or `false`, found `{t}`"),
                f.get("foreshortening").map(|v| v.span.clone()),
                f.path("foreshortening"),
            ));
            None
        }
    }
}

/// Creates the field symbol of `atom` on `beam`.
pub(super) fn field_symbol(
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

/// An abscissa `x0` along a beam, as its constants need it.
struct Station<'l> {
    /// `1/l`.
    inv_l: Expr,
    /// `x0/l`.
    xi: Expr,
    /// Whether `x0` is the tip (written as the beam's length).
    at_tip: bool,
    /// Whether the beam has one mode (its constants then carry no mode numbers).
    single: bool,
    /// The position in the constants' names.
    label: &'l str,
}

/// Position (body coordinates) of the material point at abscissa `x0` of beam `bm`, and
/// the slopes `Σ φ_i'(x0) u_i` there, one per plane (the second zero for a beam bending
/// in one plane); the values of the shapes there are derived constants named after
/// `label`.
pub(super) fn material_point(
    a: &mut ExprArena,
    constants: &mut Constants,
    bm: &Beam,
    x0: Expr,
    label: &str,
    coords: &[Coord],
) -> (Vec3, [Expr; 2]) {
    let n = bm.shapes.len();
    let inv_l = a.pow(bm.length, -1);
    let at = Station {
        inv_l,
        xi: a.mul(x0, inv_l),
        at_tip: x0 == bm.length,
        single: n == 1,
        label,
    };
    let u: Vec<Expr> = bm.coords.iter().map(|&c| a.sym(coords[c].q)).collect();
    let mut phi = Vec::new();
    let mut slope_terms = [Vec::new(), Vec::new()];
    for (i, &ui) in u.iter().enumerate() {
        let (v, d) = mode_at(a, constants, bm, &at, i);
        phi.push(v);
        slope_terms[usize::from(bm.mode_axis[i] != bm.deflection)].push(a.mul(d, ui));
    }
    let slope = [a.add_all(&slope_terms[0]), a.add_all(&slope_terms[1])];
    let mut axial = vec![x0];
    if bm.foreshortening {
        for i in 0..n {
            for j in (i..n).filter(|&j| bm.same_plane(i, j)) {
                let c = foreshortening_at(a, constants, bm, &at, i, j);
                // −½ Σ_ij B_ij u_i u_j, with the symmetric pair counted twice.
                let factor = a.float(if i == j { -0.5 } else { -1.0 });
                axial.push(a.mul_all(&[factor, c, u[i], u[j]]));
            }
        }
    }
    let z = a.zero();
    let mut rho = [z; 3];
    rho[bm.axis] = a.add_all(&axial);
    for d in bm.planes() {
        let transverse: Vec<Expr> = (0..n)
            .filter(|&i| bm.mode_axis[i] == d)
            .map(|i| a.mul(phi[i], u[i]))
            .collect();
        rho[d] = a.add_all(&transverse);
    }
    (rho, slope)
}

/// Mode shape `i` and its slope at the station.
fn mode_at(
    a: &mut ExprArena,
    constants: &mut Constants,
    bm: &Beam,
    at: &Station<'_>,
    i: usize,
) -> (Expr, Expr) {
    let k = if at.single {
        String::new()
    } else {
        (i + 1).to_string()
    };
    let label = at.label;
    if at.at_tip {
        // Tip-normalized shapes are exactly 1 at the tip.
        let v = if bm.shapes.normalization == Normalization::Tip {
            a.one()
        } else {
            a.num(Num::Float(bm.shapes.shape(i, 0, 1.0)))
        };
        let d = a.num(Num::Float(bm.shapes.shape(i, 1, 1.0)));
        let d = a.mul(d, at.inv_l);
        let d = constants.intern(
            a,
            format!("phi{k}'({label})"),
            d,
            format!("slope of mode shape {} at the tip", i + 1),
        );
        return (v, d);
    }
    let v = bm.shapes.shape_expr(a, i, 0, at.xi);
    let d0 = bm.shapes.shape_expr(a, i, 1, at.xi);
    let d = a.mul(d0, at.inv_l);
    let v = constants.intern(
        a,
        format!("phi{k}({label})"),
        v,
        format!("mode shape {} at x = {label}", i + 1),
    );
    let d = constants.intern(
        a,
        format!("phi{k}'({label})"),
        d,
        format!("slope of mode shape {} at x = {label}", i + 1),
    );
    (v, d)
}

/// The foreshortening integral `B_ij = ∫₀^x0 φ_i' φ_j'` at the station.
fn foreshortening_at(
    a: &mut ExprArena,
    constants: &mut Constants,
    bm: &Beam,
    at: &Station<'_>,
    i: usize,
    j: usize,
) -> Expr {
    let label = at.label;
    let name = if at.single {
        format!("B1({label})")
    } else {
        format!("B{}{}({label})", i + 1, j + 1)
    };
    if at.at_tip {
        let c = a.num(Num::Float(bm.shapes.foreshortening(i, j, 1.0)));
        let c = a.mul(c, at.inv_l);
        let meaning = format!(
            "foreshortening integral of modes {} and {} over the beam",
            i + 1,
            j + 1
        );
        return constants.intern(a, name, c, meaning);
    }
    let c0 = bm.shapes.foreshortening_expr(a, i, j, at.xi);
    let c = a.mul(c0, at.inv_l);
    let meaning = format!(
        "foreshortening integral of modes {} and {} up to x = {label}",
        i + 1,
        j + 1
    );
    constants.intern(a, name, c, meaning)
}

#[cfg(test)]
mod tests {
    use super::super::{FieldAtom, load_err, load_ok};
    use crate::symbolic::SymbolKind;

    /// A cantilever `arm` clamped to the ground, its `beam` entry's extra fields `extra`.
    fn cantilever(extra: &str) -> String {
        format!(
            "parameters: {{l: 2, EI: 3}}\nbodies:\n  - name: arm\n    beam: {{length: l, mass: 1.5, EI: EI{extra}}}\njoints:\n  - {{name: clamp, kind: fixed, parent: ground, child: arm}}\n"
        )
    }

    #[test]
    fn a_beam_has_its_modes_coordinates_and_fields() {
        let m = load_ok(&cantilever(", modes: 3"));
        assert_eq!(m.beams.len(), 1);
        let bm = &m.beams[0];
        assert_eq!(bm.shapes.len(), 3);
        assert_eq!((bm.axis, bm.deflection, bm.foreshortening), (0, 1, true));
        let names: Vec<&str> = bm
            .coords
            .iter()
            .map(|&c| m.coords[c].name.as_str())
            .collect();
        assert_eq!(names, ["u1", "u2", "u3"]);
        // x, three shapes, six foreshortening functions (i ≤ j).
        let atoms: Vec<FieldAtom> = m.fields.iter().map(|f| f.1).collect();
        assert_eq!(atoms.len(), 10);
        assert_eq!(
            atoms[..3],
            [FieldAtom::X, FieldAtom::Phi(0), FieldAtom::Fore(0, 0)]
        );
        assert_eq!(m.elements.len(), 1);
        assert_eq!(m.elements[0].beam, Some(0));
        // The clamped-free shapes have orthogonal curvatures: a diagonal stiffness.
        let k: Vec<(usize, usize)> = m.stiffness.iter().map(|s| (s.0, s.1)).collect();
        assert_eq!(k, [(0, 0), (1, 1), (2, 2)]);
        let names: Vec<&str> = m.derived.iter().map(|d| d.name.as_str()).collect();
        assert_eq!(names, ["k11", "k22", "k33"]);
        // K_11 = EI/l³ ∫₀¹ Φ_1''² dξ.
        let v = m.default_symbol_values();
        let want = 3.0 / 8.0 * bm.shapes.integrate(|t| bm.shapes.shape(0, 2, t).powi(2));
        assert!((v[m.derived[0].sym.index()] - want).abs() < 1e-12 * want);
    }

    #[test]
    fn without_foreshortening_a_beam_has_no_foreshortening_fields() {
        let m = load_ok(&cantilever(
            ", modes: 2, shapes: polynomial, normalization: mass, foreshortening: false, coordinates: [w1, w2], damping: 0.1",
        ));
        let bm = &m.beams[0];
        assert_eq!(bm.shapes.len(), 2);
        assert_eq!(m.fields.len(), 3);
        assert_eq!(m.dampers.len(), 2);
        let names: Vec<&str> = m.coords.iter().map(|c| c.name.as_str()).collect();
        assert_eq!(names, ["w1", "w2"]);
    }

    #[test]
    fn bad_beam_entries_are_refused() {
        let err = load_err(&cantilever(", modes: 13"));
        assert!(
            err.contains("`modes` must be a whole number from 1 to 12, found `13`"),
            "{err}"
        );
        let err = load_err(&cantilever(", modes: 2, coordinates: [w1]"));
        assert!(
            err.contains("beam `arm` has 2 modes but 1 coordinate names"),
            "{err}"
        );
        let err = load_err(&cantilever(", axis: y, deflection: y"));
        assert!(
            err.contains("beam `arm` deflects along the axis it lies along"),
            "{err}"
        );
        let err = load_err(&cantilever(", mass_per_length: 1"));
        assert!(err.contains("needs its mass as exactly one of"), "{err}");
        let err = load_err(&cantilever(", shapes: sine"));
        assert!(err.contains("unknown mode shapes `sine`"), "{err}");
    }

    #[test]
    fn values_at_a_position_are_derived_constants_named_after_it() {
        let src = cantilever("").replace(
            "    beam:",
            "    point_masses:\n      - {at: l/2, mass: 0.1}\n      - {at: l, mass: 0.2}\n    beam:",
        );
        let m = load_ok(&src);
        let names: Vec<&str> = m.derived.iter().map(|d| d.name.as_str()).collect();
        // The shape at l/2 is a number (x/l = 1/2), and 1 at the tip (tip-normalized):
        // only the slopes and foreshortening integrals, which scale with 1/l, are constants.
        assert_eq!(names, ["k11", "phi'(l/2)", "B1(l/2)", "phi'(l)", "B1(l)"]);
        assert_eq!(m.point_masses.len(), 2);
        let err = load_err(&cantilever("").replace(
            "    beam:",
            "    point_masses:\n      - {at: 3*l, mass: 0.1}\n    beam:",
        ));
        assert!(
            err.contains("position 6 is outside the beam (0 to 2 at the default parameters)"),
            "{err}"
        );
    }
    /// `models/cantilever_tip_mass.yaml` with the parameter `name: 3.0` added, used as
    /// the modal damping of the beam if `damped`.
    fn tip_mass_with(name: &str, damped: bool) -> super::super::ModelSpec {
        let src = include_str!("../../../models/cantilever_tip_mass.yaml");
        let coords = "      coordinates: [u1, u2, u3]\n";
        assert!(
            src.contains(coords),
            "the model file still has its coordinates line"
        );
        let mut src = src.replace("parameters:\n", &format!("parameters:\n  {name}: 3.0\n"));
        if damped {
            src = src.replace(coords, &format!("{coords}      damping: {name}\n"));
        }
        load_ok(&src)
    }

    /// A parameter named like a derived constant (`k11`, the first modal stiffness's
    /// name) stays the parameter, and the constant stays the stiffness: the constant is
    /// renamed `k11[2]`. Compared with the same model whose parameter is named `c`, with
    /// the parameter unused and used (as the modal damping).
    #[test]
    fn a_parameter_named_like_a_derived_constant_keeps_its_meaning() {
        for damped in [false, true] {
            let (m, reference) = (tip_mass_with("k11", damped), tip_mass_with("c", damped));
            let (v, rv) = (m.default_symbol_values(), reference.default_symbol_values());
            let p = m.params.iter().find(|p| p.name == "k11").expect("k11");
            assert_eq!(v[p.sym.index()], 3.0, "the parameter keeps its value");
            for (i, d) in m.derived.iter().enumerate() {
                assert_eq!(m.arena.symbol_kind(d.sym), SymbolKind::Derived(i));
                assert!(
                    m.params.iter().all(|p| p.sym != d.sym),
                    "{} is no parameter",
                    d.name
                );
            }
            let names: Vec<&str> = m.derived.iter().map(|d| d.name.as_str()).collect();
            let mut want: Vec<String> = reference.derived.iter().map(|d| d.name.clone()).collect();
            want[0] = "k11[2]".into();
            assert_eq!(names, want);
            let stiffness = |m: &super::super::ModelSpec, v: &[f64]| -> Vec<f64> {
                m.stiffness.iter().map(|s| m.arena.eval(s.2, v)).collect()
            };
            assert_eq!(stiffness(&m, &v), stiffness(&reference, &rv));
            let damping: Vec<f64> = m.dampers.iter().map(|d| m.arena.eval(d.c, &v)).collect();
            assert_eq!(damping, if damped { vec![3.0; 3] } else { vec![] });
        }
    }
}
