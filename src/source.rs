//! Finding a model by name (built in) or by path (a YAML file), and the one resolver
//! every command uses: a model argument and a solver choice to one [`Model`], served by
//! the generated code or by the generic solver.

use std::path::Path;
use std::sync::Arc;

use kanegen_models::{MODELS, Model};

use crate::generic::Generic;

/// Which solver serves a model.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Solver {
    /// The generated, specialized code (built-in models only).
    #[default]
    Generated,
    /// The generic run-time solver.
    Generic,
}

impl Solver {
    /// The name used on the command line and in the output (what [`Model::solver`]
    /// reports).
    pub fn name(self) -> &'static str {
        match self {
            Solver::Generated => "generated",
            Solver::Generic => crate::generic::SOLVER,
        }
    }

    /// The solver of a name (`generated`, `generic`).
    pub fn parse(name: &str) -> Result<Solver, String> {
        match name.trim() {
            "generated" => Ok(Solver::Generated),
            "generic" => Ok(Solver::Generic),
            other => Err(format!(
                "unknown solver `{other}`; solvers: generated, generic"
            )),
        }
    }
}

/// Where a model comes from.
pub enum ModelSource {
    /// A model built into this program (generated code is available).
    BuiltIn(&'static dyn Model),
    /// A YAML file that was not built in: its origin (as given) and text.
    File {
        /// The path as the user wrote it.
        origin: String,
        /// The file's text.
        text: String,
    },
}

impl ModelSource {
    /// The model file's text.
    pub fn text(&self) -> &str {
        match self {
            ModelSource::BuiltIn(m) => m.source(),
            ModelSource::File { text, .. } => text,
        }
    }

    /// The name to show in messages (`models/x.yaml` or the path given).
    pub fn origin(&self) -> &str {
        match self {
            ModelSource::BuiltIn(m) => m.origin(),
            ModelSource::File { origin, .. } => origin,
        }
    }
}

/// Names of the built-in models.
pub fn built_in_names() -> Vec<&'static str> {
    MODELS.iter().map(|m| m.name()).collect()
}

/// Resolves a model argument: a built-in name, or a path to a YAML file. A file whose
/// text is exactly a built-in model's is that built-in model.
pub fn resolve(arg: &str) -> Result<ModelSource, String> {
    if let Some(m) = kanegen_models::find(arg) {
        return Ok(ModelSource::BuiltIn(m));
    }
    let path = Path::new(arg);
    let looks_like_path =
        arg.ends_with(".yaml") || arg.ends_with(".yml") || arg.contains('/') || path.exists();
    if !looks_like_path {
        return Err(format!(
            "unknown model `{arg}`; built-in models: {}; or give the path of a model YAML file",
            built_in_names().join(", ")
        ));
    }
    let text = read_bounded(path).map_err(|e| format!("cannot read model file `{arg}`: {e}"))?;
    if let Some(m) = MODELS.iter().find(|m| m.source() == text) {
        return Ok(ModelSource::BuiltIn(*m));
    }
    Ok(ModelSource::File {
        origin: arg.to_owned(),
        text,
    })
}

/// A model or scenario file's text: the path must name a regular file (a FIFO would block,
/// a device such as `/dev/zero` read forever), of at most the loader's size limit
/// ([`kanegen_frontend::yaml::MAX_FILE_BYTES`]); it is read no further than that limit
/// even if it grows meanwhile.
pub fn read_bounded(path: &Path) -> Result<String, String> {
    use std::io::Read;
    let limit = kanegen_frontend::yaml::MAX_FILE_BYTES;
    let meta = std::fs::metadata(path).map_err(|e| e.to_string())?;
    if meta.is_dir() {
        return Err("it is a folder, not a file".into());
    }
    if !meta.is_file() {
        return Err("it is not a regular file (a pipe, a device or a socket is not read)".into());
    }
    let too_big = |n: u64| format!("file is {n} bytes, more than the limit of {limit}");
    if meta.len() > limit as u64 {
        return Err(too_big(meta.len()));
    }
    let mut bytes = Vec::new();
    std::fs::File::open(path)
        .and_then(|f| f.take(limit as u64 + 1).read_to_end(&mut bytes))
        .map_err(|e| e.to_string())?;
    if bytes.len() > limit {
        return Err(too_big(bytes.len() as u64));
    }
    String::from_utf8(bytes).map_err(|e| {
        let at = e.utf8_error().valid_up_to();
        let before = &e.as_bytes()[..at];
        let line = 1 + before.iter().filter(|&&b| b == b'\n').count();
        let start = before.iter().rposition(|&b| b == b'\n').map_or(0, |i| i + 1);
        let col = 1 + String::from_utf8_lossy(&before[start..]).chars().count();
        format!(
            "it is not UTF-8 text: the byte 0x{:02X} at line {line}, column {col} is not valid UTF-8",
            e.as_bytes()[at]
        )
    })
}

/// Checks a model at parameter values other than its file's defaults: every check the
/// loader makes at the defaults (positive masses and lengths, inertias, positions inside
/// beams, finite values) is made again at these values. Values equal to the defaults need
/// no check and are skipped.
pub fn check_parameters(
    text: &str,
    origin: &str,
    names: &[&str],
    defaults: &[f64],
    values: &[f64],
) -> Result<(), String> {
    let changed: Vec<(String, f64)> = names
        .iter()
        .zip(defaults.iter().zip(values))
        .filter(|(_, (d, v))| d.to_bits() != v.to_bits())
        .map(|(n, (_, v))| ((*n).to_owned(), *v))
        .collect();
    if changed.is_empty() {
        return Ok(());
    }
    match kanegen_frontend::model::load_with(text, origin, &changed) {
        Ok(_) => Ok(()),
        Err(e) => {
            let set: Vec<String> = changed.iter().map(|(n, v)| format!("{n}={v}")).collect();
            let why: Vec<String> = e.errors.iter().map(|x| x.message.clone()).collect();
            Err(format!(
                "with {} the model `{}` is not valid: {}",
                set.join(", "),
                kanegen_frontend::diagnostics::stem(origin),
                why.join("; ")
            ))
        }
    }
}

/// The model an argument names, served by `solver`: a built-in model by its generated
/// code (or by the generic solver, from the same file, when asked), a file that is not
/// built in by the generic solver. `None` chooses: the generated code when the model is
/// built in, the generic solver otherwise; [`Model::solver`] says which it is. A file
/// that is not built in cannot be served by the generated code: that is an error saying
/// what to do.
pub fn resolve_model(arg: &str, solver: Option<Solver>) -> Result<Arc<dyn Model>, String> {
    model_of(resolve(arg)?, solver)
}

/// [`resolve_model`] for a source already found.
pub fn model_of(source: ModelSource, solver: Option<Solver>) -> Result<Arc<dyn Model>, String> {
    match (source, solver) {
        (ModelSource::BuiltIn(m), None | Some(Solver::Generated)) => Ok(Arc::new(m)),
        (ModelSource::BuiltIn(m), Some(Solver::Generic)) => {
            Ok(Arc::new(Generic::load(m.source(), m.origin())?))
        }
        (ModelSource::File { origin, text }, None | Some(Solver::Generic)) => {
            Ok(Arc::new(Generic::load(&text, &origin)?))
        }
        (ModelSource::File { origin, text }, Some(Solver::Generated)) => {
            // Say what is wrong with the file first, if anything.
            if let Err(e) = kanegen_frontend::model::load(&text, &origin) {
                return Err(e.to_string());
            }
            Err(format!(
                "model file `{origin}` is not built in, so no generated code serves it: use `--solver generic`, or copy it \
                 into models/ and rebuild (built-in models: {})",
                built_in_names().join(", ")
            ))
        }
    }
}
