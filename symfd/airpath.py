"""Air-path and flight-path angles from velocity components (sections 3.2.5, 3.4).

Functions take CasADi SX/MX/DM or floats/numpy alike (:mod:`symfd.backend`).
Numeric inputs where an angle is undefined (zero speed) raise
:class:`~symfd.errors.AirDataError`.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from symfd import backend as bk
from symfd.errors import AirDataError
from symfd.frames import T_y, T_z


def _check_speed(speed: Any, what: str) -> None:
    if bk.is_symbolic(speed):
        return
    arr = np.atleast_1d(bk.to_numpy(speed))
    bad = ~(arr > 0)
    if np.any(bad):
        raise AirDataError(f"{what} is {float(arr[bad][0]):g} m/s: the angles are undefined at "
                           "zero speed (expected a speed > 0)")


def air_data(u: bk.Scalar, v: bk.Scalar, w: bk.Scalar) -> tuple[Any, Any, Any]:
    """Airspeed V [m/s], angle of attack alpha [rad] and sideslip beta [rad].

    From the air-relative body-axis velocity [u, v, w] [m/s]:
    ``V = |[u, v, w]|``, ``alpha = atan2(w, u)``, ``beta = asin(v / V)`` (the
    angles of T_ab, eq. 3.19).
    """
    speed = bk.sqrt(u * u + v * v + w * w)
    _check_speed(speed, "airspeed")
    return speed, bk.atan2(w, u), bk.asin(v / speed)


def body_velocity(speed: bk.Scalar, alpha: bk.Scalar, beta: bk.Scalar) -> Any:
    """Body-axis components [u, v, w] of a velocity ``speed`` along x_a (inverse of eq. 3.18)."""
    t_ab = bk.matmul(T_z(beta), T_y(-alpha))
    return bk.matvec(bk.transpose(t_ab), bk.vector(speed, 0.0 * speed, 0.0 * speed))


def flight_path(v_north: bk.Scalar, v_east: bk.Scalar,
                v_down: bk.Scalar) -> tuple[Any, Any, Any]:
    """Speed V [m/s], heading chi [rad] and flight-path angle gamma [rad] (eq. 3.24-3.25).

    ``chi = atan2(V_E, V_N)`` (four-quadrant form of eq. 3.24) and
    ``gamma = -asin(V_D / V)``, positive climbing.
    """
    speed = bk.sqrt(v_north * v_north + v_east * v_east + v_down * v_down)
    _check_speed(speed, "speed")
    return speed, bk.atan2(v_east, v_north), -bk.asin(v_down / speed)


def aerodynamic_angles(phi: bk.Scalar, theta: bk.Scalar, psi: bk.Scalar, chi_a: bk.Scalar,
                       gamma_a: bk.Scalar) -> tuple[Any, Any, Any]:
    """``alpha_a, beta_a, mu_a`` [rad] from the frame identity of eq. 3.27.

    ``T_y(gamma_a) T_z(chi_a) T_Eb = T_x(mu_a) T_ab``: the left side is known
    from the attitude and the flight path; the right side's entries (1,2),
    (1,1)/(1,3) and (3,2)/(2,2) give the three angles.
    """
    from symfd.attitude import dcm_from_euler

    t_xb = bk.matmul(bk.matmul(T_y(gamma_a), T_z(chi_a)),
                     bk.transpose(dcm_from_euler(phi, theta, psi)))
    e = lambda i, j: bk.entry(t_xb, i, j)  # noqa: E731
    beta = bk.asin(e(0, 1))
    alpha = bk.atan2(e(0, 2), e(0, 0))
    mu = bk.atan2(-e(2, 1), e(1, 1))
    return alpha, beta, mu


def degrees(x: Any) -> Any:
    """Radians to degrees, for display at the edges."""
    return x * (180.0 / math.pi)


def true_airspeed_from_calibrated(cas: float, atmosphere: Any, altitude: float) -> float:
    """True airspeed [m/s] for a calibrated airspeed [m/s] at ``altitude`` [m] (subsonic).

    Compressible pitot relations with the US Standard Atmosphere's sea-level
    p0 and a0 (101325 Pa, 340.294 m/s): ``qc = p0 ((1 + 0.2 (CAS/a0)^2)^3.5 - 1)``,
    then ``M = sqrt(5 ((qc/p + 1)^(2/7) - 1))`` and ``TAS = M a`` with the
    pressure p and speed of sound a of ``atmosphere`` at ``altitude``.
    """
    from symfd.atmosphere import StandardAtmosphere1976

    sea_level = StandardAtmosphere1976().properties(0.0)
    p0, a0 = float(sea_level.pressure), float(sea_level.speed_of_sound)
    state = atmosphere.properties(altitude)
    qc = p0 * ((1.0 + 0.2 * (cas / a0) ** 2) ** 3.5 - 1.0)
    mach = math.sqrt(5.0 * ((qc / float(state.pressure) + 1.0) ** (2.0 / 7.0) - 1.0))
    return mach * float(state.speed_of_sound)
