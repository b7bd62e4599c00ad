"""The aerodynamic model of an imported JSBSim aircraft (``<aerodynamics>`` as data).

:class:`JSBSimAero` evaluates the aircraft's function trees
(:mod:`symfd.jsbsim.functions`) in JSBSim's units (ft, lbf, slug, rad unless
the property name says ``-deg``) and returns SI forces and moments, as
``FGAerodynamics`` does:

- the forces of each axis are summed; axes ``LIFT DRAG SIDE`` (or ``X Y Z``
  with ``frame="WIND"``) are wind axes, ``F_b = T_w2b [-D, S, -L]``;
  ``X Y Z`` with ``frame="STABILITY"`` give ``F_b = T_s2b [-X, Y, -Z]``;
  ``X Y Z`` (body) are body axes; ``AXIAL NORMAL SIDE`` give ``[-A, S, -N]``;
- the moments ``ROLL PITCH YAW`` are about the aerodynamic reference point,
  in body (default), stability or wind axes, and are transferred to the c.g.:
  ``M_cg = M_rp - r_cg x F_b`` with ``r_cg`` the c.g. from the reference point,
  body axes (:attr:`symfd.aircraft.aero.AeroInput.cg`); functions with
  ``apply_at_cg="true"`` add forces at the c.g. (no moment);
- ``aero/cl-squared`` is the square of the lift coefficient of this same
  evaluation, ``(L / (qbar S))^2`` (JSBSim takes the previous frame's lift:
  at a steady state the two agree); it is solved exactly when the lift does not
  depend on it, and refused otherwise.

The property values the functions read come from :meth:`JSBSimAero.properties`
(the air data and body rates of the :class:`~symfd.aircraft.aero.AeroInput`, the
controls and settings), from the file's constants and from the other
``<function name=...>`` definitions, evaluated on demand.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from types import MappingProxyType
from typing import Any

from symfd import backend as bk
from symfd.aircraft.aero import AeroInput, AeroOutput
from symfd.attitude import dcm_from_euler
from symfd.backend import Scalar
from symfd.jsbsim.fcs import FlightControl, Trace
from symfd.jsbsim.functions import UnsupportedConstructError, evaluate
from symfd.jsbsim.xmlsafe import Node

__all__ = ["FT", "LBF", "SLUG", "AxisFunctions", "JSBSimAero", "LazyProperties",
           "air_properties", "calibrated_airspeed_fps", "derived_air_properties",
           "reynolds_number"]

FT = 0.3048
"""1 ft [m]."""
LBF = 4.4482216152605
"""1 lbf [N]."""
SLUG = LBF / FT
"""1 slug [kg] (1 lbf s^2/ft)."""
PSF = LBF / FT**2
"""1 lbf/ft^2 [Pa]."""
KT = 1852.0 / 3600.0
"""1 kt [m/s]."""

CL_SQUARED = "aero/cl-squared"

GAMMA_AIR = 1.4
"""Ratio of specific heats of air (JSBSim's ``SHRatio``)."""
SEA_LEVEL_PRESSURE_PSF = 2116.228
"""JSBSim's standard-day sea-level pressure [lbf/ft^2]."""
_R_T0 = 8.31432 / 28.9645e-3 * 288.15 / FT**2
"""JSBSim's R* / M_air times its standard-day sea-level temperature [ft^2/s^2]."""
SEA_LEVEL_SOUND_SPEED_FPS = math.sqrt(GAMMA_AIR * _R_T0)
"""JSBSim's standard-day sea-level speed of sound, sqrt(SHRatio R* / M_air T0) [ft/s]."""
SEA_LEVEL_DENSITY = SEA_LEVEL_PRESSURE_PSF / _R_T0
"""JSBSim's standard-day sea-level density ``StdDaySLdensity`` [slug/ft^3]."""
_R_AIR = _R_T0 / 518.67
"""JSBSim's gas constant of air ``Reng0`` [ft^2/(s^2 degR)]."""


def reynolds_number(vt_fps: Scalar, a_fps: Scalar, rho: Scalar, cbar_ft: float) -> Scalar:
    """JSBSim's ``aero/Re``: ``V cbar / nu``, the kinematic viscosity ``nu = mu / rho`` from
    Sutherland's law ``mu = 2.26969e-8 T^1.5 / (198.72 + T)`` at the temperature
    ``T = a^2 / (1.4 R)`` [degR] (``FGAtmosphere``, ``FGAuxiliary``)."""
    temperature = a_fps * a_fps / (GAMMA_AIR * _R_AIR)
    viscosity = 2.269690e-08 * bk.power(temperature, 1.5) / (198.72 + temperature)
    return vt_fps * cbar_ft * rho / viscosity


def _impact_pressure(mach: Scalar, pressure: Scalar) -> Scalar:
    """Pitot total minus static pressure (``FGAuxiliary::PitotTotalPressure``):
    isentropic below Mach 1, Rayleigh's normal-shock formula above."""
    g = GAMMA_AIR
    subsonic = pressure * bk.power(1 + (g - 1) / 2 * mach * mach, g / (g - 1))
    m = bk.where(mach > 1, mach, 1.0)  # the supersonic branch, finite everywhere
    coeff = (0.5 * (g + 1)) ** (g / (g - 1)) * ((g + 1) / (g - 1)) ** (1 / (g - 1))
    supersonic = pressure * coeff * bk.power(m, 2 * g / (g - 1)) / bk.power(
        2 * g / (g - 1) * m * m - 1, 1 / (g - 1))
    return bk.where(mach < 1, subsonic, supersonic) - pressure


def _mach_from_impact_pressure(qc: Scalar, pressure: Scalar) -> Scalar:
    """``FGAuxiliary::MachFromImpactPressure``: the isentropic inverse, refined above
    Mach 1 by its ten fixed-point steps of the Rayleigh formula."""
    g = GAMMA_AIR
    a, b = 2 / (g - 1), (g - 1) / g
    c, d = 2 / b, 1 / (g - 1)
    coeff = (0.5 * (g + 1)) ** (-0.25 * c) * (0.5 * (g + 1) / g) ** (-0.5 * d)
    ratio = qc / pressure + 1
    mach = bk.sqrt(a * (bk.power(ratio, b) - 1))
    m = mach
    for _ in range(10):  # above Mach 1 the steps stay above 1; the clamp keeps the
        m = bk.where(m > 1, m, 1.0)  # unused subsonic branch finite
        m = coeff * bk.sqrt(ratio * bk.power(1 - 1 / (c * m * m), d))
    return bk.where(mach > 1, m, mach)


def calibrated_airspeed_fps(mach: Scalar, pressure_psf: Scalar) -> Scalar:
    """JSBSim's calibrated airspeed ``velocities/vc-fps`` at Mach ``mach`` and static
    pressure ``pressure_psf`` (``FGAuxiliary::VcalibratedFromMach``)."""
    qc = _impact_pressure(mach, pressure_psf)
    return SEA_LEVEL_SOUND_SPEED_FPS * _mach_from_impact_pressure(qc, SEA_LEVEL_PRESSURE_PSF)


@dataclass(frozen=True)
class AxisFunctions:
    """The function trees of one aerodynamic axis (``name`` as in the file)."""

    name: str
    functions: tuple[Node, ...]
    at_cg: tuple[Node, ...] = ()


def air_properties(inp: AeroInput, b_ft: float, cbar_ft: float) -> dict[str, Scalar]:
    """The JSBSim air-data and rate properties at ``inp``, in JSBSim's units.

    Body rates relative to the air equal those relative to the Earth and to
    inertial space (no wind, non-rotating Earth); ``aero/alphadot-rad_sec`` and
    ``aero/betadot-rad_sec`` are 0 (steady flight); ``aero/h_b-cg-ft`` and
    ``aero/h_b-mac-ft`` are the altitude over the span (flat terrain at 0, the
    reference point's height above the c.g. neglected); the body velocity relative to
    the Earth (``velocities/u-fps`` ...) is the air-relative one (no wind). The Euler
    angles (``attitude/phi-rad``, ``attitude/roll-rad``, ..., ``attitude/heading-true-rad``
    in JSBSim's [0, 2 pi)) are those of ``inp.attitude`` when the model form gives one.
    Costlier air data are :func:`derived_air_properties`.
    """
    vt = inp.airspeed / FT
    qbar = inp.qbar / PSF
    ca_, sa = bk.cos(inp.alpha), bk.sin(inp.alpha)
    cb, sb = bk.cos(inp.beta), bk.sin(inp.beta)
    deg = 180.0 / math.pi
    h_b = inp.altitude / FT / b_ft
    props = {
        "aero/qbar-psf": qbar, "aero/alpha-rad": inp.alpha, "aero/alpha-deg": inp.alpha * deg,
        "aero/beta-rad": inp.beta, "aero/beta-deg": inp.beta * deg,
        "aero/mag-beta-rad": bk.fabs(inp.beta), "aero/mag-beta-deg": bk.fabs(inp.beta) * deg,
        "aero/bi2vel": b_ft / (2 * vt), "aero/ci2vel": cbar_ft / (2 * vt),
        "aero/alphadot-rad_sec": 0.0, "aero/betadot-rad_sec": 0.0,
        "aero/alphadot-deg_sec": 0.0, "aero/betadot-deg_sec": 0.0,
        "aero/h_b-cg-ft": h_b, "aero/h_b-mac-ft": h_b,
        "velocities/mach": inp.mach, "velocities/vt-fps": vt,
        "velocities/u-aero-fps": vt * ca_ * cb, "velocities/v-aero-fps": vt * sb,
        "velocities/w-aero-fps": vt * sa * cb,
        "position/h-sl-ft": inp.altitude / FT, "position/h-agl-ft": inp.altitude / FT,
        "atmosphere/rho-slugs_ft3": inp.density / (SLUG / FT**3),
        "atmosphere/a-fps": inp.speed_of_sound / FT,
        "velocities/vt-kts": inp.airspeed / KT,
    }
    for axis in "uvw":
        props[f"velocities/{axis}-fps"] = props[f"velocities/{axis}-aero-fps"]
    if inp.attitude is not None:
        props.update(_attitude_properties(inp))
    for axis, rate in (("p", inp.p), ("q", inp.q), ("r", inp.r)):
        for kind in ("aero-rad_sec", "rad_sec"):
            props[f"velocities/{axis}-{kind}"] = rate
        props[f"velocities/{axis}-aero-deg_sec"] = rate * deg
    return props


def _attitude_properties(inp: AeroInput) -> dict[str, Scalar]:
    """The Euler angles of ``inp.attitude`` (JSBSim's heading in [0, 2 pi))."""
    deg = 180.0 / math.pi
    phi, theta, psi = inp.attitude
    heading = bk.where(psi < 0, psi + 2 * math.pi, psi)
    props: dict[str, Scalar] = {"attitude/roll-rad": phi, "attitude/pitch-rad": theta,
                                "attitude/heading-true-rad": heading}
    for name, angle in (("phi", phi), ("theta", theta), ("psi", heading)):
        props[f"attitude/{name}-rad"] = angle
        props[f"attitude/{name}-deg"] = angle * deg
    return props


def _flight_path(inp: AeroInput) -> tuple[Scalar, ...]:
    """``(v_north, v_east, v_down [ft/s], gamma [rad], gamma [deg])`` of the air-relative
    velocity (no wind: the Earth-relative one) rotated by ``inp.attitude``."""
    vt = inp.airspeed / FT
    uvw = bk.vector(vt * bk.cos(inp.alpha) * bk.cos(inp.beta), vt * bk.sin(inp.beta),
                    vt * bk.sin(inp.alpha) * bk.cos(inp.beta))
    ned = bk.matvec(bk.transpose(dcm_from_euler(*inp.attitude)), uvw)
    north, east, down = (bk.component(ned, i) for i in range(3))
    gamma = bk.atan2(-down, bk.sqrt(north * north + east * east))
    return north, east, down, gamma, gamma * 180.0 / math.pi


def derived_air_properties(inp: AeroInput, cbar_ft: float
                           ) -> dict[str, Callable[[], Scalar]]:
    """Air data computed only when a function reads them, in JSBSim's units: the static
    pressure ``rho a^2 / 1.4`` (an ideal gas, as JSBSim's atmosphere), the calibrated
    airspeed (:func:`calibrated_airspeed_fps`), the equivalent airspeed ``sqrt(2 qbar /
    rho_SL)``, the Reynolds number (:func:`reynolds_number`) and, when the model form gives
    ``inp.attitude``, the NED velocity and flight path (``velocities/v-north-fps``,
    ``flight-path/gamma-rad``, ...; no wind)."""
    vt, qbar = inp.airspeed / FT, inp.qbar / PSF
    rho, a = inp.density / (SLUG / FT**3), inp.speed_of_sound / FT

    def pressure() -> Scalar:
        return rho * a * a / GAMMA_AIR

    def vc() -> Scalar:
        return calibrated_airspeed_fps(inp.mach, pressure())

    def ve() -> Scalar:
        return bk.sqrt(2 * qbar / SEA_LEVEL_DENSITY)

    out: dict[str, Callable[[], Scalar]] = {
        "atmosphere/P-psf": pressure, "velocities/vc-fps": vc,
        "velocities/vc-kts": lambda: vc() * FT / KT, "velocities/ve-fps": ve,
        "velocities/ve-kts": lambda: ve() * FT / KT,
        "aero/Re": lambda: reynolds_number(vt, a, rho, cbar_ft)}
    if inp.attitude is not None:
        path = functools.cache(lambda: _flight_path(inp))
        names = ("velocities/v-north-fps", "velocities/v-east-fps", "velocities/v-down-fps",
                 "flight-path/gamma-rad", "flight-path/gamma-deg")
        out.update({name: (lambda k=k: path()[k]) for k, name in enumerate(names)})
    return out


class LazyProperties(dict[str, Scalar]):
    """Property values by name, some computed on their first read (``lazy``: name ->
    function), so that costly air data cost nothing unless a function reads them."""

    def __init__(self, values: Mapping[str, Scalar],
                 lazy: Mapping[str, Callable[[], Scalar]]) -> None:
        super().__init__(values)
        self.lazy = lazy

    def __contains__(self, name: object) -> bool:
        return dict.__contains__(self, name) or name in self.lazy

    def __missing__(self, name: str) -> Scalar:
        if name not in self.lazy:
            raise KeyError(name)
        value = self[name] = self.lazy[name]()
        return value


class JSBSimAero:
    """Aerodynamics of a JSBSim aircraft (see the module docstring).

    Parameters
    ----------
    forces, moments : the force and moment axes with their functions
    force_axes : ``"wind"``, ``"stability"``, ``"body"`` or ``"axial_normal"``
    moment_axes : ``"body"``, ``"stability"`` or ``"wind"``
    definitions : property name -> ``<function>`` node defining it
    constants : property name -> value (metrics, declared properties) in JSBSim units
    control_properties : property read by the functions -> (control name, scale to
        the property's unit, absolute value?)
    setting_properties : property -> setting name
    b_ft, cbar_ft, area_ft2 : reference span, chord [ft] and area [ft^2]
    cg : default c.g. from the aerodynamic reference point, body axes [m]
    assumptions : the approximations made when the aircraft was imported (text)
    fcs : the flight-control chain giving the surface properties from the commands
        (:mod:`symfd.jsbsim.fcs`), or None: the surfaces are the controls
    engines : the propulsion whose ``properties(inp)`` (propeller thrust coefficient,
        induced velocity, ...) the functions may read, or None
    """

    def __init__(self, forces: tuple[AxisFunctions, ...], moments: tuple[AxisFunctions, ...],
                 force_axes: str, moment_axes: str, definitions: Mapping[str, Node],
                 constants: Mapping[str, float],
                 control_properties: Mapping[str, tuple[str, float, bool]],
                 setting_properties: Mapping[str, str], b_ft: float, cbar_ft: float,
                 area_ft2: float, cg: tuple[float, float, float],
                 assumptions: tuple[str, ...] = (), fcs: FlightControl | None = None,
                 engines: Any = None) -> None:
        self.forces = forces
        self.moments = moments
        self.force_axes = force_axes
        self.moment_axes = moment_axes
        self.definitions = MappingProxyType(dict(definitions))
        self.constants = MappingProxyType(dict(constants))
        self.control_properties = MappingProxyType(dict(control_properties))
        self.setting_properties = MappingProxyType(dict(setting_properties))
        self.b_ft, self.cbar_ft, self.area_ft2 = b_ft, cbar_ft, area_ft2
        self.cg = tuple(float(c) for c in cg)
        self.assumptions = tuple(assumptions)
        self.fcs = fcs
        self.engines = engines

    def properties(self, inp: AeroInput, engines: bool = True) -> dict[str, Scalar]:
        """The properties known before any function runs (air data, controls, settings,
        and unless ``engines`` is false the engine properties)."""
        props = LazyProperties(self.constants, derived_air_properties(inp, self.cbar_ft))
        props.update(air_properties(inp, self.b_ft, self.cbar_ft))
        props["aero/qbar-area"] = props["aero/qbar-psf"] * self.area_ft2
        props["aero/alpha-wing-rad"] = inp.alpha + self.constants.get("metrics/iw-rad", 0.0)
        for prop, (control, scale, magnitude) in self.control_properties.items():
            value = inp.controls[control] * scale
            props[prop] = bk.fabs(value) if magnitude else value
        for prop, setting in self.setting_properties.items():
            props[prop] = inp.settings[setting]
        if engines and self.engines is not None:
            props.update(self.engines.properties(inp))
        return props

    def _resolver(self, props: dict[str, Scalar], record: Trace | None = None) -> Any:
        pending: set[str] = set()

        def resolve(name: str, node: Node) -> Scalar:
            if name in props:
                return props[name]
            if self.fcs is not None and self.fcs.provides(name):
                props[name] = chain(name, node)
                return props[name]
            if name == CL_SQUARED:
                raise UnsupportedConstructError(f"{CL_SQUARED} in the lift", node.where,
                                           "an algebraic loop through the lift")
            if name not in self.definitions or name in pending:
                raise UnsupportedConstructError(f"property {name!r}", node.where)
            pending.add(name)
            props[name] = evaluate(self.definitions[name], resolve)
            pending.discard(name)
            return props[name]

        chain = self.fcs.resolver(resolve, record) if self.fcs is not None else None
        return resolve

    def property_value(self, inp: AeroInput, name: str,
                       overrides: Mapping[str, Scalar] | None = None) -> Scalar:
        """The value of property ``name`` at ``inp`` (JSBSim units), e.g. a surface
        position the flight-control chain computes from the commands."""
        return self.property_values(inp, (name,), overrides)[name]

    def property_values(self, inp: AeroInput, names: tuple[str, ...],
                        overrides: Mapping[str, Scalar] | None = None, engines: bool = True,
                        record: Trace | None = None) -> dict[str, Scalar]:
        """Name -> value of each property of ``names`` at ``inp`` in one evaluation of the
        chain; ``engines=False`` leaves the engine properties out (for the engines' own
        inputs, :mod:`symfd.jsbsim.engine_inputs`); ``record`` collects what the chain
        used."""
        props = self.properties(inp, engines)
        props.update(overrides or {})
        resolve = self._resolver(props, record)
        return {n: resolve(n, Node("property", {}, "<request>", 0, text=n)) for n in names}

    @staticmethod
    def _sum(nodes: tuple[Node, ...], resolve: Any) -> Scalar:
        total: Scalar = 0.0
        for node in nodes:
            total = total + evaluate(node, resolve)
        return total

    def native(self, inp: AeroInput, overrides: Mapping[str, Scalar] | None = None,
               record: Trace | None = None) -> dict[str, Scalar]:
        """Axis name -> summed function value (lbf or lbf ft), plus ``"<axis>@cg"`` sums.

        ``overrides`` replaces property values (e.g. JSBSim's own ``alphadot`` in a
        comparison); ``record`` collects what the flight-control chain used.
        """
        props = self.properties(inp)
        props.update(overrides or {})
        resolve = self._resolver(props, record)
        out: dict[str, Scalar] = {}
        lift_axes = ("LIFT", "Z") if self.force_axes in ("wind", "stability") else ()
        for axis in sorted(self.forces, key=lambda a: a.name not in lift_axes):
            if lift_axes and axis.name not in lift_axes:
                props.setdefault(CL_SQUARED, _cl_squared(out, lift_axes, props))
            out[axis.name] = self._sum(axis.functions, resolve)
            out[axis.name + "@cg"] = self._sum(axis.at_cg, resolve)
        if lift_axes:
            props.setdefault(CL_SQUARED, _cl_squared(out, lift_axes, props))
        for axis in self.moments:
            out[axis.name] = self._sum(axis.functions, resolve)
        return out

    def _frame_to_body(self, vec: tuple[Scalar, Scalar, Scalar], frame: str,
                       inp: AeroInput) -> tuple[Scalar, ...]:
        ca_, sa = bk.cos(inp.alpha), bk.sin(inp.alpha)
        x, y, z = vec
        if frame == "stability":
            return (ca_ * x - sa * z, y, sa * x + ca_ * z)
        if frame == "wind":
            cb, sb = bk.cos(inp.beta), bk.sin(inp.beta)
            return (ca_ * cb * x - ca_ * sb * y - sa * z, sb * x + cb * y,
                    sa * cb * x - sa * sb * y + ca_ * z)
        return (x, y, z)

    _FORCE_NAMES = {"wind": ("DRAG", "SIDE", "LIFT"), "stability": ("X", "Y", "Z"),
                    "body": ("X", "Y", "Z"), "axial_normal": ("AXIAL", "SIDE", "NORMAL")}
    _SIGNS = {"wind": (-1, 1, -1), "stability": (-1, 1, -1), "body": (1, 1, 1),
              "axial_normal": (-1, 1, -1)}

    def body_loads(self, inp: AeroInput, overrides: Mapping[str, Scalar] | None = None
                   ) -> tuple[tuple[Scalar, ...], tuple[Scalar, ...], tuple[Scalar, ...]]:
        """``(F_b [lbf] at the reference point, F_b [lbf] at the c.g., M_rp [lbf ft])``,
        body axes."""
        n = self.native(inp, overrides)
        names, signs = self._FORCE_NAMES[self.force_axes], self._SIGNS[self.force_axes]
        frame = "body" if self.force_axes == "axial_normal" else self.force_axes
        f = tuple(s * n.get(k, 0.0) for k, s in zip(names, signs, strict=True))
        f_cg = tuple(s * n.get(k + "@cg", 0.0) for k, s in zip(names, signs, strict=True))
        m = tuple(n.get(k, 0.0) for k in ("ROLL", "PITCH", "YAW"))
        return (self._frame_to_body(f, frame, inp), self._frame_to_body(f_cg, frame, inp),
                self._frame_to_body(m, self.moment_axes, inp))

    def evaluate(self, inp: AeroInput) -> AeroOutput:
        """Body-axis force [N] and moment about the c.g. [N m] (see the module docstring)."""
        force_rp, force_cg, moment_rp = self.body_loads(inp)
        f_rp = bk.vector(*(LBF * v for v in force_rp))
        force = f_rp + bk.vector(*(LBF * v for v in force_cg))
        cg = bk.vector(*(inp.cg[i] for i in range(3)))
        moment = bk.vector(*(LBF * FT * v for v in moment_rp)) - bk.cross(cg, f_rp)
        return AeroOutput(force=force, moment=moment, force_frame="body")


def _cl_squared(out: Mapping[str, Scalar], lift_axes: tuple[str, ...],
                props: Mapping[str, Scalar]) -> Scalar:
    """``(L / (qbar S))^2`` from the lift axis sums already in ``out``."""
    lift: Scalar = 0.0
    for name in lift_axes:
        lift = lift + out.get(name, 0.0) + out.get(name + "@cg", 0.0)
    return (lift / props["aero/qbar-area"]) ** 2
