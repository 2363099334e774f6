"""Read the equations that `kanegen derive MODEL --format sympy` writes into SymPy.

    import kanegen_sympy
    m = kanegen_sympy.load("double_pendulum.json")
    m["M"], m["f"]            # sympy Matrix: M * (rates of the independent speeds) = f
    m["kinematics"]           # q' = N(q) u, one entry per coordinate
    kanegen_sympy.load("bian2017.json", constants="definitions")   # constants substituted

The document format is described in docs/equations.md ("For SymPy"). Only the standard
library and SymPy are needed.
"""

import json

import sympy
from sympy.parsing.sympy_parser import parse_expr, standard_transformations

__all__ = ["load", "read", "parse", "numeric"]


def read(path_or_doc):
    """The document as a dict: from a path, from its JSON text, or a dict as it is."""
    if isinstance(path_or_doc, dict):
        return path_or_doc
    text = str(path_or_doc)
    if text.lstrip().startswith("{"):
        return json.loads(text)
    with open(path_or_doc, encoding="utf-8") as f:
        return json.load(f)


def parse(text, local_dict):
    """One expression of the document, read with SymPy (its names from `local_dict`)."""
    return parse_expr(text, local_dict=local_dict, transformations=standard_transformations)


def load(path_or_doc, constants="symbols", temporaries="inline"):
    """Parse a document into SymPy objects.

    constants:   "symbols" keeps each named constant as its symbol (its definition in
                 result["constants"]); "definitions" substitutes the definitions (in the
                 parameters); "values" substitutes the values at the default parameters.
    temporaries: "inline" writes the shared temporaries into the expressions (as shared
                 SymPy subtrees, so parsing stays fast); "symbols" keeps them as symbols,
                 their definitions in result["temporaries"], in order.

    Returns a dict with: "model", "doc" (the document), "symbols" (name -> Symbol, every
    symbol real), "t", "q" (coordinates), "u" (all speeds), "u_independent" (the speeds of M's columns),
    "ud" (the speeds' rates), "ud_independent" (M * ud_independent = f), "qd" (the coordinates' rates), "parameters" (list of symbols),
    "defaults" ({symbol: default}), "inputs", "functions" (name -> Lambda), "constants"
    ({symbol: definition in parameters}), "constant_values" ({symbol: value at the
    defaults}), "temporaries" ([(symbol, expression)]), "M", "f", "kinematics",
    "dependent_speeds" ({symbol: expression}), "configuration_constraints",
    "kinetic_energy", "potential_energy".
    """
    if constants not in ("symbols", "definitions", "values"):
        raise ValueError("constants is one of 'symbols', 'definitions', 'values'")
    if temporaries not in ("inline", "symbols"):
        raise ValueError("temporaries is one of 'inline', 'symbols'")
    doc = read(path_or_doc)
    if doc.get("format") != "kanegen-sympy":
        raise ValueError("not a kanegen-sympy document (kanegen derive MODEL --format sympy)")
    syms = {name: sympy.Symbol(name, real=True) for name in doc["symbols"]}
    local = dict(syms)
    functions = {}
    for fn in doc["functions"]:
        args = tuple(sympy.Symbol(a, real=True) for a in fn["args"])
        body = parse(fn["definition"], {a.name: a for a in args})
        functions[fn["name"]] = sympy.Lambda(args, body)
    local.update(functions)

    # Each constant's definition in the parameters (an earlier constant substituted).
    defs, values = {}, {}
    def_local = dict(local)
    for c in doc["constants"]:
        s = syms[c["symbol"]]
        defs[s] = parse(c["definition"], def_local)
        values[s] = sympy.Float(c["value"]) if c["value"] is not None else sympy.nan
        def_local[c["symbol"]] = defs[s]
    if constants == "definitions":
        for s, d in defs.items():
            local[s.name] = d
    elif constants == "values":
        for s, v in values.items():
            local[s.name] = v

    temps = []
    for name, text in doc["temporaries"]:
        e = parse(text, local)
        if temporaries == "inline":
            local[name] = e
        else:
            t = sympy.Symbol(name, real=True)
            local[name] = t
            temps.append((t, e))

    def p(text):
        return parse(text, local)

    def sym(name):
        return syms[name]

    return {
        "model": doc["model"],
        "doc": doc,
        "symbols": syms,
        "t": sym(doc["time"]),
        "q": sympy.Matrix([sym(c["symbol"]) for c in doc["coordinates"]]),
        "qd": sympy.Matrix([sym(c["rate"]) for c in doc["coordinates"]]),
        "u": sympy.Matrix([sym(s["symbol"]) for s in doc["speeds"]]),
        "u_independent": sympy.Matrix([sym(s) for s in doc["independent_speeds"]]),
        "ud": sympy.Matrix([sym(s["rate"]) for s in doc["speeds"]]),
        "ud_independent": sympy.Matrix([sym(s) for s in doc["independent_speed_rates"]]),
        "parameters": [sym(x["symbol"]) for x in doc["parameters"]],
        "defaults": {sym(x["symbol"]): x["default"] for x in doc["parameters"]},
        "inputs": [sym(x["symbol"]) for x in doc["inputs"]],
        "functions": functions,
        "constants": defs,
        "constant_values": values,
        "temporaries": temps,
        "M": sympy.Matrix([[p(x) for x in row] for row in doc["mass_matrix"]])
        if doc["mass_matrix"]
        else sympy.zeros(0, 0),
        "f": sympy.Matrix([p(x) for x in doc["forcing"]]),
        "kinematics": sympy.Matrix([p(x) for x in doc["kinematics"]]),
        "dependent_speeds": {sym(d["speed"]): p(d["expression"]) for d in doc["dependent_speeds"]},
        "configuration_constraints": [p(x) for x in doc["configuration_constraints"]],
        "kinetic_energy": p(doc["kinetic_energy"]),
        "potential_energy": p(doc["potential_energy"]),
    }


def numeric(path_or_doc, outputs=("M", "f")):
    """A fast numeric function of a document's equations, through `sympy.lambdify`.

    `path_or_doc` is a document (path, text or dict) or what load(...,
    constants="symbols", temporaries="symbols") returned.

    Returns (args, fn): `args` the argument symbols in order (time, the coordinates, all
    speeds, the inputs, the parameters) and `fn(*values)` the list of the `outputs` (each a
    name of `load`'s result: "M", "f", "kinematics", "kinetic_energy", ...) as NumPy values.
    The constants are computed from their definitions and the temporaries in order before
    the outputs (lambdify's `cse` hook), so the expressions are never unfolded into trees.
    The dependent speeds of a constrained model are arguments too: compute them first with
    outputs=("dependent_speeds",) (which do not depend on them).
    """
    if isinstance(path_or_doc, dict) and "temporaries" in path_or_doc and "M" in path_or_doc:
        m = path_or_doc
        if m["temporaries"] == [] and m["doc"]["temporaries"]:
            raise ValueError("numeric needs load(..., temporaries='symbols')")
    else:
        m = load(path_or_doc, constants="symbols", temporaries="symbols")
    args = [m["t"], *m["q"], *m["u"], *m["inputs"], *m["parameters"]]
    pre = list(m["constants"].items()) + m["temporaries"]
    exprs = []
    for name in outputs:
        v = m[name]
        if isinstance(v, dict):
            v = sympy.Matrix(list(v.values()))
        elif isinstance(v, list):
            v = sympy.Matrix(v)
        exprs.append(v)

    def cse(items):
        return pre, items

    fn = sympy.lambdify(args, exprs, modules="numpy", cse=cse)
    return args, fn
