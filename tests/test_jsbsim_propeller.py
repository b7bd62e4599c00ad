"""Piston engines, propellers and augmented turbines of imported JSBSim aircraft,
checked against JSBSim itself (the jsbsim package, run on stripped temporary copies
that open no sockets and write no files: see test_jsbsim_import)."""

from __future__ import annotations

import math
import re
from pathlib import Path

import casadi as ca
import numpy as np
import pytest
from jsbsim_support import (
    _G_FT,
    _jsbsim_level_trim,
    _sandbox,
    _symfd_input,
    assert_aero_loads_equal_jsbsim,
    assert_newton_step_from_jsbsim,
    jsbsim_trim_model,
    level_residual,
)
from scipy.optimize import brentq

from symfd.aircraft.aero import AeroInput
from symfd.atmosphere import ConstantAtmosphere
from symfd.eom import build_model
from symfd.jsbsim import import_jsbsim
from symfd.jsbsim.aero import FT, LBF, PSF, SLUG
from symfd.jsbsim.piston import MIXTURE
from symfd.trim import trim

jsbsim = pytest.importorskip("jsbsim")

_AIR = ("atmosphere/P-psf", "atmosphere/T-R", "propulsion/pt-lbs_sqft")
_SURFACES = {"fcs": False}
"""Import the surface positions as the controls, also where the importer takes the
flight-control chain by default."""


def _pair(name, tmp_path_factory):
    """(JSBSim FGFDMExec, symfd import) of aircraft ``name`` from the same stripped file;
    the import makes the surface positions the controls (no flight-control chain)."""
    tmp = tmp_path_factory.mktemp(name)
    xml = _sandbox(name, tmp)
    fdm = jsbsim.FGFDMExec(str(tmp), None)
    fdm.set_debug_level(0)
    assert fdm.load_model(name)
    return fdm, import_jsbsim(xml, **_SURFACES)


@pytest.fixture(scope="module", params=["c172x", "c172r"])
def piston_pair(request, tmp_path_factory):
    """(JSBSim FGFDMExec, symfd import) of a piston aircraft with a fixed-pitch propeller."""
    return _pair(request.param, tmp_path_factory)


def _steady_speed(propulsion, inp, overrides) -> float:
    """The propeller speed [rad/s] where symfd's dOmega/dt = 0 (bracketed root)."""
    engine = propulsion.engines[0]

    def rate(state):
        states = {**inp.states, engine.state.name: state}
        return float(propulsion.state_derivatives(
            type(inp)(**{**inp.__dict__, "states": states}), overrides)[engine.state.name])

    return brentq(rate, 0.2, 2.0, xtol=1e-15, rtol=1e-15) * engine.rated_speed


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
    engine = propulsion.engines[0]
    inp = type(inp)(**{**inp.__dict__, "states": {engine.state.name: omega
                                                  / engine.rated_speed}})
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



_LATERAL = {"c172x": ("effective_aileron_pos", "rudder_pos_rad"),
            "c172r": ("left_aileron_pos_rad", "rudder_pos_rad")}
"""The roll and yaw controls JSBSim's full trim moves (with phi), per aircraft."""


def _residual(model, aircraft, result, speed, lateral):
    """(u, v, w, p, q, r, n)-dot of the Euler model over z = (alpha, elevator, throttle,
    n, aileron, rudder, phi), n the propeller speed over its rated speed, at ``speed``
    with sideslip ``beta`` and pitch attitude ``atan(cos phi tan alpha) + dtheta`` (level
    flight when beta = dtheta = 0), the other inputs as in ``result``."""
    states, inputs = list(model.states.names), list(model.inputs.names)
    prop = aircraft.propulsion.engines[0].state.name
    z, beta, dtheta = ca.SX.sym("z", 7), ca.SX.sym("beta"), ca.SX.sym("dtheta")
    x = ca.SX(ca.DM(result.x))
    cb = ca.cos(beta)
    for name, value in (("u", speed * ca.cos(z[0]) * cb), ("v", speed * ca.sin(beta)),
                        ("w", speed * ca.sin(z[0]) * cb),
                        ("theta", ca.atan(ca.cos(z[6]) * ca.tan(z[0])) + dtheta),
                        ("phi", z[6]), (prop, z[3])):
        x[states.index(name)] = value
    u = ca.SX(ca.DM(result.u))
    for name, k in (("elevator_pos_rad", 1), ("throttle", 2), (lateral[0], 4),
                    (lateral[1], 5)):
        u[inputs.index(name)] = z[k]
    xdot = model.f(x, u, result.p)
    r = ca.vertcat(*(xdot[states.index(k)] for k in ("u", "v", "w", "p", "q", "r", prop)))
    args, names = [z, beta, dtheta], ["z", "beta", "dtheta"]
    return (ca.Function("trim_residual", args, [r], names, ["r"]),
            ca.Function("trim_jacobian", args, [ca.jacobian(r, z)], names, ["J"]))


def _jsbsim_input_accelerations(fdm, aircraft):
    """The body accelerations [m/s^2, rad/s^2] that JSBSim's inputs symfd's model does not
    take add at JSBSim's state: its leftover alphadot and betadot (~1e-6 rad/s after its
    trim) through the aerodynamics (symfd's steady model has them 0), and its air
    temperature, pressure and pitot pressure through the engine power (symfd's come
    from the speed of sound with its own gas constant, 3.5e-6 from JSBSim's)."""
    inp, fixed = _symfd_input(fdm, aircraft)
    g = fdm.get_property_value
    prop = aircraft.propulsion
    engine = prop.engines[0]
    inp = type(inp)(**{**inp.__dict__, "states": {engine.state.name: g(
        "propulsion/engine[0]/propeller-rpm") * 2 * math.pi / 60 / engine.rated_speed}})
    steady = {**fixed, "aero/alphadot-rad_sec": 0.0, "aero/betadot-rad_sec": 0.0}
    loads = []
    for over in (fixed, steady):
        f_rp, f_cg, m_rp = aircraft.aero.body_loads(inp, over)
        loads.append((np.add(f_rp, f_cg) * LBF, (np.asarray(m_rp) - np.cross(
            np.asarray(inp.cg) / FT, f_rp)) * LBF * FT))
    d_force, d_moment = loads[0][0] - loads[1][0], loads[0][1] - loads[1][1]
    jsbsim_air = {k: g(k) for k in _AIR}
    (f1, m1), (f0, m0) = prop.thrust(inp, jsbsim_air), prop.thrust(inp)
    d_force = d_force + np.ravel(f1) - np.ravel(f0)
    d_moment = d_moment + np.ravel(m1) - np.ravel(m0)
    return np.concatenate([d_force / aircraft.mass, np.linalg.solve(aircraft.inertia,
                                                                    d_moment)])


@pytest.mark.parametrize("h_ft, mach", [(4000.0, 0.16), (1500.0, 0.13)])
def test_level_trim_with_propeller_agrees_with_jsbsim_trim(piston_pair, tmp_path, h_ft, mach):
    """symfd's level trim with beta = 0 and phi free against JSBSim's full do_trim (alpha,
    throttle, pitch trim, phi, aileron, rudder; beta held 0) on a non-rotating sphere, as
    test_jsbsim_import's turbine trims: the propeller torque and P-factor make both roll
    the wings by a few milliradians against aileron. (1) At JSBSim's trimmed state (its
    propeller RPM included) symfd's body accelerations plus the effect of JSBSim's
    leftover alphadot/betadot equal JSBSim's reported ones; (2) symfd's trim (alpha,
    elevator, throttle, propeller speed, aileron, rudder, phi) differs from JSBSim's by the
    Newton step -J^-1 r of the residual r that JSBSim's trim tolerance (1e-3 ft/s^2,
    1e-4 rad/s^2) leaves. r's last row is the propeller's acceleration: JSBSim's engine
    march converges to round-off, but symfd's temperature (from the speed of sound with
    its gas constant) is 3.5e-6 from JSBSim's, which moves the engine power by as much."""
    fdm, imported = piston_pair
    aircraft = imported.aircraft
    lateral = _LATERAL[imported.source.stem]
    _jsbsim_level_trim(fdm, tmp_path, h_ft, mach)
    g = fdm.get_property_value
    air = ConstantAtmosphere(density=g("atmosphere/rho-slugs_ft3") * SLUG / FT**3,
                             speed_of_sound=g("atmosphere/a-fps") * FT)
    model = build_model(aircraft, atmosphere=air, parameters={"g": g(_G_FT) * FT})
    speed = g("velocities/vt-fps") * FT
    inp, _ = _symfd_input(fdm, aircraft)
    held = {n: v for n, v in inp.controls.items()
            if n not in ("elevator_pos_rad", "throttle", *lateral)}
    result = trim(model, altitude=g("position/h-sl-ft") * FT, airspeed=speed,
                  fix={**held, "v": 0.0}, free=["phi"])
    residual, jacobian = _residual(model, aircraft, result, speed, lateral)
    prop = aircraft.propulsion.engines[0].state.name
    z_j = [g("aero/alpha-rad"), g("fcs/elevator-pos-rad"), g("fcs/throttle-pos-norm[0]"),
           g("propulsion/engine[0]/propeller-rpm") * 2 * math.pi / 60
           / aircraft.propulsion.engines[0].rated_speed,
           inp.controls[lateral[0]], inp.controls[lateral[1]], g("attitude/phi-rad")]
    states, inputs = list(model.states.names), list(model.inputs.names)
    z_s = [result.outputs["alpha"], *(result.u[inputs.index(n)] for n in (
        "elevator_pos_rad", "throttle")), result.x[states.index(prop)],
        *(result.u[inputs.index(n)] for n in lateral), result.x[states.index("phi")]]
    # JSBSim's exact state: its leftover sideslip (~1e-7 rad) and flight-path angle
    exact = (g("aero/beta-rad"), g("attitude/theta-rad") - math.atan(
        math.cos(z_j[6]) * math.tan(z_j[0])))
    r_exact = residual(z_j, *exact).full().ravel()
    reported = [g(f"accelerations/{k}dot-ft_sec2") * FT for k in "uvw"] + [
        g(f"accelerations/{k}dot-rad_sec2") for k in "pqr"]
    # to 3e-7 (3000 times below JSBSim's trim tolerance): the body rates agree to round-off,
    # a few 1e-8 g remain in w_dot (JSBSim's gravity on its sphere against the constant
    # g read from it, as in test_jsbsim_import's turbine trims)
    np.testing.assert_allclose(r_exact[:6] + _jsbsim_input_accelerations(fdm, aircraft),
                               reported, rtol=0, atol=3e-7)
    r_j = residual(z_j, 0.0, 0.0).full().ravel()  # the level-flight residual of JSBSim's trim
    assert all(abs(r_j[:3]) < 1e-3 * FT) and all(abs(r_j[3:6]) < 1e-4)
    step = -np.linalg.solve(jacobian(z_j, 0.0, 0.0).full(), r_j)
    np.testing.assert_allclose(np.subtract(z_s, z_j), step, rtol=0.05, atol=1e-8)


@pytest.fixture(scope="module")
def f16_pair(tmp_path_factory):
    """(JSBSim FGFDMExec, symfd import) of the f16: one F100 with augmethod 2 (its FCS
    doubles the throttle command into fcs/throttle-pos-norm, 0 to 2)."""
    return _pair("f16", tmp_path_factory)


@pytest.fixture(scope="module")
def xb70_pair(tmp_path_factory):
    """(JSBSim FGFDMExec, symfd import) of the XB-70: six YJ93 with augmethod 1."""
    return _pair("XB-70", tmp_path_factory)


@pytest.mark.parametrize("h_ft, mach", [(10000.0, 1.2), (30000.0, 0.8)])
@pytest.mark.parametrize("aircraft_pair, gain, positions", [
    ("f16_pair", 2.0, (0.4, 0.98, 1.0, 1.3, 1.75, 2.0)),
    ("xb70_pair", 1.0, (0.4, 0.98, 0.995, 1.0))])
def test_afterburner_thrust_equals_jsbsim_trim_thrust(request, aircraft_pair, gain, positions,
                                                      h_ft, mach):
    """Each augmented engine's thrust equals JSBSim's FGTurbine::Trim thrust to 1e-9 at
    throttle positions through military (dry) and the afterburner: above 0.99 for
    augmethod 1 (XB-70), the range 1..2 for augmethod 2 (f16)."""
    fdm, imported = request.getfixturevalue(aircraft_pair)
    aircraft = imported.aircraft
    n = len(aircraft.propulsion.engines)
    g = fdm.get_property_value
    for position in positions:
        fdm["ic/h-sl-ft"] = h_ft
        fdm["ic/mach"] = mach
        fdm["ic/alpha-deg"] = 2.0
        for i in range(n):
            fdm[f"fcs/throttle-cmd-norm[{i}]"] = position / gain
        fdm["propulsion/set-running"] = -1
        fdm.run_ic()
        assert all(g(f"fcs/throttle-pos-norm[{i}]") == pytest.approx(position, rel=1e-15)
                   for i in range(n))
        inp, _ = _symfd_input(fdm, aircraft)
        over = {"atmosphere/density-altitude": g("atmosphere/density-altitude")}
        thrusts = aircraft.propulsion.thrusts_lbf(inp, over)
        ref = [g(f"propulsion/engine[{i}]/thrust-lbs") for i in range(n)]
        np.testing.assert_allclose(thrusts, ref, rtol=1e-9)


@pytest.mark.parametrize("h_ft, mach", [(20000.0, 0.6), (10000.0, 1.2)])
def test_f16_level_trim_with_afterburner_agrees_with_jsbsim(f16_pair, tmp_path, h_ft, mach):
    """The f16 trims level with its engine's thrust, dry at Mach 0.6 and afterburning at
    Mach 1.2 (throttle 1.31), against JSBSim's do_trim on a non-rotating sphere, as the
    turbine trims of test_jsbsim_import: at JSBSim's trimmed state symfd's u_dot, w_dot,
    q_dot equal JSBSim's (to 1e-6 m/s^2, rad/s^2: JSBSim's leftover alphadot ~1e-7 rad/s
    in its Cm_alphadot term), and symfd's (alpha, elevator, throttle) differ from
    JSBSim's by the Newton step of JSBSim's residual."""
    fdm, imported = f16_pair
    aircraft = imported.aircraft
    _jsbsim_level_trim(fdm, tmp_path, h_ft, mach)
    g = fdm.get_property_value
    model, speed = jsbsim_trim_model(fdm, aircraft)
    inp, _ = _symfd_input(fdm, aircraft)
    free = ("elevator_pos_rad", "throttle", "aileron_pos_rad", "rudder_pos_rad")
    held = {n: v for n, v in inp.controls.items() if n not in free}  # lef, flaperon, ...
    result = trim(model, altitude=g("position/h-sl-ft") * FT, airspeed=speed, fix=held)
    inputs = list(model.inputs.names)
    residual, jacobian = level_residual(model, result, speed, "elevator_pos_rad")
    z_j = [g("aero/alpha-rad"), g("fcs/elevator-pos-rad"), g("fcs/throttle-pos-norm")]
    z_s = [result.outputs["alpha"], result.u[inputs.index("elevator_pos_rad")],
           result.u[inputs.index("throttle")]]
    assert_newton_step_from_jsbsim(fdm, residual, jacobian, z_j, z_s)
    assert (z_s[2] > 1.0) == (mach > 1.0)  # afterburning exactly in the supersonic case


@pytest.fixture(scope="module", params=["pa28", "c182"])
def governed_pair(request, tmp_path_factory):
    """(JSBSim FGFDMExec, symfd import) of an aircraft with a constant-speed propeller."""
    return _pair(request.param, tmp_path_factory)


def _engine_input(fdm, controls):
    """The AeroInput of JSBSim's air data with only the engine ``controls`` (what
    :class:`~symfd.jsbsim.piston.PistonPropulsion` reads)."""
    g = fdm.get_property_value
    return AeroInput(airspeed=g("velocities/vt-fps") * FT, alpha=g("aero/alpha-rad"),
                     beta=g("aero/beta-rad"), p=0.0, q=0.0, r=0.0, mach=g("velocities/mach"),
                     density=g("atmosphere/rho-slugs_ft3") * SLUG / FT**3,
                     speed_of_sound=g("atmosphere/a-fps") * FT, qbar=g("aero/qbar-psf") * PSF,
                     altitude=g("position/h-sl-ft") * FT, controls=controls)


def _with_states(inp, propulsion, speed, pitch_rad):
    engine = propulsion.engines[0]
    return type(inp)(**{**inp.__dict__, "states": {engine.state.name: speed,
                                                   engine.pitch_state.name: pitch_rad}})


def test_constant_speed_propeller_against_jsbsim(governed_pair):
    """A constant-speed propeller at full throttle (JSBSim's ``set-running`` steady state,
    mixture 1.3 p/p_sl). (1) JSBSim's default advance 0 (symfd's propeller_rpm_reduction
    1) asks for ``minrpm``: the governor
    holds the blade at ``maxpitch`` and the propeller settles at a higher speed; symfd's
    pitch state then runs beyond the range (a steady state of its return), and its
    steady speed, thrust and blade angle equal JSBSim's to 1e-9. (2) With advance 0.8
    symfd's steady state turns at ``minrpm + 0.8 (maxrpm - minrpm)`` with a blade angle
    inside the range; JSBSim in manual-pitch mode at that blade angle settles at that
    speed (1e-9): the governor's steady state is JSBSim's power balance."""
    fdm, imported = governed_pair
    aircraft = imported.aircraft
    propulsion = aircraft.propulsion
    engine = propulsion.engines[0]
    governor = engine.propeller.governor
    g = fdm.get_property_value
    fdm["ic/h-sl-ft"] = 3000.0
    fdm["ic/vt-fps"] = 170.0
    fdm["ic/alpha-deg"] = 2.0
    fdm["fcs/advance-cmd-norm"] = 0.0
    fdm["propulsion/engine[0]/constant-speed-mode"] = 1
    fdm.run_ic()
    fdm["propulsion/set-running"] = -1
    inp = _engine_input(fdm, {"throttle": 1.0, "propeller_rpm_reduction": 1.0})
    over = {**{k: g(k) for k in _AIR}, MIXTURE: 1.3 * g("atmosphere/delta")}
    assert g("propulsion/engine[0]/blade-angle") == governor.max_pitch
    held = math.radians(governor.max_pitch)

    def speed_rate(speed, pitch):
        return float(propulsion.state_derivatives(_with_states(inp, propulsion, speed, pitch),
                                                  over)[engine.state.name])

    n = brentq(speed_rate, 0.2, 2.0, args=(held,), xtol=1e-15, rtol=1e-15)
    rpm = g("propulsion/engine[0]/propeller-rpm")
    assert n * engine.rated_speed * 60 / (2 * math.pi) == pytest.approx(rpm, rel=1e-9)
    assert rpm > governor.min_rpm  # so the governor holds the coarse limit
    state = _with_states(inp, propulsion, n, held)
    assert propulsion.state_derivatives(state, over)[engine.pitch_state.name] > 0
    values = propulsion.engine_values(state, over)[0]
    assert values["thrust"] == pytest.approx(g("propulsion/engine[0]/thrust-lbs"), rel=1e-9)

    advance = 0.8
    required = governor.min_rpm + advance * (governor.max_rpm - governor.min_rpm)
    n_req = required * 2 * math.pi / 60 / engine.rated_speed
    pitch = brentq(lambda b: speed_rate(n_req, b), math.radians(governor.min_pitch),
                   math.radians(governor.max_pitch), xtol=1e-15, rtol=1e-15)
    governed = type(inp)(**{**_with_states(inp, propulsion, n_req, pitch).__dict__,
                            "controls": {**inp.controls,
                                         "propeller_rpm_reduction": 1.0 - advance}})
    assert propulsion.state_derivatives(governed, over)[engine.pitch_state.name] == (
        pytest.approx(0.0, abs=1e-9))
    fdm["propulsion/engine[0]/constant-speed-mode"] = 0
    fdm["propulsion/engine[0]/blade-angle"] = math.degrees(pitch)
    fdm["propulsion/set-running"] = -1
    assert g("propulsion/engine[0]/propeller-rpm") == pytest.approx(required, rel=1e-9)


@pytest.fixture(scope="module")
def c172p_pair(tmp_path_factory):
    """(JSBSim FGFDMExec, symfd import) of the c172p, whose aerodynamics read the
    propeller's induced velocity (propulsion/engine/prop-induced-velocity_fps)."""
    return _pair("c172p", tmp_path_factory)


@pytest.mark.parametrize("h_ft, speed_fps, alpha_deg", [(3000.0, 170.0, 2.0),
                                                         (1500.0, 110.0, 8.0)])
def test_aerodynamics_reading_the_propeller_equal_jsbsim(c172p_pair, h_ft, speed_fps,
                                                         alpha_deg):
    """The c172p's slipstream terms read the propeller's induced velocity: with the
    propeller at JSBSim's steady RPM, symfd's aerodynamic force and moment about the c.g.
    equal JSBSim's forces/fb*-aero-lbs and moments/*-aero-lbsft to 1e-9."""
    fdm, imported = c172p_pair
    aircraft = imported.aircraft
    fdm["ic/h-sl-ft"] = h_ft
    fdm["ic/vt-fps"] = speed_fps
    fdm["ic/alpha-deg"] = alpha_deg
    fdm.run_ic()
    fdm["propulsion/set-running"] = -1
    fdm.run_ic()  # the aerodynamics see this propeller state
    g = fdm.get_property_value
    assert g("propulsion/engine/prop-induced-velocity_fps") > 1.0
    inp, fixed = _symfd_input(fdm, aircraft)
    engine = aircraft.propulsion.engines[0]
    inp = type(inp)(**{**inp.__dict__, "states": {engine.state.name: g(
        "propulsion/engine[0]/propeller-rpm") * 2 * math.pi / 60 / engine.rated_speed}})
    assert_aero_loads_equal_jsbsim(fdm, aircraft, inp, fixed)


@pytest.mark.parametrize("name", ["pa28", "f16"])
def test_toml_round_trip_of_engines_is_exact(tmp_path, name):
    """The aircraft file written by `symfd import-jsbsim NAME --out FILE.toml`
    (:func:`~symfd.jsbsim.tomlfile.aircraft_toml`) keeps a constant-speed propeller (pa28)
    and an afterburner (f16): it loads into the same engine states, and the
    same thrust, moments and engine-state rates at a manoeuvring state, to the last bit."""
    from symfd.aircraft import load_aircraft
    from symfd.jsbsim.tomlfile import aircraft_toml

    out = tmp_path / f"{name}.toml"
    imported = import_jsbsim(f"jsbsim:{name}", **_SURFACES)
    out.write_text(aircraft_toml(imported.aircraft, imported.assumptions, imported.source))
    direct, written = imported.aircraft, load_aircraft(out)
    assert written.control_names == direct.control_names
    assert [v.name for v in written.extra_states] == [v.name for v in direct.extra_states]
    states = {v.name: 0.8 if v.unit == "-" else 0.3 for v in direct.extra_states}
    inp = AeroInput(airspeed=60.0, alpha=0.07, beta=0.03, p=0.1, q=0.05, r=-0.04, mach=0.18,
                    density=1.0, speed_of_sound=330.0, qbar=1800.0, altitude=1500.0,
                    controls={c: 0.5 for c in direct.control_names}, cg=(0.1, 0.0, 0.05),
                    states=states)
    a, b = (ac.evaluate(ac.complete_input(inp)) for ac in (direct, written))
    for key in ("force", "moment", "thrust", "thrust_moment"):
        np.testing.assert_array_equal(np.ravel(getattr(a, key)), np.ravel(getattr(b, key)))
    assert direct.state_derivatives(inp) == written.state_derivatives(inp)
    assert np.ravel(a.thrust)[0] != 0.0


_TURBOPROP = """<?xml version="1.0"?>
<turboprop_engine name="tp">
 <idlen1>60</idlen1><maxn1>100</maxn1><maxpower>500</maxpower>
 <ielumaxtorque unit="FT*LB">1000</ielumaxtorque>
 <function name="EnginePowerVC"><table>
  <independentVar lookup="row">atmosphere/P-psf</independentVar>
  <independentVar lookup="column">velocities/ve-kts</independentVar>
  <tableData>
          0    200
   1000  0.4   0.5
   2000  0.9   1.1
  </tableData></table></function>
 <table name="EnginePowerRPM_N1" type="internal"><tableData>
          60    100
   1000   50    300
   3000  150    700
 </tableData></table>
</turboprop_engine>
"""
_PROPELLER = """<?xml version="1.0"?>
<propeller name="p"><ixx>5</ixx><diameter unit="IN">96</diameter><gearratio>10</gearratio>
 <minpitch>20</minpitch><maxpitch>20</maxpitch>
 <table name="C_THRUST" type="internal"><tableData> 0 0.10 2 -0.10 </tableData></table>
 <table name="C_POWER" type="internal"><tableData> 0 0.05 2 0.01 </tableData></table>
</propeller>
"""


def test_turboprop_power_against_its_tables(tmp_path):
    """An FGTurboProp at steady state, by hand from its tables: N1 = 60 + 40 T, power =
    EnginePowerRPM_N1(N, N1) EnginePowerVC(p, V_e) (bilinear), capped at maxpower; at the
    steady propeller speed the engine power equals C_P rho n^3 D^5 and T = C_T rho n^2 D^4
    (C_T, C_P linear in J)."""
    from symfd.aircraft.aero import AeroInput
    from symfd.jsbsim.piston import build_piston_propulsion
    from symfd.jsbsim.xmlsafe import parse_xml

    (tmp_path / "tp.xml").write_text(_TURBOPROP)
    (tmp_path / "p.xml").write_text(_PROPELLER)
    (tmp_path / "t.xml").write_text("<thruster><location unit='IN'><x>0</x></location>"
                                    "</thruster>")
    nodes = [parse_xml(tmp_path / f) for f in ("tp.xml", "p.xml", "t.xml")]
    propulsion = build_piston_propulsion([tuple(nodes)], [(1.0, 0.0, 0.0)], "throttle")
    engine = propulsion.engines[0]
    air = {"atmosphere/P-psf": 1500.0, "velocities/ve-kts": 100.0}
    throttle, rpm = 0.5, 2000.0
    n1 = 60 + 40 * throttle                                     # 80: halfway in N1
    table = (0.5 * (50 + 300) + 0.5 * (150 + 700)) / 2          # halfway in RPM too
    factor = (0.4 + 0.5 + 0.9 + 1.1) / 4                        # halfway in p and V_e
    assert n1 == 80.0
    assert engine.engine.power_hp(rpm, throttle, air) == pytest.approx(table * factor,
                                                                        rel=1e-14)
    assert engine.engine.power_hp(3000.0, 1.0, {**air, "atmosphere/P-psf": 2000.0}) == 500.0
    speed, rho, d = 68.0, 1.0, 8.0
    inp = AeroInput(airspeed=speed, alpha=0.0, beta=0.0, p=0.0, q=0.0, r=0.0, mach=0.2,
                    density=rho, speed_of_sound=340.0, qbar=0.5 * rho * speed**2,
                    altitude=1000.0, controls={"throttle": throttle})

    def rate(n):
        state = type(inp)(**{**inp.__dict__, "states": {engine.state.name: n}})
        return float(propulsion.state_derivatives(state)[engine.state.name])

    n = brentq(rate, 0.1, 30.0, xtol=1e-15, rtol=1e-15)
    rps = n * engine.rated_speed / (2 * math.pi)
    assert engine.rated_speed == pytest.approx(3000 / 10 * 2 * math.pi / 60, rel=1e-15)
    j = speed / FT / (rps * d)
    rho_ft = rho / (SLUG / FT**3)
    state = type(inp)(**{**inp.__dict__, "states": {engine.state.name: n}})
    values = propulsion.engine_values(state)[0]
    air_now = propulsion.air(inp)
    assert values["power"] / 550 == pytest.approx(engine.engine.power_hp(
        rps * 60 * 10, throttle, air_now), rel=1e-12)
    assert values["power"] == pytest.approx((0.05 - 0.02 * j) * rho_ft * rps**3 * d**5,
                                            rel=1e-9)
    assert values["thrust"] == pytest.approx((0.10 - 0.10 * j) * rho_ft * rps**2 * d**4,
                                             rel=1e-12)


def _tiny_propeller_aircraft(tmp_path, engine: str, propeller: str = _PROPELLER,
                             p_factor: str = "10") -> Path:
    """test_jsbsim_import's small aircraft with one engine driving a propeller."""
    from test_jsbsim_import import _TINY

    (tmp_path / "Engines").mkdir()
    (tmp_path / "Engines" / "eng.xml").write_text(engine)
    (tmp_path / "Engines" / "prop.xml").write_text(propeller)
    propulsion = ("<propulsion><engine file='eng'><thruster file='prop'><location unit='IN'>"
                  f"<x>50</x><y>0</y><z>0</z></location><p_factor>{p_factor}</p_factor></thruster>"
                  "</engine></propulsion>")
    xml = tmp_path / "tiny.xml"
    xml.write_text(_TINY.replace(" <aerodynamics>", propulsion + "\n <aerodynamics>"))
    return xml


@pytest.mark.parametrize("engine, propeller, p_factor, message", [
    ("<piston_engine><displacement unit='GALLON'>300</displacement></piston_engine>",
     _PROPELLER, "10", r"eng\.xml:1: <displacement unit='GALLON'>: expected one of \['CC', "
                       r"'IN3', 'M3'\]"),
    (_TURBOPROP, _PROPELLER, "-1", r"tiny\.xml:\d+: <p_factor>: expected a value >= 0, got "
                                   r"-1\.0"),
    (_TURBOPROP, _PROPELLER.replace("C_POWER", "C_Q"), "10",
     r"prop\.xml:2: <propeller>: expected a <table name='C_POWER'>, got tables "
     r"\['C_Q', 'C_THRUST'\]"),
])
def test_bad_engine_data_is_one_line(tmp_path, capsys, engine, propeller, p_factor, message):
    """Bad engine or propeller data: `symfd import-jsbsim` exits 2 with one line naming the
    file:line, the bad value and what was expected."""
    from symfd.cli import main

    xml = _tiny_propeller_aircraft(tmp_path, engine, propeller, p_factor)
    assert main(["import-jsbsim", str(xml)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1
    assert re.search(message, err), err


def test_unsupported_engine_is_recorded_by_name(tmp_path):
    """A supercharged piston engine is not imported: the aircraft has no thrust and the
    recorded assumption names the construct and its file:line."""
    engine = "<piston_engine>\n<numboostspeeds>1</numboostspeeds>\n</piston_engine>"
    imported = import_jsbsim(_tiny_propeller_aircraft(tmp_path, engine))
    assert imported.aircraft.propulsion is None
    assert any(re.search(r"no thrust \(supercharged <piston_engine> \(numboostspeeds\) "
                         r"\(.*eng\.xml:2\)\)", a) for a in imported.assumptions)


@pytest.mark.parametrize("name", ["pa28", "c182"])
@pytest.mark.parametrize("maneuver", [{}, {"maneuver": "turn", "turn_rate": 0.05}])
def test_constant_speed_trim_is_a_governor_steady_state(name, maneuver):
    """Level flight and a 3 deg/s turn at the reference condition trim (to 1e-8) with
    the propeller governed at maxrpm (propeller_rpm_reduction 0): JSBSim's governor law
    is steady either at RPM = maxrpm with the blade inside [minpitch, maxpitch], or with
    the blade at a limit and the RPM on that limit's side (fine: below, coarse: above)."""
    aircraft = import_jsbsim(f"jsbsim:{name}", **_SURFACES).aircraft
    model = build_model(aircraft)
    result = trim(model, altitude=1000.0, airspeed=aircraft.reference_condition["airspeed"],
                  **maneuver)
    assert result.max_residual < 1e-8
    engine = aircraft.propulsion.engines[0]
    governor = engine.propeller.governor
    states = list(model.states.names)
    rpm = result.x[states.index(engine.state.name)] * engine.rated_speed * 60 / (2 * math.pi)
    blade = float(engine.blade_angle(result.x[states.index(engine.pitch_state.name)]))
    if governor.min_pitch < blade < governor.max_pitch:
        assert rpm == pytest.approx(governor.max_rpm, rel=1e-9)
    else:
        assert (blade == governor.min_pitch and rpm < governor.max_rpm) or (
            blade == governor.max_pitch and rpm > governor.max_rpm)


@pytest.mark.parametrize("speed", [0.0, -0.3])
def test_a_propeller_at_rest_is_refused_not_nan(speed):
    """The advance ratio J = V/(nD) and the piston speed are undefined at n = 0: the model's
    numeric call names the state and the expected domain instead of returning NaN."""
    from symfd.errors import ModelError

    model = build_model(import_jsbsim("jsbsim:c172x").aircraft)
    values = {"u": 50.0, "z": -1000.0, "propeller_speed_0": speed}
    x = model.state_vector(values)
    with pytest.raises(ModelError, match=r"propeller_speed_0 = .*: expected a turning "
                                         r"propeller \(> 0"):
        model.dynamics(x, model.input_vector(), model.default_parameters)
    x_ok = model.state_vector({**values, "propeller_speed_0": 0.8})
    assert np.all(np.isfinite(model.dynamics(x_ok, model.input_vector(),
                                             model.default_parameters)))
