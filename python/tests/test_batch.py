"""A batch (2-D arrays, one state a row) equals the loop of single states; 1-D arguments
are shared by every state of a batch."""

from __future__ import annotations

import numpy as np
import pytest

import kanegen


@pytest.mark.parametrize("name", ["soft_capture_2joint", "bian2017", "soft_capture_2joint_quat", "bicycle"])
def test_batch_equals_loop(name: str) -> None:
    m = kanegen.load(name)
    b = m.bind()
    nq, n, ni = len(m.coordinates), len(m.speeds), len(m.inputs)
    rng = np.random.default_rng(11)
    count = 25
    q = rng.uniform(-0.3, 0.3, (count, nq))
    u = rng.uniform(-0.5, 0.5, (count, n))
    x = rng.uniform(-1, 1, (count, ni))
    t = np.linspace(0.0, 1.0, count)
    a = b.qdd(t, q, u, x)
    assert a.shape == (count, n)
    mm = b.mass_matrix(q)
    assert mm.shape == (count, n, n)
    f = b.forcing(t, q, u, x)
    ke = b.kinetic_energy(q, u)
    pe = b.potential_energy(q)
    assert ke.shape == pe.shape == (count,)
    pts = b.point_positions(q)
    vel = b.point_velocities(q, u)
    kin = b.kinematics(q, u)
    k, c = b.linearization(t, q, u, inputs=x)
    assert k.shape == (count, n, nq) and c.shape == (count, n, n)
    for i in range(count):
        np.testing.assert_array_equal(a[i], b.qdd(t[i], q[i], u[i], x[i]))
        np.testing.assert_array_equal(mm[i], b.mass_matrix(q[i]))
        np.testing.assert_array_equal(f[i], b.forcing(t[i], q[i], u[i], x[i]))
        assert ke[i] == b.kinetic_energy(q[i], u[i])
        assert pe[i] == b.potential_energy(q[i])
        np.testing.assert_array_equal(pts[i], b.point_positions(q[i]))
        np.testing.assert_array_equal(vel[i], b.point_velocities(q[i], u[i]))
        np.testing.assert_array_equal(kin[i], b.kinematics(q[i], u[i]))
        ki, ci = b.linearization(t[i], q[i], u[i], inputs=x[i])
        np.testing.assert_array_equal(k[i], ki)
        np.testing.assert_array_equal(c[i], ci)


def test_shared_arguments_broadcast() -> None:
    b = kanegen.load("double_pendulum").bind()
    q = np.array([[0.1, 0.2], [0.3, -0.1], [0.0, 0.5]])
    u = np.array([0.4, -0.2])
    a = b.qdd(0.0, q, u, {"tau1": 1.0})
    for i in range(3):
        np.testing.assert_array_equal(a[i], b.qdd(0.0, q[i], u, [1.0, 0.0]))


def test_non_contiguous_and_integer_arrays_are_read() -> None:
    b = kanegen.load("double_pendulum").bind()
    q = np.array([[0.1, 9.0, 0.2], [0.3, 9.0, -0.1]])[:, ::2]
    assert not q.flags.c_contiguous
    np.testing.assert_array_equal(b.qdd(0.0, q, [0, 0]), b.qdd(0.0, np.ascontiguousarray(q), [0.0, 0.0]))
    assert b.potential_energy([0, 0]) == b.potential_energy([0.0, 0.0])


def test_given_accelerations_in_the_linearization() -> None:
    b = kanegen.load("bian2017").bind()
    q, u = np.array([0.1, 0.2, 0.01, 0.0]), np.array([0.0, 0.1, 0.0, 0.2])
    a = b.qdd(0.0, q, u)
    k1, c1 = b.linearization(0.0, q, u)
    k2, c2 = b.linearization(0.0, q, u, qdd=a)
    np.testing.assert_array_equal(k1, k2)
    np.testing.assert_array_equal(c1, c2)
    k3, _ = b.linearization(0.0, q, u, qdd=np.zeros(4))
    assert not np.array_equal(k1, k3)
