"""Turbine engines of an imported JSBSim aircraft at steady state (``FGTurbine::Trim``).

Each ``<engine>`` whose file is a ``<turbine_engine>`` gives, with the throttle ``T``
(one control for all engines, ``fcs/throttle-pos-norm``, or the position the imported
flight-control chain writes, :mod:`symfd.jsbsim.engine_inputs`; ``T_d = min(T, 1)``)::

    idle = F_mil * IdleThrust(mach, h_rho)
    thrust = (idle + (F_mil - idle) * MilThrust(mach, h_rho) * T_d^2) * (1 - bleed)

and with an afterburner (:class:`Augmentation`) the augmented thrust
``F_max * AugThrust(mach, h_rho)`` above ``T = 0.99`` (``augmethod`` 1) or blended in
by ``T - 1`` for ``T`` in [1, 2] (``augmethod`` 2; the throttle then ranges to 2, as
JSBSim's ``fcs/throttle-pos-norm`` does); ``augmethod`` 0 (lit by a property) is held
off.

which is JSBSim's engine at N2 = idle + T (max - idle), the steady state of its
spool dynamics (no spool lag: the power is at its target, as in JSBSim's trim).
The aerodynamics and the flight-control chain may read, per engine ``i``
(``propulsion/engine[i]/...``, ``propulsion/engine/...`` for engine 0), the steady
spool speeds ``n1`` and ``n2`` [%] (``idlen1 + T_d (maxn1 - idlen1)``, ``FGTurbine::Run``'s
targets, defaults 30, 100, 60, 100), ``thrust-lbs`` (the thrust above) and
``reverser-angle-rad``, 0: ``FGThruster`` sets it only when the property is written
(:func:`reverser_writers` finds a chain writing it, which the importer refuses).
``h_rho``, the density altitude, is the geometric altitude (standard day, the US
Standard Atmosphere of symfd's models). A ``direct`` thruster applies the thrust
along its ``<orient>`` (pitch up, yaw right: ``[cos p cos y, cos p sin y, -sin p]``
in body axes) at its ``<location>``; the moment about the c.g. is ``r x F``.
"""

from __future__ import annotations

import math
import re
from collections.abc import Iterable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from symfd import backend as bk
from symfd.aircraft.aero import AeroInput
from symfd.backend import Scalar
from symfd.jsbsim.aero import FT, LBF, air_properties
from symfd.jsbsim.functions import UnsupportedConstructError, evaluate, properties_read
from symfd.jsbsim.xmlsafe import Node

if TYPE_CHECKING:
    from symfd.jsbsim.engine_inputs import EngineInputs
    from symfd.jsbsim.fcs import FlightControl

__all__ = ["ENGINE_PROPERTIES", "THROTTLE", "Augmentation", "Turbine", "TurbinePropulsion",
           "engine_property_names", "reads_engine_properties", "reverser_writers"]

THROTTLE = "throttle"
"""Name of the common throttle control [-], 0 idle to 1 military."""

ENGINE_PROPERTIES = ("n1", "n2", "thrust-lbs", "reverser-angle-rad")
"""The properties of each turbine (``propulsion/engine[i]/<name>``) at steady state."""


def engine_property_names(index: int) -> tuple[str, ...]:
    """The property prefixes of engine ``index`` (engine 0 also without the index)."""
    base = f"propulsion/engine[{index}]"
    return (base, "propulsion/engine") if index == 0 else (base,)


def reads_engine_properties(axes: Iterable[Any], definitions: Iterable[Node],
                            chain: FlightControl | None) -> bool:
    """Whether the aerodynamic axes (:class:`~symfd.jsbsim.aero.AxisFunctions`), the named
    functions or the flight-control chain name an engine property (``propulsion/engine``):
    only then do the turbines give the aerodynamics their :data:`ENGINE_PROPERTIES` (which
    would otherwise add a copy of the thrust to every evaluation)."""
    nodes = [*(f for a in axes for f in (*a.functions, *a.at_cg)), *definitions]
    names = {p for n in nodes for p, _ in properties_read(n)}
    if chain is not None:
        names |= chain.properties_read()
    return any(n.startswith("propulsion/engine") for n in names)


def reverser_writers(writers: Iterable[str]) -> list[str]:
    """The thrust-reverser angles (``propulsion/engine[i]/reverser-angle-rad``) among the
    property names ``writers`` (those a flight-control chain writes)."""
    return sorted(n for n in writers
                  if re.fullmatch(r"propulsion/engine(\[\d+\])?/reverser-angle-rad", n))


@dataclass(frozen=True)
class Turbine:
    """One turbine engine with its direct thruster.

    Attributes
    ----------
    name : engine name (its file)
    mil_thrust : static military thrust [lbf]
    bleed : bleed demand fraction [-]
    idle, military : the ``IdleThrust`` and ``MilThrust`` function nodes
    position : thruster location from the aerodynamic reference point, body axes [m]
    direction : unit thrust direction, body axes
    augmentation : the afterburner, or None
    n1, n2 : (idle, max) spool speeds [%] (``idlen1``, ``maxn1``, ``idlen2``, ``maxn2``)
    """

    name: str
    mil_thrust: float
    bleed: float
    idle: Node
    military: Node
    position: tuple[float, float, float]
    direction: tuple[float, float, float]
    augmentation: Augmentation | None = None
    n1: tuple[float, float] = (30.0, 100.0)
    n2: tuple[float, float] = (60.0, 100.0)

    def spools(self, throttle: Scalar) -> tuple[Scalar, Scalar]:
        """Steady-state N1 and N2 [%] at ``throttle`` (its dry part, at most 1)."""
        dry = bk.where(throttle > 1.0, 1.0, throttle)
        return (self.n1[0] + dry * (self.n1[1] - self.n1[0]),
                self.n2[0] + dry * (self.n2[1] - self.n2[0]))

    def thrust_lbf(self, props: dict[str, Scalar], throttle: Scalar) -> Scalar:
        """Steady-state thrust [lbf] at the properties ``props`` and ``throttle``
        (``FGTurbine::Trim``; a throttle above 1 is the afterburner command)."""
        def resolve(name: str, node: Node) -> Scalar:
            if name not in props:
                raise UnsupportedConstructError(f"property {name!r}", node.where)
            return props[name]

        dry_throttle = bk.where(throttle > 1.0, 1.0, throttle)
        idle = self.mil_thrust * evaluate(self.idle, resolve)
        military = (self.mil_thrust - idle) * evaluate(self.military, resolve)
        dry = (idle + military * dry_throttle * dry_throttle) * (1.0 - self.bleed)
        aug = self.augmentation
        if aug is None or aug.method == 0:
            return dry
        full = aug.max_thrust * evaluate(aug.lookup, resolve)
        if aug.method == 1:
            n2 = aug.idle_n2 + dry_throttle * (aug.max_n2 - aug.idle_n2)
            return bk.where(dry_throttle > 0.99, bk.where(n2 > 97.0, full, dry), dry)
        command = bk.where(throttle > 2.0, 1.0, bk.where(throttle > 1.0, throttle - 1.0, 0.0))
        return dry + (full - dry) * command


@dataclass(frozen=True)
class Augmentation:
    """The afterburner of a turbine (``<augmented>1``) at steady state (``FGTurbine::Trim``).

    ``method`` (``<augmethod>``): 0, lit by the property
    ``propulsion/engine[i]/augmentation``, held off here; 1, lit at throttle > 0.99 (and
    N2 > 97 %), thrust ``max_thrust * AugThrust``; 2, a throttle ``1 + c`` (c in [0, 1])
    blends the military thrust towards ``max_thrust * AugThrust`` by ``c``.
    """

    method: int
    max_thrust: float
    lookup: Node
    idle_n2: float
    max_n2: float


def thruster_direction(pitch: float, yaw: float) -> tuple[float, float, float]:
    """Body-axis direction of a thruster oriented ``pitch`` up and ``yaw`` right [rad]."""
    return (math.cos(pitch) * math.cos(yaw), math.cos(pitch) * math.sin(yaw), -math.sin(pitch))


class TurbinePropulsion:
    """The turbines of an aircraft, one throttle (see the module docstring)."""

    throttle = THROTTLE

    def __init__(self, engines: tuple[Turbine, ...], b_ft: float, cbar_ft: float) -> None:
        self.engines = engines
        self.b_ft, self.cbar_ft = b_ft, cbar_ft
        self.inputs: EngineInputs | None = None
        """The engine inputs the flight-control chain writes
        (:mod:`symfd.jsbsim.engine_inputs`), or None: the :data:`THROTTLE` control."""

    @property
    def throttle_max(self) -> float:
        """The throttle's upper limit: 2 with an afterburner of method 2 (1 + command),
        else 1."""
        return 2.0 if any(e.augmentation is not None and e.augmentation.method == 2
                          for e in self.engines) else 1.0

    def air(self, inp: AeroInput) -> dict[str, Scalar]:
        """The properties the engine tables read (JSBSim units)."""
        props = air_properties(inp, self.b_ft, self.cbar_ft)
        props["atmosphere/density-altitude"] = inp.altitude / FT
        return props

    def _throttles(self, inp: AeroInput, props: dict[str, Scalar]) -> list[Scalar]:
        """Each engine's throttle position: the chain's, else the :data:`THROTTLE` control."""
        written = self.inputs(inp, props) if self.inputs is not None else [{} for _ in
                                                                            self.engines]
        return [w["throttle"] if "throttle" in w else inp.controls[THROTTLE] for w in written]

    def thrusts_lbf(self, inp: AeroInput, overrides: dict[str, Scalar] | None = None
                    ) -> list[Scalar]:
        """Each engine's thrust [lbf]; ``overrides`` replaces property values."""
        props = self._props(inp, overrides)
        return [e.thrust_lbf(props, t) for e, t in zip(
            self.engines, self._throttles(inp, props), strict=True)]

    def properties(self, inp: AeroInput, overrides: dict[str, Scalar] | None = None
                   ) -> dict[str, Scalar]:
        """The engine properties the aerodynamics and the chain may read
        (:data:`ENGINE_PROPERTIES`, JSBSim names and units; module docstring)."""
        props = self._props(inp, overrides)
        out: dict[str, Scalar] = {}
        for i, (e, t) in enumerate(zip(self.engines, self._throttles(inp, props), strict=True)):
            n1, n2 = e.spools(t)
            values = dict(zip(ENGINE_PROPERTIES, (n1, n2, e.thrust_lbf(props, t), 0.0),
                              strict=True))
            for base in engine_property_names(i):
                out.update({f"{base}/{k}": v for k, v in values.items()})
        return out

    def _props(self, inp: AeroInput, overrides: dict[str, Scalar] | None) -> dict[str, Scalar]:
        """The properties the engine functions read: the air data, ``overrides``, and the
        chain's and declared properties they name (:meth:`EngineInputs.engine_properties`)."""
        props = {**self.air(inp), **(overrides or {})}
        if self.inputs is not None:
            props.update(self.inputs.engine_properties(inp, props))
        return props

    def thrust(self, inp: AeroInput, overrides: dict[str, Scalar] | None = None
               ) -> tuple[Any, Any]:
        """Body-axis thrust [N] and its moment about the c.g. [N m]."""
        force: Any = bk.vector(0.0, 0.0, 0.0)
        moment: Any = bk.vector(0.0, 0.0, 0.0)
        cg = bk.vector(*(inp.cg[i] for i in range(3)))
        for engine, t in zip(self.engines, self.thrusts_lbf(inp, overrides), strict=True):
            f = bk.vector(*(LBF * t * d for d in engine.direction))
            force = force + f
            moment = moment + bk.cross(bk.vector(*engine.position) - cg, f)
        return force, moment
