//! `visual:` on a body: how the 3-D view draws it (shape, size, placement, colour). Only
//! the view reads it; the equations do not depend on it.

use super::builder::{Builder, Scope};
use super::{Visual, VisualShape};
use crate::diagnostics::{ModelError, Span};
use crate::schema::Formula;
use crate::yaml::Yaml;

const VISUAL_FIELDS: &[&str] = &["shape", "size", "radius", "length", "axis", "at", "colour"];

/// Named colours a `colour:` may use besides `#rrggbb` and `#rgb`.
const COLOURS: &[(&str, [u8; 3])] = &[
    ("black", [0x20, 0x20, 0x20]),
    ("white", [0xf0, 0xf0, 0xf0]),
    ("grey", [0x90, 0x90, 0x98]),
    ("gray", [0x90, 0x90, 0x98]),
    ("red", [0xd0, 0x40, 0x40]),
    ("orange", [0xe0, 0x90, 0x30]),
    ("yellow", [0xe0, 0xc8, 0x40]),
    ("green", [0x50, 0xa0, 0x50]),
    ("blue", [0x40, 0x70, 0xc0]),
    ("purple", [0x90, 0x60, 0xb0]),
    ("brown", [0x90, 0x60, 0x40]),
    ("steel", [0x70, 0x80, 0x90]),
    ("gold", [0xc8, 0xa0, 0x40]),
];

/// Reads `visual:` of body `name` (a beam body when `beam`).
pub(super) fn read_visual(
    b: &mut Builder,
    y: &Yaml,
    path: &str,
    name: &str,
    beam: bool,
) -> Option<Visual> {
    let f = b.r.map(y, path, VISUAL_FIELDS, &[])?;
    let shape = match f.get("shape") {
        None => None,
        Some(s) => {
            let n = b.r.name(s, &f.path("shape"))?;
            let shape = match n.text.as_str() {
                "box" => VisualShape::Box,
                "cylinder" => VisualShape::Cylinder,
                "sphere" => VisualShape::Sphere,
                "none" => VisualShape::None,
                other => {
                    b.err(
                        ModelError::new(
                            format!("`{other}` is not a shape the view draws"),
                            Some(n.span.clone()),
                            f.path("shape"),
                        )
                        .help("use `box`, `cylinder`, `sphere` or `none`"),
                    );
                    return None;
                }
            };
            if beam && shape != VisualShape::None {
                b.err(
                    ModelError::new(
                        format!("body `{name}` is a beam: the view draws its deformed centre line"),
                        Some(n.span.clone()),
                        f.path("shape"),
                    )
                    .help("a beam's `visual` takes `radius` and `colour` (or `shape: none`)"),
                );
                return None;
            }
            Some(shape)
        }
    };
    // The fields each shape takes.
    let allowed: &[&str] = match (beam, shape) {
        (true, _) => &["shape", "radius", "colour"],
        (false, Some(VisualShape::Box)) => &["shape", "size", "at", "colour"],
        (false, Some(VisualShape::Cylinder)) => {
            &["shape", "radius", "length", "axis", "at", "colour"]
        }
        (false, Some(VisualShape::Sphere)) => &["shape", "radius", "at", "colour"],
        (false, Some(VisualShape::None)) => &["shape"],
        (false, None) => &["shape", "at", "colour"],
    };
    let kind = match (beam, shape) {
        (true, _) => "a beam's".to_string(),
        (_, Some(s)) => format!("a `{}`", s.name()),
        (_, None) => "a default".to_string(),
    };
    let mut ok = true;
    for &(key, value, _) in f.entries() {
        if !allowed.contains(&key) {
            let help = match shape {
                None if !beam => {
                    "give a `shape` (`box`, `cylinder`, `sphere`) to set its size".into()
                }
                _ => format!("{kind} visual takes {}", list(allowed)),
            };
            b.err(
                ModelError::new(
                    format!("{kind} visual has no `{key}`"),
                    Some(value.span.clone()),
                    f.path(key),
                )
                .help(help),
            );
            ok = false;
        }
    }
    let mut size = Vec::new();
    let mut sizes = |b: &mut Builder, key: &str, n: usize| -> bool {
        let Some(y) = f.get(key) else {
            b.err(ModelError::new(
                format!("{kind} visual needs `{key}`"),
                Some(f.node.span.clone()),
                f.path(key),
            ));
            return false;
        };
        let formulas: Option<Vec<Formula>> = if n == 1 {
            b.r.formula(y, &f.path(key)).map(|x| vec![x])
        } else {
            b.r.formulas(y, &f.path(key), n)
        };
        let Some(formulas) = formulas else {
            return false;
        };
        for fm in &formulas {
            let Some(e) = b.positive(fm, &format!("the visual's `{key}` of `{name}`")) else {
                return false;
            };
            size.push(e);
        }
        true
    };
    match (beam, shape) {
        (false, Some(VisualShape::Box)) => ok &= sizes(b, "size", 3),
        (false, Some(VisualShape::Cylinder)) => {
            ok &= sizes(b, "radius", 1);
            ok &= sizes(b, "length", 1);
        }
        (false, Some(VisualShape::Sphere)) => ok &= sizes(b, "radius", 1),
        (true, _) if f.get("radius").is_some() => ok &= sizes(b, "radius", 1),
        _ => {}
    }
    let axis = match f.get("axis") {
        Some(y) => Some(b.axis_index(y, &f.path("axis"))?),
        None => None,
    };
    let at = match f.get("at") {
        Some(y) => Some(b.vec3(y, &f.path("at"), Scope::Params)?),
        None => None,
    };
    let colour = match f.entries().iter().find(|e| e.0 == "colour") {
        Some(&(_, key, y)) => Some(colour(b, y, key.span.clone(), &f.path("colour"))?),
        None => None,
    };
    ok.then_some(Visual {
        shape,
        size,
        at,
        axis,
        colour,
    })
}

/// `a`, `b` and `c`, each quoted.
fn list(keys: &[&str]) -> String {
    let q: Vec<String> = keys.iter().map(|k| format!("`{k}`")).collect();
    match q.split_last() {
        Some((last, [])) => last.clone(),
        Some((last, rest)) => format!("{} and {last}", rest.join(", ")),
        None => String::new(),
    }
}

/// A colour: `#rrggbb`, `#rgb` or one of [`COLOURS`] (`key`: where its field is named).
fn colour(b: &mut Builder, y: &Yaml, key: Span, path: &str) -> Option<[u8; 3]> {
    let text = b.r.text(y, path)?;
    let t = text.trim();
    let hex = |s: &str| u8::from_str_radix(s, 16).ok();
    let parsed = match t.strip_prefix('#') {
        Some(h) if h.len() == 6 && h.is_ascii() => {
            (|| Some([hex(&h[0..2])?, hex(&h[2..4])?, hex(&h[4..6])?]))()
        }
        Some(h) if h.len() == 3 && h.is_ascii() => (|| {
            Some([
                hex(&h[0..1])? * 17,
                hex(&h[1..2])? * 17,
                hex(&h[2..3])? * 17,
            ])
        })(),
        Some(_) => None,
        None => COLOURS.iter().find(|c| c.0 == t).map(|c| c.1),
    };
    if parsed.is_none() && t.is_empty() {
        b.err(
            ModelError::new("the colour is empty", Some(key), path)
                .help("a `#` starts a YAML comment: quote the colour, `colour: \"#d08030\"`"),
        );
        return None;
    }
    if parsed.is_none() {
        let names: Vec<&str> = COLOURS.iter().map(|c| c.0).collect();
        b.err(
            ModelError::new(format!("`{t}` is not a colour"), Some(y.span.clone()), path).help(
                format!(
                    "write `#rrggbb` (quoted: \"#d08030\"), `#rgb`, or one of {}",
                    names.join(", ")
                ),
            ),
        );
    }
    parsed
}
