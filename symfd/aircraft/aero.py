"""The interface between aerodynamic/propulsion models and the equations of motion.

An aerodynamic model is any object with a method
``evaluate(inp: AeroInput) -> AeroOutput``. The equations of motion build an
:class:`AeroInput` from the state (air-relative velocity, rates, atmosphere)
and the inputs, call the model once, and transform the returned force from the
frame it names into body axes. Models are written with :mod:`symfd.backend`
functions so that the same code runs on CasADi symbols and on numbers.

Sign conventions (body axes: x forward, y right, z down):

- ``force_frame="body"``: ``force = [X, Y, Z]`` body-axis components [N].
- ``force_frame="stability"``: ``force = [-D, Y, -L]`` in the stability frame
  F_S (x along the projection of the air-relative velocity on the plane of
  symmetry) [N].
- ``force_frame="aero"``: ``force = [-D, C, -L]`` in the aerodynamic frame
  F_a (x along the air-relative velocity, eq. 4.5), C the side force [N].
- ``moment = [L, M, N]``: rolling, pitching, yawing moment about the centre of
  mass, body axes [N m].
- ``thrust`` and ``thrust_moment``: propulsive force [N] and moment [N m] about
  the centre of mass in body axes.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any, Literal, Protocol

from symfd.backend import Scalar

ForceFrame = Literal["body", "stability", "aero"]


@dataclass(frozen=True)
class AeroInput:
    """What an aerodynamic model sees at one instant.

    Attributes
    ----------
    airspeed : air-relative speed V [m/s]
    alpha : angle of attack, atan(w_a/u_a) [rad]
    beta : sideslip angle, asin(v_a/V) [rad]
    p, q, r : body-axis angular rates relative to inertial space [rad/s]
    mach : Mach number V/a [-]
    density : air density rho [kg/m^3]
    speed_of_sound : a [m/s]
    qbar : dynamic pressure rho V^2 / 2 [Pa]
    altitude : geometric altitude h [m]
    controls : control name -> deflection or setting, in the control's unit
    settings : configuration setting name -> value (e.g. gear down = 1.0)
    cg : c.g. position relative to the moment reference point of the aerodynamic
        data, body axes [m] (models whose data are about the c.g. ignore it)
    states : the aircraft's own states (engine, actuators) by name, in their units
    attitude : ``(phi, theta, psi)``, the 3-2-1 Euler angles of the body relative to the
        local NED frame [rad] (every 6-DOF model form gives them), or None where no
        attitude is known (point-mass models); few models read it (water contact,
        empirical roll terms of imported data)
    """

    airspeed: Scalar
    alpha: Scalar
    beta: Scalar
    p: Scalar
    q: Scalar
    r: Scalar
    mach: Scalar
    density: Scalar
    speed_of_sound: Scalar
    qbar: Scalar
    altitude: Scalar
    controls: Mapping[str, Scalar]
    settings: Mapping[str, Any] = field(default_factory=dict)
    cg: Any = (0.0, 0.0, 0.0)
    states: Mapping[str, Scalar] = field(default_factory=dict)
    attitude: tuple[Scalar, Scalar, Scalar] | None = None


@dataclass(frozen=True)
class AeroOutput:
    """Forces and moments returned by an aerodynamic/propulsion model.

    See the module docstring for the frames and signs. ``coefficients`` is an
    optional name -> value map (C_L, C_D, C_m, ...) for reports and tests.
    """

    force: Any
    moment: Any
    force_frame: ForceFrame = "body"
    thrust: Any = (0.0, 0.0, 0.0)
    thrust_moment: Any = (0.0, 0.0, 0.0)
    coefficients: Mapping[str, Scalar] = field(default_factory=dict)


class AeroModel(Protocol):
    """Anything that maps an :class:`AeroInput` to an :class:`AeroOutput`."""

    def evaluate(self, inp: AeroInput) -> AeroOutput:  # pragma: no cover - protocol
        ...
