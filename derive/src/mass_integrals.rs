//! Sums over the mass of an [`Element`]: `∫ e dm`. For a point mass this is `m e`; for a
//! beam the integrand is a polynomial in the field symbols (`x`, `φ_i(x)`, `B_ij(x)`)
//! whose coefficients are expressions free of them, and each monomial integrates to a
//! modal constant, `m l^(a−q) ∫₀¹ ξ^a Π Φ_i(ξ)^p Π C_ij(ξ)^q dξ` (a pure number computed
//! now, times parameters). Modal constants get the names the literature gives them
//! (`B2 = ∫ρφ²dx`, `B3 = ∫ρφx dx`, `B4 = ∫ρφ dx`) and are bound with the parameters.
//!
//! A constant whose computed number is rounding noise is exactly zero (no constant, the
//! term drops out): the number is a sum over the quadrature's nodes of products of shape
//! values, and each shape value is computed from terms much larger than itself
//! (`cosh βξ − σ sinh βξ` near the tip, a difference of numbers of size `cosh β`). The
//! number is zero when `|value| ≤ NOISE · ε · S`, where `S` is the same sum with every
//! factor replaced by its size, the sum of the magnitudes of the terms it is computed from
//! ([`shape_size`]): `S` bounds the rounding error of the sum to a small factor, so a value
//! below that bound is not distinguishable from zero. `∫ρφ₁φ₂ dx` of orthogonal
//! clamped-free shapes, `-5e-16 ρl` before, is `0`.

use std::rc::Rc;

use rustc_hash::FxHashMap;

use kanegen_frontend::model::{Beam, Constants, Element, FieldAtom};
use kanegen_frontend::shapes::Shapes;
use kanegen_frontend::symbolic::{Expr, ExprArena, Node, Num, Symbol, SymbolKind};

/// A monomial in field symbols: (field index, power), sorted.
type Mono = Vec<(usize, u32)>;

/// A field atom's values at the nodes of the composite rule, and their sizes
/// ([`shape_size`], and [`Shapes::foreshortening_size_table`] for `C_ij`).
type NodeTable = Rc<(Vec<f64>, Vec<f64>)>;

/// The values and sizes of every pair's `C_ij` at the composite rule's nodes.
type ForeTables = Rc<(Vec<Vec<f64>>, Vec<Vec<f64>>)>;

/// The fewest modes of a beam whose sums `∫ p · q dm` are grouped by the shared factor
/// ([`MassIntegrals::integrate_dot`]). Grouped, terms that cancel in the expansion stay as
/// their two halves, which costs a few operations and the readability of small models'
/// printed equations (System A's `f3`); with many modes the sharing wins by far (a
/// 12-mode cantilever's `dynamics`: 35,880 operations expanded, 24,648 grouped; 3 modes,
/// spinup_beam: 632 and 592).
pub const GROUPED_FROM_MODES: usize = 4;

/// Integrates expressions over elements, caching expansions and modal constants.
pub struct MassIntegrals {
    beams: Vec<Beam>,
    /// Field index → (beam, atom).
    fields: Vec<(usize, FieldAtom)>,
    contains: FxHashMap<Expr, bool>,
    expanded: FxHashMap<Expr, Rc<Vec<(Mono, Expr)>>>,
    constants: FxHashMap<(usize, Mono), Expr>,
    /// Values of a beam's field atoms at the nodes of the composite rule, with their sizes
    /// ([`shape_size`], and [`Shapes::foreshortening_size_table`] for `C_ij`).
    node_values: FxHashMap<(usize, FieldAtom), NodeTable>,
    /// Per beam, the foreshortening functions `C_ij` of every pair at the rule's nodes,
    /// and their sizes ([`Shapes::foreshortening_table`]).
    fore_tables: FxHashMap<usize, ForeTables>,
    /// The model's registry of derived constants, which the modal constants join.
    registry: Constants,
    /// [`MassIntegrals::weighted`]'s sums, by expression and monomial.
    weighted: FxHashMap<(Expr, Mono), Expr>,
}

impl MassIntegrals {
    /// An integrator for a model's beams and field symbols; the modal constants are
    /// registered in `constants` (the model's registry, given back by
    /// [`MassIntegrals::into_constants`]).
    pub fn new(
        beams: &[Beam],
        fields: &[(usize, FieldAtom, Symbol)],
        constants: Constants,
    ) -> Self {
        MassIntegrals {
            beams: beams.to_vec(),
            fields: fields.iter().map(|f| (f.0, f.1)).collect(),
            contains: FxHashMap::default(),
            expanded: FxHashMap::default(),
            constants: FxHashMap::default(),
            node_values: FxHashMap::default(),
            fore_tables: FxHashMap::default(),
            registry: constants,
            weighted: FxHashMap::default(),
        }
    }

    /// The registry of derived constants, with the modal constants created here.
    pub fn into_constants(self) -> Constants {
        self.registry
    }

    /// `∫ e dm` over the element.
    pub fn integrate(&mut self, a: &mut ExprArena, el: &Element, e: Expr) -> Expr {
        let Some(beam) = el.beam else {
            return a.mul(el.mass, e);
        };
        let terms = self.expand(a, e);
        let mut out = Vec::with_capacity(terms.len());
        for (mono, coeff) in terms.iter() {
            let k = self.constant(a, beam, mono);
            out.push(a.mul(*coeff, k));
        }
        a.add_all(&out)
    }

    /// `∫ p · q dm`; for a beam of [`GROUPED_FROM_MODES`] modes or more grouped for sharing: `Σ_c Σ_a p_ca w_ca` with
    /// `w_ca = Σ_b (∫ F_a F_b dm) q_cb` over the field monomials `F` of the components'
    /// expansions. The same modal constants as [`MassIntegrals::integrate`] of the dot
    /// product, summed in another order; `w` is formed once per component of `q` and
    /// monomial of `p`, so many `p` against one `q` (the modes' partial velocities against
    /// the bias acceleration) share it.
    pub fn integrate_dot(
        &mut self,
        a: &mut ExprArena,
        el: &Element,
        p: &[Expr; 3],
        q: &[Expr; 3],
    ) -> Expr {
        let grouped = el
            .beam
            .filter(|&b| self.beams[b].shapes.len() >= GROUPED_FROM_MODES);
        let Some(beam) = grouped else {
            let d = kanegen_frontend::geometry::dot(a, p, q);
            return self.integrate(a, el, d);
        };
        let mut out = Vec::new();
        for c in 0..3 {
            if a.is_zero(p[c]) || a.is_zero(q[c]) {
                continue;
            }
            let pe = self.expand(a, p[c]);
            for (mp, cp) in pe.iter() {
                let w = self.weighted(a, beam, q[c], mp);
                out.push(a.mul(*cp, w));
            }
        }
        a.add_all(&out)
    }

    /// `Σ_b (∫ F_mp F_b dm) q_b` over the expansion `Σ_b q_b F_b` of `q` (cached).
    fn weighted(&mut self, a: &mut ExprArena, beam: usize, q: Expr, mp: &Mono) -> Expr {
        if let Some(&w) = self.weighted.get(&(q, mp.clone())) {
            return w;
        }
        let qe = self.expand(a, q);
        let mut terms = Vec::with_capacity(qe.len());
        for (mq, cq) in qe.iter() {
            let mut m = mp.clone();
            for &(f, pw) in mq {
                match m.iter_mut().find(|(g, _)| *g == f) {
                    Some(slot) => slot.1 += pw,
                    None => m.push((f, pw)),
                }
            }
            m.sort();
            let k = self.constant(a, beam, &m);
            terms.push(a.mul(*cq, k));
        }
        let w = a.add_all(&terms);
        self.weighted.insert((q, mp.clone()), w);
        w
    }

    /// `∫ v dm` for each component.
    pub fn integrate3(&mut self, a: &mut ExprArena, el: &Element, v: &[Expr; 3]) -> [Expr; 3] {
        [
            self.integrate(a, el, v[0]),
            self.integrate(a, el, v[1]),
            self.integrate(a, el, v[2]),
        ]
    }

    fn has_field(&mut self, a: &ExprArena, e: Expr) -> bool {
        if let Some(&c) = self.contains.get(&e) {
            return c;
        }
        let c = match a.node(e) {
            Node::Num(_) => false,
            Node::Sym(s) => matches!(a.symbol_kind(*s), SymbolKind::Field(_)),
            Node::Add(c) | Node::Mul(c) | Node::Op(_, c) => {
                let c = c.clone();
                c.iter().any(|&x| self.has_field(a, x))
            }
            Node::Pow(b, _) | Node::Fn(_, b) => {
                let b = *b;
                self.has_field(a, b)
            }
        };
        self.contains.insert(e, c);
        c
    }

    /// `e` as Σ coefficient × field monomial.
    fn expand(&mut self, a: &mut ExprArena, e: Expr) -> Rc<Vec<(Mono, Expr)>> {
        if let Some(r) = self.expanded.get(&e) {
            return r.clone();
        }
        let out: Vec<(Mono, Expr)> = if !self.has_field(a, e) {
            vec![(Vec::new(), e)]
        } else {
            match a.node(e).clone() {
                Node::Sym(s) => {
                    let SymbolKind::Field(f) = a.symbol_kind(s) else {
                        unreachable!("checked: a field")
                    };
                    let one = a.one();
                    vec![(vec![(f, 1)], one)]
                }
                Node::Add(terms) => {
                    let mut acc: Vec<(Mono, Expr)> = Vec::new();
                    for t in terms.iter() {
                        acc.extend(self.expand(a, *t).iter().cloned());
                    }
                    collect(a, acc)
                }
                Node::Mul(factors) => {
                    let mut plain = Vec::new();
                    let mut acc: Vec<(Mono, Expr)> = vec![(Vec::new(), a.one())];
                    for f in factors.iter() {
                        if !self.has_field(a, *f) {
                            plain.push(*f);
                            continue;
                        }
                        let ex = self.expand(a, *f);
                        acc = product(a, &acc, &ex);
                    }
                    let c = a.mul_all(&plain);
                    acc.into_iter().map(|(m, x)| (m, a.mul(c, x))).collect()
                }
                Node::Pow(b, k) if k > 0 => {
                    let ex = self.expand(a, b);
                    let mut acc: Vec<(Mono, Expr)> = vec![(Vec::new(), a.one())];
                    for _ in 0..k {
                        acc = product(a, &acc, &ex);
                    }
                    acc
                }
                other => unreachable!(
                    "beam integrands are polynomial in the field symbols, found {other:?}"
                ),
            }
        };
        let r = Rc::new(out);
        self.expanded.insert(e, r.clone());
        r
    }

    /// The modal constant `∫ Π atoms dm` over beam `beam`.
    fn constant(&mut self, a: &mut ExprArena, beam: usize, mono: &Mono) -> Expr {
        if let Some(&c) = self.constants.get(&(beam, mono.clone())) {
            return c;
        }
        let bm = self.beams[beam].clone();
        let (mut px, mut pfore) = (0i32, 0i32);
        let mut atoms: Vec<(FieldAtom, u32)> = Vec::new();
        for &(f, p) in mono {
            let atom = self.fields[f].1;
            match atom {
                FieldAtom::X => px += p as i32,
                FieldAtom::Fore(..) => pfore += p as i32,
                FieldAtom::Phi(_) => {}
            }
            if atom != FieldAtom::X {
                atoms.push((atom, p));
            }
        }
        let lp = a.pow(bm.length, px - pfore);
        let c = if atoms.is_empty() {
            // ∫ m ξ^a dξ = m/(a+1), exact.
            let r = a.num(Num::ratio(1, i128::from(px) + 1));
            a.mul_all(&[r, bm.mass, lp])
        } else {
            // The atoms' values at the rule's nodes are computed once per beam and atom.
            let rule = kanegen_frontend::shapes::Shapes::composite_rule();
            let tables: Vec<(NodeTable, i32)> = atoms
                .iter()
                .map(|&(atom, p)| {
                    let table = self
                        .node_values
                        .entry((beam, atom))
                        .or_insert_with(|| {
                            let (values, sizes) = match atom {
                                FieldAtom::Fore(i, j) => {
                                    // One accumulated table of every pair per beam.
                                    let tables = self
                                        .fore_tables
                                        .entry(beam)
                                        .or_insert_with(|| {
                                            let xs: Vec<f64> = rule.iter().map(|r| r.0).collect();
                                            Rc::new((
                                                bm.shapes.foreshortening_table(&xs),
                                                bm.shapes.foreshortening_size_table(&xs),
                                            ))
                                        })
                                        .clone();
                                    let k = bm.shapes.pair_index(i, j);
                                    (
                                        tables.0.iter().map(|row| row[k]).collect(),
                                        tables.1.iter().map(|row| row[k]).collect(),
                                    )
                                }
                                FieldAtom::Phi(i) => (
                                    rule.iter()
                                        .map(|&(t, _)| bm.shapes.shape(i, 0, t))
                                        .collect(),
                                    rule.iter()
                                        .map(|&(t, _)| shape_size(&bm.shapes, i, 0, t))
                                        .collect(),
                                ),
                                FieldAtom::X => (vec![1.0; rule.len()], vec![1.0; rule.len()]),
                            };
                            Rc::new((values, sizes))
                        })
                        .clone();
                    (table, p as i32)
                })
                .collect();
            let (mut value, mut size) = (0.0, 0.0);
            for (k, &(t, w)) in rule.iter().enumerate() {
                let (mut v, mut s) = (w * t.powi(px), w * t.powi(px));
                for (table, p) in &tables {
                    v *= table.0[k].powi(*p);
                    s *= table.1[k].powi(*p);
                }
                value += v;
                size += s;
            }
            if value.abs() <= NOISE * f64::EPSILON * size {
                let zero = a.zero();
                self.constants.insert((beam, mono.clone()), zero);
                return zero;
            }
            let n = a.num(Num::Float(value));
            let def = a.mul_all(&[n, bm.mass, lp]);
            let (mut name, meaning) = modal_name(&bm, px, &atoms);
            if self.beams.len() > 1 {
                name = format!("{name}[{}]", bm.name);
            }
            self.registry.register(a, name, def, meaning)
        };
        self.constants.insert((beam, mono.clone()), c);
        c
    }
}

/// A modal constant is zero when its computed number is at most `NOISE · ε` times the
/// size `S` of its sum (see the module's documentation). Each term of the sum carries a
/// rounding error of a few ε times its size (a few ε per factor of a product of at most a
/// few factors), and the errors of the n = 320 terms of the composite rule add up like
/// `√n ε S` (18 ε S), as independent errors do: `2√n`, rounded, is 32. Measured on the
/// shipped models, the couplings of orthogonal clamped-free shapes (closed form 0) are at
/// most 0.09 ε S, and the smallest genuine constant is 1.7e5 ε S (`I(B23*B33)` of
/// `cantilever_tip_mass`): margins of 350 below the rule and 5000 above it.
const NOISE: f64 = 32.0;

/// The size of `Φ_k^(d)(ξ)` as [`Shapes::shape`] computes it: the sum of the magnitudes
/// of the terms it is computed from (`|cosh βξ| + |cos βξ| + |σ| (|sinh βξ| + |sin βξ|)`,
/// scaled, for the clamped-free family; the value itself for a polynomial, a product with
/// no cancellation). Its rounding error is a few ε times this.
pub fn shape_size(shapes: &Shapes, k: usize, d: u32, t: f64) -> f64 {
    shapes.shape_size(k, d, t)
}

fn collect(a: &mut ExprArena, terms: Vec<(Mono, Expr)>) -> Vec<(Mono, Expr)> {
    let mut by: Vec<(Mono, Vec<Expr>)> = Vec::new();
    for (m, e) in terms {
        match by.iter_mut().find(|(x, _)| *x == m) {
            Some((_, v)) => v.push(e),
            None => by.push((m, vec![e])),
        }
    }
    by.sort_by(|x, y| x.0.cmp(&y.0));
    let mut out = Vec::with_capacity(by.len());
    for (m, v) in by {
        let e = a.add_all(&v);
        if !a.is_zero(e) {
            out.push((m, e));
        }
    }
    out
}

fn product(a: &mut ExprArena, x: &[(Mono, Expr)], y: &[(Mono, Expr)]) -> Vec<(Mono, Expr)> {
    let mut out = Vec::with_capacity(x.len() * y.len());
    for (m1, c1) in x {
        for (m2, c2) in y {
            let mut m = m1.clone();
            for &(f, p) in m2 {
                match m.iter_mut().find(|(g, _)| *g == f) {
                    Some(slot) => slot.1 += p,
                    None => m.push((f, p)),
                }
            }
            m.sort();
            out.push((m, a.mul(*c1, *c2)));
        }
    }
    collect(a, out)
}

/// The literature's names for the common modal constants (`B2`, `B3`, `B4`), a
/// descriptive one otherwise.
fn modal_name(bm: &Beam, px: i32, atoms: &[(FieldAtom, u32)]) -> (String, String) {
    let single = bm.shapes.len() == 1;
    let idx = |i: usize| {
        if single {
            String::new()
        } else {
            (i + 1).to_string()
        }
    };
    match (px, atoms) {
        (0, [(FieldAtom::Phi(i), 2)]) => (
            format!(
                "B2{}",
                if single {
                    String::new()
                } else {
                    format!("_{}{}", i + 1, i + 1)
                }
            ),
            "∫ρφ²dx".into(),
        ),
        (0, [(FieldAtom::Phi(i), 1), (FieldAtom::Phi(j), 1)]) => (
            format!("B2_{}{}", i + 1, j + 1),
            format!("∫ρφ{}φ{}dx", i + 1, j + 1),
        ),
        (1, [(FieldAtom::Phi(i), 1)]) => (
            format!(
                "B3{}",
                if single {
                    String::new()
                } else {
                    format!("_{}", i + 1)
                }
            ),
            format!("∫ρφ{} x dx", idx(*i)),
        ),
        (0, [(FieldAtom::Phi(i), 1)]) => (
            format!(
                "B4{}",
                if single {
                    String::new()
                } else {
                    format!("_{}", i + 1)
                }
            ),
            format!("∫ρφ{} dx", idx(*i)),
        ),
        _ => {
            let mut parts = Vec::new();
            if px > 0 {
                parts.push(if px == 1 {
                    "x".to_owned()
                } else {
                    format!("x^{px}")
                });
            }
            for &(atom, p) in atoms {
                let base = match atom {
                    FieldAtom::Phi(i) => format!("phi{}", idx(i)),
                    FieldAtom::Fore(i, j) => {
                        if single {
                            "B1".to_owned()
                        } else {
                            format!("B{}{}", i + 1, j + 1)
                        }
                    }
                    FieldAtom::X => "x".to_owned(),
                };
                parts.push(if p == 1 { base } else { format!("{base}^{p}") });
            }
            let body = parts.join("*");
            (format!("I({body})"), format!("∫ρ {body} dx"))
        }
    }
}

#[cfg(test)]
#[path = "mass_integrals_tests.rs"]
mod tests;
