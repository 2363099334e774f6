//! The emitter writes Rust as text; the text of every shipped model must be a Rust file.

#[test]
fn emitted_text_of_every_model_parses_as_rust() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../models");
    let mut paths: Vec<_> = std::fs::read_dir(&dir)
        .expect("the models folder")
        .map(|e| e.expect("a folder entry").path())
        .filter(|p| p.extension().is_some_and(|x| x == "yaml"))
        .collect();
    paths.sort();
    assert!(!paths.is_empty(), "no models in {}", dir.display());
    for path in paths {
        let stem = path
            .file_stem()
            .and_then(|s| s.to_str())
            .unwrap_or_default();
        let origin = format!("models/{stem}.yaml");
        let src = std::fs::read_to_string(&path).expect("a readable model");
        let code = kanegen_derive::generate(&src, &origin).expect("a valid model");
        if let Err(e) = syn::parse_file(&code) {
            panic!("{origin}: the emitted text is not a Rust file: {e}");
        }
    }
}
