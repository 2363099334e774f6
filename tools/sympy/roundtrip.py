"""The round trip of `tests/all/sympy_export.rs`: reads the cases (JSON on stdin: a list of
{"name", "document", "cases": [{"t", "q", "u", "inputs", "params"}]}, `u` the independent
speeds), parses each document with SymPy (kanegen_sympy.load), lambdifies its equations and
prints, one JSON line per model, {"name", "seconds", "cases": [{"M" (row-major), "f",
"kinematics", "dependent", "kinetic", "potential"}]}. For a document of at most
INLINE_LIMIT temporaries, the first case also has "M_inline" and "f_inline": M and f as
load() gives them by default (temporaries written in, the constants' definitions
substituted), evaluated by substituting the numbers.

With --check-sympy it only imports sympy and numpy (exit status 0 when they are there).
With --functions it reads instead a list of {"args", "definition", "points"} (the
document's `functions` entries with argument tuples) and prints, one JSON line each, the
values of the definition at the points, as load() reads it.
"""

import json
import os
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

if "--check-sympy" in sys.argv:
    import numpy  # noqa: F401
    import sympy

    print(sympy.__version__)
    sys.exit(0)

import numpy as np  # noqa: E402

import sympy  # noqa: E402

import kanegen_sympy  # noqa: E402


def flat(v):
    return [float(x) for x in np.asarray(v, dtype=float).ravel()]


INLINE_LIMIT = 60


def inline_values(job, case, speeds):
    """M and f from load(constants="definitions") (the temporaries written in), evaluated
    by substituting the case's numbers."""
    m = kanegen_sympy.load(job["document"], constants="definitions")
    values = dict(zip([m["t"], *m["q"], *m["u"], *m["inputs"], *m["parameters"]],
                      [case["t"], *case["q"], *speeds, *case["inputs"], *case["params"]]))
    values = {k: sympy.Float(v, 17) for k, v in values.items()}
    ev = lambda e: float(e.xreplace(values).evalf(17))  # noqa: E731
    return [ev(x) for x in m["M"]], [ev(x) for x in m["f"]]


def main():
    jobs = json.load(sys.stdin)
    for job in jobs:
        start = time.time()
        m = kanegen_sympy.load(job["document"], constants="symbols", temporaries="symbols")
        doc = m["doc"]
        _, dep_fn = kanegen_sympy.numeric(m, ("dependent_speeds",))
        _, fn = kanegen_sympy.numeric(
            m, ("M", "f", "kinematics", "kinetic_energy", "potential_energy")
        )
        independent = [i for i, s in enumerate(doc["speeds"]) if not s["dependent"]]
        dependent = [i for i, s in enumerate(doc["speeds"]) if s["dependent"]]
        out = []
        for n, c in enumerate(job["cases"]):
            speeds = [0.0] * len(doc["speeds"])
            for i, v in zip(independent, c["u"]):
                speeds[i] = v
            args = lambda: [c["t"], *c["q"], *speeds, *c["inputs"], *c["params"]]  # noqa: E731
            dep = flat(dep_fn(*args())[0]) if dependent else []
            for i, v in zip(dependent, dep):
                speeds[i] = v
            mm, f, kin, ke, pe = fn(*args())
            extra = {}
            if n == 0 and len(doc["temporaries"]) <= INLINE_LIMIT:
                extra["M_inline"], extra["f_inline"] = inline_values(job, c, speeds)
            out.append(
                {
                    **extra,
                    "M": flat(mm),
                    "f": flat(f),
                    "kinematics": flat(kin),
                    "dependent": dep,
                    "kinetic": float(np.asarray(ke, dtype=float).ravel()[0]),
                    "potential": float(np.asarray(pe, dtype=float).ravel()[0]),
                }
            )
        print(json.dumps({"name": job["name"], "seconds": time.time() - start, "cases": out}))
        sys.stdout.flush()


def functions():
    for job in json.load(sys.stdin):
        doc = {"format": "kanegen-sympy", "symbols": {"t": "time"}, "functions": [dict(job, name="g")],
               "constants": [], "temporaries": [], "time": "t", "coordinates": [],
               "speeds": [], "independent_speeds": [], "independent_speed_rates": [],
               "parameters": [], "inputs": [], "mass_matrix": [], "forcing": [],
               "kinematics": [], "dependent_speeds": [], "configuration_constraints": [],
               "kinetic_energy": "0", "potential_energy": "0", "model": "functions"}
        g = kanegen_sympy.load(doc)["functions"]["g"]
        values = [float(g(*[sympy.Float(x, 17) for x in p]).evalf(17)) for p in job["points"]]
        print(json.dumps(values))


if "--functions" in sys.argv:
    functions()
else:
    main()
