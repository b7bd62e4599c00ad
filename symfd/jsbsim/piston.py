"""Piston engines and turboprops driving propellers of an imported JSBSim aircraft
(``FGPiston``, ``FGTurboProp``, ``FGPropeller``), with the propeller speed as a state.

Each ``<engine>`` whose file is a ``<piston_engine>`` (or ``<turboprop_engine>``,
:class:`TurbopropEngine`, or an electric engine, :mod:`symfd.jsbsim.electric`) with a
``<propeller>`` thruster is one
:class:`PropellerEngine`. Its state is the propeller's rotational speed ``Omega`` over
its rated speed ``Omega_r`` (the engine's ``maxrpm``, a turboprop's last power-table
RPM, through the gear; ``propeller_speed_<i>`` [-], of order 1 like the other states,
so that eigenvectors compare it with the motion), driven as in
``FGPropeller::Calculate``::

    dOmega/dt = (P_engine - P_propeller) / (I_xx Omega)

with ``I_xx`` the propeller's ``<ixx>`` (engine and gearbox inertia are not in
JSBSim's model either); trim puts it at steady state, where the engine's shaft power
equals the power the propeller absorbs: JSBSim's own steady RPM.

**Engine power** (``FGPiston::Calculate`` at steady state, throttle ``T``, engine
speed ``N = gear ratio x propeller RPM``, mean piston speed ``S = N stroke / 360``)::

    manifold pressure  MAP = p_ram Ze / (Ze + Z_airbox + (1 - T)^2 Z_throttle),  Ze = S_peak / S
    air flow           m_air = V_d N / 120 eta_v ve(p/MAP) MAP / (R_air T_amb)
    fuel/air           f = 1.3 mixture 101325 / p / 14.7
    power [hp]         (3600 * 2.2046 f m_air / ISFC) ME(f) - P_friction
                       + ((MAP - p) eta_v - FMEP(S)) V_d N / (cycles 22371)

with the file's constants and JSBSim's defaults (``Z_airbox``, ``Z_throttle`` and
the ISFC derived as in the ``FGPiston`` constructor, ``ME`` the ``MIXTURE`` table
or JSBSim's default one), ``p_ram = p + ram_air_factor (p_t - p)``, ``p_t`` the
pitot total pressure. The mixture is 1 (JSBSim's ``propulsion/set-running``), or
the aircraft's automatic mixture control (an ``<fcs_function>`` of the air
data writing ``fcs/mixture-cmd-norm``); with the flight-control chain imported, the
throttle, mixture and governor setting it writes (:mod:`symfd.jsbsim.engine_inputs`);
both magnetos are on; the manifold
pressure has no lag (steady state); the engine is running whatever the RPM (JSBSim
stops it below 0.8 idle RPM).

**Propeller**: with ``n`` [rev/s], ``J = V_x / (n D)``, ``V_x`` the
air velocity along the thruster axis at the c.g. (the rotation-induced velocity at
the propeller, ``omega x r``, is neglected), ``M_tip = sqrt((pi n D)^2 + V_x^2) / a``::

    thrust   T = C_T(J) k_T C_T,Mach(M_tip) rho n^2 D^4
    power    P = C_P(J) k_P C_P,Mach(M_tip) rho n^3 D^5

The airframe gets the thrust along the thruster axis at its location shifted by
JSBSim's P-factor, the reaction torque ``-sense P / Omega`` about the thruster axis
and JSBSim's gyroscopic moment ``omega x H``, ``H = I_xx Omega sense s`` along the
axis (``s = -1`` for ``<propeller version>`` above 1, else +1, as in JSBSim).
A variable-pitch propeller in constant-speed mode reads C_T and C_P over J and the
blade angle, its second state (``propeller_pitch_<i>`` [rad]); the governor moves it
at ``(RPM - RPM_req)`` deg/s, ``RPM_req = minrpm + advance (maxrpm - minrpm)``, JSBSim's
``fcs/advance-cmd-norm`` ``advance = 1 - c`` with the control ``c`` :data:`RPM_REDUCTION`
(held at 0 in trim: governed at ``maxrpm``; JSBSim's default advance 0 would govern at
``minrpm``, too slow to cruise for most of the shipped aircraft), the blade angle held in
``[minpitch, maxpitch]`` (:class:`Governor`).
The propeller's induced velocity and thrust coefficient are properties the
aerodynamics may read (``propulsion/engine[i]/prop-induced-velocity_fps``,
``.../thrust-coefficient``; ``propulsion/engine/...`` is engine 0).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from symfd import backend as bk
from symfd.aircraft.aero import AeroInput
from symfd.atmosphere import GAMMA, R_AIR
from symfd.backend import Scalar
from symfd.errors import AircraftError, ModelError, UnsupportedConstructError
from symfd.jsbsim.aero import FT, KT, LBF, PSF, SLUG
from symfd.jsbsim.electric import ELECTRIC_ENGINES, BrushlessMotor, ElectricEngine, electric_engine
from symfd.jsbsim.functions import _grid_1d, _grid_2d, evaluate, interp1, properties_read
from symfd.jsbsim.xmlsafe import Node
from symfd.model import Variable

if TYPE_CHECKING:
    from symfd.aircraft import Control
    from symfd.jsbsim.engine_inputs import EngineInputs

__all__ = ["RPM_REDUCTION", "Governor", "PistonEngine", "PistonPropulsion", "Propeller",
           "PropellerEngine", "PropellerTable", "TurbopropEngine", "governor_control",
           "propeller_engine"]

HP_FTLBS = 550.0
"""JSBSim's hp -> ft lbf/s."""
INHG_PA = 3386.38
"""JSBSim's inHg -> Pa."""
PSF_PA = 47.88
"""JSBSim's psf -> Pa (``psftopa``: the piston model's own, rounded, constant)."""
IN3_M3 = (FT / 12.0) ** 3
"""1 in^3 [m^3]."""
R_PISTON = 287.3
"""``FGPiston``'s gas constant of air [J/(kg K)]."""
STANDARD_PRESSURE = 101320.73
"""``FGPiston``'s standard pressure [Pa]."""

MIXTURE = "fcs/mixture-pos-norm"
"""The mixture property [-] (1.3 x mixture is the sea-level equivalence ratio)."""

SEA_LEVEL_DENSITY = 1.225
"""Standard sea-level density [kg/m^3] of the equivalent airspeed ``velocities/ve-kts``."""

_DEFAULT_MIXTURE = (
    [0.05, 0.05137, 0.05179, 0.0543, 0.05842, 0.06312, 0.06942, 0.07786, 0.08845, 0.0927,
     0.1012, 0.11455, 0.12158, 0.12435, 0.125],
    [0.0, 0.00862, 0.21552, 0.48276, 0.7069, 0.83621, 0.93103, 1.0, 1.0, 0.98276, 0.93103,
     0.72414, 0.4569, 0.23276, 0.0])
"""``FGPiston``'s default mixture efficiency against the fuel/air mass ratio."""

_CONVERSIONS = {
    "IN3": {"IN3": 1.0, "CC": 1.0 / 16.387064, "M3": 1.0 / IN3_M3},
    "HP": {"HP": 1.0, "WATTS": 1.0 / 745.7, "W": 1.0 / 745.7, "KW": 1000.0 / 745.7},
    "IN": {"IN": 1.0, "FT": 12.0, "M": 1.0 / 0.0254, "CM": 1.0 / 2.54, "MM": 1.0 / 25.4},
    "FT": {"FT": 1.0, "IN": 1.0 / 12.0, "M": 1.0 / FT},
    "INHG": {"INHG": 1.0, "PA": 1.0 / INHG_PA, "PSI": 6894.757 / INHG_PA},
    "PA": {"PA": 1.0, "INHG": INHG_PA, "PSI": 6894.757, "PSF": PSF_PA},
    "LBS/HP*HR": {"LBS/HP*HR": 1.0},
    "SLUG*FT2": {"SLUG*FT2": 1.0, "KG*M2": 1.0 / (SLUG * FT**2)},
}
"""Target unit -> (unit attribute -> factor), for the elements these models read."""

_PISTON_KEYS = {"minmp": "INHG", "maxmp": "INHG", "displacement": "IN3", "maxhp": "HP",
                "static-friction": "HP", "sparkfaildrop": "", "cycles": "", "idlerpm": "",
                "maxrpm": "", "maxthrottle": "", "minthrottle": "", "bsfc": "LBS/HP*HR",
                "volumetric-efficiency": "", "compression-ratio": "", "bore": "IN",
                "stroke": "IN", "cylinders": "", "cylinder-head-mass": None,
                "air-intake-impedance-factor": "", "ram-air-factor": "", "cooling-factor": "",
                "starter-rpm": "", "starter-torque": None, "dynamic-fmep": "PA",
                "static-fmep": "PA", "peak-piston-speed": "", "man-press-lag": "",
                "table": None, "oil-pressure-relief-valve-psi": None,
                "design-oil-temp-degK": None, "oil-pressure-rpm-max": None,
                "oil-viscosity-index": None}
"""The ``<piston_engine>`` elements read (unit to convert to), or ignored (None: they
do not change the steady power)."""


def _number(spec: Node, tag: str, default: float) -> float:
    """An element's value in the unit ``_PISTON_KEYS``/the caller expects (or ``default``)."""
    node = spec.find(tag)
    if node is None:
        return default
    return node.number() * _factor(node, _PISTON_KEYS.get(tag) or "")


def _factor(node: Node, target: str) -> float:
    if not target:
        return 1.0
    unit = node.attrib.get("unit", target).upper()
    factors = _CONVERSIONS[target]
    if unit not in factors:
        raise AircraftError(f"{node.where}: <{node.tag} unit={unit!r}>: expected one of "
                            f"{sorted(factors)}")
    return factors[unit]


def _internal_1d(node: Node) -> tuple[list[float], list[float]]:
    """The ``(breakpoints, values)`` of an internal 1-D ``<table>``."""
    data = node.find("tableData")
    if data is None:
        raise AircraftError(f"{node.where}: <table>: expected a <tableData>")
    return _grid_1d(data)


@dataclass(frozen=True)
class PistonEngine:
    """The steady power of one ``FGPiston`` (see the module docstring).

    Attributes are JSBSim's, in its units: displacement [in^3], stroke [in],
    pressures [Pa], powers [hp], speeds [ft/s], ISFC [lb/(hp h)].
    """

    name: str
    displacement: float
    stroke: float
    cycles: float
    volumetric_efficiency: float
    compression_ratio: float
    isfc: float
    static_friction: float
    fmep_dynamic: float
    fmep_static: float
    peak_piston_speed: float
    z_airbox: float
    z_throttle: float
    ram_air_factor: float
    max_rpm: float
    mixture_grid: tuple[float, ...]
    mixture_efficiency: tuple[float, ...]

    @classmethod
    def from_node(cls, spec: Node) -> PistonEngine:
        """The engine of a ``<piston_engine>`` element, with ``FGPiston``'s defaults.

        Raises
        ------
        UnsupportedConstructError
            Supercharging (``numboostspeeds``), engine ``<function>`` elements or an
            element not listed in ``_PISTON_KEYS``.
        """
        for child in spec.children:
            if child.tag not in _PISTON_KEYS:
                what = ("supercharged <piston_engine> (numboostspeeds)"
                        if child.tag == "numboostspeeds" else f"<piston_engine> <{child.tag}>")
                raise UnsupportedConstructError(what, child.where)
        n = {k: _number(spec, k, d) for k, d in (
            ("minmp", 6.5), ("maxmp", 28.5), ("displacement", 360.0), ("maxhp", 200.0),
            ("static-friction", 1.5), ("cycles", 4.0), ("idlerpm", 600.0), ("maxrpm", 2800.0),
            ("bsfc", -1.0), ("volumetric-efficiency", 0.85), ("compression-ratio", 8.5),
            ("stroke", 4.375), ("air-intake-impedance-factor", -999.0),
            ("ram-air-factor", 1.0), ("dynamic-fmep", 18400.0), ("static-fmep", 46500.0),
            ("peak-piston-speed", 100.0))}
        rated_speed = n["maxrpm"] * n["stroke"] / 360.0
        displacement_si = n["displacement"] * IN3_M3
        isfc = n["bsfc"]
        if isfc < 0:
            pmep = (29.92 - n["maxmp"]) * INHG_PA * n["volumetric-efficiency"]
            fmep = n["dynamic-fmep"] * rated_speed * FT + n["static-fmep"]
            hp_loss = (pmep + fmep) * displacement_si * n["maxrpm"] / (n["cycles"] * 22371)
            isfc = (1.1 * n["displacement"] * n["maxrpm"] * n["volumetric-efficiency"]
                    * (n["maxmp"] / 29.92)) / (9411 * (n["maxhp"] + hp_loss
                                                        - n["static-friction"]))
        max_map = min(n["maxmp"], 29.9) * INHG_PA
        min_map = n["minmp"] * INHG_PA
        z_airbox = n["air-intake-impedance-factor"]
        if z_airbox < 0:
            ze = n["peak-piston-speed"] / rated_speed
            z_airbox = STANDARD_PRESSURE * ze / max_map - ze
        idle_speed = n["idlerpm"] * n["stroke"] / 360.0
        z_throttle = (n["peak-piston-speed"] / idle_speed * (STANDARD_PRESSURE / min_map - 1)
                      - z_airbox)
        tables = {t.attrib.get("name"): t for t in spec.findall("table")}
        if "COMBUSTION" in tables:
            del tables["COMBUSTION"]
        mixture = _internal_1d(tables.pop("MIXTURE")) if "MIXTURE" in tables else (
            _DEFAULT_MIXTURE)
        if tables:
            raise UnsupportedConstructError(f"<piston_engine> <table name="
                                            f"{next(iter(tables))!r}>",
                                            next(iter(tables.values())).where)
        return cls(name=spec.attrib.get("name", ""), displacement=n["displacement"],
                   stroke=n["stroke"], cycles=n["cycles"],
                   volumetric_efficiency=n["volumetric-efficiency"],
                   compression_ratio=n["compression-ratio"], isfc=isfc,
                   static_friction=n["static-friction"], fmep_dynamic=n["dynamic-fmep"],
                   fmep_static=n["static-fmep"], peak_piston_speed=n["peak-piston-speed"],
                   z_airbox=z_airbox, z_throttle=z_throttle,
                   ram_air_factor=n["ram-air-factor"], max_rpm=n["maxrpm"],
                   mixture_grid=tuple(mixture[0]),
                   mixture_efficiency=tuple(mixture[1]))

    def power_hp(self, rpm: Scalar, throttle: Scalar, air: Mapping[str, Scalar],
                 mixture: float = 1.0) -> Scalar:
        """Shaft power [hp] at the engine speed ``rpm`` [rev/min] and ``throttle`` [-].

        ``air``: ``atmosphere/P-psf``, ``atmosphere/T-R`` and ``propulsion/pt-lbs_sqft``
        (JSBSim's ambient pressure, temperature and pitot total pressure).
        """
        p_amb = air["atmosphere/P-psf"] * PSF_PA
        p_ram = (air["propulsion/pt-lbs_sqft"] * PSF_PA - p_amb) * self.ram_air_factor + p_amb
        t_amb = air["atmosphere/T-R"] / 1.8
        speed = rpm * self.stroke / 360.0
        ze = self.peak_piston_speed / speed
        zt = (1 - throttle) * (1 - throttle) * self.z_throttle
        manifold = p_ram * ze / (ze + self.z_airbox + zt)
        pmep = (manifold - p_amb) * self.volumetric_efficiency
        cr = self.compression_ratio
        ratio = bk.where(p_amb / manifold > cr, cr, p_amb / manifold)
        ve = (1.3 - 1) / 1.3 + (cr - ratio) / (1.3 * (cr - 1))
        displacement_si = self.displacement * IN3_M3
        air_flow = displacement_si * (rpm / 60) / 2 * self.volumetric_efficiency * ve * (
            manifold / (R_PISTON * t_amb))
        fuel_air = 1.3 * mixture * 101325.0 / p_amb / 14.7
        fuel_pph = air_flow * fuel_air * 2.2046 * 3600
        efficiency = interp1(fuel_air, self.mixture_grid, self.mixture_efficiency)
        indicated = fuel_pph / self.isfc * efficiency - self.static_friction
        fmep = -self.fmep_dynamic * speed * FT - self.fmep_static
        return indicated + (pmep + fmep) * displacement_si * rpm / (self.cycles * 22371)


@dataclass(frozen=True)
class PropellerTable:
    """An internal ``FGTable`` of a propeller: over J (``rows``), and for a variable-pitch
    propeller over the blade angle [deg] (``columns``) too."""

    rows: tuple[float, ...]
    values: tuple[tuple[float, ...], ...]
    columns: tuple[float, ...] = ()

    @classmethod
    def from_node(cls, node: Node, two_d: bool) -> PropellerTable:
        """The table of a ``<table>`` element with one or two independent variables."""
        data = node.find("tableData")
        if data is None:
            raise AircraftError(f"{node.where}: <table>: expected a <tableData>")
        if not two_d:
            grid, values = _grid_1d(data)
            return cls(tuple(grid), tuple((v,) for v in values))
        rows, columns, table = _grid_2d(data)
        return cls(tuple(rows), tuple(tuple(float(v) for v in r) for r in table),
                   tuple(columns))

    def __call__(self, x: Scalar, y: Scalar = 0.0) -> Scalar:
        per_column = [interp1(x, self.rows, [r[k] for r in self.values])
                      for k in range(len(self.values[0]))]
        return per_column[0] if not self.columns else interp1(y, self.columns, per_column)


_TURBOPROP_KEYS = {"milthrust", "idlen1", "maxn1", "maxpower", "psfc", "n1idle_max_delay",
                   "maxstartingtime", "startern1", "ielumaxtorque", "itt_delay", "betarangeend",
                   "reversemaxpower", "idlefuelflow", "function", "table"}
"""The ``<turboprop_engine>`` elements read or ignored (they do not change the steady power)."""


@dataclass(frozen=True)
class TurbopropEngine:
    """The steady power of one ``FGTurboProp`` (``Run`` at its steady N1).

    ``N1 = idle_n1 + T (max_n1 - idle_n1)``; power [hp] ``min(EnginePowerRPM_N1(N, N1)
    EnginePowerVC, max_power)`` at the engine speed ``N`` [rev/min], ``EnginePowerVC`` the
    file's function (or table) of the air data.
    """

    name: str
    idle_n1: float
    max_n1: float
    max_power: float
    power_table: PropellerTable
    air_factor: Node
    max_rpm: float

    @classmethod
    def from_node(cls, spec: Node) -> TurbopropEngine:
        """The engine of a ``<turboprop_engine>`` element.

        Raises
        ------
        UnsupportedConstructError
            An element not in ``_TURBOPROP_KEYS``, a ``<function>`` other than
            ``EnginePowerVC``.
        AircraftError
            Missing ``EnginePowerRPM_N1`` or ``EnginePowerVC``.
        """
        for child in spec.children:
            if child.tag not in _TURBOPROP_KEYS or (
                    child.tag == "function" and child.attrib.get("name") != "EnginePowerVC"):
                raise UnsupportedConstructError(f"<turboprop_engine> <{child.tag}>", child.where)
        named = {t.attrib.get("name"): t for t in (*spec.findall("table"),
                                                   *spec.findall("function"))}
        missing = [k for k in ("EnginePowerRPM_N1", "EnginePowerVC") if k not in named]
        if missing:
            raise AircraftError(f"{spec.where}: <turboprop_engine>: expected tables or "
                                f"functions {missing}")
        table = PropellerTable.from_node(named["EnginePowerRPM_N1"], True)

        def number(tag: str, default: float) -> float:
            node = spec.find(tag)
            return default if node is None else node.number()

        return cls(name=spec.attrib.get("name", ""), idle_n1=number("idlen1", 30.0),
                   max_n1=number("maxn1", 100.0), max_power=number("maxpower", 100.0),
                   power_table=table, air_factor=named["EnginePowerVC"],
                   max_rpm=table.rows[-1])

    def power_hp(self, rpm: Scalar, throttle: Scalar, air: Mapping[str, Scalar],
                 mixture: float = 1.0) -> Scalar:
        """Shaft power [hp] at the engine speed ``rpm`` and ``throttle`` (``air``: the
        properties ``EnginePowerVC`` reads; ``mixture`` unused)."""
        def resolve(name: str, node: Node) -> Scalar:
            if name not in air:
                raise UnsupportedConstructError(f"property {name!r} in EnginePowerVC",
                                                node.where)
            return air[name]

        n1 = self.idle_n1 + throttle * (self.max_n1 - self.idle_n1)
        power = self.power_table(rpm, n1) * evaluate(self.air_factor, resolve)
        return bk.where(power > self.max_power, self.max_power, power)


@dataclass(frozen=True)
class Governor:
    """The constant-speed mode of a variable-pitch ``FGPropeller``: the blade angle
    [deg] moves at ``(RPM - RPM_req)`` deg/s, ``RPM_req = min_rpm + advance (max_rpm -
    min_rpm)``, held within ``[min_pitch, max_pitch]``."""

    min_pitch: float
    max_pitch: float
    min_rpm: float
    max_rpm: float


@dataclass(frozen=True)
class Propeller:
    """An ``FGPropeller`` (JSBSim units: ft, slug ft^2, blade angles in deg).

    The C_T and C_P tables are over J (fixed pitch) or J and the blade angle (variable
    pitch, then ``governor`` is its constant-speed mode); the Mach tables over the
    helical tip Mach number, or None.
    """

    name: str
    diameter: float
    ixx: float
    gear_ratio: float
    thrust_table: PropellerTable
    power_table: PropellerTable
    thrust_mach: PropellerTable | None
    power_mach: PropellerTable | None
    ct_factor: float = 1.0
    cp_factor: float = 1.0
    sense_multiplier: float = 1.0
    pitch: float = 0.0
    governor: Governor | None = None

    @classmethod
    def from_node(cls, spec: Node) -> Propeller:
        """The propeller of a ``<propeller>`` element.

        Raises
        ------
        UnsupportedConstructError
            A variable-pitch propeller without constant-speed mode (its pitch set from
            outside).
        AircraftError
            Missing ``C_THRUST``/``C_POWER`` tables or bad units.
        """
        def value(tag: str, default: float, target: str = "") -> float:
            node = spec.find(tag)
            return default if node is None else node.number() * _factor(node, target)

        min_pitch, max_pitch = value("minpitch", 0.0), value("maxpitch", 0.0)
        governor = None
        if min_pitch != max_pitch:
            constant = value("constspeed", 1.0 if spec.find("maxrpm") is not None else 0.0)
            if not constant:
                raise UnsupportedConstructError("variable-pitch <propeller> in manual pitch "
                                                "mode (no maxrpm/constspeed)", spec.where)
            governor = Governor(min_pitch, max_pitch, value("minrpm", 0.0),
                                value("maxrpm", 0.0))
        tables = {t.attrib.get("name"): t for t in spec.findall("table")}
        for name in ("C_THRUST", "C_POWER"):
            if name not in tables:
                raise AircraftError(f"{spec.where}: <propeller>: expected a <table name="
                                    f"{name!r}>, got tables {sorted(map(str, tables))}")

        def table(name: str, two_d: bool = False) -> PropellerTable | None:
            return PropellerTable.from_node(tables[name], two_d) if name in tables else None

        version = float(spec.attrib.get("version", "1"))
        return cls(name=spec.attrib.get("name", ""),
                   diameter=max(value("diameter", 0.0, "FT"), 0.001),
                   ixx=max(value("ixx", 0.0, "SLUG*FT2"), 1e-6),
                   gear_ratio=max(value("gearratio", 1.0), 0.001),
                   thrust_table=table("C_THRUST", governor is not None),
                   power_table=table("C_POWER", governor is not None),
                   thrust_mach=table("CT_MACH"), power_mach=table("CP_MACH"),
                   ct_factor=value("ct_factor", 1.0), cp_factor=value("cp_factor", 1.0),
                   sense_multiplier=-1.0 if version > 1.0 else 1.0, pitch=min_pitch,
                   governor=governor)

    def coefficients(self, j: Scalar, tip_mach: Scalar, pitch: Scalar
                     ) -> tuple[Scalar, Scalar]:
        """``(C_T, C_P)`` at the blade angle ``pitch`` [deg] with the factors and Mach
        corrections applied."""
        ct = self.thrust_table(j, pitch) * self.ct_factor
        cp = self.power_table(j, pitch) * self.cp_factor
        if self.thrust_mach is not None:
            ct = ct * self.thrust_mach(tip_mach)
        if self.power_mach is not None:
            cp = cp * self.power_mach(tip_mach)
        return ct, cp


def _rotation(roll: float, pitch: float, yaw: float) -> tuple[tuple[float, ...], ...]:
    """``FGForce``'s thruster-to-body matrix of the ``<orient>`` angles [rad] (rows)."""
    cr, sr, cp, sp = math.cos(roll), math.sin(roll), math.cos(pitch), math.sin(pitch)
    cy, sy = math.cos(yaw), math.sin(yaw)
    return ((cp * cy, sr * sp * cy - cr * sy, cr * cy * sp + sr * sy),
            (cp * sy, sr * sp * sy + cr * cy, cr * sy * sp - sr * cy),
            (-sp, sr * cp, cr * cp))


@dataclass(frozen=True)
class PropellerEngine:
    """One piston engine with its propeller, where it is and how it turns.

    Attributes
    ----------
    engine, propeller : the models
    position : thruster location from the aerodynamic reference point, body axes [m]
    rotation : thruster-to-body rotation matrix (rows)
    sense : +1 clockwise seen from behind (JSBSim ``<sense>``), -1 anticlockwise
    p_factor : JSBSim's ``<p_factor>``: the thrust's point of action moves by
        ``sense p_factor angle / V_t`` inches per ft/s of the tangential air velocity
        ``V_t`` (``angle`` that of the inflow to the thruster axis)
    state : the propeller-speed state
    pitch_state : the blade-angle state of a constant-speed propeller, or None
    """

    engine: PistonEngine | TurbopropEngine | ElectricEngine | BrushlessMotor
    propeller: Propeller
    position: tuple[float, float, float]
    rotation: tuple[tuple[float, ...], ...]
    sense: float
    p_factor: float
    state: Variable
    pitch_state: Variable | None = None

    @property
    def rated_speed(self) -> float:
        """The propeller speed at the engine's ``maxrpm`` [rad/s]: the unit of the state."""
        return self.engine.max_rpm / self.propeller.gear_ratio * 2 * math.pi / 60

    def _axis(self, k: int) -> tuple[float, float, float]:
        return (self.rotation[0][k], self.rotation[1][k], self.rotation[2][k])

    def blade_angle(self, state: Scalar) -> Scalar:
        """The blade angle [deg] of the pitch state [rad], held in the governor's range."""
        g = self.propeller.governor
        if g is None:
            return self.propeller.pitch
        deg = state * 180 / math.pi
        return bk.where(deg < g.min_pitch, g.min_pitch, bk.where(deg > g.max_pitch,
                                                                 g.max_pitch, deg))

    def pitch_rate(self, omega: Scalar, state: Scalar, advance: Scalar) -> Scalar:
        """d(pitch state)/dt [rad/s]: the governor's ``(RPM - RPM_req)`` deg/s inside the
        pitch range; beyond it a return at :data:`PITCH_RETURN` towards the range, so
        that a held (saturated) blade angle is a steady state of the pitch state too."""
        g = self.propeller.governor
        rpm = omega * 60 / (2 * math.pi)
        required = g.min_rpm + (g.max_rpm - g.min_rpm) * advance
        beyond = state - self.blade_angle(state) * math.pi / 180
        return (rpm - required) * math.pi / 180 - PITCH_RETURN * beyond

    def evaluate(self, inp: AeroInput, omega: Scalar, pitch: Scalar, throttle: Scalar,
                 air: Mapping[str, Scalar]) -> dict[str, Any]:
        """Thrust [lbf], powers [ft lbf/s], J, C_T, induced velocity [ft/s] and the
        thruster-axis air velocity [ft/s] at the propeller speed ``omega`` [rad/s] and
        blade angle ``pitch`` [deg]."""
        prop = self.propeller
        rps = omega / (2 * math.pi)
        vt = inp.airspeed / FT
        uvw = (vt * bk.cos(inp.alpha) * bk.cos(inp.beta), vt * bk.sin(inp.beta),
               vt * bk.sin(inp.alpha) * bk.cos(inp.beta))
        local = [sum(self.rotation[i][k] * uvw[i] for i in range(3)) for k in range(3)]
        rho = inp.density / (SLUG / FT**3)
        d = prop.diameter
        tip_mach = bk.sqrt((rps * d * math.pi) ** 2 + local[0] ** 2) / (
            inp.speed_of_sound / FT)
        j = local[0] / (d * rps)
        ct, cp = prop.coefficients(j, tip_mach, pitch)
        thrust = ct * rps * rps * d**4 * rho
        required = cp * rps**3 * d**5 * rho
        power = self.engine.power_hp(rps * 60 * prop.gear_ratio, throttle, air,
                                     air[MIXTURE]) * HP_FTLBS
        area = 0.25 * d * d * math.pi
        v2 = local[0] * bk.fabs(local[0]) + 2.0 * thrust / (rho * area)
        induced = 0.5 * (-local[0] + bk.where(v2 > 0, bk.sqrt(bk.fabs(v2)),
                                              -bk.sqrt(bk.fabs(v2))))
        return {"thrust": thrust, "required": required, "power": power, "J": j,
                "ct": ct, "induced": induced, "local": local, "rps": rps, "pitch": pitch}

    def loads(self, inp: AeroInput, omega: Scalar, pitch: Scalar, throttle: Scalar,
              air: Mapping[str, Scalar]) -> tuple[Any, Any]:
        """Body-axis force [N] and moment about the c.g. [N m] (module docstring)."""
        e = self.evaluate(inp, omega, pitch, throttle, air)
        x_axis = self._axis(0)
        force = [e["thrust"] * c for c in x_axis]
        shift = [0.0, 0.0, 0.0]
        if self.p_factor > 0.0001:
            v, w = e["local"][1], e["local"][2]
            tangential = bk.sqrt(v * v + w * w + 1e-30)
            factor = self.sense * self.p_factor * bk.atan2(
                tangential, e["local"][0] + e["induced"]) / tangential
            shift = [0.0, factor * w / 12.0 * FT, -factor * v / 12.0 * FT]  # in -> m, z up
        arm = bk.vector(*(self.position[i] + shift[i] - inp.cg[i] for i in range(3)))
        f = bk.vector(*(LBF * c for c in force))
        torque = -self.sense * e["power"] / bk.where(omega > 0.01, omega, 0.01)
        spin = self.propeller.ixx * omega * self.sense * self.propeller.sense_multiplier
        rates = bk.vector(inp.p, inp.q, inp.r)
        moment = (bk.cross(arm, f) + bk.vector(*(LBF * FT * torque * c for c in x_axis))
                  + bk.cross(rates, bk.vector(*(LBF * FT * spin * c for c in x_axis))))
        return f, moment

    def rate(self, inp: AeroInput, omega: Scalar, pitch: Scalar, throttle: Scalar,
             air: Mapping[str, Scalar]) -> Scalar:
        """dOmega/dt [rad/s^2] (``FGPropeller::Calculate``'s RPM update)."""
        e = self.evaluate(inp, omega, pitch, throttle, air)
        excess = (e["power"] - e["required"]) / bk.where(omega > 0.01, omega, 1.0)
        return excess / self.propeller.ixx


PITCH_RETURN = 10.0
"""Rate [1/s] at which a constant-speed propeller's pitch state beyond the blade-angle
range returns to it (JSBSim holds the angle at the limit instead)."""

RPM_REDUCTION = "propeller_rpm_reduction"
"""The control of the governed propeller speed [-]: 0 at ``maxrpm``, 1 at ``minrpm``
(``1 -`` JSBSim's ``fcs/advance-cmd-norm``)."""


def propeller_engine(index: int, spec: Node, propeller: Node, thruster: Node,
                     position: Sequence[float]) -> PropellerEngine:
    """The :class:`PropellerEngine` number ``index`` of its ``<piston_engine>``,
    ``<propeller>`` and the aircraft's ``<thruster>`` element (``<orient>``, ``<sense>``,
    ``<p_factor>``), at ``position`` (body axes from the reference point [m]).

    Raises
    ------
    UnsupportedConstructError, AircraftError
        As :meth:`PistonEngine.from_node` and :meth:`Propeller.from_node`; a negative
        ``<p_factor>``.
    """
    orient = thruster.find("orient")
    angles = [0.0, 0.0, 0.0]
    if orient is not None:
        scale = math.pi / 180 if orient.attrib.get("unit", "RAD").upper() == "DEG" else 1.0
        angles = [orient.find(k).number() * scale if orient.find(k) is not None else 0.0
                  for k in ("roll", "pitch", "yaw")]
    sense_node, p_node = thruster.find("sense"), thruster.find("p_factor")
    p_factor = p_node.number() if p_node is not None else 0.0
    if p_factor < 0:
        raise AircraftError(f"{p_node.where}: <p_factor>: expected a value >= 0, got "
                            f"{p_factor!r}")
    prop = Propeller.from_node(propeller)
    engine = (electric_engine(spec, prop) if spec.tag in ELECTRIC_ENGINES else (
        TurbopropEngine if spec.tag == "turboprop_engine" else PistonEngine).from_node(spec))
    rated = engine.max_rpm / prop.gear_ratio
    state = Variable(f"propeller_speed_{index}", "-",
                     f"speed of propeller {index} over its rated {rated:.6g} rev/min (the "
                     f"engine's maxrpm; JSBSim propulsion/engine[{index}]/propeller-rpm): "
                     "engine state")
    pitch = None if prop.governor is None else Variable(
        f"propeller_pitch_{index}", "rad",
        f"blade angle of constant-speed propeller {index} (JSBSim propulsion/engine"
        f"[{index}]/blade-angle, held in [{prop.governor.min_pitch:g}, "
        f"{prop.governor.max_pitch:g}] deg): engine state")
    return PropellerEngine(
        engine=engine, propeller=prop,
        position=tuple(float(p) for p in position), rotation=_rotation(*angles),
        sense=1.0 if sense_node is None or sense_node.number() >= 0 else -1.0,
        p_factor=p_factor, state=state, pitch_state=pitch)


def _total_pressure(mach: Scalar, pressure: Scalar) -> Scalar:
    """``FGAuxiliary::PitotTotalPressure``: isentropic below Mach 1, Rayleigh above."""
    a, b = (GAMMA - 1) / 2, GAMMA / (GAMMA - 1)
    d = 1 / (GAMMA - 1)
    coeff = (0.5 * (GAMMA + 1)) ** b * ((GAMMA + 1) / (GAMMA - 1)) ** d
    supersonic = bk.where(mach > 1, mach, 1.0)
    rayleigh = pressure * coeff * supersonic ** (2 * b) / (2 * b * supersonic**2 - 1) ** d
    return bk.where(mach < 1, pressure * (1 + a * mach * mach) ** b, rayleigh)


class PistonPropulsion:
    """The propeller engines of an aircraft on one throttle (see the module docstring)."""

    def __init__(self, engines: tuple[PropellerEngine, ...], throttle: str,
                 sources: tuple[tuple[Node, Node, Node], ...] = (),
                 mixture: Node | None = None) -> None:
        self.engines = engines
        self.throttle = throttle
        self.sources = sources
        self.mixture = mixture
        self.inputs: EngineInputs | None = None
        """The engine inputs the flight-control chain writes
        (:mod:`symfd.jsbsim.engine_inputs`), or None: the controls and the mixture rule."""

    @property
    def state_variables(self) -> tuple[Variable, ...]:
        """Per engine its propeller speed, and blade angle if constant-speed."""
        return tuple(v for e in self.engines for v in (e.state, e.pitch_state)
                     if v is not None)

    def check_states(self, values: Mapping[str, float]) -> None:
        """Refuse a propeller at rest: ``J = V / (n D)`` and the engine's mean piston
        speed are undefined at ``n = 0`` (:class:`symfd.aircraft.StateDomain`)."""
        for e in self.engines:
            speed = values[e.state.name]
            if not speed > 0:
                raise ModelError(f"{e.state.name} = {speed:g}: expected a turning propeller "
                                 "(> 0; the advance ratio and the engine's piston speed are "
                                 "undefined at rest)")

    @property
    def governed(self) -> bool:
        """Whether a propeller is constant-speed (then :data:`RPM_REDUCTION` is a control)."""
        return any(e.pitch_state is not None for e in self.engines)

    def air(self, inp: AeroInput) -> dict[str, Scalar]:
        """JSBSim's ambient pressure [psf], temperature [R], pitot total pressure [psf]
        (from the density and speed of sound, as symfd's atmospheres), equivalent airspeed
        [kt] and the mixture
        ``fcs/mixture-pos-norm`` (:attr:`mixture`'s function of these, else 1) at ``inp``."""
        temperature = inp.speed_of_sound**2 / (GAMMA * R_AIR)
        pressure = inp.density * R_AIR * temperature
        out = {"atmosphere/P-psf": pressure / PSF, "atmosphere/T-R": temperature * 1.8,
               "propulsion/pt-lbs_sqft": _total_pressure(inp.mach, pressure) / PSF,
               "velocities/ve-kts": bk.sqrt(2 * inp.qbar / SEA_LEVEL_DENSITY) / KT}

        def resolve(name: str, node: Node) -> Scalar:
            if name not in out:
                raise UnsupportedConstructError(f"property {name!r} in the mixture", node.where)
            return out[name]

        out[MIXTURE] = 1.0 if self.mixture is None else evaluate(self.mixture, resolve)
        return out

    @property
    def state_guess(self) -> dict[str, float]:
        """A start for trim: each propeller at its rated speed (state 1), a constant-speed
        one at mid blade angle."""
        out = {e.state.name: 1.0 for e in self.engines}
        out.update({e.pitch_state.name: math.radians(0.5 * (
            e.propeller.governor.min_pitch + e.propeller.governor.max_pitch))
            for e in self.engines if e.pitch_state is not None})
        return out

    def _states(self, inp: AeroInput) -> list[tuple[Scalar, Scalar, Scalar]]:
        """Per engine ``(speed [rad/s], blade angle [deg], pitch state [rad])`` of
        ``inp.states`` (:attr:`state_guess` where absent, as in the role inference of the
        aircraft, which sees no states)."""
        guess = self.state_guess
        out = []
        for e in self.engines:
            speed = inp.states.get(e.state.name, 1.0) * e.rated_speed
            if e.pitch_state is None:
                out.append((speed, e.propeller.pitch, 0.0))
                continue
            state = inp.states.get(e.pitch_state.name, guess[e.pitch_state.name])
            out.append((speed, e.blade_angle(state), state))
        return out

    def engine_inputs(self, inp: AeroInput, overrides: Mapping[str, Scalar] | None = None
                      ) -> list[tuple[Scalar, dict[str, Scalar], Any]]:
        """Per engine ``(throttle, air data with its mixture, advance)`` at ``inp``: what the
        flight-control chain writes (:attr:`inputs`), else the :attr:`throttle` control,
        the mixture rule (:meth:`air`) and ``1 -`` :data:`RPM_REDUCTION` (None without a
        governor)."""
        air = {**self.air(inp), **(overrides or {})}
        written = self.inputs(inp, air) if self.inputs is not None else [{} for _ in
                                                                          self.engines]
        out = []
        for e, w in zip(self.engines, written, strict=True):
            throttle = w["throttle"] if "throttle" in w else inp.controls[self.throttle]
            own = {**air, MIXTURE: w["mixture"]} if "mixture" in w else air
            advance = None if e.pitch_state is None else (
                w["advance"] if "advance" in w else 1.0 - inp.controls[RPM_REDUCTION])
            out.append((throttle, own, advance))
        return out

    def state_derivatives(self, inp: AeroInput, overrides: Mapping[str, Scalar] | None = None
                          ) -> dict[str, Scalar]:
        """Name -> time derivative of each engine state ([1/s] for the speed over the rated
        speed, [rad/s] for the blade angle)."""
        out = {}
        for e, (w, pitch, state), (throttle, air, advance) in zip(
                self.engines, self._states(inp), self.engine_inputs(inp, overrides),
                strict=True):
            out[e.state.name] = e.rate(inp, w, pitch, throttle, air) / e.rated_speed
            if e.pitch_state is not None:
                out[e.pitch_state.name] = e.pitch_rate(w, state, advance)
        return out

    def thrust(self, inp: AeroInput, overrides: Mapping[str, Scalar] | None = None
               ) -> tuple[Any, Any]:
        """Body-axis force [N] and moment about the c.g. [N m] of all engines."""
        force: Any = bk.vector(0.0, 0.0, 0.0)
        moment: Any = bk.vector(0.0, 0.0, 0.0)
        for e, (w, pitch, _), (throttle, air, _) in zip(
                self.engines, self._states(inp), self.engine_inputs(inp, overrides),
                strict=True):
            f, m = e.loads(inp, w, pitch, throttle, air)
            force, moment = force + f, moment + m
        return force, moment

    def engine_values(self, inp: AeroInput, overrides: Mapping[str, Scalar] | None = None
                      ) -> list[dict[str, Any]]:
        """Per engine: thrust [lbf], engine and propeller powers [ft lbf/s], J, C_T,
        induced velocity [ft/s], blade angle [deg] (see :meth:`PropellerEngine.evaluate`)."""
        return [e.evaluate(inp, w, pitch, throttle, air)
                for e, (w, pitch, _), (throttle, air, _) in zip(
                    self.engines, self._states(inp), self.engine_inputs(inp, overrides),
                    strict=True)]

    def properties(self, inp: AeroInput) -> dict[str, Scalar]:
        """The engine properties the aerodynamics may read (JSBSim names and units)."""
        out: dict[str, Scalar] = {}
        for i, values in enumerate(self.engine_values(inp)):
            names = [f"propulsion/engine[{i}]"] + (["propulsion/engine"] if i == 0 else [])
            for base in names:
                out[f"{base}/thrust-coefficient"] = values["ct"]
                out[f"{base}/prop-induced-velocity_fps"] = values["induced"]
                out[f"{base}/advance-ratio"] = values["J"]
                out[f"{base}/propeller-rpm"] = values["rps"] * 60
                out[f"{base}/thrust-lbs"] = values["thrust"]
                out[f"{base}/blade-angle"] = values["pitch"]
        return out



TURBOPROP_ASSUMPTION = (
    "turboprop(s) (FGTurboProp) at steady state: N1 = idlen1 + throttle (maxn1 - idlen1), "
    "power = EnginePowerRPM_N1(RPM, N1) EnginePowerVC, at most maxpower; no N1 lag, no IELU "
    "torque limiter, no beta range or reverse; equivalent airspeed from sea-level density "
    "1.225 kg/m^3")
"""The recorded assumption of turboprop engines."""

GOVERNOR_ASSUMPTION = (
    f"constant-speed propeller(s): blade angle a state (propeller_pitch_<i>), moving at "
    f"(RPM - RPM_req) deg/s with RPM_req = maxrpm - {RPM_REDUCTION} (maxrpm - minrpm) as "
    f"in FGPropeller (fcs/advance-cmd-norm = 1 - {RPM_REDUCTION}); the control held at 0 "
    f"in trim, governing at maxrpm (JSBSim's default advance 0 governs at minrpm); a "
    f"pitch state beyond the blade-angle range returns at "
    f"{PITCH_RETURN:g} 1/s (JSBSim holds it at the limit: the same steady states); no "
    "feathering or reverse")
"""The recorded assumption of constant-speed propellers."""

PISTON_ASSUMPTION = (
    "{n} engine(s) with propeller(s) (FGPiston or FGTurboProp, FGPropeller) on one "
    "control {throttle!r} = every fcs/throttle-pos-norm: propeller speed a state "
    "(propeller_speed_<i>, over the rated speed; I_xx of the propeller), steady at trim; "
    "mixture {mixture}, both magnetos, manifold pressure without lag, engine running at "
    "any RPM; propeller inflow = the air velocity at the c.g. along the thruster axis "
    "(rotation-induced velocity neglected); reaction torque, P-factor and JSBSim's "
    "gyroscopic moment included")
"""The recorded assumption of an aircraft with :class:`PistonPropulsion`."""


def governor_control() -> Control:
    """The :data:`RPM_REDUCTION` control of constant-speed propellers (role none: held in
    trim at 0, governing at ``maxrpm``)."""
    from symfd.aircraft import Control

    return Control(name=RPM_REDUCTION, unit="-", min=0.0, max=1.0, role="none",
                   description="1 - JSBSim fcs/advance-cmd-norm of every constant-speed "
                               "propeller: governed RPM = maxrpm - c (maxrpm - minrpm)")


def mixture_function(root: Node) -> Node | None:
    """The ``<function>`` of an ``<fcs_function>`` writing the mixture command or position
    that reads only the air properties of :meth:`PistonPropulsion.air` (an automatic
    mixture control, e.g. ``P / P_sl``), or None."""
    air = {"atmosphere/P-psf", "atmosphere/T-R", "propulsion/pt-lbs_sqft"}
    for node in root.iter():
        outputs = {o.text.strip() for o in node.findall("output")}
        if (node.tag == "fcs_function" and outputs & {MIXTURE, "fcs/mixture-cmd-norm"}
                and node.find("function") is not None
                and {p for p, _ in properties_read(node.find("function"))} <= air):
            return node.find("function")
    return None


def build_piston_propulsion(engines: Sequence[tuple[Node, Node, Node]],
                            positions: Sequence[Sequence[float]], throttle: str,
                            mixture: Node | None = None) -> PistonPropulsion:
    """The propulsion of ``(piston_engine, propeller, thruster)`` elements at
    ``positions`` (body axes from the reference point [m]), one throttle control, the
    mixture function (:func:`mixture_function`) or None (mixture 1). An engine element
    may also be a ``<turboprop_engine>`` (:class:`TurbopropEngine`).

    Raises
    ------
    UnsupportedConstructError, AircraftError
        As :func:`propeller_engine`.
    """
    built = tuple(propeller_engine(i, *nodes, positions[i]) for i, nodes in enumerate(engines))
    return PistonPropulsion(built, throttle, tuple(tuple(n) for n in engines), mixture)
