"""Attitude conversions and the Euler-rate relations (eq. 5.39, 5.46-5.48)."""

from __future__ import annotations

import math

import casadi as ca
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from symfd import attitude as att
from symfd.errors import AttitudeError, SingularityError

RNG = np.random.default_rng(7)

euler_strategy = st.tuples(
    st.floats(-math.pi + 1e-6, math.pi - 1e-6),
    st.floats(-math.pi / 2 + 1e-4, math.pi / 2 - 1e-4),
    st.floats(-math.pi + 1e-6, math.pi - 1e-6),
)
quat_strategy = st.lists(st.floats(-1, 1), min_size=4, max_size=4).filter(
    lambda q: np.linalg.norm(q) > 1e-3)


def seed_euler_rates(phi, theta, p, q, r):
    """eq. 5.46-5.48 as printed in the seed."""
    return np.array([p + math.sin(phi) * math.tan(theta) * q + math.cos(phi) * math.tan(theta) * r,
                     math.cos(phi) * q - math.sin(phi) * r,
                     math.sin(phi) / math.cos(theta) * q + math.cos(phi) / math.cos(theta) * r])


def test_euler_rates_match_eq_5_46_to_5_48_numeric_and_symbolic():
    sym = [ca.SX.sym(n) for n in ("phi", "theta", "p", "q", "r")]
    f = ca.Function("euler_rates", sym, [att.euler_rates_from_body_rates(*sym)])
    for _ in range(300):
        phi, theta = RNG.uniform(-math.pi, math.pi), RNG.uniform(-1.5, 1.5)
        p, q, r = RNG.uniform(-2, 2, 3)
        want = seed_euler_rates(phi, theta, p, q, r)
        np.testing.assert_allclose(att.euler_rates_from_body_rates(phi, theta, p, q, r), want,
                                   rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(np.array(f(phi, theta, p, q, r)).ravel(), want,
                                   rtol=1e-12, atol=1e-12)


def test_body_rates_from_euler_rates_invert_the_euler_rate_map():
    for _ in range(100):
        phi, theta = RNG.uniform(-3, 3), RNG.uniform(-1.5, 1.5)
        rates = RNG.uniform(-1, 1, 3)
        pqr = att.body_rates_from_euler_rates(phi, theta, *rates)
        np.testing.assert_allclose(att.euler_rates_from_body_rates(phi, theta, *pqr), rates,
                                   rtol=1e-11, atol=1e-12)


def test_euler_rate_map_vectorises_over_numpy_arrays():
    phi, theta = RNG.uniform(-3, 3, 50), RNG.uniform(-1.4, 1.4, 50)
    p, q, r = RNG.uniform(-1, 1, (3, 50))
    got = att.euler_rates_from_body_rates(phi, theta, p, q, r)
    assert got.shape == (50, 3)
    for i in range(50):
        np.testing.assert_allclose(got[i], seed_euler_rates(phi[i], theta[i], p[i], q[i], r[i]),
                                   rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize("theta", [math.pi / 2, -math.pi / 2, math.pi / 2 + 1e-12])
def test_euler_rate_singularity_is_a_clear_error(theta):
    with pytest.raises(SingularityError, match=r"theta = .*(90|-90)\.0000.*quaternion or DCM"):
        att.euler_rates_from_body_rates(0.1, theta, 0.1, 0.2, 0.3)


def test_euler_singularity_margin_flags_symbolically():
    th = ca.SX.sym("theta")
    f = ca.Function("margin", [th], [att.euler_singularity_margin(th)])
    assert abs(float(f(math.pi / 2))) < 1e-15
    assert float(f(0.0)) == 1.0


def test_dcm_from_euler_is_T_bE_and_extraction_round_trips():
    for _ in range(200):
        phi, theta, psi = RNG.uniform(-3.1, 3.1), RNG.uniform(-1.57, 1.57), RNG.uniform(-3.1, 3.1)
        T = att.dcm_from_euler(phi, theta, psi)
        np.testing.assert_allclose(att.euler_from_dcm(T), [phi, theta, psi], atol=1e-9)


@pytest.mark.parametrize("theta", [math.pi / 2, -math.pi / 2])
def test_euler_extraction_at_gimbal_lock_reproduces_the_dcm(theta):
    T = att.dcm_from_euler(0.4, theta, -1.1)
    phi, th, psi = att.euler_from_dcm(T)
    assert phi == 0.0
    np.testing.assert_allclose(th, theta, atol=1e-8)
    np.testing.assert_allclose(att.dcm_from_euler(phi, th, psi), T, atol=1e-12)


@settings(max_examples=100, deadline=None)
@given(euler_strategy)
def test_dcm_euler_dcm_round_trip(angles):
    T = att.dcm_from_euler(*angles)
    np.testing.assert_allclose(att.dcm_from_euler(*att.euler_from_dcm(T)), T, atol=1e-12)


@settings(max_examples=200, deadline=None)
@given(quat_strategy)
def test_quaternion_dcm_quaternion_round_trip(qv):
    qv = np.asarray(qv) / np.linalg.norm(qv)
    T = att.dcm_from_quat(qv)
    np.testing.assert_allclose(T @ T.T, np.eye(3), atol=1e-12)
    back = att.quat_from_dcm(T)
    want = qv if qv[0] >= 0 else -qv  # q and -q are the same rotation
    if abs(qv[0]) < 1e-9:  # e0 = 0: sign convention cannot pick; compare rotations
        np.testing.assert_allclose(att.dcm_from_quat(back), T, atol=1e-12)
    else:
        np.testing.assert_allclose(back, want, atol=1e-12)


def test_quaternion_of_euler_angles_gives_the_same_dcm():
    for _ in range(200):
        angles = RNG.uniform(-3, 3), RNG.uniform(-1.5, 1.5), RNG.uniform(-3, 3)
        np.testing.assert_allclose(att.dcm_from_quat(att.quat_from_euler(*angles)),
                                   att.dcm_from_euler(*angles), atol=1e-12)
        np.testing.assert_allclose(att.euler_from_quat(att.quat_from_euler(*angles)), angles,
                                   atol=1e-9)


def test_quaternion_for_single_axis_rotation_matches_elementary_rotation():
    from symfd.frames import T_x
    a = 0.8
    qv = [math.cos(a / 2), math.sin(a / 2), 0.0, 0.0]
    np.testing.assert_allclose(att.dcm_from_quat(qv), T_x(a), atol=1e-15)


def test_quaternion_kinematics_agree_with_dcm_dynamics():
    """d/dt T(q) along q_dot = 1/2 q*[0, w] equals -skew(w) T (seed 000)."""
    e = ca.SX.sym("e", 4)
    w = ca.SX.sym("w", 3)
    T = att.dcm_from_quat(e)
    edot = att.quat_derivative(e, w[0], w[1], w[2])
    tdot = ca.reshape(ca.jtimes(ca.reshape(T, 9, 1), e, edot), 3, 3)
    f = ca.Function("check", [e, w], [tdot - att.dcm_derivative(T, w[0], w[1], w[2]),
                                      ca.dot(e, edot)])
    for _ in range(100):
        qv = RNG.normal(size=4)
        qv /= np.linalg.norm(qv)
        diff, norm_rate = f(qv, RNG.uniform(-2, 2, 3))
        np.testing.assert_allclose(np.array(diff), 0.0, atol=1e-12)
        assert abs(float(norm_rate)) < 1e-14  # |e| is preserved


def test_stengel_layout_dcm_and_kinematics_are_the_same_rotation():
    e = ca.SX.sym("e", 4)
    w = ca.SX.sym("w", 3)
    ev = att.quat_to_stengel(e)
    f = ca.Function("check", [e, w], [
        att.dcm_from_stengel(ev) - att.dcm_from_quat(e),
        att.stengel_quat_derivative(ev, w[0], w[1], w[2])
        - att.quat_to_stengel(att.quat_derivative(e, w[0], w[1], w[2])),
    ])
    for _ in range(100):
        qv = RNG.normal(size=4)
        qv /= np.linalg.norm(qv)
        d1, d2 = f(qv, RNG.uniform(-2, 2, 3))
        np.testing.assert_allclose(np.array(d1), 0.0, atol=1e-12)
        np.testing.assert_allclose(np.array(d2), 0.0, atol=1e-12)
    qv = RNG.normal(size=4)
    np.testing.assert_allclose(att.quat_from_stengel(att.quat_to_stengel(qv)), qv)


def test_zero_quaternion_is_rejected():
    with pytest.raises(AttitudeError, match=r"\[0.0, 0.0, 0.0, 0.0\] has norm 0"):
        att.dcm_from_quat([0.0, 0.0, 0.0, 0.0])


def test_non_orthonormal_dcm_is_rejected_with_its_deviation():
    bad = np.eye(3)
    bad[0, 1] = 0.1
    with pytest.raises(AttitudeError, match=r"not orthonormal: max \|T T\^T - I\| = 1\.0"):
        att.euler_from_dcm(bad)
    with pytest.raises(AttitudeError, match="determinant -1"):
        att.quat_from_dcm(np.diag([1.0, 1.0, -1.0]))


def test_symbolic_and_numeric_paths_agree():
    s = [ca.SX.sym(n) for n in ("phi", "theta", "psi")]
    f = ca.Function("dcm", s, [att.dcm_from_euler(*s), ca.vertcat(*att.euler_from_dcm(
        att.dcm_from_euler(*s)))])
    for _ in range(50):
        angles = RNG.uniform(-3, 3), RNG.uniform(-1.5, 1.5), RNG.uniform(-3, 3)
        T, e = f(*angles)
        np.testing.assert_allclose(np.array(T), att.dcm_from_euler(*angles), atol=1e-15)
        np.testing.assert_allclose(np.array(e).ravel(), angles, atol=1e-12)
