"""Running JSBSim itself (the jsbsim package) safely, for the tests that compare with it.

JSBSim never opens sockets or writes files here: each aircraft is loaded from a
temporary copy without its network ``<input port=...>`` and ``<output type=...>``
elements (the c172x and the 737 have both). The same stripped file is what symfd
imports, so both read the same aircraft.
"""

from __future__ import annotations

import re
import shutil
from pathlib import Path

import jsbsim

from symfd.aircraft.aero import AeroInput
from symfd.jsbsim.aero import FT, PSF, SLUG

_IN = 0.0254
_NETWORK = [r"<!--.*?-->", r"<input\b[^>]*\bport=[^>]*/>", r"<input\b[^>]*\bport=[^>]*>.*?</input>",
            r"<output\b[^>]*\btype=[^>]*/>", r"<output\b[^>]*\btype=[^>]*>.*?</output>"]
_ENGINE_FILES = r"<engine\s+file=\"([^\"]+)\""
_FCS = r"<flight_control\b.*?</flight_control>"
_AUGMENTED = r"<augmented>[^<]*</augmented>"
_RATES_OF_AIR_ANGLES = r"<property>\s*aero/(?:alpha|beta)dot-(?:rad|deg)_sec\s*</property>"

EARTH_RADIUS_FT = 20925646.32546
"""The radius of JSBSim's spherical planet in these tests [ft]."""
EARTH_GM = 14.0764417572E15
"""Its gravitational parameter [ft^3/s^2]."""


def _sandbox(name: str, tmp: Path, *, afterburner: bool = True, fcs: bool = True,
             air_angle_rates: bool = True) -> Path:
    """A copy of the JSBSim root with aircraft ``name`` stripped of sockets and outputs.

    ``afterburner=False`` gives it copies of its engine files with ``<augmented>0``, in the
    aircraft's ``Engines`` folder, which both JSBSim and symfd search before the shared
    ``engine`` folder (for an engine with ``augmethod`` 2, whose afterburner adds thrust
    only for a throttle above 1, FGTurbine's thrust up to full military throttle is the
    same); ``fcs=False`` removes the
    ``<flight_control>`` element, so that the surface positions are plain properties
    set from outside (no actuators, no feedback); ``air_angle_rates=False`` replaces
    every read of ``aero/alphadot-*`` and ``aero/betadot-*`` by the value 0, the
    steady-flight assumption symfd's import makes.
    """
    root = Path(jsbsim.get_default_root_dir())
    dst = tmp / "aircraft" / name
    shutil.copytree(root / "aircraft" / name, dst)
    xml = dst / f"{name}.xml"
    text = xml.read_text()
    for pattern in _NETWORK + ([] if fcs else [_FCS]):
        text = re.sub(pattern, "", text, flags=re.S)
    if not afterburner:
        (dst / "Engines").mkdir(exist_ok=True)
        for engine in set(re.findall(_ENGINE_FILES, text)):
            spec = (root / "engine" / f"{engine}.xml").read_text()
            assert re.search(r"<augmethod>\s*2\s*</augmethod>", spec)
            (dst / "Engines" / f"{engine}.xml").write_text(
                re.sub(_AUGMENTED, "<augmented>0</augmented>", spec))
    if not air_angle_rates:
        text = re.sub(_RATES_OF_AIR_ANGLES, "<value>0</value>", text)
    assert "port=" not in text
    xml.write_text(text)
    for folder in ("engine", "systems"):
        (tmp / folder).symlink_to(root / folder)
    return xml


def spherical_planet(fdm, tmp: Path, radius_ft: float = EARTH_RADIUS_FT,
                     gm: float = EARTH_GM) -> None:
    """Load a non-rotating spherical planet with point-mass gravity (gravity model 0)."""
    planet = tmp / "sphere.xml"
    planet.write_text('<?xml version="1.0"?><planet name="sphere">'
                      f'<equatorial_radius unit="FT">{radius_ft!r}</equatorial_radius>'
                      f'<polar_radius unit="FT">{radius_ft!r}</polar_radius>'
                      '<rotation_rate unit="RAD/SEC">0</rotation_rate>'
                      f'<GM unit="FT3/SEC2">{gm!r}</GM><J2>0</J2></planet>')
    assert fdm.load_planet(str(planet), False)
    fdm["simulation/gravity-model"] = 0


def _symfd_input(fdm, aircraft) -> tuple[AeroInput, dict]:
    """The AeroInput of JSBSim's current state (air data, surfaces, c.g.), and the
    properties symfd fixes by assumption (alphadot, h/b), taken from JSBSim."""
    g = fdm.get_property_value
    controls = {c: g(p) / s for p, (c, s, mag) in aircraft.aero.control_properties.items()
                if not mag}
    if "throttle" in aircraft.control_names:
        controls["throttle"] = g("fcs/throttle-pos-norm[0]")
    settings = {s: g(p) for p, s in aircraft.aero.setting_properties.items()}
    cg = [(g("metrics/aero-rp-x-in") - g("inertia/cg-x-in")) * _IN,
          (g("inertia/cg-y-in") - g("metrics/aero-rp-y-in")) * _IN,
          (g("metrics/aero-rp-z-in") - g("inertia/cg-z-in")) * _IN]
    inp = AeroInput(
        airspeed=g("velocities/vt-fps") * FT, alpha=g("aero/alpha-rad"),
        beta=g("aero/beta-rad"), p=g("velocities/p-aero-rad_sec"),
        q=g("velocities/q-aero-rad_sec"), r=g("velocities/r-aero-rad_sec"),
        mach=g("velocities/mach"), density=g("atmosphere/rho-slugs_ft3") * SLUG / FT**3,
        speed_of_sound=g("atmosphere/a-fps") * FT, qbar=g("aero/qbar-psf") * PSF,
        altitude=g("position/h-sl-ft") * FT, controls=controls, settings=settings, cg=cg)
    fixed = ("aero/alphadot-rad_sec", "aero/betadot-rad_sec", "aero/h_b-mac-ft",
             "aero/h_b-cg-ft", "velocities/p-rad_sec", "velocities/q-rad_sec",
             "velocities/r-rad_sec")
    return aircraft.complete_input(inp), {p: g(p) for p in fixed}
