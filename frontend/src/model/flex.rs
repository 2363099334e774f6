//! The flexible parts, once the coordinates exist: each beam's element (its material
//! point written with field symbols), modal stiffness and damping; point masses and
//! absorbers as elements at their positions (which may move with a beam).

use super::absorbers::{AbsorberSpec, add_absorber};
use super::beams::{BeamSpec, field_symbol};
use super::bodies::MassSpec;
use super::builder::{Builder, Scope};
use super::constants::Constants;
use super::points::location;
use super::{Absorber, Beam, Body, Coord, Damper, Element, FieldAtom, PointMass, Spring, Torsion};
use crate::symbolic::{Expr, ExprArena, Num, Symbol};

/// What the flexible parts add to a model.
#[derive(Default)]
pub(super) struct Flex {
    pub(super) beams: Vec<Beam>,
    pub(super) elements: Vec<Element>,
    /// The registry of derived constants (the model's, from here on).
    pub(super) derived: Constants,
    pub(super) fields: Vec<(usize, FieldAtom, Symbol)>,
    pub(super) stiffness: Vec<(usize, usize, Expr)>,
    pub(super) springs: Vec<Spring>,
    pub(super) dampers: Vec<Damper>,
    pub(super) point_masses: Vec<PointMass>,
    pub(super) absorbers: Vec<Absorber>,
}

/// Beams, point masses and absorbers, once the coordinates exist.
pub(super) fn build_flex(b: &mut Builder, bodies: &[Body], absorbers: Vec<AbsorberSpec>) -> Flex {
    let mut flex = Flex::default();
    for spec in std::mem::take(&mut b.beam_specs) {
        add_beam(b, &mut flex, bodies, spec);
    }
    for spec in std::mem::take(&mut b.mass_specs) {
        add_point_mass(b, &mut flex, spec);
    }
    for spec in absorbers {
        add_absorber(b, &mut flex, spec);
    }
    flex
}

/// A beam (skipped when a modal coordinate was refused): its element, modal stiffness
/// and modal damping.
fn add_beam(b: &mut Builder, flex: &mut Flex, bodies: &[Body], spec: BeamSpec) {
    let Some(coords) = spec
        .coords
        .iter()
        .map(|n| b.coord_index.get(&n.text).copied())
        .collect::<Option<Vec<usize>>>()
    else {
        return;
    };
    let torsion = match &spec.torsion {
        Some(t) => {
            let Some(tc) = (t.coords.iter())
                .map(|n| b.coord_index.get(&n.text).copied())
                .collect::<Option<Vec<usize>>>()
            else {
                return;
            };
            Some(Torsion {
                gj: t.gj,
                polar: t.polar,
                coords: tc,
            })
        }
        None => None,
    };
    let beam = flex.beams.len();
    let mut bm = Beam {
        body: spec.body,
        name: bodies[spec.body].name.clone(),
        length: spec.length,
        mass: spec.mass,
        ei: spec.ei,
        axis: spec.axis,
        deflection: spec.deflection,
        second: spec.second,
        mode_axis: spec.mode_axis,
        ei_second: spec.ei_second.unwrap_or(spec.ei),
        shapes: spec.shapes,
        coords,
        foreshortening: spec.foreshortening,
        rotary: spec.rotary,
        torsion,
        sections: None,
    };
    bm.sections = bm.section_inertia(&mut b.arena);
    flex.beams.push(bm.clone());
    let rho = beam_material_point(&mut b.arena, &mut flex.fields, &bm, beam, &b.coords);
    flex.elements.push(Element {
        body: bm.body,
        mass: bm.mass,
        rho,
        beam: Some(beam),
    });
    modal_stiffness(&mut b.arena, flex, &bm);
    for (i, f) in spec.damping.iter().enumerate() {
        if let Some(c) = b.value(f, Scope::Params) {
            flex.dampers.push(Damper {
                speed: b.coords[bm.coords[i]].speed.unwrap_or(0),
                c,
            });
        }
    }
    if let (Some(t), Some(ts)) = (&bm.torsion, &spec.torsion) {
        // GJ ∫ χ_k'² dx = GJ a_k² / (2 l); the modes are orthogonal.
        let a = &mut b.arena;
        let inv_l = a.pow(bm.length, -1);
        for (k, &c) in t.coords.iter().enumerate() {
            let w = Torsion::wave(k);
            let factor = a.float(0.5 * w * w);
            let def = a.mul_all(&[factor, t.gj, inv_l]);
            let name = if flex.beams.len() == 1 {
                format!("kt{}", k + 1)
            } else {
                format!("kt{}_{}", k + 1, bm.name)
            };
            let meaning = format!(
                "torsional stiffness GJ ∫χ{0}'χ{0}' dx of beam `{1}`",
                k + 1,
                bm.name
            );
            let e = flex.derived.intern(a, name, def, meaning);
            flex.stiffness.push((c, c, e));
        }
        for (k, f) in ts.damping.iter().enumerate() {
            if let Some(c) = b.value(f, Scope::Params) {
                flex.dampers.push(Damper {
                    speed: b.coords[t.coords[k]].speed.unwrap_or(0),
                    c,
                });
            }
        }
    }
}

/// The material point at abscissa `x` of beam `bm` (number `beam`), with field symbols
/// for `x`, `φ_i(x)`, `B_ij(x)`.
fn beam_material_point(
    a: &mut ExprArena,
    fields: &mut Vec<(usize, FieldAtom, Symbol)>,
    bm: &Beam,
    beam: usize,
    coords: &[Coord],
) -> [Expr; 3] {
    let n = bm.coords.len();
    let x = field_symbol(a, fields, beam, FieldAtom::X);
    let x = a.sym(x);
    let u: Vec<Expr> = bm.coords.iter().map(|&c| a.sym(coords[c].q)).collect();
    let mut axial = vec![x];
    let mut transverse = Vec::new();
    for i in 0..n {
        let phi = field_symbol(a, fields, beam, FieldAtom::Phi(i));
        let phi = a.sym(phi);
        let t = a.mul(phi, u[i]);
        transverse.push((bm.mode_axis[i], t));
        if bm.foreshortening {
            for j in (i..n).filter(|&j| bm.same_plane(i, j)) {
                let bij = field_symbol(a, fields, beam, FieldAtom::Fore(i, j));
                let bij = a.sym(bij);
                let factor = a.float(if i == j { -0.5 } else { -1.0 });
                axial.push(a.mul_all(&[factor, bij, u[i], u[j]]));
            }
        }
    }
    let z = a.zero();
    let mut rho = [z; 3];
    rho[bm.axis] = a.add_all(&axial);
    for d in bm.planes() {
        let terms: Vec<Expr> = (transverse.iter())
            .filter(|t| t.0 == d)
            .map(|t| t.1)
            .collect();
        rho[d] = a.add_all(&terms);
    }
    rho
}

/// The strain energy ½ Σ K_ij u_i u_j of beam `bm`, K_ij = EI/l³ ∫₀¹ Φ_i'' Φ_j'' dξ, as
/// derived constants `k_ij` (couplings below 1e-12 of the diagonal are left out).
fn modal_stiffness(a: &mut ExprArena, flex: &mut Flex, bm: &Beam) {
    let n = bm.coords.len();
    let shapes = &bm.shapes;
    let l3 = a.pow(bm.length, -3);
    let ei_l3 = [a.mul(bm.ei, l3), a.mul(bm.ei_second, l3)];
    for i in 0..n {
        for j in (0..n).filter(|&j| bm.same_plane(i, j)) {
            let ei_l3 = ei_l3[usize::from(bm.mode_axis[i] != bm.deflection)];
            let kij = shapes.integrate(|t| shapes.shape(i, 2, t) * shapes.shape(j, 2, t));
            let kii = shapes.integrate(|t| shapes.shape(i, 2, t).powi(2));
            if i != j && kij.abs() < 1e-12 * kii {
                continue;
            }
            let kn = a.num(Num::Float(kij));
            let def = a.mul(kn, ei_l3);
            let (lo, hi) = (i.min(j) + 1, i.max(j) + 1);
            // The beams are numbered as they are added: the first beam's constants have
            // no suffix even in a model with a second beam (`k11`, then `k11_arm2`).
            let name = if flex.beams.len() == 1 {
                format!("k{lo}{hi}")
            } else {
                format!("k{lo}{hi}_{}", bm.name)
            };
            let meaning = format!(
                "modal stiffness EI ∫φ{}''φ{}'' dx of beam `{}`",
                i + 1,
                j + 1,
                bm.name
            );
            let e = flex.derived.intern(a, name, def, meaning);
            flex.stiffness.push((bm.coords[i], bm.coords[j], e));
        }
    }
}

/// A point mass: its element at its position.
fn add_point_mass(b: &mut Builder, flex: &mut Flex, spec: MassSpec) {
    let Some(m) = b.positive(&spec.mass, "point mass") else {
        return;
    };
    let at_path = format!("{}.at", spec.path);
    let Some((rho, _, loc)) = location(b, flex, &spec.at, &at_path, spec.body, "p") else {
        return;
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
