"""The native right-hand side with ``scipy.integrate.solve_ivp``: energy conserved by an
undamped model, the same motion as ``kanegen simulate`` of a shipped scenario, the
vectorized form, and models whose speeds are not their rates."""

from __future__ import annotations

import io

import numpy as np
import pandas as pd
import pytest
from scipy.integrate import solve_ivp

import kanegen
from conftest import cli


def test_undamped_double_pendulum_conserves_energy() -> None:
    b = kanegen.load("double_pendulum").bind()
    rhs = b.rhs()
    y0 = np.array([0.8, -0.5, 0.0, 0.0])
    sol = solve_ivp(rhs, (0.0, 10.0), y0, method="DOP853", rtol=1e-11, atol=1e-12)
    assert sol.success
    q, u = sol.y[: rhs.nq].T, sol.y[rhs.nq :].T
    energy = b.kinetic_energy(q, u) + b.potential_energy(q)
    assert np.abs(energy - energy[0]).max() < 1e-8
    # It moved: this is not a state at rest.
    assert np.abs(q[:, 0] - y0[0]).max() > 0.1


def test_vectorized_rhs_has_one_state_a_column() -> None:
    b = kanegen.load("soft_capture_2joint_quat").bind()
    rhs = b.rhs({"Fx": 2.0, "Mz": 0.5})
    rng = np.random.default_rng(5)
    ys = rng.uniform(-0.3, 0.3, (rhs.nq + rhs.nu, 7))
    out = rhs(0.3, ys)
    assert out.shape == ys.shape
    for j in range(ys.shape[1]):
        np.testing.assert_array_equal(out[:, j], rhs(0.3, ys[:, j]))
    # y = [q, u]: q̇ from the kinematic equations (quaternions normalized), then u̇.
    q, u = ys[: rhs.nq, 0], ys[rhs.nq :, 0]
    x = {"Fx": 2.0, "Mz": 0.5}
    np.testing.assert_array_equal(out[: rhs.nq, 0], b.kinematics(q, u))
    np.testing.assert_array_equal(out[rhs.nq :, 0], b.qdd(0.3, q, u, x))


def test_vectorized_solve_ivp_matches() -> None:
    rhs = kanegen.load("bian2017").bind().rhs()
    y0 = np.array([0.1, 0.2, 0.01, 0.0, 0.0, 0.0, 0.0, 0.0])
    a = solve_ivp(rhs, (0.0, 1.0), y0, method="Radau", rtol=1e-8, atol=1e-10)
    b = solve_ivp(rhs, (0.0, 1.0), y0, method="Radau", rtol=1e-8, atol=1e-10, vectorized=True)
    assert a.success and b.success
    np.testing.assert_allclose(a.y[:, -1], b.y[:, -1], rtol=1e-6, atol=1e-9)


def test_callable_inputs() -> None:
    b = kanegen.load("double_pendulum").bind()
    rhs = b.rhs(lambda t, y: [-2.0 * y[2], 0.0])
    y = np.array([0.1, 0.2, 0.3, 0.4])
    np.testing.assert_array_equal(rhs(0.0, y)[2:], b.qdd(0.0, y[:2], y[2:], [-0.6, 0.0]))


def test_solve_ivp_matches_kanegen_simulate_of_a_shipped_scenario(tmp_path) -> None:
    # scenarios/soft_capture_fx.yaml (System B): c = 1, Fx = 50 N for 0.01 s, then free;
    # the CLI integrates with RK4 at h = 0.01 (agreement to ~1e-6 of each amplitude; a
    # damping 10% off is 2e-2 away).
    cli("simulate", "scenarios/soft_capture_fx.yaml", "--out", str(tmp_path))
    csv = pd.read_csv(tmp_path / "soft_capture_fx.csv")
    csv = csv[csv["t"] <= 3.0 + 1e-9]
    m = kanegen.load("soft_capture_2joint")
    b = m.bind(c=1.0)
    y0 = np.zeros(len(m.coordinates) + len(m.speeds))
    pulse = solve_ivp(b.rhs({"Fx": 50.0}), (0.0, 0.01), y0, method="DOP853", rtol=1e-12, atol=1e-14)
    t = csv["t"].to_numpy()
    free = solve_ivp(
        b.rhs(), (0.01, t[-1]), pulse.y[:, -1], method="DOP853", rtol=1e-12, atol=1e-14, t_eval=t[1:]
    )
    assert free.success
    moving = 0
    for i, name in enumerate(m.coordinates):
        ours = free.y[i]
        theirs = csv[name].to_numpy()[1:]
        scale = np.abs(theirs).max()
        moving += scale > 1e-6
        np.testing.assert_allclose(ours, theirs, rtol=0, atol=1e-5 * max(scale, 1e-9), err_msg=name)
    assert moving >= 4


def test_rhs_checks_the_state_size() -> None:
    rhs = kanegen.load("double_pendulum").bind().rhs()
    with pytest.raises(kanegen.KanegenError, match=r"y has shape \[3\] but the state of model `double_pendulum` is \[q, u\] of 2 \+ 2 = 4 values"):
        rhs(0.0, np.zeros(3))
