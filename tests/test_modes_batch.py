"""A sweep's points linearized and classified together equal the points one at a time.

:func:`symfd.linearize.linearize_many` (the point Function mapped over a batch of
points) against :func:`symfd.linearize.linearize`, and
:func:`symfd.modes.modes_of_many` (one stacked eigen-decomposition and vectorised
naming) against :func:`symfd.modes.modes_of`, on two aircraft with different controls
and four model forms (Euler, quaternion, DCM, rotating Earth; neutral roots of the
ignorable states in all), on a typed-in sweep whose short period splits into two real
roots, and on the plain per-root reference of ``test_modes_fast``.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from support import model_of
from test_modes_fast import _assert_equal, reference, reference_tracks

from symfd.compiled import COMPILE_AFTER, compiler
from symfd.eom import build_model
from symfd.errors import ModelError
from symfd.linearize import BATCH, LinearModel, linearize, linearize_many, longitudinal
from symfd.modes import classify_modes, modes_of, modes_of_many, track_modes
from symfd.trim import problem_for, trim

CASES = {  # aircraft, attitude, earth -> trim airspeed at 3050 m [m/s]
    ("bizjet", "euler", "flat"): 102.0,
    ("bizjet", "quaternion", "flat"): 102.0,
    ("bizjet", "dcm", "flat"): 102.0,
    ("bizjet", "euler", "rotating"): 102.0,
    ("linear_example", "euler", "flat"): 50.0,
    ("linear_example", "quaternion", "flat"): 50.0,
    ("linear_example", "euler", "rotating"): 50.0,
}
FIELDS = ("name", "eigenvalues", "natural_frequency", "period", "time_constant",
          "time_to_half", "time_to_double", "stable", "dominant_states", "content")


@pytest.fixture(scope="module")
def sweeps():
    """Per case, the model and its trims at BATCH + 3 airspeeds (two batches, the second
    padded) from 0.85 to 1.6 times the reference speed, warm-started."""
    out = {}
    for (aircraft, attitude, earth), speed in CASES.items():
        model = model_of(aircraft, attitude=attitude, earth=earth)
        ref = trim(model, altitude=3050.0, airspeed=speed)
        problem, guess, points = problem_for(model, ref.spec), ref, []
        for v in np.linspace(0.85, 1.6, BATCH + 3) * speed:
            guess = problem.solve(ref.spec.with_condition(airspeed=float(v)), guess=guess,
                                  solver="auto")
            points.append(guess)
        out[aircraft, attitude, earth] = model, points
    return out


def assert_same_modes(got, want):
    assert [m.name for m in got] == [m.name for m in want]
    for g, w in zip(got, want, strict=True):
        for name in FIELDS:
            assert getattr(g, name) == getattr(w, name), name
        assert math.isnan(g.damping_ratio) if math.isnan(w.damping_ratio) else (
            g.damping_ratio == w.damping_ratio)
        assert dict(g.shape) == dict(w.shape)
        np.testing.assert_array_equal(g.vector, w.vector)


@pytest.mark.parametrize("case", list(CASES))
def test_batch_linear_models_equal_the_per_point_ones(sweeps, case):
    model, points = sweeps[case]
    batch = linearize_many(model, points)
    assert len(batch) == len(points)
    for got, point in zip(batch, points, strict=True):
        want = linearize(model, point)
        for name in "ABCD":
            np.testing.assert_array_equal(getattr(got, name), getattr(want, name))
        np.testing.assert_array_equal(got.motion.matrix, want.motion.matrix)
        assert got.motion.reference_speed == want.motion.reference_speed
        assert (got.x0, got.u0, got.y0) == (want.x0, want.u0, want.y0)
        assert (got.states, got.inputs, got.outputs, got.units, got.input_groups) == (
            want.states, want.inputs, want.outputs, want.units, want.input_groups)


@pytest.mark.parametrize("case", list(CASES))
def test_batch_modes_equal_the_per_point_modes_and_the_reference(sweeps, case):
    model, points = sweeps[case]
    models = [linearize(model, point) for point in points]
    batch = modes_of_many(models)
    assert any(m.name == "neutral" for m in batch[0])  # x, y (and psi): neutral roots
    for lm, got in zip(models, batch, strict=True):
        assert_same_modes(got, modes_of(lm))
        motion = lm.motion
        _assert_equal(got, reference(lm.A, motion.names, motion.matrix,
                                     {v.name: v.unit for v in motion.variables},
                                     motion.reference_speed))
    lists = [modes_of(lm) for lm in models]
    tracked = track_modes(batch, model.states.names)
    assert [[None if m is None else batch[i].index(m) for i, m in enumerate(t)]
            for t in tracked] == [[None if m is None else lists[i].index(m)
                                   for i, m in enumerate(t)]
                                  for t in reference_tracks(lists)]


def test_models_of_different_states_are_classified_in_their_order(sweeps):
    model, points = sweeps["bizjet", "euler", "flat"]
    full = [linearize(model, point) for point in points[:3]]
    mixed = [full[0], longitudinal(full[1]), full[2], longitudinal(full[0])]
    for got, lm in zip(modes_of_many(mixed), mixed, strict=True):
        assert_same_modes(got, modes_of(lm))


# Boeing 747 at 40 000 ft, M = 0.8: Etkin & Reid, Dynamics of Flight, 3rd ed. (1996),
# sec. 6.8, [u ft/s, w ft/s, q, theta], with x [ft] (x_dot = u: a neutral root) appended.
B747_LON = np.array([[-0.006868, 0.01395, 0.0, -32.2, 0.0],
                     [-0.09055, -0.3151, 773.98, 0.0, 0.0],
                     [0.0001187, -0.001026, -0.4285, 0.0, 0.0],
                     [0.0, 0.0, 1.0, 0.0, 0.0],
                     [1.0, 0.0, 0.0, 0.0, 0.0]])
LON_STATES = ["u", "w", "q", "theta", "x"]
LON_UNITS = {"u": "ft/s", "w": "ft/s", "x": "ft"}


def pitch_damped(factor: float) -> LinearModel:
    """The 747's longitudinal model with its pitch damping M_q times ``factor``."""
    a = B747_LON.copy()
    a[2, 2] *= factor
    n = len(LON_STATES)
    return LinearModel(A=a, B=np.zeros((n, 0)), C=np.zeros((0, n)), D=np.zeros((0, 0)),
                       states=LON_STATES, inputs=[], outputs=[], units=LON_UNITS,
                       x0={"theta": 0.0}, reference_speed=773.98 * 0.3048)


def test_sweep_through_a_split_short_period_equals_the_per_point_modes():
    # Short-period approximation: complex while (Z_w - M_q)^2 < -4 u0 M_w, i.e. up to
    # about 4.9 times the published M_q; the sweep crosses it.
    models = [pitch_damped(f) for f in np.linspace(1.0, 10.0, 13)]
    batch = modes_of_many(models)
    kinds = set()
    for lm, got in zip(models, batch, strict=True):
        lam = np.linalg.eigvals(lm.A)
        pairs = int(np.sum(lam.imag > 0))
        assert len(got) == len(lam) - pairs  # one mode per real root or pair
        assert_same_modes(got, modes_of(lm))
        assert_same_modes(got, classify_modes(lm.A, LON_STATES, LON_UNITS,
                                              lm.reference_speed, attitude=(0.0, 0.0)))
        kinds.add(tuple(sorted(m.name for m in got)))
    assert kinds == {("neutral", "phugoid", "short_period"),
                     ("neutral", "phugoid", "short_period_split", "short_period_split")}


@pytest.mark.parametrize("aircraft", ["bizjet", "linear_example"])
def test_shape_phases_are_in_the_half_open_interval_and_zero_for_zeros(aircraft):
    # The longitudinal subsystem's modes do not move beta, phi_b, psi_b: exact zeros,
    # whose round-off sign gave phase pi at some speeds (1.47 V here); real components
    # of a real mode gave -pi or pi by the sign of a zero imaginary part.
    model = model_of(aircraft)
    speed = CASES[aircraft, "euler", "flat"]
    zeros, phases = [], []
    for factor in (1.0, 1.4708, 1.55):
        lm = linearize(model, trim(model, altitude=3050.0, airspeed=factor * speed))
        for modes in (modes_of(lm), modes_of(longitudinal(lm))):
            zeros += [phase for m in modes for magnitude, phase in m.shape.values()
                      if magnitude == 0.0]
            phases += [phase for m in modes for _, phase in m.shape.values()]
    assert zeros and all(phase == 0.0 and math.copysign(1.0, phase) > 0 for phase in zeros)
    assert all(-math.pi < phase <= math.pi for phase in phases)


def test_linearize_many_rejects_a_state_vector_and_a_bad_point(sweeps):
    model, points = sweeps["linear_example", "euler", "flat"]
    assert linearize_many(model, []) == []
    with pytest.raises(ModelError, match="point 1 is a ndarray: expected a trim result"):
        linearize_many(model, [points[0], points[1].x])
    bad = trim(model, altitude=3050.0, airspeed=50.0)
    bad.x = bad.x.copy()
    bad.x[model.states.index("q")] = math.nan
    with pytest.raises(ModelError, match="non-finite state value.*q"):
        linearize_many(model, [points[0], bad])


def test_random_matrices_equal_one_at_a_time():
    # Sparse random matrices over textbook states and a further state: families and
    # structures the aircraft do not show (coupled, heading, roll_spiral, other
    # aperiodic and oscillatory motion, a split short period), points with different
    # numbers of pairs side by side in one stack.
    rng = np.random.default_rng(0)
    states = ["u", "v", "w", "p", "q", "r", "phi", "theta", "psi", "h", "eng"]
    n = len(states)
    models, names = [], set()
    for k in range(40):
        a = rng.standard_normal((n, n)) * (rng.random((n, n)) < 0.35)
        a[n - 1, : n - 1] *= k % 2  # half of them: the engine moves nothing else
        models.append(LinearModel(A=a, B=np.zeros((n, 0)), C=np.zeros((0, n)),
                                  D=np.zeros((0, 0)), states=states, inputs=[], outputs=[],
                                  x0={"phi": 0.1, "theta": 0.05}, reference_speed=100.0))
    for lm, got in zip(models, modes_of_many(models), strict=True):
        assert_same_modes(got, classify_modes(lm.A, states, reference_speed=100.0,
                                              attitude=(0.1, 0.05)))
        names |= {m.name for m in got}
    assert {"roll_spiral", "heading", "coupled", "aperiodic", "oscillation",
            "short_period_split", "neutral"} <= names


@pytest.mark.skipif(compiler() is None, reason="no C compiler")
def test_batch_function_is_compiled_after_compile_after_points(tmp_path, monkeypatch):
    monkeypatch.setenv("SYMFD_CACHE", str(tmp_path))
    model = build_model("linear_example")  # its own: a fresh cache of Functions
    points = [trim(model, altitude=3050.0, airspeed=v) for v in (45.0, 50.0, 55.0)]
    calls = -(-COMPILE_AFTER // BATCH)  # each call evaluates BATCH points (padded)
    first = linearize_many(model, points)  # CasADi's virtual machine
    for _ in range(calls - 2):
        linearize_many(model, points)
    assert not list(tmp_path.glob("*_linear_points_dense-*.so"))
    last = linearize_many(model, points)  # the call that reaches COMPILE_AFTER points
    assert list(tmp_path.glob("*_linear_points_dense-*.so"))
    for got, want in zip(linearize_many(model, points), first, strict=True):
        for name in "ABCD":
            np.testing.assert_allclose(getattr(got, name), getattr(want, name), rtol=1e-14,
                                       atol=1e-14)
    assert len(last) == len(points)


def test_a_bad_matrix_is_named_by_its_model(sweeps):
    model, points = sweeps["bizjet", "euler", "flat"]
    good = linearize(model, points[0])
    bad = linearize(model, points[1])
    bad.A = bad.A.copy()
    w, q = bad.states.index("w"), bad.states.index("q")
    bad.A[w, q] = math.inf
    with pytest.raises(ModelError, match=rf"linear model 1: the state matrix has a non-finite "
                                         rf"entry A\[{w}, {q}\] = inf \(row w, column q\)"):
        modes_of_many([good, bad])
