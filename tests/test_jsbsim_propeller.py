"""Piston engines, propellers and augmented turbines of imported JSBSim aircraft,
checked against JSBSim itself (the jsbsim package, run on stripped temporary copies
that open no sockets and write no files: see test_jsbsim_import)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import brentq
from test_jsbsim_import import _sandbox, _symfd_input

from symfd.jsbsim import import_jsbsim
from symfd.jsbsim.aero import FT, LBF
from symfd.jsbsim.piston import MIXTURE

jsbsim = pytest.importorskip("jsbsim")

_AIR = ("atmosphere/P-psf", "atmosphere/T-R", "propulsion/pt-lbs_sqft")


@pytest.fixture(scope="module", params=["c172x", "c172r"])
def piston_pair(request, tmp_path_factory):
    """(JSBSim FGFDMExec, symfd import) of a piston-propeller aircraft, same stripped file."""
    name = request.param
    tmp = tmp_path_factory.mktemp(f"piston_{name}")
    xml = _sandbox(name, tmp)
    fdm = jsbsim.FGFDMExec(str(tmp), None)
    fdm.set_debug_level(0)
    assert fdm.load_model(name)
    return fdm, import_jsbsim(xml)


def _steady_speed(propulsion, inp, overrides) -> float:
    """The propeller speed [rad/s] where symfd's dOmega/dt = 0 (bracketed root)."""
    name = propulsion.engines[0].state.name

    def rate(omega):
        state = {**inp.states, name: omega}
        return float(propulsion.state_derivatives(
            type(inp)(**{**inp.__dict__, "states": state}), overrides)[name])

    return brentq(rate, 50.0, 500.0, xtol=1e-13, rtol=1e-15)


@pytest.mark.parametrize("h_ft, speed_fps, alpha_deg", [(3000.0, 170.0, 2.0),
                                                         (9000.0, 120.0, 6.0),
                                                         (1500.0, 140.0, 4.0)])
def test_engine_and_propeller_equal_jsbsim_steady_state(piston_pair, h_ft, speed_fps,
                                                        alpha_deg):
    """JSBSim's ``propulsion/set-running`` marches engine and propeller to their steady
    state (``FGPropulsion::GetSteadyState``, converged to round-off) at full throttle
    and the mixture 1.3 p/p_sl that ``FGPiston::InitRunning`` sets. With JSBSim's air
    data, symfd's steady propeller speed (dOmega/dt = 0) equals JSBSim's RPM, and at
    that speed thrust, engine power, propeller torque, thrust coefficient, induced
    velocity and the propulsive force and moment (torque reaction and P-factor
    included) equal JSBSim's, to 1e-9. (Near tip Mach 0.85, where C_P rises steeply,
    JSBSim's explicit 0.5 s march oscillates between two speeds instead of converging:
    those conditions are avoided, and the test checks that JSBSim's march converged.)"""
    fdm, imported = piston_pair
    aircraft = imported.aircraft
    fdm["ic/h-sl-ft"] = h_ft
    fdm["ic/vt-fps"] = speed_fps
    fdm["ic/alpha-deg"] = alpha_deg
    fdm.run_ic()
    g = fdm.get_property_value
    rpms = []
    for _ in range(2):  # a converged march repeats itself (not a 2-cycle of its Euler step)
        fdm["propulsion/set-running"] = -1
        rpms.append(g("propulsion/engine[0]/propeller-rpm"))
    assert rpms[0] == pytest.approx(rpms[1], rel=1e-12)
    inp, _ = _symfd_input(fdm, aircraft)
    controls = {**inp.controls, "throttle": 1.0}
    over = {**{k: g(k) for k in _AIR}, MIXTURE: 1.3 * g("atmosphere/delta")}
    propulsion = aircraft.propulsion
    # the gyroscopic moment sees the body rates relative to inertial space: the rotating
    # Earth's rate at the JSBSim initial condition (the air-relative rates are 0)
    inertial = {k: g(f"velocities/{k}i-rad_sec") for k in "pqr"}
    inp = type(inp)(**{**inp.__dict__, "controls": controls, **inertial})
    omega = _steady_speed(propulsion, inp, over)
    rpm = g("propulsion/engine[0]/propeller-rpm")
    assert omega * 60 / (2 * math.pi) == pytest.approx(rpm, rel=1e-9)
    inp = type(inp)(**{**inp.__dict__, "states": {propulsion.engines[0].state.name: omega}})
    values = propulsion.engine_values(inp, over)[0]
    assert values["thrust"] == pytest.approx(g("propulsion/engine[0]/thrust-lbs"), rel=1e-9)
    assert values["power"] / 550 == pytest.approx(g("propulsion/engine[0]/power-hp"), rel=1e-9)
    assert values["ct"] == pytest.approx(g("propulsion/engine[0]/thrust-coefficient"),
                                         rel=1e-9)
    assert values["induced"] == pytest.approx(
        g("propulsion/engine[0]/prop-induced-velocity_fps"), rel=1e-9)
    torque = g("propulsion/engine[0]/propeller-torque-ftlb")
    assert values["power"] / omega == pytest.approx(abs(torque), rel=1e-9)
    force, moment = propulsion.thrust(inp, over)
    ref_f = np.array([g(f"forces/fb{a}-prop-lbs") for a in "xyz"]) * LBF
    ref_m = np.array([g(f"moments/{a}-prop-lbsft") for a in "lmn"]) * LBF * FT
    np.testing.assert_allclose(np.ravel(force), ref_f, rtol=1e-9, atol=1e-9 * abs(ref_f).max())
    np.testing.assert_allclose(np.ravel(moment), ref_m, rtol=1e-9,
                               atol=1e-9 * abs(ref_m).max())
