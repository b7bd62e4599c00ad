"""The vectorised classification and tracking equal a plain per-root reference.

The reference below is written from the definitions in :mod:`symfd.modes` (its module
docstring and :class:`Mode`), one root at a time with Python loops: LAPACK roots paired
with their conjugates, fastest first; the SVD null vector where LAPACK's residual is
large; the eigenvector mapped to the motion variables; dimensionless scales (V/V0, rates
over |lambda|, g h / V0^2, units to SI); content shares per group; shape, dominant
variables and the unit dimensionless vector; tracking by the |cosine| of those vectors
with a Hungarian assignment. Several aircraft and model forms, and a matrix typed in
with degrees, go through both.
"""

from __future__ import annotations

import cmath
import math

import numpy as np
import pytest
from scipy.optimize import linear_sum_assignment

from symfd.eom import build_model
from symfd.linearize import linearize
from symfd.modes import GROUPS, classify_modes, modes_of, track_modes
from symfd.trim import trim

G0 = 9.80665
CASES = {  # aircraft, attitude, earth -> trim airspeed at 3050 m [m/s]
    ("bizjet", "euler", "flat"): 102.0,
    ("bizjet", "dcm", "flat"): 102.0,
    ("linear_example", "quaternion", "flat"): 50.0,
    ("linear_example", "euler", "rotating"): 50.0,
}
GROUP = {n: g for g, names in reversed(GROUPS.items()) for n in names}


@pytest.fixture(scope="module")
def sweeps():
    """Per case, the linear models at 0.9, 1 and 1.1 times the trim airspeed."""
    out = {}
    for (aircraft, attitude, earth), speed in CASES.items():
        model = build_model(aircraft, attitude=attitude, earth=earth)
        out[aircraft, attitude, earth] = (model, [
            linearize(model, trim(model, altitude=3050.0, airspeed=f * speed))
            for f in (0.9, 1.0, 1.1)])
    return out


def _scale(name: str, unit: str, lam: complex, v0: float, neutral: bool) -> float:
    if name in ("u", "v", "w", "V", "airspeed"):
        factor = 1.0 / v0
    elif name in ("p", "q", "r"):
        factor = 1.0 if neutral else 1.0 / abs(lam)
    elif name in ("x", "y", "z", "h"):
        factor = G0 / v0**2
    else:
        factor = 1.0
    return factor * {"deg": math.pi / 180, "deg/s": math.pi / 180, "ft": 0.3048,
                     "ft/s": 0.3048}.get(unit, 1.0)


def _roots(a: np.ndarray) -> list[tuple[complex, np.ndarray, bool]]:
    lam, vecs = np.linalg.eig(a)
    scale = max(1.0, max(abs(v) for v in lam))
    used, out = set(), []
    for i in np.argsort(-np.abs(lam)):
        if i in used:
            continue
        used.add(i)
        pair = False
        if abs(lam[i].imag) > 1e-12 * scale:
            free = [j for j in range(len(lam)) if j not in used]
            j = min(free, key=lambda j: abs(lam[j] - np.conj(lam[i])), default=None)
            if j is not None and abs(lam[j] - np.conj(lam[i])) < 1e-6 * max(1.0, abs(lam[i])):
                used.add(j)
                pair = True
        upper = lam[i].imag >= 0
        out.append((complex(lam[i]) if upper else complex(np.conj(lam[i])),
                    vecs[:, i] if upper else np.conj(vecs[:, i]), pair))
    return out


def _residual(a, lam, vec):
    return np.linalg.norm(a @ vec - lam * vec) / np.linalg.norm(vec)


def reference(a, names, mapping, units, v0):
    """(root, pair, content, shape, dominant, vector) per root, one root at a time."""
    a_norm, map_norm = np.linalg.norm(a, 2), np.linalg.norm(mapping, 2)
    out = []
    for lam, vec, pair in _roots(a):
        neutral = abs(lam) <= 1e-7 * a_norm
        if not neutral and _residual(a, lam, vec) > 1e-12 * a_norm:
            null = np.conj(np.linalg.svd(a - lam * np.eye(len(a)))[2][-1])
            vec = null if _residual(a, lam, null) < _residual(a, lam, vec) else vec
        image = mapping @ vec
        if np.linalg.norm(image) <= math.sqrt(2.0**-52) * map_norm * np.linalg.norm(vec):
            image = np.zeros_like(image)
        scales = np.array([_scale(n, units.get(n, ""), lam, v0, neutral) for n in names])
        content = {}
        for n, c in zip(names, np.abs(image) * scales, strict=True):
            group = GROUP.get(n, "other")
            if group != "position" or neutral:
                content[group] = content.get(group, 0.0) + c**2
        total = sum(content.values())
        content = {g: c / total for g, c in content.items()} if total > 0 else content
        dimensionless = image * scales
        k = int(np.argmax(np.abs(dimensionless)))
        if abs(dimensionless[k]) > 0:
            shape = image / image[k] / scales[k]
            vector = dimensionless / np.linalg.norm(dimensionless)
        else:
            shape = vector = np.zeros(len(names), dtype=complex)
        mags = [0.0 if GROUP.get(n) == "position" and not neutral else abs(d)
                for n, d in zip(names, dimensionless, strict=True)]
        top = max(mags)
        out.append((lam, pair, content, {n: (abs(c), cmath.phase(c)) for n, c in
                                         zip(names, shape, strict=True)},
                    [n for n, m in zip(names, mags, strict=True) if m >= 0.3 * top and m > 0],
                    vector))
    return out


def _assert_equal(modes, ref):
    assert len(modes) == len(ref)
    for m, (lam, pair, content, shape, dominant, vector) in zip(modes, ref, strict=True):
        assert m.eigenvalue == pytest.approx(lam, rel=1e-13, abs=1e-15)
        assert m.oscillatory == pair
        assert list(m.content) == list(content)
        assert [m.content[g] for g in content] == pytest.approx(list(content.values()),
                                                                 rel=1e-12, abs=1e-15)
        assert list(m.shape) == list(shape)
        # As complex numbers, up to one common phase: the component the shape is referred
        # to is the largest dimensionless one, and two can tie exactly in theory (a rate
        # over |lambda| and its angle), so rounding picks either.
        got = np.array([cmath.rect(*m.shape[n]) for n in shape])
        want = np.array([cmath.rect(*v) for v in shape.values()])
        turn = np.vdot(want, got)
        turn = turn / abs(turn) if abs(turn) > 0 else 1.0
        np.testing.assert_allclose(got, want * turn, rtol=0,
                                   atol=1e-12 * max(1.0, float(np.max(np.abs(want)))))
        assert m.dominant_states == dominant
        np.testing.assert_allclose(m.vector, vector, rtol=0, atol=1e-12)


@pytest.mark.parametrize("case", list(CASES))
def test_classification_equals_the_per_root_reference(sweeps, case):
    _, lms = sweeps[case]
    for lm in lms:
        motion = lm.motion
        ref = reference(lm.A, motion.names, motion.matrix,
                        {v.name: v.unit for v in motion.variables}, motion.reference_speed)
        _assert_equal(modes_of(lm), ref)


def test_typed_in_matrix_in_degrees_equals_the_per_root_reference(sweeps):
    # A longitudinal-lateral matrix typed in with degrees: states read by their names.
    _, lms = sweeps["bizjet", "euler", "flat"]
    lm = lms[1]
    keep = [lm.states.index(s) for s in ("u", "v", "w", "p", "q", "r", "phi", "theta")]
    deg = np.array([1, 1, 1, math.pi / 180, math.pi / 180, math.pi / 180, math.pi / 180,
                    math.pi / 180])
    a = np.diag(1 / deg) @ lm.A[np.ix_(keep, keep)] @ np.diag(deg)
    names = [lm.states[i] for i in keep]
    units = {"p": "deg/s", "q": "deg/s", "r": "deg/s", "phi": "deg", "theta": "deg"}
    ref = reference(a, names, np.eye(len(names)), units, 102.0)
    _assert_equal(classify_modes(a, names, units, reference_speed=102.0), ref)


def reference_tracks(lists):
    tracks = [[m] for m in lists[0]]
    for i in range(1, len(lists)):
        prev, cur = [t[-1] for t in tracks], lists[i]
        cost = np.ones((len(prev), len(cur)))
        for a, pm in enumerate(prev):
            for b, cm in enumerate(cur):
                if pm is not None and pm.oscillatory == cm.oscillatory and (
                        (pm.name == "neutral") == (cm.name == "neutral")):
                    cost[a, b] = 1.0 - abs(np.vdot(pm.vector, cm.vector))
        rows, cols = linear_sum_assignment(cost)
        for t in tracks:
            t.append(None)
        for a, b in zip(rows, cols, strict=True):
            tracks[a][-1] = cur[b]
        tracks += [[None] * i + [cm] for b, cm in enumerate(cur) if b not in set(cols)]
    return tracks


@pytest.mark.parametrize("case", list(CASES))
def test_tracks_equal_the_pairwise_reference(sweeps, case):
    model, lms = sweeps[case]
    lists = [modes_of(lm) for lm in lms]
    got = track_modes(lists, model.states.names)
    want = reference_tracks(lists)
    assert [[id(m) for m in t] for t in got] == [[id(m) for m in t] for t in want]
