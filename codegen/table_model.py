"""A small table-driven test aircraft: its aerodynamics are CasADi interpolants.

The business jet has no tables; this model makes the code generator emit
CasADi's linear and B-spline interpolants, so the C harness and the Python
round-trip tests cover them. The numbers are illustrative (a light twin).
"""

from __future__ import annotations

import math
from typing import Any

import casadi as ca
import numpy as np

from symfd import backend as bk
from symfd.aircraft import Aircraft, Control, Geometry, inertia_tensor
from symfd.aircraft.aero import AeroInput, AeroOutput
from symfd.aircraft.propulsion import ThrottleThrust

ALPHA = np.radians(np.linspace(-10.0, 20.0, 16))
"""Angle-of-attack grid of the tables [rad]."""


def _call(fun: ca.Function, x: Any) -> Any:
    out = fun(x)
    return out if bk.is_symbolic(out) else float(out)


class TableAero:
    """C_L(alpha) by B-spline, C_D(alpha) and C_m(alpha) by linear interpolation, plus
    linear control and damping terms; lift and drag in the stability frame."""

    def __init__(self, geometry: Geometry) -> None:
        self.geometry = geometry
        cl = 0.25 + 5.2 * ALPHA - 4.0 * np.maximum(ALPHA - math.radians(12.0), 0.0) ** 2
        cd = 0.03 + 0.06 * (cl - 0.2) ** 2
        cm = 0.02 - 0.9 * ALPHA
        self.cl = ca.interpolant("table_CL", "bspline", [ALPHA], cl)
        self.cd = ca.interpolant("table_CD", "linear", [ALPHA], cd)
        self.cm = ca.interpolant("table_Cm", "linear", [ALPHA], cm)

    def evaluate(self, inp: AeroInput) -> AeroOutput:
        g = self.geometry
        c = inp.controls
        qs = inp.qbar * g.S
        q_hat = inp.q * g.cbar / (2 * inp.airspeed)
        p_hat, r_hat = inp.p * g.b / (2 * inp.airspeed), inp.r * g.b / (2 * inp.airspeed)
        cl = _call(self.cl, inp.alpha) + 0.4 * c["elevator"]
        cd = _call(self.cd, inp.alpha)
        cm = _call(self.cm, inp.alpha) - 1.1 * c["elevator"] - 12.0 * q_hat
        cy = -0.6 * inp.beta + 0.15 * c["rudder"]
        cl_roll = -0.08 * inp.beta - 0.45 * p_hat + 0.1 * r_hat + 0.12 * c["aileron"]
        cn = 0.09 * inp.beta - 0.12 * r_hat - 0.07 * c["rudder"]
        return AeroOutput(force=bk.vector(-cd * qs, cy * qs, -cl * qs),
                          moment=bk.vector(cl_roll * qs * g.b, cm * qs * g.cbar, cn * qs * g.b),
                          force_frame="stability",
                          coefficients={"CL": cl, "CD": cd, "Cm": cm})


def table_aircraft() -> Aircraft:
    """The table-driven test aircraft (in memory; reference condition 1500 m, 70 m/s)."""
    geometry = Geometry(S=16.0, b=12.0, cbar=1.4)
    controls = (Control("elevator", "rad", -0.4, 0.4, "elevator, positive trailing edge down"),
                Control("aileron", "rad", -0.35, 0.35, "aileron, positive rolls right"),
                Control("rudder", "rad", -0.4, 0.4, "rudder, positive trailing edge left"),
                Control("throttle", "-", 0.0, 1.0, "throttle fraction"))
    return Aircraft(
        name="tablejet", mass=1800.0, inertia=inertia_tensor(2500.0, 3500.0, 5500.0, 150.0),
        geometry=geometry, controls=controls, settings=(), aero=TableAero(geometry),
        propulsion=ThrottleThrust(max_thrust=6000.0, density_exponent=0.8,
                                  reference_density=1.225, throttle="throttle"),
        trim_effectors=("elevator", "throttle"),
        limits={"alpha": (math.radians(-8.0), math.radians(18.0))},
        reference_condition={"altitude": 1500.0, "airspeed": 70.0})
