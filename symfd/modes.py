"""Eigenmotion classification from eigenvector content (chapter 1 of the summary).

:func:`classify_modes` takes any square state matrix with named states — a
symfd linear model or a matrix typed in from a textbook — and returns
:class:`Mode` objects named from what each eigenvector moves:

==============  ================================================================
name            content
==============  ================================================================
short_period    oscillation in angle of attack (alpha or w) and q, little speed
phugoid         slow oscillation in speed, theta and h, alpha nearly constant
height          the slow real root of the density gradient (h a state)
roll            real root dominated by roll rate and bank, little heading
spiral          real root dominated by bank and heading
dutch_roll      oscillation in sideslip (beta or v), r and p
==============  ================================================================

and, named honestly instead of forced into those boxes: ``short_period_split``
(a short period split into two real roots), ``speed`` (a real root in speed:
the split phugoid), ``roll_spiral`` (a coupled roll-spiral oscillation, the
lateral phugoid), ``dutch_roll_split`` (a real root led by sideslip),
``heading`` (a further slow real root in heading only, e.g. the heading and
position roots that the Earth's rotation moves off zero), ``coupled``
(longitudinal-lateral coupling, e.g. in turns), ``neutral`` (zero eigenvalues
of ignorable states such as x, y, psi; reported, not dropped).

**What a mode is about, not how the model is written.** A symfd linear model
carries a :class:`MotionMap` (built by :func:`symfd.linearize.motion_map` from
the model's own kinematics): the Jacobian of the body-axis motion variables
(:data:`MOTION_VARIABLES`: airspeed V, alpha, beta, the body's angular rates
p, q, r relative to the local NED frame, its small rotations phi_b, theta_b,
psi_b about the body axes, height h) with respect to the model's states.
Eigenvectors are mapped into that space before naming, so the same motion gets
the same name in Euler, quaternion, DCM or rotating-Earth (V_N, V_E, V_D)
form. A matrix typed in from a textbook is read by its state names (u, v, w or
V, alpha, beta; p, q, r; phi, theta, psi; x, y, z or h).

**Structure, then content.** The modes are sorted into longitudinal, lateral,
coupled (neither share below a quarter of the other) and non-aircraft ones by
their content. In a longitudinal set two oscillations are the short period
(faster) and the phugoid (slower); a single one is named by alpha against
speed content. In a lateral set, real roots led by sideslip (its share at least
0.1 of the larger of the roll and yaw shares) are ``dutch_roll_split``; of the
others the fastest is the roll, the next the spiral, slower ones ``heading``
(a lone one is the roll if its roll share is at least its yaw share, else the
spiral). A lateral oscillation beside two such real
roots is the Dutch roll whatever its |phi/beta| (large for transports at cruise
and fighters); of two lateral oscillations the one with the larger sideslip
share is the Dutch roll and the other the ``roll_spiral``; a lone oscillation
without roll and spiral roots is the Dutch roll if its sideslip share is at
least 0.01 of its roll share, else the ``roll_spiral``.

**Neutral roots.** |lambda| <= ``zero_tol`` * ||A||_2 (default ``zero_tol`` =
1e-7, about 7 sqrt(machine epsilon): a defective double zero root, such as y
and psi in level flight, is computed as a pair up to ~sqrt(eps) ||A||_2 from
zero) is a neutral root: named
``neutral``, ``damping_ratio`` NaN (undefined; None in JSON, '-' in tables,
left out of plots), no period, time constant or time to half, ``stable`` None.

**Many points at once.** :func:`modes_of_many` classifies a sweep's linear models
together: one stacked eigen-decomposition and spectral norms, the naming rules as array
arithmetic over all roots (ranks by speed per point), each :class:`Mode` built once;
:func:`classify_modes` is its one-point case, so the names and numbers are the same.

Content is measured on dimensionless, unit-independent scales: velocity
components over the reference speed V0 (w/V0 ~ alpha, v/V0 ~ beta, u/V0 ~
dV/V), angular rates over |lambda| (q/|lambda| ~ theta), heights and
positions times g/V0^2 (an energy-height scale, g dh/V0^2 ~ dV/V0); the same
mode in [u, w] or [V, alpha], in radians or degrees, gets the same name. The
ignorable positions x, y take no part in naming. V0 defaults to |A[w, q]|
(w_dot contains u0 q) or |A[v, r]| when those states are there.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from itertools import compress
from typing import Any, cast

import numpy as np

from symfd.constants import STANDARD_GRAVITY
from symfd.errors import ModelError
from symfd.model import Variable

GROUPS = {
    "speed": ("u", "V", "airspeed"),
    "aoa": ("w", "alpha"),
    "pitch": ("q", "theta", "theta_b"),
    "height": ("h", "z"),
    "sideslip": ("v", "beta"),
    "roll": ("p", "phi", "phi_b"),
    "yaw": ("r", "psi", "psi_b"),
    "position": ("x", "y"),
}
LONGITUDINAL_GROUPS = ("speed", "aoa", "pitch", "height")
LATERAL_GROUPS = ("sideslip", "roll", "yaw")
NAMING_GROUPS = (*LONGITUDINAL_GROUPS, *LATERAL_GROUPS)
"""The groups whose shares name the modes (the columns of the naming arithmetic)."""
LONGITUDINAL_NAMES = (*(n for g in LONGITUDINAL_GROUPS for n in GROUPS[g]), "V_N", "V_D")
"""Variables of the longitudinal motion: those of its groups and the NED velocity in the
plane of symmetry of level flight (V_N, V_D); the one list (linearize reads it)."""
LATERAL_NAMES = (*(n for g in LATERAL_GROUPS for n in GROUPS[g]), "V_E", "y")
"""Variables of the lateral-directional motion: those of its groups, V_E and y."""
RATE_STATES = ("p", "q", "r")
VELOCITY_STATES = ("u", "v", "w", "V", "airspeed")
POSITION_STATES = ("x", "y", "z", "h")
ANGLE_UNITS = {"rad": 1.0, "deg": math.pi / 180.0}
LENGTH_UNITS = {"m": 1.0, "m/s": 1.0, "ft": 0.3048, "ft/s": 0.3048}
ZERO_TOL = 1e-7  # relative to ||A||_2; about 7 sqrt(eps), see the module docstring
UNSEEN_TOL = math.sqrt(np.finfo(float).eps)  # |M v| / (||M|| |v|) below: round-off only
LN2 = math.log(2)
EIGENVECTOR_TOL = 1e-12  # |A v - lam v| / |v| below this times ||A||: no SVD refinement
MOTION_VARIABLES = (
    Variable("V", "m/s", "airspeed perturbation"),
    Variable("alpha", "rad", "angle-of-attack perturbation", "body"),
    Variable("beta", "rad", "sideslip-angle perturbation", "body"),
    Variable("p", "rad/s", "roll rate of the body relative to the local NED frame", "body"),
    Variable("q", "rad/s", "pitch rate of the body relative to the local NED frame", "body"),
    Variable("r", "rad/s", "yaw rate of the body relative to the local NED frame", "body"),
    Variable("phi_b", "rad", "small rotation of the body about x_b (relative to local NED)",
             "body"),
    Variable("theta_b", "rad", "small rotation of the body about y_b (relative to local NED)",
             "body"),
    Variable("psi_b", "rad", "small rotation of the body about z_b (relative to local NED)",
             "body"),
    Variable("h", "m", "height perturbation"),
)


@dataclass(frozen=True, eq=False)
class MotionMap:
    """``m = matrix @ dx``: the body-axis motion variables of a model's state perturbation.

    Attributes
    ----------
    matrix : (len(variables), len(states)) Jacobian at the operating point
    states : the model states of the columns
    reference_speed : airspeed V0 at the operating point [m/s]
    variables : the motion variables of the rows (:data:`MOTION_VARIABLES`)
    """

    matrix: np.ndarray
    states: tuple[str, ...]
    reference_speed: float
    variables: tuple[Variable, ...] = MOTION_VARIABLES

    def __post_init__(self) -> None:
        object.__setattr__(self, "matrix", np.asarray(self.matrix, dtype=float))
        object.__setattr__(self, "states", tuple(self.states))
        shape = (len(self.variables), len(self.states))
        if self.matrix.shape != shape:
            raise ModelError(f"motion map of shape {self.matrix.shape}: expected {shape} for "
                             f"{len(self.variables)} motion variables and states "
                             f"{', '.join(self.states)}")
        if not np.all(np.isfinite(self.matrix)):
            raise ModelError("the motion map has non-finite entries: expected finite "
                             "Jacobians at the operating point")
        if not (math.isfinite(self.reference_speed) and self.reference_speed > 0):
            raise ModelError(f"reference_speed = {self.reference_speed!r}: expected a positive "
                             "speed [m/s]")

    @property
    def names(self) -> list[str]:
        """Names of the motion variables (rows)."""
        return [v.name for v in self.variables]

    def columns(self, states: Sequence[str]) -> MotionMap:
        """The map of a subsystem with only ``states`` (the others held at zero)."""
        idx = [self.states.index(s) for s in states]
        return MotionMap(self.matrix[:, idx], tuple(states), self.reference_speed,
                         self.variables)

    def through(self, right_inverse: np.ndarray, states: Sequence[str]) -> MotionMap:
        """The map in new state variables ``z`` with ``dx = right_inverse @ z``."""
        return MotionMap(self.matrix @ right_inverse, tuple(states), self.reference_speed,
                         self.variables)


@dataclass
class Mode:
    """One eigenmotion.

    Attributes
    ----------
    name : see the module docstring
    eigenvalues : the root, or the complex pair (upper first) [1/s]
    natural_frequency : omega_n = |lambda| [rad/s]
    damping_ratio : zeta = -Re(lambda)/|lambda| [-]; NaN for a neutral root
    period : damped period 2 pi / Im(lambda) [s] (oscillatory modes, else None)
    time_constant : 1/|lambda| [s] (real modes, else None)
    time_to_half, time_to_double : ln 2 / |Re(lambda)| [s], whichever applies
    stable : Re(lambda) < 0; None for a neutral (zero) root
    shape : variable -> (magnitude, phase [rad], in (-pi, pi], 0 for a zero component)
        of the eigenvector, in the variable's own unit, largest dimensionless component
        scaled to 1 (a :class:`ModeShape`, read-only); the
        variables are the states of a typed-in matrix (Euler angles as body
        rotations when ``attitude`` is given), or the motion variables
        (:data:`MOTION_VARIABLES`) for a linear model with a motion map
    dominant_states : variables whose dimensionless content is >= 30 % of the largest
        (the ignorable positions x, y are listed only for neutral modes)
    content : group -> share of the dimensionless content (sums to 1)
    vector : the dimensionless eigenvector over the variables of ``shape``, unit norm
    """

    name: str
    eigenvalues: tuple[complex, ...]
    natural_frequency: float
    damping_ratio: float
    period: float | None
    time_constant: float | None
    time_to_half: float | None
    time_to_double: float | None
    stable: bool | None
    shape: Mapping[str, tuple[float, float]]
    dominant_states: list[str]
    content: dict[str, float] = field(default_factory=dict)
    vector: np.ndarray | None = field(default=None, repr=False)

    @property
    def eigenvalue(self) -> complex:
        """The root (upper one of a pair)."""
        return self.eigenvalues[0]

    @property
    def oscillatory(self) -> bool:
        """A complex pair."""
        return len(self.eigenvalues) == 2

    def to_dict(self) -> dict[str, Any]:
        """Plain data (eigenvalues as [re, im] pairs; a neutral root's damping ratio None)."""
        zeta = self.damping_ratio if math.isfinite(self.damping_ratio) else None
        return {"name": self.name,
                "eigenvalues": [[float(e.real), float(e.imag)] for e in self.eigenvalues],
                "natural_frequency": self.natural_frequency, "damping_ratio": zeta,
                "period": self.period, "time_constant": self.time_constant,
                "time_to_half": self.time_to_half, "time_to_double": self.time_to_double,
                "stable": self.stable, "dominant_states": list(self.dominant_states),
                "content": dict(self.content)}


def _check(a: Any, states: Sequence[str]) -> np.ndarray:
    arr = np.asarray(a, dtype=float)
    if arr.ndim != 2 or arr.shape[0] != arr.shape[1]:
        raise ModelError(f"expected a square state matrix, got shape {arr.shape}")
    if len(states) != arr.shape[0]:
        raise ModelError(f"got {len(states)} state names for a {arr.shape[0]}x{arr.shape[1]} "
                         f"matrix: {', '.join(states)}")
    if len(set(states)) != len(states):
        raise ModelError(f"state names must be unique, got {', '.join(states)}")
    if not np.all(np.isfinite(arr)):
        bad = np.argwhere(~np.isfinite(arr))[0]
        raise ModelError(f"the state matrix has a non-finite entry A[{bad[0]}, {bad[1]}] = "
                         f"{arr[bad[0], bad[1]]} (row {states[bad[0]]}, column "
                         f"{states[bad[1]]})")
    return arr


_GROUP_OF = {n: g for g, names in reversed(GROUPS.items()) for n in names}
"""Variable -> its group (the first group that lists it)."""


def _group(state: str) -> str | None:
    return _GROUP_OF.get(state)


@dataclass(frozen=True)
class _Layout:
    """What naming needs to know of the variables, independent of the point.

    Attributes
    ----------
    unit_factor : per variable, the factor from its unit to SI/radians
    velocity, rate, position : per variable, whether it is a velocity, rate or position
    drifting : per variable, whether it is an ignorable position (x, y: group 'position')
    groups : the groups in the order of the variables ('other' for unknown variables)
    members : (variables x groups) 0/1 membership
    moving_groups : indices of the groups that count for a moving (not neutral) root: all
        but the ignorable positions
    """

    unit_factor: np.ndarray
    velocity: np.ndarray
    rate: np.ndarray
    position: np.ndarray
    drifting: np.ndarray
    groups: tuple[str, ...]
    members: np.ndarray
    moving_groups: np.ndarray


@functools.lru_cache(maxsize=64)
def _layout(names: tuple[str, ...], units: tuple[tuple[str, str], ...]) -> _Layout:
    unit_of = dict(units)
    factors = []
    for s in names:
        unit = unit_of.get(s, "")
        factors.append(ANGLE_UNITS["deg"] if unit in ("deg", "deg/s")
                       else LENGTH_UNITS[unit] if unit in ("ft/s", "ft") else 1.0)
    group_of = [_group(s) or "other" for s in names]
    groups = tuple(dict.fromkeys(group_of))
    members = np.array([[float(g == name) for name in groups] for g in group_of]).reshape(
        len(names), len(groups))
    velocity, rate, position = (np.array([s in kind for s in names], dtype=bool)
                                for kind in (VELOCITY_STATES, RATE_STATES, POSITION_STATES))
    return _Layout(np.array(factors), velocity, rate, position,
                   np.array([g == "position" for g in group_of], dtype=bool), groups, members,
                   np.array([i for i, g in enumerate(groups) if g != "position"], dtype=int))


def _scales(layout: _Layout, lam: np.ndarray, reference_speed: np.ndarray,
            neutral: np.ndarray) -> np.ndarray:
    """Factors that make eigenvector components dimensionless angles: one row per root of
    ``lam`` (``reference_speed``: its point's V0), one column per variable. Velocities over
    V0, positions times g/V0^2 (g dh/V0^2 ~ dV/V0), rates over |lambda| (rates and angles
    are not comparable at lambda = 0, so a neutral root's rates are taken as they are),
    each in SI/radians."""
    v0 = reference_speed[:, None]
    fixed = np.where(layout.velocity[None, :], 1.0 / v0,
                     np.where(layout.position[None, :], STANDARD_GRAVITY / v0**2, 1.0))
    magnitude = np.where(neutral, 1.0, np.abs(lam))
    per_root = np.where(layout.rate[None, :] & ~neutral[:, None], 1.0 / magnitude[:, None],
                        1.0)
    return per_root * (fixed * layout.unit_factor[None, :])


def _contents(scaled: np.ndarray, layout: _Layout, neutral: np.ndarray
              ) -> tuple[list[dict[str, float]], np.ndarray]:
    """Share of each row's dimensionless eigenvector (``scaled``, magnitudes) in each group
    (sums to 1), the groups in the order of the variables; positions only for neutral
    roots (the others drift along). Also, as an array (rows x :data:`NAMING_GROUPS`,
    0 for a group without variables), the shares among the moving groups."""
    sums = scaled**2 @ layout.members
    tables = []
    for part in (sums[:, layout.moving_groups], sums):
        total = part.sum(axis=1, keepdims=True)
        tables.append(np.divide(part, total, out=part.copy(), where=total > 0))
    keys = ([layout.groups[c] for c in layout.moving_groups.tolist()], list(layout.groups))
    moving = [keys[0].index(g) if g in keys[0] else -1 for g in NAMING_GROUPS]
    shares = np.where(np.array(moving) >= 0, tables[0][:, moving], 0.0)
    lists = [t.tolist() for t in tables]
    return [dict(zip(keys[still], lists[still][i], strict=True))
            for i, still in enumerate(neutral.tolist())], shares


def _reference_speed(a: np.ndarray, states: Sequence[str], units: dict[str, str]) -> float:
    """V0 [m/s] from the u0 q term of w_dot (or u0 r of v_dot), in the velocity's unit."""
    idx = {s: i for i, s in enumerate(states)}
    for row, col in (("w", "q"), ("v", "r")):
        if row in idx and col in idx and abs(a[idx[row], idx[col]]) > 1.0:
            ratio = LENGTH_UNITS.get(units.get(row, "m/s"), 1.0) / ANGLE_UNITS.get(
                units.get(col, "rad/s").removesuffix("/s"), 1.0)
            return float(abs(a[idx[row], idx[col]])) * ratio
    return 100.0


def _attitude_map(states: Sequence[str], units: dict[str, str],
                  attitude: tuple[float, float] | None) -> np.ndarray:
    """Identity, with Euler-angle perturbations as body-axis small rotations when asked."""
    out = np.eye(len(states))
    if attitude is None or not all(s in states for s in ("phi", "theta", "psi")):
        return out
    from symfd.attitude import euler_rate_matrix

    idx = [list(states).index(s) for s in ("phi", "theta", "psi")]
    to_rad = np.array([ANGLE_UNITS.get(units.get(states[i], "rad"), 1.0) for i in idx])
    rate_matrix = np.asarray(euler_rate_matrix(*attitude), dtype=float)
    out[np.ix_(idx, idx)] = np.diag(1.0 / to_rad) @ rate_matrix @ np.diag(to_rad)
    return out


def classify_modes(A: Any, states: Sequence[str], units: dict[str, str] | None = None,
                   reference_speed: float | None = None, zero_tol: float = ZERO_TOL,
                   attitude: tuple[float, float] | None = None,
                   motion: MotionMap | None = None) -> list[Mode]:
    """Eigenmotions of ``A`` with named ``states`` (see the module docstring).

    Parameters
    ----------
    A : square state matrix
    states : state names (u, v, w or V, alpha, beta; p, q, r; phi, theta, psi; x, y, z or h)
    units : state -> unit, for states not in SI/radians ('deg', 'deg/s', 'ft/s', 'ft')
    reference_speed : V0 [m/s] for velocity and height states (default: the motion
        map's, else |A[w, q]| or |A[v, r]| if those states are there, else 100 m/s)
    zero_tol : |lambda| <= zero_tol * ||A||_2 is a neutral root
    attitude : trim roll and pitch angles (phi0, theta0) [rad]; with phi, theta
        and psi all states, their perturbations are measured as the small body-axis
        rotation ``L(phi0, theta0) [dphi, dtheta, dpsi]`` (eq. 5.39), so that in a
        banked turn a body pitching motion counts as pitch, not as heading change
    motion : the model's map to the motion variables (see :class:`MotionMap`); the
        states are then read through it, not by their names
    """
    a = _check(A, states)
    names, mapping, units, v0 = _variables(a, states, dict(units or {}), reference_speed,
                                           attitude, motion)
    return _classify(a[None], mapping[None], np.array([v0]), states, names, units,
                     zero_tol)[0]


def modes_of_many(models: Sequence[Any], zero_tol: float = ZERO_TOL) -> list[list[Mode]]:
    """The classified modes of many linear models at once, as :func:`modes_of` names them.

    Models with the same states, units and kind of motion map (a sweep's) are
    classified together: one stacked eigen-decomposition, spectral norms and
    vectorised naming arithmetic for all their points; the names and numbers are
    those of :func:`modes_of` for each model alone.

    Parameters
    ----------
    models : :class:`symfd.linearize.LinearModel` objects (or any with ``A``,
        ``states``, ``units``, ``motion``, ``reference_speed`` and ``x0``)
    zero_tol : |lambda| <= zero_tol * ||A||_2 is a neutral root

    Returns
    -------
    list of list of Mode
        Per model, its modes in the order of :func:`modes_of`.
    """
    groups: dict[tuple[Any, ...], list[int]] = {}
    prepared = []
    for i, lm in enumerate(models):
        states, units, motion = list(lm.states), dict(lm.units), getattr(lm, "motion", None)
        attitude = None if motion is not None else (lm.x0.get("phi", 0.0),
                                                    lm.x0.get("theta", 0.0))
        speed = None if motion is not None else lm.reference_speed
        try:
            a = _check(lm.A, states)
            names, mapping, var_units, v0 = _variables(a, states, units, speed, attitude,
                                                       motion)
        except ModelError as err:
            raise ModelError(f"linear model {i}: {err}") from None
        prepared.append((a, mapping, v0))
        key = (tuple(states), tuple(names), tuple(sorted(var_units.items())))
        groups.setdefault(key, []).append(i)
    out: list[list[Mode]] = [[] for _ in models]
    for (states, names, units), members in groups.items():
        stack, maps, speeds = (np.array([prepared[i][k] for i in members]) for k in range(3))
        for i, modes in zip(members, _classify(stack, maps, speeds, states, list(names),
                                               dict(units), zero_tol), strict=True):
            out[i] = modes
    return out


def _classify(a: np.ndarray, mapping: np.ndarray, v0: np.ndarray, states: Sequence[str],
              names: Sequence[str], units: dict[str, str], zero_tol: float
              ) -> list[list[Mode]]:
    """The named modes of a stack of state matrices ``a`` (points x n x n) with the maps
    ``mapping`` (points x variables x n) to the variables ``names`` and their V0 ``v0``."""
    if not zero_tol >= 0:
        raise ModelError(f"zero_tol = {zero_tol!r}: expected a non-negative tolerance")
    if not a.shape[1]:
        return [[] for _ in range(a.shape[0])]
    a_norm, map_norm = _norm2(a), _norm2(mapping)
    lam, vecs, pair, valid = _roots(a)
    neutral = np.abs(lam) <= zero_tol * a_norm[:, None]
    count = np.count_nonzero(valid, axis=1)
    vecs = _refined(a, lam, vecs, valid & ~neutral, a_norm, count)
    images = _products(mapping, vecs, count)  # points x variables x roots
    moves = _norms(images, 1) > UNSEEN_TOL * map_norm[:, None] * _norms(vecs, 1)
    images = images * moves[:, None, :]  # no motion: moves only what the map does not see
    point = np.nonzero(valid)[0]
    lam, pair, neutral = lam[valid], pair[valid], neutral[valid]
    images, vecs = images.transpose(0, 2, 1)[valid], vecs.transpose(0, 2, 1)[valid]
    layout = _layout(tuple(names), tuple(sorted(units.items())))
    scales = _scales(layout, lam, v0[point], neutral)
    contents, shares = _contents(np.abs(images) * scales, layout, neutral)
    wn = np.array([abs(root) for root in lam.tolist()])  # Python's |z|: numpy's differs in ulps
    mode_names = _names(point, wn, pair, neutral, shares)
    own = _owners(vecs, np.abs(images * scales), _own_states(states, mapping)[point],
                  neutral)
    for i in np.flatnonzero(own >= 0).tolist():  # an engine or actuator mode: its state
        mode_names[i] = states[own[i]]
    modes = _modes(lam, wn, pair, images, scales, names, layout, neutral, contents,
                   mode_names, own >= 0)
    bounds = np.cumsum(count).tolist()
    return [modes[start:end] for start, end in zip([0, *bounds[:-1]], bounds, strict=True)]


def _norms(m: np.ndarray, axis: int) -> np.ndarray:
    """Euclidean norms of the rows (``axis`` 1) or columns (0) of a complex matrix (what
    ``np.linalg.norm(m, axis=axis)`` computes, without its dispatch)."""
    return np.sqrt(np.add.reduce((m.conj() * m).real, axis=axis))


def _products(m: np.ndarray, v: np.ndarray, count: np.ndarray) -> np.ndarray:
    """``m[i] @ v[i]`` for every point ``i``, over its ``count[i]`` roots (columns; zeros
    beyond), each a plain matrix product: a stacked or padded product rounds otherwise,
    so that a point's figures would depend on the points beside it."""
    out = np.zeros((m.shape[0], m.shape[1], v.shape[2]), dtype=complex)
    for i, k in enumerate(count.tolist()):
        out[i, :, :k] = m[i] @ np.ascontiguousarray(v[i, :, :k])
    return out


def _norm2(m: np.ndarray) -> np.ndarray:
    """The spectral norms (largest singular values) of a stack of matrices, 0 for empty
    ones."""
    if not m.size:
        return np.zeros(m.shape[0])
    return np.linalg.svd(m, compute_uv=False)[:, 0]


def _own_states(states: Sequence[str], mapping: np.ndarray) -> np.ndarray:
    """Per point (rows), the states that move no motion variable and are not positions
    (engine, actuators)."""
    position = np.array([s in POSITION_STATES for s in states], dtype=bool)
    return ~np.any(mapping, axis=1) & ~position[None, :]


def _owners(vecs: np.ndarray, motion: np.ndarray, own: np.ndarray, neutral: np.ndarray
            ) -> np.ndarray:
    """Per root, the index of the own state (see :func:`_own_states`; ``own``: per root,
    those of its point) that dominates its mode, -1 where none does: its magnitude (per
    unit of its own) exceeds every scaled motion variable's (``motion``: the scaled
    magnitudes, one row per root; ``vecs``: the eigenvectors, one row per root)."""
    if not own.any():
        return np.full(len(neutral), -1)
    magnitude = np.where(own, np.abs(vecs), -1.0)
    top = np.argmax(magnitude, axis=1)
    largest = magnitude[np.arange(len(top)), top]
    owned = ~neutral & (largest > np.max(motion, axis=1, initial=0.0))
    return np.where(owned, top, -1)


def _variables(a: np.ndarray, states: Sequence[str], units: dict[str, str],
               reference_speed: float | None, attitude: tuple[float, float] | None,
               motion: MotionMap | None) -> tuple[list[str], np.ndarray, dict[str, str], float]:
    """Names, map from the states, units and V0 of the variables the modes are named in."""
    if motion is not None:
        if list(motion.states) != list(states):
            raise ModelError(f"the motion map is for states {', '.join(motion.states)}: "
                             f"expected {', '.join(states)}")
        names, mapping = motion.names, motion.matrix
        units = {v.name: v.unit for v in motion.variables}
        v0 = motion.reference_speed if reference_speed is None else float(reference_speed)
    else:
        names, mapping = list(states), _attitude_map(states, units, attitude)
        v0 = (_reference_speed(a, states, units) if reference_speed is None
              else float(reference_speed))
    if not v0 > 0:
        raise ModelError(f"reference_speed = {v0!r}: expected a positive speed [m/s]")
    return names, mapping, units, v0


def _roots(a: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Per point of the stack ``a``: its roots (a pair as its upper root) fastest first,
    their eigenvectors (columns), which are pairs and which entries are roots (a point
    with pairs has fewer roots than states; its rows end in padding)."""
    lam, vecs = np.linalg.eig(a)
    # complex even where a stack has real roots only: a point's arithmetic (complex
    # division rounds unlike real) must not depend on the points beside it
    lam, vecs = lam.astype(complex), vecs.astype(complex)
    size = np.abs(lam)
    scale = np.maximum(1.0, np.max(size, axis=1))
    complex_root = (np.abs(lam.imag) > 1e-12 * scale[:, None]).tolist()
    distance = np.abs(lam[:, None, :] - np.conj(lam)[:, :, None])  # |lam_j - conj(lam_i)|
    tolerance = (1e-6 * np.maximum(1.0, size)).tolist()
    keep = np.zeros(lam.shape, dtype=int)
    pair = np.zeros(lam.shape, dtype=bool)
    count = np.zeros(lam.shape[0], dtype=int)
    for p, (order, gaps, tol, cplx) in enumerate(zip(
            np.argsort(-size, axis=1).tolist(), distance.tolist(), tolerance, complex_root,
            strict=True)):
        kept, paired = _pairs(order, gaps, tol, cplx)
        count[p] = len(kept)
        keep[p, :count[p]], pair[p, :count[p]] = kept, paired
    points = np.arange(lam.shape[0])[:, None]
    roots = lam[points, keep]
    vectors = vecs[points[:, :, None], np.arange(lam.shape[1])[None, :, None], keep[:, None, :]]
    lower = roots.imag < 0
    return (np.where(lower, np.conj(roots), roots),
            np.where(lower[:, None, :], np.conj(vectors), vectors), pair,
            np.arange(lam.shape[1])[None, :] < count[:, None])


def _pairs(order: list[int], distance: list[list[float]], tolerance: list[float],
           complex_root: list[bool]) -> tuple[list[int], list[bool]]:
    """The roots kept (in ``order``, fastest first) and whether each is paired: a complex
    root with the unused root nearest to its conjugate (``distance[i][j]``: from root j to
    the conjugate of root i; the first of equals) if nearer than ``tolerance[i]``."""
    unused = [True] * len(order)
    keep, pair = [], []
    for i in order:
        if not unused[i]:
            continue
        unused[i] = False
        best, dist = -1, math.inf
        if complex_root[i]:
            for j, d in enumerate(distance[i]):
                if unused[j] and d < dist:
                    best, dist = j, d
        paired = dist < tolerance[i]
        if paired:
            unused[best] = False
        keep.append(i)
        pair.append(paired)
    return keep, pair


def _refined(a: np.ndarray, lam: np.ndarray, vecs: np.ndarray, moving: np.ndarray,
             a_norm: np.ndarray, count: np.ndarray) -> np.ndarray:
    """``vecs`` (per point, columns; ``count`` roots) with those of ``moving`` roots whose
    residual exceeds :data:`EIGENVECTOR_TOL` ``||A||`` replaced by the null vector of
    ``A - lam I``."""
    residual = _norms(_products(a, vecs, count) - vecs * lam[:, None, :], 1) / _norms(vecs, 1)
    bad = np.argwhere(moving & (residual > EIGENVECTOR_TOL * a_norm[:, None]))
    if not bad.size:
        return vecs
    out = vecs.copy()
    for p, i in bad.tolist():
        out[p, :, i] = _null_vector(a[p], complex(lam[p, i]), vecs[p, :, i])
    return out


def _null_vector(a: np.ndarray, lam: complex, vec: np.ndarray) -> np.ndarray:
    """The eigenvector of ``lam`` as the null vector of ``A - lam I`` (SVD).

    LAPACK's eigenvectors can be far off when a large defective zero block sits
    beside the root (a DCM model's positions and nine attitude states: residual
    ``|A v - lam v|`` of order 1); the smallest right singular vector is not.
    Only asked for when LAPACK's residual exceeds :data:`EIGENVECTOR_TOL` ``||A||``.
    """
    null = np.conj(np.linalg.svd(a - lam * np.eye(a.shape[0]))[2][-1])
    return null if _residual(a, lam, null) < _residual(a, lam, vec) else vec


def _residual(a: np.ndarray, lam: complex, vec: np.ndarray) -> float:
    return float(np.linalg.norm(a @ vec - lam * vec) / np.linalg.norm(vec))


def _modes(lam: np.ndarray, wn: np.ndarray, pair: np.ndarray, images: np.ndarray,
           scales: np.ndarray,
           names: Sequence[str], layout: _Layout, neutral: np.ndarray,
           contents: list[dict[str, float]], mode_names: list[str], owned: np.ndarray
           ) -> list[Mode]:
    """The modes of the roots ``lam`` (magnitudes ``wn``) from their eigenvectors' images
    (rows), the
    variables' ``scales`` (rows), their ``contents`` and names, all roots at once; an
    ``owned`` root's dominant state is its name."""
    dimensionless = images * scales
    size = np.abs(dimensionless)
    mags = np.where(layout.drifting[None, :] & ~neutral[:, None], 0.0, size)  # x, y drift
    rows = np.arange(len(lam))
    k = np.argmax(size, axis=1)
    lead = size[rows, k]
    unseen = lead == 0  # a neutral root of states outside the motion variables: a zero row
    pivot = images[rows, k]
    pivot[unseen] = 1.0  # a zero row stays zero
    normalised = images / pivot[:, None] * (1.0 / scales[rows, k])[:, None]
    lead[unseen] = 1.0
    relative = dimensionless / lead[:, None]  # largest component 1: no underflow in the norm
    norms = _norms(relative, 1)
    norms[unseen] = 1.0
    vectors = relative / norms[:, None]
    size = np.abs(normalised)
    # phases in (-pi, pi] whatever the sign of a zero imaginary part (-pi for -0.0); an
    # exact zero has no phase: 0, not the pi of a zero's sign left by round-off
    phase = np.angle(normalised)
    phase = np.where(size > 0, np.where(phase == -math.pi, math.pi, phase), 0.0)
    shapes = _ShapeTable(tuple(names), size, phase)
    top = np.max(mags, axis=1, initial=0.0)
    dominant = ((mags >= 0.3 * top[:, None]) & (mags > 0)).tolist()
    figures = _figures(lam, wn, pair, neutral)
    return [Mode(mode_names[i], root, *fig, ModeShape(shapes, i),
                 [mode_names[i]] if mine else list(compress(names, dominant[i])),
                 contents[i], vectors[i])
            for i, (root, fig, mine) in enumerate(zip(_eigenvalues(lam, pair), figures,
                                                      owned.tolist(), strict=True))]


def _eigenvalues(lam: np.ndarray, pair: np.ndarray) -> list[tuple[complex, ...]]:
    """Per root, the root or the complex pair (upper first)."""
    return [(root, root.conjugate()) if paired else (root,)
            for root, paired in zip(lam.tolist(), pair.tolist(), strict=True)]


_Figures = tuple[float, float, float | None, float | None, float | None, float | None,
                 bool | None]


def _figures(lam: np.ndarray, wn: np.ndarray, pair: np.ndarray, neutral: np.ndarray
             ) -> list[_Figures]:
    """Per root (magnitudes ``wn``): omega_n, zeta, period, time constant, time to half
    and to double, stable (see :class:`Mode`; None where a figure does not apply, zeta NaN
    for a neutral root)."""
    re, im = lam.real, lam.imag
    moving = ~neutral
    with np.errstate(divide="ignore", invalid="ignore"):
        columns = [
            (wn, None), (np.where(moving, -re / wn, math.nan), None),
            (2 * math.pi / im, pair & moving), (1.0 / np.abs(re), moving & ~pair),
            (LN2 / -re, (re < 0) & moving), (LN2 / re, (re > 0) & moving), (re < 0, moving)]
        lists = [v.tolist() if m is None else
                 [x if keep else None for x, keep in zip(v.tolist(), m.tolist(), strict=True)]
                 for v, m in columns]
    return cast(list[_Figures], list(zip(*lists, strict=True)))


class _ShapeTable:
    """The shapes of many modes: variable names, magnitudes and phases (one row per mode)."""

    __slots__ = ("index", "magnitude", "names", "phase")

    def __init__(self, names: tuple[str, ...], magnitude: np.ndarray, phase: np.ndarray):
        self.names, self.magnitude, self.phase = names, magnitude, phase
        self.index = {n: j for j, n in enumerate(names)}


class ModeShape(Mapping[str, tuple[float, float]]):
    """A mode's shape, variable -> (magnitude, phase [rad]) (see :class:`Mode`): a
    read-only mapping over one row of the shapes of all modes classified together."""

    __slots__ = ("_row", "_table")

    def __init__(self, table: _ShapeTable, row: int) -> None:
        self._table, self._row = table, row

    def __getitem__(self, name: str) -> tuple[float, float]:
        j = self._table.index[name]
        return (float(self._table.magnitude[self._row, j]),
                float(self._table.phase[self._row, j]))

    def __iter__(self) -> Iterator[str]:
        return iter(self._table.names)

    def __len__(self) -> int:
        return len(self._table.names)

    def __repr__(self) -> str:
        return repr(dict(self.items()))


NAMES = ("neutral", "oscillation", "aperiodic", "coupled", "short_period", "phugoid",
         "height", "short_period_split", "speed", "dutch_roll_split", "roll", "spiral",
         "heading", "roll_spiral", "dutch_roll")
"""The names :func:`classify_modes` gives (besides the own states' names)."""
_CODE = {name: code for code, name in enumerate(NAMES)}


def _names(point: np.ndarray, wn: np.ndarray, pair: np.ndarray, neutral: np.ndarray,
           shares: np.ndarray) -> list[str]:
    """The names of the roots (magnitudes ``wn``) of the points ``point`` from their
    ``shares`` of :data:`NAMING_GROUPS` (rows): by family and content, all roots at once,
    then by the family's structure at each point (see the module docstring)."""
    speed, aoa, pitch, height, sideslip, roll, yaw = shares.T
    lon, lat = speed + aoa + pitch + height, sideslip + roll + yaw
    other = lon + lat < 0.5  # not an aircraft's states: name the kind of motion only
    coupled = np.minimum(lon, lat) > 0.25 * np.maximum(lon, lat)
    led = sideslip >= 0.1 * np.maximum(roll, yaw)  # a real root led by sideslip
    turn = (aoa < 0.05) & (lat >= 0.1)  # attitude without angle of attack: a turn's slow modes
    lon_real = np.where(height >= 0.2, _CODE["height"], np.where(turn, _CODE["coupled"], np.where(
        aoa + pitch >= speed, _CODE["short_period_split"], _CODE["speed"])))
    longitudinal = np.where(pair, np.where(aoa >= speed, _CODE["short_period"],
                                           _CODE["phugoid"]), lon_real)
    lateral = np.where(pair, _CODE["roll_spiral"], np.where(led, _CODE["dutch_roll_split"],
                                                            np.where(roll >= yaw, _CODE["roll"],
                                                                     _CODE["spiral"])))
    aircraft = np.where(coupled, _CODE["coupled"], np.where(lon >= lat, longitudinal, lateral))
    out = np.where(neutral, _CODE["neutral"], np.where(other, np.where(
        pair, _CODE["oscillation"], _CODE["aperiodic"]), aircraft)).tolist()
    kind = np.where(neutral | other | coupled, -1, np.where(
        lon >= lat, np.where(pair, 0, -1), np.where(pair, 2, np.where(led, -1, 1))))
    _structure(out, point, kind, wn, sideslip, roll, lat)
    return [NAMES[code] for code in out]


def _structure(out: list[int], point: np.ndarray, kind: np.ndarray, wn: np.ndarray,
               sideslip: np.ndarray, roll: np.ndarray, lat: np.ndarray) -> None:
    """Rename by structure at each point: of its longitudinal oscillations (``kind`` 0)
    the fastest is the short period and the slowest the phugoid when there are two or
    more; of its lateral real roots not led by sideslip (1) the fastest is the roll, the
    next the spiral, slower ones heading; of its lateral oscillations (2) the one with the
    largest sideslip share is the Dutch roll beside another oscillation or two real roots,
    or when its sideslip share is at least 0.01 of its roll share."""
    members = np.flatnonzero(kind >= 0)
    groups: dict[tuple[int, int], list[int]] = {}
    for i, p, k in zip(members.tolist(), point[members].tolist(), kind[members].tolist(),
                       strict=True):
        groups.setdefault((p, k), []).append(i)
    speed = (-wn).tolist()
    for (p, k), roots in groups.items():
        if k == 2:
            ratio = (-sideslip[roots] / lat[roots]).tolist()
            first = roots[min(range(len(roots)), key=ratio.__getitem__)]
            if (len(roots) >= 2 or len(groups.get((p, 1), ())) >= 2
                    or sideslip[first] >= 0.01 * roll[first]):
                out[first] = _CODE["dutch_roll"]
            continue
        if len(roots) < 2:
            continue
        ordered = sorted(roots, key=speed.__getitem__)  # stable: ties in root order
        if k == 0:  # the textbook pair of oscillations: the faster is the short period
            out[ordered[0]], out[ordered[-1]] = _CODE["short_period"], _CODE["phugoid"]
        else:
            for rank, i in enumerate(ordered):
                out[i] = _CODE[("roll", "spiral")[rank] if rank < 2 else "heading"]


def modes_of(lm: Any) -> list[Mode]:
    """The classified modes of a :class:`symfd.linearize.LinearModel`.

    Read through its motion map when it has one (models with an attitude form),
    else by its state names with the trim attitude.
    """
    motion = getattr(lm, "motion", None)
    if motion is not None:
        return classify_modes(lm.A, lm.states, lm.units, motion=motion)
    attitude = (lm.x0.get("phi", 0.0), lm.x0.get("theta", 0.0))
    return classify_modes(lm.A, lm.states, lm.units, lm.reference_speed,
                          attitude=attitude)


def mode_table(modes: Sequence[Mode]) -> list[list[Any]]:
    """Rows: name, eigenvalue, omega_n, zeta, period, time to half/double, dominant states.

    Entries that do not apply (the period of a real root, a neutral root's zeta) are '-'.
    """
    rows = []
    for m in modes:
        lam = m.eigenvalue
        ev = f"{lam.real:.5g} {'+-' if m.oscillatory else '+'} {abs(lam.imag):.5g}j" \
            if m.oscillatory else f"{lam.real:.5g}"
        half = (f"{m.time_to_half:.4g} (half)" if m.time_to_half is not None else
                f"{m.time_to_double:.4g} (double)" if m.time_to_double is not None else "-")
        zeta = m.damping_ratio if math.isfinite(m.damping_ratio) else "-"
        rows.append([m.name, ev, m.natural_frequency, zeta,
                     m.period if m.period is not None else "-", half,
                     ", ".join(m.dominant_states)])
    return rows


MODE_TABLE_HEADER = ["mode", "eigenvalue [1/s]", "omega_n [rad/s]", "zeta [-]", "period [s]",
                     "time to half/double [s]", "dominant states"]


def track_modes(sequence: Sequence[Sequence[Mode]], states: Sequence[str]
                ) -> list[list[Mode | None]]:
    """Follow modes across neighbouring points by eigenvector similarity.

    Returns tracks: ``tracks[k][i]`` is track k's mode at point i (None if
    absent). Modes at consecutive points are matched by the largest
    |cosine| between their dimensionless eigenvectors (Hungarian assignment);
    neutral roots are matched only with neutral roots, oscillatory modes only
    with oscillatory ones.
    """
    from scipy.optimize import linear_sum_assignment

    if not sequence:
        return []
    lists = [list(modes) for modes in sequence]
    everything = _Features.of([m for modes in lists for m in modes])
    bounds = np.cumsum([0, *map(len, lists)]).tolist()
    features = [everything.part(start, end) for start, end in zip(bounds, bounds[1:],
                                                                  strict=False)]
    tracks: list[list[Mode | None]] = [[m] for m in lists[0]]
    last = list(range(len(tracks)))  # per track, its mode's index at the previous point or -1
    for i in range(1, len(lists)):
        cur = lists[i]
        cost = 1.0 - features[i - 1].similarities(last, features[i])
        rows, cols = linear_sum_assignment(cost)
        for track in tracks:
            track.append(None)
        last = [-1] * len(tracks)
        for a, b in zip(rows.tolist(), cols.tolist(), strict=True):
            tracks[a][-1] = cur[b]
            last[a] = b
        for b in sorted(set(range(len(cur))) - set(cols.tolist())):
            tracks.append([None] * i + [cur[b]])
            last.append(b)
    return tracks


@dataclass(frozen=True)
class _Features:
    """What tracking compares of modes (one point's, or all points' in a row): their
    dimensionless vectors (rows; zero where a mode has none) and kinds."""

    vectors: np.ndarray
    has_vector: np.ndarray
    oscillatory: np.ndarray
    neutral: np.ndarray

    @classmethod
    def of(cls, modes: Sequence[Mode]) -> _Features:
        size = next((np.size(m.vector) for m in modes if m.vector is not None), 0)
        vectors = np.array([np.zeros(size, dtype=complex) if m.vector is None else m.vector
                            for m in modes], dtype=complex).reshape(len(modes), size)
        flags = np.array([(m.vector is not None, m.oscillatory, m.name == "neutral")
                          for m in modes], dtype=bool).reshape(len(modes), 3)
        return cls(vectors, flags[:, 0], flags[:, 1], flags[:, 2])

    def part(self, start: int, end: int) -> _Features:
        """The features of the modes ``start:end``."""
        return _Features(self.vectors[start:end], self.has_vector[start:end],
                         self.oscillatory[start:end], self.neutral[start:end])

    def similarities(self, index: Sequence[int], cur: _Features) -> np.ndarray:
        """|cosine| of this point's modes ``index`` (-1: none) with the modes of ``cur``;
        0 for a missing mode or vector, a real against a complex mode, or a neutral
        against a moving one."""
        out = np.zeros((len(index), len(cur.has_vector)))
        rows = np.array(index, dtype=int)
        valid = rows >= 0
        if not valid.any() or not out.shape[1]:
            return out
        k = rows[valid]
        cosine = np.abs(np.conj(self.vectors[k]) @ cur.vectors.T)
        alike = ((self.oscillatory[k][:, None] == cur.oscillatory[None, :])
                 & (self.neutral[k][:, None] == cur.neutral[None, :])
                 & self.has_vector[k][:, None] & cur.has_vector[None, :])
        out[valid] = np.where(alike, cosine, 0.0)
        return out
