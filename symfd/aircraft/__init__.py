"""Aircraft definitions: mass properties, geometry, controls, aerodynamics, propulsion.

An :class:`Aircraft` bundles everything the equations of motion need about one
airframe. Aircraft are read from TOML files (:func:`load_aircraft`, format in
:mod:`symfd.aircraft.fileformat`); the built-in ones are listed by
:func:`builtin_aircraft`.

All quantities are SI and radians; body axes x forward, y right, z down.
"""

from __future__ import annotations

import math
import re
from collections import Counter
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace
from types import MappingProxyType
from typing import Any, NoReturn, Protocol, runtime_checkable

import casadi as ca
import numpy as np

from symfd import backend as bk
from symfd.aircraft.aero import AeroInput, AeroModel, AeroOutput
from symfd.errors import AircraftError, ModelError

__all__ = [
    "CONTROL_GROUPS",
    "CONTROL_ROLES",
    "Aircraft",
    "Control",
    "ControlRoles",
    "Geometry",
    "LIMIT_QUANTITIES",
    "PropulsionModel",
    "StateDomain",
    "StatefulPropulsion",
    "Setting",
    "builtin_aircraft",
    "inertia_problem",
    "inertia_tensor",
    "load_aircraft",
    "model_identifier",
]

CONTROL_UNITS = ("rad", "-")
"""Units a control may have: an angle [rad] or a fraction/setting [-]."""

CONTROL_ROLES = ("pitch", "roll", "yaw", "thrust", "none")
"""What a control is the effector of: a moment axis, thrust, or nothing in particular."""

CONTROL_GROUPS = ("longitudinal", "lateral", "other")
"""Which subsystem a control belongs to (linear subsystems, coupling blocks)."""

_ROLE_GROUPS = {"pitch": "longitudinal", "thrust": "longitudinal", "roll": "lateral",
                "yaw": "lateral", "none": "other"}
"""The group a control of each role belongs to unless it declares one."""

_INERTIA_RTOL = 1e-9

LIMIT_QUANTITIES: Mapping[str, str] = MappingProxyType(
    {
        "alpha": "angle",
        "beta": "angle",
        "airspeed": "speed",
        "mach": "dimensionless",
        "load_factor": "dimensionless",
    }
)
"""Model outputs that :attr:`Aircraft.limits` may bound: name -> dimension.

The names are those of the outputs of the equations of motion (angle of attack
and sideslip [rad], true airspeed [m/s], Mach number [-], load factor [-]).
"""

_NON_NEGATIVE_LIMITS = ("airspeed", "mach")
"""Limited quantities that are non-negative by definition."""

_SI_UNITS = {"angle": "rad", "speed": "m/s", "dimensionless": "-"}

_INFERENCE_AIRSPEED = 50.0
"""Airspeed [m/s] of the role inference for an aircraft without a reference airspeed."""

_SEA_LEVEL_DENSITY = 1.225
"""Sea-level standard air density [kg/m^3] (US Standard Atmosphere 1976)."""

_SEA_LEVEL_SOUND_SPEED = 340.294
"""Sea-level standard speed of sound [m/s] (US Standard Atmosphere 1976)."""


class PropulsionModel(Protocol):
    """Anything that maps an :class:`AeroInput` to a body-axis thrust force and moment."""

    def thrust(self, inp: AeroInput) -> tuple[Any, Any]:  # pragma: no cover - protocol
        """Return ``(force [N], moment about the c.m. [N m])``, body axes."""
        ...


@runtime_checkable
class StatefulPropulsion(PropulsionModel, Protocol):
    """A propulsion model with states of its own (e.g. a lagging engine power level)."""

    @property
    def state_variables(self) -> tuple[Any, ...]:  # pragma: no cover - protocol
        """The engine's states as model Variables, in order."""
        ...

    def state_derivatives(self, inp: AeroInput) -> Mapping[str, Any]:  # pragma: no cover
        """Name -> time derivative of each engine state at ``inp``."""
        ...


@runtime_checkable
class StateDomain(Protocol):
    """A model whose own states have a domain outside which its equations are undefined
    (a propeller at rest has no advance ratio)."""

    def check_states(self, values: Mapping[str, float]) -> None:  # pragma: no cover
        """Raise :class:`~symfd.errors.ModelError` naming a state value (name -> value)
        outside its domain and the domain expected."""
        ...


@dataclass(frozen=True)
class Control:
    """One control input.

    Attributes
    ----------
    name : identifier used in input vectors and model code
    unit : ``"rad"`` for a deflection, ``"-"`` for a fraction (e.g. throttle 0..1)
    min, max : position limits in ``unit`` [rad or -], ``min < max``
    description : free text
    role : one of :data:`CONTROL_ROLES`, or None to infer it when the aircraft is
        built (see :class:`ControlRoles`)
    group : one of :data:`CONTROL_GROUPS`, or None for the default of the role
    """

    name: str
    unit: str
    min: float
    max: float
    description: str = ""
    role: str | None = None
    group: str | None = None

    def __post_init__(self) -> None:
        if not (isinstance(self.name, str) and self.name.isidentifier()):
            raise AircraftError(
                f"name: expected an identifier (letters, digits, _), got {self.name!r}"
            )
        if self.unit not in CONTROL_UNITS:
            raise AircraftError(
                f"unit of control {self.name!r}: expected one of {CONTROL_UNITS}, "
                f"got {self.unit!r}"
            )
        if not (math.isfinite(self.min) and math.isfinite(self.max)):
            raise AircraftError(
                f"limits of control {self.name!r}: expected finite numbers, "
                f"got [{self.min!r}, {self.max!r}] {self.unit}"
            )
        if not self.min < self.max:
            raise AircraftError(
                f"limits of control {self.name!r}: expected min < max, "
                f"got min = {self.min!r} {self.unit} and max = {self.max!r} {self.unit}"
            )
        for key, allowed in (("role", CONTROL_ROLES), ("group", CONTROL_GROUPS)):
            value = getattr(self, key)
            if value is not None and value not in allowed:
                raise AircraftError(
                    f"{key} of control {self.name!r}: expected one of {allowed}, got {value!r}"
                )


@dataclass(frozen=True)
class Setting:
    """A configuration setting, constant during a simulation (e.g. gear up/down).

    Attributes
    ----------
    name : identifier, key of :attr:`AeroInput.settings`
    default : value used when the caller gives none (e.g. 0 = gear up) [-]
    description : free text, should say what the values mean
    """

    name: str
    default: float
    description: str = ""

    def __post_init__(self) -> None:
        if not (isinstance(self.name, str) and self.name.isidentifier()):
            raise AircraftError(
                f"name: expected an identifier (letters, digits, _), got {self.name!r}"
            )
        if isinstance(self.default, bool) or not isinstance(self.default, (int, float)):
            raise AircraftError(
                f"default of setting {self.name!r}: expected a number, got {self.default!r}"
            )


@dataclass(frozen=True)
class Geometry:
    """Reference geometry.

    Attributes
    ----------
    S : wing reference area [m^2]
    b : wing span [m]
    cbar : mean aerodynamic chord [m]
    extras : further named quantities in SI units (aspect ratios [-], taper
        ratios [-], sweep angles [rad], tail lengths [m], ...) read by the
        aerodynamic model
    """

    S: float
    b: float
    cbar: float
    extras: Mapping[str, float] = field(default_factory=dict)

    def __post_init__(self) -> None:
        for name in ("S", "b", "cbar"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                unit = "m^2" if name == "S" else "m"
                raise AircraftError(f"{name}: expected a positive value [{unit}], got {value!r}")
        object.__setattr__(self, "extras", MappingProxyType(dict(self.extras)))

    def extra(self, name: str) -> float:
        """The extra quantity ``name`` (SI).

        Raises
        ------
        AircraftError
            ``name`` is not among the extras.
        """
        try:
            return self.extras[name]
        except KeyError:
            raise AircraftError(
                f"geometry.extras: missing {name!r}; got {sorted(self.extras)}"
            ) from None


@dataclass(frozen=True)
class ControlRoles:
    """The controls of an aircraft by role and by group (names, in input-vector order).

    A control's role is what it is the effector of: ``pitch``, ``roll``, ``yaw``
    (the moment axis it balances in trim), ``thrust``, or ``none``. Trim frees the
    roll and yaw effectors in every manoeuvre and the controls of
    :attr:`Aircraft.trim_effectors` (by default the pitch and thrust effectors).
    A control's group (``longitudinal``, ``lateral``, ``other``) decides the
    inputs of the linear subsystems and of the coupling blocks; by default
    pitch and thrust effectors are longitudinal, roll and yaw effectors
    lateral, the others ``other``.

    A role that is not declared is inferred when the aircraft is built, from
    its own models at zero angle of attack, sideslip, rates and controls
    (zero clipped into the control's limits) and the reference condition:
    ``thrust`` if the thrust force depends on the control; otherwise the axis
    (roll, pitch, yaw) of the largest body angular acceleration per unit of
    control, ``I^-1 dM/du``; ``none`` if the control gives no moment.

    Attributes
    ----------
    pitch, roll, yaw, thrust : names of the controls with that role
    longitudinal, lateral, other : names of the controls in that group
    """

    pitch: tuple[str, ...] = ()
    roll: tuple[str, ...] = ()
    yaw: tuple[str, ...] = ()
    thrust: tuple[str, ...] = ()
    longitudinal: tuple[str, ...] = ()
    lateral: tuple[str, ...] = ()
    other: tuple[str, ...] = ()

    @classmethod
    def of(cls, controls: Sequence[Control]) -> ControlRoles:
        """The roles and groups of controls whose ``role`` and ``group`` are resolved."""
        return cls(**{
            key: tuple(c.name for c in controls if key in (c.role, c.group))
            for key in (*(r for r in CONTROL_ROLES if r != "none"), *CONTROL_GROUPS)
        })


def model_identifier(name: str) -> str:
    """A valid model and function identifier derived from a display name.

    Lower case, every run of characters other than ASCII letters and digits
    replaced by one ``_``, no leading or trailing ``_``, and ``ac_`` in front if
    it starts with a digit: ``"Cessna-172"`` -> ``cessna_172``, ``"172"`` ->
    ``ac_172``, ``"F/A-18"`` -> ``f_a_18``.

    Raises
    ------
    AircraftError
        ``name`` is not a string or has no letter or digit.
    """
    if not isinstance(name, str):
        raise AircraftError(f"aircraft name: expected a string, got {name!r}")
    ident = re.sub(r"[^a-z0-9]+", "_", name.lower()).strip("_")
    if not ident:
        raise AircraftError(
            f"aircraft name: expected a name with at least one ASCII letter or digit, "
            f"got {name!r}"
        )
    return f"ac_{ident}" if ident[0].isdigit() else ident


def inertia_tensor(
    Ixx: float, Iyy: float, Izz: float, Ixz: float = 0.0, Ixy: float = 0.0, Iyz: float = 0.0
) -> np.ndarray:
    """The inertia tensor from moments and products of inertia [kg m^2].

    ``I = [[Ixx, -Ixy, -Ixz], [-Ixy, Iyy, -Iyz], [-Ixz, -Iyz, Izz]]`` (Stengel,
    *Aircraft Equations of Motion - 2*, "Inertia matrix"), with the products
    defined as ``Ixz = integral of x z dm`` etc.
    """
    tensor = np.array([[Ixx, -Ixy, -Ixz], [-Ixy, Iyy, -Iyz], [-Ixz, -Iyz, Izz]], dtype=float)
    return tensor + 0.0  # turns -0.0 entries into 0.0


def inertia_problem(tensor: Any, triangle: bool = True) -> str | None:
    """What is physically wrong with an inertia tensor, or ``None`` if nothing is.

    Checks: a finite symmetric 3x3 matrix, positive definite, and (if ``triangle``)
    principal moments satisfying the triangle inequality (each <= the sum of the
    other two, to a relative tolerance of 1e-9), which every real mass distribution
    does. ``triangle=False`` waives only that last check (for data from other tools
    that violate it; the equations of motion need only positive definiteness).
    """
    arr = np.asarray(tensor, dtype=float)
    if arr.shape != (3, 3) or not np.all(np.isfinite(arr)):
        return f"expected a finite 3x3 matrix, got {arr.tolist()!r}"
    scale = float(np.max(np.abs(arr)))
    if not np.allclose(arr, arr.T, rtol=0.0, atol=_INERTIA_RTOL * scale):
        return f"expected a symmetric matrix, got {arr.tolist()!r}"
    principal = np.linalg.eigvalsh(arr)
    shown = ", ".join(f"{v:.6g}" for v in principal)
    if principal[0] <= 0:
        return (
            f"expected a positive definite tensor, got principal moments [{shown}] kg*m^2 "
            f"(a product of inertia too large for the moments of inertia?)"
        )
    total = float(np.sum(principal))
    largest = float(principal[-1])
    if triangle and largest > (total - largest) + _INERTIA_RTOL * total:
        return (
            f"expected principal moments with each <= the sum of the other two "
            f"(triangle inequality), got [{shown}] kg*m^2: {largest:.6g} > "
            f"{total - largest:.6g}"
        )
    return None


def _is_default_zero(v: Any) -> bool:
    """True for a numeric all-zero tuple/list, the AeroOutput default for thrust."""
    return isinstance(v, (tuple, list)) and all(
        isinstance(c, (int, float)) and c == 0 for c in v
    )


def _as_vec3(v: Any) -> Any:
    if isinstance(v, (tuple, list)):
        v = bk.vector(*v)
    return bk.as_vector3(v)


def _add3(a: Any, b: Any) -> Any:
    """Sum of two body-axis 3-vectors of any backend kind."""
    if _is_default_zero(a):
        return b
    if _is_default_zero(b):
        return a
    a, b = _as_vec3(a), _as_vec3(b)
    if bk.is_casadi(a) != bk.is_casadi(b):
        a, b = (a, ca.DM(np.asarray(b))) if bk.is_casadi(a) else (ca.DM(np.asarray(a)), b)
    return a + b


@dataclass(frozen=True, eq=False)
class Aircraft:
    """One aircraft: mass properties, geometry, controls, aerodynamic and propulsion models.

    Attributes
    ----------
    name : display name, any text (``"Cessna-172"``, ``"172"``); models and
        functions are named after :attr:`identifier`
    mass : m [kg]
    inertia : 3x3 inertia tensor about the c.m., body axes [kg m^2], with the
        usual sign: ``[[Ixx, -Ixy, -Ixz], [-Ixy, Iyy, -Iyz], [-Ixz, -Iyz, Izz]]``
    geometry : reference geometry
    controls : control inputs, in the order of the input vector; their ``role``
        and ``group`` are resolved when the aircraft is built (see
        :class:`ControlRoles`); no control or setting may be named like a
        variable of a model (a state, input, parameter or output, e.g. ``theta``)
    settings : configuration settings (gear, spoilers, ...)
    aero : aerodynamic model (:class:`symfd.aircraft.aero.AeroModel`)
    propulsion : propulsion model with ``thrust(inp) -> (force, moment)``, or None
    trim_effectors : names of the controls a longitudinal trim adjusts by
        default (None: the pitch and thrust effectors); the roll and yaw
        effectors are adjusted too, the other controls are held at the values
        the caller gives
    source : file the aircraft was read from (``"<memory>"`` if built in code)
    description : free text
    reference_condition : the aircraft's reference flight condition, ``altitude``
        [m] and ``airspeed`` [m/s] (either may be absent); ``symfd report``
        uses it when no condition is given
    environment : the file's ``atmosphere`` (an Atmosphere) and ``g`` [m/s^2], either
        may be absent (:mod:`symfd.aircraft.environment`); models use them as defaults
    actuators : actuator dynamics of some controls (:mod:`symfd.aircraft.actuators`)
    limits : flight-envelope limits, output name (a key of
        :data:`LIMIT_QUANTITIES`) -> ``(min, max)`` in SI units [rad, m/s or -],
        ``min < max``: the range of each model output within which the aircraft
        model is valid (bounds for trim, stop events for simulation); empty if
        none are given. Read-only.
    handling_qualities : ``{"class": ..., "category": ...}`` of the file's
        ``[handling_qualities]`` section (MIL-F-8785C aircraft class and
        flight-phase category), empty if none
    triangle_inequality : True (default): the principal moments of ``inertia`` must
        obey the triangle inequality, as every real mass distribution does; False
        waives that check explicitly (the tensor must still be positive definite),
        for data from other tools that violate it (an imported JSBSim aircraft
        records the violated inequality among its assumptions)
    """

    name: str
    mass: float
    inertia: np.ndarray
    geometry: Geometry
    controls: tuple[Control, ...]
    settings: tuple[Setting, ...]
    aero: AeroModel
    propulsion: PropulsionModel | None = None
    trim_effectors: tuple[str, ...] | None = None
    source: str = "<memory>"
    description: str = ""
    limits: Mapping[str, tuple[float, float]] = field(default_factory=dict)
    reference_condition: Mapping[str, float] = field(default_factory=dict)
    handling_qualities: Mapping[str, str] = field(default_factory=dict)
    environment: Mapping[str, Any] = field(default_factory=dict)
    actuators: tuple[Any, ...] = ()
    triangle_inequality: bool = True

    def __post_init__(self) -> None:
        object.__setattr__(self, "controls", tuple(self.controls))
        object.__setattr__(self, "settings", tuple(self.settings))
        try:
            model_identifier(self.name)
        except AircraftError as exc:
            self._fail(str(exc))
        inertia = np.array(self.inertia, dtype=float)
        self._check_mass(inertia)
        inertia.setflags(write=False)
        object.__setattr__(self, "inertia", inertia)
        self._check_names()
        object.__setattr__(self, "limits", MappingProxyType(self._checked_limits()))
        object.__setattr__(self, "controls", self._resolved_controls())
        if self.trim_effectors is None:
            roles = self.roles
            effectors = [n for n in self.control_names if n in roles.pitch + roles.thrust]
            object.__setattr__(self, "trim_effectors", tuple(effectors))
        else:
            object.__setattr__(self, "trim_effectors", tuple(self.trim_effectors))

    def _fail(self, message: str) -> NoReturn:
        raise AircraftError(f"{self.source}: aircraft {self.name!r}: {message}")

    def _check_mass(self, inertia: np.ndarray) -> None:
        if not (math.isfinite(self.mass) and self.mass > 0):
            self._fail(f"mass: expected a positive mass [kg], got {self.mass!r}")
        if not isinstance(self.triangle_inequality, bool):
            self._fail(f"triangle_inequality: expected True or False, got "
                       f"{self.triangle_inequality!r}")
        problem = inertia_problem(inertia, self.triangle_inequality)
        if problem is not None:
            self._fail(f"inertia: {problem}")

    def _check_names(self) -> None:
        for kind, names in (("control", self.control_names), ("setting", self.setting_names)):
            duplicates = sorted(n for n, k in Counter(names).items() if k > 1)
            if duplicates:
                self._fail(f"{kind}s: expected unique names, got duplicates {duplicates}")
        self._check_model_names()
        unknown = [n for n in self.trim_effectors or () if n not in self.control_names]
        if unknown:
            self._fail(
                f"trim_effectors: expected names of controls {list(self.control_names)}, "
                f"got unknown {unknown}"
            )
        throttle = getattr(self.propulsion, "throttle", None)
        if throttle is not None and throttle not in self.control_names:
            self._fail(
                f"propulsion throttle: expected one of the controls "
                f"{list(self.control_names)}, got {throttle!r}"
            )

    def _check_model_names(self) -> None:
        """No control or setting may be named like a variable of any model form."""
        from symfd.eom import model_variables  # symfd.eom imports this module

        reserved = model_variables()
        for kind, names in (("control", self.control_names), ("setting", self.setting_names)):
            for n in names:
                if n in reserved:
                    self._fail(
                        f"{kind} {n!r}: expected a name other than those of the model "
                        f"variables, got the name of the {reserved[n]}"
                    )

    def _resolved_controls(self) -> tuple[Control, ...]:
        """The controls with their roles (declared or inferred) and groups."""
        pending = [c.name for c in self.controls if c.role is None]
        roles = self._inferred_roles(pending) if pending else {}
        resolved = []
        for c in self.controls:
            role = c.role or roles[c.name]
            resolved.append(replace(c, role=role, group=c.group or _ROLE_GROUPS[role]))
        return tuple(resolved)

    def _inferred_roles(self, names: Sequence[str]) -> dict[str, str]:
        """Roles of the controls ``names`` from the models (see :class:`ControlRoles`)."""
        try:
            thrust, acceleration = self._control_sensitivities()
        except (AircraftError, ModelError, RuntimeError, TypeError, ValueError) as exc:
            reason = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
            self._fail(
                f"roles of controls {list(names)}: cannot infer them from the aircraft's "
                f"models ({reason}); expected a declared role among {CONTROL_ROLES}"
            )
        if not (np.all(np.isfinite(thrust)) and np.all(np.isfinite(acceleration))):
            self._fail(
                f"roles of controls {list(names)}: the aircraft's models give non-finite "
                f"control derivatives at zero alpha, beta and controls; expected a declared "
                f"role among {CONTROL_ROLES}"
            )
        roles = {}
        for name in names:
            j = self.control_index(name)
            axis = int(np.argmax(np.abs(acceleration[:, j])))
            if np.any(thrust[:, j] != 0):
                roles[name] = "thrust"
            elif acceleration[axis, j] != 0:
                roles[name] = ("roll", "pitch", "yaw")[axis]
            else:
                roles[name] = "none"
        return roles

    def _control_sensitivities(self) -> tuple[np.ndarray, np.ndarray]:
        """``d thrust / du`` [N per unit] and ``I^-1 dM/du`` [rad/s^2 per unit], 3 x n.

        At zero angle of attack, sideslip, rates and attitude, zero controls (clipped into
        their limits), sea-level standard air and the reference airspeed
        (:data:`_INFERENCE_AIRSPEED` if the aircraft has none).
        """
        u = ca.SX.sym("u", len(self.controls))
        speed = float(self.reference_condition.get("airspeed", _INFERENCE_AIRSPEED))
        inp = AeroInput(
            airspeed=speed, alpha=0.0, beta=0.0, p=0.0, q=0.0, r=0.0,
            mach=speed / _SEA_LEVEL_SOUND_SPEED, density=_SEA_LEVEL_DENSITY,
            speed_of_sound=_SEA_LEVEL_SOUND_SPEED, qbar=0.5 * _SEA_LEVEL_DENSITY * speed**2,
            altitude=0.0, controls={n: u[i] for i, n in enumerate(self.control_names)},
            attitude=(0.0, 0.0, 0.0),
        )
        out = self.evaluate(inp)
        moment = ca.SX(_as_vec3(_add3(out.moment, out.thrust_moment)))
        thrust = ca.SX(_as_vec3(out.thrust))
        fun = ca.Function(
            "control_sensitivities", [u], [ca.jacobian(thrust, u), ca.jacobian(moment, u)],
            ["u"], ["dthrust_du", "dmoment_du"],
        )
        u0 = np.clip(0.0, self.control_lower, self.control_upper)
        d_thrust, d_moment = (np.array(m.full()) for m in fun(u0))
        return d_thrust, np.linalg.solve(self.inertia, d_moment)

    def _checked_limits(self) -> dict[str, tuple[float, float]]:
        """The limits as ``name -> (min, max)`` floats, after checking them."""
        if not isinstance(self.limits, Mapping):
            self._fail(f"limits: expected a mapping name -> (min, max), got {self.limits!r}")
        checked = {}
        for name, bounds in self.limits.items():
            if name not in LIMIT_QUANTITIES:
                self._fail(
                    f"limits: expected names among {list(LIMIT_QUANTITIES)}, "
                    f"got unknown {name!r}"
                )
            checked[name] = self._checked_bounds(name, bounds)
        return checked

    def _checked_bounds(self, name: str, bounds: Any) -> tuple[float, float]:
        unit = _SI_UNITS[LIMIT_QUANTITIES[name]]
        try:
            lo, hi = (float(v) for v in bounds)
        except (TypeError, ValueError):
            self._fail(f"limits.{name}: expected (min, max) numbers [{unit}], got {bounds!r}")
        if not (math.isfinite(lo) and math.isfinite(hi)):
            self._fail(f"limits.{name}: expected finite numbers, got [{lo!r}, {hi!r}] {unit}")
        if not lo < hi:
            self._fail(
                f"limits.{name}: expected min < max, got min = {lo!r} {unit} and "
                f"max = {hi!r} {unit}"
            )
        if name in _NON_NEGATIVE_LIMITS and lo < 0:
            self._fail(f"limits.{name}: expected min >= 0, got {lo!r} {unit}")
        return lo, hi

    # --- names and indices -------------------------------------------------------------------

    @property
    def control_names(self) -> tuple[str, ...]:
        """Names of the controls, in input-vector order."""
        return tuple(c.name for c in self.controls)

    @property
    def identifier(self) -> str:
        """The name as a valid model and function identifier (:func:`model_identifier`)."""
        return model_identifier(self.name)

    @property
    def roles(self) -> ControlRoles:
        """The controls by role and by group (:class:`ControlRoles`)."""
        return ControlRoles.of(self.controls)

    @property
    def longitudinal_controls(self) -> tuple[str, ...]:
        """Names of the controls of the longitudinal group, in input-vector order."""
        return self.roles.longitudinal

    @property
    def lateral_controls(self) -> tuple[str, ...]:
        """Names of the controls of the lateral group, in input-vector order."""
        return self.roles.lateral

    @property
    def setting_names(self) -> tuple[str, ...]:
        """Names of the configuration settings."""
        return tuple(s.name for s in self.settings)

    @property
    def setting_defaults(self) -> dict[str, float]:
        """Setting name -> default value."""
        return {s.name: s.default for s in self.settings}

    @property
    def control_lower(self) -> np.ndarray:
        """Lower control limits, in input-vector order [rad or -]."""
        return np.array([c.min for c in self.controls])

    @property
    def control_upper(self) -> np.ndarray:
        """Upper control limits, in input-vector order [rad or -]."""
        return np.array([c.max for c in self.controls])

    def control_index(self, name: str) -> int:
        """Position of control ``name`` in the input vector.

        Raises
        ------
        ModelError
            Unknown control name.
        """
        try:
            return self.control_names.index(name)
        except ValueError:
            raise ModelError(
                f"unknown control {name!r} of aircraft {self.name!r}; expected one of "
                f"{list(self.control_names)}"
            ) from None

    def control(self, name: str) -> Control:
        """The :class:`Control` called ``name`` (ModelError if unknown)."""
        return self.controls[self.control_index(name)]

    # --- inertia components ------------------------------------------------------------------

    @property
    def Ixx(self) -> float:
        """Moment of inertia about body x [kg m^2]."""
        return float(self.inertia[0, 0])

    @property
    def Iyy(self) -> float:
        """Moment of inertia about body y [kg m^2]."""
        return float(self.inertia[1, 1])

    @property
    def Izz(self) -> float:
        """Moment of inertia about body z [kg m^2]."""
        return float(self.inertia[2, 2])

    @property
    def Ixz(self) -> float:
        """Product of inertia Ixz = integral of x z dm [kg m^2] (tensor entry is -Ixz)."""
        return float(-self.inertia[0, 2])

    @property
    def Ixy(self) -> float:
        """Product of inertia Ixy = integral of x y dm [kg m^2] (tensor entry is -Ixy)."""
        return float(-self.inertia[0, 1])

    @property
    def Iyz(self) -> float:
        """Product of inertia Iyz = integral of y z dm [kg m^2] (tensor entry is -Iyz)."""
        return float(-self.inertia[1, 2])

    # --- evaluation --------------------------------------------------------------------------

    @property
    def extra_states(self) -> tuple[Any, ...]:
        """The aircraft's own states (engine, then actuators) as model Variables, in order."""
        engine = (tuple(self.propulsion.state_variables)
                  if isinstance(self.propulsion, StatefulPropulsion) else ())
        return engine + tuple(v for a in self.actuators for v in a.states)

    def check_states(self, values: Mapping[str, float]) -> None:
        """Check the values (name -> value) of :attr:`extra_states` against their domain.

        Raises
        ------
        ModelError
            A value outside its state's domain (see :class:`StateDomain`).
        """
        if isinstance(self.propulsion, StateDomain):
            self.propulsion.check_states(values)

    def state_derivatives(self, inp: AeroInput) -> dict[str, Any]:
        """Name -> time derivative of each of :attr:`extra_states` at ``inp`` (its controls
        are the commands)."""
        if not self.extra_states:
            return {}
        inp = self.complete_input(inp)
        engine = self.propulsion
        out = dict(engine.state_derivatives(inp)) if isinstance(
            engine, StatefulPropulsion) and engine.state_variables else {}
        for a in self.actuators:
            rates = a.derivatives(inp.controls[a.control], inp.states)
            out.update({v.name: r for v, r in zip(a.states, rates, strict=True)})
        return out

    def actuated_controls(self, states: Mapping[str, Any]) -> dict[str, Any]:
        """Control name -> actuator position (what the loads see) from the states by name."""
        return {a.control: states[a.states[0].name] for a in self.actuators}

    def complete_input(self, inp: AeroInput) -> AeroInput:
        """Check the control names of ``inp`` and fill in default settings.

        Raises
        ------
        ModelError
            A control missing or unknown, or an unknown setting.
        """
        known = set(self.control_names)
        missing = [n for n in self.control_names if n not in inp.controls]
        unknown = sorted(set(inp.controls) - known)
        if missing or unknown:
            raise ModelError(
                f"controls of aircraft {self.name!r}: expected exactly "
                f"{list(self.control_names)}, got missing {missing} and unknown {unknown}"
            )
        unknown_settings = sorted(set(inp.settings) - set(self.setting_names))
        if unknown_settings:
            raise ModelError(
                f"settings of aircraft {self.name!r}: expected names among "
                f"{list(self.setting_names)}, got unknown {unknown_settings}"
            )
        settings = {**self.setting_defaults, **dict(inp.settings)}
        return replace(inp, settings=settings)

    def evaluate(self, inp: AeroInput) -> AeroOutput:
        """Aerodynamic forces and moments plus thrust at one instant.

        Calls the aerodynamic model with ``inp`` (settings not given take their
        defaults) and adds the propulsion model's force and moment to the output's
        ``thrust`` and ``thrust_moment`` (summed with any thrust the aerodynamic
        model returns itself).

        Parameters
        ----------
        inp : air data, body rates and all controls by name (see :class:`AeroInput`)

        Returns
        -------
        AeroOutput
            ``force`` in the frame named by ``force_frame``, ``moment`` about the
            c.m. in body axes, ``thrust``/``thrust_moment`` in body axes.

        Raises
        ------
        ModelError
            A control missing or unknown, or an unknown setting name.
        """
        inp = self.complete_input(inp)
        out = self.aero.evaluate(inp)
        if self.propulsion is None:
            return out
        force, moment = self.propulsion.thrust(inp)
        return replace(
            out,
            thrust=_add3(out.thrust, force),
            thrust_moment=_add3(out.thrust_moment, moment),
        )


_READERS = ("builtin_aircraft", "load_aircraft")
"""Names of :mod:`symfd.aircraft.fileformat` (which builds the classes above), on first use."""


def __getattr__(name: str) -> Any:
    """``load_aircraft`` and ``builtin_aircraft`` from the file reader, imported on first use."""
    if name in _READERS:
        import importlib

        return getattr(importlib.import_module("symfd.aircraft.fileformat"), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
