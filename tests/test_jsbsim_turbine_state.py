"""The steady-state engine properties of imported JSBSim turbines (n1, n2, thrust-lbs,
reverser-angle-rad), the air data the chains read, and the ``<propulsion>`` property
declarations, against JSBSim itself (stripped sandbox copies, no sockets, no files) and
closed forms."""

from __future__ import annotations

import math
import re

import numpy as np
import pytest

from symfd.aircraft import load_aircraft
from symfd.aircraft.aero import AeroInput
from symfd.cli import main
from symfd.jsbsim import UnsupportedConstructError, import_jsbsim
from symfd.jsbsim.tomlfile import aircraft_toml

jsbsim = pytest.importorskip("jsbsim")

from jsbsim_support import _sandbox, _symfd_input  # noqa: E402

_PROPERTIES = ("n1", "n2", "thrust-lbs", "reverser-angle-rad")


_FROZEN = ("rate/rotational", "rate/translational", "position/rotational",
           "position/translational")
"""JSBSim's integrators (``simulation/integrator/...``), set to none (0) so that time
steps leave the aircraft's state at its initial condition."""


@pytest.fixture(scope="module", params=[("737", False), ("fokker100", False), ("F4N", True)],
                ids=["737", "fokker100", "F4N"])
def jet(request, tmp_path_factory):
    """(JSBSim FGFDMExec, symfd aircraft) of an aircraft with turbines: CFM56 (default
    spool limits), Tay-620, J79 (idle N1 0, idle N2 53, afterburner); the F4N with its
    flight-control chain (its boundary-layer control reads N2)."""
    return _jet_pair(*request.param, tmp_path_factory)


def _jet_pair(name: str, fcs: bool, tmp_path_factory):
    tmp = tmp_path_factory.mktemp(f"turbine_{name}")
    xml = _sandbox(name, tmp)
    # the fokker100's ground pushback system reads /sim/... properties JSBSim cannot
    # resolve standalone; it acts on the ground only (a pushback tug's force)
    xml.write_text(re.sub(r'<system file="pushback"\s*/>', "", xml.read_text()))
    fdm = jsbsim.FGFDMExec(str(tmp), None)
    fdm.set_debug_level(0)
    assert fdm.load_model(name)
    for k in _FROZEN:
        fdm[f"simulation/integrator/{k}"] = 0
    return fdm, import_jsbsim(xml, fcs=fcs).aircraft


def _steady_engines(fdm, n: int, throttle: float, h_ft: float, mach: float,
                    steps: int = 1) -> None:
    """JSBSim at ``throttle`` with the engines at their steady state: the first time step
    after the initial condition (its trim phase) sets N1 and N2 to the targets of
    ``FGTurbine::Run``, which then holds them there (the aircraft's state held)."""
    fdm["ic/h-sl-ft"] = h_ft
    fdm["ic/mach"] = mach
    fdm["ic/alpha-deg"] = 3.0
    fdm["ic/beta-deg"] = 2.0
    for i in range(n):
        fdm[f"fcs/throttle-cmd-norm[{i}]"] = throttle
    fdm["propulsion/set-running"] = -1
    fdm.run_ic()
    for _ in range(steps):
        assert fdm.run()


@pytest.mark.parametrize("throttle, h_ft, mach", [(0.35, 5000.0, 0.3), (0.9, 30000.0, 0.75)])
def test_engine_properties_equal_jsbsim_steady_state(jet, throttle, h_ft, mach):
    """Each engine's n1, n2, thrust-lbs and reverser-angle-rad (indexed, and engine 0
    unindexed) equal JSBSim's at its steady state, 1e-9."""
    fdm, aircraft = jet
    n = len(aircraft.propulsion.engines)
    _steady_engines(fdm, n, throttle, h_ft, mach)
    g = fdm.get_property_value
    inp, _ = _symfd_input(fdm, aircraft)
    over = {"atmosphere/density-altitude": g("atmosphere/density-altitude")}
    props = aircraft.propulsion.properties(inp, over)
    names = [f"propulsion/engine[{i}]/{k}" for i in range(n) for k in _PROPERTIES]
    names += [f"propulsion/engine/{k}" for k in _PROPERTIES]
    ours = np.array([float(props[p]) for p in names])
    theirs = np.array([g(p) for p in names])
    assert all(g(f"propulsion/engine[{i}]/thrust-lbs") > 0 for i in range(n))
    np.testing.assert_allclose(ours, theirs, rtol=1e-9, atol=1e-9)


def test_air_pressure_temperature_and_body_velocity_equal_jsbsim(jet):
    """``atmosphere/P-psf`` (ideal gas, ``rho a^2 / gamma``) and
    ``velocities/{u,v,w}-fps`` (no wind) equal JSBSim's, 1e-9."""
    fdm, aircraft = jet
    _steady_engines(fdm, len(aircraft.propulsion.engines), 0.5, 12000.0, 0.5)
    inp, _ = _symfd_input(fdm, aircraft)
    props = aircraft.aero.properties(inp)
    names = ["atmosphere/P-psf", "velocities/u-fps", "velocities/v-fps",
             "velocities/w-fps"]
    assert abs(fdm.get_property_value("velocities/v-fps")) > 10.0
    np.testing.assert_allclose([float(props[p]) for p in names],
                               [fdm.get_property_value(p) for p in names], rtol=1e-9)


@pytest.fixture(scope="module")
def f4n(tmp_path_factory):
    return _jet_pair("F4N", True, tmp_path_factory)


@pytest.mark.parametrize("throttle, active", [(0.35, 0.0), (0.9, 1.0)])
def test_boundary_layer_control_reads_n2_as_jsbsim(f4n, throttle, active):
    """The F4N's boundary-layer control (a system of its chain) blows the flaps when N2 >
    75 %: with flaps down (JSBSim stepped until they are), below and above that N2 the
    aerodynamic force and moment about the c.g. equal JSBSim's, 1e-9."""
    fdm, aircraft = f4n
    fdm["fcs/flap-cmd-norm"] = 1.0
    _steady_engines(fdm, 2, throttle, 2000.0, 0.3, steps=2000)
    g = fdm.get_property_value
    assert g("fcs/flap-pos-norm") == 1.0
    assert g("systems/BLC/active") == active
    inp, fixed = _symfd_input(fdm, aircraft)
    assert inp.controls["flap_cmd_norm"] == 1.0
    f_rp, f_cg, m_rp = aircraft.aero.body_loads(inp, fixed)
    force = np.add(f_rp, f_cg)
    moment = np.asarray(m_rp) - np.cross(np.asarray(inp.cg) / 0.3048, f_rp)
    ref_force = np.array([g(f"forces/fb{a}-aero-lbs") for a in "xyz"])
    ref_moment = np.array([g(f"moments/{a}-aero-lbsft") for a in "lmn"])
    np.testing.assert_allclose(force, ref_force, rtol=1e-9, atol=1e-9 * abs(ref_force).max())
    np.testing.assert_allclose(moment, ref_moment, rtol=1e-9,
                               atol=1e-9 * abs(ref_moment).max())


_ENGINE = """<?xml version="1.0"?>
<turbine_engine name="jet">
 <milthrust>5000</milthrust>
 <idlen1>25</idlen1><maxn1>95</maxn1><idlen2>55</idlen2><maxn2>102</maxn2>
 <function name="IdleThrust"><table>
  <independentVar lookup="row">fcs/idle-mode</independentVar>
  <tableData> 0 0.1
              1 0.2 </tableData></table></function>
 <function name="MilThrust"><value>0.8</value></function>
</turbine_engine>
"""

_JET = """<?xml version="1.0"?>
<fdm_config name="jet">
 <metrics>
  <wingarea unit="FT2">100</wingarea><wingspan unit="FT">20</wingspan><chord unit="FT">5</chord>
  <location name="AERORP" unit="IN"><x>100</x><y>0</y><z>0</z></location>
 </metrics>
 <mass_balance>
  <ixx unit="SLUG*FT2">1000</ixx><iyy unit="SLUG*FT2">1500</iyy><izz unit="SLUG*FT2">2200</izz>
  <emptywt unit="LBS">3000</emptywt>
  <location name="CG" unit="IN"><x>100</x><y>0</y><z>0</z></location>
 </mass_balance>
 <propulsion>
  <property{idle}>fcs/idle-mode</property>
  <engine file="jet"><thruster file="direct">
   <location unit="IN"><x>150</x><y>0</y><z>0</z></location></thruster></engine>
 </propulsion>
 {fcs}
 <aerodynamics>
  <axis name="DRAG"><function name="aero/d"><product>
   <property>aero/qbar-area</property><value>0.02</value>
   <sum><value>1</value><property>propulsion/engine/reverser-angle-rad</property></sum>
  </product></function></axis>
  <axis name="LIFT"><function name="aero/l"><product>
   <property>aero/qbar-area</property><value>5</value><property>aero/alpha-rad</property>
  </product></function></axis>
 </aerodynamics>
</fdm_config>
"""

_REVERSER_FCS = """<flight_control name="fcs"><channel name="reverser">
  <pure_gain name="fcs/reverser"><input>fcs/elevator-cmd-norm</input><gain>1</gain>
   <output>propulsion/engine[0]/reverser-angle-rad</output></pure_gain>
 </channel></flight_control>"""


def _jet(tmp_path, idle: str | None = "1", fcs: str = ""):
    """The small jet, its ``fcs/idle-mode`` declared with the value ``idle`` (or none)."""
    (tmp_path / "jet.xml").write_text(_ENGINE)
    xml = tmp_path / "aircraft.xml"
    xml.write_text(_JET.format(idle="" if idle is None else f' value="{idle}"', fcs=fcs))
    return xml


def test_declared_propulsion_property_feeds_the_engine_table(tmp_path):
    """An engine table reading a property declared in ``<propulsion>`` (value 1, and 0 by
    JSBSim's default without one) and the spool limits of the engine file, against the
    closed forms of FGTurbine at steady state: thrust = idle + (F_mil - idle) 0.8 T^2 with
    idle = F_mil IdleThrust, N = idle + T (max - idle)."""
    throttle = 0.5
    for idle, table in (("1", 0.2), ("0", 0.1), (None, 0.1)):
        xml = _jet(tmp_path, idle)
        aircraft = import_jsbsim(xml).aircraft
        inp = aircraft.complete_input(AeroInput(
            airspeed=100.0, alpha=0.05, beta=0.0, p=0.0, q=0.0, r=0.0, mach=0.3, density=1.0,
            speed_of_sound=330.0, qbar=5000.0, altitude=1000.0,
            controls={"throttle": throttle}, cg=aircraft.aero.cg))
        props = aircraft.propulsion.properties(inp)
        idle_thrust = 5000 * table
        thrust = idle_thrust + (5000 - idle_thrust) * 0.8 * throttle**2
        expected = {"n1": 25 + throttle * 70, "n2": 55 + throttle * 47, "thrust-lbs": thrust,
                    "reverser-angle-rad": 0.0}
        for key, value in expected.items():
            assert float(props[f"propulsion/engine[0]/{key}"]) == pytest.approx(value,
                                                                               rel=1e-12)
        np.testing.assert_allclose(float(aircraft.propulsion.thrusts_lbf(inp)[0]), thrust,
                                   rtol=1e-12)
        drag = -float(np.ravel(aircraft.evaluate(inp).force)[0]) / math.cos(0.05)
        lift_x = 5000.0 * 100 * 0.3048**2 * 5 * 0.05 * math.sin(0.05) / math.cos(0.05)
        assert drag + lift_x == pytest.approx(5000.0 * 100 * 0.3048**2 * 0.02, rel=1e-9)
        (tmp_path / "jet.toml").write_text(aircraft_toml(aircraft, (), xml))
        written = load_aircraft(tmp_path / "jet.toml")
        assert float(written.propulsion.thrusts_lbf(inp)[0]) == pytest.approx(thrust,
                                                                              rel=1e-12)


def test_chain_written_reverser_is_refused(tmp_path):
    """A reverser angle written by the flight-control chain is refused (symfd's turbines
    hold it at 0), naming the property and the writing component's file:line."""
    xml = _jet(tmp_path, fcs=_REVERSER_FCS)
    with pytest.raises(UnsupportedConstructError) as err:
        import_jsbsim(xml)
    assert "propulsion/engine[0]/reverser-angle-rad" in err.value.construct
    assert re.search(r"aircraft\.xml:\d+$", err.value.where)


@pytest.mark.parametrize("name", ["fokker100", "F4N"])
def test_toml_round_trip_keeps_engine_properties(tmp_path, name, capsys):
    """`symfd import-jsbsim NAME --out FILE.toml` keeps the spool limits and the engine
    properties the aerodynamics and the chain read: forces, moments, thrust and every
    engine property equal the direct import's to the last bit."""
    out = tmp_path / f"{name}.toml"
    assert main(["import-jsbsim", f"jsbsim:{name}", "--out", str(out)]) == 0
    capsys.readouterr()
    direct, written = load_aircraft(f"jsbsim:{name}"), load_aircraft(out)
    assert [e.n1 for e in written.propulsion.engines] == [
        e.n1 for e in direct.propulsion.engines]
    inp = AeroInput(airspeed=150.0, alpha=0.07, beta=0.03, p=0.1, q=0.05, r=-0.04, mach=0.45,
                    density=0.9, speed_of_sound=330.0, qbar=10125.0, altitude=1500.0,
                    controls={c: 0.5 for c in direct.control_names}, cg=(0.1, 0.0, 0.05))
    a, b = (ac.evaluate(ac.complete_input(inp)) for ac in (direct, written))
    for key in ("force", "moment", "thrust", "thrust_moment"):
        np.testing.assert_array_equal(np.ravel(getattr(a, key)), np.ravel(getattr(b, key)))
    props = [ac.propulsion.properties(ac.complete_input(inp)) for ac in (direct, written)]
    assert props[0].keys() == props[1].keys()
    assert all(float(props[0][k]) == float(props[1][k]) for k in props[0])
