"""Atmosphere models: air properties as functions of geometric altitude.

Every model is written once against :mod:`symfd.backend`, so that
:meth:`Atmosphere.properties` accepts CasADi ``SX``/``MX``/``DM`` expressions
as well as floats and numpy arrays (element-wise) and returns an
:class:`AtmosphereState` of the same kind.

Numeric altitudes (floats, arrays, ``DM``) are checked against the model's
range ``[h_min, h_max]``; symbolic altitudes (``SX``/``MX``) are not, but the
expressions stay finite, with finite derivatives, also outside the range (see
each model for how it continues there), so that a solver iterate outside the
range cannot produce NaN.

Reference
---------
U.S. Standard Atmosphere, 1976. NOAA-S/T 76-1562, NOAA/NASA/USAF, Washington
D.C., October 1976. Equation and table numbers below refer to this document.
"""

from __future__ import annotations

import math
import re
from abc import ABC, abstractmethod
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from itertools import pairwise
from typing import Any

import casadi as ca
import numpy as np

from symfd import backend as bk
from symfd.backend import Scalar
from symfd.constants import STANDARD_GRAVITY
from symfd.errors import AtmosphereError

__all__ = [
    "AtmosphereState",
    "Atmosphere",
    "StandardAtmosphere1976",
    "ConstantAtmosphere",
    "TableAtmosphere",
    "OverriddenAtmosphere",
    "override",
    "get_atmosphere",
    "geopotential_altitude",
    "geometric_altitude",
    "R_STAR",
    "M0",
    "G0",
    "R_AIR",
    "GAMMA",
    "R0",
]

# --- US76 constants (NOAA-S/T 76-1562, Part 1, Table 2 and section 1.2) -----------------------
R0: float = 6356766.0
"""Effective Earth radius for the geopotential conversion, r0 [m]."""
G0: float = STANDARD_GRAVITY
"""Sea-level standard acceleration of gravity, g0' [m/s^2] (US76 uses m'/s^2, m' = gpm)."""
R_STAR: float = 8.31432
"""Universal gas constant, R* [J/(mol K)]."""
M0: float = 0.0289644
"""Sea-level mean molecular weight of air, M0 [kg/mol]."""
R_AIR: float = R_STAR / M0
"""Specific gas constant of air, R*/M0 [J/(kg K)]."""
GAMMA: float = 1.4
"""Ratio of specific heats of air, gamma [-]."""
T0: float = 288.15
"""Sea-level temperature [K]."""
P0: float = 101325.0
"""Sea-level pressure [Pa]."""

# Layers of the US76 below 86 km (Table 4): base geopotential altitude H_b [m'] and
# molecular-scale temperature gradient L_M,b [K/m'].
_LAYER_BASES: tuple[float, ...] = (0.0, 11000.0, 20000.0, 32000.0, 47000.0, 51000.0, 71000.0)
_LAYER_TOP: float = 84852.0
_LAPSE_RATES: tuple[float, ...] = (-6.5e-3, 0.0, 1.0e-3, 2.8e-3, 0.0, -2.8e-3, -2.0e-3)

# Ratio M/M0 of the mean molecular weight to its sea-level value from 80 to 86 km geometric
# altitude (Table 8), linearly interpolated between entries; 1 below 80 km.
_M_RATIO_Z: tuple[float, ...] = tuple(80000.0 + 500.0 * k for k in range(13))
_M_RATIO: tuple[float, ...] = (
    1.000000, 0.999996, 0.999989, 0.999971, 0.999941, 0.999909, 0.999870,
    0.999829, 0.999786, 0.999741, 0.999694, 0.999641, 0.999579,
)

# Symbolic altitudes are clamped into this geometric interval [m] before the US76 formulas
# (the geopotential conversion is singular at h = -r0, the top layer's temperature reaches
# zero near 184 km). Inside it, the bottom and top layer formulas are continued beyond the
# range; outside it, the properties are held constant.
_US76_SYMBOLIC_GUARD: tuple[float, float] = (-5000.0, 100000.0)


# --- state -----------------------------------------------------------------------------------
@dataclass(frozen=True)
class AtmosphereState:
    """Air properties at one altitude (or element-wise at many).

    Each field has the kind of the altitude given to
    :meth:`Atmosphere.properties`: a CasADi expression, a float or a numpy array.

    Attributes
    ----------
    temperature : static (kinetic) air temperature T [K]
    pressure : static air pressure P [Pa]
    density : air density rho [kg/m^3]
    speed_of_sound : speed of sound a [m/s]
    """

    temperature: Scalar
    pressure: Scalar
    density: Scalar
    speed_of_sound: Scalar


# --- small helpers -----------------------------------------------------------------------------
def _clamp(x: Scalar, lo: float | None, hi: float | None) -> Scalar:
    """``x`` limited to ``[lo, hi]`` (``None``: no limit), via :func:`symfd.backend.where`.

    The derivative is that of ``x`` inside the interval and zero outside.
    """
    if lo is not None:
        x = bk.where(x < lo, lo, x)
    if hi is not None:
        x = bk.where(x > hi, hi, x)
    return x


def _like(value: float, h: Scalar) -> Scalar:
    """The constant ``value`` broadcast to the kind and shape of ``h`` (``value + 0 h``)."""
    return value + 0.0 * h


def _fmt_bound(x: float) -> str:
    """A range bound for messages: ``86000`` rather than ``86000.0``, ``-inf`` for infinity."""
    return str(int(x)) if math.isfinite(x) and x == int(x) else repr(float(x))


def _slug(name: str) -> str:
    """A valid C identifier made from ``name`` (for CasADi function names)."""
    slug = re.sub(r"\W+", "_", name.strip().lower()).strip("_")
    return slug if slug and not slug[0].isdigit() else f"a_{slug}"


def _positive(field: str, value: Any, unit: str) -> float:
    """``value`` as a float, or :class:`AtmosphereError` if it is not positive and finite."""
    try:
        x = float(value)
    except (TypeError, ValueError, RuntimeError, NotImplementedError) as exc:
        raise AtmosphereError(f"{field} must be a positive finite number, got {value!r}") from exc
    if not (math.isfinite(x) and x > 0.0):
        raise AtmosphereError(f"{field} must be a positive finite number, got {x!r} {unit}")
    return x


def geopotential_altitude(h: Scalar) -> Scalar:
    """Geopotential altitude of a geometric altitude.

    ``H = r0 h / (r0 + h)`` (US76 eq. 18) with ``r0 = 6356766 m``.

    Parameters
    ----------
    h : geometric altitude [m]

    Returns
    -------
    Scalar
        geopotential altitude H [m']
    """
    return R0 * h / (R0 + h)


def geometric_altitude(H: Scalar) -> Scalar:
    """Geometric altitude of a geopotential altitude (inverse of US76 eq. 18).

    ``h = r0 H / (r0 - H)``.

    Parameters
    ----------
    H : geopotential altitude [m']

    Returns
    -------
    Scalar
        geometric altitude h [m]
    """
    return R0 * H / (R0 - H)


# --- base class --------------------------------------------------------------------------------
class Atmosphere(ABC):
    """Base class of atmosphere models.

    Subclasses implement :meth:`_evaluate`; :meth:`properties` checks numeric
    altitudes against the range and then calls it.

    Parameters
    ----------
    name : model name used in messages and CasADi function names
    h_min : lowest valid geometric altitude [m]
    h_max : highest valid geometric altitude [m]

    Attributes
    ----------
    name : model name
    h_min : lowest valid geometric altitude [m]
    h_max : highest valid geometric altitude [m]
    """

    def __init__(self, name: str, h_min: float, h_max: float) -> None:
        h_min, h_max = float(h_min), float(h_max)
        if math.isnan(h_min) or math.isnan(h_max) or not h_min < h_max:
            raise AtmosphereError(
                f"altitude range of {name} must satisfy h_min < h_max, "
                f"got {h_min!r} to {h_max!r} m"
            )
        self.name = name
        self.h_min = h_min
        self.h_max = h_max

    def properties(self, h: Scalar) -> AtmosphereState:
        """Air properties at geometric altitude ``h``.

        Parameters
        ----------
        h : geometric altitude [m]: a CasADi ``SX``/``MX``/``DM`` expression, a
            float or a numpy array (evaluated element-wise)

        Returns
        -------
        AtmosphereState
            temperature [K], pressure [Pa], density [kg/m^3], speed of sound [m/s]

        Raises
        ------
        AtmosphereError
            for a numeric altitude that is NaN, infinite or outside ``[h_min, h_max]``,
            or an altitude that is not a number
        """
        if not bk.is_casadi(h):
            try:
                h = np.asarray(h, dtype=float) if np.ndim(h) else float(h)
            except (TypeError, ValueError) as exc:
                raise AtmosphereError(f"altitude must be a number or an array, got {h!r}") from exc
        if not bk.is_symbolic(h):
            self.check_altitude(h)
        return self._evaluate(h)

    def function(self) -> ca.Function:
        """The model as a CasADi function ``h -> (temperature, pressure, density, speed_of_sound)``.

        Built on a scalar ``SX`` symbol and named ``atmosphere_<name>``.

        Returns
        -------
        casadi.Function
            input ``h`` [m]; outputs ``temperature`` [K], ``pressure`` [Pa],
            ``density`` [kg/m^3], ``speed_of_sound`` [m/s]
        """
        h = ca.SX.sym("h")
        s = self.properties(h)
        outputs = [s.temperature, s.pressure, s.density, s.speed_of_sound]
        return ca.Function(
            f"atmosphere_{_slug(self.name)}",
            [h],
            [ca.SX(o) for o in outputs],
            ["h"],
            ["temperature", "pressure", "density", "speed_of_sound"],
        )

    def check_altitude(self, h: Any) -> None:
        """Raise :class:`AtmosphereError` if a numeric altitude is not finite or out of range."""
        values = np.asarray(h, dtype=float).ravel()
        bounds = f"{_fmt_bound(self.h_min)} to {_fmt_bound(self.h_max)} m"
        bad = ~np.isfinite(values)
        if bad.any():
            raise AtmosphereError(
                f"altitude {float(values[bad][0])!r} m is not a finite number "
                f"(the range of {self.name} is {bounds})"
            )
        bad = (values < self.h_min) | (values > self.h_max)
        if bad.any():
            raise AtmosphereError(
                f"altitude {float(values[bad][0])!r} m is outside the range of {self.name} "
                f"({bounds})"
            )

    @abstractmethod
    def _evaluate(self, h: Scalar) -> AtmosphereState:
        """The properties at ``h`` (already checked if numeric), through one code path."""

    def __repr__(self) -> str:
        return f"{type(self).__name__}(name={self.name!r}, h_min={self.h_min}, h_max={self.h_max})"


# --- US Standard Atmosphere 1976 ---------------------------------------------------------------
def _layer_temperature(H: Scalar, Hb: float, Tb: float, L: float) -> Scalar:
    """Molecular-scale temperature in a layer, ``TM = TM_b + L_b (H - H_b)`` (US76 eq. 23) [K]."""
    return Tb + L * (H - Hb)


def _layer_pressure(H: Scalar, Hb: float, Tb: float, Pb: float, L: float) -> Scalar:
    """Pressure in a layer (US76 eq. 33a for ``L != 0``, eq. 33b for ``L == 0``) [Pa].

    ``H`` must lie in the layer (or where ``TM > 0``); callers clamp it.
    """
    if L == 0.0:
        return Pb * bk.exp(-G0 * M0 * (H - Hb) / (R_STAR * Tb))
    return Pb * bk.power(Tb / _layer_temperature(H, Hb, Tb, L), G0 * M0 / (R_STAR * L))


def _us76_base_values() -> tuple[tuple[float, ...], tuple[float, ...]]:
    """Molecular-scale temperature [K] and pressure [Pa] at each layer base (eqs. 23, 33)."""
    temps, pressures = [T0], [P0]
    for i in range(len(_LAYER_BASES) - 1):
        Hb, Ht, L = _LAYER_BASES[i], _LAYER_BASES[i + 1], _LAPSE_RATES[i]
        pressures.append(float(_layer_pressure(Ht, Hb, temps[i], pressures[i], L)))
        temps.append(float(_layer_temperature(Ht, Hb, temps[i], L)))
    return tuple(temps), tuple(pressures)


_BASE_TEMPERATURES, _BASE_PRESSURES = _us76_base_values()

# Per layer, the two pressure-law constants of eq. 33 written as one formula
# ``P = P_b (TM_b / TM)^k exp(c (H - H_b))``: eq. 33a has ``k = g0 M0 / (R* L_b)`` and
# ``c = 0``, eq. 33b (isothermal, ``L_b = 0``) has ``k = 0`` and ``c = -g0 M0 / (R* TM_b)``.
_POWER_EXPONENTS: tuple[float, ...] = tuple(
    0.0 if L == 0.0 else G0 * M0 / (R_STAR * L) for L in _LAPSE_RATES
)
_EXPONENTIAL_RATES: tuple[float, ...] = tuple(
    -G0 * M0 / (R_STAR * Tb) if L == 0.0 else 0.0
    for L, Tb in zip(_LAPSE_RATES, _BASE_TEMPERATURES, strict=True)
)


def _interval_indicators(x: Scalar, edges: Sequence[float]) -> list[Scalar]:
    """0/1 indicators of the intervals ``(-inf, e_0), [e_0, e_1), ..., [e_last, inf)`` of ``x``.

    Exactly one is 1 (the last for NaN). Each is a difference of two comparisons, so they
    have zero derivative and cost no transcendental function.
    """
    below = [1.0 * (x < e) for e in edges]
    return [below[0], *(b - a for a, b in pairwise(below)), 1.0 - below[-1]]


def _select(indicators: Sequence[Scalar], values: Sequence[float]) -> Scalar:
    """``values[i]`` of the interval whose indicator is 1: ``sum_i indicator_i values_i``.

    Exact (one term is ``1 * values[i]``, the others are 0); zero values add no term.
    """
    out: Scalar = 0.0 * indicators[0]
    for indicator, value in zip(indicators, values, strict=True):
        if value != 0.0:
            out = out + indicator * value
    return out


def _molecular_weight_ratio(h: Scalar) -> Scalar:
    """``M/M0`` at geometric altitude ``h`` [-]: 1 below 80 km, Table 8 linearly up to 86 km.

    Written as a sum of clamped linear segments, so it is continuous and has no branch
    that can be undefined; held at the 86 km value above.
    """
    ratio: Scalar = _like(_M_RATIO[0], h)
    for k in range(len(_M_RATIO_Z) - 1):
        z0, z1 = _M_RATIO_Z[k], _M_RATIO_Z[k + 1]
        slope = (_M_RATIO[k + 1] - _M_RATIO[k]) / (z1 - z0)
        ratio = ratio + slope * (_clamp(h, z0, z1) - z0)
    return ratio


class StandardAtmosphere1976(Atmosphere):
    """U.S. Standard Atmosphere 1976 from 0 to 86 km geometric altitude.

    The seven layers of Table 4 with a linear molecular-scale temperature in
    geopotential altitude ``H = r0 h / (r0 + h)`` (eq. 18). In each layer
    ``TM = TM_b + L_b (H - H_b)`` (eq. 23) and the pressure follows eq. 33a
    (``L_b != 0``) or eq. 33b (``L_b = 0``); the base pressures are computed
    once from these formulas. Then

    - density ``rho = P M0 / (R* TM)`` (eq. 42 with ``T/M = TM/M0``),
    - speed of sound ``a = sqrt(gamma R* TM / M0)`` (eq. 50),
    - kinetic temperature ``T = TM M/M0`` (eq. 21), where ``M/M0`` is 1 below
      80 km and the Table 8 values (interpolated linearly) from 80 to 86 km;
      this is what makes T = 186.87 K at 86 km.

    So ``P = rho R* T / M`` holds everywhere and ``P = rho R T`` with
    ``R = R*/M0`` below 80 km.

    Evaluation (one code path for numbers and CasADi expressions): the layer's
    constants are selected first, as a piecewise-constant function of ``H`` (0/1
    interval indicators, no arithmetic on the altitude), and then one power law and
    one exponential are evaluated, the layer's unused one with a zero exponent. So a
    call costs one ``pow`` and one ``exp`` whatever the layer, and no formula is ever
    evaluated outside its own layer (no NaN/inf in the value or its derivatives).
    Outside 0 to 86 km the bottom and top layer formulas are continued from -5 km to
    100 km; beyond, the values are held.

    Attributes
    ----------
    name : "US Standard Atmosphere 1976"
    h_min : 0 [m]
    h_max : 86000 [m]
    """

    def __init__(self) -> None:
        super().__init__("US Standard Atmosphere 1976", 0.0, 86000.0)

    def _evaluate(self, h: Scalar) -> AtmosphereState:
        h = _clamp(h, *_US76_SYMBOLIC_GUARD)
        H = geopotential_altitude(h)
        t_m, p = self._layer_select(H)
        density = p * M0 / (R_STAR * t_m)
        speed_of_sound = bk.sqrt(GAMMA * R_STAR * t_m / M0)
        temperature = t_m * _molecular_weight_ratio(h)
        return AtmosphereState(temperature, p, density, speed_of_sound)

    @staticmethod
    def _layer_select(h_geo: Scalar) -> tuple[Scalar, Scalar]:
        """Molecular-scale temperature [K] and pressure [Pa] at geopotential altitude ``h_geo``.

        The layer's constants are selected first (piecewise constant in ``h_geo``, layer
        ``i`` on ``[H_i, H_{i+1})``, the bottom and top layers continued beyond), then
        eqs. 23 and 33 are evaluated once: one power law and one exponential, of which
        the layer's unused one has a zero exponent (exactly 1).
        """
        layer = _interval_indicators(h_geo, _LAYER_BASES[1:])
        Hb, Tb, Pb, L, k, c = (
            _select(layer, values)
            for values in (_LAYER_BASES, _BASE_TEMPERATURES, _BASE_PRESSURES, _LAPSE_RATES,
                           _POWER_EXPONENTS, _EXPONENTIAL_RATES)
        )
        dH = h_geo - Hb
        t_m = Tb + L * dH
        p = Pb * bk.power(Tb / t_m, k) * bk.exp(c * dH)
        return t_m, p


# --- constant atmosphere -----------------------------------------------------------------------
class ConstantAtmosphere(Atmosphere):
    """The same air properties at every altitude (wind tunnel, fixed test point).

    Parameters
    ----------
    density : air density [kg/m^3]
    speed_of_sound : speed of sound [m/s]
    temperature : temperature [K]; default ``a^2 / (gamma R)`` with ``R = R*/M0``
    pressure : pressure [Pa]; default ``rho R T`` (ideal gas)
    h_min, h_max : valid geometric altitude range [m]; default unbounded
    name : model name

    Attributes
    ----------
    state : the constant :class:`AtmosphereState` (floats)

    Raises
    ------
    AtmosphereError
        if a value is not a positive finite number
    """

    def __init__(
        self,
        density: float,
        speed_of_sound: float,
        temperature: float | None = None,
        pressure: float | None = None,
        *,
        h_min: float = -math.inf,
        h_max: float = math.inf,
        name: str = "constant atmosphere",
    ) -> None:
        super().__init__(name, h_min, h_max)
        rho = _positive("density", density, "kg/m^3")
        a = _positive("speed_of_sound", speed_of_sound, "m/s")
        if temperature is None:
            t = a**2 / (GAMMA * R_AIR)
        else:
            t = _positive("temperature", temperature, "K")
        p = rho * R_AIR * t if pressure is None else _positive("pressure", pressure, "Pa")
        self.state = AtmosphereState(t, p, rho, a)

    def _evaluate(self, h: Scalar) -> AtmosphereState:
        s = self.state
        return AtmosphereState(
            _like(s.temperature, h),
            _like(s.pressure, h),
            _like(s.density, h),
            _like(s.speed_of_sound, h),
        )


# --- tabulated atmosphere ----------------------------------------------------------------------
def _table_column(field: str, values: Any, n: int, unit: str, positive: bool) -> np.ndarray:
    """A validated 1-D float column of length ``n`` (AtmosphereError naming ``field``)."""
    try:
        arr = np.asarray(values, dtype=float)
    except (TypeError, ValueError) as exc:
        raise AtmosphereError(f"{field} must be a sequence of numbers, got {values!r}") from exc
    if arr.ndim != 1:
        raise AtmosphereError(f"{field} must be one-dimensional, got shape {arr.shape}")
    if arr.size != n:
        raise AtmosphereError(f"{field} has {arr.size} values but altitude has {n}")
    ok = np.isfinite(arr) & (arr > 0.0) if positive else np.isfinite(arr)
    if not ok.all():
        i = int(np.flatnonzero(~ok)[0])
        need = "positive and finite" if positive else "finite"
        raise AtmosphereError(f"{field}[{i}] = {float(arr[i])!r} {unit} must be {need}")
    return arr


def _call_scalar_function(f: ca.Function, x: Scalar) -> Scalar:
    """Evaluate a scalar CasADi function element-wise on a CasADi object, float or array."""
    if bk.is_casadi(x):
        return f(x)
    arr = np.asarray(x, dtype=float)
    out = np.asarray(f(arr.ravel())).reshape(arr.shape)
    return out if arr.ndim else float(out)


class TableAtmosphere(Atmosphere):
    """A user table of air properties, interpolated linearly in altitude.

    Uses ``casadi.interpolant(..., 'linear', ...)``: the natural logarithm of
    density is interpolated (exact for an isothermal layer), speed of sound and
    temperature linearly. Without a temperature column ``T = a^2 / (gamma R)``
    with ``R = R*/M0``; pressure is ``rho R T``. Works on floats, numpy arrays,
    ``DM``, ``MX`` and ``SX`` (in CasADi >= 3.6 an ``SX`` call embeds the
    interpolant as a call node; such ``SX`` functions evaluate, differentiate and
    generate C code, but cannot be ``expand``-ed into pure ``SX`` operations).
    Symbolic altitudes outside the table are clamped to its ends, so the
    properties are held constant there (zero derivative).

    Parameters
    ----------
    altitude : geometric altitudes, strictly increasing, at least two [m]
    density : air density at each altitude [kg/m^3]
    speed_of_sound : speed of sound at each altitude [m/s]
    temperature : temperature at each altitude [K]; optional
    name : model name

    Attributes
    ----------
    altitude : table altitudes [m]
    density : table densities [kg/m^3]
    speed_of_sound : table speeds of sound [m/s]
    temperature : table temperatures [K], or None if derived from speed of sound
    h_min, h_max : first and last table altitude [m]

    Raises
    ------
    AtmosphereError
        for unequal lengths, fewer than two rows, altitudes not strictly increasing,
        or values that are not positive and finite
    """

    def __init__(
        self,
        altitude: Sequence[float] | np.ndarray,
        density: Sequence[float] | np.ndarray,
        speed_of_sound: Sequence[float] | np.ndarray,
        temperature: Sequence[float] | np.ndarray | None = None,
        name: str = "table",
    ) -> None:
        n = int(np.size(altitude))
        alt = _table_column("altitude", altitude, n, "m", positive=False)
        if n < 2:
            raise AtmosphereError(f"altitude needs at least 2 values, got {n}")
        steps = np.diff(alt)
        if not (steps > 0.0).all():
            i = int(np.flatnonzero(steps <= 0.0)[0]) + 1
            raise AtmosphereError(
                f"altitude must be strictly increasing: altitude[{i}] = {float(alt[i])!r} m "
                f"follows altitude[{i - 1}] = {float(alt[i - 1])!r} m"
            )
        super().__init__(name, alt[0], alt[-1])
        self.altitude = alt
        self.density = _table_column("density", density, n, "kg/m^3", positive=True)
        self.speed_of_sound = _table_column("speed_of_sound", speed_of_sound, n, "m/s", True)
        self.temperature = (
            None if temperature is None
            else _table_column("temperature", temperature, n, "K", positive=True)
        )
        self._log_density = self._interpolant("log_density", np.log(self.density))
        self._speed_of_sound = self._interpolant("speed_of_sound", self.speed_of_sound)
        self._temperature = (
            None if self.temperature is None
            else self._interpolant("temperature", self.temperature)
        )

    def _interpolant(self, output: str, values: np.ndarray) -> ca.Function:
        """A named scalar function ``h -> output`` wrapping a linear CasADi interpolant."""
        base = f"{_slug(self.name)}_{output}"
        interp = ca.interpolant(f"{base}_interpolant", "linear", [self.altitude.tolist()],
                                values.tolist())
        h = ca.MX.sym("h")
        return ca.Function(base, [h], [interp(h)], ["h"], [output])

    def _evaluate(self, h: Scalar) -> AtmosphereState:
        h = _clamp(h, self.h_min, self.h_max)
        density = bk.exp(_call_scalar_function(self._log_density, h))
        speed_of_sound = _call_scalar_function(self._speed_of_sound, h)
        if self._temperature is None:
            temperature = speed_of_sound**2 / (GAMMA * R_AIR)
        else:
            temperature = _call_scalar_function(self._temperature, h)
        pressure = density * R_AIR * temperature
        return AtmosphereState(temperature, pressure, density, speed_of_sound)


# --- overridden atmosphere ---------------------------------------------------------------------
class OverriddenAtmosphere(Atmosphere):
    """A base model with its density and/or speed of sound replaced by constants.

    With speed of sound overridden, temperature follows it:
    ``T = T_base (a / a_base)^2`` (i.e. ``a^2/(gamma R)`` for the US76 below
    80 km). Pressure stays consistent with the base model's gas:
    ``P = P_base (rho / rho_base) (T / T_base)``, i.e. ``rho R T``. Properties
    not overridden are those of the base model. The range is the base model's.

    Parameters
    ----------
    base : the atmosphere model to modify
    density : constant air density [kg/m^3], or None to keep the base model's
    speed_of_sound : constant speed of sound [m/s], or None to keep the base model's

    Attributes
    ----------
    base : the base model
    density : the overriding density [kg/m^3] or None
    speed_of_sound : the overriding speed of sound [m/s] or None

    Raises
    ------
    AtmosphereError
        if an override is not a positive finite number
    """

    def __init__(
        self,
        base: Atmosphere,
        density: float | None = None,
        speed_of_sound: float | None = None,
    ) -> None:
        self.density = None if density is None else _positive("density", density, "kg/m^3")
        self.speed_of_sound = (
            None if speed_of_sound is None
            else _positive("speed_of_sound", speed_of_sound, "m/s")
        )
        changed = [k for k, v in (("density", self.density),
                                  ("speed of sound", self.speed_of_sound)) if v is not None]
        name = f"{base.name} with {' and '.join(changed)} overridden" if changed else base.name
        super().__init__(name, base.h_min, base.h_max)
        self.base = base

    def _evaluate(self, h: Scalar) -> AtmosphereState:
        s = self.base._evaluate(h)
        temperature, density, speed_of_sound = s.temperature, s.density, s.speed_of_sound
        if self.speed_of_sound is not None:
            speed_of_sound = _like(self.speed_of_sound, h)
            temperature = s.temperature * (speed_of_sound / s.speed_of_sound) ** 2
        if self.density is not None:
            density = _like(self.density, h)
        pressure = s.pressure * (density / s.density) * (temperature / s.temperature)
        return AtmosphereState(temperature, pressure, density, speed_of_sound)


def override(
    atmosphere: Atmosphere,
    density: float | None = None,
    speed_of_sound: float | None = None,
) -> OverriddenAtmosphere:
    """``atmosphere`` with density and/or speed of sound replaced by constants.

    See :class:`OverriddenAtmosphere`.

    Parameters
    ----------
    atmosphere : the base model
    density : constant air density [kg/m^3], or None
    speed_of_sound : constant speed of sound [m/s], or None

    Returns
    -------
    OverriddenAtmosphere
    """
    return OverriddenAtmosphere(atmosphere, density=density, speed_of_sound=speed_of_sound)


# --- registry ----------------------------------------------------------------------------------
_REGISTRY: dict[str, Callable[[], Atmosphere]] = {"us76": StandardAtmosphere1976}


def get_atmosphere(name: str = "us76") -> Atmosphere:
    """A named standard atmosphere model.

    Parameters
    ----------
    name : model name, case-insensitive; known: ``"us76"`` (US Standard Atmosphere 1976)

    Returns
    -------
    Atmosphere

    Raises
    ------
    AtmosphereError
        for an unknown name (the message lists the known names)
    """
    key = str(name).strip().lower()
    if key not in _REGISTRY:
        raise AtmosphereError(
            f"unknown atmosphere {name!r}; known atmospheres: {', '.join(sorted(_REGISTRY))}"
        )
    return _REGISTRY[key]()
