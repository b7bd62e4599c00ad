"""Handling qualities: the modes of a linear model judged against MIL-F-8785C.

The limits are data: :data:`LIMITS` is one table of :class:`Limit` rows, each
with the mode, the quantity it bounds, the aircraft classes and flight-phase
categories it applies to, the Level, the bounds, the unit and the paragraph of
MIL-F-8785C (5 November 1980, "Flying qualities of piloted airplanes") it
comes from. Nothing else in this module holds a number of the specification.

Aircraft classes (1.3): ``I`` small light, ``II`` medium weight, low-to-medium
manoeuvrability (``II-C`` carrier-based, ``II-L`` land-based, which differ in
Category C only), ``III`` large heavy, ``IV`` high manoeuvrability.
Flight-phase categories (1.4): ``A`` non-terminal, rapid manoeuvring or
precision tracking; ``B`` non-terminal, gradual manoeuvres (climb, cruise,
descent); ``C`` terminal (take-off, approach, landing).

:func:`assess` gives each mode its Level: the best Level (1, 2, 3) whose
bounds the value meets, or 4 ("beyond Level 3") when it meets none; a
quantity for which the specification draws no Level 3 boundary (the
short-period frequency of Figures 1-3) is Level 3 once it misses Level 2. A
mode's Level is the worst of its criteria. The governing limit shown is the
one that decided the Level: the bound of the Level reached, and the bound
missed of the Level above it.

The short-period frequency is judged as the control anticipation parameter
``CAP = omega_sp^2 / (n/alpha)``, the straight lines of Figures 1-3, with
their minimum frequencies. ``n/alpha`` is the steady normal load factor per
unit angle of attack, :func:`load_factor_per_alpha`: the derivative of the
load factor ``-n_z`` along the direction of the state space that changes
alpha at constant airspeed, sideslip, rates and attitude, from the exact output
Jacobian C of the linear model (any model form: body or NED velocity states).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from symfd.aircraft.flying_qualities import CATEGORIES, CLASSES, check_class_category
from symfd.errors import HandlingQualitiesError, ModelError

__all__ = [
    "ASSESSMENT_HEADER",
    "BEYOND",
    "CATEGORIES",
    "CLASSES",
    "LIMITS",
    "MODES",
    "Assessment",
    "HandlingQualitiesError",
    "Limit",
    "ModeAssessment",
    "assess",
    "assess_linear_model",
    "assess_mode",
    "assessment_rows",
    "check_class_category",
    "class_category_of",
    "level_of",
    "level_text",
    "limits_for",
    "load_factor_per_alpha",
]

BEYOND = 4
"""The Level reported for a value that meets no Level 3 bound ("beyond Level 3")."""

_SPEC = "MIL-F-8785C"
_INF = math.inf


@dataclass(frozen=True)
class Limit:
    """One row of the limit table: the bounds one Level puts on one quantity.

    Attributes
    ----------
    mode : the mode it judges ('short_period', 'phugoid', 'dutch_roll', 'roll', 'spiral')
    quantity : what it bounds ('zeta', 'CAP', 'omega_n', 'zeta_omega', 'time_constant',
        'time_to_double')
    classes : the aircraft classes it applies to
    categories : the flight-phase categories it applies to
    level : 1, 2 or 3
    lower, upper : the bounds, inclusive (``-inf``/``inf`` where there is none)
    unit : unit of the quantity
    source : document and paragraph (table or figure)
    """

    mode: str
    quantity: str
    classes: tuple[str, ...]
    categories: tuple[str, ...]
    level: int
    lower: float
    upper: float
    unit: str
    source: str

    def met(self, value: float) -> bool:
        """``lower <= value <= upper``."""
        return self.lower <= value <= self.upper

    def text(self) -> str:
        """The bound as text, e.g. ``0.35 <= zeta <= 1.3``."""
        lo = "" if self.lower == -_INF else f"{self.lower:g} <= "
        hi = "" if self.upper == _INF else f" <= {self.upper:g}"
        unit = f" {self.unit}" if self.unit not in ("-", "") else ""
        return f"{lo}{self.quantity}{hi}{unit}"


_ALL = ("I", "II", "III", "IV")
_ABC = ("A", "B", "C")
_T4 = f"{_SPEC} 3.2.2.1.2 Table IV"
_T6 = f"{_SPEC} 3.3.1.1 Table VI"
_T7 = f"{_SPEC} 3.3.1.2 Table VII"
_T8 = f"{_SPEC} 3.3.1.3 Table VIII"
_PH = f"{_SPEC} 3.2.1.2"
_CAP_A = f"{_SPEC} 3.2.2.1.1 Figure 1"
_CAP_B = f"{_SPEC} 3.2.2.1.1 Figure 2"
_CAP_C = f"{_SPEC} 3.2.2.1.1 Figure 3"
_C_FAST = ("I", "II-C", "IV")
_C_SLOW = ("II-L", "III")


def _rows(mode: str, quantity: str, unit: str, source: str, classes: tuple[str, ...],
          categories: tuple[str, ...], bounds: Sequence[tuple[float, float]]) -> list[Limit]:
    """Rows for Levels 1, 2, 3 (as many as ``bounds`` has) of one class/category group."""
    return [Limit(mode, quantity, classes, categories, level, lo, hi, unit, source)
            for level, (lo, hi) in enumerate(bounds, start=1)]


LIMITS: tuple[Limit, ...] = tuple([
    # Short-period damping ratio (3.2.2.1.2, Table IV).
    *_rows("short_period", "zeta", "-", _T4, _ALL, ("A", "C"),
           [(0.35, 1.30), (0.25, 2.00), (0.15, _INF)]),
    *_rows("short_period", "zeta", "-", _T4, _ALL, ("B",),
           [(0.30, 2.00), (0.20, 2.00), (0.15, _INF)]),
    # Short-period frequency against n/alpha (3.2.2.1.1, Figures 1-3) as CAP bounds.
    *_rows("short_period", "CAP", "1/s^2", _CAP_A, _ALL, ("A",), [(0.28, 3.6), (0.16, 10.0)]),
    *_rows("short_period", "CAP", "1/s^2", _CAP_B, _ALL, ("B",), [(0.085, 3.6), (0.038, 10.0)]),
    *_rows("short_period", "CAP", "1/s^2", _CAP_C, _ALL, ("C",), [(0.16, 3.6), (0.096, 10.0)]),
    *_rows("short_period", "omega_n", "rad/s", _CAP_A, _ALL, ("A",), [(1.0, _INF), (0.6, _INF)]),
    *_rows("short_period", "omega_n", "rad/s", _CAP_C, _C_FAST, ("C",),
           [(0.87, _INF), (0.6, _INF)]),
    *_rows("short_period", "omega_n", "rad/s", _CAP_C, _C_SLOW, ("C",),
           [(0.7, _INF), (0.4, _INF)]),
    # Phugoid (3.2.1.2): damping for Levels 1 and 2, time to double for Level 3.
    *_rows("phugoid", "zeta", "-", _PH, _ALL, _ABC, [(0.04, _INF), (0.0, _INF)]),
    Limit("phugoid", "time_to_double", _ALL, _ABC, 3, 55.0, _INF, "s", _PH),
    # Dutch roll minimums (3.3.1.1, Table VI): zeta_d, zeta_d*omega_d, omega_d.
    *_rows("dutch_roll", "zeta", "-", _T6, ("I", "IV"), ("A",), [(0.19, _INF)]),
    *_rows("dutch_roll", "zeta_omega", "rad/s", _T6, ("I", "IV"), ("A",), [(0.35, _INF)]),
    *_rows("dutch_roll", "omega_n", "rad/s", _T6, ("I", "IV"), ("A",), [(1.0, _INF)]),
    *_rows("dutch_roll", "zeta", "-", _T6, ("II", "III"), ("A",), [(0.19, _INF)]),
    *_rows("dutch_roll", "zeta_omega", "rad/s", _T6, ("II", "III"), ("A",), [(0.35, _INF)]),
    *_rows("dutch_roll", "omega_n", "rad/s", _T6, ("II", "III"), ("A",), [(0.4, _INF)]),
    *_rows("dutch_roll", "zeta", "-", _T6, _ALL, ("B",), [(0.08, _INF)]),
    *_rows("dutch_roll", "zeta_omega", "rad/s", _T6, _ALL, ("B",), [(0.15, _INF)]),
    *_rows("dutch_roll", "omega_n", "rad/s", _T6, _ALL, ("B",), [(0.4, _INF)]),
    *_rows("dutch_roll", "zeta", "-", _T6, _C_FAST, ("C",), [(0.08, _INF)]),
    *_rows("dutch_roll", "zeta_omega", "rad/s", _T6, _C_FAST, ("C",), [(0.15, _INF)]),
    *_rows("dutch_roll", "omega_n", "rad/s", _T6, _C_FAST, ("C",), [(1.0, _INF)]),
    *_rows("dutch_roll", "zeta", "-", _T6, _C_SLOW, ("C",), [(0.08, _INF)]),
    *_rows("dutch_roll", "zeta_omega", "rad/s", _T6, _C_SLOW, ("C",), [(0.10, _INF)]),
    *_rows("dutch_roll", "omega_n", "rad/s", _T6, _C_SLOW, ("C",), [(0.4, _INF)]),
    Limit("dutch_roll", "zeta", _ALL, _ABC, 2, 0.02, _INF, "-", _T6),
    Limit("dutch_roll", "zeta_omega", _ALL, _ABC, 2, 0.05, _INF, "rad/s", _T6),
    Limit("dutch_roll", "omega_n", _ALL, _ABC, 2, 0.4, _INF, "rad/s", _T6),
    Limit("dutch_roll", "zeta", _ALL, _ABC, 3, 0.0, _INF, "-", _T6),
    Limit("dutch_roll", "omega_n", _ALL, _ABC, 3, 0.4, _INF, "rad/s", _T6),
    # Roll-mode time constant maximums (3.3.1.2, Table VII).
    *_rows("roll", "time_constant", "s", _T7, ("I", "IV"), ("A",),
           [(-_INF, 1.0), (-_INF, 1.4), (-_INF, 10.0)]),
    *_rows("roll", "time_constant", "s", _T7, ("II", "III"), ("A",),
           [(-_INF, 1.4), (-_INF, 3.0), (-_INF, 10.0)]),
    *_rows("roll", "time_constant", "s", _T7, _ALL, ("B",),
           [(-_INF, 1.4), (-_INF, 3.0), (-_INF, 10.0)]),
    *_rows("roll", "time_constant", "s", _T7, _C_FAST, ("C",),
           [(-_INF, 1.0), (-_INF, 1.4), (-_INF, 10.0)]),
    *_rows("roll", "time_constant", "s", _T7, _C_SLOW, ("C",),
           [(-_INF, 1.4), (-_INF, 3.0), (-_INF, 10.0)]),
    # Spiral stability: minimum time to double amplitude (3.3.1.3, Table VIII).
    *_rows("spiral", "time_to_double", "s", _T8, _ALL, ("A", "C"),
           [(12.0, _INF), (8.0, _INF), (4.0, _INF)]),
    *_rows("spiral", "time_to_double", "s", _T8, _ALL, ("B",),
           [(20.0, _INF), (8.0, _INF), (4.0, _INF)]),
])
"""The limit table (MIL-F-8785C). Class ``II`` rows apply to ``II-C`` and ``II-L`` too."""

CLASS_III_ZETA_D = 0.7
"""Table VI note: the governing Dutch-roll damping is the larger of zeta_d and
(zeta_d omega_d)/omega_d, except that zeta_d = 0.7 need not be exceeded for Class III."""

MODES: tuple[str, ...] = ("short_period", "phugoid", "dutch_roll", "roll", "spiral")
"""The modes judged, in table order."""


def _applies(row: Limit, hq_class: str, category: str) -> bool:
    if category not in row.categories:
        return False
    return hq_class in row.classes or (hq_class.startswith("II-") and "II" in row.classes)


def limits_for(hq_class: str, category: str, mode: str | None = None) -> list[Limit]:
    """The rows of :data:`LIMITS` for a class and category (and mode), in table order."""
    check_class_category(hq_class, category)
    return [r for r in LIMITS if _applies(r, hq_class, category)
            and (mode is None or r.mode == mode)]


@dataclass(frozen=True)
class Assessment:
    """The Level of one quantity of one mode.

    Attributes
    ----------
    mode, quantity, value, unit : what was judged
    level : 1, 2, 3, or 4 (beyond Level 3)
    met : the row whose bound the value meets (None when beyond Level 3, or
        for Level 3 with no Level 3 boundary in the specification)
    missed : the row of the Level above that the value misses (None at Level 1)
    """

    mode: str
    quantity: str
    value: float
    unit: str
    level: int
    met: Limit | None
    missed: Limit | None

    def governing(self) -> str:
        """The limit that decided the Level, with its source."""
        parts = []
        if self.met is not None:
            parts.append(f"meets Level {self.met.level}: {self.met.text()}")
        elif self.level == 3:
            parts.append("no Level 3 boundary")
        if self.missed is not None:
            parts.append(f"misses Level {self.missed.level}: {self.missed.text()}")
        decided = self.met or self.missed
        source = decided.source if decided is not None else ""
        return "; ".join(parts) + (f" ({source})" if source else "")

    def to_dict(self) -> dict[str, Any]:
        """Plain data (JSON-ready; an infinite value becomes None)."""
        return {"mode": self.mode, "quantity": self.quantity,
                "value": self.value if math.isfinite(self.value) else None,
                "unit": self.unit, "level": self.level, "governing": self.governing()}


@dataclass(frozen=True)
class ModeAssessment:
    """A mode's Level (the worst of its quantities), or the reason it was not judged."""

    mode: str
    level: int | None
    items: tuple[Assessment, ...]
    note: str = ""

    def to_dict(self) -> dict[str, Any]:
        """Plain data."""
        return {"mode": self.mode, "level": self.level, "note": self.note,
                "criteria": [a.to_dict() for a in self.items]}


def level_text(level: int | None) -> str:
    """``"1"``, ``"2"``, ``"3"``, ``"beyond 3"`` or ``"-"`` (not judged)."""
    if level is None:
        return "-"
    return "beyond 3" if level >= BEYOND else str(level)


def _judge(mode: str, quantity: str, value: float, rows: Sequence[Limit]) -> Assessment:
    """The Level of ``value`` against the rows of one quantity."""
    by_level = {r.level: r for r in rows if r.quantity == quantity}
    unit = next(iter(by_level.values())).unit
    missed = None
    for level in (1, 2, 3):
        row = by_level.get(level)
        if row is None:
            if level == 3:  # no Level 3 boundary: whatever misses Level 2 is Level 3
                return Assessment(mode, quantity, value, unit, 3, None, missed)
            continue
        if row.met(value):
            return Assessment(mode, quantity, value, unit, level, row, missed)
        missed = row
    return Assessment(mode, quantity, value, unit, BEYOND, None, missed)


def level_of(mode: str, quantity: str, value: float, hq_class: str, category: str
             ) -> Assessment:
    """The Level of one value of one quantity, e.g. ``level_of("roll", "time_constant", 1.2, ...)``.

    Raises
    ------
    HandlingQualitiesError
        Bad class or category, or a quantity the table does not bound for that mode.
    """
    rows = limits_for(hq_class, category, mode)
    if not any(r.quantity == quantity for r in rows):
        known = ", ".join(dict.fromkeys(r.quantity for r in rows)) or "none"
        raise HandlingQualitiesError(f"no limit on {quantity!r} of mode {mode!r} for Class "
                                     f"{hq_class}, Category {category}: expected one of {known}")
    return _judge(mode, quantity, float(value), rows)


def _time_to_double(sigma: float) -> float:
    """ln 2 / sigma for a growing root (sigma = Re(lambda) > 0), inf otherwise."""
    return math.log(2.0) / sigma if sigma > 0 else _INF


def _values(mode: str, lam: complex, n_alpha: float | None) -> dict[str, float]:
    """The quantities of a mode's root that the table bounds."""
    omega = abs(lam)
    zeta = -lam.real / omega if omega > 0 else 0.0
    if mode == "short_period":
        out = {"zeta": zeta, "omega_n": omega}
        if n_alpha is not None:
            out["CAP"] = omega ** 2 / n_alpha
        return out
    if mode == "phugoid":
        return {"zeta": zeta, "time_to_double": _time_to_double(lam.real)}
    if mode == "dutch_roll":
        return {"zeta": zeta, "zeta_omega": zeta * omega, "omega_n": omega}
    if mode == "roll":
        return {"time_constant": 1.0 / -lam.real if lam.real < 0 else _INF}
    return {"time_to_double": _time_to_double(lam.real)}


def assess_mode(mode: str, eigenvalue: complex, hq_class: str, category: str,
                n_alpha: float | None = None) -> ModeAssessment:
    """The Level of one mode from its root (the upper one of a pair).

    Parameters
    ----------
    mode : one of :data:`MODES`
    eigenvalue : its root [1/s]
    hq_class, category : see :data:`CLASSES`, :data:`CATEGORIES`
    n_alpha : steady normal load factor per unit angle of attack [1/rad]
        (short period only; without it the CAP is not judged)
    """
    if mode not in MODES:
        raise HandlingQualitiesError(f"unknown mode {mode!r}: expected one of "
                                     f"{', '.join(MODES)}")
    if n_alpha is not None and not n_alpha > 0:
        raise HandlingQualitiesError(f"n/alpha = {n_alpha!r}: expected a positive load factor "
                                     "per radian")
    rows = limits_for(hq_class, category, mode)
    values = _values(mode, complex(eigenvalue), n_alpha)
    quantities = [q for q in dict.fromkeys(r.quantity for r in rows) if q in values]
    if mode == "phugoid":  # damping for a bounded phugoid, time to double for a growing one
        quantities = ["zeta"] if values["zeta"] >= 0 else ["time_to_double"]
    note = ("" if n_alpha is not None or mode != "short_period"
            else "CAP not judged: no n/alpha (the linear model has no output n_z)")
    if mode == "dutch_roll" and hq_class == "III" and values["zeta"] >= CLASS_III_ZETA_D:
        quantities.remove("zeta_omega")
        note = (f"zeta_d >= {CLASS_III_ZETA_D:g}: zeta_d*omega_d not required for Class III "
                f"({_T6} note)")
    items = tuple(_judge(mode, q, values[q], rows) for q in quantities)
    return ModeAssessment(mode, max(a.level for a in items), items, note)


def assess(modes: Sequence[Any], hq_class: str, category: str,
           n_alpha: float | None = None) -> list[ModeAssessment]:
    """The Levels of the classic modes in ``modes`` (:class:`symfd.modes.Mode` objects).

    A classic mode the set lacks (e.g. a short period split into two real
    roots, or a roll-spiral oscillation) is reported as not judged, naming
    the modes found instead.
    """
    check_class_category(hq_class, category)
    found = {}
    for m in modes:
        if m.name in MODES and m.name not in found:
            found[m.name] = m
    names = ", ".join(sorted({m.name for m in modes})) or "none"
    out = []
    for name in MODES:
        if name in found:
            out.append(assess_mode(name, found[name].eigenvalue, hq_class, category,
                                   n_alpha if name == "short_period" else None))
        else:
            out.append(ModeAssessment(name, None, (), f"no {name} mode (modes: {names})"))
    return out


def _air_row(lm: Any, name: str) -> np.ndarray | None:
    """d(name)/dx: a unit row if ``name`` is a state, its row of C if an output, else None."""
    if name in lm.states:
        row = np.zeros(len(lm.states))
        row[lm.states.index(name)] = 1.0
        return row
    if name in lm.outputs:
        return np.asarray(lm.C[lm.outputs.index(name)], dtype=float)
    return None


def _alpha_direction(lm: Any) -> np.ndarray:
    """The state direction that changes alpha by one radian at constant airspeed and sideslip.

    Only the velocity states (unit m/s, in body or NED axes) or the air-data
    states (alpha, airspeed, beta) move; rates, attitude and position stay.
    """
    found = {n: _air_row(lm, n) for n in ("alpha", "airspeed", "beta")}
    rows = {n: r for n, r in found.items() if r is not None}
    missing = [n for n in ("alpha", "airspeed") if n not in rows]
    if missing:
        raise ModelError(f"n/alpha needs {' and '.join(missing)} as states or outputs of the "
                         f"linear model: it has {', '.join([*lm.states, *lm.outputs])}")
    used = list(rows)
    cols = [i for i, s in enumerate(lm.states)
            if lm.units.get(s) == "m/s" or s in ("alpha", "airspeed", "beta")]
    m = np.array([rows[n][cols] for n in used])
    target = np.array([1.0 if n == "alpha" else 0.0 for n in used])
    sol = np.linalg.lstsq(m, target, rcond=None)[0]
    if not np.allclose(m @ sol, target, atol=1e-9):
        raise ModelError("n/alpha: the velocity states of the linear model cannot change alpha "
                         "at constant airspeed")
    d = np.zeros(len(lm.states))
    d[cols] = sol
    return d


def load_factor_per_alpha(lm: Any) -> float:
    """n/alpha: the steady normal load factor per radian of angle of attack [1/rad].

    ``-dn_z/dalpha`` along the direction of the velocity states that changes
    alpha at constant airspeed and sideslip (rates, attitude and position
    held), from the exact output Jacobian: the rows of ``n_z``, ``alpha``,
    ``airspeed`` and ``beta`` in C. ``n_z`` is about -1 in level flight, so
    n/alpha is positive for an aircraft whose lift grows with alpha.

    Raises
    ------
    ModelError
        The linear model has no output ``n_z``, or no alpha or airspeed.
    """
    if "n_z" not in lm.outputs:
        raise ModelError(f"n/alpha needs the output 'n_z': the linear model has "
                         f"{', '.join(lm.outputs) or 'no outputs'}")
    row = lm.C[lm.outputs.index("n_z")]
    return float(-(row @ _alpha_direction(lm)))


def assess_linear_model(lm: Any, hq_class: str, category: str) -> list[ModeAssessment]:
    """Classify the modes of ``lm`` and judge them (CAP with :func:`load_factor_per_alpha`).

    Without an output ``n_z``, or with n/alpha <= 0, the CAP is not judged and the
    short period's note says why.
    """
    from symfd.modes import modes_of

    check_class_category(hq_class, category)
    n_alpha = load_factor_per_alpha(lm) if "n_z" in lm.outputs else None
    usable = n_alpha if n_alpha is not None and n_alpha > 0 else None
    result = assess(modes_of(lm), hq_class, category, usable)
    if n_alpha is not None and usable is None:  # say why the CAP is missing
        result = [replace(m, note=f"CAP not judged: n/alpha = {n_alpha:.4g} 1/rad, expected "
                          "> 0") if m.mode == "short_period" and m.items else m for m in result]
    return result


def assessment_rows(result: Sequence[ModeAssessment]) -> list[list[str]]:
    """Table rows: mode, quantity, value, unit, Level, governing limit."""
    rows = []
    for m in result:
        if m.note:
            rows.append([m.mode, "-", "-", "-", "-", m.note])
        for a in m.items:
            value = f"{a.value:.4g}" if math.isfinite(a.value) else "inf"
            rows.append([m.mode, a.quantity, value, a.unit, level_text(a.level), a.governing()])
    return rows


ASSESSMENT_HEADER = ("mode", "quantity", "value", "unit", "Level", "governing limit")
"""Header of :func:`assessment_rows`."""


def class_category_of(aircraft: Any, hq_class: str | None = None,
                      category: str | None = None) -> tuple[str, str]:
    """The class and category given, else those of the aircraft file's ``[handling_qualities]``.

    Raises
    ------
    HandlingQualitiesError
        Neither given nor declared, or not valid values.
    """
    declared: Mapping[str, str] = getattr(aircraft, "handling_qualities", {}) or {}
    hq_class = hq_class if hq_class is not None else declared.get("class")
    category = category if category is not None else declared.get("category")
    if hq_class is None or category is None:
        name = getattr(aircraft, "name", "?")
        raise HandlingQualitiesError(
            f"no aircraft class and flight-phase category for {name!r}: expected --class and "
            "--category, or [handling_qualities] class and category in the aircraft file")
    return check_class_category(hq_class, category)
