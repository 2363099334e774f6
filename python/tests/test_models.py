"""Every built-in model loads with the right names and sizes; values agree with
``kanegen eval --json`` for System A, System B and a model file on the numeric solver."""

from __future__ import annotations

import json
import shutil
from pathlib import Path
from typing import Dict, List, Optional

import numpy as np
import pytest

import kanegen
from conftest import ROOT, cli, cli_json, vector


def test_models_are_the_cli_list() -> None:
    listed = cli_json("list")["models"]
    assert kanegen.models() == [m["name"] for m in listed]
    for entry in listed:
        m = kanegen.load(entry["name"])
        assert m.name == entry["name"]
        assert m.solver == "generated"
        assert m.origin == entry["origin"]


@pytest.mark.parametrize("name", kanegen.models())
def test_every_model_loads_and_evaluates(name: str) -> None:
    m = kanegen.load(name)
    nq, n, ni = len(m.coordinates), len(m.speeds), len(m.inputs)
    assert nq >= n > 0
    assert m.speeds_are_rates == (m.speeds == m.coordinates)
    assert list(m.parameters) == list(m.parameters.keys())
    b = m.bind()
    assert b.parameters == m.parameters
    q, u = np.zeros(nq), np.zeros(n)
    if name == "four_bar":
        # Its loop does not close at q = 0: a state near an assembly.
        q[0] = 0.5
    mm = b.mass_matrix(q)
    assert mm.shape == (n, n)
    np.testing.assert_allclose(mm, mm.T, rtol=1e-12, atol=1e-12)
    assert b.forcing(0.0, q, u).shape == (n,)
    assert np.all(np.isfinite(b.qdd(0.0, q, u, np.zeros(ni))))
    assert isinstance(b.kinetic_energy(q, u), float)
    assert isinstance(b.potential_energy(q), float)
    assert b.point_positions(q).shape == (len(m.points), 3)
    assert b.point_velocities(q, u).shape == (len(m.points), 3)
    assert b.body_rotations(q).shape == (len(m.bodies), 3, 3)
    assert b.kinematics(q, u).shape == (nq,)
    k, c = b.linearization(0.0, q, u)
    assert k.shape == (n, nq) and c.shape == (n, n)
    assert b.input_matrix(0.0, q, u).shape == (n, ni)
    assert b.dependent_speeds(0.0, q, u).shape == (len(m.dependent_speeds),)


def states(n: int, nq: int, nu: int, seed: int) -> List[tuple]:
    rng = np.random.default_rng(seed)
    return [(rng.uniform(-0.3, 0.3, nq), rng.uniform(-0.5, 0.5, nu)) for _ in range(n)]


def check_against_cli(
    arg: str,
    solver: Optional[str] = None,
    params: Optional[Dict[str, float]] = None,
    inputs: Optional[Dict[str, float]] = None,
    t: float = 0.0,
    rtol: float = 1e-12,
) -> None:
    m = kanegen.load(arg, solver)
    b = m.bind(params or {})
    nq, n = len(m.coordinates), len(m.speeds)
    x = np.array([(inputs or {}).get(name, 0.0) for name in m.inputs])
    flags: List[str] = ["--t", repr(t)]
    for k, v in (params or {}).items():
        flags += ["--set", f"{k}={v!r}"]
    for k, v in (inputs or {}).items():
        flags += ["--input", f"{k}={v!r}"]
    if solver:
        flags += ["--solver", solver]
    for q, u in states(3, nq, n, seed=len(arg)):
        out = cli_json("eval", arg, "--q", vector(q), "--qd", vector(u), *flags)
        assert out["solver"] == m.solver
        scale = 1.0 + np.abs(np.array(out["qdd"])).max()
        np.testing.assert_allclose(b.mass_matrix(q), out["mass_matrix"], rtol=rtol, atol=rtol)
        np.testing.assert_allclose(b.forcing(t, q, u, x), out["forcing"], rtol=rtol, atol=rtol * scale)
        np.testing.assert_allclose(b.qdd(t, q, u, inputs), out["qdd"], rtol=rtol, atol=rtol * scale)


@pytest.mark.parametrize("name", ["bian2017", "bian2017_no_absorber"])
def test_system_a_agrees_with_the_cli(name: str) -> None:
    check_against_cli(name)
    check_against_cli(name, params={"EI2": 9.5, "mB": 0.25}, inputs={"tau1": 0.3, "tau2": -0.2}, t=0.5)


@pytest.mark.parametrize("name", ["soft_capture_2joint", "soft_capture_3joint"])
def test_system_b_agrees_with_the_cli(name: str) -> None:
    check_against_cli(name)
    check_against_cli(name, params={"c": 1.0, "k_rot": 12.0}, inputs={"Fx": 50.0, "Mz": -2.0})


def test_quaternion_model_agrees_with_the_cli() -> None:
    # Unit quaternions are normalized first, as the command line does.
    check_against_cli("soft_capture_2joint_quat", inputs={"Fy": 5.0})


def test_generic_solver_of_a_built_in_agrees_with_the_cli() -> None:
    check_against_cli("bian2017", solver="generic", rtol=1e-9)
    check_against_cli("soft_capture_2joint", solver="generic", inputs={"Fz": 3.0}, rtol=1e-9)


def test_a_model_file_runs_on_the_numeric_solver(tmp_path: Path) -> None:
    path = tmp_path / "my_pendulum.yaml"
    text = (ROOT / "models" / "double_pendulum.yaml").read_text()
    path.write_text(text.replace("m2: 1.0", "m2: 1.5"))
    m = kanegen.load(str(path))
    assert m.solver == "generic" and m.name == "my_pendulum"
    assert m.parameters["m2"] == 1.5
    check_against_cli(str(path), params={"l2": 0.8}, inputs={"tau2": 0.1})
    # The same equations as the generated code at the same parameters.
    g = kanegen.load("double_pendulum").bind(m2=1.5, l2=0.8)
    b = m.bind({"l2": 0.8})
    q, u = np.array([0.3, -0.4]), np.array([0.2, 0.1])
    np.testing.assert_allclose(b.qdd(0.0, q, u), g.qdd(0.0, q, u), rtol=1e-10)
    # A path object works too.
    assert kanegen.load(path).name == "my_pendulum"


def test_energies_and_points_agree_with_the_generic_solver() -> None:
    for name in ["bian2017", "soft_capture_2joint"]:
        gen = kanegen.load(name).bind()
        num = kanegen.load(name, solver="generic").bind()
        m = gen.model
        for q, u in states(2, len(m.coordinates), len(m.speeds), seed=7):
            assert gen.kinetic_energy(q, u) == pytest.approx(num.kinetic_energy(q, u), rel=1e-10)
            assert gen.potential_energy(q) == pytest.approx(num.potential_energy(q), rel=1e-10, abs=1e-12)
            np.testing.assert_allclose(gen.point_positions(q), num.point_positions(q), rtol=1e-10, atol=1e-12)
            np.testing.assert_allclose(gen.point_velocities(q, u), num.point_velocities(q, u), rtol=1e-10, atol=1e-12)
            kg, cg = gen.linearization(0.0, q, u)
            kn, cn = num.linearization(0.0, q, u)
            scale = 1.0 + np.abs(kg).max()
            np.testing.assert_allclose(kg, kn, rtol=1e-5, atol=1e-6 * scale)
            np.testing.assert_allclose(cg, cn, rtol=1e-5, atol=1e-6 * (1.0 + np.abs(cg).max()))


def test_kinetic_energy_is_half_u_m_u() -> None:
    b = kanegen.load("soft_capture_2joint").bind()
    for q, u in states(3, 14, 14, seed=3):
        assert b.kinetic_energy(q, u) == pytest.approx(0.5 * u @ b.mass_matrix(q) @ u, rel=1e-12)


def test_a_loop_that_cannot_be_assembled_gives_nan() -> None:
    # The command line refuses such a state; arrays get NaN (row by row in a batch).
    b = kanegen.load("four_bar").bind()
    q = np.array([[0.0, 0.0, 0.0], [0.5, 0.0, 0.0]])
    n = b.normalize(q)
    assert np.isnan(n[0, 1:]).all()
    out = cli_json("eval", "four_bar", "--q", "0.5,0,0")
    np.testing.assert_allclose(n[1], out["q"], rtol=1e-12)
    a = b.qdd(0.0, q, [0.0])
    assert np.isnan(a[0]).all()
    np.testing.assert_allclose(a[1], out["qdd"], rtol=1e-12)
