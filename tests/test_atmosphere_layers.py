"""The US76 layer selection: one power law and one exponential per evaluation, the same values.

The reference is the closed form of each layer written out here independently (US76
Table 4 bases and gradients, eq. 23 for the temperature, eq. 33a/33b for the pressure,
the base values chained from sea level), in complex arithmetic so that its derivative is
taken by complex step. symfd's model must equal it to rounding, in every layer and at
every layer base, through numbers and CasADi SX alike, and its derivatives must equal
the complex-step ones.
"""

from __future__ import annotations

import cmath
import math
from collections import Counter

import casadi as ca
import numpy as np
import pytest

from symfd.atmosphere import StandardAtmosphere1976, geometric_altitude

US76 = StandardAtmosphere1976()
R0, G0, M0, R_STAR, GAMMA = 6356766.0, 9.80665, 0.0289644, 8.31432, 1.4
BASES = (0.0, 11000.0, 20000.0, 32000.0, 47000.0, 51000.0, 71000.0)  # Table 4 [m']
GRADIENTS = (-6.5e-3, 0.0, 1.0e-3, 2.8e-3, 0.0, -2.8e-3, -2.0e-3)  # Table 4 [K/m']


def _layer_law(H: complex, i: int, Tb: float, Pb: float) -> tuple[complex, complex]:
    """Eq. 23 and eq. 33a (gradient layer) or 33b (isothermal layer) in layer ``i``.

    Real arithmetic for a real ``H`` (values), complex for a complex one (complex step).
    """
    L, beta = GRADIENTS[i], G0 * M0 / R_STAR
    exp = cmath.exp if isinstance(H, complex) else math.exp
    T = Tb + L * (H - BASES[i])
    if L == 0.0:
        return T, Pb * exp(-beta * (H - BASES[i]) / Tb)
    return T, Pb * (Tb / T) ** (beta / L)


def _bases() -> list[tuple[float, float]]:
    """Temperature [K] and pressure [Pa] at each layer base, chained from sea level."""
    out = [(288.15, 101325.0)]
    for i in range(len(BASES) - 1):
        T, P = _layer_law(BASES[i + 1], i, *out[i])
        out.append((T.real, P.real))
    return out


BASE_VALUES = _bases()


def closed_form(h: complex) -> np.ndarray:
    """(pressure, density, speed of sound) of US76 at geometric altitude ``h``."""
    H = R0 * h / (R0 + h)
    i = max(k for k, Hb in enumerate(BASES) if H.real >= Hb) if H.real >= 0.0 else 0
    T, P = _layer_law(H, i, *BASE_VALUES[i])
    sqrt = cmath.sqrt if isinstance(h, complex) else math.sqrt
    return np.array([P, P * M0 / (R_STAR * T), sqrt(GAMMA * R_STAR * T / M0)])


def _sample_altitudes() -> np.ndarray:
    """Inside every layer, at every base (from the geopotential base, and 1 mm either side)."""
    bases = geometric_altitude(np.array(BASES[1:]))
    return np.concatenate([np.linspace(0.0, 86000.0, 173), bases, bases - 1e-3, bases + 1e-3])


@pytest.fixture(scope="module")
def us76_sx() -> ca.Function:
    """The model on an SX altitude, with its derivatives."""
    h = ca.SX.sym("h")
    s = US76.properties(h)
    out = ca.vertcat(s.pressure, s.density, s.speed_of_sound)
    return ca.Function("us76_layers", [h], [out, ca.jacobian(out, h)], ["h"],
                       ["value", "jacobian"])


def test_one_power_law_and_one_exponential_per_evaluation(us76_sx):
    # Whatever the layer, the layer's constants are selected first and eq. 33 is evaluated
    # once: at most one pow and one exp in the value (main evaluated all seven layers).
    ops = Counter(us76_sx.instruction_id(k) for k in range(us76_sx.n_instructions()))
    h = ca.SX.sym("h")
    value = ca.Function("us76_value", [h], [US76.properties(h).pressure], ["h"], ["pressure"])
    value_ops = Counter(value.instruction_id(k) for k in range(value.n_instructions()))
    assert value_ops[ca.OP_POW] + value_ops[ca.OP_CONSTPOW] == 1
    assert value_ops[ca.OP_EXP] == 1
    assert ops[ca.OP_LOG] == 0  # the derivative of the selected exponent is structurally 0


def test_values_equal_the_closed_form_of_each_layer_numeric_and_symbolic(us76_sx):
    z = _sample_altitudes()
    expected = np.array([closed_form(float(zi)) for zi in z])
    numeric = US76.properties(z)
    got_num = np.column_stack([numeric.pressure, numeric.density, numeric.speed_of_sound])
    got_sx = np.array(us76_sx(z.reshape(1, -1))[0]).T
    np.testing.assert_allclose(got_num, expected, rtol=2e-15, atol=0.0)
    np.testing.assert_allclose(got_sx, expected, rtol=2e-15, atol=0.0)


def test_derivatives_equal_complex_step_in_every_layer_and_at_bases(us76_sx):
    z = _sample_altitudes()
    step = 1e-20
    expected = np.array([closed_form(complex(zi, step)).imag / step for zi in z])
    got = np.array([np.asarray(us76_sx(zi)[1]).ravel() for zi in z])
    np.testing.assert_allclose(got, expected, rtol=1e-13, atol=0.0)


def test_pressure_and_its_derivative_continuous_at_layer_bases(us76_sx):
    # P and dP/dh = -rho g0 (r0/(r0+h))^2 are continuous where the temperature gradient
    # jumps: 1 um either side of each base, P differs by the trapezoidal change and dP/dh
    # by no more than its own change over 2 um.
    d = 1e-6
    for zb in geometric_altitude(np.array(BASES[1:])):
        (p_lo, j_lo), (p_hi, j_hi) = ((float(v[0]) for v in us76_sx(zb + s)) for s in (-d, d))
        assert p_hi - p_lo == pytest.approx(0.5 * (j_lo + j_hi) * 2 * d, rel=1e-3, abs=1e-11)
        assert j_hi == pytest.approx(j_lo, rel=1e-9)
