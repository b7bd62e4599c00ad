"""Exact linearization against finite differences; reduced and transformed models."""

from __future__ import annotations

import numpy as np
import pytest
from support import model_of

from symfd.eom import build_model
from symfd.errors import ModelError
from symfd.linearize import (
    change_states,
    coupling,
    eliminate,
    lateral,
    linearization_function,
    linearize,
    longitudinal,
    subsystem,
)
from symfd.trim import trim


@pytest.fixture(scope="module", params=["euler", "quaternion"])
def point(request):
    model = build_model("bizjet", attitude=request.param)
    return model, trim(model, altitude=3050.0, airspeed=102.0)


def central_jacobian(fun, z0, scale):
    """Central differences with a step per variable scaled to its size."""
    cols = []
    for j in range(z0.size):
        h = 1e-5 * scale[j]
        zp, zm = z0.copy(), z0.copy()
        zp[j] += h
        zm[j] -= h
        cols.append((fun(zp) - fun(zm)) / (2 * h))
    return np.array(cols).T


def test_symbolic_A_B_equal_central_differences(point):
    model, res = point
    lm = linearize(model, res)
    x_scale = np.maximum(np.abs(res.x), 1.0)
    a_fd = central_jacobian(lambda x: model.dynamics(x, res.u), res.x, x_scale)
    b_fd = central_jacobian(lambda u: model.dynamics(res.x, u), res.u, np.ones(model.nu))
    for exact, fd in ((lm.A, a_fd), (lm.B, b_fd)):
        err = np.abs(exact - fd)
        assert np.max(err / (np.abs(exact) + 1e-3 * np.max(np.abs(exact)))) < 1e-6


def test_output_matrices_C_D_equal_central_differences(point):
    model, res = point
    lm = linearize(model, res, outputs=["alpha", "airspeed", "n_z"])
    idx = [model.outputs.index(n) for n in lm.outputs]
    c_fd = central_jacobian(lambda x: model.output(x, res.u)[idx], res.x,
                            np.maximum(np.abs(res.x), 1.0))
    np.testing.assert_allclose(lm.C, c_fd, rtol=1e-6, atol=1e-8)
    assert lm.C.shape == (3, model.nx) and lm.D.shape == (3, model.nu)


def test_linearization_function_is_named_for_gain_scheduling():
    model = model_of("bizjet")
    fun = linearization_function(model)
    assert fun.name() == "bizjet_linearization"
    assert fun.name_in() == ["x", "u", "p"] and fun.name_out() == ["A", "B", "C", "D"]
    r1 = trim(model, altitude=3050.0, airspeed=102.0)
    r2 = trim(model, altitude=3050.0, airspeed=150.0)
    a1 = np.array(fun(r1.x, r1.u, r1.p)[0])
    a2 = np.array(fun(r2.x, r2.u, r2.p)[0])
    np.testing.assert_allclose(a1, linearize(model, r1).A, rtol=1e-14)
    assert np.max(np.abs(a1 - a2)) > 0.1  # scheduled: the model changes with speed


def test_statespace_carries_the_names():
    model = model_of("bizjet")
    lm = linearize(model, trim(model, altitude=3050.0, airspeed=102.0))
    ss = lm.to_statespace()
    assert ss.state_labels == model.states.names
    assert ss.input_labels == model.inputs.names
    assert ss.output_labels == lm.outputs
    np.testing.assert_allclose(np.sort_complex(ss.poles()), np.sort_complex(lm.eigenvalues()))


def test_symmetric_trim_has_exactly_zero_coupling_blocks():
    model = model_of("bizjet")
    lm = linearize(model, trim(model, altitude=3050.0, airspeed=102.0))
    assert coupling(lm) == {"A_lon_lat": 0.0, "A_lat_lon": 0.0, "B_lon_lat": 0.0,
                            "B_lat_lon": 0.0}
    turn = linearize(model, trim(model, altitude=3050.0, airspeed=102.0, maneuver="turn",
                                 bank=0.5))
    assert coupling(turn)["A_lon_lat"] > 1e-3  # a turn couples them, and the report says so


def test_subsystems_hold_the_decoupled_eigenvalues():
    model = model_of("bizjet")
    lm = linearize(model, trim(model, altitude=3050.0, airspeed=102.0))
    lon, lat = longitudinal(lm, with_height=True), lateral(lm, with_heading=True)
    assert lon.states == ["u", "w", "q", "theta", "z"]
    assert lat.states == ["v", "p", "r", "phi", "psi"]
    full = eliminate(lm, ["x", "y"])
    joined = np.sort_complex(np.concatenate([lon.eigenvalues(), lat.eigenvalues()]))
    np.testing.assert_allclose(joined, np.sort_complex(full.eigenvalues()), atol=1e-12)


def test_eliminate_refuses_a_state_that_matters():
    model = model_of("bizjet")
    lm = linearize(model, trim(model, altitude=3050.0, airspeed=102.0))
    reduced = eliminate(lm, ["x", "y", "psi"])
    assert "psi" not in reduced.states and len(reduced.states) == 9
    with pytest.raises(ModelError, match=r"state 'z' is not ignorable: d\(\w+_dot\)/d\(z\)"):
        eliminate(lm, ["z"])  # the density gradient
    approx = eliminate(lm, ["x", "y", "z", "psi"], neglect_coupling=True)
    assert approx.neglected["z"] > 0 and approx.neglected["x"] == 0.0
    assert len(approx.states) == 8


def test_change_to_airspeed_alpha_beta_keeps_the_eigenvalues():
    model = model_of("bizjet")
    res = trim(model, altitude=3050.0, airspeed=102.0, maneuver="turn", bank=0.3)
    lm = linearize(model, res)
    va = change_states(lm, model, res, [(("airspeed", "alpha", "beta"), ("u", "v", "w"))])
    assert va.states[:3] == ["airspeed", "alpha", "beta"]
    np.testing.assert_allclose(np.sort_complex(va.eigenvalues()),
                               np.sort_complex(lm.eigenvalues()), atol=1e-10)
    # exactness: with T the Jacobian of the new variables (finite differences here),
    # A' T = T A and B' = T B
    x_scale = np.maximum(np.abs(res.x), 1.0)
    idx = [model.outputs.index(n) for n in ("airspeed", "alpha", "beta")]
    t_new = central_jacobian(lambda x: model.output(x, res.u)[idx], res.x, x_scale)
    t = np.vstack([t_new, np.eye(model.nx)[3:]])
    ta = t @ lm.A
    np.testing.assert_allclose(va.A @ t, ta, rtol=1e-6, atol=1e-8 * np.max(np.abs(ta)))
    np.testing.assert_allclose(va.B, t @ lm.B, rtol=1e-6, atol=1e-9)


def test_quaternion_to_euler_removes_the_spurious_zero():
    model = build_model("bizjet", attitude="quaternion")
    res = trim(model, altitude=3050.0, airspeed=102.0)
    lq = linearize(model, res)
    zeros = np.sum(np.abs(lq.eigenvalues()) < 1e-10)
    le = change_states(lq, model, res, [(("phi", "theta", "psi"), ("e0", "e1", "e2", "e3"))])
    assert le.states[-3:] == ["phi", "theta", "psi"] and len(le.states) == 12
    assert np.sum(np.abs(le.eigenvalues()) < 1e-10) == zeros - 1
    euler = model_of("bizjet")
    le_ref = linearize(euler, trim(euler, altitude=3050.0, airspeed=102.0))
    np.testing.assert_allclose(np.sort_complex(le.eigenvalues()),
                               np.sort_complex(le_ref.eigenvalues()), atol=1e-9)
    np.testing.assert_allclose(le.A, le_ref.A, atol=1e-8)


def test_bad_names_are_clear_errors():
    model = model_of("bizjet")
    lm = linearize(model, trim(model, altitude=3050.0, airspeed=102.0))
    with pytest.raises(ModelError, match="unknown state 'alpha': expected one of u, v, w"):
        subsystem(lm, ["alpha"])
    with pytest.raises(ModelError, match="unknown output 'lift'"):
        linearize(model, trim(model, altitude=3050.0, airspeed=102.0), outputs=["lift"])


@pytest.mark.parametrize("aircraft, speed", [("bizjet", 102.0), ("linear_example", 50.0)])
@pytest.mark.parametrize("attitude", ["quaternion", "dcm"])
def test_euler_states_of_a_turning_attitude_give_the_euler_model(aircraft, speed, attitude):
    """In a steady turn the quaternion (or DCM) moves (psi_dot != 0): Euler angles for it
    need the rate of the change of variables, A' = (T A + dT/dt) R. Reference: the Euler
    model's own linearization at the same turn (Euler-angle kinematics), entry by entry."""
    spec = dict(altitude=3050.0, airspeed=speed, maneuver="turn", bank=np.radians(30.0))
    model = build_model(aircraft, attitude=attitude)
    point = trim(model, **spec)
    old = tuple(v.name for v in model.form.attitude.variables)
    changed = change_states(linearize(model, point), model, point,
                            [(("phi", "theta", "psi"), old)])
    euler = build_model(aircraft)
    reference = linearize(euler, trim(euler, **spec))
    order = [changed.states.index(s) for s in reference.states]
    a = changed.A[np.ix_(order, order)]
    np.testing.assert_allclose(a, reference.A, rtol=1e-8, atol=1e-8 * np.abs(reference.A).max())
