"""The JSBSim flight-control chain (symfd.jsbsim.fcs) against JSBSim itself.

JSBSim runs each aircraft from a stripped temporary copy (no sockets, no files written)
with its trim flag set (actuators and kinematics pass their input through, as at a
steady state) and integration suspended (the state is frozen while the filters settle);
the surface properties it then holds are the reference for symfd's expressions of the
pilot commands.
"""

from __future__ import annotations

import math
import re

import numpy as np
import pytest

from symfd.aircraft import load_aircraft
from symfd.errors import AircraftError, UnsupportedConstructError
from symfd.jsbsim import import_jsbsim
from symfd.jsbsim.aero import FT, JSBSimAero
from symfd.jsbsim.fcs import FlightControl, chain_constants, flight_control_channels
from symfd.jsbsim.xmlsafe import parse_xml

jsbsim = pytest.importorskip("jsbsim")

from jsbsim_support import (  # noqa: E402
    _G_FT,
    _jsbsim_level_trim,
    _sandbox,
    _symfd_input,
    assert_aero_loads_equal_jsbsim,
    assert_newton_step_from_jsbsim,
    jsbsim_trim_model,
    level_residual,
    small_aircraft_xml,
)

_TINY = small_aircraft_xml("fcstest", """ <ground_reactions><contact type="STRUCTURE" name="TAIL">
  <location unit="IN"><x>200</x><y>0</y><z>-10</z></location>
  <static_friction>0.8</static_friction><dynamic_friction>0.5</dynamic_friction>
  <spring_coeff unit="LBS/FT">20000</spring_coeff>
  <damping_coeff unit="LBS/FT/SEC">1000</damping_coeff></contact></ground_reactions>
 <system file="extra"/>
 <flight_control name="fcs">
  <property value="0.25">fcs/knob</property>
  <channel name="Pitch">
   <summer name="Pitch Trim Sum"><input>fcs/elevator-cmd-norm</input>
    <input>fcs/pitch-trim-cmd-norm</input><bias>0.01</bias>
    <clipto><min>-1</min><max>1</max></clipto></summer>
   <aerosurface_scale name="Elevator Control"><input>fcs/pitch-trim-sum</input>
    <range><min>-25</min><max>15</max></range><gain>0.0174533</gain></aerosurface_scale>
   <pure_gain name="Pitch Rate Gain"><input>velocities/q-aero-rad_sec</input>
    <gain>0.5</gain></pure_gain>
   <sensor name="Alpha Sensor"><input>aero/alpha-rad</input><lag>10</lag><gain>2</gain>
    <bias>0.01</bias></sensor>
   <switch name="fcs/alpha-switch"><default value="0"/>
    <test logic="AND" value="fcs/knob">
      fcs/alpha-sensor gt 0.15
      velocities/mach lt 0.9
    </test>
    <test logic="OR" value="-0.1">
      aero/beta-rad gt 0.1
      aero/beta-rad lt -0.1
    </test></switch>
   <integrator name="Trim Integrator"><input>fcs/spoiler-cmd-norm</input><c1>0.1</c1>
   </integrator>
   <summer name="Elevator Sum"><input>fcs/elevator-control</input>
    <input>-fcs/pitch-rate-gain</input><input>fcs/alpha-switch</input>
    <input>fcs/trim-integrator</input></summer>
   <actuator name="Elevator Actuator"><input>fcs/elevator-sum</input><lag>20</lag>
    <rate_limit>2</rate_limit><hysteresis_width>0.01</hysteresis_width>
    <deadband_width>0.004</deadband_width><bias>0.003</bias>
    <clipto><min>-0.4</min><max>0.3</max></clipto><output>fcs/elevator-pos-rad</output>
   </actuator>
  </channel>
  <channel name="Roll">
   <summer name="Roll Sum"><input>fcs/aileron-cmd-norm</input>
    <input>fcs/roll-trim-cmd-norm</input></summer>
   <scheduled_gain name="Aileron Schedule"><input>fcs/roll-sum</input>
    <table><independentVar>velocities/mach</independentVar>
     <tableData> 0.0 1.0
                 0.5 0.6
                 1.0 0.2 </tableData></table><gain>0.3</gain></scheduled_gain>
   <pid name="Roll Damper"><trigger>fcs/knob</trigger>
    <input>velocities/p-aero-rad_sec</input><kp>0.2</kp><ki>0.5</ki><kd>0.01</kd></pid>
   <summer name="Aileron Sum"><input>fcs/aileron-schedule</input><input>-fcs/roll-damper</input>
    <clipto><min>-0.35</min><max>fcs/knob</max></clipto>
    <output>fcs/left-aileron-pos-rad</output></summer>
   <fcs_function name="fcs/aileron-function"><function><product>
    <property>fcs/left-aileron-pos-rad</property><value>-0.8</value></product></function>
    <output>fcs/right-aileron-pos-rad</output></fcs_function>
  </channel>
  <channel name="Yaw">
   <washout_filter name="Yaw Washout"><input>velocities/r-aero-rad_sec</input><c1>1.5</c1>
   </washout_filter>
   <lag_filter name="Yaw Lag"><input>fcs/rudder-cmd-norm</input><c1>8</c1></lag_filter>
   <lead_lag_filter name="Yaw Lead Lag"><input>fcs/yaw-lag</input><c1>0.5</c1><c2>2</c2>
    <c3>0.25</c3><c4>4</c4></lead_lag_filter>
   <second_order_filter name="Yaw Second"><input>fcs/yaw-lead-lag</input><c1>0</c1><c2>0</c2>
    <c3>3</c3><c4>1</c4><c5>2</c5><c6>6</c6></second_order_filter>
   <deadband name="Yaw Deadband"><input>fcs/yaw-trim-cmd-norm</input><width>0.1</width>
    <gain>2</gain></deadband>
   <summer name="Rudder Sum"><input>fcs/yaw-second</input><input>fcs/yaw-washout</input>
    <input>fcs/yaw-deadband</input></summer>
   <aerosurface_scale name="Rudder Control"><input>fcs/rudder-sum</input>
    <zero_centered>false</zero_centered><domain><min>-1</min><max>1</max></domain>
    <range><min>-0.3</min><max>0.4</max></range><output>fcs/rudder-pos-rad</output>
   </aerosurface_scale>
  </channel>
  <channel name="Flaps">
   <kinematic name="Flaps Control"><input>fcs/flap-cmd-norm</input><traverse>
    <setting><position>0</position><time>0</time></setting>
    <setting><position>15</position><time>3</time></setting>
    <setting><position>40</position><time>4</time></setting></traverse>
    <output>fcs/flap-pos-deg</output></kinematic>
  </channel>
 </flight_control>
 <aerodynamics>
  <axis name="LIFT"><function name="aero/lift"><product><property>aero/qbar-area</property>
   <sum><value>0.2</value><product><value>5</value><property>aero/alpha-rad</property></product>
    <product><value>0.3</value><property>fcs/elevator-pos-rad</property></product>
    <product><value>0.01</value><property>fcs/flap-pos-deg</property></product>
    <product><value>0.02</value><property>systems/extra/scaled-flap</property></product>
   </sum></product></function></axis>
  <axis name="DRAG"><function name="aero/drag"><product><property>aero/qbar-area</property>
   <sum><value>0.03</value><product><value>1e-4</value><property>fcs/elevator-pos-deg</property>
   </product><product><value>0.01</value><property>fcs/mag-elevator-pos-rad</property></product>
   </sum></product></function></axis>
  <axis name="SIDE"><function name="aero/side"><product><property>aero/qbar-area</property>
   <sum><product><value>-0.5</value><property>aero/beta-rad</property></product>
    <product><value>0.2</value><property>fcs/rudder-pos-rad</property></product></sum>
   </product></function></axis>
  <axis name="ROLL"><function name="aero/roll"><product><property>aero/qbar-area</property>
   <property>metrics/bw-ft</property><sum>
    <product><value>-0.1</value><property>aero/beta-rad</property></product>
    <product><value>0.1</value><property>fcs/left-aileron-pos-rad</property></product>
    <product><value>-0.1</value><property>fcs/right-aileron-pos-rad</property></product>
   </sum></product></function></axis>
  <axis name="PITCH"><function name="aero/pitch"><product><property>aero/qbar-area</property>
   <property>metrics/cbarw-ft</property><sum><value>0.02</value>
    <product><value>-0.8</value><property>aero/alpha-rad</property></product>
    <product><value>-1.2</value><property>fcs/elevator-pos-rad</property></product></sum>
   </product></function></axis>
  <axis name="YAW"><function name="aero/yaw"><product><property>aero/qbar-area</property>
   <property>metrics/bw-ft</property><sum>
    <product><value>0.1</value><property>aero/beta-rad</property></product>
    <product><value>-0.08</value><property>fcs/rudder-pos-rad</property></product></sum>
   </product></function></axis>
 </aerodynamics>
</fdm_config>
""", cg_in=(104, 0, 0), version=' version="2.0" release="ALPHA"', metrics="""
  <location name="EYEPOINT" unit="IN"><x>50</x><y>0</y><z>20</z></location>
  <location name="VRP" unit="IN"><x>0</x><y>0</y><z>0</z></location>""")

_EXTRA = """<?xml version="1.0"?>
<system name="extra">
 <property value="1.5">systems/extra/gain</property>
 <channel name="Extra">
  <pure_gain name="systems/extra/scaled-flap"><input>fcs/flap-cmd-norm</input>
   <gain>systems/extra/gain</gain></pure_gain>
 </channel>
</system>
"""

_TINY_SURFACES = ("fcs/elevator-pos-rad", "fcs/elevator-pos-deg", "fcs/mag-elevator-pos-rad",
                  "fcs/left-aileron-pos-rad", "fcs/right-aileron-pos-rad", "fcs/rudder-pos-rad",
                  "fcs/flap-pos-deg", "systems/extra/scaled-flap", "fcs/alpha-switch",
                  "fcs/roll-damper", "fcs/yaw-second", "fcs/yaw-washout", "fcs/yaw-deadband")

_STATE_KEYS = ("h", "vt", "alpha", "beta", "p", "q", "r")


def _settled(fdm, state: dict, commands: dict, frames: int = 3000,
             after_ic: dict | None = None) -> None:
    """JSBSim at ``state`` (ft, ft/s, deg, rad/s) with ``commands``, the trim flag set and
    the state frozen while the chain settles (``frames`` at JSBSim's 120 Hz); the
    ``after_ic`` properties are set once the initial condition has run."""
    fdm["ic/h-sl-ft"], fdm["ic/vt-fps"] = state["h"], state["vt"]
    fdm["ic/alpha-deg"], fdm["ic/beta-deg"] = state["alpha"], state["beta"]
    for k in ("p", "q", "r"):
        fdm[f"ic/{k}-rad_sec"] = state[k]
    for prop, value in commands.items():
        fdm[prop] = value
    fdm.set_trim_status(True)
    fdm.run_ic()
    for prop, value in (after_ic or {}).items():
        fdm[prop] = value
    fdm.suspend_integration()
    for _ in range(frames):
        fdm.run()
    fdm.resume_integration()
    fdm.set_trim_status(False)


def _compare(fdm, aero: JSBSimAero, inp, names) -> None:
    g = fdm.get_property_value
    ours = np.array([float(aero.property_value(inp, n)) for n in names])
    ref = np.array([g(n) for n in names])
    np.testing.assert_allclose(ours, ref, rtol=1e-9, atol=1e-12, err_msg=str(names))


@pytest.fixture(scope="module")
def tiny(tmp_path_factory):
    """(JSBSim, symfd import, path) of the small aircraft with every component kind."""
    tmp = tmp_path_factory.mktemp("fcstest")
    folder = tmp / "aircraft" / "fcstest"
    (folder / "Systems").mkdir(parents=True)
    (folder / "fcstest.xml").write_text(_TINY)
    (folder / "Systems" / "extra.xml").write_text(_EXTRA)
    fdm = jsbsim.FGFDMExec(str(tmp), None)
    fdm.set_debug_level(0)
    assert fdm.load_model("fcstest")
    return fdm, import_jsbsim(folder / "fcstest.xml"), folder / "fcstest.xml"


_TINY_CASES = [
    # state (ft, ft/s, deg, rad/s), commands: inside the clips, default switch branch
    (dict(h=3000, vt=250, alpha=3.0, beta=0.0, p=0.1, q=0.05, r=0.2),
     {"elevator": -0.3, "pitch-trim": 0.05, "aileron": 0.4, "roll-trim": 0.0, "rudder": 0.5,
      "yaw-trim": 0.02, "flap": 0.3}),
    # alpha sensor above 0.15 (first test), clipped summer, deadband active, flaps in the
    # second traverse segment
    (dict(h=8000, vt=400, alpha=7.0, beta=2.0, p=-0.3, q=-0.02, r=-0.1),
     {"elevator": 0.95, "pitch-trim": 0.3, "aileron": -0.9, "roll-trim": -0.2,
      "rudder": -0.8, "yaw-trim": -0.3, "flap": 0.8}),
    # sideslip beyond 0.1 rad (second test, OR), actuator and aileron clips
    (dict(h=500, vt=180, alpha=-2.0, beta=-8.0, p=0.0, q=0.3, r=0.0),
     {"elevator": -1.0, "pitch-trim": -0.4, "aileron": 1.0, "roll-trim": 0.5, "rudder": 1.0,
      "yaw-trim": 0.04, "flap": 1.3}),
]


@pytest.mark.parametrize("case", range(len(_TINY_CASES)))
def test_every_component_equals_jsbsim_at_steady_state(tiny, case):
    """Summer (bias, clip), aerosurface_scale (zero-centred and not), pure and scheduled
    gains, sensor, switch (AND/OR tests on the state and a property value), actuator
    (deadband, bias, clip; lag, rate limit, hysteresis at steady state), PID with a
    trigger (kp path; kd of a constant input 0), fcs_function, lag, lead-lag and
    second-order filters (steady gains), washout (0), deadband, kinematic, a system file
    from Systems/ with a property gain, the tied -deg and mag- surfaces: equal to
    JSBSim's settled values to 1e-9."""
    fdm, imported, _ = tiny
    state, commands = _TINY_CASES[case]
    _settled(fdm, state, {f"fcs/{k}-cmd-norm": v for k, v in commands.items()})
    inp, _ = _symfd_input(fdm, imported.aircraft)
    _compare(fdm, imported.aircraft.aero, inp, _TINY_SURFACES)
    assert fdm.get_property_value("fcs/alpha-switch") == [0.0, 0.25, -0.1][case]


def test_forces_with_the_chain_equal_jsbsim(tiny):
    """The aerodynamic force and moment of the imported chain + aerodynamics equal
    JSBSim's at a settled state (1e-9): the aerodynamics read the chain's surfaces."""
    fdm, imported, _ = tiny
    state, commands = _TINY_CASES[1]
    _settled(fdm, state, {f"fcs/{k}-cmd-norm": v for k, v in commands.items()})
    inp, _ = _symfd_input(fdm, imported.aircraft)
    assert_aero_loads_equal_jsbsim(fdm, imported.aircraft, inp)


def test_controls_roles_and_recorded_loops(tiny):
    """The commands are the controls (limits as normalized, trim commands and flaps held
    in trim, the primary commands' roles inferred from the model); every steady-state or
    removed dynamic element is recorded by name and file:line."""
    _, imported, path = tiny
    aircraft = imported.aircraft
    controls = {c.name: c for c in aircraft.controls}
    assert set(controls) == {"elevator_cmd_norm", "pitch_trim_cmd_norm", "aileron_cmd_norm",
                             "roll_trim_cmd_norm", "rudder_cmd_norm", "yaw_trim_cmd_norm",
                             "flap_cmd_norm"}
    assert (controls["elevator_cmd_norm"].min, controls["elevator_cmd_norm"].max) == (-1, 1)
    assert (controls["flap_cmd_norm"].min, controls["flap_cmd_norm"].max) == (0, 1)
    assert controls["pitch_trim_cmd_norm"].role == "none"
    assert controls["flap_cmd_norm"].role == "none"
    assert [controls[f"{k}_cmd_norm"].role for k in ("elevator", "aileron", "rudder")] == [
        "pitch", "roll", "yaw"]                              # inferred through the chain
    text = "\n".join(imported.assumptions)
    line = {name: _line_of(path, f'name="{name}"') for name in
            ("Trim Integrator", "Roll Damper", "Yaw Washout", "Elevator Actuator", "Yaw Lag")}
    assert re.search(rf"fcs/trim-integrator \(.*fcstest.xml:{line['Trim Integrator']}\): "
                     "integrating with no trigger.*removed", text)
    assert re.search(rf"fcs/roll-damper \(.*:{line['Roll Damper']}\): integral held", text)
    assert re.search(rf"fcs/yaw-washout \(.*:{line['Yaw Washout']}\): washout", text)
    assert re.search(rf"fcs/elevator-actuator \(.*:{line['Elevator Actuator']}\): lag, "
                     "rate_limit, hysteresis_width at steady state", text)
    assert re.search(rf"fcs/yaw-lag \(.*:{line['Yaw Lag']}\): lag_filter", text)


def _line_of(path, text: str) -> int:
    return next(i for i, ln in enumerate(path.read_text().splitlines(), 1) if text in ln)


def test_toml_round_trip_keeps_the_chain(tiny, tmp_path):
    """The aircraft file written by import-jsbsim holds the chain; reloaded, every surface
    and the forces at a state with the switch on the state equal the direct import to the
    last bit."""
    from symfd.jsbsim.tomlfile import aircraft_toml

    fdm, imported, _ = tiny
    out = tmp_path / "fcstest.toml"
    out.write_text(aircraft_toml(imported.aircraft, imported.assumptions, imported.source))
    written = load_aircraft(out)
    assert written.control_names == imported.aircraft.control_names
    _settled(fdm, _TINY_CASES[2][0], {}, frames=1)
    inp, _ = _symfd_input(fdm, imported.aircraft)
    for name in _TINY_SURFACES:
        assert float(written.aero.property_value(inp, name)) == float(
            imported.aircraft.aero.property_value(inp, name))
    a, b = (ac.evaluate(ac.complete_input(inp)) for ac in (imported.aircraft, written))
    np.testing.assert_array_equal(np.ravel(a.force), np.ravel(b.force))
    np.testing.assert_array_equal(np.ravel(a.moment), np.ravel(b.moment))


@pytest.mark.parametrize("component, construct", [
    ("<gyro name='g'><input>velocities/p-aero-rad_sec</input></gyro>", "<gyro>"),
    ("<summer name='loop-a'><input>fcs/loop-b</input></summer>"
     "<summer name='loop-b'><input>fcs/loop-a</input></summer>",
     "an algebraic flight-control loop"),
    ("<sensor name='q'><input>aero/alpha-rad</input><quantization><bits>8</bits>"
     "</quantization></sensor>", "<sensor> with <quantization>"),
])
def test_unsupported_component_is_named_with_its_line(tmp_path, component, construct):
    """A component symfd cannot put at a steady state, on the elevator's path, raises
    UnsupportedConstructError naming it and file:line; the CLI prints one line, exit 2."""
    from symfd.cli import main

    last = re.findall(r"name='([^']+)'", component)[-1]
    chain = (f'<channel name="bad">{component}<summer name="fcs/elevator-pos-rad">'
             f"<input>fcs/{last}</input><input>fcs/elevator-cmd-norm</input></summer>"
             "</channel>")
    text = re.sub(r"<flight_control name=\"fcs\">.*</flight_control>",
                  f'<flight_control name="fcs">{chain}</flight_control>', _TINY, flags=re.S)
    text = text.replace('<system file="extra"/>', "").replace(
        "<product><value>0.02</value><property>systems/extra/scaled-flap</property></product>",
        "")
    path = tmp_path / "bad.xml"
    path.write_text(text)
    with pytest.raises(UnsupportedConstructError, match=re.escape(construct)) as info:
        import_jsbsim(path)
    assert re.search(r"bad\.xml:\d+$", info.value.where)
    assert main(["import-jsbsim", str(path)]) == 2


def test_entities_only_short_literal_text(tmp_path):
    """Short literal entities (as in the package's systems/GNCUtilities.xml) expand; a
    nested (amplifying) or external entity is refused in one line."""
    ok = tmp_path / "ok.xml"
    ok.write_text('<!DOCTYPE system [<!ENTITY none "0">]><system><v>&none;</v></system>')
    assert parse_xml(ok).find("v").number() == 0.0
    for decl in ('<!ENTITY a "aaaa"><!ENTITY b "&a;&a;&a;">', '<!ENTITY e SYSTEM "f.txt">',
                 f'<!ENTITY e "{"x" * 40}">'):
        bad = tmp_path / "bad.xml"
        bad.write_text(f"<!DOCTYPE s [{decl}]><s/>")
        with pytest.raises(AircraftError, match="ENTITY"):
            parse_xml(bad)


# --- the shipped aircraft -------------------------------------------------------------------


@pytest.fixture(scope="module", params=["c172x", "737"])
def shipped(request, tmp_path_factory):
    name = request.param
    tmp = tmp_path_factory.mktemp(f"fcs_{name}")
    xml = _sandbox(name, tmp)
    fdm = jsbsim.FGFDMExec(str(tmp), None)
    fdm.set_debug_level(0)
    assert fdm.load_model(name)
    return fdm, import_jsbsim(xml)


_SHIPPED_CASES = [
    (dict(h=4000, vt=220, alpha=2.0, beta=0.0, p=0.0, q=0.0, r=0.0),
     {"elevator": -0.2, "aileron": 0.1, "rudder": 0.0, "flap": 0.0, "pitch-trim": 0.0}),
    (dict(h=12000, vt=450, alpha=5.0, beta=3.0, p=0.2, q=0.05, r=0.15),
     {"elevator": 0.6, "aileron": -0.7, "rudder": 0.4, "flap": 0.45, "pitch-trim": -0.1,
      "roll-trim": 0.05, "yaw-trim": -0.05, "speedbrake": 0.3, "spoiler": 0.2}),
    (dict(h=1000, vt=200, alpha=-1.0, beta=-4.0, p=-0.1, q=0.2, r=-0.25),
     {"elevator": -1.0, "aileron": 1.0, "rudder": -1.0, "flap": 1.0, "pitch-trim": -0.5,
      "roll-trim": 0.5, "yaw-trim": -0.5, "speedbrake": 1.0, "spoiler": 1.0}),
]


@pytest.mark.parametrize("case", range(len(_SHIPPED_CASES)))
def test_shipped_surfaces_equal_jsbsim(shipped, case):
    """c172x (trim summers, actuator bias and clip, kinematic flaps, aileron mixing) and
    737 (yaw damper scheduled on r, spoilers): every surface the aerodynamics read equals
    JSBSim's settled value at commands inside and beyond the clips, 1e-9."""
    fdm, imported = shipped
    state, commands = _SHIPPED_CASES[case]
    _settled(fdm, state, {f"fcs/{k}-cmd-norm": v for k, v in commands.items()})
    inp, _ = _symfd_input(fdm, imported.aircraft)
    aero = imported.aircraft.aero
    names = sorted(n for n in {*aero.fcs.writers, "fcs/mag-elevator-pos-rad"}
                   if n.startswith("fcs/") and "pos" in n or n in ("fcs/effective-aileron-pos",))
    assert len(names) >= 6
    _compare(fdm, aero, inp, names)


def test_f16_pitch_loop_is_named_and_its_roll_chain_equals_jsbsim(tmp_path):
    """The f16's pitch law feeds back the pilot's normal load factor and the attitude,
    which an aerodynamic model's input does not carry: importing it names that property
    and f16.xml:line. Its roll law (roll-rate PID, whose trigger keeps the integral at 0 in
    flight; Mach-scheduled aileron; flaperons with the calibrated-airspeed flap switch),
    its Mach/alpha leading-edge flap switch and the calibrated and equivalent airspeeds
    (subsonic, supersonic, above sea-level Mach 1) equal JSBSim at settled states."""
    xml = _sandbox("f16", tmp_path)
    with pytest.raises(UnsupportedConstructError, match="accelerations/n-pilot-z-norm") as info:
        import_jsbsim(xml)
    assert re.search(r"f16\.xml:\d+$", info.value.where)
    root = parse_xml(xml)
    channels, declared, _ = flight_control_channels(root, [xml.parent, xml.parent / "Systems"])
    chain = FlightControl(channels)
    surfaces = import_jsbsim(xml, fcs=False).aircraft.aero
    commands = ("fcs/aileron-cmd-norm", "fcs/speedbrake-cmd-norm", "gear/gear-cmd-norm")
    aero = JSBSimAero(surfaces.forces, surfaces.moments, surfaces.force_axes,
                      surfaces.moment_axes, surfaces.definitions,
                      {**surfaces.constants, **chain_constants(chain, declared)},
                      {c: (c, 1.0, False) for c in commands}, surfaces.setting_properties,
                      surfaces.b_ft, surfaces.cbar_ft, surfaces.area_ft2, surfaces.cg, (), chain)
    fdm = jsbsim.FGFDMExec(str(tmp_path), None)
    fdm.set_debug_level(0)
    assert fdm.load_model("f16")
    names = ("fcs/aileron-pos-rad", "fcs/left-aileron-pos-rad", "fcs/flaperon-mix-rad",
             "fcs/lef-pos-rad", "fcs/tef-pos-rad", "fcs/roll-rate-pid", "velocities/vc-kts",
             "velocities/ve-kts")
    for state, da in ((dict(h=5000, vt=350, alpha=4.0, beta=0.0, p=0.3, q=0.0, r=0.0), 0.3),
                      (dict(h=20000, vt=700, alpha=8.0, beta=1.0, p=-0.5, q=0.1, r=0.1), -0.6),
                      (dict(h=30000, vt=950, alpha=2.0, beta=0.0, p=0.0, q=0.0, r=0.0), 0.1),
                      # supersonic, calibrated airspeed above sea-level Mach 1 (iterated)
                      (dict(h=2000, vt=1400, alpha=1.0, beta=0.0, p=0.1, q=0.0, r=0.0), 0.2)):
        # the PID integrates while its trigger is 0, i.e. in the initial frames before the
        # airspeed is computed; its integral is set back to its initial 0
        _settled(fdm, state, {"fcs/aileron-cmd-norm": da, "fcs/speedbrake-cmd-norm": 0.0},
                 after_ic={"fcs/roll-rate-pid/initial-integrator-value": 0.0})
        inp, _ = _symfd_input(fdm, import_jsbsim(xml, fcs=False).aircraft)
        inp = type(inp)(**{**inp.__dict__, "controls": {c: fdm.get_property_value(c)
                                                        for c in commands}})
        _compare(fdm, aero, inp, names)


# --- trim against JSBSim's do_trim, the commands compared ------------------------------------


@pytest.fixture(scope="module", params=["737", "A320"])
def jet(request, tmp_path_factory):
    tmp = tmp_path_factory.mktemp(f"fcs_trim_{request.param}")
    xml = _sandbox(request.param, tmp)
    fdm = jsbsim.FGFDMExec(str(tmp), None)
    fdm.set_debug_level(0)
    assert fdm.load_model(request.param)
    return fdm, import_jsbsim(xml), tmp


@pytest.mark.parametrize("h_ft, mach, attitude", [(15000.0, 0.5, "euler"),
                                                   (33000.0, 0.76, "quaternion")])
def test_trim_commands_agree_with_jsbsim_trim(jet, h_ft, mach, attitude):
    """symfd's trim of the 737 and the A320 with their chains finds the pilot commands
    JSBSim's do_trim finds (on a non-rotating sphere, point-mass gravity; JSBSim's
    pitch-trim command is symfd's elevator command, the chain adds them): at JSBSim's
    trimmed state
    symfd's u_dot, w_dot, q_dot equal JSBSim's reported ones (1e-6), and symfd's alpha,
    elevator command and throttle command differ from JSBSim's by the Newton step that
    JSBSim's residual (within its 1e-3 ft/s^2, 1e-4 rad/s^2 tolerance) leaves, 5 %; the
    elevator position both give follows from the command through the chain. The trim
    compared is of the Euler or the quaternion model."""
    from symfd.eom import build_model
    from symfd.trim import trim

    fdm, imported, tmp = jet
    aircraft = imported.aircraft
    _jsbsim_level_trim(fdm, tmp, h_ft, mach)
    g = fdm.get_property_value
    model, speed = jsbsim_trim_model(fdm, aircraft)
    result = trim(model, altitude=g("position/h-sl-ft") * FT, airspeed=speed)
    inputs = list(model.inputs.names)
    residual, jacobian = level_residual(model, result, speed, "elevator_cmd_norm")
    # JSBSim trims q_dot with the pitch-trim command (elevator command 0), symfd with the
    # elevator command; both chains add the two (fcs/pitch-trim-sum)
    assert g("fcs/elevator-cmd-norm") == 0.0
    z_j = [g("aero/alpha-rad"), g("fcs/pitch-trim-cmd-norm"), g("fcs/throttle-cmd-norm[0]")]
    trimmed = result if attitude == "euler" else trim(
        build_model(aircraft, attitude=attitude, atmosphere=model.form.atmosphere,
                    parameters={"g": g(_G_FT) * FT}),
        altitude=g("position/h-sl-ft") * FT, airspeed=speed)
    z_s = [trimmed.outputs["alpha"], trimmed.u[inputs.index("elevator_cmd_norm")],
           trimmed.u[inputs.index("throttle")]]
    assert_newton_step_from_jsbsim(fdm, residual, jacobian, z_j, z_s)
    inp, _ = _symfd_input(fdm, aircraft)
    assert float(aircraft.aero.property_value(inp, "fcs/elevator-pos-rad")) == pytest.approx(
        g("fcs/elevator-pos-rad"), rel=1e-12)
    assert math.isfinite(trimmed.max_residual) and trimmed.max_residual < 1e-8


def test_autopilot_switched_off_is_exact_and_unrecorded():
    """The c172x's autopilot (c172ap.xml) feeds its elevator command into the pitch summer;
    switched off (ap/altitude_hold = 0, its declared value) the switch selects 0 at import,
    the altitude-hold PID integrates 0 and nothing about it is assumed."""
    imported = import_jsbsim("jsbsim:c172x")
    assert not [a for a in imported.assumptions if "c172ap.xml" in a]
    assert any("c172x.xml" in a and "elevator-actuator" in a for a in imported.assumptions)
