"""Engines of imported JSBSim aircraft read what the flight-control chain writes
(symfd.jsbsim.engine_inputs), checked against JSBSim itself with its own chain (run on
stripped temporary copies that open no sockets and write no files: see
tests/jsbsim_support.py)."""

from __future__ import annotations

import math
import re

import numpy as np
import pytest
from jsbsim_support import _jsbsim_level_trim, _sandbox, _symfd_input, run_engines_at

from symfd.jsbsim import import_jsbsim
from symfd.jsbsim.aero import FT, LBF

jsbsim = pytest.importorskip("jsbsim")

_AIR = ("atmosphere/P-psf", "atmosphere/T-R", "propulsion/pt-lbs_sqft")

_F16_HELD = ("fcs/lef-pos-rad", "fcs/flaperon-mix-rad", "fcs/aileron-pos-rad")
"""Properties the f16's aerodynamics read from the channels removed from its test copy,
declared 0 there (for JSBSim and symfd alike)."""


def _fdm(tmp, name):
    fdm = jsbsim.FGFDMExec(str(tmp), None)
    fdm.set_debug_level(0)
    assert fdm.load_model(name)
    return fdm


@pytest.fixture(scope="module")
def f16_throttle_chain(tmp_path_factory):
    """(JSBSim, symfd import with the chain) of an f16 copy whose flight control keeps
    only its Throttle channel (``fcs/throttle-cmd-norm`` x 2 -> ``fcs/throttle-pos-norm``,
    the afterburner range 1 to 2): its pitch law reads the load factor, which symfd does
    not import."""
    tmp = tmp_path_factory.mktemp("f16chain")
    xml = _sandbox("f16", tmp)
    text = re.sub(r'<channel name="(?!Throttle")[^"]*">.*?</channel>', "", xml.read_text(),
                  flags=re.S)
    held = "".join(f'<property value="0">{p}</property>' for p in _F16_HELD)
    assert '<flight_control name="F-16 FC">' in text
    xml.write_text(text.replace('<flight_control name="F-16 FC">',
                                '<flight_control name="F-16 FC">' + held))
    return _fdm(tmp, "f16"), import_jsbsim(xml)


@pytest.fixture(scope="module")
def t38_chain(tmp_path_factory):
    """(JSBSim, symfd import with its whole chain) of the T38: two J85 with afterburners,
    each throttle command x 2 into its fcs/throttle-pos-norm[i]."""
    tmp = tmp_path_factory.mktemp("t38chain")
    xml = _sandbox("T38", tmp)
    return _fdm(tmp, "T38"), import_jsbsim(xml)


_POSITIONS = {"f16_throttle_chain": ("fcs/throttle-pos-norm",),
              "t38_chain": ("fcs/throttle-pos-norm", "fcs/throttle-pos-norm[1]")}
"""The throttle position each engine of the aircraft's chain writes."""


@pytest.mark.parametrize("pair", sorted(_POSITIONS))
@pytest.mark.parametrize("h_ft, mach", [(10000.0, 1.2), (30000.0, 0.8)])
def test_engines_read_the_doubled_throttle_command(request, pair, h_ft, mach):
    """With the chain imported the control is JSBSim's throttle command (0 to 1) and each
    engine reads the position the chain writes, twice the command: at commands through
    military (0.5) into the afterburner (up to 1) each engine's thrust and the propulsive
    force and moment equal JSBSim's FGTurbine::Trim values (propulsion/set-running) to
    1e-9 (f16: one engine; T38: two, each with its own position)."""
    fdm, imported = request.getfixturevalue(pair)
    aircraft = imported.aircraft
    throttle = aircraft.control("throttle")
    assert (throttle.min, throttle.max, throttle.role) == (0.0, 1.0, "thrust")
    assert aircraft.propulsion.inputs.wiring == tuple({"throttle": p} for p in _POSITIONS[pair])
    n = len(aircraft.propulsion.engines)
    g = fdm.get_property_value
    for command in (0.2, 0.49, 0.5, 0.65, 0.875, 1.0):
        run_engines_at(fdm, h_ft, mach, command, n)
        assert all(g(f"fcs/throttle-pos-norm[{i}]") == pytest.approx(2 * command, rel=1e-15)
                   for i in range(n))
        inp, _ = _symfd_input(fdm, aircraft)
        inp = type(inp)(**{**inp.__dict__, "controls": {**inp.controls, "throttle": command}})
        over = {"atmosphere/density-altitude": g("atmosphere/density-altitude")}
        thrusts = aircraft.propulsion.thrusts_lbf(inp, over)
        np.testing.assert_allclose(np.asarray(thrusts, dtype=float), [
            g(f"propulsion/engine[{i}]/thrust-lbs") for i in range(n)], rtol=1e-9)
        force, moment = aircraft.propulsion.thrust(inp, over)
        ref_f = np.array([g(f"forces/fb{a}-prop-lbs") for a in "xyz"]) * LBF
        ref_m = np.array([g(f"moments/{a}-prop-lbsft") for a in "lmn"]) * LBF * FT
        np.testing.assert_allclose(np.ravel(force), ref_f, rtol=1e-9,
                                   atol=1e-9 * abs(ref_f).max())
        np.testing.assert_allclose(np.ravel(moment), ref_m, rtol=1e-9,
                                   atol=1e-9 * abs(ref_f).max() * FT)  # 1e-9 of F x 1 ft


@pytest.fixture(scope="module")
def c172x_chain(tmp_path_factory):
    """(JSBSim, symfd import with the chain) of the c172x, whose automatic mixture
    control (a <system>) writes fcs/mixture-cmd-norm from the ambient pressure."""
    tmp = tmp_path_factory.mktemp("c172xchain")
    xml = _sandbox("c172x", tmp)
    return tmp, _fdm(tmp, "c172x"), import_jsbsim(xml)


@pytest.mark.parametrize("h_ft, mach", [(4000.0, 0.16), (9000.0, 0.15)])
def test_c172x_engine_reads_the_chain_mixture(c172x_chain, tmp_path, h_ft, mach):
    """After JSBSim's full trim (its FCS runs between the engine's steady-state marches)
    the engine burns the mixture the chain writes, P/2117 psf, not the 1.3 p/p_sl of
    propulsion/set-running; symfd's engine reads the same value through the imported
    chain, and at JSBSim's state (commands, propeller RPM, air data) its engine power,
    thrust and the propulsive force and moment equal JSBSim's to 1e-9."""
    _, fdm, imported = c172x_chain
    aircraft = imported.aircraft
    assert aircraft.propulsion.inputs.wiring == ({"mixture": "fcs/mixture-cmd-norm"},)
    _jsbsim_level_trim(fdm, tmp_path, h_ft, mach)
    g = fdm.get_property_value
    mixture = g("fcs/mixture-pos-norm[0]")
    assert mixture == pytest.approx(g("atmosphere/P-psf") / 2117.0, rel=1e-12)
    assert abs(mixture - 1.3 * g("atmosphere/delta")) > 0.1
    inp, _ = _symfd_input(fdm, aircraft)
    engine = aircraft.propulsion.engines[0]
    speed = g("propulsion/engine[0]/propeller-rpm") * 2 * math.pi / 60
    inertial = {k: g(f"velocities/{k}i-rad_sec") for k in "pqr"}
    inp = type(inp)(**{**inp.__dict__, **inertial,
                       "controls": {**inp.controls, "throttle": g("fcs/throttle-cmd-norm[0]")},
                       "states": {engine.state.name: speed / engine.rated_speed}})
    over = {k: g(k) for k in _AIR}
    (throttle, air, _), = aircraft.propulsion.engine_inputs(inp, over)
    assert float(air["fcs/mixture-pos-norm"]) == pytest.approx(mixture, rel=1e-12)
    values = aircraft.propulsion.engine_values(inp, over)[0]
    assert float(values["power"]) / 550 == pytest.approx(g("propulsion/engine[0]/power-hp"),
                                                         rel=1e-9)
    assert float(values["thrust"]) == pytest.approx(g("propulsion/engine[0]/thrust-lbs"),
                                                    rel=1e-9)
    force, moment = aircraft.propulsion.thrust(inp, over)
    ref_f = np.array([g(f"forces/fb{a}-prop-lbs") for a in "xyz"]) * LBF
    ref_m = np.array([g(f"moments/{a}-prop-lbsft") for a in "lmn"]) * LBF * FT
    np.testing.assert_allclose(np.ravel(force), ref_f, rtol=1e-9, atol=1e-9 * abs(ref_f).max())
    np.testing.assert_allclose(np.ravel(moment), ref_m, rtol=1e-9,
                               atol=1e-9 * abs(ref_m).max())


@pytest.fixture(scope="module")
def pa28_governor_chain(tmp_path_factory):
    """(JSBSim, symfd import with the chain) of a pa28 copy (constant-speed propeller)
    whose flight control ends with a channel writing the propeller's governor setting,
    fcs/advance-pos-norm = flap command + 0.5."""
    tmp = tmp_path_factory.mktemp("pa28chain")
    xml = _sandbox("pa28", tmp)
    text = xml.read_text()
    end = text.index("</flight_control>")
    channel = ('<channel name="Governor"><summer name="fcs/advance-pos-norm">'
               "<input>fcs/flap-cmd-norm</input><bias>0.5</bias></summer></channel>")
    xml.write_text(text[:end] + channel + text[end:])
    return _fdm(tmp, "pa28"), import_jsbsim(xml)


@pytest.mark.parametrize("flap", [0.0, 0.2])
def test_governor_reads_the_chain_advance(pa28_governor_chain, flap):
    """The chain writes the governor setting, so the importer's governor control is gone
    and the governor reads the chain's fcs/advance-pos-norm (JSBSim's own chain gives 0.5
    + flap command at the same state, to round-off): symfd's level trim at the reference
    condition (flap command held) is steady with the blade inside its range at
    FGPropeller's governed speed minrpm + advance (maxrpm - minrpm), to 1e-9."""
    from symfd.eom import build_model
    from symfd.trim import trim

    fdm, imported = pa28_governor_chain
    aircraft = imported.aircraft
    assert "propeller_rpm_reduction" not in aircraft.control_names
    assert not any("propeller_rpm_reduction" in a for a in imported.assumptions)
    assert aircraft.propulsion.inputs.wiring == ({"advance": "fcs/advance-pos-norm"},)
    fdm["ic/h-sl-ft"] = 3281.0
    fdm["ic/vt-fps"] = aircraft.reference_condition["airspeed"] / FT
    fdm["fcs/flap-cmd-norm"] = flap
    fdm.run_ic()
    advance = fdm.get_property_value("fcs/advance-pos-norm[0]")
    assert advance == pytest.approx(0.5 + flap, rel=1e-15)
    inp, _ = _symfd_input(fdm, aircraft)
    (_, _, symfd_advance), = aircraft.propulsion.engine_inputs(inp)
    assert float(symfd_advance) == pytest.approx(advance, rel=1e-15)
    model = build_model(aircraft)
    result = trim(model, altitude=1000.0, airspeed=aircraft.reference_condition["airspeed"],
                  fix={"flap_cmd_norm": flap})
    assert result.max_residual < 1e-8
    engine = aircraft.propulsion.engines[0]
    governor = engine.propeller.governor
    states = list(model.states.names)
    rpm = result.x[states.index(engine.state.name)] * engine.rated_speed * 60 / (2 * math.pi)
    blade = float(engine.blade_angle(result.x[states.index(engine.pitch_state.name)]))
    assert governor.min_pitch < blade < governor.max_pitch
    assert rpm == pytest.approx(governor.min_rpm + advance * (governor.max_rpm
                                                              - governor.min_rpm), rel=1e-9)


@pytest.mark.parametrize("pair", ["t38_chain", "c172x_chain", "pa28_governor_chain"])
def test_toml_round_trip_keeps_the_engine_wiring(request, tmp_path, pair):
    """The aircraft file of an import with the chain (aircraft_toml, `symfd import-jsbsim
    --out`) wires the same engine inputs to the chain (T38 throttles, c172x mixture, the
    pa28 copy's governor setting) and gives the same thrust, moments and engine-state
    rates at a manoeuvring state with the afterburner lit, to the last bit."""
    from symfd.aircraft import load_aircraft
    from symfd.aircraft.aero import AeroInput
    from symfd.jsbsim.tomlfile import aircraft_toml

    imported = request.getfixturevalue(pair)[-1]
    out = tmp_path / "wired.toml"
    out.write_text(aircraft_toml(imported.aircraft, imported.assumptions, imported.source))
    direct, written = imported.aircraft, load_aircraft(out)
    assert written.control_names == direct.control_names
    assert written.propulsion.inputs.wiring == direct.propulsion.inputs.wiring
    states = {v.name: 0.8 if v.unit == "-" else 0.3 for v in direct.extra_states}
    inp = AeroInput(airspeed=150.0, alpha=0.07, beta=0.03, p=0.1, q=0.05, r=-0.04, mach=0.45,
                    density=1.0, speed_of_sound=330.0, qbar=11250.0, altitude=1500.0,
                    controls={c: 0.7 if c == "throttle" else 0.1 for c in direct.control_names},
                    cg=(0.1, 0.0, 0.05), states=states)
    a, b = (ac.evaluate(ac.complete_input(inp)) for ac in (direct, written))
    for key in ("force", "moment", "thrust", "thrust_moment"):
        np.testing.assert_array_equal(np.ravel(getattr(a, key)), np.ravel(getattr(b, key)))
    assert direct.state_derivatives(inp) == written.state_derivatives(inp)
    assert np.ravel(a.thrust)[0] != 0.0


@pytest.fixture(scope="module")
def concorde_chain(tmp_path_factory):
    """(JSBSim, symfd import with the chain) of the Concorde, whose engines' IdleThrust
    table looks up fcs/ground-idle, a property its <propulsion> declares (no value: 0)."""
    tmp = tmp_path_factory.mktemp("concorde")
    xml = _sandbox("Concorde", tmp)
    return _fdm(tmp, "Concorde"), import_jsbsim(xml)


@pytest.mark.parametrize("h_ft, mach", [(3000.0, 0.3), (30000.0, 0.9)])
def test_turbine_tables_read_declared_properties(concorde_chain, h_ft, mach):
    """The Concorde's four turbines, whose IdleThrust reads fcs/ground-idle (resolved as
    the chain's declared value 0), give JSBSim's FGTurbine::Trim thrust to 1e-9 at
    throttle commands from idle to military."""
    fdm, imported = concorde_chain
    aircraft = imported.aircraft
    assert "fcs/ground-idle" in aircraft.propulsion.inputs.reads
    n = len(aircraft.propulsion.engines)
    g = fdm.get_property_value
    for command in (0.0, 0.3, 0.8, 1.0):
        run_engines_at(fdm, h_ft, mach, command, n)
        assert g("fcs/ground-idle") == 0.0
        inp, _ = _symfd_input(fdm, aircraft)
        inp = type(inp)(**{**inp.__dict__, "controls": {**inp.controls, "throttle": command}})
        over = {"atmosphere/density-altitude": g("atmosphere/density-altitude")}
        thrusts = aircraft.propulsion.thrusts_lbf(inp, over)
        np.testing.assert_allclose(np.asarray(thrusts, dtype=float), [
            g(f"propulsion/engine[{i}]/thrust-lbs") for i in range(n)], rtol=1e-9)
