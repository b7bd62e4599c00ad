"""Aerodynamic model of the business jet of Stengel's FLIGHT program.

Source: R. F. Stengel, *FLIGHT -- 6-DOF Trim, Linear Model, and Flight Path
Simulation* (MATLAB, 1993-2008), function ``AeroModel.m``, "Aerodynamic
Coefficients of the Aircraft, Thrust Model, and Geometric and Inertial
Properties", presented in Stengel, *Aircraft Equations of Motion - 2*, MAE 331,
2014 (``../shared/seeds/000_e51559957f0f6a74.txt``), whose control vector is
(elevator, aileron, rudder, throttle, asymmetric spoiler, flap, stabilator).

The numbers are not in this module: the coefficient values are the
``[aero.parameters]`` of ``symfd/data/bizjet.toml`` and the planform data its
``[geometry.extras]``. The equations, with ``M`` the Mach number, ``V`` the
airspeed and rates in rad/s:

Mach factors, normalised to test condition B (M = 0.1734)::

    PrFac = 1 / (sqrt(1 - M^2) k_prandtl)
    F(AR, Lambda, k) = 1 / ((1 + sqrt(1 + (AR / (2 cos Lambda))^2 (1 - M^2 cos Lambda))) k)
    WM = F(AR_w, sweep_w, k_wing),  HTM = F(AR_h, sweep_h, k_htail),
    VTM = F(AR_v, sweep_v, k_vtail)                     (modified Helmbold equation)

Longitudinal::

    C_L = CL0 + (CLa alpha + CLq (cbar/2V) q + CLdS dS + CLdE dE) WM
    C_D = CD0 PrFac + epsilon C_L^2
    C_m = Cm0 + (Cma alpha + Cmq (cbar/2V) q + CmdS dS + CmdE dE) HTM

Lateral-directional, with t = (1 + 3 taper_w) / (12 (1 + taper_w))::

    C_Y = (CYb beta + CYdR dR) VTM + (CYdA dA + CYdAS dAS) WM
    C_n = (Cnb beta + CndR dR) VTM + Cnr r + Cnp p + (CndA dA + CndAS dAS) WM
    C_l = (Clb beta + CldR dR) VTM + Clr r + Clp p + (CldA dA + CldAS dAS) WM
    Cnp = C_L t (b/2V)
    Cnr = (-2 (l_vt/b) Cnb VTM + Cnr_CL2 C_L^2) (b/2V)
    Clp = -CLa t (b/2V)                                  (no Mach factor)
    Clr = C_L t ((M cos sweep_w)^2 - 2) / ((M cos sweep_w)^2 - 1) (b/2V)

Body-axis force coefficients: ``C_X = -C_D cos alpha + C_L sin alpha``,
``C_Z = -C_D sin alpha - C_L cos alpha``; forces ``qbar S [C_X, C_Y, C_Z]``,
moments ``qbar S [b C_l, cbar C_m, b C_n]``. Thrust is not part of this model
(it is the aircraft's :class:`~symfd.aircraft.propulsion.ThrottleThrust`).

Configuration. Each coefficient is ``base + gear * gear_increments +
symmetric_spoiler * spoiler_increments + flap_on * flap_increments`` with
``flap_on = 1`` where the flap deflection ``dF >= flap_threshold`` (0.65 rad, the
38 deg flap) and 0 elsewhere, and ``epsilon`` replaced by ``epsilon_flap`` where
the flap is on, as in FLIGHT. The settings ``gear`` (0 up, 1 down) and
``symmetric_spoiler`` (0 closed, 1 deployed) are 0 or 1 in FLIGHT; values in
between interpolate linearly (an extension, not in FLIGHT). As in FLIGHT, the
flap-corrected ``CLa`` and ``Cnb`` also enter ``Clp`` and ``Cnr``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from types import MappingProxyType
from typing import TYPE_CHECKING, Any

import numpy as np

from symfd import backend as bk
from symfd.aircraft.aero import AeroInput, AeroOutput
from symfd.aircraft.damping import clp_hat_tapered_wing, cnr_hat_vertical_tail, per_rate
from symfd.backend import Scalar
from symfd.errors import AircraftError, ModelError

if TYPE_CHECKING:
    from symfd.aircraft import Geometry

__all__ = [
    "BizjetAero",
    "COEFFICIENTS",
    "CONTROLS",
    "SETTINGS",
    "GEOMETRY_EXTRAS",
    "prandtl_factor",
    "helmbold_factor",
]

CONTROLS: tuple[str, ...] = (
    "elevator", "aileron", "rudder", "throttle", "spoiler", "flap", "stabilator",
)
"""Control names, in FLIGHT's order u(1)..u(7). ``spoiler`` is the asymmetric spoiler."""

SETTINGS: tuple[str, ...] = ("gear", "symmetric_spoiler")
"""Configuration settings: gear (0 up, 1 down), symmetric spoiler (0 closed, 1 deployed)."""

GEOMETRY_EXTRAS: Mapping[str, str] = MappingProxyType(
    {
        "AR_w": "wing aspect ratio [-]",
        "taper_w": "wing taper ratio [-]",
        "sweep_w": "wing quarter-chord sweep [rad]",
        "AR_h": "horizontal tail aspect ratio [-]",
        "sweep_h": "horizontal tail quarter-chord sweep [rad]",
        "AR_v": "vertical tail aspect ratio [-]",
        "sweep_v": "vertical tail quarter-chord sweep [rad]",
        "l_vt": "vertical tail length, c.m. to fin [m]",
    }
)
"""Geometry extras the model reads -> meaning [unit]."""

COEFFICIENTS: Mapping[str, str] = MappingProxyType(
    {
        "CL0": "lift coefficient at alpha = 0 [-]",
        "CLa": "lift slope [1/rad]",
        "CLq": "lift due to normalised pitch rate q cbar/2V [-]",
        "CLdS": "lift due to stabilator [1/rad]",
        "CLdE": "lift due to elevator [1/rad]",
        "CD0": "parasite drag coefficient [-]",
        "epsilon": "induced-drag factor [-]",
        "Cm0": "pitching moment coefficient at alpha = 0 [-]",
        "Cma": "static stability [1/rad]",
        "Cmq": "pitch damping per q cbar/2V (pitch rate + alpha rate) [-]",
        "CmdS": "pitching moment due to stabilator [1/rad]",
        "CmdE": "pitching moment due to elevator [1/rad]",
        "CYb": "side-force slope [1/rad]",
        "CYdR": "side force due to rudder [1/rad]",
        "CYdA": "side force due to aileron [1/rad]",
        "CYdAS": "side force due to asymmetric spoiler [1/rad]",
        "Cnb": "directional stability [1/rad]",
        "CndR": "yawing moment due to rudder [1/rad]",
        "CndA": "yawing moment due to aileron [1/rad]",
        "CndAS": "yawing moment due to asymmetric spoiler [1/rad]",
        "Cnr_CL2": "factor of C_L^2 in the yaw damping per r b/2V [-]",
        "Clb": "dihedral effect [1/rad]",
        "CldR": "rolling moment due to rudder [1/rad]",
        "CldA": "rolling moment due to aileron [1/rad]",
        "CldAS": "rolling moment due to asymmetric spoiler [1/rad]",
    }
)
"""Aerodynamic coefficients of ``[aero.parameters]`` that configuration increments may change."""

_FACTORS: Mapping[str, str] = MappingProxyType(
    {
        "k_prandtl": "normalisation of the Prandtl factor (1 at M = 0.1734) [-]",
        "k_wing": "normalisation of the wing Helmbold factor [-]",
        "k_htail": "normalisation of the horizontal-tail Helmbold factor [-]",
        "k_vtail": "normalisation of the vertical-tail Helmbold factor [-]",
        "flap_threshold": "flap deflection from which the flap corrections apply [rad]",
        "epsilon_flap": "induced-drag factor with the flap down, replaces epsilon [-]",
    }
)

INCREMENT_TABLES: tuple[str, ...] = ("gear_increments", "spoiler_increments", "flap_increments")
"""Sub-tables of ``[aero.parameters]``: coefficient -> increment for gear down, symmetric
spoiler deployed, flap at or beyond ``flap_threshold``. Coefficients not listed: 0."""


def prandtl_factor(mach: Scalar, k: float) -> Scalar:
    """FLIGHT's Prandtl factor ``PrFac = 1 / (sqrt(1 - M^2) k)`` [-].

    Parameters
    ----------
    mach : Mach number M [-]
    k : normalisation constant (1.015 makes PrFac = 1 at M = 0.1734) [-]
    """
    return 1 / (bk.sqrt(1 - mach**2) * k)


def helmbold_factor(mach: Scalar, aspect_ratio: float, sweep: float, k: float) -> Scalar:
    """FLIGHT's modified Helmbold Mach factor of a lifting surface [-].

    ``F = 1 / ((1 + sqrt(1 + (AR / (2 cos L))^2 (1 - M^2 cos L))) k)``: note
    ``cos L`` (not ``cos^2 L``) multiplying ``M^2``, as in ``AeroModel.m``.

    Parameters
    ----------
    mach : Mach number M [-]
    aspect_ratio : AR of the surface [-]
    sweep : quarter-chord sweep L [rad]
    k : normalisation constant (F = 1 at M = 0.1734) [-]
    """
    c = math.cos(sweep)
    return 1 / ((1 + bk.sqrt(1 + (aspect_ratio / (2 * c)) ** 2 * (1 - mach**2 * c))) * k)


def _unknown_and_missing(given: Mapping[str, Any], expected: list[str]) -> tuple[list, list]:
    return sorted(set(given) - set(expected)), [n for n in expected if n not in given]


class BizjetAero:
    """The FLIGHT business-jet aerodynamic model (equations in the module docstring).

    Parameters
    ----------
    geometry : reference geometry; its extras must hold :data:`GEOMETRY_EXTRAS`
    parameters : ``[aero.parameters]``: every name of :data:`COEFFICIENTS` plus
        ``k_prandtl``, ``k_wing``, ``k_htail``, ``k_vtail``, ``flap_threshold``
        [rad] and ``epsilon_flap``; optional sub-tables ``gear_increments``,
        ``spoiler_increments``, ``flap_increments`` (coefficient -> increment)

    Raises
    ------
    AircraftError
        Missing or unknown parameter, unknown increment name, missing or
        non-physical geometry extra.
    """

    required_controls: tuple[str, ...] = CONTROLS
    required_settings: tuple[str, ...] = SETTINGS

    def __init__(self, geometry: Geometry, parameters: Mapping[str, Any]) -> None:
        self.geometry = geometry
        self._read_geometry(geometry)
        self.parameters = MappingProxyType(self._checked_parameters(parameters))
        self.increments = MappingProxyType(
            {name: MappingProxyType(self._checked_increments(parameters, name))
             for name in INCREMENT_TABLES}
        )

    # --- construction ------------------------------------------------------------------------

    def _read_geometry(self, geometry: Geometry) -> None:
        unknown, missing = _unknown_and_missing(geometry.extras, list(GEOMETRY_EXTRAS))
        if missing:
            raise AircraftError(
                f"field 'geometry.extras': missing {missing} needed by BizjetAero; "
                f"expected {list(GEOMETRY_EXTRAS)}"
            )
        x = geometry.extras
        for name in ("AR_w", "AR_h", "AR_v", "l_vt"):
            if not x[name] > 0:
                raise AircraftError(
                    f"field 'geometry.extras.{name}': expected a positive value, got {x[name]!r}"
                )
        if not 0 < x["taper_w"] <= 1:
            raise AircraftError(
                f"field 'geometry.extras.taper_w': expected 0 < taper <= 1, got {x['taper_w']!r}"
            )
        for name in ("sweep_w", "sweep_h", "sweep_v"):
            if not abs(x[name]) < math.pi / 2:
                raise AircraftError(
                    f"field 'geometry.extras.{name}': expected |sweep| < pi/2 rad, "
                    f"got {x[name]!r} rad"
                )
        self.extras = MappingProxyType({name: float(x[name]) for name in GEOMETRY_EXTRAS})

    @staticmethod
    def _checked_parameters(parameters: Mapping[str, Any]) -> dict[str, float]:
        expected = list(COEFFICIENTS) + list(_FACTORS)
        scalars = {k: v for k, v in parameters.items() if k not in INCREMENT_TABLES}
        unknown, missing = _unknown_and_missing(scalars, expected)
        if unknown or missing:
            raise AircraftError(
                f"field 'aero.parameters': expected exactly {expected} and optional tables "
                f"{list(INCREMENT_TABLES)}, got unknown {unknown} and missing {missing}"
            )
        for name, value in scalars.items():
            if isinstance(value, (Mapping, bool)):
                raise AircraftError(
                    f"field 'aero.parameters.{name}': expected a number, got {value!r}"
                )
        return {name: float(scalars[name]) for name in expected}

    @staticmethod
    def _checked_increments(parameters: Mapping[str, Any], table: str) -> dict[str, float]:
        given = parameters.get(table, {})
        if not isinstance(given, Mapping):
            raise AircraftError(
                f"field 'aero.parameters.{table}': expected a table of increments, got {given!r}"
            )
        unknown = sorted(set(given) - set(COEFFICIENTS))
        if unknown:
            raise AircraftError(
                f"field 'aero.parameters.{table}': unknown coefficient(s) {unknown}; "
                f"expected names among {list(COEFFICIENTS)}"
            )
        return {name: float(value) for name, value in given.items()}

    # --- evaluation --------------------------------------------------------------------------

    def mach_factors(self, mach: Scalar) -> dict[str, Scalar]:
        """PrFac, WM (wing), HTM (horizontal tail), VTM (vertical tail) at Mach ``mach`` [-]."""
        p, x = self.parameters, self.extras
        return {
            "PrFac": prandtl_factor(mach, p["k_prandtl"]),
            "WM": helmbold_factor(mach, x["AR_w"], x["sweep_w"], p["k_wing"]),
            "HTM": helmbold_factor(mach, x["AR_h"], x["sweep_h"], p["k_htail"]),
            "VTM": helmbold_factor(mach, x["AR_v"], x["sweep_v"], p["k_vtail"]),
        }

    @staticmethod
    def _controls(inp: AeroInput) -> dict[str, Scalar]:
        missing = [n for n in CONTROLS if n not in inp.controls]
        if missing:
            raise ModelError(
                f"BizjetAero: controls {missing} missing from the inputs; expected "
                f"{list(CONTROLS)}, got {sorted(inp.controls)}"
            )
        return {n: inp.controls[n] for n in CONTROLS}

    @staticmethod
    def _setting(inp: AeroInput, name: str) -> Scalar:
        try:
            value = inp.settings[name]
        except KeyError:
            raise ModelError(
                f"BizjetAero: setting {name!r} missing from the inputs; expected {list(SETTINGS)}, "
                f"got {sorted(inp.settings)}"
            ) from None
        if not bk.is_symbolic(value):
            arr = np.asarray(value, dtype=float)
            if np.any((arr < 0) | (arr > 1)):
                raise ModelError(
                    f"BizjetAero: setting {name!r}: expected a value in [0, 1], got {value!r}"
                )
        return value

    def configuration(self, inp: AeroInput, flap: Scalar) -> dict[str, Scalar]:
        """Weights of the increment tables: gear, symmetric spoiler, flap-on indicator [-]."""
        flap_on = bk.where(flap >= self.parameters["flap_threshold"], 1.0, 0.0)
        return {
            "gear_increments": self._setting(inp, "gear"),
            "spoiler_increments": self._setting(inp, "symmetric_spoiler"),
            "flap_increments": flap_on,
        }

    def effective_coefficients(self, weights: Mapping[str, Scalar]) -> dict[str, Scalar]:
        """Coefficients of :data:`COEFFICIENTS` with the configuration increments applied."""
        coefficients: dict[str, Scalar] = {}
        for name in COEFFICIENTS:
            value: Scalar = self.parameters[name]
            for table, weight in weights.items():
                increment = self.increments[table].get(name, 0.0)
                if increment != 0.0:
                    value = value + weight * increment
            coefficients[name] = value
        p = self.parameters
        flap_on = weights["flap_increments"]
        coefficients["epsilon"] = coefficients["epsilon"] + flap_on * (
            p["epsilon_flap"] - p["epsilon"]
        )
        return coefficients

    def coefficient_values(self, inp: AeroInput) -> dict[str, Scalar]:
        """C_L, C_D, C_m, C_Y, C_l, C_n, C_X, C_Z [-] at ``inp`` (rate terms included)."""
        u = self._controls(inp)
        c = self.effective_coefficients(self.configuration(inp, u["flap"]))
        f = self.mach_factors(inp.mach)
        g, x = self.geometry, self.extras
        V, alpha, beta = inp.airspeed, inp.alpha, inp.beta
        q_hat = per_rate(inp.q, g.cbar, V)  # q cbar / 2V [rad]
        half_span_time = per_rate(1.0, g.b, V)  # b / 2V [s]
        taper_term = (1 + 3 * x["taper_w"]) / (12 * (1 + x["taper_w"]))

        CL = c["CL0"] + (
            c["CLa"] * alpha + c["CLq"] * q_hat + c["CLdS"] * u["stabilator"]
            + c["CLdE"] * u["elevator"]
        ) * f["WM"]
        CD = c["CD0"] * f["PrFac"] + c["epsilon"] * CL**2
        Cm = c["Cm0"] + (
            c["Cma"] * alpha + c["Cmq"] * q_hat + c["CmdS"] * u["stabilator"]
            + c["CmdE"] * u["elevator"]
        ) * f["HTM"]
        CY = (c["CYb"] * beta + c["CYdR"] * u["rudder"]) * f["VTM"] + (
            c["CYdA"] * u["aileron"] + c["CYdAS"] * u["spoiler"]
        ) * f["WM"]

        Cnp = CL * taper_term * half_span_time
        Cnr = (
            cnr_hat_vertical_tail(c["Cnb"] * f["VTM"], x["l_vt"], g.b) + c["Cnr_CL2"] * CL**2
        ) * half_span_time
        Cn = (
            (c["Cnb"] * beta + c["CndR"] * u["rudder"]) * f["VTM"] + Cnr * inp.r + Cnp * inp.p
            + (c["CndA"] * u["aileron"] + c["CndAS"] * u["spoiler"]) * f["WM"]
        )

        mc2 = (inp.mach * math.cos(x["sweep_w"])) ** 2
        Clp = clp_hat_tapered_wing(c["CLa"], x["taper_w"]) * half_span_time
        Clr = CL * taper_term * (mc2 - 2) / (mc2 - 1) * half_span_time
        Cl = (
            (c["Clb"] * beta + c["CldR"] * u["rudder"]) * f["VTM"] + Clr * inp.r + Clp * inp.p
            + (c["CldA"] * u["aileron"] + c["CldAS"] * u["spoiler"]) * f["WM"]
        )

        ca_, sa_ = bk.cos(alpha), bk.sin(alpha)
        CX = -CD * ca_ + CL * sa_
        CZ = -CD * sa_ - CL * ca_
        return {"CL": CL, "CD": CD, "Cm": Cm, "CY": CY, "Cl": Cl, "Cn": Cn, "CX": CX, "CZ": CZ}

    def evaluate(self, inp: AeroInput) -> AeroOutput:
        """Body-axis aerodynamic force [N] and moment about the c.m. [N m]; no thrust."""
        k = self.coefficient_values(inp)
        g = self.geometry
        qs = inp.qbar * g.S
        force = bk.vector(qs * k["CX"], qs * k["CY"], qs * k["CZ"])
        moment = bk.vector(qs * g.b * k["Cl"], qs * g.cbar * k["Cm"], qs * g.b * k["Cn"])
        return AeroOutput(force=force, moment=moment, force_frame="body", coefficients=k)
