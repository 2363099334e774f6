"""``kanegen.modes`` and ``kanegen.tune`` report what ``kanegen modes --json`` and
``kanegen tune --json`` do."""

from __future__ import annotations

import numpy as np
import pytest

import kanegen
from conftest import cli_json


def test_modes_of_system_a_match_the_cli() -> None:
    ours = kanegen.modes("bian2017")
    theirs = cli_json("modes", "bian2017")
    np.testing.assert_array_equal(ours["frequencies_hz"], [m["hz"] for m in theirs["undamped"]])
    np.testing.assert_array_equal(ours["stiffness"], theirs["stiffness"])
    assert ours["free"] == theirs["free"] and ours["locked"] == theirs["locked"]
    assert isinstance(ours["mass"], np.ndarray) and ours["mass"].shape == (2, 2)


def test_modes_of_system_b_with_options_match_the_cli() -> None:
    ours = kanegen.modes(
        "soft_capture_2joint", at={"ax1": 0.1, "sz1_d": 0.2}, parameters={"c": 1.0}, lock=["x0", "y0", "z0"]
    )
    theirs = cli_json(
        "modes", "soft_capture_2joint", "--at", "ax1=0.1,sz1_d=0.2", "--set", "c=1.0", "--lock", "x0,y0,z0"
    )
    np.testing.assert_array_equal(ours["frequencies_hz"], [np.nan if m["hz"] is None else m["hz"] for m in theirs["undamped"]])
    assert [d["zeta"] for d in ours["damped"]] == [d["zeta"] for d in theirs["damped"]]
    np.testing.assert_array_equal(ours["state_space"]["a"], theirs["state_space"]["a"])


def test_modes_of_a_bound_model_use_its_parameters() -> None:
    b = kanegen.load("bian2017").bind(k=20.0)
    ours = kanegen.modes(b)
    theirs = cli_json("modes", "bian2017", "--set", "k=20.0")
    np.testing.assert_array_equal(ours["frequencies_hz"], [m["hz"] for m in theirs["undamped"]])
    assert ours["frequencies_hz"][1] != kanegen.modes("bian2017")["frequencies_hz"][1]


def test_modes_on_the_generic_solver() -> None:
    ours = kanegen.modes(kanegen.load("bian2017", solver="generic"))
    assert ours["solver"] == "generic"
    theirs = cli_json("modes", "bian2017", "--solver", "generic")
    np.testing.assert_array_equal(ours["frequencies_hz"], [m["hz"] for m in theirs["undamped"]])


def test_tune_matches_the_cli() -> None:
    ours = kanegen.tune("bian2017", "k", ratio="1:2")
    theirs = cli_json("tune", "bian2017", "--ratio", "1:2", "--param", "k")
    assert ours["value"] == theirs["value"]
    np.testing.assert_array_equal(ours["frequencies"], theirs["frequencies"])
    ours = kanegen.tune("bian2017", "k", frequency=2.5, mode=2, range=(1.0, 100.0), root="smallest")
    theirs = cli_json(
        "tune", "bian2017", "--frequency", "2.5", "--mode", "2", "--param", "k", "--range", "1.0..100.0", "--root", "smallest"
    )
    assert ours["value"] == theirs["value"]
    assert ours["achieved_hz"] == pytest.approx(2.5, rel=1e-9)


def test_tune_errors_are_the_cli_messages() -> None:
    with pytest.raises(kanegen.KanegenError, match="give one of --ratio p:q and --frequency F"):
        kanegen.tune("bian2017", "k")
    with pytest.raises(kanegen.KanegenError, match="unknown parameter `kk` of model `bian2017`"):
        kanegen.tune("bian2017", "kk", ratio="1:2")
