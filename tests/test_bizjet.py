"""Tests of the FLIGHT business jet (symfd/data/bizjet.toml + symfd.aircraft.bizjet).

The reference values are a hand computation written directly from the equations
of Stengel's FLIGHT ``AeroModel.m`` with plain ``math``; nothing of symfd is called
to compute them.
"""

from __future__ import annotations

import math

import casadi as ca
import numpy as np
import pytest

from symfd.aircraft import load_aircraft
from symfd.aircraft.aero import AeroInput
from symfd.errors import ModelError

NAMES = ("elevator", "aileron", "rudder", "throttle", "spoiler", "flap", "stabilator")

# A flight condition near 3 km altitude: V [m/s], alpha, beta [rad], p, q, r [rad/s],
# density [kg/m^3], speed of sound [m/s].
STATE = dict(V=102.0, alpha=0.05, beta=0.02, p=0.03, q=-0.02, r=0.015, rho=0.905, a=328.6)
# Controls in FLIGHT order: dE, dA, dR, dT, dAS, dF, dS.
CONTROLS = (0.01, 0.02, -0.03, 0.6, 0.015, 0.0, -0.04)


def reference(state, u, gear=0.0, spoil=0.0):
    """FLIGHT AeroModel.m retyped: coefficients, body forces [N], moments [N m], thrust [N]."""
    V, alpha, beta = state["V"], state["alpha"], state["beta"]
    p, q, r, rho, a = state["p"], state["q"], state["r"], state["rho"], state["a"]
    dE, dA, dR, dT, dAS, dF, dS = u
    Mach = V / a
    qbar = 0.5 * rho * V**2
    cBar, b, S = 2.14, 10.4, 21.5
    ARw, taperw, sweepw = 5.02, 0.507, 13 * math.pi / 180
    ARh, sweeph = 4.0, 25 * math.pi / 180
    ARv, sweepv = 0.64, 40 * math.pi / 180
    lvt = 4.72
    flap = dF >= 0.65

    PrFac = 1 / (math.sqrt(1 - Mach**2) * 1.015)
    WingMach = 1 / (
        (1 + math.sqrt(1 + (ARw / (2 * math.cos(sweepw))) ** 2 * (1 - Mach**2 * math.cos(sweepw))))
        * 0.268249
    )
    HorizTailMach = 1 / (
        (1 + math.sqrt(1 + (ARh / (2 * math.cos(sweeph))) ** 2 * (1 - Mach**2 * math.cos(sweeph))))
        * 0.294539
    )
    VertTailMach = 1 / (
        (1 + math.sqrt(1 + (ARv / (2 * math.cos(sweepv))) ** 2 * (1 - Mach**2 * math.cos(sweepv))))
        * 0.480338
    )

    CLo = 0.1095 - 0.0192 * gear - 0.1897 * spoil + (0.5182 if flap else 0.0)
    CLar = 5.6575 - (0.0947 if flap else 0.0)
    CLqr = 4.231 * cBar / (2 * V)
    CLdSr = 1.08 - (0.4802 if flap else 0.0)
    CLdEr = 0.5774 - (0.2665 if flap else 0.0)
    CL = CLo + (CLar * alpha + CLqr * q + CLdSr * dS + CLdEr * dE) * WingMach

    CDo = 0.0255 + 0.0191 * gear + 0.0258 * spoil + (0.0836 if flap else 0.0)
    epsilon = 0.079 if flap else 0.0718
    CD = CDo * PrFac + epsilon * CL**2

    Cmo = 0.0 + 0.0255 * gear - 0.0154 * spoil
    Cmar = -1.231 + (0.0138 if flap else 0.0)
    Cmqr = -18.8 * cBar / (2 * V)
    CmdSr = -2.291 + (0.121 if flap else 0.0)
    CmdEr = -1.398 + (0.149 if flap else 0.0)
    Cm = Cmo + (Cmar * alpha + Cmqr * q + CmdSr * dS + CmdEr * dE) * HorizTailMach

    CYBr = -0.7162 + (0.0826 if flap else 0.0)
    CYdAr = -0.00699
    CYdRr = 0.1574 - (0.0093 if flap else 0.0)
    CYdASr = 0.0264 + (0.0766 if flap else 0.0)
    CY = (CYBr * beta + CYdRr * dR) * VertTailMach + (CYdAr * dA + CYdASr * dAS) * WingMach

    CnBr = 0.1194 - (0.0092 if flap else 0.0)
    Cnpr = CL * (1 + 3 * taperw) / (12 * (1 + taperw)) * (b / (2 * V))
    Cnrr = (-2 * (lvt / b) * CnBr * VertTailMach - 0.1 * CL**2) * (b / (2 * V))
    CndAr = 0.0 + (0.0028 if flap else 0.0)
    CndRr = -0.0713 - (0.0185 if flap else 0.0)
    CndASr = -0.0088 - (0.0106 if flap else 0.0)
    Cn = (
        (CnBr * beta + CndRr * dR) * VertTailMach + Cnrr * r + Cnpr * p
        + (CndAr * dA + CndASr * dAS) * WingMach
    )

    ClBr = -0.0918 - (0.0092 if flap else 0.0)
    Clpr = -CLar * (1 + 3 * taperw) / (12 * (1 + taperw)) * (b / (2 * V))
    Clrr = (
        CL * (1 + 3 * taperw) / (12 * (1 + taperw))
        * ((Mach * math.cos(sweepw)) ** 2 - 2) / ((Mach * math.cos(sweepw)) ** 2 - 1)
    ) * (b / (2 * V))
    CldAr = 0.07686 + (0.00589 if flap else 0.0)
    CldRr = 0.01208 + (0.01115 if flap else 0.0)
    CldASr = -0.01496 - (0.02376 if flap else 0.0)
    Cl = (
        (ClBr * beta + CldRr * dR) * VertTailMach + Clrr * r + Clpr * p
        + (CldAr * dA + CldASr * dAS) * WingMach
    )

    CX = -CD * math.cos(alpha) + CL * math.sin(alpha)
    CZ = -CD * math.sin(alpha) - CL * math.cos(alpha)
    thrust = dT * 26243.2 * (rho / 1.225) ** 0.7
    return {
        "coefficients": dict(CL=CL, CD=CD, Cm=Cm, CY=CY, Cl=Cl, Cn=Cn, CX=CX, CZ=CZ),
        "force": [CX * qbar * S, CY * qbar * S, CZ * qbar * S],
        "moment": [Cl * qbar * S * b, Cm * qbar * S * cBar, Cn * qbar * S * b],
        "thrust": thrust,
    }


def make_input(state, u, settings=None, mach=None):
    V, rho, a = state["V"], state["rho"], state["a"]
    return AeroInput(
        airspeed=V,
        alpha=state["alpha"],
        beta=state["beta"],
        p=state["p"],
        q=state["q"],
        r=state["r"],
        mach=V / a if mach is None else mach,
        density=rho,
        speed_of_sound=a,
        qbar=0.5 * rho * V**2,
        altitude=3000.0,
        controls=dict(zip(NAMES, u, strict=True)),
        settings=settings or {},
    )


@pytest.fixture(scope="module")
def bizjet():
    return load_aircraft("bizjet")


def with_flap(u, flap):
    u = list(u)
    u[5] = flap
    return tuple(u)


CASES = {
    "clean": (CONTROLS, {}, dict()),
    "gear down": (CONTROLS, {"gear": 1.0}, dict(gear=1.0)),
    "spoiler deployed": (CONTROLS, {"symmetric_spoiler": 1.0}, dict(spoil=1.0)),
    "gear and spoiler": (
        CONTROLS, {"gear": 1.0, "symmetric_spoiler": 1.0}, dict(gear=1.0, spoil=1.0)
    ),
    "flap 0.66 rad (on)": (with_flap(CONTROLS, 0.66), {}, dict()),
    "flap 0.6 rad (off)": (with_flap(CONTROLS, 0.6), {}, dict()),
    "flap on, gear down": (with_flap(CONTROLS, 0.7), {"gear": 1.0}, dict(gear=1.0)),
}


@pytest.mark.parametrize("case", list(CASES))
def test_matches_hand_computation(bizjet, case):
    u, settings, ref_settings = CASES[case]
    ref = reference(STATE, u, **ref_settings)
    out = bizjet.evaluate(make_input(STATE, u, settings))
    assert out.force_frame == "body"
    for name, value in ref["coefficients"].items():
        assert out.coefficients[name] == pytest.approx(value, rel=1e-12, abs=1e-15), name
    np.testing.assert_allclose(out.force, ref["force"], rtol=1e-12, atol=1e-9)
    np.testing.assert_allclose(out.moment, ref["moment"], rtol=1e-12, atol=1e-9)
    np.testing.assert_allclose(out.thrust, [ref["thrust"], 0.0, 0.0], rtol=1e-12, atol=1e-9)
    np.testing.assert_allclose(out.thrust_moment, [0.0, 0.0, 0.0], atol=1e-12)


def test_flap_threshold_switches_corrections(bizjet):
    off = bizjet.evaluate(make_input(STATE, with_flap(CONTROLS, 0.6))).coefficients
    on = bizjet.evaluate(make_input(STATE, with_flap(CONTROLS, 0.66))).coefficients
    clean = bizjet.evaluate(make_input(STATE, with_flap(CONTROLS, 0.0))).coefficients
    assert off["CL"] == clean["CL"]
    # the flap adds 0.5182 to CL0 (with smaller changes of the slopes): well above 0.4
    assert on["CL"] - off["CL"] > 0.4


def test_mach_factors_are_one_at_test_condition_b(bizjet):
    """FLIGHT normalises the Mach factors to test condition B, M = 0.1734."""
    factors = bizjet.aero.mach_factors(0.1734)
    for name, value in factors.items():
        assert value == pytest.approx(1.0, abs=1e-3), name


def test_thrust_formula(bizjet):
    for throttle, rho in ((1.0, 1.225), (0.3, 0.5), (0.75, 0.905)):
        u = list(CONTROLS)
        u[3] = throttle
        state = dict(STATE, rho=rho)
        out = bizjet.evaluate(make_input(state, u))
        expected = throttle * 26243.2 * (rho / 1.225) ** 0.7
        np.testing.assert_allclose(out.thrust, [expected, 0.0, 0.0], rtol=1e-14)
    assert bizjet.propulsion.thrust_magnitude(make_input(dict(STATE, rho=1.225), [0, 0, 0, 1.0,
                                                          0, 0, 0])) == pytest.approx(26243.2)


@pytest.mark.parametrize("flap, gear", [(0.0, 0.0), (0.66, 0.0), (0.6, 1.0)])
def test_symbolic_and_numeric_agree(bizjet, flap, gear):
    x = ca.SX.sym("x", 8)  # V, alpha, beta, p, q, r, rho, a
    u = ca.SX.sym("u", 7)
    g = ca.SX.sym("gear")
    V, rho, a = x[0], x[6], x[7]
    inp = AeroInput(
        airspeed=V, alpha=x[1], beta=x[2], p=x[3], q=x[4], r=x[5], mach=V / a, density=rho,
        speed_of_sound=a, qbar=0.5 * rho * V**2, altitude=3000.0,
        controls={n: u[i] for i, n in enumerate(NAMES)}, settings={"gear": g},
    )
    out = bizjet.evaluate(inp)
    coefficient_names = list(out.coefficients)
    fun = ca.Function(
        "bizjet",
        [x, u, g],
        [out.force, out.moment, out.thrust, out.thrust_moment,
         ca.vertcat(*out.coefficients.values())],
    )
    s = STATE
    controls = with_flap(CONTROLS, flap)
    values = fun(
        [s["V"], s["alpha"], s["beta"], s["p"], s["q"], s["r"], s["rho"], s["a"]], controls, gear
    )
    numeric = bizjet.evaluate(make_input(STATE, controls, {"gear": gear}))
    expected = [numeric.force, numeric.moment, numeric.thrust, numeric.thrust_moment,
                [numeric.coefficients[n] for n in coefficient_names]]
    for got, want in zip(values, expected, strict=True):
        np.testing.assert_allclose(np.ravel(np.array(got)), np.ravel(want), rtol=1e-12,
                                   atol=1e-12)


def test_loaded_mass_inertia_geometry_in_si(bizjet):
    assert bizjet.name == "bizjet"
    assert bizjet.mass == 4536.0
    assert (bizjet.Ixx, bizjet.Iyy, bizjet.Izz, bizjet.Ixz) == (35926.5, 33940.7, 67085.5, 3418.17)
    assert bizjet.Ixy == 0.0 and bizjet.Iyz == 0.0
    expected = np.array([[35926.5, 0, -3418.17], [0, 33940.7, 0], [-3418.17, 0, 67085.5]])
    np.testing.assert_array_equal(bizjet.inertia, expected)
    g = bizjet.geometry
    assert (g.S, g.b, g.cbar) == (21.5, 10.4, 2.14)
    assert g.extras["sweep_w"] == pytest.approx(math.radians(13), rel=1e-15)
    assert g.extras["sweep_h"] == pytest.approx(math.radians(25), rel=1e-15)
    assert g.extras["sweep_v"] == pytest.approx(math.radians(40), rel=1e-15)
    assert (g.extras["AR_w"], g.extras["taper_w"], g.extras["AR_h"], g.extras["AR_v"]) == (
        5.02, 0.507, 4.0, 0.64)
    assert g.extras["l_vt"] == 4.72


def test_controls_settings_and_trim(bizjet):
    assert bizjet.control_names == NAMES
    assert bizjet.control_index("throttle") == 3
    assert bizjet.control("throttle").unit == "-"
    assert (bizjet.control("throttle").min, bizjet.control("throttle").max) == (0.0, 1.0)
    assert (bizjet.control("flap").min, bizjet.control("flap").max) == (0.0, 0.7)
    for name in ("elevator", "aileron", "rudder", "spoiler", "stabilator"):
        c = bizjet.control(name)
        assert c.unit == "rad"
        assert -math.radians(45) <= c.min < 0 < c.max <= math.radians(45)
    assert bizjet.setting_defaults == {"gear": 0.0, "symmetric_spoiler": 0.0}
    assert bizjet.trim_effectors == ("stabilator", "throttle")
    assert bizjet.propulsion.throttle == "throttle"


def test_default_settings_are_filled_in(bizjet):
    implicit = bizjet.evaluate(make_input(STATE, CONTROLS))
    explicit = bizjet.evaluate(make_input(STATE, CONTROLS, {"gear": 0.0,
                                                             "symmetric_spoiler": 0.0}))
    np.testing.assert_array_equal(implicit.force, explicit.force)


def test_bad_inputs_raise_model_error(bizjet):
    with pytest.raises(ModelError, match="gear.*expected a value in \\[0, 1\\]"):
        bizjet.evaluate(make_input(STATE, CONTROLS, {"gear": 2.0}))
    with pytest.raises(ModelError, match="landing_gear"):
        bizjet.evaluate(make_input(STATE, CONTROLS, {"landing_gear": 1.0}))
    inp = make_input(STATE, CONTROLS)
    controls = dict(inp.controls)
    del controls["stabilator"]
    with pytest.raises(ModelError, match="stabilator"):
        bizjet.evaluate(AeroInput(**{**inp.__dict__, "controls": controls}))
    with pytest.raises(ModelError, match="elevator.*aileron"):
        bizjet.control_index("canard")
