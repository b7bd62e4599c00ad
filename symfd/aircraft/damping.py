"""Estimates of aerodynamic damping derivatives and their unit conversions.

All formulas are from R. Stengel, *Aircraft Equations of Motion - 2*, MAE 331
lecture notes, Princeton, 2014, "Aerodynamic Damping" (the seed text
``../shared/seeds/000_e51559957f0f6a74.txt``), which cites NACA-TR-1098 (1952)
and NACA-TR-1052 (1951); page numbers below are the slide numbers of the notes.

Notation. Rate derivatives come in two forms:

- per *normalised* rate (hat), dimensionless: ``C_mq_hat = dC_m/d(q cbar/2V)``,
  ``C_lp_hat = dC_l/d(p b/2V)``, ``C_nr_hat = dC_n/d(r b/2V)``;
- per rate [1/(rad/s)] = [s/rad]: ``C_mq = dC_m/dq = (cbar/2V) C_mq_hat``.

Slide 27: the equations of motion need the dimensional derivative
``dM/dq = C_mq_hat (rho V S cbar^2 / 4)`` [N m s/rad], and likewise
``dL/dp = C_lp_hat (rho V S b^2 / 4)``, ``dN/dr = C_nr_hat (rho V S b^2 / 4)``
(slides 28, 30).

The functions accept floats, numpy arrays and CasADi expressions.
"""

from __future__ import annotations

import math

from symfd.backend import Scalar

__all__ = [
    "clq_horizontal_tail",
    "cmq_horizontal_tail",
    "cmq_hat_horizontal_tail",
    "clp_hat_tapered_wing",
    "clp_hat_triangular_wing",
    "clp_hat_tapered_vertical_tail",
    "clp_hat_tapered_horizontal_tail",
    "cnr_hat_vertical_tail",
    "cnr_hat_wing",
    "per_rate",
    "per_normalised_rate",
    "moment_rate_derivative",
    "dM_dq",
    "dL_dp",
    "dN_dr",
]


def _taper_factor(taper: Scalar) -> Scalar:
    """(1 + 3 lambda)/(1 + lambda), the taper term of the roll-damping strip integral."""
    return (1 + 3 * taper) / (1 + taper)


# --- pitch damping (slides 24-27) ----------------------------------------------------------


def clq_horizontal_tail(CLa_ht: Scalar, l_ht: Scalar, V: Scalar) -> Scalar:
    """Lift due to pitch rate of the horizontal tail, per rad/s (slide 25).

    ``C_Lq_ht = (dC_L_ht/dalpha)_aircraft (l_ht / V)``

    Parameters
    ----------
    CLa_ht : lift slope of the horizontal tail referenced to the wing area S [1/rad]
    l_ht : distance of the horizontal tail's centre of pressure behind the c.m. [m]
    V : airspeed [m/s]

    Returns
    -------
    C_Lq of the tail [s/rad]
    """
    return CLa_ht * l_ht / V


def cmq_horizontal_tail(CLa_ht: Scalar, l_ht: Scalar, cbar: Scalar, V: Scalar) -> Scalar:
    """Pitching moment due to pitch rate of the horizontal tail, per rad/s (slide 26).

    ``C_mq_ht = -(dC_L_ht/dalpha) (l_ht/cbar)^2 (cbar/V)``

    Parameters
    ----------
    CLa_ht : lift slope of the horizontal tail referenced to the wing area S [1/rad]
    l_ht : tail length, c.m. to tail centre of pressure [m]
    cbar : mean aerodynamic chord [m]
    V : airspeed [m/s]

    Returns
    -------
    C_mq of the tail [s/rad]
    """
    return -CLa_ht * (l_ht / cbar) ** 2 * (cbar / V)


def cmq_hat_horizontal_tail(CLa_ht: Scalar, l_ht: Scalar, cbar: Scalar) -> Scalar:
    """Pitch damping of the horizontal tail per normalised pitch rate (slide 26).

    ``C_mq_hat_ht = dC_m_ht / d(q cbar/2V) = -2 (dC_L_ht/dalpha) (l_ht/cbar)^2``

    Parameters
    ----------
    CLa_ht : lift slope of the horizontal tail referenced to the wing area S [1/rad]
    l_ht : tail length, c.m. to tail centre of pressure [m]
    cbar : mean aerodynamic chord [m]

    Returns
    -------
    C_mq_hat of the tail [-]
    """
    return -2 * CLa_ht * (l_ht / cbar) ** 2


# --- roll damping (slides 28-29) -----------------------------------------------------------


def clp_hat_tapered_wing(CLa: Scalar, taper: Scalar) -> Scalar:
    """Roll damping of a tapered wing per normalised roll rate (slide 28).

    ``(C_lp_hat)_wing = -(C_Lalpha / 12) (1 + 3 lambda)/(1 + lambda)``

    Parameters
    ----------
    CLa : wing lift slope [1/rad]
    taper : taper ratio lambda = tip chord / root chord [-]

    Returns
    -------
    C_lp_hat of the wing [-]
    """
    return -CLa / 12 * _taper_factor(taper)


def clp_hat_triangular_wing(AR: Scalar) -> Scalar:
    """Roll damping of a thin triangular (delta) wing per normalised roll rate (slide 28).

    ``(C_lp_hat)_wing = -pi AR / 32``

    Parameters
    ----------
    AR : aspect ratio b^2/S [-]

    Returns
    -------
    C_lp_hat of the wing [-]
    """
    return -math.pi * AR / 32


def clp_hat_tapered_vertical_tail(
    CYb_vt: Scalar, S_vt: Scalar, S: Scalar, taper: Scalar
) -> Scalar:
    """Roll damping of a tapered vertical tail per normalised roll rate (slide 29).

    ``(C_lp_hat)_vt = -(C_Ybeta_vt / 12) (S_vt / S) (1 + 3 lambda)/(1 + lambda)``

    As in the seed, ``CYb_vt`` plays the part of the fin's lift slope; the result
    is damping (negative) for a positive value, so pass the magnitude of the fin's
    side-force slope.

    Parameters
    ----------
    CYb_vt : side-force slope of the vertical tail referenced to its own area [1/rad]
    S_vt : vertical tail area [m^2]
    S : wing reference area [m^2]
    taper : taper ratio of the vertical tail [-]

    Returns
    -------
    C_lp_hat of the vertical tail [-]
    """
    return -CYb_vt / 12 * (S_vt / S) * _taper_factor(taper)


def clp_hat_tapered_horizontal_tail(
    CLa_ht: Scalar, S_ht: Scalar, S: Scalar, taper: Scalar
) -> Scalar:
    """Roll damping of a tapered horizontal tail per normalised roll rate (slide 29).

    ``(C_lp_hat)_ht = -(C_Lalpha_ht / 12) (S_ht / S) (1 + 3 lambda)/(1 + lambda)``

    Parameters
    ----------
    CLa_ht : lift slope of the horizontal tail referenced to its own area [1/rad]
    S_ht : horizontal tail area [m^2]
    S : wing reference area [m^2]
    taper : taper ratio of the horizontal tail [-]

    Returns
    -------
    C_lp_hat of the horizontal tail [-]
    """
    return -CLa_ht / 12 * (S_ht / S) * _taper_factor(taper)


# --- yaw damping (slides 30-31) ------------------------------------------------------------


def cnr_hat_vertical_tail(Cnb_vt: Scalar, l_vt: Scalar, b: Scalar) -> Scalar:
    """Yaw damping of the vertical tail per normalised yaw rate (slide 31).

    ``(C_nr_hat)_vt = dC_n_vt / d(r b/2V) = -2 (C_nbeta)_vt (l_vt / b)``

    Parameters
    ----------
    Cnb_vt : directional stability contributed by the vertical tail [1/rad]
    l_vt : vertical tail length, c.m. to fin centre of pressure [m]
    b : wing span [m]

    Returns
    -------
    C_nr_hat of the vertical tail [-]
    """
    return -2 * Cnb_vt * (l_vt / b)


def cnr_hat_wing(k0: Scalar, k1: Scalar, CL: Scalar, CD_parasite: Scalar) -> Scalar:
    """Yaw damping of the wing per normalised yaw rate (slide 31).

    ``(C_nr_hat)_wing = k0 C_L^2 + k1 C_D,parasite,wing``

    Parameters
    ----------
    k0, k1 : factors depending on aspect ratio and sweep (NACA-TR-1098) [-]
    CL : lift coefficient [-]
    CD_parasite : parasite drag coefficient of the wing [-]

    Returns
    -------
    C_nr_hat of the wing [-]
    """
    return k0 * CL**2 + k1 * CD_parasite


# --- conversions (slides 27, 28, 30) ---------------------------------------------------------


def per_rate(c_hat: Scalar, length: Scalar, V: Scalar) -> Scalar:
    """Convert a derivative per normalised rate to one per rad/s (slide 27).

    ``C_q = (length / 2V) C_q_hat``, with ``length`` = cbar for pitch rate and b for
    roll and yaw rates.

    Parameters
    ----------
    c_hat : derivative per normalised rate [-]
    length : reference length of the normalisation, cbar or b [m]
    V : airspeed [m/s]

    Returns
    -------
    derivative per rad/s [s/rad]
    """
    return c_hat * length / (2 * V)


def per_normalised_rate(c_rate: Scalar, length: Scalar, V: Scalar) -> Scalar:
    """Convert a derivative per rad/s to one per normalised rate; inverse of :func:`per_rate`.

    ``C_q_hat = (2V / length) C_q`` (slide 27)

    Parameters
    ----------
    c_rate : derivative per rad/s [s/rad]
    length : reference length of the normalisation, cbar or b [m]
    V : airspeed [m/s]

    Returns
    -------
    derivative per normalised rate [-]
    """
    return c_rate * 2 * V / length


def moment_rate_derivative(
    c_hat: Scalar, density: Scalar, V: Scalar, S: Scalar, length: Scalar
) -> Scalar:
    """Dimensional moment derivative with respect to a body rate (slides 27, 28, 30).

    ``d(moment)/d(rate) = C_hat (length/2V) (rho V^2/2) S length = C_hat rho V S length^2 / 4``

    Parameters
    ----------
    c_hat : moment-coefficient derivative per normalised rate [-]
    density : air density rho [kg/m^3]
    V : airspeed [m/s]
    S : reference area [m^2]
    length : reference length of both the moment and the rate normalisation [m]

    Returns
    -------
    derivative [N m s/rad]
    """
    return c_hat * density * V * S * length**2 / 4


def dM_dq(Cmq_hat: Scalar, density: Scalar, V: Scalar, S: Scalar, cbar: Scalar) -> Scalar:
    """Pitching moment per pitch rate [N m s/rad] (slide 27).

    ``dM/dq = C_mq_hat rho V S cbar^2 / 4``
    """
    return moment_rate_derivative(Cmq_hat, density, V, S, cbar)


def dL_dp(Clp_hat: Scalar, density: Scalar, V: Scalar, S: Scalar, b: Scalar) -> Scalar:
    """Rolling moment per roll rate [N m s/rad] (slide 28).

    ``dL/dp = C_lp_hat rho V S b^2 / 4``
    """
    return moment_rate_derivative(Clp_hat, density, V, S, b)


def dN_dr(Cnr_hat: Scalar, density: Scalar, V: Scalar, S: Scalar, b: Scalar) -> Scalar:
    """Yawing moment per yaw rate [N m s/rad] (slide 30).

    ``dN/dr = C_nr_hat rho V S b^2 / 4``
    """
    return moment_rate_derivative(Cnr_hat, density, V, S, b)
