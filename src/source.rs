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
