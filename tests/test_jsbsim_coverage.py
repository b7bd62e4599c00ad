"""Coverage of the shipped JSBSim aircraft: the mass-balance, file and aerodynamics
constructs that kept some of them from importing, each checked against JSBSim itself or
a closed form.

JSBSim loads only stripped copies (``_sandbox``: no sockets, no outputs) or the small
aircraft written here, which have neither.
"""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np
import pytest
from jsbsim_support import _sandbox, assert_aero_loads_equal_jsbsim, small_aircraft_xml

from symfd.aircraft import Aircraft, load_aircraft
from symfd.aircraft.aero import AeroInput
from symfd.errors import AircraftError
from symfd.jsbsim import JSBSimImport, UnsupportedConstructError, import_jsbsim
from symfd.jsbsim.aero import FT, SLUG

jsbsim = pytest.importorskip("jsbsim")


def _jsbsim_inertia(fdm) -> tuple[float, np.ndarray]:
    """JSBSim's mass [kg] and inertia tensor about the c.g. [kg m^2] (``inertia/*``;
    ixy and iyz are the negated tensor entries, ixz the entry itself)."""
    fdm.run_ic()
    g = fdm.get_property_value
    ixy, ixz, iyz = (g(f"inertia/i{k}-slugs_ft2") for k in ("xy", "xz", "yz"))
    ref = np.array([[g("inertia/ixx-slugs_ft2"), -ixy, ixz],
                    [-ixy, g("inertia/iyy-slugs_ft2"), -iyz],
                    [ixz, -iyz, g("inertia/izz-slugs_ft2")]]) * SLUG * FT**2
    return g("inertia/mass-slugs") * SLUG, ref


_SYSTEMS = [rf"<{tag}\b[^>]*/>|<{tag}\b.*?</{tag}>" for tag in
            ("flight_control", "system", "autopilot")]


def _bare(name: str, tmp: Path) -> Path:
    """A stripped copy (:func:`_sandbox`) without flight-control and system elements: the
    surface positions are plain properties, set from outside in JSBSim and the controls in
    symfd (the chain is not what these tests check)."""
    xml = _sandbox(name, tmp)
    text = xml.read_text()
    for pattern in _SYSTEMS:
        text = re.sub(pattern, "", text, flags=re.S)
    xml.write_text(text)
    return xml


def _set_surfaces(fdm, aircraft, seed: int = 0) -> None:
    """Give every surface property the aerodynamics read a value inside its limits."""
    rng = np.random.default_rng(seed)
    for prop, (control, scale, magnitude) in aircraft.aero.control_properties.items():
        c = aircraft.controls[aircraft.control_index(control)]
        value = rng.uniform(0.2, 0.6) * (c.max if rng.random() < 0.5 else c.min) * scale
        if magnitude:
            continue
        fdm[prop] = value
        mag = "fcs/mag-" + prop[len("fcs/"):]
        if mag in aircraft.aero.control_properties:
            fdm[mag] = abs(value)


def _surfaces(xml: Path | str) -> JSBSimImport:
    """The import of ``xml`` (a path or ``jsbsim:NAME``) with its surface positions as the
    controls: what these tests compare (JSBSim runs the same files without flight-control
    elements, or they have none of their own)."""
    return import_jsbsim(xml, fcs=False)


def _load(tmp, name: str):
    fdm = jsbsim.FGFDMExec(str(tmp), None)
    fdm.set_debug_level(0)
    assert fdm.load_model(name)
    return fdm


_SHAPES = """<?xml version="1.0"?>
<fdm_config name="shapes" version="2.0">
 <metrics>
  <wingarea unit="FT2">100</wingarea><wingspan unit="FT">20</wingspan><chord unit="FT">5</chord>
  <location name="AERORP" unit="IN"><x>100</x><y>0</y><z>0</z></location>
 </metrics>
 <mass_balance>
  <ixx unit="SLUG*FT2">300</ixx><iyy unit="SLUG*FT2">900</iyy><izz unit="SLUG*FT2">1100</izz>
  <ixz unit="SLUG*FT2">20</ixz>
  <emptywt unit="LBS">2000</emptywt>
  <location name="CG" unit="IN"><x>100</x><y>0</y><z>0</z></location>
  <pointmass name="tube"><form shape="tube"><radius unit="FT">2</radius>
   <length unit="FT">10</length></form><weight unit="LBS">300</weight>
   <location unit="IN"><x>60</x><y>-30</y><z>5</z></location></pointmass>
  <pointmass name="cylinder"><form shape="cylinder"><radius unit="IN">9</radius>
   <length unit="M">2</length></form><weight unit="KG">90</weight>
   <location unit="IN"><x>140</x><y>40</y><z>-10</z></location></pointmass>
  <pointmass name="sphere"><form shape="sphere"><radius unit="FT">1.5</radius></form>
   <weight unit="LBS">120</weight>
   <location unit="IN"><x>90</x><y>0</y><z>20</z></location></pointmass>
  <pointmass name="ball"><form shape="ball"><radius unit="FT">1</radius></form>
   <weight unit="LBS">200</weight>
   <location unit="IN"><x>120</x><y>10</y><z>0</z></location></pointmass>
  <pointmass name="own" negated_crossproduct_inertia="false">
   <ixx unit="SLUG*FT2">15</ixx><iyy unit="SLUG*FT2">25</iyy><izz unit="SLUG*FT2">30</izz>
   <ixy unit="SLUG*FT2">2</ixy><ixz unit="SLUG*FT2">-3</ixz><iyz unit="SLUG*FT2">1</iyz>
   <weight unit="LBS">80</weight>
   <location unit="IN"><x>110</x><y>-5</y><z>8</z></location></pointmass>
 </mass_balance>
 <ground_reactions/>
 <aerodynamics>
  <axis name="LIFT"><function name="aero/lift"><product><property>aero/qbar-area</property>
   <property>aero/alpha-rad</property><value>5</value></product></function></axis>
  <axis name="PITCH"><function name="aero/m"><product><property>aero/qbar-area</property>
   <property>metrics/cbarw-ft</property><property>fcs/elevator-pos-rad</property>
   <value>-1</value></product></function></axis>
 </aerodynamics>
</fdm_config>
"""


def _write(tmp, name: str, text: str):
    folder = tmp / "aircraft" / name
    folder.mkdir(parents=True)
    (folder / f"{name}.xml").write_text(text)
    return folder / f"{name}.xml"


def test_point_mass_shapes_and_own_inertia_equal_jsbsim(tmp_path):
    """Point masses with a <form> (tube, cylinder, sphere, ball) or their own ixx..iyz
    (negated_crossproduct_inertia="false") add their own inertia: mass and tensor equal
    JSBSim's inertia/* (to its lb->slug constant, 1e-7)."""
    xml = _write(tmp_path, "shapes", _SHAPES)
    mass, ref = _jsbsim_inertia(_load(tmp_path, "shapes"))
    aircraft = _surfaces(xml).aircraft
    assert aircraft.mass == pytest.approx(mass, rel=1e-7)
    np.testing.assert_allclose(aircraft.inertia, ref, rtol=1e-7, atol=1e-7 * ref.max())


def test_camel_point_mass_balls_equal_jsbsim(tmp_path):
    """The Camel's pilot and fuel are <form shape="ball"> point masses: its mass balance
    equals JSBSim's (its propeller torque still keeps the whole import unsupported)."""
    from symfd.jsbsim.importer import mass_balance
    from symfd.jsbsim.xmlsafe import parse_xml

    xml = _sandbox("Camel", tmp_path)
    mass, ref = _jsbsim_inertia(_load(tmp_path, "Camel"))
    root = parse_xml(xml)
    m, _, inertia = mass_balance(root, root.find("propulsion"))
    assert m == pytest.approx(mass, rel=1e-7)
    np.testing.assert_allclose(inertia, ref, rtol=1e-7, atol=1e-7 * ref.max())


def test_unknown_point_mass_shape_refused(tmp_path):
    xml = _write(tmp_path, "cone", _SHAPES.replace('shape="ball"', 'shape="cone"'))
    with pytest.raises(AircraftError, match=r"cone\.xml:\d+: <form shape='cone'>: "
                                            r"expected one of \['tube'"):
        _surfaces(xml)


@pytest.mark.parametrize("name", ["787-8", "c310", "MD11"])
def test_triangle_violating_inertia_imported_as_jsbsim_uses_it(tmp_path, name):
    """Inertias violating the triangle inequality (positive definite) import with the
    violated inequality recorded, equal to JSBSim's own tensor, and the flag on the
    Aircraft that waives the check explicitly."""
    xml = _sandbox(name, tmp_path)
    mass, ref = _jsbsim_inertia(_load(tmp_path, name))
    imported = _surfaces(xml)
    aircraft = imported.aircraft
    assert aircraft.triangle_inequality is False
    np.testing.assert_allclose(aircraft.inertia, ref, rtol=1e-7, atol=1e-7 * ref.max())
    low, mid, high = np.linalg.eigvalsh(ref)
    assert high > low + mid and low > 0
    note = [a for a in imported.assumptions if "triangle inequality" in a]
    assert len(note) == 1 and f"{high:.6g} > {low:.6g} + {mid:.6g}" in note[0]


def test_triangle_flag_is_explicit_and_positive_definiteness_still_required():
    """Aircraft refuses a triangle-violating tensor by default, accepts it only with
    triangle_inequality=False, and refuses a non-positive-definite one either way."""
    base = load_aircraft("linear_example")
    bad = np.diag([1000.0, 1200.0, 3000.0])                 # 3000 > 1000 + 1200
    with pytest.raises(AircraftError, match="triangle inequality"):
        Aircraft(**{**base.__dict__, "inertia": bad})
    accepted = Aircraft(**{**base.__dict__, "inertia": bad, "triangle_inequality": False})
    np.testing.assert_array_equal(accepted.inertia, bad)
    indefinite = np.array([[1000.0, 0, 1500.0], [0, 1200.0, 0], [1500.0, 0, 2000.0]])
    with pytest.raises(AircraftError, match="expected a positive definite tensor"):
        Aircraft(**{**base.__dict__, "inertia": indefinite, "triangle_inequality": False})
    with pytest.raises(AircraftError, match=r"triangle_inequality: expected True or False"):
        Aircraft(**{**base.__dict__, "triangle_inequality": "no"})


def test_non_positive_definite_jsbsim_inertia_refused(tmp_path):
    """A product of inertia too large for the moments (no mass distribution, no EOM) is
    still refused, naming the principal moments."""
    xml = _write(tmp_path, "shapes", _SHAPES.replace(
        '<ixz unit="SLUG*FT2">20</ixz>', '<ixz unit="SLUG*FT2">1500</ixz>'))
    with pytest.raises(AircraftError, match=r"shapes\.xml:\d+: <mass_balance> inertia: "
                                            r"expected a positive definite tensor, got "):
        _surfaces(xml)


def test_triangle_flag_survives_the_toml_round_trip(tmp_path, capsys):
    """`symfd import-jsbsim jsbsim:c310 --out` prints the inertia assumption and writes
    ``triangle_inequality = false``; the file loads with the same tensor and flag."""
    from symfd.cli import main

    out = tmp_path / "c310.toml"
    assert main(["import-jsbsim", "jsbsim:c310", "--out", str(out)]) == 0
    assert "violate the triangle inequality" in capsys.readouterr().out
    written, direct = load_aircraft(out), load_aircraft("jsbsim:c310")
    assert written.triangle_inequality is False
    np.testing.assert_array_equal(written.inertia, direct.inertia)
    text = out.read_text().replace('"triangle_inequality" = false', '"triangle_inequality" = 1')
    out.write_text(text)
    with pytest.raises(AircraftError, match=r"mass\.triangle_inequality'?: expected true or "
                                            r"false, got 1"):
        load_aircraft(out)


def test_section_files_as_jsbsim_loads_them(tmp_path):
    """The F450 keeps <metrics> and <mass_balance> in files of their own
    (``<metrics file="Metrics.xml"/>``): area, span, mass and inertia equal JSBSim's. Its
    inertia is in KG*M2, which JSBSim converts with its own 1.35594 kg m^2 per slug ft^2
    (exact: 1.3558179...), so JSBSim's figure is converted back with that constant."""
    xml = _sandbox("F450", tmp_path)
    fdm = _load(tmp_path, "F450")
    mass, ref = _jsbsim_inertia(fdm)
    aircraft = _surfaces(xml).aircraft
    g = fdm.get_property_value
    area = aircraft.geometry.S
    assert area == pytest.approx(g("metrics/Sw-sqft") * FT**2, rel=1e-7)
    assert aircraft.geometry.b == pytest.approx(g("metrics/bw-ft") * FT, rel=1e-7)
    assert aircraft.mass == pytest.approx(mass, rel=1e-7)
    ref = ref / (SLUG * FT**2) * 1.35594
    np.testing.assert_allclose(aircraft.inertia, ref, rtol=1e-9, atol=1e-9 * ref.max())


_AXIS_READS = small_aircraft_xml("flaps", """ <aerodynamics>
  <axis name="LIFT">
   <function name="aero/coefficient/CLalpha"><product><property>aero/qbar-area</property>
    <property>aero/alpha-rad</property><value>5</value></product></function>
   <function name="aero/coefficient/CLflapR"><product><property>aero/qbar-area</property>
    <property>fcs/right-flap-pos-rad</property><value>0.8</value></product></function>
   <function name="aero/coefficient/CLflapL"><product><property>aero/qbar-area</property>
    <property>fcs/left-flap-pos-rad</property><value>0.8</value></product></function>
  </axis>
  <axis name="ROLL">
   <function name="aero/coefficient/Clflaps"><product><value>12</value><difference>
    <property>aero/coefficient/CLflapR</property><property>aero/coefficient/CLflapL</property>
   </difference></product></function>
  </axis>
 </aerodynamics>
</fdm_config>
""", wing=(200, 40, 5))


def test_moment_reads_a_named_force_axis_function(tmp_path):
    """A ROLL function reading two LIFT axis functions by name (the Short S.23's
    asymmetric flaps): L = 12 * 0.8 qS (dR - dL), in JSBSim the force axes run first."""
    xml = _write(tmp_path, "flaps", _AXIS_READS)
    aircraft = _surfaces(xml).aircraft
    qbar, d_r, d_l = 3000.0, 0.2, 0.05
    inp = aircraft.complete_input(AeroInput(
        airspeed=70.0, alpha=0.0, beta=0.0, p=0.0, q=0.0, r=0.0, mach=0.2, density=1.2,
        speed_of_sound=340.0, qbar=qbar, altitude=500.0, cg=aircraft.aero.cg,
        controls={"right_flap_pos_rad": d_r, "left_flap_pos_rad": d_l}))
    qs = qbar * 200 * FT**2
    lift = qs * 0.8 * (d_r + d_l)
    np.testing.assert_allclose(np.ravel(aircraft.evaluate(inp).moment),
                               [12 * 0.8 * qs * (d_r - d_l) * FT, 0.0, 0.0], rtol=1e-12,
                               atol=1e-12 * lift)


def test_aero_throttle_is_the_engines_throttle():
    """The OV10's propeller drag reads fcs/throttle-pos-norm, the turbines' throttle: one
    control; its drag at throttle 0 exceeds that at throttle 1 by the file's
    0.07 qbar S (table 0.07 at 0, 0 from 0.05)."""
    aircraft = _surfaces("jsbsim:OV10").aircraft
    assert "throttle_pos_norm" not in aircraft.control_names
    alpha, qbar = 0.05, 4000.0
    drags = []
    for throttle in (0.0, 1.0):
        inp = aircraft.complete_input(AeroInput(
            airspeed=80.0, alpha=alpha, beta=0.0, p=0.0, q=0.0, r=0.0, mach=0.24,
            density=1.1, speed_of_sound=336.0, qbar=qbar, altitude=1000.0,
            cg=aircraft.aero.cg,
            controls={**dict.fromkeys(aircraft.control_names, 0.0), "throttle": throttle}))
        force = np.ravel(aircraft.aero.evaluate(inp).force)
        drags.append(-(force[0] * math.cos(alpha) + force[2] * math.sin(alpha)))
    qs = qbar * aircraft.geometry.S
    assert drags[0] - drags[1] == pytest.approx(0.07 * qs, rel=1e-12)


@pytest.mark.parametrize("name", ["Submarine_Scout", "weather-balloon"])
def test_gas_cells_refused_by_name(name):
    """Buoyancy is not modelled: an aircraft with gas cells is refused naming
    <buoyant_forces> and file:line (never imported without its lift)."""
    with pytest.raises(UnsupportedConstructError) as info:
        import_jsbsim(f"jsbsim:{name}")
    assert info.value.construct.startswith("<buoyant_forces>")
    assert re.search(rf"{name}\.xml:\d+$", info.value.where)


_ATTITUDE = small_aircraft_xml("attitude", """ <aerodynamics>
  <axis name="ROLL"><function name="aero/l"><product><property>aero/qbar-area</property>
   <property>metrics/bw-ft</property><property>attitude/roll-rad</property>
   <value>-0.005</value></product></function></axis>
  <axis name="PITCH"><function name="aero/m"><product><property>aero/qbar-area</property>
   <property>metrics/cbarw-ft</property><property>attitude/theta-deg</property>
   <value>0.001</value></product></function></axis>
 </aerodynamics>
</fdm_config>
""", wing=(200, 40, 5))


def _state(model, phi: float, theta: float, speed: float = 60.0, h: float = 1000.0) -> dict:
    """State values at rest in rotation, bank ``phi``, pitch ``theta``: on the flat Earth
    the velocity along the horizon (alpha = theta), on the rotating Earth due north."""
    form = model.form.attitude
    values = dict(zip((v.name for v in form.variables), form.from_euler(phi, theta, 0.0),
                      strict=True))
    if model.form.earth == "flat":
        values.update(u=speed * math.cos(theta), w=speed * math.sin(theta), z=-h)
    else:
        radius = model.parameter_vector()[model.parameters.index("R_earth")]
        values.update(V_N=speed, R=radius + h)
    engines = getattr(model.aircraft.propulsion, "engines", ())
    values.update({e.state.name: 1.0 for e in engines if hasattr(e, "state")})  # rated rpm
    return values


FORMS = [("flat", "euler"), ("flat", "quaternion"), ("flat", "dcm"), ("rotating", "euler")]


@pytest.fixture(scope="module")
def attitude_aircraft(tmp_path_factory):
    return _surfaces(_write(tmp_path_factory.mktemp("att"), "attitude", _ATTITUDE)).aircraft


@pytest.mark.parametrize("earth, attitude", FORMS)
def test_aero_reads_the_attitude_in_every_model_form(attitude_aircraft, earth, attitude):
    """Aerodynamics reading attitude/roll-rad and attitude/theta-deg (the L410's roll
    term) see the body's Euler angles relative to local NED in every model form: at rest
    in rotation, p_dot = -0.005 qbar S b phi / Ixx and q_dot = 0.001 qbar S c theta[deg] /
    Iyy (c.g. at the reference point, no other moment)."""
    from symfd.eom import build_model

    model = build_model(attitude_aircraft, attitude=attitude, earth=earth)
    phi, theta = 0.3, 0.1
    values = _state(model, phi, theta)
    x, u, p = model.state_vector(values), model.input_vector(), model.parameter_vector()
    xdot = np.ravel(model.dynamics(x, u, p))
    out = model.output_dict(x, u, p)
    for name, angle in (("phi", phi), ("theta", theta)):   # outputs where not states
        assert float(out.get(name, values.get(name))) == pytest.approx(angle, abs=1e-12)
    qs = float(out["qbar"]) * attitude_aircraft.geometry.S
    inertia = attitude_aircraft.inertia
    assert xdot[model.states.index("p")] == pytest.approx(
        -0.005 * qs * attitude_aircraft.geometry.b * phi / inertia[0, 0], rel=1e-9)
    assert xdot[model.states.index("q")] == pytest.approx(
        0.001 * qs * attitude_aircraft.geometry.cbar * math.degrees(theta) / inertia[1, 1],
        rel=1e-9)


@pytest.mark.parametrize("mach", [0.3, 0.85, 1.3, 2.2])
def test_calibrated_airspeed_equals_jsbsim(tmp_path, mach):
    """velocities/vc-kts (the Boeing 314's hull tables read it) from Mach and the static
    pressure rho a^2 / 1.4 equals JSBSim's, subsonic and behind a normal shock; so does
    the equivalent airspeed ve-kts and the Reynolds number aero/Re (the Camel's)."""
    from test_jsbsim_import import _symfd_input

    from symfd.jsbsim.aero import PSF, calibrated_airspeed_fps

    _write(tmp_path, "shapes", _SHAPES)
    fdm = _load(tmp_path, "shapes")
    fdm["ic/h-sl-ft"] = 20000.0
    fdm["ic/mach"] = mach
    fdm.run_ic()
    g = fdm.get_property_value
    rho, a = g("atmosphere/rho-slugs_ft3") * SLUG / FT**3, g("atmosphere/a-fps") * FT
    assert rho * a**2 / 1.4 / PSF == pytest.approx(g("atmosphere/P-psf"), rel=1e-12)
    vc = calibrated_airspeed_fps(g("velocities/mach"), g("atmosphere/P-psf"))
    assert vc == pytest.approx(g("velocities/vc-fps"), rel=1e-12)
    aircraft = _surfaces(tmp_path / "aircraft" / "shapes" / "shapes.xml").aircraft
    props = aircraft.aero.properties(_symfd_input(fdm, aircraft)[0])
    for name in ("velocities/vc-kts", "velocities/ve-kts", "velocities/ve-fps", "aero/Re"):
        assert props[name] == pytest.approx(g(name), rel=1e-9)


@pytest.mark.parametrize("psi", [40.0, -130.0])
def test_flight_path_properties_equal_jsbsim(tmp_path, psi):
    """The Euler angles (heading in JSBSim's [0, 2 pi)), the NED and body velocity and
    the flight path (no wind) from the attitude and the air data equal JSBSim's at a
    banked, pitched, sideslipping state, heading east of north and west of south."""
    from dataclasses import replace

    from test_jsbsim_import import _symfd_input

    xml = _write(tmp_path, "shapes", _SHAPES)
    fdm = _load(tmp_path, "shapes")
    for key, value in {"h-sl-ft": 8000.0, "vt-fps": 300.0, "alpha-deg": 6.0, "beta-deg": -3.0,
                       "phi-deg": 25.0, "theta-deg": -4.0, "psi-true-deg": psi}.items():
        fdm[f"ic/{key}"] = value
    fdm.run_ic()
    g = fdm.get_property_value
    aircraft = _surfaces(xml).aircraft
    inp, _ = _symfd_input(fdm, aircraft)
    inp = replace(inp, attitude=(g("attitude/phi-rad"), g("attitude/theta-rad"),
                                 g("attitude/psi-rad")))
    props = aircraft.aero.properties(inp)
    names = [f"velocities/{k}-fps" for k in ("u", "v", "w", "v-north", "v-east", "v-down")]
    names += [f"attitude/{k}" for k in ("roll-rad", "pitch-rad", "heading-true-rad",
                                       "psi-deg", "phi-deg", "theta-rad")]
    for name in ["flight-path/gamma-rad", *names]:
        assert props[name] == pytest.approx(g(name), rel=1e-9, abs=1e-9)
    assert g("attitude/heading-true-rad") == pytest.approx(math.radians(psi % 360), rel=1e-9)


@pytest.mark.parametrize("name, banked_roll_moment", [("L410", True), ("Boeing314", False)])
def test_attitude_reading_aircraft_forces_equal_jsbsim(tmp_path, name, banked_roll_moment):
    """The L410 (a roll moment against attitude/roll-rad) and the Boeing 314 (hull tables
    of vc-kts, flight path, weight and pitch, which vanish off the water): body-axis
    aerodynamic force and moment about the c.g. equal JSBSim's at a banked, climbing state
    with rates, to 1e-9 relative; the L410's moment differs at zero bank."""
    from dataclasses import replace

    from test_jsbsim_import import STATES, _jsbsim_state, _symfd_input

    xml = _bare(name, tmp_path)
    fdm = _load(tmp_path, name)
    aircraft = _surfaces(xml).aircraft
    _set_surfaces(fdm, aircraft)
    fdm["ic/phi-deg"] = 20.0
    fdm["ic/gamma-deg"] = 4.0
    _jsbsim_state(fdm, STATES["rates"], 250.0)
    g = fdm.get_property_value
    inp, fixed = _symfd_input(fdm, aircraft)
    assert max(abs(v) for v in inp.controls.values()) > 0.01
    inp = replace(inp, attitude=(g("attitude/phi-rad"), g("attitude/theta-rad"),
                                 g("attitude/psi-rad")))
    assert abs(g("attitude/phi-rad")) > 0.3
    _, _, m_rp = assert_aero_loads_equal_jsbsim(fdm, aircraft, inp, fixed)
    level = aircraft.aero.body_loads(replace(inp, attitude=(0.0, 0.0, 0.0)), fixed)
    ref_moment = np.array([g(f"moments/{a}-aero-lbsft") for a in "lmn"])
    change = np.max(np.abs(np.subtract(level[2], m_rp))) / abs(ref_moment).max()
    assert (change > 1e-4) == banked_roll_moment


def test_rocket_grains_and_stage_shapes_equal_jsbsim(tmp_path):
    """The J246 launcher: no empty weight (JSBSim's default 0), stages as <form> tubes and
    cylinders, solid boosters as bored CYLINDRICAL grains: mass and inertia equal JSBSim's
    inertia/* (to its lb->slug constant, 1e-7)."""
    xml = _sandbox("J246", tmp_path)
    mass, ref = _jsbsim_inertia(_load(tmp_path, "J246"))
    aircraft = _surfaces(xml).aircraft
    assert aircraft.mass == pytest.approx(mass, rel=1e-7)
    np.testing.assert_allclose(aircraft.inertia, ref, rtol=1e-7, atol=1e-7 * ref.max())


_GRAIN = """
 <propulsion>
  <tank type="FUEL"><location unit="IN"><x>100</x><y>0</y><z>0</z></location>
   <radius unit="FT">1.5</radius>
   <grain_config type="{kind}"><length unit="FT">8</length>
    <bore_diameter unit="FT">1</bore_diameter></grain_config>
   <capacity unit="LBS">2000</capacity><contents unit="LBS">{contents}</contents>
  </tank>
 </propulsion>
"""


@pytest.mark.parametrize("kind", ["CYLINDRICAL", "ENDBURNING"])
def test_partly_burnt_grain_inertia_equals_jsbsim(tmp_path, kind):
    """A grain 60 % full: the bore has widened (cylindrical) or the grain shortened (end
    burning) as FGTank computes; the inertia equals JSBSim's."""
    text = _SHAPES.replace(" <ground_reactions/>",
                           " <ground_reactions/>" + _GRAIN.format(kind=kind, contents=1200))
    xml = _write(tmp_path, "shapes", text)
    mass, ref = _jsbsim_inertia(_load(tmp_path, "shapes"))
    aircraft = _surfaces(xml).aircraft
    assert aircraft.mass == pytest.approx(mass, rel=1e-7)
    np.testing.assert_allclose(aircraft.inertia, ref, rtol=1e-7, atol=1e-7 * ref.max())


@pytest.mark.parametrize("earth, attitude", FORMS)
def test_triangle_waiver_reaches_every_model_form(earth, attitude):
    """The c310's waived tensor is the model's (parameters Ixx..Iyz) and passes the model's
    numeric mass check in every form; the same tensor without the waiver is refused
    there too."""
    from dataclasses import replace

    from symfd.eom import build_model
    from symfd.errors import ModelError

    aircraft = load_aircraft("jsbsim:c310")
    model = build_model(aircraft, attitude=attitude, earth=earth)
    p = model.parameter_vector()
    i = aircraft.inertia
    given = dict(Ixx=i[0, 0], Iyy=i[1, 1], Izz=i[2, 2], Ixz=-i[0, 2], Ixy=-i[0, 1],
                 Iyz=-i[1, 2])
    for name, value in given.items():
        assert p[model.parameters.index(name)] == pytest.approx(value, rel=1e-15, abs=1e-9)
    x, u = model.state_vector(_state(model, 0.1, 0.05)), model.input_vector()
    assert np.all(np.isfinite(model.dynamics(x, u, p)))
    strict = replace(model, checks=build_model(replace(
        aircraft, inertia=np.diag([3.0, 4.0, 5.0]), triangle_inequality=True),
        attitude=attitude, earth=earth).checks)
    with pytest.raises(ModelError, match="triangle inequality"):
        strict.dynamics(x, u, p)


def test_old_format_file_refused_in_one_line(capsys):
    """The shipped 'blank' is a pre-2.0 <FDM_CONFIG> file (JSBSim 1.3 does not load it
    either): one line, exit status 2, naming the format."""
    from symfd.cli import main

    assert main(["import-jsbsim", "jsbsim:blank"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1
    assert re.search(r"blank\.xml:1: expected a JSBSim <fdm_config> aircraft file, got "
                     r"<FDM_CONFIG> \(the pre-2\.0 JSBSim format", err)


def test_propulsion_loads_read_by_aero_are_zero_without_propulsion(tmp_path):
    """The pogo's roll moment counters the propeller torque (moments/l-prop-lbsft, -1 x).
    With its propulsion not imported (no thrust) the import records that moment as 0, and
    the aerodynamic loads equal JSBSim's with its engine off (its torque 0) to 1e-9; a
    torque given instead enters the roll moment as the file says, -1 x."""
    from test_jsbsim_import import STATES, _jsbsim_state, _symfd_input

    xml = _bare("pogo-jsbsim", tmp_path)
    fdm = _load(tmp_path, "pogo-jsbsim")
    imported = _surfaces(xml)
    _set_surfaces(fdm, imported.aircraft)
    _jsbsim_state(fdm, STATES["sideslip"], 150.0)
    g = fdm.get_property_value
    assert g("moments/l-prop-lbsft") == 0.0
    assert "moments/l-prop-lbsft = 0, as the propulsion is not imported" in imported.assumptions
    aircraft = imported.aircraft
    inp, fixed = _symfd_input(fdm, aircraft)
    _, _, m_rp = assert_aero_loads_equal_jsbsim(fdm, aircraft, inp, fixed)
    powered = aircraft.aero.body_loads(inp, {**fixed, "moments/l-prop-lbsft": 250.0})[2]
    assert powered[0] - m_rp[0] == pytest.approx(-250.0, rel=1e-12)
