"""External loads on the aircraft: air data, aerodynamics, thrust and gravity.

The aircraft's model returns its aerodynamic force in the frame it names
(body, stability or aerodynamic axes); it is carried into body axes with the
frame tree's own transformations ``T_bS`` and ``T_ba`` (eq. 3.18-3.19).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from functools import lru_cache
from typing import Any

import casadi as ca

from symfd import airpath
from symfd import backend as bk
from symfd.aircraft.aero import AeroInput
from symfd.atmosphere import Atmosphere
from symfd.constants import STANDARD_GRAVITY  # noqa: E402  (g0, for load factors)
from symfd.frames import standard_frames
from symfd.model import Variable


@dataclass(frozen=True)
class AirState:
    """Air data at the c.m.: airspeed [m/s], alpha, beta [rad], mach [-], qbar [Pa],
    density [kg/m^3], speed of sound [m/s], altitude [m]."""

    airspeed: Any
    alpha: Any
    beta: Any
    mach: Any
    qbar: Any
    density: Any
    speed_of_sound: Any
    altitude: Any


def air_state(air_velocity_body: Any, altitude: Any, atmosphere: Atmosphere) -> AirState:
    """Air data from the air-relative body velocity [m/s] and geometric altitude [m]."""
    u, v, w = (air_velocity_body[i] for i in range(3))
    speed, alpha, beta = airpath.air_data(u, v, w)
    atm = atmosphere.properties(altitude)
    return AirState(speed, alpha, beta, speed / atm.speed_of_sound,
                    0.5 * atm.density * speed * speed, atm.density, atm.speed_of_sound, altitude)


@lru_cache(maxsize=1)
def _air_frame_functions() -> tuple[ca.Function, ca.Function]:
    tree = standard_frames()
    t_bs = tree.function("T_bS", {"T_bS": tree.transform("b", "S")}, ["alpha"])
    t_ba = tree.function("T_ba", {"T_ba": tree.transform("b", "a")}, ["alpha", "beta"])
    return t_bs, t_ba


def force_to_body(force: Any, frame: str, alpha: Any, beta: Any) -> Any:
    """Body-axis components of a force given in body, stability or aerodynamic axes."""
    force = ca.SX(bk.as_vector3(force) if not bk.is_casadi(force) else force)
    if frame == "body":
        return force
    t_bs, t_ba = _air_frame_functions()
    if frame == "stability":
        return t_bs(alpha) @ force
    if frame == "aero":
        return t_ba(alpha, beta) @ force
    raise ValueError(f"unknown force frame {frame!r}: expected body, stability or aero")


@dataclass(frozen=True)
class BodyLoads:
    """Loads in body axes: aerodynamic force, thrust [N], total moment about the c.m. [N m],
    and the model's coefficients by name."""

    aero_force: Any
    thrust: Any
    moment: Any
    coefficients: dict[str, Any]

    @property
    def contact_force(self) -> Any:
        """All non-gravitational forces [N]: what accelerometers measure times mass."""
        return self.aero_force + self.thrust


def body_loads(aircraft: Any, air: AirState, omega: Any, controls: Mapping[str, Any],
               settings: Mapping[str, float], cg: Any = (0.0, 0.0, 0.0),
               states: Mapping[str, Any] | None = None,
               attitude: tuple[Any, Any, Any] | None = None) -> BodyLoads:
    """Evaluate the aircraft's aerodynamic and propulsion models at one instant.

    ``omega`` = [p, q, r] body rates relative to inertial space [rad/s];
    ``controls`` name -> input symbol; ``settings`` the configuration; ``cg`` the
    c.g. position from the aerodynamic moment reference point, body axes [m];
    ``states`` the aircraft's own states (engine, actuators) by name; ``attitude`` the
    Euler angles relative to the local NED frame (:attr:`AeroInput.attitude`).
    """
    inp = AeroInput(airspeed=air.airspeed, alpha=air.alpha, beta=air.beta, p=omega[0],
                    q=omega[1], r=omega[2], mach=air.mach, density=air.density,
                    speed_of_sound=air.speed_of_sound, qbar=air.qbar, altitude=air.altitude,
                    controls=controls, settings=settings, cg=cg, states=states or {},
                    attitude=attitude)
    out = aircraft.evaluate(inp)
    aero = force_to_body(out.force, out.force_frame, air.alpha, air.beta)
    thrust = _vec(out.thrust)
    moment = _vec(out.moment) + _vec(out.thrust_moment)
    return BodyLoads(aero, thrust, moment, dict(out.coefficients))


def _vec(v: Any) -> Any:
    if isinstance(v, (tuple, list)):
        return ca.vertcat(*[ca.SX(c) for c in v])
    return ca.SX(bk.as_vector3(v) if not bk.is_casadi(v) else v)


AIR_DATA_OUTPUTS = (
    Variable("airspeed", "m/s", "true airspeed V"),
    Variable("alpha", "rad", "angle of attack, atan(w_a/u_a)", "body"),
    Variable("beta", "rad", "sideslip angle, asin(v_a/V)", "body"),
    Variable("mach", "-", "Mach number V/a"),
    Variable("qbar", "Pa", "dynamic pressure rho V^2/2"),
    Variable("h", "m", "geometric altitude"),
    Variable("rho", "kg/m^3", "air density"),
    Variable("sound_speed", "m/s", "speed of sound"),
)
LOAD_FACTOR_OUTPUTS = (
    Variable("n_x", "-", "load factor along x_b (specific force / g0)", "body"),
    Variable("n_y", "-", "load factor along y_b (specific force / g0)", "body"),
    Variable("n_z", "-", "load factor along z_b (specific force / g0; -1 in level flight)",
             "body"),
    Variable("load_factor", "-", "magnitude of the specific force / g0"),
)


def air_data_outputs(air: AirState) -> list[tuple[Variable, Any]]:
    """The air-data outputs every aircraft model has."""
    values = (air.airspeed, air.alpha, air.beta, air.mach, air.qbar, air.altitude, air.density,
              air.speed_of_sound)
    return list(zip(AIR_DATA_OUTPUTS, values, strict=True))


def load_factor_outputs(contact_force_body: Any, mass: Any) -> list[tuple[Variable, Any]]:
    """Load factors: body components of the non-gravitational specific force over g0.

    In steady level flight n_z = -1 (the specific force points up, -z_b).
    """
    n = contact_force_body / (mass * STANDARD_GRAVITY)
    return list(zip(LOAD_FACTOR_OUTPUTS, (n[0], n[1], n[2], ca.norm_2(n)), strict=True))
