//! kanegen-derive: from a model YAML to Kane's equations and emitted Rust.
#![warn(missing_docs)]

pub mod constraints;
pub mod cse;
pub mod emit;
pub mod kane;
pub mod linearize;
pub mod passes;
pub mod rewrite;

pub use kanegen_frontend::{ModelError, ModelErrors};
use kanegen_frontend::{model, symbolic};

/// Reads, validates, derives and emits one model: the text of its Rust module.
/// `origin` names the file in messages and in the header (workspace-relative).
pub fn generate(yaml: &str, origin: &str) -> Result<String, ModelErrors> {
    let (code, _) = generate_with_stats(yaml, origin)?;
    Ok(code)
}

/// [`generate`], also returning the operation counts of each emitted function.
pub fn generate_with_stats(yaml: &str, origin: &str) -> Result<(String, emit::Stats), ModelErrors> {
    let (mut model, eq) = derive_checked(yaml, origin)?;
    // The Jacobians can overflow where the equations do not (1e308 q² gives 2e308 q).
    let jac = linearize::jacobians(&mut model, &eq);
    let roots: Vec<symbolic::Expr> = (jac.stiffness.iter())
        .chain(&jac.damping)
        .chain(&jac.input)
        .copied()
        .collect();
    if model.arena.any_non_finite(&roots) {
        return Err(overflow(yaml, origin));
    }
    let (text, stats) = emit::module(&mut model, &eq, &jac);
    Ok((emit::render(origin, &text), stats))
}

/// Reads, validates and derives one model and exports it as C: a header and a source
/// (see [`emit::c`]). The same refusals as [`generate`], and a model whose name cannot
/// prefix C identifiers.
pub fn generate_c(yaml: &str, origin: &str) -> Result<emit::c::CExport, String> {
    generate_c_in_parts(yaml, origin, emit::c::PART_SIZE)
}

/// [`generate_c`] with functions of more than `part_size` named temporaries split into
/// part functions (`kanegen emit` splits at [`emit::c::PART_SIZE`]; smaller sizes test
/// the split on small models).
pub fn generate_c_in_parts(
    yaml: &str,
    origin: &str,
    part_size: usize,
) -> Result<emit::c::CExport, String> {
    let (mut model, eq) = derive_checked(yaml, origin).map_err(|e| e.to_string())?;
    let jac = linearize::jacobians(&mut model, &eq);
    let roots: Vec<symbolic::Expr> = (jac.stiffness.iter())
        .chain(&jac.damping)
        .chain(&jac.input)
        .copied()
        .collect();
    if model.arena.any_non_finite(&roots) {
        return Err(overflow(yaml, origin).to_string());
    }
    emit::c::export(&mut model, &eq, &jac, env!("CARGO_PKG_VERSION"), part_size)
}

/// Reads and validates a model and derives its equations, refusing a model whose
/// equations, energies, point kinematics or derived constants overflow to a constant that
/// is not finite (finite inputs can still overflow while the equations are formed: 1e200
/// squared).
pub fn derive_checked(
    yaml: &str,
    origin: &str,
) -> Result<(model::ModelSpec, kane::Equations), ModelErrors> {
    let mut model = model::load(yaml, origin)?;
    let eq = kane::derive(&mut model);
    let mut roots: Vec<symbolic::Expr> = eq.mass_matrix.iter().flatten().copied().collect();
    roots.extend(eq.forcing.iter().copied());
    roots.extend([eq.kinetic_energy, eq.potential_energy]);
    roots.extend(
        eq.point_positions
            .iter()
            .chain(&eq.point_velocities)
            .chain(&eq.point_accelerations)
            .flatten()
            .copied(),
    );
    roots.extend(model.derived.iter().map(|d| d.def));
    if model.arena.any_non_finite(&roots) {
        return Err(overflow(yaml, origin));
    }
    Ok((model, eq))
}

/// The error of a model whose derived constants overflow.
fn overflow(yaml: &str, origin: &str) -> ModelErrors {
    ModelErrors::new(
        origin,
        yaml,
        vec![ModelError::new(
            "a constant of the derived equations overflows to infinity: some values of the model are too large",
            None,
            "",
        )
        .help("use units in which masses, lengths and inertias are of moderate size")],
    )
}

pub mod mass_integrals;
pub mod partials;
pub mod sympy;
pub mod text;
