"""An imported JSBSim aircraft as a symfd aircraft file (TOML), and the reader of its kinds.

``symfd import-jsbsim NAME --out FILE.toml`` writes the aircraft with
``[aero] kind = "jsbsim"`` and, for turbine aircraft, ``[propulsion] kind =
"jsbsim_turbines"`` (afterburners as ``augmentation`` tables), for piston-propeller
and turboprop aircraft ``[propulsion] kind = "jsbsim_pistons"`` (each engine's
``<piston_engine>`` or ``<turboprop_engine>``, ``<propeller>`` and ``<thruster>``
elements as data). The JSBSim function trees are kept as data, each element an array
``[tag, {attributes}, "text", children...]`` (the attribute table and the text only
when present), e.g. ``["product", ["property", "aero/qbar-area"], ["value", "0.25"]]``,
so the file can be read, edited and versioned and still means exactly what the XML
meant; ``[aero] fcs``, when the flight-control chain was imported, holds its channels
in execution order the same way. The recorded assumptions are in ``[aero] assumptions``
and in the file's header comment.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from symfd.aircraft import Aircraft
from symfd.jsbsim.aero import AxisFunctions, JSBSimAero
from symfd.jsbsim.engine_inputs import connect
from symfd.jsbsim.fcs import FlightControl
from symfd.jsbsim.piston import PistonPropulsion, build_piston_propulsion
from symfd.jsbsim.propulsion import (
    Augmentation,
    Turbine,
    TurbinePropulsion,
    reads_engine_properties,
)
from symfd.jsbsim.xmlsafe import Node

__all__ = ["aircraft_toml", "read_jsbsim_aero", "read_jsbsim_pistons", "read_jsbsim_turbines",
           "tree_data"]

Fail = Any
"""``fail(field, message)``: raises a one-line AircraftError naming the field."""


def tree_data(node: Node) -> list[Any]:
    """A function tree as nested arrays ``[tag, {attributes}, "text", children...]``."""
    out: list[Any] = [node.tag]
    if node.attrib:
        out.append(dict(node.attrib))
    text = node.text.strip()
    if text and not node.children:
        out.append(node.text if "\n" in text else text)
    out.extend(tree_data(c) for c in node.children)
    return out


def data_tree(data: Any, field: str, fail: Fail, source: str) -> Node:
    """The :class:`Node` of nested arrays written by :func:`tree_data`."""
    if not (isinstance(data, list) and data and isinstance(data[0], str)):
        fail(field, f"expected a function element [tag, ...], got {data!r:.80}")
    node = Node(data[0], {}, f"{source} ({field})", 0)
    for k, item in enumerate(data[1:], start=1):
        if isinstance(item, Mapping) and k == 1:
            node.attrib = {str(a): str(v) for a, v in item.items()}
        elif isinstance(item, str) and not node.children:
            node.text = item
        elif isinstance(item, list):
            node.children.append(data_tree(item, f"{field}[{k}]", fail, source))
        else:
            fail(f"{field}[{k}]", f"expected an attribute table, a text or an element, "
                                  f"got {item!r:.80}")
    return node


# --- writing -----------------------------------------------------------------------------------


def _value(v: Any, indent: str = "") -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (int, float, np.floating)):
        if not math.isfinite(float(v)):
            raise ValueError(f"expected a finite number, got {v!r}")
        return repr(float(v))
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, Mapping):
        return "{ " + ", ".join(f"{json.dumps(str(k))} = {_value(x)}" for k, x in v.items()) + " }"
    inner = indent + "  "
    items = [_value(x, inner) for x in v]
    if sum(len(i) for i in items) < 80 and not any("\n" in i for i in items):
        return "[" + ", ".join(items) + "]"
    return "[\n" + "".join(f"{inner}{i},\n" for i in items) + indent + "]"


def _table(name: str, values: Mapping[str, Any], array: bool = False) -> str:
    head = f"[[{name}]]" if array else f"[{name}]"
    return head + "\n" + "".join(f"{json.dumps(k)} = {_value(v)}\n" for k, v in values.items())


def _q(x: Any, unit: str) -> str:
    """``"<number> <unit>"`` with the number's shortest exact repr."""
    return f"{float(x) + 0.0!r} {unit}"


def _mass(a: Aircraft) -> dict[str, Any]:
    i = a.inertia
    return {"mass": _q(a.mass, "kg"), "Ixx": _q(i[0, 0], "kg*m^2"), "Iyy": _q(i[1, 1], "kg*m^2"),
            "Izz": _q(i[2, 2], "kg*m^2"), "Ixz": _q(-i[0, 2], "kg*m^2"),
            "Ixy": _q(-i[0, 1], "kg*m^2"), "Iyz": _q(-i[1, 2], "kg*m^2"),
            **({} if a.triangle_inequality else {"triangle_inequality": False})}


def _aero(model: JSBSimAero, assumptions: Sequence[str]) -> dict[str, Any]:
    chain = {} if model.fcs is None else {"fcs": [tree_data(c) for c in model.fcs.channels]}
    return {
        "kind": "jsbsim", "force_axes": model.force_axes, "moment_axes": model.moment_axes,
        "cg": [_q(c, "m") for c in model.cg], "assumptions": list(assumptions),
        "constants": dict(model.constants),
        "control_properties": {p: [c, s, m] for p, (c, s, m) in model.control_properties.items()},
        "setting_properties": dict(model.setting_properties),
        "definitions": {k: tree_data(v) for k, v in model.definitions.items()},
        **chain,
    }


def _pistons(propulsion: PistonPropulsion) -> list[str]:
    head: dict[str, Any] = {"kind": "jsbsim_pistons", "throttle": propulsion.throttle}
    if propulsion.mixture is not None:
        head["mixture"] = tree_data(propulsion.mixture)
    parts = [_table("propulsion", head)]
    for e, (spec, prop, thruster) in zip(propulsion.engines, propulsion.sources, strict=True):
        parts.append(_table("propulsion.engines", {
            "engine": tree_data(spec), "propeller": tree_data(prop),
            "thruster": tree_data(thruster), "position": [_q(x, "m") for x in e.position]},
            True))
    return parts


def aircraft_toml(aircraft: Aircraft, assumptions: Sequence[str], source: Path) -> str:
    """The text of the symfd aircraft file of an imported JSBSim aircraft."""
    model = aircraft.aero
    parts = ["# symfd aircraft imported from JSBSim " + source.name + "\n"
             + "".join(f"# assumption: {a}\n" for a in assumptions)
             + ("" if aircraft.controls else "controls = []\n"),
             _table("aircraft", {"name": aircraft.name, "description": aircraft.description}),
             _table("mass", _mass(aircraft)),
             _table("geometry", {"S": _q(aircraft.geometry.S, "m^2"),
                                 "b": _q(aircraft.geometry.b, "m"),
                                 "cbar": _q(aircraft.geometry.cbar, "m")})]
    for c in aircraft.controls:
        limits = [_q(c.min, "rad"), _q(c.max, "rad")] if c.unit == "rad" else [c.min, c.max]
        parts.append(_table("controls", {"name": c.name, "unit": c.unit, "limits": limits,
                                         "role": c.role, "description": c.description}, True))
    for s in aircraft.settings:
        parts.append(_table("settings", {"name": s.name, "default": s.default,
                                         "description": s.description}, True))
    if aircraft.reference_condition:
        ref = aircraft.reference_condition
        parts.append(_table("trim", {"reference_altitude": _q(ref["altitude"], "m"),
                                     "reference_airspeed": _q(ref["airspeed"], "m/s")}))
    if isinstance(aircraft.propulsion, TurbinePropulsion):
        parts.append(_table("propulsion", {"kind": "jsbsim_turbines",
                                           "throttle": aircraft.propulsion.throttle}))
        for e in aircraft.propulsion.engines:
            parts.append(_table("propulsion.engines", {
                "name": e.name, "mil_thrust_lbf": e.mil_thrust, "bleed": e.bleed,
                "n1": list(e.n1), "n2": list(e.n2),
                "position": [_q(x, "m") for x in e.position],
                "direction": [float(d) for d in e.direction],
                "idle": tree_data(e.idle), "military": tree_data(e.military),
                **({} if e.augmentation is None else {"augmentation": {
                    "method": e.augmentation.method,
                    "max_thrust_lbf": e.augmentation.max_thrust,
                    "idle_n2": e.augmentation.idle_n2, "max_n2": e.augmentation.max_n2,
                    "lookup": tree_data(e.augmentation.lookup)}})}, True))
    if isinstance(aircraft.propulsion, PistonPropulsion):
        parts.extend(_pistons(aircraft.propulsion))
    parts.append(_table("aero", _aero(model, assumptions)))
    for axis in (*model.forces, *model.moments):
        parts.append(_table("aero.axes", {"name": axis.name,
                                          "functions": [tree_data(f) for f in axis.functions],
                                          "at_cg": [tree_data(f) for f in axis.at_cg]}, True))
    return "\n".join(parts)


# --- reading -----------------------------------------------------------------------------------


def _keys(t: Any, field: str, fail: Fail, required: Sequence[str],
          optional: Sequence[str] = ()) -> Mapping[str, Any]:
    if not isinstance(t, Mapping):
        fail(field, f"expected a table, got {t!r:.80}")
    unknown = [k for k in t if k not in (*required, *optional)]
    missing = [k for k in required if k not in t]
    if unknown or missing:
        fail(field, f"expected keys {list(required)} (optional {list(optional)}), got unknown "
                    f"{unknown} and missing {missing}")
    return t


def _lengths(values: Any, field: str, fail: Fail) -> tuple[float, float, float]:
    from symfd.aircraft.units import parse_quantity

    if not isinstance(values, list) or len(values) != 3:
        fail(field, f"expected 3 lengths, got {values!r:.80}")
    return tuple(parse_quantity(v, "length", field=field) for v in values)


def read_jsbsim_aero(t: Mapping[str, Any], fail: Fail, geometry: Any, names: Sequence[str],
                     source: str, propulsion: Any = None) -> JSBSimAero:
    """The ``[aero] kind = "jsbsim"`` table of an aircraft file (see :func:`aircraft_toml`);
    the functions read the engine properties of ``propulsion`` (pistons or turbines)."""
    from symfd.jsbsim.aero import FT

    keys = ("kind", "force_axes", "moment_axes", "cg", "constants", "control_properties",
            "setting_properties", "definitions", "axes")
    _keys(t, "aero", fail, keys, ("assumptions", "fcs"))
    if t["force_axes"] not in ("wind", "stability", "body", "axial_normal"):
        fail("aero.force_axes", f"expected wind, stability, body or axial_normal, got "
                                f"{t['force_axes']!r}")
    if t["moment_axes"] not in ("body", "stability", "wind"):
        fail("aero.moment_axes", f"expected body, stability or wind, got {t['moment_axes']!r}")
    forces, moments = [], []
    for i, axis in enumerate(t["axes"]):
        field = f"aero.axes[{i}]"
        _keys(axis, field, fail, ("name", "functions", "at_cg"))
        entry = AxisFunctions(str(axis["name"]), tuple(
            data_tree(f, f"{field}.functions[{k}]", fail, source)
            for k, f in enumerate(axis["functions"])), tuple(
            data_tree(f, f"{field}.at_cg[{k}]", fail, source) for k, f in enumerate(axis["at_cg"])))
        (moments if entry.name in ("ROLL", "PITCH", "YAW") else forces).append(entry)
    controls = {}
    for prop, item in t["control_properties"].items():
        if not (isinstance(item, list) and len(item) == 3):
            fail(f"aero.control_properties.{prop}", f"expected [control, scale, magnitude], "
                                                    f"got {item!r:.80}")
        if item[0] not in names:
            fail(f"aero.control_properties.{prop}", f"expected a declared control or setting "
                                                    f"among {list(names)}, got {item[0]!r}")
        controls[prop] = (str(item[0]), float(item[1]), bool(item[2]))
    bad = [v for v in t["setting_properties"].values() if v not in names]
    if bad:
        fail("aero.setting_properties", f"expected declared settings among {list(names)}, "
                                        f"got {bad}")
    definitions = {k: data_tree(v, f"aero.definitions.{k}", fail, source)
                   for k, v in t["definitions"].items()}
    chain = None if "fcs" not in t else FlightControl(
        data_tree(c, f"aero.fcs[{k}]", fail, source) for k, c in enumerate(t["fcs"]))
    turbines = isinstance(propulsion, TurbinePropulsion) and reads_engine_properties(
        (*forces, *moments), definitions.values(), chain)
    model = JSBSimAero(
        tuple(forces), tuple(moments), t["force_axes"], t["moment_axes"], definitions,
        {k: float(v) for k, v in t["constants"].items()}, controls,
        {k: str(v) for k, v in t["setting_properties"].items()}, geometry.b / FT,
        geometry.cbar / FT, geometry.S / FT**2, _lengths(t["cg"], "aero.cg", fail),
        tuple(str(a) for a in t.get("assumptions", ())), chain,
        engines=propulsion if isinstance(propulsion, PistonPropulsion) or turbines else None)
    if isinstance(propulsion, PistonPropulsion | TurbinePropulsion):
        connect(model, propulsion)
    return model


def _augmentation(t: Any, field: str, fail: Fail, source: str) -> Augmentation | None:
    if t is None:
        return None
    _keys(t, field, fail, ("method", "max_thrust_lbf", "idle_n2", "max_n2", "lookup"))
    if t["method"] not in (0, 1, 2):
        fail(f"{field}.method", f"expected 0, 1 or 2, got {t['method']!r}")
    return Augmentation(int(t["method"]), float(t["max_thrust_lbf"]),
                        data_tree(t["lookup"], f"{field}.lookup", fail, source),
                        float(t["idle_n2"]), float(t["max_n2"]))


def read_jsbsim_turbines(t: Mapping[str, Any], fail: Fail, geometry: Any, source: str
                         ) -> TurbinePropulsion:
    """The ``[propulsion] kind = "jsbsim_turbines"`` table of an aircraft file."""
    from symfd.jsbsim.aero import FT

    _keys(t, "propulsion", fail, ("kind", "throttle", "engines"))
    engines = []
    for i, e in enumerate(t["engines"]):
        field = f"propulsion.engines[{i}]"
        _keys(e, field, fail, ("name", "mil_thrust_lbf", "bleed", "position", "direction",
                               "idle", "military"), ("augmentation", "n1", "n2"))
        direction = tuple(float(d) for d in e["direction"])
        spools = {k: _spool_range(e.get(k, default), f"{field}.{k}", fail)
                  for k, default in (("n1", [30.0, 100.0]), ("n2", [60.0, 100.0]))}
        engines.append(Turbine(str(e["name"]), float(e["mil_thrust_lbf"]), float(e["bleed"]),
                               data_tree(e["idle"], f"{field}.idle", fail, source),
                               data_tree(e["military"], f"{field}.military", fail, source),
                               _lengths(e["position"], f"{field}.position", fail), direction,
                               _augmentation(e.get("augmentation"), f"{field}.augmentation",
                                             fail, source), spools["n1"], spools["n2"]))
    if t["throttle"] != "throttle":
        fail("propulsion.throttle", f"expected 'throttle', got {t['throttle']!r}")
    return TurbinePropulsion(tuple(engines), geometry.b / FT, geometry.cbar / FT)


def _spool_range(value: Any, field: str, fail: Fail) -> tuple[float, float]:
    """An engine's ``[idle, max]`` spool speeds [%]."""
    if not (isinstance(value, list) and len(value) == 2 and all(
            isinstance(v, int | float) and not isinstance(v, bool) for v in value)):
        fail(field, f"expected [idle, max] percentages, got {value!r:.80}")
    return float(value[0]), float(value[1])


def read_jsbsim_pistons(t: Mapping[str, Any], fail: Fail, source: str) -> PistonPropulsion:
    """The ``[propulsion] kind = "jsbsim_pistons"`` table of an aircraft file: each engine's
    ``<piston_engine>`` (or ``<turboprop_engine>``), ``<propeller>`` and ``<thruster>``
    elements as data."""
    _keys(t, "propulsion", fail, ("kind", "throttle", "engines"), ("mixture",))
    if t["throttle"] != "throttle":
        fail("propulsion.throttle", f"expected 'throttle', got {t['throttle']!r}")
    nodes, positions = [], []
    for i, e in enumerate(t["engines"]):
        field = f"propulsion.engines[{i}]"
        _keys(e, field, fail, ("engine", "propeller", "thruster", "position"))
        nodes.append(tuple(data_tree(e[k], f"{field}.{k}", fail, source)
                           for k in ("engine", "propeller", "thruster")))
        positions.append(_lengths(e["position"], f"{field}.position", fail))
    mixture = (data_tree(t["mixture"], "propulsion.mixture", fail, source)
               if "mixture" in t else None)
    return build_piston_propulsion(nodes, positions, "throttle", mixture)
