"""A JSBSim aircraft's flight-control chain at steady state: expressions of the pilot commands.

JSBSim runs the ``<channel>`` components of every ``<system>`` (in file order), then of
the ``<autopilot>``, then of the ``<flight_control>``, once per frame. Each component
writes its value to ``fcs/<name>`` (the name lowercased, white space to ``-``, as
``FGPropertyManager::mkPropertyName``; a name with a ``/`` is the property itself) and
to its ``<output>`` properties. :class:`FlightControl` evaluates that chain lazily: a
property the aerodynamics read is the value of its last writer; a component reads each
property as written by the latest writer before it in the frame, else by the last
writer of the frame (the previous frame: equal at a steady state). The result is a
float, a numpy value or a CasADi expression of the commands and the air data, exactly
as :mod:`symfd.jsbsim.functions` evaluates function trees.

The steady state of each component is the one JSBSim computes with its trim flag set
(``FGActuator`` and ``FGKinemat`` pass their input through in trim):

- ``summer`` (inputs + ``bias``), ``pure_gain``, ``scheduled_gain`` (gain times a
  table), ``aerosurface_scale`` (``domain`` -> ``range``, ``zero_centered``, times
  ``gain``), ``deadband`` (``width``, ``gain``), ``fcs_function`` (times the input if
  there is one), ``switch`` (first passing ``test``, else ``default``; ``AND``/``OR``
  logic, nested tests; a test on constants selects its branch at import, a test on
  the state is a CasADi ``if_else``): exactly;
- ``kinematic``: the input times the last position (unless ``noscale``), held within the
  positions (the traverse time is not a steady-state property);
- ``actuator``: input, ``deadband_width``, ``bias``; lag, rate limit, hysteresis and delay
  are the identity at a steady state (as in JSBSim's trim);
- ``lag_filter`` (gain 1), ``lead_lag_filter`` (``c2/c4``), ``second_order_filter``
  (``c3/c6``): their steady gains; ``washout_filter``: 0;
- ``pid``: ``kp`` times the input (``kd`` times ``pvdot`` when given; the derivative of
  a constant input is 0); its integral is held at its initial 0: exact when the input is
  0 (an autopilot mode switched off), and with a ``trigger`` (JSBSim integrates only while
  it is 0) where the trigger is non-zero; without one, or an ``integrator`` (always
  integrating: no steady state unless its input is 0), the component is removed (output
  0) and the loop it closes with it;
- ``sensor``: ``gain``, ``bias`` (noise off, lag at its steady state);
- ``clipto`` with numbers or properties, ``<input>`` with a ``-`` prefix, ``<delay>``.

The pilot commands bound by ``FGFCS`` (:data:`COMMANDS`) are inputs nobody writes; the
surface properties ``FGFCS`` ties (``fcs/elevator-pos-rad``, ``-deg``, ``mag-...``) stay
consistent with the one written (``deg = rad * 180/pi``, ``mag = |rad|``) and are 0 when
nobody writes them; ``fcs/throttle-pos-norm[n]`` is ``fcs/throttle-cmd-norm[n]`` unless
a component writes it. Every approximation an evaluation used is added to the
:class:`Trace` given to :meth:`FlightControl.resolver`, naming the component and its
``file:line``. Other components (sensors with drift or quantization, accelerometers,
gyros, waypoints, distributors, cyclic clips) and loops whose steady state is an
implicit equation (no integrating or washout element in them) raise
:class:`UnsupportedConstructError`.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import casadi as ca

from symfd import backend as bk
from symfd.backend import Scalar
from symfd.errors import AircraftError, UnsupportedConstructError
from symfd.jsbsim.functions import Resolver, evaluate, table_value
from symfd.jsbsim.xmlsafe import Node, parse_xml, resolve_include

__all__ = ["COMMANDS", "FlightControl", "Trace", "chain_constants", "command_name",
           "command_properties", "component_property", "flight_control_channels"]

COMMANDS: dict[str, tuple[float, float, str | None]] = {
    "fcs/aileron-cmd-norm": (-1.0, 1.0, None),
    "fcs/elevator-cmd-norm": (-1.0, 1.0, None),
    "fcs/rudder-cmd-norm": (-1.0, 1.0, None),
    "fcs/pitch-trim-cmd-norm": (-1.0, 1.0, "none"),
    "fcs/roll-trim-cmd-norm": (-1.0, 1.0, "none"),
    "fcs/yaw-trim-cmd-norm": (-1.0, 1.0, "none"),
    "fcs/steer-cmd-norm": (-1.0, 1.0, "none"),
    "fcs/flap-cmd-norm": (0.0, 1.0, "none"),
    "fcs/speedbrake-cmd-norm": (0.0, 1.0, "none"),
    "fcs/spoiler-cmd-norm": (0.0, 1.0, "none"),
    "fcs/left-brake-cmd-norm": (0.0, 1.0, "none"),
    "fcs/right-brake-cmd-norm": (0.0, 1.0, "none"),
    "fcs/center-brake-cmd-norm": (0.0, 1.0, "none"),
}
"""Pilot-command properties of ``FGFCS`` -> (lower, upper limit, role). Role None: inferred
from the model (elevator, aileron, rudder); ``"none"``: held in trim (JSBSim's do_trim
holds the roll and yaw trims and the configuration; it trims the pitch axis with the
pitch-trim command, symfd with the elevator command)."""

THROTTLE_COMMAND = "fcs/throttle-cmd-norm"
THROTTLE_POSITION = "fcs/throttle-pos-norm"
SETTING_COMMANDS = {"gear/gear-cmd-norm": "gear_cmd_norm"}
"""Commands that are configuration settings (default 0: gear up)."""

FGFCS_SURFACES = ("left-aileron", "right-aileron", "elevator", "rudder", "flap", "speedbrake",
                  "spoiler")
"""Surfaces whose ``-rad``, ``-deg`` and ``mag-...-rad`` properties ``FGFCS`` keeps consistent
(writing one sets the others): JSBSim's own property names, not an aircraft's."""

_ORDER = ("system", "autopilot", "flight_control")
_DYNAMIC = ("lag", "rate_limit", "hysteresis_width", "delay")
_UNSUPPORTED = ("accelerometer", "magnetometer", "gyro", "waypoint_heading", "waypoint_distance",
                "angle", "distributor", "linear_actuator")

_P0 = 2116.228
"""JSBSim's standard-day sea-level pressure [lbf/ft^2] (FGAtmosphere::StdDaySLpressure)."""
_R0 = 8.31432 / (0.3048**2 * 1.8) / 28.9645e-3
"""JSBSim's gas constant of air Reng0 = Rstar/Mair [ft^2/(s^2 R)]."""
_A0 = math.sqrt(1.4 * _R0 * 518.67)
"""JSBSim's standard-day sea-level speed of sound [ft/s] (SHRatio 1.4, 518.67 R)."""
_RHO0 = _P0 / (_R0 * 518.67)
"""JSBSim's standard-day sea-level density [slug/ft^3]."""
_AIRSPEEDS = ("velocities/vc-kts", "velocities/vc-fps", "velocities/ve-kts",
              "velocities/ve-fps")
"""Calibrated and equivalent airspeeds (``FGAuxiliary``), from the air data."""
_FPS_TO_KTS = 3600 * 0.3048 / 1852.0
"""JSBSim's fpstokts."""


def component_property(node: Node) -> str:
    """The property a component writes its value to (``FGFCSComponent::bind``)."""
    name = node.attrib.get("name", "")
    if "/" in name:
        return name
    return "fcs/" + "".join("-" if c.isspace() else c.lower() for c in name)


def _outputs(node: Node) -> list[str]:
    return [component_property(node), *(o.text.strip() for o in node.findall("output"))]


def _documents(root: Node, folders: Sequence[Path]) -> list[Node]:
    """The ``<system>``, ``<autopilot>`` and ``<flight_control>`` documents in JSBSim's
    load order, included files read through :func:`resolve_include`."""
    out = []
    for tag in _ORDER:
        for node in root.findall(tag):
            if "file" in node.attrib:
                node = parse_xml(resolve_include(node.attrib["file"], list(folders), ".xml",
                                                 node.where))
            out.append(node)
    return out


def flight_control_channels(root: Node, folders: Sequence[Path]
                            ) -> tuple[list[Node], dict[str, float], dict[str, Node]]:
    """The channels (execution order), the declared property values and the named
    ``<function>`` definitions of every system, autopilot and flight-control document."""
    channels, declared, functions = [], {}, {}
    for doc in _documents(root, folders):
        for node in [*doc.children, *(c for ch in doc.findall("channel") for c in ch.children)]:
            if node.tag == "property" and node.text.strip():
                try:
                    declared[node.text.strip()] = float(node.attrib.get("value", 0.0))
                except ValueError:
                    raise AircraftError(f"{node.where}: <property value=...>: expected a "
                                        f"number, got {node.attrib['value']!r}") from None
        functions.update({f.attrib["name"]: f for f in doc.findall("function")
                          if "name" in f.attrib})
        channels.extend(doc.findall("channel"))
    return channels, declared, functions


def _flag(cond: object) -> Scalar:
    return cond if bk.is_casadi(cond) else float(bool(cond))


def _select(cond: Scalar, a: Callable[[], Scalar], b: Callable[[], Scalar]) -> Scalar:
    """``a()`` where ``cond`` holds, else ``b()``; a constant condition evaluates one branch."""
    if not bk.is_casadi(cond):
        return a() if cond else b()
    return ca.if_else(cond, a(), b())


_COMPARE = {"<": lambda a, b: a < b, "<=": lambda a, b: a <= b, ">": lambda a, b: a > b,
            ">=": lambda a, b: a >= b, "==": lambda a, b: a == b, "!=": lambda a, b: a != b}
for _k, _v in (("lt", "<"), ("le", "<="), ("gt", ">"), ("ge", ">="), ("eq", "=="),
               ("ne", "!=")):
    _COMPARE[_k] = _COMPARE[_k.upper()] = _COMPARE[_v]


@dataclass
class Trace:
    """What evaluations of the chain used: the approximations (text) and the properties
    read from outside the chain."""

    assumptions: set[str] = field(default_factory=set)
    reads: set[str] = field(default_factory=set)


class _Frame:
    """One evaluation of the chain: component values at their positions, memoized."""

    def __init__(self, fcs: FlightControl, outer: Resolver, trace: Trace | None) -> None:
        self.fcs = fcs
        trace = trace if trace is not None else Trace()
        self.record = trace.assumptions

        def outer_read(name: str, node: Node) -> Scalar:
            trace.reads.add(name)
            return outer(name, node)

        self.outer = outer_read
        self.memo: dict[int, Scalar] = {}
        self.pending: list[int] = []

    # --- reading properties ---------------------------------------------------------------

    def read(self, name: str, node: Node, position: int) -> Scalar:
        """Property ``name`` as seen by the component at ``position`` of the frame."""
        writers = self.fcs.writers.get(name)
        if writers:
            earlier = [k for k in writers if k < position]
            return self.run(earlier[-1] if earlier else writers[-1])
        return self.derived(name, node, position)

    def derived(self, name: str, node: Node, position: int) -> Scalar:
        surface = _surface(name)
        if surface is not None:
            family, kind = surface
            for other, scale in _SIBLINGS[kind]:
                sibling = other.format(family)
                if sibling in self.fcs.writers:
                    value = self.read(sibling, node, position) * scale
                    return bk.fabs(value) if kind == "mag" else value
            self.record.add(f"{name}: written by no flight-control component; 0, as in JSBSim")
            return 0.0
        if name == "gear/wow" or (name.startswith("gear/unit[") and name.endswith("]/WOW")):
            self.record.add(f"{name} = 0: airborne (no ground contact in steady flight)")
            return 0.0
        if name.startswith(THROTTLE_POSITION):
            return self.outer(THROTTLE_COMMAND + name[len(THROTTLE_POSITION):], node)
        if name in _AIRSPEEDS[:2]:
            vc = _calibrated_fps(self.outer("velocities/mach", node),
                                 self.outer("atmosphere/rho-slugs_ft3", node),
                                 self.outer("atmosphere/a-fps", node))
            return vc * _FPS_TO_KTS if name.endswith("kts") else vc
        if name in _AIRSPEEDS[2:]:
            ve = bk.sqrt(2.0 * self.outer("aero/qbar-psf", node) / _RHO0)
            return ve * _FPS_TO_KTS if name.endswith("kts") else ve
        return self.outer(name, node)

    def signed(self, text: str, node: Node, position: int) -> Scalar:
        """A property (``-`` prefix negates) or a number (``FGParameterValue``)."""
        text = text.strip()
        try:
            return float(text)
        except ValueError:
            pass
        if text.startswith("-"):
            return -self.read(text[1:].strip(), node, position)
        return self.read(text, node, position)

    def param(self, node: Node, tag: str, position: int, default: float | None = None
              ) -> Scalar:
        el = node.find(tag)
        if el is None:
            if default is None:
                raise UnsupportedConstructError(f"<{node.tag}> without <{tag}>", node.where)
            return default
        return self.signed(el.text, el, position)

    # --- running components ---------------------------------------------------------------

    def run(self, k: int) -> Scalar:
        if k in self.memo:
            return self.memo[k]
        node = self.fcs.components[k]
        if k in self.pending:
            loop = [component_property(self.fcs.components[j])
                    for j in self.pending[self.pending.index(k):]]
            raise UnsupportedConstructError("an algebraic flight-control loop (its steady state "
                                            "is an implicit equation)", node.where,
                                            " -> ".join(loop))
        self.pending.append(k)
        try:
            value = self.component(node, k)
        finally:
            self.pending.pop()
        self.memo[k] = value
        return value

    def component(self, node: Node, k: int) -> Scalar:
        execute = self.fcs.execute[k]
        if execute is not None:
            on = self.signed(execute, node, k)
            if bk.is_casadi(on):
                raise UnsupportedConstructError("<channel execute=...> on a varying property",
                                                node.where, execute)
            if not on:
                return 0.0
        tag = node.tag
        if tag in _UNSUPPORTED:
            raise UnsupportedConstructError(f"<{tag}>", node.where)
        handler = _HANDLERS.get(tag)
        if handler is None:
            raise UnsupportedConstructError(f"flight-control component <{tag}>", node.where)
        return self.clip(node, handler(self, node, k), k)

    def inputs(self, node: Node, k: int) -> list[Scalar]:
        return [self.signed(i.text, i, k) for i in node.findall("input")]

    def one_input(self, node: Node, k: int) -> Scalar:
        values = self.inputs(node, k)
        if not values:
            raise UnsupportedConstructError(f"<{node.tag}> without <input>", node.where)
        return values[0]

    def clip(self, node: Node, value: Scalar, k: int) -> Scalar:
        clip = node.find("clipto")
        if clip is None or clip.find("min") is None or clip.find("max") is None:
            return value
        if clip.attrib.get("type") == "cyclic":
            raise UnsupportedConstructError("<clipto type='cyclic'>", clip.where)
        lo, hi = self.param(clip, "min", k), self.param(clip, "max", k)
        if not bk.is_casadi(lo, hi) and hi < lo:     # FGFCSComponent::Clip ignores it
            return value
        return _clamp(value, lo, hi)

    def note_dynamics(self, node: Node, what: str) -> None:
        found = [t for t in _DYNAMIC if node.find(t) is not None]
        if found:
            self.record.add(f"{component_property(node)} ({node.where}): {', '.join(found)} "
                            f"at steady state ({what}); modes without these dynamics")

    def condition(self, node: Node, k: int) -> Scalar:
        logic = node.attrib.get("logic", "AND")
        if logic not in ("AND", "OR"):
            raise AircraftError(f"{node.where}: <{node.tag} logic={logic!r}>: expected AND "
                                "or OR")
        parts: list[Callable[[], Scalar]] = []
        for line in node.text.splitlines():
            tokens = line.split()
            if not tokens:
                continue
            if len(tokens) != 3 or tokens[1] not in _COMPARE:
                raise AircraftError(f"{node.where}: condition {line.strip()!r}: expected "
                                    "'property operator value'")
            parts.append(lambda t=tokens: _flag(_COMPARE[t[1]](
                self.signed(t[0], node, k), self.signed(t[2], node, k))))
        parts.extend(lambda c=c: self.condition(c, k) for c in node.children
                     if c.tag == node.tag)
        if not parts:
            raise AircraftError(f"{node.where}: empty <{node.tag}>; expected conditions")
        return _combine(parts, logic == "AND")


_SIBLINGS = {
    "rad": (("fcs/{}-pos-deg", math.pi / 180.0),),
    "deg": (("fcs/{}-pos-rad", 180.0 / math.pi),),
    "mag": (("fcs/{}-pos-rad", 1.0), ("fcs/{}-pos-deg", math.pi / 180.0)),
    "norm": (),
}


def _surface(name: str) -> tuple[str, str] | None:
    """``(surface, kind)`` of a property ``FGFCS`` ties (kind rad, deg, norm or mag)."""
    for family in FGFCS_SURFACES:
        for kind in ("rad", "deg", "norm"):
            if name == f"fcs/{family}-pos-{kind}":
                return family, kind
        if name == f"fcs/mag-{family}-pos-rad":
            return family, "mag"
    return None


def _combine(parts: Sequence[Callable[[], Scalar]], conjunction: bool) -> Scalar:
    """AND/OR of conditions; constant ones decide without evaluating the rest."""
    symbolic = []
    for part in parts:
        value = part()
        if not bk.is_casadi(value):
            if bool(value) != conjunction:
                return float(not conjunction)
            continue
        symbolic.append(value)
    if not symbolic:
        return float(conjunction)
    out = symbolic[0]
    for s in symbolic[1:]:
        out = ca.logic_and(out, s) if conjunction else ca.logic_or(out, s)
    return out


_MACH_COEFF = 1.2 ** (-1.75) * (1.2 / 1.4) ** (-1.25)
"""``coeff`` of ``FGAuxiliary::MachFromImpactPressure`` (SHRatio 1.4)."""


def _clamp(x: Scalar, lo: Scalar, hi: Scalar) -> Scalar:
    if bk.is_casadi(x, lo, hi):
        return ca.fmin(ca.fmax(x, lo), hi)
    return min(max(x, lo), hi)


def _calibrated_fps(mach: Scalar, rho: Scalar, a: Scalar) -> Scalar:
    """``FGAuxiliary::VcalibratedFromMach`` [ft/s]: the pitot total pressure (isentropic
    below Mach 1, Rayleigh above), then the sea-level Mach of that impact pressure
    (closed form, or JSBSim's 10 fixed-point iterations above Mach 1)."""
    p = rho * a * a / 1.4                   # JSBSim: a^2 = 1.4 R T, p = rho R T
    rayleigh = 1.2**3.5 * 6.0**2.5
    subsonic = p * bk.power(1.0 + 0.2 * mach * mach, 3.5)
    supersonic = p * rayleigh * bk.power(mach, 7.0) / bk.power(
        _clamp(7.0 * mach * mach - 1.0, 1.0, math.inf), 2.5)
    pt = _select(mach < 1.0, lambda: subsonic, lambda: supersonic)
    ratio = (pt - p) / _P0 + 1.0
    m0 = bk.sqrt(5.0 * (bk.power(ratio, 2.0 / 7.0) - 1.0))

    def iterated() -> Scalar:
        m = m0
        for _ in range(10):
            m = _MACH_COEFF * bk.sqrt(ratio * bk.power(1.0 - 1.0 / (7.0 * m * m), 2.5))
        return m

    return _A0 * _select(m0 > 1.0, iterated, lambda: m0)


# --- the components -------------------------------------------------------------------------


def _summer(f: _Frame, node: Node, k: int) -> Scalar:
    total: Scalar = f.param(node, "bias", k, 0.0)
    for value in f.inputs(node, k):
        total = total + value
    return total


def _pure_gain(f: _Frame, node: Node, k: int) -> Scalar:
    return f.param(node, "gain", k, 1.0) * f.one_input(node, k)


def _scheduled_gain(f: _Frame, node: Node, k: int) -> Scalar:
    table = node.find("table")
    if table is None:
        raise UnsupportedConstructError("<scheduled_gain> without <table>", node.where)
    schedule = table_value(table, lambda name, n: f.read(name, n, k))
    return f.param(node, "gain", k, 1.0) * schedule * f.one_input(node, k)


def _limits(node: Node | None, default: tuple[float, float]) -> tuple[float, float]:
    if node is None or node.find("min") is None or node.find("max") is None:
        return default
    return node.find("min").number(), node.find("max").number()


def _aerosurface_scale(f: _Frame, node: Node, k: int) -> Scalar:
    x = f.one_input(node, k)
    in_min, in_max = _limits(node.find("domain"), (-1.0, 1.0))
    if node.find("range") is None:
        raise UnsupportedConstructError("<aerosurface_scale> without <range>", node.where)
    out_min, out_max = _limits(node.find("range"), (0.0, 0.0))
    centered = node.find("zero_centered")
    if centered is None or centered.text.strip() not in ("0", "false"):
        up = out_max / in_max if in_max != 0 else 0.0
        down = out_min / in_min if in_min != 0 else 0.0
        y = _select(x > 0, lambda: x * up, lambda: x * down)
    else:
        y = out_min + (x - in_min) / (in_max - in_min) * (out_max - out_min)
    return y * f.param(node, "gain", k, 1.0)


def _kinematic(f: _Frame, node: Node, k: int) -> Scalar:
    traverse = node.find("traverse")
    positions = [s.find("position").number() for s in traverse.findall("setting")] \
        if traverse is not None else []
    if len(positions) < 2:
        raise UnsupportedConstructError("<kinematic> with fewer than 2 settings", node.where)
    x = f.one_input(node, k)
    if node.find("noscale") is None:
        x = x * positions[-1]
    lo, hi = positions[0], positions[-1]
    return _clamp(x, lo, hi)


def _deadband(x: Scalar, width: Scalar) -> Scalar:
    half = 0.5 * width
    return _select(x < -half, lambda: x + half,
                   lambda: _select(x > half, lambda: x - half, lambda: 0.0 * x))


def _actuator(f: _Frame, node: Node, k: int) -> Scalar:
    f.note_dynamics(node, "the input passes through, as in JSBSim's trim")
    x = f.one_input(node, k)
    if node.find("deadband_width") is not None:
        x = _deadband(x, node.find("deadband_width").number())
    return x + f.param(node, "bias", k, 0.0)


def _deadband_component(f: _Frame, node: Node, k: int) -> Scalar:
    return _deadband(f.one_input(node, k), f.param(node, "width", k, 0.0)) * \
        f.param(node, "gain", k, 1.0)


def _fcs_function(f: _Frame, node: Node, k: int) -> Scalar:
    function = node.find("function")
    if function is None:
        raise UnsupportedConstructError("<fcs_function> without <function>", node.where)
    value = evaluate(function, lambda name, n: f.read(name, n, k))
    values = f.inputs(node, k)
    return value * values[0] if values else value


def _switch(f: _Frame, node: Node, k: int) -> Scalar:
    default = node.find("default")

    def value(test: Node) -> Callable[[], Scalar]:
        return lambda: f.signed(test.attrib.get("value", "0"), test, k)

    tests = node.findall("test")

    def first_passing(i: int) -> Scalar:
        if i == len(tests):
            return value(default)() if default is not None else 0.0
        return _select(f.condition(tests[i], k), value(tests[i]), lambda: first_passing(i + 1))

    return first_passing(0)


def _filter(f: _Frame, node: Node, k: int) -> Scalar:
    where = f"{component_property(node)} ({node.where})"
    if node.tag == "washout_filter":
        f.record.add(f"{where}: washout at its steady state 0; modes without this filter")
        return 0.0
    gains = {"lag_filter": ("c1", "c1"), "lead_lag_filter": ("c2", "c4"),
             "second_order_filter": ("c3", "c6")}[node.tag]
    num, den = (f.param(node, c, k, 0.0) for c in gains)
    if not bk.is_casadi(den) and den == 0:
        raise UnsupportedConstructError(f"<{node.tag}> with {gains[1]} = 0 (an integrator)",
                                        node.where)
    f.record.add(f"{where}: {node.tag} at its steady gain {gains[0]}/{gains[1]}; modes "
                 "without its dynamics")
    return num / den * f.one_input(node, k)


def _pid(f: _Frame, node: Node, k: int) -> Scalar:
    where = f"{component_property(node)} ({node.where})"
    ki = node.find("c1" if node.tag == "integrator" else "ki")
    integrating = ki is not None and (node.tag == "integrator" or ki.text.strip() not in
                                      ("0", "0.0"))
    if integrating and node.find("trigger") is None:
        f.record.add(f"{where}: integrating with no trigger, no steady state unless its input "
                     "is 0; removed (output 0) with the loop it closes; modes without it")
        return 0.0
    x = f.one_input(node, k)
    if integrating and (bk.is_casadi(x) or x != 0):    # the integral of 0 stays 0
        f.record.add(f"{where}: integral held at its initial 0 (JSBSim integrates only while "
                     f"the trigger {node.find('trigger').text.strip()} is 0)")
    kp, kd = f.param(node, "kp", k, 0.0), f.param(node, "kd", k, 0.0)
    rate = f.signed(node.find("pvdot").text, node.find("pvdot"), k) \
        if node.find("pvdot") is not None else 0.0
    if node.attrib.get("type") == "standard":
        return kp * (x + kd * rate)
    return kp * x + kd * rate


def _sensor(f: _Frame, node: Node, k: int) -> Scalar:
    for tag in ("drift_rate", "quantization"):
        if node.find(tag) is not None:
            raise UnsupportedConstructError(f"<sensor> with <{tag}>", node.find(tag).where)
    if node.find("noise") is not None:
        f.record.add(f"{component_property(node)} ({node.where}): sensor noise off")
    f.note_dynamics(node, "the sensed value")
    x = f.one_input(node, k)
    gain = node.find("gain").number() if node.find("gain") is not None else 0.0
    if gain != 0.0:
        x = x * gain
    return x + (node.find("bias").number() if node.find("bias") is not None else 0.0)


_HANDLERS: dict[str, Callable[[_Frame, Node, int], Scalar]] = {
    "summer": _summer, "pure_gain": _pure_gain, "scheduled_gain": _scheduled_gain,
    "aerosurface_scale": _aerosurface_scale, "kinematic": _kinematic, "actuator": _actuator,
    "deadband": _deadband_component, "fcs_function": _fcs_function, "switch": _switch,
    "lag_filter": _filter, "lead_lag_filter": _filter, "second_order_filter": _filter,
    "washout_filter": _filter, "pid": _pid, "integrator": _pid, "sensor": _sensor,
}


class FlightControl:
    """The components of an aircraft's channels in execution order (module docstring).

    Parameters
    ----------
    channels : the ``<channel>`` elements, in JSBSim's execution order
    """

    def __init__(self, channels: Iterable[Node]) -> None:
        self.channels = tuple(channels)
        components, execute = [], []
        for channel in self.channels:
            for node in channel.children:
                if node.tag in ("description", "documentation", "property"):
                    continue
                components.append(node)
                execute.append(channel.attrib.get("execute"))
        self.components: tuple[Node, ...] = tuple(components)
        self.execute: tuple[str | None, ...] = tuple(execute)
        self.writers: dict[str, list[int]] = {}
        for k, node in enumerate(self.components):
            for prop in _outputs(node):
                self.writers.setdefault(prop, []).append(k)

    def provides(self, name: str) -> bool:
        """Whether the chain (or ``FGFCS`` for it) gives the value of property ``name``."""
        return (name in self.writers or _surface(name) is not None
                or name.startswith(THROTTLE_POSITION) or name == "gear/wow"
                or (name.startswith("gear/unit[") and name.endswith("]/WOW"))
                or name in _AIRSPEEDS)

    def resolver(self, outer: Resolver, trace: Trace | None = None) -> Resolver:
        """The resolver of the chain's properties at the end of a frame; ``outer`` gives
        every other property (air data, commands, constants); ``trace`` collects the
        approximations used and the properties read through ``outer``."""
        frame = _Frame(self, outer, trace)
        end = len(self.components)
        return lambda name, node: frame.read(name, node, end)

    def properties_read(self) -> set[str]:
        """Every property named in the chain (inputs, parameters, tests, functions)."""
        out = set()
        for channel in self.channels:
            for node in channel.iter():
                for token in node.text.split():
                    token = token.lstrip("-")
                    if "/" in token:
                        out.add(token)
                for key in ("value", "execute"):
                    if "/" in node.attrib.get(key, ""):
                        out.add(node.attrib[key].lstrip("-"))
        return out


def command_name(prop: str) -> str:
    """The control (or setting) name of a command property: ``fcs/elevator-cmd-norm`` ->
    ``elevator_cmd_norm``; every ``fcs/throttle-cmd-norm[n]`` is the one ``throttle``."""
    if prop.startswith(THROTTLE_COMMAND):
        return "throttle"
    if prop in SETTING_COMMANDS:
        return SETTING_COMMANDS[prop]
    return prop.split("/", 1)[1].replace("-", "_")


def command_properties(chain: FlightControl, referenced: Iterable[str]) -> list[str]:
    """The command properties the chain or the aerodynamics name (candidates for controls)."""
    names = chain.properties_read() | set(referenced)
    names |= {THROTTLE_COMMAND + n[len(THROTTLE_POSITION):] for n in names
              if n.startswith(THROTTLE_POSITION) and n not in chain.writers}
    return sorted(n for n in names if n in COMMANDS or n in SETTING_COMMANDS
                  or n.startswith(THROTTLE_COMMAND))


def chain_constants(chain: FlightControl, declared: dict[str, float]) -> dict[str, float]:
    """The declared properties that keep their value: written by no component, no command."""
    return {k: v for k, v in declared.items() if not chain.provides(k) and k not in COMMANDS
            and k not in SETTING_COMMANDS and not k.startswith(THROTTLE_COMMAND)}
