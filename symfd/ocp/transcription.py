"""Transcriptions of an :class:`~symfd.ocp.problem.OptimalControlProblem` into an NLP.

Both transcriptions cut the horizon ``[0, t_final]`` into intervals (``intervals=N``
equal ones, or a list of interval fractions for a user-refined mesh) and hold the
controls constant on each interval; the NLP is solved with Ipopt through CasADi
with exact first and second derivatives.

:class:`MultipleShooting`
    Decision variables: the states at the N + 1 nodes and the controls of the N
    intervals. Each interval is integrated with fixed-step RK4 (``substeps`` steps
    per interval) or with CVODES (``integrator="cvodes"``, the model's variable-step
    integrator with its sensitivities); continuity ``x_{k+1} = F(x_k, u_k, h_k)``
    closes the gaps. Path constraints hold at the nodes (and, for constraints that
    depend on the inputs, at both ends of each interval).
:class:`Collocation`
    The state on each interval is a polynomial of ``degree`` d through the node and
    d collocation points (Radau IIA, order 2d - 1, or Gauss-Legendre, order 2d);
    the dynamics hold at the collocation points, continuity at the nodes. Path
    constraints also hold at the collocation points.

Time is normalised: interval k lasts ``h_k = t_final * fraction_k``, so a free
final time is one more decision variable. Variables are scaled by their unit
(speeds by 100 m/s, lengths by 1000 m, angles as they are; ``scales=`` on the
problem overrides), defects by the state scales, path constraints by their bounds.
Quaternion models: the state at every node after the first is projected onto the
unit sphere (``x_{k+1} = P(F(x_k))``), so the solution stays on the manifold
without redundant norm constraints.

The NLP is written as blocks (:class:`BlockBuilder`): one small SX function for
all the intervals (their dynamics constraints, the path constraints inside them,
their part of the Lagrange integral), one for the path constraints at the nodes,
one for the input rates, one each for the initial and final conditions and the
Mayer term. :class:`~symfd.ocp.structured.StructuredNlp` differentiates each once
and gives Ipopt the mapped and scattered derivative blocks, so building stays
cheap and no derivative of the whole NLP graph is formed.
"""

from __future__ import annotations

import math
import time
from abc import ABC, abstractmethod
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any, ClassVar

import casadi as ca
import numpy as np

from symfd.errors import OcpError, OcpSpecError
from symfd.ocp.problem import QUATERNION, Guess, OptimalControlProblem
from symfd.ocp.structured import Block, StructuredNlp
from symfd.simulation import rk4_step
from symfd.units import unit_scale

INTEGRATORS = ("rk4", "cvodes")
SCHEMES = ("radau", "legendre")
CASADI_PREFIX = "casadi."
"""Solver options with this prefix go to ``nlpsol`` itself; all others are Ipopt options."""

DEFAULT_IPOPT: Mapping[str, Any] = {"tol": 1e-8, "acceptable_tol": 1e-6, "max_iter": 1000,
                                    "print_level": 0, "sb": "yes"}


def mesh_fractions(intervals: Any) -> np.ndarray:
    """Interval fractions of the horizon: ``N`` equal ones, or a given list normalised."""
    if isinstance(intervals, (int, np.integer)) and not isinstance(intervals, bool):
        if intervals < 1:
            raise OcpSpecError(f"intervals = {intervals}: expected at least 1")
        return np.full(int(intervals), 1.0 / int(intervals))
    try:
        frac = np.asarray(intervals, dtype=float).ravel()
    except (TypeError, ValueError):
        frac = np.array([np.nan])
    if frac.size < 1 or not np.all(np.isfinite(frac)) or not np.all(frac > 0):
        raise OcpSpecError(f"intervals = {intervals!r}: expected a count N >= 1 or a list of "
                           "positive interval fractions")
    return frac / frac.sum()


# --------------------------------------------------------------------- transcriptions
class Transcription(ABC):
    """Common part of the transcriptions: the mesh."""

    kind: ClassVar[str] = ""

    def __init__(self, intervals: Any = 20) -> None:
        self.fractions = mesh_fractions(intervals)

    @property
    def intervals(self) -> int:
        """Number of intervals N."""
        return self.fractions.size

    @property
    def nodes(self) -> np.ndarray:
        """Normalised node times s_0 = 0 .. s_N = 1."""
        return np.concatenate([[0.0], np.cumsum(self.fractions)])

    @abstractmethod
    def with_intervals(self, intervals: Any) -> Transcription:
        """The same transcription on another mesh."""

    def build(self, problem: OptimalControlProblem,
              solver_options: Mapping[str, Any] | None = None,
              verbose: bool = False, derivatives: str = "blocks") -> TranscribedProblem:
        """The NLP of ``problem`` with this transcription, ready to :meth:`solve`.

        ``derivatives`` is ``"blocks"`` (Ipopt gets the per-interval derivative blocks
        of :mod:`symfd.ocp.structured`) or ``"casadi"`` (CasADi differentiates the
        whole NLP graph itself; with the solver option ``casadi.expand`` it expands
        the whole NLP to SX first).
        """
        return TranscribedProblem(problem, self, solver_options, verbose, derivatives)

    # hooks of the concrete transcriptions
    def extra_times(self) -> np.ndarray:
        """Normalised times of the extra state columns (collocation points)."""
        return np.zeros(0)

    @abstractmethod
    def add_intervals(self, nlp: TranscribedProblem) -> None:
        """Add the block of the N intervals to ``nlp``: their dynamics constraints, the
        path constraints inside them and their part of the Lagrange integral."""

    @abstractmethod
    def describe(self) -> str:
        """One line on the transcription and its mesh."""


class MultipleShooting(Transcription):
    """Direct multiple shooting with piecewise-constant controls.

    Parameters
    ----------
    intervals : N, or a list of interval fractions (a user-refined mesh)
    integrator : 'rk4' (fixed step, ``substeps`` per interval) or 'cvodes' (the
        variable-step integrator with ``rtol``/``atol``; much slower)
    substeps : RK4 steps per interval
    """

    kind = "multiple_shooting"

    def __init__(self, intervals: Any = 20, integrator: str = "rk4", substeps: int = 1,
                 rtol: float = 1e-8, atol: float = 1e-8) -> None:
        super().__init__(intervals)
        if integrator not in INTEGRATORS:
            raise OcpSpecError(f"unknown integrator {integrator!r}: expected one of "
                               f"{', '.join(INTEGRATORS)}")
        if not (isinstance(substeps, int) and substeps >= 1):
            raise OcpSpecError(f"substeps = {substeps!r}: expected an integer >= 1")
        self.integrator, self.substeps = integrator, substeps
        self.rtol, self.atol = rtol, atol

    def with_intervals(self, intervals: Any) -> MultipleShooting:
        return MultipleShooting(intervals, self.integrator, self.substeps, self.rtol,
                                self.atol)

    def describe(self) -> str:
        steps = f" ({self.substeps} step{'s' * (self.substeps > 1)} per interval)" \
            if self.integrator == "rk4" else ""
        return f"multiple shooting, {self.intervals} intervals, {self.integrator}{steps}"

    def interval_function(self, problem: OptimalControlProblem) -> ca.Function:
        """``<model>_ocp_<integrator>_interval(x0, u, h) -> (xf, q[, xs])``: one interval.

        ``q`` is the integral of the Lagrange term; ``xf`` is projected onto the unit
        quaternion sphere for quaternion models; RK4 with several sub-steps also
        returns the states ``xs`` after each sub-step but the last (columns).
        """
        if self.integrator == "rk4":
            return _rk4_interval(problem, self.substeps)
        return _cvodes_interval(problem, self.rtol, self.atol)

    def add_intervals(self, nlp: TranscribedProblem) -> None:
        n, pb = self.intervals, nlp.problem
        symbol = ca.SX if self.integrator == "rk4" else ca.MX
        b = nlp.block(f"{pb.model.name}_ocp_{self.integrator}_interval", n, symbol)
        k = np.arange(n)[None, :]
        x0, x1 = b.states("x0", nlp.ix, k), b.states("x1", nlp.ix, k + 1)
        u = b.inputs("u", k)
        out = self.interval_function(pb)(x0, u, b.t_final() * b.constant("fraction",
                                                                          self.fractions))
        nlp.continuity(b, x1, out[0])
        inner = self.substeps - 1
        if len(out) > 2:  # path constraints at the RK4 sub-step points too
            frac = np.arange(1, inner + 1) / self.substeps
            s = (self.nodes[:-1, None] + self.fractions[:, None] * frac[None, :]).ravel()
            nlp.path_at(b, out[2], ca.repmat(u, 1, inner), s, sub=2)
        if pb.objective.lagrange is not None:
            b.minimise(out[1])


class Collocation(Transcription):
    """Direct collocation with piecewise-constant controls.

    Parameters
    ----------
    intervals : N, or a list of interval fractions (a user-refined mesh)
    degree : polynomial degree d (collocation points per interval), 1..9
    scheme : 'radau' (Radau IIA; the last point is the interval end) or 'legendre'
    """

    kind = "collocation"

    def __init__(self, intervals: Any = 20, degree: int = 3, scheme: str = "radau") -> None:
        super().__init__(intervals)
        if scheme not in SCHEMES:
            raise OcpSpecError(f"unknown collocation scheme {scheme!r}: expected one of "
                               f"{', '.join(SCHEMES)}")
        if not (isinstance(degree, int) and 1 <= degree <= 9):
            raise OcpSpecError(f"collocation degree = {degree!r}: expected an integer 1..9")
        self.degree, self.scheme = degree, scheme
        self.tau = np.array([0.0, *ca.collocation_points(degree, scheme)])
        self.C, self.D, self.B = collocation_coefficients(self.tau)

    def with_intervals(self, intervals: Any) -> Collocation:
        return Collocation(intervals, self.degree, self.scheme)

    def describe(self) -> str:
        return f"collocation, {self.intervals} intervals, {self.scheme} degree {self.degree}"

    def extra_times(self) -> np.ndarray:
        s = self.nodes[:-1, None] + self.fractions[:, None] * self.tau[None, 1:]
        return s.ravel()

    def interval_function(self, problem: OptimalControlProblem) -> ca.Function:
        """``<model>_ocp_collocation_interval(x0, xc, u, h) -> (defect, xf, q)``.

        ``xc`` holds the states at the d collocation points (columns); ``defect``
        the scaled collocation equations ``(h f(x_j) - x'_j) / scale``.
        """
        m, d = problem.model, self.degree
        x0, xc = ca.SX.sym("x0", m.nx), ca.SX.sym("xc", m.nx, d)
        u, h = ca.SX.sym("u", m.nu), ca.SX.sym("h")
        lagrange = problem.lagrange_function()
        cols = [x0] + [xc[:, j] for j in range(d)]
        defects, q = [], 0
        for j in range(1, d + 1):
            slope = sum(self.C[r, j] * cols[r] for r in range(d + 1))
            defects.append((h * m.f(cols[j], u, problem.p) - slope) / problem.state_scale)
            q += self.B[j] * h * lagrange(cols[j], u)
        xf = sum(self.D[r] * cols[r] for r in range(d + 1))
        return ca.Function(f"{m.name}_ocp_collocation_interval", [x0, xc, u, h],
                           [ca.horzcat(*defects), _project(problem, xf), q],
                           ["x0", "xc", "u", "h"], ["defect", "xf", "q"])

    def add_intervals(self, nlp: TranscribedProblem) -> None:
        n, d, pb = self.intervals, self.degree, nlp.problem
        b = nlp.block(f"{pb.model.name}_ocp_collocation_interval", n)
        k = np.arange(n)[None, :]
        x0, x1 = b.states("x0", nlp.ix, k), b.states("x1", nlp.ix, k + 1)
        xc = b.states("xc", nlp.ixc, k * d + np.arange(d)[:, None])
        u = b.inputs("u", k)
        h = b.t_final() * b.constant("fraction", self.fractions)
        defect, xf, q = self.interval_function(pb)(x0, xc, u, h)
        b.constrain(nlp.group("collocation", pb.model.states.names, self.extra_times(), 0.0,
                              0.0, pb.state_scale, n * d), defect)
        nlp.continuity(b, x1, xf)
        keep = [j for j in range(d) if not (self.scheme == "radau" and j == d - 1)]
        if keep:  # path constraints at the collocation points inside the intervals
            s = self.extra_times().reshape(n, d)[:, keep].ravel()
            nlp.path_at(b, xc[:, keep], ca.repmat(u, 1, len(keep)), s, sub=2)
        if pb.objective.lagrange is not None:
            b.minimise(q)


def collocation_coefficients(tau: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Lagrange-basis coefficients on the points ``tau`` (tau[0] = 0).

    Returns ``C`` (``C[r, j]`` = derivative of basis r at tau_j), ``D`` (basis values
    at 1: the interval end) and ``B`` (integrals over [0, 1]: the quadrature).
    """
    n = tau.size
    C, D, B = np.zeros((n, n)), np.zeros(n), np.zeros(n)
    for r in range(n):
        basis = np.poly1d([1.0])
        for s in range(n):
            if s != r:
                basis *= np.poly1d([1.0, -tau[s]]) / (tau[r] - tau[s])
        D[r] = basis(1.0)
        deriv = np.polyder(basis)
        C[r, :] = deriv(tau)
        B[r] = np.polyint(basis)(1.0)
    return C, D, B


def _project(problem: OptimalControlProblem, x: Any) -> Any:
    """``x`` with its quaternion entries normalised (quaternion models), else ``x``."""
    if problem.quaternion is None:
        return x
    idx = problem.quaternion
    e = ca.vertcat(*[x[i] for i in idx])
    e = e / ca.norm_2(e)
    parts = [x[i] for i in range(x.numel())]
    for k, i in enumerate(idx):
        parts[i] = e[k]
    return ca.vertcat(*parts)


def _rk4_interval(problem: OptimalControlProblem, substeps: int) -> ca.Function:
    m = problem.model
    x, u, h = ca.SX.sym("x0", m.nx), ca.SX.sym("u", m.nu), ca.SX.sym("h")
    lagrange = problem.lagrange_function()
    dt = h / substeps

    def rate(z: Any) -> Any:  # the state and the Lagrange integral
        return ca.vertcat(m.f(z[:m.nx], u, problem.p), lagrange(z[:m.nx], u))

    z, inner = ca.vertcat(x, 0), []
    for step in range(substeps):
        if step:
            inner.append(z[:m.nx])
        z = rk4_step(rate, z, dt)
    outs, names = [_project(problem, z[:m.nx]), z[m.nx]], ["xf", "q"]
    if inner:
        outs.append(ca.horzcat(*inner))
        names.append("xs")
    return ca.Function(f"{m.name}_ocp_rk4_interval", [x, u, h], outs, ["x0", "u", "h"],
                       names)


def _cvodes_interval(problem: OptimalControlProblem, rtol: float, atol: float) -> ca.Function:
    m = problem.model
    x, u, h = ca.SX.sym("x0", m.nx), ca.SX.sym("u", m.nu), ca.SX.sym("h")
    lagrange = problem.lagrange_function()
    dae = {"x": x, "p": ca.vertcat(u, h), "ode": h * m.f(x, u, problem.p),
           "quad": h * lagrange(x, u)}
    integ = ca.integrator(f"{m.name}_ocp_cvodes", "cvodes", dae, 0.0, 1.0,
                          {"abstol": atol, "reltol": rtol, "max_num_steps": 100000,
                           "quad_err_con": True})
    xm, um, hm = ca.MX.sym("x0", m.nx), ca.MX.sym("u", m.nu), ca.MX.sym("h")
    out = integ(x0=xm, p=ca.vertcat(um, hm))
    project = ca.Function(f"{m.name}_ocp_projection", [x], [_project(problem, x)], ["x"],
                          ["x_projected"])
    return ca.Function(f"{m.name}_ocp_cvodes_interval", [xm, um, hm],
                       [project(out["xf"]), out["qf"]], ["x0", "u", "h"], ["xf", "q"])


# --------------------------------------------------------------------- the NLP
@dataclass(frozen=True)
class Row:
    """One scalar NLP constraint, for diagnostics.

    Attributes
    ----------
    kind : 'dynamics', 'collocation', 'initial', 'final', 'path', 'rate'
    name : the state, input, output or expression it is about
    s : normalised time (None for conditions without a time)
    scale : the constraint was divided by this
    """

    kind: str
    name: str
    s: float | None
    scale: float


DERIVATIVES = ("blocks", "casadi")
"""How Ipopt gets the NLP's derivatives (see :meth:`Transcription.build`)."""

_RANKS = {"collocation": 0, "dynamics": 1, "initial": 2, "final": 3, "path": 4, "rate": 5}
"""Order of the constraint kinds in the NLP's constraint vector."""


@dataclass
class Group:
    """``lower <= g <= upper`` for a (rows x columns) array of NLP constraints.

    One name per row, one normalised time per column (``s`` may be None); the values
    are already divided by ``scale`` (per row), kept for diagnostics. ``base`` is the
    first NLP constraint row (assigned once all groups are known).
    """

    kind: str
    names: Sequence[str]
    s: Any
    lower: np.ndarray
    upper: np.ndarray
    scale: np.ndarray
    columns: int
    order: tuple[int, int, int]
    base: int = -1

    @property
    def size(self) -> int:
        """Number of scalar constraints."""
        return len(self.names) * self.columns


class BlockBuilder:
    """One block of the NLP (:class:`~symfd.ocp.structured.Block`) while it is written.

    The block's expressions are written once, in symbols (SX, or MX for functions
    that only exist in MX), for all its M instances: :meth:`states`, :meth:`inputs`
    and :meth:`t_final` give the physical values of the NLP entries an instance
    reads (scaled entries in, offsets and scales applied), :meth:`constant` a
    per-instance number, :meth:`constrain` and :meth:`minimise` add the outputs.
    """

    def __init__(self, nlp: TranscribedProblem, name: str, instances: int,
                 symbol: Any = ca.SX) -> None:
        self.nlp, self.name, self.instances, self.symbol = nlp, name, instances, symbol
        self._z: list[Any] = []
        self._index: list[np.ndarray] = []
        self._c: list[Any] = []
        self._values: list[np.ndarray] = []
        self._parts: list[tuple[Group, Any]] = []
        self._f: Any = None

    def _variables(self, name: str, index: np.ndarray) -> Any:
        """SX symbols (rows x k) for the NLP entries ``index`` (rows, k, M)."""
        rows, k, m = index.shape
        z = self.symbol.sym(name, rows, k)
        self._z.append(ca.vec(z))
        self._index.append(index.reshape(rows * k, m, order="F"))
        return z

    def states(self, name: str, table: np.ndarray, columns: np.ndarray) -> Any:
        """The states (nx x k) at the ``columns`` (k, M) of ``table`` (``ix``, ``ixc``)."""
        nlp = self.nlp
        z = self._variables(name, table[:, np.asarray(columns)])
        k = z.shape[1]
        return (ca.repmat(ca.DM(nlp.x_offset), 1, k)
                + ca.repmat(ca.DM(nlp.problem.state_scale), 1, k) * z)

    def inputs(self, name: str, columns: np.ndarray) -> Any:
        """The inputs (nu x k) of the intervals ``columns`` (k, M)."""
        z = self._variables(name, self.nlp.iu[:, np.asarray(columns)])
        return ca.repmat(ca.DM(self.nlp.problem.input_scale), 1, z.shape[1]) * z

    def t_final(self) -> Any:
        """The final time [s]: a variable when it is free, else its value."""
        nlp = self.nlp
        if nlp.it is None:
            return nlp.problem.horizon.lower
        z = self._variables("t_final", np.full((1, 1, self.instances), nlp.it))
        return nlp.t_scale * z

    def constant(self, name: str, values: Any) -> Any:
        """A per-instance constant: ``values`` (M,) or (n, M)."""
        arr = np.atleast_2d(np.asarray(values, dtype=float))
        c = self.symbol.sym(name, arr.shape[0])
        self._c.append(c)
        self._values.append(arr)
        return c

    def constrain(self, group: Group, expr: Any) -> None:
        """Constraints of ``group``: ``expr`` (rows x columns per instance)."""
        self._parts.append((group, expr))

    def minimise(self, expr: Any) -> None:
        """Add ``expr`` (scalar) of every instance to the NLP objective."""
        self._f = expr if self._f is None else self._f + expr

    def block(self) -> Block:
        """The block, once the groups have their rows."""
        m, sym = self.instances, self.symbol
        g, rows = [], []
        for group, expr in self._parts:
            n_rows, per = expr.shape
            local = np.arange(n_rows * per)
            first = group.base + np.arange(m)[None, :] * per * n_rows
            g.append(ca.vec(expr))
            rows.append(first + local[:, None])
        z = ca.vertcat(*self._z) if self._z else sym(0, 1)
        c = ca.vertcat(*self._c) if self._c else sym(0, 1)
        f = sym(0) if self._f is None else self._f
        fun = ca.Function(self.name, [z, c], [ca.vertcat(*g) if g else sym(0, 1), f],
                          ["z", "c"], ["g", "f"])
        return Block(fun, np.vstack(self._index) if self._index else np.zeros((0, m), int),
                     np.vstack(self._values) if self._values else np.zeros((0, m)),
                     np.vstack(rows) if rows else np.zeros((0, m), int), self._f is not None)


class TranscribedProblem:
    """The NLP of one problem and transcription: variables, bounds, constraints, solver.

    Build it once (:meth:`Transcription.build`) and call :meth:`solve` with any
    number of guesses; ``build_time_s`` is what the construction took. The NLP is a
    :class:`~symfd.ocp.structured.StructuredNlp` of blocks: the intervals, the
    boundary conditions, the path and rate constraints at the nodes, the Mayer term.
    """

    def __init__(self, problem: OptimalControlProblem, transcription: Transcription,
                 solver_options: Mapping[str, Any] | None = None, verbose: bool = False,
                 derivatives: str = "blocks") -> None:
        if derivatives not in DERIVATIVES:
            raise OcpSpecError(f"derivatives = {derivatives!r}: expected one of "
                               f"{', '.join(DERIVATIVES)}")
        start = time.perf_counter()
        self.problem, self.transcription = problem, transcription
        self._groups: list[Group] = []
        self._blocks: list[BlockBuilder] = []
        self._variables()
        transcription.add_intervals(self)
        self._initial_conditions()
        self._final_conditions()
        self._path_constraints()
        self._rate_constraints()
        self._mayer_term()
        self._assemble()
        self._solver(solver_options or {}, verbose, derivatives)
        self.build_time_s = time.perf_counter() - start

    # ------------------------------------------------------------ variables
    def _variables(self) -> None:
        """The layout of the scaled NLP vector ``w = [t_final], X, U[, Xc]`` (columns)."""
        pb, tr = self.problem, self.transcription
        m, n = pb.model, tr.intervals
        h = pb.horizon
        self.x_offset = _state_offsets(pb)
        self.t_scale = h.guess
        n_extra = tr.extra_times().size
        start = 1 if h.is_free else 0
        self.it = 0 if h.is_free else None
        self.ix = start + np.arange(m.nx * (n + 1)).reshape(m.nx, n + 1, order="F")
        start += self.ix.size
        self.iu = start + np.arange(m.nu * n).reshape(m.nu, n, order="F")
        start += self.iu.size
        self.ixc = start + np.arange(m.nx * n_extra).reshape(m.nx, n_extra, order="F")
        self.w = ca.MX.sym("w", start + self.ixc.size)
        self.lbw, self.ubw = self._variable_bounds()
        self.unpack = self._unpack_function()

    def _unpack_function(self) -> ca.Function:
        """``<model>_ocp_unpack(w) -> (t_final, X, U[, Xc])`` in physical units."""
        pb, w = self.problem, self.w

        def states(index: np.ndarray) -> Any:
            z = ca.reshape(w[index.ravel(order="F").tolist()], *index.shape)
            k = index.shape[1]
            return (ca.repmat(ca.DM(self.x_offset), 1, k)
                    + ca.repmat(ca.DM(pb.state_scale), 1, k) * z)

        t = self.t_scale * w[self.it] if self.it is not None else ca.MX(pb.horizon.lower)
        u = ca.reshape(w[self.iu.ravel(order="F").tolist()], *self.iu.shape)
        outputs = [t, states(self.ix), ca.repmat(ca.DM(pb.input_scale), 1, u.shape[1]) * u]
        names = ["t_final", "X", "U"]
        if self.ixc.size:
            outputs.append(states(self.ixc))
            names.append("Xc")
        return ca.Function(f"{pb.model.name}_ocp_unpack", [w], outputs, ["w"], names)


    def _variable_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        pb, tr = self.problem, self.transcription
        n, h = tr.intervals, pb.horizon
        sx, off = pb.state_scale, self.x_offset
        xlo = np.tile(((pb.state_lower - off) / sx)[:, None], (1, n + 1))
        xhi = np.tile(((pb.state_upper - off) / sx)[:, None], (1, n + 1))
        ulo = np.tile((pb.input_lower / pb.input_scale)[:, None], (1, n))
        uhi = np.tile((pb.input_upper / pb.input_scale)[:, None], (1, n))
        for name, value in pb.initial.values.items():
            lo, hi = value if isinstance(value, tuple) else (value, value)
            if name in pb.model.states:
                i = pb.model.states.index(name)
                xlo[i, 0] = max(xlo[i, 0], (lo - off[i]) / sx[i])
                xhi[i, 0] = min(xhi[i, 0], (hi - off[i]) / sx[i])
            elif name in pb.model.inputs:
                i = pb.model.inputs.index(name)
                ulo[i, 0] = max(ulo[i, 0], lo / pb.input_scale[i])
                uhi[i, 0] = min(uhi[i, 0], hi / pb.input_scale[i])
        lo_parts = [xlo.ravel(order="F"), ulo.ravel(order="F")]
        hi_parts = [xhi.ravel(order="F"), uhi.ravel(order="F")]
        n_extra = tr.extra_times().size
        if n_extra:
            lo_parts.append(np.tile(((pb.state_lower - off) / sx)[:, None],
                                    (1, n_extra)).ravel(order="F"))
            hi_parts.append(np.tile(((pb.state_upper - off) / sx)[:, None],
                                    (1, n_extra)).ravel(order="F"))
        if h.is_free:
            lo_parts.insert(0, [h.lower / self.t_scale])
            hi_parts.insert(0, [h.upper / self.t_scale])
        return np.concatenate(lo_parts), np.concatenate(hi_parts)

    # ------------------------------------------------------------ constraints
    def group(self, kind: str, names: Sequence[str], s: Any, lower: Any, upper: Any,
              scale: Any, columns: int, sub: int = 0) -> Group:
        """A new group of constraints ``lower <= g <= upper`` (see :class:`Group`).

        ``lower``, ``upper`` and ``scale`` are scalars or per row; ``sub`` orders the
        groups of one kind (e.g. path constraints at the nodes before those inside).
        """
        rows = len(names)
        group = Group(kind, list(names), s, *(np.broadcast_to(np.asarray(v, float), (rows,))
                                              for v in (lower, upper, scale)),
                      columns, (_RANKS[kind], sub, len(self._groups)))
        self._groups.append(group)
        return group

    def block(self, name: str, instances: int, symbol: Any = ca.SX) -> BlockBuilder:
        """A new block of ``instances`` instances (see :class:`BlockBuilder`)."""
        builder = BlockBuilder(self, name, instances, symbol)
        self._blocks.append(builder)
        return builder

    def continuity(self, b: BlockBuilder, x_next: Any, x_end: Any) -> None:
        """``(x_{k+1} - x_end_k) / scale = 0`` at the interval ends (the block's instances)."""
        pb, tr = self.problem, self.transcription
        group = self.group("dynamics", pb.model.states.names, tr.nodes[1:], 0.0, 0.0,
                           pb.state_scale, tr.intervals)
        b.constrain(group, (x_next - x_end) / ca.DM(pb.state_scale))

    def _initial_conditions(self) -> None:
        """Initial outputs (states and inputs are bounds); a quaternion's norm if free."""
        pb = self.problem
        b = self.block(f"{pb.model.name}_ocp_initial", 1)
        x, u = b.states("x", self.ix, [[0]]), b.inputs("u", [[0]])
        outputs = {n: v for n, v in pb.initial.values.items()
                   if n not in pb.model.states and n not in pb.model.inputs}
        self._conditions(b, "initial", outputs, x, u, 0.0)
        if pb.quaternion is not None and not all(n in pb.initial for n in QUATERNION):
            e = ca.vertcat(*[x[i] for i in pb.quaternion])
            b.constrain(self.group("initial", ["quaternion norm"], 0.0, 0.0, 0.0, 1.0, 1),
                        ca.sumsqr(e) - 1.0)

    def _final_conditions(self) -> None:
        pb = self.problem
        values = dict(pb.final.values)
        n = self.transcription.intervals
        b = self.block(f"{pb.model.name}_ocp_final", 1)
        xf, uf = b.states("x", self.ix, [[n]]), b.inputs("u", [[n - 1]])
        if pb.quaternion is not None and all(
                n_ in values and not isinstance(values[n_], tuple) for n_ in QUATERNION):
            target = np.array([values.pop(n_) for n_ in QUATERNION])
            group = self.group("final", ["attitude (e1, e2, e3 of conj(e_final) * e)"] * 3,
                               1.0, 0.0, 0.0, 1.0, 1)
            b.constrain(group, _attitude_error(target, [xf[i] for i in pb.quaternion]))
        self._conditions(b, "final", values, xf, uf, 1.0)

    def _conditions(self, b: BlockBuilder, kind: str, values: Mapping[str, Any], x: Any,
                    u: Any, s: float) -> None:
        if not values:
            return
        pb = self.problem
        xs, us, vals = pb.symbols()
        exprs = [vals[name] for name in values]
        fun = ca.Function(f"{pb.model.name}_ocp_{kind}", [xs, us], [ca.vertcat(*exprs)],
                          ["x", "u"], ["values"])
        scale = np.array([self._scale_of(name) for name in values])
        lo = np.array([v[0] if isinstance(v, tuple) else v for v in values.values()])
        hi = np.array([v[1] if isinstance(v, tuple) else v for v in values.values()])
        group = self.group(kind, list(values), s, lo / scale, hi / scale, scale, 1)
        b.constrain(group, fun(x, u) / ca.DM(scale))

    def _scale_of(self, name: str) -> float:
        m, pb = self.problem.model, self.problem
        if name in m.states:
            return float(pb.state_scale[m.states.index(name)])
        if name in m.inputs:
            return float(pb.input_scale[m.inputs.index(name)])
        return unit_scale(m.outputs[name].unit)

    def _path_bounds(self) -> tuple[list[str], np.ndarray, np.ndarray, np.ndarray]:
        """Names, lower and upper bounds (scaled) and scales of the path constraints."""
        pb = self.problem
        names = [pb.path_label(c) for c in pb.path]
        scale = np.array([self._path_scale(c) for c in pb.path])
        lo = np.array([c.lower for c in pb.path]) / scale
        hi = np.array([c.upper for c in pb.path]) / scale
        return names, lo, hi, scale

    def path_at(self, b: BlockBuilder, x: Any, u: Any, s: np.ndarray, sub: int = 0,
                which: Sequence[int] | None = None) -> None:
        """The path constraints (``which``, default all) at the columns of ``x``, ``u``
        of every instance of block ``b``; ``s``: their normalised times, all instances."""
        pb = self.problem
        if not pb.path:
            return
        names, lo, hi, scale = self._path_bounds()
        rows = list(range(len(names))) if which is None else list(which)
        fun = pb.path_function()
        values = ca.horzcat(*[fun(x[:, j], u[:, j]) for j in range(x.shape[1])])
        group = self.group("path", [names[i] for i in rows], s, lo[rows], hi[rows],
                           scale[rows], len(s), sub)
        b.constrain(group, values[rows, :] / ca.repmat(ca.DM(scale[rows]), 1, x.shape[1]))

    def _path_constraints(self) -> None:
        pb, tr = self.problem, self.transcription
        if not pb.path:
            return
        n = tr.intervals
        nodes = np.arange(n + 1)[None, :]
        b = self.block(f"{pb.model.name}_ocp_path_nodes", n + 1)
        self.path_at(b, b.states("x", self.ix, nodes),
                     b.inputs("u", np.minimum(nodes, n - 1)), tr.nodes)
        dep = np.flatnonzero(pb.path_depends_on_inputs())
        if dep.size and n > 1:  # with the inputs of the interval before the node too
            inner = np.arange(1, n)[None, :]
            b = self.block(f"{pb.model.name}_ocp_path_ends", n - 1)
            self.path_at(b, b.states("x", self.ix, inner), b.inputs("u", inner - 1),
                         tr.nodes[1:n], sub=1, which=dep.tolist())

    def _path_scale(self, c: Any) -> float:
        """The largest finite nonzero |bound|, else the typical magnitude of its unit."""
        bounds = [abs(b) for b in (c.lower, c.upper) if math.isfinite(b) and b != 0]
        return max(bounds) if bounds else unit_scale(self.problem.unit_of(c.output))

    def _rate_constraints(self) -> None:
        pb, tr = self.problem, self.transcription
        n = tr.intervals
        if not pb.input_rates or n < 2:
            return
        b = self.block(f"{pb.model.name}_ocp_rates", n - 1)
        k = np.arange(n - 1)[None, :]
        u0, u1 = b.inputs("u0", k), b.inputs("u1", k + 1)
        dt = b.t_final() * b.constant("step", 0.5 * (tr.fractions[:-1] + tr.fractions[1:]))
        for i, rate in pb.input_rates.items():
            name = pb.model.inputs.names[i]
            group = self.group("rate", [f"d{name}/dt"], tr.nodes[1:n], -1.0, 1.0, rate, n - 1)
            b.constrain(group, (u1[i] - u0[i]) / dt / rate)

    def _mayer_term(self) -> None:
        pb = self.problem
        if pb.objective.mayer is None:
            return
        n = self.transcription.intervals
        b = self.block(f"{pb.model.name}_ocp_mayer_term", 1)
        x, u = b.states("x", self.ix, [[n]]), b.inputs("u", [[n - 1]])
        b.minimise(pb.mayer_function()(x, u, b.t_final()))

    def _assemble(self) -> None:
        """Constraint rows in the order of the groups; the structured NLP of the blocks."""
        self.rows: list[Row] = []
        lbg, ubg = [], []
        base = 0
        for group in sorted(self._groups, key=lambda gr: gr.order):
            group.base = base
            base += group.size
            times = [None] * group.columns if group.s is None else list(
                np.broadcast_to(group.s, (group.columns,)))
            for j in range(group.columns):
                for i, name in enumerate(group.names):
                    self.rows.append(Row(group.kind, name, None if times[j] is None
                                         else float(times[j]), float(group.scale[i])))
            lbg.append(np.tile(group.lower, group.columns))
            ubg.append(np.tile(group.upper, group.columns))
        self.lbg = np.concatenate(lbg) if lbg else np.zeros(0)
        self.ubg = np.concatenate(ubg) if ubg else np.zeros(0)
        self.structured = StructuredNlp(f"{self.problem.model.name}_ocp", self.w, base,
                                        [b.block() for b in self._blocks])
        self.objective, self.g = self.structured.f, self.structured.g

    # ------------------------------------------------------------ solver
    def _solver(self, options: Mapping[str, Any], verbose: bool, derivatives: str) -> None:
        ipopt = dict(DEFAULT_IPOPT)
        if verbose:
            ipopt["print_level"] = 5
        casadi_opts: dict[str, Any] = {"print_time": False}
        if derivatives == "blocks":
            casadi_opts.update(self.structured.solver_options())
        for key, value in options.items():
            if key.startswith(CASADI_PREFIX):
                casadi_opts[key[len(CASADI_PREFIX):]] = value
            else:
                ipopt[key.removeprefix("ipopt.")] = value
        casadi_opts.update({f"ipopt.{k}": v for k, v in ipopt.items()})
        name = f"{self.problem.model.name}_ocp_{self.transcription.kind}"
        self.nlp = {"x": self.w, "f": self.objective, "g": self.g}
        self.solver = ca.nlpsol(name, "ipopt", self.nlp, casadi_opts)
        self.g_function = ca.Function(f"{self.problem.model.name}_ocp_constraints", [self.w],
                                      [self.g, self.objective], ["w"], ["g", "f"])

    @property
    def size(self) -> tuple[int, int]:
        """(number of variables, number of constraints)."""
        return self.w.numel(), self.g.numel()

    # ------------------------------------------------------------ guesses
    def initial_vector(self, guess: Guess | None = None) -> np.ndarray:
        """The scaled NLP vector of ``guess`` (default: the problem's default guess)."""
        pb, tr = self.problem, self.transcription
        guess = guess or pb.default_guess()
        h = pb.horizon
        tf = float(np.clip(guess.t_final if guess.t_final is not None else h.guess,
                           h.lower, h.upper))
        nodes = tr.nodes
        mids = 0.5 * (nodes[:-1] + nodes[1:])
        x = self._checked(guess.state_values(nodes, tf), pb.model.nx, "states")
        u = self._checked(guess.inputs(mids), pb.model.nu, "inputs")
        u = np.clip(u, pb.input_lower[:, None], pb.input_upper[:, None])
        sx, off = pb.state_scale[:, None], self.x_offset[:, None]
        parts = [((x - off) / sx).ravel(order="F"), (u / pb.input_scale[:, None]).ravel("F")]
        s_extra = tr.extra_times()
        if s_extra.size:
            xc = self._checked(guess.state_values(s_extra, tf), pb.model.nx, "states")
            parts.append(((xc - off) / sx).ravel(order="F"))
        if h.is_free:
            parts.insert(0, [tf / self.t_scale])
        w0 = np.concatenate(parts)
        return np.clip(w0, self.lbw, self.ubw)

    @staticmethod
    def _checked(values: Any, rows: int, what: str) -> np.ndarray:
        arr = np.asarray(values, dtype=float)
        if arr.ndim != 2 or arr.shape[0] != rows or not np.all(np.isfinite(arr)):
            raise OcpSpecError(f"guess: expected finite {what} of shape ({rows}, n), got "
                               f"{arr.shape} (non-finite entries: "
                               f"{int(np.sum(~np.isfinite(arr)))})")
        return arr

    # ------------------------------------------------------------ solve
    def solve(self, guess: Guess | None = None, raise_on_failure: bool = True) -> Any:
        """Solve from ``guess``; returns an :class:`~symfd.ocp.result.OcpResult`.

        Raises :class:`~symfd.errors.OcpError` (best iterate attached) if Ipopt fails
        or the point violates a constraint, unless ``raise_on_failure`` is False.
        """
        from symfd.ocp.result import OcpResult

        w0 = self.initial_vector(guess)
        start = time.perf_counter()
        try:
            sol = self.solver(x0=w0, lbx=self.lbw, ubx=self.ubw, lbg=self.lbg, ubg=self.ubg)
        except RuntimeError as err:
            raise OcpError(f"optimal control of {self.problem.model.name}: Ipopt did not run "
                           f"({str(err).strip().splitlines()[-1][:200]})") from None
        wall = time.perf_counter() - start
        stats = dict(self.solver.stats())
        # Ipopt relaxes the bounds by ~1e-8: clip, and evaluate there
        w = np.clip(np.array(sol["x"]).ravel(), self.lbw, self.ubw)
        g, f = (np.array(v).ravel() for v in self.g_function(w))
        result = OcpResult.from_solution(self, w, float(f[0]), g, stats, wall,
                                         (guess or self.problem.default_guess()).description)
        result.check(raise_on_failure)
        return result


def _state_offsets(problem: OptimalControlProblem) -> np.ndarray:
    """Reference values subtracted before scaling: the initial condition where it is set,
    the default guess at t = 0 otherwise (keeps e.g. R = R_earth + h well scaled)."""
    x = problem.default_guess().state_values(np.zeros(1), problem.horizon.guess)[:, 0]
    for name, value in problem.initial.values.items():
        if name in problem.model.states:
            x[problem.model.states.index(name)] = (
                0.5 * (value[0] + value[1]) if isinstance(value, tuple) else value)
    return np.where(np.isfinite(x), x, 0.0)


def _attitude_error(target: np.ndarray, e: Sequence[Any]) -> Any:
    """Vector part of ``conj(target) * e`` (scalar-first quaternions): zero at the target."""
    t0, tv = float(target[0]), ca.DM(target[1:] / np.linalg.norm(target))
    t0 /= float(np.linalg.norm(target))
    e0, ev = e[0], ca.vertcat(*e[1:])
    return t0 * ev - e0 * tv - ca.cross(tv, ev)


__all__ = ["BlockBuilder", "Collocation", "DERIVATIVES", "Group", "INTEGRATORS",
           "MultipleShooting", "Row", "SCHEMES", "TranscribedProblem", "Transcription",
           "collocation_coefficients", "mesh_fractions"]
