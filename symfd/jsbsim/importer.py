"""Import a JSBSim aircraft file (``<fdm_config>``) as a symfd :class:`~symfd.aircraft.Aircraft`.

What is imported, and how (every approximation is an entry of
:attr:`JSBSimImport.assumptions`, printed by ``symfd import-jsbsim``):

- **mass balance** (``FGMassBalance``): empty weight, point masses and fuel
  tank contents give the mass and the c.g. (structural frame: inches, x aft,
  y right, z up); the inertia is JSBSim's: the empty inertia (with the
  ``negated_crossproduct_inertia`` convention, default true) plus the
  parallel-axis terms of the empty mass, every point mass and every tank
  content about the total c.g. (tank own inertia 0 for liquid fuel);
- **aerodynamics**: :class:`symfd.jsbsim.aero.JSBSimAero`, moments transferred
  from ``AERORP`` to the c.g., which is the runtime parameter ``x_cg, y_cg, z_cg``;
- **flight control** (default, ``fcs=True``): the ``<system>``, ``<autopilot>`` and
  ``<flight_control>`` channels (included files from the aircraft's ``Systems/`` folder or
  the package's ``systems/``) at JSBSim's steady state (:mod:`symfd.jsbsim.fcs`); the
  aerodynamics read the surfaces the chain computes, feedback on the air data and body
  rates included. The controls are the pilot commands the chain reads
  (:data:`symfd.jsbsim.fcs.COMMANDS`, ``[-1, 1]`` or ``[0, 1]``; every
  ``fcs/throttle-cmd-norm[n]`` is the one ``throttle``); elevator, aileron and rudder
  commands get inferred roles, the trim, flap, speedbrake and spoiler commands role
  ``none`` (held in trim); ``gear/gear-cmd-norm`` is the setting ``gear_cmd_norm``.
  Every steady-state or removed dynamic element is a recorded assumption naming its
  ``file:line``;
- **controls** with ``fcs=False``: every ``fcs/...`` property the aerodynamics read is a
  control in its unit (``-rad`` and ``-deg`` an angle in rad, else a fraction), limited by
  the ``clipto`` of the flight-control component writing it (or the range of an
  ``aerosurface_scale``, or the positions of a ``kinematic``); its role is inferred
  from the model, except that a control deploying one way only (lower limit >= 0:
  flaps, speedbrakes, spoilers) has role ``none`` and is held in trim; the chain itself
  is not imported (for designing one's own control laws);
- **propulsion**: turbines with ``direct`` thrusters at steady state, afterburners
  included (:mod:`symfd.jsbsim.propulsion`), or piston engines or turboprops driving
  fixed-pitch or constant-speed propellers with the propeller speed (and blade angle)
  as states (:mod:`symfd.jsbsim.piston`; the aerodynamics may read the propellers'
  thrust coefficient and induced velocity), on one throttle control; with the chain,
  the engines read the throttle, mixture and governor positions it writes
  (:mod:`symfd.jsbsim.engine_inputs`); any other engine (turbine driving a propeller,
  supercharged piston, rocket, electric) or a mix leaves the aircraft without thrust,
  recorded;
- ``aero/stall-hyst-norm`` (stall hysteresis, a discrete memory) and
  ``gear/gear-pos-norm`` become settings, default 0 (unstalled branch, gear up).

Files are read only from the aircraft's folder (its ``Engines/`` and ``Systems/``) and
the installed ``jsbsim`` package's ``engine`` and ``systems`` folders; ``<input>``
elements (network sockets) are never evaluated.
"""

from __future__ import annotations

import contextlib
import math
import os
import re
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import casadi as ca
import numpy as np

from symfd.aircraft import Aircraft, Control, Geometry, Setting, inertia_problem
from symfd.aircraft.aero import AeroInput
from symfd.errors import AircraftError
from symfd.jsbsim.aero import FT, SLUG, AxisFunctions, JSBSimAero
from symfd.jsbsim.electric import (
    ELECTRIC_ASSUMPTION,
    ELECTRIC_ENGINES,
    BrushlessMotor,
    ElectricEngine,
)
from symfd.jsbsim.engine_inputs import (
    CHAIN_GOVERNOR_ASSUMPTION,
    connect,
    engine_wiring,
    held_mixture_commands,
    wiring_assumption,
)
from symfd.jsbsim.fcs import (
    COMMANDS,
    FGFCS_SURFACES,
    FlightControl,
    Trace,
    chain_constants,
    command_name,
    command_properties,
    flight_control_channels,
)
from symfd.jsbsim.functions import UnsupportedConstructError, properties_read
from symfd.jsbsim.piston import (
    GOVERNOR_ASSUMPTION,
    PISTON_ASSUMPTION,
    TURBOPROP_ASSUMPTION,
    PistonPropulsion,
    TurbopropEngine,
    build_piston_propulsion,
    governor_control,
    mixture_function,
)
from symfd.jsbsim.propulsion import (
    THROTTLE,
    Augmentation,
    Turbine,
    TurbinePropulsion,
    reads_engine_properties,
    reverser_writers,
    thruster_direction,
)
from symfd.jsbsim.xmlsafe import Node, parse_xml, resolve_include

__all__ = ["PREFIX", "JSBSimImport", "import_jsbsim", "jsbsim_package_root", "jsbsim_path",
           "shipped_aircraft"]

PREFIX = "jsbsim:"
"""Prefix naming an aircraft of the installed jsbsim package: ``jsbsim:c172x``."""

IN = 0.0254
"""1 in [m]."""
LB = 0.45359237
"""1 lb [kg]."""

_UNITS = {
    "LBS": ("mass", LB), "LB": ("mass", LB), "KG": ("mass", 1.0), "SLUG": ("mass", SLUG),
    "IN": ("length", IN), "FT": ("length", FT), "M": ("length", 1.0),
    "FT2": ("area", FT**2), "M2": ("area", 1.0),
    "SLUG*FT2": ("inertia", SLUG * FT**2), "KG*M2": ("inertia", 1.0),
    "DEG": ("angle", math.pi / 180), "RAD": ("angle", 1.0),
}
"""JSBSim unit attribute -> (dimension, factor to SI)."""

_DEFAULT_UNITS = {"mass": "LBS", "length": "FT", "area": "FT2", "inertia": "SLUG*FT2",
                  "angle": "RAD"}

_SETTING_PROPERTIES = {"aero/stall-hyst-norm": "stall_hyst_norm",
                       "gear/gear-pos-norm": "gear_pos_norm"}
"""Properties with memory or configuration meaning, imported as settings (default 0)."""

PROPULSION_LOADS = tuple(f"forces/fb{a}-prop-lbs" for a in "xyz") + tuple(
    f"moments/{a}-prop-lbsft" for a in "lmn")
"""JSBSim's propulsive force and moment, which some aerodynamics read (a roll moment
countering the propeller torque): 0 when the propulsion is not imported (no thrust)."""

WEIGHT = "inertia/weight-lbs"
"""JSBSim's total weight [lb], read by some aerodynamics (hull and float tables)."""

_THROTTLE_POSITION = re.compile(r"fcs/throttle-pos-norm(\[\d+\])?")
"""The engines' throttle positions: with imported engines, the aerodynamics read the same
``throttle`` control the engines do (e.g. propeller drag against throttle)."""

_DEFAULT_LIMITS = {"rad": (-math.radians(30.0), math.radians(30.0)), "-": (-1.0, 1.0)}


@dataclass(frozen=True)
class JSBSimImport:
    """An imported aircraft and the approximations made to import it."""

    aircraft: Aircraft
    assumptions: tuple[str, ...]
    source: Path


def jsbsim_package_root() -> Path:
    """The installed jsbsim package's data folder (aircraft, engine, systems)."""
    try:
        import jsbsim
    except ImportError:
        raise AircraftError("jsbsim: names like 'jsbsim:c172x' need the jsbsim package; "
                            "expected it installed (pip install jsbsim), got none") from None
    return Path(jsbsim.get_default_root_dir())


def shipped_aircraft() -> tuple[str, ...]:
    """Names of the aircraft of the installed jsbsim package (``aircraft/<name>/<name>.xml``)."""
    root = jsbsim_package_root() / "aircraft"
    return tuple(sorted(p.name for p in root.iterdir() if (p / f"{p.name}.xml").is_file()))


def jsbsim_path(name_or_path: str | os.PathLike[str]) -> tuple[Path, list[Path]]:
    """The aircraft file of ``jsbsim:NAME`` or a path, and the folders its includes may use.

    Raises
    ------
    AircraftError
        Unknown shipped name (the message lists them) or a missing file.
    """
    text = os.fspath(name_or_path)
    if text.startswith(PREFIX):
        name = text[len(PREFIX):]
        names = shipped_aircraft()
        if name not in names:
            raise AircraftError(f"unknown JSBSim aircraft {name!r}; expected one of "
                                f"{list(names)}")
        root = jsbsim_package_root()
        folder = root / "aircraft" / name
        return folder / f"{name}.xml", [folder, folder / "Engines", root / "engine",
                                        root / "systems"]
    path = Path(text)
    if not path.is_file():
        raise AircraftError(f"{path}: no such JSBSim aircraft file; expected an existing "
                            "XML file")
    folders = [path.parent, path.parent / "Engines"]
    with contextlib.suppress(AircraftError):  # without jsbsim: the file's folders only
        folders.extend([jsbsim_package_root() / "engine", jsbsim_package_root() / "systems"])
    return path, folders


def _system_folders(path: Path, folders: list[Path]) -> list[Path]:
    """Where ``<system file=...>`` is looked for, in JSBSim's order (``FGFCS::FindFullPathName``):
    the aircraft's folder, its ``Systems`` and ``systems`` folders, the package's ``systems``."""
    return [path.parent, path.parent / "Systems", path.parent / "systems",
            *(f for f in folders if f.name == "systems")]


def _quantity(node: Node | None, dimension: str, where: str, default: float | None = None
              ) -> float:
    if node is None:
        if default is None:
            raise AircraftError(f"{where}: missing element; expected a {dimension}")
        return default
    unit = node.attrib.get("unit", _DEFAULT_UNITS[dimension]).upper()
    if _UNITS.get(unit, ("",))[0] != dimension:
        raise AircraftError(f"{node.where}: <{node.tag} unit={unit!r}>: expected a {dimension} "
                            f"unit among {[u for u, v in _UNITS.items() if v[0] == dimension]}")
    return node.number() * _UNITS[unit][1]


def _location(node: Node | None, where: str) -> np.ndarray:
    """A structural-frame location [m] (x aft, y right, z up)."""
    if node is None:
        raise AircraftError(f"{where}: missing <location>; expected x, y, z")
    unit = node.attrib.get("unit", "IN").upper()
    if _UNITS.get(unit, ("",))[0] != "length":
        raise AircraftError(f"{node.where}: <location unit={unit!r}>: expected a length unit")
    return np.array([(node.find(k).number() if node.find(k) is not None else 0.0)
                     for k in "xyz"]) * _UNITS[unit][1]


def _to_body(r: np.ndarray) -> np.ndarray:
    """Structural (x aft, y right, z up) to body axes (x fwd, y right, z down)."""
    return np.array([-r[0], r[1], -r[2]])


def _point_inertia(mass: float, r_body: np.ndarray) -> np.ndarray:
    return mass * (float(r_body @ r_body) * np.eye(3) - np.outer(r_body, r_body))


def _inertia_matrix(node: Node) -> np.ndarray:
    """The ``ixx ... iyz`` children of ``node`` as a body-axis tensor [kg m^2] (absent: 0),
    as JSBSim's ``ReadInertiaMatrix``: the products are negated (``I = [[ixx, -ixy,
    ixz], ...]``, the structural frame's y and z flipped) unless the element says
    ``negated_crossproduct_inertia="false"``."""
    j = {k: _quantity(node.find(k), "inertia", node.where, 0.0)
         for k in ("ixx", "iyy", "izz", "ixy", "ixz", "iyz")}
    sign = 1.0 if node.attrib.get("negated_crossproduct_inertia", "true") != "false" else -1.0
    return np.array([[j["ixx"], -sign * j["ixy"], sign * j["ixz"]],
                     [-sign * j["ixy"], j["iyy"], -sign * j["iyz"]],
                     [sign * j["ixz"], -sign * j["iyz"], j["izz"]]])


_SHAPES = {"tube": (1.0, 6.0), "cylinder": (0.5, 3.0), "sphere": (2 / 3, None),
           "ball": (0.4, None)}
"""``<form shape>`` -> (k, c): I_xx = k m r^2 and, for a body of revolution about x of
length L, I_yy = I_zz = m (c r^2 + L^2) / 12 (thin tube, solid cylinder); spheres (thin
shell) and balls (solid) have k m r^2 about every axis (``FGMassBalance::PointMass``)."""


def _own_inertia(pm: Node, mass: float) -> np.ndarray:
    """A point mass's inertia about its own c.g. [kg m^2]: its ``<form>`` shape, else its
    own ``ixx ... iyz`` (0 if none), as ``FGMassBalance::AddPointMass``."""
    form = pm.find("form")
    if form is None:
        return _inertia_matrix(pm)
    shape = form.attrib.get("shape", "")
    if shape not in _SHAPES:
        raise AircraftError(f"{form.where}: <form shape={shape!r}>: expected one of "
                            f"{list(_SHAPES)}")
    k, c = _SHAPES[shape]
    radius = _quantity(form.find("radius"), "length", form.where, 0.0)
    length = _quantity(form.find("length"), "length", form.where, 0.0)
    axial = k * mass * radius**2
    across = axial if c is None else mass * (c * radius**2 + length**2) / 12.0
    return np.diag([axial, across, across])


def _base_cg(mb: Node, empty: float) -> np.ndarray:
    """The empty c.g. (``<location name="CG">``, else the first ``<location>``); the
    origin when the empty weight is 0 (JSBSim's default, nothing to locate)."""
    locations = mb.findall("location")
    named = [loc for loc in locations if loc.attrib.get("name") == "CG"]
    if not (named or locations) and empty == 0.0:
        return np.zeros(3)
    return _location((named or locations or [None])[0], mb.where)


def mass_balance(root: Node, propulsion: Node | None) -> tuple[float, np.ndarray, np.ndarray]:
    """``(mass [kg], c.g. in the structural frame [m], inertia about the c.g. [kg m^2])``.

    As ``FGMassBalance``: the empty inertia (:func:`_inertia_matrix`), plus the
    parallel-axis terms of the empty mass (``emptywt``, default 0), of every point mass
    and of every tank content about the total c.g., plus each point mass's own inertia
    (:func:`_own_inertia`) and each tank content's.
    """
    mb = root.find("mass_balance")
    if mb is None:
        raise AircraftError(f"{root.where}: missing <mass_balance>; expected one")
    base = _inertia_matrix(mb)
    empty = _quantity(mb.find("emptywt"), "mass", mb.where, 0.0)
    items = [(empty, _base_cg(mb, empty))]
    own = np.zeros((3, 3))
    for pm in mb.findall("pointmass"):
        weight = _quantity(pm.find("weight"), "mass", pm.where)
        items.append((weight, _location(pm.find("location"), pm.where)))
        own = own + _own_inertia(pm, weight)
    for tank in (propulsion.findall("tank") if propulsion is not None else []):
        contents, where, own_tank = _tank(tank)
        if contents > 0:
            items.append((contents, where))
            own = own + own_tank
    mass = sum(m for m, _ in items)
    if not mass > 0:
        raise AircraftError(f"{mb.where}: <mass_balance>: expected a positive total of "
                            f"empty weight, point masses and tank contents, got {mass!r} kg")
    cg = sum(m * r for m, r in items) / mass
    inertia = base + sum(_point_inertia(m, _to_body(r - cg)) for m, r in items)
    return mass, cg, inertia + own


def _grain_inertia(tank: Node, contents: float, radius: float) -> np.ndarray:
    """The own inertia [kg m^2] of a solid-propellant grain (``<grain_config>``), as
    ``FGTank::CalculateInertias``: a cylinder about the body x axis burning from its bore
    (``CYLINDRICAL``: the bore widens with the burnt fraction) or from its end
    (``ENDBURNING``: it shortens), ``I_xx = m (R^2 + r^2) / 2``, ``I_yy = I_zz = m (3 (R^2
    + r^2) + L^2) / 12``."""
    grain = tank.find("grain_config")
    kind = grain.attrib.get("type", "")
    if kind not in ("CYLINDRICAL", "ENDBURNING"):
        raise UnsupportedConstructError(f"<grain_config type={kind!r}>", grain.where)
    fill = contents / _quantity(tank.find("capacity"), "mass", tank.where)
    length = _quantity(grain.find("length"), "length", grain.where, 0.0)
    bore = 0.0
    if kind == "CYLINDRICAL":
        bore = _quantity(grain.find("bore_diameter"), "length", grain.where, 0.0) / 2
        if not bore < radius:
            raise AircraftError(f"{grain.where}: <bore_diameter>: expected less than the "
                                f"grain's diameter {2 * radius:.6g} m, got {2 * bore:.6g} m")
        bore = math.sqrt(radius**2 - fill * (radius**2 - bore**2))
    else:
        length = fill * length
    squares = radius**2 + bore**2
    across = contents * (3 * squares + length**2) / 12
    return np.diag([contents * squares / 2, across, across])


def _tank(tank: Node) -> tuple[float, np.ndarray, np.ndarray]:
    """``(contents [kg], location [m], own inertia tensor [kg m^2])`` of a tank.

    As ``FGTank``: the location moves from ``drain_location`` to ``location`` with
    the fill ratio; liquid contents are a sphere of the tank's radius, ``0.4 k m R^2``
    about each axis (``k`` the ``inertia_factor``, default 1); solid propellant is its
    grain (:func:`_grain_inertia`).
    """
    contents = _quantity(tank.find("contents"), "mass", tank.where, 0.0)
    location = _location(tank.find("location"), tank.where)
    if tank.find("drain_location") is not None and contents > 0:
        capacity = _quantity(tank.find("capacity"), "mass", tank.where)
        drain = _location(tank.find("drain_location"), tank.where)
        location = drain + contents / capacity * (location - drain)
    radius = _quantity(tank.find("radius"), "length", tank.where, 0.0)
    if tank.find("grain_config") is not None:
        return contents, location, _grain_inertia(tank, contents, radius)
    factor = tank.find("inertia_factor").number() if tank.find("inertia_factor") else 1.0
    return contents, location, 0.4 * factor * contents * radius**2 * np.eye(3)


def _metrics(root: Node) -> tuple[Geometry, dict[str, float], np.ndarray]:
    m = root.find("metrics")
    if m is None:
        raise AircraftError(f"{root.where}: missing <metrics>; expected one")
    S = _quantity(m.find("wingarea"), "area", m.where)
    b = _quantity(m.find("wingspan"), "length", m.where)
    cbar = _quantity(m.find("chord"), "length", m.where)
    props = {"metrics/Sw-sqft": S / FT**2, "metrics/bw-ft": b / FT, "metrics/cbarw-ft": cbar / FT}
    for tag, prop, dim in (("htailarea", "metrics/Sh-sqft", "area"),
                           ("htailarm", "metrics/lh-ft", "length"),
                           ("vtailarea", "metrics/Sv-sqft", "area"),
                           ("vtailarm", "metrics/lv-ft", "length")):
        if m.find(tag) is not None:
            props[prop] = _quantity(m.find(tag), dim, m.where) / (FT**2 if dim == "area" else FT)
    incidence = _quantity(m.find("wing_incidence"), "angle", m.where, 0.0)
    props.update({"metrics/iw-rad": incidence, "metrics/iw-deg": math.degrees(incidence)})
    rp = next((loc for loc in m.findall("location") if loc.attrib.get("name") == "AERORP"), None)
    return Geometry(S=S, b=b, cbar=cbar), props, _location(rp, m.where)


def _declared_constants(root: Node) -> dict[str, float]:
    """``<property value="...">name</property>`` declarations (JSBSim's initial values;
    a section's own declarations without a value are 0, as ``FGModelFunctions::Load``)."""
    out = {node.text.strip(): 0.0 for section in root.children
           for node in section.findall("property") if node.text.strip()}
    for node in root.iter():
        if node.tag == "property" and "value" in node.attrib:
            try:
                out[node.text.strip()] = float(node.attrib["value"])
            except ValueError:
                raise AircraftError(f"{node.where}: <property value=...>: expected a number, "
                                    f"got {node.attrib['value']!r}") from None
    return out


_SECTIONS = ("metrics", "mass_balance", "propulsion", "aerodynamics")
"""Sections that may be in a file of their own (``<metrics file="Metrics.xml"/>``)."""


def _include_sections(root: Node, folders: list[Path]) -> None:
    """Replace each section with a ``file`` attribute by that file's document, as
    ``FGModelLoader::Open`` does."""
    for k, child in enumerate(root.children):
        if child.tag in _SECTIONS and "file" in child.attrib:
            doc = parse_xml(resolve_include(child.attrib["file"], folders, ".xml", child.where))
            if doc.tag != child.tag:
                raise AircraftError(f"{doc.where}: expected a <{child.tag}> document (included "
                                    f"at {child.where}), got <{doc.tag}>")
            root.children[k] = doc


def _inertia_assumption(inertia: np.ndarray, where: str) -> str | None:
    """The recorded assumption of a positive definite inertia violating the triangle
    inequality (JSBSim uses any such tensor as given), or None if it obeys it.

    Raises
    ------
    AircraftError
        The tensor is not positive definite (no equations of motion).
    """
    if inertia_problem(inertia) is None:
        return None
    problem = inertia_problem(inertia, triangle=False)
    if problem is not None:
        raise AircraftError(f"{where}: <mass_balance> inertia: {problem}")
    low, mid, high = np.linalg.eigvalsh(inertia)
    return (f"inertia used as JSBSim does, although its principal moments [{low:.6g}, "
            f"{mid:.6g}, {high:.6g}] kg m^2 violate the triangle inequality ({high:.6g} > "
            f"{low:.6g} + {mid:.6g}, no real mass distribution has them); it is positive "
            "definite, so the equations of motion are well posed")


def _definitions(aero: Node) -> dict[str, Node]:
    """Property -> the ``<function name=...>`` defining it: the aerodynamics' own functions
    and those of its axes (an axis function's value is a property other functions may
    read, as in JSBSim, where the force axes run before the moment axes)."""
    out = {f.attrib["name"]: f for f in aero.findall("function") if "name" in f.attrib}
    for axis in aero.findall("axis"):
        for f in axis.findall("function"):
            if "name" in f.attrib:
                out.setdefault(f.attrib["name"], f)
    return out


def _refuse_buoyancy(root: Node) -> None:
    """Gas cells (``<buoyant_forces>``) are not modelled: refused, naming the construct."""
    section = root.find("buoyant_forces")
    if section is not None and section.findall("gas_cell"):
        raise UnsupportedConstructError("<buoyant_forces> with <gas_cell> (buoyancy)",
                                        section.where)


def _external_assumptions(root: Node) -> list[str]:
    """The ``<external_reactions>`` forces, not imported: their magnitude is 0 unless a
    script or an operator sets it (or, for a force with a ``<function>``, that function's
    inputs), recorded by name."""
    section = root.find("external_reactions")
    forces = section.findall("force") if section is not None else []
    return [f"external force {f.attrib.get('name', '?')!r} ({f.where}) not imported: its "
            "magnitude taken as 0"
            + (" (it has a <function>)" if f.find("function") is not None else "")
            for f in forces]


def _aero_section(root: Node, folders: list[Path]) -> Node:
    aero = root.find("aerodynamics")
    if aero is None:
        raise UnsupportedConstructError("an aircraft without <aerodynamics>", root.where)
    if "file" in aero.attrib:
        return parse_xml(resolve_include(aero.attrib["file"], folders, ".xml", aero.where))
    return aero


_FORCE_AXES = {"LIFT": "wind", "DRAG": "wind", "SIDE": None, "AXIAL": "axial_normal",
               "NORMAL": "axial_normal"}
"""Force axis names -> the force axes they imply (SIDE belongs to wind and axial/normal)."""


def _axes(aero: Node) -> tuple[list[AxisFunctions], list[AxisFunctions], str, str]:
    """The force and moment axes with their functions, and the force and moment frames."""
    forces, moments = [], []
    force_frame: str | None = None
    moment_frame = "body"
    for axis in aero.findall("axis"):
        name = axis.attrib.get("name", "")
        frame = axis.attrib.get("frame", "").upper()
        if frame not in ("", "BODY", "STABILITY", "WIND"):
            raise UnsupportedConstructError(f"<axis frame={frame!r}>", axis.where)
        functions = axis.findall("function")
        at_cg = tuple(f for f in functions if f.attrib.get("apply_at_cg") == "true")
        entry = AxisFunctions(name, tuple(f for f in functions if f not in at_cg), at_cg)
        if name in ("ROLL", "PITCH", "YAW"):
            moment_frame = frame.lower() or "body"
            moments.append(entry)
            continue
        if name in ("X", "Y", "Z"):
            kind = frame.lower() or "body"
            if kind == "wind":
                entry = AxisFunctions({"X": "DRAG", "Y": "SIDE", "Z": "LIFT"}[name],
                                      entry.functions, entry.at_cg)
        elif name in _FORCE_AXES:
            kind = _FORCE_AXES[name]
        else:
            raise UnsupportedConstructError(f"<axis name={name!r}>", axis.where)
        if kind is not None:
            if force_frame not in (None, kind):
                raise UnsupportedConstructError("mixed aerodynamic force axes", axis.where,
                                           f"{force_frame} and {kind}")
            force_frame = kind
        forces.append(entry)
    return forces, moments, force_frame or "wind", moment_frame



def _fcs_limits(root: Node, prop: str) -> tuple[float, float] | None:
    """Limits of the FCS output ``prop`` (in the control's unit), or None if not found;
    also through the other unit of an ``FGFCS`` surface (``-rad`` for ``-deg``)."""
    limits = _written_limits(root, prop)
    stem, _, unit = prop.rpartition("-pos-")
    if limits is not None or stem[4:] not in FGFCS_SURFACES or unit not in ("rad", "deg"):
        return limits
    alias = _written_limits(root, f"{stem}-pos-{'deg' if unit == 'rad' else 'rad'}")
    scale = math.pi / 180 if unit == "rad" else 180 / math.pi
    return None if alias is None else (alias[0] * scale, alias[1] * scale)


def _written_limits(root: Node, prop: str) -> tuple[float, float] | None:
    """Limits of the FCS component writing ``prop`` (in its unit), or None if not found."""
    for node in root.iter():
        outputs = [o.text.strip() for o in node.findall("output")]
        if node.attrib.get("name") != prop and prop not in outputs:
            continue
        clip = node.find("clipto")
        if clip is not None and clip.find("min") is not None and clip.find("max") is not None:
            try:
                return clip.find("min").number(), clip.find("max").number()
            except AircraftError:
                return None
        if node.tag == "aerosurface_scale" and node.find("range") is not None:
            gain = node.find("gain").number() if node.find("gain") is not None else 1.0
            rng = node.find("range")
            lo, hi = rng.find("min").number() * gain, rng.find("max").number() * gain
            return min(lo, hi), max(lo, hi)
        if node.tag == "kinematic" and node.find("traverse") is not None:
            pos = [s.find("position").number() for s in node.find("traverse").findall("setting")]
            return (min(pos), max(pos)) if pos else None
    return None


def _controls(root: Node, props: list[str], assumptions: list[str]
              ) -> tuple[list[Control], dict[str, tuple[str, float, bool]]]:
    controls: dict[str, Control] = {}
    mapping: dict[str, tuple[str, float, bool]] = {}
    for prop in props:
        magnitude = prop.startswith("fcs/mag-")
        base = "fcs/" + prop[len("fcs/mag-"):] if magnitude else prop
        name = base[4:].replace("-", "_").replace("[", "_").replace("]", "").replace("/", "_")
        angle = base.endswith("-rad") or base.endswith("-deg")
        unit = "rad" if angle else "-"
        scale = 180.0 / math.pi if base.endswith("-deg") else 1.0
        if name not in controls:
            limits = _fcs_limits(root, base)
            if limits is not None and base.endswith("-deg"):
                limits = (math.radians(limits[0]), math.radians(limits[1]))
            if limits is None or not limits[0] < limits[1]:
                limits = _DEFAULT_LIMITS[unit]
                assumptions.append(f"control {name} ({base}): no clipto/range found in the FCS; "
                                   f"limits assumed [{limits[0]:.6g}, {limits[1]:.6g}] {unit}")
            role = None
            if limits[0] >= 0:
                role = "none"
                assumptions.append(f"control {name} deploys one way ([{limits[0]:.6g}, "
                                   f"{limits[1]:.6g}] {unit}): role 'none', held in trim")
            controls[name] = Control(name=name, unit=unit, min=limits[0], max=limits[1],
                                     description=f"JSBSim {base}", role=role)
        mapping[prop] = (name, scale, magnitude)
    return list(controls.values()), mapping


def _turbine(engine: Node, folders: list[Path], rp: np.ndarray) -> Turbine | str:
    """The turbine of an ``<engine>`` element, or why it is not imported."""
    name = engine.attrib.get("file", "")
    spec = parse_xml(resolve_include(name, folders, ".xml", engine.where))
    thruster = engine.find("thruster")
    if spec.tag != "turbine_engine":
        return f"engine {name} ({engine.where}) is a <{spec.tag}>"
    augmentation = _augmentation(spec)
    if isinstance(augmentation, str):
        return f"engine {name} ({engine.where}) {augmentation}"
    if thruster is None or thruster.attrib.get("file") != "direct":
        kind = thruster.attrib.get("file") if thruster is not None else "none"
        return f"engine {name} ({engine.where}) has the thruster {kind!r}, not 'direct'"
    tables = {f.attrib.get("name"): f for f in spec.findall("function")}
    if "IdleThrust" not in tables or "MilThrust" not in tables:
        return f"engine {name} ({spec.where}) lacks IdleThrust/MilThrust functions"
    orient = thruster.find("orient")
    angles = {k: _quantity(orient.find(k) if orient is not None else None, "angle",
                           thruster.where, 0.0) if orient is not None and orient.find(k)
              is not None else 0.0 for k in ("pitch", "yaw")}
    mil = spec.find("milthrust")
    bleed = spec.find("bleed")
    spools = {k: spec.find(k).number() if spec.find(k) is not None else d for k, d in (
        ("idlen1", 30.0), ("maxn1", 100.0), ("idlen2", 60.0), ("maxn2", 100.0))}
    return Turbine(name=name, mil_thrust=mil.number() if mil is not None else 0.0,
                   bleed=bleed.number() if bleed is not None else 0.0,
                   idle=tables["IdleThrust"], military=tables["MilThrust"],
                   position=tuple(_to_body(_location(thruster.find("location"), thruster.where)
                                           - rp)),
                   direction=thruster_direction(angles["pitch"], angles["yaw"]),
                   augmentation=augmentation, n1=(spools["idlen1"], spools["maxn1"]),
                   n2=(spools["idlen2"], spools["maxn2"]))


def _augmentation(spec: Node) -> Augmentation | str | None:
    """The afterburner of a ``<turbine_engine>``, None without one, or why it is refused."""
    if spec.find("augmented") is None or spec.find("augmented").number() == 0:
        return None
    method = int(spec.find("augmethod").number()) if spec.find("augmethod") is not None else 0
    tables = {f.attrib.get("name"): f for f in spec.findall("function")}
    if method not in (0, 1, 2) or "AugThrust" not in tables:
        return f"has an afterburner (augmethod {method}) without an AugThrust function"
    values = {k: spec.find(k).number() if spec.find(k) is not None else d
              for k, d in (("maxthrust", 10000.0), ("idlen2", 60.0), ("maxn2", 100.0))}
    return Augmentation(method=method, max_thrust=values["maxthrust"],
                        lookup=tables["AugThrust"], idle_n2=values["idlen2"],
                        max_n2=values["maxn2"])


def _pistons(root: Node, engines: list[Node], folders: list[Path], rp: np.ndarray
             ) -> PistonPropulsion | str | None:
    """Piston (or turboprop) propulsion if every engine is one with a propeller, why not
    if one of them is unsupported, None if they are not all such engines."""
    found, positions = [], []
    for engine in engines:
        spec = parse_xml(resolve_include(engine.attrib.get("file", ""), folders, ".xml",
                                         engine.where))
        thruster = engine.find("thruster")
        if spec.tag not in ("piston_engine", "turboprop_engine", *ELECTRIC_ENGINES) or (
                thruster is None):
            return None
        prop = parse_xml(resolve_include(thruster.attrib.get("file", ""), folders, ".xml",
                                         thruster.where))
        if prop.tag != "propeller":
            return f"engine {spec.attrib.get('file')} ({engine.where}) drives a <{prop.tag}>"
        found.append((spec, prop, thruster))
        positions.append(tuple(_to_body(_location(thruster.find("location"), thruster.where)
                                        - rp)))
    try:
        return build_piston_propulsion(found, positions, THROTTLE,
                                       mixture_function(root)) if found else None
    except UnsupportedConstructError as exc:
        return f"{exc.construct} ({exc.where})"


def _propulsion(root: Node, folders: list[Path], rp: np.ndarray, geometry: Geometry,
                assumptions: list[str]) -> TurbinePropulsion | PistonPropulsion | None:
    """Turbine or piston propulsion if every engine is supported, else None (recorded)."""
    section = root.find("propulsion")
    engines = section.findall("engine") if section is not None else []
    pistons = _pistons(root, engines, folders, rp)
    if isinstance(pistons, PistonPropulsion):
        mixture = ("1" if pistons.mixture is None else
                   f"from the automatic mixture control ({pistons.mixture.where})")
        assumptions.append(PISTON_ASSUMPTION.format(n=len(pistons.engines), throttle=THROTTLE,
                                                    mixture=mixture))
        if any(isinstance(e.engine, TurbopropEngine) for e in pistons.engines):
            assumptions.append(TURBOPROP_ASSUMPTION)
        if any(isinstance(e.engine, ElectricEngine | BrushlessMotor) for e in pistons.engines):
            assumptions.append(ELECTRIC_ASSUMPTION)
        if pistons.governed:
            assumptions.append(GOVERNOR_ASSUMPTION)
        return pistons
    turbines = [_turbine(e, folders, rp) for e in engines]
    problems = [pistons] if isinstance(pistons, str) else [t for t in turbines
                                                            if isinstance(t, str)]
    if not engines or problems:
        assumptions.append("propulsion not imported: no thrust ("
                           + ("; ".join(problems) if problems else "no engines") + ")")
        return None
    assumptions.append(f"{len(turbines)} turbine(s) at steady state (FGTurbine::Trim, no "
                       f"spool lag) on one control {THROTTLE!r} = every fcs/throttle-pos-norm; "
                       "density altitude = geometric altitude (standard day)")
    methods = sorted({t.augmentation.method for t in turbines if t.augmentation is not None})
    assumptions.extend(_AFTERBURNER[m] for m in methods)
    return TurbinePropulsion(tuple(turbines), geometry.b / FT, geometry.cbar / FT)


def _refuse_reversers(chain: FlightControl) -> None:
    """Refuse a thrust-reverser angle written by the flight-control chain (symfd's
    turbines hold it at 0, :mod:`symfd.jsbsim.propulsion`)."""
    written = reverser_writers(chain.writers)
    if written:
        writer = chain.components[chain.writers[written[0]][0]]
        raise UnsupportedConstructError(f"property {written[0]!r} written by the flight "
                                        "control (thrust reverser)", writer.where)


_AFTERBURNER = {
    0: "afterburner (augmethod 0, lit by the property propulsion/engine[i]/augmentation) "
       "held off: dry thrust only",
    1: "afterburner (augmethod 1) lit above throttle 0.99 as in FGTurbine::Trim: the thrust "
       "jumps there from military to AugThrust (no thrust in between)",
    2: "afterburner (augmethod 2): throttle 1 + c, c in [0, 1], blends military thrust "
       "towards AugThrust by c (FGTurbine::Trim); the throttle control ranges to 2",
}
"""The recorded assumption of each afterburner method."""


def _referenced(aero: Node, definitions: Mapping[str, Node]) -> list[tuple[str, Node]]:
    """Every property the axes read, directly or through the named functions they read."""
    seen: dict[str, Node] = {}
    stack = [p for axis in aero.findall("axis") for p in properties_read(axis)]
    while stack:
        name, node = stack.pop()
        if name in seen:
            continue
        seen[name] = node
        if name in definitions:
            stack.extend(properties_read(definitions[name]))
    return list(seen.items())


REFERENCE_ALTITUDE = 1000.0
"""Altitude of an imported aircraft's reference condition [m] (JSBSim files have none)."""
REFERENCE_LIFT_COEFFICIENT = 0.5
"""Lift coefficient whose speed at :data:`REFERENCE_ALTITUDE` is the reference airspeed."""


def _reference_condition(mass: float, geometry: Geometry) -> dict[str, float]:
    """Altitude [m] and the airspeed [m/s] of C_L = 0.5 in level flight there (US 1976)."""
    from symfd.atmosphere import StandardAtmosphere1976

    rho = float(StandardAtmosphere1976().properties(REFERENCE_ALTITUDE).density)
    speed = math.sqrt(2 * mass * 9.80665 / (rho * geometry.S * REFERENCE_LIFT_COEFFICIENT))
    return {"altitude": REFERENCE_ALTITUDE, "airspeed": speed}


def _symbolic_input(controls: list[Control], settings: list[Setting],
                    states: tuple[str, ...] = ()) -> AeroInput:
    sym = ca.SX.sym
    return AeroInput(airspeed=sym("V"), alpha=sym("alpha"), beta=sym("beta"), p=sym("p"),
                     q=sym("q"), r=sym("r"), mach=sym("mach"), density=sym("rho"),
                     speed_of_sound=sym("a"), qbar=sym("qbar"), altitude=sym("h"),
                     controls={c.name: sym(c.name) for c in controls},
                     settings={s.name: sym(s.name) for s in settings}, cg=sym("cg", 3),
                     attitude=(sym("phi"), sym("theta"), sym("psi")),
                     states={n: sym(n) for n in states})


def _dry_run(model: JSBSimAero, controls: list[Control], settings: list[Setting],
             states: tuple[str, ...] = ()) -> None:
    """Evaluate the model once on symbols, so that an unsupported construct is reported by
    name here (and not inside the role inference of the aircraft)."""
    model.evaluate(_symbolic_input(controls, settings, states))


def _command_control(prop: str, assumptions: list[str]) -> Control:
    """The control of a pilot-command property, limited as the command is normalized."""
    lo, hi, role = COMMANDS.get(prop, (0.0, 1.0, "thrust"))
    name = command_name(prop)
    if prop == "fcs/pitch-trim-cmd-norm":
        assumptions.append(f"control {name} ({prop}): role 'none', held in trim (at 0 unless "
                           "set); symfd trims the pitch axis with the elevator command, JSBSim's "
                           "do_trim with this one (FGTrim: qdot by pitch trim), the same trim "
                           "where the chain adds the two")
    elif role == "none":
        assumptions.append(f"control {name} ({prop}): role 'none', held in trim (at 0 unless "
                           "set), as in JSBSim's do_trim")
    return Control(name=name, unit="-", min=lo, max=hi, role=role,
                   description=f"JSBSim {prop}" + (" of every engine" if name == "throttle"
                                                   else ""))


def _engine_controls(propulsion: Any) -> list[Control]:
    """The controls of the engine inputs the flight-control chain does not write: the
    :data:`THROTTLE` of every engine (to 2 with an afterburner blended by throttle), the
    governor control of constant-speed propellers."""
    if propulsion is None:
        return []
    written = (propulsion.inputs.wiring if propulsion.inputs is not None
               else [{} for _ in propulsion.engines])
    out = []
    if any("throttle" not in w for w in written):
        out.append(Control(name=THROTTLE, unit="-", min=0.0, max=getattr(
            propulsion, "throttle_max", 1.0), role="thrust",
            description="JSBSim fcs/throttle-pos-norm of every engine"))
    if any(getattr(e, "pitch_state", None) is not None and "advance" not in w
           for e, w in zip(propulsion.engines, written, strict=True)):
        out.append(governor_control())
    return out


def _record_wiring(wiring: tuple[dict[str, str], ...], propulsion: Any,
                   assumptions: list[str]) -> None:
    """Record the engine inputs the chain writes; a governor setting written for every
    constant-speed propeller replaces the governor control's assumption."""
    text = wiring_assumption(wiring)
    if text is None:
        return
    assumptions.append(text)
    governed = [w for e, w in zip(propulsion.engines, wiring, strict=True)
                if getattr(e, "pitch_state", None) is not None]
    if governed and all("advance" in w for w in governed):
        assumptions[assumptions.index(GOVERNOR_ASSUMPTION)] = CHAIN_GOVERNOR_ASSUMPTION


def _engine_reads(propulsion: Any, inp: AeroInput, record: Trace) -> None:
    """Evaluate the chain-written engine inputs at ``inp``, recording what they read."""
    if propulsion is not None and propulsion.inputs is not None:
        air = propulsion.air(inp)
        propulsion.inputs(inp, air, record)
        propulsion.inputs.engine_properties(inp, air, record)


def _chain_inputs(chain: FlightControl, referenced: list[str], settings: list[Setting],
                  setting_props: dict[str, str], build: Any, assumptions: list[str],
                  propulsion: Any = None
                  ) -> tuple[list[Control], dict[str, tuple[str, float, bool]]]:
    """The commands the aerodynamics and the engines depend on through the chain, as
    controls (and the configuration commands as settings, added to ``settings``); the
    chain's approximations are appended to ``assumptions``."""
    commands = command_properties(chain, referenced)
    for prop in commands:
        if command_name(prop) in ("gear_cmd_norm",):
            settings.append(Setting(command_name(prop), 0.0, f"JSBSim {prop}"))
            setting_props[prop] = command_name(prop)
    candidates = {command_name(p): _command_control(p, []) for p in commands
                  if p not in setting_props}
    props = {p: (command_name(p), 1.0, False) for p in commands if p not in setting_props}
    record = Trace()
    model = build(props)
    inp = _symbolic_input([*_engine_controls(propulsion), *candidates.values()], settings,
                          tuple(v.name for v in getattr(propulsion, "state_variables", ())))
    model.native(inp, record=record)
    _engine_reads(propulsion, inp, record)
    used = {command_name(p) for p in (record.reads | set(referenced)) if p in props}
    controls: dict[str, Control] = {}
    for prop in commands:
        name = command_name(prop)
        if prop in props and name in used and name not in controls:
            controls[name] = _command_control(prop, assumptions)
    assumptions.extend(sorted(record.assumptions))
    return list(controls.values()), {p: v for p, v in props.items() if v[0] in used}


def import_jsbsim(name_or_path: str | os.PathLike[str], fcs: bool = True) -> JSBSimImport:
    """Import a JSBSim aircraft (``jsbsim:NAME`` or the path of its XML file).

    ``fcs=True`` (default) imports the flight-control chain (:mod:`symfd.jsbsim.fcs`):
    the pilot commands are the controls; ``fcs=False`` makes the surface positions the
    aerodynamics read the controls (for designing one's own control laws).

    Raises
    ------
    AircraftError
        A malformed or refused file, missing sections; :class:`UnsupportedConstructError`
        (a subclass) for a construct symfd cannot represent, naming it, the file and
        the line.
    """
    path, folders = jsbsim_path(name_or_path)
    root = parse_xml(path)
    if root.tag != "fdm_config":
        old = " (the pre-2.0 JSBSim format, which JSBSim itself no longer reads)" if (
            root.tag == "FDM_CONFIG") else ""
        raise AircraftError(f"{root.where}: expected a JSBSim <fdm_config> aircraft file, "
                            f"got <{root.tag}>{old}")
    assumptions = [
        "flight control system imported at steady state: the pilot commands are the "
        "controls (symfd.jsbsim.fcs)" if fcs else
        "flight control system not imported: the surface positions the aerodynamics read "
        "are the controls (no actuator lag, bias or feedback such as a yaw damper)",
        "aero/alphadot-rad_sec = aero/betadot-rad_sec = 0 (steady flight)",
        "aero/h_b-mac-ft = aero/h_b-cg-ft = altitude / span (flat terrain at sea level; "
        "reference point height neglected)",
        "body rates relative to the air = to the Earth = to inertial space (no wind)",
    ]
    _include_sections(root, folders)
    _refuse_buoyancy(root)
    assumptions.extend(_external_assumptions(root))
    geometry, metric_props, rp = _metrics(root)
    mass, cg, inertia = mass_balance(root, root.find("propulsion"))
    triangle = _inertia_assumption(inertia, root.find("mass_balance").where)
    if triangle is not None:
        assumptions.append(triangle)
    aero = _aero_section(root, folders)
    definitions = _definitions(aero)
    declared = _declared_constants(root)
    chain = None
    if fcs:
        channels, chain_declared, functions = flight_control_channels(
            root, _system_folders(path, folders))
        chain = FlightControl(channels)
        definitions = {**functions, **definitions}
        declared = chain_constants(chain, {**chain_declared, **declared})
        held = held_mixture_commands(chain)
        declared.update(held)
        assumptions.extend(f"{p} (pilot's mixture command, written by no component) = 1, "
                           "full rich" for p in held)
    constants = {**declared, **metric_props, WEIGHT: mass / LB}
    referenced = _referenced(aero, definitions)
    if WEIGHT in {p for p, _ in referenced}:
        assumptions.append(f"{WEIGHT} = {mass / LB:.8g}, the imported weight, held constant "
                           "(no fuel burn)")
    assumptions.extend(f"{p} = {declared[p]!r}, its declared value, held constant"
                       for p in sorted({p for p, _ in referenced}) if p in declared
                       and not p.startswith("fcs/"))
    settings, setting_props = [], {}
    for prop, _ in referenced:
        if prop in _SETTING_PROPERTIES and not (chain is not None and chain.provides(prop)):
            settings.append(Setting(_SETTING_PROPERTIES[prop], 0.0, f"JSBSim {prop}"))
            setting_props[prop] = _SETTING_PROPERTIES[prop]
            assumptions.append(f"{prop} is the setting {_SETTING_PROPERTIES[prop]}, default 0"
                               + (" (stall hysteresis memory not modelled)"
                                  if "hyst" in prop else ""))
    forces, moments, force_axes, moment_axes = _axes(aero)
    propulsion = _propulsion(root, folders, rp, geometry, assumptions)
    if isinstance(propulsion, TurbinePropulsion) and chain is not None:
        _refuse_reversers(chain)
    if propulsion is None:
        read = sorted({p for p, _ in referenced} & set(PROPULSION_LOADS))
        constants.update(dict.fromkeys(read, 0.0))
        assumptions.extend(f"{p} = 0, as the propulsion is not imported" for p in read)
    if chain is not None and propulsion is not None:
        _record_wiring(engine_wiring(chain, len(propulsion.engines)), propulsion, assumptions)

    reads_engines = reads_engine_properties((*forces, *moments), definitions.values(), chain)

    def build(control_props: Mapping[str, tuple[str, float, bool]]) -> JSBSimAero:
        model = JSBSimAero(tuple(forces), tuple(moments), force_axes, moment_axes, definitions,
                           constants, control_props, setting_props, geometry.b / FT,
                           geometry.cbar / FT, geometry.S / FT**2, tuple(_to_body(cg - rp)),
                           tuple(assumptions), chain, engines=propulsion if isinstance(
                               propulsion, PistonPropulsion) or reads_engines else None)
        connect(model, propulsion)
        return model

    if chain is None:
        fcs_props = sorted({p for p, _ in referenced if p.startswith("fcs/")})
        throttles = [p for p in fcs_props
                     if propulsion is not None and _THROTTLE_POSITION.fullmatch(p)]
        controls, control_props = _controls(root, [p for p in fcs_props if p not in throttles],
                                            assumptions)
        control_props.update({p: (THROTTLE, 1.0, False) for p in throttles})
    else:
        controls, control_props = _chain_inputs(chain, [p for p, _ in referenced], settings,
                                                setting_props, build, assumptions, propulsion)
    reference = _reference_condition(mass, geometry)
    assumptions.append(f"reference condition (report, generated C): {REFERENCE_ALTITUDE:g} m "
                       f"and {reference['airspeed']:.6g} m/s, the speed of C_L = "
                       f"{REFERENCE_LIFT_COEFFICIENT:g} there")
    model = build(control_props)
    controls.extend(c for c in _engine_controls(propulsion)
                    if c.name not in {c.name for c in controls})
    _dry_run(model, controls, settings, tuple(v.name for v in getattr(
        propulsion, "state_variables", ())))
    name = root.attrib.get("name", path.stem)
    aircraft = Aircraft(name=name, mass=mass, inertia=inertia, geometry=geometry,
                        controls=controls, settings=settings, aero=model, propulsion=propulsion,
                        source=str(path), description=f"imported from JSBSim {path.name}",
                        reference_condition=reference, triangle_inequality=triangle is None)
    return JSBSimImport(aircraft, tuple(assumptions), path)
