"""The aircraft file format (TOML) and the loader of built-in and user aircraft.

An aircraft file has the sections below; ``*`` marks required fields. Every
dimensional quantity is a string ``"<number> <unit>"`` (:mod:`symfd.aircraft.units`),
converted to SI on load. Unknown sections and keys are errors (typos are not
ignored), as are missing required fields, units of the wrong dimension and
non-physical values; each message names the file, the field, the value and
what was expected.

``[aircraft]``
    ``name*`` (str, any text with a letter or digit: ``"Cessna-172"``, ``"172"``;
    models are named after its identifier, :func:`symfd.aircraft.model_identifier`),
    ``description`` (str).
``[mass]``
    ``mass*`` (mass), ``Ixx*``, ``Iyy*``, ``Izz*``, ``Ixz*``, ``Ixy``, ``Iyz``
    (inertia, about the c.m., body axes; products default to 0; the tensor is
    ``[[Ixx, -Ixy, -Ixz], [-Ixy, Iyy, -Iyz], [-Ixz, -Iyz, Izz]]`` and must be
    positive definite with principal moments obeying the triangle inequality, unless
    ``triangle_inequality = false`` waives that last check explicitly).
``[geometry]``
    ``S*`` (area), ``b*``, ``cbar*`` (length), all positive; ``[geometry.extras]``:
    free-form numbers or quantities read by the aerodynamic model.
``[[controls]]`` (one table per control, in input-vector order)
    ``name*`` (identifier), ``unit*`` (``"rad"`` or ``"-"``), ``limits*``
    (``[min, max]`` as angles for ``"rad"``, numbers for ``"-"``; min < max),
    ``description``, ``role`` (what the control is the effector of: ``"pitch"``,
    ``"roll"``, ``"yaw"``, ``"thrust"`` or ``"none"``; trim frees the roll and yaw
    effectors, and by default the pitch and thrust effectors), ``group``
    (``"longitudinal"``, ``"lateral"`` or ``"other"``: the linear subsystem of the
    control; default: longitudinal for pitch and thrust effectors, lateral for
    roll and yaw effectors, other for ``"none"``). An undeclared role is inferred
    from the aircraft's models (:class:`symfd.aircraft.ControlRoles`): thrust if
    the thrust depends on the control, else the axis of its largest angular
    acceleration, else none. No control or setting may be named like a model
    variable (``u``, ``theta``, ``alpha``, ``mass``, ...:
    :func:`symfd.eom.model_variables`).
``[[settings]]``
    ``name*``, ``default*`` (number), ``description``.
``[propulsion]`` (optional)
    ``kind* = "throttle"``, ``max_thrust*`` (force), ``density_exponent*`` (number),
    ``reference_density*`` (density), ``throttle*`` (name of a ``"-"`` control),
    ``position`` (3 lengths, default origin), ``direction`` (3 numbers, unit
    vector, default ``[1, 0, 0]``); or ``kind* = "tables"`` (thrust tables, engine
    angular momentum: :func:`symfd.aircraft.table_propulsion.read_table_propulsion`) or
    ``kind* = "propeller"`` (:func:`symfd.aircraft.table_propulsion.read_propeller`).
``[aero]``
    ``kind* = "linear"``: ``[aero.coefficients]*`` and ``[aero.controls.<name>]``
    (see :mod:`symfd.aircraft.linear_aero`); or ``kind* = "python"``:
    ``model* = "module:Class"`` built as ``Class(geometry, parameters)`` with
    ``parameters`` the ``[aero.parameters]`` table converted to SI floats (nested
    tables become nested dicts). The module is the file ``<module>.py`` (dots as
    folders) next to the aircraft file, never found on ``sys.path``; modules of
    ``symfd.aircraft`` come from the package. Loading runs that code; with
    ``SYMFD_NO_PYTHON_MODELS=1`` (:func:`no_python_models`, ``symfd
    --no-python-models``) any model outside ``symfd.aircraft`` is refused first.
    Or ``kind* = "tables"``: coefficients as sums of terms of tables
    (:mod:`symfd.aircraft.table_aero`, :mod:`symfd.aircraft.gridded`); CSV files
    named by tables must lie in the aircraft file's folder. Or ``kind* = "jsbsim"``
    (with ``[propulsion] kind = "jsbsim_turbines"`` or ``"jsbsim_pistons"``): an
    imported JSBSim aircraft, its function trees as data (:mod:`symfd.jsbsim.tomlfile`).
``[trim]`` (optional)
    ``effectors``: names of the controls a longitudinal trim adjusts by default
    (default: the pitch and thrust effectors);
    ``reference_altitude`` (length), ``reference_airspeed`` (speed): the
    aircraft's reference flight condition, used by ``symfd report`` when no
    condition is given and by the generated C (which derives it from the
    ``airspeed``/``mach`` limits when absent: see
    :func:`symfd.codegen.kernels.reference_condition`).
``[environment]`` (optional)
    ``gravity`` and ``[environment.atmosphere]``: the models' default ``g`` and
    atmosphere (:mod:`symfd.aircraft.environment`).
``[[actuators]]`` (optional)
    First- or second-order actuators of controls, with rate limits, as extra
    states (:mod:`symfd.aircraft.actuators`).
``[limits]`` (optional)
    Flight-envelope limits: ``[min, max]`` ranges of model outputs within which
    the aircraft model is valid (trim bounds, simulation stop events), min < max:
    ``alpha``, ``beta`` (angles), ``airspeed`` (speeds, min >= 0), ``mach``,
    ``load_factor`` (numbers; mach min >= 0). See
    :data:`symfd.aircraft.LIMIT_QUANTITIES`.
``[handling_qualities]`` (optional)
    ``class*`` (``"I"``, ``"II"``, ``"II-C"``, ``"II-L"``, ``"III"``, ``"IV"``) and
    ``category*`` (``"A"``, ``"B"``, ``"C"``): the MIL-F-8785C aircraft class and
    flight-phase category that ``symfd hq`` and ``symfd report`` judge the modes
    for (see :mod:`symfd.handling_qualities`).
"""

from __future__ import annotations

import hashlib
import importlib
import importlib.util
import os
import sys
from collections.abc import Iterator, Mapping, Sequence
from contextlib import contextmanager
from importlib import resources
from pathlib import Path
from typing import Any

from symfd.aircraft import (
    CONTROL_GROUPS,
    CONTROL_ROLES,
    LIMIT_QUANTITIES,
    Aircraft,
    Control,
    Geometry,
    Setting,
    inertia_problem,
    inertia_tensor,
)
from symfd.aircraft.actuators import read_actuators
from symfd.aircraft.environment import read_environment
from symfd.aircraft.linear_aero import (
    COEFFICIENT_DIMENSIONS,
    CONTROL_UNIT_DIMENSIONS,
    LinearAero,
)
from symfd.aircraft.propulsion import ThrottleThrust
from symfd.aircraft.table_aero import read_table_aero
from symfd.aircraft.table_propulsion import read_propeller, read_table_propulsion
from symfd.aircraft.units import DIMENSIONS as DIMENSION_SI_UNITS
from symfd.aircraft.units import parse_any_quantity, parse_quantity
from symfd.errors import AircraftError
from symfd.files import FieldReader, parse_toml, read_text

__all__ = [
    "SECTIONS",
    "AERO_KINDS",
    "PROPULSION_KINDS",
    "builtin_aircraft",
    "load_aircraft",
    "loads_aircraft",
    "parse_aircraft",
    "PYTHON_MODELS_ENV",
    "no_python_models",
    "python_models_refused",
]

SECTIONS: tuple[str, ...] = (
    "aircraft", "mass", "geometry", "controls", "settings", "propulsion", "aero", "trim",
    "limits", "handling_qualities", "environment", "actuators",
)
"""Top-level sections of an aircraft file."""

_REQUIRED_SECTIONS = ("aircraft", "mass", "geometry", "controls", "aero")

AERO_KINDS: tuple[str, ...] = ("linear", "python", "tables", "jsbsim")
"""Values of ``[aero] kind``."""

PROPULSION_KINDS: tuple[str, ...] = ("throttle", "tables", "propeller", "jsbsim_turbines",
                                     "jsbsim_pistons")
"""Values of ``[propulsion] kind``."""

_DATA_PACKAGE = "symfd"
_DATA_DIR = "data"

PYTHON_MODELS_ENV = "SYMFD_NO_PYTHON_MODELS"
"""Environment variable: set to ``1`` to refuse Python models from outside symfd."""
_PACKAGE_MODELS = "symfd.aircraft."
"""Python models in modules under this package are part of symfd and always allowed."""

MAX_FILE_BYTES = 1 << 18
"""Largest aircraft file read [bytes] (256 KiB; the built-in bizjet has 6 KiB)."""
MAX_NAMED_ITEMS = 1000
"""Most ``[[controls]]`` and most ``[[settings]]`` an aircraft file may declare."""


class _Reader(FieldReader):
    """Field access with error messages naming the file and the field."""

    error = AircraftError

    def table(
        self,
        value: Any,
        field: str,
        required: Sequence[str] = (),
        optional: Sequence[str] = (),
    ) -> Mapping[str, Any]:
        """``value`` as a table with exactly the allowed keys, all required ones present."""
        if not isinstance(value, Mapping):
            self.fail(field, f"expected a table, got {value!r}")
        allowed = list(required) + list(optional)
        unknown = [k for k in value if k not in allowed]
        if unknown:
            self.fail(
                f"{field}.{unknown[0]}" if field else unknown[0],
                f"unknown key(s) {unknown}; expected keys among {allowed}",
            )
        missing = [k for k in required if k not in value]
        if missing:
            self.fail(
                f"{field}.{missing[0]}" if field else missing[0],
                f"missing required field(s) {missing} in '{field or 'top level'}'; "
                f"expected all of {list(required)}",
            )
        return value

    def quantity(self, value: Any, field: str, dimension: str, positive: bool = False) -> float:
        number = parse_quantity(value, dimension, field=field, source=self.source)
        if positive and not number > 0:
            self.fail(field, f"expected a positive {dimension}, got {value!r}")
        return number

    def numbers(self, value: Any, field: str) -> dict[str, Any]:
        """A free-form table of numbers/quantities (nested tables allowed) in SI."""
        if not isinstance(value, Mapping):
            self.fail(field, f"expected a table, got {value!r}")
        out: dict[str, Any] = {}
        for key, item in value.items():
            sub = f"{field}.{key}"
            if isinstance(item, Mapping):
                out[key] = self.numbers(item, sub)
            elif isinstance(item, bool):
                self.fail(sub, f"expected a number or '<number> <unit>', got {item!r}")
            else:
                out[key] = parse_any_quantity(item, field=sub, source=self.source)
        return out


# --- sections ----------------------------------------------------------------------------------


def _read_header(r: _Reader, data: Any) -> tuple[str, str]:
    t = r.table(data, "aircraft", required=("name",), optional=("description",))
    name = r.string(t["name"], "aircraft.name")
    description = r.string(t.get("description", ""), "aircraft.description")
    return name, description


def _read_mass(r: _Reader, data: Any) -> tuple[float, Any, bool]:
    t = r.table(
        data, "mass", required=("mass", "Ixx", "Iyy", "Izz", "Ixz"),
        optional=("Ixy", "Iyz", "triangle_inequality"),
    )
    mass = r.quantity(t["mass"], "mass.mass", "mass", positive=True)
    moments = {
        k: r.quantity(t.get(k, "0 kg*m^2"), f"mass.{k}", "inertia")
        for k in ("Ixx", "Iyy", "Izz", "Ixz", "Ixy", "Iyz")
    }
    triangle = t.get("triangle_inequality", True)
    if not isinstance(triangle, bool):
        r.fail("mass.triangle_inequality", f"expected true or false, got {triangle!r}")
    tensor = inertia_tensor(**moments)
    problem = inertia_problem(tensor, triangle)
    if problem is not None:
        given = ", ".join(f"{k} = {t[k]!r}" for k in moments if k in t)
        r.fail("mass.Ixx/Iyy/Izz/Ixz/Ixy/Iyz", f"inertia tensor from {given}: {problem}")
    return mass, tensor, triangle


def _read_geometry(r: _Reader, data: Any) -> Geometry:
    t = r.table(data, "geometry", required=("S", "b", "cbar"), optional=("extras",))
    S = r.quantity(t["S"], "geometry.S", "area", positive=True)
    b = r.quantity(t["b"], "geometry.b", "length", positive=True)
    cbar = r.quantity(t["cbar"], "geometry.cbar", "length", positive=True)
    extras = r.numbers(t.get("extras", {}), "geometry.extras")
    nested = [k for k, v in extras.items() if isinstance(v, Mapping)]
    if nested:
        r.fail(f"geometry.extras.{nested[0]}", "expected a number or quantity, got a table")
    return Geometry(S=S, b=b, cbar=cbar, extras=extras)


def _read_control(r: _Reader, data: Any, field: str) -> Control:
    t = r.table(
        data, field, required=("name", "unit", "limits"), optional=("description", *_ROLE_KEYS)
    )
    name = r.string(t["name"], f"{field}.name")
    field = f"{field} ({name})"
    unit = r.string(t["unit"], f"{field}.unit")
    if unit not in ("rad", "-"):
        r.fail(f"{field}.unit", f"expected 'rad' (a deflection) or '-' (a fraction), got {unit!r}")
    dimension = "angle" if unit == "rad" else "dimensionless"
    limits = r.array(t["limits"], f"{field}.limits", length=2)
    lo, hi = (r.quantity(v, f"{field}.limits", dimension) for v in limits)
    if not lo < hi:
        r.fail(
            f"{field}.limits",
            f"expected [min, max] with min < max, got {limits!r} (= [{lo!r}, {hi!r}] {unit})",
        )
    description = r.string(t.get("description", ""), f"{field}.description")
    roles = _read_control_roles(r, t, field)
    try:
        return Control(name=name, unit=unit, min=lo, max=hi, description=description, **roles)
    except AircraftError as exc:
        r.fail(field, str(exc))


_ROLE_KEYS = ("role", "group")
"""Optional keys of a ``[[controls]]`` table that classify the control."""


def _read_control_roles(r: _Reader, t: Mapping[str, Any], field: str) -> dict[str, str]:
    """The declared ``role`` and ``group`` of a control (absent keys are inferred later)."""
    allowed = {"role": CONTROL_ROLES, "group": CONTROL_GROUPS}
    out = {}
    for key in _ROLE_KEYS:
        if key in t:
            value = r.string(t[key], f"{field}.{key}")
            if value not in allowed[key]:
                r.fail(f"{field}.{key}", f"expected one of {list(allowed[key])}, got {value!r}")
            out[key] = value
    return out


def _read_named_list(r: _Reader, data: Any, section: str, read: Any) -> tuple[Any, ...]:
    """The ``[[section]]`` tables read one by one, with unique names."""
    items = r.array(data, section)
    if len(items) > MAX_NAMED_ITEMS:
        r.fail(section, f"expected at most {MAX_NAMED_ITEMS} [[{section}]] tables, "
               f"got {len(items)}")
    values = tuple(read(r, item, f"{section}[{i}]") for i, item in enumerate(items))
    _check_unique(r, section, [v.name for v in values])
    return values


def _read_controls(r: _Reader, data: Any) -> tuple[Control, ...]:
    return _read_named_list(r, data, "controls", _read_control)


def _check_unique(r: _Reader, field: str, names: list[str]) -> None:
    """Fail on the first repeated name (one pass over the names)."""
    first: dict[str, int] = {}
    for i, name in enumerate(names):
        if name in first:
            r.fail(
                f"{field}[{i}].name",
                f"expected unique names, got {name!r} again (first at {field}[{first[name]}])",
            )
        first[name] = i


def _read_setting(r: _Reader, data: Any, field: str) -> Setting:
    t = r.table(data, field, required=("name", "default"), optional=("description",))
    name = r.string(t["name"], f"{field}.name")
    field = f"{field} ({name})"
    default = r.quantity(t["default"], f"{field}.default", "dimensionless")
    description = r.string(t.get("description", ""), f"{field}.description")
    try:
        return Setting(name=name, default=default, description=description)
    except AircraftError as exc:
        r.fail(field, str(exc))


def _read_settings(r: _Reader, data: Any) -> tuple[Setting, ...]:
    return _read_named_list(r, data, "settings", _read_setting)


def _folder(r: _Reader) -> Path | None:
    """The folder of the aircraft file (data files are relative to it), None if from text."""
    path = Path(r.source)
    return path.parent if path.is_file() else None


def _read_propulsion(r: _Reader, data: Any, controls: Sequence[Control],
                     geometry: Geometry, settings: Sequence[Setting] = ()) -> Any:
    if not isinstance(data, Mapping):
        r.fail("propulsion", f"expected a table, got {data!r}")
    kind = data.get("kind")
    if kind not in PROPULSION_KINDS:
        r.fail("propulsion.kind", f"expected one of {list(PROPULSION_KINDS)}, got {kind!r}")
    if kind == "jsbsim_turbines":
        from symfd.jsbsim.tomlfile import read_jsbsim_turbines

        return read_jsbsim_turbines(data, r.fail, geometry, r.source)
    if kind == "jsbsim_pistons":
        from symfd.jsbsim.tomlfile import read_jsbsim_pistons

        return read_jsbsim_pistons(data, r.fail, r.source)
    if kind != "throttle":
        read = read_table_propulsion if kind == "tables" else read_propeller
        return read(data, r.fail, geometry, controls, settings, _folder(r))
    t = r.table(
        data,
        "propulsion",
        required=("kind", "max_thrust", "density_exponent", "reference_density", "throttle"),
        optional=("position", "direction"),
    )
    throttle = r.string(t["throttle"], "propulsion.throttle")
    units = {c.name: c.unit for c in controls}
    if units.get(throttle) != "-":
        r.fail(
            "propulsion.throttle",
            f"expected the name of a declared control with unit '-' among "
            f"{[n for n, u in units.items() if u == '-']}, got {throttle!r}",
        )
    position = r.array(t.get("position", ["0 m", "0 m", "0 m"]), "propulsion.position", 3)
    direction = r.array(t.get("direction", [1.0, 0.0, 0.0]), "propulsion.direction", 3)
    max_thrust = r.quantity(t["max_thrust"], "propulsion.max_thrust", "force", positive=True)
    exponent = r.quantity(t["density_exponent"], "propulsion.density_exponent", "dimensionless")
    density = r.quantity(
        t["reference_density"], "propulsion.reference_density", "density", positive=True
    )
    px, py, pz = (r.quantity(v, "propulsion.position", "length") for v in position)
    dx, dy, dz = (r.quantity(v, "propulsion.direction", "dimensionless") for v in direction)
    try:
        return ThrottleThrust(
            max_thrust=max_thrust,
            density_exponent=exponent,
            reference_density=density,
            throttle=throttle,
            position=(px, py, pz),
            direction=(dx, dy, dz),
        )
    except AircraftError as exc:
        if str(exc).startswith(r.source):
            raise
        r.fail("propulsion", str(exc))


def _read_derivative(r: _Reader, value: Any, field: str, dimension: str | None) -> float:
    """One coefficient of the linear model, checked against its dimension (None: a name
    the model rejects anyway, read as any quantity)."""
    if isinstance(value, Mapping):
        r.fail(field, "expected a number, got a table")
    if isinstance(value, bool):
        r.fail(field, f"expected a number or '<number> <unit>', got {value!r}")
    if dimension is None:
        return parse_any_quantity(value, field=field, source=r.source)
    return r.quantity(value, field, dimension)


def _read_linear_aero(
    r: _Reader, t: Mapping[str, Any], geometry: Geometry, controls: Sequence[Control]
) -> LinearAero:
    r.table(t, "aero", required=("kind", "coefficients"), optional=("controls",))
    table = t["coefficients"]
    if not isinstance(table, Mapping):
        r.fail("aero.coefficients", f"expected a table, got {table!r}")
    coefficients = {
        name: _read_derivative(r, value, f"aero.coefficients.{name}",
                               COEFFICIENT_DIMENSIONS.get(name))
        for name, value in table.items()
    }
    units = {c.name: c.unit for c in controls}
    given = t.get("controls", {})
    if not isinstance(given, Mapping):
        r.fail("aero.controls", f"expected a table, got {given!r}")
    derivatives: dict[str, dict[str, float]] = {}
    for name, per_control in given.items():
        if not isinstance(per_control, Mapping):
            r.fail(f"aero.controls.{name}",
                   f"expected a table of derivatives, got {per_control!r}")
        dimension = CONTROL_UNIT_DIMENSIONS.get(units.get(name, ""))
        derivatives[name] = {
            key: _read_derivative(r, value, f"aero.controls.{name}.{key}", dimension)
            for key, value in per_control.items()
        }
    return LinearAero(
        geometry,
        coefficients,
        derivatives,
        known_controls=list(units),
        source=r.source,
    )


def python_models_refused() -> bool:
    """Whether Python aerodynamic models from outside symfd are refused: the environment
    variable ``SYMFD_NO_PYTHON_MODELS`` is set to anything but ``""`` or ``"0"``."""
    return os.environ.get(PYTHON_MODELS_ENV, "").strip() not in ("", "0")


@contextmanager
def no_python_models(refuse: bool = True) -> Iterator[None]:
    """Within the block, refuse (``refuse=True``) every Python aerodynamic model that is
    not part of the symfd package: aircraft files naming one raise AircraftError.

    Sets ``SYMFD_NO_PYTHON_MODELS=1`` for the block (worker processes started inside
    inherit it) and restores the previous value after it.
    """
    if not refuse:
        yield
        return
    previous = os.environ.get(PYTHON_MODELS_ENV)
    os.environ[PYTHON_MODELS_ENV] = "1"
    try:
        yield
    finally:
        if previous is None:
            del os.environ[PYTHON_MODELS_ENV]
        else:
            os.environ[PYTHON_MODELS_ENV] = previous


def _import_model(r: _Reader, spec: Any, base: Path | None) -> Any:
    """The class named ``"module:Class"``: a module of ``symfd.aircraft``, or the file
    ``<base>/<module with dots as folders>.py`` next to the aircraft file."""
    spec = r.string(spec, "aero.model")
    module_name, sep, class_name = spec.partition(":")
    parts = module_name.split(".")
    if not (sep and class_name.isidentifier() and all(p.isidentifier() for p in parts)):
        r.fail("aero.model", f"expected 'module:Class' (dotted identifiers), got {spec!r}")
    if module_name.startswith(_PACKAGE_MODELS):
        module = _import_package_module(r, module_name, spec)
    else:
        module = _import_file_module(r, parts, spec, base)
    cls = getattr(module, class_name, None)
    if cls is None:
        r.fail("aero.model", f"module {module_name!r} has no class {class_name!r}")
    if not (isinstance(cls, type) and callable(getattr(cls, "evaluate", None))):
        r.fail("aero.model", f"expected a class with a method evaluate(inp), got {spec!r}")
    return cls


def _import_package_module(r: _Reader, module_name: str, spec: str) -> Any:
    try:
        return importlib.import_module(module_name)
    except ImportError as exc:
        r.fail("aero.model", f"cannot import module {module_name!r} of {spec!r}: {exc}")


def _import_file_module(r: _Reader, parts: list[str], spec: str, base: Path | None) -> Any:
    """Run the model's file, found relative to the aircraft file (never on sys.path)."""
    if python_models_refused():
        r.fail("aero.model", f"Python model {spec!r} refused (--no-python-models or "
               f"{PYTHON_MODELS_ENV}=1); expected kind = \"linear\" or a model of "
               f"{_PACKAGE_MODELS}*")
    if base is None:
        r.fail("aero.model", f"cannot import module {'.'.join(parts)!r} of {spec!r}: "
               "expected an aircraft file to resolve it against, got text")
    root = base.resolve()
    path = root.joinpath(*parts).with_suffix(".py")
    if not path.is_file() or not path.resolve().is_relative_to(root):
        r.fail("aero.model", f"cannot import module {'.'.join(parts)!r} of {spec!r}: "
               f"expected the file {path} next to the aircraft file")
    path = path.resolve()
    stat = path.stat()
    key = hashlib.sha256(f"{path}|{stat.st_mtime_ns}|{stat.st_size}".encode()).hexdigest()
    name = f"_symfd_aero_{key[:16]}_{parts[-1]}"
    if name in sys.modules:
        return sys.modules[name]
    loader_spec = importlib.util.spec_from_file_location(name, path)
    if loader_spec is None or loader_spec.loader is None:
        r.fail("aero.model", f"cannot load {path} as a Python module")
    module = importlib.util.module_from_spec(loader_spec)
    sys.modules[name] = module
    try:
        loader_spec.loader.exec_module(module)
    except Exception as exc:  # the user's code: any failure becomes one line
        del sys.modules[name]
        r.fail("aero.model", f"running {path} failed: {type(exc).__name__}: {exc}")
    return module


def _read_python_aero(
    r: _Reader,
    t: Mapping[str, Any],
    geometry: Geometry,
    controls: Sequence[Control],
    settings: Sequence[Setting],
) -> Any:
    r.table(t, "aero", required=("kind", "model"), optional=("parameters",))
    cls = _import_model(r, t["model"], r.base)
    parameters = r.numbers(t.get("parameters", {}), "aero.parameters")
    try:
        model = cls(geometry, parameters)
    except AircraftError as exc:
        r.fail("aero.model", f"building {t['model']!r} failed: {exc}")
    if not callable(getattr(model, "evaluate", None)):
        r.fail("aero.model", f"expected a class with a method evaluate(inp), got {t['model']!r}")
    _check_required_names(r, model, "controls", [c.name for c in controls])
    _check_required_names(r, model, "settings", [s.name for s in settings])
    return model


def _check_required_names(r: _Reader, model: Any, kind: str, declared: list[str]) -> None:
    required = getattr(model, f"required_{kind}", ())
    missing = [n for n in required if n not in declared]
    if missing:
        r.fail(
            kind,
            f"the aero model {type(model).__name__} needs {kind} {list(required)}; "
            f"expected them declared, missing {missing}",
        )


def _read_aero(
    r: _Reader,
    data: Any,
    geometry: Geometry,
    controls: Sequence[Control],
    settings: Sequence[Setting],
    propulsion: Any = None,
) -> Any:
    if not isinstance(data, Mapping):
        r.fail("aero", f"expected a table, got {data!r}")
    if "kind" not in data:
        r.fail("aero.kind", f"missing required field; expected one of {AERO_KINDS}")
    kind = data["kind"]
    if kind == "linear":
        return _read_linear_aero(r, data, geometry, controls)
    if kind == "python":
        return _read_python_aero(r, data, geometry, controls, settings)
    if kind == "tables":
        return read_table_aero(data, r.fail, geometry, controls, settings, _folder(r))
    if kind == "jsbsim":
        from symfd.jsbsim.tomlfile import read_jsbsim_aero

        names = [c.name for c in controls] + [s.name for s in settings]
        return read_jsbsim_aero(data, r.fail, geometry, names, r.source, propulsion)
    r.fail("aero.kind", f"unknown aero model kind {kind!r}; expected one of {AERO_KINDS}")


def _read_trim(r: _Reader, data: Any, controls: Sequence[Control]
               ) -> tuple[tuple[str, ...] | None, dict[str, float]]:
    t = r.table(data, "trim", optional=("effectors", "reference_altitude",
                                        "reference_airspeed"))
    effectors = r.array(t.get("effectors", []), "trim.effectors")
    names = [c.name for c in controls]
    known = set(names)
    for e in effectors:
        if e not in known:
            r.fail("trim.effectors", f"expected names of declared controls {names}, got {e!r}")
    reference = {}
    if "reference_altitude" in t:
        reference["altitude"] = r.quantity(t["reference_altitude"], "trim.reference_altitude",
                                           "length")
    if "reference_airspeed" in t:
        reference["airspeed"] = r.quantity(t["reference_airspeed"], "trim.reference_airspeed",
                                           "speed", positive=True)
    return (tuple(effectors) if "effectors" in t else None), reference


def _read_limit(r: _Reader, value: Any, name: str) -> tuple[float, float]:
    field = f"limits.{name}"
    dimension = LIMIT_QUANTITIES[name]
    bounds = r.array(value, field, length=2)
    lo, hi = (r.quantity(v, field, dimension) for v in bounds)
    unit = DIMENSION_SI_UNITS[dimension]
    if not lo < hi:
        r.fail(
            field,
            f"expected [min, max] with min < max, got {bounds!r} (= [{lo!r}, {hi!r}] {unit})",
        )
    return lo, hi


def _read_limits(r: _Reader, data: Any) -> dict[str, tuple[float, float]]:
    t = r.table(data, "limits", optional=tuple(LIMIT_QUANTITIES))
    return {name: _read_limit(r, value, name) for name, value in t.items()}


def _read_handling_qualities(r: _Reader, data: Any) -> dict[str, str]:
    """``[handling_qualities]``: ``class`` (I, II, II-C, II-L, III, IV) and ``category`` (A-C)."""
    from symfd.aircraft.flying_qualities import check_class_category
    from symfd.errors import HandlingQualitiesError

    t = r.table(data, "handling_qualities", required=("class", "category"))
    hq_class = r.string(t["class"], "handling_qualities.class")
    category = r.string(t["category"], "handling_qualities.category")
    try:
        check_class_category(hq_class, category)
    except HandlingQualitiesError as err:
        r.fail("handling_qualities", str(err))
    return {"class": hq_class, "category": category}


# --- entry points ----------------------------------------------------------------------------


def parse_aircraft(
    data: Mapping[str, Any], source: str = "<memory>", base: Path | None = None
) -> Aircraft:
    """Build an :class:`Aircraft` from the parsed TOML document ``data``.

    Parameters
    ----------
    data : the document as returned by ``tomllib.loads``
    source : file name for error messages and :attr:`Aircraft.source`
    base : the folder a ``kind = "python"`` model's module is resolved in (the
        aircraft file's folder); None: only models of ``symfd.aircraft``

    Raises
    ------
    AircraftError
        Any problem with the content (see the module docstring).
    """
    r = _Reader(source, base)
    r.table(
        data,
        "",
        required=_REQUIRED_SECTIONS,
        optional=("settings", "propulsion", "trim", "limits", "handling_qualities",
                  "environment", "actuators"),
    )
    name, description = _read_header(r, data["aircraft"])
    mass, inertia, triangle = _read_mass(r, data["mass"])
    geometry = _read_geometry(r, data["geometry"])
    controls = _read_controls(r, data["controls"])
    settings = _read_settings(r, data.get("settings", []))
    propulsion = (
        _read_propulsion(r, data["propulsion"], controls, geometry, settings)
        if "propulsion" in data else None
    )
    aero = _read_aero(r, data["aero"], geometry, controls, settings, propulsion)
    trim, reference = _read_trim(r, data.get("trim", {}), controls)
    limits = _read_limits(r, data.get("limits", {}))
    handling = (_read_handling_qualities(r, data["handling_qualities"])
                if "handling_qualities" in data else {})
    return Aircraft(
        name=name,
        mass=mass,
        inertia=inertia,
        geometry=geometry,
        controls=controls,
        settings=settings,
        aero=aero,
        propulsion=propulsion,
        trim_effectors=trim,
        source=source,
        description=description,
        limits=limits,
        reference_condition=reference,
        handling_qualities=handling,
        environment=read_environment(data.get("environment", {}), r.fail),
        actuators=read_actuators(data.get("actuators", []), r.fail, controls),
        triangle_inequality=triangle,
    )


def loads_aircraft(text: str, source: str = "<string>", base: Path | None = None) -> Aircraft:
    """Build an :class:`Aircraft` from the text of a TOML aircraft file (``base``: see
    :func:`parse_aircraft`).

    Raises
    ------
    AircraftError
        Invalid TOML or invalid content.
    """
    return parse_aircraft(parse_toml(text, source, AircraftError), source, base)


def _data_dir() -> Any:
    return resources.files(_DATA_PACKAGE) / _DATA_DIR


def builtin_aircraft() -> tuple[str, ...]:
    """Names of the built-in aircraft (files ``symfd/data/<name>.toml``)."""
    names = (
        entry.name[: -len(".toml")]
        for entry in _data_dir().iterdir()
        if entry.name.endswith(".toml")
    )
    return tuple(sorted(names))


def _looks_like_path(name_or_path: str | os.PathLike[str]) -> bool:
    if isinstance(name_or_path, os.PathLike):
        return True
    return name_or_path.endswith(".toml") or "/" in name_or_path or os.sep in name_or_path


def _is_jsbsim(name_or_path: str | os.PathLike[str]) -> bool:
    """A JSBSim aircraft: ``jsbsim:NAME`` or the path of an ``.xml`` file."""
    text = os.fspath(name_or_path)
    return text.startswith("jsbsim:") or text.lower().endswith(".xml")


def load_aircraft(name_or_path: str | os.PathLike[str]) -> Aircraft:
    """Load a built-in aircraft by name, or an aircraft file by path.

    Parameters
    ----------
    name_or_path : a name from :func:`builtin_aircraft` (e.g. ``"bizjet"``), or the
        path of a TOML file (a ``Path``, or a string containing ``/`` or ending in
        ``.toml``), or a JSBSim aircraft: the path of its ``.xml`` file or
        ``jsbsim:NAME`` for one of the installed jsbsim package
        (:func:`symfd.jsbsim.import_jsbsim`)

    Returns
    -------
    Aircraft

    Raises
    ------
    AircraftError
        Unknown built-in name (the message lists the built-in names), missing
        file, invalid TOML, or invalid content.
    """
    if _is_jsbsim(name_or_path):
        from symfd.jsbsim import import_jsbsim  # symfd.jsbsim imports this package

        return import_jsbsim(name_or_path).aircraft
    if _looks_like_path(name_or_path):
        path = Path(name_or_path)
        if not path.is_file():
            raise AircraftError(
                f"{path}: no such aircraft file; expected an existing TOML file or a built-in "
                f"name among {list(builtin_aircraft())}"
            )
        size = path.stat().st_size
        if size > MAX_FILE_BYTES:
            raise AircraftError(f"{path}: expected an aircraft file of at most {MAX_FILE_BYTES} "
                                f"bytes, got {size}")
        return loads_aircraft(read_text(path, AircraftError, "aircraft file"), str(path),
                              path.parent)
    names = builtin_aircraft()
    if name_or_path not in names:
        raise AircraftError(
            f"unknown built-in aircraft {name_or_path!r}; expected one of {list(names)} "
            "or the path of a .toml file"
        )
    resource = _data_dir() / f"{name_or_path}.toml"
    return loads_aircraft(read_text(resource, AircraftError, "aircraft file"), str(resource))
