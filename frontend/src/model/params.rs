//! The names bound before the bodies: parameters (constants with their defaults), inputs,
//! and locked coordinates (replaced by their values everywhere).

use super::Param;
use super::builder::{Builder, Scope, eval_at};
use crate::diagnostics::ModelError;
use crate::schema::{Name, join};
use crate::symbolic::SymbolKind;
use crate::yaml::Yaml;

/// `parameters`: constants only, bound by name; an override replaces the file's value.
pub(super) fn read_parameters(b: &mut Builder, y: &Yaml) {
    let Some(entries) = b.r.map_any(y, "parameters") else {
        return;
    };
    for (k, key, v) in entries {
        let path = join("parameters", &k);
        let Some(n) = b.r.name(&key, &path) else {
            continue;
        };
        if !b.claim(&n, "parameter") {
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

/// `inputs`: a list of names.
pub(super) fn read_inputs(b: &mut Builder, y: &Yaml) {
    let Some(items) = b.r.list(y, "inputs") else {
        return;
    };
    for (i, item) in items.iter().enumerate() {
        if let Some(n) = b.r.name(item, &format!("inputs[{i}]"))
            && b.claim(&n, "input")
        {
            let s = b.arena.symbol(&n.text, SymbolKind::Input(b.inputs.len()));
            b.inputs.push((n.text.clone(), s));
            b.input_syms.insert(n.text.clone(), s);
        }
    }
}

/// `locked`: coordinate names with their values (formulas of parameters), which replace
/// them everywhere. Returns the names as written, checked against the joints later.
pub(super) fn read_locked(b: &mut Builder, y: &Yaml) -> Vec<Name> {
    let mut names = Vec::new();
    let Some(fields) = b.r.map_any(y, "locked") else {
        return names;
    };
    for (k, key, v) in fields {
        let path = join("locked", &k);
        let Some(n) = b.r.name(&key, &path) else {
            continue;
        };
        if !b.claim(&n, "coordinate") {
            continue;
        }
        // A value in error still locks the name (as 0, the error stops the build), so
        // the joint's coordinate of that name is not claimed a second time.
        let value =
            b.r.formula(&v, &path)
                .and_then(|f| b.value(&f, Scope::Params));
        let value = value.unwrap_or_else(|| b.arena.zero());
        b.locked.insert(k.clone(), value);
        names.push(n);
    }
    names
}

#[cfg(test)]
mod tests {
    use super::super::{load, load_err, load_ok};

    const PENDULUM: &str = "parameters: {m: 2, l: m/4}\ninputs: [tau, F]\nlocked: {}\nbodies:\n  - {name: b, mass: m, inertia: [1, 1, 1]}\njoints:\n  - {name: j, kind: revolute, parent: ground, child: b, coordinate: q}\n";

    #[test]
    fn parameters_and_inputs_are_read_in_file_order() {
        let m = load_ok(&PENDULUM.replace("l: m/4", "l: 2/4"));
        let params: Vec<(&str, f64)> = m
            .params
            .iter()
            .map(|p| (p.name.as_str(), p.default))
            .collect();
        assert_eq!(params, [("m", 2.0), ("l", 0.5)]);
        let inputs: Vec<&str> = m.inputs.iter().map(|i| i.0.as_str()).collect();
        assert_eq!(inputs, ["tau", "F"]);
    }

    #[test]
    fn an_override_replaces_a_default_and_is_checked_like_it() {
        let src = PENDULUM.replace("l: m/4", "l: 0.5");
        let m = super::super::load_with(&src, "test.yaml", &[("l".into(), 3.0)]).unwrap();
        assert_eq!(m.params[1].default, 3.0);
        let err = match super::super::load_with(&src, "test.yaml", &[("m".into(), -1.0)]) {
            Ok(_) => panic!("a negative mass was accepted"),
            Err(e) => e.short(),
        };
        assert!(
            err.contains("mass of body `b` is -1 at the parameters given"),
            "{err}"
        );
        assert!(load(&src, "test.yaml").is_ok());
        let err = load_err(&PENDULUM.replace("l: m/4", "l: 1e400"));
        assert!(
            err.contains("`1e400` is too large for double precision"),
            "{err}"
        );
    }
}
