"""Electric engines of an imported JSBSim aircraft driving propellers.

Each gives the propeller (:mod:`symfd.jsbsim.piston`, whose
:class:`~symfd.jsbsim.piston.PropellerEngine` turns it, the propeller speed a state) a
shaft power at the throttle position ``T``:

- ``<electric_engine>`` (:class:`ElectricEngine`, ``FGElectric::Calculate``)::

      power [hp] = P_rated T / 745.7

  ``P_rated`` the ``<power>`` (default 745.7 W), at any speed. The engine has no speed
  of its own; the unit of the propeller-speed state is the speed at which the propeller
  would absorb the full power at rest at sea level, ``n = (P_rated / (C_P(0) rho_0
  D^5))^(1/3)`` (:attr:`ElectricEngine.max_rpm`), a scale only;
- ``<brushless_dc_motor>`` (:class:`BrushlessMotor`, ``FGBrushLessDCMotor::Calculate``,
  Drela's three-constant motor) at the propeller speed ``N`` [rev/min]::

      I = (V_max T - N / K_v) / R
      Q [ft lbf] = (I -+ I_0) / K_v 60 / (2 pi 1.3558)   (0 for |I| < I_0)
      power [ft lbf/s] = 2 pi max(N, 1e-4) Q / 60

  the unit of its state the no-load speed ``K_v V_max``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING

from symfd import backend as bk
from symfd.backend import Scalar
from symfd.errors import AircraftError, UnsupportedConstructError
from symfd.jsbsim.xmlsafe import Node

if TYPE_CHECKING:
    from symfd.jsbsim.piston import Propeller

__all__ = ["ELECTRIC_ASSUMPTION", "ELECTRIC_ENGINES", "HP_WATTS", "BrushlessMotor",
           "ElectricEngine", "electric_engine"]

HP_WATTS = 745.7
"""JSBSim's watts per horsepower (``FGElectric``'s ``hptowatts``)."""

_POWER_UNITS = {"WATTS": 1.0, "HP": 1.0 / 0.001341022}
"""``<power unit=...>`` -> watts (JSBSim's conversions to WATTS, ``FGXMLElement``)."""

_SEA_LEVEL_DENSITY = 0.0023768907688269184
"""Sea-level density [slug/ft^3] (1.225 kg/m^3), for the speed scale only."""

ELECTRIC_ASSUMPTION = (
    "electric engine(s) (FGElectric: shaft power = <power> x throttle at any propeller "
    "speed, the propeller-speed state's unit the speed absorbing the rated power at rest at "
    "sea level; FGBrushLessDCMotor: current (V_max throttle - RPM / Kv) / R, torque "
    "(current - I_0) / Kv, the state's unit the no-load speed), as in JSBSim")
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


_FT_LBF_NM = 1.3558
"""``FGBrushLessDCMotor``'s N m per ft lbf (its ``NMtoftpound``)."""

_MOTOR_CONSTANTS = {"maxvolts": "VOLTS", "velocityconstant": None, "coilresistance": "OHMS",
                    "noloadcurrent": "AMPERES"}
"""The mandatory ``<brushless_dc_motor>`` elements and their only unit (None: RPM/V)."""


@dataclass(frozen=True)
class BrushlessMotor:
    """One ``FGBrushLessDCMotor`` (module docstring).

    Attributes
    ----------
    name : the motor's name
    max_volts : voltage at full throttle [V]
    kv : speed constant [rev/min / V]
    resistance : coil resistance [ohm]
    no_load_current : current [A] below which the motor gives no torque
    gear_ratio : the propeller's gear ratio (the motor reads the propeller's speed)
    max_rpm : the engine speed [rev/min] that is the unit of the propeller-speed state
    """

    name: str
    max_volts: float
    kv: float
    resistance: float
    no_load_current: float
    gear_ratio: float
    max_rpm: float

    @classmethod
    def from_node(cls, spec: Node, propeller: Propeller) -> BrushlessMotor:
        """The motor of a ``<brushless_dc_motor>`` element driving ``propeller``.

        Raises
        ------
        UnsupportedConstructError
            An element ``FGBrushLessDCMotor`` does not read.
        AircraftError
            A missing constant (all four are mandatory, as in JSBSim), a unit other than
            its own, or a value <= 0 (no-load current < 0).
        """
        for child in spec.children:
            if child.tag not in _MOTOR_CONSTANTS:
                raise UnsupportedConstructError(f"<brushless_dc_motor> <{child.tag}>",
                                                child.where)
        values = {}
        for tag, unit in _MOTOR_CONSTANTS.items():
            node = spec.find(tag)
            if node is None:
                raise AircraftError(f"{spec.where}: <brushless_dc_motor>: expected <{tag}> "
                                    "(mandatory), got none")
            given = node.attrib.get("unit", unit or "").upper()
            if unit is not None and given != unit:
                raise AircraftError(f"{node.where}: <{tag} unit={given!r}>: expected "
                                    f"{unit!r}")
            values[tag] = node.number()
            if values[tag] < 0 or (values[tag] == 0 and tag != "noloadcurrent"):
                raise AircraftError(f"{node.where}: <{tag}>: expected a value > 0, got "
                                    f"{values[tag]!r}")
        return cls(name=spec.attrib.get("name", ""), max_volts=values["maxvolts"],
                   kv=values["velocityconstant"], resistance=values["coilresistance"],
                   no_load_current=values["noloadcurrent"], gear_ratio=propeller.gear_ratio,
                   max_rpm=values["velocityconstant"] * values["maxvolts"]
                   * propeller.gear_ratio)

    def power_hp(self, rpm: Scalar, throttle: Scalar, air: Mapping[str, Scalar],
                 mixture: float = 1.0) -> Scalar:
        """Shaft power [hp] at the engine speed ``rpm`` [rev/min] and ``throttle``
        (``air`` and ``mixture`` unused)."""
        speed = rpm / self.gear_ratio
        current = (self.max_volts * throttle - speed / self.kv) / self.resistance
        i0 = self.no_load_current
        active = bk.where(current >= i0, current - i0,
                          bk.where(current <= -i0, current + i0, 0.0))
        torque = active / self.kv * 60.0 / (2 * math.pi * _FT_LBF_NM)
        power = 2 * math.pi * bk.where(speed > 1e-4, speed, 1e-4) * torque / 60.0
        return power / 550.0


ELECTRIC_ENGINES = ("electric_engine", "brushless_dc_motor")
"""The element names of the electric engines."""


def electric_engine(spec: Node, propeller: Propeller) -> ElectricEngine | BrushlessMotor:
    """The electric engine of ``spec`` (a tag of :data:`ELECTRIC_ENGINES`) driving
    ``propeller``."""
    kind = ElectricEngine if spec.tag == "electric_engine" else BrushlessMotor
    return kind.from_node(spec, propeller)
