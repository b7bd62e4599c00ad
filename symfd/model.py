"""Models: named states, inputs, parameters and outputs, and their CasADi functions.

A :class:`Model` is the one source of the names, units and frames of its
variables: error messages, reports, time series and generated C headers all
read them from here. Its dynamics ``f(x, u, p) -> xdot`` and outputs
``h(x, u, p) -> y`` are named ``casadi.Function`` objects with named inputs and
outputs, so they evaluate on CasADi symbols (for trim, linearization, optimal
control and code generation) and on numbers alike.
"""

from __future__ import annotations

import hashlib
import math
from collections.abc import Callable, Hashable, Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import TYPE_CHECKING, Any, ClassVar, TypeAlias, TypeVar

import casadi as ca
import numpy as np
import numpy.typing as npt

from symfd import backend as bk
from symfd.errors import ModelError, SymfdError
from symfd.units import display

if TYPE_CHECKING:
    from symfd.aircraft import Aircraft
    from symfd.atmosphere import Atmosphere
    from symfd.eom.attitude_forms import AttitudeForm

T = TypeVar("T")

Array: TypeAlias = np.ndarray
"""A numpy array; spelled so in :class:`Model`, whose ``np`` property hides numpy there."""



@dataclass(frozen=True)
class Variable:
    """One named scalar of a model.

    Attributes
    ----------
    name : identifier, e.g. ``theta``
    unit : SI unit, e.g. ``rad``, ``m/s``, ``-``
    description : meaning and sign convention
    frame : frame whose component it is, if any (``body``, ``NED``, ...)
    """

    name: str
    unit: str
    description: str
    frame: str = ""

    def label(self) -> str:
        """``name [unit]``, for tables and axis labels."""
        return f"{self.name} [{self.unit}]"


@dataclass(frozen=True)
class VariableSet:
    """An ordered set of variables with name lookup.

    Parameters
    ----------
    kind : what the variables are ('state', 'input', 'parameter', 'output'); used
        in error messages
    variables : the variables in vector order
    """

    kind: str
    variables: tuple[Variable, ...]
    _names: tuple[str, ...] = field(init=False, repr=False, compare=False)
    _index: dict[str, int] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "variables", tuple(self.variables))
        names = [v.name for v in self.variables]
        object.__setattr__(self, "_names", tuple(names))
        object.__setattr__(self, "_index", {n: i for i, n in enumerate(names)})
        dupes = sorted({n for n in names if names.count(n) > 1})
        if dupes:
            raise ModelError(f"duplicate {self.kind} names: {', '.join(dupes)}")

    def __len__(self) -> int:
        return len(self.variables)

    def __iter__(self) -> Iterator[Variable]:
        return iter(self.variables)

    def __getitem__(self, name: str) -> Variable:
        return self.variables[self.index(name)]

    def __contains__(self, name: object) -> bool:
        return name in self._index

    @property
    def names(self) -> list[str]:
        """Names in vector order."""
        return list(self._names)

    def index(self, name: str) -> int:
        """Position of ``name`` in the vector; :class:`ModelError` for an unknown name."""
        try:
            return self._index[name]
        except (KeyError, TypeError):
            pass
        raise ModelError(f"unknown {self.kind} {name!r}: expected one of "
                         f"{', '.join(self.names) or '(none)'}")

    def vector(self, values: Mapping[str, float] | None = None,
               base: npt.ArrayLike | None = None) -> np.ndarray:
        """A numeric vector from ``base`` (default zeros) with named entries replaced."""
        out = np.zeros(len(self)) if base is None else np.array(base, dtype=float).ravel()
        if out.shape != (len(self),):
            raise ModelError(f"expected {len(self)} {self.kind} values "
                             f"({', '.join(self.names)}), got {out.size}")
        for name, value in (values or {}).items():
            out[self.index(name)] = value
        return out

    def as_dict(self, vector: Any) -> dict[str, Any]:
        """Name -> entry of a vector (numeric entries become floats)."""
        v = check_size(vector, len(self), self.kind, self.names)
        if bk.is_symbolic(v):
            return {n: v[i] for i, n in enumerate(self.names)}
        arr = bk.to_numpy(v).ravel()
        return {n: float(arr[i]) for i, n in enumerate(self.names)}


@dataclass(frozen=True)
class OutputBound:
    """``lower <= output <= upper`` on a named model quantity (equality if they are equal).

    The one bound type: trim output constraints and optimal-control path
    constraints are its kinds, which differ only in the error they raise for bad
    bounds and in whether both sides may be infinite. Values are SI.

    Raises
    ------
    SymfdError
        (the kind's :attr:`error`) a bound that is not a number, NaN, lower > upper,
        or no finite side where one is required.
    """

    output: str
    lower: float = -math.inf
    upper: float = math.inf

    error: ClassVar[type[SymfdError]] = ModelError
    """The exception type for bad bounds."""
    what: ClassVar[str] = "bound"
    """What the bound is, in error messages."""
    needs_finite_side: ClassVar[bool] = False
    """Whether at least one side must be finite."""

    def __post_init__(self) -> None:
        lo, hi = self._number(self.lower), self._number(self.upper)
        unbounded = self.needs_finite_side and lo == -math.inf and hi == math.inf
        if math.isnan(lo) or math.isnan(hi) or lo > hi or unbounded:
            finite = ", at least one finite" if self.needs_finite_side else ""
            raise self.error(f"{self.what} on {self.output!r}: bounds [{self.lower!r}, "
                             f"{self.upper!r}]: expected lower <= upper{finite}")
        object.__setattr__(self, "lower", lo)
        object.__setattr__(self, "upper", hi)

    def _number(self, value: Any) -> float:
        try:
            return float(value)
        except (TypeError, ValueError):
            raise self.error(f"{self.what} on {self.output!r}: bound {value!r}: expected a "
                             "number") from None

    def describe(self, unit: str = "") -> str:
        """``lower <= output <= upper [unit]``, infinite sides left out, angles in degrees."""
        lo, shown = display(self.lower, unit)
        hi, _ = display(self.upper, unit)
        suffix = "" if shown in ("", "-") else f" {shown}"
        if self.lower == -math.inf:
            return f"{self.output} <= {hi:.6g}{suffix}"
        if self.upper == math.inf:
            return f"{self.output} >= {lo:.6g}{suffix}"
        return f"{lo:.6g} <= {self.output} <= {hi:.6g}{suffix}"


def check_size(vector: Any, n: int, kind: str, names: Sequence[str]) -> Any:
    """Return ``vector`` if it has ``n`` entries, else raise a ModelError naming them."""
    size = vector.numel() if bk.is_casadi(vector) else np.size(vector)
    if size != n:
        raise ModelError(f"expected a {kind} vector of {n} entries ({', '.join(names)}), "
                         f"got {size}")
    return vector


@dataclass(frozen=True)
class ModelForm:
    """How a model was built: its Earth model, attitude form and atmosphere.

    Attributes
    ----------
    earth : the Earth model's name (``EarthModel.name``: 'flat', 'rotating',
        'point_mass', ...; an open set, so that a new Earth model is its own file);
        'none' for a model not built by :mod:`symfd.eom`
    attitude : the attitude form of a 6-DOF model (its ``name`` is 'euler',
        'quaternion' or 'dcm'); None for a point-mass or hand-built model
    atmosphere : the atmosphere model, if any
    gravity : the gravity model of a flat-Earth model ('constant', 'inverse_square')
    settings : the aircraft's configuration settings the model was built with
    """

    earth: str = "none"
    attitude: AttitudeForm | None = None
    atmosphere: Atmosphere | None = None
    gravity: str | None = None
    settings: Mapping[str, float] = field(default_factory=dict)

    def __post_init__(self) -> None:
        object.__setattr__(self, "settings", MappingProxyType(dict(self.settings)))

    @property
    def attitude_name(self) -> str:
        """Name of the attitude form ('euler', 'quaternion', 'dcm'), 'none' without one."""
        return self.attitude.name if self.attitude is not None else "none"


@dataclass(frozen=True)
class ModelRecipe:
    """The arguments of :func:`symfd.eom.build_model` that rebuild a model in another process.

    Attributes
    ----------
    aircraft : the aircraft's source (built-in name or file path)
    attitude, earth, atmosphere, gravity, name : as given to ``build_model``
    settings : configuration settings, or None for the aircraft's defaults
    parameters : model parameters changed from their defaults, name -> value [SI]
    """

    aircraft: str
    attitude: str = "euler"
    earth: str = "flat"
    atmosphere: Any = None
    settings: Mapping[str, float] | None = None
    gravity: str = "constant"
    name: str | None = None
    parameters: Mapping[str, float] | None = None

    def arguments(self) -> dict[str, Any]:
        """Keyword arguments of ``build_model`` (picklable)."""
        return {"aircraft": self.aircraft, "attitude": self.attitude, "earth": self.earth,
                "atmosphere": self.atmosphere, "gravity": self.gravity, "name": self.name,
                "settings": None if self.settings is None else dict(self.settings),
                "parameters": None if self.parameters is None else dict(self.parameters)}


@dataclass(frozen=True, eq=False)
class Model:
    """A dynamic system with named variables and CasADi functions.

    Attributes
    ----------
    name : model name; generated functions and C code are named after it
    states, inputs, parameters, outputs : the named variables
    x, u, p : the SX symbols of states, inputs and parameters
    xdot, y : SX expressions of the state derivative and the outputs
    default_parameters : numeric parameter vector [SI]
    description : one line on what the model is
    aircraft : the aircraft the model was built from (its control roles, limits and
        reference data), or None for a hand-built model
    form : the Earth model, attitude form, atmosphere and settings it was built with
    recipe : how to rebuild it in another process (None if its aircraft is not a
        built-in or a file)
    checks : functions ``(x, u, p) -> None`` run on numeric evaluation that
        raise a symfd error for input the model is not valid for

    Objects derived from the model (its CasADi functions, compiled trim problems,
    linearization functions) are built once and kept in the model's cache
    (:meth:`cached`), not in its attributes.
    """

    name: str
    states: VariableSet
    inputs: VariableSet
    parameters: VariableSet
    outputs: VariableSet
    x: Any
    u: Any
    p: Any
    xdot: Any
    y: Any
    default_parameters: Array
    description: str = ""
    aircraft: Aircraft | None = None
    form: ModelForm = field(default_factory=ModelForm)
    recipe: ModelRecipe | None = None
    checks: tuple[Callable[[Array, Array, Array], None], ...] = ()
    _cache: dict[Hashable, Any] = field(default_factory=dict, init=False, repr=False)

    def __post_init__(self) -> None:
        for kind, vs, sym in (("state", self.states, self.x), ("input", self.inputs, self.u),
                              ("parameter", self.parameters, self.p)):
            if sym.numel() != len(vs):
                raise ModelError(f"model {self.name!r}: {len(vs)} {kind} names for a "
                                 f"{sym.numel()}-vector")
        if self.xdot.numel() != len(self.states) or self.y.numel() != len(self.outputs):
            raise ModelError(f"model {self.name!r}: expressions do not match the names")
        object.__setattr__(self, "default_parameters",
                           self.parameters.vector(base=self.default_parameters))

    @property
    def nx(self) -> int:
        """Number of states."""
        return len(self.states)

    @property
    def nu(self) -> int:
        """Number of inputs."""
        return len(self.inputs)

    @property
    def np(self) -> int:
        """Number of parameters."""
        return len(self.parameters)

    @property
    def ny(self) -> int:
        """Number of outputs."""
        return len(self.outputs)

    @property
    def f(self) -> ca.Function:
        """``<name>_dynamics(x, u, p) -> xdot``."""
        return self._function("dynamics", self.xdot, "xdot")

    @property
    def h(self) -> ca.Function:
        """``<name>_outputs(x, u, p) -> y``."""
        return self._function("outputs", self.y, "y")

    def cached(self, key: Hashable, build: Callable[[], T]) -> T:
        """The object cached under ``key``, built by ``build()`` on first use.

        For objects derived from the model alone (the model is immutable); ``key``
        names what is cached, e.g. ``("trim_problem", structure)``.
        """
        if key not in self._cache:
            self._cache[key] = build()
        return self._cache[key]

    def _function(self, suffix: str, expr: Any, out: str) -> ca.Function:
        return self.cached(("function", suffix), lambda: ca.Function(
            f"{self.name}_{suffix}", [self.x, self.u, self.p], [expr], ["x", "u", "p"], [out]))

    def parameter_vector(self, **values: float) -> Array:
        """The default parameters with named entries replaced (SI units)."""
        return self.parameters.vector(values, base=self.default_parameters)

    def input_bounds(self) -> tuple[Array, Array]:
        """Input bounds from the aircraft: control limits, and envelope limits for inputs
        that are limited outputs too (the point-mass alpha); unbounded otherwise [SI]."""
        lo, hi = np.full(self.nu, -np.inf), np.full(self.nu, np.inf)
        if self.aircraft is None:
            return lo, hi
        limits, controls = self.aircraft.limits, self.aircraft.control_names
        for i, name in enumerate(self.inputs.names):
            if name in controls:
                c = self.aircraft.control(name)
                lo[i], hi[i] = c.min, c.max
            elif name in limits:
                lo[i], hi[i] = limits[name]
        return lo, hi

    def _prepare(self, x: Any, u: Any, p: Any) -> tuple[Any, Any, Any]:
        p = self.default_parameters if p is None else p
        x = check_size(x, self.nx, "state", self.states.names)
        u = check_size(u, self.nu, "input", self.inputs.names)
        p = check_size(p, self.np, "parameter", self.parameters.names)
        if not bk.is_symbolic(x, u, p):
            xn, un, pn = (bk.to_numpy(v).ravel().astype(float) for v in (x, u, p))
            for name, vec in (("state", xn), ("input", un), ("parameter", pn)):
                if not np.all(np.isfinite(vec)):
                    names = self.states if name == "state" else (
                        self.inputs if name == "input" else self.parameters)
                    bad = [names.names[i] for i in np.flatnonzero(~np.isfinite(vec))]
                    raise ModelError(f"non-finite {name} value(s) for {', '.join(bad)}")
            for check in self.checks:
                check(xn, un, pn)
            return xn, un, pn
        return x, u, p

    def checked_point(self, x: Any, u: Any, p: Any = None) -> tuple[Array, Array, Array]:
        """``(x, u, p)`` as float vectors, validated as in every numeric model call.

        Raises
        ------
        ModelError
            for a wrong size, a non-finite or unphysical value, or a symbolic entry
        """
        x, u, p = self._prepare(x, u, p)
        if bk.is_symbolic(x, u, p):
            raise ModelError("expected a numeric operating point, got a symbolic x, u or p")
        return x, u, p

    def _call(self, fun: ca.Function, x: Any, u: Any, p: Any) -> Any:
        x, u, p = self._prepare(x, u, p)
        out = fun(x, u, p)
        return out if bk.is_symbolic(out) else np.array(out.full()).ravel()

    def dynamics(self, x: Any, u: Any, p: Any = None) -> Any:
        """``xdot = f(x, u, p)``; numeric input is validated, numpy comes back for numbers."""
        return self._call(self.f, x, u, p)

    def output(self, x: Any, u: Any, p: Any = None) -> Any:
        """``y = h(x, u, p)``; numeric input is validated, numpy comes back for numbers."""
        return self._call(self.h, x, u, p)

    def output_dict(self, x: Any, u: Any, p: Any = None) -> dict[str, Any]:
        """Outputs by name."""
        return self.outputs.as_dict(self.output(x, u, p))

    def state_vector(self, values: Mapping[str, float] | None = None, **kw: float) -> Array:
        """A state vector from names (missing states are zero)."""
        return self.states.vector({**(values or {}), **kw})

    def input_vector(self, values: Mapping[str, float] | None = None, **kw: float) -> Array:
        """An input vector from names (missing inputs are zero)."""
        return self.inputs.vector({**(values or {}), **kw})

    def hash(self) -> str:
        """A hash of the model's equations and names (SHA-256 of their serialisation)."""
        text = "\n".join([self.name, *self.states.names, *self.inputs.names,
                          *self.parameters.names, *self.outputs.names,
                          self.f.serialize(), self.h.serialize()])
        return hashlib.sha256(text.encode()).hexdigest()


def symbols(variables: Iterable[Variable]) -> tuple[Any, dict[str, Any]]:
    """An SX column of one symbol per variable and a name -> symbol map."""
    syms = [ca.SX.sym(v.name) for v in variables]
    return (ca.vertcat(*syms) if syms else ca.SX(0, 1)), {
        v.name: s for v, s in zip(variables, syms, strict=True)}
