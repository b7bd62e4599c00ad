"""JSBSim aircraft import, checked against JSBSim itself (the jsbsim package).

JSBSim never opens sockets or writes files here: each aircraft is loaded from a
temporary copy without its network ``<input port=...>`` and ``<output type=...>``
elements (the c172x and the 737 have both).
"""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np
import pytest

from symfd.aircraft import load_aircraft
from symfd.aircraft.aero import AeroInput
from symfd.errors import AircraftError, SymfdError
from symfd.jsbsim import UnsupportedConstructError, import_jsbsim, shipped_aircraft
from symfd.jsbsim.aero import FT, SLUG
from symfd.jsbsim.functions import interp1, table_value
from symfd.jsbsim.xmlsafe import parse_xml

jsbsim = pytest.importorskip("jsbsim")

from jsbsim_support import (  # noqa: E402
    _G_FT,
    _IN,
    _jsbsim_level_trim,
    _sandbox,
    _symfd_input,
    assert_aero_loads_equal_jsbsim,
    assert_newton_step_from_jsbsim,
    jsbsim_trim_model,
    level_residual,
    run_engines_at,
    small_aircraft_xml,
)


@pytest.fixture(scope="module", params=["c172x", "737", "f16"])
def pair(request, tmp_path_factory):
    """(JSBSim FGFDMExec, symfd import) of one aircraft, from the same stripped file."""
    name = request.param
    tmp = tmp_path_factory.mktemp(name)
    xml = _sandbox(name, tmp)
    fdm = jsbsim.FGFDMExec(str(tmp), None)
    fdm.set_debug_level(0)
    assert fdm.load_model(name)
    return fdm, import_jsbsim(xml, fcs=False)


STATES = {
    "trim-like": dict(h=5000, alpha=3.0, beta=0.0, p=0.0, q=0.0, r=0.0, de=-0.1, da=0.0,
                      dr=0.0),
    "rates": dict(h=8000, alpha=5.0, beta=2.0, p=0.2, q=0.08, r=-0.1, de=-0.3, da=0.2,
                  dr=-0.1),
    "sideslip": dict(h=2000, alpha=-1.0, beta=-6.0, p=-0.05, q=-0.02, r=0.12, de=0.2,
                     da=-0.3, dr=0.4),
}


def _jsbsim_state(fdm, state: dict, speed_fps: float) -> None:
    fdm["ic/h-sl-ft"] = state["h"]
    fdm["ic/vt-fps"] = speed_fps
    for key in ("alpha", "beta"):
        fdm[f"ic/{key}-deg"] = state[key]
    for key in ("p", "q", "r"):
        fdm[f"ic/{key}-rad_sec"] = state[key]
    fdm["fcs/elevator-cmd-norm"] = state["de"]
    fdm["fcs/aileron-cmd-norm"] = state["da"]
    fdm["fcs/rudder-cmd-norm"] = state["dr"]
    fdm.run_ic()
    fdm.run_ic()  # the second frame sees this state's lift in aero/cl-squared


@pytest.mark.parametrize("state", list(STATES))
def test_forces_and_moments_equal_jsbsim(pair, state):
    """Body-axis aerodynamic force and moment about the c.g. equal JSBSim's
    ``forces/fb*-aero-lbs`` and ``moments/*-aero-lbsft`` to 1e-9 relative."""
    fdm, imported = pair
    aircraft = imported.aircraft
    speed = 180.0 if "c172" in str(imported.source) else 600.0
    _jsbsim_state(fdm, STATES[state], speed)
    inp, fixed = _symfd_input(fdm, aircraft)
    assert_aero_loads_equal_jsbsim(fdm, aircraft, inp, fixed)


def test_steady_model_uses_zero_alphadot_and_matches_evaluate(pair):
    """evaluate() (the model the EOM use) is body_loads with alphadot = 0, in SI."""
    fdm, imported = pair
    aircraft = imported.aircraft
    _jsbsim_state(fdm, STATES["rates"], 300.0)
    inp, fixed = _symfd_input(fdm, aircraft)
    steady = {**fixed, "aero/alphadot-rad_sec": 0.0, "aero/betadot-rad_sec": 0.0,
              "aero/h_b-mac-ft": inp.altitude / FT / aircraft.aero.b_ft,
              "aero/h_b-cg-ft": inp.altitude / FT / aircraft.aero.b_ft}
    for k in ("p", "q", "r"):
        steady[f"velocities/{k}-rad_sec"] = getattr(inp, k)
    f_rp, f_cg, _ = aircraft.aero.body_loads(inp, steady)
    out = aircraft.aero.evaluate(inp)
    np.testing.assert_allclose(np.ravel(out.force), 4.4482216152605 * np.add(f_rp, f_cg),
                               rtol=1e-12)
    assert any("alphadot" in a for a in imported.assumptions)


def test_mass_cg_inertia_equal_jsbsim(pair):
    """Mass, c.g. and inertia (empty + point masses + tanks, negated cross products)
    equal JSBSim's inertia/* properties (to JSBSim's own lb->slug constant, 1e-7)."""
    fdm, imported = pair
    aircraft = imported.aircraft
    fdm.run_ic()
    g = fdm.get_property_value
    assert aircraft.mass == pytest.approx(g("inertia/mass-slugs") * SLUG, rel=1e-7)
    # FGMassBalance: ixy and iyz are the negated tensor entries, ixz the entry itself
    ixy, ixz, iyz = (g(f"inertia/i{k}-slugs_ft2") for k in ("xy", "xz", "yz"))
    ref = np.array([[g("inertia/ixx-slugs_ft2"), -ixy, ixz],
                    [-ixy, g("inertia/iyy-slugs_ft2"), -iyz],
                    [ixz, -iyz, g("inertia/izz-slugs_ft2")]]) * SLUG * FT**2
    np.testing.assert_allclose(aircraft.inertia, ref, rtol=1e-7, atol=1e-7 * ref.max())
    cg = [(g("metrics/aero-rp-x-in") - g("inertia/cg-x-in")) * _IN,
          (g("inertia/cg-y-in") - g("metrics/aero-rp-y-in")) * _IN,
          (g("metrics/aero-rp-z-in") - g("inertia/cg-z-in")) * _IN]
    np.testing.assert_allclose(aircraft.aero.cg, cg, rtol=1e-9, atol=1e-9)


def test_c172x_point_masses_raise_jxx():
    """The c172x's Jxx goes from the file's empty 948 slug ft^2 to about 2096 with its
    point masses and full tanks (the issue's figure)."""
    aircraft = load_aircraft("jsbsim:c172x")
    assert aircraft.Ixx / (SLUG * FT**2) == pytest.approx(2096, abs=1)


def test_table_lookup_clamps_and_interpolates(tmp_path):
    """A 2-D table against hand bilinear interpolation, held constant beyond the ends."""
    xml = tmp_path / "t.xml"
    xml.write_text("<table><independentVar lookup='row'>a</independentVar>"
                   "<independentVar lookup='column'>b</independentVar><tableData>\n"
                   "  0 10\n 0 1 2\n 1 3 7\n</tableData></table>")
    node = parse_xml(xml)

    def at(a, b):
        return table_value(node, lambda name, _: {"a": a, "b": b}[name])

    assert at(0.5, 5) == pytest.approx(0.25 * (1 + 2 + 3 + 7))
    assert at(-3.0, 20.0) == pytest.approx(2.0)
    assert at(9.0, -1.0) == pytest.approx(3.0)
    assert interp1(0.25, [0.0, 1.0, 2.0], [0.0, 4.0, 0.0]) == pytest.approx(1.0)


@pytest.mark.parametrize("text, construct", [
    ('<!DOCTYPE x SYSTEM "evil.dtd"><fdm_config/>', "DOCTYPE"),
    ("<fdm_config", "malformed"),
])
def test_unsafe_or_malformed_xml_refused(tmp_path, text, construct):
    path = tmp_path / "a.xml"
    path.write_text(text)
    with pytest.raises(AircraftError, match=construct):
        load_aircraft(path)


def test_unknown_shipped_name():
    with pytest.raises(AircraftError, match="unknown JSBSim aircraft 'c999'; expected one of"):
        load_aircraft("jsbsim:c999")


def _reference_trim(aircraft):
    """Trim at the reference condition (1000 m, the speed of C_L = 0.5): level with
    thrust (else, where the engines cannot hold level flight, e.g. the B17's unboosted
    pistons, whose level trim JSBSim's do_trim refuses too, the steady descent at full
    throttle), else a glide; the bank is free for an aircraft without both a roll and a
    yaw effector (one lateral control cannot hold both moments at zero bank)."""
    from symfd.eom import build_model
    from symfd.errors import TrimError
    from symfd.trim import trim

    ref = aircraft.reference_condition
    speed = math.sqrt(2 * aircraft.mass * 9.80665 / (1.11166 * aircraft.geometry.S * 0.5))
    assert ref["altitude"] == 1000.0 and ref["airspeed"] == pytest.approx(speed, rel=1e-5)
    model = build_model(aircraft)
    bank = [] if {"roll", "yaw"} <= {c.role for c in aircraft.controls} else ["phi"]
    if aircraft.propulsion is not None:
        try:
            return trim(model, altitude=1000.0, airspeed=speed, free=bank)
        except TrimError:
            full = {c.name: c.max for c in aircraft.controls if c.role == "thrust"}
            return trim(model, altitude=1000.0, airspeed=speed, maneuver="climb",
                        free=["gamma", *bank], fix=full)
    return trim(model, altitude=1000.0, airspeed=speed, maneuver="climb",
                free=["gamma", *bank])


def test_coverage_of_shipped_aircraft(capsys):
    """Import every shipped aircraft and trim it at a reference condition: each loads (and
    trims, to 1e-8), or fails naming the construct and file:line, or the bad data. An
    aircraft whose flight-control chain is unsupported is also tried with its surfaces as
    the controls (``fcs=False``)."""
    rows = {"trimmed": [], "surfaces trimmed": [], "loaded": [], "unsupported": [],
            "rejected": []}
    for name in shipped_aircraft():
        try:
            aircraft = import_jsbsim(f"jsbsim:{name}").aircraft
        except UnsupportedConstructError as exc:
            assert exc.construct and re.search(r":\d+$", exc.where)
            key = "surfaces trimmed" if _trims_with_surfaces(name) else "unsupported"
            rows[key].append(f"{name} ({exc.construct})")
            continue
        except AircraftError as exc:
            assert str(exc).strip()
            rows["rejected"].append(name)
            continue
        try:
            result = _reference_trim(aircraft)
            assert result.max_residual < 1e-8
            rows["trimmed"].append(name)
        except SymfdError as exc:
            why = "no controls" if not aircraft.controls else str(exc).split(";")[0][:60]
            rows["loaded"].append(f"{name} ({why})")
    with capsys.disabled():
        print("\nJSBSim coverage: " + ", ".join(f"{k} {len(v)}" for k, v in rows.items()))
        for key, names in rows.items():
            print(f"  {key}: {', '.join(names)}")
    assert sum(len(v) for v in rows.values()) == len(shipped_aircraft())
    assert {"c172x", "737", "A320"} <= set(rows["trimmed"])
    assert any(row.startswith("f16 ") for row in rows["surfaces trimmed"])


def _trims_with_surfaces(name: str) -> bool:
    try:
        return _reference_trim(import_jsbsim(f"jsbsim:{name}", fcs=False).aircraft
                               ).max_residual < 1e-8
    except SymfdError:
        return False


def test_cli_import_prints_assumptions_and_refuses_unsupported(capsys):
    """`symfd import-jsbsim` lists the assumptions; an unsupported construct is one line,
    exit status 2, naming the construct and file:line."""
    from symfd.cli import main

    assert main(["import-jsbsim", "jsbsim:c172x"]) == 0
    out = capsys.readouterr().out
    assert "alphadot" in out and "stall_hyst_norm" in out and "elevator_cmd_norm" in out
    assert main(["import-jsbsim", "jsbsim:weather-balloon"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1
    assert re.search(r"weather-balloon\.xml:\d+: unsupported JSBSim construct "
                     r"<buoyant_forces>", err)


@pytest.fixture(scope="module", params=["737", "A320"])
def turbine_pair(request, tmp_path_factory):
    """(JSBSim FGFDMExec, symfd import) of an aircraft with turbine engines."""
    name = request.param
    tmp = tmp_path_factory.mktemp(f"jet_{name}")
    xml = _sandbox(name, tmp)
    fdm = jsbsim.FGFDMExec(str(tmp), None)
    fdm.set_debug_level(0)
    assert fdm.load_model(name)
    return fdm, import_jsbsim(xml, fcs=False)


@pytest.mark.parametrize("throttle, h, mach", [(0.3, 3000, 0.3), (0.8, 25000, 0.7),
                                               (1.0, 38000, 0.78)])
def test_turbine_thrust_equals_jsbsim_trim_thrust(turbine_pair, throttle, h, mach):
    """Each engine's thrust and the propulsive force and moment about the c.g. equal
    JSBSim's at its trim phase (FGTurbine::Trim, the spool steady state), 1e-9."""
    fdm, imported = turbine_pair
    aircraft = imported.aircraft
    n = len(aircraft.propulsion.engines)
    run_engines_at(fdm, h, mach, throttle, n)
    g = fdm.get_property_value
    assert all(g(f"fcs/throttle-pos-norm[{i}]") == throttle for i in range(n))
    inp, _ = _symfd_input(fdm, aircraft)
    over = {"atmosphere/density-altitude": g("atmosphere/density-altitude")}
    thrusts = aircraft.propulsion.thrusts_lbf(inp, over)
    ref = [g(f"propulsion/engine[{i}]/thrust-lbs") for i in range(n)]
    np.testing.assert_allclose(thrusts, ref, rtol=1e-9)
    force, moment = aircraft.propulsion.thrust(inp, over)
    ref_f = np.array([g(f"forces/fb{a}-prop-lbs") for a in "xyz"]) * 4.4482216152605
    ref_m = np.array([g(f"moments/{a}-prop-lbsft") for a in "lmn"]) * 4.4482216152605 * FT
    np.testing.assert_allclose(np.ravel(force), ref_f, rtol=1e-9, atol=1e-9 * abs(ref_f).max())
    np.testing.assert_allclose(np.ravel(moment), ref_m, rtol=1e-9,
                               atol=1e-9 * abs(ref_f).max())


@pytest.mark.parametrize("h_ft, mach, attitude", [(20000.0, 0.6, "euler"),
                                                   (35000.0, 0.78, "quaternion")])
def test_level_trim_agrees_with_jsbsim_trim(turbine_pair, tmp_path, h_ft, mach, attitude):
    """symfd's exact trim of the imported aircraft against JSBSim's do_trim.

    JSBSim trims on a non-rotating sphere with q = 0, which is symfd's flat Earth with
    JSBSim's local gravity and air (lift = weight; a steady path round the sphere would
    need V^2/r less). (1) At JSBSim's trimmed state symfd's body accelerations equal
    JSBSim's reported udot, wdot, qdot (the dynamics agree); (2) symfd's trim differs
    from JSBSim's by the Newton step -J^-1 r that JSBSim's residual r (within its
    1e-3 ft/s^2, 1e-4 rad/s^2 tolerance) leaves, J the exact Jacobian of (udot, wdot,
    qdot) over (alpha, elevator, throttle) of the Euler model; the trim itself is of the
    Euler or the quaternion model."""
    from symfd.eom import build_model
    from symfd.trim import trim

    fdm, imported = turbine_pair
    aircraft = imported.aircraft
    _jsbsim_level_trim(fdm, tmp_path, h_ft, mach)
    g = fdm.get_property_value
    model, speed = jsbsim_trim_model(fdm, aircraft)
    result = trim(model, altitude=g("position/h-sl-ft") * FT, airspeed=speed)
    inputs = list(model.inputs.names)
    residual, jacobian = level_residual(model, result, speed, "elevator_pos_rad")
    z_j = [g("aero/alpha-rad"), g("fcs/elevator-pos-rad"), g("fcs/throttle-pos-norm[0]")]
    trimmed = result if attitude == "euler" else trim(
        build_model(aircraft, attitude=attitude, atmosphere=model.form.atmosphere,
                    parameters={"g": g(_G_FT) * FT}),
        altitude=g("position/h-sl-ft") * FT, airspeed=speed)
    z_s = [trimmed.outputs["alpha"], trimmed.u[inputs.index("elevator_pos_rad")],
           trimmed.u[inputs.index("throttle")]]
    assert_newton_step_from_jsbsim(fdm, residual, jacobian, z_j, z_s)


@pytest.mark.parametrize("name", ["c172x", "737"])
def test_toml_file_round_trip_is_exact(tmp_path, name, capsys):
    """`symfd import-jsbsim NAME --out FILE.toml` writes an aircraft file that loads into
    the same model: mass, inertia, controls, and forces, moments and thrust at a
    manoeuvring state equal to the last bit (the trees are kept as data)."""
    from symfd.cli import main

    out = tmp_path / f"{name}.toml"
    assert main(["import-jsbsim", f"jsbsim:{name}", "--out", str(out)]) == 0
    capsys.readouterr()
    direct, written = load_aircraft(f"jsbsim:{name}"), load_aircraft(out)
    assert written.control_names == direct.control_names
    assert written.mass == direct.mass
    np.testing.assert_array_equal(written.inertia, direct.inertia)
    assert written.aero.assumptions == direct.aero.assumptions
    inp = AeroInput(airspeed=80.0, alpha=0.07, beta=0.03, p=0.1, q=0.05, r=-0.04, mach=0.25,
                    density=1.0, speed_of_sound=330.0, qbar=3200.0, altitude=1500.0,
                    controls={c: 0.05 for c in direct.control_names}, cg=(0.1, 0.0, 0.05))
    a, b = (ac.evaluate(ac.complete_input(inp)) for ac in (direct, written))
    for key in ("force", "moment", "thrust", "thrust_moment"):
        np.testing.assert_array_equal(np.ravel(getattr(a, key)), np.ravel(getattr(b, key)))


def test_toml_out_needs_a_toml_name(tmp_path, capsys):
    from symfd.cli import main

    assert main(["import-jsbsim", "jsbsim:737", "--out", str(tmp_path / "x.xml")]) == 2
    assert "expected a FILE.toml" in capsys.readouterr().err


_TINY = small_aircraft_xml("tiny", """ <flight_control name="fcs"><channel name="pitch">
  <actuator name="fcs/elevator-pos-rad"><input>fcs/elevator-cmd-norm</input>
   <clipto><min>-0.3</min><max>0.2</max></clipto></actuator>
 </channel></flight_control>
 <aerodynamics>
  <axis name="X" frame="STABILITY"><function name="aero/d"><product>
   <property>aero/qbar-area</property>
   <sum><value>0.02</value><product><value>0.05</value><property>aero/cl-squared</property>
   </product></sum></product></function></axis>
  <axis name="Y" frame="STABILITY"><function name="aero/y"><product>
   <property>aero/qbar-area</property><value>-0.5</value><property>aero/beta-rad</property>
  </product></function></axis>
  <axis name="Z" frame="STABILITY"><function name="aero/l"><product>
   <property>aero/qbar-area</property>
   <table><independentVar>aero/alpha-wing-rad</independentVar>
    <tableData> -0.1 -0.3
                 0.2  1.2 </tableData></table></product></function></axis>
  <axis name="PITCH"><function name="aero/m"><product>
   <property>aero/qbar-area</property><property>metrics/cbarw-ft</property>
   <ifthen><gt><property>aero/alpha-rad</property><value>0.1</value></gt><value>-0.1</value>
    <quotient><pow><property>fcs/elevator-pos-rad</property><value>2</value></pow>
     <max><value>0.5</value><abs><property>aero/beta-rad</property></abs></max></quotient>
   </ifthen></product></function></axis>
 </aerodynamics>
</fdm_config>
""", cg_in=(112, 0, -6), version="", metrics="""
  <wing_incidence unit="DEG">2</wing_incidence>""")


def test_small_aircraft_against_closed_forms(tmp_path):
    """A small hand-written JSBSim aircraft (stability X/Y/Z axes, cl-squared, wing
    incidence, ifthen/quotient/pow/max/abs, a clipto limit) against its equations by hand:
    C_L = 0.2 + 5 (alpha + 2 deg), C_D = 0.02 + 0.05 C_L^2, C_Y = -0.5 beta,
    C_m = de^2 / max(0.5, |beta|) below alpha = 0.1, moved from AERORP to the c.g."""
    xml = tmp_path / "tiny.xml"
    xml.write_text(_TINY)
    aircraft = import_jsbsim(xml, fcs=False).aircraft
    assert aircraft.control_names == ("elevator_pos_rad",)
    assert (aircraft.controls[0].min, aircraft.controls[0].max) == (-0.3, 0.2)
    assert aircraft.mass == pytest.approx(3000 * 0.45359237, rel=1e-15)
    alpha, beta, de, qbar = 0.05, 0.7, -0.25, 4000.0
    inp = aircraft.complete_input(AeroInput(
        airspeed=90.0, alpha=alpha, beta=beta, p=0.0, q=0.0, r=0.0, mach=0.27, density=1.0,
        speed_of_sound=330.0, qbar=qbar, altitude=500.0, controls={"elevator_pos_rad": de},
        cg=aircraft.aero.cg))
    out = aircraft.evaluate(inp)
    qs = qbar * 100 * FT**2
    cl = 0.2 + 5 * (alpha + math.radians(2))
    drag, side, lift = qs * (0.02 + 0.05 * cl**2), -0.5 * qs * beta, qs * cl
    ca_, sa = math.cos(alpha), math.sin(alpha)
    force = np.array([-drag * ca_ + lift * sa, side, -drag * sa - lift * ca_])
    np.testing.assert_allclose(np.ravel(out.force), force, rtol=1e-12)
    r_cg = np.array([-12.0, 0.0, 6.0]) * _IN          # c.g. from AERORP, body axes
    np.testing.assert_allclose(aircraft.aero.cg, r_cg, rtol=1e-12)
    moment = np.array([0.0, qs * 5 * FT * de**2 / beta, 0.0]) - np.cross(r_cg, force)
    np.testing.assert_allclose(np.ravel(out.moment), moment, rtol=1e-12, atol=1e-9)


def test_three_dimensional_table_is_trilinear_and_clamped(tmp_path):
    """A 3-D table (2-D tables at breakPoints of a third variable) against hand
    interpolation, clamped in the third variable."""
    xml = tmp_path / "t3.xml"
    xml.write_text("<table><independentVar lookup='row'>a</independentVar>"
                   "<independentVar lookup='column'>b</independentVar>"
                   "<independentVar lookup='table'>c</independentVar>"
                   "<tableData breakPoint='0'>\n 0 1\n 0 0 1\n 1 2 3\n</tableData>"
                   "<tableData breakPoint='10'>\n 0 2\n 0 10 10\n 2 30 50\n</tableData>"
                   "</table>")
    node = parse_xml(xml)

    def at(a, b, c):
        return table_value(node, lambda name, _: {"a": a, "b": b, "c": c}[name])

    low = 0.5 * 0.5 * (0 + 1 + 2 + 3)                  # (a, b) = (0.5, 0.5) on layer 0
    high = 10 + (30 - 10) * 0.25 + (0.25) * ((10 - 10) + ((50 - 30) - 0) * 0.25)
    assert at(0.5, 0.5, 5.0) == pytest.approx(0.5 * low + 0.5 * high)
    assert at(0.5, 0.5, 99.0) == pytest.approx(high)


def test_offline_copy_has_no_sockets_or_outputs_and_loads(tmp_path):
    """The 737 declares a socket <input port=...> (JSBSim would open it on load): the
    offline copy has none, nor file outputs, and JSBSim loads it; an unknown name is one
    clear error."""
    from symfd.jsbsim import offline_copy

    root = Path(jsbsim.get_default_root_dir())
    original = (root / "aircraft" / "737" / "737.xml").read_text()
    assert re.search(r"<input\b[^>]*\bport=", original)
    xml = offline_copy("737", tmp_path)
    text = xml.read_text()
    assert "port=" not in text and not re.search(r"<output\b[^>]*\btype=", text)
    fdm = jsbsim.FGFDMExec(str(tmp_path), None)
    fdm.set_debug_level(0)
    assert fdm.load_model("737")
    with pytest.raises(AircraftError, match="unknown JSBSim aircraft 'c999'; expected one of"):
        offline_copy("c999", tmp_path)
