"""``linearize`` in one compiled call: no DM conversion, the same linear model.

The references are independent of the code under test: central differences of the
model's own dynamics and outputs for A, B, C, D, the model's output map for y0, the
public :func:`motion_map` for the motion map, and the CasADi virtual machine for the
compiled C the hot path switches to.
"""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from symfd.compiled import COMPILE_AFTER, compiler
from symfd.eom import build_model
from symfd.errors import ModelError
from symfd.linearize import linearize, motion_map
from symfd.trim import trim

CASES = {  # aircraft, attitude, earth -> trim airspeed at 3050 m [m/s]
    ("bizjet", "euler", "flat"): 102.0,
    ("bizjet", "quaternion", "flat"): 102.0,
    ("linear_example", "euler", "rotating"): 50.0,
}


@pytest.fixture(scope="module")
def points():
    out = {}
    for (aircraft, attitude, earth), speed in CASES.items():
        model = build_model(aircraft, attitude=attitude, earth=earth)
        out[aircraft, attitude, earth] = (model, trim(model, altitude=3050.0, airspeed=speed))
    return out


def _central(fun, z0: np.ndarray, step: np.ndarray) -> np.ndarray:
    """Jacobian of ``fun`` at ``z0`` by central differences with per-entry steps."""
    cols = []
    for i, h in enumerate(step):
        dz = np.zeros_like(z0)
        dz[i] = h
        cols.append((fun(z0 + dz) - fun(z0 - dz)) / (2 * h))
    return np.column_stack(cols)


@pytest.mark.parametrize("case", list(CASES))
def test_linear_model_equals_central_differences_and_the_model_outputs(points, case):
    model, point = points[case]
    lm = linearize(model, point)
    x, u, p = (np.asarray(v, dtype=float) for v in (point.x, point.u, point.p))
    rows = [model.outputs.index(n) for n in lm.outputs]
    sx, su = 1e-6 * np.maximum(1.0, np.abs(x)), 1e-6 * np.maximum(1.0, np.abs(u))
    a = _central(lambda z: model.dynamics(z, u, p), x, sx)
    b = _central(lambda z: model.dynamics(x, z, p), u, su)
    c = _central(lambda z: model.output(z, u, p)[rows], x, sx)
    d = _central(lambda z: model.output(x, z, p)[rows], u, su)
    for got, want in ((lm.A, a), (lm.B, b), (lm.C, c), (lm.D, d)):
        scale = max(1.0, float(np.max(np.abs(want))))
        np.testing.assert_allclose(got, want, rtol=0, atol=1e-6 * scale)
    assert lm.y0 == model.output_dict(x, u, p)
    assert lm.x0 == dict(zip(model.states.names, x.tolist(), strict=True))
    assert lm.u0 == dict(zip(model.inputs.names, u.tolist(), strict=True))
    assert lm.reference_speed == lm.y0["airspeed"]
    reference = motion_map(model, x, u, p)
    np.testing.assert_array_equal(lm.motion.matrix, reference.matrix)
    assert lm.motion.reference_speed == reference.reference_speed


def test_linearize_converts_no_point_to_dm(points, monkeypatch):
    # Every numeric call of linearize (the model's checks, the outputs, the Jacobians and
    # the motion map) goes through preallocated buffers: no casadi.Function.__call__,
    # whose numpy -> DM conversion cost more than the evaluation.
    calls = []
    original = ca.Function.__call__

    def counted(self, *args, **kwargs):
        calls.append(self.name())
        return original(self, *args, **kwargs)

    for model, point in points.values():
        linearize(model, point)  # builds the cached functions
        monkeypatch.setattr(ca.Function, "__call__", counted)
        linearize(model, point)
        monkeypatch.setattr(ca.Function, "__call__", original)
    assert calls == []


@pytest.mark.skipif(compiler() is None, reason="no C compiler")
def test_compiled_linearization_equals_the_virtual_machine(tmp_path, monkeypatch):
    monkeypatch.setenv("SYMFD_CACHE", str(tmp_path))
    model = build_model("linear_example")
    point = trim(model, altitude=3050.0, airspeed=50.0)
    first = linearize(model, point)  # CasADi's virtual machine
    for _ in range(COMPILE_AFTER + 1):
        last = linearize(model, point)  # compiled C once hot
    assert list(tmp_path.glob("*_linear_point_dense-*.so"))
    for name in "ABCD":
        np.testing.assert_allclose(getattr(last, name), getattr(first, name), rtol=1e-14,
                                   atol=1e-14)
    np.testing.assert_allclose(last.motion.matrix, first.motion.matrix, rtol=1e-14, atol=1e-14)
    assert last.y0 == pytest.approx(first.y0, rel=1e-14, abs=1e-14)


def test_bad_points_still_raise_one_clear_error(points):
    model, point = points["bizjet", "euler", "flat"]
    x = np.asarray(point.x, dtype=float).copy()
    x[0] = np.nan
    with pytest.raises(ModelError, match="non-finite state value"):
        linearize(model, x, point.u)
    with pytest.raises(ModelError, match="expected a state vector of 12 entries"):
        linearize(model, x[:-1], point.u)
