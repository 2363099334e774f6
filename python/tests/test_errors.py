"""Bad input raises a ``ValueError`` (``kanegen.KanegenError``) with the command line's
message; nothing panics across the boundary."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import kanegen
from conftest import ROOT


def test_a_bad_model_file_names_file_line_and_field(tmp_path: Path) -> None:
    path = tmp_path / "bad.yaml"
    text = (ROOT / "models" / "double_pendulum.yaml").read_text()
    path.write_text(text.replace("    mass: m2\n", "    mass: m2\n    mas: 3\n"))
    with pytest.raises(ValueError) as caught:
        kanegen.load(str(path))
    message = str(caught.value)
    line = text.splitlines().index("    mass: m2") + 2
    assert "unknown field `mas` in `bodies[1]`" in message
    assert f"{path}:{line}:5" in message
    assert "field: bodies[1].mas" in message


def test_shipped_bad_models_raise() -> None:
    for path in sorted((ROOT / "tests" / "bad_models" / "models").glob("*.yaml"))[:12]:
        with pytest.raises(kanegen.KanegenError, match="error"):
            kanegen.load(str(path))


def test_unknown_names() -> None:
    with pytest.raises(kanegen.KanegenError, match="unknown model `nope`; built-in models: bian2017"):
        kanegen.load("nope")
    with pytest.raises(kanegen.KanegenError, match="unknown solver `fast`; solvers: generated, generic"):
        kanegen.load("bian2017", solver="fast")
    with pytest.raises(kanegen.KanegenError, match="cannot read model file `missing.yaml`"):
        kanegen.load("missing.yaml")
    m = kanegen.load("bian2017")
    with pytest.raises(kanegen.KanegenError, match="unknown parameter `kk` of model `bian2017`; parameters: l1, m1"):
        m.bind(kk=1.0)
    with pytest.raises(kanegen.KanegenError, match="unknown input `tau3` of model `bian2017`; inputs: tau1, tau2"):
        m.bind().qdd(0.0, np.zeros(4), np.zeros(4), {"tau3": 1.0})
    with pytest.raises(kanegen.KanegenError, match="cannot read scenario `scenarios/nope.yaml`"):
        kanegen.simulate("nope")


def test_invalid_parameter_values() -> None:
    m = kanegen.load("bian2017")
    with pytest.raises(kanegen.KanegenError, match="with m1=-1 the model `bian2017` is not valid"):
        m.bind(m1=-1.0)
    with pytest.raises(kanegen.KanegenError, match="not a finite number"):
        m.bind(k=float("nan"))


def test_wrong_sizes_and_shapes() -> None:
    b = kanegen.load("bian2017").bind()
    with pytest.raises(kanegen.KanegenError, match=r"q has 3 values but the model has 4 \(q1, q2, u1, s\)"):
        b.mass_matrix(np.zeros(3))
    with pytest.raises(kanegen.KanegenError, match="u has 5 values"):
        b.qdd(0.0, np.zeros(4), np.zeros(5))
    with pytest.raises(kanegen.KanegenError, match="q has 3 rows but u has 2"):
        b.qdd(0.0, np.zeros((3, 4)), np.zeros((2, 4)))
    with pytest.raises(kanegen.KanegenError, match="shape"):
        b.mass_matrix(np.zeros((2, 2, 4)))
    with pytest.raises(kanegen.KanegenError, match="not an array of numbers"):
        b.mass_matrix(["a", "b", "c", "d"])
    with pytest.raises(kanegen.KanegenError, match="t has 2 rows but q has 3"):
        b.qdd([0.0, 1.0], np.zeros((3, 4)), np.zeros(4))


def test_modes_errors() -> None:
    with pytest.raises(kanegen.KanegenError, match="--at: `zz` is neither a coordinate of model `bian2017`"):
        kanegen.modes("bian2017", at={"zz": 1.0})
    with pytest.raises(ValueError, match="--lock: unknown coordinate `zz`"):
        kanegen.modes("bian2017", lock=["zz"])
