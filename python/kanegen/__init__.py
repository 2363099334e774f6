"""kanegen from Python: Kane's equations of multibody systems on NumPy arrays.

Every built-in model runs on its generated (emitted, compiled) Rust code, any other model
file on the numeric solver, both behind one interface:

>>> import numpy as np, kanegen
>>> m = kanegen.load("double_pendulum")
>>> b = m.bind(l1=1.0)
>>> b.qdd(0.0, [0.1, 0.2], [0.0, 0.0]).shape
(2,)

A batch is a 2-D array with one state a row; the loop over it runs in Rust without the
GIL. ``Bound.rhs()`` is a native right-hand side for ``scipy.integrate.solve_ivp``.
``simulate`` runs a scenario (a file or a mapping), ``modes`` and ``tune`` are the command
line's ``kanegen modes`` and ``kanegen tune``. Errors are :class:`KanegenError` (a
``ValueError``) with the command line's message.
"""

from __future__ import annotations

import json
import os
from typing import Any, Dict, List, Mapping, Optional, Sequence, Tuple, Union

import numpy as np

from . import _native
from ._native import Bound, KanegenError, Model, Rhs, models

__all__ = [
    "Bound",
    "KanegenError",
    "Model",
    "Rhs",
    "SimulationError",
    "SimulationResult",
    "load",
    "models",
    "modes",
    "simulate",
    "tune",
]

PathLike = Union[str, "os.PathLike[str]"]
ModelArg = Union[str, "os.PathLike[str]", Model, Bound]


def load(model: PathLike, solver: Optional[str] = None) -> Model:
    """Loads a model: a built-in model's name (see :func:`models`) or a model file's path.

    ``solver`` is ``None`` (the generated code of a built-in model, the numeric solver for
    any other file), ``"generated"`` or ``"generic"`` (the numeric solver, also for a
    built-in model). A bad file raises :class:`KanegenError` naming the file, line, column
    and field.
    """
    return _native.load(os.fspath(model), solver)


class SimulationResult(Dict[str, np.ndarray]):
    """The sampled outputs of a run: column name → 1-D array (``t`` first, then each output
    of the scenario, as the CSV of ``kanegen simulate``), so ``pandas.DataFrame(result)``
    is the CSV's table. The rest of the report is in attributes."""

    scenario: str
    """The scenario's name (its file's stem)."""
    model: str
    """The model's name."""
    solver: str
    """Which solver ran it (``generated`` or ``generic``)."""
    units: Dict[str, str]
    """Each output's unit (empty when unknown)."""
    summary: Any
    """The summary, as the ``summary`` of ``kanegen simulate --json``."""
    counts: Dict[str, int]
    """Integrator counters: ``accepted``, ``rejected`` steps and ``evaluations``."""
    tuned: Optional[Dict[str, Any]]
    """``{"parameter", "value"}`` when the scenario has a ``tune`` section."""
    error: Optional[str]
    """Why the run stopped early (``None`` when it ran to the end)."""


class SimulationError(KanegenError):
    """A run that stopped early; ``result`` holds what it computed up to then."""

    def __init__(self, message: str, result: SimulationResult) -> None:
        super().__init__(message)
        self.result = result


def _number(v: Any) -> str:
    return repr(float(v))


def simulate(
    scenario: Union[PathLike, Mapping[str, Any]],
    solver: Optional[str] = None,
    *,
    name: str = "scenario",
    overrides: Optional[Mapping[str, float]] = None,
    **parameters: float,
) -> SimulationResult:
    """Runs a scenario, as ``kanegen simulate`` does, and returns its outputs.

    ``scenario`` is a scenario file's path (a bare name ``NAME`` stands for
    ``scenarios/NAME.yaml`` in the current folder) or a mapping with the fields of a
    scenario file (``model``, ``duration``, ``initial``, ``outputs``, ...; a model path in
    it is relative to the current folder, and ``name`` names the run). Parameter values
    given as keywords (or in ``overrides``) override the scenario's, as ``kanegen
    optimize`` and ``sweep`` set them. A run that stops early raises
    :class:`SimulationError` carrying the partial result.
    """
    values: Dict[str, float] = dict(overrides or {})
    values.update(parameters)
    pairs = [(k, float(v)) for k, v in values.items()]
    if isinstance(scenario, Mapping):
        text = json.dumps(dict(scenario), allow_nan=False)
        raw = _native.simulate_raw(
            text=text, origin=f"{name}.yaml", solver=solver, overrides=pairs
        )
    else:
        raw = _native.simulate_raw(path=os.fspath(scenario), solver=solver, overrides=pairs)
    result = SimulationResult()
    result["t"] = raw["t"]
    rows = raw["rows"]
    for i, column in enumerate(raw["names"]):
        result[column] = np.ascontiguousarray(rows[:, i])
    result.scenario = raw["scenario"]
    result.model = raw["model"]
    result.solver = raw["solver"]
    result.units = dict(zip(raw["names"], raw["units"])) if raw["units"] else {}
    result.summary = json.loads(raw["summary"])
    result.counts = dict(raw["counts"])
    tuned = raw["tuned"]
    result.tuned = None if tuned is None else {"parameter": tuned[0], "value": tuned[1]}
    result.error = raw["error"]
    if result.error is not None:
        raise SimulationError(f"the run stopped at {result.error}", result)
    return result


def _model_arg(
    model: ModelArg, solver: Optional[str], parameters: Optional[Mapping[str, float]]
) -> Tuple[str, Optional[str], List[str]]:
    """The command line's model argument, solver and ``--set`` of a model argument."""
    sets: Dict[str, float] = {}
    if isinstance(model, Bound):
        sets.update(model.parameters)
        model = model.model
    if isinstance(model, Model):
        if solver is None:
            solver = model.solver
        model = model.argument
    sets.update(parameters or {})
    return os.fspath(model), solver, [f"{k}={_number(v)}" for k, v in sets.items()]


def _assignments(values: Optional[Mapping[str, float]]) -> List[str]:
    return [f"{k}={_number(v)}" for k, v in (values or {}).items()]


def _lock(lock: Union[None, str, Sequence[str]]) -> Optional[str]:
    if lock is None or isinstance(lock, str):
        return lock
    return ",".join(lock) if len(lock) else "none"


def _arrays(doc: Dict[str, Any], keys: Sequence[str]) -> None:
    for k in keys:
        if k in doc:
            doc[k] = np.array(doc[k], dtype=float)


def modes(
    model: ModelArg,
    at: Optional[Mapping[str, float]] = None,
    lock: Union[None, str, Sequence[str]] = None,
    parameters: Optional[Mapping[str, float]] = None,
    inputs: Optional[Mapping[str, float]] = None,
    t: float = 0.0,
    solver: Optional[str] = None,
) -> Dict[str, Any]:
    """Linearizes about a state: ``kanegen modes --json`` as a dict.

    ``model`` is a name, a path, a :class:`Model` or a :class:`Bound` (its parameter
    values are used). ``at`` gives coordinates and rates (``NAME_d``) by name (the others
    are 0), ``lock`` the locked coordinates (``None``: those without stiffness; ``[]``:
    none), ``parameters`` and ``inputs`` values by name. The matrices (``mass``,
    ``damping``, ``stiffness``, ``input``, ``state_space["a"]``/``["b"]``) and
    ``accelerations``, ``q``, ``qd`` are NumPy arrays; ``frequencies_hz`` (the undamped
    natural frequencies, NaN for an unstable mode) is added.
    """
    arg, solver, sets = _model_arg(model, solver, parameters)
    text = _native.modes_json(
        arg,
        at=_assignments(at),
        lock=_lock(lock),
        set=sets,
        inputs=_assignments(inputs),
        t=float(t),
        solver=solver,
    )
    doc: Dict[str, Any] = json.loads(text)
    _arrays(doc, ["mass", "damping", "stiffness", "input", "accelerations", "q", "qd"])
    if "state_space" in doc:
        _arrays(doc["state_space"], ["a", "b"])
    doc["frequencies_hz"] = np.array(
        [np.nan if m["hz"] is None else m["hz"] for m in doc["undamped"]], dtype=float
    )
    return doc


def tune(
    model: ModelArg,
    param: str,
    ratio: Optional[str] = None,
    frequency: Optional[float] = None,
    mode: Optional[int] = None,
    pair: Union[None, str, Sequence[int]] = None,
    range: Union[None, str, Sequence[float]] = None,
    root: str = "largest",
    at: Optional[Mapping[str, float]] = None,
    lock: Union[None, str, Sequence[str]] = None,
    parameters: Optional[Mapping[str, float]] = None,
    inputs: Optional[Mapping[str, float]] = None,
    t: float = 0.0,
    solver: Optional[str] = None,
) -> Dict[str, Any]:
    """Tunes a parameter: ``kanegen tune --json`` as a dict.

    Give ``ratio`` (``"1:2"``: ``w2 = 2 w1`` for the ``pair`` of frequencies, 1-based,
    default ``(1, 2)``) or ``frequency`` (Hz, for the natural frequency ``mode``, 1-based,
    default 1). ``range`` is ``(lo, hi)`` or ``"LO..HI"``, ``root`` ``"largest"`` or
    ``"smallest"``; the state and locks as for :func:`modes`. ``value`` is the tuned value,
    ``frequencies`` (rad/s) a NumPy array.
    """
    arg, solver, sets = _model_arg(model, solver, parameters)
    if pair is not None and not isinstance(pair, str):
        pair = ",".join(str(int(i)) for i in pair)
    if range is not None and not isinstance(range, str):
        lo, hi = range
        range = f"{_number(lo)}..{_number(hi)}"
    text = _native.tune_json(
        arg,
        param,
        ratio=ratio,
        frequency=None if frequency is None else float(frequency),
        mode=mode,
        pair=pair,
        range=range,
        root=root,
        at=_assignments(at),
        lock=_lock(lock),
        set=sets,
        inputs=_assignments(inputs),
        t=float(t),
        solver=solver,
    )
    doc: Dict[str, Any] = json.loads(text)
    _arrays(doc, ["frequencies", "roots"])
    return doc
