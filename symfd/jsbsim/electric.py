"""Electric engines of an imported JSBSim aircraft (``FGElectric``) driving propellers.

An ``<electric_engine>`` gives the propeller (:mod:`symfd.jsbsim.piston`, whose
:class:`~symfd.jsbsim.piston.PropellerEngine` turns it, the propeller speed a state) the
shaft power of ``FGElectric::Calculate``::

    power [hp] = P_rated T / 745.7

``P_rated`` the ``<power>`` (default 745.7 W), ``T`` the throttle position, at any
speed. The engine has no speed of its own; the unit of the propeller-speed state is
the speed at which the propeller would absorb the full power at rest at sea level,
``n = (P_rated / (C_P(0) rho_0 D^5))^(1/3)`` (:attr:`ElectricEngine.max_rpm`), a scale
only: the trim finds the actual steady speed.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING

from symfd.backend import Scalar
from symfd.errors import AircraftError, UnsupportedConstructError
from symfd.jsbsim.xmlsafe import Node

if TYPE_CHECKING:
    from symfd.jsbsim.piston import Propeller

__all__ = ["ELECTRIC_ASSUMPTION", "HP_WATTS", "ElectricEngine"]

HP_WATTS = 745.7
"""JSBSim's watts per horsepower (``FGElectric``'s ``hptowatts``)."""

_POWER_UNITS = {"WATTS": 1.0, "HP": 1.0 / 0.001341022}
"""``<power unit=...>`` -> watts (JSBSim's conversions to WATTS, ``FGXMLElement``)."""

_SEA_LEVEL_DENSITY = 0.0023768907688269184
"""Sea-level density [slug/ft^3] (1.225 kg/m^3), for the speed scale only."""

ELECTRIC_ASSUMPTION = (
    "electric engine(s) (FGElectric): shaft power = <power> x throttle at any propeller "
    "speed, as in JSBSim (no motor model); the propeller-speed state's unit is the speed "
    "absorbing the rated power at rest at sea level")
"""The recorded assumption of electric engines."""


@dataclass(frozen=True)
class ElectricEngine:
    """One ``FGElectric`` (module docstring).

    Attributes
    ----------
    name : the engine's name
    power_watts : rated power [W]
    max_rpm : the engine speed [rev/min] that is the unit of the propeller-speed state
    """

    name: str
    power_watts: float
    max_rpm: float

    @classmethod
    def from_node(cls, spec: Node, propeller: Propeller) -> ElectricEngine:
        """The engine of an ``<electric_engine>`` element driving ``propeller``.

        Raises
        ------
        UnsupportedConstructError
            An element other than ``<power>``.
        AircraftError
            A power unit JSBSim does not convert to watts, a power <= 0, or a propeller
            absorbing no power at rest (C_P(0) <= 0).
        """
        for child in spec.children:
            if child.tag != "power":
                raise UnsupportedConstructError(f"<electric_engine> <{child.tag}>",
                                                child.where)
        node = spec.find("power")
        watts = HP_WATTS
        if node is not None:
            unit = node.attrib.get("unit", "WATTS").upper()
            if unit not in _POWER_UNITS:
                raise AircraftError(f"{node.where}: <power unit={unit!r}>: expected one of "
                                    f"{sorted(_POWER_UNITS)}")
            watts = node.number() * _POWER_UNITS[unit]
        if watts <= 0:
            raise AircraftError(f"{spec.where}: <electric_engine> <power>: expected a power "
                                f"> 0, got {watts!r} W")
        cp = float(propeller.power_table(0.0, propeller.pitch)) * propeller.cp_factor
        if cp <= 0:
            raise AircraftError(f"{spec.where}: <electric_engine> driving propeller "
                                f"{propeller.name!r}: expected C_P(J=0) > 0, got {cp!r}")
        power_ftlbs = watts / HP_WATTS * 550.0
        rps = (power_ftlbs / (cp * _SEA_LEVEL_DENSITY * propeller.diameter**5)) ** (1 / 3)
        return cls(name=spec.attrib.get("name", ""), power_watts=watts,
                   max_rpm=rps * 60.0 * propeller.gear_ratio)

    def power_hp(self, rpm: Scalar, throttle: Scalar, air: Mapping[str, Scalar],
                 mixture: float = 1.0) -> Scalar:
        """Shaft power [hp] at ``throttle`` (``rpm``, ``air`` and ``mixture`` unused)."""
        return self.power_watts * throttle / HP_WATTS
