"""Propulsion models: thrust force and moment about the centre of mass.

A propulsion model is any object with a method
``thrust(inp: AeroInput) -> (force_body, moment_body)`` returning the
propulsive force [N] and its moment about the centre of mass [N m], both as
body-axis 3-vectors (see :mod:`symfd.aircraft.aero`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from symfd import backend as bk
from symfd.aircraft.aero import AeroInput
from symfd.backend import Scalar
from symfd.errors import AircraftError, ModelError

__all__ = ["ThrottleThrust"]

_UNIT_TOLERANCE = 1e-9


def _vector3(values: Sequence[float], name: str) -> tuple[float, float, float]:
    if len(values) != 3:
        raise AircraftError(f"{name}: expected 3 components, got {len(values)}: {values!r}")
    return (float(values[0]), float(values[1]), float(values[2]))


@dataclass(frozen=True)
class ThrottleThrust:
    """Thrust proportional to a throttle setting and a power of the density ratio.

    ``T = delta_T * T_max * (rho / rho_ref)^n`` (Stengel, FLIGHT, ``AeroModel.m``:
    ``Thrust = u(4) * StaticThrust * (airDens / 1.225)^0.7``), acting along the
    body-fixed unit vector ``direction`` through the point ``position``:

    ``F = T d``,  ``M = r x F``.

    Attributes
    ----------
    max_thrust : T_max, thrust at full throttle and reference density [N]
    density_exponent : n, exponent of the density ratio [-]
    reference_density : rho_ref, density at which T = delta_T T_max [kg/m^3]
    throttle : name of the control that is delta_T (a fraction, 0..1) [-]
    position : point of action relative to the c.m., body axes [m]
    direction : unit vector of the thrust line, body axes [-]
    """

    max_thrust: float
    density_exponent: float
    reference_density: float
    throttle: str
    position: tuple[float, float, float] = (0.0, 0.0, 0.0)
    direction: tuple[float, float, float] = (1.0, 0.0, 0.0)

    def __post_init__(self) -> None:
        position = _vector3(self.position, "position")
        direction = _vector3(self.direction, "direction")
        object.__setattr__(self, "position", position)
        object.__setattr__(self, "direction", direction)
        if not self.max_thrust > 0:
            raise AircraftError(
                f"max_thrust: expected a positive force [N], got {self.max_thrust!r}"
            )
        if not self.reference_density > 0:
            raise AircraftError(
                f"reference_density: expected a positive density [kg/m^3], "
                f"got {self.reference_density!r}"
            )
        if not math.isfinite(self.density_exponent):
            raise AircraftError(
                f"density_exponent: expected a finite number, got {self.density_exponent!r}"
            )
        norm = math.sqrt(sum(c * c for c in direction))
        if abs(norm - 1.0) > _UNIT_TOLERANCE:
            raise AircraftError(
                f"direction: expected a unit vector (norm 1), got {direction!r} of norm {norm!r}"
            )

    def thrust_magnitude(self, inp: AeroInput) -> Scalar:
        """Thrust T [N] at the throttle setting and air density of ``inp``."""
        try:
            delta_t = inp.controls[self.throttle]
        except KeyError:
            raise ModelError(
                f"throttle control {self.throttle!r} missing from the inputs; "
                f"got controls {sorted(inp.controls)}"
            ) from None
        ratio = inp.density / self.reference_density
        return delta_t * self.max_thrust * bk.power(ratio, self.density_exponent)

    def thrust(self, inp: AeroInput) -> tuple[Any, Any]:
        """Thrust force [N] and its moment about the c.m. [N m], body axes."""
        t = self.thrust_magnitude(inp)
        force = bk.vector(*(t * d for d in self.direction))
        moment = bk.cross(bk.vector(*self.position), force)
        return force, moment
