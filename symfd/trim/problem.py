"""The trim NLP: compiled once per model and structure, solved for many conditions.

Decision variables are the free states and inputs (scaled by unit); the held
variables, the equation targets and the model parameters are NLP parameters.
Equations are scaled to dimensionless form so that the solver tolerance means
the same everywhere (accelerations by g0, speeds by 100 m/s, angles and
angular rates as they are). Derivatives are exact (CasADi AD).

Solvers:

- ``ipopt``: the robust path, default of :meth:`TrimProblem.solve` (``casadi.nlpsol('ipopt')``,
  exact Hessian);
- ``newton``: Newton's method with the exact Jacobian on square problems (fast path;
  one compiled step function per iteration);
- ``sqp``: CasADi's ``sqpmethod`` with ``qrqp`` (fast path, any shape);
- ``auto``: the fast path first, Ipopt if it fails or leaves the bounds (the default of
  :func:`symfd.trim`).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, ClassVar

import casadi as ca
import numpy as np

from symfd.aircraft import Control
from symfd.airpath import true_airspeed_from_calibrated
from symfd.atmosphere import Atmosphere
from symfd.attitude import euler_rates_from_body_rates
from symfd.compiled import BufferedFunction
from symfd.eom.loads import STANDARD_GRAVITY
from symfd.errors import TrimError, TrimSpecError
from symfd.model import Model
from symfd.trim.description import (
    DescribedEquation,
    ParameterLayout,
    TrimDescription,
    TrimVariable,
)
from symfd.trim.result import TrimResult
from symfd.trim.spec import (
    OutputConstraint,
    Structure,
    TrimSpec,
    relative_rates,
    structure,
    variable_names,
)
from symfd.trim.vocabulary import (
    EquationKind,
    TargetKind,
    TrimEquation,
    UnknownKind,
    held_value,
    target_value,
)
from symfd.units import unit_scale

SOLVERS = ("ipopt", "newton", "sqp", "auto")
RESIDUAL_TOL = 1e-10
"""Largest scaled equation residual accepted as trimmed."""
BOUND_TOL = 1e-9
ACTIVE_TOL = 1e-6
NEWTON_TOL = 1e-13
"""Largest scaled residual at which Newton's method stops."""
NEWTON_MAX_ITER = 30
"""Newton steps after which the iteration fails."""


@dataclass(frozen=True)
class Equation:
    """One compiled trim equation: ``(expr - target) / scale = 0``.

    Attributes
    ----------
    definition : the equation's kind, argument and target (the vocabulary)
    expr : its left-hand side (SX, of the NLP's variables and parameters)
    scale : what the residual is divided by
    unit : the unit of the residual before scaling
    """

    definition: TrimEquation
    expr: Any
    scale: float
    unit: str

    @property
    def name(self) -> str:
        """Display name (``u_dot``, ``airspeed``, ``constraint:h``)."""
        return self.definition.name

    @property
    def kind(self) -> EquationKind:
        """What the left-hand side is."""
        return self.definition.kind

    @property
    def target_kind(self) -> TargetKind:
        """What the right-hand side is."""
        return self.definition.target

    @property
    def target(self) -> str:
        """The target kind's lower-case name (``"zero"``, ``"turn_rate"``), and
        ``"constraint:<output>"`` for an equality output constraint."""
        return self.name if self.target_kind is TargetKind.CONSTRAINT else self.target_kind.key


def _rate_unit(unit: str) -> str:
    """Unit of a time derivative: m/s -> m/s^2, rad/s -> rad/s^2, m -> m/s."""
    return unit[:-2] + "/s^2" if unit.endswith("/s") else f"{unit}/s"


def _rate_scale(unit: str) -> float:
    """Scale of a state derivative from the state's unit (accelerations by g0)."""
    return {"m/s": STANDARD_GRAVITY, "m": 100.0}.get(unit, 1.0)


def controls_by_name(model: Model) -> dict[str, Control]:
    """The model's aircraft controls by name (none for a model without an aircraft)."""
    aircraft = model.aircraft
    return {} if aircraft is None else {c.name: c for c in aircraft.controls}


class _Newton:
    """Newton's method on the square trim equations, one compiled step per iteration.

    The step (:meth:`TrimProblem._newton_step`) solves with the exact Jacobian;
    the iteration stops when the largest scaled residual is at most
    :data:`NEWTON_TOL`, and fails after :data:`NEWTON_MAX_ITER` steps or on a
    non-finite residual. Called and queried like a rootfinder: ``(z,) = newton(z0, p)``,
    ``newton.stats()``.
    """

    def __init__(self, step: BufferedFunction) -> None:
        self.step = step
        self._stats: dict[str, Any] = {}

    def __call__(self, z0: np.ndarray, params: np.ndarray) -> list[np.ndarray]:
        z = np.asarray(z0, dtype=float)
        status = "max_iteration_reached"
        for k in range(NEWTON_MAX_ITER + 1):
            z_next, residual = self.step(z, params)
            if residual[0] <= NEWTON_TOL:
                self._stats = {"success": True, "return_status": "success", "iter_count": k}
                return [z]
            if not math.isfinite(residual[0]):
                status = "non-finite residual"
                break
            z = z_next
        self._stats = {"success": False, "return_status": status, "iter_count": k}
        return [z]

    def stats(self) -> dict[str, Any]:
        """Success, status and steps of the last call."""
        return self._stats


class TrimProblem:
    """A trim NLP for ``model`` with the structure of ``spec`` (see module docstring).

    Build it once and call :meth:`solve` with specs of the same structure and
    any condition; ``TrimProblem.builds`` counts constructions.
    """

    builds: ClassVar[int] = 0

    def __init__(self, model: Model, spec: TrimSpec) -> None:
        TrimProblem.builds += 1
        self.model = model
        self.structure: Structure = structure(model, spec)
        st = self.structure
        if len(st.free) < len(st.equations):
            raise TrimSpecError(
                f"over-determined trim: {len(st.equations)} equations "
                f"({', '.join(st.equation_names)}) for {len(st.free)} unknowns "
                f"({', '.join(st.free)}); free a variable (free=[...]) or drop a condition "
                "(e.g. free=['gamma'])")
        self.spec_template = spec
        self._build()

    # ------------------------------------------------------------------ build
    def _build(self) -> None:
        model, st = self.model, self.structure
        names = variable_names(model)
        self.units = {v.name: v.unit for v in (*model.states, *model.inputs)}
        self.var_scale = np.array([unit_scale(self.units[n]) for n in st.free])
        zs = ca.SX.sym("z", len(st.free))
        fixed = ca.SX.sym("held", len(st.fixed))
        pm = ca.SX.sym("p", model.np)
        by_name: dict[str, Any] = {}
        for i, n in enumerate(st.free):
            by_name[n] = zs[i] * self.var_scale[i]
        for i, n in enumerate(st.fixed):
            by_name[n] = fixed[i]
        x = ca.vertcat(*[by_name[n] for n in model.states.names])
        u = ca.vertcat(*[by_name[n] for n in model.inputs.names])
        xdot = model.f(x, u, pm)
        y = model.h(x, u, pm)
        ctx = _Context(model, x, u, xdot, y, pm)
        self.equations = [ctx.equation(n) for n in st.equations]
        targets = ca.SX.sym("target", len(self.equations))
        g_eq = ca.vertcat(*[(e.expr - targets[i]) / e.scale
                            for i, e in enumerate(self.equations)])
        self.inequalities = [*st.inequalities, *ctx.limit_constraints()]
        g_in = ca.vertcat(*[y[model.outputs.index(c.output)] for c in self.inequalities])
        self.params = ca.vertcat(fixed, targets, pm)
        self.n_eq = len(self.equations)
        self._equation_names = ([e.name for e in self.equations],
                                np.array([e.scale for e in self.equations], dtype=float))
        objective = ctx.objective(self.spec_template, st, by_name)
        self.nlp = {"x": zs, "p": self.params, "f": objective, "g": ca.vertcat(g_eq, g_in)}
        self._g_eq = ca.Function("trim_equations", [zs, self.params], [g_eq], ["z", "p"],
                                 ["g"])
        self._model_hash = model.hash()
        self._post = self._compiled(ca.Function(
            f"{model.name}_trim_point", [zs, self.params], [x, u, xdot, y, self.nlp["g"]],
            ["z", "p"], ["x", "u", "xdot", "y", "g"]))
        self.lbx, self.ubx = self._variable_bounds()
        self._bounds_phys = (self.lbx * self.var_scale, self.ubx * self.var_scale)
        self.lbg = np.concatenate([np.zeros(self.n_eq), [c.lower for c in self.inequalities]])
        self.ubg = np.concatenate([np.zeros(self.n_eq), [c.upper for c in self.inequalities]])
        self._solvers: dict[str, Any] = {}
        self._checked: set[tuple[Any, ...]] = set()  # spec signatures of this structure
        self._names = names
        self._free_index = np.array([names.index(n) for n in st.free], dtype=int)
        self._guesses: dict[str, BufferedFunction] = {}
        self._sound: BufferedFunction | None = None
        self._description = self._describe()

    def _newton_step(self, name: str) -> ca.Function:
        """``(z, p) -> (z - J(z)^-1 g(z), |g(z)|_inf)``: one Newton step on the equations.

        The residual is infinite where ``g`` is not finite (``fmax`` in the norm
        would drop a NaN).
        """
        z, p = self.nlp["x"], self.params
        g = self._g_eq(z, p)
        residual = ca.if_else(ca.fabs(ca.sum1(g)) < ca.inf, ca.norm_inf(g), ca.inf)
        return ca.Function(f"{name}_step", [z, p], [z - ca.solve(ca.jacobian(g, z), g),
                                                    residual],
                           ["z", "p"], ["z_next", "residual"])

    def _compiled(self, fun: ca.Function) -> BufferedFunction:
        """``fun`` for numeric calls: compiled C from the cache where possible."""
        return BufferedFunction(fun, self._model_hash)

    def _variable_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        controls = controls_by_name(self.model)
        own = {v.name for v in getattr(self.model.aircraft, "extra_states", ())}  # engines
        lo, hi = [], []
        for n in self.structure.free:
            if n in controls:
                c = controls[n]
                a, b = c.min, c.max
            elif n == "theta":
                a, b = -math.pi / 2 + 1e-3, math.pi / 2 - 1e-3
            elif n in ("phi", "psi"):
                a, b = -math.pi, math.pi
            elif self.units[n] == "-" and n not in own:  # quaternion and DCM entries
                a, b = -1.0 - 1e-9, 1.0 + 1e-9
            else:
                a, b = -math.inf, math.inf
            scale = unit_scale(self.units[n])
            lo.append(a / scale)
            hi.append(b / scale)
        return np.array(lo), np.array(hi)

    def _solver(self, kind: str) -> Any:
        if kind in self._solvers:
            return self._solvers[kind]
        name = f"{self.model.name}_trim_{kind}"
        solver: ca.Function | _Newton
        if kind == "ipopt":
            solver = ca.nlpsol(name, "ipopt", self.nlp, {
                "print_time": False, "ipopt.print_level": 0, "ipopt.sb": "yes",
                "ipopt.tol": 1e-12, "ipopt.acceptable_tol": 1e-10, "ipopt.max_iter": 300,
                "ipopt.bound_relax_factor": 0.0})
        elif kind == "newton":
            if not self.structure.square:
                raise TrimSpecError(f"the Newton solver needs a square problem; this one has "
                                    f"{len(self.structure.free)} unknowns for {self.n_eq} "
                                    "equations (use ipopt or sqp)")
            solver = _Newton(self._compiled(self._newton_step(name)))
        elif kind == "sqp":
            solver = ca.nlpsol(name, "sqpmethod", self.nlp, {
                "qpsol": "qrqp", "print_time": False, "print_header": False,
                "print_iteration": False, "print_status": False, "max_iter": 50,
                "tol_pr": 1e-12, "tol_du": 1e-10, "error_on_fail": False,
                "qpsol_options": {"print_iter": False, "print_header": False,
                                  "error_on_fail": False}})
        else:
            raise TrimSpecError(f"unknown trim solver {kind!r}: expected one of "
                                f"{', '.join(SOLVERS)}")
        self._solvers[kind] = solver
        return solver

    # ----------------------------------------------------------------- values
    def parameter_vector(self, spec: TrimSpec, p_model: Any = None) -> np.ndarray:
        """NLP parameters for ``spec``: held values, equation targets, model parameters."""
        atm = self.model.form.atmosphere  # symbolic altitudes are clamped
        if atm is not None and not atm.h_min <= spec.altitude <= atm.h_max:
            atm.check_altitude(spec.altitude)  # raises (out of range, or not a number)
        key = spec.signature()
        if key not in self._checked:
            if structure(self.model, spec) != self.structure:
                raise TrimSpecError("this spec has a different structure from the compiled "
                                    "trim problem; build a new TrimProblem for it")
            self._checked.add(key)
        pm = self.model.default_parameters if p_model is None else np.asarray(p_model, float)
        r_earth = self._r_earth(pm)
        held = [held_value(h, spec, r_earth) for h in self.structure.held]
        airspeed = self.true_airspeed(spec)
        targets = [target_value(e.definition, spec, airspeed) for e in self.equations]
        return np.concatenate([held, targets, pm]).astype(float)

    def _r_earth(self, pm: np.ndarray) -> float:
        names = self.model.parameters.names
        return float(pm[names.index("R_earth")]) if "R_earth" in names else 0.0

    def true_airspeed(self, spec: TrimSpec) -> float:
        """The true airspeed [m/s] of the spec's speed condition."""
        if spec.airspeed is not None:
            return float(spec.airspeed)
        atm = self._atmosphere("mach" if spec.mach is not None else "cas")
        if spec.mach is not None:
            (sound,) = self._speed_of_sound(np.array([spec.altitude]))
            return float(spec.mach * sound[0])
        if spec.cas is None:
            raise TrimSpecError("a trim needs one speed condition: expected airspeed, mach "
                                "or cas, got none")
        return true_airspeed_from_calibrated(spec.cas, atm, spec.altitude)

    def _atmosphere(self, condition: str) -> Atmosphere:
        """The model's atmosphere, which a ``condition`` (mach, cas) needs."""
        atm = self.model.form.atmosphere
        if atm is None:
            raise TrimSpecError(f"a {condition} condition needs a model with an atmosphere; "
                                f"{self.model.name} has none (give the airspeed)")
        return atm

    @property
    def _speed_of_sound(self) -> BufferedFunction:
        """``<model>_speed_of_sound(h) -> a`` of the model's atmosphere, as a Function."""
        if self._sound is None:
            h = ca.SX.sym("h")
            sound = self._atmosphere("mach").properties(h).speed_of_sound
            self._sound = self._compiled(ca.Function(
                f"{self.model.name}_speed_of_sound", [h], [sound], ["h"], ["a"]))
        return self._sound

    def _held_values(self, spec: TrimSpec, pm: np.ndarray) -> dict[str, float]:
        """Values of the held variables by name (the user's ``fix`` included)."""
        r_earth = self._r_earth(pm)
        return {h.name: held_value(h, spec, r_earth) for h in self.structure.held}

    def _target_values(self, spec: TrimSpec) -> dict[str, float]:
        """Right-hand sides of the equations, by target name (:attr:`Equation.target`)."""
        airspeed = self.true_airspeed(spec)
        return {e.target: target_value(e.definition, spec, airspeed) for e in self.equations}

    @property
    def description(self) -> TrimDescription:
        """The public description of the compiled NLP: variables, equations, layout."""
        return self._description

    def _describe(self) -> TrimDescription:
        st, model = self.structure, self.model
        kinds = {**{n: UnknownKind.STATE for n in model.states.names},
                 **{n: UnknownKind.INPUT for n in model.inputs.names}}
        variables = tuple(
            TrimVariable(n, kinds[n], self.units[n], float(self.var_scale[i]),
                         float(self._bounds_phys[0][i]), float(self._bounds_phys[1][i]))
            for i, n in enumerate(st.free))
        equations = tuple(DescribedEquation(e.definition, e.scale, e.unit)
                          for e in self.equations)
        n_held, n_eq = len(st.held), self.n_eq
        layout = ParameterLayout(held=slice(0, n_held), targets=slice(n_held, n_held + n_eq),
                                 model=slice(n_held + n_eq, n_held + n_eq + model.np))
        return TrimDescription(variables, st.held, equations, tuple(self.inequalities), layout,
                               tuple(model.parameters.names))

    # ------------------------------------------------------------------ solve
    def solve(self, spec: TrimSpec, guess: Any = None, solver: str = "ipopt",
              p_model: Any = None, raise_on_failure: bool = True) -> TrimResult:
        """Trim for ``spec``.

        Parameters
        ----------
        spec : the condition (same structure as the compiled one)
        guess : a TrimResult to warm-start from, a name -> value map, or None
            for the physical estimate
        solver : 'ipopt', 'newton', 'sqp' or 'auto'
        p_model : model parameter vector (default: the model's defaults)
        raise_on_failure : raise :class:`TrimError` (default) or return the
            result with ``success=False``
        """
        if solver not in SOLVERS:
            raise TrimSpecError(f"unknown trim solver {solver!r}: expected one of "
                                f"{', '.join(SOLVERS)}")
        params = self.parameter_vector(spec, p_model)
        z0 = self._guess_vector(spec, guess, params)
        if solver == "auto":
            fast = "newton" if self.structure.square else "sqp"
            result = self._run(fast, spec, z0, params)
            if not result.success:
                result = self._run("ipopt", spec, z0, params)
        else:
            result = self._run(solver, spec, z0, params)
        if not result.success and raise_on_failure:
            raise TrimError(self._failure_message(spec, result), result)
        return result

    def guess_vectors(self, spec: TrimSpec, params: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """State and input vectors of the physical estimate (:mod:`symfd.trim.guess`)."""
        from symfd.trim import guess as estimate

        fun = self._guesses.get(spec.maneuver)
        if fun is None:
            fun = self._compiled(estimate.guess_function(self, spec.maneuver))
            self._guesses[spec.maneuver] = fun
        x, u = fun(estimate.conditions(self, spec), params)
        return x, u

    def _guess_vector(self, spec: TrimSpec, guess: Any, params: np.ndarray) -> np.ndarray:
        if guess is None:
            x, u = self.guess_vectors(spec, params)
            return np.concatenate([x, u])[self._free_index] / self.var_scale
        if hasattr(guess, "states"):
            values = {**guess.states, **guess.inputs}
        else:
            x, u = self.guess_vectors(spec, params)
            values = {**dict(zip(self._names, map(float, np.concatenate([x, u])), strict=True)),
                      **guess}
        z = np.array([values[n] for n in self.structure.free], dtype=float)
        return z / self.var_scale

    def _run(self, kind: str, spec: TrimSpec, z0: np.ndarray, params: np.ndarray
             ) -> TrimResult:
        solver = self._solver(kind)
        start = time.perf_counter()
        if kind == "newton":
            (z,) = solver(z0, params)
            stats = solver.stats()
            status = stats.get("return_status", "unknown")
            ok = bool(stats.get("success", False))
        else:
            sol = solver(x0=z0, p=params, lbx=self.lbx, ubx=self.ubx, lbg=self.lbg,
                         ubg=self.ubg)
            z = np.array(sol["x"]).ravel()
            stats = solver.stats()
            status = stats.get("return_status", "unknown")
            ok = bool(stats.get("success", False))
        elapsed = time.perf_counter() - start
        return self._result(kind, spec, z, params, ok, status,
                            int(stats.get("iter_count", -1)), elapsed)

    def _result(self, kind: str, spec: TrimSpec, z: np.ndarray, params: np.ndarray,
                solver_ok: bool, status: str, iterations: int, elapsed: float) -> TrimResult:
        model = self.model
        pm = params[self._description.parameters.model]
        x, u, xdot, y, g = self._post(z, params)
        names, scales = self._equation_names
        g_eq = g[:self.n_eq]
        residuals = dict(zip(names, (g_eq * scales).tolist(), strict=True))
        messages = []
        if not solver_ok:
            messages.append(f"{kind} returned {status}")
        bad_eq = np.flatnonzero(~(np.abs(g_eq) <= RESIDUAL_TOL)).tolist()
        for i in bad_eq:
            e = self.equations[i]
            messages.append(f"{e.name} residual {g[i] * e.scale:.4g} {e.unit}")
        active = self._bound_report(z * self.var_scale, g[self.n_eq:], messages)
        success = solver_ok and not bad_eq and not any("outside" in m for m in messages)
        return TrimResult(
            model=model, spec=spec, x=x, u=u, p=pm,
            states=dict(zip(model.states.names, x.tolist(), strict=True)),
            inputs=dict(zip(model.inputs.names, u.tolist(), strict=True)),
            outputs=dict(zip(model.outputs.names, y.tolist(), strict=True)),
            residuals=residuals,
            state_derivatives=dict(zip(model.states.names, xdot.tolist(), strict=True)),
            success=success, solver=kind, status=status, iterations=iterations,
            time_s=elapsed, active=active, messages=messages)

    def _bound_report(self, values: np.ndarray, g_in: np.ndarray, messages: list[str]
                      ) -> list[str]:
        """Append violated bounds to ``messages``; return the active ones (vectorised)."""
        lo, hi = self._bounds_phys
        span = np.maximum(1.0, np.where(np.isfinite(lo), np.abs(lo), 1.0))
        out_x = (values < lo - BOUND_TOL * span) | (values > hi + BOUND_TOL * span)
        act_x = ~out_x & ((values <= lo + ACTIVE_TOL * span) | (values >= hi - ACTIVE_TOL * span))
        glo, ghi = self.lbg[self.n_eq:], self.ubg[self.n_eq:]
        out_g = (g_in < glo - BOUND_TOL) | (g_in > ghi + BOUND_TOL)
        act_g = ~out_g & ((g_in <= glo + ACTIVE_TOL) | (g_in >= ghi - ACTIVE_TOL))
        active: list[str] = []
        if out_x.any() or act_x.any():
            for i in np.flatnonzero(out_x | act_x):
                text = (f"{self.structure.free[i]} = {values[i]:.6g} "
                        f"{'outside' if out_x[i] else 'at its limit'} [{lo[i]:.6g}, {hi[i]:.6g}]")
                (messages if out_x[i] else active).append(text)
        if out_g.any() or act_g.any():
            for j in np.flatnonzero(out_g | act_g):
                c = self.inequalities[j]
                text = (f"{c.output} = {g_in[j]:.6g} {'outside' if out_g[j] else 'at its limit'}"
                        f" [{c.lower:.6g}, {c.upper:.6g}]")
                (messages if out_g[j] else active).append(text)
        return active

    def _failure_message(self, spec: TrimSpec, result: TrimResult) -> str:
        cond = ", ".join(f"{k}={_fmt(v)}" for k, v in result.condition().items())
        parts = [f"trim of {self.model.name} failed ({cond})"]
        violated = [m for m in result.messages if not m.endswith(f"returned {result.status}")]
        if violated:
            parts.append("not satisfied at the best point: " + "; ".join(violated))
        if result.active:
            parts.append("active: " + "; ".join(result.active))
        parts.append(f"solver {result.solver}: {result.status}")
        return ". ".join(parts)


def _fmt(v: Any) -> str:
    return f"{v:.6g}" if isinstance(v, float) else str(v)


class _Context:
    """Builds equation and constraint expressions from a model's symbols by name."""

    def __init__(self, model: Model, x: Any, u: Any, xdot: Any, y: Any, p: Any) -> None:
        self.model, self.x, self.u, self.xdot, self.y, self.p = model, x, u, xdot, y, p
        self.rates = relative_rates(model)

    def state(self, name: str) -> Any:
        return self.x[self.model.states.index(name)]

    def out(self, name: str) -> Any:
        return self.y[self.model.outputs.index(name)]

    def output_rate(self, name: str) -> Any:
        """Time derivative of output ``name`` along the model's dynamics, ``dy/dx f``."""
        m = self.model
        rate = ca.Function(f"{m.name}_{name}_rate", [m.x, m.u, m.p],
                           [ca.jtimes(m.y[m.outputs.index(name)], m.x, m.xdot)],
                           ["x", "u", "p"], [f"{name}_dot"])
        return rate(self.x, self.u, self.p)

    def relative_rate(self, axis: str) -> Any:
        """Body rate about ``axis`` ('p', 'q' or 'r') relative to the local Earth axes."""
        name = self.rates["pqr".index(axis)]
        return self.state(name) if name in self.model.states else self.out(name)

    def euler_rates(self) -> Any:
        m = self.model
        if "phi" in m.states and "theta" in m.states:
            return ca.vertcat(*[self.xdot[m.states.index(n)] for n in ("phi", "theta", "psi")])
        p, q, r = (self.state(n) for n in ("p", "q", "r"))
        return euler_rates_from_body_rates(self.out("phi"), self.out("theta"), p, q, r)

    def equation(self, eq: TrimEquation) -> Equation:
        """The compiled equation of ``eq`` (one builder per equation kind)."""
        return _EQUATION_BUILDERS[eq.kind](self, eq)

    def state_rate(self, eq: TrimEquation) -> Equation:
        unit = self.model.states[eq.argument].unit
        return Equation(eq, self.xdot[self.model.states.index(eq.argument)], _rate_scale(unit),
                        _rate_unit(unit))

    def output_rate_equation(self, eq: TrimEquation) -> Equation:
        unit = self.model.outputs[eq.argument].unit
        return Equation(eq, self.output_rate(eq.argument), _rate_scale(unit), _rate_unit(unit))

    def euler_rate(self, eq: TrimEquation) -> Equation:
        k = ("phi", "theta", "psi").index(eq.argument)
        return Equation(eq, self.euler_rates()[k], 1.0, "rad/s")

    def output_equation(self, eq: TrimEquation) -> Equation:
        unit = self.model.outputs[eq.argument].unit
        scale = 1.0 if eq.target is TargetKind.CONSTRAINT else unit_scale(unit)
        return Equation(eq, self.out(eq.argument), scale, unit)

    def roll_axis(self, eq: TrimEquation) -> Equation:
        expr = self.relative_rate("r") - self.relative_rate("p") * ca.tan(self.out("alpha"))
        return Equation(eq, expr, 1.0, "rad/s")

    def quat_norm(self, eq: TrimEquation) -> Equation:
        e = ca.vertcat(*[self.state(f"e{i}") for i in range(4)])
        return Equation(eq, ca.sumsqr(e) - 1.0, 1.0, "-")

    def dcm_orthonormal(self, eq: TrimEquation) -> Equation:
        i, j = eq.indices
        h = ca.vertcat(*[self.state(f"h{a + 1}{b + 1}") for a in range(3) for b in range(3)])
        t = ca.reshape(h, 3, 3).T
        return Equation(eq, (t @ t.T)[i, j] - (1.0 if i == j else 0.0), 1.0, "-")

    def limit_constraints(self) -> list[Any]:
        limits = self.model.aircraft.limits if self.model.aircraft else {}
        return [OutputConstraint(name, lo, hi) for name, (lo, hi) in limits.items()
                if name in self.model.outputs]

    def objective(self, spec: TrimSpec, st: Structure, by_name: dict[str, Any]) -> Any:
        if st.objective == "none":
            return ca.SX(0)
        if st.objective == "custom":
            xd = {n: by_name[n] for n in self.model.states.names}
            ud = {n: by_name[n] for n in self.model.inputs.names}
            yd = {n: self.y[i] for i, n in enumerate(self.model.outputs.names)}
            return ca.SX(spec.objective(xd, ud, yd))
        controls = controls_by_name(self.model)
        total = ca.SX(0)
        for n in st.free:
            if n in controls:
                c = controls[n]
                w = spec.effort_weights.get(n, 1.0)
                total += w * (by_name[n] / (c.max - c.min)) ** 2
        return total


_EQUATION_BUILDERS: dict[EquationKind, Callable[[_Context, TrimEquation], Equation]] = {
    EquationKind.STATE_RATE: _Context.state_rate,
    EquationKind.OUTPUT_RATE: _Context.output_rate_equation,
    EquationKind.EULER_RATE: _Context.euler_rate,
    EquationKind.OUTPUT: _Context.output_equation,
    EquationKind.ROLL_AXIS: _Context.roll_axis,
    EquationKind.QUAT_NORM: _Context.quat_norm,
    EquationKind.DCM_ORTHONORMAL: _Context.dcm_orthonormal,
}
"""The builder of each equation kind: every kind has one (tests check it)."""


def problem_for(model: Model, spec: TrimSpec) -> TrimProblem:
    """The compiled trim problem for ``spec``'s structure, built once per model.

    The one way to get a trim problem (trim, sweeps, reports and code generation
    share it): cached on the model (:meth:`symfd.model.Model.cached`) by structure,
    and found by the spec's signature (:meth:`TrimSpec.signature`) without building
    the structure again; the problem checks the structure on a signature's first use.
    """
    return model.cached(("trim_problem_for", spec.signature()), lambda: model.cached(
        ("trim_problem", structure(model, spec)), lambda: TrimProblem(model, spec)))
