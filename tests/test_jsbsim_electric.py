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

from symfd.errors import AircraftError
from symfd.jsbsim import import_jsbsim
from symfd.jsbsim.aero import FT, LBF
from symfd.jsbsim.electric import ElectricEngine

jsbsim = pytest.importorskip("jsbsim")

from jsbsim_support import _sandbox, _symfd_input  # noqa: E402

_ENGINES = {"c172x": ("eng_io320", "70000"), "c172r": ("engIO360C", "90")}
"""Aircraft -> (its piston engine file, the electric power replacing it: W, or hp)."""


@pytest.fixture(scope="module", params=sorted(_ENGINES))
def electric_pair(request, tmp_path_factory):
    """(JSBSim FGFDMExec, symfd aircraft, fcs=False) of an aircraft whose engine is an
    ``<electric_engine>`` of the aircraft's own ``Engines`` folder (70 kW; 90 hp)."""
    name = request.param
    tmp = tmp_path_factory.mktemp(f"electric_{name}")
    xml = _sandbox(name, tmp)
    piston, power = _ENGINES[name]
    unit = "WATTS" if name == "c172x" else "HP"
    engines = xml.parent / "Engines"
    engines.mkdir(exist_ok=True)
    (engines / "motor.xml").write_text(
        f'<?xml version="1.0"?>\n<electric_engine name="motor">\n'
        f' <power unit="{unit}"> {power} </power>\n</electric_engine>\n')
    text = xml.read_text()
    assert text.count(f'<engine file="{piston}">') == 1
    xml.write_text(text.replace(f'<engine file="{piston}">', '<engine file="motor">'))
    fdm = jsbsim.FGFDMExec(str(tmp), None)
    fdm.set_debug_level(0)
    assert fdm.load_model(name)
    return fdm, import_jsbsim(xml, fcs=False).aircraft


_FROZEN = ("rate/rotational", "rate/translational", "position/rotational",
           "position/translational")
"""JSBSim's integrators (``simulation/integrator/...``), set to none (0): the aircraft's
state stays at its initial condition while the propeller's own speed integrates."""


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
    fdm, aircraft = electric_pair
    for k in _FROZEN:
        fdm[f"simulation/integrator/{k}"] = 0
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
    assert isinstance(engine.engine, ElectricEngine)

    def with_speed(state):
        return type(inp)(**{**inp.__dict__, "states": {engine.state.name: state}})

    def rate(state):
        return float(propulsion.state_derivatives(with_speed(state))[engine.state.name])

    state = brentq(rate, 0.2, 3.0, xtol=1e-15, rtol=1e-15)
    omega = state * engine.rated_speed
    assert omega * 60 / (2 * math.pi) == pytest.approx(rpms[1], rel=1e-9)
    values = propulsion.engine_values(with_speed(state))[0]
    assert values["power"] / 550 == pytest.approx(g("propulsion/engine[0]/power-hp"), rel=1e-9)
    assert values["thrust"] == pytest.approx(g("propulsion/engine[0]/thrust-lbs"), rel=1e-9)
    torque = g("propulsion/engine[0]/propeller-torque-ftlb")
    assert values["power"] / omega == pytest.approx(abs(torque), rel=1e-9)
    force, moment = propulsion.thrust(with_speed(state))
    ref_f = np.array([g(f"forces/fb{a}-prop-lbs") for a in "xyz"]) * LBF
    ref_m = np.array([g(f"moments/{a}-prop-lbsft") for a in "lmn"]) * LBF * FT
    np.testing.assert_allclose(np.ravel(force), ref_f, rtol=1e-9, atol=1e-9 * abs(ref_f).max())
    np.testing.assert_allclose(np.ravel(moment), ref_m, rtol=1e-9,
                               atol=1e-9 * abs(ref_m).max())


def _with_motor(tmp_path, pair, power: str) -> Path:
    """A copy of the aircraft of ``pair`` whose motor file holds ``power``."""
    source = Path(pair[1].source)
    copy = tmp_path / "copy"
    shutil.copytree(source.parent, copy)
    (copy / "Engines" / "motor.xml").write_text(
        f'<?xml version="1.0"?>\n<electric_engine name="motor">\n {power}\n'
        "</electric_engine>\n")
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
