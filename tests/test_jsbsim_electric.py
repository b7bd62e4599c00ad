"""Electric engines (``FGElectric``) driving propellers, against JSBSim itself: the
shipped c172x and c172r on stripped temporary copies (no sockets, no files written)
whose piston engine is replaced by an electric one."""

from __future__ import annotations

import math
import re
import shutil
from pathlib import Path

import numpy as np
import pytest
from scipy.optimize import brentq

from symfd.aircraft import load_aircraft
from symfd.aircraft.aero import AeroInput
from symfd.errors import AircraftError
from symfd.jsbsim import import_jsbsim
from symfd.jsbsim.aero import FT, LBF
from symfd.jsbsim.electric import BrushlessMotor, ElectricEngine
from symfd.jsbsim.tomlfile import aircraft_toml

jsbsim = pytest.importorskip("jsbsim")

from jsbsim_support import _sandbox, _symfd_input  # noqa: E402

_ENGINES = {"c172x": ("eng_io320", "prop_75in2f", '<power unit="WATTS"> 70000 </power>'),
            "c172r": ("engIO360C", "prop_Clark_Y7570", '<power unit="HP"> 90 </power>')}
"""Aircraft -> (its piston engine and propeller files, the electric power replacing it)."""


_FROZEN = ("rate/rotational", "rate/translational", "position/rotational",
           "position/translational")
"""JSBSim's integrators (``simulation/integrator/...``), set to none (0): the aircraft's
state stays at its initial condition while the propeller's own speed integrates."""


def _with_engine(name: str, tmp_path_factory, engine: str, propeller: str | None = None):
    """(JSBSim FGFDMExec, symfd aircraft, fcs=False) of a stripped copy of aircraft
    ``name`` whose engine file is ``engine`` (and propeller file ``propeller``); an
    engine ``motor`` is an ``<electric_engine>`` of the copy's ``Engines`` folder with
    the aircraft's power of :data:`_ENGINES`."""
    tmp = tmp_path_factory.mktemp(f"electric_{name}")
    xml = _sandbox(name, tmp)
    piston, prop, power = _ENGINES[name]
    if engine == "motor":
        (xml.parent / "Engines").mkdir(exist_ok=True)
        (xml.parent / "Engines" / "motor.xml").write_text(
            f'<?xml version="1.0"?>\n<electric_engine name="motor">\n {power}\n'
            "</electric_engine>\n")
    text = xml.read_text()
    assert text.count(f'<engine file="{piston}">') == 1
    text = text.replace(f'<engine file="{piston}">', f'<engine file="{engine}">')
    xml.write_text(text if propeller is None else text.replace(
        f'<thruster file="{prop}">', f'<thruster file="{propeller}">'))
    fdm = jsbsim.FGFDMExec(str(tmp), None)
    fdm.set_debug_level(0)
    assert fdm.load_model(name)
    for k in _FROZEN:
        fdm[f"simulation/integrator/{k}"] = 0
    return fdm, import_jsbsim(xml, fcs=False).aircraft


@pytest.fixture(scope="module", params=sorted(_ENGINES))
def electric_pair(request, tmp_path_factory):
    """An aircraft whose engine is an ``<electric_engine>`` of the aircraft's own
    ``Engines`` folder (the c172x 70 kW, the c172r 90 hp)."""
    return _with_engine(request.param, tmp_path_factory, "motor")


@pytest.fixture(scope="module", params=sorted(_ENGINES))
def brushless_pair(request, tmp_path_factory):
    """An aircraft whose engine is the package's DJI E305 brushless motor driving the
    DJI 9450 propeller (the F450's)."""
    return _with_engine(request.param, tmp_path_factory, "DJI_E305", "DJI_9450")


@pytest.mark.parametrize("h_ft, speed_fps, alpha_deg, throttle", [
    (3000.0, 150.0, 2.0, 0.6), (8000.0, 110.0, 5.0, 1.0)])
def test_electric_engine_equals_jsbsim_steady_state(electric_pair, h_ft, speed_fps,
                                                    alpha_deg, throttle):
    """JSBSim run in time with the aircraft's state held (its integrators off) spins the
    propeller up to its steady speed. (``propulsion/set-running`` cannot: its 0.5 s march
    from rest 2-cycles between 0 and a huge speed.) With JSBSim's air data, symfd's
    steady propeller speed (dOmega/dt = 0) equals JSBSim's RPM, and there the engine
    power (``FGElectric``: rated power x throttle), thrust, torque and the propulsive
    force and moment equal JSBSim's, 1e-9."""
    _check_steady_state(*electric_pair, h_ft, speed_fps, alpha_deg, throttle)


@pytest.mark.parametrize("h_ft, speed_fps, alpha_deg, throttle", [
    (1000.0, 30.0, 2.0, 0.5), (5000.0, 50.0, 4.0, 0.9)])
def test_brushless_motor_equals_jsbsim_steady_state(brushless_pair, h_ft, speed_fps,
                                                    alpha_deg, throttle):
    """As :func:`test_electric_engine_equals_jsbsim_steady_state` for a brushless DC motor
    (``FGBrushLessDCMotor``: the current, the torque above the no-load current, the power
    at the propeller's speed): steady RPM, power, thrust, torque, force and moment equal
    JSBSim's, 1e-9."""
    _check_steady_state(*brushless_pair, h_ft, speed_fps, alpha_deg, throttle)


def _check_steady_state(fdm, aircraft, h_ft, speed_fps, alpha_deg, throttle) -> None:
    fdm["ic/h-sl-ft"] = h_ft
    fdm["ic/vt-fps"] = speed_fps
    fdm["ic/alpha-deg"] = alpha_deg
    fdm["fcs/throttle-cmd-norm"] = throttle
    fdm.run_ic()
    g = fdm.get_property_value
    rpms = []
    for _ in range(2):  # converged: another 50 s change nothing
        for _ in range(6000):
            assert fdm.run()
        rpms.append(g("propulsion/engine[0]/propeller-rpm"))
    assert rpms[0] == pytest.approx(rpms[1], rel=1e-12)
    assert g("velocities/vt-fps") == pytest.approx(speed_fps, rel=1e-12)
    inp, _ = _symfd_input(fdm, aircraft)
    assert inp.controls["throttle"] == throttle
    inertial = {k: g(f"velocities/{k}i-rad_sec") for k in "pqr"}  # the gyroscopic moment's
    inp = type(inp)(**{**inp.__dict__, **inertial})
    propulsion = aircraft.propulsion
    engine = propulsion.engines[0]
    assert isinstance(engine.engine, ElectricEngine | BrushlessMotor)
    # JSBSim's power-hp: FGElectric's P / 550, FGBrushLessDCMotor's P 1.3558 / 745.7
    hp = 550.0 if isinstance(engine.engine, ElectricEngine) else 745.7 / 1.3558

    def with_speed(state):
        return type(inp)(**{**inp.__dict__, "states": {engine.state.name: state}})

    def rate(state):
        return float(propulsion.state_derivatives(with_speed(state))[engine.state.name])

    state = brentq(rate, 0.2, 3.0, xtol=1e-15, rtol=1e-15)
    omega = state * engine.rated_speed
    assert omega * 60 / (2 * math.pi) == pytest.approx(rpms[1], rel=1e-9)
    values = propulsion.engine_values(with_speed(state))[0]
    assert values["power"] / hp == pytest.approx(g("propulsion/engine[0]/power-hp"), rel=1e-9)
    assert values["power"] == pytest.approx(g("propulsion/engine[0]/propeller-power-ftlbps"),
                                            rel=1e-9)
    assert values["thrust"] == pytest.approx(g("propulsion/engine[0]/thrust-lbs"), rel=1e-9)
    torque = g("propulsion/engine[0]/propeller-torque-ftlb")
    assert values["power"] / omega == pytest.approx(abs(torque), rel=1e-9)
    force, moment = propulsion.thrust(with_speed(state))
    ref_f = np.array([g(f"forces/fb{a}-prop-lbs") for a in "xyz"]) * LBF
    ref_m = np.array([g(f"moments/{a}-prop-lbsft") for a in "lmn"]) * LBF * FT
    np.testing.assert_allclose(np.ravel(force), ref_f, rtol=1e-9, atol=1e-9 * abs(ref_f).max())
    np.testing.assert_allclose(np.ravel(moment), ref_m, rtol=1e-9,
                               atol=1e-9 * abs(ref_m).max())


def _with_motor(tmp_path, pair, power: str, tag: str = "electric_engine") -> Path:
    """A copy of the aircraft of ``pair`` whose motor file is a ``<tag>`` holding
    ``power``."""
    source = Path(pair[1].source)
    copy = tmp_path / "copy"
    shutil.copytree(source.parent, copy)
    (copy / "Engines" / "motor.xml").write_text(
        f'<?xml version="1.0"?>\n<{tag} name="motor">\n {power}\n</{tag}>\n')
    return copy / source.name


@pytest.mark.parametrize("power, message", [
    ('<power unit="PS"> 90 </power>', r"<power unit='PS'>: expected one of \['HP', 'WATTS'\]"),
    ('<power unit="WATTS"> -5 </power>', r"expected a power > 0, got -5.0 W")])
def test_bad_electric_engine_is_one_line(electric_pair, tmp_path, power, message):
    """A power unit JSBSim cannot convert to watts or a power <= 0 is refused, naming the
    file and line."""
    with pytest.raises(AircraftError, match=r"motor\.xml:\d+: .*" + message):
        import_jsbsim(_with_motor(tmp_path, electric_pair, power), fcs=False)


def test_unread_electric_element_is_recorded(electric_pair, tmp_path):
    """An element FGElectric does not read leaves the aircraft without thrust, recorded
    by name, file and line."""
    imported = import_jsbsim(_with_motor(tmp_path, electric_pair,
                                         "<power>1</power><maxrpm>9</maxrpm>"), fcs=False)
    assert imported.aircraft.propulsion is None
    assert any(re.search(r"propulsion not imported: .*<electric_engine> <maxrpm> \(.*motor"
                         r"\.xml:\d+\)", a) for a in imported.assumptions)


_BLDC = ("<velocityconstant>960</velocityconstant><coilresistance>0.117</coilresistance>"
         "<noloadcurrent>0.45</noloadcurrent><maxvolts>14.63</maxvolts>")


@pytest.mark.parametrize("body, message", [
    (_BLDC.replace("<coilresistance>0.117</coilresistance>", ""),
     r"<brushless_dc_motor>: expected <coilresistance> \(mandatory\), got none"),
    (_BLDC.replace("<maxvolts>", '<maxvolts unit="KV">'),
     r"<maxvolts unit='KV'>: expected 'VOLTS'"),
    (_BLDC.replace("960", "0"), r"<velocityconstant>: expected a value > 0, got 0.0")])
def test_bad_brushless_motor_is_one_line(electric_pair, tmp_path, body, message):
    """A missing mandatory motor constant (as JSBSim refuses it), a foreign unit or a
    constant <= 0 is refused, naming the file and line."""
    with pytest.raises(AircraftError, match=r"motor\.xml:\d+: .*" + message):
        import_jsbsim(_with_motor(tmp_path, electric_pair, body, "brushless_dc_motor"),
                      fcs=False)


def test_toml_round_trip_of_electric_engines_is_exact(electric_pair, tmp_path):
    """The aircraft file written from an import with an electric engine loads into the
    same model: thrust, moments and the propeller-speed derivative equal the direct
    import's to the last bit."""
    _round_trip(electric_pair[1], tmp_path)


def test_toml_round_trip_of_brushless_motors_is_exact(brushless_pair, tmp_path):
    """As :func:`test_toml_round_trip_of_electric_engines_is_exact`, brushless motor."""
    _round_trip(brushless_pair[1], tmp_path)


def _round_trip(aircraft, tmp_path) -> None:
    imported = import_jsbsim(aircraft.source, fcs=False)
    out = tmp_path / "electric.toml"
    out.write_text(aircraft_toml(imported.aircraft, imported.assumptions, imported.source))
    written = load_aircraft(out)
    assert any("FGBrushLessDCMotor" in a for a in imported.assumptions)
    name = aircraft.propulsion.engines[0].state.name
    inp = aircraft.complete_input(AeroInput(
        airspeed=30.0, alpha=0.05, beta=0.02, p=0.01, q=0.02, r=-0.01, mach=0.09,
        density=1.1, speed_of_sound=338.0, qbar=495.0, altitude=500.0,
        controls={c: 0.5 for c in aircraft.control_names}, cg=aircraft.aero.cg,
        states={name: 0.7}))
    a, b = (ac.evaluate(ac.complete_input(inp)) for ac in (imported.aircraft, written))
    for key in ("force", "moment", "thrust", "thrust_moment"):
        np.testing.assert_array_equal(np.ravel(getattr(a, key)), np.ravel(getattr(b, key)))
    rates = [ac.propulsion.state_derivatives(ac.complete_input(inp))[name]
             for ac in (imported.aircraft, written)]
    assert float(rates[0]) == float(rates[1]) != 0.0
