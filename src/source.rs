//! Finding a model by name (built in) or by path (a YAML file).

use std::path::Path;

use kanegen_models::{MODELS, Model};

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
    let text = std::fs::read_to_string(path)
        .map_err(|e| format!("cannot read model file `{arg}`: {e}"))?;
    if let Some(m) = MODELS.iter().find(|m| m.source() == text) {
        return Ok(ModelSource::BuiltIn(*m));
    }
    Ok(ModelSource::File {
        origin: arg.to_owned(),
        text,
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
