"""Pieces shared by the aircraft models: variables, parameters and validity checks."""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from typing import Any

import casadi as ca
import numpy as np

from symfd.aircraft import inertia_problem
from symfd.atmosphere import Atmosphere
from symfd.attitude import check_euler_rate_singularity
from symfd.compiled import BufferedFunction
from symfd.eom.rigid_body import inertia_matrix
from symfd.errors import AirDataError, ModelError
from symfd.model import Variable, VariableSet

MASS_PARAMETERS = (
    Variable("mass", "kg", "aircraft mass m"),
    Variable("Ixx", "kg*m^2", "moment of inertia about x_b", "body"),
    Variable("Iyy", "kg*m^2", "moment of inertia about y_b", "body"),
    Variable("Izz", "kg*m^2", "moment of inertia about z_b", "body"),
    Variable("Ixz", "kg*m^2", "product of inertia, integral of x z dm", "body"),
    Variable("Ixy", "kg*m^2", "product of inertia, integral of x y dm", "body"),
    Variable("Iyz", "kg*m^2", "product of inertia, integral of y z dm", "body"),
)
WIND_PARAMETERS = (
    Variable("wind_N", "m/s", "constant wind velocity, north component", "NED"),
    Variable("wind_E", "m/s", "constant wind velocity, east component", "NED"),
    Variable("wind_D", "m/s", "constant wind velocity, down component", "NED"),
)
ROUND_EARTH_PARAMETERS = (
    Variable("R_earth", "m", "Earth radius (altitude h = R - R_earth)"),
    Variable("mu", "m^3/s^2", "gravitational parameter G m_t"),
)
CG_PARAMETERS = (
    Variable("x_cg", "m", "c.g. position from the aerodynamic moment reference point, forward",
             "body"),
    Variable("y_cg", "m", "c.g. position from the aerodynamic moment reference point, right",
             "body"),
    Variable("z_cg", "m", "c.g. position from the aerodynamic moment reference point, down",
             "body"),
)
"""Runtime c.g. parameters of aircraft whose aerodynamic data have a moment reference point."""
RADIUS_STATE = Variable("R", "m", "distance of the c.m. from the Earth's centre")
RATE_STATES = (
    Variable("p", "rad/s", "roll rate, body x component of the inertial angular velocity",
             "body"),
    Variable("q", "rad/s", "pitch rate, body y component of the inertial angular velocity",
             "body"),
    Variable("r", "rad/s", "yaw rate, body z component of the inertial angular velocity",
             "body"),
)


def mass_parameter_values(aircraft: Any) -> list[float]:
    """Default values of :data:`MASS_PARAMETERS` from an aircraft."""
    return [aircraft.mass, aircraft.Ixx, aircraft.Iyy, aircraft.Izz, aircraft.Ixz,
            aircraft.Ixy, aircraft.Iyz]


def cg_parameters(aircraft: Any) -> tuple[tuple[Variable, ...], list[float]]:
    """The c.g. parameters and their defaults if the aircraft's aero model takes a c.g.

    An aero model with an attribute ``cg`` (its default c.g. position from its
    moment reference point, body axes [m]) gets :data:`CG_PARAMETERS`.
    """
    default = getattr(aircraft.aero, "cg", None)
    if default is None:
        return (), []
    return CG_PARAMETERS, [float(c) for c in default]


def cg_of(params: Mapping[str, Any], aircraft: Any) -> Any:
    """The c.g. position (x_cg, y_cg, z_cg) from the parameters, for an aircraft whose aero
    model takes a c.g. (:func:`cg_parameters`); the origin otherwise."""
    if getattr(aircraft.aero, "cg", None) is None:
        return (0.0, 0.0, 0.0)
    return tuple(params.get(v.name, 0.0) for v in CG_PARAMETERS)


def inertia_of(params: dict[str, Any]) -> Any:
    """The inertia tensor from the parameter symbols by name."""
    return inertia_matrix(params["Ixx"], params["Iyy"], params["Izz"], params["Ixz"],
                          params["Ixy"], params["Iyz"])


def control_inputs(aircraft: Any) -> tuple[Variable, ...]:
    """The aircraft's controls as model inputs, with unit and limits in the description."""
    out = []
    for c in aircraft.controls:
        out.append(Variable(c.name, c.unit, f"{c.description} [limits {c.min:g} to {c.max:g}]"))
    return tuple(out)


def mass_check(parameters: VariableSet, triangle: bool = True
               ) -> Callable[[np.ndarray, np.ndarray, np.ndarray], None]:
    """A numeric check: positive mass and a physical inertia tensor (``triangle``: see
    :func:`symfd.aircraft.inertia_problem`)."""
    idx = {n: parameters.index(n) for n in ("mass", "Ixx", "Iyy", "Izz", "Ixz", "Ixy", "Iyz")}
    accepted: set[bytes] = set()  # mass properties already found physical

    def check(x: np.ndarray, u: np.ndarray, p: np.ndarray) -> None:
        key = np.asarray([p[i] for i in idx.values()]).tobytes()
        if key in accepted:
            return
        mass = p[idx["mass"]]
        if not mass > 0:
            raise ModelError(f"parameter mass = {mass:g} kg: expected a positive mass")
        tensor = np.asarray(inertia_matrix(*(p[idx[n]] for n in
                                             ("Ixx", "Iyy", "Izz", "Ixz", "Ixy", "Iyz"))))
        problem = inertia_problem(tensor, triangle)
        if problem:
            raise ModelError(f"parameters Ixx..Iyz: {problem}")
        if len(accepted) < 64:
            accepted.add(key)

    return check


def air_check(fun: ca.Function, atmosphere: Atmosphere
              ) -> Callable[[np.ndarray, np.ndarray, np.ndarray], None]:
    """A numeric check: airspeed > 0 and altitude inside the atmosphere's range.

    ``fun(x, u, p) -> (airspeed, h)``, called through buffers (no DM conversion: the check
    runs before every numeric model call).
    """
    buffered = BufferedFunction(fun)

    def check(x: np.ndarray, u: np.ndarray, p: np.ndarray) -> None:
        speed, altitude = (float(v[0]) for v in buffered(x, u, p))
        if not speed > 0:
            raise AirDataError(f"airspeed is {speed:g} m/s: alpha and beta are undefined at "
                               "zero airspeed (expected an air-relative speed > 0)")
        atmosphere.check_altitude(altitude)

    return check


def own_state_check(states: VariableSet, aircraft: Any
                    ) -> Callable[[np.ndarray, np.ndarray, np.ndarray], None]:
    """A numeric check: the aircraft's own states (engines, actuators) inside their domain
    (:meth:`symfd.aircraft.Aircraft.check_states`)."""
    names = [v.name for v in aircraft.extra_states]
    index = [states.index(n) for n in names]

    def check(x: np.ndarray, u: np.ndarray, p: np.ndarray) -> None:
        flat = np.ravel(x)
        aircraft.check_states({n: float(flat[i]) for n, i in zip(names, index, strict=True)})

    return check


def euler_check(index: int) -> Callable[[np.ndarray, np.ndarray, np.ndarray], None]:
    """A numeric check: theta (state ``index``) away from the Euler-rate singularity."""

    def check(x: np.ndarray, u: np.ndarray, p: np.ndarray) -> None:
        check_euler_rate_singularity(x[index])

    return check


def stack_outputs(pairs: Sequence[tuple[Variable, Any]]) -> tuple[VariableSet, Any]:
    """The outputs' names and their SX column."""
    return VariableSet("output", tuple(v for v, _ in pairs)), ca.vertcat(
        *[ca.SX(e) for _, e in pairs])


def coefficient_outputs(coefficients: dict[str, Any]) -> list[tuple[Variable, Any]]:
    """The aerodynamic model's coefficients as outputs."""
    return [(Variable(name, "-", f"aerodynamic coefficient {name}"), value)
            for name, value in coefficients.items()]
